//! # Redundant gyro channels: least squares, parity, isolation
//!
//! With the six-channel layout (`gyro.layout = "six_channel"`; the design axes
//! [`nadir_interfaces::SIX_CHANNEL_AXES`], rows `h_c` of H) the flight software receives six
//! channel increments `m` (rad, counts × quantum) per cycle and needs three body-axis ones.
//! Off with the three-channel layout: this module is then never called.
//!
//! ## Equations (U: the channels in use and present this cycle)
//!
//! ```text
//! G = Σ_{c∈U} h_c h_cᵀ,   s_c = G⁻¹ h_c                    (least squares: Δθ = Σ s_c m_c)
//! r_c = m_c − h_cᵀ Δθ,    d_c = 1 − h_cᵀ s_c               (parity residual and its variance factor)
//! z_c = r_c / √d_c                                          (normalised; a fault f on channel j gives
//!                                                            r = f (I − P) e_j, so |z_j| is the largest)
//! ```
//!
//! With all six, `G = 2 I`, `d_c = ½`, and the off-diagonal terms of I − P are ±¼ or 0, so a
//! fault shows at least twice as large on its own channel as on any other: one failed channel
//! is isolable (Potter and Suman's parity-space test for redundant inertial sensors, as in
//! Sturza's "Navigation system integrity monitoring using redundant measurements").
//!
//! * **Spike exclusion** (per cycle, ≥ 2 parity dof, i.e. ≥ 5 channels): if `max |z_c|`
//!   exceeds `spike_threshold_rad`, that channel is left out of this cycle's solution and its
//!   spike count goes up.
//! * **Windowed test** (every `window_cycles` cycles): `R_c = Σ r_c` over the window; the
//!   channel with the largest `|R_c| / √d_c / (W Δt)` strikes if that rate exceeds
//!   `rate_threshold_rad_s`; `strikes_to_isolate` windows in a row isolate it, as do
//!   `spikes_to_isolate` spikes within one window. A window below the threshold clears the
//!   strikes.
//! * **Isolation** drops the channel from U for the rest of the run (the solution is
//!   re-formed from the others; no allocation). With 4 channels (1 dof) a fault is detected
//!   but not isolable: `alarm` is raised and the solution keeps the four.
//!
//! Noise floor: the windowed residual of sound channels is bounded by the quantisation
//! (each channel's accumulated error stays within half a count, so `|R_c| ≲ 1.5 q` whatever
//! W) plus the channels' own drift differences; the default threshold (10 deg/h over 64
//! cycles, 2.1 s) is 40× the quantisation floor and above a few deg/h of channel drift
//! spread. A channel error below it is a drift change that the filter's drift states absorb
//! (its effect on the body increment is at most `|s_c| = 1/√2` of it).
//!
//! Tests: the unit tests below (exact recovery of a rotation, isolation of a dead and a
//! spiking channel, no isolation from quantisation alone) and
//! `crates/sim/tests/gyro_redundancy.rs` (closed loop, each fault mode).

use crate::FswConfigError;
use nadir_geometry::{Mat3, Vec3};
use nadir_interfaces::{GyroPacket, SIX_CHANNEL_AXES};

/// Channels of the six-channel layout.
pub const N_CHANNELS: usize = 6;

/// Redundancy management parameters (SI).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RedundancyParams {
    /// The six-channel layout is fitted (a design value; false: three body-axis channels).
    pub six_channel: bool,
    /// Design sense axes (body axes, unit vectors).
    pub axes: [[f64; 3]; N_CHANNELS],
    /// Parity window, cycles.
    pub window_cycles: u32,
    /// Windowed parity rate that strikes, rad/s.
    pub rate_threshold_rad_s: f64,
    /// Windows in a row that isolate.
    pub strikes_to_isolate: u32,
    /// Normalised per-cycle parity that excludes a sample, rad.
    pub spike_threshold_rad: f64,
    /// Spikes of one channel within a window that isolate.
    pub spikes_to_isolate: u32,
    /// Fast windows per slow window (the drift-level test).
    pub slow_windows: u32,
    /// Slow-window parity rate, after its learnt bias, that strikes, rad/s.
    pub slow_threshold_rad_s: f64,
    /// Time constant of the learnt parity bias (the channels' own drift spread), s.
    pub bias_time_constant_s: f64,
    /// 1σ of each channel's own drift (beyond the body-axis drift), rad/s: what an isolation
    /// can change the body drift by, so the filter's drift covariance is opened by it.
    pub channel_drift_sigma_rad_s: f64,
}

impl Default for RedundancyParams {
    /// Off; the six-channel design axes; 64 cycles, 1 deg/h, 3 windows; 1e-5 rad (about ten
    /// Table 1 counts), 3 spikes; slow windows of 16 (33.6 s) at 0.15 deg/h with a 6000 s
    /// bias; 1 deg/h of channel drift.
    fn default() -> Self {
        Self {
            six_channel: false,
            axes: SIX_CHANNEL_AXES,
            window_cycles: 64,
            rate_threshold_rad_s: 1.0 * nadir_geometry::consts::RAD_PER_DEG / 3600.0,
            strikes_to_isolate: 3,
            spike_threshold_rad: 1.0e-5,
            spikes_to_isolate: 3,
            slow_windows: 16,
            slow_threshold_rad_s: 0.15 * nadir_geometry::consts::RAD_PER_DEG / 3600.0,
            bias_time_constant_s: 6000.0,
            channel_drift_sigma_rad_s: 1.0 * nadir_geometry::consts::RAD_PER_DEG / 3600.0,
        }
    }
}

impl RedundancyParams {
    /// Check every field, naming it.
    pub fn validate(&self) -> Result<(), FswConfigError> {
        FswConfigError::check(
            "fdir.gyro.window_cycles",
            f64::from(self.window_cycles),
            (16..=100_000).contains(&self.window_cycles),
            "16 ..= 100000 (shorter windows sit on the quantisation floor)",
        )?;
        FswConfigError::check(
            "fdir.gyro.parity_threshold_deg_h",
            self.rate_threshold_rad_s,
            self.rate_threshold_rad_s > 0.0,
            "> 0",
        )?;
        FswConfigError::check(
            "fdir.gyro.strikes",
            f64::from(self.strikes_to_isolate),
            self.strikes_to_isolate >= 1,
            ">= 1",
        )?;
        FswConfigError::check(
            "fdir.gyro.spike_threshold_deg",
            self.spike_threshold_rad,
            self.spike_threshold_rad > 0.0,
            "> 0",
        )?;
        FswConfigError::check(
            "fdir.gyro.slow_windows",
            f64::from(self.slow_windows),
            (1..=100_000).contains(&self.slow_windows),
            "1 ..= 100000",
        )?;
        FswConfigError::check(
            "fdir.gyro.slow_threshold_deg_h",
            self.slow_threshold_rad_s,
            self.slow_threshold_rad_s > 0.0,
            "> 0",
        )?;
        FswConfigError::check(
            "fdir.gyro.bias_time_constant_s",
            self.bias_time_constant_s,
            self.bias_time_constant_s > 0.0,
            "> 0",
        )?;
        FswConfigError::check(
            "fdir.gyro.channel_drift_sigma_deg_h",
            self.channel_drift_sigma_rad_s,
            self.channel_drift_sigma_rad_s >= 0.0,
            ">= 0",
        )?;
        FswConfigError::check(
            "fdir.gyro.spikes",
            f64::from(self.spikes_to_isolate),
            self.spikes_to_isolate >= 1,
            ">= 1",
        )?;
        if self.six_channel {
            for a in &self.axes {
                let n = libm::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
                FswConfigError::check("gyro.axes", n, libm::fabs(n - 1.0) < 1e-9, "unit vectors")?;
            }
            if solve(&self.axes, 0b11_1111).is_none() {
                return Err(FswConfigError {
                    field: "gyro.axes",
                    value: f64::NAN,
                    allowed: "six axes spanning the body frame",
                });
            }
        }
        Ok(())
    }
}

/// How an isolation changes the body drift the solution sees (see
/// [`RedundantGyro::drift_change`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DriftChange {
    /// By this much, rad/s (from the learnt parity bias).
    Known(Vec3),
    /// By an unknown amount of this covariance, rad²/s².
    Covariance(Mat3),
}

/// What redundancy management reports each cycle.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RedundancyStatus {
    /// Channels in use (bit c: channel c), before this cycle's spike exclusion.
    pub used_mask: u8,
    /// Channels isolated this cycle (bits).
    pub isolated_now: u8,
    /// Isolation time of each channel, ns (`None`: in use).
    pub isolated_t_ns: [Option<i64>; N_CHANNELS],
    /// A fault detected with too few channels to isolate it (1 parity dof).
    pub alarm: bool,
    /// Cycles with a spike excluded.
    pub n_spikes_excluded: u32,
    /// Windows evaluated.
    pub n_windows: u32,
    /// Largest windowed parity rate less the learnt bias seen (windows with a bias), rad/s
    /// (the nominal run's margin).
    pub max_window_rate_rad_s: f64,
    /// Largest slow-window parity rate after its learnt bias, rad/s (the same for that test).
    pub max_slow_deviation_rad_s: f64,
    /// Cycles whose channels could not be solved (fewer than 3 spanning): increment zero.
    pub n_unsolvable: u32,
}

/// The least-squares solution vectors `s_c` (zero outside `mask`) and the variance factors
/// `d_c`, or `None` if the channels in `mask` do not span the body frame.
fn solve(
    axes: &[[f64; 3]; N_CHANNELS],
    mask: u8,
) -> Option<([Vec3; N_CHANNELS], [f64; N_CHANNELS])> {
    let mut g = Mat3::zeros();
    for (c, a) in axes.iter().enumerate() {
        if mask & (1 << c) != 0 {
            let h = Vec3::from(*a);
            g += h * h.transpose();
        }
    }
    if g.determinant().abs() < 1e-6 {
        return None;
    }
    let gi = g.try_inverse()?;
    let mut s = [Vec3::zeros(); N_CHANNELS];
    let mut d = [0.0; N_CHANNELS];
    for (c, a) in axes.iter().enumerate() {
        if mask & (1 << c) != 0 {
            let h = Vec3::from(*a);
            s[c] = gi * h;
            d[c] = (1.0 - h.dot(&s[c])).max(0.0);
        }
    }
    Some((s, d))
}

/// Redundancy management state. No allocation; fixed size.
#[derive(Clone, Copy, Debug)]
pub struct RedundantGyro {
    p: RedundancyParams,
    h: [Vec3; N_CHANNELS],
    /// Channels not isolated.
    healthy: u8,
    /// The cached solution's mask, vectors and variance factors.
    mask: u8,
    s: [Vec3; N_CHANNELS],
    d: [f64; N_CHANNELS],
    /// Window sums of the residuals, cycles in the window, spikes per channel in it.
    r_acc: [f64; N_CHANNELS],
    n_acc: u32,
    spikes: [u32; N_CHANNELS],
    /// Strikes of the channel that struck last (`strike_ch`).
    strikes: u32,
    strike_ch: usize,
    /// The slow window: residual sums, cycles, the learnt bias (rate per channel, rad/s;
    /// `None` until the first window after a (re)configuration), strikes and their channel.
    slow_acc: [f64; N_CHANNELS],
    slow_n: u32,
    bias: Option<[f64; N_CHANNELS]>,
    slow_strikes: u32,
    slow_ch: usize,
    /// The body-drift change of this cycle's isolation.
    drift_change: DriftChange,
    status: RedundancyStatus,
}

impl RedundantGyro {
    /// Build from validated parameters.
    pub fn new(p: RedundancyParams) -> Result<Self, FswConfigError> {
        p.validate()?;
        let (s, d) = solve(&p.axes, 0b11_1111).unwrap_or(([Vec3::zeros(); N_CHANNELS], [0.0; 6]));
        Ok(Self {
            p,
            h: p.axes.map(Vec3::from),
            healthy: 0b11_1111,
            mask: 0b11_1111,
            s,
            d,
            r_acc: [0.0; N_CHANNELS],
            n_acc: 0,
            spikes: [0; N_CHANNELS],
            strikes: 0,
            strike_ch: 0,
            slow_acc: [0.0; N_CHANNELS],
            slow_n: 0,
            bias: None,
            slow_strikes: 0,
            slow_ch: 0,
            drift_change: DriftChange::Known(Vec3::zeros()),
            status: RedundancyStatus {
                used_mask: 0b11_1111,
                ..RedundancyStatus::default()
            },
        })
    }

    /// Whether the six-channel layout is fitted.
    pub fn on(&self) -> bool {
        self.p.six_channel
    }

    /// This cycle's status.
    pub fn status(&self) -> &RedundancyStatus {
        &self.status
    }

    /// After a cycle that isolated a channel: how the body-axis drift the new solution sees
    /// differs from the old one's. It is `Σ_c Δs_c δb_c` (`Δs_c` the change of channel c's
    /// solution vector, δb the channels' own drifts: the body-axis drift maps to itself in
    /// every solution, `ΔS H = 0`), and for the same reason `Σ_c Δs_c ρ_c` with ρ the learnt
    /// parity bias `(I − P) δb`: [`DriftChange::Known`]. Before a bias is learnt only its
    /// covariance is known, `σ² Σ_c Δs_c Δs_cᵀ` with σ the channels' drift spread:
    /// [`DriftChange::Covariance`].
    pub fn drift_change(&self) -> Option<DriftChange> {
        (self.status.isolated_now != 0).then_some(self.drift_change)
    }

    /// Re-form the cached solution for `mask` (only when it changes).
    fn use_mask(&mut self, mask: u8) -> bool {
        if mask == self.mask {
            return true;
        }
        match solve(&self.p.axes, mask) {
            Some((s, d)) => {
                (self.mask, self.s, self.d) = (mask, s, d);
                true
            }
            None => false,
        }
    }

    /// The body-axis raw increment (rad, before the uplinked calibration) from channels 0–2
    /// in `a` and 3–5 in `b` (`None`: only 0–2 arrived), each `counts · count_rad`;
    /// runs the parity tests. `t_ns`: the cycle; `dt_s`: its length.
    pub fn combine(
        &mut self,
        a: &GyroPacket,
        b: Option<&GyroPacket>,
        count_rad: f64,
        t_ns: i64,
        dt_s: f64,
    ) -> Vec3 {
        self.status.isolated_now = 0;
        let mut m = [0.0; N_CHANNELS];
        for c in 0..3 {
            m[c] = f64::from(a.delta_counts[c]) * count_rad;
        }
        let present = match b {
            Some(b) => {
                for c in 0..3 {
                    m[3 + c] = f64::from(b.delta_counts[c]) * count_rad;
                }
                0b11_1111
            }
            None => 0b00_0111,
        };
        let mask = self.healthy & present;
        self.status.used_mask = self.healthy;
        if !self.use_mask(mask) {
            self.status.n_unsolvable += 1;
            return Vec3::zeros();
        }
        let mut theta = self.solution(&m);
        let dof = mask.count_ones().saturating_sub(3);
        if dof == 0 {
            return theta;
        }
        let mut r = self.residuals(&m, &theta);
        if dof >= 2 {
            let (j, z) = self.largest(&r, |c, v| v / libm::sqrt(self.d[c]));
            if z > self.p.spike_threshold_rad && self.use_mask(mask & !(1 << j)) {
                theta = self.solution(&m);
                r = self.residuals(&m, &theta);
                self.use_mask(mask);
                self.spikes[j] += 1;
                self.status.n_spikes_excluded += 1;
                r[j] = 0.0;
            }
        }
        for (acc, v) in self.r_acc.iter_mut().zip(&r) {
            *acc += v;
        }
        self.n_acc += 1;
        if self.n_acc >= self.p.window_cycles {
            self.end_window(t_ns, dt_s, dof);
        }
        theta
    }

    #[inline]
    fn solution(&self, m: &[f64; N_CHANNELS]) -> Vec3 {
        let mut t = Vec3::zeros();
        for c in 0..N_CHANNELS {
            if self.mask & (1 << c) != 0 {
                t += self.s[c] * m[c];
            }
        }
        t
    }

    #[inline]
    fn residuals(&self, m: &[f64; N_CHANNELS], theta: &Vec3) -> [f64; N_CHANNELS] {
        let mut r = [0.0; N_CHANNELS];
        for c in 0..N_CHANNELS {
            if self.mask & (1 << c) != 0 {
                r[c] = m[c] - self.h[c].dot(theta);
            }
        }
        r
    }

    /// The channel in use with the largest `|norm(c, r_c)|`, and that value.
    fn largest(&self, r: &[f64; N_CHANNELS], norm: impl Fn(usize, f64) -> f64) -> (usize, f64) {
        let mut best = (0, 0.0);
        for c in 0..N_CHANNELS {
            if self.mask & (1 << c) != 0 && self.d[c] > 1e-12 {
                let v = norm(c, r[c].abs());
                if v > best.1 {
                    best = (c, v);
                }
            }
        }
        best
    }

    /// The windowed test; resets the window.
    fn end_window(&mut self, t_ns: i64, dt_s: f64, dof: u32) {
        let span = f64::from(self.n_acc) * dt_s;
        // The window's rates less the learnt parity bias (the channels' own drift spread):
        // until one is learnt the window cannot strike (a spread of a few deg/h would), and a
        // fault then shows through the spike test or after the first slow window.
        let mut dev = [0.0; N_CHANNELS];
        for c in 0..N_CHANNELS {
            dev[c] = self.r_acc[c] / span - self.bias.map_or(0.0, |b| b[c]);
        }
        let (j, rate) = self.largest(&dev, |c, v| v / libm::sqrt(self.d[c]));
        self.status.n_windows += 1;
        if self.bias.is_some() {
            self.status.max_window_rate_rad_s = self.status.max_window_rate_rad_s.max(rate);
        }
        if rate > self.p.rate_threshold_rad_s && self.bias.is_some() {
            self.strikes = if j == self.strike_ch {
                self.strikes + 1
            } else {
                1
            };
            self.strike_ch = j;
        } else {
            self.strikes = 0;
            self.status.alarm = false;
        }
        // The channel with the most excluded spikes (a fault larger than the spike threshold
        // is excluded every cycle, so its residual never reaches the window sums).
        let (k, n_spikes) = (0..N_CHANNELS).fold((0, 0), |b, c| {
            if self.spikes[c] > b.1 {
                (c, self.spikes[c])
            } else {
                b
            }
        });
        let culprit = if n_spikes >= self.p.spikes_to_isolate {
            Some(k)
        } else {
            (self.strikes >= self.p.strikes_to_isolate).then_some(j)
        };
        let culprit = culprit.or_else(|| self.slow_window(dt_s));
        if let Some(c) = culprit {
            if dof >= 2 {
                self.isolate(c, t_ns);
            } else {
                self.status.alarm = true;
            }
        }
        self.r_acc = [0.0; N_CHANNELS];
        self.spikes = [0; N_CHANNELS];
        self.n_acc = 0;
    }

    /// Add the fast window to the slow one; at its end, the drift-level test against the
    /// learnt bias. Returns the channel to isolate, if any.
    fn slow_window(&mut self, dt_s: f64) -> Option<usize> {
        for (s, r) in self.slow_acc.iter_mut().zip(&self.r_acc) {
            *s += r;
        }
        self.slow_n += self.n_acc;
        if self.slow_n < self.p.slow_windows * self.p.window_cycles {
            return None;
        }
        let span = f64::from(self.slow_n) * dt_s;
        let rho = self.slow_acc.map(|v| v / span);
        (self.slow_acc, self.slow_n) = ([0.0; N_CHANNELS], 0);
        let Some(mut bias) = self.bias else {
            self.bias = Some(rho);
            return None;
        };
        let mut dev = [0.0; N_CHANNELS];
        for c in 0..N_CHANNELS {
            dev[c] = rho[c] - bias[c];
        }
        let (j, z) = self.largest(&dev, |c, v| v / libm::sqrt(self.d[c]));
        self.status.max_slow_deviation_rad_s = self.status.max_slow_deviation_rad_s.max(z);
        if z <= self.p.slow_threshold_rad_s {
            self.slow_strikes = 0;
            let g = (span / self.p.bias_time_constant_s).min(1.0);
            for (b, d) in bias.iter_mut().zip(&dev) {
                *b += g * d;
            }
            self.bias = Some(bias);
            return None;
        }
        self.slow_strikes = if j == self.slow_ch {
            self.slow_strikes + 1
        } else {
            1
        };
        self.slow_ch = j;
        (self.slow_strikes >= self.p.strikes_to_isolate).then_some(j)
    }

    fn isolate(&mut self, j: usize, t_ns: i64) {
        let (old, old_mask) = (self.s, self.mask);
        self.healthy &= !(1 << j);
        let mut shift = Vec3::zeros();
        let mut cov = Mat3::zeros();
        if self.use_mask(old_mask & self.healthy) {
            let var = self.p.channel_drift_sigma_rad_s * self.p.channel_drift_sigma_rad_s;
            for (c, (n, o)) in self.s.iter().zip(&old).enumerate() {
                let ds = n - o;
                cov += ds * ds.transpose() * var;
                if let Some(b) = &self.bias {
                    shift += ds * b[c];
                }
            }
        }
        self.drift_change = match self.bias {
            Some(_) => DriftChange::Known(shift),
            None => DriftChange::Covariance(cov),
        };
        self.strikes = 0;
        // A new solution has a new parity projector: the slow test learns its bias again.
        (self.slow_acc, self.slow_n, self.bias, self.slow_strikes) =
            ([0.0; N_CHANNELS], 0, None, 0);
        self.status.isolated_now |= 1 << j;
        self.status.isolated_t_ns[j] = Some(t_ns);
        self.status.used_mask = self.healthy;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const Q: f64 = 6.25e-5 * core::f64::consts::PI / 180.0;
    const DT: f64 = 0.032768;

    /// Quantised channel counts of a constant body rate, with per-channel residuals.
    struct Sensor {
        res: [f64; 6],
    }
    impl Sensor {
        fn counts(&mut self, w: Vec3) -> (GyroPacket, GyroPacket) {
            let mut c = [0i32; 6];
            for (k, a) in SIX_CHANNEL_AXES.iter().enumerate() {
                let x = self.res[k] + Vec3::from(*a).dot(&w) * DT;
                let n = (x / Q).round();
                self.res[k] = x - n * Q;
                c[k] = n as i32;
            }
            let p = |o: usize| GyroPacket {
                t_ns: 0,
                delta_counts: [c[o], c[o + 1], c[o + 2]],
                saturated: [false; 3],
            };
            (p(0), p(3))
        }
    }

    fn on() -> RedundantGyro {
        RedundantGyro::new(RedundancyParams {
            six_channel: true,
            ..RedundancyParams::default()
        })
        .unwrap()
    }

    const W: Vec3 = Vec3::new(1e-5, -1.1e-3, 2e-5);

    #[test]
    fn all_six_recover_the_body_increment_to_the_quantum() {
        let mut g = on();
        let mut s = Sensor { res: [0.0; 6] };
        let mut sum = Vec3::zeros();
        let n = 10_000;
        for k in 0..n {
            let (a, b) = s.counts(W);
            sum += g.combine(&a, Some(&b), Q, k, DT);
        }
        // The sum's error stays within the quantum (the channels' residuals are bounded).
        assert!((sum - W * (n as f64 * DT)).norm() < 2.0 * Q);
        assert_eq!(g.status().isolated_t_ns, [None; 6]);
        assert_eq!(g.status().n_spikes_excluded, 0);
        // Quantisation alone stays well below the threshold (about 0.15 deg/h against 1).
        assert!(g.status().max_window_rate_rad_s < 0.25 * g.p.rate_threshold_rad_s);
    }

    #[test]
    fn a_dead_channel_is_isolated_and_the_others_carry_on() {
        let mut g = on();
        let mut s = Sensor { res: [0.0; 6] };
        let mut sum = Vec3::zeros();
        for k in 0..2000 {
            let (mut a, b) = s.counts(W);
            if k >= 100 {
                a.delta_counts[0] = 0; // channel 0 senses pitch: it should read ~17 counts
            }
            sum += g.combine(&a, Some(&b), Q, k, DT);
        }
        let t = g.status().isolated_t_ns;
        assert!(
            t[0].is_some() && t[1..].iter().all(Option::is_none),
            "{t:?}"
        );
        assert!(t[0].unwrap() < 100 + 4 * 64, "{t:?}");
        // Before isolation the dead channel biased the solution; afterwards it is exact again:
        // the error is what the ≤ 4 windows accumulated.
        let err = (sum - W * (2000.0 * DT)).norm();
        assert!(err < 4.0 * 64.0 * 1.1e-3 * DT, "{err:e}");
    }

    #[test]
    fn spikes_are_excluded_then_the_channel_isolated() {
        let mut g = on();
        let mut s = Sensor { res: [0.0; 6] };
        let mut sum = Vec3::zeros();
        for k in 0..3000 {
            let (a, mut b) = s.counts(W);
            if k % 10 == 5 {
                b.delta_counts[1] += 200; // channel 4
            }
            sum += g.combine(&a, Some(&b), Q, k, DT);
        }
        assert!(g.status().isolated_t_ns[4].is_some());
        assert!(g.status().n_spikes_excluded >= 3);
        // No spike ever reached the solution.
        assert!((sum - W * (3000.0 * DT)).norm() < 3.0 * Q);
    }

    #[test]
    fn without_the_redundant_packet_the_three_primary_channels_solve() {
        let mut g = on();
        let mut s = Sensor { res: [0.0; 6] };
        let (a, _) = s.counts(W);
        let t = g.combine(&a, None, Q, 0, DT);
        assert!((t - W * DT).norm() < 3.0 * Q);
    }
}
