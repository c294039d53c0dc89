//! Sensor models: read a [`crate::TruthSnapshot`], draw noise from their own
//! named streams ([`crate::rng`]), and emit bus messages
//! ([`nadir_interfaces`]). Nothing else produces bus messages.
//!
//! [`SensorView`] is the one place two truth error sources that several
//! sensors share are applied: a sensor's true mounting misalignment and the
//! error of its time tag (docs/model.md#error-sources).

pub mod earth_sensor;
pub mod gyro;
pub mod gyro_cluster;
pub mod sps;
pub mod sun_sensor;

pub mod conical;
pub mod horizon;
pub mod intrusion;

use crate::{Quat, TruthSnapshot, Vec3};
use nadir_geometry::consts::OMEGA_EARTH_RAD_S;

/// What a sensor sees instead of the snapshot: the world `Δt` earlier than
/// its time tag says, through a mount turned by a small rotation δ w.r.t. the
/// body (docs/model.md#error-sources).
///
/// ## Equations
/// With `Δt` = `time_tag_error_s` (positive: the sample is older than its
/// tag) and ω the body rate w.r.t. ECI, the state at `t − Δt` is the
/// snapshot's extrapolated back at constant rate and acceleration:
///
/// ```text
/// q_body_from_eci(t − Δt) = quat(+ω Δt) ⊗ q_body_from_eci(t)        (docs/model.md#quaternions)
/// r(t − Δt) = r − v Δt + ½ a Δt²,   v(t − Δt) = v − a Δt,   GMST(t − Δt) = GMST − ω_E Δt
/// ```
///
/// (errors of order |ω̇| Δt², ω0³ Δt³ r: below 1e-9 rad and 1e-5 m for
/// |Δt| ≤ 0.1 s; the Sun's direction, 1e-7 rad/s in ECI, is kept).
/// The mount error δ (body axes) turns the sensor's frame by +δ from the
/// body: `q_sensor_from_eci = quat(δ)⁻¹ ⊗ q_body_from_eci`, so a sensor that
/// measures its own attitude w.r.t. the orbit frame reports `α + δ` to first
/// order. The returned snapshot keeps `t_ns` (the tag) and `env_t_ns`.
///
/// An identity view (δ = 0, Δt = 0) is never applied: [`Self::is_identity`]
/// lets the models take the snapshot as it is (the same bits as before).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorView {
    /// `quat(δ)⁻¹`, or `None` for a perfect mount.
    q_sensor_from_body: Option<Quat>,
    /// Δt, s.
    time_tag_error_s: f64,
}

impl Default for SensorView {
    fn default() -> Self {
        Self::identity()
    }
}

impl SensorView {
    /// A perfect mount and time tag.
    pub const fn identity() -> Self {
        Self {
            q_sensor_from_body: None,
            time_tag_error_s: 0.0,
        }
    }

    /// A mount error δ (rotation vector, body axes, rad) and a time-tag error
    /// Δt (s, positive = the sample is older than its tag).
    pub fn new(mount_error_rad: [f64; 3], time_tag_error_s: f64) -> Self {
        Self {
            q_sensor_from_body: (mount_error_rad != [0.0; 3])
                .then(|| nadir_geometry::quat_from_rotvec(&Vec3::from(mount_error_rad)).inverse()),
            time_tag_error_s,
        }
    }

    /// True when the view changes nothing.
    #[inline]
    pub fn is_identity(&self) -> bool {
        self.q_sensor_from_body.is_none() && self.time_tag_error_s == 0.0
    }

    /// The time-tag error Δt, s.
    pub fn time_tag_error_s(&self) -> f64 {
        self.time_tag_error_s
    }

    /// The snapshot the sensor sees (see the type's docs). Does not allocate.
    pub fn view(&self, snap: &TruthSnapshot) -> TruthSnapshot {
        let mut s = *snap;
        let dt = self.time_tag_error_s;
        if dt != 0.0 {
            let w = snap.omega_body_wrt_eci_rad_s;
            s.q_body_from_eci = nadir_geometry::quat_from_rotvec(&(w * dt)) * snap.q_body_from_eci;
            let a = snap.a_grav_eci_m_s2;
            s.r_eci_m = snap.r_eci_m - snap.v_eci_m_s * dt + a * (0.5 * dt * dt);
            s.v_eci_m_s = snap.v_eci_m_s - a * dt;
            s.gmst_rad = snap.gmst_rad - OMEGA_EARTH_RAD_S * dt;
        }
        if let Some(q) = self.q_sensor_from_body {
            s.q_body_from_eci = q * s.q_body_from_eci;
        }
        s
    }
}
