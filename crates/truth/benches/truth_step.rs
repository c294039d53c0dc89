//! One simulated orbit of truth: `World::advance_to` in 32.768 ms steps plus a
//! `snapshot()` per step (Table 1 world: J2, gravity gradient, conical shadow).
//! Target: ≤ 10 ms per orbit on one core.
use criterion::{criterion_group, criterion_main, Criterion};
use nadir_interfaces::WheelCommand;
use nadir_truth::world::{World, WorldConfig};
use std::hint::black_box;

const GYRO_NS: i64 = 32_768_000;
const ORBIT_S: f64 = 6080.929;

fn one_orbit(c: &mut Criterion) {
    let cfg = WorldConfig::table1();
    let n_steps = (ORBIT_S * 1e9 / GYRO_NS as f64).ceil() as i64;
    let cmd = WheelCommand {
        torque_nm: [1e-4, -2e-4, 5e-5, 0.0],
    };
    let mut g = c.benchmark_group("truth");
    g.sample_size(10);
    g.bench_function("one_orbit_32ms_steps", |b| {
        b.iter_batched(
            || World::new(&cfg).unwrap(),
            |mut w| {
                let mut acc = 0.0;
                for k in 1..=n_steps {
                    w.advance_to(k * GYRO_NS, &cmd);
                    let s = w.snapshot();
                    acc += s.sun_visible_fraction + s.omega_body_wrt_eci_rad_s.x;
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
