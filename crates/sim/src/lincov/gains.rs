//! The filter's gain sequence, from the flight software's own covariance
//! recursion: its [`AttitudeFilter`] (Φ, Q, H, R as it forms them from its
//! parameters, its propagation over the cycles it counts, its Joseph
//! updates), fed measurements equal to their prediction (zero innovation:
//! the covariance recursion does not depend on the measurements, and every
//! gate passes). The gain of each update is read from its posterior:
//! `K = P⁺ Hᵀ R⁻¹`, exact for the optimal gain the Joseph form applies
//! (sequential scalar updates with independent noises equal the batch one).

use super::schedule::Step;
use nadir_fsw::kf::{idx, AttitudeFilter, FilterParams};
use nalgebra::{SMatrix, SVector};

/// One update's gain columns (12 rows each); the posterior they came from
/// is the filter's covariance after the step ([`Gains::filter`]).
#[derive(Clone, Copy, Debug, Default)]
pub struct StepGains {
    /// ES roll and pitch columns.
    pub es: SMatrix<f64, 12, 2>,
    /// DSS yaw column, when fused.
    pub dss: Option<SVector<f64, 12>>,
    /// SPS ω0E column, when fused.
    pub sps: Option<SVector<f64, 12>>,
}

/// The flight software's filter, driven over the schedule.
#[derive(Clone)]
pub struct Gains {
    filter: AttitudeFilter,
    params: FilterParams,
    dss_sigma_rad: f64,
}

/// The ES measurement rows of the paper's filter (`filter.rs`,
/// `es_update_paper`: `h_roll = e_φ + e_φE`, `h_pitch = e_θ + e_θE`).
pub fn es_rows() -> [SVector<f64, 12>; 2] {
    let mut h = [SVector::<f64, 12>::zeros(); 2];
    h[0][idx::ATT.start] = 1.0;
    h[0][idx::ES_ROLL.start] = 1.0;
    h[1][idx::ATT.start + 1] = 1.0;
    h[1][idx::ES_PITCH.start] = 1.0;
    h
}

impl Gains {
    /// A fresh filter with the scenario's parameters; `dss_sigma_rad` is the
    /// yaw noise the flight software gives the pass's sample (σ_DSS / cos ε).
    pub fn new(params: FilterParams, cycle_s: f64, dss_sigma_rad: f64) -> Self {
        Gains {
            filter: AttitudeFilter::new(params, cycle_s),
            params,
            dss_sigma_rad,
        }
    }

    /// The filter (for its covariance).
    pub fn filter(&self) -> &AttitudeFilter {
        &self.filter
    }

    /// Run one step: `n` cycles, the covariance propagation, then the ES,
    /// DSS and SPS updates the step has, in the flight software's order.
    pub fn step(&mut self, s: &Step, n_cycles: u32) -> StepGains {
        for _ in 0..n_cycles {
            self.filter.propagate_cycle();
        }
        self.filter.propagate_covariance(false);
        self.filter.update_earth_sensor(0.0, 0.0, [0.0; 3]);
        let r_es = self.params.es_noise_rad * self.params.es_noise_rad;
        let h = es_rows();
        let p = self.filter.p();
        let mut es = SMatrix::<f64, 12, 2>::zeros();
        es.set_column(0, &(p * h[0] / r_es));
        es.set_column(1, &(p * h[1] / r_es));
        let dss = s.dss.then(|| {
            self.filter.update_yaw(0.0, self.dss_sigma_rad);
            let r = self.dss_sigma_rad * self.dss_sigma_rad;
            self.filter.p().column(idx::ATT.start + 2) / r
        });
        let sps = s.sps.then(|| {
            self.filter.update_omega0e(0.0);
            let r = self.params.sps_omega0e_noise_rad_s * self.params.sps_omega0e_noise_rad_s;
            self.filter.p().column(idx::OMEGA0E.start) / r
        });
        self.filter.take_attitude_correction();
        StepGains {
            es,
            dss: dss.map(|c| c.into_owned()),
            sps: sps.map(|c| c.into_owned()),
        }
    }
}
