//! Per-sample cost of the conical-scan earth sensor (criterion, quick:
//! sample_size 10): the truth model `sample` (two heads, noise, quantisation),
//! the truth-logged geometric error (asked for at the output interval only),
//! one head's crossing solve, and the flight processing
//! `chords_to_roll_pitch` with SPS altitude and ground corrections on (the
//! conical scenario's configuration). Not a validation: see tests/val_conical.rs.

use criterion::{criterion_group, criterion_main, Criterion};
use nadir_fsw::earth_sensor::{chords_to_roll_pitch, ConicalProcessingParams, EsNavContext};
use nadir_geometry::consts::AU_M;
use nadir_geometry::{q_body_from_orbit_from_angles, q_orbit_from_eci, Vec3};
use nadir_interfaces::{EarthSensorChords, EarthSensorOutput};
use nadir_truth::orbit::Elements;
use nadir_truth::rng::RngStreams;
use nadir_truth::sensors::conical::{
    scan_geometry, solve_crossings, ConicalEarthSensor, ConicalEarthSensorConfig,
};
use nadir_truth::sensors::earth_sensor::EarthSensorModel;
use nadir_truth::TruthSnapshot;
use std::hint::black_box;
use std::time::Duration;

const N: usize = 4096;

/// One orbit (Table 1 elements, Keplerian rotation of the initial state) with
/// a small wobbling attitude, 4096 snapshots.
fn snaps() -> Vec<TruthSnapshot> {
    let (r0, v0) = Elements::table1().to_state().unwrap();
    let axis = nalgebra::Unit::new_normalize(r0.cross(&v0));
    (0..N)
        .map(|k| {
            let a = k as f64 * std::f64::consts::TAU / N as f64;
            let rot = nalgebra::Rotation3::from_axis_angle(&axis, a);
            let (r, v) = (rot * r0, rot * v0);
            let att = Vec3::new(1e-3 * (3.0 * a).sin(), -2e-3 * (5.0 * a).cos(), 1e-3);
            let q = q_body_from_orbit_from_angles(&att) * q_orbit_from_eci(&r, &v).unwrap();
            let s = -0.39 + 1e-4 * a;
            TruthSnapshot {
                t_ns: k as i64 * 250_000_000,
                r_eci_m: r,
                v_eci_m_s: v,
                a_grav_eci_m_s2: -r * (3.986e14 / r.norm().powi(3)),
                q_body_from_eci: q,
                omega_body_wrt_eci_rad_s: Vec3::zeros(),
                wheel_h_nms: [0.0; 4],
                n_wheels: 0,
                env_t_ns: k as i64 * 250_000_000,
                sun_dir_eci: Vec3::new((1.0 - s * s).sqrt(), 0.0, s),
                sun_dist_m: AU_M,
                sun_visible_fraction: 1.0,
                gmst_rad: 0.0,
            }
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let snaps = snaps();
    let cfg = ConicalEarthSensorConfig::default_two_head();
    let mut g = c.benchmark_group("conical");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));

    let mut es = ConicalEarthSensor::new(cfg, &RngStreams::new(9)).unwrap();
    let mut k = 0usize;
    g.bench_function("truth_sample_2heads", |b| {
        b.iter(|| {
            k = (k + 1) % N;
            black_box(es.sample(black_box(&snaps[k])))
        })
    });
    let mut k = 0usize;
    g.bench_function("truth_sample_plus_geometric_error", |b| {
        b.iter(|| {
            k = (k + 1) % N;
            black_box(es.sample(black_box(&snaps[k])));
            black_box(es.systematic_error_rad(snaps[k].t_ns))
        })
    });

    let ell = cfg.horizon.ellipsoid(-0.39);
    let geo: Vec<_> = snaps
        .iter()
        .map(|s| (s.r_eci_m, scan_geometry(&cfg, 0, &s.q_body_from_eci)))
        .collect();
    let mut k = 0usize;
    g.bench_function("solve_crossings_one_head", |b| {
        b.iter(|| {
            k = (k + 1) % N;
            let (r, gg) = &geo[k];
            black_box(solve_crossings(&ell, black_box(r), gg))
        })
    });

    // Flight processing, as flown in the conical scenario: SPS r, v, ground
    // corrections on (non-zero tables so no term is skipped).
    let mut p = ConicalProcessingParams::default_two_head();
    p.apply_corrections = true;
    for (ax, t) in p.corrections.iter_mut().enumerate() {
        for j in 0..t.cos.len() {
            let x = 1e-4 * (1.0 + j as f64 + ax as f64);
            t.cos[j] = x;
            t.sin[j] = if j == 0 { 0.0 } else { -x };
            t.cos_per_sin_dec[j] = 0.5 * x;
            t.sin_per_sin_dec[j] = if j == 0 { 0.0 } else { 0.3 * x };
        }
    }
    let mut es2 = ConicalEarthSensor::new(cfg, &RngStreams::new(3)).unwrap();
    let inputs: Vec<(EarthSensorChords, EsNavContext)> = snaps
        .iter()
        .map(|s| {
            let EarthSensorOutput::Chords(ch) = es2.sample(s) else {
                unreachable!()
            };
            (
                ch,
                EsNavContext {
                    r_eci_m: s.r_eci_m,
                    v_eci_m_s: s.v_eci_m_s,
                    sin_sun_dec: s.sun_dir_eci.z,
                },
            )
        })
        .collect();
    let mut k = 0usize;
    g.bench_function("flight_chords_to_roll_pitch", |b| {
        b.iter(|| {
            k = (k + 1) % N;
            let (ch, nav) = &inputs[k];
            black_box(chords_to_roll_pitch(black_box(ch), Some(nav), &p))
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
