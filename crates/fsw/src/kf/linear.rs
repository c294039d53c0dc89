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
