//! Peak memory of `nadir run` (the process's maximum resident set size, from
//! GNU time's `%M`): it does not grow with the run's duration.
//!
//! * always on: 3 vs 15 orbits without figures and comparison run (the
//!   time series and events stream to their files): within 2 MB of each
//!   other (the build that kept the whole series grew by 4.3 MB, 1,825 vs
//!   9,122 rows of 584 bytes);
//! * ignored (slow, ~10 s of loop on 2 cores; run with
//!   `cargo test --release -p nadir --test memory -- --ignored`): the full
//!   150-orbit run — comparison run, figures and report included — peaks at
//!   64 MB or less (it was 138 MB when the series was kept).
//!
//! Needs `/usr/bin/time` (GNU time); without it the tests say so and pass.

use std::path::PathBuf;
use std::process::Command;

const GNU_TIME: &str = "/usr/bin/time";

/// Peak RSS (KiB) of `nadir run --out <tmp> <args…>`, `None` without GNU time.
fn peak_rss_kib(name: &str, args: &[&str]) -> Option<u64> {
    if !std::path::Path::new(GNU_TIME).is_file() {
        eprintln!("{GNU_TIME} not found: peak RSS not measured");
        return None;
    }
    let out: PathBuf =
        std::env::temp_dir().join(format!("nadir-mem-{}-{name}", std::process::id()));
    let o = Command::new(GNU_TIME)
        .args([
            "-f",
            "peak_rss_kib=%M",
            env!("CARGO_BIN_EXE_nadir"),
            "run",
            "--out",
        ])
        .arg(&out)
        .args(args)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{name}: {err}");
    let _ = std::fs::remove_dir_all(&out);
    let kib = err
        .lines()
        .find_map(|l| l.strip_prefix("peak_rss_kib="))
        .and_then(|v| v.trim().parse().ok())
        .unwrap_or_else(|| panic!("no peak RSS in: {err}"));
    eprintln!("{name}: peak RSS {kib} KiB");
    Some(kib)
}

#[test]
fn peak_rss_does_not_grow_with_the_duration() {
    let run = |orbits: &str| {
        let set = format!("duration.orbits={orbits}");
        peak_rss_kib(
            &format!("{orbits}orbits"),
            &[
                "--set",
                &set,
                "--set",
                "output.steady_state_start_s=1000",
                "--no-compare",
                "--no-figures",
            ],
        )
    };
    let (Some(short), Some(long)) = (run("3"), run("15")) else {
        return;
    };
    assert!(
        long < short + 2048,
        "15 orbits {long} KiB vs 3 orbits {short} KiB: grows with the duration"
    );
}

#[test]
#[ignore = "slow: a 150-orbit run with its comparison run and figures"]
fn peak_rss_of_150_orbits_is_at_most_64_mb() {
    if let Some(kib) = peak_rss_kib("150orbits", &["--set", "duration.orbits=150"]) {
        assert!(kib * 1024 <= 64_000_000, "{kib} KiB");
    }
}
