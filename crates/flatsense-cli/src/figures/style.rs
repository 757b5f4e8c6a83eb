//! The look shared by every figure: the methods' colours, the font, the panel sizes, pixel
//! rounding and the tick labels.

use plotters::style::RGBColor;

/// PNG pixels per SVG pixel.
pub const PNG_SCALE: f64 = 2.0;
/// Font family of every text.
pub const FONT: &str = "sans-serif";
/// Size of one bar panel of Fig. 1 (SVG pixels), widened for many bars.
pub const BAR_PANEL_SIZE: (f64, f64) = (520.0, 440.0);
/// Width of one panel of the path figure (SVG pixels).
pub const PATH_PANEL_WIDTH: f64 = 420.0;
/// Margin around a map (SVG pixels).
pub const MAP_MARGIN: f64 = 10.0;
/// Height of a map's x label area (SVG pixels).
pub const MAP_X_LABEL_AREA: f64 = 40.0;
/// Width of a map's y label area (SVG pixels).
pub const MAP_Y_LABEL_AREA: f64 = 50.0;
/// Height of a map's caption (SVG pixels).
pub const MAP_CAPTION: f64 = 30.0;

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
pub fn px(s: f64, v: f64) -> u32 {
    (v * s).round().max(1.0) as u32
}

/// A tick value with at most 4 significant digits, scientific outside `[1e-3, 1e5)`.
pub fn format_tick(v: f64) -> String {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn method_colours_are_fixed_and_stable() {
        assert_eq!(method_color("random"), RGBColor(127, 127, 127));
        assert_eq!(method_color("AS"), RGBColor(31, 119, 180));
        assert_eq!(method_color("as-fl"), RGBColor(255, 127, 14));
        assert_eq!(method_color("as-fl-brunovsky"), RGBColor(44, 160, 44));
        assert_eq!(method_color("as-fl-corrected"), RGBColor(148, 103, 189));
        assert_eq!(method_color("other"), method_color("other"));
        let named = flatsense::experiment::PathMethod::NAMES.map(method_color);
        assert!(!named.contains(&method_color("other")));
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
