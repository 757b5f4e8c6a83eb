//! The figures of an online run: the executed path over the successive plans (each later plan
//! more opaque), and `lambda_min(P^-1(t))` over time online and offline.

use super::backend::{Figure, png_bytes, svg_string};
use super::map::{Line, View, draw_map};
use super::style::{FONT, MAP_MARGIN, MAP_X_LABEL_AREA, MAP_Y_LABEL_AREA, PNG_SCALE, format_tick, method_color, px};
use anyhow::{Result, ensure};
use plotters::coord::Shift;
use plotters::prelude::*;

/// The executed path (solid, dark) over every plan applied (in the method's colour, the
/// earliest faded), the markers and the state box; SVG and PNG.
pub fn online_paths_figure(
    method: &str,
    plans: &[Vec<[f64; 2]>],
    executed: &[[f64; 2]],
    markers: &[[f64; 2]],
    bounds: ([f64; 2], [f64; 2]),
) -> Result<Figure> {
    ensure!(!plans.is_empty(), "online figure: no plan to draw");
    let view = View::new(bounds, plans.iter().flatten().chain(executed).chain(markers));
    let color = method_color(method);
    let count = plans.len() as f64;
    let mut lines: Vec<Line<'_>> = plans
        .iter()
        .enumerate()
        .map(|(i, points)| Line {
            points,
            color: color.mix(0.15 + 0.6 * (i as f64 + 1.0) / count),
            width: 1.5,
            dashed: i == 0,
            label: match i {
                0 => Some("offline plan"),
                1 => Some("replans"),
                _ => None,
            },
        })
        .collect();
    lines.push(Line { points: executed, color: BLACK.to_rgba(), width: 2.0, dashed: false, label: Some("executed") });
    let starts: Vec<[f64; 2]> = executed.first().into_iter().copied().collect();
    let width = 560.0;
    let size = |s: f64| (px(s, width), px(s, view.panel_height(width)));
    let title = format!("online {method}");
    let svg = svg_string(size(1.0), |root| draw_map(root, &title, &view, &lines, markers, &starts, 1.0))?;
    let png = png_bytes(size(PNG_SCALE), |root| draw_map(root, &title, &view, &lines, markers, &starts, PNG_SCALE))?;
    Ok(Figure { svg, png: Some(png) })
}

/// `lambda_min(P^-1(t))` of the online and the offline run against time; SVG and PNG.
pub fn information_figure(online: &[(f64, f64)], offline: &[(f64, f64)]) -> Result<Figure> {
    ensure!(!online.is_empty() || !offline.is_empty(), "information figure: no step to draw");
    let all: Vec<&(f64, f64)> = online.iter().chain(offline).filter(finite).collect();
    let t_max = all.iter().map(|v| v.0).fold(0.0, f64::max).max(1e-9);
    let y_max = all.iter().map(|v| v.1).fold(0.0, f64::max).max(1e-9) * 1.05;
    let size = |s: f64| (px(s, 560.0), px(s, 360.0));
    let limits = (t_max, y_max);
    let svg = svg_string(size(1.0), |root| draw_information(root, online, offline, limits, 1.0))?;
    let png = png_bytes(size(PNG_SCALE), |root| draw_information(root, online, offline, limits, PNG_SCALE))?;
    Ok(Figure { svg, png: Some(png) })
}

fn finite(v: &&(f64, f64)) -> bool {
    v.0.is_finite() && v.1.is_finite() && v.1 > 0.0
}

fn draw_information<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    online: &[(f64, f64)],
    offline: &[(f64, f64)],
    (t_max, y_max): (f64, f64),
    s: f64,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let mut chart = ChartBuilder::on(root)
        .caption("λ_min(P⁻¹(t))", (FONT, 18.0 * s))
        .margin(px(s, MAP_MARGIN))
        .x_label_area_size(px(s, MAP_X_LABEL_AREA))
        .y_label_area_size(px(s, MAP_Y_LABEL_AREA))
        .build_cartesian_2d(0.0..t_max, 0.0..y_max)?;
    let tick = |v: &f64| format_tick(*v);
    chart
        .configure_mesh()
        .light_line_style(TRANSPARENT)
        .bold_line_style(BLACK.mix(0.08))
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .x_desc("t [s]")
        .y_desc("λ_min(P⁻¹)")
        .label_style((FONT, 13.0 * s))
        .axis_desc_style((FONT, 14.0 * s))
        .draw()?;
    for (points, label, color) in
        [(offline, "offline", RGBColor(127, 127, 127)), (online, "online", RGBColor(31, 119, 180))]
    {
        let series: Vec<(f64, f64)> = points.iter().filter(finite).copied().collect();
        let w = px(s, 24.0) as i32;
        chart
            .draw_series(LineSeries::new(series, color.stroke_width(px(s, 2.0))))?
            .label(label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + w, y)], color.stroke_width(px(s, 2.0))));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .label_font((FONT, 13.0 * s))
        .draw()?;
    Ok(())
}
