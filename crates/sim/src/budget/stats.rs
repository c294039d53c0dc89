//! The budget's statistics: mixed (time × runs) mean and σ with a bootstrap
//! interval over runs, and the ensemble's order-statistic interval of a
//! 99.73 % quantile (docs/model.md#budget); the bootstrap and the order
//! statistics are the shared ones of [`crate::stats`].

use super::RunIndex;
use crate::stats;
use nadir_truth::rng::RngStreams;
use serde::Serialize;

/// The statistics of one index on one axis over a variant's runs, deg.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Mixed {
    /// Pooled mean of all samples of all runs.
    pub mean: f64,
    /// Pooled standard deviation.
    pub sigma: f64,
    /// |mean| + 3σ.
    pub index_9973: f64,
    /// 95 % bootstrap interval of `index_9973` over runs (None below 3 runs
    /// and for the sum).
    pub index_9973_ci95: Option<[f64; 2]>,
    /// Mean over runs of the per-run temporal p99.73 of |·|.
    pub ensemble_p9973_mean: Option<f64>,
    /// Largest per-run p99.73.
    pub ensemble_p9973_max: Option<f64>,
    /// Distribution-free one-sided 95 % confidence bounds [lower, upper] of
    /// the 99.73 % quantile over runs of the per-run p99.73 (order
    /// statistics); the upper bound is `None` until there are enough runs
    /// (1,109: then it is the maximum, Wilks).
    pub ensemble_q9973_bounds95: Option<[Option<f64>; 2]>,
}

impl Mixed {
    /// The handbook's sum: a mean and a σ, nothing sampled.
    pub fn summed(mean: f64, sigma: f64) -> Mixed {
        Mixed {
            mean,
            sigma,
            index_9973: mean.abs() + 3.0 * sigma,
            index_9973_ci95: None,
            ensemble_p9973_mean: None,
            ensemble_p9973_max: None,
            ensemble_q9973_bounds95: None,
        }
    }
}

/// Pooled (mean, σ) of runs' (n, mean, rms).
fn pooled(runs: &[&RunIndex]) -> (f64, f64) {
    let n: f64 = runs.iter().map(|r| r.n as f64).sum();
    if n == 0.0 {
        return (f64::NAN, f64::NAN);
    }
    // Weights n_i / n, so that one run's pooled mean is its mean bit for bit
    // (n·μ/n is not always μ in floating point).
    let m = runs.iter().map(|r| r.n as f64 / n * r.mean).sum::<f64>();
    let ms = runs
        .iter()
        .map(|r| r.n as f64 / n * r.rms * r.rms)
        .sum::<f64>();
    (m, (ms - m * m).max(0.0).sqrt())
}

/// The statistics of `runs` (finite ones only); `tag` names the bootstrap's
/// stream of `seed`, so that the intervals are reproducible.
pub fn mixed(runs: &[RunIndex], seed: u64, tag: &str) -> Mixed {
    let ok: Vec<&RunIndex> = runs.iter().filter(|r| usable(r)).collect();
    let (mean, sigma) = pooled(&ok);
    let index = mean.abs() + 3.0 * sigma;
    let ci = if ok.len() >= 3 {
        let mut s = RngStreams::new(seed).stream(&format!("budget/bootstrap/{tag}"));
        let runs: Vec<RunIndex> = ok.iter().map(|r| **r).collect();
        stats::bootstrap_ci95(&runs, &mut s, |pick| {
            let (m, sd) = pooled(pick);
            m.abs() + 3.0 * sd
        })
    } else {
        None
    };
    let mut p: Vec<f64> = ok
        .iter()
        .map(|r| r.p9973)
        .filter(|x| x.is_finite())
        .collect();
    p.sort_by(f64::total_cmp);
    Mixed {
        mean,
        sigma,
        index_9973: index,
        index_9973_ci95: ci,
        ensemble_p9973_mean: (!p.is_empty()).then(|| p.iter().sum::<f64>() / p.len() as f64),
        ensemble_p9973_max: p.last().copied(),
        ensemble_q9973_bounds95: order_ci_9973(&p),
    }
}

/// Whether a run's index has samples and finite moments.
fn usable(r: &RunIndex) -> bool {
    r.n > 0 && r.mean.is_finite() && r.rms.is_finite()
}

/// A group's contribution over the nominal floor, from the two variants'
/// (mean, σ): [μ_g, σ_g, |μ_g| + 3σ_g] with μ_g = μ − μ_floor and σ_g² =
/// σ² − σ_floor² (0 when sampling makes it negative).
pub fn contribution(group: (f64, f64), floor: (f64, f64)) -> [f64; 3] {
    let mu = group.0 - floor.0;
    let sd = (group.1 * group.1 - floor.1 * floor.1).max(0.0).sqrt();
    [mu, sd, mu.abs() + 3.0 * sd]
}

/// The 95 % bootstrap interval of a group's contribution |μ_g| + 3σ_g:
/// run i of the group and run i of the nominal variant fly the same seed
/// (common random numbers), so they are resampled together, as pairs
/// (stream `budget/bootstrap/contribution/<tag>` of `seed`). Pairs with an
/// unusable side are dropped; None below 3 pairs.
pub fn contribution_ci95(
    group: &[RunIndex],
    floor: &[RunIndex],
    seed: u64,
    tag: &str,
) -> Option<[f64; 2]> {
    let pairs: Vec<(&RunIndex, &RunIndex)> = group
        .iter()
        .zip(floor)
        .filter(|(g, f)| usable(g) && usable(f))
        .collect();
    if pairs.len() < 3 {
        return None;
    }
    let mut s = RngStreams::new(seed).stream(&format!("budget/bootstrap/contribution/{tag}"));
    stats::bootstrap_ci95(&pairs, &mut s, |pick| {
        let g: Vec<&RunIndex> = pick.iter().map(|p| p.0).collect();
        let f: Vec<&RunIndex> = pick.iter().map(|p| p.1).collect();
        contribution(pooled(&g), pooled(&f))[2]
    })
}

/// Distribution-free one-sided 95 % confidence bounds [x_(l), x_(u)] of the
/// 0.9973 quantile from sorted samples ([`crate::stats::order_bounds`]): the
/// upper one needs N ≥ 1109 runs and is then the maximum (Wilks).
pub fn order_ci_9973(sorted: &[f64]) -> Option<[Option<f64>; 2]> {
    stats::order_bounds(sorted, super::PROBABILITY, stats::CONFIDENCE)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Wilks: the maximum of N runs bounds the 99.73 % quantile at 95 %
    /// confidence once 1 − 0.9973^N ≥ 0.95, i.e. N ≥ 1109 (the budget's
    /// wrapper of the shared order statistics).
    #[test]
    fn wilks_upper_end_appears_at_1109_runs() {
        let x = |n: usize| (0..n).map(|i| i as f64).collect::<Vec<_>>();
        assert_eq!(order_ci_9973(&x(1108)).unwrap()[1], None);
        assert_eq!(order_ci_9973(&x(1109)).unwrap()[1], Some(1108.0));
        // 50 runs: a lower end only.
        let c = order_ci_9973(&x(50)).unwrap();
        assert!(c[0].is_some() && c[1].is_none());
    }

    /// Pooling two runs of equal size: mean of means, and σ² = mean of
    /// (rms²) − mean².
    #[test]
    fn pooled_mixed_statistics_closed_form() {
        let a = RunIndex {
            n: 100,
            mean: 1.0,
            rms: 2.0,
            p9973: 5.0,
        };
        let b = RunIndex {
            n: 100,
            mean: 3.0,
            rms: 4.0,
            p9973: 9.0,
        };
        let m = mixed(&[a, b], 1, "t");
        assert!((m.mean - 2.0).abs() < 1e-12);
        assert!((m.sigma - (10.0f64 - 4.0).sqrt()).abs() < 1e-12);
        assert!((m.index_9973 - (2.0 + 3.0 * 6f64.sqrt())).abs() < 1e-12);
        assert_eq!(m.ensemble_p9973_max, Some(9.0));
    }

    /// Pairs resampled together: a group that shifts every run's mean by
    /// 0.05 and keeps its σ contributes exactly 0.05 in every resample, so
    /// the interval is a point; resampled apart, the runs' spread would
    /// widen it. Below 3 pairs there is none.
    #[test]
    fn the_contribution_interval_resamples_runs_in_pairs() {
        let floor: Vec<RunIndex> = (0..8)
            .map(|i| RunIndex {
                n: 1000,
                mean: 0.01 * i as f64,
                rms: 0.02 + 0.01 * i as f64,
                p9973: 0.0,
            })
            .collect();
        let bias = 0.05;
        let group: Vec<RunIndex> = floor
            .iter()
            .map(|f| RunIndex {
                mean: f.mean + bias,
                rms: (f.rms * f.rms - f.mean * f.mean + (f.mean + bias).powi(2)).sqrt(),
                ..*f
            })
            .collect();
        let point = contribution(pooled_of(&group), pooled_of(&floor));
        assert!(
            (point[0] - bias).abs() < 1e-12 && point[1] < 1e-6,
            "{point:?}"
        );
        let [lo, hi] = contribution_ci95(&group, &floor, 7, "g/AKE/roll_x").unwrap();
        assert!(
            (lo - bias).abs() < 1e-6 && (hi - bias).abs() < 1e-6,
            "[{lo}, {hi}]"
        );
        assert_eq!(contribution_ci95(&group[..2], &floor[..2], 7, "t"), None);
    }

    fn pooled_of(runs: &[RunIndex]) -> (f64, f64) {
        pooled(&runs.iter().collect::<Vec<_>>())
    }
}
