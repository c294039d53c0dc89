//! The flight software's parameters: its Table 1 defaults
//! ([`FswParams::table1`]), then what the scenario says the ground knows and
//! uplinks (orbit period, gyro interval and count, the sun sensor's mount,
//! inertia, wheels, `[uplink]` calibration), then `[control]` and `[filter]`
//! tuning. Validated by building a flight software once.
//!
//! **What the flight software knows is separate from the truth.** Its
//! inertia, the sun sensor's mount and the sensors' noise come from
//! `[knowledge]` — the design values it is told — never from the truth
//! sections, which hold the as-built world: an ideal or a dispersed truth
//! sensor does not retune the filter (`docs/model.md#knowledge-vs-truth`).
//! What it shares with the truth is only what is not an error source: the
//! orbit's nodal period (the ground's orbit determination), the gyro's
//! sync interval and count (its clock and its telemetry format) and the
//! wheels' layout and limits.

use super::error::{check, check_arr, check_pos, ScenarioError};
use super::file::{
    ControlFile, DssUpdates, FaultInjectionFile, FdirFile, FilterFile, KnowledgeFile, UplinkFile,
};
use super::time::{split_jd_utc, tt_minus_utc_s};
use super::{ControlSi, OrbitSi, WheelsSi};
use nadir_fsw::FswParams;
use nadir_geometry::consts::{RAD_PER_DEG, S_PER_H};
use nadir_truth::dynamics::WheelConfig;
use nadir_truth::sensors::gyro::GyroConfig;
use nadir_truth::sensors::sun_sensor::mount_from_boresight;

/// What the flight software's parameters are built from.
pub(crate) struct FswParts<'a> {
    pub epoch: &'a hifitime::Epoch,
    pub orbit: &'a OrbitSi,
    pub gyro: &'a GyroConfig,
    /// `gyro.period_ms` in seconds, as the user's number (not via ns).
    pub gyro_period_s: f64,
    pub knowledge: &'a KnowledgeFile,
    pub wheels: &'a WheelsSi,
    pub wheel_config: &'a WheelConfig,
    pub control: &'a ControlSi,
    pub control_file: &'a ControlFile,
    pub filter_file: &'a FilterFile,
    pub fdir_file: &'a FdirFile,
    pub uplink: &'a UplinkFile,
}

/// The flight software's parameters (the conical sensor's processing is
/// added by [`super::conical`]).
pub(crate) fn fsw_params(p: &FswParts<'_>) -> Result<FswParams, ScenarioError> {
    let mut fsw = FswParams::table1(split_jd_utc(p.epoch));
    let omega0 = p.orbit.omega0_rad_s();
    fsw.orbit.omega0_rad_s = omega0;
    fsw.filter.omega0_rad_s = omega0;
    fsw.tt_minus_utc_s = tt_minus_utc_s(p.epoch);
    fsw.gyro.count_rad = p.gyro.quantization_rad;
    fsw.gyro.interval_s = p.gyro_period_s;
    uplink(&mut fsw, p.uplink)?;
    let k = knowledge(p.knowledge)?;
    fsw.sun_sensor.q_sensor_from_body_wxyz = nadir_geometry::quat_wxyz(&k.dss_mount);
    fsw.control.filter_in_loop_after_s = p.control.filter_in_loop_after_s;
    fsw.control.orbit_rate_compensation = p.control.orbit_rate_compensation;
    fsw.control.inertia_kg_m2 = k.inertia_kg_m2;
    fsw.control.n_wheels = p.wheels.count;
    fsw.control.wheel_torque_max_nm = p.wheels.torque_max_nm;
    fsw.control.wheel_h_max_nms = p.wheels.h_max_nms;
    for (k, a) in p.wheel_config.axes().iter().enumerate() {
        fsw.control.wheel_axes_body[k] = [a.x, a.y, a.z];
    }
    control_tuning(&mut fsw, p.control_file)?;
    filter_tuning(&mut fsw, p.filter_file, &k)?;
    fdir_tuning(&mut fsw.fdir, p.fdir_file)?;
    let q_att = fsw.filter.noise.att_rad2_s;
    let gyro_fdir = p.fdir_file.gyro.as_ref();
    gyro_fdir_tuning(&mut fsw.gyro.redundancy, gyro_fdir, q_att, p.gyro_period_s)?;
    Ok(fsw)
}

/// `[fdir]`'s keys (docs/model.md#fdir), each against its range.
fn fdir_tuning(f: &mut nadir_fsw::fdir::FdirParams, d: &FdirFile) -> Result<(), ScenarioError> {
    let count = |key: &str, v: Option<u32>, lo: u32, hi: u32, into: &mut u32| {
        if let Some(v) = v {
            *into = check(key, f64::from(v), f64::from(lo), f64::from(hi))? as u32;
        }
        Ok::<(), ScenarioError>(())
    };
    let real = |key: &str, v: Option<f64>, lo: f64, hi: f64, into: &mut f64| {
        if let Some(v) = v {
            *into = check(key, v, lo, hi)?;
        }
        Ok::<(), ScenarioError>(())
    };
    if let Some(v) = d.enabled {
        f.enabled = v;
    }
    count(
        "fdir.es_reopen_after",
        d.es_reopen_after,
        0,
        100_000,
        &mut f.es_reopen_after,
    )?;
    count(
        "fdir.dss_reopen_after",
        d.dss_reopen_after,
        0,
        100_000,
        &mut f.dss_reopen_after,
    )?;
    count(
        "fdir.es_fault_after",
        d.es_fault_after,
        1,
        100_000,
        &mut f.es_fault_after,
    )?;
    count(
        "fdir.dss_fault_after",
        d.dss_fault_after,
        1,
        100_000,
        &mut f.dss_fault_after,
    )?;
    count(
        "fdir.es_clear_after",
        d.es_clear_after,
        1,
        100_000,
        &mut f.es_clear_after,
    )?;
    if let Some(v) = d.es_clear_deg {
        f.es_clear_rad = check("fdir.es_clear_deg", v, 0.01, 10.0)? * RAD_PER_DEG;
    }
    real("fdir.es_loss_s", d.es_loss_s, 0.1, 3600.0, &mut f.es_loss_s)?;
    count("fdir.nis_window", d.nis_window, 8, 4096, &mut f.nis_window)?;
    real(
        "fdir.nis_window_z",
        d.nis_window_z,
        2.0,
        10.0,
        &mut f.nis_window_z,
    )?;
    real("fdir.bias_z", d.bias_z, 2.0, 50.0, &mut f.bias_z)?;
    count(
        "fdir.windows_to_declare",
        d.windows_to_declare,
        1,
        100,
        &mut f.windows_to_declare,
    )?;
    real("fdir.settle_s", d.settle_s, 0.0, 1.0e6, &mut f.settle_s)?;
    real(
        "fdir.dss_isolation_s",
        d.dss_isolation_s,
        0.0,
        1.0e6,
        &mut f.dss_isolation_s,
    )?;
    count(
        "fdir.factorise_every",
        d.factorise_every,
        1,
        1000,
        &mut f.factorise_every,
    )?;
    if let Some(v) = d.reacquire_needs_dss {
        f.reacquire_needs_dss = v;
    }
    if let Some(v) = d.reinit_keeps_drift {
        f.reinit_keeps_drift = v;
    }
    if let Some(v) = d.reinit_on_divergence {
        f.reinit_on_divergence = v;
    }
    real(
        "fdir.reinit_holdoff_s",
        d.reinit_holdoff_s,
        0.0,
        1.0e7,
        &mut f.reinit_holdoff_s,
    )?;
    if let Some(v) = d.es_head_disagree_deg {
        f.es_head_disagree_rad = check("fdir.es_head_disagree_deg", v, 0.01, 10.0)? * RAD_PER_DEG;
    }
    count(
        "fdir.es_head_isolate_after",
        d.es_head_isolate_after,
        1,
        100_000,
        &mut f.es_head_isolate_after,
    )?;
    count(
        "fdir.es_head_lost_after",
        d.es_head_lost_after,
        1,
        100_000,
        &mut f.es_head_lost_after,
    )?;
    count(
        "fdir.es_head_clear_after",
        d.es_head_clear_after,
        1,
        100_000,
        &mut f.es_head_clear_after,
    )?;
    Ok(())
}

/// `[fdir.gyro]`'s keys, each against its range (docs/model.md#gyro-redundancy). The two
/// rate thresholds not given are at least [`NOISE_SIGMAS`] times the parity statistic's 1σ
/// from the filter's own angle-random-walk tuning `q_att` (rad²/s): `√(q_att / T)` over the
/// window's length T.
pub(crate) fn gyro_fdir_tuning(
    r: &mut nadir_fsw::gyro_redundancy::RedundancyParams,
    d: Option<&super::file::GyroFdirFile>,
    q_att: f64,
    cycle_s: f64,
) -> Result<(), ScenarioError> {
    let default = super::file::GyroFdirFile::default();
    let d = d.unwrap_or(&default);
    let floor =
        |cycles: u32| NOISE_SIGMAS * (q_att.max(0.0) / (f64::from(cycles) * cycle_s)).sqrt();
    let dph = RAD_PER_DEG / S_PER_H;
    let count = |key: &str, v: Option<u32>, hi: u32, into: &mut u32| {
        if let Some(v) = v {
            *into = check(key, f64::from(v), 1.0, f64::from(hi))? as u32;
        }
        Ok::<(), ScenarioError>(())
    };
    let real = |key: &str, v: Option<f64>, lo: f64, hi: f64, scale: f64, into: &mut f64| {
        if let Some(v) = v {
            *into = check(key, v, lo, hi)? * scale;
        }
        Ok::<(), ScenarioError>(())
    };
    count(
        "fdir.gyro.window_cycles",
        d.window_cycles,
        100_000,
        &mut r.window_cycles,
    )?;
    count(
        "fdir.gyro.strikes",
        d.strikes,
        1000,
        &mut r.strikes_to_isolate,
    )?;
    count(
        "fdir.gyro.spikes",
        d.spikes,
        100_000,
        &mut r.spikes_to_isolate,
    )?;
    count(
        "fdir.gyro.slow_windows",
        d.slow_windows,
        100_000,
        &mut r.slow_windows,
    )?;
    let (rate, slow) = (d.parity_threshold_deg_h, d.slow_threshold_deg_h);
    real(
        "fdir.gyro.parity_threshold_deg_h",
        rate,
        1e-6,
        1e6,
        dph,
        &mut r.rate_threshold_rad_s,
    )?;
    real(
        "fdir.gyro.slow_threshold_deg_h",
        slow,
        1e-6,
        1e6,
        dph,
        &mut r.slow_threshold_rad_s,
    )?;
    let spike = d.spike_threshold_deg;
    real(
        "fdir.gyro.spike_threshold_deg",
        spike,
        1e-9,
        10.0,
        RAD_PER_DEG,
        &mut r.spike_threshold_rad,
    )?;
    let tau = d.bias_time_constant_s;
    real(
        "fdir.gyro.bias_time_constant_s",
        tau,
        1.0,
        1e9,
        1.0,
        &mut r.bias_time_constant_s,
    )?;
    let sd = d.channel_drift_sigma_deg_h;
    real(
        "fdir.gyro.channel_drift_sigma_deg_h",
        sd,
        0.0,
        3600.0,
        dph,
        &mut r.channel_drift_sigma_rad_s,
    )?;
    if rate.is_none() {
        r.rate_threshold_rad_s = r.rate_threshold_rad_s.max(floor(r.window_cycles));
    }
    if slow.is_none() {
        let cycles = r.window_cycles.saturating_mul(r.slow_windows);
        r.slow_threshold_rad_s = r.slow_threshold_rad_s.max(floor(cycles));
    }
    Ok(())
}

/// The parity thresholds' least multiple of their statistic's noise (8σ: with a DTG-class
/// angle random walk, 0.005 deg/√h, the largest slow statistic of a 15-orbit run reached 5.8σ,
/// and the fixed 0.15 deg/h isolated a sound channel in 3 of 10 such runs).
const NOISE_SIGMAS: f64 = 8.0;

/// `[fault_injection]` → the commands the runner sends to the fault-injection port, `(t_ns,
/// command)`: all three `seu_*` keys or none.
pub(crate) fn fault_injection(
    fi: &FaultInjectionFile,
    duration_s: f64,
) -> Result<Vec<(i64, nadir_fsw::fdir::FaultInjection)>, ScenarioError> {
    use nadir_fsw::fdir::FaultInjection;
    let (state, at, value) = match (fi.seu_state, fi.seu_at_s, fi.seu_value) {
        (None, None, None) if fi.seu_overwrite.is_none() => return Ok(Vec::new()),
        (Some(s), Some(a), Some(v)) => (s, a, v),
        _ => {
            return Err(ScenarioError::Range {
                key: "fault_injection".into(),
                value: "incomplete".into(),
                allowed: "seu_state, seu_at_s and seu_value together (seu_overwrite optional)"
                    .into(),
            })
        }
    };
    let index = check("fault_injection.seu_state", f64::from(state), 0.0, 11.0)? as usize;
    let at = check("fault_injection.seu_at_s", at, 0.0, duration_s)?;
    let value = check("fault_injection.seu_value", value, -1.0e3, 1.0e3)?;
    let cmd = if fi.seu_overwrite == Some(true) {
        FaultInjection::StateSet { index, value }
    } else {
        FaultInjection::StateAdd {
            index,
            delta: value,
        }
    };
    Ok(vec![(super::time::s_to_ns(at), cmd)])
}

/// `[knowledge]` in SI.
struct Knowledge {
    inertia_kg_m2: [f64; 3],
    es_noise_rad: f64,
    dss_noise_rad: f64,
    dss_lsb_rad: f64,
    dss_mount: nadir_geometry::Quat,
}

/// Validate `[knowledge]`.
fn knowledge(k: &KnowledgeFile) -> Result<Knowledge, ScenarioError> {
    let key = |f: &str| format!("knowledge.{f}");
    let rad = |v: f64| v * RAD_PER_DEG;
    let az = check(
        &key("sun_sensor_boresight_azimuth_deg"),
        k.sun_sensor_boresight_azimuth_deg,
        -360.0,
        360.0,
    )?;
    let el = check(
        &key("sun_sensor_boresight_elevation_deg"),
        k.sun_sensor_boresight_elevation_deg,
        -89.0,
        89.0,
    )?;
    let es = check(
        &key("earth_sensor_noise_deg_3sigma"),
        k.earth_sensor_noise_deg_3sigma,
        0.0,
        5.0,
    )?;
    let dss = check(
        &key("sun_sensor_noise_deg_3sigma"),
        k.sun_sensor_noise_deg_3sigma,
        0.0,
        5.0,
    )?;
    Ok(Knowledge {
        inertia_kg_m2: check_arr(&key("inertia_kg_m2"), &k.inertia_kg_m2, 1e-3, 1e7)?,
        es_noise_rad: es / 3.0 * RAD_PER_DEG,
        dss_noise_rad: dss / 3.0 * RAD_PER_DEG,
        dss_lsb_rad: rad(check(
            &key("sun_sensor_lsb_deg"),
            k.sun_sensor_lsb_deg,
            0.0,
            1.0,
        )?),
        dss_mount: mount_from_boresight(rad(az), rad(el)),
    })
}

/// `[uplink]`: the ground's gyro calibration.
fn uplink(fsw: &mut FswParams, up: &UplinkFile) -> Result<(), ScenarioError> {
    fsw.gyro.drift_comp_rad_s = check_arr(
        "uplink.gyro_drift_comp_deg_h",
        &up.gyro_drift_comp_deg_h,
        -3600.0,
        3600.0,
    )?
    .map(|x| x * RAD_PER_DEG / S_PER_H);
    fsw.gyro.scale_factor = check_arr(
        "uplink.gyro_scale_factor_ppm",
        &up.gyro_scale_factor_ppm,
        -1.0e5,
        1.0e5,
    )?
    .map(|x| x * 1e-6);
    let k = check_arr(
        "uplink.gyro_misalignment_urad",
        &up.gyro_misalignment_urad,
        -5.0e4,
        5.0e4,
    )?
    .map(|x| x * 1e-6);
    if k != [0.0; 6] {
        fsw.gyro.misalignment = uplinked_misalignment(fsw.gyro.scale_factor, k);
    }
    Ok(())
}

/// The flight software's misalignment correction `M` for an uplinked
/// calibration in the truth gyro's form (docs/model.md#gyro,
/// docs/model.md#gyro-processing): the ground calibrates the sensing matrix
/// `I + S + K` (S = diag(s), K the misalignments `[kU1, kU2, kU3, kL1, kL2,
/// kL3]` of `[[s1, kU1, kU2], [kL1, s2, kU3], [kL2, kL3, s3]]`), and the
/// processing's `(I + M) diag(1/(1 + s))` must invert it:
/// `I + M = (I + S + K)⁻¹ diag(1 + s)`. With the truth's own values the
/// corrected increment is the body increment exactly (to rounding).
pub(crate) fn uplinked_misalignment(s: [f64; 3], k: [f64; 6]) -> [[f64; 3]; 3] {
    use nadir_geometry::Mat3;
    let [ku1, ku2, ku3, kl1, kl2, kl3] = k;
    let g = Mat3::new(
        1.0 + s[0],
        ku1,
        ku2,
        kl1,
        1.0 + s[1],
        ku3,
        kl2,
        kl3,
        1.0 + s[2],
    );
    // |k| ≤ 0.05 and |s| ≤ 0.1 (the ranges above): g is diagonally dominant, invertible.
    let inv = g.try_inverse().unwrap_or_else(Mat3::identity);
    let m =
        inv * Mat3::from_diagonal(&nadir_geometry::Vec3::new(
            1.0 + s[0],
            1.0 + s[1],
            1.0 + s[2],
        )) - Mat3::identity();
    [
        [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
        [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
        [m[(2, 0)], m[(2, 1)], m[(2, 2)]],
    ]
}

/// `[control]`'s optional tuning keys.
fn control_tuning(fsw: &mut FswParams, c: &ControlFile) -> Result<(), ScenarioError> {
    if let Some(v) = c.natural_freq_rad_s {
        fsw.control.natural_freq_rad_s = check_pos("control.natural_freq_rad_s", v, 0.0, 4.99)?;
    }
    if let Some(v) = c.damping {
        fsw.control.damping = check_pos("control.damping", v, 0.0, 5.0)?;
    }
    if let Some(v) = c.handover_blend_s {
        fsw.control.handover_blend_s = check("control.handover_blend_s", v, 0.0, 1.0e6)?;
    }
    if let Some(v) = c.rate_filter_tau_s {
        fsw.control.rate_filter_tau_s = check("control.rate_filter_tau_s", v, 0.0, 1.0e3)?;
    }
    Ok(())
}

/// The smallest earth-sensor noise the filter may assume, 1σ: 0.001° (0.003° 3σ). Far below
/// any horizon sensor (the CO₂ horizon's height varies by kilometres, 0.0175°/km on this
/// orbit) and above the flight software's own model resolution, so a sensor told to be
/// noise-free does not lock the filter out (3e-4° 3σ does: every sample gated, the spacecraft
/// tumbles; docs/model.md#knowledge-vs-truth).
pub const ES_NOISE_FLOOR_DEG_3SIGMA: f64 = 0.003;
/// The smallest sun-sensor noise the filter may assume, 3σ, deg: the same floor.
pub const DSS_NOISE_FLOOR_DEG_3SIGMA: f64 = 0.003;

/// `[filter]`: measurement noises (default: the `[knowledge]` datasheet values, raised to the
/// floors above; an explicit key below its floor is refused), gates, process noises.
fn filter_tuning(fsw: &mut FswParams, fl: &FilterFile, k: &Knowledge) -> Result<(), ScenarioError> {
    let (es_floor, dss_floor) = (
        ES_NOISE_FLOOR_DEG_3SIGMA / 3.0 * RAD_PER_DEG,
        DSS_NOISE_FLOOR_DEG_3SIGMA / 3.0 * RAD_PER_DEG,
    );
    fsw.filter.es_noise_rad = match fl.es_noise_deg_3sigma {
        Some(v) => {
            check(
                "filter.es_noise_deg_3sigma",
                v,
                ES_NOISE_FLOOR_DEG_3SIGMA,
                10.0,
            )? / 3.0
                * RAD_PER_DEG
        }
        None => k.es_noise_rad.max(es_floor),
    };
    fsw.filter.dss_noise_rad = match fl.dss_noise_deg_3sigma {
        Some(v) => {
            check(
                "filter.dss_noise_deg_3sigma",
                v,
                DSS_NOISE_FLOOR_DEG_3SIGMA,
                10.0,
            )? / 3.0
                * RAD_PER_DEG
        }
        None => {
            let q = k.dss_lsb_rad;
            (k.dss_noise_rad.powi(2) + q * q / 12.0)
                .sqrt()
                .max(dss_floor)
        }
    };
    let f = &mut fsw.filter;
    if let Some(u) = fl.dss_updates {
        f.dss_once_per_orbit = u == DssUpdates::OncePerOrbit;
    }
    if let Some(v) = fl.gate_es_nis {
        f.gate_es_nis = check_pos("filter.gate_es_nis", v, 0.0, 1.0e6)?;
    }
    if let Some(v) = fl.gate_dss_nis {
        f.gate_dss_nis = check_pos("filter.gate_dss_nis", v, 0.0, 1.0e6)?;
    }
    if let Some(v) = fl.sps_omega0e_noise_rad_s {
        f.sps_omega0e_noise_rad_s = check_pos("filter.sps_omega0e_noise_rad_s", v, 0.0, 1.0)?;
    }
    if let Some(v) = fl.q_att_rad2_s {
        f.noise.att_rad2_s = check("filter.q_att_rad2_s", v, 0.0, 1.0)?;
    }
    if let Some(v) = fl.q_drift_rad2_s3 {
        f.noise.drift_rad2_s3 = check("filter.q_drift_rad2_s3", v, 0.0, 1.0)?;
    }
    if let Some(v) = fl.q_omega0e_rad2_s5 {
        f.noise.omega0e = check("filter.q_omega0e_rad2_s5", v, 0.0, 1.0)?;
    }
    if let Some(v) = fl.q_es_sys_rad2_s3 {
        f.noise.es_sys = check("filter.q_es_sys_rad2_s3", v, 0.0, 1.0)?;
    }
    augmented_states(&mut f.aug, fl, f.noise.es_sys)
}

/// `[filter]`'s augmented-state options (docs/model.md#kf-augmented). The 1ω0 process noise
/// defaults to the 2ω0 states' divided by 4: the same amplitude random walk in angle
/// (`d E[A²]/dt = q / Ω²`).
fn augmented_states(
    a: &mut nadir_fsw::kf::AugmentParams,
    fl: &FilterFile,
    q_es_sys: f64,
) -> Result<(), ScenarioError> {
    // Sizes up to 1°: beyond any earth- or sun-sensor error (and a larger one tells the filter
    // its sensors are useless). The 1ω0 process noise up to 1e-16 (rad/s)²/s, an amplitude walk
    // of 0.5°/√h; 1e-12 already makes the filter follow the noise.
    let deg = |k: &str, v: Option<f64>| -> Result<f64, ScenarioError> {
        v.map_or(Ok(0.0), |v| Ok(check(k, v, 0.0, 1.0)? * RAD_PER_DEG))
    };
    let (gm, tau) = ("filter.es_gm_sigma_deg", "filter.es_gm_tau_s");
    a.es_gm_sigma_rad = deg(gm, fl.es_gm_sigma_deg)?;
    a.es_gm_tau_s = match (fl.es_gm_tau_s, a.es_gm_sigma_rad > 0.0) {
        (Some(v), true) => check(tau, v, 1.0, 1.0e7)?,
        (Some(_), false) => return Err(needs(tau, gm)),
        (None, true) => {
            return Err(ScenarioError::Range {
                key: tau.into(),
                value: "not given".into(),
                allowed: format!("1 ..= 1e7 s, required when {gm} > 0"),
            })
        }
        (None, false) => 0.0,
    };
    let (h1, q) = ("filter.es_1w0_sigma_deg", "filter.q_es_1w0_rad2_s3");
    a.es_1w0_sigma_rad = deg(h1, fl.es_1w0_sigma_deg)?;
    a.es_1w0_q = match (fl.q_es_1w0_rad2_s3, a.es_1w0_sigma_rad > 0.0) {
        (Some(v), true) => check(q, v, 0.0, 1.0e-16)?,
        (Some(_), false) => return Err(needs(q, h1)),
        (None, _) => q_es_sys / 4.0,
    };
    if let Some(v) = fl.es_bias_consider_sigma_deg {
        let v = check_arr("filter.es_bias_consider_sigma_deg", &v, 0.0, 1.0)?;
        a.es_bias_consider_sigma_rad = v.map(|x| x * RAD_PER_DEG);
    }
    a.dss_bias_consider_sigma_rad = deg(
        "filter.dss_bias_consider_sigma_deg",
        fl.dss_bias_consider_sigma_deg,
    )?;
    Ok(())
}

/// `key` given without the option `owner` that it tunes.
fn needs(key: &str, owner: &str) -> ScenarioError {
    ScenarioError::Range {
        key: key.into(),
        value: "given".into(),
        allowed: format!("only with {owner} > 0 (it tunes that option, which is off)"),
    }
}

/// The scenario key a flight-software parameter is derived from, where
/// there is one (the parameter's own path otherwise, marked as derived).
fn scenario_key(fsw_field: &str) -> String {
    const KEYS: [(&str, &str); 6] = [
        ("control.wheel_axes_body", "wheels.pyramid_elevation_deg"),
        ("control.inertia_kg_m2", "spacecraft.inertia_kg_m2"),
        (
            "sun_sensor.q_sensor_from_body_wxyz",
            "sun_sensor.boresight_azimuth_deg",
        ),
        ("tt_minus_utc_s", "epoch.utc"),
        ("gyro.count_rad", "gyro.quantization_deg"),
        ("gyro.interval_s", "gyro.period_ms"),
    ];
    KEYS.iter().find(|(f, _)| *f == fsw_field).map_or_else(
        || format!("(flight-software parameter) {fsw_field}"),
        |(_, k)| k.to_string(),
    )
}

/// Build a flight software once, so a parameter it refuses is an error now,
/// naming the scenario key it comes from.
pub(crate) fn check_fsw(fsw: &FswParams) -> Result<(), ScenarioError> {
    nadir_fsw::FlightSoftware::new(*fsw)
        .map(|_| ())
        .map_err(|e| ScenarioError::Range {
            key: scenario_key(e.field),
            value: e.value.to_string(),
            allowed: format!("{} (flight-software check of {})", e.allowed, e.field),
        })
}
