//! The analysis figures, drawn directly into `image::RgbImage`: the mean
//! periodogram (DC at the centre, DC removed, gamma-mapped grey as in the
//! paper's Figures 6 and 7), a dot plot of one realisation, and the radially
//! averaged power of several sources on one line plot with axes, ticks,
//! labels (the [`super::font`] bitmap font) and a legend; and a general
//! log-log line plot with a shaded band per line ([`log_log_band_plot`]),
//! which `polyomino compare` uses for error against spp and against time.

mod band;

pub use band::{BandPoint, BandSeries, log_log_band_plot};

use super::font::{GLYPH_HEIGHT, draw_text, text_width};
use super::{Point2, periodogram::Periodogram, radial::RadialSpectrum};
use image::{Rgb, RgbImage};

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

const WIDTH: u32 = 1000;
const HEIGHT: u32 = 560;
const LEFT: i64 = 70;
const RIGHT: i64 = 20;
const TOP: i64 = 40;
const BOTTOM: i64 = 60;
const TEXT_SCALE: u32 = 2;
/// Grid lines.
const GRID: Rgb<u8> = Rgb([225, 225, 225]);

fn put(image: &mut RgbImage, x: i64, y: i64, c: Rgb<u8>) {
    if x >= 0 && y >= 0 && (x as u32) < image.width() && (y as u32) < image.height() {
        image.put_pixel(x as u32, y as u32, c);
    }
}

/// A 2-pixel-wide line from `a` to `b` (Bresenham); `dash` > 0 draws dashes
/// of that many steps.
fn line(image: &mut RgbImage, a: (i64, i64), b: (i64, i64), c: Rgb<u8>, width: i64, dash: i64) {
    let (mut x, mut y) = a;
    let (dx, dy) = ((b.0 - a.0).abs(), -(b.1 - a.1).abs());
    let (sx, sy) = (
        if a.0 < b.0 { 1 } else { -1 },
        if a.1 < b.1 { 1 } else { -1 },
    );
    let mut err = dx + dy;
    let mut step = 0i64;
    loop {
        if dash == 0 || (step / dash) % 2 == 0 {
            for ox in 0..width {
                for oy in 0..width {
                    put(image, x + ox, y + oy, c);
                }
            }
        }
        step += 1;
        if (x, y) == b {
            break;
        }
        let e2 = 2 * err;
        if e2 >= dy {
            err += dy;
            x += sx;
        }
        if e2 <= dx {
            err += dx;
            y += sy;
        }
    }
}

/// The radially averaged power of `curves` against frequency / √N on
/// `[0, x_max]`, with a dashed line at the white-noise level 1. The y range
/// is `[0, max(3, highest point)]` rounded up to 0.5.
pub fn radial_plot(curves: &[Curve<'_>], x_max: f64) -> RgbImage {
    let mut image = RgbImage::from_pixel(WIDTH, HEIGHT, Rgb([255, 255, 255]));
    let black = Rgb([0, 0, 0]);
    let grid = GRID;
    let (x0, x1) = (LEFT, WIDTH as i64 - RIGHT);
    let (y0, y1) = (HEIGHT as i64 - BOTTOM, TOP);
    let highest = curves
        .iter()
        .flat_map(|c| {
            let sqrt_n = (c.radial.points_per_set() as f64).sqrt();
            c.radial
                .power()
                .iter()
                .enumerate()
                .filter(move |&(i, _)| (i + 1) as f64 / sqrt_n <= x_max)
                .map(|(_, &p)| p)
        })
        .fold(0.0f64, f64::max);
    let y_max = ((highest.max(3.0) * 2.0).ceil()) / 2.0;
    let to_px = |fx: f64, p: f64| -> (i64, i64) {
        let x = x0 as f64 + fx / x_max * (x1 - x0) as f64;
        let y = y0 as f64 - p.clamp(0.0, y_max) / y_max * (y0 - y1) as f64;
        (x.round() as i64, y.round() as i64)
    };
    let text_h = (GLYPH_HEIGHT * TEXT_SCALE) as i64;

    // Grid, ticks and tick labels every 0.5 on both axes.
    let mut t = 0.0;
    while t <= x_max + 1e-9 {
        let (x, _) = to_px(t, 0.0);
        line(&mut image, (x, y1), (x, y0), grid, 1, 0);
        line(&mut image, (x, y0), (x, y0 + 6), black, 1, 0);
        let label = format!("{t:.1}");
        let w = text_width(&label, TEXT_SCALE) as i64;
        draw_text(&mut image, x - w / 2, y0 + 10, &label, black, TEXT_SCALE);
        t += 0.5;
    }
    let mut t = 0.0;
    while t <= y_max + 1e-9 {
        let (_, y) = to_px(0.0, t);
        y_tick(&mut image, (x0, x1), y, &format!("{t:.1}"), text_h);
        t += 0.5;
    }
    // White-noise reference level.
    let (_, y_one) = to_px(0.0, 1.0);
    line(
        &mut image,
        (x0, y_one),
        (x1, y_one),
        Rgb([90, 90, 90]),
        1,
        6,
    );
    // Axes.
    line(&mut image, (x0, y0), (x1, y0), black, 1, 0);
    line(&mut image, (x0, y0), (x0, y1), black, 1, 0);
    let xlabel = "frequency / sqrt(N)";
    let w = text_width(xlabel, TEXT_SCALE) as i64;
    draw_text(
        &mut image,
        (x0 + x1) / 2 - w / 2,
        y0 + 14 + text_h,
        xlabel,
        black,
        TEXT_SCALE,
    );
    draw_text(
        &mut image,
        x0,
        y1 - text_h - 10,
        "radial power (white noise = 1)",
        black,
        TEXT_SCALE,
    );

    for c in curves {
        let sqrt_n = (c.radial.points_per_set() as f64).sqrt();
        let mut previous: Option<(i64, i64)> = None;
        for (i, &p) in c.radial.power().iter().enumerate() {
            let f = (i + 1) as f64 / sqrt_n;
            if f > x_max {
                break;
            }
            let here = to_px(f, p);
            if let Some(prev) = previous {
                line(&mut image, prev, here, c.colour, 2, 0);
            }
            previous = Some(here);
        }
    }

    // Legend, top right.
    let entries: Vec<_> = curves.iter().map(|c| (c.label, c.colour)).collect();
    draw_legend(&mut image, &entries, x1, y1, text_h);
    image
}

/// A horizontal grid line across `[x0, x1]` at `y`, a tick left of the axis,
/// and its label right-aligned before it.
fn y_tick(image: &mut RgbImage, (x0, x1): (i64, i64), y: i64, label: &str, text_h: i64) {
    let black = Rgb([0, 0, 0]);
    line(image, (x0, y), (x1, y), GRID, 1, 0);
    line(image, (x0 - 6, y), (x0, y), black, 1, 0);
    let w = text_width(label, TEXT_SCALE) as i64;
    draw_text(image, x0 - 10 - w, y - text_h / 2, label, black, TEXT_SCALE);
}

/// A legend of coloured line samples and labels, right-aligned at `x1`,
/// starting below `y1`.
fn draw_legend(image: &mut RgbImage, entries: &[(&str, Rgb<u8>)], x1: i64, y1: i64, text_h: i64) {
    let black = Rgb([0, 0, 0]);
    let longest = entries
        .iter()
        .map(|(label, _)| text_width(label, TEXT_SCALE))
        .max()
        .unwrap_or(0) as i64;
    let lx = x1 - longest - 50;
    for (i, &(label, colour)) in entries.iter().enumerate() {
        let ly = y1 + 10 + i as i64 * (text_h + 8);
        line(
            image,
            (lx, ly + text_h / 2),
            (lx + 30, ly + text_h / 2),
            colour,
            3,
            0,
        );
        draw_text(image, lx + 38, ly, label, black, TEXT_SCALE);
    }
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
}
