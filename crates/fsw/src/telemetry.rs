//! Flight-software telemetry: everything the flight software publishes each
//! cycle, including filter internals (innovations, NIS, gate decisions).

/// Attitude-control mode.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Mode {
    /// Direct-sensor control: ES roll/pitch, gyro-propagated yaw reset by DSS.
    #[default]
    DirectSensor,
    /// The Kalman filter estimate is in the loop.
    FilterInLoop,
    /// FDIR safe mode: attitude hold on the gyro-propagated attitude, or rate damping
    /// ([`crate::fdir`]).
    Safe,
}

impl Mode {
    /// Integer code for logs (0 = direct sensor, 1 = filter in loop, 2 = safe).
    pub fn code(self) -> u8 {
        match self {
            Mode::DirectSensor => 0,
            Mode::FilterInLoop => 1,
            Mode::Safe => 2,
        }
    }
}

/// Where the orbit frame comes from this cycle.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum OrbitSource {
    /// No orbit information yet.
    #[default]
    None,
    /// A recent SPS fix, extrapolated to the cycle time.
    Sps,
    /// SPS denied: nominal orbit rate plus the filter's ω0E estimate.
    Denied,
}

/// One cycle of telemetry. Angles in rad, rates in rad/s.
#[derive(Clone, Copy, Debug, Default)]
pub struct Telemetry {
    /// Cycle time, ns.
    pub t_ns: i64,
    /// Control mode.
    pub mode: Mode,
    /// Orbit-frame source.
    pub orbit_source: OrbitSource,
    /// Filter estimate of roll, pitch, yaw w.r.t. the orbit frame, rad.
    pub att_est_rad: [f64; 3],
    /// Attitude the controller used this cycle, rad.
    pub att_control_rad: [f64; 3],
    /// Estimated body rate w.r.t. the orbit frame, body axes, rad/s.
    pub rate_est_rad_s: [f64; 3],
    /// Filter estimate of the residual gyro drift (body axes), rad/s.
    pub drift_est_rad_s: [f64; 3],
    /// Pitch orbit-rate variation ω0E and its rate.
    pub omega0e_est_rad_s: f64,
    /// d(ω0E)/dt, rad/s².
    pub omega0e_dot_est_rad_s2: f64,
    /// ES roll and pitch systematic error estimates, rad.
    pub es_sys_est_rad: [f64; 2],
    /// Filter 1σ per state (layout of [`crate::kf::idx`]).
    pub sigma: [f64; 12],
    /// Covariance of attitude + drift (6×6), for NEES.
    pub cov_att_drift: [[f64; 6]; 6],
    /// Orbit-frame rate w.r.t. ECI from SPS, orbit components, rad/s.
    pub sps_orbit_rate_rad_s: [f64; 3],
    /// Wheel torque command, N m.
    pub wheel_torque_cmd_nm: [f64; 4],
    /// ES innovations (roll, pitch) of the latest update, rad.
    pub es_innovation_rad: [f64; 2],
    /// ES NIS of the latest update (2 dof).
    pub es_nis: f64,
    /// DSS NIS of the latest update (2 dof).
    pub dss_nis: f64,
    /// An ES update was applied this cycle.
    pub es_updated: bool,
    /// An ES sample was rejected by the gate this cycle.
    pub es_gated: bool,
    /// A DSS update was applied this cycle.
    pub dss_updated: bool,
    /// A DSS sample was rejected by the gate this cycle.
    pub dss_gated: bool,
    /// Counters since start.
    pub n_es_updates: u32,
    /// ES samples rejected since start.
    pub n_es_gated: u32,
    /// DSS updates since start.
    pub n_dss_updates: u32,
    /// DSS samples rejected since start.
    pub n_dss_gated: u32,
    /// Covariance had to be repaired (non-finite or non-positive diagonal).
    pub covariance_reset: bool,
    /// Times the attitude covariance was re-opened after consecutive gated ES or DSS samples.
    pub n_covariance_reopened: u32,
    /// Wheels the controller's tachometer monitor declared failed and dropped from the
    /// distribution (4 wheels only; `crate::control`).
    pub wheel_failed: [bool; 4],
    /// FDIR: mode restriction, active alarms, this cycle's decisions, counters.
    pub fdir: crate::fdir::FdirStatus,
    /// The six-channel gyro's redundancy management (default with three channels).
    pub gyro: crate::gyro_redundancy::RedundancyStatus,
    /// Earth-sensor heads fused in the latest two-head conical sample (bit k: head k; 3 both,
    /// 1 or 2 one head alone, 0 none: held while the heads disagree). 0 for other sensors.
    pub es_heads_used: u8,
}
