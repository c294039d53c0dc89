//! Whole simulation loop per simulated orbit: truth world, sensor models,
//! flight software, metrics and time-series recording — the default (paper)
//! scenario shortened to one orbit, steady-state metrics from t = 0 so every
//! cycle is accumulated. `cargo bench -p nadir-sim --bench loop`.
//!
//! Reference (shared 2-core machine, see the Speed report): one orbit is
//! 185 575 flight-software cycles of 32.768 ms.

use criterion::{criterion_group, criterion_main, Criterion};
use nadir_sim::{run as runner, scenario};
use std::hint::black_box;

fn one_orbit(c: &mut Criterion) {
    let sets: Vec<String> = ["duration.orbits=1", "output.steady_state_start_s=0"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let scn = scenario::build(None, &sets).expect("valid scenario");
    let mut g = c.benchmark_group("loop");
    g.sample_size(10);
    g.bench_function("one_orbit_recorded", |b| {
        b.iter(|| {
            let r = runner::run(black_box(&scn), true, &mut runner::quiet).expect("runs");
            black_box(r.metrics.n_cycles)
        })
    });
    g.bench_function("one_orbit_metrics_only", |b| {
        b.iter(|| {
            let r = runner::run(black_box(&scn), false, &mut runner::quiet).expect("runs");
            black_box(r.metrics.n_cycles)
        })
    });
    g.finish();
}

criterion_group!(benches, one_orbit);
criterion_main!(benches);
