//! # The paper's 12-state Kalman filter (§3)
//!
//! ## State (declared once, in [`idx`])
//!
//! | slice | states | unit | model |
//! |---|---|---|---|
//! | `ATT` | δφ, δθ, δψ | rad | attitude *error* of the onboard attitude w.r.t. the orbit frame (reset to 0 after each update, the correction is folded into the attitude quaternion) |
//! | `DRIFT` | b_x, b_y, b_z | rad/s | residual gyro drift in body axes, constant (paper eq. 3) + small random walk |
//! | `OMEGA0E` | ω0E, ω̇0E | rad/s, rad/s² | pitch orbit-rate variation, harmonic oscillator at ω0 (paper eq. 4) |
//! | `ES_ROLL` | φ_E, φ̇_E | rad, rad/s | ES roll systematic error, oscillator at 2ω0 (paper eq. 5) |
//! | `ES_PITCH` | θ_E, θ̇_E | rad, rad/s | ES pitch systematic error, oscillator at 2ω0 |
//!
//! ## Continuous model (nadir axes: x roll, y pitch, z yaw; docs/model.md#conventions)
//!
//! The attitude α = (φ, θ, ψ) obeys φ' = ω_bx + ω0 ψ, θ' = ω_by + ω0 + ω0E, ψ' = ω_bz − ω_z − ω0 φ
//! (the paper's eq. 1–2 with its axes renamed). The gyro gives ω_b + b + η, so the error
//! δα = α − α̂ obeys
//!
//! ```text
//! δφ' =  ω0 δψ − δb_x − η_x
//! δθ' =       − δb_y − η_y + c·δω0E        (c = 1 when SPS is denied, else 0)
//! δψ' = −ω0 δφ − δb_z − η_z
//! b'  = η_b                                 (random walk, q_b)
//! ω0E'' = −ω0² ω0E + η_w                    φ_E'' = −(2ω0)² φ_E + η_e,  θ_E'' likewise
//! ```
//!
//! With SPS the orbit frame (and so the pitch orbit rate) comes from SPS (paper §2.6), so the
//! kinematics do not involve ω0E (c = 0); the ω0E oscillator is then updated by the SPS-derived
//! variation h/r² − ω0 as a pseudo-measurement, so that it carries the variation through an SPS
//! outage. When SPS is denied the orbit frame is propagated at ω0 + ω̂0E and c = 1: the ES pitch
//! measurement observes ω0E through the kinematics.
//!
//! ## Discretisation
//!
//! [`model::transition`] is the exact `Φ = exp(A Δt)` of this block structure in closed form
//! (rotation of (φ, ψ) by ω0Δt, its integral for the drift input, exact oscillator steps, and the
//! exact integral of ω0E into θ). [`model::process_noise`] is the Van Loan integral
//! `Q = ∫ Φ(s) G Qc Gᵀ Φ(s)ᵀ ds` truncated after the Δt³ term
//! (`Qc Δt + (A Qc + Qc Aᵀ) Δt²/2 + A Qc Aᵀ Δt³/3`), exact for the attitude/drift random-walk
//! pair and accurate to O((ω0Δt)) relative elsewhere (ω0Δt ≈ 3e-4 at 4 Hz).
//! Tests: `val_scipy_expm_transition` (Φ vs scipy expm to 1e-12), `val_scipy_van_loan_q`.
//!
//! ## Update
//!
//! Sequential scalar updates in Joseph form `P⁺ = (I − k h)P(I − k h)ᵀ + k r kᵀ`, evaluated on
//! one triangle and mirrored (the propagation likewise), so P stays exactly symmetric and
//! positive-definite under round-off
//! (measurement noises are independent per axis, so sequential scalar updates equal the batch
//! update). Each sensor's sample is gated on its NIS (χ², 2 dof) before fusion, and the NIS is
//! published. Test: `val_filterpy_linear_kf` (the generic update against filterpy to 1e-9).
//!
//! ## Options beyond the paper
//!
//! [`augment`] appends optional error states (earth-sensor Gauss–Markov and 1ω0 terms) and
//! Schmidt consider states (earth- and sun-sensor biases), each off by default; with every option
//! off this filter is the paper's 12 states on their own code path.
//!
//! References: the paper §3; Markley & Crassidis 2014 ch. 6 (error-state attitude, Joseph form);
//! Bar-Shalom et al. 2001 §5.4 (NIS/NEES); Van Loan 1978 (discretisation).

pub mod augment;
pub mod filter;
pub mod linear;
pub mod model;
pub mod observability;

pub use augment::AugmentParams;
pub use filter::{AttitudeFilter, FilterParams};

/// State layout, declared once. Angles rad, rates rad/s.
pub mod idx {
    use core::ops::Range;
    /// Attitude error (roll, pitch, yaw), rad — error state, reset after each update.
    pub const ATT: Range<usize> = 0..3;
    /// Residual gyro drift (body x, y, z), rad/s.
    pub const DRIFT: Range<usize> = 3..6;
    /// Pitch orbit-rate variation ω0E (rad/s) and its rate (rad/s²): oscillator at ω0.
    pub const OMEGA0E: Range<usize> = 6..8;
    /// ES roll systematic error φ_E (rad) and its rate: oscillator at 2ω0.
    pub const ES_ROLL: Range<usize> = 8..10;
    /// ES pitch systematic error θ_E (rad) and its rate: oscillator at 2ω0.
    pub const ES_PITCH: Range<usize> = 10..12;
    /// Number of states.
    pub const N: usize = 12;
    /// Names of the states, for telemetry columns.
    pub const NAMES: [&str; N] = [
        "att_roll_rad",
        "att_pitch_rad",
        "att_yaw_rad",
        "drift_x_rad_s",
        "drift_y_rad_s",
        "drift_z_rad_s",
        "omega0e_rad_s",
        "omega0e_dot_rad_s2",
        "es_roll_sys_rad",
        "es_roll_sys_dot_rad_s",
        "es_pitch_sys_rad",
        "es_pitch_sys_dot_rad_s",
    ];
}

/// 12-vector.
pub type Vec12 = nalgebra::SVector<f64, { idx::N }>;
/// 12×12 matrix.
pub type Mat12 = nalgebra::SMatrix<f64, { idx::N }, { idx::N }>;
