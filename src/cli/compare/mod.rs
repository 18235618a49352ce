//! `polyomino compare`: run time against error for the environment
//! samplers on one scene. Checks every input and output before rendering,
//! obtains the reference (cached in DIR with its parameters), sweeps samplers
//! × spp × seeds with one progress bar, then writes DIR/results.csv, the
//! plots DIR/error-vs-spp.{png,svg} and DIR/error-vs-time.{png,svg}, and
//! DIR/crops-<spp>spp.png, and prints a summary table; `--replot` redraws
//! the plots and tables from an earlier run's DIR/results.csv
//! (`report.rs`). The machinery is [`polyomino::analysis::compare`].

mod report;

use super::write_png;
use anyhow::{Context, bail, ensure};
use polyomino::analysis::compare::{
    self, ReferenceParams, ReferenceStatus, Run, SweepConfig, crops, csv, reference,
};
use polyomino::render::integrator::MAX_ENV_SAMPLES;
use polyomino::render::{Environment, Image, RenderSettings, Scene, Strategy, film};
use polyomino::sampler::build::SAMPLER_NAMES;
use report::{PlotFiles, print_ratios, print_summary};
use std::collections::HashMap;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `polyomino compare`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The scene file (TOML).
    pub scene: PathBuf,
    /// Comma-separated environment samplers to compare.
    #[arg(long, default_value = "polyomino,jitter,independent,sobol", value_parser = sampler_list)]
    pub samplers: SamplerList,
    /// Comma-separated samples per pixel; `a,b,...,c` continues the ratio b/a up to c.
    #[arg(long, default_value = "1,2,4,...,256", value_parser = spp_list)]
    pub spp: SppList,
    /// Samples per pixel of the reference (independent sampler, MIS), at
    /// least 2: it is rendered in two halves, whose difference measures
    /// its own noise.
    #[arg(long, default_value_t = 4096, value_parser = clap::value_parser!(u32).range(2..))]
    pub reference_spp: u32,
    /// One bounce, environment light only.
    #[arg(long)]
    pub direct_only: bool,
    /// Seeds per (sampler, spp): 0, 1, ..., seeds − 1.
    #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u32).range(1..))]
    pub seeds: u32,
    /// Output directory (created if missing; default: compare/<scene name>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Film width (default: the scene's; the height follows the aspect unless given).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=16_384))]
    pub width: Option<u32>,
    /// Film height (default: the scene's, or the aspect ratio of --width).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=16_384))]
    pub height: Option<u32>,
    /// Environment samples per path vertex, 1 to 1024 (default: the scene's
    /// `render.env_samples`).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=MAX_ENV_SAMPLES as i64))]
    pub env_samples: Option<u32>,
    /// Maximum path vertices, at least 1 (default: the scene's `render.max_depth`).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub max_depth: Option<u32>,
    /// Compared samplers draw over the whole sphere and cull below the
    /// horizon, instead of sampling the shading hemisphere.
    #[arg(long)]
    pub env_sphere: bool,
    /// The spp whose images are cropped side by side (the nearest listed spp is used).
    #[arg(long, default_value_t = 16)]
    pub crop_spp: u32,
    /// Side of the crop in film pixels (default: a quarter of the shorter film side, at least 16).
    #[arg(long)]
    pub crop_size: Option<u32>,
    /// Worker threads, 1 to 1024 (default: all cores).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=super::MAX_THREADS))]
    pub threads: Option<u32>,
    /// Render nothing: redraw the plots and tables from DIR/results.csv of an
    /// earlier run (the crops need the images and are left as they are).
    #[arg(long)]
    pub replot: bool,
}

/// Parses `1,2,4` or `1,2,...,256` (the ratio of the first two continued).
pub fn parse_spp_list(text: &str) -> anyhow::Result<Vec<u32>> {
    let tokens: Vec<&str> = text.split(',').map(str::trim).collect();
    let mut spps: Vec<u32> = Vec::new();
    let mut i = 0;
    while i < tokens.len() {
        let t = tokens[i];
        if t == "..." {
            let (Some(&a), Some(&b), Some(end)) = (
                spps.len().checked_sub(2).map(|k| &spps[k]),
                spps.last(),
                tokens.get(i + 1),
            ) else {
                bail!("bad --spp list {text:?}: `...` needs two values before it and one after");
            };
            let end: u32 = end.parse().map_err(|_| {
                anyhow::anyhow!("bad --spp list {text:?}: {end:?} is not a whole number")
            })?;
            ensure!(
                b > a && b % a == 0,
                "bad --spp list {text:?}: `...` continues an integer ratio, but {b}/{a} is not one"
            );
            let mut v = b;
            while let Some(next) = v.checked_mul(b / a) {
                if next > end {
                    break;
                }
                spps.push(next);
                v = next;
            }
            ensure!(
                v == end,
                "bad --spp list {text:?}: {end} is not reached by multiplying by {}",
                b / a
            );
            i += 2;
            continue;
        }
        let v: u32 = t
            .parse()
            .map_err(|_| anyhow::anyhow!("bad --spp list {text:?}: {t:?} is not a whole number"))?;
        ensure!(v >= 1, "bad --spp list {text:?}: spp must be at least 1");
        spps.push(v);
        i += 1;
    }
    ensure!(!spps.is_empty(), "bad --spp list {text:?}: no values");
    let mut sorted = spps.clone();
    sorted.sort_unstable();
    sorted.dedup();
    ensure!(
        sorted.len() == spps.len(),
        "bad --spp list {text:?}: a value is repeated"
    );
    Ok(sorted)
}

/// `--samplers`, checked by clap (a bad list is a usage error).
#[derive(Clone, Debug)]
pub struct SamplerList(pub Vec<String>);

/// `--spp`, checked by clap.
#[derive(Clone, Debug)]
pub struct SppList(pub Vec<u32>);

fn sampler_list(text: &str) -> Result<SamplerList, String> {
    parse_samplers(text)
        .map(SamplerList)
        .map_err(|e| e.to_string())
}

fn spp_list(text: &str) -> Result<SppList, String> {
    parse_spp_list(text).map(SppList).map_err(|e| e.to_string())
}

/// Parses the comma-separated sampler names, refusing unknown and repeated ones.
pub fn parse_samplers(text: &str) -> anyhow::Result<Vec<String>> {
    let mut names: Vec<String> = Vec::new();
    for name in text.split(',').map(str::trim) {
        ensure!(
            SAMPLER_NAMES.contains(&name),
            "unknown sampler {name:?} in --samplers; valid samplers: {}",
            SAMPLER_NAMES.join(", ")
        );
        ensure!(
            !names.iter().any(|n| n == name),
            "sampler {name:?} is repeated in --samplers"
        );
        names.push(name.to_owned());
    }
    Ok(names)
}

fn progress_bar(len: u64, template: &str) -> indicatif::ProgressBar {
    if std::io::stderr().is_terminal() {
        indicatif::ProgressBar::new(len).with_style(
            indicatif::ProgressStyle::with_template(template).expect("the template is valid"),
        )
    } else {
        indicatif::ProgressBar::hidden()
    }
}

fn scene_name(path: &Path) -> String {
    path.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "scene".to_owned())
}

fn probe_name(environment: &Environment) -> String {
    match environment {
        Environment::Constant(_) => "constant".to_owned(),
        Environment::Probe { path, .. } => path
            .file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| path.display().to_string()),
    }
}

/// The listed spp nearest to `wanted` in ratio.
fn nearest_spp(spps: &[u32], wanted: u32) -> u32 {
    let distance = |s: u32| (f64::from(s).ln() - f64::from(wanted.max(1)).ln()).abs();
    *spps
        .iter()
        .min_by(|a, b| distance(**a).total_cmp(&distance(**b)))
        .expect("the spp list is not empty")
}

/// `--out`, or `compare/<scene name>`.
fn output_dir(args: &Args) -> PathBuf {
    args.out
        .clone()
        .unwrap_or_else(|| PathBuf::from("compare").join(scene_name(&args.scene)))
}

/// Runs `polyomino compare`.
pub fn run(args: Args) -> anyhow::Result<()> {
    if args.replot {
        return report::replot(&output_dir(&args));
    }
    // Every input and output is checked before anything is rendered.
    let samplers = args.samplers.0.clone();
    let spps = args.spp.0.clone();
    let mut scene = Scene::load(&args.scene)?;
    for warning in &scene.warnings {
        eprintln!("polyomino: warning: {warning}");
    }
    let (w0, h0) = (scene.width, scene.height);
    match (args.width, args.height) {
        (Some(w), Some(h)) => (scene.width, scene.height) = (w, h),
        (Some(w), None) => {
            scene.width = w;
            scene.height = ((f64::from(w) * f64::from(h0) / f64::from(w0)).round() as u32).max(1);
        }
        (None, Some(h)) => {
            scene.height = h;
            scene.width = ((f64::from(h) * f64::from(w0) / f64::from(h0)).round() as u32).max(1);
        }
        (None, None) => {}
    }
    let name = scene_name(&args.scene);
    let dir = output_dir(&args);
    std::fs::create_dir_all(&dir)
        .with_context(|| format!("cannot create the output directory {}", dir.display()))?;
    let crop_spp = nearest_spp(&spps, args.crop_spp);
    let crops_file = dir.join(format!("crops-{crop_spp}spp.png"));
    let csv_file = dir.join("results.csv");
    let plots = PlotFiles::in_dir(&dir);
    for path in plots.all().into_iter().chain([
        csv_file.as_path(),
        &crops_file,
        &dir.join(reference::REFERENCE_EXR),
        &dir.join(reference::REFERENCE_TOML),
    ]) {
        film::check_writable(path)?;
    }
    let settings = RenderSettings {
        spp: 1,
        max_depth: args.max_depth.unwrap_or(scene.render.max_depth),
        env_samples: args.env_samples.unwrap_or(scene.render.env_samples),
        direct_only: args.direct_only,
        seed: 0,
        strategy: Strategy::Mis,
        env_hemisphere: !args.env_sphere,
    };
    let params = ReferenceParams::new(&scene, &args.scene, &settings, args.reference_spp)?;

    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(threads) = args.threads {
        pool = pool.num_threads(threads as usize);
    }
    let pool = pool.build().context("cannot start the render threads")?;
    let probe = probe_name(&scene.environment);
    println!(
        "compare {} ({}x{}, probe {probe}, {} env samples/vertex {}{}): samplers {}, spp {:?}, {} seeds -> {}",
        args.scene.display(),
        scene.width,
        scene.height,
        settings.env_samples,
        if settings.env_hemisphere {
            "in the hemisphere"
        } else {
            "over the sphere"
        },
        if settings.direct_only {
            ", direct only"
        } else {
            ""
        },
        samplers.join(","),
        spps,
        args.seeds,
        dir.display()
    );

    let reference_bar = progress_bar(
        0,
        "{spinner} reference {bar:40} {pos}/{len} tiles {elapsed}/{eta}",
    );
    let started = Instant::now();
    let (reference, status) = pool.install(|| {
        reference::obtain(&dir, &scene, &params, &reference_bar, |reason| {
            let [a, b] = params.half_spp();
            println!(
                "reference: rendering ({reason}; independent, MIS, {} spp in halves of {a} and {b}, seeds {} and {})",
                params.spp,
                params.seed,
                params.seed + 1
            );
        })
    })?;
    reference_bar.finish_and_clear();
    match &status {
        ReferenceStatus::Cached => println!(
            "reference: cached ({}, {} spp)",
            dir.join(reference::REFERENCE_EXR).display(),
            params.spp
        ),
        ReferenceStatus::Rendered { .. } => println!(
            "reference: rendered in {:.2} s -> {}",
            started.elapsed().as_secs_f64(),
            dir.join(reference::REFERENCE_EXR).display()
        ),
    }
    println!(
        "reference: its own noise, RMSE {:.5} and relMSE {:.5} (from its halves), is taken out of every error",
        reference.noise.mse.sqrt(),
        reference.noise.relmse
    );
    let reference_image = &reference.image;

    let config = SweepConfig {
        samplers: samplers.clone(),
        spps: spps.clone(),
        seeds: args.seeds,
        settings,
    };
    let bar = progress_bar(
        config.renders(),
        "{spinner} sweep {bar:40} {pos}/{len} renders {elapsed}/{eta} {msg}",
    );
    let mut crop_images: HashMap<String, Image> = HashMap::new();
    let runs: Vec<Run> = pool.install(|| {
        compare::sweep(&scene, &reference, &config, |run, image| {
            if run.spp == crop_spp && run.seed == 0 {
                crop_images.insert(run.sampler.clone(), image.clone());
            }
            bar.set_message(format!("{} {} spp seed {}", run.sampler, run.spp, run.seed));
            bar.inc(1);
        })
    })?;
    bar.finish_and_clear();
    if let Some(bad) = runs.iter().find(|r| !r.rmse.is_finite()) {
        eprintln!(
            "polyomino: warning: {} at {} spp, seed {} has a non-finite RMSE",
            bad.sampler, bad.spp, bad.seed
        );
    }

    csv::write_csv(&csv_file, &name, &probe, &runs)?;
    let rows = compare::summarise(&runs);
    plots.write(&rows, &samplers, args.seeds)?;

    let side = args
        .crop_size
        .unwrap_or((scene.width.min(scene.height) / 4).max(16));
    let cropped: Vec<&Image> = samplers.iter().map(|s| &crop_images[s]).collect();
    let rect = crops::choose_crop(reference_image, &cropped, side)?;
    let mut panels: Vec<(&str, &Image)> = vec![("reference", reference_image)];
    let labels: Vec<String> = samplers
        .iter()
        .map(|s| format!("{s} {crop_spp} spp"))
        .collect();
    panels.extend(
        labels
            .iter()
            .map(String::as_str)
            .zip(cropped.iter().copied()),
    );
    write_png(
        &crops_file,
        &crops::crops_image(&panels, rect, scene.exposure, 256)?,
    )?;

    print_summary(&rows);
    print_ratios(&rows, &samplers);
    println!(
        "crop: {}x{} at ({}, {}), the window of largest summed relative squared error of the {crop_spp}-spp images (seed 0)",
        rect.side, rect.side, rect.x, rect.y
    );
    println!(
        "{} renders in {:.1} s -> {}, {} (and .svg), {} (and .svg), {}",
        runs.len(),
        started.elapsed().as_secs_f64(),
        csv_file.display(),
        plots.spp_png.display(),
        plots.time_png.display(),
        crops_file.display()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spp_lists_with_and_without_ellipsis() {
        assert_eq!(parse_spp_list("1,4").unwrap(), vec![1, 4]);
        assert_eq!(parse_spp_list("16, 1,4").unwrap(), vec![1, 4, 16]);
        assert_eq!(
            parse_spp_list("1,2,4,...,256").unwrap(),
            vec![1, 2, 4, 8, 16, 32, 64, 128, 256]
        );
        assert_eq!(parse_spp_list("1,4,...,64").unwrap(), vec![1, 4, 16, 64]);
        for bad in [
            "",
            "0",
            "1,x",
            "1,2,...,100",
            "1,3,...",
            "...,4",
            "4,4",
            "-1",
        ] {
            let err = parse_spp_list(bad).unwrap_err().to_string();
            assert!(err.contains("--spp"), "{bad}: {err}");
        }
    }

    #[test]
    fn sampler_lists() {
        assert_eq!(
            parse_samplers("jitter, sobol").unwrap(),
            vec!["jitter", "sobol"]
        );
        let err = parse_samplers("jitter,halton").unwrap_err().to_string();
        assert!(err.contains("halton") && err.contains("polyomino"), "{err}");
        assert!(parse_samplers("sobol,sobol").is_err());
    }

    #[test]
    fn nearest_spp_in_ratio() {
        assert_eq!(nearest_spp(&[1, 4, 128], 16), 4);
        assert_eq!(nearest_spp(&[1, 2, 32], 16), 32);
        assert_eq!(nearest_spp(&[1, 4, 16, 64], 16), 16);
        assert_eq!(nearest_spp(&[1, 2], 16), 2);
    }
}
