//! Figures of the experiments: the letter's Fig. 1 (bar charts with standard-deviation whiskers),
//! the sampled paths of each method, and a single plan.
//!
//! Every figure is drawn once per backend: SVG into a string (written atomically), PNG at twice
//! the SVG's pixel size (`PNG_SCALE`) through a temporary `<stem>.tmp.png` renamed into place,
//! since plotters encodes PNG only to a file and re-exports no encoder.

use std::fs;
use std::path::Path;

use anyhow::{Context, Result, ensure};
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::report::write_atomic;

/// One bar of a panel: a method's mean and standard deviation of a metric.
#[derive(Debug, Clone, PartialEq)]
pub struct Bar {
    /// Method name (`random`, `as`, `as-fl`, ...), also the x tick label and the colour key.
    pub label: String,
    /// Mean of the metric; a non-finite mean omits the bar and prints "n/a".
    pub mean: f64,
    /// Standard deviation, drawn as a whisker `mean +- std`; non-finite or 0: no whisker.
    pub std: f64,
    /// Text drawn above the bar, e.g. `"+35.2 %"`.
    pub annotation: Option<String>,
}

/// One bar chart of Fig. 1.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// Title above the chart, e.g. `"RMS(e_f)"`.
    pub title: String,
    /// Label of the y axis, with its unit.
    pub y_label: String,
    /// The bars, left to right.
    pub bars: Vec<Bar>,
}

/// The sampled positions of every path planned by one method.
#[derive(Debug, Clone, PartialEq)]
pub struct PathSet {
    /// Method name: panel title and colour key.
    pub method: String,
    /// Paths as sampled positions `(x, y)` in m.
    pub paths: Vec<Vec<[f64; 2]>>,
}

/// PNG pixels per SVG pixel.
const PNG_SCALE: f64 = 2.0;
const FONT: &str = "sans-serif";
const BAR_PANEL_SIZE: (f64, f64) = (520.0, 440.0);
const PATH_PANEL_WIDTH: f64 = 420.0;

/// Three panels side by side like the letter's Fig. 1: RMS of the final error,
/// `lambda_min(P^-1(t_f))`, solve time (any number of panels works). Writes `svg_path` and
/// `png_path`.
pub fn fig1(panels: &[Panel], svg_path: &Path, png_path: &Path) -> Result<()> {
    ensure!(!panels.is_empty(), "fig1: no panel to draw");
    // Wider panels for more bars, so that the method names stay legible.
    let most_bars = panels.iter().map(|p| p.bars.len()).max().unwrap_or(0) as f64;
    let panel_width = BAR_PANEL_SIZE.0.max(130.0 + 95.0 * most_bars);
    let size = |s: f64| (px(s, panel_width * panels.len() as f64), px(s, BAR_PANEL_SIZE.1));
    let svg = svg_string(size(1.0), |root| draw_bar_panels(root, panels, 1.0))?;
    write_atomic(svg_path, svg.as_bytes())?;
    write_png(png_path, size(PNG_SCALE), |root| draw_bar_panels(root, panels, PNG_SCALE))
}

/// One panel per method (up to three per row): every path of that method, the markers as filled
/// circles, the state box `bounds = ((x_lo, x_hi), (y_lo, y_hi))` in m as a rectangle, the start
/// of the paths as a cross. Writes `svg_path` and `png_path`.
pub fn paths_figure(
    sets: &[PathSet],
    markers: &[[f64; 2]],
    bounds: ([f64; 2], [f64; 2]),
    svg_path: &Path,
    png_path: &Path,
) -> Result<()> {
    ensure!(!sets.is_empty(), "paths figure: no method to draw");
    let view = View::new(bounds, sets.iter().flat_map(|s| s.paths.iter().flatten()).chain(markers));
    let columns = sets.len().min(3);
    let rows = sets.len().div_ceil(columns);
    let panel_height = view.panel_height(PATH_PANEL_WIDTH);
    let size = |s: f64| (px(s, PATH_PANEL_WIDTH * columns as f64), px(s, panel_height * rows as f64));
    let (rows_columns, view) = ((rows, columns), &view);
    let svg = svg_string(size(1.0), |root| draw_path_panels(root, rows_columns, sets, markers, view, 1.0))?;
    write_atomic(svg_path, svg.as_bytes())?;
    write_png(png_path, size(PNG_SCALE), |root| draw_path_panels(root, rows_columns, sets, markers, view, PNG_SCALE))
}

fn draw_path_panels<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    rows_columns: (usize, usize),
    sets: &[PathSet],
    markers: &[[f64; 2]],
    view: &View,
    s: f64,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    for (set, area) in sets.iter().zip(root.split_evenly(rows_columns)) {
        let color = method_color(&set.method).mix(0.55);
        let paths: Vec<Line<'_>> =
            set.paths.iter().map(|p| Line { points: p, color, width: 1.0, dashed: false, label: None }).collect();
        let count = set.paths.len();
        let title = format!("{} ({count} path{})", set.method, if count == 1 { "" } else { "s" });
        let starts = distinct_starts(&set.paths);
        draw_map(&area, &title, view, &paths, markers, &starts, s)?;
    }
    Ok(())
}

/// A single plan: planned path solid, initial guess dashed, markers, the state box and the start;
/// SVG only (used by `flatsense plan --svg`).
pub fn plan_figure(
    planned: &[[f64; 2]],
    initial_guess: &[[f64; 2]],
    markers: &[[f64; 2]],
    bounds: ([f64; 2], [f64; 2]),
    svg_path: &Path,
) -> Result<()> {
    let view = View::new(bounds, planned.iter().chain(initial_guess).chain(markers));
    let width = 560.0;
    let size = (px(1.0, width), px(1.0, view.panel_height(width)));
    let lines = [
        Line {
            points: initial_guess,
            color: RGBColor(110, 110, 110).to_rgba(),
            width: 1.5,
            dashed: true,
            label: Some("initial guess"),
        },
        Line {
            points: planned,
            color: RGBColor(31, 119, 180).to_rgba(),
            width: 2.0,
            dashed: false,
            label: Some("planned"),
        },
    ];
    let starts: Vec<[f64; 2]> = planned.first().into_iter().copied().collect();
    let svg = svg_string(size, |root| draw_map(root, "plan", &view, &lines, markers, &starts, 1.0))?;
    write_atomic(svg_path, svg.as_bytes())
}

/// The colour of a method, the same in every panel and figure: random grey, as blue, as-fl
/// orange, as-fl-brunovsky green, as-fl-corrected purple (matplotlib's "tab" colours); other
/// labels get a palette colour chosen by a hash of the label.
pub fn method_color(label: &str) -> RGBColor {
    const PALETTE: [RGBColor; 5] = [
        RGBColor(214, 39, 40),   // red
        RGBColor(140, 86, 75),   // brown
        RGBColor(227, 119, 194), // pink
        RGBColor(188, 189, 34),  // olive
        RGBColor(23, 190, 207),  // cyan
    ];
    match label.trim().to_ascii_lowercase().as_str() {
        "random" => RGBColor(127, 127, 127),
        "as" => RGBColor(31, 119, 180),
        "as-fl" => RGBColor(255, 127, 14),
        "as-fl-brunovsky" => RGBColor(44, 160, 44),
        "as-fl-corrected" => RGBColor(148, 103, 189),
        other => {
            // FNV-1a: stable across runs and platforms, unlike std's hasher.
            let hash =
                other.bytes().fold(0xcbf2_9ce4_8422_2325_u64, |h, b| (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3));
            PALETTE[(hash % PALETTE.len() as u64) as usize]
        }
    }
}

/// Pixels at scale `s`, at least 1.
fn px(s: f64, v: f64) -> u32 {
    (v * s).round().max(1.0) as u32
}

/// Renders into an SVG string of `size` pixels.
fn svg_string(
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<SVGBackend<'_>, Shift>) -> Result<()>,
) -> Result<String> {
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, size).into_drawing_area();
        root.fill(&WHITE)?;
        draw(&root)?;
        root.present()?;
    }
    Ok(text)
}

/// Renders a PNG of `size` pixels into `<stem>.tmp.png` beside `path`, then renames it to `path`.
fn write_png(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<BitMapBackend<'_>, Shift>) -> Result<()>,
) -> Result<()> {
    ensure!(path.file_name().is_some(), "{} is not a file path", path.display());
    // The extension tells plotters' encoder to write PNG.
    let tmp = path.with_extension("tmp.png");
    let rendered = (|| -> Result<()> {
        let root = BitMapBackend::new(&tmp, size).into_drawing_area();
        root.fill(&WHITE)?;
        draw(&root)?;
        root.present()?;
        Ok(())
    })()
    .and_then(|()| Ok(fs::rename(&tmp, path)?));
    if rendered.is_err() {
        // Best effort: the temporary file may not exist.
        let _ = fs::remove_file(&tmp);
    }
    rendered.with_context(|| format!("cannot write {}", path.display()))
}

fn draw_bar_panels<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, panels: &[Panel], s: f64) -> Result<()>
where
    DB::ErrorType: 'static,
{
    for (panel, area) in panels.iter().zip(root.split_evenly((1, panels.len()))) {
        draw_bar_panel(&area, panel, s)?;
    }
    Ok(())
}

/// The y range of a bar chart: 0 and every `mean +- std`, with headroom for the annotations.
fn bar_range(bars: &[Bar]) -> (f64, f64) {
    let (mut lo, mut hi) = (0.0_f64, 0.0_f64);
    for bar in bars.iter().filter(|b| b.mean.is_finite()) {
        let std = whisker(bar);
        lo = lo.min(bar.mean - std);
        hi = hi.max(bar.mean + std);
    }
    let span = hi - lo;
    if !span.is_finite() || span <= 0.0 {
        return (0.0, 1.0);
    }
    let lo = if lo < 0.0 { lo - 0.12 * span } else { lo };
    (lo, hi + 0.12 * span)
}

/// Half-length of the whisker: the standard deviation when finite, else 0.
fn whisker(bar: &Bar) -> f64 {
    if bar.std.is_finite() { bar.std.abs() } else { 0.0 }
}

fn draw_bar_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, panel: &Panel, s: f64) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let n = panel.bars.len();
    let (y_lo, y_hi) = bar_range(&panel.bars);
    let x_range = -0.5..(n.max(1) as f64 - 0.5);
    let x_label_area = 44.0;
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, (FONT, 20.0 * s))
        .margin(px(s, 12.0))
        .x_label_area_size(px(s, x_label_area))
        .y_label_area_size(px(s, 62.0))
        .build_cartesian_2d(x_range, y_lo..y_hi)?;
    let y_formatter = |y: &f64| format_tick(*y);
    chart
        .configure_mesh()
        .disable_x_mesh()
        .light_line_style(TRANSPARENT)
        .bold_line_style(BLACK.mix(0.12))
        // The method names are drawn below, one under each bar.
        .x_labels(0)
        .y_labels(6)
        .y_label_formatter(&y_formatter)
        .y_desc(panel.y_label.as_str())
        .label_style((FONT, 14.0 * s))
        .axis_desc_style((FONT, 16.0 * s))
        .draw()?;
    draw_bar_labels(area, &chart, &panel.bars, y_lo, s)?;

    let text = |size: f64| TextStyle::from((FONT, size * s).into_font()).pos(Pos::new(HPos::Center, VPos::Bottom));
    let pad = 0.015 * (y_hi - y_lo);
    let half_width = 0.32;
    let cap = 0.1;
    let baseline = 0.0_f64.clamp(y_lo, y_hi);
    for (i, bar) in panel.bars.iter().enumerate() {
        let x = i as f64;
        if !bar.mean.is_finite() {
            chart.draw_series([Text::new("n/a".to_owned(), (x, baseline + pad), text(14.0))])?;
            continue;
        }
        let color = method_color(&bar.label);
        chart.draw_series([
            Rectangle::new([(x - half_width, baseline), (x + half_width, bar.mean)], color.mix(0.85).filled()),
            Rectangle::new([(x - half_width, baseline), (x + half_width, bar.mean)], color.stroke_width(px(s, 1.0))),
        ])?;
        let std = whisker(bar);
        if std > 0.0 {
            let (lo, hi) = (bar.mean - std, bar.mean + std);
            let style = BLACK.stroke_width(px(s, 1.5));
            chart.draw_series([
                PathElement::new(vec![(x, lo), (x, hi)], style),
                PathElement::new(vec![(x - cap, hi), (x + cap, hi)], style),
                PathElement::new(vec![(x - cap, lo), (x + cap, lo)], style),
            ])?;
        }
        if let Some(annotation) = &bar.annotation {
            let top = bar.mean.max(bar.mean + std).max(baseline);
            chart.draw_series([Text::new(annotation.clone(), (x, top + pad), text(14.0))])?;
        }
    }
    if n == 0 {
        chart.draw_series([Text::new("no data".to_owned(), (0.0, 0.5 * (y_lo + y_hi)), text(16.0))])?;
    }
    Ok(())
}

/// The method names under the bars: one line when it fits between the bar centres, else split at
/// the separator nearest its middle; all in the largest common font size that fits (at least 60 %
/// of the tick font).
fn draw_bar_labels<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    chart: &ChartContext<'_, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    bars: &[Bar],
    y_lo: f64,
    s: f64,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    if bars.is_empty() {
        return Ok(());
    }
    let size = 14.0 * s;
    let slot = 0.92 * f64::from((chart.backend_coord(&(1.0, y_lo)).0 - chart.backend_coord(&(0.0, y_lo)).0).abs());
    let widest = |lines: &[String], size: f64| -> Result<f64> {
        let style = TextStyle::from((FONT, size).into_font());
        let mut widest = 0.0_f64;
        for line in lines {
            widest = widest.max(f64::from(area.estimate_text_size(line, &style)?.0));
        }
        Ok(widest)
    };
    let mut labels = Vec::with_capacity(bars.len());
    let mut scale = 1.0_f64;
    for bar in bars {
        let mut lines = vec![bar.label.clone()];
        if widest(&lines, size)? > slot
            && let Some(split) = split_near_middle(&bar.label)
        {
            lines = split;
        }
        let width = widest(&lines, size)?;
        if width > slot {
            scale = scale.min(slot / width);
        }
        labels.push(lines);
    }
    let size = size * scale.max(0.6);
    let style = TextStyle::from((FONT, size).into_font()).pos(Pos::new(HPos::Center, VPos::Top));
    let (base_x, base_y) = area.get_base_pixel();
    for (i, lines) in labels.iter().enumerate() {
        let (x, y) = chart.backend_coord(&(i as f64, y_lo));
        for (k, line) in lines.iter().enumerate() {
            let dy = px(s, 6.0) as i32 + (k as f64 * 1.15 * size).round() as i32;
            area.draw(&Text::new(line.clone(), (x - base_x, y - base_y + dy), style.clone()))?;
        }
    }
    Ok(())
}

/// `label` split in two lines after the `-`, `_` or space nearest its middle.
fn split_near_middle(label: &str) -> Option<Vec<String>> {
    let middle = label.chars().count() as f64 / 2.0;
    let (at, _) = label
        .char_indices()
        .enumerate()
        .filter(|(_, (_, c))| matches!(c, '-' | '_' | ' '))
        .min_by(|(a, _), (b, _)| (*a as f64 + 0.5 - middle).abs().total_cmp(&(*b as f64 + 0.5 - middle).abs()))
        .map(|(_, (byte, c))| (byte + c.len_utf8(), c))?;
    let (first, second) = label.split_at(at);
    (!first.trim().is_empty() && !second.trim().is_empty())
        .then(|| vec![first.trim_end().to_owned(), second.to_owned()])
}

/// A tick value with at most 4 significant digits, scientific outside `[1e-3, 1e5)`.
fn format_tick(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        return "0".to_owned();
    }
    if !(1e-3..1e5).contains(&a) {
        let scientific = format!("{v:.2e}");
        return match scientific.split_once('e') {
            Some((mantissa, exponent)) if mantissa.contains('.') => {
                format!("{}e{exponent}", mantissa.trim_end_matches('0').trim_end_matches('.'))
            }
            _ => scientific,
        };
    }
    let decimals = (3 - a.log10().floor() as i32).max(0) as usize;
    let text = format!("{v:.decimals$}");
    if text.contains('.') { text.trim_end_matches('0').trim_end_matches('.').to_owned() } else { text }
}

/// The plotted region of a map: the state box, widened to hold every finite point, plus a margin.
struct View {
    x: (f64, f64),
    y: (f64, f64),
    /// Corners `[lo, hi]` of the state box, when both of its intervals are valid.
    state_box: Option<[[f64; 2]; 2]>,
}

impl View {
    fn new<'a>(bounds: ([f64; 2], [f64; 2]), points: impl Iterator<Item = &'a [f64; 2]>) -> Self {
        let valid = |[lo, hi]: [f64; 2]| lo.is_finite() && hi.is_finite() && lo < hi;
        let mut x = if valid(bounds.0) { (bounds.0[0], bounds.0[1]) } else { (f64::INFINITY, f64::NEG_INFINITY) };
        let mut y = if valid(bounds.1) { (bounds.1[0], bounds.1[1]) } else { (f64::INFINITY, f64::NEG_INFINITY) };
        for p in points.filter(|p| p[0].is_finite() && p[1].is_finite()) {
            x = (x.0.min(p[0]), x.1.max(p[0]));
            y = (y.0.min(p[1]), y.1.max(p[1]));
        }
        let widen = |(lo, hi): (f64, f64)| {
            if !(lo.is_finite() && hi.is_finite()) {
                (-1.0, 1.0)
            } else if hi - lo <= 0.0 {
                (lo - 1.0, hi + 1.0)
            } else {
                let margin = 0.04 * (hi - lo);
                (lo - margin, hi + margin)
            }
        };
        let state_box =
            (valid(bounds.0) && valid(bounds.1)).then_some([[bounds.0[0], bounds.1[0]], [bounds.0[1], bounds.1[1]]]);
        Self { x: widen(x), y: widen(y), state_box }
    }

    /// Panel height for `width` so that metres have about the same length on both axes
    /// (aspect clamped to [1/3, 3]); label areas and caption included.
    fn panel_height(&self, width: f64) -> f64 {
        let aspect = ((self.y.1 - self.y.0) / (self.x.1 - self.x.0)).clamp(1.0 / 3.0, 3.0);
        let plot_width = width - MAP_Y_LABEL_AREA - 2.0 * MAP_MARGIN;
        plot_width * aspect + MAP_X_LABEL_AREA + MAP_CAPTION + 2.0 * MAP_MARGIN
    }
}

const MAP_MARGIN: f64 = 10.0;
const MAP_X_LABEL_AREA: f64 = 40.0;
const MAP_Y_LABEL_AREA: f64 = 50.0;
const MAP_CAPTION: f64 = 30.0;

/// A polyline of a map.
struct Line<'a> {
    points: &'a [[f64; 2]],
    color: RGBAColor,
    width: f64,
    dashed: bool,
    label: Option<&'a str>,
}

/// The first point of every path, without repeats.
fn distinct_starts(paths: &[Vec<[f64; 2]>]) -> Vec<[f64; 2]> {
    let mut starts: Vec<[f64; 2]> = Vec::new();
    for start in paths.iter().filter_map(|p| p.first()) {
        let close = |q: &[f64; 2]| (q[0] - start[0]).abs() < 1e-9 && (q[1] - start[1]).abs() < 1e-9;
        if !starts.iter().any(close) {
            starts.push(*start);
        }
    }
    starts
}

/// The maximal runs of finite points of `points`.
fn finite_runs(points: &[[f64; 2]]) -> impl Iterator<Item = Vec<(f64, f64)>> + '_ {
    points
        .split(|p| !(p[0].is_finite() && p[1].is_finite()))
        .filter(|run| !run.is_empty())
        .map(|run| run.iter().map(|p| (p[0], p[1])).collect())
}

fn draw_map<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    view: &View,
    lines: &[Line<'_>],
    markers: &[[f64; 2]],
    starts: &[[f64; 2]],
    s: f64,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FONT, 18.0 * s))
        .margin(px(s, MAP_MARGIN))
        .x_label_area_size(px(s, MAP_X_LABEL_AREA))
        .y_label_area_size(px(s, MAP_Y_LABEL_AREA))
        .build_cartesian_2d(view.x.0..view.x.1, view.y.0..view.y.1)?;
    let tick = |v: &f64| format_tick(*v);
    chart
        .configure_mesh()
        .light_line_style(TRANSPARENT)
        .bold_line_style(BLACK.mix(0.08))
        .x_labels(6)
        .y_labels(6)
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .x_desc("x [m]")
        .y_desc("y [m]")
        .label_style((FONT, 13.0 * s))
        .axis_desc_style((FONT, 14.0 * s))
        .draw()?;
    if let Some([lo, hi]) = view.state_box {
        chart.draw_series([Rectangle::new([(lo[0], lo[1]), (hi[0], hi[1])], BLACK.stroke_width(px(s, 1.5)))])?;
    }

    let mut any_label = false;
    for line in lines {
        let style = line.color.stroke_width(px(s, line.width));
        let mut first = true;
        for run in finite_runs(line.points) {
            let annotated = if line.dashed {
                chart.draw_series(DashedLineSeries::new(run, px(s, 6.0), px(s, 4.0), style))?
            } else {
                chart.draw_series(LineSeries::new(run, style))?
            };
            if let (Some(label), true) = (line.label, first) {
                any_label = true;
                let (w, color) = (px(s, 24.0) as i32, line.color);
                annotated
                    .label(label)
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + w, y)], color.stroke_width(px(s, 2.0))));
            }
            first = false;
        }
    }
    chart.draw_series(
        markers
            .iter()
            .filter(|m| m[0].is_finite() && m[1].is_finite())
            .map(|m| Circle::new((m[0], m[1]), px(s, 5.0), BLACK.filled())),
    )?;
    chart.draw_series(starts.iter().map(|p| Cross::new((p[0], p[1]), px(s, 6.0), BLACK.stroke_width(px(s, 2.0)))))?;
    if any_label {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.4))
            .label_font((FONT, 13.0 * s))
            .draw()?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    const PNG_SIGNATURE: [u8; 8] = [0x89, b'P', b'N', b'G', 0x0D, 0x0A, 0x1A, 0x0A];

    fn unique_dir(name: &str) -> PathBuf {
        let nanos = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_nanos());
        let dir = std::env::temp_dir().join(format!("flatsense-figures-{name}-{}-{nanos}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn bar(label: &str, mean: f64, std: f64, annotation: Option<&str>) -> Bar {
        Bar { label: label.to_owned(), mean, std, annotation: annotation.map(str::to_owned) }
    }

    fn letter_like_panels() -> Vec<Panel> {
        vec![
            Panel {
                title: "RMS(e_f)".to_owned(),
                y_label: "RMS(e_f) [m, rad]".to_owned(),
                bars: vec![
                    bar("random", 0.52, 0.21, None),
                    bar("as", 0.34, 0.08, Some("+34.6 %")),
                    bar("as-fl", 0.33, 0.09, Some("+36.5 %")),
                ],
            },
            Panel {
                title: "lambda_min(P^-1(t_f))".to_owned(),
                y_label: "lambda_min [1/m^2]".to_owned(),
                bars: vec![
                    bar("random", 41.0, 12.0, None),
                    bar("as", 88.0, 9.5, Some("+114.6 %")),
                    bar("as-fl", 86.0, 10.1, Some("+109.8 %")),
                ],
            },
            Panel {
                title: "solve time".to_owned(),
                y_label: "time [s]".to_owned(),
                bars: vec![bar("as", 2.4, 0.6, None), bar("as-fl", 0.9, 0.2, Some("+62.5 %"))],
            },
        ]
    }

    /// The SVG is one `<svg>` element with balanced `<text>` elements and no raw `<` in text.
    fn assert_svg_like(svg: &str) {
        assert!(svg.starts_with("<svg"), "{}", &svg[..svg.len().min(80)]);
        assert!(svg.trim_end().ends_with("</svg>"));
        assert_eq!(svg.matches("<svg").count(), 1);
        assert_eq!(svg.matches("<text").count(), svg.matches("</text>").count());
        assert!(svg.matches("<text").count() > 0);
    }

    fn assert_png(path: &Path) {
        let bytes = fs::read(path).unwrap();
        assert!(bytes.len() > 1000, "{} bytes", bytes.len());
        assert_eq!(bytes[..8], PNG_SIGNATURE);
    }

    fn assert_only_files(dir: &Path, expected: &[&str]) {
        let mut names: Vec<String> =
            fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        names.sort();
        let mut expected: Vec<String> = expected.iter().map(|s| (*s).to_owned()).collect();
        expected.sort();
        assert_eq!(names, expected);
    }

    #[test]
    fn fig1_writes_svg_with_labels_and_png() {
        let dir = unique_dir("fig1");
        let (svg_path, png_path) = (dir.join("fig1.svg"), dir.join("fig1.png"));
        fig1(&letter_like_panels(), &svg_path, &png_path).unwrap();
        let svg = fs::read_to_string(&svg_path).unwrap();
        assert_svg_like(&svg);
        for label in [
            "RMS(e_f)",
            "lambda_min(P^-1(t_f))",
            "solve time",
            "time [s]",
            "random",
            "as-fl",
            "+34.6 %",
            "+114.6 %",
            "+62.5 %",
        ] {
            assert!(svg.contains(label), "{label} missing");
        }
        // Bars in the methods' colours: as blue, as-fl orange, random grey.
        for color in ["#1F77B4", "#FF7F0E", "#7F7F7F"] {
            assert!(svg.to_uppercase().contains(color), "{color} missing");
        }
        assert_png(&png_path);
        assert_only_files(&dir, &["fig1.png", "fig1.svg"]);
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn fig1_escapes_labels() {
        let dir = unique_dir("escape");
        let panels = vec![Panel {
            title: "a<b & c".to_owned(),
            y_label: "y".to_owned(),
            bars: vec![bar("x<y", 1.0, 0.1, Some("<1 %"))],
        }];
        fig1(&panels, &dir.join("f.svg"), &dir.join("f.png")).unwrap();
        let svg = fs::read_to_string(dir.join("f.svg")).unwrap();
        assert_svg_like(&svg);
        assert!(svg.contains("a&lt;b &amp; c") && svg.contains("x&lt;y") && svg.contains("&lt;1 %"));
        assert!(!svg.contains("a<b") && !svg.contains("<1 %"));
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn fig1_degenerate_inputs_do_not_panic() {
        let dir = unique_dir("degenerate");
        let panels = vec![
            Panel { title: "empty".to_owned(), y_label: "y".to_owned(), bars: vec![] },
            Panel {
                title: "zeros".to_owned(),
                y_label: "y".to_owned(),
                bars: vec![bar("random", 0.0, 0.0, Some("0 %")), bar("as", 0.0, 0.0, None)],
            },
            Panel {
                title: "odd".to_owned(),
                y_label: "y".to_owned(),
                bars: vec![
                    bar("random", f64::NAN, 1.0, Some("+1 %")),
                    bar("as", f64::INFINITY, 0.0, None),
                    bar("as-fl", -2.0, f64::NAN, Some("-3 %")),
                    bar("unknown-method", 1e9, 1e9, None),
                    bar("as-fl-corrected", 3.0, -0.5, None),
                ],
            },
        ];
        let (svg_path, png_path) = (dir.join("d.svg"), dir.join("d.png"));
        fig1(&panels, &svg_path, &png_path).unwrap();
        let svg = fs::read_to_string(&svg_path).unwrap();
        assert_svg_like(&svg);
        assert!(svg.contains("no data"));
        assert_eq!(svg.matches(">n/a<").count() + svg.matches(">\nn/a\n<").count(), 2, "NaN and inf means print n/a");
        assert_png(&png_path);
        assert!(fig1(&[], &svg_path, &png_path).is_err());
        assert_only_files(&dir, &["d.png", "d.svg"]);
        fs::remove_dir_all(&dir).unwrap();
    }

    fn circle(center: [f64; 2], radius: f64, phase: f64) -> Vec<[f64; 2]> {
        (0..=100)
            .map(|k| {
                let t = phase + k as f64 * 0.06;
                [center[0] + radius * t.cos(), center[1] + radius * t.sin()]
            })
            .collect()
    }

    #[test]
    fn paths_figure_writes_svg_and_png() {
        let dir = unique_dir("paths");
        let sets = vec![
            PathSet {
                method: "random".to_owned(),
                paths: (0..5).map(|i| circle([8.0, 5.0], 2.0 + i as f64, 0.0)).collect(),
            },
            PathSet { method: "as".to_owned(), paths: (0..3).map(|i| circle([6.0, 4.0], 4.0, i as f64)).collect() },
            PathSet { method: "as-fl".to_owned(), paths: vec![circle([5.0, 5.0], 3.0, 0.5)] },
        ];
        let markers = [[0.0, 0.0], [0.0, 5.0]];
        let (svg_path, png_path) = (dir.join("paths.svg"), dir.join("paths.png"));
        paths_figure(&sets, &markers, ([0.0, 15.0], [0.0, 15.0]), &svg_path, &png_path).unwrap();
        let svg = fs::read_to_string(&svg_path).unwrap();
        assert_svg_like(&svg);
        for label in ["random (5 paths)", "as (3 paths)", "as-fl (1 path)", "x [m]", "y [m]"] {
            assert!(svg.contains(label), "{label} missing");
        }
        // Two markers in each of the three panels.
        assert_eq!(svg.matches("<circle").count(), 6);
        assert_png(&png_path);
        assert_only_files(&dir, &["paths.png", "paths.svg"]);
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn paths_figure_degenerate_inputs_do_not_panic() {
        let dir = unique_dir("paths-degenerate");
        let sets = vec![
            PathSet { method: "random".to_owned(), paths: vec![] },
            PathSet {
                method: "as".to_owned(),
                paths: vec![vec![], vec![[1.0, 1.0]], vec![[1.0, 1.0], [f64::NAN, 2.0], [3.0, 3.0], [4.0, 2.0]]],
            },
        ];
        let (svg_path, png_path) = (dir.join("p.svg"), dir.join("p.png"));
        // Invalid bounds fall back to the data.
        paths_figure(&sets, &[], ([5.0, 5.0], [f64::NAN, 1.0]), &svg_path, &png_path).unwrap();
        assert_svg_like(&fs::read_to_string(&svg_path).unwrap());
        assert_png(&png_path);
        // No data at all.
        let empty = [PathSet { method: "x".to_owned(), paths: vec![] }];
        paths_figure(&empty, &[], ([1.0, 0.0], [0.0, 0.0]), &svg_path, &png_path).unwrap();
        assert!(paths_figure(&[], &[], ([0.0, 1.0], [0.0, 1.0]), &svg_path, &png_path).is_err());
        assert_only_files(&dir, &["p.png", "p.svg"]);
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn plan_figure_has_legend_and_dashes() {
        let dir = unique_dir("plan");
        let path = dir.join("plan.svg");
        let guess: Vec<[f64; 2]> = (0..=20).map(|k| [14.0 - 0.5 * k as f64, 1.0 + 0.2 * k as f64]).collect();
        plan_figure(
            &circle([8.0, 4.0], 3.0, 0.0),
            &guess,
            &[[0.0, 0.0], [0.0, 5.0]],
            ([0.0, 15.0], [0.0, 15.0]),
            &path,
        )
        .unwrap();
        let svg = fs::read_to_string(&path).unwrap();
        assert_svg_like(&svg);
        assert!(svg.contains("planned") && svg.contains("initial guess"));
        // The dashed guess is many short segments; the planned path one polyline.
        assert!(svg.matches("<polyline").count() > 10);
        assert_only_files(&dir, &["plan.svg"]);
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn method_colours_are_fixed_and_stable() {
        assert_eq!(method_color("random"), RGBColor(127, 127, 127));
        assert_eq!(method_color("AS"), RGBColor(31, 119, 180));
        assert_eq!(method_color("as-fl"), RGBColor(255, 127, 14));
        assert_eq!(method_color("as-fl-brunovsky"), RGBColor(44, 160, 44));
        assert_eq!(method_color("as-fl-corrected"), RGBColor(148, 103, 189));
        assert_eq!(method_color("other"), method_color("other"));
        let named = ["random", "as", "as-fl", "as-fl-brunovsky", "as-fl-corrected"].map(method_color);
        assert!(!named.contains(&method_color("other")));
    }

    #[test]
    fn long_labels_split_at_the_middle_separator() {
        assert_eq!(split_near_middle("as-fl-brunovsky"), Some(vec!["as-fl-".to_owned(), "brunovsky".to_owned()]));
        assert_eq!(split_near_middle("as-fl"), Some(vec!["as-".to_owned(), "fl".to_owned()]));
        assert_eq!(split_near_middle("random"), None);
        assert_eq!(split_near_middle(" x"), None);
    }

    #[test]
    fn tick_format() {
        assert_eq!(format_tick(0.0), "0");
        assert_eq!(format_tick(0.25), "0.25");
        assert_eq!(format_tick(12.5), "12.5");
        assert_eq!(format_tick(-3.0), "-3");
        assert_eq!(format_tick(150000.0), "1.5e5");
        assert_eq!(format_tick(2e9), "2e9");
        assert_eq!(format_tick(0.000123), "1.23e-4");
    }
}
