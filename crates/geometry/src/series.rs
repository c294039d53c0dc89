//! # The Taylor series of the small-angle rotations: one formulation each
//!
//! Every small-angle helper of the workspace (the rotation vector ↔
//! quaternion ↔ Gibbs vector conversions of [`crate::small_angle`], the truth
//! attitude step's Magnus rotation, the flight software's orbit-frame
//! rotation and its atan series) evaluates one of these three polynomials in
//! a squared small quantity, by Horner's rule from the highest kept term,
//! with the coefficients as correctly rounded constants. `N` is the number
//! of terms kept (`k = 0 … N − 1`); the caller picks it for its range from
//! the table, where the first neglected term is at most 2e-17 relative (and
//! in all rows but one below 1e-18; half an ulp is 1.1e-16), so the
//! truncation is exact in double precision, and two callers that keep the
//! same `N` get the same bits:
//!
//! | series | equation | `N` | range | first neglected term |
//! |---|---|---|---|---|
//! | [`half_angle_cos_sinc`] | `cos(θ/2) = Σ (−y)^k/(2k)!`, `sin(θ/2)/θ = ½ Σ (−y)^k/(2k+1)!`, `y = θ²/4` | 3 | θ < 2e-3 | `y³/6! ≤ 1.4e-21` |
//! | | | 5 | θ ≤ 0.1 | `y⁵/10! ≤ 2.7e-20` |
//! | [`atan_over_x`] | `atan(x)/x = Σ (−x²)^k/(2k+1)` | 3 | x ≤ 1e-3 (θ = 2 atan x ≤ 2e-3) | `x⁶/7 ≤ 1.5e-19` |
//! | | | 5 | x ≤ 0.02 | `x¹⁰/11 ≤ 1e-18` |
//! | | | 6 | x < 0.05 (relative to `atan x`) | `x¹²/13 ≤ 2e-17`, 1/5 ulp |
//! | | | 7 | x ≤ 0.05 (θ ≤ 0.1) | `x¹⁴/15 ≤ 4.1e-20` |
//! | [`half_tan_over_x`] | `½ tan(u)/u = ½ Σ c_k u^{2k}`, `c = 1, 1/3, 2/15, 17/315, 62/2835, 1382/155925` | 3 | u ≤ 1e-3 (θ = 2u ≤ 2e-3) | `½ · 17/315 · u⁶ ≤ 2.7e-20` |
//! | | | 6 | u ≤ 0.05 (θ ≤ 0.1) | `½ · 21844/6081075 · u¹² ≤ 4.4e-19` |
//!
//! (The truth attitude step's fast path folds its quaternion normalisation
//! into the coefficients of its own two-term half-angle series,
//! `dynamics/principal.rs`; that is part of the step's arithmetic, not a
//! helper.) No allocation, no branches, no calls: the term count is a
//! constant, so each instantiation compiles to straight-line code.

/// `1/(2k)!`, k = 0 … 4: the cosine's coefficients.
const COS: [f64; 5] = [1.0, 1.0 / 2.0, 1.0 / 24.0, 1.0 / 720.0, 1.0 / 40_320.0];
/// `1/(2k+1)!`, k = 0 … 4: those of `sin(u)/u`.
const SINC: [f64; 5] = [1.0, 1.0 / 6.0, 1.0 / 120.0, 1.0 / 5040.0, 1.0 / 362_880.0];
/// `1/(2k+1)`, k = 0 … 6.
const ATAN: [f64; 7] = [
    1.0,
    1.0 / 3.0,
    1.0 / 5.0,
    1.0 / 7.0,
    1.0 / 9.0,
    1.0 / 11.0,
    1.0 / 13.0,
];
/// `½ c_k` of `tan(u)/u`, k = 0 … 5 (the ½ folded in).
const HALF_TAN: [f64; 6] = [
    0.5,
    0.5 / 3.0,
    1.0 / 15.0,
    8.5 / 315.0,
    31.0 / 2835.0,
    691.0 / 155_925.0,
];

/// `Σ_{k<N} c_k t^k` by Horner's rule, `c0 + t (c1 + t (c2 + …))`. The
/// alternating series pass `−t`: `c + (−t) a` is `c − t a` to the bit.
#[inline(always)]
fn horner<const N: usize, const M: usize>(c: &[f64; M], t: f64) -> f64 {
    const { assert!(N >= 1 && N <= M, "more terms than the series has") };
    let mut acc = c[N - 1];
    let mut k = N - 1;
    while k > 0 {
        k -= 1;
        acc = c[k] + t * acc;
    }
    acc
}

/// `(cos(θ/2), sin(θ/2)/θ)` from `θ²`, `N` terms (≤ 5) of each series in
/// `y = θ²/4` (range of each `N`: the module table).
#[inline(always)]
pub fn half_angle_cos_sinc<const N: usize>(theta_sq: f64) -> (f64, f64) {
    let y = 0.25 * theta_sq;
    (horner::<N, 5>(&COS, -y), 0.5 * horner::<N, 5>(&SINC, -y))
}

/// `atan(x)/x` from `x²`, `N` terms (≤ 7; range: the module table).
#[inline(always)]
pub fn atan_over_x<const N: usize>(x_sq: f64) -> f64 {
    horner::<N, 7>(&ATAN, -x_sq)
}

/// `½ tan(u)/u` from `u²`, `N` terms (≤ 6; range: the module table).
#[inline(always)]
pub fn half_tan_over_x<const N: usize>(u_sq: f64) -> f64 {
    horner::<N, 6>(&HALF_TAN, u_sq)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against the functions they expand, over each `N`'s range (and the
    /// written-out forms the callers had before, bit for bit).
    #[test]
    fn series_match_their_functions() {
        for k in 0..=200 {
            let th = 0.1 * k as f64 / 200.0;
            let (c, s) = half_angle_cos_sinc::<5>(th * th);
            let (sn, cs) = (0.5 * th).sin_cos();
            assert!((c - cs).abs() <= 1.2e-16, "θ {th}");
            let sinc = if th > 0.0 { sn / th } else { 0.5 };
            assert!((s - sinc).abs() <= 1.2e-16, "θ {th}");
            let x = 0.5 * th;
            let a = if x > 0.0 { x.atan() / x } else { 1.0 };
            assert!((atan_over_x::<7>(x * x) - a).abs() <= 2.3e-16, "x {x}");
            let t = if x > 0.0 { 0.5 * x.tan() / x } else { 0.5 };
            assert!((half_tan_over_x::<6>(x * x) - t).abs() <= 1.2e-16, "u {x}");
            let y = 0.25 * th * th;
            let written =
                1.0 - y * (1.0 / 2.0 - y * (1.0 / 24.0 - y * (1.0 / 720.0 - y * (1.0 / 40_320.0))));
            assert_eq!(c.to_bits(), written.to_bits());
            let t = x * x;
            let written =
                1.0 - t * (1.0 / 3.0 - t * (1.0 / 5.0 - t * (1.0 / 7.0 - t * (1.0 / 9.0))));
            assert_eq!(atan_over_x::<5>(t).to_bits(), written.to_bits());
        }
        for k in 0..=100 {
            let th = 2e-3 * k as f64 / 100.0;
            let (c3, s3) = half_angle_cos_sinc::<3>(th * th);
            let (c5, s5) = half_angle_cos_sinc::<5>(th * th);
            assert!((c3 - c5).abs() <= 1.2e-16 && (s3 - s5).abs() <= 1.2e-16);
            let x2 = 0.25 * th * th;
            assert!((atan_over_x::<3>(x2) - atan_over_x::<7>(x2)).abs() <= 1.2e-16);
            assert!((half_tan_over_x::<3>(x2) - half_tan_over_x::<6>(x2)).abs() <= 1.2e-16);
        }
    }
}
