//! TODO(orbit_frame): being written.

/// Orbit-frame parameters (being written).
#[derive(Clone, Copy, Debug, Default)]
pub struct OrbitFrameParams {
    /// Maximum age of an SPS fix before the orbit frame falls back to SPS-denied, s.
    pub sps_timeout_s: f64,
}
