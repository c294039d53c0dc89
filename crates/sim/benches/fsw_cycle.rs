//! One flight-software cycle with FDIR on and off: the bus messages of a closed-loop run of the
//! paper's scenario are recorded (`run_observed`), the flight software is brought to t = 35 000 s
//! (filter in the loop, converged) un-timed, and then each iteration steps a copy of it through
//! the next 7,630 cycles (250 s: 1,000 earth-sensor samples, 250 SPS fixes) with the same
//! messages; the time per cycle is the iteration's time / 7,630. FDIR off is
//! `fdir.enabled = false` (the flight software before FDIR, with the same re-opening).
//! `cargo bench -p nadir-sim --bench fsw_cycle`; results: benchmarks/results/2026-12-24-fdir.md.

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use nadir_fsw::FlightSoftware;
use nadir_interfaces::FswInputs;
use nadir_sim::{run as runner, scenario};
use std::hint::black_box;

/// Cycles stepped per iteration.
const CYCLES: usize = 7_630;
/// Where the timed block starts, s.
const START_S: f64 = 35_000.0;

fn fsw_cycle(c: &mut Criterion) {
    let sets = ["duration.orbits=6".to_string()];
    let scn = scenario::build(None, &sets).expect("valid scenario");
    let scn = runner::ground::prepare(&scn).expect("ground stage");
    let mut bus: Vec<FswInputs> = Vec::new();
    runner::run_observed(&scn, false, &mut runner::quiet, &mut |inp, _| {
        bus.push(*inp)
    })
    .expect("run");
    let k0 = bus
        .iter()
        .position(|b| b.t_ns as f64 * 1e-9 >= START_S)
        .expect("long enough");
    let block = &bus[k0..k0 + CYCLES];
    let mut g = c.benchmark_group("fsw_cycle");
    g.sample_size(20);
    for (name, enabled) in [("fdir_on", true), ("fdir_off", false)] {
        let mut p = scn.fsw;
        p.fdir.enabled = enabled;
        let mut f = FlightSoftware::new(p).expect("valid");
        for inp in &bus[..k0] {
            f.step(inp);
        }
        g.bench_function(format!("{name}_x{CYCLES}"), |b| {
            b.iter_batched(
                || f.clone(),
                |mut f| {
                    for inp in block {
                        black_box(f.step(black_box(inp)));
                    }
                    f
                },
                BatchSize::LargeInput,
            )
        });
    }
    g.finish();
}

criterion_group!(benches, fsw_cycle);
criterion_main!(benches);
