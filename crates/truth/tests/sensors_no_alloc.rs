//! The sensors' `sample` methods must not allocate (hot loop rule). Oracle: a
//! counting global allocator, counting the test's own thread only (one test
//! in this binary; libtest's main thread is not counted).

use nadir_geometry::consts::AU_M;
use nadir_geometry::{quat_from_rotvec, Quat, Vec3};
use nadir_truth::rng::RngStreams;
use nadir_truth::sensors::conical::{ConicalEarthSensor, ConicalEarthSensorConfig};
use nadir_truth::sensors::earth_sensor::{
    EarthSensor, EarthSensorConfig, EarthSensorModel, EsGlitch, ParametricEarthSensor,
};
use nadir_truth::sensors::gyro::{GaussMarkovBias, Gyro, GyroConfig, GyroRandomDrift};
use nadir_truth::sensors::intrusion::{Intruders, IntrusionConfig};
use nadir_truth::sensors::sps::{Sps, SpsConfig};
use nadir_truth::sensors::sun_sensor::{DssConfig, SunSensor};
use nadir_truth::TruthSnapshot;
mod support;
use support::counting_alloc;

#[test]
fn sample_methods_do_not_allocate() {
    let st = RngStreams::new(1);
    let mut gcfg = GyroConfig::paper_default();
    gcfg.random_drift = GyroRandomDrift::Farrenkopf {
        arw_rad_sqrt_s: 1e-6,
        rrw_rad_s_sqrt_s: 1e-9,
        gauss_markov: Some(GaussMarkovBias {
            sigma_rad_s: 1e-6,
            tau_s: 100.0,
        }),
    };
    let mut g1 = Gyro::new(gcfg, &st).unwrap();
    let mut g2 = Gyro::new(GyroConfig::paper_default(), &st).unwrap();
    let mut ecfg = EarthSensorConfig::paper_default();
    ecfg.glitches = vec![EsGlitch {
        t_start_s: 1.0,
        t_end_s: 2.0,
        offset_rad: [0.01, 0.0],
        invalidate: false,
    }];
    let mut es = EarthSensor::Parametric(ParametricEarthSensor::new(ecfg, &st).unwrap());
    // Both earth-sensor models with Sun and Moon intrusion on (the Moon's track refills its
    // nodes in place; 200 samples of 32.8 ms cross no node, so the track is also moved
    // across nodes below).
    let icfg = IntrusionConfig {
        sun: true,
        moon: true,
        ..Default::default()
    };
    let intr = || Intruders::new(icfg, 2_452_275.66, 6.418e6).unwrap();
    let mut es_pi = EarthSensor::Parametric(
        ParametricEarthSensor::new(EarthSensorConfig::paper_default(), &st)
            .unwrap()
            .with_intrusion(intr()),
    );
    let mut es_ci = EarthSensor::Conical(
        ConicalEarthSensor::new(ConicalEarthSensorConfig::default_two_head(), &st)
            .unwrap()
            .with_intrusion(intr()),
    );
    let mut dss = SunSensor::new(
        DssConfig {
            q_sensor_from_body: Quat::identity(),
            ..DssConfig::paper_default()
        },
        &st,
    )
    .unwrap();
    let mut scfg = SpsConfig::paper_default();
    scfg.outages_s = vec![[1.0, 2.0]];
    let mut sps = Sps::new(scfg, &st).unwrap();
    let mut snap = TruthSnapshot {
        t_ns: 0,
        r_eci_m: Vec3::new(7.2e6, 0.0, 0.0),
        v_eci_m_s: Vec3::new(0.0, 7.44e3, 0.0),
        a_grav_eci_m_s2: Vec3::new(-7.69, 0.0, 0.0),
        q_body_from_eci: Quat::identity(),
        omega_body_wrt_eci_rad_s: Vec3::zeros(),
        wheel_h_nms: [0.0; 4],
        n_wheels: 0,
        env_t_ns: 0,
        sun_dir_eci: Vec3::z(),
        sun_dist_m: AU_M,
        sun_visible_fraction: 1.0,
        gmst_rad: 0.3,
    };
    let before = counting_alloc::start();
    let mut sink = 0.0;
    for k in 0..200i64 {
        snap.t_ns = k * 32_768_000;
        snap.env_t_ns = snap.t_ns; // synthetic environment, set by hand
        snap.q_body_from_eci = quat_from_rotvec(&Vec3::new(0.0, -1e-3 * k as f64, 0.0));
        sink += g1.sample(&snap).delta_counts[1] as f64;
        sink += g2.sample(&snap).delta_counts[1] as f64;
        sink += es.sample(&snap).t_ns() as f64;
        sink += es.systematic_error_rad(snap.t_ns)[0];
        sink += es_pi.sample(&snap).t_ns() as f64;
        let mut far = snap;
        far.t_ns = k * 700_000_000_000; // past a 600 s Moon node each time
        far.env_t_ns = far.t_ns;
        sink += es_ci.sample(&far).t_ns() as f64;
        sink += dss.sample(&snap).alpha_rad;
        sink += sps.sample(&snap).r_ecef_m[0];
        sink += g1.true_drift_rate_body_rad_s().x;
    }
    let n_allocs = counting_alloc::stop(before);
    assert!(sink.is_finite());
    assert_eq!(n_allocs, 0, "allocations in sample()");
}
