//! A synthetic, self-consistent driver of the attitude filter, shared by the `filter_cycle`
//! bench and the `filter_cycles` example (instruction counting): the attitude is carried
//! outside the filter with the same kinematics as the flight software's quaternion
//! (φ' = ω0ψ − b_x, θ' = −b_y, ψ' = −ω0φ − b_z), and ES-like white noise (σ ≈ 0.04°) is fed
//! in at every eighth gyro cycle.

use nadir_fsw::kf::filter::Update2;
use nadir_fsw::kf::{AttitudeFilter, FilterParams};

/// Filter plus its external attitude and noise state.
pub struct Synthetic {
    pub f: AttitudeFilter,
    att: [f64; 3],
    rng: u64,
    w0: f64,
    dt: f64,
}

impl Synthetic {
    /// Table 1 tuning, converged over `warm_up` filter cycles.
    pub fn new(warm_up: usize) -> Self {
        let w0 = 2.0 * core::f64::consts::PI / 6080.929;
        let dt = 0.032768;
        let mut s = Synthetic {
            f: AttitudeFilter::new(FilterParams::table1(w0, dt), dt),
            att: [0.0; 3],
            rng: 0x9E37_79B9_7F4A_7C15,
            w0,
            dt,
        };
        for _ in 0..warm_up {
            s.cycle();
        }
        s
    }

    /// Eight gyro cycles of state propagation.
    pub fn propagate_8(&mut self) {
        for _ in 0..8 {
            self.f.propagate_cycle();
            let b = self.f.drift_rad_s();
            let (p, y) = (self.att[0], self.att[2]);
            self.att[0] = p + (self.w0 * y - b[0]) * self.dt;
            self.att[1] -= b[1] * self.dt;
            self.att[2] = y + (-self.w0 * p - b[2]) * self.dt;
        }
    }

    /// One filter cycle: 8 gyro cycles, covariance propagation, the 2-axis ES update and the
    /// attitude reset.
    pub fn cycle(&mut self) -> Update2 {
        self.propagate_8();
        self.f.propagate_covariance(false);
        let s = noise(&mut self.rng);
        let u = self.f.update_earth_sensor(s, -s, self.att);
        let c = self.f.take_attitude_correction();
        for i in 0..3 {
            self.att[i] += c[i];
        }
        u
    }
}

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
