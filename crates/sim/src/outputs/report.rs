//! `report.html`: one self-contained page (no external resources; figures
//! embedded as base64 PNG) with the claims table, the metrics, the filter
//! consistency and the paper's Figures 5–11.
//!
//! The page's head and style (`page_head`), its escaping (`esc`), its
//! number format ([`num`]) and its embedded images (`img`) are also those
//! of `nadir budget`'s report (`crate::budget`).

use crate::metrics::summary::Summary;
use crate::metrics::{AxesStats, ChiSquareSummary};
use base64::Engine;
use std::fmt::Write;

/// `s` escaped for HTML text and attribute values.
pub(crate) fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The reports' number format: five decimals from 1e-3 to 1e5, else three
/// with an exponent; "—" for a value that is not finite.
pub fn num(v: f64) -> String {
    if !v.is_finite() {
        return "—".into();
    }
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e5).contains(&a) {
        format!("{v:.3e}")
    } else {
        format!("{v:.5}")
    }
}

fn axes_rows(out: &mut String, name: &str, s: &AxesStats) {
    for (axis, st) in ["x (roll)", "y (pitch)", "z (yaw)"].iter().zip(s.axes()) {
        let _ = writeln!(
            out,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td></tr>",
            esc(name),
            axis,
            esc(s.unit),
            num(st.rms),
            num(st.max_abs),
            num(st.p9973_abs),
            st.n
        );
    }
}

fn chi_row(out: &mut String, name: &str, c: &ChiSquareSummary) {
    let _ = writeln!(
        out,
        "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>[{}, {}]</td><td>{}</td><td>{}</td><td>{}</td></tr>",
        esc(name),
        c.dof,
        c.n,
        num(c.mean),
        num(c.bound_lo),
        num(c.bound_hi),
        num(c.fraction_inside),
        num(c.fraction_above),
        c.n_invalid
    );
}

/// The page up to and including `<body>`: charset, title, the style.
pub(crate) fn page_head(title: &str) -> String {
    format!(
        r#"<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{}</title>
<style>
body {{ font-family: "DejaVu Sans", Verdana, sans-serif; margin: 2em auto; max-width: 1200px; color: #222; }}
table {{ border-collapse: collapse; margin: 0.6em 0 1.4em; font-size: 0.9em; }}
th, td {{ border: 1px solid #ccc; padding: 0.25em 0.6em; text-align: left; }}
th {{ background: #f0f0f0; }}
td.n {{ white-space: nowrap; text-align: right; font-variant-numeric: tabular-nums; }}
td.pass {{ background: #dff3df; }} td.fail {{ background: #f8dcdc; }}
img {{ max-width: 100%; border: 1px solid #ddd; margin: 0.4em 0 1.6em; }}
code, pre {{ background: #f6f6f6; }} pre {{ padding: 0.8em; overflow-x: auto; font-size: 0.8em; }}
</style></head><body>
"#,
        esc(title)
    )
}

/// A figure: its title as a heading and the PNG embedded (base64).
pub(crate) fn img(out: &mut String, title: &str, png: &[u8]) {
    let b64 = base64::engine::general_purpose::STANDARD;
    let _ = writeln!(
        out,
        "<h3>{}</h3>\n<img alt=\"{}\" src=\"data:image/png;base64,{}\">",
        esc(title),
        esc(title),
        b64.encode(png)
    );
}

/// Render the report. `figures` are (title, PNG bytes).
pub fn render(s: &Summary, figures: &[(String, Vec<u8>)]) -> String {
    let mut o = String::with_capacity(4 << 20);
    let n_pass = s.claims.iter().filter(|c| c.pass).count();
    let n_eval = s.claims.iter().filter(|c| c.evaluated).count();
    let _ = write!(
        o,
        r#"{}<h1>nadir — run report</h1>
<p>Scenario <code>{}</code> (FNV-1a {}), seed {}, {:.1} s simulated ({:.2} orbits of the scenario), steady state from {:.0} s.
Simulation loop wall time {:.3} s. nadir {}.</p>
<h2>Claims ({} of {} evaluated pass)</h2>
<table><tr><th>claim</th><th>paper</th><th>nadir</th><th>unit</th><th>statistic</th><th>pass</th></tr>
"#,
        page_head("nadir report"),
        esc(&s.scenario.source),
        s.scenario.fnv1a64,
        s.seed,
        s.duration_s,
        s.duration_orbits,
        s.steady_state_start_s,
        s.wall_time_s,
        s.nadir_version,
        n_pass,
        n_eval
    );
    for c in &s.claims {
        let _ = writeln!(
            o,
            "<tr><td>{}</td><td>{}</td><td class=\"n\">{}</td><td>{}</td><td>{}</td><td class=\"{}\">{}</td></tr>",
            esc(&c.claim),
            esc(&c.paper_value),
            num(c.nadir_value),
            esc(&c.unit),
            esc(&c.statistic),
            if c.pass { "pass" } else { "fail" },
            c.verdict()
        );
    }
    o.push_str("</table>\n<h2>Metrics (steady state, every flight-software cycle)</h2>\n");
    o.push_str("<table><tr><th>quantity</th><th>axis</th><th>unit</th><th>RMS</th><th>max |·|</th><th>p99.73 |·|</th><th>samples</th></tr>\n");
    axes_rows(&mut o, "estimation error", &s.metrics.estimation_error_deg);
    axes_rows(&mut o, "residual drift", &s.metrics.residual_drift_deg_h);
    axes_rows(&mut o, "pointing error", &s.metrics.pointing_error_deg);
    axes_rows(&mut o, "drift rate", &s.metrics.drift_rate_deg_s);
    if let Some(n) = &s.no_orbit_rate_compensation {
        axes_rows(
            &mut o,
            "pointing error, no orbit-rate compensation",
            &n.pointing_error_deg,
        );
    }
    o.push_str("</table>\n<h2>Filter consistency</h2>\n");
    o.push_str("<table><tr><th>statistic</th><th>dof</th><th>samples</th><th>mean</th><th>95 % bounds</th><th>fraction inside</th><th>fraction above</th><th>invalid</th></tr>\n");
    chi_row(
        &mut o,
        "NEES attitude + drift",
        &s.consistency.nees_att_drift,
    );
    chi_row(&mut o, "NIS earth sensor", &s.consistency.es_nis);
    chi_row(&mut o, "NIS sun sensor", &s.consistency.dss_nis);
    let w = &s.omega0e;
    let _ = write!(
        o,
        "</table>\n<h2>Pitch orbit-rate variation ω0E</h2>\n<p>RMS of the SPS-derived variation {} rad/s (max {}), \
         RMS(estimate − SPS) {} rad/s; RMS of the truth variation {} rad/s, RMS(estimate − truth) {} rad/s.</p>\n",
        num(w.rms_sps_variation_rad_s),
        num(w.max_sps_variation_rad_s),
        num(w.rms_est_minus_sps_rad_s),
        num(w.rms_truth_variation_rad_s),
        num(w.rms_est_minus_truth_rad_s)
    );
    let c = &s.counters;
    let _ = writeln!(
        o,
        "<p>{} flight-software cycles ({} in the steady state); ES updates {} (gated {}), DSS updates {} (gated {}), \
         covariance repairs {}.</p>",
        c.fsw_cycles, c.fsw_cycles_steady_state, c.es_updates, c.es_gated, c.dss_updates, c.dss_gated, c.covariance_resets
    );
    o.push_str("<h2>Figures</h2>\n");
    for (title, png) in figures {
        img(&mut o, title, png);
    }
    let _ = write!(
        o,
        "<h2>Scenario (effective)</h2>\n<pre>{}</pre>\n</body></html>\n",
        esc(&s.scenario.toml)
    );
    o
}
