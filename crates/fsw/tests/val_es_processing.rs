//! Validation of the conical earth-sensor processing (`nadir_fsw::earth_sensor`).
//!
//! Oracle: chords produced *in this test* by brute-force ray tracing on a
//! spherical Earth (dense scan of the scan phase for the sign of the
//! ray–sphere discriminant, then bisection) — no use of the chord-width
//! relation the processing inverts. The Table 1 orbit / oblate-Earth
//! end-to-end test (systematic harmonics, corrections off and on) lives in
//! `nadir-truth/tests/val_conical.rs`, which has the truth sensor.

use nadir_fsw::earth_sensor::{
    argument_of_latitude_rad, chords_to_roll_pitch, nadir_angle_from_width,
    systematic_correction_rad, ConicalProcessingParams, EsNavContext, HarmonicCorrection,
};
use nadir_geometry::consts::{DEG_PER_RAD, MU_EARTH_M3_S2, RAD_PER_DEG, R_EARTH_M};
use nadir_geometry::{q_body_from_orbit_from_angles, q_orbit_from_eci, Quat, Vec3};
use nadir_interfaces::{EarthSensorChords, ScanChord};

const RH: f64 = R_EARTH_M + 40_000.0;

/// Circular orbit of radius `a`, inclination `i`, RAAN 0, at argument of latitude `u`.
fn circular(a: f64, i: f64, u: f64) -> (Vec3, Vec3) {
    let vk = (MU_EARTH_M3_S2 / a).sqrt();
    let node = Vec3::x();
    let y = Vec3::new(0.0, i.cos(), i.sin());
    (
        node * (a * u.cos()) + y * (a * u.sin()),
        (-node * u.sin() + y * u.cos()) * vk,
    )
}

/// Brute-force chord of one head on a sphere of radius `RH`: returns the
/// (in, out) head phases.
fn brute_force_chord(r: &Vec3, q_eci_from_head: &Quat, gamma: f64) -> Option<(f64, f64)> {
    let hits = |phi: f64| {
        let d = q_eci_from_head
            * Vec3::new(
                gamma.sin() * phi.cos(),
                gamma.sin() * phi.sin(),
                gamma.cos(),
            );
        let pd = r.dot(&d);
        pd < 0.0 && pd * pd - (r.norm_squared() - RH * RH) >= 0.0
    };
    let n = 7200;
    let step = std::f64::consts::TAU / n as f64;
    let (mut pin, mut pout) = (None, None);
    let mut prev = hits(-std::f64::consts::PI);
    for k in 1..=n {
        let phi = -std::f64::consts::PI + k as f64 * step;
        let cur = hits(phi);
        if cur != prev {
            let (mut a, mut b) = (phi - step, phi);
            for _ in 0..60 {
                let m = 0.5 * (a + b);
                if hits(m) == prev {
                    a = m;
                } else {
                    b = m;
                }
            }
            let x = 0.5 * (a + b);
            if cur {
                pin = Some(x);
            } else {
                pout = Some(x);
            }
        }
        prev = cur;
    }
    let (i, mut o) = (pin?, pout?);
    if o < i {
        o += std::f64::consts::TAU;
    }
    Some((i, o))
}

fn chords_for(r: &Vec3, v: &Vec3, att: &Vec3, p: &ConicalProcessingParams) -> EarthSensorChords {
    let q_body_from_eci = q_body_from_orbit_from_angles(att) * q_orbit_from_eci(r, v).unwrap();
    let mut c = EarthSensorChords {
        t_ns: 0,
        heads: [ScanChord::default(); 2],
        n_heads: p.n_heads,
    };
    for i in 0..p.n_heads as usize {
        let q_eci_from_head = q_body_from_eci.inverse() * p.heads[i].q_head_from_body.inverse();
        if let Some((a, b)) = brute_force_chord(r, &q_eci_from_head, p.cone_half_angle_rad) {
            let mid = 0.5 * (a + b) - p.heads[i].reference_phase_rad;
            let mid = (mid + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                - std::f64::consts::PI;
            c.heads[i] = ScanChord {
                width_rad: b - a,
                mid_phase_rad: mid,
                valid: true,
            };
        }
    }
    c
}

#[test]
fn val_brute_force_sphere_zero_attitude_gives_zero() {
    let a = 7_204_086.2;
    let mut p = ConicalProcessingParams::default_two_head();
    p.nominal_orbit_radius_m = a;
    let mut worst = 0.0f64;
    for k in 0..24 {
        let u = k as f64 * 15.0 * RAD_PER_DEG;
        let (r, v) = circular(a, 98.68 * RAD_PER_DEG, u);
        let c = chords_for(&r, &v, &Vec3::zeros(), &p);
        assert!(c.heads[0].valid && c.heads[1].valid);
        let nav = EsNavContext {
            r_eci_m: r,
            v_eci_m_s: v,
            sin_sun_dec: -0.39,
        };
        for n in [Some(&nav), None] {
            let (ro, pi) = chords_to_roll_pitch(&c, n, &p).unwrap();
            worst = worst.max(ro.abs()).max(pi.abs());
        }
        // One head alone is also exact on a sphere.
        let p1 = ConicalProcessingParams { n_heads: 1, ..p };
        let (ro, pi) = chords_to_roll_pitch(&c, Some(&nav), &p1).unwrap();
        worst = worst.max(ro.abs()).max(pi.abs());
    }
    println!(
        "zero attitude, spherical Earth, circular orbit: max |roll|,|pitch| = {worst:.2e} rad"
    );
    assert!(worst < 1e-9, "{worst}");
}

#[test]
fn val_brute_force_sphere_attitude_recovered() {
    let p = ConicalProcessingParams::default_two_head();
    let mut worst = 0.0f64;
    for (k, att_deg) in [
        [0.5, 0.0],
        [0.0, -0.7],
        [-1.2, 0.9],
        [2.0, 2.0],
        [-0.05, 0.03],
    ]
    .iter()
    .enumerate()
    {
        let att = Vec3::new(att_deg[0] * RAD_PER_DEG, att_deg[1] * RAD_PER_DEG, 0.0);
        let a = 6.9e6 + 1e5 * k as f64;
        let (r, v) = circular(a, 98.68 * RAD_PER_DEG, 0.7 * k as f64);
        let nav = EsNavContext {
            r_eci_m: r,
            v_eci_m_s: v,
            sin_sun_dec: 0.0,
        };
        for n_heads in [2u8, 1] {
            let pp = ConicalProcessingParams { n_heads, ..p };
            let c = chords_for(&r, &v, &att, &pp);
            let (ro, pi) = chords_to_roll_pitch(&c, Some(&nav), &pp).unwrap();
            worst = worst.max((ro - att.x).abs()).max((pi - att.y).abs());
        }
    }
    println!(
        "attitude recovery on a sphere: max error {:.2e} rad ({:.1e} deg)",
        worst,
        worst * DEG_PER_RAD
    );
    assert!(worst < 1e-9, "{worst}");
}

#[test]
fn val_two_heads_cancel_a_common_mode_horizon_error() {
    // A 10 km error in the nominal horizon height (common-mode ρ error, ~0.18°):
    // with two heads the roll is unaffected to first order, with one it is not.
    let a = 7_204_086.2;
    let (r, v) = circular(a, 98.68 * RAD_PER_DEG, 0.3);
    let nav = EsNavContext {
        r_eci_m: r,
        v_eci_m_s: v,
        sin_sun_dec: 0.0,
    };
    let att = Vec3::new(0.2 * RAD_PER_DEG, -0.1 * RAD_PER_DEG, 0.0);
    let mut p = ConicalProcessingParams::default_two_head();
    p.nominal_horizon_height_m = 50_000.0;
    let c = chords_for(&r, &v, &att, &p);
    let (ro2, pi2) = chords_to_roll_pitch(&c, Some(&nav), &p).unwrap();
    let p1 = ConicalProcessingParams { n_heads: 1, ..p };
    let (ro1, _) = chords_to_roll_pitch(&c, Some(&nav), &p1).unwrap();
    println!(
        "10 km horizon error: roll error 2 heads {:.2e}°, 1 head {:.3}°",
        (ro2 - att.x) * DEG_PER_RAD,
        (ro1 - att.x) * DEG_PER_RAD
    );
    // First-order cancellation: residual ∝ roll × Δρ (~1e-5°).
    assert!((ro2 - att.x).abs() * DEG_PER_RAD < 1e-3 && (pi2 - att.y).abs() < 1e-9);
    // One head: Δρ = 10 km / (r cos ρ) ≈ 0.17°, ∂η/∂ρ ≈ 1.25 ⇒ ≈ 0.2°.
    assert!(
        ((ro1 - att.x).abs() * DEG_PER_RAD - 0.21).abs() < 0.05,
        "{}",
        (ro1 - att.x) * DEG_PER_RAD
    );
}

#[test]
fn val_closed_form_width_derivative() {
    // ∂(Ω/2)/∂η = (sin γ cos η cos(Ω/2) − cos γ sin η) / (sin γ sin η sin(Ω/2))
    // (docs/model.md#conical-earth-sensor) vs a finite difference of nadir_angle_from_width.
    let (g, rho) = (45.0 * RAD_PER_DEG, 62.0 * RAD_PER_DEG);
    for eta_deg in [80.0, 90.0, 95.0] {
        let eta: f64 = eta_deg * RAD_PER_DEG;
        let ch = (rho.cos() - g.cos() * eta.cos()) / (g.sin() * eta.sin());
        let half = ch.acos();
        let dhalf_deta =
            (g.sin() * eta.cos() * ch - g.cos() * eta.sin()) / (g.sin() * eta.sin() * half.sin());
        let h = 1e-6;
        let e_p = nadir_angle_from_width(2.0 * (half + h), rho, g, eta).unwrap();
        let e_m = nadir_angle_from_width(2.0 * (half - h), rho, g, eta).unwrap();
        let fd = 2.0 * h / (e_p - e_m);
        assert!(
            (fd - dhalf_deta).abs() < 1e-6,
            "η {eta_deg}: fd {fd} closed form {dhalf_deta}"
        );
        let e0 = nadir_angle_from_width(2.0 * half, rho, g, eta).unwrap();
        assert!((e0 - eta).abs() < 1e-12);
    }
}

#[test]
fn val_corrections_are_the_uplinked_series_in_argument_of_latitude() {
    // u from r, v against the construction u of the circular orbit.
    for k in 0..12 {
        let u = -3.0 + 0.5 * k as f64;
        let (r, v) = circular(7.2e6, 98.68 * RAD_PER_DEG, u);
        let uu = argument_of_latitude_rad(&r, &v).unwrap();
        let d = (uu - u + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
            - std::f64::consts::PI;
        assert!(d.abs() < 1e-12, "u {u} got {uu}");
    }
    let mut roll = HarmonicCorrection::ZERO;
    roll.cos[0] = 1e-3;
    roll.sin[2] = 2e-3;
    roll.cos_per_sin_dec[1] = 4e-3;
    let mut pitch = HarmonicCorrection::ZERO;
    pitch.cos[2] = -3e-3;
    let mut p = ConicalProcessingParams::default_two_head();
    p.corrections = [roll, pitch];
    let u = 0.4;
    let s = -0.39;
    let (r, v) = circular(7_204_086.2, 98.68 * RAD_PER_DEG, u);
    let nav = EsNavContext {
        r_eci_m: r,
        v_eci_m_s: v,
        sin_sun_dec: s,
    };
    let (cr, cp) = systematic_correction_rad(&nav, &p).unwrap();
    let er = 1e-3 + 2e-3 * (2.0 * u).sin() + 4e-3 * s * u.cos();
    let ep = -3e-3 * (2.0 * u).cos();
    assert!((cr - er).abs() < 1e-15 && (cp - ep).abs() < 1e-15);
    // Applied: zero attitude on a sphere reads −correction; off: 0.
    let c = chords_for(&r, &v, &Vec3::zeros(), &p);
    p.apply_corrections = true;
    let (ro, pi) = chords_to_roll_pitch(&c, Some(&nav), &p).unwrap();
    assert!((ro + er).abs() < 1e-9 && (pi + ep).abs() < 1e-9);
    // Without an orbit the corrections cannot be evaluated and are skipped.
    p.nominal_orbit_radius_m = 7_204_086.2;
    let (ro, _) = chords_to_roll_pitch(&c, None, &p).unwrap();
    assert!(ro.abs() < 1e-9);
    // without_harmonic removes one k.
    let r2 = roll.without_harmonic(2);
    assert_eq!(r2.sin[2], 0.0);
    assert_eq!(r2.cos[0], 1e-3);
}

#[test]
fn bad_chords_give_none_not_a_panic() {
    let p = ConicalProcessingParams::default_two_head();
    let bad = |w: f64, m: f64, valid: bool, n: u8| EarthSensorChords {
        t_ns: 0,
        heads: [ScanChord {
            width_rad: w,
            mid_phase_rad: m,
            valid,
        }; 2],
        n_heads: n,
    };
    assert!(chords_to_roll_pitch(&bad(1.7, 0.0, false, 2), None, &p).is_none());
    assert!(chords_to_roll_pitch(&bad(f64::NAN, 0.0, true, 2), None, &p).is_none());
    assert!(chords_to_roll_pitch(&bad(1.7, f64::INFINITY, true, 2), None, &p).is_none());
    assert!(chords_to_roll_pitch(&bad(1.7, 0.0, true, 0), None, &p).is_none());
    let nav = EsNavContext {
        r_eci_m: Vec3::new(1.0, 0.0, 0.0),
        v_eci_m_s: Vec3::zeros(),
        sin_sun_dec: 0.0,
    };
    assert!(chords_to_roll_pitch(&bad(1.7, 0.0, true, 2), Some(&nav), &p).is_none());
}

#[test]
fn invalid_processing_parameters_name_the_field() {
    let base = ConicalProcessingParams::default_two_head();
    assert!(base.validate().is_ok());
    let mut p = base;
    p.cone_half_angle_rad = 0.0;
    assert_eq!(
        p.validate().unwrap_err().field,
        "es_processing.cone_half_angle_rad"
    );
    let mut p = base;
    p.n_heads = 0;
    assert_eq!(p.validate().unwrap_err().field, "es_processing.n_heads");
    let mut p = base;
    p.nominal_horizon_height_m = -5.0;
    assert_eq!(
        p.validate().unwrap_err().field,
        "es_processing.nominal_horizon_height_m"
    );
    let mut p = base;
    p.nominal_orbit_radius_m = 6.0e6;
    assert_eq!(
        p.validate().unwrap_err().field,
        "es_processing.nominal_orbit_radius_m"
    );
    let mut p = base;
    p.corrections[1].sin[3] = f64::NAN;
    assert_eq!(p.validate().unwrap_err().field, "es_processing.corrections");
    let mut p = base;
    p.heads[1].reference_phase_rad = 10.0;
    let e = p.validate().unwrap_err();
    assert_eq!(e.field, "es_processing.heads.reference_phase_rad");
    assert_eq!(e.value, 10.0);
}
