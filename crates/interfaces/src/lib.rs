//! # nadir-interfaces — the bus
//!
//! Everything that crosses the boundary between the truth world and the
//! flight software is defined here, as plain `Copy` structs of numbers.
//!
//! **API boundary.** Only what a real unit puts on the bus crosses here:
//! gyro counts, earth-sensor angles or chords, sun-sensor angles, SPS fixes,
//! wheel tachometer momenta — each with its own time tag and validity — and,
//! in the other direction, wheel torque commands. If a quantity is not in this
//! crate, the flight software cannot see it. No truth-derived conveniences.
//!
//! Time tags are onboard time: integer nanoseconds since the scenario epoch
//! (the onboard clock is assumed synchronised to the SPS time; clock error is
//! not modelled). The flight software learns the absolute epoch only from its
//! own parameters.
#![no_std]

/// Onboard time tag: nanoseconds since the scenario epoch.
pub type TimeNs = i64;

/// Maximum number of reaction wheels on the bus.
pub const MAX_WHEELS: usize = 4;

/// One gyro package output (three single-axis channels, gyro axes).
///
/// `delta_counts[i]` is the change of the quantised accumulated angle of
/// channel `i` over the sync interval that ends at `t_ns`; one count is the
/// quantisation step (Table 1: 6.25e-5 deg).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GyroPacket {
    /// End of the integration interval.
    pub t_ns: TimeNs,
    /// Incremental angle counts per channel.
    pub delta_counts: [i32; 3],
    /// Channel reported rate saturation during the interval.
    pub saturated: [bool; 3],
}

/// The design sense axes (body axes, unit vectors) of the six-channel gyro layout, channel
/// `c`: channels 0–2 are [`FswInputs::gyro`]'s, 3–5 [`FswInputs::gyro_redundant`]'s.
/// Three two-axis gyros spin along the body x, y and z axes; each senses the two axes at
/// ±45° in the plane normal to its spin (gyro x: channels 0 and 3, y: 1 and 4, z: 2 and 5).
/// The six are the face diagonals of the body cube: no two parallel, `HᵀH = 2 I`
/// (docs/model.md#gyro-redundancy).
pub const SIX_CHANNEL_AXES: [[f64; 3]; 6] = {
    const R: f64 = core::f64::consts::FRAC_1_SQRT_2;
    [
        [0.0, R, R],
        [R, 0.0, R],
        [R, R, 0.0],
        [0.0, -R, R],
        [R, 0.0, -R],
        [-R, R, 0.0],
    ]
};

/// Earth-sensor roll/pitch as the sensor electronics output them (the
/// paper's parametric sensor).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EarthSensorAngles {
    /// Sample time.
    pub t_ns: TimeNs,
    /// Measured roll, rad.
    pub roll_rad: f64,
    /// Measured pitch, rad.
    pub pitch_rad: f64,
    /// Both axes locked and valid.
    pub valid: bool,
}

/// One scan head's chord for a conical-scan sensor.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ScanChord {
    /// Earth chord width (phase_out − phase_in), rad.
    pub width_rad: f64,
    /// Mid-chord phase w.r.t. the head's reference pulse, rad.
    pub mid_phase_rad: f64,
    /// Both crossings found.
    pub valid: bool,
}

/// Conical-scan earth sensor output: chord width and mid-chord phase per head.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EarthSensorChords {
    /// Sample time.
    pub t_ns: TimeNs,
    /// Per-head chords (head 0, head 1).
    pub heads: [ScanChord; 2],
    /// Number of heads fitted (1 or 2).
    pub n_heads: u8,
}

/// What an earth sensor puts on the bus: one interface for both models.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EarthSensorOutput {
    /// Roll/pitch from the sensor electronics (parametric model).
    Angles(EarthSensorAngles),
    /// Raw chords (conical-scan model); the flight software converts them.
    Chords(EarthSensorChords),
}

impl EarthSensorOutput {
    /// Sample time of either variant.
    pub fn t_ns(&self) -> TimeNs {
        match self {
            EarthSensorOutput::Angles(a) => a.t_ns,
            EarthSensorOutput::Chords(c) => c.t_ns,
        }
    }
}

/// Digital sun sensor output: two angles in sensor axes (boresight +z),
/// `alpha = atan2(s_x, s_z)`, `beta = atan2(s_y, s_z)`, quantised.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SunSensorAngles {
    /// Sample time.
    pub t_ns: TimeNs,
    /// Angle about the sensor y axis, rad.
    pub alpha_rad: f64,
    /// Angle about the sensor −x axis, rad.
    pub beta_rad: f64,
    /// Sun present and inside the field of view.
    pub valid: bool,
}

/// SPS (GNSS) navigation fix, ECEF (WGS-84).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SpsFix {
    /// Time of validity of the fix (the measurement epoch, not the delivery).
    pub t_ns: TimeNs,
    /// Position, ECEF, m.
    pub r_ecef_m: [f64; 3],
    /// Velocity, ECEF (w.r.t. the rotating Earth), m/s.
    pub v_ecef_m_s: [f64; 3],
    /// Receiver reports a valid navigation solution.
    pub valid: bool,
}

/// Reaction-wheel tachometer: wheel angular momentum about each spin axis.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WheelTach {
    /// Sample time.
    pub t_ns: TimeNs,
    /// Wheel momentum about its spin axis, N m s.
    pub h_nms: [f64; MAX_WHEELS],
}

/// Everything the flight software receives in one cycle. Messages that did
/// not arrive in this cycle are `None`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FswInputs {
    /// Cycle time (onboard clock).
    pub t_ns: TimeNs,
    /// Gyro package for the interval ending now.
    pub gyro: Option<GyroPacket>,
    /// The redundant channels of a six-channel gyro package (the second sense axis of each
    /// of the three two-axis gyros; `gyro.layout = "six_channel"`), for the same interval;
    /// `None` with the three-channel layout.
    pub gyro_redundant: Option<GyroPacket>,
    /// Latest earth-sensor output, if one arrived.
    pub earth_sensor: Option<EarthSensorOutput>,
    /// Latest sun-sensor output, if one arrived.
    pub sun_sensor: Option<SunSensorAngles>,
    /// Latest SPS fix, if one arrived.
    pub sps: Option<SpsFix>,
    /// Wheel tachometers.
    pub wheels: Option<WheelTach>,
}

/// Actuator command latched by the runner until the next cycle.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WheelCommand {
    /// Commanded torque on each wheel about its spin axis, N m
    /// (positive spins the wheel up; the body feels the opposite).
    pub torque_nm: [f64; MAX_WHEELS],
}
