//! `polyomino zoneplate`: the paper's anti-aliasing test (§3, Fig. 8) — the
//! zone plate `sin(x² + y²)` with one sample per pixel, Gaussian (σ = 0.5 px,
//! cut at ±3σ: 3 px wide) weighted-average reconstruction, RMS error in dB against the identically
//! filtered continuous function, for jitter, independent, Sobol and the
//! planar polyomino sampler. Prints the table and writes
//! `zoneplate-<sampler>.png` and `zoneplate-reference.png`. The definitions
//! are in [`polyomino::analysis::zoneplate`].

use anyhow::Context as _;
use polyomino::analysis::zoneplate::{
    self, DEFAULT_SUPERSAMPLING, GaussianFilter, GreyImage, MAX_SIGMA, ZonePlateSampler,
};
use std::path::{Path, PathBuf};

/// Arguments of `polyomino zoneplate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Image width and height in pixels (one sample per pixel; 1 to 16384,
    /// and size² · supersampling at most 2^28).
    #[arg(long, default_value_t = 512, value_parser = super::count_in::<1, 16384>)]
    pub size: usize,
    /// Realisations averaged per sampler (1 to 100000).
    #[arg(long, default_value_t = 4, value_parser = super::realisation_count)]
    pub seeds: usize,
    /// Base seed; realisation i uses a seed derived from (seed, i).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Midpoint sub-samples per pixel side for the reference image (1 to 64).
    #[arg(long, default_value_t = DEFAULT_SUPERSAMPLING, value_parser = super::count_in::<1, 64>)]
    pub supersampling: usize,
    /// Gaussian standard deviation in pixels (cut at 3σ). Default 0.5: the
    /// paper's "3-pixel width" read as a ±3σ support 3 px across; 1.274 reads
    /// it as FWHM 3 px. In (0, 64].
    #[arg(long, allow_hyphen_values = true, value_parser = sigma_in_range)]
    pub sigma: Option<f64>,
    /// Output directory (created if missing).
    #[arg(long, default_value = "zoneplate")]
    pub out: PathBuf,
}

fn save(image: &GreyImage, path: &Path) -> anyhow::Result<()> {
    super::write_png(path, &image.to_png_image())
}

/// Runs `polyomino zoneplate`.
pub fn run(args: Args) -> anyhow::Result<()> {
    // Resolve every source first, so an unavailable one fails before any work.
    let sources = ZonePlateSampler::ALL
        .iter()
        .map(|s| s.source().map(|src| (*s, src)))
        .collect::<Result<Vec<_>, _>>()?;
    // Checked before any work or output: the reference's row pass holds
    // size² · supersampling values.
    anyhow::ensure!(
        args.size * args.size * args.supersampling <= zoneplate::MAX_REFERENCE_VALUES,
        "--size {} with --supersampling {} would hold {} reference values, more than the \
         limit of 2^28 (2 GiB): lower either",
        args.size,
        args.supersampling,
        args.size * args.size * args.supersampling
    );
    let filter = match args.sigma {
        Some(sigma) => GaussianFilter::from_sigma(sigma)?,
        None => GaussianFilter::paper(),
    };
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating output directory {}", args.out.display()))?;
    let reference = zoneplate::zone_plate_reference(args.size, &filter, args.supersampling)
        .context("computing the reference image")?;
    save(&reference, &args.out.join("zoneplate-reference.png"))?;

    println!(
        "zone plate sin(x²+y²), {0}×{0} px, x,y ∈ [0, √(π·{0})], 1 sample/px, \
         Gaussian σ = {1:.4} px (FWHM {4:.3} px, cut at 3σ), {2} seeds, reference {3}×{3} sub-samples/px",
        args.size,
        filter.sigma(),
        args.seeds,
        args.supersampling,
        filter.sigma() * 2.0 * (2.0 * std::f64::consts::LN_2).sqrt()
    );
    println!(
        "{:<12} {:>10} {:>8} {:>12} {:>10}",
        "sampler", "RMS dB", "std", "samples", "paper dB"
    );
    for (sampler, source) in &sources {
        let result =
            zoneplate::run_source(source.as_ref(), &reference, &filter, args.seeds, args.seed)
                .with_context(|| format!("zone plate with sampler `{}`", sampler.name()))?;
        let mean_count =
            result.sample_counts.iter().sum::<usize>() as f64 / result.sample_counts.len() as f64;
        let paper = sampler
            .paper_db()
            .map_or_else(|| "-".to_owned(), |d| format!("{d:.2}"));
        println!(
            "{:<12} {:>10.3} {:>8.3} {:>12.0} {:>10}",
            sampler.name(),
            result.mean_db(),
            result.std_db(),
            mean_count,
            paper
        );
        save(
            &result.first_image,
            &args.out.join(format!("zoneplate-{}.png", sampler.name())),
        )?;
    }
    println!("images in {}", args.out.display());
    Ok(())
}

/// `--sigma`: a finite standard deviation in (0, [`MAX_SIGMA`]] pixels, a
/// range the flag's value alone decides (so a usage error, exit 2).
fn sigma_in_range(s: &str) -> Result<f64, String> {
    let sigma: f64 = s.parse().map_err(|e| format!("{e}"))?;
    if sigma.is_finite() && sigma > 0.0 && sigma <= MAX_SIGMA {
        Ok(sigma)
    } else {
        Err(format!("{s} is not in (0, {MAX_SIGMA}] pixels"))
    }
}
