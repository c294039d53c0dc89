//! The truth step over one simulated orbit (Table 1 world: J2, gravity
//! gradient, conical shadow):
//! * `truth/one_orbit_32ms_steps`: `World::advance_to` in 32.768 ms steps
//!   (orbit + attitude) reading the core snapshot (attitude, rate) after each
//!   step — what the runner does at a gyro tick. Target: ≤ 10 ms per orbit
//!   on one core.
//! * `truth/one_orbit_32ms_steps_disturbances`: the same with drag, solar
//!   pressure and a residual dipole on the ten-plate surface of
//!   `scenarios/disturbances.toml`.
//! * `truth/environment_4hz_one_orbit`: `World::update_environment` (Sun,
//!   eclipse, GMST) at the 24 324 earth-sensor times of one orbit, the core
//!   advanced to the same times outside the measurement (set-up of each
//!   batch, with the environment last updated 250 ms earlier, as in the
//!   runner), so this is the environment's cost alone.
use criterion::{criterion_group, criterion_main, Criterion};
use nadir_interfaces::WheelCommand;
use nadir_truth::disturbances::Plate;
use nadir_truth::world::{World, WorldConfig};
use std::hint::black_box;

const GYRO_NS: i64 = 32_768_000;
const ES_NS: i64 = 250_000_000;
const ORBIT_S: f64 = 6080.929;

fn one_orbit(c: &mut Criterion) {
    let cfg = WorldConfig::table1();
    let n_steps = (ORBIT_S * 1e9 / GYRO_NS as f64).ceil() as i64;
    let cmd = WheelCommand {
        torque_nm: [1e-4, -2e-4, 5e-5, 0.0],
    };
    let mut g = c.benchmark_group("truth");
    g.sample_size(10);
    // One orbit of 32.768 ms steps from a fresh world, reading the core
    // snapshot after each (what the runner does at a gyro tick).
    let orbit = |b: &mut criterion::Bencher, cfg: &WorldConfig| {
        b.iter_batched(
            || World::new(cfg).unwrap(),
            |mut w| {
                let mut acc = 0.0;
                for k in 1..=n_steps {
                    w.advance_to(k * GYRO_NS, &cmd);
                    let s = w.snapshot_ref();
                    acc += s.q_body_from_eci.w + s.omega_body_wrt_eci_rad_s.x;
                }
                black_box(acc)
            },
            criterion::BatchSize::LargeInput,
        )
    };
    g.bench_function("one_orbit_32ms_steps", |b| orbit(b, &cfg));
    // The same with drag, solar pressure and a residual dipole on a ten-plate
    // surface (the layout of scenarios/disturbances.toml): each step also gets
    // its mid-step velocity, Sun and eclipse fraction and the generic path.
    let mut cfg_d = cfg;
    {
        let d = &mut cfg_d.spacecraft.disturbances;
        d.aerodynamic = true;
        d.solar_pressure = true;
        d.residual_dipole_body_am2 = [0.0, 0.0, 1.0];
        let bus = [1.6, 1.6, 2.0];
        let com = [0.02, 0.03, 0.10];
        let mut k = 0;
        for ax in 0..3 {
            for sgn in [1.0, -1.0] {
                let mut n = [0.0; 3];
                n[ax] = sgn;
                let mut c = [-com[0], -com[1], -com[2]];
                c[ax] += sgn * bus[ax] / 2.0;
                let o: Vec<f64> = (0..3).filter(|j| *j != ax).map(|j| bus[j]).collect();
                d.plates[k] = Plate {
                    area_m2: o[0] * o[1],
                    normal_body: n,
                    centre_body_m: c,
                    specular: 0.2,
                    diffuse: 0.3,
                };
                k += 1;
            }
        }
        for (sgn, area) in [(1.0, 5.2), (-1.0, 5.0)] {
            for (nz, rs) in [(-1.0, 0.05), (1.0, 0.1)] {
                d.plates[k] = Plate {
                    area_m2: area,
                    normal_body: [0.0, 0.0, nz],
                    centre_body_m: [-com[0], sgn * 2.35 - com[1], -1.0 - com[2]],
                    specular: rs,
                    diffuse: rs,
                };
                k += 1;
            }
        }
        d.n_plates = k;
    }
    g.bench_function("one_orbit_32ms_steps_disturbances", |b| orbit(b, &cfg_d));
    // Environment alone: worlds at the ES times of one orbit, prepared outside
    // the timed routine (each is a clone of the world at that time).
    let n_es = (ORBIT_S * 1e9 / ES_NS as f64).ceil() as i64;
    let mut w = World::new(&cfg).unwrap();
    let worlds: Vec<World> = (1..=n_es)
        .map(|k| {
            w.advance_to(k * ES_NS, &cmd);
            let c = w.clone();
            // The clone's Sun track is where the runner's would be: updated
            // at the previous ES time.
            w.update_environment();
            c
        })
        .collect();
    g.bench_function("environment_4hz_one_orbit", |b| {
        // By reference: the clone (set-up) and the drop of the 24 324 worlds stay
        // outside the measurement.
        b.iter_batched_ref(
            || worlds.clone(),
            |ws| {
                let mut acc = 0.0;
                for w in ws.iter_mut() {
                    w.update_environment();
                    let s = w.snapshot_ref();
                    acc += s.sun_visible_fraction + s.gmst_rad + s.sun_dir_eci.x;
                }
                black_box(acc)
            },
            criterion::BatchSize::LargeInput,
        )
    });
    g.finish();
}

criterion_group!(benches, one_orbit);
criterion_main!(benches);
