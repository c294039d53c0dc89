//! The 95 % confidence intervals of the Monte Carlo's statistics across runs
//! (docs/model.md#confidence-intervals), computed by [`crate::stats`]: each
//! statistic of `mc_summary.json` carries its interval beside it, and
//! [`McConfidence`] states the methods once and how many runs a Wilks
//! statement needs.

use crate::stats::{self, CONFIDENCE};
use serde::Serialize;

/// The quantile level of the ensemble statement ("99.73 % of cases").
pub const Q9973: f64 = 0.9973;
/// The across-run percentile reported as `p95`.
pub const P95: f64 = 0.95;

/// The intervals of one [`super::OverRuns`], in `mc_summary.json` beside
/// its `mean`, `p95` and `max`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunsCi {
    /// Student-t 95 % interval of the mean over runs (`null` below 2 runs).
    pub mean_ci95: Option<[f64; 2]>,
    /// Distribution-free 95 % interval of the 95th percentile over runs
    /// (order statistics; `null` below 59 runs).
    pub p95_ci95: Option<[f64; 2]>,
    /// Distribution-free one-sided 95 % bounds [lower, upper] of the 99.73 %
    /// quantile over runs; the upper is `null` below 1109 runs (Wilks).
    pub q9973_bounds95: Option<[Option<f64>; 2]>,
    /// The quantile level that `max` bounds from above at 95 % confidence,
    /// 0.05^(1/n) (Wilks).
    pub max_bounds_quantile95: Option<f64>,
    /// Why an interval or bound is `null`, with the runs it needs (`null`
    /// when none is).
    pub ci_note: Option<String>,
}

impl RunsCi {
    /// Of sorted finite values.
    pub fn of(sorted: &[f64]) -> RunsCi {
        RunsCi {
            mean_ci95: stats::mean_ci(sorted, CONFIDENCE),
            p95_ci95: stats::order_interval(sorted, P95, CONFIDENCE),
            q9973_bounds95: stats::order_bounds(sorted, Q9973, CONFIDENCE),
            max_bounds_quantile95: stats::max_bounds_quantile(sorted.len(), CONFIDENCE),
            ci_note: note(sorted.len()),
        }
    }
}

/// The runs from which the 95 % interval of the 95th percentile exists.
pub fn runs_for_p95_ci95() -> u64 {
    stats::runs_for_upper_bound(P95, CONFIDENCE)
}

/// The runs from which a "99.73 % at 95 % confidence" bound exists (1109).
pub fn runs_for_wilks_9973() -> u64 {
    stats::runs_for_upper_bound(Q9973, CONFIDENCE)
}

/// What n runs cannot give, in words (`None` when they give everything).
fn note(n: usize) -> Option<String> {
    if n == 0 {
        return Some("no run with a finite value".into());
    }
    let mut missing = Vec::new();
    if n < 2 {
        missing.push("the mean's interval needs 2 runs".to_string());
    }
    let p95 = runs_for_p95_ci95();
    if (n as u64) < p95 {
        missing.push(format!("the interval of p95 needs {p95}"));
    }
    let wilks = runs_for_wilks_9973();
    if (n as u64) < wilks {
        missing.push(format!(
            "an upper bound of the 99.73 % quantile needs {wilks} (Wilks: 1 − 0.9973^N ≥ 0.95)"
        ));
    }
    (!missing.is_empty()).then(|| format!("{n} runs: {}", missing.join("; ")))
}

/// How each interval of `mc_summary.json` is computed (the keys are those
/// beside the statistics).
#[derive(Clone, Debug, Serialize)]
pub struct CiMethods {
    /// `mean_ci95`, `mean_over_runs_ci95`.
    pub mean_ci95: &'static str,
    /// `p95_ci95`.
    pub p95_ci95: &'static str,
    /// `q9973_bounds95`.
    pub q9973_bounds95: &'static str,
    /// `max_bounds_quantile95`.
    pub max_bounds_quantile95: &'static str,
    /// `pass_fraction_ci95`.
    pub pass_fraction_ci95: &'static str,
    /// `pass_fraction_lower95`.
    pub pass_fraction_lower95: &'static str,
    /// `pooled.mean_ci95`.
    pub pooled_mean_ci95: &'static str,
}

/// The methods, once.
pub const METHODS: CiMethods = CiMethods {
    mean_ci95: "Student-t: mean ± t_0.975(n − 1)·s/√n over the runs' values",
    p95_ci95: "distribution-free order statistics [x_(l), x_(u)] with P(l ≤ B ≤ u − 1) ≥ 0.95, \
               B ~ Bin(n, 0.95); equal tails where the runs allow, else up to the maximum",
    q9973_bounds95: "distribution-free one-sided order-statistic bounds [x_(l), x_(u)], \
                     P(B ≤ l − 1) ≤ 0.05 and P(B ≤ u − 1) ≥ 0.95, B ~ Bin(n, 0.9973)",
    max_bounds_quantile95: "Wilks: the maximum of n runs exceeds the p-quantile with \
                            probability 1 − p^n; p = 0.05^(1/n)",
    pass_fraction_ci95: "Clopper–Pearson exact binomial interval (two-sided 95 %)",
    pass_fraction_lower95: "Clopper–Pearson one-sided 95 % lower bound (lower end of the \
                            two-sided 90 % interval); 0.05^(1/n) when every run passes",
    pooled_mean_ci95: "percentile bootstrap over whole runs, 1000 resamples, stream \
                       mc/bootstrap/<statistic> of seed_base (3 runs or more)",
};

/// The Monte Carlo's confidence statement (`mc_summary.json` `confidence`).
#[derive(Clone, Debug, Serialize)]
pub struct McConfidence {
    /// Confidence level of every interval (0.95).
    pub level: f64,
    /// How each interval is computed.
    pub methods: CiMethods,
    /// Runs from which `p95_ci95` exists (59).
    pub runs_for_p95_ci95: u64,
    /// Runs whose maximum bounds the 99.73 % quantile at 95 % (1109, Wilks).
    pub runs_for_wilks_9973_95: u64,
    /// The quantile level the maximum of these runs bounds at 95 %.
    pub max_bounds_quantile95: Option<f64>,
    /// The same in words, with the runs a 99.73 %/95 % statement needs.
    pub statement: String,
}

impl McConfidence {
    /// For a campaign of `runs` runs.
    pub fn of(runs: usize) -> McConfidence {
        let wilks = runs_for_wilks_9973();
        let q = stats::max_bounds_quantile(runs, CONFIDENCE);
        McConfidence {
            level: CONFIDENCE,
            methods: METHODS,
            runs_for_p95_ci95: runs_for_p95_ci95(),
            runs_for_wilks_9973_95: wilks,
            max_bounds_quantile95: q,
            statement: statement(runs, q.unwrap_or(f64::NAN), wilks),
        }
    }
}

fn statement(runs: usize, q: f64, wilks: u64) -> String {
    let head = format!(
        "the maximum of {runs} runs bounds the {:.2} % quantile at 95 % confidence, and a claim \
         passing in all {runs} holds in at least {:.2} % of cases at 95 % confidence",
        100.0 * q,
        100.0 * q
    );
    if (runs as u64) < wilks {
        format!(
            "{head}; a \"99.73 % at 95 % confidence\" statement from the maximum needs {wilks} \
             runs (Wilks, 1 − 0.9973^N ≥ 0.95)"
        )
    } else {
        format!(
            "{head}: enough for a \"99.73 % at 95 % confidence\" statement ({wilks} runs, Wilks)"
        )
    }
}

/// Clopper–Pearson two-sided 95 % interval and one-sided 95 % lower bound
/// of `pass` passes in `n` runs (`None` for n = 0).
pub fn pass_fraction_ci(pass: usize, n: usize) -> (Option<[f64; 2]>, Option<f64>) {
    let ci = stats::clopper_pearson(pass as u64, n as u64, CONFIDENCE);
    let lower = stats::clopper_pearson(pass as u64, n as u64, 2.0 * CONFIDENCE - 1.0).map(|c| c[0]);
    (ci, lower)
}

/// Percentile bootstrap 95 % interval of the pooled mean Σ nᵢ·mᵢ / Σ nᵢ of
/// runs' (mean, samples), resampling whole runs from the stream
/// `mc/bootstrap/<name>` of `seed` (`None` below 3 runs with samples).
pub fn pooled_mean_ci(runs: &[(f64, u64)], seed: u64, name: &str) -> Option<[f64; 2]> {
    let ok: Vec<(f64, u64)> = runs
        .iter()
        .copied()
        .filter(|&(m, k)| m.is_finite() && k > 0)
        .collect();
    if ok.len() < 3 {
        return None;
    }
    let mut s = nadir_truth::rng::RngStreams::new(seed).stream(&format!("mc/bootstrap/{name}"));
    stats::bootstrap_ci95(&ok, &mut s, |pick| {
        let n: f64 = pick.iter().map(|r| r.1 as f64).sum();
        pick.iter().map(|r| r.0 * r.1 as f64).sum::<f64>() / n
    })
}
