//! # nadir-truth — the simulated world
//!
//! Everything the spacecraft lives in, and the sensors that observe it:
//!
//! * [`time`] — absolute epoch (hifitime, UTC/TAI/TT) and integer simulation time.
//! * [`frames`] — ECI (GCRF axes, precession/nutation neglected), ECEF via GMST
//!   (IAU-82, UT1 = UTC), the CCSDS LVLH orbit frame and its angular velocity,
//!   geodetic latitude/longitude (WGS-84).
//! * [`orbit`] — classical elements, two-body and J2 numerical propagation.
//! * [`sun`] — analytic Sun ephemeris and distance.
//! * [`moon`] — analytic low-precision Moon ephemeris (for the earth
//!   sensor's Moon intrusion only).
//! * [`eclipse`] — cylindrical and conical Earth shadow.
//! * [`disturbances`] — aerodynamic and solar-pressure torques on flat plates
//!   (exponential atmosphere), off by default.
//! * [`dynamics`] — rigid body + reaction wheels (gyrostat), gravity-gradient
//!   and optional disturbance torques, quaternion kinematics.
//! * [`world`] — [`world::World`]: orbit + attitude + environment advanced on
//!   integer time, producing a [`TruthSnapshot`].
//! * [`rng`] — one named, seeded random stream per noise source.
//! * [`small_angle`] — trig-free rotation vector ↔ quaternion ↔ Gibbs vector
//!   up to 0.1 rad: [`nadir_geometry::small_angle`], the workspace's one
//!   small-angle library, re-exported under its old path.
//! * [`sensors`] — gyro, earth sensor, digital sun sensor and SPS receiver
//!   models: the only code that reads truth and writes bus messages
//!   ([`nadir_interfaces`]); `sensors::intrusion` the Sun and Moon in the
//!   earth sensor's scan.
//! * [`faults`] — scheduled hardware faults (a failed earth-sensor head, the
//!   sun sensor absent, a failed wheel), applied to the bus messages and the
//!   wheel torque.
//!
//! **Architecture invariant:** this crate may know everything about the world,
//! and must never be a dependency of `nadir-fsw`.

#![deny(unsafe_op_in_unsafe_fn, clippy::undocumented_unsafe_blocks)]

pub mod actuators;
pub mod disturbances;
pub mod dynamics;
pub mod eclipse;
pub mod faults;
pub mod frames;
pub mod moon;
pub mod orbit;
pub mod rng;
pub mod sensors;
pub use nadir_geometry::small_angle;
pub mod sun;
pub mod time;
pub mod world;
mod ziggurat_tables;

pub use nadir_geometry::{Mat3, Quat, Vec3};

/// The true state of the world at one instant: what sensor models read.
///
/// Two parts: the **core** state (`t_ns` … `n_wheels`), current after every
/// [`world::World::advance_to`], and the **environment** (`sun_dir_eci`,
/// `sun_dist_m`, `sun_visible_fraction`, `gmst_rad`), valid at `env_t_ns`
/// and brought to the current time only by
/// [`world::World::update_environment`] (the runner calls it at the events
/// where a sensor or a log row reads it, not at pure gyro ticks). Every reader
/// of the environment `debug_assert`s [`Self::env_is_current`].
#[derive(Clone, Copy, Debug)]
pub struct TruthSnapshot {
    /// Simulation time, ns since the scenario epoch.
    pub t_ns: i64,
    /// Spacecraft position, ECI, m.
    pub r_eci_m: Vec3,
    /// Spacecraft velocity, ECI, m/s.
    pub v_eci_m_s: Vec3,
    /// Gravitational acceleration (the orbit force model), ECI, m/s².
    pub a_grav_eci_m_s2: Vec3,
    /// Attitude: maps ECI coordinates to body coordinates.
    pub q_body_from_eci: Quat,
    /// Body angular velocity w.r.t. ECI, body axes, rad/s.
    pub omega_body_wrt_eci_rad_s: Vec3,
    /// Wheel momenta about their spin axes, N m s (unused entries 0).
    pub wheel_h_nms: [f64; 4],
    /// Number of wheels.
    pub n_wheels: usize,
    /// Time the environment fields below are valid for, ns since the epoch
    /// (equal to `t_ns` when they are current).
    pub env_t_ns: i64,
    /// Unit vector to the Sun from the Earth's centre, ECI.
    pub sun_dir_eci: Vec3,
    /// Earth–Sun distance, m.
    pub sun_dist_m: f64,
    /// Visible fraction of the solar disc seen from the spacecraft (1 = full sun, 0 = umbra).
    pub sun_visible_fraction: f64,
    /// Greenwich mean sidereal angle (IAU-82, UT1 = UTC), rad.
    pub gmst_rad: f64,
}

/// Everything about the body w.r.t. the true orbit frame at one instant,
/// computed together by [`TruthSnapshot::orbit_relative`] (one cross product,
/// two square roots and two divisions shared by all the fields).
#[derive(Clone, Copy, Debug)]
pub struct OrbitRelative {
    /// True attitude of the body w.r.t. the true orbit frame.
    pub q_body_from_orbit: Quat,
    /// Its Gibbs vector `v/w = tan(θ/2) n̂` (infinite at a half turn).
    pub gibbs_body_from_orbit: Vec3,
    /// True roll, pitch, yaw w.r.t. the true orbit frame (the pointing error), rad.
    pub attitude_angles_rad: Vec3,
    /// Angular velocity of the orbit frame w.r.t. ECI, orbit axes, rad/s.
    pub omega_orbit_wrt_eci_in_orbit_rad_s: Vec3,
    /// True body rate w.r.t. the orbit frame, body axes, rad/s.
    pub omega_body_wrt_orbit_rad_s: Vec3,
    /// `|r × v| / r²`, rad/s (the instantaneous orbit rate of the radius vector).
    pub h_over_r2_rad_s: f64,
}

/// [`OrbitRelative`] before the Gibbs division
/// ([`TruthSnapshot::orbit_relative_core`]).
#[derive(Clone, Copy, Debug)]
pub struct OrbitRelativeCore {
    /// `vee(M − Mᵀ)` (M = `C_body_from_orbit`): the Gibbs vector of
    /// `q_body_from_orbit` times [`Self::gibbs_den`].
    pub gibbs_num: Vec3,
    /// `1 + tr M` (> 0, i.e. `4 w²`).
    pub gibbs_den: f64,
    /// As [`OrbitRelative::omega_orbit_wrt_eci_in_orbit_rad_s`].
    pub omega_orbit_wrt_eci_in_orbit_rad_s: Vec3,
    /// As [`OrbitRelative::omega_body_wrt_orbit_rad_s`].
    pub omega_body_wrt_orbit_rad_s: Vec3,
    /// As [`OrbitRelative::h_over_r2_rad_s`].
    pub h_over_r2_rad_s: f64,
    /// `tr M`: the other fields are those of [`TruthSnapshot::orbit_relative`]
    /// only when it is > 0.
    pub trace: f64,
}

impl OrbitRelativeCore {
    /// From the snapshot's position, velocity, gravitational acceleration
    /// (ECI), `q_body_from_eci` and body rate, with no test and no branch
    /// (so that a loop over many instants vectorises; the caller tests
    /// [`Self::trace`] > 0).
    ///
    /// No up-front validity test: r = 0, h = 0 or a non-finite input makes
    /// an entry of M NaN (0·∞, ∞·0, ∞ − ∞), every entry enters the trace,
    /// and the trace test fails.
    #[inline(always)]
    pub fn new(r: &Vec3, v: &Vec3, a: &Vec3, q: &Quat, omega_body_wrt_eci: &Vec3) -> Self {
        let rn2 = r.norm_squared();
        let h = r.cross(v);
        let hn2 = h.norm_squared();
        let rn = rn2.sqrt();
        let hn = hn2.sqrt();
        let k = 1.0 / (rn * hn);
        let (irn, ihn) = (hn * k, rn * k);
        // C(q) u for q = (w, v), Hamilton (q ⊗ u ⊗ q* = C u):
        // t = 2 v × u, C u = u + w t + v × t.
        let qv = Vec3::new(q.i, q.j, q.k);
        let rot = |u: &Vec3| {
            let t = qv.cross(u) * 2.0;
            u + t * q.w + qv.cross(&t)
        };
        // Columns of M = C_body_from_orbit (m_j[i] = M[i][j]).
        let m2 = rot(r) * (-irn);
        let m1 = rot(&h) * (-ihn);
        let m0 = m1.cross(&m2);
        let tr = m0.x + m1.y + m2.z;
        let wy = -hn * (irn * irn);
        let wz = -rn * a.dot(&h) * (ihn * ihn);
        let w_oe_b = m1 * wy + m2 * wz;
        OrbitRelativeCore {
            gibbs_num: Vec3::new(m1.z - m2.y, m2.x - m0.z, m0.y - m1.x),
            gibbs_den: 1.0 + tr,
            omega_orbit_wrt_eci_in_orbit_rad_s: Vec3::new(0.0, wy, wz),
            omega_body_wrt_orbit_rad_s: omega_body_wrt_eci - w_oe_b,
            h_over_r2_rad_s: -wy,
            trace: tr,
        }
    }
}

impl TruthSnapshot {
    /// The true orbit frame (CCSDS LVLH).
    pub fn q_orbit_from_eci(&self) -> Quat {
        nadir_geometry::q_orbit_from_eci(&self.r_eci_m, &self.v_eci_m_s)
            .unwrap_or_else(Quat::identity)
    }
    /// True attitude of the body w.r.t. the true orbit frame.
    pub fn q_body_from_orbit(&self) -> Quat {
        self.q_body_from_eci * self.q_orbit_from_eci().inverse()
    }
    /// True roll, pitch, yaw w.r.t. the true orbit frame (the pointing error), rad.
    /// (The sensor models use this step-by-step form; [`Self::orbit_relative`]
    /// gives the same values to rounding, cheaper, for the per-cycle metrics.)
    pub fn attitude_angles_rad(&self) -> Vec3 {
        nadir_geometry::attitude_angles(&self.q_body_from_orbit())
    }
    /// [`OrbitRelative`] at this instant.
    ///
    /// Method: the orbit axes `x, y, z` (docs/model.md#conventions: `z = −r̂`, `y = −ĥ` with
    /// `h = r × v`, `x = y × z`) are the columns of `C_eci_from_orbit`, so
    /// the columns of `M = C_body_from_orbit` are `C(q_body_from_eci)` times
    /// them: `M e_z = −(C r)/|r|`, `M e_y = −(C h)/|h|` and, a rotation
    /// preserving cross products, `M e_x = M e_y × M e_z` (two quaternion
    /// rotations `C u = u + w t + v × t`, `t = 2 v × u`, one cross product,
    /// one division for both inverse norms).
    /// With `4w² = 1 + tr M` and `M − Mᵀ = 4w [v]×`, the Gibbs vector of
    /// `q_body_from_orbit` is `g = v/w = vee(M − Mᵀ)/(1 + tr M)` (no square
    /// root), taken when `tr M > 0`, i.e. the body within 120° of the orbit
    /// frame; otherwise the quaternion product `q_body_from_eci ⊗
    /// q_orbit_from_eci⁻¹`. The angles are `rotvec(q_orbit_from_body) =
    /// −2 atan(|g|)/|g| · g` ([`small_angle::rotvec_from_gibbs`], the series
    /// of [`small_angle::rotvec`]) and `ω_b/o = ω_b/eci − M ω_o/eci` with
    /// `ω_o/eci = (0, −h/r², −r a_h/h)`, `a_h = a·ĥ` (docs/model.md#conventions,
    /// [`frames::omega_orbit_wrt_eci_in_orbit`]). Same quantities as the
    /// step-by-step helpers to rounding (unit test
    /// `orbit_relative_matches_quaternion_products`).
    /// A degenerate orbit (r = 0 or r ∥ v) uses the identity orbit frame, as
    /// [`Self::q_orbit_from_eci`] does.
    #[inline]
    pub fn orbit_relative(&self) -> OrbitRelative {
        let Some(c) = self.orbit_relative_core() else {
            return self.orbit_relative_slow();
        };
        let iw4 = 1.0 / c.gibbs_den; // 1/(4 w²)
        let g = c.gibbs_num * iw4;
        // w = ½√(1 + tr M), v = g w (dead code unless a caller reads it).
        let qw = 0.5 * c.gibbs_den.sqrt();
        let q_bo = Quat::new_unchecked(nadir_geometry::Quaternion::new(
            qw,
            g.x * qw,
            g.y * qw,
            g.z * qw,
        ));
        OrbitRelative {
            q_body_from_orbit: q_bo,
            gibbs_body_from_orbit: g,
            attitude_angles_rad: -small_angle::rotvec_from_gibbs(&g),
            omega_orbit_wrt_eci_in_orbit_rad_s: c.omega_orbit_wrt_eci_in_orbit_rad_s,
            omega_body_wrt_orbit_rad_s: c.omega_body_wrt_orbit_rad_s,
            h_over_r2_rad_s: c.h_over_r2_rad_s,
        }
    }
    /// The division-free part of [`Self::orbit_relative`]'s rotation-matrix
    /// path (its method, up to `g = vee(M − Mᵀ)/(1 + tr M)`;
    /// [`OrbitRelativeCore::new`]): `None` when `tr M > 0` fails (body 120°
    /// or more from the orbit frame, degenerate orbit, non-finite input),
    /// where [`Self::orbit_relative`] takes the quaternion products.
    #[inline(always)]
    pub fn orbit_relative_core(&self) -> Option<OrbitRelativeCore> {
        let c = OrbitRelativeCore::new(
            &self.r_eci_m,
            &self.v_eci_m_s,
            &self.a_grav_eci_m_s2,
            &self.q_body_from_eci,
            &self.omega_body_wrt_eci_rad_s,
        );
        // Also fails for NaN (degenerate orbit or non-finite input).
        if c.trace > 0.0 {
            Some(c)
        } else {
            None
        }
    }
    /// [`Self::orbit_relative`] by quaternion products (the general path).
    #[cold]
    fn orbit_relative_slow(&self) -> OrbitRelative {
        let q_bo = self.q_body_from_eci * self.q_orbit_from_eci().inverse();
        let w_oe = self.omega_orbit_wrt_eci_in_orbit_rad_s();
        let rn2 = self.r_eci_m.norm_squared();
        OrbitRelative {
            q_body_from_orbit: q_bo,
            gibbs_body_from_orbit: Vec3::new(q_bo.i, q_bo.j, q_bo.k) / q_bo.w,
            attitude_angles_rad: nadir_geometry::attitude_angles(&q_bo),
            omega_orbit_wrt_eci_in_orbit_rad_s: w_oe,
            omega_body_wrt_orbit_rad_s: self.omega_body_wrt_eci_rad_s - q_bo * w_oe,
            h_over_r2_rad_s: self.r_eci_m.cross(&self.v_eci_m_s).norm() / rn2,
        }
    }
    /// Angular velocity of the true orbit frame w.r.t. ECI, orbit components,
    /// rad/s: (0, −h/r², −r·a_h/h) with a_h the gravitational acceleration
    /// along the orbit normal (docs/model.md#conventions).
    pub fn omega_orbit_wrt_eci_in_orbit_rad_s(&self) -> Vec3 {
        frames::omega_orbit_wrt_eci_in_orbit(&self.r_eci_m, &self.v_eci_m_s, &self.a_grav_eci_m_s2)
    }
    /// True body rate w.r.t. the orbit frame, body axes, rad/s (the drift rate).
    pub fn omega_body_wrt_orbit_rad_s(&self) -> Vec3 {
        let q_bo = self.q_body_from_orbit();
        self.omega_body_wrt_eci_rad_s - q_bo * self.omega_orbit_wrt_eci_in_orbit_rad_s()
    }
    /// True when the environment fields (Sun, eclipse, GMST) are valid at `t_ns`.
    #[inline]
    pub fn env_is_current(&self) -> bool {
        self.env_t_ns == self.t_ns
    }
    /// True when the spacecraft is in umbra or penumbra (environment field:
    /// debug-asserts [`Self::env_is_current`]).
    pub fn in_eclipse(&self) -> bool {
        debug_assert!(self.env_is_current(), "environment read while stale");
        self.sun_visible_fraction < 1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `orbit_relative` (rotation-matrix path) against the quaternion-product
    /// path, over random orbits and attitudes up to 170° from the orbit frame.
    #[test]
    fn orbit_relative_matches_quaternion_products() {
        let mut s = rng::RngStreams::new(3).stream("test/orbit_relative");
        let (mut max_dq, mut max_dg) = (0.0f64, 0.0f64);
        for k in 0..20_000 {
            let r = Vec3::new(s.normal(), s.normal(), s.normal()) * 7.0e6;
            let v = Vec3::new(s.normal(), s.normal(), s.normal()) * 7.5e3;
            let a = -r * (3.986e14 / r.norm().powi(3))
                + Vec3::new(s.normal(), s.normal(), s.normal()) * 1e-2;
            let snap0 = TruthSnapshot {
                t_ns: 0,
                r_eci_m: r,
                v_eci_m_s: v,
                a_grav_eci_m_s2: a,
                q_body_from_eci: Quat::identity(),
                omega_body_wrt_eci_rad_s: Vec3::new(s.normal(), s.normal(), s.normal()) * 1e-2,
                wheel_h_nms: [0.0; 4],
                n_wheels: 3,
                env_t_ns: 0,
                sun_dir_eci: Vec3::x(),
                sun_dist_m: 1.0,
                sun_visible_fraction: 1.0,
                gmst_rad: 0.0,
            };
            // Attitude: orbit frame composed with an offset of 1e-9 … 3 rad.
            let mag = 1e-9 * 10f64.powf(9.5 * s.uniform());
            let off = Vec3::new(s.normal(), s.normal(), s.normal()).normalize() * mag;
            let q_be = Quat::from_scaled_axis(off) * snap0.q_orbit_from_eci();
            let snap = TruthSnapshot {
                q_body_from_eci: q_be,
                ..snap0
            };
            let f = snap.orbit_relative();
            let g = snap.orbit_relative_slow();
            let dq = (f.q_body_from_orbit.inverse() * g.q_body_from_orbit).angle();
            max_dq = max_dq.max(dq);
            // (w from the trace, v = g w: a few ulps of the unit quaternion.)
            assert!(dq < 4e-15, "{k}: dq {dq}");
            let gq = g.q_body_from_orbit;
            let g_ref = Vec3::new(gq.i, gq.j, gq.k) / gq.w;
            let dg = (f.gibbs_body_from_orbit - g_ref).norm();
            max_dg = max_dg.max(dg / (1.0 + g_ref.norm_squared()));
            // Relative to 1 + |g|² = 1/w² (the error of v/w with w's).
            assert!(dg <= 4e-15 * (1.0 + g_ref.norm_squared()), "{k}: dg {dg}");
            let da = (f.attitude_angles_rad - g.attitude_angles_rad).norm();
            assert!(da < 4e-15 * (1.0 + mag), "{k}: da {da} at {mag}");
            let dw = (f.omega_body_wrt_orbit_rad_s - g.omega_body_wrt_orbit_rad_s).norm();
            assert!(
                dw < 1e-17 + 1e-14 * g.omega_body_wrt_orbit_rad_s.norm(),
                "{k}: dw {dw}"
            );
            let dwo = (f.omega_orbit_wrt_eci_in_orbit_rad_s - g.omega_orbit_wrt_eci_in_orbit_rad_s)
                .norm();
            assert!(
                // a_h = a·ĥ cancels (a is nearly radial): condition r|a|/h.
                dwo <= 1e-15
                    * (g.omega_orbit_wrt_eci_in_orbit_rad_s.norm()
                        + r.norm() * a.norm() / r.cross(&v).norm()),
                "{k}: {dwo} {:?} {:?}",
                f.omega_orbit_wrt_eci_in_orbit_rad_s,
                g.omega_orbit_wrt_eci_in_orbit_rad_s
            );
            assert!((f.h_over_r2_rad_s - g.h_over_r2_rad_s).abs() <= 1e-15 * g.h_over_r2_rad_s);
        }
        eprintln!("max dq {max_dq:e}, max dg/(1+|g|²) {max_dg:e}");
    }

    /// A degenerate orbit (r = 0, r ∥ v) or a non-finite state takes the
    /// general path (identity orbit frame): no up-front test, the NaN trace does it.
    #[test]
    fn orbit_relative_degenerate_takes_the_general_path() {
        let base = TruthSnapshot {
            t_ns: 0,
            r_eci_m: Vec3::new(7e6, 0.0, 0.0),
            v_eci_m_s: Vec3::new(0.0, 7.5e3, 0.0),
            a_grav_eci_m_s2: Vec3::new(-8.0, 0.0, 0.0),
            q_body_from_eci: Quat::from_scaled_axis(Vec3::new(0.1, -0.2, 0.3)),
            omega_body_wrt_eci_rad_s: Vec3::new(1e-3, -1e-3, 2e-3),
            wheel_h_nms: [0.0; 4],
            n_wheels: 3,
            sun_dir_eci: Vec3::x(),
            sun_dist_m: 1.0,
            sun_visible_fraction: 1.0,
            gmst_rad: 0.0,
            env_t_ns: 0,
        };
        let bits = |o: &OrbitRelative| {
            let q = o.q_body_from_orbit.into_inner().coords;
            [
                q[0],
                q[1],
                q[2],
                q[3],
                o.attitude_angles_rad.x,
                o.omega_body_wrt_orbit_rad_s.y,
                o.h_over_r2_rad_s,
            ]
            .map(f64::to_bits)
        };
        for (r, v) in [
            (Vec3::zeros(), base.v_eci_m_s),
            (base.r_eci_m, base.r_eci_m * 1e-3),
            (Vec3::new(f64::INFINITY, 0.0, 0.0), base.v_eci_m_s),
            (Vec3::new(f64::NAN, 0.0, 0.0), base.v_eci_m_s),
        ] {
            let snap = TruthSnapshot {
                r_eci_m: r,
                v_eci_m_s: v,
                ..base
            };
            assert_eq!(
                bits(&snap.orbit_relative()),
                bits(&snap.orbit_relative_slow()),
                "{r:?} {v:?}"
            );
        }
    }
}
