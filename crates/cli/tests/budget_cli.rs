//! `nadir budget` from the command line: bad input (options, dispersions)
//! names what is wrong, exits 2 and writes nothing; a small budget writes
//! budget.json, budget.csv, its figure and report.html into a folder nadir
//! owns.

use std::path::PathBuf;
use std::process::Command;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("nadir-budget-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn nadir(d: &PathBuf, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_nadir"))
        .current_dir(d)
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn bad_budget_input_names_it_and_writes_nothing() {
    let d = tmp("bad");
    std::fs::write(
        d.join("neg.toml"),
        "[dispersions]\n\"earth_sensor.roll.bias_deg\" = { normal_3sigma = -0.1 }\n",
    )
    .unwrap();
    std::fs::write(
        d.join("unknown.toml"),
        "[dispersions]\n\"earth_sensor.roll.bais_deg\" = { normal_3sigma = 0.1 }\n",
    )
    .unwrap();
    std::fs::write(
        d.join("order.toml"),
        "[dispersions]\n\"sps.latency_ms\" = { uniform = [200.0, 100.0] }\n",
    )
    .unwrap();
    for (args, needle) in [
        (&["budget", "neg.toml"][..], "normal_3sigma` = -0.1"),
        (&["budget", "unknown.toml"], "earth_sensor.roll.bais_deg"),
        (&["budget", "order.toml"], "LOWER < UPPER"),
        (&["budget", "--runs", "0"], "--runs"),
        (&["budget", "--headline-runs", "x"], "--headline-runs"),
    ] {
        let o = nadir(&d, &[args, &["--out", "b"]].concat());
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {e}");
        assert!(e.contains(needle), "{args:?}: `{needle}` not in {e}");
        assert!(!d.join("b").exists(), "{args:?} wrote its folder");
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_small_budget_writes_its_table() {
    let d = tmp("small");
    std::fs::write(
        d.join("s.toml"),
        "[duration]\norbits = 0.3\n[earth_sensor.pitch]\nbias_deg = 0.02\n\
         [dispersions]\n\"earth_sensor.pitch.bias_deg\" = { normal_3sigma = 0.01 }\n",
    )
    .unwrap();
    let o = nadir(&d, &["budget", "s.toml", "--runs", "2", "--out", "b"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("AKE") && out.contains("es_mount_bias"),
        "{out}"
    );
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.join("b/budget.json")).unwrap()).unwrap();
    let run: Vec<&str> = json["groups"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|g| g["run"] == true)
        .map(|g| g["id"].as_str().unwrap())
        .collect();
    assert_eq!(run, ["es_mount_bias"]);
    let csv = std::fs::read_to_string(d.join("b/budget.csv")).unwrap();
    // nominal, 10 groups, the sum, all sources; 5 indices; 3 axes; a header.
    assert_eq!(csv.lines().count(), 1 + 13 * 5 * 3, "{}", &csv[..200]);
    assert!(d.join("b/nadir-manifest.json").exists());
    let _ = std::fs::remove_dir_all(&d);
}

/// A small budget (0.3 orbits, 3 runs: intervals exist) writes its figure
/// (PNG and SVG naming the groups) and report.html with the table, whose
/// numbers are budget.json's; the manifest lists every file.
#[test]
fn a_small_budget_writes_its_figure_and_report() {
    let d = tmp("report");
    std::fs::write(
        d.join("s.toml"),
        "[duration]\norbits = 0.3\n[earth_sensor.roll]\nbias_deg = 0.01\n\
         [dispersions]\n\"earth_sensor.roll.bias_deg\" = { normal_3sigma = 0.01 }\n",
    )
    .unwrap();
    let o = nadir(&d, &["budget", "s.toml", "--runs", "3", "--out", "b"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let b = d.join("b");
    let png = std::fs::read(b.join("figures/budget_ake_ape.png")).unwrap();
    assert!(png.len() > 10_000 && png.starts_with(b"\x89PNG\r\n\x1a\n"));
    let svg = std::fs::read_to_string(b.join("figures/budget_ake_ape.svg")).unwrap();
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(b.join("budget.json")).unwrap()).unwrap();
    let html = std::fs::read_to_string(b.join("report.html")).unwrap();
    for g in json["groups"].as_array().unwrap() {
        let name = g["name"].as_str().unwrap();
        assert!(svg.contains(name), "`{name}` not in the SVG");
        assert!(html.contains(name), "`{name}` not in report.html");
    }
    for t in [
        "nominal floor",
        "handbook sum",
        "all sources",
        "0.02° claim",
    ] {
        assert!(svg.contains(t), "`{t}` not in the SVG");
    }
    // The group's roll AKE contribution and its interval, as budget.json has them.
    let row = json["rows"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["variant"] == "es_mount_bias" && r["index"] == "AKE" && r["axis"] == "roll_x")
        .unwrap();
    let c = row["contribution"][2].as_f64().unwrap();
    let ci = row["contribution_ci95"].as_array().unwrap();
    assert!(c > 0.005, "{row}");
    let roll =
        &html[html.find("<h3>roll (x)</h3>").unwrap()..html.find("<h3>pitch (y)</h3>").unwrap()];
    let tr = roll
        .lines()
        .find(|l| l.contains("earth-sensor mounting and bias"))
        .unwrap();
    let num = nadir_sim::outputs::report::num;
    for v in [c, ci[0].as_f64().unwrap(), ci[1].as_f64().unwrap()] {
        assert!(tr.contains(&num(v)), "{} not in {tr}", num(v));
    }
    assert!(
        html.contains("data:image/png;base64,iVBORw0KGgo"),
        "the figure is embedded"
    );
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(b.join("nadir-manifest.json")).unwrap()).unwrap();
    for f in [
        "budget.json",
        "budget.csv",
        "report.html",
        "figures/budget_ake_ape.png",
        "figures/budget_ake_ape.svg",
    ] {
        assert!(
            manifest["files"][f].is_object(),
            "manifest lacks {f}: {manifest}"
        );
    }
    let _ = std::fs::remove_dir_all(&d);
}
