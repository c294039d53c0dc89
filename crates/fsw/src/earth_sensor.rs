//! # Conical-scan earth-sensor processing: chords → roll, pitch
//!
//! Converts the per-head Earth chord width Ω and mid-chord phase μ of a
//! conical-scan sensor ([`nadir_interfaces::EarthSensorChords`]) into roll and
//! pitch of the body w.r.t. the orbit frame, with altitude compensation from
//! the SPS orbit and the onboard "ground-predicted" correction of the modelled
//! systematic errors (paper §2.5, last paragraph; Alex & Shrivastava 1989), so
//! that the Kalman filter's 2ω0 states only have to estimate what remains.
//!
//! ## Inputs / outputs
//! * [`EarthSensorChords`]: per head `width_rad`, `mid_phase_rad` (relative
//!   to the head's reference pulse), `valid`.
//! * Optional [`EsNavContext`]: onboard ECI r (m), v (m/s) from the SPS orbit
//!   frame, and sin δ☉ from the onboard Sun ephemeris.
//! * [`ConicalProcessingParams`]: γ, head mountings, nominal horizon height,
//!   the correction tables.
//! * Output: `(roll_rad, pitch_rad)` — the zero-yaw rotation vector
//!   components of the body w.r.t. the orbit frame seen through the nadir.
//!
//! ## Equations
//! Per valid head (head frame: z = scan axis, phase from x towards y):
//! 1. Horizon angular radius (altitude compensation) `ρ = asin(R_h / r)`,
//!    `R_h = R_E + h_nom`, r = |r_SPS| (else `nominal_orbit_radius_m`).
//! 2. Nadir angle η of the scan axis from the chord-width relation
//!    `cos ρ = cos γ cos η + sin γ sin η cos(Ω/2)`: with `a = cos γ`,
//!    `b = sin γ cos(Ω/2)`, `a cos η + b sin η = √(a²+b²) cos(η − ψ)`,
//!    `ψ = atan2(b, a)`, so `η = ψ ± acos(cos ρ / √(a²+b²))`; the root nearest
//!    the nominal nadir angle of the mounting is kept (the nadir-angle
//!    ambiguity of PSS `CW2Roll`).
//! 3. Nadir in head axes `n_h = (sin η cos μ', sin η sin μ', cos η)`,
//!    `μ' = μ + φ_ref` (mid-chord phase ⇒ rotation about the scan axis), to
//!    body axes with the mounting.
//! 4. Two heads: the mean of the two nadir vectors. With opposite scan axes
//!    (default ±y) this is `roll = (η₁ − η₀)/2`, `pitch = (μ₁ − μ₀)/2`: the
//!    width *difference* gives roll, so common-mode ρ errors (altitude,
//!    uniform horizon height) cancel to first order. One head (or one valid):
//!    that head alone (roll then carries every ρ error).
//! 5. `(roll, pitch) = atan2(|n_xy|, n_z) (n_y, −n_x)/|n_xy|`.
//! 6. Onboard corrections (if enabled and the orbit is known): with the
//!    argument of latitude u (from r, v: angle from the ascending node
//!    `ẑ × ĥ`) and s = sin δ☉, subtract
//!    `e_a(u, s) = Σ_{k<N} [(c_k + c'_k s) cos ku + (d_k + d'_k s) sin ku]`
//!    per axis — the uplinked, ground-predicted systematic error at zero
//!    attitude (oblateness: k = 2 mainly; seasonal N–S horizon asymmetry:
//!    k = 1; constant: k = 0). The tables come from the ground's model of the
//!    sensor and the horizon (nadir: `nadir_truth::sensors::conical::ground_predict_corrections`
//!    run with this very function, corrections off).
//!
//! ## Implementation (cost)
//! The same equations with trig replaced by identities where one exists:
//! `cos ρ = √(1 − (R_h/r)²)`; `sin η`, `cos η` from `cos ψ = a/√(a²+b²)`,
//! `sin ψ = b/√(a²+b²)`, `cos d = x`, `sin d = √(1 − x²)` by the angle sums
//! (the nearest-root rule becomes `η = ψ + d` iff η_nom ≥ ψ); the scan axis'
//! body z from the mounting quaternion; `cos u`, `sin u` straight from r in
//! the node frame and `cos ku`, `sin ku` by the angle-sum recurrence, both
//! tables in one pass. Trig left per call: sincos γ and per head
//! sin(Ω/4) (`cos(Ω/2) = 1 − 2 sin²(Ω/4)`, no argument reduction); sincos μ'
//! and the final atan2 by their series when the argument is small (|μ'|,
//! |n_xy|/n_z < 0.05: the usual case near nadir pointing), else libm (was ~53
//! calls; ≈ 0.94 k instructions per call with corrections, callgrind on the
//! conical scenario; 1.1 k with the libm calls, 4.5 k with ~53 trig calls).
//! Matches the trig forms to ~1e-16 rad.
//!
//! ## Assumptions / limitations
//! Spherical horizon in steps 1–5 (the oblate/seasonal part is what the
//! corrections remove); the nadir is the geocentric direction (orbit frame
//! z = −r̂); no yaw coupling (nadir sensors cannot see yaw). Sun/Moon
//! rejection is FDIR's per-head isolation ([`chords_to_solutions`] gives it
//! each head alone, with its own table; `crate::fdir::Fdir::es_heads`).
//!
//! ## References
//! docs/model.md#conical-earth-sensor; Wertz (ed.) 1978 §7.1; Alex & Shrivastava, IEEE TAES
//! 25(3):373–379, 1989; paper §2.2, §2.5.
//!
//! ## Verified by
//! `tests/val_es_processing.rs` (zero attitude on a spherical Earth → 0 with
//! chords from a brute-force ray–sphere search, attitude recovery, invalid
//! parameters); `nadir-truth/tests/val_conical.rs` (Table 1 orbit: the
//! systematic harmonics with the corrections off and on).

// `!(x > y)` comparisons are deliberate: they also reject NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use crate::FswConfigError;
use libm::{acos, atan2, cos, sin, sincos, sqrt};
use nadir_geometry::consts::{RAD_PER_DEG, R_EARTH_M};
use nadir_geometry::{Quat, Vec3};
use nadir_interfaces::EarthSensorChords;

/// Number of harmonics k = 0 … N−1 in the correction tables.
pub const ES_CORRECTION_HARMONICS: usize = 7;

/// Uplinked correction table for one axis (see the module docs, step 6).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HarmonicCorrection {
    /// c_k, rad.
    pub cos: [f64; ES_CORRECTION_HARMONICS],
    /// d_k, rad (d_0 unused).
    pub sin: [f64; ES_CORRECTION_HARMONICS],
    /// c'_k, rad per unit sin δ☉.
    pub cos_per_sin_dec: [f64; ES_CORRECTION_HARMONICS],
    /// d'_k, rad per unit sin δ☉.
    pub sin_per_sin_dec: [f64; ES_CORRECTION_HARMONICS],
}

impl HarmonicCorrection {
    /// No correction.
    pub const ZERO: Self = Self {
        cos: [0.0; ES_CORRECTION_HARMONICS],
        sin: [0.0; ES_CORRECTION_HARMONICS],
        cos_per_sin_dec: [0.0; ES_CORRECTION_HARMONICS],
        sin_per_sin_dec: [0.0; ES_CORRECTION_HARMONICS],
    };

    /// The correction `e(u, s)`, rad.
    #[inline]
    pub fn eval(&self, u_rad: f64, sin_sun_dec: f64) -> f64 {
        let mut e = 0.0;
        for k in 0..ES_CORRECTION_HARMONICS {
            let ku = k as f64 * u_rad;
            let (sk, ck) = (sin(ku), cos(ku));
            e += (self.cos[k] + self.cos_per_sin_dec[k] * sin_sun_dec) * ck
                + (self.sin[k] + self.sin_per_sin_dec[k] * sin_sun_dec) * sk;
        }
        e
    }

    /// The correction `e(u, s)` from `cos u`, `sin u` (unit), rad: the same
    /// series with `cos ku`, `sin ku` by the angle-sum recurrence (no trig;
    /// agrees with [`Self::eval`] to a few ulp of the coefficients).
    #[inline]
    pub fn eval_cos_sin(&self, cos_u: f64, sin_u: f64, sin_sun_dec: f64) -> f64 {
        let mut e = self.cos[0] + self.cos_per_sin_dec[0] * sin_sun_dec;
        let (mut ck, mut sk) = (cos_u, sin_u);
        for k in 1..ES_CORRECTION_HARMONICS {
            e += (self.cos[k] + self.cos_per_sin_dec[k] * sin_sun_dec) * ck
                + (self.sin[k] + self.sin_per_sin_dec[k] * sin_sun_dec) * sk;
            let c1 = ck * cos_u - sk * sin_u;
            sk = sk * cos_u + ck * sin_u;
            ck = c1;
        }
        e
    }

    /// The same table with harmonic `k` removed (e.g. k = 2, to leave the
    /// 2ω0 term to the Kalman filter as in the paper).
    pub fn without_harmonic(mut self, k: usize) -> Self {
        if k < ES_CORRECTION_HARMONICS {
            self.cos[k] = 0.0;
            self.sin[k] = 0.0;
            self.cos_per_sin_dec[k] = 0.0;
            self.sin_per_sin_dec[k] = 0.0;
        }
        self
    }
}

/// One head as the flight software knows it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EsHeadParams {
    /// Mounting: head z = scan axis, phase 0 on head x, phase increasing towards head y.
    pub q_head_from_body: Quat,
    /// Head phase of the reference pulse, rad.
    pub reference_phase_rad: f64,
}

/// Conical earth-sensor processing parameters (SI).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConicalProcessingParams {
    /// Cone half-angle γ, rad.
    pub cone_half_angle_rad: f64,
    /// Heads fitted (1 or 2).
    pub n_heads: u8,
    /// Head mountings.
    pub heads: [EsHeadParams; 2],
    /// Nominal CO₂ horizon height above R_E, m (R_h = R_E + h).
    pub nominal_horizon_height_m: f64,
    /// Orbit radius used when no orbit is available, m.
    pub nominal_orbit_radius_m: f64,
    /// Apply the ground-predicted corrections (needs the orbit).
    pub apply_corrections: bool,
    /// Correction tables [roll, pitch].
    pub corrections: [HarmonicCorrection; 2],
    /// Per-head correction tables `[head][roll, pitch]`: the ground's prediction of the
    /// systematic error of each head processed alone (applied when the flight software flies
    /// on one head, [`EsSolutions::head`]; zero when the ground uplinked none).
    pub head_corrections: [[HarmonicCorrection; 2]; 2],
}

/// What the processing takes from the rest of the flight software.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EsNavContext {
    /// Onboard ECI position (from SPS), m.
    pub r_eci_m: Vec3,
    /// Onboard ECI velocity (from SPS), m/s.
    pub v_eci_m_s: Vec3,
    /// sin of the solar declination (onboard Sun ephemeris, ECI z component of the Sun direction).
    pub sin_sun_dec: f64,
}

/// `q_head_from_body` whose head z is `axis_body` and head x is `x_body`
/// (orthogonalised).
pub fn q_head_from_body_axes(axis_body: &Vec3, x_body: &Vec3) -> Quat {
    let z = axis_body.normalize();
    let x = (x_body - z * z.dot(x_body)).normalize();
    let y = z.cross(&x);
    let c = nadir_geometry::Mat3::from_rows(&[x.transpose(), y.transpose(), z.transpose()]);
    Quat::from_rotation_matrix(&nadir_geometry::nalgebra::Rotation3::from_matrix_unchecked(
        c,
    ))
}

impl ConicalProcessingParams {
    /// Matches `ConicalEarthSensorConfig::default_two_head` of the truth
    /// sensor: γ = 45°, scan axes ±body y, head x = body z, pulses at phase 0;
    /// h_nom = 40 km; r_nom = 7204 km (Table 1 a); corrections off (tables 0).
    pub fn default_two_head() -> Self {
        let head = |axis: Vec3| EsHeadParams {
            q_head_from_body: q_head_from_body_axes(&axis, &Vec3::z()),
            reference_phase_rad: 0.0,
        };
        Self {
            cone_half_angle_rad: 45.0 * RAD_PER_DEG,
            n_heads: 2,
            heads: [head(Vec3::y()), head(-Vec3::y())],
            nominal_horizon_height_m: 40_000.0,
            nominal_orbit_radius_m: 7_204_086.2,
            apply_corrections: false,
            corrections: [HarmonicCorrection::ZERO; 2],
            head_corrections: [[HarmonicCorrection::ZERO; 2]; 2],
        }
    }

    /// Check every parameter.
    pub fn validate(&self) -> Result<(), FswConfigError> {
        let chk = FswConfigError::require;
        let g = self.cone_half_angle_rad;
        chk(
            (5.0 * RAD_PER_DEG..=85.0 * RAD_PER_DEG).contains(&g),
            "es_processing.cone_half_angle_rad",
            g,
            "0.087 to 1.48 rad (5 to 85 deg)",
        )?;
        chk(
            self.n_heads == 1 || self.n_heads == 2,
            "es_processing.n_heads",
            self.n_heads as f64,
            "1 or 2",
        )?;
        for h in self.heads.iter().take(self.n_heads as usize) {
            let qn = h.q_head_from_body.into_inner().norm();
            chk(
                qn.is_finite() && (qn - 1.0).abs() < 1e-9,
                "es_processing.heads.q_head_from_body",
                qn,
                "a unit quaternion",
            )?;
            let r = h.reference_phase_rad;
            chk(
                r.is_finite() && r.abs() <= 2.0 * core::f64::consts::PI,
                "es_processing.heads.reference_phase_rad",
                r,
                "|·| ≤ 2π",
            )?;
        }
        let hh = self.nominal_horizon_height_m;
        chk(
            hh.is_finite() && (0.0..=100_000.0).contains(&hh),
            "es_processing.nominal_horizon_height_m",
            hh,
            "0 to 100000 m",
        )?;
        let r = self.nominal_orbit_radius_m;
        chk(
            r.is_finite() && r > R_EARTH_M + hh + 1_000.0 && r < 5.0e7,
            "es_processing.nominal_orbit_radius_m",
            r,
            "above the horizon (R_E + h + 1 km) and < 5e7 m",
        )?;
        for c in self
            .corrections
            .iter()
            .chain(self.head_corrections.iter().flatten())
        {
            for v in c
                .cos
                .iter()
                .chain(c.sin.iter())
                .chain(c.cos_per_sin_dec.iter())
                .chain(c.sin_per_sin_dec.iter())
            {
                chk(
                    v.is_finite() && v.abs() <= 0.2,
                    "es_processing.corrections",
                    *v,
                    "finite, |·| ≤ 0.2 rad",
                )?;
            }
        }
        Ok(())
    }
}

impl Default for ConicalProcessingParams {
    fn default() -> Self {
        Self::default_two_head()
    }
}

/// Nadir angle η of a scan axis from the chord width (step 2 of the module
/// docs), the root nearest `eta_nominal_rad`; `None` if no root exists.
#[inline]
pub fn nadir_angle_from_width(
    width_rad: f64,
    rho_rad: f64,
    gamma_rad: f64,
    eta_nominal_rad: f64,
) -> Option<f64> {
    let a = cos(gamma_rad);
    let b = sin(gamma_rad) * cos(0.5 * width_rad);
    let rr = sqrt(a * a + b * b);
    let x = cos(rho_rad) / rr;
    if !(x.abs() <= 1.0) {
        return None;
    }
    let psi = atan2(b, a);
    let d = acos(x);
    let (e1, e2) = (psi + d, psi - d);
    Some(
        if (e1 - eta_nominal_rad).abs() <= (e2 - eta_nominal_rad).abs() {
            e1
        } else {
            e2
        },
    )
}

/// `(sin η, cos η)` of [`nadir_angle_from_width`] without trig: with
/// `cos ψ = a/√(a²+b²)`, `sin ψ = b/√(a²+b²)`, `cos d = x`, `sin d = √(1 − x²)`,
/// `η = ψ ± d` by the angle-sum identities. The root nearest the nominal
/// nadir angle η_nom = acos(`axis_z`) is `ψ + d` iff η_nom ≥ ψ (ψ is the
/// midpoint of the two roots), i.e. iff `sin ψ ≤ 0` or `axis_z ≤ cos ψ`
/// (ψ ∈ (−π/2, π/2) as cos γ > 0, η_nom ∈ [0, π]).
#[inline]
fn nadir_angle_cos_sin(
    width_rad: f64,
    cos_rho: f64,
    sin_gamma: f64,
    cos_gamma: f64,
    axis_z: f64,
) -> Option<(f64, f64)> {
    let a = cos_gamma;
    // cos(Ω/2) = 1 − 2 sin²(Ω/4): Ω/4 < π/4 for chords below 180°, where
    // `sin` needs no argument reduction (≈ 1 ulp from `cos(Ω/2)`).
    let sq = sin(0.25 * width_rad);
    let b = sin_gamma * (1.0 - 2.0 * sq * sq);
    let rr = sqrt(a * a + b * b);
    let x = cos_rho / rr;
    if !(x.abs() <= 1.0) {
        return None;
    }
    let (cp, sp) = (a / rr, b / rr);
    let sd = sqrt((1.0 - x) * (1.0 + x));
    let plus = sp <= 0.0 || axis_z <= cp;
    let sd = if plus { sd } else { -sd };
    Some((sp * x + cp * sd, cp * x - sp * sd))
}

/// `(sin x, cos x)`: Taylor series for |x| < 0.05 (truncation < 1e-17;
/// the mid-chord phases are of the order of the pitch), else `sincos`.
#[inline(always)]
fn sin_cos_small(x: f64) -> (f64, f64) {
    if x.abs() < 0.05 {
        nadir_geometry::sin_cos_taylor(x)
    } else {
        sincos(x)
    }
}

/// `atan2(y, x)` for y ≥ 0: the series `atan(y/x) = t − t³/3 + … − t¹¹/11`
/// for x > 0 and t = y/x < 0.05 (truncation t¹³/13 < 1e-18, relative 2e-17),
/// else `atan2`.
#[inline(always)]
fn atan2_small(y: f64, x: f64) -> f64 {
    if x > 0.0 && y < 0.05 * x {
        let t = y / x;
        t * nadir_geometry::series::atan_over_x::<6>(t * t)
    } else {
        atan2(y, x)
    }
}

/// Argument of latitude u (rad, (−π, π]) from ECI r, v; `None` if degenerate.
#[inline]
pub fn argument_of_latitude_rad(r: &Vec3, v: &Vec3) -> Option<f64> {
    let (x, y) = argument_of_latitude_xy(r, v)?;
    Some(atan2(y, x))
}

/// `(cos u, sin u)` of the argument of latitude (unit; `(1, 0)` when r has
/// no in-plane component); `None` if degenerate.
#[inline]
pub fn argument_of_latitude_cos_sin(r: &Vec3, v: &Vec3) -> Option<(f64, f64)> {
    let (x, y) = argument_of_latitude_xy(r, v)?;
    let n = sqrt(x * x + y * y);
    if !(n > 0.0) {
        return Some((1.0, 0.0));
    }
    Some((x / n, y / n))
}

/// A positive multiple of `(cos u, sin u)`: r along the ascending node
/// `N = ẑ × H` and along `H × N` (H = r × v), scaled by |H| |N| |r|, so no
/// normalisation of H or N is needed (`(|H| r·N, r·(H × N))`; node = x̂ when
/// |N| ≤ 1e-12 |H|, an equatorial orbit).
#[inline]
fn argument_of_latitude_xy(r: &Vec3, v: &Vec3) -> Option<(f64, f64)> {
    let h = r.cross(v);
    let h2 = h.norm_squared();
    if !(h2 > 0.0) {
        return None;
    }
    let hn = sqrt(h2);
    let n2 = h.x * h.x + h.y * h.y; // |ẑ × H|²
    if n2 > 1e-24 * h2 {
        // N = (−H_y, H_x, 0), H × N = (−H_z H_x, −H_z H_y, H_x² + H_y²).
        let rn = h.x * r.y - h.y * r.x;
        let rhn = n2 * r.z - h.z * (h.x * r.x + h.y * r.y);
        Some((hn * rn, rhn))
    } else {
        // node = x̂: H × x̂ = (0, H_z, −H_y).
        Some((hn * r.x, h.z * r.y - h.y * r.z))
    }
}

/// Ground-predicted correction [roll, pitch] at the orbit position `nav`, rad.
#[inline]
pub fn systematic_correction_rad(
    nav: &EsNavContext,
    p: &ConicalProcessingParams,
) -> Option<(f64, f64)> {
    correction_pair(nav, &p.corrections)
}

/// The correction of the table pair `[roll, pitch]` at the orbit position `nav`, rad.
#[inline]
fn correction_pair(nav: &EsNavContext, tables: &[HarmonicCorrection; 2]) -> Option<(f64, f64)> {
    let (cu, su) = argument_of_latitude_cos_sin(&nav.r_eci_m, &nav.v_eci_m_s)?;
    // Both tables in one pass of the cos ku, sin ku recurrence
    // (= `eval_cos_sin` per table).
    let s = nav.sin_sun_dec;
    let [t0, t1] = tables;
    let mut e0 = t0.cos[0] + t0.cos_per_sin_dec[0] * s;
    let mut e1 = t1.cos[0] + t1.cos_per_sin_dec[0] * s;
    let (mut ck, mut sk) = (cu, su);
    for k in 1..ES_CORRECTION_HARMONICS {
        e0 += (t0.cos[k] + t0.cos_per_sin_dec[k] * s) * ck
            + (t0.sin[k] + t0.sin_per_sin_dec[k] * s) * sk;
        e1 += (t1.cos[k] + t1.cos_per_sin_dec[k] * s) * ck
            + (t1.sin[k] + t1.sin_per_sin_dec[k] * s) * sk;
        let c1 = ck * cu - sk * su;
        sk = sk * cu + ck * su;
        ck = c1;
    }
    Some((e0, e1))
}

/// The conical sensor's sample processed three ways: both heads as one measurement (what
/// [`chords_to_roll_pitch`] returns) and each head alone with its own correction table
/// (`head_corrections`), for FDIR's per-head consistency test and for flying on one head.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EsSolutions {
    /// Every valid fitted head (two-head tables): [`chords_to_roll_pitch`].
    pub combined: Option<(f64, f64)>,
    /// Each head alone (its own table), `None` when it is invalid or has no root.
    pub head: [Option<(f64, f64)>; 2],
}

/// (roll, pitch) of the unit-normalisable nadir `sum` (body axes), before corrections.
#[inline(always)]
fn nadir_to_roll_pitch(sum: &Vec3) -> Option<(f64, f64)> {
    let nn = sum.norm();
    if !(nn > 0.0) {
        return None;
    }
    let n = sum / nn;
    let nxy = sqrt(n.x * n.x + n.y * n.y);
    Some(if nxy > 0.0 {
        let ang = atan2_small(nxy, n.z);
        (ang * n.y / nxy, -ang * n.x / nxy)
    } else {
        (0.0, 0.0)
    })
}

/// Each fitted head's nadir vector in body axes (steps 1–3), `None` for an invalid head.
#[inline(always)]
fn head_nadirs(
    chords: &EarthSensorChords,
    nav: Option<&EsNavContext>,
    p: &ConicalProcessingParams,
) -> Option<[Option<Vec3>; 2]> {
    let r = match nav {
        Some(n) => n.r_eci_m.norm(),
        None => p.nominal_orbit_radius_m,
    };
    let rh = R_EARTH_M + p.nominal_horizon_height_m;
    if !(r > rh) {
        return None;
    }
    // sin ρ = R_h / r, cos ρ = √(1 − sin²ρ) (no asin/cos).
    let sin_rho = rh / r;
    let cos_rho = sqrt((1.0 - sin_rho) * (1.0 + sin_rho));
    let n_used = (p.n_heads.min(chords.n_heads) as usize).min(2);
    let (sg, cg) = sincos(p.cone_half_angle_rad);
    let mut out = [None; 2];
    for (k, (h, c)) in p
        .heads
        .iter()
        .zip(chords.heads.iter())
        .enumerate()
        .take(n_used)
    {
        if !c.valid || !c.width_rad.is_finite() || !c.mid_phase_rad.is_finite() {
            continue;
        }
        let q_body_from_head = h.q_head_from_body.inverse();
        // Body z of the scan axis = C_body_from_head[2][2] = 1 − 2(q_i² + q_j²).
        let qv = h.q_head_from_body.quaternion();
        let axis_z = 1.0 - 2.0 * (qv.i * qv.i + qv.j * qv.j);
        let Some((se, ce)) = nadir_angle_cos_sin(c.width_rad, cos_rho, sg, cg, axis_z) else {
            continue;
        };
        let (sm, cm) = sin_cos_small(c.mid_phase_rad + h.reference_phase_rad);
        let n_h = Vec3::new(se * cm, se * sm, ce);
        out[k] = Some(q_body_from_head * n_h);
    }
    Some(out)
}

/// [`EsSolutions`] of a sample (module docs; each head alone is step 4's one-head case with
/// that head's table `head_corrections[k]` in step 6). No allocation, no panic.
pub fn chords_to_solutions(
    chords: &EarthSensorChords,
    nav: Option<&EsNavContext>,
    p: &ConicalProcessingParams,
) -> EsSolutions {
    let Some(n) = head_nadirs(chords, nav, p) else {
        return EsSolutions::default();
    };
    let corr = if p.apply_corrections { nav } else { None };
    let mut out = EsSolutions {
        combined: combine(&n, corr, p),
        head: [None; 2],
    };
    for k in 0..2 {
        let Some(nk) = n[k] else { continue };
        out.head[k] = nadir_to_roll_pitch(&nk).map(|(mut roll, mut pitch)| {
            if let Some((cr, cp)) =
                corr.and_then(|nav| correction_pair(nav, &p.head_corrections[k]))
            {
                roll -= cr;
                pitch -= cp;
            }
            (roll, pitch)
        });
    }
    out
}

/// Step 4–6 over the valid heads: the mean nadir, its angles, the two-head corrections.
#[inline(always)]
fn combine(
    n: &[Option<Vec3>; 2],
    corr: Option<&EsNavContext>,
    p: &ConicalProcessingParams,
) -> Option<(f64, f64)> {
    let mut sum = Vec3::zeros();
    let mut k = 0;
    for v in n.iter().flatten() {
        sum += v;
        k += 1;
    }
    if k == 0 {
        return None;
    }
    let (mut roll, mut pitch) = nadir_to_roll_pitch(&sum)?;
    if let Some(nav) = corr {
        if let Some((cr, cp)) = systematic_correction_rad(nav, p) {
            roll -= cr;
            pitch -= cp;
        }
    }
    Some((roll, pitch))
}

/// Chords → (roll, pitch), rad (module docs). `None` when no fitted head is
/// valid or no nadir-angle root exists. Corrections are applied only when
/// `p.apply_corrections` and `nav` is given. No allocation, no panic.
pub fn chords_to_roll_pitch(
    chords: &EarthSensorChords,
    nav: Option<&EsNavContext>,
    p: &ConicalProcessingParams,
) -> Option<(f64, f64)> {
    let n = head_nadirs(chords, nav, p)?;
    combine(&n, if p.apply_corrections { nav } else { None }, p)
}
