//! `polyomino spectrum`: analyses point sets of one or all sources on the
//! unit torus and writes, per source, `<source>-periodogram.png`,
//! `<source>-radial.csv` and `<source>-points.png`, plus `radial.png` and
//! `radial.svg` with every source on one plot; prints a metrics table, or
//! JSON with `--json`.

use super::{write_png, write_text};
use anyhow::Context as _;
use polyomino::analysis::{
    self, CcvtParams, LloydParams, Metrics, RunReport, SourceKind,
    plot::{self, Curve},
    report,
};
use std::path::PathBuf;

/// Which source(s) to analyse.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum SourceArg {
    /// Independent uniform points.
    White,
    /// One uniform point per cell of a √N × √N grid.
    Jitter,
    /// Owen-scrambled Sobol (sobol_burley).
    Sobol,
    /// White noise after toroidal Lloyd relaxation.
    Lloyd,
    /// Capacity-constrained Voronoi tessellation (Balzer et al. 2009).
    Ccvt,
    /// The planar polyomino sampler at the tabulated positions.
    Polyomino,
    /// The planar polyomino sampler, points at random inside the pentominoes.
    PolyominoDensity,
    /// Every source.
    All,
}

/// Arguments of `polyomino spectrum`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Point-set source.
    #[arg(long, value_enum, default_value = "all")]
    pub source: SourceArg,
    /// Points per set (2 to 4194304).
    #[arg(short = 'n', long = "points", default_value_t = 1024,
          value_parser = super::count_in::<2, { analysis::MAX_POINTS }>)]
    pub n: usize,
    /// Independent sets averaged per source (1 to 100000).
    #[arg(long, default_value_t = 10, value_parser = super::realisation_count)]
    pub realisations: usize,
    /// Base seed; realisation i uses a seed derived from (seed, i).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output directory (created if missing).
    #[arg(long, default_value = "spectrum")]
    pub out: PathBuf,
    /// Print the metrics as JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Periodogram range F (frequencies in [−F, F]², 1 to 2048); default
    /// ceil(6·√N).
    #[arg(long, value_parser = super::count_in::<1, { analysis::MAX_FREQUENCY }>)]
    pub max_frequency: Option<usize>,
    /// Lloyd iterations for the lloyd source (0 to 10000).
    #[arg(long, default_value_t = 50,
          value_parser = super::count_in::<0, { analysis::MAX_LLOYD_ITERATIONS }>)]
    pub lloyd_iterations: usize,
}

fn kinds(source: SourceArg) -> Vec<SourceKind> {
    match source {
        SourceArg::White => vec![SourceKind::White],
        SourceArg::Jitter => vec![SourceKind::Jitter],
        SourceArg::Sobol => vec![SourceKind::Sobol],
        SourceArg::Lloyd => vec![SourceKind::Lloyd],
        SourceArg::Ccvt => vec![SourceKind::Ccvt],
        SourceArg::Polyomino => vec![SourceKind::Polyomino],
        SourceArg::PolyominoDensity => vec![SourceKind::PolyominoDensity],
        SourceArg::All => SourceKind::AVAILABLE.to_vec(),
    }
}

/// Runs `polyomino spectrum`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let max_frequency = args
        .max_frequency
        .unwrap_or_else(|| analysis::default_max_frequency(args.n));
    // An explicit value is checked by clap; the default grows with -n.
    anyhow::ensure!(
        max_frequency <= analysis::MAX_FREQUENCY,
        "--max-frequency {max_frequency} (the default for -n {}) exceeds the maximum {}; \
         give --max-frequency",
        args.n,
        analysis::MAX_FREQUENCY
    );
    let lloyd = LloydParams {
        iterations: args.lloyd_iterations,
        ..LloydParams::default()
    };
    // Resolve every source first, so an unavailable one fails before any work.
    let sources = kinds(args.source)
        .into_iter()
        .map(|k| k.source(lloyd, CcvtParams::default()))
        .collect::<Result<Vec<_>, _>>()?;
    for source in &sources {
        source
            .check(args.n)
            .with_context(|| format!("source `{}` at -n {}", source.name(), args.n))?;
    }
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating output directory {}", args.out.display()))?;
    // Every output is checked before the analysis, which can take minutes
    // (Lloyd, CCVT), so that an unwritable one fails at once.
    let radial_png = args.out.join("radial.png");
    let radial_svg = args.out.join("radial.svg");
    let mut outputs = vec![radial_png.clone(), radial_svg.clone()];
    for source in &sources {
        for suffix in ["periodogram.png", "points.png", "radial.csv"] {
            outputs.push(args.out.join(format!("{}-{suffix}", source.name())));
        }
    }
    for path in &outputs {
        polyomino::render::film::check_writable(path)?;
    }

    let sqrt_n = (args.n as f64).sqrt();
    let mut analyses = Vec::with_capacity(sources.len());
    for source in &sources {
        let analysis = analysis::analyse_source(
            source.as_ref(),
            args.n,
            args.realisations,
            args.seed,
            args.max_frequency,
        )
        .with_context(|| format!("analysing source `{}`", source.name()))?;
        let name = &analysis.name;
        let extent = (4.0 * sqrt_n).ceil() as usize;
        write_png(
            &args.out.join(format!("{name}-periodogram.png")),
            &plot::periodogram_image(&analysis.periodogram, extent, 512),
        )?;
        write_png(
            &args.out.join(format!("{name}-points.png")),
            &plot::points_image(&analysis.first_set, 512),
        )?;
        write_text(
            &args.out.join(format!("{name}-radial.csv")),
            &report::radial_csv(&analysis.radial),
        )?;
        analyses.push(analysis);
    }

    let curves: Vec<Curve<'_>> = analyses
        .iter()
        .map(|a| Curve {
            label: &a.name,
            radial: &a.radial,
            colour: plot::source_colour(&a.name),
        })
        .collect();
    let f = analyses.first().map_or(0, |a| a.radial.max_frequency()) as f64;
    let x_max = ((f / sqrt_n).min(4.0) * 2.0).floor() / 2.0;
    let image = plot::radial_plot(&curves, x_max.max(0.5))
        .with_context(|| format!("drawing {}", radial_png.display()))?;
    write_png(&radial_png, &image)?;
    let document = plot::radial_plot_svg(&curves, x_max.max(0.5))
        .with_context(|| format!("drawing {}", radial_svg.display()))?;
    write_text(&radial_svg, &document)?;

    let metrics: Vec<Metrics> = analyses.iter().map(|a| a.metrics()).collect();
    if args.json {
        let report = RunReport {
            points: args.n,
            realisations: args.realisations,
            seed: args.seed,
            sources: metrics,
        };
        println!("{}", report.to_json());
    } else {
        print!("{}", report::metrics_table(&metrics));
        println!("figures and CSV in {}", args.out.display());
    }
    Ok(())
}
