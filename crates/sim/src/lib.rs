//! # nadir-sim — the scenario runner
//!
//! The only code that holds the truth world and the flight software together.
//!
//! * [`scenario`] — scenario files (TOML, datasheet units) → validated SI [`scenario::Scenario`].
//! * [`metrics`] — streaming RMS / max / p99.73 accumulators and NEES/NIS statistics (docs/model.md#metrics).
//! * [`output`] — time-series columns, events, `summary.json`, CSV writers.
//! * [`outdir`] — output folders that never lose a user's file: manifest, lock, staged files.
//! * [`figures`] — the paper's Figures 5–11 from our data (PNG + SVG, embedded font).
//! * [`parquet`] — a minimal Parquet writer for the time series (`--format parquet`).
//! * [`report`] — a self-contained `report.html`.
//! * [`cost`] — what a run will cost (events, time, memory, disk) and the guard that stops an outsized one.
//! * [`campaign`] — the Monte Carlo's durable per-run records (`mc_records.jsonl`), for `--resume`.
//! * [`mc`] — `nadir mc`: a Monte Carlo over seeds, statistics across runs, the Monte Carlo NEES/NIS χ² test.
//!
//! **Architecture invariant:** the flight software is handed bus messages only
//! (`nadir_interfaces`); truth is read here for metrics and logs only.

pub mod app;
pub mod campaign;
pub mod cost;
pub mod figures;
#[doc(hidden)]
pub mod fuzzing;
pub mod mc;
pub mod metrics;
pub mod outdir;
pub mod output;
pub mod parquet;
pub mod report;
pub mod runner;
pub mod scenario;
pub mod summary;

/// Degrees per radian (output scaling).
pub const DEG: f64 = nadir_geometry::consts::DEG_PER_RAD;
