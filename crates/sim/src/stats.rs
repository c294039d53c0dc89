//! Confidence intervals of statistics over runs, the one implementation that
//! `nadir mc` and `nadir budget` share (docs/model.md#confidence-intervals).
//!
//! - A mean over runs: Student-t, x̄ ± t_{(1+c)/2}(n − 1)·s/√n ([`mean_ci`]).
//! - A quantile over runs: distribution-free order statistics. With B ~
//!   Bin(N, p) the number of runs at or below the p-quantile q,
//!   P(x₍r₎ ≤ q) = P(B ≥ r), so ranks follow from the binomial CDF
//!   ([`order_bounds`] one-sided, [`order_interval`] two-sided). The maximum
//!   bounds q from above at confidence 1 − p^N (Wilks; J. M. Hanson and B. B.
//!   Beard, *Applying Monte Carlo Simulation to Launch Vehicle Design and
//!   Requirements Analysis*, NASA/TP-2010-216447): [`runs_for_upper_bound`],
//!   [`max_bounds_quantile`].
//! - A pass fraction k/n: Clopper–Pearson, the exact binomial interval from
//!   beta quantiles ([`clopper_pearson`]).
//! - Anything else over runs (a pooled mean, the budget's |μ| + 3σ): a
//!   percentile bootstrap over whole runs ([`bootstrap_ci95`]).
//!
//! All distribution functions rest on one function, the regularised
//! incomplete beta I_x(a, b) ([`beta_inc`]: the continued fraction of
//! W. H. Press et al., *Numerical Recipes*, §6.4, evaluated by the modified
//! Lentz method, with ln B(a, b) in Stirling form for large arguments
//! ([`ln_beta`]) and ln Γ by Lanczos' approximation), and every quantile is
//! found by bisection on it ([`beta_quantile`]): the binomial CDF is
//! P(B ≤ k) = I_{1−p}(N − k, k + 1), the Student-t tail ½·I_{ν/(ν+t²)}(ν/2, ½).
//! Relative accuracy about 1e-12 for parameters up to 10⁵ (the exponent
//! a ln x + b ln(1 − x) − ln B(a, b) sums terms of size a and b); checked
//! against scipy in `crates/sim/tests/val_stats.rs`.

use nadir_truth::rng::Stream;

/// Confidence level of every interval nadir reports.
pub const CONFIDENCE: f64 = 0.95;
/// Bootstrap resamples.
pub const BOOTSTRAP: usize = 1000;

/// ln Γ(x) for x > 0 (Lanczos, g = 7, 9 terms; relative error ~1e-15).
pub fn ln_gamma(x: f64) -> f64 {
    const G: f64 = 7.0;
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection: Γ(x) Γ(1 − x) = π / sin(πx).
        return (std::f64::consts::PI / (std::f64::consts::PI * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut s = C[0];
    for (i, c) in C.iter().enumerate().skip(1) {
        s += c / (x + i as f64);
    }
    let t = x + G + 0.5;
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + s.ln()
}

/// The Stirling correction ln Γ(x) − [(x − ½) ln x − x + ½ ln 2π], x ≥ 10
/// (asymptotic series; the first omitted term is below 3e-17 at x = 10).
fn stirling_correction(x: f64) -> f64 {
    const B: [f64; 7] = [
        1.0 / 12.0,
        -1.0 / 360.0,
        1.0 / 1260.0,
        -1.0 / 1680.0,
        1.0 / 1188.0,
        -691.0 / 360_360.0,
        1.0 / 156.0,
    ];
    let r2 = 1.0 / (x * x);
    B.iter().rev().fold(0.0, |acc, b| acc * r2 + b) / x
}

/// ln B(a, b) = ln Γ(a) + ln Γ(b) − ln Γ(a + b), a, b > 0, without the
/// cancellation of three large ln Γ for large arguments: with p ≤ q, the
/// Stirling forms of R's `lbeta` (R Core Team, nmath/lbeta.c) for p ≥ 10
/// and for q ≥ 10 > p.
pub fn ln_beta(a: f64, b: f64) -> f64 {
    const LN_SQRT_2PI: f64 = 0.918_938_533_204_672_8;
    let (p, q) = (a.min(b), a.max(b));
    let c = stirling_correction;
    if p >= 10.0 {
        let corr = c(p) + c(q) - c(p + q);
        -0.5 * q.ln()
            + LN_SQRT_2PI
            + corr
            + (p - 0.5) * (p / (p + q)).ln()
            + q * (-p / (p + q)).ln_1p()
    } else if q >= 10.0 {
        let corr = c(q) - c(p + q);
        ln_gamma(p) + corr + p - p * (p + q).ln() + (q - 0.5) * (-p / (p + q)).ln_1p()
    } else {
        ln_gamma(p) + ln_gamma(q) - ln_gamma(p + q)
    }
}

/// The continued fraction of I_x(a, b) (modified Lentz), converging fast for
/// x < (a + 1)/(a + b + 2); in O(√max(a, b)) terms.
fn beta_cf(a: f64, b: f64, x: f64) -> f64 {
    const TINY: f64 = 1e-300;
    const EPS: f64 = 2.0 * f64::EPSILON;
    let fix = |v: f64| if v.abs() < TINY { TINY } else { v };
    let (qab, qap, qam) = (a + b, a + 1.0, a - 1.0);
    let mut c = 1.0;
    let mut d = 1.0 / fix(1.0 - qab * x / qap);
    let mut h = d;
    for m in 1..100_000 {
        let m = m as f64;
        let m2 = 2.0 * m;
        let even = m * (b - m) * x / ((qam + m2) * (a + m2));
        d = 1.0 / fix(1.0 + even * d);
        c = fix(1.0 + even / c);
        h *= d * c;
        let odd = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2));
        d = 1.0 / fix(1.0 + odd * d);
        c = fix(1.0 + odd / c);
        let del = d * c;
        h *= del;
        if (del - 1.0).abs() < EPS {
            break;
        }
    }
    h
}

/// The regularised incomplete beta function I_x(a, b), a, b > 0, x ∈ [0, 1].
pub fn beta_inc(a: f64, b: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    let ln_front = a * x.ln() + b * (-x).ln_1p() - ln_beta(a, b);
    let front = ln_front.exp();
    if x < (a + 1.0) / (a + b + 2.0) {
        front * beta_cf(a, b, x) / a
    } else {
        1.0 - front * beta_cf(b, a, 1.0 - x) / b
    }
}

/// The x with I_x(a, b) = p, by bisection (I_x increases with x), to the
/// last bits of x.
pub fn beta_quantile(a: f64, b: f64, p: f64) -> f64 {
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for _ in 0..1100 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if beta_inc(a, b, mid) < p {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// P(B ≤ k) for B ~ Bin(n, p): I_{1−p}(n − k, k + 1); 0 for k < 0.
pub fn binomial_cdf(k: i64, n: u64, p: f64) -> f64 {
    if k < 0 {
        0.0
    } else if k as u64 >= n {
        1.0
    } else {
        let k = k as f64;
        beta_inc(n as f64 - k, k + 1.0, 1.0 - p)
    }
}

/// Clopper–Pearson interval of a binomial proportion at two-sided confidence
/// `conf`: k successes of n, [B⁻¹(α/2; k, n − k + 1), B⁻¹(1 − α/2; k + 1,
/// n − k)], 0 for k = 0 and 1 for k = n (each end then holds at 1 − α/2).
/// `None` for n = 0. Its one-sided lower bound at confidence c is the lower
/// end at two-sided 2c − 1 (`clopper_pearson(k, n, 0.90)[0]` at 95 %).
pub fn clopper_pearson(k: u64, n: u64, conf: f64) -> Option<[f64; 2]> {
    if n == 0 || k > n {
        return None;
    }
    let a = 0.5 * (1.0 - conf);
    let (kf, nf) = (k as f64, n as f64);
    let lo = if k == 0 {
        0.0
    } else {
        beta_quantile(kf, nf - kf + 1.0, a)
    };
    let hi = if k == n {
        1.0
    } else {
        beta_quantile(kf + 1.0, nf - kf, 1.0 - a)
    };
    Some([lo, hi])
}

/// The Student-t quantile t_p(ν), p ∈ (0, 1), ν > 0.
pub fn student_t_quantile(nu: f64, p: f64) -> f64 {
    if !(p > 0.0 && p < 1.0) {
        return f64::NAN;
    }
    if p == 0.5 {
        return 0.0;
    }
    // P(T > t) = ½ I_x(ν/2, ½) with x = ν/(ν + t²), t > 0; x is found as
    // y = 1 − x = t²/(ν + t²) from I_y(½, ν/2) = 1 − 2 P(T > t) where y is
    // small (large ν), so that t keeps its relative precision.
    let tail = p.min(1.0 - p);
    let y = beta_quantile(0.5, 0.5 * nu, 1.0 - 2.0 * tail);
    let t = if y < 0.5 {
        (nu * y / (1.0 - y)).sqrt()
    } else {
        let x = beta_quantile(0.5 * nu, 0.5, 2.0 * tail);
        (nu * (1.0 - x) / x).sqrt()
    };
    if p > 0.5 {
        t
    } else {
        -t
    }
}

/// Student-t interval of the mean of the finite values of `x` at confidence
/// `conf`: x̄ ± t_{(1+conf)/2}(n − 1)·s/√n. `None` below two values.
pub fn mean_ci(x: &[f64], conf: f64) -> Option<[f64; 2]> {
    let v: Vec<f64> = x.iter().copied().filter(|v| v.is_finite()).collect();
    let n = v.len();
    if n < 2 {
        return None;
    }
    let mean = v.iter().sum::<f64>() / n as f64;
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    let half = student_t_quantile((n - 1) as f64, 0.5 * (1.0 + conf)) * (var / n as f64).sqrt();
    Some([mean - half, mean + half])
}

/// P(B ≤ r − 1), B ~ Bin(n, p): the probability that the order statistic
/// x₍r₎ (1-based rank) lies at or above the p-quantile.
fn rank_cdf(r: usize, n: usize, p: f64) -> f64 {
    binomial_cdf(r as i64 - 1, n as u64, p)
}

/// The largest rank r ∈ 1..=n with `rank_cdf(r) ≤ a` (increasing in r).
fn last_rank_at_most(n: usize, p: f64, a: f64) -> Option<usize> {
    let (mut lo, mut hi) = (0usize, n); // invariant: ok(lo) (0 = none), !ok(hi + 1)
    if rank_cdf(n, n, p) <= a {
        return Some(n);
    }
    while hi - lo > 1 {
        let mid = (lo + hi) / 2;
        if rank_cdf(mid, n, p) <= a {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    (lo > 0).then_some(lo)
}

/// The smallest rank r ∈ 1..=n with `rank_cdf(r) ≥ a`.
fn first_rank_at_least(n: usize, p: f64, a: f64) -> Option<usize> {
    if rank_cdf(n, n, p) < a {
        return None;
    }
    let (mut lo, mut hi) = (0usize, n); // !ok(lo) (0 = none), ok(hi)
    while hi - lo > 1 {
        let mid = (lo + hi) / 2;
        if rank_cdf(mid, n, p) >= a {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Some(hi)
}

/// Distribution-free one-sided bounds [x₍l₎, x₍u₎] of the p-quantile from
/// sorted samples, each at confidence `conf`: l the largest rank with
/// P(B ≤ l − 1) ≤ 1 − conf, u the smallest with P(B ≤ u − 1) ≥ conf, B ~
/// Bin(N, p) (so P(q ≥ x₍l₎) ≥ conf and P(q ≤ x₍u₎) ≥ conf for a continuous
/// distribution). A bound is `None` where no such rank exists among N: the
/// upper one needs 1 − p^N ≥ conf ([`runs_for_upper_bound`]) and is then
/// first the maximum (Wilks). `None` without samples.
pub fn order_bounds(sorted: &[f64], p: f64, conf: f64) -> Option<[Option<f64>; 2]> {
    let n = sorted.len();
    if n == 0 {
        return None;
    }
    let lo = last_rank_at_most(n, p, 1.0 - conf).map(|r| sorted[r - 1]);
    let hi = first_rank_at_least(n, p, conf).map(|r| sorted[r - 1]);
    Some([lo, hi])
}

/// Distribution-free two-sided interval [x₍l₎, x₍u₎] of the p-quantile from
/// sorted samples with coverage P(l ≤ B ≤ u − 1) ≥ `conf`: equal tails of
/// (1 − conf)/2 where the runs allow; else the extreme sample on the short
/// side (the maximum for a high quantile) and the other end as close to the
/// quantile as the coverage allows. `None` where even [x₍1₎, x₍N₎] covers
/// less than `conf` (1 − p^N − (1 − p)^N < conf).
pub fn order_interval(sorted: &[f64], p: f64, conf: f64) -> Option<[f64; 2]> {
    let n = sorted.len();
    if n == 0 {
        return None;
    }
    let a = 0.5 * (1.0 - conf);
    let f = |r: usize| rank_cdf(r, n, p);
    let (l, u) = match (
        last_rank_at_most(n, p, a),
        first_rank_at_least(n, p, 1.0 - a),
    ) {
        (Some(l), Some(u)) => (l, u),
        (Some(_), None) => (last_rank_at_most(n, p, f(n) - conf)?, n),
        (None, Some(_)) => (1, first_rank_at_least(n, p, f(1) + conf)?),
        (None, None) => (1, n),
    };
    (f(u) - f(l) >= conf && l < u).then(|| [sorted[l - 1], sorted[u - 1]])
}

/// The fewest runs whose maximum bounds the p-quantile from above at
/// confidence `conf`: the smallest N with 1 − p^N ≥ conf (Wilks: 59 for
/// 95 %/95 %, 1109 for 99.73 %/95 %).
pub fn runs_for_upper_bound(p: f64, conf: f64) -> u64 {
    let mut n = ((1.0 - conf).ln() / p.ln()).floor().max(1.0) as u64;
    while 1.0 - p.powf(n as f64) < conf {
        n += 1;
    }
    n
}

/// The quantile level that the maximum of n runs bounds from above at
/// confidence `conf`: (1 − conf)^(1/n) (Wilks; 0.861 for 20 runs at 95 %).
/// For a pass fraction of n passes in n runs it is also the one-sided
/// Clopper–Pearson lower bound.
pub fn max_bounds_quantile(n: usize, conf: f64) -> Option<f64> {
    (n > 0).then(|| (1.0 - conf).powf(1.0 / n as f64))
}

/// Percentile bootstrap interval at 95 % of `stat` over `items`: `BOOTSTRAP`
/// resamples of `items.len()` items with replacement, drawn from `stream`,
/// the 2.5th and 97.5th percentiles of the resampled statistic. The items
/// are whole runs, so the time correlation within a run is kept.
pub fn bootstrap_ci95<T>(
    items: &[T],
    stream: &mut Stream,
    stat: impl Fn(&[&T]) -> f64,
) -> Option<[f64; 2]> {
    let n = items.len();
    if n == 0 {
        return None;
    }
    let mut v: Vec<f64> = (0..BOOTSTRAP)
        .map(|_| {
            let pick: Vec<&T> = (0..n)
                .map(|_| &items[((stream.uniform() * n as f64) as usize).min(n - 1)])
                .collect();
            stat(&pick)
        })
        .collect();
    v.sort_by(f64::total_cmp);
    Some([
        v[(0.025 * BOOTSTRAP as f64) as usize],
        v[(0.975 * BOOTSTRAP as f64) as usize - 1],
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Wilks: the maximum of N runs bounds the 99.73 % quantile at 95 %
    /// confidence once 1 − 0.9973^N ≥ 0.95, i.e. N ≥ 1109; the 95 % quantile
    /// from 59 runs.
    #[test]
    fn wilks_run_counts() {
        assert_eq!(runs_for_upper_bound(0.9973, 0.95), 1109);
        assert_eq!(runs_for_upper_bound(0.95, 0.95), 59);
        let x = |n: usize| (0..n).map(|i| i as f64).collect::<Vec<_>>();
        assert_eq!(order_bounds(&x(1108), 0.9973, 0.95).unwrap()[1], None);
        assert_eq!(
            order_bounds(&x(1109), 0.9973, 0.95).unwrap()[1],
            Some(1108.0)
        );
        assert_eq!(order_interval(&x(58), 0.95, 0.95), None);
        assert_eq!(order_interval(&x(59), 0.95, 0.95).map(|c| c[1]), Some(58.0));
        assert!((max_bounds_quantile(20, 0.95).unwrap() - 0.860_891).abs() < 1e-6);
    }

    /// Closed forms: I_x(1, b) = 1 − (1 − x)^b, I_x(a, 1) = x^a, the t
    /// quantile of 1 dof is tan(π(p − ½)) and of 2 dof (2p − 1)/√(2p(1 − p)).
    #[test]
    fn closed_forms() {
        for x in [1e-6f64, 0.01, 0.3, 0.7, 0.999] {
            let r = |v: f64, w: f64| (v / w - 1.0).abs();
            let want = -(7.5 * (-x).ln_1p()).exp_m1();
            assert!(r(beta_inc(1.0, 7.5, x), want) < 1e-13, "{x}");
            assert!(r(beta_inc(3.5, 1.0, x), x.powf(3.5)) < 1e-13, "{x}");
        }
        for &p in &[0.6, 0.9, 0.975, 0.999] {
            let t1 = (std::f64::consts::PI * (p - 0.5)).tan();
            let t2 = (2.0 * p - 1.0) / (2.0 * p * (1.0 - p)).sqrt();
            assert!((student_t_quantile(1.0, p) / t1 - 1.0).abs() < 1e-12, "{p}");
            assert!((student_t_quantile(2.0, p) / t2 - 1.0).abs() < 1e-12, "{p}");
            assert!((student_t_quantile(2.0, 1.0 - p) / t2 + 1.0).abs() < 1e-12);
        }
        // ln Γ at integers: ln (n − 1)!.
        let mut f = 0.0f64;
        for n in 1..60 {
            assert!((ln_gamma(n as f64) - f).abs() <= 1e-13 * f.max(1.0), "{n}");
            f += (n as f64).ln();
        }
    }
}
