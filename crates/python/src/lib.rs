//! `nadir._nadir`: the Python package's native module (pyo3, abi3).
//!
//! Wiring only: every function here calls the same library functions as the
//! `nadir` CLI (`nadir_sim::app`, `mc`, `mc::shard`, `budget`), so a result
//! from Python is the CLI's result. The Python side (`python/nadir/`) turns
//! the returned JSON into dicts and the returned buffers into pandas
//! DataFrames.
//!
//! * Scenarios come as layers merged in order over the paper's defaults, as
//!   the CLI's several files: `("path", file)` is read as the CLI reads a
//!   file, `("json", text)` is a dict from Python (a table of the same keys).
//! * Errors raise `nadir.InputError` (a `ValueError`: what the CLI exits 2
//!   for), `nadir.RunFailed` (a `RuntimeError`: exit 1) or
//!   `nadir.Cancelled` (a `KeyboardInterrupt`: the run saw Ctrl-C), each
//!   with the CLI's message.
//! * The GIL is released while anything runs (`Python::detach`): the work
//!   goes on a worker thread while the calling thread runs Python's signal
//!   handlers every 50 ms, so Ctrl-C stops a run as SIGINT stops the CLI's
//!   (a Monte Carlo keeps its finished runs' records) and raises
//!   `KeyboardInterrupt`.

use nadir_sim::app::{self, Format, RunOptions};
use nadir_sim::budget::{self as nbudget, BudgetError, BudgetOptions, BudgetWriteError};
use nadir_sim::mc::shard::{self, MergeOptions};
use nadir_sim::mc::{self as nmc, McError, McOptions, Shard};
use nadir_sim::outputs::{Row, COLUMNS, N_COLS};
use nadir_sim::run::cost::{self, Guard, Shape};
use nadir_sim::run::{ground, RunError};
use nadir_sim::scenario::{self, Scenario};
use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyKeyboardInterrupt, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyByteArray;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

create_exception!(nadir, NadirError, PyException, "Every error nadir raises.");

/// What went wrong, as the CLI would exit.
enum Failure {
    /// Bad input: the CLI's exit status 2.
    Input(String),
    /// A run or a write failed: exit status 1.
    Failed(String),
    /// Interrupted (Ctrl-C).
    Cancelled(String),
    /// An exception raised while polling for signals.
    Python(PyErr),
}

impl Failure {
    fn input(e: impl std::fmt::Display) -> Failure {
        Failure::Input(e.to_string())
    }
    fn failed(e: impl std::fmt::Display) -> Failure {
        Failure::Failed(e.to_string())
    }
}

/// The exception classes are made by `python/nadir/__init__.py`
/// (`InputError(NadirError, ValueError)`, …); this module raises them by name.
fn to_py(py: Python<'_>, f: Failure) -> PyErr {
    let (class, msg) = match f {
        Failure::Python(e) => return e,
        Failure::Input(m) => ("InputError", m),
        Failure::Failed(m) => ("RunFailed", m),
        Failure::Cancelled(m) => ("Cancelled", m),
    };
    let made = py
        .import("nadir")
        .and_then(|m| m.getattr(class))
        .and_then(|c| c.call1((msg.clone(),)));
    match made {
        Ok(e) => PyErr::from_value(e),
        Err(_) if class == "Cancelled" => PyKeyboardInterrupt::new_err(msg),
        Err(_) if class == "InputError" => PyValueError::new_err(msg),
        Err(_) => PyRuntimeError::new_err(msg),
    }
}

/// Run `f` on a worker thread with the GIL released, while this thread
/// runs Python's signal handlers every 50 ms (only the main thread can):
/// when one raises (Ctrl-C: `KeyboardInterrupt`), `f`'s `stop` turns true,
/// the run stops as the CLI's does on SIGINT, and that exception is raised.
fn interruptible<T: Send>(
    py: Python<'_>,
    f: impl FnOnce(&(dyn Fn() -> bool + Sync)) -> Result<T, Failure> + Send,
) -> Result<T, Failure> {
    let stop = AtomicBool::new(false);
    let (result, raised) = py.detach(|| {
        std::thread::scope(|s| {
            let h = s.spawn(|| f(&|| stop.load(Ordering::Relaxed)));
            let mut raised = None;
            while !h.is_finished() {
                std::thread::sleep(Duration::from_millis(50));
                if raised.is_none() {
                    if let Err(e) = Python::attach(|py| py.check_signals()) {
                        stop.store(true, Ordering::Relaxed);
                        raised = Some(e);
                    }
                }
            }
            let r = h
                .join()
                .unwrap_or_else(|_| Err(Failure::Failed("the run panicked".into())));
            (r, raised)
        })
    });
    match raised {
        Some(e) => Err(Failure::Python(e)),
        None => result,
    }
}

/// The scenario of `layers` (merged in order over the paper's defaults)
/// and `overrides` (`KEY=VALUE`), with the ground stage's uplink, as the
/// CLI builds it.
fn load(layers: &[(String, String)], overrides: &[String]) -> Result<Scenario, Failure> {
    let mut texts: Vec<(String, String)> = Vec::with_capacity(layers.len());
    for (kind, value) in layers {
        match kind.as_str() {
            "path" => {
                let text = scenario::read_limited(Path::new(value)).map_err(Failure::input)?;
                texts.push((text, value.clone()));
            }
            "json" => texts.push((json_to_toml(value)?, "scenario dict".into())),
            other => {
                return Err(Failure::Input(format!(
                    "unknown scenario layer kind `{other}`"
                )))
            }
        }
    }
    let refs: Vec<(&str, &str)> = texts
        .iter()
        .map(|(t, n)| (t.as_str(), n.as_str()))
        .collect();
    scenario::build_layers(&refs, overrides)
        .and_then(|s| ground::prepare(&s))
        .map_err(Failure::input)
}

/// A scenario dict (as JSON) as TOML text.
fn json_to_toml(json: &str) -> Result<String, Failure> {
    let table: toml::Table = serde_json::from_str(json).map_err(|e| {
        Failure::Input(format!(
            "the scenario dict is not a table of TOML values (no None, keys are strings): {e}"
        ))
    })?;
    toml::to_string(&table).map_err(Failure::input)
}

/// The cost guard of the CLI (10 min, 4 GB of memory, 10 GB on disk);
/// `yes` is the CLI's `--yes`.
fn guard(scn: &Scenario, shape: Shape, yes: bool) -> Result<(), Failure> {
    let est = cost::estimate(scn, shape);
    match Guard::default().check(&est) {
        Err(e) if !yes => Err(Failure::Input(format!("{e} (pass yes=True to run it)"))),
        _ => Ok(()),
    }
}

fn cores() -> u64 {
    std::thread::available_parallelism().map_or(1, |n| n.get() as u64)
}

/// The built-in paper scenario, as TOML text.
#[pyfunction]
fn paper_toml() -> &'static str {
    scenario::PAPER_TOML
}

/// The effective scenario of `layers` and `overrides`, checked, as JSON.
#[pyfunction]
fn effective_scenario_json(
    py: Python<'_>,
    layers: Vec<(String, String)>,
    overrides: Vec<String>,
) -> PyResult<String> {
    let scn = load(&layers, &overrides).map_err(|f| to_py(py, f))?;
    let table = scenario::parse_toml(&scn.effective_toml, "effective scenario")
        .map_err(|e| to_py(py, Failure::failed(e)))?;
    serde_json::to_string(&table).map_err(|e| to_py(py, Failure::failed(e)))
}

/// What [`run`] hands to Python: the summary (JSON), the time series as one
/// native-endian f64 buffer (rows × all columns), the names of every column and
/// which are written, and the events as columns.
type RunOut<'py> = (
    String,
    Bound<'py, PyByteArray>,
    usize,
    Vec<&'static str>,
    Vec<bool>,
    (Vec<f64>, Vec<&'static str>, Vec<f64>),
    f64,
);

/// One run in memory (the CLI's `nadir run` without files): returns
/// `(summary_json, rows_buffer, n_rows, column_names, column_written,
/// (event_t_s, event_kind, event_value), loop_wall_time_s)`.
#[pyfunction]
#[pyo3(signature = (layers, overrides, compare = true, yes = false))]
fn run<'py>(
    py: Python<'py>,
    layers: Vec<(String, String)>,
    overrides: Vec<String>,
    compare: bool,
    yes: bool,
) -> PyResult<RunOut<'py>> {
    let result = interruptible(py, |stop| {
        let scn = load(&layers, &overrides)?;
        let shape = Shape {
            runs: 1,
            jobs: 1,
            cores: cores(),
            twin: compare,
            timeseries: true,
            parquet: false,
            figures: false,
        };
        guard(&scn, shape, yes)?;
        match app::run_in_memory(&scn, compare, stop) {
            Ok(r) => Ok(r),
            Err(RunError::Cancelled) => Err(Failure::Cancelled("the run was interrupted".into())),
            Err(e) => Err(Failure::failed(e)),
        }
    });
    let (summary, r) = result.map_err(|f| to_py(py, f))?;
    let json = serde_json::to_string(&summary).map_err(|e| to_py(py, Failure::failed(e)))?;
    let rows = &r.timeseries.rows;
    let buf = rows_buffer(py, rows)?;
    let names = COLUMNS.iter().map(|c| c.name).collect();
    let written = (0..N_COLS).map(|i| r.timeseries.written(i)).collect();
    let events = (
        r.events.iter().map(|e| e.t_ns as f64 / 1e9).collect(),
        r.events.iter().map(|e| e.kind.name()).collect(),
        r.events.iter().map(|e| e.value).collect(),
    );
    Ok((json, buf, rows.len(), names, written, events, r.wall_time_s))
}

/// The rows as one native-endian f64 buffer (a bytearray: writable, so the
/// DataFrame over it is an ordinary one), filled in one pass.
fn rows_buffer<'py>(py: Python<'py>, rows: &[Row]) -> PyResult<Bound<'py, PyByteArray>> {
    const W: usize = std::mem::size_of::<f64>();
    PyByteArray::new_with(py, rows.len() * N_COLS * W, |buf| {
        for (dst, v) in buf.chunks_exact_mut(W).zip(rows.iter().flatten()) {
            dst.copy_from_slice(&v.to_ne_bytes());
        }
        Ok(())
    })
}

/// `nadir run --out DIR`: every output the CLI writes; returns
/// `(summary_json, out_dir, notes)`.
#[pyfunction]
#[pyo3(signature = (layers, overrides, out, compare = true, figures = true, parquet = false, force = false, yes = false))]
#[allow(clippy::too_many_arguments)]
fn run_to_folder(
    py: Python<'_>,
    layers: Vec<(String, String)>,
    overrides: Vec<String>,
    out: PathBuf,
    compare: bool,
    figures: bool,
    parquet: bool,
    force: bool,
    yes: bool,
) -> PyResult<(String, String, Vec<String>)> {
    let result = interruptible(py, |stop| {
        let scn = load(&layers, &overrides)?;
        let opts = RunOptions {
            out_dir: out,
            format: if parquet {
                Format::Parquet
            } else {
                Format::Csv
            },
            compare_no_compensation: compare,
            figures,
            force,
        };
        app::check_options(&opts).map_err(Failure::input)?;
        let shape = Shape {
            runs: 1,
            jobs: 1,
            cores: cores(),
            twin: compare,
            timeseries: true,
            parquet,
            figures,
        };
        guard(&scn, shape, yes)?;
        match app::run_and_write(&scn, &opts, &mut |_| {}, stop) {
            Ok(r) => Ok(r),
            Err(e) if e.is_cancelled() => Err(Failure::Cancelled(
                "nothing of this run was written; the output folder is as it was".into(),
            )),
            Err(e @ app::AppError::Folder(_)) => Err(Failure::input(e)),
            Err(e) => Err(Failure::failed(e)),
        }
    });
    let r = result.map_err(|f| to_py(py, f))?;
    let json = serde_json::to_string(&r.summary).map_err(|e| to_py(py, Failure::failed(e)))?;
    Ok((json, r.out_dir.display().to_string(), r.notes))
}

/// How the CLI exits for a Monte Carlo error.
fn mc_failure(e: McError) -> Failure {
    match e {
        McError::Cancelled => {
            Failure::Cancelled("the finished runs are recorded; continue with resume=True".into())
        }
        e @ (McError::Run { .. } | McError::Output(_) | McError::Records(_)) => Failure::failed(e),
        e => Failure::input(e),
    }
}

/// `--runs`, `--jobs` (default: the cores), `--seed-base` (default: the scenario's seed).
fn counts(
    scn: &Scenario,
    runs: u64,
    jobs: Option<u64>,
    seed_base: Option<u64>,
) -> Result<(usize, usize, u64), Failure> {
    let text = |v: u64| v.to_string();
    let runs = nmc::parse_count("runs", &text(runs), 1, nmc::MAX_RUNS).map_err(Failure::input)?;
    let jobs = match jobs {
        Some(j) => nmc::parse_count("jobs", &text(j), 1, nmc::MAX_JOBS).map_err(Failure::input)?,
        None => cores().min(nmc::MAX_JOBS),
    };
    let seed_base = match seed_base {
        Some(s) => {
            nmc::parse_count("seed_base", &text(s), 0, nmc::MAX_SEED).map_err(Failure::input)?
        }
        None => scn.seed,
    };
    Ok((runs as usize, jobs as usize, seed_base))
}

/// `nadir mc`: with `out`, the CLI's campaign (records, `mc_summary.json`,
/// `mc_runs.csv`; `resume`; `shard = (K, N)` writes only the shard's
/// records); without, in memory. Returns the summary as JSON (a shard: its
/// report).
#[pyfunction]
#[pyo3(signature = (layers, overrides, runs = 20, jobs = None, seed_base = None, compare = false, out = None, resume = false, shard = None, force = false, yes = false))]
#[allow(clippy::too_many_arguments)]
fn mc(
    py: Python<'_>,
    layers: Vec<(String, String)>,
    overrides: Vec<String>,
    runs: u64,
    jobs: Option<u64>,
    seed_base: Option<u64>,
    compare: bool,
    out: Option<PathBuf>,
    resume: bool,
    shard: Option<(usize, usize)>,
    force: bool,
    yes: bool,
) -> PyResult<String> {
    let result = interruptible(py, |stop| {
        let scn = load(&layers, &overrides)?;
        let (runs, jobs, seed_base) = counts(&scn, runs, jobs, seed_base)?;
        let in_memory = out.is_none();
        let opts = McOptions {
            jobs,
            compare_no_compensation: compare,
            force,
            resume,
            shard: shard.map(|(index, count)| Shard { index, count }),
            ..McOptions::new(
                runs,
                seed_base,
                out.unwrap_or_else(|| PathBuf::from("in-memory")),
            )
        };
        if in_memory && (resume || opts.shard.is_some()) {
            return Err(Failure::Input(
                "resume and shard need an output folder (out=...)".into(),
            ));
        }
        nmc::check_options(&opts).map_err(Failure::input)?;
        let n = opts.shard.map_or(runs, |s| s.range(runs).len());
        guard(
            &scn,
            Shape::campaign(n as u64, jobs as u64, cores(), compare),
            yes,
        )?;
        if opts.shard.is_some() {
            let r = shard::run_shard_and_write(&scn, &opts, &|_| {}, stop).map_err(mc_failure)?;
            let report = serde_json::json!({
                "shard": [r.shard.index, r.shard.count],
                "runs": [r.runs.start, r.runs.end],
                "resumed_runs": r.resumed_runs,
                "out_dir": r.out_dir.display().to_string(),
                "wall_time_s": r.wall_time_s,
                "notes": r.notes,
            });
            return Ok(report.to_string());
        }
        if in_memory {
            let io = nmc::CampaignIo {
                done: Default::default(),
                record: &|_| Ok(()),
                progress: &|_| {},
                stop,
            };
            let s = nmc::run_campaign(&scn, &opts, io).map_err(mc_failure)?;
            return serde_json::to_string(&s).map_err(Failure::failed);
        }
        let r = nmc::run_and_write(&scn, &opts, &|_| {}, stop).map_err(mc_failure)?;
        serde_json::to_string(&r.summary).map_err(Failure::failed)
    });
    result.map_err(|f| to_py(py, f))
}

/// `nadir merge DIR... --out DIR`: returns the merged summary as JSON and the notes.
#[pyfunction]
#[pyo3(signature = (dirs, out, force = false))]
fn merge(
    py: Python<'_>,
    dirs: Vec<PathBuf>,
    out: PathBuf,
    force: bool,
) -> PyResult<(String, Vec<String>)> {
    let result = interruptible(py, |_| {
        let opts = MergeOptions {
            dirs,
            out_dir: out,
            force,
        };
        let r = shard::merge_and_write(&opts).map_err(mc_failure)?;
        let json = serde_json::to_string(&r.summary).map_err(Failure::failed)?;
        Ok((json, r.notes))
    });
    result.map_err(|f| to_py(py, f))
}

/// `nadir budget`: with `out`, every output the CLI writes; without, in
/// memory. Returns `budget.json` as JSON.
#[pyfunction]
#[pyo3(signature = (layers, overrides, runs = 20, headline_runs = None, jobs = None, seed_base = None, out = None, force = false, yes = false))]
#[allow(clippy::too_many_arguments)]
fn budget(
    py: Python<'_>,
    layers: Vec<(String, String)>,
    overrides: Vec<String>,
    runs: u64,
    headline_runs: Option<u64>,
    jobs: Option<u64>,
    seed_base: Option<u64>,
    out: Option<PathBuf>,
    force: bool,
    yes: bool,
) -> PyResult<String> {
    let result = interruptible(py, |stop| {
        let scn = load(&layers, &overrides)?;
        let (runs, jobs, seed_base) = counts(&scn, runs, jobs, seed_base)?;
        let headline_runs = match headline_runs {
            Some(h) => nmc::parse_count("headline_runs", &h.to_string(), 1, nmc::MAX_RUNS)
                .map_err(Failure::input)? as usize,
            None => runs,
        };
        let opts = BudgetOptions {
            runs,
            headline_runs,
            jobs,
            seed_base,
        };
        let planned = nbudget::planned_runs(&scn, &opts).map_err(Failure::input)?;
        guard(
            &scn,
            Shape::campaign(planned as u64, jobs as u64, cores(), false),
            yes,
        )?;
        let failure = |e: BudgetError| match e {
            BudgetError::Cancelled => {
                Failure::Cancelled("nothing of the budget was written".into())
            }
            e @ BudgetError::Variant { .. } => Failure::input(e),
            e => Failure::failed(e),
        };
        let b = match out {
            None => nbudget::run_budget(&scn, &opts, &|_| {}, stop).map_err(failure)?,
            Some(dir) => match nbudget::run_and_write(&scn, &opts, &dir, force, &|_| {}, stop) {
                Ok(r) => r.budget,
                Err(BudgetWriteError::Budget(e)) => return Err(failure(e)),
                Err(e @ BudgetWriteError::Folder(_)) => return Err(Failure::input(e)),
                Err(e) => return Err(Failure::failed(e)),
            },
        };
        serde_json::to_string(&b).map_err(Failure::failed)
    });
    result.map_err(|f| to_py(py, f))
}

/// The native module.
#[pymodule]
fn _nadir(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("NadirError", m.py().get_type::<NadirError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(paper_toml, m)?)?;
    m.add_function(wrap_pyfunction!(effective_scenario_json, m)?)?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(run_to_folder, m)?)?;
    m.add_function(wrap_pyfunction!(mc, m)?)?;
    m.add_function(wrap_pyfunction!(merge, m)?)?;
    m.add_function(wrap_pyfunction!(budget, m)?)?;
    Ok(())
}
