//! `nadir run` as a library call: run a validated scenario (and, on a second
//! thread, its twin without orbit-rate compensation), writing every output
//! into a temporary sibling of the output directory, renamed into place at
//! the end. The time series and the events stream to their files while the
//! run goes (`open_streams`, written in the loop's thread, timed apart from
//! the loop); the figures are drawn from a decimated copy
//! ([`figures::Decimated`]), so the memory does not grow with the run's
//! duration.

use crate::figures::{self, FigureContext};
use crate::output::{
    create_stream, CsvRowWriter, EventCsvWriter, OutputDir, OutputError, RecordSink, Tee,
};
use crate::parquet::ParquetStreamWriter;
use crate::runner::{self, MetricSet, RunError, RunResult};
use crate::scenario::Scenario;
use crate::summary::{summarize, Summary};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Time-series file format.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// CSV (built in).
    Csv,
    /// Apache Parquet (uncompressed, PLAIN; [`crate::parquet`]).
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
}

/// Errors of [`run_and_write`].
#[derive(Debug, thiserror::Error)]
pub enum AppError {
    /// Output directory or format problem.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// Model construction.
    #[error(transparent)]
    Run(#[from] RunError),
    /// Figure rendering.
    #[error("figure: {0}")]
    Figure(String),
}

/// What was written.
#[derive(Debug)]
pub struct RunReport {
    /// The summary.
    pub summary: Summary,
    /// Final output directory.
    pub out_dir: PathBuf,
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
        return Err(OutputError::Unsupported(
            "--out must name a directory".into(),
        ));
    }
    Ok(())
}

/// Run the scenario and write all outputs.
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
    progress: &mut (dyn FnMut(i64) -> runner::Flow + Send),
) -> Result<RunReport, AppError> {
    check_options(opts)?;
    let out = OutputDir::create(&opts.out_dir)?;
    let fig_dir = out.path("figures");
    let (dir, fig_dir) = (&out, &fig_dir);

    let (summary, t_write, streamed_s) = std::thread::scope(|s| -> Result<_, AppError> {
        let twin = opts.compare_no_compensation.then(|| {
            let mut scn_b = scn.clone();
            scn_b.control.orbit_rate_compensation = false;
            scn_b.fsw.control.orbit_rate_compensation = false;
            s.spawn(move || {
                runner::run_metrics(&scn_b, MetricSet::PointingOnly, &mut runner::quiet)
            })
        });
        let join_twin = |h: std::thread::ScopedJoinHandle<'_, Result<RunResult, RunError>>| {
            h.join()
                .unwrap_or_else(|_| Err(RunError::Config("comparison run panicked".into())))
        };
        // On an error the comparison run is joined by the scope; its result is moot.
        let mut files = open_streams(dir, opts.format, scn.wheels.count)?;
        let mut fig_rows = opts
            .figures
            .then(|| figures::Decimated::new(runner::expected_rows(scn), scn.wheels.count));
        let a = runner::run_to(scn, &mut Tee(&mut files, &mut fig_rows), progress)?;
        let t_write = Instant::now();
        files.finish().map_err(RunError::Write)?;
        drop(files);

        let figs = match fig_rows {
            Some(rows) => {
                let ctx = FigureContext {
                    steady_state_start_s: scn.steady_state_start_ns as f64 * 1e-9,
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
                figures::render_png(f, fig_dir).map_err(AppError::Figure)?;
                let p = fig_dir.join(format!("{}.png", f.stem));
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
                figures::render_svg(f, fig_dir).map_err(AppError::Figure)?;
            }
            Ok(())
        })();
        let b = twin.map(join_twin);
        let figs_png = png
            .join()
            .unwrap_or_else(|_| Err(AppError::Figure("figure thread panicked".into())));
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
                crate::report::render(&summary, &figs_png).as_bytes(),
            )?;
        }
        Ok((summary, t_write, a.sink_time_s))
    })?;
    let out_dir = out.commit()?;
    Ok(RunReport {
        summary,
        out_dir,
        write_time_s: t_write.elapsed().as_secs_f64() + streamed_s,
    })
}

/// Open `timeseries.csv` (or `.parquet`) and `events.csv` in `dir`: the
/// sink a run's rows and events stream into.
fn open_streams(
    dir: &OutputDir,
    format: Format,
    n_wheels: usize,
) -> Result<Box<dyn RecordSink>, AppError> {
    let io = |e: std::io::Error| AppError::Run(RunError::Write(e));
    let events = EventCsvWriter::new(create_stream(&dir.path("events.csv"))?).map_err(io)?;
    let series: Box<dyn RecordSink> = match format {
        Format::Csv => Box::new(
            CsvRowWriter::new(create_stream(&dir.path("timeseries.csv"))?, n_wheels).map_err(io)?,
        ),
        Format::Parquet => Box::new(
            ParquetStreamWriter::new(create_stream(&dir.path("timeseries.parquet"))?, n_wheels)
                .map_err(io)?,
        ),
    };
    Ok(Box::new(Tee(series, events)))
}

/// Convenience: the directory a run would write to, resolved against the
/// current directory (for messages).
pub fn display_dir(p: &Path) -> String {
    p.display().to_string()
}
