//! # Sun and Moon intrusion into the earth sensor's scan
//!
//! A bright body (the Sun, the Moon) inside a head's scanned strip disturbs
//! its horizon detection; the intrusion *emerges from the geometry* of the
//! scan, the orbit, the attitude and the two ephemerides ([`crate::sun`],
//! [`crate::moon`]). Off unless `earth_sensor.intrusion.sun` or `.moon` is
//! set: a scenario without it runs exactly the code it ran before (the Moon
//! is then never evaluated).
//!
//! ## Geometry (per head, closed form)
//! Head frame as in [`super::conical`]: scan axis z_h, phase φ from x_h
//! towards y_h, boresight on the cone of half-angle γ. A body at unit
//! direction û from the spacecraft (the Sun: `d☉ û☉ − r`, the Moon:
//! `r☾ − r`, both normalised: the Moon's parallax from a 7200 km orbit is
//! ~1°) has head coordinates (u_x, u_y, u_z), cone angle θ = acos u_z and
//! phase φ_b = atan2(u_y, u_x). It is **in the scanned strip** when
//!
//! ```text
//!   |θ − γ| < w,      w = f + a_b + e_b
//! ```
//! f the detector's field-of-view half-angle (`detector_fov_half_angle_deg`),
//! a_b = asin(R_b / |d_b|) the body's apparent radius, e_b its
//! exclusion/blooming margin (`sun_exclusion_deg`, `moon_exclusion_deg`);
//! and **not occulted**: its angle from nadir is not below the horizon
//! radius asin(R_h / |r|) (R_h = R_E + horizon height: behind the Earth disc
//! the detector sees the Earth, not the body). The detector sees it over the
//! phases `φ_b ± δφ`, `δφ = √(w² − (θ − γ)²) / sin θ` (the chord of the
//! disc of radius w about the body along the scan circle, small angles).
//!
//! ## Response (`sun_response`, `moon_response`)
//! * `"invalidate"`: the electronics recognise the body by its energy and
//!   flag the head invalid for that revolution.
//! * `"spurious_crossing"`: the body is taken for Earth: the pulse of the
//!   revolution runs from the first rising edge to the last falling edge
//!   within the revolution (phases relative to the head's reference pulse,
//!   in (−π, π]), so the Earth chord [in, out] becomes
//!   [min(in, φ_b − δφ), max(out, φ_b + δφ)]: the chord width and the
//!   mid-chord phase that head reports are wrong (roll and pitch errors of
//!   degrees to tens of degrees, which the flight software's gate sees).
//!
//! **Defaults and why**: the Sun `"invalidate"`, the Moon `"spurious_crossing"`.
//! Planck radiance at 15 µm (hc/λk = 959 K): the Sun (5800 K) is ≈ 430 times
//! the 220 K CO₂ layer; filling (0.27°/0.75°)² ≈ 13 % of a 1.5° field of
//! view it still gives ≈ 50 times the Earth's signal, far above any
//! threshold that keeps the Earth pulse, so real conical scanners detect it
//! by its energy and flag the head. The sunlit Moon (≈ 390 K) is ≈ 7 times
//! the CO₂ radiance, ≈ 0.9 times the Earth's signal after the same fill
//! factor: indistinguishable from Earth by amplitude, so the electronics
//! take it for Earth. Detector field of view 0.75° half-angle (a 1.5°
//! IFOV), exclusion margins 1° (Sun: blooming of the optics) and 0.25° (Moon).
//!
//! ## Parametric equivalent
//! The paper's parametric sensor has no scan geometry; it stands for the
//! default two-head conical scanner (scan axes ±body y, γ = 45°), so the
//! same strip test is made on those two strips. When a body is in either
//! (and not occulted), `"invalidate"` flags the sample invalid and
//! `"spurious_crossing"` adds `parametric_error_deg` (roll, pitch) to it.
//!
//! ## Limitations
//! No Moon phase (a new Moon, cold in the thermal IR, still counts: the
//! windows are an upper bound for the Moon), no partial occultation (the
//! body counts as visible while its centre is above the horizon), one body
//! per head and sample (the Sun is tested first), the spacecraft at the
//! snapshot's position (no scan-time smear).
//!
//! ## Verified by
//! Unit tests here (a body on the cone intrudes at its phase; 5° off the
//! strip it does not; an occulted body does not; the spurious pulse
//! extends the chord on the body's side); `crates/sim/tests/faults.rs`
//! (the Sun and Moon in the strip at the epochs listed in docs/model.md#intrusion,
//! found by `cargo run --release -p nadir-truth --example intrusion_epochs`).

use super::conical::ScanGeometry;
use super::gyro::{ensure, SensorConfigError};
use crate::moon::{MoonTrack, R_MOON_M};
use crate::{TruthSnapshot, Vec3};
use nadir_geometry::consts::{DEG_PER_RAD, RAD_PER_DEG, R_SUN_M};

/// What a head does when a body is in its strip.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum IntrusionResponse {
    /// The head is flagged invalid.
    Invalidate,
    /// The body is taken for Earth: the chord extends to the body's pulse.
    SpuriousCrossing,
}

/// Intrusion modelling, SI (keys `earth_sensor.intrusion.*`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IntrusionConfig {
    /// Model the Sun (key `sun`).
    pub sun: bool,
    /// Model the Moon (key `moon`).
    pub moon: bool,
    /// Response to the Sun (key `sun_response`).
    pub sun_response: IntrusionResponse,
    /// Response to the Moon (key `moon_response`).
    pub moon_response: IntrusionResponse,
    /// Detector field-of-view half-angle f, rad (key `detector_fov_half_angle_deg`).
    pub detector_fov_half_angle_rad: f64,
    /// Sun exclusion (blooming) margin, rad (key `sun_exclusion_deg`).
    pub sun_exclusion_rad: f64,
    /// Moon exclusion margin, rad (key `moon_exclusion_deg`).
    pub moon_exclusion_rad: f64,
    /// Parametric model: error added to (roll, pitch) under a spurious
    /// crossing, rad (key `parametric_error_deg`).
    pub parametric_error_rad: [f64; 2],
}

impl Default for IntrusionConfig {
    /// Off, with the documented defaults for the rest.
    fn default() -> Self {
        Self {
            sun: false,
            moon: false,
            sun_response: IntrusionResponse::Invalidate,
            moon_response: IntrusionResponse::SpuriousCrossing,
            detector_fov_half_angle_rad: 0.75 * RAD_PER_DEG,
            sun_exclusion_rad: 1.0 * RAD_PER_DEG,
            moon_exclusion_rad: 0.25 * RAD_PER_DEG,
            parametric_error_rad: [0.5 * RAD_PER_DEG, 1.0 * RAD_PER_DEG],
        }
    }
}

impl IntrusionConfig {
    /// Either body modelled.
    pub fn enabled(&self) -> bool {
        self.sun || self.moon
    }

    /// Check every parameter; the error names the scenario key.
    pub fn validate(&self) -> Result<(), SensorConfigError> {
        for (v, key, hi) in [
            (
                self.detector_fov_half_angle_rad,
                "earth_sensor.intrusion.detector_fov_half_angle_deg",
                10.0,
            ),
            (
                self.sun_exclusion_rad,
                "earth_sensor.intrusion.sun_exclusion_deg",
                20.0,
            ),
            (
                self.moon_exclusion_rad,
                "earth_sensor.intrusion.moon_exclusion_deg",
                20.0,
            ),
        ] {
            ensure(
                v.is_finite() && (0.0..=hi * RAD_PER_DEG).contains(&v),
                key,
                v * DEG_PER_RAD,
                if hi == 10.0 {
                    "0 to 10 deg"
                } else {
                    "0 to 20 deg"
                },
            )?;
        }
        for e in self.parametric_error_rad {
            ensure(
                e.is_finite() && e.abs() <= 10.0 * RAD_PER_DEG,
                "earth_sensor.intrusion.parametric_error_deg",
                e * DEG_PER_RAD,
                "|·| ≤ 10 deg",
            )?;
        }
        Ok(())
    }
}

/// Which body.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Body {
    /// The Sun.
    Sun,
    /// The Moon.
    Moon,
}

/// A body as seen from the spacecraft at one sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodySeen {
    /// Which body.
    pub body: Body,
    /// Unit direction from the spacecraft, ECI.
    pub dir_eci: Vec3,
    /// Strip half-width w = f + a_b + e_b, rad.
    pub strip_half_width_rad: f64,
    /// The head's response.
    pub response: IntrusionResponse,
}

/// A body in a head's strip.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HeadIntrusion {
    /// Which body.
    pub body: Body,
    /// The body's head phase φ_b, rad.
    pub phase_rad: f64,
    /// Half-width δφ of its pulse in phase, rad.
    pub half_width_rad: f64,
    /// The head's response.
    pub response: IntrusionResponse,
}

/// The strip test of the module docs for one head and body direction `u`
/// (unit, ECI): `Some((φ_b, δφ))` when |θ − γ| < w.
#[inline]
pub fn in_strip(g: &ScanGeometry, u: &Vec3, w_rad: f64) -> Option<(f64, f64)> {
    let (ux, uy, uz) = (g.x.dot(u), g.y.dot(u), g.axis.dot(u));
    let theta = (ux * ux + uy * uy).sqrt().atan2(uz);
    let dth = theta - g.gamma_rad;
    // Also rejects NaN.
    if dth.abs().partial_cmp(&w_rad) != Some(std::cmp::Ordering::Less) {
        return None;
    }
    let dphi = (w_rad * w_rad - dth * dth).sqrt() / theta.sin().max(1e-6);
    Some((uy.atan2(ux), dphi))
}

/// Whether direction `u` (unit, ECI) from the spacecraft at `r` is behind
/// the horizon sphere of radius `r_h_m`.
#[inline]
pub fn occulted(r_eci_m: &Vec3, u: &Vec3, r_h_m: f64) -> bool {
    let rn = r_eci_m.norm();
    // angle(u, −r̂) < ρ  ⇔  −u·r̂ > cos ρ
    -u.dot(r_eci_m) / rn > (1.0 - (r_h_m / rn).powi(2)).max(0.0).sqrt()
}

/// The bodies the sensor models and their positions: owns the Moon's track.
#[derive(Clone, Debug)]
pub struct Intruders {
    cfg: IntrusionConfig,
    moon: Option<MoonTrack>,
    /// Horizon radius for the occultation test, m.
    r_h_m: f64,
}

impl Intruders {
    /// `jd_tt0` is the JD(TT) of simulation time 0; `r_h_m` the horizon radius
    /// for the occultation test. Validates `cfg`.
    pub fn new(cfg: IntrusionConfig, jd_tt0: f64, r_h_m: f64) -> Result<Self, SensorConfigError> {
        cfg.validate()?;
        Ok(Self {
            moon: cfg.moon.then(|| MoonTrack::new(jd_tt0)),
            cfg,
            r_h_m,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &IntrusionConfig {
        &self.cfg
    }

    /// The modelled bodies above the horizon at the snapshot (environment
    /// current): `[Sun, Moon]`, `None` when off or occulted.
    pub fn bodies(&mut self, snap: &TruthSnapshot) -> [Option<BodySeen>; 2] {
        debug_assert!(snap.env_is_current(), "intrusion: environment stale");
        let r = snap.r_eci_m;
        let sun = self.cfg.sun.then(|| snap.sun_dir_eci * snap.sun_dist_m);
        let moon = self.moon.as_mut().map(|m| m.eval(snap.t_ns));
        bodies_seen(&self.cfg, &r, sun, moon, self.r_h_m)
    }
}

/// The bodies at geocentric positions `sun_m`, `moon_m` (ECI, m; `None`:
/// not modelled) as seen from the spacecraft at `r_eci_m`: `[Sun, Moon]`,
/// `None` when not modelled or behind the horizon sphere of radius `r_h_m`.
pub fn bodies_seen(
    cfg: &IntrusionConfig,
    r_eci_m: &Vec3,
    sun_m: Option<Vec3>,
    moon_m: Option<Vec3>,
    r_h_m: f64,
) -> [Option<BodySeen>; 2] {
    let seen = |body, p: Vec3, radius: f64, excl: f64, response| {
        let p = p - r_eci_m;
        let d = p.norm();
        let u = p / d;
        (!occulted(r_eci_m, &u, r_h_m)).then(|| BodySeen {
            body,
            dir_eci: u,
            strip_half_width_rad: cfg.detector_fov_half_angle_rad + (radius / d).asin() + excl,
            response,
        })
    };
    [
        sun_m.and_then(|p| {
            seen(
                Body::Sun,
                p,
                R_SUN_M,
                cfg.sun_exclusion_rad,
                cfg.sun_response,
            )
        }),
        moon_m.and_then(|p| {
            seen(
                Body::Moon,
                p,
                R_MOON_M,
                cfg.moon_exclusion_rad,
                cfg.moon_response,
            )
        }),
    ]
}

/// The first of `bodies` (Sun before Moon) in the strip of head `g`.
pub fn head_intrusion(g: &ScanGeometry, bodies: &[Option<BodySeen>; 2]) -> Option<HeadIntrusion> {
    bodies.iter().flatten().find_map(|b| {
        in_strip(g, &b.dir_eci, b.strip_half_width_rad).map(|(phase_rad, half_width_rad)| {
            HeadIntrusion {
                body: b.body,
                phase_rad,
                half_width_rad,
                response: b.response,
            }
        })
    })
}

/// Wrap to (−π, π].
fn wrap(a: f64) -> f64 {
    let x = (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
    if x == -std::f64::consts::PI {
        std::f64::consts::PI
    } else {
        x
    }
}

/// The crossings (head phases, in < out) a head measures with a spurious
/// pulse `hi` in its revolution: the first rising and last falling edge,
/// phases relative to the reference pulse `ref_rad` (module docs).
pub fn spurious_crossings(crossings: (f64, f64), hi: &HeadIntrusion, ref_rad: f64) -> (f64, f64) {
    let (pin, pout) = crossings;
    let rel_in = wrap(pin - ref_rad);
    let rel_out = rel_in + (pout - pin);
    let rel_b = wrap(hi.phase_rad - ref_rad);
    let lo = (rel_b - hi.half_width_rad).min(rel_in);
    let up = (rel_b + hi.half_width_rad).max(rel_out);
    (pin + (lo - rel_in), pout + (up - rel_out))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn geom() -> ScanGeometry {
        ScanGeometry {
            x: Vec3::x(),
            y: Vec3::y(),
            axis: Vec3::z(),
            gamma_rad: 45.0 * RAD_PER_DEG,
        }
    }

    fn dir(theta_deg: f64, phi_deg: f64) -> Vec3 {
        let (t, p) = (theta_deg * RAD_PER_DEG, phi_deg * RAD_PER_DEG);
        Vec3::new(t.sin() * p.cos(), t.sin() * p.sin(), t.cos())
    }

    #[test]
    fn a_body_on_the_cone_intrudes_at_its_phase_with_the_closed_form_width() {
        let w = 2.0 * RAD_PER_DEG;
        let (phi, dphi) = in_strip(&geom(), &dir(45.0, 130.0), w).unwrap();
        assert!((phi - 130.0 * RAD_PER_DEG).abs() < 1e-12);
        // On the cone: δφ = w / sin γ.
        assert!((dphi - w / (45.0 * RAD_PER_DEG).sin()).abs() < 1e-12);
        // 1° off the cone, inside the 2° strip: δφ = √(w² − 1°²)/sin 46°.
        let (_, d1) = in_strip(&geom(), &dir(46.0, -20.0), w).unwrap();
        let e = ((w * w - RAD_PER_DEG.powi(2)).sqrt()) / (46.0 * RAD_PER_DEG).sin();
        assert!((d1 - e).abs() < 1e-12);
    }

    #[test]
    fn a_body_5_deg_off_the_strip_does_not_intrude() {
        let w = 2.0 * RAD_PER_DEG;
        for phi in [0.0, 90.0, 200.0] {
            assert!(in_strip(&geom(), &dir(45.0 + 2.0 + 5.0, phi), w).is_none());
            assert!(in_strip(&geom(), &dir(45.0 - 2.0 - 5.0, phi), w).is_none());
        }
    }

    #[test]
    fn a_body_behind_the_earth_disc_is_occulted() {
        let r = Vec3::new(7.2e6, 0.0, 0.0);
        let rh = 6.418e6; // ρ = asin(6418/7200) = 63.05°
        let at = |deg: f64| {
            let a = deg * RAD_PER_DEG;
            Vec3::new(-a.cos(), a.sin(), 0.0) // deg from nadir
        };
        assert!(occulted(&r, &at(62.5), rh));
        assert!(!occulted(&r, &at(63.5), rh));
        assert!(!occulted(&r, &Vec3::x(), rh));
    }

    #[test]
    fn the_spurious_pulse_extends_the_chord_on_the_bodys_side() {
        let hi = |phase_deg: f64| HeadIntrusion {
            body: Body::Moon,
            phase_rad: phase_deg * RAD_PER_DEG,
            half_width_rad: 1.0 * RAD_PER_DEG,
            response: IntrusionResponse::SpuriousCrossing,
        };
        let c = (-50.0 * RAD_PER_DEG, 50.0 * RAD_PER_DEG);
        let (i, o) = spurious_crossings(c, &hi(120.0), 0.0);
        assert!((i - c.0).abs() < 1e-15 && (o - 121.0 * RAD_PER_DEG).abs() < 1e-12);
        let (i, o) = spurious_crossings(c, &hi(-170.0), 0.0);
        assert!((i + 171.0 * RAD_PER_DEG).abs() < 1e-12 && (o - c.1).abs() < 1e-15);
        // Inside the chord: unchanged.
        assert_eq!(spurious_crossings(c, &hi(10.0), 0.0), c);
        // Head phases offset by a full turn give the same relative result.
        let t = std::f64::consts::TAU;
        let (i2, o2) = spurious_crossings((c.0 + t, c.1 + t), &hi(120.0), 0.0);
        assert!((i2 - t - c.0).abs() < 1e-12 && (o2 - t - 121.0 * RAD_PER_DEG).abs() < 1e-12);
    }
}
