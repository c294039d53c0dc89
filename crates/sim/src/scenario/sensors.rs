//! `[gyro]`, `[earth_sensor]` (the parametric model), `[sun_sensor]` and
//! `[sps]`: the truth sensor models in SI, each checked key by key and
//! then by the model's own `validate`.

use super::error::{
    check, check_arr, check_pos, range_err, sensor_err, short_limit, short_number,
    short_upper_limit, ScenarioError,
};
use super::file::{
    EarthSensorFile, EarthSensorModelKind, EsAxisFile, FovShapeKind, GyroFile, GyroLayoutKind,
    GyroModelKind, IntrusionFile, IntrusionResponseKind, SpsFile, SunSensorFile,
};
use super::time::{s_to_ns, Times};
use nadir_geometry::consts::{RAD_PER_DEG, S_PER_H};
use nadir_truth::sensors::earth_sensor::{EarthSensorConfig, EsGlitch, EsSystematic};
use nadir_truth::sensors::gyro::{GaussMarkovBias, GyroConfig, GyroRandomDrift};
use nadir_truth::sensors::intrusion::{IntrusionConfig, IntrusionResponse};
use nadir_truth::sensors::sps::SpsConfig;
use nadir_truth::sensors::sun_sensor::{mount_from_boresight, DssConfig, FovShape};

/// deg/h → rad/s.
const DEG_H: f64 = RAD_PER_DEG / S_PER_H;

/// Counts per sync interval the gyro bus field holds (the truth model's limit).
const MAX_COUNTS_PER_INTERVAL: f64 = 1.0e9;

/// Lowest sensor rate, Hz.
const MIN_RATE_HZ: f64 = 0.01;

/// A sensor's output rate: at least [`MIN_RATE_HZ`], at most `max_hz`, and
/// at most one sample per flight-software cycle (the cycle takes the latest
/// sample of each sensor, so a faster sensor would be silently decimated).
pub(crate) fn sensor_rate(
    key: &str,
    rate_hz: f64,
    max_hz: f64,
    gyro: &GyroConfig,
) -> Result<f64, ScenarioError> {
    let cycle_hz = 1e9 / gyro.period_ns as f64;
    let hi = max_hz.min(cycle_hz);
    if rate_hz.is_finite() && (MIN_RATE_HZ..=hi).contains(&rate_hz) {
        return Ok(rate_hz);
    }
    let why = if cycle_hz < max_hz {
        format!(
            " (the flight software takes one sample per cycle, gyro.period_ms = {} ms)",
            short_number(gyro.period_ns as f64 * 1e-6)
        )
    } else {
        String::new()
    };
    Err(range_err(
        key,
        rate_hz,
        &format!("{MIN_RATE_HZ} ..= {}{why}", short_upper_limit(hi)),
    ))
}

/// Validate `[gyro]`; the time-series interval must be at least its cycle.
/// Returns the model and its period in seconds.
pub(crate) fn gyro(g: &GyroFile, times: &Times) -> Result<(GyroConfig, f64), ScenarioError> {
    let period_s = check_pos("gyro.period_ms", g.period_ms, 0.0, 1000.0)? * 1e-3;
    if s_to_ns(period_s) < 1 {
        return Err(range_err(
            "gyro.period_ms",
            g.period_ms,
            "1e-6 ..= 1000 (1 ns is the simulation's time resolution)",
        ));
    }
    if s_to_ns(times.interval_s) < s_to_ns(period_s) {
        return Err(range_err(
            "output.interval_s",
            times.interval_s,
            &format!(
                "at least the flight-software cycle, gyro.period_ms = {} ms (rows are \
                 logged from the cycle's telemetry)",
                short_number(g.period_ms)
            ),
        ));
    }
    check_arr(
        "gyro.fixed_drift_deg_h",
        &g.fixed_drift_deg_h,
        -3600.0,
        3600.0,
    )?;
    check_arr("gyro.scale_factor_ppm", &g.scale_factor_ppm, -1.0e5, 1.0e5)?;
    check_arr(
        "gyro.misalignment_urad",
        &g.misalignment_urad,
        -1.0e5,
        1.0e5,
    )?;
    let quantization_deg = check_pos("gyro.quantization_deg", g.quantization_deg, 0.0, 1.0)?;
    let max_rate_deg_s = check_pos("gyro.max_rate_deg_s", g.max_rate_deg_s, 0.0, 1000.0)?;
    // One sync interval at the saturation rate must fit the bus's counts.
    let min_quantum_deg = max_rate_deg_s * period_s / MAX_COUNTS_PER_INTERVAL;
    if quantization_deg <= min_quantum_deg {
        return Err(range_err(
            "gyro.quantization_deg",
            quantization_deg,
            &format!(
                "above {} deg with gyro.max_rate_deg_s = {} and gyro.period_ms = {} (one \
                 sync interval at the saturation rate must stay below 1e9 counts, the bus's \
                 32-bit field)",
                short_limit(min_quantum_deg),
                short_number(max_rate_deg_s),
                short_number(g.period_ms)
            ),
        ));
    }
    let gyro = GyroConfig {
        period_ns: s_to_ns(period_s),
        quantization_rad: quantization_deg * RAD_PER_DEG,
        scale_factor: g.scale_factor_ppm.map(|x| x * 1e-6),
        misalignment_rad: g.misalignment_urad.map(|x| x * 1e-6),
        fixed_drift_rad_s: g.fixed_drift_deg_h.map(|x| x * DEG_H),
        max_rate_rad_s: max_rate_deg_s * RAD_PER_DEG,
        random_drift: random_drift(g)?,
    };
    gyro.validate().map_err(sensor_err)?;
    Ok((gyro, period_s))
}

/// The six-channel layout's per-channel drifts (rad/s), `None` with the body-axis layout
/// (whose `gyro.channel_drift_deg_h` must then be zero: it has no such channels).
pub(crate) fn gyro_channels(g: &GyroFile) -> Result<Option<[f64; 6]>, ScenarioError> {
    check_arr(
        "gyro.channel_drift_deg_h",
        &g.channel_drift_deg_h,
        -3600.0,
        3600.0,
    )?;
    match g.layout {
        GyroLayoutKind::SixChannel => Ok(Some(g.channel_drift_deg_h.map(|x| x * DEG_H))),
        GyroLayoutKind::BodyAxes => match g.channel_drift_deg_h.iter().find(|x| **x != 0.0) {
            None => Ok(None),
            Some(x) => Err(range_err(
                "gyro.channel_drift_deg_h",
                *x,
                "0 with gyro.layout = \"body_axes\" (set gyro.layout = \"six_channel\"; the \
                 body-axis channels' drift is gyro.fixed_drift_deg_h)",
            )),
        },
    }
}

/// The gyro's random drift: white per sample (the paper) or Farrenkopf.
fn random_drift(g: &GyroFile) -> Result<GyroRandomDrift, ScenarioError> {
    Ok(match g.random_drift_model {
        GyroModelKind::White => GyroRandomDrift::White {
            sigma_rad_s: check(
                "gyro.random_drift_deg_h_3sigma",
                g.random_drift_deg_h_3sigma,
                0.0,
                3600.0,
            )? / 3.0
                * DEG_H,
        },
        GyroModelKind::Farrenkopf => {
            let gm_sigma = check(
                "gyro.bias_gm_sigma_deg_h",
                g.bias_gm_sigma_deg_h,
                0.0,
                3600.0,
            )?;
            let gm_tau_h = check_pos("gyro.bias_gm_tau_h", g.bias_gm_tau_h, 0.0, 1.0e5)?;
            GyroRandomDrift::Farrenkopf {
                arw_rad_sqrt_s: check("gyro.arw_deg_sqrt_h", g.arw_deg_sqrt_h, 0.0, 10.0)?
                    * RAD_PER_DEG
                    / 60.0,
                rrw_rad_s_sqrt_s: check("gyro.rrw_deg_h_sqrt_h", g.rrw_deg_h_sqrt_h, 0.0, 100.0)?
                    * RAD_PER_DEG
                    / (S_PER_H * 60.0),
                gauss_markov: (gm_sigma > 0.0).then_some(GaussMarkovBias {
                    sigma_rad_s: gm_sigma * DEG_H,
                    tau_s: gm_tau_h * S_PER_H,
                }),
            }
        }
    })
}

/// A sensor's true mounting misalignment, deg → rad (each component within ±1°).
fn mount_error(key: &str, deg: &[f64; 3]) -> Result<[f64; 3], ScenarioError> {
    Ok(check_arr(key, deg, -1.0, 1.0)?.map(|x| x * RAD_PER_DEG))
}

/// A sensor's time-tag error, ms → s (within ±100 ms).
fn time_tag(key: &str, ms: f64) -> Result<f64, ScenarioError> {
    Ok(check(key, ms, -100.0, 100.0)? * 1e-3)
}

/// One axis's systematic error (`[earth_sensor.roll]` / `[earth_sensor.pitch]`).
fn es_axis(name: &str, a: &EsAxisFile) -> Result<EsSystematic, ScenarioError> {
    let k = |f: &str| format!("earth_sensor.{name}.{f}");
    Ok(EsSystematic {
        amp_2w0_rad: check(&k("amp_2w0_deg"), a.amp_2w0_deg, 0.0, 10.0)? * RAD_PER_DEG,
        phase_2w0_rad: check(&k("phase_2w0_deg"), a.phase_2w0_deg, -360.0, 360.0)? * RAD_PER_DEG,
        amp_1w0_rad: check(&k("amp_1w0_deg"), a.amp_1w0_deg, 0.0, 10.0)? * RAD_PER_DEG,
        phase_1w0_rad: check(&k("phase_1w0_deg"), a.phase_1w0_deg, -360.0, 360.0)? * RAD_PER_DEG,
        bias_rad: check(&k("bias_deg"), a.bias_deg, -10.0, 10.0)? * RAD_PER_DEG,
        amp_3w0_rad: check(&k("amp_3w0_deg"), a.amp_3w0_deg, 0.0, 10.0)? * RAD_PER_DEG,
        phase_3w0_rad: check(&k("phase_3w0_deg"), a.phase_3w0_deg, -360.0, 360.0)? * RAD_PER_DEG,
        amp_2w0_orbit_sigma_rad: check(
            &k("amp_2w0_orbit_sigma_deg"),
            a.amp_2w0_orbit_sigma_deg,
            0.0,
            1.0,
        )? * RAD_PER_DEG,
        coloured_sigma_rad: check(&k("coloured_sigma_deg"), a.coloured_sigma_deg, 0.0, 1.0)?
            * RAD_PER_DEG,
        coloured_tau_s: if a.coloured_sigma_deg > 0.0 {
            check_pos(&k("coloured_tau_s"), a.coloured_tau_s, 0.0, 1.0e6)?
        } else {
            check(&k("coloured_tau_s"), a.coloured_tau_s, 0.0, 1.0e6)?
        },
    })
}

/// `[[earth_sensor.glitches]]`.
fn es_glitches(es: &EarthSensorFile, duration_s: f64) -> Result<Vec<EsGlitch>, ScenarioError> {
    let mut glitches = Vec::with_capacity(es.glitches.len());
    for (i, gl) in es.glitches.iter().enumerate() {
        let k = format!("earth_sensor.glitches[{i}]");
        check(&format!("{k}.t_start_s"), gl.t_start_s, 0.0, duration_s)?;
        if !(gl.t_end_s.is_finite() && gl.t_end_s > gl.t_start_s) {
            return Err(range_err(
                &format!("{k}.t_end_s"),
                gl.t_end_s,
                "> t_start_s",
            ));
        }
        check_arr(&format!("{k}.offset_deg"), &gl.offset_deg, -57.0, 57.0)?;
        glitches.push(EsGlitch {
            t_start_s: gl.t_start_s,
            t_end_s: gl.t_end_s,
            offset_rad: gl.offset_deg.map(|x| x * RAD_PER_DEG),
            invalidate: gl.invalidate,
        });
    }
    Ok(glitches)
}

/// The earth sensor's output rate, Hz (the conical scan: at most 100 Hz).
pub(crate) fn es_rate_hz(es: &EarthSensorFile, gyro: &GyroConfig) -> Result<f64, ScenarioError> {
    let max = match es.model {
        EarthSensorModelKind::Parametric => 1000.0,
        EarthSensorModelKind::Conical => 100.0,
    };
    sensor_rate("earth_sensor.rate_hz", es.rate_hz, max, gyro)
}

/// Validate `[earth_sensor]` as the parametric model (built in every case;
/// used when selected).
pub(crate) fn earth_sensor(
    es: &EarthSensorFile,
    orbit_period_s: f64,
    times: &Times,
    gyro: &GyroConfig,
) -> Result<EarthSensorConfig, ScenarioError> {
    let noise = check(
        "earth_sensor.noise_deg_3sigma",
        es.noise_deg_3sigma,
        0.0,
        5.0,
    )? / 3.0
        * RAD_PER_DEG;
    let cfg = EarthSensorConfig {
        period_ns: s_to_ns(1.0 / es_rate_hz(es, gyro)?),
        noise_sigma_rad: [noise; 2],
        systematic: [es_axis("roll", &es.roll)?, es_axis("pitch", &es.pitch)?],
        orbit_period_s,
        lock_range_rad: check_pos("earth_sensor.lock_range_deg", es.lock_range_deg, 0.0, 90.0)?
            * RAD_PER_DEG,
        glitches: es_glitches(es, times.duration_s)?,
        mount_error_rad: mount_error("earth_sensor.mount_error_deg", &es.mount_error_deg)?,
        time_tag_error_s: time_tag("earth_sensor.time_tag_error_ms", es.time_tag_error_ms)?,
        intrusion: intrusion(&es.intrusion)?,
    };
    cfg.validate().map_err(sensor_err)?;
    Ok(cfg)
}

/// Validate `[earth_sensor.intrusion]` (both earth-sensor models).
fn intrusion(f: &IntrusionFile) -> Result<IntrusionConfig, ScenarioError> {
    let response = |k| match k {
        IntrusionResponseKind::Invalidate => IntrusionResponse::Invalidate,
        IntrusionResponseKind::SpuriousCrossing => IntrusionResponse::SpuriousCrossing,
    };
    let deg = |key: &str, v: f64, hi: f64| check(key, v, 0.0, hi).map(|x| x * RAD_PER_DEG);
    Ok(IntrusionConfig {
        sun: f.sun,
        moon: f.moon,
        sun_response: response(f.sun_response),
        moon_response: response(f.moon_response),
        detector_fov_half_angle_rad: deg(
            "earth_sensor.intrusion.detector_fov_half_angle_deg",
            f.detector_fov_half_angle_deg,
            10.0,
        )?,
        sun_exclusion_rad: deg(
            "earth_sensor.intrusion.sun_exclusion_deg",
            f.sun_exclusion_deg,
            20.0,
        )?,
        moon_exclusion_rad: deg(
            "earth_sensor.intrusion.moon_exclusion_deg",
            f.moon_exclusion_deg,
            20.0,
        )?,
        parametric_error_rad: check_arr(
            "earth_sensor.intrusion.parametric_error_deg",
            &f.parametric_error_deg,
            -10.0,
            10.0,
        )?
        .map(|x| x * RAD_PER_DEG),
    })
}

/// Validate `[sun_sensor]`.
pub(crate) fn sun_sensor(
    ss: &SunSensorFile,
    gyro: &GyroConfig,
) -> Result<DssConfig, ScenarioError> {
    let rate = sensor_rate("sun_sensor.rate_hz", ss.rate_hz, 1000.0, gyro)?;
    let az = check(
        "sun_sensor.boresight_azimuth_deg",
        ss.boresight_azimuth_deg,
        -360.0,
        360.0,
    )?;
    let el = check(
        "sun_sensor.boresight_elevation_deg",
        ss.boresight_elevation_deg,
        -89.0,
        89.0,
    )?;
    let cfg = DssConfig {
        period_ns: s_to_ns(1.0 / rate),
        q_sensor_from_body: mount_from_boresight(az * RAD_PER_DEG, el * RAD_PER_DEG),
        fov_shape: match ss.fov_shape {
            FovShapeKind::Square => FovShape::Square,
            FovShapeKind::Circular => FovShape::Circular,
        },
        fov_half_angle_rad: check_pos(
            "sun_sensor.fov_half_angle_deg",
            ss.fov_half_angle_deg,
            0.0,
            88.9,
        )? * RAD_PER_DEG,
        noise_sigma_rad: check("sun_sensor.noise_deg_3sigma", ss.noise_deg_3sigma, 0.0, 5.0)? / 3.0
            * RAD_PER_DEG,
        lsb_rad: check("sun_sensor.lsb_deg", ss.lsb_deg, 0.0, 1.0)? * RAD_PER_DEG,
        mount_error_rad: mount_error("sun_sensor.mount_error_deg", &ss.mount_error_deg)?,
        bias_rad: check_arr("sun_sensor.bias_deg", &ss.bias_deg, -1.0, 1.0)?
            .map(|x| x * RAD_PER_DEG),
        time_tag_error_s: time_tag("sun_sensor.time_tag_error_ms", ss.time_tag_error_ms)?,
    };
    cfg.validate().map_err(sensor_err)?;
    Ok(cfg)
}

/// Validate `[sps]`: outages inside the run, latency below the runner's
/// 60-fix delivery queue.
pub(crate) fn sps(
    sp: &SpsFile,
    times: &Times,
    gyro: &GyroConfig,
) -> Result<SpsConfig, ScenarioError> {
    let rate = sensor_rate("sps.rate_hz", sp.rate_hz, 1000.0, gyro)?;
    for (i, [a, b]) in sp.outages_s.iter().enumerate() {
        let key = format!("sps.outages_s[{i}]");
        check(&format!("{key}[0]"), *a, 0.0, times.duration_s)?;
        if !(b.is_finite() && *b > *a) {
            return Err(range_err(
                &format!("{key}[1]"),
                b,
                &format!("> the window start {a}"),
            ));
        }
    }
    let cfg = SpsConfig {
        period_ns: s_to_ns(1.0 / rate),
        position_noise_m: check("sps.position_noise_m", sp.position_noise_m, 0.0, 1.0e5)?,
        velocity_noise_m_s: check("sps.velocity_noise_m_s", sp.velocity_noise_m_s, 0.0, 1.0e3)?,
        latency_ns: s_to_ns(check("sps.latency_ms", sp.latency_ms, 0.0, 60_000.0)? * 1e-3),
        outages_s: sp.outages_s.clone(),
        time_tag_error_s: time_tag("sps.time_tag_error_ms", sp.time_tag_error_ms)?,
    };
    cfg.validate().map_err(sensor_err)?;
    if cfg.latency_ns >= 60 * cfg.period_ns {
        return Err(range_err(
            "sps.latency_ms",
            sp.latency_ms,
            &format!(
                "< 60 fix periods ({} ms; the runner's delivery queue)",
                60.0e3 / rate
            ),
        ));
    }
    Ok(cfg)
}
