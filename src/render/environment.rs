//! Turning a scene's `[environment]` into the one environment sampler a
//! render uses: a [`ConstantEnvironment`] for `constant = [...]` with the
//! `uniform` or `cosine` samplers, otherwise the probe (loaded with its
//! rotation and scale) behind the named sampler from [`crate::sampler`].
//! Only the requested sampler is built.

use crate::probe::{Probe, ProbeError, ProbeOptions};
use crate::render::constant_env::{ConstantEnvironment, ConstantSampling};
use crate::render::scene::Environment;
use crate::sampler::EnvSampler;
use std::path::PathBuf;
use std::sync::Arc;

/// Why the environment sampler could not be built.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EnvironmentError {
    #[error(transparent)]
    Probe(#[from] ProbeError),
    #[error("environment sampler `{name}` cannot be built for {what}: {reason}")]
    Sampler {
        name: String,
        what: String,
        reason: String,
    },
}

/// Side of the lat-long image that stands for a constant environment when a
/// probe-based sampler is asked to sample it.
const CONSTANT_PROBE_WIDTH: usize = 64;

/// Builds the sampler `name` for `environment`.
pub fn build_sampler(
    environment: &Environment,
    name: &str,
) -> Result<Box<dyn EnvSampler>, EnvironmentError> {
    build_sampler_reporting(environment, name, &mut |_| {})
}

/// [`build_sampler`], telling `warn` what the user should hear of: the
/// probe's pixels clamped to 0 (negative, NaN or infinite), once.
pub fn build_sampler_reporting(
    environment: &Environment,
    name: &str,
    warn: &mut dyn FnMut(String),
) -> Result<Box<dyn EnvSampler>, EnvironmentError> {
    match environment {
        Environment::Constant(radiance) => match name {
            "uniform" => Ok(Box::new(ConstantEnvironment::new(
                *radiance,
                ConstantSampling::Uniform,
            ))),
            "cosine" => Ok(Box::new(ConstantEnvironment::new(
                *radiance,
                ConstantSampling::Cosine,
            ))),
            _ => {
                let probe =
                    Probe::constant(CONSTANT_PROBE_WIDTH, CONSTANT_PROBE_WIDTH / 2, *radiance)?;
                probe_sampler(
                    name,
                    probe,
                    "a constant environment (which also accepts `uniform` and `cosine`)".into(),
                )
            }
        },
        Environment::Probe {
            path,
            rotation_degrees,
            scale,
        } => {
            let options = ProbeOptions::new()
                .rotation_degrees(f64::from(*rotation_degrees))
                .scale(*scale);
            let probe = Probe::load(path, options)?;
            for warning in probe.load_warnings() {
                warn(warning);
            }
            probe_sampler(name, probe, describe(path))
        }
    }
}

fn describe(path: &std::path::Path) -> String {
    PathBuf::from(path).display().to_string()
}

fn probe_sampler(
    name: &str,
    probe: Probe,
    what: String,
) -> Result<Box<dyn EnvSampler>, EnvironmentError> {
    crate::sampler::build::build(name, Arc::new(probe)).map_err(|e| EnvironmentError::Sampler {
        name: name.to_owned(),
        what,
        reason: e.to_string(),
    })
}
