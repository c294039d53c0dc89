//! Scenario files: TOML in datasheet units → a validated SI [`Scenario`].
//!
//! Two stages:
//! 1. **The file as written** ([`file`], [`parse`]): a user file is
//!    deep-merged over the embedded [`PAPER_TOML`] (keys it leaves out keep
//!    the paper's values), `--set key.path=value` overrides are applied to
//!    the merged table (each key once), and the result is typed into
//!    [`ScenarioFile`] with `serde_path_to_error`, so a type error or an
//!    unknown key names its dotted key path.
//! 2. **Validation, section by section** ([`Scenario::from_file`]): each
//!    section's function checks its keys — each key in one place, against
//!    one range — and converts to SI (radians, metres, seconds, integer
//!    nanoseconds): [`orbit`](self::orbit), [`time`] (duration, output,
//!    epoch and the `"auto"` times), [`spacecraft`] (inertia, wheels,
//!    disturbances and the truth world), [`sensors`] (gyro, parametric
//!    earth sensor, sun sensor, SPS), [`conical`] (the conical-scan earth
//!    sensor and the ground's predicted corrections), [`fsw`] (the
//!    flight software's parameters) and [`faults`] (the optional `[faults]`
//!    section: truth-side hardware faults). A bad value gives
//!    [`ScenarioError::Range`] with the key path as the user wrote it, the
//!    value and the allowed range; a limit that depends on another key says
//!    which key to change and to what.
//!
//! Units and conventions: `docs/model.md#units`; how Table 1 maps to the
//! keys: `docs/model.md#table-1`. Nothing here touches the filesystem
//! except [`load`], which reads the file (at most 10 MB) and names it in
//! errors.
//!
//! Verified by `crates/sim/tests/scenario.rs` (malformed TOML, unknown key,
//! wrong type, out-of-range value, `--set` overrides, paper defaults, the
//! `"auto"` times) and the fuzz target `scenario` (docs/fuzzing.md).

mod conical;
mod error;
mod faults;
mod file;
mod fsw;
mod orbit;
mod parse;
mod sensors;
mod spacecraft;
mod time;

pub(crate) use error::range_err;
pub mod dispersions;
pub use dispersions::Dispersions;
pub use error::{
    clip, short_limit, short_number, ScenarioError, CLIP_FIELD_CHARS, CLIP_QUOTED_CHARS,
};
pub use file::*;
pub use parse::{apply_override, merge, parse_toml, read_limited, type_table, MAX_SCENARIO_BYTES};
pub use time::{
    auto_times, split_jd_utc, tt_minus_utc_s, AutoTimes, PAPER_DURATION_S, PAPER_FILTER_IN_LOOP_S,
    PAPER_STEADY_STATE_S,
};

use nadir_fsw::FswParams;
use nadir_geometry::consts::NS_PER_S;
use nadir_truth::sensors::conical::ConicalEarthSensorConfig;
use nadir_truth::sensors::earth_sensor::EarthSensorConfig;
use nadir_truth::sensors::gyro::GyroConfig;
use nadir_truth::sensors::sps::SpsConfig;
use nadir_truth::sensors::sun_sensor::DssConfig;
use nadir_truth::world::WorldConfig;
use std::path::Path;

/// What the ground segment predicts and uplinks before a run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GroundCorrections {
    /// Nothing to predict (the parametric sensor), or the corrections
    /// are off (`earth_sensor.conical.ground_corrections = false`).
    None,
    /// The conical sensor's systematic error over one orbit, uplinked as
    /// correction coefficients; without its 2ω0 harmonic when the filter
    /// estimates that (`earth_sensor.conical.filter_estimates_2w0`).
    Conical {
        /// Leave the 2ω0 harmonic to the filter.
        filter_estimates_2w0: bool,
    },
    /// The ground stage has run: the flight software's parameters hold what
    /// it uplinked.
    Uplinked,
}

impl GroundCorrections {
    fn of(es: &EarthSensorFile) -> GroundCorrections {
        match (es.model, es.conical.ground_corrections) {
            (EarthSensorModelKind::Conical, true) => GroundCorrections::Conical {
                filter_estimates_2w0: es.conical.filter_estimates_2w0,
            },
            _ => GroundCorrections::None,
        }
    }
}

/// The paper's scenario (Table 1 as `docs/model.md#table-1` reads it), embedded.
pub const PAPER_TOML: &str = include_str!("../../../../scenarios/paper.toml");

/// Orbit, SI.
#[derive(Clone, Copy, Debug)]
pub struct OrbitSi {
    /// Classical elements at the epoch, SI (the truth's own type).
    pub elements: nadir_truth::orbit::Elements,
    /// Nodal period, s.
    pub nodal_period_s: f64,
    /// Force model.
    pub force_model: ForceModelKind,
}

impl OrbitSi {
    /// Nominal orbit rate ω0 = 2π / nodal period, rad/s.
    pub fn omega0_rad_s(&self) -> f64 {
        core::f64::consts::TAU / self.nodal_period_s
    }
}

/// Spacecraft, SI.
#[derive(Clone, Copy, Debug)]
pub struct SpacecraftSi {
    /// Principal inertia (x, y, z), kg m².
    pub inertia_kg_m2: [f64; 3],
    /// Initial roll, pitch, yaw, rad.
    pub initial_attitude_rad: [f64; 3],
    /// Initial body rate w.r.t. the orbit frame, rad/s.
    pub initial_rate_body_wrt_orbit_rad_s: [f64; 3],
    /// Gravity-gradient torque on.
    pub gravity_gradient: bool,
}

/// Wheels, SI.
#[derive(Clone, Copy, Debug)]
pub struct WheelsSi {
    /// Number of wheels (1..=4).
    pub count: usize,
    /// Momentum limit, N m s.
    pub h_max_nms: f64,
    /// Torque limit, N m.
    pub torque_max_nm: f64,
    /// Initial momenta, N m s (unused entries 0).
    pub initial_h_nms: [f64; 4],
    /// Truth error sources of the drive and the tachometer
    /// (`wheels.torque_scale_error_ppm`, `wheels.tach_lsb_nms`).
    pub drive: nadir_truth::actuators::WheelDriveConfig,
}

/// `[budget]`, SI: the windowed indices' windows, and whether a run
/// computes them (only `nadir budget`'s runs do).
#[derive(Clone, Debug, PartialEq)]
pub struct BudgetSi {
    /// Compute RPE and PDE in this run.
    pub windowed: bool,
    /// The windows in flight-software cycles.
    pub cycles: crate::metrics::windowed::WindowCycles,
    /// The RPE windows as the scenario gives them, s (the index names).
    pub rpe_windows_s: Vec<f64>,
}

/// Control, SI.
#[derive(Clone, Copy, Debug)]
pub struct ControlSi {
    /// Filter in the loop after, s.
    pub filter_in_loop_after_s: f64,
    /// Use the SPS-derived orbit-frame motion.
    pub orbit_rate_compensation: bool,
}

/// A validated scenario, SI units.
#[derive(Clone, Debug)]
pub struct Scenario {
    /// Where it came from (file path or `paper`).
    pub source_name: String,
    /// The effective scenario (after merging and overrides), as TOML text.
    pub effective_toml: String,
    /// Master seed.
    pub seed: u64,
    /// Simulated duration, ns.
    pub duration_ns: i64,
    /// Time-series interval, ns.
    pub output_interval_ns: i64,
    /// Steady-state window start, ns.
    pub steady_state_start_ns: i64,
    /// Whether the window start and the filter-in-loop time came from
    /// `"auto"` ([`auto_times`]) rather than a number.
    pub auto_times: AutoTimes,
    /// Epoch (UTC).
    pub epoch: hifitime::Epoch,
    /// Orbit.
    pub orbit: OrbitSi,
    /// Spacecraft.
    pub spacecraft: SpacecraftSi,
    /// Wheels.
    pub wheels: WheelsSi,
    /// Gyro (truth model).
    pub gyro: GyroConfig,
    /// The six-channel layout's per-channel own drifts, rad/s (`None`: three body-axis
    /// channels).
    pub gyro_six_channel: Option<[f64; 6]>,
    /// Earth-sensor model in use.
    pub earth_sensor_model: EarthSensorModelKind,
    /// Earth sensor, parametric model (built and validated in every case; used when selected).
    pub earth_sensor: EarthSensorConfig,
    /// Earth sensor, conical-scan model (when selected).
    pub conical_earth_sensor: Option<ConicalEarthSensorConfig>,
    /// What the ground segment predicts and uplinks before the run (the
    /// run's ground stage, [`crate::run::ground`]).
    pub ground: GroundCorrections,
    /// Sun sensor (truth model).
    pub sun_sensor: DssConfig,
    /// SPS receiver (truth model).
    pub sps: SpsConfig,
    /// Control.
    pub control: ControlSi,
    /// The flight software's parameters (Table 1 defaults with the scenario's
    /// overrides), validated.
    pub fsw: FswParams,
    /// The truth world's configuration, validated.
    pub world: WorldConfig,
    /// `[dispersions]`: what a Monte Carlo run draws (none for a single run).
    pub dispersions: Dispersions,
    /// `[budget]`.
    pub budget: BudgetSi,
    /// `[faults]`: the truth-side faults (empty: none, and no injector is built).
    pub faults: nadir_truth::faults::FaultConfig,
    /// Ground test commands for the flight software's fault-injection port, `(t_ns, command)`
    /// sorted by time (`[fault_injection]`; tests may add their own).
    pub fault_injection: Vec<(i64, nadir_fsw::fdir::FaultInjection)>,
}

impl Scenario {
    /// Validate and convert a typed file to SI, section by section.
    pub fn from_file(
        f: &ScenarioFile,
        source_name: &str,
        effective_toml: String,
    ) -> Result<Scenario, ScenarioError> {
        let orbit = orbit::orbit(&f.orbit)?;
        let times = time::times(f, &orbit)?;
        let epoch = time::epoch(f)?;
        let spacecraft = spacecraft::spacecraft(&f.spacecraft)?;
        let disturbances = spacecraft::disturbances(&f.disturbances)?;
        let wheels = spacecraft::wheels(&f.wheels)?;
        let (gyro, gyro_period_s) = sensors::gyro(&f.gyro, &times)?;
        let gyro_six_channel = sensors::gyro_channels(&f.gyro)?;
        if gyro_six_channel.is_none() && f.fdir.gyro.is_some() {
            return Err(ScenarioError::Range {
                key: "fdir.gyro".into(),
                value: "given".into(),
                allowed: "only with gyro.layout = \"six_channel\" (it tunes that layout's parity \
                          tests)"
                    .into(),
            });
        }
        let earth_sensor =
            sensors::earth_sensor(&f.earth_sensor, orbit.nodal_period_s, &times, &gyro)?;
        let sun_sensor = sensors::sun_sensor(&f.sun_sensor, &gyro)?;
        let sps = sensors::sps(&f.sps, &times, &gyro)?;
        let control = ControlSi {
            filter_in_loop_after_s: times.filter_in_loop_after_s,
            orbit_rate_compensation: f.control.orbit_rate_compensation,
        };
        let wheel_config = spacecraft::wheel_config(&f.wheels, &wheels)?;
        let mut fsw = fsw::fsw_params(&fsw::FswParts {
            epoch: &epoch,
            orbit: &orbit,
            gyro: &gyro,
            gyro_period_s,
            knowledge: &f.knowledge,
            wheels: &wheels,
            wheel_config: &wheel_config,
            control: &control,
            control_file: &f.control,
            filter_file: &f.filter,
            fdir_file: &f.fdir,
            uplink: &f.uplink,
        })?;
        // The channel layout is design, not an error source: the flight software is told it.
        fsw.gyro.redundancy.six_channel = gyro_six_channel.is_some();
        let world = spacecraft::world_config(spacecraft::WorldParts {
            epoch,
            orbit: &orbit,
            orbit_file: &f.orbit,
            spacecraft: &spacecraft,
            wheels: &wheels,
            wheel_config,
            disturbances,
        })?;
        let conical_earth_sensor = match f.earth_sensor.model {
            EarthSensorModelKind::Conical => {
                let rate = sensors::es_rate_hz(&f.earth_sensor, &gyro)?;
                Some(conical::conical(&f.earth_sensor, rate, &orbit, &mut fsw)?)
            }
            EarthSensorModelKind::Parametric => {
                in_lock_range(
                    &f.spacecraft.initial_attitude_deg,
                    f.earth_sensor.lock_range_deg,
                )?;
                None
            }
        };
        fsw::check_fsw(&fsw)?;
        let faults = faults::faults(f, &times, wheels.count)?;
        Ok(Scenario {
            source_name: source_name.to_string(),
            effective_toml,
            seed: f.seed,
            duration_ns: time::s_to_ns(times.duration_s),
            output_interval_ns: time::s_to_ns(times.interval_s),
            steady_state_start_ns: time::s_to_ns(times.steady_state_start_s),
            auto_times: times.auto,
            epoch,
            orbit,
            spacecraft,
            wheels,
            gyro,
            gyro_six_channel,
            earth_sensor_model: f.earth_sensor.model,
            earth_sensor,
            conical_earth_sensor,
            ground: GroundCorrections::of(&f.earth_sensor),
            sun_sensor,
            sps,
            control,
            fsw,
            world,
            dispersions: Dispersions::default(),
            budget: time::budget(&f.budget, &times, &orbit, gyro.period_ns)?,
            faults,
            fault_injection: fsw::fault_injection(&f.fault_injection, times.duration_s)?,
        })
    }

    /// The scenario as the Monte Carlo run with master seed `seed` flies it:
    /// its dispersions drawn from that seed's streams and set in the truth
    /// sections, and the flight software exactly as in this (nominal)
    /// scenario, ground uplink included. Also the drawn values, in key order.
    pub fn dispersed(&self, seed: u64) -> Result<(Scenario, Vec<f64>), ScenarioError> {
        let draws = self.dispersions.draw(seed);
        let mut s = self.with_values(&draws)?;
        s.seed = seed;
        Ok((s, draws))
    }

    /// This scenario with the dispersed keys at `values` (one per
    /// dispersion, in order) and the nominal flight software.
    pub fn with_values(&self, values: &[f64]) -> Result<Scenario, ScenarioError> {
        if self.dispersions.is_empty() {
            return Ok(self.clone());
        }
        let file = type_table(self.dispersions.apply(values))?;
        let mut s = Scenario::from_file(&file, &self.source_name, self.effective_toml.clone())?;
        s.seed = self.seed;
        s.fsw = self.fsw;
        s.ground = self.ground;
        s.budget = self.budget.clone();
        s.fault_injection.clone_from(&self.fault_injection);
        Ok(s)
    }

    /// Validate the scenario at both ends of every draw range, one
    /// dispersion at a time; an error names the dispersion and its value.
    /// A dispersion whose every draw leaves the truth configuration as it
    /// is (a key of a model that is off) is an error too: it would be
    /// reported as dispersed while it changes nothing.
    fn check_dispersions(&self) -> Result<(), ScenarioError> {
        let nominal = self.dispersions.nominal();
        let nominal_truth = self.truth_fingerprint();
        let mut reaches = vec![false; nominal.len()];
        for (i, v) in self.dispersions.extremes() {
            let mut values = nominal.clone();
            values[i] = v;
            let err = |message: String| ScenarioError::Type {
                key: format!("dispersions.\"{}\"", self.dispersions.items[i].key),
                message,
            };
            match self.with_values(&values) {
                Ok(s) => reaches[i] |= s.truth_fingerprint() != nominal_truth,
                Err(e) => {
                    return Err(err(format!(
                        "a draw of {} (an end of its range) is not a valid scenario: {e}",
                        short_number(v)
                    )))
                }
            }
        }
        if let Some(i) = reaches.iter().position(|r| !r) {
            return Err(ScenarioError::Type {
                key: format!("dispersions.\"{}\"", self.dispersions.items[i].key),
                message: "no draw changes the truth world of this scenario (a key of a model \
                          that is off, or a range of one value equal to the key's): remove it, \
                          or switch its model on"
                    .into(),
            });
        }
        Ok(())
    }

    /// Everything the truth world and its sensors are built from, as text:
    /// two scenarios with equal fingerprints fly the same truth.
    pub fn truth_fingerprint(&self) -> String {
        format!(
            "{:?}|{:?}|{:?}|{:?}|{:?}|{:?}|{:?}|{:?}|{:?}|{:?}|{:?}",
            self.world,
            self.gyro,
            self.gyro_six_channel,
            self.earth_sensor_model,
            self.earth_sensor,
            self.conical_earth_sensor,
            self.sun_sensor,
            self.sps,
            self.spacecraft,
            self.wheels,
            self.faults
        )
    }

    /// The same scenario flown with the earlier scheme (no orbit-rate
    /// compensation, in the truth's control description and in the flight
    /// software's parameters): the twin of the degradation claim.
    pub fn without_orbit_rate_compensation(&self) -> Scenario {
        let mut s = self.clone();
        s.control.orbit_rate_compensation = false;
        s.fsw.control.orbit_rate_compensation = false;
        s
    }

    /// Simulated duration, s.
    pub fn duration_s(&self) -> f64 {
        self.duration_ns as f64 / NS_PER_S as f64
    }
}

/// The flight software starts from the earth sensor (docs/model.md#modes) and has no
/// acquisition mode yet: an initial roll or pitch outside the sensor's lock range would leave
/// it blind, the filter never started and the spacecraft tumbling. Refused, naming the key.
fn in_lock_range(att_deg: &[f64; 3], lock_deg: f64) -> Result<(), ScenarioError> {
    for (i, a) in att_deg.iter().enumerate().take(2) {
        if a.is_nan() || a.abs() >= lock_deg {
            return Err(ScenarioError::Range {
                key: format!("spacecraft.initial_attitude_deg[{i}]"),
                value: format!("{a}"),
                allowed: format!(
                    "|roll|, |pitch| < earth_sensor.lock_range_deg = {} (the earth sensor must \
                     see the Earth at the start: nadir has no acquisition mode yet)",
                    lock_deg
                ),
            });
        }
    }
    Ok(())
}

/// Build a scenario from an optional user TOML text (merged over the paper's
/// defaults) and `--set` overrides.
pub fn build(
    user_text: Option<(&str, &str)>,
    overrides: &[String],
) -> Result<Scenario, ScenarioError> {
    build_layers(user_text.as_slice(), overrides)
}

/// A later layer's dispersion of a key replaces the earlier one whole (a deep merge would
/// combine two distributions into one that is neither).
fn replace_dispersions(root: &mut toml::Table, layer: &toml::Table) {
    if let (Some(toml::Value::Table(r)), Some(toml::Value::Table(l))) =
        (root.get_mut("dispersions"), layer.get("dispersions"))
    {
        for k in l.keys() {
            r.remove(k);
        }
    }
}

/// Build a scenario from user TOML layers `(text, name)`, each merged over the
/// paper's defaults and the layers before it (so a later file's key wins), then
/// the `--set` overrides.
pub fn build_layers(
    layers: &[(&str, &str)],
    overrides: &[String],
) -> Result<Scenario, ScenarioError> {
    let mut root = parse_toml(PAPER_TOML, "built-in paper.toml")?;
    let mut tables = Vec::with_capacity(layers.len());
    for (text, name) in layers {
        let user = parse_toml(text, name)?;
        replace_dispersions(&mut root, &user);
        tables.push((user.clone(), *name));
        merge(&mut root, user);
    }
    let source_name = if layers.is_empty() {
        "paper (built-in scenarios/paper.toml)".to_string()
    } else {
        layers
            .iter()
            .map(|(_, n)| *n)
            .collect::<Vec<_>>()
            .join(" + ")
    };
    parse::check_override_keys(overrides)?;
    for o in overrides {
        apply_override(&mut root, o)?;
    }
    from_table(root, &source_name).map_err(|e| name_the_layer(e, &tables, overrides))
}

/// With several files, a key error names the file that set the key last (unless a `--set`
/// did, which the message shows already).
fn name_the_layer(
    e: ScenarioError,
    tables: &[(toml::Table, &str)],
    overrides: &[String],
) -> ScenarioError {
    let path = |k: &str| dispersions::parse_key(k).ok().map(|(p, _)| p);
    let Some(key) = e.key().and_then(path) else {
        return e;
    };
    let by_set = overrides
        .iter()
        .any(|o| o.split_once('=').and_then(|(k, _)| path(k.trim())).as_ref() == Some(&key));
    let holds = |t: &toml::Table| {
        let mut cur: Option<&toml::Table> = Some(t);
        let mut last = None;
        for p in &key {
            last = cur.and_then(|t| t.get(p));
            cur = last.and_then(|v| v.as_table());
        }
        last.is_some()
    };
    match tables.iter().rev().find(|(t, _)| holds(t)) {
        Some((_, file)) if tables.len() > 1 && !by_set => ScenarioError::InFile {
            file: file.to_string(),
            inner: Box::new(e),
        },
        _ => e,
    }
}

/// Build a scenario from a complete merged table (the paper's keys with
/// the user's over them), `[dispersions]` included.
pub fn from_table(mut root: toml::Table, source_name: &str) -> Result<Scenario, ScenarioError> {
    let effective = toml::to_string(&root).unwrap_or_default();
    let dispersions = dispersions::extract(&mut root)?;
    let file = type_table(root)?;
    let mut scn = Scenario::from_file(&file, source_name, effective)?;
    scn.dispersions = dispersions;
    scn.check_dispersions()?;
    Ok(scn)
}

/// Read a scenario file (or the built-in paper scenario when `path` is `None`)
/// and apply overrides.
pub fn load(path: Option<&Path>, overrides: &[String]) -> Result<Scenario, ScenarioError> {
    load_layers(path.as_slice(), overrides)
}

/// Read scenario files merged in order over the built-in paper scenario (a
/// later file's key wins; none: the paper scenario) and apply overrides.
pub fn load_layers<P: AsRef<Path>>(
    paths: &[P],
    overrides: &[String],
) -> Result<Scenario, ScenarioError> {
    let mut texts = Vec::with_capacity(paths.len());
    for p in paths {
        let p = p.as_ref();
        texts.push((parse::read_limited(p)?, p.display().to_string()));
    }
    let layers: Vec<(&str, &str)> = texts
        .iter()
        .map(|(t, n)| (t.as_str(), n.as_str()))
        .collect();
    build_layers(&layers, overrides)
}
