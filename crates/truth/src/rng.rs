//! # Named, seeded random streams — one per noise source
//!
//! Every noise term in the truth world draws from its own [`Stream`], obtained
//! by name from [`RngStreams`]. A stream depends only on
//! `(master_seed, name)`, so
//!
//! * the same master seed gives bit-identical noise on every run and platform;
//! * adding, removing or re-ordering a sensor (or a draw in another sensor)
//!   changes no other stream;
//! * Monte Carlo runs differ only through the master seed.
//!
//! ## Seed derivation (stable, documented; never `std`'s `DefaultHasher`)
//!
//! 1. `h = FNV-1a-64(name bytes)` (offset basis `0xcbf29ce484222325`,
//!    prime `0x100000001b3`).
//! 2. A SplitMix64 generator (Steele, Lea & Flood 2014; the constants of
//!    `java.util.SplittableRandom`) is started at
//!    `x0 = master_seed ^ splitmix64_mix(h)`; four successive outputs
//!    `s0..s3` are drawn.
//! 3. The stream is `Pcg64::new(state = s0·2⁶⁴ + s1, stream = s2·2⁶⁴ + s3)`
//!    (rand_pcg's PCG XSL-RR 128/64). State and increment both come from the
//!    hash so two names never share a state (the PCG docs warn that generators
//!    differing only in the stream parameter may be correlated).
//!
//! The derivation is pinned by the unit test `stream_derivation_is_pinned`
//! (it recomputes the first output from the formulas above with an
//! independent implementation) and `fnv1a_reference_vectors` (published FNV
//! test vectors).
//!
//! ## Registered stream names
//!
//! See [`names`]: one constant per noise source (`gyro/x`, `gyro/bias/x`,
//! `earth_sensor/roll`, `sun_sensor/alpha`, `sps/pos`, ...). Models use these
//! constants so a typo cannot silently alias two sources.
//!
//! ## Normal deviates
//!
//! [`Stream::normal`] returns an N(0, 1) deviate by rand_distr's
//! `StandardNormal` algorithm (the ZIGNOR ziggurat of Doornik 2005 with
//! rand_distr's tables, copied into `ziggurat_tables.rs`), written out here
//! so that the fast path — one 64-bit draw, one table lookup, one multiply and
//! one compare, taken ~98.8 % of the time — is inlined into the sensor models
//! (≈ 25 instructions instead of ≈ 70 through the generic call). The rare
//! paths (wedge rejection, base-strip tail) draw exactly as rand_distr does,
//! so the deviates are **bit-identical** to `rng.sample(StandardNormal)`
//! (unit test `normal_is_bit_identical_to_rand_distr`, 10⁶ draws).
//!
//! Verified by `tests/val_sensors.rs::determinism_*` and the unit tests below.

use crate::ziggurat_tables::{ZIG_NORM_F, ZIG_NORM_R, ZIG_NORM_X};
use rand::distr::Open01;
use rand::{Rng, RngExt};
use rand_pcg::Pcg64;

/// Registered stream names, one per noise source.
pub mod names {
    /// Gyro channel white (angle-random-walk / white rate) noise, per axis.
    pub const GYRO_NOISE: [&str; 3] = ["gyro/x", "gyro/y", "gyro/z"];
    /// Gyro rate random walk (Farrenkopf bias walk), per axis.
    pub const GYRO_BIAS_WALK: [&str; 3] = ["gyro/bias/x", "gyro/bias/y", "gyro/bias/z"];
    /// Gyro first-order Gauss–Markov bias, per axis.
    pub const GYRO_GAUSS_MARKOV: [&str; 3] = ["gyro/gm/x", "gyro/gm/y", "gyro/gm/z"];
    /// The redundant channels 3–5 of the six-channel layout: white noise.
    pub const GYRO_B_NOISE: [&str; 3] = ["gyro/ch3", "gyro/ch4", "gyro/ch5"];
    /// Same, rate random walk.
    pub const GYRO_B_BIAS_WALK: [&str; 3] = ["gyro/bias/ch3", "gyro/bias/ch4", "gyro/bias/ch5"];
    /// Same, Gauss–Markov bias.
    pub const GYRO_B_GAUSS_MARKOV: [&str; 3] = ["gyro/gm/ch3", "gyro/gm/ch4", "gyro/gm/ch5"];
    /// Earth sensor roll white noise.
    pub const EARTH_SENSOR_ROLL: &str = "earth_sensor/roll";
    /// Earth sensor pitch white noise.
    pub const EARTH_SENSOR_PITCH: &str = "earth_sensor/pitch";
    /// Sun sensor alpha white noise.
    pub const SUN_SENSOR_ALPHA: &str = "sun_sensor/alpha";
    /// Sun sensor beta white noise.
    pub const SUN_SENSOR_BETA: &str = "sun_sensor/beta";
    /// SPS position white noise (x, y, z drawn in sequence).
    pub const SPS_POS: &str = "sps/pos";
    /// SPS velocity white noise (x, y, z drawn in sequence).
    pub const SPS_VEL: &str = "sps/vel";
    /// Earth sensor: orbit-to-orbit variation of the 2ω0 amplitude, [roll, pitch]
    /// (one draw per axis and orbit).
    pub const EARTH_SENSOR_AMP_2W0_ORBIT: [&str; 2] = [
        "earth_sensor/roll/amp_2w0_orbit",
        "earth_sensor/pitch/amp_2w0_orbit",
    ];
    /// Earth sensor: first-order Gauss–Markov (coloured) error, [roll, pitch].
    pub const EARTH_SENSOR_COLOURED: [&str; 2] =
        ["earth_sensor/roll/coloured", "earth_sensor/pitch/coloured"];
}

/// FNV-1a 64-bit hash of `bytes`.
pub const fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut i = 0;
    while i < bytes.len() {
        h ^= bytes[i] as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
        i += 1;
    }
    h
}

/// The SplitMix64 output function (finaliser) applied to `z`.
#[inline]
pub const fn splitmix64_mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// One step of a SplitMix64 generator with state `x`: returns the output and
/// advances `x` by the golden gamma.
#[inline]
fn splitmix64_next(x: &mut u64) -> u64 {
    *x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    splitmix64_mix(*x)
}

/// Factory of named streams for one run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RngStreams {
    master_seed: u64,
}

impl RngStreams {
    /// Streams for `master_seed`.
    pub fn new(master_seed: u64) -> Self {
        Self { master_seed }
    }

    /// The master seed.
    pub fn master_seed(&self) -> u64 {
        self.master_seed
    }

    /// The stream registered under `name` (see the module docs for the
    /// derivation). Calling it twice with the same name gives two generators
    /// in the same initial state.
    pub fn stream(&self, name: &str) -> Stream {
        let mut x = self.master_seed ^ splitmix64_mix(fnv1a64(name.as_bytes()));
        let s0 = splitmix64_next(&mut x);
        let s1 = splitmix64_next(&mut x);
        let s2 = splitmix64_next(&mut x);
        let s3 = splitmix64_next(&mut x);
        let state = ((s0 as u128) << 64) | s1 as u128;
        let inc = ((s2 as u128) << 64) | s3 as u128;
        Stream {
            rng: Pcg64::new(state, inc),
        }
    }
}

/// One noise source's generator (PCG XSL-RR 128/64).
#[derive(Clone, Debug)]
pub struct Stream {
    rng: Pcg64,
}

impl Stream {
    /// Standard normal deviate N(0, 1). No allocation. Bit-identical to
    /// `rand_distr::StandardNormal` on the same generator (module docs).
    #[inline(always)]
    pub fn normal(&mut self) -> f64 {
        // ZIGNOR fast path (rand_distr `utils::ziggurat`, symmetric case):
        // the low 8 bits pick the strip, the top 52 bits make u ∈ [−1, 1).
        let bits = self.rng.next_u64();
        let i = (bits & 0xff) as usize;
        let u = f64::from_bits((bits >> 12) | (1024u64 << 52)) - 3.0;
        let x = u * ZIG_NORM_X[i];
        if x.abs() < ZIG_NORM_X[i + 1] {
            return x;
        }
        self.normal_slow(i, u, x)
    }

    /// The rest of rand_distr's ziggurat loop after a fast-path miss in strip
    /// `i` with uniform `u` and candidate `x` (same draws, same order).
    #[cold]
    #[inline(never)]
    fn normal_slow(&mut self, mut i: usize, mut u: f64, mut x: f64) -> f64 {
        loop {
            if i == 0 {
                // Tail beyond R (Marsaglia), rand_distr `zero_case`.
                let mut xt = 1.0f64;
                let mut yt = 0.0f64;
                while -2.0 * yt < xt * xt {
                    let x_: f64 = self.rng.sample(Open01);
                    let y_: f64 = self.rng.sample(Open01);
                    xt = x_.ln() / ZIG_NORM_R;
                    yt = y_.ln();
                }
                return if u < 0.0 {
                    xt - ZIG_NORM_R
                } else {
                    ZIG_NORM_R - xt
                };
            }
            // Wedge: f1 + U (f0 − f1) < pdf(x).
            let uu: f64 = self.rng.random::<f64>();
            if ZIG_NORM_F[i + 1] + (ZIG_NORM_F[i] - ZIG_NORM_F[i + 1]) * uu < (-x * x / 2.0).exp() {
                return x;
            }
            let bits = self.rng.next_u64();
            i = (bits & 0xff) as usize;
            u = f64::from_bits((bits >> 12) | (1024u64 << 52)) - 3.0;
            x = u * ZIG_NORM_X[i];
            if x.abs() < ZIG_NORM_X[i + 1] {
                return x;
            }
        }
    }

    /// Uniform deviate in [0, 1).
    #[inline]
    pub fn uniform(&mut self) -> f64 {
        self.rng.random::<f64>()
    }

    /// Next raw 64-bit output.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        self.rng.next_u64()
    }

    /// The underlying generator, for use with `rand` distributions.
    pub fn rng_mut(&mut self) -> &mut Pcg64 {
        &mut self.rng
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a_reference_vectors() {
        // Published FNV-1a 64 test vectors (Fowler/Noll/Vo reference suite).
        assert_eq!(fnv1a64(b""), 0xcbf29ce484222325);
        assert_eq!(fnv1a64(b"a"), 0xaf63dc4c8601ec8c);
        assert_eq!(fnv1a64(b"foobar"), 0x85944171f73967e8);
    }

    #[test]
    fn splitmix64_reference_vector() {
        // SplitMix64 seeded with 1234567: first outputs (reference values from
        // the public-domain C implementation by S. Vigna).
        let mut x = 1234567u64;
        assert_eq!(splitmix64_next(&mut x), 6457827717110365317);
        assert_eq!(splitmix64_next(&mut x), 3203168211198807973);
    }

    #[test]
    fn stream_derivation_is_pinned() {
        // Independent re-implementation of the derivation with u128 arithmetic
        // written out, compared with the first output of RngStreams::stream.
        let seed = 42u64;
        let name = "gyro/x";
        let mut h: u64 = 14695981039346656037;
        for b in name.bytes() {
            h = (h ^ b as u64).wrapping_mul(1099511628211);
        }
        let mix = |mut z: u64| {
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58476d1ce4e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d049bb133111eb);
            z ^ (z >> 31)
        };
        let mut x = seed ^ mix(h);
        let mut out = [0u64; 4];
        for o in out.iter_mut() {
            x = x.wrapping_add(0x9e3779b97f4a7c15);
            *o = mix(x);
        }
        let state = ((out[0] as u128) << 64) | out[1] as u128;
        let stream = ((out[2] as u128) << 64) | out[3] as u128;
        let mut reference = Pcg64::new(state, stream);
        let mut s = RngStreams::new(seed).stream(name);
        for _ in 0..8 {
            assert_eq!(s.next_u64(), reference.next_u64());
        }
    }

    #[test]
    fn distinct_names_and_seeds_give_distinct_streams() {
        let a = RngStreams::new(1).stream("gyro/x").next_u64();
        let b = RngStreams::new(1).stream("gyro/y").next_u64();
        let c = RngStreams::new(2).stream("gyro/x").next_u64();
        assert_ne!(a, b);
        assert_ne!(a, c);
        assert_eq!(a, RngStreams::new(1).stream("gyro/x").next_u64());
    }

    #[test]
    fn normal_is_bit_identical_to_rand_distr() {
        // Oracle: rand_distr's own StandardNormal on an identical generator.
        for seed in [1u64, 7, 0xdead_beef] {
            let mut s = RngStreams::new(seed).stream("test/zig");
            let mut reference = RngStreams::new(seed).stream("test/zig");
            let mut n_tail = 0;
            for _ in 0..1_000_000 {
                let a = s.normal();
                let b: f64 = reference.rng_mut().sample(rand_distr::StandardNormal);
                assert_eq!(a.to_bits(), b.to_bits());
                if a.abs() > ZIG_NORM_R {
                    n_tail += 1;
                }
            }
            // The tail path (|x| > R, P ≈ 2.6e-4) was exercised.
            assert!(n_tail > 100, "{n_tail}");
            assert_eq!(s.next_u64(), reference.next_u64());
        }
    }

    #[test]
    fn normal_moments() {
        let mut s = RngStreams::new(7).stream("test/normal");
        let n = 200_000;
        let (mut m1, mut m2) = (0.0, 0.0);
        for _ in 0..n {
            let x = s.normal();
            m1 += x;
            m2 += x * x;
        }
        m1 /= n as f64;
        m2 /= n as f64;
        // 5 sigma bounds: mean se = 1/sqrt(n) = 2.2e-3, var se = sqrt(2/n) = 3.2e-3
        assert!(m1.abs() < 0.011, "mean {m1}");
        assert!((m2 - 1.0).abs() < 0.016, "var {m2}");
    }
}
