//! Horizontal bar charts (a tornado per panel), drawn and rendered by the
//! same mechanism as the time-series figures ([`crate::outputs::figures`]:
//! the embedded font, the [`Drawing`] trait, PNG and SVG).
//!
//! Each panel lists its bars top to bottom, one row each, the label on the
//! left and the value written beside the bar's end; a bar may carry an
//! interval, drawn as a whisker with end caps. A bar with a non-finite value
//! draws nothing but its label (a gap, or an index without samples).
//! Vertical reference lines (a claim) are drawn dashed when they lie within
//! twice the bars' extent (`figures::within_reach`, the rule of the
//! time-series panels) and otherwise named in the panel ("…: beyond this
//! axis"). One legend for the whole figure runs along its bottom.
//!
//! Verified by the unit tests below (axis extent, rows and labels in the
//! SVG) and by eye (the budget's PNG viewed during development).

use crate::outputs::figures::{self, Drawing, FigureError, FONT, PALETTE};
use plotters::coord::ranged1d::{KeyPointHint, NoDefaultFormatting, ValueFormatter};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::ops::Range;

/// One bar.
#[derive(Clone, Debug)]
pub struct Bar {
    /// Label on the left.
    pub label: String,
    /// Length (≥ 0 is drawn; non-finite: no bar).
    pub value: f64,
    /// An interval [lo, hi], drawn as a whisker.
    pub interval: Option<[f64; 2]>,
    /// Colour index into the palette.
    pub color: usize,
}

impl Bar {
    /// An empty row: a gap between sets of bars.
    pub fn gap() -> Bar {
        Bar {
            label: String::new(),
            value: f64::NAN,
            interval: None,
            color: 0,
        }
    }
}

/// A vertical reference line: value and legend text.
#[derive(Clone, Debug)]
pub struct VLine {
    /// Where.
    pub value: f64,
    /// Its legend entry (the figure's legend) and its note when beyond the axis.
    pub label: String,
}

/// One panel of bars.
#[derive(Clone, Debug)]
pub struct BarPanel {
    /// Caption above the panel.
    pub title: String,
    /// x-axis label with unit.
    pub x_label: String,
    /// Bars, top to bottom.
    pub bars: Vec<Bar>,
    /// Reference lines, drawn dashed red.
    pub vlines: Vec<VLine>,
}

/// One legend entry: text and what it shows.
#[derive(Clone, Debug)]
pub enum LegendEntry {
    /// A filled swatch of a palette colour.
    Swatch(String, usize),
    /// The whisker of an interval.
    Whisker(String),
    /// The dashed reference line.
    Line(String),
}

/// A figure of bar panels.
#[derive(Clone, Debug)]
pub struct BarFigure {
    /// File stem.
    pub stem: String,
    /// Title.
    pub title: String,
    /// Panels, row by row (`columns` per row).
    pub panels: Vec<BarPanel>,
    /// Panels per row.
    pub columns: usize,
    /// The legend along the bottom.
    pub legend: Vec<LegendEntry>,
}

/// Pixels for the labels left of the bars.
const LABEL_AREA: u32 = 240;
/// Height of a panel row of bars, px.
const ROW_PX: u32 = 24;
/// The legend strip, px.
const LEGEND_PX: u32 = 34;
/// Colour of reference lines.
const LINE_COLOR: RGBColor = PALETTE[1];

impl Drawing for BarFigure {
    fn stem(&self) -> &str {
        &self.stem
    }

    fn title(&self) -> &str {
        &self.title
    }

    fn pixel_size(&self) -> (u32, u32) {
        let cols = self.columns.max(1);
        let rows = self.panels.len().div_ceil(cols) as u32;
        let bars = self.panels.iter().map(|p| p.bars.len()).max().unwrap_or(1) as u32;
        (
            800 * cols as u32,
            40 + LEGEND_PX + rows * (90 + ROW_PX * bars),
        )
    }

    fn draw_body<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<(), FigureError> {
        let (w, h) = area.dim_in_pixel();
        let (body, strip) = area.split_vertically(h.saturating_sub(LEGEND_PX));
        let cols = self.columns.max(1);
        let cells = body.split_evenly((self.panels.len().div_ceil(cols), cols));
        for (cell, p) in cells.iter().zip(&self.panels) {
            draw_bar_panel(cell, p)?;
        }
        draw_legend(&strip, &self.legend, w)
    }
}

/// The x axis: 0 to the largest bar or whisker end, and each reference line
/// within reach, with room for the value written beside the longest bar.
fn x_max(p: &BarPanel) -> f64 {
    let data = p
        .bars
        .iter()
        .flat_map(|b| [b.value, b.interval.map_or(f64::NAN, |c| c[1])])
        .filter(|v| v.is_finite())
        .fold(0.0_f64, f64::max);
    let lines = p
        .vlines
        .iter()
        .map(|l| l.value)
        .filter(|&v| v.is_finite() && figures::within_reach(v, 0.0, data))
        .fold(0.0_f64, f64::max);
    // With no bar longer than 0, the lines set the axis.
    let hi = if data > 0.0 {
        data.max(lines)
    } else {
        p.vlines
            .iter()
            .map(|l| l.value)
            .filter(|v| v.is_finite())
            .fold(0.0_f64, f64::max)
    };
    if hi > 0.0 {
        1.28 * hi
    } else {
        1.0
    }
}

/// The label of the row at `y` (rows are numbered from the bottom).
fn row_label(p: &BarPanel, y: f64) -> String {
    let n = p.bars.len();
    let k = y.round();
    if k < 0.0 || k as usize >= n {
        return String::new();
    }
    p.bars[n - 1 - k as usize].label.clone()
}

fn draw_bar_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &BarPanel,
) -> Result<(), FigureError> {
    let n = p.bars.len().max(1);
    let xmax = x_max(p);
    let rows = Rows {
        inner: (-0.6..n as f64 - 0.4).into(),
        ticks: (0..n)
            .map(|k| k as f64)
            .filter(|&y| !row_label(p, y).is_empty())
            .collect(),
    };
    let mut chart = ChartBuilder::on(area)
        .margin(8)
        .caption(p.title.as_str(), (FONT, 15))
        .x_label_area_size(38)
        .y_label_area_size(LABEL_AREA)
        .build_cartesian_2d(0.0..xmax, rows)
        .map_err(FigureError::draw)?;
    chart
        .configure_mesh()
        .disable_y_mesh()
        .x_desc(p.x_label.as_str())
        .label_style((FONT, 12))
        .axis_desc_style((FONT, 13))
        .x_label_formatter(&|v| figures::format_tick(*v, xmax))
        .y_label_formatter(&|v| row_label(p, *v))
        .bold_line_style(RGBColor(225, 225, 225))
        .light_line_style(WHITE)
        .draw()
        .map_err(FigureError::draw)?;
    // The bars, the claim across them, the values on top.
    let row = |k: usize| (n - 1 - k) as f64;
    for (k, b) in p.bars.iter().enumerate() {
        draw_bar(&mut chart, b, row(k))?;
    }
    for l in &p.vlines {
        draw_vline(&mut chart, l, xmax, n)?;
    }
    for (k, b) in p.bars.iter().enumerate() {
        draw_value(&mut chart, b, row(k))?;
    }
    Ok(())
}

/// The rows' axis: row k (from the bottom) at y = k, a tick at each
/// labelled row.
struct Rows {
    inner: RangedCoordf64,
    ticks: Vec<f64>,
}

impl Ranged for Rows {
    type FormatOption = NoDefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.inner.map(value, limit)
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            Vec::new()
        } else {
            self.ticks.clone()
        }
    }

    fn range(&self) -> Range<f64> {
        self.inner.range()
    }
}

impl ValueFormatter<f64> for Rows {}

type BarChart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, Rows>>;

impl Bar {
    /// The interval, when both ends are finite.
    fn whisker(&self) -> Option<[f64; 2]> {
        self.interval
            .filter(|c| c[0].is_finite() && c[1].is_finite())
    }
}

/// One bar at row `y`: the bar and its whisker.
fn draw_bar<DB: DrawingBackend>(
    chart: &mut BarChart<'_, DB>,
    b: &Bar,
    y: f64,
) -> Result<(), FigureError> {
    if !b.value.is_finite() {
        return Ok(());
    }
    let c = PALETTE[b.color % PALETTE.len()];
    chart
        .draw_series(std::iter::once(Rectangle::new(
            [(0.0, y - 0.36), (b.value.max(0.0), y + 0.36)],
            c.filled(),
        )))
        .map_err(FigureError::draw)?;
    if let Some([lo, hi]) = b.whisker() {
        let k = RGBColor(0x20, 0x20, 0x20).stroke_width(1);
        let paths = [
            vec![(lo, y), (hi, y)],
            vec![(lo, y - 0.2), (lo, y + 0.2)],
            vec![(hi, y - 0.2), (hi, y + 0.2)],
        ];
        chart
            .draw_series(paths.into_iter().map(|p| PathElement::new(p, k)))
            .map_err(FigureError::draw)?;
    }
    Ok(())
}

/// A bar's value, written on white right of its end (or its whisker's).
fn draw_value<DB: DrawingBackend>(
    chart: &mut BarChart<'_, DB>,
    b: &Bar,
    y: f64,
) -> Result<(), FigureError> {
    if !b.value.is_finite() {
        return Ok(());
    }
    let end = b.whisker().map_or(b.value, |c| c[1].max(b.value)).max(0.0);
    let text = crate::outputs::sig3(b.value);
    let style = TextStyle::from((FONT, 11).into_font()).pos(Pos::new(HPos::Left, VPos::Center));
    let w = chart
        .plotting_area()
        .estimate_text_size(&text, &style)
        .map_or(0, |s| s.0) as i32;
    chart
        .draw_series(std::iter::once(
            EmptyElement::at((end, y))
                + Rectangle::new([(3, -7), (w + 7, 7)], WHITE.filled())
                + Text::new(text, (5, 0), style),
        ))
        .map_err(FigureError::draw)?;
    Ok(())
}

/// A reference line, or its note when beyond the axis.
fn draw_vline<DB: DrawingBackend>(
    chart: &mut BarChart<'_, DB>,
    l: &VLine,
    xmax: f64,
    n: usize,
) -> Result<(), FigureError> {
    let top = n as f64 - 0.4;
    if (0.0..=xmax).contains(&l.value) {
        return chart
            .draw_series(DashedLineSeries::new(
                [(l.value, -0.6), (l.value, top)],
                7,
                4,
                LINE_COLOR.stroke_width(2),
            ))
            .map(|_| ())
            .map_err(FigureError::draw);
    }
    let style = TextStyle::from((FONT, 12).into_font())
        .pos(Pos::new(HPos::Right, VPos::Top))
        .color(&LINE_COLOR);
    chart
        .draw_series(std::iter::once(Text::new(
            format!("{}: beyond this axis", l.label),
            (xmax, top),
            style,
        )))
        .map(|_| ())
        .map_err(FigureError::draw)
}

impl LegendEntry {
    fn text(&self) -> &str {
        match self {
            LegendEntry::Swatch(t, _) | LegendEntry::Whisker(t) | LegendEntry::Line(t) => t,
        }
    }

    /// Its mark, 22 px wide, at (x, y) (the left end, vertically centred).
    fn mark(&self, x: i32, y: i32) -> Vec<PathElement<(i32, i32)>> {
        let k = RGBColor(0x20, 0x20, 0x20).stroke_width(1);
        match self {
            LegendEntry::Swatch(..) => Vec::new(),
            LegendEntry::Whisker(_) => vec![
                PathElement::new(vec![(x, y), (x + 22, y)], k),
                PathElement::new(vec![(x, y - 5), (x, y + 5)], k),
                PathElement::new(vec![(x + 22, y - 5), (x + 22, y + 5)], k),
            ],
            LegendEntry::Line(_) => (0..3)
                .map(|i| {
                    let a = x + 9 * i;
                    PathElement::new(vec![(a, y), (a + 5, y)], LINE_COLOR.stroke_width(2))
                })
                .collect(),
        }
    }
}

/// The legend: entries side by side, centred along the strip.
fn draw_legend<DB: DrawingBackend>(
    strip: &DrawingArea<DB, Shift>,
    entries: &[LegendEntry],
    width: u32,
) -> Result<(), FigureError> {
    let y = (LEGEND_PX / 2) as i32;
    let style = TextStyle::from((FONT, 13).into_font()).pos(Pos::new(HPos::Left, VPos::Center));
    let widths: Vec<i32> = entries
        .iter()
        .map(|e| {
            let w = strip
                .estimate_text_size(e.text(), &style)
                .map_or(0, |s| s.0);
            28 + w as i32 + 26
        })
        .collect();
    let mut x = ((width as i32 - widths.iter().sum::<i32>()) / 2).max(8);
    for (e, w) in entries.iter().zip(widths) {
        if let LegendEntry::Swatch(_, c) = e {
            let c = PALETTE[c % PALETTE.len()];
            strip
                .draw(&Rectangle::new([(x, y - 6), (x + 22, y + 6)], c.filled()))
                .map_err(FigureError::draw)?;
        }
        for m in e.mark(x, y) {
            strip.draw(&m).map_err(FigureError::draw)?;
        }
        strip
            .draw(&Text::new(e.text(), (x + 28, y), style.clone()))
            .map_err(FigureError::draw)?;
        x += w;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bar(label: &str, value: f64, interval: Option<[f64; 2]>) -> Bar {
        Bar {
            label: label.into(),
            value,
            interval,
            color: 0,
        }
    }

    fn panel(bars: Vec<Bar>, line: f64) -> BarPanel {
        BarPanel {
            title: "t".into(),
            x_label: "x (deg)".into(),
            bars,
            vlines: vec![VLine {
                value: line,
                label: "0.02° claim".into(),
            }],
        }
    }

    /// The axis takes in the longest bar, its whisker and a claim within
    /// reach, but not a distant claim.
    #[test]
    fn the_axis_holds_bars_whiskers_and_a_near_claim() {
        let p = panel(
            vec![bar("a", 0.004, Some([0.003, 0.006])), bar("b", 0.001, None)],
            0.02,
        );
        assert!((x_max(&p) - 1.28 * 0.006).abs() < 1e-15, "{}", x_max(&p));
        let p = panel(vec![bar("a", 0.012, None), Bar::gap()], 0.02);
        assert!((x_max(&p) - 1.28 * 0.02).abs() < 1e-15);
        let p = panel(vec![bar("a", 0.0, None)], 0.02);
        assert!((x_max(&p) - 1.28 * 0.02).abs() < 1e-15);
        let p = panel(vec![bar("a", 0.0, None)], f64::NAN);
        assert_eq!(x_max(&p), 1.0);
    }

    /// Rows are numbered from the bottom: the first bar is the top row.
    #[test]
    fn the_first_bar_is_the_top_row() {
        let p = panel(
            vec![
                bar("top", 2.0, None),
                bar("mid", 1.0, None),
                bar("low", 0.5, None),
            ],
            0.02,
        );
        assert_eq!(row_label(&p, 2.0), "top");
        assert_eq!(row_label(&p, 0.0), "low");
        assert_eq!(row_label(&p, 3.0), "");
    }

    /// The SVG holds every label, the legend and the note of a claim
    /// beyond the axis.
    #[test]
    fn the_svg_names_every_bar_and_the_legend() {
        let f = BarFigure {
            stem: "bars_test".into(),
            title: "test figure".into(),
            panels: vec![
                panel(
                    vec![
                        bar("alpha source", 0.01, Some([0.008, 0.013])),
                        Bar::gap(),
                        bar("beta", 0.002, None),
                    ],
                    0.02,
                ),
                panel(vec![bar("gamma", 1e-5, None)], 0.02),
            ],
            columns: 2,
            legend: vec![
                LegendEntry::Swatch("bias".into(), 0),
                LegendEntry::Whisker("95 % interval".into()),
                LegendEntry::Line("0.02° claim".into()),
            ],
        };
        let dir = std::env::temp_dir().join(format!("nadir-bars-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        figures::render(&f, &dir).unwrap();
        let svg = std::fs::read_to_string(dir.join("bars_test.svg")).unwrap();
        for t in [
            "alpha source",
            "beta",
            "gamma",
            "bias",
            "95 % interval",
            "0.02° claim: beyond this axis",
        ] {
            assert!(svg.contains(t), "`{t}` not in the SVG");
        }
        let png = std::fs::read(dir.join("bars_test.png")).unwrap();
        assert!(png.starts_with(b"\x89PNG\r\n\x1a\n"));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
