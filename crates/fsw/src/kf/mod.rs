//! The paper's 12-state Kalman filter (being written).

/// State layout, declared once. Angles rad, rates rad/s.
pub mod idx {
    use core::ops::Range;
    /// Attitude error (roll, pitch, yaw), rad — error state, reset after each update.
    pub const ATT: Range<usize> = 0..3;
    /// Residual gyro drift (body x, y, z), rad/s.
    pub const DRIFT: Range<usize> = 3..6;
    /// Pitch orbit-rate variation ω0E (rad/s) and its rate (rad/s²): oscillator at ω0.
    pub const OMEGA0E: Range<usize> = 6..8;
    /// ES roll systematic error φ_E (rad) and its rate: oscillator at 2ω0.
    pub const ES_ROLL: Range<usize> = 8..10;
    /// ES pitch systematic error θ_E (rad) and its rate: oscillator at 2ω0.
    pub const ES_PITCH: Range<usize> = 10..12;
    /// Number of states.
    pub const N: usize = 12;
}

/// Filter tuning (SI).
#[derive(Clone, Copy, Debug)]
pub struct FilterParams {
    /// Nominal orbit rate ω0 = 2π / nodal period, rad/s.
    pub omega0_rad_s: f64,
}
