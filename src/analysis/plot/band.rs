//! The log-log line plot with a shaded ±σ band per line that `polyomino
//! compare` draws for error against spp and against time, with 1-2-5 axis
//! ranges and ticks, drawn by plotters in the frame of `canvas`, as PNG or
//! SVG.

use super::PlotError;
use super::canvas::{chart_builder, draw_legend, house_style, legend_line, png, rgb, svg};
use image::{Rgb, RgbImage};
use plotters::coord::Shift;
use plotters::prelude::*;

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
const BAND_ALPHA: f64 = 0.25;
/// Radius of a point's marker, in pixels.
const MARKER_RADIUS: i32 = 4;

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

/// `v` clamped into `[lo, hi]`; anything not above `lo` (zero, negative,
/// NaN) goes to `lo`, the bottom or left edge of a log axis.
fn onto_axis(v: f64, lo: f64, hi: f64) -> f64 {
    if v > lo { v.min(hi) } else { lo }
}

/// Lines of `series` on log-log axes (ranges covering every point and band,
/// snapped outwards to 1-2-5 values; 1-2-5 ticks over short ranges, decade
/// ticks over long ones), each with its band `[low, high]` shaded (a band
/// reaching zero or below is drawn to the bottom edge; a single point gets
/// an error bar), a marker at each point, `y_label` as the caption above,
/// `x_label` under the x axis, and a legend at the top right. Non-finite or
/// non-positive `x` and `y` are left out.
pub fn log_log_band_plot(
    series: &[BandSeries<'_>],
    x_label: &str,
    y_label: &str,
) -> Result<RgbImage, PlotError> {
    let layout = BandLayout::new(series);
    png(|root| layout.draw(root, series, x_label, y_label))
}

/// [`log_log_band_plot`] as an SVG document.
pub fn log_log_band_plot_svg(
    series: &[BandSeries<'_>],
    x_label: &str,
    y_label: &str,
) -> Result<String, PlotError> {
    let layout = BandLayout::new(series);
    svg(|root| layout.draw(root, series, x_label, y_label))
}

/// What a band plot draws, worked out once for either backend.
struct BandLayout {
    /// Each series' valid points, sorted by `x`.
    sorted: Vec<Vec<BandPoint>>,
    /// The axes' log10 ranges.
    x_range: (f64, f64),
    y_range: (f64, f64),
}

impl BandLayout {
    fn new(series: &[BandSeries<'_>]) -> Self {
        let valid = |p: &&BandPoint| p.x.is_finite() && p.x > 0.0 && p.y.is_finite() && p.y > 0.0;
        let sorted: Vec<Vec<BandPoint>> = series
            .iter()
            .map(|s| {
                let mut p: Vec<BandPoint> = s.points.iter().filter(valid).copied().collect();
                p.sort_by(|a, b| a.x.total_cmp(&b.x));
                p
            })
            .collect();
        let x_range = snapped_log_range(sorted.iter().flatten().map(|p| p.x));
        let y_range = snapped_log_range(sorted.iter().flatten().flat_map(|p| [p.y, p.low, p.high]));
        Self {
            sorted,
            x_range,
            y_range,
        }
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        series: &[BandSeries<'_>],
        x_label: &str,
        y_label: &str,
    ) -> Result<(), PlotError> {
        let ((xa, xb), (ya, yb)) = (self.x_range, self.y_range);
        let (x_lo, x_hi) = (10f64.powf(xa), 10f64.powf(xb));
        let (y_lo, y_hi) = (10f64.powf(ya), 10f64.powf(yb));
        let on_y = |v: f64| onto_axis(v, y_lo, y_hi);
        let mut chart = chart_builder(root, y_label)
            .build_cartesian_2d(
                (x_lo..x_hi).log_scale().with_key_points(log_ticks(xa, xb)),
                (y_lo..y_hi).log_scale().with_key_points(log_ticks(ya, yb)),
            )
            .map_err(PlotError::from_plotters)?;
        house_style(&mut chart.configure_mesh())
            .x_desc(x_label)
            .x_label_formatter(&|v| log_tick_label(*v))
            .y_label_formatter(&|v| log_tick_label(*v))
            .draw()
            .map_err(PlotError::from_plotters)?;
        // Bands first, blended, so the lines stay on top and overlaps show.
        for (s, points) in series.iter().zip(&self.sorted) {
            let colour = rgb(s.colour);
            let drawn = if let [p] = points.as_slice() {
                chart.draw_series(std::iter::once(PathElement::new(
                    vec![(p.x, on_y(p.low)), (p.x, on_y(p.high))],
                    colour.stroke_width(2),
                )))
            } else {
                let outline: Vec<(f64, f64)> = points
                    .iter()
                    .map(|p| (p.x, on_y(p.high)))
                    .chain(points.iter().rev().map(|p| (p.x, on_y(p.low))))
                    .collect();
                chart.draw_series(std::iter::once(Polygon::new(
                    outline,
                    colour.mix(BAND_ALPHA).filled(),
                )))
            };
            drawn.map_err(PlotError::from_plotters)?;
        }
        for (s, points) in series.iter().zip(&self.sorted) {
            let colour = rgb(s.colour);
            chart
                .draw_series(LineSeries::new(
                    points.iter().map(|p| (p.x, p.y)),
                    colour.stroke_width(2),
                ))
                .map_err(PlotError::from_plotters)?
                .label(s.label)
                .legend(legend_line(colour));
            chart
                .draw_series(
                    points
                        .iter()
                        .map(|p| Circle::new((p.x, p.y), MARKER_RADIUS, colour.filled())),
                )
                .map_err(PlotError::from_plotters)?;
        }
        draw_legend(&mut chart)
    }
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
        // y = 1/x from x = 1 to 100, band ×/÷ 2: a straight falling line on
        // log-log axes, with a band of constant height around it.
        let points: Vec<BandPoint> = [1.0, 3.0, 10.0, 30.0, 100.0]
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
        )
        .unwrap();
        let (w, h) = image.dimensions();
        // The legend sits in the top-right corner; the data line keeps out of it.
        let in_legend = |x: u32, y: u32| x > w * 3 / 4 && y < h / 4;
        let line: Vec<(f64, f64)> = image
            .enumerate_pixels()
            .filter(|&(x, y, p)| p.0 == red.0 && !in_legend(x, y))
            .map(|(x, y, _)| (f64::from(x), f64::from(y)))
            .collect();
        assert!(line.len() > 300, "{} line pixels", line.len());
        // Least-squares fit y = a + b x: a straight falling line.
        let n = line.len() as f64;
        let (mx, my) = line
            .iter()
            .fold((0.0, 0.0), |(a, b), &(x, y)| (a + x / n, b + y / n));
        let sxy: f64 = line.iter().map(|&(x, y)| (x - mx) * (y - my)).sum();
        let sxx: f64 = line.iter().map(|&(x, _)| (x - mx) * (x - mx)).sum();
        let slope = sxy / sxx;
        let at = |x: f64| my + slope * (x - mx);
        assert!(slope > 0.2, "slope {slope} (image y grows downwards)");
        let worst = line
            .iter()
            .map(|&(x, y)| (y - at(x)).abs())
            .fold(0.0, f64::max);
        assert!(worst < 7.0, "a line pixel {worst} px off the fitted line");
        let (x_min, x_max) = line
            .iter()
            .fold((f64::MAX, 0.0f64), |(a, b), &(x, _)| (a.min(x), b.max(x)));
        assert!(
            x_max - x_min > 0.6 * f64::from(w),
            "line spans {x_min}..{x_max}"
        );
        // The band: red at 25 % over white, on both sides of the line, and
        // never further from it than its half-height of about 50 px.
        let band: Vec<(f64, f64)> = image
            .enumerate_pixels()
            .filter(|&(x, y, p)| {
                !in_legend(x, y)
                    && p.0[0] == 255
                    && (180..=200).contains(&p.0[1])
                    && p.0[1] == p.0[2]
            })
            .map(|(x, y, _)| (f64::from(x), f64::from(y) - at(f64::from(x))))
            .collect();
        assert!(band.len() > 5_000, "{} band pixels", band.len());
        let above = band.iter().filter(|&&(_, d)| d < -30.0).count();
        let below = band.iter().filter(|&&(_, d)| d > 30.0).count();
        assert!(
            above > 500 && below > 500,
            "band {above} above, {below} below"
        );
        let far = band.iter().map(|&(_, d)| d.abs()).fold(0.0, f64::max);
        assert!(far < 75.0, "band pixel {far} px from the line");
    }

    #[test]
    fn a_single_point_gets_an_error_bar_and_bad_values_are_left_out() {
        let (blue, green) = (Rgb([0, 0, 255]), Rgb([0, 160, 0]));
        let point = |x: f64, y: f64, low: f64, high: f64| BandPoint { x, y, low, high };
        // Blue's band reaches below zero and a NaN point is left out; green's
        // sets the bottom of the y range at 0.005, well below blue's point.
        let blue_points = [point(10.0, 1.0, -1.0, 3.0), point(f64::NAN, 1.0, 0.5, 2.0)];
        let green_points = [point(20.0, 0.01, 0.005, 0.02)];
        let image = log_log_band_plot(
            &[
                BandSeries {
                    label: "b",
                    colour: blue,
                    points: &blue_points,
                },
                BandSeries {
                    label: "g",
                    colour: green,
                    points: &green_points,
                },
            ],
            "x",
            "y",
        )
        .unwrap();
        let (w, h) = image.dimensions();
        let extent = |c: Rgb<u8>| {
            let ink: Vec<(u32, u32)> = image
                .enumerate_pixels()
                .filter(|&(x, y, p)| p.0 == c.0 && !(x > w * 3 / 4 && y < h / 4))
                .map(|(x, y, _)| (x, y))
                .collect();
            assert!(!ink.is_empty(), "no {c:?}");
            let (x0, x1) = ink
                .iter()
                .fold((u32::MAX, 0), |(a, b), &(x, _)| (a.min(x), b.max(x)));
            let (y0, y1) = ink
                .iter()
                .fold((u32::MAX, 0), |(a, b), &(_, y)| (a.min(y), b.max(y)));
            (x0, x1, y0, y1)
        };
        let (bx0, bx1, by0, by1) = extent(blue);
        let (_, _, gy0, gy1) = extent(green);
        // Vertical bars (with a marker); blue's runs from above green's down
        // to the bottom of the range, where green's low end is too.
        assert!(bx1 - bx0 <= 10, "bar {bx0}..{bx1} wide");
        assert!(by0 < gy0, "blue top {by0}, green top {gy0}");
        assert!(
            by1.abs_diff(gy1) <= 2,
            "blue bottom {by1}, green bottom {gy1}"
        );
        assert!(
            by1 - by0 > 3 * (gy1 - gy0),
            "blue {by0}..{by1}, green {gy0}..{gy1}"
        );
    }
}
