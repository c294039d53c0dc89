//! # Conical-scan IR earth sensor — the physical model
//!
//! Each scan head sweeps its boresight on a cone of half-angle γ about its
//! scan axis, once per revolution (4 Hz: one chord pair per revolution per
//! head, docs/model.md#table-1). The detector fires where the boresight ray crosses the
//! effective CO₂ horizon ([`super::horizon`]): an oblate, seasonally shifted
//! ellipsoid. The head reports the Earth chord **width** (out − in phase) and
//! the **mid-chord phase** w.r.t. its reference pulse
//! ([`nadir_interfaces::EarthSensorChords`]); the flight software turns them
//! into roll and pitch (`nadir_fsw::earth_sensor`). The 2ω0 and 1ω0
//! systematic errors of the paper are **not injected**: they emerge from the
//! horizon geometry along the orbit.
//!
//! ## Inputs / outputs
//! * Input: [`crate::TruthSnapshot`]: `r_eci_m`, `q_body_from_eci`,
//!   `sun_dir_eci` (its z component is sin δ☉, the season of the horizon
//!   model; environment current: debug-asserted), `v_eci_m_s` (for the
//!   truth-logged error), `t_ns`.
//! * Output: [`EarthSensorOutput::Chords`] with per-head width and mid-phase
//!   (rad) and validity, time-tagged `t_ns` (the crossings are solved on the
//!   snapshot geometry, see Limitations).
//! * Truth logging: [`ConicalEarthSensor::geometric_error_rad`] (evaluated on
//!   demand from the stored crossings and snapshot, so only at the output
//!   interval): the roll/pitch error that the *standard* processing (spherical horizon of radius
//!   R_E + h0, ρ from the true |r|, two-head averaging; no onboard
//!   corrections) makes on the noise-free, bias-free crossings of the last
//!   sample: the error "the geometry alone produces".
//!
//! ## Equations
//! Head frame `h` (`q_head_from_body`): z_h = scan axis, phase φ measured from
//! x_h towards y_h (the scan direction), boresight
//! `b(φ) = sin γ (cos φ x_h + sin φ y_h) + cos γ z_h`.
//! Horizon crossing = the ray `P + t b`, t > 0, tangent to the ellipsoid
//! `(x² + y²)/A² + (z − z0)²/B² = 1`. With S = diag(1/A, 1/A, 1/B) the
//! ellipsoid becomes the unit sphere and tangency is preserved, so with
//! `P' = S(P − c)`, `d'(φ) = S b(φ)`:
//!
//! ```text
//!   F(φ) = −P̂'·d'(φ) / |d'(φ)| − cos ρ',   sin ρ' = 1/|P'|
//!   F > 0: the ray hits the horizon surface;  F = 0: crossing.
//! ```
//! `−P̂'·d'(φ) = α0 + α1 cos φ + α2 sin φ`. On a sphere |d'| is constant and
//! `φ_in,out = φ_c ∓ acos κ`, `φ_c = atan2(α2, α1)`,
//! `κ = (cos ρ' |d'| − α0)/√(α1² + α2²)` exactly (this is the spherical
//! relation `cos ρ = cos γ cos η + sin γ sin η cos(Ω/2)` written in vectors).
//! On the oblate surface the same formula with |d'| at φ_c is the initial
//! guess (error ~1e-3 rad on the SeaWiFS horizon), refined by Halley steps on
//! the equivalent `G(φ) = N² − cos²ρ' |d'|²` (N > 0 at the root). Scaled by A,
//! `|d'|² = 1 + ε b_z(φ)²` (ε = A²/B² − 1, b_z the boresight's polar
//! component), so N, b_z and their derivatives are scalar first-order
//! trigonometric polynomials; (cos φ, sin φ) are rotated by each step (series
//! for small steps), so the only trig per head is the atan2 and acos of the
//! start. Steps stop after one < 2e-7 rad (error left ~K·step³, far below the
//! rounding of φ by cubic convergence; 2 steps per crossing from the cold
//! start, ≤ 6). Agrees with the former
//! Newton-with-trig solver to ≤ 1e-13 rad over random geometries (rounding).
//! In the sensor, a head whose previous sample (exactly one period earlier)
//! had a chord starts instead from those crossings and their cos/sin,
//! extrapolated by their change over the sample before (they move ~1e-4 rad
//! per revolution; the extrapolated start is within ~2e-8 rad, so one Halley
//! step): no trig at all; the result is accepted only
//! if both iterations converge from a first step < 0.02 rad onto the right
//! nappe (N > 0) with the right crossing sense (G' > 0 in, < 0 out), else the
//! cold start is used; a cold solve re-anchors at least every 64 samples.
//! Same roots as the cold start (≤ 1e-14 rad along an orbit, tested: 7.1e-15).
//! |κ| ≥ 1 (cone entirely off or entirely on the Earth) or a degenerate
//! geometry gives `valid = false` for that head.
//!
//! Cost (criterion `benches/conical.rs`; callgrind instruction counts on the
//! conical scenario): `sample` ≈ 1.6 k instructions per sample for two heads
//! (was 7.0 k, 0.90 µs; 2.0 k before the extrapolated one-step warm start); the horizon ellipsoid and its unit-space map are cached per
//! season (recomputed only when sin δ☉ changes); sin γ, cos γ cached; the
//! truth-logged geometric error is evaluated only when asked for.
//!
//! Optional horizon "weather" (the stochastic part of the horizon height,
//! which GSFC flight experience puts on a par with the climatological one,
//! docs/model.md#horizon): each crossing `j` sees the ellipsoid raised by
//! `Δh_j` (A + Δh, B + Δh), a first-order Gauss–Markov process
//! `Δh_{k+1} = e^{−T/τ} Δh_k + √(1 − e^{−2T/τ}) σ_w N` (stationary start),
//! streams `earth_sensor/head<i>/{in,out}/weather`; off by default (σ_w = 0).
//! It is part of the geometry, so it is in the truth-logged geometric error.
//!
//! Measured phases (per head): `φ_m = φ + b_in/out + σ N`, N ~ N(0,1) from
//! the streams `earth_sensor/head<i>/in` and `.../out` (drawn every sample,
//! valid or not); then relative to the reference pulse, `φ_m − φ_ref`, and
//! quantised to `phase_quantum_rad` (counter resolution; 0 = off).
//! `width = out − in`, `mid = (in + out)/2`.
//!
//! ## Defaults ([`ConicalEarthSensorConfig::default_two_head`]) and why
//! * Two heads, scan axes along body +y and −y (pitch axis), γ = 45°. The
//!   cone then meets the Earth disc (ρ ≈ 61.9–62.4° on this orbit) in a
//!   ~100° chord (2 acos(cos ρ / sin γ)) on either side of the ground track; roll tilts the two scan
//!   axes towards/away from nadir in opposite senses (width difference ⇒
//!   roll, common-mode ρ errors such as altitude and a latitude-uniform
//!   horizon height cancel), pitch rotates nadir about the scan axes (mid-chord
//!   phase ⇒ pitch). Head x axis = body +z (nadir): zero attitude gives
//!   mid-phase 0 on both heads; head 0 scans from nadir towards +x (velocity),
//!   head 1 towards −x. Reference pulse at head phase 0.
//! * Crossing noise σ = 0.08° per crossing: the processed pitch noise is
//!   σ/2 = 0.04° (Table 1's 0.12° 3σ), roll σ/(2 |∂(Ω/2)/∂η|) ≈ 0.38 σ = 0.031°
//!   (measured: 0.0309° roll, 0.0402° pitch).
//! * Phase quantum 0.01° (a 144 kHz counter at 4 rev/s); crossing biases 0.
//! * Horizon: [`HorizonConfig::default_co2`] (SeaWiFS model, h0 = 40 km);
//!   weather off (σ_w = 0, τ = 600 s when switched on).
//! * [`ConicalEarthSensorConfig::default_one_head`]: head 0 only; its roll
//!   then carries the common-mode (latitude) horizon term at 2ω0, which
//!   reproduces the paper's roll/pitch 2ω0 pattern (see the test report).
//!
//! ## Emergent systematic errors (measured by `val_table1_orbit_systematic_harmonics`)
//! Table 1 orbit (J2), January (δ☉ = −23°), zero attitude, SPS altitude
//! compensation, onboard corrections off; amplitudes of the fitted harmonics:
//!
//! | design, horizon | roll 1ω0 | roll 2ω0 | pitch 1ω0 | pitch 2ω0 |
//! |---|---|---|---|---|
//! | 2 heads, SeaWiFS (default) | 0.081° | 0.0002° | 0.035° | 0.267° |
//! | 1 head, SeaWiFS | 0.172° | 0.294° | 0.068° | 0.267° |
//! | 2 heads, WGS-84 + 40 km | 0.045° | 0.0002° | 0.0003° | 0.148° |
//! | 1 head, WGS-84 + 40 km | 0.049° | 0.164° | 0.018° | 0.148° |
//!
//! Pitch 2ω0: fore/aft horizon asymmetry from the oblateness, linear in the
//! effective flattening (ratio 1.805 vs flattening ratio 1.806). Roll 2ω0:
//! the latitude-dependent (common-mode) horizon radius, cancelled by two
//! heads. Roll 1ω0 on two heads: the N–S tilt of the oblate horizon cone
//! projected cross-track by the 8.7° orbit tilt (∝ f sin λ cos i). Pitch
//! 1ω0: SeaWiFS's seasonal centre shift. Without SPS altitude, one head's
//! roll gains 0.293° at 1ω0 from the eccentricity (two heads: 0.0001°).
//! Paper (Table 1): 0.2° roll, 0.3° pitch at 2ω0.
//!
//! ## Limitations
//! Crossings are solved on the snapshot geometry (no scan-time smear: the
//! ~0.07 s between in and out crossings moves nadir by ≈ 0.004° at orbit rate;
//! not modelled); Sun/Moon interference only through [`super::intrusion`]
//! (off by default); no detector FOV/radiance-profile
//! convolution (the triggering surface stands for it); no temperature drift of
//! the crossing biases.
//!
//! ## References
//! docs/model.md#conical-earth-sensor; Wertz (ed.) 1978 §4.2 and §7.1; SeaWiFS
//! `libswfnav/earth.f` (koscHeo/seadas_kosc); Alex & Shrivastava, IEEE TAES
//! 25(3) 1989 (systematic errors and their onboard correction).
//!
//! ## Verified by
//! `tests/val_conical.rs`: `val_closed_form_spherical_chord_width`,
//! `val_brute_force_tangency_oblate` (also checks that the rays at the solved
//! phases graze the surface), `val_table1_orbit_systematic_harmonics` (end to
//! end through the flight processing, corrections off/on, weather),
//! `val_processed_noise_matches_linearised_prediction`,
//! `val_truth_reference_processing_matches_flight_processing`,
//! `val_no_crossing_is_invalid`, `invalid_conical_parameters_name_the_field`,
//! `val_solver_matches_reference_newton_wide_geometry` (the former solver as
//! reference, 38 k chords, large attitudes, exaggerated horizon),
//! `val_warm_started_crossings_equal_cold_solves_along_an_orbit`,
//! `bench_conical_sample_cost` (prints the per-sample cost with `--nocapture`).

// `!(x > y)` comparisons are deliberate: they also reject NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::earth_sensor::EarthSensorModel;
use super::gyro::{ensure, SensorConfigError};
use super::horizon::{HorizonConfig, HorizonEllipsoid, UnitSpaceMap};
use super::intrusion::{
    head_intrusion, spurious_crossings, BodySeen, HeadIntrusion, Intruders, IntrusionResponse,
};
use crate::rng::{RngStreams, Stream};
use crate::{Mat3, Quat, TruthSnapshot, Vec3};
use nadir_geometry::consts::{DEG_PER_RAD, RAD_PER_DEG};
use nadir_interfaces::{EarthSensorChords, EarthSensorOutput, ScanChord};

/// Crossing-noise stream names: `[head][in, out]`.
pub const CONICAL_STREAMS: [[&str; 2]; 2] = [
    ["earth_sensor/head0/in", "earth_sensor/head0/out"],
    ["earth_sensor/head1/in", "earth_sensor/head1/out"],
];

/// Horizon-weather stream names: `[head][in, out]`.
pub const CONICAL_WEATHER_STREAMS: [[&str; 2]; 2] = [
    [
        "earth_sensor/head0/in/weather",
        "earth_sensor/head0/out/weather",
    ],
    [
        "earth_sensor/head1/in/weather",
        "earth_sensor/head1/out/weather",
    ],
];

/// Number of harmonics (k = 0 … N−1 of the argument of latitude) of the
/// ground-predicted correction tables (must equal
/// `nadir_fsw::earth_sensor::ES_CORRECTION_HARMONICS`).
pub const GROUND_FIT_HARMONICS: usize = 7;

/// One scan head.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScanHeadConfig {
    /// Mounting: head z = scan axis, phase 0 on head x, scanning towards head y
    /// (key `earth_sensor.heads[i].q_head_from_body`).
    pub q_head_from_body: Quat,
    /// Head phase of the reference pulse, rad (key `earth_sensor.heads[i].reference_phase_deg`).
    pub reference_phase_rad: f64,
    /// Triggering bias added to the [in, out] crossing phases, rad
    /// (key `earth_sensor.heads[i].crossing_bias_deg`).
    pub crossing_bias_rad: [f64; 2],
}

/// Conical-scan earth-sensor configuration (SI).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConicalEarthSensorConfig {
    /// Revolution (= output) period, ns (key `earth_sensor.scan_rate_hz`; 4 Hz ⇒ 250 ms).
    pub period_ns: i64,
    /// Cone half-angle γ, rad (key `earth_sensor.cone_half_angle_deg`).
    pub cone_half_angle_rad: f64,
    /// Number of heads fitted, 1 or 2 (key `earth_sensor.n_heads`).
    pub n_heads: u8,
    /// Heads (entry 1 unused when `n_heads` = 1).
    pub heads: [ScanHeadConfig; 2],
    /// Crossing timing noise, phase 1σ per crossing, rad (key `earth_sensor.crossing_noise_deg`).
    pub crossing_noise_rad: f64,
    /// Phase quantum of the crossing counter, rad; 0 = none (key `earth_sensor.phase_quantum_deg`).
    pub phase_quantum_rad: f64,
    /// Effective CO₂ horizon (keys `earth_sensor.horizon.*`).
    pub horizon: HorizonConfig,
    /// "Weather": stationary 1σ of a first-order Gauss–Markov horizon-height
    /// perturbation, independent per crossing, m; 0 = off
    /// (key `earth_sensor.horizon.weather_sigma_km`).
    pub horizon_weather_sigma_m: f64,
    /// Correlation time of the weather term, s (key `earth_sensor.horizon.weather_tau_s`).
    pub horizon_weather_tau_s: f64,
}

/// `q_head_from_body` with head z = `axis_body`, head x = `x_body` (both unit, orthogonal).
pub fn q_head_from_body_axes(axis_body: &Vec3, x_body: &Vec3) -> Quat {
    let z = axis_body.normalize();
    let x = (x_body - z * z.dot(x_body)).normalize();
    let y = z.cross(&x);
    let c = Mat3::from_rows(&[x.transpose(), y.transpose(), z.transpose()]);
    Quat::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(c))
}

impl ConicalEarthSensorConfig {
    /// The default two-head sensor (module docs).
    pub fn default_two_head() -> Self {
        let head = |axis: Vec3| ScanHeadConfig {
            q_head_from_body: q_head_from_body_axes(&axis, &Vec3::z()),
            reference_phase_rad: 0.0,
            crossing_bias_rad: [0.0; 2],
        };
        Self {
            period_ns: 250_000_000,
            cone_half_angle_rad: 45.0 * RAD_PER_DEG,
            n_heads: 2,
            heads: [head(Vec3::y()), head(-Vec3::y())],
            crossing_noise_rad: 0.08 * RAD_PER_DEG,
            phase_quantum_rad: 0.01 * RAD_PER_DEG,
            horizon: HorizonConfig::default_co2(),
            horizon_weather_sigma_m: 0.0,
            horizon_weather_tau_s: 600.0,
        }
    }

    /// The same sensor with only head 0 (+y) fitted.
    pub fn default_one_head() -> Self {
        Self {
            n_heads: 1,
            ..Self::default_two_head()
        }
    }

    /// Noise, quantisation, weather and biases off (for geometry tests).
    pub fn noise_free(mut self) -> Self {
        self.crossing_noise_rad = 0.0;
        self.phase_quantum_rad = 0.0;
        self.horizon_weather_sigma_m = 0.0;
        for h in self.heads.iter_mut() {
            h.crossing_bias_rad = [0.0; 2];
        }
        self
    }

    /// Check every parameter; the error names the scenario key (in the key's unit).
    pub fn validate(&self) -> Result<(), SensorConfigError> {
        let p = self.period_ns;
        ensure(
            (10_000_000..=10_000_000_000).contains(&p),
            "earth_sensor.rate_hz",
            if p > 0 { 1e9 / p as f64 } else { f64::INFINITY },
            "0.1 to 100 Hz",
        )?;
        let g = self.cone_half_angle_rad;
        ensure(
            (5.0 * RAD_PER_DEG..=85.0 * RAD_PER_DEG).contains(&g),
            "earth_sensor.conical.cone_half_angle_deg",
            g * DEG_PER_RAD,
            "5 to 85 deg",
        )?;
        ensure(
            self.n_heads == 1 || self.n_heads == 2,
            "earth_sensor.conical.n_heads",
            self.n_heads as f64,
            "1 or 2",
        )?;
        let n = self.crossing_noise_rad;
        ensure(
            n.is_finite() && (0.0..=RAD_PER_DEG * 5.0).contains(&n),
            "earth_sensor.conical.crossing_noise_deg",
            n * DEG_PER_RAD,
            "0 to 5 deg",
        )?;
        let q = self.phase_quantum_rad;
        ensure(
            q.is_finite() && (0.0..=RAD_PER_DEG).contains(&q),
            "earth_sensor.conical.phase_quantum_deg",
            q * DEG_PER_RAD,
            "0 to 1 deg",
        )?;
        const KEYS: [[&str; 3]; 2] = [
            [
                "(conical model) heads[0].q_head_from_body",
                "(conical model) heads[0].reference_phase_deg",
                "(conical model) heads[0].crossing_bias_deg",
            ],
            [
                "(conical model) heads[1].q_head_from_body",
                "(conical model) heads[1].reference_phase_deg",
                "(conical model) heads[1].crossing_bias_deg",
            ],
        ];
        for (h, k) in self
            .heads
            .iter()
            .zip(KEYS.iter())
            .take(self.n_heads as usize)
        {
            let qn = h.q_head_from_body.into_inner().norm();
            ensure(
                qn.is_finite() && (qn - 1.0).abs() < 1e-9,
                k[0],
                qn,
                "a unit quaternion",
            )?;
            let r = h.reference_phase_rad;
            ensure(
                r.is_finite() && r.abs() <= std::f64::consts::TAU,
                k[1],
                r * DEG_PER_RAD,
                "|·| ≤ 360 deg",
            )?;
            for b in h.crossing_bias_rad {
                ensure(
                    b.is_finite() && b.abs() <= 5.0 * RAD_PER_DEG,
                    k[2],
                    b * DEG_PER_RAD,
                    "|·| ≤ 5 deg",
                )?;
            }
        }
        let w = self.horizon_weather_sigma_m;
        ensure(
            w.is_finite() && (0.0..=20_000.0).contains(&w),
            "earth_sensor.conical.weather_sigma_km",
            w * 1e-3,
            "0 to 20 km",
        )?;
        let tau = self.horizon_weather_tau_s;
        ensure(
            (1.0..=1e6).contains(&tau),
            "earth_sensor.conical.weather_tau_s",
            tau,
            "1 to 1e6 s",
        )?;
        self.horizon.validate()
    }
}

impl Default for ConicalEarthSensorConfig {
    fn default() -> Self {
        Self::default_two_head()
    }
}

/// One head's scan geometry in the horizon frame (ECI, pole z), m and unit vectors.
#[derive(Clone, Copy, Debug)]
pub struct ScanGeometry {
    /// Head x (phase 0), ECI.
    pub x: Vec3,
    /// Head y (phase 90°), ECI.
    pub y: Vec3,
    /// Scan axis, ECI.
    pub axis: Vec3,
    /// Cone half-angle γ, rad.
    pub gamma_rad: f64,
}

impl ScanGeometry {
    /// Boresight direction at head phase `phi_rad`, ECI.
    #[inline]
    pub fn boresight(&self, phi_rad: f64) -> Vec3 {
        let (s, c) = phi_rad.sin_cos();
        let (sg, cg) = self.gamma_rad.sin_cos();
        (self.x * c + self.y * s) * sg + self.axis * cg
    }
}

/// Horizon crossings (in, out) of one head, head phase (rad, in < out,
/// out − in < 2π), of the ray from `r_m` (ECI) on the ellipsoid; `None` when
/// the cone is entirely off or entirely on the horizon surface, or the
/// spacecraft is inside it. See the module docs for the method.
#[inline]
pub fn solve_crossings(ell: &HorizonEllipsoid, r_m: &Vec3, g: &ScanGeometry) -> Option<(f64, f64)> {
    let (sg, cg) = g.gamma_rad.sin_cos();
    solve_crossings_unit(&ell.unit_space(), r_m, g, sg, cg)
}

/// Stop the Halley iteration after a step below this (rad): the error left
/// is then ~K·step³ ≈ 6e-21 rad for K ≈ 0.7 (cubic convergence, measured on
/// typical chords), below the rounding of φ (ulp(1) = 2.2e-16). K is larger
/// on near-grazing chords: against the reference Newton solver
/// (`val_solver_matches_reference_newton_wide_geometry`) the roots agree to
/// 7.1e-14 rad with this stop, 3.2e-14 rad with a 1e-8 stop. A warm start
/// extrapolated from the two previous samples is usually closer than this:
/// one step.
const HALLEY_STOP_RAD: f64 = 2e-7;
/// At most this many Halley steps per crossing (2–3 are used from the
/// spherical starting guess on the validated parameter range).
const HALLEY_MAX_STEPS: usize = 6;

/// `(sin x, cos x)`; Taylor series for |x| < 0.05 (truncation < 1e-17), else `sin_cos`.
/// For |x| < 1e-4 (the last Halley step) the two-term series: truncation
/// x⁵/120 < 1e-22 (sin), x⁴/24 < 5e-18 (cos, below half an ulp of 1).
#[inline(always)]
fn small_sin_cos(x: f64) -> (f64, f64) {
    let ax = x.abs();
    if ax < 1e-4 {
        let x2 = x * x;
        (x - x * x2 * (1.0 / 6.0), 1.0 - 0.5 * x2)
    } else if ax < 0.05 {
        nadir_geometry::sin_cos_taylor(x)
    } else {
        x.sin_cos()
    }
}

/// The crossing solver on a pre-mapped ellipsoid with `sin γ`, `cos γ` given
/// (what the sensor caches). Same result as [`solve_crossings`].
///
/// Scaled by A (S̃ = A S = diag(1, 1, A/B)), with `t = S̃ P̂'`:
/// `N(φ) = −t·b(φ) = α0 + α1 cos φ + α2 sin φ` and, the boresight being a
/// unit vector, `|S̃ b|² = 1 + ε b_z²` with `b_z(φ) = β0 + β1 cos φ + β2 sin φ`
/// (ε = A²/B² − 1): every φ-dependent quantity is a scalar first-order
/// trigonometric polynomial. Start: the spherical closed form
/// `φ_c ∓ acos κ` with |S̃ b| at φ_c (its cosine and sine by the angle-sum
/// identities, no trig). Then Halley steps on
/// `G(φ) = N² − cos²ρ' (1 + ε b_z²)` (same root as F, N > 0 there), rotating
/// (cos φ, sin φ) by each step (series for small steps: no trig per step),
/// until a step is below [`HALLEY_STOP_RAD`] (typically 2 steps). Two trig
/// calls per head (atan2 for φ_c, acos for the half chord).
#[inline]
pub(crate) fn solve_crossings_unit(
    us: &UnitSpaceMap,
    r_m: &Vec3,
    g: &ScanGeometry,
    sg: f64,
    cg: f64,
) -> Option<(f64, f64)> {
    let co = TangencyCoeffs::new(us, r_m, g, sg, cg)?;
    solve_cold(&co).map(|x| (x.phi[0], x.phi[1]))
}

/// Solved crossings (in, out) with the cosine and sine of each phase.
#[derive(Clone, Copy, Debug)]
struct CrossingPair {
    phi: [f64; 2],
    cos: [f64; 2],
    sin: [f64; 2],
}

/// The coefficients of `N(φ)` and `b_z(φ)` (see [`solve_crossings_unit`]),
/// `cos²ρ'` and `ε cos²ρ'` for one head and sample.
#[derive(Clone, Copy, Debug)]
struct TangencyCoeffs {
    a: (f64, f64, f64),
    b: (f64, f64, f64),
    k2: f64,
    ke: f64,
    eps: f64,
}

impl TangencyCoeffs {
    /// `None` when the spacecraft is not outside the surface.
    #[inline(always)]
    fn new(us: &UnitSpaceMap, r_m: &Vec3, g: &ScanGeometry, sg: f64, cg: f64) -> Option<Self> {
        let p = us.point(r_m);
        let p2 = p.norm_squared();
        if !(p2 > 1.0) {
            return None;
        }
        let ipn = 1.0 / p2.sqrt();
        // cos²ρ' = 1 − 1/|P'|².
        let k2 = 1.0 - 1.0 / p2;
        let t = Vec3::new(p.x * ipn, p.y * ipn, p.z * (ipn * us.a_over_b));
        Some(Self {
            a: (-cg * t.dot(&g.axis), -sg * t.dot(&g.x), -sg * t.dot(&g.y)),
            b: (cg * g.axis.z, sg * g.x.z, sg * g.y.z),
            k2,
            ke: k2 * us.eps,
            eps: us.eps,
        })
    }
}

/// Result of the Halley iteration from one start.
struct HalleyResult {
    phi: f64,
    c: f64,
    s: f64,
    /// G' at the last evaluation (sign: + at the in crossing, − at the out).
    g1: f64,
    /// N at the last evaluation (> 0 on the right nappe).
    n: f64,
    first_step: f64,
    converged: bool,
}

/// Halley steps on G(φ) from (φ0, cos φ0, sin φ0), see [`solve_crossings_unit`].
#[inline(always)]
fn halley(mut phi: f64, mut c: f64, mut s: f64, co: &TangencyCoeffs) -> HalleyResult {
    let (a0, a1, a2) = co.a;
    let (b0, b1, b2) = co.b;
    let (k2, ke) = (co.k2, co.ke);
    let mut r = HalleyResult {
        phi,
        c,
        s,
        g1: 0.0,
        n: 0.0,
        first_step: f64::NAN,
        converged: false,
    };
    for it in 0..HALLEY_MAX_STEPS {
        let n = a0 + a1 * c + a2 * s;
        let np = a2 * c - a1 * s;
        let bz = b0 + b1 * c + b2 * s;
        let bzp = b2 * c - b1 * s;
        let g0 = n * n - k2 - ke * bz * bz;
        let g1 = 2.0 * (n * np - ke * bz * bzp);
        let g2 = 2.0 * (np * np + n * (a0 - n) - ke * (bzp * bzp + bz * (b0 - bz)));
        let step = 2.0 * g0 * g1 / (2.0 * g1 * g1 - g0 * g2);
        if it == 0 {
            r.first_step = step;
        }
        phi -= step;
        let (ss, cs) = small_sin_cos(step);
        // Rotate (c, s) by −step.
        let c1 = c * cs + s * ss;
        s = s * cs - c * ss;
        c = c1;
        r.g1 = g1;
        r.n = n;
        if !(step.abs() >= HALLEY_STOP_RAD) {
            r.converged = true;
            break;
        }
    }
    r.phi = phi;
    r.c = c;
    r.s = s;
    r
}

/// Cold start: the spherical closed form, then Halley.
#[inline(always)]
fn solve_cold(co: &TangencyCoeffs) -> Option<CrossingPair> {
    let (a0, a1, a2) = co.a;
    let (b0, b1, b2) = co.b;
    let m = (a1 * a1 + a2 * a2).sqrt();
    if !(m > 1e-12) {
        return None;
    }
    let (cc, sc) = (a1 / m, a2 / m);
    let bzc = b0 + b1 * cc + b2 * sc;
    let d0 = (1.0 + co.eps * bzc * bzc).sqrt();
    let kappa = (co.k2.sqrt() * d0 - a0) / m;
    if !(kappa.abs() < 1.0) {
        return None;
    }
    let phc = a2.atan2(a1);
    let half = kappa.acos();
    let sh = (1.0 - kappa * kappa).sqrt();
    let i = halley(phc - half, cc * kappa + sc * sh, sc * kappa - cc * sh, co);
    let o = halley(phc + half, cc * kappa - sc * sh, sc * kappa + cc * sh, co);
    if !(o.phi > i.phi && o.phi - i.phi < std::f64::consts::TAU) {
        return None;
    }
    Some(CrossingPair {
        phi: [i.phi, o.phi],
        cos: [i.c, o.c],
        sin: [i.s, o.s],
    })
}

/// A head's warm-start state: the last crossings and their change over the
/// sample before (`d_phi` and its cosine/sine; 0 after a cold start without
/// a consecutive predecessor).
#[derive(Clone, Copy, Debug)]
struct WarmState {
    pair: CrossingPair,
    d_phi: [f64; 2],
    d_cos: [f64; 2],
    d_sin: [f64; 2],
}

impl WarmState {
    /// The state after solving `new`, `prev` being the state one period
    /// earlier (if any): the change from the previous crossings, with its
    /// cosine and sine by the series of `small_sin_cos` (a unit rotation
    /// consistent with `d_phi`: the difference of the stored cosines/sines
    /// would carry their norm errors into the start, which then grow by
    /// 1 + √2 per sample); changes above [`WARM_MAX_DELTA_RAD`] are not
    /// extrapolated.
    #[inline(always)]
    fn after(new: CrossingPair, prev: Option<&WarmState>) -> Self {
        let mut w = WarmState {
            pair: new,
            d_phi: [0.0; 2],
            d_cos: [1.0; 2],
            d_sin: [0.0; 2],
        };
        if let Some(p) = prev {
            for j in 0..2 {
                let d = new.phi[j] - p.pair.phi[j];
                if d.abs() < WARM_MAX_DELTA_RAD {
                    let (sd, cd) = small_sin_cos(d);
                    w.d_phi[j] = d;
                    w.d_cos[j] = cd;
                    w.d_sin[j] = sd;
                }
            }
        }
        w
    }
}

/// Warm start from the previous sample's crossings, extrapolated linearly by
/// their last change (a quarter second earlier the crossings moved by
/// ~1e-4 rad; the extrapolated start is typically within 1e-7 rad: one
/// Halley step). Accepted only if both iterations
/// converged, started with a step < [`WARM_MAX_FIRST_STEP_RAD`], end on the
/// right nappe (N > 0) with the right crossing sense (G' > 0 in, < 0 out)
/// and in < out < in + 2π: then they are the same roots the cold start finds.
/// `None`: use the cold start.
#[inline(always)]
fn solve_warm(co: &TangencyCoeffs, prev: &WarmState) -> Option<CrossingPair> {
    let start = |j: usize| {
        let (c, s) = (prev.pair.cos[j], prev.pair.sin[j]);
        let (dc, ds) = (prev.d_cos[j], prev.d_sin[j]);
        (
            prev.pair.phi[j] + prev.d_phi[j],
            c * dc - s * ds,
            s * dc + c * ds,
        )
    };
    let (p0, c0, s0) = start(0);
    let (p1, c1, s1) = start(1);
    let i = halley(p0, c0, s0, co);
    let o = halley(p1, c1, s1, co);
    let ok = i.converged
        && o.converged
        && i.first_step.abs() < WARM_MAX_FIRST_STEP_RAD
        && o.first_step.abs() < WARM_MAX_FIRST_STEP_RAD
        && i.n > 0.0
        && o.n > 0.0
        && i.g1 > 0.0
        && o.g1 < 0.0
        && o.phi > i.phi
        && o.phi - i.phi < std::f64::consts::TAU;
    ok.then_some(CrossingPair {
        phi: [i.phi, o.phi],
        cos: [i.c, o.c],
        sin: [i.s, o.s],
    })
}

/// Largest first Halley step accepted from a warm start, rad.
const WARM_MAX_FIRST_STEP_RAD: f64 = 0.02;
/// Largest change of a crossing between samples that is extrapolated, rad.
const WARM_MAX_DELTA_RAD: f64 = 0.01;
/// A cold solve at least every this many samples per head (re-anchors the
/// phase and its cosine/sine against accumulated rounding).
const WARM_MAX_RUN: u32 = 64;

/// `x.round()` (half away from zero), bit for bit, without the library call
/// on targets without a rounding instruction: for |x| < 2^52 the truncation
/// by conversion and `x − trunc x` are exact.
#[inline(always)]
fn round_half_away(x: f64) -> f64 {
    if x.abs() < 4_503_599_627_370_496.0 {
        let t = (x as i64) as f64;
        let f = x - t;
        if f >= 0.5 {
            t + 1.0
        } else if f <= -0.5 {
            t - 1.0
        } else {
            // Keeps the sign of zero as `round` does (−0.3 → −0).
            t.copysign(x)
        }
    } else {
        x.round()
    }
}

/// Wrap to (−π, π] (no division in the usual case |a| ≤ 3π).
#[inline]
fn wrap_pi(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    if a > -PI && a <= PI {
        a
    } else if a > PI && a <= 3.0 * PI {
        a - TAU
    } else if a <= -PI && a > -3.0 * PI {
        a + TAU
    } else {
        let mut x = a.rem_euclid(TAU);
        if x > PI {
            x -= TAU;
        }
        x
    }
}

/// Roll, pitch (rad, zero-yaw rotation vector) of the body whose nadir has
/// body coordinates `n` (any length): `atan2(|n_xy|, n_z) (n_y, −n_x)/|n_xy|`.
#[inline]
pub fn roll_pitch_from_nadir_body(n: &Vec3) -> [f64; 2] {
    let n = n.normalize();
    let nxy = (n.x * n.x + n.y * n.y).sqrt();
    if nxy < 1e-300 {
        return [0.0, 0.0];
    }
    let ang = nxy.atan2(n.z);
    [ang * n.y / nxy, -ang * n.x / nxy]
}

/// Standard (spherical-horizon) processing of noise-free crossings, truth-side
/// copy used for truth logging: per head, η from the width relation with
/// ρ = asin(R_h/|r|), nadir in head axes from (η, mid-phase), averaged over the
/// valid heads, → roll/pitch. `crossings[i]` are head phases (not relative to
/// the reference pulse).
pub fn reference_roll_pitch(
    cfg: &ConicalEarthSensorConfig,
    crossings: &[Option<(f64, f64)>; 2],
    r_norm_m: f64,
    horizon_radius_m: f64,
) -> Option<[f64; 2]> {
    let rho = (horizon_radius_m / r_norm_m).asin();
    let (sg, cg) = cfg.cone_half_angle_rad.sin_cos();
    let mut sum = Vec3::zeros();
    let mut k = 0;
    for (h, c) in cfg
        .heads
        .iter()
        .zip(crossings.iter())
        .take(cfg.n_heads as usize)
    {
        let Some((pin, pout)) = *c else { continue };
        let axis_b = h.q_head_from_body.inverse() * Vec3::z();
        let eta_nom = axis_b.z.clamp(-1.0, 1.0).acos();
        let ch = (0.5 * (pout - pin)).cos();
        // cos ρ = cg cos η + sg ch sin η = R cos(η − ψ)
        let (aa, bb) = (cg, sg * ch);
        let rr = (aa * aa + bb * bb).sqrt();
        let psi = bb.atan2(aa);
        let x = rho.cos() / rr;
        if !(x.abs() <= 1.0) {
            continue;
        }
        let e1 = psi + x.acos();
        let e2 = psi - x.acos();
        let eta = if (e1 - eta_nom).abs() <= (e2 - eta_nom).abs() {
            e1
        } else {
            e2
        };
        let mu = 0.5 * (pin + pout);
        let n_h = Vec3::new(eta.sin() * mu.cos(), eta.sin() * mu.sin(), eta.cos());
        sum += h.q_head_from_body.inverse() * n_h;
        k += 1;
    }
    if k == 0 {
        return None;
    }
    Some(roll_pitch_from_nadir_body(&sum))
}

/// The conical-scan earth sensor. See the module docs.
#[derive(Clone, Debug)]
pub struct ConicalEarthSensor {
    cfg: ConicalEarthSensorConfig,
    noise: [[Stream; 2]; 2],
    weather_noise: [[Stream; 2]; 2],
    /// Weather horizon-height offsets `[head][in, out]`, m (NaN before the first sample).
    weather_m: [[f64; 2]; 2],
    weather_phi: f64,
    /// sin γ, cos γ.
    sin_cos_gamma: (f64, f64),
    /// sin δ☉ of the cached horizon (NaN: none yet).
    season: f64,
    /// The horizon at `season` and its unit-space map.
    ell: HorizonEllipsoid,
    unit: UnitSpaceMap,
    last_crossings: [Option<(f64, f64)>; 2],
    /// Per head: the last crossings with their cos/sin (warm start of the
    /// next sample) and the number of warm-started samples since the last
    /// cold solve.
    warm: [Option<WarmState>; 2],
    warm_run: [u32; 2],
    /// The snapshot of the last sample (the truth-logged geometric error is
    /// evaluated from it and the crossings only when asked for).
    last_snap: Option<TruthSnapshot>,
    last_t_ns: i64,
    /// Mount and time-tag errors of the whole sensor (docs/model.md#error-sources).
    view: super::SensorView,
    /// Sun/Moon intrusion ([`super::intrusion`]); `None`: off (not evaluated).
    intrusion: Option<Intruders>,
    /// The body in each head's strip at the last sample (intrusion on).
    last_intrusion: [Option<HeadIntrusion>; 2],
}

impl ConicalEarthSensor {
    /// Build the model; validates `cfg`.
    pub fn new(
        cfg: ConicalEarthSensorConfig,
        streams: &RngStreams,
    ) -> Result<Self, SensorConfigError> {
        cfg.validate()?;
        let s = |i: usize, j: usize| streams.stream(CONICAL_STREAMS[i][j]);
        let w = |i: usize, j: usize| streams.stream(CONICAL_WEATHER_STREAMS[i][j]);
        Ok(Self {
            weather_phi: (-(cfg.period_ns as f64 * 1e-9) / cfg.horizon_weather_tau_s).exp(),
            cfg,
            noise: [[s(0, 0), s(0, 1)], [s(1, 0), s(1, 1)]],
            weather_noise: [[w(0, 0), w(0, 1)], [w(1, 0), w(1, 1)]],
            weather_m: [[f64::NAN; 2]; 2],
            sin_cos_gamma: cfg.cone_half_angle_rad.sin_cos(),
            season: f64::NAN,
            ell: cfg.horizon.ellipsoid(0.0),
            unit: cfg.horizon.ellipsoid(0.0).unit_space(),
            last_crossings: [None; 2],
            warm: [None; 2],
            warm_run: [0; 2],
            last_snap: None,
            last_t_ns: i64::MIN,
            view: super::SensorView::identity(),
            intrusion: None,
            last_intrusion: [None; 2],
        })
    }

    /// The sensor with Sun/Moon intrusion modelled ([`super::intrusion`]).
    pub fn with_intrusion(mut self, intrusion: Intruders) -> Self {
        self.intrusion = intrusion.config().enabled().then_some(intrusion);
        self
    }

    /// The body in each head's strip at the last sample (`None` when none,
    /// or intrusion off).
    pub fn last_intrusion(&self) -> [Option<HeadIntrusion>; 2] {
        self.last_intrusion
    }

    /// The sensor with a true mount error and time-tag error
    /// ([`super::SensorView`]): the heads scan from the sensor's true frame,
    /// at the world `Δt` before the tag. The truth-logged geometric error is
    /// then w.r.t. that frame's attitude (it stays the horizon's share).
    pub fn with_view(mut self, view: super::SensorView) -> Self {
        self.view = view;
        self
    }

    /// The configuration.
    pub fn config(&self) -> &ConicalEarthSensorConfig {
        &self.cfg
    }

    /// Scan geometry of head `i` for the attitude `q_body_from_eci`.
    #[inline]
    pub fn scan_geometry(&self, i: usize, q_body_from_eci: &Quat) -> ScanGeometry {
        scan_geometry(&self.cfg, i, q_body_from_eci)
    }

    /// Noise-free crossings (head phases, rad) of the last sample.
    pub fn last_crossings_rad(&self) -> [Option<(f64, f64)>; 2] {
        self.last_crossings
    }

    /// Roll/pitch error the geometry alone produced at the last sample
    /// (module docs), rad; NaN when no head was valid or before the first
    /// sample. Evaluated on demand from the stored noise-free crossings and
    /// snapshot (truth logging asks for it at the output interval only).
    pub fn geometric_error_rad(&self) -> [f64; 2] {
        let Some(snap) = &self.last_snap else {
            return [f64::NAN; 2];
        };
        let rn = snap.r_eci_m.norm();
        let rh = nadir_geometry::consts::R_EARTH_M + self.cfg.horizon.height_m;
        match reference_roll_pitch(&self.cfg, &self.last_crossings, rn, rh) {
            Some(rp) => {
                let truth = snap.attitude_angles_rad();
                [rp[0] - truth.x, rp[1] - truth.y]
            }
            None => [f64::NAN; 2],
        }
    }

    /// Weather horizon-height offsets `[head][in, out]` of the last sample, m.
    pub fn weather_m(&self) -> [[f64; 2]; 2] {
        self.weather_m
    }

    /// Time of the last sample, ns.
    pub fn last_t_ns(&self) -> i64 {
        self.last_t_ns
    }

    /// Sample as the concrete message type. No allocation.
    pub fn sample_chords(&mut self, snap: &TruthSnapshot) -> EarthSensorChords {
        if self.view.is_identity() {
            self.sample_chords_seen(snap)
        } else {
            let seen = self.view.view(snap);
            self.sample_chords_seen(&seen)
        }
    }

    /// [`Self::sample_chords`] of the snapshot as the sensor sees it.
    #[inline(always)]
    fn sample_chords_seen(&mut self, snap: &TruthSnapshot) -> EarthSensorChords {
        debug_assert!(snap.env_is_current(), "conical ES: environment stale");
        let season = snap.sun_dir_eci.z;
        if season.to_bits() != self.season.to_bits() {
            self.season = season;
            self.ell = self.cfg.horizon.ellipsoid(season);
            self.unit = self.ell.unit_space();
        }
        let ell = self.ell;
        let (sg, cg) = self.sin_cos_gamma;
        // Warm starts only from the sample one period earlier.
        let consecutive = snap.t_ns.checked_sub(self.last_t_ns) == Some(self.cfg.period_ns);
        let mut out = EarthSensorChords {
            t_ns: snap.t_ns,
            heads: [ScanChord::default(); 2],
            n_heads: self.cfg.n_heads,
        };
        let nh = self.cfg.n_heads as usize;
        let bodies = self.intrusion.as_mut().map(|x| x.bodies(snap));
        for i in 0..2 {
            if i >= nh {
                self.last_crossings[i] = None;
                self.warm[i] = None;
                continue;
            }
            let g = scan_geometry(&self.cfg, i, &snap.q_body_from_eci);
            let sw = self.cfg.horizon_weather_sigma_m;
            let c = if sw > 0.0 {
                let phi = self.weather_phi;
                for (x, st) in self.weather_m[i]
                    .iter_mut()
                    .zip(self.weather_noise[i].iter_mut())
                {
                    let n = st.normal();
                    *x = if x.is_nan() {
                        sw * n
                    } else {
                        phi * *x + (1.0 - phi * phi).sqrt() * sw * n
                    };
                }
                self.warm[i] = None;
                let dh = self.weather_m[i];
                let raise = |d: f64| HorizonEllipsoid {
                    a_m: ell.a_m + d,
                    b_m: ell.b_m + d,
                    z0_m: ell.z0_m,
                };
                match (
                    solve_crossings_unit(&raise(dh[0]).unit_space(), &snap.r_eci_m, &g, sg, cg),
                    solve_crossings_unit(&raise(dh[1]).unit_space(), &snap.r_eci_m, &g, sg, cg),
                ) {
                    (Some((pin, _)), Some((_, pout))) if pout > pin => Some((pin, pout)),
                    _ => None,
                }
            } else {
                let prev = if consecutive {
                    self.warm[i].as_ref()
                } else {
                    None
                };
                let sol =
                    TangencyCoeffs::new(&self.unit, &snap.r_eci_m, &g, sg, cg).and_then(|co| {
                        let warm = match prev {
                            Some(prev) if self.warm_run[i] < WARM_MAX_RUN => solve_warm(&co, prev),
                            _ => None,
                        };
                        if warm.is_some() {
                            self.warm_run[i] += 1;
                            warm
                        } else {
                            self.warm_run[i] = 0;
                            solve_cold(&co)
                        }
                    });
                self.warm[i] = sol.map(|x| WarmState::after(x, prev));
                sol.map(|x| (x.phi[0], x.phi[1]))
            };
            self.last_crossings[i] = c;
            let (c, forced_invalid) = match &bodies {
                Some(b) => self.intrude(i, &g, b, c),
                None => (c, false),
            };
            let n_in = self.noise[i][0].normal();
            let n_out = self.noise[i][1].normal();
            if let Some((pin, pout)) = c {
                let h = &self.cfg.heads[i];
                let sig = self.cfg.crossing_noise_rad;
                let m_in = pin + h.crossing_bias_rad[0] + sig * n_in;
                let m_out = pout + h.crossing_bias_rad[1] + sig * n_out;
                let rel_in = wrap_pi(m_in - h.reference_phase_rad);
                let mut rel_out = rel_in + (m_out - m_in);
                let mut rel_in_q = rel_in;
                let q = self.cfg.phase_quantum_rad;
                if q > 0.0 {
                    rel_in_q = round_half_away(rel_in / q) * q;
                    rel_out = round_half_away(rel_out / q) * q;
                }
                let width = rel_out - rel_in_q;
                out.heads[i] = ScanChord {
                    width_rad: width,
                    mid_phase_rad: 0.5 * (rel_in_q + rel_out),
                    valid: width > 0.0 && !forced_invalid,
                };
            }
        }
        self.last_snap = Some(*snap);
        self.last_t_ns = snap.t_ns;
        out
    }

    /// Head `i`'s crossings as the intruding body leaves them, and whether
    /// the head is flagged invalid ([`super::intrusion`]).
    #[cold]
    fn intrude(
        &mut self,
        i: usize,
        g: &ScanGeometry,
        bodies: &[Option<BodySeen>; 2],
        c: Option<(f64, f64)>,
    ) -> (Option<(f64, f64)>, bool) {
        let hi = head_intrusion(g, bodies);
        self.last_intrusion[i] = hi;
        match (hi, c) {
            (Some(h), _) if h.response == IntrusionResponse::Invalidate => (c, true),
            (Some(h), Some(pc)) => (
                Some(spurious_crossings(
                    pc,
                    &h,
                    self.cfg.heads[i].reference_phase_rad,
                )),
                false,
            ),
            _ => (c, false),
        }
    }
}

/// Scan geometry of head `i` of `cfg` for the attitude `q_body_from_eci`.
#[inline]
pub fn scan_geometry(
    cfg: &ConicalEarthSensorConfig,
    i: usize,
    q_body_from_eci: &Quat,
) -> ScanGeometry {
    let q_eci_from_head = q_body_from_eci.inverse() * cfg.heads[i].q_head_from_body.inverse();
    let m = q_eci_from_head.to_rotation_matrix();
    let m = m.matrix();
    ScanGeometry {
        x: m.column(0).into_owned(),
        y: m.column(1).into_owned(),
        axis: m.column(2).into_owned(),
        gamma_rad: cfg.cone_half_angle_rad,
    }
}

impl EarthSensorModel for ConicalEarthSensor {
    fn period_ns(&self) -> i64 {
        self.cfg.period_ns
    }
    fn sample(&mut self, snap: &TruthSnapshot) -> EarthSensorOutput {
        EarthSensorOutput::Chords(self.sample_chords(snap))
    }
    /// The geometric error of the last sample (the model cannot evaluate
    /// other times without the truth snapshot); NaN before the first sample.
    fn systematic_error_rad(&self, _t_ns: i64) -> [f64; 2] {
        self.geometric_error_rad()
    }
}

/// Argument of latitude u (rad, [0, 2π)) from ECI r, v: the angle from the
/// ascending node `N = ẑ × ĥ` to r in the orbit plane.
pub fn argument_of_latitude_rad(r: &Vec3, v: &Vec3) -> f64 {
    let h = r.cross(v).normalize();
    let node = Vec3::z().cross(&h);
    let node = if node.norm() > 1e-12 {
        node.normalize()
    } else {
        Vec3::x()
    };
    let y = h.cross(&node);
    r.dot(&y)
        .atan2(r.dot(&node))
        .rem_euclid(std::f64::consts::TAU)
}

/// Ground-predicted correction table for one axis: the processed error at
/// zero attitude, `e(u, s) = Σ_k [(c_k + c'_k s) cos k u + (d_k + d'_k s) sin k u]`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GroundHarmonicFit {
    /// c_k, rad.
    pub cos: [f64; GROUND_FIT_HARMONICS],
    /// d_k, rad (d_0 unused, 0).
    pub sin: [f64; GROUND_FIT_HARMONICS],
    /// c'_k, rad per unit sin δ☉.
    pub cos_per_sin_dec: [f64; GROUND_FIT_HARMONICS],
    /// d'_k, rad per unit sin δ☉.
    pub sin_per_sin_dec: [f64; GROUND_FIT_HARMONICS],
    /// RMS of the fit residual over the samples, rad.
    pub rms_residual_rad: f64,
}

/// The ground segment's prediction of the processed earth-sensor systematic
/// error (Alex & Shrivastava 1989: least-squares curve fits uplinked for
/// onboard correction).
///
/// For every orbit state `(r_eci_m, v_eci_m_s)` (spanning at least one orbit)
/// and each season `s ∈ {s0 − 0.1, s0, s0 + 0.1}` (s0 = `sin_sun_dec`), the
/// sensor `cfg` (the ground's model of sensor and horizon; noise and
/// quantisation are ignored, biases kept) is put at zero attitude in the
/// orbit frame; its chords go through `process(chords, r, v, s)` (the flight
/// algorithm with its corrections off), and the resulting roll/pitch (= the
/// error) is least-squares fitted by the series of [`GroundHarmonicFit`] in
/// the argument of latitude u. Returns `[roll, pitch]`.
pub fn ground_predict_corrections<F>(
    cfg: &ConicalEarthSensorConfig,
    orbit_states: &[(Vec3, Vec3)],
    sin_sun_dec: f64,
    mut process: F,
) -> Result<[GroundHarmonicFit; 2], SensorConfigError>
where
    F: FnMut(&EarthSensorChords, &Vec3, &Vec3, f64) -> Option<(f64, f64)>,
{
    cfg.validate()?;
    let cfg = ConicalEarthSensorConfig {
        crossing_noise_rad: 0.0,
        phase_quantum_rad: 0.0,
        horizon_weather_sigma_m: 0.0,
        ..*cfg
    };
    let streams = RngStreams::new(0);
    let mut sensor = ConicalEarthSensor::new(cfg, &streams)?;
    const NK: usize = GROUND_FIT_HARMONICS;
    let ncol = 4 * NK;
    let mut rows: Vec<(Vec<f64>, [f64; 2])> = Vec::with_capacity(orbit_states.len() * 3);
    for ds in [-0.1, 0.0, 0.1] {
        let s = (sin_sun_dec + ds).clamp(-0.99, 0.99);
        let sun = Vec3::new((1.0 - s * s).sqrt(), 0.0, s);
        for (r, v) in orbit_states {
            let q_oe = nadir_geometry::q_orbit_from_eci(r, v).unwrap_or_else(Quat::identity);
            let snap = TruthSnapshot {
                t_ns: 0,
                r_eci_m: *r,
                v_eci_m_s: *v,
                a_grav_eci_m_s2: Vec3::zeros(),
                q_body_from_eci: q_oe,
                omega_body_wrt_eci_rad_s: Vec3::zeros(),
                wheel_h_nms: [0.0; 4],
                n_wheels: 0,
                env_t_ns: 0,
                sun_dir_eci: sun,
                sun_dist_m: nadir_geometry::consts::AU_M,
                sun_visible_fraction: 1.0,
                gmst_rad: 0.0,
            };
            let ch = sensor.sample_chords(&snap);
            let Some((er, ep)) = process(&ch, r, v, s) else {
                continue;
            };
            let u = argument_of_latitude_rad(r, v);
            let mut row = vec![0.0; ncol];
            for k in 0..NK {
                let (sk, ck) = (k as f64 * u).sin_cos();
                row[k] = ck;
                row[NK + k] = sk;
                row[2 * NK + k] = ck * s;
                row[3 * NK + k] = sk * s;
            }
            rows.push((row, [er, ep]));
        }
    }
    // Columns: sin 0u and s·sin 0u are identically 0: drop them.
    let keep: Vec<usize> = (0..ncol).filter(|&j| j != NK && j != 3 * NK).collect();
    let nr = rows.len();
    if nr < keep.len() * 2 {
        return Err(SensorConfigError {
            field: "(ground prediction) orbit states",
            value: nr as f64,
            allowed: "enough valid samples (≥ 2 per coefficient)",
        });
    }
    let a = nalgebra::DMatrix::from_fn(nr, keep.len(), |i, j| rows[i].0[keep[j]]);
    let svd = a.clone().svd(true, true);
    let mut fits = [GroundHarmonicFit::default(); 2];
    for (ax, fit) in fits.iter_mut().enumerate() {
        let b = nalgebra::DVector::from_fn(nr, |i, _| rows[i].1[ax]);
        let x = svd.solve(&b, 1e-12).map_err(|_| SensorConfigError {
            field: "(ground prediction) orbit states",
            value: nr as f64,
            allowed: "a well-conditioned fit",
        })?;
        let res = &a * &x - &b;
        fit.rms_residual_rad = (res.norm_squared() / nr as f64).sqrt();
        for (j, &col) in keep.iter().enumerate() {
            let k = col % NK;
            match col / NK {
                0 => fit.cos[k] = x[j],
                1 => fit.sin[k] = x[j],
                2 => fit.cos_per_sin_dec[k] = x[j],
                _ => fit.sin_per_sin_dec[k] = x[j],
            }
        }
    }
    Ok(fits)
}

/// Evaluate a [`GroundHarmonicFit`] at argument of latitude `u` and season `s`.
pub fn eval_ground_fit(f: &GroundHarmonicFit, u_rad: f64, sin_sun_dec: f64) -> f64 {
    let mut e = 0.0;
    for k in 0..GROUND_FIT_HARMONICS {
        let (sk, ck) = (k as f64 * u_rad).sin_cos();
        e += (f.cos[k] + f.cos_per_sin_dec[k] * sin_sun_dec) * ck
            + (f.sin[k] + f.sin_per_sin_dec[k] * sin_sun_dec) * sk;
    }
    e
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_heads_point_as_documented() {
        let c = ConicalEarthSensorConfig::default_two_head();
        let q0 = c.heads[0].q_head_from_body;
        let q1 = c.heads[1].q_head_from_body;
        // head z = ±body y, head x = body z (nadir).
        assert!((q0.inverse() * Vec3::z() - Vec3::y()).norm() < 1e-15);
        assert!((q1.inverse() * Vec3::z() + Vec3::y()).norm() < 1e-15);
        assert!((q0.inverse() * Vec3::x() - Vec3::z()).norm() < 1e-15);
        // head 0 scans towards +x (velocity), head 1 towards −x.
        assert!((q0.inverse() * Vec3::y() - Vec3::x()).norm() < 1e-15);
        assert!((q1.inverse() * Vec3::y() + Vec3::x()).norm() < 1e-15);
        assert!(c.validate().is_ok());
    }

    #[test]
    fn round_half_away_is_round() {
        let mut x = -7.0f64;
        while x <= 7.0 {
            for y in [x, x + 1e-12, x - 1e-12, f64::from_bits(x.to_bits() + 1)] {
                assert_eq!(round_half_away(y).to_bits(), y.round().to_bits(), "{y}");
            }
            x += 0.125;
        }
        for y in [
            0.49999999999999994,
            -0.49999999999999994,
            2.5,
            -2.5,
            1e16,
            -3e300,
            0.0,
            -0.0,
        ] {
            assert_eq!(round_half_away(y).to_bits(), y.round().to_bits(), "{y}");
        }
    }

    #[test]
    fn roll_pitch_from_nadir_matches_attitude_angles() {
        let ang = Vec3::new(0.01, -0.02, 0.0);
        let q_bo = nadir_geometry::q_body_from_orbit_from_angles(&ang);
        let n = q_bo * Vec3::z();
        let rp = roll_pitch_from_nadir_body(&n);
        assert!(
            (rp[0] - ang.x).abs() < 1e-15 && (rp[1] - ang.y).abs() < 1e-15,
            "{rp:?}"
        );
    }
}
