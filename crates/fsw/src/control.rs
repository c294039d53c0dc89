//! # Controller and modes
//!
//! **Control law** (body axes, per axis PD on the attitude w.r.t. the orbit frame, plus
//! gyroscopic compensation of the wheel momentum):
//!
//! ```text
//! τ_body = −K_p ⊙ α_ctrl − K_d ⊙ ω̃_bo + ω̂_b × (A h_w)        (wanted torque on the body)
//! τ_w    = −A⁺ τ_body                                           (wheel torques; the body feels −A τ_w)
//! ```
//!
//! where α_ctrl is the attitude the active mode provides, ω̃_bo the body rate w.r.t. the orbit
//! frame from the corrected gyro increments minus the orbit rate, low-passed with time constant
//! `rate_filter_tau_s`, A the wheel spin axes (3×n) and A⁺ its pseudo-inverse. Gains follow from
//! the inertia and a closed-loop natural frequency ω_n and damping ζ: K_p = I ω_n², K_d = 2ζω_n I.
//! **Saturation**: if any wheel torque exceeds its limit the whole vector is scaled down (the
//! direction of the torque is kept); a wheel at its momentum limit is not driven further
//! outwards, and the telemetry flags it.
//!
//! **Modes** (paper §4): until `filter_in_loop_after_s` the controller uses direct sensor
//! attitude — ES roll and pitch, and a gyro-propagated yaw reset by each DSS sample; after that
//! the Kalman filter estimate. At the switch the difference between the two attitudes is
//! frozen and faded out with a smoothstep over `handover_blend_s`, so the pointing error decays
//! monotonically from its pre-switch value with no rate step (test: the runner's
//! `handover_is_monotonic` end-to-end check).
//!
//! **Wheel-failure reconfiguration** (4 wheels only; [`WheelMonitor`]): from the tachometers
//! alone, each wheel's measured momentum change over a window of [`MONITOR_WINDOW_CYCLES`]
//! cycles, `M_w = h_w(end) − h_w(start)`, is compared with what the commands asked for,
//! `E_w = Σ τ_w,k−1 Δt` (the command latched over each interval). A window with
//! `|E_w| > MONITOR_MIN_EXPECTED_NMS` and `|M_w − E_w| > ½ |E_w|` is a strike, one with
//! `|M_w − E_w| ≤ ½ |E_w|` clears the strikes, a window without excitation changes nothing;
//! [`MONITOR_STRIKES`] strikes in a row declare the wheel failed: the flag is raised
//! (telemetry `wheel_failed`) and A⁺ is re-formed from the other three (A₃⁻¹, the failed
//! wheel's row zero), once; the failed wheel's momentum stays in the gyroscopic term (its
//! tachometer still reads it). Healthy wheels give M = E up to the torque-scale error
//! (≤ 10 %) and the tachometer quantum. Off with 3 wheels (nothing to reconfigure to).
//!
//! Assumptions: rigid body, principal inertia known to the flight software, wheels aligned with
//! the body axes by default (any 3 or 4 axes supported through A⁺).
//! Tests: `control_torque_sign_restores_attitude`, `control_saturation_keeps_direction`,
//! `a_wheel_that_does_not_follow_its_command_is_dropped_from_the_distribution`,
//! `healthy_wheels_are_never_declared_failed`.

use crate::FswConfigError;
use nadir_geometry::{Mat3, Vec3};

/// Controller and mode parameters (SI).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlParams {
    /// Time after which the filter goes in the loop, s (paper: 30 000 s).
    pub filter_in_loop_after_s: f64,
    /// Linear blend from the direct-sensor attitude to the filter's, s.
    pub handover_blend_s: f64,
    /// Principal inertia (x roll, y pitch, z yaw), kg m².
    pub inertia_kg_m2: [f64; 3],
    /// Closed-loop natural frequency, rad/s.
    pub natural_freq_rad_s: f64,
    /// Closed-loop damping ratio.
    pub damping: f64,
    /// Low-pass time constant of the rate feedback, s (0 = none).
    pub rate_filter_tau_s: f64,
    /// Number of wheels (3 or 4).
    pub n_wheels: usize,
    /// Wheel spin axes in body axes (first `n_wheels` used).
    pub wheel_axes_body: [[f64; 3]; 4],
    /// Wheel torque limit, N m.
    pub wheel_torque_max_nm: f64,
    /// Wheel momentum limit, N m s.
    pub wheel_h_max_nms: f64,
    /// Use the SPS-derived orbit frame and orbit rate (the paper's scheme). When false the
    /// orbit frame is propagated at the mean orbit rate ω0 from the first fix on (the earlier
    /// IRS scheme the paper compares against).
    pub orbit_rate_compensation: bool,
    /// In direct-sensor mode, correct the gyro yaw propagation with the (background) filter's
    /// drift estimate as well as the uplinked compensation.
    pub direct_mode_uses_filter_drift: bool,
}

impl ControlParams {
    /// Table 1: inertia 1419/1025/1920 kg m², 3 wheels on the body axes, 0.05 N m, 5 N m s;
    /// ω_n = 0.05 rad/s, ζ = 0.9; filter in the loop from 30 000 s.
    pub fn table1() -> Self {
        ControlParams {
            filter_in_loop_after_s: 30_000.0,
            handover_blend_s: 1000.0,
            inertia_kg_m2: [1419.0, 1025.0, 1920.0],
            natural_freq_rad_s: 0.05,
            damping: 0.9,
            rate_filter_tau_s: 0.5,
            n_wheels: 3,
            wheel_axes_body: [
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [0.0, 0.0, 1.0],
                [0.0, 0.0, 0.0],
            ],
            wheel_torque_max_nm: 0.05,
            wheel_h_max_nms: 5.0,
            orbit_rate_compensation: true,
            direct_mode_uses_filter_drift: true,
        }
    }

    /// Check every parameter, naming the first bad one.
    pub fn validate(&self) -> Result<(), FswConfigError> {
        let chk = |field: &'static str, v: f64, ok: bool, allowed: &'static str| {
            if ok && v.is_finite() {
                Ok(())
            } else {
                Err(FswConfigError {
                    field,
                    value: v,
                    allowed,
                })
            }
        };
        chk(
            "control.filter_in_loop_after_s",
            self.filter_in_loop_after_s,
            self.filter_in_loop_after_s >= 0.0,
            ">= 0 s",
        )?;
        chk(
            "control.handover_blend_s",
            self.handover_blend_s,
            self.handover_blend_s >= 0.0,
            ">= 0 s",
        )?;
        for v in self.inertia_kg_m2 {
            chk("control.inertia_kg_m2", v, v > 0.0, "> 0 kg m^2")?;
        }
        chk(
            "control.natural_freq_rad_s",
            self.natural_freq_rad_s,
            self.natural_freq_rad_s > 0.0 && self.natural_freq_rad_s < 5.0,
            "(0, 5) rad/s",
        )?;
        chk(
            "control.damping",
            self.damping,
            self.damping > 0.0 && self.damping <= 5.0,
            "(0, 5]",
        )?;
        chk(
            "control.rate_filter_tau_s",
            self.rate_filter_tau_s,
            self.rate_filter_tau_s >= 0.0,
            ">= 0 s",
        )?;
        chk(
            "control.n_wheels",
            self.n_wheels as f64,
            self.n_wheels == 3 || self.n_wheels == 4,
            "3 or 4",
        )?;
        chk(
            "control.wheel_torque_max_nm",
            self.wheel_torque_max_nm,
            self.wheel_torque_max_nm > 0.0,
            "> 0 N m",
        )?;
        chk(
            "control.wheel_h_max_nms",
            self.wheel_h_max_nms,
            self.wheel_h_max_nms > 0.0,
            "> 0 N m s",
        )?;
        let a = self.axes_matrix();
        let g = a * a.transpose();
        chk(
            "control.wheel_axes_body",
            g.determinant(),
            g.determinant() > 1e-6,
            "spin axes must span 3-D",
        )?;
        Ok(())
    }

    fn axes_matrix(&self) -> nalgebra::SMatrix<f64, 3, 4> {
        let mut a = nalgebra::SMatrix::<f64, 3, 4>::zeros();
        for w in 0..self.n_wheels.min(4) {
            let ax = Vec3::from(self.wheel_axes_body[w]);
            let n = ax.norm();
            let ax = if n > 0.0 { ax / n } else { ax };
            for i in 0..3 {
                a[(i, w)] = ax[i];
            }
        }
        a
    }
}

/// The PD controller with wheel distribution. Fixed size.
#[derive(Clone, Copy, Debug)]
pub struct Controller {
    params: ControlParams,
    kp: Vec3,
    kd: Vec3,
    /// Spin axis of wheel w (zero for w ≥ n_wheels).
    axes: [[f64; 3]; 4],
    /// Row w of A⁺ (zero for w ≥ n_wheels).
    pinv: [[f64; 3]; 4],
    rate_lp: Vec3,
    rate_lp_init: bool,
    /// Low-pass gain `dt/(τ + dt)` for the last `dt` seen (recomputed when `dt` changes).
    lp_dt: f64,
    lp_gain: f64,
    /// Three wheels on the body axes (A = A⁺ = I exactly): the distribution is a sign flip.
    body_axes_wheels: bool,
    /// Tachometer-based wheel-failure monitor (4 wheels only).
    monitor: WheelMonitor,
}

/// Cycles per window of the wheel monitor (33.6 s at 32.768 ms).
pub const MONITOR_WINDOW_CYCLES: u32 = 1024;
/// Consecutive failing windows that declare a wheel failed (≈ 100 s).
pub const MONITOR_STRIKES: u8 = 3;
/// Smallest expected momentum change of a window that is tested, N m s.
pub const MONITOR_MIN_EXPECTED_NMS: f64 = 1e-5;

/// The wheel-failure monitor of the module docs. Fixed size.
#[derive(Clone, Copy, Debug, Default)]
pub struct WheelMonitor {
    on: bool,
    /// Tachometer momenta at the window start and at the last cycle, N m s.
    h_start: [f64; 4],
    h_last: [f64; 4],
    started: bool,
    /// The command of the last cycle, N m.
    last_cmd: [f64; 4],
    /// Σ τ Δt over the window, N m s.
    expected: [f64; 4],
    n: u32,
    strikes: [u8; 4],
    failed: [bool; 4],
}

impl WheelMonitor {
    /// Start a new window at the next tachometer reading (strikes and flags kept).
    fn restart(&mut self) {
        self.started = false;
        self.expected = [0.0; 4];
        self.n = 0;
    }

    /// Account one cycle: `h` the tachometer now, `dt_s` the interval since the last one.
    /// Returns the wheel newly declared failed, if any.
    #[inline]
    fn update(&mut self, h: &[f64; 4], dt_s: f64) -> Option<usize> {
        if !self.started {
            self.started = true;
            self.h_start = *h;
            self.h_last = *h;
            return None;
        }
        for w in 0..4 {
            self.expected[w] += self.last_cmd[w] * dt_s;
        }
        self.h_last = *h;
        self.n += 1;
        if self.n < MONITOR_WINDOW_CYCLES {
            return None;
        }
        let mut newly = None;
        for w in 0..4 {
            let e = self.expected[w];
            let m = self.h_last[w] - self.h_start[w];
            let big = e.abs() > MONITOR_MIN_EXPECTED_NMS;
            if !self.failed[w] && big && (m - e).abs() > 0.5 * e.abs() {
                self.strikes[w] = self.strikes[w].saturating_add(1);
                if self.strikes[w] >= MONITOR_STRIKES && newly.is_none() {
                    newly = Some(w);
                }
            } else if big {
                self.strikes[w] = 0;
            }
        }
        self.h_start = self.h_last;
        self.expected = [0.0; 4];
        self.n = 0;
        newly
    }
}

/// One controller output.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ControlOutput {
    /// Wheel torques, N m.
    pub wheel_torque_nm: [f64; 4],
    /// Torque wanted on the body before saturation, N m.
    pub body_torque_nm: [f64; 3],
    /// The command was scaled down or limited.
    pub saturated: bool,
}

impl Controller {
    /// Build from validated parameters.
    pub fn new(params: ControlParams) -> Result<Self, FswConfigError> {
        params.validate()?;
        let i = Vec3::from(params.inertia_kg_m2);
        let wn = params.natural_freq_rad_s;
        let kp = i * (wn * wn);
        let kd = i * (2.0 * params.damping * wn);
        let axes = params.axes_matrix();
        let g: Mat3 = axes * axes.transpose();
        let ginv = g.try_inverse().ok_or(FswConfigError {
            field: "control.wheel_axes_body",
            value: 0.0,
            allowed: "spin axes must span 3-D",
        })?;
        let pinv = axes.transpose() * ginv;
        let mut axes_w = [[0.0; 3]; 4];
        let mut pinv_w = [[0.0; 3]; 4];
        for w in 0..4 {
            for i in 0..3 {
                axes_w[w][i] = axes[(i, w)];
                pinv_w[w][i] = pinv[(w, i)];
            }
        }
        let body_axes_wheels = params.n_wheels == 3
            && axes_w[..3]
                .iter()
                .enumerate()
                .all(|(w, ax)| (0..3).all(|i| ax[i] == if i == w { 1.0 } else { 0.0 }))
            && pinv_w[..3]
                .iter()
                .enumerate()
                .all(|(w, r)| (0..3).all(|i| r[i] == if i == w { 1.0 } else { 0.0 }));
        Ok(Controller {
            params,
            kp,
            kd,
            body_axes_wheels,
            axes: axes_w,
            pinv: pinv_w,
            rate_lp: Vec3::zeros(),
            rate_lp_init: false,
            lp_dt: f64::NAN,
            lp_gain: 0.0,
            monitor: WheelMonitor {
                on: params.n_wheels == 4,
                ..Default::default()
            },
        })
    }

    /// Wheels the monitor declared failed (and dropped from A⁺).
    pub fn failed_wheels(&self) -> [bool; 4] {
        self.monitor.failed
    }

    /// Drop wheel `f` from the distribution: A⁺ of the other three spin axes (A₃⁻¹), its
    /// row zero. A singular remainder keeps the old distribution (the flag stays raised).
    #[cold]
    fn drop_wheel(&mut self, f: usize) {
        self.monitor.failed[f] = true;
        let mut a = Mat3::zeros();
        let mut cols = [0usize; 3];
        let mut k = 0;
        for w in 0..4 {
            if w != f && k < 3 {
                cols[k] = w;
                for i in 0..3 {
                    a[(i, k)] = self.axes[w][i];
                }
                k += 1;
            }
        }
        let Some(inv) = a.try_inverse() else {
            return;
        };
        self.pinv = [[0.0; 3]; 4];
        for (k, &w) in cols.iter().enumerate() {
            for i in 0..3 {
                self.pinv[w][i] = inv[(k, i)];
            }
        }
    }

    /// Parameters.
    pub fn params(&self) -> &ControlParams {
        &self.params
    }

    /// One control cycle. `att_rad`: attitude w.r.t. the orbit frame; `rate_bo_rad_s`: body rate
    /// w.r.t. the orbit frame (unfiltered); `omega_b_rad_s`: body rate w.r.t. inertial;
    /// `wheel_h_nms`: tachometer momenta (None → no gyroscopic compensation); `dt_s`: cycle.
    /// Inline: the flight software's cycle uses only the wheel torques, so the rest of the
    /// output and the call's argument and result copies drop out (always: with the flight
    /// software's two cycle paths it has two call sites, and out of line it took 133
    /// instructions per call against ~71 inlined; callgrind, default run).
    #[inline(always)]
    pub fn step(
        &mut self,
        att_rad: Vec3,
        rate_bo_rad_s: Vec3,
        omega_b_rad_s: Vec3,
        wheel_h_nms: Option<[f64; 4]>,
        dt_s: f64,
    ) -> ControlOutput {
        // Plain fixed-size arrays over all 4 wheel slots (unused slots have zero axes and A⁺
        // rows): no data-dependent loop bounds; with three wheels on the body axes (Table 1)
        // A = A⁺ = I and the products are skipped (same values up to the sign of zeros).
        let tau = self.params.rate_filter_tau_s;
        if !self.rate_lp_init || tau <= 0.0 {
            self.rate_lp = rate_bo_rad_s;
            self.rate_lp_init = true;
        } else {
            if dt_s != self.lp_dt {
                self.lp_dt = dt_s;
                self.lp_gain = dt_s / (tau + dt_s);
            }
            self.rate_lp += (rate_bo_rad_s - self.rate_lp) * self.lp_gain;
        }
        let body = -self.kp.component_mul(&att_rad) - self.kd.component_mul(&self.rate_lp);
        if self.body_axes_wheels {
            self.distribute::<true>(body, omega_b_rad_s, wheel_h_nms)
        } else {
            if self.monitor.on {
                match wheel_h_nms.as_ref() {
                    Some(h) => {
                        if let Some(f) = self.monitor.update(h, dt_s) {
                            self.drop_wheel(f);
                        }
                    }
                    // No tachometer this cycle: the window restarts at the next one.
                    None => self.monitor.restart(),
                }
            }
            let out = self.distribute::<false>(body, omega_b_rad_s, wheel_h_nms);
            self.monitor.last_cmd = out.wheel_torque_nm;
            out
        }
    }

    /// Gyroscopic compensation, A⁺ distribution, momentum and torque limits; `BODY_AXES`: three
    /// wheels on the body axes (A = A⁺ = I), compiled as its own straight-line path.
    #[inline(always)]
    fn distribute<const BODY_AXES: bool>(
        &self,
        mut body: Vec3,
        omega_b_rad_s: Vec3,
        wheel_h_nms: Option<[f64; 4]>,
    ) -> ControlOutput {
        let n = if BODY_AXES { 3 } else { self.params.n_wheels };
        let mut hw = [0.0f64; 4];
        if let Some(h) = wheel_h_nms {
            for w in 0..4 {
                hw[w] = if w < n { h[w] } else { 0.0 };
            }
            let h_body = if BODY_AXES {
                Vec3::new(hw[0], hw[1], hw[2])
            } else {
                let mut hb = Vec3::zeros();
                for (ax, hv) in self.axes.iter().zip(&hw) {
                    hb += Vec3::from(*ax) * *hv;
                }
                hb
            };
            // The body feels −ω × (A h_w) from the wheels' momentum (the truth's gyrostat
            // equation, docs/model.md §4): adding ω̂ × (A h_w) cancels it.
            body += omega_b_rad_s.cross(&h_body);
        }
        let mut out = ControlOutput {
            body_torque_nm: [body.x, body.y, body.z],
            ..Default::default()
        };
        // All finite ⇔ Σ (v − v) = 0 (each term is 0, or NaN for ±∞ and NaN): three
        // subtractions instead of three exponent tests.
        #[allow(clippy::eq_op)]
        let finite = (body.x - body.x) + (body.y - body.y) + (body.z - body.z) == 0.0;
        if !finite {
            out.saturated = true;
            return out; // zero torque, flagged
        }
        let mut tw = [0.0f64; 4];
        let h_max = self.params.wheel_h_max_nms;
        let mut saturated = false;
        let b = [body.x, body.y, body.z, 0.0];
        // A wheel can be at its momentum limit only if max |h_w| ≥ h_max (a NaN h_w is never
        // limited, and `max` skips it): in the usual case the limit tests are skipped, with
        // the same result (−23 instructions per cycle, callgrind, default run).
        let near_limit = hw.iter().fold(0.0f64, |m, v| m.max(v.abs())) >= h_max;
        for w in 0..4 {
            let t = if BODY_AXES {
                -b[w]
            } else {
                let r = &self.pinv[w];
                -(r[0] * body.x + r[1] * body.y + r[2] * body.z)
            };
            tw[w] = if w >= n { 0.0 } else { t };
        }
        if near_limit {
            for w in 0..n.min(4) {
                // Momentum limit: do not drive a saturated wheel further out.
                let t = tw[w];
                let limited = (hw[w] >= h_max && t > 0.0) || (hw[w] <= -h_max && t < 0.0);
                saturated |= limited;
                if limited {
                    tw[w] = 0.0;
                }
            }
        }
        let peak = tw.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if peak > self.params.wheel_torque_max_nm {
            let k = self.params.wheel_torque_max_nm / peak;
            for t in tw.iter_mut() {
                *t *= k;
            }
            saturated = true;
        }
        out.wheel_torque_nm = tw;
        out.saturated = saturated;
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn control_torque_sign_restores_attitude() {
        let mut c = Controller::new(ControlParams::table1()).unwrap();
        // Positive roll error ⇒ negative body torque about x ⇒ wheel x torque positive.
        let out = c.step(
            Vec3::new(1e-3, 0.0, 0.0),
            Vec3::zeros(),
            Vec3::zeros(),
            None,
            0.032768,
        );
        assert!(out.body_torque_nm[0] < 0.0);
        assert!(out.wheel_torque_nm[0] > 0.0);
        let kp = 1419.0 * 0.05 * 0.05;
        assert!((out.body_torque_nm[0] + kp * 1e-3).abs() < 1e-12);
    }

    #[test]
    fn control_saturation_keeps_direction() {
        let mut c = Controller::new(ControlParams::table1()).unwrap();
        let out = c.step(
            Vec3::new(0.2, -0.1, 0.05),
            Vec3::zeros(),
            Vec3::zeros(),
            None,
            0.032768,
        );
        assert!(out.saturated);
        let peak = out
            .wheel_torque_nm
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()));
        assert!((peak - 0.05).abs() < 1e-15);
        // Direction kept: ratio of the x and y wheel torques equals that of the unsaturated command.
        let r_cmd = out.body_torque_nm[0] / out.body_torque_nm[1];
        let r_out = out.wheel_torque_nm[0] / out.wheel_torque_nm[1];
        assert!((r_cmd - r_out).abs() < 1e-12);
    }

    #[test]
    fn skipped_momentum_limit_tests_match_the_full_loop() {
        // The earlier loop (limit tests on every wheel), against `step` with random body
        // torques and momenta from far below to beyond the limit, for the body-axes
        // and the general (4-wheel) distribution: same torques bit for bit, same flag.
        let mut p4 = ControlParams::table1();
        p4.n_wheels = 4;
        p4.wheel_axes_body[3] = [0.577, 0.577, 0.577];
        let mut r = crate::test_rng::uniform(0x853c_49e6_748f_ea9bu64);
        let mut n_limited = 0;
        for p in [ControlParams::table1(), p4] {
            for k in 0..20_000 {
                let mut c = Controller::new(p).unwrap();
                let hs = [0.5, 4.9, 5.0, 6.0][k % 4];
                let mut h = [r() * hs, r() * hs, r() * hs, r() * hs];
                if k % 97 == 0 {
                    h[k % 3] = f64::NAN;
                }
                if k % 13 == 0 {
                    h[(k / 13) % 4] = 5.0 * r().signum();
                }
                let att = Vec3::new(r(), r(), r()) * 1e-3;
                let out = c.step(att, Vec3::zeros(), Vec3::zeros(), Some(h), 0.032768);
                // The old loop on the same body torque.
                let n = c.params.n_wheels;
                let b = out.body_torque_nm;
                if !b.iter().all(|v| v.is_finite()) {
                    // NaN momentum: the non-finite exit (zero torque, flagged) before the loop.
                    assert!(out.saturated && out.wheel_torque_nm == [0.0; 4]);
                    continue;
                }
                let mut hw = [0.0; 4];
                hw[..n].copy_from_slice(&h[..n]);
                let h_max = c.params.wheel_h_max_nms;
                let (mut tw, mut sat) = ([0.0f64; 4], false);
                for w in 0..4 {
                    let t = if c.body_axes_wheels {
                        -[b[0], b[1], b[2], 0.0][w]
                    } else {
                        let q = &c.pinv[w];
                        -(q[0] * b[0] + q[1] * b[1] + q[2] * b[2])
                    };
                    let limited = (hw[w] >= h_max && t > 0.0) || (hw[w] <= -h_max && t < 0.0);
                    sat |= limited;
                    n_limited += limited as usize;
                    tw[w] = if limited || w >= n { 0.0 } else { t };
                }
                let peak = tw.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                if peak > c.params.wheel_torque_max_nm {
                    let kk = c.params.wheel_torque_max_nm / peak;
                    for t in tw.iter_mut() {
                        *t *= kk;
                    }
                    sat = true;
                }
                assert_eq!(out.wheel_torque_nm.map(f64::to_bits), tw.map(f64::to_bits));
                assert_eq!(out.saturated, sat, "{h:?}");
            }
        }
        assert!(n_limited > 1000, "{n_limited}");
    }

    #[test]
    fn general_distribution_matches_body_axes_path() {
        // The same three body-axis wheels listed in another order (and one reversed) take the
        // general A⁺ path; the torques must be the permuted (negated) body-axes ones.
        let mut p = ControlParams::table1();
        p.wheel_axes_body = [
            [0.0, 1.0, 0.0],
            [0.0, 0.0, -1.0],
            [1.0, 0.0, 0.0],
            [0.0, 0.0, 0.0],
        ];
        let mut g = Controller::new(p).unwrap();
        let mut c = Controller::new(ControlParams::table1()).unwrap();
        assert!(c.body_axes_wheels && !g.body_axes_wheels);
        let (att, rate, wb) = (
            Vec3::new(2e-4, -1e-4, 3e-4),
            Vec3::new(1e-5, 2e-5, -1e-5),
            Vec3::new(1e-4, -1.1e-3, 2e-5),
        );
        for (h, big) in [
            ([0.3, -0.2, 0.1, 0.0], false),
            ([5.0, -5.0, 1.0, 0.0], true),
        ] {
            let h_g = [h[1], -h[2], h[0], 0.0];
            let scale = if big { 300.0 } else { 1.0 };
            let oc = c.step(att * scale, rate, wb, Some(h), 0.032768);
            let og = g.step(att * scale, rate, wb, Some(h_g), 0.032768);
            let expect = [
                oc.wheel_torque_nm[1],
                -oc.wheel_torque_nm[2],
                oc.wheel_torque_nm[0],
                0.0,
            ];
            for w in 0..4 {
                assert!(
                    (og.wheel_torque_nm[w] - expect[w]).abs() < 1e-15,
                    "wheel {w}"
                );
            }
            assert_eq!(og.saturated, oc.saturated);
            assert_eq!(oc.saturated, big);
        }
    }

    /// A 4-wheel pyramid (elevation 35.26°) for the monitor tests.
    fn pyramid() -> ControlParams {
        let mut p = ControlParams::table1();
        p.n_wheels = 4;
        let (c, s) = (35.26f64.to_radians().cos(), 35.26f64.to_radians().sin());
        let r = core::f64::consts::FRAC_1_SQRT_2;
        p.wheel_axes_body = [
            [c * r, c * r, s],
            [-c * r, c * r, s],
            [-c * r, -c * r, s],
            [c * r, -c * r, s],
        ];
        p
    }

    /// Fly the controller against a "tachometer" that integrates its commands (wheel `dead`
    /// gives no torque from cycle `from`): returns the cycle of the first failure flag.
    fn fly(dead: Option<usize>, from: usize, cycles: usize) -> (Option<usize>, Controller) {
        let mut c = Controller::new(pyramid()).unwrap();
        let mut h = [0.0f64; 4];
        let dt = 0.032768;
        let mut first = None;
        for k in 0..cycles {
            let ph = k as f64 * 1e-3;
            let att = Vec3::new(1e-4 * ph.sin(), 2e-4 * (0.7 * ph).cos(), 1e-4);
            let out = c.step(att, Vec3::zeros(), Vec3::zeros(), Some(h), dt);
            for w in 0..4 {
                if dead != Some(w) || k < from {
                    h[w] += out.wheel_torque_nm[w] * dt;
                }
            }
            if first.is_none() && c.failed_wheels().iter().any(|f| *f) {
                first = Some(k);
            }
        }
        (first, c)
    }

    #[test]
    fn a_wheel_that_does_not_follow_its_command_is_dropped_from_the_distribution() {
        let (first, c) = fly(Some(2), 5000, 20_000);
        let k = first.expect("detected");
        assert!(c.failed_wheels() == [false, false, true, false]);
        // Three windows after the failure (plus the window in progress).
        let w = MONITOR_WINDOW_CYCLES as usize;
        assert!(
            k > 5000 && k <= 5000 + (MONITOR_STRIKES as usize + 1) * w,
            "{k}"
        );
        // Its row of A⁺ is zero and the other three still produce the wanted body torque.
        assert_eq!(c.pinv[2], [0.0; 3]);
        let body = Vec3::new(1e-3, -2e-3, 5e-4);
        let mut produced = Vec3::zeros();
        for w in 0..4 {
            let r = c.pinv[w];
            let tw = r[0] * body.x + r[1] * body.y + r[2] * body.z;
            produced += Vec3::from(c.axes[w]) * tw;
        }
        assert!((produced - body).norm() < 1e-15, "{produced:?}");
    }

    #[test]
    fn healthy_wheels_are_never_declared_failed() {
        let (first, _) = fly(None, 0, 20_000);
        assert!(first.is_none());
        // Three wheels: the monitor is off.
        let mut c = Controller::new(ControlParams::table1()).unwrap();
        assert!(!c.monitor.on);
        for _ in 0..5000 {
            c.step(
                Vec3::new(1e-4, 0.0, 0.0),
                Vec3::zeros(),
                Vec3::zeros(),
                Some([0.0; 4]),
                0.03,
            );
        }
        assert_eq!(c.failed_wheels(), [false; 4]);
    }

    #[test]
    fn control_rejects_bad_params() {
        let mut p = ControlParams::table1();
        p.inertia_kg_m2[1] = -1.0;
        assert_eq!(
            Controller::new(p).unwrap_err().field,
            "control.inertia_kg_m2"
        );
        let mut p = ControlParams::table1();
        p.n_wheels = 2;
        assert_eq!(Controller::new(p).unwrap_err().field, "control.n_wheels");
    }
}
