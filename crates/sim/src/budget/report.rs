//! The budget's `report.html`: one self-contained page (the style, escaping,
//! number format and embedded PNG of `nadir run`'s report,
//! [`crate::outputs::report`]) with what was run, the statistical
//! interpretation, per axis the budget table (the nominal floor, each
//! group's AKE and APE contribution with its 95 % interval, the handbook's
//! sum, all sources, the margin to the paper's 0.02° claims and the three
//! largest contributors), the figure ([`super::figure`]), every index's
//! all-sources value, the groups' keys and the effective scenario.

use super::{requirement_deg, Budget, Row, AXES, PROBABILITY};
use crate::outputs::report::{esc, img, num, page_head};
use std::fmt::Write;

/// The indices of the per-axis tables.
const TABLE_INDICES: [&str; 2] = ["AKE", "APE"];
/// Axis words.
const AXIS_WORDS: [&str; 3] = ["roll (x)", "pitch (y)", "yaw (z)"];
/// Runs from which the maximum over runs bounds the 99.73 % quantile at
/// 95 % confidence (Wilks: 1 − 0.9973ᴺ ≥ 0.95).
const WILKS_RUNS: usize = 1109;

/// Render the report; `figure_png` is the budget's figure.
pub fn render(b: &Budget, figure_png: &[u8]) -> String {
    let mut o = String::with_capacity(figure_png.len() * 4 / 3 + (64 << 10));
    o.push_str(&page_head("nadir budget report"));
    header(&mut o, b);
    interpretation(&mut o, b);
    o.push_str("<h2>Budget per axis (deg)</h2>\n");
    for (a, axis) in AXES.iter().enumerate() {
        axis_table(&mut o, b, axis, AXIS_WORDS[a]);
    }
    o.push_str("<h2>Figure</h2>\n");
    img(&mut o, &super::figure(b).title, figure_png);
    all_indices(&mut o, b);
    sensitivity_table(&mut o, b);
    ensemble(&mut o, b);
    groups(&mut o, b);
    let _ = write!(
        o,
        "<h2>Scenario (effective)</h2>\n<pre>{}</pre>\n</body></html>\n",
        esc(&b.scenario.toml)
    );
    o
}

fn header(o: &mut String, b: &Budget) {
    let _ = writeln!(
        o,
        "<h1>nadir — error budget report</h1>\n<p>Scenario <code>{}</code> (FNV-1a {}); {} runs per \
         variant, {} runs of all sources, seeds from {}; {} runs in {:.1} s. nadir {}.</p>",
        esc(&b.scenario.source),
        b.scenario.fnv1a64,
        b.runs,
        b.headline_runs,
        b.seed_base,
        b.runs_made,
        b.wall_time_s,
        b.nadir_version
    );
}

fn interpretation(o: &mut String, b: &Budget) {
    let p = 100.0 * PROBABILITY;
    let _ = writeln!(
        o,
        "<h2>Statistical interpretation</h2>\n<ul>\n\
         <li><b>Indices</b> (ECSS-E-ST-60-10C, ESA Pointing Error Engineering Handbook), per axis over \
         the steady-state window, every flight-software cycle: AKE, the absolute knowledge error \
         (the estimation error), and APE, the absolute performance error (the pointing error).</li>\n\
         <li><b>Mixed statistics</b> (time × runs): the samples of all runs pooled, mean μ and \
         standard deviation σ; the index at probability {p:.2} % is |μ| + 3σ.</li>\n\
         <li><b>Contribution</b> of a group: its variant (only that group on) minus the nominal floor \
         (every group off): μ_g = μ − μ_floor, σ_g² = σ² − σ_floor² (0 when negative), shown as \
         |μ_g| + 3σ_g. A group not run changes nothing and contributes 0.</li>\n\
         <li><b>Handbook sum</b>: the floor plus every group, means added and variances added \
         (the signed σ² − σ_floor², so that a group below the floor takes its share off), \
         |μ| + 3σ; beside it the all-sources variant, which shows whether the sources add as the \
         rule assumes.</li>\n\
         <li><b>95 % intervals</b>: bootstrap over runs ({} resamples of whole runs, which keeps the \
         time correlation within a run); a contribution's resamples take run i of the group and of \
         the floor together (the same seed). None below 3 runs (—).</li>\n\
         <li><b>Requirement</b>: the paper's claims per axis, AKE {}° (\"estimation error better \
         than 0.02°\") and APE {}° (\"pointing error of the order of 0.01 to 0.02°\", its upper end); the \
         margin is the claim minus the all-sources index, and minus its interval's upper end.</li>\n\
         <li>{}</li>\n</ul>",
        crate::stats::BOOTSTRAP,
        num_or_dash(requirement_deg("AKE")),
        num_or_dash(requirement_deg("APE")),
        wilks_sentence(b)
    );
}

fn num_or_dash(v: Option<f64>) -> String {
    v.map_or("—".into(), |v| v.to_string())
}

fn wilks_sentence(b: &Budget) -> String {
    if b.headline_runs >= WILKS_RUNS {
        format!(
            "<b>Ensemble</b>: with {} all-sources runs (≥ {WILKS_RUNS}), the largest per-run p99.73 \
             bounds the 99.73 % quantile over as-built spacecraft at 95 % confidence (Wilks); it is \
             the upper bound in the ensemble table below.",
            b.headline_runs
        )
    } else {
        format!(
            "<b>Ensemble</b>: with {} all-sources runs (below {WILKS_RUNS}) there is no \
             distribution-free upper bound of the 99.73 % quantile over as-built spacecraft at 95 % \
             confidence (Wilks); <code>--headline-runs {WILKS_RUNS}</code> gives one. The ensemble \
             table below has the per-run p99.73's mean and maximum.",
            b.headline_runs
        )
    }
}

/// `value [lo, hi]` cells: the value and its interval.
fn value_cells(value: Option<f64>, ci: Option<[f64; 2]>) -> String {
    format!(
        "<td class=\"n\">{}</td><td class=\"n\">{}</td>",
        value.map_or("—".into(), num),
        ci.map_or("—".into(), |c| format!("[{}, {}]", num(c[0]), num(c[1])))
    )
}

/// One row of an axis table: a label and, per index, value and interval.
fn table_row(o: &mut String, label: &str, cells: impl Fn(&str) -> String) {
    let _ = write!(o, "<tr><td>{label}</td>");
    for index in TABLE_INDICES {
        o.push_str(&cells(index));
    }
    o.push_str("</tr>\n");
}

fn axis_table(o: &mut String, b: &Budget, axis: &str, words: &str) {
    let _ = write!(
        o,
        "<h3>{words}</h3>\n<table><tr><th>source</th><th>AKE 99.73 %</th><th>AKE 95 % interval</th>\
         <th>APE 99.73 %</th><th>APE 95 % interval</th></tr>\n"
    );
    let mixed = |variant: &'static str| {
        move |index: &str| {
            let r = b.row(variant, index, axis);
            value_cells(
                r.map(|r| r.mixed.index_9973),
                r.and_then(|r| r.mixed.index_9973_ci95),
            )
        }
    };
    table_row(o, "nominal floor", mixed("nominal"));
    for g in &b.groups {
        let label = format!(
            "{} (<code>{}</code>, {}){}",
            esc(g.name),
            g.id,
            g.class,
            if g.run {
                ""
            } else {
                ": not run, contributes 0"
            }
        );
        table_row(o, &label, |index| {
            let r = b.row(g.id, index, axis);
            value_cells(
                r.and_then(|r| r.contribution).map(|c| c[2]),
                r.and_then(|r| r.contribution_ci95),
            )
        });
    }
    table_row(o, "handbook sum", mixed("sum_of_groups"));
    table_row(o, "<b>all sources</b>", mixed("all_sources"));
    let label = format!(
        "margin: {} − all sources (the index; its interval's upper end)",
        super::claims_words()
    );
    table_row(o, &label, |index| {
        margin_cells(b.row("all_sources", index, axis), requirement_deg(index))
    });
    table_row(o, "three largest contributors", |index| {
        format!("<td colspan=\"2\">{}</td>", top_three(b, index, axis))
    });
    o.push_str("</table>\n");
}

/// The claim minus the all-sources index (pass: above 0), and the claim
/// minus its interval's upper end.
fn margin_cells(all: Option<&Row>, claim: Option<f64>) -> String {
    let (Some(all), Some(claim)) = (all, claim) else {
        return "<td>—</td><td>—</td>".into();
    };
    let m = claim - all.mixed.index_9973;
    let class = if m > 0.0 { "pass" } else { "fail" };
    let upper = all
        .mixed
        .index_9973_ci95
        .map_or("—".into(), |c| num(claim - c[1]));
    format!(
        "<td class=\"n {class}\">{}</td><td class=\"n\">{upper}</td>",
        num(m)
    )
}

fn top_three(b: &Budget, index: &str, axis: &str) -> String {
    let top: Vec<String> = b
        .top_contributors(index, axis, 3)
        .iter()
        .filter_map(|r| {
            r.contribution
                .map(|c| format!("<code>{}</code> {}", r.variant, num(c[2])))
        })
        .collect();
    if top.is_empty() {
        "— (no group contributes)".into()
    } else {
        top.join(", ")
    }
}

/// Every index (RPE and PDE too): all sources with its interval, the sum,
/// the three largest contributors.
fn all_indices(o: &mut String, b: &Budget) {
    o.push_str(
        "<h2>Every index, all sources (deg)</h2>\n<table><tr><th>index</th><th>meaning</th>\
         <th>axis</th><th>all sources 99.73 %</th><th>95 % interval</th><th>handbook sum</th>\
         <th>three largest contributors</th></tr>\n",
    );
    for ix in &b.indices {
        for axis in AXES {
            let Some(all) = b.row("all_sources", &ix.id, axis) else {
                continue;
            };
            let sum = b.row("sum_of_groups", &ix.id, axis);
            let _ = writeln!(
                o,
                "<tr><td>{}</td><td>{}</td><td>{axis}</td>{}<td class=\"n\">{}</td><td>{}</td></tr>",
                esc(&ix.id),
                esc(&ix.meaning),
                value_cells(Some(all.mixed.index_9973), all.mixed.index_9973_ci95),
                sum.map_or("—".into(), |s| num(s.mixed.index_9973)),
                top_three(b, &ix.id, axis)
            );
        }
    }
    o.push_str("</table>\n");
}

/// Where a better source pays: each group's elasticity ∂ln I/∂ln k of AKE
/// and APE per axis, the groups with the largest first.
fn sensitivity_table(o: &mut String, b: &Budget) {
    let mut groups: Vec<(&str, f64)> = Vec::new();
    for s in b
        .sensitivities
        .iter()
        .filter(|s| TABLE_INDICES.contains(&s.index.as_str()))
    {
        match groups.iter_mut().find(|g| g.0 == s.group) {
            Some(g) => g.1 = g.1.max(s.elasticity),
            None => groups.push((&s.group, s.elasticity)),
        }
    }
    if groups.is_empty() {
        return;
    }
    groups.sort_by(|a, b| b.1.total_cmp(&a.1));
    let _ = write!(
        o,
        "<h2>Where a better source pays</h2>
<p>Elasticity ∂ln I/∂ln k of each index I to the          size k of a group's errors above the floor (its means scaled by k, its variance by k²),          from the handbook's sum: ∂I/∂ln k = sgn(μ) μ_g + 3σ_g²/σ. A group 10 % smaller lowers          the index by about 10 × elasticity %. {}</p>
<table><tr><th>group</th>",
        if b.method == "lincov" {
            "Exact to first order for LinCov's linear model."
        } else {
            "From the sampled rows: an estimate."
        }
    );
    for ix in TABLE_INDICES {
        for w in AXIS_WORDS {
            let _ = write!(o, "<th>{ix} {w}</th>");
        }
    }
    o.push_str(
        "</tr>
",
    );
    for (g, _) in groups {
        let _ = write!(o, "<tr><td>{}</td>", esc(g));
        for ix in TABLE_INDICES {
            for axis in AXES {
                let e = b
                    .sensitivities
                    .iter()
                    .find(|s| s.group == g && s.index == ix && s.axis == axis)
                    .map(|s| s.elasticity);
                let _ = write!(
                    o,
                    "<td class=\"n\">{}</td>",
                    e.map_or("—".into(), |v| format!("{v:.3}"))
                );
            }
        }
        o.push_str(
            "</tr>
",
        );
    }
    o.push_str(
        "</table>
",
    );
}

/// The all-sources ensemble of AKE and APE: the per-run p99.73 over runs.
fn ensemble(o: &mut String, b: &Budget) {
    o.push_str(
        "<h2>Ensemble over all-sources runs (deg)</h2>\n<table><tr><th>index</th><th>axis</th>\
         <th>mean of per-run p99.73</th><th>max</th><th>lower 95 % bound of the 99.73 % quantile</th>\
         <th>upper 95 % bound (Wilks)</th></tr>\n",
    );
    for index in TABLE_INDICES {
        for axis in AXES {
            let Some(m) = b.row("all_sources", index, axis).map(|r| &r.mixed) else {
                continue;
            };
            let bound = |i: usize| m.ensemble_q9973_bounds95.and_then(|c| c[i]);
            let _ = writeln!(
                o,
                "<tr><td>{index}</td><td>{axis}</td><td class=\"n\">{}</td><td class=\"n\">{}</td>\
                 <td class=\"n\">{}</td><td class=\"n\">{}</td></tr>",
                m.ensemble_p9973_mean.map_or("—".into(), num),
                m.ensemble_p9973_max.map_or("—".into(), num),
                bound(0).map_or("—".into(), num),
                bound(1).map_or(format!("— (needs {WILKS_RUNS} runs)"), num)
            );
        }
    }
    o.push_str("</table>\n");
}

fn groups(o: &mut String, b: &Budget) {
    o.push_str(
        "<h2>Source groups</h2>\n<table><tr><th>id</th><th>group</th><th>class</th>\
         <th>keys differing from nominal</th><th>dispersed keys</th><th>run</th></tr>\n",
    );
    let list = |v: &[String]| {
        if v.is_empty() {
            "—".to_string()
        } else {
            v.iter()
                .map(|k| format!("<code>{}</code>", esc(k)))
                .collect::<Vec<_>>()
                .join(", ")
        }
    };
    for g in &b.groups {
        let _ = writeln!(
            o,
            "<tr><td><code>{}</code></td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            g.id,
            esc(g.name),
            g.class,
            list(&g.keys_differing),
            list(&g.dispersed),
            if g.run { "yes" } else { "no (contributes 0)" }
        );
    }
    let _ = writeln!(
        o,
        "</table>\n<p>Dispersed keys in no group (drawn in every variant): {}.</p>",
        list(&b.ungrouped_dispersions)
    );
}

#[cfg(test)]
mod tests {
    use super::super::sample;
    use super::*;

    fn row_of<'a>(html: &'a str, label: &str) -> &'a str {
        let at = html.find(label).unwrap_or_else(|| panic!("no `{label}`"));
        let end = at + html[at..].find("</tr>").unwrap();
        &html[at..end]
    }

    /// The per-axis table: floor, each group with its interval, sum, all
    /// sources, the margin to 0.02° (0.006, a pass; 0.0032 at the upper
    /// end) and the three largest contributors in order; the figure
    /// embedded.
    #[test]
    fn the_table_holds_every_row_and_the_margin() {
        let html = render(&sample::budget(3), b"\x89PNG fake");
        let roll = &html
            [html.find("<h3>roll (x)</h3>").unwrap()..html.find("<h3>pitch (y)</h3>").unwrap()];
        assert!(row_of(roll, "nominal floor").contains("0.00300"));
        let g = row_of(roll, "earth-sensor mounting and bias");
        assert!(
            g.contains("0.01200") && g.contains("[0.00960, 0.01560]"),
            "{g}"
        );
        assert!(row_of(roll, "disturbance torques").contains("not run"));
        assert!(row_of(roll, "handbook sum").contains("0.01350"));
        assert!(row_of(roll, "all sources").contains("[0.01260, 0.01680]"));
        let m = row_of(roll, "margin:");
        assert!(m.contains("the paper's 0.02° claim"), "{m}");
        assert!(
            m.contains("\"n pass\">0.00600") && m.contains("0.00320"),
            "{m}"
        );
        let top = row_of(roll, "three largest contributors");
        let (a, b, c) = (
            top.find("es_mount_bias").unwrap(),
            top.find("es_harmonics").unwrap(),
            top.find("gyro_noise_drift").unwrap(),
        );
        assert!(a < b && b < c, "{top}");
        assert!(html.contains("data:image/png;base64,iVBORyBmYWtl"));
        assert!(html.contains("99.73 %") && html.contains("bootstrap"));
    }

    /// The Wilks statement follows the headline runs.
    #[test]
    fn the_wilks_bound_is_stated_only_from_1109_runs() {
        let few = render(&sample::budget(3), b"");
        assert!(few.contains("no distribution-free upper bound"));
        let many = render(&sample::budget(1109), b"");
        assert!(many
            .contains("bounds the 99.73 % quantile over as-built spacecraft at 95 % confidence"));
        assert!(!many.contains("no distribution-free upper bound"));
    }
}
