//! The metrics of one run, cycle by cycle: what [`crate::run`] accumulates
//! at every flight-software cycle of the steady-state window, and the
//! batched truth side that makes it cheap.
//!
//! ## Every flight-software cycle with t ≥ steady-state start (docs/model.md#metrics)
//! The truth w.r.t. the true orbit frame (the Gibbs vector of
//! `q_body_from_orbit`, roll/pitch/yaw, body rate w.r.t. the orbit frame,
//! `h/r²`) comes from the rotation-matrix method of
//! [`TruthSnapshot::orbit_relative`] (the body-from-orbit rotation matrix
//! from shared norms and cross product; the same values as the snapshot's
//! step-by-step helpers to rounding). Every cycle is accumulated, but in
//! batches of [`TRUTH_BATCH`] cycles: each cycle stores its inputs, and a
//! full batch (or the end of the run) computes the truth side of all of
//! them in one vectorised loop (`truth_batch`) and pushes the cycles in
//! order (the same samples, the same sums in the same order).
//! * estimation error `e = rotvec(q_true_body_from_orbit · q_est_body_from_orbit⁻¹)`
//!   (the rotation from the estimated to the true body, body axes; ≈ est − true),
//!   with `q_est_body_from_orbit` from the telemetry's roll/pitch/yaw estimate,
//!   evaluated on Gibbs vectors by the trig-free series of
//!   `nadir_truth::small_angle` ([`estimation_error_rel`]; the quaternion
//!   form [`estimation_error_q`] beyond 0.1 rad);
//! * residual drift = telemetry drift estimate (uplinked compensation + filter residual) − true drift;
//! * pointing error = true roll/pitch/yaw w.r.t. the true orbit frame;
//! * drift rate = true body rate w.r.t. the true orbit frame;
//! * NEES of [e, residual drift] against `telemetry.cov_att_drift`, evaluated
//!   every [`NEES_DECIMATION`]-th cycle (consecutive cycles are almost
//!   perfectly correlated; this keeps the loop cheap);
//! * NIS of each applied ES / DSS update (telemetry);
//! * ω0E vs the SPS-derived pitch-rate variation `−ω_y,SPS − ω0` and vs the
//!   truth `h/r² − ω0` (count, mean, RMS, max: [`crate::metrics::Moments`],
//!   each pair pushed together).
//!
//! The four 3-vector metrics are pushed together as the 12 lanes of one
//! [`crate::metrics::Lanes`], a batch at a time
//! ([`crate::metrics::Lanes::push_columns`]).
//!
//! [`MetricSet::PointingOnly`] (the no-orbit-rate-compensation comparison
//! run, [`run_metrics`]) accumulates the pointing error and the counters only.
//!

use super::{nees6, Axes3, AxesView, ChiSquareStat, LaneMoments, Lanes, Moments};
use nadir_fsw::{OrbitSource, Telemetry};
use nadir_geometry::{Quat, Vec3};
use nadir_truth::small_angle;
use nadir_truth::{OrbitRelative, TruthSnapshot};

/// NEES is evaluated every this many flight-software cycles.
pub const NEES_DECIMATION: u64 = 8;

/// Streaming metrics of one run.
#[derive(Clone, Debug)]
// Cache-line aligned, as the truth `World` (16-byte loads never split a line).
#[repr(align(64))]
pub struct RunMetrics {
    /// The 3-vector metrics of [`MetricSet::Full`], pushed together (one
    /// finiteness test, one pass): lanes [`LANE_EST`] estimation error (rad),
    /// [`LANE_RES`] residual drift (rad/s), [`LANE_PNT`] pointing error (rad),
    /// [`LANE_DRIFT`] drift rate (body w.r.t. orbit, rad/s). Read through
    /// [`Self::estimation_error`] etc.
    vectors: Lanes<12>,
    /// The pointing error of [`MetricSet::PointingOnly`], rad.
    pointing_only: Axes3,
    /// NEES (6 dof).
    pub nees: ChiSquareStat,
    /// ES NIS (2 dof).
    pub es_nis: ChiSquareStat,
    /// DSS NIS (2 dof).
    pub dss_nis: ChiSquareStat,
    /// [SPS-derived ω0E variation, ω0E estimate − it], rad/s (pushed together).
    omega0e_sps_pair: LaneMoments<2>,
    /// [truth ω0E variation `h/r² − ω0`, ω0E estimate − it], rad/s.
    omega0e_truth_pair: LaneMoments<2>,
    /// Flight-software cycles run.
    pub n_cycles: u64,
    /// Cycles in the steady-state window.
    pub n_cycles_steady: u64,
    /// Of those, the cycles with the filter in the control loop.
    pub n_cycles_steady_filter_in_loop: u64,
    /// ES updates applied / gated, DSS updates applied / gated (final telemetry counters).
    pub es_updates: u32,
    /// ES samples gated.
    pub es_gated: u32,
    /// DSS updates.
    pub dss_updates: u32,
    /// DSS samples gated.
    pub dss_gated: u32,
    /// Cycles with a covariance repair.
    pub covariance_resets: u64,
    /// FDIR: the mode transitions and the final status.
    pub fdir: FdirRecord,
    /// What is accumulated per steady-state cycle.
    pub set: MetricSet,
    /// The cycles not yet pushed ([`MetricSet::Full`]): their truth-side
    /// metrics are computed [`TRUTH_BATCH`] at a time.
    batch: Box<CycleBatch>,
    /// The windowed pointing indices, when the run computes them.
    pub windowed: Option<Box<super::windowed::Windowed>>,
}

/// The flight software's mode transitions (at most [`FdirRecord::MAX_TRANSITIONS`] kept, all
/// counted) and its final FDIR status.
#[derive(Clone, Debug, Default)]
pub struct FdirRecord {
    /// The mode of the latest cycle.
    pub prev_mode: nadir_fsw::Mode,
    /// `(t_ns, from, to)`, the first [`FdirRecord::MAX_TRANSITIONS`].
    pub transitions: Vec<(i64, nadir_fsw::Mode, nadir_fsw::Mode)>,
    /// Every transition.
    pub n_transitions: u64,
    /// The FDIR status of the run's last cycle.
    pub status: nadir_fsw::fdir::FdirStatus,
    /// The six-channel gyro's redundancy status at the run's last cycle.
    pub gyro: nadir_fsw::gyro_redundancy::RedundancyStatus,
    /// The telemetry `wheel_failed` of the latest cycle.
    pub prev_wheel_failed: [bool; 4],
    /// When the controller's tachometer monitor declared each wheel failed, ns.
    pub wheel_failed_t_ns: [Option<i64>; 4],
}

impl FdirRecord {
    /// Transitions kept (a run that flips modes more often is counted, not listed).
    pub const MAX_TRANSITIONS: usize = 64;

    /// The mode changed at `t_ns`.
    #[cold]
    pub(crate) fn transition(&mut self, t_ns: i64, to: nadir_fsw::Mode) {
        if self.transitions.len() < Self::MAX_TRANSITIONS {
            self.transitions.push((t_ns, self.prev_mode, to));
        }
        self.n_transitions += 1;
        self.prev_mode = to;
    }

    /// The telemetry's failed wheels changed at `t_ns` (a wheel declared failed).
    #[cold]
    pub(crate) fn wheels_failed(&mut self, t_ns: i64, failed: [bool; 4]) {
        for (w, f) in failed.iter().enumerate() {
            if *f && !self.prev_wheel_failed[w] {
                self.wheel_failed_t_ns[w].get_or_insert(t_ns);
            }
        }
        self.prev_wheel_failed = failed;
    }
}

/// Which metrics a run accumulates.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MetricSet {
    /// Every metric (docs/model.md#metrics).
    Full,
    /// The pointing error only (and the cycle counters): what the
    /// no-orbit-rate-compensation comparison run's claim reads. The other
    /// statistics stay empty (NaN).
    PointingOnly,
}

impl RunMetrics {
    pub(crate) fn new(dss_nis_dof: usize, set: MetricSet) -> Self {
        RunMetrics {
            vectors: Lanes::new(),
            pointing_only: Axes3::new(),
            nees: ChiSquareStat::new(6),
            es_nis: ChiSquareStat::new(2),
            dss_nis: ChiSquareStat::new(dss_nis_dof),
            omega0e_sps_pair: LaneMoments::new(),
            omega0e_truth_pair: LaneMoments::new(),
            n_cycles: 0,
            n_cycles_steady: 0,
            n_cycles_steady_filter_in_loop: 0,
            es_updates: 0,
            es_gated: 0,
            dss_updates: 0,
            dss_gated: 0,
            covariance_resets: 0,
            fdir: FdirRecord::default(),
            set,
            batch: Box::new(CycleBatch::new()),
            windowed: None,
        }
    }

    /// Estimation error, rad (empty for [`MetricSet::PointingOnly`]).
    pub fn estimation_error(&self) -> AxesView<'_> {
        AxesView::new(&self.vectors, LANE_EST)
    }
    /// Residual drift, rad/s (empty for [`MetricSet::PointingOnly`]).
    pub fn residual_drift(&self) -> AxesView<'_> {
        AxesView::new(&self.vectors, LANE_RES)
    }
    /// Pointing error, rad.
    pub fn pointing(&self) -> AxesView<'_> {
        match self.set {
            MetricSet::Full => AxesView::new(&self.vectors, LANE_PNT),
            MetricSet::PointingOnly => AxesView::new(self.pointing_only.lanes(), 0),
        }
    }
    /// ω0E estimate − SPS-derived variation, rad/s.
    pub fn omega0e_minus_sps(&self) -> Moments {
        self.omega0e_sps_pair.lane(1)
    }
    /// ω0E estimate − truth variation, rad/s.
    pub fn omega0e_minus_truth(&self) -> Moments {
        self.omega0e_truth_pair.lane(1)
    }
    /// SPS-derived variation itself, rad/s.
    pub fn omega0e_sps(&self) -> Moments {
        self.omega0e_sps_pair.lane(0)
    }
    /// Truth variation itself, rad/s.
    pub fn omega0e_truth(&self) -> Moments {
        self.omega0e_truth_pair.lane(0)
    }
    /// Drift rate (body w.r.t. orbit), rad/s (empty for [`MetricSet::PointingOnly`]).
    pub fn drift_rate(&self) -> AxesView<'_> {
        AxesView::new(&self.vectors, LANE_DRIFT)
    }

    /// Accumulate the metrics of one steady-state flight-software cycle
    /// (module doc, docs/model.md#metrics) from the truth snapshot, the cycle's telemetry
    /// and the true total gyro drift: stores the cycle's inputs of the
    /// truth-side metrics and pushes the rest (NIS, SPS ω0E pair); every
    /// [`TRUTH_BATCH`]-th cycle, [`Self::flush_batch`]. Inlined into the
    /// loop (a call cost ~20 per cycle; `flush_batch` stays apart in a
    /// profile). Default run, callgrind, per steady cycle, flush and NEES
    /// included: ~459 instructions (was ~541 as a call with a two-pass
    /// push, ~653 cycle by cycle): storing the inputs, NIS and the SPS pair
    /// ~91, `truth_batch` ~174 (three-term series; ~198 with the long ones),
    /// the 12-lane push by columns ~112, NEES/8 ~35, the ω0E pairs ~16 and
    /// the batch loops the rest. 1-orbit run (metrics from t = 0, long
    /// series): ~485 (was ~565).
    #[inline(always)]
    pub(crate) fn accumulate(
        &mut self,
        snap: &TruthSnapshot,
        tel: &Telemetry,
        true_drift: Vec3,
        omega0: f64,
    ) {
        self.n_cycles_steady += 1;
        self.n_cycles_steady_filter_in_loop +=
            u64::from(tel.mode == nadir_fsw::telemetry::Mode::FilterInLoop);
        if self.set == MetricSet::PointingOnly {
            // Batched as well: the inputs now, the pointing at the flush.
            let b = &mut *self.batch;
            b.input.set(b.len, snap, &tel.att_est_rad);
            b.len += 1;
            if b.len == TRUTH_BATCH {
                self.flush_batch();
            }
            return;
        }
        // The truth-side metrics of this cycle are computed with those of
        // the next ones (`flush_batch`); the rest now.
        let b = &mut *self.batch;
        let i = b.len;
        b.input.set(i, snap, &tel.att_est_rad);
        // Telemetry carries the total drift estimate (uplinked compensation +
        // filter residual), so it is compared with the total true drift.
        let res = Vec3::from(tel.drift_est_rad_s) - true_drift;
        for k in 0..3 {
            b.res[k][i] = res[k];
        }
        b.omega0e_est[i] = tel.omega0e_est_rad_s;
        b.omega0 = omega0;
        if self.n_cycles_steady.is_multiple_of(NEES_DECIMATION) {
            // The batch starts after a multiple of TRUTH_BATCH cycles, so
            // this is lane i ≡ NEES_DECIMATION − 1.
            b.nees_cov[i / NEES_DECIMATION as usize] = tel.cov_att_drift;
        }
        b.len += 1;
        if tel.es_updated {
            self.es_nis.push(tel.es_nis);
        }
        if tel.dss_updated {
            self.dss_nis.push(tel.dss_nis);
        }
        // The SPS pair of the SPS cycles, packed (written every cycle,
        // kept when the source is the SPS): pushed with the batch.
        let var_sps = -tel.sps_orbit_rate_rad_s[1] - omega0;
        let b = &mut *self.batch;
        let m = b.n_sps;
        b.sps[0][m] = var_sps;
        b.sps[1][m] = tel.omega0e_est_rad_s - var_sps;
        b.n_sps += (tel.orbit_source == OrbitSource::Sps) as usize;
        if self.batch.len == TRUTH_BATCH {
            self.flush_batch();
        }
    }

    /// Push the pending cycles (the end of the run calls it for the last,
    /// partial batch): their truth-side metrics for every lane at once
    /// ([`CycleBatch::truth`]: `truth_batch`, vectorised, and the cold path
    /// [`cycle_truth_cold`] for a lane outside the series' range); then the
    /// 12 vector lanes by columns, the NEES of every [`NEES_DECIMATION`]-th
    /// cycle and the two ω0E pairs by columns: the same samples in the same
    /// order as cycle by cycle. [`MetricSet::PointingOnly`] pushes the
    /// pointing lanes only.
    #[inline(never)]
    fn flush_batch(&mut self) {
        let b = &mut *self.batch;
        let n = b.len;
        b.truth();
        let o = &b.out;
        if self.set == MetricSet::PointingOnly {
            self.pointing_only
                .push_columns([&o.p[0], &o.p[1], &o.p[2]], n);
            b.len = 0;
            return;
        }
        if let Some(w) = self.windowed.as_deref_mut() {
            for i in 0..n {
                w.push([o.p[0][i], o.p[1][i], o.p[2][i]]);
            }
        }
        let r = &b.res;
        self.vectors.push_columns(
            [
                &o.e[0], &o.e[1], &o.e[2], &r[0], &r[1], &r[2], &o.p[0], &o.p[1], &o.p[2], &o.d[0],
                &o.d[1], &o.d[2],
            ],
            n,
        );
        // A batch starts after a multiple of TRUTH_BATCH (so of
        // NEES_DECIMATION) cycles: the NEES cycles are lanes ≡ D − 1 mod D.
        let dec = NEES_DECIMATION as usize;
        debug_assert!((self.n_cycles_steady - n as u64).is_multiple_of(TRUTH_BATCH as u64));
        for i in (dec - 1..n).step_by(dec) {
            let cov = &b.nees_cov[i / dec];
            let ev = [o.e[0][i], o.e[1][i], o.e[2][i], r[0][i], r[1][i], r[2][i]];
            match nees6(&ev, cov) {
                Some(v) => self.nees.push(v),
                None => self.nees.push_invalid(),
            }
        }
        let mut w = [[0.0f64; TRUTH_BATCH]; 2];
        for i in 0..TRUTH_BATCH {
            let var_true = o.h_over_r2[i] - b.omega0;
            w[0][i] = var_true;
            w[1][i] = b.omega0e_est[i] - var_true;
        }
        self.omega0e_truth_pair.push_columns([&w[0], &w[1]], n);
        self.omega0e_sps_pair
            .push_columns([&b.sps[0], &b.sps[1]], b.n_sps);
        b.n_sps = 0;
        b.len = 0;
    }

    /// Push the cycles still pending (end of the run; the statistics read
    /// by the accessors are complete only after it).
    /// The flight software's update and gate counters, from the run's last telemetry.
    pub(crate) fn take_counters(&mut self, tel: &Telemetry) {
        self.es_updates = tel.n_es_updates;
        self.es_gated = tel.n_es_gated;
        self.dss_updates = tel.n_dss_updates;
        self.dss_gated = tel.n_dss_gated;
        self.fdir.status = tel.fdir;
        self.fdir.gyro = tel.gyro;
    }

    pub(crate) fn finish(&mut self) {
        if self.batch.len > 0 {
            self.flush_batch();
        }
    }
}

/// First lane of the estimation error in [`RunMetrics`]' vector lanes.
pub const LANE_EST: usize = 0;
/// First lane of the residual drift.
pub const LANE_RES: usize = 3;
/// First lane of the pointing error.
pub const LANE_PNT: usize = 6;
/// First lane of the drift rate.
pub const LANE_DRIFT: usize = 9;

/// Estimation error (rad, body axes, ≈ est − true) from the truth and the telemetry.
#[inline]
pub fn estimation_error(snap: &TruthSnapshot, att_est_rad: &[f64; 3]) -> Vec3 {
    estimation_error_q(&snap.q_body_from_orbit(), att_est_rad)
}

/// [`estimation_error`] from the true `q_body_from_orbit`:
/// `rotvec(q_true_bo ⊗ q_est_bo⁻¹)` with `q_est_bo⁻¹ = q_est_orbit_from_body =
/// quat(att_est)` (the angles are `rotvec(q_orbit_from_body)`), both
/// conversions by the trig-free series of [`nadir_truth::small_angle`] (exact
/// in double precision up to 0.1 rad, library routines beyond).
#[inline(always)]
pub fn estimation_error_q(q_true_bo: &Quat, att_est_rad: &[f64; 3]) -> Vec3 {
    let q_est_ob = small_angle::quat_from_rotvec(&Vec3::from(*att_est_rad));
    small_angle::rotvec(&(q_true_bo * q_est_ob))
}

/// [`estimation_error`] from [`TruthSnapshot::orbit_relative`], by Gibbs
/// vectors (`g = v/w`): `g_est_ob` from the estimated angles
/// ([`small_angle::gibbs_from_rotvec`]), composed with the true
/// `g_body_from_orbit` ([`small_angle::gibbs_compose`]: the Gibbs vector
/// of `q_true_bo ⊗ q_est_ob`), and `e = 2 atan(|g|)/|g| · g` by the series
/// ([`small_angle::rotvec_from_gibbs_small`]); the same value as
/// [`estimation_error`] to rounding, which it falls back to beyond 0.1 rad
/// (unit test `estimation_error_rel_matches_quaternions`).
#[inline(always)]
pub fn estimation_error_rel(
    snap: &TruthSnapshot,
    rel: &OrbitRelative,
    att_est_rad: &[f64; 3],
) -> Vec3 {
    let g_est_ob = small_angle::gibbs_from_rotvec(&Vec3::from(*att_est_rad));
    let g = small_angle::gibbs_compose(&rel.gibbs_body_from_orbit, &g_est_ob);
    match small_angle::rotvec_from_gibbs_small(&g) {
        Some(e) => e,
        // From the snapshot (not `rel.q_body_from_orbit`, which then need
        // not be formed in the common case).
        None => estimation_error_cold(snap, att_est_rad),
    }
}

/// The truth side of one cycle's metrics: estimation error, pointing error,
/// drift rate (body w.r.t. the true orbit frame) and `h/r²`.
#[derive(Clone, Copy, Debug)]
struct CycleTruth {
    estimation_error: Vec3,
    pointing: Vec3,
    drift_rate: Vec3,
    h_over_r2_rad_s: f64,
}

/// Cycles per batch of `truth_batch` (a multiple of [`NEES_DECIMATION`]).
pub const TRUTH_BATCH: usize = 32;
const _: () = assert!(TRUTH_BATCH.is_multiple_of(NEES_DECIMATION as usize));

/// The inputs of [`CycleTruth`] for [`TRUTH_BATCH`] cycles, one array
/// element per cycle (component-major, so that [`truth_batch`] loads two
/// cycles per SSE2 register).
#[derive(Clone, Debug)]
struct TruthBatchIn {
    r: [[f64; TRUTH_BATCH]; 3],
    v: [[f64; TRUTH_BATCH]; 3],
    a: [[f64; TRUTH_BATCH]; 3],
    /// `q_body_from_eci` (w, i, j, k).
    q: [[f64; TRUTH_BATCH]; 4],
    omega: [[f64; TRUTH_BATCH]; 3],
    att: [[f64; TRUTH_BATCH]; 3],
}

impl TruthBatchIn {
    #[inline(always)]
    fn set(&mut self, i: usize, s: &TruthSnapshot, att: &[f64; 3]) {
        let q = &s.q_body_from_eci;
        for k in 0..3 {
            self.r[k][i] = s.r_eci_m[k];
            self.v[k][i] = s.v_eci_m_s[k];
            self.a[k][i] = s.a_grav_eci_m_s2[k];
            self.omega[k][i] = s.omega_body_wrt_eci_rad_s[k];
            self.att[k][i] = att[k];
        }
        self.q[0][i] = q.w;
        self.q[1][i] = q.i;
        self.q[2][i] = q.j;
        self.q[3][i] = q.k;
    }
    #[inline(always)]
    fn vec(x: &[[f64; TRUTH_BATCH]; 3], i: usize) -> Vec3 {
        Vec3::new(x[0][i], x[1][i], x[2][i])
    }
    #[inline(always)]
    fn quat(&self, i: usize) -> Quat {
        Quat::new_unchecked(nadir_geometry::Quaternion::new(
            self.q[0][i],
            self.q[1][i],
            self.q[2][i],
            self.q[3][i],
        ))
    }
    fn att_lane(&self, i: usize) -> [f64; 3] {
        [self.att[0][i], self.att[1][i], self.att[2][i]]
    }
    /// A snapshot with the fields [`TruthSnapshot::orbit_relative`] reads
    /// (the environment and wheels are not stored).
    fn snapshot(&self, i: usize) -> TruthSnapshot {
        TruthSnapshot {
            t_ns: 0,
            r_eci_m: Self::vec(&self.r, i),
            v_eci_m_s: Self::vec(&self.v, i),
            a_grav_eci_m_s2: Self::vec(&self.a, i),
            q_body_from_eci: self.quat(i),
            omega_body_wrt_eci_rad_s: Self::vec(&self.omega, i),
            wheel_h_nms: [0.0; 4],
            n_wheels: 0,
            env_t_ns: 0,
            sun_dir_eci: Vec3::zeros(),
            sun_dist_m: f64::NAN,
            sun_visible_fraction: f64::NAN,
            gmst_rad: f64::NAN,
        }
    }
}

/// The [`CycleTruth`] of [`TRUTH_BATCH`] cycles; `ok[i]` false where the
/// lane must take [`cycle_truth_cold`].
#[derive(Clone, Debug)]
struct TruthBatchOut {
    e: [[f64; TRUTH_BATCH]; 3],
    p: [[f64; TRUTH_BATCH]; 3],
    d: [[f64; TRUTH_BATCH]; 3],
    h_over_r2: [f64; TRUTH_BATCH],
    ok: [bool; TRUTH_BATCH],
    /// Long-series batches only: the three-term series would have done.
    short: [bool; TRUTH_BATCH],
}

impl TruthBatchOut {
    fn set_lane(&mut self, i: usize, c: &CycleTruth) {
        for k in 0..3 {
            self.e[k][i] = c.estimation_error[k];
            self.p[k][i] = c.pointing[k];
            self.d[k][i] = c.drift_rate[k];
        }
        self.h_over_r2[i] = c.h_over_r2_rad_s;
    }
    #[cfg(test)]
    #[inline(always)]
    fn lane(&self, i: usize) -> CycleTruth {
        CycleTruth {
            estimation_error: TruthBatchIn::vec(&self.e, i),
            pointing: TruthBatchIn::vec(&self.p, i),
            drift_rate: TruthBatchIn::vec(&self.d, i),
            h_over_r2_rad_s: self.h_over_r2[i],
        }
    }
}

/// The cycles of [`RunMetrics`] not yet pushed.
#[derive(Clone, Debug)]
// Cache-line aligned, as the truth `World`.
#[repr(align(64))]
struct CycleBatch {
    len: usize,
    input: TruthBatchIn,
    out: TruthBatchOut,
    /// Residual drift of each cycle (component-major).
    res: [[f64; TRUTH_BATCH]; 3],
    /// ω0E estimate of each cycle.
    omega0e_est: [f64; TRUTH_BATCH],
    /// The SPS ω0E pair of the first `n_sps` cycles whose orbit source is
    /// the SPS (lane-major).
    sps: [[f64; TRUTH_BATCH]; 2],
    n_sps: usize,
    /// `cov_att_drift` of lane `NEES_DECIMATION·k + NEES_DECIMATION − 1`.
    nees_cov: [[[f64; 6]; 6]; TRUTH_BATCH / NEES_DECIMATION as usize],
    omega0: f64,
    /// The next batch takes the three-term series (`truth_batch::<true>`):
    /// every lane of the previous batch was within their range.
    short: bool,
}

impl CycleBatch {
    /// The [`CycleTruth`] of the first `len` lanes into `out`
    /// (`truth_batch`, then the cold path where its range test failed).
    fn truth(&mut self) {
        let b = self;
        let n = b.len;
        // The three-term series when the previous batch was all within
        // their range (a steady run), else the long ones (its lanes then
        // tell whether the next batch may take the short ones).
        let was_short = b.short;
        if was_short {
            truth_batch::<true>(&b.input, &mut b.out);
        } else {
            truth_batch::<false>(&b.input, &mut b.out);
        }
        let all_ok = all_set(&b.out.ok, n);
        if !all_ok {
            for i in 0..n {
                if !b.out.ok[i] {
                    let c = cycle_truth_cold(&b.input.snapshot(i), &b.input.att_lane(i));
                    b.out.set_lane(i, &c);
                }
            }
        }
        b.short = if was_short {
            all_ok
        } else {
            all_set(&b.out.short, n)
        };
    }

    fn new() -> Self {
        let z = [[0.0; TRUTH_BATCH]; 3];
        CycleBatch {
            len: 0,
            input: TruthBatchIn {
                r: z,
                v: z,
                a: z,
                q: [[0.0; TRUTH_BATCH]; 4],
                omega: z,
                att: z,
            },
            out: TruthBatchOut {
                e: z,
                p: z,
                d: z,
                h_over_r2: [0.0; TRUTH_BATCH],
                ok: [false; TRUTH_BATCH],
                short: [false; TRUTH_BATCH],
            },
            res: z,
            omega0e_est: [0.0; TRUTH_BATCH],
            sps: [[0.0; TRUTH_BATCH]; 2],
            n_sps: 0,
            nees_cov: [[[0.0; 6]; 6]; TRUTH_BATCH / NEES_DECIMATION as usize],
            omega0: 0.0,
            short: false,
        }
    }
}

/// Whether the first `n` flags are all set (for a full batch, over the
/// whole array: a fold the compiler vectorises, no branch per lane).
#[inline(always)]
fn all_set(x: &[bool; TRUTH_BATCH], n: usize) -> bool {
    if n >= TRUTH_BATCH {
        x.iter().fold(true, |a, &f| a & f)
    } else {
        x[..n].iter().fold(true, |a, &f| a & f)
    }
}

/// [`CycleTruth`] of every lane of a batch, with no branch (the loop
/// vectorises, two cycles per SSE2 register): per lane
/// [`nadir_truth::OrbitRelativeCore::new`], the Gibbs vector `g` of
/// `q_body_from_orbit` as [`TruthSnapshot::orbit_relative`] forms it, the
/// estimation error's Gibbs vector as in [`estimation_error_rel`]
/// (`g ∘ g_est_ob`, [`small_angle::gibbs_compose`]), and the two angle
/// series (pointing `−2 atan(|g|)/|g| · g`, estimation error) in their long
/// forms ([`small_angle::gibbs_from_rotvec_series`],
/// [`small_angle::rotvec_from_gibbs_series`]). `ok` is the range test of
/// the branchy path (tr M > 0, the series' ranges); where it holds, the
/// same values as `orbit_relative` + [`estimation_error_rel`], or 1 ulp of
/// a series factor from them where those cut a series short (unit test
/// `truth_batch_matches_orbit_relative`). Lanes past the batch's length
/// hold stale inputs: computed and ignored.
#[inline(never)]
fn truth_batch<const SHORT: bool>(inp: &TruthBatchIn, out: &mut TruthBatchOut) {
    for i in 0..TRUTH_BATCH {
        let v = TruthBatchIn::vec;
        let c = nadir_truth::OrbitRelativeCore::new(
            &v(&inp.r, i),
            &v(&inp.v, i),
            &v(&inp.a, i),
            &inp.quat(i),
            &v(&inp.omega, i),
        );
        let iw4 = 1.0 / c.gibbs_den;
        let g = c.gibbs_num * iw4;
        let att = v(&inp.att, i);
        let n2 = |u: &Vec3| u.x * u.x + u.y * u.y + u.z * u.z;
        let (p, e, ok);
        if SHORT {
            let g_est_ob = small_angle::gibbs_from_rotvec_series3(&att);
            let ge = small_angle::gibbs_compose(&g, &g_est_ob);
            p = small_angle::rotvec_from_gibbs_series3(&g);
            e = small_angle::rotvec_from_gibbs_series3(&ge);
            ok = (0.25 * n2(&att) <= 1e-6) & (n2(&g) <= 1e-6) & (n2(&ge) <= 1e-6);
        } else {
            let g_est_ob = small_angle::gibbs_from_rotvec_series(&att);
            let ge = small_angle::gibbs_compose(&g, &g_est_ob);
            p = small_angle::rotvec_from_gibbs_series(&g);
            e = small_angle::rotvec_from_gibbs_series(&ge);
            let lim = small_angle::SERIES_MAX_ANGLE_RAD * small_angle::SERIES_MAX_ANGLE_RAD;
            ok = (n2(&att) <= lim) & (n2(&g) < 2.5e-3) & (n2(&ge) < 2.5e-3);
            // Whether the three-term variant would have served this lane.
            out.short[i] = (0.25 * n2(&att) <= 1e-6) & (n2(&g) <= 1e-6) & (n2(&ge) <= 1e-6);
        }
        out.ok[i] = (c.trace > 0.0) & ok;
        let d = c.omega_body_wrt_orbit_rad_s;
        for k in 0..3 {
            out.e[k][i] = e[k];
            out.p[k][i] = -p[k];
            out.d[k][i] = d[k];
        }
        out.h_over_r2[i] = c.h_over_r2_rad_s;
    }
}

/// [`CycleTruth`] by [`TruthSnapshot::orbit_relative`] and
/// [`estimation_error_rel`] (every case: body 120° or more from the orbit
/// frame, angles beyond the series).
#[cold]
#[inline(never)]
fn cycle_truth_cold(snap: &TruthSnapshot, att_est_rad: &[f64; 3]) -> CycleTruth {
    let rel = snap.orbit_relative();
    CycleTruth {
        estimation_error: estimation_error_rel(snap, &rel, att_est_rad),
        pointing: rel.attitude_angles_rad,
        drift_rate: rel.omega_body_wrt_orbit_rad_s,
        h_over_r2_rad_s: rel.h_over_r2_rad_s,
    }
}

#[cold]
#[inline(never)]
fn estimation_error_cold(snap: &TruthSnapshot, att_est_rad: &[f64; 3]) -> Vec3 {
    estimation_error(snap, att_est_rad)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nadir_truth::rng::RngStreams;

    fn vec3(s: &mut nadir_truth::rng::Stream, sc: f64) -> Vec3 {
        Vec3::new(s.normal(), s.normal(), s.normal()) * sc
    }

    /// One random metric cycle: a random orbit state (gravity plus a random
    /// perturbation of scale `a_noise` when given), body rate ~1e-3 rad/s, the
    /// true attitude the orbit frame composed with a rotation of
    /// 1e-9 … 1e-9·10^`decades_t` rad, and the estimated angles: the true ones
    /// plus an error of 1e-10 … 1 rad. Also returns the two rotation sizes.
    fn random_cycle(
        s: &mut nadir_truth::rng::Stream,
        a_noise: Option<f64>,
        decades_t: f64,
    ) -> (TruthSnapshot, [f64; 3], [f64; 2]) {
        let r = vec3(s, 7.0e6);
        let v = vec3(s, 7.5e3);
        let mut a = -r * (3.986e14 / r.norm().powi(3));
        if let Some(sc) = a_noise {
            a += vec3(s, sc);
        }
        let w = vec3(s, 1e-3);
        let mut snap = TruthSnapshot {
            t_ns: 0,
            r_eci_m: r,
            v_eci_m_s: v,
            a_grav_eci_m_s2: a,
            q_body_from_eci: Quat::identity(),
            omega_body_wrt_eci_rad_s: w,
            wheel_h_nms: [0.0; 4],
            n_wheels: 3,
            env_t_ns: 0,
            sun_dir_eci: Vec3::x(),
            sun_dist_m: 1.0,
            sun_visible_fraction: 1.0,
            gmst_rad: 0.0,
        };
        let mag_t = 1e-9 * 10f64.powf(decades_t * s.uniform());
        let mag_e = 1e-10 * 10f64.powf(10.0 * s.uniform());
        let off_t = vec3(s, 1.0).normalize() * mag_t;
        let off_e = vec3(s, 1.0).normalize() * mag_e;
        snap.q_body_from_eci = Quat::from_scaled_axis(off_t) * snap.q_orbit_from_eci();
        let att = snap.attitude_angles_rad() + off_e;
        (snap, [att.x, att.y, att.z], [mag_t, mag_e])
    }

    /// The batched per-cycle truth ([`truth_batch`], or the cold path where
    /// its `ok` fails) against [`TruthSnapshot::orbit_relative`] +
    /// [`estimation_error_rel`] (the previous implementation, cycle by
    /// cycle): bit for bit, except 1 ulp of a series factor where the batch
    /// takes a long series the single-cycle path cuts short (bound: 2 ε
    /// relative per component); random orbits, true attitudes 1e-9 … 3 rad
    /// from the orbit frame, estimation errors 1e-10 … 1 rad (both series
    /// lengths, the cold path for tr M ≤ 0 and beyond the series).
    #[test]
    fn truth_batch_matches_orbit_relative() {
        let mut s = RngStreams::new(7).stream("test/truth_batch");
        let (mut n_fast, mut n_cold, mut n_exact) = ([0; 2], [0; 2], 0);
        let mut n_short_ok = 0;
        let mut max_ratio = 0.0f64;
        let mut b = CycleBatch::new();
        let n_batches = 2_000;
        for _ in 0..n_batches {
            let mut want = Vec::new();
            for i in 0..TRUTH_BATCH {
                let (snap, att, _) = random_cycle(&mut s, Some(1e-2), 9.5);
                b.input.set(i, &snap, &att);
                let rel = snap.orbit_relative();
                want.push((
                    [
                        estimation_error_rel(&snap, &rel, &att),
                        rel.attitude_angles_rad,
                        rel.omega_body_wrt_orbit_rad_s,
                    ],
                    rel.h_over_r2_rad_s,
                ));
            }
            for short in [false, true] {
                if short {
                    truth_batch::<true>(&b.input, &mut b.out);
                } else {
                    truth_batch::<false>(&b.input, &mut b.out);
                }
                for (i, (want, want_h)) in want.iter().enumerate() {
                    let got = if b.out.ok[i] {
                        n_fast[short as usize] += 1;
                        b.out.lane(i)
                    } else {
                        n_cold[short as usize] += 1;
                        cycle_truth_cold(&b.input.snapshot(i), &b.input.att_lane(i))
                    };
                    assert_eq!(got.h_over_r2_rad_s.to_bits(), want_h.to_bits());
                    assert_eq!(got.drift_rate, want[2]);
                    let mut exact = true;
                    // 1 ulp of the estimate's Gibbs vector (|g_est| ≈ |att|/2)
                    // passes through the composition with `g` as an absolute
                    // error of ~ε |att| whatever the size of e.
                    let att = Vec3::from(b.input.att_lane(i)).norm();
                    let abs = [4.0 * f64::EPSILON * att, 0.0];
                    for ((g, w), abs) in [got.estimation_error, got.pointing]
                        .iter()
                        .zip(want)
                        .zip(abs)
                    {
                        for k in 0..3 {
                            let d = (g[k] - w[k]).abs();
                            let tol = 2.0 * f64::EPSILON * w[k].abs() + abs;
                            max_ratio = max_ratio.max(d / tol);
                            assert!(d <= tol, "{i}: {g:?} vs {w:?}");
                            exact &= d == 0.0;
                        }
                    }
                    // The three-term variant is the single-cycle series exactly.
                    assert!(exact || !short, "{i}: short batch not bit-identical");
                    n_exact += exact as usize;
                    if !short && b.out.short[i] {
                        n_short_ok += 1;
                    }
                }
            }
        }
        // Every path taken, and almost always the same bits.
        let n = n_batches * TRUTH_BATCH;
        assert!(
            n_fast[0] > n / 4 && n_cold[0] > n / 50,
            "{n_fast:?} {n_cold:?}"
        );
        assert!(
            n_fast[1] > n / 20 && n_fast[1] == n_short_ok,
            "{n_fast:?} {n_short_ok}"
        );
        assert!(n_exact > 2 * n * 9 / 10, "{n_exact} of {}", 2 * n);
        eprintln!(
            "fast {n_fast:?}, cold {n_cold:?}, bit-identical {n_exact} of {}, max |Δ|/tol {max_ratio}",
            2 * n
        );
    }

    /// The Gibbs-vector estimation error (per-cycle metric) against the
    /// quaternion-product definition [`estimation_error`] (step by step from
    /// the snapshot), on random orbits, true attitudes 1e-9 … 0.3 rad from the
    /// orbit frame and estimation errors 1e-10 … 1 rad (the series range
    /// and beyond it, where the quaternion path is taken).
    #[test]
    fn estimation_error_rel_matches_quaternions() {
        let mut s = RngStreams::new(5).stream("test/estimation_error");
        let mut n_fallback = 0;
        let mut max_rel = 0.0f64;
        for k in 0..50_000 {
            let (snap, att, [mag_t, mag_e]) = random_cycle(&mut s, None, 8.5);
            let rel = snap.orbit_relative();
            let f = estimation_error_rel(&snap, &rel, &att);
            let g = estimation_error(&snap, &att);
            if small_angle::rotvec_from_gibbs_small(&small_angle::gibbs_compose(
                &rel.gibbs_body_from_orbit,
                &small_angle::gibbs_from_rotvec(&Vec3::from(att)),
            ))
            .is_none()
            {
                n_fallback += 1;
            }
            // Both read the attitude off unit quaternions / a rotation
            // matrix of O(1) entries, so both carry absolute rounding of a
            // few ε (rad, ~1e-15 seen) whatever the size of e, plus relative
            // 1e-15 of |e|.
            let d = (f - g).norm();
            let tol = 1e-15 * g.norm() + 4e-15;
            max_rel = max_rel.max(d / tol);
            assert!(d <= tol, "{k}: {f:?} vs {g:?} ({mag_t:e}, {mag_e:e})");
        }
        assert!(n_fallback > 1000, "fallback exercised: {n_fallback}");
        eprintln!("max |Δe|/tol {max_rel}, fallbacks {n_fallback}");
    }
}
