//! `[earth_sensor.conical]`: the physical conical-scan earth sensor (truth
//! model) and the flight processing that matches it (the heads' mounts and
//! reference phases, the nominal horizon height and orbit radius), plus the
//! ground segment's prediction of its systematic error, uplinked as
//! correction coefficients ([`ground_fit`]).

use super::error::{check, check_pos, clip, range_err, sensor_err, ScenarioError};
use super::file::{EarthSensorFile, HorizonModelKind};
use super::time::s_to_ns;
use super::OrbitSi;
use nadir_fsw::FswParams;
use nadir_geometry::consts::RAD_PER_DEG;
use nadir_truth::sensors::conical::ConicalEarthSensorConfig;
use nadir_truth::sensors::horizon::HorizonConfig;
use nadir_truth::world::{World, WorldConfig};

/// The conical sensor's truth configuration from `[earth_sensor.conical]`.
fn config(
    es: &EarthSensorFile,
    es_rate_hz: f64,
) -> Result<ConicalEarthSensorConfig, ScenarioError> {
    let c = &es.conical;
    if !(1..=2).contains(&c.n_heads) {
        return Err(range_err(
            "earth_sensor.conical.n_heads",
            c.n_heads,
            "1 or 2",
        ));
    }
    let k = |f: &str| format!("earth_sensor.conical.{f}");
    let h_m = check_pos(&k("horizon_height_km"), c.horizon_height_km, 0.0, 100.0)? * 1e3;
    let base = if c.n_heads == 1 {
        ConicalEarthSensorConfig::default_one_head()
    } else {
        ConicalEarthSensorConfig::default_two_head()
    };
    let cfg = ConicalEarthSensorConfig {
        period_ns: s_to_ns(1.0 / es_rate_hz),
        cone_half_angle_rad: check(&k("cone_half_angle_deg"), c.cone_half_angle_deg, 5.0, 85.0)?
            * RAD_PER_DEG,
        crossing_noise_rad: check(&k("crossing_noise_deg"), c.crossing_noise_deg, 0.0, 5.0)?
            * RAD_PER_DEG,
        phase_quantum_rad: check(&k("phase_quantum_deg"), c.phase_quantum_deg, 0.0, 1.0)?
            * RAD_PER_DEG,
        horizon: match c.horizon_model {
            HorizonModelKind::Seawifs => HorizonConfig::seawifs(h_m),
            HorizonModelKind::Wgs84 => HorizonConfig::wgs84_raised(h_m),
            HorizonModelKind::Spherical => HorizonConfig::spherical(h_m),
        },
        horizon_weather_sigma_m: check(&k("weather_sigma_km"), c.weather_sigma_km, 0.0, 20.0)?
            * 1e3,
        horizon_weather_tau_s: check(&k("weather_tau_s"), c.weather_tau_s, 1.0, 1.0e6)?,
        ..base
    };
    cfg.validate().map_err(sensor_err)?;
    Ok(cfg)
}

/// When `earth_sensor.model = "conical"`: the truth configuration, with the
/// flight software's processing set to match it (and, with
/// `ground_corrections`, the ground's predicted corrections uplinked).
pub(crate) fn conical(
    es: &EarthSensorFile,
    es_rate_hz: f64,
    orbit: &OrbitSi,
    world: &WorldConfig,
    fsw: &mut FswParams,
) -> Result<ConicalEarthSensorConfig, ScenarioError> {
    let c = &es.conical;
    let cfg = config(es, es_rate_hz)?;
    let mut p = fsw.earth_sensor;
    p.cone_half_angle_rad = cfg.cone_half_angle_rad;
    p.n_heads = cfg.n_heads;
    for (ph, th) in p.heads.iter_mut().zip(cfg.heads.iter()) {
        ph.q_head_from_body = th.q_head_from_body;
        ph.reference_phase_rad = th.reference_phase_rad;
    }
    p.nominal_horizon_height_m = c.horizon_height_km * 1e3;
    p.nominal_orbit_radius_m = orbit.a_m;
    p.apply_corrections = false;
    if c.ground_corrections {
        let fits = ground_fit(world, &cfg, &p, orbit.nodal_period_s).map_err(|e| {
            range_err(
                "earth_sensor.conical.cone_half_angle_deg",
                c.cone_half_angle_deg,
                &format!(
                    "a cone whose scan crosses the Earth's horizon on this orbit, so the \
                     ground can predict the systematic error ({}); or set \
                     earth_sensor.conical.ground_corrections = false",
                    clip(&e)
                ),
            )
        })?;
        for (corr, fit) in p.corrections.iter_mut().zip(fits.iter()) {
            corr.cos = fit.cos;
            corr.sin = fit.sin;
            corr.cos_per_sin_dec = fit.cos_per_sin_dec;
            corr.sin_per_sin_dec = fit.sin_per_sin_dec;
            if c.filter_estimates_2w0 {
                *corr = corr.without_harmonic(2);
            }
        }
        p.apply_corrections = true;
    }
    fsw.earth_sensor = p;
    Ok(cfg)
}

/// The ground segment's prediction of the conical sensor's systematic error
/// (truth `ground_predict_corrections` over one nodal period of the
/// scenario's orbit, sampled every 30 s, Sun declination at the epoch),
/// processed by the flight algorithm with its corrections off.
pub(crate) fn ground_fit(
    world: &WorldConfig,
    cfg: &ConicalEarthSensorConfig,
    p: &nadir_fsw::earth_sensor::ConicalProcessingParams,
    period_s: f64,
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
            nadir_fsw::earth_sensor::chords_to_roll_pitch(ch, Some(&nav), &p_off)
        },
    )
    .map_err(|e| format!("{}; {} valid samples", e.allowed, e.value))
}
