//! # World: orbit + attitude + environment on integer time
//!
//! * Inputs: [`WorldConfig`] (epoch, elements, force model, spacecraft,
//!   initial attitude/rates/wheel momenta, shadow model) and, at every
//!   [`World::advance_to`], the wheel torque command (zero-order hold).
//! * Output: [`crate::TruthSnapshot`] at the current time ([`World::snapshot`]),
//!   the sub-satellite point ([`World::geodetic_lat_lon_rad`]).
//! * How it works (see each module for the equations):
//!   - orbit: RK4 at 1 s on its own grid ([`crate::orbit::OrbitTrack`]),
//!     quintic Hermite interpolation at event times — off the fast step;
//!   - attitude: one RK4 gyrostat step per event (events longer than
//!     [`MAX_ATTITUDE_STEP_NS`] are split), gravity gradient at mid-step
//!     ([`crate::dynamics::Gyrostat`]);
//!   - Sun: series every 300 s, linear interpolation ([`crate::sun::SunTrack`]),
//!     apparent direction;
//!   - eclipse: [`crate::eclipse`] with early-outs;
//!   - GMST: IAU-82 evaluated at `UT1 = UTC(epoch) + t` (continuous; a leap
//!     second inside a run does not make the Earth jump — within the documented
//!     UT1 = UTC approximation).
//! * Core and environment: `advance_to` computes the core of the snapshot
//!   (r, v, gravitational acceleration, attitude, rate, wheel momenta — what
//!   the gyro and the per-cycle metrics read); the environment (Sun
//!   direction and distance, eclipse fraction, GMST) is computed only by
//!   [`World::update_environment`], at the current time, and is stamped with
//!   `env_t_ns` (sensors reading it debug-assert that it is current).
//! * `advance_to` and `update_environment` do not allocate
//!   (`tests/world_no_alloc.rs`); `snapshot()` is a copy and `snapshot_ref()`
//!   a reference (the runner's per-event path).
//! * Cost (callgrind, `examples/truth_step.rs`, one orbit of 32.768 ms
//!   steps): ≈ 585 instructions per `advance_to` on a CPU with AVX2 (the
//!   AVX2 copy, [`World::advance_to`] → `advance_avx2` with the attitude
//!   step's vector copy inlined), ≈ 833 with the scalar copy (the attitude
//!   step the most of them: RK4 + Magnus + gravity gradient, written for
//!   short dependency chains rather than few instructions,
//!   [`crate::dynamics::Gyrostat::step`]; the orbit Hermite evaluation,
//!   gravity, the `∫ω dt` sum and step bookkeeping the rest, the 1 s orbit
//!   RK4 amortised; the step's [`crate::dynamics::OrbitContext`] is the two
//!   positions and their reciprocal norms, stored without arithmetic; the
//!   next step's orbit point is evaluated one step ahead, `OrbitAhead`).
//!   Both copies give the same bits (`tests::vector_and_scalar_worlds_agree_bit_for_bit`).
//!   `update_environment` (Sun, eclipse, GMST) ≈ 215 per
//!   call (`examples/truth_loop.rs`), which the runner makes at the 4 Hz
//!   sensor and log events only (before the split, Sun, eclipse and GMST
//!   cost ≈ 240 at every event).
//!   Wall time: benches/truth_step.rs.
//! * Initial attitude: `q_body_from_eci = q_body_from_orbit(angles) ⊗ q_orbit_from_eci(r0, v0)`;
//!   initial rate `ω_b/eci = ω_b/o + C_bo ω_o/eci` with the orbit-frame rate of docs/model.md#conventions.
//! * Tests: `tests/val_world.rs` (world end to end vs the orbit propagator,
//!   rates and frames), `tests/val_dynamics.rs`, benchmark `benches/truth_step.rs`.

use crate::dynamics::{
    AttitudeState, DisturbanceEnv, DynamicsError, Gyrostat, OrbitContext, SpacecraftConfig,
};
use crate::eclipse::{self, ShadowModel};
use crate::frames;
use crate::orbit::{self, ForceModel, OrbitError, OrbitTrack, Propagator};
use crate::sun::SunTrack;
use crate::time;
use crate::{TruthSnapshot, Vec3};
use hifitime::Epoch;
use nadir_interfaces::{WheelCommand, MAX_WHEELS};

/// Longest attitude integration step, ns (events longer than this are split).
pub const MAX_ATTITUDE_STEP_NS: i64 = 50_000_000;

/// Everything needed to start the world.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WorldConfig {
    /// Scenario epoch (simulation time 0).
    pub epoch: Epoch,
    /// Osculating elements at the epoch.
    pub elements: orbit::Elements,
    /// Gravity model.
    pub force_model: ForceModel,
    /// Inertia, wheels, gravity gradient, disturbances.
    pub spacecraft: SpacecraftConfig,
    /// Roll, pitch, yaw of the body w.r.t. the orbit frame at t = 0, rad
    /// ([`nadir_geometry::q_body_from_orbit_from_angles`]).
    pub initial_attitude_rad: Vec3,
    /// Body rate w.r.t. the orbit frame at t = 0, body axes, rad/s.
    pub initial_rate_body_wrt_orbit_rad_s: Vec3,
    /// Wheel momenta at t = 0, N m s (entries beyond the wheel count ignored).
    pub initial_wheel_h_nms: [f64; 4],
    /// Shadow model.
    pub eclipse_model: ShadowModel,
}

impl WorldConfig {
    /// The paper's Table 1 scenario as docs/model.md#table-1 reads it: epoch
    /// 2002-01-01T03:50:00 UTC, J2, Table-1 spacecraft with gravity gradient,
    /// nadir attitude at rest in the orbit frame, idle wheels, conical shadow.
    pub fn table1() -> WorldConfig {
        WorldConfig {
            epoch: time::parse_epoch_utc("2002-01-01T03:50:00Z").expect("valid literal"),
            elements: orbit::Elements::table1(),
            force_model: ForceModel::J2,
            spacecraft: SpacecraftConfig::table1(),
            initial_attitude_rad: Vec3::zeros(),
            initial_rate_body_wrt_orbit_rad_s: Vec3::zeros(),
            initial_wheel_h_nms: [0.0; 4],
            eclipse_model: ShadowModel::Conical,
        }
    }
}

/// A bad world parameter (the field, its value and the allowed range).
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum WorldError {
    /// Orbit elements.
    #[error(transparent)]
    Orbit(#[from] OrbitError),
    /// Spacecraft.
    #[error(transparent)]
    Spacecraft(#[from] DynamicsError),
    /// Initial conditions.
    #[error("world parameter `{field}` = {value} is outside the allowed range {range}")]
    OutOfRange {
        /// Field name.
        field: &'static str,
        /// Offending value.
        value: f64,
        /// Allowed range.
        range: &'static str,
    },
}

/// The simulated world.
#[derive(Clone, Debug)]
// Cache-line aligned, so that no 16-byte load of its hot fields splits a line
// whatever the stack address: `truth/one_orbit_32ms_steps` was bimodal from
// process to process (about 15.4 or 18.3 ms) without it, 15.2–15.6 ms with it.
#[repr(align(64))]
pub struct World {
    epoch: Epoch,
    jd_utc_whole: f64,
    jd_utc_frac0: f64,
    orbit: OrbitTrack,
    dyn_: Gyrostat,
    att: AttitudeState,
    need_ctx: bool,
    /// The aerodynamic or solar-pressure torque is on: each step gets its
    /// mid-step [`DisturbanceEnv`].
    need_env: bool,
    shadow: ShadowModel,
    sun: SunTrack,
    /// 1/|r| at the current time.
    inv_r: f64,
    /// The orbit one step ahead ([`OrbitAhead`]).
    ahead: OrbitAhead,
    /// `∫ω dt` (body axes) since the last [`World::take_rate_integral`].
    rate_integral: Vec3,
    snap: TruthSnapshot,
}

/// The orbit at the end of the next step, evaluated during the current one.
///
/// A step needs the orbit at its end (the gravity gradient's chord, the
/// snapshot), and the Hermite evaluation, square root and division that give
/// it would otherwise head the step's dependency chain. So each step also
/// evaluates the orbit one step of the same length ahead, when that time is
/// in the current Hermite segment, off the chain; the next step uses it if it
/// ends at that time (in a fixed-step loop, every step but the one after an
/// orbit node). The value is the one the next step would compute (the same
/// segment, the same operations): the same bits with or without it.
/// `examples/truth_step.rs`: 54.6 → 51.2 ns per world step (medians of 25
/// interleaved runs); `tests::orbit_ahead_gives_the_bits_of_direct_evaluation`.
#[derive(Clone, Copy, Debug)]
struct OrbitAhead {
    /// Time, ns (−1: none).
    t_ns: i64,
    r_eci_m: Vec3,
    v_eci_m_s: Vec3,
    inv_r: f64,
}

impl OrbitAhead {
    const NONE: OrbitAhead = OrbitAhead {
        t_ns: -1,
        r_eci_m: Vec3::new(0.0, 0.0, 0.0),
        v_eci_m_s: Vec3::new(0.0, 0.0, 0.0),
        inv_r: 0.0,
    };

    /// The orbit at `t_ns` if the current segment of `track` holds it, else
    /// none (the propagator is not stepped ahead). Field by field: the next
    /// step loads each field as it was stored (a load spanning two stores is
    /// not forwarded from them; a whole-struct copy here cost 2.5 ns a step).
    #[inline(always)]
    fn update(&mut self, track: &OrbitTrack, t_ns: i64) {
        match track.eval_within(t_ns) {
            Some((r, v)) => {
                self.t_ns = t_ns;
                self.r_eci_m = r;
                self.v_eci_m_s = v;
                self.inv_r = 1.0 / r.norm();
            }
            None => self.t_ns = -1,
        }
    }
}

impl World {
    /// Validate the configuration and set up the world at t = 0.
    pub fn new(cfg: &WorldConfig) -> Result<World, WorldError> {
        let prop = Propagator::from_elements(&cfg.elements, cfg.force_model)?;
        let dyn_ = Gyrostat::new(&cfg.spacecraft)?;
        for (field, v) in [
            ("initial_attitude_rad", &cfg.initial_attitude_rad),
            (
                "initial_rate_body_wrt_orbit_rad_s",
                &cfg.initial_rate_body_wrt_orbit_rad_s,
            ),
        ] {
            for x in v.iter() {
                if !x.is_finite() {
                    return Err(WorldError::OutOfRange {
                        field,
                        value: *x,
                        range: "finite",
                    });
                }
            }
        }
        let n = dyn_.n_wheels();
        let mut h = [0.0; MAX_WHEELS];
        for (k, &v) in cfg.initial_wheel_h_nms.iter().enumerate().take(n) {
            if !(v.is_finite() && v.abs() <= dyn_.h_max_nms()) {
                return Err(WorldError::OutOfRange {
                    field: "initial_wheel_h_nms",
                    value: v,
                    range: "[−h_max, h_max] (wheels.h_max_nms)",
                });
            }
            h[k] = v;
        }
        let r0 = prop.state().r_m;
        let v0 = prop.state().v_m_s;
        let a0 = prop.state().a_m_s2;
        let q_oe = nadir_geometry::q_orbit_from_eci(&r0, &v0).ok_or(WorldError::OutOfRange {
            field: "elements",
            value: r0.norm(),
            range: "non-degenerate r, v",
        })?;
        let q_bo = nadir_geometry::q_body_from_orbit_from_angles(&cfg.initial_attitude_rad);
        let w_oe = frames::omega_orbit_wrt_eci_in_orbit(&r0, &v0, &a0);
        let att = AttitudeState {
            q_body_from_eci: q_bo * q_oe,
            omega_body_wrt_eci_rad_s: cfg.initial_rate_body_wrt_orbit_rad_s + q_bo * w_oe,
            wheel_h_nms: h,
        };
        let (jd_w, jd_f) = time::jd_utc_split(&cfg.epoch);
        let sun = SunTrack::new(time::jd_tt(&cfg.epoch));
        // What the step needs is the torque model's to say (the one place
        // the torque terms are defined).
        let need_ctx = dyn_.torques().needs_orbit();
        let need_env = dyn_.torques().needs_env();
        let snap = TruthSnapshot {
            t_ns: 0,
            r_eci_m: r0,
            v_eci_m_s: v0,
            a_grav_eci_m_s2: a0,
            q_body_from_eci: att.q_body_from_eci,
            omega_body_wrt_eci_rad_s: att.omega_body_wrt_eci_rad_s,
            wheel_h_nms: h,
            n_wheels: n,
            env_t_ns: -1,
            sun_dir_eci: Vec3::x(),
            sun_dist_m: 1.0,
            sun_visible_fraction: 1.0,
            gmst_rad: 0.0,
        };
        let mut w = World {
            epoch: cfg.epoch,
            jd_utc_whole: jd_w,
            jd_utc_frac0: jd_f,
            orbit: OrbitTrack::new(prop),
            dyn_,
            att,
            need_ctx,
            need_env,
            shadow: cfg.eclipse_model,
            sun,
            inv_r: 1.0 / r0.norm(),
            ahead: OrbitAhead::NONE,
            rate_integral: Vec3::zeros(),
            snap,
        };
        w.finish_core();
        w.update_environment();
        Ok(w)
    }

    /// Current simulation time, ns since the epoch.
    #[inline]
    pub fn t_ns(&self) -> i64 {
        self.snap.t_ns
    }

    /// Scenario epoch.
    pub fn epoch(&self) -> Epoch {
        self.epoch
    }

    /// The gyrostat model (inertia, wheel axes, limits).
    pub fn dynamics(&self) -> &Gyrostat {
        &self.dyn_
    }

    /// Switch the AVX2 copy of the attitude step off or back on
    /// ([`Gyrostat::set_vector_path`]; the same bits either way). For tests
    /// and benchmarks.
    pub fn set_vector_path(&mut self, on: bool) {
        self.dyn_.set_vector_path(on);
    }

    /// Integrate from the current time to `t_ns` (> current) with the wheel
    /// command held constant (zero-order hold). Times not after the current
    /// time are ignored. Updates the core of the snapshot (orbit, gravity,
    /// attitude, wheels) only; the environment stays at its previous time
    /// until [`Self::update_environment`]. No allocation.
    pub fn advance_to(&mut self, t_ns: i64, cmd: &WheelCommand) {
        if self.need_env {
            return self.advance_to_with_env(t_ns, cmd);
        }
        #[cfg(target_arch = "x86_64")]
        if self.dyn_.vector_path() {
            // SAFETY: the gyrostat takes its vector path only on a CPU that
            // reports AVX2 (`Gyrostat::vector_path`).
            return unsafe { self.advance_avx2(t_ns, cmd) };
        }
        self.advance_impl::<false, false>(t_ns, cmd);
    }

    /// [`Self::advance_to`] compiled for AVX2 (the orbit evaluation, the
    /// bookkeeping and the attitude step's vector copy in one function).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    #[inline(never)]
    fn advance_avx2(&mut self, t_ns: i64, cmd: &WheelCommand) {
        self.advance_impl::<false, true>(t_ns, cmd);
    }

    /// [`Self::advance_to`] when the surface torques are on (each step gets
    /// its [`DisturbanceEnv`]); out of line, so the plain path is the code it
    /// was without them.
    #[inline(never)]
    fn advance_to_with_env(&mut self, t_ns: i64, cmd: &WheelCommand) {
        self.advance_impl::<true, false>(t_ns, cmd);
    }

    #[inline(always)]
    fn advance_impl<const ENV: bool, const AVX2: bool>(&mut self, t_ns: i64, cmd: &WheelCommand) {
        while self.snap.t_ns < t_ns {
            let t0 = self.snap.t_ns;
            let t1 = t_ns.min(t0 + MAX_ATTITUDE_STEP_NS);
            let (r1, v1, inv1) = if t1 == self.ahead.t_ns {
                (self.ahead.r_eci_m, self.ahead.v_eci_m_s, self.ahead.inv_r)
            } else {
                let (r1, v1) = self.orbit.eval(t1);
                (r1, v1, 1.0 / r1.norm())
            };
            self.ahead.update(&self.orbit, t1 + (t1 - t0));
            let dt = (t1 - t0) as f64 * 1e-9;
            let ctx = self.need_ctx.then(|| {
                OrbitContext::from_positions_inv(&self.snap.r_eci_m, self.inv_r, &r1, inv1)
            });
            let env = if ENV {
                Some(self.disturbance_env(t0, t1, &r1, &v1))
            } else {
                None
            };
            // The orbit state is stored before the attitude step, so nothing
            // stays live in registers across the call.
            self.snap.t_ns = t1;
            self.snap.r_eci_m = r1;
            self.snap.v_eci_m_s = v1;
            self.inv_r = inv1;
            self.rate_integral += if ENV {
                self.dyn_.step_env(
                    &mut self.att,
                    dt,
                    &cmd.torque_nm,
                    ctx.as_ref(),
                    env.as_ref(),
                )
            } else if AVX2 {
                #[cfg(target_arch = "x86_64")]
                // SAFETY: `AVX2` is true only in `advance_avx2`, which runs
                // with AVX2 enabled on a CPU that has it.
                unsafe {
                    self.dyn_
                        .step_avx2_inline(&mut self.att, dt, &cmd.torque_nm, ctx.as_ref())
                }
                #[cfg(not(target_arch = "x86_64"))]
                unreachable!("AVX2 world path on a non-x86-64 target")
            } else {
                self.dyn_
                    .step(&mut self.att, dt, &cmd.torque_nm, ctx.as_ref())
            };
        }
        self.finish_core();
    }

    /// The mid-step environment of the surface torques for the step from the
    /// current state (time `t0`) to `t1` at (`r1`, `v1`): chord-midpoint
    /// position and velocity, the Sun at the mid-step time and the visible
    /// fraction of its disc there.
    #[inline(never)]
    fn disturbance_env(&mut self, t0: i64, t1: i64, r1: &Vec3, v1: &Vec3) -> DisturbanceEnv {
        let r_mid = (self.snap.r_eci_m + r1) * 0.5;
        let v_mid = (self.snap.v_eci_m_s + v1) * 0.5;
        self.env_at(t0 + (t1 - t0) / 2, &r_mid, &v_mid)
    }

    /// The surface torques' environment at time `t_ns` and position `r`,
    /// velocity `v`: the Sun then and the visible fraction of its disc at `r`.
    #[inline]
    fn env_at(&mut self, t_ns: i64, r: &Vec3, v: &Vec3) -> DisturbanceEnv {
        let (u, d) = self.sun.eval(t_ns);
        DisturbanceEnv {
            v_eci_m_s: *v,
            sun_dir_eci: u,
            sun_dist_m: d,
            sun_visible_fraction: eclipse::visible_fraction(self.shadow, r, &u, d),
        }
    }

    /// The external torque on the body at the current state (gravity
    /// gradient and every disturbance that is on), body axes, N m — what the
    /// attitude step would hold over a step starting now (evaluated at this
    /// instant: position, velocity and Sun now). For logs and torque budgets.
    pub fn external_torque_body_nm(&mut self) -> Vec3 {
        let (ctx, env) = self.torque_inputs_now();
        self.dyn_
            .external_torque_body(&self.att, ctx.as_ref(), env.as_ref())
    }

    /// [`Self::external_torque_body_nm`] in two parts, (gravity gradient,
    /// disturbances), body axes, N m (see
    /// [`Gyrostat::external_torque_parts_body`]).
    pub fn external_torque_parts_body_nm(&mut self) -> (Vec3, Vec3) {
        let (ctx, env) = self.torque_inputs_now();
        self.dyn_
            .external_torque_parts_body(&self.att, ctx.as_ref(), env.as_ref())
    }

    /// The orbit context and disturbance environment at this instant (a step
    /// of zero length from now).
    fn torque_inputs_now(&mut self) -> (Option<OrbitContext>, Option<DisturbanceEnv>) {
        let r = self.snap.r_eci_m;
        let ctx = OrbitContext::from_positions_inv(&r, self.inv_r, &r, self.inv_r);
        let (t, v) = (self.snap.t_ns, self.snap.v_eci_m_s);
        let env = self.need_env.then(|| self.env_at(t, &r, &v));
        (self.need_ctx.then_some(ctx), env)
    }

    /// The integral of the body rate `∫ω dt` (body axes, rad) since the
    /// previous call (or since the start), and restart it from zero.
    ///
    /// This is what an ideal rate-integrating gyro with its input axes on the
    /// body axes accumulates over the interval: the sum of the attitude
    /// integrator's per-step cubic-Hermite integrals of ω
    /// ([`crate::dynamics::Gyrostat::step`]), locally O(h⁵), so O(h⁴) over an
    /// interval. The quaternion reconstruction
    /// `rotvec(q(t0) q(t1)⁻¹)` equals it up to the coning terms
    /// (`(h²/12) ω0 × ω1` per step and the non-commutativity of the steps,
    /// ~|Δθ|² ≈ 1e-9 rad in the default scenario;
    /// `tests/val_dynamics.rs::val_world_rate_integral_gyro_matches_quaternion_gyro`).
    #[inline]
    pub fn take_rate_integral(&mut self) -> Vec3 {
        core::mem::replace(&mut self.rate_integral, Vec3::zeros())
    }

    /// Fill the core derived fields of the snapshot at the current time:
    /// the gravitational acceleration (the orbit-frame rate of the per-cycle
    /// metrics needs it) and the attitude state.
    #[inline]
    fn finish_core(&mut self) {
        let s = &mut self.snap;
        s.a_grav_eci_m_s2 = self.orbit.model().accel_inv(&s.r_eci_m, self.inv_r);
        s.q_body_from_eci = self.att.q_body_from_eci;
        s.omega_body_wrt_eci_rad_s = self.att.omega_body_wrt_eci_rad_s;
        s.wheel_h_nms = self.att.wheel_h_nms;
    }

    /// Bring the environment fields of the snapshot (`sun_dir_eci`,
    /// `sun_dist_m`, `sun_visible_fraction`, `gmst_rad`) to the current time
    /// and set `env_t_ns` to it. Idempotent (a second call at the same time
    /// does nothing). Call it before any sensor or log reads those fields —
    /// they debug-assert [`TruthSnapshot::env_is_current`]. No allocation.
    #[inline]
    pub fn update_environment(&mut self) {
        let t = self.snap.t_ns;
        if self.snap.env_t_ns == t {
            return;
        }
        let s = &mut self.snap;
        let (u, d) = self.sun.eval(t);
        s.sun_dir_eci = u;
        s.sun_dist_m = d;
        s.sun_visible_fraction = eclipse::visible_fraction(self.shadow, &s.r_eci_m, &u, d);
        s.gmst_rad = frames::gmst82_rad(
            self.jd_utc_whole,
            self.jd_utc_frac0 + t as f64 * (1.0 / 86_400e9),
        );
        s.env_t_ns = t;
    }

    /// Everything at the current time (a copy; cheap).
    #[inline]
    pub fn snapshot(&self) -> TruthSnapshot {
        self.snap
    }

    /// Everything at the current time, by reference (no copy; the runner's
    /// per-event path).
    #[inline]
    pub fn snapshot_ref(&self) -> &TruthSnapshot {
        &self.snap
    }

    /// Attitude state (quaternion, rate, wheel momenta).
    pub fn attitude(&self) -> &AttitudeState {
        &self.att
    }

    /// Geodetic latitude and longitude (WGS-84) of the sub-satellite point, rad
    /// (reads GMST: call [`Self::update_environment`] first).
    pub fn geodetic_lat_lon_rad(&self) -> (f64, f64) {
        debug_assert!(self.snap.env_is_current(), "GMST read while stale");
        let g = frames::ecef_to_geodetic(&frames::eci_to_ecef_pos(
            &self.snap.r_eci_m,
            self.snap.gmst_rad,
        ));
        (g.lat_rad, g.lon_rad)
    }

    /// Geodetic coordinates (lat, lon, height) of the spacecraft (reads
    /// GMST: call [`Self::update_environment`] first).
    pub fn geodetic(&self) -> frames::Geodetic {
        debug_assert!(self.snap.env_is_current(), "GMST read while stale");
        frames::ecef_to_geodetic(&frames::eci_to_ecef_pos(
            &self.snap.r_eci_m,
            self.snap.gmst_rad,
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The environment is computed on demand only: `advance_to` leaves it at
    /// its previous time, `update_environment` brings it to the current time
    /// (idempotently), and the result does not depend on how often it was
    /// updated before (two worlds, one updated at every step, one only at
    /// the end, agree bit for bit).
    #[test]
    fn environment_on_demand_is_idempotent_and_history_free() {
        let cfg = WorldConfig::table1();
        let mut a = World::new(&cfg).unwrap();
        let mut b = World::new(&cfg).unwrap();
        assert!(a.snapshot().env_is_current());
        let cmd = WheelCommand::default();
        for k in 1..=400i64 {
            a.advance_to(k * 250_000_000, &cmd);
            a.update_environment();
            b.advance_to(k * 250_000_000, &cmd);
            assert_eq!(
                b.snapshot().env_t_ns,
                0,
                "advance_to touched the environment"
            );
            assert!(!b.snapshot().env_is_current());
        }
        b.update_environment();
        let s1 = b.snapshot();
        b.update_environment();
        let s2 = b.snapshot();
        let sa = a.snapshot();
        for s in [&s1, &s2] {
            assert_eq!(s.env_t_ns, 100_000_000_000);
            assert_eq!(s.sun_dir_eci, sa.sun_dir_eci);
            assert_eq!(s.sun_dist_m.to_bits(), sa.sun_dist_m.to_bits());
            assert_eq!(
                s.sun_visible_fraction.to_bits(),
                sa.sun_visible_fraction.to_bits()
            );
            assert_eq!(s.gmst_rad.to_bits(), sa.gmst_rad.to_bits());
            assert_eq!(s.r_eci_m, sa.r_eci_m);
        }
        // The Sun moved and the Earth turned over the 100 s.
        let s0 = World::new(&cfg).unwrap().snapshot();
        assert!(s1.gmst_rad != s0.gmst_rad && s1.sun_dir_eci != s0.sun_dir_eci);
    }

    /// The orbit evaluated one step ahead (`OrbitAhead`) is the orbit a
    /// fresh track gives at the same time, to the bit, whether the next step
    /// uses it (fixed steps) or not (steps that change length at the 250 ms
    /// sensor events, steps longer than the attitude step limit, steps that
    /// cross an orbit node).
    #[test]
    fn orbit_ahead_gives_the_bits_of_direct_evaluation() {
        let cfg = WorldConfig::table1();
        let mut w = World::new(&cfg).unwrap();
        let mut track =
            OrbitTrack::new(Propagator::from_elements(&cfg.elements, cfg.force_model).unwrap());
        let cmd = WheelCommand::default();
        let (mut gyro, mut es, mut used) = (32_768_000i64, 250_000_000i64, 0usize);
        for k in 0..30_000 {
            // The runner's event pattern, with a long step every 1000 events.
            let t = if k % 1000 == 999 {
                w.t_ns() + 130_000_000
            } else {
                gyro.min(es)
            };
            used += usize::from(t == w.ahead.t_ns);
            w.advance_to(t, &cmd);
            let (r, v) = track.eval(t);
            let s = w.snapshot_ref();
            assert_eq!((s.r_eci_m, s.v_eci_m_s), (r, v), "event {k} at {t} ns");
            assert_eq!(w.inv_r.to_bits(), (1.0 / r.norm()).to_bits());
            while gyro <= t {
                gyro += 32_768_000;
            }
            while es <= t {
                es += 250_000_000;
            }
        }
        // Most events end a step as long as the previous one (19 506 of
        // 30 000 here: the 4 Hz events split two of every 7.6 gyro steps).
        assert!(used > 15_000, "look-ahead used at {used} of 30000 events");
    }

    /// The world with the AVX2 attitude step (`advance_to`'s AVX2 copy)
    /// against the scalar world, bit for bit, over 20 000 gyro steps of the
    /// Table 1 world with a tumbling start and wheel commands that change
    /// every step. Without AVX2 there is only the scalar world, and the test
    /// says so on the terminal.
    #[test]
    fn vector_and_scalar_worlds_agree_bit_for_bit() {
        if !crate::dynamics::avx2_or_report_skip("vector_and_scalar_worlds_agree_bit_for_bit") {
            return;
        }
        let mut cfg = WorldConfig::table1();
        cfg.initial_rate_body_wrt_orbit_rad_s = Vec3::new(0.02, -0.01, 0.005);
        let mut a = World::new(&cfg).unwrap();
        let mut b = World::new(&cfg).unwrap();
        a.set_vector_path(true);
        b.set_vector_path(false);
        assert!(a.dynamics().vector_path() && !b.dynamics().vector_path());
        for k in 1..=20_000i64 {
            let ph = k as f64 * 1e-3;
            let cmd = WheelCommand {
                torque_nm: [1e-3 * ph.sin(), -2e-3 * ph.cos(), 5e-4, 0.0],
            };
            a.advance_to(k * 32_768_000, &cmd);
            b.advance_to(k * 32_768_000, &cmd);
            let (sa, sb) = (a.snapshot_ref(), b.snapshot_ref());
            let qa = sa.q_body_from_eci.into_inner();
            let qb = sb.q_body_from_eci.into_inner();
            assert_eq!(qa.coords, qb.coords, "step {k}");
            assert_eq!(sa.omega_body_wrt_eci_rad_s, sb.omega_body_wrt_eci_rad_s);
            assert_eq!(sa.wheel_h_nms, sb.wheel_h_nms);
            assert_eq!(sa.r_eci_m, sb.r_eci_m);
            assert_eq!(a.take_rate_integral(), b.take_rate_integral());
        }
    }

    /// A runner that forgets `update_environment` fails the debug build.
    #[test]
    #[cfg(debug_assertions)]
    #[should_panic(expected = "stale")]
    fn stale_environment_read_panics_in_debug() {
        let mut w = World::new(&WorldConfig::table1()).unwrap();
        w.advance_to(32_768_000, &WheelCommand::default());
        let _ = w.snapshot().in_eclipse();
    }
}
