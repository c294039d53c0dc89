//! The attitude filter: state, covariance, propagation and the per-sensor
//! fusion steps. Control (validity, gating) sits with each update here;
//! the math is in [`super::linear`] and [`super::model`].

use super::augment::{ext, Augment, AugmentParams, Row};
use super::linear::{nis2, update_scalar, update_scalar_sparse, update_two_scalars_sparse};
use super::model::{oscillator_step, propagate, NoiseCache, ProcessNoise};
use super::{idx, Mat12, Vec12};
use crate::FswConfigError;

/// Filter tuning (SI).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FilterParams {
    /// Nominal orbit rate ω0 = 2π / nodal period, rad/s.
    pub omega0_rad_s: f64,
    /// Process-noise spectral densities.
    pub noise: ProcessNoise,
    /// Earth-sensor noise, 1σ per axis, rad.
    pub es_noise_rad: f64,
    /// Sun-sensor noise, 1σ per angle, rad.
    pub dss_noise_rad: f64,
    /// Noise of the SPS-derived ω0E pseudo-measurement, 1σ, rad/s.
    pub sps_omega0e_noise_rad_s: f64,
    /// NIS gate for the 2-axis ES sample (χ², 2 dof).
    pub gate_es_nis: f64,
    /// NIS gate for the 2-angle DSS sample (χ², 2 dof).
    pub gate_dss_nis: f64,
    /// Initial 1σ per state (layout of [`idx`]).
    pub p0_sigma: [f64; idx::N],
    /// Longest covariance propagation without a measurement, s.
    pub max_propagation_s: f64,
    /// Fuse the DSS as a yaw measurement only (the paper's `Z1 = ψ`, docs/model.md#truth-models) rather than as a
    /// two-angle vector measurement of the whole attitude.
    pub dss_yaw_only: bool,
    /// Smallest cos ε (Sun elevation ε above the roll–pitch plane) for a yaw measurement.
    pub dss_min_cos_elevation: f64,
    /// Fuse the DSS once per orbit, at the south-pole crossing (the paper's
    /// Table 1: "DSS update interval: once in orbit (at South Pole)"): the
    /// first accepted sample with the argument of latitude within
    /// [`FilterParams::dss_pass_window_rad`] after −90°, and none again for
    /// half an orbit. `false`: every valid sample.
    pub dss_once_per_orbit: bool,
    /// How far past the south pole (in argument of latitude) the pass's
    /// sample may be, rad.
    pub dss_pass_window_rad: f64,
    /// The augmented states beyond the paper's 12 (all off in the paper's filter;
    /// [`super::augment`]).
    pub aug: AugmentParams,
}

impl FilterParams {
    /// The paper's Table 1 tuning: ES 0.12° 3σ, DSS 0.03° 3σ, gyro white
    /// rate noise 0.05 deg/h per 32.768 ms sample.
    pub fn table1(omega0_rad_s: f64, gyro_interval_s: f64) -> Self {
        let deg = core::f64::consts::PI / 180.0;
        let deg_h = deg / 3600.0;
        // White rate noise σ per sample ⇒ angle random walk density σ² Δt.
        let sigma_rate = 0.05 * deg_h;
        let att_q = sigma_rate * sigma_rate * gyro_interval_s;
        FilterParams {
            omega0_rad_s,
            noise: ProcessNoise {
                att_rad2_s: 4.0 * att_q,
                drift_rad2_s3: 1e-12 * 1e-12,
                omega0e: 2e-12 * 2e-12,
                es_sys: 2e-11 * 2e-11,
            },
            es_noise_rad: 0.04 * deg,
            dss_noise_rad: 0.01 * deg,
            sps_omega0e_noise_rad_s: 3e-8,
            gate_es_nis: 25.0,
            gate_dss_nis: 25.0,
            p0_sigma: [
                1.0 * deg,
                1.0 * deg,
                3.0 * deg,
                10.0 * deg_h,
                10.0 * deg_h,
                10.0 * deg_h,
                1e-5,
                1e-5 * omega0_rad_s,
                0.5 * deg,
                0.5 * deg * 2.0 * omega0_rad_s,
                0.5 * deg,
                0.5 * deg * 2.0 * omega0_rad_s,
            ],
            max_propagation_s: 1.0,
            dss_yaw_only: true,
            dss_min_cos_elevation: 0.3,
            dss_once_per_orbit: true,
            dss_pass_window_rad: 30.0 * deg,
            aug: AugmentParams::default(),
        }
    }

    /// Check every parameter, naming the first bad one.
    pub fn validate(&self) -> Result<(), FswConfigError> {
        let pos = FswConfigError::positive;
        let nonneg = FswConfigError::non_negative;
        pos("filter.omega0_rad_s", self.omega0_rad_s)?;
        nonneg("filter.noise.att_rad2_s", self.noise.att_rad2_s)?;
        nonneg("filter.noise.drift_rad2_s3", self.noise.drift_rad2_s3)?;
        nonneg("filter.noise.omega0e", self.noise.omega0e)?;
        nonneg("filter.noise.es_sys", self.noise.es_sys)?;
        pos("filter.es_noise_rad", self.es_noise_rad)?;
        pos("filter.dss_noise_rad", self.dss_noise_rad)?;
        pos(
            "filter.sps_omega0e_noise_rad_s",
            self.sps_omega0e_noise_rad_s,
        )?;
        pos("filter.gate_es_nis", self.gate_es_nis)?;
        pos("filter.gate_dss_nis", self.gate_dss_nis)?;
        for s in self.p0_sigma {
            pos("filter.p0_sigma", s)?;
        }
        pos("filter.max_propagation_s", self.max_propagation_s)?;
        if !(self.dss_pass_window_rad > 0.0 && self.dss_pass_window_rad <= core::f64::consts::PI) {
            return Err(FswConfigError {
                field: "filter.dss_pass_window_rad",
                value: self.dss_pass_window_rad,
                allowed: "(0, π]",
            });
        }
        if !(self.dss_min_cos_elevation > 0.0 && self.dss_min_cos_elevation < 1.0) {
            return Err(FswConfigError {
                field: "filter.dss_min_cos_elevation",
                value: self.dss_min_cos_elevation,
                allowed: "(0, 1)",
            });
        }
        self.aug.validate()
    }
}

/// Smallest `n` with `f64::from(n) * cycle_s >= max_s` (monotone in `n` for `cycle_s > 0`), or
/// `u32::MAX` if there is none; so `pending >= n` is exactly the time comparison.
fn due_cycles(cycle_s: f64, max_s: f64) -> u32 {
    let holds = |n: u32| f64::from(n) * cycle_s >= max_s;
    let guess = max_s / cycle_s;
    if !(guess.is_finite() && (0.0..4.0e9).contains(&guess)) {
        // Degenerate inputs: the bounds below still give the exact answer.
        return if holds(0) { 0 } else { u32::MAX };
    }
    let mut n = (libm::ceil(guess) as u32).saturating_add(1);
    while n > 0 && holds(n - 1) {
        n -= 1;
    }
    while n < u32::MAX && !holds(n) {
        n += 1;
    }
    n
}

/// Result of fusing one 2-axis sample.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Update2 {
    /// Innovations before the update.
    pub innovation: [f64; 2],
    /// Normalised innovation squared (2 dof).
    pub nis: f64,
    /// Fused (true) or rejected by the gate / numerically (false).
    pub accepted: bool,
    /// The innovation variances `S_00`, `S_11` (for the FDIR's normalised innovations; 0
    /// when not computed).
    pub s_diag: [f64; 2],
}

/// The 12-state filter. Fixed size, no allocation.
#[derive(Clone, Debug)]
pub struct AttitudeFilter {
    params: FilterParams,
    x: Vec12,
    p: Mat12,
    /// Time since the covariance was last propagated, s.
    /// Gyro cycles since the covariance was last propagated (an integer, so Δt is exactly
    /// `n · cycle` and the process-noise cache hits).
    pending_cycles: u32,
    /// Exact oscillator steps over one gyro cycle, precomputed.
    osc_w0: [[f64; 2]; 2],
    osc_2w0: [[f64; 2]; 2],
    cycle_s: f64,
    /// Smallest cycle count `n` with `n · cycle_s ≥ max_propagation_s` (the same predicate as
    /// the time comparison, evaluated once).
    due_cycles: u32,
    q_cache: NoiseCache,
    reopened: u32,
    /// The augmented states, when any option is on (boxed nowhere: fixed size).
    aug: Option<Augment>,
    /// The earth sensor's variance factor (1: both heads; 2: one head, its noise √2 larger).
    es_r_scale: f64,
}

impl AttitudeFilter {
    /// New filter with zero state and the initial covariance of `params`.
    pub fn new(params: FilterParams, cycle_s: f64) -> Self {
        let mut p = Mat12::zeros();
        for i in 0..idx::N {
            p[(i, i)] = params.p0_sigma[i] * params.p0_sigma[i];
        }
        AttitudeFilter {
            params,
            x: Vec12::zeros(),
            p,
            pending_cycles: 0,
            osc_w0: oscillator_step(params.omega0_rad_s, cycle_s),
            osc_2w0: oscillator_step(2.0 * params.omega0_rad_s, cycle_s),
            cycle_s,
            due_cycles: due_cycles(cycle_s, params.max_propagation_s),
            q_cache: NoiseCache::default(),
            reopened: 0,
            aug: params
                .aug
                .any()
                .then(|| Augment::new(params.aug, params.omega0_rad_s)),
            es_r_scale: 1.0,
        }
    }

    /// The earth sensor's measurement variance factor for the next samples: 1 for the
    /// sensor's nominal measurement, 2 when the flight software flies on one head of two
    /// (the two heads' noises average in the nominal one). Non-finite or < 1 is taken as 1.
    pub fn set_es_noise_scale(&mut self, scale: f64) {
        self.es_r_scale = if (1.0..1e6).contains(&scale) {
            scale
        } else {
            1.0
        };
    }

    /// The augmented states, when any option is on.
    pub fn augment(&self) -> Option<&Augment> {
        self.aug.as_ref()
    }

    /// Parameters.
    pub fn params(&self) -> &FilterParams {
        &self.params
    }
    /// State vector.
    pub fn x(&self) -> &Vec12 {
        &self.x
    }
    /// Covariance.
    pub fn p(&self) -> &Mat12 {
        &self.p
    }
    /// Estimated residual drift, body axes, rad/s.
    pub fn drift_rad_s(&self) -> [f64; 3] {
        [
            self.x[idx::DRIFT.start],
            self.x[idx::DRIFT.start + 1],
            self.x[idx::DRIFT.start + 2],
        ]
    }
    /// Estimated ω0E, rad/s.
    pub fn omega0e_rad_s(&self) -> f64 {
        self.x[idx::OMEGA0E.start]
    }
    /// Add to the drift estimate (used when the ground uplinks a new compensation).
    pub fn set_state(&mut self, i: usize, v: f64) {
        if i < idx::N {
            self.x[i] = v;
        }
    }

    /// Advance the deterministic states over one gyro cycle (the attitude is
    /// carried by the quaternion outside; drifts are constant) and book the
    /// time for the next covariance propagation.
    #[inline(always)]
    pub fn propagate_cycle(&mut self) {
        let step = |x: &mut Vec12, s: usize, o: &[[f64; 2]; 2]| {
            let (a, b) = (x[s], x[s + 1]);
            x[s] = o[0][0] * a + o[0][1] * b;
            x[s + 1] = o[1][0] * a + o[1][1] * b;
        };
        step(&mut self.x, idx::OMEGA0E.start, &self.osc_w0);
        step(&mut self.x, idx::ES_ROLL.start, &self.osc_2w0);
        step(&mut self.x, idx::ES_PITCH.start, &self.osc_2w0);
        self.pending_cycles = self.pending_cycles.saturating_add(1);
    }

    /// Gyro cycles booked since the covariance was last propagated.
    pub fn pending_cycles(&self) -> u32 {
        self.pending_cycles
    }

    /// True when the covariance has not been propagated for too long
    /// (`pending · cycle_s ≥ max_propagation_s`, as a cycle count).
    pub fn covariance_due(&self) -> bool {
        self.pending_cycles >= self.due_cycles
    }

    /// [`AttitudeFilter::covariance_due`] as it will be after the next
    /// [`AttitudeFilter::propagate_cycle`] (the flight software's quiet-cycle test, made
    /// before anything is changed).
    pub fn covariance_due_after_cycle(&self) -> bool {
        self.pending_cycles.saturating_add(1) >= self.due_cycles
    }

    /// Propagate the covariance over the time booked since the last call.
    /// Returns true if the covariance had to be repaired.
    pub fn propagate_covariance(&mut self, sps_denied: bool) -> bool {
        let n_cycles = self.pending_cycles;
        let dt = f64::from(n_cycles) * self.cycle_s;
        if dt <= 0.0 {
            return false;
        }
        self.pending_cycles = 0;
        let (phi, q) = self.q_cache.get_model(
            self.params.omega0_rad_s,
            n_cycles,
            self.cycle_s,
            sps_denied,
            &self.params.noise,
        );
        propagate(phi, sps_denied, &mut self.p, q);
        if let Some(a) = self.aug.as_mut() {
            a.propagate(phi, sps_denied);
        }
        self.repair()
    }

    /// Reset the covariance to its initial value if it became non-finite or
    /// lost a positive diagonal (or the state became non-finite). Returns true if it did.
    ///
    /// The covariance is symmetric by construction (every update writes one triangle to both
    /// halves), so the check is the diagonal and the state, without branches, in pairs (2-wide):
    /// `Σ (v − v)` over the diagonal and the state is 0 when every term is finite and NaN
    /// otherwise, and `min P_ii > 0`.
    #[allow(clippy::eq_op)] // `v - v` is the finiteness test (0 or NaN), on purpose.
    fn repair(&mut self) -> bool {
        let d = &self.p.data.0;
        let x = &self.x.data.0[0];
        let mut zero = [0.0f64; 2];
        let mut dmin = [f64::INFINITY; 2];
        for i in (0..idx::N).step_by(2) {
            for l in 0..2 {
                let v = d[i + l][i + l];
                zero[l] += (v - v) + (x[i + l] - x[i + l]);
                dmin[l] = if v < dmin[l] { v } else { dmin[l] };
            }
        }
        let ok = zero[0] + zero[1] == 0.0
            && dmin[0] > 0.0
            && dmin[1] > 0.0
            && self.aug.as_ref().is_none_or(Augment::healthy);
        if !ok {
            self.reset();
        }
        !ok
    }

    /// Back to the initial state and covariance. Out of line and cold: the new filter is a
    /// ~56 kB temporary (the noise table), whose stack probe would otherwise run on every
    /// health check.
    #[cold]
    #[inline(never)]
    fn reset(&mut self) {
        *self = {
            let mut f = AttitudeFilter::new(self.params, self.cycle_s);
            f.pending_cycles = 0;
            f
        };
    }

    /// Fuse a 2-axis measurement `z = z_nom + H x + v` with independent noise
    /// `r` per axis, gated on its NIS.
    pub fn update2(
        &mut self,
        z: [f64; 2],
        z_nom: [f64; 2],
        h: [Vec12; 2],
        r: [f64; 2],
        gate: f64,
    ) -> Update2 {
        let nu = [
            z[0] - z_nom[0] - h[0].dot(&self.x),
            z[1] - z_nom[1] - h[1].dot(&self.x),
        ];
        let ph0 = self.p * h[0];
        let ph1 = self.p * h[1];
        let s = [
            [h[0].dot(&ph0) + r[0], h[0].dot(&ph1)],
            [h[1].dot(&ph0), h[1].dot(&ph1) + r[1]],
        ];
        let nis = match nis2(nu, s) {
            Some(n) => n,
            None => {
                return Update2 {
                    innovation: nu,
                    nis: f64::NAN,
                    accepted: false,
                    s_diag: [s[0][0], s[1][1]],
                }
            }
        };
        // Accepted only when `nis <= gate` holds: a NaN NIS (or gate) is rejected.
        if nis.is_nan() || gate.is_nan() || nis > gate || nu.iter().any(|v| !v.is_finite()) {
            return Update2 {
                innovation: nu,
                nis,
                accepted: false,
                s_diag: [s[0][0], s[1][1]],
            };
        }
        let ok0 = update_scalar(&mut self.x, &mut self.p, &h[0], z[0], z_nom[0], r[0]).is_some();
        let ok1 = update_scalar(&mut self.x, &mut self.p, &h[1], z[1], z_nom[1], r[1]).is_some();
        self.repair();
        Update2 {
            innovation: nu,
            nis,
            accepted: ok0 && ok1,
            s_diag: [s[0][0], s[1][1]],
        }
    }

    /// ES roll/pitch update: `z = α̂ + δα + (φ_E, θ_E) + v` (plus the augmented ES states when
    /// they are on, [`super::augment`]), gated on its NIS.
    pub fn update_earth_sensor(
        &mut self,
        roll_rad: f64,
        pitch_rad: f64,
        att_nominal_rad: [f64; 3],
    ) -> Update2 {
        if self.aug.is_some() {
            self.es_update_augmented([roll_rad, pitch_rad], att_nominal_rad)
        } else {
            self.es_update_paper(roll_rad, pitch_rad, att_nominal_rad)
        }
    }

    /// The paper filter's ES update.
    fn es_update_paper(
        &mut self,
        roll_rad: f64,
        pitch_rad: f64,
        att_nominal_rad: [f64; 3],
    ) -> Update2 {
        // h_roll = e_φ + e_φE, h_pitch = e_θ + e_θE: two non-zeros each, so S, the gate and the
        // two sequential Joseph updates use the sparse forms (covariance written once).

        let (a0, b0) = (idx::ATT.start, idx::ES_ROLL.start);
        let (a1, b1) = (idx::ATT.start + 1, idx::ES_PITCH.start);
        let r = self.params.es_noise_rad * self.params.es_noise_rad * self.es_r_scale;
        let nu = [
            roll_rad - att_nominal_rad[0] - self.x[a0] - self.x[b0],
            pitch_rad - att_nominal_rad[1] - self.x[a1] - self.x[b1],
        ];
        let p = &self.p;
        let s = [
            [
                p[(a0, a0)] + 2.0 * p[(a0, b0)] + p[(b0, b0)] + r,
                p[(a0, a1)] + p[(a0, b1)] + p[(b0, a1)] + p[(b0, b1)],
            ],
            [
                p[(a1, a0)] + p[(b1, a0)] + p[(a1, b0)] + p[(b1, b0)],
                p[(a1, a1)] + 2.0 * p[(a1, b1)] + p[(b1, b1)] + r,
            ],
        ];
        match nis2(nu, s) {
            Some(nis) if nis <= self.params.gate_es_nis && nu.iter().all(|v| v.is_finite()) => {
                let [ok0, ok1] = update_two_scalars_sparse(
                    &mut self.x,
                    &mut self.p,
                    [[a0, b0], [a1, b1]],
                    [[1.0, 1.0], [1.0, 1.0]],
                    [roll_rad, pitch_rad],
                    [att_nominal_rad[0], att_nominal_rad[1]],
                    [r, r],
                )
                .map(|u| u.is_some());
                self.repair();
                Update2 {
                    innovation: nu,
                    nis,
                    accepted: ok0 && ok1,
                    s_diag: [s[0][0], s[1][1]],
                }
            }
            Some(nis) => Update2 {
                innovation: nu,
                nis,
                accepted: false,
                s_diag: [s[0][0], s[1][1]],
            },
            None => Update2 {
                innovation: nu,
                nis: f64::NAN,
                accepted: false,
                s_diag: [s[0][0], s[1][1]],
            },
        }
    }

    /// The ES update with the augmented states: rows `φ + φ_E + g_φ + h_φ + β_φ` and pitch
    /// likewise, gated on the joint NIS, then two sequential Schmidt–Kalman updates.
    fn es_update_augmented(&mut self, z: [f64; 2], att_nominal_rad: [f64; 3]) -> Update2 {
        let row = |a: usize, b: usize, g: usize, h: usize, bias: usize| Row {
            base: ([a, b], [1.0, 1.0]),
            ext: ([g, h, bias], [1.0, 1.0, 1.0]),
        };
        let rows = [
            row(
                idx::ATT.start,
                idx::ES_ROLL.start,
                ext::GM_ROLL,
                ext::H1_ROLL,
                ext::ES_BIAS_ROLL,
            ),
            row(
                idx::ATT.start + 1,
                idx::ES_PITCH.start,
                ext::GM_PITCH,
                ext::H1_PITCH,
                ext::ES_BIAS_PITCH,
            ),
        ];
        let r = self.params.es_noise_rad * self.params.es_noise_rad * self.es_r_scale;
        let dz = [z[0] - att_nominal_rad[0], z[1] - att_nominal_rad[1]];
        self.update2_augmented(rows, dz, r, self.params.gate_es_nis)
    }

    /// A gated two-row update of the joint state (the augmented filter's [`Self::update2`]).
    fn update2_augmented<const M: usize, const L: usize>(
        &mut self,
        rows: [Row<M, L>; 2],
        dz: [f64; 2],
        r: f64,
        gate: f64,
    ) -> Update2 {
        let Some(a) = self.aug.as_mut() else {
            return Update2::default();
        };
        let u = [a.ph(&self.p, &rows[0]), a.ph(&self.p, &rows[1])];
        let nu = [
            dz[0] - a.predict(&self.x, &rows[0]),
            dz[1] - a.predict(&self.x, &rows[1]),
        ];
        let s01 = Augment::dot(&rows[0], &u[1].base, &u[1].ext);
        let s = [
            [Augment::dot(&rows[0], &u[0].base, &u[0].ext) + r, s01],
            [s01, Augment::dot(&rows[1], &u[1].base, &u[1].ext) + r],
        ];
        let nis = nis2(nu, s).unwrap_or(f64::NAN);
        let pass = nis <= gate && nu.iter().all(|v| v.is_finite());
        let accepted = pass
            && a.update(&mut self.x, &mut self.p, &rows[0], dz[0], r)
                .is_some()
            && a.update(&mut self.x, &mut self.p, &rows[1], dz[1], r)
                .is_some();
        if pass {
            self.repair();
        }
        Update2 {
            innovation: nu,
            nis,
            accepted,
            s_diag: [s[0][0], s[1][1]],
        }
    }

    /// DSS yaw update: `δψ_meas = δψ + v` with the measured yaw offset `dpsi_rad` (predicted
    /// minus measured Sun azimuth in the body roll–pitch plane) and noise `sigma_rad`
    /// (σ_DSS / cos ε). Returns (innovation, NIS, accepted).
    pub fn update_yaw(&mut self, dpsi_rad: f64, sigma_rad: f64) -> (f64, f64, bool) {
        let r = sigma_rad * sigma_rad;
        if self.aug.is_some() {
            return self.yaw_update_augmented(dpsi_rad, r);
        }
        let nu = dpsi_rad - self.x[idx::ATT.start + 2];
        let s = self.p[(2, 2)] + r;
        let nis = nu * nu / s;
        let ok = nis.is_finite()
            && nis <= self.params.gate_dss_nis
            && update_scalar_sparse(
                &mut self.x,
                &mut self.p,
                [idx::ATT.start + 2],
                [1.0],
                dpsi_rad,
                0.0,
                r,
            )
            .is_some();
        (nu, nis, ok)
    }

    /// The yaw update with the augmented states: `ψ + β_ψ` (β_ψ a consider state).
    fn yaw_update_augmented(&mut self, dpsi_rad: f64, r: f64) -> (f64, f64, bool) {
        let Some(a) = self.aug.as_mut() else {
            return (f64::NAN, f64::NAN, false);
        };
        let row = Row {
            base: ([idx::ATT.start + 2], [1.0]),
            ext: ([ext::DSS_BIAS], [1.0]),
        };
        let u = a.ph(&self.p, &row);
        let nu = dpsi_rad - a.predict(&self.x, &row);
        let nis = nu * nu / (Augment::dot(&row, &u.base, &u.ext) + r);
        let ok = nis.is_finite()
            && nis <= self.params.gate_dss_nis
            && a.update(&mut self.x, &mut self.p, &row, dpsi_rad, r)
                .is_some();
        if ok {
            self.repair();
        }
        (nu, nis, ok)
    }

    /// Re-open the attitude covariance to its initial value (correlations dropped).
    pub fn reopen_attitude(&mut self) {
        self.reopen_attitude_axes(idx::ATT);
    }

    /// Re-open the attitude rows and columns `axes` (a sub-range of [`idx::ATT`]) to their
    /// initial variances, correlations dropped.
    pub fn reopen_attitude_axes(&mut self, axes: core::ops::Range<usize>) {
        // idx::ATT starts at 0: only the end needs bounding.
        let axes = axes.start..axes.end.min(idx::ATT.end);
        for i in axes {
            for j in 0..idx::N {
                self.p[(i, j)] = 0.0;
                self.p[(j, i)] = 0.0;
            }
            self.p[(i, i)] = self.params.p0_sigma[i] * self.params.p0_sigma[i];
        }
        if let Some(a) = self.aug.as_mut() {
            a.decorrelate_attitude();
        }
        self.reopened += 1;
    }

    /// Add `shift` (body axes, rad/s) to the drift estimate: the drift the gyro increments
    /// carry changed by that known amount (a gyro channel isolated, its solution re-formed).
    pub fn shift_drift(&mut self, shift: &nadir_geometry::Vec3) {
        let d = idx::DRIFT.start;
        for i in 0..3 {
            self.x[d + i] += shift[i];
        }
    }

    /// Add `cov` (3×3, symmetric positive semi-definite) to the drift block of the covariance:
    /// the drift the filter estimates has changed by an unknown amount of that covariance
    /// (a gyro channel isolated). Correlations are kept.
    pub fn add_drift_covariance(&mut self, cov: &nadir_geometry::Mat3) {
        let d = idx::DRIFT.start;
        for i in 0..3 {
            for j in 0..3 {
                self.p[(d + i, d + j)] += cov[(i, j)];
            }
        }
        self.repair();
    }

    /// Number of times the attitude covariance was re-opened.
    pub fn n_reopened(&self) -> u32 {
        self.reopened
    }

    /// The innovation and NIS an ES sample would have against the paper's rows (`φ + φ_E`,
    /// `θ + θ_E`), without fusing it: the FDIR's consistency test of an isolated earth sensor.
    pub fn es_innovation_dry(
        &self,
        roll_rad: f64,
        pitch_rad: f64,
        att_nominal_rad: [f64; 3],
    ) -> ([f64; 2], f64) {
        let (a0, b0) = (idx::ATT.start, idx::ES_ROLL.start);
        let (a1, b1) = (idx::ATT.start + 1, idx::ES_PITCH.start);
        let r = self.params.es_noise_rad * self.params.es_noise_rad * self.es_r_scale;
        let nu = [
            roll_rad - att_nominal_rad[0] - self.x[a0] - self.x[b0],
            pitch_rad - att_nominal_rad[1] - self.x[a1] - self.x[b1],
        ];
        let p = &self.p;
        let s01 = p[(a0, a1)] + p[(a0, b1)] + p[(b0, a1)] + p[(b0, b1)];
        let s = [
            [p[(a0, a0)] + 2.0 * p[(a0, b0)] + p[(b0, b0)] + r, s01],
            [s01, p[(a1, a1)] + 2.0 * p[(a1, b1)] + p[(b1, b1)] + r],
        ];
        (nu, nis2(nu, s).unwrap_or(f64::NAN))
    }

    /// FDIR re-initialisation: the initial state and covariance (the drift estimate kept when
    /// `keep_drift`); the attitude itself is the caller's (it lives in the quaternion).
    pub fn reinitialise(&mut self, keep_drift: bool) {
        let drift = self.drift_rad_s();
        let reopened = self.reopened;
        self.reset();
        self.reopened = reopened;
        if keep_drift && drift.iter().all(|v| v.is_finite()) {
            for (k, d) in drift.iter().enumerate() {
                self.x[idx::DRIFT.start + k] = *d;
            }
        }
    }

    /// The covariance health check of [`crate::fdir::covariance_healthy`] on P (12 × 12).
    pub fn covariance_healthy(&self, factorise: bool) -> bool {
        crate::fdir::covariance_healthy(&self.p.data.0, factorise)
            && self.aug.as_ref().is_none_or(Augment::healthy)
    }

    /// Ground test command: overwrite one covariance element `P[row][col]` only (its
    /// symmetric partner is left as it is: an upset of one memory word). `false` when out of
    /// range.
    pub fn upset_covariance(&mut self, row: usize, col: usize, value: f64) -> bool {
        if row < idx::N && col < idx::N {
            self.p[(row, col)] = value;
            true
        } else {
            false
        }
    }

    /// DSS two-angle update with the attitude Jacobian `h_att` (2×3, rad/rad)
    /// and the angles predicted from the nominal attitude.
    pub fn update_sun_sensor(
        &mut self,
        z: [f64; 2],
        z_nom: [f64; 2],
        h_att: [[f64; 3]; 2],
    ) -> Update2 {
        let mut h = [Vec12::zeros(), Vec12::zeros()];
        for (row, ha) in h.iter_mut().zip(h_att.iter()) {
            for (j, v) in ha.iter().enumerate() {
                row[idx::ATT.start + j] = *v;
            }
        }
        let r = self.params.dss_noise_rad * self.params.dss_noise_rad;
        let gate = self.params.gate_dss_nis;
        if self.aug.is_some() {
            // Two angles on the attitude only (the yaw bias is the yaw-only measurement's).
            let rows = h_att.map(|ha| Row {
                base: ([0, 1, 2], ha),
                ext: ([], []),
            });
            self.update2_augmented(rows, [z[0] - z_nom[0], z[1] - z_nom[1]], r, gate)
        } else {
            self.update2(z, z_nom, h, [r, r], gate)
        }
    }

    /// SPS-derived ω0E pseudo-measurement (no gate: SPS is trusted when valid).
    pub fn update_omega0e(&mut self, omega0e_sps_rad_s: f64) -> bool {
        if !omega0e_sps_rad_s.is_finite() {
            return false;
        }
        let r = self.params.sps_omega0e_noise_rad_s * self.params.sps_omega0e_noise_rad_s;
        if let Some(a) = self.aug.as_mut() {
            let row = Row {
                base: ([idx::OMEGA0E.start], [1.0]),
                ext: ([], []),
            };
            let ok = a
                .update(&mut self.x, &mut self.p, &row, omega0e_sps_rad_s, r)
                .is_some();
            self.repair();
            return ok;
        }
        let ok = update_scalar_sparse(
            &mut self.x,
            &mut self.p,
            [idx::OMEGA0E.start],
            [1.0],
            omega0e_sps_rad_s,
            0.0,
            r,
        )
        .is_some();
        self.repair();
        ok
    }

    /// Take the accumulated attitude error (to fold into the attitude
    /// quaternion) and reset it to zero.
    pub fn take_attitude_correction(&mut self) -> [f64; 3] {
        let c = [self.x[0], self.x[1], self.x[2]];
        self.x[0] = 0.0;
        self.x[1] = 0.0;
        self.x[2] = 0.0;
        c
    }

    /// 1σ per state.
    pub fn sigma(&self) -> [f64; idx::N] {
        let mut s = [0.0; idx::N];
        for (i, v) in s.iter_mut().enumerate() {
            *v = crate::sqrt(self.p[(i, i)].max(0.0));
        }
        s
    }

    /// [`AttitudeFilter::sigma`] and [`AttitudeFilter::cov_att_drift`] written in place (the
    /// telemetry fields), without the by-value copies.
    pub fn write_covariance_telemetry(&self, sigma: &mut [f64; idx::N], cov: &mut [[f64; 6]; 6]) {
        let pd = &self.p.data.0;
        for (i, v) in sigma.iter_mut().enumerate() {
            *v = crate::sqrt(pd[i][i].max(0.0));
        }
        // P symmetric: row i = column i.
        for (row, col) in cov.iter_mut().zip(pd.iter()) {
            row.copy_from_slice(&col[..6]);
        }
    }

    /// Covariance of attitude and drift (6×6).
    pub fn cov_att_drift(&self) -> [[f64; 6]; 6] {
        let mut c = [[0.0; 6]; 6];
        for (i, row) in c.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = self.p[(i, j)];
            }
        }
        c
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn due_cycles_equals_the_time_comparison() {
        for (c, m) in [
            (0.032768, 1.0),
            (0.032768, 0.032768 * 30.0),
            (0.25, 1.0),
            (0.1, 0.3),
        ] {
            let n = due_cycles(c, m);
            assert!(f64::from(n) * c >= m, "c={c} m={m} n={n}");
            assert!(n == 0 || f64::from(n - 1) * c < m, "c={c} m={m} n={n}");
        }
        // 1 s at 32.768 ms: 31 cycles (30.5 exact).
        assert_eq!(due_cycles(0.032768, 1.0), 31);
    }

    #[test]
    fn repair_flags_and_resets_a_bad_covariance_or_state_and_telemetry_copy() {
        let w0 = 2.0 * core::f64::consts::PI / 6080.929;
        let dt = 0.032768;
        let params = FilterParams::table1(w0, dt);
        let fresh = AttitudeFilter::new(params, dt);
        let mut f = fresh.clone();
        for _ in 0..8 {
            f.propagate_cycle();
        }
        assert!(!f.propagate_covariance(false), "healthy covariance");
        assert!(!f.repair());
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -1e-9, 0.0] {
            for i in [0, 5, 11] {
                let mut g = f.clone();
                g.p[(i, i)] = bad;
                assert!(g.repair(), "P[{i}][{i}] = {bad} must be flagged");
                assert_eq!(g.p(), fresh.p(), "reset to the initial covariance");
                let mut g = f.clone();
                g.set_state(i, bad);
                let flagged = g.repair();
                assert_eq!(flagged, !bad.is_finite(), "x[{i}] = {bad}");
            }
        }
        // The in-place telemetry copy equals the by-value accessors (after an update, so P has
        // off-diagonal terms).
        let mut h = f.clone();
        h.update_earth_sensor(1e-3, -2e-3, [0.0; 3]);
        let (mut sig, mut cov) = ([0.0; idx::N], [[0.0; 6]; 6]);
        h.write_covariance_telemetry(&mut sig, &mut cov);
        assert_eq!(sig, h.sigma());
        assert_eq!(cov, h.cov_att_drift());
        assert!(cov[0][3] != 0.0);
        // Through the public path: a non-finite state is flagged by the next propagation.
        let mut g = f.clone();
        g.set_state(7, f64::NAN);
        g.propagate_cycle();
        assert!(g.propagate_covariance(false));
        assert!(g.x().iter().all(|v| *v == 0.0));
    }
}
