//! The truth error sources (docs/model.md#error-sources) in the closed loop: each moves the
//! metric it should, by the amount a closed form predicts. One-orbit runs of the paper's
//! scenario (filter in the loop from 2000 s, window from 2667 s: the `"auto"` times), each
//! compared with the same run without the error (same seed), so the seed's own error cancels.

use nadir_sim::run as runner;
use nadir_sim::scenario::{self, Scenario};
use std::sync::OnceLock;

const DEG: f64 = 180.0 / std::f64::consts::PI;

fn one_orbit(extra: &[&str]) -> Scenario {
    let mut sets = vec!["duration.orbits=1".to_string()];
    sets.extend(extra.iter().map(|s| s.to_string()));
    scenario::build(None, &sets).expect("valid")
}

/// Per-axis [mean, p99.73] of the estimation error (deg), residual drift (deg/h) and
/// pointing error (deg) of a one-orbit run.
#[derive(Clone, Copy, Debug)]
struct M {
    est: [[f64; 2]; 3],
    res: [[f64; 2]; 3],
    pnt: [[f64; 2]; 3],
}

fn run(extra: &[&str]) -> M {
    let scn = one_orbit(extra);
    let r = runner::run(&scn, false, &mut runner::quiet).expect("run");
    let pick = |v: nadir_sim::metrics::AxesView<'_>, scale: f64| {
        let s = v.stats(scale, "");
        let a = s.axes();
        [0, 1, 2].map(|i| [a[i].mean, a[i].p9973_abs])
    };
    M {
        est: pick(r.metrics.estimation_error(), DEG),
        res: pick(r.metrics.residual_drift(), DEG * 3600.0),
        pnt: pick(r.metrics.pointing(), DEG),
    }
}

fn baseline() -> M {
    static B: OnceLock<M> = OnceLock::new();
    *B.get_or_init(|| run(&[]))
}

/// Closed form: nothing observes an earth-sensor mount error (the filter takes the sensor's
/// frame for the body's), so the roll and pitch knowledge errors move by the mount error,
/// e ≈ α̂ − α = +δ (docs/model.md#error-sources). Tolerance 10 % of δ.
#[test]
fn es_mount_error_appears_one_to_one_in_the_roll_and_pitch_knowledge_error() {
    let (dx, dy) = (0.05, -0.03);
    let m = run(&["earth_sensor.mount_error_deg=[0.05, -0.03, 0]"]);
    let b = baseline();
    let d_roll = m.est[0][0] - b.est[0][0];
    let d_pitch = m.est[1][0] - b.est[1][0];
    eprintln!("ES mount: roll mean moves {d_roll} deg (δx {dx}), pitch {d_pitch} (δy {dy})");
    assert!(
        (d_roll - dx).abs() < 0.1 * dx.abs(),
        "roll {d_roll} vs {dx}"
    );
    assert!(
        (d_pitch - dy).abs() < 0.1 * dy.abs(),
        "pitch {d_pitch} vs {dy}"
    );
}

/// Closed form: the flight software resolves the sun sensor's β (the cross-track angle) as
/// yaw with the sensitivity cos ε, ε = 19.3° the Sun's elevation above the roll–pitch plane
/// at the south-pole crossing (docs/model.md#readings item 5), so a β bias b moves the yaw
/// knowledge by about b / cos ε in magnitude after the once-per-orbit update (measured 0.0508°
/// against 0.0530°). Tolerance 10 %
/// (one update, weighted by the filter against its own yaw).
#[test]
fn dss_bias_moves_the_yaw_knowledge_by_bias_over_cos_elevation() {
    let b_deg: f64 = 0.05;
    let m = run(&["sun_sensor.bias_deg=[0, 0.05]"]);
    let b = baseline();
    let d_yaw = m.est[2][0] - b.est[2][0];
    let want = b_deg / (19.3f64 / DEG).cos();
    eprintln!("DSS bias: yaw mean moves {d_yaw} deg (closed form ±{want})");
    assert!(
        (d_yaw.abs() - want).abs() < 0.1 * want,
        "yaw {d_yaw} vs ±{want}"
    );
    // Roll and pitch are the earth sensor's: they hardly move.
    for i in 0..2 {
        assert!((m.est[i][0] - b.est[i][0]).abs() < 0.1 * want, "axis {i}");
    }
}

/// Closed form: a wheel torque scale error ε is a loop-gain error (1 + ε) of the PD
/// controller; its pointing error changes by about |ε| of itself (first order), i.e. at
/// 1 % by far less than the error's 3σ. Bound: each axis's pointing mean within 5 % of the baseline's 3σ
/// of the baseline's.
#[test]
fn wheel_torque_scale_error_moves_pointing_by_a_fraction_epsilon() {
    let m = run(&["wheels.torque_scale_error_ppm=[10000, 10000, 10000]"]);
    let b = baseline();
    for i in 0..3 {
        let (p, p0) = (m.pnt[i][0], b.pnt[i][0]);
        eprintln!("wheel scale 1 %: pointing mean axis {i}: {p} vs {p0} deg");
        assert!(p != p0, "axis {i}: the scale error must act");
        assert!((p - p0).abs() < 0.05 * b.pnt[i][1], "axis {i}: {p} vs {p0}");
    }
}

/// Closed form: a pitch scale-factor residual s acts as a drift s·ω_b,y = −s ω0
/// (docs/model.md#residual-drift): 500 ppm is 0.106 deg/h, over the paper's 0.05 deg/h claim
/// if the metric's truth left it out. With the metric's acting drift, the residual drift stays
/// at its floor (the baseline's, within 0.02 deg/h), and an uplink equal to the truth leaves
/// nothing (misalignment included).
#[test]
fn gyro_scale_factor_residual_keeps_the_residual_drift_at_its_floor() {
    let omega0 = std::f64::consts::TAU / 6080.929;
    let s_omega0 = 500e-6 * omega0 * DEG * 3600.0;
    let b = baseline();
    let m = run(&["gyro.scale_factor_ppm=[0, 500, 0]"]);
    let u = run(&[
        "gyro.scale_factor_ppm=[0, 500, 0]",
        "gyro.misalignment_urad=[100, -50, 80, 30, -20, 60]",
        "uplink.gyro_scale_factor_ppm=[0, 500, 0]",
        "uplink.gyro_misalignment_urad=[100, -50, 80, 30, -20, 60]",
    ]);
    eprintln!(
        "SF 500 ppm: residual drift pitch p99.73 {} deg/h (floor {}, s·ω0 = {s_omega0}); \
         calibrated: {}",
        m.res[1][1], b.res[1][1], u.res[1][1]
    );
    assert!(s_omega0 > 0.1 && s_omega0 < 0.11);
    for i in 0..3 {
        assert!(
            (m.res[i][1] - b.res[i][1]).abs() < 0.02,
            "axis {i}: {:?}",
            m.res[i]
        );
        assert!(
            (u.res[i][1] - b.res[i][1]).abs() < 0.02,
            "axis {i}: {:?}",
            u.res[i]
        );
    }
}

/// No closed form (the controller's gains scale with the inertia it is told, so a 5 % error
/// moves the closed loop's bandwidth by about 2.5 %): an inertia known 5 % wrong must act
/// (the pointing changes) and stay benign (its pointing p99.73 within 10 % of the baseline's).
#[test]
fn inertia_knowledge_error_acts_and_stays_benign() {
    let m = run(&["spacecraft.inertia_kg_m2=[1490.0, 974.0, 2016.0]"]);
    let b = baseline();
    for i in 0..3 {
        let (p, p0) = (m.pnt[i][1], b.pnt[i][1]);
        eprintln!("inertia 5 %: pointing p99.73 axis {i}: {p} vs {p0} deg");
        // The mean is exact; the p99.73 comes from a histogram and may not see so small a move.
        assert!(
            m.pnt[i][0] != b.pnt[i][0],
            "axis {i}: the inertia error must act"
        );
        assert!((p / p0 - 1.0).abs() < 0.1, "axis {i}: {p} vs {p0}");
    }
}

/// Closed form for the size: the tachometer quantum q of the wheel momentum adds at most q/2 of
/// momentum error to what the controller reads; through the wheel-momentum feedback that is a
/// torque error far below the gravity gradient, so a 0.002 N m s quantum must act and move the
/// pointing p99.73 by less than 5 %.
#[test]
fn tachometer_quantum_acts_and_stays_benign() {
    let m = run(&["wheels.tach_lsb_nms=0.002"]);
    let b = baseline();
    let mut moved = false;
    for i in 0..3 {
        let (p, p0) = (m.pnt[i][1], b.pnt[i][1]);
        eprintln!("tach 0.002 N m s: pointing p99.73 axis {i}: {p} vs {p0} deg");
        moved |= m.pnt[i][0] != b.pnt[i][0];
        assert!((p / p0 - 1.0).abs() < 0.05, "axis {i}: {p} vs {p0}");
    }
    assert!(moved, "the quantum must act");
}

/// Closed form: an SPS position error δr across the orbit tilts the onboard orbit frame by
/// about δr / r; 50 m per axis is 7e-6 rad = 4e-4° on this orbit, so the knowledge error,
/// measured against the true orbit frame, moves by less than that (bound on the p99.73: 1e-3° for
/// 50 m) — and does move.
#[test]
fn sps_position_noise_moves_knowledge_by_about_dr_over_r() {
    let m = run(&["sps.position_noise_m=50"]);
    let b = baseline();
    let mut moved = false;
    for i in 0..3 {
        let d = (m.est[i][1] - b.est[i][1]).abs();
        eprintln!("SPS 50 m: knowledge p99.73 axis {i} moves by {d} deg");
        moved |= m.est[i][0] != b.est[i][0];
        // 50 m / 7.1e6 m = 7e-6 rad = 4e-4°: a bound of 1e-3° on the p99.73.
        assert!(d < 1e-3, "axis {i}: {d}");
    }
    assert!(moved);
}
