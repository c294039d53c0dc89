//! `World::advance_to`, `World::update_environment` and `World::snapshot` must not allocate: counted with a
//! wrapping global allocator over three simulated hours (crossing orbit nodes,
//! Sun nodes, eclipses and wheel saturation).
use nadir_interfaces::WheelCommand;
use nadir_truth::world::{World, WorldConfig};
mod support;
use support::counting_alloc;

#[test]
fn advance_to_and_snapshot_do_not_allocate() {
    let mut cfg = WorldConfig::table1();
    cfg.spacecraft.disturbances.residual_dipole_body_am2 = [0.1, 0.0, 0.0];
    let mut w = World::new(&cfg).unwrap();
    let cmd = WheelCommand {
        torque_nm: [0.05, -0.05, 0.01, 0.0],
    }; // saturates the wheels after 100 s
    let before = counting_alloc::start();
    let mut acc = 0.0;
    for k in 1..=(3 * 3600 * 4) as i64 {
        // Uneven event times: 250 ms with a 32.768 ms split inside.
        w.advance_to(k * 250_000_000 - 100_000_000, &cmd);
        w.advance_to(k * 250_000_000, &cmd);
        w.update_environment();
        acc += w.snapshot().sun_visible_fraction;
    }
    let n_allocs = counting_alloc::stop(before);
    assert!(acc > 0.0);
    assert_eq!(
        n_allocs, 0,
        "advance_to/snapshot allocated {n_allocs} times"
    );
}
