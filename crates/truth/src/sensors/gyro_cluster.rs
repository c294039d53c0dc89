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
    /// The least-squares solution vectors of the channels last asked for by
    /// [`GyroCluster::true_drift_flown`], and their mask.
    flown: (u8, [Vec3; 6]),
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
            flown: (0, [Vec3::zeros(); 6]),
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
            flown: (0, [Vec3::zeros(); 6]),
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

    /// True drift rate in body axes of the solution a flight software flies, rad/s (for truth
    /// logging): with six channels, the least-squares drift `Σ_{c∈U} s_c d_c` of the channels
    /// `used_mask` (U; the flight software's telemetry: after an isolation the channels' own
    /// drifts map differently; 0 or all six: [`Self::true_drift_rate_body_rad_s`]).
    pub fn true_drift_flown(&mut self, used_mask: u8) -> Vec3 {
        let mask = used_mask & 0b11_1111;
        let Some(b) = &self.b else {
            return self.a.true_drift_rate_body_rad_s();
        };
        if mask == 0 || mask == 0b11_1111 {
            return self.true_drift_rate_body_rad_s();
        }
        if self.flown.0 != mask {
            self.flown = (mask, solution(mask));
        }
        let (da, db) = (
            self.a.true_drift_rate_body_rad_s(),
            b.true_drift_rate_body_rad_s(),
        );
        let d = [da.x, da.y, da.z, db.x, db.y, db.z];
        let s = &self.flown.1;
        (0..6).fold(Vec3::zeros(), |acc, c| acc + s[c] * d[c])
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

/// The least-squares solution vectors `s_c = (Σ_{c∈U} h_c h_cᵀ)⁻¹ h_c` of the channels in
/// `mask` (zero outside it, and all zero if they do not span the body frame).
fn solution(mask: u8) -> [Vec3; 6] {
    let h = SIX_CHANNEL_AXES.map(Vec3::from);
    let g = (0..6)
        .filter(|c| mask & (1 << c) != 0)
        .fold(Mat3::zeros(), |g, c| g + h[c] * h[c].transpose());
    let mut s = [Vec3::zeros(); 6];
    if let Some(gi) = g.try_inverse() {
        for c in (0..6).filter(|c| mask & (1 << c) != 0) {
            s[c] = gi * h[c];
        }
    }
    s
}
