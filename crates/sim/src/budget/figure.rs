//! The budget's figure (`figures/budget_ake_ape.png`, `.svg`): per axis (a
//! row of panels) and per index (AKE, APE: the columns), a tornado of each
//! source group's contribution |μ_g| + 3σ_g at 99.73 %, largest on top,
//! coloured by the handbook's error class, with its 95 % paired bootstrap
//! interval as a whisker where there is one (3 runs or more); below them
//! the nominal floor, the handbook's sum and the all-sources variant (with
//! their intervals), and the paper's 0.02° claim as a dashed line
//! ([`super::requirement_deg`]). Drawn by [`crate::outputs::bars`].

use super::{requirement_deg, Budget, Row, AXES};
use crate::outputs::bars::{Bar, BarFigure, BarPanel, LegendEntry, VLine};

/// Palette colours (`crate::outputs::figures`' palette).
const BIAS: usize = 0;
const RANDOM: usize = 2;
const PERIODIC: usize = 4;
const FLOOR: usize = 5;
const SUM: usize = 3;
const ALL: usize = 6;

/// The indices drawn, with their words.
const INDICES: [(&str, &str); 2] = [
    ("AKE", "absolute knowledge error"),
    ("APE", "absolute performance error"),
];

/// Axis words for the captions.
const AXIS_WORDS: [&str; 3] = ["roll (x)", "pitch (y)", "yaw (z)"];

fn class_color(class: &str) -> usize {
    match class {
        "bias" => BIAS,
        "random" => RANDOM,
        "periodic" => PERIODIC,
        _ => FLOOR,
    }
}

/// The budget's figure.
pub fn figure(b: &Budget) -> BarFigure {
    let mut panels = Vec::new();
    for (a, axis) in AXES.iter().enumerate() {
        for (index, words) in INDICES {
            panels.push(panel(
                b,
                index,
                axis,
                &format!("{}: {index}, {words}", AXIS_WORDS[a]),
            ));
        }
    }
    BarFigure {
        stem: "budget_ake_ape".into(),
        title: format!(
            "nadir budget — contributions to AKE and APE at 99.73 % (|μ| + 3σ, mixed statistics; {} runs per group)",
            b.runs
        ),
        panels,
        columns: INDICES.len(),
        legend: legend(),
    }
}

fn legend() -> Vec<LegendEntry> {
    vec![
        LegendEntry::Swatch("bias".into(), BIAS),
        LegendEntry::Swatch("random".into(), RANDOM),
        LegendEntry::Swatch("periodic".into(), PERIODIC),
        LegendEntry::Swatch("nominal floor".into(), FLOOR),
        LegendEntry::Swatch("handbook sum".into(), SUM),
        LegendEntry::Swatch("all sources".into(), ALL),
        LegendEntry::Whisker("95 % bootstrap interval".into()),
        LegendEntry::Line(super::claims_words()),
    ]
}

/// One panel: the groups, largest on top, a gap, then floor, sum and all
/// sources.
fn panel(b: &Budget, index: &str, axis: &str, title: &str) -> BarPanel {
    let mut bars: Vec<Bar> = b
        .contributors(index, axis)
        .into_iter()
        .map(|r| group_bar(b, r))
        .collect();
    bars.push(Bar::gap());
    let reference = |variant: &str, label: &str, color: usize| {
        let r = b.row(variant, index, axis);
        Bar {
            label: label.into(),
            value: r.map_or(f64::NAN, |r| r.mixed.index_9973),
            interval: r.and_then(|r| r.mixed.index_9973_ci95),
            color,
        }
    };
    bars.push(reference("nominal", "nominal floor", FLOOR));
    bars.push(reference("sum_of_groups", "handbook sum", SUM));
    bars.push(reference("all_sources", "all sources", ALL));
    BarPanel {
        title: title.into(),
        x_label: format!("{index} at 99.73 % (deg)"),
        bars,
        vlines: requirement_deg(index)
            .map(|v| VLine {
                value: v,
                label: format!("{v}° claim"),
            })
            .into_iter()
            .collect(),
    }
}

fn group_bar(b: &Budget, r: &Row) -> Bar {
    let g = b.group(&r.variant);
    let name = g.map_or(r.variant.as_str(), |g| g.name);
    let run = g.is_none_or(|g| g.run);
    Bar {
        label: if run {
            name.to_string()
        } else {
            format!("{name} (not run)")
        },
        value: r.contribution.map_or(f64::NAN, |c| c[2]),
        interval: r.contribution_ci95,
        color: class_color(&r.class),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Six panels (three axes × AKE, APE); in each, the groups largest
    /// first with their intervals, a gap, then floor, sum and all sources,
    /// and the claim line at 0.02°.
    #[test]
    fn each_panel_is_a_tornado_of_the_groups_over_the_references() {
        let f = figure(&super::super::sample::budget(3));
        assert_eq!(f.panels.len(), 6);
        assert_eq!(f.columns, 2);
        assert!(
            f.panels[3].title.starts_with("pitch (y): APE"),
            "{}",
            f.panels[3].title
        );
        let p = &f.panels[0];
        let labels: Vec<&str> = p.bars.iter().map(|b| b.label.as_str()).collect();
        assert_eq!(
            labels[..3],
            [
                "earth-sensor mounting and bias",
                "earth-sensor systematic harmonics",
                "gyro noise and drift"
            ]
        );
        assert!(labels[3].ends_with("(not run)"), "{labels:?}");
        assert_eq!(
            labels[labels.len() - 4..],
            ["", "nominal floor", "handbook sum", "all sources"]
        );
        let values: Vec<f64> = p.bars[..10].iter().map(|b| b.value).collect();
        assert!(values.windows(2).all(|w| w[0] >= w[1]), "{values:?}");
        assert_eq!(p.bars[0].interval, Some([0.8 * 0.012, 1.3 * 0.012]));
        assert_eq!(p.bars[0].color, BIAS);
        assert_eq!(p.bars[2].color, RANDOM);
        let all = p.bars.last().unwrap();
        assert_eq!(
            (all.value, all.interval),
            (0.014, Some([0.9 * 0.014, 1.2 * 0.014]))
        );
        assert_eq!(p.vlines.len(), 1);
        assert_eq!(p.vlines[0].value, 0.02);
    }
}
