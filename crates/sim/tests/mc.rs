//! `nadir mc` as a library: a tiny Monte Carlo (4 runs of 0.3 orbit, filter in
//! the loop from 1000 s, metrics from t = 0) gives identical numbers with 1
//! and 2 threads (oracle: the single-threaded result), and each run equals a
//! single `runner::run` of the scenario built with `--set seed=<seed>`
//! (oracle: `nadir run`'s own path). The Wilson–Hilferty χ² bounds against
//! χ² quantiles computed with mpmath (oracle: the incomplete gamma function).
//! Every statistic's 95 % interval is the shared one of `nadir_sim::stats`
//! (itself checked against scipy in `val_stats.rs`).

use nadir_sim::mc::{self, McOptions, McRun};
use nadir_sim::metrics::summary::summarize;
use nadir_sim::run as runner;
use nadir_sim::scenario::{self, Scenario};
use nadir_sim::stats;

const SETS: [&str; 3] = [
    "duration.orbits=0.3",
    "output.steady_state_start_s=1200",
    "control.filter_in_loop_after_s=1000",
];

fn tiny(extra: &[String]) -> Scenario {
    let mut sets: Vec<String> = SETS.iter().map(|s| s.to_string()).collect();
    sets.extend(extra.iter().cloned());
    scenario::build(None, &sets).expect("valid")
}

fn opts(jobs: usize, seed_base: u64) -> McOptions {
    McOptions {
        jobs,
        ..McOptions::new(4, seed_base, std::env::temp_dir().join("unused"))
    }
}

/// Never stop.
fn go() -> bool {
    false
}

/// A fresh scratch folder.
fn scratch(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("nadir-mc-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `mc_summary.json` as JSON without the timing fields.
fn summary_file_numbers(dir: &std::path::Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("mc_summary.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let o = v.as_object_mut().unwrap();
    o.remove("timing");
    for r in o["per_run"].as_array_mut().unwrap() {
        r.as_object_mut().unwrap().remove("wall_time_s");
    }
    v
}

/// The summary as JSON without what legitimately depends on the machine
/// and the thread count (wall times).
fn numbers(s: &mc::McSummary) -> serde_json::Value {
    let mut v = serde_json::to_value(s).unwrap();
    let o = v.as_object_mut().unwrap();
    o.remove("timing");
    for r in o["per_run"].as_array_mut().unwrap() {
        r.as_object_mut().unwrap().remove("wall_time_s");
    }
    v
}

fn run_numbers(r: &McRun) -> serde_json::Value {
    let mut v = serde_json::to_value(r).unwrap();
    v.as_object_mut().unwrap().remove("wall_time_s");
    v
}

#[test]
fn mc_is_independent_of_threads_and_equals_single_runs() {
    let scn = tiny(&[]);
    let base = 7;
    let one = mc::run_mc(&scn, &opts(1, base), &|_| {}).unwrap();
    let two = mc::run_mc(&scn, &opts(2, base), &|_| {}).unwrap();
    assert_eq!(one.timing.jobs, 1);
    assert_eq!(two.timing.jobs, 2);
    assert_eq!(numbers(&one), numbers(&two), "1 vs 2 threads");
    assert_eq!(one.seeds, vec![7, 8, 9, 10]);
    assert_eq!(one.per_run.len(), 4);

    for (i, r) in one.per_run.iter().enumerate() {
        assert_eq!(r.run, i);
        let seed = base + i as u64;
        assert_eq!(r.seed, seed);
        // Exactly what `nadir run --set seed=<seed> --no-compare` computes.
        let single = tiny(&[format!("seed={seed}")]);
        let a = runner::run(&single, false, &mut runner::quiet).unwrap();
        let s = summarize(&single, &a, None);
        let expect = McRun::from_summary(i, &s);
        assert_eq!(run_numbers(r), run_numbers(&expect), "run {i}");
        assert!(r.nees_n > 1000 && r.es_nis_n > 1000, "samples {r:?}");
    }
    // Different seeds, different numbers.
    assert_ne!(
        one.per_run[0].p9973.estimation_error_deg,
        one.per_run[1].p9973.estimation_error_deg
    );

    // The no-compensation claim is skipped without --compare; every other is evaluated.
    let skipped: Vec<&str> = one
        .claims
        .iter()
        .filter(|c| c.verdict == "skipped")
        .map(|c| c.id.as_str())
        .collect();
    assert_eq!(
        skipped,
        vec!["pointing_degradation_without_orbit_rate_compensation"]
    );
    for c in &one.claims {
        if c.verdict != "skipped" {
            assert_eq!(c.runs_evaluated, 4, "{}", c.id);
            assert!(c.worst_run.is_some());
        }
    }

    // Statistics across runs are those of the per-run values.
    let v: Vec<f64> = one
        .per_run
        .iter()
        .map(|r| r.p9973.pointing_error_deg[1])
        .collect();
    let st = &one.across_runs.pointing_error_deg.pitch_y;
    assert_eq!(st.n, 4);
    assert!((st.mean - v.iter().sum::<f64>() / 4.0).abs() <= 1e-15 * st.mean.abs());
    assert_eq!(st.max, v.iter().cloned().fold(f64::MIN, f64::max));
    assert!(st.p95 <= st.max && st.p95 >= st.mean.min(st.max));

    // Each statistic carries its 95 % interval: Student-t around the mean;
    // 4 runs are too few for the interval of p95 (59) and for an upper
    // bound of the 99.73 % quantile (1109, Wilks), and the note says so.
    let [lo, hi] = st.ci.mean_ci95.unwrap();
    assert!(lo < st.mean && st.mean < hi);
    assert_eq!(st.ci.mean_ci95, stats::mean_ci(&v, 0.95));
    assert_eq!(st.ci.p95_ci95, None);
    assert!(st.ci.q9973_bounds95.unwrap()[1].is_none());
    let note = st.ci.ci_note.as_deref().unwrap();
    assert!(note.contains("59") && note.contains("1109"), "{note}");
    assert!((st.ci.max_bounds_quantile95.unwrap() - 0.05f64.powf(0.25)).abs() < 1e-12);
    assert_eq!(one.confidence.runs_for_wilks_9973_95, 1109);
    assert!(one.confidence.statement.contains("1109"));
    for c in one.claims.iter().filter(|c| c.runs_evaluated > 0) {
        let ci = stats::clopper_pearson(c.runs_pass as u64, 4, 0.95);
        assert_eq!(c.pass_fraction_ci95, ci, "{}", c.id);
        let [lo, hi] = ci.unwrap();
        assert!(lo <= c.pass_fraction && c.pass_fraction <= hi);
        assert!(c.pass_fraction_lower95.unwrap() >= lo);
    }

    // The Monte Carlo NEES test uses M = 4 runs, M·n = 24 dof.
    let t = &one.consistency.nees_att_drift;
    assert_eq!((t.dof, t.runs_used, t.chi2_dof), (6, 4, 24));
    let mean = one.per_run.iter().map(|r| r.nees_mean).sum::<f64>() / 4.0;
    assert!((t.mean_over_runs - mean).abs() <= 1e-12 * mean);
    assert!((t.statistic - 4.0 * mean).abs() <= 1e-12 * mean);
    assert!(t.pooled.is_none());
    let nis = &one.consistency.es_nis;
    assert_eq!(nis.chi2_dof, 8);
    let pooled = nis.pooled.as_ref().unwrap();
    let n: u64 = one.per_run.iter().map(|r| r.es_nis_n).sum();
    assert_eq!(pooled.n_samples, n);
    assert!(pooled.mean_bound_lo < 2.0 && pooled.mean_bound_hi > 2.0);
    assert!(pooled.mean_bound_hi - pooled.mean_bound_lo < 0.1);
    // ε̄ and the pooled mean with their intervals (Student-t; bootstrap over runs).
    let [lo, hi] = t.mean_over_runs_ci95.unwrap();
    assert!(lo < t.mean_over_runs && t.mean_over_runs < hi);
    let [lo, hi] = pooled.mean_ci95.unwrap();
    assert!(
        lo <= pooled.mean && pooled.mean <= hi,
        "{lo} {} {hi}",
        pooled.mean
    );
}

/// Every object key of `v`, depth first.
fn keys(v: &serde_json::Value, out: &mut std::collections::BTreeSet<String>) {
    match v {
        serde_json::Value::Object(m) => {
            for (k, x) in m {
                out.insert(k.clone());
                keys(x, out);
            }
        }
        serde_json::Value::Array(a) => a.iter().for_each(|x| keys(x, out)),
        _ => {}
    }
}

#[test]
fn docs_outputs_md_documents_every_mc_summary_key() {
    let doc = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../docs/outputs.md"
    ))
    .unwrap();
    let mut o = opts(1, 1);
    o.runs = 3;
    let s = mc::run_mc(&tiny(&[]), &o, &|_| {}).unwrap();
    let mut all = std::collections::BTreeSet::new();
    keys(&serde_json::to_value(&s).unwrap(), &mut all);
    // A key is documented as `key`, or as a part of a dotted `a.key.b`.
    let documented = |k: &str| {
        let (pre, post) = (["`", "."], ["`", ".", "["]);
        pre.iter()
            .any(|a| post.iter().any(|b| doc.contains(&format!("{a}{k}{b}"))))
    };
    let missing: Vec<&String> = all.iter().filter(|k| !documented(k)).collect();
    assert!(missing.is_empty(), "docs/outputs.md lacks {missing:?}");
}

#[test]
fn mc_intervals_come_from_the_shared_statistics() {
    // 1200 values: enough for every interval; the maximum is then a 95 %
    // upper bound of the 99.73 % quantile, and nothing is missing.
    let v: Vec<f64> = (0..1200).map(|i| ((i * 7919) % 1200) as f64).collect();
    let o = mc::OverRuns::of(v.iter().copied());
    let mut sorted = v.clone();
    sorted.sort_by(f64::total_cmp);
    assert_eq!(o.ci.p95_ci95, stats::order_interval(&sorted, 0.95, 0.95));
    assert!(o.ci.p95_ci95.is_some());
    let b = o.ci.q9973_bounds95.unwrap();
    assert_eq!(b, stats::order_bounds(&sorted, 0.9973, 0.95).unwrap());
    assert!(b[0].unwrap() <= b[1].unwrap() && b[1].unwrap() <= o.max);
    assert_eq!(o.ci.ci_note, None);
    // Non-finite values are left out of every interval, as of the statistics.
    let few = mc::OverRuns::of([1.0, f64::NAN]);
    assert_eq!((few.n, few.ci.mean_ci95), (1, None));
    assert!(few.ci.ci_note.unwrap().contains("2 runs"));
    // Every run passing: the one-sided 95 % lower bound is 0.05^(1/n), the
    // Wilks level, and reaches 0.9973 at 1109 runs.
    let (ci, lower) = mc::confidence::pass_fraction_ci(20, 20);
    assert_eq!(ci.unwrap()[1], 1.0);
    assert!((lower.unwrap() - 0.05f64.powf(1.0 / 20.0)).abs() < 1e-12);
    assert!(mc::confidence::pass_fraction_ci(1109, 1109).1.unwrap() >= 0.9973);
    assert!(mc::confidence::pass_fraction_ci(1108, 1108).1.unwrap() < 0.9973);
    assert_eq!(mc::confidence::pass_fraction_ci(0, 0), (None, None));
}

#[test]
fn mc_compare_evaluates_the_degradation_claim() {
    let scn = tiny(&[]);
    let mut o = opts(2, 1);
    o.runs = 2;
    o.compare_no_compensation = true;
    let s = mc::run_mc(&scn, &o, &|_| {}).unwrap();
    let c = s
        .claims
        .iter()
        .find(|c| c.id == "pointing_degradation_without_orbit_rate_compensation")
        .unwrap();
    assert_eq!(c.runs_evaluated, 2);
    assert!(c.value.mean.is_finite());
}

#[test]
fn mc_writes_both_files_and_rejects_bad_options() {
    let scn = tiny(&[]);
    let d = scratch("files");
    let out = d.join("mc");
    let mut o = opts(2, 3);
    o.runs = 2;
    o.out_dir = out.clone();
    for _ in 0..2 {
        // The second time replaces the first (its files are in the manifest).
        let r = mc::run_and_write(&scn, &o, &|_| {}, &go).unwrap();
        assert_eq!(r.out_dir, out);
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("mc_summary.json")).unwrap())
            .unwrap();
    assert_eq!(json["runs"], 2);
    assert_eq!(json["seeds"], serde_json::json!([3, 4]));
    let csv = std::fs::read_to_string(out.join("mc_runs.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 3);
    let cols = lines[0].split(',').count();
    assert!(lines.iter().all(|l| l.split(',').count() == cols));
    assert!(lines[1].starts_with("0,3,"));
    let mut names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            ".nadir.lock",
            "mc_records.jsonl",
            "mc_runs.csv",
            "mc_summary.json",
            "nadir-manifest.json"
        ]
    );

    // Bad options: one error naming the option, nothing created.
    let bad = d.join("bad");
    for (runs, jobs, seed, key) in [
        (0, 1, 0, "--runs"),
        (2, 0, 0, "--jobs"),
        (2, 1, mc::MAX_SEED, "--seed-base"),
    ] {
        let o = McOptions {
            jobs,
            ..McOptions::new(runs, seed, bad.clone())
        };
        let e = mc::run_and_write(&scn, &o, &|_| {}, &go)
            .unwrap_err()
            .to_string();
        assert!(e.contains(key) && e.contains("allowed"), "{e}");
        assert!(!bad.exists());
    }
    // A folder holding a file nadir did not write is refused before anything runs.
    std::fs::create_dir_all(&bad).unwrap();
    std::fs::write(bad.join("precious.txt"), "x").unwrap();
    let mut o = opts(1, 0);
    o.out_dir = bad.clone();
    let e = mc::run_and_write(&scn, &o, &|_| {}, &go).unwrap_err();
    assert!(matches!(e, mc::McError::Folder(_)), "{e}");
    assert!(e.to_string().contains("precious.txt"), "{e}");
    // Refused: nothing written (not even the lock file).
    assert_eq!(std::fs::read_dir(&bad).unwrap().count(), 1);
    // With --force it writes beside it, and a second run still keeps it.
    o.runs = 1;
    o.force = true;
    mc::run_and_write(&scn, &o, &|_| {}, &go).unwrap();
    mc::run_and_write(&scn, &o, &|_| {}, &go).unwrap();
    assert_eq!(
        std::fs::read_to_string(bad.join("precious.txt")).unwrap(),
        "x"
    );
    let _ = std::fs::remove_dir_all(&d);
}

/// Stop after `n` runs are recorded (one worker: the same runs every time).
fn stop_after(n: usize) -> (impl Fn(usize) + Sync, impl Fn() -> bool + Sync) {
    let done = std::sync::Arc::new(std::sync::atomic::AtomicUsize::new(0));
    let d2 = std::sync::Arc::clone(&done);
    (
        move |k: usize| d2.store(k, std::sync::atomic::Ordering::SeqCst),
        move || done.load(std::sync::atomic::Ordering::SeqCst) >= n,
    )
}

#[test]
fn mc_interrupted_and_resumed_equals_uninterrupted() {
    let scn = tiny(&[]);
    let d = scratch("resume");
    let mut o = opts(1, 11);
    o.out_dir = d.join("whole");
    mc::run_and_write(&scn, &o, &|_| {}, &go).unwrap();
    let whole = summary_file_numbers(&o.out_dir);

    // Interrupted after 2 of 4 runs: records kept, no summary, manifest incomplete.
    o.out_dir = d.join("cut");
    let (progress, stop) = stop_after(2);
    let e = mc::run_and_write(&scn, &o, &progress, &stop).unwrap_err();
    assert!(matches!(e, mc::McError::Cancelled), "{e}");
    assert!(!o.out_dir.join("mc_summary.json").exists());
    let journal = std::fs::read_to_string(o.out_dir.join("mc_records.jsonl")).unwrap();
    assert_eq!(journal.lines().count(), 3, "header + 2 records");
    let manifest = std::fs::read_to_string(o.out_dir.join("nadir-manifest.json")).unwrap();
    assert!(manifest.contains("\"complete\": false"), "{manifest}");
    // A kill in the middle of a write leaves a partial line: ignored.
    let mut f = std::fs::OpenOptions::new()
        .append(true)
        .open(o.out_dir.join("mc_records.jsonl"))
        .unwrap();
    std::io::Write::write_all(&mut f, b"{\"run\": {\"run\": 3, \"se").unwrap();
    drop(f);

    // Without --resume the interrupted campaign is refused, naming --resume.
    let e = mc::run_and_write(&scn, &o, &|_| {}, &go).unwrap_err();
    assert!(e.to_string().contains("--resume"), "{e}");
    // --resume with another campaign's options is refused, naming the option.
    o.resume = true;
    o.seed_base = 12;
    let e = mc::run_and_write(&scn, &o, &|_| {}, &go).unwrap_err();
    assert!(e.to_string().contains("--seed-base 12"), "{e}");
    o.seed_base = 11;
    let other = tiny(&["seed=99".into()]);
    let e = mc::run_and_write(&other, &o, &|_| {}, &go).unwrap_err();
    assert!(e.to_string().contains("scenario differs"), "{e}");

    // Resumed: only the missing runs are made; the summary is the uninterrupted one.
    o.jobs = 2;
    let r = mc::run_and_write(&scn, &o, &|_| {}, &go).unwrap();
    assert_eq!(r.resumed_runs, 2);
    assert_eq!(summary_file_numbers(&o.out_dir), whole);
    let journal = std::fs::read_to_string(o.out_dir.join("mc_records.jsonl")).unwrap();
    assert_eq!(
        journal.lines().count(),
        5,
        "header + 4 records, partial line cut"
    );
    // Resuming a finished campaign makes no run and gives the same summary.
    let r = mc::run_and_write(&scn, &o, &|_| {}, &go).unwrap();
    assert_eq!(r.resumed_runs, 4);
    assert_eq!(summary_file_numbers(&o.out_dir), whole);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn wilson_hilferty_chi2_bounds_match_tables() {
    // (k, χ²_0.025(k), χ²_0.975(k)): the regularised incomplete gamma
    // function inverted with mpmath 30 digits (`findroot(gammainc(k/2, 0,
    // x/2, regularized=True) - p)`); 30, 60 and 120 agree with printed tables.
    for (k, lo, hi) in [
        (30.0, 16.790772, 46.979242),
        (60.0, 40.481748, 83.297675),
        (120.0, 91.572642, 152.2114),
        (600.0, 534.01855, 669.76915),
    ] {
        let (l, h) = mc::chi2_bounds_95(k);
        assert!((l / lo - 1.0).abs() < 5e-3, "k {k}: lo {l} vs {lo}");
        assert!((h / hi - 1.0).abs() < 5e-3, "k {k}: hi {h} vs {hi}");
    }
    // The normal quantile itself.
    assert!((mc::normal_quantile(0.975) - 1.959963984540054).abs() < 1e-8);
    assert!((mc::normal_quantile(0.025) + 1.959963984540054).abs() < 1e-8);
    assert!((mc::normal_quantile(0.001) + 3.090232306167813).abs() < 1e-8);
    // Verdicts.
    assert_eq!(mc::McChi2::of(6, vec![6.0; 20]).verdict, "consistent");
    assert_eq!(mc::McChi2::of(6, vec![9.0; 20]).verdict, "optimistic");
    assert_eq!(mc::McChi2::of(6, vec![3.0; 20]).verdict, "conservative");
    let t = mc::McChi2::of(2, vec![2.0, f64::NAN, 2.0]);
    assert_eq!((t.runs_used, t.chi2_dof), (2, 4));
    // Pooled: 2·10⁶ samples of mean 2.01 are too many to be χ²(2) draws.
    let p = mc::PooledChi2::of(2, &[(2.01, 1_000_000), (2.01, 1_000_000)]);
    assert_eq!(p.verdict, "optimistic");
    assert_eq!(
        mc::PooledChi2::of(2, &[(2.0, 1_000_000), (f64::NAN, 0)]).verdict,
        "consistent"
    );
}

#[test]
fn percentile_and_claim_ids() {
    let x = [1.0, 2.0, 3.0, 4.0, 5.0];
    assert_eq!(mc::percentile_sorted(&x, 0.5), 3.0);
    assert!((mc::percentile_sorted(&x, 0.95) - 4.8).abs() < 1e-12);
    assert_eq!(
        mc::claim_id("estimation error, roll (x)"),
        "estimation_error_roll_x"
    );
    assert_eq!(
        mc::claim_id("pointing degradation without orbit-rate compensation (largest per-axis p99.73 increase)"),
        "pointing_degradation_without_orbit_rate_compensation"
    );
    assert_eq!(
        mc::claim_label("pointing degradation without orbit-rate compensation (largest per-axis p99.73 increase)"),
        "pointing degradation without orbit-rate compensation"
    );
    assert_eq!(
        mc::claim_id("filter ω0E matches the SPS-derived pitch orbit-rate variation"),
        "filter_omega0e_matches_the_sps_derived_pitch_orbit_rate_variation"
    );
}
