//! The radial spectrum plot of `polyomino spectrum`: the radially averaged
//! power of several point sets against frequency / √N, with the white-noise
//! level marked, as PNG or SVG.

use super::PlotError;
use super::canvas::{chart_builder, draw_legend, house_style, legend_line, png, rgb, svg};
use crate::analysis::radial::RadialSpectrum;
use image::{Rgb, RgbImage};
use plotters::coord::Shift;
use plotters::prelude::*;

/// A line of the radial plot.
pub struct Curve<'a> {
    /// Legend text.
    pub label: &'a str,
    /// The spectrum drawn.
    pub radial: &'a RadialSpectrum,
    /// Line colour.
    pub colour: Rgb<u8>,
}

/// The radially averaged power of `curves` against frequency / √N on
/// `[0, x_max]` (`0.5` when `x_max` is not a positive number), with a
/// dashed line at the white-noise level 1. The y range is
/// `[0, max(3, highest point)]` rounded up to 0.5; both axes are ticked
/// every 0.5.
pub fn radial_plot(curves: &[Curve<'_>], x_max: f64) -> Result<RgbImage, PlotError> {
    let layout = RadialLayout::new(curves, x_max);
    png(|root| layout.draw(root, curves))
}

/// [`radial_plot`] as an SVG document.
pub fn radial_plot_svg(curves: &[Curve<'_>], x_max: f64) -> Result<String, PlotError> {
    let layout = RadialLayout::new(curves, x_max);
    svg(|root| layout.draw(root, curves))
}

/// What a radial plot draws, worked out once for either backend.
struct RadialLayout {
    x_max: f64,
    y_max: f64,
    /// Each curve's finite points `(f / √N, power)` up to `x_max`.
    lines: Vec<Vec<(f64, f64)>>,
}

/// The most tick labels on an axis.
const MAX_TICKS: usize = 13;

/// The number of ticks `0, 0.5, 1, …` up to `max`, at most [`MAX_TICKS`];
/// given as plotters' label count, its 1-2-5 rule picks the step 0.5 up to
/// `max` = 6 (tested), and a coarser one above, so that a spectrum with a
/// tall spike does not get a label every 0.5.
fn half_ticks(max: f64) -> usize {
    ((max / 0.5 + 1e-9).floor() as usize + 1).min(MAX_TICKS)
}

impl RadialLayout {
    fn new(curves: &[Curve<'_>], x_max: f64) -> Self {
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
        Self {
            x_max,
            y_max,
            lines,
        }
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        curves: &[Curve<'_>],
    ) -> Result<(), PlotError> {
        let (x_max, y_max) = (self.x_max, self.y_max);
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
        for (c, points) in curves.iter().zip(&self.lines) {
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
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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

    #[test]
    fn radial_plot_svg_holds_the_lines_labels_and_ticks() {
        let radial = RadialSpectrum::flat(64, 16, 1.5);
        let curves = [Curve {
            label: "jitter & co",
            radial: &radial,
            colour: Rgb([31, 119, 180]),
        }];
        let svg = radial_plot_svg(&curves, 1.5).unwrap();
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
        assert!(svg.contains("<polyline"), "no line");
        let lower = svg.to_lowercase();
        assert!(lower.contains("#1f77b4"), "no line in the curve's colour");
        assert!(svg.contains("DejaVu Sans"), "font family not named");
        let texts = svg_texts(&svg);
        for t in [
            "jitter &amp; co",
            "frequency / √N",
            "radial power (white noise = 1)",
        ] {
            assert!(texts.iter().any(|x| x == t), "no text {t:?} in {texts:?}");
        }
        // Ticks every 0.5: x to 1.5, y to 3.0 (the floor of the y range).
        let ticks: Vec<&str> = texts
            .iter()
            .map(String::as_str)
            .filter(|t| t.parse::<f64>().is_ok())
            .collect();
        for t in ["0.0", "0.5", "1.0", "1.5", "2.0", "2.5", "3.0"] {
            assert!(ticks.contains(&t), "no tick {t} in {ticks:?}");
        }
        assert!(
            !ticks.contains(&"0.2") && !ticks.contains(&"3.5"),
            "{ticks:?}"
        );
    }

    #[test]
    fn half_steps_up_to_six_and_a_tall_spike_gets_fewer_ticks() {
        // (level, expected step, y labels above 0.5)
        for (level, step, count) in [(6.0, 0.5, 11), (40.0, 5.0, 8)] {
            let radial = RadialSpectrum::flat(64, 16, level);
            let curves = [Curve {
                label: "s",
                radial: &radial,
                colour: Rgb([0, 0, 0]),
            }];
            let svg = radial_plot_svg(&curves, 0.5).unwrap();
            // The y ticks: every label above 0.5 (the x axis ends there).
            let mut y: Vec<f64> = svg_texts(&svg)
                .iter()
                .filter_map(|t| t.parse::<f64>().ok())
                .filter(|&v| v > 0.5)
                .collect();
            y.sort_by(f64::total_cmp);
            assert_eq!(y.len(), count, "level {level}: {y:?}");
            assert!(
                y.windows(2).all(|w| (w[1] - w[0] - step).abs() < 1e-9),
                "{y:?}"
            );
        }
    }

    /// The text content of every `<text>` element of an SVG document.
    fn svg_texts(svg: &str) -> Vec<String> {
        svg.split("<text")
            .skip(1)
            .filter_map(|t| {
                let body = &t[t.find('>')? + 1..t.find("</text>")?];
                Some(body.trim().to_owned())
            })
            .collect()
    }
}
