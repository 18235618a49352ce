//! The sampler factory: a sampler by its command-line name, built from a probe
//! with only the tables that sampler needs (the alias table and importance
//! map for `independent`, the importance map's summed-area tables for
//! `polyomino`, the lat-long warp for `jitter` and `sobol`).

use crate::importance::ImportanceMap;
use crate::probe::Probe;
use crate::sampler::EnvSampler;
use crate::sampler::independent::IndependentSampler;
use crate::sampler::jitter::JitterSampler;
use crate::sampler::polyomino::{
    Acceptance, MAX_TABLE_DEPTH, Placement, PolyominoOptions, PolyominoSampler,
};
use crate::sampler::sobol::SobolSampler;
use std::sync::Arc;

/// The names [`build`] accepts: the default `polyomino`, the three
/// baselines, and every polyomino configuration by the name its sampler's
/// `name()` gives, so that a name printed by one run rebuilds its sampler.
pub const SAMPLER_NAMES: &[&str] = &[
    "polyomino",
    "independent",
    "jitter",
    "sobol",
    "polyomino-tabulated",
    "polyomino-density",
    "polyomino-hybrid",
    "polyomino-systematic",
    "polyomino-tabulated-systematic",
    "polyomino-tabulated-uniform",
    "polyomino-tabulated-uniform-systematic",
    "polyomino-hybrid-systematic",
];

/// The polyomino configurations by name. `polyomino`, the renderer's
/// default, is density placement with systematic acceptance: exact counts,
/// 4–22 % lower RMSE than the paper's thresholds (README); its sampler's
/// own name is `polyomino-systematic`.
const POLYOMINO_VARIANTS: [(&str, Placement, Acceptance); 9] = [
    ("polyomino", Placement::Density, Acceptance::Systematic),
    (
        "polyomino-systematic",
        Placement::Density,
        Acceptance::Systematic,
    ),
    (
        "polyomino-density",
        Placement::Density,
        Acceptance::Threshold,
    ),
    (
        "polyomino-tabulated",
        Placement::Tabulated,
        Acceptance::Threshold,
    ),
    (
        "polyomino-tabulated-systematic",
        Placement::Tabulated,
        Acceptance::Systematic,
    ),
    (
        "polyomino-tabulated-uniform",
        Placement::TabulatedUniform,
        Acceptance::Threshold,
    ),
    (
        "polyomino-tabulated-uniform-systematic",
        Placement::TabulatedUniform,
        Acceptance::Systematic,
    ),
    ("polyomino-hybrid", Placement::Hybrid, Acceptance::Threshold),
    (
        "polyomino-hybrid-systematic",
        Placement::Hybrid,
        Acceptance::Systematic,
    ),
];

/// Why [`build`] could not make a sampler.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum BuildError {
    /// The name is not one of [`SAMPLER_NAMES`].
    #[error("unknown sampler {name:?}; valid samplers: {valid}")]
    UnknownSampler { name: String, valid: String },
}

/// The importance map's depth for a polyomino sampler: the depth rule's
/// ([`crate::importance::depth_for_resolution`]), but no finer than the
/// sampler's summed-area tables read ([`MAX_TABLE_DEPTH`]), so that a probe
/// of 4096×2048 or more does not build a depth-10 map (12.6 M cells, 100 MB)
/// only to sum it to depth 9. (The alias table keeps depth 10 there.)
pub fn polyomino_map_depth(probe: &Probe) -> u8 {
    crate::importance::depth_for_resolution(probe.width(), probe.height()).min(MAX_TABLE_DEPTH)
}

/// A sampler by name, for `probe`.
pub fn build(name: &str, probe: Arc<Probe>) -> Result<Box<dyn EnvSampler>, BuildError> {
    match name {
        "independent" => {
            let map = Arc::new(ImportanceMap::build(&probe));
            Ok(Box::new(IndependentSampler::new(probe, map)))
        }
        _ if let Some(&(_, placement, acceptance)) =
            POLYOMINO_VARIANTS.iter().find(|v| v.0 == name) =>
        {
            let map = ImportanceMap::build_at_depth(&probe, polyomino_map_depth(&probe));
            Ok(Box::new(PolyominoSampler::new(
                probe,
                &map,
                PolyominoOptions::new()
                    .placement(placement)
                    .acceptance(acceptance),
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

    /// The polyomino samplers' map stops at the depth their tables read:
    /// the depth rule's 8 and 9 below 4096×2048, 9 (not 10) from there.
    #[test]
    fn polyomino_maps_stop_at_the_tables_depth() {
        for ((w, h), want) in [((1024, 512), 8), ((2048, 1024), 9), ((4096, 2048), 9)] {
            let probe = Probe::constant(w, h, Vec3::ONE).unwrap();
            assert_eq!(polyomino_map_depth(&probe), want, "{w}x{h}");
        }
        assert_eq!(crate::importance::depth_for_resolution(4096, 2048), 10);
    }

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
        // Every configuration's own name is one `build` takes back.
        for (_, placement, acceptance) in POLYOMINO_VARIANTS {
            let options = PolyominoOptions::new()
                .placement(placement)
                .acceptance(acceptance);
            let map = ImportanceMap::build_at_depth(&probe, 4);
            let name = PolyominoSampler::new(probe.clone(), &map, options).name();
            assert_eq!(build(name, probe.clone()).unwrap().name(), name);
        }
        let err = build("halton", probe).err().unwrap();
        let msg = err.to_string();
        assert!(
            msg.contains("halton")
                && msg.contains("polyomino, independent, jitter, sobol, polyomino-tabulated"),
            "{msg}"
        );
    }
}
