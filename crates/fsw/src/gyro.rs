//! # Gyro data processing (paper §2.4)
//!
//! Turns one [`GyroPacket`] (incremental-angle counts of the three gyro
//! channels over one sync interval) into the body-axis incremental angle
//! over that interval, with the uplinked calibration.
//!
//! **Inputs:** `GyroPacket.delta_counts` (counts, gyro axes), the uplinked
//! [`GyroProcessingParams`]. **Output:** [`GyroIncrement`]: Δθ in body axes
//! (rad) over the interval, plus the channel saturation flags passed through.
//!
//! ## Equations
//!
//! Measurement model the correction inverts (what the calibration means):
//! the gyro input axes are the rows of `G` (body → gyro channels, not
//! necessarily orthonormal), channel `i` has scale-factor error `s_i` and
//! fixed drift `b_i`:
//!
//! ```text
//! Δθ_g,i = (1 + s_i) (G Δθ_b)_i + b_i Δt          (+ noise, quantisation)
//! ```
//!
//! The uplinked misalignment matrix `M` is defined by `C_body_from_gyro = I + M
//! = G⁻¹` (small, `|M_ij| ≪ 1`). The processing is, step by step:
//!
//! ```text
//! Δθ_raw   = counts · count_rad                       (gyro axes)
//! (1) Δθ_d = Δθ_raw − b_comp Δt                       drift compensation, gyro frame
//! (2) Δθ_s,i = Δθ_d,i / (1 + s_i)                     scale-factor correction, per axis
//! (3) Δθ_b = (I + M) Δθ_s                             misalignment correction → body axes
//! ```
//!
//! Steps (2)–(3) are pre-multiplied once in [`GyroProcessor::new`] into
//! `A = (I + M) diag(1/(1+s))`, so a cycle costs one 3×3 product. The
//! correction is exact (not first-order) for the model above, so a first-order
//! calibration `G ≈ I − M` only enters through the uplinked values.
//!
//! Mapping from a truth model written as `ω_g = (I + S + M_t) ω_b` (S
//! diagonal scale, M_t off-diagonal misalignment): `diag(1+s) G = I + S + M_t`,
//! so `s = diag(S)` and `I + M = (I + S + M_t)⁻¹ diag(1+s)` (to first order
//! `M ≈ −M_t`).
//!
//! ## Assumptions / limitations
//! * Drift compensation uses the nominal interval `interval_s` (the packet
//!   carries no interval length); use [`GyroProcessor::process_dt`] if a
//!   different interval must be used (e.g. after a missed packet).
//! * Saturated channels are processed as they are; the flags are passed on
//!   for the caller (filter) to decide.
//! * No `g`-sensitive drift, no temperature model.
//!
//! **Verified by** `tests/val_fsw_frontend.rs`:
//! `val_independent_forward_gyro_calibration_roundtrip`,
//! `val_independent_forward_gyro_counts_roundtrip`,
//! `val_closed_form_gyro_pure_drift_and_scale`, `gyro_params_validation`.

use crate::FswConfigError;
use nadir_geometry::{consts, Mat3, Vec3};
use nadir_interfaces::GyroPacket;

/// Uplinked gyro-processing parameters (SI). Axes are gyro channel axes
/// unless said otherwise.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GyroProcessingParams {
    /// Angle per count (one quantisation step), rad. Table 1: 6.25e-5 deg.
    pub count_rad: f64,
    /// Nominal sync interval, s (Table 1: 32.768 ms).
    pub interval_s: f64,
    /// Uplinked fixed drift to compensate, gyro axes, rad/s.
    pub drift_comp_rad_s: [f64; 3],
    /// Uplinked scale-factor error per channel, dimensionless (e.g. 100e-6).
    pub scale_factor: [f64; 3],
    /// Uplinked misalignment `M`, row-major: `C_body_from_gyro = I + M`.
    pub misalignment: [[f64; 3]; 3],
    /// The six-channel layout's redundancy management (off: three body-axis channels).
    pub redundancy: crate::gyro_redundancy::RedundancyParams,
}

impl Default for GyroProcessingParams {
    /// Table 1 gyro (6.25e-5 deg per count, 32.768 ms) with no uplinked
    /// corrections.
    fn default() -> Self {
        Self {
            count_rad: 6.25e-5 * consts::RAD_PER_DEG,
            interval_s: 0.032_768,
            drift_comp_rad_s: [0.0; 3],
            scale_factor: [0.0; 3],
            misalignment: [[0.0; 3]; 3],
            redundancy: crate::gyro_redundancy::RedundancyParams::default(),
        }
    }
}

const DRIFT_NAMES: [&str; 3] = [
    "gyro.drift_comp_rad_s[0]",
    "gyro.drift_comp_rad_s[1]",
    "gyro.drift_comp_rad_s[2]",
];
const SCALE_NAMES: [&str; 3] = [
    "gyro.scale_factor[0]",
    "gyro.scale_factor[1]",
    "gyro.scale_factor[2]",
];
const MIS_NAMES: [[&str; 3]; 3] = [
    [
        "gyro.misalignment[0][0]",
        "gyro.misalignment[0][1]",
        "gyro.misalignment[0][2]",
    ],
    [
        "gyro.misalignment[1][0]",
        "gyro.misalignment[1][1]",
        "gyro.misalignment[1][2]",
    ],
    [
        "gyro.misalignment[2][0]",
        "gyro.misalignment[2][1]",
        "gyro.misalignment[2][2]",
    ],
];

/// Largest accepted |drift| to compensate, rad/s (≈ 2000 deg/h).
pub const MAX_DRIFT_COMP_RAD_S: f64 = 1.0e-2;
/// Largest accepted |scale-factor error| (10 %).
pub const MAX_SCALE_FACTOR: f64 = 0.1;
/// Largest accepted |misalignment element| (0.1 rad). With all |M_ij| below
/// it, ‖M‖₂ ≤ 0.3 < 1, so `I + M` is always invertible.
pub const MAX_MISALIGNMENT: f64 = 0.1;

impl GyroProcessingParams {
    /// Check every field; the error names the field, its value and the range.
    pub fn validate(&self) -> Result<(), FswConfigError> {
        FswConfigError::check(
            "gyro.count_rad",
            self.count_rad,
            self.count_rad > 0.0 && self.count_rad <= 1.0e-2,
            "(0, 1e-2] rad",
        )?;
        FswConfigError::check(
            "gyro.interval_s",
            self.interval_s,
            self.interval_s > 0.0 && self.interval_s <= 10.0,
            "(0, 10] s",
        )?;
        for (i, (&b, &s)) in self
            .drift_comp_rad_s
            .iter()
            .zip(self.scale_factor.iter())
            .enumerate()
        {
            FswConfigError::check(
                DRIFT_NAMES[i],
                b,
                libm::fabs(b) <= MAX_DRIFT_COMP_RAD_S,
                "|b| <= 1e-2 rad/s",
            )?;
            FswConfigError::check(
                SCALE_NAMES[i],
                s,
                libm::fabs(s) <= MAX_SCALE_FACTOR,
                "|s| <= 0.1",
            )?;
        }
        for (row, names) in self.misalignment.iter().zip(MIS_NAMES.iter()) {
            for (&m, &name) in row.iter().zip(names.iter()) {
                FswConfigError::check(
                    name,
                    m,
                    libm::fabs(m) <= MAX_MISALIGNMENT,
                    "|M_ij| <= 0.1 rad",
                )?;
            }
        }
        Ok(())
    }
}

/// One processed gyro interval.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GyroIncrement {
    /// End of the interval (copied from the packet), ns.
    pub t_ns: i64,
    /// Body-axis incremental angle over the interval, rad
    /// (body w.r.t. inertial space).
    pub delta_theta_body_rad: Vec3,
    /// Per-channel saturation flags (copied from the packet).
    pub saturated_axes: [bool; 3],
    /// Any channel saturated.
    pub saturated: bool,
}

/// Gyro processor with the calibration pre-multiplied.
#[derive(Clone, Copy, Debug)]
pub struct GyroProcessor {
    params: GyroProcessingParams,
    /// `A = (I + M) diag(1/(1+s))`: gyro (drift-compensated) → body.
    a_body_from_gyro: Mat3,
    /// Drift compensation per nominal interval, gyro axes, rad.
    drift_per_interval_rad: Vec3,
    /// `A = I` and no drift compensation (no calibration uplinked, as in the paper's run):
    /// [`GyroProcessor::process`] is then `counts · count_rad`, bit for bit the same as the
    /// product (finite angles that are never −0: each component is `1·x_i` plus signed zeros;
    /// test `identity_calibration_matches_product`), without the 3×3 product (~20 instructions
    /// per cycle).
    identity: bool,
}

impl GyroProcessor {
    /// Build the processor; validates the parameters.
    pub fn new(params: GyroProcessingParams) -> Result<Self, FswConfigError> {
        params.validate()?;
        let m = &params.misalignment;
        let i_plus_m = Mat3::new(
            1.0 + m[0][0],
            m[0][1],
            m[0][2],
            m[1][0],
            1.0 + m[1][1],
            m[1][2],
            m[2][0],
            m[2][1],
            1.0 + m[2][2],
        );
        let s = &params.scale_factor;
        let inv_scale = Mat3::from_diagonal(&Vec3::new(
            1.0 / (1.0 + s[0]),
            1.0 / (1.0 + s[1]),
            1.0 / (1.0 + s[2]),
        ));
        let b = Vec3::from(params.drift_comp_rad_s);
        let a_body_from_gyro = i_plus_m * inv_scale;
        let drift_per_interval_rad = b * params.interval_s;
        Ok(Self {
            params,
            a_body_from_gyro,
            drift_per_interval_rad,
            identity: a_body_from_gyro == Mat3::identity()
                && drift_per_interval_rad == Vec3::zeros(),
        })
    }

    /// The parameters in use.
    pub fn params(&self) -> &GyroProcessingParams {
        &self.params
    }

    /// Correction matrix `A = (I + M) diag(1/(1+s))` (drift-compensated gyro
    /// angles → body angles).
    pub fn body_from_gyro(&self) -> &Mat3 {
        &self.a_body_from_gyro
    }

    /// The body-axis increment from a raw gyro-axis one (`counts · count_rad`, or the
    /// six-channel least squares), over the nominal interval: [`Self::process`] without the
    /// packet.
    #[inline(always)]
    pub fn process_raw(&self, raw: &Vec3) -> Vec3 {
        if self.identity {
            return *raw;
        }
        self.a_body_from_gyro * (raw - self.drift_per_interval_rad)
    }

    /// Process one packet over the nominal interval `interval_s`.
    #[inline(always)]
    pub fn process(&self, pkt: &GyroPacket) -> GyroIncrement {
        self.finish(pkt, self.process_raw(&self.raw_angle_rad(pkt)))
    }

    /// Process one packet whose interval length is `dt_s` (drift compensation
    /// `b·dt_s`). A non-finite `dt_s` falls back to the nominal interval.
    #[inline]
    pub fn process_dt(&self, pkt: &GyroPacket, dt_s: f64) -> GyroIncrement {
        let dt = if dt_s.is_finite() {
            dt_s
        } else {
            self.params.interval_s
        };
        let raw = self.raw_angle_rad(pkt);
        let b = Vec3::from(self.params.drift_comp_rad_s);
        self.finish(pkt, self.a_body_from_gyro * (raw - b * dt))
    }

    /// Correct a raw gyro-axis incremental angle (rad, already `counts ·
    /// count_rad`) over `dt_s`: steps (1)–(3) of the module docs.
    #[inline]
    pub fn correct_angle(&self, raw_gyro_rad: &Vec3, dt_s: f64) -> Vec3 {
        let b = Vec3::from(self.params.drift_comp_rad_s);
        self.a_body_from_gyro * (raw_gyro_rad - b * dt_s)
    }

    /// `counts · count_rad` per channel.
    #[inline(always)]
    pub fn raw_angle_rad(&self, pkt: &GyroPacket) -> Vec3 {
        let c = self.params.count_rad;
        Vec3::new(
            f64::from(pkt.delta_counts[0]) * c,
            f64::from(pkt.delta_counts[1]) * c,
            f64::from(pkt.delta_counts[2]) * c,
        )
    }

    #[inline(always)]
    fn finish(&self, pkt: &GyroPacket, d: Vec3) -> GyroIncrement {
        GyroIncrement {
            t_ns: pkt.t_ns,
            delta_theta_body_rad: d,
            saturated_axes: pkt.saturated,
            saturated: pkt.saturated[0] || pkt.saturated[1] || pkt.saturated[2],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identity_calibration_matches_product() {
        // Counts of every sign and size, with the identity calibration (also written with
        // signed zeros) against the general product A (raw − b Δt).
        for mis in [0.0, -0.0] {
            let p = GyroProcessingParams {
                drift_comp_rad_s: [mis; 3],
                scale_factor: [mis; 3],
                misalignment: [[mis; 3]; 3],
                ..GyroProcessingParams::default()
            };
            let g = GyroProcessor::new(p).unwrap();
            assert!(g.identity);
            let mut st = 0x2545_f491_4f6c_dd1du64;
            for k in 0..30_000 {
                crate::test_rng::next(&mut st);
                let big = [0i64, 3, 200, 70_000, 1 << 30][k % 5];
                let c = |s: u64| ((s % (2 * big as u64 + 1)) as i64 - big) as i32;
                let pkt = GyroPacket {
                    delta_counts: [c(st), c(st >> 20), c(st >> 40)],
                    ..GyroPacket::default()
                };
                let fast = g.process(&pkt).delta_theta_body_rad;
                let slow = g.a_body_from_gyro * (g.raw_angle_rad(&pkt) - g.drift_per_interval_rad);
                assert_eq!(fast.map(f64::to_bits), slow.map(f64::to_bits), "{:?}", pkt);
            }
        }
        let p = GyroProcessingParams {
            scale_factor: [1e-4, 0.0, 0.0],
            ..GyroProcessingParams::default()
        };
        assert!(!GyroProcessor::new(p).unwrap().identity);
    }
}
