//! # Gyro package (dynamically tuned gyros, DTG) — incremental-angle model
//!
//! The paper's IRU has three orthogonally mounted two-axis DTGs; nadir models
//! **one sensing axis per body axis** (three single-axis channels, gyro axes =
//! body axes x = roll, y = pitch, z = yaw), which is what the attitude
//! reference consumes. Mounting errors are in the misalignment matrix.
//!
//! ## Inputs / outputs
//! * Input: [`crate::TruthSnapshot`] at the end of each sync interval
//!   (`q_body_from_eci`, `t_ns`; the model keeps the previous quaternion),
//!   and for [`Gyro::sample_rate_integral`] the true `∫ω dt` over the interval.
//! * Output: [`nadir_interfaces::GyroPacket`] — per channel the change of the
//!   quantised accumulated angle over the interval ending at `t_ns`, in counts
//!   of `quantization_rad`, and a rate-saturation flag.
//! * Truth logging: [`Gyro::true_drift_rate_body_rad_s`] (fixed + current
//!   random bias, body axes, rad/s; excludes scale-factor/misalignment terms,
//!   which depend on the rate).
//!
//! ## Equations (per interval k, Δt = t_k − t_{k−1})
//! 1. True incremental rotation: `q_{b(k−1)←b(k)} = q_body_from_eci(t_{k−1}) ·
//!    q_body_from_eci(t_k)⁻¹`; `Δθ_true = rotvec(q_{b(k−1)←b(k)})`, body axes.
//!    For a body turning at constant ω (body axes) this is exactly ω Δt
//!    (`q_body_from_eci` maps coordinates, so the body's own rotation appears
//!    with the opposite sign in `q_{b(k)←b(k−1)}`). For a time-varying axis
//!    the rotation vector differs from ∫ω dt by coning terms ~|Δθ|²
//!    (≈1e-9 rad here, three orders below one count).
//!
//!    1′. What a rate-integrating gyro senses is `Δθ_true = ∫ω dt` over the
//!    interval (body axes). [`Gyro::sample_rate_integral`] takes it from the
//!    world's attitude integrator ([`crate::world::World::take_rate_integral`]:
//!    the per-step cubic-Hermite integral of ω, O(h⁴) over an interval);
//!    the runner uses this path (no quaternion product, no `rotvec`). The two
//!    paths agree to the coning terms above (`tests/val_dynamics.rs::
//!    val_world_rate_integral_gyro_matches_quaternion_gyro`,
//!    `val_rate_integral_order_and_quaternion_equivalence`).
//! 2. Sensing: `Δθ_s = (I + S) Δθ_true`, with Markley & Crassidis' matrix
//!    `S = [[s1, kU1, kU2], [kL1, s2, kU3], [kL2, kL3, s3]]` (scale factors
//!    s, misalignments k, dimensionless/rad).
//! 3. Drift: `+ b_fixed Δt` plus the random drift:
//!    * [`GyroRandomDrift::White`] (the paper's reading, docs/model.md#table-1): white rate
//!      noise, `+ σ N Δt` with σ per sample (Table 1: 0.15 deg/h 3σ ⇒
//!      σ = 0.05 deg/h on each 32.768 ms sample).
//!    * [`GyroRandomDrift::Farrenkopf`] (docs/model.md#gyro, Markley & Crassidis
//!      2014 p. 147): `β_k = β_{k−1} + σ_u √Δt N_u`,
//!      rate error `½(β_k + β_{k−1}) + √(σ_v²/Δt + σ_u²Δt/12) N_v`,
//!      optionally plus a first-order Gauss–Markov bias
//!      `g_k = e^{−Δt/τ} g_{k−1} + σ_g √(1 − e^{−2Δt/τ}) N_g`, entering as
//!      `½(g_k + g_{k−1})`; `g_0 ~ N(0, σ_g²)` (stationary start).
//! 4. Saturation: if `|Δθ_i| > ω_max Δt` the channel is clipped to
//!    `±ω_max Δt` and flagged.
//! 5. Quantisation of the **accumulated** angle: `C_k = round(Θ_k / q)`,
//!    output `C_k − C_{k−1}`. Implemented with a residual
//!    `r ← r + Δθ; n = round(r/q); r ← r − n q`, which is algebraically the
//!    same and keeps `|r| ≤ q/2`, so the error of the summed output never
//!    exceeds half a count (no random walk). (`round` = nearest, ties away
//!    from zero, evaluated without a libm call: `round_ties_away`.)
//!
//! The first call to [`Gyro::sample`] (or [`Gyro::reset`]) only latches the
//! reference attitude and returns zero counts.
//!
//! ## Noise streams
//! `gyro/{x,y,z}` (white / ARW), `gyro/bias/{x,y,z}` (rate random walk),
//! `gyro/gm/{x,y,z}` (Gauss–Markov) — see [`crate::rng::names`].
//!
//! ## Limitations
//! No g-sensitivity, temperature, scale-factor nonlinearity, DTG
//! nutation/rotor dynamics or pulse-rebalance loop dynamics; no angle white
//! noise beyond quantisation.
//!
//! ## References
//! Paper Table 1; docs/model.md#table-1; docs/model.md#gyro (Farrenkopf model, NASA 42
//! `GyroModel` accumulated-angle quantisation, Markley & Crassidis S matrix).
//!
//! ## Verified by
//! `tests/val_sensors.rs`: `val_allan_deviation_farrenkopf_gm`,
//! `val_white_rate_noise_std`, `val_quantization_error_bounded_1e6`,
//! `val_fixed_drift_long_average`, `val_closed_form_orbit_angle`,
//! `val_saturation_clips_and_flags`, `val_farrenkopf_bias_walk_variance`,
//! `determinism_*`, `invalid_parameters_are_rejected_naming_the_field`;
//! `tests/sensors_no_alloc.rs`; unit test `round_ties_away_equals_f64_round`.

use crate::rng::{names, RngStreams, Stream};
use crate::{Mat3, Quat, TruthSnapshot, Vec3};
use nadir_geometry::consts::{DEG_PER_RAD, RAD_PER_DEG, S_PER_H};
use nadir_interfaces::GyroPacket;

/// A sensor parameter outside its allowed range. `field` is the scenario key
/// path (e.g. `"gyro.quantization_deg"`); `value` is in that key's unit.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("invalid sensor parameter `{field}` = {value}: allowed {allowed}")]
pub struct SensorConfigError {
    /// Scenario key path of the parameter.
    pub field: &'static str,
    /// Offending value, in the key's unit.
    pub value: f64,
    /// Allowed range, human readable, in the key's unit.
    pub allowed: &'static str,
}

/// `Ok(())` if `ok`, else the error for `field`.
#[inline]
pub(crate) fn ensure(
    ok: bool,
    field: &'static str,
    value: f64,
    allowed: &'static str,
) -> Result<(), SensorConfigError> {
    if ok {
        Ok(())
    } else {
        Err(SensorConfigError {
            field,
            value,
            allowed,
        })
    }
}

/// The sample-rate check every periodic sensor makes: `period_ns` must give a rate in
/// [0.01 Hz, 1e9 Hz]; the error names the scenario key `field` and the rate in Hz.
pub(crate) fn ensure_rate(period_ns: i64, field: &'static str) -> Result<(), SensorConfigError> {
    ensure(
        period_ns > 0 && period_ns <= 100_000_000_000,
        field,
        if period_ns > 0 {
            1e9 / period_ns as f64
        } else {
            f64::INFINITY
        },
        "≥ 0.01 Hz and ≤ 1e9 Hz",
    )
}

/// `x.round()` (nearest, ties away from zero) as an integer, without the
/// libm call that `f64::round` compiles to on the baseline x86-64 target (no
/// SSE4.1) and with one float→integer conversion: `t = trunc(x)` through
/// `i64` (exact for |x| < 2⁶³), then `±1` when the remainder `x − t` (exact
/// for |x| < 2⁵²; zero beyond, where x is an integer) reaches ½. So
/// `round_ties_away(x) as f64 == x.round()` for every finite |x| < 2⁶³; NaN
/// gives 0 and larger values saturate (the gyro's counts are < 1e9 per
/// interval by validation, so neither occurs there).
#[inline(always)]
pub(crate) fn round_ties_away(x: f64) -> i64 {
    let t = x as i64;
    let f = x - t as f64;
    if f >= 0.5 {
        t.saturating_add(1)
    } else if f <= -0.5 {
        t.saturating_sub(1)
    } else {
        t
    }
}

/// First-order Gauss–Markov bias component.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GaussMarkovBias {
    /// Stationary 1σ, rad/s (key `gyro.bias_gm_sigma_deg_h`).
    pub sigma_rad_s: f64,
    /// Correlation time, s (key `gyro.bias_gm_tau_h`).
    pub tau_s: f64,
}

/// Random-drift model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GyroRandomDrift {
    /// White rate noise with σ per sample (the paper's "random drift").
    White {
        /// 1σ rate noise per sample, rad/s (key `gyro.random_drift_deg_h_3sigma`, ÷3).
        sigma_rad_s: f64,
    },
    /// Farrenkopf ARW + RRW, with an optional Gauss–Markov bias.
    Farrenkopf {
        /// σ_v, angle random walk, rad/√s (key `gyro.arw_deg_sqrt_h`).
        arw_rad_sqrt_s: f64,
        /// σ_u, rate random walk, rad/s^{3/2} (key `gyro.rrw_deg_h_sqrt_h`).
        rrw_rad_s_sqrt_s: f64,
        /// Optional correlated bias.
        gauss_markov: Option<GaussMarkovBias>,
    },
}

/// Gyro package configuration, SI. Scenario keys in the field docs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GyroConfig {
    /// Sync (integration) interval, ns (key `gyro.period_ms`; Table 1: 32.768 ms).
    pub period_ns: i64,
    /// One count of incremental angle, rad (key `gyro.quantization_deg`; Table 1: 6.25e-5°).
    pub quantization_rad: f64,
    /// Scale-factor errors s1..s3, dimensionless (key `gyro.scale_factor_ppm`).
    pub scale_factor: [f64; 3],
    /// Misalignments [kU1, kU2, kU3, kL1, kL2, kL3], rad (key `gyro.misalignment_urad`):
    /// `S = [[s1,kU1,kU2],[kL1,s2,kU3],[kL2,kL3,s3]]`.
    pub misalignment_rad: [f64; 6],
    /// Fixed drift per body axis (x roll, y pitch, z yaw), rad/s
    /// (key `gyro.fixed_drift_deg_h`; Table 1 yaw/roll/pitch 5/−5/5 ⇒ x = −5, y = 5, z = 5 deg/h).
    pub fixed_drift_rad_s: [f64; 3],
    /// Rate saturation, rad/s (key `gyro.max_rate_deg_s`).
    pub max_rate_rad_s: f64,
    /// Random drift model (key `gyro.random_drift_model` = "white" | "farrenkopf").
    pub random_drift: GyroRandomDrift,
}

impl GyroConfig {
    /// Table 1: 32.768 ms, 6.25e-5° counts, fixed drift (x, y, z) = (−5, 5, 5)
    /// deg/h, white random drift σ = 0.05 deg/h per sample, no scale factor
    /// or misalignment error (the paper: "only the drift error of gyro is
    /// considered"), max rate 10 deg/s (assumed; not in the paper).
    pub fn paper_default() -> Self {
        let dph = RAD_PER_DEG / S_PER_H;
        Self {
            period_ns: 32_768_000,
            quantization_rad: 6.25e-5 * RAD_PER_DEG,
            scale_factor: [0.0; 3],
            misalignment_rad: [0.0; 6],
            fixed_drift_rad_s: [-5.0 * dph, 5.0 * dph, 5.0 * dph],
            max_rate_rad_s: 10.0 * RAD_PER_DEG,
            random_drift: GyroRandomDrift::White {
                sigma_rad_s: 0.05 * dph,
            },
        }
    }

    /// Check every parameter; the error names the scenario key.
    pub fn validate(&self) -> Result<(), SensorConfigError> {
        let dph = DEG_PER_RAD * S_PER_H;
        ensure(
            self.period_ns > 0 && self.period_ns <= 10_000_000_000,
            "gyro.period_ms",
            self.period_ns as f64 * 1e-6,
            "> 0 and ≤ 10000 ms",
        )?;
        let q = self.quantization_rad;
        ensure(
            q.is_finite() && q > 0.0 && q <= RAD_PER_DEG,
            "gyro.quantization_deg",
            q * DEG_PER_RAD,
            "> 0 and ≤ 1 deg",
        )?;
        for s in self.scale_factor {
            ensure(
                s.is_finite() && s.abs() <= 0.1,
                "gyro.scale_factor_ppm",
                s * 1e6,
                "|·| ≤ 100000 ppm",
            )?;
        }
        for k in self.misalignment_rad {
            ensure(
                k.is_finite() && k.abs() <= 0.1,
                "gyro.misalignment_urad",
                k * 1e6,
                "|·| ≤ 100000 µrad",
            )?;
        }
        for b in self.fixed_drift_rad_s {
            ensure(
                b.is_finite() && (b * dph).abs() <= 3600.0,
                "gyro.fixed_drift_deg_h",
                b * dph,
                "|·| ≤ 3600 deg/h",
            )?;
        }
        let w = self.max_rate_rad_s;
        ensure(
            w.is_finite() && w > 0.0,
            "gyro.max_rate_deg_s",
            w * DEG_PER_RAD,
            "> 0",
        )?;
        // Counts per interval at the saturation rate must fit the bus i32.
        let counts = w * self.period_ns as f64 * 1e-9 / q;
        ensure(
            counts < 1.0e9,
            "gyro.max_rate_deg_s",
            w * DEG_PER_RAD,
            "max_rate·period/quantization < 1e9 counts (fits the i32 bus field)",
        )?;
        match self.random_drift {
            GyroRandomDrift::White { sigma_rad_s } => ensure(
                sigma_rad_s.is_finite() && sigma_rad_s >= 0.0,
                "gyro.random_drift_deg_h_3sigma",
                3.0 * sigma_rad_s * dph,
                "≥ 0",
            )?,
            GyroRandomDrift::Farrenkopf {
                arw_rad_sqrt_s,
                rrw_rad_s_sqrt_s,
                gauss_markov,
            } => {
                ensure(
                    arw_rad_sqrt_s.is_finite() && arw_rad_sqrt_s >= 0.0,
                    "gyro.arw_deg_sqrt_h",
                    arw_rad_sqrt_s * DEG_PER_RAD * 60.0,
                    "≥ 0",
                )?;
                ensure(
                    rrw_rad_s_sqrt_s.is_finite() && rrw_rad_s_sqrt_s >= 0.0,
                    "gyro.rrw_deg_h_sqrt_h",
                    rrw_rad_s_sqrt_s * DEG_PER_RAD * S_PER_H * 60.0,
                    "≥ 0",
                )?;
                if let Some(gm) = gauss_markov {
                    ensure(
                        gm.sigma_rad_s.is_finite() && gm.sigma_rad_s >= 0.0,
                        "gyro.bias_gm_sigma_deg_h",
                        gm.sigma_rad_s * dph,
                        "≥ 0",
                    )?;
                    ensure(
                        gm.tau_s.is_finite() && gm.tau_s > 0.0,
                        "gyro.bias_gm_tau_h",
                        gm.tau_s / S_PER_H,
                        "> 0",
                    )?;
                }
            }
        }
        Ok(())
    }
}

/// The stream names of a triad's noise sources, one per channel.
#[derive(Clone, Copy, Debug)]
pub struct TriadStreams {
    /// White rate noise.
    pub noise: [&'static str; 3],
    /// Rate random walk.
    pub bias_walk: [&'static str; 3],
    /// Gauss–Markov bias.
    pub gauss_markov: [&'static str; 3],
}

impl TriadStreams {
    /// The body-axis channels (and channels 0–2 of the six-channel layout).
    pub const BODY_AXES: TriadStreams = TriadStreams {
        noise: names::GYRO_NOISE,
        bias_walk: names::GYRO_BIAS_WALK,
        gauss_markov: names::GYRO_GAUSS_MARKOV,
    };
    /// Channels 3–5 of the six-channel layout.
    pub const REDUNDANT: TriadStreams = TriadStreams {
        noise: names::GYRO_B_NOISE,
        bias_walk: names::GYRO_B_BIAS_WALK,
        gauss_markov: names::GYRO_B_GAUSS_MARKOV,
    };
}

/// The gyro package model. See the module docs.
#[derive(Clone, Debug)]
// Cache-line aligned, as the `World` (16-byte loads never split a line).
#[repr(align(64))]
pub struct Gyro {
    cfg: GyroConfig,
    /// I + S.
    sense: Mat3,
    /// S = 0 (no scale-factor or misalignment error): `(I + S) v = v`.
    sense_identity: bool,
    fixed_drift: Vec3,
    q_prev: Option<Quat>,
    t_prev_ns: i64,
    /// Accumulated angle minus emitted counts·q, per channel, rad.
    residual_rad: [f64; 3],
    noise: [Stream; 3],
    bias_walk: [Stream; 3],
    gm: [Stream; 3],
    /// Farrenkopf rate-random-walk bias β, rad/s.
    beta_rad_s: [f64; 3],
    /// Gauss–Markov bias g, rad/s.
    gm_rad_s: [f64; 3],
    /// Cached GM coefficients (dt_ns, e^{−Δt/τ}, σ√(1−e^{−2Δt/τ})).
    gm_coef: (i64, f64, f64),
}

impl Gyro {
    /// Build the model; validates `cfg`. The Gauss–Markov bias (if any) starts
    /// from its stationary distribution (one draw per axis).
    pub fn new(cfg: GyroConfig, streams: &RngStreams) -> Result<Self, SensorConfigError> {
        Self::triad(cfg, streams, &Mat3::identity(), TriadStreams::BODY_AXES)
    }

    /// A triad of channels whose sense axes are the rows of `axes` (body axes, unit
    /// vectors): channel i senses `axes_i · (I + S) Δθ_true`, with `cfg`'s fixed drift,
    /// noise and quantisation per channel, drawing from the streams `names`
    /// ([`GyroCluster`](super::gyro_cluster::GyroCluster) builds the six-channel layout
    /// from two).
    pub fn triad(
        cfg: GyroConfig,
        streams: &RngStreams,
        axes: &Mat3,
        names: TriadStreams,
    ) -> Result<Self, SensorConfigError> {
        cfg.validate()?;
        let [s1, s2, s3] = cfg.scale_factor;
        let [ku1, ku2, ku3, kl1, kl2, kl3] = cfg.misalignment_rad;
        let sense = axes * (Mat3::identity() + Mat3::new(s1, ku1, ku2, kl1, s2, ku3, kl2, kl3, s3));
        let mk = |n: [&str; 3]| {
            [
                streams.stream(n[0]),
                streams.stream(n[1]),
                streams.stream(n[2]),
            ]
        };
        let mut gyro = Self {
            cfg,
            sense,
            sense_identity: sense == Mat3::identity(),
            fixed_drift: Vec3::from(cfg.fixed_drift_rad_s),
            q_prev: None,
            t_prev_ns: 0,
            residual_rad: [0.0; 3],
            noise: mk(names.noise),
            bias_walk: mk(names.bias_walk),
            gm: mk(names.gauss_markov),
            beta_rad_s: [0.0; 3],
            gm_rad_s: [0.0; 3],
            gm_coef: (-1, 0.0, 0.0),
        };
        if let GyroRandomDrift::Farrenkopf {
            gauss_markov: Some(g),
            ..
        } = cfg.random_drift
        {
            for i in 0..3 {
                gyro.gm_rad_s[i] = g.sigma_rad_s * gyro.gm[i].normal();
            }
        }
        Ok(gyro)
    }

    /// The configuration.
    pub fn config(&self) -> &GyroConfig {
        &self.cfg
    }

    /// Sync interval, ns.
    pub fn period_ns(&self) -> i64 {
        self.cfg.period_ns
    }

    /// Latch `snap` as the start of the next interval (zero accumulated
    /// residual is kept).
    pub fn reset(&mut self, snap: &TruthSnapshot) {
        self.q_prev = Some(snap.q_body_from_eci);
        self.t_prev_ns = snap.t_ns;
    }

    /// True total drift rate in body axes, rad/s: fixed + current random bias
    /// (Farrenkopf β + Gauss–Markov g; the white model has no bias state).
    /// For truth logging only.
    pub fn true_drift_rate_body_rad_s(&self) -> Vec3 {
        self.fixed_drift + Vec3::from(self.beta_rad_s) + Vec3::from(self.gm_rad_s)
    }

    /// Gyro packet for the interval ending at `snap.t_ns`, the true
    /// incremental angle reconstructed from the attitude quaternions
    /// (equation 1 of the module docs). Does not allocate.
    pub fn sample(&mut self, snap: &TruthSnapshot) -> GyroPacket {
        let Some(q_prev) = self.q_prev.filter(|_| snap.t_ns > self.t_prev_ns) else {
            return self.latch(snap);
        };
        let dtheta_true = nadir_geometry::rotvec(&(q_prev * snap.q_body_from_eci.inverse()));
        self.measure(snap, &dtheta_true)
    }

    /// Gyro packet for the interval ending at `snap.t_ns` from the true
    /// integral of the body rate over the interval, `∫ω dt` in body axes
    /// (rad) — e.g. [`crate::world::World::take_rate_integral`] taken at the
    /// previous and at this sample. This is what a rate-integrating gyro
    /// senses (equation 1′ of the module docs); the rest of the model is the
    /// same as [`Self::sample`] (the same arithmetic on `dtheta_true`).
    /// The first call (or a call not after the previous one) latches and
    /// returns zero counts, as `sample` does. Does not allocate.
    pub fn sample_rate_integral(&mut self, snap: &TruthSnapshot, dtheta_true: &Vec3) -> GyroPacket {
        if self.q_prev.is_none() || snap.t_ns <= self.t_prev_ns {
            return self.latch(snap);
        }
        self.measure(snap, dtheta_true)
    }

    /// Latch `snap` and return the zero packet (first sample).
    #[cold]
    fn latch(&mut self, snap: &TruthSnapshot) -> GyroPacket {
        self.reset(snap);
        GyroPacket {
            t_ns: snap.t_ns,
            delta_counts: [0; 3],
            saturated: [false; 3],
        }
    }

    /// Equations 2–5 for the true increment `dtheta_true` over
    /// `(t_prev, snap.t_ns]` (`snap.t_ns > t_prev`); latches `snap`.
    #[inline(always)]
    fn measure(&mut self, snap: &TruthSnapshot, dtheta_true: &Vec3) -> GyroPacket {
        let mut pkt = GyroPacket {
            t_ns: snap.t_ns,
            delta_counts: [0; 3],
            saturated: [false; 3],
        };
        let dtheta_true = *dtheta_true;
        let dt_ns = snap.t_ns - self.t_prev_ns;
        let dt = dt_ns as f64 * 1e-9;
        let sensed = if self.sense_identity {
            dtheta_true
        } else {
            self.sense * dtheta_true
        };
        let mut dtheta = sensed + self.fixed_drift * dt;

        match self.cfg.random_drift {
            GyroRandomDrift::White { sigma_rad_s } => {
                for i in 0..3 {
                    dtheta[i] += sigma_rad_s * dt * self.noise[i].normal();
                }
            }
            GyroRandomDrift::Farrenkopf {
                arw_rad_sqrt_s: sv,
                rrw_rad_s_sqrt_s: su,
                gauss_markov,
            } => {
                let sd_v = (sv * sv / dt + su * su * dt / 12.0).sqrt();
                let sd_u = su * dt.sqrt();
                let (phi, sd_g) = match gauss_markov {
                    Some(g) => {
                        if self.gm_coef.0 != dt_ns {
                            let phi = (-dt / g.tau_s).exp();
                            self.gm_coef = (
                                dt_ns,
                                phi,
                                g.sigma_rad_s * (1.0 - phi * phi).max(0.0).sqrt(),
                            );
                        }
                        (self.gm_coef.1, self.gm_coef.2)
                    }
                    None => (1.0, 0.0),
                };
                for i in 0..3 {
                    let b0 = self.beta_rad_s[i];
                    let b1 = b0 + sd_u * self.bias_walk[i].normal();
                    self.beta_rad_s[i] = b1;
                    let mut rate_err = 0.5 * (b0 + b1) + sd_v * self.noise[i].normal();
                    if gauss_markov.is_some() {
                        let g0 = self.gm_rad_s[i];
                        let g1 = phi * g0 + sd_g * self.gm[i].normal();
                        self.gm_rad_s[i] = g1;
                        rate_err += 0.5 * (g0 + g1);
                    }
                    dtheta[i] += rate_err * dt;
                }
            }
        }

        let lim = self.cfg.max_rate_rad_s * dt;
        let q = self.cfg.quantization_rad;
        for i in 0..3 {
            let mut d = dtheta[i];
            if d.abs() > lim {
                d = lim.copysign(d);
                pkt.saturated[i] = true;
            }
            let r = self.residual_rad[i] + d;
            // |n| < 1e9 + 1 (validated): exact in f64, fits the i32 field.
            let n = round_ties_away(r / q);
            self.residual_rad[i] = r - n as f64 * q;
            pkt.delta_counts[i] = n as i32;
        }
        self.q_prev = Some(snap.q_body_from_eci);
        self.t_prev_ns = snap.t_ns;
        pkt
    }
}

#[cfg(test)]
mod tests {
    use super::round_ties_away;

    /// Oracle: `f64::round` (libm), on ties, their neighbours, values up to
    /// and beyond 2⁵² and near 2⁶³, and a dense sweep; NaN and overflow.
    #[test]
    fn round_ties_away_equals_f64_round() {
        let mut xs = vec![
            0.0,
            -0.0,
            0.49999999999999994,
            -0.49999999999999994,
            4_503_599_627_370_495.5,
            -4_503_599_627_370_495.5,
            4_503_599_627_370_496.0,
            -4_503_599_627_370_497.0,
            9.2e18,
            -9.2e18,
        ];
        for k in -2000..=2000 {
            let h = k as f64 * 0.5;
            xs.extend([
                h,
                f64::from_bits(h.to_bits() + 1),
                f64::from_bits(h.to_bits().wrapping_sub(1)),
            ]);
        }
        for k in 0..100_000 {
            xs.push((k as f64 * 0.618_033_988_749_895).sin() * 1e9);
        }
        // (The sweep's `0.0 − 1 ulp` bit pattern is a NaN: checked below.)
        for x in xs.into_iter().filter(|x| !x.is_nan()) {
            let (a, b) = (round_ties_away(x), x.round());
            assert!(a as f64 == b, "{x:e}: {a} vs {b}");
        }
        assert_eq!(round_ties_away(f64::NAN), 0);
        assert_eq!(round_ties_away(f64::INFINITY), i64::MAX);
        assert_eq!(round_ties_away(-1e300), i64::MIN);
    }
}
