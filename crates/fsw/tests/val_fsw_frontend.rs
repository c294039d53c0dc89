//! Validation of the flight-software front end: gyro processing, onboard
//! sidereal angle, orbit frame from SPS, onboard Sun ephemeris.
//!
//! Oracles: independent forward gyro models (written here, not in the crate),
//! closed forms (LVLH axes from orbital elements, circular-orbit rate, J2
//! yaw-rate closed form, Earth-fixed point in ECI), the Kepler solution,
//! a fine-step integration, ERFA-generated GMST and skyfield/DE421 Sun data
//! (CSV files in `validation/data/`, produced by other tools).
//!
//! Measured numbers are printed (`cargo test -- --nocapture`).

use nadir_fsw::gyro::{GyroProcessingParams, GyroProcessor};
use nadir_fsw::orbit_frame::{
    accel_j2_eci, ecef_to_eci, eci_to_ecef, orbit_rate_in_orbit, propagate_rv, propagate_rv_steps,
    propagate_rv_two_body, FixStatus, OrbitFrame, OrbitFrameParams, MAX_SPS_TIMEOUT_S,
};
use nadir_fsw::sidereal::{gmst82_at_rad, gmst82_rad};
use nadir_fsw::OrbitSource;
use nadir_geometry::consts::{J2_EARTH, MU_EARTH_M3_S2, OMEGA_EARTH_RAD_S, RAD_PER_DEG, R_EARTH_M};
use nadir_geometry::{q_orbit_from_eci, rotvec, Mat3, Quat, Vec3};
use nadir_interfaces::{GyroPacket, SpsFix};
use std::f64::consts::PI;

// ---------------------------------------------------------------- helpers

/// Table 1 osculating elements (docs/model.md#table-1).
#[derive(Clone, Copy)]
struct Elements {
    a: f64,
    e: f64,
    i: f64,
    raan: f64,
    argp: f64,
    m: f64,
}

fn table1() -> Elements {
    Elements {
        a: 7_204_086.182_7,
        e: 0.002_204_3,
        i: 98.683_969_9 * RAD_PER_DEG,
        raan: 78.129_047_6 * RAD_PER_DEG,
        argp: 113.104_538_3 * RAD_PER_DEG,
        m: 66.768_935_8 * RAD_PER_DEG,
    }
}

fn solve_kepler(m: f64, e: f64) -> f64 {
    let mut ea = m;
    for _ in 0..50 {
        ea -= (ea - e * ea.sin() - m) / (1.0 - e * ea.cos());
    }
    ea
}

/// Elements → ECI r, v (perifocal closed form); also returns the true anomaly.
fn rv_from_elements(el: &Elements) -> (Vec3, Vec3, f64) {
    let ea = solve_kepler(el.m, el.e);
    let nu = 2.0
        * ((1.0 + el.e).sqrt() * (ea / 2.0).sin()).atan2((1.0 - el.e).sqrt() * (ea / 2.0).cos());
    let p = el.a * (1.0 - el.e * el.e);
    let r = p / (1.0 + el.e * nu.cos());
    let r_pf = Vec3::new(r * nu.cos(), r * nu.sin(), 0.0);
    let k = (MU_EARTH_M3_S2 / p).sqrt();
    let v_pf = Vec3::new(-k * nu.sin(), k * (el.e + nu.cos()), 0.0);
    let rot = rot_z(el.raan) * rot_x(el.i) * rot_z(el.argp);
    (rot * r_pf, rot * v_pf, nu)
}

/// Active rotation about z (vector rotated by +a).
fn rot_z(a: f64) -> Mat3 {
    Mat3::new(a.cos(), -a.sin(), 0.0, a.sin(), a.cos(), 0.0, 0.0, 0.0, 1.0)
}
fn rot_x(a: f64) -> Mat3 {
    Mat3::new(1.0, 0.0, 0.0, 0.0, a.cos(), -a.sin(), 0.0, a.sin(), a.cos())
}

/// Two-body state after `dt` from the Kepler solution.
fn kepler_after(el: &Elements, dt: f64) -> (Vec3, Vec3) {
    let n = (MU_EARTH_M3_S2 / el.a.powi(3)).sqrt();
    let e2 = Elements {
        m: el.m + n * dt,
        ..*el
    };
    let (r, v, _) = rv_from_elements(&e2);
    (r, v)
}

/// ECI → ECEF written independently of the crate: r_e = R3(θ) r_i,
/// v_e = R3(θ) v_i − ω_E × r_e, with R3(θ) = [[c, s, 0], [−s, c, 0], [0, 0, 1]].
fn to_ecef_indep(theta: f64, r: &Vec3, v: &Vec3) -> (Vec3, Vec3) {
    let (s, c) = theta.sin_cos();
    let re = Vec3::new(c * r.x + s * r.y, -s * r.x + c * r.y, r.z);
    let vr = Vec3::new(c * v.x + s * v.y, -s * v.x + c * v.y, v.z);
    let ve = vr - Vec3::new(-OMEGA_EARTH_RAD_S * re.y, OMEGA_EARTH_RAD_S * re.x, 0.0);
    (re, ve)
}

fn params() -> OrbitFrameParams {
    OrbitFrameParams::default()
}

/// SPS fix at `t_ns` for the ECI state (r, v) (no noise).
fn fix_from_eci(p: &OrbitFrameParams, t_ns: i64, r: &Vec3, v: &Vec3) -> SpsFix {
    let theta = gmst82_at_rad(p.epoch_jd_utc, t_ns);
    let (re, ve) = to_ecef_indep(theta, r, v);
    SpsFix {
        t_ns,
        r_ecef_m: [re.x, re.y, re.z],
        v_ecef_m_s: [ve.x, ve.y, ve.z],
        valid: true,
    }
}

/// Angle (rad) of the rotation between two quaternions.
fn angle_between(a: &Quat, b: &Quat) -> f64 {
    rotvec(&(a * b.inverse())).norm()
}

// ------------------------------------------------------------------ gyro

/// Independent forward model: input axes = rows of G (unit, tilted),
/// θ_g,i = (1 + s_i) g_i·θ_b + b_i dt; uplink M = G⁻¹ − I.
fn forward_setup() -> (Mat3, [f64; 3], [f64; 3], GyroProcessingParams) {
    // g_x tilted by (1.2e-3 toward y, −0.7e-3 toward z), etc.
    let gx = Vec3::new(1.0, 1.2e-3, -0.7e-3).normalize();
    let gy = Vec3::new(-0.4e-3, 1.0, 2.1e-3).normalize();
    let gz = Vec3::new(0.9e-3, -1.5e-3, 1.0).normalize();
    let g = Mat3::from_rows(&[gx.transpose(), gy.transpose(), gz.transpose()]);
    let s = [150e-6, -80e-6, 220e-6];
    let b = [
        -5.0 / 3600.0 * RAD_PER_DEG,
        5.0 / 3600.0 * RAD_PER_DEG,
        5.0 / 3600.0 * RAD_PER_DEG,
    ];
    let ginv = g.try_inverse().unwrap();
    let m = ginv - Mat3::identity();
    let mut mis = [[0.0; 3]; 3];
    for (i, row) in mis.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            *x = m[(i, j)];
        }
    }
    let p = GyroProcessingParams {
        drift_comp_rad_s: b,
        scale_factor: s,
        misalignment: mis,
        ..Default::default()
    };
    (g, s, b, p)
}

fn forward(g: &Mat3, s: &[f64; 3], b: &[f64; 3], theta_b: &Vec3, dt: f64) -> Vec3 {
    let gt = g * theta_b;
    Vec3::new(
        (1.0 + s[0]) * gt.x + b[0] * dt,
        (1.0 + s[1]) * gt.y + b[1] * dt,
        (1.0 + s[2]) * gt.z + b[2] * dt,
    )
}

#[test]
fn val_independent_forward_gyro_calibration_roundtrip() {
    let (g, s, b, p) = forward_setup();
    let proc = GyroProcessor::new(p).unwrap();
    let dt = p.interval_s;
    let mut worst: f64 = 0.0;
    // Rates from the nominal orbit rate to a 1 deg/s slew, various directions.
    for k in 0..200 {
        let kf = k as f64;
        let w = Vec3::new((0.37 * kf).sin(), -1.0 + 0.01 * kf.cos(), (1.3 * kf).cos())
            * (1.0e-3 + 1.7e-4 * kf);
        let theta_b = w * dt;
        let raw = forward(&g, &s, &b, &theta_b, dt);
        let back = proc.correct_angle(&raw, dt);
        worst = worst.max((back - theta_b).norm() / theta_b.norm());
    }
    println!("gyro calibration inversion: worst relative error {worst:.3e}");
    assert!(worst < 1e-15 * 4.0, "{worst}");
}

#[test]
fn val_independent_forward_gyro_counts_roundtrip() {
    // Integer counts → process → body angle; the independent forward model
    // applied to that angle must give back counts · count_rad.
    let (g, s, b, p) = forward_setup();
    let proc = GyroProcessor::new(p).unwrap();
    let mut worst: f64 = 0.0;
    for k in 0..100i32 {
        let counts = [31 + k % 7, -2 - k, 5 * k - 250];
        let pkt = GyroPacket {
            t_ns: 1_000 + i64::from(k),
            delta_counts: counts,
            saturated: [false; 3],
        };
        let out = proc.process(&pkt);
        let raw = Vec3::new(
            f64::from(counts[0]),
            f64::from(counts[1]),
            f64::from(counts[2]),
        ) * p.count_rad;
        let fwd = forward(&g, &s, &b, &out.delta_theta_body_rad, p.interval_s);
        worst = worst.max((fwd - raw).norm() / raw.norm());
        assert_eq!(out.t_ns, pkt.t_ns);
        assert!(!out.saturated);
    }
    println!("gyro counts round trip: worst relative error {worst:.3e}");
    assert!(worst < 1e-15, "{worst}");
}

#[test]
fn val_closed_form_gyro_pure_drift_and_scale() {
    // No misalignment: Δθ_b,i = (c_i q − b_i dt)/(1 + s_i) exactly.
    let p = GyroProcessingParams {
        drift_comp_rad_s: [1e-5, -2e-5, 3e-5],
        scale_factor: [1e-4, -2e-4, 3e-4],
        ..Default::default()
    };
    let proc = GyroProcessor::new(p).unwrap();
    let pkt = GyroPacket {
        t_ns: 7,
        delta_counts: [10, 0, -3],
        saturated: [false, true, false],
    };
    let out = proc.process(&pkt);
    let q = 6.25e-5 * RAD_PER_DEG;
    let dt = 0.032768;
    let expect = [
        (10.0 * q - 1e-5 * dt) / (1.0 + 1e-4),
        (0.0 - -2e-5 * dt) / (1.0 - 2e-4),
        (-3.0 * q - 3e-5 * dt) / (1.0 + 3e-4),
    ];
    for i in 0..3 {
        assert!(
            (out.delta_theta_body_rad[i] - expect[i]).abs() <= 4e-16 * expect[i].abs(),
            "{i}"
        );
    }
    assert!(out.saturated && out.saturated_axes == [false, true, false]);
    // process_dt with the nominal interval is process.
    assert_eq!(
        proc.process_dt(&pkt, dt).delta_theta_body_rad,
        out.delta_theta_body_rad
    );
    // Default: one count = 6.25e-5 deg.
    let d = GyroProcessor::new(GyroProcessingParams::default()).unwrap();
    let one = d.process(&GyroPacket {
        t_ns: 0,
        delta_counts: [1, 0, 0],
        saturated: [false; 3],
    });
    assert!((one.delta_theta_body_rad.x - q).abs() < 1e-20);
}

#[test]
fn gyro_params_validation() {
    let mut p = GyroProcessingParams::default();
    assert!(p.validate().is_ok());
    p.scale_factor[1] = 0.5;
    let e = p.validate().unwrap_err();
    assert_eq!(e.field, "gyro.scale_factor[1]");
    assert_eq!(e.value, 0.5);
    let mut p = GyroProcessingParams::default();
    p.misalignment[2][0] = f64::NAN;
    assert_eq!(
        GyroProcessor::new(p).unwrap_err().field,
        "gyro.misalignment[2][0]"
    );
    let p = GyroProcessingParams {
        count_rad: 0.0,
        ..Default::default()
    };
    assert_eq!(p.validate().unwrap_err().field, "gyro.count_rad");
    let p = GyroProcessingParams {
        interval_s: -1.0,
        ..Default::default()
    };
    assert_eq!(p.validate().unwrap_err().field, "gyro.interval_s");
    let mut p = GyroProcessingParams::default();
    p.drift_comp_rad_s[0] = 1.0;
    assert_eq!(p.validate().unwrap_err().field, "gyro.drift_comp_rad_s[0]");
}

// ---------------------------------------------------------- orbit frame

#[test]
fn val_closed_form_ecef_eci_earth_fixed_point_and_roundtrip() {
    // A point fixed on the equator at Greenwich: in ECI it is at angle θ with
    // velocity ω_E R along the east direction.
    for &theta in &[0.0, 0.3, 2.0, 4.5, 6.2] {
        let r_e = Vec3::new(R_EARTH_M, 0.0, 0.0);
        let (r, v) = ecef_to_eci(theta, &r_e, &Vec3::zeros());
        let r_cf = R_EARTH_M * Vec3::new(theta.cos(), theta.sin(), 0.0);
        let v_cf = OMEGA_EARTH_RAD_S * R_EARTH_M * Vec3::new(-theta.sin(), theta.cos(), 0.0);
        assert!((r - r_cf).norm() < 1e-8);
        assert!((v - v_cf).norm() < 1e-12);
    }
    // Round trip crate ECI→ECEF→ECI and against the independent ECI→ECEF.
    let (r, v, _) = rv_from_elements(&table1());
    let mut worst_r: f64 = 0.0;
    let mut worst_v: f64 = 0.0;
    for k in 0..50 {
        let theta = 0.13 * k as f64;
        let (re, ve) = eci_to_ecef(theta, &r, &v);
        let (re2, ve2) = to_ecef_indep(theta, &r, &v);
        assert!((re - re2).norm() < 1e-8 && (ve - ve2).norm() < 1e-11);
        let (r2, v2) = ecef_to_eci(theta, &re, &ve);
        worst_r = worst_r.max((r2 - r).norm());
        worst_v = worst_v.max((v2 - v).norm());
    }
    println!("ECEF<->ECI round trip: |dr| max {worst_r:.2e} m, |dv| max {worst_v:.2e} m/s");
    assert!(worst_r < 1e-8 && worst_v < 1e-11);
}

#[test]
fn val_closed_form_lvlh_circular_equatorial() {
    // Through the full SPS path: fix → ECI → frame.
    let p = params();
    let mut of = OrbitFrame::new(p).unwrap();
    let rr = 7.0e6;
    let vv = (MU_EARTH_M3_S2 / rr).sqrt();
    let phi: f64 = 0.8;
    let r = rr * Vec3::new(phi.cos(), phi.sin(), 0.0);
    let v = vv * Vec3::new(-phi.sin(), phi.cos(), 0.0);
    assert_eq!(
        of.ingest_fix(&fix_from_eci(&p, 5_000_000_000, &r, &v)),
        FixStatus::Accepted
    );
    let st = of.evaluate(5_000_000_000, 0.0);
    assert_eq!(st.source, OrbitSource::Sps);
    let q = st.q_orbit_from_eci;
    // z_o = −r̂, x_o = along-track, y_o = −z_eci.
    assert!((q * (-r / rr) - Vec3::z()).norm() < 1e-12);
    assert!((q * Vec3::new(-phi.sin(), phi.cos(), 0.0) - Vec3::x()).norm() < 1e-12);
    assert!((q * Vec3::z() + Vec3::y()).norm() < 1e-12);
    assert!((st.r_eci_m - r).norm() < 1e-6 && (st.v_eci_m_s - v).norm() < 1e-9);
    // Equatorial: J2 has no out-of-plane component → ω_z = 0.
    assert!(st.omega_orbit_wrt_eci_in_orbit_rad_s.z.abs() < 1e-20);
}

#[test]
fn val_closed_form_lvlh_inclined() {
    let p = params();
    let el0 = table1();
    let mut worst: f64 = 0.0;
    for k in 0..24 {
        let el = Elements {
            e: 0.0,
            m: k as f64 * PI / 12.0,
            ..el0
        };
        let (r, v, nu) = rv_from_elements(&el);
        let u = el.argp + nu;
        let (si, ci) = el.i.sin_cos();
        let (so, co) = el.raan.sin_cos();
        let (su, cu) = u.sin_cos();
        let r_hat = Vec3::new(co * cu - so * su * ci, so * cu + co * su * ci, su * si);
        let t_hat = Vec3::new(-co * su - so * cu * ci, -so * su + co * cu * ci, cu * si);
        let h_hat = Vec3::new(si * so, -si * co, ci);
        let mut of = OrbitFrame::new(p).unwrap();
        let t_ns = 1_000_000_000 * k as i64;
        of.ingest_fix(&fix_from_eci(&p, t_ns, &r, &v));
        let q = of.evaluate(t_ns, 0.0).q_orbit_from_eci;
        worst = worst
            .max((q * t_hat - Vec3::x()).norm())
            .max((q * h_hat + Vec3::y()).norm())
            .max((q * r_hat + Vec3::z()).norm());
    }
    println!("LVLH axes vs closed form (inclined, circular): worst {worst:.2e}");
    assert!(worst < 1e-12);
}

#[test]
fn val_closed_form_orbit_rate_circular() {
    for &(rr, inc) in &[(6.9e6, 0.0), (7.2e6, 1.7), (4.2164e7, 0.1)] {
        let el = Elements {
            a: rr,
            e: 0.0,
            i: inc,
            raan: 0.4,
            argp: 0.0,
            m: 1.0,
        };
        let (r, v, _) = rv_from_elements(&el);
        let w = orbit_rate_in_orbit(&r, &v, false).unwrap();
        let n = (MU_EARTH_M3_S2 / rr.powi(3)).sqrt();
        assert!((-w.y - n).abs() < 1e-14 * n, "{} {}", w.y, n);
        assert_eq!(w.x, 0.0);
        assert_eq!(w.z, 0.0);
    }
}

#[test]
fn val_closed_form_j2_yaw_term_table1() {
    // ω_z = −r a_h / h with a_h = −(3μJ2R²/r⁴) sin i cos i sin u,
    // over one orbit of the Table 1 elements.
    let el0 = table1();
    let mut max_wz: f64 = 0.0;
    let mut worst: f64 = 0.0;
    let mut max_pitch_var: f64 = 0.0;
    let n0 = 2.0 * PI / 6080.929;
    for k in 0..720 {
        let el = Elements {
            m: k as f64 * PI / 360.0,
            ..el0
        };
        let (r, v, nu) = rv_from_elements(&el);
        let u = el.argp + nu;
        let rn = r.norm();
        let h = (MU_EARTH_M3_S2 * el.a * (1.0 - el.e * el.e)).sqrt();
        let a_h = -3.0 * MU_EARTH_M3_S2 * J2_EARTH * R_EARTH_M * R_EARTH_M / rn.powi(4)
            * el.i.sin()
            * el.i.cos()
            * u.sin();
        let wz_cf = -rn * a_h / h;
        let w = orbit_rate_in_orbit(&r, &v, true).unwrap();
        worst = worst.max((w.z - wz_cf).abs());
        max_wz = max_wz.max(w.z.abs());
        max_pitch_var = max_pitch_var.max((-w.y - n0).abs());
        // ω_y is h/r² exactly.
        assert!((-w.y - h / (rn * rn)).abs() < 1e-15);
        // J2 acceleration: radial part matches the closed form too
        // a·r̂ = −μ/r² − (3/2)μJ2R²/r⁴ (1 − 3 sin²i sin²u).
        let a = accel_j2_eci(&r);
        let ar_cf = -MU_EARTH_M3_S2 / (rn * rn)
            - 1.5 * MU_EARTH_M3_S2 * J2_EARTH * R_EARTH_M * R_EARTH_M / rn.powi(4)
                * (1.0 - 3.0 * (el.i.sin() * u.sin()).powi(2));
        assert!((a.dot(&r) / rn - ar_cf).abs() < 1e-12 * ar_cf.abs());
    }
    println!(
        "J2 yaw term: max |ω_z| = {max_wz:.4e} rad/s ({:.3e} deg/s), max |ω_z − closed form| = {worst:.2e} rad/s; \
         max |h/r² − ω0| = {max_pitch_var:.3e} rad/s",
        max_wz / RAD_PER_DEG
    );
    assert!((max_wz - 3.9e-7).abs() < 0.1e-7, "{max_wz}");
    assert!(worst < 1e-18);
    let w =
        orbit_rate_in_orbit(&rv_from_elements(&el0).0, &rv_from_elements(&el0).1, false).unwrap();
    assert_eq!(w.z, 0.0);
}

#[test]
fn val_kepler_extrapolation_error_two_body() {
    // RK4 extrapolation (two-body model) vs the Kepler solution.
    let el = table1();
    let (r0, v0, _) = rv_from_elements(&el);
    for &dt in &[0.032768, 1.0, 10.0, 20.0, 60.0, 600.0] {
        let (r, v) = propagate_rv_two_body(&r0, &v0, dt);
        let (rk, vk) = kepler_after(&el, dt);
        let ang = angle_between(
            &q_orbit_from_eci(&r, &v).unwrap(),
            &q_orbit_from_eci(&rk, &vk).unwrap(),
        );
        println!(
            "two-body extrapolation dt = {dt:>8} s: |dr| = {:.2e} m, |dv| = {:.2e} m/s, frame angle {ang:.2e} rad",
            (r - rk).norm(),
            (v - vk).norm()
        );
        // Bounds: ≤ 10 s (the default timeout, one RK4 step) and up to the
        // 600 s maximum timeout (30 steps of 20 s).
        let (dr_max, ang_max) = if dt <= 10.0 {
            (2e-5, 5e-12)
        } else {
            (1e-2, 2e-9)
        };
        assert!((r - rk).norm() < dr_max, "{dt}");
        assert!(ang < ang_max, "{dt}");
    }
}

#[test]
fn val_fine_rk4_extrapolation_error_j2() {
    // The evaluate() path (μ + J2) vs a fine-step (1 ms) integration of the same
    // model, over one cycle, 1 s, the default timeout and the maximum timeout.
    let p = params();
    let (r0, v0, _) = rv_from_elements(&table1());
    let t0 = 3_000_000_000_i64;
    let mut of = OrbitFrame::new(OrbitFrameParams {
        sps_timeout_s: MAX_SPS_TIMEOUT_S,
        ..p
    })
    .unwrap();
    of.ingest_fix(&fix_from_eci(&p, t0, &r0, &v0));
    let (_, rf, vf) = of.fix_state_eci().unwrap();
    assert!(
        (rf - r0).norm() < 1e-6 && (vf - v0).norm() < 1e-9,
        "fix ECI state"
    );
    for &dt in &[0.032768, 1.0, p.sps_timeout_s, MAX_SPS_TIMEOUT_S] {
        let st = of.evaluate(t0 + (dt * 1e9).round() as i64, 0.0);
        assert_eq!(st.source, OrbitSource::Sps);
        let n = (dt / 1e-3).round().max(1.0) as u32;
        let (rr, vr) = propagate_rv_steps(&r0, &v0, dt, n, accel_j2_eci);
        let ang = angle_between(&st.q_orbit_from_eci, &q_orbit_from_eci(&rr, &vr).unwrap());
        let w_ref = orbit_rate_in_orbit(&rr, &vr, true).unwrap();
        let dw = (st.omega_orbit_wrt_eci_in_orbit_rad_s - w_ref).norm();
        println!(
            "J2 extrapolation dt = {dt:>8} s: |dr| = {:.2e} m, frame angle {ang:.2e} rad, |dω| = {dw:.2e} rad/s",
            (st.r_eci_m - rr).norm()
        );
        // Up to FAST_PATH_MAX_AGE_S the per-cycle fast path (Taylor r, v; frame rotated at
        // the fix's rate) is used: its frame error is bounded by |ω̇| t²/2 with ω̇ ≈ 2eω0²
        // ≈ 5e-9 rad/s² (≤ 6e-9 rad, 3e-7°) and the rate is held at the fix value.
        let (ang_max, dw_max) = if dt <= nadir_fsw::orbit_frame::FAST_PATH_MAX_AGE_S {
            (1e-8, 1e-8)
        } else if dt <= 10.0 {
            (5e-12, 1e-16)
        } else {
            (2e-9, 5e-12)
        };
        assert!(ang < ang_max && dw < dw_max, "{dt}");
        assert!((st.fix_age_s - dt).abs() < 1e-9);
        // The J2-perturbed motion differs from two-body by much more (the
        // oracle can tell them apart).
        if dt >= 10.0 {
            let (r2, _) = propagate_rv_two_body(&r0, &v0, dt);
            assert!((r2 - rr).norm() > 1e3 * (st.r_eci_m - rr).norm());
        }
    }
}

#[test]
fn extrapolation_continuous_across_fixes() {
    // Noise-free 1 Hz fixes from a reference trajectory; evaluate every
    // 32.768 ms against the reference (fine RK4, 1.024 ms steps) and check
    // the per-cycle frame increment is smooth across fix switches.
    let p = params();
    let (r0, v0, _) = rv_from_elements(&table1());
    let mut of = OrbitFrame::new(p).unwrap();
    let cycle_ns = 32_768_000_i64;
    let (mut rf, mut vf) = (r0, v0); // fix trajectory (1 s grid)
    let (mut rc, mut vc) = (r0, v0); // reference on the cycle grid
    let mut next_fix = 0_i64;
    let mut prev: Option<Quat> = None;
    let mut prev_step: Option<f64> = None;
    let mut worst_err: f64 = 0.0;
    let mut worst_jerk: f64 = 0.0;
    for k in 0..400_i64 {
        let t = k * cycle_ns;
        while next_fix <= t {
            of.ingest_fix(&fix_from_eci(&p, next_fix, &rf, &vf));
            (rf, vf) = propagate_rv_steps(&rf, &vf, 1.0, 1000, accel_j2_eci);
            next_fix += 1_000_000_000;
        }
        let st = of.evaluate(t, 0.0);
        worst_err = worst_err.max(angle_between(
            &st.q_orbit_from_eci,
            &q_orbit_from_eci(&rc, &vc).unwrap(),
        ));
        (rc, vc) = propagate_rv_steps(&rc, &vc, 0.032768, 32, accel_j2_eci);
        if let Some(qp) = prev {
            let step = angle_between(&st.q_orbit_from_eci, &qp);
            if let Some(ps) = prev_step {
                worst_jerk = worst_jerk.max((step - ps).abs());
            }
            prev_step = Some(step);
        }
        prev = Some(st.q_orbit_from_eci);
    }
    println!(
        "1 Hz fixes, 32.768 ms cycles over 13 s: frame error vs reference max {worst_err:.2e} rad, \
         max change of the per-cycle increment {worst_jerk:.2e} rad"
    );
    // Fast path between fixes: frame error ≤ |ω̇| t²/2 (≈ 3e-9 rad at 1 s); at a fix switch
    // the frame steps by at most that error (measured 2.3e-9 rad, 1.3e-7°).
    assert!(worst_err < 1e-8);
    assert!(worst_jerk < 1e-8);
}

#[test]
fn sps_denied_fallback_rotates_at_nominal_rate() {
    let p = params();
    let (r0, v0, _) = rv_from_elements(&table1());
    // The closed form below is the pure pitch rotation: yaw term off.
    let p = OrbitFrameParams {
        j2_yaw_term: false,
        ..p
    };
    let mut of = OrbitFrame::new(p).unwrap();
    // No fix: None, identity, nominal rate.
    let st = of.evaluate(0, 1e-6);
    assert_eq!(st.source, OrbitSource::None);
    assert_eq!(st.q_orbit_from_eci, Quat::identity());
    assert!((st.omega_orbit_wrt_eci_in_orbit_rad_s.y + p.omega0_rad_s + 1e-6).abs() < 1e-18);
    assert!(st.fix_age_s.is_infinite());

    of.ingest_fix(&fix_from_eci(&p, 0, &r0, &v0));
    let t_to = (p.sps_timeout_s * 1e9) as i64;
    let at_timeout = of.evaluate(t_to, 0.0);
    assert_eq!(at_timeout.source, OrbitSource::Sps);
    let w0e = 2.0e-6;
    let w = p.omega0_rad_s + w0e;
    let mut worst: f64 = 0.0;
    for k in 1..=100_i64 {
        let t = t_to + k * 32_768_000;
        let st = of.evaluate(t, w0e);
        assert_eq!(st.source, OrbitSource::Denied);
        // Closed form: rotation about orbit y by (ω0+ω0E)(t − t_timeout).
        let ang = w * (t - t_to) as f64 * 1e-9;
        let q_cf = nadir_geometry::quat_from_rotvec(&Vec3::new(0.0, ang, 0.0))
            * at_timeout.q_orbit_from_eci;
        worst = worst.max(angle_between(&st.q_orbit_from_eci, &q_cf));
        assert!((st.omega_orbit_wrt_eci_in_orbit_rad_s - Vec3::new(0.0, -w, 0.0)).norm() < 1e-18);
        // r stays on the frame's −z axis.
        let z_in_eci = st.q_orbit_from_eci.inverse() * Vec3::z();
        assert!((st.r_eci_m.normalize() + z_in_eci).norm() < 1e-9);
        assert!((st.sps_omega0e_rad_s - at_timeout.sps_omega0e_rad_s).abs() < 1e-12);
    }
    println!("SPS-denied rotation vs closed form: worst {worst:.2e} rad");
    assert!(worst < 1e-12);
    // Sense of rotation: the denied frame follows the true orbit to first
    // order. After 60 s of denial, the error vs the true frame with ω0E = the
    // true h/r² − ω0 must be far smaller than the 60 s rotation itself.
    let mut of2 = OrbitFrame::new(p).unwrap();
    of2.ingest_fix(&fix_from_eci(&p, 0, &r0, &v0));
    let t = t_to + 60_000_000_000;
    let st = of2.evaluate(t, at_timeout.sps_omega0e_rad_s);
    let dt = t as f64 * 1e-9;
    let (rr, vr) = propagate_rv_steps(&r0, &v0, dt, 7000, accel_j2_eci);
    let err = angle_between(&st.q_orbit_from_eci, &q_orbit_from_eci(&rr, &vr).unwrap());
    println!(
        "SPS denied 60 s (ω0E from the last fix): frame error {err:.3e} rad ({:.2e} deg)",
        err / RAD_PER_DEG
    );
    assert!(err < 1e-3 * w * 60.0);
    // A new fix brings SPS back.
    of.ingest_fix(&fix_from_eci(&p, t, &rr, &vr));
    assert_eq!(of.evaluate(t + 1, 0.0).source, OrbitSource::Sps);
}

#[test]
fn invalid_fixes_ignored() {
    let p = params();
    let (r0, v0, _) = rv_from_elements(&table1());
    let mut of = OrbitFrame::new(p).unwrap();
    let good = fix_from_eci(&p, 2_000_000_000, &r0, &v0);
    assert_eq!(of.ingest_fix(&good), FixStatus::Accepted);
    let ref_state = of.evaluate(2_500_000_000, 0.0);
    let mut bad = good;
    bad.t_ns = 3_000_000_000;
    bad.valid = false;
    assert_eq!(of.ingest_fix(&bad), FixStatus::FlaggedInvalid);
    let mut nan = good;
    nan.t_ns = 3_000_000_000;
    nan.r_ecef_m[1] = f64::NAN;
    assert_eq!(of.ingest_fix(&nan), FixStatus::NonFinite);
    let mut inf = nan;
    inf.r_ecef_m[1] = 0.0;
    inf.v_ecef_m_s[2] = f64::INFINITY;
    assert_eq!(of.ingest_fix(&inf), FixStatus::NonFinite);
    let mut far = good;
    far.t_ns = 3_000_000_000;
    far.r_ecef_m = [1.0e9, 0.0, 0.0];
    assert_eq!(of.ingest_fix(&far), FixStatus::OutOfRange);
    let mut zero = good;
    zero.t_ns = 3_000_000_000;
    zero.r_ecef_m = [7.0e6, 0.0, 0.0];
    // v_ecef = −ω_E × r: zero inertial velocity, r × v_eci = 0 (degenerate).
    zero.v_ecef_m_s = [0.0, -OMEGA_EARTH_RAD_S * 7.0e6, 0.0];
    assert_eq!(of.ingest_fix(&zero), FixStatus::OutOfRange);
    assert_eq!(of.ingest_fix(&good), FixStatus::Stale);
    // 2 km off the propagated state (gate 1 km) one second later.
    let (r1, v1) = propagate_rv(&r0, &v0, 1.0);
    let off = Vec3::new(0.0, 2_000.0, 0.0);
    let mut jump = fix_from_eci(&p, 3_000_000_000, &(r1 + off), &v1);
    assert_eq!(of.ingest_fix(&jump), FixStatus::Gated);
    jump = fix_from_eci(&p, 3_000_000_000, &r1, &(v1 + Vec3::new(0.0, 0.0, 20.0)));
    assert_eq!(of.ingest_fix(&jump), FixStatus::Gated);
    let st = of.evaluate(2_500_000_000, f64::NAN);
    assert_eq!(st.q_orbit_from_eci, ref_state.q_orbit_from_eci);
    assert_eq!(st.r_eci_m, ref_state.r_eci_m);
    assert!(st.last_fix_rejected);
    assert_eq!((st.n_fixes_accepted, st.n_fixes_rejected), (1, 8));
    // NaN ω0E in denied mode is taken as 0: the output stays finite.
    let st = of.evaluate(200_000_000_000, f64::NAN);
    assert_eq!(st.source, OrbitSource::Denied);
    assert!(st.q_orbit_from_eci.coords.iter().all(|x| x.is_finite()));
    // After the previous fix expired, a far fix is taken (no gate) raw.
    let (r2, v2) = propagate_rv(&r0, &v0, 198.0);
    let off = Vec3::new(5_000.0, 0.0, 0.0);
    let far_ok = fix_from_eci(&p, 200_000_000_000, &(r2 + off), &v2);
    assert_eq!(of.ingest_fix(&far_ok), FixStatus::Accepted);
    let (_, rf, _) = of.fix_state_eci().unwrap();
    assert!((rf - r2 - off).norm() < 1e-6);
}

#[test]
fn orbit_params_validation() {
    assert!(OrbitFrameParams::default().validate().is_ok());
    let e = OrbitFrameParams {
        sps_timeout_s: 0.0,
        ..Default::default()
    }
    .validate()
    .unwrap_err();
    assert_eq!(e.field, "orbit.sps_timeout_s");
    let e = OrbitFrame::new(OrbitFrameParams {
        omega0_rad_s: f64::NAN,
        ..Default::default()
    })
    .unwrap_err();
    assert_eq!(e.field, "orbit.omega0_rad_s");
    let e = OrbitFrameParams {
        fix_blend_gain: 1.5,
        ..Default::default()
    }
    .validate()
    .unwrap_err();
    assert_eq!(e.field, "orbit.fix_blend_gain");
    let e = OrbitFrameParams {
        r_max_m: 1.0,
        ..Default::default()
    }
    .validate()
    .unwrap_err();
    assert_eq!(e.field, "orbit.r_max_m");
    let e = OrbitFrameParams {
        fix_gate_m: -1.0,
        ..Default::default()
    }
    .validate()
    .unwrap_err();
    assert_eq!(e.field, "orbit.fix_gate_m");
    let e = OrbitFrameParams {
        epoch_jd_utc: (0.0, 0.0),
        ..Default::default()
    }
    .validate()
    .unwrap_err();
    assert_eq!(e.field, "orbit.epoch_jd_utc.0");
}

#[test]
fn epoch_and_gmst_sanity() {
    // Default epoch = 2002-01-01 03:50:00 UTC; onboard GMST there vs the ERFA
    // formula evaluated with a different split of the date.
    let p = params();
    let g1 = gmst82_at_rad(p.epoch_jd_utc, 0);
    let g2 = gmst82_rad(2_400_000.5, 52_275.0 + 230.0 / 1440.0);
    assert!((g1 - g2).abs() < 1e-9);
    // One sidereal day later GMST is back (1.00273790935 ratio).
    let sid_day_ns = (86_400.0 / 1.002_737_909_35 * 1e9) as i64;
    let g3 = gmst82_at_rad(p.epoch_jd_utc, sid_day_ns);
    let d = (g3 - g1 + PI).rem_euclid(2.0 * PI) - PI;
    assert!(d.abs() < 1e-7, "{d}");
    let _ = propagate_rv(&Vec3::new(7e6, 0.0, 0.0), &Vec3::new(0.0, 7.5e3, 0.0), 1.0);
}

// ------------------------------------------------- reference data (CSV)

fn data_file(name: &str) -> String {
    let path = format!(
        "{}/../../validation/data/{name}",
        env!("CARGO_MANIFEST_DIR")
    );
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("reference data {path} missing: {e}"))
}

/// Rows of a CSV with a header: (header, rows of fields).
fn csv_rows(text: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    let header: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .map(|s| s.trim().to_string())
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(|s| s.trim().to_string()).collect())
        .collect();
    (header, rows)
}

fn col(header: &[String], name: &str) -> usize {
    header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("column {name} missing"))
}

#[test]
fn val_erfa_onboard_gmst82() {
    // pyerfa erfa.gmst82 (UT1 = UTC), validation/data/gmst_erfa.csv.
    let (h, rows) = csv_rows(&data_file("gmst_erfa.csv"));
    let (cw, cf, cg) = (
        col(&h, "jd_utc_whole"),
        col(&h, "jd_utc_frac"),
        col(&h, "gmst_rad"),
    );
    let mut worst: f64 = 0.0;
    for r in &rows {
        let w: f64 = r[cw].parse().unwrap();
        let f: f64 = r[cf].parse().unwrap();
        let g_ref: f64 = r[cg].parse().unwrap();
        let g = gmst82_rad(w, f);
        let d = (g - g_ref + PI).rem_euclid(2.0 * PI) - PI;
        worst = worst.max(d.abs());
        assert!((0.0..2.0 * PI).contains(&g));
    }
    println!(
        "onboard GMST82 vs ERFA: {} rows, max |Δ| = {worst:.2e} rad",
        rows.len()
    );
    assert!(rows.len() > 100);
    assert!(worst < 1e-9, "{worst}");
}

#[test]
fn val_erfa_onboard_gmst82_through_epoch_offset() {
    // The path the orbit frame uses (epoch + t_ns) against the same table,
    // for the rows on the scenario epoch day and later (within 30 days).
    let p = params();
    let (h, rows) = csv_rows(&data_file("gmst_erfa.csv"));
    let (cw, cf, cg) = (
        col(&h, "jd_utc_whole"),
        col(&h, "jd_utc_frac"),
        col(&h, "gmst_rad"),
    );
    let mut n = 0;
    let mut worst: f64 = 0.0;
    for r in &rows {
        let w: f64 = r[cw].parse().unwrap();
        let f: f64 = r[cf].parse().unwrap();
        let days = (w - p.epoch_jd_utc.0) + (f - p.epoch_jd_utc.1);
        if !(0.0..30.0).contains(&days) {
            continue;
        }
        // Row times are exact to 0.1 s: round to 0.1 ms to undo the fraction's rounding.
        let t_ns = ((days * 86_400.0 * 1e4).round() as i64) * 100_000;
        let g_ref: f64 = r[cg].parse().unwrap();
        let d = (gmst82_at_rad(p.epoch_jd_utc, t_ns) - g_ref + PI).rem_euclid(2.0 * PI) - PI;
        worst = worst.max(d.abs());
        n += 1;
    }
    println!("onboard GMST82 via epoch + t_ns vs ERFA: {n} rows, max |Δ| = {worst:.2e} rad");
    assert!(n > 0);
    assert!(worst < 1e-9, "{worst}");
}

#[test]
fn val_skyfield_onboard_sun() {
    // skyfield + JPL DE421, GCRS axes, 2 days every 30 min from the epoch.
    use nadir_fsw::sun_ephemeris::{
        jd_tt_at, sun_dir_eci, sun_dir_eci_geometric, sun_distance_au, TT_MINUS_UTC_2002_S,
    };
    let p = params();
    let (h, rows) = csv_rows(&data_file("sun_skyfield_de421.csv"));
    let ct = col(&h, "t_s");
    let cj = col(&h, "jd_tt");
    let ca = [col(&h, "x_astr"), col(&h, "y_astr"), col(&h, "z_astr")];
    let cp = [col(&h, "x_app"), col(&h, "y_app"), col(&h, "z_app")];
    let cd = col(&h, "dist_m");
    let v3 = |r: &Vec<String>, c: &[usize; 3]| {
        Vec3::new(
            r[c[0]].parse().unwrap(),
            r[c[1]].parse().unwrap(),
            r[c[2]].parse().unwrap(),
        )
    };
    let (mut w_app, mut w_geo, mut w_dist, mut w_jd): (f64, f64, f64, f64) = (0.0, 0.0, 0.0, 0.0);
    for r in &rows {
        let t_s: f64 = r[ct].parse().unwrap();
        let jd_ref: f64 = r[cj].parse().unwrap();
        let jd = jd_tt_at(p.epoch_jd_utc, (t_s * 1e9) as i64, TT_MINUS_UTC_2002_S);
        w_jd = w_jd.max((jd - jd_ref).abs() * 86_400.0);
        let app = sun_dir_eci(jd);
        let geo = sun_dir_eci_geometric(jd);
        assert!((app.norm() - 1.0).abs() < 1e-15);
        let ang = |a: &Vec3, b: &Vec3| a.cross(b).norm().atan2(a.dot(b)) / RAD_PER_DEG;
        w_app = w_app.max(ang(&app, &v3(r, &cp).normalize()));
        w_geo = w_geo.max(ang(&geo, &v3(r, &ca).normalize()));
        let d_ref: f64 = r[cd].parse().unwrap();
        w_dist =
            w_dist.max((sun_distance_au(jd) * nadir_geometry::consts::AU_M - d_ref).abs() / d_ref);
    }
    println!(
        "onboard Sun vs skyfield/DE421 ({} rows): apparent max {w_app:.5} deg, geometric vs astrometric max {w_geo:.5} deg, \
         distance max rel {w_dist:.2e}, |JD_TT − ref| max {w_jd:.2e} s",
        rows.len()
    );
    assert!(rows.len() >= 90);
    assert!(w_jd < 1e-3);
    // Measured 0.00023 deg (2002-01-01..03); the target is 0.01 deg.
    assert!(w_app < 0.0005 && w_geo < 0.0005, "{w_app} {w_geo}");
    assert!(w_dist < 1e-4);
}

// ------------------------------------------- finite differences, noise, cost

#[test]
fn val_finite_difference_orbit_rate_j2() {
    // ω of the frame from central differences of q_orbit_from_eci along a
    // fine-integrated μ + J2 trajectory vs orbit_rate_in_orbit (incl. the J2
    // yaw term): q(t+δ) q(t−δ)⁻¹ = rotvec(−ω 2δ) in orbit axes.
    let (mut r, mut v, _) = rv_from_elements(&table1());
    let delta = 0.5;
    let mut worst: f64 = 0.0;
    let mut max_wz: f64 = 0.0;
    for _ in 0..60 {
        // advance 100 s, then difference around the new point
        (r, v) = propagate_rv_steps(&r, &v, 100.0, 1000, accel_j2_eci);
        let (rp, vp) = propagate_rv_steps(&r, &v, delta, 50, accel_j2_eci);
        let (rm, vm) = propagate_rv_steps(&r, &v, -delta, 50, accel_j2_eci);
        let qp = q_orbit_from_eci(&rp, &vp).unwrap();
        let qm = q_orbit_from_eci(&rm, &vm).unwrap();
        let w_fd = -rotvec(&(qp * qm.inverse())) / (2.0 * delta);
        let w = orbit_rate_in_orbit(&r, &v, true).unwrap();
        worst = worst.max((w_fd - w).norm());
        max_wz = max_wz.max(w.z.abs());
    }
    println!("orbit rate vs finite differences of the frame (J2): max |Δω| = {worst:.2e} rad/s (max |ω_z| {max_wz:.2e})");
    assert!(worst < 1e-11, "{worst}");
    assert!(max_wz > 1e-7);
}

/// Deterministic Gaussian-ish noise (sum of 12 uniforms from an LCG) for tests.
struct Lcg(u64);
impl Lcg {
    fn uniform(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        (0..12).map(|_| self.uniform()).sum::<f64>() - 6.0
    }
}

#[test]
fn sps_noise_sensitivity_and_blending() {
    // 1 Hz fixes with σ_r = 10 m, σ_v = 0.1 m/s per axis (ECEF); frame error
    // vs the noise-free reference, per cycle, for the raw fixes and a blend.
    let p = params();
    let (r0, v0, _) = rv_from_elements(&table1());
    let mut out = Vec::new();
    for &k in &[1.0, 0.2] {
        let mut of = OrbitFrame::new(OrbitFrameParams {
            fix_blend_gain: k,
            ..p
        })
        .unwrap();
        let mut rng = Lcg(42);
        let (mut rf, mut vf) = (r0, v0);
        let (mut rc, mut vc) = (r0, v0);
        let mut next_fix = 0_i64;
        let (mut sum2, mut n, mut mx) = (0.0, 0, 0.0_f64);
        let mut sum2_w0e = 0.0;
        for c in 0..(300 * 30_i64) {
            let t = c * 32_768_000;
            while next_fix <= t {
                let mut fx = fix_from_eci(&p, next_fix, &rf, &vf);
                for i in 0..3 {
                    fx.r_ecef_m[i] += 10.0 * rng.normal();
                    fx.v_ecef_m_s[i] += 0.1 * rng.normal();
                }
                of.ingest_fix(&fx);
                (rf, vf) = propagate_rv_steps(&rf, &vf, 1.0, 50, accel_j2_eci);
                next_fix += 1_000_000_000;
            }
            let st = of.evaluate(t, 0.0);
            if t > 60_000_000_000 {
                let e = angle_between(&st.q_orbit_from_eci, &q_orbit_from_eci(&rc, &vc).unwrap());
                sum2 += e * e;
                mx = mx.max(e);
                n += 1;
                let w_ref = orbit_rate_in_orbit(&rc, &vc, true).unwrap();
                sum2_w0e += (st.omega_orbit_wrt_eci_in_orbit_rad_s.y - w_ref.y).powi(2);
            }
            (rc, vc) = propagate_rv_steps(&rc, &vc, 0.032768, 2, accel_j2_eci);
        }
        let rms = (sum2 / n as f64).sqrt();
        let rms_w = (sum2_w0e / n as f64).sqrt();
        println!(
            "SPS noise 10 m / 0.1 m/s, blend gain {k}: frame error RMS {rms:.2e} rad ({:.2e} deg), max {mx:.2e} rad; ω_y error RMS {rms_w:.2e} rad/s",
            rms / RAD_PER_DEG
        );
        out.push(rms);
    }
    // Raw fixes: dominated by the cross-track velocity noise, ≈ σ_v/v ≈ 1.3e-5 rad.
    assert!(out[0] > 5e-6 && out[0] < 3e-5);
    // Blending reduces it.
    assert!(out[1] < 0.6 * out[0]);
}

#[test]
fn cost_per_cycle() {
    // Rough timing (optimised test profile): evaluate() at the fix time + 0.5 s
    // and the gyro processing, per call.
    let p = params();
    let (r0, v0, _) = rv_from_elements(&table1());
    let mut of = OrbitFrame::new(p).unwrap();
    of.ingest_fix(&fix_from_eci(&p, 0, &r0, &v0));
    let n = 200_000;
    let t0 = std::time::Instant::now();
    let mut acc = 0.0;
    for k in 0..n {
        let st = of.evaluate(500_000_000 + (k % 1000) as i64, 0.0);
        acc += st.q_orbit_from_eci.w;
    }
    let dt_eval = t0.elapsed().as_secs_f64() / n as f64;
    let g = GyroProcessor::new(forward_setup().3).unwrap();
    let t1 = std::time::Instant::now();
    for k in 0..n {
        let pkt = GyroPacket {
            t_ns: k as i64,
            delta_counts: [k % 50, 31, -(k % 7)],
            saturated: [false; 3],
        };
        acc += g.process(std::hint::black_box(&pkt)).delta_theta_body_rad.x;
    }
    let dt_gyro = t1.elapsed().as_secs_f64() / n as f64;
    println!(
        "cost: OrbitFrame::evaluate {:.0} ns/call, GyroProcessor::process {:.1} ns/call ({acc:.1})",
        dt_eval * 1e9,
        dt_gyro * 1e9
    );
    // Budget: a 32.768 ms cycle; anything under 50 µs is negligible.
    assert!(dt_eval < 50e-6 && dt_gyro < 5e-6);
}

#[test]
fn fsw_depends_on_no_truth_or_rand() {
    let toml =
        std::fs::read_to_string(format!("{}/Cargo.toml", env!("CARGO_MANIFEST_DIR"))).unwrap();
    for bad in ["nadir-truth", "rand"] {
        assert!(
            !toml.lines().any(|l| l.trim_start().starts_with(bad)),
            "nadir-fsw must not depend on {bad}"
        );
    }
}

#[test]
fn extreme_time_tags_do_not_panic() {
    let p = params();
    let (r0, v0, _) = rv_from_elements(&table1());
    let mut of = OrbitFrame::new(p).unwrap();
    of.ingest_fix(&fix_from_eci(&p, i64::MIN + 1, &r0, &v0));
    for &t in &[i64::MAX, i64::MIN, 0] {
        let st = of.evaluate(t, 0.0);
        assert!(st.q_orbit_from_eci.coords.iter().all(|x| x.is_finite()));
    }
    let _ = of.ingest_fix(&fix_from_eci(&p, i64::MAX, &r0, &v0));
    let st = of.evaluate(i64::MIN, 1.0);
    assert!(st.q_orbit_from_eci.coords.iter().all(|x| x.is_finite()));
    let g = GyroProcessor::new(GyroProcessingParams::default()).unwrap();
    let pkt = GyroPacket {
        t_ns: 0,
        delta_counts: [i32::MAX, i32::MIN, 0],
        saturated: [true; 3],
    };
    assert!(g
        .process(&pkt)
        .delta_theta_body_rad
        .iter()
        .all(|x| x.is_finite()));
}

#[test]
fn sps_denied_one_orbit() {
    // One orbit of SPS denial at 32.768 ms cycles with ω0E = 0. Without the J2 yaw term the
    // frame rotates exactly at ω0 (closed form) and departs from the true (μ + J2) orbit frame
    // by the eccentricity pitch excursion (≈ 2e rad) plus the J2 yaw and nodal effects; with
    // the yaw term (the default) the yaw/roll departure is much smaller.
    let run = |yaw_term: bool| {
        let p = OrbitFrameParams {
            j2_yaw_term: yaw_term,
            ..params()
        };
        let (r0, v0, _) = rv_from_elements(&table1());
        let mut of = OrbitFrame::new(p).unwrap();
        of.ingest_fix(&fix_from_eci(&p, 0, &r0, &v0));
        let t_to = (p.sps_timeout_s * 1e9) as i64;
        let q_to = of.evaluate(t_to, 0.0).q_orbit_from_eci;
        let (mut r, mut v) = propagate_rv_steps(&r0, &v0, p.sps_timeout_s, 100, accel_j2_eci);
        let cycle = 32_768_000_i64;
        let n_cycles = (6080.929e9 / cycle as f64) as i64;
        let (mut worst_cf, mut max_pitch, mut max_rollyaw) = (0.0_f64, 0.0_f64, 0.0_f64);
        for k in 1..=n_cycles {
            let t = t_to + k * cycle;
            let st = of.evaluate(t, 0.0);
            (r, v) = propagate_rv_steps(&r, &v, cycle as f64 * 1e-9, 1, accel_j2_eci);
            if k % 100 == 0 {
                let ang = p.omega0_rad_s * (t - t_to) as f64 * 1e-9;
                let q_cf = nadir_geometry::quat_from_rotvec(&Vec3::new(0.0, ang, 0.0)) * q_to;
                worst_cf = worst_cf.max(angle_between(&st.q_orbit_from_eci, &q_cf));
                // error rotation in orbit axes: q_true * q_est⁻¹
                let e =
                    rotvec(&(q_orbit_from_eci(&r, &v).unwrap() * st.q_orbit_from_eci.inverse()));
                max_pitch = max_pitch.max(e.y.abs());
                max_rollyaw = max_rollyaw.max(e.x.hypot(e.z));
            }
        }
        (worst_cf, max_pitch, max_rollyaw)
    };
    let (worst_cf, max_pitch, ry_off) = run(false);
    let (_, max_pitch_on, ry_on) = run(true);
    println!(
        "SPS denied one orbit, ω0E = 0: no yaw term vs closed form {worst_cf:.2e} rad; vs true frame pitch {:.3} deg, roll/yaw {:.4} deg without / {:.4} deg with the J2 yaw term",
        max_pitch / RAD_PER_DEG,
        ry_off / RAD_PER_DEG,
        ry_on / RAD_PER_DEG
    );
    assert!(worst_cf < 1e-11);
    // Pitch excursion ≈ 2e = 0.25 deg (docs/model.md#orbit-facts) peak-to-mean; the
    // error starts at 0 so its max is up to ~2× that.
    assert!(
        max_pitch > 0.1 * RAD_PER_DEG && max_pitch < 0.6 * RAD_PER_DEG,
        "{max_pitch}"
    );
    assert!((max_pitch_on - max_pitch).abs() < 0.01 * RAD_PER_DEG);
    assert!(
        ry_on < 0.5 * ry_off,
        "yaw term should cut the plane error: {ry_on} vs {ry_off}"
    );
}
