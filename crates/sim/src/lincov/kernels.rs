//! The dense kernels of a LinCov block: `Φ v`, `y += x`, `x P` and the
//! covariance step `P ← Φ P Φᵀ + Q`, on column-major matrices whose dynamic
//! part is padded to a multiple of [`LANES`] rows (a block's padding states
//! are zero: [`super::engine`]), so that every inner loop runs over whole
//! chunks of four, with no tail and no branch.
//!
//! Each kernel is compiled twice: for the baseline x86-64 target and, on
//! x86-64 CPUs that have it, with AVX2, chosen at run time. The two give
//! the same bits: every element is a product and a sum in the same order
//! (Rust never contracts them into fused multiply–adds), only four at a
//! time instead of two.

/// Rows per chunk; a block's dynamic part is padded to a multiple of it.
pub const LANES: usize = 4;

/// `n` rounded up to a whole number of chunks.
pub fn padded(n: usize) -> usize {
    n.div_ceil(LANES) * LANES
}

/// Defines `pub fn $name` from the body `$base` (inlined into both copies),
/// with an AVX2 copy chosen at run time on x86-64
/// (`is_x86_feature_detected!` caches its answer).
macro_rules! multiversion {
    ($(#[$meta:meta])* pub fn $name:ident / $base:ident($($arg:ident: $ty:ty),* $(,)?) $body:block) => {
        #[inline(always)]
        fn $base($($arg: $ty),*) $body
        $(#[$meta])*
        pub fn $name($($arg: $ty),*) {
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx2")]
                fn avx2($($arg: $ty),*) {
                    $base($($arg),*)
                }
                if std::arch::is_x86_feature_detected!("avx2") {
                    // SAFETY: the CPU has AVX2 (just checked), the only requirement of `avx2`.
                    return unsafe { avx2($($arg),*) };
                }
            }
            $base($($arg),*)
        }
    };
}

/// `y[..] += a x[..]` over whole chunks (the lengths are equal multiples of [`LANES`]).
#[inline(always)]
fn axpy(y: &mut [f64], x: &[f64], a: f64) {
    for (yc, xc) in y.chunks_exact_mut(LANES).zip(x.chunks_exact(LANES)) {
        for (yi, &xi) in yc.iter_mut().zip(xc) {
            *yi += xi * a;
        }
    }
}

/// `out[..rows] = init + Σ_(l, w) w A[..rows, l]` (`A` column-major, columns
/// `ld` apart; `init` zero when `None`), each row's sum in the terms' order.
/// Blocks of up to 48 rows sum into a fixed-size array ([`combine_reg`]),
/// which the compiler keeps in registers where they suffice (seen in the
/// profile's hot loop for the paper's 16-row block); larger ones
/// accumulate in `out`.
#[inline(always)]
fn combine<I: Iterator<Item = (usize, f64)>>(
    a: &[f64],
    ld: usize,
    rows: usize,
    terms: I,
    init: Option<&[f64]>,
    out: &mut [f64],
) {
    macro_rules! in_registers {
        ($($nc:literal)*) => {
            match rows / LANES {
                $($nc => return combine_reg::<$nc, I>(a, ld, terms, init, out),)*
                _ => {}
            }
        };
    }
    in_registers!(1 2 3 4 5 6 7 8 9 10 11 12);
    match init {
        Some(q) => out[..rows].copy_from_slice(&q[..rows]),
        None => out[..rows].fill(0.0),
    }
    for (l, w) in terms {
        axpy(&mut out[..rows], &a[l * ld..l * ld + rows], w);
    }
}

/// [`combine`] over `NC` chunks held in registers: no store and reload of
/// a partial sum between terms.
#[inline(always)]
fn combine_reg<const NC: usize, I: Iterator<Item = (usize, f64)>>(
    a: &[f64],
    ld: usize,
    terms: I,
    init: Option<&[f64]>,
    out: &mut [f64],
) {
    // Constant trip counts throughout, so that the sums stay in registers.
    let mut acc = [[0.0; LANES]; NC];
    if let Some(q) = init {
        let q = &q[..NC * LANES];
        for (c, ac) in acc.iter_mut().enumerate() {
            for (i, x) in ac.iter_mut().enumerate() {
                *x = q[c * LANES + i];
            }
        }
    }
    for (l, w) in terms {
        let col = &a[l * ld..l * ld + NC * LANES];
        for (c, ac) in acc.iter_mut().enumerate() {
            for (i, x) in ac.iter_mut().enumerate() {
                *x += col[c * LANES + i] * w;
            }
        }
    }
    let out = &mut out[..NC * LANES];
    for (c, ac) in acc.iter().enumerate() {
        for (i, &x) in ac.iter().enumerate() {
            out[c * LANES + i] = x;
        }
    }
}

multiversion! {
    /// `out = Φ v`, `Φ` column-major `n × n`, `n` a multiple of [`LANES`].
    pub fn mat_vec / mat_vec_baseline(phi: &[f64], n: usize, v: &[f64], out: &mut [f64]) {
        combine(phi, n, n, v[..n].iter().copied().enumerate(), None, out)
    }
}

multiversion! {
    /// `y += x` over the first `n` entries, `n` a multiple of [`LANES`].
    pub fn add / add_baseline(y: &mut [f64], x: &[f64], n: usize) {
        for (yi, &xi) in y[..n].iter_mut().zip(&x[..n]) {
            *yi += xi;
        }
    }
}

multiversion! {
    /// `out = Σ_l x_l P[:nd, l]` over `l < nd` (`P` column-major with `k`
    /// rows: `x P_dd` for a symmetric `P_dd`).
    pub fn row_times / row_times_baseline(p: &[f64], k: usize, nd: usize, x: &[f64], out: &mut [f64]) {
        combine(p, k, nd, x[..nd].iter().copied().enumerate(), None, out)
    }
}

multiversion! {
    /// The covariance step of a block of `k` states, `nd` dynamic (a
    /// multiple of [`LANES`], the first `row_nz.len()` of them real, the
    /// rest padding: zero rows and columns everywhere), `P` column-major
    /// `k × k`: `T = Φ [P_dd P_dc]` (`t`: `nd × k`), then the upper triangle
    /// of `P_dd = T_dd Φᵀ + Q` (column j: `Q[:, j] + Σ_l T[:, l] Φ[j, l]`
    /// over the non-zero `Φ[j, l]`, `row_nz[j]`) mirrored, `P_dc = T_dc`,
    /// `P_cd = T_dcᵀ`. The padding's terms, columns and rows (exact zeros)
    /// are skipped.
    pub fn propagate_cov / propagate_cov_baseline(
        phi: &[f64],
        q: &[f64],
        row_nz: &[Vec<usize>],
        nd: usize,
        k: usize,
        p: &mut [f64],
        t: &mut [f64],
    ) {
        let nr = row_nz.len();
        for j in (0..nr).chain(nd..k) {
            let col = &p[j * k..j * k + nr];
            let out = &mut t[j * nd..(j + 1) * nd];
            combine(phi, nd, nd, col.iter().copied().enumerate(), None, out);
        }
        for (j, nz) in row_nz.iter().enumerate() {
            let terms = nz.iter().map(|&l| (l, phi[l * nd + j]));
            let init = &q[j * nd..(j + 1) * nd];
            combine(t, nd, nd, terms, Some(init), &mut p[j * k..j * k + nd]);
        }
        for j in 0..nr {
            for i in 0..j {
                p[i * k + j] = p[j * k + i];
            }
        }
        for j in nd..k {
            for i in 0..nd {
                let v = t[j * nd + i];
                p[j * k + i] = v;
                p[i * k + j] = v;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The kernels against the plain products, on a 6-state block padded to 8, with 2 constants.
    #[test]
    fn kernels_equal_the_plain_products() {
        // 6 real states padded to 8 (zero rows and columns), then 2 constants.
        let (nr, nd, k) = (6, 8, 10);
        let pad = |i: usize| i >= nr && i < nd;
        let phi: Vec<f64> = (0..nd * nd)
            .map(|i| {
                if i % 3 == 0 || pad(i % nd) || pad(i / nd) {
                    0.0
                } else {
                    0.1 * i as f64
                }
            })
            .collect();
        // Symmetric: 0.01 (row + column).
        let q: Vec<f64> = (0..nd * nd)
            .map(|i| {
                if pad(i % nd) || pad(i / nd) {
                    0.0
                } else {
                    0.01 * ((i % nd) + (i / nd)) as f64
                }
            })
            .collect();
        let mut p: Vec<f64> = vec![0.0; k * k];
        for i in (0..k).filter(|&i| !pad(i)) {
            for j in (0..k).filter(|&j| !pad(j)) {
                p[j * k + i] =
                    1.0 / (1.0 + (i as f64 - j as f64).abs()) + if i == j { 2.0 } else { 0.0 };
            }
        }
        let phi_at = |i: usize, l: usize| phi[l * nd + i];
        let row_nz: Vec<Vec<usize>> = (0..nr)
            .map(|j| (0..nr).filter(|&l| phi_at(j, l) != 0.0).collect())
            .collect();
        // Φ_full = [[Φ, 0], [0, I]]: P' = Φ_full P Φ_fullᵀ + [[Q, 0], [0, 0]].
        let full = |i: usize, l: usize| {
            if i < nd && l < nd {
                phi_at(i, l)
            } else if i == l {
                1.0
            } else {
                0.0
            }
        };
        let mut want = vec![0.0; k * k];
        for i in 0..k {
            for j in 0..k {
                let mut s = if i < nd && j < nd { q[j * nd + i] } else { 0.0 };
                for a in 0..k {
                    for b in 0..k {
                        s += full(i, a) * p[b * k + a] * full(j, b);
                    }
                }
                want[j * k + i] = s;
            }
        }
        let mut t = vec![0.0; nd * k];
        propagate_cov(&phi, &q, &row_nz, nd, k, &mut p, &mut t);
        for (g, w) in p.iter().zip(&want) {
            assert!((g - w).abs() <= 1e-12 * w.abs().max(1.0), "{g} vs {w}");
        }
        for i in 0..k {
            for j in 0..k {
                assert_eq!(p[j * k + i], p[i * k + j], "symmetric bit for bit");
            }
        }
        let v: Vec<f64> = (0..nd).map(|i| i as f64 - 3.0).collect();
        let mut out = vec![0.0; nd];
        mat_vec(&phi, nd, &v, &mut out);
        for (i, o) in out.iter().enumerate() {
            let w: f64 = (0..nd).map(|l| phi_at(i, l) * v[l]).sum();
            assert!((o - w).abs() <= 1e-12 * w.abs().max(1.0));
        }
    }

    /// The dispatched kernels (AVX2 on a CPU that has it) give the baseline
    /// copies' bits, on a 24-state block with 3 constants (six chunks in
    /// registers) and a 52-state one (beyond the register path).
    #[test]
    fn the_avx2_kernels_give_the_baseline_bits() {
        for (nd, k) in [(24usize, 27usize), (52, 52)] {
            let val = |i: usize| ((i * 7919) % 1000) as f64 / 997.0 - 0.4;
            let phi: Vec<f64> = (0..nd * nd)
                .map(|i| if i % 5 == 0 { 0.0 } else { val(i) })
                .collect();
            let q: Vec<f64> = (0..nd * nd).map(|i| val((i % nd) * (i / nd) + 3)).collect();
            let p0: Vec<f64> = (0..k * k).map(|i| val((i % k) + (i / k) * 31)).collect();
            let row_nz: Vec<Vec<usize>> = (0..nd)
                .map(|j| (0..nd).filter(|&l| phi[l * nd + j] != 0.0).collect())
                .collect();
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            let (mut pa, mut pb) = (p0.clone(), p0.clone());
            let (mut ta, mut tb) = (vec![0.0; nd * k], vec![0.0; nd * k]);
            propagate_cov(&phi, &q, &row_nz, nd, k, &mut pa, &mut ta);
            propagate_cov_baseline(&phi, &q, &row_nz, nd, k, &mut pb, &mut tb);
            assert_eq!(bits(&pa), bits(&pb), "propagate_cov, {nd} states");
            let v: Vec<f64> = (0..nd).map(val).collect();
            let (mut oa, mut ob) = (vec![0.0; nd], vec![0.0; nd]);
            mat_vec(&phi, nd, &v, &mut oa);
            mat_vec_baseline(&phi, nd, &v, &mut ob);
            assert_eq!(bits(&oa), bits(&ob), "mat_vec, {nd} states");
            row_times(&p0, k, nd, &v, &mut oa);
            row_times_baseline(&p0, k, nd, &v, &mut ob);
            assert_eq!(bits(&oa), bits(&ob), "row_times, {nd} states");
            add(&mut oa, &v, nd);
            add_baseline(&mut ob, &v, nd);
            assert_eq!(bits(&oa), bits(&ob), "add, {nd} states");
        }
    }
}
