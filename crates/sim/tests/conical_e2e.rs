//! The physical conical-scan earth sensor in the closed loop (3 orbits, filter in the loop from
//! 1 orbit). Oracle: the paper's §4 claims. With the ground-predicted corrections (2ω0 left to
//! the filter) the claims hold; without them the 1ω0 roll term that emerges from the oblate,
//! seasonally tilted CO₂ horizon (≈0.08°) is outside the filter's 2ω0 model and the roll
//! estimate fails the 0.02° claim — the systematic errors come from the geometry, not from an
//! injected sinusoid.

use nadir_sim::metrics::summary::summarize;
use nadir_sim::run as runner;
use nadir_sim::scenario;

fn run(extra: &[&str]) -> nadir_sim::metrics::summary::Summary {
    let mut sets: Vec<String> = [
        "earth_sensor.model=conical",
        "duration.orbits=3",
        "control.filter_in_loop_after_s=6081",
        "output.steady_state_start_s=9000",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    sets.extend(extra.iter().map(|s| s.to_string()));
    let scn = scenario::build(None, &sets).expect("valid");
    let a = runner::run(&scn, false, &mut runner::quiet).unwrap();
    summarize(&scn, &a, None)
}

#[test]
fn conical_with_ground_corrections_meets_the_paper_claims() {
    let s = run(&[]);
    for (i, st) in s.metrics.estimation_error_deg.axes().iter().enumerate() {
        assert!(
            st.p9973_abs < 0.02,
            "estimation error axis {i}: {} deg",
            st.p9973_abs
        );
    }
    for (i, st) in s.metrics.pointing_error_deg.axes().iter().enumerate() {
        assert!(
            st.p9973_abs <= 0.02,
            "pointing axis {i}: {} deg",
            st.p9973_abs
        );
    }
    let nis = &s.consistency.es_nis;
    assert!((1.5..2.5).contains(&nis.mean), "ES NIS {nis:?}");
}

#[test]
fn conical_without_corrections_shows_the_geometric_1w0_roll_error() {
    let s = run(&["earth_sensor.conical.ground_corrections=false"]);
    let roll = s.metrics.estimation_error_deg.axes()[0].p9973_abs;
    // Measured 0.087° on the 15-orbit run; the 1ω0 roll term of the SeaWiFS horizon on this
    // orbit is 0.081° (tools/harmonics.py on es_roll_sys_true_deg).
    assert!(
        roll > 0.04 && roll < 0.2,
        "roll estimation error without corrections: {roll} deg"
    );
}
