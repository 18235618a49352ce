//! The sweep of a comparison: every sampler at every spp over `seeds` seeds,
//! each render timed (wall clock of [`render`] alone; building a sampler's
//! tables is a one-off cost, done once per sampler before the sweep) and its
//! rays counted, its error measured against the reference. Each sampler is
//! first warmed up by one untimed 1-spp render, so that tables a sampler
//! builds lazily on first use are not charged to whichever render came
//! first. The loop runs
//! seed → spp → sampler, so that load from elsewhere on the machine falls on
//! every sampler alike instead of on whichever ran last.

use super::{CompareError, Reference, image_error};
use crate::render::environment::build_sampler;
use crate::render::{Image, RenderSettings, Scene, render};
use crate::sampler::EnvSampler;
use std::time::Instant;

/// The seed of the untimed warm-up render of each sampler.
const WARM_UP_SEED: u64 = 1 << 41;

/// What to sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepConfig {
    /// Sampler names (see [`crate::sampler::build::SAMPLER_NAMES`]).
    pub samplers: Vec<String>,
    /// Samples per pixel, each at least 1.
    pub spps: Vec<u32>,
    /// Seeds `0..seeds`.
    pub seeds: u32,
    /// Everything but `spp` and `seed`, which the sweep sets.
    pub settings: RenderSettings,
}

impl SweepConfig {
    /// Number of renders in the sweep.
    pub fn renders(&self) -> u64 {
        self.samplers.len() as u64 * self.spps.len() as u64 * u64::from(self.seeds)
    }
}

/// One render of the sweep and its measurements.
#[derive(Clone, Debug, PartialEq)]
pub struct Run {
    pub sampler: String,
    pub spp: u32,
    pub seed: u64,
    pub rmse: f64,
    pub relmse: f64,
    /// Wall-clock seconds of the render.
    pub seconds: f64,
    /// Primary + shadow + bounce rays.
    pub rays: u64,
}

/// Runs the sweep on the current rayon pool. `on_render` is called after
/// every render with its run and image (to keep crops, advance a progress
/// bar); renders use a hidden per-render progress bar.
pub fn sweep(
    scene: &Scene,
    reference: &Reference,
    config: &SweepConfig,
    mut on_render: impl FnMut(&Run, &Image),
) -> Result<Vec<Run>, CompareError> {
    if config.seeds == 0 {
        return Err(CompareError::InvalidParameter {
            name: "seeds",
            value: "0".into(),
            reason: "at least one seed is needed".into(),
        });
    }
    if let Some(&bad) = config.spps.iter().find(|&&s| s == 0) {
        return Err(CompareError::InvalidParameter {
            name: "spp",
            value: bad.to_string(),
            reason: "every spp must be at least 1".into(),
        });
    }
    let samplers: Vec<Box<dyn EnvSampler>> = config
        .samplers
        .iter()
        .map(|name| build_sampler(&scene.environment, name))
        .collect::<Result<_, _>>()?;
    let hidden = indicatif::ProgressBar::hidden();
    for sampler in &samplers {
        let warm_up = RenderSettings {
            spp: 1,
            seed: WARM_UP_SEED,
            ..config.settings
        };
        render(scene, sampler.as_ref(), &warm_up, &hidden)?;
    }
    let mut runs = Vec::with_capacity(config.renders() as usize);
    for seed in 0..u64::from(config.seeds) {
        for &spp in &config.spps {
            for (name, sampler) in config.samplers.iter().zip(&samplers) {
                let settings = RenderSettings {
                    spp,
                    seed,
                    ..config.settings
                };
                let start = Instant::now();
                let (image, stats) = render(scene, sampler.as_ref(), &settings, &hidden)?;
                let seconds = start.elapsed().as_secs_f64();
                let error = image_error(&image, &reference.image, reference.noise)?;
                if !(error.rmse.is_finite() && error.relmse.is_finite()) {
                    return Err(CompareError::NonFiniteError {
                        sampler: name.clone(),
                        spp,
                        seed,
                        rmse: error.rmse,
                    });
                }
                let run = Run {
                    sampler: name.clone(),
                    spp,
                    seed,
                    rmse: error.rmse,
                    relmse: error.relmse,
                    seconds,
                    rays: stats.total_rays(),
                };
                on_render(&run, &image);
                runs.push(run);
            }
        }
    }
    Ok(runs)
}
