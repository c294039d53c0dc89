//! Regression record (the `regress_` change indicator of nyx and PX4): the
//! key metrics of every example scenario, per axis, at five significant
//! digits, committed in `crates/sim/tests/regress/record.txt`.
//!
//! A change that moves any of them fails this test. If the move is
//! intended, regenerate the record in the same commit and say why in the
//! commit message:
//!
//! ```sh
//! NADIR_REGRESS_UPDATE=1 cargo test -p nadir-sim --test regress
//! git diff crates/sim/tests/regress/record.txt
//! ```
//!
//! Five significant digits: far tighter than any physical tolerance (a
//! tenfold regression, or a 0.1 % one, both fail), and loose enough that a
//! change in the last bits of a series (below 1e-9 relative) does not move
//! the record unless a value sits at a rounding edge.

use nadir_sim::metrics::summary::summarize;
use nadir_sim::run as runner;
use nadir_sim::scenario;
use serde_json::Value;
use std::path::{Path, PathBuf};

/// The example scenarios, each as its files merged in order (none: the embedded paper scenario).
const SCENARIOS: [(&str, &[&str]); 9] = [
    ("paper", &[]),
    ("short", &["short.toml"]),
    ("conical_earth_sensor", &["conical_earth_sensor.toml"]),
    ("disturbances", &["disturbances.toml"]),
    ("farrenkopf_gyro", &["farrenkopf_gyro.toml"]),
    ("sps_outage", &["sps_outage.toml"]),
    (
        "no_orbit_rate_compensation",
        &["no_orbit_rate_compensation.toml"],
    ),
    ("realistic", &["realistic.toml"]),
    (
        "realistic_fsw_augmented",
        &["realistic.toml", "fsw_augmented.toml"],
    ),
];

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn record_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/regress/record.txt")
}

fn sig5(v: &Value) -> String {
    match v.as_f64() {
        Some(x) if x.is_finite() => format!("{x:.4e}"),
        _ => "NaN".into(),
    }
}

/// The record's lines for one scenario.
fn lines(name: &str, files: &[&str]) -> Vec<String> {
    let paths: Vec<PathBuf> = files
        .iter()
        .map(|f| repo().join("scenarios").join(f))
        .collect();
    let scn = scenario::load_layers(&paths, &[]).expect("example scenario is valid");
    let a = runner::run(&scn, false, &mut runner::quiet).expect("runs");
    let s = serde_json::to_value(summarize(&scn, &a, None)).unwrap();
    let mut out = Vec::new();
    let axes = ["roll_x", "pitch_y", "yaw_z"];
    for metric in [
        "estimation_error_deg",
        "residual_drift_deg_h",
        "pointing_error_deg",
        "drift_rate_deg_s",
    ] {
        for stat in ["rms", "p9973_abs", "max_abs"] {
            let v: Vec<String> = axes
                .iter()
                .map(|a| sig5(&s["metrics"][metric][a][stat]))
                .collect();
            out.push(format!("{name} {metric}.{stat} {}", v.join(" ")));
        }
    }
    for c in ["nees_att_drift", "es_nis", "dss_nis"] {
        out.push(format!(
            "{name} consistency.{c}.mean {}",
            sig5(&s["consistency"][c]["mean"])
        ));
    }
    for k in ["rms_est_minus_sps_rad_s", "rms_est_minus_truth_rad_s"] {
        out.push(format!("{name} omega0e.{k} {}", sig5(&s["omega0e"][k])));
    }
    for k in [
        "es_updates",
        "es_gated",
        "dss_updates",
        "dss_gated",
        "covariance_resets",
    ] {
        out.push(format!("{name} counters.{k} {}", s["counters"][k]));
    }
    out
}

#[test]
fn regress_example_scenarios() {
    // One thread per scenario (each run is single-threaded).
    let got: Vec<String> = std::thread::scope(|sc| {
        let hs: Vec<_> = SCENARIOS
            .iter()
            .map(|(n, f)| sc.spawn(move || lines(n, f)))
            .collect();
        hs.into_iter()
            .flat_map(|h| h.join().expect("scenario run"))
            .collect()
    });
    let text = format!(
        "# nadir regression record: key metrics of the example scenarios (5 significant digits).\n\
         # Regenerate with NADIR_REGRESS_UPDATE=1 cargo test -p nadir-sim --test regress, and give the reason in the commit.\n{}\n",
        got.join("\n")
    );
    if std::env::var_os("NADIR_REGRESS_UPDATE").is_some() {
        std::fs::create_dir_all(record_path().parent().unwrap()).unwrap();
        std::fs::write(record_path(), &text).unwrap();
        eprintln!("regress: record rewritten ({} lines)", got.len());
        return;
    }
    let want = std::fs::read_to_string(record_path()).expect("the committed record");
    let want: Vec<&str> = want.lines().filter(|l| !l.starts_with('#')).collect();
    let moved: Vec<String> = got
        .iter()
        .zip(&want)
        .filter(|(g, w)| g.as_str() != **w)
        .map(|(g, w)| format!("  record: {w}\n  now:    {g}"))
        .collect();
    assert!(
        moved.is_empty() && got.len() == want.len(),
        "{} of {} recorded metrics moved ({} lines now, {} recorded):\n{}\n\
         If the change is intended, regenerate the record with \
         NADIR_REGRESS_UPDATE=1 cargo test -p nadir-sim --test regress \
         and commit it with the reason.",
        moved.len(),
        want.len(),
        got.len(),
        want.len(),
        moved.join("\n")
    );
}
