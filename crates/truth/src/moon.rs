//! # Moon: analytic low-precision ephemeris in ECI (J2000 / GCRF axes)
//!
//! The Moon's geocentric position, for the earth sensor's Moon-intrusion
//! model ([`crate::sensors::intrusion`]); nothing else reads it.
//!
//! * Input: Julian date in TT (TDB ≈ TT).
//! * Output: geocentric position of the Moon, ECI (J2000 mean equator and
//!   equinox ≈ GCRF axes, the frame of [`crate::sun`]), metres.
//! * Equations (Montenbruck & Gill, *Satellite Orbits*, 2000, §3.3.2, after
//!   Brown's lunar theory as abridged in the Astronomical Almanac), with T
//!   Julian centuries TT from J2000:
//!   ```text
//!   L0 = 218.31617° + 481267.88088° T − 1.3972° T      mean longitude (the −1.3972° T
//!                                                        refers it to the J2000 equinox)
//!   l  = 134.96292° + 477198.86753° T                   Moon's mean anomaly
//!   l' = 357.52543° +  35999.04944° T                   Sun's mean anomaly
//!   F  =  93.27283° + 483202.01873° T                   mean argument of latitude
//!   D  = 297.85027° + 445267.11135° T                   mean elongation from the Sun
//!   λ  = L0 + 22640″ sin l + 769″ sin 2l − 4586″ sin(l − 2D) + 2370″ sin 2D − 668″ sin l'
//!          − 412″ sin 2F − 212″ sin(2l − 2D) − 206″ sin(l + l' − 2D) + 192″ sin(l + 2D)
//!          − 165″ sin(l' − 2D) + 148″ sin(l − l') − 125″ sin D − 110″ sin(l + l') − 55″ sin(2F − 2D)
//!   β  = 18520″ sin(F + λ − L0 + 412″ sin 2F + 541″ sin l') − 526″ sin(F − 2D) + 44″ sin(l + F − 2D)
//!          − 31″ sin(−l + F − 2D) − 25″ sin(−2l + F) − 23″ sin(l' + F − 2D) + 21″ sin(−l + F)
//!          + 11″ sin(−l' + F − 2D)
//!   r  = 385000 − 20905 cos l − 3699 cos(2D − l) − 2956 cos 2D − 570 cos 2l + 246 cos(2l − 2D)
//!          − 205 cos(l' − 2D) − 171 cos(l + 2D) − 152 cos(l + l' − 2D)   km
//!   r_eci = R1(−ε) r (cos λ cos β, sin λ cos β, sin β),   ε = 23.43929111° (J2000 obliquity)
//!   ```
//! * Accuracy: M&G quote a few arcminutes in longitude and latitude and
//!   about 500 km in distance. Measured against ERFA's moon98 (Meeus,
//!   *Astronomical Algorithms* ch. 47, through astropy), 657 instants 2000–2027:
//!   direction within 0.072° (rms 0.022°), distance within 0.13 % (`val_astropy_moon_ephemeris`,
//!   `validation/PROVENANCE.md` §moon).
//! * Sparse evaluation: [`MoonTrack`] evaluates the series every
//!   [`MOON_NODE_NS`] (600 s) and interpolates the position linearly; the
//!   chord error is |a| Δt²/8 ≈ 0.0027 m/s² · (600 s)²/8 ≈ 120 m (3e-7 rad
//!   at the Moon's distance), far below the series' error.
//! * Assumptions/limits: geometric (no light time: 1.3 s, 1.3 km; no
//!   aberration: 20″); frame bias J2000–GCRF (20 mas) neglected; valid a few
//!   centuries around J2000.
//! * Tests: `tests/val_world.rs::val_astropy_moon_ephemeris`; unit tests here.

use crate::Vec3;

/// Spacing of the Moon evaluation nodes in [`MoonTrack`], ns.
pub const MOON_NODE_NS: i64 = 600_000_000_000;
/// Mean radius of the Moon, m (IAU).
pub const R_MOON_M: f64 = 1_737_400.0;
const DEG: f64 = core::f64::consts::PI / 180.0;
const ARCSEC: f64 = DEG / 3600.0;
/// Obliquity of the ecliptic at J2000, rad.
const EPS_J2000_RAD: f64 = 23.439_291_11 * DEG;

/// Geocentric Moon position, ECI (J2000 axes), m, at Julian date `jd_tt` (TT).
pub fn moon_position_eci_m(jd_tt: f64) -> Vec3 {
    let t = (jd_tt - 2_451_545.0) / 36_525.0;
    let arg = |a0: f64, a1: f64| ((a0 + a1 * t) % 360.0) * DEG;
    let l0 = arg(218.316_17, 481_267.880_88 - 1.3972);
    let l = arg(134.962_92, 477_198.867_53);
    let lp = arg(357.525_43, 35_999.049_44);
    let f = arg(93.272_83, 483_202.018_73);
    let d = arg(297.850_27, 445_267.111_35);
    let lam = l0
        + ARCSEC
            * (22_640.0 * l.sin() + 769.0 * (2.0 * l).sin() - 4_586.0 * (l - 2.0 * d).sin()
                + 2_370.0 * (2.0 * d).sin()
                - 668.0 * lp.sin()
                - 412.0 * (2.0 * f).sin()
                - 212.0 * (2.0 * l - 2.0 * d).sin()
                - 206.0 * (l + lp - 2.0 * d).sin()
                + 192.0 * (l + 2.0 * d).sin()
                - 165.0 * (lp - 2.0 * d).sin()
                + 148.0 * (l - lp).sin()
                - 125.0 * d.sin()
                - 110.0 * (l + lp).sin()
                - 55.0 * (2.0 * f - 2.0 * d).sin());
    let beta = ARCSEC
        * (18_520.0 * (f + lam - l0 + ARCSEC * (412.0 * (2.0 * f).sin() + 541.0 * lp.sin())).sin()
            - 526.0 * (f - 2.0 * d).sin()
            + 44.0 * (l + f - 2.0 * d).sin()
            - 31.0 * (-l + f - 2.0 * d).sin()
            - 25.0 * (-2.0 * l + f).sin()
            - 23.0 * (lp + f - 2.0 * d).sin()
            + 21.0 * (-l + f).sin()
            + 11.0 * (-lp + f - 2.0 * d).sin());
    let r_km = 385_000.0
        - 20_905.0 * l.cos()
        - 3_699.0 * (2.0 * d - l).cos()
        - 2_956.0 * (2.0 * d).cos()
        - 570.0 * (2.0 * l).cos()
        + 246.0 * (2.0 * l - 2.0 * d).cos()
        - 205.0 * (lp - 2.0 * d).cos()
        - 171.0 * (l + 2.0 * d).cos()
        - 152.0 * (l + lp - 2.0 * d).cos();
    let (sl, cl) = lam.sin_cos();
    let (sb, cb) = beta.sin_cos();
    let ecl = Vec3::new(cl * cb, sl * cb, sb) * (r_km * 1e3);
    let (se, ce) = EPS_J2000_RAD.sin_cos();
    Vec3::new(ecl.x, ce * ecl.y - se * ecl.z, se * ecl.y + ce * ecl.z)
}

/// Sparse Moon evaluation with linear interpolation between
/// [`MOON_NODE_NS`] nodes, for (mostly) increasing simulation times. No allocation.
#[derive(Clone, Debug)]
pub struct MoonTrack {
    jd_tt0: f64,
    t0_ns: i64,
    p0: Vec3,
    p1: Vec3,
}

impl MoonTrack {
    /// `jd_tt0` is the JD(TT) of simulation time 0.
    pub fn new(jd_tt0: f64) -> MoonTrack {
        let mut m = MoonTrack {
            jd_tt0,
            t0_ns: 0,
            p0: Vec3::zeros(),
            p1: Vec3::zeros(),
        };
        m.load(0);
        m
    }

    fn jd(&self, t_ns: i64) -> f64 {
        self.jd_tt0 + t_ns as f64 / 86_400e9
    }

    #[cold]
    fn load(&mut self, t_ns: i64) {
        let t0 = t_ns.div_euclid(MOON_NODE_NS) * MOON_NODE_NS;
        self.p0 = if t0 == self.t0_ns + MOON_NODE_NS {
            self.p1
        } else {
            moon_position_eci_m(self.jd(t0))
        };
        self.t0_ns = t0;
        self.p1 = moon_position_eci_m(self.jd(t0 + MOON_NODE_NS));
    }

    /// Geocentric Moon position, ECI, m, at `t_ns`.
    #[inline]
    pub fn eval(&mut self, t_ns: i64) -> Vec3 {
        if t_ns < self.t0_ns || t_ns > self.t0_ns + MOON_NODE_NS {
            self.load(t_ns);
        }
        let f = (t_ns - self.t0_ns) as f64 * (1.0 / MOON_NODE_NS as f64);
        self.p0 + (self.p1 - self.p0) * f
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distance_stays_between_perigee_and_apogee() {
        for k in 0..2000 {
            let r = moon_position_eci_m(2_451_545.0 + k as f64 * 3.7).norm();
            assert!((356.0e6..407.0e6).contains(&r), "{r}");
        }
    }

    #[test]
    fn meeus_example_47a_within_the_theorys_accuracy() {
        // Meeus, Astronomical Algorithms, example 47.a: 1992 April 12, 0h TD
        // (JD 2448724.5): λ = 133.162655°, β = −3.229126°, Δ = 368409.7 km
        // (mean ecliptic and equinox of date). Here in J2000 axes: longitudes
        // of date grow by the general precession, 1.3972°/century, so the
        // J2000 longitude of 1992.28 is 0.107° larger (the ecliptic itself
        // barely moves: 47″/century).
        let p = moon_position_eci_m(2_448_724.5);
        let (se, ce) = EPS_J2000_RAD.sin_cos();
        let ecl = Vec3::new(p.x, ce * p.y + se * p.z, -se * p.y + ce * p.z);
        let lam = ecl.y.atan2(ecl.x) / DEG;
        let beta = (ecl.z / ecl.norm()).asin() / DEG;
        assert!(
            (ecl.norm() * 1e-3 - 368_409.7).abs() < 600.0,
            "{}",
            ecl.norm()
        );
        assert!((beta + 3.229_126).abs() < 0.05, "{beta}");
        assert!((lam - (133.162_655 + 0.107)).abs() < 0.05, "{lam}");
    }

    #[test]
    fn track_interpolates_within_200_m() {
        let jd0 = 2_452_275.66;
        let mut tr = MoonTrack::new(jd0);
        let mut worst = 0.0f64;
        for k in 0..500 {
            let t = k * 37_000_000_000i64;
            let d = (tr.eval(t) - moon_position_eci_m(jd0 + t as f64 / 86_400e9)).norm();
            worst = worst.max(d);
        }
        assert!(worst < 200.0, "{worst}");
    }
}
