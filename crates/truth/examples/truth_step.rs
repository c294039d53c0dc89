//! The truth step of `benches/truth_step.rs` (`truth/one_orbit_32ms_steps`)
//! as a plain program: one orbit of 32.768 ms `World::advance_to` steps, the
//! core snapshot read after each. A fixed workload for instruction counts,
//! `valgrind --tool=callgrind target/release/examples/truth_step [orbits]`,
//! and for timing (`truth_step 3`, or `truth_step 3 scalar` for the scalar
//! attitude step on a CPU with AVX2).
use nadir_interfaces::WheelCommand;
use nadir_truth::world::{World, WorldConfig};
use std::hint::black_box;

fn main() {
    let orbits: f64 = std::env::args()
        .nth(1)
        .map(|s| s.parse().expect("orbits"))
        .unwrap_or(1.0);
    let n_steps = (orbits * 6080.929e9 / 32_768_000.0).ceil() as i64;
    let cmd = WheelCommand {
        torque_nm: [1e-4, -2e-4, 5e-5, 0.0],
    };
    let mut w = World::new(&WorldConfig::table1()).unwrap();
    // `truth_step ORBITS scalar`: the scalar attitude step (the same bits).
    if std::env::args().nth(2).as_deref() == Some("scalar") {
        w.set_vector_path(false);
    }
    let t0 = std::time::Instant::now();
    let mut acc = 0.0;
    for k in 1..=n_steps {
        w.advance_to(k * 32_768_000, &cmd);
        let s = w.snapshot_ref();
        acc += s.q_body_from_eci.w + s.omega_body_wrt_eci_rad_s.x;
    }
    let el = t0.elapsed();
    black_box(acc);
    println!(
        "{n_steps} steps in {:.3} ms ({:.1} ns/step); q = {:?}",
        el.as_secs_f64() * 1e3,
        el.as_secs_f64() * 1e9 / n_steps as f64,
        w.snapshot_ref().q_body_from_eci.coords.as_slice()
    );
}
