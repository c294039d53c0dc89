//! The six-channel gyro (docs/model.md#gyro-redundancy), closed loop, shortened to 3 orbits
//! with the fault at 13 000 s (the filter in the loop from 6 081 s):
//!
//! (the layout's own oracle, the closed form of the six channels' least squares, is
//! `crates/truth/tests/val_sensors.rs::val_closed_form_six_channel_least_squares`);
//! * each fault of `scenarios/faults/gyro_channel_*.toml` is isolated on the right channel and
//!   the knowledge error stays below the paper's 0.02° after it, with no FDIR alarm;
//! * nominal six-channel runs isolate nothing (no false alarm) on 3 seeds.

use nadir_fsw::gyro_redundancy::RedundancyStatus;
use nadir_sim::metrics::summary::summarize;
use nadir_sim::outputs::Col;
use nadir_sim::run as runner;
use nadir_sim::scenario::{self, Scenario};

const SCN: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/");
const SHORT: [&str; 3] = [
    "duration.orbits=3",
    "control.filter_in_loop_after_s=6081",
    "output.steady_state_start_s=9000",
];

fn load(file: Option<&str>, sets: &[&str]) -> Scenario {
    let mut all: Vec<String> = SHORT.iter().map(|s| s.to_string()).collect();
    all.extend(sets.iter().map(|s| s.to_string()));
    let mut files = vec![format!("{SCN}paper.toml")];
    if let Some(f) = file {
        files.push(format!("{SCN}faults/{f}"));
        all.push("faults.gyro_channel_failed.t_s=13000".into());
    }
    scenario::load_layers(&files, &all).unwrap_or_else(|e| panic!("{file:?}: {e}"))
}

/// Run `scn`; the last cycle's redundancy status and the worst |knowledge error| after
/// `after_s`, deg (from the logged rows).
fn fly(scn: &Scenario, after_s: f64) -> (RedundancyStatus, f64, Vec<String>, f64) {
    let mut last = RedundancyStatus::default();
    let r = runner::run_observed(scn, true, &mut runner::quiet, &mut |_, o| {
        last = o.telemetry.gyro;
    })
    .expect("run");
    let s = summarize(scn, &r, None);
    let ts = &r.timeseries;
    let t = ts.column(Col::T);
    let e = [
        ts.column(Col::ROLL_ERR),
        ts.column(Col::PITCH_ERR),
        ts.column(Col::YAW_ERR),
    ];
    let worst = (0..t.len())
        .filter(|&i| t[i] > after_s)
        .map(|i| e.iter().map(|c| c[i].abs()).fold(0.0, f64::max))
        .fold(0.0, f64::max);
    let alarms = s.fdir.alarms.iter().map(|a| a.name.to_string()).collect();
    let drift = s
        .metrics
        .residual_drift_deg_h
        .axes()
        .iter()
        .map(|a| a.p9973_abs)
        .fold(0.0, f64::max);
    (last, worst, alarms, drift)
}

fn isolated(st: &RedundancyStatus) -> Vec<usize> {
    (0..6).filter(|c| st.isolated_t_ns[*c].is_some()).collect()
}

fn check_fault(file: &str, channel: usize) {
    let scn = load(Some(file), &[]);
    let (st, worst, alarms, drift) = fly(&scn, 13_000.0);
    assert_eq!(isolated(&st), vec![channel], "{file}: {st:?}");
    // The truth's drift follows the flown solution, and the filter's drift follows the
    // isolation's known shift: the residual drift meets the paper's 0.05 deg/h.
    assert!(drift < 0.05, "{file}: residual drift {drift} deg/h");
    let t = st.isolated_t_ns[channel].unwrap() as f64 * 1e-9;
    assert!(
        (13_000.0..13_300.0).contains(&t),
        "{file}: isolated at {t} s"
    );
    assert!(
        worst < 0.02,
        "{file}: knowledge error {worst}° after the fault"
    );
    assert!(alarms.is_empty(), "{file}: FDIR alarms {alarms:?}");
}

#[test]
fn a_dead_channel_is_isolated_and_the_knowledge_stays_within_the_paper() {
    check_fault("gyro_channel_dead.toml", 0);
}

#[test]
fn a_stuck_channel_is_isolated_by_the_drift_level_test() {
    check_fault("gyro_channel_stuck.toml", 1);
}

#[test]
fn a_spiking_channel_has_its_spikes_excluded_then_is_isolated() {
    check_fault("gyro_channel_spiking.toml", 4);
}

/// A DTG-class angle random walk (`scenarios/farrenkopf_gyro.toml`, 0.005 deg/√h): the
/// thresholds scale with the filter's ARW tuning (8σ), so sound channels are not isolated
/// (the fixed 0.15 deg/h isolated one in 3 of 10 such 15-orbit runs, seeds 6–8 among them).
#[test]
fn with_a_dtg_angle_random_walk_the_thresholds_follow_the_noise() {
    for seed in ["seed=6", "seed=8"] {
        let mut sets: Vec<String> = SHORT.iter().map(|s| s.to_string()).collect();
        sets.extend(["gyro.layout=six_channel".to_string(), seed.to_string()]);
        let files = [
            format!("{SCN}paper.toml"),
            format!("{SCN}farrenkopf_gyro.toml"),
        ];
        let scn = scenario::load_layers(&files, &sets).expect("valid");
        let dph = 180.0 / std::f64::consts::PI * 3600.0;
        let slow = scn.fsw.gyro.redundancy.slow_threshold_rad_s * dph;
        assert!((0.35..0.5).contains(&slow), "slow threshold {slow} deg/h");
        let (st, _, _, _) = fly(&scn, 9000.0);
        assert_eq!(isolated(&st), Vec::<usize>::new(), "{seed}: {st:?}");
    }
}

#[test]
fn nominal_six_channel_runs_isolate_nothing() {
    for seed in ["seed=1", "seed=2", "seed=3"] {
        let scn = load(
            None,
            &[
                "gyro.layout=six_channel",
                "gyro.channel_drift_deg_h=[0.5, -0.3, 0.2, -0.4, 0.3, -0.2]",
                seed,
            ],
        );
        let (st, worst, alarms, _) = fly(&scn, 9000.0);
        assert_eq!(isolated(&st), Vec::<usize>::new(), "{seed}: {st:?}");
        assert!(!st.alarm && st.n_spikes_excluded == 0, "{seed}: {st:?}");
        assert!(
            worst < 0.02 && alarms.is_empty(),
            "{seed}: {worst} {alarms:?}"
        );
        // The margins: the fast test below half its 1 deg/h threshold, the slow one below two
        // thirds of its 0.15 deg/h.
        let dph = 180.0 / std::f64::consts::PI * 3600.0;
        assert!(st.max_window_rate_rad_s * dph < 0.5, "{seed}: {st:?}");
        assert!(st.max_slow_deviation_rad_s * dph < 0.1, "{seed}: {st:?}");
    }
}

/// Keys that tune what the scenario does not have are refused, naming them.
#[test]
fn keys_for_what_is_not_there_are_refused() {
    let err = |sets: &[&str], file: Option<&str>| {
        let mut files = vec![format!("{SCN}paper.toml")];
        if let Some(f) = file {
            files.push(format!("{SCN}faults/{f}"));
        }
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        match scenario::load_layers(&files, &sets) {
            Ok(_) => panic!("{sets:?}: accepted"),
            Err(e) => e.to_string(),
        }
    };
    let e = err(&["fdir.gyro.strikes=3"], None);
    assert!(e.contains("fdir.gyro") && e.contains("six_channel"), "{e}");
    let e = err(
        &["faults.gyro_channel_failed.spike_deg=0.1"],
        Some("gyro_channel_dead.toml"),
    );
    assert!(e.contains("faults.gyro_channel_failed.spike_deg"), "{e}");
}
