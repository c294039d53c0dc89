//! # Frames: ECI, ECEF, geodetic, orbit-frame rate
//!
//! * `eci`: Earth-centred inertial with GCRF/J2000 axes. **Precession and
//!   nutation are neglected** in the ECI↔ECEF rotation (docs/model.md#conventions): ECEF is
//!   obtained from ECI by a single rotation about z by GMST. Over a one-day run
//!   this makes "ECEF" differ from ITRF by the accumulated precession since
//!   J2000 (~0.03° in 2002) — consistent inside nadir, which is all that matters
//!   for the closed loop (truth and the onboard SPS conversion use the same
//!   convention).
//! * `ecef`: `r_eci = R3(−GMST) r_ecef`, `v_eci = R3(−GMST)(v_ecef + ω_E × r_ecef)`,
//!   ω_E = [`OMEGA_EARTH_RAD_S`] ẑ; UT1 = UTC; no polar motion.
//!   `R3(θ)` is the frame rotation `[[c, s, 0], [−s, c, 0], [0, 0, 1]]`.
//! * GMST: IAU 1982 (Aoki et al. 1982), exactly the ERFA `eraGmst82` formula:
//!   `GMST = 2π/86400 · (24110.54841 − 43200 + (8640184.812866 + (0.093104 − 6.2e-6 T) T) T + 86400 (frac(d1) + frac(d2)))`,
//!   `T = (d1 + (d2 − 2451545)) / 36525`, with the UT1 Julian date split as `d1 + d2`.
//! * Geodetic latitude/longitude/height on WGS-84 (a = [`R_EARTH_M`], f =
//!   [`WGS84_F`]): fixed-point iteration `φ ← atan2(z + e² N(φ) sin φ, p)` to
//!   convergence (|Δφ| < 1e-14 rad), exact to rounding; height from the
//!   numerically stable form `h = p cos φ + z sin φ − a²/N`.
//! * Orbit-frame angular velocity (CCSDS LVLH, docs/model.md#conventions):
//!   [`omega_orbit_wrt_eci_in_orbit`].
//! * References: ERFA `gmst82.c`; Vallado, *Fundamentals of Astrodynamics*,
//!   §3.7 (ECEF↔geodetic); docs/model.md#conventions.
//! * Tests: `tests/val_world.rs::val_erfa_gmst82` (1e-9 rad vs ERFA), unit tests
//!   here (ECEF round trips, v transform vs finite differences of r, geodetic
//!   round trip against the closed-form forward map).

use crate::{Mat3, Vec3};
use nadir_geometry::consts::{OMEGA_EARTH_RAD_S, R_EARTH_M, WGS84_F};

const TAU: f64 = core::f64::consts::TAU;
const DJ00: f64 = 2_451_545.0;
const DJC: f64 = 36_525.0;
const DAYSEC: f64 = 86_400.0;
const DS2R: f64 = TAU / DAYSEC;

/// Angular velocity of the CCSDS LVLH frame w.r.t. ECI in orbit components,
/// rad/s: ω = (0, −h/r², −r·a_h/h), a_h = a·ĥ (docs/model.md#conventions, from ḣ = r × a).
pub fn omega_orbit_wrt_eci_in_orbit(r_eci_m: &Vec3, v_eci_m_s: &Vec3, a_eci_m_s2: &Vec3) -> Vec3 {
    let r = r_eci_m.norm();
    let h_vec = r_eci_m.cross(v_eci_m_s);
    let h = h_vec.norm();
    let a_h = a_eci_m_s2.dot(&(h_vec / h));
    Vec3::new(0.0, -h / (r * r), -r * a_h / h)
}

/// Fractional part in [0, 1) (ERFA uses `fmod`, which for positive JDs is the same).
/// (Without SSE4.1 `f64::floor` is a libm call; the integer truncation is
/// exact for |x| < 2^63 and much faster on the hot path.)
#[inline]
fn frac(x: f64) -> f64 {
    let t = x - (x as i64) as f64;
    if t < 0.0 {
        t + 1.0
    } else {
        t
    }
}

/// Normalise an angle to [0, 2π).
#[inline]
pub fn wrap_2pi(a: f64) -> f64 {
    let w = a - ((a * (1.0 / TAU)) as i64) as f64 * TAU;
    let w = if w < 0.0 { w + TAU } else { w };
    if w >= TAU {
        w - TAU
    } else {
        w
    }
}

/// Greenwich mean sidereal time, IAU 1982 model, rad in [0, 2π), from the UT1
/// Julian date split as `jd_whole + jd_frac` (here UT1 = UTC). Same formula as
/// ERFA `eraGmst82(dj1, dj2)`.
pub fn gmst82_rad(jd_whole: f64, jd_frac: f64) -> f64 {
    const A: f64 = 24_110.548_41 - DAYSEC / 2.0;
    const B: f64 = 8_640_184.812_866;
    const C: f64 = 0.093_104;
    const D: f64 = -6.2e-6;
    let (d1, d2) = if jd_whole < jd_frac {
        (jd_whole, jd_frac)
    } else {
        (jd_frac, jd_whole)
    };
    let t = (d1 + (d2 - DJ00)) * (1.0 / DJC);
    let f = DAYSEC * (frac(d1) + frac(d2));
    wrap_2pi(DS2R * ((A + (B + (C + D * t) * t) * t) + f))
}

/// Frame rotation `R3(θ)` (maps coordinates into a frame rotated by +θ about z).
#[inline]
pub fn r3(theta: f64) -> Mat3 {
    let (s, c) = theta.sin_cos();
    Mat3::new(c, s, 0.0, -s, c, 0.0, 0.0, 0.0, 1.0)
}

/// Earth rotation vector, rad/s (ECEF and ECI: along z).
#[inline]
pub fn omega_earth() -> Vec3 {
    Vec3::new(0.0, 0.0, OMEGA_EARTH_RAD_S)
}

/// ECI position → ECEF: `r_ecef = R3(GMST) r_eci`.
#[inline]
pub fn eci_to_ecef_pos(r_eci_m: &Vec3, gmst_rad: f64) -> Vec3 {
    r3(gmst_rad) * r_eci_m
}

/// ECEF position → ECI: `r_eci = R3(−GMST) r_ecef`.
#[inline]
pub fn ecef_to_eci_pos(r_ecef_m: &Vec3, gmst_rad: f64) -> Vec3 {
    r3(-gmst_rad) * r_ecef_m
}

/// ECI state → ECEF state: `r_ecef = R3(g) r_eci`, `v_ecef = R3(g) v_eci − ω_E × r_ecef`.
pub fn eci_to_ecef(r_eci_m: &Vec3, v_eci_m_s: &Vec3, gmst_rad: f64) -> (Vec3, Vec3) {
    let m = r3(gmst_rad);
    let r = m * r_eci_m;
    let v = m * v_eci_m_s - omega_earth().cross(&r);
    (r, v)
}

/// ECEF state → ECI state: `r_eci = R3(−g) r_ecef`, `v_eci = R3(−g)(v_ecef + ω_E × r_ecef)`.
pub fn ecef_to_eci(r_ecef_m: &Vec3, v_ecef_m_s: &Vec3, gmst_rad: f64) -> (Vec3, Vec3) {
    let m = r3(-gmst_rad);
    (
        m * r_ecef_m,
        m * (v_ecef_m_s + omega_earth().cross(r_ecef_m)),
    )
}

/// Geodetic coordinates on WGS-84.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Geodetic {
    /// Geodetic latitude, rad (−π/2..π/2).
    pub lat_rad: f64,
    /// Longitude, rad (−π..π], east positive.
    pub lon_rad: f64,
    /// Height above the ellipsoid, m.
    pub height_m: f64,
}

/// WGS-84 first eccentricity squared.
pub const WGS84_E2: f64 = WGS84_F * (2.0 - WGS84_F);

/// ECEF position → geodetic latitude, longitude, height (WGS-84), iterated to
/// convergence (< 1e-14 rad, at most 30 iterations).
pub fn ecef_to_geodetic(r_ecef_m: &Vec3) -> Geodetic {
    let (x, y, z) = (r_ecef_m.x, r_ecef_m.y, r_ecef_m.z);
    let p = x.hypot(y);
    let lon = y.atan2(x);
    let a = R_EARTH_M;
    let e2 = WGS84_E2;
    // Start from the geocentric-to-geodetic first guess.
    let mut lat = z.atan2(p * (1.0 - e2));
    for _ in 0..30 {
        let s = lat.sin();
        let n = a / (1.0 - e2 * s * s).sqrt();
        let next = (z + e2 * n * s).atan2(p);
        let done = (next - lat).abs() < 1e-14;
        lat = next;
        if done {
            break;
        }
    }
    let (s, c) = lat.sin_cos();
    let n = a / (1.0 - e2 * s * s).sqrt();
    let h = p * c + z * s - a * a / n;
    Geodetic {
        lat_rad: lat,
        lon_rad: lon,
        height_m: h,
    }
}

/// Height above the WGS-84 ellipsoid, m, without trigonometric functions:
/// the fixed-point iteration of [`ecef_to_geodetic`] on `(sin φ, cos φ)`
/// directly, `(sin φ, cos φ) ∝ (z + e² N sin φ, p)`, `N = a/√(1 − e² sin²φ)`,
/// from the start `∝ (z, p (1 − e²))`, three times, then
/// `h = p cos φ + z sin φ − a √(1 − e² sin²φ)`. The error in φ shrinks by about
/// e² ≈ 0.0067 per iteration and `h` is stationary in φ, so the height error
/// is second order in it: below 1e-6 m from the surface to GEO
/// (`tests::geodetic_height_matches_iterated_geodetic`). Independent of the
/// rotation about z, so an ECI position gives the same height.
pub fn geodetic_height_m(r_m: &Vec3) -> f64 {
    let (z, p) = (r_m.z, (r_m.x * r_m.x + r_m.y * r_m.y).sqrt());
    let e2 = WGS84_E2;
    let norm = |a: f64, b: f64| {
        let n = (a * a + b * b).sqrt();
        (a / n, b / n)
    };
    let (mut s, mut c) = norm(z, p * (1.0 - e2));
    for _ in 0..3 {
        let n = R_EARTH_M / (1.0 - e2 * s * s).sqrt();
        (s, c) = norm(z + e2 * n * s, p);
    }
    p * c + z * s - R_EARTH_M * (1.0 - e2 * s * s).sqrt()
}

/// Geodetic → ECEF (closed form, WGS-84).
pub fn geodetic_to_ecef(g: &Geodetic) -> Vec3 {
    let (s, c) = g.lat_rad.sin_cos();
    let n = R_EARTH_M / (1.0 - WGS84_E2 * s * s).sqrt();
    Vec3::new(
        (n + g.height_m) * c * g.lon_rad.cos(),
        (n + g.height_m) * c * g.lon_rad.sin(),
        (n * (1.0 - WGS84_E2) + g.height_m) * s,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn geodetic_height_matches_iterated_geodetic() {
        // Latitudes from pole to pole (incl. ±90°), heights from 0 to GEO.
        for lat_deg in [
            -90.0, -89.999, -75.0, -45.0, -10.0, 0.0, 0.001, 30.0, 60.0, 81.3, 89.99, 90.0,
        ] {
            for h in [0.0, 1.0e3, 400e3, 826e3, 2.0e4 * 1e3, 35_786e3] {
                let g = Geodetic {
                    lat_rad: f64::to_radians(lat_deg),
                    lon_rad: 0.7,
                    height_m: h,
                };
                let r = geodetic_to_ecef(&g);
                let got = geodetic_height_m(&r);
                assert!((got - h).abs() < 1e-6, "lat {lat_deg} h {h}: {got}");
                assert!((got - ecef_to_geodetic(&r).height_m).abs() < 1e-6);
            }
        }
    }

    #[test]
    fn closed_form_gmst_at_j2000() {
        // At JD(UT1) 2451545.0 GMST = 18h41m50.54841s = 280.46061837°.
        let g = gmst82_rad(2_451_545.0, 0.0);
        let expect = (18.0 * 3600.0 + 41.0 * 60.0 + 50.548_41) * DS2R;
        assert!((g - expect).abs() < 1e-12, "{g} vs {expect}");
        // Split independence.
        let g2 = gmst82_rad(2_451_544.5, 0.5);
        assert!((g - g2).abs() < 1e-12);
    }

    #[test]
    fn ecef_round_trip_and_velocity_is_derivative() {
        let r = Vec3::new(4.0e6, -3.0e6, 5.0e6);
        let v = Vec3::new(1.0e3, 6.0e3, -2.0e3);
        let g = 1.234;
        let (re, ve) = eci_to_ecef(&r, &v, g);
        let (r2, v2) = ecef_to_eci(&re, &ve, g);
        assert!((r2 - r).norm() < 1e-8 && (v2 - v).norm() < 1e-11);
        // v_ecef is the time derivative of r_ecef(t) = R3(g0 + ω t) (r + v t).
        let dt = 1e-3;
        let f = |t: f64| eci_to_ecef_pos(&(r + v * t), g + OMEGA_EARTH_RAD_S * t);
        let fd = (f(dt) - f(-dt)) / (2.0 * dt);
        assert!((fd - ve).norm() < 1e-5, "{}", (fd - ve).norm());
    }

    #[test]
    fn closed_form_geodetic_round_trip() {
        for &(lat_deg, lon_deg, h) in &[
            (0.0, 0.0, 0.0),
            (45.0, 10.0, 825e3),
            (-89.9, -170.0, 830e3),
            (89.99999, 30.0, 1e3),
            (-30.0, 179.0, 0.0),
        ] {
            let g = Geodetic {
                lat_rad: f64::to_radians(lat_deg),
                lon_rad: f64::to_radians(lon_deg),
                height_m: h,
            };
            let back = ecef_to_geodetic(&geodetic_to_ecef(&g));
            assert!((back.lat_rad - g.lat_rad).abs() < 1e-12, "lat {lat_deg}");
            assert!((back.lon_rad - g.lon_rad).abs() < 1e-12);
            assert!(
                (back.height_m - h).abs() < 1e-6,
                "h {} vs {h}",
                back.height_m
            );
        }
    }
}
