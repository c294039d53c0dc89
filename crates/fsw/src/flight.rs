//! `FlightSoftware`: one deterministic cycle per gyro packet.
//!
//! Cycle order (every 32.768 ms):
//! 1. Ingest a new SPS fix (orbit frame; the fix's ω0E becomes a pseudo-measurement).
//! 2. Evaluate the orbit frame at the cycle time (SPS, or SPS-denied at ω0 + ω̂0E).
//! 3. Gyro: counts → corrected body increment (uplinked calibration) − filter drift × Δt;
//!    propagate `q_body_from_eci` (filter) and the direct-mode attitude; advance the filter's
//!    oscillator states.
//! 4. Measurements: propagate the covariance over the time since the last one, fuse the ES
//!    sample (roll, pitch), the DSS sample (two angles, vector measurement with the onboard Sun
//!    ephemeris), and the SPS ω0E pseudo-measurement; fold the attitude correction into the
//!    quaternion.
//! 5. FDIR ([`crate::fdir`]): covariance health, the responses (re-initialisation), the mode
//!    restriction. Mode logic and control → wheel torques. 6. Telemetry.
//!
//! The onboard attitude is `q_body_from_eci`; the attitude w.r.t. the orbit frame is
//! `q_body_from_orbit = q_body_from_eci · q_orbit_from_eci⁻¹` with the SPS orbit frame, so the
//! change of `q_orbit_from_eci` between cycles is what carries the attitude in the orbit frame
//! (paper §2.6). The earth-sensor sample is used at the cycle it arrives in (its time tag is at
//! most one cycle old; the attitude w.r.t. the orbit frame moves < 1e-6° in that time).

use crate::control::{ControlOutput, Controller};
use crate::earth_sensor::{chords_to_roll_pitch, chords_to_solutions, EsNavContext, EsSolutions};
use crate::fdir::{alarm, FaultInjection, Fdir, HeadUse, ModeCap};
use crate::gyro::GyroProcessor;
use crate::gyro_redundancy::{DriftChange, RedundantGyro};
use crate::kf::{idx, AttitudeFilter};
use crate::orbit_frame::{OrbitFrame, OrbitFrameState};
use crate::telemetry::{Mode, OrbitSource, Telemetry};
use crate::{sun_ephemeris, FswConfigError, FswOutputs, FswParams};
use nadir_geometry::series::atan_over_x;
use nadir_geometry::{attitude_angles, attitude_angles_series, q_body_from_orbit_from_angles};
use nadir_geometry::{consts, qmul, qmul_conj, qrotate, quat_from_rotvec, skew, Mat3, Quat, Vec3};
use nadir_interfaces::{EarthSensorOutput, FswInputs, GyroPacket, WheelCommand, WheelTach};

/// Sun-sensor mounting known to the flight software.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SunSensorParams {
    /// `q_sensor_from_body` as `[w, x, y, z]` (boresight = sensor +z).
    pub q_sensor_from_body_wxyz: [f64; 4],
}

impl Default for SunSensorParams {
    fn default() -> Self {
        SunSensorParams {
            q_sensor_from_body_wxyz: [1.0, 0.0, 0.0, 0.0],
        }
    }
}

/// The flight software. Fixed size; `step` does not allocate and never panics.
#[derive(Clone, Debug)]
// Cache-line aligned: its hot state's 16-byte loads never split a line,
// wherever the caller puts it (as for the truth `World`).
#[repr(align(64))]
pub struct FlightSoftware {
    params: FswParams,
    gyro: GyroProcessor,
    /// The six-channel layout's least squares and parity tests (off with three channels).
    redundant: RedundantGyro,
    /// With six channels, this cycle's combined raw increment (body axes, rad).
    raw6: Vec3,
    orbit: OrbitFrame,
    filter: AttitudeFilter,
    control: Controller,
    q_sensor_from_body: Quat,
    /// Filter attitude, body from ECI (valid once initialised).
    q_body_from_eci: Quat,
    /// Direct-sensor attitude, body from ECI.
    q_body_from_eci_direct: Quat,
    initialised: bool,
    have_fix: bool,
    last_es: Option<(f64, f64)>,
    /// SPS-derived ω0E awaiting fusion, with its time tag: fused at the next covariance
    /// propagation (the next ES sample, ≤ 250 ms later), extrapolated to that time with the
    /// filter's ω̇0E, so SPS fixes add no covariance propagations of their own.
    pending_omega0e: Option<(f64, i64)>,
    mode: Mode,
    /// This cycle's outputs, written in place and returned by reference (the telemetry is
    /// ~700 bytes; returning it by value cost a memcpy per cycle).
    out: FswOutputs,
    /// Without orbit-rate compensation: the anchor at the first fix and the cached uniform
    /// angle (see [`uniform_pitch_correction`]).
    uniform: UniformState,
    /// Direct minus filter attitude at the mode switch, rad.
    handover_offset: Vec3,
    /// Orbit-frame source and frame of the previous cycle.
    last_source: OrbitSource,
    last_q_oi: Quat,
    /// (time, sin δ☉) of the last onboard Sun evaluation for the conical ES corrections.
    sun_dec_cache: Option<(i64, f64)>,
    /// When the filter last fused the sun sensor (once-per-orbit fusion).
    last_dss_pass_ns: Option<i64>,
    /// `handover_t_s + handover_blend_s + 1 s`: from then on the handover fade is 0.
    blend_done_s: f64,
    /// Time of the latest switch to the filter (the scheduled `filter_in_loop_after_s`, or an
    /// FDIR re-acquisition), s.
    handover_t_s: f64,
    /// Fault detection, isolation and recovery.
    fdir: Fdir,
    /// Time of the latest valid earth-sensor sample, ns.
    last_es_t_ns: i64,
    /// This cycle brought a valid earth-sensor sample (a head's chord, even when FDIR holds
    /// the sample back while the heads disagree).
    es_present: bool,
    /// The latest sun-sensor sample for a re-initialisation's yaw: (time, Sun in the orbit
    /// frame, measured Sun in body axes).
    last_sun: Option<(i64, Vec3, Vec3)>,
}

impl FlightSoftware {
    /// Validate the parameters and build the flight software.
    pub fn new(params: FswParams) -> Result<Self, FswConfigError> {
        params.filter.validate()?;
        params.earth_sensor.validate()?;
        params.fdir.validate()?;
        let gyro = GyroProcessor::new(params.gyro)?;
        let redundant = RedundantGyro::new(params.gyro.redundancy)?;
        let orbit = OrbitFrame::new(params.orbit)?;
        let control = Controller::new(params.control)?;
        let q = params.sun_sensor.q_sensor_from_body_wxyz;
        let qn = crate::sqrt(q.iter().map(|v| v * v).sum::<f64>());
        if !(qn > 0.5 && qn < 2.0) || q.iter().any(|v| !v.is_finite()) {
            return Err(FswConfigError {
                field: "sun_sensor.q_sensor_from_body_wxyz",
                value: qn,
                allowed: "a finite quaternion of norm ~1",
            });
        }
        if !params.tt_minus_utc_s.is_finite() || params.tt_minus_utc_s.abs() > 200.0 {
            return Err(FswConfigError {
                field: "tt_minus_utc_s",
                value: params.tt_minus_utc_s,
                allowed: "[-200, 200] s",
            });
        }
        let q_sensor_from_body =
            Quat::from_quaternion(nalgebra::Quaternion::new(q[0], q[1], q[2], q[3]));
        Ok(FlightSoftware {
            filter: AttitudeFilter::new(params.filter, params.gyro.interval_s),
            params,
            gyro,
            redundant,
            raw6: Vec3::zeros(),
            orbit,
            control,
            q_sensor_from_body,
            q_body_from_eci: Quat::identity(),
            q_body_from_eci_direct: Quat::identity(),
            initialised: false,
            have_fix: false,
            last_es: None,
            pending_omega0e: None,
            mode: Mode::DirectSensor,
            out: FswOutputs::default(),
            uniform: UniformState::default(),
            handover_offset: Vec3::zeros(),
            last_source: OrbitSource::None,
            last_q_oi: Quat::identity(),
            sun_dec_cache: None,
            last_dss_pass_ns: None,
            blend_done_s: params.control.filter_in_loop_after_s
                + params.control.handover_blend_s
                + 1.0,
            handover_t_s: params.control.filter_in_loop_after_s,
            fdir: Fdir::new(params.fdir),
            last_es_t_ns: i64::MIN,
            es_present: false,
            last_sun: None,
        })
    }

    /// Parameters.
    pub fn params(&self) -> &FswParams {
        &self.params
    }

    /// The filter (read-only), for inspection and tests.
    pub fn filter(&self) -> &AttitudeFilter {
        &self.filter
    }

    /// FDIR (read-only).
    pub fn fdir(&self) -> &Fdir {
        &self.fdir
    }

    /// **The fault-injection port**: a ground test command, executed between cycles (before
    /// the next [`FlightSoftware::step`]), that upsets the filter's memory as a single-event
    /// upset would ([`FaultInjection`]). Returns whether the command was executed (an index
    /// out of range is refused). Reported in the next cycle's `telemetry.fdir.injected`; FDIR is
    /// not told anything else: it has to find the upset from the innovations and the
    /// covariance, as in flight.
    pub fn inject(&mut self, cmd: &FaultInjection) -> bool {
        let done = match *cmd {
            FaultInjection::StateAdd { index, delta } => {
                index < idx::N && {
                    let v = self.filter.x()[index] + delta;
                    self.filter.set_state(index, v);
                    true
                }
            }
            FaultInjection::StateSet { index, value } => {
                index < idx::N && {
                    self.filter.set_state(index, value);
                    true
                }
            }
            FaultInjection::CovarianceSet { row, col, value } => {
                self.filter.upset_covariance(row, col, value)
            }
        };
        if done {
            self.fdir.injected(cmd.code());
        }
        done
    }

    /// One cycle. The outputs are held by the flight software until the next cycle.
    ///
    /// A cycle with a gyro packet and nothing else (no SPS fix, ES or DSS sample: 6.6 of every
    /// 7.6 cycles) goes through [`FlightSoftware::step_quiet`] when its conditions hold; every
    /// other cycle through the general path. Both run the same code for what they share (the
    /// gyro, the attitude, control and telemetry), so the outputs are bit-identical to the
    /// general path's (test `quiet_cycles_match_general_path`).
    pub fn step(&mut self, inputs: &FswInputs) -> &FswOutputs {
        // An isolation changes the filter's drift: its cycle takes the general path (the quiet
        // one does not rewrite the drift telemetry).
        let gyro_decided = self.redundant.on() && self.redundant_gyro(inputs);
        if inputs.sps.is_none()
            && inputs.earth_sensor.is_none()
            && inputs.sun_sensor.is_none()
            && !gyro_decided
            && !self.fdir.decision_due(inputs.t_ns)
        {
            if let Some(pkt) = inputs.gyro.as_ref() {
                if self.step_quiet(inputs.t_ns, pkt, inputs.wheels.as_ref()) {
                    return &self.out;
                }
            }
        }
        self.step_general(inputs)
    }

    /// The six-channel layout, before either path: the least-squares combination of the
    /// channels after the parity tests, into `raw6` (read by [`Self::gyro_increment`]); its
    /// status into the telemetry; an isolation's drift shift or covariance opening. Returns
    /// whether a channel was isolated.
    #[inline(never)]
    fn redundant_gyro(&mut self, inputs: &FswInputs) -> bool {
        let Some(pkt) = inputs.gyro.as_ref() else {
            return false;
        };
        let g = self.params.gyro;
        let b = inputs.gyro_redundant.as_ref();
        self.raw6 = self
            .redundant
            .combine(pkt, b, g.count_rad, pkt.t_ns, g.interval_s);
        let change = self.redundant.drift_change();
        match change {
            None => {}
            Some(DriftChange::Known(shift)) => self.filter.shift_drift(&shift),
            Some(DriftChange::Covariance(cov)) => self.filter.add_drift_covariance(&cov),
        }
        self.out.telemetry.gyro = *self.redundant.status();
        change.is_some()
    }

    /// [`FlightSoftware::step`] without the quiet-cycle path (every cycle through the general
    /// path): the reference the quiet path is tested against. Not for flight use.
    #[doc(hidden)]
    pub fn step_general_path_only(&mut self, inputs: &FswInputs) -> &FswOutputs {
        if self.redundant.on() {
            self.redundant_gyro(inputs);
        }
        self.step_general(inputs)
    }

    /// The cycle without measurements, or `false` if it does not apply (then nothing has been
    /// changed that the general path does not rewrite in the same cycle):
    /// initialised, orbit-rate compensation on, the orbit frame from the per-cycle fast path
    /// (the SPS frame, not after an SPS outage), no covariance propagation due, no mode switch,
    /// and every rotation within its series (the gyro increment, the attitudes w.r.t. the
    /// orbit frame and the frame's rotation since the fix < 0.1 rad,
    /// [`nadir_geometry::small_angle`]), so that the cycle makes
    /// no call (a call on a cold branch made the compiler spill every live register on the hot
    /// one). Then the cycle is: the orbit frame from the fix cache, the gyro increment and the
    /// attitude propagation, the attitude and rate w.r.t. the orbit frame, control, telemetry
    /// (fields unchanged since the last cycle are not rewritten: mode, drift estimate, number
    /// of covariance resets). The state (attitudes, filter) is changed only after the last test.
    #[inline(always)]
    fn step_quiet(&mut self, t_ns: i64, pkt: &GyroPacket, wheels: Option<&WheelTach>) -> bool {
        if !(self.initialised
            && self.params.control.orbit_rate_compensation
            && self.last_source != OrbitSource::Denied)
            || self.filter.covariance_due_after_cycle()
        {
            return false;
        }
        let t_s = t_ns as f64 * 1e-9;
        let mode = self.mode_at(t_s);
        if mode != self.mode || mode == Mode::Safe {
            return false;
        }
        let Some((q_oi, omega_o)) = self.orbit.fast_frame(t_ns) else {
            return false;
        };
        let (inc, dtheta, omega_b) = self.gyro_increment(pkt);
        let Some(dq) = nadir_geometry::quat_from_rotvec_series(&-dtheta) else {
            return false;
        };
        let q_bi = qmul(&dq, &self.q_body_from_eci);
        let q_bo_f = qmul_conj(&q_bi, &q_oi);
        let Some(att_f) = attitude_angles_series(&q_bo_f) else {
            return false;
        };
        let rate_bo = omega_b - qrotate(&q_bo_f, &omega_o);
        // Outputs the general path writes on every initialised cycle are stored as soon as
        // they are known (fewer values held in registers): if the cycle still goes to the
        // general path below, it rewrites them. So is `last_q_oi` (read only after an outage).
        let tel = &mut self.out.telemetry;
        begin_cycle(tel, t_ns);
        tel.orbit_source = OrbitSource::Sps;
        tel.sps_orbit_rate_rad_s = [omega_o.x, omega_o.y, omega_o.z];
        tel.att_est_rad = [att_f.x, att_f.y, att_f.z];
        tel.rate_est_rad_s = [rate_bo.x, rate_bo.y, rate_bo.z];
        self.last_q_oi = q_oi;
        let att_ctrl = if mode == Mode::DirectSensor {
            let dq_direct = if self.params.control.direct_mode_uses_filter_drift {
                dq
            } else {
                let Some(d) = nadir_geometry::quat_from_rotvec_series(&-inc) else {
                    return false;
                };
                d
            };
            let q_di = qmul(&dq_direct, &self.q_body_from_eci_direct);
            let Some(att_d) = attitude_angles_series(&qmul_conj(&q_di, &q_oi)) else {
                return false;
            };
            self.q_body_from_eci_direct = q_di;
            att_d
        } else {
            self.filter_att_ctrl(t_s, att_f)
        };
        // Committed: from here on the cycle is this one.
        self.q_body_from_eci = q_bi;
        self.filter.propagate_cycle();
        self.last_source = OrbitSource::Sps;
        self.finish_cycle::<true>(mode, att_f, att_ctrl, rate_bo, &omega_b, wheels, false);
        true
    }

    /// The mode at `t_s`: the schedule (direct sensor, then the filter from
    /// `filter_in_loop_after_s`) within FDIR's restriction.
    #[inline(always)]
    fn mode_at(&self, t_s: f64) -> Mode {
        match self.fdir.cap() {
            ModeCap::Nominal if t_s >= self.params.control.filter_in_loop_after_s => {
                Mode::FilterInLoop
            }
            ModeCap::Safe => Mode::Safe,
            _ => Mode::DirectSensor,
        }
    }

    /// Gyro: raw increment → corrected body increment (uplinked calibration), minus the
    /// filter drift × Δt. Returns (corrected increment, increment minus drift, body rate ω_b).
    #[inline(always)]
    fn gyro_increment(&self, pkt: &GyroPacket) -> (Vec3, Vec3, Vec3) {
        let dt = self.params.gyro.interval_s;
        let raw = if self.redundant.on() {
            self.raw6
        } else {
            self.gyro.raw_angle_rad(pkt)
        };
        let inc = self.gyro.process_raw(&raw);
        let b = Vec3::from(self.filter.drift_rad_s());
        let dtheta = inc - b * dt;
        (inc, dtheta, dtheta / dt)
    }

    /// [`FlightSoftware::gyro_increment`]; once initialised, propagate the filter attitude (and
    /// the direct one in direct-sensor mode) and advance the filter's oscillator states.
    /// Returns the body rate ω_b.
    #[inline(always)]
    fn gyro_cycle(&mut self, pkt: &GyroPacket) -> Vec3 {
        let (inc, dtheta, omega_b) = self.gyro_increment(pkt);
        if self.initialised {
            let dq = quat_from_rotvec(&-dtheta);
            self.q_body_from_eci = qmul(&dq, &self.q_body_from_eci);
            if self.mode == Mode::DirectSensor {
                let dq_direct = if self.params.control.direct_mode_uses_filter_drift {
                    dq
                } else {
                    quat_from_rotvec(&-inc)
                };
                self.q_body_from_eci_direct = qmul(&dq_direct, &self.q_body_from_eci_direct);
            }
            self.filter.propagate_cycle();
        }
        omega_b
    }

    /// The attitude the controller uses in filter-in-loop mode: the filter's, plus the
    /// handover offset faded out over the blend.
    #[inline(always)]
    fn filter_att_ctrl(&self, t_s: f64, att_f: Vec3) -> Vec3 {
        if t_s >= self.blend_done_s {
            // Blend over (with a 1 s margin, so x below clamps to exactly 1 and the fade is
            // exactly 0): `att_f + offset · 0` is `att_f`, without the division and the fade.
            att_f
        } else {
            let t_switch = self.handover_t_s;
            let tb = self.params.control.handover_blend_s;
            let x = if tb > 0.0 {
                ((t_s - t_switch) / tb).clamp(0.0, 1.0)
            } else {
                1.0
            };
            // Smoothstep: zero slope at both ends (no rate step at the switch).
            let fade = 1.0 - x * x * (3.0 - 2.0 * x);
            att_f + self.handover_offset * fade
        }
    }

    /// Step 5 after the mode switch: the attitudes w.r.t. the orbit frame, then
    /// [`FlightSoftware::finish_cycle`].
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn control_and_telemetry(
        &mut self,
        t_s: f64,
        new_mode: Mode,
        q_oi: &Quat,
        omega_o: &Vec3,
        omega_b: &Vec3,
        wheels: Option<&WheelTach>,
        cov_changed: bool,
    ) {
        let q_bo_f = qmul_conj(&self.q_body_from_eci, q_oi);
        let att_f = attitude_angles(&q_bo_f);
        let att_ctrl = match new_mode {
            Mode::DirectSensor => attitude_angles(&qmul_conj(&self.q_body_from_eci_direct, q_oi)),
            Mode::FilterInLoop => self.filter_att_ctrl(t_s, att_f),
            // Safe mode: attitude hold on the gyro-propagated filter attitude, or rate damping
            // alone (zero attitude error) when the filter itself is diverged.
            Mode::Safe if self.fdir.active(alarm::FILTER_DIVERGED) => Vec3::zeros(),
            Mode::Safe => att_f,
        };
        let rate_bo = omega_b - qrotate(&q_bo_f, omega_o);
        self.finish_cycle::<false>(
            new_mode,
            att_f,
            att_ctrl,
            rate_bo,
            omega_b,
            wheels,
            cov_changed,
        );
    }

    /// The controller and step 6 (telemetry). `QUIET`: a cycle without filter changes other
    /// than the oscillator states, after an initialised cycle, so the mode, the drift estimate
    /// and the number of covariance resets in the telemetry are already current, and the
    /// attitude and rate estimates already written.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn finish_cycle<const QUIET: bool>(
        &mut self,
        new_mode: Mode,
        att_f: Vec3,
        att_ctrl: Vec3,
        rate_bo: Vec3,
        omega_b: &Vec3,
        wheels: Option<&WheelTach>,
        cov_changed: bool,
    ) {
        let dt = self.params.gyro.interval_s;
        let wheels = wheels.map(|w| w.h_nms);
        let ctrl: ControlOutput = self.control.step(att_ctrl, rate_bo, *omega_b, wheels, dt);

        // 6. Telemetry.
        let tel = &mut self.out.telemetry;
        let x = self.filter.x();
        tel.att_control_rad = [att_ctrl.x, att_ctrl.y, att_ctrl.z];
        if !QUIET {
            tel.att_est_rad = [att_f.x, att_f.y, att_f.z];
            tel.rate_est_rad_s = [rate_bo.x, rate_bo.y, rate_bo.z];
            let drift = self.filter.drift_rad_s();
            let comp_d = self.params.gyro.drift_comp_rad_s;
            tel.mode = new_mode;
            // Total drift estimate = uplinked compensation (gyro axes ≈ body) + filter residual.
            tel.drift_est_rad_s = [
                drift[0] + comp_d[0],
                drift[1] + comp_d[1],
                drift[2] + comp_d[2],
            ];
            tel.n_covariance_reopened = self.filter.n_reopened();
        }
        tel.omega0e_est_rad_s = x[idx::OMEGA0E.start];
        tel.omega0e_dot_est_rad_s2 = x[idx::OMEGA0E.start + 1];
        tel.es_sys_est_rad = [x[idx::ES_ROLL.start], x[idx::ES_PITCH.start]];
        if cov_changed {
            // Only when the covariance changed (4 Hz); telemetry keeps the last values otherwise.
            self.filter
                .write_covariance_telemetry(&mut tel.sigma, &mut tel.cov_att_drift);
        }
        tel.wheel_torque_cmd_nm = ctrl.wheel_torque_nm;
        tel.wheel_failed = self.control.failed_wheels();
        self.out.wheel_command = WheelCommand {
            torque_nm: ctrl.wheel_torque_nm,
        };
    }

    /// Every cycle that is not [`FlightSoftware::step_quiet`]'s: the orbit
    /// frame, the gyro, the latest earth-sensor sample, initialisation, the
    /// filter's measurement updates and the attitude correction, then the
    /// mode and the control, each a stage below (inlined: one function in
    /// the binary, as before).
    #[inline(never)]
    fn step_general(&mut self, inputs: &FswInputs) -> &FswOutputs {
        let t_ns = inputs.t_ns;
        // Outputs are written in place and returned by reference (no per-cycle copy).
        begin_cycle(&mut self.out.telemetry, t_ns);
        self.fdir.begin_cycle();
        // 1–2. SPS and the orbit frame.
        let (orb, omega_o, denied) = self.orbit_frame_stage(inputs);
        let q_oi = orb.q_orbit_from_eci;
        // 3. Gyro.
        let mut omega_b = Vec3::zeros();
        if let Some(pkt) = inputs.gyro.as_ref() {
            omega_b = self.gyro_cycle(pkt);
        }
        let es_new = self.earth_sensor_stage(inputs, t_ns, &orb);
        if !self.initialised && !self.try_initialise(&orb, es_new) {
            self.out.telemetry.wheel_torque_cmd_nm = [0.0; 4];
            self.out.wheel_command = WheelCommand::default();
            self.out.telemetry.fdir = *self.fdir.status();
            self.fdir.refresh_quiet_until();
            return &self.out;
        }
        self.fdir.es_presence(t_ns, self.es_present);
        // 4. Measurements.
        let dss_new = inputs
            .sun_sensor
            .filter(|s| s.valid && s.alpha_rad.is_finite() && s.beta_rad.is_finite());
        let have_meas = es_new.is_some() || dss_new.is_some();
        let cov_changed = have_meas || self.filter.covariance_due();
        if cov_changed {
            if self.fdir.enabled() {
                self.fdir_before_propagation(t_ns, have_meas);
            }
            self.out.telemetry.covariance_reset |= self.filter.propagate_covariance(denied);
        }
        // The filter attitude w.r.t. the orbit frame before this cycle's updates, once computed
        // (the updates change the filter state only, not `q_body_from_eci`, until the attitude
        // reset below).
        let att_before_update = es_new.map(|(r, p)| self.earth_sensor_update(r, p, &q_oi, t_ns));
        if let Some(s) = dss_new {
            self.sun_sensor_update(&s, t_ns, &orb);
        }
        if cov_changed {
            self.omega0e_and_attitude_reset(t_ns, &q_oi, att_before_update);
        }
        // 5. FDIR, modes and control.
        if self.fdir.enabled() {
            self.fdir_stage(t_ns, &q_oi);
        }
        let t_s = t_ns as f64 * 1e-9;
        let new_mode = self.switch_mode(t_s, &q_oi);
        self.control_and_telemetry(
            t_s,
            new_mode,
            &q_oi,
            &omega_o,
            &omega_b,
            inputs.wheels.as_ref(),
            cov_changed,
        );
        self.out.telemetry.fdir = *self.fdir.status();
        self.fdir.refresh_quiet_until();
        &self.out
    }

    /// FDIR before the covariance propagation: the checkpoints advanced over the booked time,
    /// and the health check of P as the previous propagation and updates (and anything since)
    /// left it — before the propagation, because it rewrites P from one triangle, so an upset
    /// of the other would be gone, unseen, after it. The cheap checks every time, the LDLᵀ on
    /// cycles with a measurement update ([`Fdir::factorise_due`]). A failure resets the filter
    /// now (the repair of §5.9) and declares it diverged.
    #[inline(always)]
    fn fdir_before_propagation(&mut self, t_ns: i64, have_meas: bool) {
        let dt = f64::from(self.filter.pending_cycles()) * self.params.gyro.interval_s;
        self.fdir.propagated(self.filter.drift_rad_s(), dt);
        let factorise = have_meas && self.fdir.factorise_due();
        let ok = self.filter.covariance_healthy(factorise);
        self.fdir.health(t_ns, ok, factorise);
        if !ok {
            self.filter.reinitialise(false);
        }
    }

    /// FDIR's stage of a general cycle: a covariance repair counted as a health failure, then
    /// the responses FDIR asks for.
    #[inline(always)]
    fn fdir_stage(&mut self, t_ns: i64, q_oi: &Quat) {
        if self.out.telemetry.covariance_reset {
            self.fdir.health(t_ns, false, false);
        }
        let r = self.fdir.end_cycle(t_ns);
        if r.reinit_filter {
            self.reinit_from_sensors(t_ns, q_oi);
        } else if r.reinit_direct {
            self.reinit_direct(t_ns, q_oi);
        }
    }

    /// The latest earth-sensor roll and pitch if at most 1 s old.
    fn fresh_es(&self, t_ns: i64) -> Option<(f64, f64)> {
        self.last_es
            .filter(|_| t_ns.saturating_sub(self.last_es_t_ns) <= 1_000_000_000)
    }

    /// The Sun-azimuth yaw of the latest sun-sensor sample, if at most 2 s old, with the given
    /// roll and pitch.
    fn fresh_sun_yaw(&self, t_ns: i64, roll: f64, pitch: f64) -> Option<f64> {
        let (t0, sun_o, s_bm) = self.last_sun?;
        if t_ns.saturating_sub(t0) > 2_000_000_000 {
            return None;
        }
        sun_yaw(roll, pitch, &sun_o, &s_bm)
    }

    /// FDIR re-initialisation: the filter back to its initial state and covariance (drift
    /// kept or zeroed, `fdir.reinit_keeps_drift`), the attitude from the sensors — ES roll and
    /// pitch (the filter's when no sample is fresh), the Sun-azimuth yaw when a sun-sensor
    /// sample is fresh (else the filter's yaw) — for the filter and the direct-sensor mode
    /// alike, and the sun sensor's once-per-orbit pass re-armed.
    #[cold]
    #[inline(never)]
    fn reinit_from_sensors(&mut self, t_ns: i64, q_oi: &Quat) {
        let att_f = attitude_angles(&qmul_conj(&self.q_body_from_eci, q_oi));
        let (roll, pitch) = self.fresh_es(t_ns).unwrap_or((att_f.x, att_f.y));
        let ck = self.fdir.checkpoint().copied();
        // Yaw: the Sun's if fresh; else the attitude propagated from the known-good
        // checkpoint (the filter's yaw minus what it moved since by corrections and drift
        // changes), else the filter's.
        let yaw_kept = ck.map_or(att_f.z, |c| att_f.z - c.delta_rad[2]);
        let yaw = self.fresh_sun_yaw(t_ns, roll, pitch).unwrap_or(yaw_kept);
        self.filter
            .reinitialise(self.fdir.params().reinit_keeps_drift);
        if let Some(c) = ck {
            for (k, b) in c.drift_rad_s.iter().enumerate() {
                self.filter.set_state(idx::DRIFT.start + k, *b);
            }
        }
        let q = q_body_from_orbit_from_angles(&Vec3::new(roll, pitch, yaw)) * *q_oi;
        let q = if q.coords.iter().all(|v| v.is_finite()) {
            q
        } else {
            self.q_body_from_eci
        };
        self.q_body_from_eci = q;
        self.q_body_from_eci_direct = q;
        self.last_dss_pass_ns = None;
        self.fdir.reinitialised(t_ns);
    }

    /// Leaving safe mode: the direct-sensor attitude from the ES roll and pitch and the
    /// filter's yaw (a full re-initialisation when the filter is diverged).
    #[cold]
    #[inline(never)]
    fn reinit_direct(&mut self, t_ns: i64, q_oi: &Quat) {
        if self.fdir.active(alarm::FILTER_DIVERGED) {
            self.reinit_from_sensors(t_ns, q_oi);
            return;
        }
        let att_f = attitude_angles(&qmul_conj(&self.q_body_from_eci, q_oi));
        let (roll, pitch) = self.fresh_es(t_ns).unwrap_or((att_f.x, att_f.y));
        self.q_body_from_eci_direct =
            q_body_from_orbit_from_angles(&Vec3::new(roll, pitch, att_f.z)) * *q_oi;
    }

    /// SPS fix intake and the orbit frame at this cycle: the frame state,
    /// the orbit-frame rate the attitude is propagated with, and whether the
    /// flight software is SPS-denied.
    #[inline(always)]
    fn orbit_frame_stage(&mut self, inputs: &FswInputs) -> (OrbitFrameState, Vec3, bool) {
        let t_ns = inputs.t_ns;
        let comp = self.params.control.orbit_rate_compensation;
        if let Some(fix) = inputs.sps.as_ref() {
            if fix.valid {
                let _ = self.orbit.ingest_fix(fix);
                self.have_fix = true;
            }
        }
        let omega0e_for_frame = if comp {
            self.filter.omega0e_rad_s()
        } else {
            0.0
        };
        // r, v (ECI) are used only without orbit-rate compensation, for the DSS and for the
        // conical earth sensor; the fast path skips them otherwise.
        let want_rv = !comp
            || inputs.sun_sensor.is_some()
            || matches!(inputs.earth_sensor, Some(EarthSensorOutput::Chords(_)));
        let mut orb: OrbitFrameState = self.orbit.evaluate_with(t_ns, omega0e_for_frame, want_rv);
        if !comp && orb.source != OrbitSource::None {
            // The earlier scheme: the orbit plane from SPS, but the in-plane (pitch) angle
            // advanced at the mean rate ω0 from the first fix on.
            let (r, v) = (&orb.r_eci_m, &orb.v_eci_m_s);
            if let Some(du) = uniform_pitch_correction(
                &mut self.uniform,
                self.params.filter.omega0_rad_s,
                t_ns,
                [r.x, r.y, r.z, v.x, v.y, v.z],
            ) {
                orb.q_orbit_from_eci = rotate_about_y(du, &orb.q_orbit_from_eci);
            }
        }
        if comp && orb.source == OrbitSource::Sps {
            if let Some(fix) = inputs.sps.as_ref() {
                if fix.valid && !orb.last_fix_rejected {
                    self.pending_omega0e = Some((orb.sps_omega0e_rad_s, t_ns));
                }
            }
        }
        let denied = comp && orb.source == OrbitSource::Denied;
        let tel = &mut self.out.telemetry;
        tel.orbit_source = orb.source;
        if orb.source == OrbitSource::Sps {
            let w = &orb.omega_orbit_wrt_eci_in_orbit_rad_s;
            tel.sps_orbit_rate_rad_s = [w.x, w.y, w.z];
        }
        self.reanchor_after_denial(&orb);
        let omega_o = if comp {
            orb.omega_orbit_wrt_eci_in_orbit_rad_s
        } else {
            Vec3::new(0.0, -self.params.filter.omega0_rad_s, 0.0)
        };
        (orb, omega_o, denied)
    }

    /// When SPS is back after a denial, the frame jumps from the denied
    /// propagation to the SPS frame. The attitude w.r.t. the orbit frame was
    /// kept right by the ES (roll, pitch) and the gyrocompassing (yaw)
    /// relative to the frame in use, so keep it continuous and re-anchor the
    /// inertial attitude on the new frame (no spurious slew).
    #[inline(always)]
    fn reanchor_after_denial(&mut self, orb: &OrbitFrameState) {
        let q_oi = orb.q_orbit_from_eci;
        if self.initialised
            && self.last_source == OrbitSource::Denied
            && orb.source == OrbitSource::Sps
        {
            let q_bo = self.q_body_from_eci * self.last_q_oi.inverse();
            self.q_body_from_eci = q_bo * q_oi;
            let q_bo_d = self.q_body_from_eci_direct * self.last_q_oi.inverse();
            self.q_body_from_eci_direct = q_bo_d * q_oi;
        }
        self.last_source = orb.source;
        self.last_q_oi = q_oi;
    }

    /// The cycle's earth-sensor roll and pitch, if a sample arrived that is
    /// a measurement (valid, finite, within [`ES_MAX_ANGLE_RAD`]): the
    /// parametric sensor's angles, or the conical sensor's chords processed
    /// with the SPS altitude and the ground-predicted corrections.
    #[inline(always)]
    fn earth_sensor_stage(
        &mut self,
        inputs: &FswInputs,
        t_ns: i64,
        orb: &OrbitFrameState,
    ) -> Option<(f64, f64)> {
        self.es_present = false;
        let es_new = match inputs.earth_sensor.as_ref() {
            Some(EarthSensorOutput::Angles(a))
                if a.valid && a.roll_rad.is_finite() && a.pitch_rad.is_finite() =>
            {
                Some((a.roll_rad, a.pitch_rad))
            }
            Some(EarthSensorOutput::Chords(c)) => {
                let nav = self.es_nav_context(t_ns, orb);
                let p = &self.params.earth_sensor;
                // Per-head test only with the ground's per-head tables (corrections on): without
                // them the one-head measurements differ by the raw common-mode horizon error.
                if self.fdir.enabled() && p.apply_corrections && p.n_heads == 2 && c.n_heads >= 2 {
                    let sol = chords_to_solutions(c, nav.as_ref(), p);
                    self.es_present = sol.head[0].is_some() || sol.head[1].is_some();
                    self.select_heads(t_ns, &sol, orb)
                } else {
                    chords_to_roll_pitch(c, nav.as_ref(), p)
                }
                .filter(|(r, p)| r.is_finite() && p.is_finite())
            }
            // No sample, or an invalid or non-finite one.
            _ => None,
        };
        // Nor one beyond [`ES_MAX_ANGLE_RAD`]: not a measurement of the Earth's direction (and a
        // huge finite angle made the attitude quaternion NaN, for good, when it initialised the
        // attitude or reset the direct-mode one; found by fuzz target fsw_bus).
        let es_new = es_new.filter(|(r, p)| {
            libm::fabs(*r) <= ES_MAX_ANGLE_RAD && libm::fabs(*p) <= ES_MAX_ANGLE_RAD
        });
        if es_new.is_some() {
            self.last_es = es_new;
            self.es_present = true;
        }
        es_new
    }

    /// FDIR's per-head selection of a two-head conical sample ([`Fdir::es_heads`]): both heads
    /// as one measurement, or one head alone with its own correction table and twice the
    /// variance, or none (held while the heads disagree). When the disagreement has persisted
    /// the head with the larger NIS against the filter's prediction is isolated (before the
    /// initialisation, against the filter's prior: zero attitude, the initial covariance).
    #[inline(always)]
    fn select_heads(
        &mut self,
        t_ns: i64,
        sol: &EsSolutions,
        orb: &OrbitFrameState,
    ) -> Option<(f64, f64)> {
        let [h0, h1] = sol.head;
        let agree = match (h0, h1) {
            (Some(a), Some(b)) => {
                let lim = self.fdir.params().es_head_disagree_rad;
                let (dr, dp) = (a.0 - b.0, a.1 - b.1);
                dr * dr + dp * dp <= lim * lim
            }
            _ => false,
        };
        let mut choice = self
            .fdir
            .es_heads(t_ns, [h0.is_some(), h1.is_some()], agree);
        if choice == HeadUse::Decide {
            choice = match (h0, h1) {
                (Some(a), Some(b)) => {
                    // Against the filter's prediction; before the initialisation against its
                    // prior (nadir pointing, the initial covariance: the attitude starts within
                    // the sensor's range of nadir).
                    let att = if self.initialised {
                        let a = attitude_angles(&qmul_conj(
                            &self.q_body_from_eci,
                            &orb.q_orbit_from_eci,
                        ));
                        [a.x, a.y, a.z]
                    } else {
                        [0.0; 3]
                    };
                    self.filter.set_es_noise_scale(2.0);
                    let (_, nis0) = self.filter.es_innovation_dry(a.0, a.1, att);
                    let (_, nis1) = self.filter.es_innovation_dry(b.0, b.1, att);
                    // The larger NIS is the faulty head (a NaN one too; head 0 if both are NaN).
                    let bad = usize::from(!nis0.is_nan() && (nis1.is_nan() || nis1 > nis0));
                    self.fdir.isolate_head(t_ns, bad);
                    HeadUse::One(1 - bad)
                }
                _ => HeadUse::Both,
            };
        }
        let (z, used, scale) = match choice {
            HeadUse::Both => (sol.combined, 3, 1.0),
            HeadUse::One(k) => (sol.head[k & 1], 1 << (k & 1), 2.0),
            HeadUse::Hold | HeadUse::Decide => (None, 0, 1.0),
        };
        self.filter.set_es_noise_scale(scale);
        self.out.telemetry.es_heads_used = used;
        z
    }

    /// The navigation context of the conical sensor's chord processing
    /// (none without an orbit frame). sin δ☉ for the seasonal correction
    /// terms comes from the onboard ephemeris every 60 s (δ☉ moves < 0.3 mdeg
    /// in that time; the ephemeris costs ~3.7k instructions, too much for
    /// every 4 Hz sample).
    #[inline(always)]
    fn es_nav_context(&mut self, t_ns: i64, orb: &OrbitFrameState) -> Option<EsNavContext> {
        if orb.source == OrbitSource::None {
            return None;
        }
        let stale = self
            .sun_dec_cache
            .is_none_or(|(t0, _)| t_ns.abs_diff(t0) >= 60_000_000_000);
        if stale {
            let jd0 = self.params.epoch_jd_utc;
            let jd_tt =
                jd0.0 + (jd0.1 + (t_ns as f64 * 1e-9 + self.params.tt_minus_utc_s) / 86_400.0);
            self.sun_dec_cache = Some((t_ns, sun_ephemeris::sun_dir_eci(jd_tt).z));
        }
        let sin_dec = self.sun_dec_cache.map_or(0.0, |(_, s)| s);
        Some(EsNavContext {
            r_eci_m: orb.r_eci_m,
            v_eci_m_s: orb.v_eci_m_s,
            sin_sun_dec: sin_dec,
        })
    }

    /// Initialisation: needs an orbit frame and an ES sample; yaw starts at
    /// 0. Returns whether the flight software is initialised.
    #[inline(always)]
    fn try_initialise(&mut self, orb: &OrbitFrameState, es_new: Option<(f64, f64)>) -> bool {
        if orb.source != OrbitSource::None {
            if let Some((r, p)) = es_new {
                let q_bo = q_body_from_orbit_from_angles(&Vec3::new(r, p, 0.0));
                self.q_body_from_eci = q_bo * orb.q_orbit_from_eci;
                self.q_body_from_eci_direct = self.q_body_from_eci;
                self.initialised = true;
            }
        }
        self.initialised
    }

    /// The filter's earth-sensor update (and, in direct mode, roll and pitch
    /// from the sensor, yaw kept). Returns the filter attitude w.r.t. the
    /// orbit frame before the update.
    #[inline(always)]
    fn earth_sensor_update(&mut self, r: f64, p: f64, q_oi: &Quat, t_ns: i64) -> Vec3 {
        let att = attitude_angles(&(self.q_body_from_eci * q_oi.inverse()));
        self.last_es_t_ns = t_ns;
        if self.fdir.es_isolated() {
            // Isolated: not fused, not used by the direct mode; tested against the prediction.
            let (nu, nis) = self.filter.es_innovation_dry(r, p, [att.x, att.y, att.z]);
            self.fdir.es_isolated_sample(nu);
            self.out.telemetry.es_nis = nis;
            return att;
        }
        let u = self.filter.update_earth_sensor(r, p, [att.x, att.y, att.z]);
        if self
            .fdir
            .es_sample(t_ns, u.accepted, u.nis, u.innovation, u.s_diag)
        {
            // With FDIR's filter responses on, only what the earth sensor measures (roll,
            // pitch): re-opening yaw too lets a drift error be absorbed into yaw (roll drift
            // and yaw are one direction for the earth sensor), where no window test sees it,
            // and a re-initialisation would start from the absorbed yaw.
            let p = self.fdir.params();
            let axes = if p.enabled && p.reinit_on_divergence {
                idx::ATT.start..idx::ATT.start + 2
            } else {
                idx::ATT
            };
            self.filter.reopen_attitude_axes(axes);
        }
        let tel = &mut self.out.telemetry;
        tel.es_innovation_rad = u.innovation;
        tel.es_nis = u.nis;
        if u.accepted {
            tel.es_updated = true;
            tel.n_es_updates += 1;
        } else {
            tel.es_gated = true;
            tel.n_es_gated += 1;
        }
        // Direct mode: roll and pitch from the ES, yaw kept (not needed once the filter
        // is in the loop: the handover offset is frozen at the switch).
        if self.mode == Mode::DirectSensor {
            let att_d = attitude_angles(&(self.q_body_from_eci_direct * q_oi.inverse()));
            self.q_body_from_eci_direct =
                q_body_from_orbit_from_angles(&Vec3::new(r, p, att_d.z)) * *q_oi;
        }
        att
    }

    /// The filter's sun-sensor update (yaw only, the paper's `Z1 = ψ`, or
    /// both angles), and the direct-mode yaw from the Sun azimuth.
    #[inline(always)]
    fn sun_sensor_update(
        &mut self,
        s: &nadir_interfaces::SunSensorAngles,
        t_ns: i64,
        orb: &OrbitFrameState,
    ) {
        let Some(sun_o) = sun_in_orbit(&self.params, t_ns, orb) else {
            return;
        };
        let q_oi = orb.q_orbit_from_eci;
        let q_bo = self.q_body_from_eci * q_oi.inverse();
        let s_sens = Vec3::new(libm::tan(s.alpha_rad), libm::tan(s.beta_rad), 1.0).normalize();
        let s_bm = self.q_sensor_from_body.inverse() * s_sens;
        let mut fused: Option<(f64, bool)> = None;
        self.last_sun = Some((t_ns, sun_o, s_bm));
        if !self.dss_pass_due(t_ns, orb) || self.fdir.dss_isolated(t_ns) {
            // Not this orbit's pass: the sample serves the direct-mode yaw only.
        } else if self.params.filter.dss_yaw_only {
            // Yaw measurement (paper: Z1 = ψ): the Sun azimuth in the body roll–pitch
            // plane, predicted from the estimated attitude vs measured.
            let s_bp = q_bo * sun_o;
            let hp = crate::sqrt(s_bp.x * s_bp.x + s_bp.y * s_bp.y);
            let hm = crate::sqrt(s_bm.x * s_bm.x + s_bm.y * s_bm.y);
            let cmin = self.params.filter.dss_min_cos_elevation;
            if hp > cmin && hm > cmin {
                let dpsi = wrap_pi(libm::atan2(s_bp.y, s_bp.x) - libm::atan2(s_bm.y, s_bm.x));
                let sigma = self.params.filter.dss_noise_rad / hm;
                let (_, nis, ok) = self.filter.update_yaw(dpsi, sigma);
                fused = Some((nis, ok));
            }
        } else if let Some((z_nom, h_att)) = dss_prediction(&q_bo, &sun_o, &self.q_sensor_from_body)
        {
            let u = self
                .filter
                .update_sun_sensor([s.alpha_rad, s.beta_rad], z_nom, h_att);
            fused = Some((u.nis, u.accepted));
        }
        if let Some((nis, ok)) = fused {
            if self.fdir.dss_sample(t_ns, ok) {
                self.filter.reopen_attitude();
            }
            if ok {
                self.last_dss_pass_ns = Some(t_ns);
            }
            let tel = &mut self.out.telemetry;
            tel.dss_nis = nis;
            if ok {
                tel.dss_updated = true;
                tel.n_dss_updates += 1;
            } else {
                tel.dss_gated = true;
                tel.n_dss_gated += 1;
            }
        }
        self.direct_mode_yaw(&sun_o, &s_bm, &q_oi);
    }

    /// Whether the filter may fuse a sun-sensor sample now: always, or, once
    /// per orbit ([`crate::kf::FilterParams::dss_once_per_orbit`]), when the
    /// argument of latitude is within the pass window after the south pole
    /// (u = −90°) and no sample was fused in the last half orbit.
    #[inline(always)]
    fn dss_pass_due(&self, t_ns: i64, orb: &OrbitFrameState) -> bool {
        let f = &self.params.filter;
        if !f.dss_once_per_orbit {
            return true;
        }
        let Some(u) = argument_of_latitude(&orb.r_eci_m, &orb.v_eci_m_s) else {
            return false;
        };
        let past_pole = u + core::f64::consts::FRAC_PI_2;
        let half_orbit_ns = (core::f64::consts::PI / f.omega0_rad_s * 1e9) as i64;
        (0.0..f.dss_pass_window_rad).contains(&past_pole)
            && self
                .last_dss_pass_ns
                .is_none_or(|t0| t_ns.saturating_sub(t0) >= half_orbit_ns)
    }

    /// Direct mode: yaw from the Sun azimuth in the body roll–pitch plane.
    #[inline(always)]
    fn direct_mode_yaw(&mut self, sun_o: &Vec3, s_bm: &Vec3, q_oi: &Quat) {
        let att_d = attitude_angles(&(self.q_body_from_eci_direct * q_oi.inverse()));
        if let Some(yaw) = sun_yaw(att_d.x, att_d.y, sun_o, s_bm) {
            self.q_body_from_eci_direct =
                q_body_from_orbit_from_angles(&Vec3::new(att_d.x, att_d.y, yaw)) * *q_oi;
        }
    }

    /// On a cycle whose covariance changed: the pending SPS ω0E
    /// pseudo-measurement, then the attitude reset from the filter's error
    /// state (non-zero only after an update; the filter is not writable from
    /// outside).
    #[inline(always)]
    fn omega0e_and_attitude_reset(&mut self, t_ns: i64, q_oi: &Quat, att_before: Option<Vec3>) {
        if let Some((w, t_fix)) = self.pending_omega0e.take() {
            // Saturating: time tags arrive as they are (any order, any value).
            let age_s = t_ns.saturating_sub(t_fix) as f64 * 1e-9;
            self.filter
                .update_omega0e(w + self.filter.x()[idx::OMEGA0E.start + 1] * age_s);
        }
        let corr = self.filter.take_attitude_correction();
        if corr.iter().any(|v| *v != 0.0) {
            if self.fdir.enabled() {
                self.fdir.corrected(corr);
            }
            let att0 = att_before
                .unwrap_or_else(|| attitude_angles(&(self.q_body_from_eci * q_oi.inverse())));
            let att = att0 + Vec3::from(corr);
            self.q_body_from_eci = q_body_from_orbit_from_angles(&att) * *q_oi;
        }
    }

    /// The mode at `t_s`; at the switch to the filter, the difference
    /// between the two attitudes is frozen, to be faded out so the pointing
    /// error decays monotonically from its pre-switch value.
    #[inline(always)]
    fn switch_mode(&mut self, t_s: f64, q_oi: &Quat) -> Mode {
        let new_mode = self.mode_at(t_s);
        if new_mode == Mode::FilterInLoop && self.mode != Mode::FilterInLoop {
            self.begin_handover(t_s, q_oi);
        }
        self.mode = new_mode;
        new_mode
    }

    /// The switch to the filter: the offset to fade out (direct minus filter; none from safe
    /// mode, whose hold is on the filter attitude), from the scheduled time or, after an FDIR
    /// re-acquisition, from now.
    #[cold]
    fn begin_handover(&mut self, t_s: f64, q_oi: &Quat) {
        self.handover_offset = if self.mode == Mode::DirectSensor {
            let att_f0 = attitude_angles(&(self.q_body_from_eci * q_oi.inverse()));
            let att_d0 = attitude_angles(&(self.q_body_from_eci_direct * q_oi.inverse()));
            att_d0 - att_f0
        } else {
            Vec3::zeros()
        };
        let c = &self.params.control;
        // The scheduled switch keeps its exact time (the cycle that crosses it is < 1 cycle
        // late); a later one (re-acquisition) starts its blend now.
        let late = t_s - c.filter_in_loop_after_s > 2.0 * self.params.gyro.interval_s;
        self.handover_t_s = if late { t_s } else { c.filter_in_loop_after_s };
        self.blend_done_s = self.handover_t_s + c.handover_blend_s + 1.0;
    }
}

/// The yaw that puts the measured Sun (`s_bm`, body axes) at the azimuth of the predicted one
/// (`sun_o`, orbit frame) in the body roll–pitch plane, with the given roll and pitch; `None`
/// when either is within 0.3 (cos ε) of the yaw axis.
fn sun_yaw(roll: f64, pitch: f64, sun_o: &Vec3, s_bm: &Vec3) -> Option<f64> {
    let q_bo0 = q_body_from_orbit_from_angles(&Vec3::new(roll, pitch, 0.0));
    let s_b0 = q_bo0 * *sun_o;
    let h0 = crate::sqrt(s_b0.x * s_b0.x + s_b0.y * s_b0.y);
    let hm = crate::sqrt(s_bm.x * s_bm.x + s_bm.y * s_bm.y);
    (h0 > 0.3 && hm > 0.3)
        .then(|| wrap_pi(libm::atan2(s_b0.y, s_b0.x) - libm::atan2(s_bm.y, s_bm.x)))
}

/// Largest earth-sensor roll or pitch taken as a measurement, rad (90°: an earth sensor that
/// sees the Earth cannot report more; Table 1's lock range is far inside).
const ES_MAX_ANGLE_RAD: f64 = core::f64::consts::FRAC_PI_2;

/// The start of a cycle's telemetry: its time, and this cycle's update flags cleared.
#[inline(always)]
fn begin_cycle(tel: &mut Telemetry, t_ns: i64) {
    tel.t_ns = t_ns;
    tel.es_updated = false;
    tel.es_gated = false;
    tel.dss_updated = false;
    tel.dss_gated = false;
    tel.covariance_reset = false;
    tel.fdir.raised = 0;
    tel.fdir.cleared = 0;
    tel.fdir.reinit = false;
    tel.fdir.injected = 0;
}

/// State of the uniform in-plane angle (no orbit-rate compensation).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct UniformState {
    /// (t_ns, argument of latitude) at the first fix.
    anchor: Option<(i64, f64)>,
    /// The uniform angle and its cos, sin at a recent time.
    reference: Option<UniformRef>,
}

/// The uniform in-plane angle `a = u0 + ω0 (t − t0)` at `t_ns`, with `cos a`, `sin a`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct UniformRef {
    t_ns: i64,
    a: f64,
    cos_a: f64,
    sin_a: f64,
}

/// [`UniformRef`] is re-evaluated (libm cos, sin) when it is older than this (or in the
/// future): over 2 s the increment `ω0 Δt` is ≤ 2.3e-3 rad.
const UNIFORM_REF_MAX_AGE_NS: i64 = 2_000_000_000;

/// Largest `|tan e|` for which [`uniform_du_fast`] uses the atan series (to z⁸; the next term
/// z¹¹/11 is < 1e-18 of z at 0.02, below round-off); beyond it, `None` (the caller uses atan2).
const UNIFORM_ATAN_SERIES_MAX: f64 = 0.02;

/// Without orbit-rate compensation: the in-plane correction `du = wrap(u_unif − u)` that
/// turns the SPS orbit frame into the frame advanced at the mean rate ω0 from the first fix
/// (`u` = argument of latitude of r, `u_unif = u0 + ω0 (t − t0)`). `None` for a degenerate
/// or equatorial orbit (then no correction, as before). Time differences saturate (any time
/// tags, however far apart or out of order, give a finite angle and no overflow).
///
/// Per cycle this is [`uniform_du_fast`] (no atan2, no fmod): `u_unif = a + δ` with `a` the
/// uniform angle at a reference time ≤ 2 s old (its cos, sin cached), `δ = ω0 (t − t_ref)`,
/// and `du = atan(ρ sin(a − u) / ρ cos(a − u)) + δ` by its series. Equal to the old form
/// [`uniform_du_reference`] to round-off (the old form loses ~ulp(u_unif) ≈ 1e-14 rad at
/// 15 orbits in the subtraction; test `uniform_du_fast_matches_reference`).
///
/// Out of line with r, v as six scalars: inlined, or with references into the orbit-frame
/// state, it made the compensated run's cycle dearer too (the state went through memory;
/// +9 to +29 instructions per cycle, callgrind, 1-orbit run).
#[inline(never)]
fn uniform_pitch_correction(
    st: &mut UniformState,
    w0: f64,
    t_ns: i64,
    rv: [f64; 6],
) -> Option<f64> {
    let r = &Vec3::new(rv[0], rv[1], rv[2]);
    let v = &Vec3::new(rv[3], rv[4], rv[5]);
    let (anchor, uniform_ref) = (&mut st.anchor, &mut st.reference);
    if let Some((t0, u0)) = *anchor {
        let rf = match *uniform_ref {
            Some(rf) if (0..=UNIFORM_REF_MAX_AGE_NS).contains(&t_ns.saturating_sub(rf.t_ns)) => rf,
            _ => {
                let a = u0 + w0 * t_ns.saturating_sub(t0) as f64 * 1e-9;
                let rf = UniformRef {
                    t_ns,
                    a,
                    cos_a: libm::cos(a),
                    sin_a: libm::sin(a),
                };
                *uniform_ref = Some(rf);
                rf
            }
        };
        // 0 ≤ t − t_ref ≤ 2 s here (the reference is that recent, or taken now): no overflow.
        let delta = w0 * (t_ns - rf.t_ns) as f64 * 1e-9;
        if let Some(e) = uniform_du_fast(r, v, rf.cos_a, rf.sin_a) {
            return Some(e + delta);
        }
        let u_unif = u0 + w0 * t_ns.saturating_sub(t0) as f64 * 1e-9;
        return uniform_du_reference(r, v, u_unif);
    }
    let u = argument_of_latitude(r, v)?;
    let (t0, u0) = *anchor.insert((t_ns, u));
    uniform_du_reference(r, v, u0 + w0 * t_ns.saturating_sub(t0) as f64 * 1e-9)
}

/// The old form of the in-plane correction: `wrap(u_unif − u)` with `u` by atan2.
fn uniform_du_reference(r: &Vec3, v: &Vec3, u_unif: f64) -> Option<f64> {
    let u = argument_of_latitude(r, v)?;
    Some(wrap_pi(u_unif - u))
}

/// `wrap(a − u)` for a small difference, without atan2: with `h = r × v`, the node direction
/// `n = ẑ × h / |ẑ × h|` and `m = ĥ × n`, `(r·n, r·m) |ẑ × h| = (r_y h_x − r_x h_y, |h| r_z)`
/// (using `r·h = 0`), so `ρ cos u`, `ρ sin u` need no normalisation, and
/// `ρ sin(a − u) = sin a · X − cos a · Y`, `ρ cos(a − u) = cos a · X + sin a · Y`;
/// `a − u = atan(z)`, `z` their ratio, by the series to z⁸ for `|z| ≤` [`UNIFORM_ATAN_SERIES_MAX`].
/// `None` beyond that, or for a near-equatorial orbit (`|ẑ × h| ≤ 1e-6 |h|`; the caller then uses
/// the atan2 form, which has its own degeneracy test).
#[inline(always)]
fn uniform_du_fast(r: &Vec3, v: &Vec3, cos_a: f64, sin_a: f64) -> Option<f64> {
    let h = r.cross(v);
    let nn2 = h.x * h.x + h.y * h.y;
    let hn2 = nn2 + h.z * h.z;
    // NaN-rejecting (a NaN fails every comparison).
    if nn2.is_nan() || hn2.is_nan() || nn2 <= 1e-12 * hn2 {
        return None;
    }
    let x = r.y * h.x - r.x * h.y;
    let y = crate::sqrt(hn2) * r.z;
    let sn = sin_a * x - cos_a * y;
    let cs = cos_a * x + sin_a * y;
    if !(cs > 0.0 && libm::fabs(sn) <= UNIFORM_ATAN_SERIES_MAX * cs) {
        return None;
    }
    let z = sn / cs;
    let z2 = z * z;
    Some(z * atan_over_x::<5>(z2))
}

/// `quat_from_rotvec((0, du, 0)) ⊗ q` with the zero products left out (each component has two
/// non-zero terms, and adding an exact zero is exact). The rotation is the geometry crate's
/// series form ([`nadir_geometry::quat_from_rotvec`]: no sin/cos up to 0.1 rad). Test:
/// `rotate_about_y_matches_product`.
#[inline(always)]
fn rotate_about_y(du: f64, q: &Quat) -> Quat {
    let qy = quat_from_rotvec(&Vec3::new(0.0, du, 0.0));
    let (c, b) = (qy.w, qy.j);
    let (w, x, y, z) = (q.w, q.i, q.j, q.k);
    Quat::new_unchecked(nalgebra::Quaternion::new(
        c * w - b * y,
        c * x + b * z,
        c * y + b * w,
        c * z - b * x,
    ))
}

/// Unit Sun vector from the spacecraft in the orbit frame (onboard ephemeris, parallax
/// corrected with a 1 AU distance).
fn sun_in_orbit(params: &FswParams, t_ns: i64, orb: &OrbitFrameState) -> Option<Vec3> {
    let jd0 = params.epoch_jd_utc;
    let jd_tt = jd0.0 + (jd0.1 + (t_ns as f64 * 1e-9 + params.tt_minus_utc_s) / 86_400.0);
    let s = sun_ephemeris::sun_dir_eci(jd_tt);
    let v = s * consts::AU_M - orb.r_eci_m;
    let n = v.norm();
    if !(n > 0.0 && n.is_finite()) {
        return None;
    }
    Some(orb.q_orbit_from_eci * (v / n))
}

/// Predicted DSS angles and their Jacobian w.r.t. the attitude error δα (rad/rad).
///
/// `α = atan2(s_x, s_z)`, `β = atan2(s_y, s_z)` of `s_sensor = C_sb q_bo s_orbit`. With the
/// attitude error defined by `α_true = α̂ + δα` (rotation of the body w.r.t. the orbit frame),
/// `δs_body = s_body × (R_bo δα) = skew(s_body) R_bo δα`, so
/// `∂(α, β)/∂δα = ∂(α, β)/∂s_sensor · C_sb · skew(s_body) · R_bo`.
/// Returns `None` when the Sun is behind the sensor plane. Test: `dss_jacobian_finite_difference`.
pub fn dss_prediction(
    q_body_from_orbit: &Quat,
    sun_orbit: &Vec3,
    q_sensor_from_body: &Quat,
) -> Option<([f64; 2], [[f64; 3]; 2])> {
    let r_bo: Mat3 = *q_body_from_orbit.to_rotation_matrix().matrix();
    let s_b = q_body_from_orbit * sun_orbit;
    let c_sb: Mat3 = *q_sensor_from_body.to_rotation_matrix().matrix();
    let s_s = c_sb * s_b;
    if s_s.z <= 1e-3 {
        return None;
    }
    let z = [libm::atan2(s_s.x, s_s.z), libm::atan2(s_s.y, s_s.z)];
    let dxz = s_s.x * s_s.x + s_s.z * s_s.z;
    let dyz = s_s.y * s_s.y + s_s.z * s_s.z;
    let da = Vec3::new(s_s.z / dxz, 0.0, -s_s.x / dxz);
    let db = Vec3::new(0.0, s_s.z / dyz, -s_s.y / dyz);
    let j = c_sb * skew(&s_b) * r_bo;
    let ha = j.transpose() * da;
    let hb = j.transpose() * db;
    Some((z, [[ha.x, ha.y, ha.z], [hb.x, hb.y, hb.z]]))
}

/// Argument of latitude u of the position r (angle from the ascending node in the orbit
/// plane, ECI z = pole). `None` for degenerate or equatorial orbits.
fn argument_of_latitude(r: &Vec3, v: &Vec3) -> Option<f64> {
    let h = r.cross(v);
    let node = Vec3::z().cross(&h);
    let (hn, nn) = (h.norm(), node.norm());
    if !(hn > 0.0 && nn > 1e-9 * hn) {
        return None;
    }
    let n = node / nn;
    let m = (h / hn).cross(&n);
    Some(libm::atan2(r.dot(&m), r.dot(&n)))
}

/// `a` wrapped to [−π, π]. For |a| < 2π, `a % 2π` is `a` itself, so the fmod call (~95
/// instructions in libm) is made only beyond that: bit-identical to the plain form (test
/// `wrap_pi_matches_fmod_form`).
fn wrap_pi(a: f64) -> f64 {
    let two_pi = 2.0 * core::f64::consts::PI;
    let mut x = if libm::fabs(a) < two_pi {
        a
    } else {
        a % two_pi
    };
    if x > core::f64::consts::PI {
        x -= two_pi;
    } else if x < -core::f64::consts::PI {
        x += two_pi;
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;
    use nadir_geometry::quat_from_rotvec;

    /// Keplerian-ish r, v of an inclined orbit at argument of latitude `u` (radius and
    /// flight-path angle perturbed so that r·v ≠ 0).
    fn orbit_rv(incl: f64, raan: f64, u: f64, gamma: f64) -> (Vec3, Vec3) {
        let rot = Quat::from_axis_angle(&Vec3::z_axis(), raan)
            * Quat::from_axis_angle(&Vec3::x_axis(), incl)
            * Quat::from_axis_angle(&Vec3::z_axis(), u);
        let r = rot * Vec3::new(7.0e6, 0.0, 0.0);
        let v = rot * Vec3::new(7.5e3 * gamma.sin(), 7.5e3 * gamma.cos(), 0.0);
        (r, v)
    }

    #[test]
    fn uniform_du_fast_matches_reference() {
        let mut n_fast = 0;
        for &incl in &[0.3, 1.2, 1.71, 2.9, 1e-3] {
            for &raan in &[0.0, 2.0, -2.5] {
                for k in 0..40 {
                    let u = -3.1 + 0.157 * k as f64;
                    let (r, v) = orbit_rv(incl, raan, u, 1e-3 * (k as f64 - 20.0));
                    // Uniform angle = u + du_true + many turns (as after 15 orbits).
                    for &du_true in &[0.0, 1e-9, -3e-6, 4e-4, -8e-3, 0.018, -0.03, 1.0] {
                        for &turns in &[0.0, 1.0, 15.0, -2.0] {
                            let u_unif = u + du_true + 2.0 * core::f64::consts::PI * turns;
                            let old = uniform_du_reference(&r, &v, u_unif).unwrap();
                            // Reference angle a, δ = u_unif − a as in the flight software.
                            for &delta in &[0.0, 1e-3, -2.2e-3] {
                                let a = u_unif - delta;
                                match uniform_du_fast(&r, &v, a.cos(), a.sin()) {
                                    Some(e) => {
                                        n_fast += 1;
                                        let du = e + delta;
                                        // The old form rounds u_unif − u at ulp(u_unif)
                                        // (≤ 1.4e-14 at 100 rad); the new one at ulp(a − u).
                                        assert!(
                                            (du - old).abs() < 6e-14,
                                            "i {incl} u {u} du {du_true}: {du:e} vs {old:e}"
                                        );
                                    }
                                    None => assert!(
                                        (old - delta).abs() > 0.019,
                                        "fast form refused a small angle: {old:e}"
                                    ),
                                }
                            }
                        }
                    }
                }
            }
        }
        assert!(n_fast > 10_000, "{n_fast}");
        // Equatorial: no correction from either form.
        let (r, v) = orbit_rv(0.0, 0.3, 0.4, 0.0);
        assert!(uniform_du_reference(&r, &v, 0.5).is_none());
        assert!(uniform_du_fast(&r, &v, 0.5f64.cos(), 0.5f64.sin()).is_none());
    }

    #[test]
    fn uniform_pitch_correction_cycles_match_reference() {
        // The stateful form over cycles (reference refresh every 2 s, anchor at the first
        // call) against the old per-cycle formula.
        let w0 = 1.08e-3;
        let mut st = UniformState::default();
        let mut u0 = None;
        for k in 0..20_000i64 {
            let t_ns = 1_000_000_000 + k * 32_768_000;
            let t = t_ns as f64 * 1e-9;
            // True argument of latitude: mean rate slightly off ω0 plus an eccentricity term.
            let u = -2.0 + 1.0011 * w0 * t + 2e-3 * (w0 * t).sin();
            let (r, v) = orbit_rv(1.71, 0.7, u, 1e-3 * (w0 * t).cos());
            let rv = [r.x, r.y, r.z, v.x, v.y, v.z];
            let du = uniform_pitch_correction(&mut st, w0, t_ns, rv).unwrap();
            let (t0, ua) = *u0.get_or_insert((t_ns, argument_of_latitude(&r, &v).unwrap()));
            let old = uniform_du_reference(&r, &v, ua + w0 * (t_ns - t0) as f64 * 1e-9).unwrap();
            assert!((du - old).abs() < 6e-14, "cycle {k}: {du:e} vs {old:e}");
        }
    }

    #[test]
    fn wrap_pi_matches_fmod_form() {
        fn old(a: f64) -> f64 {
            let two_pi = 2.0 * core::f64::consts::PI;
            let mut x = a % two_pi;
            if x > core::f64::consts::PI {
                x -= two_pi;
            } else if x < -core::f64::consts::PI {
                x += two_pi;
            }
            x
        }
        let pi = core::f64::consts::PI;
        let mut cases = vec![0.0, -0.0, pi, -pi, 2.0 * pi, -2.0 * pi, 1e-300, 94.2, -1e6];
        for k in -4000..4000 {
            let a = k as f64 * 0.00317 + 1e-9 * k as f64;
            cases.push(a);
            cases.push(f64::from_bits(
                (2.0 * pi).to_bits().wrapping_add_signed(k % 7 - 3),
            ));
            cases.push(-f64::from_bits(pi.to_bits().wrapping_add_signed(k % 5 - 2)));
        }
        for a in cases {
            assert_eq!(wrap_pi(a).to_bits(), old(a).to_bits(), "a = {a:e}");
        }
        assert!(wrap_pi(f64::NAN).is_nan() && wrap_pi(f64::INFINITY).is_nan());
    }

    #[test]
    fn rotate_about_y_matches_product() {
        let q = quat_from_rotvec(&Vec3::new(0.3, -1.1, 2.0));
        for du in [0.0, 1e-7, -4e-4, 2e-3, -0.019, 0.05, 1.5] {
            let a = rotate_about_y(du, &q);
            let b = quat_from_rotvec(&Vec3::new(0.0, du, 0.0)) * q;
            assert_eq!(a.into_inner().coords, b.into_inner().coords, "du {du}");
            let g = Quat::from_scaled_axis(Vec3::new(0.0, du, 0.0)) * q;
            assert!((a.into_inner().coords - g.into_inner().coords).abs().max() < 1e-15);
        }
    }

    #[test]
    fn dss_jacobian_finite_difference() {
        // Sun 19° out of the roll–pitch plane, sensor tilted; small attitude.
        let sun_o = Vec3::new(-0.9, 0.2, -0.33).normalize();
        // Sensor boresight 10° away from the Sun line.
        let q_sb = quat_from_rotvec(&Vec3::new(0.1, 0.12, 0.3))
            * Quat::rotation_between(&sun_o, &Vec3::z()).unwrap();
        for (att, tol) in [(Vec3::zeros(), 1e-7), (Vec3::new(2e-3, -1e-3, 4e-3), 1e-2)] {
            let q_bo = q_body_from_orbit_from_angles(&att);
            let (z0, h) = dss_prediction(&q_bo, &sun_o, &q_sb).unwrap();
            let eps = 1e-7;
            for k in 0..3 {
                let mut d = Vec3::zeros();
                d[k] = eps;
                let (zp, _) =
                    dss_prediction(&q_body_from_orbit_from_angles(&(att + d)), &sun_o, &q_sb)
                        .unwrap();
                let (zm, _) =
                    dss_prediction(&q_body_from_orbit_from_angles(&(att - d)), &sun_o, &q_sb)
                        .unwrap();
                for m in 0..2 {
                    let fd = (zp[m] - zm[m]) / (2.0 * eps);
                    // At α̂ = 0 the Jacobian is exact (central difference error ~1e-14/ε);
                    // at α̂ ≠ 0 the additive-angle perturbation differs from the rotation
                    // composition by O(|α̂|) relative (≈0.5% at 0.25°).
                    let row = (h[m][0] * h[m][0] + h[m][1] * h[m][1] + h[m][2] * h[m][2]).sqrt();
                    assert!(
                        (fd - h[m][k]).abs() < tol * row,
                        "att {att:?} angle {m} axis {k}: fd {fd} vs H {}",
                        h[m][k]
                    );
                }
            }
            let _ = z0;
        }
    }
}
