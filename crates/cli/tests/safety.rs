//! The reproductions of the data-safety issue ("the tool never loses a
//! user's file, never panics, and says what it will cost"), each now a
//! test of the `nadir` binary. Oracle: the file system before and after,
//! the exit status and the one error line.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// A short run (0.2 orbit, filter in the loop from 300 s, metrics from 600 s).
const SHORT: [&str; 6] = [
    "--set",
    "duration.orbits=0.2",
    "--set",
    "output.steady_state_start_s=600",
    "--set",
    "control.filter_in_loop_after_s=300",
];

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_nadir"))
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("nadir-safety-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn nadir(dir: &Path, args: &[&str]) -> Output {
    bin().current_dir(dir).args(args).output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Exit 2 with one error line containing every `needle`.
fn refused(o: &Output, needles: &[&str]) {
    let e = stderr(o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert_eq!(e.trim_end().lines().count(), 1, "one line: {e}");
    assert!(e.starts_with("error: "), "{e}");
    for n in needles {
        assert!(e.contains(n), "`{n}` missing from: {e}");
    }
}

/// Every file under `d` (relative path → bytes), folders as empty entries;
/// the lock file's text (its holder's process id) is left out.
fn tree(d: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![d.to_path_buf()];
    while let Some(p) = stack.pop() {
        for e in std::fs::read_dir(&p).unwrap().flatten() {
            let rel = e.path().strip_prefix(d).unwrap().display().to_string();
            if e.file_type().unwrap().is_dir() {
                out.insert(format!("{rel}/"), Vec::new());
                stack.push(e.path());
            } else if rel.ends_with(".nadir.lock") {
                out.insert(rel, Vec::new());
            } else {
                out.insert(rel, std::fs::read(e.path()).unwrap());
            }
        }
    }
    out
}

fn project(d: &Path) {
    std::fs::create_dir_all(d.join("src")).unwrap();
    std::fs::write(d.join("summary.json"), b"{\"mine\": true}").unwrap();
    std::fs::write(d.join("src/lib.rs"), b"fn main() {}").unwrap();
    std::fs::write(d.join("notes.ipynb"), b"{}").unwrap();
}

#[test]
fn repro_a_project_folder_with_a_summary_json_is_never_deleted() {
    let d = scratch("project");
    let p = d.join("proj");
    project(&p);
    let before = tree(&d);
    let mut args = vec!["run", "--out", "proj"];
    args.extend(SHORT);
    refused(
        &nadir(&d, &args),
        &["proj", "nadir did not write", "--force"],
    );
    assert_eq!(tree(&d), before);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn repro_mc_never_deletes_a_thesis() {
    let d = scratch("thesis");
    let p = d.join("paper");
    std::fs::create_dir_all(p.join("figs")).unwrap();
    std::fs::write(p.join("thesis.tex"), b"\\begin{document}").unwrap();
    std::fs::write(p.join("figs/f.pdf"), b"%PDF").unwrap();
    std::fs::write(p.join("mc_summary.json"), b"{}").unwrap();
    let before = tree(&d);
    let mut args = vec!["mc", "--runs", "2", "--out", "paper"];
    args.extend(SHORT);
    refused(&nadir(&d, &args), &["thesis.tex", "figs/"]);
    assert_eq!(tree(&d), before);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn repro_out_dot_leaves_the_current_folder_as_it_was() {
    let d = scratch("dot");
    project(&d);
    let before = tree(&d);
    let mut args = vec!["run", "--out", "."];
    args.extend(SHORT);
    refused(&nadir(&d, &args), &["nadir did not write"]);
    assert_eq!(tree(&d), before);
    // In an empty folder, `--out .` writes there.
    let e = d.join("empty");
    std::fs::create_dir_all(&e).unwrap();
    let mut args = vec!["run", "--out", ".", "--no-figures", "--no-compare"];
    args.extend(SHORT);
    let o = nadir(&e, &args);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(e.join("summary.json").is_file());
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn repro_an_interval_that_rounds_to_zero_is_an_error_not_a_panic() {
    let d = scratch("zero");
    let o = nadir(
        &d,
        &[
            "run",
            "--out",
            "a/b/o",
            "--set",
            "duration.orbits=1e-7",
            "--set",
            "output.interval_s=4e-10",
            "--set",
            "output.steady_state_start_s=0",
        ],
    );
    // The first key out of range is the duration (0.6 ms of run).
    refused(&o, &["duration.orbits", "1e-7", "one second"]);
    assert!(!d.join("a").exists(), "no parent folders left behind");
    let o = nadir(
        &d,
        &["run", "--out", "a/b/o", "--set", "output.interval_s=4e-10"],
    );
    refused(&o, &["output.interval_s", "4e-10", "gyro.period_ms"]);
    assert!(!d.join("a").exists());
    let o = nadir(&d, &["run", "--out", "o", "--set", "gyro.period_ms=1e-7"]);
    refused(&o, &["gyro.period_ms", "1e-7", "1 ns"]);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn repro_outsized_runs_state_their_cost_and_stop_without_yes() {
    let d = scratch("cost");
    let t0 = Instant::now();
    let o = nadir(&d, &["run", "--out", "o", "--set", "gyro.period_ms=1e-6"]);
    refused(&o, &["estimated", "days", "--yes", "nothing was run"]);
    let o = nadir(
        &d,
        &[
            "run",
            "--out",
            "o",
            "--set",
            "orbit.semi_major_axis_km=100000",
            "--set",
            "orbit.nodal_period_s=314700",
            "--set",
            "duration.orbits=1000",
        ],
    );
    refused(&o, &["estimated", "min", "--yes"]);
    // A Monte Carlo multiplies: 100 000 runs of the paper's scenario.
    let o = nadir(&d, &["mc", "--runs", "100000", "--out", "m"]);
    refused(&o, &["estimated", "100000 runs", "--yes"]);
    assert!(t0.elapsed() < Duration::from_secs(20), "refused at once");
    assert_eq!(std::fs::read_dir(&d).unwrap().count(), 0, "nothing created");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn repro_huge_and_endless_inputs_are_refused_before_parsing() {
    let d = scratch("size");
    let big = vec![b'a'; 50_000_000];
    std::fs::write(d.join("big.toml"), &big).unwrap();
    drop(big);
    let o = nadir(&d, &["run", "big.toml", "--out", "o"]);
    refused(&o, &["big.toml", "10 MB", "before parsing"]);
    assert!(
        o.stderr.len() < 400,
        "short message: {} bytes",
        o.stderr.len()
    );
    let o = nadir(&d, &["run", "/dev/zero", "--out", "o"]);
    refused(&o, &["/dev/zero", "a device", "regular TOML file"]);
    // A named pipe with no writer: refused at once, not waited on for ever.
    let fifo = d.join("pipe.toml");
    let made = std::process::Command::new("mkfifo").arg(&fifo).status();
    assert!(made.map(|s| s.success()).unwrap_or(false), "mkfifo");
    let o = nadir(&d, &["run", "pipe.toml", "--out", "o"]);
    refused(&o, &["pipe.toml", "FIFO"]);
    let o = nadir(&d, &["run", ".", "--out", "o"]);
    refused(&o, &["a folder"]);
    // A long bad line under the limit: its message is clipped.
    let line = format!("seed = {}\n", "9".repeat(1_000_000));
    std::fs::write(d.join("long.toml"), line).unwrap();
    let o = nadir(&d, &["run", "long.toml", "--out", "o"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(o.stderr.len() < 1200, "clipped: {} bytes", o.stderr.len());
    assert!(!d.join("o").exists());
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn repro_small_ones() {
    let d = scratch("small");
    // A repeated key, a line break in a value, a seed beyond 2^63.
    refused(
        &nadir(&d, &["run", "--set", "seed=1", "--set", "seed=2"]),
        &["seed", "already set"],
    );
    refused(
        &nadir(&d, &["run", "--set", "seed=1\nduration.orbits=2"]),
        &["line break"],
    );
    refused(
        &nadir(&d, &["run", "--set", "seed=9223372036854775808"]),
        &["seed", "9223372036854775808", "64-bit"],
    );
    // A bad --out exits 2 for both commands.
    std::fs::write(d.join("file"), b"x").unwrap();
    refused(
        &nadir(&d, &["run", "--out", "file"]),
        &["file", "not a directory"],
    );
    refused(
        &nadir(&d, &["mc", "--out", "file"]),
        &["file", "not a directory"],
    );
    // A 250-character folder name works; --no-figures leaves no figures/.
    let long = "o".repeat(250);
    let mut args = vec![
        "run",
        "--out",
        long.as_str(),
        "--no-figures",
        "--no-compare",
    ];
    args.extend(SHORT);
    let o = nadir(&d, &args);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = d.join(&long);
    assert!(out.join("summary.json").is_file());
    assert!(!out.join("figures").exists());
    let names: Vec<String> = tree(&d).into_keys().collect();
    assert!(
        names
            .iter()
            .all(|n| !n.contains(".nadir-tmp") && !n.contains("partial")),
        "{names:?}"
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn repro_parallel_runs_into_one_folder_are_refused_not_mixed() {
    let d = scratch("parallel");
    let mut args = vec!["run", "--out", "o", "--no-figures"];
    args.extend(SHORT);
    let kids: Vec<_> = (0..4)
        .map(|k| {
            let seed = format!("seed={k}");
            bin()
                .current_dir(&d)
                .args(&args)
                .args(["--set", &seed])
                .stdout(Stdio::null())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    let outs: Vec<Output> = kids
        .into_iter()
        .map(|k| k.wait_with_output().unwrap())
        .collect();
    let mut winners = Vec::new();
    for (k, o) in outs.iter().enumerate() {
        match o.status.code() {
            Some(0) => winners.push(k),
            Some(2) => assert!(
                stderr(o).contains("in use by another nadir"),
                "{}",
                stderr(o)
            ),
            c => panic!("run {k}: exit {c:?}: {}", stderr(o)),
        }
    }
    assert!(!winners.is_empty());
    // The folder holds one complete run, whose seed is a winner's.
    let m: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.join("o/nadir-manifest.json")).unwrap()).unwrap();
    assert_eq!(m["complete"], true);
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.join("o/summary.json")).unwrap()).unwrap();
    let seed = s["seed"].as_u64().unwrap() as usize;
    assert!(winners.contains(&seed), "seed {seed}, winners {winners:?}");
    // Every writer has ended: nobody holds the lock.
    let f = std::fs::File::open(d.join("o/.nadir.lock")).unwrap();
    f.try_lock().expect("the lock is free");
    let _ = std::fs::remove_dir_all(&d);
}

/// Start `args`, wait until it has run for `after`, send `signal`, wait.
fn interrupt(dir: &Path, args: &[&str], after: Duration, signal: &str) -> Output {
    let child = bin()
        .current_dir(dir)
        .args(args)
        .env("NADIR_PROGRESS_S", "0.2")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(after);
    let pid = child.id().to_string();
    let k = Command::new("kill").args([signal, &pid]).status().unwrap();
    assert!(k.success());
    child.wait_with_output().unwrap()
}

/// Start `nadir args`, send `signal` as soon as `ready()` holds (polled every 5 ms, at most
/// 60 s), and collect it.
fn interrupt_when(dir: &Path, args: &[&str], signal: &str, ready: impl Fn() -> bool) -> Output {
    let child = bin()
        .current_dir(dir)
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = std::time::Instant::now();
    while !ready() && t0.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(5));
    }
    let pid = child.id().to_string();
    let k = Command::new("kill").args([signal, &pid]).status().unwrap();
    assert!(k.success());
    child.wait_with_output().unwrap()
}

#[test]
fn repro_an_interrupted_run_leaves_the_previous_results_and_no_temporaries() {
    let d = scratch("sigint");
    let mut first = vec!["run", "--out", "o", "--no-compare"];
    first.extend(SHORT);
    assert!(nadir(&d, &first).status.success());
    let before = tree(&d);
    // 40 orbits take several seconds; interrupted after one.
    let long = [
        "run",
        "--out",
        "o",
        "--set",
        "duration.orbits=40",
        "--no-compare",
    ];
    for (signal, code) in [("-INT", 130), ("-TERM", 143)] {
        let o = interrupt(&d, &long, Duration::from_millis(1200), signal);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(code), "{e}");
        assert!(e.contains("interrupted"), "{e}");
        // Progress lines on stderr without a terminal.
        assert!(e.contains("% ("), "progress lines: {e}");
        assert_eq!(tree(&d), before, "{signal}");
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn repro_an_interrupted_mc_resumes_to_the_uninterrupted_summary() {
    let d = scratch("mcresume");
    // 8 runs of 1.5 orbits on one thread: about 0.1 s each.
    let base = [
        "mc",
        "--runs",
        "8",
        "--jobs",
        "1",
        "--set",
        "duration.orbits=1.5",
        "--set",
        "output.steady_state_start_s=6000",
        "--set",
        "control.filter_in_loop_after_s=3000",
    ];
    let mut whole = base.to_vec();
    whole.extend(["--out", "whole"]);
    assert!(nadir(&d, &whole).status.success());
    let mut cut = base.to_vec();
    cut.extend(["--out", "cut"]);
    // Interrupted once the first run is recorded (a fixed delay interrupted before any run on
    // a loaded machine, and a campaign with no record is not an interrupted one).
    let journal = d.join("cut/mc_records.jsonl");
    let o = interrupt_when(&d, &cut, "-INT", || {
        std::fs::read_to_string(&journal).is_ok_and(|t| t.lines().count() >= 2)
    });
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    assert!(stderr(&o).contains("--resume"), "{}", stderr(&o));
    assert!(!d.join("cut/mc_summary.json").exists());
    let recorded = std::fs::read_to_string(d.join("cut/mc_records.jsonl"))
        .unwrap()
        .lines()
        .count()
        - 1;
    eprintln!("interrupted after {recorded} of 8 runs");
    assert!(recorded < 8, "interrupted before the end ({recorded} runs)");
    // Without --resume: refused; with it, the uninterrupted summary.
    refused(&nadir(&d, &cut), &["interrupted campaign", "--resume"]);
    cut.push("--resume");
    let o = nadir(&d, &cut);
    assert!(o.status.success(), "{}", stderr(&o));
    let numbers = |dir: &str| {
        let mut v: serde_json::Value =
            serde_json::from_slice(&std::fs::read(d.join(dir).join("mc_summary.json")).unwrap())
                .unwrap();
        let o = v.as_object_mut().unwrap();
        o.remove("timing");
        for r in o["per_run"].as_array_mut().unwrap() {
            r.as_object_mut().unwrap().remove("wall_time_s");
        }
        v
    };
    assert_eq!(numbers("cut"), numbers("whole"));
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_closed_output_pipe_is_no_panic() {
    // `nadir run … 2>&1 | head -1`: stdout and stderr closed after the first line.
    let d = scratch("pipe");
    let mut child = bin()
        .current_dir(&d)
        .args([
            "run",
            "--out",
            "o",
            "--no-figures",
            "--no-compare",
            "--set",
            "duration.orbits=3",
        ])
        .env("NADIR_PROGRESS_S", "0")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    drop(child.stderr.take());
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(0), "no panic (101)");
    assert!(
        d.join("o/summary.json").is_file(),
        "the run's outputs are written"
    );
    let _ = std::fs::remove_dir_all(&d);
}
