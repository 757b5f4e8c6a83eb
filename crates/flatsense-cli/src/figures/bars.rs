//! Fig. 1 of the letter: bar panels of a metric's mean per method, with standard-deviation
//! whiskers, an annotation above each bar and the method names below.

use anyhow::Result;
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::style::{FONT, format_tick, method_color, px};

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

pub fn draw_bar_panels<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, panels: &[Panel], s: f64) -> Result<()>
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_labels_split_at_the_middle_separator() {
        assert_eq!(split_near_middle("as-fl-brunovsky"), Some(vec!["as-fl-".to_owned(), "brunovsky".to_owned()]));
        assert_eq!(split_near_middle("as-fl"), Some(vec!["as-".to_owned(), "fl".to_owned()]));
        assert_eq!(split_near_middle("random"), None);
        assert_eq!(split_near_middle(" x"), None);
    }
}
