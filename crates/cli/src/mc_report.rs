//! The terminal summary of `nadir mc`: per claim the runs passing with the
//! pass fraction's 95 % interval, the mean over runs ± its 95 % half-width,
//! the 95th percentile (with its interval from 59 runs), the worst run; the
//! Wilks statement; the Monte Carlo χ² tests (docs/outputs.md#monte-carlo-nadir-mc).

use crate::fmt_num;
use nadir_sim::mc::{self, McSummary};
use std::io::Write;

/// Print the report; write errors (a closed pipe) are ignored, the outputs
/// are on disk.
pub fn print(report: &mc::McReport) {
    let s = &report.summary;
    let resumed = if report.resumed_runs > 0 {
        format!(" ({} taken from the records)", report.resumed_runs)
    } else {
        String::new()
    };
    let head = format!(
        "nadir mc: {} runs{resumed} of {:.0} s (seeds {} ..= {}) on {} threads in {:.1} s; outputs in {}",
        s.runs,
        s.duration_s,
        s.seeds.first().copied().unwrap_or(0),
        s.seeds.last().copied().unwrap_or(0),
        s.timing.jobs,
        s.timing.wall_time_s,
        report.out_dir.display()
    );
    print_headed(report, &head);
}

/// The report under the first line `head`.
pub fn print_headed(report: &mc::McReport, head: &str) {
    let s = &report.summary;
    let mut so = std::io::stdout().lock();
    let _ = writeln!(so, "{head}");
    claims_table(&mut so, s);
    intervals_footer(&mut so, s);
    consistency(&mut so, s);
}

/// "[lo, hi]" with `digits` decimals, or "-".
fn interval(ci: Option<[f64; 2]>, digits: usize) -> String {
    ci.map_or("-".into(), |[lo, hi]| {
        format!("[{lo:.digits$}, {hi:.digits$}]")
    })
}

/// "mean ± half-width" (the Student-t interval is symmetric).
fn mean_pm(v: &mc::OverRuns) -> String {
    match v.ci.mean_ci95 {
        Some([lo, hi]) => format!("{} ± {}", fmt_num(v.mean), fmt_num(0.5 * (hi - lo))),
        None => fmt_num(v.mean),
    }
}

/// "p95", then "[lo, hi]" where the runs give its interval.
fn p95(v: &mc::OverRuns) -> String {
    match v.ci.p95_ci95 {
        Some([lo, hi]) => format!("{} [{}, {}]", fmt_num(v.p95), fmt_num(lo), fmt_num(hi)),
        None => fmt_num(v.p95),
    }
}

fn claims_table(so: &mut impl Write, s: &McSummary) {
    let labels: Vec<String> = s.claims.iter().map(|c| mc::claim_label(&c.claim)).collect();
    let rows: Vec<[String; 5]> = s
        .claims
        .iter()
        .map(|c| {
            let pass = if c.runs_evaluated == 0 {
                "skipped".to_string()
            } else {
                format!("{}/{}", c.runs_pass, c.runs_evaluated)
            };
            let worst = match (c.worst_run, c.worst_seed) {
                (Some(r), Some(sd)) => format!("{r} ({sd}): {}", fmt_num(c.worst_value)),
                _ => "-".into(),
            };
            let ci = interval(c.pass_fraction_ci95, 3);
            [pass, ci, mean_pm(&c.value), p95(&c.value), worst]
        })
        .collect();
    let w = labels.iter().map(|l| l.chars().count()).max().unwrap_or(5);
    let width = |k: usize, head: &str| {
        rows.iter()
            .map(|r| r[k].chars().count())
            .chain([head.chars().count()])
            .max()
            .unwrap_or(0)
    };
    let heads = [
        "pass",
        "95 % CI",
        "mean ± 95 %",
        "p95",
        "worst run (seed): value",
    ];
    let ws: Vec<usize> = heads.iter().enumerate().map(|(k, h)| width(k, h)).collect();
    let line = |name: &str, r: &[String], tail: &str| {
        format!(
            "  {name:<w$}  {:>a$}  {:<b$}  {:>c$}  {:>d$}  {:<e$}  {tail}",
            r[0],
            r[1],
            r[2],
            r[3],
            r[4],
            a = ws[0],
            b = ws[1],
            c = ws[2],
            d = ws[3],
            e = ws[4]
        )
    };
    let heads: Vec<String> = heads.iter().map(|h| h.to_string()).collect();
    let _ = writeln!(so, "{}", line("claim", &heads, "paper"));
    for ((c, name), r) in s.claims.iter().zip(&labels).zip(&rows) {
        let paper = format!("{} {}", c.paper_value, c.unit);
        let _ = writeln!(so, "{}", line(name, r, &paper));
    }
}

fn intervals_footer(so: &mut impl Write, s: &McSummary) {
    let c = &s.confidence;
    let p95 = if (s.runs as u64) < c.runs_for_p95_ci95 {
        format!("from {} runs, none here", c.runs_for_p95_ci95)
    } else {
        "in brackets".to_string()
    };
    let _ = writeln!(
        so,
        "95 % intervals: pass fraction Clopper–Pearson (exact binomial); mean ± Student-t half-width; p95 by \
         order statistics ({p95}); details in mc_summary.json"
    );
    let _ = writeln!(so, "Wilks: {}", c.statement);
}

fn consistency(so: &mut impl Write, s: &McSummary) {
    for (name, t) in [
        ("NEES attitude+drift", &s.consistency.nees_att_drift),
        ("ES NIS", &s.consistency.es_nis),
    ] {
        let ci = t.mean_over_runs_ci95.map_or(String::new(), |[lo, hi]| {
            format!(", 95 % CI [{}, {}]", fmt_num(lo), fmt_num(hi))
        });
        let _ = writeln!(
            so,
            "{name} ({} dof): mean over {} runs {}{ci} (expected {}; 95 % χ² bounds on the mean {} .. {}); M·mean = {} vs χ²({}) [{}, {}]: {}",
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
            let ci = p.mean_ci95.map_or(String::new(), |[lo, hi]| {
                format!(", bootstrap 95 % CI [{lo:.5}, {hi:.5}],")
            });
            let _ = writeln!(
                so,
                "  pooled over all {} samples: mean {:.5}{ci} vs [{:.5}, {:.5}]: {}",
                p.n_samples, p.mean, p.mean_bound_lo, p.mean_bound_hi, p.verdict
            );
        }
    }
}
