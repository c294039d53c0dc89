//! FDIR in the closed loop (docs/model.md#fdir): each of issue #20's reproductions, and what
//! the flight software now does with it. The oracle of a recovery is the truth's estimation
//! error (the flight software never sees it): recovered = the knowledge error stays below
//! 0.02° on every axis for the rest of the run (from the 10 s time series).
//!
//! The 150-orbit covariance-health run is `#[ignore]`d (about 10 s in release):
//! `cargo test --release -p nadir-sim --test fdir -- --ignored long_run_150`.

use nadir_fsw::fdir::{alarm, FaultInjection};
use nadir_sim::metrics::summary::{summarize, Summary};
use nadir_sim::outputs::{Col, EventKind};
use nadir_sim::run::{self as runner, RunResult};
use nadir_sim::scenario::{self, Scenario};

/// Recovered: below this knowledge error on every axis for the rest of the run, deg.
const RECOVERED_DEG: f64 = 0.02;

fn build(sets: &[&str]) -> Scenario {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    scenario::build(None, &sets).expect("valid scenario")
}

/// 3 orbits, filter in the loop from 1 orbit (as `tests/end_to_end.rs`).
fn short(extra: &[&str]) -> Scenario {
    let mut sets = vec![
        "duration.orbits=3",
        "control.filter_in_loop_after_s=6081",
        "output.steady_state_start_s=9000",
    ];
    sets.extend_from_slice(extra);
    build(&sets)
}

fn fly(scn: &Scenario) -> (RunResult, Summary) {
    let r = runner::run(scn, true, &mut runner::quiet).expect("run");
    let s = summarize(scn, &r, None);
    (r, s)
}

/// When alarm `name` was first raised, s.
fn first(s: &Summary, name: &str) -> Option<f64> {
    s.fdir
        .alarms
        .iter()
        .find(|a| a.name == name)
        .map(|a| a.first_t_s)
}

/// The last time-series time with a knowledge error ≥ [`RECOVERED_DEG`] on some axis, s
/// (`None`: never).
fn last_unrecovered_s(r: &RunResult) -> Option<f64> {
    let ts = &r.timeseries;
    let t = ts.column(Col::T);
    let e = [
        ts.column(Col::ROLL_ERR),
        ts.column(Col::PITCH_ERR),
        ts.column(Col::YAW_ERR),
    ];
    (0..t.len())
        .rev()
        .find(|&i| {
            e.iter()
                .any(|c| c[i].abs() >= RECOVERED_DEG || c[i].is_nan())
        })
        .map(|i| t[i])
}

/// The largest true pointing error (|roll|, |pitch|, |yaw| w.r.t. the orbit frame) in
/// `[t0, t1]`, deg.
fn worst_pointing_deg(r: &RunResult, t0: f64, t1: f64) -> f64 {
    let ts = &r.timeseries;
    let t = ts.column(Col::T);
    let p = [
        ts.column(Col::ROLL_TRUE),
        ts.column(Col::PITCH_TRUE),
        ts.column(Col::YAW_TRUE),
    ];
    (0..t.len())
        .filter(|&i| (t0..=t1).contains(&t[i]))
        .map(|i| p.iter().map(|c| c[i].abs()).fold(0.0, f64::max))
        .fold(0.0, f64::max)
}

fn has_event(r: &RunResult, kind: EventKind, value: Option<f64>) -> bool {
    r.events
        .iter()
        .any(|e| e.kind == kind && value.is_none_or(|v| e.value == v))
}

fn modes(s: &Summary) -> Vec<&'static str> {
    s.fdir.mode_transitions.iter().map(|m| m.to).collect()
}

/// No FDIR alarm on nominal runs: four seeds of the 3-orbit scenario (the lead's 100-run
/// Monte Carlo is the real test; here, that the thresholds are not at the nominal noise).
#[test]
fn nominal_runs_raise_no_fdir_alarm() {
    for seed in [20020101u64, 1, 2, 3] {
        let seed = format!("seed={seed}");
        let (r, s) = fly(&short(&[&seed]));
        let f = &s.fdir;
        assert!(f.alarms.is_empty(), "{seed}: {:?}", f.alarms);
        assert_eq!(f.filter_reinits, 0);
        assert_eq!(modes(&s), ["filter_in_loop"], "{seed}");
        assert!(
            f.nis_windows > 1000 && f.max_window_nis_ratio < 1.0,
            "{f:?}"
        );
        assert!(f.max_bias_ratio < 1.0, "{f:?}");
        assert!(f.covariance_health_checks as f64 > 3.9 * 3.0 * 6080.929);
        assert!(f.covariance_factorisations >= f.covariance_health_checks / 16 - 1);
        assert_eq!(f.covariance_health_failures, 0);
        assert!(!has_event(&r, EventKind::FdirAlarm, None));
    }
}

/// Ideal sensors (no noise, no 2ω0 error), told so to the flight software too: the filter
/// is tuned at the noise floor (0.003° 3σ; a lower `filter.es_noise_deg_3sigma` is refused),
/// flies, and FDIR sees nothing wrong.
#[test]
fn ideal_sensors_at_the_noise_floor_raise_no_fdir_alarm() {
    let ideal = [
        "earth_sensor.noise_deg_3sigma=0",
        "earth_sensor.roll.amp_2w0_deg=0",
        "earth_sensor.pitch.amp_2w0_deg=0",
        "sun_sensor.noise_deg_3sigma=0",
        "sun_sensor.lsb_deg=0",
        "knowledge.earth_sensor_noise_deg_3sigma=0",
        "knowledge.sun_sensor_noise_deg_3sigma=0",
        "knowledge.sun_sensor_lsb_deg=0",
    ];
    let scn = short(&ideal);
    assert!((scn.fsw.filter.es_noise_rad / 0.001f64.to_radians() - 1.0).abs() < 1e-12);
    let e = scenario::build(None, &["filter.es_noise_deg_3sigma=0.0029".to_string()])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("filter.es_noise_deg_3sigma") && e.contains("0.003"),
        "{e}"
    );
    let (_, s) = fly(&scn);
    assert!(s.fdir.alarms.is_empty(), "{:?}", s.fdir.alarms);
    assert_eq!(s.counters.es_gated, 0);
    for a in s.metrics.pointing_error_deg.axes() {
        assert!(a.p9973_abs < 0.01, "{a:?}");
    }
}

/// The run is flagged: the `filter_diverged` alarm (detected within two orbits), its event,
/// and every claim's note.
fn assert_flagged_diverged(r: &RunResult, s: &Summary) {
    let detected = first(s, "filter_diverged").expect("flagged");
    assert!(detected < 2.0 * 6080.929, "detected at {detected} s");
    assert!(has_event(
        r,
        EventKind::FdirAlarm,
        Some(f64::from(alarm::FILTER_DIVERGED.trailing_zeros()))
    ));
    assert!(s.claims.iter().all(|c| c
        .note
        .as_deref()
        .is_some_and(|n| n.contains("filter_diverged"))));
}

/// With the re-initialisation on: re-initialised once, and recovered (for good before the
/// filter goes in the loop at 30 000 s; steady-state knowledge error < 0.02° p99.73).
fn assert_reinitialised_and_recovered(r: &RunResult, s: &Summary) {
    assert_eq!(s.fdir.filter_reinits, 1);
    assert!(has_event(r, EventKind::FdirFilterReinit, None));
    let rec = last_unrecovered_s(r).expect("starts unrecovered");
    assert!(rec < 30_000.0, "recovered only from {rec} s");
    for a in s.metrics.estimation_error_deg.axes() {
        assert!(a.p9973_abs < RECOVERED_DEG, "{a:?}");
    }
}

/// Issue #20: a 10° initial yaw left 1.8° of yaw error after 15 orbits, unflagged. Now the
/// mean-normalised-innovation test flags it within two orbits (by default, flagged only); with
/// `fdir.reinit_on_divergence` the filter is re-initialised and the run ends recovered.
#[test]
fn a_10deg_initial_yaw_is_flagged_and_recovered_by_a_reinitialisation() {
    let yaw = "spacecraft.initial_attitude_deg=[0, 0, 10]";
    let (r, s) = fly(&build(&[yaw]));
    assert_flagged_diverged(&r, &s);
    assert_eq!(s.fdir.filter_reinits, 0);
    let (r, s) = fly(&build(&[yaw, "fdir.reinit_on_divergence=true"]));
    assert_flagged_diverged(&r, &s);
    assert_reinitialised_and_recovered(&r, &s);
}

/// Issue #20: a 50 deg/h fixed drift (ten times Table 1's) left 0.3° unflagged. Now flagged,
/// and recovered with the re-initialisation on.
#[test]
fn a_50deg_h_fixed_drift_is_flagged_and_recovered_by_a_reinitialisation() {
    let drift = "gyro.fixed_drift_deg_h=[50, 50, 50]";
    let (r, s) = fly(&build(&[drift]));
    assert_flagged_diverged(&r, &s);
    let (r, s) = fly(&build(&[drift, "fdir.reinit_on_divergence=true"]));
    assert_flagged_diverged(&r, &s);
    assert_reinitialised_and_recovered(&r, &s);
}

/// A single-event upset of the roll-drift state (+50 deg/h at 50 000 s, filter in the loop),
/// through the fault-injection port: detected (first alarm within 60 s, the filter declared
/// diverged within 120 s), isolated to the filter (no sensor fault declared), recovered (the
/// knowledge error below 0.02° for good within 1.5 orbits; the filter back in the loop). The
/// yaw comes from the known-good checkpoint, not from the upset filter.
#[test]
fn a_drift_upset_is_detected_isolated_to_the_filter_and_recovered() {
    let t_seu = 50_000.0;
    let (r, s) = fly(&build(&[
        "fdir.reinit_on_divergence=true",
        "fault_injection.seu_state=3",
        "fault_injection.seu_at_s=50000",
        "fault_injection.seu_value=2.42e-4",
    ]));
    assert!(has_event(&r, EventKind::FdirInjection, Some(0.0)));
    let first_alarm = s
        .fdir
        .alarms
        .iter()
        .map(|a| a.first_t_s)
        .fold(f64::INFINITY, f64::min);
    let declared = first(&s, "filter_diverged").expect("declared");
    eprintln!(
        "SEU: first alarm after {:.1} s, declared after {:.1} s",
        first_alarm - t_seu,
        declared - t_seu
    );
    assert!(
        (0.0..60.0).contains(&(first_alarm - t_seu)),
        "{first_alarm}"
    );
    assert!((0.0..120.0).contains(&(declared - t_seu)), "{declared}");
    for sensor in ["es_fault", "dss_fault", "es_lost"] {
        assert!(first(&s, sensor).is_none(), "{sensor} declared");
    }
    let rec = last_unrecovered_s(&r).expect("the upset shows");
    eprintln!("SEU: recovered {:.0} s after the upset", rec - t_seu);
    assert!(
        rec > t_seu && rec - t_seu < 1.5 * 6080.929,
        "recovered at {rec}"
    );
    let worst = worst_pointing_deg(&r, t_seu, rec);
    eprintln!("SEU: worst pointing {worst:.3} deg");
    assert!(worst < 1.0, "{worst}");
    assert_eq!(
        modes(&s),
        ["filter_in_loop", "direct_sensor", "filter_in_loop"]
    );
    assert_eq!(s.fdir.mode_cap_at_end, "nominal");
}

/// A persistent earth-sensor fault (an 8° roll offset for 600 s): declared within 40 s as a
/// sensor fault (not fused, safe mode holding the gyro-propagated attitude), cleared when the
/// sensor agrees again, then direct-sensor control and the filter back after settling; the
/// attitude is held meanwhile.
#[test]
fn a_persistent_earth_sensor_fault_is_isolated_and_safe_mode_holds() {
    let t0 = 12_000.0;
    let (r, s) = fly(&short(&[
        "earth_sensor.glitches=[{t_start_s=12000.0, t_end_s=12600.0, offset_deg=[8.0, 0.0], invalidate=false}]",
    ]));
    let declared = first(&s, "es_fault").expect("declared");
    assert!((0.0..40.0).contains(&(declared - t0)), "{declared}");
    assert!(first(&s, "filter_diverged").is_none());
    assert_eq!(
        modes(&s),
        ["filter_in_loop", "safe", "direct_sensor", "filter_in_loop"]
    );
    let safe_from = s.fdir.mode_transitions[1].t_s;
    let safe_to = s.fdir.mode_transitions[2].t_s;
    assert!((12_600.0..12_700.0).contains(&safe_to), "{safe_to}");
    // Held on the gyro: the pointing error stays small while the sensor is out.
    let worst = worst_pointing_deg(&r, safe_from, safe_to);
    assert!(worst < 0.05, "{worst}");
    // The knowledge error is back below 0.02° within 10 min of the fault's end (the
    // re-openings before the declaration widened the yaw covariance; the next samples and the
    // sun sensor close it).
    let rec = last_unrecovered_s(&r);
    assert!(rec.is_none_or(|t| t < 13_200.0), "{rec:?}");
}

/// Earth-sensor loss (invalid output for 300 s): safe mode within `fdir.es_loss_s`, back to
/// direct-sensor control at the first valid sample, then the filter.
#[test]
fn earth_sensor_loss_goes_to_safe_mode_and_back() {
    let (r, s) = fly(&short(&[
        "earth_sensor.glitches=[{t_start_s=12000.0, t_end_s=12300.0, offset_deg=[0.0, 0.0], invalidate=true}]",
    ]));
    let lost = first(&s, "es_lost").expect("declared");
    assert!((12_001.5..12_003.0).contains(&lost), "{lost}");
    assert_eq!(
        modes(&s),
        ["filter_in_loop", "safe", "direct_sensor", "filter_in_loop"]
    );
    assert!(has_event(&r, EventKind::ModeChange, Some(2.0)));
    let worst = worst_pointing_deg(&r, 12_000.0, 12_300.0);
    assert!(worst < 0.05, "{worst}");
}

/// A covariance upset (one off-diagonal word, so P is no longer symmetric) is caught by the
/// cheap check at the next covariance change, the filter re-initialised, and recovered.
#[test]
fn a_covariance_upset_is_caught_by_the_health_check() {
    let mut scn = short(&[]);
    scn.fault_injection.push((
        12_000_000_000_000,
        FaultInjection::CovarianceSet {
            row: 0,
            col: 1,
            value: 1e-3,
        },
    ));
    let (r, s) = fly(&scn);
    let t = first(&s, "cov_health").expect("caught");
    assert!((12_000.0..12_000.3).contains(&t), "{t}");
    assert_eq!(s.fdir.covariance_health_failures, 1);
    assert!(first(&s, "filter_diverged").is_some() && s.fdir.filter_reinits == 1);
    assert!(has_event(&r, EventKind::FdirInjection, Some(2.0)));
    assert!(!r.final_telemetry.sigma.iter().any(|v| !v.is_finite()));
}

/// `[fdir]` and `[fault_injection]` keys are checked by name, value and range.
#[test]
fn fdir_keys_are_validated_by_name() {
    for (set, key) in [
        ("fdir.nis_window=4", "fdir.nis_window"),
        ("fdir.bias_z=0.5", "fdir.bias_z"),
        ("fdir.es_loss_s=0", "fdir.es_loss_s"),
        ("fdir.factorise_every=0", "fdir.factorise_every"),
        ("fault_injection.seu_state=12", "fault_injection"),
    ] {
        let e = scenario::build(None, &[set.to_string()])
            .unwrap_err()
            .to_string();
        assert!(e.contains(key), "{set}: {e}");
    }
    let e = scenario::build(
        None,
        &[
            "fault_injection.seu_state=12".into(),
            "fault_injection.seu_at_s=10".into(),
            "fault_injection.seu_value=0".into(),
        ],
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("fault_injection.seu_state") && e.contains("11"),
        "{e}"
    );
    assert!(scenario::build(None, &["fdir.unknown=1".into()]).is_err());
    let s = build(&["fdir.enabled=false", "fdir.settle_s=100"]);
    assert!(!s.fsw.fdir.enabled && s.fsw.fdir.settle_s == 100.0);
}

/// Long runs: the covariance stays symmetric and positive definite (every cycle's cheap check
/// and every measurement update's LDLᵀ pass), no NaN; 30 orbits by default.
#[test]
fn long_run_keeps_the_covariance_healthy() {
    long_run(30.0);
}

/// The 150 orbits (release: `cargo test --release -p nadir-sim --test fdir --
/// --ignored long_run_150`).
#[test]
#[ignore]
fn long_run_150_orbits_keeps_the_covariance_healthy() {
    long_run(150.0);
}

fn long_run(orbits: f64) {
    let scn = build(&[&format!("duration.orbits={orbits}")]);
    let r = runner::run_metrics(
        &scn,
        nadir_sim::metrics::cycle::MetricSet::Full,
        &mut runner::quiet,
    )
    .expect("run");
    let s = summarize(&scn, &r, None);
    let f = &s.fdir;
    assert!(f.alarms.is_empty(), "{:?}", f.alarms);
    assert_eq!(f.covariance_health_failures, 0);
    // The cheap checks at every covariance change (each ES sample, 4 Hz), the factorisation at
    // every 16th (`fdir.factorise_every`).
    assert!(
        f.covariance_health_checks as f64 > 3.9 * orbits * 6080.929,
        "{f:?}"
    );
    let per16 = f.covariance_health_checks / 16;
    assert!(f.covariance_factorisations.abs_diff(per16) <= 1, "{f:?}");
    let tel = &r.final_telemetry;
    assert!(tel.sigma.iter().all(|v| v.is_finite() && *v > 0.0));
    assert!(tel.att_est_rad.iter().all(|v| v.is_finite()));
    for a in s.metrics.estimation_error_deg.axes() {
        assert!(
            a.p9973_abs.is_finite() && a.p9973_abs < RECOVERED_DEG,
            "{a:?}"
        );
    }
}

/// The paper's scenario with `scenarios/faults/<file>` over it, and `sets`.
fn fault(file: &str, sets: &[&str]) -> Scenario {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/");
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    scenario::load_layers(
        &[format!("{dir}paper.toml"), format!("{dir}faults/{file}")],
        &sets,
    )
    .unwrap_or_else(|e| panic!("{file}: {e}"))
}

/// The last time-series time with a roll or pitch knowledge error ≥ `bound_deg`, s.
fn last_unrecovered_roll_pitch_s(r: &RunResult, bound_deg: f64) -> Option<f64> {
    let ts = &r.timeseries;
    let t = ts.column(Col::T);
    let e = [ts.column(Col::ROLL_ERR), ts.column(Col::PITCH_ERR)];
    (0..t.len())
        .rev()
        .find(|&i| e.iter().any(|c| c[i].abs() >= bound_deg || c[i].is_nan()))
        .map(|i| t[i])
}

fn alarm_names(s: &Summary) -> Vec<&'static str> {
    s.fdir.alarms.iter().map(|a| a.name).collect()
}

const HEAD0: f64 = 9.0;
const HEAD1: f64 = 10.0;

/// Issue #20: a dead earth-sensor head left 0.7° roll and 1.8° yaw, flagged diverged. Now the
/// head is isolated 2 s after it dies (8 invalid samples), the flight software flies on head 0
/// with its own ground table, and the knowledge error never leaves 0.02°.
#[test]
fn a_dead_head_is_isolated_and_the_run_flies_on_the_other() {
    let t0 = 2000.0;
    let scn = fault(
        "es_head_failed.toml",
        &[
            "duration.orbits=1",
            &format!("faults.es_head_failed.t_s={t0}"),
            "output.steady_state_start_s=2500",
        ],
    );
    let (r, s) = fly(&scn);
    assert_eq!(
        alarm_names(&s),
        ["es_head1_isolated"],
        "{:?}",
        s.fdir.alarms
    );
    let t = first(&s, "es_head1_isolated").unwrap();
    assert!((t0..t0 + 2.5).contains(&t), "isolated at {t}");
    assert!(has_event(&r, EventKind::FdirAlarm, Some(HEAD1)));
    let last = last_unrecovered_s(&r).expect("the start is unconverged");
    assert!(last < t0, "knowledge ≥ 0.02° at {last} s");
    for a in s.metrics.estimation_error_deg.axes() {
        assert!(a.p9973_abs < RECOVERED_DEG, "{a:?}");
    }
}

/// A stuck head (its last chord repeated) is valid but wrong: the two heads come to disagree
/// slowly (measured: the window tests flag the filter after ~300 s, the heads disagree beyond
/// 0.4° after ~510 s); the one farther from the filter's prediction, the stuck one, is isolated.
#[test]
fn a_stuck_head_is_isolated_by_the_disagreement_of_the_heads() {
    let t0 = 2000.0;
    let scn = fault(
        "es_head_failed.toml",
        &[
            "duration.orbits=1",
            &format!("faults.es_head_failed.t_s={t0}"),
            "faults.es_head_failed.head=0",
            "faults.es_head_failed.mode=\"stuck\"",
        ],
    );
    let (r, s) = fly(&scn);
    assert!(
        first(&s, "es_head1_isolated").is_none(),
        "{:?}",
        s.fdir.alarms
    );
    let t = first(&s, "es_head0_isolated").expect("head 0 isolated");
    assert!(t > t0 && t < t0 + 3000.0, "isolated at {t}");
    assert!(has_event(&r, EventKind::FdirAlarm, Some(HEAD0)));
}

/// Issue #20: the Moon in head 1's strip from t = 0 (a spurious crossing: head 1 valid and
/// wrong by tens of degrees) made the filter initialise 29° off and the spacecraft tumble.
/// Now the heads disagree from the first sample, head 1 (the farther from the filter's prior,
/// nadir) is isolated before the initialisation, the run flies on head 0 and readmits head 1
/// when the Moon has left its strip (~2585 s). Yaw is not asserted: at this epoch the Sun is
/// outside the sun sensor's field of view for the whole run (yaw unobserved, as without the
/// Moon).
#[test]
fn the_moon_in_one_head_is_isolated_from_the_start_and_the_head_readmitted() {
    let scn = fault("es_moon_intrusion.toml", &["duration.orbits=0.6"]);
    let (r, s) = fly(&scn);
    assert_eq!(
        alarm_names(&s),
        ["es_head1_isolated"],
        "{:?}",
        s.fdir.alarms
    );
    assert!(first(&s, "es_head1_isolated").unwrap() < 3.0);
    assert!(has_event(&r, EventKind::FdirAlarmCleared, Some(HEAD1)));
    // Roll and pitch stay within 0.05° after the convergence (the unobserved yaw couples into
    // them as on the same epoch without the Moon); no tumble.
    let last = last_unrecovered_roll_pitch_s(&r, 0.05).expect("the start is unconverged");
    assert!(last < 1500.0, "roll/pitch knowledge ≥ 0.05° at {last} s");
    assert!(worst_pointing_deg(&r, 0.0, 4000.0) < 1.0);
}

/// The Sun in head 1's strip (flagged invalid by the electronics): head 1 isolated within
/// 2.5 s each time, readmitted when the Sun has left; roll and pitch stay below 0.05°.
#[test]
fn the_sun_in_one_head_is_isolated_and_the_head_readmitted() {
    let scn = fault("es_sun_intrusion.toml", &["duration.orbits=0.6"]);
    let (r, s) = fly(&scn);
    assert_eq!(
        alarm_names(&s),
        ["es_head1_isolated"],
        "{:?}",
        s.fdir.alarms
    );
    assert!(first(&s, "es_head1_isolated").unwrap() < 2.5);
    assert!(has_event(&r, EventKind::FdirAlarmCleared, Some(HEAD1)));
    let last = last_unrecovered_roll_pitch_s(&r, 0.05).expect("the start is unconverged");
    assert!(last < 1500.0, "roll/pitch knowledge ≥ 0.05° at {last} s");
}

/// The conical sensor without a fault: the per-head test never fires (the heads agree within
/// 0.4° at every sample of three orbits).
#[test]
fn conical_nominal_runs_isolate_no_head() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/");
    let scn = scenario::load_layers(
        &[
            format!("{dir}paper.toml"),
            format!("{dir}conical_earth_sensor.toml"),
        ],
        &["duration.orbits=3".to_string()],
    )
    .unwrap();
    let (_, s) = fly(&scn);
    assert!(s.fdir.alarms.is_empty(), "{:?}", s.fdir.alarms);
}
