//! `summary.json`: the scenario, the seed, the wall time, every metric of
//! docs/model.md#metrics, the filter-consistency statistics and the paper's claims table.
//!
//! Claims and their pass rules (each per axis where it has axes):
//! * estimation error p99.73 < 0.02°;
//! * residual drift p99.73 < 0.05 deg/h;
//! * pointing error p99.73 ≤ 0.02° (paper: "of the order of 0.01 to 0.02°");
//! * drift rate p99.73 < 5e-5 deg/s;
//! * pointing without orbit-rate compensation degrades by ~0.2°: the largest
//!   per-axis increase of the pointing p99.73 between a second run with
//!   `control.orbit_rate_compensation = false` and the nominal run; passes
//!   within a factor of two (0.1° ..= 0.4°);
//! * the filter's ω0E matches the SPS-derived pitch orbit-rate variation:
//!   RMS(ω̂0E − ω0E,SPS) / RMS(ω0E,SPS) over the steady state; passes below 0.2.

use crate::metrics::{AxesStats, ChiSquareSummary};
use crate::run::RunResult;
use crate::scenario::Scenario;
use crate::DEG;
use nadir_geometry::consts::S_PER_H;
use serde::Serialize;

/// The scenario as run.
#[derive(Clone, Debug, Serialize)]
pub struct ScenarioInfo {
    /// Where it came from.
    pub source: String,
    /// FNV-1a 64 of the effective TOML text, hex.
    pub fnv1a64: String,
    /// The effective scenario (after merging over the paper's defaults and `--set`).
    pub toml: String,
}

impl ScenarioInfo {
    /// Source, hash and effective text of `scn`.
    pub fn of(scn: &Scenario) -> ScenarioInfo {
        ScenarioInfo {
            source: scn.source_name.clone(),
            fnv1a64: format!(
                "{:016x}",
                nadir_truth::rng::fnv1a64(scn.effective_toml.as_bytes())
            ),
            toml: scn.effective_toml.clone(),
        }
    }
}

/// Metrics of one run in output units.
#[derive(Clone, Debug, Serialize)]
pub struct MetricsOut {
    /// Estimation error, deg.
    pub estimation_error_deg: AxesStats,
    /// Residual drift, deg/h.
    pub residual_drift_deg_h: AxesStats,
    /// Pointing error, deg.
    pub pointing_error_deg: AxesStats,
    /// Drift rate, deg/s.
    pub drift_rate_deg_s: AxesStats,
    /// The windowed pointing indices (RPE, PDE; docs/model.md#budget), in
    /// the runs that compute them (`nadir budget`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub windowed: Option<WindowedOut>,
}

/// RPE and PDE of one run, deg.
#[derive(Clone, Debug, Serialize)]
pub struct WindowedOut {
    /// One per RPE window.
    pub rpe: Vec<RpeOut>,
    /// PDE block length, s.
    pub pde_window_s: f64,
    /// PDE separation, s.
    pub pde_separation_s: f64,
    /// PDE, deg.
    pub pde_deg: AxesStats,
}

/// The RPE over one window.
#[derive(Clone, Debug, Serialize)]
pub struct RpeOut {
    /// Window length, s.
    pub window_s: f64,
    /// RPE, deg.
    pub rpe_deg: AxesStats,
}

/// Filter consistency.
#[derive(Clone, Debug, Serialize)]
pub struct ConsistencyOut {
    /// NEES of attitude + drift (6 dof), every 8th cycle of the steady state.
    pub nees_att_drift: ChiSquareSummary,
    /// NIS of applied earth-sensor updates (2 dof).
    pub es_nis: ChiSquareSummary,
    /// NIS of applied sun-sensor updates (2 dof).
    pub dss_nis: ChiSquareSummary,
}

/// ω0E comparison, steady state.
#[derive(Clone, Debug, Serialize)]
pub struct Omega0eOut {
    /// RMS of the SPS-derived variation −ω_y,SPS − ω0, rad/s.
    pub rms_sps_variation_rad_s: f64,
    /// Max |SPS-derived variation|, rad/s.
    pub max_sps_variation_rad_s: f64,
    /// RMS(ω̂0E − SPS-derived), rad/s.
    pub rms_est_minus_sps_rad_s: f64,
    /// RMS of the truth variation h/r² − ω0, rad/s.
    pub rms_truth_variation_rad_s: f64,
    /// RMS(ω̂0E − truth), rad/s.
    pub rms_est_minus_truth_rad_s: f64,
}

/// The comparison run without orbit-rate compensation.
#[derive(Clone, Debug, Serialize)]
pub struct NoCompensationOut {
    /// Pointing error, deg.
    pub pointing_error_deg: AxesStats,
    /// p99.73 increase per axis (x, y, z), deg.
    pub p9973_increase_deg: [f64; 3],
    /// Wall time of that loop, s.
    pub wall_time_s: f64,
}

/// One row of the claims table.
#[derive(Clone, Debug, Serialize)]
pub struct Claim {
    /// What the paper claims.
    pub claim: String,
    /// The paper's number, as it states it.
    pub paper_value: String,
    /// Our number.
    pub nadir_value: f64,
    /// Its unit.
    pub unit: String,
    /// The statistic used.
    pub statistic: String,
    /// Whether our number meets the claim (false when it could not be evaluated).
    pub pass: bool,
    /// False when the claim could not be evaluated in this run (e.g. `--no-compare`).
    pub evaluated: bool,
    /// For a claim with an upper bound: the bound divided by our number
    /// (how many times better than the paper's value).
    pub better_than_paper_factor: Option<f64>,
    /// More than [`DISCREPANCY_FACTOR`] times better than the paper's value:
    /// a discrepancy worth explaining (an idealised world?), not only a pass.
    pub discrepancy: bool,
    /// Why the claim was not evaluated, or what its verdict rests on (an inconsistent
    /// filter); `None` when nothing is to be said.
    pub note: Option<String>,
}

/// The paper's estimation-error claim, per axis: better than 0.02° (§4,
/// Fig. 7); the budget's AKE requirement.
pub const ESTIMATION_ERROR_CLAIM_DEG: f64 = 0.02;

/// The paper's pointing claim with the filter in the loop, per axis: "of the
/// order of 0.01 to 0.02°" (§4, Fig. 10), taken at its upper end; the
/// budget's APE requirement.
pub const POINTING_ERROR_CLAIM_DEG: f64 = 0.02;

/// The claims that need the filter in the loop for the whole window (per axis: ", roll (x)" …).
const POINTING_IN_LOOP_CLAIM: &str = "pointing error, filter in the loop";
/// The orbit-rate compensation claim (made by its twin run, in or out of the loop).
const DEGRADATION_CLAIM: &str = "pointing degradation without orbit-rate compensation";

/// A result this many times better than the paper's bound is flagged.
pub const DISCREPANCY_FACTOR: f64 = 5.0;

/// (factor, flag) of a value against an upper bound.
fn against_bound(value: f64, bound: f64) -> (Option<f64>, bool) {
    if !(value.is_finite() && value > 0.0) {
        return (None, false);
    }
    let f = bound / value;
    (Some(f), f > DISCREPANCY_FACTOR)
}

impl Claim {
    /// "pass", "FAIL" or "skipped".
    pub fn verdict(&self) -> &'static str {
        match (self.evaluated, self.pass) {
            (false, _) => "skipped",
            (true, true) => "pass",
            (true, false) => "FAIL",
        }
    }
}

/// The claims that rest on the filter in the loop are not evaluated unless it was in the loop
/// for the whole steady-state window; every claim that rests on the filter's estimate notes an
/// inconsistent filter (docs/model.md#consistency).
fn qualify_claims(claims: &mut [Claim], m: &crate::run::RunMetrics, nees: &ChiSquareSummary) {
    let in_loop = m.n_cycles_steady_filter_in_loop;
    let whole = in_loop == m.n_cycles_steady && in_loop > 0;
    let v = nees.verdict;
    let caveat = v.inconsistent().then(|| {
        let kind = if v.sigma_scale > 1.0 {
            "over-confident"
        } else {
            "conservative"
        };
        format!(
            "the filter is inconsistent ({kind}): mean NEES {:.3} against {} dof, its σ off by ×{:.2}",
            nees.mean, nees.dof, v.sigma_scale
        )
    });
    for c in claims
        .iter_mut()
        .filter(|c| !c.claim.starts_with(DEGRADATION_CLAIM))
    {
        if c.claim.starts_with(POINTING_IN_LOOP_CLAIM) && !whole {
            c.evaluated = false;
            c.pass = false;
            c.note = Some(format!(
                "not evaluated: the filter was in the loop for {in_loop} of the window's {} cycles",
                m.n_cycles_steady
            ));
        } else if c.note.is_none() {
            c.note.clone_from(&caveat);
        }
    }
}

/// Counters of the run.
#[derive(Clone, Debug, Serialize)]
pub struct CountersOut {
    /// Flight-software cycles.
    pub fsw_cycles: u64,
    /// Cycles in the steady-state window.
    pub fsw_cycles_steady_state: u64,
    /// Of those, cycles with the filter in the control loop.
    pub fsw_cycles_steady_state_filter_in_loop: u64,
    /// ES updates applied.
    pub es_updates: u32,
    /// ES samples gated.
    pub es_gated: u32,
    /// DSS updates applied.
    pub dss_updates: u32,
    /// DSS samples gated.
    pub dss_gated: u32,
    /// Covariance repairs.
    pub covariance_resets: u64,
    /// Time-series rows.
    pub timeseries_rows: usize,
    /// Events.
    pub events: usize,
}

/// The duration-dependent times of a run (`"auto"` keys resolved).
#[derive(Clone, Debug, Serialize)]
pub struct Windows {
    /// Steady-state metric window start, s.
    pub steady_state_start_s: f64,
    /// `"auto"` or `"given"`.
    pub steady_state_start_from: &'static str,
    /// Filter in the control loop after, s.
    pub filter_in_loop_after_s: f64,
    /// `"auto"` or `"given"`.
    pub filter_in_loop_after_from: &'static str,
}

/// `summary.json`.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    /// nadir version.
    pub nadir_version: &'static str,
    /// The scenario.
    pub scenario: ScenarioInfo,
    /// Master seed.
    pub seed: u64,
    /// Simulated duration, s.
    pub duration_s: f64,
    /// The same in nodal orbits of the scenario's orbit.
    pub duration_orbits: f64,
    /// Steady-state window start, s.
    pub steady_state_start_s: f64,
    /// The duration-dependent times used, and how each was set.
    pub windows: Windows,
    /// Wall time of the simulation loop, s.
    pub wall_time_s: f64,
    /// Metrics (steady state).
    pub metrics: MetricsOut,
    /// Filter consistency (steady state).
    pub consistency: ConsistencyOut,
    /// ω0E vs SPS and truth.
    pub omega0e: Omega0eOut,
    /// The comparison run, when made.
    pub no_orbit_rate_compensation: Option<NoCompensationOut>,
    /// Counters.
    pub counters: CountersOut,
    /// The flight software's fault detection, isolation and recovery.
    pub fdir: FdirOut,
    /// The claims table.
    pub claims: Vec<Claim>,
}

/// `fdir` in summary.json (docs/outputs.md).
#[derive(Clone, Debug, Serialize)]
pub struct FdirOut {
    /// `fdir.enabled`.
    pub enabled: bool,
    /// Every alarm raised at least once, in bit order.
    pub alarms: Vec<FdirAlarmOut>,
    /// The alarms still active at the end of the run.
    pub active_alarms_at_end: Vec<&'static str>,
    /// The mode restriction at the end: `nominal`, `direct_sensor` or `safe`.
    pub mode_cap_at_end: &'static str,
    /// The mode transitions (the first 64).
    pub mode_transitions: Vec<ModeTransitionOut>,
    /// Every mode transition.
    pub n_mode_transitions: u64,
    /// Filter re-initialisations from the sensors.
    pub filter_reinits: u32,
    /// Cheap covariance health checks (symmetry, diagonal) made.
    pub covariance_health_checks: u64,
    /// LDLᵀ factorisations of the covariance made.
    pub covariance_factorisations: u64,
    /// Health checks or factorisations that failed.
    pub covariance_health_failures: u32,
    /// NIS windows evaluated.
    pub nis_windows: u32,
    /// Largest window Σ NIS over its threshold (< 1: no window failed).
    pub max_window_nis_ratio: f64,
    /// Largest window √M |mean normalised innovation| over its threshold.
    pub max_bias_ratio: f64,
    /// Attitude-covariance re-openings after gated ES samples.
    pub es_reopened: u32,
    /// The same after gated DSS samples.
    pub dss_reopened: u32,
    /// The wheels the controller's tachometer monitor declared failed, with the time.
    pub wheels_failed: Vec<WheelFailedOut>,
    /// The six-channel gyro's redundancy management (`null` with three channels).
    pub gyro: Option<GyroRedundancyOut>,
}

/// `fdir.gyro` in summary.json: the six-channel gyro's parity tests.
#[derive(Clone, Debug, Serialize)]
pub struct GyroRedundancyOut {
    /// Channels isolated, with the time, in channel order.
    pub isolated: Vec<GyroIsolationOut>,
    /// Channels in use at the end.
    pub channels_in_use_at_end: Vec<u8>,
    /// A fault detected that could not be isolated (four channels left), at the end.
    pub parity_alarm_at_end: bool,
    /// Cycles with a spike excluded from the solution.
    pub spikes_excluded: u32,
    /// Parity windows evaluated.
    pub windows: u32,
    /// Largest windowed parity rate, deg/h (the threshold is `fdir.gyro.parity_threshold_deg_h`).
    pub max_window_rate_deg_h: f64,
    /// Largest slow-window parity rate after its learnt bias, deg/h (threshold
    /// `fdir.gyro.slow_threshold_deg_h`).
    pub max_slow_deviation_deg_h: f64,
    /// Cycles whose channels could not be solved (increment zero).
    pub unsolvable_cycles: u32,
}

/// One isolated gyro channel.
#[derive(Clone, Debug, Serialize)]
pub struct GyroIsolationOut {
    /// Channel, 0 … 5.
    pub channel: u8,
    /// Isolation time, s.
    pub t_s: f64,
}

/// One wheel declared failed.
#[derive(Clone, Debug, Serialize)]
pub struct WheelFailedOut {
    /// Wheel index (0 …).
    pub wheel: usize,
    /// When it was declared failed, s.
    pub t_s: f64,
}

/// One FDIR alarm of the run.
#[derive(Clone, Debug, Serialize)]
pub struct FdirAlarmOut {
    /// Its name (`nadir_fsw::fdir::alarm::NAMES`).
    pub name: &'static str,
    /// When it was first raised, s.
    pub first_t_s: f64,
    /// Times raised.
    pub times_raised: u32,
    /// Still active at the end.
    pub active_at_end: bool,
}

/// One mode transition.
#[derive(Clone, Debug, Serialize)]
pub struct ModeTransitionOut {
    /// Time, s.
    pub t_s: f64,
    /// From (`direct_sensor`, `filter_in_loop`, `safe`).
    pub from: &'static str,
    /// To.
    pub to: &'static str,
}

fn mode_name(m: nadir_fsw::Mode) -> &'static str {
    match m {
        nadir_fsw::Mode::DirectSensor => "direct_sensor",
        nadir_fsw::Mode::FilterInLoop => "filter_in_loop",
        nadir_fsw::Mode::Safe => "safe",
    }
}

/// The run's FDIR record.
fn fdir_out(scn: &Scenario, a: &RunResult) -> FdirOut {
    use nadir_fsw::fdir::{alarm, ModeCap};
    let r = &a.metrics.fdir;
    let st = &r.status;
    let alarms = (0..alarm::N)
        .filter_map(|i| {
            st.first_raised_t_ns[i].map(|t| FdirAlarmOut {
                name: alarm::NAMES[i],
                first_t_s: t as f64 * 1e-9,
                times_raised: st.n_raised[i],
                active_at_end: st.alarms & (1 << i) != 0,
            })
        })
        .collect();
    FdirOut {
        enabled: scn.fsw.fdir.enabled,
        alarms,
        active_alarms_at_end: (0..alarm::N)
            .filter(|i| st.alarms & (1 << i) != 0)
            .map(|i| alarm::NAMES[i])
            .collect(),
        mode_cap_at_end: match st.cap {
            ModeCap::Nominal => "nominal",
            ModeCap::DirectSensor => "direct_sensor",
            ModeCap::Safe => "safe",
        },
        mode_transitions: r
            .transitions
            .iter()
            .map(|(t, from, to)| ModeTransitionOut {
                t_s: *t as f64 * 1e-9,
                from: mode_name(*from),
                to: mode_name(*to),
            })
            .collect(),
        n_mode_transitions: r.n_transitions,
        filter_reinits: st.n_reinits,
        covariance_health_checks: st.n_health_checks,
        covariance_factorisations: st.n_factorisations,
        covariance_health_failures: st.n_health_failures,
        nis_windows: st.n_windows,
        max_window_nis_ratio: st.max_window_ratio,
        max_bias_ratio: st.max_bias_ratio,
        es_reopened: st.n_es_reopened,
        dss_reopened: st.n_dss_reopened,
        wheels_failed: r
            .wheel_failed_t_ns
            .iter()
            .enumerate()
            .filter_map(|(w, t)| {
                t.map(|t| WheelFailedOut {
                    wheel: w,
                    t_s: t as f64 * 1e-9,
                })
            })
            .collect(),
        gyro: scn.gyro_six_channel.map(|_| gyro_out(&r.gyro)),
    }
}

fn gyro_out(g: &nadir_fsw::gyro_redundancy::RedundancyStatus) -> GyroRedundancyOut {
    let channels = 0..nadir_fsw::gyro_redundancy::N_CHANNELS as u8;
    GyroRedundancyOut {
        isolated: channels
            .clone()
            .filter_map(|c| {
                g.isolated_t_ns[c as usize].map(|t| GyroIsolationOut {
                    channel: c,
                    t_s: t as f64 * 1e-9,
                })
            })
            .collect(),
        channels_in_use_at_end: channels.filter(|c| g.used_mask & (1 << c) != 0).collect(),
        parity_alarm_at_end: g.alarm,
        spikes_excluded: g.n_spikes_excluded,
        windows: g.n_windows,
        max_window_rate_deg_h: g.max_window_rate_rad_s.to_degrees() * 3600.0,
        max_slow_deviation_deg_h: g.max_slow_deviation_rad_s.to_degrees() * 3600.0,
        unsolvable_cycles: g.n_unsolvable,
    }
}

/// A run in which FDIR raised an alarm: every claim says so in its note (the result is
/// flagged, never silently wrong).
fn flag_fdir_alarms(claims: &mut [Claim], fdir: &FdirOut) {
    if fdir.alarms.is_empty() && fdir.wheels_failed.is_empty() {
        return;
    }
    let mut names: Vec<String> = fdir.alarms.iter().map(|a| a.name.to_string()).collect();
    names.extend(
        fdir.wheels_failed
            .iter()
            .map(|w| format!("wheel {} failed", w.wheel)),
    );
    let msg = format!(
        "FDIR raised alarms during the run: {} (summary.json fdir)",
        names.join(", ")
    );
    for c in claims.iter_mut() {
        c.note = Some(match c.note.take() {
            Some(n) => format!("{n}; {msg}"),
            None => msg.clone(),
        });
    }
}

fn metrics_out(r: &RunResult) -> MetricsOut {
    let m = &r.metrics;
    MetricsOut {
        estimation_error_deg: m.estimation_error().stats(DEG, "deg"),
        residual_drift_deg_h: m.residual_drift().stats(DEG * S_PER_H, "deg/h"),
        pointing_error_deg: m.pointing().stats(DEG, "deg"),
        drift_rate_deg_s: m.drift_rate().stats(DEG, "deg/s"),
        windowed: m.windowed.as_ref().map(|w| {
            let spec = w.spec();
            let h = r.cycle_s;
            WindowedOut {
                rpe: (0..spec.rpe.len())
                    .map(|k| RpeOut {
                        window_s: spec.rpe[k] as f64 * h,
                        rpe_deg: w.rpe(k).stats(DEG, "deg"),
                    })
                    .collect(),
                pde_window_s: spec.pde_block as f64 * h,
                pde_separation_s: (spec.pde_block * spec.pde_lag_blocks) as f64 * h,
                pde_deg: w.pde().stats(DEG, "deg"),
            }
        }),
    }
}

const AXES: [&str; 3] = ["roll (x)", "pitch (y)", "yaw (z)"];

fn from(auto: bool) -> &'static str {
    if auto {
        "auto"
    } else {
        "given"
    }
}

/// Build the summary of a run (and of its no-compensation twin, if made).
pub fn summarize(scn: &Scenario, a: &RunResult, b: Option<&RunResult>) -> Summary {
    let metrics = metrics_out(a);
    let m = &a.metrics;
    let no_comp = b.map(|b| no_compensation(b, &metrics));
    let omega0e = omega0e_out(a);
    let mut claims = axis_claims(&metrics);
    claims.push(degradation_claim(no_comp.as_ref()));
    claims.push(omega0e_claim(&omega0e));
    let nees = m.nees.summary();
    qualify_claims(&mut claims, m, &nees);
    let fdir = fdir_out(scn, a);
    flag_fdir_alarms(&mut claims, &fdir);
    Summary {
        nadir_version: env!("CARGO_PKG_VERSION"),
        scenario: ScenarioInfo::of(scn),
        seed: scn.seed,
        duration_s: scn.duration_s(),
        duration_orbits: scn.duration_s() / scn.orbit.nodal_period_s,
        steady_state_start_s: scn.steady_state_start_ns as f64 / 1e9,
        windows: windows(scn),
        wall_time_s: a.wall_time_s,
        metrics,
        consistency: ConsistencyOut {
            nees_att_drift: nees,
            es_nis: m.es_nis.summary(),
            dss_nis: m.dss_nis.summary(),
        },
        omega0e,
        no_orbit_rate_compensation: no_comp,
        counters: counters(a),
        fdir,
        claims,
    }
}

/// The per-axis claims of the paper's §4 (p99.73 of |·|, steady state).
fn axis_claims(metrics: &MetricsOut) -> Vec<Claim> {
    let mut claims = Vec::new();
    let mut per_axis =
        |name: &str, stats: &AxesStats, paper: &str, unit: &str, bound: f64, strict: bool| {
            for (i, s) in stats.axes().iter().enumerate() {
                let v = s.p9973_abs;
                let ok = if strict { v < bound } else { v <= bound };
                let (factor, discrepancy) = against_bound(v, bound);
                claims.push(Claim {
                    claim: format!("{name}, {}", AXES[i]),
                    paper_value: paper.to_string(),
                    nadir_value: s.p9973_abs,
                    unit: unit.to_string(),
                    statistic: "p99.73 of |·|, steady state".into(),
                    pass: v.is_finite() && ok,
                    evaluated: true,
                    better_than_paper_factor: factor,
                    discrepancy,
                    note: None,
                });
            }
        };
    let m = metrics;
    per_axis(
        "estimation error",
        &m.estimation_error_deg,
        "< 0.02",
        "deg",
        ESTIMATION_ERROR_CLAIM_DEG,
        true,
    );
    per_axis(
        "residual drift",
        &m.residual_drift_deg_h,
        "< 0.05",
        "deg/h",
        0.05,
        true,
    );
    per_axis(
        POINTING_IN_LOOP_CLAIM,
        &m.pointing_error_deg,
        "0.01 to 0.02",
        "deg",
        POINTING_ERROR_CLAIM_DEG,
        false,
    );
    per_axis(
        "drift rate",
        &m.drift_rate_deg_s,
        "< 5e-5",
        "deg/s",
        5e-5,
        true,
    );
    claims
}

/// The run without orbit-rate compensation, against the nominal run.
fn no_compensation(b: &RunResult, metrics: &MetricsOut) -> NoCompensationOut {
    let pe = b.metrics.pointing().stats(DEG, "deg");
    let nominal = &metrics.pointing_error_deg;
    let inc = [
        pe.roll_x.p9973_abs - nominal.roll_x.p9973_abs,
        pe.pitch_y.p9973_abs - nominal.pitch_y.p9973_abs,
        pe.yaw_z.p9973_abs - nominal.yaw_z.p9973_abs,
    ];
    NoCompensationOut {
        pointing_error_deg: pe,
        p9973_increase_deg: inc,
        wall_time_s: b.wall_time_s,
    }
}

/// The paper's ~0.2° pointing degradation without orbit-rate compensation
/// (not evaluated without the comparison run).
fn degradation_claim(no_comp: Option<&NoCompensationOut>) -> Claim {
    let worst_inc = no_comp.map(|n| {
        n.p9973_increase_deg
            .iter()
            .cloned()
            .fold(f64::NAN, f64::max)
    });
    Claim {
        claim: format!("{DEGRADATION_CLAIM} (largest per-axis p99.73 increase)"),
        paper_value: "~0.2".into(),
        nadir_value: worst_inc.unwrap_or(f64::NAN),
        unit: "deg".into(),
        statistic:
            "p99.73(no compensation) − p99.73(nominal); pass within a factor 2 (0.1 ..= 0.4)".into(),
        pass: worst_inc.is_some_and(|v| (0.1..=0.4).contains(&v)),
        evaluated: worst_inc.is_some(),
        better_than_paper_factor: None,
        discrepancy: false,
        note: None,
    }
}

/// ω0E against the SPS-derived and the true pitch orbit-rate variation.
fn omega0e_out(a: &RunResult) -> Omega0eOut {
    let m = &a.metrics;
    Omega0eOut {
        rms_sps_variation_rad_s: m.omega0e_sps().rms(),
        max_sps_variation_rad_s: m.omega0e_sps().max_abs(),
        rms_est_minus_sps_rad_s: m.omega0e_minus_sps().rms(),
        rms_truth_variation_rad_s: m.omega0e_truth().rms(),
        rms_est_minus_truth_rad_s: m.omega0e_minus_truth().rms(),
    }
}

/// The paper's Figs. 6 and 9: the filter's ω0E matches the SPS-derived variation.
fn omega0e_claim(omega0e: &Omega0eOut) -> Claim {
    let ratio = omega0e.rms_est_minus_sps_rad_s / omega0e.rms_sps_variation_rad_s;
    Claim {
        claim: "filter ω0E matches the SPS-derived pitch orbit-rate variation".into(),
        paper_value: "matches (Figs. 6 and 9)".into(),
        nadir_value: ratio,
        unit: "-".into(),
        statistic: "RMS(ω̂0E − ω0E,SPS) / RMS(ω0E,SPS), steady state; pass < 0.2".into(),
        pass: ratio.is_finite() && ratio < 0.2,
        evaluated: ratio.is_finite(),
        better_than_paper_factor: None,
        discrepancy: false,
        note: None,
    }
}

/// The duration-dependent times used.
fn windows(scn: &Scenario) -> Windows {
    Windows {
        steady_state_start_s: scn.steady_state_start_ns as f64 / 1e9,
        steady_state_start_from: from(scn.auto_times.steady_state_start),
        filter_in_loop_after_s: scn.control.filter_in_loop_after_s,
        filter_in_loop_after_from: from(scn.auto_times.filter_in_loop_after),
    }
}

/// The run's counters.
fn counters(a: &RunResult) -> CountersOut {
    let m = &a.metrics;
    CountersOut {
        fsw_cycles: m.n_cycles,
        fsw_cycles_steady_state: m.n_cycles_steady,
        fsw_cycles_steady_state_filter_in_loop: m.n_cycles_steady_filter_in_loop,
        es_updates: m.es_updates,
        es_gated: m.es_gated,
        dss_updates: m.dss_updates,
        dss_gated: m.dss_gated,
        covariance_resets: m.covariance_resets,
        timeseries_rows: a.n_rows,
        events: a.n_events,
    }
}
