//! Sharded campaigns (`nadir mc --shard K/N`, `nadir merge`): the shards of
//! a campaign, merged, give the unsharded campaign's `mc_summary.json` and
//! `mc_runs.csv` apart from the timing fields (oracle: the unsharded
//! campaign, run by `nadir mc`'s own path); a shard rerun into a second
//! folder is kept once, a missing shard, a changed record and another
//! campaign's folder are refused by name.

use nadir_sim::mc::shard::{self, MergeOptions};
use nadir_sim::mc::{self, McOptions, Shard};
use nadir_sim::scenario::{self, Scenario};
use std::path::{Path, PathBuf};

fn tiny() -> Scenario {
    let sets = [
        "duration.orbits=0.2",
        "output.steady_state_start_s=900",
        "control.filter_in_loop_after_s=800",
    ]
    .map(String::from);
    scenario::build(None, &sets).expect("valid")
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("nadir-shard-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn go() -> bool {
    false
}

/// `mc_summary.json` without what depends on the machine (timing, wall times).
fn numbers(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("mc_summary.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let o = v.as_object_mut().unwrap();
    o.remove("timing");
    for r in o["per_run"].as_array_mut().unwrap() {
        r.as_object_mut().unwrap().remove("wall_time_s");
    }
    v
}

/// `mc_runs.csv` without its wall-time column.
fn runs_csv(dir: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(dir.join("mc_runs.csv")).unwrap();
    text.lines()
        .map(|l| {
            let mut f: Vec<&str> = l.split(',').collect();
            f.remove(2); // run, seed, wall_time_s, ...
            f.join(",")
        })
        .collect()
}

fn merge(dirs: &[PathBuf], out: PathBuf) -> Result<mc::McReport, mc::McError> {
    shard::merge_and_write(&MergeOptions {
        dirs: dirs.to_vec(),
        out_dir: out,
        force: false,
    })
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
    }
}

#[test]
fn sharded_campaign_merges_to_the_unsharded_summary() {
    let scn = tiny();
    let d = scratch("merge");
    let runs = 5;
    let mut o = McOptions::new(runs, 21, d.join("whole"));
    mc::run_and_write(&scn, &o, &|_| {}, &go).unwrap();

    // Three uneven shards: runs 0..1, 1..3, 3..5, on one and two threads.
    let mut shards = Vec::new();
    for k in 0..3 {
        o.out_dir = d.join(format!("shard{k}"));
        o.shard = Some(Shard { index: k, count: 3 });
        o.jobs = 1 + k % 2;
        let r = shard::run_shard_and_write(&scn, &o, &|_| {}, &go).unwrap();
        assert_eq!(r.runs, [0..1, 1..3, 3..5][k]);
        assert!(
            !o.out_dir.join("mc_summary.json").exists(),
            "a shard writes only records"
        );
        shards.push(o.out_dir.clone());
    }
    let r = merge(&shards, d.join("merged")).unwrap();
    assert_eq!(r.summary.runs, runs);
    assert_eq!(numbers(&d.join("merged")), numbers(&d.join("whole")));
    assert_eq!(runs_csv(&d.join("merged")), runs_csv(&d.join("whole")));

    // A shard rerun into a second folder: its runs are kept once, and said so.
    let again = d.join("shard1-again");
    o.out_dir = again.clone();
    o.shard = Some(Shard { index: 1, count: 3 });
    shard::run_shard_and_write(&scn, &o, &|_| {}, &go).unwrap();
    let mut with_dup = shards.clone();
    with_dup.push(again.clone());
    let r = merge(&with_dup, d.join("merged-dup")).unwrap();
    assert!(
        r.notes.iter().any(|n| n.contains("runs 1..=2")),
        "{:?}",
        r.notes
    );
    assert_eq!(numbers(&d.join("merged-dup")), numbers(&d.join("whole")));

    // A missing shard is named, with its runs.
    let e = merge(&[shards[0].clone(), shards[2].clone()], d.join("m2")).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("runs 1..=2") && msg.contains("shard 1/3"),
        "{msg}"
    );
    assert!(!d.join("m2").join("mc_summary.json").exists());

    // A record that differs from another folder's record of the same run is refused.
    let tampered = d.join("tampered");
    copy_dir(&again, &tampered);
    let j = tampered.join("mc_records.jsonl");
    let text = std::fs::read_to_string(&j).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let mut rec: serde_json::Value = serde_json::from_str(&lines[1]).unwrap();
    rec["run"]["nees_mean"] = serde_json::json!(123.0);
    lines[1] = rec.to_string();
    std::fs::write(&j, lines.join("\n") + "\n").unwrap();
    let mut bad = shards.clone();
    bad.push(tampered);
    let e = merge(&bad, d.join("m3")).unwrap_err();
    assert!(e.to_string().contains("different results"), "{e}");

    // Another campaign's folder (another seed base) is refused, naming what differs.
    o.seed_base = 22;
    o.out_dir = d.join("other");
    o.shard = Some(Shard { index: 1, count: 3 });
    shard::run_shard_and_write(&scn, &o, &|_| {}, &go).unwrap();
    let e = merge(&[shards[0].clone(), d.join("other")], d.join("m4")).unwrap_err();
    assert!(e.to_string().contains("--seed-base"), "{e}");

    // The output folder may not be one of the inputs; a folder without records is named.
    let e = merge(&shards, shards[0].clone()).unwrap_err();
    assert!(e.to_string().contains("--out"), "{e}");
    let e = merge(&[d.join("nowhere")], d.join("m5")).unwrap_err();
    assert!(e.to_string().contains("mc_records.jsonl"), "{e}");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn shard_option_is_checked() {
    for bad in ["3/3", "0/0", "1/6", "a/b", "1", "-1/2", "1/2/3"] {
        let e = Shard::parse(bad, 5).unwrap_err().to_string();
        assert!(
            e.contains("--shard") && e.contains("0 ..= N-1"),
            "{bad}: {e}"
        );
    }
    assert_eq!(
        Shard::parse(" 4/5 ", 5).unwrap(),
        Shard { index: 4, count: 5 }
    );
    // Every run is in exactly one shard, for any split.
    for runs in 1..40 {
        for count in 1..=runs {
            let mut seen = vec![0; runs];
            for index in 0..count {
                let r = Shard { index, count }.range(runs);
                assert!(!r.is_empty());
                for i in r {
                    seen[i] += 1;
                }
            }
            assert!(
                seen.iter().all(|&n| n == 1),
                "{runs} runs in {count} shards"
            );
        }
    }
}

#[test]
fn a_resumed_shard_keeps_its_records_and_refuses_another_shard() {
    let scn = tiny();
    let d = scratch("resume");
    let mut o = McOptions::new(4, 5, d.join("s"));
    o.shard = Some(Shard { index: 1, count: 2 });
    shard::run_shard_and_write(&scn, &o, &|_| {}, &go).unwrap();
    o.resume = true;
    let r = shard::run_shard_and_write(&scn, &o, &|_| {}, &go).unwrap();
    assert_eq!(r.resumed_runs, 2);
    o.shard = Some(Shard { index: 0, count: 2 });
    let e = shard::run_shard_and_write(&scn, &o, &|_| {}, &go).unwrap_err();
    assert!(e.to_string().contains("--shard 0/2"), "{e}");
    let _ = std::fs::remove_dir_all(&d);
}
