//! The truth side of the runner's event loop (world, gyro, parametric earth
//! sensor, sun sensor, SPS) without the flight software: a fixed workload for
//! instruction counts,
//! `valgrind --tool=callgrind target/release/examples/truth_loop [orbits]`.
use nadir_interfaces::WheelCommand;
use nadir_truth::rng::RngStreams;
use nadir_truth::sensors::earth_sensor::{EarthSensorConfig, ParametricEarthSensor};
use nadir_truth::sensors::gyro::{Gyro, GyroConfig};
use nadir_truth::sensors::sps::{Sps, SpsConfig};
use nadir_truth::sensors::sun_sensor::{DssConfig, SunSensor};
use nadir_truth::world::{World, WorldConfig};
use std::hint::black_box;

fn main() {
    let orbits: f64 = std::env::args()
        .nth(1)
        .map(|s| s.parse().expect("orbits"))
        .unwrap_or(1.0);
    let end = (orbits * 6080.929e9) as i64;
    let streams = RngStreams::new(1);
    let mut w = World::new(&WorldConfig::table1()).unwrap();
    let mut gyro = Gyro::new(GyroConfig::paper_default(), &streams).unwrap();
    let mut es = ParametricEarthSensor::new(EarthSensorConfig::paper_default(), &streams).unwrap();
    let mut dss = SunSensor::new(DssConfig::paper_default(), &streams).unwrap();
    let mut sps = Sps::new(SpsConfig::paper_default(), &streams).unwrap();
    let (p_g, p_es, p_s) = (32_768_000i64, 250_000_000i64, 1_000_000_000i64);
    let (mut kg, mut ke, mut ks) = (0i64, 0i64, 0i64);
    let cmd = WheelCommand {
        torque_nm: [1e-6, -2e-6, 5e-7, 0.0],
    };
    let mut acc = 0i64;
    let mut accf = 0.0;
    loop {
        let (ng, ne, ns) = (kg * p_g, ke * p_es, ks * p_s);
        let t = ng.min(ne).min(ns);
        if t > end {
            break;
        }
        w.advance_to(t, &cmd);
        if t == ne || t == ns {
            w.update_environment();
        }
        let snap = w.snapshot_ref();
        if t == ne {
            let a = es.sample_angles(snap);
            accf += a.roll_rad;
            ke += 1;
        }
        if t == ns {
            let d = dss.sample(snap);
            let f = sps.sample(snap);
            accf += d.alpha_rad + f.r_ecef_m[0];
            ks += 1;
        }
        if t == ng {
            if kg == 0 {
                gyro.reset(snap);
            } else {
                let p = gyro.sample(snap);
                acc += p.delta_counts[0] as i64;
                accf += snap.orbit_relative().h_over_r2_rad_s;
            }
            kg += 1;
        }
    }
    black_box((acc, accf));
    println!("{kg} gyro ticks, {ke} ES, {ks} DSS/SPS; {acc} {accf}");
}
