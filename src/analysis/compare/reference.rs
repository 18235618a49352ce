//! The reference image of a comparison and its cache: `DIR/reference.exr`
//! beside `DIR/reference.toml`, which records every parameter that made it
//! (content hashes of the scene file and the probe, the probe path,
//! resolution, spp, seed, direct-only, max depth, env samples, sampler,
//! strategy, sampling domain, crate version). A cached reference is used only
//! when all of them match the run's; otherwise it is re-rendered and the
//! reason names the parameters that changed. The TOML is removed before a
//! new EXR is written and written after it, so an interrupted run can never
//! pair an image with parameters it was not made with.
//!
//! The reference is the independent sampler with MIS, its directions drawn
//! over the whole sphere (those below the horizon culled): the simplest
//! unbiased estimator the renderer has, independent of the hemisphere logic
//! the compared samplers may use, and far cheaper per sample than the
//! independent sampler's hemisphere restriction.

use super::CompareError;
use crate::render::environment::build_sampler;
use crate::render::{Environment, Image, RenderSettings, Scene, Strategy, film, render};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The seed of every reference render; sweeps use seeds `0..n`, far below it.
pub const REFERENCE_SEED: u64 = 1 << 40;
/// The sampler of every reference render.
pub const REFERENCE_SAMPLER: &str = "independent";
/// File names inside the comparison directory.
pub const REFERENCE_EXR: &str = "reference.exr";
pub const REFERENCE_TOML: &str = "reference.toml";

/// Everything a reference image depends on.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ReferenceParams {
    pub crate_version: String,
    /// FNV-1a 64 of the scene file's bytes, hex.
    pub scene_hash: String,
    /// The probe file as resolved from the scene, or `constant r g b`.
    pub probe: String,
    /// FNV-1a 64 of the probe file's bytes, hex (empty for a constant).
    pub probe_hash: String,
    pub width: u32,
    pub height: u32,
    pub spp: u32,
    pub seed: u64,
    pub direct_only: bool,
    pub max_depth: u32,
    pub env_samples: u32,
    pub sampler: String,
    pub strategy: String,
    /// `sphere`: env samples drawn over the sphere, below-horizon ones culled.
    pub env_domain: String,
}

/// Whether the reference came from the cache.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ReferenceStatus {
    Cached,
    /// Rendered, and why.
    Rendered {
        reason: String,
    },
}

/// FNV-1a, 64 bit: a stable content hash (std's hashers may change between
/// Rust releases, which would invalidate every cache).
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

fn hash_file(path: &Path) -> Result<String, CompareError> {
    let bytes = std::fs::read(path).map_err(|e| CompareError::Read {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })?;
    Ok(format!("{:016x}", fnv1a64(&bytes)))
}

impl ReferenceParams {
    /// The parameters of the reference for `scene` (loaded from `scene_path`,
    /// its film possibly resized) with the sweep's `settings` and `spp`.
    pub fn new(
        scene: &Scene,
        scene_path: &Path,
        settings: &RenderSettings,
        spp: u32,
    ) -> Result<Self, CompareError> {
        let (probe, probe_hash) = match &scene.environment {
            Environment::Constant(c) => {
                (format!("constant {} {} {}", c.x, c.y, c.z), String::new())
            }
            Environment::Probe { path, .. } => (path.display().to_string(), hash_file(path)?),
        };
        Ok(Self {
            crate_version: env!("CARGO_PKG_VERSION").to_owned(),
            scene_hash: hash_file(scene_path)?,
            probe,
            probe_hash,
            width: scene.width,
            height: scene.height,
            spp,
            seed: REFERENCE_SEED,
            direct_only: settings.direct_only,
            max_depth: settings.max_depth,
            env_samples: settings.env_samples,
            sampler: REFERENCE_SAMPLER.to_owned(),
            strategy: "mis".to_owned(),
            env_domain: "sphere".to_owned(),
        })
    }

    /// The render settings of the reference.
    pub fn settings(&self) -> RenderSettings {
        RenderSettings {
            spp: self.spp,
            max_depth: self.max_depth,
            env_samples: self.env_samples,
            direct_only: self.direct_only,
            seed: self.seed,
            strategy: Strategy::Mis,
            env_hemisphere: false,
        }
    }

    fn to_table(&self) -> toml::Table {
        toml::Table::try_from(self).expect("plain fields serialise")
    }

    /// The fields that differ from `other`, as `key old → new`.
    pub fn differences(&self, other: &ReferenceParams) -> Vec<String> {
        let (a, b) = (self.to_table(), other.to_table());
        a.iter()
            .filter(|(k, v)| b.get(*k) != Some(*v))
            .map(|(k, v)| match b.get(k) {
                Some(w) => format!("{k} {w} → {v}"),
                None => format!("{k} new"),
            })
            .collect()
    }
}

fn exr_path(dir: &Path) -> PathBuf {
    dir.join(REFERENCE_EXR)
}

fn toml_path(dir: &Path) -> PathBuf {
    dir.join(REFERENCE_TOML)
}

/// Reads a linear RGB EXR written by [`Image::write_exr`].
pub fn read_exr(path: &Path) -> Result<Image, CompareError> {
    let read = exr::prelude::read_first_rgba_layer_from_file(
        path,
        |res, _| Image::new(res.width() as u32, res.height() as u32),
        |image: &mut Image, pos, (r, g, b, _a): (f32, f32, f32, f32)| {
            let w = image.width as usize;
            image.pixels[pos.y() * w + pos.x()] = glam::Vec3::new(r, g, b);
        },
    )
    .map_err(|e| CompareError::Read {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })?;
    Ok(read.layer_data.channel_data.pixels)
}

/// The cached reference in `dir` if its recorded parameters are `params`;
/// otherwise why it must be rendered.
pub fn load_cached(dir: &Path, params: &ReferenceParams) -> Result<Image, String> {
    let toml_file = toml_path(dir);
    let text = match std::fs::read_to_string(&toml_file) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err("no cached reference".to_owned());
        }
        Err(e) => return Err(format!("cannot read {}: {e}", toml_file.display())),
    };
    let cached: ReferenceParams = toml::from_str(&text).map_err(|e| {
        format!(
            "{} is not a reference record: {}",
            toml_file.display(),
            e.message()
        )
    })?;
    let changed = params.differences(&cached);
    if !changed.is_empty() {
        return Err(format!("parameters changed: {}", changed.join(", ")));
    }
    let image = read_exr(&exr_path(dir)).map_err(|e| e.to_string())?;
    if (image.width, image.height) != (params.width, params.height) {
        return Err(format!(
            "{} is {}x{}, expected {}x{}",
            exr_path(dir).display(),
            image.width,
            image.height,
            params.width,
            params.height
        ));
    }
    Ok(image)
}

/// Renders the reference of `params` for `scene` (on the current rayon pool).
pub fn render_reference(
    scene: &Scene,
    params: &ReferenceParams,
    progress: &indicatif::ProgressBar,
) -> Result<Image, CompareError> {
    let env = build_sampler(&scene.environment, &params.sampler)?;
    let (image, _stats) = render(scene, env.as_ref(), &params.settings(), progress)?;
    Ok(image)
}

/// Stores `image` as the reference of `params` in `dir`: the old record is
/// removed first and the new one written last.
pub fn store(dir: &Path, params: &ReferenceParams, image: &Image) -> Result<(), CompareError> {
    let toml_file = toml_path(dir);
    match std::fs::remove_file(&toml_file) {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
        Err(e) => {
            return Err(CompareError::Write {
                path: toml_file,
                reason: e.to_string(),
            });
        }
    }
    image.write_exr(&exr_path(dir))?;
    let text = format!(
        "# The parameters of reference.exr; `polyomino compare` re-renders it when any differ.\n{}",
        toml::to_string(params).expect("plain fields serialise")
    );
    film::write_atomically(&toml_file, |tmp| {
        std::fs::write(tmp, &text).map_err(|e| CompareError::Write {
            path: tmp.to_path_buf(),
            reason: e.to_string(),
        })
    })
}

/// The reference of `params`: from the cache in `dir` when valid, otherwise
/// rendered and stored. `before_render` is told the reason before a render starts.
pub fn obtain(
    dir: &Path,
    scene: &Scene,
    params: &ReferenceParams,
    progress: &indicatif::ProgressBar,
    before_render: impl FnOnce(&str),
) -> Result<(Image, ReferenceStatus), CompareError> {
    match load_cached(dir, params) {
        Ok(image) => Ok((image, ReferenceStatus::Cached)),
        Err(reason) => {
            before_render(&reason);
            let image = render_reference(scene, params, progress)?;
            store(dir, params, &image)?;
            Ok((image, ReferenceStatus::Rendered { reason }))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    fn params() -> ReferenceParams {
        ReferenceParams {
            crate_version: "0.1.0".into(),
            scene_hash: "00ff".into(),
            probe: "probes/a.exr".into(),
            probe_hash: "1234".into(),
            width: 3,
            height: 2,
            spp: 64,
            seed: REFERENCE_SEED,
            direct_only: true,
            max_depth: 4,
            env_samples: 4,
            sampler: REFERENCE_SAMPLER.into(),
            strategy: "mis".into(),
            env_domain: "sphere".into(),
        }
    }

    #[test]
    fn fnv1a64_matches_the_published_test_vectors() {
        assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a64(b"foobar"), 0x8594_4171_f739_67e8);
    }

    #[test]
    fn cache_hits_only_with_identical_parameters() {
        let dir = tempfile::tempdir().unwrap();
        let p = params();
        assert_eq!(
            load_cached(dir.path(), &p).unwrap_err(),
            "no cached reference"
        );
        let mut image = Image::new(3, 2);
        image.pixels[5] = Vec3::new(0.5, 2.0, 7.0);
        store(dir.path(), &p, &image).unwrap();
        assert_eq!(load_cached(dir.path(), &p).unwrap(), image);

        let mut q = p.clone();
        q.spp = 128;
        q.direct_only = false;
        let reason = load_cached(dir.path(), &q).unwrap_err();
        assert!(reason.contains("spp 64 → 128"), "{reason}");
        assert!(reason.contains("direct_only"), "{reason}");
        assert!(!reason.contains("width"), "{reason}");
    }

    #[test]
    fn a_reference_of_the_wrong_size_or_a_corrupt_record_is_not_used() {
        let dir = tempfile::tempdir().unwrap();
        let p = params();
        store(dir.path(), &p, &Image::new(4, 2)).unwrap();
        let reason = load_cached(dir.path(), &p).unwrap_err();
        assert!(reason.contains("4x2"), "{reason}");
        std::fs::write(dir.path().join(REFERENCE_TOML), "spp = \"x\"").unwrap();
        let reason = load_cached(dir.path(), &p).unwrap_err();
        assert!(reason.contains("reference.toml"), "{reason}");
    }
}
