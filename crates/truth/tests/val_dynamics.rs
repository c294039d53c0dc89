//! Physics tests of the attitude dynamics and the world against closed forms
//! and conservation laws. Each test prints the error it measured.

use nadir_geometry::consts::MU_EARTH_M3_S2;
use nadir_interfaces::WheelCommand;
use nadir_truth::dynamics::{
    AttitudeState, DynamicsError, Gyrostat, Inertia, OrbitContext, SpacecraftConfig, WheelConfig,
    WheelLayout,
};
use nadir_truth::orbit::{Elements, ForceModel, OrbitError};
use nadir_truth::world::{World, WorldConfig, WorldError};
use nadir_truth::{Quat, Vec3};

const GYRO_S: f64 = 0.032768;
const ORBIT_S: f64 = 6080.929;

fn tumbling_state() -> AttitudeState {
    AttitudeState {
        q_body_from_eci: Quat::from_scaled_axis(Vec3::new(0.3, -0.2, 0.1)),
        omega_body_wrt_eci_rad_s: Vec3::new(0.01, -0.02, 0.015),
        wheel_h_nms: [0.0; 4],
    }
}

fn sc(gg: bool) -> SpacecraftConfig {
    SpacecraftConfig {
        gravity_gradient: gg,
        ..SpacecraftConfig::table1()
    }
}

#[test]
fn val_closed_form_torque_free_conserves_momentum_and_energy() {
    // Idle wheels with stored momentum (a gyrostat) and without.
    for h0 in [[0.0, 0.0, 0.0, 0.0], [1.0, -2.0, 0.5, 0.0]] {
        let g = Gyrostat::new(&sc(false)).unwrap();
        let mut st = tumbling_state();
        st.wheel_h_nms = h0;
        let h_start = g.momentum_eci(&st);
        let e_start = g.kinetic_energy(&st);
        let n = (ORBIT_S / GYRO_S) as usize;
        let (mut dh, mut de) = (0.0f64, 0.0f64);
        for _ in 0..n {
            g.step(&mut st, GYRO_S, &[0.0; 4], None);
            dh = dh.max((g.momentum_eci(&st) - h_start).norm() / h_start.norm());
            de = de.max((g.kinetic_energy(&st) - e_start).abs() / e_start);
        }
        println!("torque-free (wheel h {:?}) over one orbit, {n} steps: max relative |ΔH_inertial| = {dh:.2e}, |ΔE| = {de:.2e}", &h0[..3]);
        assert!(dh < 1e-11 && de < 1e-11, "dh {dh} de {de}");
    }
}

#[test]
fn val_closed_form_wheel_momentum_exchange_conserves_total() {
    for layout in [
        WheelLayout::ThreeOrthogonal,
        WheelLayout::Pyramid4 {
            elevation_rad: 0.6155,
        },
    ] {
        let cfg = SpacecraftConfig {
            wheels: WheelConfig {
                layout,
                ..WheelConfig::table1()
            },
            ..sc(false)
        };
        let g = Gyrostat::new(&cfg).unwrap();
        let mut st = tumbling_state();
        let h_start = g.momentum_eci(&st);
        let n = (ORBIT_S / GYRO_S) as usize;
        let mut dh = 0.0f64;
        let mut max_wheel = 0.0f64;
        for k in 0..n {
            let t = k as f64 * GYRO_S;
            let cmd = [
                0.03 * (t / 300.0).sin(),
                -0.02 * (t / 170.0).cos(),
                0.04 * (t / 500.0).sin(),
                0.01 * (t / 90.0).sin(),
            ];
            g.step(&mut st, GYRO_S, &cmd, None);
            dh = dh.max((g.momentum_eci(&st) - h_start).norm() / h_start.norm());
            max_wheel = max_wheel.max(st.wheel_h_nms.iter().fold(0.0, |a: f64, h| a.max(h.abs())));
        }
        println!("wheel exchange ({layout:?}), one orbit: max relative |ΔH_total,inertial| = {dh:.2e} (wheels reached {max_wheel:.2} N m s)");
        assert!(dh < 1e-11, "dh {dh}");
        assert!(max_wheel > 1.0);
    }
}

#[test]
fn val_closed_form_gravity_gradient_small_pitch() {
    // Body pitched by θ about the orbit y axis, nadir = +z_orbit:
    // n̂_b = (−sin θ, 0, cos θ), τ = 3μ/r³ n̂ × I n̂ = (0, −(3/2)(μ/r³)(I_xx − I_zz) sin 2θ, 0).
    let inertia = Inertia::table1();
    let i = inertia.matrix();
    let r = 7.2e6;
    let k = 3.0 * MU_EARTH_M3_S2 / (r * r * r);
    let mut max_rel = 0.0f64;
    for th in [1e-4, 1e-3, 0.01, 0.1] {
        let q_bo = nadir_geometry::q_body_from_orbit_from_angles(&Vec3::new(0.0, th, 0.0));
        let n_b = q_bo * Vec3::z();
        let tau = nadir_truth::dynamics::gravity_gradient_torque(&i, &n_b, k);
        let expect =
            -1.5 * (MU_EARTH_M3_S2 / (r * r * r)) * (inertia.xx - inertia.zz) * (2.0 * th).sin();
        max_rel = max_rel.max((tau.y - expect).abs() / expect.abs());
        assert!(tau.x.abs() < 1e-15 && tau.z.abs() < 1e-15);
        // Linearised: τ_y ≈ 3 ω0² (I_zz − I_xx) θ for a small pitch.
        if th <= 1e-3 {
            let w0sq = MU_EARTH_M3_S2 / (r * r * r);
            assert!(
                (tau.y - 3.0 * w0sq * (inertia.zz - inertia.xx) * th).abs() < 1e-5 * tau.y.abs()
            );
        }
    }
    println!("gravity-gradient torque vs closed form −(3/2)(μ/r³)(I_xx − I_zz) sin 2θ: max relative error {max_rel:.2e}");
    assert!(max_rel < 1e-12);
}

#[test]
fn val_closed_form_pitch_libration_period() {
    // GG-stable pitch (I_xx > I_zz) on a circular two-body orbit: small pitch
    // librations at Ω = ω0 √(3 (I_xx − I_zz)/I_yy), nadir axes (x roll, y pitch, z yaw).
    let inertia = Inertia {
        xx: 1920.0,
        yy: 1025.0,
        zz: 1419.0,
        xy: 0.0,
        xz: 0.0,
        yz: 0.0,
    };
    let mut cfg = WorldConfig::table1();
    cfg.force_model = ForceModel::TwoBody;
    cfg.elements = Elements {
        e: 0.0,
        ..Elements::table1()
    };
    cfg.spacecraft = SpacecraftConfig {
        inertia,
        ..SpacecraftConfig::table1()
    };
    cfg.initial_attitude_rad = Vec3::new(0.0, 0.01, 0.0);
    let mut w = World::new(&cfg).unwrap();
    let w0 = (MU_EARTH_M3_S2 / cfg.elements.a_m.powi(3)).sqrt();
    let omega = w0 * (3.0 * (inertia.xx - inertia.zz) / inertia.yy).sqrt();
    let period = std::f64::consts::TAU / omega;
    // Find upward zero crossings of the pitch angle by linear interpolation.
    let mut crossings = Vec::new();
    let mut prev = (0.0, w.snapshot().attitude_angles_rad().y);
    let cmd = WheelCommand::default();
    let mut k = 0i64;
    let mut max_roll_yaw = 0.0f64;
    while crossings.len() < 4 {
        k += 1;
        w.advance_to(k * 32_768_000, &cmd);
        let s = w.snapshot();
        let a = s.attitude_angles_rad();
        max_roll_yaw = max_roll_yaw.max(a.x.abs()).max(a.z.abs());
        let t = k as f64 * GYRO_S;
        if prev.1 < 0.0 && a.y >= 0.0 {
            crossings.push(prev.0 + (t - prev.0) * (-prev.1) / (a.y - prev.1));
        }
        prev = (t, a.y);
        assert!(t < 10.0 * period, "no libration found");
    }
    let measured = (crossings[3] - crossings[0]) / 3.0;
    let rel = (measured - period) / period;
    println!("pitch libration: period {measured:.3} s vs closed form {period:.3} s (rel {rel:.2e}); roll/yaw stayed below {max_roll_yaw:.1e} rad");
    // Finite amplitude (0.01 rad) lengthens the period by ~(2θ0)²/16 = 2.5e-5.
    assert!(rel.abs() < 2e-4, "rel {rel}");
    assert!(max_roll_yaw < 1e-9);
}

#[test]
fn val_closed_form_torque_and_momentum_saturation() {
    let g = Gyrostat::new(&sc(false)).unwrap();
    let mut st = tumbling_state();
    st.wheel_h_nms = [4.99, -4.99, 0.0, 0.0];
    let h_start = g.momentum_eci(&st);
    // Torque saturation: 1 N m → 0.05 N m; NaN → 0.
    let cmd = [1.0, -1.0, f64::NAN, 0.0];
    g.step(&mut st, 0.1, &cmd, None);
    assert!((st.wheel_h_nms[0] - 4.995).abs() < 1e-12 && (st.wheel_h_nms[1] + 4.995).abs() < 1e-12);
    assert_eq!(st.wheel_h_nms[2], 0.0);
    // Momentum saturation: the wheel stops exactly at ±5 within the step that crosses it.
    g.step(&mut st, 0.2, &cmd, None);
    assert_eq!(st.wheel_h_nms[0], 5.0);
    assert_eq!(st.wheel_h_nms[1], -5.0);
    let mut max_h = 0.0f64;
    let mut dh = 0.0f64;
    for _ in 0..1000 {
        g.step(&mut st, GYRO_S, &cmd, None);
        max_h = max_h
            .max(st.wheel_h_nms[0].abs())
            .max(st.wheel_h_nms[1].abs());
        dh = dh.max((g.momentum_eci(&st) - h_start).norm() / h_start.norm());
    }
    // Pushing back from the limit works.
    g.step(&mut st, 1.0, &[-0.05, 0.05, 0.0, 0.0], None);
    println!("saturation: max |h_w| = {max_h} N m s (limit 5), total momentum conserved to {dh:.1e} through the cut");
    assert_eq!(max_h, 5.0);
    assert!((st.wheel_h_nms[0] - 4.95).abs() < 1e-12 && (st.wheel_h_nms[1] + 4.95).abs() < 1e-12);
    assert!(dh < 1e-12);
}

#[test]
fn val_closed_form_world_initial_frames_and_south_pole() {
    let cfg = WorldConfig::table1();
    let mut w = World::new(&cfg).unwrap();
    let s = w.snapshot();
    // Nadir attitude at rest in the orbit frame at t = 0.
    assert!(s.attitude_angles_rad().norm() < 1e-14);
    assert!(s.omega_body_wrt_orbit_rad_s().norm() < 1e-18);
    // Initial attitude and rate are honoured.
    let mut cfg2 = cfg;
    cfg2.initial_attitude_rad = Vec3::new(0.01, -0.02, 0.03);
    cfg2.initial_rate_body_wrt_orbit_rad_s = Vec3::new(1e-4, 2e-4, -3e-4);
    let s2 = World::new(&cfg2).unwrap().snapshot();
    assert!((s2.attitude_angles_rad() - cfg2.initial_attitude_rad).norm() < 1e-14);
    assert!(
        (s2.omega_body_wrt_orbit_rad_s() - cfg2.initial_rate_body_wrt_orbit_rad_s).norm() < 1e-16
    );
    // docs/model.md#table-1: first south-pole passage ~1522 s; min latitude ≈ −(180° − i) geodetic-ish.
    let cmd = WheelCommand::default();
    let (mut lat_min, mut t_min) = (0.0f64, 0.0);
    for k in 1..=3000i64 {
        w.advance_to(k * 1_000_000_000, &cmd);
        w.update_environment();
        let (lat, _) = w.geodetic_lat_lon_rad();
        if lat < lat_min {
            lat_min = lat;
            t_min = k as f64;
        }
    }
    println!(
        "first southernmost point at {t_min} s, geodetic latitude {:.3}°",
        lat_min.to_degrees()
    );
    assert!((t_min - 1522.0).abs() < 40.0);
    assert!((lat_min.to_degrees() + 81.3).abs() < 0.3);
}

#[test]
fn world_errors_name_the_parameter() {
    let base = WorldConfig::table1();
    let mut c = base;
    c.elements.a_m = 6.0e6;
    let e = World::new(&c).unwrap_err();
    assert!(
        matches!(
            e,
            WorldError::Orbit(OrbitError::OutOfRange { field: "a_m", .. })
        ),
        "{e}"
    );
    println!("{e}");
    let mut c = base;
    c.elements.e = 1.0;
    assert!(matches!(
        World::new(&c).unwrap_err(),
        WorldError::Orbit(OrbitError::OutOfRange { field: "e", .. })
    ));
    let mut c = base;
    c.elements.raan_rad = f64::NAN;
    assert!(matches!(
        World::new(&c).unwrap_err(),
        WorldError::Orbit(OrbitError::OutOfRange {
            field: "raan_rad",
            ..
        })
    ));
    let mut c = base;
    c.spacecraft.inertia.xx = 0.0;
    let e = World::new(&c).unwrap_err();
    assert!(
        matches!(
            e,
            WorldError::Spacecraft(DynamicsError::OutOfRange {
                field: "inertia.xx",
                ..
            })
        ),
        "{e}"
    );
    println!("{e}");
    let mut c = base;
    c.spacecraft.inertia = Inertia {
        xx: 100.0,
        yy: 100.0,
        zz: 500.0,
        xy: 0.0,
        xz: 0.0,
        yz: 0.0,
    };
    let e = World::new(&c).unwrap_err();
    assert!(
        matches!(e, WorldError::Spacecraft(DynamicsError::OutOfRange { .. })),
        "{e}"
    );
    println!("{e}");
    let mut c = base;
    c.spacecraft.inertia.yz = f64::NAN;
    assert!(matches!(
        World::new(&c).unwrap_err(),
        WorldError::Spacecraft(DynamicsError::OutOfRange {
            field: "inertia.yz",
            ..
        })
    ));
    let mut c = base;
    c.initial_wheel_h_nms = [6.0, 0.0, 0.0, 0.0];
    assert!(matches!(
        World::new(&c).unwrap_err(),
        WorldError::OutOfRange {
            field: "initial_wheel_h_nms",
            ..
        }
    ));
    let mut c = base;
    c.initial_rate_body_wrt_orbit_rad_s = Vec3::new(0.0, f64::NAN, 0.0);
    assert!(matches!(
        World::new(&c).unwrap_err(),
        WorldError::OutOfRange {
            field: "initial_rate_body_wrt_orbit_rad_s",
            ..
        }
    ));
}

#[test]
fn val_second_formulation_gg_step_vs_fine_steps() {
    // The mid-step gravity-gradient evaluation: one 32.768 ms step vs 64 fine
    // sub-steps (where the hold error is 64³ times smaller) over 10 minutes.
    let mut cfg = WorldConfig::table1();
    cfg.initial_attitude_rad = Vec3::new(0.02, 0.05, -0.03);
    cfg.initial_rate_body_wrt_orbit_rad_s = Vec3::new(1e-3, -2e-3, 5e-4);
    let mut coarse = World::new(&cfg).unwrap();
    let mut fine = World::new(&cfg).unwrap();
    let cmd = WheelCommand {
        torque_nm: [0.01, -0.005, 0.002, 0.0],
    };
    for k in 1..=(600.0 / GYRO_S) as i64 {
        coarse.advance_to(k * 32_768_000, &cmd);
        for j in 1..=64 {
            fine.advance_to((k - 1) * 32_768_000 + j * 512_000, &cmd);
        }
    }
    let (a, b) = (coarse.snapshot(), fine.snapshot());
    let dq = nadir_geometry::rotvec(&(a.q_body_from_eci * b.q_body_from_eci.inverse())).norm();
    let dw = (a.omega_body_wrt_eci_rad_s - b.omega_body_wrt_eci_rad_s).norm();
    println!(
        "32.768 ms steps vs 0.512 ms steps over 600 s: attitude {dq:.2e} rad, rate {dw:.2e} rad/s"
    );
    assert!(dq < 1e-9 && dw < 1e-11);
    let _ = OrbitContext::from_positions(&a.r_eci_m, &b.r_eci_m);
}

/// `Gyrostat::step` returns `∫ω dt` over the step (the cubic-Hermite
/// integral of the RK4 rates). On a fast torque-free tumble (|ω| ≈ 0.54
/// rad/s, wheels holding momentum) it converges to a fine-step reference
/// (256 sub-steps) with a local error O(h⁵): over a fixed interval, two
/// half steps leave 2·(1/2)⁵ = 1/16 of the one-step error; and the quaternion reconstruction
/// the gyro model used before, `rotvec(q0 q1⁻¹)`, equals it plus the Magnus
/// coning term `(h²/12) ω0 × ω1` of the step (to rounding).
#[test]
fn val_rate_integral_order_and_quaternion_equivalence() {
    let g = Gyrostat::new(&sc(false)).unwrap();
    let st0 = AttitudeState {
        q_body_from_eci: Quat::from_scaled_axis(Vec3::new(0.3, -0.2, 0.1)),
        omega_body_wrt_eci_rad_s: Vec3::new(0.3, 0.2, -0.4),
        wheel_h_nms: [1.0, -2.0, 0.5, 0.0],
    };
    let h = 4.0 * GYRO_S;
    let integral = |n: usize| {
        let mut st = st0;
        let mut s = Vec3::zeros();
        for _ in 0..n {
            s += g.step(&mut st, h / n as f64, &[0.0; 4], None);
        }
        (s, st)
    };
    let (reference, _) = integral(256);
    let (i1, st1) = integral(1);
    let (i2, _) = integral(2);
    let (e1, e2) = ((i1 - reference).norm(), (i2 - reference).norm());
    let ratio = e1 / e2;
    println!("∫ω error: one step {e1:.3e}, two {e2:.3e} rad, ratio {ratio:.1} (local h⁵: 16)");
    assert!(e1 < 1e-9 && e1 > 0.0, "{e1:e}");
    assert!((13.0..20.0).contains(&ratio), "{ratio}");
    // Quaternion reconstruction = ∫ω + (h²/12) ω0 × ω1 (Magnus, one step).
    let rv = nadir_geometry::rotvec(&(st0.q_body_from_eci * st1.q_body_from_eci.inverse()));
    let coning = st0
        .omega_body_wrt_eci_rad_s
        .cross(&st1.omega_body_wrt_eci_rad_s)
        * (h * h / 12.0);
    let d = (rv - i1 - coning).norm();
    println!(
        "rotvec − ∫ω − coning: {d:.3e} rad (|coning| {:.3e}, |∫ω| {:.3e})",
        coning.norm(),
        i1.norm()
    );
    assert!(coning.norm() > 1e-6);
    assert!(d < 1e-15, "{d:e}");
}

/// The runner's gyro path (`World::take_rate_integral` →
/// `Gyro::sample_rate_integral`) against the quaternion path
/// (`Gyro::sample`) on the Table 1 world with a tumbling start (0.05 rad/s
/// per axis w.r.t. the orbit frame), two gyros on the same seed over 4 000
/// cycles (131 s): per interval the true increments differ by the coning
/// terms only (< 1e-9 rad, a thousandth of a count), so the summed counts
/// agree to one count per axis (the quantiser's bound).
#[test]
fn val_world_rate_integral_gyro_matches_quaternion_gyro() {
    use nadir_truth::rng::RngStreams;
    use nadir_truth::sensors::gyro::{Gyro, GyroConfig};
    let cfg = WorldConfig {
        initial_rate_body_wrt_orbit_rad_s: Vec3::new(0.05, -0.05, 0.05),
        ..WorldConfig::table1()
    };
    let mut w = World::new(&cfg).unwrap();
    let streams = RngStreams::new(7);
    let mut ga = Gyro::new(GyroConfig::paper_default(), &streams).unwrap();
    let mut gb = Gyro::new(GyroConfig::paper_default(), &streams).unwrap();
    ga.reset(w.snapshot_ref());
    gb.reset(w.snapshot_ref());
    let _ = w.take_rate_integral();
    let cmd = WheelCommand::default();
    let (mut sa, mut sb) = ([0i64; 3], [0i64; 3]);
    let mut max_d = 0.0f64;
    let mut q_prev = w.snapshot_ref().q_body_from_eci;
    for k in 1..=4000i64 {
        w.advance_to(k * 32_768_000, &cmd);
        let di = w.take_rate_integral();
        let s = w.snapshot_ref();
        let rv = nadir_geometry::rotvec(&(q_prev * s.q_body_from_eci.inverse()));
        max_d = max_d.max((rv - di).norm());
        q_prev = s.q_body_from_eci;
        let pa = ga.sample_rate_integral(s, &di);
        let pb = gb.sample(s);
        for i in 0..3 {
            sa[i] += pa.delta_counts[i] as i64;
            sb[i] += pb.delta_counts[i] as i64;
        }
    }
    println!("max |rotvec − ∫ω| per interval {max_d:.3e} rad; counts {sa:?} vs {sb:?}");
    assert!(max_d < 1e-9 && max_d > 0.0, "{max_d:e}");
    for i in 0..3 {
        assert!(sa[i].abs() > 10_000, "the body turns: {sa:?}");
        assert!((sa[i] - sb[i]).abs() <= 1, "{sa:?} vs {sb:?}");
    }
}
