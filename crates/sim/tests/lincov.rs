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

/// The LinCov budget of `scn` on two threads, `runs` asked of every variant.
fn lincov_budget(scn: &scenario::Scenario, runs: usize) -> budget::Budget {
    let opts = budget::BudgetOptions {
        runs,
        headline_runs: runs,
        jobs: 2,
        seed_base: scn.seed,
    };
    lincov::budget::run_budget(scn, &opts).unwrap().0
}

/// (a) Where the truth holds exactly the filter's models — the paper's
/// scenario with the gyro's noise set to the filter's q (ARW² = q_att, RRW²
/// = q_drift), the 2ω0 terms noise-free in both (the truth's ES and DSS
/// noise and LSB are what the filter is told), and the initial error drawn
/// from the filter's P0, the SPS noise-free (an exact onboard orbit frame) — LinCov's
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
            // The onboard orbit frame exact (the filter does not model its error).
            "sps.position_noise_m=0",
            "sps.velocity_noise_m_s=0",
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

/// (b') Closed forms of the windowed indices: a pointing error that is a
/// random walk of density q plus a ramp of rate a, sampled every cycle h,
/// and reached by nothing else. A trailing window of n samples has
/// `RPE = (1/n) Σ_{i=2..n} (i−1) w_i + a h (n−1)/2`, so
/// `Var = q h (n−1)(2n−1)/(6n)`; two block means of n samples L blocks
/// apart differ by `a L n h` with `Var = q h (L n − (n²−1)/(3n))` (the
/// overlap of the n shifted increments' spans). Tolerance 1e-8 relative
/// (the variance is a difference of terms 1000× larger).
#[test]
fn windowed_closed_forms_random_walk_and_ramp() {
    let scn = load(&["scenarios/paper.toml"], &sets(&["duration.orbits=0.5"]));
    let mut m = model::build(&scn).unwrap();
    let (ax, rx) = (model::ATT, model::RATE);
    let q = 1e-12; // rad²/s
    let a = 3e-7; // rad/s
    for s in [ax, rx] {
        for j in 0..m.names.len() {
            for mat in [&mut m.a, &mut m.qc, &mut m.p0] {
                mat[(s, j)] = 0.0;
                mat[(j, s)] = 0.0;
            }
        }
    }
    m.a[(ax, rx)] = 1.0;
    m.qc[(ax, ax)] = q;
    m.x0[ax] = 0.0;
    m.x0[rx] = a;
    let h = scn.fsw.gyro.interval_s;
    let (n1, n2, nb, lag) = (31usize, 305usize, 100usize, 4usize);
    // Every block, the default stride (1 for this lag) and every third block (the PDE
    // sum runs only in the blocks that freeze or read a copy).
    for stride in [1usize, 0, 3] {
        let spec = lincov::windowed::WindowSpec {
            rpe: vec![n1, n2],
            pde_block: nb,
            pde_lag_blocks: lag,
            pde_stride: stride,
            rpe_stride: stride,
            start_cycle: 30_000,
            end_cycle: scn.duration_ns as u64 / scn.gyro.period_ns as u64,
        };
        let pass = lincov::run_model_with(&scn, &m, 0.0, false, Some(spec));
        let close = |got: f64, want: f64, what: &str| {
            assert!(
                (got - want).abs() <= 1e-8 * want.abs(),
                "{what}: LinCov {got:e}, closed form {want:e}"
            );
        };
        for (w, n) in [(0usize, n1), (1, n2)] {
            let nf = n as f64;
            let (mu, sd) = pass.windowed[w][0].mean_sigma();
            close(mu, a * h * (nf - 1.0) / 2.0, &format!("RPE {n} mean"));
            let var = q * h * (nf - 1.0) * (2.0 * nf - 1.0) / (6.0 * nf);
            close(sd * sd, var, &format!("RPE {n} variance"));
            assert!(pass.windowed[w][0].weight() > 10.0);
        }
        let (nf, lf) = (nb as f64, lag as f64);
        let (mu, sd) = pass.windowed[2][0].mean_sigma();
        close(mu, a * lf * nf * h, "PDE mean");
        close(
            sd * sd,
            q * h * (lf * nf - (nf * nf - 1.0) / (3.0 * nf)),
            "PDE variance",
        );
        let pairs = pass.windowed[2][0].weight();
        let blocks = ((scn.duration_ns as f64 * 1e-9 / h - 30_000.0) / nf).floor();
        let f = match stride {
            0 => lincov::windowed::default_stride(lag),
            s => s,
        };
        let want_pairs = ((blocks - lf) / f as f64).ceil();
        assert_eq!(pairs, want_pairs, "PDE pairs, stride {stride}");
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
/// orbits, steady window from 4000 s, the PDE separation a quarter orbit so
/// that it fits), per axis, AKE, APE, RPE over 1 s and 10 s and PDE:
/// LinCov's |μ| + 3σ must lie inside the Monte Carlo's 95 % bootstrap
/// interval over runs, widened by 10 % on each side for LinCov's own
/// linearisation (a 40-run interval is about ±15 %; a LinCov off by a
/// factor of 1.3 fails).
#[test]
fn short_lincov_agrees_with_a_small_monte_carlo_of_the_nonlinear_simulation() {
    let mut scn = load(
        &["scenarios/realistic.toml"],
        &sets(&["duration.orbits=1.5", "budget.pde_separation_orbits=0.25"]),
    );
    scn.budget.windowed = true;
    let n = 40;
    let t0 = std::time::Instant::now();
    let runs = monte_carlo(&scn, n);
    let t_mc = t0.elapsed().as_secs_f64();
    let t0 = std::time::Instant::now();
    let lc = lincov::run(&scn).unwrap();
    let t_lc = t0.elapsed().as_secs_f64();
    eprintln!("MC {n} runs {t_mc:.1} s, LinCov {t_lc:.2} s");
    let mut misses = Vec::new();
    for (ix, name) in [
        (0usize, "knowledge_error_deg"),
        (1, "pointing_error_deg"),
        (2, "relative_performance_error_1s_deg"),
        (3, "relative_performance_error_10s_deg"),
        (4, "performance_drift_error_deg"),
    ] {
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
            if !(v >= ci[0] / 1.1 && v <= ci[1] * 1.1) {
                misses.push(format!(
                    "{name} axis {a}: LinCov {v} outside the MC's interval [{}, {}] ± 10 %",
                    ci[0], ci[1]
                ));
            }
        }
    }
    assert!(misses.is_empty(), "{misses:#?}");
}

/// LinCov warns when the steady window starts inside the controller's
/// handover to the filter (it closes the loop on the filter from the first
/// update): a 1-orbit run's automatic window (2667 s) is inside the
/// 2000–3000 s blend; the paper's 15 orbits (window 40 000 s, blend ends
/// 31 000 s) and a window moved past the blend are not.
#[test]
fn a_window_inside_the_handover_blend_is_warned_of() {
    let short = load(&["scenarios/paper.toml"], &sets(&["duration.orbits=1"]));
    let w = lincov::warnings(&short);
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(
        w[0].contains("2667 s") && w[0].contains("3000 s"),
        "{}",
        w[0]
    );
    let moved = load(
        &["scenarios/paper.toml"],
        &sets(&["duration.orbits=1", "output.steady_state_start_s=3000"]),
    );
    assert!(lincov::warnings(&moved).is_empty());
    let paper = load(&["scenarios/paper.toml"], &[]);
    assert!(lincov::warnings(&paper).is_empty());
}

/// (d') A group below the nominal floor (the gyro's random drift at a
/// third of the paper's value, the only group on): its σ² − σ_floor² is
/// negative, and the handbook's sum takes it off, so that the sum is the
/// all-sources variant (the same model here) on every index and axis. With
/// the difference clamped to 0, the sum stayed at the floor: 13 % above
/// `all_sources` on the pitch RPE over 1 s.
#[test]
fn a_group_below_the_floor_takes_its_share_off_the_handbook_sum() {
    let scn = load(
        &["scenarios/paper.toml"],
        &sets(&["duration.orbits=3", "gyro.random_drift_deg_h_3sigma=0.05"]),
    );
    let b = lincov_budget(&scn, 20);
    // One pass per variant: a row says 1 run (0 for a group not run), not the options' count.
    assert!(b.rows.iter().all(|r| r.runs <= 1));
    let row = |v: &str, ix: &str, axis: &str| {
        b.rows
            .iter()
            .find(|r| r.variant == v && r.index == ix && r.axis == axis)
            .unwrap()
    };
    for ix in b.indices.iter().map(|i| i.id.clone()) {
        for axis in budget::AXES {
            let (floor, all) = (row("nominal", &ix, axis), row("all_sources", &ix, axis));
            let sum = row("sum_of_groups", &ix, axis);
            assert!(
                (sum.mixed.sigma / all.mixed.sigma - 1.0).abs() < 1e-12,
                "{ix} {axis}: sum σ {} against all_sources {}",
                sum.mixed.sigma,
                all.mixed.sigma
            );
            if ix == "RPE_1s" && axis == "pitch_y" {
                assert!(
                    all.mixed.sigma < 0.95 * floor.mixed.sigma,
                    "below the floor"
                );
            }
        }
    }
}

/// (d) The budget's sensitivities (from the rows, by linearity) against a
/// finite difference of LinCov itself: the realistic scenario over one
/// orbit, the earth sensor's mounting and bias (the group
/// `es_mount_bias`, LinCov's `es_*_bias` states) scaled by 1.1 and 1/1.1 in
/// the all-sources model (mean × k, covariance row × k, variance × k²), the
/// central difference of each AKE and APE index in ln k against
/// `d_index_d_ln_size_deg`. Tolerance 2 % of the derivative (the central
/// difference's own error is ~(ln 1.1)² of the curvature) plus 1e-7°; a
/// derivative taken from σ_g instead of σ_g² fails by 2× or more.
#[test]
fn sensitivities_agree_with_a_finite_difference_of_lincov() {
    let scn = load(&["scenarios/realistic.toml"], &sets(&["duration.orbits=1"]));
    let b = lincov_budget(&scn, 1);
    let m0 = model::build(&scn).unwrap();
    let index_at = |k: f64| -> [[f64; 3]; 2] {
        let mut m = m0.clone();
        for name in ["es_roll_bias", "es_pitch_bias"] {
            let i = m.names.iter().position(|n| n == name).unwrap();
            m.x0[i] *= k;
            for j in 0..m.names.len() {
                if j != i {
                    m.p0[(i, j)] *= k;
                    m.p0[(j, i)] *= k;
                }
            }
            m.p0[(i, i)] *= k * k;
        }
        let pass = lincov::run_model(&scn, &m, 0.0, false);
        [0, 1].map(|q| {
            [0, 1, 2].map(|a| {
                let (mu, sd) = pass.acc[q][a].mean_sigma();
                (mu.abs() + 3.0 * sd) / DEG
            })
        })
    };
    let k = 1.1f64;
    let (hi, lo) = (index_at(k), index_at(1.0 / k));
    for (q, ix) in ["AKE", "APE"].iter().enumerate() {
        for (a, axis) in budget::AXES.iter().enumerate() {
            let fd = (hi[q][a] - lo[q][a]) / (2.0 * k.ln());
            let s = b
                .sensitivities
                .iter()
                .find(|s| s.group == "es_mount_bias" && s.index == *ix && s.axis == *axis)
                .unwrap();
            eprintln!(
                "{ix} {axis}: sensitivity {:.6e} deg (elasticity {:.4}), finite difference {fd:.6e}",
                s.d_index_d_ln_size_deg, s.elasticity
            );
            assert!(
                (s.d_index_d_ln_size_deg - fd).abs() <= 0.02 * fd.abs() + 1e-7,
                "{ix} {axis}: sensitivity {} against the finite difference {fd}",
                s.d_index_d_ln_size_deg
            );
        }
    }
}

/// (e) The oracle is the full nonlinear simulation (its SPS receiver, the
/// onboard fix blend and orbit frame, the closed loop): with a 0.3 m/s SPS
/// velocity noise the onboard orbit frame's yaw error (the cross-track
/// velocity tilts ĥ about r̂) is what moves the yaw, and LinCov's yaw drift
/// rate (RMS over the steady window, `√(μ² + σ²)`) matches two runs' within
/// 10 % (measured: runs 1.27e-5 deg/s, LinCov 1.26e-5). Without the frame
/// error in the model (the same scenario's LinCov with the SPS noise-free)
/// it is below half the runs' (measured 5.1e-6): the check fails when the term is
/// left out.
#[test]
fn val_monte_carlo_yaw_rate_from_the_onboard_orbit_frame_error() {
    use nadir_sim::metrics::summary::summarize;
    use nadir_sim::run::{self as runner, Flow};
    let set = ["duration.orbits=3", "sps.velocity_noise_m_s=0.3"];
    let scn = load(&["scenarios/paper.toml"], &sets(&set));
    let mut ms = 0.0;
    for seed in [1u64, 2] {
        let mut s = scn.clone();
        s.seed = seed;
        let r = runner::run(&s, false, &mut |_| Flow::Continue(())).unwrap();
        let st = summarize(&s, &r, None).metrics.drift_rate_deg_s;
        ms += st.axes()[2].rms.powi(2) / 2.0;
    }
    let runs = ms.sqrt();
    let yaw_rms = |scn: &scenario::Scenario| {
        let lc = lincov::run(scn).unwrap();
        let (_, ax) = lc
            .steady
            .iter()
            .find(|(n, _)| n == "drift_rate_deg_s")
            .unwrap();
        ax[2].mean.hypot(ax[2].sigma)
    };
    let lc = yaw_rms(&scn);
    eprintln!("yaw drift rate RMS: runs {runs:e}, LinCov {lc:e} deg/s");
    assert!(
        (lc / runs - 1.0).abs() < 0.10,
        "runs {runs:e}, LinCov {lc:e}"
    );
    let off = [
        "duration.orbits=3",
        "sps.velocity_noise_m_s=0",
        "sps.position_noise_m=0",
    ];
    let without = yaw_rms(&load(&["scenarios/paper.toml"], &sets(&off)));
    eprintln!("LinCov without the frame error {without:e} deg/s");
    assert!(without < 0.5 * runs, "without the frame error {without:e}");
}

/// (f) The budget's window-only pass (the plant left out before the window
/// until it has settled, `engine::plant_split`) gives the whole pass's
/// statistics: every index and axis within 1e-6 of σ (measured worst
/// 2.2e-11), on the realistic scenario (ES sources, the orbit-frame error,
/// 1.5 orbits; the plant joins at 3098 s, 902 s before the window); and the two-thread
/// pass equals the serial one bit for bit.
#[test]
fn window_only_pass_equals_the_whole_pass() {
    let scn = load(
        &["scenarios/realistic.toml"],
        &sets(&["duration.orbits=1.5"]),
    );
    let (_, full) = lincov::run_pass(&scn, 0.0, false).unwrap();
    let (_, part) = lincov::run_pass(&scn, 0.0, true).unwrap();
    let from = part
        .plant_from_s
        .expect("the plant joins before the window");
    assert!(
        from > 0.0 && from < scn.steady_state_start_ns as f64 * 1e-9,
        "{from}"
    );
    assert!(full.plant_from_s.is_none());
    let mut worst = 0.0f64;
    let pairs = full.acc[..2]
        .iter()
        .zip(&part.acc[..2])
        .chain(full.windowed.iter().zip(&part.windowed));
    for (a, b) in pairs {
        for ax in 0..3 {
            assert_eq!(a[ax].weight(), b[ax].weight());
            if a[ax].weight() == 0.0 {
                continue; // the PDE's separation (an orbit) does not fit in 1.5 orbits
            }
            let ((ma, sa), (mb, sb)) = (a[ax].mean_sigma(), b[ax].mean_sigma());
            let d = ((ma - mb).abs() + (sa - sb).abs()) / sa;
            worst = worst.max(d);
            assert!(
                d < 1e-6,
                "axis {ax}: whole ({ma:e}, {sa:e}), window-only ({mb:e}, {sb:e})"
            );
        }
    }
    eprintln!("worst |Δμ| + |Δσ| over σ: {worst:e}; the plant from {from} s");
    // The two-thread pass (the roll–yaw block beside the others, the gains streamed) is the
    // serial one (`compare_p` runs every block on one thread) bit for bit.
    let m = model::build(&scn).unwrap();
    let o = lincov::pass_options(&scn, 0.0, false, Some(lincov::window_spec(&scn)));
    let threaded = lincov::run_model_opts(
        &scn,
        &m,
        &engine::PassOptions {
            window_only: true,
            ..o.clone()
        },
    );
    let serial = lincov::run_model_opts(
        &scn,
        &m,
        &engine::PassOptions {
            window_only: true,
            compare_p: true,
            ..o
        },
    );
    for (a, b) in threaded
        .acc
        .iter()
        .chain(&threaded.windowed)
        .zip(serial.acc.iter().chain(&serial.windowed))
    {
        for ax in 0..3 {
            let bits = |x: (f64, f64)| (x.0.to_bits(), x.1.to_bits());
            assert_eq!(
                bits(a[ax].mean_sigma()),
                bits(b[ax].mean_sigma()),
                "axis {ax}"
            );
        }
    }
}

/// (g) The orbit-frame error's variance is the blend's `k/(2 − k)` times the
/// noise's E[σ²] over its dispersion (the frame error is linear in the noise):
/// the realistic scenario's uniform [0.05, 0.2] m/s velocity noise.
#[test]
fn orbit_frame_error_variance_from_the_dispersed_sps_noise() {
    let scn = load(&["scenarios/realistic.toml"], &[]);
    let m = model::build(&scn).unwrap();
    let z = m.frame_error[2].expect("a yaw frame-error state");
    let k = scn.fsw.orbit.fix_blend_gain;
    let (lo, hi) = (0.05f64, 0.2f64);
    let e_s2 = (lo * lo + lo * hi + hi * hi) / 3.0;
    let v2 = 3.986_004_418e14 / scn.orbit.elements.a_m;
    let want = k / (2.0 - k) * e_s2 / v2;
    assert!(
        (m.p0[(z, z)] / want - 1.0).abs() < 1e-12,
        "{:e} against {want:e}",
        m.p0[(z, z)]
    );
}
