//! The reference image of a comparison and its cache. It is rendered as
//! two independent halves (seeds [`REFERENCE_SEED`] and the one after it),
//! kept as `DIR/reference-a.exr` and `DIR/reference-b.exr`, whose
//! difference estimates the reference's own noise ([`ReferenceNoise`]),
//! which every error then leaves out; their mean is `DIR/reference.exr`.
//! Beside them, `DIR/reference.toml` records every parameter that made them
//! (content hashes of the scene file, of the loaded geometry and materials
//! (so an edited OBJ or MTL counts) and of the probe, the probe path,
//! resolution, spp, seed, direct-only, max depth, env samples, sampler,
//! strategy, sampling domain, crate version and [`RENDERER_REVISION`]). A
//! cached reference is used only when all of them match the run's;
//! otherwise it is re-rendered and the reason names the parameters that
//! changed. The TOML is removed before new EXRs are written and written
//! after them, so an interrupted run can never pair images with parameters
//! they were not made with.
//!
//! The reference is the independent sampler with MIS, its directions drawn
//! over the whole sphere (those below the horizon culled): the simplest
//! unbiased estimator the renderer has, independent of the hemisphere logic
//! the compared samplers may use, and far cheaper per sample than the
//! independent sampler's hemisphere restriction.

use super::{CompareError, ReferenceNoise};
use crate::render::environment::build_sampler;
use crate::render::{Environment, Image, RenderSettings, Scene, Strategy, film, render};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The seed of every reference render; sweeps use seeds `0..n`, far below it.
pub const REFERENCE_SEED: u64 = 1 << 40;
/// The sampler of every reference render.
pub const REFERENCE_SAMPLER: &str = "independent";
/// The revision of the renderer's output: raised by a change that alters
/// rendered images (the integrator, materials, the loaders), so that
/// references cached before it are rendered again. 2: session 34 (MTL
/// colours and `illum` read differently; references in two halves).
pub const RENDERER_REVISION: u32 = 2;
/// File names inside the comparison directory: the mean and the halves.
pub const REFERENCE_EXR: &str = "reference.exr";
pub const REFERENCE_HALVES: [&str; 2] = ["reference-a.exr", "reference-b.exr"];
pub const REFERENCE_TOML: &str = "reference.toml";

/// Everything a reference image depends on.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ReferenceParams {
    pub crate_version: String,
    /// [`RENDERER_REVISION`] when it was made.
    pub renderer_revision: u32,
    /// FNV-1a 64 of the scene file's bytes, hex.
    pub scene_hash: String,
    /// FNV-1a 64 of the loaded triangles, shading normals and materials,
    /// hex: what the scene's OBJ and MTL files (and spheres and planes)
    /// gave, which the scene file's hash does not see.
    pub geometry_hash: String,
    /// The probe file as resolved from the scene, or `constant r g b`.
    pub probe: String,
    /// FNV-1a 64 of the probe file's bytes, hex (empty for a constant).
    pub probe_hash: String,
    pub width: u32,
    pub height: u32,
    /// The whole reference's: the halves have ⌈spp/2⌉ and ⌊spp/2⌋.
    pub spp: u32,
    /// Half a's seed; half b's is the next.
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

/// FNV-1a 64 of what the renderer loaded: every triangle's corners, its
/// shading normals and material index, and every material's parameters,
/// as f32 bits in order.
pub fn geometry_hash(geometry: &crate::render::geometry::Geometry) -> String {
    let mut bytes = Vec::with_capacity(geometry.triangles.len() * 76 + 64);
    fn put(bytes: &mut Vec<u8>, values: &[f32]) {
        for c in values {
            bytes.extend_from_slice(&c.to_bits().to_le_bytes());
        }
    }
    for (t, s) in geometry.triangles.iter().zip(&geometry.shading) {
        for v in [t.v0, t.v1, t.v2] {
            put(&mut bytes, &v.to_array());
        }
        for n in s.normals {
            put(&mut bytes, &n.to_array());
        }
        bytes.extend_from_slice(&s.material.to_le_bytes());
    }
    for m in &geometry.materials {
        put(&mut bytes, &m.diffuse.to_array());
        put(&mut bytes, &m.specular.to_array());
        put(&mut bytes, &m.emission.to_array());
        put(&mut bytes, &[m.exponent]);
    }
    format!("{:016x}", fnv1a64(&bytes))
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
            renderer_revision: RENDERER_REVISION,
            scene_hash: hash_file(scene_path)?,
            geometry_hash: geometry_hash(&scene.geometry),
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

    /// The samples per pixel of each half: ⌈spp/2⌉ and ⌊spp/2⌋.
    pub fn half_spp(&self) -> [u32; 2] {
        [self.spp.div_ceil(2), self.spp / 2]
    }

    /// The render settings of half `half` (0 or 1).
    pub fn settings(&self, half: usize) -> RenderSettings {
        RenderSettings {
            spp: self.half_spp()[half],
            max_depth: self.max_depth,
            env_samples: self.env_samples,
            direct_only: self.direct_only,
            seed: self.seed + half as u64,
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

/// A comparison's reference: the mean of its two halves, and its own noise
/// estimated from their difference.
#[derive(Clone, Debug, PartialEq)]
pub struct Reference {
    pub image: Image,
    pub noise: ReferenceNoise,
}

impl Reference {
    /// The reference of halves `a` and `b`, of `spp` samples per pixel each.
    pub fn from_halves(a: &Image, b: &Image, spp: [u32; 2]) -> Self {
        // In f64: the f32 sum passes f32's range for halves near its
        // largest value, whose mean does not.
        let (ca, cb) = (f64::from(spp[0]), f64::from(spp[1]));
        let mut image = a.clone();
        for (m, q) in image.pixels.iter_mut().zip(&b.pixels) {
            *m = ((m.as_dvec3() * ca + q.as_dvec3() * cb) / (ca + cb)).as_vec3();
        }
        Self {
            noise: ReferenceNoise::from_halves(a, spp[0], b, spp[1]),
            image,
        }
    }
}

/// The cached reference in `dir` if its recorded parameters are `params`;
/// otherwise why it must be rendered.
pub fn load_cached(dir: &Path, params: &ReferenceParams) -> Result<Reference, String> {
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
    let mut halves = Vec::with_capacity(2);
    for name in REFERENCE_HALVES {
        let path = dir.join(name);
        let image = read_exr(&path).map_err(|e| e.to_string())?;
        if (image.width, image.height) != (params.width, params.height) {
            return Err(format!(
                "{} is {}x{}, expected {}x{}",
                path.display(),
                image.width,
                image.height,
                params.width,
                params.height
            ));
        }
        halves.push(image);
    }
    Ok(Reference::from_halves(
        &halves[0],
        &halves[1],
        params.half_spp(),
    ))
}

/// Renders the two halves of the reference of `params` for `scene` (on the
/// current rayon pool).
pub fn render_reference(
    scene: &Scene,
    params: &ReferenceParams,
    progress: &indicatif::ProgressBar,
) -> Result<[Image; 2], CompareError> {
    let env = build_sampler(&scene.environment, &params.sampler)?;
    let half = |k: usize| -> Result<Image, CompareError> {
        Ok(render(scene, env.as_ref(), &params.settings(k), progress)?.0)
    };
    Ok([half(0)?, half(1)?])
}

/// Stores the halves (and their mean, for the user) as the reference of
/// `params` in `dir`: the old record is removed first and the new one
/// written last.
pub fn store(
    dir: &Path,
    params: &ReferenceParams,
    halves: &[Image; 2],
    reference: &Reference,
) -> Result<(), CompareError> {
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
    for (name, image) in REFERENCE_HALVES.iter().zip(halves) {
        image.write_exr(&dir.join(name))?;
    }
    reference.image.write_exr(&exr_path(dir))?;
    let text = format!(
        "# The parameters of reference-a.exr and reference-b.exr (the reference's two halves,\n\
         # seeds `seed` and `seed + 1`; reference.exr is their mean); `polyomino compare`\n\
         # re-renders them when any differ.\n{}",
        toml::to_string(params).expect("plain fields serialise")
    );
    Ok(film::write_bytes_atomically(&toml_file, text.as_bytes())?)
}

/// The reference of `params`: from the cache in `dir` when valid, otherwise
/// rendered and stored. `before_render` is told the reason before a render starts.
pub fn obtain(
    dir: &Path,
    scene: &Scene,
    params: &ReferenceParams,
    progress: &indicatif::ProgressBar,
    before_render: impl FnOnce(&str),
) -> Result<(Reference, ReferenceStatus), CompareError> {
    match load_cached(dir, params) {
        Ok(reference) => Ok((reference, ReferenceStatus::Cached)),
        Err(reason) => {
            before_render(&reason);
            let halves = render_reference(scene, params, progress)?;
            let reference = Reference::from_halves(&halves[0], &halves[1], params.half_spp());
            store(dir, params, &halves, &reference)?;
            Ok((reference, ReferenceStatus::Rendered { reason }))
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
            renderer_revision: RENDERER_REVISION,
            scene_hash: "00ff".into(),
            geometry_hash: "abcd".into(),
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

    /// Two halves of 3×2 with one pixel apart, as a store would keep them.
    fn halves() -> [Image; 2] {
        let mut a = Image::new(3, 2);
        a.pixels[5] = Vec3::new(0.5, 2.0, 7.0);
        let mut b = a.clone();
        b.pixels[5] = Vec3::new(0.7, 2.0, 6.0);
        [a, b]
    }

    #[test]
    fn cache_hits_only_with_identical_parameters() {
        let dir = tempfile::tempdir().unwrap();
        let p = params();
        assert_eq!(
            load_cached(dir.path(), &p).unwrap_err(),
            "no cached reference"
        );
        let halves = halves();
        let reference = Reference::from_halves(&halves[0], &halves[1], p.half_spp());
        store(dir.path(), &p, &halves, &reference).unwrap();
        let loaded = load_cached(dir.path(), &p).unwrap();
        assert_eq!(loaded, reference);
        // The mean of equal halves, and a quarter of their squared
        // difference over the 18 values.
        assert_eq!(loaded.image.pixels[5], Vec3::new(0.6, 2.0, 6.5));
        let want = (0.2f64.powi(2) + 1.0) / 4.0 / 18.0;
        assert!((loaded.noise.mse - want).abs() < 1e-7, "{:?}", loaded.noise);
        assert_eq!(
            read_exr(&dir.path().join(REFERENCE_EXR)).unwrap(),
            reference.image
        );

        let mut q = p.clone();
        q.spp = 128;
        q.direct_only = false;
        let reason = load_cached(dir.path(), &q).unwrap_err();
        assert!(reason.contains("spp 64 → 128"), "{reason}");
        assert!(reason.contains("direct_only"), "{reason}");
        assert!(!reason.contains("width"), "{reason}");
        let mut q = p.clone();
        q.geometry_hash = "ef01".into();
        q.renderer_revision += 1;
        let reason = load_cached(dir.path(), &q).unwrap_err();
        assert!(reason.contains("geometry_hash"), "{reason}");
        assert!(reason.contains("renderer_revision"), "{reason}");
    }

    /// Halves of ⌈spp/2⌉ and ⌊spp/2⌋ samples, with consecutive seeds.
    #[test]
    fn the_halves_split_the_samples_and_the_seeds() {
        let mut p = params();
        p.spp = 9;
        assert_eq!(p.half_spp(), [5, 4]);
        assert_eq!((p.settings(0).spp, p.settings(1).spp), (5, 4));
        assert_eq!(p.settings(1).seed, p.settings(0).seed + 1);
    }

    /// The geometry hash sees a material's colour and a vertex's position.
    #[test]
    fn the_geometry_hash_sees_materials_and_vertices() {
        use crate::render::geometry::{Geometry, Transform};
        use crate::render::material::Material;
        let quad = |kd: f32, y: f32| {
            let mesh = crate::render::meshgen::MeshData {
                positions: vec![Vec3::ZERO, Vec3::X, Vec3::new(0.0, y, 1.0)],
                normals: Vec::new(),
                triangles: vec![[0, 1, 2]],
                quads: Vec::new(),
            };
            let mut g = Geometry::default();
            g.add_mesh_data(
                &mesh,
                &Transform::IDENTITY,
                Material::diffuse(Vec3::splat(kd)),
            );
            geometry_hash(&g)
        };
        assert_eq!(quad(0.5, 0.0), quad(0.5, 0.0));
        assert_ne!(quad(0.5, 0.0), quad(0.6, 0.0));
        assert_ne!(quad(0.5, 0.0), quad(0.5, 1e-3));
    }

    #[test]
    fn a_reference_of_the_wrong_size_or_a_corrupt_record_is_not_used() {
        let dir = tempfile::tempdir().unwrap();
        let p = params();
        let halves = [Image::new(4, 2), Image::new(4, 2)];
        let reference = Reference::from_halves(&halves[0], &halves[1], p.half_spp());
        store(dir.path(), &p, &halves, &reference).unwrap();
        let reason = load_cached(dir.path(), &p).unwrap_err();
        assert!(reason.contains("4x2"), "{reason}");
        std::fs::write(dir.path().join(REFERENCE_TOML), "spp = \"x\"").unwrap();
        let reason = load_cached(dir.path(), &p).unwrap_err();
        assert!(reason.contains("reference.toml"), "{reason}");
    }
}
