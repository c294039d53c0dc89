//! `nadir lincov`: the linear covariance analysis (docs/model.md#lincov).

use super::{fail, load_prepared, print_notes, EXIT_BAD_INPUT, EXIT_FAILED};
use nadir_sim::lincov::{self, LinCovError, LinCovWriteError};
use nadir_sim::outputs::sig3;
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

/// Validate, analyse, write `lincov.json` and `lincov_envelopes.csv`, print the steady state.
pub fn lincov_main(path: Vec<PathBuf>, set: &[String], out: PathBuf, force: bool) -> ExitCode {
    let scn = match load_prepared(&path, set) {
        Ok(s) => s,
        Err(code) => return code,
    };
    let (r, dir, notes) = match lincov::run_and_write(&scn, &out, force) {
        Ok(x) => x,
        Err(
            e @ (LinCovWriteError::Folder(_)
            | LinCovWriteError::LinCov(LinCovError::Unsupported(_))),
        ) => return fail(&e, EXIT_BAD_INPUT),
        Err(e @ LinCovWriteError::LinCov(LinCovError::Fsw(_))) => return fail(&e, EXIT_BAD_INPUT),
        Err(e) => return fail(&e, EXIT_FAILED),
    };
    print_notes(&notes);
    let mut so = std::io::stdout().lock();
    let _ = writeln!(
        so,
        "nadir lincov: {} updates, {} states in blocks {:?}, {:.2} s; steady window {}..{} s; outputs in {}",
        r.steps,
        r.states.len(),
        r.block_sizes,
        r.wall_time_s,
        sig3(r.window_s[0]),
        sig3(r.window_s[1]),
        dir.display()
    );
    let _ = writeln!(
        so,
        "per axis (roll, pitch, yaw): mean, 1 sigma, |mean| + 3 sigma"
    );
    for (name, ax) in &r.steady {
        let cells: Vec<String> = ax
            .iter()
            .map(|a| format!("{} {} {}", sig3(a.mean), sig3(a.sigma), sig3(a.index_9973)))
            .collect();
        let _ = writeln!(so, "  {:<26} {}", name, cells.join(" | "));
    }
    ExitCode::SUCCESS
}
