//! `nadir mc --shard K/N` and `nadir merge`: a campaign split over the
//! tasks of a job array (docs/outputs.md#sharded-campaigns).

use super::{fail, print_notes, Interrupt, Progress, EXIT_BAD_INPUT, EXIT_FAILED};
use nadir_sim::mc::shard::{self, MergeOptions};
use nadir_sim::mc::{campaign::RECORDS_FILE, McError, McOptions};
use nadir_sim::scenario::Scenario;
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

/// Run one shard (options and cost already checked) and say where its records are.
pub fn shard_main(scn: &Scenario, opts: &McOptions, interrupt: &Interrupt) -> ExitCode {
    let Some(sh) = opts.shard else {
        return ExitCode::from(EXIT_BAD_INPUT);
    };
    let runs = sh.range(opts.runs);
    let pb = Progress::new(
        runs.len() as u64,
        "runs",
        "{spinner} Monte Carlo shard [{bar:40}] {pos}/{len} runs ({eta})",
    );
    let progress = |done: usize| pb.set(done as u64);
    let stop = || interrupt.requested();
    let result = shard::run_shard_and_write(scn, opts, &progress, &stop);
    pb.bar.finish_and_clear();
    let r = match result {
        Ok(r) => r,
        Err(McError::Cancelled) => {
            return interrupt.exit(&format!(
                "the finished runs are recorded in {}; continue with --resume",
                opts.out_dir.join(RECORDS_FILE).display()
            ))
        }
        Err(e) => return fail(&e, exit_code(&e)),
    };
    print_notes(&r.notes);
    let resumed = if r.resumed_runs > 0 {
        format!(" ({} taken from the records)", r.resumed_runs)
    } else {
        String::new()
    };
    let _ = writeln!(
        std::io::stdout().lock(),
        "nadir mc: shard {} — runs {}..={} of {} (seeds {} ..= {}){resumed} on {} threads in \
         {:.1} s; records in {}; combine the shards with `nadir merge DIR... --out DIR`",
        r.shard,
        r.runs.start,
        r.runs.end.saturating_sub(1),
        opts.runs,
        opts.seed_base + r.runs.start as u64,
        opts.seed_base + r.runs.end.saturating_sub(1) as u64,
        r.jobs,
        r.wall_time_s,
        r.out_dir.join(RECORDS_FILE).display()
    );
    ExitCode::SUCCESS
}

/// Failures of the runs or of writing are 1; everything else is bad input (2).
fn exit_code(e: &McError) -> u8 {
    match e {
        McError::Run { .. } | McError::Output(_) => EXIT_FAILED,
        _ => EXIT_BAD_INPUT,
    }
}

/// `nadir merge DIR... --out DIR`.
pub fn merge_main(dirs: Vec<PathBuf>, out: PathBuf, force: bool) -> ExitCode {
    let opts = MergeOptions {
        dirs,
        out_dir: out,
        force,
    };
    match shard::merge_and_write(&opts) {
        Ok(report) => {
            print_notes(&report.notes);
            let s = &report.summary;
            let head = format!(
                "nadir merge: {} runs of {:.0} s (seeds {} ..= {}) from {} folders in {:.2} s; \
                 outputs in {}",
                s.runs,
                s.duration_s,
                s.seeds.first().copied().unwrap_or(0),
                s.seeds.last().copied().unwrap_or(0),
                opts.dirs.len(),
                s.timing.wall_time_s,
                report.out_dir.display()
            );
            crate::mc_report::print_headed(&report, &head);
            ExitCode::SUCCESS
        }
        Err(e) => fail(&e, exit_code(&e)),
    }
}
