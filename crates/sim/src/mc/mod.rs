//! `nadir mc`: a Monte Carlo over seeds of one scenario.
//!
//! Run `i` (0-based) is the scenario with `seed = seed_base + i` and nothing
//! else changed; every random stream derives from the master seed by name
//! (`RngStreams`), so run `i` alone is `nadir run --set seed=<seed_base + i>`.
//! Runs are independent and are shared between `jobs` threads through an
//! atomic work index; each result is stored by its run index and every
//! statistic across runs is computed afterwards, in index order, so the output
//! does not depend on the number of threads (only the wall times do).
//!
//! Each run is [`runner::run`] without a time series and [`summarize`]; the
//! run without orbit-rate compensation is made only with `--compare` (its
//! claim is otherwise "skipped", `Claim::evaluated == false`), accumulating
//! only the pointing error its claim reads ([`runner::MetricSet::PointingOnly`]).
//!
//! Across runs, per metric and axis: mean, max and 95th percentile (linear
//! interpolation between order statistics, numpy's default) of the per-run
//! p99.73. Per claim: the fraction of evaluated runs that pass and the worst
//! run (a failing run first, then the largest value).
//! Each of these statistics carries its 95 % confidence interval
//! ([`confidence`], computed by [`crate::stats`]; docs/model.md#confidence-intervals):
//! Student-t for the means, distribution-free order statistics for the
//! quantiles over runs (none for the 95th percentile below 59 runs, no upper
//! bound of the 99.73 % quantile below 1109: Wilks), Clopper–Pearson for the
//! pass fractions, a bootstrap over runs for the pooled NIS mean.
//!
//! **Monte Carlo consistency test** (Bar-Shalom, Li, Kirubarajan, *Estimation
//! with Applications to Tracking and Navigation*, §5.4.2): with ε̄ the mean
//! over the M runs of each run's time-averaged NEES (n = 6: attitude +
//! drift), M·ε̄ is compared with the two-sided 95 % interval of χ²(M·n); below
//! it the filter is *conservative* (covariance too large), above it
//! *optimistic* (covariance too small), else *consistent*. The same for the
//! earth-sensor NIS (n = 2). Each run's time average counts as one χ²(n)
//! draw: the time average has the right mean and at most the variance of a
//! single sample, so the interval is, if anything, wide (few false alarms).
//! For the NIS, whose samples are white for a consistent filter, a second,
//! much tighter test pools every sample of every run ([`PooledChi2`]: the
//! mean of all N samples against χ²(N·n)/N).
//! The χ² quantiles use the Wilson–Hilferty approximation
//! χ²_p(k) ≈ k·(1 − 2/(9k) + z_p·√(2/(9k)))³ ([`chi2_quantile_wh`]), with
//! z_p the standard normal quantile; its relative error is below 0.5 % for
//! k ≥ 30 (pinned in `crates/sim/tests/mc.rs` against tabulated quantiles).
//!
//! Outputs ([`write_outputs`]): `mc_summary.json` and `mc_runs.csv`, written
//! into a temporary sibling directory and renamed into place; nothing is
//! created before every run has succeeded.

pub mod campaign;
pub mod confidence;
pub mod shard;

use crate::metrics::summary::{summarize, ScenarioInfo, Summary};
use crate::outputs::outdir::{OpenOptions, OutputDir, OutputError};
use crate::outputs::write_f64;
use crate::run::{self as runner, Flow, RunError};
use crate::scenario::Scenario;
use campaign::{CampaignKey, ClaimTexts, RunRecord, RECORDS_FILE};
use confidence::{McConfidence, RunsCi};
use serde::Serialize;
pub use shard::Shard;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

/// Largest `--runs`.
pub const MAX_RUNS: u64 = 100_000;
/// Largest `--jobs`.
pub const MAX_JOBS: u64 = 1024;
/// The file that marks a directory as a previous `nadir mc` output.
pub const SUMMARY_FILE: &str = "mc_summary.json";
/// One row per run.
pub const RUNS_FILE: &str = "mc_runs.csv";

/// Options of a Monte Carlo.
#[derive(Clone, Debug)]
pub struct McOptions {
    /// Number of runs.
    pub runs: usize,
    /// Worker threads (clamped to `runs`).
    pub jobs: usize,
    /// Seed of run 0 (run i uses `seed_base + i`).
    pub seed_base: u64,
    /// Also run each seed without orbit-rate compensation (the degradation claim).
    pub compare_no_compensation: bool,
    /// Output directory.
    pub out_dir: PathBuf,
    /// Write even though the folder holds files nadir did not write (never
    /// deleted or overwritten), or an unfinished campaign's records (which
    /// are then discarded).
    pub force: bool,
    /// Continue the campaign recorded in the folder's `mc_records.jsonl`
    /// (same scenario and options): only the runs it lacks are made.
    pub resume: bool,
    /// Run only this shard's share of the run indices and write only their
    /// records (`nadir mc --shard K/N`; merged by `nadir merge`).
    pub shard: Option<Shard>,
}

impl McOptions {
    /// `runs` runs from `seed_base`, one thread, no twin, into `out_dir`.
    pub fn new(runs: usize, seed_base: u64, out_dir: PathBuf) -> McOptions {
        McOptions {
            runs,
            jobs: 1,
            seed_base,
            compare_no_compensation: false,
            out_dir,
            force: false,
            resume: false,
            shard: None,
        }
    }
}

/// Errors of the Monte Carlo.
#[derive(Debug, thiserror::Error)]
pub enum McError {
    /// An option is malformed or out of range.
    #[error("option `{option}` = {value} is out of range (allowed: {allowed})")]
    Option {
        /// The option, e.g. `--runs`.
        option: String,
        /// The value as given.
        value: String,
        /// The allowed range in words.
        allowed: String,
    },
    /// The output folder cannot be written into (bad input: nothing was run).
    #[error(transparent)]
    Folder(OutputError),
    /// Writing an output failed (see [`crate::outputs::outdir`]).
    #[error(transparent)]
    Output(#[from] OutputError),
    /// The folder holds an interrupted campaign and neither `--resume` nor
    /// `--force` was given.
    #[error(
        "output directory `{dir}` holds an interrupted campaign ({done} runs recorded in \
         {records}); continue it with --resume (same scenario and options), or pass --force to \
         start it over"
    )]
    Unfinished {
        /// The folder.
        dir: String,
        /// Runs recorded.
        done: usize,
        /// The journal.
        records: String,
    },
    /// `--resume` with records of another campaign.
    #[error("cannot resume the campaign in `{dir}`: {difference}")]
    Resume {
        /// The folder.
        dir: String,
        /// What differs, in the words of the option to change.
        difference: String,
    },
    /// The records could not be read.
    #[error(transparent)]
    Records(#[from] campaign::RecordsError),
    /// `nadir merge` cannot make one campaign of the folders given (what is
    /// wrong names the runs and the folders).
    #[error("cannot merge: {0}")]
    Merge(String),
    /// Stopped by the `stop` callback (an interrupt); finished runs are recorded.
    #[error("Monte Carlo cancelled")]
    Cancelled,
    /// A run failed.
    #[error("run {run} (seed {seed}): {source}")]
    Run {
        /// Run index.
        run: usize,
        /// Its seed.
        seed: u64,
        /// What failed.
        source: RunError,
    },
}

pub(crate) fn opt_err(option: &str, value: impl std::fmt::Display, allowed: String) -> McError {
    McError::Option {
        option: option.to_string(),
        value: value.to_string(),
        allowed,
    }
}

/// Parse an integer option given as text, with its allowed range
/// (`lo ..= hi`), so that a bad value gives the same one-line error as a bad
/// scenario key.
pub fn parse_count(option: &str, text: &str, lo: u64, hi: u64) -> Result<u64, McError> {
    let t = text.trim();
    match t.parse::<u64>() {
        Ok(v) if (lo..=hi).contains(&v) => Ok(v),
        _ => Err(opt_err(option, t, format!("an integer in {lo} ..= {hi}"))),
    }
}

/// Largest seed a run may use: the scenario key `seed` is a TOML integer
/// (i64), and every run must be reproducible with `--set seed=<seed>`.
pub const MAX_SEED: u64 = i64::MAX as u64;

/// Check the options and the output directory before anything is run or
/// created.
pub fn check_options(opts: &McOptions) -> Result<(), McError> {
    if opts.runs == 0 || opts.runs as u64 > MAX_RUNS {
        return Err(opt_err(
            "--runs",
            opts.runs,
            format!("an integer in 1 ..= {MAX_RUNS}"),
        ));
    }
    if opts.jobs == 0 || opts.jobs as u64 > MAX_JOBS {
        return Err(opt_err(
            "--jobs",
            opts.jobs,
            format!("an integer in 1 ..= {MAX_JOBS}"),
        ));
    }
    let max_base = MAX_SEED - (opts.runs as u64 - 1);
    if opts.seed_base > max_base {
        return Err(opt_err(
            "--seed-base",
            opts.seed_base,
            format!(
                "0 ..= {max_base} with --runs {} (seeds are TOML integers)",
                opts.runs
            ),
        ));
    }
    if let Some(sh) = opts.shard {
        if sh.count == 0 || sh.count > opts.runs || sh.index >= sh.count {
            return Err(opt_err(
                "--shard",
                sh,
                format!(
                    "K/N with N in 1 ..= {} (--runs) and K in 0 ..= N-1",
                    opts.runs
                ),
            ));
        }
    }
    check_out_dir(&opts.out_dir)
}

pub(crate) fn check_out_dir(p: &Path) -> Result<(), McError> {
    if p.as_os_str().is_empty() {
        return Err(opt_err("--out", "\"\"", "a directory path".into()));
    }
    Ok(())
}

/// Per-axis values (roll x, pitch y, yaw z).
pub type Axes = [f64; 3];

/// The per-run p99.73 of |·| of every metric (docs/model.md#metrics), steady state.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct P9973 {
    /// Estimation error, deg.
    pub estimation_error_deg: Axes,
    /// Residual drift, deg/h.
    pub residual_drift_deg_h: Axes,
    /// Pointing error, deg.
    pub pointing_error_deg: Axes,
    /// Drift rate, deg/s.
    pub drift_rate_deg_s: Axes,
}

impl P9973 {
    /// The twelve values in record order: estimation error, residual drift,
    /// pointing error, drift rate, each roll, pitch, yaw.
    pub fn flat(&self) -> [f64; 12] {
        let mut out = [0.0; 12];
        let groups = [
            self.estimation_error_deg,
            self.residual_drift_deg_h,
            self.pointing_error_deg,
            self.drift_rate_deg_s,
        ];
        for (k, v) in groups.iter().flatten().enumerate() {
            out[k] = *v;
        }
        out
    }

    /// The inverse of [`P9973::flat`].
    pub fn from_flat(v: [f64; 12]) -> P9973 {
        let a = |k: usize| [v[k], v[k + 1], v[k + 2]];
        P9973 {
            estimation_error_deg: a(0),
            residual_drift_deg_h: a(3),
            pointing_error_deg: a(6),
            drift_rate_deg_s: a(9),
        }
    }
}

/// One claim's outcome in one run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunClaim {
    /// Claim id (see [`claim_id`]).
    pub id: String,
    /// Our number.
    pub value: f64,
    /// "pass", "FAIL" or "skipped".
    pub verdict: &'static str,
}

/// One run of the Monte Carlo.
#[derive(Clone, Debug, Serialize)]
pub struct McRun {
    /// Run index (0-based).
    pub run: usize,
    /// Its master seed.
    pub seed: u64,
    /// Wall time of its simulation loop(s), s.
    pub wall_time_s: f64,
    /// p99.73 per axis of every metric.
    pub p9973: P9973,
    /// Time-averaged NEES of attitude + drift (6 dof).
    pub nees_mean: f64,
    /// NEES samples.
    pub nees_n: u64,
    /// Mean NIS of applied earth-sensor updates (2 dof).
    pub es_nis_mean: f64,
    /// ES NIS samples.
    pub es_nis_n: u64,
    /// Mean NIS of applied sun-sensor updates (2 dof).
    pub dss_nis_mean: f64,
    /// DSS NIS samples.
    pub dss_nis_n: u64,
    /// FDIR alarms raised in the run (every raise of every alarm, and each wheel declared
    /// failed; 0 on a nominal run without false alarms).
    pub fdir_alarms: u32,
    /// The claims, in the order of `summary.json`.
    pub claims: Vec<RunClaim>,
    /// The values it drew for the scenario's dispersions, in the order of
    /// `McSummary::dispersed_keys` (empty without dispersions).
    pub draws: Vec<f64>,
}

impl McRun {
    /// Extract the Monte Carlo record of one run from its summary.
    pub fn from_summary(run: usize, s: &Summary) -> McRun {
        let p = |st: &crate::metrics::AxesStats| -> Axes {
            let a = st.axes();
            [a[0].p9973_abs, a[1].p9973_abs, a[2].p9973_abs]
        };
        let m = &s.metrics;
        let c = &s.consistency;
        McRun {
            run,
            seed: s.seed,
            wall_time_s: s.wall_time_s
                + s.no_orbit_rate_compensation
                    .as_ref()
                    .map_or(0.0, |n| n.wall_time_s),
            p9973: P9973 {
                estimation_error_deg: p(&m.estimation_error_deg),
                residual_drift_deg_h: p(&m.residual_drift_deg_h),
                pointing_error_deg: p(&m.pointing_error_deg),
                drift_rate_deg_s: p(&m.drift_rate_deg_s),
            },
            nees_mean: c.nees_att_drift.mean,
            nees_n: c.nees_att_drift.n,
            es_nis_mean: c.es_nis.mean,
            es_nis_n: c.es_nis.n,
            dss_nis_mean: c.dss_nis.mean,
            dss_nis_n: c.dss_nis.n,
            fdir_alarms: s.fdir.alarms.iter().map(|a| a.times_raised).sum::<u32>()
                + s.fdir.wheels_failed.len() as u32,
            claims: s
                .claims
                .iter()
                .map(|c| RunClaim {
                    id: claim_id(&c.claim),
                    value: c.nadir_value,
                    verdict: c.verdict(),
                })
                .collect(),
            draws: Vec::new(),
        }
    }
}

/// A claim's name without long parenthesised remarks (axis letters such as
/// "(x)" are kept): "pointing degradation without orbit-rate compensation
/// (largest per-axis p99.73 increase)" → "pointing degradation without
/// orbit-rate compensation".
pub fn claim_label(name: &str) -> String {
    let mut kept = String::new();
    let mut rest = name;
    while let Some(i) = rest.find('(') {
        match rest[i..].find(')') {
            Some(j) => {
                if rest[i + 1..i + j].chars().count() <= 1 {
                    kept.push_str(&rest[..i + j + 1]);
                } else {
                    kept.push_str(rest[..i].trim_end());
                }
                rest = &rest[i + j + 1..];
            }
            None => break,
        }
    }
    kept.push_str(rest);
    kept.trim().to_string()
}

/// A short, stable identifier of a claim: its [`claim_label`] with ω spelled
/// `omega`, lower-case ASCII letters and digits joined by `_`
/// ("estimation error, roll (x)" → `estimation_error_roll_x`).
pub fn claim_id(name: &str) -> String {
    let kept = claim_label(name).replace('ω', "omega");
    let mut id = String::new();
    for ch in kept.chars() {
        if ch.is_ascii_alphanumeric() {
            id.push(ch.to_ascii_lowercase());
        } else if !id.is_empty() && !id.ends_with('_') {
            id.push('_');
        }
    }
    while id.ends_with('_') {
        id.pop();
    }
    id
}

/// Mean, max and 95th percentile over runs of one per-run value (non-finite
/// values excluded; `null` when none is finite), each with its 95 %
/// confidence interval ([`RunsCi`], beside them in the JSON).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct OverRuns {
    /// Runs with a finite value.
    pub n: usize,
    /// Mean.
    pub mean: f64,
    /// Max.
    pub max: f64,
    /// 95th percentile (linear interpolation between order statistics).
    pub p95: f64,
    /// The confidence intervals of these statistics.
    #[serde(flatten)]
    pub ci: RunsCi,
}

impl OverRuns {
    /// Of the finite values in `v`.
    pub fn of(v: impl IntoIterator<Item = f64>) -> OverRuns {
        let mut x: Vec<f64> = v.into_iter().filter(|x| x.is_finite()).collect();
        x.sort_by(f64::total_cmp);
        let n = x.len();
        let ci = RunsCi::of(&x);
        if n == 0 {
            return OverRuns {
                n,
                mean: f64::NAN,
                max: f64::NAN,
                p95: f64::NAN,
                ci,
            };
        }
        OverRuns {
            n,
            mean: x.iter().sum::<f64>() / n as f64,
            max: x[n - 1],
            p95: percentile_sorted(&x, confidence::P95),
            ci,
        }
    }
}

/// Percentile `p` ∈ [0, 1] of sorted values, linear interpolation between
/// order statistics (h = (n − 1)·p; numpy's default "linear" method).
pub fn percentile_sorted(x: &[f64], p: f64) -> f64 {
    if x.is_empty() {
        return f64::NAN;
    }
    let h = (x.len() - 1) as f64 * p.clamp(0.0, 1.0);
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(x.len() - 1);
    x[lo] + (h - lo as f64) * (x[hi] - x[lo])
}

/// One metric across runs, per axis.
#[derive(Clone, Debug, Serialize)]
pub struct AxesOverRuns {
    /// Unit.
    pub unit: &'static str,
    /// Roll (x).
    pub roll_x: OverRuns,
    /// Pitch (y).
    pub pitch_y: OverRuns,
    /// Yaw (z).
    pub yaw_z: OverRuns,
}

fn axes_over_runs(runs: &[McRun], unit: &'static str, f: impl Fn(&P9973) -> Axes) -> AxesOverRuns {
    let a = |k: usize| OverRuns::of(runs.iter().map(|r| f(&r.p9973)[k]));
    AxesOverRuns {
        unit,
        roll_x: a(0),
        pitch_y: a(1),
        yaw_z: a(2),
    }
}

/// Every metric across runs: statistics of the per-run p99.73.
#[derive(Clone, Debug, Serialize)]
pub struct MetricsOverRuns {
    /// Estimation error, deg.
    pub estimation_error_deg: AxesOverRuns,
    /// Residual drift, deg/h.
    pub residual_drift_deg_h: AxesOverRuns,
    /// Pointing error, deg.
    pub pointing_error_deg: AxesOverRuns,
    /// Drift rate, deg/s.
    pub drift_rate_deg_s: AxesOverRuns,
}

/// One claim across runs.
#[derive(Clone, Debug, Serialize)]
pub struct ClaimOverRuns {
    /// Claim id (per-run `claims[].id`, `mc_runs.csv` column `claim_<id>`).
    pub id: String,
    /// What the paper claims.
    pub claim: String,
    /// The paper's number.
    pub paper_value: String,
    /// Unit.
    pub unit: String,
    /// The statistic and its pass rule.
    pub statistic: String,
    /// Runs in which the claim was evaluated.
    pub runs_evaluated: usize,
    /// Runs that pass.
    pub runs_pass: usize,
    /// `runs_pass / runs_evaluated` (`null` when never evaluated).
    pub pass_fraction: f64,
    /// Its Clopper–Pearson 95 % interval (`null` when never evaluated).
    pub pass_fraction_ci95: Option<[f64; 2]>,
    /// Its one-sided 95 % lower bound (Clopper–Pearson): the claim holds in
    /// at least this fraction of cases at 95 % confidence.
    pub pass_fraction_lower95: Option<f64>,
    /// "pass" (every evaluated run passes), "FAIL" (some run fails) or "skipped".
    pub verdict: &'static str,
    /// The value over the evaluated runs.
    pub value: OverRuns,
    /// The worst run (a failing one first, then the largest value); `null` when skipped.
    pub worst_run: Option<usize>,
    /// Its seed.
    pub worst_seed: Option<u64>,
    /// Its value.
    pub worst_value: f64,
}

/// The Monte Carlo χ² test of one consistency statistic.
#[derive(Clone, Debug, Serialize)]
pub struct McChi2 {
    /// Degrees of freedom of one sample (n).
    pub dof: usize,
    /// Runs with at least one sample (M).
    pub runs_used: usize,
    /// Each run's time average, in run order (`null` for a run without samples).
    pub per_run_mean: Vec<f64>,
    /// ε̄: mean over the runs used of the per-run time averages (expected n).
    pub mean_over_runs: f64,
    /// Student-t 95 % interval of ε̄ over the runs (`null` below 2 runs).
    pub mean_over_runs_ci95: Option<[f64; 2]>,
    /// M·ε̄, to compare with χ²(M·n).
    pub statistic: f64,
    /// M·n.
    pub chi2_dof: usize,
    /// χ²(M·n) 2.5 % quantile (Wilson–Hilferty).
    pub bound_lo: f64,
    /// χ²(M·n) 97.5 % quantile (Wilson–Hilferty).
    pub bound_hi: f64,
    /// The same bounds divided by M (compare with ε̄).
    pub mean_bound_lo: f64,
    /// Upper bound on ε̄.
    pub mean_bound_hi: f64,
    /// "consistent", "optimistic" (above: covariance too small),
    /// "conservative" (below: covariance too large) or "n/a".
    pub verdict: &'static str,
    /// How the bounds were computed.
    pub method: &'static str,
    /// The pooled sample-level test (ES NIS only; `null` for the NEES).
    pub pooled: Option<PooledChi2>,
}

/// The sample-level test: the mean of all N samples of all runs against
/// χ²(N·n)/N. Valid only for a white sequence — the innovations of a
/// consistent filter are white, so it applies to the NIS; successive NEES
/// samples are strongly correlated, so it is not made for the NEES.
#[derive(Clone, Debug, Serialize)]
pub struct PooledChi2 {
    /// Samples over all runs (N).
    pub n_samples: u64,
    /// Their mean (expected n).
    pub mean: f64,
    /// Percentile-bootstrap 95 % interval of `mean` over whole runs
    /// ([`PooledChi2::with_bootstrap_ci`]; `null` below 3 runs).
    pub mean_ci95: Option<[f64; 2]>,
    /// N·n.
    pub chi2_dof: f64,
    /// χ²_0.025(N·n) / N.
    pub mean_bound_lo: f64,
    /// χ²_0.975(N·n) / N.
    pub mean_bound_hi: f64,
    /// "consistent", "optimistic", "conservative" or "n/a".
    pub verdict: &'static str,
}

fn chi2_verdict(x: f64, lo: f64, hi: f64) -> &'static str {
    if !(x.is_finite() && lo.is_finite() && hi.is_finite()) {
        "n/a"
    } else if x < lo {
        "conservative"
    } else if x > hi {
        "optimistic"
    } else {
        "consistent"
    }
}

impl PooledChi2 {
    /// From per-run (mean, samples) pairs of an `dof`-dof statistic.
    pub fn of(dof: usize, runs: &[(f64, u64)]) -> PooledChi2 {
        let (mut sum, mut n) = (0.0, 0u64);
        for &(m, k) in runs {
            if m.is_finite() && k > 0 {
                sum += m * k as f64;
                n += k;
            }
        }
        let mean = if n > 0 { sum / n as f64 } else { f64::NAN };
        let k = n as f64 * dof as f64;
        let (lo, hi) = if n > 0 {
            let (lo, hi) = chi2_bounds_95(k);
            (lo / n as f64, hi / n as f64)
        } else {
            (f64::NAN, f64::NAN)
        };
        PooledChi2 {
            n_samples: n,
            mean,
            mean_ci95: None,
            chi2_dof: k,
            mean_bound_lo: lo,
            mean_bound_hi: hi,
            verdict: chi2_verdict(mean, lo, hi),
        }
    }
}

impl PooledChi2 {
    /// With the bootstrap interval of its mean over `runs` (the same pairs
    /// as [`PooledChi2::of`]), from the stream `mc/bootstrap/<name>` of `seed`.
    pub fn with_bootstrap_ci(mut self, runs: &[(f64, u64)], seed: u64, name: &str) -> PooledChi2 {
        self.mean_ci95 = confidence::pooled_mean_ci(runs, seed, name);
        self
    }
}

impl McChi2 {
    /// The test of per-run time averages `per_run` of an `dof`-dof statistic.
    pub fn of(dof: usize, per_run: Vec<f64>) -> McChi2 {
        let used: Vec<f64> = per_run.iter().cloned().filter(|v| v.is_finite()).collect();
        let m = used.len();
        let mean = if m > 0 {
            used.iter().sum::<f64>() / m as f64
        } else {
            f64::NAN
        };
        let k = m * dof;
        let (lo, hi) = if k > 0 {
            chi2_bounds_95(k as f64)
        } else {
            (f64::NAN, f64::NAN)
        };
        let stat = m as f64 * mean;
        let verdict = chi2_verdict(stat, lo, hi);
        McChi2 {
            dof,
            runs_used: m,
            per_run_mean: per_run,
            mean_over_runs: mean,
            // NEES and NIS are non-negative: the Student-t interval is clipped at 0.
            mean_over_runs_ci95: crate::stats::mean_ci(&used, crate::stats::CONFIDENCE)
                .map(|[lo, hi]| [lo.max(0.0), hi]),
            statistic: stat,
            chi2_dof: k,
            bound_lo: lo,
            bound_hi: hi,
            mean_bound_lo: lo / m as f64,
            mean_bound_hi: hi / m as f64,
            verdict,
            method: "M·ε̄ vs two-sided 95 % χ²(M·n) bounds, Wilson–Hilferty approximation",
            pooled: None,
        }
    }
}

/// Filter consistency across runs.
#[derive(Clone, Debug, Serialize)]
pub struct McConsistency {
    /// NEES of attitude + drift, 6 dof.
    pub nees_att_drift: McChi2,
    /// NIS of applied earth-sensor updates, 2 dof.
    pub es_nis: McChi2,
}

/// Wall-clock facts (the only part of `mc_summary.json` that depends on the
/// machine and the number of threads).
#[derive(Clone, Debug, Serialize)]
pub struct McTiming {
    /// Worker threads used.
    pub jobs: usize,
    /// Wall time of the whole Monte Carlo, s.
    pub wall_time_s: f64,
    /// Sum of the runs' loop wall times, s.
    pub sum_run_wall_time_s: f64,
}

/// FDIR alarms across the runs of a campaign.
#[derive(Clone, Debug, Serialize)]
pub struct McFdir {
    /// Alarms raised, summed over the runs.
    pub alarms_total: u64,
    /// Runs that raised at least one.
    pub runs_with_alarms: usize,
    /// Their indices (the first 100).
    pub runs: Vec<usize>,
}

impl McFdir {
    fn of(runs: &[McRun]) -> McFdir {
        let with: Vec<usize> = runs
            .iter()
            .filter(|r| r.fdir_alarms > 0)
            .map(|r| r.run)
            .collect();
        McFdir {
            alarms_total: runs.iter().map(|r| u64::from(r.fdir_alarms)).sum(),
            runs_with_alarms: with.len(),
            runs: with.into_iter().take(100).collect(),
        }
    }
}

/// `mc_summary.json`.
#[derive(Clone, Debug, Serialize)]
pub struct McSummary {
    /// nadir version.
    pub nadir_version: &'static str,
    /// The scenario (before the per-run seed).
    pub scenario: ScenarioInfo,
    /// Number of runs (M).
    pub runs: usize,
    /// Seed of run 0.
    pub seed_base: u64,
    /// Seed of every run (`seed_base + i`).
    pub seeds: Vec<u64>,
    /// Whether each run was also made without orbit-rate compensation.
    pub compare_no_compensation: bool,
    /// Simulated duration of each run, s.
    pub duration_s: f64,
    /// Steady-state window start, s.
    pub steady_state_start_s: f64,
    /// How the 95 % intervals beside the statistics are computed, and what
    /// these runs can state (Wilks).
    pub confidence: McConfidence,
    /// Per claim across runs.
    pub claims: Vec<ClaimOverRuns>,
    /// Per metric and axis: statistics over runs of the per-run p99.73.
    pub across_runs: MetricsOverRuns,
    /// Monte Carlo NEES / NIS tests.
    pub consistency: McConsistency,
    /// FDIR alarms across runs (a nominal campaign's false alarms).
    pub fdir: McFdir,
    /// The dispersed keys, as written in `[dispersions]` (each run's drawn
    /// values are its `draws`, and columns `draw:KEY` of `mc_runs.csv`).
    pub dispersed_keys: Vec<String>,
    /// Every run.
    pub per_run: Vec<McRun>,
    /// Wall times.
    pub timing: McTiming,
}

/// Standard normal quantile Φ⁻¹(p), p ∈ (0, 1) (Acklam's rational
/// approximation, relative error < 1.2e-9).
pub fn normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969683028665376e1,
        2.209460984245205e2,
        -2.759285104469687e2,
        1.38357751867269e2,
        -3.066479806614716e1,
        2.506628277459239,
    ];
    const B: [f64; 5] = [
        -5.447609879822406e1,
        1.615858368580409e2,
        -1.556989798598866e2,
        6.680131188771972e1,
        -1.328068155288572e1,
    ];
    const C: [f64; 6] = [
        -7.784894002430293e-3,
        -3.223964580411365e-1,
        -2.400758277161838,
        -2.549732539343734,
        4.374664141464968,
        2.938163982698783,
    ];
    const D: [f64; 4] = [
        7.784695709041462e-3,
        3.224671290700398e-1,
        2.445134137142996,
        3.754408661907416,
    ];
    if !(p > 0.0 && p < 1.0) {
        return f64::NAN;
    }
    let p_low = 0.02425;
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    if p < p_low {
        tail((-2.0 * p.ln()).sqrt())
    } else if p > 1.0 - p_low {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

/// χ² quantile `p` for `k` degrees of freedom by Wilson–Hilferty:
/// (χ²/k)^(1/3) is nearly normal with mean 1 − 2/(9k) and variance 2/(9k),
/// so χ²_p(k) ≈ k·(1 − 2/(9k) + z_p·√(2/(9k)))³.
pub fn chi2_quantile_wh(k: f64, p: f64) -> f64 {
    let v = 2.0 / (9.0 * k);
    let c = 1.0 - v + normal_quantile(p) * v.sqrt();
    k * (c.max(0.0)).powi(3)
}

/// Two-sided 95 % bounds [χ²_0.025(k), χ²_0.975(k)] (Wilson–Hilferty).
pub fn chi2_bounds_95(k: f64) -> (f64, f64) {
    (chi2_quantile_wh(k, 0.025), chi2_quantile_wh(k, 0.975))
}

/// Run one seed of the Monte Carlo: the scenario with `seed` (and, with
/// `compare`, its twin without orbit-rate compensation), summarised.
pub fn run_one(base: &Scenario, run: usize, seed: u64, compare: bool) -> Result<McRun, RunError> {
    run_one_texts(base, run, seed, compare, &|| false).map(|r| r.0)
}

fn run_one_texts(
    base: &Scenario,
    run: usize,
    seed: u64,
    compare: bool,
    stop: &(dyn Fn() -> bool + Sync),
) -> Result<(McRun, ClaimTexts), RunError> {
    let (scn, draws) = base.dispersed(seed)?;
    let mut progress = |_| {
        if stop() {
            Flow::Break(())
        } else {
            Flow::Continue(())
        }
    };
    let a = runner::run(&scn, false, &mut progress)?;
    let b = if compare {
        let scn_b = scn.without_orbit_rate_compensation();
        // Only its pointing error is read (the degradation claim).
        Some(runner::run_metrics(
            &scn_b,
            runner::MetricSet::PointingOnly,
            &mut progress,
        )?)
    } else {
        None
    };
    let s = summarize(&scn, &a, b.as_ref());
    let texts = s
        .claims
        .iter()
        .map(|c| {
            (
                c.claim.clone(),
                c.paper_value.clone(),
                c.unit.clone(),
                c.statistic.clone(),
            )
        })
        .collect();
    let mut r = McRun::from_summary(run, &s);
    r.draws = draws;
    Ok((r, texts))
}

/// What a campaign needs besides the scenario and the options.
pub struct CampaignIo<'a> {
    /// Runs already recorded (a resumed campaign), by index.
    pub done: BTreeMap<usize, RunRecord>,
    /// Called with each new record as its run finishes (the journal).
    pub record: &'a (dyn Fn(&RunRecord) -> Result<(), McError> + Sync),
    /// Called with the number of runs finished so far (resumed ones included).
    pub progress: &'a (dyn Fn(usize) + Sync),
    /// Polled before each run and during it: `true` stops the campaign
    /// ([`McError::Cancelled`]).
    pub stop: &'a (dyn Fn() -> bool + Sync),
}

/// Run the Monte Carlo (no I/O). `progress` is called with the number of
/// runs completed so far, from the worker threads.
pub fn run_mc(
    scn: &Scenario,
    opts: &McOptions,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<McSummary, McError> {
    run_campaign(
        scn,
        opts,
        CampaignIo {
            done: BTreeMap::new(),
            record: &|_| Ok(()),
            progress,
            stop: &|| false,
        },
    )
}

/// Run the runs `io.done` lacks on `opts.jobs` threads, handing each record
/// to `io.record`, then aggregate all of them in index order.
pub fn run_campaign(
    scn: &Scenario,
    opts: &McOptions,
    io: CampaignIo<'_>,
) -> Result<McSummary, McError> {
    let t0 = Instant::now();
    let seeds = seeds_of(opts);
    let (records, jobs) = run_records(scn, opts, 0..opts.runs, io)?;
    let (runs, texts) = collect_runs(&records, &seeds)?;
    let wall = t0.elapsed().as_secs_f64();
    Ok(aggregate(scn, opts, seeds, runs, texts, jobs, wall))
}

/// The seed of every run of the campaign (`seed_base + i`).
pub(crate) fn seeds_of(opts: &McOptions) -> Vec<u64> {
    (0..opts.runs as u64).map(|i| opts.seed_base + i).collect()
}

/// Run the runs of `indices` that `io.done` lacks on `opts.jobs` threads,
/// handing each record to `io.record`; the records of `indices` (resumed
/// ones included) by index, and the number of threads used. A shard's
/// campaign is this over its share of the indices.
pub fn run_records(
    scn: &Scenario,
    opts: &McOptions,
    indices: std::ops::Range<usize>,
    io: CampaignIo<'_>,
) -> Result<(BTreeMap<usize, RunRecord>, usize), McError> {
    let seeds = seeds_of(opts);
    let todo: Vec<usize> = indices.filter(|i| !io.done.contains_key(i)).collect();
    let jobs = opts.jobs.clamp(1, todo.len().max(1));
    let next = AtomicUsize::new(0);
    let finished = AtomicUsize::new(io.done.len());
    let failure: Mutex<Option<McError>> = Mutex::new(None);
    let fail = |e: McError| {
        next.store(todo.len(), Ordering::Relaxed); // stop handing out work
        let mut f = failure.lock().unwrap_or_else(|p| p.into_inner());
        f.get_or_insert(e);
    };
    let mut records = io.done;
    if !records.is_empty() {
        (io.progress)(records.len());
    }
    std::thread::scope(|s| {
        let worker = || {
            let mut out = Vec::new();
            loop {
                let k = next.fetch_add(1, Ordering::Relaxed);
                if k >= todo.len() || (io.stop)() {
                    break;
                }
                let i = todo[k];
                match run_one_texts(scn, i, seeds[i], opts.compare_no_compensation, io.stop) {
                    Ok((r, t)) => {
                        let rec = RunRecord::of(&r, (i == 0).then_some(&t));
                        if let Err(e) = (io.record)(&rec) {
                            fail(e);
                            break;
                        }
                        out.push(rec);
                        (io.progress)(finished.fetch_add(1, Ordering::Relaxed) + 1);
                    }
                    Err(RunError::Cancelled) => break,
                    Err(source) => {
                        fail(McError::Run {
                            run: i,
                            seed: seeds[i],
                            source,
                        });
                        break;
                    }
                }
            }
            out
        };
        let workers: Vec<_> = (0..jobs).map(|_| s.spawn(worker)).collect();
        for w in workers {
            // A panicking worker's runs are reported missing below.
            for rec in w.join().unwrap_or_default() {
                records.insert(rec.run, rec);
            }
        }
    });
    if let Some(e) = failure.into_inner().unwrap_or_else(|p| p.into_inner()) {
        return Err(e);
    }
    if (io.stop)() {
        return Err(McError::Cancelled);
    }
    Ok((records, jobs))
}

/// Every run 0..n from the records, in index order, and run 0's claim texts.
pub(crate) fn collect_runs(
    records: &BTreeMap<usize, RunRecord>,
    seeds: &[u64],
) -> Result<(Vec<McRun>, ClaimTexts), McError> {
    let mut runs = Vec::with_capacity(seeds.len());
    for (i, &seed) in seeds.iter().enumerate() {
        let Some(rec) = records.get(&i) else {
            return Err(McError::Run {
                run: i,
                seed,
                source: RunError::Panicked("its worker thread"),
            });
        };
        runs.push(rec.to_run());
    }
    let texts = records
        .get(&0)
        .and_then(|r| r.claim_texts.clone())
        .unwrap_or_default();
    Ok((runs, texts))
}

/// Claim `k` across runs, with the texts (name, paper value, unit,
/// statistic) of run 0's claims table; every run has the same rows in the
/// same order.
fn claim_over_runs(
    k: usize,
    t: (String, String, String, String),
    runs: &[McRun],
    seeds: &[u64],
) -> ClaimOverRuns {
    let mut n_eval = 0;
    let mut n_pass = 0;
    let mut vals = Vec::new();
    // (failing, value, run) — the worst is the max of this key.
    let mut worst: Option<(bool, f64, usize)> = None;
    for r in runs {
        let Some(c) = r.claims.get(k) else { continue };
        if c.verdict == "skipped" {
            continue;
        }
        n_eval += 1;
        let fail = c.verdict == "FAIL";
        if !fail {
            n_pass += 1;
        }
        vals.push(c.value);
        let v = if c.value.is_nan() {
            f64::INFINITY
        } else {
            c.value
        };
        if worst.is_none_or(|(wf, wv, _)| (fail, v) > (wf, wv)) {
            worst = Some((fail, v, r.run));
        }
    }
    let verdict = if n_eval == 0 {
        "skipped"
    } else if n_pass == n_eval {
        "pass"
    } else {
        "FAIL"
    };
    let (pass_fraction_ci95, pass_fraction_lower95) = confidence::pass_fraction_ci(n_pass, n_eval);
    ClaimOverRuns {
        id: claim_id(&t.0),
        claim: t.0,
        paper_value: t.1,
        unit: t.2,
        statistic: t.3,
        runs_evaluated: n_eval,
        runs_pass: n_pass,
        pass_fraction: if n_eval > 0 {
            n_pass as f64 / n_eval as f64
        } else {
            f64::NAN
        },
        pass_fraction_ci95,
        pass_fraction_lower95,
        verdict,
        value: OverRuns::of(vals),
        worst_run: worst.map(|w| w.2),
        worst_seed: worst.map(|w| seeds[w.2]),
        worst_value: worst.map_or(f64::NAN, |w| runs[w.2].claims[k].value),
    }
}

/// The Monte Carlo NEES and ES NIS tests; the pooled NIS mean's bootstrap
/// draws from the stream `mc/bootstrap/es_nis_pooled` of `seed_base`.
fn consistency_over_runs(runs: &[McRun], seed_base: u64) -> McConsistency {
    let es: Vec<(f64, u64)> = runs.iter().map(|r| (r.es_nis_mean, r.es_nis_n)).collect();
    McConsistency {
        nees_att_drift: McChi2::of(6, runs.iter().map(|r| r.nees_mean).collect()),
        es_nis: McChi2 {
            pooled: Some(PooledChi2::of(2, &es).with_bootstrap_ci(&es, seed_base, "es_nis_pooled")),
            ..McChi2::of(2, runs.iter().map(|r| r.es_nis_mean).collect())
        },
    }
}

pub(crate) fn aggregate(
    scn: &Scenario,
    opts: &McOptions,
    seeds: Vec<u64>,
    runs: Vec<McRun>,
    texts: ClaimTexts,
    jobs: usize,
    wall_time_s: f64,
) -> McSummary {
    let claims = texts
        .into_iter()
        .enumerate()
        .map(|(k, t)| claim_over_runs(k, t, &runs, &seeds))
        .collect();
    let across_runs = MetricsOverRuns {
        estimation_error_deg: axes_over_runs(&runs, "deg", |p| p.estimation_error_deg),
        residual_drift_deg_h: axes_over_runs(&runs, "deg/h", |p| p.residual_drift_deg_h),
        pointing_error_deg: axes_over_runs(&runs, "deg", |p| p.pointing_error_deg),
        drift_rate_deg_s: axes_over_runs(&runs, "deg/s", |p| p.drift_rate_deg_s),
    };
    let consistency = consistency_over_runs(&runs, opts.seed_base);
    let sum_run = runs.iter().map(|r| r.wall_time_s).sum();
    McSummary {
        nadir_version: env!("CARGO_PKG_VERSION"),
        scenario: ScenarioInfo::of(scn),
        runs: runs.len(),
        seed_base: opts.seed_base,
        seeds,
        compare_no_compensation: opts.compare_no_compensation,
        duration_s: scn.duration_s(),
        steady_state_start_s: scn.steady_state_start_ns as f64 / 1e9,
        confidence: McConfidence::of(runs.len()),
        claims,
        across_runs,
        consistency,
        fdir: McFdir::of(&runs),
        dispersed_keys: scn.dispersions.keys(),
        per_run: runs,
        timing: McTiming {
            jobs,
            wall_time_s,
            sum_run_wall_time_s: sum_run,
        },
    }
}

/// Write `mc_summary.json` and `mc_runs.csv` (staged; in place at commit).
pub(crate) fn write_outputs(s: &McSummary, dir: &OutputDir) -> Result<(), McError> {
    let json = serde_json::to_string_pretty(s).map_err(|e| {
        McError::Output(OutputError::Io {
            path: SUMMARY_FILE.into(),
            message: e.to_string(),
        })
    })?;
    dir.write(SUMMARY_FILE, json.as_bytes())?;
    dir.write_with(RUNS_FILE, |w| write_runs_csv(s, w))?;
    Ok(())
}

/// `mc_runs.csv`: one row per run.
pub fn write_runs_csv<W: Write>(s: &McSummary, w: &mut W) -> std::io::Result<()> {
    const AX: [&str; 3] = ["roll_x", "pitch_y", "yaw_z"];
    const MET: [(&str, &str); 4] = [
        ("estimation_error", "deg"),
        ("residual_drift", "deg_h"),
        ("pointing_error", "deg"),
        ("drift_rate", "deg_s"),
    ];
    let mut head = vec!["run".to_string(), "seed".into(), "wall_time_s".into()];
    for (m, u) in MET {
        for a in AX {
            head.push(format!("{m}_{a}_p9973_{u}"));
        }
    }
    for h in [
        "nees_mean",
        "nees_n",
        "es_nis_mean",
        "es_nis_n",
        "dss_nis_mean",
        "dss_nis_n",
        "fdir_alarms",
        "claims_evaluated",
        "claims_pass",
    ] {
        head.push(h.into());
    }
    for c in &s.claims {
        head.push(format!("claim_{}", c.id));
    }
    for k in &s.dispersed_keys {
        head.push(format!("draw:{k}"));
    }
    writeln!(w, "{}", head.join(","))?;
    for r in &s.per_run {
        write!(w, "{},{},", r.run, r.seed)?;
        write_f64(w, r.wall_time_s)?;
        for v in r.p9973.flat() {
            write!(w, ",")?;
            write_f64(w, v)?;
        }
        write!(w, ",")?;
        write_f64(w, r.nees_mean)?;
        write!(w, ",{},", r.nees_n)?;
        write_f64(w, r.es_nis_mean)?;
        write!(w, ",{},", r.es_nis_n)?;
        write_f64(w, r.dss_nis_mean)?;
        write!(w, ",{},{}", r.dss_nis_n, r.fdir_alarms)?;
        let eval = r.claims.iter().filter(|c| c.verdict != "skipped").count();
        let pass = r.claims.iter().filter(|c| c.verdict == "pass").count();
        write!(w, ",{eval},{pass}")?;
        for k in 0..s.claims.len() {
            write!(w, ",{}", r.claims.get(k).map_or("", |c| c.verdict))?;
        }
        for v in &r.draws {
            // Display is the shortest round-trip form: `--set KEY=VALUE`
            // with it reproduces the run's draw exactly.
            write!(w, ",{v}")?;
        }
        writeln!(w)?;
    }
    Ok(())
}

/// What `nadir mc` did.
#[derive(Debug)]
pub struct McReport {
    /// The summary written.
    pub summary: McSummary,
    /// The final output directory.
    pub out_dir: PathBuf,
    /// Runs taken from the records of an interrupted campaign (`--resume`).
    pub resumed_runs: usize,
    /// What the output folder's checks cleaned up or noticed.
    pub notes: Vec<String>,
}

/// Check, run and write: open the folder, read the records to resume (or
/// refuse an interrupted campaign), journal every finished run, then
/// write the summary and the table. `stop` is polled during the runs.
/// With `opts.shard`, see [`shard::run_shard_and_write`] instead.
pub fn run_and_write(
    scn: &Scenario,
    opts: &McOptions,
    progress: &(dyn Fn(usize) + Sync),
    stop: &(dyn Fn() -> bool + Sync),
) -> Result<McReport, McError> {
    let mut c = open_campaign(scn, opts, &[SUMMARY_FILE, RUNS_FILE, RECORDS_FILE])?;
    let resumed_runs = c.done.len();
    let summary = c.with_io(progress, stop, |io| run_campaign(scn, opts, io))?;
    drop(c.journal);
    write_outputs(&summary, &c.dir)?;
    let (out_dir, notes) = c.dir.commit()?;
    Ok(McReport {
        summary,
        out_dir,
        resumed_runs,
        notes,
    })
}

/// A campaign's output folder, open: its journal (header written when
/// fresh) and the records it resumes from.
pub(crate) struct OpenCampaign {
    pub(crate) dir: OutputDir,
    pub(crate) done: BTreeMap<usize, RunRecord>,
    pub(crate) journal: Mutex<crate::outputs::outdir::Journal>,
}

impl OpenCampaign {
    /// `f` with the campaign's IO: the records it resumes from (taken), each new record
    /// appended to the journal.
    pub(crate) fn with_io<T>(
        &mut self,
        progress: &(dyn Fn(usize) + Sync),
        stop: &(dyn Fn() -> bool + Sync),
        f: impl FnOnce(CampaignIo<'_>) -> Result<T, McError>,
    ) -> Result<T, McError> {
        let done = std::mem::take(&mut self.done);
        let this = &*self;
        let record = |r: &RunRecord| this.append(r);
        f(CampaignIo {
            done,
            record: &record,
            progress,
            stop,
        })
    }

    /// Append a finished run's record to the journal (flushed to disk).
    pub(crate) fn append(&self, r: &RunRecord) -> Result<(), McError> {
        let mut j = self.journal.lock().unwrap_or_else(|p| p.into_inner());
        Ok(j.append(&campaign::record_line(r))?)
    }
}

/// Check the options, open the folder for `will_write`, read the records to
/// resume (or refuse an interrupted campaign) and open the journal.
pub(crate) fn open_campaign(
    scn: &Scenario,
    opts: &McOptions,
    will_write: &[&str],
) -> Result<OpenCampaign, McError> {
    check_options(opts)?;
    let dir = OutputDir::open(
        &opts.out_dir,
        OpenOptions {
            force: opts.force,
            command: "mc",
            will_write,
        },
    )
    .map_err(McError::Folder)?;
    let key = CampaignKey::new(
        &ScenarioInfo::of(scn),
        opts.seed_base,
        opts.runs,
        opts.compare_no_compensation,
    )
    .with_shard(opts.shard);
    let done = records_to_resume(&dir, opts, &key)?;
    let fresh = !(opts.resume && dir.owns(RECORDS_FILE));
    let mut journal = dir.journal(RECORDS_FILE, fresh, campaign::JOURNAL_MAGIC)?;
    if fresh {
        journal.append(&campaign::header_line(&key))?;
    }
    Ok(OpenCampaign {
        dir,
        done,
        journal: Mutex::new(journal),
    })
}

/// The records of the folder's campaign to build on: with `--resume`,
/// those of the same campaign (another campaign's are refused); without,
/// none, and an interrupted campaign is refused unless `--force`.
fn records_to_resume(
    dir: &OutputDir,
    opts: &McOptions,
    key: &CampaignKey,
) -> Result<BTreeMap<usize, RunRecord>, McError> {
    if !dir.owns(RECORDS_FILE) {
        return Ok(BTreeMap::new());
    }
    let path = dir.root().join(RECORDS_FILE);
    let j = campaign::read(&path)?;
    let dir_name = dir.root().display().to_string();
    if !opts.resume {
        let interrupted = dir.previous().is_some_and(|m| !m.complete);
        if interrupted && !j.records.is_empty() && !opts.force {
            return Err(McError::Unfinished {
                dir: dir_name,
                done: j.records.len(),
                records: path.display().to_string(),
            });
        }
        return Ok(BTreeMap::new());
    }
    let recorded = j.key.ok_or_else(|| {
        McError::Records(campaign::RecordsError {
            path: path.display().to_string(),
            line: Some(1),
            message: "no campaign header".into(),
        })
    })?;
    if let Some(difference) = key.difference(&recorded) {
        return Err(McError::Resume {
            dir: dir_name,
            difference,
        });
    }
    Ok(j.records)
}
