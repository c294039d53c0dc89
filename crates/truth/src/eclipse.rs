//! # Eclipse: Earth shadow on the spacecraft
//!
//! * Inputs: spacecraft position `r` (ECI, m), unit Sun direction `û` (ECI,
//!   the apparent direction, i.e. the shadow axis) and Earth–Sun distance `d` (m).
//! * Output: visible fraction of the solar disc, 0 (umbra) … 1 (full Sun).
//! * Models ([`ShadowModel`]):
//!   - `Cylindrical`: shadow if `r·û < 0` and `|r − (r·û) û| < R_E` (0 or 1).
//!   - `Conical` (Montenbruck & Gill, *Satellite Orbits*, §3.4.2): apparent
//!     radii `a = asin(R_S/|s|)` (Sun), `b = asin(R_E/|r|)` (Earth), separation
//!     `c = acos(−r·s / (|r||s|))`, `s = d û − r`. Full Sun if `c ≥ a + b`;
//!     umbra if `c ≤ b − a`; annular if `c < a − b`; otherwise the overlap area
//!     `A = a² acos(x/a) + b² acos((c−x)/b) − c y`, `x = (c² + a² − b²)/(2c)`,
//!     `y = √(a² − x²)`, fraction `1 − A/(π a²)` (flat-disc approximation of
//!     the two caps, uniform solar disc: no limb darkening).
//!   - `None`: always 1.
//! * Assumptions: spherical Earth of radius R_E = 6378.137 km (no oblateness,
//!   no atmosphere/refraction), R_S = 695 700 km.
//! * Speed: cheap early-outs (sunward half-space; well outside the penumbra
//!   cone; deep inside the umbra cone) avoid the trigonometry on most calls.
//! * Tests: `tests/val_world.rs::val_skyfield_eclipse_events` (event times of
//!   both models vs the reference, 1 s); unit tests here (limits, monotonic
//!   ingress, early-outs agree with the full formula).

use crate::Vec3;
use nadir_geometry::consts::{R_EARTH_M, R_SUN_M};

/// Which shadow model the world uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum ShadowModel {
    /// Never eclipsed.
    None,
    /// Cylinder of radius R_E along the Sun direction.
    Cylindrical,
    /// Umbra and penumbra cones, partial disc.
    Conical,
}

/// Visible fraction of the solar disc (0..1) at `r_eci_m`.
#[inline]
pub fn visible_fraction(
    model: ShadowModel,
    r_eci_m: &Vec3,
    sun_dir_eci: &Vec3,
    sun_dist_m: f64,
) -> f64 {
    match model {
        ShadowModel::None => 1.0,
        ShadowModel::Cylindrical => cylindrical(r_eci_m, sun_dir_eci),
        ShadowModel::Conical => conical(r_eci_m, sun_dir_eci, sun_dist_m),
    }
}

/// Cylindrical shadow: 0 or 1.
#[inline]
pub fn cylindrical(r: &Vec3, u: &Vec3) -> f64 {
    let proj = r.dot(u);
    if proj >= 0.0 {
        return 1.0;
    }
    let rho2 = r.norm_squared() - proj * proj;
    if rho2 < R_EARTH_M * R_EARTH_M {
        0.0
    } else {
        1.0
    }
}

/// Conical shadow with partial disc.
#[inline]
pub fn conical(r: &Vec3, u: &Vec3, d: f64) -> f64 {
    let r2 = r.norm_squared();
    let proj = r.dot(u);
    if proj >= 0.0 && r2 > (1.01 * R_EARTH_M) * (1.01 * R_EARTH_M) {
        return 1.0;
    }
    // Cheap tests against the cones (x = distance behind the Earth's centre).
    // Conservative cone slopes for any Earth–Sun distance ≥ D_MIN (perihelion
    // is 0.9833 AU): the penumbra cone is over-sized, the umbra cone under-sized.
    const D_MIN: f64 = 0.98 * nadir_geometry::consts::AU_M;
    const K_PEN: f64 = (R_SUN_M + R_EARTH_M) / D_MIN;
    const K_UMB: f64 = (R_SUN_M - R_EARTH_M) / D_MIN;
    if d >= D_MIN {
        let x = -proj;
        let rho2 = r2 - proj * proj;
        let pen = (R_EARTH_M + x.max(0.0) * K_PEN) * 1.002 + 1000.0;
        if rho2 > pen * pen {
            return 1.0;
        }
        let umb = (R_EARTH_M - x * K_UMB) * 0.998 - 1000.0;
        if x > 0.0 && umb > 0.0 && rho2 < umb * umb {
            return 0.0;
        }
    }
    conical_exact(r, u, d)
}

/// The full conical formula (no early-outs).
pub fn conical_exact(r: &Vec3, u: &Vec3, d: f64) -> f64 {
    let s = u * d - r;
    let sn = s.norm();
    let rn = r.norm();
    let a = (R_SUN_M / sn).min(1.0).asin();
    let b = (R_EARTH_M / rn).min(1.0).asin();
    let c = (-r.dot(&s) / (rn * sn)).clamp(-1.0, 1.0).acos();
    if c >= a + b {
        1.0
    } else if c <= b - a {
        0.0
    } else if c < a - b {
        1.0 - (b * b) / (a * a)
    } else {
        let x = (c * c + a * a - b * b) / (2.0 * c);
        let y = (a * a - x * x).max(0.0).sqrt();
        let area = a * a * (x / a).clamp(-1.0, 1.0).acos()
            + b * b * ((c - x) / b).clamp(-1.0, 1.0).acos()
            - c * y;
        (1.0 - area / (core::f64::consts::PI * a * a)).clamp(0.0, 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    const AU: f64 = nadir_geometry::consts::AU_M;

    #[test]
    fn closed_form_limits() {
        let u = Vec3::x();
        let rs = 7.2e6;
        // Sunward, behind on the axis, and far to the side.
        assert_eq!(conical(&Vec3::new(rs, 0.0, 0.0), &u, AU), 1.0);
        assert_eq!(conical(&Vec3::new(-rs, 0.0, 0.0), &u, AU), 0.0);
        assert_eq!(conical_exact(&Vec3::new(-rs, 0.0, 0.0), &u, AU), 0.0);
        assert_eq!(conical(&Vec3::new(-rs * 0.1, rs, 0.0), &u, AU), 1.0);
        assert_eq!(cylindrical(&Vec3::new(-rs, 0.0, 0.0), &u), 0.0);
        assert_eq!(
            cylindrical(&Vec3::new(-rs, R_EARTH_M * 1.0001, 0.0), &u),
            1.0
        );
        assert_eq!(
            visible_fraction(ShadowModel::None, &Vec3::new(-rs, 0.0, 0.0), &u, AU),
            1.0
        );
    }

    #[test]
    fn closed_form_ingress_is_monotonic_and_early_outs_agree() {
        // Walk across the shadow boundary at x = 7e6 m behind the Earth.
        let u = Vec3::x();
        let mut prev = 0.0;
        let mut saw_partial = false;
        for k in 0..4000 {
            let rho = R_EARTH_M - 60e3 + k as f64 * 30.0;
            let r = Vec3::new(-(7.2e6f64 * 7.2e6 - rho * rho).max(1.0).sqrt(), rho, 0.0);
            let f = conical(&r, &u, AU);
            assert!((f - conical_exact(&r, &u, AU)).abs() < 1e-12, "rho {rho}");
            assert!(f >= prev - 1e-12, "not monotonic at rho {rho}");
            saw_partial |= f > 0.0 && f < 1.0;
            prev = f;
        }
        assert!(saw_partial && prev == 1.0);
        // Penumbra width at ~7000 km behind the Earth ≈ 2 x·R_S/d ≈ 65 km.
        let half_width = 7.0e6 * R_SUN_M / AU;
        assert!(half_width > 30e3 && half_width < 35e3);
    }
}
