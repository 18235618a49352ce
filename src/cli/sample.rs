//! `polyomino sample`: draws directions from a probe with a named sampler and
//! writes them as CSV (`x,y,z,pdf,r,g,b,weight`, world frame +Y up), draws
//! them over the tonemapped probe as a PNG, or prints a short summary
//! comparing the estimate `Σ w·L` with the brute-force `∫ L dω`.

use anyhow::{Context, bail};
use glam::Vec3;
use polyomino::probe::{Probe, ProbeOptions, luminance};
use polyomino::sampler::build::{SAMPLER_NAMES, build};
use polyomino::sampler::{EnvSample, Hemisphere};
use rand::SeedableRng;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Arguments of `polyomino sample`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Lat-long probe (OpenEXR or Radiance .hdr).
    pub probe: PathBuf,
    /// Number of samples to draw.
    #[arg(short = 'n', long = "count", default_value_t = 1024)]
    pub count: usize,
    /// Sampler: polyomino (density placement, systematic acceptance),
    /// polyomino-density, polyomino-tabulated, polyomino-hybrid,
    /// polyomino-systematic (the same as polyomino), independent, jitter or
    /// sobol.
    #[arg(long, default_value = "polyomino", value_parser = clap::builder::PossibleValuesParser::new(SAMPLER_NAMES))]
    pub sampler: String,
    /// Seed of the random number generator.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Restrict to the hemisphere around this world-space normal, "x,y,z"
    /// (any length; not zero, denormal or infinite).
    #[arg(long, value_parser = parse_normal, allow_hyphen_values = true)]
    pub normal: Option<Vec3>,
    /// Write the samples as CSV here.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Draw the samples over the tonemapped probe into this PNG.
    #[arg(long, value_parser = super::png_path)]
    pub png: Option<PathBuf>,
    /// Rotation of the probe about +Y, degrees (finite).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true, value_parser = parse_rotation)]
    pub rotation: f64,
    /// Radiance scale (finite, ≥ 0).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true, value_parser = parse_scale)]
    pub scale: f32,
}

/// `--normal`: three numbers that make a hemisphere's normal.
fn parse_normal(s: &str) -> Result<Vec3, String> {
    let v = parse_vec3(s)?;
    Hemisphere::new(v).map_err(|e| e.to_string())?;
    Ok(v)
}

/// `--rotation`: a finite angle, as the probe's options require.
fn parse_rotation(s: &str) -> Result<f64, String> {
    let v: f64 = s.parse().map_err(|e| format!("{e}"))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("{v} is not a finite angle"))
    }
}

/// `--scale`: finite and ≥ 0, as the probe's options require.
fn parse_scale(s: &str) -> Result<f32, String> {
    let v: f32 = s.parse().map_err(|e| format!("{e}"))?;
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(format!("{v} is not a finite scale ≥ 0"))
    }
}

fn parse_vec3(s: &str) -> Result<Vec3, String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(format!("expected x,y,z, got {s:?}"));
    }
    let mut v = [0.0f32; 3];
    for (slot, p) in v.iter_mut().zip(&parts) {
        *slot = p.parse().map_err(|e| format!("{p:?} in {s:?}: {e}"))?;
    }
    Ok(Vec3::from_array(v))
}

/// Runs `polyomino sample`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let options = ProbeOptions::new()
        .rotation_degrees(args.rotation)
        .scale(args.scale);
    // Refuse an unwritable output before loading or sampling anything.
    for path in args.csv.iter().chain(args.png.iter()) {
        polyomino::render::film::check_writable(path)?;
    }
    if let (Some(csv), Some(png)) = (&args.csv, &args.png) {
        anyhow::ensure!(
            !polyomino::render::film::same_output(csv, png),
            "--csv {} and --png {} are one file: give each its own",
            csv.display(),
            png.display()
        );
    }
    let probe = Arc::new(Probe::load(&args.probe, options)?);
    for warning in probe.load_warnings() {
        eprintln!("polyomino: warning: {warning}");
    }
    let hemisphere = args
        .normal
        .map(Hemisphere::new)
        .transpose()
        .context("--normal")?;
    let sampler = build(&args.sampler, probe.clone())?;
    let mut rng = rand_pcg::Pcg64::seed_from_u64(args.seed);
    let mut samples = Vec::new();
    sampler.prepare(hemisphere.is_some());
    sampler.sample(args.count, hemisphere, &mut rng, &mut samples)?;

    if let Some(path) = &args.csv {
        write_csv(path, &samples)?;
    }
    if let Some(path) = &args.png {
        write_png(path, &probe, &samples)?;
    }
    if args.csv.is_none() {
        // A fold from +0.0, not `sum`: the float sum of no terms is −0.0.
        let estimate = samples.iter().fold(0.0f64, |acc, s| {
            acc + s.weight as f64 * luminance(s.radiance) as f64
        });
        let mean_weight = if samples.is_empty() {
            0.0
        } else {
            samples.iter().map(|s| s.weight as f64).sum::<f64>() / samples.len() as f64
        };
        let (reference, domain) = match hemisphere {
            None => (probe.integral_luminance(), "sphere"),
            Some(h) => (
                probe.integral_luminance_weighted(|d| if h.contains(d) { 1.0 } else { 0.0 }),
                "hemisphere",
            ),
        };
        let mut summary = format!(
            "sampler      {}\nsamples      {} (requested {})\nmean weight  {mean_weight:.6e} sr\n\
             Σ w·L        {estimate:.6e}\n∫ L dω       {reference:.6e} (brute force over the {domain})",
            sampler.name(),
            samples.len(),
            args.count
        );
        if reference > 0.0 {
            summary.push_str(&format!("\nratio        {:.5}", estimate / reference));
        }
        // Not after a PNG's bytes on standard output.
        if args
            .png
            .as_deref()
            .is_some_and(polyomino::render::film::is_standard_output)
        {
            eprintln!("{summary}");
        } else {
            println!("{summary}");
        }
    }
    Ok(())
}

fn write_csv(path: &Path, samples: &[EnvSample]) -> anyhow::Result<()> {
    polyomino::render::film::write_atomically(path, |tmp| write_csv_to(tmp, path, samples))
}

/// Writes the CSV into `tmp`; errors name `path`, the file the user asked for.
fn write_csv_to(tmp: &Path, path: &Path, samples: &[EnvSample]) -> anyhow::Result<()> {
    let file =
        std::fs::File::create(tmp).with_context(|| format!("cannot create {}", path.display()))?;
    let mut w = std::io::BufWriter::new(file);
    let write_err = || format!("cannot write {}", path.display());
    writeln!(w, "x,y,z,pdf,r,g,b,weight").with_context(write_err)?;
    for s in samples {
        let (d, c) = (s.direction, s.radiance);
        writeln!(
            w,
            "{},{},{},{},{},{},{},{}",
            d.x, d.y, d.z, s.pdf, c.x, c.y, c.z, s.weight
        )
        .with_context(write_err)?;
    }
    w.flush().with_context(write_err)?;
    Ok(())
}

/// The probe with exposure set so its mean luminance maps to 0.18, Reinhard
/// tonemapped and sRGB encoded, with each sample a 3×3 red dot at its (u, v).
fn write_png(path: &Path, probe: &Probe, samples: &[EnvSample]) -> anyhow::Result<()> {
    let (w, h) = (probe.width(), probe.height());
    let mean = probe.integral_luminance() / (4.0 * std::f64::consts::PI);
    let exposure = if mean > 0.0 {
        (0.18 / mean) as f32
    } else {
        1.0
    };
    let encode = |x: f32| {
        let t = x / (1.0 + x);
        let s = if t <= 0.003_130_8 {
            12.92 * t
        } else {
            1.055 * t.powf(1.0 / 2.4) - 0.055
        };
        (s.clamp(0.0, 1.0) * 255.0 + 0.5) as u8
    };
    let mut buf = Vec::with_capacity(w * h * 3);
    for px in probe.pixels() {
        buf.extend(px.iter().map(|&c| encode(c * exposure)));
    }
    for s in samples {
        let (i, j) = probe.pixel_of(s.direction);
        for dj in -1i64..=1 {
            for di in -1i64..=1 {
                let jj = j as i64 + dj;
                if jj < 0 || jj >= h as i64 {
                    continue;
                }
                let ii = (i as i64 + di).rem_euclid(w as i64);
                let k = (jj as usize * w + ii as usize) * 3;
                buf[k..k + 3].copy_from_slice(&[255, 0, 0]);
            }
        }
    }
    if w > u32::MAX as usize || h > u32::MAX as usize {
        bail!("probe too large for a PNG");
    }
    polyomino::render::film::write_png_rgb8(path, &buf, w as u32, h as u32)
        .with_context(|| format!("cannot write {}", path.display()))
}
