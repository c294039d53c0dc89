//! The cost estimate and its guard (crates/sim/src/run/cost.rs). Oracle: the
//! event counts in closed form (duration / period) and the guard's limits;
//! the calibration against measured loop times is in docs/performance.md.

use nadir_sim::run::cost::{self, Guard, Shape};
use nadir_sim::scenario;

fn run_shape() -> Shape {
    Shape {
        runs: 1,
        jobs: 1,
        cores: 2,
        twin: true,
        timeseries: true,
        parquet: false,
        figures: true,
    }
}

#[test]
fn the_default_run_is_estimated_near_its_measured_cost_and_passes_the_guard() {
    let scn = scenario::build(None, &[]).unwrap();
    let c = cost::estimate(&scn, run_shape());
    // 91 213.935 s / 32.768 ms.
    assert!((c.cycles_per_run - 2_783_628.0).abs() < 2.0, "{c:?}");
    // Measured: 0.65 s loop, 28 MB peak (docs/performance.md); the
    // estimate is an order of magnitude, within 3x here.
    assert!((0.3..2.0).contains(&c.seconds), "{c:?}");
    assert!((20e6..100e6).contains(&c.memory_bytes), "{c:?}");
    assert!(Guard::default().check(&c).is_ok());
}

#[test]
fn the_estimate_scales_with_duration_period_and_runs() {
    let base = scenario::build(None, &[]).unwrap();
    let one = cost::run_seconds(&base, false);
    let double = scenario::build(None, &["duration.orbits=30".into()]).unwrap();
    let r = cost::run_seconds(&double, false) / one;
    assert!((r - 2.0).abs() < 0.01, "{r}");
    let fast = scenario::build(None, &["gyro.period_ms=3.2768".into()]).unwrap();
    let r = cost::run_seconds(&fast, false) / one;
    assert!((8.0..10.5).contains(&r), "{r}");
    let mc = |runs, jobs| {
        cost::estimate(
            &base,
            Shape {
                runs,
                jobs,
                cores: 2,
                twin: false,
                timeseries: false,
                parquet: false,
                figures: false,
            },
        )
        .seconds
    };
    assert!((mc(100, 2) / mc(50, 2) - 2.0).abs() < 1e-9);
    assert!((mc(100, 1) / mc(100, 2) - 2.0).abs() < 1e-9);
    // More threads than cores do not help.
    assert!((mc(100, 8) / mc(100, 2) - 1.0).abs() < 1e-9);
}

#[test]
fn the_guard_refuses_the_issues_reproductions_with_the_estimate_in_words() {
    let g = Guard::default();
    let hang = scenario::build(None, &["gyro.period_ms=1e-6".into()]).unwrap();
    let e = g.check(&cost::estimate(&hang, run_shape())).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("years") || msg.contains("days"), "{msg}");
    assert!(msg.contains("--yes"), "{msg}");
    let high = scenario::build(
        None,
        &[
            "orbit.semi_major_axis_km=100000".into(),
            "orbit.nodal_period_s=314700".into(),
            "duration.orbits=1000".into(),
        ],
    )
    .unwrap();
    let c = cost::estimate(&high, run_shape());
    assert!((1500.0..6000.0).contains(&c.seconds), "{c:?}"); // about 35 min measured
    assert!(g.check(&c).is_err());
    // Disk alone: a 1-cycle output interval over 150 orbits.
    let rows = scenario::build(
        None,
        &[
            "duration.orbits=150".into(),
            "output.interval_s=0.032768".into(),
        ],
    )
    .unwrap();
    let c = cost::estimate(&rows, run_shape());
    let e = g.check(&c).unwrap_err().to_string();
    assert!(e.contains("on disk"), "{e}");
    // Words.
    assert_eq!(cost::Duration(42.0).to_string(), "42 s");
    assert_eq!(cost::Duration(37.0 * 60.0).to_string(), "37 min");
    assert_eq!(cost::Bytes(28.1e6).to_string(), "28.1 MB");
}
