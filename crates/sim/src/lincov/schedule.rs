//! The update schedule: the flight-software cycles at which the filter
//! updates, as the runner delivers the sensors' messages (docs/model.md
//! §ARCHITECTURE "one simulation event"): an earth-sensor sample at
//! `k · period` reaches the first gyro cycle at or after it (no latency);
//! an SPS fix at `j · period + latency` is fused at the next update; the
//! sun sensor once per orbit, at the first update after the south-pole
//! crossing (argument of latitude −90°, from the epoch's elements and the
//! nodal rate) when `filter.dss_updates = "once_per_orbit"`, else never
//! (LinCov does not model `every_sample`).

use crate::scenario::Scenario;

/// One update step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Step {
    /// Its flight-software cycle.
    pub cycle: u64,
    /// The DSS yaw update is fused.
    pub dss: bool,
    /// An SPS fix is fused.
    pub sps: bool,
}

/// Argument of latitude at the epoch, rad.
fn u0_rad(scn: &Scenario) -> f64 {
    let el = &scn.orbit.elements;
    let e = el.e;
    let ea = el.eccentric_anomaly_rad();
    let nu = 2.0 * ((1.0 + e).sqrt() * (ea / 2.0).sin()).atan2((1.0 - e).sqrt() * (ea / 2.0).cos());
    el.argp_rad + nu
}

/// The times of the south-pole crossings (u = −90°) in `[0, end_s)`, s.
pub fn south_pole_times(scn: &Scenario, end_s: f64) -> Vec<f64> {
    let w = scn.orbit.omega0_rad_s();
    let tau = std::f64::consts::TAU;
    let target = 1.5 * std::f64::consts::PI;
    let first = (target - u0_rad(scn)).rem_euclid(tau) / w;
    let period = tau / w;
    let mut v = Vec::new();
    let mut t = first;
    while t < end_s {
        v.push(t);
        t += period;
    }
    v
}

/// The schedule of `scn` over its duration.
pub fn schedule(scn: &Scenario) -> Vec<Step> {
    let h = scn.gyro.period_ns;
    let es = scn.earth_sensor.period_ns;
    let end = scn.duration_ns;
    let sps_p = scn.sps.period_ns;
    let sps_lat = scn.sps.latency_ns;
    let dss_on = scn.fsw.filter.dss_once_per_orbit;
    let poles: Vec<i64> = if dss_on {
        south_pole_times(scn, end as f64 * 1e-9)
            .into_iter()
            .map(|t| (t * 1e9) as i64)
            .collect()
    } else {
        Vec::new()
    };
    let mut steps = Vec::new();
    let mut next_pole = 0;
    let mut next_fix = 0i64; // index of the next SPS fix not yet fused
                             // The flight software initialises at the first ES sample after the first fix.
    let mut k = 0i64;
    while k * es < sps_lat {
        k += 1;
    }
    let mut last_cycle = None;
    loop {
        let t = k * es;
        let cycle = (t + h - 1) / h;
        let tc = cycle * h;
        if tc > end {
            break;
        }
        k += 1;
        if last_cycle == Some(cycle) {
            continue;
        }
        last_cycle = Some(cycle);
        let mut sps = false;
        while next_fix * sps_p + sps_lat <= tc {
            sps = true;
            next_fix += 1;
        }
        let mut dss = false;
        if next_pole < poles.len() && tc >= poles[next_pole] {
            dss = true;
            next_pole += 1;
        }
        steps.push(Step {
            cycle: cycle as u64,
            dss,
            sps,
        });
    }
    steps
}
