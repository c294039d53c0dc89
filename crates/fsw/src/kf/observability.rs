//! Observability of the filter model (paper §3.5).
//!
//! The discrete observability matrix `O = [H; HΦ; HΦ²; …; HΦ^(K−1)]` is built for
//! `K` steps of `T/K` over one nominal orbit `T = 2π/ω0`, with `H` the ES roll and pitch rows,
//! optionally the DSS yaw row (`ψ`), and — when SPS is available — the SPS-derived ω0E
//! pseudo-measurement (with SPS the kinematics do not involve ω0E, see [`crate::kf`]). Columns are scaled to unit norm (states have very
//! different units), and the rank and the null space come from the eigen-decomposition of
//! `OᵀO`: eigenvalues below `1e-12 ×` the largest are unobservable directions, reported in the
//! original (unscaled) state coordinates, normalised.
//!
//! Expected (paper §3.5, Bryson & Kortüm 1971): fully observable with yaw; without yaw one
//! direction is unobservable, the roll drift b_x together with yaw ψ = b_x/ω0.
//! Test: `observability_roll_drift_unobservable_without_yaw`.

use super::model::transition;
use super::{idx, Mat12, Vec12};
use nalgebra::SymmetricEigen;

/// Rank and unobservable directions.
#[derive(Clone, Copy, Debug)]
pub struct ObservabilityReport {
    /// Rank of the (scaled) observability matrix.
    pub rank: usize,
    /// Number of unobservable directions (`N − rank`).
    pub n_unobservable: usize,
    /// Unobservable directions (first `n_unobservable` are valid), unit norm, state coordinates.
    pub directions: [[f64; idx::N]; idx::N],
    /// Eigenvalues of the scaled `OᵀO`, ascending.
    pub eigenvalues: [f64; idx::N],
}

/// Observability of the 12-state model with or without the DSS yaw measurement.
pub fn observability(omega0_rad_s: f64, with_yaw: bool, sps_denied: bool) -> ObservabilityReport {
    const K: usize = 48;
    let period = 2.0 * core::f64::consts::PI / omega0_rad_s;
    let phi = transition(omega0_rad_s, period / K as f64, sps_denied);
    let mut rows: [Vec12; 4] = [Vec12::zeros(); 4];
    rows[0][idx::ATT.start] = 1.0;
    rows[0][idx::ES_ROLL.start] = 1.0;
    rows[1][idx::ATT.start + 1] = 1.0;
    rows[1][idx::ES_PITCH.start] = 1.0;
    let mut n_rows = 2;
    if with_yaw {
        rows[n_rows][idx::ATT.start + 2] = 1.0;
        n_rows += 1;
    }
    if !sps_denied {
        rows[n_rows][idx::OMEGA0E.start] = 1.0;
        n_rows += 1;
    }
    // Accumulate OᵀO = Σ_k (Φ^k)ᵀ Hᵀ H Φ^k without storing O; Hk = H Φ^k.
    let mut hk = rows;
    let mut oto = Mat12::zeros();
    for _ in 0..K {
        for r in hk.iter().take(n_rows) {
            oto += r * r.transpose();
        }
        for r in hk.iter_mut().take(n_rows) {
            *r = phi.transpose() * *r;
        }
    }
    // Column scaling: D = diag(1/‖col‖); scaled = D OᵀO D.
    let mut d = Vec12::zeros();
    for i in 0..idx::N {
        let c = oto[(i, i)];
        d[i] = if c > 0.0 { 1.0 / crate::sqrt(c) } else { 1.0 };
    }
    let mut scaled = oto;
    for i in 0..idx::N {
        for j in 0..idx::N {
            scaled[(i, j)] *= d[i] * d[j];
        }
    }
    let eig = SymmetricEigen::new(scaled);
    let mut order = [0usize; idx::N];
    for (i, o) in order.iter_mut().enumerate() {
        *o = i;
    }
    order.sort_unstable_by(|&a, &b| {
        eig.eigenvalues[a]
            .partial_cmp(&eig.eigenvalues[b])
            .unwrap_or(core::cmp::Ordering::Equal)
    });
    let max_ev = eig.eigenvalues.iter().fold(0.0f64, |m, v| m.max(*v));
    let mut report = ObservabilityReport {
        rank: 0,
        n_unobservable: 0,
        directions: [[0.0; idx::N]; idx::N],
        eigenvalues: [0.0; idx::N],
    };
    for (k, &i) in order.iter().enumerate() {
        report.eigenvalues[k] = eig.eigenvalues[i];
        if eig.eigenvalues[i] < 1e-12 * max_ev {
            // Back to state coordinates: x = D y.
            let mut v = Vec12::zeros();
            for j in 0..idx::N {
                v[j] = eig.eigenvectors[(j, i)] * d[j];
            }
            let n = v.norm();
            if n > 0.0 {
                v /= n;
            }
            for j in 0..idx::N {
                report.directions[report.n_unobservable][j] = v[j];
            }
            report.n_unobservable += 1;
        }
    }
    report.rank = idx::N - report.n_unobservable;
    report
}

#[cfg(test)]
mod tests {
    use super::*;

    const W0: f64 = 2.0 * core::f64::consts::PI / 6080.929;

    #[test]
    fn observability_roll_drift_unobservable_without_yaw() {
        let with = observability(W0, true, false);
        assert_eq!(
            with.rank, 12,
            "with DSS yaw the model is fully observable: {:?}",
            with.eigenvalues
        );
        let without = observability(W0, false, false);
        assert_eq!(
            without.rank, 11,
            "without yaw exactly one direction is unobservable: {:?}",
            without.eigenvalues
        );
        let v = without.directions[0];
        // The direction is (b_x, ψ) with ψ = b_x / ω0; everything else ~0.
        let bx = v[idx::DRIFT.start];
        let psi = v[idx::ATT.start + 2];
        assert!(bx.abs() > 1e-6, "roll drift takes part: {v:?}");
        assert!(
            (psi - bx / W0).abs() < 1e-6 * psi.abs().max(1.0),
            "ψ = b_x/ω0: {v:?}"
        );
        for (j, c) in v.iter().enumerate() {
            if j != idx::DRIFT.start && j != idx::ATT.start + 2 {
                assert!(c.abs() < 1e-6, "state {j} should not take part: {v:?}");
            }
        }
    }

    #[test]
    fn observability_denied_still_observable_with_yaw() {
        // SPS denied: ω0E is seen only through the ES pitch (θ' = … + ω0E).
        let r = observability(W0, true, true);
        assert_eq!(r.rank, 12, "{:?}", r.eigenvalues);
        let r = observability(W0, false, true);
        assert_eq!(r.rank, 11, "{:?}", r.eigenvalues);
    }
}
