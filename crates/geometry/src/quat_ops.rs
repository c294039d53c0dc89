//! # Quaternion products written out
//!
//! `a ⊗ b`, `a ⊗ b⁻¹` and `q v` term by term in nalgebra's order, so that
//! they give nalgebra's bits (test `quaternion_ops_match_nalgebra`), and
//! `#[inline(always)]`: the flight software's per-cycle path has several,
//! and as calls they cost the argument copies. With `q = (w, x, y, z)`
//! (Hamilton, scalar first; the crate docs' convention):
//! ```text
//! a ⊗ b = (a_w b_w − a_v·b_v,  a_w b_v + b_w a_v + a_v × b_v)
//! q v   = v + w t + q_v × t,  t = 2 q_v × v
//! ```

use crate::{Quat, Quaternion, Vec3};

/// `a ⊗ b`: nalgebra's `UnitQuaternion` product term by term in its order (bit-identical, test
/// `quaternion_ops_match_nalgebra`), written out so that it is always inlined (the flight
/// software's per-cycle path has several; as calls they cost the argument copies).
#[inline(always)]
pub fn qmul(a: &Quat, b: &Quat) -> Quat {
    let (a0, a1, a2, a3) = (a.i, a.j, a.k, a.w);
    let (b0, b1, b2, b3) = (b.i, b.j, b.k, b.w);
    Quat::new_unchecked(Quaternion::new(
        a3 * b3 - a0 * b0 - a1 * b1 - a2 * b2,
        a3 * b0 + a0 * b3 + a1 * b2 - a2 * b1,
        a3 * b1 - a0 * b2 + a1 * b3 + a2 * b0,
        a3 * b2 + a0 * b1 - a1 * b0 + a2 * b3,
    ))
}

/// `a ⊗ b⁻¹` (`b` unit: `b⁻¹` is the conjugate) as [`qmul`] with the conjugate folded in
/// (`x · (−y) = −(x · y)`, `p − (−q) = p + q` and `−p + q = q − p` exactly, the sums kept in
/// nalgebra's order: bit-identical to
/// `a * b.inverse()`, test `quaternion_ops_match_nalgebra`).
#[inline(always)]
pub fn qmul_conj(a: &Quat, b: &Quat) -> Quat {
    let (a0, a1, a2, a3) = (a.i, a.j, a.k, a.w);
    let (b0, b1, b2, b3) = (b.i, b.j, b.k, b.w);
    Quat::new_unchecked(Quaternion::new(
        a3 * b3 + a0 * b0 + a1 * b1 + a2 * b2,
        a0 * b3 - a3 * b0 - a1 * b2 + a2 * b1,
        a0 * b2 - a3 * b1 + a1 * b3 - a2 * b0,
        -(a3 * b2) - a0 * b1 + a1 * b0 + a2 * b3,
    ))
}

/// `q v` (rotation of a vector): nalgebra's `t = 2 (q_v × v)`, `v' = w t + q_v × t + v`, in its
/// order (bit-identical, test `quaternion_ops_match_nalgebra`), always inlined.
#[inline(always)]
pub fn qrotate(q: &Quat, v: &Vec3) -> Vec3 {
    let (qx, qy, qz, w) = (q.i, q.j, q.k, q.w);
    let t = Vec3::new(
        (qy * v.z - qz * v.y) * 2.0,
        (qz * v.x - qx * v.z) * 2.0,
        (qx * v.y - qy * v.x) * 2.0,
    );
    Vec3::new(
        t.x * w + (qy * t.z - qz * t.y) + v.x,
        t.y * w + (qz * t.x - qx * t.z) + v.y,
        t.z * w + (qx * t.y - qy * t.x) + v.z,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quaternion_ops_match_nalgebra() {
        // xorshift draws: quaternions near identity and far from it, vectors of all sizes.
        let mut st = 0x9e37_79b9_7f4a_7c15u64;
        let mut r = move || {
            st ^= st << 13;
            st ^= st >> 7;
            st ^= st << 17;
            (st >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let bits = |q: &Quat| q.into_inner().coords.map(f64::to_bits);
        for k in 0..20_000 {
            let scale = [1e-6, 1e-3, 0.3, 3.0][k % 4];
            let a = Quat::from_scaled_axis(Vec3::new(r(), r(), r()));
            let b = Quat::from_scaled_axis(Vec3::new(r(), r(), r()) * scale);
            let v = Vec3::new(r(), r(), r()) * [1e-9, 1e-3, 1.0, 7e6][k % 4];
            assert_eq!(bits(&qmul(&a, &b)), bits(&(a * b)));
            assert_eq!(bits(&qmul(&b, &a)), bits(&(b * a)));
            assert_eq!(bits(&qmul_conj(&a, &b)), bits(&(a * b.inverse())));
            assert_eq!(bits(&qmul_conj(&b, &a)), bits(&(b * a.inverse())));
            assert_eq!(qrotate(&a, &v).map(f64::to_bits), (a * v).map(f64::to_bits));
            assert_eq!(qrotate(&b, &v).map(f64::to_bits), (b * v).map(f64::to_bits));
        }
    }
}
