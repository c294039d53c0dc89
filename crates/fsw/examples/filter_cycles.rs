//! Runs N filter cycles (8 gyro-cycle propagations + covariance propagation + ES update) for
//! instruction counting: `valgrind --tool=callgrind target/release/examples/filter_cycles 20000`
//! and divide the `AttitudeFilter` inclusive cost by N (see benchmarks/README.md).

use nadir_fsw::kf::{AttitudeFilter, FilterParams};

fn main() {
    let n: u64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(20_000);
    let w0 = 2.0 * core::f64::consts::PI / 6080.929;
    let dt = 0.032768;
    let mut f = AttitudeFilter::new(FilterParams::table1(w0, dt), dt);
    let mut att = [0.0f64; 3];
    let mut rng = 0x9E37_79B9_7F4A_7C15u64;
    let mut acc = 0.0;
    let mut rejected = 0u64;
    for k in 0..n {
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
        let u = f.update_earth_sensor(s, -s, att);
        acc += u.nis;
        if !u.accepted {
            rejected += 1;
        }
        let c = f.take_attitude_correction();
        for i in 0..3 {
            att[i] += c[i];
        }
    }
    println!(
        "{n} cycles, mean NIS {:.3}, rejected {rejected}, drift {:?}",
        acc / n as f64,
        f.drift_rad_s()
    );
}

/// Deterministic approximately normal noise (sum of 4 xorshift uniforms), σ = 7e-4 rad.
fn noise(state: &mut u64) -> f64 {
    let mut acc = 0.0;
    let mut rejected = 0u64;
    for _ in 0..4 {
        *state ^= *state << 13;
        *state ^= *state >> 7;
        *state ^= *state << 17;
        acc += (*state >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
    }
    acc * 7e-4 * (3.0f64).sqrt()
}
