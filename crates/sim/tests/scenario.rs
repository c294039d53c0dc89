//! Scenario parsing and validation: every bad input gives one error that
//! names the dotted key path (oracle: the key we broke on purpose).

use nadir_sim::scenario::{self, ScenarioError};

fn build(text: &str, sets: &[&str]) -> Result<scenario::Scenario, ScenarioError> {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    scenario::build(Some((text, "test.toml")), &sets)
}

#[test]
fn paper_defaults_parse_and_convert_to_si() {
    let s = scenario::build(None, &[]).expect("paper.toml is valid");
    assert_eq!(s.seed, 20020101);
    // 15 nodal orbits of 6080.929 s.
    assert_eq!(s.duration_ns, 91_213_935_000_000);
    assert_eq!(s.gyro.period_ns, 32_768_000);
    assert!((s.orbit.elements.a_m - 7_204_086.182_7).abs() < 1e-6);
    assert!((s.orbit.elements.i_rad.to_degrees() - 98.6839699).abs() < 1e-12);
    // Fixed drift x = -5 deg/h in rad/s.
    assert!((s.gyro.fixed_drift_rad_s[0] + 5.0_f64.to_radians() / 3600.0).abs() < 1e-18);
    assert!((s.earth_sensor.noise_sigma_rad[0] - 0.04_f64.to_radians()).abs() < 1e-15);
    assert!((s.earth_sensor.systematic[1].amp_2w0_rad - 0.3_f64.to_radians()).abs() < 1e-15);
    assert!((s.fsw.filter.omega0_rad_s - 2.0 * std::f64::consts::PI / 6080.929).abs() < 1e-18);
    assert!(
        (s.fsw.tt_minus_utc_s - 64.184).abs() < 1e-9,
        "TT-UTC {}",
        s.fsw.tt_minus_utc_s
    );
    // JD of 2002-01-01 03:50 UTC = 2452275.5 + 3h50m.
    let jd = s.fsw.epoch_jd_utc.0 + s.fsw.epoch_jd_utc.1;
    assert!(
        (jd - (2_452_275.5 + (3.0 + 50.0 / 60.0) / 24.0)).abs() < 1e-9,
        "jd {jd}"
    );
}

#[test]
fn malformed_toml_is_one_syntax_error_with_line() {
    let e = build("seed = 1\n[orbit\neccentricity = 0.1\n", &[]).unwrap_err();
    match &e {
        ScenarioError::Syntax {
            source_name,
            message,
        } => {
            assert_eq!(source_name, "test.toml");
            assert!(message.contains("line 2"), "{message}");
        }
        other => panic!("expected a syntax error, got {other}"),
    }
}

#[test]
fn unknown_key_names_its_path() {
    let e = build("[gyro]\nperiod_msec = 32.768\n", &[]).unwrap_err();
    assert_eq!(e.key(), Some("gyro.period_msec"), "{e}");
    let e = build("[earth_sensor.roll]\namp_4w0_deg = 0.1\n", &[]).unwrap_err();
    assert_eq!(e.key(), Some("earth_sensor.roll.amp_4w0_deg"), "{e}");
    let e = build("[nonsense]\nx = 1\n", &[]).unwrap_err();
    assert_eq!(e.key(), Some("nonsense"), "{e}");
}

#[test]
fn wrong_type_names_its_path() {
    let e = build("[orbit]\neccentricity = \"small\"\n", &[]).unwrap_err();
    assert!(matches!(e, ScenarioError::Type { .. }), "{e}");
    assert_eq!(e.key(), Some("orbit.eccentricity"), "{e}");
    let e = build("[gyro]\nfixed_drift_deg_h = [1.0, 2.0]\n", &[]).unwrap_err();
    assert_eq!(e.key(), Some("gyro.fixed_drift_deg_h"), "{e}");
    let e = build("[control]\norbit_rate_compensation = 1\n", &[]).unwrap_err();
    assert_eq!(e.key(), Some("control.orbit_rate_compensation"), "{e}");
}

#[test]
fn out_of_range_names_key_value_and_range() {
    let e = build("[orbit]\neccentricity = 0.9\n", &[]).unwrap_err();
    match &e {
        ScenarioError::Range {
            key,
            value,
            allowed,
        } => {
            assert_eq!(key, "orbit.eccentricity");
            assert_eq!(value, "0.9");
            assert!(!allowed.is_empty());
        }
        other => panic!("expected a range error, got {other}"),
    }
    let e = build("[gyro]\nquantization_deg = -1.0\n", &[]).unwrap_err();
    assert_eq!(e.key(), Some("gyro.quantization_deg"), "{e}");
    let e = build("[sun_sensor]\nfov_half_angle_deg = 95.0\n", &[]).unwrap_err();
    assert_eq!(e.key(), Some("sun_sensor.fov_half_angle_deg"), "{e}");
    let e = build("[gyro]\nfixed_drift_deg_h = [0.0, 1e9, 0.0]\n", &[]).unwrap_err();
    assert_eq!(e.key(), Some("gyro.fixed_drift_deg_h[1]"), "{e}");
    let e = build("[sps]\noutages_s = [[100.0, 50.0]]\n", &[]).unwrap_err();
    assert_eq!(e.key(), Some("sps.outages_s[0][1]"), "{e}");
    let e = build("[wheels]\ncount = 4\n", &[]).unwrap_err();
    assert_eq!(e.key(), Some("wheels.initial_h_nms"), "{e}");
    let e = build("[output]\nsteady_state_start_s = 1e9\n", &[]).unwrap_err();
    assert_eq!(e.key(), Some("output.steady_state_start_s"), "{e}");
}

/// An upper limit is shown rounded down, so that the number in the message
/// is itself allowed (the cycle rate 30.5176 Hz reads 30.51, which loads).
#[test]
fn a_rate_limit_shown_is_itself_allowed() {
    let e = build("", &["sps.rate_hz=31"]).unwrap_err();
    let ScenarioError::Range { allowed, .. } = &e else {
        panic!("expected a range error, got {e}");
    };
    assert!(allowed.starts_with("0.01 ..= 30.51 "), "{allowed}");
    build("", &["sps.rate_hz=30.51"]).unwrap();
    assert!(build("", &["sps.rate_hz=30.52"]).is_err());
}

/// The RPE windows: none, or two of the same length in cycles, are refused
/// naming the key and showing the list as written.
#[test]
fn rpe_windows_must_be_one_to_four_of_different_lengths() {
    let e = build("", &["budget.rpe_windows_s=[]"]).unwrap_err();
    assert_eq!(e.key(), Some("budget.rpe_windows_s"), "{e}");
    assert!(e.to_string().contains("= [] is out of range"), "{e}");
    let e = build("", &["budget.rpe_windows_s=[1.0, 1.01]"]).unwrap_err();
    assert_eq!(e.key(), Some("budget.rpe_windows_s"), "{e}");
    assert!(e.to_string().contains("1.01 s is 31 cycles"), "{e}");
    build("", &["budget.rpe_windows_s=[1.0, 2.0]"]).unwrap();
}

#[test]
fn set_overrides_any_key_by_dotted_path() {
    let s = build(
        "",
        &[
            "seed=7",
            "control.orbit_rate_compensation=false",
            "earth_sensor.pitch.amp_2w0_deg=0.1",
        ],
    )
    .unwrap();
    assert_eq!(s.seed, 7);
    assert!(!s.control.orbit_rate_compensation);
    assert!(!s.fsw.control.orbit_rate_compensation);
    assert!((s.earth_sensor.systematic[1].amp_2w0_rad - 0.1_f64.to_radians()).abs() < 1e-15);
    // Arrays and strings (the string falls back when the value is not TOML).
    let s = build(
        "",
        &[
            "gyro.fixed_drift_deg_h=[1, 2, 3]",
            "epoch.utc=2003-06-01T00:00:00",
        ],
    )
    .unwrap();
    assert!((s.gyro.fixed_drift_rad_s[2] - 3.0_f64.to_radians() / 3600.0).abs() < 1e-18);
    assert_eq!(s.epoch.year(), 2003);
    // Integer into a float key works (TOML integer → f64).
    let s = build(
        "",
        &["duration.orbits=2", "output.steady_state_start_s=6000"],
    )
    .unwrap();
    assert_eq!(s.duration_ns, 2 * 6_080_929_000_000);
    // --set wins over the file.
    let s = build("seed = 3\n", &["seed=4"]).unwrap();
    assert_eq!(s.seed, 4);
    // The effective scenario records the override.
    assert!(s.effective_toml.contains("seed = 4"));
    // Errors.
    let e = build("", &["gyro.period_ms"]).unwrap_err();
    assert!(matches!(e, ScenarioError::Override { .. }), "{e}");
    let e = build("", &["seed.x=1"]).unwrap_err();
    assert!(matches!(e, ScenarioError::Override { .. }), "{e}");
    let e = build("", &["gyro.bogus=1"]).unwrap_err();
    assert_eq!(e.key(), Some("gyro.bogus"), "{e}");
    let e = build("", &["orbit.eccentricity=abc"]).unwrap_err();
    assert_eq!(e.key(), Some("orbit.eccentricity"), "{e}");
}

#[test]
fn filter_and_control_overrides_reach_the_flight_software() {
    let s = build(
        "[filter]\ngate_es_nis = 16.0\nes_noise_deg_3sigma = 0.3\n[control]\ndamping = 0.7\n",
        &[],
    )
    .unwrap();
    assert_eq!(s.fsw.filter.gate_es_nis, 16.0);
    assert!((s.fsw.filter.es_noise_rad - 0.1_f64.to_radians()).abs() < 1e-15);
    assert_eq!(s.fsw.control.damping, 0.7);
    let e = build("[filter]\ngate_es_nis = -1.0\n", &[]).unwrap_err();
    assert_eq!(e.key(), Some("filter.gate_es_nis"), "{e}");
}

#[test]
fn every_shipped_scenario_file_is_valid() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios");
    let mut n = 0;
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "toml") {
            scenario::load(Some(&p), &[]).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            n += 1;
        }
    }
    assert!(n >= 5, "{n} scenario files");
}

#[test]
fn conical_model_builds_matching_flight_processing() {
    let s = build("[earth_sensor]\nmodel = \"conical\"\n", &[]).unwrap();
    // Validation leaves the corrections to the run's ground stage.
    assert!(!s.fsw.earth_sensor.apply_corrections);
    let s = nadir_sim::run::ground::prepare(&s).unwrap();
    assert_eq!(s.ground, nadir_sim::scenario::GroundCorrections::Uplinked);
    let c = s.conical_earth_sensor.expect("conical config");
    assert_eq!(c.n_heads, 2);
    assert_eq!(s.fsw.earth_sensor.n_heads, 2);
    assert_eq!(
        s.fsw.earth_sensor.cone_half_angle_rad,
        c.cone_half_angle_rad
    );
    assert_eq!(
        s.fsw.earth_sensor.heads[1].q_head_from_body,
        c.heads[1].q_head_from_body
    );
    assert!(s.fsw.earth_sensor.apply_corrections);
    // The ground fit found a non-trivial systematic error: the 1ω0 roll term of the tilted
    // horizon; the 2ω0 term is left to the filter by default (earth_sensor.conical.filter_estimates_2w0).
    let c1 = &s.fsw.earth_sensor.corrections;
    let k1 = c1[0].cos[1].hypot(c1[0].sin[1]);
    assert!(k1 > 5e-4, "1u roll harmonic {k1} rad");
    assert_eq!(
        c1[1].cos[2].hypot(c1[1].sin[2]),
        0.0,
        "2u left to the filter"
    );
    let all = build(
        "[earth_sensor]\nmodel = \"conical\"\n[earth_sensor.conical]\nfilter_estimates_2w0 = false\n",
        &[],
    )
    .and_then(|s| nadir_sim::run::ground::prepare(&s))
    .unwrap();
    let k2 = all.fsw.earth_sensor.corrections[1].cos[2]
        .hypot(all.fsw.earth_sensor.corrections[1].sin[2]);
    assert!(k2 > 1e-4, "2u pitch harmonic {k2} rad");
    let e = build(
        "[earth_sensor]\nmodel = \"conical\"\n[earth_sensor.conical]\nn_heads = 3\n",
        &[],
    )
    .unwrap_err();
    assert_eq!(e.key(), Some("earth_sensor.conical.n_heads"), "{e}");
    let e = build("[earth_sensor]\nmodel = \"scanning\"\n", &[]).unwrap_err();
    assert_eq!(e.key(), Some("earth_sensor.model"), "{e}");
}

#[test]
fn disturbance_plates_are_checked_by_key_path() {
    let plate = |extra: &str| {
        format!(
            "[disturbances]\naerodynamic = true\n[[disturbances.plates]]\narea_m2 = 1.0\n\
             normal_body = [1.0, 0.0, 0.0]\ncentre_body_m = [0.1, 0.0, 0.0]\nspecular = 0.1\n\
             diffuse = 0.2\n{extra}\n"
        )
    };
    // A valid plate reaches the truth world.
    let s = build(&plate(""), &[]).unwrap();
    let d = &s.world.spacecraft.disturbances;
    assert!(d.aerodynamic && !d.solar_pressure && d.n_plates == 1);
    assert_eq!(d.plates[0].centre_body_m, [0.1, 0.0, 0.0]);
    // The second plate's bad normal names its index.
    let two = |n: &str| {
        format!(
            "{}[[disturbances.plates]]\narea_m2 = 1.0\nnormal_body = {n}\n\
             centre_body_m = [0.0, 0.0, 0.0]\nspecular = 0.0\ndiffuse = 0.0\n",
            plate("")
        )
    };
    let e = build(&two("[0.0, 0.5, 0.0]"), &[]).unwrap_err();
    assert_eq!(e.key(), Some("disturbances.plates[1].normal_body"), "{e}");
    let e = build(&two("[0.0, 2.0, 0.0]"), &[]).unwrap_err();
    assert_eq!(
        e.key(),
        Some("disturbances.plates[1].normal_body[1]"),
        "{e}"
    );
    let bad_reflect = plate("").replace("diffuse = 0.2", "diffuse = 0.95");
    let e = build(&bad_reflect, &[]).unwrap_err();
    assert_eq!(e.key(), Some("disturbances.plates[0].diffuse"), "{e}");
    let e = build(&plate("").replace("area_m2 = 1.0", "area_m2 = -1.0"), &[]).unwrap_err();
    assert_eq!(e.key(), Some("disturbances.plates[0].area_m2"), "{e}");
    // Unknown plate keys name their path too.
    let e = build(&plate("colour = 1.0"), &[]).unwrap_err();
    assert!(e.to_string().contains("disturbances.plates"), "{e}");
    // A surface torque with no plates, too many plates, a bad drag coefficient.
    let e = build("", &["disturbances.solar_pressure=true"]).unwrap_err();
    assert_eq!(e.key(), Some("disturbances.plates"), "{e}");
    let mut many = String::from("[disturbances]\n");
    for _ in 0..17 {
        many.push_str(
            "[[disturbances.plates]]\narea_m2 = 1.0\nnormal_body = [0.0, 0.0, 1.0]\n\
             centre_body_m = [0.0, 0.0, 0.0]\nspecular = 0.0\ndiffuse = 0.0\n",
        );
    }
    let e = build(&many, &[]).unwrap_err();
    assert_eq!(e.key(), Some("disturbances.plates"), "{e}");
    let e = build("", &["disturbances.drag_coefficient=0"]).unwrap_err();
    assert_eq!(e.key(), Some("disturbances.drag_coefficient"), "{e}");
    let e = build(
        "",
        &["disturbances.residual_dipole_body_am2=[0.0, 1e9, 0.0]"],
    )
    .unwrap_err();
    assert_eq!(
        e.key(),
        Some("disturbances.residual_dipole_body_am2[1]"),
        "{e}"
    );
}

#[test]
fn disturbance_scenario_carries_its_surface_model() {
    let p = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/disturbances.toml"
    );
    let s = scenario::load(Some(std::path::Path::new(p)), &[]).unwrap();
    let d = &s.world.spacecraft.disturbances;
    assert!(d.aerodynamic && d.solar_pressure && d.needs_env());
    assert_eq!(d.n_plates, 10);
    assert_eq!(d.residual_dipole_body_am2, [0.0, 0.0, 1.0]);
    // The paper's scenario has none.
    let paper = scenario::load(None, &[]).unwrap();
    assert!(!paper.world.spacecraft.disturbances.any());
}

#[test]
fn auto_times_follow_the_duration() {
    use nadir_sim::scenario::{auto_times, PAPER_DURATION_S};
    assert_eq!(auto_times(PAPER_DURATION_S), (30_000.0, 40_000.0));
    assert_eq!(auto_times(10.0 * PAPER_DURATION_S), (30_000.0, 40_000.0));
    assert_eq!(auto_times(PAPER_DURATION_S / 5.0), (6_000.0, 8_000.0));
    assert_eq!(auto_times(PAPER_DURATION_S / 15.0), (2_000.0, 2_667.0));
    // The embedded scenario resolves them; 15 orbits give the paper's times.
    let s = scenario::build(None, &[]).unwrap();
    assert_eq!(s.steady_state_start_ns, 40_000_000_000_000);
    assert_eq!(s.control.filter_in_loop_after_s, 30_000.0);
    assert!(s.auto_times.steady_state_start && s.auto_times.filter_in_loop_after);
    let s = scenario::build(None, &["duration.orbits=3".into()]).unwrap();
    assert_eq!(s.steady_state_start_ns, 8_000_000_000_000);
    assert_eq!(s.control.filter_in_loop_after_s, 6_000.0);
    // A number is taken as given.
    let s = scenario::build(
        None,
        &[
            "duration.orbits=3".into(),
            "output.steady_state_start_s=9000".into(),
        ],
    )
    .unwrap();
    assert_eq!(s.steady_state_start_ns, 9_000_000_000_000);
    assert!(!s.auto_times.steady_state_start && s.auto_times.filter_in_loop_after);
}

#[test]
fn a_time_key_conflicting_with_the_duration_names_the_key_and_the_fix() {
    let e = scenario::build(
        None,
        &[
            "duration.orbits=3".into(),
            "output.steady_state_start_s=40000".into(),
        ],
    )
    .unwrap_err()
    .to_string();
    for needle in [
        "output.steady_state_start_s",
        "40000",
        "duration.orbits = 3",
        "\"auto\" (8000 s",
    ] {
        assert!(e.contains(needle), "`{needle}` missing: {e}");
    }
    let e = scenario::build(None, &["control.filter_in_loop_after_s=\"soon\"".into()])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("control.filter_in_loop_after_s") && e.contains("\"auto\""),
        "{e}"
    );
}

/// Every dotted key of the embedded scenario (array indices stripped).
fn paper_keys() -> std::collections::BTreeSet<String> {
    fn walk(t: &toml::Table, prefix: &str, out: &mut std::collections::BTreeSet<String>) {
        for (k, v) in t {
            let key = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            if let toml::Value::Table(sub) = v {
                walk(sub, &key, out);
            } else {
                out.insert(key);
            }
        }
    }
    let mut out = std::collections::BTreeSet::new();
    walk(&scenario::PAPER_TOML.parse().unwrap(), "", &mut out);
    out
}

/// Validation is one truth: each error names the key the user wrote (a key
/// that exists), and a limit that depends on another key says so. The
/// cases are the house issue's adversarial findings.
#[test]
fn errors_name_the_key_the_user_wrote() {
    let keys = paper_keys();
    let conical = "earth_sensor.model=\"conical\"";
    let cases: &[(&[&str], &str, &[&str])] = &[
        (
            &[conical, "earth_sensor.conical.horizon_height_km=150"],
            "earth_sensor.conical.horizon_height_km",
            &["100"],
        ),
        (
            &[conical, "earth_sensor.conical.weather_tau_s=1e7"],
            "earth_sensor.conical.weather_tau_s",
            &["1000000"],
        ),
        (
            &[conical, "earth_sensor.conical.weather_sigma_km=30"],
            "earth_sensor.conical.weather_sigma_km",
            &["20"],
        ),
        (
            &[conical, "earth_sensor.conical.cone_half_angle_deg=5"],
            "earth_sensor.conical.cone_half_angle_deg",
            &["ground_corrections = false"],
        ),
        (
            &[conical, "earth_sensor.rate_hz=50"],
            "earth_sensor.rate_hz",
            &["gyro.period_ms"],
        ),
        (
            &["earth_sensor.rate_hz=1000"],
            "earth_sensor.rate_hz",
            &["one sample per cycle"],
        ),
        (
            &["sun_sensor.rate_hz=100"],
            "sun_sensor.rate_hz",
            &["30.51"],
        ),
        (&["sps.rate_hz=50"], "sps.rate_hz", &["gyro.period_ms"]),
        (
            &["duration.orbits=1e-308"],
            "duration.orbits",
            &["1e-308", "one second"],
        ),
        (
            &["gyro.quantization_deg=1e-308"],
            "gyro.quantization_deg",
            &["gyro.max_rate_deg_s", "gyro.period_ms"],
        ),
        (
            &["gyro.period_ms=1e-7"],
            "gyro.period_ms",
            &["1e-7", "1 ns"],
        ),
        (
            &["output.interval_s=1e308"],
            "output.interval_s",
            &["1e308", "duration.orbits"],
        ),
        (
            &["output.interval_s=0.001"],
            "output.interval_s",
            &["gyro.period_ms"],
        ),
        (
            &[
                "wheels.count=4",
                "wheels.initial_h_nms=[0, 0, 0, 0]",
                "wheels.pyramid_elevation_deg=1e-300",
            ],
            "wheels.pyramid_elevation_deg",
            &["5 ..= 85"],
        ),
        // The truth error sources (docs/model.md#error-sources).
        (
            &["earth_sensor.mount_error_deg=[0, 2, 0]"],
            "earth_sensor.mount_error_deg[1]",
            &["2", "-1 ..= 1"],
        ),
        (
            &["earth_sensor.time_tag_error_ms=150"],
            "earth_sensor.time_tag_error_ms",
            &["150", "-100 ..= 100"],
        ),
        (
            &["earth_sensor.roll.amp_3w0_deg=11"],
            "earth_sensor.roll.amp_3w0_deg",
            &["11", "0 ..= 10"],
        ),
        (
            &["earth_sensor.pitch.phase_3w0_deg=400"],
            "earth_sensor.pitch.phase_3w0_deg",
            &["400"],
        ),
        (
            &["earth_sensor.pitch.amp_2w0_orbit_sigma_deg=-0.1"],
            "earth_sensor.pitch.amp_2w0_orbit_sigma_deg",
            &["-0.1", "0 ..= 1"],
        ),
        (
            &["earth_sensor.roll.coloured_sigma_deg=2"],
            "earth_sensor.roll.coloured_sigma_deg",
            &["0 ..= 1"],
        ),
        (
            &["earth_sensor.roll.coloured_sigma_deg=0.01"],
            "earth_sensor.roll.coloured_tau_s",
            &["> 0"],
        ),
        (
            &["sun_sensor.mount_error_deg=[0, 0, -1.5]"],
            "sun_sensor.mount_error_deg[2]",
            &["-1.5", "-1 ..= 1"],
        ),
        (
            &["sun_sensor.bias_deg=[0, 3]"],
            "sun_sensor.bias_deg[1]",
            &["3", "-1 ..= 1"],
        ),
        (
            &["sun_sensor.time_tag_error_ms=-101"],
            "sun_sensor.time_tag_error_ms",
            &["-101", "-100 ..= 100"],
        ),
        (
            &["sps.time_tag_error_ms=1000"],
            "sps.time_tag_error_ms",
            &["1000", "-100 ..= 100"],
        ),
        (
            &["wheels.torque_scale_error_ppm=[0, 2e5, 0]"],
            "wheels.torque_scale_error_ppm[1]",
            &["200000"],
        ),
        (
            &["wheels.torque_scale_error_ppm=[100, 0]"],
            "wheels.torque_scale_error_ppm",
            &["2 values", "wheels.count = 3"],
        ),
        (
            &["wheels.tach_lsb_nms=-1"],
            "wheels.tach_lsb_nms",
            &["-1", "0 ..= 1"],
        ),
        (
            &["uplink.gyro_misalignment_urad=[0, 0, 0, 0, 0, 1e6]"],
            "uplink.gyro_misalignment_urad[5]",
            &["1000000", "50000"],
        ),
    ];
    for (sets, key, needles) in cases {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        // Validation, then the run's ground stage (which may refuse too).
        let e = scenario::build(None, &sets)
            .and_then(|s| nadir_sim::run::ground::prepare(&s))
            .expect_err(&format!("{sets:?} should fail"));
        let msg = e.to_string();
        assert_eq!(e.key(), Some(*key), "{sets:?}: {msg}");
        let bare: String = key.split('[').next().unwrap().to_string();
        assert!(keys.contains(&bare), "{key} is not a scenario key");
        for n in *needles {
            assert!(msg.contains(n), "{sets:?}: `{n}` missing from: {msg}");
        }
        assert!(msg.len() < 400, "{sets:?}: short: {msg}");
    }
}

/// The truth error sources (docs/model.md#error-sources) change the truth only: the flight
/// software's parameters are the same bits with every one of them on.
#[test]
fn truth_error_sources_do_not_reach_the_flight_software() {
    let nominal = scenario::build(None, &[]).unwrap();
    let sets: Vec<String> = [
        "earth_sensor.mount_error_deg=[0.05, -0.03, 0.02]",
        "earth_sensor.time_tag_error_ms=20",
        "earth_sensor.roll.amp_3w0_deg=0.01",
        "earth_sensor.pitch.amp_2w0_orbit_sigma_deg=0.01",
        "earth_sensor.pitch.coloured_sigma_deg=0.01",
        "earth_sensor.pitch.coloured_tau_s=100",
        "sun_sensor.mount_error_deg=[0.01, 0.02, 0.03]",
        "sun_sensor.bias_deg=[0.01, -0.01]",
        "sun_sensor.time_tag_error_ms=-5",
        "sps.time_tag_error_ms=10",
        "wheels.torque_scale_error_ppm=[1000, -2000, 500]",
        "wheels.tach_lsb_nms=0.001",
        "gyro.scale_factor_ppm=[100, 200, 300]",
        "gyro.misalignment_urad=[10, 20, 30, 40, 50, 60]",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let changed = scenario::build(None, &sets).unwrap();
    assert_eq!(format!("{:?}", nominal.fsw), format!("{:?}", changed.fsw));
    // The uplink is what moves the flight software's gyro calibration.
    let up = scenario::build(
        None,
        &["uplink.gyro_misalignment_urad=[10, 20, 30, 40, 50, 60]".into()],
    )
    .unwrap();
    assert_ne!(nominal.fsw.gyro.misalignment, up.fsw.gyro.misalignment);
}

/// What the flight software is told is separate from the truth: changing
/// the truth (an ideal sensor, another inertia, a moved sun sensor) leaves
/// the flight software's parameters as [knowledge] says.
#[test]
fn the_flight_software_knows_only_the_knowledge_section() {
    let nominal = scenario::build(None, &[]).unwrap();
    let changed = scenario::build(
        None,
        &[
            "earth_sensor.noise_deg_3sigma=0".into(),
            "sun_sensor.noise_deg_3sigma=0".into(),
            "sun_sensor.lsb_deg=0".into(),
            "sun_sensor.boresight_azimuth_deg=-150".into(),
            "spacecraft.inertia_kg_m2=[1500, 1000, 1900]".into(),
        ],
    )
    .unwrap();
    let (a, b) = (&nominal.fsw, &changed.fsw);
    assert_eq!(a.filter.es_noise_rad, b.filter.es_noise_rad);
    assert_eq!(a.filter.dss_noise_rad, b.filter.dss_noise_rad);
    assert_eq!(a.control.inertia_kg_m2, b.control.inertia_kg_m2);
    assert_eq!(
        a.sun_sensor.q_sensor_from_body_wxyz,
        b.sun_sensor.q_sensor_from_body_wxyz
    );
    // … while the truth did change.
    assert_ne!(
        nominal.sun_sensor.noise_sigma_rad,
        changed.sun_sensor.noise_sigma_rad
    );
    assert_ne!(
        nominal.world.spacecraft.inertia.xx,
        changed.world.spacecraft.inertia.xx
    );
    // [knowledge] is what moves the flight software.
    let told = scenario::build(
        None,
        &[
            "knowledge.earth_sensor_noise_deg_3sigma=0.3".into(),
            "knowledge.inertia_kg_m2=[1500, 1000, 1900]".into(),
        ],
    )
    .unwrap();
    assert!((told.fsw.filter.es_noise_rad / a.filter.es_noise_rad - 2.5).abs() < 1e-12);
    assert_eq!(told.fsw.control.inertia_kg_m2, [1500.0, 1000.0, 1900.0]);
}
