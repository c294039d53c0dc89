//! One filter cycle (8 gyro-cycle propagations + covariance propagation over the ES interval +
//! the 2-axis ES update) and the covariance propagation alone, on a converged filter.
//! Run: `cargo bench -p nadir-fsw --bench filter_cycle`.
//!
//! Measured 2026-12-13 on the project's 2-core machine while it was shared (noisy): filter cycle
//! 381 ns, covariance propagation alone 154 ns (the previous implementation, same conditions:
//! 900 ns and 537 ns). Instructions per filter cycle (`examples/filter_cycles.rs` under
//! callgrind): 2,947 since the propagation adds `Q` on its non-zero blocks only (3,132 before,
//! 6,839 originally; the times above predate that change).

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

#[path = "support/synthetic.rs"]
mod synthetic;
use synthetic::Synthetic;

fn filter_cycle(c: &mut Criterion) {
    let mut s = Synthetic::new(4000);
    c.bench_function("filter_cycle_propagate_8_cycles_plus_es_update", |b| {
        b.iter(|| black_box(s.cycle()))
    });
    c.bench_function("filter_propagate_covariance_only", |b| {
        b.iter(|| {
            s.propagate_8();
            black_box(s.f.propagate_covariance(false))
        })
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).warm_up_time(std::time::Duration::from_millis(500)).measurement_time(std::time::Duration::from_secs(2));
    targets = filter_cycle
}
criterion_main!(benches);
