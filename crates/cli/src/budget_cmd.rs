//! `nadir budget`: the pointing error budget (docs/model.md#budget).

use super::{
    campaign_counts, cores, fail, guard, load_prepared, print_notes, print_warnings, Interrupt,
    Progress, EXIT_BAD_INPUT, EXIT_FAILED,
};
use nadir_sim::budget::{self, Budget, BudgetError, BudgetOptions, BudgetWriteError};
use nadir_sim::mc;
use nadir_sim::outputs::sig3;
use nadir_sim::run::cost::Shape;
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

/// `nadir budget`'s options as typed.
pub struct BudgetArgs {
    pub runs: String,
    pub headline_runs: Option<String>,
    pub jobs: Option<String>,
    pub seed_base: Option<String>,
    pub out: PathBuf,
    pub method: super::MethodArg,
    pub force: bool,
}

/// Validate, estimate the cost, run, write, print the table.
pub fn budget_main(
    path: Vec<PathBuf>,
    set: &[String],
    a: BudgetArgs,
    yes: bool,
    interrupt: &Interrupt,
) -> ExitCode {
    let scn = match load_prepared(&path, set) {
        Ok(s) => s,
        Err(code) => return code,
    };
    let opts = match options(&a, scn.seed) {
        Ok(o) => o,
        Err(e) => return fail(&e, EXIT_BAD_INPUT),
    };
    if a.method == super::MethodArg::Lincov {
        return lincov_budget(&scn, &opts, &a);
    }
    let planned = match budget::planned_runs(&scn, &opts) {
        Ok(n) => n,
        Err(e) => return fail(&e, EXIT_BAD_INPUT),
    };
    let shape = Shape::campaign(planned as u64, opts.jobs as u64, cores(), false);
    if let Err(code) = guard(&scn, shape, yes) {
        return code;
    }
    let pb = Progress::new(
        planned as u64,
        "runs",
        "{spinner} budget [{bar:40}] {pos}/{len} runs ({eta})",
    );
    let progress = |done: usize| pb.set(done as u64);
    let stop = || interrupt.requested();
    let result = budget::run_and_write(&scn, &opts, &a.out, a.force, &progress, &stop);
    pb.bar.finish_and_clear();
    let report = match result {
        Ok(r) => r,
        Err(BudgetWriteError::Budget(BudgetError::Cancelled)) => {
            return interrupt
                .exit("nothing of the budget was written; the output folder is as it was")
        }
        Err(e @ BudgetWriteError::Folder(_)) => return fail(&e, EXIT_BAD_INPUT),
        Err(e @ BudgetWriteError::Budget(BudgetError::Variant { .. })) => {
            return fail(&e, EXIT_BAD_INPUT)
        }
        Err(e) => return fail(&e, EXIT_FAILED),
    };
    print_notes(&report.notes);
    print_table(&report.budget, &report.out_dir);
    ExitCode::SUCCESS
}

/// `--method lincov`: one pass per variant, no cost guard (seconds).
fn lincov_budget(
    scn: &nadir_sim::scenario::Scenario,
    opts: &BudgetOptions,
    a: &BudgetArgs,
) -> ExitCode {
    match nadir_sim::lincov::budget::run_and_write(scn, opts, &a.out, a.force) {
        Ok(report) => {
            print_notes(&report.notes);
            print_warnings(&nadir_sim::lincov::warnings(scn));
            print_table(&report.budget, &report.out_dir);
            ExitCode::SUCCESS
        }
        Err(e @ BudgetWriteError::Folder(_)) => fail(&e, EXIT_BAD_INPUT),
        Err(
            e @ BudgetWriteError::Budget(BudgetError::Variant { .. } | BudgetError::LinCov { .. }),
        ) => fail(&e, EXIT_BAD_INPUT),
        Err(e) => fail(&e, EXIT_FAILED),
    }
}

fn options(a: &BudgetArgs, scenario_seed: u64) -> Result<BudgetOptions, mc::McError> {
    let (runs, jobs, seed_base) = campaign_counts(
        &a.runs,
        a.jobs.as_deref(),
        a.seed_base.as_deref(),
        scenario_seed,
    )?;
    let headline_runs = match &a.headline_runs {
        Some(h) => mc::parse_count("--headline-runs", h, 1, mc::MAX_RUNS)? as usize,
        None => runs,
    };
    Ok(BudgetOptions {
        runs,
        headline_runs,
        jobs,
        seed_base,
    })
}

/// The budget in short: per index and axis, the all-sources index with its
/// interval, the handbook's sum, and the three largest contributors.
fn print_table(b: &Budget, out: &std::path::Path) {
    let mut so = std::io::stdout().lock();
    if b.method == "lincov" {
        let _ = writeln!(
            so,
            "nadir budget (lincov): one linear covariance pass per distinct variant, {} passes in {:.2} s; outputs in {} (report.html: the table and the figure; lincov_envelopes.csv)",
            b.runs_made,
            b.wall_time_s,
            out.display()
        );
    } else {
        let _ = writeln!(
            so,
            "nadir budget: {} runs per group, {} all-sources runs, {} runs in {:.1} s; outputs in {} (report.html: the table and the figure)",
            b.runs,
            b.headline_runs,
            b.runs_made,
            b.wall_time_s,
            out.display()
        );
    }
    let _ = writeln!(
        so,
        "index at 99.73 % = |mean| + 3 sigma, mixed statistics (time x runs), deg:"
    );
    for ix in &b.indices {
        for axis in budget::AXES {
            let (Some(all), Some(sum)) = (
                b.row("all_sources", &ix.id, axis),
                b.row("sum_of_groups", &ix.id, axis),
            ) else {
                continue;
            };
            let ci = all.mixed.index_9973_ci95.map_or(String::new(), |c| {
                format!(" [{}, {}]", sig3(c[0]), sig3(c[1]))
            });
            let top: Vec<String> = b
                .top_contributors(&ix.id, axis, 3)
                .iter()
                .filter_map(|r| {
                    r.contribution
                        .map(|c| format!("{} {}", r.variant, sig3(c[2])))
                })
                .collect();
            let _ = writeln!(
                so,
                "  {:<8} {:<8} all {}{ci}  sum {}  top: {}",
                ix.id,
                axis,
                sig3(all.mixed.index_9973),
                sig3(sum.mixed.index_9973),
                if top.is_empty() {
                    "-".to_string()
                } else {
                    top.join(", ")
                }
            );
        }
    }
}
