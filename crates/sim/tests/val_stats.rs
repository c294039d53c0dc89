//! The confidence intervals of `crates/sim/src/stats.rs` (docs/model.md#confidence-intervals)
//! against scipy (validation/data/stats_scipy.json: Clopper–Pearson from
//! `binomtest(...).proportion_ci(method="exact")`, `t.ppf`, `betainc`, and the
//! order-statistic ranks from `binom.cdf`), and their coverage on samples of
//! known distributions drawn with fixed seeds: each interval must contain the
//! true value in the fraction of trials its method promises, within four
//! binomial standard deviations of the trials (a wrong rank, a z instead of
//! a t, or a one-sided level in place of a two-sided one fails).

use nadir_sim::stats;
use nadir_truth::rng::{RngStreams, Stream};
use serde_json::Value;

fn load() -> Value {
    let path = format!(
        "{}/../../validation/data/stats_scipy.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    serde_json::from_str(&text).unwrap()
}

fn f(v: &Value, k: &str) -> f64 {
    v[k].as_f64().unwrap_or_else(|| panic!("{k} in {v}"))
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs() + 1e-300
}

#[test]
fn val_scipy_clopper_pearson() {
    let d = load();
    let mut worst = 0.0f64;
    for c in d["clopper_pearson"].as_array().unwrap() {
        let (k, n) = (c["k"].as_u64().unwrap(), c["n"].as_u64().unwrap());
        let ci = stats::clopper_pearson(k, n, f(c, "conf")).unwrap();
        for (ours, theirs) in [(ci[0], f(c, "lo")), (ci[1], f(c, "hi"))] {
            if theirs > 0.0 {
                worst = worst.max((ours / theirs - 1.0).abs());
            }
            assert!(close(ours, theirs, 1e-11), "{c}: {ci:?}");
        }
    }
    eprintln!("Clopper–Pearson: largest relative difference from scipy {worst:.1e}");
    assert_eq!(stats::clopper_pearson(0, 0, 0.95), None);
}

#[test]
fn val_scipy_student_t_quantile() {
    let mut worst = 0.0f64;
    for c in load()["student_t"].as_array().unwrap() {
        let t = stats::student_t_quantile(f(c, "df"), f(c, "p"));
        worst = worst.max((t / f(c, "t") - 1.0).abs());
        assert!(close(t, f(c, "t"), 1e-11), "{c}: {t}");
    }
    eprintln!("Student-t: largest relative difference from scipy {worst:.1e}");
}

#[test]
fn val_scipy_incomplete_beta() {
    let mut worst = 0.0f64;
    for c in load()["betainc"].as_array().unwrap() {
        let i = stats::beta_inc(f(c, "a"), f(c, "b"), f(c, "x"));
        // Relative, with an absolute floor for values near 0 (the 1 − …
        // branch of the continued fraction).
        let want = f(c, "i");
        let err = (i - want).abs() / want.max(1e-5);
        worst = worst.max(err);
        assert!(err <= 1e-11, "{c}: {i}");
    }
    eprintln!("I_x(a, b): largest relative difference from scipy {worst:.1e}");
}

#[test]
fn val_scipy_order_statistic_ranks() {
    for c in load()["order_ranks"].as_array().unwrap() {
        let n = c["n"].as_u64().unwrap() as usize;
        // Sample r is r itself: the bounds return their ranks.
        let x: Vec<f64> = (1..=n).map(|r| r as f64).collect();
        let (p, conf) = (f(c, "p"), f(c, "conf"));
        let rank = |v: &Value| v.as_f64();
        let b = stats::order_bounds(&x, p, conf).unwrap();
        assert_eq!(b, [rank(&c["lower"]), rank(&c["upper"])], "{c}");
        let want = c["interval"]
            .as_array()
            .map(|a| [a[0].as_f64().unwrap(), a[1].as_f64().unwrap()]);
        assert_eq!(stats::order_interval(&x, p, conf), want, "{c}");
    }
}

/// `trials` samples of `n` exponential(1) values each, sorted.
fn exp_samples(s: &mut Stream, n: usize) -> Vec<f64> {
    let mut x: Vec<f64> = (0..n).map(|_| -(1.0 - s.uniform()).ln()).collect();
    x.sort_by(f64::total_cmp);
    x
}

/// The fraction `hits / trials` is within four binomial standard deviations
/// of `p`.
fn assert_rate(hits: usize, trials: usize, p: f64, what: &str) {
    let rate = hits as f64 / trials as f64;
    let sd = (p * (1.0 - p) / trials as f64).sqrt();
    eprintln!("{what}: covered in {rate:.4} of {trials} trials (expected {p:.4} ± {sd:.4})");
    assert!((rate - p).abs() <= 4.0 * sd, "{what}: {rate} vs {p}");
}

/// The exact coverage of ranks [l, u]: P(l ≤ B ≤ u − 1), B ~ Bin(n, p).
fn coverage(l: usize, u: usize, n: usize, p: f64) -> f64 {
    stats::binomial_cdf(u as i64 - 1, n as u64, p) - stats::binomial_cdf(l as i64 - 1, n as u64, p)
}

#[test]
fn val_coverage_order_statistic_interval_of_a_quantile() {
    let mut s = RngStreams::new(1).stream("test/order_interval");
    for (n, p, trials) in [
        (100usize, 0.95, 4000usize),
        (300, 0.95, 2000),
        (20, 0.5, 4000),
    ] {
        let q = -(1.0f64 - p).ln();
        // The ranks the interval picks, from samples 1..=n.
        let idx: Vec<f64> = (1..=n).map(|r| r as f64).collect();
        let [l, u] = stats::order_interval(&idx, p, 0.95).unwrap();
        let exact = coverage(l as usize, u as usize, n, p);
        assert!(exact >= 0.95, "{n} {p}: {exact}");
        let hits = (0..trials)
            .filter(|_| {
                let ci = stats::order_interval(&exp_samples(&mut s, n), p, 0.95).unwrap();
                ci[0] <= q && q <= ci[1]
            })
            .count();
        assert_rate(hits, trials, exact, &format!("q{p} from {n} runs"));
    }
}

#[test]
fn val_coverage_wilks_maximum_bounds_the_9973_quantile_from_1109_runs() {
    let mut s = RngStreams::new(2).stream("test/wilks");
    let q = -(1.0f64 - 0.9973).ln();
    let trials = 2000;
    let hits = (0..trials)
        .filter(|_| {
            let b = stats::order_bounds(&exp_samples(&mut s, 1109), 0.9973, 0.95).unwrap();
            let x = exp_samples(&mut s, 1108);
            assert_eq!(stats::order_bounds(&x, 0.9973, 0.95).unwrap()[1], None);
            q <= b[1].unwrap()
        })
        .count();
    assert_rate(
        hits,
        trials,
        1.0 - 0.9973f64.powi(1109),
        "Wilks max of 1109",
    );
}

#[test]
fn val_coverage_student_t_interval_and_its_one_over_sqrt_n_width() {
    let mut s = RngStreams::new(3).stream("test/mean_ci");
    let trials = 4000;
    let mut widths = Vec::new();
    for n in [10usize, 40, 160] {
        let (mut hits, mut width) = (0, 0.0);
        for _ in 0..trials {
            let x: Vec<f64> = (0..n).map(|_| 1.0 + 2.0 * s.normal()).collect();
            let [lo, hi] = stats::mean_ci(&x, 0.95).unwrap();
            hits += usize::from(lo <= 1.0 && 1.0 <= hi);
            width += (hi - lo) / trials as f64;
        }
        assert_rate(hits, trials, 0.95, &format!("Student-t mean of {n}"));
        widths.push(width);
    }
    // Four times the runs, half the width: E[width] = 2 t_0.975(n − 1)·c4(n)·σ/√n
    // with c4(n) = √(2/(n − 1))·Γ(n/2)/Γ((n − 1)/2) = E[s]/σ.
    let expected = |n: f64| {
        let c4 = (2.0 / (n - 1.0)).sqrt()
            * (stats::ln_gamma(n / 2.0) - stats::ln_gamma((n - 1.0) / 2.0)).exp();
        2.0 * stats::student_t_quantile(n - 1.0, 0.975) * c4 * 2.0 / n.sqrt()
    };
    for (w, n) in widths.iter().zip([10.0, 40.0, 160.0]) {
        eprintln!(
            "mean width of {n} runs: {w:.4} (expected {:.4})",
            expected(n)
        );
        assert!((w / expected(n) - 1.0).abs() < 0.02, "{n}: {w}");
    }
    for w in widths.windows(2) {
        let ratio = w[0] / w[1];
        eprintln!("width ratio for 4× the runs: {ratio:.3}");
        assert!((1.95..2.25).contains(&ratio), "{ratio}");
    }
}

#[test]
fn val_coverage_clopper_pearson_holds_at_least_95_percent() {
    let mut s = RngStreams::new(4).stream("test/clopper_pearson");
    for (n, p) in [(20u64, 0.9), (59, 0.99), (200, 0.5)] {
        // The exact coverage: Σ over k of P(k) where the interval of k holds p.
        let exact: f64 = (0..=n)
            .filter(|&k| {
                let c = stats::clopper_pearson(k, n, 0.95).unwrap();
                c[0] <= p && p <= c[1]
            })
            .map(|k| stats::binomial_cdf(k as i64, n, p) - stats::binomial_cdf(k as i64 - 1, n, p))
            .sum();
        assert!(exact >= 0.95, "{n} {p}: {exact}");
        let trials = 4000;
        let hits = (0..trials)
            .filter(|_| {
                let k = (0..n).filter(|_| s.uniform() < p).count() as u64;
                let c = stats::clopper_pearson(k, n, 0.95).unwrap();
                c[0] <= p && p <= c[1]
            })
            .count();
        assert_rate(hits, trials, exact, &format!("Clopper–Pearson {n} at {p}"));
    }
}
