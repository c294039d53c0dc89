//! `nadir` — run the paper's scenario (or another) and show scenarios.
//!
//! * `nadir run [SCENARIO.toml] [--out DIR] [--set KEY=VALUE]... [--format csv|parquet]`
//! * `nadir scenario show [SCENARIO.toml] [--set KEY=VALUE]...`
//!
//! Bad input gives one error naming the key path and a non-zero exit
//! status (2), and leaves no output directory behind.

use anyhow::Result;
use clap::{Parser, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use nadir_sim::app::{self, Format, RunOptions};
use nadir_sim::scenario;
use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "nadir",
    version,
    about = "Gyro-based attitude reference with horizon-sensor updates: simulator and flight software"
)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Clone, Copy, ValueEnum)]
enum FormatArg {
    Csv,
    Parquet,
}

#[derive(Subcommand)]
enum Cmd {
    /// Run a scenario (default: the paper's, scenarios/paper.toml) and write summary.json,
    /// timeseries.csv, events.csv, figures/ and report.html.
    Run {
        /// Scenario file (TOML, merged over the paper's defaults).
        scenario: Option<PathBuf>,
        /// Output directory (replaced if it holds a previous nadir run).
        #[arg(long, default_value = "nadir-out")]
        out: PathBuf,
        /// Override a scenario key by its dotted path, e.g. --set control.orbit_rate_compensation=false.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Time-series format.
        #[arg(long, value_enum, default_value = "csv")]
        format: FormatArg,
        /// Skip the second run without orbit-rate compensation (its claim is then not evaluated).
        #[arg(long)]
        no_compare: bool,
        /// Skip the figures and the report.
        #[arg(long)]
        no_figures: bool,
    },
    /// Scenario files.
    Scenario {
        #[command(subcommand)]
        cmd: ScenarioCmd,
    },
}

#[derive(Subcommand)]
enum ScenarioCmd {
    /// Print the built-in paper scenario, or the effective scenario of a file with overrides.
    Show {
        /// Scenario file (merged over the paper's defaults).
        scenario: Option<PathBuf>,
        /// Override a key by its dotted path.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match real_main(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(1)
        }
    }
}

fn real_main(cli: Cli) -> Result<ExitCode> {
    match cli.cmd {
        Cmd::Scenario {
            cmd: ScenarioCmd::Show { scenario, set },
        } => {
            if scenario.is_none() && set.is_empty() {
                let _ = write!(std::io::stdout().lock(), "{}", scenario::PAPER_TOML);
                return Ok(ExitCode::SUCCESS);
            }
            match scenario::load(scenario.as_deref(), &set) {
                Ok(s) => {
                    let _ = write!(std::io::stdout().lock(), "{}", s.effective_toml);
                    Ok(ExitCode::SUCCESS)
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    Ok(ExitCode::from(2))
                }
            }
        }
        Cmd::Run {
            scenario: path,
            out,
            set,
            format,
            no_compare,
            no_figures,
        } => {
            let opts = RunOptions {
                out_dir: out,
                format: match format {
                    FormatArg::Csv => Format::Csv,
                    FormatArg::Parquet => Format::Parquet,
                },
                compare_no_compensation: !no_compare,
                figures: !no_figures,
            };
            // Validate everything before anything is run or created.
            let scn = match scenario::load(path.as_deref(), &set) {
                Ok(s) => s,
                Err(e) => {
                    eprintln!("error: {e}");
                    return Ok(ExitCode::from(2));
                }
            };
            if let Err(e) = app::check_options(&opts) {
                eprintln!("error: {e}");
                return Ok(ExitCode::from(2));
            }
            let tty = std::io::stdout().is_terminal();
            let pb = ProgressBar::with_draw_target(
                Some(scn.duration_ns as u64 / 1_000_000_000),
                if tty {
                    ProgressDrawTarget::stdout()
                } else {
                    ProgressDrawTarget::hidden()
                },
            );
            pb.set_style(
                ProgressStyle::with_template(
                    "{spinner} simulating [{bar:40}] {pos}/{len} s ({eta})",
                )
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
            );
            let pb2 = pb.clone();
            let mut progress = move |t_ns: i64| pb2.set_position((t_ns / 1_000_000_000) as u64);
            let report = app::run_and_write(&scn, &opts, &mut progress)?;
            pb.finish_and_clear();
            let s = &report.summary;
            let n_pass = s.claims.iter().filter(|c| c.pass).count();
            let n_eval = s.claims.iter().filter(|c| c.evaluated).count();
            // Write errors (e.g. a closed pipe) are ignored: the outputs are already on disk.
            let mut so = std::io::stdout().lock();
            let _ = writeln!(
                so,
                "nadir: {:.0} s simulated in {:.3} s (loop); outputs in {} ({:.3} s to write)",
                s.duration_s,
                s.wall_time_s,
                report.out_dir.display(),
                report.write_time_s
            );
            let _ = writeln!(
                so,
                "claims: {n_pass} of {n_eval} evaluated pass ({} skipped)",
                s.claims.len() - n_eval
            );
            for c in &s.claims {
                let _ = writeln!(
                    so,
                    "  [{}] {}: {} {} (paper {})",
                    c.verdict(),
                    c.claim,
                    fmt_num(c.nadir_value),
                    c.unit,
                    c.paper_value
                );
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}

fn fmt_num(v: f64) -> String {
    let a = v.abs();
    if !v.is_finite() {
        "n/a".into()
    } else if a != 0.0 && !(1e-3..1e4).contains(&a) {
        format!("{v:.3e}")
    } else {
        format!("{v:.4}")
    }
}
