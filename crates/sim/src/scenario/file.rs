//! The scenario file as written: one serde type per TOML table, in
//! datasheet units with the unit in every key, `deny_unknown_fields` on
//! every table, so an unknown key or a wrong type names its dotted path.
//! Values are checked and converted to SI by the section functions of the
//! parent module, not here.

use serde::Deserialize;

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
    /// `[knowledge]`.
    pub knowledge: KnowledgeFile,
    /// `[filter]`.
    pub filter: FilterFile,
    /// `[control]`.
    pub control: ControlFile,
    /// `[fdir]`: the flight software's fault detection, isolation and recovery (optional).
    #[serde(default)]
    pub fdir: FdirFile,
    /// `[fault_injection]`: ground test commands sent to the flight software's fault-injection
    /// port during the run (optional).
    #[serde(default)]
    pub fault_injection: FaultInjectionFile,
    /// `[budget]`.
    pub budget: BudgetFile,
    /// `[faults]` (optional; absent: no fault injected).
    #[serde(default)]
    pub faults: FaultsFile,
}

/// `[faults]`: truth-side hardware faults, each optional (docs/model.md#faults).
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultsFile {
    /// `[faults.es_head_failed]`.
    pub es_head_failed: Option<EsHeadFailedFile>,
    /// `[faults.dss_absent]`.
    pub dss_absent: Option<DssAbsentFile>,
    /// `[faults.wheel_failed]`.
    pub wheel_failed: Option<WheelFailedFile>,
    /// `[faults.gyro_channel_failed]`.
    pub gyro_channel_failed: Option<GyroChannelFailedFile>,
}

/// How a gyro channel fails.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum GyroChannelFailureKind {
    /// Zero counts from `t_s`.
    Dead,
    /// Its last count increment before `t_s`, repeated.
    Stuck,
    /// `spike_deg` extra (alternating in sign) once every `spike_period_s`.
    Spiking,
}

/// `[faults.gyro_channel_failed]`: one channel of the six-channel gyro failed from `t_s`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GyroChannelFailedFile {
    /// Channel, 0 ..= 5.
    pub channel: u32,
    /// Failure time, s from the scenario start.
    pub t_s: f64,
    /// `"dead"`, `"stuck"` or `"spiking"`.
    pub mode: GyroChannelFailureKind,
    /// Spiking: the spike, deg (default 0.01).
    pub spike_deg: Option<f64>,
    /// Spiking: one spike every this long, s (default 1).
    pub spike_period_s: Option<f64>,
}

/// How an earth-sensor head fails.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EsHeadFailureKind {
    /// Invalid from `t_s`.
    Dead,
    /// Repeats its last chord before `t_s` (with its validity).
    Stuck,
}

/// `[faults.es_head_failed]`: one conical-sensor head failed from `t_s`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EsHeadFailedFile {
    /// Head index (0 or 1, below `earth_sensor.conical.n_heads`).
    pub head: u32,
    /// Failure time, s from the scenario start.
    pub t_s: f64,
    /// `"dead"` or `"stuck"`.
    pub mode: EsHeadFailureKind,
}

/// `[faults.dss_absent]`: the sun sensor off the bus over [t_s, t_s + duration_s).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DssAbsentFile {
    /// Start, s from the scenario start.
    pub t_s: f64,
    /// Duration, s.
    pub duration_s: f64,
}

/// How a wheel fails.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum WheelFailureKind {
    /// No motor torque (the momentum stays where it was: no bearing friction in the truth).
    ZeroTorque,
}

/// `[faults.wheel_failed]`: one reaction wheel failed from `t_s`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WheelFailedFile {
    /// Wheel index (below `wheels.count`).
    pub wheel: u32,
    /// Failure time, s from the scenario start.
    pub t_s: f64,
    /// `"zero_torque"`.
    pub mode: WheelFailureKind,
}

/// What an earth-sensor head does with a body in its strip.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum IntrusionResponseKind {
    /// The head is flagged invalid.
    Invalidate,
    /// The body is taken for Earth (the chord extends to its pulse).
    SpuriousCrossing,
}

/// `[earth_sensor.intrusion]`: Sun and Moon in the scan (optional; absent: off).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IntrusionFile {
    /// Model the Sun.
    pub sun: bool,
    /// Model the Moon.
    pub moon: bool,
    /// Response to the Sun.
    pub sun_response: IntrusionResponseKind,
    /// Response to the Moon.
    pub moon_response: IntrusionResponseKind,
    /// Detector field-of-view half-angle, deg.
    pub detector_fov_half_angle_deg: f64,
    /// Sun exclusion (blooming) margin, deg.
    pub sun_exclusion_deg: f64,
    /// Moon exclusion margin, deg.
    pub moon_exclusion_deg: f64,
    /// Parametric model: (roll, pitch) error under a spurious crossing, deg.
    pub parametric_error_deg: [f64; 2],
}

impl Default for IntrusionFile {
    /// The truth model's defaults (`nadir_truth::sensors::intrusion`), in degrees.
    fn default() -> Self {
        use nadir_geometry::consts::DEG_PER_RAD;
        use nadir_truth::sensors::intrusion::{IntrusionConfig, IntrusionResponse};
        let d = IntrusionConfig::default();
        let kind = |r| match r {
            IntrusionResponse::Invalidate => IntrusionResponseKind::Invalidate,
            IntrusionResponse::SpuriousCrossing => IntrusionResponseKind::SpuriousCrossing,
        };
        Self {
            sun: d.sun,
            moon: d.moon,
            sun_response: kind(d.sun_response),
            moon_response: kind(d.moon_response),
            detector_fov_half_angle_deg: d.detector_fov_half_angle_rad * DEG_PER_RAD,
            sun_exclusion_deg: d.sun_exclusion_rad * DEG_PER_RAD,
            moon_exclusion_deg: d.moon_exclusion_rad * DEG_PER_RAD,
            parametric_error_deg: d.parametric_error_rad.map(|x| x * DEG_PER_RAD),
        }
    }
}

/// `[fdir]`: FDIR tuning; a key left out keeps the flight software's default
/// (`nadir_fsw::fdir::FdirParams::default`, docs/model.md#fdir).
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FdirFile {
    /// Detection and responses on.
    pub enabled: Option<bool>,
    /// Consecutive gated ES samples before the attitude covariance is re-opened (0 = never).
    pub es_reopen_after: Option<u32>,
    /// Consecutive gated DSS samples before the attitude covariance is re-opened (0 = never).
    pub dss_reopen_after: Option<u32>,
    /// Consecutive gated ES samples before an earth-sensor fault is declared.
    pub es_fault_after: Option<u32>,
    /// Consecutive gated DSS samples before a sun-sensor fault is declared.
    pub dss_fault_after: Option<u32>,
    /// Consecutive consistent ES samples that clear an earth-sensor fault.
    pub es_clear_after: Option<u32>,
    /// An isolated ES sample is consistent within this innovation, deg.
    pub es_clear_deg: Option<f64>,
    /// Time without a valid ES sample before the ES is declared lost, s.
    pub es_loss_s: Option<f64>,
    /// Accepted ES updates per NIS window.
    pub nis_window: Option<u32>,
    /// Standard-normal quantile of the window test's false-alarm probability.
    pub nis_window_z: Option<f64>,
    /// Threshold on √M |mean normalised innovation|.
    pub bias_z: Option<f64>,
    /// Consecutive failing windows that declare the filter diverged.
    pub windows_to_declare: Option<u32>,
    /// Healthy time before the filter goes back in the loop, s.
    pub settle_s: Option<f64>,
    /// After a re-initialisation, wait for a sun-sensor update too.
    pub reacquire_needs_dss: Option<bool>,
    /// How long an isolated sun sensor is not fused, s.
    pub dss_isolation_s: Option<f64>,
    /// The covariance factorisation runs at every this many measurement cycles.
    pub factorise_every: Option<u32>,
    /// Keep the drift estimate at a re-initialisation.
    pub reinit_keeps_drift: Option<bool>,
    /// Re-initialise the filter on a declared divergence (else flag only).
    pub reinit_on_divergence: Option<bool>,
    /// Least time between two re-initialisations for divergence, s.
    pub reinit_holdoff_s: Option<f64>,
    /// Two earth-sensor heads disagree beyond this, deg.
    pub es_head_disagree_deg: Option<f64>,
    /// Disagreeing samples before a head is isolated.
    pub es_head_isolate_after: Option<u32>,
    /// Invalid samples of one head before it is isolated.
    pub es_head_lost_after: Option<u32>,
    /// Consistent samples that readmit an isolated head.
    pub es_head_clear_after: Option<u32>,
    /// `[fdir.gyro]`: the six-channel gyro's parity tests.
    pub gyro: Option<GyroFdirFile>,
}

/// `[fdir.gyro]`: the six-channel gyro's parity tests (docs/model.md#gyro-redundancy); keys
/// left out keep the flight software's defaults.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GyroFdirFile {
    /// Fast window, cycles.
    pub window_cycles: Option<u32>,
    /// Fast-window parity rate that strikes, deg/h.
    pub parity_threshold_deg_h: Option<f64>,
    /// Windows in a row that isolate.
    pub strikes: Option<u32>,
    /// Normalised per-cycle parity that excludes a sample, deg.
    pub spike_threshold_deg: Option<f64>,
    /// Spikes within a window that isolate.
    pub spikes: Option<u32>,
    /// Fast windows per slow window.
    pub slow_windows: Option<u32>,
    /// Slow-window parity rate after its learnt bias that strikes, deg/h.
    pub slow_threshold_deg_h: Option<f64>,
    /// Time constant of the learnt parity bias, s.
    pub bias_time_constant_s: Option<f64>,
    /// 1σ of each channel's own drift: an isolation opens the filter's drift covariance by
    /// what it can change the body drift by, deg/h.
    pub channel_drift_sigma_deg_h: Option<f64>,
}

/// `[fault_injection]`: one single-event upset of the filter state, sent through the flight
/// software's fault-injection port (a ground test command) at `seu_at_s`.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultInjectionFile {
    /// Filter state index upset (0–2 attitude, 3–5 drift, 6–7 ω0E, 8–11 ES systematic).
    pub seu_state: Option<u32>,
    /// When, s.
    pub seu_at_s: Option<f64>,
    /// The value, SI units of the state (added, or written with `seu_overwrite`).
    pub seu_value: Option<f64>,
    /// Overwrite the state instead of adding to it.
    pub seu_overwrite: Option<bool>,
}

/// `[budget]`: the windows of the budget's windowed indices.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BudgetFile {
    /// RPE windows, s.
    pub rpe_windows_s: Vec<f64>,
    /// PDE window, s.
    pub pde_window_s: f64,
    /// PDE separation, nodal orbits.
    pub pde_separation_orbits: f64,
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
    /// Torque scale error per wheel (applied = commanded × (1 + ε)), ppm.
    pub torque_scale_error_ppm: Vec<f64>,
    /// Tachometer (wheel-momentum measurement) quantum, N m s (0 = none).
    pub tach_lsb_nms: f64,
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
    /// Channel layout.
    pub layout: GyroLayoutKind,
    /// Six-channel layout: each channel's own fixed drift beyond the body-axis drift, deg/h.
    pub channel_drift_deg_h: [f64; 6],
}

/// The gyro package's channels (docs/model.md#gyro-redundancy).
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum GyroLayoutKind {
    /// One channel per body axis (the paper's reading).
    BodyAxes,
    /// Both sense axes of the three two-axis gyros, skewed: six channels.
    SixChannel,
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
    /// 3ω0 amplitude, deg.
    pub amp_3w0_deg: f64,
    /// 3ω0 phase, deg.
    pub phase_3w0_deg: f64,
    /// 1σ of the orbit-to-orbit variation of the 2ω0 amplitude, deg.
    pub amp_2w0_orbit_sigma_deg: f64,
    /// Stationary 1σ of the Gauss–Markov coloured error, deg.
    pub coloured_sigma_deg: f64,
    /// Correlation time of the coloured error, s.
    pub coloured_tau_s: f64,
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
    /// True mounting misalignment (rotation about body x, y, z), deg.
    pub mount_error_deg: [f64; 3],
    /// Time-tag error (positive: the sample is older than its tag), ms.
    pub time_tag_error_ms: f64,
    /// Conical-scan model parameters.
    pub conical: ConicalFile,
    /// Sun and Moon intrusion (optional; absent: off).
    #[serde(default)]
    pub intrusion: IntrusionFile,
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
    /// True mounting misalignment beyond the boresight mount (rotation about body x, y, z), deg.
    pub mount_error_deg: [f64; 3],
    /// Constant bias on the two output angles [α, β], deg.
    pub bias_deg: [f64; 2],
    /// Time-tag error (positive: the sample is older than its tag), ms.
    pub time_tag_error_ms: f64,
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
    /// Time-tag error (positive: the fix is older than its stated time of validity), ms.
    pub time_tag_error_ms: f64,
}

/// `[knowledge]`: what the flight software is told about the hardware —
/// its design (nominal) values, never the truth sections' as-built ones.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KnowledgeFile {
    /// Inertia the controller assumes (roll x, pitch y, yaw z), kg m².
    pub inertia_kg_m2: [f64; 3],
    /// Earth-sensor noise of the datasheet, 3σ per axis, deg.
    pub earth_sensor_noise_deg_3sigma: f64,
    /// Sun-sensor noise of the datasheet, 3σ per angle, deg.
    pub sun_sensor_noise_deg_3sigma: f64,
    /// Sun-sensor quantisation step of the datasheet, deg.
    pub sun_sensor_lsb_deg: f64,
    /// Sun-sensor boresight azimuth the flight software assumes, deg.
    pub sun_sensor_boresight_azimuth_deg: f64,
    /// Sun-sensor boresight elevation the flight software assumes, deg.
    pub sun_sensor_boresight_elevation_deg: f64,
}

/// `[uplink]`: ground-calibrated gyro corrections the flight software applies.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UplinkFile {
    /// Fixed drift to compensate (x, y, z), deg/h.
    pub gyro_drift_comp_deg_h: [f64; 3],
    /// Scale-factor correction per channel, ppm.
    pub gyro_scale_factor_ppm: [f64; 3],
    /// Misalignment calibration [kU1, kU2, kU3, kL1, kL2, kL3] (the order of
    /// `gyro.misalignment_urad`), µrad.
    pub gyro_misalignment_urad: [f64; 6],
}

/// `[filter]`: Kalman-filter tuning; a key left out keeps the flight
/// software's Table 1 default (measurement noises default to the
/// `[knowledge]` section's datasheet values).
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
    /// When the filter fuses the sun sensor.
    pub dss_updates: Option<DssUpdates>,
    /// Augmented ES Gauss–Markov states: stationary 1σ, deg (0 = off).
    pub es_gm_sigma_deg: Option<f64>,
    /// Their correlation time, s.
    pub es_gm_tau_s: Option<f64>,
    /// Augmented ES 1ω0 states: initial amplitude 1σ, deg (0 = off).
    pub es_1w0_sigma_deg: Option<f64>,
    /// Process noise driving the 1ω0 rates, (rad/s)²/s.
    pub q_es_1w0_rad2_s3: Option<f64>,
    /// ES roll and pitch bias consider states, 1σ, deg (0 = off).
    pub es_bias_consider_sigma_deg: Option<[f64; 2]>,
    /// Sun-sensor yaw bias consider state, 1σ, deg (0 = off).
    pub dss_bias_consider_sigma_deg: Option<f64>,
}

/// When the filter fuses the sun sensor.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DssUpdates {
    /// Once per orbit, at the south-pole crossing (the paper's Table 1).
    OncePerOrbit,
    /// Every valid sample in the sensor's field of view.
    EverySample,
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
