//! The paper's Figures 5–11 redrawn from a run's time series, as PNG and SVG,
//! and, when a disturbance torque is on, a figure of the external torques and
//! wheel momenta (`fig_torques`).
//!
//! Each figure is a stack of panels (one per axis or quantity) sharing the
//! time axis; titles read "Paper Fig. N — …", axes carry units. Each
//! y axis is scaled to its data; a claim's reference line (dashed grey) is
//! drawn when it lies within twice the data's extent, and otherwise named
//! in the legend ("±0.05 deg/h claim: beyond this axis"), so a signal far
//! below its claim is still visible. Text uses
//! DejaVu Sans embedded from `assets/fonts/` (registered with plotters'
//! `register_font`, no system font library). Every figure is rendered
//! through the [`Drawing`] trait ([`render`], [`render_png`],
//! [`render_svg`]): these panels ([`Figure`]) and the horizontal bar charts
//! of [`crate::outputs::bars`] (the budget's figure). The data are the time-series
//! rows (`output.interval_s`), so short spikes between rows are not drawn;
//! the metrics in `summary.json` use every flight-software cycle.
//!
//! ## Decimation
//! The figures are drawn from a [`Decimated`] copy of the rows, filled as
//! the run streams them, so their memory does not grow with the run's
//! duration: with `n` = the rows the run will log (`duration / interval + 1`),
//! every k-th row is kept (rows 0, k, 2k, …), k = ⌈n / [`MAX_FIGURE_ROWS`]⌉,
//! so at most 20,000 rows (~11.7 MB) are held. The default 15-orbit run
//! logs 9,122 rows: k = 1, every row, the same figures as from the whole
//! series. 150 orbits: k = 5 (a row every 50 s), 18,243 rows. Were more rows
//! to come than announced, k doubles and the kept rows are thinned to every
//! other one (the bound holds whatever the count). The kept rows are point
//! samples like the others (no min/max envelope), so a peak lasting less
//! than k rows may be missed; the CSV/Parquet file has every row.
//!
//! Verified by the unit tests below (k = 1 for the default run's count,
//! bounded rows for a long run and for more rows than announced), by
//! `crates/sim/tests/streaming.rs` (figures from the decimated copy of a
//! short run equal those from the recorded series), by the end-to-end tests
//! (files exist, non-empty PNG signature) and by eye (PNG viewed during
//! development).

use crate::outputs::{Col, RecordSink, Row, TimeSeries};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

static FONT_BYTES: &[u8] = include_bytes!("../../../../assets/fonts/DejaVuSans.ttf");
static REGISTER: Once = Once::new();
/// The font family every figure's text uses (DejaVu Sans, registered by
/// the render functions).
pub(crate) const FONT: &str = "sans-serif";

fn register_font() {
    REGISTER.call_once(|| {
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES);
        let _ = plotters::style::register_font("dejavu-sans", FontStyle::Normal, FONT_BYTES);
    });
}

/// A figure could not be drawn or written: the file (when known) and the
/// drawing backend's message.
#[derive(Debug, thiserror::Error)]
#[error("figure{}: {message}", path.as_ref().map_or(String::new(), |p| format!(" `{p}`")))]
pub struct FigureError {
    /// The file being written.
    pub path: Option<String>,
    /// What failed.
    pub message: String,
}

impl FigureError {
    /// A drawing backend's error.
    pub(crate) fn draw(e: impl std::fmt::Display) -> FigureError {
        FigureError {
            path: None,
            message: e.to_string(),
        }
    }

    fn at(self, path: &Path) -> FigureError {
        FigureError {
            path: Some(path.display().to_string()),
            ..self
        }
    }
}

/// One line on a panel.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// Colour index into the palette.
    pub color: usize,
    /// Samples (t_s, y); non-finite y are skipped.
    pub points: Vec<(f64, f64)>,
}

/// One panel (a y quantity).
#[derive(Clone, Debug)]
pub struct Panel {
    /// y-axis label with unit.
    pub y_label: String,
    /// Lines.
    pub series: Vec<Series>,
    /// Horizontal reference lines (value, legend), drawn dashed-grey.
    pub hlines: Vec<(f64, String)>,
}

/// A whole figure.
#[derive(Clone, Debug)]
pub struct Figure {
    /// File stem, e.g. `fig05_attitude_drift`.
    pub stem: String,
    /// Title ("Paper Fig. N — …").
    pub title: String,
    /// x-axis label with unit.
    pub x_label: String,
    /// Panels, top to bottom (`columns` per row).
    pub panels: Vec<Panel>,
    /// Panels per row.
    pub columns: usize,
}

/// The figures' colours: blue, red, green, orange, purple, grey, dark grey
/// (a `color` index is taken modulo its length).
pub(crate) const PALETTE: [RGBColor; 7] = [
    RGBColor(0x1f, 0x77, 0xb4),
    RGBColor(0xd6, 0x27, 0x28),
    RGBColor(0x2c, 0xa0, 0x2c),
    RGBColor(0xff, 0x7f, 0x0e),
    RGBColor(0x94, 0x67, 0xbd),
    RGBColor(0x9a, 0x9a, 0x9a),
    RGBColor(0x40, 0x40, 0x40),
];

/// Whether a reference line at `v` is drawn on an axis holding data within
/// [lo, hi]: when it lies within twice the data's extent, so that a small
/// signal is never flattened against a distant claim line (the line is then
/// named in the legend instead).
pub(crate) fn within_reach(v: f64, lo: f64, hi: f64) -> bool {
    v.abs() <= 2.0 * lo.abs().max(hi.abs()).max(hi - lo)
}

fn y_range(p: &Panel) -> (f64, f64) {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for s in &p.series {
        for &(_, y) in &s.points {
            if y.is_finite() {
                lo = lo.min(y);
                hi = hi.max(y);
            }
        }
    }
    // The axis follows the data; a reference line (a claim) widens it only
    // when it lies within twice the data's extent, so a small signal is
    // never flattened against a distant claim line (the line is then named
    // in the legend instead, see `draw_panel`).
    if lo.is_finite() && hi.is_finite() {
        let (data_lo, data_hi) = (lo, hi);
        for (v, _) in &p.hlines {
            if within_reach(*v, data_lo, data_hi) {
                lo = lo.min(*v);
                hi = hi.max(*v);
            }
        }
    } else {
        for (v, _) in &p.hlines {
            lo = lo.min(*v);
            hi = hi.max(*v);
        }
    }
    if !lo.is_finite() || !hi.is_finite() {
        return (-1.0, 1.0);
    }
    let span = hi - lo;
    let pad = if span > 0.0 {
        0.06 * span
    } else {
        (hi.abs() * 0.1).max(1e-12)
    };
    (lo - pad, hi + pad)
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &Panel,
    x: (f64, f64),
    x_label: &str,
) -> Result<(), FigureError> {
    let (ylo, yhi) = y_range(p);
    let mut chart = ChartBuilder::on(area)
        .margin(8)
        .x_label_area_size(38)
        .y_label_area_size(78)
        .build_cartesian_2d(x.0..x.1, ylo..yhi)
        .map_err(FigureError::draw)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(p.y_label.as_str())
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 14))
        .y_label_formatter(&|v| format_tick(*v, yhi - ylo))
        .x_label_formatter(&|v| format!("{v:.0}"))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(FigureError::draw)?;
    let grey = RGBColor(120, 120, 120);
    for (v, label) in &p.hlines {
        let v = *v;
        if !(ylo..=yhi).contains(&v) {
            // Off the axis: named in the legend, not drawn.
            if !label.is_empty() {
                chart
                    .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
                    .map_err(FigureError::draw)?
                    .label(format!("{label}: beyond this axis"))
                    .legend(move |(a, b)| {
                        PathElement::new(vec![(a, b), (a + 18, b)], grey.mix(0.4))
                    });
            }
            continue;
        }
        let anno = chart
            .draw_series(DashedLineSeries::new(
                [(x.0, v), (x.1, v)],
                6,
                4,
                grey.stroke_width(1),
            ))
            .map_err(FigureError::draw)?;
        if !label.is_empty() {
            anno.label(label.as_str())
                .legend(move |(a, b)| PathElement::new(vec![(a, b), (a + 18, b)], grey));
        }
    }
    for s in &p.series {
        let c = PALETTE[s.color % PALETTE.len()];
        let anno = chart
            .draw_series(LineSeries::new(
                s.points.iter().copied().filter(|(_, y)| y.is_finite()),
                c.stroke_width(1),
            ))
            .map_err(FigureError::draw)?;
        if !s.label.is_empty() {
            anno.label(s.label.as_str()).legend(move |(a, b)| {
                PathElement::new(vec![(a, b), (a + 18, b)], c.stroke_width(2))
            });
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font((FONT, 12))
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(180, 180, 180))
        .draw()
        .map_err(FigureError::draw)?;
    Ok(())
}

/// A tick label on an axis spanning `span`.
pub(crate) fn format_tick(v: f64, span: f64) -> String {
    if v.abs() < 1e-9 * span.abs().max(1e-300) {
        return "0".into();
    }
    let s = span.abs();
    if !(1e-3..1e5).contains(&s) {
        format!("{v:.2e}")
    } else if s >= 10.0 {
        format!("{v:.1}")
    } else {
        let digits = (1.0 - s.log10().floor()).clamp(0.0, 6.0) as usize;
        let out = format!("{v:.digits$}");
        if out
            .trim_start_matches('-')
            .chars()
            .all(|c| c == '0' || c == '.')
        {
            "0".into()
        } else {
            out
        }
    }
}

/// What [`render`], [`render_png`] and [`render_svg`] draw: a figure of
/// time-series panels ([`Figure`]) or of horizontal bars
/// ([`crate::outputs::bars::BarFigure`]). One mechanism for every figure:
/// the embedded font, a white page, the title, the panels, the backends.
pub trait Drawing {
    /// File stem (`fig05_attitude_drift`).
    fn stem(&self) -> &str;
    /// The title above the panels.
    fn title(&self) -> &str;
    /// Pixel size (width, height).
    fn pixel_size(&self) -> (u32, u32);
    /// Draw the panels into `area` (the page below the title).
    fn draw_body<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<(), FigureError>;
}

impl Drawing for Figure {
    fn stem(&self) -> &str {
        &self.stem
    }

    fn title(&self) -> &str {
        &self.title
    }

    fn pixel_size(&self) -> (u32, u32) {
        let cols = self.columns.max(1) as u32;
        let rows = self.panels.len().div_ceil(self.columns.max(1)) as u32;
        (if cols > 1 { 1400 } else { 1100 }, 60 + 260 * rows)
    }

    fn draw_body<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<(), FigureError> {
        let cols = self.columns.max(1);
        let rows = self.panels.len().div_ceil(cols);
        let cells = area.split_evenly((rows, cols));
        let (mut x0, mut x1) = (f64::INFINITY, f64::NEG_INFINITY);
        for p in &self.panels {
            for s in &p.series {
                if let (Some(a), Some(b)) = (s.points.first(), s.points.last()) {
                    x0 = x0.min(a.0);
                    x1 = x1.max(b.0);
                }
            }
        }
        if !(x0.is_finite() && x1 > x0) {
            x0 = 0.0;
            x1 = 1.0;
        }
        for (cell, p) in cells.iter().zip(&self.panels) {
            draw_panel(cell, p, (x0, x1), &self.x_label)?;
        }
        Ok(())
    }
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    f: &impl Drawing,
) -> Result<(), FigureError> {
    root.fill(&WHITE).map_err(FigureError::draw)?;
    let area = root
        .titled(f.title(), (FONT, 20))
        .map_err(FigureError::draw)?;
    f.draw_body(&area)?;
    root.present().map_err(FigureError::draw)?;
    Ok(())
}

/// Render `f` to `<dir>/<stem>.png` and `<dir>/<stem>.svg`.
pub fn render(f: &impl Drawing, dir: &Path) -> Result<(), FigureError> {
    render_png(f, &dir.join(format!("{}.png", f.stem())))?;
    render_svg(f, &dir.join(format!("{}.svg", f.stem())))
}

/// Render `f` as a PNG file at `path` (its name must end in `.png`; one
/// RGB bitmap of the figure's size, ~5 MB, alive only during the call).
pub fn render_png(f: &impl Drawing, path: &Path) -> Result<(), FigureError> {
    register_font();
    draw(
        BitMapBackend::new(path, f.pixel_size()).into_drawing_area(),
        f,
    )
    .map_err(|e| e.at(path))
}

/// Render `f` as an SVG file at `path`.
pub fn render_svg(f: &impl Drawing, path: &Path) -> Result<(), FigureError> {
    register_font();
    draw(SVGBackend::new(path, f.pixel_size()).into_drawing_area(), f).map_err(|e| e.at(path))
}

/// The figures keep at most this many rows ([`Decimated`]).
pub const MAX_FIGURE_ROWS: usize = 20_000;

/// The rows the figures are drawn from: every k-th row of the run, at most
/// `max_rows` of them (module doc, "Decimation"), in storage allocated up
/// front. A [`RecordSink`] (events ignored).
#[derive(Clone, Debug)]
pub struct Decimated {
    ts: TimeSeries,
    /// k: rows 0, k, 2k, … are kept.
    stride: usize,
    /// Rows offered so far.
    seen: usize,
    /// Rows held at most.
    cap: usize,
}

impl Decimated {
    /// For a run that will log `expected_rows` rows, at most
    /// [`MAX_FIGURE_ROWS`] kept.
    pub fn new(expected_rows: usize, n_wheels: usize) -> Self {
        Self::with_max_rows(expected_rows, n_wheels, MAX_FIGURE_ROWS)
    }

    /// The same with at most `max_rows` (≥ 2) rows kept.
    pub fn with_max_rows(expected_rows: usize, n_wheels: usize, max_rows: usize) -> Self {
        let max_rows = max_rows.max(2);
        let stride = expected_rows.div_ceil(max_rows).max(1);
        let cap = expected_rows.div_ceil(stride).clamp(2, max_rows);
        Decimated {
            ts: TimeSeries::with_capacity(cap, n_wheels),
            stride,
            seen: 0,
            cap,
        }
    }

    /// The current k.
    pub fn stride(&self) -> usize {
        self.stride
    }

    /// The kept rows.
    pub fn timeseries(&self) -> &TimeSeries {
        &self.ts
    }

    /// The kept rows, by value.
    pub fn into_timeseries(self) -> TimeSeries {
        self.ts
    }

    /// Full and another row due: keep every other row, double k.
    fn thin(&mut self) {
        let mut j = 0;
        self.ts.rows.retain(|_| {
            j += 1;
            j % 2 == 1
        });
        self.stride *= 2;
    }
}

impl RecordSink for Decimated {
    fn row(&mut self, row: &Row) -> std::io::Result<()> {
        if self.seen.is_multiple_of(self.stride) && self.ts.rows.len() == self.cap {
            self.thin();
        }
        if self.seen.is_multiple_of(self.stride) {
            self.ts.rows.push(*row);
        }
        self.seen += 1;
        Ok(())
    }
}

/// Context numbers the figures need.
#[derive(Clone, Copy, Debug)]
pub struct FigureContext {
    /// Steady-state window start, s.
    pub steady_state_start_s: f64,
    /// Filter in the loop after, s.
    pub filter_in_loop_after_s: f64,
    /// Nominal orbit rate ω0, rad/s.
    pub omega0_rad_s: f64,
}

fn series(
    ts: &TimeSeries,
    c: Col,
    t_min: f64,
    scale: f64,
    offset: f64,
    label: &str,
    color: usize,
) -> Series {
    let t = Col::T as usize;
    Series {
        label: label.to_string(),
        color,
        points: ts
            .rows
            .iter()
            .filter(|r| r[t] >= t_min)
            .map(|r| (r[t], r[c as usize] * scale + offset))
            .collect(),
    }
}

fn band(v: f64, label: &str) -> Vec<(f64, String)> {
    vec![(v, label.to_string()), (-v, String::new())]
}

/// The paper's Figures 5–11 from the time series.
pub fn paper_figures(ts: &TimeSeries, ctx: &FigureContext) -> Vec<Figure> {
    let mut out = vec![
        fig05(ts, ctx),
        fig06(ts),
        fig07(ts, ctx),
        fig08(ts, ctx),
        fig09(ts, ctx),
        fig10(ts, ctx),
        fig11(ts, ctx),
    ];
    out.extend(fig_torques(ts));
    out
}

const X_LABEL: &str = "time since epoch (s)";
const AXES: [&str; 3] = ["roll", "pitch", "yaw"];
const XYZ: [&str; 3] = ["x (roll)", "y (pitch)", "z (yaw)"];

/// A figure of one column.
fn figure(stem: &str, title: String, panels: Vec<Panel>) -> Figure {
    Figure {
        stem: stem.into(),
        title,
        x_label: X_LABEL.into(),
        panels,
        columns: 1,
    }
}

/// Fig. 5: attitude and drift estimates vs truth.
fn fig05(ts: &TimeSeries, ctx: &FigureContext) -> Figure {
    let att = [
        (Col::ROLL_TRUE, Col::ROLL_EST),
        (Col::PITCH_TRUE, Col::PITCH_EST),
        (Col::YAW_TRUE, Col::YAW_EST),
    ];
    let dr = [
        (Col::DRIFT_TRUE_X, Col::DRIFT_EST_X),
        (Col::DRIFT_TRUE_Y, Col::DRIFT_EST_Y),
        (Col::DRIFT_TRUE_Z, Col::DRIFT_EST_Z),
    ];
    let mut panels = Vec::new();
    for i in 0..3 {
        panels.push(Panel {
            y_label: format!("{} (deg)", AXES[i]),
            series: vec![
                series(ts, att[i].0, 0.0, 1.0, 0.0, "true", 0),
                series(ts, att[i].1, 0.0, 1.0, 0.0, "estimate", 1),
            ],
            hlines: vec![],
        });
        panels.push(Panel {
            y_label: format!("drift {} (deg/h)", XYZ[i]),
            series: vec![
                series(ts, dr[i].0, 0.0, 1.0, 0.0, "true", 0),
                series(ts, dr[i].1, 0.0, 1.0, 0.0, "estimate", 1),
            ],
            hlines: vec![],
        });
    }
    let fil = ctx.filter_in_loop_after_s;
    Figure {
        columns: 2,
        ..figure(
            "fig05_attitude_drift",
            format!("Paper Fig. 5 — attitude and gyro-drift estimates vs truth (filter in loop from {fil:.0} s)"),
            panels,
        )
    }
}

/// Fig. 6: ω0E and the earth sensor's systematic errors.
fn fig06(ts: &TimeSeries) -> Figure {
    let d = crate::DEG;
    let pair = |label: &str, t: Col, e: Col| Panel {
        y_label: label.into(),
        series: vec![
            series(ts, t, 0.0, 1.0, 0.0, "true", 0),
            series(ts, e, 0.0, 1.0, 0.0, "estimate", 1),
        ],
        hlines: vec![],
    };
    figure(
        "fig06_orbit_rate_es_systematic",
        "Paper Fig. 6 — pitch orbit-rate variation ω0E and earth-sensor systematic errors".into(),
        vec![
            Panel {
                y_label: "ω0E (deg/s)".into(),
                series: vec![
                    series(ts, Col::OR_VAR_TRUE, 0.0, d, 0.0, "true h/r² − ω0", 0),
                    series(ts, Col::OR_VAR_SPS, 0.0, d, 0.0, "from SPS", 2),
                    series(ts, Col::OR_VAR_EST, 0.0, d, 0.0, "filter estimate", 1),
                ],
                hlines: vec![],
            },
            pair(
                "ES roll systematic (deg)",
                Col::ES_ROLL_SYS_TRUE,
                Col::ES_ROLL_SYS_EST,
            ),
            pair(
                "ES pitch systematic (deg)",
                Col::ES_PITCH_SYS_TRUE,
                Col::ES_PITCH_SYS_EST,
            ),
        ],
    )
}

/// Fig. 7: the steady-state estimation error and the filter's ±3σ.
fn fig07(ts: &TimeSeries, ctx: &FigureContext) -> Figure {
    let ss = ctx.steady_state_start_s;
    let err = [Col::ROLL_ERR, Col::PITCH_ERR, Col::YAW_ERR];
    let sig = [Col::SIG_ROLL, Col::SIG_PITCH, Col::SIG_YAW];
    figure(
        "fig07_estimation_error",
        "Paper Fig. 7 — steady-state attitude estimation error (estimate − truth)".into(),
        (0..3)
            .map(|i| Panel {
                y_label: format!("{} error (deg)", AXES[i]),
                series: vec![
                    series(ts, err[i], ss, 1.0, 0.0, "error", 0),
                    series(ts, sig[i], ss, 3.0, 0.0, "filter ±3σ", 3),
                    series(ts, sig[i], ss, -3.0, 0.0, "", 3),
                ],
                hlines: band(0.02, "±0.02° claim"),
            })
            .collect(),
    )
}

/// Fig. 8: the residual drift.
fn fig08(ts: &TimeSeries, ctx: &FigureContext) -> Figure {
    let res = [Col::DRIFT_RES_X, Col::DRIFT_RES_Y, Col::DRIFT_RES_Z];
    let ss = ctx.steady_state_start_s;
    figure(
        "fig08_residual_drift",
        "Paper Fig. 8 — residual gyro drift (estimate − truth), steady state".into(),
        (0..3)
            .map(|i| Panel {
                y_label: format!("residual drift {} (deg/h)", XYZ[i]),
                series: vec![series(ts, res[i], ss, 1.0, 0.0, "residual drift", 0)],
                hlines: band(0.05, "±0.05 deg/h claim"),
            })
            .collect(),
    )
}

/// Fig. 9: the orbit-rate components from SPS.
fn fig09(ts: &TimeSeries, ctx: &FigureContext) -> Figure {
    let d = crate::DEG;
    let w0_deg = ctx.omega0_rad_s * d;
    let one = |label: &str, c: Col| Panel {
        y_label: label.into(),
        series: vec![series(ts, c, 0.0, d, 0.0, "SPS", 0)],
        hlines: vec![],
    };
    figure(
        "fig09_sps_orbit_rate",
        "Paper Fig. 9 — orbit-rate variations along the orbit axes derived from SPS".into(),
        vec![
            one("ω_x (deg/s)", Col::SPS_OR_X),
            Panel {
                y_label: "−ω_y − ω0 (deg/s)".into(),
                series: vec![
                    series(ts, Col::SPS_OR_Y, 0.0, -d, -w0_deg, "SPS", 0),
                    series(ts, Col::OR_VAR_TRUE, 0.0, d, 0.0, "truth", 1),
                ],
                hlines: vec![],
            },
            one("ω_z (deg/s)", Col::SPS_OR_Z),
        ],
    )
}

/// Fig. 10: the pointing error with the filter in the loop.
fn fig10(ts: &TimeSeries, ctx: &FigureContext) -> Figure {
    let (ss, fil) = (ctx.steady_state_start_s, ctx.filter_in_loop_after_s);
    let tru = [Col::ROLL_TRUE, Col::PITCH_TRUE, Col::YAW_TRUE];
    figure(
        "fig10_pointing_error",
        format!("Paper Fig. 10 — pointing error w.r.t. the true orbit frame, filter in the loop since {fil:.0} s (t ≥ {ss:.0} s)"),
        (0..3)
            .map(|i| Panel {
                y_label: format!("{} (deg)", AXES[i]),
                series: vec![series(ts, tru[i], ss, 1.0, 0.0, "pointing error", 0)],
                hlines: band(0.02, "±0.02°"),
            })
            .collect(),
    )
}

/// Fig. 11: the drift rate.
fn fig11(ts: &TimeSeries, ctx: &FigureContext) -> Figure {
    let (ss, fil) = (ctx.steady_state_start_s, ctx.filter_in_loop_after_s);
    let rate = [Col::RATE_X, Col::RATE_Y, Col::RATE_Z];
    figure(
        "fig11_drift_rate",
        format!("Paper Fig. 11 — body drift rate w.r.t. the orbit frame, filter in the loop since {fil:.0} s (t ≥ {ss:.0} s)"),
        (0..3)
            .map(|i| Panel {
                y_label: format!("rate {} (deg/s)", XYZ[i]),
                series: vec![series(ts, rate[i], ss, 1.0, 0.0, "drift rate", 0)],
                hlines: band(5e-5, "±5e-5 deg/s claim"),
            })
            .collect(),
    )
}

/// Beyond the paper: the external torques and the wheel momenta, drawn only
/// when a disturbance torque is on (the paper's scenario has none).
fn fig_torques(ts: &TimeSeries) -> Option<Figure> {
    let dist = [Col::TAU_DIST_X, Col::TAU_DIST_Y, Col::TAU_DIST_Z];
    let any_dist = ts
        .rows
        .iter()
        .any(|r| dist.iter().any(|c| r[*c as usize] != 0.0));
    if !any_dist {
        return None;
    }
    let gg = [Col::TAU_GG_X, Col::TAU_GG_Y, Col::TAU_GG_Z];
    let wheels = [Col::WHEEL_H_X, Col::WHEEL_H_Y, Col::WHEEL_H_Z];
    let mut panels: Vec<Panel> = (0..3)
        .map(|i| Panel {
            y_label: format!("torque {} (N m)", XYZ[i]),
            series: vec![
                series(ts, gg[i], 0.0, 1.0, 0.0, "gravity gradient", 0),
                series(ts, dist[i], 0.0, 1.0, 0.0, "disturbances", 1),
            ],
            hlines: vec![],
        })
        .collect();
    panels.push(Panel {
        y_label: "wheel momentum (N m s)".into(),
        series: (0..3)
            .map(|i| series(ts, wheels[i], 0.0, 1.0, 0.0, XYZ[i], i))
            .collect(),
        hlines: vec![],
    });
    Some(figure(
        "fig_torques",
        "nadir — true external torques on the body (body axes) and wheel momenta".into(),
        panels,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::outputs::{Row, N_COLS};

    fn panel(ys: &[f64], claim: f64) -> Panel {
        Panel {
            y_label: "y".into(),
            series: vec![Series {
                label: String::new(),
                color: 0,
                points: ys.iter().enumerate().map(|(i, &y)| (i as f64, y)).collect(),
            }],
            hlines: band(claim, "claim"),
        }
    }

    #[test]
    fn axes_follow_the_data_not_a_distant_claim() {
        // Today's Fig. 8: 0.003 deg/h against a ±0.05 deg/h claim.
        let (lo, hi) = y_range(&panel(&[0.0012, 0.0031], 0.05));
        assert!(lo > 0.001 && hi < 0.0033, "({lo}, {hi})");
        // A claim within reach of the data is drawn, so the axis takes it in.
        let (lo, hi) = y_range(&panel(&[-0.008, 0.011], 0.02));
        assert!(lo < -0.02 && hi > 0.02, "({lo}, {hi})");
    }

    fn ts(dist: f64) -> TimeSeries {
        let mut t = TimeSeries::with_capacity(10, 3);
        for k in 0..10 {
            let mut r: Row = [0.0; N_COLS];
            r[Col::T as usize] = k as f64 * 10.0;
            r[Col::TAU_GG_X as usize] = 1e-6;
            r[Col::TAU_DIST_Y as usize] = if k == 5 { dist } else { 0.0 };
            t.rows.push(r);
        }
        t
    }

    fn offer(d: &mut Decimated, n: usize) {
        let mut r: Row = [0.0; N_COLS];
        for k in 0..n {
            r[Col::T as usize] = k as f64 * 10.0;
            d.row(&r).unwrap();
        }
    }

    fn times(d: &Decimated) -> Vec<usize> {
        let t = Col::T as usize;
        d.timeseries()
            .rows
            .iter()
            .map(|r| (r[t] / 10.0) as usize)
            .collect()
    }

    /// The default 15-orbit run's 9,122 rows are all kept (k = 1).
    #[test]
    fn decimation_keeps_every_row_of_the_default_run() {
        let mut d = Decimated::new(9_122, 3);
        assert_eq!(d.stride(), 1);
        offer(&mut d, 9_122);
        assert_eq!(times(&d), (0..9_122).collect::<Vec<_>>());
        let mut d = Decimated::new(MAX_FIGURE_ROWS, 3);
        offer(&mut d, MAX_FIGURE_ROWS);
        assert_eq!(
            (d.stride(), d.timeseries().rows.len()),
            (1, MAX_FIGURE_ROWS)
        );
    }

    /// 150 orbits (91,214 rows): every 5th row, 18,243 of them, in storage
    /// allocated up front.
    #[test]
    fn decimation_bounds_a_long_run() {
        let mut d = Decimated::new(91_214, 3);
        assert_eq!(d.stride(), 5);
        let cap = d.timeseries().rows.capacity();
        offer(&mut d, 91_214);
        let t = times(&d);
        assert_eq!(t.len(), 18_243);
        assert!(t.iter().enumerate().all(|(j, &k)| k == 5 * j));
        assert_eq!(d.timeseries().rows.capacity(), cap, "no reallocation");
        assert!(cap <= MAX_FIGURE_ROWS);
    }

    /// More rows than announced: still at most the bound, every k-th row.
    #[test]
    fn decimation_stays_bounded_beyond_the_announced_count() {
        let mut d = Decimated::with_max_rows(1_000, 3, 100);
        assert_eq!(d.stride(), 10);
        offer(&mut d, 25_000);
        let t = times(&d);
        assert!(t.len() <= 100, "{} rows", t.len());
        let k = d.stride();
        assert!(k >= 250, "k = {k}");
        assert!(
            t.iter().enumerate().all(|(j, &i)| i == k * j),
            "k = {k}: {t:?}"
        );
        assert!(t.len() >= 50);
    }

    #[test]
    fn torque_figure_only_with_disturbances() {
        let ctx = FigureContext {
            steady_state_start_s: 0.0,
            filter_in_loop_after_s: 0.0,
            omega0_rad_s: 1e-3,
        };
        let stems = |t: &TimeSeries| -> Vec<String> {
            paper_figures(t, &ctx).into_iter().map(|f| f.stem).collect()
        };
        let without = stems(&ts(0.0));
        assert_eq!(without.len(), 7, "{without:?}");
        assert!(!without.iter().any(|s| s == "fig_torques"));
        let with = stems(&ts(2e-6));
        assert_eq!(with.len(), 8);
        assert_eq!(with.last().map(String::as_str), Some("fig_torques"));
        let f = paper_figures(&ts(2e-6), &ctx).pop().unwrap();
        assert_eq!(f.panels.len(), 4);
        assert_eq!(f.panels[1].series[1].points[5], (50.0, 2e-6));
    }
}
