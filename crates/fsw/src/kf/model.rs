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

/// Exact transition matrix `Φ = exp(A dt)` in closed form.
pub fn transition(omega0_rad_s: f64, dt_s: f64, sps_denied: bool) -> Mat12 {
    let w = omega0_rad_s;
    let (s, c) = (libm::sin(w * dt_s), libm::cos(w * dt_s));
    let mut f = Mat12::identity();
    let (r, p, y) = (idx::ATT.start, idx::ATT.start + 1, idx::ATT.start + 2);
    let b = idx::DRIFT.start;
    // (φ, ψ) rotate: [φ; ψ]' = [[0, ω0], [−ω0, 0]] [φ; ψ] − [b_x; b_z].
    f[(r, r)] = c;
    f[(r, y)] = s;
    f[(y, r)] = -s;
    f[(y, y)] = c;
    // 1 − cos x = 2 sin²(x/2), free of cancellation at ω0Δt ~ 1e-4.
    let sh = libm::sin(0.5 * w * dt_s);
    let one_minus_c = 2.0 * sh * sh;
    let si = s / w; // ∫0^dt cos
    let ci = one_minus_c / w; // ∫0^dt sin
    f[(r, b)] = -si;
    f[(r, b + 2)] = -ci;
    f[(y, b)] = ci;
    f[(y, b + 2)] = -si;
    f[(p, b + 1)] = -dt_s;
    if sps_denied {
        // θ += ∫ ω0E: ω0E(t) = cos(ω0 t) ω0E + sin(ω0 t)/ω0 ω̇0E.
        f[(p, idx::OMEGA0E.start)] = si;
        f[(p, idx::OMEGA0E.start + 1)] = one_minus_c / (w * w);
    }
    for (st, om) in [
        (idx::OMEGA0E.start, w),
        (idx::ES_ROLL.start, 2.0 * w),
        (idx::ES_PITCH.start, 2.0 * w),
    ] {
        let o = oscillator_step(om, dt_s);
        f[(st, st)] = o[0][0];
        f[(st, st + 1)] = o[0][1];
        f[(st + 1, st)] = o[1][0];
        f[(st + 1, st + 1)] = o[1][1];
    }
    f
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

/// `Φ P Φᵀ` using only the non-zeros of `Φ` (about 40 of 144 for this model), exactly equal
/// in value to the dense product up to summation order. Test: `sparse_propagation_matches_dense`.
pub fn propagate_sparse(phi: &Mat12, p: &Mat12) -> Mat12 {
    const N: usize = idx::N;
    // The fixed sparsity pattern of `transition`: row i of Φ combines these rows of its
    // operand (entries outside it are zero by construction; checked in debug builds and by
    // `sparse_propagation_matches_dense`).
    const PAT: [(usize, [usize; 4]); N] = [
        (4, [0, 2, 3, 5]),
        (4, [1, 4, 6, 7]),
        (4, [0, 2, 3, 5]),
        (1, [3, 0, 0, 0]),
        (1, [4, 0, 0, 0]),
        (1, [5, 0, 0, 0]),
        (2, [6, 7, 0, 0]),
        (2, [6, 7, 0, 0]),
        (2, [8, 9, 0, 0]),
        (2, [8, 9, 0, 0]),
        (2, [10, 11, 0, 0]),
        (2, [10, 11, 0, 0]),
    ];
    #[cfg(debug_assertions)]
    for (i, (n, cols)) in PAT.iter().enumerate() {
        for j in 0..N {
            debug_assert!(
                cols[..*n].contains(&j) || phi[(i, j)] == 0.0,
                "Φ({i},{j}) outside the pattern"
            );
        }
    }
    // out_i = Σ_j Φ_ij in_j over whole 12-wide rows (contiguous, vectorisable).
    #[inline(always)]
    fn rows_times(phi: &Mat12, rows: &[[f64; N]; N], out: &mut [[f64; N]; N]) {
        for (i, (n, cols)) in PAT.iter().enumerate() {
            let mut acc = [0.0f64; N];
            for &j in &cols[..*n] {
                let v = phi[(i, j)];
                for (a, x) in acc.iter_mut().zip(&rows[j]) {
                    *a += v * x;
                }
            }
            out[i] = acc;
        }
    }
    // P is symmetric, so its rows are its (contiguous) columns.
    let mut rows = [[0.0f64; N]; N];
    for (j, r) in rows.iter_mut().enumerate() {
        r.copy_from_slice(&p.as_slice()[N * j..N * j + N]);
    }
    // M = Φ P (row-major), then P' = M Φᵀ: column i of P' = Σ_j Φ_ij (column j of M), i.e. the
    // same row operation on the rows of Mᵀ; the result rows are P' columns (column-major).
    let mut m = [[0.0f64; N]; N];
    rows_times(phi, &rows, &mut m);
    for r in 0..N {
        for c in 0..N {
            rows[c][r] = m[r][c];
        }
    }
    rows_times(phi, &rows, &mut m);
    let mut out = Mat12::zeros();
    let o = out.as_mut_slice();
    for (i, col) in m.iter().enumerate() {
        o[N * i..N * i + N].copy_from_slice(col);
    }
    // Exact symmetry (round-off in the two passes differs).
    for j in 1..N {
        for i in 0..j {
            let v = 0.5 * (o[i + N * j] + o[j + N * i]);
            o[i + N * j] = v;
            o[j + N * i] = v;
        }
    }
    out
}

/// Longest propagation (in gyro cycles) served from the process-noise table.
pub const NOISE_TABLE_CYCLES: usize = 40;

/// Discrete process-noise matrices by whole number of gyro cycles: the filter propagates the
/// covariance over `n` cycles (7 or 8 between ES samples, fewer when an SPS or DSS sample comes
/// in between), so each `Q(n·Δt)` is computed once, on first use, and then read from the table.
/// Longer or SPS-denied propagations are computed directly.
#[derive(Clone, Debug)]
pub struct NoiseCache {
    table: [Mat12; NOISE_TABLE_CYCLES + 1],
    valid: [bool; NOISE_TABLE_CYCLES + 1],
    scratch: Mat12,
}

impl Default for NoiseCache {
    fn default() -> Self {
        NoiseCache {
            table: [Mat12::zeros(); NOISE_TABLE_CYCLES + 1],
            valid: [false; NOISE_TABLE_CYCLES + 1],
            scratch: Mat12::zeros(),
        }
    }
}

impl NoiseCache {
    /// `process_noise(ω0, n·cycle, denied, q)`.
    pub fn get(
        &mut self,
        omega0_rad_s: f64,
        n_cycles: u32,
        cycle_s: f64,
        sps_denied: bool,
        q: &ProcessNoise,
    ) -> &Mat12 {
        let dt = f64::from(n_cycles) * cycle_s;
        let n = n_cycles as usize;
        if sps_denied || n > NOISE_TABLE_CYCLES {
            self.scratch = process_noise(omega0_rad_s, dt, sps_denied, q);
            return &self.scratch;
        }
        if !self.valid[n] {
            self.table[n] = process_noise(omega0_rad_s, dt, false, q);
            self.valid[n] = true;
        }
        &self.table[n]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sparse_propagation_matches_dense() {
        let w = 2.0 * core::f64::consts::PI / 6080.929;
        let mut p = Mat12::zeros();
        for i in 0..idx::N {
            for j in 0..idx::N {
                p[(i, j)] =
                    1e-3 * (((i * 7 + j * 3) % 11) as f64 - 5.0) + if i == j { 1.0 } else { 0.0 };
            }
        }
        let p = (p + p.transpose()) * 0.5;
        for denied in [false, true] {
            let phi = transition(w, 0.262144, denied);
            let dense = phi * p * phi.transpose();
            let sparse = propagate_sparse(&phi, &p);
            assert!((dense - sparse).abs().max() < 1e-15, "denied={denied}");
        }
    }
}
