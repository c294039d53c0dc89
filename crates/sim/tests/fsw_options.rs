//! The flight-software options beyond the paper's 12 states (docs/model.md#kf-augmented), in
//! the closed loop: each answers the truth error it is built for, with the same seed, against
//! the paper's filter. The truth carries only that error; the flight software is told its size
//! ([filter] keys), never the truth's value.

use nadir_sim::metrics::summary::{summarize, Summary};
use nadir_sim::run as runner;
use nadir_sim::scenario;

fn run(sets: &[&str]) -> Summary {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let scn = scenario::build(None, &sets).expect("valid");
    let r = runner::run(&scn, false, &mut runner::quiet).expect("run");
    summarize(&scn, &r, None)
}

/// p99.73 of the estimation error per axis, deg.
fn ake(s: &Summary) -> [f64; 3] {
    s.metrics.estimation_error_deg.axes().map(|a| a.p9973_abs)
}

fn nees(s: &Summary) -> f64 {
    s.consistency.nees_att_drift.mean
}

/// A coloured (Gauss–Markov, 0.02°, 300 s) earth-sensor error passes through the paper's filter
/// (it has no state for it, and its NEES shows it: mean in the hundreds against 6). With the
/// Gauss–Markov states told 0.02° and 300 s, roll and pitch knowledge improve by at least 25 %
/// and the NEES comes back below 15 (measured over 15 orbits: 0.0148/0.0165/0.0241° →
/// 0.0100/0.0080/0.0173°, NEES 744 → 6.8).
#[test]
fn gauss_markov_states_answer_a_coloured_earth_sensor_error() {
    let truth = [
        "earth_sensor.roll.coloured_sigma_deg=0.02",
        "earth_sensor.roll.coloured_tau_s=300",
        "earth_sensor.pitch.coloured_sigma_deg=0.02",
        "earth_sensor.pitch.coloured_tau_s=300",
    ];
    let paper = run(&truth);
    let mut sets = truth.to_vec();
    sets.extend(["filter.es_gm_sigma_deg=0.02", "filter.es_gm_tau_s=300"]);
    let gm = run(&sets);
    let (a, b) = (ake(&paper), ake(&gm));
    eprintln!(
        "coloured ES: paper {a:?} NEES {}; GM {b:?} NEES {}",
        nees(&paper),
        nees(&gm)
    );
    for i in 0..2 {
        assert!(b[i] < 0.75 * a[i], "axis {i}: {} vs {}", b[i], a[i]);
    }
    assert!(b[2] < a[2], "yaw {} vs {}", b[2], a[2]);
    assert!(
        nees(&paper) > 100.0,
        "the paper filter is inconsistent here"
    );
    assert!(nees(&gm) < 15.0, "NEES with the GM states {}", nees(&gm));
}

/// A 1ω0 earth-sensor pitch error of 0.05° passes into pitch knowledge through the paper's
/// filter; with 1ω0 states it is estimated (pitch is observed by the gyro against the
/// SPS-derived orbit frame) and the pitch error falls by more than 5× (measured over 4 orbits:
/// 0.0275° → 0.0015°). A 1ω0 roll error is not observable this way — it looks like the
/// roll–yaw rotation of an attitude error at orbit rate, which only the once-per-orbit sun
/// sensor separates — and stays at its amplitude, one to one (within 15 %, measured 0.0503°),
/// with or without the states (within 20 %).
#[test]
fn one_omega0_states_estimate_the_pitch_harmonic_and_not_the_roll_one() {
    let truth = [
        "duration.orbits=4",
        "earth_sensor.roll.amp_1w0_deg=0.05",
        "earth_sensor.pitch.amp_1w0_deg=0.05",
    ];
    let paper = run(&truth);
    let mut sets = truth.to_vec();
    sets.push("filter.es_1w0_sigma_deg=0.05");
    let h1 = run(&sets);
    let (a, b) = (ake(&paper), ake(&h1));
    eprintln!(
        "1w0 ES: paper {a:?} NEES {}; 1w0 states {b:?} NEES {}",
        nees(&paper),
        nees(&h1)
    );
    assert!(b[1] < 0.2 * a[1], "pitch {} vs {}", b[1], a[1]);
    assert!((b[0] / a[0] - 1.0).abs() < 0.2, "roll {} vs {}", b[0], a[0]);
    // Closed form for the paper's filter: the unobserved roll harmonic passes one to one.
    assert!(
        (a[0] - 0.05).abs() < 0.0075,
        "paper roll {} vs the 0.05° amplitude",
        a[0]
    );
    assert!(
        nees(&h1) < 0.01 * nees(&paper),
        "NEES {} vs {}",
        nees(&h1),
        nees(&paper)
    );
}

/// An earth-sensor roll bias cannot be observed: it goes one to one into roll knowledge,
/// whatever the filter. The Schmidt consider state does not change the estimate (within 5 %)
/// but makes the covariance honest: the paper filter's NEES is in the tens of thousands, the
/// consider filter's below 40 (4 orbits: 35,972 → 23.6; the remaining excess is the paper
/// scenario's own, 17 without the bias).
#[test]
fn consider_bias_states_keep_the_estimate_and_make_the_covariance_honest() {
    let truth = ["duration.orbits=4", "earth_sensor.roll.bias_deg=0.03"];
    let paper = run(&truth);
    let mut sets = truth.to_vec();
    sets.push("filter.es_bias_consider_sigma_deg=[0.03, 0.03]");
    let cons = run(&sets);
    let (a, b) = (ake(&paper), ake(&cons));
    eprintln!(
        "ES bias: paper {a:?} NEES {}; consider {b:?} NEES {}",
        nees(&paper),
        nees(&cons)
    );
    assert!(
        (b[0] / a[0] - 1.0).abs() < 0.05,
        "roll {} vs {}",
        b[0],
        a[0]
    );
    assert!(
        (a[0] - 0.03).abs() < 0.005,
        "unobservable: roll ≈ the bias, {}",
        a[0]
    );
    assert!(nees(&paper) > 1000.0 && nees(&cons) < 40.0);
}

/// Bad option values are refused by name, before anything runs.
#[test]
fn bad_option_values_name_their_key() {
    let with_gm = |tau: &str| {
        let sets = [
            "filter.es_gm_sigma_deg=0.02".to_string(),
            format!("filter.es_gm_tau_s={tau}"),
        ];
        scenario::build(None, &sets)
    };
    assert!(with_gm("0.5")
        .unwrap_err()
        .to_string()
        .contains("filter.es_gm_tau_s"));
    assert!(with_gm("300").is_ok());
    let sets = [
        "filter.es_1w0_sigma_deg=0.03".to_string(),
        "filter.q_es_1w0_rad2_s3=1e-12".into(),
    ];
    assert!(scenario::build(None, &sets)
        .unwrap_err()
        .to_string()
        .contains("q_es_1w0"));
    for (set, key) in [
        ("filter.es_gm_sigma_deg=-0.01", "filter.es_gm_sigma_deg"),
        ("filter.es_gm_sigma_deg=0.02", "filter.es_gm_tau_s"),
        ("filter.es_1w0_sigma_deg=nan", "filter.es_1w0_sigma_deg"),
        (
            "filter.es_bias_consider_sigma_deg=[0.01, -1]",
            "filter.es_bias_consider_sigma_deg[1]",
        ),
        (
            "filter.dss_bias_consider_sigma_deg=1.5",
            "filter.dss_bias_consider_sigma_deg",
        ),
        ("filter.es_gm_tau_s=300", "filter.es_gm_tau_s"),
        ("filter.q_es_1w0_rad2_s3=1e-20", "filter.q_es_1w0_rad2_s3"),
    ] {
        let e = scenario::build(None, &[set.to_string()]).expect_err(set);
        assert!(e.to_string().contains(key), "{set}: {e}");
    }
}
