//! Small rotations with the geometry crate's short series carried further: the flight
//! software's per-cycle rotations (gyro increments, the orbit frame over ≤ 1.5 s, the attitude
//! w.r.t. the orbit frame) are 1e-5..1e-2 rad, where `nadir_geometry::rotvec` and
//! `quat_from_rotvec` switch to atan2 / sin / cos above 1e-3 rad. Equal to the geometry
//! functions to round-off (test: `extended_series_match_geometry`). The `atan(x)/x` series is
//! [`nadir_geometry::series::atan_over_x`]; the quaternion products are the geometry crate's
//! ([`nadir_geometry::qmul`] …).

use nadir_geometry::{Quat, Vec3};

/// Largest angle (rad) for which the extended small-angle series of [`attitude_angles`] and
/// [`q_body_from_orbit_from_angles`] are used; beyond it the geometry crate's closed forms.
pub(crate) const SERIES_MAX_ANGLE_RAD: f64 = 0.02;

/// [`nadir_geometry::attitude_angles`] (the rotation vector of `q_body_from_orbit⁻¹`, `w ≥ 0`
/// representative) with its series `θ v̂ = 2 atan(x)/x · v/w`, `x = |v|/w = tan(θ/2)`, carried
/// to x⁸, so that it holds to round-off up to 0.02 rad (truncation ≈ x¹⁰/11 < 1e-21 relative):
/// the attitude w.r.t. the orbit frame is 1e-3..1e-2 rad in direct-sensor mode, where the
/// geometry version calls atan2 (~130 instructions). Test: `extended_series_match_geometry`.
#[inline(always)]
pub(crate) fn attitude_angles(q_body_from_orbit: &Quat) -> Vec3 {
    match attitude_angles_series(q_body_from_orbit) {
        Some(a) => a,
        None => nadir_geometry::attitude_angles(q_body_from_orbit),
    }
}

/// [`attitude_angles`] where its series holds (angle up to [`SERIES_MAX_ANGLE_RAD`]), `None`
/// beyond (no call: the flight software's quiet cycle then takes the general path).
#[inline(always)]
pub(crate) fn attitude_angles_series(q_body_from_orbit: &Quat) -> Option<Vec3> {
    let q = q_body_from_orbit;
    // rotvec(q⁻¹) of the w ≥ 0 representative: with q⁻¹ = (w, −v) and the sign folded in,
    // θ v̂ = −v · 2 atan(x)/x / w for either sign of w (x = |v|/|w|).
    let v = Vec3::new(q.i, q.j, q.k);
    let n2 = v.norm_squared();
    let w2 = q.w * q.w;
    let x_max = 0.5 * SERIES_MAX_ANGLE_RAD;
    if n2 < x_max * x_max * w2 {
        let x2 = n2 / w2;
        // One series for every x (no short form below 2 mrad: the compiler evaluated both and
        // selected, so the short form cost ~8 instructions per call instead of saving 4).
        let f = nadir_geometry::series::atan_over_x::<5>(x2);
        Some(v * (-2.0 * f / q.w))
    } else {
        None
    }
}

/// [`nadir_geometry::q_body_from_orbit_from_angles`] (`quat_from_rotvec(α)⁻¹`) with the
/// half-angle series `cos(θ/2)`, `sin(θ/2)/θ` carried to θ⁸ (round-off accurate up to 0.02 rad)
/// instead of sin/cos beyond 1e-3 rad. Test: `extended_series_match_geometry`.
#[inline]
pub(crate) fn q_body_from_orbit_from_angles(angles_rad: &Vec3) -> Quat {
    quat_from_rotvec(angles_rad).inverse()
}

/// Below this `(θ/2)²` (θ < 2 mrad: every gyro increment and the orbit-frame rotation over the
/// fast-path interval of 1.5 s) [`half_angle_series`] stops at the `(θ/2)⁴` terms: the next ones
/// are `(θ/2)⁶/720 < 1.4e-21` (cosine) and `(θ/2)⁶/10080 < 1e-22` (sine), far below round-off.
const SHORT_SERIES_MAX_U2: f64 = 1e-6;

/// `(cos(θ/2), sin(θ/2)/θ)` from `θ²`, by their series to θ⁸ (round-off accurate for
/// θ ≤ [`SERIES_MAX_ANGLE_RAD`]); to θ⁴ below 2 mrad (see [`SHORT_SERIES_MAX_U2`]), with the
/// divisions by constants as products with their reciprocals (a rounding-level difference in
/// terms ≤ 1e-7 of the result).
#[inline(always)]
pub(crate) fn half_angle_series(theta_sq: f64) -> (f64, f64) {
    let u2 = 0.25 * theta_sq; // (θ/2)²
    if u2 < SHORT_SERIES_MAX_U2 {
        let c = 1.0 - 0.5 * u2 * (1.0 - u2 * (1.0 / 12.0));
        let s = 0.5 * (1.0 - u2 * (1.0 / 6.0) * (1.0 - u2 * (1.0 / 20.0)));
        return (c, s);
    }
    let c = 1.0 - 0.5 * u2 * (1.0 - u2 / 12.0 * (1.0 - u2 / 30.0 * (1.0 - u2 / 56.0)));
    let s = 0.5 * (1.0 - u2 / 6.0 * (1.0 - u2 / 20.0 * (1.0 - u2 / 42.0 * (1.0 - u2 / 72.0))));
    (c, s)
}

/// [`nadir_geometry::quat_from_rotvec`] with the half-angle series `cos(θ/2)`, `sin(θ/2)/θ`
/// carried to θ⁸ (round-off accurate up to 0.02 rad; the next terms are < θ¹⁰/(2¹⁰·10!) ≈ 3e-27)
/// instead of sin/cos beyond 1e-3 rad. Test: `extended_series_match_geometry`.
#[inline(always)]
pub(crate) fn quat_from_rotvec(v: &Vec3) -> Quat {
    let t2 = v.norm_squared();
    if t2 < SERIES_MAX_ANGLE_RAD * SERIES_MAX_ANGLE_RAD {
        let (c, s) = half_angle_series(t2);
        Quat::new_unchecked(nalgebra::Quaternion::new(c, s * v.x, s * v.y, s * v.z))
    } else {
        nadir_geometry::quat_from_rotvec(v)
    }
}

/// [`nadir_geometry::quat_from_rotvec`] (the gyro increment's rotation; its series below 1 mrad,
/// the geometry function beyond), with the series ([`nadir_geometry::quat_from_rotvec_series`])
/// always inlined: bit-identical (test `quaternion_ops_match_nalgebra`).
#[inline(always)]
pub(crate) fn quat_from_rotvec_geometry(v: &Vec3) -> Quat {
    match nadir_geometry::quat_from_rotvec_series(v) {
        Some(q) => q,
        None => nadir_geometry::quat_from_rotvec(v),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn extended_series_match_geometry() {
        let dirs = [
            Vec3::new(0.3, -0.5, 0.8),
            Vec3::new(-1.0, 0.2, 0.1),
            Vec3::new(0.0, 0.0, -1.0),
        ];
        for d in dirs {
            let d = d.normalize();
            for theta in [
                0.0, 1e-9, 1e-5, 9e-4, 1.1e-3, 1.99e-3, 2.01e-3, 4e-3, 1.2e-2, 0.0199, 0.0201, 0.1,
                3.0,
            ] {
                let a = d * theta;
                let q = q_body_from_orbit_from_angles(&a);
                let qg = nadir_geometry::q_body_from_orbit_from_angles(&a);
                let dq = (q.into_inner().coords - qg.into_inner().coords).abs().max();
                assert!(dq < 4e-16, "θ={theta}: quaternion differs by {dq:e}");
                let q = quat_from_rotvec(&a);
                let qg = nadir_geometry::quat_from_rotvec(&a);
                let dq = (q.into_inner().coords - qg.into_inner().coords).abs().max();
                assert!(dq < 4e-16, "θ={theta}: quaternion differs by {dq:e}");
                let e = attitude_angles(&qg);
                let eg = nadir_geometry::attitude_angles(&qg);
                assert!(
                    (e - eg).abs().max() <= 4e-16 * theta.max(1e-300) + 1e-300,
                    "θ={theta}: angles {e:?} vs {eg:?}"
                );
                // And of a quaternion with w < 0 (same rotation).
                let qn = Quat::new_unchecked(-qg.into_inner());
                let en = attitude_angles(&qn);
                assert!((en - eg).abs().max() <= 4e-16 * theta.max(1e-300) + 1e-300);
            }
        }
    }

    #[test]
    fn inlined_geometry_rotation_matches_geometry() {
        // xorshift draws: vectors of all sizes around the 1 mrad switch-over.
        let mut r = crate::test_rng::uniform(0x9e37_79b9_7f4a_7c15u64);
        let bits = |q: &Quat| q.into_inner().coords.map(f64::to_bits);
        for k in 0..20_000 {
            let scale = [1e-6, 1e-3, 0.3, 3.0][k % 4];
            let v = Vec3::new(r(), r(), r()) * [1e-9, 1e-3, 1.0, 7e6][k % 4];
            let w = v * (1e-3 / 7e6) * scale;
            for u in [v, w, -w, Vec3::zeros()] {
                assert_eq!(
                    bits(&quat_from_rotvec_geometry(&u)),
                    bits(&nadir_geometry::quat_from_rotvec(&u))
                );
            }
        }
    }
}
