//! Validation of the conical-scan earth sensor (truth model) and, end to end,
//! of the flight processing `nadir_fsw::earth_sensor` on the Table 1 orbit.
//!
//! Oracles: the spherical closed form `cos ρ = cos γ cos η + sin γ sin η cos(Ω/2)`
//! (spherical trigonometry, not the solver's vector projection), a brute-force
//! ray–ellipsoid tangency search (dense phase scan of the numerically
//! minimised implicit function along each ray + bisection), and for the
//! systematic errors the physics estimates of docs/model.md#horizon and the paper's
//! Table 1 amplitudes (compared and reported, see the printed table with
//! `--nocapture`).

use nadir_fsw::earth_sensor::{
    chords_to_roll_pitch, ConicalProcessingParams, EsNavContext, HarmonicCorrection,
    ES_CORRECTION_HARMONICS,
};
use nadir_geometry::consts::{AU_M, DEG_PER_RAD, RAD_PER_DEG, R_EARTH_M};
use nadir_geometry::{q_body_from_orbit_from_angles, q_orbit_from_eci, Quat, Vec3};
use nadir_interfaces::EarthSensorOutput;
use nadir_truth::orbit::{Elements, ForceModel, OrbitTrack, Propagator};
use nadir_truth::rng::RngStreams;
use nadir_truth::sensors::conical::{
    ground_predict_corrections, scan_geometry, solve_crossings, ConicalEarthSensor,
    ConicalEarthSensorConfig, GroundHarmonicFit, ScanGeometry, GROUND_FIT_HARMONICS,
};
use nadir_truth::sensors::earth_sensor::EarthSensorModel;
use nadir_truth::sensors::horizon::{HorizonConfig, HorizonEllipsoid};
use nadir_truth::TruthSnapshot;

const OMEGA0: f64 = 2.0 * std::f64::consts::PI / 6080.929;
/// JD (TT) of the Table 1 epoch, 2002-01-01 03:50:00 UTC (+64.184 s).
const JD_TT0: f64 = 2_452_275.5 + 3.833_333_333_333_333 / 24.0 + 64.184 / 86_400.0;

fn snap(r: Vec3, v: Vec3, q_body_from_eci: Quat, sun: Vec3, t_ns: i64) -> TruthSnapshot {
    TruthSnapshot {
        t_ns,
        r_eci_m: r,
        v_eci_m_s: v,
        a_grav_eci_m_s2: Vec3::zeros(),
        q_body_from_eci,
        omega_body_wrt_eci_rad_s: Vec3::zeros(),
        wheel_h_nms: [0.0; 4],
        n_wheels: 0,
        env_t_ns: t_ns,
        sun_dir_eci: sun,
        sun_dist_m: AU_M,
        sun_visible_fraction: 1.0,
        gmst_rad: 0.0,
    }
}

/// A deterministic pseudo-random sequence in [0, 1) (test-local LCG).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn sym(&mut self, a: f64) -> f64 {
        a * (2.0 * self.next() - 1.0)
    }
}

fn random_state(rng: &mut Lcg) -> (Vec3, Vec3) {
    let r = 6.9e6 + 0.8e6 * rng.next();
    let dir = Vec3::new(rng.sym(1.0), rng.sym(1.0), rng.sym(1.0)).normalize();
    let mut v = Vec3::new(rng.sym(1.0), rng.sym(1.0), rng.sym(1.0));
    v -= dir * dir.dot(&v);
    (dir * r, v.normalize() * 7.4e3)
}

#[test]
fn val_closed_form_spherical_chord_width() {
    let mut cfg = ConicalEarthSensorConfig::default_two_head().noise_free();
    cfg.horizon = HorizonConfig::spherical(40e3);
    let ell = cfg.horizon.ellipsoid(0.3);
    let rh = R_EARTH_M + 40e3;
    let mut rng = Lcg(7);
    let mut worst = (0.0f64, 0.0f64);
    let mut n_valid = 0;
    for _ in 0..2000 {
        let (r, v) = random_state(&mut rng);
        let att = Vec3::new(rng.sym(0.15), rng.sym(0.15), rng.sym(0.3));
        let q = q_body_from_orbit_from_angles(&att) * q_orbit_from_eci(&r, &v).unwrap();
        for i in 0..2 {
            let g = scan_geometry(&cfg, i, &q);
            let nadir = -r.normalize();
            let eta = g.axis.dot(&nadir).clamp(-1.0, 1.0).acos();
            let rho = (rh / r.norm()).asin();
            let (sg, cg) = cfg.cone_half_angle_rad.sin_cos();
            let ch = (rho.cos() - cg * eta.cos()) / (sg * eta.sin());
            let sol = solve_crossings(&ell, &r, &g);
            if ch.abs() >= 1.0 {
                assert!(sol.is_none(), "closed form says no chord");
                continue;
            }
            let (pin, pout) = sol.expect("closed form says chord");
            let width_cf = 2.0 * ch.acos();
            let mid_cf = nadir.dot(&g.y).atan2(nadir.dot(&g.x));
            let dmid = (0.5 * (pin + pout) - mid_cf + std::f64::consts::PI)
                .rem_euclid(std::f64::consts::TAU)
                - std::f64::consts::PI;
            worst.0 = worst.0.max((pout - pin - width_cf).abs());
            worst.1 = worst.1.max(dmid.abs());
            n_valid += 1;
        }
    }
    println!("spherical closed form: {n_valid} chords, max |Δwidth| = {:.2e} rad, max |Δmid| = {:.2e} rad", worst.0, worst.1);
    assert!(n_valid > 2000);
    assert!(worst.0 < 1e-10 && worst.1 < 1e-10, "{worst:?}");
}

/// min over t ≥ 0 of the ellipsoid implicit function along the ray P + t d
/// (golden-section search: no use of the quadratic's closed form).
fn min_implicit_along_ray(ell: &HorizonEllipsoid, p: &Vec3, d: &Vec3) -> f64 {
    let f = |t: f64| ell.implicit(&(p + d * t));
    let (mut a, mut b) = (0.0, 3.0 * p.norm());
    let gr = (5f64.sqrt() - 1.0) / 2.0;
    let mut c = b - gr * (b - a);
    let mut e = a + gr * (b - a);
    let (mut fc, mut fe) = (f(c), f(e));
    for _ in 0..160 {
        if fc < fe {
            b = e;
            e = c;
            fe = fc;
            c = b - gr * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = e;
            fc = fe;
            e = a + gr * (b - a);
            fe = f(e);
        }
    }
    f(0.5 * (a + b))
}

fn brute_force_crossings(ell: &HorizonEllipsoid, r: &Vec3, g: &ScanGeometry) -> Vec<f64> {
    let n = 3600;
    let h = |phi: f64| min_implicit_along_ray(ell, r, &g.boresight(phi));
    let mut out = Vec::new();
    let step = std::f64::consts::TAU / n as f64;
    let mut prev = h(-std::f64::consts::PI);
    for k in 1..=n {
        let phi = -std::f64::consts::PI + k as f64 * step;
        let cur = h(phi);
        if (prev < 0.0) != (cur < 0.0) {
            let (mut a, mut b, fa) = (phi - step, phi, prev);
            for _ in 0..60 {
                let m = 0.5 * (a + b);
                if (h(m) < 0.0) == (fa < 0.0) {
                    a = m;
                } else {
                    b = m;
                }
            }
            out.push(0.5 * (a + b));
        }
        prev = cur;
    }
    out
}

#[test]
fn val_brute_force_tangency_oblate() {
    let mut rng = Lcg(11);
    let mut worst = 0.0f64;
    let mut worst_surface = 0.0f64;
    let mut n = 0;
    // The default SeaWiFS horizon in January and a strongly exaggerated one.
    let mut exaggerated = HorizonConfig::seawifs(40e3);
    exaggerated.flattening = 0.04;
    exaggerated.centre_shift_per_sin_dec_m = 40e3;
    for (hz, s) in [
        (HorizonConfig::default_co2(), -0.39),
        (exaggerated, 0.9),
        (HorizonConfig::wgs84_raised(40e3), 0.0),
    ] {
        let mut cfg = ConicalEarthSensorConfig::default_two_head().noise_free();
        cfg.horizon = hz;
        let ell = hz.ellipsoid(s);
        for _ in 0..12 {
            let (r, v) = random_state(&mut rng);
            let att = Vec3::new(rng.sym(0.1), rng.sym(0.1), rng.sym(0.5));
            let q = q_body_from_orbit_from_angles(&att) * q_orbit_from_eci(&r, &v).unwrap();
            for i in 0..2 {
                let g = scan_geometry(&cfg, i, &q);
                let bf = brute_force_crossings(&ell, &r, &g);
                let Some((pin, pout)) = solve_crossings(&ell, &r, &g) else {
                    assert!(bf.is_empty(), "brute force found crossings {bf:?}");
                    continue;
                };
                assert_eq!(bf.len(), 2, "brute force found {bf:?}");
                let wrap = |a: f64| {
                    (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                        - std::f64::consts::PI
                };
                let d_in = bf
                    .iter()
                    .map(|b| wrap(b - pin).abs())
                    .fold(f64::MAX, f64::min);
                let d_out = bf
                    .iter()
                    .map(|b| wrap(b - pout).abs())
                    .fold(f64::MAX, f64::min);
                worst = worst.max(d_in).max(d_out);
                // Tangency: the ray grazes (min of the implicit function along it = 0).
                for phi in [pin, pout] {
                    worst_surface = worst_surface
                        .max(min_implicit_along_ray(&ell, &r, &g.boresight(phi)).abs());
                }
                n += 1;
            }
        }
    }
    println!("brute-force tangency: {n} chords, max |Δφ| = {worst:.2e} rad, max |min E| at solver crossings = {worst_surface:.2e}");
    assert!(n >= 40);
    assert!(worst < 1e-9, "{worst}");
    assert!(worst_surface < 1e-12, "{worst_surface}");
}

#[test]
fn val_no_crossing_is_invalid() {
    let cfg = ConicalEarthSensorConfig::default_two_head().noise_free();
    let mut es = ConicalEarthSensor::new(cfg, &RngStreams::new(1)).unwrap();
    let (r, v) = Elements::table1().to_state().unwrap();
    let q_oe = q_orbit_from_eci(&r, &v).unwrap();
    // Roll −90°: the +y scan axis points at nadir (cone inside the disc, all
    // Earth), the −y axis at zenith (all space): no chord on either head.
    let q =
        q_body_from_orbit_from_angles(&Vec3::new(-std::f64::consts::FRAC_PI_2, 0.0, 0.0)) * q_oe;
    let EarthSensorOutput::Chords(c) = es.sample(&snap(r, v, q, Vec3::x(), 0)) else {
        panic!()
    };
    assert!(!c.heads[0].valid && !c.heads[1].valid, "{c:?}");
    assert!(es.geometric_error_rad()[0].is_nan());
    let p = ConicalProcessingParams::default_two_head();
    assert!(chords_to_roll_pitch(&c, None, &p).is_none());
    // Zero attitude: both valid, width ≈ 100° (2 acos(cos ρ / sin γ), ρ ≈ 62°).
    let EarthSensorOutput::Chords(c) = es.sample(&snap(r, v, q_oe, Vec3::x(), 1)) else {
        panic!()
    };
    for h in c.heads {
        assert!(
            h.valid && (h.width_rad * DEG_PER_RAD - 100.0).abs() < 4.0,
            "{h:?}"
        );
    }
}

#[test]
fn invalid_conical_parameters_name_the_field() {
    let s = RngStreams::new(1);
    let base = ConicalEarthSensorConfig::default_two_head();
    let mut c = base;
    c.cone_half_angle_rad = 95.0 * RAD_PER_DEG;
    assert_eq!(
        ConicalEarthSensor::new(c, &s).unwrap_err().field,
        "earth_sensor.conical.cone_half_angle_deg"
    );
    let mut c = base;
    c.period_ns = 0;
    assert_eq!(c.validate().unwrap_err().field, "earth_sensor.rate_hz");
    let mut c = base;
    c.n_heads = 3;
    assert_eq!(
        c.validate().unwrap_err().field,
        "earth_sensor.conical.n_heads"
    );
    let mut c = base;
    c.crossing_noise_rad = f64::NAN;
    assert_eq!(
        c.validate().unwrap_err().field,
        "earth_sensor.conical.crossing_noise_deg"
    );
    let mut c = base;
    c.phase_quantum_rad = -1.0;
    assert_eq!(
        c.validate().unwrap_err().field,
        "earth_sensor.conical.phase_quantum_deg"
    );
    let mut c = base;
    c.heads[1].crossing_bias_rad[0] = 1.0;
    assert_eq!(
        c.validate().unwrap_err().field,
        "(conical model) heads[1].crossing_bias_deg"
    );
    let mut c = base;
    c.heads[0].q_head_from_body =
        Quat::new_unchecked(nadir_geometry::Quaternion::new(2.0, 0.0, 0.0, 0.0));
    assert_eq!(
        c.validate().unwrap_err().field,
        "(conical model) heads[0].q_head_from_body"
    );
    let mut c = base;
    c.horizon.height_m = 1e6;
    let e = c.validate().unwrap_err();
    assert_eq!(e.field, "earth_sensor.conical.horizon_height_km");
    assert!(e.to_string().contains("1000"), "{e}");
}

#[test]
fn val_truth_reference_processing_matches_flight_processing() {
    // The truth-logged geometric error is the flight processing (corrections
    // off, SPS-exact r, h_nom = h0) minus truth: two implementations agree.
    let cfg = ConicalEarthSensorConfig::default_two_head().noise_free();
    let mut es = ConicalEarthSensor::new(cfg, &RngStreams::new(3)).unwrap();
    let p = ConicalProcessingParams::default_two_head();
    let mut rng = Lcg(5);
    for k in 0..200 {
        let (r, v) = random_state(&mut rng);
        let att = Vec3::new(rng.sym(0.05), rng.sym(0.05), 0.0);
        let q = q_body_from_orbit_from_angles(&att) * q_orbit_from_eci(&r, &v).unwrap();
        let sun = Vec3::new(0.9, 0.0, rng.sym(0.4)).normalize();
        let EarthSensorOutput::Chords(c) = es.sample(&snap(r, v, q, sun, k)) else {
            panic!()
        };
        let nav = EsNavContext {
            r_eci_m: r,
            v_eci_m_s: v,
            sin_sun_dec: sun.z,
        };
        let (ro, pi) = chords_to_roll_pitch(&c, Some(&nav), &p).unwrap();
        let ge = es.geometric_error_rad();
        assert!(
            (ro - att.x - ge[0]).abs() < 1e-12 && (pi - att.y - ge[1]).abs() < 1e-12,
            "{ro} {pi} {ge:?} {att:?}"
        );
    }
}

/// Least-squares fit of bias + Σ_{k=1..4} (a_k cos kω0t + b_k sin kω0t);
/// returns (bias, [amplitude_k]) and the RMS residual.
fn harmonic_fit(t: &[f64], y: &[f64]) -> (f64, [f64; 4], f64) {
    let ncol = 9;
    let a = nalgebra::DMatrix::from_fn(t.len(), ncol, |i, j| {
        if j == 0 {
            1.0
        } else {
            let k = j.div_ceil(2) as f64;
            let ph = k * OMEGA0 * t[i];
            if j % 2 == 1 {
                ph.cos()
            } else {
                ph.sin()
            }
        }
    });
    let b = nalgebra::DVector::from_column_slice(y);
    let x = a.clone().svd(true, true).solve(&b, 1e-12).unwrap();
    let res = (&a * &x - &b).norm() / (t.len() as f64).sqrt();
    let mut amp = [0.0; 4];
    for (k, ak) in amp.iter_mut().enumerate() {
        *ak = (x[1 + 2 * k].powi(2) + x[2 + 2 * k].powi(2)).sqrt();
    }
    (x[0], amp, res)
}

struct Run {
    t: Vec<f64>,
    e: [Vec<f64>; 2],
    bias: [f64; 2],
    amp: [[f64; 4]; 2],
    rms_res: [f64; 2],
    max_abs: [f64; 2],
}

/// Zero true attitude along `states` (t, r, v, sin δ☉): processed roll/pitch
/// errors and their harmonic content (deg).
fn run_orbit(
    cfg: &ConicalEarthSensorConfig,
    p: &ConicalProcessingParams,
    use_sps: bool,
    states: &[(f64, Vec3, Vec3, f64)],
) -> Run {
    let cfg = ConicalEarthSensorConfig {
        horizon_weather_sigma_m: cfg.horizon_weather_sigma_m,
        ..cfg.noise_free()
    };
    let mut es = ConicalEarthSensor::new(cfg, &RngStreams::new(1)).unwrap();
    let (mut t, mut er, mut ep) = (Vec::new(), Vec::new(), Vec::new());
    for (ts, r, v, s) in states {
        let q = q_orbit_from_eci(r, v).unwrap();
        let sun = Vec3::new((1.0 - s * s).sqrt(), 0.0, *s);
        let EarthSensorOutput::Chords(c) = es.sample(&snap(*r, *v, q, sun, (*ts * 1e9) as i64))
        else {
            panic!()
        };
        let nav = EsNavContext {
            r_eci_m: *r,
            v_eci_m_s: *v,
            sin_sun_dec: *s,
        };
        let Some((ro, pi)) = chords_to_roll_pitch(&c, if use_sps { Some(&nav) } else { None }, p)
        else {
            continue;
        };
        t.push(*ts);
        er.push(ro * DEG_PER_RAD);
        ep.push(pi * DEG_PER_RAD);
    }
    assert!(
        t.len() as f64 > 0.99 * states.len() as f64,
        "valid samples {} of {}",
        t.len(),
        states.len()
    );
    let fr = harmonic_fit(&t, &er);
    let fp = harmonic_fit(&t, &ep);
    let mx = |y: &[f64]| y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let max_abs = [mx(&er), mx(&ep)];
    Run {
        t,
        e: [er, ep],
        bias: [fr.0, fp.0],
        amp: [fr.1, fp.1],
        rms_res: [fr.2, fp.2],
        max_abs,
    }
}

fn print_run(name: &str, r: &Run) {
    for (ax, lab) in ["roll ", "pitch"].iter().enumerate() {
        println!(
            "{name:<44} {lab}: bias {:+.4}°  1ω0 {:.4}°  2ω0 {:.4}°  3ω0 {:.4}°  4ω0 {:.4}°  fit-res {:.1e}°  max|e| {:.4}°",
            r.bias[ax], r.amp[ax][0], r.amp[ax][1], r.amp[ax][2], r.amp[ax][3], r.rms_res[ax], r.max_abs[ax]
        );
    }
}

fn to_fsw(f: &GroundHarmonicFit) -> HarmonicCorrection {
    HarmonicCorrection {
        cos: f.cos,
        sin: f.sin,
        cos_per_sin_dec: f.cos_per_sin_dec,
        sin_per_sin_dec: f.sin_per_sin_dec,
    }
}

/// Ground prediction with `ground_cfg` (the ground's sensor/horizon model) on
/// the first orbit sampled every 10 s; returns `p` with the tables filled and
/// the corrections on.
fn with_ground_corrections(
    ground_cfg: &ConicalEarthSensorConfig,
    p: &ConicalProcessingParams,
    states: &[(f64, Vec3, Vec3, f64)],
) -> ConicalProcessingParams {
    let s0 = states[0].3;
    let orbit: Vec<(Vec3, Vec3)> = states
        .iter()
        .filter(|s| s.0 <= 6081.0)
        .step_by(40)
        .map(|s| (s.1, s.2))
        .collect();
    let p_off = ConicalProcessingParams {
        apply_corrections: false,
        ..*p
    };
    let fits = ground_predict_corrections(ground_cfg, &orbit, s0, |ch, r, v, s| {
        let nav = EsNavContext {
            r_eci_m: *r,
            v_eci_m_s: *v,
            sin_sun_dec: s,
        };
        chords_to_roll_pitch(ch, Some(&nav), &p_off)
    })
    .unwrap();
    println!(
        "  ground fit RMS residual: roll {:.1e}°, pitch {:.1e}°",
        fits[0].rms_residual_rad * DEG_PER_RAD,
        fits[1].rms_residual_rad * DEG_PER_RAD
    );
    ConicalProcessingParams {
        apply_corrections: true,
        corrections: [to_fsw(&fits[0]), to_fsw(&fits[1])],
        ..*p
    }
}

#[test]
fn val_table1_orbit_systematic_harmonics() {
    assert_eq!(GROUND_FIT_HARMONICS, ES_CORRECTION_HARMONICS);
    // Table 1 orbit, J2 propagation, 3 nodal orbits at 4 Hz, true Sun declination.
    let prop = Propagator::from_elements(&Elements::table1(), ForceModel::J2).unwrap();
    let mut track = OrbitTrack::new(prop);
    let n = (3.0 * 6080.929 * 4.0) as i64;
    let mut states = Vec::with_capacity(n as usize);
    for k in 0..n {
        let t_ns = k * 250_000_000;
        let (r, v) = track.eval(t_ns);
        let t = t_ns as f64 * 1e-9;
        let s = nadir_truth::sun::sun_at_jd_tt(JD_TT0 + t / 86_400.0)
            .dir_geometric_eci
            .z;
        states.push((t, r, v, s));
    }
    println!(
        "sin δ☉ at epoch = {:.4} (δ = {:.2}°)",
        states[0].3,
        states[0].3.asin() * DEG_PER_RAD
    );

    let two = ConicalEarthSensorConfig::default_two_head();
    let one = ConicalEarthSensorConfig::default_one_head();
    let p2 = ConicalProcessingParams::default_two_head();
    let p1 = ConicalProcessingParams { n_heads: 1, ..p2 };

    let r2_off = run_orbit(&two, &p2, true, &states);
    print_run("2 heads, SeaWiFS horizon, SPS r, corr OFF", &r2_off);
    let p2_on = with_ground_corrections(&two, &p2, &states);
    let r2_on = run_orbit(&two, &p2_on, true, &states);
    print_run("2 heads, SeaWiFS horizon, SPS r, corr ON", &r2_on);

    let r1_off = run_orbit(&one, &p1, true, &states);
    print_run("1 head,  SeaWiFS horizon, SPS r, corr OFF", &r1_off);
    let p1_on = with_ground_corrections(&one, &p1, &states);
    let r1_on = run_orbit(&one, &p1_on, true, &states);
    print_run("1 head,  SeaWiFS horizon, SPS r, corr ON", &r1_on);

    let r1_nosps = run_orbit(&one, &p1, false, &states);
    print_run("1 head,  SeaWiFS horizon, nominal r", &r1_nosps);
    let r2_nosps = run_orbit(&two, &p2, false, &states);
    print_run("2 heads, SeaWiFS horizon, nominal r", &r2_nosps);

    let mut two_geo = two;
    two_geo.horizon = HorizonConfig::wgs84_raised(40e3);
    let mut one_geo = one;
    one_geo.horizon = HorizonConfig::wgs84_raised(40e3);
    let rg2 = run_orbit(&two_geo, &p2, true, &states);
    print_run("2 heads, WGS-84 + 40 km horizon, SPS r", &rg2);
    let rg1 = run_orbit(&one_geo, &p1, true, &states);
    print_run("1 head,  WGS-84 + 40 km horizon, SPS r", &rg1);

    // Ground model mismatch: the ground predicts with WGS-84 + 40 km, the
    // real horizon is the SeaWiFS one.
    let p2_mis = with_ground_corrections(&two_geo, &p2, &states);
    let r2_mis = run_orbit(&two, &p2_mis, true, &states);
    print_run("2 heads, SeaWiFS truth, WGS-84 ground model", &r2_mis);

    // Horizon weather (σ_w = 2 km, τ = 600 s) on top of the climatology; the
    // ground predicts the climatology only.
    let two_w = ConicalEarthSensorConfig {
        horizon_weather_sigma_m: 2_000.0,
        ..two
    };
    let r2_w_on = run_orbit(&two_w, &p2_on, true, &states);
    print_run("2 heads, + weather 2 km/600 s, corr ON", &r2_w_on);
    let rms = |y: &[f64]| (y.iter().map(|v| v * v).sum::<f64>() / y.len() as f64).sqrt();
    println!(
        "  weather residual RMS: roll {:.4}°, pitch {:.4}° (corr OFF, no weather: roll {:.4}°, pitch {:.4}°)",
        rms(&r2_w_on.e[0]),
        rms(&r2_w_on.e[1]),
        rms(&r2_off.e[0]),
        rms(&r2_off.e[1])
    );
    // Δρ = Δh / (r cos ρ) ≈ 0.035° per crossing at 2 km; roll ≈ 0.37·1.67·Δρ
    // / √2·√2 …: a few 0.01°, well above the climatology residual.
    assert!(rms(&r2_w_on.e[0]) > 0.003 && rms(&r2_w_on.e[0]) < 0.1);
    assert!(rms(&r2_w_on.e[1]) > 0.003 && rms(&r2_w_on.e[1]) < 0.1);

    // The paper's split: ground corrections for everything but k = 2, which is
    // left to the Kalman filter's 2ω0 states.
    let mut p2_no2 = p2_on;
    p2_no2.corrections = [
        p2_on.corrections[0].without_harmonic(2),
        p2_on.corrections[1].without_harmonic(2),
    ];
    let r2_no2 = run_orbit(&two, &p2_no2, true, &states);
    print_run("2 heads, corr ON except k = 2 (left to KF)", &r2_no2);
    assert!(
        r2_no2.amp[1][0] < 5e-3
            && (r2_no2.amp[1][1] - r2_off.amp[1][1]).abs() < 0.01 * r2_off.amp[1][1]
    );

    // Second formulation of the oblateness term: the 2ω0 pitch is linear in the
    // effective flattening (SeaWiFS f(s0) vs geodetic a f/(a + h)).
    let f_sw = HorizonConfig::default_co2().ellipsoid(states[0].3);
    let f_sw = 1.0 - f_sw.b_m / f_sw.a_m;
    let f_geo = HorizonConfig::wgs84_raised(40e3).flattening;
    let ratio = r2_off.amp[1][1] / rg2.amp[1][1];
    println!(
        "pitch 2ω0 ratio SeaWiFS/geodetic = {ratio:.4}, flattening ratio = {:.4}",
        f_sw / f_geo
    );
    assert!(
        (ratio / (f_sw / f_geo) - 1.0).abs() < 0.03,
        "{ratio} vs {}",
        f_sw / f_geo
    );

    // --- Structure asserted (thresholds from the physics, see the report) ---
    // Oblateness gives a 2ω0 pitch term (fore/aft horizon asymmetry) on either
    // design; ≈ 0.2° for the geodetic flattening, ≈ 0.3° with SeaWiFS's
    // effective 1/167 (docs/model.md#horizon scale: ±0.18° for Δρ, × ~1.25–1.7 chord gain).
    assert!(
        r2_off.amp[1][1] > 0.15 && r2_off.amp[1][1] < 0.6,
        "2-head pitch 2ω0 {}",
        r2_off.amp[1][1]
    );
    assert!(
        rg2.amp[1][1] > 0.1 && rg2.amp[1][1] < r2_off.amp[1][1],
        "geodetic pitch 2ω0 {}",
        rg2.amp[1][1]
    );
    // One head: common-mode ρ (latitude) enters the roll through the width: 2ω0 roll.
    assert!(
        r1_off.amp[0][1] > 0.15,
        "1-head roll 2ω0 {}",
        r1_off.amp[0][1]
    );
    // Two heads cancel the common mode: roll 2ω0 at least 5× smaller than one head's.
    assert!(
        r2_off.amp[0][1] < r1_off.amp[0][1] / 5.0,
        "2-head roll 2ω0 {}",
        r2_off.amp[0][1]
    );
    // Without SPS altitude, one head's roll picks up the eccentricity 1ω0
    // (Δr = ±a e = ±15.9 km ⇒ Δρ = ±(tan ρ / r) a e ≈ ±0.24°, × chord gain
    // ∂η/∂ρ ≈ 1.25 ⇒ ≈ 0.3°): the difference of the two runs; two heads cancel it.
    assert_eq!(r1_nosps.t, r1_off.t);
    let d1: Vec<f64> = r1_nosps.e[0]
        .iter()
        .zip(&r1_off.e[0])
        .map(|(a, b)| a - b)
        .collect();
    let (_, a1, _) = harmonic_fit(&r1_off.t, &d1);
    assert_eq!(r2_nosps.t, r2_off.t);
    let d2: Vec<f64> = r2_nosps.e[0]
        .iter()
        .zip(&r2_off.e[0])
        .map(|(a, b)| a - b)
        .collect();
    let (_, a2, _) = harmonic_fit(&r2_off.t, &d2);
    println!(
        "altitude not compensated (nominal r − SPS r), roll 1ω0: 1 head {:.4}°, 2 heads {:.5}°",
        a1[0], a2[0]
    );
    assert!(
        a1[0] > 0.2 && a1[0] < 0.45,
        "1-head eccentricity roll 1ω0 {}",
        a1[0]
    );
    assert!(
        a2[0] < a1[0] / 20.0,
        "2-head eccentricity roll 1ω0 {}",
        a2[0]
    );
    // The seasonal centre shift (N–S asymmetry) gives a 1ω0 pitch term that
    // the season-free geodetic horizon does not have.
    assert!(
        r2_off.amp[1][0] > 0.01,
        "2-head pitch 1ω0 {}",
        r2_off.amp[1][0]
    );
    assert!(
        rg2.amp[1][0] < 0.005,
        "geodetic pitch 1ω0 {}",
        rg2.amp[1][0]
    );
    // Orbit tilt (i = 98.7°): the N–S tilt of the oblate horizon cone has a
    // cross-track part ∝ f sin λ cos i / ... ⇒ a 1ω0 roll even with two heads.
    assert!(
        rg2.amp[0][0] > 0.01 && r2_off.amp[0][0] > rg2.amp[0][0],
        "2-head roll 1ω0 {} {}",
        rg2.amp[0][0],
        r2_off.amp[0][0]
    );
    // Corrections ON (matched ground model): every harmonic reduced ≥ 5×.
    for (off, on) in [(&r2_off, &r2_on), (&r1_off, &r1_on)] {
        for ax in 0..2 {
            for k in 0..2 {
                if off.amp[ax][k] > 0.01 {
                    assert!(
                        on.amp[ax][k] < off.amp[ax][k] / 5.0,
                        "axis {ax} k {} off {} on {}",
                        k + 1,
                        off.amp[ax][k],
                        on.amp[ax][k]
                    );
                }
            }
            assert!(
                on.max_abs[ax] < 0.2 * off.max_abs[ax].max(0.05),
                "axis {ax}: max off {} on {}",
                off.max_abs[ax],
                on.max_abs[ax]
            );
        }
    }
}

#[test]
fn val_processed_noise_matches_linearised_prediction() {
    // Crossing noise σ_φ (+ quantisation q/√12) through the processing: the
    // linearised prediction from the closed-form derivative
    // ∂(Ω/2)/∂η = −cos γ / (sin γ sin(Ω/2)) at η = 90° (docs/model.md#conical-earth-sensor):
    // σ_roll = σ_φ / (2 |∂(Ω/2)/∂η|), σ_pitch = σ_φ / 2.
    let cfg = ConicalEarthSensorConfig::default_two_head();
    let mut es = ConicalEarthSensor::new(cfg, &RngStreams::new(21)).unwrap();
    let p = ConicalProcessingParams::default_two_head();
    let (r, v) = Elements::table1().to_state().unwrap();
    let q = q_orbit_from_eci(&r, &v).unwrap();
    let nav = EsNavContext {
        r_eci_m: r,
        v_eci_m_s: v,
        sin_sun_dec: -0.39,
    };
    let n = 40_000;
    let (mut s1, mut s2) = ([0.0; 2], [0.0; 2]);
    let mut half_width = 0.0;
    for k in 0..n {
        let EarthSensorOutput::Chords(c) =
            es.sample(&snap(r, v, q, Vec3::new(0.92, 0.0, -0.39), k))
        else {
            panic!()
        };
        half_width = 0.5 * c.heads[0].width_rad;
        let (ro, pi) = chords_to_roll_pitch(&c, Some(&nav), &p).unwrap();
        for (j, x) in [ro, pi].into_iter().enumerate() {
            s1[j] += x;
            s2[j] += x * x;
        }
    }
    let noise_free = es.geometric_error_rad();
    let sd: Vec<f64> = (0..2)
        .map(|j| (s2[j] / n as f64 - (s1[j] / n as f64).powi(2)).sqrt())
        .collect();
    let sig = (cfg.crossing_noise_rad.powi(2) + cfg.phase_quantum_rad.powi(2) / 12.0).sqrt();
    let g = cfg.cone_half_angle_rad;
    let gain = g.cos() / (g.sin() * half_width.sin());
    let pred = [sig / (2.0 * gain), sig / 2.0];
    println!(
        "processed noise: roll σ {:.4}° (pred {:.4}°), pitch σ {:.4}° (pred {:.4}°)",
        sd[0] * DEG_PER_RAD,
        pred[0] * DEG_PER_RAD,
        sd[1] * DEG_PER_RAD,
        pred[1] * DEG_PER_RAD
    );
    for j in 0..2 {
        assert!(
            (sd[j] / pred[j] - 1.0).abs() < 0.03,
            "axis {j}: {} vs {}",
            sd[j],
            pred[j]
        );
        let mean = s1[j] / n as f64;
        assert!(
            (mean - noise_free[j]).abs() < 4.0 * sd[j] / (n as f64).sqrt() + 1e-6,
            "axis {j} mean {mean} vs {}",
            noise_free[j]
        );
    }
}

#[test]
fn bench_conical_sample_cost() {
    let cfg = ConicalEarthSensorConfig::default_two_head();
    let mut es = ConicalEarthSensor::new(cfg, &RngStreams::new(9)).unwrap();
    let (r0, v0) = Elements::table1().to_state().unwrap();
    let n = 200_000;
    let mut snaps = Vec::with_capacity(1000);
    for k in 0..1000 {
        let a = k as f64 * 1e-3;
        let r =
            nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(r0.cross(&v0)), a)
                * r0;
        let v =
            nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(r0.cross(&v0)), a)
                * v0;
        let q = q_body_from_orbit_from_angles(&Vec3::new(1e-3, -2e-3, 1e-3))
            * q_orbit_from_eci(&r, &v).unwrap();
        snaps.push(snap(r, v, q, Vec3::new(0.9, 0.0, -0.39).normalize(), k));
    }
    let t0 = std::time::Instant::now();
    let mut acc = 0.0;
    for k in 0..n {
        if let EarthSensorOutput::Chords(c) = es.sample(&snaps[k % 1000]) {
            acc += c.heads[0].width_rad;
        }
    }
    let dt = t0.elapsed().as_secs_f64() / n as f64;
    let p = ConicalProcessingParams::default_two_head();
    let EarthSensorOutput::Chords(c) = es.sample(&snaps[0]) else {
        panic!()
    };
    let t1 = std::time::Instant::now();
    for _ in 0..n {
        acc += chords_to_roll_pitch(std::hint::black_box(&c), None, &p)
            .map(|x| x.0)
            .unwrap_or(0.0);
    }
    let dt2 = t1.elapsed().as_secs_f64() / n as f64;
    let ell = cfg.horizon.ellipsoid(-0.39);
    let geo: Vec<(Vec3, ScanGeometry)> = snaps
        .iter()
        .map(|s| (s.r_eci_m, scan_geometry(&cfg, 0, &s.q_body_from_eci)))
        .collect();
    let t2 = std::time::Instant::now();
    for k in 0..n {
        let (r, g) = &geo[k % 1000];
        acc += solve_crossings(&ell, std::hint::black_box(r), g)
            .map(|x| x.0)
            .unwrap_or(0.0);
    }
    let dt3 = t2.elapsed().as_secs_f64() / n as f64;

    println!("conical sensor sample (2 heads, noise + truth-logged error): {:.2} µs; flight chords_to_roll_pitch: {:.3} µs  [{acc:.1}]", dt * 1e6, dt2 * 1e6);
    println!(
        "  of which one head's crossing solve (oblate, 2 crossings): {:.3} µs",
        dt3 * 1e6
    );
    assert!(dt < 50e-6, "{dt}");
}

/// The former solver (Newton on F with trig in every step, run to a 1e-12
/// rad step) as a reference implementation of the same tangency condition.
#[allow(clippy::neg_cmp_op_on_partial_ord)]
fn reference_newton_crossings(
    ell: &HorizonEllipsoid,
    r_m: &Vec3,
    g: &ScanGeometry,
) -> Option<(f64, f64)> {
    let p = ell.to_unit_space(r_m);
    let p2 = p.norm_squared();
    if !(p2 > 1.0) {
        return None;
    }
    let pn = p / p2.sqrt();
    let cos_rho = (1.0 - 1.0 / p2).sqrt();
    let (sg, cg) = g.gamma_rad.sin_cos();
    let u = ell.dir_to_unit_space(&g.x) * sg;
    let w = ell.dir_to_unit_space(&g.y) * sg;
    let a = ell.dir_to_unit_space(&g.axis) * cg;
    let (a0, a1, a2) = (-pn.dot(&a), -pn.dot(&u), -pn.dot(&w));
    let m = (a1 * a1 + a2 * a2).sqrt();
    if !(m > 1e-12) {
        return None;
    }
    let phc = a2.atan2(a1);
    let (sc, cc) = phc.sin_cos();
    let kappa = (cos_rho * (u * cc + w * sc + a).norm() - a0) / m;
    if !(kappa.abs() < 1.0) {
        return None;
    }
    let half = kappa.acos();
    let refine = |mut phi: f64| -> f64 {
        for _ in 0..10 {
            let (s, c) = phi.sin_cos();
            let d = u * c + w * s + a;
            let dd = w * c - u * s;
            let dn = d.norm();
            let n = a0 + a1 * c + a2 * s;
            let np = a2 * c - a1 * s;
            let step = (n / dn - cos_rho) / (np / dn - n * d.dot(&dd) / (dn * dn * dn));
            phi -= step;
            if step.abs() < 1e-12 {
                break;
            }
        }
        phi
    };
    let (pin, pout) = (refine(phc - half), refine(phc + half));
    (pout > pin && pout - pin < std::f64::consts::TAU).then_some((pin, pout))
}

#[test]
fn val_solver_matches_reference_newton_wide_geometry() {
    // Random orbits and large attitudes (roll/pitch ±17°, any yaw) on the
    // default horizon, a strongly exaggerated one (f = 0.05, 50 km centre
    // shift), WGS-84 + 40 km and the sphere: the production solver (spherical
    // start + Halley, no trig per step) equals the reference Newton solver.
    let mut exaggerated = HorizonConfig::seawifs(40e3);
    exaggerated.flattening = 0.05;
    exaggerated.flattening_per_sin_dec = 0.0;
    exaggerated.centre_shift_per_sin_dec_m = 50e3;
    let mut rng = Lcg(99);
    let mut worst = 0.0f64;
    let (mut n, mut grazing) = (0, 0);
    for (hz, s) in [
        (HorizonConfig::default_co2(), -0.39),
        (exaggerated, 1.0),
        (HorizonConfig::wgs84_raised(40e3), 0.0),
        (HorizonConfig::spherical(40e3), 0.0),
    ] {
        let mut cfg = ConicalEarthSensorConfig::default_two_head().noise_free();
        cfg.horizon = hz;
        let ell = hz.ellipsoid(s);
        for _ in 0..5000 {
            let (r, v) = random_state(&mut rng);
            let att = Vec3::new(rng.sym(0.3), rng.sym(0.3), rng.sym(3.0));
            let q = q_body_from_orbit_from_angles(&att) * q_orbit_from_eci(&r, &v).unwrap();
            for i in 0..2 {
                let g = scan_geometry(&cfg, i, &q);
                match (
                    reference_newton_crossings(&ell, &r, &g),
                    solve_crossings(&ell, &r, &g),
                ) {
                    (Some(a), Some(b)) => {
                        worst = worst.max((a.0 - b.0).abs()).max((a.1 - b.1).abs());
                        n += 1;
                    }
                    (None, None) => {}
                    // Only a vanishing (grazing) chord may be valid for one
                    // and not the other.
                    (Some(a), None) | (None, Some(a)) => {
                        assert!(a.1 - a.0 < 1e-6, "valid chord {a:?} missed");
                        grazing += 1;
                    }
                }
            }
        }
    }
    println!("solver vs reference Newton: {n} chords, max |Δφ| = {worst:.2e} rad, {grazing} grazing chords differ in validity");
    assert!(n > 30_000);
    assert!(worst < 1e-12, "{worst}");
}

#[test]
fn val_warm_started_crossings_equal_cold_solves_along_an_orbit() {
    // The sensor warm-starts each head's Halley iteration from the crossings
    // one period earlier; along an orbit at 4 Hz (attitude wobble, a 90° roll
    // jump that empties both chords, a 0.3 rad yaw jump, back) its crossings
    // must equal the cold solve of the same geometry.
    let cfg = ConicalEarthSensorConfig::default_two_head().noise_free();
    let mut es = ConicalEarthSensor::new(cfg, &RngStreams::new(1)).unwrap();
    let prop = Propagator::from_elements(&Elements::table1(), ForceModel::J2).unwrap();
    let mut track = OrbitTrack::new(prop);
    let sun = Vec3::new(0.92, 0.0, -0.39).normalize();
    let ell = cfg.horizon.ellipsoid(sun.z);
    let wrap = |a: f64| {
        (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
    };
    let (mut worst, mut n, mut n_none) = (0.0f64, 0, 0);
    for k in 0..(6081 * 4) {
        let t_ns = k as i64 * cfg.period_ns;
        let (r, v) = track.eval(t_ns);
        let a = k as f64 * 1e-3;
        let mut att = Vec3::new(
            0.02 * a.sin(),
            -0.03 * (0.7 * a).cos(),
            0.05 * (0.3 * a).sin(),
        );
        if (5000..5004).contains(&k) {
            att.x -= std::f64::consts::FRAC_PI_2;
        }
        if (12000..12400).contains(&k) {
            att.z += 0.3;
        }
        let q = q_body_from_orbit_from_angles(&att) * q_orbit_from_eci(&r, &v).unwrap();
        es.sample(&snap(r, v, q, sun, t_ns));
        let got = es.last_crossings_rad();
        for (i, g) in got.iter().enumerate() {
            let cold = solve_crossings(&ell, &r, &scan_geometry(&cfg, i, &q));
            match (g, cold) {
                (Some(a), Some(b)) => {
                    worst = worst.max(wrap(a.0 - b.0).abs()).max(wrap(a.1 - b.1).abs());
                    n += 1;
                }
                (None, None) => n_none += 1,
                _ => panic!("sample {k} head {i}: warm {g:?} cold {cold:?}"),
            }
        }
    }
    println!("warm vs cold crossings along the orbit: {n} chords ({n_none} empty), max |Δφ| = {worst:.2e} rad");
    assert!(n > 48_000 && n_none >= 8);
    assert!(worst < 1e-13, "{worst}");
}

/// Sun intrusion in the sensor (docs/model.md#intrusion), against the closed form: the Sun
/// placed on head 0's scan cone at phase 120° (in space, 110° from nadir) flags head 0
/// invalid and leaves head 1 alone; 5° outside the strip it changes nothing; with the
/// spurious-crossing response head 0's out crossing moves to φ_b + w / sin γ,
/// w = f + asin(R☉/d) + e.
#[test]
fn val_closed_form_sun_on_the_scan_cone_intrudes() {
    use nadir_geometry::consts::R_SUN_M;
    use nadir_truth::sensors::intrusion::{Intruders, IntrusionConfig, IntrusionResponse};
    let cfg = ConicalEarthSensorConfig::default_two_head().noise_free();
    let (r, v) = Elements::table1().to_state().unwrap();
    let q = q_orbit_from_eci(&r, &v).unwrap();
    let g = scan_geometry(&cfg, 0, &q);
    let gamma = cfg.cone_half_angle_rad;
    // The Sun at direction u from the spacecraft, exactly: sun_dir · d − r = u · AU.
    let sun_at = |theta: f64, phi: f64| {
        let u = (g.x * phi.cos() + g.y * phi.sin()) * theta.sin() + g.axis * theta.cos();
        let p = u * AU_M + r;
        let mut s = snap(r, v, q, p.normalize(), 0);
        s.sun_dist_m = p.norm();
        s
    };
    let sensor = |response| {
        let ic = IntrusionConfig {
            sun: true,
            sun_response: response,
            ..Default::default()
        };
        let x = Intruders::new(ic, JD_TT0, R_EARTH_M + cfg.horizon.height_m).unwrap();
        ConicalEarthSensor::new(cfg, &RngStreams::new(1))
            .unwrap()
            .with_intrusion(x)
    };
    let chords = |es: &mut ConicalEarthSensor, s: &TruthSnapshot| match es.sample(s) {
        EarthSensorOutput::Chords(c) => c,
        _ => panic!(),
    };
    let ic = IntrusionConfig::default();
    let w = ic.detector_fov_half_angle_rad + (R_SUN_M / AU_M).asin() + ic.sun_exclusion_rad;
    let phi_b = 120.0 * RAD_PER_DEG;
    let on = sun_at(gamma, phi_b);
    let off = sun_at(gamma + w + 5.0 * RAD_PER_DEG, phi_b);
    let mut plain = ConicalEarthSensor::new(cfg, &RngStreams::new(1)).unwrap();
    let c0 = chords(&mut plain, &on);
    // The horizon's season follows the Sun's declination: the crossings of `on`'s Sun.
    let (pin, _) = plain.last_crossings_rad()[0].unwrap();
    let mut es = sensor(IntrusionResponse::Invalidate);
    let c = chords(&mut es, &on);
    assert!(!c.heads[0].valid && c.heads[1] == c0.heads[1]);
    assert!(es.last_intrusion()[0].is_some() && es.last_intrusion()[1].is_none());
    let mut es = sensor(IntrusionResponse::Invalidate);
    assert_eq!(chords(&mut es, &off), chords(&mut plain, &off));
    // Spurious crossing: in unchanged, out = φ_b + w / sin γ (reference pulse at phase 0).
    let mut es = sensor(IntrusionResponse::SpuriousCrossing);
    let c = chords(&mut es, &on);
    let out = phi_b + w / gamma.sin();
    let width = out - pin;
    eprintln!(
        "Sun on head 0's cone at 120°: chord {:.3}° → {:.3}° (closed form {:.3}°)",
        c0.heads[0].width_rad * DEG_PER_RAD,
        c.heads[0].width_rad * DEG_PER_RAD,
        width * DEG_PER_RAD
    );
    assert!(c.heads[0].valid && (c.heads[0].width_rad - width).abs() < 1e-12);
    assert!((c.heads[0].mid_phase_rad - 0.5 * (pin + out)).abs() < 1e-12);
}
