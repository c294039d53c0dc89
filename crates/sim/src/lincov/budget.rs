//! `nadir budget --method lincov`: the budget's variants (the same
//! [`crate::budget::groups`], the same nominal floor, the same flight
//! software) each analysed by one LinCov pass instead of `runs` closed-loop
//! runs; the rows, `budget.json`, `budget.csv`, the figure and the report
//! are the Monte Carlo budget's own code. A pass is one "run" whose samples
//! are the window's: its pooled mean and σ are LinCov's, its p99.73 is not
//! given (no per-run distribution), and no interval (no sampling).
//! Every index: AKE and APE from the window's time statistics, RPE and PDE
//! from the windowed sums ([`super::windowed`]); a windowed index's `n` is
//! its number of samples (window ends, or PDE pairs).

use super::{run_pass, write_envelopes, LinCovError};
use crate::budget::{
    self, Budget, BudgetError, BudgetOptions, BudgetReport, BudgetWriteError, RunIndex,
};
use crate::metrics::summary::ScenarioInfo;
use crate::scenario::Scenario;
use std::time::Instant;

/// `lincov_envelopes.csv` (the all-sources variant's 3σ envelopes).
pub const ENVELOPES_CSV: &str = "lincov_envelopes.csv";

/// A pass's indices and envelope CSV, or why it failed.
type PassOut = Result<(Vec<[RunIndex; 3]>, Vec<u8>), String>;

/// One variant's indices as a one-run result, deg.
fn pass_indices(
    scn: &Scenario,
    envelope_s: f64,
) -> Result<(Vec<[RunIndex; 3]>, Vec<u8>), LinCovError> {
    let (_, pass) = run_pass(scn, envelope_s, true)?;
    let cycle = scn.fsw.gyro.interval_s;
    let k = 1.0 / nadir_geometry::consts::RAD_PER_DEG;
    let ix = |acc: &[super::engine::Acc; 3], per_cycle: bool| {
        [0, 1, 2].map(|a| {
            let acc = &acc[a];
            let (mu, sd) = acc.mean_sigma();
            RunIndex {
                n: if per_cycle {
                    (acc.duration_s() / cycle).round() as u64
                } else {
                    acc.weight() as u64
                },
                mean: mu * k,
                rms: (sd * sd + mu * mu).sqrt() * k,
                p9973: f64::NAN,
            }
        })
    };
    let mut csv = Vec::new();
    if envelope_s > 0.0 {
        let _ = write_envelopes(&pass.envelopes, &mut csv);
    }
    let mut out = vec![ix(&pass.acc[0], true), ix(&pass.acc[1], true)];
    out.extend(pass.windowed.iter().map(|w| ix(w, false)));
    Ok((out, csv))
}

/// The LinCov budget of `scn` (through the ground stage) and the
/// all-sources variant's envelope CSV.
pub fn run_budget(scn: &Scenario, opts: &BudgetOptions) -> Result<(Budget, Vec<u8>), BudgetError> {
    let t0 = Instant::now();
    // One pass per variant: its rows say 1 run, whatever `--runs` asked of the Monte Carlo.
    let opts = &BudgetOptions {
        runs: 1,
        headline_runs: 1,
        ..opts.clone()
    };
    let (vars, groups, ungrouped) = budget::variants(scn, opts)?;
    let interval = scn.output_interval_ns as f64 * 1e-9;
    // One pass per distinct linear model among the active variants (a variant whose model
    // and schedule equal an earlier one's, as the paper's all-sources and nominal variants,
    // reuses its pass: the pass is a function of them alone), on `jobs` threads (results do
    // not depend on them).
    let active: Vec<usize> = (0..vars.len()).filter(|&v| !vars[v].inactive).collect();
    let mut keys: Vec<(super::model::Model, Vec<super::schedule::Step>)> = Vec::new();
    let mut same_as: Vec<Option<usize>> = vec![None; vars.len()];
    let mut todo: Vec<usize> = Vec::new();
    for &v in &active {
        let s = &vars[v].scn;
        let key = super::check_supported(s)
            .and_then(|_| super::model::build(s).map_err(LinCovError::from))
            .map(|m| (m, super::schedule::schedule(s)));
        match key {
            Ok(k) => match keys.iter().position(|x| *x == k) {
                Some(i) => same_as[v] = Some(todo[i]),
                None => {
                    keys.push(k);
                    todo.push(v);
                }
            },
            // The pass itself reports the error.
            Err(_) => todo.push(v),
        }
    }
    drop(keys);
    let done: std::sync::Mutex<Vec<Option<PassOut>>> =
        std::sync::Mutex::new(vec![None; vars.len()]);
    let next = std::sync::atomic::AtomicUsize::new(0);
    std::thread::scope(|s| {
        for _ in 0..opts.jobs.clamp(1, todo.len().max(1)) {
            s.spawn(|| loop {
                let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                let Some(&v) = todo.get(k) else { break };
                // The all-sources variant's envelopes, whichever pass computes them.
                let last = v + 1 == vars.len() || same_as[vars.len() - 1] == Some(v);
                let r = pass_indices(&vars[v].scn, if last { interval } else { 0.0 });
                done.lock().unwrap_or_else(|p| p.into_inner())[v] =
                    Some(r.map_err(|e| e.to_string()));
            });
        }
    });
    let mut results = Vec::new();
    let mut envelopes = Vec::new();
    let mut done = done.into_inner().unwrap_or_else(|p| p.into_inner());
    for v in 0..vars.len() {
        if let Some(w) = same_as[v] {
            done[v] = done[w].clone();
        }
    }
    for (v, out) in done.into_iter().enumerate() {
        match out {
            None => results.push(Vec::new()),
            Some(Err(message)) => {
                return Err(BudgetError::LinCov {
                    variant: vars[v].id.clone(),
                    message,
                })
            }
            Some(Ok((r, csv))) => {
                if v + 1 == vars.len() {
                    envelopes = csv;
                }
                results.push(vec![Some(r)]);
            }
        }
    }
    let passes = todo.len();
    let indices = budget::index_infos(scn);
    let rows = budget::rows(&vars, &results, &indices, opts.seed_base);
    Ok((
        Budget {
            nadir_version: env!("CARGO_PKG_VERSION"),
            method: "lincov",
            sensitivities: budget::sensitivities(&rows),
            scenario: ScenarioInfo::of(scn),
            runs: 1,
            headline_runs: 1,
            seed_base: opts.seed_base,
            interpretation: "linear covariance: the ensemble's mean and sigma pooled over the steady window (time x ensemble), |mean| + 3 sigma; no sampling, so no interval",
            probability: budget::PROBABILITY,
            indices,
            groups,
            ungrouped_dispersions: ungrouped,
            rows,
            wall_time_s: t0.elapsed().as_secs_f64(),
            runs_made: passes,
        },
        envelopes,
    ))
}

/// Open the folder, run the LinCov budget, write the budget's files and
/// `lincov_envelopes.csv`.
pub fn run_and_write(
    scn: &Scenario,
    opts: &BudgetOptions,
    out_dir: &std::path::Path,
    force: bool,
) -> Result<BudgetReport, BudgetWriteError> {
    budget::write_with_engine(out_dir, force, &[ENVELOPES_CSV], || {
        let (b, csv) = run_budget(scn, opts)?;
        Ok((b, vec![(ENVELOPES_CSV, csv)]))
    })
}
