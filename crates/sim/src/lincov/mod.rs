//! # Linear covariance analysis (`nadir lincov`, `nadir budget --method lincov`)
//!
//! One pass gives the ensemble mean and covariance that a Monte Carlo of the
//! closed loop estimates from hundreds of runs (docs/model.md#lincov).
//!
//! ## Augmented state (truth and filter, Maybeck vol. 1 ch. 6)
//!
//! `X = [e; α; α̇; r; s]`:
//! * `e = x̂ − x` (12, the flight software's layout `kf::idx`): the filter's
//!   estimation error — attitude (the knowledge error of the onboard attitude
//!   w.r.t. the orbit frame), residual drift, ω0E, the two 2ω0 oscillators;
//! * `α, α̇` (3 + 3): the true attitude w.r.t. the orbit frame (the pointing
//!   error: the command is nadir) and its rate; `r` (3): the controller's
//!   low-passed rate;
//! * `s`: the truth's error sources the filter does not model, each a state
//!   only when the scenario has it: the gyro's Gauss–Markov drift, per ES
//!   axis the bias + mount (random constant), the coloured error (one
//!   Gauss–Markov state per correlation time a `choice` dispersion allows,
//!   each with its share of `E[σ²]`: the mixture's autocovariance exactly),
//!   the 1ω0 and 3ω0 harmonics as random constants `(c, s)` on
//!   `sin kω0t, cos kω0t` (exact first and second moments of `A cos p`,
//!   `A sin p` from the amplitude's and phase's distributions,
//!   [`sources`]), the per-orbit 2ω0 amplitude offset (redrawn at each
//!   orbit boundary), the DSS yaw bias (mount and angle biases through the
//!   flight software's yaw processing, [`model::dss_yaw`]); the onboard
//!   orbit frame's error δ from the SPS noise through the fix blend (one
//!   Gauss–Markov state per axis; the onboard attitude is `α + e − δ`, the
//!   knowledge error reported `e_att − δ`, the ES innovation gets `+δ`).
//!
//! The sources the filter models are initial conditions of `e`: the residual
//! drift (fixed drift minus the uplinked compensation, plus scale factor and
//! misalignment at the nadir rate −ω0 about pitch, through the flight
//! software's own gyro correction) gives `e_b(0)` its mean and covariance;
//! the 2ω0 harmonic gives `e_φE(0), e_θE(0)` theirs. Deterministic terms
//! (the paper's 2ω0 amplitudes, a fixed drift) are **means**; the indices
//! read them as the budget does: `p99.73 ≈ |μ| + 3σ` with μ and σ pooled
//! over the steady window (`σ² = ⟨P + m²⟩ − ⟨m⟩²`), the Monte Carlo's mixed
//! statistic.
//!
//! ## Dynamics (continuous, linear, constant coefficients)
//!
//! ```text
//! ė = A_f e + G_e w                     A_f = kf::model::system_matrix (the filter's own)
//!   e_att gets +η (gyro white rate noise), e_b gets −w_rrw and +b_g/τ − w_g
//! α̇ = ω,   I ω̇ = −N α − D ω + τ        gravity gradient and orbit-rate coupling linearised:
//!   I_x φ̈ = −4ω0²(I_y − I_z) φ − ω0 (I_y − I_z − I_x) ψ̇ + τ_x
//!   I_y θ̈ = −3ω0²(I_x − I_z) θ + τ_y
//!   I_z ψ̈ = −ω0²(I_y − I_x) ψ − ω0 (I_z + I_x − I_y) φ̇ + τ_z     (truth inertia)
//! τ = −K_p (α + e_att − δ) − K_d r          (the flight software's Controller, gains read by stepping it)
//! ṙ = (ω̃ − r)/τ_r,  ω̃ = α̇ − e_b + (ω0 e_ψ, 0, −ω0 e_φ) + η
//!   e^{−Δt/τ_r} = 1 − g, g the controller's per-cycle low-pass gain
//! ```
//!
//! Between updates `X ← Φ(nΔt) X`, `P ← Φ P Φᵀ + Q(nΔt)`: Van Loan's
//! exponential over the n whole cycles between two 4 Hz ES updates (7 or 8;
//! one Φ, Q per distinct n, cached) — never a dense step per 32.768 ms
//! cycle. The state splits into blocks that never correlate (the pitch
//! chain, the roll–yaw chain, ω0E: [`engine::blocks`], from the structure of
//! A, Q, P0 and the measurement rows), each propagated on its own.
//!
//! ## Updates (the flight software's gains)
//!
//! The filter's gain sequence comes from the flight software's own
//! covariance recursion ([`gains`]: its `AttitudeFilter` stepped over the same
//! schedule, zero innovations, `K = P⁺ Hᵀ R⁻¹`). With the truth's
//! innovation `ν = −H e + C_s s + v` (v the truth's white noise):
//! `X⁺ = X + U ν`, U the gain on the `e` rows:
//! `P⁺ = P + U C P + (U C P)ᵀ + U (C P Cᵀ + R_truth) Uᵀ`.
//! ES at 4 Hz (roll and pitch), the DSS yaw once per orbit at the first update
//! after the south-pole crossing, the SPS ω0E pseudo-measurement at 1 Hz
//! ([`schedule`]).
//!
//! ## Windowed indices
//! RPE over each `[budget]` window and PDE of the pointing error, the Monte
//! Carlo's definitions, from the window sums' means, variances and
//! cross-covariances with the state, carried beside each block
//! ([`windowed`], equations there).
//!
//! ## Assumptions (also listed per run, `not_modelled`)
//! Small angles about nadir; circular-orbit rate ω0 in the dynamics; the loop
//! closed on the filter from the first update (no direct-sensor mode, no
//! handover blend: the steady window starts after both); zero wheel momentum
//! (no gyroscopic wheel term); the controller's zero-order hold and
//! half-cycle rate delay neglected (ω_n Δt ≈ 2e-3); the Sun on the DSS
//! boresight at the pass; ω0E's truth the filter's own model (with SPS it
//! does not reach the attitude). Not supported (an error names it): the
//! augmented filter options (`[filter]` ES Gauss–Markov, 1ω0, consider
//! states), `dss_updates = "every_sample"` or two-angle DSS updates, SPS
//! outages, no orbit-rate compensation, disturbance torques, the conical-scan
//! earth sensor, earth-sensor glitches.
//!
//! ## References
//! D. K. Geller, "Linear covariance techniques for orbital rendezvous
//! analysis and autonomous onboard mission planning", J. Guidance, Control,
//! and Dynamics 29(6), 2006. F. L. Markley and J. R. Carpenter, "Generalized
//! linear covariance analysis", J. Astronautical Sciences 57, 2009.
//! P. S. Maybeck, Stochastic Models, Estimation, and Control, vol. 1,
//! Academic Press 1979, ch. 6 (truth model versus filter model). C. F. Van
//! Loan, "Computing integrals involving the matrix exponential", IEEE TAC
//! 23(3), 1978.

pub mod budget;
pub mod engine;
pub mod gains;
pub mod kernels;
pub mod model;
pub mod observability;
pub mod overlay;
pub mod schedule;
pub mod sources;
pub mod windowed;

use crate::scenario::{short_number, Scenario};
use nadir_geometry::consts::{RAD_PER_DEG, S_PER_H};
use serde::Serialize;
use std::time::Instant;

pub use engine::{EnvelopeRow, Pass, PassOptions, QUANTITIES};

/// Why LinCov cannot analyse a scenario.
#[derive(Debug, thiserror::Error)]
pub enum LinCovError {
    /// The flight software refused its parameters.
    #[error("flight-software parameters: {0}")]
    Fsw(String),
    /// A feature LinCov does not model.
    #[error("lincov does not model {0}")]
    Unsupported(String),
}

impl From<nadir_fsw::FswConfigError> for LinCovError {
    fn from(e: nadir_fsw::FswConfigError) -> Self {
        LinCovError::Fsw(format!("{} = {} (allowed {})", e.field, e.value, e.allowed))
    }
}

/// One axis of one quantity over the steady window, in output units (deg,
/// deg/s, deg/h).
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct AxisStat {
    /// Pooled mean.
    pub mean: f64,
    /// Pooled 1σ.
    pub sigma: f64,
    /// |mean| + 3σ.
    pub index_9973: f64,
}

/// The result of `nadir lincov` for one scenario.
#[derive(Clone, Debug, Serialize)]
pub struct LinCovRun {
    /// Scenario source.
    pub scenario: String,
    /// Steady window, s.
    pub window_s: [f64; 2],
    /// Per quantity (`knowledge_error_deg`, `pointing_error_deg`,
    /// `drift_rate_deg_s`, `residual_drift_deg_h`): roll, pitch, yaw.
    pub steady: Vec<(String, [AxisStat; 3])>,
    /// State names.
    pub states: Vec<String>,
    /// Sizes of the uncorrelated blocks.
    pub block_sizes: Vec<usize>,
    /// Updates.
    pub steps: usize,
    /// DSS passes fused.
    pub dss_updates: usize,
    /// Wall time, s.
    pub wall_time_s: f64,
    /// What the model leaves out.
    pub not_modelled: Vec<String>,
    /// Where this scenario strains the model's assumptions ([`warnings`]).
    pub warnings: Vec<String>,
    /// The filter's own covariance as observability numbers (the paper's §3.5).
    pub observability: observability::Observability,
    /// The envelopes (not serialised; `lincov_envelopes.csv`).
    #[serde(skip)]
    pub envelopes: Vec<EnvelopeRow>,
    /// The overlay on a Monte Carlo ensemble (`--overlay-runs`), if made.
    pub overlay: Option<OverlayInfo>,
}

/// What `--overlay-runs` compared ([`overlay`]).
#[derive(Clone, Debug, Serialize)]
pub struct OverlayInfo {
    /// Runs of the full nonlinear simulation (seeds `seed + i`, dispersions drawn).
    pub runs: usize,
    /// From this time, s (the steady window's start).
    pub from_s: f64,
    /// Per quantity (`knowledge_error_deg`, `pointing_error_deg`): the
    /// fraction of the runs' samples outside LinCov's mean ± 3σ, roll, pitch, yaw.
    pub outside_3sigma_fraction: Vec<(String, [f64; 3])>,
    /// Wall time of the runs, s.
    pub wall_time_s: f64,
}

/// Output unit of quantity `q` (index into [`QUANTITIES`]): name suffix and factor from SI.
pub fn unit(q: usize) -> (&'static str, f64) {
    match q {
        0 | 1 => ("deg", 1.0 / RAD_PER_DEG),
        2 => ("deg_s", 1.0 / RAD_PER_DEG),
        _ => ("deg_h", S_PER_H / RAD_PER_DEG),
    }
}

/// The SPS schedule and noise LinCov's orbit-frame model holds for, over the
/// keys' `[dispersions]` ranges: a fix no older than the flight software's
/// SPS timeout when the next arrives (else it is SPS-denied between fixes:
/// an outage every interval), and noise well inside its fix gates (else
/// fixes are gated: the blend is no longer linear). The innovation of a
/// blended fix has σ √(1 + k/(2 − k)); LinCov needs 3 of them inside the gate.
fn check_sps(scn: &Scenario) -> Result<(), LinCovError> {
    use crate::scenario::short_limit;
    use sources::key_range;
    let sps = &scn.sps;
    let orb = &scn.fsw.orbit;
    let rate = 1e9 / sps.period_ns as f64;
    let (rate_lo, _) = key_range(scn, "sps.rate_hz", rate);
    let (_, lat_hi) = key_range(scn, "sps.latency_ms", sps.latency_ns as f64 * 1e-6);
    let age_s = 1.0 / rate_lo + lat_hi * 1e-3;
    // Name the range when the value came from a dispersion.
    let from = |key: &str, what: &str| {
        if sources::distribution(scn, key).is_some() {
            format!(" (the {what} its [dispersions] allow)")
        } else {
            String::new()
        }
    };
    if rate_lo <= 0.0 || age_s > orb.sps_timeout_s {
        return Err(LinCovError::Unsupported(format!(
            "sps.rate_hz = {}{} with sps.latency_ms = {}{}: a fix is {} s old when the next \
             arrives, beyond the flight software's SPS timeout of {} s (it falls back to \
             SPS-denied between fixes); LinCov needs 1 / rate_hz + latency ≤ the timeout",
            short_limit(rate_lo),
            from("sps.rate_hz", "smallest"),
            short_limit(lat_hi),
            from("sps.latency_ms", "largest"),
            short_limit(age_s),
            orb.sps_timeout_s
        )));
    }
    let k = orb.fix_blend_gain;
    let grow = (1.0 + k / (2.0 - k)).sqrt();
    for (key, value, gate, unit) in [
        (
            "sps.position_noise_m",
            sps.position_noise_m,
            orb.fix_gate_m,
            "m",
        ),
        (
            "sps.velocity_noise_m_s",
            sps.velocity_noise_m_s,
            orb.fix_gate_m_s,
            "m/s",
        ),
    ] {
        let (_, hi) = key_range(scn, key, value);
        if 3.0 * hi * grow > gate {
            return Err(LinCovError::Unsupported(format!(
                "{key} = {}{}: the flight software's fix gate of {gate} {unit} would reject \
                 fixes (the blend is no longer linear); LinCov needs {key} ≤ {}",
                short_limit(hi),
                from(key, "largest"),
                short_limit(gate / (3.0 * grow))
            )));
        }
    }
    Ok(())
}

/// Refuse what LinCov does not model.
pub fn check_supported(scn: &Scenario) -> Result<(), LinCovError> {
    let f = &scn.fsw.filter;
    if f.aug.any() {
        return Err(LinCovError::Unsupported(
            "the augmented filter options ([filter] ES Gauss–Markov, 1ω0 or consider states)"
                .into(),
        ));
    }
    if !f.dss_yaw_only {
        return Err(LinCovError::Unsupported("two-angle DSS updates".into()));
    }
    if !f.dss_once_per_orbit {
        return Err(LinCovError::Unsupported(
            "filter.dss_updates = \"every_sample\"".into(),
        ));
    }
    if scn.world.spacecraft.disturbances.any() {
        return Err(LinCovError::Unsupported(
            "disturbance torques ([disturbances])".into(),
        ));
    }
    if scn.conical_earth_sensor.is_some() {
        return Err(LinCovError::Unsupported(
            "the conical-scan earth sensor (its errors are emergent, not parametric)".into(),
        ));
    }
    if !scn.earth_sensor.glitches.is_empty() {
        return Err(LinCovError::Unsupported("earth-sensor glitches".into()));
    }
    if !scn.sps.outages_s.is_empty() {
        return Err(LinCovError::Unsupported("SPS outages".into()));
    }
    check_sps(scn)?;
    if !scn.control.orbit_rate_compensation {
        return Err(LinCovError::Unsupported(
            "control.orbit_rate_compensation = false".into(),
        ));
    }
    Ok(())
}

/// One pass over `scn` with envelopes every `envelope_interval_s` (0: none),
/// with RPE and PDE over the scenario's `[budget]` windows. `window_only`:
/// only the steady window's statistics are wanted (the budget), so the
/// plant is left out before the window until it has settled
/// ([`engine::plant_split`]: the same statistics, the envelope rows from
/// there on).
pub fn run_pass(
    scn: &Scenario,
    envelope_interval_s: f64,
    window_only: bool,
) -> Result<(model::Model, Pass), LinCovError> {
    check_supported(scn)?;
    let m = model::build(scn)?;
    let o = pass_options(scn, envelope_interval_s, false, Some(window_spec(scn)));
    let pass = run_model_opts(scn, &m, &PassOptions { window_only, ..o });
    Ok((m, pass))
}

/// The scenario's `[budget]` windows from its first steady-state cycle.
pub fn window_spec(scn: &Scenario) -> windowed::WindowSpec {
    let c = &scn.budget.cycles;
    let h = scn.gyro.period_ns;
    windowed::WindowSpec {
        rpe: c.rpe.clone(),
        pde_block: c.pde_block,
        pde_lag_blocks: c.pde_lag_blocks,
        pde_stride: 0,
        rpe_stride: 0,
        start_cycle: (scn.steady_state_start_ns + h - 1) as u64 / h as u64,
        end_cycle: scn.duration_ns as u64 / h as u64,
    }
}

/// One pass of the model `m` (built from `scn`, possibly edited) over
/// `scn`'s schedule, without the windowed indices.
pub fn run_model(
    scn: &Scenario,
    m: &model::Model,
    envelope_interval_s: f64,
    compare_p: bool,
) -> Pass {
    run_model_with(scn, m, envelope_interval_s, compare_p, None)
}

/// [`run_model`] with RPE and PDE over `windows`.
pub fn run_model_with(
    scn: &Scenario,
    m: &model::Model,
    envelope_interval_s: f64,
    compare_p: bool,
    windows: Option<windowed::WindowSpec>,
) -> Pass {
    let o = pass_options(scn, envelope_interval_s, compare_p, windows);
    run_model_opts(scn, m, &o)
}

/// The pass options of `scn` (its cycle and steady window), the whole run.
pub fn pass_options(
    scn: &Scenario,
    envelope_interval_s: f64,
    compare_p: bool,
    windows: Option<windowed::WindowSpec>,
) -> PassOptions {
    PassOptions {
        cycle_s: scn.fsw.gyro.interval_s,
        window_s: [
            scn.steady_state_start_ns as f64 * 1e-9,
            scn.duration_ns as f64 * 1e-9,
        ],
        envelope_interval_s,
        compare_p,
        windows,
        window_only: false,
    }
}

/// One pass of `m` over `scn`'s schedule with the options `o`.
pub fn run_model_opts(scn: &Scenario, m: &model::Model, o: &PassOptions) -> Pass {
    let steps = schedule::schedule(scn);
    let hm = model::dss_yaw(scn, [0.0; 3], [0.0; 2], [0.0; 2]).1;
    let h = scn.fsw.gyro.interval_s;
    let mut g = gains::Gains::new(scn.fsw.filter, h, scn.fsw.filter.dss_noise_rad / hm);
    engine::run(m, &steps, &mut g, o)
}

/// `nadir lincov` for one scenario (through the ground stage).
pub fn run(scn: &Scenario) -> Result<LinCovRun, LinCovError> {
    let t0 = Instant::now();
    let interval = scn.output_interval_ns as f64 * 1e-9;
    let (m, pass) = run_pass(scn, interval, false)?;
    let steady = QUANTITIES
        .iter()
        .enumerate()
        .map(|(q, (name, _))| {
            let (u, k) = unit(q);
            let ax = [0, 1, 2].map(|a| {
                let (mu, sd) = pass.acc[q][a].mean_sigma();
                AxisStat {
                    mean: mu * k,
                    sigma: sd * k,
                    index_9973: (mu.abs() + 3.0 * sd) * k,
                }
            });
            (format!("{name}_{u}"), ax)
        })
        .chain(
            windowed_names(scn)
                .into_iter()
                .zip(&pass.windowed)
                .map(|(name, acc)| {
                    let k = 1.0 / RAD_PER_DEG;
                    let ax = [0, 1, 2].map(|a| {
                        let (mu, sd) = acc[a].mean_sigma();
                        AxisStat {
                            mean: mu * k,
                            sigma: sd * k,
                            index_9973: (mu.abs() + 3.0 * sd) * k,
                        }
                    });
                    (name, ax)
                }),
        )
        .collect();
    let steps = schedule::schedule(scn);
    Ok(LinCovRun {
        scenario: scn.source_name.clone(),
        window_s: [
            scn.steady_state_start_ns as f64 * 1e-9,
            scn.duration_ns as f64 * 1e-9,
        ],
        steady,
        block_sizes: engine::blocks(&m).iter().map(Vec::len).collect(),
        states: m.names.clone(),
        steps: pass.steps,
        dss_updates: steps.iter().filter(|s| s.dss).count(),
        wall_time_s: t0.elapsed().as_secs_f64(),
        not_modelled: m.not_modelled.clone(),
        warnings: warnings(scn),
        observability: observability::of(scn, &pass),
        envelopes: pass.envelopes,
        overlay: None,
    })
}

/// Where the scenario strains LinCov's assumptions without breaking them:
/// the steady window starting before the controller's handover to the
/// filter has ended (LinCov closes the loop on the filter from the first
/// update; the simulation flies on the sensors first and blends over
/// `control.handover_blend_s`, and the transient that leaves, about 0.08°
/// of pointing error on a 1-orbit run of the paper's scenario, is not in
/// LinCov's band).
pub fn warnings(scn: &Scenario) -> Vec<String> {
    let start_s = scn.steady_state_start_ns as f64 * 1e-9;
    let in_loop_s = scn.control.filter_in_loop_after_s;
    let blend_end_s = in_loop_s + scn.fsw.control.handover_blend_s;
    if start_s >= blend_end_s {
        return Vec::new();
    }
    vec![format!(
        "the steady window starts at {} s, before the controller's handover to the filter ends \
         ({} s in the loop + control.handover_blend_s = {} s = {} s): LinCov closes the loop on \
         the filter from the first update, so the simulation's handover transient is not in its \
         numbers; start the window at {} s or later (output.steady_state_start_s)",
        short_number(start_s),
        short_number(in_loop_s),
        short_number(scn.fsw.control.handover_blend_s),
        short_number(blend_end_s),
        short_number(blend_end_s.ceil())
    )]
}

/// The names of the windowed indices in `lincov.json` `steady`: per RPE
/// window `relative_performance_error_<Δt>s_deg`, then `performance_drift_error_deg`.
pub fn windowed_names(scn: &Scenario) -> Vec<String> {
    scn.budget
        .rpe_windows_s
        .iter()
        .map(|w| {
            format!(
                "relative_performance_error_{}s_deg",
                crate::scenario::short_number(*w)
            )
        })
        .chain(std::iter::once("performance_drift_error_deg".to_string()))
        .collect()
}

/// `lincov_envelopes.csv`: time, then per quantity and axis the mean and 3σ, output units.
pub fn write_envelopes<W: std::io::Write>(rows: &[EnvelopeRow], w: &mut W) -> std::io::Result<()> {
    let axes = ["roll_x", "pitch_y", "yaw_z"];
    let mut head = vec!["t_s".to_string()];
    for (q, (name, _)) in QUANTITIES.iter().enumerate() {
        let (u, _) = unit(q);
        for a in axes {
            head.push(format!("{name}_mean_{a}_{u}"));
            head.push(format!("{name}_3sigma_{a}_{u}"));
        }
    }
    writeln!(w, "{}", head.join(","))?;
    for r in rows {
        let mut line = vec![format!("{}", r.t_s)];
        for q in 0..QUANTITIES.len() {
            let (_, k) = unit(q);
            for a in 0..3 {
                let (m, s) = r.values[q][a];
                line.push(format!("{}", m * k));
                line.push(format!("{}", 3.0 * s * k));
            }
        }
        writeln!(w, "{}", line.join(","))?;
    }
    Ok(())
}

/// `lincov.json`.
pub const LINCOV_JSON: &str = "lincov.json";

/// Errors of [`run_and_write`].
#[derive(Debug, thiserror::Error)]
pub enum LinCovWriteError {
    /// The output folder was refused.
    #[error(transparent)]
    Folder(crate::outputs::outdir::OutputError),
    /// The analysis failed.
    #[error(transparent)]
    LinCov(#[from] LinCovError),
    /// Writing failed.
    #[error(transparent)]
    Output(#[from] crate::outputs::outdir::OutputError),
}

/// Open the folder, run [`run`], write `lincov.json` and
/// `lincov_envelopes.csv` (staged, in place at commit), and with
/// `overlay_runs` > 0 the overlay figure on that many runs of the full
/// simulation (on `jobs` threads, [`overlay`]). Returns the run, the folder
/// and the folder's notes.
pub fn run_and_write(
    scn: &Scenario,
    out_dir: &std::path::Path,
    force: bool,
    overlay_runs: usize,
    jobs: usize,
) -> Result<(LinCovRun, std::path::PathBuf, Vec<String>), LinCovWriteError> {
    use crate::outputs::outdir::{OpenOptions, OutputDir, OutputError};
    // Refuse before the folder is touched.
    check_supported(scn)?;
    let mut will_write = vec![LINCOV_JSON, budget::ENVELOPES_CSV];
    if overlay_runs > 0 {
        will_write.extend([overlay::OVERLAY_PNG, overlay::OVERLAY_SVG]);
    }
    let dir = OutputDir::open(
        out_dir,
        OpenOptions {
            force,
            command: "lincov",
            will_write: &will_write,
        },
    )
    .map_err(LinCovWriteError::Folder)?;
    let mut r = run(scn)?;
    if overlay_runs > 0 {
        let from = r.window_s[0];
        let ens = overlay::ensemble(scn, overlay_runs, jobs, from).map_err(|e| {
            LinCovWriteError::Output(OutputError::Io {
                path: overlay::OVERLAY_PNG.into(),
                message: format!("overlay run: {e}"),
            })
        })?;
        let interval = scn.output_interval_ns as f64 * 1e-9;
        let title = format!(
            "LinCov mean ± 3σ on {} runs of the nonlinear simulation — {}",
            overlay_runs, scn.source_name
        );
        let ov = overlay::overlay(&r.envelopes, &ens, from, interval, &title);
        dir.write_path(overlay::OVERLAY_PNG, |p| {
            crate::outputs::figures::render_png(&ov.figure, p)
        })?;
        dir.write_path(overlay::OVERLAY_SVG, |p| {
            crate::outputs::figures::render_svg(&ov.figure, p)
        })?;
        r.overlay = Some(OverlayInfo {
            runs: ens.runs.len(),
            from_s: from,
            outside_3sigma_fraction: vec![
                ("knowledge_error_deg".into(), ov.outside[0]),
                ("pointing_error_deg".into(), ov.outside[1]),
            ],
            wall_time_s: ens.wall_time_s,
        });
    }
    let json = serde_json::to_string_pretty(&r).map_err(|e| OutputError::Io {
        path: LINCOV_JSON.into(),
        message: e.to_string(),
    })?;
    dir.write(LINCOV_JSON, json.as_bytes())?;
    dir.write_with(budget::ENVELOPES_CSV, |w| write_envelopes(&r.envelopes, w))?;
    let (path, notes) = dir.commit()?;
    Ok((r, path, notes))
}
