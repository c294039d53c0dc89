//! # Onboard Greenwich sidereal angle (flight copy)
//!
//! Greenwich mean sidereal time, IAU 1982 model, as in ERFA `eraGmst82` /
//! SOFA `iauGmst82` (Aoki et al. 1982, with the 1984 correction to the
//! constant), used onboard to rotate SPS fixes from ECEF to ECI. Written for
//! the flight software independently of the truth side's time/frames code.
//!
//! **Inputs:** UT1 Julian date split in two parts (any split; e.g. whole
//! day + fraction). Onboard UT1 = UTC (docs/model.md#conventions: |UT1 − UTC| < 0.9 s, i.e.
//! < 0.004° about the pole — accepted and documented).
//! **Output:** GMST in rad, in [0, 2π).
//!
//! ## Equations (ERFA gmst82)
//!
//! ```text
//! T    = (JD_UT1 − 2451545.0) / 36525                         (Julian centuries)
//! f    = 86400 · (frac(d1) + frac(d2))                        (s, UT1 fraction of day)
//! GMST = 2π/86400 · ( 24110.54841 − 43200
//!                     + (8640184.812866 + (0.093104 − 6.2e-6 T) T) T + f )   mod 2π
//! ```
//!
//! The −43200 s accounts for JD starting at noon; the `f` term is the UT1
//! day fraction times 1 (the 1.00273790935 sidereal/solar ratio is carried by
//! the `B·T` term, evaluated at the full `T`). Precision: the two-part date
//! keeps ~1e-11 rad for dates near 2000; the ERFA test value is matched to
//! < 1e-12 rad.
//!
//! ## Limitations
//! * Mean sidereal time: no equation of the equinoxes (≤ 1.1 s ≈ 0.005°),
//!   consistent with docs/model.md#conventions (ECI = GCRF axes with precession/nutation
//!   neglected).
//!
//! **Verified by** `val_erfa_onboard_gmst82` (ERFA-generated table
//! `validation/data/gmst_erfa.csv`, 1e-9 rad), `val_erfa_testvalue_gmst82`
//! (the value in ERFA's own `t_erfa_c.c`) and
//! `val_vallado_example_gmst82` (Vallado, Ex. 3-5).

use core::f64::consts::PI;

/// Seconds per day.
const DAYSEC: f64 = 86_400.0;
/// Reference epoch J2000.0, JD.
const DJ00: f64 = 2_451_545.0;
/// Days per Julian century.
const DJC: f64 = 36_525.0;
/// Seconds of time to radians.
const DS2R: f64 = 2.0 * PI / DAYSEC;

/// GMST (IAU 1982), rad in [0, 2π), from a two-part UT1 Julian date
/// `jd_ut1_whole + jd_ut1_frac`. Non-finite input gives NaN (never panics).
pub fn gmst82_rad(jd_ut1_whole: f64, jd_ut1_frac: f64) -> f64 {
    const A: f64 = 24_110.548_41 - DAYSEC / 2.0;
    const B: f64 = 8_640_184.812_866;
    const C: f64 = 0.093_104;
    const D: f64 = -6.2e-6;
    let (d1, d2) = if jd_ut1_whole < jd_ut1_frac {
        (jd_ut1_whole, jd_ut1_frac)
    } else {
        (jd_ut1_frac, jd_ut1_whole)
    };
    let t = (d1 + (d2 - DJ00)) / DJC;
    // fmod(x, 1) = x − trunc(x) exactly (the fractional part of a double is representable and
    // the subtraction is exact), without libm's general fmod loop.
    let frac = |x: f64| x - libm::trunc(x);
    let f = DAYSEC * (frac(d1) + frac(d2));
    wrap_two_pi(DS2R * ((A + (B + (C + D * t) * t) * t) + f))
}

/// GMST (rad, [0, 2π)) at onboard time `t_ns` after the epoch
/// `epoch_jd_utc = (whole, frac)` (UTC JD), with UT1 = UTC. The elapsed time
/// is split into whole days and a remainder so that long runs keep full
/// precision.
pub fn gmst82_at_rad(epoch_jd_utc: (f64, f64), t_ns: i64) -> f64 {
    const NS_PER_DAY: i64 = 86_400 * 1_000_000_000;
    let days = t_ns.div_euclid(NS_PER_DAY);
    let rem_ns = t_ns.rem_euclid(NS_PER_DAY);
    let frac = epoch_jd_utc.1 + (rem_ns as f64) / (NS_PER_DAY as f64);
    gmst82_rad(epoch_jd_utc.0 + days as f64, frac)
}

/// `a` reduced to [0, 2π) (ERFA `eraAnp`).
#[inline]
pub fn wrap_two_pi(a: f64) -> f64 {
    let two_pi = 2.0 * PI;
    let mut w = libm::fmod(a, two_pi);
    if w < 0.0 {
        w += two_pi;
    }
    if w >= two_pi {
        w -= two_pi;
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ERFA's own regression value (`t_erfa_c.c`, `t_gmst82`):
    /// eraGmst82(2400000.5, 53736.0) = 1.754174981860675096 rad, tol 1e-12.
    #[test]
    fn fractional_part_equals_fmod() {
        for x in [
            2_452_275.5,
            0.159_722_222_222_222_2,
            -0.75,
            53_736.0,
            1e-300,
            -2_400_000.499_999_999,
            4.5e15,
        ] {
            let fr = x - libm::trunc(x);
            assert_eq!(fr, libm::fmod(x, 1.0), "{x}");
        }
    }

    #[test]
    fn val_erfa_testvalue_gmst82() {
        let g = gmst82_rad(2_400_000.5, 53_736.0);
        assert!((g - 1.754_174_981_860_675).abs() < 1e-12, "{g}");
        // Order of the two parts does not matter.
        let g2 = gmst82_rad(53_736.0, 2_400_000.5);
        assert!((g2 - g).abs() < 1e-12);
    }

    /// Vallado, Fundamentals of Astrodynamics (4th ed.), Example 3-5:
    /// 1992 Aug 20 12:14:00 UT1 → GMST = 152.578 787 810°.
    #[test]
    fn val_vallado_example_gmst82() {
        // JD 2448854.5 is 1992-08-20 0h UT1.
        let g = gmst82_rad(2_448_854.5, (12.0 + 14.0 / 60.0) / 24.0);
        let deg = g.to_degrees();
        assert!((deg - 152.578_787_810).abs() < 2e-6, "{deg}");
    }

    #[test]
    fn gmst_at_matches_direct_split_and_wraps() {
        let epoch = (2_452_275.5, 230.0 / 1440.0);
        let t_ns = 91_213_900_000_000_i64 + 3 * 86_400 * 1_000_000_000;
        let direct = gmst82_rad(epoch.0, epoch.1 + t_ns as f64 * 1e-9 / 86_400.0);
        let split = gmst82_at_rad(epoch, t_ns);
        assert!((direct - split).abs() < 1e-9);
        assert!((0.0..2.0 * PI).contains(&split));
        assert!(gmst82_rad(f64::NAN, 0.0).is_nan());
    }
}
