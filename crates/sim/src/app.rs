//! `nadir run` as a library call: run a validated scenario (and, on a second
//! thread, its twin without orbit-rate compensation), then write every
//! output into a temporary sibling of the output directory and rename it
//! into place.

use crate::figures::{self, FigureContext};
use crate::output::{write_events_csv, OutputDir, OutputError};
use crate::runner::{self, RunError, RunResult};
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
    /// Wall time of writing outputs (CSV, JSON, figures, report), s.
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
pub fn run_and_write(
    scn: &Scenario,
    opts: &RunOptions,
    progress: &mut (dyn FnMut(i64) + Send),
) -> Result<RunReport, AppError> {
    check_options(opts)?;
    let dir = OutputDir::create(&opts.out_dir)?;

    let (a, b): (
        Result<RunResult, RunError>,
        Option<Result<RunResult, RunError>>,
    ) = std::thread::scope(|s| {
        let twin = opts.compare_no_compensation.then(|| {
            let mut scn_b = scn.clone();
            scn_b.control.orbit_rate_compensation = false;
            scn_b.fsw.control.orbit_rate_compensation = false;
            s.spawn(move || runner::run(&scn_b, false, &mut |_| {}))
        });
        let a = runner::run(scn, true, progress);
        let b = twin.map(|h| {
            h.join()
                .unwrap_or_else(|_| Err(RunError::Config("comparison run panicked".into())))
        });
        (a, b)
    });
    let a = a?;
    let b = b.transpose()?;

    let t_write = Instant::now();
    let summary = summarize(scn, &a, b.as_ref());
    match opts.format {
        Format::Csv => dir.write_with("timeseries.csv", |w| a.timeseries.write_csv(w))?,
        Format::Parquet => dir.write_with("timeseries.parquet", |w| {
            crate::parquet::write_parquet(&a.timeseries, w)
        })?,
    }
    dir.write_with("events.csv", |w| write_events_csv(&a.events, w))?;
    let json = serde_json::to_string_pretty(&summary)
        .unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"));
    dir.write("summary.json", json.as_bytes())?;

    let mut figs_png = Vec::new();
    if opts.figures {
        let ctx = FigureContext {
            steady_state_start_s: scn.steady_state_start_ns as f64 * 1e-9,
            filter_in_loop_after_s: scn.control.filter_in_loop_after_s,
            omega0_rad_s: scn.orbit.omega0_rad_s(),
        };
        let figs = figures::paper_figures(&a.timeseries, &ctx);
        let fig_dir = dir.path("figures");
        // Sequential: each bitmap plus its PNG encoder takes ~10 MB, and the
        // peak-memory target (32 MB) matters more than ~0.1 s here.
        let results: Vec<Result<(), String>> =
            figs.iter().map(|f| figures::render(f, &fig_dir)).collect();
        for r in results {
            r.map_err(AppError::Figure)?;
        }
        for f in &figs {
            let p = fig_dir.join(format!("{}.png", f.stem));
            let bytes = std::fs::read(&p).map_err(|e| OutputError::Io {
                path: p.display().to_string(),
                message: e.to_string(),
            })?;
            figs_png.push((f.title.clone(), bytes));
        }
        dir.write(
            "report.html",
            crate::report::render(&summary, &figs_png).as_bytes(),
        )?;
    }
    let out_dir = dir.commit()?;
    Ok(RunReport {
        summary,
        out_dir,
        write_time_s: t_write.elapsed().as_secs_f64(),
    })
}

/// Convenience: the directory a run would write to, resolved against the
/// current directory (for messages).
pub fn display_dir(p: &Path) -> String {
    p.display().to_string()
}
