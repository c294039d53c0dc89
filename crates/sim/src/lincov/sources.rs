//! The sizes of the truth's error sources, as LinCov carries them: the
//! scenario's value (the mean) and its `[dispersions]` (the spread), reduced
//! to the first and second moments of the quantities the linear model uses
//! (docs/model.md#lincov).
//!
//! A dispersed key's distribution gives its mean and variance
//! ([`key_moments`]; the normal is truncated at ±4σ as drawn); a phase gives
//! its circular moments `E[e^{i k p}]` ([`circular`]), so that a harmonic
//! `A sin(kω0 t + p) = c sin(kω0 t) + s cos(kω0 t)` gets the exact mean and
//! covariance of `(c, s) = (A cos p, A sin p)` for independent `A` and `p`
//! ([`harmonic`]).

use crate::scenario::dispersions::Distribution;
use crate::scenario::Scenario;

/// Mean and variance of one scalar.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Moments {
    /// Mean.
    pub mean: f64,
    /// Variance.
    pub var: f64,
}

impl Moments {
    /// A constant.
    pub fn fixed(v: f64) -> Self {
        Moments { mean: v, var: 0.0 }
    }
    /// Second moment `E[x²]`.
    pub fn second(&self) -> f64 {
        self.var + self.mean * self.mean
    }
    /// Scaled by `k` (unit conversion).
    pub fn scaled(&self, k: f64) -> Self {
        Moments {
            mean: self.mean * k,
            var: self.var * k * k,
        }
    }
}

/// Variance factor of a normal truncated at ±4σ: `1 − 2·4·φ(4)/(2Φ(4) − 1)`.
const TRUNC4_VAR: f64 = 1.0 - 8.0 * 1.338_302_257_648_853_6e-4 / 0.999_936_657_516_334;

/// The distribution the scenario gives `key` (as written in `[dispersions]`), if dispersed.
pub fn distribution<'a>(scn: &'a Scenario, key: &str) -> Option<&'a Distribution> {
    scn.dispersions
        .items
        .iter()
        .find(|d| d.key == key)
        .map(|d| &d.distribution)
}

/// Moments of `key` in file units: its distribution's, else the constant `value`.
pub fn key_moments(scn: &Scenario, key: &str, value: f64) -> Moments {
    match distribution(scn, key) {
        None => Moments::fixed(value),
        Some(Distribution::Normal { mean, sigma }) => Moments {
            mean: *mean,
            var: sigma * sigma * TRUNC4_VAR,
        },
        Some(Distribution::Uniform { lo, hi }) => Moments {
            mean: 0.5 * (lo + hi),
            var: (hi - lo) * (hi - lo) / 12.0,
        },
        Some(Distribution::Choice(v)) => {
            let n = v.len().max(1) as f64;
            let m = v.iter().sum::<f64>() / n;
            Moments {
                mean: m,
                var: v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / n,
            }
        }
    }
}

/// The range `key` takes in file units: its distribution's support (the
/// normal's ±4σ, as drawn), else the constant `value`.
pub fn key_range(scn: &Scenario, key: &str, value: f64) -> (f64, f64) {
    match distribution(scn, key) {
        None => (value, value),
        Some(Distribution::Normal { mean, sigma }) => (mean - 4.0 * sigma, mean + 4.0 * sigma),
        Some(Distribution::Uniform { lo, hi }) => (*lo, *hi),
        Some(Distribution::Choice(v)) => (
            v.iter().copied().fold(f64::INFINITY, f64::min),
            v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        ),
    }
}

/// The values `key` takes with their weights (a choice), else its mean with weight 1.
pub fn key_mixture(scn: &Scenario, key: &str, value: f64) -> Vec<(f64, f64)> {
    match distribution(scn, key) {
        Some(Distribution::Choice(v)) if !v.is_empty() => {
            v.iter().map(|x| (*x, 1.0 / v.len() as f64)).collect()
        }
        _ => vec![(key_moments(scn, key, value).mean, 1.0)],
    }
}

/// `E[e^{i k p}]` (re, im) of the phase `key` (degrees in the file), else of `value_deg`.
pub fn circular(scn: &Scenario, key: &str, value_deg: f64, k: f64) -> (f64, f64) {
    let r = nadir_geometry::consts::RAD_PER_DEG;
    let cis = |x: f64| ((k * x).cos(), (k * x).sin());
    match distribution(scn, key) {
        None => cis(value_deg * r),
        Some(Distribution::Normal { mean, sigma }) => {
            let damp = (-0.5 * k * k * (sigma * r) * (sigma * r)).exp();
            let (c, s) = cis(mean * r);
            (c * damp, s * damp)
        }
        Some(Distribution::Uniform { lo, hi }) => {
            let (a, b) = (lo * r * k, hi * r * k);
            if (b - a).abs() < 1e-12 {
                cis(lo * r)
            } else {
                // (e^{ib} − e^{ia}) / (i (b − a)).
                ((b.sin() - a.sin()) / (b - a), (a.cos() - b.cos()) / (b - a))
            }
        }
        Some(Distribution::Choice(v)) => {
            let n = v.len().max(1) as f64;
            v.iter().fold((0.0, 0.0), |acc, x| {
                let (c, s) = cis(x * r);
                (acc.0 + c / n, acc.1 + s / n)
            })
        }
    }
}

/// Mean `[E c, E s]` and covariance `[[cc, cs], [cs, ss]]` of the harmonic's
/// coefficients `(c, s) = (A cos p, A sin p)`, `A` (rad) and `p` independent.
pub fn harmonic(amp_rad: Moments, m1: (f64, f64), m2: (f64, f64)) -> ([f64; 2], [[f64; 2]; 2]) {
    let (ea, ea2) = (amp_rad.mean, amp_rad.second());
    let mean = [ea * m1.0, ea * m1.1];
    let ecc = ea2 * (1.0 + m2.0) / 2.0;
    let ess = ea2 * (1.0 - m2.0) / 2.0;
    let ecs = ea2 * m2.1 / 2.0;
    (
        mean,
        [
            [ecc - mean[0] * mean[0], ecs - mean[0] * mean[1]],
            [ecs - mean[0] * mean[1], ess - mean[1] * mean[1]],
        ],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn harmonic_moments_of_a_uniform_phase_are_zero_mean_half_power() {
        // A uniform on [0, 0.03], p uniform on [0, 2π): E c = E s = 0, var = E[A²]/2.
        let a = Moments {
            mean: 0.015,
            var: 0.03 * 0.03 / 12.0,
        };
        let two_pi = 2.0 * std::f64::consts::PI;
        let m = |k: f64| {
            let (x, y): (f64, f64) = (0.0, two_pi * k);
            ((y.sin() - x.sin()) / (y - x), (x.cos() - y.cos()) / (y - x))
        };
        let (mean, cov) = harmonic(a, m(1.0), m(2.0));
        assert!(mean[0].abs() < 1e-15 && mean[1].abs() < 1e-15);
        assert!((cov[0][0] - a.second() / 2.0).abs() < 1e-18);
        assert!((cov[1][1] - a.second() / 2.0).abs() < 1e-18);
    }

    #[test]
    fn truncated_normal_variance_factor() {
        assert!((TRUNC4_VAR - 0.998_929).abs() < 1e-6, "{TRUNC4_VAR}");
    }
}
