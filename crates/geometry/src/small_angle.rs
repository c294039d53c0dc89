//! # Small rotations without trigonometric calls (angles ≤ 0.1 rad)
//!
//! The truth world's metrics and sensors and the flight software's
//! per-cycle rotations (gyro increments 1e-5..1e-3 rad, the orbit frame over
//! ≤ 1.5 s, the attitude w.r.t. the orbit frame, attitude errors of up to a
//! few degrees) convert between quaternions, rotation vectors and Gibbs
//! vectors at every cycle. The library conversions (`scaled_axis`,
//! `from_scaled_axis`) call `atan2` and `sin_cos` (~130 instructions each);
//! these use the series of [`crate::series`] up to
//! [`SERIES_MAX_ANGLE_RAD`] = 0.1 rad (5.7°) and fall back to the library
//! beyond (out of line, on a cold path). They are the workspace's only
//! rotation-vector conversions: [`crate::rotvec`], [`crate::quat_from_rotvec`]
//! and [`crate::attitude_angles`] are these.
//!
//! * [`rotvec`]: `θ v̂ = 2 atan(x)/x · v/w` with `x = |v|/|w| = tan(θ/2)`, for
//!   `x² < 2.5e-3`, by [`series::atan_over_x`] with 7 terms (first neglected
//!   `x¹⁴/15 ≤ 4e-20` relative). `v/w` is the same for `q` and `−q`, so the
//!   result is the rotation vector of the `w ≥ 0` representative (angle in
//!   [0, π]) for either sign, without a branch.
//! * [`quat_from_rotvec`]: `q = (cos(θ/2), sin(θ/2)/θ · v)`, by
//!   [`half_angle_series`]: [`series::half_angle_cos_sinc`] with 3 terms below
//!   θ = 2 mrad (every gyro increment and the orbit frame's rotation over
//!   the flight software's 1.5 s fast path; first neglected `y³/6! ≤ 1.4e-21`,
//!   `y = θ²/4`), 5 terms up to 0.1 rad (`y⁵/10! ≤ 2.7e-20`).
//! * Gibbs vectors `g = v/w = tan(θ/2) n̂` (for the per-cycle metrics, which
//!   compose two rotations without a square root): [`gibbs_from_rotvec`]
//!   (`g = ½ tan(u)/u · φ`, `u = θ/2`, [`series::half_tan_over_x`], 6 terms),
//!   [`rotvec_from_gibbs`] (the series of [`rotvec`] in `|g|²`),
//!   [`gibbs_compose`] (exact algebra). Below 2 mrad the series are cut to
//!   three terms (first neglected term ≤ 1.5e-19 relative).
//!
//! All are therefore exact in double precision (the truncation is far below
//! half an ulp); they differ from the library routines by rounding only.
//! Verified by the unit tests below against `UnitQuaternion::scaled_axis` /
//! `from_scaled_axis` over the whole range and across the switch-overs.
//! No allocation; `no_std` (the fallbacks' `sqrt`, `sin_cos`, `atan2` are
//! nalgebra's: the standard library's with the `std` feature, `libm`'s
//! without).

use crate::series::{self, atan_over_x, half_tan_over_x};
use crate::{canonical, Quat, Quaternion, Vec3};
use nalgebra::ComplexField;

/// Largest rotation angle handled by the series, rad.
pub const SERIES_MAX_ANGLE_RAD: f64 = 0.1;

/// Below this angle (rad) the half-angle and Gibbs series keep three terms.
pub const SHORT_SERIES_MAX_ANGLE_RAD: f64 = 2e-3;

/// `(cos(θ/2), sin(θ/2)/θ)` from `θ²` by their series: three terms below
/// [`SHORT_SERIES_MAX_ANGLE_RAD`], five up to [`SERIES_MAX_ANGLE_RAD`];
/// `None` beyond (and for NaN).
#[inline(always)]
pub fn half_angle_series(theta_sq: f64) -> Option<(f64, f64)> {
    if theta_sq < SHORT_SERIES_MAX_ANGLE_RAD * SHORT_SERIES_MAX_ANGLE_RAD {
        Some(series::half_angle_cos_sinc::<3>(theta_sq))
    } else if theta_sq <= SERIES_MAX_ANGLE_RAD * SERIES_MAX_ANGLE_RAD {
        Some(series::half_angle_cos_sinc::<5>(theta_sq))
    } else {
        None
    }
}

/// `(cos(θ/2), sin(θ/2)/θ)` from `θ²`: [`half_angle_series`], `sin_cos`
/// beyond its range.
#[inline(always)]
pub fn half_angle_cos_sinc(theta_sq: f64) -> (f64, f64) {
    match half_angle_series(theta_sq) {
        Some(cs) => cs,
        None => half_angle_trig(theta_sq),
    }
}

#[cold]
#[inline(never)]
fn half_angle_trig(theta_sq: f64) -> (f64, f64) {
    let th = ComplexField::sqrt(theta_sq);
    let (sn, cs) = ComplexField::sin_cos(0.5 * th);
    (cs, sn / th)
}

/// Quaternion of the rotation by `|v|` about `v̂` (`UnitQuaternion::from_scaled_axis`)
/// by [`half_angle_series`] up to [`SERIES_MAX_ANGLE_RAD`], `None` beyond: for
/// callers that take their own path there (no call on the hot one).
#[inline(always)]
pub fn quat_from_rotvec_series(v: &Vec3) -> Option<Quat> {
    let t2 = v.x * v.x + v.y * v.y + v.z * v.z;
    let (c, s) = half_angle_series(t2)?;
    Some(Quat::new_unchecked(Quaternion::new(
        c,
        s * v.x,
        s * v.y,
        s * v.z,
    )))
}

/// Quaternion of the rotation by `|v|` about `v̂`: [`quat_from_rotvec_series`],
/// `from_scaled_axis` beyond its range.
#[inline(always)]
pub fn quat_from_rotvec(v: &Vec3) -> Quat {
    match quat_from_rotvec_series(v) {
        Some(q) => q,
        None => quat_from_rotvec_trig(v),
    }
}

#[cold]
#[inline(never)]
fn quat_from_rotvec_trig(v: &Vec3) -> Quat {
    Quat::from_scaled_axis(*v)
}

/// Rotation vector (axis × angle, rad, angle in [0, π], the `w ≥ 0`
/// representative) of `q` by the series, for `|v|² < 2.5e-3 w²` (θ < 0.1
/// rad), `None` beyond (and for NaN): for callers that take their own path
/// there.
#[inline(always)]
pub fn rotvec_series(q: &Quat) -> Option<Vec3> {
    let (w, x, y, z) = (q.w, q.i, q.j, q.k);
    let n2 = x * x + y * y + z * z;
    // x² = tan²(θ/2) ≤ tan²(0.05) ≈ 2.504e-3.
    if n2 < 2.5e-3 * (w * w) {
        let iw = 1.0 / w;
        let f = 2.0 * iw * atan_over_x::<7>(n2 * (iw * iw));
        Some(Vec3::new(x * f, y * f, z * f))
    } else {
        None
    }
}

/// Rotation vector (axis × angle, rad, angle in [0, π]) of `q`:
/// [`rotvec_series`], `scaled_axis` of the `w ≥ 0` representative beyond its
/// range.
#[inline(always)]
pub fn rotvec(q: &Quat) -> Vec3 {
    match rotvec_series(q) {
        Some(r) => r,
        None => rotvec_trig(q),
    }
}

#[cold]
#[inline(never)]
fn rotvec_trig(q: &Quat) -> Vec3 {
    canonical(q).scaled_axis()
}

/// Gibbs vector `g = tan(θ/2) n̂` (the quaternion's `v/w`, the same for
/// `q` and `−q`) of the rotation vector `φ = θ n̂`: `g = ½ tan(u)/u · φ`
/// with `u = θ/2` and `tan(u)/u = Σ_{k=0..5} c_k u^{2k}` (c = 1, 1/3, 2/15,
/// 17/315, 62/2835, 1382/155925) for `θ ≤ 0.1 rad`; first neglected term
/// `21844/6081075 · u¹² ≤ 9e-19` relative (three terms up to 2 mrad). Beyond, `v/w` of
/// [`quat_from_rotvec`] (infinite at θ = π).
#[inline(always)]
pub fn gibbs_from_rotvec(phi: &Vec3) -> Vec3 {
    let t2 = phi.x * phi.x + phi.y * phi.y + phi.z * phi.z;
    if t2 <= SERIES_MAX_ANGLE_RAD * SERIES_MAX_ANGLE_RAD {
        let y = 0.25 * t2;
        // Up to 2 mrad (u² ≤ 1e-6) three terms suffice: first neglected
        // 17/315 · u⁶ ≤ 6e-20.
        let f = if y <= 1e-6 {
            half_tan_over_x::<3>(y)
        } else {
            half_tan_over_x::<6>(y)
        };
        Vec3::new(phi.x * f, phi.y * f, phi.z * f)
    } else {
        gibbs_from_rotvec_slow(phi)
    }
}

#[cold]
#[inline(never)]
fn gibbs_from_rotvec_slow(phi: &Vec3) -> Vec3 {
    let q = quat_from_rotvec(phi);
    Vec3::new(q.i, q.j, q.k) / q.w
}

/// Rotation vector of the rotation with Gibbs vector `g` (angle in [0, π)):
/// `2 atan(|g|)/|g| · g`, by the series of [`rotvec`] (the same formula:
/// `rotvec(q) = 2 atan(x)/x · v/w`) for `|g|² < 2.5e-3` (θ < 0.1 rad), else
/// `atan`. Non-finite `g` gives NaN.
#[inline(always)]
pub fn rotvec_from_gibbs(g: &Vec3) -> Vec3 {
    match rotvec_from_gibbs_small(g) {
        Some(r) => r,
        None => rotvec_from_gibbs_slow(g),
    }
}

/// [`rotvec_from_gibbs`] by the series only: `None` unless
/// `|g|² < 2.5e-3` (θ < 0.1 rad; also for NaN). Three terms of
/// `atan(x)/x` for `|g|² ≤ 1e-6` (θ ≤ 2 mrad, the attitude errors of a
/// normal run: first neglected `x⁶/7 ≤ 1.5e-19`), seven above.
#[inline(always)]
pub fn rotvec_from_gibbs_small(g: &Vec3) -> Option<Vec3> {
    let t = g.x * g.x + g.y * g.y + g.z * g.z;
    if t < 2.5e-3 {
        let a = if t <= 1e-6 {
            atan_over_x::<3>(t)
        } else {
            atan_over_x::<7>(t)
        };
        let f = 2.0 * a;
        Some(Vec3::new(g.x * f, g.y * f, g.z * f))
    } else {
        None
    }
}

/// [`rotvec_from_gibbs_small`] without the range test and always with the
/// seven-term series (no branch, so that a loop over many vectors
/// vectorises): valid for `|g|² < 2.5e-3`, which the caller tests. Below
/// `|g|² ≤ 1e-6`, where [`rotvec_from_gibbs_small`] cuts the series to three
/// terms, the extra terms are ≤ `x⁶/7 ≤ 1.5e-19` relative: the same result
/// or 1 ulp of the factor from it.
#[inline(always)]
pub fn rotvec_from_gibbs_series(g: &Vec3) -> Vec3 {
    let t = g.x * g.x + g.y * g.y + g.z * g.z;
    let f = 2.0 * atan_over_x::<7>(t);
    Vec3::new(g.x * f, g.y * f, g.z * f)
}

/// [`gibbs_from_rotvec`] without the range test and always with the
/// six-term series (no branch): valid for `|φ|² ≤ 0.01` (θ ≤ 0.1 rad),
/// which the caller tests; the same result as [`gibbs_from_rotvec`] or
/// 1 ulp of the factor from it (its three-term cut below 2 mrad neglects
/// ≤ 6e-20 relative).
#[inline(always)]
pub fn gibbs_from_rotvec_series(phi: &Vec3) -> Vec3 {
    let t2 = phi.x * phi.x + phi.y * phi.y + phi.z * phi.z;
    let f = half_tan_over_x::<6>(0.25 * t2);
    Vec3::new(phi.x * f, phi.y * f, phi.z * f)
}

/// [`gibbs_from_rotvec_series`] with the three-term series that
/// [`gibbs_from_rotvec`] uses up to 2 mrad: valid for `|φ|²/4 ≤ 1e-6`,
/// which the caller tests; there the same result as [`gibbs_from_rotvec`].
#[inline(always)]
pub fn gibbs_from_rotvec_series3(phi: &Vec3) -> Vec3 {
    let t2 = phi.x * phi.x + phi.y * phi.y + phi.z * phi.z;
    let f = half_tan_over_x::<3>(0.25 * t2);
    Vec3::new(phi.x * f, phi.y * f, phi.z * f)
}

/// [`rotvec_from_gibbs_series`] with the three-term series that
/// [`rotvec_from_gibbs_small`] uses for `|g|² ≤ 1e-6`, which the caller
/// tests; there the same result as [`rotvec_from_gibbs_small`].
#[inline(always)]
pub fn rotvec_from_gibbs_series3(g: &Vec3) -> Vec3 {
    let t = g.x * g.x + g.y * g.y + g.z * g.z;
    let f = 2.0 * atan_over_x::<3>(t);
    Vec3::new(g.x * f, g.y * f, g.z * f)
}

#[cold]
#[inline(never)]
fn rotvec_from_gibbs_slow(g: &Vec3) -> Vec3 {
    let n = g.norm();
    g * (2.0 * ComplexField::atan(n) / n)
}

/// Gibbs vector of `q1 ⊗ q2` (Hamilton) from those of `q1`, `q2`:
/// `(g1 + g2 + g1 × g2) / (1 − g1·g2)` (from `q_i = w_i (1, g_i)`); exact
/// algebra, infinite when the product is a half turn.
#[inline(always)]
pub fn gibbs_compose(g1: &Vec3, g2: &Vec3) -> Vec3 {
    let d = 1.0 / (1.0 - g1.dot(g2));
    (g1 + g2 + g1.cross(g2)) * d
}

#[cfg(test)]
mod tests {
    use super::*;

    const DIRS: [[f64; 3]; 4] = [
        [1.0, 0.0, 0.0],
        [0.0, -1.0, 0.0],
        [0.3, -0.5, 0.81],
        [-0.7, 0.1, -0.2],
    ];

    /// Angles 1e-9 … 3 rad, 40 per decade, for each direction.
    fn cases() -> impl Iterator<Item = (f64, Vec3)> {
        DIRS.iter().flat_map(|d| {
            let d = Vec3::from(*d).normalize();
            (0..=400)
                .map(|k| 1e-9 * 10f64.powf(k as f64 * 0.025))
                .filter(|ang| *ang <= 3.0)
                .map(move |ang| (ang, d * ang))
        })
    }

    #[test]
    fn rotvec_matches_scaled_axis() {
        // Oracle: nalgebra's atan2-based scaled_axis.
        for (ang, v) in cases() {
            let q = Quat::from_scaled_axis(v);
            for qq in [q, Quat::new_unchecked(-q.into_inner())] {
                let a = rotvec(&qq);
                let b = q.scaled_axis();
                assert!((a - b).norm() <= 1e-15 * ang, "ang {ang}: {a:?} vs {b:?}");
            }
        }
    }

    #[test]
    fn quat_from_rotvec_matches_from_scaled_axis() {
        for (ang, v) in cases() {
            let a = quat_from_rotvec(&v);
            let b = Quat::from_scaled_axis(v);
            let diff = (a.into_inner().coords - b.into_inner().coords).norm();
            assert!(diff <= 3e-16, "ang {ang}: {a:?} vs {b:?}");
            // Unit norm to round-off.
            assert!((a.into_inner().norm() - 1.0).abs() < 3e-16);
            let (c, s) = half_angle_cos_sinc(ang * ang);
            let (sn, cs) = (0.5 * ang).sin_cos();
            assert!((c - cs).abs() <= 2.3e-16 && (s * ang - sn).abs() <= 2.3e-16 * sn.max(1e-300));
        }
    }

    /// Gibbs-vector helpers against nalgebra's quaternions (`v/w` of
    /// `from_scaled_axis`, `scaled_axis`, the Hamilton product), over
    /// 1e-9 … 3 rad (series range and beyond, i.e. the fallbacks).
    #[test]
    fn gibbs_helpers_match_quaternions() {
        let g_of = |q: &Quat| Vec3::new(q.i, q.j, q.k) / q.w;
        let mut n_series = [0usize; 2];
        for (ang, v) in cases() {
            let q = Quat::from_scaled_axis(v);
            let g = gibbs_from_rotvec(&v);
            let gq = g_of(&q);
            // Relative to |g| (the slow path divides by w: 1 ulp of w).
            assert!(
                (g - gq).norm() <= 4e-16 * gq.norm(),
                "ang {ang}: {g:?} vs {gq:?}"
            );
            let r = rotvec_from_gibbs(&gq);
            assert!((r - v).norm() <= 1e-15 * ang, "ang {ang}: {r:?} vs {v:?}");
            n_series[rotvec_from_gibbs_small(&gq).is_some() as usize] += 1;
            // Composition with a second rotation about another axis.
            let v2 = Vec3::new(0.2, 0.9, -0.4).normalize() * (0.7 * ang);
            let q2 = Quat::from_scaled_axis(v2);
            let g2 = g_of(&q2);
            let c = gibbs_compose(&gq, &g2);
            let cq = g_of(&(q * q2));
            // Condition of the composition: ~ (1 + |g1||g2|) (its
            // denominator 1 − g1·g2 cancels for large angles).
            let cond = 1.0 + gq.norm() * g2.norm();
            assert!(
                (c - cq).norm() <= 5e-16 * cond * (gq.norm() + g2.norm() + cq.norm()),
                "ang {ang}: {c:?} vs {cq:?}"
            );
        }
        // Both branches of rotvec_from_gibbs exercised.
        assert!(n_series[0] > 50 && n_series[1] > 50, "{n_series:?}");
    }

    /// The branch-free forms give the tested forms' values where their
    /// callers use them (bit for bit in the three-term range, to 1 ulp of
    /// the factor in the long one).
    #[test]
    fn series_forms_match_the_tested_forms() {
        for (ang, v) in cases().filter(|(a, _)| *a <= SERIES_MAX_ANGLE_RAD) {
            let g = gibbs_from_rotvec(&v);
            if ang <= SHORT_SERIES_MAX_ANGLE_RAD {
                assert_eq!(gibbs_from_rotvec_series3(&v), g);
                assert_eq!(rotvec_from_gibbs_series3(&g), rotvec_from_gibbs(&g));
            }
            assert!((gibbs_from_rotvec_series(&v) - g).norm() <= 2.3e-16 * g.norm());
            let r = rotvec_from_gibbs(&g);
            assert!((rotvec_from_gibbs_series(&g) - r).norm() <= 2.3e-16 * r.norm());
        }
    }
}
