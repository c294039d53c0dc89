//! Discrete model of the 12-state filter: closed-form transition matrix and
//! process noise (see the module docs of [`crate::kf`] for the equations).

use super::{idx, Mat12};

/// Continuous process-noise spectral densities (white noise driving each state).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProcessNoise {
    /// Gyro angle random walk on each attitude axis, rad²/s.
    pub att_rad2_s: f64,
    /// Drift random walk, (rad/s)²/s.
    pub drift_rad2_s3: f64,
    /// Drives ω̇0E, (rad/s²)²/s.
    pub omega0e: f64,
    /// Drives φ̇_E and θ̇_E, (rad/s)²/s.
    pub es_sys: f64,
}

/// Continuous system matrix A (for tests and observability).
pub fn system_matrix(omega0_rad_s: f64, sps_denied: bool) -> Mat12 {
    let w = omega0_rad_s;
    let mut a = Mat12::zeros();
    let (r, p, y) = (idx::ATT.start, idx::ATT.start + 1, idx::ATT.start + 2);
    let b = idx::DRIFT.start;
    a[(r, y)] = w;
    a[(y, r)] = -w;
    a[(r, b)] = -1.0;
    a[(p, b + 1)] = -1.0;
    a[(y, b + 2)] = -1.0;
    if sps_denied {
        a[(p, idx::OMEGA0E.start)] = 1.0;
    }
    for (s, om) in [
        (idx::OMEGA0E.start, w),
        (idx::ES_ROLL.start, 2.0 * w),
        (idx::ES_PITCH.start, 2.0 * w),
    ] {
        a[(s, s + 1)] = 1.0;
        a[(s + 1, s)] = -om * om;
    }
    a
}

/// Exact oscillator step `[x, ẋ] ← Φ [x, ẋ]` for `ẍ = −Ω² x` over `dt`.
#[inline]
pub fn oscillator_step(omega: f64, dt: f64) -> [[f64; 2]; 2] {
    let (s, c) = (libm::sin(omega * dt), libm::cos(omega * dt));
    [[c, s / omega], [-omega * s, c]]
}

/// The entries of `Φ = exp(A Δt)` that are neither 0 nor 1 (see [`transition`]); they depend
/// only on Δt, so the filter computes them once per distinct propagation length.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TransitionCoeffs {
    /// Δt, s (the θ ← b_y entry is −Δt).
    pub dt: f64,
    /// cos(ω0Δt), sin(ω0Δt): the rotation of (φ, ψ).
    pub c: f64,
    /// sin(ω0Δt).
    pub s: f64,
    /// `∫0^Δt cos(ω0 t) dt = sin(ω0Δt)/ω0`.
    pub si: f64,
    /// `∫0^Δt sin(ω0 t) dt = (1 − cos ω0Δt)/ω0`.
    pub ci: f64,
    /// `(1 − cos ω0Δt)/ω0²`: θ ← ω̇0E when SPS is denied.
    pub ci_w: f64,
    /// Oscillator step at ω0 (ω0E, ω̇0E).
    pub osc_w0: [[f64; 2]; 2],
    /// Oscillator step at 2ω0 (the ES systematic errors).
    pub osc_2w0: [[f64; 2]; 2],
}

impl TransitionCoeffs {
    /// The coefficients for `ω0`, `Δt`.
    pub fn new(omega0_rad_s: f64, dt_s: f64) -> Self {
        let w = omega0_rad_s;
        let (s, c) = (libm::sin(w * dt_s), libm::cos(w * dt_s));
        // 1 − cos x = 2 sin²(x/2), free of cancellation at ω0Δt ~ 1e-4.
        let sh = libm::sin(0.5 * w * dt_s);
        let one_minus_c = 2.0 * sh * sh;
        TransitionCoeffs {
            dt: dt_s,
            c,
            s,
            si: s / w,
            ci: one_minus_c / w,
            ci_w: one_minus_c / (w * w),
            osc_w0: oscillator_step(w, dt_s),
            osc_2w0: oscillator_step(2.0 * w, dt_s),
        }
    }

    /// The full `Φ` (with the θ ← ω0E coupling when `sps_denied`).
    pub fn matrix(&self, sps_denied: bool) -> Mat12 {
        let mut f = Mat12::identity();
        let (r, p, y) = (idx::ATT.start, idx::ATT.start + 1, idx::ATT.start + 2);
        let b = idx::DRIFT.start;
        // (φ, ψ) rotate: [φ; ψ]' = [[0, ω0], [−ω0, 0]] [φ; ψ] − [b_x; b_z].
        f[(r, r)] = self.c;
        f[(r, y)] = self.s;
        f[(y, r)] = -self.s;
        f[(y, y)] = self.c;
        f[(r, b)] = -self.si;
        f[(r, b + 2)] = -self.ci;
        f[(y, b)] = self.ci;
        f[(y, b + 2)] = -self.si;
        f[(p, b + 1)] = -self.dt;
        if sps_denied {
            // θ += ∫ ω0E: ω0E(t) = cos(ω0 t) ω0E + sin(ω0 t)/ω0 ω̇0E.
            f[(p, idx::OMEGA0E.start)] = self.si;
            f[(p, idx::OMEGA0E.start + 1)] = self.ci_w;
        }
        for (st, o) in [
            (idx::OMEGA0E.start, &self.osc_w0),
            (idx::ES_ROLL.start, &self.osc_2w0),
            (idx::ES_PITCH.start, &self.osc_2w0),
        ] {
            f[(st, st)] = o[0][0];
            f[(st, st + 1)] = o[0][1];
            f[(st + 1, st)] = o[1][0];
            f[(st + 1, st + 1)] = o[1][1];
        }
        f
    }
}

/// Exact transition matrix `Φ = exp(A dt)` in closed form.
pub fn transition(omega0_rad_s: f64, dt_s: f64, sps_denied: bool) -> Mat12 {
    TransitionCoeffs::new(omega0_rad_s, dt_s).matrix(sps_denied)
}

/// Continuous noise matrix `G Qc Gᵀ` (diagonal).
pub fn continuous_noise(q: &ProcessNoise) -> Mat12 {
    let mut qc = Mat12::zeros();
    for i in idx::ATT {
        qc[(i, i)] = q.att_rad2_s;
    }
    for i in idx::DRIFT {
        qc[(i, i)] = q.drift_rad2_s3;
    }
    qc[(idx::OMEGA0E.start + 1, idx::OMEGA0E.start + 1)] = q.omega0e;
    qc[(idx::ES_ROLL.start + 1, idx::ES_ROLL.start + 1)] = q.es_sys;
    qc[(idx::ES_PITCH.start + 1, idx::ES_PITCH.start + 1)] = q.es_sys;
    qc
}

/// Discrete process noise: the Van Loan integral truncated after Δt³ (module docs).
pub fn process_noise(omega0_rad_s: f64, dt_s: f64, sps_denied: bool, q: &ProcessNoise) -> Mat12 {
    let a = system_matrix(omega0_rad_s, sps_denied);
    let qc = continuous_noise(q);
    let aq = a * qc;
    let mut qd = qc * dt_s
        + (aq + aq.transpose()) * (0.5 * dt_s * dt_s)
        + aq * a.transpose() * (dt_s * dt_s * dt_s / 3.0);
    // Symmetrise exactly.
    qd = (qd + qd.transpose()) * 0.5;
    qd
}

/// `P ← Φ P Φᵀ + Q` in place, from the coefficients of `Φ` (its fixed block structure: the
/// (φ, ψ) rotation with the drift integral, θ ← b_y (and θ ← ω0E when `sps_denied`), identity on
/// the drifts, three 2×2 oscillators), for a symmetric `P`. Equal to the dense product up to
/// round-off (test: `structured_propagation_matches_dense`).
///
/// Pass 1: the rows of `M = Φ P` as combinations of rows of `P` (`P` is symmetric, so its rows
/// are its contiguous columns; the drift rows of `M` are those of `P`, and the oscillator rows
/// are formed only from their own block on, the part pass 2 reads). Pass 2: row `i` of
/// `P' = M Φᵀ` is `Φ (row i of M)`; only its entries `j ≥ i` are formed (one triangle, written to
/// both halves, so `P'` is exactly symmetric). With SPS, `Q` is added on its non-zero blocks
/// only ({attitude, drift} and the three oscillators; the rest of the Van Loan sum is exactly
/// zero, test: `structured_propagation_matches_dense`); when SPS is denied, on the whole
/// triangle. 700 instructions per call with SPS (x86-64, SSE2, callgrind on the default run;
/// 885 when `Q` was added on the whole triangle) against 2,655 for the generic sparse product
/// it replaced.
pub fn propagate(phi: &TransitionCoeffs, sps_denied: bool, p: &mut Mat12, q: &Mat12) {
    if sps_denied {
        propagate_impl::<true>(phi, p, q)
    } else {
        propagate_impl::<false>(phi, p, q)
    }
}

/// [`propagate`] with `sps_denied` a constant, so the row loops unroll with fixed bounds.
#[inline(always)]
fn propagate_impl<const DENIED: bool>(phi: &TransitionCoeffs, p: &mut Mat12, q: &Mat12) {
    let sps_denied = DENIED;
    const N: usize = idx::N;
    type Row = [f64; N];
    let TransitionCoeffs {
        dt,
        c,
        s,
        si,
        ci,
        ci_w,
        osc_w0: ow,
        osc_2w0: o2,
    } = *phi;
    let pr = &p.data.0;
    // Pass 1, attitude rows of M = Φ P (full width).
    let mut ma: [Row; 3] = [[0.0; N]; 3];
    for k in 0..N {
        let (p0, p2, p3, p5) = (pr[0][k], pr[2][k], pr[3][k], pr[5][k]);
        ma[0][k] = (c * p0 + s * p2) + (-si * p3 + -ci * p5);
        ma[1][k] = pr[1][k] - dt * pr[4][k];
        ma[2][k] = (-s * p0 + c * p2) + (ci * p3 + -si * p5);
    }
    if sps_denied {
        for k in 0..N {
            ma[1][k] += si * pr[6][k] + ci_w * pr[7][k];
        }
    }
    // Pass 1, oscillator rows (pair (st, st+1), columns st.. only).
    let mut mo: [Row; 6] = [[0.0; N]; 6];
    for (b, (st, o)) in [(6, &ow), (8, &o2), (10, &o2)].into_iter().enumerate() {
        let (r0, r1) = (&pr[st], &pr[st + 1]);
        for k in st..N {
            mo[2 * b][k] = o[0][0] * r0[k] + o[0][1] * r1[k];
            mo[2 * b + 1][k] = o[1][0] * r0[k] + o[1][1] * r1[k];
        }
    }
    // Pass 2: P'_ij = (Φ m_i)_j + Q_ij for j ≥ i, written to both halves.
    let qd = &q.data.0;
    let pd = &mut p.data.0;
    #[inline(always)]
    fn osc_part(v: &Row, from: usize, ow: &[[f64; 2]; 2], o2: &[[f64; 2]; 2], w: &mut Row) {
        for (st, o) in [(6, ow), (8, o2), (10, o2)] {
            if st + 1 >= from {
                w[st] = o[0][0] * v[st] + o[0][1] * v[st + 1];
                w[st + 1] = o[1][0] * v[st] + o[1][1] * v[st + 1];
            }
        }
    }
    /// Row `i`, entries `j ≥ i`: `Q_ij` is added for `j < q_end` only; beyond it `Q` is zero.
    #[inline(always)]
    fn store(pd: &mut [Row; N], qd: &[Row; N], i: usize, q_end: usize, w: &Row) {
        for j in i..q_end {
            let e = w[j] + qd[j][i];
            pd[j][i] = e;
            pd[i][j] = e;
        }
        for j in q_end..N {
            pd[j][i] = w[j];
            pd[i][j] = w[j];
        }
    }
    // With SPS, Q is block diagonal over {attitude, drift} and each oscillator (Qc is diagonal
    // and A couples only inside these blocks, so the other entries of the Van Loan sum are
    // exact zeros and adding them would change nothing): skip them. When SPS is denied the
    // attitude couples to ω0E; add the whole row then.
    let q_end_ad = if sps_denied { N } else { 6 };
    let mut w: Row = [0.0; N];
    for (i, v) in ma.iter().enumerate() {
        w[0] = (c * v[0] + s * v[2]) + (-si * v[3] + -ci * v[5]);
        w[1] = if sps_denied {
            (v[1] + -dt * v[4]) + (si * v[6] + ci_w * v[7])
        } else {
            v[1] - dt * v[4]
        };
        w[2] = (-s * v[0] + c * v[2]) + (ci * v[3] + -si * v[5]);
        w[3] = v[3];
        w[4] = v[4];
        w[5] = v[5];
        osc_part(v, 0, &ow, &o2, &mut w);
        store(pd, qd, i, q_end_ad, &w);
    }
    for i in 3..6 {
        // Drift rows of M are P's; pass 1 read them already, so copy before overwriting.
        let v = pd[i];
        w[3] = v[3];
        w[4] = v[4];
        w[5] = v[5];
        osc_part(&v, 0, &ow, &o2, &mut w);
        store(pd, qd, i, q_end_ad, &w);
    }
    for (b, v) in mo.iter().enumerate() {
        let i = 6 + b;
        osc_part(v, i, &ow, &o2, &mut w);
        // Oscillator block of row i ends at 8, 10 or 12.
        let q_end = if sps_denied { N } else { 8 + 2 * (b / 2) };
        store(pd, qd, i, q_end, &w);
    }
}

/// Longest propagation (in gyro cycles) served from the process-noise table.
pub const NOISE_TABLE_CYCLES: usize = 40;

/// Discrete process-noise matrices and transition coefficients by whole number of gyro cycles:
/// the filter propagates the covariance over `n` cycles (7 or 8 between ES samples, fewer when an
/// SPS or DSS sample comes in between), so each `Q(n·Δt)` and `Φ(n·Δt)` is computed once, on
/// first use, and then read from the table. Longer propagations are computed directly, and so is
/// `Q` when SPS is denied.
#[derive(Clone, Debug)]
pub struct NoiseCache {
    table: [Mat12; NOISE_TABLE_CYCLES + 1],
    phi: [TransitionCoeffs; NOISE_TABLE_CYCLES + 1],
    valid: [bool; NOISE_TABLE_CYCLES + 1],
    scratch: Mat12,
    scratch_phi: TransitionCoeffs,
}

impl Default for NoiseCache {
    fn default() -> Self {
        NoiseCache {
            table: [Mat12::zeros(); NOISE_TABLE_CYCLES + 1],
            phi: [TransitionCoeffs::default(); NOISE_TABLE_CYCLES + 1],
            valid: [false; NOISE_TABLE_CYCLES + 1],
            scratch: Mat12::zeros(),
            scratch_phi: TransitionCoeffs::default(),
        }
    }
}

impl NoiseCache {
    /// `(TransitionCoeffs::new(ω0, n·cycle), process_noise(ω0, n·cycle, denied, q))`.
    pub fn get_model(
        &mut self,
        omega0_rad_s: f64,
        n_cycles: u32,
        cycle_s: f64,
        sps_denied: bool,
        q: &ProcessNoise,
    ) -> (&TransitionCoeffs, &Mat12) {
        let dt = f64::from(n_cycles) * cycle_s;
        let n = n_cycles as usize;
        if n > NOISE_TABLE_CYCLES {
            self.scratch_phi = TransitionCoeffs::new(omega0_rad_s, dt);
            self.scratch = process_noise(omega0_rad_s, dt, sps_denied, q);
            return (&self.scratch_phi, &self.scratch);
        }
        if !self.valid[n] {
            self.table[n] = process_noise(omega0_rad_s, dt, false, q);
            self.phi[n] = TransitionCoeffs::new(omega0_rad_s, dt);
            self.valid[n] = true;
        }
        if sps_denied {
            self.scratch = process_noise(omega0_rad_s, dt, true, q);
            return (&self.phi[n], &self.scratch);
        }
        (&self.phi[n], &self.table[n])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn structured_propagation_matches_dense() {
        let w = 2.0 * core::f64::consts::PI / 6080.929;
        let mut p = Mat12::zeros();
        for i in 0..idx::N {
            for j in 0..idx::N {
                p[(i, j)] =
                    1e-3 * (((i * 7 + j * 3) % 11) as f64 - 5.0) + if i == j { 1.0 } else { 0.0 };
            }
        }
        let p = (p + p.transpose()) * 0.5;
        let mut q = Mat12::zeros();
        for i in 0..idx::N {
            for j in 0..idx::N {
                q[(i, j)] = 1e-4 * (((i * 5 + j * 5) % 7) as f64 - 3.0);
            }
            q[(i, i)] += 1e-3;
        }
        // Outside the blocks {attitude, drift}, (ω0E, ω̇0E), (φ_E, φ̇_E), (θ_E, θ̇_E) the
        // process noise with SPS is exactly zero, which `propagate` relies on.
        let block = |i: usize| if i < 6 { 0 } else { i / 2 };
        let noise = ProcessNoise {
            att_rad2_s: 1e-13,
            drift_rad2_s3: 1e-24,
            omega0e: 4e-24,
            es_sys: 4e-22,
        };
        for dt in [0.032768, 0.262144, 30.0] {
            let qd = process_noise(w, dt, false, &noise);
            for i in 0..idx::N {
                for j in 0..idx::N {
                    if block(i) != block(j) {
                        assert_eq!(qd[(i, j)], 0.0, "Q[{i}][{j}] with SPS");
                    }
                }
            }
        }
        let q_dense = q;
        for denied in [false, true] {
            // The dense Q with SPS denied (every entry used); its block part otherwise.
            let q = Mat12::from_fn(|i, j| {
                if denied || block(i) == block(j) {
                    q_dense[(i, j)]
                } else {
                    0.0
                }
            });
            for dt in [0.032768, 0.262144, 30.0] {
                let coef = TransitionCoeffs::new(w, dt);
                let phi = coef.matrix(denied);
                assert_eq!(phi, transition(w, dt, denied));
                let dense = phi * p * phi.transpose() + q;
                let mut fast = p;
                propagate(&coef, denied, &mut fast, &q);
                assert!(
                    (dense - fast).abs().max() < 1e-15 * dense.abs().max(),
                    "denied={denied} dt={dt}: {:e}",
                    (dense - fast).abs().max()
                );
                assert_eq!(fast, fast.transpose(), "exactly symmetric");
            }
        }
    }

    #[test]
    fn cache_serves_the_direct_computation() {
        let w = 2.0 * core::f64::consts::PI / 6080.929;
        let cyc = 0.032768;
        let q = ProcessNoise {
            att_rad2_s: 1e-13,
            drift_rad2_s3: 1e-24,
            omega0e: 4e-24,
            es_sys: 4e-22,
        };
        let mut cache = NoiseCache::default();
        for _ in 0..2 {
            for (n, denied) in [(8, false), (7, false), (8, true), (41, false), (45, true)] {
                let dt = f64::from(n) * cyc;
                let (phi, qd) = cache.get_model(w, n, cyc, denied, &q);
                assert_eq!(*phi, TransitionCoeffs::new(w, dt));
                assert_eq!(*qd, process_noise(w, dt, denied, &q));
            }
        }
    }
}
