//! Steps the flight software through a recorded block of bus messages, for instruction
//! counting of one cycle with FDIR on and off (`perf stat -e instructions` or callgrind, two
//! repeat counts, the difference divided by the difference of the cycles; see
//! benchmarks/results/2026-12-24-fdir.md): `fsw_cycles <on|off> <repeats>`.

use nadir_fsw::FlightSoftware;
use nadir_interfaces::FswInputs;
use nadir_sim::{run as runner, scenario};
use std::hint::black_box;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let on = args.get(1).is_none_or(|a| a != "off");
    let repeats: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(10);
    let scn = scenario::build(None, &["duration.orbits=6".to_string()]).expect("valid");
    let scn = runner::ground::prepare(&scn).expect("ground stage");
    let mut bus: Vec<FswInputs> = Vec::new();
    runner::run_observed(&scn, false, &mut runner::quiet, &mut |inp, _| {
        bus.push(*inp)
    })
    .expect("run");
    let k0 = bus
        .iter()
        .position(|b| b.t_ns >= 35_000_000_000_000)
        .expect("long");
    let block = &bus[k0..k0 + 7_630];
    let mut p = scn.fsw;
    p.fdir.enabled = on;
    let mut f = FlightSoftware::new(p).expect("valid");
    for inp in &bus[..k0] {
        f.step(inp);
    }
    let mut acc = 0.0;
    for _ in 0..repeats {
        let mut g = f.clone();
        for inp in block {
            acc += black_box(g.step(black_box(inp))).wheel_command.torque_nm[0];
        }
    }
    println!("fdir {on}: {repeats} × {} cycles, {acc:e}", block.len());
}
