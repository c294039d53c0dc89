//! The fault scenarios of `scenarios/faults/` (docs/model.md#faults and #intrusion), each run
//! shortened (one to two orbits, the fault moved into the run where needed): what the truth
//! fault did, seen on the bus the flight software was given (`run_observed`), and what the
//! flight software did where it already copes. Without FDIR: these are the baseline.

use nadir_interfaces::{EarthSensorOutput, FswInputs};
use nadir_sim::run as runner;
use nadir_sim::scenario::{self, Scenario};
use nadir_truth::sensors::conical::scan_geometry;
use nadir_truth::sensors::intrusion::{bodies_seen, in_strip, Body, IntrusionConfig};
use nadir_truth::world::World;

const DEG: f64 = 180.0 / std::f64::consts::PI;
const SCN: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/");

/// The paper's scenario with `file` (under `scenarios/faults/`) over it, and `sets`.
fn load(file: &str, sets: &[&str]) -> Scenario {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    scenario::load_layers(
        &[format!("{SCN}paper.toml"), format!("{SCN}faults/{file}")],
        &sets,
    )
    .unwrap_or_else(|e| panic!("{file}: {e}"))
}

/// A run of `scn`, calling `f` with every cycle's bus inputs and telemetry.
fn observe(
    scn: &Scenario,
    mut f: impl FnMut(&FswInputs, &nadir_fsw::Telemetry),
) -> runner::RunResult {
    runner::run_observed(scn, false, &mut runner::quiet, &mut |i, o| {
        f(i, &o.telemetry)
    })
    .expect("run")
}

/// Per head: (messages, valid messages) of the conical sensor over the run, and the first
/// message's chords.
fn head_counts(
    scn: &Scenario,
) -> (
    [(u32, u32); 2],
    runner::RunResult,
    Option<EarthSensorOutput>,
) {
    let mut n = [(0u32, 0u32); 2];
    let mut first = None;
    let r = observe(scn, |i, _| {
        if let Some(EarthSensorOutput::Chords(c)) = i.earth_sensor {
            first.get_or_insert(EarthSensorOutput::Chords(c));
            for (k, h) in c.heads.iter().enumerate() {
                n[k].0 += 1;
                n[k].1 += h.valid as u32;
            }
        }
    });
    (n, r, first)
}

/// Whether `body` is in head `head`'s strip at t = 0 of `scn` (closed form of
/// `nadir_truth::sensors::intrusion` on the truth world's first snapshot).
fn in_strip_at_start(scn: &Scenario, body: Body, head: usize) -> bool {
    let mut w = World::new(&scn.world).unwrap();
    w.update_environment();
    let s = w.snapshot();
    let cfg = IntrusionConfig {
        sun: true,
        moon: true,
        ..scn.earth_sensor.intrusion
    };
    let jd = nadir_truth::time::jd_tt(&scn.world.epoch);
    let moon = nadir_truth::moon::moon_position_eci_m(jd);
    let es = scn.conical_earth_sensor.unwrap_or_default();
    let rh = nadir_geometry::consts::R_EARTH_M + es.horizon.height_m;
    let b = bodies_seen(
        &cfg,
        &s.r_eci_m,
        Some(s.sun_dir_eci * s.sun_dist_m),
        Some(moon),
        rh,
    );
    let k = if body == Body::Sun { 0 } else { 1 };
    let g = scan_geometry(&es, head, &s.q_body_from_eci);
    b[k].is_some_and(|x| in_strip(&g, &x.dir_eci, x.strip_half_width_rad).is_some())
}

fn counters(r: &runner::RunResult) -> String {
    let m = &r.metrics;
    let est = m.estimation_error().stats(DEG, "");
    let a = est.axes();
    format!(
        "ES updates {} gated {}, DSS updates {} gated {}, est. error p99.73 {:.4}/{:.4}/{:.4} deg",
        m.es_updates,
        m.es_gated,
        m.dss_updates,
        m.dss_gated,
        a[0].p9973_abs,
        a[1].p9973_abs,
        a[2].p9973_abs
    )
}

#[test]
fn no_faults_section_builds_no_injector_and_an_empty_one_changes_nothing() {
    let paper = scenario::build(None, &[]).unwrap();
    assert!(paper.faults.is_empty() && !paper.earth_sensor.intrusion.enabled());
    let empty = scenario::build(Some(("[faults]\n", "empty")), &[]).unwrap();
    assert_eq!(paper.truth_fingerprint(), empty.truth_fingerprint());
}

/// The Sun is 45° from head 1's scan axis at the listed epoch: in its strip from t = 0; with
/// the default response the head is flagged invalid whenever the Sun is above the horizon,
/// head 0 is not, and the flight software flies on head 0 (its ES updates continue).
#[test]
fn es_sun_intrusion_flags_head_1_while_the_sun_is_in_its_strip() {
    let scn = load("es_sun_intrusion.toml", &["duration.orbits=1"]);
    assert!(in_strip_at_start(&scn, Body::Sun, 1));
    assert!(!in_strip_at_start(&scn, Body::Sun, 0));
    let (n, r, _) = head_counts(&scn);
    let off = load(
        "es_sun_intrusion.toml",
        &["duration.orbits=1", "earth_sensor.intrusion.sun=false"],
    );
    let (n_off, _, _) = head_counts(&off);
    eprintln!(
        "Sun intrusion, 1 orbit: heads (msgs, valid) {n:?}, without: {n_off:?}; {}",
        counters(&r)
    );
    assert_eq!(n[0].1, n[0].0, "head 0 untouched");
    assert_eq!(n_off[1].1, n_off[1].0);
    // In the strip whenever the Sun is above the horizon: 72 % of the time (the
    // intrusion_epochs listing: 65 449 s of 91 214 s; closed form for a beta angle of 45°
    // and ρ = 63°: occulted while |u| < acos(cos ρ / cos β) = 50°, 28 % of the orbit).
    let frac = 1.0 - n[1].1 as f64 / n[1].0 as f64;
    assert!(
        (0.68..0.76).contains(&frac),
        "head 1 invalid fraction {frac}"
    );
    assert!(r.metrics.es_updates > 20_000);
}

/// The Moon in head 1's strip at the listed epoch: a spurious crossing widens head 1's chord
/// at the very first sample (same truth as the run without intrusion), head 0's is the same.
#[test]
fn es_moon_intrusion_widens_head_1s_chord() {
    let scn = load("es_moon_intrusion.toml", &["duration.orbits=1"]);
    assert!(in_strip_at_start(&scn, Body::Moon, 1));
    let (_, r, first) = head_counts(&scn);
    let off = load(
        "es_moon_intrusion.toml",
        &["duration.orbits=1", "earth_sensor.intrusion.moon=false"],
    );
    let (_, _, first_off) = head_counts(&off);
    let (Some(EarthSensorOutput::Chords(a)), Some(EarthSensorOutput::Chords(b))) =
        (first, first_off)
    else {
        panic!("conical messages expected")
    };
    let dw = (a.heads[1].width_rad - b.heads[1].width_rad) * DEG;
    eprintln!(
        "Moon intrusion: head 1 chord {:.3}° → {:.3}° (+{dw:.3}°); {}",
        b.heads[1].width_rad * DEG,
        a.heads[1].width_rad * DEG,
        counters(&r)
    );
    assert!(dw > 1.0, "{dw}");
    assert_eq!(a.heads[0], b.heads[0]);
    assert!(a.heads[1].valid);
    // The flight software's NIS gate rejects part of them.
    // FDIR holds the disagreeing samples and isolates head 1 (tests/fdir.rs), so none is gated.
    assert!(r.metrics.es_gated == 0);
}

/// The parametric equivalent: while the Moon is in a strip the sample carries exactly
/// `parametric_error_deg` more than without (same noise streams, same truth at t = 0).
#[test]
fn es_intrusion_parametric_adds_the_configured_error() {
    let first = |scn: &Scenario| {
        let mut m = None;
        observe(scn, |i, _| {
            if let Some(EarthSensorOutput::Angles(a)) = i.earth_sensor {
                m.get_or_insert(a);
            }
        });
        m.unwrap()
    };
    let sets = ["duration.orbits=0.2"];
    let a = first(&load("es_intrusion_parametric.toml", &sets));
    let b = first(&load(
        "es_intrusion_parametric.toml",
        &[sets[0], "earth_sensor.intrusion.moon=false"],
    ));
    let d = [
        (a.roll_rad - b.roll_rad) * DEG,
        (a.pitch_rad - b.pitch_rad) * DEG,
    ];
    eprintln!("parametric intrusion at t = 0: error {d:?} deg");
    assert!(
        (d[0] - 0.5).abs() < 1e-9 && (d[1] - 1.0).abs() < 1e-9,
        "{d:?}"
    );
    assert!(a.valid);
}

/// Head 1 dead from t₀: every head-1 message from t₀ on is invalid, none before; head 0 is
/// untouched and the flight software keeps updating from it.
#[test]
fn es_head_failed_invalidates_head_1_from_its_failure_time() {
    let t0 = 3000.0;
    let scn = load(
        "es_head_failed.toml",
        &[
            "duration.orbits=1",
            &format!("faults.es_head_failed.t_s={t0}"),
        ],
    );
    let t0_ns = (t0 * 1e9) as i64;
    let (mut before, mut after, mut h0_invalid) = ((0, 0), (0, 0), 0);
    let mut upd_after = 0u32;
    let r = observe(&scn, |i, tel| {
        if let Some(EarthSensorOutput::Chords(c)) = i.earth_sensor {
            let s = if c.t_ns >= t0_ns {
                &mut after
            } else {
                &mut before
            };
            s.0 += 1;
            s.1 += c.heads[1].valid as u32;
            h0_invalid += !c.heads[0].valid as u32;
            upd_after += (c.t_ns >= t0_ns && tel.es_updated) as u32;
        }
    });
    eprintln!("head 1 dead at {t0} s: before (msgs, valid) {before:?}, after {after:?}, ES updates after {upd_after}; {}", counters(&r));
    assert_eq!(before.1, before.0);
    assert_eq!(after.1, 0);
    assert!(after.0 > 10_000 && h0_invalid == 0);
    assert!(upd_after as f64 > 0.9 * after.0 as f64);
}

/// Head 0 stuck from t₀ (the `"stuck"` mode over the same scenario): every head-0 chord
/// from t₀ on is the last one before t₀, head 1 keeps moving.
#[test]
fn es_head_stuck_repeats_its_last_chord() {
    let t0 = 1000.0;
    let scn = load(
        "es_head_failed.toml",
        &[
            "duration.orbits=0.3",
            &format!("faults.es_head_failed.t_s={t0}"),
            "faults.es_head_failed.head=0",
            "faults.es_head_failed.mode=\"stuck\"",
        ],
    );
    let t0_ns = (t0 * 1e9) as i64;
    let (mut last_before, mut after, mut differ, mut h1_moves) = (None, 0, 0, 0);
    let mut h1_prev = None;
    observe(&scn, |i, _| {
        if let Some(EarthSensorOutput::Chords(c)) = i.earth_sensor {
            if c.t_ns < t0_ns {
                last_before = Some(c.heads[0]);
            } else {
                after += 1;
                differ += (Some(c.heads[0]) != last_before) as u32;
                h1_moves += (h1_prev != Some(c.heads[1])) as u32;
            }
            h1_prev = Some(c.heads[1]);
        }
    });
    eprintln!("head 0 stuck at {t0} s: {after} messages after, {differ} differ from the last before; head 1 changed {h1_moves} times");
    assert!(after > 1000 && differ == 0 && last_before.is_some_and(|h| h.valid));
    assert!(h1_moves > after / 2);
}

/// The sun sensor absent: no sun-sensor message on the bus inside the window, messages
/// outside it.
#[test]
fn dss_absent_puts_no_sun_sensor_message_on_the_bus_in_its_window() {
    let scn = load(
        "dss_absent_5_orbits.toml",
        &[
            "duration.orbits=1",
            "faults.dss_absent.t_s=1000",
            "faults.dss_absent.duration_s=3000",
        ],
    );
    let (mut inside, mut outside) = (0, 0);
    let r = observe(&scn, |i, _| {
        if i.sun_sensor.is_some() {
            let t = i.t_ns as f64 * 1e-9;
            if (1000.0..4000.0).contains(&t) {
                inside += 1;
            } else {
                outside += 1;
            }
        }
    });
    eprintln!(
        "DSS absent 1000–4000 s: messages inside {inside}, outside {outside}; {}",
        counters(&r)
    );
    assert_eq!(inside, 0);
    assert!(outside > 1000);
}

/// The SPS out for one orbit (its own outage model): invalid fixes in the window, and the
/// flight software on its SPS-denied orbit source.
#[test]
fn sps_out_1_orbit_gives_invalid_fixes_and_the_sps_denied_fallback() {
    let scn = load(
        "sps_out_1_orbit.toml",
        &["duration.orbits=1.5", "sps.outages_s=[[2000.0, 8080.929]]"],
    );
    let (mut valid_in, mut fixes_in, mut denied) = (0, 0, 0);
    observe(&scn, |i, tel| {
        if let Some(f) = i.sps {
            let t = f.t_ns as f64 * 1e-9;
            if (2000.0..8080.0).contains(&t) {
                fixes_in += 1;
                valid_in += f.valid as u32;
            }
        }
        let t = i.t_ns as f64 * 1e-9;
        denied += ((3000.0..8000.0).contains(&t) && tel.orbit_source != nadir_fsw::OrbitSource::Sps)
            as u32;
    });
    eprintln!("SPS out 2000–8081 s: fixes {fixes_in}, valid {valid_in}; cycles off the SPS source {denied}");
    assert!(fixes_in > 1000 && valid_in == 0);
    assert!(denied > 100_000);
}

/// Wheel 0 of the pyramid without torque from t₀: its tachometer momentum is frozen
/// from then on while the others keep moving; the flight software's tachometer monitor
/// flags it and re-forms A⁺ from the other three; the pointing error stays within 0.005° of
/// the same run without the failure.
#[test]
fn wheel_failed_freezes_its_momentum_and_the_loop_flies_on_three() {
    let t0 = 3000.0;
    let run = |t_s: f64| {
        let scn = load(
            "wheel_failed.toml",
            &[
                "duration.orbits=1",
                &format!("faults.wheel_failed.t_s={t_s}"),
            ],
        );
        let t0_ns = (t0 * 1e9) as i64;
        let mut h_at: Option<[f64; 4]> = None;
        let mut moved = [0.0f64; 4];
        let mut flagged: Option<(i64, [bool; 4])> = None;
        let r = observe(&scn, |i, tel| {
            if flagged.is_none() && tel.wheel_failed.iter().any(|f| *f) {
                flagged = Some((i.t_ns, tel.wheel_failed));
            }
            let Some(w) = i.wheels else { return };
            if w.t_ns >= t0_ns + 50_000_000 {
                let h0 = *h_at.get_or_insert(w.h_nms);
                for k in 0..4 {
                    moved[k] = moved[k].max((w.h_nms[k] - h0[k]).abs());
                }
            }
        });
        let p = r.metrics.pointing().stats(DEG, "");
        // The declaration as an event and a summary.json key.
        let events: Vec<(f64, f64)> = r
            .events
            .iter()
            .filter(|e| e.kind == nadir_sim::outputs::EventKind::FdirWheelFailed)
            .map(|e| (e.t_ns as f64 * 1e-9, e.value))
            .collect();
        let summary: Vec<(usize, f64)> = nadir_sim::metrics::summary::summarize(&scn, &r, None)
            .fdir
            .wheels_failed
            .iter()
            .map(|w| (w.wheel, w.t_s))
            .collect();
        // (`observe` keeps no events: the `fdir_wheel_failed` event is in the fault matrix's
        // events.csv.)
        assert!(events.is_empty());
        if let Some((t, _)) = flagged {
            assert_eq!(summary, [(0, t as f64 * 1e-9)]);
        } else {
            assert!(summary.is_empty());
        }
        (moved, p.axes().map(|a| a.max_abs), counters(&r), flagged)
    };
    let (moved, p, c, flagged) = run(t0);
    let (moved_ok, p_ok, _, flagged_ok) = run(6080.0);
    eprintln!("wheel 0 failed at {t0} s: max |Δh| since {moved:?} N m s (healthy: {moved_ok:?}); pointing max {p:?} deg (healthy {p_ok:?}); flight software's flag {flagged:?}; {c}");
    // The flight software's tachometer monitor flags wheel 0 (only) within 4 windows
    // (4 × 1024 cycles = 134 s) and never flags a healthy pyramid.
    let (t_flag, which) = flagged.expect("wheel 0 flagged");
    assert_eq!(which, [true, false, false, false]);
    let dt_flag = t_flag as f64 * 1e-9 - t0;
    assert!((0.0..135.0).contains(&dt_flag), "{dt_flag}");
    assert!(flagged_ok.is_none());
    assert!(moved[0] < 1e-12 && moved_ok[0] > 1e-3, "{moved:?}");
    assert!(moved[1] > 1e-3 && moved[2] > 1e-3 && moved[3] > 1e-3);
    for k in 0..3 {
        assert!(p[k] < p_ok[k] + 0.005, "{p:?} vs {p_ok:?}");
    }
}

#[test]
fn initial_error_15deg_is_refused_naming_the_key() {
    let sets: Vec<String> = vec![];
    let e = scenario::load_layers(
        &[
            format!("{SCN}paper.toml"),
            format!("{SCN}faults/initial_error_15deg.toml"),
        ],
        &sets,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("spacecraft.initial_attitude_deg[0]"), "{e}");
}

#[test]
fn fault_keys_out_of_range_are_refused_naming_the_key() {
    let bad = |toml: &str, key: &str| {
        let e = scenario::build(Some((toml, "t")), &[])
            .unwrap_err()
            .to_string();
        assert!(e.contains(key), "{toml}: {e}");
    };
    bad(
        "[faults.es_head_failed]\nhead = 0\nt_s = 10.0\nmode = \"dead\"\n",
        "faults.es_head_failed.head",
    );
    bad(
        "[earth_sensor]\nmodel = \"conical\"\n[faults.es_head_failed]\nhead = 2\nt_s = 10.0\nmode = \"dead\"\n",
        "faults.es_head_failed.head",
    );
    bad(
        "[earth_sensor]\nmodel = \"conical\"\n[faults.es_head_failed]\nhead = 1\nt_s = 1e9\nmode = \"stuck\"\n",
        "faults.es_head_failed.t_s",
    );
    bad(
        "[faults.dss_absent]\nt_s = 10.0\nduration_s = -1.0\n",
        "faults.dss_absent.duration_s",
    );
    bad(
        "[faults.wheel_failed]\nwheel = 3\nt_s = 10.0\nmode = \"zero_torque\"\n",
        "faults.wheel_failed.wheel",
    );
    bad(
        "[faults.wheel_failed]\nwheel = 0\nt_s = 10.0\nmode = \"seized\"\n",
        "faults.wheel_failed.mode",
    );
    bad("[faults.gyro_failed]\nt_s = 1.0\n", "faults.gyro_failed");
    bad(
        "[earth_sensor.intrusion]\nsun = true\nsun_exclusion_deg = 30.0\n",
        "earth_sensor.intrusion.sun_exclusion_deg",
    );
    bad(
        "[earth_sensor.intrusion]\nparametric_error_deg = [0.0, 11.0]\n",
        "earth_sensor.intrusion.parametric_error_deg[1]",
    );
}
