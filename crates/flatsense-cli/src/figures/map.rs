//! Maps of planned paths: the state box, the markers, the start and the paths of one or more
//! methods, with metres of about the same length on both axes.

use anyhow::Result;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::style::{FONT, MAP_CAPTION, MAP_MARGIN, MAP_X_LABEL_AREA, MAP_Y_LABEL_AREA, format_tick, method_color, px};

/// The sampled positions of every path planned by one method.
#[derive(Debug, Clone, PartialEq)]
pub struct PathSet {
    /// Method name: panel title and colour key.
    pub method: String,
    /// Paths as sampled positions `(x, y)` in m.
    pub paths: Vec<Vec<[f64; 2]>>,
}

/// One map per path set, in a grid of `rows_columns`, each path in its method's colour.
pub fn draw_path_panels<DB: DrawingBackend>(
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

/// The plotted region of a map: the state box, widened to hold every finite point, plus a margin.
pub struct View {
    x: (f64, f64),
    y: (f64, f64),
    /// Corners `[lo, hi]` of the state box, when both of its intervals are valid.
    state_box: Option<[[f64; 2]; 2]>,
}

impl View {
    pub fn new<'a>(bounds: ([f64; 2], [f64; 2]), points: impl Iterator<Item = &'a [f64; 2]>) -> Self {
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
    pub fn panel_height(&self, width: f64) -> f64 {
        let aspect = ((self.y.1 - self.y.0) / (self.x.1 - self.x.0)).clamp(1.0 / 3.0, 3.0);
        let plot_width = width - MAP_Y_LABEL_AREA - 2.0 * MAP_MARGIN;
        plot_width * aspect + MAP_X_LABEL_AREA + MAP_CAPTION + 2.0 * MAP_MARGIN
    }
}

/// A polyline of a map.
pub struct Line<'a> {
    pub points: &'a [[f64; 2]],
    pub color: RGBAColor,
    pub width: f64,
    pub dashed: bool,
    pub label: Option<&'a str>,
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

pub fn draw_map<DB: DrawingBackend>(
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
