//! # Earth (horizon) sensor — the paper's parametric model
//!
//! Roll and pitch of the body w.r.t. the **true** orbit frame, corrupted by
//! the systematic errors the paper models as orbit harmonics, plus white
//! noise, at 4 Hz (Table 1). A second, physical conical-scan model will plug
//! in behind the same [`EarthSensorModel`] interface (enum [`EarthSensor`]).
//!
//! ## Inputs / outputs
//! * Input: [`crate::TruthSnapshot`] — the true roll x, pitch y (rotation
//!   vector of `q_orbit_from_body`, from [`crate::TruthSnapshot::orbit_relative`]),
//!   `t_ns`.
//! * Output: [`nadir_interfaces::EarthSensorOutput::Angles`] — roll, pitch
//!   (rad) and `valid`.
//! * Truth logging: [`ParametricEarthSensor::systematic_error_rad`] (the
//!   systematic + glitch error at a time, per axis, without noise).
//!
//! ## Equations (per axis a ∈ {roll, pitch}, t = `t_ns`·1e-9 s)
//! `m_a = α_a + A2_a sin(2ω0 t + p2_a) + A1_a sin(ω0 t + p1_a) + b_a + g_a(t) + σ_a N`
//! with ω0 = 2π / T_nodal (Table 1: T = 6080.929 s), α the true angle, g
//! the offset of any scheduled glitch active at t (glitches add), N ~ N(0,1)
//! from the streams `earth_sensor/roll`, `earth_sensor/pitch` (drawn on every
//! sample, valid or not, so the noise sequence does not depend on validity).
//! The phase reference is the scenario epoch (t = 0). The paper's eq. (5) is
//! `φ_e = φ_m sin(2ω0 t)`: p2 = 0 by default.
//!
//! ## Truth error sources beyond the paper (all 0 = off; docs/model.md#error-sources)
//! `m_a += A3_a sin(3ω0 t + p3_a) + δA2_a,k sin(2ω0 t + p2_a) + c_a(t)`:
//! * a 3ω0 harmonic (`amp_3w0_deg`, `phase_3w0_deg`);
//! * orbit-to-orbit variation of the 2ω0 amplitude: `δA2_a,k = σ_k N` drawn
//!   once for each orbit k = ⌊t / T⌋ (in order, stream
//!   `earth_sensor/<axis>/amp_2w0_orbit`, so orbit k's value does not depend
//!   on when the sensor is sampled) (`amp_2w0_orbit_sigma_deg`);
//! * a first-order Gauss–Markov coloured error, exactly discretised at the
//!   sample period Δt: `c_k = φ c_{k−1} + σ_c √(1 − φ²) N`, φ = e^{−Δt/τ},
//!   started from its stationary N(0, σ_c²) (stream
//!   `earth_sensor/<axis>/coloured`, drawn on every sample)
//!   (`coloured_sigma_deg`, `coloured_tau_s`);
//! * the mount error and the time-tag error of [`super::SensorView`]
//!   (`earth_sensor.mount_error_deg`, `earth_sensor.time_tag_error_ms`): α is
//!   the attitude of the sensor's true frame, `time_tag_error_ms` before the
//!   sample's time tag. The flight software assumes a perfect mount and tag.
//!
//! A term whose parameter is 0 is not evaluated (no draw, no sine), so a
//! scenario without them gives the same bits as before.
//!
//! Validity: `valid = false` when |true roll| or |true pitch| exceeds
//! `lock_range_rad` (loss of lock; 10° default, assumed), or during a glitch
//! flagged `invalidate`. Invalid samples still carry the computed angles
//! (the consumer must honour `valid`).
//!
//! ## Defaults ([`EarthSensorConfig::paper_default`])
//! σ = 0.12°/3 = 0.04° per axis; A2 = 0.2° roll, 0.3° pitch; A1 = 0; bias 0;
//! period 250 ms.
//!
//! ## Limitations
//! No scan geometry (the Sun/Moon intrusion of [`super::intrusion`] is
//! tested on the default conical scanner's strips and adds a fixed error or
//! invalidates), no altitude dependence; the systematic error is injected, not
//! emergent (that is the conical-scan model's job, docs/model.md#truth-models).
//!
//! ## References
//! Paper §2.2, Table 1, eq. (5); docs/model.md#table-1; docs/model.md#horizon (why 2ω0 / 1ω0).
//!
//! ## Verified by
//! `tests/val_sensors.rs`: `val_es_noise_std_and_2w0_least_squares`,
//! `val_es_lock_range_and_glitch`, `determinism_*`,
//! `invalid_parameters_are_rejected_naming_the_field`; `tests/sensors_no_alloc.rs`.

use super::conical::ConicalEarthSensorConfig;
use super::gyro::{ensure, ensure_rate, SensorConfigError};
use super::intrusion::{
    head_intrusion, HeadIntrusion, Intruders, IntrusionConfig, IntrusionResponse,
};
use crate::rng::{names, RngStreams, Stream};
use crate::TruthSnapshot;
use nadir_geometry::consts::{DEG_PER_RAD, RAD_PER_DEG};
use nadir_interfaces::{EarthSensorAngles, EarthSensorOutput};

/// Systematic error of one axis: `A2 sin(2ω0 t + p2) + A1 sin(ω0 t + p1) + bias`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EsSystematic {
    /// 2ω0 amplitude, rad (key `earth_sensor.<axis>.amp_2w0_deg`).
    pub amp_2w0_rad: f64,
    /// 2ω0 phase, rad (key `earth_sensor.<axis>.phase_2w0_deg`).
    pub phase_2w0_rad: f64,
    /// 1ω0 (radiance) amplitude, rad (key `earth_sensor.<axis>.amp_1w0_deg`).
    pub amp_1w0_rad: f64,
    /// 1ω0 phase, rad (key `earth_sensor.<axis>.phase_1w0_deg`).
    pub phase_1w0_rad: f64,
    /// Constant bias, rad (key `earth_sensor.<axis>.bias_deg`).
    pub bias_rad: f64,
    /// 3ω0 amplitude, rad (key `earth_sensor.<axis>.amp_3w0_deg`).
    pub amp_3w0_rad: f64,
    /// 3ω0 phase, rad (key `earth_sensor.<axis>.phase_3w0_deg`).
    pub phase_3w0_rad: f64,
    /// 1σ of the per-orbit offset of the 2ω0 amplitude, rad
    /// (key `earth_sensor.<axis>.amp_2w0_orbit_sigma_deg`).
    pub amp_2w0_orbit_sigma_rad: f64,
    /// Stationary 1σ of the Gauss–Markov coloured error, rad
    /// (key `earth_sensor.<axis>.coloured_sigma_deg`).
    pub coloured_sigma_rad: f64,
    /// Its correlation time, s (key `earth_sensor.<axis>.coloured_tau_s`).
    pub coloured_tau_s: f64,
}

/// A scheduled glitch (e.g. Sun or Moon in the scan): an offset on
/// `[t_start_s, t_end_s)`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EsGlitch {
    /// Start, s since the epoch (inclusive).
    pub t_start_s: f64,
    /// End, s since the epoch (exclusive).
    pub t_end_s: f64,
    /// Offset added to [roll, pitch], rad.
    pub offset_rad: [f64; 2],
    /// Also flag the samples invalid.
    pub invalidate: bool,
}

/// Parametric earth-sensor configuration, SI.
#[derive(Clone, Debug, PartialEq)]
pub struct EarthSensorConfig {
    /// Sample period, ns (key `earth_sensor.rate_hz`; 4 Hz ⇒ 250 ms).
    pub period_ns: i64,
    /// White noise 1σ [roll, pitch], rad (key `earth_sensor.noise_deg_3sigma`, ÷3).
    pub noise_sigma_rad: [f64; 2],
    /// Systematic error [roll, pitch].
    pub systematic: [EsSystematic; 2],
    /// Period defining ω0 = 2π/T, s (key `earth_sensor.orbit_period_s`; Table 1 nodal 6080.929 s).
    pub orbit_period_s: f64,
    /// Loss-of-lock threshold on |true roll| and |true pitch|, rad (key `earth_sensor.lock_range_deg`).
    pub lock_range_rad: f64,
    /// Scheduled glitches (key `earth_sensor.glitches`).
    pub glitches: Vec<EsGlitch>,
    /// True mounting misalignment, rotation vector in body axes, rad
    /// (key `earth_sensor.mount_error_deg`; both models).
    pub mount_error_rad: [f64; 3],
    /// Time-tag error, s: the sample is of the world this long before its
    /// tag (key `earth_sensor.time_tag_error_ms`; both models).
    pub time_tag_error_s: f64,
    /// Sun/Moon intrusion (keys `earth_sensor.intrusion.*`; both models; off by default).
    pub intrusion: IntrusionConfig,
}

/// Largest |time-tag error| of any sensor, s (±100 ms).
pub const MAX_TIME_TAG_ERROR_S: f64 = 0.1;
/// Largest |mount-error component| of any sensor, rad (1°).
pub const MAX_MOUNT_ERROR_RAD: f64 = 1.0 * RAD_PER_DEG;

impl EarthSensorConfig {
    /// The sensor's view of the world (mount and time-tag errors).
    pub fn view(&self) -> super::SensorView {
        super::SensorView::new(self.mount_error_rad, self.time_tag_error_s)
    }
}

impl EarthSensorConfig {
    /// Table 1 values (see the module docs).
    pub fn paper_default() -> Self {
        let sys = |a2_deg: f64| EsSystematic {
            amp_2w0_rad: a2_deg * RAD_PER_DEG,
            ..Default::default()
        };
        Self {
            period_ns: 250_000_000,
            noise_sigma_rad: [0.04 * RAD_PER_DEG; 2],
            systematic: [sys(0.2), sys(0.3)],
            orbit_period_s: 6080.929,
            lock_range_rad: 10.0 * RAD_PER_DEG,
            glitches: Vec::new(),
            mount_error_rad: [0.0; 3],
            time_tag_error_s: 0.0,
            intrusion: IntrusionConfig::default(),
        }
    }

    /// Check every parameter; the error names the scenario key.
    pub fn validate(&self) -> Result<(), SensorConfigError> {
        ensure_rate(self.period_ns, "earth_sensor.rate_hz")?;
        for s in self.noise_sigma_rad {
            ensure(
                (0.0..0.1).contains(&s),
                "earth_sensor.noise_deg_3sigma",
                3.0 * s * DEG_PER_RAD,
                "≥ 0 and < 17 deg",
            )?;
        }
        const AXES: [[&str; 5]; 2] = [
            [
                "earth_sensor.roll.amp_2w0_deg",
                "earth_sensor.roll.phase_2w0_deg",
                "earth_sensor.roll.amp_1w0_deg",
                "earth_sensor.roll.phase_1w0_deg",
                "earth_sensor.roll.bias_deg",
            ],
            [
                "earth_sensor.pitch.amp_2w0_deg",
                "earth_sensor.pitch.phase_2w0_deg",
                "earth_sensor.pitch.amp_1w0_deg",
                "earth_sensor.pitch.phase_1w0_deg",
                "earth_sensor.pitch.bias_deg",
            ],
        ];
        for (s, k) in self.systematic.iter().zip(AXES.iter()) {
            let vals = [
                s.amp_2w0_rad,
                s.phase_2w0_rad,
                s.amp_1w0_rad,
                s.phase_1w0_rad,
                s.bias_rad,
            ];
            for (j, (v, key)) in vals.iter().zip(k.iter()).enumerate() {
                let ok = if j == 1 || j == 3 {
                    v.is_finite()
                } else {
                    v.is_finite() && v.abs() <= 0.2
                };
                ensure(
                    ok,
                    key,
                    v * DEG_PER_RAD,
                    if j == 1 || j == 3 {
                        "finite"
                    } else {
                        "|·| ≤ 11.4 deg"
                    },
                )?;
            }
        }
        const EXTRA: [[&str; 5]; 2] = [
            [
                "earth_sensor.roll.amp_3w0_deg",
                "earth_sensor.roll.phase_3w0_deg",
                "earth_sensor.roll.amp_2w0_orbit_sigma_deg",
                "earth_sensor.roll.coloured_sigma_deg",
                "earth_sensor.roll.coloured_tau_s",
            ],
            [
                "earth_sensor.pitch.amp_3w0_deg",
                "earth_sensor.pitch.phase_3w0_deg",
                "earth_sensor.pitch.amp_2w0_orbit_sigma_deg",
                "earth_sensor.pitch.coloured_sigma_deg",
                "earth_sensor.pitch.coloured_tau_s",
            ],
        ];
        for (s, k) in self.systematic.iter().zip(EXTRA.iter()) {
            ensure(
                s.amp_3w0_rad.is_finite() && s.amp_3w0_rad.abs() <= 0.2,
                k[0],
                s.amp_3w0_rad * DEG_PER_RAD,
                "|·| ≤ 11.4 deg",
            )?;
            ensure(s.phase_3w0_rad.is_finite(), k[1], s.phase_3w0_rad, "finite")?;
            for (v, key) in [
                (s.amp_2w0_orbit_sigma_rad, k[2]),
                (s.coloured_sigma_rad, k[3]),
            ] {
                ensure(
                    v.is_finite() && (0.0..=0.2).contains(&v),
                    key,
                    v * DEG_PER_RAD,
                    "≥ 0 and ≤ 11.4 deg",
                )?;
            }
            let tau = s.coloured_tau_s;
            ensure(
                tau.is_finite() && tau >= 0.0 && (s.coloured_sigma_rad == 0.0 || tau > 0.0),
                k[4],
                tau,
                "≥ 0 s, and > 0 when coloured_sigma_deg > 0",
            )?;
        }
        for m in self.mount_error_rad {
            ensure(
                m.is_finite() && m.abs() <= MAX_MOUNT_ERROR_RAD,
                "earth_sensor.mount_error_deg",
                m * DEG_PER_RAD,
                "|·| ≤ 1 deg per axis",
            )?;
        }
        let tt = self.time_tag_error_s;
        ensure(
            tt.is_finite() && tt.abs() <= MAX_TIME_TAG_ERROR_S,
            "earth_sensor.time_tag_error_ms",
            tt * 1e3,
            "-100 ..= 100 ms",
        )?;
        let t = self.orbit_period_s;
        ensure(
            t.is_finite() && t >= 60.0,
            "earth_sensor.orbit_period_s",
            t,
            "≥ 60 s",
        )?;
        let l = self.lock_range_rad;
        ensure(
            l.is_finite() && l > 0.0 && l <= std::f64::consts::FRAC_PI_2,
            "earth_sensor.lock_range_deg",
            l * DEG_PER_RAD,
            "> 0 and ≤ 90 deg",
        )?;
        self.intrusion.validate()?;
        for g in &self.glitches {
            ensure(
                g.t_start_s.is_finite(),
                "earth_sensor.glitches.t_start_s",
                g.t_start_s,
                "finite",
            )?;
            ensure(
                g.t_end_s.is_finite() && g.t_end_s > g.t_start_s,
                "earth_sensor.glitches.t_end_s",
                g.t_end_s,
                "finite and > t_start_s",
            )?;
            for o in g.offset_rad {
                ensure(
                    o.is_finite() && o.abs() <= 1.0,
                    "earth_sensor.glitches.offset_deg",
                    o * DEG_PER_RAD,
                    "|·| ≤ 57 deg",
                )?;
            }
        }
        Ok(())
    }
}

/// The interface every earth-sensor model offers the runner.
pub trait EarthSensorModel {
    /// Sample period, ns.
    fn period_ns(&self) -> i64;
    /// One output for the truth at `snap`. Must not allocate.
    fn sample(&mut self, snap: &TruthSnapshot) -> EarthSensorOutput;
    /// True (noise-free) systematic error [roll, pitch] at `t_ns`, rad, for
    /// truth logging (models whose error emerges from geometry may return
    /// their measured-minus-true without noise).
    fn systematic_error_rad(&self, t_ns: i64) -> [f64; 2];
}

/// The paper's parametric earth sensor. See the module docs.
#[derive(Clone, Debug)]
pub struct ParametricEarthSensor {
    cfg: EarthSensorConfig,
    omega0_rad_s: f64,
    /// Glitches in integer ns: (start, end, offset, invalidate).
    glitches_ns: Vec<(i64, i64, [f64; 2], bool)>,
    noise: [Stream; 2],
    /// Mount and time-tag errors.
    view: super::SensorView,
    /// Any of the extra terms (3ω0, orbit-to-orbit 2ω0, coloured) is on.
    extra_on: bool,
    /// Per-orbit 2ω0 amplitude offsets: the orbit they hold, per axis.
    orbit_k: i64,
    amp_2w0_orbit_rad: [f64; 2],
    orbit_streams: [Stream; 2],
    /// Gauss–Markov coloured error: state per axis, (φ, σ√(1 − φ²)) per axis.
    coloured_rad: [f64; 2],
    coloured_coef: [(f64, f64); 2],
    coloured_streams: [Stream; 2],
    /// A sample has been taken (the coloured error's first sample is its
    /// stationary start).
    sampled: bool,
    /// Sun/Moon intrusion on the default conical scanner's strips; `None`: off.
    intrusion: Option<(Intruders, ConicalEarthSensorConfig)>,
    /// The body in either strip at the last sample (intrusion on).
    last_intrusion: Option<HeadIntrusion>,
}

impl ParametricEarthSensor {
    /// Build the model; validates `cfg`.
    pub fn new(cfg: EarthSensorConfig, streams: &RngStreams) -> Result<Self, SensorConfigError> {
        cfg.validate()?;
        let glitches_ns = cfg
            .glitches
            .iter()
            .map(|g| {
                (
                    (g.t_start_s * 1e9).round() as i64,
                    (g.t_end_s * 1e9).round() as i64,
                    g.offset_rad,
                    g.invalidate,
                )
            })
            .collect();
        let sys = cfg.systematic;
        let extra_on = sys.iter().any(|s| {
            s.amp_3w0_rad != 0.0 || s.amp_2w0_orbit_sigma_rad != 0.0 || s.coloured_sigma_rad != 0.0
        });
        let dt = cfg.period_ns as f64 * 1e-9;
        let coloured_coef = sys.map(|s| {
            if s.coloured_sigma_rad > 0.0 {
                let phi = (-dt / s.coloured_tau_s).exp();
                (
                    phi,
                    s.coloured_sigma_rad * (1.0 - phi * phi).max(0.0).sqrt(),
                )
            } else {
                (0.0, 0.0)
            }
        });
        let orbit_streams = names::EARTH_SENSOR_AMP_2W0_ORBIT.map(|n| streams.stream(n));
        let coloured_streams = names::EARTH_SENSOR_COLOURED.map(|n| streams.stream(n));
        let mut es = Self {
            omega0_rad_s: 2.0 * std::f64::consts::PI / cfg.orbit_period_s,
            glitches_ns,
            noise: [
                streams.stream(names::EARTH_SENSOR_ROLL),
                streams.stream(names::EARTH_SENSOR_PITCH),
            ],
            view: cfg.view(),
            extra_on,
            orbit_k: 0,
            amp_2w0_orbit_rad: [0.0; 2],
            orbit_streams,
            coloured_rad: [0.0; 2],
            coloured_coef,
            coloured_streams,
            sampled: false,
            intrusion: None,
            last_intrusion: None,
            cfg,
        };
        for i in 0..2 {
            let s = es.cfg.systematic[i];
            if s.amp_2w0_orbit_sigma_rad > 0.0 {
                es.amp_2w0_orbit_rad[i] = s.amp_2w0_orbit_sigma_rad * es.orbit_streams[i].normal();
            }
            if s.coloured_sigma_rad > 0.0 {
                es.coloured_rad[i] = s.coloured_sigma_rad * es.coloured_streams[i].normal();
            }
        }
        Ok(es)
    }

    /// The configuration.
    pub fn config(&self) -> &EarthSensorConfig {
        &self.cfg
    }

    /// The sensor with Sun/Moon intrusion modelled on the strips of the
    /// default two-head conical scanner ([`super::intrusion`], parametric equivalent).
    pub fn with_intrusion(mut self, intrusion: Intruders) -> Self {
        self.intrusion = intrusion
            .config()
            .enabled()
            .then(|| (intrusion, ConicalEarthSensorConfig::default_two_head()));
        self
    }

    /// The body in either strip at the last sample (`None`: none, or off).
    pub fn last_intrusion(&self) -> Option<HeadIntrusion> {
        self.last_intrusion
    }

    /// The intrusion's (roll, pitch) error and invalidity at `snap` (the
    /// sensor's view of it).
    #[cold]
    fn intrude(&mut self, snap: &TruthSnapshot) -> ([f64; 2], bool) {
        let Some((intr, scanner)) = self.intrusion.as_mut() else {
            return ([0.0; 2], false);
        };
        let bodies = intr.bodies(snap);
        let hit = (0..2).find_map(|i| {
            let g = super::conical::scan_geometry(scanner, i, &snap.q_body_from_eci);
            head_intrusion(&g, &bodies)
        });
        self.last_intrusion = hit;
        match hit {
            Some(h) if h.response == IntrusionResponse::Invalidate => ([0.0; 2], true),
            Some(_) => (intr.config().parametric_error_rad, false),
            None => ([0.0; 2], false),
        }
    }

    /// ω0 used for the harmonics, rad/s.
    pub fn omega0_rad_s(&self) -> f64 {
        self.omega0_rad_s
    }

    /// Harmonic systematic + bias + glitch offsets at `t_ns`, and whether an
    /// invalidating glitch is active.
    fn error_at(&self, t_ns: i64) -> ([f64; 2], bool) {
        let t = t_ns as f64 * 1e-9;
        let w = self.omega0_rad_s;
        let mut e = [0.0; 2];
        // Roll and pitch share the 2ω0 phase by default (eq. 5): one sine.
        let mut last_2w0 = (f64::NAN, 0.0);
        for (ea, s) in e.iter_mut().zip(self.cfg.systematic.iter()) {
            // A zero amplitude contributes ±0: skip its sine (same sum).
            let h2 = if s.amp_2w0_rad != 0.0 {
                let arg = 2.0 * w * t + s.phase_2w0_rad;
                if arg.to_bits() != last_2w0.0.to_bits() {
                    last_2w0 = (arg, arg.sin());
                }
                s.amp_2w0_rad * last_2w0.1
            } else {
                0.0
            };
            let h1 = if s.amp_1w0_rad != 0.0 {
                s.amp_1w0_rad * (w * t + s.phase_1w0_rad).sin()
            } else {
                0.0
            };
            *ea = h2 + h1 + s.bias_rad;
        }
        if self.extra_on {
            for (i, (ea, s)) in e.iter_mut().zip(self.cfg.systematic.iter()).enumerate() {
                if s.amp_3w0_rad != 0.0 {
                    *ea += s.amp_3w0_rad * (3.0 * w * t + s.phase_3w0_rad).sin();
                }
                if s.amp_2w0_orbit_sigma_rad != 0.0 {
                    *ea += self.amp_2w0_orbit_rad[i] * (2.0 * w * t + s.phase_2w0_rad).sin();
                }
                *ea += self.coloured_rad[i];
            }
        }
        let mut invalid = false;
        for &(a, b, off, inv) in &self.glitches_ns {
            if t_ns >= a && t_ns < b {
                e[0] += off[0];
                e[1] += off[1];
                invalid |= inv;
            }
        }
        (e, invalid)
    }

    /// Advance the per-orbit 2ω0 offsets to the orbit of `t_ns` and the
    /// coloured error by one sample.
    #[cold]
    fn advance_extra(&mut self, t_ns: i64) {
        let k = (t_ns as f64 * 1e-9 / self.cfg.orbit_period_s).floor() as i64;
        for i in 0..2 {
            let s = self.cfg.systematic[i];
            if s.amp_2w0_orbit_sigma_rad > 0.0 {
                let mut ko = self.orbit_k;
                while ko < k {
                    self.amp_2w0_orbit_rad[i] =
                        s.amp_2w0_orbit_sigma_rad * self.orbit_streams[i].normal();
                    ko += 1;
                }
            }
            if s.coloured_sigma_rad > 0.0 && self.sampled {
                let (phi, q) = self.coloured_coef[i];
                self.coloured_rad[i] =
                    phi * self.coloured_rad[i] + q * self.coloured_streams[i].normal();
            }
        }
        self.orbit_k = self.orbit_k.max(k);
        self.sampled = true;
    }

    /// Sample as the concrete message type.
    pub fn sample_angles(&mut self, snap: &TruthSnapshot) -> EarthSensorAngles {
        if self.extra_on {
            self.advance_extra(snap.t_ns);
        }
        // The rotation-matrix path of `orbit_relative` (trig-free; the same
        // angles as `attitude_angles_rad()` to rounding).
        let truth = if self.view.is_identity() {
            snap.orbit_relative().attitude_angles_rad
        } else {
            self.view.view(snap).orbit_relative().attitude_angles_rad
        };
        let (mut err, mut glitch_invalid) = self.error_at(snap.t_ns);
        if self.intrusion.is_some() {
            let seen = self.view.view(snap);
            let (e, inv) = self.intrude(&seen);
            err[0] += e[0];
            err[1] += e[1];
            glitch_invalid |= inv;
        }
        let n_roll = self.noise[0].normal();
        let n_pitch = self.noise[1].normal();
        let lock =
            truth.x.abs() <= self.cfg.lock_range_rad && truth.y.abs() <= self.cfg.lock_range_rad;
        EarthSensorAngles {
            t_ns: snap.t_ns,
            roll_rad: truth.x + err[0] + self.cfg.noise_sigma_rad[0] * n_roll,
            pitch_rad: truth.y + err[1] + self.cfg.noise_sigma_rad[1] * n_pitch,
            valid: lock && !glitch_invalid,
        }
    }
}

impl EarthSensorModel for ParametricEarthSensor {
    fn period_ns(&self) -> i64 {
        self.cfg.period_ns
    }
    fn sample(&mut self, snap: &TruthSnapshot) -> EarthSensorOutput {
        EarthSensorOutput::Angles(self.sample_angles(snap))
    }
    fn systematic_error_rad(&self, t_ns: i64) -> [f64; 2] {
        self.error_at(t_ns).0
    }
}

/// Earth-sensor model selection (enum dispatch, no allocation).
// One instance per run, held by value so that sampling never touches the heap;
// the size difference between the variants costs nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug)]
pub enum EarthSensor {
    /// The paper's parametric model.
    Parametric(ParametricEarthSensor),
    /// The physical conical-scan model ([`super::conical`]).
    Conical(super::conical::ConicalEarthSensor),
}

impl EarthSensorModel for EarthSensor {
    fn period_ns(&self) -> i64 {
        match self {
            EarthSensor::Parametric(m) => m.period_ns(),
            EarthSensor::Conical(m) => m.period_ns(),
        }
    }
    fn sample(&mut self, snap: &TruthSnapshot) -> EarthSensorOutput {
        match self {
            EarthSensor::Parametric(m) => m.sample(snap),
            EarthSensor::Conical(m) => m.sample(snap),
        }
    }
    fn systematic_error_rad(&self, t_ns: i64) -> [f64; 2] {
        match self {
            EarthSensor::Parametric(m) => m.systematic_error_rad(t_ns),
            EarthSensor::Conical(m) => m.systematic_error_rad(t_ns),
        }
    }
}
