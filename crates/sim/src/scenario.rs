//! Scenario files: TOML in datasheet units → validated SI [`Scenario`].
//!
//! Two stages (SPEC §3 / aesthetics §4.6):
//! 1. [`ScenarioFile`] mirrors the file (serde, `deny_unknown_fields` on every
//!    table, the unit in every key). A user file is deep-merged over the
//!    built-in [`PAPER_TOML`] (keys it leaves out keep the paper's values),
//!    then `--set key.path=value` overrides are applied to the merged
//!    `toml::Value`, then the value is typed with `serde_path_to_error`, so a
//!    type error or an unknown key names its dotted key path.
//! 2. [`Scenario::from_file`] converts to SI (radians, metres, seconds,
//!    integer nanoseconds) and range-checks every number; a bad value gives
//!    [`ScenarioError::Range`] with the key path, the value and the allowed
//!    range.
//!
//! Nothing here touches the filesystem except [`load`], which reads the file
//! and names it in errors.
//!
//! Verified by `crates/sim/tests/scenario.rs` (malformed TOML, unknown key,
//! wrong type, out-of-range value, `--set` overrides, paper defaults).

use nadir_fsw::FswParams;
use nadir_geometry::consts::{NS_PER_S, RAD_PER_DEG, S_PER_H};
use nadir_truth::dynamics::{Disturbances, Inertia, SpacecraftConfig, WheelConfig, WheelLayout};
use nadir_truth::eclipse::ShadowModel;
use nadir_truth::orbit::{Elements, ForceModel};
use nadir_truth::sensors::conical::ConicalEarthSensorConfig;
use nadir_truth::sensors::earth_sensor::{EarthSensorConfig, EsGlitch, EsSystematic};
use nadir_truth::sensors::gyro::{GaussMarkovBias, GyroConfig, GyroRandomDrift, SensorConfigError};
use nadir_truth::sensors::horizon::HorizonConfig;
use nadir_truth::sensors::sps::SpsConfig;
use nadir_truth::sensors::sun_sensor::{mount_from_boresight, DssConfig, FovShape};
use nadir_truth::world::{World, WorldConfig};
use nadir_truth::Vec3;
use serde::Deserialize;
use std::path::Path;

/// The paper's scenario (Table 1 read as SPEC §2), embedded.
pub const PAPER_TOML: &str = include_str!("../../../scenarios/paper.toml");

/// Errors raised while reading, overriding, typing or validating a scenario.
///
/// The fields hold the full text; the message (`Display`) shows each through [`clip`], so a
/// long value in the input (a 10 000-character string, key or `--set` argument) cannot make
/// the message long: at most [`CLIP_FIELD_CHARS`] characters per field.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("cannot read scenario file `{}`: {}", clip(.path), clip(.message))]
    Io {
        /// File path.
        path: String,
        /// OS error text.
        message: String,
    },
    /// The text is not valid TOML.
    #[error("scenario `{}` is not valid TOML: {}", clip(.source_name), clip(.message))]
    Syntax {
        /// File name (or `--set`).
        source_name: String,
        /// Parser message with line and column.
        message: String,
    },
    /// A key is unknown or its value has the wrong type.
    #[error("scenario key `{}`: {}", clip(.key), clip(.message))]
    Type {
        /// Dotted key path.
        key: String,
        /// What was wrong.
        message: String,
    },
    /// A value is outside its allowed range.
    #[error(
        "scenario key `{}` = {} is out of range (allowed: {})",
        clip(.key),
        clip(.value),
        clip(.allowed)
    )]
    Range {
        /// Dotted key path.
        key: String,
        /// The rejected value as written.
        value: String,
        /// The allowed range in words.
        allowed: String,
    },
    /// A `--set` argument is malformed.
    #[error("--set `{}`: {}", clip(.arg), clip(.message))]
    Override {
        /// The argument as given.
        arg: String,
        /// What was wrong.
        message: String,
    },
}

/// Longest quoted value (between backticks or double quotes) or unquoted word (run without
/// whitespace) that [`clip`] shows, in characters.
pub const CLIP_QUOTED_CHARS: usize = 80;

/// Longest field of a [`ScenarioError`] message, in characters (see [`clip`]).
pub const CLIP_FIELD_CHARS: usize = 1000;

/// A field of an error message as shown: every quoted value (between backticks or double
/// quotes; an unclosed quote runs to the end) and every unquoted word longer than
/// [`CLIP_QUOTED_CHARS`] characters is cut there, with an ellipsis (`…`); then the whole is
/// cut at [`CLIP_FIELD_CHARS`] characters likewise; control characters are escaped (`\n`),
/// so a message is one line. Short text is unchanged. The one helper every
/// [`ScenarioError`] variant's message goes through.
pub fn clip(s: &str) -> std::borrow::Cow<'_, str> {
    let long_run = |s: &str| {
        let (mut quote, mut run) = (None, 0usize);
        for c in s.chars() {
            match quote {
                Some(q) if c == q => (quote, run) = (None, 0),
                None if c == '`' || c == '"' => (quote, run) = (Some(c), 0),
                None if c.is_whitespace() => run = 0,
                _ => run += 1,
            }
            if run > CLIP_QUOTED_CHARS {
                return true;
            }
        }
        false
    };
    if s.chars().count() <= CLIP_FIELD_CHARS && !long_run(s) && !s.chars().any(char::is_control) {
        return std::borrow::Cow::Borrowed(s);
    }
    let mut out = String::new();
    let (mut quote, mut run, mut n) = (None, 0usize, 0usize);
    for c in s.chars() {
        let keep = match quote {
            Some(q) if c == q => {
                (quote, run) = (None, 0);
                true
            }
            None if c == '`' || c == '"' => {
                (quote, run) = (Some(c), 0);
                true
            }
            None if c.is_whitespace() => {
                run = 0;
                true
            }
            _ => {
                run += 1;
                if run == CLIP_QUOTED_CHARS + 1 {
                    out.push('…');
                    n += 1;
                }
                run <= CLIP_QUOTED_CHARS
            }
        };
        if keep {
            if n + 1 >= CLIP_FIELD_CHARS {
                out.push('…');
                break;
            }
            if c.is_control() {
                out.extend(c.escape_default()); // one line: `\n`, not a line break
            } else {
                out.push(c);
            }
            n += 1;
        }
    }
    std::borrow::Cow::Owned(out)
}

impl ScenarioError {
    /// The dotted key path the error is about, when there is one.
    pub fn key(&self) -> Option<&str> {
        match self {
            ScenarioError::Type { key, .. } | ScenarioError::Range { key, .. } => Some(key),
            _ => None,
        }
    }
}

// ---------------------------------------------------------------------------
// Stage 1: the file as written.
// ---------------------------------------------------------------------------

/// The scenario file as written (datasheet units).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// Master seed.
    pub seed: u64,
    /// `[duration]`.
    pub duration: DurationFile,
    /// `[output]`.
    pub output: OutputFile,
    /// `[epoch]`.
    pub epoch: EpochFile,
    /// `[orbit]`.
    pub orbit: OrbitFile,
    /// `[spacecraft]`.
    pub spacecraft: SpacecraftFile,
    /// `[wheels]`.
    pub wheels: WheelsFile,
    /// `[disturbances]`.
    pub disturbances: DisturbancesFile,
    /// `[gyro]`.
    pub gyro: GyroFile,
    /// `[earth_sensor]`.
    pub earth_sensor: EarthSensorFile,
    /// `[sun_sensor]`.
    pub sun_sensor: SunSensorFile,
    /// `[sps]`.
    pub sps: SpsFile,
    /// `[uplink]`.
    pub uplink: UplinkFile,
    /// `[filter]`.
    pub filter: FilterFile,
    /// `[control]`.
    pub control: ControlFile,
}

/// `[duration]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DurationFile {
    /// Duration in nodal orbits.
    pub orbits: f64,
}

/// `[output]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputFile {
    /// Time-series row interval, s.
    pub interval_s: f64,
    /// Start of the steady-state metric window, s, or `"auto"`.
    pub steady_state_start_s: TimeKey,
}

/// A duration-dependent time key: seconds, or `"auto"` (resolved from the
/// run's duration by [`auto_times`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TimeKey {
    /// Resolve from the duration.
    Auto,
    /// This many seconds.
    Seconds(f64),
}

impl<'de> Deserialize<'de> for TimeKey {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<TimeKey, D::Error> {
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = TimeKey;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a number of seconds or \"auto\"")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<TimeKey, E> {
                Ok(TimeKey::Seconds(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<TimeKey, E> {
                Ok(TimeKey::Seconds(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<TimeKey, E> {
                Ok(TimeKey::Seconds(v as f64))
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<TimeKey, E> {
                if v == "auto" {
                    Ok(TimeKey::Auto)
                } else {
                    Err(E::invalid_value(serde::de::Unexpected::Str(v), &self))
                }
            }
        }
        d.deserialize_any(V)
    }
}

/// Which duration-dependent times were `"auto"`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct AutoTimes {
    /// `output.steady_state_start_s`.
    pub steady_state_start: bool,
    /// `control.filter_in_loop_after_s`.
    pub filter_in_loop_after: bool,
}

/// The paper's run: 15 nodal orbits of Table 1, s.
pub const PAPER_DURATION_S: f64 = 15.0 * 6080.929;
/// The paper's filter-in-the-loop time, s.
pub const PAPER_FILTER_IN_LOOP_S: f64 = 30_000.0;
/// The paper's steady-state window start, s.
pub const PAPER_STEADY_STATE_S: f64 = 40_000.0;

/// The `"auto"` times for a run of `duration_s`: the paper's 30 000 s
/// (filter in the loop) and 40 000 s (steady-state window start) for runs
/// as long as the paper's 15 orbits or longer, scaled down in proportion
/// for shorter runs, rounded to the second: 3 orbits give 6000 s and
/// 8000 s, one orbit 2000 s and 2667 s. Returns (filter in loop, window start).
pub fn auto_times(duration_s: f64) -> (f64, f64) {
    let frac = (duration_s / PAPER_DURATION_S).min(1.0);
    (
        (PAPER_FILTER_IN_LOOP_S * frac).round(),
        (PAPER_STEADY_STATE_S * frac).round(),
    )
}

/// `[epoch]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EpochFile {
    /// ISO 8601 UTC, e.g. `2002-01-01T03:50:00`.
    pub utc: String,
}

/// `[orbit]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OrbitFile {
    /// Semi-major axis, km.
    pub semi_major_axis_km: f64,
    /// Eccentricity.
    pub eccentricity: f64,
    /// Inclination, deg.
    pub inclination_deg: f64,
    /// Right ascension of the ascending node, deg.
    pub raan_deg: f64,
    /// Argument of perigee, deg.
    pub arg_perigee_deg: f64,
    /// Mean anomaly, deg.
    pub mean_anomaly_deg: f64,
    /// Nodal period, s.
    pub nodal_period_s: f64,
    /// Force model.
    pub force_model: ForceModelKind,
    /// Earth-shadow model.
    pub eclipse_model: EclipseModelKind,
}

/// Earth-shadow model.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EclipseModelKind {
    /// Umbra and penumbra cones.
    Conical,
    /// Cylinder of Earth radius.
    Cylindrical,
    /// Never eclipsed.
    None,
}

/// Orbit force model.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ForceModelKind {
    /// Point-mass Earth.
    TwoBody,
    /// Point mass + J2.
    J2,
}

/// `[spacecraft]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpacecraftFile {
    /// Principal inertia (roll x, pitch y, yaw z), kg m².
    pub inertia_kg_m2: [f64; 3],
    /// Initial roll, pitch, yaw w.r.t. the orbit frame, deg.
    pub initial_attitude_deg: [f64; 3],
    /// Initial body rate w.r.t. the orbit frame, deg/s.
    pub initial_rate_deg_s: [f64; 3],
    /// Gravity-gradient torque on.
    pub gravity_gradient: bool,
}

/// `[disturbances]`: optional disturbance torques (all off in the paper's scenario).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DisturbancesFile {
    /// Constant torque in body axes, N m.
    pub constant_body_torque_nm: [f64; 3],
    /// Residual magnetic dipole in body axes, A m².
    pub residual_dipole_body_am2: [f64; 3],
    /// Aerodynamic drag torque on the plates.
    pub aerodynamic: bool,
    /// Drag coefficient of every plate.
    pub drag_coefficient: f64,
    /// Solar-radiation-pressure torque on the plates.
    pub solar_pressure: bool,
    /// The surface model (`[[disturbances.plates]]`, SI already: the truth
    /// model's [`nadir_truth::disturbances::Plate`]), at most 16 plates.
    pub plates: Vec<nadir_truth::disturbances::Plate>,
}

/// `[wheels]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WheelsFile {
    /// Number of wheels: 3 (body axes) or 4 (pyramid).
    pub count: u32,
    /// Elevation of the pyramid spin axes above the body x–y plane, deg (4 wheels).
    pub pyramid_elevation_deg: f64,
    /// Momentum limit per wheel, N m s.
    pub h_max_nms: f64,
    /// Torque limit per wheel, N m.
    pub torque_max_nm: f64,
    /// Initial momentum per wheel, N m s.
    pub initial_h_nms: Vec<f64>,
}

/// Gyro random-drift model family.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum GyroModelKind {
    /// Fixed drift + white rate noise (the paper).
    White,
    /// ARW + rate random walk (+ optional Gauss–Markov bias).
    Farrenkopf,
}

/// `[gyro]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GyroFile {
    /// Sync interval, ms.
    pub period_ms: f64,
    /// Random-drift model.
    pub random_drift_model: GyroModelKind,
    /// Fixed drift (x, y, z), deg/h.
    pub fixed_drift_deg_h: [f64; 3],
    /// White rate noise 3σ per sample, deg/h.
    pub random_drift_deg_h_3sigma: f64,
    /// Angle random walk, deg/√h.
    pub arw_deg_sqrt_h: f64,
    /// Rate random walk, deg/h/√h.
    pub rrw_deg_h_sqrt_h: f64,
    /// Gauss–Markov bias stationary σ, deg/h (0 = none).
    pub bias_gm_sigma_deg_h: f64,
    /// Gauss–Markov correlation time, h.
    pub bias_gm_tau_h: f64,
    /// Angle per count, deg.
    pub quantization_deg: f64,
    /// Scale-factor error per channel, ppm.
    pub scale_factor_ppm: [f64; 3],
    /// Misalignments [kU1, kU2, kU3, kL1, kL2, kL3], µrad.
    pub misalignment_urad: [f64; 6],
    /// Saturation rate, deg/s.
    pub max_rate_deg_s: f64,
}

/// Earth-sensor model family.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EarthSensorModelKind {
    /// The paper's sinusoidal systematic errors + white noise.
    Parametric,
    /// The physical conical-scan sensor (systematic errors emerge from the horizon geometry).
    Conical,
}

/// CO₂ horizon model of the conical sensor.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum HorizonModelKind {
    /// SeaWiFS empirical flattening and seasonal shift on top of the height.
    Seawifs,
    /// WGS-84 raised by the height, no season.
    Wgs84,
    /// Sphere of radius R_E + height.
    Spherical,
}

/// `[earth_sensor.conical]`: used when `earth_sensor.model = "conical"`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConicalFile {
    /// Heads fitted (1: +y only, 2: ±y).
    pub n_heads: u8,
    /// Cone half-angle, deg.
    pub cone_half_angle_deg: f64,
    /// Crossing timing noise, 1σ phase per crossing, deg.
    pub crossing_noise_deg: f64,
    /// Phase quantum of the crossing counter, deg (0 = none).
    pub phase_quantum_deg: f64,
    /// Horizon model.
    pub horizon_model: HorizonModelKind,
    /// Horizon height above R_E, km.
    pub horizon_height_km: f64,
    /// Horizon "weather" 1σ, km (0 = off).
    pub weather_sigma_km: f64,
    /// Weather correlation time, s.
    pub weather_tau_s: f64,
    /// The ground predicts the systematic error and the flight software corrects it.
    pub ground_corrections: bool,
    /// Leave the 2ω0 harmonic out of the ground correction, so the filter's 2ω0 states
    /// estimate it (the paper's §2.5 split: 2ω0 estimated onboard, the rest ground-predicted).
    pub filter_estimates_2w0: bool,
}

/// `[earth_sensor.roll]` / `[earth_sensor.pitch]`: systematic error of one axis.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EsAxisFile {
    /// 2ω0 amplitude, deg.
    pub amp_2w0_deg: f64,
    /// 2ω0 phase, deg.
    pub phase_2w0_deg: f64,
    /// 1ω0 amplitude, deg.
    pub amp_1w0_deg: f64,
    /// 1ω0 phase, deg.
    pub phase_1w0_deg: f64,
    /// Constant bias, deg.
    pub bias_deg: f64,
}

/// One `[[earth_sensor.glitches]]` entry.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EsGlitchFile {
    /// Start, s.
    pub t_start_s: f64,
    /// End, s.
    pub t_end_s: f64,
    /// Offset [roll, pitch], deg.
    pub offset_deg: [f64; 2],
    /// Flag the samples invalid.
    #[serde(default)]
    pub invalidate: bool,
}

/// `[earth_sensor]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EarthSensorFile {
    /// Model family.
    pub model: EarthSensorModelKind,
    /// Output rate, Hz.
    pub rate_hz: f64,
    /// White noise 3σ per axis, deg.
    pub noise_deg_3sigma: f64,
    /// Lock range, deg.
    pub lock_range_deg: f64,
    /// Roll systematic error.
    pub roll: EsAxisFile,
    /// Pitch systematic error.
    pub pitch: EsAxisFile,
    /// Scheduled glitches.
    pub glitches: Vec<EsGlitchFile>,
    /// Conical-scan model parameters.
    pub conical: ConicalFile,
}

/// Sun-sensor FOV shape.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FovShapeKind {
    /// Square.
    Square,
    /// Circular.
    Circular,
}

/// `[sun_sensor]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SunSensorFile {
    /// Output rate, Hz.
    pub rate_hz: f64,
    /// Boresight azimuth in the body x–y plane (from +x towards +y), deg.
    pub boresight_azimuth_deg: f64,
    /// Boresight elevation above the x–y plane (towards −z), deg.
    pub boresight_elevation_deg: f64,
    /// FOV shape.
    pub fov_shape: FovShapeKind,
    /// FOV half-angle, deg.
    pub fov_half_angle_deg: f64,
    /// Noise 3σ per angle, deg.
    pub noise_deg_3sigma: f64,
    /// Quantisation step, deg (0 = none).
    pub lsb_deg: f64,
}

/// `[sps]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpsFile {
    /// Fix rate, Hz.
    pub rate_hz: f64,
    /// Position noise 1σ per component, m.
    pub position_noise_m: f64,
    /// Velocity noise 1σ per component, m/s.
    pub velocity_noise_m_s: f64,
    /// Delivery latency, ms.
    pub latency_ms: f64,
    /// Outage windows `[start_s, end_s]`.
    pub outages_s: Vec<[f64; 2]>,
}

/// `[uplink]`: ground-calibrated gyro corrections the flight software applies.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UplinkFile {
    /// Fixed drift to compensate (x, y, z), deg/h.
    pub gyro_drift_comp_deg_h: [f64; 3],
    /// Scale-factor correction per channel, ppm.
    pub gyro_scale_factor_ppm: [f64; 3],
}

/// `[filter]`: Kalman-filter tuning; a key left out keeps the flight
/// software's Table 1 default (measurement noises default to the sensor
/// sections' values).
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FilterFile {
    /// Earth-sensor noise the filter assumes, 3σ per axis, deg.
    pub es_noise_deg_3sigma: Option<f64>,
    /// Sun-sensor noise the filter assumes, 3σ per angle, deg.
    pub dss_noise_deg_3sigma: Option<f64>,
    /// NIS gate, earth sensor (χ², 2 dof).
    pub gate_es_nis: Option<f64>,
    /// NIS gate, sun sensor (χ², 2 dof).
    pub gate_dss_nis: Option<f64>,
    /// SPS ω0E pseudo-measurement noise 1σ, rad/s.
    pub sps_omega0e_noise_rad_s: Option<f64>,
    /// Process noise on attitude, rad²/s.
    pub q_att_rad2_s: Option<f64>,
    /// Process noise on drift, (rad/s)²/s.
    pub q_drift_rad2_s3: Option<f64>,
    /// Process noise driving dω0E/dt, (rad/s²)²/s.
    pub q_omega0e_rad2_s5: Option<f64>,
    /// Process noise driving the ES systematic-error rates, (rad/s)²/s.
    pub q_es_sys_rad2_s3: Option<f64>,
}

/// `[control]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControlFile {
    /// Filter in the loop after, s, or `"auto"`.
    pub filter_in_loop_after_s: TimeKey,
    /// Use the SPS-derived orbit-frame motion.
    pub orbit_rate_compensation: bool,
    /// Closed-loop natural frequency, rad/s (default: flight software's).
    pub natural_freq_rad_s: Option<f64>,
    /// Closed-loop damping ratio.
    pub damping: Option<f64>,
    /// Direct-sensor → filter handover blend, s.
    pub handover_blend_s: Option<f64>,
    /// Rate-feedback low-pass time constant, s.
    pub rate_filter_tau_s: Option<f64>,
}

// ---------------------------------------------------------------------------
// Stage 2: validated SI scenario.
// ---------------------------------------------------------------------------

/// Orbit, SI.
#[derive(Clone, Copy, Debug)]
pub struct OrbitSi {
    /// Semi-major axis, m.
    pub a_m: f64,
    /// Eccentricity.
    pub e: f64,
    /// Inclination, rad.
    pub i_rad: f64,
    /// RAAN, rad.
    pub raan_rad: f64,
    /// Argument of perigee, rad.
    pub argp_rad: f64,
    /// Mean anomaly, rad.
    pub mean_anomaly_rad: f64,
    /// Nodal period, s.
    pub nodal_period_s: f64,
    /// Force model.
    pub force_model: ForceModelKind,
}

impl OrbitSi {
    /// Nominal orbit rate ω0 = 2π / nodal period, rad/s.
    pub fn omega0_rad_s(&self) -> f64 {
        core::f64::consts::TAU / self.nodal_period_s
    }
}

/// Spacecraft, SI.
#[derive(Clone, Copy, Debug)]
pub struct SpacecraftSi {
    /// Principal inertia (x, y, z), kg m².
    pub inertia_kg_m2: [f64; 3],
    /// Initial roll, pitch, yaw, rad.
    pub initial_attitude_rad: [f64; 3],
    /// Initial body rate w.r.t. the orbit frame, rad/s.
    pub initial_rate_body_wrt_orbit_rad_s: [f64; 3],
    /// Gravity-gradient torque on.
    pub gravity_gradient: bool,
}

/// Wheels, SI.
#[derive(Clone, Copy, Debug)]
pub struct WheelsSi {
    /// Number of wheels (1..=4).
    pub count: usize,
    /// Momentum limit, N m s.
    pub h_max_nms: f64,
    /// Torque limit, N m.
    pub torque_max_nm: f64,
    /// Initial momenta, N m s (unused entries 0).
    pub initial_h_nms: [f64; 4],
}

/// Control, SI.
#[derive(Clone, Copy, Debug)]
pub struct ControlSi {
    /// Filter in the loop after, s.
    pub filter_in_loop_after_s: f64,
    /// Use the SPS-derived orbit-frame motion.
    pub orbit_rate_compensation: bool,
}

/// A validated scenario, SI units.
#[derive(Clone, Debug)]
pub struct Scenario {
    /// Where it came from (file path or `paper`).
    pub source_name: String,
    /// The effective scenario (after merging and overrides), as TOML text.
    pub effective_toml: String,
    /// Master seed.
    pub seed: u64,
    /// Simulated duration, ns.
    pub duration_ns: i64,
    /// Time-series interval, ns.
    pub output_interval_ns: i64,
    /// Steady-state window start, ns.
    pub steady_state_start_ns: i64,
    /// Whether the window start and the filter-in-loop time came from
    /// `"auto"` ([`auto_times`]) rather than a number.
    pub auto_times: AutoTimes,
    /// Epoch (UTC).
    pub epoch: hifitime::Epoch,
    /// Orbit.
    pub orbit: OrbitSi,
    /// Spacecraft.
    pub spacecraft: SpacecraftSi,
    /// Wheels.
    pub wheels: WheelsSi,
    /// Gyro (truth model).
    pub gyro: GyroConfig,
    /// Earth-sensor model in use.
    pub earth_sensor_model: EarthSensorModelKind,
    /// Earth sensor, parametric model (built and validated in every case; used when selected).
    pub earth_sensor: EarthSensorConfig,
    /// Earth sensor, conical-scan model (when selected).
    pub conical_earth_sensor: Option<ConicalEarthSensorConfig>,
    /// Sun sensor (truth model).
    pub sun_sensor: DssConfig,
    /// SPS receiver (truth model).
    pub sps: SpsConfig,
    /// Control.
    pub control: ControlSi,
    /// The flight software's parameters (Table 1 defaults with the scenario's
    /// overrides), validated.
    pub fsw: FswParams,
    /// The truth world's configuration, validated.
    pub world: WorldConfig,
}

fn range_err(key: &str, value: impl std::fmt::Display, allowed: &str) -> ScenarioError {
    ScenarioError::Range {
        key: key.to_string(),
        value: short_value(&value.to_string()),
        allowed: allowed.to_string(),
    }
}

/// A number as a user would write it: shortest round-trip decimal, in
/// scientific notation outside 1e-4 ≤ |v| < 1e15 (`1e308`, not 309
/// digits; `4e-10`; but `40000`).
pub fn short_number(v: f64) -> String {
    if v.is_finite() && v != 0.0 && !(1e-4..1e15).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// A value for a message: numbers short ([`short_number`]), text clipped.
fn short_value(text: &str) -> String {
    match text.parse::<f64>() {
        Ok(v) if v.is_finite() => short_number(v),
        _ => text.to_string(),
    }
}

/// `lo <= v <= hi` (and finite), else a range error.
fn check(key: &str, v: f64, lo: f64, hi: f64) -> Result<f64, ScenarioError> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(v)
    } else {
        Err(range_err(key, v, &format!("{lo} ..= {hi}")))
    }
}

/// `lo < v <= hi` (and finite), else a range error.
fn check_pos(key: &str, v: f64, lo: f64, hi: f64) -> Result<f64, ScenarioError> {
    if v.is_finite() && v > lo && v <= hi {
        Ok(v)
    } else {
        Err(range_err(key, v, &format!("> {lo} and <= {hi}")))
    }
}

fn check_arr<const N: usize>(
    key: &str,
    v: &[f64; N],
    lo: f64,
    hi: f64,
) -> Result<[f64; N], ScenarioError> {
    for (i, x) in v.iter().enumerate() {
        check(&format!("{key}[{i}]"), *x, lo, hi)?;
    }
    Ok(*v)
}

/// `[disturbances]` → the truth model's [`Disturbances`], every field checked
/// with its key path.
fn disturbances_from_file(d: &DisturbancesFile) -> Result<Disturbances, ScenarioError> {
    use nadir_truth::disturbances::{Plate, MAX_PLATES};
    let k = "disturbances";
    let mut out = Disturbances {
        constant_body_torque_nm: check_arr(
            &format!("{k}.constant_body_torque_nm"),
            &d.constant_body_torque_nm,
            -1.0,
            1.0,
        )?,
        residual_dipole_body_am2: check_arr(
            &format!("{k}.residual_dipole_body_am2"),
            &d.residual_dipole_body_am2,
            -1e3,
            1e3,
        )?,
        aerodynamic: d.aerodynamic,
        drag_coefficient: check_pos(
            &format!("{k}.drag_coefficient"),
            d.drag_coefficient,
            0.0,
            10.0,
        )?,
        solar_pressure: d.solar_pressure,
        ..Disturbances::default()
    };
    if d.plates.len() > MAX_PLATES {
        return Err(range_err(
            &format!("{k}.plates"),
            format!("{} plates", d.plates.len()),
            &format!("at most {MAX_PLATES} plates"),
        ));
    }
    for (i, p) in d.plates.iter().enumerate() {
        let key = |f: &str| format!("{k}.plates[{i}].{f}");
        let normal = check_arr(&key("normal_body"), &p.normal_body, -1.0, 1.0)?;
        let norm = normal.iter().map(|x| x * x).sum::<f64>().sqrt();
        if (norm - 1.0).abs() > 1e-6 {
            return Err(range_err(
                &key("normal_body"),
                format!("{normal:?} (norm {norm})"),
                "a unit vector (norm 1 ± 1e-6)",
            ));
        }
        let specular = check(&key("specular"), p.specular, 0.0, 1.0)?;
        let diffuse = check(&key("diffuse"), p.diffuse, 0.0, 1.0)?;
        if specular + diffuse > 1.0 {
            return Err(range_err(
                &key("diffuse"),
                diffuse,
                &format!(
                    "0 ..= {} (specular + diffuse <= 1; the rest is absorbed)",
                    1.0 - specular
                ),
            ));
        }
        out.plates[i] = Plate {
            area_m2: check(&key("area_m2"), p.area_m2, 0.0, 1000.0)?,
            normal_body: normal,
            centre_body_m: check_arr(&key("centre_body_m"), &p.centre_body_m, -100.0, 100.0)?,
            specular,
            diffuse,
        };
    }
    out.n_plates = d.plates.len();
    if (d.aerodynamic || d.solar_pressure) && d.plates.is_empty() {
        return Err(range_err(
            &format!("{k}.plates"),
            "0 plates",
            "at least one plate when disturbances.aerodynamic or disturbances.solar_pressure is on",
        ));
    }
    Ok(out)
}

/// The ground segment's prediction of the conical sensor's systematic error
/// (truth `ground_predict_corrections` over one nodal period of the
/// scenario's orbit, sampled every 30 s, Sun declination at the epoch),
/// processed by the flight algorithm with its corrections off.
fn ground_fit(
    world: &WorldConfig,
    cfg: &ConicalEarthSensorConfig,
    p: &nadir_fsw::earth_sensor::ConicalProcessingParams,
    period_s: f64,
) -> Result<[nadir_truth::sensors::conical::GroundHarmonicFit; 2], ScenarioError> {
    let w_err = |e: &dyn std::fmt::Display| ScenarioError::Range {
        key: "(truth world)".into(),
        value: String::new(),
        allowed: e.to_string(),
    };
    let mut w = World::new(world).map_err(|e| w_err(&e))?;
    let sin_dec = w.snapshot().sun_dir_eci.z;
    let n = (period_s / 30.0).ceil() as i64;
    let mut states = Vec::with_capacity(n as usize + 1);
    let cmd = nadir_interfaces::WheelCommand::default();
    for k in 0..=n {
        w.advance_to(k * 30_000_000_000, &cmd);
        let sn = w.snapshot();
        states.push((sn.r_eci_m, sn.v_eci_m_s));
    }
    let mut p_off = *p;
    p_off.apply_corrections = false;
    nadir_truth::sensors::conical::ground_predict_corrections(
        cfg,
        &states,
        sin_dec,
        |ch, r, v, s| {
            let nav = nadir_fsw::earth_sensor::EsNavContext {
                r_eci_m: *r,
                v_eci_m_s: *v,
                sin_sun_dec: s,
            };
            nadir_fsw::earth_sensor::chords_to_roll_pitch(ch, Some(&nav), &p_off)
        },
    )
    .map_err(sensor_err)
}

/// A sensor model's own validation error, as a scenario range error.
fn sensor_err(e: SensorConfigError) -> ScenarioError {
    range_err(e.field, e.value, e.allowed)
}

/// Julian date (UTC) of `epoch` split into a whole and a fractional part.
pub fn split_jd_utc(epoch: &hifitime::Epoch) -> (f64, f64) {
    let d = epoch.to_jde_utc_duration();
    let days = d.to_unit(hifitime::Unit::Day).floor();
    let frac = (d - hifitime::Unit::Day * days).to_unit(hifitime::Unit::Day);
    (days, frac)
}

/// TT − UTC at `epoch`, s (32.184 s + TAI − UTC).
pub fn tt_minus_utc_s(epoch: &hifitime::Epoch) -> f64 {
    32.184 + (epoch.to_tai_seconds() - epoch.to_utc_seconds())
}

fn s_to_ns(s: f64) -> i64 {
    (s * NS_PER_S as f64).round() as i64
}

fn deg3(v: [f64; 3]) -> [f64; 3] {
    v.map(|x| x * RAD_PER_DEG)
}

impl Scenario {
    /// Validate and convert a typed file to SI.
    pub fn from_file(
        f: &ScenarioFile,
        source_name: &str,
        effective_toml: String,
    ) -> Result<Scenario, ScenarioError> {
        // Orbit.
        let o = &f.orbit;
        let a_km = check(
            "orbit.semi_major_axis_km",
            o.semi_major_axis_km,
            6378.137 + 100.0,
            100_000.0,
        )?;
        let e = check("orbit.eccentricity", o.eccentricity, 0.0, 0.5)?;
        if a_km * (1.0 - e) < 6378.137 + 100.0 {
            return Err(range_err(
                "orbit.eccentricity",
                e,
                "perigee radius a(1 − e) at least 100 km above the equatorial radius",
            ));
        }
        let orbit = OrbitSi {
            a_m: a_km * 1e3,
            e,
            i_rad: check("orbit.inclination_deg", o.inclination_deg, 0.0, 180.0)? * RAD_PER_DEG,
            raan_rad: check("orbit.raan_deg", o.raan_deg, -360.0, 360.0)? * RAD_PER_DEG,
            argp_rad: check("orbit.arg_perigee_deg", o.arg_perigee_deg, -360.0, 360.0)?
                * RAD_PER_DEG,
            mean_anomaly_rad: check("orbit.mean_anomaly_deg", o.mean_anomaly_deg, -360.0, 360.0)?
                * RAD_PER_DEG,
            nodal_period_s: check_pos("orbit.nodal_period_s", o.nodal_period_s, 0.0, 1.0e6)?,
            force_model: o.force_model,
        };
        // Kepler period check: the nodal period must be close to it (within 5 %).
        let kepler_s = core::f64::consts::TAU
            * (orbit.a_m.powi(3) / nadir_geometry::consts::MU_EARTH_M3_S2).sqrt();
        if (orbit.nodal_period_s / kepler_s - 1.0).abs() > 0.05 {
            return Err(range_err(
                "orbit.nodal_period_s",
                o.nodal_period_s,
                &format!(
                    "within 5 % of the Kepler period from the semi-major axis ({kepler_s:.3} s)"
                ),
            ));
        }

        let orbits = check_pos("duration.orbits", f.duration.orbits, 0.0, 1000.0)?;
        let duration_s = orbits * orbit.nodal_period_s;
        let interval_s = check_pos(
            "output.interval_s",
            f.output.interval_s,
            0.0,
            duration_s.max(1.0),
        )?;
        let (auto_filter_s, auto_ss_s) = auto_times(duration_s);
        let ss_s = match f.output.steady_state_start_s {
            TimeKey::Auto => auto_ss_s,
            TimeKey::Seconds(v) => {
                let v = check("output.steady_state_start_s", v, 0.0, 1.0e9)?;
                if v >= duration_s {
                    return Err(range_err(
                        "output.steady_state_start_s",
                        v,
                        &format!(
                            "0 ..< the run's end, {} s (duration.orbits = {}); set it below \
                             that, or to \"auto\" ({auto_ss_s} s for this duration)",
                            short_number(duration_s),
                            short_number(orbits)
                        ),
                    ));
                }
                v
            }
        };

        let utc = f.epoch.utc.trim();
        let with_scale = if utc.ends_with("UTC") {
            utc.to_string()
        } else {
            format!("{utc} UTC")
        };
        let epoch =
            hifitime::Epoch::from_gregorian_str(&with_scale).map_err(|e| ScenarioError::Type {
                key: "epoch.utc".into(),
                message: format!(
                    "`{}` is not an ISO 8601 UTC date-time like 2002-01-01T03:50:00 ({e})",
                    f.epoch.utc
                ),
            })?;
        let year = epoch.year();
        if !(1980..=2100).contains(&year) {
            return Err(range_err(
                "epoch.utc",
                &f.epoch.utc,
                "years 1980 ..= 2100 (analytic ephemerides)",
            ));
        }

        let sc = &f.spacecraft;
        let inertia = check_arr("spacecraft.inertia_kg_m2", &sc.inertia_kg_m2, 1e-3, 1e7)?;
        for i in 0..3 {
            let (a, b, c) = (inertia[i], inertia[(i + 1) % 3], inertia[(i + 2) % 3]);
            if a > b + c {
                return Err(range_err(
                    &format!("spacecraft.inertia_kg_m2[{i}]"),
                    a,
                    "principal moments obeying the triangle inequality (each <= the sum of the others)",
                ));
            }
        }
        let spacecraft = SpacecraftSi {
            inertia_kg_m2: inertia,
            initial_attitude_rad: deg3(check_arr(
                "spacecraft.initial_attitude_deg",
                &sc.initial_attitude_deg,
                -30.0,
                30.0,
            )?),
            initial_rate_body_wrt_orbit_rad_s: deg3(check_arr(
                "spacecraft.initial_rate_deg_s",
                &sc.initial_rate_deg_s,
                -5.0,
                5.0,
            )?),
            gravity_gradient: sc.gravity_gradient,
        };

        let disturbances = disturbances_from_file(&f.disturbances)?;

        let w = &f.wheels;
        if !(3..=4).contains(&w.count) {
            return Err(range_err(
                "wheels.count",
                w.count,
                "3 (body axes) or 4 (pyramid)",
            ));
        }
        if w.initial_h_nms.len() != w.count as usize {
            return Err(range_err(
                "wheels.initial_h_nms",
                format!("{} values", w.initial_h_nms.len()),
                &format!("exactly wheels.count = {} values", w.count),
            ));
        }
        let h_max = check_pos("wheels.h_max_nms", w.h_max_nms, 0.0, 1000.0)?;
        let mut initial_h_nms = [0.0; 4];
        for (i, h) in w.initial_h_nms.iter().enumerate() {
            initial_h_nms[i] = check(&format!("wheels.initial_h_nms[{i}]"), *h, -h_max, h_max)?;
        }
        let wheels = WheelsSi {
            count: w.count as usize,
            h_max_nms: h_max,
            torque_max_nm: check_pos("wheels.torque_max_nm", w.torque_max_nm, 0.0, 100.0)?,
            initial_h_nms,
        };

        let deg_h = RAD_PER_DEG / S_PER_H;
        let g = &f.gyro;
        let gyro_period_s = check_pos("gyro.period_ms", g.period_ms, 0.0, 1000.0)? * 1e-3;
        if s_to_ns(gyro_period_s) < 1 {
            return Err(range_err(
                "gyro.period_ms",
                g.period_ms,
                "1e-6 ..= 1000 (1 ns is the simulation's time resolution)",
            ));
        }
        if s_to_ns(interval_s) < s_to_ns(gyro_period_s) {
            return Err(range_err(
                "output.interval_s",
                interval_s,
                &format!(
                    "at least the flight-software cycle, gyro.period_ms = {} ms (rows are \
                     logged from the cycle's telemetry)",
                    short_number(g.period_ms)
                ),
            ));
        }
        check_arr(
            "gyro.fixed_drift_deg_h",
            &g.fixed_drift_deg_h,
            -3600.0,
            3600.0,
        )?;
        check_arr("gyro.scale_factor_ppm", &g.scale_factor_ppm, -1.0e5, 1.0e5)?;
        check_arr(
            "gyro.misalignment_urad",
            &g.misalignment_urad,
            -1.0e5,
            1.0e5,
        )?;
        let random_drift = match g.random_drift_model {
            GyroModelKind::White => GyroRandomDrift::White {
                sigma_rad_s: check(
                    "gyro.random_drift_deg_h_3sigma",
                    g.random_drift_deg_h_3sigma,
                    0.0,
                    3600.0,
                )? / 3.0
                    * deg_h,
            },
            GyroModelKind::Farrenkopf => {
                let gm_sigma = check(
                    "gyro.bias_gm_sigma_deg_h",
                    g.bias_gm_sigma_deg_h,
                    0.0,
                    3600.0,
                )?;
                let gm_tau_h = check_pos("gyro.bias_gm_tau_h", g.bias_gm_tau_h, 0.0, 1.0e5)?;
                GyroRandomDrift::Farrenkopf {
                    arw_rad_sqrt_s: check("gyro.arw_deg_sqrt_h", g.arw_deg_sqrt_h, 0.0, 10.0)?
                        * RAD_PER_DEG
                        / 60.0,
                    rrw_rad_s_sqrt_s: check(
                        "gyro.rrw_deg_h_sqrt_h",
                        g.rrw_deg_h_sqrt_h,
                        0.0,
                        100.0,
                    )? * RAD_PER_DEG
                        / (S_PER_H * 60.0),
                    gauss_markov: (gm_sigma > 0.0).then_some(GaussMarkovBias {
                        sigma_rad_s: gm_sigma * deg_h,
                        tau_s: gm_tau_h * S_PER_H,
                    }),
                }
            }
        };
        let gyro = GyroConfig {
            period_ns: s_to_ns(gyro_period_s),
            quantization_rad: check_pos("gyro.quantization_deg", g.quantization_deg, 0.0, 1.0)?
                * RAD_PER_DEG,
            scale_factor: g.scale_factor_ppm.map(|x| x * 1e-6),
            misalignment_rad: g.misalignment_urad.map(|x| x * 1e-6),
            fixed_drift_rad_s: g.fixed_drift_deg_h.map(|x| x * deg_h),
            max_rate_rad_s: check_pos("gyro.max_rate_deg_s", g.max_rate_deg_s, 0.0, 1000.0)?
                * RAD_PER_DEG,
            random_drift,
        };
        gyro.validate().map_err(sensor_err)?;

        let es = &f.earth_sensor;
        let es_rate = check("earth_sensor.rate_hz", es.rate_hz, 0.01, 1000.0)?;
        let es_noise = check(
            "earth_sensor.noise_deg_3sigma",
            es.noise_deg_3sigma,
            0.0,
            5.0,
        )? / 3.0
            * RAD_PER_DEG;
        let axis = |name: &str, a: &EsAxisFile| -> Result<EsSystematic, ScenarioError> {
            Ok(EsSystematic {
                amp_2w0_rad: check(
                    &format!("earth_sensor.{name}.amp_2w0_deg"),
                    a.amp_2w0_deg,
                    0.0,
                    10.0,
                )? * RAD_PER_DEG,
                phase_2w0_rad: check(
                    &format!("earth_sensor.{name}.phase_2w0_deg"),
                    a.phase_2w0_deg,
                    -360.0,
                    360.0,
                )? * RAD_PER_DEG,
                amp_1w0_rad: check(
                    &format!("earth_sensor.{name}.amp_1w0_deg"),
                    a.amp_1w0_deg,
                    0.0,
                    10.0,
                )? * RAD_PER_DEG,
                phase_1w0_rad: check(
                    &format!("earth_sensor.{name}.phase_1w0_deg"),
                    a.phase_1w0_deg,
                    -360.0,
                    360.0,
                )? * RAD_PER_DEG,
                bias_rad: check(
                    &format!("earth_sensor.{name}.bias_deg"),
                    a.bias_deg,
                    -10.0,
                    10.0,
                )? * RAD_PER_DEG,
            })
        };
        let mut glitches = Vec::with_capacity(es.glitches.len());
        for (i, gl) in es.glitches.iter().enumerate() {
            let k = format!("earth_sensor.glitches[{i}]");
            check(&format!("{k}.t_start_s"), gl.t_start_s, 0.0, duration_s)?;
            if !(gl.t_end_s.is_finite() && gl.t_end_s > gl.t_start_s) {
                return Err(range_err(
                    &format!("{k}.t_end_s"),
                    gl.t_end_s,
                    "> t_start_s",
                ));
            }
            check_arr(&format!("{k}.offset_deg"), &gl.offset_deg, -57.0, 57.0)?;
            glitches.push(EsGlitch {
                t_start_s: gl.t_start_s,
                t_end_s: gl.t_end_s,
                offset_rad: gl.offset_deg.map(|x| x * RAD_PER_DEG),
                invalidate: gl.invalidate,
            });
        }
        let earth_sensor = EarthSensorConfig {
            period_ns: s_to_ns(1.0 / es_rate),
            noise_sigma_rad: [es_noise; 2],
            systematic: [axis("roll", &es.roll)?, axis("pitch", &es.pitch)?],
            orbit_period_s: orbit.nodal_period_s,
            lock_range_rad: check_pos("earth_sensor.lock_range_deg", es.lock_range_deg, 0.0, 90.0)?
                * RAD_PER_DEG,
            glitches,
        };
        earth_sensor.validate().map_err(sensor_err)?;

        let ss = &f.sun_sensor;
        let ss_rate = check("sun_sensor.rate_hz", ss.rate_hz, 0.01, 1000.0)?;
        let az = check(
            "sun_sensor.boresight_azimuth_deg",
            ss.boresight_azimuth_deg,
            -360.0,
            360.0,
        )?;
        let el = check(
            "sun_sensor.boresight_elevation_deg",
            ss.boresight_elevation_deg,
            -89.0,
            89.0,
        )?;
        let sun_sensor = DssConfig {
            period_ns: s_to_ns(1.0 / ss_rate),
            q_sensor_from_body: mount_from_boresight(az * RAD_PER_DEG, el * RAD_PER_DEG),
            fov_shape: match ss.fov_shape {
                FovShapeKind::Square => FovShape::Square,
                FovShapeKind::Circular => FovShape::Circular,
            },
            fov_half_angle_rad: check_pos(
                "sun_sensor.fov_half_angle_deg",
                ss.fov_half_angle_deg,
                0.0,
                88.9,
            )? * RAD_PER_DEG,
            noise_sigma_rad: check("sun_sensor.noise_deg_3sigma", ss.noise_deg_3sigma, 0.0, 5.0)?
                / 3.0
                * RAD_PER_DEG,
            lsb_rad: check("sun_sensor.lsb_deg", ss.lsb_deg, 0.0, 1.0)? * RAD_PER_DEG,
        };
        sun_sensor.validate().map_err(sensor_err)?;

        let sp = &f.sps;
        let sps_rate = check("sps.rate_hz", sp.rate_hz, 0.01, 1000.0)?;
        for (i, [a, b]) in sp.outages_s.iter().enumerate() {
            let key = format!("sps.outages_s[{i}]");
            check(&format!("{key}[0]"), *a, 0.0, duration_s)?;
            if !(b.is_finite() && *b > *a) {
                return Err(range_err(
                    &format!("{key}[1]"),
                    b,
                    &format!("> the window start {a}"),
                ));
            }
        }
        let sps = SpsConfig {
            period_ns: s_to_ns(1.0 / sps_rate),
            position_noise_m: check("sps.position_noise_m", sp.position_noise_m, 0.0, 1.0e5)?,
            velocity_noise_m_s: check("sps.velocity_noise_m_s", sp.velocity_noise_m_s, 0.0, 1.0e3)?,
            latency_ns: s_to_ns(check("sps.latency_ms", sp.latency_ms, 0.0, 60_000.0)? * 1e-3),
            outages_s: sp.outages_s.clone(),
        };
        sps.validate().map_err(sensor_err)?;
        if sps.latency_ns >= 60 * sps.period_ns {
            return Err(range_err(
                "sps.latency_ms",
                sp.latency_ms,
                &format!(
                    "< 60 fix periods ({} ms; the runner's delivery queue)",
                    60.0e3 / sps_rate
                ),
            ));
        }

        let c = &f.control;
        let control = ControlSi {
            filter_in_loop_after_s: match c.filter_in_loop_after_s {
                TimeKey::Auto => auto_filter_s,
                TimeKey::Seconds(v) => check("control.filter_in_loop_after_s", v, 0.0, 1.0e9)?,
            },
            orbit_rate_compensation: c.orbit_rate_compensation,
        };

        // Flight-software parameters: Table 1 defaults, then what the
        // scenario says the ground knows (orbit period, sensors, inertia,
        // wheels, uplinked calibration), then [filter]/[control] overrides.
        let mut fsw = FswParams::table1(split_jd_utc(&epoch));
        let omega0 = orbit.omega0_rad_s();
        fsw.orbit.omega0_rad_s = omega0;
        fsw.filter.omega0_rad_s = omega0;
        fsw.tt_minus_utc_s = tt_minus_utc_s(&epoch);
        fsw.gyro.count_rad = gyro.quantization_rad;
        fsw.gyro.interval_s = gyro_period_s;
        let up = &f.uplink;
        fsw.gyro.drift_comp_rad_s = check_arr(
            "uplink.gyro_drift_comp_deg_h",
            &up.gyro_drift_comp_deg_h,
            -3600.0,
            3600.0,
        )?
        .map(|x| x * deg_h);
        fsw.gyro.scale_factor = check_arr(
            "uplink.gyro_scale_factor_ppm",
            &up.gyro_scale_factor_ppm,
            -1.0e5,
            1.0e5,
        )?
        .map(|x| x * 1e-6);
        fsw.sun_sensor.q_sensor_from_body_wxyz =
            nadir_geometry::quat_wxyz(&sun_sensor.q_sensor_from_body);
        fsw.control.filter_in_loop_after_s = control.filter_in_loop_after_s;
        fsw.control.orbit_rate_compensation = control.orbit_rate_compensation;
        fsw.control.inertia_kg_m2 = spacecraft.inertia_kg_m2;
        fsw.control.n_wheels = wheels.count;
        fsw.control.wheel_torque_max_nm = wheels.torque_max_nm;
        fsw.control.wheel_h_max_nms = wheels.h_max_nms;
        if let Some(v) = c.natural_freq_rad_s {
            fsw.control.natural_freq_rad_s = check_pos("control.natural_freq_rad_s", v, 0.0, 4.99)?;
        }
        if let Some(v) = c.damping {
            fsw.control.damping = check_pos("control.damping", v, 0.0, 5.0)?;
        }
        if let Some(v) = c.handover_blend_s {
            fsw.control.handover_blend_s = check("control.handover_blend_s", v, 0.0, 1.0e6)?;
        }
        if let Some(v) = c.rate_filter_tau_s {
            fsw.control.rate_filter_tau_s = check("control.rate_filter_tau_s", v, 0.0, 1.0e3)?;
        }
        let fl = &f.filter;
        fsw.filter.es_noise_rad = match fl.es_noise_deg_3sigma {
            Some(v) => check_pos("filter.es_noise_deg_3sigma", v, 0.0, 10.0)? / 3.0 * RAD_PER_DEG,
            None => es_noise.max(1e-6 * RAD_PER_DEG),
        };
        fsw.filter.dss_noise_rad = match fl.dss_noise_deg_3sigma {
            Some(v) => check_pos("filter.dss_noise_deg_3sigma", v, 0.0, 10.0)? / 3.0 * RAD_PER_DEG,
            None => {
                let q = sun_sensor.lsb_rad;
                (sun_sensor.noise_sigma_rad.powi(2) + q * q / 12.0)
                    .sqrt()
                    .max(1e-6 * RAD_PER_DEG)
            }
        };
        if let Some(v) = fl.gate_es_nis {
            fsw.filter.gate_es_nis = check_pos("filter.gate_es_nis", v, 0.0, 1.0e6)?;
        }
        if let Some(v) = fl.gate_dss_nis {
            fsw.filter.gate_dss_nis = check_pos("filter.gate_dss_nis", v, 0.0, 1.0e6)?;
        }
        if let Some(v) = fl.sps_omega0e_noise_rad_s {
            fsw.filter.sps_omega0e_noise_rad_s =
                check_pos("filter.sps_omega0e_noise_rad_s", v, 0.0, 1.0)?;
        }
        if let Some(v) = fl.q_att_rad2_s {
            fsw.filter.noise.att_rad2_s = check("filter.q_att_rad2_s", v, 0.0, 1.0)?;
        }
        if let Some(v) = fl.q_drift_rad2_s3 {
            fsw.filter.noise.drift_rad2_s3 = check("filter.q_drift_rad2_s3", v, 0.0, 1.0)?;
        }
        if let Some(v) = fl.q_omega0e_rad2_s5 {
            fsw.filter.noise.omega0e = check("filter.q_omega0e_rad2_s5", v, 0.0, 1.0)?;
        }
        if let Some(v) = fl.q_es_sys_rad2_s3 {
            fsw.filter.noise.es_sys = check("filter.q_es_sys_rad2_s3", v, 0.0, 1.0)?;
        }
        // The truth world.
        let layout = if wheels.count == 4 {
            let e = check_pos(
                "wheels.pyramid_elevation_deg",
                w.pyramid_elevation_deg,
                0.0,
                89.9,
            )?;
            WheelLayout::Pyramid4 {
                elevation_rad: e * RAD_PER_DEG,
            }
        } else {
            WheelLayout::ThreeOrthogonal
        };
        let wheel_cfg = WheelConfig {
            layout,
            h_max_nms: wheels.h_max_nms,
            tau_max_nm: wheels.torque_max_nm,
        };
        let axes = wheel_cfg.axes();
        for (k, a) in axes.iter().enumerate() {
            fsw.control.wheel_axes_body[k] = [a.x, a.y, a.z];
        }
        let world = WorldConfig {
            epoch,
            elements: Elements {
                a_m: orbit.a_m,
                e: orbit.e,
                i_rad: orbit.i_rad,
                raan_rad: orbit.raan_rad,
                argp_rad: orbit.argp_rad,
                mean_anomaly_rad: orbit.mean_anomaly_rad,
            },
            force_model: match orbit.force_model {
                ForceModelKind::TwoBody => ForceModel::TwoBody,
                ForceModelKind::J2 => ForceModel::J2,
            },
            spacecraft: SpacecraftConfig {
                inertia: Inertia {
                    xx: spacecraft.inertia_kg_m2[0],
                    yy: spacecraft.inertia_kg_m2[1],
                    zz: spacecraft.inertia_kg_m2[2],
                    xy: 0.0,
                    xz: 0.0,
                    yz: 0.0,
                },
                wheels: wheel_cfg,
                gravity_gradient: spacecraft.gravity_gradient,
                disturbances,
            },
            initial_attitude_rad: Vec3::from(spacecraft.initial_attitude_rad),
            initial_rate_body_wrt_orbit_rad_s: Vec3::from(
                spacecraft.initial_rate_body_wrt_orbit_rad_s,
            ),
            initial_wheel_h_nms: wheels.initial_h_nms,
            eclipse_model: match o.eclipse_model {
                EclipseModelKind::Conical => ShadowModel::Conical,
                EclipseModelKind::Cylindrical => ShadowModel::Cylindrical,
                EclipseModelKind::None => ShadowModel::None,
            },
        };
        World::new(&world).map_err(|e| ScenarioError::Range {
            key: "(truth world)".into(),
            value: String::new(),
            allowed: e.to_string(),
        })?;

        // Conical-scan earth sensor: truth model and the flight processing that matches it.
        let conical_earth_sensor = if es.model == EarthSensorModelKind::Conical {
            let c = &es.conical;
            if !(1..=2).contains(&c.n_heads) {
                return Err(range_err(
                    "earth_sensor.conical.n_heads",
                    c.n_heads,
                    "1 or 2",
                ));
            }
            let h_m = check_pos(
                "earth_sensor.conical.horizon_height_km",
                c.horizon_height_km,
                0.0,
                200.0,
            )? * 1e3;
            let base = if c.n_heads == 1 {
                ConicalEarthSensorConfig::default_one_head()
            } else {
                ConicalEarthSensorConfig::default_two_head()
            };
            let cfg = ConicalEarthSensorConfig {
                period_ns: s_to_ns(1.0 / es_rate),
                cone_half_angle_rad: check(
                    "earth_sensor.conical.cone_half_angle_deg",
                    c.cone_half_angle_deg,
                    5.0,
                    85.0,
                )? * RAD_PER_DEG,
                crossing_noise_rad: check(
                    "earth_sensor.conical.crossing_noise_deg",
                    c.crossing_noise_deg,
                    0.0,
                    5.0,
                )? * RAD_PER_DEG,
                phase_quantum_rad: check(
                    "earth_sensor.conical.phase_quantum_deg",
                    c.phase_quantum_deg,
                    0.0,
                    1.0,
                )? * RAD_PER_DEG,
                horizon: match c.horizon_model {
                    HorizonModelKind::Seawifs => HorizonConfig::seawifs(h_m),
                    HorizonModelKind::Wgs84 => HorizonConfig::wgs84_raised(h_m),
                    HorizonModelKind::Spherical => HorizonConfig::spherical(h_m),
                },
                horizon_weather_sigma_m: check(
                    "earth_sensor.conical.weather_sigma_km",
                    c.weather_sigma_km,
                    0.0,
                    50.0,
                )? * 1e3,
                horizon_weather_tau_s: check_pos(
                    "earth_sensor.conical.weather_tau_s",
                    c.weather_tau_s,
                    0.0,
                    1.0e7,
                )?,
                ..base
            };
            cfg.validate().map_err(sensor_err)?;
            let mut p = fsw.earth_sensor;
            p.cone_half_angle_rad = cfg.cone_half_angle_rad;
            p.n_heads = cfg.n_heads;
            for (ph, th) in p.heads.iter_mut().zip(cfg.heads.iter()) {
                ph.q_head_from_body = th.q_head_from_body;
                ph.reference_phase_rad = th.reference_phase_rad;
            }
            p.nominal_horizon_height_m = h_m;
            p.nominal_orbit_radius_m = orbit.a_m;
            p.apply_corrections = false;
            if c.ground_corrections {
                let fits = ground_fit(&world, &cfg, &p, orbit.nodal_period_s)?;
                for (corr, fit) in p.corrections.iter_mut().zip(fits.iter()) {
                    corr.cos = fit.cos;
                    corr.sin = fit.sin;
                    corr.cos_per_sin_dec = fit.cos_per_sin_dec;
                    corr.sin_per_sin_dec = fit.sin_per_sin_dec;
                    if c.filter_estimates_2w0 {
                        *corr = corr.without_harmonic(2);
                    }
                }
                p.apply_corrections = true;
            }
            fsw.earth_sensor = p;
            Some(cfg)
        } else {
            None
        };

        nadir_fsw::FlightSoftware::new(fsw).map_err(|e| ScenarioError::Range {
            key: format!("(flight software) {}", e.field),
            value: e.value.to_string(),
            allowed: e.allowed.to_string(),
        })?;

        Ok(Scenario {
            source_name: source_name.to_string(),
            effective_toml,
            seed: f.seed,
            duration_ns: s_to_ns(duration_s),
            output_interval_ns: s_to_ns(interval_s),
            steady_state_start_ns: s_to_ns(ss_s),
            auto_times: AutoTimes {
                steady_state_start: f.output.steady_state_start_s == TimeKey::Auto,
                filter_in_loop_after: f.control.filter_in_loop_after_s == TimeKey::Auto,
            },
            epoch,
            orbit,
            spacecraft,
            wheels,
            gyro,
            earth_sensor_model: es.model,
            earth_sensor,
            conical_earth_sensor,
            sun_sensor,
            sps,
            control,
            fsw,
            world,
        })
    }

    /// Duration, s.
    pub fn duration_s(&self) -> f64 {
        self.duration_ns as f64 / NS_PER_S as f64
    }
}

// ---------------------------------------------------------------------------
// Parsing, merging, overrides.
// ---------------------------------------------------------------------------

/// Parse TOML text into a table; a syntax error names the source and the
/// line/column.
pub fn parse_toml(text: &str, source_name: &str) -> Result<toml::Table, ScenarioError> {
    text.parse::<toml::Table>()
        .map_err(|e| ScenarioError::Syntax {
            source_name: source_name.to_string(),
            message: e.to_string().trim_end().replace('\n', " | "),
        })
}

/// Deep-merge `over` into `base` (tables merge key by key; any other value replaces).
pub fn merge(base: &mut toml::Table, over: toml::Table) {
    for (k, v) in over {
        match (base.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
}

/// Apply one `--set KEY=VALUE` override. `KEY` is a dotted path; `VALUE` is
/// parsed as a TOML value, falling back to a plain string.
pub fn apply_override(root: &mut toml::Table, arg: &str) -> Result<(), ScenarioError> {
    let oerr = |m: &str| ScenarioError::Override {
        arg: arg.to_string(),
        message: m.to_string(),
    };
    if arg.contains(['\n', '\r']) {
        return Err(oerr(
            "the value contains a line break; give one KEY=VALUE per --set",
        ));
    }
    let (key, raw) = arg
        .split_once('=')
        .ok_or_else(|| oerr("expected KEY=VALUE, e.g. gyro.period_ms=32.768"))?;
    let key = key.trim();
    if key.is_empty() || key.split('.').any(|p| p.trim().is_empty()) {
        return Err(oerr(
            "the key must be a dotted path like control.orbit_rate_compensation",
        ));
    }
    let raw = raw.trim();
    let value = match format!("v = {raw}").parse::<toml::Table>() {
        Ok(mut t) if t.len() == 1 => t
            .remove("v")
            .unwrap_or_else(|| toml::Value::String(raw.to_string())),
        Ok(_) => return Err(oerr("the value must be a single TOML value")),
        Err(_) if looks_like_integer(raw) => {
            return Err(ScenarioError::Range {
                key: key.to_string(),
                value: raw.to_string(),
                allowed: "an integer in -9223372036854775808 ..= 9223372036854775807 \
                          (TOML integers are 64-bit)"
                    .into(),
            })
        }
        Err(_) => toml::Value::String(raw.to_string()),
    };
    let parts: Vec<&str> = key.split('.').map(str::trim).collect();
    let mut table = root;
    for (depth, p) in parts[..parts.len() - 1].iter().enumerate() {
        let entry = table
            .entry(p.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        table = match entry {
            toml::Value::Table(t) => t,
            _ => {
                return Err(oerr(&format!(
                    "`{}` is a value, not a table",
                    parts[..=depth].join(".")
                )));
            }
        };
    }
    table.insert(parts[parts.len() - 1].to_string(), value);
    Ok(())
}

/// Digits with an optional sign (and `_` separators), as TOML writes integers.
fn looks_like_integer(raw: &str) -> bool {
    let digits = raw.strip_prefix(['+', '-']).unwrap_or(raw);
    !digits.is_empty()
        && digits.chars().all(|c| c.is_ascii_digit() || c == '_')
        && digits.chars().next().is_some_and(|c| c.is_ascii_digit())
}

/// Error unless every `--set` key is given once.
fn check_override_keys(overrides: &[String]) -> Result<(), ScenarioError> {
    let mut seen: std::collections::BTreeMap<String, &str> = Default::default();
    for o in overrides {
        let Some((key, _)) = o.split_once('=') else {
            continue; // apply_override names the malformed one
        };
        let key: Vec<&str> = key.split('.').map(str::trim).collect();
        let key = key.join(".");
        if let Some(first) = seen.insert(key.clone(), o) {
            return Err(ScenarioError::Override {
                arg: o.to_string(),
                message: format!(
                    "the key `{}` is already set by --set `{}`; give each key once",
                    key, first
                ),
            });
        }
    }
    Ok(())
}

/// Type a merged table into a [`ScenarioFile`]; errors carry the key path.
pub fn type_table(table: toml::Table) -> Result<ScenarioFile, ScenarioError> {
    let value = toml::Value::Table(table);
    serde_path_to_error::deserialize::<_, ScenarioFile>(value).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner().to_string();
        let inner = inner.trim_end().replace('\n', " | ");
        let key = if path == "." { String::new() } else { path };
        ScenarioError::Type {
            key,
            message: inner,
        }
    })
}

/// Build a scenario from an optional user TOML text (merged over the paper's
/// defaults) and `--set` overrides.
pub fn build(
    user_text: Option<(&str, &str)>,
    overrides: &[String],
) -> Result<Scenario, ScenarioError> {
    let mut root = parse_toml(PAPER_TOML, "built-in paper.toml")?;
    let source_name = match user_text {
        Some((text, name)) => {
            let user = parse_toml(text, name)?;
            merge(&mut root, user);
            name.to_string()
        }
        None => "paper (built-in scenarios/paper.toml)".to_string(),
    };
    check_override_keys(overrides)?;
    for o in overrides {
        apply_override(&mut root, o)?;
    }
    let effective = toml::to_string(&root).unwrap_or_default();
    let file = type_table(root)?;
    Scenario::from_file(&file, &source_name, effective)
}

/// Largest scenario file read, bytes (the paper's is 12 kB).
pub const MAX_SCENARIO_BYTES: u64 = 10 * 1024 * 1024;

/// Read a scenario file of at most [`MAX_SCENARIO_BYTES`], refusing a
/// larger one (or an endless stream such as `/dev/zero`) before parsing.
fn read_limited(p: &Path) -> Result<String, ScenarioError> {
    use std::io::Read;
    let io = |message: String| ScenarioError::Io {
        path: p.display().to_string(),
        message,
    };
    let file = std::fs::File::open(p).map_err(|e| io(e.to_string()))?;
    let mut bytes = Vec::new();
    file.take(MAX_SCENARIO_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| io(e.to_string()))?;
    if bytes.len() as u64 > MAX_SCENARIO_BYTES {
        return Err(io(format!(
            "larger than {} MB, the limit for a scenario file (refused before parsing)",
            MAX_SCENARIO_BYTES >> 20
        )));
    }
    String::from_utf8(bytes).map_err(|e| {
        io(format!(
            "not UTF-8 text (invalid byte at offset {})",
            e.utf8_error().valid_up_to()
        ))
    })
}

/// Read a scenario file (or the built-in paper scenario when `path` is `None`)
/// and apply overrides.
pub fn load(path: Option<&Path>, overrides: &[String]) -> Result<Scenario, ScenarioError> {
    match path {
        None => build(None, overrides),
        Some(p) => {
            let text = read_limited(p)?;
            build(Some((&text, &p.display().to_string())), overrides)
        }
    }
}
