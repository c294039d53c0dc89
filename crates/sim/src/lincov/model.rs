//! The linear model LinCov propagates: the joint state, its continuous
//! dynamics `A` and noise density `Qc`, the measurements' truth-side rows,
//! and the initial mean and covariance, all built from one scenario
//! (module docs of [`super`] for the equations).

use super::sources::{circular, harmonic, key_mixture, key_moments, Moments};
use crate::scenario::Scenario;
use nadir_fsw::control::Controller;
use nadir_fsw::kf::{idx, model as fsw_model};
use nadir_geometry::consts::{RAD_PER_DEG, S_PER_H};
use nadir_geometry::{Mat3, Quat, Vec3};
use nadir_truth::sensors::gyro::GyroRandomDrift;
use nalgebra::{DMatrix, DVector};

/// The filter's estimation error `e = x̂ − x` occupies `0..12` (the flight
/// software's own layout, [`idx`]).
pub const E0: usize = 0;
/// True attitude w.r.t. the orbit frame (roll, pitch, yaw), rad.
pub const ATT: usize = idx::N;
/// Its rate `α̇`, rad/s.
pub const RATE: usize = ATT + 3;
/// The controller's low-passed rate, rad/s.
pub const LPF: usize = RATE + 3;
/// First truth-source state.
pub const SOURCES: usize = LPF + 3;

/// How a truth-source state enters a measurement.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Term {
    /// `x` (a constant bias, a Gauss–Markov error).
    Direct,
    /// `x sin(k ω0 t)`.
    Sin(f64),
    /// `x cos(k ω0 t)`.
    Cos(f64),
    /// `x sin(2 ω0 t + p)`: the per-orbit 2ω0 amplitude offset.
    Sin2Phase(f64),
}

/// One measurement's truth side: `ν = −H e + Σ c_j(t) X_j + v`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TruthRow {
    /// (state, term).
    pub terms: Vec<(usize, Term)>,
    /// Variance of the white noise `v`, rad².
    pub noise_var: f64,
}

/// The joint linear model of one scenario.
#[derive(Clone, Debug, PartialEq)]
pub struct Model {
    /// State names (`e_att_x`, `att_x`, `es_roll_bias`, …).
    pub names: Vec<String>,
    /// Continuous dynamics.
    pub a: DMatrix<f64>,
    /// Continuous noise density `G Qc Gᵀ`.
    pub qc: DMatrix<f64>,
    /// Initial mean.
    pub x0: DVector<f64>,
    /// Initial covariance.
    pub p0: DMatrix<f64>,
    /// ES roll, pitch.
    pub es: [TruthRow; 2],
    /// DSS yaw measurement.
    pub dss: TruthRow,
    /// Variance of the SPS ω0E pseudo-measurement's noise ((rad/s)²; the filter's own).
    pub sps_noise_var: f64,
    /// States redrawn at each orbit boundary, with their variance.
    pub per_orbit: Vec<(usize, f64)>,
    /// Orbit rate ω0, rad/s.
    pub omega0_rad_s: f64,
    /// Orbit period of the per-orbit terms, s.
    pub orbit_period_s: f64,
    /// What the model leaves out, in words (docs/model.md#lincov).
    pub not_modelled: Vec<String>,
    /// Per axis, the onboard orbit frame's error state δ, when modelled: the
    /// knowledge error the simulation reports is `e_att − δ` (the onboard
    /// attitude is w.r.t. the onboard frame, the truth w.r.t. the true one).
    pub frame_error: [Option<usize>; 3],
}

/// Builder: states appended with their name.
struct Builder {
    names: Vec<String>,
    // (i, j, value) entries of A and Qc, initial mean and covariance, grown as states come.
    a: Vec<(usize, usize, f64)>,
    q: Vec<(usize, usize, f64)>,
    x0: Vec<f64>,
    p0: Vec<(usize, usize, f64)>,
}

impl Builder {
    /// Set the initial covariance entry (i, j) (and (j, i)), replacing what was there.
    fn set_p0(&mut self, i: usize, j: usize, v: f64) {
        self.p0
            .retain(|&(r, c, _)| !((r, c) == (i, j) || (r, c) == (j, i)));
        if v != 0.0 {
            self.p0.push((i, j, v));
            if i != j {
                self.p0.push((j, i, v));
            }
        }
    }

    fn add(&mut self, name: String, mean: f64, var: f64) -> usize {
        let i = self.names.len();
        self.names.push(name);
        self.x0.push(mean);
        if var != 0.0 {
            self.p0.push((i, i, var));
        }
        i
    }
}

/// The controller's linear gains as the flight software forms them, read by
/// stepping its own [`Controller`]: `(K_p, K_d, low-pass gain per cycle)`.
pub fn controller_gains(
    scn: &Scenario,
) -> Result<([f64; 3], [f64; 3], f64), nadir_fsw::FswConfigError> {
    let h = scn.fsw.gyro.interval_s;
    let one = Vec3::new(1.0, 1.0, 1.0);
    let z = Vec3::zeros();
    let mut c = Controller::new(scn.fsw.control)?;
    let kp = -Vec3::from_column_slice(&c.step(one, z, z, None, h).body_torque_nm);
    let mut c = Controller::new(scn.fsw.control)?;
    let kd = -Vec3::from_column_slice(&c.step(z, one, z, None, h).body_torque_nm);
    let mut c = Controller::new(scn.fsw.control)?;
    c.step(z, z, z, None, h);
    let t = c.step(z, one, z, None, h).body_torque_nm;
    let g = if kd[0] != 0.0 { -t[0] / kd[0] } else { 1.0 };
    Ok(([kp[0], kp[1], kp[2]], [kd[0], kd[1], kd[2]], g))
}

/// The controller's per-cycle low-pass `r ← r + g (ω̃ − r)` (cycle h) as a
/// continuous pole 1/τ: `e^{−h/τ} = 1 − g` (g = 1: one cycle).
fn lowpass_pole(g: f64, h: f64) -> f64 {
    if g >= 1.0 {
        1.0 / h
    } else {
        -(1.0 - g).ln() / h
    }
}

/// The residual drift in body axes (rad/s) the flight software is left with
/// at nadir rate: its own gyro correction ([`nadir_fsw::gyro::GyroProcessor`])
/// of the truth gyro's output `(I + S + M_t) ω + b_fixed` (the sense matrix
/// of `nadir_truth::sensors::gyro`), minus ω. `v` = fixed drift (rad/s, 3),
/// scale factors (3), misalignments (rad, 6).
fn residual_drift(scn: &Scenario, v: &[f64; 12]) -> Result<Vec3, nadir_fsw::FswConfigError> {
    let g = nadir_fsw::gyro::GyroProcessor::new(scn.fsw.gyro)?;
    let [s1, s2, s3] = [v[3], v[4], v[5]];
    let [ku1, ku2, ku3, kl1, kl2, kl3] = [v[6], v[7], v[8], v[9], v[10], v[11]];
    let sense = Mat3::identity() + Mat3::new(s1, ku1, ku2, kl1, s2, ku3, kl2, kl3, s3);
    let w = Vec3::new(0.0, -scn.orbit.omega0_rad_s(), 0.0);
    let dt = 1.0;
    let raw = (sense * w + Vec3::new(v[0], v[1], v[2])) * dt;
    Ok(g.correct_angle(&raw, dt) / dt - w)
}

/// Mean and covariance (body axes, rad/s) of the residual drift from the
/// gyro's fixed drift, scale factors and misalignments and their dispersions
/// (linearised: a central difference per dispersed key).
fn drift_moments(scn: &Scenario) -> Result<(Vec3, Mat3), nadir_fsw::FswConfigError> {
    let dph = RAD_PER_DEG / S_PER_H;
    let gy = &scn.gyro;
    let mut keys: Vec<(String, f64, f64)> = Vec::new(); // key, SI value, SI per file unit
    for i in 0..3 {
        keys.push((
            format!("gyro.fixed_drift_deg_h[{i}]"),
            gy.fixed_drift_rad_s[i],
            dph,
        ));
    }
    for i in 0..3 {
        keys.push((
            format!("gyro.scale_factor_ppm[{i}]"),
            gy.scale_factor[i],
            1e-6,
        ));
    }
    for i in 0..6 {
        keys.push((
            format!("gyro.misalignment_urad[{i}]"),
            gy.misalignment_rad[i],
            1e-6,
        ));
    }
    let mut v = [0.0; 12];
    let mut m = [Moments::default(); 12];
    for (i, (k, si, unit)) in keys.iter().enumerate() {
        m[i] = key_moments(scn, k, si / unit).scaled(*unit);
        v[i] = m[i].mean;
    }
    let mean = residual_drift(scn, &v)?;
    let mut cov = Mat3::zeros();
    for i in 0..12 {
        if m[i].var == 0.0 {
            continue;
        }
        // The Jacobian column (a step of 1e-3 σ: the second-order cross terms of the exact
        // inverse stay out), scaled to 1σ.
        let sd = m[i].var.sqrt();
        let d = 1e-3 * sd;
        let (mut hi, mut lo) = (v, v);
        hi[i] += d;
        lo[i] -= d;
        let col = (residual_drift(scn, &hi)? - residual_drift(scn, &lo)?) * (sd / (2.0 * d));
        cov += col * col.transpose();
    }
    Ok((mean, cov))
}

/// The gyro's white rate noise density (rad²/s) and rate random walk
/// density ((rad/s)²/s), and its Gauss–Markov drift (σ rad/s, τ s).
fn gyro_noise(scn: &Scenario) -> (f64, f64, Option<(f64, f64)>) {
    let h = scn.fsw.gyro.interval_s;
    match scn.gyro.random_drift {
        GyroRandomDrift::White { sigma_rad_s } => (sigma_rad_s * sigma_rad_s * h, 0.0, None),
        GyroRandomDrift::Farrenkopf {
            arw_rad_sqrt_s,
            rrw_rad_s_sqrt_s,
            gauss_markov,
        } => (
            arw_rad_sqrt_s * arw_rad_sqrt_s,
            rrw_rad_s_sqrt_s * rrw_rad_s_sqrt_s,
            gauss_markov
                .filter(|g| g.sigma_rad_s > 0.0)
                .map(|g| (g.sigma_rad_s, g.tau_s)),
        ),
    }
}

/// Build the model of `scn`.
pub fn build(scn: &Scenario) -> Result<Model, nadir_fsw::FswConfigError> {
    let w0 = scn.orbit.omega0_rad_s();
    let fp = &scn.fsw.filter;
    let mut b = Builder {
        names: Vec::new(),
        a: Vec::new(),
        q: Vec::new(),
        x0: Vec::new(),
        p0: Vec::new(),
    };
    // The filter's estimation error, initially N(0, P0) where the scenario says nothing.
    for (i, n) in idx::NAMES.iter().enumerate() {
        b.add(format!("e_{n}"), 0.0, fp.p0_sigma[i] * fp.p0_sigma[i]);
    }
    let af = fsw_model::system_matrix(w0, false);
    for i in 0..idx::N {
        for j in 0..idx::N {
            if af[(i, j)] != 0.0 {
                b.a.push((E0 + i, E0 + j, af[(i, j)]));
            }
        }
    }
    for ax in ["x", "y", "z"] {
        b.add(format!("att_{ax}"), 0.0, 0.0);
    }
    for ax in ["x", "y", "z"] {
        b.add(format!("rate_{ax}"), 0.0, 0.0);
    }
    for ax in ["x", "y", "z"] {
        b.add(format!("lpf_{ax}"), 0.0, 0.0);
    }
    initial_attitude(scn, &mut b);
    let mut not_modelled = Vec::new();
    control_loop(scn, &mut b)?;
    gyro(scn, &mut b)?;
    let mut es = earth_sensor(scn, &mut b, &mut not_modelled);
    let dss = sun_sensor(scn, &mut b);
    let frame_error = orbit_frame(scn, &mut b, &mut es.0)?;
    // ω0E: with SPS it does not enter the attitude; its truth is taken as the
    // filter's own model (its q), observed by the SPS pseudo-measurement.
    b.q.push((
        E0 + idx::OMEGA0E.start + 1,
        E0 + idx::OMEGA0E.start + 1,
        fp.noise.omega0e,
    ));
    not_modelled.extend(
        [
            "time-tag errors (ES, DSS, SPS): below 1e-6 rad at nadir rates",
            "the SPS fix blend's piecewise-constant (1 Hz) frame error as its continuous Gauss–Markov equivalent (same variance and low-frequency spectrum); the Earth-rotation term ω_E × δr of the ECI velocity (< 1 % of its variance)",
            "inertia and wheel-torque-scale dispersions, tachometer LSB: parameter errors, second order in a linear model",
            "gyro quantisation (bounded angle error, not a random walk)",
            "the direct-sensor mode before the filter is in the loop (the loop is closed on the filter from t = 0)",
        ]
        .map(String::from),
    );
    let n = b.names.len();
    let dense = |e: &[(usize, usize, f64)]| {
        let mut m = DMatrix::zeros(n, n);
        for &(i, j, v) in e {
            m[(i, j)] += v;
        }
        m
    };
    let per_orbit = es.2;
    Ok(Model {
        a: dense(&b.a),
        qc: dense(&b.q),
        x0: DVector::from_vec(b.x0.clone()),
        p0: dense(&b.p0),
        names: b.names,
        es: es.0,
        dss,
        sps_noise_var: fp.sps_omega0e_noise_rad_s * fp.sps_omega0e_noise_rad_s,
        per_orbit,
        omega0_rad_s: w0,
        orbit_period_s: scn.earth_sensor.orbit_period_s,
        not_modelled: {
            not_modelled.extend(es.1);
            not_modelled
        },
        frame_error,
    })
}

/// The initial state as the flight software starts: roll and pitch from the
/// first ES sample (its noise), yaw 0 (so its error is minus the true yaw);
/// the true attitude and rate the scenario's.
fn initial_attitude(scn: &Scenario, b: &mut Builder) {
    let sc = &scn.spacecraft;
    let es = &scn.earth_sensor;
    for k in 0..2 {
        b.set_p0(
            E0 + k,
            E0 + k,
            es.noise_sigma_rad[k] * es.noise_sigma_rad[k],
        );
    }
    b.set_p0(E0 + 2, E0 + 2, 0.0);
    b.x0[E0 + 2] = -sc.initial_attitude_rad[2];
    for k in 0..3 {
        b.x0[ATT + k] = sc.initial_attitude_rad[k];
        b.x0[RATE + k] = sc.initial_rate_body_wrt_orbit_rad_s[k];
    }
}

/// Rigid body about nadir pointing (gravity gradient and orbit-rate coupling
/// linearised, truth inertia) under the flight software's PD law on
/// `α + e_att` and its low-passed rate `α̇ − e_b + (ω0 e_ψ, 0, −ω0 e_φ) + η`.
fn control_loop(scn: &Scenario, b: &mut Builder) -> Result<(), nadir_fsw::FswConfigError> {
    let w = scn.orbit.omega0_rad_s();
    let [ix, iy, iz] = scn.spacecraft.inertia_kg_m2;
    let gg = if scn.spacecraft.gravity_gradient {
        3.0
    } else {
        0.0
    };
    let (kp, kd, g) = controller_gains(scn)?;
    let inv_tau = lowpass_pole(g, scn.fsw.gyro.interval_s);
    let inertia = [ix, iy, iz];
    for k in 0..3 {
        b.a.push((ATT + k, RATE + k, 1.0));
        b.a.push((RATE + k, ATT + k, -kp[k] / inertia[k]));
        b.a.push((RATE + k, E0 + k, -kp[k] / inertia[k]));
        b.a.push((RATE + k, LPF + k, -kd[k] / inertia[k]));
        b.a.push((LPF + k, RATE + k, inv_tau));
        b.a.push((LPF + k, LPF + k, -inv_tau));
        b.a.push((LPF + k, E0 + idx::DRIFT.start + k, -inv_tau));
    }
    // Orbit-rate terms of the controller's rate: + ω0 e_ψ on x, − ω0 e_φ on z.
    b.a.push((LPF, E0 + 2, inv_tau * w));
    b.a.push((LPF + 2, E0, -inv_tau * w));
    // I_x φ̈ = −(1+gg) ω0² (I_y − I_z) φ − ω0 (I_y − I_z − I_x) ψ̇ + τ_x
    b.a.push((RATE, ATT, -(1.0 + gg) * w * w * (iy - iz) / ix));
    b.a.push((RATE, RATE + 2, -w * (iy - iz - ix) / ix));
    // I_y θ̈ = −gg ω0² (I_x − I_z) θ + τ_y
    b.a.push((RATE + 1, ATT + 1, -gg * w * w * (ix - iz) / iy));
    // I_z ψ̈ = −ω0² (I_y − I_x) ψ − ω0 (I_z + I_x − I_y) φ̇ + τ_z
    b.a.push((RATE + 2, ATT + 2, -w * w * (iy - ix) / iz));
    b.a.push((RATE + 2, RATE, -w * (iz + ix - iy) / iz));
    Ok(())
}

/// The onboard orbit frame's error from the SPS noise (`orbit_frame.rs`):
/// the fading-memory blend `x ← x_p + k (x_fix − x_p)` leaves each
/// position and velocity component an AR(1) error at the fix interval T,
/// coefficient `a = 1 − k`, stationary variance `σ_x² = k σ² / (2 − k)`.
/// The frame's rotation δ (orbit axes): about x the cross-track position
/// over r, about y the along-track position over r, about z (yaw) the
/// cross-track velocity over the orbital speed v (it tilts ĥ = r̂ × v̂ about
/// r̂). Each is a Gauss–Markov state of variance σ_x² and correlation time
/// `τ = T (1 + a) / (2 (1 − a))`, which matches the AR(1)'s low-frequency
/// spectrum (`σ_x² T (1 + a)/(1 − a)`), the band the loop passes (a = 0.8:
/// τ = 4.5 s against −T / ln a = 4.48 s). The onboard attitude is w.r.t.
/// the onboard frame: `α̂ = α + e − δ`, so the controller acts on it, the
/// ES innovation is `−e + δ + v` and the DSS innovation (the Sun resolved
/// in the onboard frame) has no δ.
fn orbit_frame(
    scn: &Scenario,
    b: &mut Builder,
    es: &mut [TruthRow; 2],
) -> Result<[Option<usize>; 3], nadir_fsw::FswConfigError> {
    let mut out = [None; 3];
    let k = scn.fsw.orbit.fix_blend_gain;
    let t_fix = scn.sps.period_ns as f64 * 1e-9;
    let a_m = scn.orbit.elements.a_m;
    let v = (nadir_geometry::consts::MU_EARTH_M3_S2 / a_m).sqrt();
    let share = k / (2.0 - k);
    // E[σ²] over the noise's dispersion: the frame error's variance is linear in σ².
    let rms = |key: &str, value: f64| key_moments(scn, key, value).second().sqrt();
    let sig_r = rms("sps.position_noise_m", scn.sps.position_noise_m) / a_m;
    let sig = [
        sig_r,
        sig_r,
        rms("sps.velocity_noise_m_s", scn.sps.velocity_noise_m_s) / v,
    ];
    let ar = 1.0 - k;
    let tau = t_fix * (1.0 + ar) / (2.0 * (1.0 - ar));
    let (kp, _, g) = controller_gains(scn)?;
    let inv_tau_r = lowpass_pole(g, scn.fsw.gyro.interval_s);
    let w = scn.orbit.omega0_rad_s();
    let inertia = scn.spacecraft.inertia_kg_m2;
    for (ax, name) in ["x", "y", "z"].iter().enumerate() {
        let var = sig[ax] * sig[ax] * share;
        if var == 0.0 {
            continue;
        }
        let s = b.add(format!("orbit_frame_err_{name}"), 0.0, var);
        b.a.push((s, s, -1.0 / tau));
        b.q.push((s, s, 2.0 * var / tau));
        // τ = −K_p (α + e − δ): +K_p δ / I.
        b.a.push((RATE + ax, s, kp[ax] / inertia[ax]));
        if ax < 2 {
            es[ax].terms.push((s, Term::Direct));
        }
        out[ax] = Some(s);
    }
    // The controller's orbit-rate terms see α̂ − α = e − δ: −ω0 δ_ψ on x, +ω0 δ_φ on z.
    if let Some(s) = out[2] {
        b.a.push((LPF, s, -inv_tau_r * w));
    }
    if let Some(s) = out[0] {
        b.a.push((LPF + 2, s, inv_tau_r * w));
    }
    Ok(out)
}

/// Gyro: white rate noise into the knowledge error and the controller's
/// rate (one noise, two inputs), rate random walk into the drift error, the
/// Gauss–Markov drift as a state, the residual drift as the drift error's
/// initial mean and covariance.
fn gyro(scn: &Scenario, b: &mut Builder) -> Result<(), nadir_fsw::FswConfigError> {
    let (q_arw, q_rrw, gm) = gyro_noise(scn);
    let inv_tau = lowpass_pole(controller_gains(scn)?.2, scn.fsw.gyro.interval_s);
    for k in 0..3 {
        let (e, r) = (E0 + k, LPF + k);
        b.q.push((e, e, q_arw));
        b.q.push((r, r, q_arw * inv_tau * inv_tau));
        b.q.push((e, r, q_arw * inv_tau));
        b.q.push((r, e, q_arw * inv_tau));
        let eb = E0 + idx::DRIFT.start + k;
        b.q.push((eb, eb, q_rrw));
    }
    if let Some((sigma, tau)) = gm {
        let q = 2.0 * sigma * sigma / tau;
        for (k, ax) in ["x", "y", "z"].iter().enumerate() {
            let s = b.add(format!("gyro_gm_drift_{ax}"), 0.0, sigma * sigma);
            let eb = E0 + idx::DRIFT.start + k;
            b.a.push((s, s, -1.0 / tau));
            // e_b' = −ḃ_g = b_g / τ − w.
            b.a.push((eb, s, 1.0 / tau));
            b.q.push((s, s, q));
            b.q.push((eb, eb, q));
            b.q.push((s, eb, -q));
            b.q.push((eb, s, -q));
            // The drift error starts at −b_g: correlated with the state.
            b.set_p0(s, eb, -sigma * sigma);
        }
    }
    // The drift error starts at minus the residual drift (its mean and dispersion), not at
    // the filter's P0; the Gauss–Markov part is added on top.
    let (mean, cov) = drift_moments(scn)?;
    let d0 = E0 + idx::DRIFT.start;
    let gm_var = gm.map_or(0.0, |(s, _)| s * s);
    for i in 0..3 {
        b.x0[d0 + i] = -mean[i];
        for j in i..3 {
            let extra = if i == j { gm_var } else { 0.0 };
            b.set_p0(d0 + i, d0 + j, cov[(i, j)] + extra);
        }
    }
    Ok(())
}

/// Earth sensor: per axis, the filter's 2ω0 state's truth as its initial
/// error, and the terms it does not model (bias and mount, Gauss–Markov, 1ω0
/// and 3ω0 harmonics, the per-orbit 2ω0 offset) as states. Returns the rows,
/// notes and the per-orbit states.
fn earth_sensor(
    scn: &Scenario,
    b: &mut Builder,
    notes: &mut Vec<String>,
) -> ([TruthRow; 2], Vec<String>, Vec<(usize, f64)>) {
    let w0 = scn.orbit.omega0_rad_s();
    let es = &scn.earth_sensor;
    let mut rows = [TruthRow::default(), TruthRow::default()];
    let mut per_orbit = Vec::new();
    let mut extra = Vec::new();
    if scn.conical_earth_sensor.is_some() {
        extra.push(
            "conical earth sensor: modelled as the parametric one with its configured terms"
                .to_string(),
        );
    }
    for (a, axis) in ["roll", "pitch"].iter().enumerate() {
        let sys = &es.systematic[a];
        let key = |f: &str| format!("earth_sensor.{axis}.{f}");
        let deg =
            |k: &str, si: f64| key_moments(scn, &key(k), si / RAD_PER_DEG).scaled(RAD_PER_DEG);
        rows[a].noise_var = es.noise_sigma_rad[a] * es.noise_sigma_rad[a];
        // 2ω0: the filter's own oscillator state; its truth (x, ẋ) = (A sin p, 2ω0 A cos p) at
        // t = 0 is the negative of the initial error.
        let amp2 = deg("amp_2w0_deg", sys.amp_2w0_rad);
        let ph = |k: f64| {
            circular(
                scn,
                &key("phase_2w0_deg"),
                sys.phase_2w0_rad / RAD_PER_DEG,
                k,
            )
        };
        let (mean, cov) = harmonic(amp2, ph(1.0), ph(2.0));
        // (c, s) = (A cos p, A sin p): x = s, ẋ = 2ω0 c.
        let st = E0
            + if a == 0 {
                idx::ES_ROLL.start
            } else {
                idx::ES_PITCH.start
            };
        let map = [[0.0, 1.0], [2.0 * w0, 0.0]];
        b.x0[st] = -(map[0][0] * mean[0] + map[0][1] * mean[1]);
        b.x0[st + 1] = -(map[1][0] * mean[0] + map[1][1] * mean[1]);
        for i in 0..2 {
            for j in i..2 {
                let mut v = 0.0;
                for k in 0..2 {
                    for l in 0..2 {
                        v += map[i][k] * cov[k][l] * map[j][l];
                    }
                }
                b.set_p0(st + i, st + j, v);
            }
        }
        // Constant: bias + mount about the axis (sign: the sensor frame's angle adds).
        let bias = deg("bias_deg", sys.bias_rad);
        let mount = key_moments(
            scn,
            &format!("earth_sensor.mount_error_deg[{a}]"),
            es.mount_error_rad[a] / RAD_PER_DEG,
        )
        .scaled(RAD_PER_DEG);
        let c = Moments {
            mean: bias.mean + mount.mean,
            var: bias.var + mount.var,
        };
        if c.second() > 0.0 {
            let s = b.add(format!("es_{axis}_bias"), c.mean, c.var);
            rows[a].terms.push((s, Term::Direct));
        }
        // Gauss–Markov: one state per correlation time the dispersion allows, each with its
        // share of E[σ²] (the same autocovariance as the mixture: exact for second moments).
        let sig = deg("coloured_sigma_deg", sys.coloured_sigma_rad);
        if sig.second() > 0.0 && sys.coloured_tau_s > 0.0 {
            for (tau, wgt) in key_mixture(scn, &key("coloured_tau_s"), sys.coloured_tau_s) {
                let var = sig.second() * wgt;
                let s = b.add(format!("es_{axis}_gm_tau{tau}"), 0.0, var);
                b.a.push((s, s, -1.0 / tau));
                b.q.push((s, s, 2.0 * var / tau));
                rows[a].terms.push((s, Term::Direct));
            }
        }
        for (k, amp_key, ph_key, amp_si, ph_si) in [
            (
                1.0,
                "amp_1w0_deg",
                "phase_1w0_deg",
                sys.amp_1w0_rad,
                sys.phase_1w0_rad,
            ),
            (
                3.0,
                "amp_3w0_deg",
                "phase_3w0_deg",
                sys.amp_3w0_rad,
                sys.phase_3w0_rad,
            ),
        ] {
            let amp = deg(amp_key, amp_si);
            if amp.second() == 0.0 {
                continue;
            }
            let m1 = circular(scn, &key(ph_key), ph_si / RAD_PER_DEG, 1.0);
            let m2 = circular(scn, &key(ph_key), ph_si / RAD_PER_DEG, 2.0);
            let (mean, cov) = harmonic(amp, m1, m2);
            let sc = b.add(format!("es_{axis}_{k}w0_cos_p"), mean[0], cov[0][0]);
            let ss = b.add(format!("es_{axis}_{k}w0_sin_p"), mean[1], cov[1][1]);
            b.p0.push((sc, ss, cov[0][1]));
            b.p0.push((ss, sc, cov[0][1]));
            rows[a].terms.push((sc, Term::Sin(k)));
            rows[a].terms.push((ss, Term::Cos(k)));
        }
        let s2 = sys.amp_2w0_orbit_sigma_rad;
        if s2 > 0.0 {
            let s = b.add(format!("es_{axis}_2w0_orbit_offset"), 0.0, s2 * s2);
            rows[a].terms.push((s, Term::Sin2Phase(sys.phase_2w0_rad)));
            per_orbit.push((s, s2 * s2));
        }
    }
    notes.append(&mut extra);
    (rows, Vec::new(), per_orbit)
}

/// The sun sensor's yaw measurement at the pass, with the Sun on the
/// boresight: the mount error and the angle biases as one constant (their
/// effect on the flight software's yaw, by central differences of its
/// processing, [`dss_yaw`]), the noise and LSB as white noise.
fn sun_sensor(scn: &Scenario, b: &mut Builder) -> TruthRow {
    let d = &scn.sun_sensor;
    let mut inputs = Vec::new();
    for i in 0..3 {
        inputs.push(
            key_moments(
                scn,
                &format!("sun_sensor.mount_error_deg[{i}]"),
                d.mount_error_rad[i] / RAD_PER_DEG,
            )
            .scaled(RAD_PER_DEG),
        );
    }
    for i in 0..2 {
        inputs.push(
            key_moments(
                scn,
                &format!("sun_sensor.bias_deg[{i}]"),
                d.bias_rad[i] / RAD_PER_DEG,
            )
            .scaled(RAD_PER_DEG),
        );
    }
    let f = |v: &[f64]| dss_yaw(scn, [v[0], v[1], v[2]], [v[3], v[4]], [0.0, 0.0]).0;
    let mean_in: Vec<f64> = inputs.iter().map(|m| m.mean).collect();
    let mean = f(&mean_in) - f(&[0.0; 5]);
    let mut var = 0.0;
    let eps = 1e-6;
    let grad = |i: usize, base: &[f64]| {
        let (mut hi, mut lo) = (base.to_vec(), base.to_vec());
        hi[i] += eps;
        lo[i] -= eps;
        (f(&hi) - f(&lo)) / (2.0 * eps)
    };
    for (i, m) in inputs.iter().enumerate() {
        let gi = grad(i, &mean_in);
        var += gi * gi * m.var;
    }
    let mut row = TruthRow::default();
    if mean != 0.0 || var > 0.0 {
        let s = b.add("dss_yaw_bias".into(), mean, var);
        row.terms.push((s, Term::Direct));
    }
    // White noise per angle (σ² + LSB²/12) through the yaw's sensitivity to each angle.
    let na = d.noise_sigma_rad * d.noise_sigma_rad + d.lsb_rad * d.lsb_rad / 12.0;
    let ga = |k: usize| {
        let mut n = [0.0; 2];
        n[k] = eps;
        let hi = dss_yaw(scn, [0.0; 3], [0.0; 2], n).0;
        n[k] = -eps;
        let lo = dss_yaw(scn, [0.0; 3], [0.0; 2], n).0;
        (hi - lo) / (2.0 * eps)
    };
    row.noise_var = na * (ga(0).powi(2) + ga(1).powi(2));
    row
}

/// The flight software's yaw measurement (`dpsi`, rad) and the cosine of
/// the Sun's elevation `hm` it divides the noise by, for the Sun on the
/// design boresight, with a true mount error (rotation vector, body axes),
/// angle biases and angle noise (the truth sensor's construction
/// `q_true = q_nominal ⊗ q_mis⁻¹`, and the flight software's
/// reconstruction `s_b = q_sb⁻¹ (tan α, tan β, 1)/‖·‖`, `atan2` azimuths).
pub fn dss_yaw(scn: &Scenario, mount: [f64; 3], bias: [f64; 2], noise: [f64; 2]) -> (f64, f64) {
    let w = scn.fsw.sun_sensor.q_sensor_from_body_wxyz;
    let q_nom = Quat::from_quaternion(nalgebra::Quaternion::new(w[0], w[1], w[2], w[3]));
    let q_mis = nadir_geometry::quat_from_rotvec(&Vec3::from(mount));
    let q_true = q_nom * q_mis.inverse();
    let sun_body = q_nom.inverse() * Vec3::z();
    let s = q_true * sun_body;
    let a = s.x.atan2(s.z) + bias[0] + noise[0];
    let bt = s.y.atan2(s.z) + bias[1] + noise[1];
    let s_sens = Vec3::new(a.tan(), bt.tan(), 1.0).normalize();
    let s_bm = q_nom.inverse() * s_sens;
    let dpsi = sun_body.y.atan2(sun_body.x) - s_bm.y.atan2(s_bm.x);
    (dpsi, (s_bm.x * s_bm.x + s_bm.y * s_bm.y).sqrt())
}
