//! The report's figures as data, and one drawing code for SVG and PNG.
//!
//! Each figure type implements [`Figure`]; [`render`] draws it twice, into `<stem>.svg`
//! (plotters' SVG backend, its text then turned into glyph outlines) and `<stem>.png`
//! (plotters' bitmap backend).

use super::font::ensure_font;
use super::svg_text::outline_texts;
use crate::study::error::StudyError;
use pacc_metrics::RepetitionStats;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::{Path, PathBuf};

pub(super) const FONT: &str = "sans-serif";
/// Colour of the damped configuration (D).
pub const COLOR_D: RGBColor = RGBColor(31, 119, 180);
/// Colour of the underdamped configuration (UD).
pub const COLOR_UD: RGBColor = RGBColor(214, 39, 40);
const MISSING: RGBColor = RGBColor(200, 200, 200);
/// Ink of the keys that explain a figure's marks.
pub(super) const KEY_INK: RGBColor = RGBColor(90, 90, 90);

/// Why a figure could not be drawn: what the plotting library reported. Its error type depends
/// on the backend (SVG, bitmap), so the error keeps its message.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DrawError {
    message: String,
}

impl DrawError {
    /// The error of a plotting call that failed with `what`.
    pub fn new(what: impl std::fmt::Display) -> DrawError {
        DrawError {
            message: what.to_string(),
        }
    }
}

impl std::fmt::Display for DrawError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for DrawError {}

/// What drawing a figure or a part of one gives.
pub type DrawResult = Result<(), DrawError>;

pub(super) fn e<T: std::fmt::Display>(x: T) -> DrawError {
    DrawError::new(x)
}

/// A chart of `cols` x `rows` unit cells (a heat map's grid) with its caption and without a
/// mesh or ticks (the cells carry their own labels); `[margin, left margin, x label area, y
/// label area]` in pixels at the reference size.
fn cell_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    title: &str,
    (cols, rows): (usize, usize),
    [margin, margin_left, x_labels, y_labels]: [u32; 4],
) -> Result<ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>, DrawError> {
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FONT, sz(15)))
        .margin(margin)
        .margin_left(sz(margin_left))
        .x_label_area_size(sz(x_labels))
        .y_label_area_size(sz(y_labels))
        .build_cartesian_2d(0f64..cols as f64, 0f64..rows as f64)
        .map_err(e)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_labels(0)
        .y_labels(0)
        .draw()
        .map_err(e)?;
    Ok(chart)
}

/// Draws `text` at the pixel `at`, anchored at `pos`, in the text style of size `size_px`.
fn draw_label<DB: DrawingBackend, S: Into<String>>(
    root: &DrawingArea<DB, Shift>,
    text: S,
    at: (i32, i32),
    size_px: u32,
    pos: Pos,
) -> DrawResult {
    root.draw(&Text::new(text.into(), at, text_style(size_px, pos)))
        .map_err(e)
}

/// The labels of a cell chart's columns (under each column) and rows (left of each row; the
/// first row at the top when `rows_top_down`, else at the bottom).
fn draw_cell_labels<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    chart: &ChartContext<'_, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    cols: &[String],
    rows: &[String],
    rows_top_down: bool,
    size_px: u32,
) -> DrawResult {
    let nr = rows.len();
    for (r, text) in rows.iter().enumerate() {
        let y = if rows_top_down {
            (nr - r) as f64 - 0.5
        } else {
            r as f64 + 0.5
        };
        let (px, py) = chart.backend_coord(&(0.0, y));
        let anchor = Pos::new(HPos::Right, VPos::Center);
        draw_label(root, text.clone(), (px - 6, py), size_px, anchor)?;
    }
    for (c, text) in cols.iter().enumerate() {
        let (px, py) = chart.backend_coord(&(c as f64 + 0.5, 0.0));
        let anchor = Pos::new(HPos::Center, VPos::Top);
        draw_label(root, text.clone(), (px, py + 6), size_px, anchor)?;
    }
    Ok(())
}

/// Something drawable on any plotters backend.
pub trait Figure {
    /// Size in pixels (PNG) and user units (SVG).
    fn size(&self) -> (u32, u32);
    /// Draws the figure on `root`.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult;
}

/// Draws `figure` into `<dir>/<stem>.svg` and `<dir>/<stem>.png`; returns both paths.
pub fn render<F: Figure>(figure: &F, dir: &Path, stem: &str) -> Result<[PathBuf; 2], StudyError> {
    let font_bytes = ensure_font()?;
    let svg = dir.join(format!("{stem}.svg"));
    let png = dir.join(format!("{stem}.png"));
    let fail = |path: &Path, message: String| StudyError::Report {
        what: path.display().to_string(),
        message,
    };
    {
        let root = SVGBackend::new(&svg, figure.size()).into_drawing_area();
        figure.draw(&root).map_err(|m| fail(&svg, m.to_string()))?;
        root.present().map_err(|x| fail(&svg, x.to_string()))?;
    }
    // The SVG text as glyph outlines of the same font: the same look in every viewer.
    let font =
        ab_glyph::FontRef::try_from_slice(font_bytes).map_err(|x| fail(&svg, x.to_string()))?;
    let text = std::fs::read_to_string(&svg).map_err(|x| StudyError::io(&svg, x))?;
    std::fs::write(&svg, outline_texts(&text, &font)).map_err(|x| StudyError::io(&svg, x))?;
    {
        let root = BitMapBackend::new(&png, figure.size()).into_drawing_area();
        figure.draw(&root).map_err(|m| fail(&png, m.to_string()))?;
        root.present().map_err(|x| fail(&png, x.to_string()))?;
    }
    Ok([svg, png])
}

/// A named series (a bar colour, a line colour).
#[derive(Debug, Clone)]
pub struct SeriesStyle {
    /// Legend text.
    pub label: String,
    /// Colour.
    pub color: RGBColor,
}

/// The two series of every figure: D and UD.
pub fn d_ud_styles() -> Vec<SeriesStyle> {
    vec![
        SeriesStyle {
            label: "D (damped)".into(),
            color: COLOR_D,
        },
        SeriesStyle {
            label: "UD (underdamped)".into(),
            color: COLOR_UD,
        },
    ]
}

/// One bar: the repetition statistics and the values behind them; `None` = no completed run.
#[derive(Debug, Clone)]
pub struct Bar {
    /// Mean and dispersion over the completed repetitions.
    pub stats: Option<RepetitionStats>,
    /// The completed repetitions' values (drawn as dots).
    pub values: Vec<f64>,
}

/// Bars side by side, one per series, under one x label.
#[derive(Debug, Clone)]
pub struct BarGroup {
    /// x label.
    pub label: String,
    /// One bar per series.
    pub bars: Vec<Bar>,
}

/// One panel of grouped bars.
#[derive(Debug, Clone)]
pub struct BarPanel {
    /// Panel caption.
    pub title: String,
    /// Groups, left to right.
    pub groups: Vec<BarGroup>,
}

/// Panels of grouped bars side by side: bar = mean, whisker = +- one sample standard deviation,
/// dots = repetitions, `n/a` = no completed run.
#[derive(Debug, Clone)]
pub struct BarFigure {
    /// Figure title.
    pub title: String,
    /// y axis description (with unit).
    pub y_label: String,
    /// Series (legend).
    pub series: Vec<SeriesStyle>,
    /// Panels, left to right.
    pub panels: Vec<BarPanel>,
    /// One y range for every panel (panels that compare the same quantity).
    pub shared_y: bool,
}

/// One heat map: rows x columns of values, `None` = missing. [`draw_heat_map`] draws one on any
/// area, so that several maps (for example one per controller profile) can share a figure.
#[derive(Debug, Clone)]
pub struct HeatMap {
    /// Caption.
    pub title: String,
    /// Title of the colour bar (quantity and unit).
    pub value_label: String,
    /// Title of the row axis.
    pub rows_title: String,
    /// Row labels, top to bottom.
    pub rows: Vec<String>,
    /// Title of the column axis.
    pub cols_title: String,
    /// Column labels, left to right.
    pub cols: Vec<String>,
    /// `cells[row][col]`.
    pub cells: Vec<Vec<Option<f64>>>,
    /// Colour range +- this value; `None`: the largest |value| of the map (maps compared side
    /// by side pass the same value).
    pub color_scale: Option<f64>,
}

/// The smallest "nice" number (1, 2, 2.5 or 5 times a power of ten) at or above `x` > 0: a
/// colour bar's end at a round value, so that its ticks read 10, 5, 0 rather than 9.7, 4.85.
pub fn nice_ceil(x: f64) -> f64 {
    if !(x.is_finite() && x > 0.0) {
        return 1.0;
    }
    let power = 10f64.powf(x.log10().floor());
    for m in [1.0, 2.0, 2.5, 5.0, 10.0] {
        // A relative slack keeps a value that is already nice (2.0 = 2 x 10^0) as it is.
        if m * power >= x * (1.0 - 1e-12) {
            return m * power;
        }
    }
    10.0 * power
}

/// A colour range `(lo, hi)` widened to whole steps of a nice size ([`nice_ceil`] of a fifth
/// of the span): `(lo', hi', step)` with `lo' <= lo`, `hi' >= hi`, so that the bar's ticks,
/// one a step, are round numbers.
pub fn nice_range(lo: f64, hi: f64) -> (f64, f64, f64) {
    if !(lo.is_finite() && hi.is_finite() && hi > lo) {
        return (lo, hi, (hi - lo).abs().max(1e-12));
    }
    let step = nice_ceil((hi - lo) / 5.0);
    let start = (lo / step + 1e-9).floor() * step;
    let end = (hi / step - 1e-9).ceil() * step;
    (start, end, step)
}

impl HeatMap {
    /// The symmetric colour range: [`HeatMap::color_scale`] or the largest |value| rounded up
    /// to a nice number (`nice_ceil`; 1 when every cell is 0 or missing).
    pub fn scale(&self) -> f64 {
        let largest = self
            .cells
            .iter()
            .flatten()
            .flatten()
            .fold(0.0f64, |m, v| m.max(v.abs()));
        match self.color_scale {
            Some(s) if s > 0.0 => s,
            _ if largest > 0.0 => nice_ceil(largest),
            _ => 1.0,
        }
    }
}

/// Heat maps side by side, diverging colours centred on 0, values printed in the cells.
#[derive(Debug, Clone)]
pub struct HeatMapFigure {
    /// Figure title.
    pub title: String,
    /// Maps, left to right.
    pub maps: Vec<HeatMap>,
}

/// A line, possibly broken into segments (gaps where the value is undefined).
#[derive(Debug, Clone)]
pub struct Line {
    /// Which series (colour, legend).
    pub series: usize,
    /// Segments of (t, value) points.
    pub segments: Vec<Vec<(f64, f64)>>,
}

/// One time-series panel.
#[derive(Debug, Clone)]
pub struct TimePanel {
    /// Caption.
    pub title: String,
    /// y axis description (with unit).
    pub y_label: String,
    /// Lines.
    pub lines: Vec<Line>,
    /// Horizontal reference lines (value, label).
    pub references: Vec<(f64, String)>,
}

/// Time-series panels stacked vertically, sharing the time axis.
#[derive(Debug, Clone)]
pub struct TimeSeriesFigure {
    /// Figure title.
    pub title: String,
    /// Initial interval excluded from the metrics (s), shaded in every panel.
    pub transient_s: Option<f64>,
    /// Series (legend).
    pub series: Vec<SeriesStyle>,
    /// Panels, top to bottom.
    pub panels: Vec<TimePanel>,
}

/// Scale of every text size and the room kept for labels: the figures are drawn about 1400
/// pixels wide and printed at a paper's full text width (about 17 cm), where 13 px scaled by
/// this is about 7 pt.
const TEXT_SCALE: f64 = 1.45;

/// A text size or label room (pixels) scaled by [`TEXT_SCALE`].
pub(super) fn sz(size: u32) -> u32 {
    (size as f64 * TEXT_SCALE).round() as u32
}

pub(super) fn text_style(size: u32, pos: Pos) -> TextStyle<'static> {
    TextStyle::from((FONT, size).into_font()).pos(pos)
}

/// Colour of the major grid lines (no minor grid is drawn).
pub(super) const GRID: RGBColor = RGBColor(228, 228, 228);
/// Fill of the transient interval in the time series.
const TRANSIENT_FILL: RGBColor = RGBColor(236, 236, 236);

/// `v` with `decimals` decimals, never "-0" (a value that rounds to zero prints unsigned).
pub fn format_number(v: f64, decimals: usize) -> String {
    let text = format!("{v:.decimals$}");
    if text
        .trim_start_matches('-')
        .bytes()
        .all(|b| b == b'0' || b == b'.')
    {
        text.trim_start_matches('-').to_string()
    } else {
        text
    }
}

/// Decimals that tell apart ticks about `span / 6` apart.
fn tick_decimals(span: f64) -> usize {
    let step = span.abs() / 6.0;
    if !(step.is_finite() && step > 0.0) {
        return 1;
    }
    (-step.log10().floor()).clamp(0.0, 5.0) as usize
}

/// Title and legend across the top, then `key` (what the marks mean) after the legend in
/// grey; returns the area below.
pub(super) fn header<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    series: &[SeriesStyle],
    key: &str,
) -> Result<DrawingArea<DB, Shift>, DrawError> {
    root.fill(&WHITE).map_err(e)?;
    let (w, _) = root.dim_in_pixel();
    draw_label(
        root,
        title.to_string(),
        (w as i32 / 2, 6),
        sz(22),
        Pos::new(HPos::Center, VPos::Top),
    )?;
    let mut x = 16;
    let legend_y = sz(22) as i32 + 22;
    for s in series {
        let style = text_style(sz(15), Pos::new(HPos::Left, VPos::Center));
        root.draw(&Rectangle::new(
            [(x, legend_y - 7), (x + 14, legend_y + 7)],
            s.color.filled(),
        ))
        .map_err(e)?;
        let (text_w, _) = root.estimate_text_size(&s.label, &style).map_err(e)?;
        root.draw(&Text::new(s.label.clone(), (x + 20, legend_y), style))
            .map_err(e)?;
        x += 20 + text_w as i32 + 24;
    }
    if !key.is_empty() {
        let style = text_style(sz(14), Pos::new(HPos::Left, VPos::Center)).color(&KEY_INK);
        root.draw(&Text::new(key.to_string(), (x.max(16), legend_y), style))
            .map_err(e)?;
    }
    Ok(root.clone().split_vertically(legend_y as u32 + 16).1)
}

/// y range covering every value, whisker and zero, with 15 % head room.
fn bar_range(panel: &BarPanel) -> (f64, f64) {
    let mut lo: f64 = 0.0;
    let mut hi: f64 = 0.0;
    for b in panel.groups.iter().flat_map(|g| &g.bars) {
        if let Some(s) = &b.stats {
            let sd = s.std_sample.unwrap_or(0.0);
            lo = lo.min(s.min).min(s.mean - sd);
            hi = hi.max(s.max).max(s.mean + sd);
        }
    }
    if hi - lo <= 1e-12 {
        hi = lo + 1.0;
    }
    let pad = 0.15 * (hi - lo);
    (if lo < 0.0 { lo - pad } else { 0.0 }, hi + pad)
}

fn draw_bar_panel<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    area: &DrawingArea<DB, Shift>,
    panel: &BarPanel,
    y_label: &str,
    series: &[SeriesStyle],
    (y_lo, y_hi): (f64, f64),
) -> DrawResult {
    let n = panel.groups.len().max(1) as f64;
    let decimals = tick_decimals(y_hi - y_lo);
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, (FONT, sz(18)))
        .margin(10)
        .x_label_area_size(sz(34))
        .y_label_area_size(sz(64))
        .build_cartesian_2d(0f64..n, y_lo..y_hi)
        .map_err(e)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(0)
        .y_labels(6)
        .y_label_formatter(&|v| format_number(*v, decimals))
        .bold_line_style(GRID)
        .light_line_style(TRANSPARENT)
        .y_desc(y_label)
        .label_style((FONT, sz(13)))
        .axis_desc_style((FONT, sz(14)))
        .draw()
        .map_err(e)?;
    let width = 0.8 / series.len().max(1) as f64;
    for (i, group) in panel.groups.iter().enumerate() {
        for (j, bar) in group.bars.iter().enumerate() {
            let color = series.get(j).map_or(BLACK, |s| s.color);
            let x0 = i as f64 + 0.1 + width * j as f64;
            let xc = x0 + 0.5 * width;
            let Some(s) = &bar.stats else {
                chart
                    .draw_series([Text::new(
                        "n/a".to_string(),
                        (xc, y_lo + 0.03 * (y_hi - y_lo)),
                        text_style(sz(12), Pos::new(HPos::Center, VPos::Bottom)),
                    )])
                    .map_err(e)?;
                continue;
            };
            chart
                .draw_series([Rectangle::new(
                    [(x0, 0.0), (x0 + width, s.mean)],
                    color.mix(0.75).filled(),
                )])
                .map_err(e)?;
            if let Some(sd) = s.std_sample {
                chart
                    .draw_series([ErrorBar::new_vertical(
                        xc,
                        s.mean - sd,
                        s.mean,
                        s.mean + sd,
                        BLACK.stroke_width(1),
                        8,
                    )])
                    .map_err(e)?;
            }
            chart
                .draw_series(
                    bar.values
                        .iter()
                        .map(|v| Circle::new((xc, *v), 3, BLACK.filled())),
                )
                .map_err(e)?;
        }
        let (px, py) = chart.backend_coord(&(i as f64 + 0.5, y_lo));
        draw_label(
            root,
            group.label.clone(),
            (px, py + 8),
            sz(14),
            Pos::new(HPos::Center, VPos::Top),
        )?;
    }
    Ok(())
}

impl Figure for BarFigure {
    fn size(&self) -> (u32, u32) {
        ((430 * self.panels.len().max(1) as u32).max(760), 520)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let key = "bar: mean over repetitions, whisker: ± 1 sample std, dots: repetitions";
        let body = header(root, &self.title, &self.series, key)?;
        let areas = body.split_evenly((1, self.panels.len().max(1)));
        let shared = self
            .panels
            .iter()
            .map(bar_range)
            .reduce(|a, b| (a.0.min(b.0), a.1.max(b.1)));
        for (panel, area) in self.panels.iter().zip(&areas) {
            let range = match shared {
                Some(r) if self.shared_y => r,
                _ => bar_range(panel),
            };
            draw_bar_panel(root, area, panel, &self.y_label, &self.series, range)?;
        }
        Ok(())
    }
}

/// White at 0, red for positive, blue for negative; `t` in [-1, 1].
fn diverging(t: f64) -> RGBColor {
    let t = t.clamp(-1.0, 1.0);
    let (end, a) = if t >= 0.0 {
        ((214.0, 39.0, 40.0), t)
    } else {
        ((33.0, 102.0, 172.0), -t)
    };
    let mix = |c: f64| (255.0 + (c - 255.0) * a).round() as u8;
    RGBColor(mix(end.0), mix(end.1), mix(end.2))
}

/// Decimals of the values of a map whose largest |value| is `scale`: three significant digits
/// of the largest value.
fn delta_decimals(scale: f64) -> usize {
    match scale {
        s if s <= 0.0 => 1,
        s if s >= 10.0 => 1,
        s if s >= 1.0 => 2,
        s if s >= 0.1 => 3,
        _ => 4,
    }
}

/// A signed value with a number of decimals suited to the map's scale; a value that rounds to
/// zero prints as an unsigned zero.
pub fn format_delta(v: f64, scale: f64) -> String {
    let text = format_number(v, delta_decimals(scale));
    if v > 0.0 && text != format_number(0.0, delta_decimals(scale)) {
        format!("+{text}")
    } else {
        text
    }
}

/// One heat-map cell: the unit square at `(x0, y0)` filled, outlined in white, its text centred.
/// A cell at `(x0, y0)` (lower left, unit size) with its text at the height `text_at` of the
/// cell (0.5: centred).
#[allow(clippy::too_many_arguments)]
fn draw_cell<DB: DrawingBackend>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    (x0, y0): (f64, f64),
    fill: RGBColor,
    text: String,
    ink: RGBColor,
    size: u32,
    text_at: f64,
) -> DrawResult {
    let square = [(x0, y0), (x0 + 1.0, y0 + 1.0)];
    chart
        .draw_series([Rectangle::new(square, fill.filled())])
        .map_err(e)?;
    chart
        .draw_series([Rectangle::new(square, WHITE.stroke_width(2))])
        .map_err(e)?;
    chart
        .draw_series([Text::new(
            text,
            (x0 + 0.5, y0 + text_at),
            text_style(sz(size), Pos::new(HPos::Center, VPos::Center)).color(&ink),
        )])
        .map_err(e)?;
    Ok(())
}

/// Draws `map` into `area` (`root` is the figure's whole area, for labels outside the plot):
/// the cells with their values, row and column labels and titles, and a colour bar.
pub fn draw_heat_map<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    area: &DrawingArea<DB, Shift>,
    map: &HeatMap,
) -> DrawResult {
    let (nr, nc) = (map.rows.len().max(1), map.cols.len().max(1));
    let (w, _) = area.dim_in_pixel();
    let (cells_area, bar_area) = area.split_horizontally(w.saturating_sub(sz(100)));
    let mut chart = cell_chart(&cells_area, &map.title, (nc, nr), [10, 30, 46, 44])?;
    let scale = map.scale();
    let largest = map
        .cells
        .iter()
        .flatten()
        .flatten()
        .fold(0.0f64, |m, v| m.max(v.abs()));
    for (r, row) in map.cells.iter().enumerate() {
        let y0 = (nr - 1 - r) as f64;
        for (c, cell) in row.iter().enumerate() {
            let x0 = c as f64;
            let (fill, text, dark) = match cell {
                Some(v) => (
                    diverging(v / scale),
                    format_delta(*v, largest),
                    v.abs() > 0.6 * scale,
                ),
                None => (MISSING, "n/a".to_string(), false),
            };
            let ink = if dark { WHITE } else { BLACK };
            draw_cell(&mut chart, (x0, y0), fill, text, ink, 12, 0.5)?;
        }
    }
    draw_cell_labels(root, &chart, &map.cols, &map.rows, true, sz(13))?;
    // Axis titles: columns under their labels, rows turned along the left edge.
    let (left, bottom) = chart.backend_coord(&(0.0, 0.0));
    let (right, top) = chart.backend_coord(&(nc as f64, nr as f64));
    draw_label(
        root,
        map.cols_title.clone(),
        ((left + right) / 2, bottom + sz(24) as i32),
        sz(14),
        Pos::new(HPos::Center, VPos::Top),
    )?;
    root.draw(&Text::new(
        map.rows_title.clone(),
        (left - sz(46) as i32, (top + bottom) / 2),
        text_style(sz(14), Pos::new(HPos::Center, VPos::Center))
            .transform(FontTransform::Rotate270),
    ))
    .map_err(e)?;
    draw_color_bar(root, &bar_area, map, scale, (top, bottom))
}

/// A vertical colour bar in figure pixels: `color(t)` from `t = 0` at the row `bottom` to
/// `t = 1` at the row `top`, outlined, with a tick and its label at each `(t, label)` of
/// `ticks`, and `title` turned along the bar, centred on the column `title_x`. Every colour bar
/// of the report is drawn here.
fn draw_bar<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    (left, top, bottom): (i32, i32, i32),
    color: impl Fn(f64) -> RGBColor,
    ticks: &[(f64, String)],
    (title, title_x): (&str, i32),
) -> DrawResult {
    let right = left + 16;
    const STEPS: i32 = 64;
    for k in 0..STEPS {
        let t = (2.0 * k as f64 + 1.0) / (2.0 * STEPS as f64);
        let y_hi = bottom - (bottom - top) * (k + 1) / STEPS;
        let y_lo = bottom - (bottom - top) * k / STEPS;
        root.draw(&Rectangle::new(
            [(left, y_hi), (right, y_lo)],
            color(t).filled(),
        ))
        .map_err(e)?;
    }
    root.draw(&Rectangle::new(
        [(left, top), (right, bottom)],
        BLACK.mix(0.6).stroke_width(1),
    ))
    .map_err(e)?;
    for (t, label) in ticks {
        let y = bottom - (t * (bottom - top) as f64).round() as i32;
        root.draw(&PathElement::new(vec![(right, y), (right + 4, y)], BLACK))
            .map_err(e)?;
        draw_label(
            root,
            label.clone(),
            (right + 6, y),
            sz(12),
            Pos::new(HPos::Left, VPos::Center),
        )?;
    }
    root.draw(&Text::new(
        title.to_string(),
        (title_x, (top + bottom) / 2),
        text_style(sz(13), Pos::new(HPos::Center, VPos::Center))
            .transform(FontTransform::Rotate270),
    ))
    .map_err(e)
}

/// The diverging colour bar of a heat map, from -scale to +scale, its ends at the pixel rows
/// `top` and `bottom` of the cells, in the column of `area`.
fn draw_color_bar<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    area: &DrawingArea<DB, Shift>,
    map: &HeatMap,
    scale: f64,
    (top, bottom): (i32, i32),
) -> DrawResult {
    let (x0, _) = area.get_base_pixel();
    let (w, _) = area.dim_in_pixel();
    let decimals = delta_decimals(scale);
    let ticks: Vec<(f64, String)> = [-1.0, -0.5, 0.0, 0.5, 1.0]
        .iter()
        .map(|&t: &f64| {
            let value = t * scale;
            let text = format_number(value, decimals);
            let text = if value > 0.0 {
                format!("+{text}")
            } else {
                text
            };
            ((t + 1.0) / 2.0, text)
        })
        .collect();
    draw_bar(
        root,
        (x0 + 6, top, bottom),
        |t| diverging(2.0 * t - 1.0),
        &ticks,
        (&map.value_label, x0 + w as i32 - sz(10) as i32),
    )
}

impl Figure for HeatMapFigure {
    fn size(&self) -> (u32, u32) {
        ((560 * self.maps.len().max(1) as u32).max(760), 460)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let body = header(root, &self.title, &[], "")?;
        let areas = body.split_evenly((1, self.maps.len().max(1)));
        for (map, area) in self.maps.iter().zip(&areas) {
            draw_heat_map(root, area, map)?;
        }
        Ok(())
    }
}

fn time_range(panel: &TimePanel) -> ((f64, f64), (f64, f64)) {
    let mut t = (f64::INFINITY, f64::NEG_INFINITY);
    let mut y = (f64::INFINITY, f64::NEG_INFINITY);
    for &(ti, yi) in panel.lines.iter().flat_map(|l| l.segments.iter().flatten()) {
        t = (t.0.min(ti), t.1.max(ti));
        y = (y.0.min(yi), y.1.max(yi));
    }
    for (v, _) in &panel.references {
        y = (y.0.min(*v), y.1.max(*v));
    }
    if t.0.partial_cmp(&t.1) != Some(std::cmp::Ordering::Less) {
        t = (0.0, 1.0);
    }
    if y.0.partial_cmp(&y.1) != Some(std::cmp::Ordering::Less) {
        let c = if y.0.is_finite() { y.0 } else { 0.0 };
        y = (c - 1.0, c + 1.0);
    }
    let pad = 0.08 * (y.1 - y.0);
    (t, (y.0 - pad, y.1 + pad))
}

impl Figure for TimeSeriesFigure {
    fn size(&self) -> (u32, u32) {
        (1300, 80 + 250 * self.panels.len().max(1) as u32)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let body = header(root, &self.title, &self.series, "")?;
        let areas = body.split_evenly((self.panels.len().max(1), 1));
        for (panel, area) in self.panels.iter().zip(&areas) {
            let ((t0, t1), (y0, y1)) = time_range(panel);
            let (x_decimals, y_decimals) = (tick_decimals(t1 - t0), tick_decimals(y1 - y0));
            let mut chart = ChartBuilder::on(area)
                .caption(&panel.title, (FONT, sz(16)))
                .margin(8)
                .margin_right(16)
                .x_label_area_size(sz(40))
                .y_label_area_size(sz(70))
                .build_cartesian_2d(t0..t1, y0..y1)
                .map_err(e)?;
            if let Some(tr) = self.transient_s.filter(|tr| *tr > t0) {
                let end = tr.min(t1);
                chart
                    .draw_series([Rectangle::new(
                        [(t0, y0), (end, y1)],
                        TRANSIENT_FILL.filled(),
                    )])
                    .map_err(e)?;
                chart
                    .draw_series([Text::new(
                        "transient".to_string(),
                        (t0 + 0.01 * (t1 - t0), y1 - 0.03 * (y1 - y0)),
                        text_style(sz(12), Pos::new(HPos::Left, VPos::Top)).color(&BLACK.mix(0.6)),
                    )])
                    .map_err(e)?;
            }
            chart
                .configure_mesh()
                .x_desc("time (s)")
                .y_desc(panel.y_label.as_str())
                .y_labels(6)
                .x_label_formatter(&|v| format_number(*v, x_decimals))
                .y_label_formatter(&|v| format_number(*v, y_decimals))
                .bold_line_style(GRID)
                .light_line_style(TRANSPARENT)
                .label_style((FONT, sz(12)))
                .axis_desc_style((FONT, sz(13)))
                .draw()
                .map_err(e)?;
            for (v, label) in &panel.references {
                chart
                    .draw_series(LineSeries::new(
                        [(t0, *v), (t1, *v)],
                        BLACK.mix(0.5).stroke_width(1),
                    ))
                    .map_err(e)?;
                // Above the line, or below it when the line is near the top.
                let near_top = *v > y1 - 0.15 * (y1 - y0);
                let vpos = if near_top { VPos::Top } else { VPos::Bottom };
                chart
                    .draw_series([Text::new(
                        label.clone(),
                        (t1 - 0.005 * (t1 - t0), *v),
                        text_style(sz(12), Pos::new(HPos::Right, vpos)),
                    )])
                    .map_err(e)?;
            }
            for line in &panel.lines {
                let color = self.series.get(line.series).map_or(BLACK, |s| s.color);
                for seg in &line.segments {
                    chart
                        .draw_series(LineSeries::new(seg.iter().copied(), color.stroke_width(1)))
                        .map_err(e)?;
                }
            }
        }
        Ok(())
    }
}

/// The shape of a marker on a grid map or a scatter plot.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MarkerShape {
    /// A circle (joint 1).
    Circle,
    /// A square (joint 2).
    Square,
    /// A triangle (joint 3).
    Triangle,
}

/// A marker on a grid map: a position in cell units (cell `i` spans `[i, i + 1]`), filled black
/// or white (with an outline of the other colour), and a short label beside it.
#[derive(Debug, Clone, PartialEq)]
pub struct GridMarker {
    /// Along the columns, cell units.
    pub x: f64,
    /// Along the rows (upwards), cell units.
    pub y: f64,
    /// Shape.
    pub shape: MarkerShape,
    /// Black fill (else white).
    pub filled: bool,
    /// Text beside the marker.
    pub label: String,
}

/// One panel of a grid map: `cells[row][col]` with row 0 at the bottom (the second axis's first
/// value) and column 0 at the left; `None` = no completed run.
#[derive(Debug, Clone, PartialEq)]
pub struct GridPanel {
    /// Caption.
    pub title: String,
    /// Values.
    pub cells: Vec<Vec<Option<f64>>>,
    /// Cells whose value is printed with a trailing `*` (see [`GridMapFigure::flag_note`]).
    pub flagged: Vec<Vec<bool>>,
    /// Markers drawn over the cells.
    pub markers: Vec<GridMarker>,
}

/// Grid maps in rows and columns of panels (e.g. gaits x payloads) sharing their axes and one
/// sequential colour scale; values printed in the cells.
#[derive(Debug, Clone, PartialEq)]
pub struct GridMapFigure {
    /// Figure title.
    pub title: String,
    /// Title of the column axis (with unit).
    pub x_title: String,
    /// Title of the row axis.
    pub y_title: String,
    /// Column labels, left to right.
    pub x_ticks: Vec<String>,
    /// Row labels, bottom to top.
    pub y_ticks: Vec<String>,
    /// Title of the colour bar (quantity and unit).
    pub value_label: String,
    /// Panels per row of the figure.
    pub columns: usize,
    /// Panels, row by row (`None`: an empty place).
    pub panels: Vec<Option<GridPanel>>,
    /// The markers' meaning: shape, fill, text.
    pub legend: Vec<(MarkerShape, bool, String)>,
    /// What a `*` after a value means (drawn under the title).
    pub flag_note: Option<String>,
}

impl GridMapFigure {
    /// The colour range: the smallest and largest value of every panel, widened to round
    /// ticks (`nice_range`; (0, 1) without any value).
    pub fn range(&self) -> (f64, f64) {
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for v in self
            .panels
            .iter()
            .flatten()
            .flat_map(|p| p.cells.iter().flatten().flatten())
        {
            lo = lo.min(*v);
            hi = hi.max(*v);
        }
        if !(lo.is_finite() && hi.is_finite()) {
            return (0.0, 1.0);
        }
        if hi - lo <= 1e-12 * hi.abs().max(1e-12) {
            (lo, hi) = (lo - 0.5 * lo.abs().max(1e-3), hi + 0.5 * hi.abs().max(1e-3));
        }
        let (lo, hi, _) = nice_range(lo, hi);
        (lo, hi)
    }

    fn rows(&self) -> usize {
        self.panels.len().div_ceil(self.columns.max(1)).max(1)
    }
}

/// A sequential palette (dark blue-violet to yellow, perceptually ordered), `t` in [0, 1];
/// returns the colour and whether white text reads on it.
fn sequential(t: f64) -> (RGBColor, bool) {
    const STOPS: [(f64, f64, f64); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * (STOPS.len() - 1) as f64;
    let i = (x.floor() as usize).min(STOPS.len() - 2);
    let f = x - i as f64;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    let mix = |u: f64, v: f64| (u + (v - u) * f).round() as u8;
    (
        RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2)),
        t < 0.55,
    )
}

/// Decimals that give the largest |value| of `lo`..`hi` three significant digits.
fn range_decimals(lo: f64, hi: f64) -> usize {
    delta_decimals(lo.abs().max(hi.abs()))
}

/// Draws one marker at pixel `(x, y)`.
fn draw_marker<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    (x, y): (i32, i32),
    shape: MarkerShape,
    filled: bool,
    r: i32,
) -> DrawResult {
    let (fill, edge) = if filled {
        (BLACK, WHITE)
    } else {
        (WHITE, BLACK)
    };
    let outline = |grow: i32, style: ShapeStyle| -> DrawResult {
        let r = r + grow;
        match shape {
            MarkerShape::Circle => root.draw(&Circle::new((x, y), r, style)).map_err(e),
            MarkerShape::Square => root
                .draw(&Rectangle::new([(x - r, y - r), (x + r, y + r)], style))
                .map_err(e),
            MarkerShape::Triangle => root
                .draw(&Polygon::new(
                    vec![
                        (x, y - r - r / 3),
                        (x - r, y + r - r / 3),
                        (x + r, y + r - r / 3),
                    ],
                    style,
                ))
                .map_err(e),
        }
    };
    outline(2, edge.filled())?;
    outline(0, fill.filled())
}

/// The legend of the markers, left to right from `x` at pixel row `y`.
fn draw_marker_legend<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    legend: &[(MarkerShape, bool, String)],
    (mut x, y): (i32, i32),
) -> DrawResult {
    let style = text_style(sz(14), Pos::new(HPos::Left, VPos::Center));
    for (shape, filled, text) in legend {
        draw_marker(root, (x + 7, y), *shape, *filled, 6)?;
        let (w, _) = root.estimate_text_size(text, &style).map_err(e)?;
        root.draw(&Text::new(text.clone(), (x + 20, y), style.clone()))
            .map_err(e)?;
        x += 20 + w as i32 + 24;
    }
    Ok(())
}

/// The sequential colour bar of a grid map from `lo` (bottom) to `hi` (top), a tick a nice
/// step ([`nice_range`]; `lo` and `hi` are already on whole steps), and its title.
fn draw_sequential_bar<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    (left, top, bottom): (i32, i32, i32),
    (lo, hi): (f64, f64),
    title: &str,
) -> DrawResult {
    let decimals = range_decimals(lo, hi);
    let (_, _, step) = nice_range(lo, hi);
    let n = ((hi - lo) / step).round().clamp(1.0, 20.0) as usize;
    let ticks: Vec<(f64, String)> = (0..=n)
        .map(|k| {
            let t = k as f64 / n as f64;
            (t, format_number(lo + t * (hi - lo), decimals))
        })
        .collect();
    draw_bar(
        root,
        (left, top, bottom),
        |t| sequential(t).0,
        &ticks,
        (title, left + 16 + sz(70) as i32),
    )
}

/// Width of the colour-bar column of a grid map, pixels.
fn grid_bar_width() -> u32 {
    sz(130)
}

impl Figure for GridMapFigure {
    fn size(&self) -> (u32, u32) {
        let cols = self.columns.max(1) as u32;
        let w = (sz(40) + cols * 440 + grid_bar_width()).max(760);
        (w, 110 + self.rows() as u32 * 390)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let body = header(root, &self.title, &[], "")?;
        let (w, _) = root.dim_in_pixel();
        let legend_y = sz(22) as i32 + 22;
        if let Some(note) = &self.flag_note {
            let style = text_style(sz(14), Pos::new(HPos::Left, VPos::Center));
            let (nw, _) = root.estimate_text_size(note, &style).map_err(e)?;
            root.draw(&Text::new(
                note.clone(),
                (w as i32 - 16 - nw as i32, legend_y),
                style,
            ))
            .map_err(e)?;
        }
        draw_marker_legend(root, &self.legend, (16, legend_y))?;
        let (bw, _) = body.dim_in_pixel();
        let (maps, bar) = body.split_horizontally(bw.saturating_sub(grid_bar_width()));
        let (_, maps) = maps.split_horizontally(sz(40));
        let areas = maps.split_evenly((self.rows(), self.columns.max(1)));
        let (lo, hi) = self.range();
        let decimals = range_decimals(lo, hi);
        let (nx, ny) = (self.x_ticks.len().max(1), self.y_ticks.len().max(1));
        let mut extent: Option<(i32, i32)> = None;
        let last_row = self.rows() - 1;
        for (k, (panel, area)) in self.panels.iter().zip(&areas).enumerate() {
            let Some(panel) = panel else { continue };
            let (row, col) = (k / self.columns.max(1), k % self.columns.max(1));
            let mut chart = cell_chart(area, &panel.title, (nx, ny), [8, 26, 44, 46])?;
            for (r, cells) in panel.cells.iter().enumerate() {
                for (c, cell) in cells.iter().enumerate() {
                    let (x0, y0) = (c as f64, r as f64);
                    let flag = panel
                        .flagged
                        .get(r)
                        .and_then(|f| f.get(c))
                        .copied()
                        .unwrap_or(false);
                    let (fill, text, light_ink) = match cell {
                        Some(v) => {
                            let (color, light) = sequential((v - lo) / (hi - lo));
                            let mut t = format_number(*v, decimals);
                            if flag {
                                t.push('*');
                            }
                            (color, t, light)
                        }
                        None => (MISSING, "n/a".to_string(), false),
                    };
                    let ink = if light_ink { WHITE } else { BLACK };
                    // A preset marker in the cell: the value moves to the half the marker
                    // leaves free, so that neither hides the other.
                    let marker_in_cell = panel
                        .markers
                        .iter()
                        .find(|m| (x0..x0 + 1.0).contains(&m.x) && (y0..y0 + 1.0).contains(&m.y));
                    let text_at = match marker_in_cell {
                        Some(m) if m.y - y0 >= 0.5 => 0.22,
                        Some(_) => 0.78,
                        None => 0.5,
                    };
                    draw_cell(&mut chart, (x0, y0), fill, text, ink, 11, text_at)?;
                }
            }
            for m in &panel.markers {
                let (px, py) = chart.backend_coord(&(m.x, m.y));
                draw_marker(root, (px, py), m.shape, m.filled, 7)?;
                draw_label(
                    root,
                    m.label.clone(),
                    (px + 10, py - 10),
                    sz(11),
                    Pos::new(HPos::Left, VPos::Center),
                )?;
            }
            draw_cell_labels(root, &chart, &self.x_ticks, &self.y_ticks, false, sz(12))?;
            let (left, bottom) = chart.backend_coord(&(0.0, 0.0));
            let (right, top) = chart.backend_coord(&(nx as f64, ny as f64));
            extent = Some(extent.map_or((top, bottom), |(t, b)| (t.min(top), b.max(bottom))));
            if row == last_row || k + self.columns.max(1) >= self.panels.len() {
                draw_label(
                    root,
                    self.x_title.clone(),
                    ((left + right) / 2, bottom + sz(24) as i32),
                    sz(13),
                    Pos::new(HPos::Center, VPos::Top),
                )?;
            }
            if col == 0 {
                root.draw(&Text::new(
                    self.y_title.clone(),
                    (left - sz(48) as i32, (top + bottom) / 2),
                    text_style(sz(13), Pos::new(HPos::Center, VPos::Center))
                        .transform(FontTransform::Rotate270),
                ))
                .map_err(e)?;
            }
        }
        let (bx, _) = bar.get_base_pixel();
        let (top, bottom) = extent.unwrap_or((100, 300));
        // The bar spans the middle of the panels' height, at most 600 pixels.
        let mid = (top + bottom) / 2;
        let half = ((bottom - top) / 2).min(300);
        draw_sequential_bar(
            root,
            (bx + 10, mid - half, mid + half),
            (lo, hi),
            &self.value_label,
        )
    }
}

/// One series of points of a [`ScatterFigure`].
#[derive(Debug, Clone, PartialEq)]
pub struct ScatterSeries {
    /// Legend text.
    pub label: String,
    /// Colour.
    pub color: RGBColor,
    /// Filled (else hollow) markers.
    pub filled: bool,
    /// Points (x, y), both > 0 on log axes.
    pub points: Vec<(f64, f64)>,
}

/// One panel of a [`ScatterFigure`].
#[derive(Debug, Clone, PartialEq)]
pub struct ScatterPanel {
    /// Caption.
    pub title: String,
    /// Series, drawn in order.
    pub series: Vec<ScatterSeries>,
    /// Draw the line y = x.
    pub identity_line: bool,
    /// Vertical reference lines (x, label).
    pub x_references: Vec<(f64, String)>,
    /// A text in the panel's upper left corner (e.g. a correlation).
    pub note: String,
}

/// Scatter plots side by side on log-log axes (decade grid lines, labels 1-2-5 per decade).
#[derive(Debug, Clone, PartialEq)]
pub struct ScatterFigure {
    /// Figure title.
    pub title: String,
    /// x axis description (with unit).
    pub x_label: String,
    /// y axis description (with unit).
    pub y_label: String,
    /// Panels, left to right.
    pub panels: Vec<ScatterPanel>,
    /// Same square range on both axes in every panel (predicted vs measured).
    pub equal_axes: bool,
    /// What the marks mean, beside the legend (empty: nothing).
    pub key: String,
}

/// The log10 range covering `values` (> 0), widened to whole 1-2-5 steps.
fn log_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| *v > 0.0 && v.is_finite()) {
        lo = lo.min(v.log10());
        hi = hi.max(v.log10());
    }
    if !(lo.is_finite() && hi.is_finite()) {
        return (-3.0, 0.0);
    }
    let pad = 0.05 * (hi - lo).max(0.2);
    (lo - pad, hi + pad)
}

/// Tick values (1, 2, 5 per decade, fewer when the range spans many decades) inside
/// `lo..hi` (log10).
fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let mantissas: &[f64] = if hi - lo > 3.0 {
        &[1.0]
    } else {
        &[1.0, 2.0, 5.0]
    };
    let mut out = Vec::new();
    for decade in (lo.floor() as i32)..=(hi.ceil() as i32) {
        for m in mantissas {
            let v = m * 10f64.powi(decade);
            let l = v.log10();
            if l >= lo && l <= hi {
                out.push(v);
            }
        }
    }
    out
}

/// A tick value on a log axis: as few digits as it needs (`0.002`, `0.5`, `20`).
pub fn format_log_tick(v: f64) -> String {
    let decimals = (-v.log10().floor()).max(0.0) as usize;
    format_number(v, decimals)
}

impl Figure for ScatterFigure {
    fn size(&self) -> (u32, u32) {
        let n = self.panels.len().max(1) as u32;
        ((560 * n).max(760), 640)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let mut legend: Vec<SeriesStyle> = Vec::new();
        for s in self.panels.iter().flat_map(|p| &p.series) {
            if !legend.iter().any(|l| l.label == s.label) {
                legend.push(SeriesStyle {
                    label: s.label.clone(),
                    color: s.color,
                });
            }
        }
        let body = header(root, &self.title, &legend, &self.key)?;
        let areas = body.split_evenly((1, self.panels.len().max(1)));
        let all = |axis: usize| {
            self.panels
                .iter()
                .flat_map(|p| p.series.iter().flat_map(|s| &s.points))
                .map(move |p| if axis == 0 { p.0 } else { p.1 })
                .collect::<Vec<f64>>()
        };
        let shared = if self.equal_axes {
            let both: Vec<f64> = all(0).into_iter().chain(all(1)).collect();
            let r = log_range(both.into_iter());
            Some((r, r))
        } else {
            None
        };
        for (panel, area) in self.panels.iter().zip(&areas) {
            let ((x0, x1), (y0, y1)) = shared.unwrap_or_else(|| {
                let xs = panel
                    .series
                    .iter()
                    .flat_map(|s| s.points.iter().map(|p| p.0));
                let ys = panel
                    .series
                    .iter()
                    .flat_map(|s| s.points.iter().map(|p| p.1));
                (log_range(xs), log_range(ys))
            });
            let mut chart = ChartBuilder::on(area)
                .caption(&panel.title, (FONT, sz(16)))
                .margin(10)
                .margin_right(20)
                .x_label_area_size(sz(44))
                .y_label_area_size(sz(66))
                .build_cartesian_2d(x0..x1, y0..y1)
                .map_err(e)?;
            chart
                .configure_mesh()
                .disable_mesh()
                .x_labels(0)
                .y_labels(0)
                .x_desc(self.x_label.as_str())
                .y_desc(self.y_label.as_str())
                .axis_desc_style((FONT, sz(14)))
                .draw()
                .map_err(e)?;
            // Decade grid lines, each labelled at its axis: below the x axis, left of the y axis.
            let x_lines = log_ticks(x0, x1).into_iter().map(|v| {
                let l = v.log10();
                (
                    v,
                    [(l, y0), (l, y1)],
                    (0, 6),
                    Pos::new(HPos::Center, VPos::Top),
                )
            });
            let y_lines = log_ticks(y0, y1).into_iter().map(|v| {
                let l = v.log10();
                (
                    v,
                    [(x0, l), (x1, l)],
                    (-6, 0),
                    Pos::new(HPos::Right, VPos::Center),
                )
            });
            for (v, [start, end], (dx, dy), pos) in x_lines.chain(y_lines) {
                chart
                    .draw_series(LineSeries::new([start, end], GRID.stroke_width(1)))
                    .map_err(e)?;
                let (px, py) = chart.backend_coord(&start);
                draw_label(root, format_log_tick(v), (px + dx, py + dy), sz(12), pos)?;
            }
            if panel.identity_line {
                let (a, b) = (x0.max(y0), x1.min(y1));
                chart
                    .draw_series(LineSeries::new([(a, a), (b, b)], BLACK.stroke_width(1)))
                    .map_err(e)?;
                chart
                    .draw_series([Text::new(
                        "1:1".to_string(),
                        (b - 0.02 * (b - a), b - 0.02 * (b - a)),
                        text_style(sz(12), Pos::new(HPos::Right, VPos::Bottom)),
                    )])
                    .map_err(e)?;
            }
            for (i, (x, label)) in panel.x_references.iter().enumerate() {
                if *x <= 0.0 {
                    continue;
                }
                let l = x.log10();
                if l < x0 || l > x1 {
                    continue;
                }
                chart
                    .draw_series(LineSeries::new(
                        [(l, y0), (l, y1)],
                        BLACK.mix(0.5).stroke_width(1),
                    ))
                    .map_err(e)?;
                // Staggered rows, so that marks close together stay legible; a label in the
                // right half of the panel is written to the left of its line.
                let right_half = l > 0.5 * (x0 + x1);
                let (dx, h) = if right_half {
                    (-0.01 * (x1 - x0), HPos::Right)
                } else {
                    (0.01 * (x1 - x0), HPos::Left)
                };
                // The first line (the panel's own reference, e.g. resonance) is labelled at the
                // bottom, the others in up to 14 staggered rows from the top.
                let (y, v) = if i == 0 {
                    (y0 + 0.03 * (y1 - y0), VPos::Bottom)
                } else {
                    (
                        y1 - (0.09 + 0.05 * ((i - 1) % 14) as f64) * (y1 - y0),
                        VPos::Top,
                    )
                };
                chart
                    .draw_series([Text::new(
                        label.clone(),
                        (l + dx, y),
                        text_style(sz(12), Pos::new(h, v)),
                    )])
                    .map_err(e)?;
            }
            // A dense panel (hundreds of points) draws smaller, lighter points, so that
            // where they pile up shows as depth of colour instead of one blot.
            let points: usize = panel.series.iter().map(|s| s.points.len()).sum();
            let (radius, fill) = if points > 400 { (2, 0.35) } else { (3, 0.8) };
            for s in &panel.series {
                let style = if s.filled {
                    s.color.mix(fill).filled()
                } else {
                    s.color.mix(fill.max(0.6)).stroke_width(1)
                };
                chart
                    .draw_series(
                        s.points
                            .iter()
                            .filter(|(x, y)| *x > 0.0 && *y > 0.0)
                            .map(|(x, y)| Circle::new((x.log10(), y.log10()), radius, style)),
                    )
                    .map_err(e)?;
            }
            // The note, one line per `\n`.
            for (k, line) in panel.note.lines().enumerate() {
                chart
                    .draw_series([Text::new(
                        line.to_string(),
                        (
                            x0 + 0.02 * (x1 - x0),
                            y1 - (0.03 + 0.06 * k as f64) * (y1 - y0),
                        ),
                        text_style(sz(13), Pos::new(HPos::Left, VPos::Top)),
                    )])
                    .map_err(e)?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn diverging_colours_and_formats() {
        assert_eq!(diverging(0.0), RGBColor(255, 255, 255));
        assert_eq!(diverging(1.0), RGBColor(214, 39, 40));
        assert_eq!(diverging(-2.0), RGBColor(33, 102, 172));
        assert_eq!(format_delta(1.234, 5.0), "+1.23");
        assert_eq!(format_delta(-0.01234, 0.05), "-0.0123");
        // Never "-0.0" nor "+0.0".
        assert_eq!(format_delta(-0.0001, 5.0), "0.00");
        assert_eq!(format_delta(0.0001, 5.0), "0.00");
        assert_eq!(format_delta(0.0, 0.05), "0.0000");
        assert_eq!(format_number(-0.04, 1), "0.0");
        assert_eq!(format_number(-0.06, 1), "-0.1");
        assert_eq!(tick_decimals(60.0), 0);
        assert_eq!(tick_decimals(0.12), 2);
    }
}

#[cfg(test)]
mod nice_tests {
    use super::{nice_ceil, nice_range};

    #[test]
    fn colour_bar_ends_are_round_numbers_covering_the_values() {
        assert_eq!(nice_ceil(9.7), 10.0);
        assert_eq!(nice_ceil(24.9), 25.0);
        assert!((nice_ceil(0.013) - 0.02).abs() < 1e-15);
        assert_eq!(nice_ceil(2.0), 2.0);
        let close = |a: (f64, f64, f64), b: (f64, f64, f64)| {
            (a.0 - b.0).abs() < 1e-12 && (a.1 - b.1).abs() < 1e-12 && (a.2 - b.2).abs() < 1e-12
        };
        assert!(close(nice_range(0.013, 0.487), (0.0, 0.5, 0.1)));
        assert!(close(nice_range(-3.2, 9.7), (-5.0, 10.0, 5.0)));
        for (lo, hi) in [(0.0123, 0.0456), (-0.7, 0.2), (3.0, 97.0), (1e-4, 2e-4)] {
            let (a, b, step) = nice_range(lo, hi);
            assert!(
                a <= lo && b >= hi && b - a <= 3.0 * (hi - lo),
                "{lo} {hi}: {a} {b}"
            );
            assert!((nice_ceil(step) - step).abs() <= 1e-9 * step, "{step}");
            let n = (b - a) / step;
            assert!(
                (n - n.round()).abs() < 1e-6 && (2.0..=10.0).contains(&n.round()),
                "{n}"
            );
        }
    }
}
