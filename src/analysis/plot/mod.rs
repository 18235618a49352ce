//! The analysis figures. Two are rasters written pixel by pixel into an
//! `image::RgbImage`: the mean periodogram (DC at the centre, DC removed,
//! gamma-mapped grey as in the paper's Figures 6 and 7) and a dot plot of
//! one realisation. The line plots are drawn by plotters, with the
//! [`super::font`] typeface: the radially averaged power of several sources
//! ([`radial_plot`]), and a log-log plot with a shaded band per line
//! ([`log_log_band_plot`]), which `polyomino compare` uses for error against
//! spp and against time.

mod band;

pub use band::{BandPoint, BandSeries, log_log_band_plot};

pub use super::font::PlotError;

use super::font::font;
use super::{Point2, periodogram::Periodogram, radial::RadialSpectrum};
use image::{Rgb, RgbImage};
use plotters::chart::MeshStyle;
use plotters::coord::Shift;
use plotters::prelude::*;

/// Power mapped to full white in [`periodogram_image`].
pub const PERIODOGRAM_WHITE_LEVEL: f64 = 2.0;

/// The mean periodogram over `[−extent, extent]²` (clamped to the grid) as a
/// grey image, one pixel per integer frequency scaled up by an integer factor
/// to at least `min_size` pixels, `+f_y` up. Grey is
/// `(P / 2)^(1/2.2)` clamped to `[0, 1]`, so white noise (`P = 1`) is light
/// grey, peaks of 2 and more are white and the zero region black; the DC term
/// is drawn black.
pub fn periodogram_image(periodogram: &Periodogram, extent: usize, min_size: u32) -> RgbImage {
    let e = extent.clamp(1, periodogram.max_frequency()) as i64;
    let side = (2 * e + 1) as u32;
    let scale = min_size.div_ceil(side).max(1);
    let mut image = RgbImage::new(side * scale, side * scale);
    for row in 0..side {
        let fy = e - row as i64;
        for col in 0..side {
            let fx = col as i64 - e;
            let p = if fx == 0 && fy == 0 {
                0.0
            } else {
                periodogram.power(fx, fy).unwrap_or(0.0)
            };
            let v = (p / PERIODOGRAM_WHITE_LEVEL)
                .clamp(0.0, 1.0)
                .powf(1.0 / 2.2);
            let g = (v * 255.0).round() as u8;
            for dy in 0..scale {
                for dx in 0..scale {
                    image.put_pixel(col * scale + dx, row * scale + dy, Rgb([g, g, g]));
                }
            }
        }
    }
    image
}

/// One point set as black dots on white, `size × size` pixels, `+y` up.
pub fn points_image(points: &[Point2], size: u32) -> RgbImage {
    let mut image = RgbImage::from_pixel(size, size, Rgb([255, 255, 255]));
    let spacing = size as f64 / (points.len().max(1) as f64).sqrt();
    let radius = (0.18 * spacing).clamp(1.0, 4.0);
    let r = radius.ceil() as i64;
    for p in points {
        let cx = p[0] * size as f64;
        let cy = (1.0 - p[1]) * size as f64;
        for dy in -r..=r {
            for dx in -r..=r {
                let x = cx.floor() as i64 + dx;
                let y = cy.floor() as i64 + dy;
                let (ddx, ddy) = (x as f64 + 0.5 - cx, y as f64 + 0.5 - cy);
                if ddx * ddx + ddy * ddy <= radius * radius {
                    let xw = x.rem_euclid(size as i64) as u32;
                    let yw = y.rem_euclid(size as i64) as u32;
                    image.put_pixel(xw, yw, Rgb([0, 0, 0]));
                }
            }
        }
    }
    image
}

/// A line of the radial plot.
pub struct Curve<'a> {
    /// Legend text.
    pub label: &'a str,
    /// The spectrum drawn.
    pub radial: &'a RadialSpectrum,
    /// Line colour.
    pub colour: Rgb<u8>,
}

/// A colour per source or sampler name, stable across runs.
pub fn source_colour(name: &str) -> Rgb<u8> {
    match name {
        "white" => Rgb([140, 140, 140]),
        "jitter" => Rgb([31, 119, 180]),
        "sobol" => Rgb([44, 160, 44]),
        "lloyd" => Rgb([214, 39, 40]),
        "polyomino" => Rgb([255, 127, 14]),
        "independent" => Rgb([148, 103, 189]),
        "polyomino-tabulated" => Rgb([140, 86, 75]),
        "polyomino-density" => Rgb([227, 119, 194]),
        "polyomino-hybrid" => Rgb([188, 189, 34]),
        "polyomino-systematic" => Rgb([23, 190, 207]),
        _ => Rgb([148, 103, 189]),
    }
}

/// Width and height of the line plots, in pixels.
const WIDTH: u32 = 1000;
const HEIGHT: u32 = 560;
/// Text sizes in pixels: the caption above a plot, and tick labels, axis
/// descriptions and legend entries.
const CAPTION_SIZE: f64 = 20.0;
const LABEL_SIZE: f64 = 17.0;
/// Grid lines.
const GRID: RGBColor = RGBColor(225, 225, 225);

/// `c` as a plotters colour.
fn rgb(c: Rgb<u8>) -> RGBColor {
    RGBColor(c.0[0], c.0[1], c.0[2])
}

/// Draws a `WIDTH × HEIGHT` figure on white with `draw` and returns it.
fn figure(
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

/// The chart builder every line plot starts from: margins, caption and
/// room for the tick labels.
fn chart_builder<'a, 'b>(
    root: &'a DrawingArea<BitMapBackend<'b>, Shift>,
    caption: &str,
) -> ChartBuilder<'a, 'b, BitMapBackend<'b>> {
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
fn house_style<'m, 'a, 'b, X: Ranged, Y: Ranged, DB: DrawingBackend>(
    mesh: &'m mut MeshStyle<'a, 'b, X, Y, DB>,
) -> &'m mut MeshStyle<'a, 'b, X, Y, DB> {
    mesh.label_style(font(LABEL_SIZE))
        .axis_desc_style(font(LABEL_SIZE))
        .bold_line_style(GRID)
        .light_line_style(TRANSPARENT)
}

/// A legend entry's sample: a short thick line in `colour`.
fn legend_line(colour: RGBColor) -> impl Fn((i32, i32)) -> PathElement<(i32, i32)> {
    move |(x, y)| PathElement::new(vec![(x, y), (x + 26, y)], colour.stroke_width(3))
}

/// The legend of the labelled series, at the top right.
fn draw_legend<'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, BitMapBackend<'a>, CT>,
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

/// The number of ticks `0, 0.5, 1, …` up to `max`; given as plotters' label
/// count, its 1-2-5 rule then picks exactly that step.
fn half_ticks(max: f64) -> usize {
    (max / 0.5 + 1e-9).floor() as usize + 1
}

/// The radially averaged power of `curves` against frequency / √N on
/// `[0, x_max]` (`0.5` when `x_max` is not a positive number), with a
/// dashed line at the white-noise level 1. The y range is
/// `[0, max(3, highest point)]` rounded up to 0.5; both axes are ticked
/// every 0.5.
pub fn radial_plot(curves: &[Curve<'_>], x_max: f64) -> Result<RgbImage, PlotError> {
    let x_max = if x_max.is_finite() && x_max > 0.0 {
        x_max
    } else {
        0.5
    };
    let lines: Vec<Vec<(f64, f64)>> = curves
        .iter()
        .map(|c| {
            let sqrt_n = (c.radial.points_per_set() as f64).sqrt();
            c.radial
                .power()
                .iter()
                .enumerate()
                .map(|(i, &p)| ((i + 1) as f64 / sqrt_n, p))
                .take_while(|&(f, _)| f <= x_max)
                .filter(|&(_, p)| p.is_finite())
                .collect()
        })
        .collect();
    let highest = lines.iter().flatten().map(|&(_, p)| p).fold(0.0, f64::max);
    let y_max = (highest.max(3.0) * 2.0).ceil() / 2.0;
    figure(|root| {
        let mut chart = chart_builder(root, "radial power (white noise = 1)")
            .build_cartesian_2d(0.0..x_max, 0.0..y_max)
            .map_err(PlotError::from_plotters)?;
        house_style(&mut chart.configure_mesh())
            .x_desc("frequency / √N")
            .x_labels(half_ticks(x_max))
            .y_labels(half_ticks(y_max))
            .x_label_formatter(&|v| format!("{v:.1}"))
            .y_label_formatter(&|v| format!("{v:.1}"))
            .draw()
            .map_err(PlotError::from_plotters)?;
        chart
            .draw_series(DashedLineSeries::new(
                [(0.0, 1.0), (x_max, 1.0)],
                8,
                6,
                RGBColor(90, 90, 90).stroke_width(1),
            ))
            .map_err(PlotError::from_plotters)?;
        for (c, points) in curves.iter().zip(&lines) {
            let colour = rgb(c.colour);
            chart
                .draw_series(LineSeries::new(
                    points.iter().map(|&(f, p)| (f, p.clamp(0.0, y_max))),
                    colour.stroke_width(2),
                ))
                .map_err(PlotError::from_plotters)?
                .label(c.label)
                .legend(legend_line(colour));
        }
        draw_legend(&mut chart)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn periodogram_image_is_centred_and_dc_free() {
        // Two points half a unit apart in x: P = 2 at even fx, 0 at odd fx.
        let mut p = Periodogram::new(4).unwrap();
        p.add(&[[0.0, 0.3], [0.5, 0.3]]).unwrap();
        let image = periodogram_image(&p, 4, 9);
        assert_eq!(image.width(), 9);
        assert_eq!(image.get_pixel(4, 4).0, [0, 0, 0]); // DC removed
        assert_eq!(image.get_pixel(6, 4).0, [255, 255, 255]); // fx = 2
        assert_eq!(image.get_pixel(5, 4).0, [0, 0, 0]); // fx = 1
    }

    #[test]
    fn points_image_marks_each_point() {
        let image = points_image(&[[0.25, 0.25], [0.75, 0.75]], 64);
        assert_eq!(image.get_pixel(16, 48).0, [0, 0, 0]);
        assert_eq!(image.get_pixel(48, 16).0, [0, 0, 0]);
        assert_eq!(image.get_pixel(32, 32).0, [255, 255, 255]);
    }

    #[test]
    fn radial_plot_is_linear_in_power() {
        // Three flat spectra at 1, 2 and 3 (the top of the y range): their
        // lines are evenly spaced rows, in that order from the bottom.
        let colours = [Rgb([255, 0, 0]), Rgb([0, 160, 0]), Rgb([0, 0, 255])];
        let spectra: Vec<RadialSpectrum> = (1..=3)
            .map(|level| RadialSpectrum::flat(64, 16, f64::from(level)))
            .collect();
        let curves: Vec<Curve<'_>> = spectra
            .iter()
            .zip(colours)
            .map(|(radial, colour)| Curve {
                label: "s",
                radial,
                colour,
            })
            .collect();
        let image = radial_plot(&curves, 1.5).unwrap();
        let (w, h) = image.dimensions();
        let row_of = |c: Rgb<u8>| {
            let rows: Vec<u32> = image
                .enumerate_pixels()
                .filter(|&(x, y, p)| p.0 == c.0 && !(x > w * 3 / 4 && y < h / 3))
                .map(|(_, y, _)| y)
                .collect();
            assert!(rows.len() > 200, "{} pixels of {c:?}", rows.len());
            let (lo, hi) = (rows.iter().min().unwrap(), rows.iter().max().unwrap());
            assert!(hi - lo <= 2, "line {lo}..{hi} not flat");
            f64::from(lo + hi) / 2.0
        };
        let [r1, r2, r3] = colours.map(row_of);
        assert!(r1 > r2 && r2 > r3, "rows {r1} {r2} {r3}");
        assert!(((r1 - r2) - (r2 - r3)).abs() <= 1.5, "rows {r1} {r2} {r3}");
    }
}
