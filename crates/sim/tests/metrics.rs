//! Streaming metric accumulators against a brute-force oracle: the full
//! sample sorted (nearest-rank percentile) and a direct RMS over the vector.

use nadir_sim::metrics::{chi2_95, nees6, Accumulator, Axes3, ChiSquareStat, P9973};

/// Deterministic pseudo-random numbers (SplitMix64 → uniform → Box–Muller),
/// independent of the crates under test.
struct Rng(u64);
impl Rng {
    fn u(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        ((z >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn n(&mut self) -> f64 {
        (-2.0 * self.u().ln()).sqrt() * (2.0 * std::f64::consts::PI * self.u()).cos()
    }
}

fn brute(xs: &[f64], p: f64) -> (f64, f64, f64) {
    let mut a: Vec<f64> = xs.iter().map(|x| x.abs()).collect();
    a.sort_by(|x, y| x.partial_cmp(y).unwrap());
    let rank = ((p * a.len() as f64).ceil() as usize).clamp(1, a.len());
    let rms = (xs.iter().map(|x| x * x).sum::<f64>() / xs.len() as f64).sqrt();
    (rms, *a.last().unwrap(), a[rank - 1])
}

fn check(xs: &[f64]) {
    let mut acc = Accumulator::new();
    for &x in xs {
        acc.push(x);
    }
    let (rms, max, p) = brute(xs, P9973);
    assert!(
        (acc.rms() / rms - 1.0).abs() < 1e-12,
        "rms {} vs {}",
        acc.rms(),
        rms
    );
    assert_eq!(acc.max_abs(), max);
    // Histogram bins are 2^-9 wide (relative); midpoint ⇒ ≤ 2^-10 error.
    let rel = (acc.p9973() / p - 1.0).abs();
    assert!(
        rel <= 1.0 / 1024.0 + 1e-12,
        "p9973 {} vs brute {} (rel {rel})",
        acc.p9973(),
        p
    );
    for q in [0.5, 0.9, 0.99, 1.0] {
        let (_, _, pq) = brute(xs, q);
        let r = (acc.percentile_abs(q) / pq - 1.0).abs();
        assert!(
            r <= 1.0 / 1024.0 + 1e-12,
            "p{q}: {} vs {pq}",
            acc.percentile_abs(q)
        );
    }
}

#[test]
fn accumulator_matches_brute_force_sort_gaussian() {
    let mut r = Rng(1);
    let xs: Vec<f64> = (0..200_000).map(|_| 3e-4 * r.n()).collect();
    check(&xs);
}

#[test]
fn accumulator_matches_brute_force_sort_mixed_scales_and_sine() {
    let mut r = Rng(2);
    // A sine (the typical systematic error) plus noise, plus rare outliers.
    let xs: Vec<f64> = (0..100_000)
        .map(|i| {
            let t = i as f64 * 0.25;
            let o = if i % 997 == 0 { 0.5 } else { 0.0 };
            0.02 * (2e-3 * t).sin() + 1e-4 * r.n() + o
        })
        .collect();
    check(&xs);
    // Tiny values (drift rates in rad/s) and a few zeros.
    let mut ys: Vec<f64> = (0..50_000).map(|_| 1e-9 * r.n()).collect();
    ys.extend([0.0; 10]);
    check(&ys);
}

#[test]
fn accumulator_small_samples_and_nonfinite() {
    check(&[1.0]);
    check(&[-2.0, 1.0, 0.5]);
    let mut acc = Accumulator::new();
    assert!(acc.rms().is_nan() && acc.p9973().is_nan());
    acc.push(f64::NAN);
    acc.push(1.0);
    assert_eq!(acc.count(), 1);
    assert_eq!(acc.nonfinite(), 1);
    assert_eq!(acc.p9973(), 1.0);
}

#[test]
fn chi2_bounds_match_tables_and_gaussian_nees_is_consistent() {
    // NIST/SEMATECH table: χ²(6) upper 0.975 → 14.449, lower 0.025 → 1.237.
    let (lo, hi) = chi2_95(6);
    assert!((lo - 1.237).abs() < 1e-3 && (hi - 14.449).abs() < 1e-3);
    let (lo, hi) = chi2_95(2);
    assert!((lo - 0.0506).abs() < 1e-4 && (hi - 7.378).abs() < 1e-3);
    // e ~ N(0, P) for a correlated P: NEES is χ²(6); 95 % inside, mean 6.
    let l = [
        [2.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.5, 1.0, 0.0, 0.0, 0.0, 0.0],
        [0.1, -0.2, 0.7, 0.0, 0.0, 0.0],
        [0.0, 0.3, 0.0, 1e-3, 0.0, 0.0],
        [0.0, 0.0, 0.1, 2e-4, 3e-3, 0.0],
        [0.2, 0.0, 0.0, 0.0, 1e-3, 5e-2],
    ];
    let mut p = [[0.0; 6]; 6];
    for i in 0..6 {
        for j in 0..6 {
            p[i][j] = (0..6).map(|k| l[i][k] * l[j][k]).sum();
        }
    }
    let mut r = Rng(3);
    let mut st = ChiSquareStat::new(6);
    for _ in 0..40_000 {
        let z: Vec<f64> = (0..6).map(|_| r.n()).collect();
        let mut e = [0.0; 6];
        for i in 0..6 {
            e[i] = (0..6).map(|k| l[i][k] * z[k]).sum();
        }
        st.push(nees6(&e, &p).unwrap());
    }
    let s = st.summary();
    assert!((s.mean - 6.0).abs() < 0.1, "mean NEES {}", s.mean);
    assert!(
        (s.fraction_inside - 0.95).abs() < 0.005,
        "inside {}",
        s.fraction_inside
    );
    // Not positive definite ⇒ None.
    let mut bad = p;
    bad[0][0] = -1.0;
    assert!(nees6(&[1.0; 6], &bad).is_none());
}

/// `Axes3` (three lanes pushed together, one finiteness branch, shared count)
/// gives exactly the statistics of three separate `Accumulator`s, also when
/// only some lanes of a push are non-finite, and its percentiles match the
/// brute-force sort per axis.
#[test]
fn axes3_matches_three_accumulators_and_brute_force() {
    let mut r = Rng(4);
    let mut ax = Axes3::new();
    let mut acc = [Accumulator::new(), Accumulator::new(), Accumulator::new()];
    let mut kept: [Vec<f64>; 3] = [Vec::new(), Vec::new(), Vec::new()];
    for i in 0..120_000 {
        let mut v = [
            3e-4 * r.n(),
            0.02 * (1e-3 * i as f64).sin() + 1e-5 * r.n(),
            1e-9 * r.n(),
        ];
        if i % 1009 == 0 {
            v[i % 3] = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY][i % 3];
        }
        if i % 5003 == 0 {
            v = [0.0, -0.0, 5.0];
        }
        ax.push(v);
        for k in 0..3 {
            acc[k].push(v[k]);
            if v[k].is_finite() {
                kept[k].push(v[k]);
            }
        }
    }
    let l = ax.lanes();
    for k in 0..3 {
        assert_eq!(l.count(k), acc[k].count(), "axis {k}");
        assert_eq!(l.nonfinite(k), acc[k].nonfinite(), "axis {k}");
        assert!(l.nonfinite(k) > 0, "axis {k} saw no non-finite sample");
        assert_eq!(l.stats(k, 1.0), acc[k].stats(1.0), "axis {k}");
        for q in [0.5, 0.99, P9973, 1.0] {
            assert_eq!(l.percentile_abs(k, q), acc[k].percentile_abs(q));
        }
        assert_eq!(l.count(k), kept[k].len() as u64);
        let (rms, max, p) = brute(&kept[k], P9973);
        assert!((l.rms(k) / rms - 1.0).abs() < 1e-12, "axis {k}");
        assert_eq!(l.max_abs(k), max, "axis {k}");
        let rel = (l.percentile_abs(k, P9973) / p - 1.0).abs();
        assert!(rel <= 1.0 / 1024.0 + 1e-12, "axis {k}: rel {rel}");
    }
}

/// Finite lanes whose |x| sum overflows take the lane-by-lane path and are
/// all counted.
#[test]
fn axes3_huge_finite_values_are_counted() {
    let mut ax = Axes3::new();
    let mut acc = [Accumulator::new(), Accumulator::new(), Accumulator::new()];
    for v in [
        [1.0, -2.0, 3.0],
        [f64::MAX, -f64::MAX, 1.0],
        [0.5, 0.25, 1e-3],
    ] {
        ax.push(v);
        for k in 0..3 {
            acc[k].push(v[k]);
        }
    }
    for k in 0..3 {
        assert_eq!(ax.lanes().count(k), 3);
        assert_eq!(ax.lanes().nonfinite(k), 0);
        assert_eq!(ax.lanes().max_abs(k), acc[k].max_abs());
        assert_eq!(
            ax.lanes().percentile_abs(k, 0.5),
            acc[k].percentile_abs(0.5)
        );
    }
    assert_eq!(ax.lanes().max_abs(0), f64::MAX);
}
