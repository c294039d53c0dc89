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
/// `k = u/s`) is evaluated as the symmetric rank-2 update `P − (k bᵀ + b kᵀ)` with
/// `b = u − (s/2) k` (algebraically identical for any gain k, so still the Joseph form). Entry
/// (i, j) is `P_ij − (k_i b_j + b_i k_j)`, the same bits as entry (j, i), so `P` stays exactly
/// symmetric without a separate mirror pass, and every column is a fixed-length (vectorised)
/// loop. Equal to the dense form up to round-off (test: `sparse_update_matches_dense`).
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
    for (col, (kj, bj)) in pd.iter_mut().zip(k.iter().zip(&b)) {
        for (e, (ki, bi)) in col.iter_mut().zip(k.iter().zip(&b)) {
            *e -= ki * bj + bi * kj;
        }
    }
    Some(ScalarUpdate { innovation, s })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sparse_update_matches_dense() {
        const N: usize = 12;
        let mut p = SMatrix::<f64, N, N>::zeros();
        for i in 0..N {
            for j in 0..N {
                p[(i, j)] = 1e-3 * (((i * 5 + j * 7) % 13) as f64 - 6.0)
                    / (1.0 + (i as f64 - j as f64).abs());
            }
            p[(i, i)] += 1.0 + i as f64 * 0.1;
        }
        let p0 = (p + p.transpose()) * 0.5;
        let x0 = SVector::<f64, N>::from_fn(|i, _| 0.01 * i as f64);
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
    }
}
