//! Figures of the experiments: the letter's Fig. 1 (bar charts with standard-deviation whiskers),
//! the sampled paths of each method, and a single plan.
//!
//! Every figure is drawn once per backend: SVG into a string, PNG at twice the SVG's pixel size
//! (`PNG_SCALE`) into memory; [`Figure::write`] writes both through the atomic writer.

mod backend;
mod bars;
mod map;
mod online;
mod style;
#[cfg(test)]
mod tests;

pub use backend::Figure;
pub use bars::{Bar, Panel};
pub use map::PathSet;
pub use online::{information_figure, online_paths_figure};

use anyhow::{Result, ensure};
use plotters::prelude::*;

use backend::{png_bytes, svg_string};
use bars::draw_bar_panels;
use map::{Line, View, draw_map, draw_path_panels};
use style::{BAR_PANEL_SIZE, PATH_PANEL_WIDTH, PNG_SCALE, px};

/// Three panels side by side like the letter's Fig. 1: RMS of the final error,
/// `lambda_min(P^-1(t_f))`, solve time (any number of panels works); SVG and PNG.
pub fn fig1(panels: &[Panel]) -> Result<Figure> {
    ensure!(!panels.is_empty(), "fig1: no panel to draw");
    // Wider panels for more bars, so that the method names stay legible.
    let most_bars = panels.iter().map(|p| p.bars.len()).max().unwrap_or(0) as f64;
    let panel_width = BAR_PANEL_SIZE.0.max(130.0 + 95.0 * most_bars);
    let size = |s: f64| (px(s, panel_width * panels.len() as f64), px(s, BAR_PANEL_SIZE.1));
    let svg = svg_string(size(1.0), |root| draw_bar_panels(root, panels, 1.0))?;
    let png = png_bytes(size(PNG_SCALE), |root| draw_bar_panels(root, panels, PNG_SCALE))?;
    Ok(Figure { svg, png: Some(png) })
}

/// One panel per method (up to three per row): every path of that method, the markers as filled
/// circles, the state box `bounds = ((x_lo, x_hi), (y_lo, y_hi))` in m as a rectangle, the start
/// of the paths as a cross; SVG and PNG.
pub fn paths_figure(sets: &[PathSet], markers: &[[f64; 2]], bounds: ([f64; 2], [f64; 2])) -> Result<Figure> {
    ensure!(!sets.is_empty(), "paths figure: no method to draw");
    let view = View::new(bounds, sets.iter().flat_map(|s| s.paths.iter().flatten()).chain(markers));
    let columns = sets.len().min(3);
    let rows = sets.len().div_ceil(columns);
    let panel_height = view.panel_height(PATH_PANEL_WIDTH);
    let size = |s: f64| (px(s, PATH_PANEL_WIDTH * columns as f64), px(s, panel_height * rows as f64));
    let (rows_columns, view) = ((rows, columns), &view);
    let svg = svg_string(size(1.0), |root| draw_path_panels(root, rows_columns, sets, markers, view, 1.0))?;
    let png = png_bytes(size(PNG_SCALE), |root| draw_path_panels(root, rows_columns, sets, markers, view, PNG_SCALE))?;
    Ok(Figure { svg, png: Some(png) })
}

/// A single plan: planned path solid, initial guess dashed, markers, the state box and the start;
/// SVG only (used by `flatsense plan --svg`).
pub fn plan_figure(
    planned: &[[f64; 2]],
    initial_guess: &[[f64; 2]],
    markers: &[[f64; 2]],
    bounds: ([f64; 2], [f64; 2]),
) -> Result<Figure> {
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
    Ok(Figure { svg, png: None })
}
