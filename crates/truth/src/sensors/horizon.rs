//! # Effective CO₂ horizon: an oblate ellipsoid that varies with season
//!
//! The conical-scan earth sensor ([`super::conical`]) triggers on the
//! 14–16 µm CO₂ radiance edge, which sits tens of kilometres above the solid
//! Earth and is not a raised copy of the geoid: it is lower over the (cold)
//! poles than over the equator, and lower over the winter hemisphere than over
//! the summer one. This module gives the horizon **as a triggering surface**:
//! an ellipsoid of revolution about the Earth's polar axis,
//!
//! ```text
//!   (x² + y²) / A² + (z − z0)² / B² = 1        (ECI or ECEF: only z matters)
//!   A(s)  = R_E + h0 + k_R · s                 equatorial radius
//!   f(s)  = f0 + k_f · s,   B = A (1 − f)      effective flattening, polar radius
//!   z0(s) = k_z · s                            centre shift along the polar axis
//!   s     = sin δ☉                             solar declination (season)
//! ```
//!
//! The surface is axisymmetric about the pole, so it is the same in ECI and
//! ECEF (precession/nutation are neglected, docs/model.md#conventions): no sidereal angle needed.
//!
//! ## Presets
//! * [`HorizonConfig::spherical`]: sphere of radius `R_E + h` (f = 0, no
//!   season): the closed-form reference case of the tests.
//! * [`HorizonConfig::wgs84_raised`]: the WGS-84 ellipsoid with both semi-axes
//!   raised by `h` (A = a + h, B = b + h ⇒ f = a f_WGS / (a + h)); no season.
//!   (The true constant-height offset surface of an ellipsoid is not an
//!   ellipsoid; at h = 40 km the difference is < 1 m.)
//! * [`HorizonConfig::seawifs`] (the conical-sensor default): the empirical,
//!   flight-calibrated SeaWiFS/OrbView-2 horizon model (`earth.f` of the
//!   SeaWiFS navigation library, F. Patt 1998–2001, summarised in
//!   docs/model.md#horizon): f = 1/185 − s/640, A shifted by −4.5 km · s and the
//!   centre shifted by +11.5 km · s along the polar axis. nadir applies it on
//!   top of a nominal equatorial horizon height h0 = 40 km (SeaWiFS folds the
//!   absolute level into per-head crossing biases, which nadir keeps separate).
//!   In January (s ≈ −0.39) this gives f ≈ 1/167, a horizon ~13 km lower over
//!   the poles than over the equator relative to the geoid (the 2ω0 driver) and
//!   the ellipsoid centre 4.5 km south of the geocentre, i.e. a lower northern
//!   (winter) horizon (an odd-in-latitude, 1ω0 driver).
//!
//! ## Inputs / outputs
//! * [`HorizonConfig::ellipsoid`]: `sin δ☉` → [`HorizonEllipsoid`] (A, B, z0 in m).
//! * [`HorizonEllipsoid::unit_space`]: the map to the unit-sphere space
//!   with 1/A, 1/B precomputed ([`UnitSpaceMap`], cached per season by the
//!   conical sensor).
//! * [`HorizonEllipsoid::implicit`]: position (m, pole-z frame) → the implicit
//!   function (< 0 inside).
//! * [`HorizonEllipsoid::height_above_wgs84_m`]: horizon height above the
//!   WGS-84 ellipsoid along the geocentric direction at a geocentric
//!   latitude (for reporting what a preset means).
//!
//! ## Limitations
//! Climatological only: no weather (stochastic horizon-height) component, no
//! longitude dependence, no radiance profile/FOV convolution (the triggering
//! surface stands for the locator's output), no refraction.
//!
//! ## References
//! Wertz (ed.), *Spacecraft Attitude Determination and Control* (1978) §4.2
//! (oblate horizon, eqs. 4-23/4-24); SeaWiFS navigation code `libswfnav/earth.f`
//! (repository koscHeo/seadas_kosc); Bandeen, Conrath & Hanel, J. Atmos. Sci.
//! 20(2), 1963 (CO₂ horizon); docs/model.md#horizon.
//!
//! ## Verified by
//! Unit tests below (presets' semi-axes, validation) and
//! `tests/val_conical.rs` (the crossing solver against brute force on these
//! ellipsoids; the spherical preset against the closed form).

use super::gyro::{ensure, SensorConfigError};
use crate::Vec3;
use nadir_geometry::consts::{R_EARTH_M, WGS84_F};

/// Effective CO₂ horizon model (SI). See the module docs for the equations.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HorizonConfig {
    /// h0: equatorial horizon height above R_E at s = 0, m
    /// (key `earth_sensor.horizon.height_km`).
    pub height_m: f64,
    /// f0: effective flattening at s = 0 (key `earth_sensor.horizon.flattening`).
    pub flattening: f64,
    /// k_f = ∂f/∂s (key `earth_sensor.horizon.flattening_per_sin_dec`).
    pub flattening_per_sin_dec: f64,
    /// k_R = ∂A/∂s, m (key `earth_sensor.horizon.radius_per_sin_dec_km`).
    pub radius_per_sin_dec_m: f64,
    /// k_z = ∂z0/∂s, m (key `earth_sensor.horizon.centre_shift_per_sin_dec_km`).
    pub centre_shift_per_sin_dec_m: f64,
}

impl HorizonConfig {
    /// Sphere of radius `R_E + height_m`.
    pub fn spherical(height_m: f64) -> Self {
        Self {
            height_m,
            flattening: 0.0,
            flattening_per_sin_dec: 0.0,
            radius_per_sin_dec_m: 0.0,
            centre_shift_per_sin_dec_m: 0.0,
        }
    }

    /// WGS-84 with both semi-axes raised by `height_m`, no season.
    pub fn wgs84_raised(height_m: f64) -> Self {
        Self {
            flattening: R_EARTH_M * WGS84_F / (R_EARTH_M + height_m),
            ..Self::spherical(height_m)
        }
    }

    /// SeaWiFS empirical model on top of `height_m` (module docs).
    pub fn seawifs(height_m: f64) -> Self {
        Self {
            height_m,
            flattening: 1.0 / 185.0,
            flattening_per_sin_dec: -1.0 / 640.0,
            radius_per_sin_dec_m: -4_500.0,
            centre_shift_per_sin_dec_m: 11_500.0,
        }
    }

    /// The nadir default: SeaWiFS model, h0 = 40 km.
    pub fn default_co2() -> Self {
        Self::seawifs(40_000.0)
    }

    /// Check every parameter; errors name the scenario key (unit of the key).
    pub fn validate(&self) -> Result<(), SensorConfigError> {
        let h = self.height_m;
        ensure(
            h.is_finite() && (0.0..=100_000.0).contains(&h),
            "earth_sensor.conical.horizon_height_km",
            h * 1e-3,
            "0 to 100 km",
        )?;
        let f = self.flattening;
        ensure(
            f.is_finite() && (0.0..=0.05).contains(&f),
            "(horizon model) flattening",
            f,
            "0 to 0.05",
        )?;
        let kf = self.flattening_per_sin_dec;
        ensure(
            kf.is_finite() && kf.abs() <= 0.01,
            "(horizon model) flattening_per_sin_dec",
            kf,
            "|·| ≤ 0.01",
        )?;
        ensure(
            f - kf.abs() >= 0.0,
            "(horizon model) flattening_per_sin_dec",
            kf,
            "|·| ≤ flattening (f stays ≥ 0)",
        )?;
        let kr = self.radius_per_sin_dec_m;
        ensure(
            kr.is_finite() && kr.abs() <= 50_000.0,
            "(horizon model) radius_per_sin_dec_km",
            kr * 1e-3,
            "|·| ≤ 50 km",
        )?;
        let kz = self.centre_shift_per_sin_dec_m;
        ensure(
            kz.is_finite() && kz.abs() <= 50_000.0,
            "(horizon model) centre_shift_per_sin_dec_km",
            kz * 1e-3,
            "|·| ≤ 50 km",
        )?;
        Ok(())
    }

    /// The horizon ellipsoid for the season `sin_sun_dec` = sin δ☉ (clamped to [−1, 1]).
    #[inline]
    pub fn ellipsoid(&self, sin_sun_dec: f64) -> HorizonEllipsoid {
        let s = sin_sun_dec.clamp(-1.0, 1.0);
        let a = R_EARTH_M + self.height_m + self.radius_per_sin_dec_m * s;
        let f = self.flattening + self.flattening_per_sin_dec * s;
        HorizonEllipsoid {
            a_m: a,
            b_m: a * (1.0 - f),
            z0_m: self.centre_shift_per_sin_dec_m * s,
        }
    }
}

impl Default for HorizonConfig {
    fn default() -> Self {
        Self::default_co2()
    }
}

/// An ellipsoid of revolution about the polar (z) axis with its centre at
/// (0, 0, z0): `(x² + y²)/A² + (z − z0)²/B² = 1`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HorizonEllipsoid {
    /// Equatorial semi-axis A, m.
    pub a_m: f64,
    /// Polar semi-axis B, m.
    pub b_m: f64,
    /// Centre offset along the polar axis, m.
    pub z0_m: f64,
}

impl HorizonEllipsoid {
    /// `(x² + y²)/A² + (z − z0)²/B² − 1` (< 0 inside, 0 on the surface).
    #[inline]
    pub fn implicit(&self, x: &Vec3) -> f64 {
        let z = x.z - self.z0_m;
        (x.x * x.x + x.y * x.y) / (self.a_m * self.a_m) + z * z / (self.b_m * self.b_m) - 1.0
    }

    /// Map to the unit-sphere space: `S (x − c)`, S = diag(1/A, 1/A, 1/B).
    #[inline]
    pub fn to_unit_space(&self, x: &Vec3) -> Vec3 {
        Vec3::new(x.x / self.a_m, x.y / self.a_m, (x.z - self.z0_m) / self.b_m)
    }

    /// Map a direction to the unit-sphere space: `S d`.
    #[inline]
    pub fn dir_to_unit_space(&self, d: &Vec3) -> Vec3 {
        Vec3::new(d.x / self.a_m, d.y / self.a_m, d.z / self.b_m)
    }

    /// The map to the unit-sphere space with the reciprocal semi-axes
    /// precomputed (the crossing solver's per-season constants).
    #[inline]
    pub fn unit_space(&self) -> UnitSpaceMap {
        let (a, b) = (self.a_m, self.b_m);
        UnitSpaceMap {
            inv_a: 1.0 / a,
            inv_b: 1.0 / b,
            z0_m: self.z0_m,
            a_over_b: a / b,
            eps: (a - b) * (a + b) / (b * b),
        }
    }

    /// Height of this surface above the WGS-84 ellipsoid, measured along the
    /// geocentric direction at geocentric latitude `lat_rad`, m.
    pub fn height_above_wgs84_m(&self, lat_rad: f64) -> f64 {
        let u = Vec3::new(lat_rad.cos(), 0.0, lat_rad.sin());
        // Ray from the geocentre along u: solve |S(t u − c)| = 1 for t > 0.
        let c = Vec3::new(0.0, 0.0, self.z0_m);
        let su = self.dir_to_unit_space(&u);
        let sc = self.dir_to_unit_space(&c);
        let (qa, qb, qc) = (
            su.norm_squared(),
            -2.0 * su.dot(&sc),
            sc.norm_squared() - 1.0,
        );
        let t = (-qb + (qb * qb - 4.0 * qa * qc).sqrt()) / (2.0 * qa);
        let b_wgs = R_EARTH_M * (1.0 - WGS84_F);
        let r_wgs = 1.0 / ((u.x / R_EARTH_M).powi(2) + (u.z / b_wgs).powi(2)).sqrt();
        t - r_wgs
    }
}

/// `x ↦ S (x − c)`, S = diag(1/A, 1/A, 1/B), with 1/A and 1/B precomputed
/// ([`HorizonEllipsoid::unit_space`]; a multiplication by the reciprocal
/// differs from the division by ≤ 1 ulp).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UnitSpaceMap {
    /// 1/A, 1/m.
    pub inv_a: f64,
    /// 1/B, 1/m.
    pub inv_b: f64,
    /// Centre offset along the polar axis, m.
    pub z0_m: f64,
    /// A/B.
    pub a_over_b: f64,
    /// ε = A²/B² − 1: for a unit direction b, `|S b|² = (1 + ε b_z²)/A²`.
    pub eps: f64,
}

impl UnitSpaceMap {
    /// A point: `S (x − c)`.
    #[inline(always)]
    pub fn point(&self, x: &Vec3) -> Vec3 {
        Vec3::new(
            x.x * self.inv_a,
            x.y * self.inv_a,
            (x.z - self.z0_m) * self.inv_b,
        )
    }

    /// A direction: `S d`.
    #[inline(always)]
    pub fn dir(&self, d: &Vec3) -> Vec3 {
        Vec3::new(d.x * self.inv_a, d.y * self.inv_a, d.z * self.inv_b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_have_the_documented_semi_axes() {
        let e = HorizonConfig::wgs84_raised(40e3).ellipsoid(0.3);
        assert!((e.a_m - (R_EARTH_M + 40e3)).abs() < 1e-6);
        assert!((e.b_m - (R_EARTH_M * (1.0 - WGS84_F) + 40e3)).abs() < 1e-6);
        assert_eq!(e.z0_m, 0.0);
        // Constant 40 km above WGS-84 at the equator and the pole (±1 m between).
        for lat in [0.0f64, 0.5, 1.0, std::f64::consts::FRAC_PI_2] {
            assert!(
                (e.height_above_wgs84_m(lat) - 40e3).abs() < 1.0,
                "lat {lat}"
            );
        }
        let s = HorizonConfig::seawifs(40e3).ellipsoid(-0.4);
        assert!((s.a_m - (R_EARTH_M + 40e3 + 1800.0)).abs() < 1e-6);
        assert!((s.b_m - s.a_m * (1.0 - (1.0 / 185.0 + 0.4 / 640.0))).abs() < 1e-6);
        assert!((s.z0_m + 4600.0).abs() < 1e-9);
        // Winter (north) pole lower than the summer (south) pole; both lower than the equator.
        let hn = s.height_above_wgs84_m(1.57);
        let hs = s.height_above_wgs84_m(-1.57);
        let he = s.height_above_wgs84_m(0.0);
        assert!(hn < hs && hs < he, "{hn} {hs} {he}");
    }

    #[test]
    fn invalid_horizon_parameters_name_the_key() {
        let c = HorizonConfig {
            height_m: -1.0,
            ..Default::default()
        };
        assert_eq!(
            c.validate().unwrap_err().field,
            "earth_sensor.conical.horizon_height_km"
        );
        let c = HorizonConfig {
            flattening: f64::NAN,
            ..Default::default()
        };
        assert_eq!(
            c.validate().unwrap_err().field,
            "(horizon model) flattening"
        );
        let c = HorizonConfig {
            centre_shift_per_sin_dec_m: 1e6,
            ..Default::default()
        };
        assert_eq!(
            c.validate().unwrap_err().field,
            "(horizon model) centre_shift_per_sin_dec_km"
        );
        assert!(HorizonConfig::default().validate().is_ok());
    }
}
