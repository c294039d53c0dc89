//! Validation of the sensor models against independent oracles: closed-form
//! Allan variances (IEEE Std 952 / first-order Gauss–Markov), analytic
//! rotation angles, closed-form geometry, an Earth-fixed point for ECEF
//! velocity, finite differences, least-squares harmonic fits, and sample
//! statistics with stated confidence bounds. Every test builds its own
//! `TruthSnapshot`, so none depends on the world propagation.

use nadir_geometry::consts::{AU_M, OMEGA_EARTH_RAD_S, RAD_PER_DEG, S_PER_H};
use nadir_geometry::{
    q_body_from_orbit_from_angles, q_orbit_from_eci, quat_from_rotvec, Mat3, Quat, Vec3,
};
use nadir_truth::rng::RngStreams;
use nadir_truth::sensors::earth_sensor::{
    EarthSensor, EarthSensorConfig, EarthSensorModel, EsGlitch, EsSystematic, ParametricEarthSensor,
};
use nadir_truth::sensors::gyro::{GaussMarkovBias, Gyro, GyroConfig, GyroRandomDrift};
use nadir_truth::sensors::sps::{eci_to_ecef, Sps, SpsConfig};
use nadir_truth::sensors::sun_sensor::{mount_from_boresight, DssConfig, FovShape, SunSensor};
use nadir_truth::TruthSnapshot;
use std::f64::consts::PI;

const DPH: f64 = RAD_PER_DEG / S_PER_H; // rad/s per deg/h
const T_ORBIT: f64 = 6080.929;

fn base_snap() -> TruthSnapshot {
    TruthSnapshot {
        t_ns: 0,
        r_eci_m: Vec3::new(7.2e6, 0.0, 0.0),
        v_eci_m_s: Vec3::new(0.0, 7.44e3, 0.0),
        a_grav_eci_m_s2: Vec3::new(-7.69, 0.0, 0.0),
        q_body_from_eci: Quat::identity(),
        omega_body_wrt_eci_rad_s: Vec3::zeros(),
        wheel_h_nms: [0.0; 4],
        n_wheels: 0,
        env_t_ns: 0,
        sun_dir_eci: Vec3::x(),
        sun_dist_m: AU_M,
        sun_visible_fraction: 1.0,
        gmst_rad: 0.0,
    }
}

/// Body turned by angle `phi` about the unit axis `n` w.r.t. ECI
/// (body rate = φ' n): q_body_from_eci = rotation of −φ about n.
fn snap_single_axis(t_ns: i64, n: &Vec3, phi: f64) -> TruthSnapshot {
    let mut s = base_snap();
    s.t_ns = t_ns;
    s.env_t_ns = s.t_ns; // synthetic environment, set by hand
    s.q_body_from_eci = quat_from_rotvec(&(-phi * n));
    s
}

// ---------------------------------------------------------------- gyro ----

/// Overlapping Allan variance from the cumulative angle `theta` (counts) at
/// cluster size m: Σ(θ_{k+2m} − 2θ_{k+m} + θ_k)² / (2 τ² (N − 2m)), τ = m Δt.
fn overlapping_avar(theta_counts: &[i64], q: f64, dt: f64, m: usize) -> f64 {
    let n = theta_counts.len();
    let mut sum = 0.0;
    for k in 0..(n - 2 * m) {
        let d = theta_counts[k + 2 * m] - 2 * theta_counts[k + m] + theta_counts[k];
        let d = d as f64 * q;
        sum += d * d;
    }
    let tau = m as f64 * dt;
    sum / (2.0 * tau * tau * (n - 2 * m) as f64)
}

/// Closed-form Allan variance of: white rate (ARW σ_v), rate random walk
/// (σ_u), first-order Gauss–Markov rate (σ, τc) and angle quantisation q
/// (IEEE Std 952-1997 Annex C; GM: σ²τc²/T² (4e^{−T/τc} − e^{−2T/τc} + 2T/τc − 3)).
fn theory_avar(t: f64, sv: f64, su: f64, gm_sigma: f64, tau_c: f64, q: f64) -> f64 {
    let x = t / tau_c;
    let gm = gm_sigma * gm_sigma * tau_c * tau_c / (t * t)
        * (4.0 * (-x).exp() - (-2.0 * x).exp() + 2.0 * x - 3.0);
    sv * sv / t + su * su * t / 3.0 + gm + 3.0 * (q * q / 12.0) / (t * t)
}

#[test]
fn val_allan_deviation_farrenkopf_gm() {
    let sv = 3.0e-6; // rad/√s  (0.0103 deg/√h)
    let su = 1.0e-10; // rad/s^1.5
    let gm = GaussMarkovBias {
        sigma_rad_s: 1.5e-6,
        tau_s: 50.0,
    };
    let mut cfg = GyroConfig::paper_default();
    cfg.random_drift = GyroRandomDrift::Farrenkopf {
        arw_rad_sqrt_s: sv,
        rrw_rad_s_sqrt_s: su,
        gauss_markov: Some(gm),
    };
    let q = cfg.quantization_rad;
    let dt = cfg.period_ns as f64 * 1e-9;
    let mut g = Gyro::new(cfg, &RngStreams::new(2024)).unwrap();
    // Constant pitch rate −ω0 about body y.
    let w0 = 2.0 * PI / T_ORBIT;
    let n_axis = Vec3::y();
    let n = 8_000_000usize; // 262,144 s
    let mut theta: Vec<[i64; 3]> = Vec::with_capacity(n + 1);
    let mut acc = [0i64; 3];
    g.sample(&snap_single_axis(0, &n_axis, 0.0));
    theta.push(acc);
    for k in 1..=n {
        let t_ns = k as i64 * cfg.period_ns;
        let p = g.sample(&snap_single_axis(t_ns, &n_axis, -w0 * t_ns as f64 * 1e-9));
        for i in 0..3 {
            acc[i] += p.delta_counts[i] as i64;
        }
        theta.push(acc);
    }
    for (m, label) in [(31usize, "τ≈1 s"), (3052usize, "τ≈100 s")] {
        let tau = m as f64 * dt;
        let th = theory_avar(tau, sv, su, gm.sigma_rad_s, gm.tau_s, q).sqrt();
        for axis in 0..3 {
            let series: Vec<i64> = theta.iter().map(|a| a[axis]).collect();
            let adev = overlapping_avar(&series, q, dt, m).sqrt();
            let rel = adev / th - 1.0;
            println!("ADEV {label} axis {axis}: measured {adev:.4e} rad/s, theory {th:.4e}, rel {rel:+.4}");
            assert!(rel.abs() < 0.10, "{label} axis {axis}: {adev} vs {th}");
        }
    }
    // ARW dominates at 1 s and the GM bias at 100 s (so each is really tested).
    assert!(
        sv * sv > 0.9 * theory_avar(31.0 * dt, sv, su, gm.sigma_rad_s, gm.tau_s, q) * 31.0 * dt
    );
    let t100 = 3052.0 * dt;
    assert!(
        theory_avar(t100, 0.0, 0.0, gm.sigma_rad_s, gm.tau_s, 0.0)
            > 0.85 * theory_avar(t100, sv, su, gm.sigma_rad_s, gm.tau_s, q)
    );
}

#[test]
fn val_white_rate_noise_std() {
    let mut cfg = GyroConfig::paper_default();
    cfg.quantization_rad = 1.0e-13; // resolve the 7.9e-9 rad per-sample noise
    cfg.max_rate_rad_s = 1.0e-3;
    let sigma = match cfg.random_drift {
        GyroRandomDrift::White { sigma_rad_s } => sigma_rad_s,
        _ => unreachable!(),
    };
    assert!(
        (sigma - 0.05 * DPH).abs() < 1e-20,
        "Table 1: 0.15 deg/h 3σ ⇒ 0.05 deg/h"
    );
    let dt = cfg.period_ns as f64 * 1e-9;
    let mut g = Gyro::new(cfg, &RngStreams::new(11)).unwrap();
    g.sample(&base_snap());
    let n = 200_000;
    let mut s1 = [0.0f64; 3];
    let mut s2 = [0.0f64; 3];
    for k in 1..=n {
        let mut s = base_snap();
        s.t_ns = k as i64 * cfg.period_ns;
        s.env_t_ns = s.t_ns; // synthetic environment, set by hand
        let p = g.sample(&s);
        for i in 0..3 {
            let rate =
                p.delta_counts[i] as f64 * cfg.quantization_rad / dt - cfg.fixed_drift_rad_s[i];
            s1[i] += rate;
            s2[i] += rate * rate;
        }
    }
    for i in 0..3 {
        let mean = s1[i] / n as f64;
        let std = (s2[i] / n as f64 - mean * mean).sqrt();
        println!(
            "white drift axis {i}: std {:.5} deg/h (σ 0.05), mean {:.2e} deg/h",
            std / DPH,
            mean / DPH
        );
        // se(std)/σ = 1/√(2n) = 0.16 %; allow 1 % (6σ).
        assert!((std / sigma - 1.0).abs() < 0.01, "axis {i} std {std}");
        assert!(
            mean.abs() < 5.0 * sigma / (n as f64).sqrt() + 1e-12,
            "axis {i} mean {mean}"
        );
    }
}

#[test]
fn val_quantization_error_bounded_1e6() {
    // No random noise; true angle about a tilted axis, time-varying rate, plus
    // fixed drift. Σ counts·q must stay within q/2 of the analytic angle.
    let mut cfg = GyroConfig::paper_default();
    cfg.random_drift = GyroRandomDrift::White { sigma_rad_s: 0.0 };
    let q = cfg.quantization_rad;
    let mut g = Gyro::new(cfg, &RngStreams::new(3)).unwrap();
    let n_axis = Vec3::new(1.0, -2.0, 0.5).normalize();
    let w0 = 2.0 * PI / T_ORBIT;
    let phi = |t: f64| -w0 * t + 0.01 * (2.0 * w0 * t).sin() + 2.0e-4 * (0.05 * t).sin();
    g.sample(&snap_single_axis(0, &n_axis, phi(0.0)));
    let mut acc = [0i64; 3];
    let mut worst = 0.0f64;
    for k in 1..=1_000_000i64 {
        let t_ns = k * cfg.period_ns;
        let t = t_ns as f64 * 1e-9;
        let p = g.sample(&snap_single_axis(t_ns, &n_axis, phi(t)));
        for i in 0..3 {
            acc[i] += p.delta_counts[i] as i64;
            let truth = n_axis[i] * (phi(t) - phi(0.0)) + cfg.fixed_drift_rad_s[i] * t;
            let err = acc[i] as f64 * q - truth;
            worst = worst.max(err.abs() / q);
        }
    }
    println!("max |accumulated quantisation error| over 1e6 samples = {worst:.6} counts");
    assert!(worst <= 0.5 + 1e-6, "worst {worst} counts");
    assert!(worst > 0.4, "the error should explore ±q/2, got {worst}");
}

#[test]
fn val_fixed_drift_long_average() {
    // Paper configuration (white drift + quantisation) at zero body rate.
    let cfg = GyroConfig::paper_default();
    let q = cfg.quantization_rad;
    let dt = cfg.period_ns as f64 * 1e-9;
    let mut g = Gyro::new(cfg, &RngStreams::new(5)).unwrap();
    g.sample(&base_snap());
    let n = 1_000_000i64;
    let mut acc = [0i64; 3];
    for k in 1..=n {
        let mut s = base_snap();
        s.t_ns = k * cfg.period_ns;
        s.env_t_ns = s.t_ns; // synthetic environment, set by hand
        let p = g.sample(&s);
        for i in 0..3 {
            acc[i] += p.delta_counts[i] as i64;
        }
    }
    let sigma = 0.05 * DPH;
    for i in 0..3 {
        let est = acc[i] as f64 * q / (n as f64 * dt);
        let tol = 5.0 * sigma / (n as f64).sqrt() + 0.5 * q / (n as f64 * dt);
        println!(
            "fixed drift axis {i}: {:.6} deg/h (configured {:.1}), tol {:.2e} deg/h",
            est / DPH,
            cfg.fixed_drift_rad_s[i] / DPH,
            tol / DPH
        );
        assert!((est - cfg.fixed_drift_rad_s[i]).abs() < tol, "axis {i}");
    }
    assert_eq!(
        g.true_drift_rate_body_rad_s(),
        Vec3::from(cfg.fixed_drift_rad_s)
    );
}

fn run_orbit_profile(cfg: GyroConfig, seed: u64) -> ([f64; 3], [f64; 3]) {
    let q = cfg.quantization_rad;
    let mut g = Gyro::new(cfg, &RngStreams::new(seed)).unwrap();
    let n_axis = Vec3::new(0.3, -1.0, 0.2).normalize();
    let w0 = 2.0 * PI / T_ORBIT;
    let phi = |t: f64| -w0 * t + 0.02 * (2.0 * w0 * t).sin();
    let n = (T_ORBIT / (cfg.period_ns as f64 * 1e-9)).round() as i64;
    g.sample(&snap_single_axis(0, &n_axis, phi(0.0)));
    let mut acc = [0i64; 3];
    let mut t_end = 0.0;
    for k in 1..=n {
        let t_ns = k * cfg.period_ns;
        t_end = t_ns as f64 * 1e-9;
        let p = g.sample(&snap_single_axis(t_ns, &n_axis, phi(t_end)));
        for i in 0..3 {
            acc[i] += p.delta_counts[i] as i64;
        }
    }
    // Analytic: (I + S) n Δφ + b T.
    let [s1, s2, s3] = cfg.scale_factor;
    let [ku1, ku2, ku3, kl1, kl2, kl3] = cfg.misalignment_rad;
    let sm = Mat3::identity() + Mat3::new(s1, ku1, ku2, kl1, s2, ku3, kl2, kl3, s3);
    let truth = sm * n_axis * (phi(t_end) - phi(0.0)) + Vec3::from(cfg.fixed_drift_rad_s) * t_end;
    let meas = [acc[0] as f64 * q, acc[1] as f64 * q, acc[2] as f64 * q];
    (meas, [truth.x, truth.y, truth.z])
}

#[test]
fn val_closed_form_orbit_angle() {
    let mut cfg = GyroConfig::paper_default();
    cfg.scale_factor = [1500e-6, 1000e-6, 1500e-6];
    cfg.misalignment_rad = [1000e-6, 1500e-6, 2000e-6, 500e-6, 1000e-6, 1500e-6];
    let q = cfg.quantization_rad;
    let dt = cfg.period_ns as f64 * 1e-9;
    let n = (T_ORBIT / dt).round();
    // (a) noise-free: within half a count.
    let mut quiet = cfg;
    quiet.random_drift = GyroRandomDrift::White { sigma_rad_s: 0.0 };
    let (m, t) = run_orbit_profile(quiet, 1);
    for i in 0..3 {
        let e = (m[i] - t[i]) / q;
        println!(
            "orbit angle axis {i} (noise-free): {:.6} rad, error {e:+.4} counts",
            m[i]
        );
        assert!(e.abs() <= 0.5 + 1e-6, "axis {i}: {e} counts");
    }
    // (b) with the paper's white drift: within q/2 + 5σ of the integrated noise.
    let sigma_angle = 0.05 * DPH * dt * n.sqrt();
    let (m, t) = run_orbit_profile(cfg, 2);
    for i in 0..3 {
        let e = m[i] - t[i];
        println!(
            "orbit angle axis {i} (paper noise): error {:.3e} rad, σ_noise {:.3e} rad",
            e, sigma_angle
        );
        assert!(e.abs() <= 0.5 * q + 5.0 * sigma_angle, "axis {i}: {e}");
    }
}

#[test]
fn val_saturation_clips_and_flags() {
    let mut cfg = GyroConfig::paper_default();
    cfg.max_rate_rad_s = 1.0 * RAD_PER_DEG;
    cfg.fixed_drift_rad_s = [0.0; 3];
    cfg.random_drift = GyroRandomDrift::White { sigma_rad_s: 0.0 };
    let q = cfg.quantization_rad;
    let dt = cfg.period_ns as f64 * 1e-9;
    let mut g = Gyro::new(cfg, &RngStreams::new(1)).unwrap();
    let rate = 2.0 * RAD_PER_DEG;
    g.sample(&snap_single_axis(0, &Vec3::x(), 0.0));
    let mut acc = 0i64;
    let n = 1000;
    for k in 1..=n {
        let t_ns = k * cfg.period_ns;
        let p = g.sample(&snap_single_axis(
            t_ns,
            &Vec3::x(),
            rate * t_ns as f64 * 1e-9,
        ));
        assert_eq!(p.saturated, [true, false, false]);
        assert_eq!(&p.delta_counts[1..], &[0, 0]);
        acc += p.delta_counts[0] as i64;
    }
    let clipped = acc as f64 * q / (n as f64 * dt);
    assert!(
        (clipped - cfg.max_rate_rad_s).abs() < q / (n as f64 * dt),
        "clipped rate {clipped}"
    );
}

#[test]
fn val_farrenkopf_bias_walk_variance() {
    // β_k is a random walk: Var β(t) = σ_u² t. Check over 400 independent
    // gyros (different seeds) at t = 3600 s; and true_drift reports it.
    let su = 1e-8;
    let mut cfg = GyroConfig::paper_default();
    cfg.random_drift = GyroRandomDrift::Farrenkopf {
        arw_rad_sqrt_s: 0.0,
        rrw_rad_s_sqrt_s: su,
        gauss_markov: None,
    };
    cfg.period_ns = 1_000_000_000;
    let runs = 400;
    let mut var = 0.0;
    for seed in 0..runs {
        let mut g = Gyro::new(cfg, &RngStreams::new(seed)).unwrap();
        g.sample(&base_snap());
        for k in 1..=3600 {
            let mut s = base_snap();
            s.t_ns = k * cfg.period_ns;
            s.env_t_ns = s.t_ns; // synthetic environment, set by hand
            g.sample(&s);
        }
        let b = g.true_drift_rate_body_rad_s() - Vec3::from(cfg.fixed_drift_rad_s);
        var += b.norm_squared() / 3.0;
    }
    var /= runs as f64;
    let expect = su * su * 3600.0;
    // 1200 samples of χ²₁: se of the variance ratio = √(2/1200) = 4 %; allow 15 %.
    println!("bias walk variance ratio {:.4}", var / expect);
    assert!((var / expect - 1.0).abs() < 0.15);
}

// -------------------------------------------------------- earth sensor ----

fn es_snap(t_ns: i64, angles: &Vec3) -> TruthSnapshot {
    // Circular equatorial orbit, body attitude w.r.t. the true orbit frame
    // given by `angles` (roll, pitch, yaw).
    let w = 2.0 * PI / T_ORBIT;
    let t = t_ns as f64 * 1e-9;
    let r = 7.2e6;
    let mut s = base_snap();
    s.t_ns = t_ns;
    s.env_t_ns = s.t_ns; // synthetic environment, set by hand
    s.r_eci_m = Vec3::new(r * (w * t).cos(), r * (w * t).sin(), 0.0);
    s.v_eci_m_s = Vec3::new(-r * w * (w * t).sin(), r * w * (w * t).cos(), 0.0);
    s.q_body_from_eci =
        q_body_from_orbit_from_angles(angles) * q_orbit_from_eci(&s.r_eci_m, &s.v_eci_m_s).unwrap();
    s
}

/// Least squares fit of e(t) = c0 sin 2ω0t + c1 cos 2ω0t + c2 sin ω0t + c3 cos ω0t + c4.
fn fit_harmonics(ts: &[f64], es: &[f64], w0: f64) -> [f64; 5] {
    let mut ata = nadir_geometry::nalgebra::SMatrix::<f64, 5, 5>::zeros();
    let mut atb = nadir_geometry::nalgebra::SVector::<f64, 5>::zeros();
    for (&t, &e) in ts.iter().zip(es) {
        let row = nadir_geometry::nalgebra::SVector::<f64, 5>::from([
            (2.0 * w0 * t).sin(),
            (2.0 * w0 * t).cos(),
            (w0 * t).sin(),
            (w0 * t).cos(),
            1.0,
        ]);
        ata += row * row.transpose();
        atb += row * e;
    }
    let x = ata.lu().solve(&atb).unwrap();
    [x[0], x[1], x[2], x[3], x[4]]
}

#[test]
fn val_es_noise_std_and_2w0_least_squares() {
    let mut cfg = EarthSensorConfig::paper_default();
    cfg.systematic[0] = EsSystematic {
        amp_2w0_rad: 0.2 * RAD_PER_DEG,
        phase_2w0_rad: 0.7,
        amp_1w0_rad: 0.05 * RAD_PER_DEG,
        phase_1w0_rad: -0.3,
        bias_rad: 0.01 * RAD_PER_DEG,
        ..Default::default()
    };
    cfg.systematic[1].phase_2w0_rad = 0.0; // pitch: paper eq. (5), A2 = 0.3°
    let sigma = cfg.noise_sigma_rad[0];
    assert!(
        (sigma - 0.04 * RAD_PER_DEG).abs() < 1e-15,
        "0.12° 3σ ⇒ 0.04°"
    );
    let mut es = EarthSensor::Parametric(
        ParametricEarthSensor::new(cfg.clone(), &RngStreams::new(99)).unwrap(),
    );
    assert_eq!(es.period_ns(), 250_000_000);
    let truth = Vec3::new(0.01, -0.02, 0.005);
    let n = (10.0 * T_ORBIT / 0.25) as i64;
    let mut ts = Vec::with_capacity(n as usize);
    let mut er = Vec::with_capacity(n as usize);
    let mut ep = Vec::with_capacity(n as usize);
    for k in 0..n {
        let t_ns = k * es.period_ns();
        match es.sample(&es_snap(t_ns, &truth)) {
            nadir_interfaces::EarthSensorOutput::Angles(a) => {
                assert!(a.valid);
                assert_eq!(a.t_ns, t_ns);
                ts.push(t_ns as f64 * 1e-9);
                er.push(a.roll_rad - truth.x);
                ep.push(a.pitch_rad - truth.y);
            }
            _ => panic!("parametric model emits Angles"),
        }
    }
    let w0 = 2.0 * PI / T_ORBIT;
    for (axis, e, sys) in [(0, &er, cfg.systematic[0]), (1, &ep, cfg.systematic[1])] {
        let c = fit_harmonics(&ts, e, w0);
        // A sin(x + p) = A cos p sin x + A sin p cos x.
        let a2 = c[0].hypot(c[1]);
        let p2 = c[1].atan2(c[0]);
        let a1 = c[2].hypot(c[3]);
        let resid: f64 = ts
            .iter()
            .zip(e.iter())
            .map(|(&t, &v)| {
                let m = c[0] * (2.0 * w0 * t).sin()
                    + c[1] * (2.0 * w0 * t).cos()
                    + c[2] * (w0 * t).sin()
                    + c[3] * (w0 * t).cos()
                    + c[4];
                (v - m).powi(2)
            })
            .sum();
        let std = (resid / (ts.len() - 5) as f64).sqrt();
        println!(
            "ES axis {axis}: A2 {:.5}° (cfg {:.5}), p2 {:.4} rad (cfg {:.4}), A1 {:.5}°, bias {:.5}°, noise std {:.5}° (cfg {:.5})",
            a2 / RAD_PER_DEG,
            sys.amp_2w0_rad / RAD_PER_DEG,
            p2,
            sys.phase_2w0_rad,
            a1 / RAD_PER_DEG,
            c[4] / RAD_PER_DEG,
            std / RAD_PER_DEG,
            sigma / RAD_PER_DEG
        );
        // LS coefficient se = σ√(2/N) ≈ 2e-6 rad ≈ 1.2e-4°; bounds ≈ 8 se.
        assert!((a2 - sys.amp_2w0_rad).abs() < 1e-3 * RAD_PER_DEG);
        assert!((p2 - sys.phase_2w0_rad).abs() < 0.005);
        assert!((a1 - sys.amp_1w0_rad).abs() < 1e-3 * RAD_PER_DEG);
        assert!((c[4] - sys.bias_rad).abs() < 1e-3 * RAD_PER_DEG);
        assert!((std / sigma - 1.0).abs() < 0.01);
    }
    // The truth-logging value is the noise-free systematic error.
    let t = 1234.5;
    let s = cfg.systematic[0];
    let expect = s.amp_2w0_rad * (2.0 * w0 * t + s.phase_2w0_rad).sin()
        + s.amp_1w0_rad * (w0 * t + s.phase_1w0_rad).sin()
        + s.bias_rad;
    assert!((es.systematic_error_rad(1_234_500_000_000)[0] - expect).abs() < 1e-15);
}

#[test]
fn val_es_lock_range_and_glitch() {
    let mut cfg = EarthSensorConfig::paper_default();
    cfg.noise_sigma_rad = [0.0; 2];
    cfg.systematic = [EsSystematic::default(); 2];
    cfg.glitches = vec![
        EsGlitch {
            t_start_s: 10.0,
            t_end_s: 20.0,
            offset_rad: [0.01, -0.02],
            invalidate: false,
        },
        EsGlitch {
            t_start_s: 30.0,
            t_end_s: 31.0,
            offset_rad: [0.0, 0.0],
            invalidate: true,
        },
    ];
    let mut es = ParametricEarthSensor::new(cfg, &RngStreams::new(1)).unwrap();
    let at = |es: &mut ParametricEarthSensor, t_s: f64, roll_deg: f64, pitch_deg: f64| {
        es.sample_angles(&es_snap(
            (t_s * 1e9) as i64,
            &Vec3::new(roll_deg * RAD_PER_DEG, pitch_deg * RAD_PER_DEG, 0.0),
        ))
    };
    assert!(at(&mut es, 0.0, 9.9, -9.9).valid);
    assert!(!at(&mut es, 0.0, 10.1, 0.0).valid);
    assert!(!at(&mut es, 0.0, 0.0, -10.1).valid);
    let a = at(&mut es, 5.0, 1.0, 2.0);
    assert!(
        (a.roll_rad - 1.0 * RAD_PER_DEG).abs() < 1e-12
            && (a.pitch_rad - 2.0 * RAD_PER_DEG).abs() < 1e-12
    );
    let g = at(&mut es, 10.0, 1.0, 2.0);
    assert!(
        (g.roll_rad - (1.0 * RAD_PER_DEG + 0.01)).abs() < 1e-12
            && (g.pitch_rad - (2.0 * RAD_PER_DEG - 0.02)).abs() < 1e-12
            && g.valid
    );
    let after = at(&mut es, 20.0, 1.0, 2.0);
    assert!((after.roll_rad - 1.0 * RAD_PER_DEG).abs() < 1e-12);
    assert!(!at(&mut es, 30.5, 0.0, 0.0).valid);
    assert!(at(&mut es, 31.0, 0.0, 0.0).valid);
}

// ---------------------------------------------------------- sun sensor ----

fn dss_quiet(shape: FovShape, half_deg: f64) -> DssConfig {
    DssConfig {
        period_ns: 1_000_000_000,
        q_sensor_from_body: Quat::identity(),
        fov_shape: shape,
        fov_half_angle_rad: half_deg * RAD_PER_DEG,
        noise_sigma_rad: 0.0,
        lsb_rad: 0.0,
        mount_error_rad: [0.0; 3],
        bias_rad: [0.0; 2],
        time_tag_error_s: 0.0,
    }
}

/// Snapshot whose spacecraft→Sun direction is `dir_eci` (any length).
fn sun_snap(dir_eci: &Vec3) -> TruthSnapshot {
    let mut s = base_snap();
    let p = s.r_eci_m + dir_eci.normalize() * AU_M;
    s.sun_dist_m = p.norm();
    s.sun_dir_eci = p / s.sun_dist_m;
    s
}

#[test]
fn val_closed_form_dss_angles() {
    // Identity mounting and attitude: Sun along (tan a, tan b, 1) ⇒ angles (a, b).
    let mut dss = SunSensor::new(dss_quiet(FovShape::Square, 30.0), &RngStreams::new(1)).unwrap();
    for &(a_deg, b_deg) in &[(0.0, 0.0), (10.0, -5.0), (-20.0, 25.0), (3.3, 3.3)] {
        let (a, b): (f64, f64) = (a_deg * RAD_PER_DEG, b_deg * RAD_PER_DEG);
        let out = dss.sample(&sun_snap(&Vec3::new(a.tan(), b.tan(), 1.0)));
        assert!(out.valid);
        assert!(
            (out.alpha_rad - a).abs() < 1e-12 && (out.beta_rad - b).abs() < 1e-12,
            "{a_deg},{b_deg}: {out:?}"
        );
    }
    // Mounting + attitude: sensor at az 30°, el 20°; body rotated by a known q.
    let (az, el) = (30.0 * RAD_PER_DEG, 20.0 * RAD_PER_DEG);
    let q_sb = mount_from_boresight(az, el);
    let b_body = Vec3::new(el.cos() * az.cos(), el.cos() * az.sin(), -el.sin());
    assert!(
        (q_sb.inverse() * Vec3::z() - b_body).norm() < 1e-14,
        "boresight in body"
    );
    let x_body = q_sb.inverse() * Vec3::x();
    assert!(
        x_body.dot(&b_body).abs() < 1e-14 && x_body.y.abs() < 1e-14,
        "sensor x ⟂ boresight, in the plane ⟂ pitch axis"
    );
    let mut cfg = dss_quiet(FovShape::Square, 30.0);
    cfg.q_sensor_from_body = q_sb;
    let mut dss = SunSensor::new(cfg, &RngStreams::new(1)).unwrap();
    let q_be = quat_from_rotvec(&Vec3::new(0.3, -0.2, 1.1));
    // Sun direction in sensor axes with known angles, mapped back to ECI.
    let (a, b): (f64, f64) = (7.0 * RAD_PER_DEG, -4.0 * RAD_PER_DEG);
    let s_sensor = Vec3::new(a.tan(), b.tan(), 1.0).normalize();
    let s_eci = q_be.inverse() * (q_sb.inverse() * s_sensor);
    let mut snap = sun_snap(&s_eci);
    snap.q_body_from_eci = q_be;
    let out = dss.sample(&snap);
    assert!(
        out.valid && (out.alpha_rad - a).abs() < 1e-11 && (out.beta_rad - b).abs() < 1e-11,
        "{out:?}"
    );
    // Quantisation: outputs are LSB multiples within LSB/2 of the truth.
    let mut cfg = dss_quiet(FovShape::Square, 30.0);
    cfg.lsb_rad = RAD_PER_DEG / 256.0;
    let mut dss = SunSensor::new(cfg, &RngStreams::new(1)).unwrap();
    let (a, b): (f64, f64) = (0.123456 * RAD_PER_DEG, -0.987654 * RAD_PER_DEG);
    let out = dss.sample(&sun_snap(&Vec3::new(a.tan(), b.tan(), 1.0)));
    for (m, t) in [(out.alpha_rad, a), (out.beta_rad, b)] {
        let k = m / cfg.lsb_rad;
        assert!((k - k.round()).abs() < 1e-9 && (m - t).abs() <= 0.5 * cfg.lsb_rad + 1e-15);
    }
}

#[test]
fn val_dss_fov_and_eclipse_validity() {
    let d = |a_deg: f64, b_deg: f64| {
        Vec3::new(
            (a_deg * RAD_PER_DEG).tan(),
            (b_deg * RAD_PER_DEG).tan(),
            1.0,
        )
    };
    let mut sq = SunSensor::new(dss_quiet(FovShape::Square, 6.0), &RngStreams::new(1)).unwrap();
    let mut ci = SunSensor::new(dss_quiet(FovShape::Circular, 6.0), &RngStreams::new(1)).unwrap();
    assert!(sq.sample(&sun_snap(&d(5.9, 0.0))).valid);
    assert!(!sq.sample(&sun_snap(&d(6.1, 0.0))).valid);
    assert!(!sq.sample(&sun_snap(&d(0.0, -6.1))).valid);
    assert!(sq.sample(&sun_snap(&d(5.9, 5.9))).valid, "square corner");
    assert!(
        !ci.sample(&sun_snap(&d(5.9, 5.9))).valid,
        "outside the circle (8.3° off boresight)"
    );
    assert!(
        ci.sample(&sun_snap(&d(4.2, 4.2))).valid,
        "inside the circle (5.9°)"
    );
    assert!(!ci.sample(&sun_snap(&d(0.0, 6.1))).valid);
    // Sun behind the sensor: angles alone would look small.
    assert!(!sq.sample(&sun_snap(&Vec3::new(0.01, 0.0, -1.0))).valid);
    // Eclipse (umbra and penumbra).
    for f in [0.0, 0.5, 0.999] {
        let mut s = sun_snap(&d(1.0, 1.0));
        s.sun_visible_fraction = f;
        let o = sq.sample(&s);
        assert!(!o.valid && o.alpha_rad == 0.0 && o.beta_rad == 0.0);
    }
}

#[test]
fn val_dss_noise_std() {
    let cfg = DssConfig {
        q_sensor_from_body: Quat::identity(),
        ..DssConfig::paper_default()
    };
    assert!(
        (cfg.noise_sigma_rad - 0.01 * RAD_PER_DEG).abs() < 1e-16,
        "0.03° 3σ ⇒ 0.01°"
    );
    let mut dss = SunSensor::new(cfg, &RngStreams::new(8)).unwrap();
    let (a, b): (f64, f64) = (1.2345 * RAD_PER_DEG, -2.3456 * RAD_PER_DEG);
    let snap = sun_snap(&Vec3::new(a.tan(), b.tan(), 1.0));
    let n = 100_000;
    let (mut m, mut v) = ([0.0; 2], [0.0; 2]);
    for _ in 0..n {
        let o = dss.sample(&snap);
        for (i, e) in [o.alpha_rad - a, o.beta_rad - b].into_iter().enumerate() {
            m[i] += e;
            v[i] += e * e;
        }
    }
    // Expected: noise ⊕ uniform quantisation (σ² + LSB²/12).
    let expect = (cfg.noise_sigma_rad.powi(2) + cfg.lsb_rad.powi(2) / 12.0).sqrt();
    for i in 0..2 {
        let mean = m[i] / n as f64;
        let std = (v[i] / n as f64 - mean * mean).sqrt();
        println!(
            "DSS axis {i}: std {:.5}° (expected {:.5}°), mean {:.2e}°",
            std / RAD_PER_DEG,
            expect / RAD_PER_DEG,
            mean / RAD_PER_DEG
        );
        assert!((std / expect - 1.0).abs() < 0.015);
        assert!(mean.abs() < 5.0 * expect / (n as f64).sqrt());
    }
}

/// Independent Table 1 geometry: two-body Kepler orbit and the Astronomical
/// Almanac low-precision Sun (≈0.01°), body aligned with the orbit frame.
fn table1_snap(t: f64) -> TruthSnapshot {
    let d = RAD_PER_DEG;
    let mu: f64 = 3.986_004_418e14;
    let (a, e, inc, argp, raan, m0): (f64, f64, f64, f64, f64, f64) = (
        7_204_086.182_7,
        0.0022043,
        98.6839699 * d,
        113.1045383 * d,
        78.1290476 * d,
        66.7689358 * d,
    );
    let n = (mu / (a * a * a)).sqrt();
    let m = m0 + n * t;
    let mut ea = m;
    for _ in 0..30 {
        ea -= (ea - e * ea.sin() - m) / (1.0 - e * ea.cos());
    }
    let nu = 2.0 * ((1.0 + e).sqrt() * (ea / 2.0).sin()).atan2((1.0 - e).sqrt() * (ea / 2.0).cos());
    let r = a * (1.0 - e * ea.cos());
    let p = a * (1.0 - e * e);
    let u = argp + nu;
    let (co, so, ci, si, cu, su) = (
        raan.cos(),
        raan.sin(),
        inc.cos(),
        inc.sin(),
        u.cos(),
        u.sin(),
    );
    let rh = Vec3::new(co * cu - so * su * ci, so * cu + co * su * ci, su * si);
    let th = Vec3::new(-co * su - so * cu * ci, -so * su + co * cu * ci, cu * si);
    let vr = (mu / p).sqrt() * e * nu.sin();
    let vt = (mu / p).sqrt() * (1.0 + e * nu.cos());
    let jd = 2452275.5 + 3.0 / 24.0 + 50.0 / 1440.0 + t / 86400.0;
    let dd = jd - 2451545.0;
    let l = (280.460 + 0.9856474 * dd) * d;
    let g = (357.528 + 0.9856003 * dd) * d;
    let lam = l + (1.915 * g.sin() + 0.020 * (2.0 * g).sin()) * d;
    let eps = (23.439 - 4e-7 * dd) * d;
    let dist = (1.00014 - 0.01671 * g.cos() - 0.00014 * (2.0 * g).cos()) * AU_M;
    let mut s = base_snap();
    s.t_ns = (t * 1e9) as i64;
    s.env_t_ns = s.t_ns; // synthetic environment, set by hand
    s.r_eci_m = rh * r;
    s.v_eci_m_s = rh * vr + th * vt;
    s.sun_dir_eci = Vec3::new(lam.cos(), eps.cos() * lam.sin(), eps.sin() * lam.sin());
    s.sun_dist_m = dist;
    s.q_body_from_eci = q_orbit_from_eci(&s.r_eci_m, &s.v_eci_m_s).unwrap();
    s
}

#[test]
fn val_dss_paper_mount_sees_sun_near_south_pole() {
    let dss = SunSensor::new(DssConfig::paper_default(), &RngStreams::new(1)).unwrap();
    let (mut first, mut last, mut count) = (f64::NAN, f64::NAN, 0);
    let mut south_pole_t = 0.0;
    let mut min_z = f64::INFINITY;
    for k in 0..6081 {
        let t = k as f64;
        let s = table1_snap(t);
        if s.r_eci_m.z < min_z {
            min_z = s.r_eci_m.z;
            south_pole_t = t;
        }
        // Eclipse is not modelled in this oracle: check the FOV geometry only.
        if dss.true_angles(&s).2 {
            if first.is_nan() {
                first = t;
            }
            last = t;
            count += 1;
        }
    }
    let mid = 0.5 * (first + last);
    println!(
        "south pole at {south_pole_t} s; Sun in FOV {first}..{last} s ({count} s), centre {mid} s"
    );
    assert!((south_pole_t - 1523.0).abs() <= 2.0);
    assert_eq!(
        count as f64,
        last - first + 1.0,
        "one contiguous window per orbit"
    );
    assert!(
        (180..=300).contains(&count),
        "window of a few minutes: {count} s"
    );
    assert!(
        (mid - south_pole_t).abs() < 30.0,
        "window centred on the south pole"
    );
    // At the window centre the Sun is near the boresight.
    let (a, b, _) = dss.true_angles(&table1_snap(mid));
    assert!(
        a.abs() < 0.5 * RAD_PER_DEG && b.abs() < 0.5 * RAD_PER_DEG,
        "a {a}, b {b}"
    );
}

// ----------------------------------------------------------------- SPS ----

#[test]
fn val_closed_form_ecef_conversion() {
    // (1) An Earth-fixed point: r_eci(t) = R3(−G(t)) r_ecef, G = G0 + ω_E t,
    // v_eci = dr_eci/dt analytically ⇒ converted ECEF velocity must be zero.
    let r_ecef = Vec3::new(4.0e6, -3.0e6, 4.5e6);
    for &g in &[0.0, 0.7, 2.5, -1.9, 6.0] {
        let (s, c) = f64::sin_cos(g);
        let r_eci = Vec3::new(
            c * r_ecef.x - s * r_ecef.y,
            s * r_ecef.x + c * r_ecef.y,
            r_ecef.z,
        );
        let w = OMEGA_EARTH_RAD_S;
        let v_eci = Vec3::new(
            -w * (s * r_ecef.x + c * r_ecef.y),
            w * (c * r_ecef.x - s * r_ecef.y),
            0.0,
        );
        let (r, v) = eci_to_ecef(&r_eci, &v_eci, g);
        assert!(
            (r - r_ecef).norm() < 1e-8 && v.norm() < 1e-9,
            "g {g}: {r:?} {v:?}"
        );
    }
    // (2) GMST = 90°: ECI +x lies along ECEF −y.
    let (r, _) = eci_to_ecef(&Vec3::new(7e6, 0.0, 0.0), &Vec3::zeros(), PI / 2.0);
    assert!((r - Vec3::new(0.0, -7e6, 0.0)).norm() < 1e-6);
    // (3) Finite difference of r_ecef along a moving orbit.
    let w_orb = 1.03e-3;
    let state = |t: f64| {
        let r = Vec3::new(
            7.2e6 * (w_orb * t).cos(),
            7.2e6 * 0.2 * (w_orb * t).sin(),
            7.2e6 * 0.98 * (w_orb * t).sin(),
        );
        let v = Vec3::new(
            -7.2e6 * w_orb * (w_orb * t).sin(),
            7.2e6 * 0.2 * w_orb * (w_orb * t).cos(),
            7.2e6 * 0.98 * w_orb * (w_orb * t).cos(),
        );
        (r, v, 1.1 + OMEGA_EARTH_RAD_S * t)
    };
    let t0 = 500.0;
    let h = 0.01;
    let ecef = |t: f64| {
        let (r, v, g) = state(t);
        eci_to_ecef(&r, &v, g)
    };
    let fd = (ecef(t0 + h).0 - ecef(t0 - h).0) / (2.0 * h);
    let (_, v) = ecef(t0);
    assert!((fd - v).norm() < 1e-4, "fd {fd:?} vs {v:?}");
    // Sensor wiring: noise-free SPS equals the conversion, tagged with the epoch.
    let mut cfg = SpsConfig::paper_default();
    cfg.position_noise_m = 0.0;
    cfg.velocity_noise_m_s = 0.0;
    let mut sps = Sps::new(cfg, &RngStreams::new(1)).unwrap();
    let (r_eci, v_eci, g) = state(t0);
    let mut s = base_snap();
    s.t_ns = 500_000_000_000;
    s.env_t_ns = s.t_ns; // synthetic environment, set by hand
    s.r_eci_m = r_eci;
    s.v_eci_m_s = v_eci;
    s.gmst_rad = g;
    let fix = sps.sample(&s);
    let (r, v) = eci_to_ecef(&r_eci, &v_eci, g);
    assert!(fix.valid && fix.t_ns == s.t_ns);
    assert_eq!(fix.r_ecef_m, [r.x, r.y, r.z]);
    assert_eq!(fix.v_ecef_m_s, [v.x, v.y, v.z]);
}

#[test]
fn val_sps_noise_mean_std() {
    let cfg = SpsConfig::paper_default();
    let mut sps = Sps::new(cfg.clone(), &RngStreams::new(77)).unwrap();
    let mut s = base_snap();
    s.gmst_rad = 0.4;
    let (r, v) = eci_to_ecef(&s.r_eci_m, &s.v_eci_m_s, s.gmst_rad);
    let n = 100_000;
    let mut stats = [[0.0f64; 2]; 6];
    let mut cross_xy = 0.0;
    for k in 0..n {
        s.t_ns = k * cfg.period_ns;
        s.env_t_ns = s.t_ns; // synthetic environment, set by hand
        let f = sps.sample(&s);
        let e = [
            f.r_ecef_m[0] - r.x,
            f.r_ecef_m[1] - r.y,
            f.r_ecef_m[2] - r.z,
            f.v_ecef_m_s[0] - v.x,
            f.v_ecef_m_s[1] - v.y,
            f.v_ecef_m_s[2] - v.z,
        ];
        for i in 0..6 {
            stats[i][0] += e[i];
            stats[i][1] += e[i] * e[i];
        }
        cross_xy += e[0] * e[1];
    }
    for i in 0..6 {
        let sigma = if i < 3 {
            cfg.position_noise_m
        } else {
            cfg.velocity_noise_m_s
        };
        let mean = stats[i][0] / n as f64;
        let std = (stats[i][1] / n as f64 - mean * mean).sqrt();
        println!("SPS comp {i}: mean {mean:.3e}, std {std:.4} (σ {sigma})");
        assert!(mean.abs() < 5.0 * sigma / (n as f64).sqrt());
        assert!((std / sigma - 1.0).abs() < 0.015);
    }
    let corr = cross_xy / n as f64 / (cfg.position_noise_m * cfg.position_noise_m);
    assert!(corr.abs() < 0.02, "x–y correlation {corr}");
}

#[test]
fn val_sps_outages_honoured() {
    let mut cfg = SpsConfig::paper_default();
    cfg.outages_s = vec![[10.0, 20.0], [100.0, 100.5]];
    cfg.latency_ns = 150_000_000;
    let mut sps = Sps::new(cfg, &RngStreams::new(1)).unwrap();
    assert_eq!(sps.latency_ns(), 150_000_000);
    let mut at = |t_ns: i64| {
        let mut s = base_snap();
        s.t_ns = t_ns;
        s.env_t_ns = s.t_ns; // synthetic environment, set by hand
        sps.sample(&s)
    };
    assert!(at(9_999_999_999).valid);
    let f = at(10_000_000_000);
    assert!(!f.valid && f.r_ecef_m == [0.0; 3] && f.v_ecef_m_s == [0.0; 3]);
    assert!(!at(19_999_999_999).valid);
    assert!(at(20_000_000_000).valid);
    assert!(!at(100_000_000_000).valid);
    assert!(at(100_500_000_000).valid);
}

// --------------------------------------------------------- determinism ----

/// A run of all four sensors over varying snapshots, as raw bits.
fn run_all(streams: &RngStreams, n: i64) -> Vec<u64> {
    let mut gcfg = GyroConfig::paper_default();
    gcfg.random_drift = GyroRandomDrift::Farrenkopf {
        arw_rad_sqrt_s: 1e-6,
        rrw_rad_s_sqrt_s: 1e-9,
        gauss_markov: Some(GaussMarkovBias {
            sigma_rad_s: 1e-6,
            tau_s: 36000.0,
        }),
    };
    let mut gyro = Gyro::new(gcfg, streams).unwrap();
    let mut es = ParametricEarthSensor::new(EarthSensorConfig::paper_default(), streams).unwrap();
    let mut dss = SunSensor::new(
        DssConfig {
            q_sensor_from_body: Quat::identity(),
            ..DssConfig::paper_default()
        },
        streams,
    )
    .unwrap();
    let mut sps = Sps::new(SpsConfig::paper_default(), streams).unwrap();
    let mut out = Vec::new();
    for k in 0..n {
        let t_ns = k * 32_768_000;
        let mut s = es_snap(t_ns, &Vec3::new(1e-3, -2e-3, 5e-4));
        let sun = sun_snap(&Vec3::new(0.02, -0.01, 1.0));
        s.sun_dir_eci = sun.sun_dir_eci;
        s.sun_dist_m = sun.sun_dist_m;
        s.r_eci_m = sun.r_eci_m;
        s.q_body_from_eci =
            Quat::identity() * quat_from_rotvec(&Vec3::new(0.0, 1e-6 * k as f64, 0.0));
        let p = gyro.sample(&s);
        out.extend(p.delta_counts.iter().map(|&c| c as u32 as u64));
        out.extend(
            gyro.true_drift_rate_body_rad_s()
                .iter()
                .map(|x| x.to_bits()),
        );
        let a = es.sample_angles(&s);
        out.push(a.roll_rad.to_bits());
        out.push(a.pitch_rad.to_bits());
        let d = dss.sample(&s);
        out.push(d.alpha_rad.to_bits());
        out.push(d.beta_rad.to_bits());
        let f = sps.sample(&s);
        out.extend(
            f.r_ecef_m
                .iter()
                .chain(f.v_ecef_m_s.iter())
                .map(|x| x.to_bits()),
        );
    }
    out
}

#[test]
fn determinism_same_seed_bit_identical() {
    let a = run_all(&RngStreams::new(123), 2000);
    let b = run_all(&RngStreams::new(123), 2000);
    assert_eq!(a, b);
    let c = run_all(&RngStreams::new(124), 2000);
    assert_ne!(a, c);
}

#[test]
fn determinism_new_stream_does_not_change_existing() {
    let streams = RngStreams::new(123);
    let reference = run_all(&streams, 500);
    // Another consumer (a new sensor) takes its own stream and draws from it
    // heavily before the existing sensors are built: nothing changes.
    let mut extra = streams.stream("magnetometer/x");
    for _ in 0..10_000 {
        extra.normal();
    }
    let again = run_all(&streams, 500);
    assert_eq!(reference, again);
    // And one sensor's noise is independent of whether the others exist.
    let mut es1 = ParametricEarthSensor::new(EarthSensorConfig::paper_default(), &streams).unwrap();
    let mut alone = Vec::new();
    for k in 0..500 {
        alone.push(
            es1.sample_angles(&es_snap(k * 250_000_000, &Vec3::zeros()))
                .roll_rad
                .to_bits(),
        );
    }
    let mut gyro = Gyro::new(GyroConfig::paper_default(), &streams).unwrap();
    let mut es2 = ParametricEarthSensor::new(EarthSensorConfig::paper_default(), &streams).unwrap();
    let mut with_gyro = Vec::new();
    for k in 0..500 {
        let s = es_snap(k * 250_000_000, &Vec3::zeros());
        gyro.sample(&s);
        with_gyro.push(es2.sample_angles(&s).roll_rad.to_bits());
    }
    assert_eq!(alone, with_gyro);
}

// ------------------------------------------------------ invalid params ----

#[test]
fn invalid_parameters_are_rejected_naming_the_field() {
    let st = RngStreams::new(0);
    let gyro_err = |f: &dyn Fn(&mut GyroConfig)| {
        let mut c = GyroConfig::paper_default();
        f(&mut c);
        Gyro::new(c, &st).unwrap_err()
    };
    let e = gyro_err(&|c| c.quantization_rad = -1e-6);
    assert_eq!(e.field, "gyro.quantization_deg");
    assert!(
        e.value < 0.0 && e.to_string().contains("gyro.quantization_deg"),
        "{e}"
    );
    assert_eq!(gyro_err(&|c| c.period_ns = 0).field, "gyro.period_ms");
    assert_eq!(
        gyro_err(&|c| c.scale_factor[1] = f64::NAN).field,
        "gyro.scale_factor_ppm"
    );
    assert_eq!(
        gyro_err(&|c| c.misalignment_rad[4] = 0.5).field,
        "gyro.misalignment_urad"
    );
    let e = gyro_err(&|c| c.fixed_drift_rad_s[2] = f64::INFINITY);
    assert_eq!(e.field, "gyro.fixed_drift_deg_h");
    assert_eq!(
        gyro_err(&|c| c.max_rate_rad_s = 0.0).field,
        "gyro.max_rate_deg_s"
    );
    assert_eq!(
        gyro_err(&|c| c.max_rate_rad_s = 1e6).field,
        "gyro.max_rate_deg_s"
    );
    assert_eq!(
        gyro_err(&|c| c.random_drift = GyroRandomDrift::White { sigma_rad_s: -1.0 }).field,
        "gyro.random_drift_deg_h_3sigma"
    );
    let far = |sv: f64, su: f64, gm: Option<GaussMarkovBias>| GyroRandomDrift::Farrenkopf {
        arw_rad_sqrt_s: sv,
        rrw_rad_s_sqrt_s: su,
        gauss_markov: gm,
    };
    assert_eq!(
        gyro_err(&|c| c.random_drift = far(-1.0, 0.0, None)).field,
        "gyro.arw_deg_sqrt_h"
    );
    assert_eq!(
        gyro_err(&|c| c.random_drift = far(0.0, f64::NAN, None)).field,
        "gyro.rrw_deg_h_sqrt_h"
    );
    let gm = |s: f64, t: f64| {
        Some(GaussMarkovBias {
            sigma_rad_s: s,
            tau_s: t,
        })
    };
    assert_eq!(
        gyro_err(&|c| c.random_drift = far(0.0, 0.0, gm(1e-6, 0.0))).field,
        "gyro.bias_gm_tau_h"
    );
    assert_eq!(
        gyro_err(&|c| c.random_drift = far(0.0, 0.0, gm(-1e-6, 10.0))).field,
        "gyro.bias_gm_sigma_deg_h"
    );
    let e = gyro_err(&|c| c.quantization_rad = 2.0 * RAD_PER_DEG);
    assert!(
        (e.value - 2.0).abs() < 1e-12,
        "value reported in the key's unit (deg): {}",
        e.value
    );

    let es_err = |f: &dyn Fn(&mut EarthSensorConfig)| {
        let mut c = EarthSensorConfig::paper_default();
        f(&mut c);
        ParametricEarthSensor::new(c, &st).unwrap_err().field
    };
    assert_eq!(
        es_err(&|c| c.noise_sigma_rad[1] = -0.1),
        "earth_sensor.noise_deg_3sigma"
    );
    assert_eq!(es_err(&|c| c.period_ns = -5), "earth_sensor.rate_hz");
    assert_eq!(
        es_err(&|c| c.systematic[1].amp_2w0_rad = 1.0),
        "earth_sensor.pitch.amp_2w0_deg"
    );
    assert_eq!(
        es_err(&|c| c.systematic[0].phase_1w0_rad = f64::NAN),
        "earth_sensor.roll.phase_1w0_deg"
    );
    assert_eq!(
        es_err(&|c| c.orbit_period_s = 0.0),
        "earth_sensor.orbit_period_s"
    );
    assert_eq!(
        es_err(&|c| c.lock_range_rad = 0.0),
        "earth_sensor.lock_range_deg"
    );
    assert_eq!(
        es_err(&|c| c.glitches = vec![EsGlitch {
            t_start_s: 5.0,
            t_end_s: 4.0,
            offset_rad: [0.0; 2],
            invalidate: false
        }]),
        "earth_sensor.glitches.t_end_s"
    );

    let dss_err = |f: &dyn Fn(&mut DssConfig)| {
        let mut c = DssConfig::paper_default();
        f(&mut c);
        SunSensor::new(c, &st).unwrap_err().field
    };
    assert_eq!(
        dss_err(&|c| c.fov_half_angle_rad = 0.0),
        "sun_sensor.fov_half_angle_deg"
    );
    assert_eq!(
        dss_err(&|c| c.fov_half_angle_rad = 1.6),
        "sun_sensor.fov_half_angle_deg"
    );
    assert_eq!(
        dss_err(&|c| c.noise_sigma_rad = -1.0),
        "sun_sensor.noise_deg_3sigma"
    );
    assert_eq!(dss_err(&|c| c.lsb_rad = f64::NAN), "sun_sensor.lsb_deg");
    assert_eq!(dss_err(&|c| c.period_ns = 0), "sun_sensor.rate_hz");
    assert_eq!(
        dss_err(&|c| c.q_sensor_from_body =
            Quat::new_unchecked(nadir_geometry::Quaternion::new(2.0, 0.0, 0.0, 0.0))),
        "sun_sensor.mounting"
    );

    let sps_err = |f: &dyn Fn(&mut SpsConfig)| {
        let mut c = SpsConfig::paper_default();
        f(&mut c);
        Sps::new(c, &st).unwrap_err().field
    };
    assert_eq!(
        sps_err(&|c| c.position_noise_m = -1.0),
        "sps.position_noise_m"
    );
    assert_eq!(
        sps_err(&|c| c.velocity_noise_m_s = f64::NAN),
        "sps.velocity_noise_m_s"
    );
    assert_eq!(sps_err(&|c| c.latency_ns = -1), "sps.latency_ms");
    assert_eq!(sps_err(&|c| c.period_ns = 0), "sps.rate_hz");
    assert_eq!(
        sps_err(&|c| c.outages_s = vec![[3.0, 3.0]]),
        "sps.outages.t_end_s"
    );
}

/// Oracle: the closed form of the six-channel layout's least squares. With `HᵀH = 2 I`, the
/// body angle from the channels is `½ Hᵀ m`; summed over 20 000 intervals of a varying body
/// rate it equals `Σ Δθ_true + (b + ½ Hᵀ δb) T` to the quantisation (each channel's summed
/// error stays within half a count, so the body error within `½ Σ_c |h_c,k| q/2 ≤ q`).
#[test]
fn val_closed_form_six_channel_least_squares() {
    use nadir_interfaces::SIX_CHANNEL_AXES;
    use nadir_truth::sensors::gyro_cluster::GyroCluster;
    let mut cfg = GyroConfig::paper_default();
    cfg.random_drift = GyroRandomDrift::White { sigma_rad_s: 0.0 };
    let delta = [0.5, -0.3, 0.2, -0.4, 0.3, -0.2].map(|x| x * DPH);
    let mut g = GyroCluster::six_channel(cfg, delta, &RngStreams::new(9)).unwrap();
    let dt_ns = cfg.period_ns;
    let dt = dt_ns as f64 * 1e-9;
    let mut snap = base_snap();
    g.reset(&snap);
    let (mut sum_true, mut counts) = (Vec3::zeros(), [0i64; 6]);
    let n = 20_000;
    for k in 1..=n {
        snap.t_ns = k * dt_ns;
        let t = k as f64 * dt;
        let w = Vec3::new(1e-3 * (0.01 * t).sin(), -1.1e-3, 5e-4 * (0.003 * t).cos());
        let d = w * dt;
        sum_true += d;
        let a = g.sample_rate_integral(&snap, &d);
        let b = g.sample_redundant(&snap, &d).expect("six channels");
        for c in 0..3 {
            counts[c] += i64::from(a.delta_counts[c]);
            counts[3 + c] += i64::from(b.delta_counts[c]);
        }
    }
    let q = cfg.quantization_rad;
    let span = n as f64 * dt;
    let mut body = Vec3::zeros();
    let mut own = Vec3::zeros();
    for (c, a) in SIX_CHANNEL_AXES.iter().enumerate() {
        body += Vec3::from(*a) * (0.5 * counts[c] as f64 * q);
        own += Vec3::from(*a) * (0.5 * delta[c]);
    }
    let expect = sum_true + (Vec3::from(cfg.fixed_drift_rad_s) + own) * span;
    let err = (body - expect).abs().max();
    assert!(err <= q, "{err:e} rad (q = {q:e})");
    // The truth log's body drift is that same least-squares drift.
    let logged = g.true_drift_rate_body_rad_s();
    let want = Vec3::from(cfg.fixed_drift_rad_s) + own;
    assert!((logged - want).norm() < 1e-18, "{logged:?} vs {want:?}");
}
