//! CPU-time probe of the truth step (ignored by default; the criterion bench
//! `benches/truth_step.rs` is the official number). Measures thread CPU time
//! from /proc, so it is robust to other processes sharing the machine:
//! `cargo test -p nadir-truth --release --test perf_probe -- --ignored --nocapture`.
use nadir_interfaces::WheelCommand;
use nadir_truth::world::{World, WorldConfig};

fn thread_cpu_s() -> f64 {
    let s = std::fs::read_to_string("/proc/thread-self/stat").unwrap();
    let rest = &s[s.rfind(')').unwrap() + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    // Fields 14, 15 (utime, stime) are at indices 11, 12 after the comm field.
    let ticks: f64 = f[11].parse::<f64>().unwrap() + f[12].parse::<f64>().unwrap();
    ticks / 100.0
}

#[test]
#[ignore]
fn cpu_time_per_orbit() {
    let cfg = WorldConfig::table1();
    let n_orbits = 20;
    let steps = (6080.929e9 / 32_768_000.0) as i64;
    let cmd = WheelCommand {
        torque_nm: [1e-4, -2e-4, 5e-5, 0.0],
    };
    let mut w = World::new(&cfg).unwrap();
    let mut acc = 0.0;
    let c0 = thread_cpu_s();
    let t0 = std::time::Instant::now();
    for k in 1..=(steps * n_orbits) {
        w.advance_to(k * 32_768_000, &cmd);
        acc += w.snapshot().omega_body_wrt_eci_rad_s.x;
    }
    let cpu = thread_cpu_s() - c0;
    let wall = t0.elapsed().as_secs_f64();
    println!("truth step: {:.2} ms CPU per orbit ({:.1} ns/step), wall {:.2} ms per orbit [acc {acc:.1}]", cpu * 1e3 / n_orbits as f64, cpu * 1e9 / (steps * n_orbits) as f64, wall * 1e3 / n_orbits as f64);
}

#[test]
#[ignore]
fn cpu_time_components() {
    use nadir_truth::dynamics::{AttitudeState, Gyrostat, OrbitContext, SpacecraftConfig};
    use nadir_truth::orbit::{Elements, ForceModel, OrbitTrack, Propagator};
    use nadir_truth::Vec3;
    let n = 20_000_000i64;
    // Orbit interpolation only.
    let mut tr =
        OrbitTrack::new(Propagator::from_elements(&Elements::table1(), ForceModel::J2).unwrap());
    let c0 = thread_cpu_s();
    let mut acc = Vec3::zeros();
    for k in 1..=n {
        acc += tr.eval(k * 32_768_000).0;
    }
    let c1 = thread_cpu_s();
    println!(
        "orbit eval: {:.1} ns/step [{}]",
        (c1 - c0) * 1e9 / n as f64,
        acc.x > 0.0
    );
    // Attitude step only (GG on).
    let g = Gyrostat::new(&SpacecraftConfig::table1()).unwrap();
    let mut st = AttitudeState {
        q_body_from_eci: nadir_truth::Quat::identity(),
        omega_body_wrt_eci_rad_s: Vec3::new(1e-4, -1e-3, 2e-5),
        wheel_h_nms: [0.0; 4],
    };
    let r0 = Vec3::new(7.2e6, 0.0, 0.0);
    let r1 = Vec3::new(7.2e6, 200.0, 0.0);
    let ctx = OrbitContext::from_positions(&r0, &r1);
    let cmd = [1e-6, -2e-6, 5e-7, 0.0];
    let c0 = thread_cpu_s();
    for _ in 0..n {
        g.step(&mut st, 0.032768, &cmd, Some(std::hint::black_box(&ctx)));
    }
    let c1 = thread_cpu_s();
    println!(
        "attitude step: {:.1} ns/step [{}]",
        (c1 - c0) * 1e9 / n as f64,
        st.omega_body_wrt_eci_rad_s.x
    );
    let c0 = thread_cpu_s();
    for _ in 0..n {
        g.step(&mut st, 0.032768, &cmd, None);
    }
    let c1 = thread_cpu_s();
    println!(
        "attitude step (no ctx): {:.1} ns/step [{}]",
        (c1 - c0) * 1e9 / n as f64,
        st.omega_body_wrt_eci_rad_s.x
    );
}

#[test]
#[ignore]
fn cpu_clock_baseline() {
    // Dependent mul+add chain: 8 cycles per iteration on any recent x86 (4 + 4 latency).
    let n = 200_000_000u64;
    let mut x = std::hint::black_box(1.0f64);
    let c0 = thread_cpu_s();
    for _ in 0..n {
        x = x * 1.000_000_1 + 1e-9;
    }
    let c1 = thread_cpu_s();
    println!(
        "baseline: {:.2} ns per mul+add (≈ 8 cycles → {:.2} GHz) [{x}]",
        (c1 - c0) * 1e9 / n as f64,
        8.0 / ((c1 - c0) * 1e9 / n as f64)
    );
}

#[test]
#[ignore]
fn cpu_throughput_baseline() {
    // 8 independent mul+add chains: throughput-bound (2 FP ops/cycle/port pair on an idle core).
    let n = 50_000_000u64;
    let mut x = std::hint::black_box([1.0f64, 1.1, 1.2, 1.3, 1.4, 1.5, 1.6, 1.7]);
    let c0 = thread_cpu_s();
    for _ in 0..n {
        for v in x.iter_mut() {
            *v = *v * 1.000_000_1 + 1e-9;
        }
    }
    let c1 = thread_cpu_s();
    let per = (c1 - c0) * 1e9 / (n as f64 * 16.0);
    println!(
        "throughput baseline: {per:.3} ns per scalar FP op [{}]",
        x[0]
    );
}
