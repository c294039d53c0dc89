//! # Orbit frame from SPS (paper §2.6)
//!
//! Onboard orbit reference frame (CCSDS LVLH, docs/model.md#conventions) and its angular
//! velocity w.r.t. ECI, from SPS (GNSS) fixes, with extrapolation between
//! fixes and the SPS-denied fallback.
//!
//! **Inputs:** [`SpsFix`] (ECEF position m, velocity m/s w.r.t. the rotating
//! Earth, time tag ns since the scenario epoch), the cycle time `t_ns`, the
//! filter's pitch orbit-rate variation estimate ω0E (rad/s).
//! **Output:** [`OrbitFrameState`]: `q_orbit_from_eci`, the orbit-frame rate
//! w.r.t. ECI in orbit axes (rad/s), r, v in ECI, the SPS-derived ω0E, source
//! and fix age.
//!
//! ## Equations
//!
//! ECEF → ECI with the onboard GMST θ ([`crate::sidereal::gmst82_at_rad`] at
//! the fix time tag, UT1 = UTC, no polar motion, precession/nutation
//! neglected — docs/model.md#conventions):
//!
//! ```text
//! r_eci = R3(−θ) r_ecef,   v_eci = R3(−θ) (v_ecef + ω_E × r_ecef),   ω_E = 7.292115e-5 rad/s
//! ```
//!
//! Orbit frame ([`nadir_geometry::q_orbit_from_eci`]): z = −r̂, y = −ĥ,
//! x = y × z. Its rate w.r.t. ECI in orbit components, from ḣ = r × a:
//!
//! ```text
//! ω = (0, −h/r², −r a_h / h),   a_h = a·ĥ
//! ```
//!
//! `a` is the onboard point-mass + J2 acceleration (only J2 contributes to
//! a_h; closed form `a_h = −(3μJ2R²/r⁴) sin i cos i sin u`):
//!
//! ```text
//! a = −μ r/r³ − (3/2) J2 μ R²/r⁵ [ x(1 − 5z²/r²), y(1 − 5z²/r²), z(3 − 5z²/r²) ]
//! ```
//!
//! ## Extrapolation between fixes (choice)
//!
//! The fix state (r, v in ECI at the fix time) is propagated to the cycle
//! time with the same μ + J2 model and a classical RK4, in
//! `ceil(|Δt| / MAX_RK4_STEP_S)` equal steps (one step for Δt ≤ 20 s), always
//! **from the fix** (no state carried between cycles, so the result does not
//! depend on how often `evaluate` is called). The frame and the rate are then
//! computed from the propagated r, v, so eccentricity (pitch-rate) and J2
//! (yaw-rate) variations are carried through the extrapolation. Measured
//! (vs the Kepler solution / a 1 ms-step integration): frame error 4e-16 rad
//! over 1 s, 1e-12 rad (7e-6 m) over 10 s (the default timeout, one step),
//! 7e-10 rad (7 mm) over 600 s (the largest timeout) — far below SPS noise.
//! Unmodelled forces (J3+, drag: ≲ 1e-5 m/s²) add ≲ ½·1e-5·Δt² m, i.e.
//! < 1e-10 rad at 10 s. Between 1 Hz fixes (age ≤ 1.5 s) `evaluate` takes the per-fix
//! Taylor/rotation fast path instead: ≈ 9 ns per call (test `cost_per_cycle`, loaded machine).
//!
//! Smoothing and gating: a new fix whose previous fix has not expired
//! (`age ≤ sps_timeout_s`) is compared with the state propagated from that
//! fix; if |Δr| > `fix_gate_m` or |Δv| > `fix_gate_m_s` it is rejected
//! ([`FixStatus::Gated`]), else blended, `x ← x_prop + k (x_fix − x_prop)`
//! for r and v (a constant-gain fading-memory filter; memory ≈ 1/k fixes).
//! k = 1 uses the raw fix. Default k = 0.2: with 10 m / 0.1 m/s SPS noise
//! the frame error falls from 1.4e-5 rad RMS (raw; the cross-track velocity
//! noise tilts ĥ about r̂ by σ_v/v) to 5.0e-6 rad RMS (test
//! `sps_noise_sensitivity_and_blending`). After an expiry the next fix is
//! taken raw and ungated, so a persistent jump recovers after one timeout.
//!
//! ## SPS denied / no fix
//!
//! * Fix age ≤ `sps_timeout_s`: source = Sps (extrapolation above).
//! * Older: source = Denied. The frame at `t_fix + sps_timeout_s` (the last
//!   SPS-derived frame) is rotated about the orbit −y axis at ω0 + ω0E
//!   (ω0E from the filter, integrated piecewise-constant between calls), no
//!   yaw term: `q(t₂) = rotvec(0, (ω0+ω0E)(t₂−t₁), 0) ⊗ q(t₁)`; r, v are
//!   rotated with the frame (circular approximation); ω = (0, −(ω0+ω0E), 0).
//! * Before any fix: source = None, identity quaternion, ω = (0, −(ω0+ω0E), 0).
//!
//! Invalid fixes (flag false, non-finite, |r| or |v| out of range, degenerate
//! r × v, time tag not newer than the current fix, outside the innovation
//! gate) are ignored and counted;
//! [`OrbitFrame::ingest_fix`] says why.
//!
//! ## Limitations
//! * Mean-of-date sidereal angle, ECI pole = Earth pole (no precession,
//!   nutation, polar motion), UT1 = UTC.
//! * The SPS time tag is taken as exact onboard time.
//!
//! **Verified by** `tests/val_fsw_frontend.rs`: `val_closed_form_lvlh_*`,
//! `val_closed_form_orbit_rate_circular`, `val_closed_form_j2_yaw_term_table1`,
//! `val_closed_form_ecef_eci_*`, `val_kepler_extrapolation_error_*`,
//! `val_fine_rk4_extrapolation_error_j2`, `val_finite_difference_orbit_rate_j2`
//! (independent check of the sign and size of ω_z), `extrapolation_continuous_across_fixes`,
//! `sps_noise_sensitivity_and_blending`, `sps_denied_fallback_rotates_at_nominal_rate`,
//! `sps_denied_one_orbit`, `invalid_fixes_ignored`, `extreme_time_tags_do_not_panic`,
//! `orbit_params_validation`.

use crate::sidereal::gmst82_at_rad;
use crate::{FswConfigError, OrbitSource};
use core::f64::consts::PI;
use nadir_geometry::consts::{J2_EARTH, MU_EARTH_M3_S2, NS_PER_S, OMEGA_EARTH_RAD_S, R_EARTH_M};
use nadir_geometry::{q_orbit_from_eci, quat_from_rotvec, Mat3, Quat, Vec3};
use nadir_interfaces::SpsFix;

/// Largest RK4 step used in the extrapolation, s.
pub const MAX_RK4_STEP_S: f64 = 20.0;
/// Largest accepted `sps_timeout_s`, s (bounds the extrapolation cost to
/// 30 RK4 steps).
pub const MAX_SPS_TIMEOUT_S: f64 = 600.0;

/// Orbit-frame parameters (SI).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrbitFrameParams {
    /// Maximum age of an SPS fix before the orbit frame falls back to SPS-denied, s.
    pub sps_timeout_s: f64,
    /// Nominal orbit rate ω0, rad/s (Table 1: 2π/6080.929).
    pub omega0_rad_s: f64,
    /// Include the J2 yaw-rate term ω_z = −r a_h/h (else ω_z = 0).
    pub j2_yaw_term: bool,
    /// UTC Julian date of the onboard time origin, (whole, fraction).
    pub epoch_jd_utc: (f64, f64),
    /// Blend gain for new fixes, (0, 1]; 1 = use raw fixes.
    pub fix_blend_gain: f64,
    /// Innovation gate on position: a fix farther than this from the state
    /// propagated from the previous (non-expired) fix is rejected, m.
    pub fix_gate_m: f64,
    /// Innovation gate on velocity (ECI), m/s.
    pub fix_gate_m_s: f64,
    /// Smallest accepted |r| of a fix, m.
    pub r_min_m: f64,
    /// Largest accepted |r| of a fix, m.
    pub r_max_m: f64,
    /// Largest accepted |v_ecef| of a fix, m/s.
    pub v_max_m_s: f64,
}

impl Default for OrbitFrameParams {
    /// Table 1: ω0 = 2π/6080.929 s, epoch 2002-01-01 03:50:00 UTC, 10 s SPS
    /// timeout, J2 yaw term on, blend gain 0.2 (see the module docs), gates
    /// 1 km / 10 m/s.
    fn default() -> Self {
        Self {
            sps_timeout_s: 10.0,
            omega0_rad_s: 2.0 * PI / 6080.929,
            j2_yaw_term: true,
            epoch_jd_utc: (2_452_275.5, 230.0 / 1440.0),
            fix_blend_gain: 0.2,
            fix_gate_m: 1_000.0,
            fix_gate_m_s: 10.0,
            r_min_m: 6.2e6,
            r_max_m: 5.0e7,
            v_max_m_s: 2.0e4,
        }
    }
}

impl OrbitFrameParams {
    /// Check every field; the error names the field, its value and the range.
    pub fn validate(&self) -> Result<(), FswConfigError> {
        let p = self;
        FswConfigError::check(
            "orbit.sps_timeout_s",
            p.sps_timeout_s,
            p.sps_timeout_s > 0.0 && p.sps_timeout_s <= MAX_SPS_TIMEOUT_S,
            "(0, 600] s",
        )?;
        FswConfigError::check(
            "orbit.omega0_rad_s",
            p.omega0_rad_s,
            p.omega0_rad_s > 1.0e-5 && p.omega0_rad_s < 1.5e-3,
            "(1e-5, 1.5e-3) rad/s",
        )?;
        FswConfigError::check(
            "orbit.epoch_jd_utc.0",
            p.epoch_jd_utc.0,
            p.epoch_jd_utc.0 > 2.0e6 && p.epoch_jd_utc.0 < 3.0e6,
            "(2e6, 3e6) days",
        )?;
        FswConfigError::check(
            "orbit.epoch_jd_utc.1",
            p.epoch_jd_utc.1,
            libm::fabs(p.epoch_jd_utc.1) <= 1.0e6,
            "|frac| <= 1e6 days",
        )?;
        FswConfigError::check(
            "orbit.fix_blend_gain",
            p.fix_blend_gain,
            p.fix_blend_gain > 0.0 && p.fix_blend_gain <= 1.0,
            "(0, 1]",
        )?;
        FswConfigError::check(
            "orbit.fix_gate_m",
            p.fix_gate_m,
            p.fix_gate_m > 0.0,
            "> 0 m",
        )?;
        FswConfigError::check(
            "orbit.fix_gate_m_s",
            p.fix_gate_m_s,
            p.fix_gate_m_s > 0.0,
            "> 0 m/s",
        )?;
        FswConfigError::check("orbit.r_min_m", p.r_min_m, p.r_min_m > 0.0, "> 0 m")?;
        FswConfigError::check(
            "orbit.r_max_m",
            p.r_max_m,
            p.r_max_m > p.r_min_m,
            "> r_min_m",
        )?;
        FswConfigError::check("orbit.v_max_m_s", p.v_max_m_s, p.v_max_m_s > 0.0, "> 0 m/s")?;
        Ok(())
    }
}

/// What the orbit frame provides each cycle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrbitFrameState {
    /// Orbit (LVLH) frame from ECI.
    pub q_orbit_from_eci: Quat,
    /// Orbit-frame angular velocity w.r.t. ECI, orbit components, rad/s.
    pub omega_orbit_wrt_eci_in_orbit_rad_s: Vec3,
    /// Where the frame comes from.
    pub source: OrbitSource,
    /// Position, ECI, m (zero before any fix).
    pub r_eci_m: Vec3,
    /// Velocity, ECI, m/s (zero before any fix).
    pub v_eci_m_s: Vec3,
    /// SPS-derived pitch orbit-rate variation h/r² − ω0 at `t_ns` (propagated
    /// from the latest fix), rad/s. Meaningful only when `source == Sps`; in
    /// Denied it holds the last SPS value, before any fix 0.
    pub sps_omega0e_rad_s: f64,
    /// `t_ns − t_fix`, s (infinite before any fix).
    pub fix_age_s: f64,
    /// The latest fix offered to [`OrbitFrame::ingest_fix`] was rejected.
    pub last_fix_rejected: bool,
    /// Fixes accepted since start.
    pub n_fixes_accepted: u32,
    /// Fixes rejected since start.
    pub n_fixes_rejected: u32,
}

/// Why [`OrbitFrame::ingest_fix`] accepted or rejected a fix.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FixStatus {
    /// Used.
    Accepted,
    /// Receiver flag `valid == false`.
    FlaggedInvalid,
    /// NaN or infinite component.
    NonFinite,
    /// |r| or |v| outside the configured range, or r × v degenerate.
    OutOfRange,
    /// Time tag not newer than the current fix.
    Stale,
    /// Too far from the state propagated from the previous fix
    /// (`fix_gate_m` / `fix_gate_m_s`).
    Gated,
}

/// Orbit state at a time: ECI position and velocity.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Rv {
    t_ns: i64,
    r: Vec3,
    v: Vec3,
}

/// Everything the per-cycle fast path needs, computed once per accepted fix.
#[derive(Clone, Copy, Debug, PartialEq)]
struct FixCache {
    q0: Quat,
    /// `(0, −ω) ⊗ q0` and `|ω|²`: the frame at age t is
    /// `quat_from_rotvec(−ω t) ⊗ q0 = cos(θ/2) q0 + (sin(θ/2)/θ) t q1` with θ = |ω| t.
    q1: nalgebra::Quaternion<f64>,
    w0_sq: f64,
    w0: Vec3,
    /// a0/2 and j0/6 (point-mass + J2 acceleration and point-mass jerk at the fix), the
    /// Taylor coefficients of the fast path.
    a0_2: Vec3,
    j0_6: Vec3,
}

/// Ages up to this use the per-fix Taylor/rotation fast path (see [`OrbitFrame::evaluate`]);
/// longer ages use the RK4 extrapolation.
pub const FAST_PATH_MAX_AGE_S: f64 = 1.5;
const FAST_PATH_MAX_AGE_NS: i64 = 1_500_000_000;
const _: () = assert!(FAST_PATH_MAX_AGE_NS as f64 == FAST_PATH_MAX_AGE_S * 1e9);

/// The fast path's age `t` (s) and frame at `t_ns`, or `None` beyond it (age outside
/// 0..=[`FAST_PATH_MAX_AGE_S`]). Over 1.5 s: frame error ≈ |ω̇| t²/2 < 6e-9 rad (ω̇ from
/// eccentricity, 2eω0² ≈ 5e-9 rad/s²). `t` has the bits of `ns_to_s(dt_ns)` (0 ≤ dt < 2 s).
#[inline(always)]
fn fast_path_frame(fix: &Rv, c: &FixCache, t_ns: i64) -> Option<(f64, Quat)> {
    let t = fast_path_age(fix, t_ns)?;
    let q = match fast_path_frame_series(c, t) {
        Some(q) => q,
        None => quat_from_rotvec(&(-c.w0 * t)) * c.q0,
    };
    Some((t, q))
}

/// The fast path's age `t` (s) of the fix at `t_ns`, `None` outside 0..=[`FAST_PATH_MAX_AGE_S`].
#[inline(always)]
fn fast_path_age(fix: &Rv, t_ns: i64) -> Option<f64> {
    // `checked_sub`: an overflowing difference (saturated before, then out of range) is
    // outside the fast path either way; two instructions instead of the saturation's nine.
    let dt_ns = t_ns.checked_sub(fix.t_ns)?;
    if !(0..=FAST_PATH_MAX_AGE_NS).contains(&dt_ns) {
        return None;
    }
    // Third-order Taylor for r, v (in the caller) and the frame rotated at the fix's orbit
    // rate; over 1.5 s the r error ≈ |r⁗| t⁴/24 < 2e-6 m.
    Some(if dt_ns >= NS_PER_S {
        1.0 + (dt_ns - NS_PER_S) as f64 * 1e-9
    } else {
        dt_ns as f64 * 1e-9
    })
}

/// The fast path's frame at age `t` by the half-angle series
/// ([`nadir_geometry::small_angle::half_angle_series`], rotation ≤ 0.1 rad), `None` beyond.
#[inline(always)]
fn fast_path_frame_series(c: &FixCache, t: f64) -> Option<Quat> {
    let th2 = c.w0_sq * (t * t);
    let (ch, sh) = nadir_geometry::small_angle::half_angle_series(th2)?;
    Some(Quat::new_unchecked(
        c.q0.into_inner() * ch + c.q1 * (sh * t),
    ))
}

/// Reference for the SPS-denied propagation.
#[derive(Clone, Copy, Debug, PartialEq)]
struct DeniedRef {
    /// Time of the fix this reference came from (to detect a new fix).
    from_fix_t_ns: i64,
    t_ns: i64,
    q_orbit_from_eci: Quat,
    r: Vec3,
    v: Vec3,
    sps_omega0e_rad_s: f64,
}

/// The onboard orbit frame (no allocation; `Copy`).
#[derive(Clone, Copy, Debug)]
pub struct OrbitFrame {
    params: OrbitFrameParams,
    fix: Option<Rv>,
    denied: Option<DeniedRef>,
    last_fix_rejected: bool,
    n_accepted: u32,
    n_rejected: u32,
    cache: Option<FixCache>,
}

/// `R3(−θ)`: ECEF → ECI coordinates for GMST θ.
#[inline]
pub fn eci_from_ecef_matrix(gmst_rad: f64) -> Mat3 {
    let (s, c) = (libm::sin(gmst_rad), libm::cos(gmst_rad));
    Mat3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// ECEF → ECI (docs/model.md#conventions): returns `(r_eci_m, v_eci_m_s)`.
#[inline]
pub fn ecef_to_eci(gmst_rad: f64, r_ecef_m: &Vec3, v_ecef_m_s: &Vec3) -> (Vec3, Vec3) {
    let c = eci_from_ecef_matrix(gmst_rad);
    let w = Vec3::new(0.0, 0.0, OMEGA_EARTH_RAD_S);
    (c * r_ecef_m, c * (v_ecef_m_s + w.cross(r_ecef_m)))
}

/// ECI → ECEF, the inverse of [`ecef_to_eci`]: returns `(r_ecef_m, v_ecef_m_s)`.
#[inline]
pub fn eci_to_ecef(gmst_rad: f64, r_eci_m: &Vec3, v_eci_m_s: &Vec3) -> (Vec3, Vec3) {
    let ct = eci_from_ecef_matrix(gmst_rad).transpose();
    let r = ct * r_eci_m;
    let w = Vec3::new(0.0, 0.0, OMEGA_EARTH_RAD_S);
    (r, ct * v_eci_m_s - w.cross(&r))
}

/// Onboard gravity model: point mass + J2, ECI, m/s² (pole = ECI z).
#[inline]
pub fn accel_j2_eci(r_eci_m: &Vec3) -> Vec3 {
    let r2 = r_eci_m.norm_squared();
    let r = crate::sqrt(r2);
    let r3 = r2 * r;
    let z2_r2 = r_eci_m.z * r_eci_m.z / r2;
    let k = -1.5 * J2_EARTH * MU_EARTH_M3_S2 * R_EARTH_M * R_EARTH_M / (r3 * r2);
    let f = 1.0 - 5.0 * z2_r2;
    -MU_EARTH_M3_S2 / r3 * r_eci_m
        + k * Vec3::new(r_eci_m.x * f, r_eci_m.y * f, r_eci_m.z * (f + 2.0))
}

/// Orbit-frame angular velocity w.r.t. ECI in orbit components,
/// `(0, −h/r², −r a_h/h)` with `a_h = a·ĥ` from [`accel_j2_eci`]
/// (`yaw_term = false` sets ω_z = 0). Returns `None` for degenerate r, v.
pub fn orbit_rate_in_orbit(r_eci_m: &Vec3, v_eci_m_s: &Vec3, yaw_term: bool) -> Option<Vec3> {
    let h_vec = r_eci_m.cross(v_eci_m_s);
    let h = h_vec.norm();
    let r2 = r_eci_m.norm_squared();
    if !(h > 0.0 && r2 > 0.0 && h.is_finite() && r2.is_finite()) {
        return None;
    }
    let wz = if yaw_term {
        let a_h = accel_j2_eci(r_eci_m).dot(&h_vec) / h;
        -crate::sqrt(r2) * a_h / h
    } else {
        0.0
    };
    Some(Vec3::new(0.0, -h / r2, wz))
}

/// Point-mass acceleration −μ r/r³, ECI, m/s².
#[inline]
pub fn accel_two_body_eci(r_eci_m: &Vec3) -> Vec3 {
    let r2 = r_eci_m.norm_squared();
    -MU_EARTH_M3_S2 / (r2 * crate::sqrt(r2)) * r_eci_m
}

/// One RK4 step of ṙ = v, v̇ = a(r).
#[inline]
fn rk4_step(r: &Vec3, v: &Vec3, dt: f64, accel: fn(&Vec3) -> Vec3) -> (Vec3, Vec3) {
    let k1r = *v;
    let k1v = accel(r);
    let r2 = r + 0.5 * dt * k1r;
    let k2r = v + 0.5 * dt * k1v;
    let k2v = accel(&r2);
    let r3 = r + 0.5 * dt * k2r;
    let k3r = v + 0.5 * dt * k2v;
    let k3v = accel(&r3);
    let r4 = r + dt * k3r;
    let k4r = v + dt * k3v;
    let k4v = accel(&r4);
    (
        r + dt / 6.0 * (k1r + 2.0 * k2r + 2.0 * k3r + k4r),
        v + dt / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v),
    )
}

/// RK4 propagation of (r, v) by `dt_s` under `accel` in `n_steps` equal
/// steps (exposed for tests and tools; `n_steps` is clamped to ≥ 1).
pub fn propagate_rv_steps(
    r_eci_m: &Vec3,
    v_eci_m_s: &Vec3,
    dt_s: f64,
    n_steps: u32,
    accel: fn(&Vec3) -> Vec3,
) -> (Vec3, Vec3) {
    if !(dt_s.is_finite()) || dt_s == 0.0 {
        return (*r_eci_m, *v_eci_m_s);
    }
    let n = n_steps.max(1);
    let h = dt_s / f64::from(n);
    let (mut r, mut v) = (*r_eci_m, *v_eci_m_s);
    for _ in 0..n {
        let (rn, vn) = rk4_step(&r, &v, h, accel);
        r = rn;
        v = vn;
    }
    (r, v)
}

#[inline]
fn n_steps_for(dt_s: f64) -> u32 {
    if !dt_s.is_finite() {
        return 1;
    }
    libm::ceil(libm::fabs(dt_s) / MAX_RK4_STEP_S).clamp(1.0, 64.0) as u32
}

/// Propagate (r, v) by `dt_s` with the onboard μ + J2 model (RK4 in
/// `ceil(|dt|/MAX_RK4_STEP_S)` equal steps, at most 64): the extrapolation
/// used by [`OrbitFrame::evaluate`].
pub fn propagate_rv(r_eci_m: &Vec3, v_eci_m_s: &Vec3, dt_s: f64) -> (Vec3, Vec3) {
    propagate_rv_steps(r_eci_m, v_eci_m_s, dt_s, n_steps_for(dt_s), accel_j2_eci)
}

/// As [`propagate_rv`] with the point-mass model only (for tests against
/// the Kepler solution).
pub fn propagate_rv_two_body(r_eci_m: &Vec3, v_eci_m_s: &Vec3, dt_s: f64) -> (Vec3, Vec3) {
    propagate_rv_steps(
        r_eci_m,
        v_eci_m_s,
        dt_s,
        n_steps_for(dt_s),
        accel_two_body_eci,
    )
}

#[inline]
fn ns_to_s(dt_ns: i64) -> f64 {
    let whole = dt_ns / NS_PER_S;
    let rem = dt_ns % NS_PER_S;
    whole as f64 + rem as f64 * 1e-9
}

impl OrbitFrame {
    /// New orbit frame with no fix; validates the parameters.
    pub fn new(params: OrbitFrameParams) -> Result<Self, FswConfigError> {
        params.validate()?;
        Ok(Self {
            params,
            fix: None,
            denied: None,
            last_fix_rejected: false,
            n_accepted: 0,
            n_rejected: 0,
            cache: None,
        })
    }

    /// The parameters in use.
    pub fn params(&self) -> &OrbitFrameParams {
        &self.params
    }

    /// ECI state of the current fix (time tag ns, r m, v m/s), if any.
    pub fn fix_state_eci(&self) -> Option<(i64, Vec3, Vec3)> {
        self.fix.map(|f| (f.t_ns, f.r, f.v))
    }

    /// Offer a fix. Valid fixes replace the current one (blended when
    /// `fix_blend_gain < 1`); invalid ones are ignored and counted.
    pub fn ingest_fix(&mut self, fix: &SpsFix) -> FixStatus {
        let status = self.ingest_inner(fix);
        if status == FixStatus::Accepted {
            self.n_accepted = self.n_accepted.saturating_add(1);
            self.last_fix_rejected = false;
        } else {
            self.n_rejected = self.n_rejected.saturating_add(1);
            self.last_fix_rejected = true;
        }
        status
    }

    fn ingest_inner(&mut self, fix: &SpsFix) -> FixStatus {
        if !fix.valid {
            return FixStatus::FlaggedInvalid;
        }
        let r_e = Vec3::from(fix.r_ecef_m);
        let v_e = Vec3::from(fix.v_ecef_m_s);
        if !(r_e.iter().all(|x| x.is_finite()) && v_e.iter().all(|x| x.is_finite())) {
            return FixStatus::NonFinite;
        }
        let (rn, vn) = (r_e.norm(), v_e.norm());
        let p = &self.params;
        if !(rn >= p.r_min_m && rn <= p.r_max_m && vn <= p.v_max_m_s) {
            return FixStatus::OutOfRange;
        }
        if let Some(prev) = &self.fix {
            if fix.t_ns <= prev.t_ns {
                return FixStatus::Stale;
            }
        }
        let theta = gmst82_at_rad(p.epoch_jd_utc, fix.t_ns);
        let (mut r, mut v) = ecef_to_eci(theta, &r_e, &v_e);
        // The conditions under which `q_orbit_from_eci` is defined (the frame itself is built
        // once, below, from the blended state).
        let (rn_i, hn_i) = (r.norm(), r.cross(&v).norm());
        if !(rn_i > 0.0 && hn_i > 0.0 && rn_i.is_finite() && hn_i.is_finite() && theta.is_finite())
        {
            return FixStatus::OutOfRange;
        }
        let k = p.fix_blend_gain;
        if let Some(prev) = &self.fix {
            let age = ns_to_s(fix.t_ns.saturating_sub(prev.t_ns));
            if age <= p.sps_timeout_s {
                let (rp, vp) = propagate_rv(&prev.r, &prev.v, age);
                if (r - rp).norm() > p.fix_gate_m || (v - vp).norm() > p.fix_gate_m_s {
                    return FixStatus::Gated;
                }
                r = rp + k * (r - rp);
                v = vp + k * (v - vp);
            }
        }
        self.fix = Some(Rv {
            t_ns: fix.t_ns,
            r,
            v,
        });
        self.cache = match (
            q_orbit_from_eci(&r, &v),
            orbit_rate_in_orbit(&r, &v, self.params.j2_yaw_term),
        ) {
            (Some(q0), Some(w0)) => {
                // Point-mass jerk j = −μ/r³ (v − 3 (r̂·v) r̂); the J2 part of the jerk is
                // ~1e-3 of it and contributes < 1e-6 m over the fast-path interval.
                let rn = r.norm();
                let rh = r / rn;
                let mu_r3 = nadir_geometry::consts::MU_EARTH_M3_S2 / (rn * rn * rn);
                let j0 = -(v - rh * (3.0 * rh.dot(&v))) * mu_r3;
                Some(FixCache {
                    q0,
                    q1: nalgebra::Quaternion::from_parts(0.0, -w0) * q0.into_inner(),
                    w0_sq: w0.norm_squared(),
                    w0,
                    a0_2: accel_j2_eci(&r) * 0.5,
                    j0_6: j0 / 6.0,
                })
            }
            _ => None,
        };
        FixStatus::Accepted
    }

    /// Orbit frame at `t_ns` (see the module docs). `omega0e_est_rad_s` is
    /// the filter's ω0E, used only when SPS is denied or absent (a
    /// non-finite value is taken as 0).
    ///
    /// The per-cycle case (a fix at most [`FAST_PATH_MAX_AGE_S`] old) builds its result
    /// directly; the general case is inlined too (its calls, RK4 and the frame construction,
    /// stay out of line): returned from an out-of-line function, the state went through memory
    /// on every cycle (−10 instructions per flight-software cycle inlined, callgrind, default
    /// run).
    #[inline(always)]
    pub fn evaluate(&mut self, t_ns: i64, omega0e_est_rad_s: f64) -> OrbitFrameState {
        self.evaluate_with(t_ns, omega0e_est_rad_s, true)
    }

    /// [`OrbitFrame::evaluate`]; with `want_rv == false` the fast path does not extrapolate r
    /// and v and returns them as zeros (the flight software needs them only on cycles with a
    /// Sun-sensor or conical earth-sensor sample; the frame and its rate do not depend on them).
    #[inline(always)]
    pub fn evaluate_with(
        &mut self,
        t_ns: i64,
        omega0e_est_rad_s: f64,
        want_rv: bool,
    ) -> OrbitFrameState {
        if let (Some(fix), Some(c)) = (&self.fix, &self.cache) {
            if let Some((t, q)) = fast_path_frame(fix, c, t_ns) {
                // Horner: r = r0 + t (v0 + t (a0/2 + t j0/6)), v = v0 + t (a0 + t j0/2).
                let (r, v) = if want_rv {
                    (
                        fix.r + (fix.v + (c.a0_2 + c.j0_6 * t) * t) * t,
                        fix.v + (c.a0_2 * 2.0 + c.j0_6 * (3.0 * t)) * t,
                    )
                } else {
                    (Vec3::zeros(), Vec3::zeros())
                };
                return OrbitFrameState {
                    q_orbit_from_eci: q,
                    omega_orbit_wrt_eci_in_orbit_rad_s: c.w0,
                    source: OrbitSource::Sps,
                    r_eci_m: r,
                    v_eci_m_s: v,
                    sps_omega0e_rad_s: -c.w0.y - self.params.omega0_rad_s,
                    fix_age_s: t,
                    last_fix_rejected: self.last_fix_rejected,
                    n_fixes_accepted: self.n_accepted,
                    n_fixes_rejected: self.n_rejected,
                };
            }
        }
        self.evaluate_general(t_ns, omega0e_est_rad_s)
    }

    /// The fast path's frame and rate only, `(q_orbit_from_eci, ω_orbit_wrt_eci_in_orbit)`, when
    /// it applies at `t_ns` (a fix at most [`FAST_PATH_MAX_AGE_S`] old with its cache; the
    /// source is then [`OrbitSource::Sps`]); the same values as [`OrbitFrame::evaluate_with`]
    /// (same code). For the flight software's quiet cycle, which needs nothing else.
    #[inline(always)]
    /// `None` also where the frame's rotation since the fix is beyond its series (> 0.1 rad,
    /// never within [`FAST_PATH_MAX_AGE_S`] for an orbit period above 95 s): no call.
    pub fn fast_frame(&self, t_ns: i64) -> Option<(Quat, Vec3)> {
        let (fix, c) = (self.fix.as_ref()?, self.cache.as_ref()?);
        let t = fast_path_age(fix, t_ns)?;
        let q = fast_path_frame_series(c, t)?;
        Some((q, c.w0))
    }

    /// [`OrbitFrame::evaluate`] for every case (no fix, extrapolation beyond the fast path,
    /// SPS denied). Inline (see [`OrbitFrame::evaluate`]).
    #[inline(always)]
    fn evaluate_general(&mut self, t_ns: i64, omega0e_est_rad_s: f64) -> OrbitFrameState {
        let p = self.params;
        let w0e = if omega0e_est_rad_s.is_finite() {
            omega0e_est_rad_s
        } else {
            0.0
        };
        let nominal = Vec3::new(0.0, -(p.omega0_rad_s + w0e), 0.0);
        let base = OrbitFrameState {
            q_orbit_from_eci: Quat::identity(),
            omega_orbit_wrt_eci_in_orbit_rad_s: nominal,
            source: OrbitSource::None,
            r_eci_m: Vec3::zeros(),
            v_eci_m_s: Vec3::zeros(),
            sps_omega0e_rad_s: 0.0,
            fix_age_s: f64::INFINITY,
            last_fix_rejected: self.last_fix_rejected,
            n_fixes_accepted: self.n_accepted,
            n_fixes_rejected: self.n_rejected,
        };
        let Some(fix) = self.fix else {
            return base;
        };
        // (The fast path, 0 ≤ age ≤ FAST_PATH_MAX_AGE_S with a fix cache, is in `evaluate`.)
        let age = ns_to_s(t_ns.saturating_sub(fix.t_ns));
        if libm::fabs(age) <= p.sps_timeout_s {
            let (r, v) = propagate_rv(&fix.r, &fix.v, age);
            if let (Some(q), Some(w)) = (
                q_orbit_from_eci(&r, &v),
                orbit_rate_in_orbit(&r, &v, p.j2_yaw_term),
            ) {
                return OrbitFrameState {
                    q_orbit_from_eci: q,
                    omega_orbit_wrt_eci_in_orbit_rad_s: w,
                    source: OrbitSource::Sps,
                    r_eci_m: r,
                    v_eci_m_s: v,
                    sps_omega0e_rad_s: -w.y - p.omega0_rad_s,
                    fix_age_s: age,
                    ..base
                };
            }
        }
        // SPS denied: (re)build the reference at the end of the fix validity.
        let need_ref = match &self.denied {
            Some(d) => d.from_fix_t_ns != fix.t_ns,
            None => true,
        };
        if need_ref {
            let t_ref_s = if age >= 0.0 {
                p.sps_timeout_s
            } else {
                -p.sps_timeout_s
            };
            let (r, v) = propagate_rv(&fix.r, &fix.v, t_ref_s);
            let (q, w) = match (q_orbit_from_eci(&r, &v), orbit_rate_in_orbit(&r, &v, false)) {
                (Some(q), Some(w)) => (q, w),
                _ => {
                    return OrbitFrameState {
                        fix_age_s: age,
                        ..base
                    }
                }
            };
            let dt_ns = (t_ref_s * 1e9) as i64;
            self.denied = Some(DeniedRef {
                from_fix_t_ns: fix.t_ns,
                t_ns: fix.t_ns.saturating_add(dt_ns),
                q_orbit_from_eci: q,
                r,
                v,
                sps_omega0e_rad_s: -w.y - p.omega0_rad_s,
            });
        }
        let Some(d) = self.denied.as_mut() else {
            return OrbitFrameState {
                fix_age_s: age,
                ..base
            };
        };
        let dt = ns_to_s(t_ns.saturating_sub(d.t_ns));
        // Orbit frame rotates at ω = (0, −(ω0+ω0E), ω_z) w.r.t. ECI, with the J2 yaw rate
        // ω_z = −r a_h/h evaluated on the propagated (circular) r, v when `j2_yaw_term` is on:
        // integrated, it carries the orbit-plane motion (nodal regression and its periodic
        // part) through the outage. As a coordinate map the new-from-old rotation is rotvec(−ω dt).
        let wz = if p.j2_yaw_term {
            orbit_rate_in_orbit(&d.r, &d.v, true).map_or(0.0, |w| w.z)
        } else {
            0.0
        };
        let w_prop = Vec3::new(0.0, nominal.y, wz);
        let q_new_from_old = quat_from_rotvec(&(-w_prop * dt));
        // Renormalised: this product accumulates over the whole outage.
        let q = Quat::new_normalize((q_new_from_old * d.q_orbit_from_eci).into_inner());
        // r, v rotate with the frame: x_eci(t) = C_eo(t) C_oe(ref) x_eci(ref).
        let c = q.inverse() * d.q_orbit_from_eci;
        d.r = c * d.r;
        d.v = c * d.v;
        d.q_orbit_from_eci = q;
        d.t_ns = t_ns;
        OrbitFrameState {
            q_orbit_from_eci: q,
            omega_orbit_wrt_eci_in_orbit_rad_s: w_prop,
            source: OrbitSource::Denied,
            r_eci_m: d.r,
            v_eci_m_s: d.v,
            sps_omega0e_rad_s: d.sps_omega0e_rad_s,
            fix_age_s: age,
            ..base
        }
    }
}
