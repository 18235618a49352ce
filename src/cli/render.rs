//! `polyomino render`: loads a scene, builds the one environment sampler it
//! needs, path-traces it on a tile-parallel rayon pool and writes a linear
//! EXR and a tonemapped PNG, then prints a one-line summary.

use anyhow::Context;
use polyomino::render::environment::build_sampler_reporting;
use polyomino::render::integrator::MAX_ENV_SAMPLES;
use polyomino::render::{RenderSettings, Scene, Strategy, film, render};
use polyomino::sampler::build::SAMPLER_NAMES;
use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `polyomino render`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The scene file (TOML).
    pub scene: PathBuf,
    /// Samples per pixel, at least 1 (default: the scene's `render.spp`).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub spp: Option<u32>,
    /// Environment sampler: polyomino (density placement, systematic
    /// acceptance), polyomino-density, polyomino-tabulated, polyomino-hybrid,
    /// polyomino-systematic (the same as polyomino), independent, jitter or
    /// sobol; also uniform or cosine for a constant environment (default: the
    /// scene's `render.sampler`).
    #[arg(long, value_parser = clap::builder::PossibleValuesParser::new(
        SAMPLER_NAMES.iter().chain(&["uniform", "cosine"])
    ))]
    pub sampler: Option<String>,
    /// Random seed (default: the scene's `render.seed`).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Linear OpenEXR output.
    #[arg(long, default_value = "render.exr", value_parser = super::exr_path)]
    pub out: PathBuf,
    /// Tonemapped sRGB PNG output.
    #[arg(long, default_value = "render.png", value_parser = super::png_path)]
    pub png: PathBuf,
    /// Exposure of the PNG in stops (default: the scene's `film.exposure`).
    #[arg(long, allow_hyphen_values = true, value_parser = parse_finite)]
    pub exposure: Option<f32>,
    /// One bounce: direct light only, from the environment and from
    /// emitters (seen directly or reflected once), no indirect light (clean
    /// sampler comparisons).
    #[arg(long)]
    pub direct_only: bool,
    /// Environment samples per path vertex, 1 to 1024 (default: the scene's
    /// `render.env_samples`).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=MAX_ENV_SAMPLES as i64))]
    pub env_samples: Option<u32>,
    /// Draw environment samples over the whole sphere and cull those below
    /// the horizon, instead of sampling the shading hemisphere.
    #[arg(long)]
    pub env_sphere: bool,
    /// Maximum path vertices, at least 1 (default: the scene's `render.max_depth`).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub max_depth: Option<u32>,
    /// Worker threads, 1 to 1024 (default: all cores).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=super::MAX_THREADS))]
    pub threads: Option<u32>,
}

/// A finite number (clap's own parser takes `nan` and `inf`).
pub(crate) fn parse_finite(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(v) => Err(format!("{v} is not finite")),
        Err(e) => Err(e.to_string()),
    }
}

/// Runs `polyomino render`.
pub fn run(args: Args) -> anyhow::Result<()> {
    // Fail on unwritable outputs before any work; one would overwrite the
    // other.
    anyhow::ensure!(
        !film::same_output(&args.out, &args.png),
        "--out {} and --png {} are one file: give each its own",
        args.out.display(),
        args.png.display()
    );
    film::check_writable(&args.out)?;
    film::check_writable(&args.png)?;
    let started = Instant::now();
    let scene = Scene::load(&args.scene)?;
    for warning in &scene.warnings {
        eprintln!("polyomino: warning: {warning}");
    }
    let sampler_name = args
        .sampler
        .clone()
        .unwrap_or_else(|| scene.render.sampler.clone());
    let env = build_sampler_reporting(&scene.environment, &sampler_name, &mut |warning| {
        eprintln!("polyomino: warning: {warning}")
    })
    .with_context(|| format!("building the environment of {}", args.scene.display()))?;
    let settings = RenderSettings {
        spp: args.spp.unwrap_or(scene.render.spp),
        max_depth: args.max_depth.unwrap_or(scene.render.max_depth),
        env_samples: args.env_samples.unwrap_or(scene.render.env_samples),
        direct_only: args.direct_only,
        seed: args.seed.unwrap_or(scene.render.seed),
        strategy: Strategy::Mis,
        env_hemisphere: !args.env_sphere,
    };

    let progress = if std::io::stderr().is_terminal() {
        indicatif::ProgressBar::new(0).with_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} rendering {bar:40} {pos}/{len} tiles {elapsed}/{eta}",
            )
            .expect("the template is valid"),
        )
    } else {
        indicatif::ProgressBar::hidden()
    };
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(threads) = args.threads {
        pool = pool.num_threads(threads as usize);
    }
    let pool = pool.build().context("cannot start the render threads")?;
    // The sampler's tables are built here, on the render's threads, so that
    // the summary's time and rays/s are those of rendering alone (`render`
    // would build them first) and the setup's time includes them.
    pool.install(|| env.prepare(settings.env_hemisphere));
    let setup = started.elapsed();
    let render_start = Instant::now();
    let (image, stats) = pool.install(|| render(&scene, env.as_ref(), &settings, &progress))?;
    let render_time = render_start.elapsed();
    progress.finish_and_clear();

    image.write_exr(&args.out)?;
    image.write_png(&args.png, args.exposure.unwrap_or(scene.exposure))?;
    let secs = render_time.as_secs_f64();
    let summary = format!(
        "rendered {} ({}x{}, {} spp, sampler {}, {} env samples/vertex{}{}) in {:.2} s (+{:.2} s setup, {} triangles, {} thread{}): \
         {:.2} M rays/s ({} primary + {} shadow + {} bounce), {} samples; env samples {} drawn, {} culled (BSDF·cos = 0), \
         {} shadow rays skipped (zero contribution){} -> {}, {}",
        args.scene.display(),
        scene.width,
        scene.height,
        settings.spp,
        env.name(),
        settings.env_samples,
        if settings.env_hemisphere {
            " in the hemisphere"
        } else {
            " over the sphere"
        },
        if settings.direct_only {
            ", direct only"
        } else {
            ""
        },
        secs,
        setup.as_secs_f64(),
        scene.geometry.triangles.len(),
        pool.current_num_threads(),
        if pool.current_num_threads() == 1 {
            ""
        } else {
            "s"
        },
        stats.total_rays() as f64 / secs / 1e6,
        stats.primary_rays,
        stats.shadow_rays,
        stats.bounce_rays,
        stats.samples,
        stats.env_samples,
        stats.env_culled,
        stats.shadow_skipped,
        if stats.nonfinite_samples > 0 {
            format!(", {} non-finite samples dropped", stats.nonfinite_samples)
        } else {
            String::new()
        } + &if stats.saturated_pixels > 0 {
            format!(
                ", {} pixels past f32's range saturated",
                stats.saturated_pixels
            )
        } else {
            String::new()
        },
        args.out.display(),
        args.png.display(),
    );
    // Not after an image's bytes on standard output.
    if film::is_standard_output(&args.out) || film::is_standard_output(&args.png) {
        eprintln!("{summary}");
    } else {
        println!("{summary}");
    }
    Ok(())
}
