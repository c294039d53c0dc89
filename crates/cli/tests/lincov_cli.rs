//! `nadir lincov` and `nadir budget --method lincov` from the command line:
//! a short analysis writes its files into a folder nadir owns; a scenario
//! LinCov does not model is refused with exit status 2, naming the feature,
//! and writes nothing.

use std::path::{Path, PathBuf};
use std::process::Command;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("nadir-lincov-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn nadir(d: &Path, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_nadir"))
        .current_dir(d)
        .args(args)
        .output()
        .unwrap()
}

fn scenario(name: &str) -> String {
    format!("{}/../../scenarios/{name}", env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn lincov_and_the_lincov_budget_write_their_files() {
    let d = tmp("ok");
    let o = nadir(
        &d,
        &[
            "lincov",
            &scenario("paper.toml"),
            "--set",
            "duration.orbits=0.3",
            "--out",
            "lc",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("knowledge_error_deg"), "{out}");
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.join("lc/lincov.json")).unwrap()).unwrap();
    assert_eq!(json["steady"][0][0], "knowledge_error_deg");
    let csv = std::fs::read_to_string(d.join("lc/lincov_envelopes.csv")).unwrap();
    assert!(
        csv.starts_with("t_s,knowledge_error_mean_roll_x_deg,knowledge_error_3sigma_roll_x_deg")
    );
    let o = nadir(
        &d,
        &[
            "budget",
            &scenario("realistic.toml"),
            "--method",
            "lincov",
            "--set",
            "duration.orbits=0.3",
            "--out",
            "b",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let b: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.join("b/budget.json")).unwrap()).unwrap();
    assert_eq!(b["method"], "lincov");
    for f in [
        "budget.csv",
        "report.html",
        "lincov_envelopes.csv",
        "figures/budget_ake_ape.png",
    ] {
        assert!(d.join("b").join(f).exists(), "{f}");
    }
}

#[test]
fn a_scenario_lincov_does_not_model_is_refused() {
    let d = tmp("refused");
    let o = nadir(
        &d,
        &[
            "lincov",
            &scenario("conical_earth_sensor.toml"),
            "--out",
            "x",
        ],
    );
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("conical-scan earth sensor"), "{err}");
    assert!(!d.join("x").exists(), "nothing written");
}

/// SPS fixes further apart than the flight software's SPS timeout (it falls
/// back to SPS-denied between them: an outage every interval), also where a
/// dispersion takes them there, and SPS noise the fix gate would cut are
/// refused, naming the key and its value.
#[test]
fn sps_fixes_slower_than_the_timeout_are_refused() {
    let d = tmp("refused-sps");
    let o = nadir(&d, &["lincov", "--set", "sps.rate_hz=0.1", "--out", "x"]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("sps.rate_hz = 0.1") && err.contains("timeout"),
        "{err}"
    );
    assert!(!d.join("x").exists(), "nothing written");
    // A latency its dispersion takes past the timeout, and noise within 3σ of the fix gate.
    std::fs::write(
        d.join("lat.toml"),
        "[dispersions]\n\"sps.latency_ms\" = { choice = [100.0, 9500.0] }\n",
    )
    .unwrap();
    let o = nadir(&d, &["lincov", "lat.toml", "--out", "y"]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("sps.latency_ms = 9500 (the largest its [dispersions] allow)"),
        "{err}"
    );
    let o = nadir(
        &d,
        &["lincov", "--set", "sps.velocity_noise_m_s=5", "--out", "z"],
    );
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("sps.velocity_noise_m_s = 5") && err.contains("fix gate"),
        "{err}"
    );
    assert!(
        !d.join("y").exists() && !d.join("z").exists(),
        "nothing written"
    );
}
