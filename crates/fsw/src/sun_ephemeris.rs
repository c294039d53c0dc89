//! # Onboard low-precision Sun ephemeris (flight copy)
//!
//! Unit vector Earth → Sun in ECI (GCRF/J2000 mean-equator axes, SPEC §1),
//! for predicting the digital-sun-sensor measurement. Written for the flight
//! software independently of the truth side's ephemeris.
//!
//! **Input:** Julian date, Terrestrial Time (`jd_tt`). Onboard time is UTC;
//! use [`jd_tt_from_utc`] with `TT − UTC` as a parameter
//! ([`TT_MINUS_UTC_2002_S`] = 32 s (TAI − UTC from 1999-01-01 to 2005-12-31)
//! + 32.184 s = 64.184 s for the paper's 2002 epoch).
//! **Output:** unit vector, ECI (J2000 axes); [`sun_dir_eci`] is the
//! **apparent** direction (with annual aberration: what a sun sensor sees),
//! [`sun_dir_eci_geometric`] the geometric one; [`sun_distance_au`].
//!
//! ## Equations (Meeus, *Astronomical Algorithms*, 2nd ed., ch. 25, "low accuracy")
//!
//! ```text
//! T  = (JD_TT − 2451545.0)/36525
//! L0 = 280.46646 + 36000.76983 T + 0.0003032 T²          (deg, mean longitude, mean equinox of date)
//! M  = 357.52911 + 35999.05029 T − 0.0001537 T²          (deg, mean anomaly)
//! e  = 0.016708634 − 0.000042037 T − 0.0000001267 T²
//! C  = (1.914602 − 0.004817 T − 0.000014 T²) sin M + (0.019993 − 0.000101 T) sin 2M + 0.000289 sin 3M
//! D  = 297.8501921 + 445267.1114034 T                     (deg, Moon's mean elongation, Meeus eq. 47.2)
//! λ_date = L0 + C + 6.44″ sin D                            (geometric true longitude, equinox of date;
//!                                                           the sin D term is the Earth's 4671 km offset
//!                                                           from the Earth–Moon barycentre, not in Meeus ch. 25)
//! λ_2000 = λ_date − 1.397° T                               (precession in longitude to the J2000 equinox, Meeus ch. 25)
//! R  = 1.000001018 (1 − e²)/(1 + e cos(M + C))             (AU)
//! λ_app = λ_2000 − 20.4898″/R                              (annual aberration)
//! u  = (cos λ, cos ε0 sin λ, sin ε0 sin λ),  ε0 = 23.4392911° (J2000 mean obliquity)
//! ```
//!
//! ## Assumptions / limitations
//! * Ecliptic latitude of the Sun taken as 0 (true value < 1.2″ w.r.t. the
//!   ecliptic of date; the J2000 ecliptic differs from the ecliptic of date by
//!   ~0.47″/yr); no nutation (GCRF axes, not "of date"); geocentric (the
//!   0.0014° diurnal aberration from the spacecraft's 7.5 km/s is neglected,
//!   parallax is < 0.0001°). Meeus quotes 0.01° for the longitude.
//!   Measured against skyfield/DE421, 2002-01-01 03:50 UTC + 2 days: max
//!   0.0030° (≈ 10.5″, a near-constant longitude error from the planetary
//!   perturbations the formula omits; 0.0044° without the lunar term).
//!
//! **Verified by** `tests/val_fsw_frontend.rs::val_skyfield_onboard_sun`
//! (skyfield + JPL DE421, `validation/data/sun_skyfield_de421.csv`) and
//! `val_meeus_example_25a_sun`.

use nadir_geometry::consts::RAD_PER_DEG;
use nadir_geometry::Vec3;

/// TT − UTC in 2002 (TAI − UTC = 32 s, TT − TAI = 32.184 s), s.
pub const TT_MINUS_UTC_2002_S: f64 = 64.184;
/// J2000 mean obliquity of the ecliptic, rad (IAU 1976: 84381.448″).
pub const OBLIQUITY_J2000_RAD: f64 = 23.439_291_1 * RAD_PER_DEG;
/// Annual aberration constant, rad (20.49552″ × (1 − e²)^½ ≈ 20.4898″ at 1 AU).
const ABERRATION_RAD: f64 = 20.4898 / 3600.0 * RAD_PER_DEG;

/// Lunar inequality amplitude, deg: 4671 km / 1 AU = 6.44″.
const LUNAR_TERM_DEG: f64 = 6.44 / 3600.0;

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
/// equinox of date (deg, not reduced to [0, 360)), and the distance (AU), at
/// `t` Julian centuries TT from J2000.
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

/// Ecliptic longitudes (rad, J2000 equinox): (geometric, apparent) and the
/// distance (AU).
fn sun_longitude(jd_tt: f64) -> (f64, f64, f64) {
    let t = (jd_tt - 2_451_545.0) / 36_525.0;
    let (lam_meeus_deg, r_au) = meeus_true_longitude(t);
    // Earth–Moon barycentre offset: the Earth sits 4671 km from the
    // barycentre, shifting the geocentric Sun by 6.44″ sin D (D: mean
    // elongation of the Moon, Meeus eq. 47.2).
    let d = libm::fmod(297.850_192_1 + 445_267.111_403_4 * t, 360.0) * RAD_PER_DEG;
    let lam_date_deg = lam_meeus_deg + LUNAR_TERM_DEG * libm::sin(d);
    let lam_2000 = libm::fmod(lam_date_deg - 1.397 * t, 360.0) * RAD_PER_DEG;
    (lam_2000, lam_2000 - ABERRATION_RAD / r_au, r_au)
}

#[inline]
fn ecliptic_to_eci(lam: f64) -> Vec3 {
    let (s, c) = (libm::sin(lam), libm::cos(lam));
    let (se, ce) = (
        libm::sin(OBLIQUITY_J2000_RAD),
        libm::cos(OBLIQUITY_J2000_RAD),
    );
    Vec3::new(c, ce * s, se * s)
}

/// Apparent Sun direction (unit, ECI/J2000 axes, annual aberration
/// included) at `jd_tt`. Non-finite input gives NaN components.
pub fn sun_dir_eci(jd_tt: f64) -> Vec3 {
    ecliptic_to_eci(sun_longitude(jd_tt).1)
}

/// Geometric Sun direction (unit, ECI/J2000 axes) at `jd_tt`.
pub fn sun_dir_eci_geometric(jd_tt: f64) -> Vec3 {
    ecliptic_to_eci(sun_longitude(jd_tt).0)
}

/// Earth–Sun distance, AU.
pub fn sun_distance_au(jd_tt: f64) -> f64 {
    sun_longitude(jd_tt).2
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

    #[test]
    fn unit_and_nan() {
        let u = sun_dir_eci(2_452_275.66);
        assert!((u.norm() - 1.0).abs() < 1e-15);
        assert!(sun_dir_eci(f64::NAN).x.is_nan());
        // Around 2002-01-01 the Sun is near RA 18h45m, Dec −23°: y < 0, z < 0.
        assert!(u.y < -0.85 && u.z < -0.35);
    }
}
