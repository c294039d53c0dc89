//! # nadir-sim — the scenario runner
//!
//! The only code that holds the truth world and the flight software together.
//!
//! * [`scenario`] — scenario files (TOML, datasheet units) → validated SI [`scenario::Scenario`].
//! * [`metrics`] — streaming RMS / max / p99.73 accumulators and NEES/NIS statistics (SPEC §4).
//! * [`output`] — time-series columns, events, `summary.json`, CSV writers, the output directory.
//! * [`figures`] — the paper's Figures 5–11 from our data (PNG + SVG, embedded font).
//! * [`parquet`] — a minimal Parquet writer for the time series (`--format parquet`).
//! * [`report`] — a self-contained `report.html`.
//! * [`mc`] — `nadir mc`: a Monte Carlo over seeds, statistics across runs, the Monte Carlo NEES/NIS χ² test.
//!
//! **Architecture invariant:** the flight software is handed bus messages only
//! (`nadir_interfaces`); truth is read here for metrics and logs only.

pub mod app;
pub mod figures;
#[doc(hidden)]
pub mod fuzzing;
pub mod mc;
pub mod metrics;
pub mod output;
pub mod parquet;
pub mod report;
pub mod runner;
pub mod scenario;
pub mod summary;

/// Degrees per radian (output scaling).
pub const DEG: f64 = nadir_geometry::consts::DEG_PER_RAD;
