//! `nadir run` as a library call: run a validated scenario (and, on a second
//! thread, its twin without orbit-rate compensation), writing every output
//! through an [`OutputDir`] (staged files renamed into place at the end, a
//! manifest of what nadir wrote; see [`crate::outputs::outdir`]). The time series
//! and the events stream to their staged files while the run goes
//! (`open_streams`, written in the loop's thread, timed apart from the
//! loop); the figures are drawn from a decimated copy
//! ([`figures::Decimated`]), so the memory does not grow with the run's
//! duration.

use crate::metrics::summary::{summarize, Summary};
use crate::outputs::figures::{self, FigureContext};
use crate::outputs::outdir::{OpenOptions, OutputDir, OutputError};
use crate::outputs::parquet::ParquetStreamWriter;
use crate::outputs::{create_stream_named, CsvRowWriter, EventCsvWriter, RecordSink, Tee};
use crate::run::{self as runner, MetricSet, RunError, RunResult};
use crate::scenario::Scenario;
use std::path::PathBuf;
use std::time::Instant;

/// Time-series file format.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// CSV (built in).
    Csv,
    /// Apache Parquet (uncompressed, PLAIN; [`crate::outputs::parquet`]).
    Parquet,
}

/// Options of [`run_and_write`].
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Output directory.
    pub out_dir: PathBuf,
    /// Time-series format.
    pub format: Format,
    /// Also run the scenario without orbit-rate compensation (claims table).
    pub compare_no_compensation: bool,
    /// Draw the figures and the report.
    pub figures: bool,
    /// Write even though the output folder holds files nadir did not
    /// write (they are never deleted or overwritten).
    pub force: bool,
}

/// Errors of [`run_and_write`].
#[derive(Debug, thiserror::Error)]
pub enum AppError {
    /// The output folder cannot be written into (bad input: nothing was run).
    #[error(transparent)]
    Folder(OutputError),
    /// Output directory or format problem while writing.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// Model construction.
    #[error(transparent)]
    Run(#[from] RunError),
}

impl AppError {
    /// Whether the run was stopped by its progress callback (an interrupt).
    pub fn is_cancelled(&self) -> bool {
        matches!(self, AppError::Run(RunError::Cancelled))
    }
}

/// What was written.
#[derive(Debug)]
pub struct RunReport {
    /// The summary.
    pub summary: Summary,
    /// Final output directory.
    pub out_dir: PathBuf,
    /// What the output folder's checks cleaned up or noticed (stale lock,
    /// temporary files of an interrupted run, changed files left in place).
    pub notes: Vec<String>,
    /// Wall time writing outputs: the time series and events streamed
    /// during the loop (`RunResult::sink_time_s`), plus the time from the
    /// end of the main run's loop to the last output written (JSON,
    /// figures, report; overlaps the end of the comparison run, which
    /// `summary.json` waits for), s.
    pub write_time_s: f64,
}

/// Check the options before anything is run or created.
pub fn check_options(opts: &RunOptions) -> Result<(), OutputError> {
    if opts.out_dir.as_os_str().is_empty() {
        return Err(OutputError::EmptyPath);
    }
    Ok(())
}

/// The files a run writes at the top of its folder (figures go under
/// `figures/`).
fn top_level_files(opts: &RunOptions) -> Vec<&'static str> {
    let mut v = vec![
        match opts.format {
            Format::Csv => "timeseries.csv",
            Format::Parquet => "timeseries.parquet",
        },
        "events.csv",
        "summary.json",
    ];
    if opts.figures {
        v.push("report.html");
    }
    v
}

/// Open the run's output folder (lock, manifest and content checks).
pub fn open_output(opts: &RunOptions) -> Result<OutputDir, OutputError> {
    check_options(opts)?;
    OutputDir::open(
        &opts.out_dir,
        OpenOptions {
            force: opts.force,
            command: "run",
            will_write: &top_level_files(opts),
        },
    )
}

/// Run the scenario and write all outputs. `progress` is called with the
/// simulation time reached (ns); `stop` is polled during both runs and
/// before the outputs are put in place (`true`: [`RunError::Cancelled`],
/// nothing of this run is left in the folder).
///
/// Order (2 cores in mind): the comparison run (no time series) starts on a
/// second thread; the main run streams its rows and events to their files
/// (`open_streams`) and to the figures' decimated copy; as soon as it is
/// done, the files are finished and the figures start — the PNGs on a
/// third thread, the SVGs on this one — overlapping the rest of the
/// comparison run; `summary.json` and `report.html` follow when both runs
/// are in. One PNG bitmap (~5 MB) is alive at a time, as before.
pub fn run_and_write(
    scn: &Scenario,
    opts: &RunOptions,
    progress: &mut (dyn FnMut(i64) + Send),
    stop: &(dyn Fn() -> bool + Sync),
) -> Result<RunReport, AppError> {
    let flow = |stop: &(dyn Fn() -> bool + Sync)| {
        if stop() {
            runner::Flow::Break(())
        } else {
            runner::Flow::Continue(())
        }
    };
    let out = open_output(opts).map_err(AppError::Folder)?;
    let dir = &out;

    let (summary, t_write, streamed_s) = std::thread::scope(|s| -> Result<_, AppError> {
        let twin = opts.compare_no_compensation.then(|| {
            let scn_b = scn.without_orbit_rate_compensation();
            s.spawn(move || {
                runner::run_metrics(&scn_b, MetricSet::PointingOnly, &mut |_| flow(stop))
            })
        });
        let join_twin = |h: std::thread::ScopedJoinHandle<'_, Result<RunResult, RunError>>| {
            h.join()
                .unwrap_or(Err(RunError::Panicked("the comparison run")))
        };
        let mut main_progress = |t| {
            progress(t);
            flow(stop)
        };
        // On an error the comparison run is joined by the scope; its result is moot.
        let mut files = open_streams(dir, opts.format, scn.wheels.count)?;
        let mut fig_rows = opts
            .figures
            .then(|| figures::Decimated::new(runner::expected_rows(scn), scn.wheels.count));
        let a = runner::run_to(scn, &mut Tee(&mut files, &mut fig_rows), &mut main_progress)?;
        let t_write = Instant::now();
        files.finish().map_err(RunError::Write)?;
        drop(files);
        for rel in stream_files(opts.format) {
            dir.finish_staged(rel);
        }

        let figs = match fig_rows {
            Some(rows) => {
                let ctx = FigureContext {
                    steady_state_start_s: scn.steady_state_start_ns as f64 / 1e9,
                    filter_in_loop_after_s: scn.control.filter_in_loop_after_s,
                    omega0_rad_s: scn.orbit.omega0_rad_s(),
                };
                figures::paper_figures(rows.timeseries(), &ctx)
            }
            None => Vec::new(),
        };
        let figs = std::sync::Arc::new(figs);
        let figs_png_thread = std::sync::Arc::clone(&figs);
        // PNGs (and their bytes, for the report) on their own thread.
        let png = s.spawn(move || -> Result<Vec<(String, Vec<u8>)>, AppError> {
            let figs = figs_png_thread;
            let mut out = Vec::with_capacity(figs.len());
            for f in figs.iter() {
                let rel = format!("figures/{}.png", f.stem);
                let p = dir.write_path(&rel, |p| figures::render_png(f, p))?;
                let bytes = std::fs::read(&p).map_err(|e| OutputError::Io {
                    path: p.display().to_string(),
                    message: e.to_string(),
                })?;
                out.push((f.title.clone(), bytes));
            }
            Ok(out)
        });
        let here = (|| -> Result<(), AppError> {
            for f in figs.iter() {
                let rel = format!("figures/{}.svg", f.stem);
                dir.write_path(&rel, |p| figures::render_svg(f, p))?;
            }
            Ok(())
        })();
        let b = twin.map(join_twin);
        let figs_png = png
            .join()
            .unwrap_or(Err(AppError::Run(RunError::Panicked("the figure thread"))));
        here?;
        let figs_png = figs_png?;
        let b = b.transpose()?;

        let summary = summarize(scn, &a, b.as_ref());
        let json = serde_json::to_string_pretty(&summary)
            .unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"));
        dir.write("summary.json", json.as_bytes())?;
        if opts.figures {
            dir.write(
                "report.html",
                crate::outputs::report::render(&summary, &figs_png).as_bytes(),
            )?;
        }
        Ok((summary, t_write, a.sink_time_s))
    })?;
    if stop() {
        return Err(RunError::Cancelled.into()); // dropping `out` removes the staged files
    }
    let (out_dir, mut notes) = out.commit()?;
    if !scn.dispersions.is_empty() {
        notes.push(format!(
            "this run flies the nominal values; the scenario's {} dispersions are drawn by \
             `nadir mc` (docs/model.md#dispersions)",
            scn.dispersions.items.len()
        ));
    }
    Ok(RunReport {
        summary,
        out_dir,
        notes,
        write_time_s: t_write.elapsed().as_secs_f64() + streamed_s,
    })
}

/// `nadir run` without files (the Python package's `nadir.run()`): the
/// run with its time series and events kept in memory
/// ([`RunResult::timeseries`], [`RunResult::events`]) and, with `compare`,
/// its twin without orbit-rate compensation on a second thread, summarised
/// as `summary.json` is. `stop` is polled during both runs.
pub fn run_in_memory(
    scn: &Scenario,
    compare: bool,
    stop: &(dyn Fn() -> bool + Sync),
) -> Result<(Summary, RunResult), RunError> {
    let flow = || {
        if stop() {
            runner::Flow::Break(())
        } else {
            runner::Flow::Continue(())
        }
    };
    std::thread::scope(|s| {
        let twin = compare.then(|| {
            let scn_b = scn.without_orbit_rate_compensation();
            s.spawn(move || runner::run_metrics(&scn_b, MetricSet::PointingOnly, &mut |_| flow()))
        });
        let a = runner::run(scn, true, &mut |_| flow());
        let b = twin
            .map(|h| {
                h.join()
                    .unwrap_or(Err(RunError::Panicked("the comparison run")))
            })
            .transpose();
        let (a, b) = (a?, b?);
        Ok((summarize(scn, &a, b.as_ref()), a))
    })
}

/// The files a run streams during its loop.
fn stream_files(format: Format) -> [&'static str; 2] {
    match format {
        Format::Csv => ["timeseries.csv", "events.csv"],
        Format::Parquet => ["timeseries.parquet", "events.csv"],
    }
}

/// Stage `timeseries.csv` (or `.parquet`) and `events.csv` in `dir`: the
/// sink a run's rows and events stream into.
fn open_streams(
    dir: &OutputDir,
    format: Format,
    n_wheels: usize,
) -> Result<Box<dyn RecordSink>, AppError> {
    let io = |e: std::io::Error| AppError::Run(RunError::Write(e));
    let stream = |rel: &str| -> Result<_, AppError> {
        let tmp = dir.stage(rel)?;
        Ok(create_stream_named(&tmp, &dir.root().join(rel))?)
    };
    let events = EventCsvWriter::new(stream("events.csv")?).map_err(io)?;
    let series: Box<dyn RecordSink> = match format {
        Format::Csv => {
            Box::new(CsvRowWriter::new(stream("timeseries.csv")?, n_wheels).map_err(io)?)
        }
        Format::Parquet => {
            Box::new(ParquetStreamWriter::new(stream("timeseries.parquet")?, n_wheels).map_err(io)?)
        }
    };
    Ok(Box::new(Tee(series, events)))
}
