//! LinCov (docs/model.md#lincov) against the flight software's own
//! covariance, a closed form, and a Monte Carlo of the full nonlinear
//! simulation.

use nadir_fsw::kf::idx;
use nadir_sim::budget::{self, RunIndex};
use nadir_sim::lincov::{self, engine, model};
use nadir_sim::scenario;

fn load(files: &[&str], set: &[String]) -> scenario::Scenario {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../");
    let paths: Vec<std::path::PathBuf> =
        files.iter().map(|f| format!("{root}{f}").into()).collect();
    let s = scenario::load_layers(&paths, set).expect("scenario");
    nadir_sim::run::ground::prepare(&s).expect("ground")
}

fn sets(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

const DEG: f64 = std::f64::consts::PI / 180.0;

/// (a) Where the truth holds exactly the filter's models — the paper's
/// scenario with the gyro's noise set to the filter's q (ARW² = q_att, RRW²
/// = q_drift), the 2ω0 terms noise-free in both (the truth's ES and DSS
/// noise and LSB are what the filter is told), and the initial error drawn
/// from the filter's P0 — LinCov's
/// filter-error block is the flight software's own P over three orbits
/// (every minute, 3 DSS passes). Tolerance: 1e-6 of √(P_ii P_jj) per entry
/// (measured worst 3.7e-8): the flight software's Q is its Van Loan sum
/// truncated after Δt³ (documented accurate to O(ω0Δt) relative on its
/// small cross terms), LinCov's the exact exponential.
#[test]
fn filter_block_equals_the_flight_softwares_p_where_truth_equals_knowledge() {
    let base = load(&["scenarios/paper.toml"], &[]);
    let q = base.fsw.filter.noise;
    let arw = q.att_rad2_s.sqrt() / DEG * 60.0; // deg/√h
    let rrw = q.drift_rad2_s3.sqrt() / DEG * 3600.0 * 60.0; // deg/h/√h
    let scn = load(
        &["scenarios/paper.toml"],
        &sets(&[
            "gyro.random_drift_model=\"farrenkopf\"",
            &format!("gyro.arw_deg_sqrt_h={arw}"),
            &format!("gyro.rrw_deg_h_sqrt_h={rrw}"),
            "gyro.bias_gm_sigma_deg_h=0",
            "filter.q_es_sys_rad2_s3=0",
            "duration.orbits=3",
        ]),
    );
    let mut m = model::build(&scn).unwrap();
    for i in 0..idx::N {
        for j in 0..m.names.len() {
            m.p0[(i, j)] = 0.0;
            m.p0[(j, i)] = 0.0;
        }
        let s = scn.fsw.filter.p0_sigma[i];
        m.p0[(i, i)] = s * s;
    }
    let pass = lincov::run_model(&scn, &m, 60.0, true);
    assert!(pass.p_compare.len() > 250, "{}", pass.p_compare.len());
    let mut worst = 0.0f64;
    for (t, p_fsw, p_lc) in &pass.p_compare {
        for i in 0..idx::N {
            for j in 0..idx::N {
                let scale = (p_fsw[(i, i)] * p_fsw[(j, j)]).sqrt();
                let d = (p_fsw[(i, j)] - p_lc[(i, j)]).abs() / scale;
                assert!(
                    d < 1e-6,
                    "t = {t} s, P[{}][{}]: flight software {:e}, LinCov {:e}",
                    idx::NAMES[i],
                    idx::NAMES[j],
                    p_fsw[(i, j)],
                    p_lc[(i, j)]
                );
                worst = worst.max(d);
            }
        }
    }
    eprintln!("worst |ΔP_ij| / √(P_ii P_jj) = {worst:e}");
}

/// (b) Closed forms of the truth model's discretisation: with only the
/// gyro's angle random walk the knowledge-error variance grows as q t
/// (exactly; the orbit-rate rotation mixes roll and yaw, whose densities
/// are equal), and a Gauss–Markov drift's variance relaxes as
/// σ²(1 − e^{−2t/τ}) from zero. Tolerance 1e-9 relative (rounding).
#[test]
fn closed_forms_angle_random_walk_and_gauss_markov() {
    let arw_deg_sqrt_h = 0.003;
    let scn = load(
        &["scenarios/paper.toml"],
        &sets(&[
            "gyro.random_drift_model=\"farrenkopf\"",
            &format!("gyro.arw_deg_sqrt_h={arw_deg_sqrt_h}"),
            "gyro.rrw_deg_h_sqrt_h=0",
            "gyro.bias_gm_sigma_deg_h=0",
        ]),
    );
    let m = model::build(&scn).unwrap();
    let q = (arw_deg_sqrt_h * DEG / 60.0).powi(2);
    for t in [10.0, 1000.0, 6000.0] {
        let (_, qd) = engine::discretise(&m.a, &m.qc, t);
        for k in 0..3 {
            let rel = (qd[(k, k)] - q * t).abs() / (q * t);
            assert!(
                rel < 1e-9,
                "axis {k}, t = {t}: {:e} vs {:e}",
                qd[(k, k)],
                q * t
            );
        }
    }
    let (sigma_deg_h, tau_h) = (0.05, 10.0);
    let scn = load(
        &["scenarios/paper.toml"],
        &sets(&[
            "gyro.random_drift_model=\"farrenkopf\"",
            "gyro.arw_deg_sqrt_h=0",
            "gyro.rrw_deg_h_sqrt_h=0",
            &format!("gyro.bias_gm_sigma_deg_h={sigma_deg_h}"),
            &format!("gyro.bias_gm_tau_h={tau_h}"),
        ]),
    );
    let m = model::build(&scn).unwrap();
    let i = m.names.iter().position(|n| n == "gyro_gm_drift_x").unwrap();
    let (s2, tau) = ((sigma_deg_h * DEG / 3600.0).powi(2), tau_h * 3600.0);
    for t in [100.0, 36_000.0, 200_000.0] {
        let (_, qd) = engine::discretise(&m.a, &m.qc, t);
        let want = s2 * (1.0 - (-2.0 * t / tau).exp());
        assert!((qd[(i, i)] - want).abs() < 1e-9 * want, "t = {t}");
    }
}

/// The Monte Carlo side of (c): `n` runs of `scn` (seeds `seed + i`) on two
/// threads, each the budget's own run of the full nonlinear simulation.
fn monte_carlo(scn: &scenario::Scenario, n: usize) -> Vec<Vec<[RunIndex; 3]>> {
    let out = std::sync::Mutex::new(vec![Vec::new(); n]);
    let next = std::sync::atomic::AtomicUsize::new(0);
    std::thread::scope(|s| {
        for _ in 0..2 {
            s.spawn(|| loop {
                let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                if i >= n {
                    break;
                }
                let r = budget::run_indices(scn, scn.seed + i as u64, &|| false).unwrap();
                out.lock().unwrap()[i] = r;
            });
        }
    });
    out.into_inner().unwrap()
}

/// (c) A short LinCov against a small Monte Carlo of the full nonlinear
/// closed loop (the realistic scenario's sources and dispersions, 1.5
/// orbits, steady window from 4000 s), per axis, AKE and APE: LinCov's
/// |μ| + 3σ must lie inside the Monte Carlo's 95 % bootstrap interval over
/// runs, widened by 10 % on each side for LinCov's own linearisation (a
/// 40-run interval is about ±15 %; a LinCov off by a factor of 1.3 fails).
#[test]
fn short_lincov_agrees_with_a_small_monte_carlo_of_the_nonlinear_simulation() {
    let scn = load(
        &["scenarios/realistic.toml"],
        &sets(&["duration.orbits=1.5"]),
    );
    let n = 40;
    let t0 = std::time::Instant::now();
    let runs = monte_carlo(&scn, n);
    let t_mc = t0.elapsed().as_secs_f64();
    let t0 = std::time::Instant::now();
    let lc = lincov::run(&scn).unwrap();
    let t_lc = t0.elapsed().as_secs_f64();
    eprintln!("MC {n} runs {t_mc:.1} s, LinCov {t_lc:.2} s");
    for (ix, name) in [(0usize, "knowledge_error_deg"), (1, "pointing_error_deg")] {
        let (_, lin) = lc.steady.iter().find(|(k, _)| k == name).unwrap();
        for a in 0..3 {
            let per: Vec<RunIndex> = runs.iter().map(|r| r[ix][a]).collect();
            let mc = budget::mixed(&per, scn.seed, &format!("lincov-test/{name}/{a}"));
            let ci = mc.index_9973_ci95.unwrap();
            let v = lin[a].index_9973;
            eprintln!(
                "{name} axis {a}: LinCov {v:.5} (σ {:.5}), MC {:.5} [{:.5}, {:.5}] (σ {:.5})",
                lin[a].sigma, mc.index_9973, ci[0], ci[1], mc.sigma
            );
            assert!(
                v >= ci[0] / 1.1 && v <= ci[1] * 1.1,
                "{name} axis {a}: LinCov {v} outside the MC's interval [{}, {}] ± 10 %",
                ci[0],
                ci[1]
            );
        }
    }
}
