//! The ground segment, a stage of the run before the loop: what the ground
//! predicts from the scenario's orbit and the sensor's design and uplinks
//! to the flight software ([`crate::scenario::GroundCorrections`]). Today
//! that is the conical earth sensor's systematic error: truth
//! `ground_predict_corrections` over one nodal period of the scenario's
//! orbit, sampled every 30 s with the Sun's declination at the epoch,
//! processed by the flight algorithm with its corrections off, fitted by
//! harmonics of the argument of latitude and uplinked as correction
//! coefficients (`docs/model.md#conical-earth-sensor`).
//!
//! It may use truth models — the ground has its own models of the world —
//! and hands the flight software only the resulting coefficients, as an
//! uplink would. [`prepare`] runs it once; a run of a scenario not yet
//! prepared runs it itself, so both give the same bits.

use crate::scenario::{range_err, GroundCorrections, Scenario, ScenarioError};
use nadir_truth::sensors::conical::ConicalEarthSensorConfig;
use nadir_truth::world::{World, WorldConfig};

/// The scenario with what the ground uplinks in its flight-software
/// parameters (the scenario itself when there is nothing to uplink). A
/// ground prediction that cannot be made is an error naming the key to
/// change.
pub fn prepare(scn: &Scenario) -> Result<Scenario, ScenarioError> {
    let mut out = scn.clone();
    let GroundCorrections::Conical {
        filter_estimates_2w0,
    } = scn.ground
    else {
        return Ok(out);
    };
    let Some(cfg) = &scn.conical_earth_sensor else {
        return Ok(out);
    };
    let mut p = scn.fsw.earth_sensor;
    let p0 = p;
    let fit =
        |head: Option<usize>| ground_fit(&scn.world, cfg, &p0, scn.orbit.nodal_period_s, head);
    let fits = fit(None).map_err(|e| {
        range_err(
            "earth_sensor.conical.cone_half_angle_deg",
            (cfg.cone_half_angle_rad.to_degrees() * 1e9).round() / 1e9,
            &format!(
                "a cone whose scan crosses the Earth's horizon on this orbit, so the ground \
                 can predict the systematic error ({e}); or set \
                 earth_sensor.conical.ground_corrections = false"
            ),
        )
    })?;
    for (corr, fit) in p.corrections.iter_mut().zip(fits.iter()) {
        corr.cos = fit.cos;
        corr.sin = fit.sin;
        corr.cos_per_sin_dec = fit.cos_per_sin_dec;
        corr.sin_per_sin_dec = fit.sin_per_sin_dec;
        if filter_estimates_2w0 {
            *corr = corr.without_harmonic(2);
        }
    }
    // Each head alone (the flight software flies on one head when FDIR isolates the other):
    // its own table, or none when that head's prediction cannot be made.
    if p.n_heads == 2 {
        for k in 0..2 {
            if let Ok(f) = fit(Some(k)) {
                for ((corr, fit), both) in p.head_corrections[k]
                    .iter_mut()
                    .zip(f.iter())
                    .zip(fits.iter())
                {
                    corr.cos = fit.cos;
                    corr.sin = fit.sin;
                    corr.cos_per_sin_dec = fit.cos_per_sin_dec;
                    corr.sin_per_sin_dec = fit.sin_per_sin_dec;
                    if filter_estimates_2w0 {
                        // Leave in the head's measurement the two-head 2ω0 term the filter
                        // estimates, so that flying on one head does not move what its 2ω0
                        // states track: T_k = E_k − E_both,2ω0.
                        corr.cos[2] -= both.cos[2];
                        corr.sin[2] -= both.sin[2];
                        corr.cos_per_sin_dec[2] -= both.cos_per_sin_dec[2];
                        corr.sin_per_sin_dec[2] -= both.sin_per_sin_dec[2];
                    }
                }
            }
        }
    }
    p.apply_corrections = true;
    out.fsw.earth_sensor = p;
    out.ground = GroundCorrections::Uplinked;
    Ok(out)
}

/// The ground segment's prediction of the conical sensor's systematic error
/// (truth `ground_predict_corrections` over one nodal period of the
/// scenario's orbit, sampled every 30 s, Sun declination at the epoch),
/// processed by the flight algorithm with its corrections off; `head`: that head alone (the
/// other's chord taken as invalid).
fn ground_fit(
    world: &WorldConfig,
    cfg: &ConicalEarthSensorConfig,
    p: &nadir_fsw::earth_sensor::ConicalProcessingParams,
    period_s: f64,
    head: Option<usize>,
) -> Result<[nadir_truth::sensors::conical::GroundHarmonicFit; 2], String> {
    let mut w = World::new(world).map_err(|e| e.to_string())?;
    let sin_dec = w.snapshot().sun_dir_eci.z;
    let n = (period_s / 30.0).ceil() as i64;
    let mut states = Vec::with_capacity(n as usize + 1);
    let cmd = nadir_interfaces::WheelCommand::default();
    for k in 0..=n {
        w.advance_to(k * 30_000_000_000, &cmd);
        let sn = w.snapshot();
        states.push((sn.r_eci_m, sn.v_eci_m_s));
    }
    let mut p_off = *p;
    p_off.apply_corrections = false;
    nadir_truth::sensors::conical::ground_predict_corrections(
        cfg,
        &states,
        sin_dec,
        |ch, r, v, s| {
            let nav = nadir_fsw::earth_sensor::EsNavContext {
                r_eci_m: *r,
                v_eci_m_s: *v,
                sin_sun_dec: s,
            };
            let mut c = *ch;
            if let Some(k) = head {
                c.heads[1 - k].valid = false;
            }
            nadir_fsw::earth_sensor::chords_to_roll_pitch(&c, Some(&nav), &p_off)
        },
    )
    .map_err(|e| format!("{}; {} valid samples", e.allowed, e.value))
}
