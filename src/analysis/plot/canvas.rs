//! The frame every line plot shares: its size, text sizes, grid and legend,
//! and the two backends it is drawn on, a PNG raster (`RgbImage`) and an
//! SVG document, so that a plot's own code is written once for both.

use super::PlotError;
use crate::analysis::font::font;
use image::{Rgb, RgbImage};
use plotters::chart::MeshStyle;
use plotters::coord::Shift;
use plotters::prelude::*;

/// Width and height of the line plots, in pixels (SVG user units).
pub(super) const WIDTH: u32 = 1000;
pub(super) const HEIGHT: u32 = 560;
/// Text sizes in pixels: the caption above a plot, and tick labels, axis
/// descriptions and legend entries.
const CAPTION_SIZE: f64 = 20.0;
const LABEL_SIZE: f64 = 17.0;
/// Grid lines.
const GRID: RGBColor = RGBColor(225, 225, 225);

/// `c` as a plotters colour.
pub(super) fn rgb(c: Rgb<u8>) -> RGBColor {
    RGBColor(c.0[0], c.0[1], c.0[2])
}

/// Draws a `WIDTH × HEIGHT` figure on white with `draw`, as a raster.
pub(super) fn png(
    draw: impl FnOnce(&DrawingArea<BitMapBackend<'_>, Shift>) -> Result<(), PlotError>,
) -> Result<RgbImage, PlotError> {
    let mut buffer = vec![255u8; (WIDTH * HEIGHT * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buffer, (WIDTH, HEIGHT)).into_drawing_area();
        draw(&root)?;
        root.present().map_err(PlotError::from_plotters)?;
    }
    RgbImage::from_raw(WIDTH, HEIGHT, buffer)
        .ok_or_else(|| PlotError("figure buffer has the wrong size".into()))
}

/// Draws a `WIDTH × HEIGHT` figure on white with `draw`, as an SVG
/// document. Its text names the font family "DejaVu Sans"; a viewer
/// without it substitutes its own.
pub(super) fn svg(
    draw: impl FnOnce(&DrawingArea<SVGBackend<'_>, Shift>) -> Result<(), PlotError>,
) -> Result<String, PlotError> {
    let mut document = String::new();
    {
        let root = SVGBackend::with_string(&mut document, (WIDTH, HEIGHT)).into_drawing_area();
        root.fill(&WHITE).map_err(PlotError::from_plotters)?;
        draw(&root)?;
        root.present().map_err(PlotError::from_plotters)?;
    }
    Ok(document)
}

/// The chart builder every line plot starts from: margins, caption and
/// room for the tick labels.
pub(super) fn chart_builder<'a, 'b, DB: DrawingBackend>(
    root: &'a DrawingArea<DB, Shift>,
    caption: &str,
) -> ChartBuilder<'a, 'b, DB> {
    let mut builder = ChartBuilder::on(root);
    builder
        .margin(16)
        .caption(caption, font(CAPTION_SIZE))
        .x_label_area_size(52)
        .y_label_area_size(72);
    builder
}

/// The text and grid of every plot's axes: labels in the house font, grid
/// lines at the ticks only.
pub(super) fn house_style<'m, 'a, 'b, X: Ranged, Y: Ranged, DB: DrawingBackend>(
    mesh: &'m mut MeshStyle<'a, 'b, X, Y, DB>,
) -> &'m mut MeshStyle<'a, 'b, X, Y, DB> {
    mesh.label_style(font(LABEL_SIZE))
        .axis_desc_style(font(LABEL_SIZE))
        .bold_line_style(GRID)
        .light_line_style(TRANSPARENT)
}

/// A legend entry's sample: a short thick line in `colour`.
pub(super) fn legend_line(colour: RGBColor) -> impl Fn((i32, i32)) -> PathElement<(i32, i32)> {
    move |(x, y)| PathElement::new(vec![(x, y), (x + 26, y)], colour.stroke_width(3))
}

/// The legend of the labelled series, at the top right.
pub(super) fn draw_legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
) -> Result<(), PlotError> {
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .margin(12)
        .legend_area_size(34)
        .label_font(font(LABEL_SIZE))
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(160, 160, 160))
        .draw()
        .map_err(PlotError::from_plotters)
}
