//! # Augmented error states: the flight-software options beyond the paper's 12 states
//!
//! Optional states appended to the paper's 12 ([`super::idx`]), each switched on by its
//! [`AugmentParams`] size (0 = off; the paper's filter is all off):
//!
//! | slice ([`ext`]) | states | model | enters |
//! |---|---|---|---|
//! | `GM` | g_φ, g_θ (rad) | first-order Gauss–Markov `ġ = −g/τ + w`, stationary σ | ES roll, pitch |
//! | `H1_ROLL`, `H1_PITCH` | h, ḣ (rad, rad/s) per axis | oscillator at ω0, `ḧ = −ω0² h + w` | ES roll, pitch |
//! | `ES_BIAS` | β_φ, β_θ (rad) | constant, **consider** | ES roll, pitch |
//! | `DSS_BIAS` | β_ψ (rad) | constant, **consider** | DSS yaw |
//!
//! So the earth-sensor model becomes
//! `z_φ = φ + φ_E(2ω0) + g_φ + h_φ(1ω0) + β_φ + v` (pitch likewise), and the yaw measurement
//! `z_ψ = ψ + β_ψ + v`.
//!
//! ## Propagation
//!
//! The new states only enter measurements; they drive none of the paper's dynamics and their
//! noises are independent of its. So `Φ = blockdiag(Φ12, Φe)` and `Q = blockdiag(Q12, Qe)`, and
//! with the joint covariance `[[P, C], [Cᵀ, D]]`:
//!
//! ```text
//! P' = Φ12 P Φ12ᵀ + Q12   (the paper filter's structured step, unchanged)
//! C' = Φ12 C Φeᵀ
//! D' = Φe D Φeᵀ + Qe
//! ```
//!
//! `Φe` over Δt: `e^{−Δt/τ}` (Gauss–Markov, exact; `Qe = σ²(1 − e^{−2Δt/τ})`), the exact
//! oscillator step at ω0 (`Qe` the Van Loan series to Δt³ as for the paper's oscillators:
//! `q [[Δt³/3, Δt²/2], [Δt²/2, Δt]]`), identity for the biases (`Qe = 0`). The state means
//! follow the same `Φe`, applied when the covariance is propagated (they feed only the
//! measurement prediction, so they need not move every gyro cycle).
//!
//! ## Update: Schmidt–Kalman
//!
//! Each scalar measurement `z = z_nom + h_bᵀx + h_eᵀx_e + v` is fused with the joint Joseph
//! form `P⁺ = P − k uᵀ − u kᵀ + s k kᵀ` (`u = P h`, `s = hᵀu + r`), valid for **any** gain `k`.
//! The gain of a consider state is set to 0: its estimate stays at its prior (0) and its
//! covariance and cross-covariances are carried, so the filter's covariance includes what the
//! unobservable biases cost (Schmidt 1966; Markley & Carpenter 2009, "Generalized linear
//! covariance analysis", J. Astronaut. Sci. 57; Woodbury & Junkins 2010 on the consider
//! filter). States that are off have zero covariance, hence zero gain: they never move.
//!
//! Tuning comes only from what the flight software is told ([`AugmentParams`]: the sensor
//! characterisation it was given), never from the truth.

use super::idx;
use super::linear::ScalarUpdate;
use super::model::{oscillator_step, TransitionCoeffs};
use super::{Mat12, Vec12};
use crate::FswConfigError;
use nalgebra::{SMatrix, SVector};

/// Layout of the augmented states, declared once.
pub mod ext {
    /// ES roll Gauss–Markov error g_φ, rad.
    pub const GM_ROLL: usize = 0;
    /// ES pitch Gauss–Markov error g_θ, rad.
    pub const GM_PITCH: usize = 1;
    /// ES roll 1ω0 error h_φ (rad) and its rate (rad/s).
    pub const H1_ROLL: usize = 2;
    /// ES pitch 1ω0 error h_θ (rad) and its rate (rad/s).
    pub const H1_PITCH: usize = 4;
    /// ES roll bias β_φ, rad (consider).
    pub const ES_BIAS_ROLL: usize = 6;
    /// ES pitch bias β_θ, rad (consider).
    pub const ES_BIAS_PITCH: usize = 7;
    /// Sun-sensor yaw bias β_ψ, rad (consider).
    pub const DSS_BIAS: usize = 8;
    /// Number of augmented states.
    pub const NE: usize = 9;
    /// Names, for tests and diagnostics.
    pub const NAMES: [&str; NE] = [
        "es_gm_roll_rad",
        "es_gm_pitch_rad",
        "es_1w0_roll_rad",
        "es_1w0_roll_dot_rad_s",
        "es_1w0_pitch_rad",
        "es_1w0_pitch_dot_rad_s",
        "es_bias_roll_rad",
        "es_bias_pitch_rad",
        "dss_bias_yaw_rad",
    ];
}
use ext::NE;

/// Augmented-state vector.
pub type VecE = SVector<f64, NE>;
/// Augmented-state covariance block D.
pub type MatE = SMatrix<f64, NE, NE>;
/// Cross-covariance block C (paper states × augmented states).
pub type MatC = SMatrix<f64, { idx::N }, NE>;

/// The options (flight-software parameters). Every size 0 = that option off.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AugmentParams {
    /// Stationary 1σ of the ES Gauss–Markov error (both axes), rad.
    pub es_gm_sigma_rad: f64,
    /// Its correlation time, s.
    pub es_gm_tau_s: f64,
    /// Initial 1σ of each 1ω0 ES error amplitude, rad.
    pub es_1w0_sigma_rad: f64,
    /// Spectral density driving the 1ω0 rates, (rad/s)²/s.
    pub es_1w0_q: f64,
    /// 1σ of the ES roll and pitch biases, consider states, rad.
    pub es_bias_consider_sigma_rad: [f64; 2],
    /// 1σ of the sun-sensor yaw bias, consider state, rad.
    pub dss_bias_consider_sigma_rad: f64,
}

impl AugmentParams {
    /// True when any option is on.
    pub fn any(&self) -> bool {
        self.es_gm_sigma_rad > 0.0
            || self.es_1w0_sigma_rad > 0.0
            || self.es_bias_consider_sigma_rad.iter().any(|s| *s > 0.0)
            || self.dss_bias_consider_sigma_rad > 0.0
    }

    /// Check every parameter, naming the first bad one.
    pub fn validate(&self) -> Result<(), FswConfigError> {
        let nonneg = FswConfigError::non_negative;
        nonneg("filter.aug.es_gm_sigma_rad", self.es_gm_sigma_rad)?;
        nonneg("filter.aug.es_1w0_sigma_rad", self.es_1w0_sigma_rad)?;
        nonneg("filter.aug.es_1w0_q", self.es_1w0_q)?;
        for s in self.es_bias_consider_sigma_rad {
            nonneg("filter.aug.es_bias_consider_sigma_rad", s)?;
        }
        nonneg(
            "filter.aug.dss_bias_consider_sigma_rad",
            self.dss_bias_consider_sigma_rad,
        )?;
        if self.es_gm_sigma_rad > 0.0 && !(self.es_gm_tau_s > 0.0 && self.es_gm_tau_s.is_finite()) {
            return Err(FswConfigError {
                field: "filter.aug.es_gm_tau_s",
                value: self.es_gm_tau_s,
                allowed: "finite and > 0 when the Gauss-Markov states are on",
            });
        }
        Ok(())
    }

    /// Initial 1σ of each augmented state (0 for an option that is off).
    fn p0_sigma(&self, omega0_rad_s: f64) -> [f64; NE] {
        let (g, h) = (self.es_gm_sigma_rad, self.es_1w0_sigma_rad);
        let [br, bp] = self.es_bias_consider_sigma_rad;
        [
            g,
            g,
            h,
            h * omega0_rad_s,
            h,
            h * omega0_rad_s,
            br,
            bp,
            self.dss_bias_consider_sigma_rad,
        ]
    }
}

/// The consider states (gain 0).
const CONSIDER: [bool; NE] = [false, false, false, false, false, false, true, true, true];

/// One sparse measurement row: `M` non-zeros on the paper's states, `L` on the augmented ones.
#[derive(Clone, Copy, Debug)]
pub struct Row<const M: usize, const L: usize> {
    /// Paper-state indices and coefficients.
    pub base: ([usize; M], [f64; M]),
    /// Augmented-state indices and coefficients.
    pub ext: ([usize; L], [f64; L]),
}

/// `P h` over the joint state: the paper part and the augmented part.
pub struct JointPh {
    /// `P h_b + C h_e`.
    pub base: [f64; idx::N],
    /// `Cᵀ h_b + D h_e`.
    pub ext: [f64; NE],
}

/// The augmented states' mean, cross-covariance and covariance.
#[derive(Clone, Debug)]
pub struct Augment {
    params: AugmentParams,
    omega0_rad_s: f64,
    x: VecE,
    c: MatC,
    d: MatE,
    /// 1 for an estimated state that is on, 0 for a consider state or one that is off.
    gain_mask: [f64; NE],
}

impl Augment {
    /// The initial augmented states: zero mean, diagonal covariance from the options, no
    /// correlation with the paper's states.
    pub fn new(params: AugmentParams, omega0_rad_s: f64) -> Self {
        let s = params.p0_sigma(omega0_rad_s);
        let mut d = MatE::zeros();
        let mut gain_mask = [0.0; NE];
        for i in 0..NE {
            d[(i, i)] = s[i] * s[i];
            gain_mask[i] = if s[i] > 0.0 && !CONSIDER[i] { 1.0 } else { 0.0 };
        }
        Augment {
            params,
            omega0_rad_s,
            x: VecE::zeros(),
            c: MatC::zeros(),
            d,
            gain_mask,
        }
    }

    /// Mean of the augmented states.
    pub fn x(&self) -> &VecE {
        &self.x
    }
    /// Their covariance block D.
    pub fn d(&self) -> &MatE {
        &self.d
    }
    /// Cross-covariance with the paper's states, C.
    pub fn c(&self) -> &MatC {
        &self.c
    }

    /// `Φe` over `dt`: the Gauss–Markov factor, the 1ω0 oscillator step (biases: identity).
    fn transition(&self, dt: f64) -> (f64, [[f64; 2]; 2]) {
        let tau = self.params.es_gm_tau_s;
        let a = if tau > 0.0 { libm::exp(-dt / tau) } else { 1.0 };
        (a, oscillator_step(self.omega0_rad_s, dt))
    }

    /// `v ← Φe v` for a vector indexed like the augmented states.
    fn apply_phi_e(v: &mut [f64; NE], a: f64, o: &[[f64; 2]; 2]) {
        v[ext::GM_ROLL] *= a;
        v[ext::GM_PITCH] *= a;
        for s in [ext::H1_ROLL, ext::H1_PITCH] {
            let (h, hd) = (v[s], v[s + 1]);
            v[s] = o[0][0] * h + o[0][1] * hd;
            v[s + 1] = o[1][0] * h + o[1][1] * hd;
        }
    }

    /// Propagate mean, C and D over `phi.dt` (module docs); `phi12` is the paper filter's `Φ`.
    pub fn propagate(&mut self, phi: &TransitionCoeffs, sps_denied: bool) {
        let dt = phi.dt;
        let (a, o) = self.transition(dt);
        Self::apply_phi_e(&mut self.x.data.0[0], a, &o);
        // C ← Φ12 C, then each row ← Φe row.
        let c = phi.matrix(sps_denied) * self.c;
        self.c = c;
        for i in 0..idx::N {
            let mut row = [0.0; NE];
            for (j, v) in row.iter_mut().enumerate() {
                *v = self.c[(i, j)];
            }
            Self::apply_phi_e(&mut row, a, &o);
            for (j, v) in row.iter().enumerate() {
                self.c[(i, j)] = *v;
            }
        }
        // D ← Φe D Φeᵀ + Qe: columns then rows.
        for j in 0..NE {
            let col = &mut self.d.data.0[j];
            Self::apply_phi_e(col, a, &o);
        }
        let dt_ = self.d.transpose();
        self.d = dt_;
        for j in 0..NE {
            Self::apply_phi_e(&mut self.d.data.0[j], a, &o);
        }
        self.add_process_noise(dt, a);
        self.d = (self.d + self.d.transpose()) * 0.5;
    }

    /// `D += Qe(dt)` (module docs).
    fn add_process_noise(&mut self, dt: f64, a: f64) {
        let mut d = self.d;
        self.add_noise_to(dt, a, |i, j, v| d[(i, j)] += v);
        self.d = d;
    }

    /// Call `add(i, j, Qe_ij)` for each non-zero of `Qe(dt)` (`a` = the Gauss–Markov factor).
    fn add_noise_to(&self, dt: f64, a: f64, mut add: impl FnMut(usize, usize, f64)) {
        let g = self.params.es_gm_sigma_rad;
        let qg = g * g * (1.0 - a * a);
        add(ext::GM_ROLL, ext::GM_ROLL, qg);
        add(ext::GM_PITCH, ext::GM_PITCH, qg);
        if self.params.es_1w0_sigma_rad > 0.0 {
            let q = self.params.es_1w0_q;
            for s in [ext::H1_ROLL, ext::H1_PITCH] {
                add(s, s, q * dt * dt * dt / 3.0);
                add(s, s + 1, q * dt * dt / 2.0);
                add(s + 1, s, q * dt * dt / 2.0);
                add(s + 1, s + 1, q * dt);
            }
        }
    }

    /// `Qe(dt)` added into the augmented block of a joint matrix (tests).
    #[cfg(test)]
    fn add_process_noise_into<const NJ: usize>(&self, q: &mut SMatrix<f64, NJ, NJ>, dt: f64) {
        let (a, _) = self.transition(dt);
        self.add_noise_to(dt, a, |i, j, v| q[(idx::N + i, idx::N + j)] += v);
    }

    /// `P h` over the joint covariance, for the paper block `p`.
    pub fn ph<const M: usize, const L: usize>(&self, p: &Mat12, h: &Row<M, L>) -> JointPh {
        let mut u = JointPh {
            base: [0.0; idx::N],
            ext: [0.0; NE],
        };
        let pd = &p.data.0;
        for m in 0..M {
            let (j, v) = (h.base.0[m], h.base.1[m]);
            for i in 0..idx::N {
                u.base[i] += v * pd[j][i];
            }
            for (e, ue) in u.ext.iter_mut().enumerate() {
                *ue += v * self.c[(j, e)];
            }
        }
        for l in 0..L {
            let (e, v) = (h.ext.0[l], h.ext.1[l]);
            for i in 0..idx::N {
                u.base[i] += v * self.c[(i, e)];
            }
            for (f, ue) in u.ext.iter_mut().enumerate() {
                *ue += v * self.d[(f, e)];
            }
        }
        u
    }

    /// `hᵀ v` for a joint vector `v`.
    pub fn dot<const M: usize, const L: usize>(h: &Row<M, L>, base: &[f64], ext: &[f64]) -> f64 {
        let mut s = 0.0;
        for m in 0..M {
            s += h.base.1[m] * base[h.base.0[m]];
        }
        for l in 0..L {
            s += h.ext.1[l] * ext[h.ext.0[l]];
        }
        s
    }

    /// Predicted measurement minus `z_nom`: `h_bᵀx + h_eᵀx_e`.
    pub fn predict<const M: usize, const L: usize>(&self, x: &Vec12, h: &Row<M, L>) -> f64 {
        Self::dot(h, &x.data.0[0], &self.x.data.0[0])
    }

    /// One Schmidt–Kalman scalar update of the joint state (module docs). `None` (and nothing
    /// changed) when the innovation variance is not positive and finite.
    pub fn update<const M: usize, const L: usize>(
        &mut self,
        x: &mut Vec12,
        p: &mut Mat12,
        h: &Row<M, L>,
        z_minus_nom: f64,
        r: f64,
    ) -> Option<ScalarUpdate> {
        let u = self.ph(p, h);
        let s = Self::dot(h, &u.base, &u.ext) + r;
        if !(s > 0.0 && s.is_finite()) {
            return None;
        }
        let innovation = z_minus_nom - self.predict(x, h);
        let (mut kb, mut bb) = ([0.0; idx::N], [0.0; idx::N]);
        for i in 0..idx::N {
            kb[i] = u.base[i] / s;
            bb[i] = u.base[i] - 0.5 * s * kb[i];
            x[i] += kb[i] * innovation;
        }
        let (mut ke, mut be) = ([0.0; NE], [0.0; NE]);
        for e in 0..NE {
            ke[e] = self.gain_mask[e] * u.ext[e] / s;
            be[e] = u.ext[e] - 0.5 * s * ke[e];
            self.x[e] += ke[e] * innovation;
        }
        // P − (k bᵀ + b kᵀ) on each block: entry (i, j) and (j, i) are the same two products.
        for j in 0..idx::N {
            for i in 0..idx::N {
                p[(i, j)] -= kb[i] * bb[j] + bb[i] * kb[j];
            }
            for e in 0..NE {
                self.c[(j, e)] -= kb[j] * be[e] + bb[j] * ke[e];
            }
        }
        for f in 0..NE {
            for e in 0..NE {
                self.d[(e, f)] -= ke[e] * be[f] + be[e] * ke[f];
            }
        }
        Some(ScalarUpdate { innovation, s })
    }

    /// Drop the correlations of the attitude states (the paper filter re-opened its attitude
    /// covariance).
    pub fn decorrelate_attitude(&mut self) {
        for i in idx::ATT {
            for e in 0..NE {
                self.c[(i, e)] = 0.0;
            }
        }
    }

    /// True when the mean and both blocks are finite and D's diagonal is not negative.
    pub fn healthy(&self) -> bool {
        self.x.iter().all(|v| v.is_finite())
            && self.c.iter().all(|v| v.is_finite())
            && self.d.iter().all(|v| v.is_finite())
            && (0..NE).all(|i| self.d[(i, i)] >= 0.0)
    }
}

#[cfg(test)]
mod tests {
    //! The block formulation against the dense joint one (a second formulation that must
    //! agree): `Φ_J P_J Φ_Jᵀ + Q_J` and the dense Schmidt–Kalman update on the 21-state matrix.
    use super::*;
    use crate::kf::model::{process_noise, ProcessNoise};
    const NJ: usize = idx::N + NE;
    type MatJ = SMatrix<f64, NJ, NJ>;

    fn params() -> AugmentParams {
        AugmentParams {
            es_gm_sigma_rad: 3e-4,
            es_gm_tau_s: 300.0,
            es_1w0_sigma_rad: 5e-4,
            es_1w0_q: 1e-22,
            es_bias_consider_sigma_rad: [2e-4, 3e-4],
            dss_bias_consider_sigma_rad: 1.5e-4,
        }
    }
    const W0: f64 = 2.0 * core::f64::consts::PI / 6080.929;

    fn joint(p: &Mat12, a: &Augment) -> MatJ {
        MatJ::from_fn(|i, j| match (i < idx::N, j < idx::N) {
            (true, true) => p[(i, j)],
            (true, false) => a.c[(i, j - idx::N)],
            (false, true) => a.c[(j, i - idx::N)],
            (false, false) => a.d[(i - idx::N, j - idx::N)],
        })
    }

    /// A filled, correlated, positive-definite starting point.
    fn start() -> (Mat12, Augment) {
        let mut a = Augment::new(params(), W0);
        let l = MatJ::from_fn(|i, j| {
            if j > i {
                0.0
            } else if i == j {
                1e-4 * (1.0 + i as f64 * 0.1)
            } else {
                1e-6 * (((i * 7 + j * 3) % 11) as f64 - 5.0)
            }
        });
        let pj = l * l.transpose();
        let p = Mat12::from_fn(|i, j| pj[(i, j)]);
        for i in 0..idx::N {
            for e in 0..NE {
                a.c[(i, e)] = pj[(i, idx::N + e)];
            }
        }
        a.d = MatE::from_fn(|e, f| pj[(idx::N + e, idx::N + f)]);
        (p, a)
    }

    fn phi_e(dt: f64) -> MatE {
        let a = libm::exp(-dt / params().es_gm_tau_s);
        let o = oscillator_step(W0, dt);
        let mut f = MatE::identity();
        f[(0, 0)] = a;
        f[(1, 1)] = a;
        for s in [ext::H1_ROLL, ext::H1_PITCH] {
            f[(s, s)] = o[0][0];
            f[(s, s + 1)] = o[0][1];
            f[(s + 1, s)] = o[1][0];
            f[(s + 1, s + 1)] = o[1][1];
        }
        f
    }

    #[test]
    fn block_propagation_matches_the_dense_joint_one() {
        let noise = ProcessNoise {
            att_rad2_s: 1e-13,
            drift_rad2_s3: 1e-24,
            omega0e: 4e-24,
            es_sys: 4e-22,
        };
        for denied in [false, true] {
            for dt in [0.262144, 30.0] {
                let (mut p, mut a) = start();
                let before = joint(&p, &a);
                let coef = TransitionCoeffs::new(W0, dt);
                let q12 = process_noise(W0, dt, denied, &noise);
                super::super::model::propagate(&coef, denied, &mut p, &q12);
                a.propagate(&coef, denied);
                let mut phi = MatJ::zeros();
                let mut q = MatJ::zeros();
                let f12 = coef.matrix(denied);
                let fe = phi_e(dt);
                a.add_process_noise_into(&mut q, dt);
                for i in 0..idx::N {
                    for j in 0..idx::N {
                        phi[(i, j)] = f12[(i, j)];
                        q[(i, j)] = q12[(i, j)];
                    }
                }
                for e in 0..NE {
                    for f in 0..NE {
                        phi[(idx::N + e, idx::N + f)] = fe[(e, f)];
                    }
                }
                let dense = phi * before * phi.transpose() + q;
                let err = (dense - joint(&p, &a)).abs().max();
                assert!(
                    err < 1e-13 * dense.abs().max(),
                    "denied={denied} dt={dt}: {err:e}"
                );
            }
        }
    }

    #[test]
    fn schmidt_update_matches_the_dense_joint_one() {
        let (mut p, mut a) = start();
        let mut x = Vec12::from_fn(|i, _| 1e-5 * i as f64);
        a.x = VecE::from_fn(|e, _| 2e-5 * (e as f64 - 4.0));
        let row = Row {
            base: ([0, 8], [1.0, 1.0]),
            ext: (
                [ext::GM_ROLL, ext::H1_ROLL, ext::ES_BIAS_ROLL],
                [1.0, 1.0, 1.0],
            ),
        };
        let mut h = SVector::<f64, NJ>::zeros();
        h[0] = 1.0;
        h[8] = 1.0;
        for e in [ext::GM_ROLL, ext::H1_ROLL, ext::ES_BIAS_ROLL] {
            h[idx::N + e] = 1.0;
        }
        let pj = joint(&p, &a);
        let xj =
            SVector::<f64, NJ>::from_fn(|i, _| if i < idx::N { x[i] } else { a.x[i - idx::N] });
        let (dz, r) = (3e-4, 5e-7);
        // Dense Schmidt: K = P h / s with the consider rows zeroed, Joseph form.
        let ph = pj * h;
        let s = h.dot(&ph) + r;
        let mut k = ph / s;
        for (e, c) in CONSIDER.iter().enumerate() {
            if *c {
                k[idx::N + e] = 0.0;
            }
        }
        let ikh = MatJ::identity() - k * h.transpose();
        let p_dense = ikh * pj * ikh.transpose() + k * k.transpose() * r;
        let x_dense = xj + k * (dz - h.dot(&xj));
        let u = a.update(&mut x, &mut p, &row, dz, r).unwrap();
        assert!((u.s - s).abs() < 1e-15 * s);
        let err = (p_dense - joint(&p, &a)).abs().max();
        assert!(err < 1e-12 * p_dense.abs().max(), "P: {err:e}");
        for i in 0..NJ {
            let got = if i < idx::N { x[i] } else { a.x[i - idx::N] };
            assert!((got - x_dense[i]).abs() < 1e-15, "x[{i}]");
        }
        // Consider states never move; the estimated ones do.
        for e in [ext::ES_BIAS_ROLL, ext::ES_BIAS_PITCH, ext::DSS_BIAS] {
            assert_eq!(a.x[e], 2e-5 * (e as f64 - 4.0), "{}", ext::NAMES[e]);
        }
        assert!(a.x[ext::GM_ROLL] != 2e-5 * -4.0);
        assert_eq!(
            joint(&p, &a),
            joint(&p, &a).transpose(),
            "exactly symmetric"
        );
    }

    #[test]
    fn gauss_markov_variance_follows_its_closed_form() {
        // From zero: D_gg(t) = σ²(1 − e^{−2t/τ}) however the time is cut.
        let mut a = Augment::new(params(), W0);
        a.d = MatE::zeros();
        let (sig, tau) = (params().es_gm_sigma_rad, params().es_gm_tau_s);
        let coef = TransitionCoeffs::new(W0, 0.25);
        for _ in 0..2400 {
            a.propagate(&coef, false);
        }
        let want = sig * sig * (1.0 - libm::exp(-2.0 * 600.0 / tau));
        let got = a.d[(ext::GM_ROLL, ext::GM_ROLL)];
        assert!((got / want - 1.0).abs() < 1e-9, "{got:e} vs {want:e}");
    }
}
