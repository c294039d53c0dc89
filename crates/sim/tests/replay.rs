//! Replay: record every bus message the flight software received in a closed-loop run, feed
//! them into a fresh `FlightSoftware` built from the same parameters, and require bit-identical
//! outputs (wheel commands and telemetry) cycle by cycle. This proves the flight software
//! depends on nothing but the bus and its own parameters, and that `step` is deterministic.
//! The parametric and the conical earth sensor are both covered.

use nadir_fsw::{FlightSoftware, FswOutputs};
use nadir_interfaces::FswInputs;
use nadir_sim::run as runner;
use nadir_sim::scenario::{self, Scenario};

/// Bit pattern of every field of the outputs (`Debug` prints f64 in round-trip form; NaN
/// payloads aside, equal strings mean equal bits). Hashed to keep memory small.
fn digest(o: &FswOutputs) -> u64 {
    let s = format!("{:?}", o);
    // FNV-1a 64.
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in s.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

fn replay_case(sets: &[&str]) {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    // The ground stage first: the flight software is replayed with what it uplinked.
    let scn =
        nadir_sim::run::ground::prepare(&scenario::build(None, &sets).expect("valid scenario"))
            .expect("ground stage");
    let mut bus: Vec<FswInputs> = Vec::new();
    let mut digests: Vec<u64> = Vec::new();
    runner::run_observed(&scn, false, &mut runner::quiet, &mut |inp, out| {
        bus.push(*inp);
        digests.push(digest(out));
    })
    .expect("run");
    assert!(bus.len() > 10_000, "cycles recorded: {}", bus.len());
    assert!(
        bus.iter().any(|b| b.sun_sensor.is_some()),
        "the run must include DSS samples"
    );
    assert!(bus.iter().any(|b| b.sps.is_some()) && bus.iter().any(|b| b.earth_sensor.is_some()));
    let mut fresh = FlightSoftware::new(scn.fsw).expect("same parameters");
    for (k, (inp, d)) in bus.iter().zip(&digests).enumerate() {
        let out = fresh.step(inp);
        assert_eq!(
            digest(out),
            *d,
            "replayed cycle {k} (t = {} ns) differs",
            inp.t_ns
        );
    }
}

#[test]
fn replay_bus_messages_give_bit_identical_telemetry() {
    // 2000 s: covers SPS fixes, ES samples, the first south-pole DSS window (~1410–1640 s),
    // and the handover (moved to 1800 s).
    replay_case(&[
        "duration.orbits=0.33",
        "control.filter_in_loop_after_s=1800",
        "output.steady_state_start_s=0",
    ]);
}

#[test]
fn replay_conical_earth_sensor() {
    replay_case(&[
        "duration.orbits=0.33",
        "control.filter_in_loop_after_s=1800",
        "output.steady_state_start_s=0",
        "earth_sensor.model=conical",
    ]);
}

/// The flight software's quiet-cycle path (cycles with a gyro packet only) against the general
/// path on every cycle: bit-identical outputs, in direct-sensor mode, across the handover and
/// its blend, in filter-in-loop mode, and through an SPS outage (denied frame, then the SPS
/// frame back), for the parametric and the conical earth sensor.
/// Every cycle's bus inputs of a run of `scn`.
fn bus_of(scn: &Scenario) -> Vec<FswInputs> {
    let mut bus: Vec<FswInputs> = Vec::new();
    runner::run_observed(scn, false, &mut runner::quiet, &mut |inp, _| bus.push(*inp))
        .expect("run");
    bus
}

#[test]
fn quiet_cycles_match_general_path() {
    for model in ["parametric", "conical"] {
        let sets: Vec<String> = [
            "duration.orbits=0.4",
            "control.filter_in_loop_after_s=900",
            "control.handover_blend_s=300",
            "output.steady_state_start_s=0",
        ]
        .iter()
        .map(|s| s.to_string())
        .chain([format!("earth_sensor.model={model}")])
        .collect();
        let toml = "[sps]\noutages_s = [[1500.0, 1700.0]]\n";
        let scn = scenario::build(Some((toml, "test.toml")), &sets).expect("valid scenario");
        let scn = nadir_sim::run::ground::prepare(&scn).expect("ground stage");
        let bus = bus_of(&scn);
        let quiet = bus
            .iter()
            .filter(|b| b.sps.is_none() && b.earth_sensor.is_none() && b.sun_sensor.is_none())
            .count();
        assert!(quiet > bus.len() / 2, "{quiet} quiet of {}", bus.len());
        let mut a = FlightSoftware::new(scn.fsw).expect("same parameters");
        let mut b = FlightSoftware::new(scn.fsw).expect("same parameters");
        let mut denied = 0;
        for (k, inp) in bus.iter().enumerate() {
            let (oa, ob) = (a.step(inp), b.step_general_path_only(inp));
            denied += (ob.telemetry.orbit_source == nadir_fsw::OrbitSource::Denied) as usize;
            assert_eq!(
                format!("{oa:?}"),
                format!("{ob:?}"),
                "{model}: cycle {k} (t = {} ns) differs",
                inp.t_ns
            );
        }
        assert!(denied > 1000, "{model}: SPS-denied cycles {denied}");
    }
}

/// The quiet path stays bit-identical to the general path through FDIR's decisions: an SEU on
/// the roll drift declared a divergence, the filter re-initialised, direct-sensor control, and
/// the settling time after which the filter is back in the loop (all within the run).
#[test]
fn quiet_cycles_match_general_path_through_fdir_transitions() {
    let sets: Vec<String> = [
        "duration.orbits=1.2",
        "control.filter_in_loop_after_s=900",
        "control.handover_blend_s=300",
        "output.steady_state_start_s=0",
        "fdir.reinit_on_divergence=true",
        "fdir.settle_s=600",
        "fdir.reacquire_needs_dss=false",
        "fault_injection.seu_state=3",
        "fault_injection.seu_at_s=2000",
        "fault_injection.seu_value=2.42e-4",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let scn = scenario::build(None, &sets).expect("valid scenario");
    let scn = nadir_sim::run::ground::prepare(&scn).expect("ground stage");
    let bus = bus_of(&scn);
    let mut a = FlightSoftware::new(scn.fsw).expect("same parameters");
    let mut b = FlightSoftware::new(scn.fsw).expect("same parameters");
    let mut inject = scn.fault_injection.iter().peekable();
    let mut modes = std::collections::BTreeSet::new();
    for (k, inp) in bus.iter().enumerate() {
        while let Some(&&(t, cmd)) = inject.peek() {
            if t > inp.t_ns {
                break;
            }
            a.inject(&cmd);
            b.inject(&cmd);
            inject.next();
        }
        let (oa, ob) = (a.step(inp), b.step_general_path_only(inp));
        modes.insert(format!(
            "{:?}/{:?}",
            ob.telemetry.mode, ob.telemetry.fdir.cap
        ));
        assert_eq!(
            format!("{oa:?}"),
            format!("{ob:?}"),
            "cycle {k} (t = {} ns) differs",
            inp.t_ns
        );
    }
    assert!(
        modes.len() >= 3,
        "the run should pass through FDIR's mode restrictions: {modes:?}"
    );
}

/// The six-channel gyro: its least squares and parity tests run before the path choice, so a
/// spiking channel's exclusions and its isolation (and the drift-covariance opening) leave the
/// quiet path's outputs bit-identical to the general path's.
#[test]
fn quiet_cycles_match_general_path_through_a_gyro_channel_isolation() {
    let sets: Vec<String> = [
        "duration.orbits=0.3",
        "control.filter_in_loop_after_s=900",
        "output.steady_state_start_s=0",
        "gyro.layout=six_channel",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let toml = "[faults.gyro_channel_failed]\nchannel = 2\nt_s = 1200.0\nmode = \"spiking\"\n";
    let scn = scenario::build(Some((toml, "test.toml")), &sets).expect("valid scenario");
    let bus = bus_of(&scn);
    let mut a = FlightSoftware::new(scn.fsw).expect("same parameters");
    let mut b = FlightSoftware::new(scn.fsw).expect("same parameters");
    let mut isolated = false;
    for (k, inp) in bus.iter().enumerate() {
        let (oa, ob) = (a.step(inp), b.step_general_path_only(inp));
        isolated |= ob.telemetry.gyro.isolated_now != 0;
        assert_eq!(format!("{oa:?}"), format!("{ob:?}"), "cycle {k} differs");
    }
    assert!(isolated, "the spiking channel was isolated within the run");
}
