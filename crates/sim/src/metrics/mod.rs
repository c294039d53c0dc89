//! Streaming metrics (docs/model.md#metrics): RMS, max |·| and the 99.73rd percentile of
//! |·| ("3σ") per axis, accumulated at every flight-software cycle of the
//! steady-state window without storing the samples; filter consistency
//! (NEES, NIS) against χ² bounds.
//!
//! ## Percentile
//! [`Accumulator`] bins |x| in a log-linear histogram built on the IEEE-754
//! bit pattern: the binary exponent (2⁻⁴⁰ … 2²⁴ of the input unit) and the top
//! [`SUB_BITS`] mantissa bits, so each bin spans a relative width of
//! 2⁻⁹ ≈ 0.2 %. The percentile p is the nearest-rank order statistic
//! `x_(⌈p n⌉)`; the histogram returns the midpoint of the bin holding that
//! rank, clamped to the exact running min/max, so its relative error is at
//! most 2⁻¹⁰ ≈ 0.1 % (values below 2⁻⁴⁰ share bin 0 and are reported as
//! the exact min when they hold the rank). The bin index is a direct
//! computation on the bits (shift, saturating subtract, min), no search; the
//! bins are stored rotated so that, for a value inside the range, the
//! storage slot is just the shifted bits masked (see [`Lanes::push`]).
//! Memory: 32 768 `u32` = 128 KiB per accumulator (per axis).
//!
//! [`LaneMoments`] is the histogram-free part (count, mean, RMS, max) of `K`
//! quantities pushed together, the one copy of that arithmetic; [`Moments`]
//! is one lane of it, used alone for quantities whose percentiles are not
//! reported (the ω0E comparisons). [`Lanes`] adds min |·| and the histograms;
//! [`Accumulator`] is one lane of it, [`Axes3`] three (one finiteness branch
//! per 3-vector instead of one per component, a shared count).
//!
//! ## Consistency
//! NEES ε = eᵀP⁻¹e with e the 6-vector of attitude and drift errors and P
//! the filter's 6×6 covariance (Cholesky; a non-positive-definite P is
//! counted as `n_singular`); NIS values are the flight software's own
//! (2 dof each). For each, the fraction of samples inside the two-sided
//! 95 % χ² interval of a single sample, the mean and the count are reported.
//! χ² quantiles are tabulated below for 2 and 6 dof (independent oracle:
//! standard tables, e.g. NIST/SEMATECH e-Handbook §1.3.6.7.4).
//!
//! Verified by `crates/sim/tests/metrics.rs` against a brute-force sort of
//! synthetic data (RMS exact to 1e-12, p99.73 to 0.1 %).

pub mod cycle;
pub mod drift;
pub mod summary;
pub mod windowed;

use serde::Serialize;

/// Mantissa bits per octave.
pub const SUB_BITS: u32 = 9;
const SUB: usize = 1 << SUB_BITS;
/// Lowest binary exponent resolved (values below share bin 0).
const EXP_MIN: i32 = -40;
/// Highest binary exponent resolved (values above share the last bin).
const EXP_MAX: i32 = 24;
const N_OCT: usize = (EXP_MAX - EXP_MIN) as usize;
/// Number of histogram bins.
pub const N_BINS: usize = N_OCT * SUB;

/// The percentile quoted as "3σ" (docs/model.md#metrics).
pub const P9973: f64 = 0.9973;

/// Streaming statistics of one scalar: [`Moments`] (count, mean, RMS, max |·|) plus min |·|
/// and a histogram of |·| for the percentiles ([`Lanes`] with one lane).
#[derive(Clone, Default)]
pub struct Accumulator {
    lanes: Lanes<1>,
}

impl std::fmt::Debug for Accumulator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Accumulator")
            .field("n", &self.count())
            .field("rms", &self.rms())
            .field("max", &self.max_abs())
            .finish()
    }
}

/// Bin of `a` (≥ 0, finite): `(exp − EXP_MIN)·SUB + top SUB_BITS mantissa
/// bits`, clamped to the first / last bin. For a non-negative double the
/// bits above the low `52 − SUB_BITS` are exactly `(biased exp)·SUB + sub`,
/// so the index is one shift, one saturating subtraction and one `min`
/// (which also lets the compiler drop the bounds check).
#[inline(always)]
fn bin_of(a: f64) -> usize {
    ((a.to_bits() >> (52 - SUB_BITS)).saturating_sub(((1023 + EXP_MIN) as u64) * SUB as u64))
        .min(N_BINS as u64 - 1) as usize
}

/// Smallest value of the histogram range (the lower edge of bin 0), 2^EXP_MIN.
const BIN_LO: f64 = f64::from_bits(((1023 + EXP_MIN) as u64) << 52);
/// 2^EXP_MAX: the top of the histogram range.
const BIN_TOP: f64 = f64::from_bits(((1023 + EXP_MAX) as u64) << 52);

/// Storage slot of bin `b`: the bins are stored rotated by
/// [`SLOT_ROT`], so that a value's slot is its top bits modulo `N_BINS`
/// ([`slot_in_range`], no subtraction).
#[inline(always)]
fn slot(b: usize) -> usize {
    (b + SLOT_ROT) & (N_BINS - 1)
}
/// `(1023 + EXP_MIN)·SUB mod N_BINS`: the offset between a bin and its slot.
const SLOT_ROT: usize = ((1023 + EXP_MIN) as usize * SUB) % N_BINS;

/// `slot(bin_of(a))` for `0 ≤ a < 2^EXP_MAX` (the caller checked): the lower
/// clamp is done on the value (a float max, which the compiler pairs over
/// two lanes: below 2^EXP_MIN is bin 0); the bin is then
/// `(bits >> (52 − SUB_BITS)) − (1023 + EXP_MIN)·SUB`, in range, and its
/// slot those bits modulo `N_BINS` (a mask, which also spares the bounds
/// check): a shift and an and per lane.
#[inline(always)]
fn slot_in_range(a: f64) -> usize {
    let c = if a > BIN_LO { a } else { BIN_LO };
    (c.to_bits() >> (52 - SUB_BITS)) as usize & (N_BINS - 1)
}
const _: () = assert!(N_BINS.is_power_of_two());

/// [`slot_in_range`] without the lower clamp: the same slot for
/// `2^EXP_MIN ≤ a < 2^EXP_MAX` (the caller checks), some valid slot for any
/// other `a` (masked).
#[inline(always)]
fn slot_unclamped(a: f64) -> usize {
    (a.to_bits() >> (52 - SUB_BITS)) as usize & (N_BINS - 1)
}

/// Lower and upper edge of a bin.
fn bin_edges(i: usize) -> (f64, f64) {
    let oct = (i / SUB) as i32 + EXP_MIN;
    let sub = (i % SUB) as f64;
    let base = 2f64.powi(oct);
    (
        base * (1.0 + sub / SUB as f64),
        base * (1.0 + (sub + 1.0) / SUB as f64),
    )
}

impl Accumulator {
    /// Empty accumulator (allocates its histogram once).
    pub fn new() -> Self {
        Accumulator {
            lanes: Lanes::new(),
        }
    }

    /// Add one sample (no allocation). Non-finite samples are counted apart
    /// and excluded from the statistics.
    #[inline(always)]
    pub fn push(&mut self, x: f64) {
        self.lanes.push([x]);
    }

    /// Number of finite samples.
    pub fn count(&self) -> u64 {
        self.lanes.count(0)
    }

    /// Number of non-finite samples rejected.
    pub fn nonfinite(&self) -> u64 {
        self.lanes.nonfinite(0)
    }

    /// Root mean square (NaN when empty).
    pub fn rms(&self) -> f64 {
        self.lanes.rms(0)
    }

    /// Mean (NaN when empty).
    pub fn mean(&self) -> f64 {
        self.lanes.mean(0)
    }

    /// Largest |x| (NaN when empty).
    pub fn max_abs(&self) -> f64 {
        self.lanes.max_abs(0)
    }

    /// Nearest-rank percentile `p` ∈ (0, 1] of |x| (NaN when empty).
    pub fn percentile_abs(&self, p: f64) -> f64 {
        self.lanes.percentile_abs(0, p)
    }

    /// The "3σ" value: percentile 99.73 of |x|.
    pub fn p9973(&self) -> f64 {
        self.percentile_abs(P9973)
    }

    /// Summary for output, with every value multiplied by `scale` (unit change).
    pub fn stats(&self, scale: f64) -> Stats {
        self.lanes.stats(0, scale)
    }
}

/// `K` scalars pushed together (one lane each: the axes of a vector), each
/// with the statistics of an [`Accumulator`]: moments ([`LaneMoments`]),
/// min |·| and the histogram of |·|.
///
/// Cost: one branch per push decides that every lane is finite and inside
/// the histogram range (the sum of the |x| is below 2^EXP_MAX) and that no
/// bin can overflow (fewer than `u32::MAX` pushes, so every bin count stays
/// below it); then per lane one add, one multiply-add, a max, a min (SSE2-
/// paired by the compiler) and the bin increment (float max for the lower
/// clamp, shift, mask, add): ~200 instructions for the runner's 12-lane
/// push (callgrind). Otherwise the per-lane path counts the non-finite lanes
/// apart and saturates the bins. [`Self::push_columns`] pushes a batch in
/// one pass, the moments in registers and the bins incremented in the same
/// pass: ~112 per 12-lane sample (callgrind, default run; was ~170 with a
/// moments pass and a bins pass).
#[derive(Clone)]
pub struct Lanes<const K: usize> {
    moments: LaneMoments<K>,
    min_abs: [f64; K],
    bins: Box<[[u32; N_BINS]; K]>,
}

impl<const K: usize> Default for Lanes<K> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const K: usize> Lanes<K> {
    /// Empty (allocates the `K` histograms once).
    pub fn new() -> Self {
        let bins: Box<[[u32; N_BINS]]> = (0..K).map(|_| [0u32; N_BINS]).collect();
        Lanes {
            moments: LaneMoments::new(),
            min_abs: [f64::INFINITY; K],
            bins: bins.try_into().expect("K histograms"),
        }
    }

    /// Add one sample per lane (no allocation). Non-finite samples are
    /// counted apart (per lane) and excluded from that lane's statistics.
    #[inline(always)]
    pub fn push(&mut self, x: [f64; K]) {
        // |x| once for the test, the moments, the min and the bins.
        let mut a = [0.0f64; K];
        for k in 0..K {
            a[k] = x[k].abs();
        }
        // Every lane finite and below 2^EXP_MAX (so inside the histogram
        // range, see `slot_in_range`). NaN fails the comparison; a large
        // but finite sample only takes the per-lane path, which gives the
        // same result.
        let in_range = matches!(
            sum_pairs(&a).partial_cmp(&BIN_TOP),
            Some(std::cmp::Ordering::Less)
        );
        if !in_range || self.moments.n_push >= u32::MAX as u64 {
            self.push_lanewise(x);
            return;
        }
        self.moments.push_finite(&x, &a);
        for k in 0..K {
            self.min_abs[k] = if self.min_abs[k] < a[k] {
                self.min_abs[k]
            } else {
                a[k]
            };
        }
        let bins = &mut *self.bins;
        for k in 0..K {
            // No overflow: a bin count is at most the number of pushes, < u32::MAX here.
            bins[k][slot_in_range(a[k])] += 1;
        }
    }

    /// Push `n ≤ N` samples given lane by lane (`cols[k][j]` is lane `k`
    /// of sample `j`): the same statistics as `push` of samples `0 … n−1`
    /// in that order (every sum in the same order, bit for bit), cheaper:
    /// one pass over the samples, two lanes at a time, with the moments in
    /// registers (SSE2 pairs) and each sample's bin incremented in the same
    /// pass (shift, mask, increment: no lower clamp; the samples below
    /// 2^EXP_MIN, which the batch's min |x| reveals, are moved to bin 0
    /// after the pass).
    ///
    /// The bins are incremented before the batch is known to be in range:
    /// the fast path holds when, after the batch, every lane's Σ x² is
    /// finite (so is every sample: ±∞ and NaN make it ∞ or NaN) and its
    /// max |x| is below 2^EXP_MAX (so every sample is inside the histogram
    /// range, see `slot_in_range`). Otherwise the increments are undone
    /// (the same slots: `slot_in_range` of any value is a valid slot) and
    /// the samples go through `push` one by one. Both tests read the
    /// running statistics, so after a non-finite Σ x² or a max beyond the
    /// range (a sample of 2^24 units or more) every later batch of that
    /// lane group takes the per-sample path: the same statistics, slower.
    /// The counts cannot overflow on the fast path (tested before: fewer
    /// than `u32::MAX` pushes in all). An odd last lane is paired with
    /// itself (the copy's moments discarded, its bin not incremented).
    ///
    /// A full batch (`n ≥ N`) runs the loop with the constant trip count
    /// `N`; a partial one (the end of a run) takes the same code with `n`
    /// out of line.
    #[inline(always)]
    pub fn push_columns<const N: usize>(&mut self, cols: [&[f64; N]; K], n: usize) {
        if n >= N {
            self.push_columns_n(cols, N);
        } else {
            self.push_columns_partial(cols, n);
        }
    }

    /// [`Self::push_columns`] of a partial batch.
    #[cold]
    #[inline(never)]
    fn push_columns_partial<const N: usize>(&mut self, cols: [&[f64; N]; K], n: usize) {
        self.push_columns_n(cols, n);
    }

    /// [`Self::push_columns`] of `n ≤ N` samples.
    #[inline(always)]
    fn push_columns_n<const N: usize>(&mut self, cols: [&[f64; N]; K], n: usize) {
        let n = n.min(N);
        if self.moments.n_push + n as u64 >= u32::MAX as u64 {
            self.push_samples(cols, n);
            return;
        }
        let mut sum = self.moments.sum;
        let mut sum_sq = self.moments.sum_sq;
        let mut max = self.moments.max_abs;
        let mut min = self.min_abs;
        let mut batch_min = [f64::INFINITY; K];
        let bins = &mut *self.bins;
        for k in (0..K).step_by(2) {
            // The second lane of the pair (lane k itself for an odd last lane).
            let k1 = if k + 1 < K { k + 1 } else { k };
            let (c0, c1) = (cols[k], cols[k1]);
            let (lo, hi) = bins.split_at_mut(k + 1);
            let b0 = &mut lo[k];
            // `None` for an odd last lane (its bin is b0).
            let mut b1 = hi.first_mut();
            // `mn`: the batch's min |x| (merged with the running min after).
            let (mut s, mut q, mut mx, mut mn) = (
                [sum[k], sum[k1]],
                [sum_sq[k], sum_sq[k1]],
                [max[k], max[k1]],
                [f64::INFINITY; 2],
            );
            let mut sample = |j: usize| {
                let x = [c0[j], c1[j]];
                let mut sl = [0usize; 2];
                for l in 0..2 {
                    let a = x[l].abs();
                    s[l] += x[l];
                    q[l] += x[l] * x[l];
                    mx[l] = if mx[l] > a { mx[l] } else { a };
                    mn[l] = if mn[l] < a { mn[l] } else { a };
                    sl[l] = slot_unclamped(a);
                }
                // No overflow: a bin count is at most the number of pushes,
                // < u32::MAX (tested above).
                b0[sl[0]] += 1;
                if let Some(b1) = b1.as_deref_mut() {
                    b1[sl[1]] += 1;
                }
            };
            // Two samples per trip (in order): half the loop overhead.
            let mut j = 0;
            while j + 2 <= n {
                sample(j);
                sample(j + 1);
                j += 2;
            }
            if j < n {
                sample(j);
            }
            (sum[k1], sum_sq[k1], max[k1], batch_min[k1]) = (s[1], q[1], mx[1], mn[1]);
            (sum[k], sum_sq[k], max[k], batch_min[k]) = (s[0], q[0], mx[0], mn[0]);
        }
        // NaN fails the comparisons.
        let in_range = (0..K).all(|k| (sum_sq[k] < f64::INFINITY) & (max[k] < BIN_TOP));
        if !in_range {
            self.undo_bins(cols, n);
            self.push_samples(cols, n);
            return;
        }
        // Every sample finite: the min of the running and the batch min
        // is the min over both (the same value as sample by sample).
        let mut tiny = false;
        for k in 0..K {
            min[k] = if min[k] < batch_min[k] {
                min[k]
            } else {
                batch_min[k]
            };
            tiny |= batch_min[k] < BIN_LO;
        }
        if tiny {
            self.clamp_bins(cols, n);
        }
        self.moments.n_push += n as u64;
        self.moments.sum = sum;
        self.moments.sum_sq = sum_sq;
        self.moments.max_abs = max;
        self.min_abs = min;
    }

    /// Undo the bin increments of [`Self::push_columns_n`]'s pass.
    #[cold]
    #[inline(never)]
    fn undo_bins<const N: usize>(&mut self, cols: [&[f64; N]; K], n: usize) {
        for k in 0..K {
            for &x in &cols[k][..n] {
                let b = &mut self.bins[k][slot_unclamped(x.abs())];
                *b = b.wrapping_sub(1);
            }
        }
    }

    /// Move the samples below 2^EXP_MIN of [`Self::push_columns_n`]'s pass
    /// (counted at their unclamped slot) to bin 0.
    #[cold]
    #[inline(never)]
    fn clamp_bins<const N: usize>(&mut self, cols: [&[f64; N]; K], n: usize) {
        for k in 0..K {
            for &x in &cols[k][..n] {
                let a = x.abs();
                if a < BIN_LO {
                    let b = &mut self.bins[k][slot_unclamped(a)];
                    *b = b.wrapping_sub(1);
                    self.bins[k][slot_in_range(a)] += 1;
                }
            }
        }
    }

    /// `push` of samples `0 … n−1`.
    #[cold]
    #[inline(never)]
    fn push_samples<const N: usize>(&mut self, cols: [&[f64; N]; K], n: usize) {
        for j in 0..n {
            self.push(std::array::from_fn(|k| cols[k][j]));
        }
    }

    /// [`Self::push`] lane by lane, for non-finite lanes and huge counts.
    #[cold]
    #[inline(never)]
    fn push_lanewise(&mut self, x: [f64; K]) {
        self.moments.push_lanewise(&x);
        for (k, &v) in x.iter().enumerate() {
            if !v.is_finite() {
                continue;
            }
            let a = v.abs();
            if a < self.min_abs[k] {
                self.min_abs[k] = a;
            }
            let b = slot(bin_of(a));
            self.bins[k][b] = self.bins[k][b].saturating_add(1);
        }
    }

    /// Number of finite samples of lane `k`.
    pub fn count(&self, k: usize) -> u64 {
        self.moments.count(k)
    }

    /// Non-finite samples of lane `k`.
    pub fn nonfinite(&self, k: usize) -> u64 {
        self.moments.nonfinite(k)
    }

    /// RMS of lane `k` (NaN when empty).
    pub fn rms(&self, k: usize) -> f64 {
        self.moments.rms(k)
    }

    /// Mean of lane `k` (NaN when empty).
    pub fn mean(&self, k: usize) -> f64 {
        self.moments.mean(k)
    }

    /// Largest |x| of lane `k` (NaN when empty).
    pub fn max_abs(&self, k: usize) -> f64 {
        self.moments.max_abs(k)
    }

    /// Nearest-rank percentile `p` ∈ (0, 1] of |x| of lane `k` (NaN when empty).
    pub fn percentile_abs(&self, k: usize, p: f64) -> f64 {
        let n = self.count(k);
        if n == 0 {
            return f64::NAN;
        }
        let rank = ((p * n as f64).ceil() as u64).clamp(1, n);
        let mut cum = 0u64;
        for i in 0..N_BINS {
            cum += self.bins[k][slot(i)] as u64;
            if cum >= rank {
                if i == 0 {
                    return self.min_abs[k];
                }
                let (lo, hi) = bin_edges(i);
                return (0.5 * (lo + hi)).clamp(self.min_abs[k], self.max_abs(k));
            }
        }
        self.max_abs(k)
    }

    /// Summary of lane `k` for output, every value multiplied by `scale`.
    pub fn stats(&self, k: usize, scale: f64) -> Stats {
        Stats {
            n: self.count(k),
            rms: self.rms(k) * scale,
            max_abs: self.max_abs(k) * scale,
            p9973_abs: self.percentile_abs(k, P9973) * scale,
            mean: self.mean(k) * scale,
        }
    }
}

/// Σ a_k (for a_k = |x_k|: finite iff every lane is finite, or
/// overflowing), summed in two interleaved halves so that the compiler can
/// pair the lanes.
#[inline(always)]
fn sum_pairs<const K: usize>(a: &[f64; K]) -> f64 {
    let mut s = [0.0f64; 2];
    for (k, v) in a.iter().enumerate() {
        s[k & 1] += v;
    }
    s[0] + s[1]
}

/// Count, sum, sum of squares and max |·| of `K` lanes pushed together: the
/// one copy of the moment arithmetic ([`Moments`] is one lane, [`Lanes`]
/// adds the histograms). The count is shared (pushes) minus the per-lane
/// non-finite count.
#[derive(Clone, Copy, Debug)]
pub struct LaneMoments<const K: usize> {
    n_push: u64,
    n_nonfinite: [u64; K],
    sum: [f64; K],
    sum_sq: [f64; K],
    max_abs: [f64; K],
}

impl<const K: usize> Default for LaneMoments<K> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const K: usize> LaneMoments<K> {
    /// Empty.
    pub fn new() -> Self {
        LaneMoments {
            n_push: 0,
            n_nonfinite: [0; K],
            sum: [0.0; K],
            sum_sq: [0.0; K],
            max_abs: [0.0; K],
        }
    }
    /// Add one sample per lane, every one finite (the caller checked).
    #[inline(always)]
    fn push_finite(&mut self, x: &[f64; K], abs: &[f64; K]) {
        self.n_push += 1;
        for (k, &v) in x.iter().enumerate() {
            let a = abs[k];
            self.sum[k] += v;
            self.sum_sq[k] += v * v;
            self.max_abs[k] = if self.max_abs[k] > a {
                self.max_abs[k]
            } else {
                a
            };
        }
    }
    /// Push `n ≤ N` samples given lane by lane (`cols[k][j]` is lane `k` of
    /// sample `j`): the same result as `push` of samples `0 … n−1` in that
    /// order (bit for bit), with the moments of two lanes at a time in
    /// registers over the samples. Fast path when every lane's Σ x² is
    /// finite after the batch (so is every sample); otherwise `push`
    /// sample by sample.
    /// `K` even.
    /// A full batch runs with the constant trip count `N` (as
    /// [`Lanes::push_columns`]).
    #[inline(always)]
    pub fn push_columns<const N: usize>(&mut self, cols: [&[f64; N]; K], n: usize) {
        if n >= N {
            self.push_columns_n(cols, N);
        } else {
            self.push_columns_partial(cols, n);
        }
    }

    /// [`Self::push_columns`] of a partial batch.
    #[cold]
    #[inline(never)]
    fn push_columns_partial<const N: usize>(&mut self, cols: [&[f64; N]; K], n: usize) {
        self.push_columns_n(cols, n);
    }

    /// [`Self::push_columns`] of `n ≤ N` samples.
    #[inline(always)]
    fn push_columns_n<const N: usize>(&mut self, cols: [&[f64; N]; K], n: usize) {
        const { assert!(K.is_multiple_of(2)) };
        let n = n.min(N);
        let (mut sum, mut sum_sq, mut max) = (self.sum, self.sum_sq, self.max_abs);
        for k in (0..K).step_by(2) {
            let (c0, c1) = (cols[k], cols[k + 1]);
            let (mut s, mut q, mut mx) = (
                [sum[k], sum[k + 1]],
                [sum_sq[k], sum_sq[k + 1]],
                [max[k], max[k + 1]],
            );
            for j in 0..n {
                let x = [c0[j], c1[j]];
                for l in 0..2 {
                    let a = x[l].abs();
                    s[l] += x[l];
                    q[l] += x[l] * x[l];
                    mx[l] = if mx[l] > a { mx[l] } else { a };
                }
            }
            (sum[k], sum[k + 1]) = (s[0], s[1]);
            (sum_sq[k], sum_sq[k + 1]) = (q[0], q[1]);
            (max[k], max[k + 1]) = (mx[0], mx[1]);
        }
        // Every sample finite iff every Σ x² is (±∞ and NaN make it ∞ or
        // NaN; NaN fails the comparison). The running Σ x²: once a lane's
        // overflows, every later batch takes the per-sample path (the same
        // statistics, slower).
        if sum_sq.iter().all(|&c| c < f64::INFINITY) {
            self.n_push += n as u64;
            (self.sum, self.sum_sq, self.max_abs) = (sum, sum_sq, max);
        } else {
            for j in 0..n {
                self.push(std::array::from_fn(|k| cols[k][j]));
            }
        }
    }
    /// Add one sample per lane; non-finite lanes are counted apart.
    fn push_lanewise(&mut self, x: &[f64; K]) {
        self.n_push += 1;
        for (k, &v) in x.iter().enumerate() {
            if !v.is_finite() {
                self.n_nonfinite[k] += 1;
                continue;
            }
            let a = v.abs();
            self.sum[k] += v;
            self.sum_sq[k] += v * v;
            if a > self.max_abs[k] {
                self.max_abs[k] = a;
            }
        }
    }
    /// Add one sample per lane.
    #[inline(always)]
    pub fn push(&mut self, x: [f64; K]) {
        let a = x.map(f64::abs);
        if sum_pairs(&a) < f64::INFINITY {
            self.push_finite(&x, &a);
        } else {
            self.push_lanewise(&x);
        }
    }
    /// Lane `k` alone (a copy).
    pub fn lane(&self, k: usize) -> Moments {
        Moments {
            m: LaneMoments {
                n_push: self.n_push,
                n_nonfinite: [self.n_nonfinite[k]],
                sum: [self.sum[k]],
                sum_sq: [self.sum_sq[k]],
                max_abs: [self.max_abs[k]],
            },
        }
    }
    /// Finite samples of lane `k`.
    pub fn count(&self, k: usize) -> u64 {
        self.n_push - self.n_nonfinite[k]
    }
    /// Non-finite samples of lane `k`.
    pub fn nonfinite(&self, k: usize) -> u64 {
        self.n_nonfinite[k]
    }
    /// RMS of lane `k` (NaN when empty).
    pub fn rms(&self, k: usize) -> f64 {
        match self.count(k) {
            0 => f64::NAN,
            n => (self.sum_sq[k] / n as f64).sqrt(),
        }
    }
    /// Mean of lane `k` (NaN when empty).
    pub fn mean(&self, k: usize) -> f64 {
        match self.count(k) {
            0 => f64::NAN,
            n => self.sum[k] / n as f64,
        }
    }
    /// Largest |x| of lane `k` (NaN when empty).
    pub fn max_abs(&self, k: usize) -> f64 {
        match self.count(k) {
            0 => f64::NAN,
            _ => self.max_abs[k],
        }
    }
}

/// Streaming count, mean, RMS and max |·| of one scalar, without the
/// percentile histogram (for quantities whose percentiles are not reported):
/// [`LaneMoments`] with one lane.
#[derive(Clone, Copy, Debug, Default)]
pub struct Moments {
    m: LaneMoments<1>,
}

impl Moments {
    /// Empty.
    pub fn new() -> Self {
        Self::default()
    }
    /// Add one sample (non-finite samples are counted apart and excluded).
    #[inline(always)]
    pub fn push(&mut self, x: f64) {
        self.m.push([x]);
    }
    /// Number of finite samples.
    pub fn count(&self) -> u64 {
        self.m.count(0)
    }
    /// Number of non-finite samples rejected.
    pub fn nonfinite(&self) -> u64 {
        self.m.nonfinite(0)
    }
    /// Root mean square (NaN when empty).
    pub fn rms(&self) -> f64 {
        self.m.rms(0)
    }
    /// Mean (NaN when empty).
    pub fn mean(&self) -> f64 {
        self.m.mean(0)
    }
    /// Largest |x| (NaN when empty).
    pub fn max_abs(&self) -> f64 {
        self.m.max_abs(0)
    }
}

/// Output form of an [`Accumulator`].
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct Stats {
    /// Samples.
    pub n: u64,
    /// RMS.
    pub rms: f64,
    /// max |·|.
    pub max_abs: f64,
    /// 99.73rd percentile of |·|.
    pub p9973_abs: f64,
    /// Mean (sign included).
    pub mean: f64,
}

/// Three accumulators, one per axis (x roll, y pitch, z yaw), pushed together.
#[derive(Clone, Default)]
pub struct Axes3 {
    lanes: Lanes<3>,
}

impl std::fmt::Debug for Axes3 {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Axes3")
            .field("n", &[0, 1, 2].map(|k| self.lanes.count(k)))
            .field("rms", &[0, 1, 2].map(|k| self.lanes.rms(k)))
            .finish()
    }
}

impl Axes3 {
    /// Empty.
    pub fn new() -> Self {
        Axes3 {
            lanes: Lanes::new(),
        }
    }
    /// Add one 3-vector.
    #[inline(always)]
    pub fn push(&mut self, v: [f64; 3]) {
        self.lanes.push(v);
    }
    /// Add `n` 3-vectors given axis by axis ([`Lanes::push_columns`]).
    #[inline(always)]
    pub fn push_columns<const N: usize>(&mut self, cols: [&[f64; N]; 3], n: usize) {
        self.lanes.push_columns(cols, n);
    }
    /// The per-axis statistics (lane k = axis k).
    pub fn lanes(&self) -> &Lanes<3> {
        &self.lanes
    }
    /// Per-axis stats scaled to the output unit.
    pub fn stats(&self, scale: f64, unit: &'static str) -> AxesStats {
        AxesStats {
            unit,
            roll_x: self.lanes.stats(0, scale),
            pitch_y: self.lanes.stats(1, scale),
            yaw_z: self.lanes.stats(2, scale),
        }
    }
}

/// Per-lane statistics of a lane group ([`Lanes`] of any width), for [`AxesView`].
pub trait LaneStats {
    /// Summary of lane `k`, every value multiplied by `scale`.
    fn lane_stats(&self, k: usize, scale: f64) -> Stats;
}

impl<const K: usize> LaneStats for Lanes<K> {
    fn lane_stats(&self, k: usize, scale: f64) -> Stats {
        self.stats(k, scale)
    }
}

impl<const K: usize> std::fmt::Debug for Lanes<K> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Lanes")
            .field("n", &(0..K).map(|k| self.count(k)).collect::<Vec<_>>())
            .field("rms", &(0..K).map(|k| self.rms(k)).collect::<Vec<_>>())
            .finish()
    }
}

/// Three consecutive lanes (x, y, z) of a lane group: one 3-vector metric
/// of several pushed together.
#[derive(Clone, Copy)]
pub struct AxesView<'a> {
    lanes: &'a dyn LaneStats,
    first: usize,
}

impl<'a> AxesView<'a> {
    /// Lanes `first`, `first + 1`, `first + 2` of `lanes`.
    pub fn new(lanes: &'a dyn LaneStats, first: usize) -> Self {
        AxesView { lanes, first }
    }
    /// Per-axis stats scaled to the output unit.
    pub fn stats(&self, scale: f64, unit: &'static str) -> AxesStats {
        AxesStats {
            unit,
            roll_x: self.lanes.lane_stats(self.first, scale),
            pitch_y: self.lanes.lane_stats(self.first + 1, scale),
            yaw_z: self.lanes.lane_stats(self.first + 2, scale),
        }
    }
}

/// Output form of [`Axes3`].
#[derive(Clone, Copy, Debug, Serialize)]
pub struct AxesStats {
    /// Unit of every number.
    pub unit: &'static str,
    /// x (roll).
    pub roll_x: Stats,
    /// y (pitch).
    pub pitch_y: Stats,
    /// z (yaw).
    pub yaw_z: Stats,
}

impl AxesStats {
    /// Per-axis stats in x, y, z order.
    pub fn axes(&self) -> [&Stats; 3] {
        [&self.roll_x, &self.pitch_y, &self.yaw_z]
    }
}

/// Two-sided 95 % χ² interval [χ²(0.025), χ²(0.975)] for `dof` degrees of
/// freedom (tabulated for 1 ..= 6).
pub fn chi2_95(dof: usize) -> (f64, f64) {
    match dof {
        1 => (0.000982, 5.0239),
        2 => (0.050636, 7.3778),
        3 => (0.215795, 9.3484),
        4 => (0.484419, 11.1433),
        5 => (0.831212, 12.8325),
        6 => (1.237344, 14.4494),
        _ => (f64::NAN, f64::NAN),
    }
}

/// Chunks kept by [`BatchMeans`].
const BATCH_CHUNKS: usize = 64;
/// Batches of the single-run consistency test ([`Verdict`]).
pub const VERDICT_BATCHES: usize = 8;
/// Student's t, 97.5 % quantile, 7 degrees of freedom (`VERDICT_BATCHES − 1`): 2.3646
/// (scipy.stats.t.ppf(0.975, 7) = 2.364624).
const T_975_7: f64 = 2.364624;
/// A filter whose σ is off by more than this factor (either way) is practically inconsistent:
/// its mean NEES is outside [dof / 1.5², 1.5² dof].
pub const VERDICT_SIGMA_FACTOR: f64 = 1.5;

/// Streaming batch means of a time-correlated series in fixed memory: sums over chunks of
/// `len` samples; when the 64 chunks are full, neighbours merge and `len` doubles. So the
/// whole run is covered by at most 64 equal chunks, whatever its length, without allocation.
#[derive(Clone, Copy, Debug)]
pub struct BatchMeans {
    sums: [f64; BATCH_CHUNKS],
    filled: usize,
    len: u64,
    cur_sum: f64,
    cur_n: u64,
}

impl Default for BatchMeans {
    fn default() -> Self {
        BatchMeans {
            sums: [0.0; BATCH_CHUNKS],
            filled: 0,
            len: 1,
            cur_sum: 0.0,
            cur_n: 0,
        }
    }
}

impl BatchMeans {
    /// Add one sample.
    #[inline]
    pub fn push(&mut self, v: f64) {
        self.cur_sum += v;
        self.cur_n += 1;
        if self.cur_n == self.len {
            self.close_chunk();
        }
    }

    #[cold]
    fn close_chunk(&mut self) {
        self.sums[self.filled] = self.cur_sum;
        self.filled += 1;
        (self.cur_sum, self.cur_n) = (0.0, 0);
        if self.filled == BATCH_CHUNKS {
            for i in 0..BATCH_CHUNKS / 2 {
                self.sums[i] = self.sums[2 * i] + self.sums[2 * i + 1];
            }
            self.filled = BATCH_CHUNKS / 2;
            self.len *= 2;
        }
    }

    /// The means of `b` equal consecutive batches of the completed chunks (a remainder of
    /// fewer than `b` chunks, and the open chunk, left out); `None` with fewer than `b` chunks.
    pub fn batches(&self, b: usize) -> Option<Vec<f64>> {
        let per = self.filled / b.max(1);
        if b == 0 || per == 0 {
            return None;
        }
        let n = (per as u64 * self.len) as f64;
        Some(
            (0..b)
                .map(|k| self.sums[k * per..(k + 1) * per].iter().sum::<f64>() / n)
                .collect(),
        )
    }
}

/// Fewest samples for a single-run verdict: 8 batches of 1,024 (NEES every 8th cycle: 36 min).
pub const VERDICT_MIN_SAMPLES: u64 = (VERDICT_BATCHES as u64) * 1024;
/// With 8 batches, at least this many on the same side beyond the practical band make the
/// sign test significant (P(≥ 7 of 8) = 9/256 = 0.035 for a consistent filter, either side 0.07).
const SIGN_TEST_MIN: usize = 7;

/// The single-run consistency verdict of a NEES or NIS series (docs/model.md#consistency).
///
/// The series is strongly time-correlated, so its samples are not independent and the
/// per-sample χ² bounds say little about its mean. The run is cut into
/// [`VERDICT_BATCHES`] equal batches; the batch means are close to independent when a batch is
/// much longer than the correlation time. The filter is **inconsistent** when its σ scale
/// √(ȳ / dof) is off by more than [`VERDICT_SIGMA_FACTOR`] (practically) and either:
/// - the batch-means t test rejects, |t| > t₀.₉₇₅(7), t = (ȳ − dof) / (s_b / √8); or
/// - the sign test does: at least 7 of the 8 batch means are beyond the same side of the
///   practical band (a diverging or jumping NEES widens s_b so that t stays small; the signs
///   do not).
///
/// Not evaluated below [`VERDICT_MIN_SAMPLES`] samples. Correlation longer than a batch (an
/// error that persists for the whole run) is not seen by the batches; the Monte Carlo's
/// ensemble NEES is the test for that.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct Verdict {
    /// Whether the test could be made (at least [`VERDICT_MIN_SAMPLES`] samples).
    pub evaluated: bool,
    /// `Some(false)` when the filter is inconsistent by the rule above, `Some(true)` when its σ
    /// scale is within the practical band; `None` when not evaluated, or when the σ scale is off
    /// but neither test rejects (the batches disagree: undetermined).
    pub consistent: Option<bool>,
    /// √(mean / dof): the factor by which the filter's σ under-states (> 1) or over-states
    /// (< 1) its error.
    pub sigma_scale: f64,
    /// The batch-means t statistic.
    pub t: f64,
    /// Batch means above / below the practical band [dof / 1.5², 1.5² dof].
    pub batches_above_below: [usize; 2],
    /// Batches used.
    pub batches: usize,
}

impl Verdict {
    /// True when evaluated and inconsistent.
    pub fn inconsistent(&self) -> bool {
        self.consistent == Some(false)
    }

    /// True when evaluated, practically off, and neither test rejects.
    pub fn undetermined(&self) -> bool {
        self.evaluated && self.consistent.is_none()
    }

    fn of(b: &BatchMeans, n: u64, dof: usize, mean: f64) -> Verdict {
        let sigma_scale = (mean / dof as f64).sqrt();
        let mut v = Verdict {
            evaluated: false,
            consistent: None,
            sigma_scale,
            t: f64::NAN,
            batches_above_below: [0, 0],
            batches: 0,
        };
        let Some(y) = b
            .batches(VERDICT_BATCHES)
            .filter(|_| n >= VERDICT_MIN_SAMPLES)
        else {
            return v;
        };
        let k = y.len() as f64;
        let ybar = y.iter().sum::<f64>() / k;
        let sd = (y.iter().map(|v| (v - ybar).powi(2)).sum::<f64>() / (k - 1.0)).sqrt();
        v.t = (ybar - dof as f64) / (sd / k.sqrt());
        let f2 = VERDICT_SIGMA_FACTOR * VERDICT_SIGMA_FACTOR;
        let (hi, lo) = (dof as f64 * f2, dof as f64 / f2);
        v.batches_above_below = [
            y.iter().filter(|m| **m > hi).count(),
            y.iter().filter(|m| **m < lo).count(),
        ];
        // A NaN t (every batch equal) counts as significant.
        let t_test = v.t.is_nan() || v.t.abs() > T_975_7;
        let sign_test = v.batches_above_below.iter().any(|c| *c >= SIGN_TEST_MIN);
        let practical = !(1.0 / VERDICT_SIGMA_FACTOR..=VERDICT_SIGMA_FACTOR).contains(&sigma_scale);
        v.evaluated = true;
        // Practically off but neither test rejects (the batches disagree): undetermined.
        v.consistent = match (practical, t_test || sign_test) {
            (false, _) => Some(true),
            (true, true) => Some(false),
            (true, false) => None,
        };
        v.batches = y.len();
        v
    }
}

/// Streaming consistency statistic (NEES or NIS) against the 95 % χ² interval.
#[derive(Clone, Copy, Debug)]
pub struct ChiSquareStat {
    dof: usize,
    lo: f64,
    hi: f64,
    n: u64,
    n_inside: u64,
    n_above: u64,
    sum: f64,
    n_invalid: u64,
    batches: BatchMeans,
}

impl ChiSquareStat {
    /// For `dof` degrees of freedom.
    pub fn new(dof: usize) -> Self {
        let (lo, hi) = chi2_95(dof);
        ChiSquareStat {
            dof,
            lo,
            hi,
            n: 0,
            n_inside: 0,
            n_above: 0,
            sum: 0.0,
            n_invalid: 0,
            batches: BatchMeans::default(),
        }
    }
    /// Add one value; non-finite or negative values are counted as invalid.
    #[inline]
    pub fn push(&mut self, v: f64) {
        if !(v.is_finite() && v >= 0.0) {
            self.n_invalid += 1;
            return;
        }
        self.n += 1;
        self.sum += v;
        self.batches.push(v);
        if v >= self.lo && v <= self.hi {
            self.n_inside += 1;
        } else if v > self.hi {
            self.n_above += 1;
        }
    }
    /// Count an invalid sample (e.g. a singular covariance).
    pub fn push_invalid(&mut self) {
        self.n_invalid += 1;
    }
    /// Output form.
    pub fn summary(&self) -> ChiSquareSummary {
        let n = self.n as f64;
        let mean = if self.n > 0 { self.sum / n } else { f64::NAN };
        ChiSquareSummary {
            dof: self.dof,
            n: self.n,
            mean,
            verdict: Verdict::of(&self.batches, self.n, self.dof, mean),
            expected_mean: self.dof as f64,
            bound_lo: self.lo,
            bound_hi: self.hi,
            fraction_inside: if self.n > 0 {
                self.n_inside as f64 / n
            } else {
                f64::NAN
            },
            fraction_above: if self.n > 0 {
                self.n_above as f64 / n
            } else {
                f64::NAN
            },
            expected_fraction_inside: 0.95,
            n_invalid: self.n_invalid,
        }
    }
}

/// Output form of [`ChiSquareStat`].
#[derive(Clone, Copy, Debug, Serialize)]
pub struct ChiSquareSummary {
    /// Degrees of freedom.
    pub dof: usize,
    /// Samples.
    pub n: u64,
    /// Mean value.
    pub mean: f64,
    /// The single-run verdict on the mean, accounting for the time correlation.
    pub verdict: Verdict,
    /// Expected mean (= dof) for a consistent filter.
    pub expected_mean: f64,
    /// χ²(0.025).
    pub bound_lo: f64,
    /// χ²(0.975).
    pub bound_hi: f64,
    /// Fraction of samples in [lo, hi].
    pub fraction_inside: f64,
    /// Fraction above hi (filter over-confident when ≫ 0.025).
    pub fraction_above: f64,
    /// 0.95.
    pub expected_fraction_inside: f64,
    /// Samples that could not be evaluated (singular covariance, NaN).
    pub n_invalid: u64,
}

/// NEES ε = eᵀP⁻¹e for a 6-vector and a 6×6 covariance (no allocation):
/// Cholesky `L Lᵀ = ½(P + Pᵀ)` column by column (lower triangle, reading
/// `½(P_ij + P_ji)`), the forward substitution `L y = e` folded into it,
/// `ε = |y|²`. `None` when P is not positive definite (a pivot ≤ 0 or NaN),
/// as `nalgebra::Cholesky` would report. ~250 instructions (it runs every
/// [`crate::run::NEES_DECIMATION`]-th cycle); the same value as the
/// nalgebra factorisation to rounding (unit test `nees6_matches_nalgebra`).
pub fn nees6(e: &[f64; 6], p: &[[f64; 6]; 6]) -> Option<f64> {
    let mut l = [[0.0f64; 6]; 6];
    let mut y = [0.0f64; 6];
    let mut eps = 0.0;
    // Fixed trip counts with the triangle as conditions: the compiler
    // unrolls every loop and folds the conditions (no loop left).
    for j in 0..6 {
        let mut d = p[j][j];
        let mut yj = e[j];
        for k in 0..6 {
            if k < j {
                d -= l[j][k] * l[j][k];
                yj -= l[j][k] * y[k];
            }
        }
        if d.is_nan() || d <= 0.0 {
            return None;
        }
        let inv = 1.0 / d.sqrt();
        y[j] = yj * inv;
        eps += y[j] * y[j];
        for i in 0..6 {
            if i > j {
                let mut s = 0.5 * (p[i][j] + p[j][i]);
                for k in 0..6 {
                    if k < j {
                        s -= l[i][k] * l[j][k];
                    }
                }
                l[i][j] = s * inv;
            }
        }
    }
    Some(eps)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Xorshift64 uniform numbers in [0, 1) from `seed` (test data only).
    fn xorshift_unit(seed: u64) -> impl FnMut() -> f64 {
        let mut x = seed;
        move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// `Moments` (and so `Accumulator`, built on it) against the statistics computed directly
    /// over the stored samples; non-finite samples are counted apart.
    #[test]
    fn moments_match_direct_statistics() {
        let xs: Vec<f64> = (0..10_000)
            .map(|k| ((k as f64) * 0.37).sin() * 1e-6 * (1.0 + k as f64))
            .collect();
        let mut m = Moments::new();
        for &x in &xs {
            m.push(x);
        }
        m.push(f64::NAN);
        m.push(f64::INFINITY);
        let n = xs.len() as f64;
        let mean = xs.iter().sum::<f64>() / n;
        let rms = (xs.iter().map(|x| x * x).sum::<f64>() / n).sqrt();
        let max = xs.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        assert_eq!(m.count(), xs.len() as u64);
        assert_eq!(m.nonfinite(), 2);
        assert!((m.mean() - mean).abs() <= 1e-12 * rms);
        assert!((m.rms() - rms).abs() <= 1e-12 * rms);
        assert_eq!(m.max_abs(), max);
        assert!(Moments::new().rms().is_nan());
    }

    /// The hand-written Cholesky NEES against nalgebra's factorisation and
    /// triangular solve (the previous implementation), on random SPD
    /// matrices of widely spread scales (rad² and (rad/s)² blocks) and
    /// asymmetric input; non-positive-definite input gives `None` for both.
    #[test]
    fn batch_means_in_fixed_memory_equal_the_direct_batch_means() {
        for n in [7usize, 64, 65, 200, 1000, 12_345] {
            let x: Vec<f64> = (0..n)
                .map(|i| ((i * 37) % 101) as f64 + 0.25 * i as f64)
                .collect();
            let mut b = BatchMeans::default();
            x.iter().for_each(|v| b.push(*v));
            match b.batches(VERDICT_BATCHES) {
                None => assert!(n < 64, "n = {n}"),
                Some(y) => {
                    // The chunks cover the first filled·len samples; batch k is its k-th eighth.
                    let per = b.filled / VERDICT_BATCHES;
                    let m = per * b.len as usize;
                    for (k, yk) in y.iter().enumerate() {
                        let direct = x[k * m..(k + 1) * m].iter().sum::<f64>() / m as f64;
                        assert!((yk - direct).abs() < 1e-9 * direct.abs(), "n={n} k={k}");
                    }
                    assert!(
                        8 * m <= n && n - 8 * m < n / 2 + 64,
                        "coverage n={n} used {}",
                        8 * m
                    );
                }
            }
        }
    }

    #[test]
    fn nees6_matches_nalgebra() {
        fn oracle(e: &[f64; 6], p: &[[f64; 6]; 6]) -> Option<f64> {
            let m = nalgebra::Matrix6::from_fn(|i, j| p[i][j]);
            let m = 0.5 * (m + m.transpose());
            let chol = nalgebra::Cholesky::new(m)?;
            let v = nalgebra::Vector6::from_column_slice(e);
            let y = chol.l().solve_lower_triangular(&v)?;
            Some(y.norm_squared())
        }
        let mut next = xorshift_unit(0x1234_5678_9abc_def0);
        let mut u = || next() - 0.5;
        for trial in 0..2000 {
            let sc = [1e-5, 1e-5, 1e-5, 1e-8, 1e-8, 1e-8];
            let a: [[f64; 6]; 6] = std::array::from_fn(|i| std::array::from_fn(|_| u() * sc[i]));
            let mut p = [[0.0; 6]; 6];
            for i in 0..6 {
                for j in 0..6 {
                    p[i][j] = (0..6).map(|k| a[i][k] * a[j][k]).sum::<f64>();
                }
                p[i][i] += 1e-3 * sc[i] * sc[i];
            }
            // Slight asymmetry, as a propagated covariance has.
            p[1][4] *= 1.0 + 1e-12;
            let e: [f64; 6] = std::array::from_fn(|i| u() * sc[i]);
            let (a, b) = (nees6(&e, &p).unwrap(), oracle(&e, &p).unwrap());
            assert!((a - b).abs() <= 1e-9 * b, "{trial}: {a} vs {b}");
            let mut bad = p;
            bad[3][3] = -bad[3][3];
            assert!(nees6(&e, &bad).is_none() && oracle(&e, &bad).is_none());
            bad[3][3] = f64::NAN;
            assert!(nees6(&e, &bad).is_none());
        }
    }

    /// `push_columns` against `push` sample by sample (the previous
    /// implementation): every statistic bit for bit, with partial batches,
    /// values spread over 1e-15 … 1e3 (bin 0 and the clamp included), and
    /// batches with a NaN, an infinity or a value beyond the histogram range
    /// (the per-sample fallback).
    #[test]
    fn push_columns_matches_push() {
        let mut u = xorshift_unit(0x9e37_79b9_7f4a_7c15);
        let (mut a, mut b) = (Lanes::<4>::new(), Lanes::<4>::new());
        let (mut a3, mut b3) = (Lanes::<3>::new(), Lanes::<3>::new());
        for batch in 0..300 {
            let n = if batch % 7 == 0 { 13 } else { 32 };
            let mut cols = [[0.0f64; 32]; 4];
            for c in cols.iter_mut() {
                for v in c.iter_mut() {
                    *v = (u() - 0.5) * 10f64.powf(-15.0 + 18.0 * u());
                }
            }
            // A non-finite sample (the bins' increments undone, then the
            // per-sample path) leaves the later batches on the fast path;
            // a finite one beyond the histogram range sends every later
            // batch to the per-sample path (the running max), so it comes
            // last.
            match batch % 50 {
                11 => cols[2][5] = f64::NAN,
                23 => cols[1][0] = f64::NEG_INFINITY,
                _ => {}
            }
            if batch == 290 {
                cols[3][9] = 3.0e7;
            }
            a.push_columns([&cols[0], &cols[1], &cols[2], &cols[3]], n);
            a3.push_columns([&cols[1], &cols[2], &cols[3]], n);
            for j in 0..n {
                b.push([cols[0][j], cols[1][j], cols[2][j], cols[3][j]]);
                b3.push([cols[1][j], cols[2][j], cols[3][j]]);
            }
        }
        // Odd width: the last lane paired with itself.
        for k in 0..3 {
            assert_eq!(a3.count(k), b3.count(k));
            for (p, q) in [
                (a3.rms(k), b3.rms(k)),
                (a3.mean(k), b3.mean(k)),
                (a3.min_abs[k], b3.min_abs[k]),
                (a3.percentile_abs(k, P9973), b3.percentile_abs(k, P9973)),
            ] {
                assert_eq!(p.to_bits(), q.to_bits(), "lane {k} of 3");
            }
            assert!(a3.bins[k] == b3.bins[k], "lane {k} of 3 bins");
        }
        for k in 0..4 {
            assert_eq!(a.count(k), b.count(k));
            assert_eq!(a.nonfinite(k), b.nonfinite(k));
            for (p, q) in [
                (a.rms(k), b.rms(k)),
                (a.mean(k), b.mean(k)),
                (a.max_abs(k), b.max_abs(k)),
                (a.min_abs[k], b.min_abs[k]),
                (a.percentile_abs(k, P9973), b.percentile_abs(k, P9973)),
                (a.percentile_abs(k, 0.5), b.percentile_abs(k, 0.5)),
            ] {
                assert_eq!(p.to_bits(), q.to_bits(), "lane {k}");
            }
            assert!(a.bins[k] == b.bins[k], "lane {k} bins");
        }
        assert_eq!(a.nonfinite(2), 6);
    }

    /// `LaneMoments::push_columns` against `push` sample by sample: bit for
    /// bit, with partial batches and batches holding a NaN or an infinity.
    #[test]
    fn lane_moments_push_columns_matches_push() {
        let mut next = xorshift_unit(0x2545_f491_4f6c_dd1d);
        let mut u = || next() - 0.5;
        let (mut a, mut b) = (LaneMoments::<2>::new(), LaneMoments::<2>::new());
        for batch in 0..200 {
            let n = if batch % 5 == 0 { 7 } else { 32 };
            let mut cols = [[0.0f64; 32]; 2];
            for c in cols.iter_mut() {
                for v in c.iter_mut() {
                    *v = u() * 1e-5;
                }
            }
            match batch % 40 {
                3 => cols[0][4] = f64::NAN,
                17 => cols[1][6] = f64::INFINITY,
                _ => {}
            }
            a.push_columns([&cols[0], &cols[1]], n);
            for j in 0..n {
                b.push([cols[0][j], cols[1][j]]);
            }
        }
        for k in 0..2 {
            assert_eq!(a.count(k), b.count(k));
            assert_eq!(a.nonfinite(k), b.nonfinite(k));
            for (p, q) in [
                (a.rms(k), b.rms(k)),
                (a.mean(k), b.mean(k)),
                (a.max_abs(k), b.max_abs(k)),
            ] {
                assert_eq!(p.to_bits(), q.to_bits(), "lane {k}");
            }
        }
        assert_eq!(a.nonfinite(0), 5);
    }

    /// The bit-shift bin index against the exponent/mantissa decomposition
    /// written out (the previous implementation), on every octave edge, bin
    /// edge neighbourhood and a log-uniform sweep.
    #[test]
    fn bin_of_matches_exponent_mantissa_decomposition() {
        fn reference(a: f64) -> usize {
            let bits = a.to_bits();
            let exp = ((bits >> 52) & 0x7ff) as i32 - 1023;
            if exp < EXP_MIN {
                return 0;
            }
            if exp >= EXP_MAX {
                return N_BINS - 1;
            }
            let sub = ((bits >> (52 - SUB_BITS)) & (SUB as u64 - 1)) as usize;
            (exp - EXP_MIN) as usize * SUB + sub
        }
        let mut xs = vec![
            0.0,
            f64::MIN_POSITIVE,
            5e-324,
            f64::MAX,
            1.0,
            2f64.powi(EXP_MIN),
        ];
        for e in (EXP_MIN - 3)..(EXP_MAX + 3) {
            let b = 2f64.powi(e);
            for k in 0..SUB {
                let x = b * (1.0 + k as f64 / SUB as f64);
                xs.extend([
                    x,
                    f64::from_bits(x.to_bits() - 1),
                    f64::from_bits(x.to_bits() + 1),
                ]);
            }
        }
        for k in 0..200_000 {
            xs.push(10f64.powf(-16.0 + 24.0 * k as f64 / 200_000.0));
        }
        for &x in &xs {
            assert_eq!(bin_of(x), reference(x), "{x:e}");
        }
        for x in xs {
            if x < BIN_TOP {
                assert_eq!(slot_in_range(x), slot(reference(x)), "{x:e}");
            }
        }
        // The slots are a permutation of the bins.
        let mut seen = vec![false; N_BINS];
        for b in 0..N_BINS {
            assert!(!std::mem::replace(&mut seen[slot(b)], true));
        }
    }
}
