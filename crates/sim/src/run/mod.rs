//! The scenario runner: an event scheduler on integer nanoseconds that holds
//! the truth world, the sensor models and the flight software together.
//!
//! ## Loop
//! Rate groups (period, ns): gyro = flight-software cycle, earth sensor, sun
//! sensor, SPS, time-series logging. The k-th event of a group is at
//! `k · period` exactly (no accumulated rounding). The next event time is
//! the minimum over the groups; at each event time, in this order:
//! 1. `world.advance_to(t, &latched_command)` (orbit, attitude, wheels); at
//!    an earth-sensor, sun-sensor, SPS or log event also
//!    `world.update_environment()` (Sun, eclipse, GMST — not needed by the
//!    gyro or the per-cycle metrics, so not computed at pure gyro ticks) and
//!    the eclipse entry/exit check; snapshot;
//! 2. each due sensor samples the snapshot and enqueues its bus message with
//!    `deliver_at = t + latency` (SPS latency from the scenario; others 0);
//! 3. at a gyro tick: the gyro packet for the interval ending at t (from
//!    the world's `∫ω dt` since the previous tick,
//!    `World::take_rate_integral`) and every
//!    message delivered by t (the latest of each kind; `None` when none
//!    arrived since the previous cycle) plus the wheel tachometers go to
//!    `FlightSoftware::step`; the wheel command is latched (zero-order hold)
//!    until the next cycle; the metrics of that cycle are accumulated;
//! 4. at a log tick a time-series row is recorded (after the cycle when both
//!    fall on the same instant).
//!
//! The first gyro tick (t = 0) only latches the gyro's reference attitude;
//! the first flight-software cycle is at one gyro period.
//!
//! Eclipse entry/exit events are detected at the environment updates, i.e.
//! with the resolution of the fastest of those groups (the 250 ms earth
//! sensor by default), not at every 32.768 ms cycle; an event carries the
//! time of the first update that sees the new state.
//!
//! The flight software sees bus messages only; truth is read for metrics,
//! events and logs. Truth-side faults (`[faults]`, docs/model.md#faults) are
//! applied here, to what the sensors put on the bus (a failed earth-sensor
//! head, the sun sensor absent) and to the torque the wheels apply, by
//! `nadir_truth::faults::Faults`; without a `[faults]` section none is built
//! and those calls are not made. The wheel tachometer (the true momenta, quantised by
//! `wheels.tach_lsb_nms`) and the applied torque (the command × (1 + ε),
//! `wheels.torque_scale_error_ppm`) come from `nadir_truth::actuators::WheelDrive`;
//! the residual-drift metric's truth is every gyro error that acts as drift
//! (`crate::metrics::drift`).
//!
//! ## Metrics
//! Every flight-software cycle of the steady-state window is accumulated
//! into [`crate::metrics::cycle::RunMetrics`] (its module doc gives the
//! definitions and the batching).
//!
//! ## Rows and events
//! Each time-series row and each event goes to a [`RecordSink`] as it is
//! produced ([`run_to`]; one dynamic call per row, every `output.interval_s`
//! of simulated time, and per event — about 3,400 in the default run —
//! nothing per cycle beyond the test for a sink), so the runner holds no
//! time series: what a run keeps in memory is the sink's business. The
//! sink's calls are timed (two clock reads each) and left out of the loop's
//! wall time (`RunResult::wall_time_s`, `sink_time_s`): writing the outputs
//! is not simulating, and was done after the loop before they were
//! streamed. A sink's write error ends the run with [`RunError::Write`]. [`run`] with `record`
//! collects into a [`Recorded`] sink and returns the rows and events in the
//! [`RunResult`]; without a sink, no row is formed and no event detected.
//!
//! No allocation per step (the app's file sinks format into reused
//! buffers; [`Recorded`] is preallocated, its event list grows amortised). No large copies per step: the snapshot is read by reference,
//! and the cycle's telemetry (~650 bytes) is copied out only when a log row
//! or the end of the run will read it.
//!
//! Verified by `crates/sim/tests/end_to_end.rs` (short scenario metric
//! bounds, determinism) and `crates/sim/tests/streaming.rs` (streamed rows
//! and events the same as recorded ones, a failing sink ends the run).

pub mod cost;
pub mod ground;

use crate::metrics::cycle::estimation_error;
pub use crate::metrics::cycle::{MetricSet, RunMetrics};
use crate::metrics::drift::ActingDrift;
use crate::metrics::nees6;
use crate::metrics::windowed::Windowed;
use crate::outputs::{Col, Event, EventKind, RecordSink, Recorded, Row, TimeSeries, N_COLS};
use crate::scenario::Scenario;
use crate::DEG;
use nadir_fsw::{FlightSoftware, Mode, OrbitSource, Telemetry};
use nadir_geometry::consts::R_EARTH_M;
use nadir_geometry::consts::S_PER_H;
use nadir_geometry::Vec3;
use nadir_interfaces::{EarthSensorOutput, FswInputs, SpsFix, SunSensorAngles, WheelCommand};
use nadir_truth::actuators::WheelDrive;
use nadir_truth::faults::Faults;
use nadir_truth::rng::RngStreams;
use nadir_truth::sensors::conical::ConicalEarthSensor;
use nadir_truth::sensors::earth_sensor::{EarthSensor, EarthSensorModel, ParametricEarthSensor};
use nadir_truth::sensors::gyro_cluster::GyroCluster;
use nadir_truth::sensors::intrusion::Intruders;
use nadir_truth::sensors::sps::Sps;
use nadir_truth::sensors::sun_sensor::SunSensor;
use nadir_truth::world::World;
use nadir_truth::TruthSnapshot;
use std::time::{Duration, Instant};

/// Runner errors: construction, cancellation, a sink's write error.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The truth world rejected its configuration (the scenario's checks
    /// should have caught it).
    #[error("truth world configuration rejected: {0}")]
    World(#[from] nadir_truth::world::WorldError),
    /// A sensor model rejected its configuration.
    #[error("sensor configuration rejected: {0}")]
    Sensor(#[from] nadir_truth::sensors::gyro::SensorConfigError),
    /// The flight software rejected its parameters.
    #[error("flight-software parameters rejected: {0}")]
    FlightSoftware(#[from] nadir_fsw::FswConfigError),
    /// The ground segment could not make its prediction ([`ground`]).
    #[error(transparent)]
    Ground(#[from] crate::scenario::ScenarioError),
    /// A run on another thread panicked (a bug; the message names the run).
    #[error("{0} panicked")]
    Panicked(&'static str),
    /// The progress callback asked the run to stop (an interrupt).
    #[error("run cancelled")]
    Cancelled,
    /// The record sink failed (a streamed output file could not be written).
    #[error("writing the outputs: {0}")]
    Write(#[source] std::io::Error),
}

/// What a progress callback returns: `Continue(())` to go on, `Break(())`
/// to stop the run (it then returns [`RunError::Cancelled`]). The callback
/// is called every 16 384 flight-software cycles (about 9 simulated
/// minutes) and once at the end, so a stop request is seen within
/// milliseconds of wall time.
pub type Flow = std::ops::ControlFlow<()>;

/// A progress callback that reports nothing and never stops the run.
pub fn quiet(_t_ns: i64) -> Flow {
    Flow::Continue(())
}

/// What a run produces.
#[derive(Clone, Debug)]
pub struct RunResult {
    /// Metrics.
    pub metrics: RunMetrics,
    /// Time series (empty unless recorded by [`run`] / [`run_observed`]
    /// with `record`).
    pub timeseries: TimeSeries,
    /// Events (likewise).
    pub events: Vec<Event>,
    /// Time-series rows produced (recorded or streamed; 0 without a sink).
    pub n_rows: usize,
    /// Events produced (likewise).
    pub n_events: usize,
    /// Wall time of the simulation loop, s, without the time spent in the
    /// sink (`sink_time_s`: formatting and writing streamed outputs, which
    /// used to be written after the loop).
    pub wall_time_s: f64,
    /// Wall time spent in the sink's calls during the loop, s.
    pub sink_time_s: f64,
    /// Final telemetry.
    pub final_telemetry: Telemetry,
    /// The flight-software cycle, s.
    pub cycle_s: f64,
}

/// A message waiting for delivery (fixed capacity, no allocation).
struct Pending<T: Copy, const N: usize> {
    buf: [(i64, T); N],
    len: usize,
}

impl<T: Copy + Default, const N: usize> Pending<T, N> {
    fn new() -> Self {
        Pending {
            buf: [(0, T::default()); N],
            len: 0,
        }
    }
    fn push(&mut self, deliver_at: i64, m: T) {
        if self.len == N {
            // Oldest is dropped (cannot happen with latency < one period · N).
            self.buf.copy_within(1.., 0);
            self.len -= 1;
        }
        self.buf[self.len] = (deliver_at, m);
        self.len += 1;
    }
    /// [`Self::take_delivered`] into `out`, converted by `f` (`None` when
    /// nothing was delivered); an empty queue costs one test and a
    /// discriminant store.
    #[inline(always)]
    fn take_delivered_into<U>(&mut self, t: i64, out: &mut Option<U>, f: impl FnOnce(T) -> U) {
        if self.len == 0 {
            *out = None;
            return;
        }
        *out = self.take_delivered(t).map(f);
    }
    /// The earliest delivery time queued (`i64::MAX` when empty).
    fn earliest(&self) -> i64 {
        self.buf[..self.len]
            .iter()
            .fold(i64::MAX, |m, &(d, _)| m.min(d))
    }
    /// The latest message delivered by `t` (older delivered ones are discarded).
    fn take_delivered(&mut self, t: i64) -> Option<T> {
        let mut latest = None;
        let mut keep = 0;
        for i in 0..self.len {
            let (d, m) = self.buf[i];
            if d <= t {
                latest = Some(m);
            } else {
                self.buf[keep] = (d, m);
                keep += 1;
            }
        }
        self.len = keep;
        latest
    }
}

#[derive(Clone, Copy)]
struct EsMsg(EarthSensorOutput);
impl Default for EsMsg {
    fn default() -> Self {
        EsMsg(EarthSensorOutput::Angles(Default::default()))
    }
}

/// Truth pitch orbit-rate variation h/r² − ω0, rad/s (log rows; the per-cycle
/// metrics take `h/r²` from [`TruthSnapshot::orbit_relative`]).
fn orbit_rate_var_true(s: &TruthSnapshot, omega0: f64) -> f64 {
    let r = s.r_eci_m.norm();
    s.r_eci_m.cross(&s.v_eci_m_s).norm() / (r * r) - omega0
}

/// Run a scenario. `record` keeps the time series and events in the
/// result (a [`Recorded`] sink; [`run_to`] streams them instead);
/// `progress` is called now and then with the simulation time reached
/// (ns), and may stop the run ([`Flow`]).
pub fn run(
    scn: &Scenario,
    record: bool,
    progress: &mut dyn FnMut(i64) -> Flow,
) -> Result<RunResult, RunError> {
    run_recorded(scn, record, progress, None)
}

/// [`run`], handing every time-series row and event to `sink` as it is
/// produced (one call per row, every `output.interval_s`, and per event);
/// the result's `timeseries` and `events` stay empty, `n_rows` and
/// `n_events` count what was handed over. A sink error ends the run with
/// [`RunError::Write`]. The caller finishes the sink
/// ([`RecordSink::finish`]).
pub fn run_to(
    scn: &Scenario,
    sink: &mut dyn RecordSink,
    progress: &mut dyn FnMut(i64) -> Flow,
) -> Result<RunResult, RunError> {
    run_inner(scn, Some(sink), MetricSet::Full, progress, None)
}

/// The rows a run of `scn` logs: t = 0, Δ, 2Δ, … ≤ duration.
pub fn expected_rows(scn: &Scenario) -> usize {
    (scn.duration_ns / scn.output_interval_ns + 1) as usize
}

/// [`run_inner`] into a [`Recorded`] sink when `record` (its rows and
/// events moved into the result), else without a sink.
fn run_recorded(
    scn: &Scenario,
    record: bool,
    progress: &mut dyn FnMut(i64) -> Flow,
    bus_observer: Option<&mut BusObserver<'_>>,
) -> Result<RunResult, RunError> {
    if !record {
        return run_inner(scn, None, MetricSet::Full, progress, bus_observer);
    }
    let mut rec = Recorded::with_capacity(expected_rows(scn) + 1, 16_384, scn.wheels.count);
    let mut r = run_inner(scn, Some(&mut rec), MetricSet::Full, progress, bus_observer)?;
    r.timeseries = rec.timeseries;
    r.events = rec.events;
    Ok(r)
}

/// [`run`] accumulating only `set` (no time series or events): the
/// no-orbit-rate-compensation comparison run uses [`MetricSet::PointingOnly`].
pub fn run_metrics(
    scn: &Scenario,
    set: MetricSet,
    progress: &mut dyn FnMut(i64) -> Flow,
) -> Result<RunResult, RunError> {
    run_inner(scn, None, set, progress, None)
}

/// [`run`], calling `bus_observer` with every flight-software cycle's inputs (exactly the bus
/// messages the flight software was given) and outputs. Used by the replay test
/// (`crates/sim/tests/replay.rs`) to prove the flight software needs nothing but the bus.
pub fn run_observed(
    scn: &Scenario,
    record: bool,
    progress: &mut dyn FnMut(i64) -> Flow,
    bus_observer: &mut dyn FnMut(&FswInputs, &nadir_fsw::FswOutputs),
) -> Result<RunResult, RunError> {
    run_recorded(scn, record, progress, Some(bus_observer))
}

/// What [`run_observed`] calls with every cycle's inputs and outputs.
type BusObserver<'a> = dyn FnMut(&FswInputs, &nadir_fsw::FswOutputs) + 'a;

/// The run loop; `bus_observer` `None` for the runs nothing observes (no
/// call per cycle).
fn run_inner(
    scn: &Scenario,
    mut sink: Option<&mut dyn RecordSink>,
    set: MetricSet,
    progress: &mut dyn FnMut(i64) -> Flow,
    mut bus_observer: Option<&mut BusObserver<'_>>,
) -> Result<RunResult, RunError> {
    // The ground stage, unless the caller ran it ([`ground::prepare`]).
    let prepared;
    let scn = if scn.ground == crate::scenario::GroundCorrections::Uplinked {
        scn
    } else {
        prepared = ground::prepare(scn)?;
        &prepared
    };
    let mut md = Models::new(scn)?;
    let omega0 = scn.orbit.omega0_rad_s();
    let (end, ss_start) = (scn.duration_ns, scn.steady_state_start_ns);
    let mut clock = Schedule::new(scn, md.es.period_ns());
    let mut bus = BusQueues::new();
    let (mut n_rows, mut row_time) = (0usize, Duration::ZERO);
    // The DSS is fused as a yaw measurement (1 dof) by default, or as two angles (2 dof).
    let mut m = RunMetrics::new(if scn.fsw.filter.dss_yaw_only { 1 } else { 2 }, set);
    if scn.budget.windowed && set == MetricSet::Full {
        m.windowed = Some(Box::new(Windowed::new(scn.budget.cycles.clone())));
    }
    let mut cmd = WheelCommand::default();
    // Telemetry of the latest cycle, copied out of the cycle's outputs only
    // when a log row or the end of the run will read it (a ~650-byte copy
    // per cycle otherwise).
    let mut last_tel = nadir_fsw::FswOutputs::default().telemetry;
    let mut ev = EventDetector::new(md.world.snapshot_ref().in_eclipse(), &md.sps);
    let mut have_tel = false;
    // Ground test commands for the fault-injection port, in time order.
    let mut commands = scn.fault_injection.clone();
    commands.sort_by_key(|c| c.0);
    let mut next_command = 0usize;
    let mut next_command_t = commands.first().map_or(i64::MAX, |c| c.0);

    let t_wall = Instant::now();
    loop {
        let t = clock.next_gyro.min(clock.next_env);
        if t > end {
            break;
        }
        md.world.advance_to(t, &md.applied_torque(t, &cmd));
        // The environment (Sun, eclipse, GMST) only where something reads it.
        let env_due = t == clock.next_env;
        if env_due {
            md.world.update_environment();
            if let Some(s) = sink.as_deref_mut() {
                ev.eclipse(s, t, md.world.snapshot_ref())?;
            }
            bus.sample_sensors(&mut md, &mut clock, t);
        }

        if t == clock.next_gyro {
            // The gyro's true increment: ∫ω dt since the previous gyro tick
            // (taken at t = 0 too, to start the integral there).
            let dtheta_true = md.world.take_rate_integral();
            let snap = md.world.snapshot_ref();
            if clock.k_gyro == 0 {
                md.gyro.reset(snap);
            } else {
                bus.inputs.t_ns = t;
                bus.inputs.gyro = Some(md.gyro.sample_rate_integral(snap, &dtheta_true));
                if md.gyro.is_six_channel() {
                    bus.inputs.gyro_redundant = md.gyro.sample_redundant(snap, &dtheta_true);
                }
                if let Some(f) = md.faults.as_mut() {
                    gyro_fault(f, &mut bus.inputs);
                }
                bus.deliver(t);
                bus.inputs.wheels = Some(md.drive.tach(t, &snap.wheel_h_nms));
                if t >= next_command_t {
                    next_command_t = send_commands(&mut md.fsw, &commands, &mut next_command, t);
                }
                let out = md.fsw.step(&bus.inputs);
                if let Some(obs) = bus_observer.as_deref_mut() {
                    obs(&bus.inputs, out);
                }
                cmd = out.wheel_command;
                let tel = &out.telemetry;
                let next_cycle = clock.next_gyro + clock.p_gyro;
                if next_cycle > clock.next_log || next_cycle > end {
                    last_tel = *tel;
                }
                have_tel = true;
                m.n_cycles += 1;
                m.covariance_resets += tel.covariance_reset as u64;
                if tel.mode != m.fdir.prev_mode {
                    m.fdir.transition(t, tel.mode);
                }
                if tel.wheel_failed != m.fdir.prev_wheel_failed {
                    m.fdir.wheels_failed(t, tel.wheel_failed);
                }
                if t >= ss_start {
                    let drift = md
                        .drift
                        .acting(snap, md.gyro.true_drift_flown(tel.gyro.used_mask));
                    m.accumulate(snap, tel, drift, omega0);
                }
                if let Some(s) = sink.as_deref_mut() {
                    ev.cycle(s, t, tel, &md.sps)?;
                }
                if clock.k_gyro & 0x3fff == 0 && progress(t).is_break() {
                    return Err(RunError::Cancelled);
                }
            }
            clock.k_gyro += 1;
            clock.next_gyro += clock.p_gyro;
        }

        if t == clock.next_log {
            if let Some(s) = sink.as_deref_mut() {
                let row = log_row(&mut md, &last_tel, have_tel, bus.last_es.as_ref(), omega0);
                let t0 = Instant::now();
                let r = s.row(&row);
                row_time += t0.elapsed();
                r.map_err(RunError::Write)?;
                n_rows += 1;
            }
            clock.next_log += clock.p_log;
        }
        if env_due {
            clock.next_env = clock.next_non_gyro();
        }
    }
    let sink_time = row_time + ev.sink_time;
    let wall_time_s = t_wall.elapsed().saturating_sub(sink_time).as_secs_f64();
    if progress(end).is_break() {
        return Err(RunError::Cancelled);
    }
    m.finish();
    m.take_counters(&last_tel);
    Ok(RunResult {
        metrics: m,
        timeseries: TimeSeries::default(),
        events: Vec::new(),
        n_rows,
        n_events: ev.n_events,
        wall_time_s,
        sink_time_s: sink_time.as_secs_f64(),
        final_telemetry: last_tel,
        cycle_s: scn.gyro.period_ns as f64 * 1e-9,
    })
}

/// Send the fault-injection commands due at `t` (those from `*next` with a time ≤ t) to the
/// flight software's port, as a ground station would between two cycles; returns the time of
/// the next one (`i64::MAX`: none).
#[cold]
fn send_commands(
    fsw: &mut FlightSoftware,
    commands: &[(i64, nadir_fsw::fdir::FaultInjection)],
    next: &mut usize,
    t: i64,
) -> i64 {
    while let Some((tc, cmd)) = commands.get(*next) {
        if *tc > t {
            return *tc;
        }
        fsw.inject(cmd);
        *next += 1;
    }
    i64::MAX
}

/// The gyro packets as the faulty package outputs them (a `[faults]` section only).
#[cold]
fn gyro_fault(f: &mut Faults, inputs: &mut FswInputs) {
    if let Some(a) = inputs.gyro.as_mut() {
        f.gyro(a, inputs.gyro_redundant.as_mut());
    }
}

/// The truth world, the sensor models and the flight software of a run.
struct Models {
    world: World,
    gyro: GyroCluster,
    es: EarthSensor,
    dss: SunSensor,
    sps: Sps,
    fsw: FlightSoftware,
    /// The wheels' drive and tachometer errors.
    drive: WheelDrive,
    /// Every gyro error that acts as drift (the residual-drift metric's truth).
    drift: ActingDrift,
    /// The `[faults]` injector (`None`: no fault configured, no call).
    faults: Option<Faults>,
}

impl Models {
    /// Build every model from the scenario, each noise source drawing from
    /// its own stream named under the master seed.
    fn new(scn: &Scenario) -> Result<Models, RunError> {
        let streams = RngStreams::new(scn.seed);
        let es = earth_sensor(scn, &streams)?;
        Ok(Models {
            world: World::new(&scn.world)?,
            gyro: match scn.gyro_six_channel {
                None => GyroCluster::body_axes(scn.gyro, &streams)?,
                Some(d) => GyroCluster::six_channel(scn.gyro, d, &streams)?,
            },
            es,
            dss: SunSensor::new(scn.sun_sensor, &streams)?,
            sps: Sps::new(scn.sps.clone(), &streams)?,
            fsw: FlightSoftware::new(scn.fsw)?,
            drive: WheelDrive::new(&scn.wheels.drive),
            drift: ActingDrift::new(&scn.gyro, &scn.fsw.gyro),
            faults: (!scn.faults.is_empty()).then(|| Faults::new(scn.faults)),
        })
    }

    /// The torque the wheels apply over the step ending at `t`: the
    /// command through the drive's errors and any wheel fault.
    #[inline(always)]
    fn applied_torque(&self, t: i64, cmd: &WheelCommand) -> WheelCommand {
        let a = self.drive.applied(cmd);
        match &self.faults {
            None => a,
            Some(f) => f.wheel_torque(t, a),
        }
    }
}

/// The scenario's earth-sensor model, with its Sun/Moon intrusion when the
/// scenario switches it on (docs/model.md#intrusion).
fn earth_sensor(scn: &Scenario, streams: &RngStreams) -> Result<EarthSensor, RunError> {
    let intrusion = scn.earth_sensor.intrusion;
    let intruders = |horizon_height_m: f64| {
        let jd_tt0 = nadir_truth::time::jd_tt(&scn.world.epoch);
        Intruders::new(intrusion, jd_tt0, R_EARTH_M + horizon_height_m)
    };
    Ok(match &scn.conical_earth_sensor {
        Some(c) => {
            let es = ConicalEarthSensor::new(*c, streams)?.with_view(scn.earth_sensor.view());
            EarthSensor::Conical(if intrusion.enabled() {
                es.with_intrusion(intruders(c.horizon.height_m)?)
            } else {
                es
            })
        }
        None => {
            let es = ParametricEarthSensor::new(scn.earth_sensor.clone(), streams)?;
            EarthSensor::Parametric(if intrusion.enabled() {
                es.with_intrusion(intruders(PARAMETRIC_HORIZON_HEIGHT_M)?)
            } else {
                es
            })
        }
    })
}

/// Horizon height of the parametric sensor's occultation test for the
/// Sun/Moon intrusion (the default conical sensor's h0), m.
const PARAMETRIC_HORIZON_HEIGHT_M: f64 = 40_000.0;

/// The rate groups: the next event time of each (`k · period`, advanced by
/// one period per event: exact in integers) and the gyro tick count.
struct Schedule {
    k_gyro: i64,
    p_gyro: i64,
    p_es: i64,
    p_dss: i64,
    p_sps: i64,
    p_log: i64,
    sps_latency: i64,
    next_gyro: i64,
    next_es: i64,
    next_dss: i64,
    next_sps: i64,
    next_log: i64,
    /// The earliest of the groups other than the gyro (the events that read
    /// the environment), recomputed only after such an event.
    next_env: i64,
}

impl Schedule {
    fn new(scn: &Scenario, p_es: i64) -> Schedule {
        Schedule {
            k_gyro: 0,
            p_gyro: scn.gyro.period_ns,
            p_es,
            p_dss: scn.sun_sensor.period_ns,
            p_sps: scn.sps.period_ns,
            p_log: scn.output_interval_ns,
            sps_latency: scn.sps.latency_ns,
            next_gyro: 0,
            next_es: 0,
            next_dss: 0,
            next_sps: 0,
            next_log: 0,
            next_env: 0,
        }
    }

    #[inline(always)]
    fn next_non_gyro(&self) -> i64 {
        self.next_es
            .min(self.next_dss)
            .min(self.next_sps)
            .min(self.next_log)
    }
}

/// The sensors' messages on their way to the flight software, and the
/// cycle's bus inputs, updated field by field in place (no per-cycle
/// construction and copy of the whole struct).
struct BusQueues {
    q_es: Pending<EsMsg, 4>,
    q_dss: Pending<SunSensorAngles, 4>,
    q_sps: Pending<SpsFix, 64>,
    /// The earliest delivery time over the three queues (`i64::MAX` when
    /// all are empty).
    next_delivery: i64,
    /// Whether `inputs` may hold a message (to be reset to `None` at the
    /// next cycle).
    inputs_have_msgs: bool,
    inputs: FswInputs,
    /// The latest earth-sensor message delivered (for the log rows).
    last_es: Option<EarthSensorOutput>,
}

impl BusQueues {
    fn new() -> BusQueues {
        BusQueues {
            q_es: Pending::new(),
            q_dss: Pending::new(),
            q_sps: Pending::new(),
            next_delivery: i64::MAX,
            inputs_have_msgs: false,
            inputs: FswInputs {
                t_ns: 0,
                gyro: None,
                gyro_redundant: None,
                earth_sensor: None,
                sun_sensor: None,
                sps: None,
                wheels: None,
            },
            last_es: None,
        }
    }

    /// Each sensor due at `t` samples the world's snapshot and enqueues its
    /// message with `deliver_at = t + latency` (SPS latency from the
    /// scenario; others 0).
    #[inline(always)]
    fn sample_sensors(&mut self, md: &mut Models, c: &mut Schedule, t: i64) {
        let snap = md.world.snapshot_ref();
        if t == c.next_es {
            let m = md.es.sample(snap);
            let m = match md.faults.as_mut() {
                None => m,
                Some(f) => f.earth_sensor(m),
            };
            self.q_es.push(t, EsMsg(m));
            self.next_delivery = self.next_delivery.min(t);
            c.next_es += c.p_es;
        }
        if t == c.next_dss {
            let m = md.dss.sample(snap);
            if let Some(m) = match &md.faults {
                None => Some(m),
                Some(f) => f.sun_sensor(m),
            } {
                self.q_dss.push(t, m);
                self.next_delivery = self.next_delivery.min(t);
            }
            c.next_dss += c.p_dss;
        }
        if t == c.next_sps {
            self.q_sps.push(t + c.sps_latency, md.sps.sample(snap));
            self.next_delivery = self.next_delivery.min(t + c.sps_latency);
            c.next_sps += c.p_sps;
        }
    }

    /// Every message delivered by `t` into the cycle's inputs (the latest of
    /// each kind; `None` when none arrived since the previous cycle). The
    /// queues are read only when a message is due (the same inputs: before
    /// `next_delivery` every queue delivers nothing).
    #[inline(always)]
    fn deliver(&mut self, t: i64) {
        let inp = &mut self.inputs;
        if t >= self.next_delivery {
            self.q_es
                .take_delivered_into(t, &mut inp.earth_sensor, |e| e.0);
            if inp.earth_sensor.is_some() {
                self.last_es = inp.earth_sensor;
            }
            self.q_dss
                .take_delivered_into(t, &mut inp.sun_sensor, |m| m);
            self.q_sps.take_delivered_into(t, &mut inp.sps, |m| m);
            self.next_delivery = self
                .q_es
                .earliest()
                .min(self.q_dss.earliest())
                .min(self.q_sps.earliest());
            self.inputs_have_msgs = true;
        } else if self.inputs_have_msgs {
            (inp.earth_sensor, inp.sun_sensor, inp.sps) = (None, None, None);
            self.inputs_have_msgs = false;
        }
    }
}

/// The time-series row at a log tick (after the cycle when both fall on
/// the same instant).
fn log_row(
    md: &mut Models,
    tel: &Telemetry,
    have_tel: bool,
    last_es: Option<&EarthSensorOutput>,
    omega0: f64,
) -> Row {
    let (lat, lon) = md.world.geodetic_lat_lon_rad();
    let torques = md.world.external_torque_parts_body_nm();
    let snap = md.world.snapshot_ref();
    fill_row(
        snap,
        tel,
        have_tel,
        last_es,
        &md.es,
        md.drift
            .acting(snap, md.gyro.true_drift_flown(tel.gyro.used_mask)),
        omega0,
        (lat, lon),
        torques,
    )
}

/// The events' state between cycles: the previous eclipse state, mode and
/// SPS outage state, the outage edges, and the events emitted.
struct EventDetector {
    prev_eclipse: bool,
    prev_mode: Mode,
    prev_wheel_failed: [bool; 4],
    prev_outage: bool,
    /// The six-channel gyro's parity alarm at the previous cycle.
    prev_gyro_alarm: bool,
    /// The SPS outage edges in ns, sorted, with an `i64::MAX` sentinel;
    /// `next_edge` indexes the first one not yet passed.
    outage_edges: Vec<i64>,
    next_edge: usize,
    n_events: usize,
    /// Time spent in the sink's `event`.
    sink_time: Duration,
}

impl EventDetector {
    fn new(in_eclipse: bool, sps: &Sps) -> Self {
        let mut outage_edges: Vec<i64> = sps.outage_edges_ns().chain([i64::MAX]).collect();
        outage_edges.sort_unstable();
        EventDetector {
            prev_eclipse: in_eclipse,
            prev_mode: Mode::DirectSensor,
            prev_wheel_failed: [false; 4],
            prev_outage: false,
            prev_gyro_alarm: false,
            outage_edges,
            next_edge: 0,
            n_events: 0,
            sink_time: Duration::ZERO,
        }
    }

    fn emit(
        &mut self,
        sink: &mut dyn RecordSink,
        t_ns: i64,
        kind: EventKind,
        value: f64,
    ) -> Result<(), RunError> {
        self.n_events += 1;
        let t0 = Instant::now();
        let r = sink.event(&Event { t_ns, kind, value });
        self.sink_time += t0.elapsed();
        r.map_err(RunError::Write)
    }

    /// The six-channel gyro's decisions: a channel isolated (valued with its index), the
    /// parity alarm raised or cleared.
    #[cold]
    fn gyro(
        &mut self,
        sink: &mut dyn RecordSink,
        t: i64,
        g: &nadir_fsw::gyro_redundancy::RedundancyStatus,
    ) -> Result<(), RunError> {
        for c in 0..nadir_fsw::gyro_redundancy::N_CHANNELS {
            if g.isolated_now & (1 << c) != 0 {
                self.emit(sink, t, EventKind::GyroChannelIsolated, c as f64)?;
            }
        }
        if g.alarm != self.prev_gyro_alarm {
            let kind = if g.alarm {
                EventKind::GyroParityAlarm
            } else {
                EventKind::GyroParityAlarmCleared
            };
            self.emit(sink, t, kind, f64::NAN)?;
            self.prev_gyro_alarm = g.alarm;
        }
        Ok(())
    }

    /// FDIR's decisions of one cycle: the command executed, the alarms raised and cleared
    /// (one event each, valued with the alarm's bit index), the re-initialisation.
    #[cold]
    fn fdir(
        &mut self,
        sink: &mut dyn RecordSink,
        t: i64,
        f: &nadir_fsw::fdir::FdirStatus,
    ) -> Result<(), RunError> {
        if f.injected != 0 {
            self.emit(sink, t, EventKind::FdirInjection, f64::from(f.injected - 1))?;
        }
        for i in 0..nadir_fsw::fdir::alarm::N {
            if f.raised & (1 << i) != 0 {
                self.emit(sink, t, EventKind::FdirAlarm, i as f64)?;
            }
            if f.cleared & (1 << i) != 0 {
                self.emit(sink, t, EventKind::FdirAlarmCleared, i as f64)?;
            }
        }
        if f.reinit {
            self.emit(sink, t, EventKind::FdirFilterReinit, f64::NAN)?;
        }
        Ok(())
    }

    /// A wheel newly declared failed by the controller's tachometer monitor: one
    /// `fdir_wheel_failed` event per wheel, valued with its index.
    #[cold]
    fn wheels_failed(
        &mut self,
        sink: &mut dyn RecordSink,
        t: i64,
        failed: [bool; 4],
    ) -> Result<(), RunError> {
        for (w, f) in failed.iter().enumerate() {
            if *f && !self.prev_wheel_failed[w] {
                self.emit(sink, t, EventKind::FdirWheelFailed, w as f64)?;
            }
        }
        self.prev_wheel_failed = failed;
        Ok(())
    }

    /// Eclipse entry / exit, at an environment update.
    #[inline(always)]
    fn eclipse(
        &mut self,
        sink: &mut dyn RecordSink,
        t: i64,
        snap: &TruthSnapshot,
    ) -> Result<(), RunError> {
        let ecl = snap.in_eclipse();
        if ecl == self.prev_eclipse {
            return Ok(());
        }
        self.prev_eclipse = ecl;
        let kind = if ecl {
            EventKind::EclipseEntry
        } else {
            EventKind::EclipseExit
        };
        self.emit(sink, t, kind, snap.sun_visible_fraction)
    }

    /// The events of one flight-software cycle, from its telemetry and the
    /// SPS outage schedule.
    #[inline(always)]
    fn cycle(
        &mut self,
        sink: &mut dyn RecordSink,
        t: i64,
        tel: &Telemetry,
        sps: &Sps,
    ) -> Result<(), RunError> {
        if tel.mode != self.prev_mode {
            self.emit(sink, t, EventKind::ModeChange, tel.mode.code() as f64)?;
            self.prev_mode = tel.mode;
        }
        if tel.wheel_failed != self.prev_wheel_failed {
            self.wheels_failed(sink, t, tel.wheel_failed)?;
        }
        if tel.dss_updated {
            self.emit(sink, t, EventKind::DssUpdate, tel.dss_nis)?;
        }
        if tel.es_gated {
            self.emit(sink, t, EventKind::EsGated, tel.es_nis)?;
        }
        if tel.dss_gated {
            self.emit(sink, t, EventKind::DssGated, tel.dss_nis)?;
        }
        if tel.covariance_reset {
            self.emit(sink, t, EventKind::CovarianceReset, f64::NAN)?;
        }
        let f = &tel.fdir;
        if (f.raised | f.cleared) != 0 || f.reinit || f.injected != 0 {
            self.fdir(sink, t, f)?;
        }
        if tel.gyro.isolated_now != 0 || tel.gyro.alarm != self.prev_gyro_alarm {
            self.gyro(sink, t, &tel.gyro)?;
        }
        // The outage state changes only at an edge: tested at the first
        // cycle at or after each.
        if t >= self.outage_edges[self.next_edge] {
            let outage = sps.in_outage(t);
            if outage != self.prev_outage {
                let kind = if outage {
                    EventKind::SpsOutageStart
                } else {
                    EventKind::SpsOutageEnd
                };
                self.emit(sink, t, kind, f64::NAN)?;
                self.prev_outage = outage;
            }
            while self.outage_edges[self.next_edge] <= t {
                self.next_edge += 1;
            }
        }
        debug_assert_eq!(sps.in_outage(t), self.prev_outage, "outage edge missed");
        Ok(())
    }
}

#[allow(clippy::too_many_arguments)]
fn fill_row(
    snap: &TruthSnapshot,
    tel: &Telemetry,
    have_tel: bool,
    last_es: Option<&EarthSensorOutput>,
    es: &EarthSensor,
    true_drift: Vec3,
    omega0: f64,
    (lat, lon): (f64, f64),
    (tau_gg, tau_dist): (Vec3, Vec3),
) -> Row {
    let mut r: Row = [f64::NAN; N_COLS];
    r[Col::MODE as usize] = tel.mode.code() as f64;
    fill_truth(
        &mut r,
        snap,
        last_es,
        es,
        true_drift,
        omega0,
        (lat, lon),
        (tau_gg, tau_dist),
    );
    if have_tel {
        fill_telemetry(&mut r, snap, tel, true_drift, omega0);
    }
    r
}

/// The truth side of a row: orbit, Sun, eclipse, sub-satellite point, the
/// true attitude, rate and drift, the earth sensor's truth and output,
/// wheel momenta and torques.
#[allow(clippy::too_many_arguments)]
fn fill_truth(
    r: &mut Row,
    snap: &TruthSnapshot,
    last_es: Option<&EarthSensorOutput>,
    es: &EarthSensor,
    true_drift: Vec3,
    omega0: f64,
    (lat, lon): (f64, f64),
    (tau_gg, tau_dist): (Vec3, Vec3),
) {
    let mut set = |c: Col, v: f64| r[c as usize] = v;
    for (c, v) in [
        (Col::TAU_GG_X, tau_gg.x),
        (Col::TAU_GG_Y, tau_gg.y),
        (Col::TAU_GG_Z, tau_gg.z),
        (Col::TAU_DIST_X, tau_dist.x),
        (Col::TAU_DIST_Y, tau_dist.y),
        (Col::TAU_DIST_Z, tau_dist.z),
    ] {
        set(c, v);
    }
    let dph = DEG * S_PER_H;
    set(Col::T, snap.t_ns as f64 / 1e9);
    set(Col::R_X, snap.r_eci_m.x);
    set(Col::R_Y, snap.r_eci_m.y);
    set(Col::R_Z, snap.r_eci_m.z);
    set(Col::V_X, snap.v_eci_m_s.x);
    set(Col::V_Y, snap.v_eci_m_s.y);
    set(Col::V_Z, snap.v_eci_m_s.z);
    set(Col::SUN_X, snap.sun_dir_eci.x);
    set(Col::SUN_Y, snap.sun_dir_eci.y);
    set(Col::SUN_Z, snap.sun_dir_eci.z);
    set(Col::ECLIPSE, if snap.in_eclipse() { 1.0 } else { 0.0 });
    set(Col::LAT, lat * DEG);
    set(Col::LON, lon * DEG);
    let att = snap.attitude_angles_rad();
    set(Col::ROLL_TRUE, att.x * DEG);
    set(Col::PITCH_TRUE, att.y * DEG);
    set(Col::YAW_TRUE, att.z * DEG);
    let rate = snap.omega_body_wrt_orbit_rad_s();
    set(Col::RATE_X, rate.x * DEG);
    set(Col::RATE_Y, rate.y * DEG);
    set(Col::RATE_Z, rate.z * DEG);
    set(Col::DRIFT_TRUE_X, true_drift.x * dph);
    set(Col::DRIFT_TRUE_Y, true_drift.y * dph);
    set(Col::DRIFT_TRUE_Z, true_drift.z * dph);
    let sys = es.systematic_error_rad(snap.t_ns);
    set(Col::ES_ROLL_SYS_TRUE, sys[0] * DEG);
    set(Col::ES_PITCH_SYS_TRUE, sys[1] * DEG);
    if let Some(EarthSensorOutput::Angles(a)) = last_es {
        if a.valid {
            set(Col::ES_ROLL_MEAS, a.roll_rad * DEG);
            set(Col::ES_PITCH_MEAS, a.pitch_rad * DEG);
        }
    }
    set(Col::OR_VAR_TRUE, orbit_rate_var_true(snap, omega0));
    for (k, c) in [
        Col::WHEEL_H_X,
        Col::WHEEL_H_Y,
        Col::WHEEL_H_Z,
        Col::WHEEL_H_S,
    ]
    .into_iter()
    .enumerate()
    {
        if k < snap.n_wheels {
            set(c, snap.wheel_h_nms[k]);
        }
    }
}

/// The flight software's side of a row: estimates and their errors, the
/// filter's consistency and 1σ, the SPS orbit rate.
fn fill_telemetry(
    r: &mut Row,
    snap: &TruthSnapshot,
    tel: &Telemetry,
    true_drift: Vec3,
    omega0: f64,
) {
    let mut set = |c: Col, v: f64| r[c as usize] = v;
    let dph = DEG * S_PER_H;
    {
        set(Col::ROLL_EST, tel.att_est_rad[0] * DEG);
        set(Col::PITCH_EST, tel.att_est_rad[1] * DEG);
        set(Col::YAW_EST, tel.att_est_rad[2] * DEG);
        let e = estimation_error(snap, &tel.att_est_rad);
        set(Col::ROLL_ERR, e.x * DEG);
        set(Col::PITCH_ERR, e.y * DEG);
        set(Col::YAW_ERR, e.z * DEG);
        let d = Vec3::from(tel.drift_est_rad_s);
        set(Col::DRIFT_EST_X, d.x * dph);
        set(Col::DRIFT_EST_Y, d.y * dph);
        set(Col::DRIFT_EST_Z, d.z * dph);
        let res = d - true_drift;
        set(Col::DRIFT_RES_X, res.x * dph);
        set(Col::DRIFT_RES_Y, res.y * dph);
        set(Col::DRIFT_RES_Z, res.z * dph);
        set(Col::ES_ROLL_SYS_EST, tel.es_sys_est_rad[0] * DEG);
        set(Col::ES_PITCH_SYS_EST, tel.es_sys_est_rad[1] * DEG);
        set(Col::OR_VAR_EST, tel.omega0e_est_rad_s);
        if tel.orbit_source != OrbitSource::None {
            set(Col::SPS_OR_X, tel.sps_orbit_rate_rad_s[0]);
            set(Col::SPS_OR_Y, tel.sps_orbit_rate_rad_s[1]);
            set(Col::SPS_OR_Z, tel.sps_orbit_rate_rad_s[2]);
            if tel.orbit_source == OrbitSource::Sps {
                set(Col::OR_VAR_SPS, -tel.sps_orbit_rate_rad_s[1] - omega0);
            }
        }
        if let Some(v) = nees6(&[e.x, e.y, e.z, res.x, res.y, res.z], &tel.cov_att_drift) {
            set(Col::NEES, v);
        }
        set(Col::ES_NIS, tel.es_nis);
        set(Col::DSS_NIS, tel.dss_nis);
        let s = &tel.sigma;
        let scale = [DEG, DEG, DEG, dph, dph, dph, 1.0, 1.0, DEG, DEG, DEG, DEG];
        let cols = [
            Col::SIG_ROLL,
            Col::SIG_PITCH,
            Col::SIG_YAW,
            Col::SIG_DRIFT_X,
            Col::SIG_DRIFT_Y,
            Col::SIG_DRIFT_Z,
            Col::SIG_W0E,
            Col::SIG_W0E_DOT,
            Col::SIG_ES_ROLL,
            Col::SIG_ES_ROLL_DOT,
            Col::SIG_ES_PITCH,
            Col::SIG_ES_PITCH_DOT,
        ];
        for i in 0..12 {
            set(cols[i], s[i] * scale[i]);
        }
    }
}
