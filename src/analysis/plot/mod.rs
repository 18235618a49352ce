//! The analysis figures. Two are rasters written pixel by pixel into an
//! `image::RgbImage`: the mean periodogram (DC at the centre, DC removed,
//! gamma-mapped grey as in the paper's Figures 6 and 7) and a dot plot of
//! one realisation. The line plots are drawn by plotters, with the
//! [`super::font`] typeface, as a PNG raster or as SVG for print: the
//! radially averaged power of several sources ([`radial_plot`]), and a
//! log-log plot with a shaded band per line ([`log_log_band_plot`]), which
//! `polyomino compare` uses for error against spp and against time. Their
//! common frame (size, fonts, grid, legend) is in `canvas`.

mod band;
mod canvas;
mod radial;

pub use super::font::PlotError;
pub use band::{BandPoint, BandSeries, log_log_band_plot, log_log_band_plot_svg};
pub use radial::{Curve, radial_plot, radial_plot_svg};

use super::{Point2, periodogram::Periodogram};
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

/// A colour per source or sampler name, stable across runs: each of the
/// point-set sources and of [`crate::sampler::build::SAMPLER_NAMES`] (and
/// the constant environment's `uniform` and `cosine`) has its own; any other
/// name gets a hue from a hash of it.
pub fn source_colour(name: &str) -> Rgb<u8> {
    match name {
        "white" => Rgb([140, 140, 140]),
        "jitter" => Rgb([31, 119, 180]),
        "sobol" => Rgb([44, 160, 44]),
        "lloyd" => Rgb([214, 39, 40]),
        "ccvt" => Rgb([0, 95, 95]),
        "polyomino" => Rgb([255, 127, 14]),
        "independent" => Rgb([148, 103, 189]),
        "polyomino-tabulated" => Rgb([140, 86, 75]),
        "polyomino-density" => Rgb([227, 119, 194]),
        "polyomino-hybrid" => Rgb([188, 189, 34]),
        "polyomino-systematic" => Rgb([23, 190, 207]),
        "polyomino-tabulated-systematic" => Rgb([90, 50, 40]),
        "polyomino-tabulated-uniform" => Rgb([196, 156, 148]),
        "polyomino-tabulated-uniform-systematic" => Rgb([120, 0, 60]),
        "polyomino-hybrid-systematic" => Rgb([110, 110, 0]),
        "uniform" => Rgb([70, 70, 70]),
        "cosine" => Rgb([0, 0, 160]),
        other => hashed_colour(other),
    }
}

/// A mid-bright colour whose hue comes from a hash of `name`.
fn hashed_colour(name: &str) -> Rgb<u8> {
    let hue = (crate::analysis::compare::reference::fnv1a64(name.as_bytes()) % 360) as f64;
    // HSV with S = 0.8, V = 0.75.
    let (v, c) = (0.75, 0.75 * 0.8);
    let x = c * (1.0 - ((hue / 60.0) % 2.0 - 1.0).abs());
    let (r, g, b) = match (hue / 60.0) as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    let m = v - c;
    let byte = |f: f64| ((f + m) * 255.0).round() as u8;
    Rgb([byte(r), byte(g), byte(b)])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every name a plot can show has its own colour: four sampler names
    /// once shared `independent`'s purple, so their curves looked the same.
    #[test]
    fn every_source_and_sampler_has_its_own_colour() {
        let mut names: Vec<&str> = crate::sampler::build::SAMPLER_NAMES.to_vec();
        names.extend(crate::analysis::sources::SourceKind::AVAILABLE.map(|k| k.name()));
        names.extend(["uniform", "cosine", "polyomino-systematic"]);
        names.sort_unstable();
        names.dedup();
        let colours: std::collections::HashSet<[u8; 3]> =
            names.iter().map(|n| source_colour(n).0).collect();
        assert_eq!(colours.len(), names.len(), "{names:?}");
        assert_ne!(source_colour("halton"), source_colour("halton2"));
        assert_eq!(source_colour("halton"), source_colour("halton"));
    }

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
