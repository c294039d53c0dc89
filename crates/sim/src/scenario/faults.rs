//! `[faults]`: the truth-side hardware faults (docs/model.md#faults), each
//! key checked here against one range and converted to a
//! [`nadir_truth::faults::FaultConfig`]. No `[faults]` section: an empty
//! configuration, and the runner builds no injector.

use super::error::{check, range_err, ScenarioError};
use super::file::{
    EarthSensorModelKind, EsHeadFailureKind, FaultsFile, GyroChannelFailedFile,
    GyroChannelFailureKind, GyroLayoutKind, ScenarioFile, WheelFailureKind,
};
use super::time::{s_to_ns, Times};
use nadir_truth::faults::{
    DssAbsence, EsHeadFailure, EsHeadFault, FaultConfig, GyroChannelFailure, GyroChannelFault,
    WheelFault,
};

/// Validate `[faults]`: times inside the run, a head the conical sensor has,
/// a wheel the spacecraft has.
pub(crate) fn faults(
    f: &ScenarioFile,
    times: &Times,
    n_wheels: usize,
) -> Result<FaultConfig, ScenarioError> {
    let FaultsFile {
        es_head_failed,
        dss_absent,
        wheel_failed,
        gyro_channel_failed,
    } = &f.faults;
    let t_end = times.duration_s;
    let es_head = match es_head_failed {
        None => None,
        Some(h) => {
            let n_heads =
                match f.earth_sensor.model {
                    EarthSensorModelKind::Conical => f.earth_sensor.conical.n_heads,
                    EarthSensorModelKind::Parametric => return Err(range_err(
                        "faults.es_head_failed.head",
                        h.head,
                        "a head of the conical-scan sensor: set earth_sensor.model = \"conical\" \
                         (the parametric sensor has no heads)",
                    )),
                };
            if h.head as usize >= n_heads as usize {
                return Err(range_err(
                    "faults.es_head_failed.head",
                    h.head,
                    &format!(
                        "0 ..= {} (earth_sensor.conical.n_heads = {n_heads})",
                        n_heads - 1
                    ),
                ));
            }
            let t = check("faults.es_head_failed.t_s", h.t_s, 0.0, t_end)?;
            Some(EsHeadFault {
                head: h.head as usize,
                t_start_ns: s_to_ns(t),
                mode: match h.mode {
                    EsHeadFailureKind::Dead => EsHeadFailure::Dead,
                    EsHeadFailureKind::Stuck => EsHeadFailure::Stuck,
                },
            })
        }
    };
    let dss_absent = match dss_absent {
        None => None,
        Some(d) => {
            let t = check("faults.dss_absent.t_s", d.t_s, 0.0, t_end)?;
            let dur = d.duration_s;
            if !(dur.is_finite() && dur > 0.0 && dur <= 1e9) {
                return Err(range_err(
                    "faults.dss_absent.duration_s",
                    dur,
                    "> 0 and ≤ 1e9 s",
                ));
            }
            Some(DssAbsence {
                t_start_ns: s_to_ns(t),
                t_end_ns: s_to_ns(t + dur),
            })
        }
    };
    let wheel = match wheel_failed {
        None => None,
        Some(w) => {
            if w.wheel as usize >= n_wheels {
                return Err(range_err(
                    "faults.wheel_failed.wheel",
                    w.wheel,
                    &format!("0 ..= {} (wheels.count = {n_wheels})", n_wheels - 1),
                ));
            }
            let t = check("faults.wheel_failed.t_s", w.t_s, 0.0, t_end)?;
            let WheelFailureKind::ZeroTorque = w.mode;
            Some(WheelFault {
                wheel: w.wheel as usize,
                t_start_ns: s_to_ns(t),
            })
        }
    };
    let gyro_channel = match gyro_channel_failed {
        None => None,
        Some(g) => Some(gyro_channel(f, g, t_end)?),
    };
    Ok(FaultConfig {
        es_head,
        dss_absent,
        wheel,
        gyro_channel,
    })
}

/// `[faults.gyro_channel_failed]`: a channel of the six-channel layout, the spike in counts.
fn gyro_channel(
    f: &ScenarioFile,
    g: &GyroChannelFailedFile,
    t_end: f64,
) -> Result<GyroChannelFault, ScenarioError> {
    if f.gyro.layout != GyroLayoutKind::SixChannel {
        return Err(range_err(
            "faults.gyro_channel_failed.channel",
            g.channel,
            "a channel of the six-channel gyro: set gyro.layout = \"six_channel\" (with one \
             channel per axis there is no redundant channel to fly on)",
        ));
    }
    if g.channel > 5 {
        return Err(range_err(
            "faults.gyro_channel_failed.channel",
            g.channel,
            "0 ..= 5",
        ));
    }
    let t = check("faults.gyro_channel_failed.t_s", g.t_s, 0.0, t_end)?;
    if g.mode != GyroChannelFailureKind::Spiking {
        let given = [
            ("spike_deg", g.spike_deg),
            ("spike_period_s", g.spike_period_s),
        ];
        if let Some((key, Some(v))) = given.into_iter().find(|(_, v)| v.is_some()) {
            return Err(range_err(
                &format!("faults.gyro_channel_failed.{key}"),
                v,
                "only with mode = \"spiking\" (it sets the spikes)",
            ));
        }
    }
    let mode = match g.mode {
        GyroChannelFailureKind::Dead => GyroChannelFailure::Dead,
        GyroChannelFailureKind::Stuck => GyroChannelFailure::Stuck,
        GyroChannelFailureKind::Spiking => {
            let deg = check(
                "faults.gyro_channel_failed.spike_deg",
                g.spike_deg.unwrap_or(0.01),
                -10.0,
                10.0,
            )?;
            let period = check(
                "faults.gyro_channel_failed.spike_period_s",
                g.spike_period_s.unwrap_or(1.0),
                1e-3,
                1e6,
            )?;
            GyroChannelFailure::Spiking {
                counts: (deg / f.gyro.quantization_deg).round() as i32,
                period_ns: s_to_ns(period),
            }
        }
    };
    Ok(GyroChannelFault {
        channel: g.channel as usize,
        t_start_ns: s_to_ns(t),
        mode,
    })
}
