//! The typeface of the analysis figures: DejaVu Sans, embedded by the
//! `dejavu` crate and registered once with plotters' `ab_glyph` text
//! renderer, so a figure comes out the same on every machine, with or
//! without system fonts. It also draws a label straight onto an `RgbImage`
//! (the comparison crops), through the same renderer.

use image::{Rgb, RgbImage};
use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};
use std::sync::Once;

/// The family name the embedded face is registered under.
const FAMILY: &str = "DejaVu Sans";

/// A failure drawing a figure or a label, with plotters' own message.
#[derive(Debug, thiserror::Error)]
#[error("drawing a figure: {0}")]
pub struct PlotError(pub String);

impl PlotError {
    /// Wraps any plotters error.
    pub fn from_plotters(error: impl std::fmt::Display) -> Self {
        Self(error.to_string())
    }
}

/// The embedded face at `size` pixels (the em box plotters lays text in).
pub(crate) fn font(size: f64) -> FontDesc<'static> {
    static REGISTER: Once = Once::new();
    REGISTER.call_once(|| {
        // The bytes are a TrueType file compiled into the binary; if they did
        // not parse, every later text call would fail with plotters' error,
        // which `text_size` and the figures return (and the tests catch).
        let _ = register_font(FAMILY, FontStyle::Normal, dejavu::sans::regular());
    });
    (FAMILY, size).into_font()
}

/// The layout box of `text` at `size`, in pixels: the sum of its glyphs'
/// advances wide, and plotters' line height `size / 1.24` tall whatever the
/// text (ink may reach a little past it, above and below).
pub(crate) fn text_size(text: &str, size: f64) -> Result<(u32, u32), PlotError> {
    font(size).box_size(text).map_err(PlotError::from_plotters)
}

/// Draws `text` at `size` with the top-left corner of its layout box (see
/// [`text_size`]) at `(x, y)`, blended over what is there; ink may reach a
/// few pixels above and left of that corner, and what falls outside the
/// image is clipped.
pub(crate) fn draw_label(
    image: &mut RgbImage,
    (x, y): (i32, i32),
    text: &str,
    colour: Rgb<u8>,
    size: f64,
) -> Result<(), PlotError> {
    let (width, height) = image.dimensions();
    let root = BitMapBackend::with_buffer(image.as_mut(), (width, height)).into_drawing_area();
    let [r, g, b] = colour.0;
    let style = font(size).color(&RGBColor(r, g, b));
    root.draw_text(text, &style, (x, y))
        .map_err(PlotError::from_plotters)?;
    root.present().map_err(PlotError::from_plotters)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_grows_with_its_length_and_size() {
        let (w1, h1) = text_size("1", 16.0).unwrap();
        let (w3, _) = text_size("1.5e-3", 16.0).unwrap();
        let (w_big, h_big) = text_size("1", 32.0).unwrap();
        assert!(w1 > 0 && h1 > 0);
        assert!(w3 > 3 * w1, "{w3} vs {w1}");
        assert!(w_big > w1 && h_big > h1);
    }

    #[test]
    fn draws_inside_its_box_only() {
        let mut image = RgbImage::from_pixel(80, 40, Rgb([255, 255, 255]));
        draw_label(&mut image, (5, 6), "1.5", Rgb([255, 0, 0]), 18.0).unwrap();
        let (w, h) = text_size("1.5", 18.0).unwrap();
        let mut inked = 0;
        for (x, y, p) in image.enumerate_pixels() {
            if p.0 != [255, 255, 255] {
                inked += 1;
                // Glyph outlines reach past plotters' layout box (14 px tall
                // at size 18) by up to a quarter of the size.
                assert!(
                    (1..10 + w).contains(&x) && (1..11 + h).contains(&y),
                    "ink at ({x}, {y}) outside the {w}x{h} box at (5, 6)"
                );
                assert!(p.0[0] >= p.0[1] && p.0[1] == p.0[2], "not red: {p:?}");
            }
        }
        assert!(inked > 20, "only {inked} pixels inked");
    }
}
