//! # nadir-sim — the scenario runner
//!
//! The only code that holds the truth world and the flight software
//! together. Its folders are the stages of a run, in order:
//!
//! 1. [`scenario`] — scenario files (TOML, datasheet units) → a validated SI
//!    [`scenario::Scenario`], section by section.
//! 2. [`run`] — the event scheduler that runs the truth world, the sensors
//!    and the flight software on integer time ([`run::run_to`]), and what a
//!    run will cost before it starts ([`run::cost`]).
//! 3. [`metrics`] — streaming RMS / max / p99.73 accumulators, NEES/NIS, the
//!    per-cycle metrics of a run ([`metrics::cycle`]) and `summary.json`
//!    with the claims table ([`metrics::summary`]); definitions in
//!    `docs/model.md#metrics`.
//! 4. [`outputs`] — the time-series table and its CSV/Parquet writers
//!    streamed from the run, the figures, `report.html`, and the output
//!    folder that never loses a user's file ([`outputs::outdir`]).
//! 5. [`mc`] — `nadir mc`: a Monte Carlo over seeds, statistics across runs,
//!    the Monte Carlo NEES/NIS χ² test, and the durable per-run records
//!    ([`mc::campaign`]) that `--resume` continues from.
//!
//! [`app`] is `nadir run` as a library call: stages 1–4 for one scenario.
//! [`stats`] holds the confidence intervals that [`mc`] and [`budget`]
//! report (Student-t, order statistics, Clopper–Pearson, bootstrap).
//!
//! **Architecture invariant:** the flight software is handed bus messages only
//! (`nadir_interfaces`); truth is read here for metrics and logs only.

pub mod app;
pub mod budget;
#[doc(hidden)]
pub mod fuzzing;
pub mod lincov;
pub mod mc;
pub mod metrics;
pub mod outputs;
pub mod run;
pub mod scenario;
pub mod stats;

/// Degrees per radian (output scaling).
pub const DEG: f64 = nadir_geometry::consts::DEG_PER_RAD;
