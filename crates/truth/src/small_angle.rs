//! # Rotation vector ↔ quaternion without trigonometric calls (angles ≤ 0.1 rad)
//!
//! The truth-side metrics and sensors convert attitude errors of up to a few
//! degrees between quaternions and rotation vectors at every cycle. The
//! library conversions (`scaled_axis`, `from_scaled_axis`) call `atan2` and
//! `sin_cos` (~130 instructions each); [`nadir_geometry::rotvec`] and
//! [`nadir_geometry::quat_from_rotvec`] have short series below 1 mrad only.
//! These versions extend the series to 0.1 rad (5.7°), beyond which they fall
//! back to the geometry crate:
//!
//! * [`rotvec`]: `θ v̂ = 2 atan(x)/x · v/w` with `x = |v|/w = tan(θ/2)` and
//!   `atan(x)/x = Σ_{k=0..6} (−x²)^k/(2k+1)` for `x² ≤ 2.5e-3`; first
//!   neglected term `x¹⁴/15 ≤ 4e-20` relative.
//! * [`quat_from_rotvec`]: `cos(θ/2) = Σ_{k=0..4} (−y)^k/(2k)!`,
//!   `sin(θ/2)/θ = ½ Σ_{k=0..4} (−y)^k/(2k+1)!`, `y = θ²/4 ≤ 2.5e-3`; first
//!   neglected terms `y⁵/10! ≤ 3e-20`, `y⁵/11! ≤ 3e-21`.
//!
//! * Gibbs vectors `g = v/w = tan(θ/2) n̂` (for the per-cycle metrics,
//!   which compose two rotations without a square root):
//!   [`gibbs_from_rotvec`] (series of `tan(u)/u`), [`rotvec_from_gibbs`]
//!   (the series of [`rotvec`] in `|g|²`), [`gibbs_compose`] (exact algebra).
//!   Below 2 mrad the series are cut to three terms (first neglected term
//!   ≤ 1.5e-19 relative).
//!
//! All are therefore exact in double precision (the truncation is far below
//! half an ulp); they differ from the library routines by rounding only.
//! Verified by the unit tests below against `UnitQuaternion::scaled_axis` /
//! `from_scaled_axis` over the whole range and across the switch-over.

use crate::{Quat, Vec3};
use nadir_geometry::Quaternion;

/// Largest rotation angle handled by the series, rad.
pub const SERIES_MAX_ANGLE_RAD: f64 = 0.1;

/// Rotation vector (axis × angle, rad, angle in [0, π]) of `q`; same value
/// as [`nadir_geometry::rotvec`].
#[inline(always)]
pub fn rotvec(q: &Quat) -> Vec3 {
    let (w, x, y, z) = if q.w < 0.0 {
        (-q.w, -q.i, -q.j, -q.k)
    } else {
        (q.w, q.i, q.j, q.k)
    };
    let n2 = x * x + y * y + z * z;
    // x² = tan²(θ/2) ≤ tan²(0.05) ≈ 2.504e-3.
    if n2 < 2.5e-3 * (w * w) {
        let iw = 1.0 / w;
        let t = n2 * (iw * iw);
        let s = 1.0
            - t * (1.0 / 3.0
                - t * (1.0 / 5.0
                    - t * (1.0 / 7.0 - t * (1.0 / 9.0 - t * (1.0 / 11.0 - t * (1.0 / 13.0))))));
        let f = 2.0 * iw * s;
        Vec3::new(x * f, y * f, z * f)
    } else {
        nadir_geometry::rotvec(q)
    }
}

/// Quaternion of the rotation by `|v|` about `v̂`; same value as
/// [`nadir_geometry::quat_from_rotvec`].
#[inline(always)]
pub fn quat_from_rotvec(v: &Vec3) -> Quat {
    let t2 = v.x * v.x + v.y * v.y + v.z * v.z;
    if t2 <= SERIES_MAX_ANGLE_RAD * SERIES_MAX_ANGLE_RAD {
        let y = 0.25 * t2;
        let c = 1.0 - y * (1.0 / 2.0 - y * (1.0 / 24.0 - y * (1.0 / 720.0 - y * (1.0 / 40_320.0))));
        let s = 0.5
            * (1.0
                - y * (1.0 / 6.0 - y * (1.0 / 120.0 - y * (1.0 / 5040.0 - y * (1.0 / 362_880.0)))));
        Quat::new_unchecked(Quaternion::new(c, s * v.x, s * v.y, s * v.z))
    } else {
        nadir_geometry::quat_from_rotvec(v)
    }
}

/// Gibbs vector `g = tan(θ/2) n̂` (the quaternion's `v/w`, the same for
/// `q` and `−q`) of the rotation vector `φ = θ n̂`: `g = ½ tan(u)/u · φ`
/// with `u = θ/2` and `tan(u)/u = Σ_{k=0..5} c_k u^{2k}` (c = 1, 1/3, 2/15,
/// 17/315, 62/2835, 1382/155925) for `θ ≤ 0.1 rad`; first neglected term
/// `21844/6081075 · u¹² ≤ 9e-19` relative (three terms up to 2 mrad). Beyond, `v/w` of
/// [`nadir_geometry::quat_from_rotvec`] (infinite at θ = π).
#[inline(always)]
pub fn gibbs_from_rotvec(phi: &Vec3) -> Vec3 {
    let t2 = phi.x * phi.x + phi.y * phi.y + phi.z * phi.z;
    if t2 <= SERIES_MAX_ANGLE_RAD * SERIES_MAX_ANGLE_RAD {
        let y = 0.25 * t2;
        // Up to 2 mrad (u² ≤ 1e-6) three terms suffice: first neglected
        // 17/315 · u⁶ ≤ 6e-20.
        let f = if y <= 1e-6 {
            0.5 + y * (0.5 / 3.0 + y * (1.0 / 15.0))
        } else {
            gibbs_factor_long(y)
        };
        Vec3::new(phi.x * f, phi.y * f, phi.z * f)
    } else {
        gibbs_from_rotvec_slow(phi)
    }
}

#[cold]
#[inline(never)]
fn gibbs_from_rotvec_slow(phi: &Vec3) -> Vec3 {
    let q = nadir_geometry::quat_from_rotvec(phi);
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
/// `|g|² < 2.5e-3` (θ < 0.1 rad; also for NaN).
#[inline(always)]
pub fn rotvec_from_gibbs_small(g: &Vec3) -> Option<Vec3> {
    let t = g.x * g.x + g.y * g.y + g.z * g.z;
    if t < 2.5e-3 {
        let f = 2.0 * atan_over_x_series(t);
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
    let f = 2.0 * atan_over_x_series_long(t);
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
    let y = 0.25 * t2;
    let f = gibbs_factor_long(y);
    Vec3::new(phi.x * f, phi.y * f, phi.z * f)
}

/// [`gibbs_from_rotvec_series`] with the three-term series that
/// [`gibbs_from_rotvec`] uses up to 2 mrad: valid for `|φ|²/4 ≤ 1e-6`,
/// which the caller tests; there the same result as [`gibbs_from_rotvec`].
#[inline(always)]
pub fn gibbs_from_rotvec_series3(phi: &Vec3) -> Vec3 {
    let t2 = phi.x * phi.x + phi.y * phi.y + phi.z * phi.z;
    let y = 0.25 * t2;
    let f = 0.5 + y * (0.5 / 3.0 + y * (1.0 / 15.0));
    Vec3::new(phi.x * f, phi.y * f, phi.z * f)
}

/// [`rotvec_from_gibbs_series`] with the three-term series that
/// [`rotvec_from_gibbs_small`] uses for `|g|² ≤ 1e-6`, which the caller
/// tests; there the same result as [`rotvec_from_gibbs_small`].
#[inline(always)]
pub fn rotvec_from_gibbs_series3(g: &Vec3) -> Vec3 {
    let t = g.x * g.x + g.y * g.y + g.z * g.z;
    let f = 2.0 * (1.0 - t * (1.0 / 3.0 - t * (1.0 / 5.0)));
    Vec3::new(g.x * f, g.y * f, g.z * f)
}

/// `½ tan(u)/u` for `y = u²`, six terms (see [`gibbs_from_rotvec`]).
#[inline(always)]
fn gibbs_factor_long(y: f64) -> f64 {
    0.5 + y
        * (0.5 / 3.0
            + y * (1.0 / 15.0 + y * (8.5 / 315.0 + y * (31.0 / 2835.0 + y * (691.0 / 155_925.0)))))
}

#[cold]
#[inline(never)]
fn rotvec_from_gibbs_slow(g: &Vec3) -> Vec3 {
    let n = g.norm();
    g * (2.0 * n.atan() / n)
}

/// `atan(x)/x = Σ_{k=0..6} (−x²)^k/(2k+1)` for `t = x² ≤ 2.5e-3` (first
/// neglected term `x¹⁴/15 ≤ 4e-20`); three terms for `t ≤ 1e-6` (θ ≤ 2 mrad,
/// the attitude errors of a normal run: first neglected `x⁶/7 ≤ 1.5e-19`).
#[inline(always)]
fn atan_over_x_series(t: f64) -> f64 {
    if t <= 1e-6 {
        return 1.0 - t * (1.0 / 3.0 - t * (1.0 / 5.0));
    }
    atan_over_x_series_long(t)
}

/// The seven terms of [`atan_over_x_series`].
#[inline(always)]
fn atan_over_x_series_long(t: f64) -> f64 {
    1.0 - t
        * (1.0 / 3.0
            - t * (1.0 / 5.0
                - t * (1.0 / 7.0 - t * (1.0 / 9.0 - t * (1.0 / 11.0 - t * (1.0 / 13.0))))))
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

    fn dirs() -> Vec<Vec3> {
        vec![
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, -1.0, 0.0),
            Vec3::new(0.3, -0.5, 0.81).normalize(),
            Vec3::new(-0.7, 0.1, -0.2).normalize(),
        ]
    }

    #[test]
    fn rotvec_matches_scaled_axis() {
        // Oracle: nalgebra's atan2-based scaled_axis.
        for d in dirs() {
            for k in 0..=400 {
                let ang = 1e-9 * 10f64.powf(k as f64 * 0.025); // 1e-9 … 1e1 rad
                if ang > 3.0 {
                    continue;
                }
                let v = d * ang;
                let q = Quat::from_scaled_axis(v);
                for qq in [q, Quat::new_unchecked(-q.into_inner())] {
                    let a = rotvec(&qq);
                    let b = q.scaled_axis();
                    assert!((a - b).norm() <= 1e-15 * ang, "ang {ang}: {a:?} vs {b:?}");
                }
            }
        }
    }

    #[test]
    fn quat_from_rotvec_matches_from_scaled_axis() {
        for d in dirs() {
            for k in 0..=400 {
                let ang = 1e-9 * 10f64.powf(k as f64 * 0.025);
                if ang > 3.0 {
                    continue;
                }
                let v = d * ang;
                let a = quat_from_rotvec(&v);
                let b = Quat::from_scaled_axis(v);
                let diff = (a.into_inner().coords - b.into_inner().coords).norm();
                assert!(diff <= 3e-16, "ang {ang}: {a:?} vs {b:?}");
                // Unit norm to round-off.
                assert!((a.into_inner().norm() - 1.0).abs() < 3e-16);
            }
        }
    }
    /// Gibbs-vector helpers against nalgebra's quaternions (`v/w` of
    /// `from_scaled_axis`, `scaled_axis`, the Hamilton product), over
    /// 1e-9 … 3 rad (series range and beyond, i.e. the fallbacks).
    #[test]
    fn gibbs_helpers_match_quaternions() {
        let g_of = |q: &Quat| Vec3::new(q.i, q.j, q.k) / q.w;
        let mut n_series = [0usize; 2];
        for d in dirs() {
            for k in 0..=400 {
                let ang = 1e-9 * 10f64.powf(k as f64 * 0.025);
                if ang > 3.0 {
                    continue;
                }
                let v = d * ang;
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
        }
        // Both branches of rotvec_from_gibbs exercised.
        assert!(n_series[0] > 50 && n_series[1] > 50, "{n_series:?}");
    }
}
