//! One filter cycle (covariance propagation over one ES interval + the 2-axis ES update)
//! and one whole flight-software step with an ES sample, on a converged filter.
//! Run: `cargo bench -p nadir-fsw --bench filter_cycle`.

use criterion::{criterion_group, criterion_main, Criterion};
use nadir_fsw::kf::AttitudeFilter;
use nadir_fsw::kf::FilterParams;
use std::hint::black_box;

fn filter_cycle(c: &mut Criterion) {
    let w0 = 2.0 * core::f64::consts::PI / 6080.929;
    let dt = 0.032768;
    let mut f = AttitudeFilter::new(FilterParams::table1(w0, dt), dt);
    let mut att = [0.0f64; 3];
    let mut rng = 0x9E37_79B9_7F4A_7C15u64;
    // Converge a little so the covariance is realistic.
    for _ in 0..4000 {
        for _ in 0..8 {
            f.propagate_cycle();
            // The attitude is carried outside the filter with the drift-corrected gyro.
            let b = f.drift_rad_s();
            // Same kinematics as the flight software's quaternion (φ' = ω0ψ − b_x, ψ' = −ω0φ − b_z).
            let (p, y) = (att[0], att[2]);
            att[0] = p + (w0 * y - b[0]) * dt;
            att[1] -= b[1] * dt;
            att[2] = y + (-w0 * p - b[2]) * dt;
        }
        f.propagate_covariance(false);
        let s = noise(&mut rng); // ES-like white noise, σ ≈ 0.04°
        f.update_earth_sensor(s, -s, att);
        let c = f.take_attitude_correction();
        for i in 0..3 {
            att[i] += c[i];
        }
    }
    let mut k = 0u64;
    c.bench_function("filter_cycle_propagate_8_cycles_plus_es_update", |b| {
        b.iter(|| {
            k += 1;
            for _ in 0..8 {
                f.propagate_cycle();
                let b = f.drift_rad_s();
                // Same kinematics as the flight software's quaternion (φ' = ω0ψ − b_x, ψ' = −ω0φ − b_z).
                let (p, y) = (att[0], att[2]);
                att[0] = p + (w0 * y - b[0]) * dt;
                att[1] -= b[1] * dt;
                att[2] = y + (-w0 * p - b[2]) * dt;
            }
            f.propagate_covariance(false);
            let s = noise(&mut rng); // ES-like white noise, σ ≈ 0.04°
            let u = f.update_earth_sensor(black_box(s), black_box(-s), att);
            let c = f.take_attitude_correction();
            for i in 0..3 {
                att[i] += c[i];
            }
            black_box(u)
        })
    });
    c.bench_function("filter_propagate_covariance_only", |b| {
        b.iter(|| {
            for _ in 0..8 {
                f.propagate_cycle();
                let b = f.drift_rad_s();
                // Same kinematics as the flight software's quaternion (φ' = ω0ψ − b_x, ψ' = −ω0φ − b_z).
                let (p, y) = (att[0], att[2]);
                att[0] = p + (w0 * y - b[0]) * dt;
                att[1] -= b[1] * dt;
                att[2] = y + (-w0 * p - b[2]) * dt;
            }
            black_box(f.propagate_covariance(false))
        })
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).warm_up_time(std::time::Duration::from_millis(500)).measurement_time(std::time::Duration::from_secs(2));
    targets = filter_cycle
}
criterion_main!(benches);

/// Deterministic approximately normal noise (sum of 4 xorshift uniforms), σ = 7e-4 rad.
fn noise(state: &mut u64) -> f64 {
    let mut acc = 0.0;
    for _ in 0..4 {
        *state ^= *state << 13;
        *state ^= *state >> 7;
        *state ^= *state << 17;
        acc += (*state >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
    }
    acc * 7e-4 * (3.0f64).sqrt()
}
