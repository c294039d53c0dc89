//! Validation of the environmental disturbance torques
//! ([`nadir_truth::disturbances`]): the exponential atmosphere against an
//! independent implementation of Vallado's table (pyatmos 1.2.7,
//! `validation/data/exp_atmosphere_pyatmos.csv`, see validation/PROVENANCE.md),
//! and the world's momentum balance with the torques on. Each test prints the
//! error it measured.

use nadir_interfaces::WheelCommand;
use nadir_truth::disturbances::{exponential_density_kg_m3, Plate};
use nadir_truth::dynamics::{DisturbanceEnv, Disturbances, Gyrostat, OrbitContext};
use nadir_truth::world::{World, WorldConfig};
use nadir_truth::Vec3;

const DATA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../validation/data/");
const GYRO_NS: i64 = 32_768_000;
const ORBIT_S: f64 = 6080.929;

#[test]
fn val_pyatmos_exponential_density() {
    let path = format!("{DATA}exp_atmosphere_pyatmos.csv");
    let mut rdr = csv::Reader::from_path(&path)
        .unwrap_or_else(|e| panic!("reference file {path} missing or unreadable: {e}"));
    let mut worst = 0.0f64;
    let mut n = 0;
    for rec in rdr.records() {
        let rec = rec.unwrap();
        let h: f64 = rec[0].parse().unwrap();
        let want: f64 = rec[1].parse().unwrap();
        if h >= 1.0e6 {
            // pyatmos extends the 900 km band above 1000 km (its last base altitude is set
            // to +∞); Vallado's table, and nadir, use the 1000 km row there.
            continue;
        }
        let got = exponential_density_kg_m3(h);
        let rel = (got / want - 1.0).abs();
        assert!(rel < 1e-13, "h = {h} m: {got} vs pyatmos {want}");
        worst = worst.max(rel);
        n += 1;
    }
    assert!(n > 400, "only {n} rows");
    println!(
        "exponential atmosphere vs pyatmos: {n} altitudes, max relative difference {worst:.2e}"
    );
}

/// An asymmetric surface model (the layout of `scenarios/disturbances.toml`,
/// with a larger centre-of-mass offset so that every torque is visible).
fn plates() -> Vec<Plate> {
    let p = |area: f64, n: [f64; 3], c: [f64; 3], rs: f64, rd: f64| Plate {
        area_m2: area,
        normal_body: n,
        centre_body_m: c,
        specular: rs,
        diffuse: rd,
    };
    vec![
        p(3.2, [1.0, 0.0, 0.0], [0.7, -0.1, -0.2], 0.2, 0.3),
        p(3.2, [-1.0, 0.0, 0.0], [-0.9, -0.1, -0.2], 0.2, 0.3),
        p(3.2, [0.0, 1.0, 0.0], [-0.1, 0.7, -0.2], 0.2, 0.3),
        p(3.2, [0.0, -1.0, 0.0], [-0.1, -0.9, -0.2], 0.2, 0.3),
        p(2.56, [0.0, 0.0, 1.0], [-0.1, -0.1, 0.8], 0.2, 0.3),
        p(2.56, [0.0, 0.0, -1.0], [-0.1, -0.1, -1.2], 0.2, 0.3),
        p(6.0, [0.0, 0.0, -1.0], [0.0, 2.5, -1.1], 0.05, 0.05),
        p(5.0, [0.0, 0.0, 1.0], [0.0, -2.5, -1.1], 0.1, 0.1),
        // A plate tilted in the x–z plane, so the ram flow and the Sun see it obliquely.
        p(1.0, [0.6, 0.0, -0.8], [0.5, 0.0, -1.0], 0.3, 0.2),
    ]
}

fn disturbed_config(aero: bool, srp: bool, dipole: bool) -> WorldConfig {
    let mut cfg = WorldConfig::table1();
    let mut d = Disturbances {
        aerodynamic: aero,
        solar_pressure: srp,
        residual_dipole_body_am2: if dipole { [0.3, -0.2, 1.0] } else { [0.0; 3] },
        ..Disturbances::default()
    };
    let ps = plates();
    d.plates[..ps.len()].copy_from_slice(&ps);
    d.n_plates = ps.len();
    cfg.spacecraft.disturbances = d;
    // A slowly tumbling body, so the torques sweep through all directions.
    cfg.initial_rate_body_wrt_orbit_rad_s = Vec3::new(2e-3, -1e-3, 1.5e-3);
    cfg
}

/// With the disturbance torques on (drag, solar pressure through the
/// eclipses, residual dipole; gravity gradient off) and the wheels idle, the change of the total
/// angular momentum in ECI over one orbit equals the integral of the external
/// torque rotated to ECI (trapezoid over the 32.768 ms steps of the torque
/// that `World::external_torque_body_nm` reports): a second formulation of
/// what the attitude step integrates.
#[test]
fn val_second_formulation_momentum_balance_with_disturbances() {
    // Without the gravity gradient (it would dominate ∫|τ| dt and hide the others).
    let mut cfg = disturbed_config(true, true, true);
    cfg.spacecraft.gravity_gradient = false;
    let mut w = World::new(&cfg).unwrap();
    let cmd = WheelCommand::default();
    let h_eci = |w: &World| w.dynamics().momentum_eci(w.attitude());
    let tau_eci = |w: &mut World| {
        let t = w.external_torque_body_nm();
        w.attitude().q_body_from_eci.inverse() * t
    };
    let h_start = h_eci(&w);
    let mut tau0 = tau_eci(&mut w);
    let (mut integral, mut path) = (Vec3::zeros(), 0.0);
    let n = (ORBIT_S * 1e9 / GYRO_NS as f64) as i64;
    for k in 1..=n {
        w.advance_to(k * GYRO_NS, &cmd);
        let tau1 = tau_eci(&mut w);
        integral += (tau0 + tau1) * (0.5 * GYRO_NS as f64 * 1e-9);
        path += 0.5 * (tau0.norm() + tau1.norm()) * GYRO_NS as f64 * 1e-9;
        tau0 = tau1;
    }
    let dh = h_eci(&w) - h_start;
    let err = (dh - integral).norm();
    println!(
        "momentum balance over one orbit: |ΔH| = {:.3e} N m s, |ΔH − ∫τ dt| = {err:.2e} ({:.1e} of ∫|τ| dt = {path:.3e})",
        dh.norm(),
        err / path
    );
    assert!(dh.norm() > 1e-3, "the torques should change H: {dh}");
    assert!(err < 1e-8 * path, "{dh} vs {integral}");
}

/// Each surface torque on its own is non-zero and of the size its closed form
/// gives at this orbit (826 km, ρ ≈ 1e-14 kg/m³; P ≈ 4.7 µPa in January), and
/// the solar-pressure torque vanishes in the umbra. Evaluated along one orbit
/// of the world with everything on, by gyrostats with one torque each.
#[test]
fn val_closed_form_surface_torque_magnitudes() {
    let cmd = WheelCommand::default();
    let cfg = disturbed_config(true, true, true);
    let mut w = World::new(&cfg).unwrap();
    let only = |aero: bool, srp: bool| {
        let mut sc = cfg.spacecraft;
        sc.gravity_gradient = false;
        sc.disturbances.aerodynamic = aero;
        sc.disturbances.solar_pressure = srp;
        sc.disturbances.residual_dipole_body_am2 = [0.0; 3];
        Gyrostat::new(&sc).unwrap()
    };
    let (ga, gs) = (only(true, false), only(false, true));
    let (mut max_a, mut max_s, mut n_umbra) = (0.0f64, 0.0f64, 0);
    for k in 1..=608 {
        w.advance_to(k * 10_000_000_000, &cmd);
        w.update_environment();
        let s = w.snapshot_ref();
        let ctx = OrbitContext::from_positions(&s.r_eci_m, &s.r_eci_m);
        let env = DisturbanceEnv {
            v_eci_m_s: s.v_eci_m_s,
            sun_dir_eci: s.sun_dir_eci,
            sun_dist_m: s.sun_dist_m,
            sun_visible_fraction: s.sun_visible_fraction,
        };
        let ta = ga.external_torque_body(w.attitude(), Some(&ctx), Some(&env));
        let ts = gs.external_torque_body(w.attitude(), Some(&ctx), Some(&env));
        max_a = max_a.max(ta.norm());
        max_s = max_s.max(ts.norm());
        if s.sun_visible_fraction == 0.0 {
            n_umbra += 1;
            assert_eq!(
                ts,
                Vec3::zeros(),
                "solar pressure in the umbra at {}",
                s.t_ns
            );
        }
    }
    // Bounds: Σ A_i |c_i| × the pressure (drag ½ρC_D v² with ρ(826 km) ≈ 9.5e-15 kg/m³,
    // v ≈ 7.4 km/s; solar 4.7e-6 Pa × at most 2 for a mirror), and at least 1 % of them.
    let lever: f64 = plates()
        .iter()
        .map(|p| p.area_m2 * Vec3::from(p.centre_body_m).norm())
        .sum();
    let (q_aero, p_srp) = (0.5 * 9.5e-15 * 2.2 * 7400.0f64.powi(2), 4.7e-6 * 2.0);
    println!(
        "max |τ_aero| = {max_a:.3e} N m (bound {:.3e}), max |τ_srp| = {max_s:.3e} N m (bound {:.3e}), {n_umbra} samples in umbra",
        q_aero * lever * 1.1,
        p_srp * lever
    );
    assert!(max_a < q_aero * lever * 1.1 && max_a > 0.01 * q_aero * lever);
    assert!(max_s < p_srp * lever && max_s > 0.01 * p_srp * lever);
    assert!(n_umbra > 10, "the orbit should pass the umbra");
}
