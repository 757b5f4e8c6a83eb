//! The two backends every figure is drawn on, and the written result: SVG into a string, PNG
//! into an RGB buffer encoded in memory, both written through the output module.
//!
//! plotters' `BitMapBackend::new` saves to a path it opens itself, following links and
//! truncating whatever is there; drawing into a buffer (`with_buffer`) and encoding it here lets
//! the PNG go through the same atomic writer as every other file.

use std::path::Path;

use anyhow::{Context, Result, ensure};
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::output::{self, Staged};

/// A rendered figure: its SVG text and, when drawn, its PNG file.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// The SVG document.
    pub svg: String,
    /// The PNG file's bytes (`None` for SVG-only figures).
    pub png: Option<Vec<u8>>,
}

impl Figure {
    /// Writes the SVG to `svg_path` and the PNG, if any, to `png_path`, each atomically; `flag`
    /// names the option that chose their folder in errors.
    pub fn write(&self, flag: &str, svg_path: &Path, png_path: &Path) -> Result<()> {
        let mut staged = vec![output::stage(flag, svg_path, self.svg.as_bytes())?];
        if let Some(png) = &self.png {
            staged.push(output::stage(flag, png_path, png)?);
        }
        output::commit(staged)
    }

    /// The SVG staged for `path` (given by `flag`), to be committed with the command's other
    /// outputs.
    pub fn stage_svg(&self, flag: &str, path: &Path) -> Result<Staged> {
        output::stage(flag, path, self.svg.as_bytes())
    }
}

/// Renders into an SVG string of `size` pixels.
pub fn svg_string(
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

/// Most pixels of a PNG (64 megapixels, 192 MiB of RGB): the figures are a few megapixels, so
/// only a runaway size computation could reach it.
const MAX_PNG_PIXELS: u64 = 64 * 1024 * 1024;

/// Renders a PNG of `size` pixels into memory: 8-bit RGB, default compression, adaptive filters.
pub fn png_bytes(
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<BitMapBackend<'_>, Shift>) -> Result<()>,
) -> Result<Vec<u8>> {
    let (width, height) = size;
    let pixels = u64::from(width) * u64::from(height);
    ensure!(pixels <= MAX_PNG_PIXELS, "a PNG of {width} x {height} pixels is larger than {MAX_PNG_PIXELS} pixels");
    let mut rgb = vec![0_u8; 3 * pixels as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
        root.fill(&WHITE)?;
        draw(&root)?;
        root.present()?;
    }
    let mut bytes = Vec::new();
    let mut encoder = png::Encoder::new(&mut bytes, width, height);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    // Per-row filter choice, as plotters' own PNG writer (image 0.24) does: about 40 % smaller.
    encoder.set_adaptive_filter(png::AdaptiveFilterType::Adaptive);
    let mut writer = encoder.write_header().context("cannot encode the PNG")?;
    writer.write_image_data(&rgb).context("cannot encode the PNG")?;
    writer.finish().context("cannot encode the PNG")?;
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn png_bytes_is_a_png_of_the_size_drawn() {
        let bytes = png_bytes((30, 20), |root| {
            root.draw(&Rectangle::new([(5, 5), (10, 10)], BLACK.filled()))?;
            Ok(())
        })
        .unwrap();
        assert_eq!(bytes[..8], [0x89, b'P', b'N', b'G', 0x0D, 0x0A, 0x1A, 0x0A]);
        // IHDR: width then height, big-endian, right after the signature and the chunk header.
        assert_eq!(bytes[16..24], [0, 0, 0, 30, 0, 0, 0, 20]);
        assert!(png_bytes((100_000, 100_000), |_| Ok(())).is_err());
    }

    #[test]
    fn svg_string_is_one_svg_element() {
        let svg = svg_string((40, 30), |_| Ok(())).unwrap();
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"), "{svg}");
        assert!(svg.contains("width=\"40\"") && svg.contains("height=\"30\""), "{svg}");
    }
}
