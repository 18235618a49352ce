//! The log-log line plot with a shaded ±σ band per line that `polyomino
//! compare` draws for error against spp and against time, with 1-2-5 axis
//! ranges and ticks. It shares the canvas helpers of [`super`].

use super::{
    BOTTOM, GRID, HEIGHT, LEFT, RIGHT, TEXT_SCALE, TOP, WIDTH, draw_legend, line, put, y_tick,
};
use crate::analysis::font::{GLYPH_HEIGHT, draw_text, text_width};
use image::{Rgb, RgbImage};

/// A point of a [`BandSeries`]: the value `y` at `x` and its band `[low, high]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BandPoint {
    pub x: f64,
    pub y: f64,
    pub low: f64,
    pub high: f64,
}

/// A line of [`log_log_band_plot`].
pub struct BandSeries<'a> {
    /// Legend text.
    pub label: &'a str,
    /// Line colour; the band is the same colour at 25 % over what is below.
    pub colour: Rgb<u8>,
    /// The points, in any order (drawn sorted by `x`).
    pub points: &'a [BandPoint],
}

/// Opacity of a band over the plot.
const BAND_ALPHA: f32 = 0.25;

/// A tick label: plain decimals from 0.001 to 99999, else `1e-4` style.
fn log_tick_label(v: f64) -> String {
    if (1.0..1e5).contains(&v) {
        format!("{}", v.round() as i64)
    } else if (1e-3..1.0).contains(&v) {
        let decimals = (-v.log10()).ceil().max(1.0) as usize;
        format!("{v:.decimals$}")
    } else {
        format!("{v:e}")
    }
}

/// The values 1, 2, 5 × 10^k.
fn one_two_five(k: i32) -> [f64; 3] {
    let d = 10f64.powi(k);
    [d, 2.0 * d, 5.0 * d]
}

/// The log10 range `[log10 lo, log10 hi]` covering the positive finite
/// `values`, its ends snapped outwards to the 1-2-5 sequence (`[0, 1]`, i.e.
/// 1 to 10, when there are none; at least a factor 2 wide).
fn snapped_log_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite() && *v > 0.0)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let k_lo = lo.log10().floor() as i32;
    let below = one_two_five(k_lo)
        .into_iter()
        .rev()
        .find(|&v| v <= lo * (1.0 + 1e-9))
        .unwrap_or(10f64.powi(k_lo));
    let k_hi = hi.log10().floor() as i32;
    let above = one_two_five(k_hi)
        .into_iter()
        .chain([10f64.powi(k_hi + 1)])
        .find(|&v| v >= hi * (1.0 - 1e-9))
        .unwrap_or(10f64.powi(k_hi + 1));
    let (a, mut b) = (below.log10(), above.log10());
    if b - a < 2f64.log10() - 1e-9 {
        b = a + 2f64.log10();
    }
    (a, b)
}

/// Tick values in `[10^a, 10^b]`: the 1-2-5 sequence when the range spans at
/// most two decades, else the decades only.
fn log_ticks(a: f64, b: f64) -> Vec<f64> {
    let minor = b - a <= 2.0 + 1e-9;
    let mut ticks = Vec::new();
    for k in (a.floor() as i32)..=(b.ceil() as i32) {
        for (i, v) in one_two_five(k).into_iter().enumerate() {
            let l = v.log10();
            if (minor || i == 0) && l >= a - 1e-9 && l <= b + 1e-9 {
                ticks.push(v);
            }
        }
    }
    ticks
}

fn blend(image: &mut RgbImage, x: i64, y: i64, c: Rgb<u8>, alpha: f32) {
    if x >= 0 && y >= 0 && (x as u32) < image.width() && (y as u32) < image.height() {
        let p = image.get_pixel_mut(x as u32, y as u32);
        for k in 0..3 {
            p.0[k] = (f32::from(p.0[k]) * (1.0 - alpha) + f32::from(c.0[k]) * alpha).round() as u8;
        }
    }
}

/// Lines of `series` on log-log axes (ranges covering every point and band,
/// snapped outwards to 1-2-5 values; 1-2-5 ticks over short ranges, decade
/// ticks over long ones),
/// each with its band `[low, high]` shaded (a band reaching zero or below is
/// drawn to the bottom edge; a single point gets an error bar), a marker at
/// each point, the axis labels and a legend at the top right. Non-finite or
/// non-positive `x` and `y` are left out.
pub fn log_log_band_plot(series: &[BandSeries<'_>], x_label: &str, y_label: &str) -> RgbImage {
    let mut image = RgbImage::from_pixel(WIDTH, HEIGHT, Rgb([255, 255, 255]));
    let black = Rgb([0, 0, 0]);
    let grid = GRID;
    let text_h = (GLYPH_HEIGHT * TEXT_SCALE) as i64;
    let left = LEFT + 20;
    let (x0, x1) = (left, WIDTH as i64 - RIGHT);
    let (y0, y1) = (HEIGHT as i64 - BOTTOM, TOP);
    let valid = |p: &&BandPoint| p.x.is_finite() && p.x > 0.0 && p.y.is_finite() && p.y > 0.0;
    let (xa, xb) = snapped_log_range(
        series
            .iter()
            .flat_map(|s| s.points.iter().filter(valid).map(|p| p.x)),
    );
    let (ya, yb) = snapped_log_range(series.iter().flat_map(|s| {
        s.points
            .iter()
            .filter(valid)
            .flat_map(|p| [p.y, p.low, p.high])
    }));
    let to_px = |x: f64, y: f64| -> (f64, f64) {
        let fx = (x.log10() - xa) / (xb - xa);
        let fy = if y > 0.0 {
            (y.log10() - ya) / (yb - ya)
        } else {
            0.0
        };
        (
            x0 as f64 + fx * (x1 - x0) as f64,
            y0 as f64 - fy.clamp(0.0, 1.0) * (y0 - y1) as f64,
        )
    };
    let px = |x: f64, y: f64| {
        let (a, b) = to_px(x, y);
        (a.round() as i64, b.round() as i64)
    };

    for t in log_ticks(xa, xb) {
        let (x, _) = px(t, 1.0);
        line(&mut image, (x, y1), (x, y0), grid, 1, 0);
        line(&mut image, (x, y0), (x, y0 + 6), black, 1, 0);
        let label = log_tick_label(t);
        let w = text_width(&label, TEXT_SCALE) as i64;
        draw_text(&mut image, x - w / 2, y0 + 10, &label, black, TEXT_SCALE);
    }
    for t in log_ticks(ya, yb) {
        let (_, y) = px(10f64.powf(xa), t);
        y_tick(&mut image, (x0, x1), y, &log_tick_label(t), text_h);
    }

    let sorted: Vec<Vec<BandPoint>> = series
        .iter()
        .map(|s| {
            let mut p: Vec<BandPoint> = s.points.iter().filter(valid).copied().collect();
            p.sort_by(|a, b| a.x.total_cmp(&b.x));
            p
        })
        .collect();
    // Bands first, blended, so lines stay on top and overlaps show.
    for (s, points) in series.iter().zip(&sorted) {
        if points.len() == 1 {
            let p = points[0];
            let (x, top) = px(p.x, p.high);
            let (_, bottom) = px(p.x, p.low);
            line(&mut image, (x, top), (x, bottom), s.colour, 2, 0);
            continue;
        }
        for pair in points.windows(2) {
            let (a, b) = (pair[0], pair[1]);
            let (ax, ahi) = to_px(a.x, a.high);
            let (_, alo) = to_px(a.x, a.low);
            let (bx, bhi) = to_px(b.x, b.high);
            let (_, blo) = to_px(b.x, b.low);
            let (start, end) = (ax.round() as i64, bx.round() as i64);
            // Half-open in x so that adjacent segments do not blend twice.
            for x in start..end.max(start + 1) {
                let t = if bx > ax {
                    ((x as f64 - ax) / (bx - ax)).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let hi = (ahi + t * (bhi - ahi)).round() as i64;
                let lo = (alo + t * (blo - alo)).round() as i64;
                for y in hi.min(lo)..=hi.max(lo) {
                    blend(&mut image, x, y, s.colour, BAND_ALPHA);
                }
            }
        }
    }
    line(&mut image, (x0, y0), (x1, y0), black, 1, 0);
    line(&mut image, (x0, y0), (x0, y1), black, 1, 0);
    for (s, points) in series.iter().zip(&sorted) {
        let mut previous: Option<(i64, i64)> = None;
        for p in points {
            let here = px(p.x, p.y);
            if let Some(prev) = previous {
                line(&mut image, prev, here, s.colour, 2, 0);
            }
            for dy in -3..=3 {
                for dx in -3..=3 {
                    put(&mut image, here.0 + dx, here.1 + dy, s.colour);
                }
            }
            previous = Some(here);
        }
    }
    let w = text_width(x_label, TEXT_SCALE) as i64;
    draw_text(
        &mut image,
        (x0 + x1) / 2 - w / 2,
        y0 + 14 + text_h,
        x_label,
        black,
        TEXT_SCALE,
    );
    draw_text(&mut image, x0, y1 - text_h - 10, y_label, black, TEXT_SCALE);

    let entries: Vec<_> = series.iter().map(|s| (s.label, s.colour)).collect();
    draw_legend(&mut image, &entries, x1, y1, text_h);
    image
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_ticks_and_labels() {
        assert_eq!(log_tick_label(1.0), "1");
        assert_eq!(log_tick_label(200.0), "200");
        assert_eq!(log_tick_label(0.05), "0.05");
        assert_eq!(log_tick_label(0.5), "0.5");
        assert_eq!(log_tick_label(1e-4), "1e-4");
        let close =
            |(a, b): (f64, f64), (c, d): (f64, f64)| (a - c).abs() < 1e-12 && (b - d).abs() < 1e-12;
        // 0.03..0.2 snaps out to 0.02..0.2; a single value gets a factor 2.
        assert!(close(
            snapped_log_range([0.03, 0.2].into_iter()),
            (0.02f64.log10(), 0.2f64.log10())
        ));
        assert!(close(
            snapped_log_range([10.0].into_iter()),
            (1.0, 20f64.log10())
        ));
        assert!(close(
            snapped_log_range([1.0, 256.0].into_iter()),
            (0.0, 500f64.log10())
        ));
        assert_eq!(log_ticks(0.0, 1.0), vec![1.0, 2.0, 5.0, 10.0]);
        assert_eq!(log_ticks(0.0, 3.0), vec![1.0, 10.0, 100.0, 1000.0]);
        assert_eq!(
            log_ticks(2f64.log10(), 2.0),
            vec![2.0, 5.0, 10.0, 20.0, 50.0, 100.0]
        );
    }

    #[test]
    fn log_log_band_plot_draws_line_band_and_markers_where_the_data_are() {
        let red = Rgb([255, 0, 0]);
        // y = 1/x from x = 1 to 100, band ×/÷ 2: on [1, 100] × [0.001, 10].
        let points: Vec<BandPoint> = [1.0, 10.0, 100.0]
            .iter()
            .map(|&x: &f64| BandPoint {
                x,
                y: 1.0 / x,
                low: 0.5 / x,
                high: 2.0 / x,
            })
            .collect();
        let image = log_log_band_plot(
            &[BandSeries {
                label: "a",
                colour: red,
                points: &points,
            }],
            "x",
            "y",
        );
        let (x0, x1) = (LEFT + 20, WIDTH as i64 - RIGHT);
        let (y0, y1) = (HEIGHT as i64 - BOTTOM, TOP);
        // y range 0.005 .. 2 (band ends), x range 1 .. 100: (10, 0.1) is the centre.
        let mid_x = (x0 + x1) / 2;
        let mid_y = y0 - (y0 - y1) / 2;
        assert_eq!(
            image.get_pixel(mid_x as u32, mid_y as u32).0,
            red.0,
            "marker at (10, 0.1)"
        );
        // Inside the band but off the line: tinted, neither white nor red.
        let band_y = mid_y - (y0 - y1) / 4 / 4; // about ×1.8 above the line
        let p = image.get_pixel((mid_x + 40) as u32, (band_y + 10) as u32).0;
        assert!(p[0] > 200 && p[1] < 230 && p[1] > 100, "band pixel {p:?}");
        // Far above the band: background or grid, no red tint.
        let q = image.get_pixel((x1 - 5) as u32, (y1 + 200) as u32).0;
        assert!(q[0] == q[1] && q[1] == q[2], "outside pixel {q:?}");
    }
}
