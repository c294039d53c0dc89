//! Generic linear Kalman-filter steps (any state size), used by the attitude
//! filter and tested on their own against filterpy (`val_filterpy_linear_kf`).
//!
//! * [`predict`]: `x ← Φ x`, `P ← Φ P Φᵀ + Q`, symmetrised.
//! * [`update_scalar`]: one scalar measurement `z = z_nom + hᵀx + v`, `v ~ N(0, r)`, in Joseph
//!   form `P⁺ = (I − k hᵀ) P (I − k hᵀ)ᵀ + r k kᵀ`, written out in O(n²) as
//!   `P − k (Ph)ᵀ − (Ph) kᵀ + (hᵀPh + r) k kᵀ` (valid for any gain, hence robust to round-off
//!   in k), then symmetrised. Independent measurements applied one after the other equal the
//!   batch update with a diagonal R.

use nalgebra::{SMatrix, SVector};

/// Outcome of a scalar update.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ScalarUpdate {
    /// Innovation z − ẑ.
    pub innovation: f64,
    /// Innovation variance hᵀPh + r.
    pub s: f64,
}

/// Time update: `x ← Φ x`, `P ← Φ P Φᵀ + Q`.
pub fn predict<const N: usize>(
    x: &mut SVector<f64, N>,
    p: &mut SMatrix<f64, N, N>,
    phi: &SMatrix<f64, N, N>,
    q: &SMatrix<f64, N, N>,
) {
    *x = phi * *x;
    let pp = phi * *p * phi.transpose() + q;
    *p = (pp + pp.transpose()) * 0.5;
}

/// Joseph-form scalar measurement update. Returns `None` (and changes nothing)
/// when the innovation variance is not positive and finite.
pub fn update_scalar<const N: usize>(
    x: &mut SVector<f64, N>,
    p: &mut SMatrix<f64, N, N>,
    h: &SVector<f64, N>,
    z: f64,
    z_nom: f64,
    r: f64,
) -> Option<ScalarUpdate> {
    let ph = *p * h;
    let s = h.dot(&ph) + r;
    if !(s > 0.0 && s.is_finite()) {
        return None;
    }
    let innovation = z - z_nom - h.dot(x);
    let k = ph / s;
    *x += k * innovation;
    let kpht = k * ph.transpose();
    let pn = *p - kpht - kpht.transpose() + (k * k.transpose()) * s;
    *p = (pn + pn.transpose()) * 0.5;
    Some(ScalarUpdate { innovation, s })
}

/// Normalised innovation squared of a 2-D measurement with innovation `nu`
/// and covariance `s` (2×2). `None` if `s` is singular.
pub fn nis2(nu: [f64; 2], s: [[f64; 2]; 2]) -> Option<f64> {
    let det = s[0][0] * s[1][1] - s[0][1] * s[1][0];
    if !(det > 0.0 && det.is_finite()) {
        return None;
    }
    let a = (s[1][1] * nu[0] * nu[0] - (s[0][1] + s[1][0]) * nu[0] * nu[1]
        + s[0][0] * nu[1] * nu[1])
        / det;
    Some(a)
}

/// [`update_scalar`] for a measurement row `h` with at most `M` non-zeros (`h_idx`, `h_val`),
/// for a symmetric `P`. The Joseph form `P − k uᵀ − u kᵀ + s k kᵀ` (`u = P h`, `s = hᵀu + r`,
/// `k = u/s`) is evaluated as the symmetric rank-2 update
/// `P − (k bᵀ + b kᵀ)` with `b = u − (s/2) k` (algebraically identical for any gain k, so still
/// the Joseph form). Entry (i, j) is `P_ij − (k_i b_j + b_i k_j)`, formed on the upper triangle
/// (in row pairs, a fixed pattern the compiler unrolls into 2-wide operations) and mirrored, so
/// `P` stays exactly symmetric. Equal to the dense form up to round-off (test: `sparse_update_matches_dense`).
#[inline(always)]
pub fn update_scalar_sparse<const N: usize, const M: usize>(
    x: &mut SVector<f64, N>,
    p: &mut SMatrix<f64, N, N>,
    h_idx: [usize; M],
    h_val: [f64; M],
    z: f64,
    z_nom: f64,
    r: f64,
) -> Option<ScalarUpdate> {
    let xs = &mut x.data.0[0];
    let pd = &mut p.data.0;
    let mut u = [0.0f64; N];
    let mut hx = 0.0;
    for m in 0..M {
        let (j, v) = (h_idx[m], h_val[m]);
        hx += v * xs[j];
        // P symmetric: column j (contiguous, column-major) equals row j.
        for (e, c) in u.iter_mut().zip(&pd[j]) {
            *e += v * c;
        }
    }
    let mut s = r;
    for m in 0..M {
        s += h_val[m] * u[h_idx[m]];
    }
    if !(s > 0.0 && s.is_finite()) {
        return None;
    }
    let innovation = z - z_nom - hx;
    let half_s = 0.5 * s;
    let mut k = [0.0f64; N];
    let mut b = [0.0f64; N];
    for i in 0..N {
        k[i] = u[i] / s;
        b[i] = u[i] - half_s * k[i];
        xs[i] += k[i] * innovation;
    }
    // Upper triangle in row pairs, then mirrored (as in `update_two_scalars_sparse`).
    for (j, col) in pd.iter_mut().enumerate() {
        let (kj, bj) = (k[j], b[j]);
        for i0 in (0..N - 1).step_by(2) {
            if i0 <= j {
                for i in i0..i0 + 2 {
                    col[i] -= k[i] * bj + b[i] * kj;
                }
            }
        }
        if N % 2 == 1 && j == N - 1 {
            col[N - 1] -= k[N - 1] * bj + b[N - 1] * kj;
        }
    }
    for j in 1..N {
        for i in 0..j {
            pd[i][j] = pd[j][i];
        }
    }
    Some(ScalarUpdate { innovation, s })
}

/// Two independent scalar measurements (rows `h_idx[m]`, `h_val[m]` with at most `M` non-zeros
/// each, noises `r[m]`) applied one after the other, exactly as two calls of
/// [`update_scalar_sparse`] (the second sees the state and covariance after the first; a
/// measurement with a non-positive innovation variance is skipped and reported `None`), but with
/// the covariance written once: `P₂ = P − (k₁b₁ᵀ + b₁k₁ᵀ) − (k₂b₂ᵀ + b₂k₂ᵀ)`, where the second
/// update's `u₂ = P₁h₂ = P h₂ − k₁(b₁·h₂) − b₁(k₁·h₂)` is formed without building `P₁`. Each
/// step is the Joseph form, evaluated on the upper triangle and mirrored, so `P` stays exactly
/// symmetric. Equal to the sequential dense updates up to round-off (test:
/// `paired_update_matches_sequential_dense`).
#[inline]
pub fn update_two_scalars_sparse<const N: usize, const M: usize>(
    x: &mut SVector<f64, N>,
    p: &mut SMatrix<f64, N, N>,
    h_idx: [[usize; M]; 2],
    h_val: [[f64; M]; 2],
    z: [f64; 2],
    z_nom: [f64; 2],
    r: [f64; 2],
) -> [Option<ScalarUpdate>; 2] {
    let xs = &mut x.data.0[0];
    let pd = &mut p.data.0;
    let mut out = [None, None];
    // Step n: its gain k and Joseph vector b (zero for a skipped step), built by value, so they
    // need no zero fill (a 384-byte memset per call when they were one zeroed array).
    let mut step = |n: usize, prev: &[[f64; N]; 2]| -> [[f64; N]; 2] {
        let (hi, hv) = (&h_idx[n], &h_val[n]);
        let mut u = [0.0f64; N];
        let mut hx = 0.0;
        for m in 0..M {
            let (j, v) = (hi[m], hv[m]);
            hx += v * xs[j];
            // P symmetric: column j (contiguous, column-major) equals row j.
            for (e, c) in u.iter_mut().zip(&pd[j]) {
                *e += v * c;
            }
        }
        if n == 1 {
            // u₂ = (P − k₁b₁ᵀ − b₁k₁ᵀ) h₂.
            let [k1, b1] = prev;
            let (mut bh, mut kh) = (0.0, 0.0);
            for m in 0..M {
                bh += hv[m] * b1[hi[m]];
                kh += hv[m] * k1[hi[m]];
            }
            for i in 0..N {
                u[i] -= k1[i] * bh + b1[i] * kh;
            }
        }
        let mut s = r[n];
        for m in 0..M {
            s += hv[m] * u[hi[m]];
        }
        if !(s > 0.0 && s.is_finite()) {
            return [[0.0; N]; 2];
        }
        let innovation = z[n] - z_nom[n] - hx;
        let half_s = 0.5 * s;
        let k: [f64; N] = core::array::from_fn(|i| u[i] / s);
        let b: [f64; N] = core::array::from_fn(|i| u[i] - half_s * k[i]);
        for i in 0..N {
            xs[i] += k[i] * innovation;
        }
        out[n] = Some(ScalarUpdate { innovation, s });
        [k, b]
    };
    let kb0 = step(0, &[[0.0; N]; 2]);
    let kb1 = step(1, &kb0);
    let kb = [kb0, kb1];
    let [[k1, b1], [k2, b2]] = &kb;
    // Upper triangle of each column in row pairs (rows 0..=j, plus row j+1 for even j, which
    // the mirror overwrites), a fixed pattern the compiler unrolls into 2-wide operations.
    for (j, col) in pd.iter_mut().enumerate() {
        let (k1j, b1j, k2j, b2j) = (k1[j], b1[j], k2[j], b2[j]);
        for i0 in (0..N - 1).step_by(2) {
            if i0 <= j {
                for i in i0..i0 + 2 {
                    col[i] -= (k1[i] * b1j + b1[i] * k1j) + (k2[i] * b2j + b2[i] * k2j);
                }
            }
        }
        if N % 2 == 1 && j == N - 1 {
            let i = N - 1;
            col[i] -= (k1[i] * b1j + b1[i] * k1j) + (k2[i] * b2j + b2[i] * k2j);
        }
    }
    for j in 1..N {
        for i in 0..j {
            pd[i][j] = pd[j][i];
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fixed, well-conditioned, symmetric test covariance and state.
    fn test_state<const N: usize>() -> (SVector<f64, N>, SMatrix<f64, N, N>) {
        let mut p = SMatrix::<f64, N, N>::zeros();
        for i in 0..N {
            for j in 0..N {
                p[(i, j)] = 1e-3 * (((i * 5 + j * 7) % 13) as f64 - 6.0)
                    / (1.0 + (i as f64 - j as f64).abs());
            }
            p[(i, i)] += 1.0 + i as f64 * 0.1;
        }
        let x0 = SVector::<f64, N>::from_fn(|i, _| 0.01 * i as f64);
        (x0, (p + p.transpose()) * 0.5)
    }

    #[test]
    fn sparse_update_matches_dense() {
        const N: usize = 12;
        let (x0, p0) = test_state::<N>();
        let mut h = SVector::<f64, N>::zeros();
        h[1] = 1.0;
        h[10] = 0.7;
        let (mut xd, mut pd) = (x0, p0);
        let (mut xs, mut ps) = (x0, p0);
        let ud = update_scalar(&mut xd, &mut pd, &h, 0.3, 0.05, 0.2).unwrap();
        let us =
            update_scalar_sparse(&mut xs, &mut ps, [1, 10], [1.0, 0.7], 0.3, 0.05, 0.2).unwrap();
        assert!((ud.innovation - us.innovation).abs() < 1e-15 && (ud.s - us.s).abs() < 1e-15);
        assert!((xd - xs).abs().max() < 1e-15, "x");
        assert!((pd - ps).abs().max() < 1e-14, "P");
        assert_eq!(ps, ps.transpose(), "exactly symmetric");
    }

    #[test]
    fn paired_update_matches_sequential_dense() {
        const N: usize = 12;
        let (x0, p0) = test_state::<N>();
        let (mut h0, mut h1) = (SVector::<f64, N>::zeros(), SVector::<f64, N>::zeros());
        h0[0] = 1.0;
        h0[8] = 1.0;
        h1[1] = 1.0;
        h1[10] = 0.7;
        let (z, zn, r) = ([0.3, -0.2], [0.05, 0.01], [0.2, 0.1]);
        let (mut xd, mut pd) = (x0, p0);
        let ud = [
            update_scalar(&mut xd, &mut pd, &h0, z[0], zn[0], r[0]).unwrap(),
            update_scalar(&mut xd, &mut pd, &h1, z[1], zn[1], r[1]).unwrap(),
        ];
        let (mut xs, mut ps) = (x0, p0);
        let us = update_two_scalars_sparse(
            &mut xs,
            &mut ps,
            [[0, 8], [1, 10]],
            [[1.0, 1.0], [1.0, 0.7]],
            z,
            zn,
            r,
        );
        for m in 0..2 {
            let u = us[m].unwrap();
            assert!(
                (ud[m].innovation - u.innovation).abs() < 1e-15,
                "innovation {m}"
            );
            assert!((ud[m].s - u.s).abs() < 1e-15, "s {m}");
        }
        assert!((xd - xs).abs().max() < 1e-15, "x");
        assert!((pd - ps).abs().max() < 1e-14, "P");
        assert_eq!(ps, ps.transpose(), "exactly symmetric");
        // A skipped first measurement (r making s ≤ 0) leaves the second as a single update.
        let (mut x1, mut p1) = (x0, p0);
        update_scalar(&mut x1, &mut p1, &h1, z[1], zn[1], r[1]).unwrap();
        let (mut x2, mut p2) = (x0, p0);
        let us = update_two_scalars_sparse(
            &mut x2,
            &mut p2,
            [[0, 8], [1, 10]],
            [[1.0, 1.0], [1.0, 0.7]],
            z,
            zn,
            [-10.0, r[1]],
        );
        assert!(us[0].is_none() && us[1].is_some());
        assert!((x1 - x2).abs().max() < 1e-15 && (p1 - p2).abs().max() < 1e-14);
        // Odd state size (the triangle is done in row pairs).
        let p5 = SMatrix::<f64, 5, 5>::from_fn(|i, j| p0[(i, j)]);
        let x5 = SVector::<f64, 5>::from_fn(|i, _| x0[i]);
        let (mut h5a, mut h5b) = (SVector::<f64, 5>::zeros(), SVector::<f64, 5>::zeros());
        h5a[0] = 1.0;
        h5a[4] = 1.0;
        h5b[1] = 1.0;
        h5b[3] = 0.7;
        let (mut xd, mut pd) = (x5, p5);
        update_scalar(&mut xd, &mut pd, &h5a, z[0], zn[0], r[0]).unwrap();
        update_scalar(&mut xd, &mut pd, &h5b, z[1], zn[1], r[1]).unwrap();
        let (mut xs, mut ps) = (x5, p5);
        update_two_scalars_sparse(
            &mut xs,
            &mut ps,
            [[0, 4], [1, 3]],
            [[1.0, 1.0], [1.0, 0.7]],
            z,
            zn,
            r,
        );
        assert!((xd - xs).abs().max() < 1e-15 && (pd - ps).abs().max() < 1e-14);
        assert_eq!(ps, ps.transpose());
    }
}
