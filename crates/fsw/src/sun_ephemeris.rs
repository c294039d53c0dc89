//! # Onboard low-precision Sun ephemeris (flight copy)
//!
//! Unit vector Earth → Sun in ECI (GCRF/J2000 mean-equator axes, docs/model.md#conventions),
//! for predicting the digital-sun-sensor measurement. Written for the flight
//! software independently of the truth side's ephemeris.
//!
//! **Input:** Julian date, Terrestrial Time (`jd_tt`). Onboard time is UTC;
//! use [`jd_tt_from_utc`] with `TT − UTC` as a parameter
//! ([`TT_MINUS_UTC_2002_S`] = 64.184 s for the paper's 2002 epoch: TAI − UTC
//! = 32 s from 1999-01-01 to 2005-12-31, plus TT − TAI = 32.184 s).
//! **Output:** unit vector, ECI (J2000 axes); [`sun_dir_eci`] is the
//! **apparent** direction (with annual aberration: what a sun sensor sees),
//! [`sun_dir_eci_geometric`] the geometric one; [`sun_distance_au`].
//!
//! ## Equations
//!
//! Geometric longitude of the Sun, mean ecliptic and equinox of date, from
//! Newcomb's *Tables of the Sun* truncated to the terms ≥ 1″ (the RGO
//! "low-precision Sun" of B. Emerson, as used e.g. by the IDL astrolib
//! `sunpos`, whose accuracy P. Wallace measured at 6.4″ max / 2.2″ RMS for
//! 1950–2050), with `T` Julian centuries TT from 1900 Jan 0.5 (JD 2415020.0),
//! angles in degrees, terms in arcseconds:
//!
//! ```text
//! M_E = 358.475844 + 35999.049750 T      L = 279.696678 + 36000.768925 T
//! M_V = 212.603219 + 58517.803875 T      M_M = 319.529425 + 19139.858500 T
//! M_J = 225.328328 + 3034.6920239 T      D  = 350.7376814 + 445267.11422 T
//! λ = L + (6910.1 − 17.2 T) sin M_E + 72.3 sin 2M_E                    (equation of centre)
//!       + Σ_Venus A cos(φ + k M_V + k' M_E) + Σ_Mars … + Σ_Jupiter …    (tables VENUS, MARS, JUPITER)
//!       + 6.5 sin D                                                     (Earth–Moon barycentre)
//!       + 6.4 sin(231.19 + 20.20 T)                                     (long period)
//! λ_app = λ − 20.4898″/R                                               (annual aberration)
//! ```
//!
//! R (AU) from Meeus, *Astronomical Algorithms* ch. 25 (low accuracy):
//! `R = 1.000001018 (1 − e²)/(1 + e cos(M + C))`. The direction on the
//! ecliptic of date, `(cos λ, cos ε_A sin λ, sin ε_A sin λ)` with the IAU 1976
//! mean obliquity of date ε_A, is rotated to J2000 axes with the IAU 1976
//! precession (Lieske 1977): `u_J2000 = Pᵀ u_date`, `P = R3(−z) R2(θ) R3(−ζ)`.
//!
//! ## Assumptions / limitations
//! * Ecliptic latitude of the Sun taken as 0 w.r.t. the ecliptic of date
//!   (true value < 1.2″); no nutation (GCRF axes are not "of date");
//!   geocentric (the 0.0014° diurnal aberration from the spacecraft's
//!   7.5 km/s is neglected; parallax < 0.0001°); FK4/FK5 equinox offset
//!   (< 0.1″) neglected.
//! * Measured against skyfield/DE421 (apparent, GCRS): 0.00023° max over
//!   the scenario's 2 days (2002-01-01, `val_skyfield_onboard_sun`), and
//!   0.0016° max (5.8″) over 1998–2030 sampled every 3.7 days (one-off check
//!   with the project's skyfield, not in the test suite). The simpler Meeus
//!   ch. 25 longitude gave 0.0044° on the 2 days and 0.0088° over 1998–2030.
//!
//! **Verified by** `tests/val_fsw_frontend.rs::val_skyfield_onboard_sun`
//! (skyfield + JPL DE421, `validation/data/sun_skyfield_de421.csv`),
//! `val_astronomical_almanac_1982_sun` (AA apparent RA/Dec of 1982 May 1)
//! and `val_meeus_example_25a_sun` (the distance formula).

use nadir_geometry::consts::RAD_PER_DEG;
use nadir_geometry::{Mat3, Vec3};

/// TT − UTC in 2002 (TAI − UTC = 32 s, TT − TAI = 32.184 s), s.
pub const TT_MINUS_UTC_2002_S: f64 = 64.184;
/// J2000 mean obliquity of the ecliptic, rad (IAU 1976: 84381.448″).
pub const OBLIQUITY_J2000_RAD: f64 = 23.439_291_1 * RAD_PER_DEG;
/// Annual aberration constant, rad (20.49552″ × (1 − e²)^½ ≈ 20.4898″ at 1 AU).
const ABERRATION_RAD: f64 = 20.4898 / 3600.0 * RAD_PER_DEG;

/// JD (TT) from a two-part UTC Julian date and `TT − UTC` (s).
#[inline]
pub fn jd_tt_from_utc(jd_utc_whole: f64, jd_utc_frac: f64, tt_minus_utc_s: f64) -> f64 {
    jd_utc_whole + (jd_utc_frac + tt_minus_utc_s / 86_400.0)
}

/// JD (TT) at onboard time `t_ns` after the UTC epoch `(whole, frac)`.
#[inline]
pub fn jd_tt_at(epoch_jd_utc: (f64, f64), t_ns: i64, tt_minus_utc_s: f64) -> f64 {
    jd_tt_from_utc(
        epoch_jd_utc.0,
        epoch_jd_utc.1 + (t_ns as f64) * 1e-9 / 86_400.0,
        tt_minus_utc_s,
    )
}

/// Meeus ch. 25 (low accuracy): geometric true longitude of the Sun, mean
/// equinox of date (deg, not reduced to [0, 360); only tested, not used:
/// the longitude comes from Newcomb's series), and the distance (AU, used),
/// at `t` Julian centuries TT from J2000.
fn meeus_true_longitude(t: f64) -> (f64, f64) {
    let l0 = 280.466_46 + (36_000.769_83 + 0.000_303_2 * t) * t;
    let m_deg = 357.529_11 + (35_999.050_29 - 0.000_153_7 * t) * t;
    let m = libm::fmod(m_deg, 360.0) * RAD_PER_DEG;
    let e = 0.016_708_634 - (0.000_042_037 + 0.000_000_126_7 * t) * t;
    let c = (1.914_602 - (0.004_817 + 0.000_014 * t) * t) * libm::sin(m)
        + (0.019_993 - 0.000_101 * t) * libm::sin(2.0 * m)
        + 0.000_289 * libm::sin(3.0 * m);
    let nu = m + c * RAD_PER_DEG;
    let r_au = 1.000_001_018 * (1.0 - e * e) / (1.0 + e * libm::cos(nu));
    (l0 + c, r_au)
}

/// Planetary perturbation term of Newcomb's Sun: `A cos(φ + k_p M_p + k_e M_E)`,
/// (A ″, φ °, k_p, k_e).
type Term = (f64, f64, f64, f64);
/// Venus (M_p = M_V).
const VENUS: [Term; 5] = [
    (4.8, 299.1017, 1.0, -1.0),
    (5.5, 148.3133, 2.0, -2.0),
    (2.5, 315.9433, 2.0, -3.0),
    (1.6, 345.2533, 3.0, -4.0),
    (1.0, 318.15, 3.0, -5.0),
];
/// Mars (M_p = M_M).
const MARS: [Term; 2] = [(2.0, 343.8883, -2.0, 2.0), (1.8, 200.4017, -2.0, 1.0)];
/// Jupiter (M_p = M_J).
const JUPITER: [Term; 4] = [
    (7.2, 179.5317, -1.0, 1.0),
    (2.6, 263.2167, -1.0, 0.0),
    (2.7, 87.1450, -2.0, 2.0),
    (1.6, 109.4933, -2.0, 1.0),
];

/// `x` mod 360 (deg), computed on the large linear term only.
#[inline]
fn lin_deg(c0: f64, rate: f64, t: f64) -> f64 {
    c0 + libm::fmod(rate * t, 360.0)
}

#[inline]
fn sum_terms(terms: &[Term], m_p_deg: f64, m_e_deg: f64) -> f64 {
    terms.iter().fold(0.0, |acc, &(a, phi, kp, ke)| {
        acc + a * libm::cos((phi + kp * m_p_deg + ke * m_e_deg) * RAD_PER_DEG)
    })
}

/// Newcomb's Sun, truncated: geometric longitude of the Sun, mean equinox
/// of date, deg, at `t` Julian centuries (TT) from 1900 Jan 0.5
/// (JD 2415020.0). Terms of the module docs.
fn newcomb_longitude_of_date_deg(t: f64) -> f64 {
    let m_e = lin_deg(358.475_844, 35_999.049_750, t);
    let mut l_arcsec = lin_deg(279.696_678, 36_000.768_925, t) * 3600.0;
    l_arcsec += (6910.1 - 17.2 * t) * libm::sin(m_e * RAD_PER_DEG)
        + 72.3 * libm::sin(2.0 * m_e * RAD_PER_DEG);
    l_arcsec += sum_terms(&VENUS, lin_deg(212.603_219, 58_517.803_875, t), m_e);
    l_arcsec += sum_terms(&MARS, lin_deg(319.529_425, 19_139.858_500, t), m_e);
    l_arcsec += sum_terms(&JUPITER, lin_deg(225.328_328, 3_034.692_023_9, t), m_e);
    l_arcsec += 6.5 * libm::sin(lin_deg(350.737_681_4, 445_267.114_22, t) * RAD_PER_DEG);
    l_arcsec += 6.4 * libm::sin((231.19 + 20.20 * t) * RAD_PER_DEG);
    l_arcsec / 3600.0
}

/// Ecliptic longitudes of date (rad): (geometric, apparent), the distance
/// (AU), and `T` (Julian centuries TT from J2000).
fn sun_longitude_of_date(jd_tt: f64) -> (f64, f64, f64, f64) {
    let t2000 = (jd_tt - 2_451_545.0) / 36_525.0;
    let t1900 = (jd_tt - 2_415_020.0) / 36_525.0;
    let (_, r_au) = meeus_true_longitude(t2000);
    let lam = libm::fmod(newcomb_longitude_of_date_deg(t1900), 360.0) * RAD_PER_DEG;
    (lam, lam - ABERRATION_RAD / r_au, r_au, t2000)
}

/// Coordinate rotation about z: `R3(a) = [[c, s, 0], [−s, c, 0], [0, 0, 1]]`.
#[inline]
fn r3(a: f64) -> Mat3 {
    let (s, c) = (libm::sin(a), libm::cos(a));
    Mat3::new(c, s, 0.0, -s, c, 0.0, 0.0, 0.0, 1.0)
}

/// Coordinate rotation about y: `R2(a) = [[c, 0, −s], [0, 1, 0], [s, 0, c]]`.
#[inline]
fn r2(a: f64) -> Mat3 {
    let (s, c) = (libm::sin(a), libm::cos(a));
    Mat3::new(c, 0.0, -s, 0.0, 1.0, 0.0, s, 0.0, c)
}

/// Unit vector (J2000 mean equator and equinox) of a point on the mean
/// ecliptic of date at longitude `lam` (rad), `t` Julian centuries from
/// J2000: mean obliquity of date, then the IAU 1976 precession transposed.
fn ecliptic_of_date_to_eci(lam: f64, t: f64) -> Vec3 {
    const AS2R: f64 = RAD_PER_DEG / 3600.0;
    let eps = (84_381.448 + (-46.8150 + (-0.000_59 + 0.001_813 * t) * t) * t) * AS2R;
    let (s, c) = (libm::sin(lam), libm::cos(lam));
    let u_date = Vec3::new(c, libm::cos(eps) * s, libm::sin(eps) * s);
    let zeta = (2306.2181 + (0.301_88 + 0.017_998 * t) * t) * t * AS2R;
    let z = (2306.2181 + (1.094_68 + 0.018_203 * t) * t) * t * AS2R;
    let theta = (2004.3109 + (-0.426_65 - 0.041_833 * t) * t) * t * AS2R;
    // P (J2000 → of date) = R3(−z) R2(θ) R3(−ζ); J2000 = Pᵀ · of date.
    let p = r3(-z) * r2(theta) * r3(-zeta);
    p.transpose() * u_date
}

/// Apparent Sun direction (unit, ECI/J2000 axes, annual aberration
/// included) at `jd_tt`. Non-finite input gives NaN components.
pub fn sun_dir_eci(jd_tt: f64) -> Vec3 {
    let (_, lam_app, _, t) = sun_longitude_of_date(jd_tt);
    ecliptic_of_date_to_eci(lam_app, t)
}

/// Geometric Sun direction (unit, ECI/J2000 axes) at `jd_tt`.
pub fn sun_dir_eci_geometric(jd_tt: f64) -> Vec3 {
    let (lam, _, _, t) = sun_longitude_of_date(jd_tt);
    ecliptic_of_date_to_eci(lam, t)
}

/// Earth–Sun distance, AU.
pub fn sun_distance_au(jd_tt: f64) -> f64 {
    sun_longitude_of_date(jd_tt).2
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Meeus, Astronomical Algorithms, Example 25.a: 1992 Oct 13.0 TD
    /// (JDE 2448908.5): ☉ = 199.90988° (true geometric longitude, equinox of
    /// date), R = 0.99766 AU.
    #[test]
    fn val_meeus_example_25a_sun() {
        let t = (2_448_908.5 - 2_451_545.0) / 36_525.0;
        let (lam, r) = meeus_true_longitude(t);
        assert!((lam.rem_euclid(360.0) - 199.909_88).abs() < 1e-5, "{lam}");
        assert!((r - 0.997_66).abs() < 1e-5, "{r}");
    }

    /// Astronomical Almanac 1982: Sun at 1982 May 1, 0h TT (JD 2445090.5),
    /// apparent RA 02h31m32.58s, Dec +14°54′34.9″ (true equator and equinox
    /// of date). The test adds the low-precision nutation (Meeus ch. 22) to
    /// the onboard longitude of date.
    #[test]
    fn val_astronomical_almanac_1982_sun() {
        let jd = 2_445_090.5;
        let (_, lam_app, _, t) = sun_longitude_of_date(jd);
        let d2r = RAD_PER_DEG;
        let as2r = d2r / 3600.0;
        let om = (125.044_52 - 1_934.136_261 * t) * d2r;
        let l = (280.4665 + 36_000.769_8 * t) * d2r;
        let lp = (218.3165 + 481_267.881_3 * t) * d2r;
        let dpsi = (-17.20 * om.sin() - 1.32 * (2.0 * l).sin() - 0.23 * (2.0 * lp).sin()
            + 0.21 * (2.0 * om).sin())
            * as2r;
        let deps = (9.20 * om.cos() + 0.57 * (2.0 * l).cos() + 0.10 * (2.0 * lp).cos()
            - 0.09 * (2.0 * om).cos())
            * as2r;
        let eps = (84_381.448 - 46.8150 * t) * as2r + deps;
        let lam = lam_app + dpsi;
        let ra = (eps.cos() * lam.sin())
            .atan2(lam.cos())
            .rem_euclid(2.0 * core::f64::consts::PI);
        let dec = (eps.sin() * lam.sin()).asin();
        let ra_ref = (2.0 + 31.0 / 60.0 + 32.58 / 3600.0) * 15.0 * d2r;
        let dec_ref = (14.0 + 54.0 / 60.0 + 34.9 / 3600.0) * d2r;
        let dra = (ra - ra_ref) * dec.cos() / as2r;
        let ddec = (dec - dec_ref) / as2r;
        assert!(
            dra.abs() < 2.0 && ddec.abs() < 2.0,
            "dRA cos δ = {dra}″, dDec = {ddec}″"
        );
    }

    #[test]
    fn unit_and_nan() {
        let u = sun_dir_eci(2_452_275.66);
        assert!((u.norm() - 1.0).abs() < 1e-15);
        assert!(sun_dir_eci(f64::NAN).x.is_nan());
        // Around 2002-01-01 the Sun is near RA 18h45m, Dec −23°: y < 0, z < 0.
        assert!(u.y < -0.85 && u.z < -0.35);
    }
}
