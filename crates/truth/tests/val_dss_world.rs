//! End-to-end check of the paper DSS mounting with the real world model
//! (J2 orbit, analytic Sun ephemeris, conical shadow): over the first orbit of
//! the Table 1 scenario, with the body held in the orbit frame, the Sun is
//! valid in the DSS once, for a few minutes, centred on the south-pole
//! passage, and never near the north pole. The orbit-frame attitude is
//! imposed on each snapshot (the uncontrolled world attitude would drift), so
//! this checks the mounting geometry, the FOV and the eclipse flag together.

use nadir_interfaces::WheelCommand;
use nadir_truth::rng::RngStreams;
use nadir_truth::sensors::sun_sensor::{DssConfig, SunSensor};
use nadir_truth::world::{World, WorldConfig};

#[test]
fn val_dss_paper_mount_with_world_first_orbit() {
    let mut world = World::new(&WorldConfig::table1()).unwrap();
    let mut dss = SunSensor::new(DssConfig::paper_default(), &RngStreams::new(1)).unwrap();
    let cmd = WheelCommand::default();
    let (mut first, mut last, mut count) = (-1i64, -1i64, 0i64);
    let (mut t_south, mut z_min, mut t_north, mut z_max) =
        (0i64, f64::INFINITY, 0i64, f64::NEG_INFINITY);
    let mut eclipse_s = 0;
    for k in 0..=6081i64 {
        world.advance_to(k * 1_000_000_000, &cmd);
        world.update_environment();
        let mut s = world.snapshot();
        s.q_body_from_eci = s.q_orbit_from_eci();
        if s.r_eci_m.z < z_min {
            z_min = s.r_eci_m.z;
            t_south = k;
        }
        if s.r_eci_m.z > z_max {
            z_max = s.r_eci_m.z;
            t_north = k;
        }
        if s.in_eclipse() {
            eclipse_s += 1;
        }
        let o = dss.sample(&s);
        if o.valid {
            if first < 0 {
                first = k;
            }
            last = k;
            count += 1;
        }
    }
    let mid = (first + last) as f64 / 2.0;
    println!(
        "world: south pole {t_south} s, north pole {t_north} s, eclipse {eclipse_s} s; DSS valid {first}..{last} s ({count} s), centre {mid} s"
    );
    assert!(
        (t_south - 1522).abs() <= 3,
        "first south-pole passage ~1522 s (docs/model.md#table-1)"
    );
    assert_eq!(count, last - first + 1, "one contiguous window");
    assert!((180..=300).contains(&count), "a few minutes: {count} s");
    assert!(
        (mid - t_south as f64).abs() < 40.0,
        "centred on the south pole"
    );
    assert!((t_north as f64 - mid).abs() > 2000.0);
}

#[test]
fn val_dss_paper_mount_once_per_orbit_for_15_orbits() {
    // Paper scenario length (15 orbits, 91,214 s): exactly one DSS window per
    // orbit, each a few minutes long and within a minute of a south-pole
    // passage (local minimum of z_eci).
    let mut world = World::new(&WorldConfig::table1()).unwrap();
    let mut dss = SunSensor::new(DssConfig::paper_default(), &RngStreams::new(1)).unwrap();
    let cmd = WheelCommand::default();
    let mut windows: Vec<(i64, i64)> = Vec::new();
    let mut south: Vec<i64> = Vec::new();
    let (mut z_prev2, mut z_prev) = (f64::NAN, f64::NAN);
    let mut in_win = false;
    let n = 91_214i64;
    for k in 0..=n {
        world.advance_to(k * 1_000_000_000, &cmd);
        world.update_environment();
        let mut s = world.snapshot();
        s.q_body_from_eci = s.q_orbit_from_eci();
        let z = s.r_eci_m.z;
        if z_prev < z_prev2 && z_prev < z {
            south.push(k - 1);
        }
        z_prev2 = z_prev;
        z_prev = z;
        let v = dss.sample(&s).valid;
        if v && !in_win {
            windows.push((k, k));
        }
        if v {
            windows.last_mut().unwrap().1 = k;
        }
        in_win = v;
    }
    println!(
        "south-pole passages: {}; DSS windows: {}",
        south.len(),
        windows.len()
    );
    for (w, sp) in windows.iter().zip(south.iter()) {
        let len = w.1 - w.0 + 1;
        let mid = (w.0 + w.1) as f64 / 2.0;
        println!(
            "  window {}..{} s ({len} s), centre − pole = {:+.1} s",
            w.0,
            w.1,
            mid - *sp as f64
        );
        assert!((180..=300).contains(&len));
        assert!((mid - *sp as f64).abs() < 60.0);
    }
    assert_eq!(south.len(), 15);
    assert_eq!(windows.len(), 15);
}
