//! # nadir-geometry
//!
//! Pure math shared by the truth world and the flight software: the one
//! quaternion convention, the rotation and small-angle helpers and physical
//! constants. No physics models, no I/O, no RNG, no allocation; `#![no_std]`
//! without the `std` feature.
//!
//! * [`series`] — the Taylor series of the small-angle rotations (half-angle
//!   cosine and sinc, `atan(x)/x`, `tan(u)/u`), one formulation each, with the
//!   range of every truncation;
//! * [`small_angle`] — rotation vector ↔ quaternion ↔ Gibbs vector without
//!   trigonometric calls up to 0.1 rad (the workspace's only such
//!   conversions; [`rotvec`], [`quat_from_rotvec`] are re-exported here);
//! * [`qmul`], [`qmul_conj`], [`qrotate`] — quaternion products written out
//!   (nalgebra's bits, always inlined);
//! * attitude angles, the LVLH frame, `skew`, [`sin_cos_taylor`], constants.
//!
//! The flight software's *onboard models* (GMST, Sun ephemeris, J2 rate) are
//! deliberately not here: they are written again in `nadir-fsw`, apart from
//! the truth world's, so that sharing code cannot hide a modelling error.
//! Only pure math is shared.
//!
//! ## The quaternion convention (stated once, here)
//!
//! nadir uses [`nalgebra::UnitQuaternion<f64>`] as [`Quat`]:
//! * Hamilton product (`i·j = k`), scalar first when written out
//!   (`Quaternion::new(w, x, y, z)`; [`quat_wxyz`] exports `[w, x, y, z]`).
//! * A quaternion named `q_to_from` **maps coordinates**:
//!   `v_to = q ⊗ v_from ⊗ q*`, i.e. `q_to_from * v_from` in nalgebra. Its
//!   rotation matrix is the direction cosine matrix `C_to_from`.
//! * Composition cancels adjacent frames:
//!   `q_eci_from_body = q_eci_from_orbit * q_orbit_from_body`.
//! * Logged quaternions have `w ≥ 0`.
//!
//! Pinned by the test `quat_convention_frame_rotated_90_about_z`: frame B is
//! frame N rotated by +90° about z, so N's x axis has B coordinates (0, −1, 0),
//! and `q_b_from_n` is the rotation of −90° about z.
//!
//! ## Attitude angles (roll, pitch, yaw)
//!
//! docs/model.md#conventions defines the angles as small rotation-vector components and fixes
//! their sign through the linearised kinematics `θ' = ω_by + ω0` (nominal pitch
//! body rate −ω0). Those kinematics hold for the rotation that carries the
//! orbit axes onto the body axes, i.e. the rotation vector of
//! `q_orbit_from_body` (= −rotation vector of `q_body_from_orbit` under the
//! coordinate-map convention above). nadir therefore defines
//! `[roll, pitch, yaw] = rotvec(q_orbit_from_body)`; see [`attitude_angles`].
//! A body turned by +φ about the roll axis has roll = +φ. All metrics (docs/model.md#metrics)
//! are magnitudes, so only consistency matters; this choice is consistent with
//! the kinematics the filter uses.
#![cfg_attr(not(feature = "std"), no_std)]

pub use nalgebra;
pub use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};

mod quat_ops;
pub mod series;
pub mod small_angle;
pub use quat_ops::{qmul, qmul_conj, qrotate};
pub use small_angle::{quat_from_rotvec, quat_from_rotvec_series, rotvec, rotvec_series};

/// 3-vector of `f64`.
pub type Vec3 = Vector3<f64>;
/// 3×3 matrix of `f64`.
pub type Mat3 = Matrix3<f64>;
/// Unit quaternion with nadir's convention (see the crate docs).
pub type Quat = UnitQuaternion<f64>;

/// Physical constants (SI). Shared on purpose: they are facts, not models.
pub mod consts {
    /// Earth gravitational parameter μ, m³/s² (docs/model.md#truth-models: 398600.4418 km³/s²).
    pub const MU_EARTH_M3_S2: f64 = 3.986_004_418e14;
    /// Earth equatorial radius (WGS-84 / docs/model.md#truth-models), m.
    pub const R_EARTH_M: f64 = 6_378_137.0;
    /// Second zonal harmonic J2 (docs/model.md#truth-models).
    pub const J2_EARTH: f64 = 1.082_626_68e-3;
    /// Earth rotation rate ω_E, rad/s (docs/model.md#conventions).
    pub const OMEGA_EARTH_RAD_S: f64 = 7.292_115e-5;
    /// WGS-84 flattening.
    pub const WGS84_F: f64 = 1.0 / 298.257_223_563;
    /// Astronomical unit, m.
    pub const AU_M: f64 = 1.495_978_707e11;
    /// Mean solar radius, m.
    pub const R_SUN_M: f64 = 6.957e8;
    /// Degrees per radian.
    pub const DEG_PER_RAD: f64 = 180.0 / core::f64::consts::PI;
    /// Radians per degree.
    pub const RAD_PER_DEG: f64 = core::f64::consts::PI / 180.0;
    /// Seconds per hour.
    pub const S_PER_H: f64 = 3600.0;
    /// Nanoseconds per second.
    pub const NS_PER_S: i64 = 1_000_000_000;
}

/// `q` with `w ≥ 0` (the same rotation).
#[inline]
pub fn canonical(q: &Quat) -> Quat {
    if q.w < 0.0 {
        Quat::new_unchecked(-q.into_inner())
    } else {
        *q
    }
}

/// `[w, x, y, z]` of `q`, with `w ≥ 0`.
#[inline]
pub fn quat_wxyz(q: &Quat) -> [f64; 4] {
    let q = canonical(q);
    [q.w, q.i, q.j, q.k]
}

/// Roll, pitch, yaw (rad) of the body w.r.t. the orbit frame:
/// `rotvec(q_orbit_from_body)`, see the crate docs.
#[inline(always)]
pub fn attitude_angles(q_body_from_orbit: &Quat) -> Vec3 {
    rotvec(&q_body_from_orbit.inverse())
}

/// [`attitude_angles`] by the series of [`rotvec_series`] (angle below
/// 0.1 rad), `None` beyond: for callers that take their own path there.
#[inline(always)]
pub fn attitude_angles_series(q_body_from_orbit: &Quat) -> Option<Vec3> {
    rotvec_series(&q_body_from_orbit.inverse())
}

/// `q_body_from_orbit` for the given roll, pitch, yaw (rad); the inverse of
/// [`attitude_angles`].
#[inline(always)]
pub fn q_body_from_orbit_from_angles(angles_rad: &Vec3) -> Quat {
    quat_from_rotvec(angles_rad).inverse()
}

/// `(sin x, cos x)` by their Taylor series to x⁷ and x⁸, for |x| < 0.05
/// (truncation x⁹/9! < 6e-18 and x¹⁰/10! < 3e-20 there); the callers choose
/// the range and their fallback (the conical earth sensor's truth model and
/// its flight processing).
#[inline(always)]
pub fn sin_cos_taylor(x: f64) -> (f64, f64) {
    let x2 = x * x;
    let s = x * (1.0 - x2 * (1.0 / 6.0) * (1.0 - x2 * (1.0 / 20.0) * (1.0 - x2 * (1.0 / 42.0))));
    let c = 1.0
        - x2 * 0.5
            * (1.0 - x2 * (1.0 / 12.0) * (1.0 - x2 * (1.0 / 30.0) * (1.0 - x2 * (1.0 / 56.0))));
    (s, c)
}

/// Skew-symmetric cross-product matrix: `skew(a) * b = a × b`.
#[inline]
pub fn skew(a: &Vec3) -> Mat3 {
    Mat3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

/// `q_orbit_from_eci` for the CCSDS LVLH frame of docs/model.md#conventions:
/// z = −r̂, y = −(r×v)/‖r×v‖, x = y × z. Returns `None` for degenerate r, v.
pub fn q_orbit_from_eci(r_eci_m: &Vec3, v_eci_m_s: &Vec3) -> Option<Quat> {
    let rn = r_eci_m.norm();
    let h = r_eci_m.cross(v_eci_m_s);
    let hn = h.norm();
    if !(rn > 0.0 && hn > 0.0 && rn.is_finite() && hn.is_finite()) {
        return None;
    }
    let z = -r_eci_m / rn;
    let y = -h / hn;
    let x = y.cross(&z);
    // Rows of C_orbit_from_eci are the orbit axes in ECI coordinates.
    let c = Mat3::from_rows(&[x.transpose(), y.transpose(), z.transpose()]);
    let rot = nalgebra::Rotation3::from_matrix_unchecked(c);
    Some(Quat::from_rotation_matrix(&rot))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quat_convention_frame_rotated_90_about_z() {
        // Frame B = N rotated +90° about z. N's x axis has B coordinates (0,-1,0).
        let q_b_from_n = quat_from_rotvec(&Vec3::new(0.0, 0.0, -core::f64::consts::FRAC_PI_2));
        let x_n_in_b = q_b_from_n * Vec3::x();
        assert!((x_n_in_b - Vec3::new(0.0, -1.0, 0.0)).norm() < 1e-15);
        // Scalar-first export and Hamilton product i*j = k.
        let i = Quat::from_quaternion(Quaternion::new(0.0, 1.0, 0.0, 0.0));
        let j = Quat::from_quaternion(Quaternion::new(0.0, 0.0, 1.0, 0.0));
        let k = i * j;
        assert!((k.k - 1.0).abs() < 1e-15);
        let w = quat_wxyz(&q_b_from_n);
        assert!((w[0] - (core::f64::consts::FRAC_PI_4).cos()).abs() < 1e-15);
        assert!((w[3] + (core::f64::consts::FRAC_PI_4).sin()).abs() < 1e-15);
    }

    #[test]
    fn attitude_angles_positive_roll_is_body_turned_about_x() {
        // Body turned +0.01 rad about the orbit x axis: body y axis, in orbit
        // coordinates, is (0, cos, sin).
        let ang = Vec3::new(0.01, 0.0, 0.0);
        let q_bo = q_body_from_orbit_from_angles(&ang);
        let y_body_in_orbit = q_bo.inverse() * Vec3::y();
        assert!((y_body_in_orbit - Vec3::new(0.0, 0.01f64.cos(), 0.01f64.sin())).norm() < 1e-15);
        assert!((attitude_angles(&q_bo) - ang).norm() < 1e-15);
    }

    #[test]
    fn lvlh_axes_circular_equatorial() {
        let r = Vec3::new(7.0e6, 0.0, 0.0);
        let v = Vec3::new(0.0, 7.5e3, 0.0);
        let q = q_orbit_from_eci(&r, &v).unwrap();
        // nadir = -x_eci is +z_orbit; velocity +y_eci is +x_orbit; h = +z_eci is -y_orbit.
        assert!((q * Vec3::new(-1.0, 0.0, 0.0) - Vec3::z()).norm() < 1e-15);
        assert!((q * Vec3::y() - Vec3::x()).norm() < 1e-15);
        assert!((q * Vec3::z() + Vec3::y()).norm() < 1e-15);
        assert!(q_orbit_from_eci(&r, &r).is_none());
    }

    #[test]
    fn small_angle_series_match_exact_forms() {
        // Second formulation: nalgebra's trigonometric from_scaled_axis / scaled_axis,
        // across both switch-overs (2 mrad, 0.1 rad).
        for &th in &[
            0.0, 1e-12, 3e-5, 2e-4, 9.9e-4, 1.01e-3, 1.99e-3, 2.01e-3, 0.0999, 0.1001, 0.3,
        ] {
            let v = Vec3::new(0.6, -0.48, 0.64) * th;
            let q = quat_from_rotvec(&v);
            let qe = Quat::from_scaled_axis(v);
            assert!(
                (q.into_inner() - qe.into_inner()).norm() < 4e-16,
                "quat θ = {th}"
            );
            assert!((q.norm() - 1.0).abs() < 1e-15);
            let r = rotvec(&qe);
            let re = qe.scaled_axis();
            assert!(
                (r - re).norm() <= 1e-15 * th,
                "rotvec θ = {th}: {r:?} vs {re:?}"
            );
        }
    }

    /// The series form of the attitude angles is the full form's value, to
    /// the bit, wherever it answers (the flight software's quiet cycle and
    /// general path rely on it), for either sign of the quaternion.
    #[test]
    fn attitude_angles_series_is_attitude_angles() {
        let mut answered = 0;
        for k in 0..=300 {
            let th = 1e-9 * 10f64.powf(k as f64 * 0.03);
            let v = Vec3::new(0.6, -0.48, 0.64) * th;
            let q = q_body_from_orbit_from_angles(&v);
            for qq in [q, Quat::new_unchecked(-q.into_inner())] {
                if let Some(a) = attitude_angles_series(&qq) {
                    assert_eq!(a, attitude_angles(&qq), "θ = {th}");
                    answered += 1;
                }
            }
        }
        assert!(answered > 400, "{answered}");
    }

    #[test]
    fn skew_is_cross() {
        let a = Vec3::new(1.0, -2.0, 3.0);
        let b = Vec3::new(0.5, 4.0, -1.0);
        assert!((skew(&a) * b - a.cross(&b)).norm() < 1e-15);
    }
}
