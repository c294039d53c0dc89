//! TODO(frames): being written.
use crate::Vec3;

/// Angular velocity of the CCSDS LVLH frame w.r.t. ECI in orbit components,
/// rad/s: ω = (0, −h/r², −r·a_h/h), a_h = a·ĥ (SPEC §1, from ḣ = r × a).
pub fn omega_orbit_wrt_eci_in_orbit(r_eci_m: &Vec3, v_eci_m_s: &Vec3, a_eci_m_s2: &Vec3) -> Vec3 {
    let r = r_eci_m.norm();
    let h_vec = r_eci_m.cross(v_eci_m_s);
    let h = h_vec.norm();
    let a_h = a_eci_m_s2.dot(&(h_vec / h));
    Vec3::new(0.0, -h / (r * r), -r * a_h / h)
}
