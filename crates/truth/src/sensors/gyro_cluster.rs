//! # The gyro package's channel layouts
//!
//! * `"body_axes"` (the default, the paper's reading): three channels on the body axes, one
//!   [`Gyro`] triad; the bus carries [`GyroPacket`] only.
//! * `"six_channel"`: both sense axes of the three two-axis DTGs, skewed
//!   ([`nadir_interfaces::SIX_CHANNEL_AXES`]: gyro k spins along body axis k and senses the two
//!   axes at ±45° in the plane normal to it). Two triads: channels 0–2 on
//!   `FswInputs::gyro`, 3–5 on `FswInputs::gyro_redundant`, for the same interval.
//!
//! ## Equations (six channels, H the 6×3 matrix of sense axes)
//!
//! ```text
//! m_c = h_cᵀ (I + S) Δθ_true + (h_cᵀ b + δb_c) Δt + n_c      (then saturation and quantisation)
//! ```
//!
//! with S the package's scale-factor and misalignment matrix (`gyro.scale_factor_ppm`,
//! `gyro.misalignment_urad`, common to the channels), b the body-axis fixed drift
//! (`gyro.fixed_drift_deg_h`), δb_c each channel's own drift (`gyro.channel_drift_deg_h`:
//! what a parity check sees, as `H` has no component along it when δb = H x), and n_c the
//! channel's own noise stream (random drift, Farrenkopf terms), independent per channel.
//!
//! Truth logging: the body-axis drift a flight software combining all six channels by least
//! squares sees, `(HᵀH)⁻¹ Hᵀ d = ½ Hᵀ d` for the channel drifts d (`HᵀH = 2 I`).
//!
//! Assumptions: the design axes are exact (mounting errors are the package's S); the
//! channels share the sync interval and the quantum. Verified by
//! `crates/sim/tests/gyro_redundancy.rs` (the least-squares body increment against the truth's
//! ∫ω dt; the channel noise streams are independent).

use super::gyro::{Gyro, GyroConfig, SensorConfigError, TriadStreams};
use crate::rng::RngStreams;
use crate::{Mat3, TruthSnapshot, Vec3};
use nadir_interfaces::{GyroPacket, SIX_CHANNEL_AXES};

/// The gyro package: three body-axis channels, or six skewed ones.
#[derive(Clone, Debug)]
pub struct GyroCluster {
    /// Channels 0–2 (the body axes in the three-channel layout).
    a: Gyro,
    /// Channels 3–5 of the six-channel layout.
    b: Option<Gyro>,
}

/// The rows `rows` of [`SIX_CHANNEL_AXES`] as a matrix.
fn rows(rows: [usize; 3]) -> Mat3 {
    let r = |i: usize| SIX_CHANNEL_AXES[i];
    let (a, b, c) = (r(rows[0]), r(rows[1]), r(rows[2]));
    Mat3::new(a[0], a[1], a[2], b[0], b[1], b[2], c[0], c[1], c[2])
}

impl GyroCluster {
    /// Three channels on the body axes.
    pub fn body_axes(cfg: GyroConfig, streams: &RngStreams) -> Result<Self, SensorConfigError> {
        Ok(Self {
            a: Gyro::new(cfg, streams)?,
            b: None,
        })
    }

    /// Six skewed channels; `cfg.fixed_drift_rad_s` is the body-axis drift b, and
    /// `channel_drift_rad_s` each channel's own δb_c.
    pub fn six_channel(
        cfg: GyroConfig,
        channel_drift_rad_s: [f64; 6],
        streams: &RngStreams,
    ) -> Result<Self, SensorConfigError> {
        let b = Vec3::from(cfg.fixed_drift_rad_s);
        let triad = |ch: [usize; 3], names: TriadStreams| {
            let h = rows(ch);
            let d = h * b;
            let mut c = cfg;
            c.fixed_drift_rad_s = [
                d.x + channel_drift_rad_s[ch[0]],
                d.y + channel_drift_rad_s[ch[1]],
                d.z + channel_drift_rad_s[ch[2]],
            ];
            Gyro::triad(c, streams, &h, names)
        };
        Ok(Self {
            a: triad([0, 1, 2], TriadStreams::BODY_AXES)?,
            b: Some(triad([3, 4, 5], TriadStreams::REDUNDANT)?),
        })
    }

    /// The configuration of channels 0–2 (the package's, in the body-axis layout).
    pub fn config(&self) -> &GyroConfig {
        self.a.config()
    }

    /// Six channels.
    pub fn is_six_channel(&self) -> bool {
        self.b.is_some()
    }

    /// Latch `snap` as the start of the next interval.
    pub fn reset(&mut self, snap: &TruthSnapshot) {
        self.a.reset(snap);
        if let Some(b) = self.b.as_mut() {
            b.reset(snap);
        }
    }

    /// Channels 0–2's packet for the interval ending at `snap.t_ns` from the true `∫ω dt`
    /// ([`Gyro::sample_rate_integral`]).
    #[inline(always)]
    pub fn sample_rate_integral(&mut self, snap: &TruthSnapshot, dtheta_true: &Vec3) -> GyroPacket {
        self.a.sample_rate_integral(snap, dtheta_true)
    }

    /// Channels 3–5's packet for the same interval (`None` with three channels).
    #[cold]
    pub fn sample_redundant(
        &mut self,
        snap: &TruthSnapshot,
        dtheta_true: &Vec3,
    ) -> Option<GyroPacket> {
        let b = self.b.as_mut()?;
        Some(b.sample_rate_integral(snap, dtheta_true))
    }

    /// True drift rate in body axes, rad/s (for truth logging): the body-axis channels'
    /// drift, or with six channels the all-channel least-squares drift `½ Hᵀ d`.
    #[inline(always)]
    pub fn true_drift_rate_body_rad_s(&self) -> Vec3 {
        match &self.b {
            None => self.a.true_drift_rate_body_rad_s(),
            Some(b) => {
                let da = self.a.true_drift_rate_body_rad_s();
                let db = b.true_drift_rate_body_rad_s();
                (rows([0, 1, 2]).transpose() * da + rows([3, 4, 5]).transpose() * db) * 0.5
            }
        }
    }
}
