//! `nadir` — run the paper's scenario (or another) and show scenarios.
//!
//! * `nadir run [SCENARIO.toml...] [--out DIR] [--set KEY=VALUE]... [--format csv|parquet]`
//! * `nadir mc [SCENARIO.toml...] [--runs N] [--jobs J] [--seed-base S] [--set KEY=VALUE]... [--out DIR] [--compare] [--resume] [--shard K/N]`
//! * `nadir merge DIR... --out DIR` (the shards of one campaign → its `mc_summary.json`)
//! * `nadir budget [SCENARIO.toml...] [--method mc|lincov] [--runs N] ...`
//! * `nadir lincov [SCENARIO.toml...] [--set KEY=VALUE]... [--out DIR]`
//! * `nadir scenario show [SCENARIO.toml...] [--set KEY=VALUE]...`
//!
//! Exit status: 0 when the command completed (whatever the claims say),
//! 2 for bad input (a scenario key, an option, an output folder nadir may
//! not write into, a cost over the guard without `--yes`), 1 when writing
//! failed, 130 / 143 when interrupted by SIGINT / SIGTERM. Bad input gives
//! one error line naming the key or option and creates nothing.
//!
//! Signals belong to this program, not to the library: SIGINT and SIGTERM
//! set a flag that the run polls; the run then stops, its staged files are
//! removed, and the previous contents of the output folder are untouched
//! (a Monte Carlo keeps its finished runs' records, for `--resume`). A
//! second signal exits at once.

mod budget_cmd;
mod lincov_cmd;
mod mc_report;
mod shard_cmd;

use clap::{Parser, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use nadir_sim::app::{self, Format, RunOptions};
use nadir_sim::mc::{self, McError, McOptions};
use nadir_sim::run::cost::{self, Guard, Shape};
use nadir_sim::run::ground;
use nadir_sim::scenario::{self, Scenario};
use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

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

/// `nadir budget --method`.
#[derive(Clone, Copy, PartialEq, ValueEnum)]
pub(crate) enum MethodArg {
    /// Closed-loop Monte Carlo.
    Mc,
    /// Linear covariance analysis.
    Lincov,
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
        /// Scenario files (TOML), each merged over the paper's defaults and the files before
        /// it (a later file's key wins; e.g. a flight-software option file over a scenario).
        scenario: Vec<PathBuf>,
        /// Output directory. nadir replaces only the files it wrote there itself
        /// (listed in its nadir-manifest.json) and refuses a folder holding others.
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
        /// Write into a folder that holds files nadir did not write (they are never deleted
        /// or overwritten).
        #[arg(long)]
        force: bool,
        /// Run even if the cost estimate is over the guard (10 min, 4 GB of memory, 10 GB on disk).
        #[arg(long)]
        yes: bool,
    },
    /// Monte Carlo over seeds: run i uses seed = seed-base + i (reproduce it alone with
    /// `nadir run --set seed=<seed>`); writes mc_summary.json, mc_runs.csv and the per-run
    /// records mc_records.jsonl.
    Mc {
        /// Scenario files (TOML), each merged over the paper's defaults and the files before
        /// it (a later file's key wins; e.g. a flight-software option file over a scenario).
        scenario: Vec<PathBuf>,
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
        /// Output directory (default nadir-mc; required with --shard: one folder per shard).
        /// nadir replaces only the files it wrote there itself.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Also run every seed without orbit-rate compensation (evaluates that claim; twice the time).
        #[arg(long)]
        compare: bool,
        /// Continue an interrupted campaign from its records in the output folder (same
        /// scenario and options); only the missing runs are made.
        #[arg(long)]
        resume: bool,
        /// Run only shard K of N (K = 0..N-1, as Slurm and Kubernetes array indices count):
        /// the runs ⌊K·R/N⌋ .. ⌊(K+1)·R/N⌋ of the R-run campaign, with their own seeds; only
        /// their records (mc_records.jsonl) are written. Combine the shards with `nadir merge`.
        #[arg(long, value_name = "K/N")]
        shard: Option<String>,
        /// Write into a folder that holds files nadir did not write (never deleted or
        /// overwritten), or start an interrupted campaign over.
        #[arg(long)]
        force: bool,
        /// Run even if the cost estimate is over the guard (10 min, 4 GB of memory, 10 GB on disk).
        #[arg(long)]
        yes: bool,
    },
    /// Merge the shards of one Monte Carlo (`nadir mc --shard K/N` folders) into its
    /// mc_summary.json and mc_runs.csv, the same as the unsharded campaign's apart from the
    /// timing fields. Duplicate and missing runs are detected and named.
    Merge {
        /// The shards' output folders.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output directory (required: a merge never writes into a default folder that
        /// may hold a campaign). nadir replaces only the files it wrote there itself.
        #[arg(long)]
        out: PathBuf,
        /// Write into a folder that holds files nadir did not write (never deleted or overwritten).
        #[arg(long)]
        force: bool,
    },
    /// The pointing error budget (docs/model.md#budget): a Monte Carlo with every source
    /// group at nominal, one per group with only it on, and one with all on; writes
    /// budget.json and budget.csv (AKE, APE, RPE, PDE per group and axis), a figure
    /// (figures/budget_ake_ape.png, .svg) and report.html.
    Budget {
        /// Scenario files (TOML), each merged over the paper's defaults and the files before
        /// it (a later file's key wins; e.g. a flight-software option file over a scenario).
        scenario: Vec<PathBuf>,
        /// Runs per variant (nominal and each group that changes anything).
        #[arg(
            long,
            default_value = "20",
            value_name = "N",
            allow_hyphen_values = true
        )]
        runs: String,
        /// Runs of the all-sources variant (default: --runs; 1109 gives the
        /// "99.73 % at 95 % confidence" statement from the maximum).
        #[arg(long, value_name = "M", allow_hyphen_values = true)]
        headline_runs: Option<String>,
        /// Worker threads (default: the available cores); results do not depend on it.
        #[arg(long, value_name = "J", allow_hyphen_values = true)]
        jobs: Option<String>,
        /// Seed of run 0 in every variant (default: the scenario's seed).
        #[arg(long, value_name = "S", allow_hyphen_values = true)]
        seed_base: Option<String>,
        /// Override a scenario key by its dotted path (applies to every run).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Output directory (nadir replaces only the files it wrote there itself).
        #[arg(long, default_value = "nadir-budget")]
        out: PathBuf,
        /// The engine: `mc` (closed-loop Monte Carlo runs) or `lincov` (one linear
        /// covariance pass per distinct variant, every index; docs/model.md#lincov).
        #[arg(long, value_enum, default_value = "mc")]
        method: MethodArg,
        /// Write into a folder that holds files nadir did not write (never deleted or overwritten).
        #[arg(long)]
        force: bool,
        /// Run even if the cost estimate is over the guard (10 min, 4 GB of memory, 10 GB on disk).
        #[arg(long)]
        yes: bool,
    },
    /// Linear covariance analysis (docs/model.md#lincov): the ensemble mean and 1σ of the
    /// knowledge error, pointing error, drift rate and residual drift in one pass; writes
    /// lincov.json (the steady state) and lincov_envelopes.csv (mean and 3σ against time).
    Lincov {
        /// Scenario files (TOML), each merged over the paper's defaults and the files before it.
        scenario: Vec<PathBuf>,
        /// Override a scenario key by its dotted path.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Output directory (nadir replaces only the files it wrote there itself).
        #[arg(long, default_value = "nadir-lincov")]
        out: PathBuf,
        /// Write into a folder that holds files nadir did not write (never deleted or overwritten).
        #[arg(long)]
        force: bool,
        /// Also run N seeds of the full nonlinear simulation and draw LinCov's mean ± 3σ over
        /// their knowledge and pointing errors (figures/lincov_overlay.png, .svg).
        #[arg(long, value_name = "N")]
        overlay_runs: Option<String>,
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
        /// Scenario files (merged in order over the paper's defaults).
        scenario: Vec<PathBuf>,
        /// Override a key by its dotted path.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
}

/// A line on stderr; a write error (a closed pipe) is ignored, never a
/// panic: the outputs and the exit status are what matter.
macro_rules! say {
    ($($arg:tt)*) => {{
        let _ = writeln!(std::io::stderr().lock(), $($arg)*);
    }};
}

/// Exit status for bad input.
const EXIT_BAD_INPUT: u8 = 2;
/// Exit status when writing failed.
const EXIT_FAILED: u8 = 1;

fn main() -> ExitCode {
    let cli = Cli::parse();
    let interrupt = Interrupt::install();
    match cli.cmd {
        Cmd::Scenario {
            cmd: ScenarioCmd::Show { scenario, set },
        } => scenario_show(scenario, &set),
        Cmd::Run {
            scenario,
            out,
            set,
            format,
            no_compare,
            no_figures,
            force,
            yes,
        } => {
            let opts = RunOptions {
                out_dir: out,
                format: match format {
                    FormatArg::Csv => Format::Csv,
                    FormatArg::Parquet => Format::Parquet,
                },
                compare_no_compensation: !no_compare,
                figures: !no_figures,
                force,
            };
            run_main(scenario, &set, &opts, yes, &interrupt)
        }
        Cmd::Mc {
            scenario,
            runs,
            jobs,
            seed_base,
            set,
            out,
            compare,
            resume,
            shard,
            force,
            yes,
        } => {
            let args = McArgs {
                runs,
                jobs,
                seed_base,
                out,
                compare,
                resume,
                shard,
                force,
            };
            mc_main(scenario, &set, args, yes, &interrupt)
        }
        Cmd::Merge { dirs, out, force } => shard_cmd::merge_main(dirs, out, force),
        Cmd::Lincov {
            scenario,
            set,
            out,
            force,
            overlay_runs,
        } => lincov_cmd::lincov_main(scenario, &set, out, force, overlay_runs),
        Cmd::Budget {
            scenario,
            runs,
            headline_runs,
            jobs,
            seed_base,
            set,
            out,
            method,
            force,
            yes,
        } => {
            let args = budget_cmd::BudgetArgs {
                runs,
                headline_runs,
                jobs,
                seed_base,
                out,
                method,
                force,
            };
            budget_cmd::budget_main(scenario, &set, args, yes, &interrupt)
        }
    }
}

/// Print one error line and return `code`.
fn fail(e: &dyn std::fmt::Display, code: u8) -> ExitCode {
    say!("error: {e}");
    ExitCode::from(code)
}

fn print_notes(notes: &[String]) {
    for n in notes {
        say!("note: {n}");
    }
}

fn print_warnings(warnings: &[String]) {
    for w in warnings {
        say!("warning: {w}");
    }
}

fn scenario_show(path: Vec<PathBuf>, set: &[String]) -> ExitCode {
    if path.is_empty() && set.is_empty() {
        let _ = write!(std::io::stdout().lock(), "{}", scenario::PAPER_TOML);
        return ExitCode::SUCCESS;
    }
    match scenario::load_layers(&path, set) {
        Ok(s) => {
            let _ = write!(std::io::stdout().lock(), "{}", s.effective_toml);
            ExitCode::SUCCESS
        }
        Err(e) => fail(&e, EXIT_BAD_INPUT),
    }
}

/// SIGINT / SIGTERM as flags the runs poll; a second signal exits at once.
struct Interrupt {
    int: Arc<AtomicBool>,
    term: Arc<AtomicBool>,
}

impl Interrupt {
    fn install() -> Interrupt {
        use signal_hook::consts::{SIGINT, SIGTERM};
        let it = Interrupt {
            int: Arc::new(AtomicBool::new(false)),
            term: Arc::new(AtomicBool::new(false)),
        };
        for (sig, flag, code) in [(SIGINT, &it.int, 130), (SIGTERM, &it.term, 143)] {
            // The conditional shutdown first: it fires when the flag is already set.
            let _ = signal_hook::flag::register_conditional_shutdown(sig, code, Arc::clone(flag));
            let _ = signal_hook::flag::register(sig, Arc::clone(flag));
        }
        it
    }

    fn requested(&self) -> bool {
        self.int.load(Ordering::Relaxed) || self.term.load(Ordering::Relaxed)
    }

    /// The exit status of an interrupted command, with a line saying what was kept.
    fn exit(&self, kept: &str) -> ExitCode {
        let (name, code) = if self.term.load(Ordering::Relaxed) {
            ("SIGTERM", 143)
        } else {
            ("SIGINT", 130)
        };
        say!("nadir: interrupted by {name}; {kept}");
        ExitCode::from(code)
    }
}

/// Progress: a bar on a terminal; otherwise a line on stderr every few
/// seconds once a command runs longer than that.
struct Progress {
    bar: ProgressBar,
    tty: bool,
    total: u64,
    unit: &'static str,
    start: Instant,
    last_line: Mutex<Instant>,
    line_interval: Duration,
}

/// Seconds between progress lines without a terminal (the environment
/// variable `NADIR_PROGRESS_S` overrides it, for tests).
fn progress_line_interval() -> Duration {
    let s = std::env::var("NADIR_PROGRESS_S")
        .ok()
        .and_then(|v| v.parse::<f64>().ok())
        .filter(|v| v.is_finite() && *v >= 0.0)
        .unwrap_or(5.0);
    Duration::from_secs_f64(s)
}

impl Progress {
    fn new(total: u64, unit: &'static str, template: &str) -> Progress {
        let tty = std::io::stdout().is_terminal();
        let bar = ProgressBar::with_draw_target(
            Some(total),
            if tty {
                ProgressDrawTarget::stdout()
            } else {
                ProgressDrawTarget::hidden()
            },
        );
        bar.set_style(
            ProgressStyle::with_template(template)
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
        );
        let now = Instant::now();
        Progress {
            bar,
            tty,
            total,
            unit,
            start: now,
            last_line: Mutex::new(now),
            line_interval: progress_line_interval(),
        }
    }

    fn set(&self, pos: u64) {
        self.bar.set_position(pos);
        if self.tty {
            return;
        }
        let mut last = self.last_line.lock().unwrap_or_else(|p| p.into_inner());
        if last.elapsed() < self.line_interval || pos >= self.total {
            return;
        }
        *last = Instant::now();
        let el = self.start.elapsed().as_secs_f64();
        let frac = pos as f64 / self.total.max(1) as f64;
        let left = if frac > 0.0 {
            format!(", about {} left", cost::Duration(el * (1.0 - frac) / frac))
        } else {
            String::new()
        };
        say!(
            "nadir: {:.0} % ({pos} of {} {}), {} elapsed{left}",
            100.0 * frac,
            self.total,
            self.unit,
            cost::Duration(el)
        );
    }
}

/// The cost guard: `Err` (exit 2) when over the limits without `--yes`.
fn guard(scn: &Scenario, shape: Shape, yes: bool) -> Result<(), ExitCode> {
    let est = cost::estimate(scn, shape);
    match Guard::default().check(&est) {
        Ok(()) => Ok(()),
        Err(_) if yes => {
            say!("nadir: estimated cost {est}; running it (--yes)");
            Ok(())
        }
        Err(e) => Err(fail(&e, EXIT_BAD_INPUT)),
    }
}

/// The scenario, and the ground stage's uplink: a bad input (exit 2) if
/// either cannot be made.
fn load_prepared(path: &[PathBuf], set: &[String]) -> Result<Scenario, ExitCode> {
    scenario::load_layers(path, set)
        .and_then(|s| ground::prepare(&s))
        .map_err(|e| fail(&e, EXIT_BAD_INPUT))
}

fn cores() -> u64 {
    std::thread::available_parallelism().map_or(1, |n| n.get() as u64)
}

fn run_main(
    path: Vec<PathBuf>,
    set: &[String],
    opts: &RunOptions,
    yes: bool,
    interrupt: &Interrupt,
) -> ExitCode {
    // Validate everything before anything is run or created.
    let scn = match load_prepared(&path, set) {
        Ok(s) => s,
        Err(code) => return code,
    };
    if let Err(e) = app::check_options(opts) {
        return fail(&e, EXIT_BAD_INPUT);
    }
    let shape = Shape {
        runs: 1,
        jobs: 1,
        cores: cores(),
        twin: opts.compare_no_compensation,
        timeseries: true,
        parquet: opts.format == Format::Parquet,
        figures: opts.figures,
    };
    if let Err(code) = guard(&scn, shape, yes) {
        return code;
    }
    let pb = Progress::new(
        (scn.duration_ns / 1_000_000_000) as u64,
        "s simulated",
        "{spinner} simulating [{bar:40}] {pos}/{len} s ({eta})",
    );
    let mut progress = |t_ns: i64| pb.set((t_ns / 1_000_000_000) as u64);
    let stop = || interrupt.requested();
    let result = app::run_and_write(&scn, opts, &mut progress, &stop);
    pb.bar.finish_and_clear();
    let report = match result {
        Ok(r) => r,
        Err(e) if e.is_cancelled() => {
            return interrupt
                .exit("nothing of this run was written; the output folder is as it was")
        }
        Err(e @ app::AppError::Folder(_)) => return fail(&e, EXIT_BAD_INPUT),
        Err(e) => return fail(&e, EXIT_FAILED),
    };
    print_notes(&report.notes);
    print_run_report(&report);
    ExitCode::SUCCESS
}

fn print_run_report(report: &app::RunReport) {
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
    let nees = &s.consistency.nees_att_drift;
    let v = nees.verdict;
    if v.inconsistent() {
        let kind = if v.sigma_scale > 1.0 {
            "over-confident: its error is larger than it claims"
        } else {
            "conservative: its error is smaller than it claims"
        };
        let _ = writeln!(
            so,
            "filter INCONSISTENT ({kind}): mean NEES {} against {} dof, σ off by ×{:.2}; \
             the claims below rest on it (docs/model.md#consistency)",
            fmt_num(nees.mean),
            nees.dof,
            v.sigma_scale
        );
    }
    if v.undetermined() {
        let _ = writeln!(
            so,
            "filter consistency undetermined: mean NEES {} against {} dof (σ off by ×{:.2}), \
             but its batches disagree (docs/model.md#consistency); a Monte Carlo decides",
            fmt_num(nees.mean),
            nees.dof,
            v.sigma_scale
        );
    }
    let _ = writeln!(
        so,
        "claims: {n_pass} of {n_eval} evaluated pass ({} skipped)",
        s.claims.len() - n_eval
    );
    for c in &s.claims {
        let _ = writeln!(
            so,
            "  [{}] {}: {} {} (paper {}){}",
            c.verdict(),
            c.claim,
            fmt_num(c.nadir_value),
            c.unit,
            c.paper_value,
            match (c.discrepancy, c.better_than_paper_factor) {
                _ if !c.evaluated => c.note.as_ref().map_or(String::new(), |n| format!(" — {n}")),
                (true, Some(f)) =>
                    format!(" — {f:.0}x better than the paper: a discrepancy to explain"),
                _ => String::new(),
            }
        );
    }
}

/// `nadir mc`'s options as typed.
struct McArgs {
    runs: String,
    jobs: Option<String>,
    seed_base: Option<String>,
    out: Option<PathBuf>,
    compare: bool,
    resume: bool,
    shard: Option<String>,
    force: bool,
}

/// `nadir mc`'s default output folder.
const MC_DEFAULT_OUT: &str = "nadir-mc";

/// A campaign's `--runs`, `--jobs` (default: the cores) and `--seed-base`
/// (default: the scenario's seed), as `nadir mc` and `nadir budget` take them.
fn campaign_counts(
    runs: &str,
    jobs: Option<&str>,
    seed_base: Option<&str>,
    scenario_seed: u64,
) -> Result<(usize, usize, u64), McError> {
    let runs = mc::parse_count("--runs", runs, 1, mc::MAX_RUNS)? as usize;
    let jobs = match jobs {
        Some(j) => mc::parse_count("--jobs", j, 1, mc::MAX_JOBS)? as usize,
        None => cores().min(mc::MAX_JOBS) as usize,
    };
    let seed_base = match seed_base {
        Some(s) => mc::parse_count("--seed-base", s, 0, mc::MAX_SEED)?,
        None => scenario_seed,
    };
    Ok((runs, jobs, seed_base))
}

fn mc_options(a: McArgs, scn: &Scenario) -> Result<McOptions, McError> {
    let (runs, jobs, seed_base) =
        campaign_counts(&a.runs, a.jobs.as_deref(), a.seed_base.as_deref(), scn.seed)?;
    let opts = McOptions {
        runs,
        jobs,
        seed_base,
        compare_no_compensation: a.compare,
        out_dir: a
            .out
            .clone()
            .unwrap_or_else(|| PathBuf::from(MC_DEFAULT_OUT)),
        force: a.force,
        resume: a.resume,
        shard: a
            .shard
            .as_deref()
            .map(|t| mc::Shard::parse(t, runs))
            .transpose()?,
    };
    if opts.shard.is_some() && a.out.is_none() {
        return Err(McError::Option {
            option: "--shard".into(),
            value: a.shard.unwrap_or_default(),
            allowed: "K/N with --out DIR: one output folder per shard".into(),
        });
    }
    mc::check_options(&opts)?;
    Ok(opts)
}

/// `nadir mc`: validate everything (scenario, options, output directory), run, write, print the table.
fn mc_main(
    path: Vec<PathBuf>,
    set: &[String],
    args: McArgs,
    yes: bool,
    interrupt: &Interrupt,
) -> ExitCode {
    let scn = match load_prepared(&path, set) {
        Ok(s) => s,
        Err(code) => return code,
    };
    let opts = match mc_options(args, &scn) {
        Ok(o) => o,
        Err(e) => return fail(&e, EXIT_BAD_INPUT),
    };
    let shape = Shape::campaign(
        opts.shard.map_or(opts.runs, |s| s.range(opts.runs).len()) as u64,
        opts.jobs as u64,
        cores(),
        opts.compare_no_compensation,
    );
    if let Err(code) = guard(&scn, shape, yes) {
        return code;
    }
    if opts.shard.is_some() {
        return shard_cmd::shard_main(&scn, &opts, interrupt);
    }
    let pb = Progress::new(
        opts.runs as u64,
        "runs",
        "{spinner} Monte Carlo [{bar:40}] {pos}/{len} runs ({eta})",
    );
    let progress = |done: usize| pb.set(done as u64);
    let stop = || interrupt.requested();
    let result = mc::run_and_write(&scn, &opts, &progress, &stop);
    pb.bar.finish_and_clear();
    let report = match result {
        Ok(r) => r,
        Err(McError::Cancelled) => {
            return interrupt.exit(&format!(
                "the finished runs are recorded in {}; continue with --resume",
                opts.out_dir
                    .join(nadir_sim::mc::campaign::RECORDS_FILE)
                    .display()
            ))
        }
        Err(e @ (McError::Run { .. } | McError::Output(_) | McError::Records(_))) => {
            return fail(&e, EXIT_FAILED)
        }
        Err(e) => return fail(&e, EXIT_BAD_INPUT),
    };
    print_notes(&report.notes);
    mc_report::print(&report);
    ExitCode::SUCCESS
}

/// A number in the terminal tables: 4 decimals, or 4 significant digits in
/// exponent form outside 1e-3 .. 1e4; `n/a` when not finite.
pub(crate) fn fmt_num(v: f64) -> String {
    let a = v.abs();
    if !v.is_finite() {
        "n/a".into()
    } else if a != 0.0 && !(1e-3..1e4).contains(&a) {
        format!("{v:.3e}")
    } else {
        format!("{v:.4}")
    }
}
