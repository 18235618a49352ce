//! `polyomino optimize`: runs the offline optimisation of paper §3 (see
//! `polyomino::tables::optimize`) and writes `positions.bin` and `ranks.bin`,
//! by default over the shipped tables in `src/tables/`. The output is
//! byte-identical on every run; `--check` regenerates into memory and fails
//! if the files on disk differ.

use anyhow::{Context, bail};
use polyomino::render::film::write_bytes_atomically;
use polyomino::tables::optimize::{OptimizeConfig, Phase, optimize_planned, plan, work_units};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `polyomino optimize`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Directory the tables are written to.
    #[arg(long, default_value = "src/tables")]
    pub out: PathBuf,
    /// Regenerate and compare with the files in `--out` instead of writing.
    #[arg(long)]
    pub check: bool,
    /// Use only the first N seed patches (quick experiments; the shipped
    /// tables use all 1024; at least 1).
    #[arg(long, value_parser = super::count_in::<1, { usize::MAX }>)]
    pub patch_limit: Option<usize>,
    /// Deepest level of the test patches (0 to 9; default 7).
    #[arg(long, value_parser = clap::value_parser!(u8).range(0..=9))]
    pub max_level: Option<u8>,
    /// Lloyd iterations of the sub-octave relaxation (default: the shipped
    /// tables' count; at most 1000).
    #[arg(long, value_parser = super::count_in::<0, 1000>)]
    pub level_iterations: Option<usize>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// Runs the subcommand.
pub fn run(args: Args) -> anyhow::Result<()> {
    let mut config = OptimizeConfig::default();
    if let Some(p) = args.patch_limit {
        config.patch_limit = p;
    }
    if let Some(l) = args.max_level {
        config.max_level = l;
    }
    if let Some(i) = args.level_iterations {
        config.level_iterations = i;
    }
    if !args.out.is_dir() {
        bail!("{}: not a directory", args.out.display());
    }
    let positions_path = args.out.join("positions.bin");
    let ranks_path = args.out.join("ranks.bin");
    if !args.check {
        for p in [&positions_path, &ranks_path] {
            polyomino::render::film::check_writable(p)?;
        }
    }
    let (plans, shown) = plan(&config);
    let units = work_units(&config, &plans);
    let total: u64 = units.iter().map(|u| u.1).sum();
    let bar = if args.quiet {
        indicatif::ProgressBar::hidden()
    } else {
        indicatif::ProgressBar::new(total).with_style(
            indicatif::ProgressStyle::with_template(
                "{msg:>12} [{elapsed_precise}] {wide_bar} {percent:>3}% eta {eta}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        )
    };
    println!(
        "test patches per level: {:?} (ranking {:?}); {shown} structural indices shown",
        plans.iter().map(|p| p.patches.len()).collect::<Vec<_>>(),
        plans
            .iter()
            .map(|p| p.rank_patches.len())
            .collect::<Vec<_>>()
    );
    let start = Instant::now();
    let generated = optimize_planned(&config, &plans, shown, &|phase, n| {
        bar.set_message(match phase {
            Phase::Uniform => "uniform",
            Phase::Ranking => "ranking",
            Phase::SubOctave => "sub-octaves",
        });
        bar.inc(n);
    })?;
    bar.finish_and_clear();
    let s = &generated.stats;
    let p = generated.provenance;
    println!(
        "done in {:.1} s: entries relaxed {}, uniform fallback {}, centroid fallback {}",
        start.elapsed().as_secs_f64(),
        p.relaxed,
        p.uniform,
        p.centroid
    );
    println!(
        "uniform motion per iteration (cells): {:.4?}",
        s.uniform_motion
    );
    println!(
        "ranking rows changed per sweep: {:?}; {} rows ranked",
        s.rank_changes, s.rows_ranked
    );
    println!(
        "sub-octave motion per iteration (cells): {:.4?}",
        s.level_motion
    );
    if args.check {
        let same = |path: &Path, bytes: &[u8]| -> anyhow::Result<bool> {
            let on_disk = std::fs::read(path).with_context(|| format!("{}", path.display()))?;
            Ok(on_disk == bytes)
        };
        let ok_p = same(&positions_path, &generated.positions)?;
        let ok_r = same(&ranks_path, &generated.ranks)?;
        if !(ok_p && ok_r) {
            bail!(
                "regenerated tables differ from {} (positions {}, ranks {})",
                args.out.display(),
                if ok_p { "same" } else { "differ" },
                if ok_r { "same" } else { "differ" }
            );
        }
        println!("tables in {} are up to date", args.out.display());
        return Ok(());
    }
    for (path, bytes) in [
        (&positions_path, &generated.positions),
        (&ranks_path, &generated.ranks),
    ] {
        write_bytes_atomically(path, bytes)
            .with_context(|| format!("writing {}", path.display()))?;
        println!("wrote {} ({} bytes)", path.display(), bytes.len());
    }
    Ok(())
}
