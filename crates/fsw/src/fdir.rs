//! # FDIR: fault detection, isolation and recovery
//!
//! The flight software's one place for deciding that something is wrong and what to do about
//! it. It sees what the filter sees (innovations, their covariance, the covariance itself) and
//! the presence of the earth-sensor samples; never the truth. It raises alarms (a bitfield in
//! the telemetry, [`FdirStatus`]) and asks the flight software for responses; it never panics
//! and allocates nothing.
//!
//! ## Detection
//!
//! **Persistence on gated innovations** (per sensor). `n` = consecutive samples the filter's
//! NIS gate rejected (reset by an accepted one):
//! * `n` reaches `es_reopen_after` (40 ES samples, 10 s) or `dss_reopen_after` (20 DSS
//!   samples): *sensor suspected*; first response, the attitude rows and columns of P are
//!   re-opened to their initial variances so the filter can re-acquire (docs/model.md §5.9),
//!   again every as many further rejections;
//! * `n` reaches `es_fault_after` (120, 30 s) or `dss_fault_after` (60): *sensor fault
//!   declared*. After a re-opening the gate is ≥ 5σ of the initial attitude covariance (5° in
//!   roll and pitch, 15° in yaw), so a sensor still rejected disagrees with the gyro-propagated
//!   attitude by more than the gyro can drift in seconds: the sensor is isolated.
//!
//! **Divergence without truth (NEES-free)**, on the accepted ES updates (2 dof each), in
//! consecutive windows of `M = nis_window` updates (Bar-Shalom, Li and Kirubarajan,
//! *Estimation with Applications to Tracking and Navigation*, §5.4, the time-average NIS test):
//! * `Σ NIS > χ²₂M(1 − P_fa)`, the quantile by Wilson–Hilferty
//!   `χ²_k(p) ≈ k (1 − 2/(9k) + z_p √(2/(9k)))³` with `z_p` = `nis_window_z` (5.612: P_fa =
//!   1e-8 per window; for M = 64 this gives 239.41 against the exact 238.96 from the Poisson
//!   sum `P(χ²₂M > x) = e^{−x/2} Σ_{i<M} (x/2)^i/i!`, test `wilson_hilferty_matches_the_poisson_sum`);
//! * bias: per axis the window's innovation sum against its predicted spread,
//!   `z = Σ ν_i / √(Σ S_ii)`, N(0, 1) for a consistent (white-innovation) filter (the mean
//!   normalised innovation `√M z̄` when S is steady); alarm when `|z| > bias_z` (6: 2e-9 per
//!   axis and window).
//!
//! One failing window raises `nis_window` / `nis_bias` (suspected); `windows_to_declare`
//! consecutive failing windows declare the *filter diverged* (isolated to the filter: the
//! sensor it disagrees with is still inside its gate, sample by sample).
//!
//! **Covariance health.** Before every covariance propagation (P changes only at propagations
//! and updates, and a propagation rewrites it from one triangle, so an upset of the other must
//! be seen before): exact symmetry (every propagation and update writes both halves from one
//! triangle, so any bit difference is an upset) and a positive, finite diagonal; at every
//! `factorise_every`-th measurement cycle (16: every 4 s), an LDLᵀ factorisation
//! (`P = L D Lᵀ`, every `D_jj > 0` and finite ⇔ P positive definite; Gelb, *Applied Optimal
//! Estimation*; Bierman, *Factorization Methods for Discrete Sequential Estimation*) — at every
//! update it would cost +55 % per cycle. A failure resets the filter (the covariance repair of
//! docs/model.md §5.9) and re-initialises it from the sensors.
//!
//! **Earth-sensor loss**: no valid earth-sensor sample for `es_loss_s` (2 s, 8 samples).
//!
//! ## Isolation and response (Markley and Crassidis, *Fundamentals of Spacecraft Attitude
//! Determination and Control*, §7 and §12: mode logic)
//!
//! | alarm | isolated to | response |
//! |---|---|---|
//! | `es_suspected`, `dss_suspected` | sensor (suspected) | re-open the attitude covariance |
//! | `es_fault`, `es_lost` | earth sensor | ES not fused; **safe mode**: attitude hold on the filter's gyro-propagated attitude (rate damping only, zero attitude error, if the filter is diverged too) |
//! | `dss_fault` | sun sensor | DSS not fused for `dss_isolation_s` |
//! | `es_head0_isolated`, `es_head1_isolated` | one head of the conical earth sensor: invalid for `es_head_lost_after` samples, or disagreeing with the other head by more than `es_head_disagree_rad` for `es_head_isolate_after` samples and the farther from the filter's prediction | fly on the other head (its own ground table, twice the ES variance); readmitted after `es_head_clear_after` samples valid and agreeing ([`Fdir::es_heads`]) |
//! | `nis_window`, `nis_bias` (one window) | — (suspected) | none yet |
//! | `filter_diverged` | filter | flagged; with `reinit_on_divergence` (off by default), re-initialise the filter from the sensors (ES roll, pitch; DSS yaw when a sample is fresh, else the known-good checkpoint's yaw, [`Checkpoint`]) and **direct-sensor control**, at most once per `reinit_holdoff_s` |
//! | `cov_health` | filter | the repair, then the re-initialisation from the sensors |
//!
//! **Re-acquisition.** Safe mode ends when the earth sensor is back (`es_lost`: valid samples
//! again; `es_fault`: `es_clear_after` consecutive samples inside the gate of the un-fused
//! prediction): direct-sensor control, with the direct attitude re-initialised. Direct-sensor
//! control ends (the filter back in the loop, through the handover blend of §5.12) when no
//! window has failed for `settle_s` and, after a re-initialisation, a sun-sensor update has
//! been accepted (yaw observed again).
//!
//! Assumptions: one earth sensor (two heads when conical) and one sun sensor, so a slow error
//! common to the earth sensor's heads (or of its one measurement) that
//! stays inside the gate is not separable from filter divergence: it is declared a filter
//! divergence, and the re-initialisation follows the sensor, as everything else does. An
//! earth-sensor step smaller than the re-opened gate (5°) is absorbed as a re-acquisition and
//! flagged `es_suspected`, not isolated.

use crate::FswConfigError;

/// Alarm bits of [`FdirStatus::alarms`] and their names (summary.json, events).
pub mod alarm {
    /// Earth sensor suspected: `es_reopen_after` consecutive gated samples.
    pub const ES_SUSPECTED: u16 = 1 << 0;
    /// Earth-sensor fault declared: `es_fault_after` consecutive gated samples.
    pub const ES_FAULT: u16 = 1 << 1;
    /// No valid earth-sensor sample for `es_loss_s`.
    pub const ES_LOST: u16 = 1 << 2;
    /// Sun sensor suspected.
    pub const DSS_SUSPECTED: u16 = 1 << 3;
    /// Sun-sensor fault declared.
    pub const DSS_FAULT: u16 = 1 << 4;
    /// A window's Σ NIS above its χ² quantile.
    pub const NIS_WINDOW: u16 = 1 << 5;
    /// A window's mean normalised innovation beyond `bias_z`.
    pub const NIS_BIAS: u16 = 1 << 6;
    /// The covariance failed a health check.
    pub const COV_HEALTH: u16 = 1 << 7;
    /// The filter is declared diverged (re-initialised, out of the loop until re-acquired).
    pub const FILTER_DIVERGED: u16 = 1 << 8;
    /// Earth-sensor head 0 isolated (invalid or inconsistent with head 1): flying on head 1.
    pub const ES_HEAD0: u16 = 1 << 9;
    /// Earth-sensor head 1 isolated: flying on head 0.
    pub const ES_HEAD1: u16 = 1 << 10;
    /// Number of alarms.
    pub const N: usize = 11;
    /// Names, by bit index.
    pub const NAMES: [&str; N] = [
        "es_suspected",
        "es_fault",
        "es_lost",
        "dss_suspected",
        "dss_fault",
        "nis_window",
        "nis_bias",
        "cov_health",
        "filter_diverged",
        "es_head0_isolated",
        "es_head1_isolated",
    ];
}

/// FDIR parameters (SI). Defaults: [`FdirParams::default`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FdirParams {
    /// Detection and responses on (the covariance re-opening, step 1, runs either way).
    pub enabled: bool,
    /// Consecutive gated ES samples before the attitude covariance is re-opened (0 = never).
    pub es_reopen_after: u32,
    /// Same for the sun sensor.
    pub dss_reopen_after: u32,
    /// Consecutive gated ES samples before an earth-sensor fault is declared.
    pub es_fault_after: u32,
    /// Consecutive gated DSS samples before a sun-sensor fault is declared.
    pub dss_fault_after: u32,
    /// Consecutive consistent ES samples (not fused) that clear an ES fault.
    pub es_clear_after: u32,
    /// An isolated ES sample is consistent when both innovations are within this, rad.
    pub es_clear_rad: f64,
    /// Time without a valid earth-sensor sample before it is declared lost, s.
    pub es_loss_s: f64,
    /// Accepted ES updates per NIS window (M).
    pub nis_window: u32,
    /// Standard-normal quantile of the window test's false-alarm probability (5.612: 1e-8).
    pub nis_window_z: f64,
    /// Threshold on √M |mean normalised innovation| per axis.
    pub bias_z: f64,
    /// Consecutive failing windows that declare the filter diverged.
    pub windows_to_declare: u32,
    /// Healthy time before the filter goes back in the loop, s.
    pub settle_s: f64,
    /// After a re-initialisation, wait for an accepted sun-sensor update too.
    pub reacquire_needs_dss: bool,
    /// The LDLᵀ factorisation runs at every this many measurement cycles (1 = every one).
    pub factorise_every: u32,
    /// How long an isolated sun sensor is not fused, s.
    pub dss_isolation_s: f64,
    /// Keep the drift estimate at a re-initialisation (else zeroed; a known-good checkpoint's
    /// drift is used when there is one).
    pub reinit_keeps_drift: bool,
    /// Respond to a declared filter divergence by re-initialising the filter and falling back
    /// to direct-sensor control (off: the divergence is flagged only). A covariance health
    /// failure is always answered by a re-initialisation.
    pub reinit_on_divergence: bool,
    /// Least time between two re-initialisations for divergence, s: a divergence declared
    /// again sooner is a model or sensor error that a re-initialisation does not cure, and is
    /// flagged only.
    pub reinit_holdoff_s: f64,
    /// Two valid heads disagree when their one-head (roll, pitch) differ by more than this
    /// (the length of the difference), rad.
    pub es_head_disagree_rad: f64,
    /// Consecutive disagreeing samples (not fused meanwhile) before the head farther from the
    /// filter's prediction is isolated.
    pub es_head_isolate_after: u32,
    /// Consecutive invalid samples of one head (the other valid) before it is isolated.
    pub es_head_lost_after: u32,
    /// Consecutive samples of an isolated head, valid and agreeing with the other head, that
    /// readmit it.
    pub es_head_clear_after: u32,
}

impl Default for FdirParams {
    fn default() -> Self {
        FdirParams {
            enabled: true,
            es_reopen_after: 40,
            dss_reopen_after: 20,
            es_fault_after: 120,
            dss_fault_after: 60,
            es_clear_after: 20,
            // 0.5°: ten times the ES noise (0.04° 1σ), above the 2ω0 error the filter has not
            // yet estimated, far below a fault worth isolating (≥ 5°, the re-opened gate).
            es_clear_rad: 0.5 * core::f64::consts::PI / 180.0,
            es_loss_s: 2.0,
            nis_window: 64,
            nis_window_z: 5.612,
            bias_z: 6.0,
            windows_to_declare: 2,
            settle_s: 3000.0,
            reacquire_needs_dss: true,
            factorise_every: 16,
            dss_isolation_s: 3000.0,
            reinit_keeps_drift: false,
            reinit_on_divergence: false,
            reinit_holdoff_s: 21_600.0,
            // 0.4°: 5σ of the difference of the two one-head measurements, σ = 2 × the filter's
            // 0.04° ES noise (measured on the conical scenario with the ground's per-head
            // tables: 0.061° roll, 0.081° pitch); far below the 5° a combined-gate fault needs.
            es_head_disagree_rad: 0.4 * core::f64::consts::PI / 180.0,
            es_head_isolate_after: 8,
            es_head_lost_after: 8,
            es_head_clear_after: 120,
        }
    }
}

impl FdirParams {
    /// Check every parameter, naming the first bad one.
    pub fn validate(&self) -> Result<(), FswConfigError> {
        let c = FswConfigError::check;
        let n = |v: u32| f64::from(v);
        c(
            "fdir.es_fault_after",
            n(self.es_fault_after),
            self.es_fault_after >= 1 && self.es_fault_after <= 100_000,
            "1 ..= 100000 samples",
        )?;
        c(
            "fdir.dss_fault_after",
            n(self.dss_fault_after),
            self.dss_fault_after >= 1 && self.dss_fault_after <= 100_000,
            "1 ..= 100000 samples",
        )?;
        c(
            "fdir.es_clear_after",
            n(self.es_clear_after),
            self.es_clear_after >= 1 && self.es_clear_after <= 100_000,
            "1 ..= 100000 samples",
        )?;
        c(
            "fdir.es_clear_rad",
            self.es_clear_rad,
            self.es_clear_rad > 0.0 && self.es_clear_rad <= 0.2,
            "(0, 0.2] rad",
        )?;
        c(
            "fdir.es_loss_s",
            self.es_loss_s,
            self.es_loss_s >= 0.1 && self.es_loss_s <= 3600.0,
            "0.1 ..= 3600 s",
        )?;
        c(
            "fdir.nis_window",
            n(self.nis_window),
            self.nis_window >= 8 && self.nis_window <= 4096,
            "8 ..= 4096 updates",
        )?;
        c(
            "fdir.nis_window_z",
            self.nis_window_z,
            self.nis_window_z >= 2.0 && self.nis_window_z <= 10.0,
            "2 ..= 10",
        )?;
        c(
            "fdir.bias_z",
            self.bias_z,
            self.bias_z >= 2.0 && self.bias_z <= 50.0,
            "2 ..= 50",
        )?;
        c(
            "fdir.windows_to_declare",
            n(self.windows_to_declare),
            self.windows_to_declare >= 1 && self.windows_to_declare <= 100,
            "1 ..= 100",
        )?;
        c(
            "fdir.settle_s",
            self.settle_s,
            self.settle_s >= 0.0 && self.settle_s <= 1.0e6,
            "0 ..= 1e6 s",
        )?;
        c(
            "fdir.factorise_every",
            f64::from(self.factorise_every),
            (1..=1000).contains(&self.factorise_every),
            "1 ..= 1000 measurement cycles",
        )?;
        c(
            "fdir.dss_isolation_s",
            self.dss_isolation_s,
            self.dss_isolation_s >= 0.0 && self.dss_isolation_s <= 1.0e6,
            "0 ..= 1e6 s",
        )?;
        c(
            "fdir.es_head_disagree_rad",
            self.es_head_disagree_rad,
            self.es_head_disagree_rad > 0.0 && self.es_head_disagree_rad <= 0.2,
            "(0, 0.2] rad",
        )?;
        for (name, v) in [
            ("fdir.es_head_isolate_after", self.es_head_isolate_after),
            ("fdir.es_head_lost_after", self.es_head_lost_after),
            ("fdir.es_head_clear_after", self.es_head_clear_after),
        ] {
            c(
                name,
                n(v),
                (1..=100_000).contains(&v),
                "1 ..= 100000 samples",
            )?;
        }
        c(
            "fdir.reinit_holdoff_s",
            self.reinit_holdoff_s,
            self.reinit_holdoff_s >= 0.0 && self.reinit_holdoff_s <= 1.0e7,
            "0 ..= 1e7 s",
        )
    }

    /// The window test's threshold: χ²₂M(1 − P_fa) by Wilson–Hilferty.
    pub fn window_threshold(&self) -> f64 {
        wilson_hilferty(2.0 * f64::from(self.nis_window), self.nis_window_z)
    }
}

/// `χ²_k` quantile at the standard-normal quantile `z` (Wilson and Hilferty 1931):
/// `k (1 − 2/(9k) + z √(2/(9k)))³`.
pub fn wilson_hilferty(k: f64, z: f64) -> f64 {
    let a = 2.0 / (9.0 * k);
    let b = 1.0 - a + z * crate::sqrt(a);
    k * b * b * b
}

/// What the controller is allowed to use, as FDIR decides it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ModeCap {
    /// No restriction: the scheduled mode (direct sensor, then the filter).
    #[default]
    Nominal,
    /// Direct-sensor control (the filter re-acquiring in the background).
    DirectSensor,
    /// Safe mode (attitude hold on the gyro-propagated attitude, or rate damping).
    Safe,
}

impl ModeCap {
    /// Integer code (0 nominal, 1 direct sensor, 2 safe).
    pub fn code(self) -> u8 {
        match self {
            ModeCap::Nominal => 0,
            ModeCap::DirectSensor => 1,
            ModeCap::Safe => 2,
        }
    }
}

/// FDIR state published in the telemetry every cycle.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FdirStatus {
    /// The mode restriction in force.
    pub cap: ModeCap,
    /// Active alarms ([`alarm`] bits).
    pub alarms: u16,
    /// Alarms raised this cycle.
    pub raised: u16,
    /// Alarms cleared this cycle.
    pub cleared: u16,
    /// The filter was re-initialised from the sensors this cycle.
    pub reinit: bool,
    /// A fault-injection command was executed this cycle (its code + 1; 0 none).
    pub injected: u8,
    /// Time each alarm was first raised, ns (`None`: never).
    pub first_raised_t_ns: [Option<i64>; alarm::N],
    /// Times each alarm was raised.
    pub n_raised: [u32; alarm::N],
    /// Filter re-initialisations.
    pub n_reinits: u32,
    /// Cheap covariance checks (symmetry, diagonal) made.
    pub n_health_checks: u64,
    /// LDLᵀ factorisations made.
    pub n_factorisations: u64,
    /// Health checks or factorisations that failed.
    pub n_health_failures: u32,
    /// NIS windows evaluated.
    pub n_windows: u32,
    /// Largest `Σ NIS / threshold` of a window (the margin of the nominal run).
    pub max_window_ratio: f64,
    /// Largest `√M |z̄| / bias_z` of a window.
    pub max_bias_ratio: f64,
    /// Attitude-covariance re-openings after gated ES samples.
    pub n_es_reopened: u32,
    /// Same after gated DSS samples.
    pub n_dss_reopened: u32,
}

/// What FDIR asks of the flight software at the end of a cycle.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Response {
    /// Re-initialise the filter (state, covariance, attitude) from the sensors.
    pub reinit_filter: bool,
    /// Re-initialise the direct-sensor attitude (leaving safe mode).
    pub reinit_direct: bool,
}

/// A known-good point of the filter: its drift estimate then, and `delta`, the filter attitude
/// minus the attitude propagated since then with that drift and without any measurement
/// correction (orbit-frame angles, rad; small-angle sums).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Checkpoint {
    /// Drift estimate at the checkpoint, body axes, rad/s.
    pub drift_rad_s: [f64; 3],
    /// Filter attitude minus the checkpoint-propagated attitude, rad.
    pub delta_rad: [f64; 3],
    /// Healthy windows since it was taken.
    windows: u32,
}

/// Healthy windows, with no alarm, before a checkpoint becomes the known-good one (32 × 16 s
/// ≈ 8.5 min): a filter whose yaw has absorbed a drift error looks consistent to the earth
/// sensor for minutes (roll drift and yaw are one direction for it, docs/model.md §5.10), and
/// must not become the known-good point.
const CHECKPOINT_WINDOWS: u32 = 32;

/// Sums over the current NIS window.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Window {
    n: u32,
    sum_nis: f64,
    /// Σ ν per axis.
    sum_nu: [f64; 2],
    /// Σ S_ii per axis.
    sum_s: [f64; 2],
}

/// The FDIR state machine. Fixed size.
#[derive(Clone, Copy, Debug)]
pub struct Fdir {
    p: FdirParams,
    threshold: f64,
    es_run: u32,
    es_since_reopen: u32,
    dss_run: u32,
    dss_since_reopen: u32,
    es_ok_run: u32,
    last_es_valid_ns: Option<i64>,
    win: Window,
    bad_windows: u32,
    dss_isolated_until_ns: i64,
    settle_from_ns: i64,
    need_dss: bool,
    pending: Response,
    /// When the filter was last re-initialised for a divergence, ns.
    last_reinit_ns: Option<i64>,
    /// Measurement cycles since the last factorisation.
    since_factorised: u32,
    /// A fault-injection command executed since the last cycle (its code + 1; 0 none).
    pending_injected: u8,
    /// The known-good checkpoint and the candidate ([`CHECKPOINT_WINDOWS`] healthy windows
    /// before it is promoted; discarded by any alarm).
    good: Option<Checkpoint>,
    candidate: Option<Checkpoint>,
    drift_now: [f64; 3],
    status: FdirStatus,
    /// The earliest time at which a cycle with only a gyro packet needs FDIR's decisions
    /// (so the general path), set after each general cycle ([`Fdir::refresh_quiet_until`]).
    quiet_until_ns: i64,
    /// Per-head consistency: consecutive disagreeing two-head samples, consecutive invalid
    /// samples per head, consecutive readmission-consistent samples per isolated head.
    head_disagree_run: u32,
    head_bad_run: [u32; 2],
    head_ok_run: [u32; 2],
}

/// Which earth-sensor heads a sample is to be fused from ([`Fdir::es_heads`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HeadUse {
    /// Both heads, as one measurement.
    Both,
    /// This head alone (the other isolated or invalid).
    One(usize),
    /// Neither this sample (the heads disagree; not yet decided which).
    Hold,
    /// The heads have disagreed for `es_head_isolate_after` samples: the caller isolates the
    /// one farther from the filter's prediction ([`Fdir::isolate_head`]) and flies on the other.
    Decide,
}

impl Fdir {
    /// Build from validated parameters.
    pub fn new(p: FdirParams) -> Self {
        Fdir {
            threshold: p.window_threshold(),
            p,
            es_run: 0,
            es_since_reopen: 0,
            dss_run: 0,
            dss_since_reopen: 0,
            es_ok_run: 0,
            last_es_valid_ns: None,
            win: Window::default(),
            bad_windows: 0,
            dss_isolated_until_ns: i64::MIN,
            settle_from_ns: 0,
            need_dss: false,
            pending: Response::default(),
            last_reinit_ns: None,
            since_factorised: 0,
            pending_injected: 0,
            good: None,
            candidate: None,
            drift_now: [0.0; 3],
            status: FdirStatus::default(),
            quiet_until_ns: i64::MIN,
            head_disagree_run: 0,
            head_bad_run: [0; 2],
            head_ok_run: [0; 2],
        }
    }

    /// Parameters.
    pub fn params(&self) -> &FdirParams {
        &self.p
    }

    /// The published state.
    pub fn status(&self) -> &FdirStatus {
        &self.status
    }

    /// The mode restriction in force.
    #[inline(always)]
    pub fn cap(&self) -> ModeCap {
        self.status.cap
    }

    /// Detection and responses on.
    #[inline(always)]
    pub fn enabled(&self) -> bool {
        self.p.enabled
    }

    /// Whether an alarm is active.
    pub fn active(&self, bits: u16) -> bool {
        self.status.alarms & bits != 0
    }

    /// The start of a cycle: this cycle's decision flags cleared.
    #[inline(always)]
    pub fn begin_cycle(&mut self) {
        self.status.raised = 0;
        self.status.cleared = 0;
        self.status.reinit = false;
        self.status.injected = core::mem::take(&mut self.pending_injected);
    }

    fn raise(&mut self, t_ns: i64, bits: u16) {
        let new = bits & !self.status.alarms;
        if new == 0 {
            return;
        }
        self.candidate = None;
        self.status.alarms |= new;
        self.status.raised |= new;
        for i in 0..alarm::N {
            if new & (1 << i) != 0 {
                self.status.n_raised[i] = self.status.n_raised[i].saturating_add(1);
                self.status.first_raised_t_ns[i].get_or_insert(t_ns);
            }
        }
    }

    fn clear(&mut self, bits: u16) {
        let gone = bits & self.status.alarms;
        self.status.alarms &= !gone;
        self.status.cleared |= gone;
    }

    /// The earth sensor is isolated (not to be fused).
    #[inline(always)]
    pub fn es_isolated(&self) -> bool {
        self.p.enabled && self.active(alarm::ES_FAULT)
    }

    /// The sun sensor is isolated at `t_ns`.
    #[inline(always)]
    pub fn dss_isolated(&self, t_ns: i64) -> bool {
        self.p.enabled && t_ns < self.dss_isolated_until_ns
    }

    /// A fused (accepted or gated) earth-sensor sample. Returns whether the attitude
    /// covariance is to be re-opened now.
    pub fn es_sample(
        &mut self,
        t_ns: i64,
        accepted: bool,
        nis: f64,
        nu: [f64; 2],
        s: [f64; 2],
    ) -> bool {
        if accepted {
            self.es_run = 0;
            self.es_since_reopen = 0;
            if self.p.enabled {
                self.clear(alarm::ES_SUSPECTED);
                self.window_push(t_ns, nis, nu, s);
            }
            return false;
        }
        self.es_run = self.es_run.saturating_add(1);
        self.es_since_reopen += 1;
        let n = self.p.es_reopen_after;
        let reopen = n > 0 && self.es_since_reopen >= n;
        if reopen {
            self.es_since_reopen = 0;
            self.status.n_es_reopened += 1;
        }
        if self.p.enabled {
            if reopen {
                self.raise(t_ns, alarm::ES_SUSPECTED);
            }
            if self.es_run >= self.p.es_fault_after {
                self.raise(t_ns, alarm::ES_FAULT);
                self.es_ok_run = 0;
            }
        }
        reopen
    }

    /// The per-head consistency test of a two-head conical sample (FDIR on): `valid` per head,
    /// `agree` when both are valid and their one-head measurements agree within
    /// `es_head_disagree_rad` (the length of the roll–pitch difference). Counts per sample only (no deadline: the quiet path
    /// has nothing to decide). An isolated head is readmitted after `es_head_clear_after`
    /// agreeing samples in a row; a head invalid for `es_head_lost_after` samples while the
    /// other is valid is isolated; two valid heads that disagree are held (not fused) and,
    /// after `es_head_isolate_after` samples, handed to the caller to decide.
    pub fn es_heads(&mut self, t_ns: i64, valid: [bool; 2], agree: bool) -> HeadUse {
        let bits = [alarm::ES_HEAD0, alarm::ES_HEAD1];
        for k in 0..2 {
            if self.active(bits[k]) {
                if agree {
                    self.head_ok_run[k] += 1;
                    if self.head_ok_run[k] >= self.p.es_head_clear_after {
                        self.head_ok_run[k] = 0;
                        self.clear(bits[k]);
                    }
                } else {
                    self.head_ok_run[k] = 0;
                }
            }
        }
        let iso = [self.active(bits[0]), self.active(bits[1])];
        match (iso[0], iso[1]) {
            (false, false) => {}
            (true, false) if valid[1] => return HeadUse::One(1),
            (false, true) if valid[0] => return HeadUse::One(0),
            _ => return HeadUse::Hold,
        }
        for k in 0..2 {
            if valid[k] {
                self.head_bad_run[k] = 0;
            } else if valid[1 - k] {
                self.head_bad_run[k] += 1;
                if self.head_bad_run[k] >= self.p.es_head_lost_after {
                    self.head_bad_run[k] = 0;
                    self.isolate_head(t_ns, k);
                }
            }
        }
        match valid {
            [true, true] if agree => {
                self.head_disagree_run = 0;
                HeadUse::Both
            }
            [true, true] => {
                self.head_disagree_run += 1;
                if self.head_disagree_run >= self.p.es_head_isolate_after {
                    self.head_disagree_run = 0;
                    HeadUse::Decide
                } else {
                    HeadUse::Hold
                }
            }
            [true, false] => HeadUse::One(0),
            [false, true] => HeadUse::One(1),
            [false, false] => HeadUse::Hold,
        }
    }

    /// Isolate earth-sensor head `k` (0 or 1): alarm `es_head<k>_isolated`; the other head
    /// flies alone until `k` is readmitted. Never both: refused while the other is isolated.
    pub fn isolate_head(&mut self, t_ns: i64, k: usize) {
        let bits = [alarm::ES_HEAD0, alarm::ES_HEAD1];
        if k < 2 && !self.active(bits[1 - k]) {
            self.head_ok_run[k] = 0;
            self.raise(t_ns, bits[k]);
        }
    }

    /// An earth-sensor sample while the sensor is isolated: its innovation against the
    /// filter's prediction (not fused). Clears the fault after `es_clear_after` in a row within
    /// `es_clear_rad` on both axes. (An absolute bound, not the NIS: the re-openings before the
    /// declaration widened P, and its growth while the sensor is out would let a still-faulty
    /// sensor pass a χ² gate.)
    pub fn es_isolated_sample(&mut self, nu: [f64; 2]) {
        let bound = self.p.es_clear_rad;
        if libm::fabs(nu[0]) <= bound && libm::fabs(nu[1]) <= bound {
            self.es_ok_run += 1;
        } else {
            self.es_ok_run = 0;
        }
        if self.es_ok_run >= self.p.es_clear_after {
            self.es_ok_run = 0;
            self.es_run = 0;
            self.es_since_reopen = 0;
            self.clear(alarm::ES_FAULT | alarm::ES_SUSPECTED);
        }
    }

    /// A fused (accepted or gated) sun-sensor sample. Returns whether the attitude covariance
    /// is to be re-opened now.
    pub fn dss_sample(&mut self, t_ns: i64, accepted: bool) -> bool {
        if accepted {
            self.dss_run = 0;
            self.dss_since_reopen = 0;
            self.need_dss = false;
            if self.p.enabled {
                self.clear(alarm::DSS_SUSPECTED | alarm::DSS_FAULT);
            }
            return false;
        }
        self.dss_run = self.dss_run.saturating_add(1);
        self.dss_since_reopen += 1;
        let n = self.p.dss_reopen_after;
        let reopen = n > 0 && self.dss_since_reopen >= n;
        if reopen {
            self.dss_since_reopen = 0;
            self.status.n_dss_reopened += 1;
        }
        if self.p.enabled {
            if reopen {
                self.raise(t_ns, alarm::DSS_SUSPECTED);
            }
            if self.dss_run >= self.p.dss_fault_after {
                self.raise(t_ns, alarm::DSS_FAULT);
                self.dss_run = 0;
                let iso_ns = (self.p.dss_isolation_s * 1e9) as i64;
                self.dss_isolated_until_ns = t_ns.saturating_add(iso_ns);
            }
        }
        reopen
    }

    /// Earth-sensor presence, every general cycle once initialised: `valid` when the cycle had
    /// a valid sample.
    pub fn es_presence(&mut self, t_ns: i64, valid: bool) {
        if valid {
            self.last_es_valid_ns = Some(t_ns);
            self.clear(alarm::ES_LOST);
            return;
        }
        let since = self.last_es_valid_ns.get_or_insert(t_ns);
        if !self.p.enabled {
            return;
        }
        let lost_ns = (self.p.es_loss_s * 1e9) as i64;
        if t_ns.saturating_sub(*since) >= lost_ns {
            self.raise(t_ns, alarm::ES_LOST);
        }
    }

    /// After a general cycle: the earliest time at which a cycle with only a gyro packet needs
    /// FDIR's decisions, which only the general path makes — the earth-sensor loss deadline
    /// ([`Fdir::es_presence`]), the end of the settling time ([`Fdir::end_cycle`]: the
    /// restriction lifted, a flagged divergence cleared; taken 1 ns early, so that the general
    /// path's own test decides), at once with an injection to report. One comparison per quiet
    /// cycle ([`Fdir::decision_due`]).
    pub fn refresh_quiet_until(&mut self) {
        let mut t = i64::MAX;
        if self.pending_injected != 0 {
            t = i64::MIN;
        }
        let st = &self.status;
        if self.p.enabled {
            if let (0, Some(s)) = (st.alarms & alarm::ES_LOST, self.last_es_valid_ns) {
                t = t.min(s.saturating_add((self.p.es_loss_s * 1e9) as i64));
            }
            let settling = st.cap != ModeCap::Safe
                && (st.cap != ModeCap::Nominal || st.alarms & alarm::FILTER_DIVERGED != 0)
                && !self.need_dss;
            if settling {
                let settle_ns = (self.p.settle_s * 1e9) as i64;
                t = t.min(
                    self.settle_from_ns
                        .saturating_add(settle_ns)
                        .saturating_sub(1),
                );
            }
        }
        self.quiet_until_ns = t;
    }

    /// Whether a cycle with only a gyro packet at `t_ns` needs FDIR's decisions, so the
    /// general path (see [`Fdir::refresh_quiet_until`]).
    #[inline(always)]
    pub fn decision_due(&self, t_ns: i64) -> bool {
        t_ns >= self.quiet_until_ns
    }

    /// Whether this measurement cycle's health check includes the LDLᵀ factorisation (every
    /// `factorise_every`-th).
    #[inline(always)]
    pub fn factorise_due(&mut self) -> bool {
        self.since_factorised += 1;
        let due = self.since_factorised >= self.p.factorise_every;
        if due {
            self.since_factorised = 0;
        }
        due
    }

    /// The result of a covariance health check (`factorised`: the LDLᵀ ran too).
    pub fn health(&mut self, t_ns: i64, ok: bool, factorised: bool) {
        self.status.n_health_checks += 1;
        self.status.n_factorisations += u64::from(factorised);
        if ok {
            self.clear(alarm::COV_HEALTH);
            return;
        }
        self.status.n_health_failures += 1;
        self.raise(t_ns, alarm::COV_HEALTH | alarm::FILTER_DIVERGED);
        self.settle_from_ns = t_ns;
        self.pending.reinit_filter = true;
    }

    /// The windows declare the filter diverged: flagged; re-initialised if
    /// `reinit_on_divergence` and the last such re-initialisation is `reinit_holdoff_s` old.
    fn declare_diverged(&mut self, t_ns: i64) {
        self.raise(t_ns, alarm::FILTER_DIVERGED);
        let holdoff_ns = (self.p.reinit_holdoff_s * 1e9) as i64;
        let due = self
            .last_reinit_ns
            .is_none_or(|t0| t_ns.saturating_sub(t0) >= holdoff_ns);
        if self.p.reinit_on_divergence && due {
            self.pending.reinit_filter = true;
            self.last_reinit_ns = Some(t_ns);
        }
    }

    /// One accepted ES update into the window; evaluate the window when full.
    fn window_push(&mut self, t_ns: i64, nis: f64, nu: [f64; 2], s: [f64; 2]) {
        let w = &mut self.win;
        w.n += 1;
        w.sum_nis += nis;
        for k in 0..2 {
            w.sum_nu[k] += nu[k];
            w.sum_s[k] += s[k];
        }
        if w.n < self.p.nis_window {
            return;
        }
        let ratio = w.sum_nis / self.threshold;
        // Σν / √(Σ S_ii): N(0, 1) for white innovations.
        let z = |k: usize| libm::fabs(w.sum_nu[k]) / crate::sqrt(w.sum_s[k]);
        let bias_ratio = libm::fmax(z(0), z(1)) / self.p.bias_z;
        self.win = Window::default();
        let st = &mut self.status;
        st.n_windows += 1;
        st.max_window_ratio = libm::fmax(st.max_window_ratio, ratio);
        st.max_bias_ratio = libm::fmax(st.max_bias_ratio, bias_ratio);
        // NaN sums fail the window (a NaN is not `<= 1`).
        let chi_bad = !matches!(
            ratio.partial_cmp(&1.0),
            Some(core::cmp::Ordering::Less | core::cmp::Ordering::Equal)
        );
        let bias_bad = !matches!(
            bias_ratio.partial_cmp(&1.0),
            Some(core::cmp::Ordering::Less | core::cmp::Ordering::Equal)
        );
        self.flag(t_ns, alarm::NIS_WINDOW, chi_bad);
        self.flag(t_ns, alarm::NIS_BIAS, bias_bad);
        self.checkpoint_window(!(chi_bad || bias_bad));
        if chi_bad || bias_bad {
            self.settle_from_ns = t_ns;
            self.bad_windows += 1;
            if self.bad_windows >= self.p.windows_to_declare {
                self.bad_windows = 0;
                self.declare_diverged(t_ns);
            }
        } else {
            self.bad_windows = 0;
        }
    }

    /// A window ended: promote the candidate after [`CHECKPOINT_WINDOWS`] healthy windows with
    /// no alarm, and take a new one; an unhealthy window discards it.
    fn checkpoint_window(&mut self, healthy: bool) {
        if !(healthy && self.status.alarms == 0 && self.es_run == 0) {
            self.candidate = None;
            return;
        }
        match self.candidate.as_mut() {
            Some(c) => {
                c.windows += 1;
                if c.windows >= CHECKPOINT_WINDOWS {
                    self.good = self.candidate.take();
                }
            }
            None => {
                self.candidate = Some(Checkpoint {
                    drift_rad_s: self.drift_now,
                    delta_rad: [0.0; 3],
                    windows: 0,
                })
            }
        }
    }

    /// The filter's covariance is propagated over `dt_s` with the drift estimate `drift`
    /// (unchanged over that time): the checkpoints' attitudes drift apart from the filter's by
    /// `−(b − b_ck) dt`.
    #[inline(always)]
    pub fn propagated(&mut self, drift: [f64; 3], dt_s: f64) {
        self.drift_now = drift;
        for c in [self.good.as_mut(), self.candidate.as_mut()]
            .into_iter()
            .flatten()
        {
            for k in 0..3 {
                c.delta_rad[k] -= (drift[k] - c.drift_rad_s[k]) * dt_s;
            }
        }
    }

    /// The filter folded a measurement correction `corr` (rad) into its attitude.
    #[inline(always)]
    pub fn corrected(&mut self, corr: [f64; 3]) {
        for c in [self.good.as_mut(), self.candidate.as_mut()]
            .into_iter()
            .flatten()
        {
            for k in 0..3 {
                c.delta_rad[k] += corr[k];
            }
        }
    }

    /// The known-good checkpoint, if any.
    pub fn checkpoint(&self) -> Option<&Checkpoint> {
        self.good.as_ref()
    }

    fn flag(&mut self, t_ns: i64, bit: u16, on: bool) {
        if on {
            self.raise(t_ns, bit);
        } else {
            self.clear(bit);
        }
    }

    /// Record that the filter was re-initialised at `t_ns`.
    pub fn reinitialised(&mut self, t_ns: i64) {
        self.good = None;
        self.candidate = None;
        self.status.reinit = true;
        self.status.n_reinits += 1;
        self.win = Window::default();
        self.bad_windows = 0;
        self.settle_from_ns = t_ns;
        self.need_dss = self.p.reacquire_needs_dss;
        if self.status.cap == ModeCap::Nominal {
            self.status.cap = ModeCap::DirectSensor;
        }
    }

    /// Record a fault-injection command (its code), reported in the next cycle's status.
    pub fn injected(&mut self, code: u8) {
        self.pending_injected = code.saturating_add(1);
        self.quiet_until_ns = i64::MIN;
    }

    /// The end of a cycle's detection: the mode restriction and the responses.
    pub fn end_cycle(&mut self, t_ns: i64) -> Response {
        if !self.p.enabled {
            return Response::default();
        }
        let mut r = core::mem::take(&mut self.pending);
        let st = &mut self.status;
        if st.alarms & (alarm::ES_FAULT | alarm::ES_LOST) != 0 {
            st.cap = ModeCap::Safe;
        } else if st.cap == ModeCap::Safe {
            // The earth sensor is back: direct-sensor control from a fresh direct attitude.
            st.cap = ModeCap::DirectSensor;
            self.settle_from_ns = t_ns;
            r.reinit_direct = true;
        } else if !r.reinit_filter
            && !self.need_dss
            && t_ns.saturating_sub(self.settle_from_ns) as f64 * 1e-9 >= self.p.settle_s
        {
            // Healthy for the settling time (and yaw observed after a re-initialisation):
            // the filter back in the loop, a flagged divergence cleared.
            st.cap = ModeCap::Nominal;
            self.clear(alarm::FILTER_DIVERGED);
        }
        r
    }
}

/// A ground test command of the flight software's fault-injection port
/// ([`crate::FlightSoftware::inject`]): a single-event upset of the filter's memory. Not a
/// flight function; it exists so that FDIR can be tested end to end through the same interface a
/// ground test would use. Out-of-range indices are refused (the command returns `false`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FaultInjection {
    /// Add `delta` to filter state element `index` (layout of [`crate::kf::idx`], SI).
    StateAdd {
        /// State index.
        index: usize,
        /// Added value, SI units of the state.
        delta: f64,
    },
    /// Overwrite filter state element `index`.
    StateSet {
        /// State index.
        index: usize,
        /// New value, SI.
        value: f64,
    },
    /// Overwrite one covariance element `P[row][col]` (only that word).
    CovarianceSet {
        /// Row.
        row: usize,
        /// Column.
        col: usize,
        /// New value, SI.
        value: f64,
    },
}

impl FaultInjection {
    /// Integer code (0 state add, 1 state set, 2 covariance set), for events.
    pub fn code(&self) -> u8 {
        match self {
            FaultInjection::StateAdd { .. } => 0,
            FaultInjection::StateSet { .. } => 1,
            FaultInjection::CovarianceSet { .. } => 2,
        }
    }
}

/// Covariance health: a positive and finite diagonal, exact symmetry (every propagation and
/// update writes one triangle to both halves, so P is symmetric to the bit and any difference
/// is an upset: the XOR of the two words' bits, OR-ed over the pairs), and (`factorise`) an
/// LDLᵀ factorisation with every pivot positive and finite ([`ldlt_positive`]). Reads the
/// column-major storage of an n×n matrix; allocation-free, branch-free but for the result.
pub fn covariance_healthy<const N: usize>(p: &[[f64; N]; N], factorise: bool) -> bool {
    let (mut dmin, mut dmax, mut finite) = (f64::INFINITY, 0.0f64, 0.0f64);
    for (i, col) in p.iter().enumerate() {
        let d = col[i];
        dmin = if d < dmin { d } else { dmin };
        dmax = if d > dmax { d } else { dmax };
        // 0 when finite, NaN otherwise (`v − v`).
        #[allow(clippy::eq_op)]
        {
            finite += d - d;
        }
    }
    let mut asym = 0u64;
    for i in 1..N {
        for j in 0..i {
            asym |= p[j][i].to_bits() ^ p[i][j].to_bits();
        }
    }
    // A NaN diagonal makes `finite` NaN, and the comparison false.
    let cheap = finite == 0.0 && dmin > 0.0 && dmax < f64::INFINITY && asym == 0;
    cheap && (!factorise || ldlt_positive(p))
}

/// LDLᵀ of the symmetric matrix (lower triangle read): true when every pivot `D_jj` is
/// positive and finite (P positive definite). Right-looking, on a copy: at step j every later
/// column k is updated on and below the diagonal, `A_ik −= A_ij A_kj / D_j` (i ≥ k), whose
/// terms are independent (no dependency chain; vectorised in pairs): about N³/6
/// multiply-adds.
#[inline(never)]
pub fn ldlt_positive<const N: usize>(p: &[[f64; N]; N]) -> bool {
    let mut a = *p;
    for j in 0..N {
        let dj = a[j][j];
        if !(dj > 0.0 && dj < f64::INFINITY) {
            return false;
        }
        let inv = 1.0 / dj;
        let (left, right) = a.split_at_mut(j + 1);
        let col_j = &left[j];
        for (c, col_k) in right.iter_mut().enumerate() {
            let k = j + 1 + c;
            let l_kj = col_j[k] * inv;
            // Rows from k rounded down to even: whole pairs (the one extra row above the
            // diagonal takes a value never read).
            let i0 = k & !1;
            for (x, y) in col_k[i0..].iter_mut().zip(&col_j[i0..]) {
                *x -= y * l_kj;
            }
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_hilferty_matches_the_poisson_sum() {
        // Exact for even dof: P(χ²_2M > x) = e^{−x/2} Σ_{i<M} (x/2)^i / i!.
        fn sf(x: f64, m: u32) -> f64 {
            let h = x / 2.0;
            let (mut t, mut s) = (1.0f64, 1.0f64);
            for i in 1..m {
                t *= h / f64::from(i);
                s += t;
            }
            (-h + s.ln()).exp()
        }
        for (m, z, p) in [(64u32, 5.612, 1e-8), (32, 5.612, 1e-8), (64, 4.7534, 1e-6)] {
            let q = wilson_hilferty(2.0 * f64::from(m), z);
            let tail = sf(q, m);
            // Conservative and within a factor 1.5 of the intended false-alarm probability.
            assert!(tail <= p && tail > p / 1.5, "M {m}: q {q}, tail {tail:e}");
        }
        assert!((FdirParams::default().window_threshold() - 239.41).abs() < 0.01);
    }

    #[test]
    fn ldlt_detects_indefinite_and_asymmetric_matrices() {
        let mut p = [[0.0f64; 4]; 4];
        for i in 0..4 {
            p[i][i] = 2.0 + i as f64;
        }
        p[0][1] = 0.5;
        p[1][0] = 0.5;
        assert!(covariance_healthy(&p, true));
        // Positive diagonal but indefinite: |ρ| > 1.
        let mut q = p;
        q[0][1] = 3.0;
        q[1][0] = 3.0;
        assert!(covariance_healthy(&q, false), "the cheap checks pass");
        assert!(!covariance_healthy(&q, true), "the factorisation fails");
        let mut a = p;
        a[2][3] = 1e-3;
        assert!(!covariance_healthy(&a, false), "asymmetric");
        let mut n = p;
        n[3][1] = f64::NAN;
        assert!(!covariance_healthy(&n, false), "NaN off-diagonal");
        let mut z = p;
        z[2][2] = 0.0;
        assert!(!covariance_healthy(&z, false));
    }

    #[test]
    fn persistence_reopens_then_declares_then_isolates() {
        let mut f = Fdir::new(FdirParams::default());
        let mut reopens = 0;
        for k in 0..119 {
            f.begin_cycle();
            reopens += u32::from(f.es_sample(k, false, 100.0, [1.0; 2], [1.0; 2]));
            assert!(!f.active(alarm::ES_FAULT));
        }
        assert_eq!(reopens, 2, "re-opened at 40 and 80");
        assert!(f.active(alarm::ES_SUSPECTED));
        f.es_sample(119, false, 100.0, [1.0; 2], [1.0; 2]);
        assert!(f.active(alarm::ES_FAULT) && f.es_isolated());
        assert_eq!(f.end_cycle(119), Response::default());
        assert_eq!(f.cap(), ModeCap::Safe);
        // Consistent samples clear it after 20 in a row (an inconsistent one restarts).
        let (ok, bad) = ([1e-3, -2e-3], [1e-3, 0.1]);
        for k in 0..19 {
            f.es_isolated_sample(ok);
            assert!(f.es_isolated(), "{k}");
        }
        f.es_isolated_sample(bad);
        for _ in 0..19 {
            f.es_isolated_sample(ok);
        }
        assert!(f.es_isolated());
        f.es_isolated_sample(ok);
        assert!(!f.es_isolated());
        let r = f.end_cycle(200);
        assert!(r.reinit_direct && f.cap() == ModeCap::DirectSensor);
        assert_eq!(f.status().first_raised_t_ns[1], Some(119));
    }

    #[test]
    fn window_test_declares_divergence_and_reacquires_after_settling() {
        let p = FdirParams {
            reacquire_needs_dss: true,
            settle_s: 10.0,
            reinit_on_divergence: true,
            ..FdirParams::default()
        };
        let mut f = Fdir::new(p);
        // Consistent windows (NIS = 2 each, zero-mean innovations): no alarm.
        for k in 0..640 {
            let sgn = if k % 2 == 0 { 1.0 } else { -1.0 };
            f.es_sample(k, true, 2.0, [sgn, -sgn], [1.0, 1.0]);
        }
        assert_eq!(f.status().alarms, 0);
        assert_eq!(f.status().n_windows, 10);
        // NIS 5 per update: Σ = 320 > 239 in every window; the second declares.
        let mut declared_at = None;
        for k in 640..640 + 128 {
            let sgn = if k % 2 == 0 { 1.0 } else { -1.0 };
            f.es_sample(k, true, 5.0, [sgn, -sgn], [1.0, 1.0]);
            if f.active(alarm::FILTER_DIVERGED) && declared_at.is_none() {
                declared_at = Some(k);
            }
        }
        assert!(f.active(alarm::NIS_WINDOW) && !f.active(alarm::NIS_BIAS));
        assert_eq!(declared_at, Some(640 + 127));
        let r = f.end_cycle(1_000);
        assert!(r.reinit_filter);
        f.reinitialised(1_000);
        assert_eq!(f.cap(), ModeCap::DirectSensor);
        // Settled but no sun-sensor update yet: still direct.
        assert!(!f.end_cycle(20_000_000_000).reinit_filter);
        assert_eq!(f.cap(), ModeCap::DirectSensor);
        f.dss_sample(20_000_000_000, true);
        f.end_cycle(20_000_000_001);
        assert_eq!(f.cap(), ModeCap::Nominal);
        assert!(!f.active(alarm::FILTER_DIVERGED));
    }

    #[test]
    fn divergence_is_flagged_only_by_default_and_reinitialised_once_per_holdoff() {
        let diverge = |f: &mut Fdir, t0: i64| {
            for k in 0..128 {
                f.es_sample(t0 + k, true, 5.0, [0.0; 2], [1.0, 1.0]);
            }
            f.end_cycle(t0 + 128)
        };
        let mut f = Fdir::new(FdirParams::default());
        assert!(!diverge(&mut f, 0).reinit_filter);
        assert!(f.active(alarm::FILTER_DIVERGED) && f.cap() == ModeCap::Nominal);
        let mut f = Fdir::new(FdirParams {
            reinit_on_divergence: true,
            ..FdirParams::default()
        });
        assert!(diverge(&mut f, 0).reinit_filter);
        f.reinitialised(128);
        // Again within the holdoff: flagged, not re-initialised.
        assert!(!diverge(&mut f, 1_000_000_000_000).reinit_filter);
        assert_eq!(f.status().n_raised[8], 1, "still active: raised once");
        assert!(diverge(&mut f, 30_000_000_000_000).reinit_filter);
    }

    #[test]
    fn bias_test_flags_a_biased_window() {
        let mut f = Fdir::new(FdirParams::default());
        // Normalised innovation 0.8 on roll every sample: √64 · 0.8 = 6.4 > 6; NIS small.
        for k in 0..64 {
            f.es_sample(k, true, 0.7, [0.8, 0.0], [1.0, 1.0]);
        }
        assert!(f.active(alarm::NIS_BIAS) && !f.active(alarm::NIS_WINDOW));
    }

    #[test]
    fn disabled_fdir_only_reopens() {
        let mut f = Fdir::new(FdirParams {
            enabled: false,
            ..FdirParams::default()
        });
        let mut reopens = 0;
        for k in 0..400 {
            reopens += u32::from(f.es_sample(k, false, 100.0, [1.0; 2], [1.0; 2]));
            f.es_presence(k * 1_000_000_000, false);
        }
        assert_eq!(reopens, 10);
        assert_eq!(f.status().alarms, 0);
        assert_eq!(f.end_cycle(0), Response::default());
    }

    #[test]
    fn earth_sensor_loss_is_declared_after_es_loss_s() {
        let mut f = Fdir::new(FdirParams::default());
        f.es_presence(0, true);
        f.es_presence(1_900_000_000, false);
        assert!(!f.active(alarm::ES_LOST));
        f.es_presence(2_000_000_000, false);
        assert!(f.active(alarm::ES_LOST));
        f.end_cycle(2_000_000_000);
        assert_eq!(f.cap(), ModeCap::Safe);
        f.es_presence(2_250_000_000, true);
        assert!(f.end_cycle(2_250_000_000).reinit_direct);
        assert_eq!(f.cap(), ModeCap::DirectSensor);
    }

    #[test]
    fn heads_are_held_then_isolated_then_readmitted() {
        let mut f = Fdir::new(FdirParams::default());
        assert_eq!(f.es_heads(0, [true, true], true), HeadUse::Both);
        // Disagreeing: held for 7 samples, then the caller decides.
        for k in 1..8 {
            assert_eq!(f.es_heads(k, [true, true], false), HeadUse::Hold);
        }
        assert_eq!(f.es_heads(8, [true, true], false), HeadUse::Decide);
        f.isolate_head(8, 1);
        assert!(f.active(alarm::ES_HEAD1) && f.status().raised == alarm::ES_HEAD1);
        // Both isolated is refused.
        f.isolate_head(8, 0);
        assert!(!f.active(alarm::ES_HEAD0));
        assert_eq!(f.es_heads(9, [true, true], false), HeadUse::One(0));
        // Readmitted after 120 agreeing samples in a row (a disagreeing one restarts).
        for k in 0..119 {
            assert_eq!(f.es_heads(10 + k, [true, true], true), HeadUse::One(0));
        }
        assert_eq!(f.es_heads(200, [true, true], false), HeadUse::One(0));
        for k in 0..119 {
            assert_eq!(f.es_heads(300 + k, [true, true], true), HeadUse::One(0));
        }
        assert_eq!(f.es_heads(500, [true, true], true), HeadUse::Both);
        assert!(!f.active(alarm::ES_HEAD1));
        // An invalid head: the other flown at once, isolated after 8 samples.
        for k in 0..7 {
            assert_eq!(f.es_heads(600 + k, [false, true], false), HeadUse::One(1));
            assert!(!f.active(alarm::ES_HEAD0));
        }
        assert_eq!(f.es_heads(607, [false, true], false), HeadUse::One(1));
        assert!(f.active(alarm::ES_HEAD0));
        assert_eq!(f.status().n_raised[9], 1);
        assert_eq!(f.es_heads(608, [false, false], false), HeadUse::Hold);
    }

    #[test]
    fn fdir_params_are_validated_by_name() {
        let e = FdirParams {
            nis_window: 2,
            ..FdirParams::default()
        }
        .validate()
        .unwrap_err();
        assert_eq!(e.field, "fdir.nis_window");
        assert!(FdirParams::default().validate().is_ok());
    }
}
