//! The `nadir` binary: bad input gives one error naming the key path, a
//! non-zero exit status and no output directory; good input writes every
//! output file. Oracle: the key we broke, and the file system afterwards.

use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_nadir"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("nadir-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Nothing but the scenario file is left in `dir` (no output, no partial directory).
fn only_scenario_left(dir: &Path) {
    let names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        names.iter().all(|n| n == "s.toml"),
        "left behind: {names:?}"
    );
}

fn bad_run(name: &str, toml: &str, sets: &[&str], key: &str) {
    let d = tmp(name);
    std::fs::write(d.join("s.toml"), toml).unwrap();
    let mut c = bin();
    c.current_dir(&d).args(["run", "s.toml", "--out", "out"]);
    for s in sets {
        c.args(["--set", s]);
    }
    let o = c.output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{name}: should fail");
    assert_eq!(o.status.code(), Some(2), "{name}: {err}");
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "{name}: one error line, got: {err}"
    );
    assert!(err.starts_with("error: "), "{err}");
    assert!(
        err.contains(key),
        "{name}: error should name `{key}`: {err}"
    );
    only_scenario_left(&d);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn malformed_toml_fails_cleanly() {
    bad_run("malformed", "seed = 1\n[orbit\n", &[], "line 2");
}

#[test]
fn unknown_key_fails_cleanly() {
    bad_run(
        "unknown",
        "[sps]\nrate_hertz = 1.0\n",
        &[],
        "sps.rate_hertz",
    );
}

#[test]
fn wrong_type_fails_cleanly() {
    bad_run("type", "[wheels]\ncount = \"three\"\n", &[], "wheels.count");
}

#[test]
fn out_of_range_fails_cleanly() {
    bad_run(
        "range",
        "[earth_sensor]\nrate_hz = -4.0\n",
        &[],
        "earth_sensor.rate_hz",
    );
}

#[test]
fn bad_set_fails_cleanly() {
    bad_run(
        "set",
        "",
        &["gyro.quantization_deg=0"],
        "gyro.quantization_deg",
    );
    bad_run("set2", "", &["control.nonsense=1"], "control.nonsense");
}

#[test]
fn parquet_format_writes_timeseries_parquet() {
    let d = tmp("parquet");
    std::fs::write(
        d.join("s.toml"),
        "[duration]\norbits = 0.05\n[output]\nsteady_state_start_s = 100.0\n",
    )
    .unwrap();
    let o = bin()
        .current_dir(&d)
        .args([
            "run",
            "s.toml",
            "--out",
            "out",
            "--format",
            "parquet",
            "--no-compare",
            "--no-figures",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let b = std::fs::read(d.join("out").join("timeseries.parquet")).unwrap();
    assert_eq!(&b[..4], b"PAR1");
    assert_eq!(&b[b.len() - 4..], b"PAR1");
    assert!(!d.join("out").join("timeseries.csv").exists());
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn bad_format_is_rejected_by_the_parser() {
    let d = tmp("format");
    std::fs::write(d.join("s.toml"), "").unwrap();
    let o = bin()
        .current_dir(&d)
        .args(["run", "s.toml", "--out", "out", "--format", "hdf5"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    only_scenario_left(&d);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn scenario_show_prints_the_paper_scenario() {
    let o = bin().args(["scenario", "show"]).output().unwrap();
    assert!(o.status.success());
    let text = String::from_utf8(o.stdout).unwrap();
    assert_eq!(text, nadir_sim::scenario::PAPER_TOML);
    // And it parses back.
    assert!(nadir_sim::scenario::build(Some((&text, "shown")), &[]).is_ok());
    let o = bin()
        .args(["scenario", "show", "--set", "seed=5"])
        .output()
        .unwrap();
    assert!(String::from_utf8(o.stdout).unwrap().contains("seed = 5"));
}

/// Scenario files merge in order: a later file's key wins, the earlier file's other keys stay,
/// and `--set` comes last.
#[test]
fn scenario_files_merge_in_order() {
    let d = tmp("layers");
    std::fs::write(
        d.join("a.toml"),
        "seed = 11\n[filter]\ngate_es_nis = 30.0\n",
    )
    .unwrap();
    std::fs::write(d.join("b.toml"), "[filter]\ngate_es_nis = 40.0\n").unwrap();
    let show = |args: &[&str]| {
        let o = bin().current_dir(&d).args(args).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8(o.stdout).unwrap()
    };
    let ab = show(&["scenario", "show", "a.toml", "b.toml"]);
    assert!(
        ab.contains("seed = 11") && ab.contains("gate_es_nis = 40.0"),
        "{ab}"
    );
    let ba = show(&["scenario", "show", "b.toml", "a.toml"]);
    assert!(ba.contains("gate_es_nis = 30.0"), "{ba}");
    let set = show(&[
        "scenario",
        "show",
        "a.toml",
        "b.toml",
        "--set",
        "filter.gate_es_nis=50",
    ]);
    assert!(set.contains("gate_es_nis = 50"), "{set}");
    // A bad key in the second file is named with that file.
    std::fs::write(d.join("c.toml"), "[filter]\nes_gm_sigma_deg = -1.0\n").unwrap();
    let o = bin()
        .current_dir(&d)
        .args(["scenario", "show", "a.toml", "c.toml"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("filter.es_gm_sigma_deg") && err.contains("set in `c.toml`"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn short_run_writes_every_output() {
    let d = tmp("short");
    std::fs::write(
        d.join("s.toml"),
        "[duration]\norbits = 0.2\n[output]\nsteady_state_start_s = 600.0\n",
    )
    .unwrap();
    let o = bin()
        .current_dir(&d)
        .args([
            "run",
            "s.toml",
            "--out",
            "out",
            "--set",
            "control.filter_in_loop_after_s=300",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = d.join("out");
    for f in [
        "summary.json",
        "timeseries.csv",
        "events.csv",
        "report.html",
    ] {
        assert!(out.join(f).metadata().unwrap().len() > 0, "{f}");
    }
    for n in 5..=11 {
        let stem = std::fs::read_dir(out.join("figures"))
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .find(|s| s.starts_with(&format!("fig{n:02}_")) && s.ends_with(".png"))
            .unwrap_or_else(|| panic!("figure {n} missing"));
        let png = std::fs::read(out.join("figures").join(&stem)).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{stem}");
        assert!(out
            .join("figures")
            .join(stem.replace(".png", ".svg"))
            .is_file());
    }
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains("data:image/png;base64,") && !html.contains("src=\"http"));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert!(json["claims"].as_array().unwrap().len() >= 14);
    assert!(json["wall_time_s"].as_f64().unwrap() > 0.0);
    // Re-running into the same directory replaces it; no partial directory is left.
    let o = bin()
        .current_dir(&d)
        .args([
            "run",
            "s.toml",
            "--out",
            "out",
            "--no-compare",
            "--no-figures",
        ])
        .output()
        .unwrap();
    assert!(o.status.success());
    let left: Vec<String> = std::fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(left.iter().all(|n| n == "s.toml" || n == "out"), "{left:?}");
    // A directory that is not a nadir output is never replaced.
    std::fs::create_dir_all(d.join("mine")).unwrap();
    std::fs::write(d.join("mine").join("keep.txt"), "x").unwrap();
    let o = bin()
        .current_dir(&d)
        .args(["run", "s.toml", "--out", "mine", "--no-compare"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(d.join("mine").join("keep.txt").is_file());
    let _ = std::fs::remove_dir_all(&d);
}

/// Short runs just work: the duration-dependent times are "auto" in the
/// embedded scenario, and summary.json states the windows used.
#[test]
fn one_and_three_orbit_runs_succeed_with_windows_from_the_duration() {
    for (orbits, ss, fil) in [("1", 2667.0, 2000.0), ("3", 8000.0, 6000.0)] {
        let d = tmp(&format!("orbits{orbits}"));
        let o = bin()
            .current_dir(&d)
            .args(["run", "--out", "o", "--no-figures", "--no-compare"])
            .args(["--set", &format!("duration.orbits={orbits}")])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(d.join("o/summary.json")).unwrap())
                .unwrap();
        let w = &json["windows"];
        assert_eq!(w["steady_state_start_s"], ss, "{w}");
        assert_eq!(w["filter_in_loop_after_s"], fil, "{w}");
        assert_eq!(w["steady_state_start_from"], "auto");
        let _ = std::fs::remove_dir_all(&d);
    }
}

/// `nadir mc`'s table gives each claim's pass fraction with its
/// Clopper–Pearson interval and each mean ± its Student-t half-width, names
/// the methods, and states Wilks' 1109 runs when there are fewer; the
/// numbers are those of mc_summary.json.
#[test]
fn mc_table_shows_the_intervals_and_the_wilks_run_count() {
    let d = tmp("mcci");
    let o = bin()
        .current_dir(&d)
        .args([
            "mc",
            "--runs",
            "3",
            "--jobs",
            "1",
            "--out",
            "m",
            "--set",
            "duration.orbits=0.3",
            "--set",
            "output.steady_state_start_s=0",
            "--set",
            "control.filter_in_loop_after_s=1000",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8(o.stdout).unwrap();
    for s in [
        "95 % CI",
        "mean ± 95 %",
        "Clopper–Pearson",
        "Student-t",
        "Wilks:",
        "1109 runs",
    ] {
        assert!(out.contains(s), "{s} missing in:\n{out}");
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("m/mc_summary.json")).unwrap())
            .unwrap();
    assert_eq!(json["confidence"]["runs_for_wilks_9973_95"], 1109);
    let c = &json["claims"][0];
    let ci = c["pass_fraction_ci95"].as_array().unwrap();
    let shown = format!(
        "[{:.3}, {:.3}]",
        ci[0].as_f64().unwrap(),
        ci[1].as_f64().unwrap()
    );
    assert!(out.contains(&shown), "{shown} missing in:\n{out}");
    assert!(c["value"]["mean_ci95"].is_array() && c["value"]["p95_ci95"].is_null());
    assert!(c["value"]["ci_note"].as_str().unwrap().contains("59"));
    let _ = std::fs::remove_dir_all(&d);
}

/// A later file's dispersion of a key replaces the earlier one (not merged into a distribution
/// that is neither).
#[test]
fn a_later_files_dispersion_replaces_the_earlier_one() {
    let d = tmp("layer-disp");
    std::fs::write(
        d.join("a.toml"),
        "[dispersions]\n\"earth_sensor.roll.bias_deg\" = { normal_3sigma = 0.03 }\n",
    )
    .unwrap();
    std::fs::write(
        d.join("b.toml"),
        "[dispersions]\n\"earth_sensor.roll.bias_deg\" = { uniform = [0.0, 0.01] }\n",
    )
    .unwrap();
    let o = bin()
        .current_dir(&d)
        .args(["scenario", "show", "a.toml", "b.toml"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(
        text.contains("uniform") && !text.contains("normal_3sigma"),
        "{text}"
    );
    let _ = std::fs::remove_dir_all(&d);
}

/// `nadir mc --shard K/N` writes only its runs' records; `nadir merge`
/// gives the unsharded campaign's table; a bad `--shard` and a missing
/// shard are bad input (exit 2) naming the option and the runs.
#[test]
fn shards_merge_through_the_cli() {
    let d = tmp("shards");
    let mc = |extra: &[&str]| {
        let mut c = bin();
        c.current_dir(&d).args([
            "mc",
            "--runs",
            "3",
            "--jobs",
            "1",
            "--set",
            "duration.orbits=0.2",
            "--set",
            "output.steady_state_start_s=0",
            "--set",
            "control.filter_in_loop_after_s=800",
        ]);
        c.args(extra).output().unwrap()
    };
    // A shard needs its own folder, and a merge its --out: neither falls back on nadir-mc/.
    let o = mc(&["--shard", "0/2"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("--shard") && err.contains("--out"), "{err}");
    assert!(!d.join("nadir-mc").exists());
    let o = bin()
        .current_dir(&d)
        .args(["merge", "s0"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--out"));
    let o = mc(&["--shard", "3/2", "--out", "bad"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("--shard") && err.contains("3/2"), "{err}");
    assert!(!d.join("bad").exists());
    for k in 0..2 {
        let o = mc(&["--shard", &format!("{k}/2"), "--out", &format!("s{k}")]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let out = String::from_utf8_lossy(&o.stdout);
        assert!(out.contains(&format!("shard {k}/2")), "{out}");
    }
    let o = bin()
        .current_dir(&d)
        .args(["merge", "s0", "--out", "m"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("runs 1..=2") && err.contains("shard 1/2"),
        "{err}"
    );
    let o = bin()
        .current_dir(&d)
        .args(["merge", "s0", "s1", "--out", "m"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("from 2 folders"));
    assert!(d.join("m/mc_summary.json").is_file() && d.join("m/mc_runs.csv").is_file());
}
