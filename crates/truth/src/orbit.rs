//! # Orbit: elements, force models, propagation and interpolation
//!
//! * Inputs: osculating classical elements in ECI (GCRF axes) at the epoch
//!   ([`Elements`]), a [`ForceModel`].
//! * Outputs: ECI position (m), velocity (m/s) and gravitational acceleration
//!   (m/s²) at any simulation time.
//! * Equations:
//!   - Kepler's equation `E − e sin E = M` (Newton, |ΔE| < 1e-15); perifocal
//!     state rotated by `R3(−Ω) R1(−i) R3(−ω)` (Vallado alg. 10).
//!   - Two-body `a = −μ r / r³`; J2 (Vallado eq. 8-30):
//!     `a_xy = −μ r_xy/r³ [1 + 3/2 J2 (R/r)² (1 − 5 z²/r²)]`,
//!     `a_z = −μ z/r³ [1 + 3/2 J2 (R/r)² (3 − 5 z²/r²)]`, with μ, R_E, J2 from
//!     [`nadir_geometry::consts`] (docs/model.md#truth-models).
//!   - Propagation: classical fixed-step RK4 on the state (r, v) with step
//!     `h` = [`DEFAULT_ORBIT_STEP_NS`] (1 s). Global error of RK4 on a near-circular
//!     orbit ≈ T ω⁵ h⁴ r / 120 ≈ 1e-5 m over 15 orbits at h = 1 s (measured
//!     against scipy DOP853 in `tests/val_world.rs`).
//!   - Between the integration nodes the state is a **quintic Hermite**
//!     interpolant in r using (r, v, a) at both nodes ([`Segment`]):
//!     interpolation error ≈ h⁶ ω⁶ r / 720 ≈ 1e-14 m at h = 1 s, i.e. exact.
//!     This keeps the orbit integration off the fast (32.768 ms) attitude step:
//!     one RK4 step per simulated second, one polynomial evaluation per event.
//! * Assumptions: point-mass + J2 Earth only; no drag, no third bodies, no
//!   higher zonals (docs/model.md#orbit makes them optional; they are not implemented).
//! * References: Vallado, *Fundamentals of Astrodynamics and Applications*, 4th ed.
//! * Tests: `tests/val_world.rs::{val_scipy_initial_state, val_scipy_j2_orbit,
//!   val_scipy_two_body_orbit}`; unit tests here (energy/angular momentum
//!   conservation in two-body, Hermite interpolation vs direct integration,
//!   element validation errors).

use crate::Vec3;
use nadir_geometry::consts::{J2_EARTH, MU_EARTH_M3_S2, R_EARTH_M};

/// Integration step of the orbit propagator, ns (1 s).
pub const DEFAULT_ORBIT_STEP_NS: i64 = 1_000_000_000;

/// A bad parameter: names the field, the value and the allowed range.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum OrbitError {
    /// A parameter outside its allowed range (or NaN / infinite).
    #[error("orbit parameter `{field}` = {value} is outside the allowed range {range}")]
    OutOfRange {
        /// Field name.
        field: &'static str,
        /// Offending value.
        value: f64,
        /// Allowed range, human readable.
        range: &'static str,
    },
}

/// Osculating classical orbital elements in ECI (GCRF axes).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Elements {
    /// Semi-major axis, m.
    pub a_m: f64,
    /// Eccentricity.
    pub e: f64,
    /// Inclination, rad.
    pub i_rad: f64,
    /// Right ascension of the ascending node, rad.
    pub raan_rad: f64,
    /// Argument of perigee, rad.
    pub argp_rad: f64,
    /// Mean anomaly, rad.
    pub mean_anomaly_rad: f64,
}

impl Elements {
    /// The paper's Table 1 elements as docs/model.md#table-1 reads them.
    pub fn table1() -> Elements {
        let d = nadir_geometry::consts::RAD_PER_DEG;
        Elements {
            a_m: 7_204_086.182_7,
            e: 0.002_204_3,
            i_rad: 98.683_969_9 * d,
            raan_rad: 78.129_047_6 * d,
            argp_rad: 113.104_538_3 * d,
            mean_anomaly_rad: 66.768_935_8 * d,
        }
    }

    /// Check every field: finite, `a_m > R_E`, `0 ≤ e < 1`, perigee above the
    /// Earth's surface, `0 ≤ i ≤ π`.
    pub fn validate(&self) -> Result<(), OrbitError> {
        let chk = |field: &'static str, value: f64, ok: bool, range: &'static str| {
            if ok && value.is_finite() {
                Ok(())
            } else {
                Err(OrbitError::OutOfRange {
                    field,
                    value,
                    range,
                })
            }
        };
        chk(
            "a_m",
            self.a_m,
            self.a_m > R_EARTH_M,
            "(R_E = 6378137 m, ∞)",
        )?;
        chk("e", self.e, (0.0..1.0).contains(&self.e), "[0, 1)")?;
        let rp = self.a_m * (1.0 - self.e);
        chk(
            "e",
            self.e,
            rp > R_EARTH_M,
            "perigee radius a(1−e) > R_E = 6378137 m",
        )?;
        chk(
            "i_rad",
            self.i_rad,
            (0.0..=core::f64::consts::PI).contains(&self.i_rad),
            "[0, π]",
        )?;
        chk("raan_rad", self.raan_rad, true, "finite")?;
        chk("argp_rad", self.argp_rad, true, "finite")?;
        chk("mean_anomaly_rad", self.mean_anomaly_rad, true, "finite")?;
        Ok(())
    }

    /// Eccentric anomaly from the mean anomaly (Newton on Kepler's equation).
    pub fn eccentric_anomaly_rad(&self) -> f64 {
        let m = self.mean_anomaly_rad.rem_euclid(core::f64::consts::TAU);
        let e = self.e;
        let mut ea = if e < 0.8 {
            m + e * m.sin()
        } else {
            core::f64::consts::PI
        };
        for _ in 0..50 {
            let f = ea - e * ea.sin() - m;
            let d = f / (1.0 - e * ea.cos());
            ea -= d;
            if d.abs() < 1e-15 {
                break;
            }
        }
        ea
    }

    /// Cartesian ECI state `(r_m, v_m_s)` (two-body osculating, μ of docs/model.md#truth-models).
    /// Validates first.
    pub fn to_state(&self) -> Result<(Vec3, Vec3), OrbitError> {
        self.validate()?;
        let (a, e) = (self.a_m, self.e);
        let ea = self.eccentric_anomaly_rad();
        let (se, ce) = ea.sin_cos();
        let sq = (1.0 - e * e).sqrt();
        let den = 1.0 - e * ce;
        let r = a * den;
        let (snu, cnu) = (sq * se / den, (ce - e) / den);
        let p = a * (1.0 - e * e);
        let vk = (MU_EARTH_M3_S2 / p).sqrt();
        let (so, co) = self.raan_rad.sin_cos();
        let (sw, cw) = self.argp_rad.sin_cos();
        let (si, ci) = self.i_rad.sin_cos();
        let pv = Vec3::new(co * cw - so * sw * ci, so * cw + co * sw * ci, sw * si);
        let qv = Vec3::new(-co * sw - so * cw * ci, -so * sw + co * cw * ci, cw * si);
        let r_eci = pv * (r * cnu) + qv * (r * snu);
        let v_eci = pv * (-vk * snu) + qv * (vk * (e + cnu));
        Ok((r_eci, v_eci))
    }
}

/// Gravity model of the orbit propagation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum ForceModel {
    /// Point-mass Earth.
    TwoBody,
    /// Point mass + J2 zonal harmonic.
    J2,
}

impl ForceModel {
    /// Gravitational acceleration at `r_eci_m`, m/s².
    #[inline]
    pub fn accel(&self, r: &Vec3) -> Vec3 {
        self.accel_inv(r, 1.0 / r.norm())
    }

    /// Same as [`ForceModel::accel`] with `inv_r = 1/|r|` supplied (no sqrt, no division).
    #[inline]
    pub fn accel_inv(&self, r: &Vec3, inv_r: f64) -> Vec3 {
        let ir2 = inv_r * inv_r;
        let k = -MU_EARTH_M3_S2 * ir2 * inv_r;
        match self {
            ForceModel::TwoBody => r * k,
            ForceModel::J2 => {
                let z2r2 = r.z * r.z * ir2;
                let j = 1.5 * J2_EARTH * R_EARTH_M * R_EARTH_M * ir2;
                let fxy = k * (1.0 + j * (1.0 - 5.0 * z2r2));
                let fz = k * (1.0 + j * (3.0 - 5.0 * z2r2));
                Vec3::new(r.x * fxy, r.y * fxy, r.z * fz)
            }
        }
    }
}

/// Orbit state at a node: position, velocity, acceleration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrbitState {
    /// Position, ECI, m.
    pub r_m: Vec3,
    /// Velocity, ECI, m/s.
    pub v_m_s: Vec3,
    /// Gravitational acceleration (force model), ECI, m/s².
    pub a_m_s2: Vec3,
}

/// One classical RK4 step of (r, v) under `model`; `a0` is the acceleration
/// at the start (reused). Returns the new state with its acceleration.
#[inline]
pub fn rk4_step(model: ForceModel, s: &OrbitState, h: f64) -> OrbitState {
    let (r0, v0, a0) = (s.r_m, s.v_m_s, s.a_m_s2);
    let k1r = v0;
    let k1v = a0;
    let k2r = v0 + k1v * (0.5 * h);
    let k2v = model.accel(&(r0 + k1r * (0.5 * h)));
    let k3r = v0 + k2v * (0.5 * h);
    let k3v = model.accel(&(r0 + k2r * (0.5 * h)));
    let k4r = v0 + k3v * h;
    let k4v = model.accel(&(r0 + k3r * h));
    let r = r0 + (k1r + (k2r + k3r) * 2.0 + k4r) * (h / 6.0);
    let v = v0 + (k1v + (k2v + k3v) * 2.0 + k4v) * (h / 6.0);
    OrbitState {
        r_m: r,
        v_m_s: v,
        a_m_s2: model.accel(&r),
    }
}

/// Fixed-step orbit propagator on an integer-ns grid.
#[derive(Clone, Debug)]
pub struct Propagator {
    model: ForceModel,
    step_ns: i64,
    t_ns: i64,
    state: OrbitState,
}

impl Propagator {
    /// Start at `t = 0` from elements.
    pub fn from_elements(el: &Elements, model: ForceModel) -> Result<Propagator, OrbitError> {
        let (r, v) = el.to_state()?;
        Ok(Self::from_state(r, v, model, DEFAULT_ORBIT_STEP_NS))
    }
    /// Start at `t = 0` from a Cartesian state with step `step_ns` (> 0).
    pub fn from_state(r_m: Vec3, v_m_s: Vec3, model: ForceModel, step_ns: i64) -> Propagator {
        let step_ns = step_ns.max(1);
        Propagator {
            model,
            step_ns,
            t_ns: 0,
            state: OrbitState {
                r_m,
                v_m_s,
                a_m_s2: model.accel(&r_m),
            },
        }
    }
    /// Current node time.
    pub fn t_ns(&self) -> i64 {
        self.t_ns
    }
    /// Step, ns.
    pub fn step_ns(&self) -> i64 {
        self.step_ns
    }
    /// Force model.
    pub fn model(&self) -> ForceModel {
        self.model
    }
    /// Current node state.
    pub fn state(&self) -> &OrbitState {
        &self.state
    }
    /// Advance one full step.
    pub fn step(&mut self) {
        self.state = rk4_step(self.model, &self.state, self.step_ns as f64 * 1e-9);
        self.t_ns += self.step_ns;
    }
    /// State at `t_ns` (≥ current node time): full steps, then one partial RK4
    /// step from the last node (the propagator itself stays on its grid).
    pub fn state_at(&mut self, t_ns: i64) -> OrbitState {
        while self.t_ns + self.step_ns <= t_ns {
            self.step();
        }
        let rem = t_ns - self.t_ns;
        if rem <= 0 {
            self.state
        } else {
            rk4_step(self.model, &self.state, rem as f64 * 1e-9)
        }
    }
}

/// Quintic Hermite segment between two propagator nodes.
#[derive(Clone, Copy, Debug)]
pub struct Segment {
    t0_ns: i64,
    h_ns: i64,
    inv_h_ns: f64,
    /// Position coefficients (power basis in s = (t − t0)/h).
    c: [Vec3; 6],
    /// Velocity coefficients `k c[k+1] / h` (m/s), so that the velocity is a
    /// plain Horner polynomial too.
    cv: [Vec3; 5],
}

impl Segment {
    /// Build from the node states at `t0_ns` and `t0_ns + h_ns`.
    pub fn new(t0_ns: i64, h_ns: i64, s0: &OrbitState, s1: &OrbitState) -> Segment {
        let h = h_ns as f64 * 1e-9;
        let (p0, v0, a0) = (s0.r_m, s0.v_m_s * h, s0.a_m_s2 * (h * h));
        let (p1, v1, a1) = (s1.r_m, s1.v_m_s * h, s1.a_m_s2 * (h * h));
        // Difference form keeps precision (|r| ~ 7e6 m, increments ~ 7e3 m).
        let dp = p1 - p0;
        let c3 = dp * 10.0 - v0 * 6.0 - a0 * 1.5 - v1 * 4.0 + a1 * 0.5;
        let c4 = dp * -15.0 + v0 * 8.0 + a0 * 1.5 + v1 * 7.0 - a1;
        let c5 = dp * 6.0 - v0 * 3.0 - a0 * 0.5 - v1 * 3.0 + a1 * 0.5;
        let c2 = a0 * 0.5;
        let ih = 1.0 / h;
        Segment {
            t0_ns,
            h_ns,
            inv_h_ns: 1.0 / h_ns as f64,
            c: [p0, v0, c2, c3, c4, c5],
            cv: [
                v0 * ih,
                c2 * (2.0 * ih),
                c3 * (3.0 * ih),
                c4 * (4.0 * ih),
                c5 * (5.0 * ih),
            ],
        }
    }
    /// Start time, ns.
    pub fn t0_ns(&self) -> i64 {
        self.t0_ns
    }
    /// End time, ns.
    pub fn t1_ns(&self) -> i64 {
        self.t0_ns + self.h_ns
    }
    /// Position and velocity at `t_ns` (meant for `t0 ≤ t ≤ t1`).
    #[inline]
    pub fn eval(&self, t_ns: i64) -> (Vec3, Vec3) {
        let s = (t_ns - self.t0_ns) as f64 * self.inv_h_ns;
        let c = &self.c;
        let dpos = ((((c[5] * s + c[4]) * s + c[3]) * s + c[2]) * s + c[1]) * s;
        let d = &self.cv;
        let vel = (((d[4] * s + d[3]) * s + d[2]) * s + d[1]) * s + d[0];
        (c[0] + dpos, vel)
    }
}

/// A propagator plus the current Hermite segment: state at monotonically
/// increasing times, cheap between nodes. No allocation.
#[derive(Clone, Debug)]
pub struct OrbitTrack {
    prop: Propagator,
    prev: OrbitState,
    seg: Segment,
}

impl OrbitTrack {
    /// Start at t = 0.
    pub fn new(mut prop: Propagator) -> OrbitTrack {
        let t0 = prop.t_ns();
        let s0 = *prop.state();
        prop.step();
        let seg = Segment::new(t0, prop.step_ns(), &s0, prop.state());
        OrbitTrack {
            prop,
            prev: s0,
            seg,
        }
    }
    /// Force model.
    pub fn model(&self) -> ForceModel {
        self.prop.model()
    }
    /// Position and velocity at `t_ns`; `t_ns` must not precede the current
    /// segment start (times before it are extrapolated from the segment).
    #[inline(always)]
    pub fn eval(&mut self, t_ns: i64) -> (Vec3, Vec3) {
        if t_ns > self.seg.t1_ns() {
            self.advance_segment(t_ns);
        }
        self.seg.eval(t_ns)
    }
    /// Position and velocity at `t_ns` if the current segment holds it
    /// (`t_ns` ≤ its end; the same values [`Self::eval`] gives there), else
    /// `None`. Does not step the propagator.
    #[inline(always)]
    pub fn eval_within(&self, t_ns: i64) -> Option<(Vec3, Vec3)> {
        (t_ns <= self.seg.t1_ns()).then(|| self.seg.eval(t_ns))
    }
    /// Step the propagator until the segment contains `t_ns` (once per
    /// orbit step, 1 s: off the per-event path).
    #[inline(never)]
    fn advance_segment(&mut self, t_ns: i64) {
        while t_ns > self.seg.t1_ns() {
            self.prev = *self.prop.state();
            let t0 = self.prop.t_ns();
            self.prop.step();
            self.seg = Segment::new(t0, self.prop.step_ns(), &self.prev, self.prop.state());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validation_names_the_field() {
        let mut el = Elements::table1();
        el.a_m = 6.0e6;
        match el.validate() {
            Err(OrbitError::OutOfRange { field, value, .. }) => {
                assert_eq!(field, "a_m");
                assert_eq!(value, 6.0e6);
            }
            other => panic!("{other:?}"),
        }
        let mut el = Elements::table1();
        el.e = 1.0;
        assert!(matches!(
            el.validate(),
            Err(OrbitError::OutOfRange { field: "e", .. })
        ));
        el.e = -0.1;
        assert!(matches!(
            el.validate(),
            Err(OrbitError::OutOfRange { field: "e", .. })
        ));
        let mut el = Elements::table1();
        el.i_rad = f64::NAN;
        let err = el.validate().unwrap_err();
        assert!(matches!(err, OrbitError::OutOfRange { field: "i_rad", .. }));
        assert!(err.to_string().contains("i_rad") && err.to_string().contains("NaN"));
        let mut el = Elements::table1();
        el.mean_anomaly_rad = f64::INFINITY;
        assert!(matches!(
            el.validate(),
            Err(OrbitError::OutOfRange {
                field: "mean_anomaly_rad",
                ..
            })
        ));
        let mut el = Elements::table1();
        el.e = 0.2; // perigee inside the Earth
        assert!(matches!(
            el.validate(),
            Err(OrbitError::OutOfRange { field: "e", .. })
        ));
        assert!(Elements::table1().validate().is_ok());
    }

    #[test]
    fn closed_form_state_energy_and_momentum() {
        let el = Elements::table1();
        let (r, v) = el.to_state().unwrap();
        // vis-viva and |h| = sqrt(μ a (1−e²)).
        let energy = v.norm_squared() / 2.0 - MU_EARTH_M3_S2 / r.norm();
        assert!((energy + MU_EARTH_M3_S2 / (2.0 * el.a_m)).abs() < 1e-9 * energy.abs());
        let h = r.cross(&v);
        assert!(
            (h.norm() / (MU_EARTH_M3_S2 * el.a_m * (1.0 - el.e * el.e)).sqrt() - 1.0).abs() < 1e-13
        );
        // Inclination and node from h.
        assert!(((h.z / h.norm()).acos() - el.i_rad).abs() < 1e-12);
        assert!((h.x.atan2(-h.y) - el.raan_rad).abs() < 1e-12);
    }

    #[test]
    fn closed_form_two_body_conserves_energy_and_period() {
        let el = Elements::table1();
        let mut p = Propagator::from_elements(&el, ForceModel::TwoBody).unwrap();
        let (r0, v0) = el.to_state().unwrap();
        let period = core::f64::consts::TAU * (el.a_m.powi(3) / MU_EARTH_M3_S2).sqrt();
        let s = p.state_at((period * 1e9).round() as i64);
        // After one Kepler period the state returns (period rounded to 1 ns).
        assert!((s.r_m - r0).norm() < 1e-3, "{}", (s.r_m - r0).norm());
        assert!((s.v_m_s - v0).norm() < 1e-6);
    }

    #[test]
    fn hermite_matches_direct_integration() {
        let el = Elements::table1();
        let p = Propagator::from_elements(&el, ForceModel::J2).unwrap();
        let mut track = OrbitTrack::new(p.clone());
        let mut direct = p;
        let mut max_dr: f64 = 0.0;
        let mut max_dv: f64 = 0.0;
        for k in 1..2000i64 {
            let t = k * 32_768_000 + 1234;
            let (r, v) = track.eval(t);
            let s = direct.state_at(t);
            max_dr = max_dr.max((r - s.r_m).norm());
            max_dv = max_dv.max((v - s.v_m_s).norm());
        }
        assert!(max_dr < 1e-6 && max_dv < 1e-9, "dr {max_dr} dv {max_dv}");
    }
}
