//! TODO(gyro): being written.

/// Uplinked gyro-processing parameters (being written).
#[derive(Clone, Copy, Debug, Default)]
pub struct GyroProcessingParams {
    /// Angle per count, rad.
    pub count_rad: f64,
}
