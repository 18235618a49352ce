//! The sampler factory: a sampler by its command-line name, built from a probe
//! with only the tables that sampler needs (the alias table and importance
//! map for `independent`, the importance map's summed-area tables for
//! `polyomino`, the lat-long warp for `jitter` and `sobol`).

use crate::importance::ImportanceMap;
use crate::probe::Probe;
use crate::sampler::EnvSampler;
use crate::sampler::independent::IndependentSampler;
use crate::sampler::jitter::JitterSampler;
use crate::sampler::polyomino::{Acceptance, Placement, PolyominoOptions, PolyominoSampler};
use crate::sampler::sobol::SobolSampler;
use std::sync::Arc;

/// The names [`build`] accepts.
pub const SAMPLER_NAMES: &[&str] = &[
    "polyomino",
    "independent",
    "jitter",
    "sobol",
    "polyomino-tabulated",
    "polyomino-density",
    "polyomino-hybrid",
    "polyomino-systematic",
];

/// Why [`build`] could not make a sampler.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum BuildError {
    /// The name is not one of [`SAMPLER_NAMES`].
    #[error("unknown sampler {name:?}; valid samplers: {valid}")]
    UnknownSampler { name: String, valid: String },
}

/// A sampler by name, for `probe`.
pub fn build(name: &str, probe: Arc<Probe>) -> Result<Box<dyn EnvSampler>, BuildError> {
    match name {
        "independent" => {
            let map = Arc::new(ImportanceMap::build(&probe));
            Ok(Box::new(IndependentSampler::new(probe, map)))
        }
        "polyomino"
        | "polyomino-tabulated"
        | "polyomino-density"
        | "polyomino-hybrid"
        | "polyomino-systematic" => {
            let placement = match name {
                "polyomino-tabulated" => Placement::Tabulated,
                "polyomino-density" => Placement::Density,
                "polyomino-hybrid" => Placement::Hybrid,
                _ => Placement::default(),
            };
            let map = ImportanceMap::build(&probe);
            Ok(Box::new(PolyominoSampler::new(
                probe,
                &map,
                PolyominoOptions {
                    placement,
                    // `polyomino`, the renderer's default, is density
                    // placement with systematic acceptance: exact counts,
                    // 4–22 % lower RMSE than the paper's thresholds (README).
                    acceptance: if matches!(name, "polyomino" | "polyomino-systematic") {
                        Acceptance::Systematic
                    } else {
                        Acceptance::Threshold
                    },
                    ..PolyominoOptions::default()
                },
            )))
        }
        "jitter" => Ok(Box::new(JitterSampler::new(probe))),
        "sobol" => Ok(Box::new(SobolSampler::new(probe))),
        other => Err(BuildError::UnknownSampler {
            name: other.to_string(),
            valid: SAMPLER_NAMES.join(", "),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn builds_every_name_and_refuses_others() {
        let probe = Arc::new(Probe::constant(16, 8, Vec3::ONE).unwrap());
        for &name in SAMPLER_NAMES {
            let built = build(name, probe.clone()).unwrap().name();
            // `polyomino` is the default, which has its own name too.
            assert!(built == name || name == "polyomino", "{name} → {built}");
        }
        assert_eq!(
            build("polyomino", probe.clone()).unwrap().name(),
            "polyomino-systematic"
        );
        let err = build("halton", probe).err().unwrap();
        let msg = err.to_string();
        assert!(
            msg.contains("halton")
                && msg.contains("polyomino, independent, jitter, sobol, polyomino-tabulated"),
            "{msg}"
        );
    }
}
