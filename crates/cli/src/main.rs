//! `nadir` — run the paper's scenario (or another) and show scenarios.
//!
//! * `nadir run [SCENARIO.toml] [--out DIR] [--set KEY=VALUE]... [--format csv|parquet]`
//! * `nadir mc [SCENARIO.toml] [--runs N] [--jobs J] [--seed-base S] [--set KEY=VALUE]... [--out DIR] [--compare]`
//! * `nadir scenario show [SCENARIO.toml] [--set KEY=VALUE]...`
//!
//! Bad input gives one error naming the key path and a non-zero exit
//! status (2), and leaves no output directory behind.

use anyhow::Result;
use clap::{Parser, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use nadir_sim::app::{self, Format, RunOptions};
use nadir_sim::mc::{self, McOptions};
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
    /// Monte Carlo over seeds: run i uses seed = seed-base + i (reproduce it alone with
    /// `nadir run --set seed=<seed>`); writes mc_summary.json and mc_runs.csv.
    Mc {
        /// Scenario file (TOML, merged over the paper's defaults).
        scenario: Option<PathBuf>,
        /// Number of runs.
        #[arg(
            long,
            default_value = "20",
            value_name = "N",
            allow_hyphen_values = true
        )]
        runs: String,
        /// Worker threads (default: the available cores); results do not depend on it.
        #[arg(long, value_name = "J", allow_hyphen_values = true)]
        jobs: Option<String>,
        /// Seed of run 0 (default: the scenario's seed).
        #[arg(long, value_name = "S", allow_hyphen_values = true)]
        seed_base: Option<String>,
        /// Override a scenario key by its dotted path (applies to every run).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Output directory (replaced if it holds a previous nadir mc output).
        #[arg(long, default_value = "nadir-mc")]
        out: PathBuf,
        /// Also run every seed without orbit-rate compensation (evaluates that claim; twice the time).
        #[arg(long)]
        compare: bool,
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
        Cmd::Mc {
            scenario: path,
            runs,
            jobs,
            seed_base,
            set,
            out,
            compare,
        } => mc_main(path, &runs, jobs, seed_base, &set, out, compare),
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
            let mut progress = move |t_ns: i64| {
                pb2.set_position((t_ns / 1_000_000_000) as u64);
                nadir_sim::runner::Flow::Continue(())
            };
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

/// `nadir mc`: validate everything (scenario, options, output directory), run, write, print the table.
fn mc_main(
    path: Option<PathBuf>,
    runs: &str,
    jobs: Option<String>,
    seed_base: Option<String>,
    set: &[String],
    out: PathBuf,
    compare: bool,
) -> Result<ExitCode> {
    let bad = |e: &dyn std::fmt::Display| {
        eprintln!("error: {e}");
        Ok(ExitCode::from(2))
    };
    let scn = match scenario::load(path.as_deref(), set) {
        Ok(s) => s,
        Err(e) => return bad(&e),
    };
    let opts = (|| -> Result<McOptions, mc::McError> {
        let runs = mc::parse_count("--runs", runs, 1, mc::MAX_RUNS)? as usize;
        let jobs = match jobs {
            Some(j) => mc::parse_count("--jobs", &j, 1, mc::MAX_JOBS)? as usize,
            None => std::thread::available_parallelism()
                .map_or(1, |n| n.get().min(mc::MAX_JOBS as usize)),
        };
        let seed_base = match seed_base {
            Some(s) => mc::parse_count("--seed-base", &s, 0, mc::MAX_SEED)?,
            None => scn.seed,
        };
        let opts = McOptions {
            runs,
            jobs,
            seed_base,
            compare_no_compensation: compare,
            out_dir: out,
        };
        mc::check_options(&opts)?;
        Ok(opts)
    })();
    let opts = match opts {
        Ok(o) => o,
        Err(e) => return bad(&e),
    };
    let tty = std::io::stdout().is_terminal();
    let pb = ProgressBar::with_draw_target(
        Some(opts.runs as u64),
        if tty {
            ProgressDrawTarget::stdout()
        } else {
            ProgressDrawTarget::hidden()
        },
    );
    pb.set_style(
        ProgressStyle::with_template("{spinner} Monte Carlo [{bar:40}] {pos}/{len} runs ({eta})")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    let pb2 = pb.clone();
    let progress = move |done: usize| pb2.set_position(done as u64);
    let report = mc::run_and_write(&scn, &opts, &progress)?;
    pb.finish_and_clear();
    let s = &report.summary;
    let mut so = std::io::stdout().lock();
    let _ = writeln!(
        so,
        "nadir mc: {} runs of {:.0} s (seeds {} ..= {}) on {} threads in {:.1} s; outputs in {}",
        s.runs,
        s.duration_s,
        s.seeds.first().copied().unwrap_or(0),
        s.seeds.last().copied().unwrap_or(0),
        s.timing.jobs,
        s.timing.wall_time_s,
        report.out_dir.display()
    );
    let labels: Vec<String> = s.claims.iter().map(|c| mc::claim_label(&c.claim)).collect();
    let w = labels.iter().map(|l| l.chars().count()).max().unwrap_or(5);
    let _ = writeln!(
        so,
        "  {:<w$}  {:>7}  {:>10}  {:>10}  {:<24}  paper",
        "claim", "pass", "mean", "p95", "worst run (seed): value"
    );
    for (c, name) in s.claims.iter().zip(&labels) {
        let pass = if c.runs_evaluated == 0 {
            "skipped".to_string()
        } else {
            format!("{}/{}", c.runs_pass, c.runs_evaluated)
        };
        let worst = match (c.worst_run, c.worst_seed) {
            (Some(r), Some(sd)) => format!("{r} ({sd}): {}", fmt_num(c.worst_value)),
            _ => "-".into(),
        };
        let _ = writeln!(
            so,
            "  {name:<w$}  {pass:>7}  {:>10}  {:>10}  {worst:<24}  {} {}",
            fmt_num(c.value.mean),
            fmt_num(c.value.p95),
            c.paper_value,
            c.unit
        );
    }
    for (name, t) in [
        ("NEES attitude+drift", &s.consistency.nees_att_drift),
        ("ES NIS", &s.consistency.es_nis),
    ] {
        let _ = writeln!(
            so,
            "{name} ({} dof): mean over {} runs {} (expected {}; 95 % bounds on the mean {} .. {}); M·mean = {} vs χ²({}) [{}, {}]: {}",
            t.dof,
            t.runs_used,
            fmt_num(t.mean_over_runs),
            t.dof,
            fmt_num(t.mean_bound_lo),
            fmt_num(t.mean_bound_hi),
            fmt_num(t.statistic),
            t.chi2_dof,
            fmt_num(t.bound_lo),
            fmt_num(t.bound_hi),
            t.verdict
        );
        if let Some(p) = &t.pooled {
            let _ = writeln!(
                so,
                "  pooled over all {} samples: mean {:.5} vs [{:.5}, {:.5}]: {}",
                p.n_samples, p.mean, p.mean_bound_lo, p.mean_bound_hi, p.verdict
            );
        }
    }
    Ok(ExitCode::SUCCESS)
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
