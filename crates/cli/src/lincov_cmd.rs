//! `nadir lincov`: the linear covariance analysis (docs/model.md#lincov).

use super::{fail, load_prepared, print_notes, print_warnings, EXIT_BAD_INPUT, EXIT_FAILED};
use nadir_sim::lincov::{self, LinCovError, LinCovWriteError};
use nadir_sim::outputs::sig3;
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

/// Validate, analyse, write `lincov.json` and `lincov_envelopes.csv` (and
/// with `--overlay-runs N` the overlay figure), print the steady state.
pub fn lincov_main(
    path: Vec<PathBuf>,
    set: &[String],
    out: PathBuf,
    force: bool,
    overlay_runs: Option<String>,
) -> ExitCode {
    let scn = match load_prepared(&path, set) {
        Ok(s) => s,
        Err(code) => return code,
    };
    let overlay_runs = match overlay_runs
        .as_deref()
        .map(|t| nadir_sim::mc::parse_count("--overlay-runs", t, 1, 1000))
    {
        None => 0,
        Some(Ok(n)) => n as usize,
        Some(Err(e)) => return fail(&e, EXIT_BAD_INPUT),
    };
    let jobs = std::thread::available_parallelism().map_or(1, |n| n.get());
    let (r, dir, notes) = match lincov::run_and_write(&scn, &out, force, overlay_runs, jobs) {
        Ok(x) => x,
        Err(
            e @ (LinCovWriteError::Folder(_)
            | LinCovWriteError::LinCov(LinCovError::Unsupported(_))),
        ) => return fail(&e, EXIT_BAD_INPUT),
        Err(e @ LinCovWriteError::LinCov(LinCovError::Fsw(_))) => return fail(&e, EXIT_BAD_INPUT),
        Err(e) => return fail(&e, EXIT_FAILED),
    };
    print_notes(&notes);
    print_warnings(&r.warnings);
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
    if let Some(o) = &r.overlay {
        let _ = writeln!(
            so,
            "overlay: {} runs of the nonlinear simulation in {:.1} s, figures/lincov_overlay.png; samples outside mean ± 3 sigma from {} s (roll, pitch, yaw):",
            o.runs,
            o.wall_time_s,
            sig3(o.from_s)
        );
        for (name, f) in &o.outside_3sigma_fraction {
            let _ = writeln!(
                so,
                "  {:<26} {:.2} % | {:.2} % | {:.2} %",
                name,
                100.0 * f[0],
                100.0 * f[1],
                100.0 * f[2]
            );
        }
    }
    ExitCode::SUCCESS
}
