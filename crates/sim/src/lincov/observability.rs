//! The paper's §3.5 observability as numbers, from the filter's own
//! covariance over the run (the gain sequence's P, `gains`): per state its
//! steady 1σ and the time after which its 1σ stays within 10 % of its
//! steady-window maximum (its convergence time), and the least observable
//! combinations: the eigenvectors of the final P scaled by the initial one,
//! `P0^{-1/2} P P0^{-1/2}`, with the largest eigenvalues (the fraction of
//! the initial variance left along them).

use super::Pass;
use crate::scenario::Scenario;
use nadir_fsw::kf::idx;
use serde::Serialize;

/// One filter state.
#[derive(Clone, Debug, Serialize)]
pub struct StateConvergence {
    /// The flight software's name (`att_yaw_rad`, …).
    pub state: &'static str,
    /// Its initial 1σ (P0), SI.
    pub sigma0: f64,
    /// Largest 1σ over the steady window, SI.
    pub steady_sigma_max: f64,
    /// Mean 1σ over the steady window, SI.
    pub steady_sigma_mean: f64,
    /// Time after which 1σ stays ≤ 1.1 × `steady_sigma_max`, s (None: never before the end).
    pub converged_after_s: Option<f64>,
}

/// A weakly observable combination.
#[derive(Clone, Debug, Serialize)]
pub struct WeakCombination {
    /// Fraction of the initial variance left along it at the end.
    pub remaining_variance_fraction: f64,
    /// The combination's largest weights (state, weight), on P0-scaled states.
    pub combination: Vec<(&'static str, f64)>,
}

/// The observability numbers.
#[derive(Clone, Debug, Serialize)]
pub struct Observability {
    /// Per filter state.
    pub states: Vec<StateConvergence>,
    /// The three least observable combinations.
    pub weakest: Vec<WeakCombination>,
}

/// The numbers of `pass` over `scn`'s steady window.
pub fn of(scn: &Scenario, pass: &Pass) -> Observability {
    let t_ss = scn.steady_state_start_ns as f64 * 1e-9;
    let p0 = scn.fsw.filter.p0_sigma;
    let states = (0..idx::N)
        .map(|i| {
            let window: Vec<f64> = pass
                .filter_sigma
                .iter()
                .filter(|(t, _)| *t >= t_ss)
                .map(|(_, s)| s[i])
                .collect();
            let max = window.iter().copied().fold(0.0, f64::max);
            let mean = window.iter().sum::<f64>() / window.len().max(1) as f64;
            let last_above = pass
                .filter_sigma
                .iter()
                .rev()
                .find(|(_, s)| s[i] > 1.1 * max)
                .map(|(t, _)| *t);
            let first = pass.filter_sigma.first().map_or(0.0, |r| r.0);
            StateConvergence {
                state: idx::NAMES[i],
                sigma0: p0[i],
                steady_sigma_max: max,
                steady_sigma_mean: mean,
                converged_after_s: match last_above {
                    None => Some(first),
                    Some(t) if t < t_ss => Some(t),
                    Some(_) => None,
                },
            }
        })
        .collect();
    let n = nalgebra::DMatrix::from_fn(idx::N, idx::N, |i, j| {
        pass.filter_p_end[(i, j)] / (p0[i] * p0[j])
    });
    let eig = nalgebra::SymmetricEigen::new(n);
    let mut order: Vec<usize> = (0..idx::N).collect();
    order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    let weakest = order
        .iter()
        .take(3)
        .map(|&k| {
            let v = eig.eigenvectors.column(k);
            let mut w: Vec<(&'static str, f64)> =
                (0..idx::N).map(|i| (idx::NAMES[i], v[i])).collect();
            w.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()));
            w.retain(|x| x.1.abs() >= 0.1);
            WeakCombination {
                remaining_variance_fraction: eig.eigenvalues[k],
                combination: w,
            }
        })
        .collect();
    Observability { states, weakest }
}
