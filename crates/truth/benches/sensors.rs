//! Per-sample cost of each sensor model (criterion, quick: sample_size 10).
//! Not a validation: see tests/val_sensors.rs.

use criterion::{criterion_group, criterion_main, Criterion};
use nadir_geometry::consts::AU_M;
use nadir_geometry::{q_orbit_from_eci, quat_from_rotvec, Quat, Vec3};
use nadir_truth::rng::RngStreams;
use nadir_truth::sensors::earth_sensor::{
    EarthSensor, EarthSensorConfig, EarthSensorModel, ParametricEarthSensor,
};
use nadir_truth::sensors::gyro::{GaussMarkovBias, Gyro, GyroConfig, GyroRandomDrift};
use nadir_truth::sensors::sps::{Sps, SpsConfig};
use nadir_truth::sensors::sun_sensor::{DssConfig, SunSensor};
use nadir_truth::TruthSnapshot;
use std::hint::black_box;
use std::time::Duration;

fn snap(t_ns: i64) -> TruthSnapshot {
    let w = 1.0333e-3;
    let t = t_ns as f64 * 1e-9;
    let r = Vec3::new(7.2e6 * (w * t).cos(), 0.0, 7.2e6 * (w * t).sin());
    let v = Vec3::new(-7.44e3 * (w * t).sin(), 0.0, 7.44e3 * (w * t).cos());
    TruthSnapshot {
        t_ns,
        r_eci_m: r,
        v_eci_m_s: v,
        a_grav_eci_m_s2: -r * (3.986e14 / r.norm().powi(3)),
        q_body_from_eci: quat_from_rotvec(&Vec3::new(1e-4, 2e-4, -1e-4))
            * q_orbit_from_eci(&r, &v).unwrap_or_else(Quat::identity),
        omega_body_wrt_eci_rad_s: Vec3::new(0.0, -w, 0.0),
        wheel_h_nms: [0.0; 4],
        n_wheels: 3,
        env_t_ns: t_ns,
        sun_dir_eci: Vec3::new(0.3, -0.9, 0.3).normalize(),
        sun_dist_m: AU_M,
        sun_visible_fraction: 1.0,
        gmst_rad: 1.0 + 7.292115e-5 * t,
    }
}

fn bench(c: &mut Criterion) {
    let streams = RngStreams::new(1);
    // Pre-built snapshots so only the sensor is timed.
    let snaps: Vec<TruthSnapshot> = (0..4096).map(|k| snap(k * 32_768_000)).collect();

    let mut gyro = Gyro::new(GyroConfig::paper_default(), &streams).unwrap();
    let mut k = 0usize;
    c.bench_function("gyro_white_sample", |b| {
        b.iter(|| {
            k = (k + 1) % snaps.len();
            if k == 0 {
                gyro.reset(&snaps[0]);
            }
            black_box(gyro.sample(black_box(&snaps[k])))
        })
    });
    let mut fcfg = GyroConfig::paper_default();
    fcfg.random_drift = GyroRandomDrift::Farrenkopf {
        arw_rad_sqrt_s: 1e-6,
        rrw_rad_s_sqrt_s: 1e-9,
        gauss_markov: Some(GaussMarkovBias {
            sigma_rad_s: 1e-6,
            tau_s: 36000.0,
        }),
    };
    let mut gyro_f = Gyro::new(fcfg, &streams).unwrap();
    let mut k = 0usize;
    c.bench_function("gyro_farrenkopf_gm_sample", |b| {
        b.iter(|| {
            k = (k + 1) % snaps.len();
            if k == 0 {
                gyro_f.reset(&snaps[0]);
            }
            black_box(gyro_f.sample(black_box(&snaps[k])))
        })
    });
    let mut es = EarthSensor::Parametric(
        ParametricEarthSensor::new(EarthSensorConfig::paper_default(), &streams).unwrap(),
    );
    let mut k = 0usize;
    c.bench_function("earth_sensor_sample", |b| {
        b.iter(|| {
            k = (k + 1) % snaps.len();
            black_box(es.sample(black_box(&snaps[k])))
        })
    });
    let mut dss = SunSensor::new(DssConfig::paper_default(), &streams).unwrap();
    let mut k = 0usize;
    c.bench_function("sun_sensor_sample", |b| {
        b.iter(|| {
            k = (k + 1) % snaps.len();
            black_box(dss.sample(black_box(&snaps[k])))
        })
    });
    let mut sps = Sps::new(SpsConfig::paper_default(), &streams).unwrap();
    let mut k = 0usize;
    c.bench_function("sps_sample", |b| {
        b.iter(|| {
            k = (k + 1) % snaps.len();
            black_box(sps.sample(black_box(&snaps[k])))
        })
    });
    let mut s = streams.stream("bench/normal");
    c.bench_function("stream_normal", |b| b.iter(|| black_box(s.normal())));
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10).warm_up_time(Duration::from_millis(300)).measurement_time(Duration::from_secs(1));
    targets = bench
}
criterion_main!(benches);
