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
//! No scan geometry, no altitude dependence, no Sun/Moon interference other
//! than the scheduled glitch list; the systematic error is injected, not
//! emergent (that is the conical-scan model's job, docs/model.md#truth-models).
//!
//! ## References
//! Paper §2.2, Table 1, eq. (5); docs/model.md#table-1; docs/model.md#horizon (why 2ω0 / 1ω0).
//!
//! ## Verified by
//! `tests/val_sensors.rs`: `val_es_noise_std_and_2w0_least_squares`,
//! `val_es_lock_range_and_glitch`, `determinism_*`,
//! `invalid_parameters_are_rejected_naming_the_field`; `tests/sensors_no_alloc.rs`.

use super::gyro::{ensure, ensure_rate, SensorConfigError};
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
        Ok(Self {
            omega0_rad_s: 2.0 * std::f64::consts::PI / cfg.orbit_period_s,
            glitches_ns,
            noise: [
                streams.stream(names::EARTH_SENSOR_ROLL),
                streams.stream(names::EARTH_SENSOR_PITCH),
            ],
            cfg,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &EarthSensorConfig {
        &self.cfg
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

    /// Sample as the concrete message type.
    pub fn sample_angles(&mut self, snap: &TruthSnapshot) -> EarthSensorAngles {
        // The rotation-matrix path of `orbit_relative` (trig-free; the same
        // angles as `attitude_angles_rad()` to rounding).
        let truth = snap.orbit_relative().attitude_angles_rad;
        let (err, glitch_invalid) = self.error_at(snap.t_ns);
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
