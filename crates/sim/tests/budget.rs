//! `nadir budget`: the machinery adds nothing (truth = knowledge, no
//! dispersions: every group contributes exactly 0 and the all-sources
//! variant is the default run), a source moves the index it should by its
//! closed form, and the handbook's sum is what its rows say.

use nadir_sim::budget::{run_budget, Budget, BudgetOptions, Row};
use nadir_sim::metrics::summary::summarize;
use nadir_sim::run::{self as runner, ground, Flow};
use nadir_sim::scenario;

fn budget(text: &str, runs: usize) -> (nadir_sim::scenario::Scenario, Budget) {
    let s = scenario::build(Some((text, "t.toml")), &[]).unwrap();
    let s = ground::prepare(&s).unwrap();
    let opts = BudgetOptions {
        runs,
        headline_runs: runs,
        jobs: 2,
        seed_base: s.seed,
    };
    let b = run_budget(&s, &opts, &|_| {}, &|| false).unwrap();
    (s, b)
}

fn row<'a>(b: &'a Budget, variant: &str, index: &str, axis: &str) -> &'a Row {
    b.rows
        .iter()
        .find(|r| r.variant == variant && r.index == index && r.axis == axis)
        .unwrap_or_else(|| panic!("no row {variant} {index} {axis}"))
}

#[test]
fn with_truth_equal_to_knowledge_the_budget_is_the_default_run() {
    let (s, b) = budget("[duration]\norbits = 1.0\n", 1);
    assert!(
        b.groups.iter().all(|g| !g.run),
        "no group differs from nominal"
    );
    assert_eq!(b.runs_made, 2, "nominal and all-sources only");
    // The single run's p99.73 is the default run's, bit for bit.
    let r = runner::run(&s, false, &mut |_| Flow::Continue(())).unwrap();
    let sum = summarize(&s, &r, None);
    let m = &sum.metrics;
    for (index, stats) in [
        ("AKE", &m.estimation_error_deg),
        ("APE", &m.pointing_error_deg),
    ] {
        for (axis, st) in ["roll_x", "pitch_y", "yaw_z"].iter().zip(stats.axes()) {
            let all = row(&b, "all_sources", index, axis);
            assert_eq!(
                all.mixed.ensemble_p9973_max,
                Some(st.p9973_abs),
                "{index} {axis}"
            );
            assert_eq!(all.mixed.mean, st.mean);
            let nominal = row(&b, "nominal", index, axis);
            assert_eq!(nominal.mixed, all.mixed);
            for g in &b.groups {
                assert_eq!(
                    row(&b, g.id, index, axis).contribution,
                    Some([0.0, 0.0, 0.0])
                );
            }
        }
    }
}

/// Nothing observes an earth-sensor roll bias: it goes into the roll
/// knowledge error one to one (closed form: mean error = −bias, as the
/// filter aligns the body to the biased horizon).
#[test]
fn es_roll_bias_goes_one_to_one_into_roll_knowledge() {
    let (_, b) = budget(
        "[duration]\norbits = 2.0\n[earth_sensor.roll]\nbias_deg = 0.05\n",
        3,
    );
    let g: Vec<&str> = b.groups.iter().filter(|g| g.run).map(|g| g.id).collect();
    assert_eq!(g, ["es_mount_bias"]);
    let c = row(&b, "es_mount_bias", "AKE", "roll_x")
        .contribution
        .unwrap();
    assert!(
        (c[0].abs() - 0.05).abs() < 0.0025,
        "mean contribution {}",
        c[0]
    );
    // It is a bias: its σ contribution is small beside its mean.
    assert!(c[1] < 0.2 * c[0].abs(), "{c:?}");
    // Pitch barely moves.
    let p = row(&b, "es_mount_bias", "AKE", "pitch_y")
        .contribution
        .unwrap();
    assert!(p[2] < 0.005, "{p:?}");
}

/// The sum row is the handbook's rule applied to the rows: means added,
/// variances added (each group's σ² − σ_floor² with its sign), |μ| + 3σ.
#[test]
fn the_sum_of_groups_is_the_handbook_rule_over_the_rows() {
    let text = "[duration]\norbits = 1.0\n[earth_sensor.pitch]\nbias_deg = 0.02\n\
                [spacecraft]\ninertia_kg_m2 = [1490.0, 980.0, 1980.0]\n";
    let (_, b) = budget(text, 3);
    for axis in ["roll_x", "pitch_y", "yaw_z"] {
        let nominal = &row(&b, "nominal", "APE", axis).mixed;
        let (mut m, mut v) = (nominal.mean, nominal.sigma.powi(2));
        for g in &b.groups {
            let r = row(&b, g.id, "APE", axis);
            m += r.contribution.unwrap()[0];
            v += r.mixed.sigma.powi(2) - nominal.sigma.powi(2);
        }
        let s = &row(&b, "sum_of_groups", "APE", axis).mixed;
        assert!((s.mean - m).abs() < 1e-15 && (s.sigma - v.sqrt()).abs() < 1e-15);
        assert!((s.index_9973 - (m.abs() + 3.0 * v.sqrt())).abs() < 1e-15);
        // Here the two sources are independent, so the sum is close to the all-on run.
        let all = &row(&b, "all_sources", "APE", axis).mixed;
        assert!(
            (s.index_9973 / all.index_9973 - 1.0).abs() < 0.15,
            "{axis}: {} vs {}",
            s.index_9973,
            all.index_9973
        );
    }
}

/// A claim more than 5x better than the paper's bound is flagged as a
/// discrepancy to explain; the factor is the bound over our number.
#[test]
fn claims_flag_results_five_times_better_than_the_paper() {
    let s = scenario::build(Some(("[duration]\norbits = 1.0\n", "t.toml")), &[]).unwrap();
    let r = runner::run(&s, false, &mut |_| Flow::Continue(())).unwrap();
    let sum = summarize(&s, &r, None);
    let c = &sum.claims[0];
    assert!(c.claim.starts_with("estimation error, roll"));
    let f = c.better_than_paper_factor.unwrap();
    assert!((f - 0.02 / c.nadir_value).abs() < 1e-12 * f);
    assert_eq!(c.discrepancy, f > 5.0);
    assert!(
        sum.claims.iter().any(|c| c.discrepancy),
        "the paper's world is idealised"
    );
    // With a 0.05 deg roll bias, roll is worse than the paper: no flag, a FAIL.
    let s = scenario::build(
        Some((
            "[duration]\norbits = 1.0\n[earth_sensor.roll]\nbias_deg = 0.05\n",
            "t.toml",
        )),
        &[],
    )
    .unwrap();
    let r = runner::run(&s, false, &mut |_| Flow::Continue(())).unwrap();
    let c = &summarize(&s, &r, None).claims[0];
    assert!(!c.pass && !c.discrepancy && c.better_than_paper_factor.unwrap() < 1.0);
}
