//! What `polyomino compare` makes of its runs: the error plots against spp
//! and against time (PNG and SVG), the summary and ratio tables, and
//! `--replot`, which redraws the plots and tables from an earlier run's
//! `results.csv` without rendering anything.

use crate::cli::{write_png, write_text};
use anyhow::{Context, ensure};
use polyomino::analysis::compare::{self, SummaryRow, csv};
use polyomino::analysis::plot::{
    BandPoint, BandSeries, PlotError, log_log_band_plot, log_log_band_plot_svg, source_colour,
};
use polyomino::render::film;
use std::collections::{BTreeSet, HashMap};
use std::path::{Path, PathBuf};

/// The four plot files of a comparison's directory.
pub(super) struct PlotFiles {
    pub spp_png: PathBuf,
    pub spp_svg: PathBuf,
    pub time_png: PathBuf,
    pub time_svg: PathBuf,
}

impl PlotFiles {
    pub(super) fn in_dir(dir: &Path) -> Self {
        Self {
            spp_png: dir.join("error-vs-spp.png"),
            spp_svg: dir.join("error-vs-spp.svg"),
            time_png: dir.join("error-vs-time.png"),
            time_svg: dir.join("error-vs-time.svg"),
        }
    }

    pub(super) fn all(&self) -> [&Path; 4] {
        [&self.spp_png, &self.spp_svg, &self.time_png, &self.time_svg]
    }

    /// Draws and writes both plots of `rows`, one line per sampler in the
    /// order of `samplers`, over `seeds` seeds.
    pub(super) fn write(
        &self,
        rows: &[SummaryRow],
        samplers: &[String],
        seeds: u32,
    ) -> anyhow::Result<()> {
        for (by_time, png, svg) in [
            (false, &self.spp_png, &self.spp_svg),
            (true, &self.time_png, &self.time_svg),
        ] {
            let (image, document) = plot(rows, samplers, by_time, seeds)
                .with_context(|| format!("drawing {} and its SVG", png.display()))?;
            write_png(png, &image)?;
            write_text(svg, &document)?;
        }
        Ok(())
    }
}

/// `polyomino compare --replot`: the plots and tables again from
/// `dir/results.csv`, its samplers in the order they first appear there.
/// The crops need the images, so they are left as they are.
pub(super) fn replot(dir: &Path) -> anyhow::Result<()> {
    let csv_file = dir.join("results.csv");
    let files = PlotFiles::in_dir(dir);
    for path in files.all() {
        film::check_writable(path)?;
    }
    let text = std::fs::read_to_string(&csv_file)
        .with_context(|| format!("cannot read {}", csv_file.display()))?;
    let results =
        csv::from_csv(&text).with_context(|| format!("reading {}", csv_file.display()))?;
    ensure!(
        !results.runs.is_empty(),
        "{} holds no runs",
        csv_file.display()
    );
    let mut samplers: Vec<String> = Vec::new();
    let mut seeds: HashMap<(&str, u32), BTreeSet<u64>> = HashMap::new();
    for run in &results.runs {
        if !samplers.contains(&run.sampler) {
            samplers.push(run.sampler.clone());
        }
        seeds
            .entry((&run.sampler, run.spp))
            .or_default()
            .insert(run.seed);
    }
    let most_seeds = seeds.values().map(BTreeSet::len).max().unwrap_or(1);
    let rows = compare::summarise(&results.runs);
    files.write(
        &rows,
        &samplers,
        u32::try_from(most_seeds).unwrap_or(u32::MAX),
    )?;
    print_summary(&rows);
    print_ratios(&rows, &samplers);
    println!(
        "{} runs of {} under {} from {} -> {} and {} (and .svg); the crops are as they were",
        results.runs.len(),
        results.scene,
        results.probe,
        csv_file.display(),
        files.spp_png.display(),
        files.time_png.display()
    );
    Ok(())
}

/// The error plot against spp, or against time, as PNG and as SVG.
fn plot(
    rows: &[SummaryRow],
    samplers: &[String],
    by_time: bool,
    seeds: u32,
) -> Result<(image::RgbImage, String), PlotError> {
    let points: Vec<Vec<BandPoint>> = samplers
        .iter()
        .map(|s| {
            rows.iter()
                .filter(|r| &r.sampler == s)
                .map(|r| BandPoint {
                    x: if by_time {
                        r.seconds_mean
                    } else {
                        f64::from(r.spp)
                    },
                    y: r.rmse_mean,
                    low: r.rmse_mean - r.rmse_sigma,
                    high: r.rmse_mean + r.rmse_sigma,
                })
                .collect()
        })
        .collect();
    let series: Vec<BandSeries<'_>> = samplers
        .iter()
        .zip(&points)
        .map(|(s, p)| BandSeries {
            label: s,
            colour: source_colour(s),
            points: p,
        })
        .collect();
    let x_label = if by_time {
        "seconds per render (mean over seeds)"
    } else {
        "samples per pixel"
    };
    let over = if seeds == 1 {
        "1 seed".to_owned()
    } else {
        format!("{seeds} seeds")
    };
    let y_label =
        format!("RMSE, the reference's own noise taken out (mean and ±1σ band over {over})");
    Ok((
        log_log_band_plot(&series, x_label, &y_label)?,
        log_log_band_plot_svg(&series, x_label, &y_label)?,
    ))
}

pub(super) fn print_summary(rows: &[SummaryRow]) {
    println!(
        "{:<12} {:>6} {:>24} {:>12} {:>10}",
        "sampler", "spp", "rmse mean ± σ", "relmse mean", "seconds"
    );
    for r in rows {
        println!(
            "{:<12} {:>6} {:>11.5} ± {:<10.5} {:>12.5} {:>10.3}",
            r.sampler, r.spp, r.rmse_mean, r.rmse_sigma, r.relmse_mean, r.seconds_mean
        );
    }
}

/// The RMSE ratios of the first sampler to each other one, at equal spp and
/// at equal time (the other's RMSE read off its error-against-time curve at
/// the first's render time; `-` outside the time range it was measured over),
/// each with its standard error over the seeds ([`compare::Ratio`]; none
/// with one seed).
pub(super) fn print_ratios(rows: &[SummaryRow], samplers: &[String]) {
    let Some((first, others)) = samplers.split_first() else {
        return;
    };
    if others.is_empty() {
        return;
    }
    println!(
        "{first} RMSE / other sampler's RMSE (below 1: {first} is better), \
         ± the standard error over the seeds:"
    );
    let mut header = format!("{:>6}", "spp");
    for o in others {
        header.push_str(&format!(
            " {:>18} {:>18}",
            format!("{o} =spp"),
            format!("{o} =time")
        ));
    }
    println!("{header}");
    for r in rows.iter().filter(|r| &r.sampler == first) {
        let mut line = format!("{:>6}", r.spp);
        let ra = r.rmse_relative_error();
        for o in others {
            let equal_spp = rows
                .iter()
                .find(|x| &x.sampler == o && x.spp == r.spp)
                .map(|x| compare::Ratio::of(r.rmse_mean, ra, x.rmse_mean, x.rmse_relative_error()));
            let equal_time = compare::rmse_and_error_at_time(rows, o, r.seconds_mean)
                .map(|(e, re)| compare::Ratio::of(r.rmse_mean, ra, e, re));
            line.push_str(&format!(
                " {:>18} {:>18}",
                ratio_cell(equal_spp),
                ratio_cell(equal_time)
            ));
        }
        println!("{line}");
    }
}

/// `0.906 ± 0.036`, or the ratio alone where its error is unknown, or `-`.
fn ratio_cell(ratio: Option<compare::Ratio>) -> String {
    match ratio {
        None => "-".to_owned(),
        Some(r) if r.standard_error.is_finite() => {
            format!("{:.3} ± {:.3}", r.value, r.standard_error)
        }
        Some(r) => format!("{:.3}", r.value),
    }
}
