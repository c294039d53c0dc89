//! `nadir budget`: the pointing error budget from closed-loop Monte Carlo
//! runs of the real flight software (docs/model.md#budget).
//!
//! - **Variants.** The scenario is run `runs` times (seeds `seed_base + i`,
//!   the same in every variant: common random numbers) in each variant:
//!   `nominal` (every source group off, [`groups::turn_off`]: the floor of
//!   datasheet noise and the paper's own 2ω0 terms), one per group with only
//!   that group on, and `all_sources` (the scenario as given) with
//!   `headline_runs` runs. A group that changes nothing (no key differs from
//!   nominal, no dispersion) is not run: it contributes exactly 0.
//! - **The flight software is the same in every variant**: the nominal
//!   variant's parameters, ground uplink included (the ground predicts from
//!   the design).
//! - **Indices** (ECSS-E-ST-60-10C; ESA Pointing Error Engineering Handbook
//!   ESSB-HB-E-003), per axis, over the steady-state window: AKE (the
//!   estimation error), APE (the pointing error), RPE over each
//!   `[budget]` window and PDE ([`crate::metrics::windowed`]).
//! - **Statistics.** *Mixed* (time × runs): the samples of all runs pooled,
//!   mean μ and standard deviation σ; the index at 99.73 % is |μ| + 3σ (the
//!   handbook's Gaussian reading), with a 95 % bootstrap interval over runs
//!   (runs resampled whole, so the time correlation within a run is kept).
//!   *Ensemble*: the per-run temporal p99.73 (of |·|) over runs, its mean,
//!   its maximum, and distribution-free one-sided 95 % bounds of its 99.73 %
//!   quantile by order statistics (no upper bound below 1,109 runs: Wilks).
//! - **Contributions and the handbook's sum.** A group's contribution is its
//!   variant minus the nominal floor: μ_g = μ(g) − μ(nominal), σ_g² = σ²(g) −
//!   σ²(nominal) (shown as 0 when negative: sampling, or a source set below
//!   its nominal value). The sum by the handbook's rule: means added,
//!   variances added (the signed differences, so that a group below the
//!   floor takes its share off), |μ| + 3σ, beside the
//!   `all_sources` variant, so that the user sees whether the sources add as
//!   assumed. A contribution's 95 % interval resamples the group's runs and
//!   the floor's in pairs (the same seed: [`contribution_ci95`]).
//! - **Outputs**, all staged in one [`crate::outputs::outdir::OutputDir`] and
//!   put in place at commit: `budget.json`, `budget.csv`, the figure
//!   ([`figure`]: per axis a tornado of the groups' AKE and APE
//!   contributions, drawn by [`crate::outputs::bars`]) and `report.html`
//!   ([`render_report`], in the style of `nadir run`'s report).

mod figure;
pub mod groups;
mod report;
mod stats;

use crate::metrics::summary::summarize;
use crate::metrics::summary::ScenarioInfo;
use crate::run::{self as runner, Flow, RunError};
use crate::scenario::{self, Scenario, ScenarioError};
use serde::Serialize;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

pub use stats::{contribution, contribution_ci95, mixed, order_ci_9973, Mixed};

/// `budget.json`.
pub const BUDGET_JSON: &str = "budget.json";
/// `budget.csv`.
pub const BUDGET_CSV: &str = "budget.csv";
/// The budget's figure, PNG ([`figure`]).
pub const BUDGET_FIGURE_PNG: &str = "figures/budget_ake_ape.png";
/// The budget's figure, SVG.
pub const BUDGET_FIGURE_SVG: &str = "figures/budget_ake_ape.svg";
/// `report.html`.
pub const BUDGET_REPORT: &str = "report.html";
/// Probability level of every index.
pub const PROBABILITY: f64 = 0.9973;

pub use figure::figure;
pub use report::render as render_report;

/// The requirement an index is held to, deg: the paper's claims (AKE: the
/// estimation error better than 0.02°, APE: the pointing error of the order
/// of 0.01 to 0.02°); None for the other indices.
pub fn requirement_deg(index: &str) -> Option<f64> {
    use crate::metrics::summary::{ESTIMATION_ERROR_CLAIM_DEG, POINTING_ERROR_CLAIM_DEG};
    match index {
        "AKE" => Some(ESTIMATION_ERROR_CLAIM_DEG),
        "APE" => Some(POINTING_ERROR_CLAIM_DEG),
        _ => None,
    }
}

/// One run's value of one index on one axis, deg.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct RunIndex {
    /// Samples.
    pub n: u64,
    /// Mean (signed).
    pub mean: f64,
    /// RMS.
    pub rms: f64,
    /// p99.73 of |·|.
    pub p9973: f64,
}

/// The budget's indices, in order: AKE, APE, RPE per window, PDE.
#[derive(Clone, Debug, Serialize)]
pub struct IndexInfo {
    /// `AKE`, `APE`, `RPE_1s`, `PDE`.
    pub id: String,
    /// What it is.
    pub meaning: String,
}

/// One variant: which groups are on.
#[derive(Clone, Debug)]
pub(crate) struct Variant {
    pub(crate) id: String,
    pub(crate) class: String,
    pub(crate) scn: Scenario,
    pub(crate) runs: usize,
    /// Same table as nominal and no dispersion: not run.
    pub(crate) inactive: bool,
}

/// One row of `budget.json`'s `rows` and of `budget.csv`.
#[derive(Clone, Debug, Serialize)]
pub struct Row {
    /// `nominal`, a group id, `sum_of_groups` or `all_sources`.
    pub variant: String,
    /// The handbook's error class (groups), else `-`.
    pub class: String,
    /// Index id.
    pub index: String,
    /// `roll_x`, `pitch_y`, `yaw_z`.
    pub axis: &'static str,
    /// Runs (0 for the sum and for a group not run).
    pub runs: usize,
    /// Mixed statistics, deg.
    pub mixed: Mixed,
    /// This group's contribution over the nominal floor (groups only), deg:
    /// mean, σ, |mean| + 3σ.
    pub contribution: Option<[f64; 3]>,
    /// 95 % paired bootstrap interval of the contribution's |mean| + 3σ
    /// over runs (groups run 3 times or more), deg.
    pub contribution_ci95: Option<[f64; 2]>,
}

/// What `nadir budget` computed.
#[derive(Clone, Debug, Serialize)]
pub struct Budget {
    /// nadir version.
    pub nadir_version: &'static str,
    /// The engine: `mc` (closed-loop Monte Carlo) or `lincov` (linear
    /// covariance analysis, one pass per variant: docs/model.md#lincov).
    pub method: &'static str,
    /// The scenario as given.
    pub scenario: ScenarioInfo,
    /// Runs per variant, and of `all_sources`.
    pub runs: usize,
    /// Runs of `all_sources`.
    pub headline_runs: usize,
    /// Seed of run 0.
    pub seed_base: u64,
    /// The statistical interpretation and level.
    pub interpretation: &'static str,
    /// 0.9973.
    pub probability: f64,
    /// The indices.
    pub indices: Vec<IndexInfo>,
    /// The groups: id, name, class, keys, dispersed keys, whether run.
    pub groups: Vec<GroupInfo>,
    /// Dispersed keys in no group (drawn in every variant).
    pub ungrouped_dispersions: Vec<String>,
    /// Every row.
    pub rows: Vec<Row>,
    /// Per index, axis and group run: the index's derivative with respect
    /// to the group's size ([`sensitivities`]).
    pub sensitivities: Vec<Sensitivity>,
    /// Wall time, s, and runs made.
    pub wall_time_s: f64,
    /// Runs made in all.
    pub runs_made: usize,
}

/// The sensitivity of one index on one axis to one group's size: scale
/// every error of the group above the nominal floor by k (its means by k,
/// its variance contribution by k²); at k = 1, from the handbook's sum
/// (μ = μ_floor + Σ μ_g, σ² = σ_floor² + Σ σ_g², I = |μ| + 3σ):
/// `∂I/∂ln k = sgn(μ) μ_g + 3 σ_g²/σ`, and the elasticity `∂ln I/∂ln k`.
/// Exact for a linear system whose sources are independent (LinCov), an
/// estimate from the sampled rows for the Monte Carlo.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Sensitivity {
    /// Index id.
    pub index: String,
    /// Axis.
    pub axis: &'static str,
    /// Group id.
    pub group: String,
    /// ∂I/∂ln k, deg: the index's change per unit relative change of the group's size.
    pub d_index_d_ln_size_deg: f64,
    /// ∂ln I/∂ln k: the index's relative change per relative change of the group's size.
    pub elasticity: f64,
}

/// The sensitivities of every index and axis to every group run, from the rows.
pub fn sensitivities(rows: &[Row]) -> Vec<Sensitivity> {
    let mut out = Vec::new();
    for sum in rows.iter().filter(|r| r.variant == "sum_of_groups") {
        let (mu, sd) = (sum.mixed.mean, sum.mixed.sigma);
        let index = mu.abs() + 3.0 * sd;
        for r in rows.iter().filter(|r| {
            r.index == sum.index && r.axis == sum.axis && r.runs > 0 && r.contribution.is_some()
        }) {
            let Some([mu_g, sd_g, _]) = r.contribution else {
                continue;
            };
            let d = mu.signum() * mu_g
                + if sd > 0.0 {
                    3.0 * sd_g * sd_g / sd
                } else {
                    0.0
                };
            out.push(Sensitivity {
                index: sum.index.clone(),
                axis: sum.axis,
                group: r.variant.clone(),
                d_index_d_ln_size_deg: d,
                elasticity: if index > 0.0 { d / index } else { f64::NAN },
            });
        }
    }
    out
}

/// The claims of [`requirement_deg`] in words: "the paper's 0.02° claim"
/// when AKE and APE share it.
pub(crate) fn claims_words() -> String {
    match (requirement_deg("AKE"), requirement_deg("APE")) {
        (Some(a), Some(p)) if a == p => format!("the paper's {a}° claim"),
        (a, p) => format!(
            "the paper's claims (AKE {}°, APE {}°)",
            a.unwrap_or(f64::NAN),
            p.unwrap_or(f64::NAN)
        ),
    }
}

impl Budget {
    /// The row of `variant` (a variant id, or `sum_of_groups`), `index` and
    /// `axis` (`roll_x`, `pitch_y`, `yaw_z`).
    pub fn row(&self, variant: &str, index: &str, axis: &str) -> Option<&Row> {
        self.rows
            .iter()
            .find(|r| r.variant == variant && r.index == index && r.axis == axis)
    }

    /// Every group's row of `index` and `axis`, the largest contribution
    /// (|μ_g| + 3σ_g) first (an empty index last).
    pub fn contributors(&self, index: &str, axis: &str) -> Vec<&Row> {
        let key = |r: &Row| r.contribution.map_or(f64::NAN, |c| c[2]);
        let mut v: Vec<&Row> = self
            .rows
            .iter()
            .filter(|r| r.index == index && r.axis == axis && r.contribution.is_some())
            .collect();
        v.sort_by(|a, b| match (key(a).is_nan(), key(b).is_nan()) {
            (false, false) => key(b).total_cmp(&key(a)),
            (x, y) => x.cmp(&y),
        });
        v
    }

    /// The `n` largest contributions above 0 to `index` on `axis`.
    pub fn top_contributors(&self, index: &str, axis: &str, n: usize) -> Vec<&Row> {
        self.contributors(index, axis)
            .into_iter()
            .filter(|r| r.contribution.is_some_and(|c| c[2] > 0.0))
            .take(n)
            .collect()
    }

    /// The group of `id`.
    pub fn group(&self, id: &str) -> Option<&GroupInfo> {
        self.groups.iter().find(|g| g.id == id)
    }
}

/// A group as `budget.json` lists it.
#[derive(Clone, Debug, Serialize)]
pub struct GroupInfo {
    /// Id.
    pub id: &'static str,
    /// Name.
    pub name: &'static str,
    /// Error class.
    pub class: &'static str,
    /// Its keys that differ from nominal in this scenario.
    pub keys_differing: Vec<String>,
    /// Its dispersed keys.
    pub dispersed: Vec<String>,
    /// Whether it was run (else it contributes 0).
    pub run: bool,
}

/// Options of a budget.
#[derive(Clone, Debug)]
pub struct BudgetOptions {
    /// Runs per variant.
    pub runs: usize,
    /// Runs of the all-sources variant.
    pub headline_runs: usize,
    /// Threads.
    pub jobs: usize,
    /// Seed of run 0.
    pub seed_base: u64,
}

/// Errors of the budget.
#[derive(Debug, thiserror::Error)]
pub enum BudgetError {
    /// A variant's scenario could not be built.
    #[error("budget variant `{variant}`: {source}")]
    Variant {
        /// Variant id.
        variant: String,
        /// Why.
        source: ScenarioError,
    },
    /// A run failed.
    #[error("budget variant `{variant}`, run {run} (seed {seed}): {source}")]
    Run {
        /// Variant id.
        variant: String,
        /// Run index.
        run: usize,
        /// Its seed.
        seed: u64,
        /// Why.
        source: RunError,
    },
    /// LinCov cannot analyse a variant.
    #[error("budget variant `{variant}`: {message}")]
    LinCov {
        /// Variant id.
        variant: String,
        /// Why.
        message: String,
    },
    /// Stopped by the caller.
    #[error("budget cancelled")]
    Cancelled,
}

/// The variants, the groups as listed, and the dispersed keys in no group.
pub(crate) type Plan = (Vec<Variant>, Vec<GroupInfo>, Vec<String>);

/// One run's indices (one `[RunIndex; 3]` per index), per variant and run.
pub(crate) type Results = Vec<Vec<Option<Vec<[RunIndex; 3]>>>>;

/// The variants of `scn` (already through the ground stage).
pub(crate) fn variants(scn: &Scenario, opts: &BudgetOptions) -> Result<Plan, BudgetError> {
    let paper = scenario::parse_toml(scenario::PAPER_TOML, "built-in paper.toml").map_err(|e| {
        BudgetError::Variant {
            variant: "nominal".into(),
            source: e,
        }
    })?;
    let base: toml::Table =
        scn.effective_toml
            .parse()
            .map_err(|e: toml::de::Error| BudgetError::Variant {
                variant: "all_sources".into(),
                source: ScenarioError::Syntax {
                    source_name: scn.source_name.clone(),
                    message: e.to_string(),
                },
            })?;
    let mut all_off = base.clone();
    for g in &groups::GROUPS {
        groups::turn_off(&mut all_off, &paper, g);
    }
    let build = |id: &str, table: toml::Table| -> Result<Scenario, BudgetError> {
        let mut s =
            scenario::from_table(table, &scn.source_name).map_err(|e| BudgetError::Variant {
                variant: id.into(),
                source: e,
            })?;
        // The flight software as told in the nominal variant (= the
        // scenario's: only truth keys differ), ground uplink included.
        s.fsw = scn.fsw;
        s.ground = scn.ground;
        s.budget.windowed = true;
        Ok(s)
    };
    let mut out = vec![Variant {
        id: "nominal".into(),
        class: "-".into(),
        scn: build("nominal", all_off.clone())?,
        runs: opts.runs,
        inactive: false,
    }];
    let mut infos = Vec::new();
    for g in &groups::GROUPS {
        // Only g on: the others off.
        let mut t = base.clone();
        for h in groups::GROUPS.iter().filter(|h| h.id != g.id) {
            groups::turn_off(&mut t, &paper, h);
        }
        let keys_differing: Vec<String> = g
            .keys
            .iter()
            .filter(|k| groups::get(&t, k) != groups::get(&all_off, k))
            .map(|k| k.to_string())
            .collect();
        let dispersed: Vec<String> = scn
            .dispersions
            .keys()
            .into_iter()
            .filter(|k| groups::belongs(k, g))
            .collect();
        let inactive = keys_differing.is_empty() && dispersed.is_empty();
        infos.push(GroupInfo {
            id: g.id,
            name: g.name,
            class: g.class,
            keys_differing,
            dispersed,
            run: !inactive,
        });
        out.push(Variant {
            id: g.id.into(),
            class: g.class.into(),
            scn: if inactive {
                out[0].scn.clone()
            } else {
                build(g.id, t)?
            },
            runs: if inactive { 0 } else { opts.runs },
            inactive,
        });
    }
    out.push(Variant {
        id: "all_sources".into(),
        class: "-".into(),
        scn: build("all_sources", base)?,
        runs: opts.headline_runs,
        inactive: false,
    });
    let ungrouped = scn
        .dispersions
        .keys()
        .into_iter()
        .filter(|k| !groups::GROUPS.iter().any(|g| groups::belongs(k, g)))
        .collect();
    Ok((out, infos, ungrouped))
}

/// The runs a budget of `scn` with `opts` makes.
pub fn planned_runs(scn: &Scenario, opts: &BudgetOptions) -> Result<usize, BudgetError> {
    Ok(variants(scn, opts)?.0.iter().map(|v| v.runs).sum())
}

/// One run of a variant: its indices, one `[RunIndex; 3]` per index
/// (AKE, APE, then RPE and PDE when the scenario's `budget.windowed` is on).
pub fn run_indices(
    scn: &Scenario,
    seed: u64,
    stop: &(dyn Fn() -> bool + Sync),
) -> Result<Vec<[RunIndex; 3]>, RunError> {
    let (s, _) = scn.dispersed(seed)?;
    let mut progress = |_| {
        if stop() {
            Flow::Break(())
        } else {
            Flow::Continue(())
        }
    };
    let r = runner::run(&s, false, &mut progress)?;
    let sum = summarize(&s, &r, None);
    let m = &sum.metrics;
    let ax = |st: &crate::metrics::AxesStats| {
        st.axes().map(|a| RunIndex {
            n: a.n,
            mean: a.mean,
            rms: a.rms,
            p9973: a.p9973_abs,
        })
    };
    let mut out = vec![ax(&m.estimation_error_deg), ax(&m.pointing_error_deg)];
    if let Some(w) = &m.windowed {
        out.extend(w.rpe.iter().map(|r| ax(&r.rpe_deg)));
        out.push(ax(&w.pde_deg));
    }
    Ok(out)
}

pub(crate) fn index_infos(scn: &Scenario) -> Vec<IndexInfo> {
    let h = scn.gyro.period_ns as f64 * 1e-9;
    let c = &scn.budget.cycles;
    let mut v = vec![
        IndexInfo {
            id: "AKE".into(),
            meaning: "absolute knowledge error: the estimation error".into(),
        },
        IndexInfo {
            id: "APE".into(),
            meaning: "absolute performance error: the pointing error".into(),
        },
    ];
    for (&n, &given) in c.rpe.iter().zip(&scn.budget.rpe_windows_s) {
        v.push(IndexInfo {
            id: format!("RPE_{}s", crate::scenario::short_number(given)),
            meaning: format!(
                "relative performance error over {} s ({} cycles, {:.4} s; trailing window)",
                crate::scenario::short_number(given),
                n,
                n as f64 * h
            ),
        });
    }
    v.push(IndexInfo {
        id: "PDE".into(),
        meaning: format!(
            "performance drift error: difference of {} s means {} s apart",
            crate::scenario::short_number(c.pde_block as f64 * h),
            crate::scenario::short_number((c.pde_block * c.pde_lag_blocks) as f64 * h)
        ),
    });
    v
}

/// Run the budget of `scn` (through the ground stage). `progress` gets the
/// runs finished; `stop` is polled.
pub fn run_budget(
    scn: &Scenario,
    opts: &BudgetOptions,
    progress: &(dyn Fn(usize) + Sync),
    stop: &(dyn Fn() -> bool + Sync),
) -> Result<Budget, BudgetError> {
    let t0 = Instant::now();
    let (vars, groups, ungrouped) = variants(scn, opts)?;
    let tasks: Vec<(usize, usize)> = vars
        .iter()
        .enumerate()
        .flat_map(|(v, var)| (0..var.runs).map(move |i| (v, i)))
        .collect();
    let results: Mutex<Results> = Mutex::new(vars.iter().map(|v| vec![None; v.runs]).collect());
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let failure: Mutex<Option<BudgetError>> = Mutex::new(None);
    std::thread::scope(|s| {
        for _ in 0..opts.jobs.clamp(1, tasks.len().max(1)) {
            s.spawn(|| loop {
                let k = next.fetch_add(1, Ordering::Relaxed);
                if k >= tasks.len() || stop() {
                    break;
                }
                let (v, i) = tasks[k];
                let seed = opts.seed_base + i as u64;
                match run_indices(&vars[v].scn, seed, stop) {
                    Ok(r) => {
                        results.lock().unwrap_or_else(|p| p.into_inner())[v][i] = Some(r);
                        progress(done.fetch_add(1, Ordering::Relaxed) + 1);
                    }
                    Err(RunError::Cancelled) => break,
                    Err(source) => {
                        next.store(tasks.len(), Ordering::Relaxed);
                        failure
                            .lock()
                            .unwrap_or_else(|p| p.into_inner())
                            .get_or_insert(BudgetError::Run {
                                variant: vars[v].id.clone(),
                                run: i,
                                seed,
                                source,
                            });
                        break;
                    }
                }
            });
        }
    });
    if let Some(e) = failure.into_inner().unwrap_or_else(|p| p.into_inner()) {
        return Err(e);
    }
    if stop() {
        return Err(BudgetError::Cancelled);
    }
    let results = results.into_inner().unwrap_or_else(|p| p.into_inner());
    let indices = index_infos(scn);
    let rows = rows(&vars, &results, &indices, opts.seed_base);
    Ok(Budget {
        nadir_version: env!("CARGO_PKG_VERSION"),
        method: "mc",
        sensitivities: sensitivities(&rows),
        scenario: ScenarioInfo::of(scn),
        runs: opts.runs,
        headline_runs: opts.headline_runs,
        seed_base: opts.seed_base,
        interpretation: "mixed (time × runs) for |mean| + 3 sigma; ensemble (over runs) for the per-run temporal p99.73",
        probability: PROBABILITY,
        indices,
        groups,
        ungrouped_dispersions: ungrouped,
        rows,
        wall_time_s: t0.elapsed().as_secs_f64(),
        runs_made: tasks.len(),
    })
}

/// The axes of every index, as the rows name them.
pub const AXES: [&str; 3] = ["roll_x", "pitch_y", "yaw_z"];

pub(crate) fn rows(
    vars: &[Variant],
    results: &Results,
    indices: &[IndexInfo],
    seed: u64,
) -> Vec<Row> {
    let mut rows = Vec::new();
    let per = |v: usize, ix: usize, a: usize| -> Vec<RunIndex> {
        // An inactive group is the nominal variant.
        let v = if vars[v].inactive { 0 } else { v };
        results[v]
            .iter()
            .flatten()
            .filter_map(|r| r.get(ix).map(|x| x[a]))
            .collect()
    };
    for (ix, info) in indices.iter().enumerate() {
        for (a, axis) in AXES.iter().enumerate() {
            let tag = |v: &str| format!("{}/{}/{}", v, info.id, axis);
            let floor_runs = per(0, ix, a);
            let floor = mixed(&floor_runs, seed, &tag("nominal"));
            let (mut sum_mean, mut sum_var) = (floor.mean, floor.sigma * floor.sigma);
            for (v, var) in vars.iter().enumerate() {
                let runs = per(v, ix, a);
                let m = if v == 0 {
                    floor.clone()
                } else {
                    mixed(&runs, seed, &tag(&var.id))
                };
                let is_group = v > 0 && v + 1 < vars.len();
                let contrib =
                    is_group.then(|| contribution((m.mean, m.sigma), (floor.mean, floor.sigma)));
                if let Some([mu, _, _]) = contrib {
                    // The signed variance difference: a group below the floor (sampling, or a
                    // source set below its nominal value) takes its share off the sum.
                    sum_mean += mu;
                    sum_var += m.sigma * m.sigma - floor.sigma * floor.sigma;
                }
                let contrib_ci = (is_group && !var.inactive)
                    .then(|| contribution_ci95(&runs, &floor_runs, seed, &tag(&var.id)))
                    .flatten();
                if v + 1 == vars.len() {
                    rows.push(Row {
                        variant: "sum_of_groups".into(),
                        class: "-".into(),
                        index: info.id.clone(),
                        axis,
                        runs: 0,
                        mixed: Mixed::summed(sum_mean, sum_var.max(0.0).sqrt()),
                        contribution: None,
                        contribution_ci95: None,
                    });
                }
                rows.push(Row {
                    variant: var.id.clone(),
                    class: var.class.clone(),
                    index: info.id.clone(),
                    axis,
                    runs: if var.inactive { 0 } else { var.runs },
                    mixed: m,
                    contribution: contrib,
                    contribution_ci95: contrib_ci,
                });
            }
        }
    }
    rows
}

/// `budget.csv`: one line per row.
pub fn write_csv<W: std::io::Write>(b: &Budget, w: &mut W) -> std::io::Result<()> {
    writeln!(
        w,
        "variant,class,index,axis,runs,mean_deg,sigma_deg,index_9973_deg,index_9973_ci95_lo_deg,index_9973_ci95_hi_deg,\
         ensemble_p9973_mean_deg,ensemble_p9973_max_deg,ensemble_q9973_lower95_deg,ensemble_q9973_upper95_deg,\
         contribution_mean_deg,contribution_sigma_deg,contribution_9973_deg,\
         contribution_9973_ci95_lo_deg,contribution_9973_ci95_hi_deg"
    )?;
    let f = |x: f64| {
        if x.is_finite() {
            format!("{x}")
        } else {
            String::new()
        }
    };
    let o = |x: Option<f64>| x.map_or(String::new(), f);
    for r in &b.rows {
        let m = &r.mixed;
        let c = r.contribution;
        writeln!(
            w,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            r.variant,
            r.class,
            r.index,
            r.axis,
            r.runs,
            f(m.mean),
            f(m.sigma),
            f(m.index_9973),
            o(m.index_9973_ci95.map(|c| c[0])),
            o(m.index_9973_ci95.map(|c| c[1])),
            o(m.ensemble_p9973_mean),
            o(m.ensemble_p9973_max),
            o(m.ensemble_q9973_bounds95.and_then(|c| c[0])),
            o(m.ensemble_q9973_bounds95.and_then(|c| c[1])),
            o(c.map(|c| c[0])),
            o(c.map(|c| c[1])),
            o(c.map(|c| c[2])),
            o(r.contribution_ci95.map(|c| c[0])),
            o(r.contribution_ci95.map(|c| c[1])),
        )?;
    }
    Ok(())
}

/// What `nadir budget` wrote.
#[derive(Debug)]
pub struct BudgetReport {
    /// The budget.
    pub budget: Budget,
    /// The output folder.
    pub out_dir: std::path::PathBuf,
    /// What the folder's checks cleaned up or noticed.
    pub notes: Vec<String>,
}

/// Open the folder (before any run), run the budget, write `budget.json`,
/// `budget.csv`, the figure and `report.html` (staged, in place at commit).
pub fn run_and_write(
    scn: &Scenario,
    opts: &BudgetOptions,
    out_dir: &std::path::Path,
    force: bool,
    progress: &(dyn Fn(usize) + Sync),
    stop: &(dyn Fn() -> bool + Sync),
) -> Result<BudgetReport, BudgetWriteError> {
    write_with_engine(out_dir, force, &[], || {
        Ok((run_budget(scn, opts, progress, stop)?, Vec::new()))
    })
}

/// Extra files an engine writes beside the budget's own: (name, bytes).
pub type ExtraFiles = Vec<(&'static str, Vec<u8>)>;

/// Open the folder (before the engine runs), run `engine`, write
/// `budget.json`, `budget.csv`, the figure, `report.html` and the engine's
/// `extra` files (named in advance), all staged and put in place at commit.
pub fn write_with_engine(
    out_dir: &std::path::Path,
    force: bool,
    extra: &[&'static str],
    engine: impl FnOnce() -> Result<(Budget, ExtraFiles), BudgetError>,
) -> Result<BudgetReport, BudgetWriteError> {
    use crate::outputs::outdir::{OpenOptions, OutputDir};
    let mut will_write = vec![
        BUDGET_JSON,
        BUDGET_CSV,
        BUDGET_FIGURE_PNG,
        BUDGET_FIGURE_SVG,
        BUDGET_REPORT,
    ];
    will_write.extend_from_slice(extra);
    let dir = OutputDir::open(
        out_dir,
        OpenOptions {
            force,
            command: "budget",
            will_write: &will_write,
        },
    )
    .map_err(BudgetWriteError::Folder)?;
    let (budget, files) = engine()?;
    let json = serde_json::to_string_pretty(&budget).map_err(|e| {
        BudgetWriteError::Output(crate::outputs::outdir::OutputError::Io {
            path: BUDGET_JSON.into(),
            message: e.to_string(),
        })
    })?;
    dir.write(BUDGET_JSON, json.as_bytes())?;
    dir.write_with(BUDGET_CSV, |w| write_csv(&budget, w))?;
    for (name, bytes) in &files {
        dir.write(name, bytes)?;
    }
    write_figure_and_report(&dir, &budget)?;
    let (out_dir, notes) = dir.commit()?;
    Ok(BudgetReport {
        budget,
        out_dir,
        notes,
    })
}

/// The figure (PNG, SVG) and `report.html`, which embeds the PNG.
fn write_figure_and_report(
    dir: &crate::outputs::outdir::OutputDir,
    b: &Budget,
) -> Result<(), crate::outputs::outdir::OutputError> {
    use crate::outputs::figures::{render_png, render_svg};
    let fig = figure(b);
    let png = dir.write_path(BUDGET_FIGURE_PNG, |p| render_png(&fig, p))?;
    let bytes = std::fs::read(&png).map_err(|e| crate::outputs::outdir::OutputError::Io {
        path: png.display().to_string(),
        message: e.to_string(),
    })?;
    dir.write_path(BUDGET_FIGURE_SVG, |p| render_svg(&fig, p))?;
    dir.write(BUDGET_REPORT, render_report(b, &bytes).as_bytes())
}

/// Errors of [`run_and_write`].
#[derive(Debug, thiserror::Error)]
pub enum BudgetWriteError {
    /// The output folder was refused.
    #[error(transparent)]
    Folder(crate::outputs::outdir::OutputError),
    /// The budget failed.
    #[error(transparent)]
    Budget(#[from] BudgetError),
    /// Writing failed.
    #[error(transparent)]
    Output(#[from] crate::outputs::outdir::OutputError),
}

/// A small hand-made budget for the figure's and the report's tests.
#[cfg(test)]
pub(crate) mod sample {
    use super::*;

    fn mixed(index: f64, ci: Option<[f64; 2]>) -> Mixed {
        Mixed {
            index_9973: index,
            index_9973_ci95: ci,
            ..Mixed::summed(0.0, index / 3.0)
        }
    }

    fn row(variant: &str, index: &str, axis: &'static str, value: f64) -> Row {
        Row {
            variant: variant.into(),
            class: "-".into(),
            index: index.into(),
            axis,
            runs: 3,
            mixed: mixed(value, Some([0.9 * value, 1.2 * value])),
            contribution: None,
            contribution_ci95: None,
        }
    }

    /// Three groups run (`es_mount_bias` 0.012, `es_harmonics` 0.004,
    /// `gyro_noise_drift` 0.0007 on every index and axis, each with an
    /// interval), the rest not run; floor 0.003, sum 0.0135, all sources
    /// 0.014 [0.0126, 0.0168]; `headline_runs` as given.
    pub fn budget(headline_runs: usize) -> Budget {
        let on = [
            ("es_mount_bias", 0.012),
            ("es_harmonics", 0.004),
            ("gyro_noise_drift", 0.0007),
        ];
        let value = |id: &str| on.iter().find(|g| g.0 == id).map(|g| g.1);
        let mut rows = Vec::new();
        for index in ["AKE", "APE"] {
            for axis in AXES {
                rows.push(row("nominal", index, axis, 0.003));
                for g in &groups::GROUPS {
                    let c = value(g.id).unwrap_or(0.0);
                    rows.push(Row {
                        class: g.class.into(),
                        runs: if value(g.id).is_some() { 3 } else { 0 },
                        contribution: Some([c, 0.0, c]),
                        contribution_ci95: value(g.id).map(|c| [0.8 * c, 1.3 * c]),
                        ..row(g.id, index, axis, 0.003 + c)
                    });
                }
                rows.push(Row {
                    mixed: Mixed::summed(0.0135, 0.0),
                    ..row("sum_of_groups", index, axis, 0.0)
                });
                rows.push(row("all_sources", index, axis, 0.014));
            }
        }
        Budget {
            nadir_version: "test",
            method: "mc",
            scenario: ScenarioInfo {
                source: "t.toml".into(),
                fnv1a64: "0".into(),
                toml: "seed = 1\n".into(),
            },
            runs: 3,
            headline_runs,
            seed_base: 1,
            interpretation: "mixed",
            probability: PROBABILITY,
            indices: ["AKE", "APE"]
                .map(|id| IndexInfo {
                    id: id.into(),
                    meaning: format!("{id} meaning"),
                })
                .to_vec(),
            groups: groups::GROUPS
                .iter()
                .map(|g| GroupInfo {
                    id: g.id,
                    name: g.name,
                    class: g.class,
                    keys_differing: Vec::new(),
                    dispersed: Vec::new(),
                    run: value(g.id).is_some(),
                })
                .collect(),
            ungrouped_dispersions: Vec::new(),
            sensitivities: sensitivities(&rows),
            rows,
            wall_time_s: 1.0,
            runs_made: 3 * 4 + headline_runs,
        }
    }
}
