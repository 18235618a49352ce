//! Scene files: the TOML schema (camera, film, environment, meshes, spheres,
//! planes, render settings), its validation with errors that name the key or
//! the file, and loading a scene into camera + geometry + BVH. Paths in a
//! scene file are relative to the file's directory.

use crate::render::accel::Accel;
use crate::render::camera::{Camera, CameraError};
use crate::render::geometry::{Geometry, MeshError, Transform};
use crate::render::integrator::MAX_ENV_SAMPLES;
use crate::render::material::Material;
use crate::render::meshgen::{ground_plane, uv_sphere};
use glam::Vec3;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// Why a scene could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error("cannot read scene file {path}")]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// TOML syntax, a wrong type or an unknown key (the message names it).
    #[error("invalid scene file {path}: {message}")]
    Parse { path: PathBuf, message: String },
    #[error("scene {scene}: `{key}` = {value}: {reason}")]
    BadValue {
        scene: PathBuf,
        key: String,
        value: String,
        reason: String,
    },
    #[error("scene {scene}: `{key}` names {file}, which does not exist")]
    MissingFile {
        scene: PathBuf,
        key: String,
        file: PathBuf,
    },
    /// The path exists but is a directory or another non-file.
    #[error("scene {scene}: `{key}` names {file}, which is {kind}, not a file")]
    NotAFile {
        scene: PathBuf,
        key: String,
        file: PathBuf,
        /// "a directory", or "not a regular file" (a socket, a device...).
        kind: &'static str,
    },
    #[error("scene {scene}: `{key}` names {file}, which cannot be read")]
    Unreadable {
        scene: PathBuf,
        key: String,
        file: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("scene {scene}: camera: {source}")]
    Camera {
        scene: PathBuf,
        #[source]
        source: CameraError,
    },
    #[error("scene {scene}: `{key}`: {source}")]
    Mesh {
        scene: PathBuf,
        key: String,
        #[source]
        source: MeshError,
    },
}

/// `[camera]`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CameraDesc {
    pub eye: [f32; 3],
    pub target: [f32; 3],
    #[serde(default = "default_up")]
    pub up: [f32; 3],
    /// Vertical field of view, degrees.
    #[serde(default = "default_fov")]
    pub fov: f32,
}

fn default_up() -> [f32; 3] {
    [0.0, 1.0, 0.0]
}
fn default_fov() -> f32 {
    40.0
}

/// `[film]`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FilmDesc {
    pub width: u32,
    pub height: u32,
    /// Exposure of the PNG in stops.
    #[serde(default)]
    pub exposure: f32,
}

/// `[environment]`: exactly one of `probe` or `constant`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct EnvironmentDesc {
    /// A lat-long HDR probe, relative to the scene file.
    pub probe: Option<String>,
    /// A constant radiance instead of a probe.
    pub constant: Option<[f32; 3]>,
    /// Rotation about +Y, degrees.
    #[serde(default)]
    pub rotation: f32,
    /// Radiance multiplier.
    #[serde(default = "one")]
    pub scale: f32,
}

fn one() -> f32 {
    1.0
}

/// `transform = { scale, rotate_y, translate }`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TransformDesc {
    #[serde(default = "one")]
    pub scale: f32,
    #[serde(default)]
    pub rotate_y: f32,
    #[serde(default)]
    pub translate: [f32; 3],
}

/// The material keys shared by meshes, spheres and planes (kept as plain
/// fields in each table because serde's `flatten` defeats `deny_unknown_fields`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct MaterialKeys {
    albedo: Option<[f32; 3]>,
    specular: Option<[f32; 3]>,
    exponent: Option<f32>,
    emission: Option<[f32; 3]>,
}

impl MaterialKeys {
    fn is_set(&self) -> bool {
        self.albedo.is_some()
            || self.specular.is_some()
            || self.exponent.is_some()
            || self.emission.is_some()
    }

    fn material(&self) -> Material {
        Material::new(
            self.albedo.map(Vec3::from).unwrap_or(Vec3::splat(0.5)),
            self.specular.map(Vec3::from).unwrap_or(Vec3::ZERO),
            self.exponent.unwrap_or(0.0),
            self.emission.map(Vec3::from).unwrap_or(Vec3::ZERO),
        )
    }
}

macro_rules! material_keys {
    ($desc:expr) => {
        MaterialKeys {
            albedo: $desc.albedo,
            specular: $desc.specular,
            exponent: $desc.exponent,
            emission: $desc.emission,
        }
    };
}

/// `[[mesh]]`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MeshDesc {
    pub obj: String,
    pub transform: Option<TransformDesc>,
    // Any of the material keys replaces the MTL with a single material.
    /// Diffuse albedo (MTL Kd).
    pub albedo: Option<[f32; 3]>,
    /// Glossy albedo (MTL Ks).
    pub specular: Option<[f32; 3]>,
    /// Phong exponent (MTL Ns).
    pub exponent: Option<f32>,
    /// Emitted radiance (MTL Ke).
    pub emission: Option<[f32; 3]>,
}

/// `[[sphere]]`: a finely tessellated UV sphere.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SphereDesc {
    pub center: [f32; 3],
    pub radius: f32,
    /// Diffuse albedo (MTL Kd).
    pub albedo: Option<[f32; 3]>,
    /// Glossy albedo (MTL Ks).
    pub specular: Option<[f32; 3]>,
    /// Phong exponent (MTL Ns).
    pub exponent: Option<f32>,
    /// Emitted radiance (MTL Ke).
    pub emission: Option<[f32; 3]>,
}

/// `[[plane]]`: a horizontal square facing +Y.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PlaneDesc {
    #[serde(default)]
    pub center: [f32; 3],
    pub size: f32,
    /// Diffuse albedo (MTL Kd).
    pub albedo: Option<[f32; 3]>,
    /// Glossy albedo (MTL Ks).
    pub specular: Option<[f32; 3]>,
    /// Phong exponent (MTL Ns).
    pub exponent: Option<f32>,
    /// Emitted radiance (MTL Ke).
    pub emission: Option<[f32; 3]>,
}

/// `[render]`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RenderDesc {
    #[serde(default = "default_spp")]
    pub spp: u32,
    #[serde(default = "default_depth")]
    pub max_depth: u32,
    #[serde(default = "default_sampler")]
    pub sampler: String,
    #[serde(default)]
    pub seed: u64,
    #[serde(default = "default_env_samples")]
    pub env_samples: u32,
}

fn default_spp() -> u32 {
    16
}
fn default_depth() -> u32 {
    4
}
fn default_sampler() -> String {
    "polyomino".to_owned()
}
fn default_env_samples() -> u32 {
    4
}

impl Default for RenderDesc {
    fn default() -> Self {
        Self {
            spp: default_spp(),
            max_depth: default_depth(),
            sampler: default_sampler(),
            seed: 0,
            env_samples: default_env_samples(),
        }
    }
}

/// The whole scene file.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SceneDesc {
    pub camera: CameraDesc,
    pub film: FilmDesc,
    pub environment: EnvironmentDesc,
    #[serde(default)]
    pub mesh: Vec<MeshDesc>,
    #[serde(default)]
    pub sphere: Vec<SphereDesc>,
    #[serde(default)]
    pub plane: Vec<PlaneDesc>,
    #[serde(default)]
    pub render: RenderDesc,
}

/// The environment a scene asks for, resolved.
#[derive(Clone, Debug, PartialEq)]
pub enum Environment {
    Constant(Vec3),
    Probe {
        /// Absolute or scene-relative-resolved path.
        path: PathBuf,
        rotation_degrees: f32,
        scale: f32,
    },
}

/// A loaded scene, ready to render.
pub struct Scene {
    pub path: PathBuf,
    pub camera: Camera,
    pub width: u32,
    pub height: u32,
    pub exposure: f32,
    pub environment: Environment,
    pub geometry: Geometry,
    pub accel: Accel,
    pub render: RenderDesc,
    /// Non-fatal problems found while loading (missing MTL...).
    pub warnings: Vec<String>,
}

/// Sphere tessellation: fine enough that shading and geometric normals differ
/// by under a degree (furnace tests rely on that).
const SPHERE_SEGMENTS: u32 = 256;
const SPHERE_RINGS: u32 = 128;
/// Largest film side accepted.
const MAX_FILM_SIDE: u32 = 16_384;

impl SceneDesc {
    /// Parses scene TOML; `path` is only used in messages.
    pub fn parse(text: &str, path: &Path) -> Result<Self, SceneError> {
        toml::from_str(text).map_err(|e: toml::de::Error| {
            // One line: where, then toml's own message (which names an
            // unknown key), without the multi-line source snippet.
            let line = e
                .span()
                .map(|s| text[..s.start.min(text.len())].matches('\n').count() + 1);
            let message = e.message().split_whitespace().collect::<Vec<_>>().join(" ");
            SceneError::Parse {
                path: path.to_path_buf(),
                message: match line {
                    Some(line) => format!("line {line}: {message}"),
                    None => message,
                },
            }
        })
    }
}

impl Scene {
    /// Reads, validates and loads the scene file at `path` (meshes loaded,
    /// BVH built; the environment is only resolved, not loaded).
    pub fn load(path: &Path) -> Result<Self, SceneError> {
        let text = std::fs::read_to_string(path).map_err(|source| SceneError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        let desc = SceneDesc::parse(&text, path)?;
        let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Self::from_desc(desc, path, &base)
    }

    /// Loads a parsed scene; relative paths are resolved against `base`.
    pub fn from_desc(desc: SceneDesc, scene_path: &Path, base: &Path) -> Result<Self, SceneError> {
        let bad = |key: &str, value: String, reason: &str| SceneError::BadValue {
            scene: scene_path.to_path_buf(),
            key: key.to_owned(),
            value,
            reason: reason.to_owned(),
        };
        let camera = Camera::look_at(
            desc.camera.eye.into(),
            desc.camera.target.into(),
            desc.camera.up.into(),
            desc.camera.fov,
        )
        .map_err(|source| SceneError::Camera {
            scene: scene_path.to_path_buf(),
            source,
        })?;
        for (key, side) in [
            ("film.width", desc.film.width),
            ("film.height", desc.film.height),
        ] {
            if side == 0 || side > MAX_FILM_SIDE {
                return Err(bad(key, side.to_string(), "must lie in 1..=16384"));
            }
        }
        if !desc.film.exposure.is_finite() {
            return Err(bad(
                "film.exposure",
                desc.film.exposure.to_string(),
                "must be finite",
            ));
        }
        let env = &desc.environment;
        if !(env.scale.is_finite() && env.scale >= 0.0) {
            return Err(bad(
                "environment.scale",
                env.scale.to_string(),
                "must be finite and non-negative",
            ));
        }
        let environment = match (&env.probe, env.constant) {
            (Some(_), Some(_)) | (None, None) => {
                return Err(bad(
                    "environment",
                    "{…}".into(),
                    "give exactly one of `probe` or `constant`",
                ));
            }
            (None, Some(c)) => {
                let c = Vec3::from(c) * env.scale;
                if !c.is_finite() || c.min_element() < 0.0 {
                    return Err(bad(
                        "environment.constant",
                        format!("{c}"),
                        "must be finite and non-negative",
                    ));
                }
                Environment::Constant(c)
            }
            (Some(probe), None) => {
                let file = base.join(probe);
                input_file(scene_path, "environment.probe", &file)?;
                if !env.rotation.is_finite() {
                    return Err(bad(
                        "environment.rotation",
                        env.rotation.to_string(),
                        "must be finite",
                    ));
                }
                Environment::Probe {
                    path: file,
                    rotation_degrees: env.rotation,
                    scale: env.scale,
                }
            }
        };
        let r = &desc.render;
        if r.spp == 0 {
            return Err(bad("render.spp", "0".into(), "must be at least 1"));
        }
        if r.max_depth == 0 {
            return Err(bad("render.max_depth", "0".into(), "must be at least 1"));
        }
        if !(1..=MAX_ENV_SAMPLES).contains(&r.env_samples) {
            return Err(bad(
                "render.env_samples",
                r.env_samples.to_string(),
                &format!("must be 1 to {MAX_ENV_SAMPLES}"),
            ));
        }

        let mut geometry = Geometry::default();
        let mut warnings = Vec::new();
        for (i, mesh) in desc.mesh.iter().enumerate() {
            let key = format!("mesh[{i}].obj");
            let file = base.join(&mesh.obj);
            input_file(scene_path, &key, &file)?;
            let xf = match &mesh.transform {
                None => Transform::IDENTITY,
                Some(t) => {
                    if !(t.scale.is_finite()
                        && t.scale != 0.0
                        && t.rotate_y.is_finite()
                        && Vec3::from(t.translate).is_finite())
                    {
                        return Err(bad(
                            &format!("mesh[{i}].transform"),
                            format!("{t:?}"),
                            "must be finite with non-zero scale",
                        ));
                    }
                    Transform::scale_rotate_translate(t.scale, t.rotate_y, t.translate.into())
                }
            };
            let keys = material_keys!(mesh);
            let over = keys.is_set().then(|| keys.material());
            let report = geometry
                .add_obj(&file, &xf, over)
                .map_err(|source| SceneError::Mesh {
                    scene: scene_path.to_path_buf(),
                    key: key.clone(),
                    source,
                })?;
            if report.dropped > 0 {
                warnings.push(format!(
                    "{}: dropped {} degenerate or non-finite triangles",
                    file.display(),
                    report.dropped
                ));
            }
            warnings.extend(report.warnings);
        }
        for (i, s) in desc.sphere.iter().enumerate() {
            if !(s.radius.is_finite() && s.radius > 0.0 && Vec3::from(s.center).is_finite()) {
                return Err(bad(
                    &format!("sphere[{i}]"),
                    format!("center {:?} radius {}", s.center, s.radius),
                    "needs a finite centre and a positive radius",
                ));
            }
            let mesh = uv_sphere(s.center.into(), s.radius, SPHERE_SEGMENTS, SPHERE_RINGS);
            geometry.add_mesh_data(&mesh, &Transform::IDENTITY, material_keys!(s).material());
        }
        for (i, p) in desc.plane.iter().enumerate() {
            if !(p.size.is_finite() && p.size > 0.0 && Vec3::from(p.center).is_finite()) {
                return Err(bad(
                    &format!("plane[{i}]"),
                    format!("center {:?} size {}", p.center, p.size),
                    "needs a finite centre and a positive size",
                ));
            }
            geometry.add_mesh_data(
                &ground_plane(p.center.into(), p.size),
                &Transform::IDENTITY,
                material_keys!(p).material(),
            );
        }
        let accel = Accel::build(&geometry.triangles);
        Ok(Scene {
            path: scene_path.to_path_buf(),
            camera,
            width: desc.film.width,
            height: desc.film.height,
            exposure: desc.film.exposure,
            environment,
            geometry,
            accel,
            render: desc.render,
            warnings,
        })
    }
}

/// Checks that `file`, which the scene's `key` names, is a file to read.
fn input_file(scene: &Path, key: &str, file: &Path) -> Result<(), SceneError> {
    let kind = match std::fs::metadata(file) {
        Ok(m) if m.is_file() => return Ok(()),
        Ok(m) if m.is_dir() => "a directory",
        Ok(_) => "not a regular file",
        // Missing, or a dangling link.
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(SceneError::MissingFile {
                scene: scene.to_path_buf(),
                key: key.into(),
                file: file.to_path_buf(),
            });
        }
        // A directory on the way that we may not search, say: tobj would
        // report only "open file failed".
        Err(source) => {
            return Err(SceneError::Unreadable {
                scene: scene.to_path_buf(),
                key: key.into(),
                file: file.to_path_buf(),
                source,
            });
        }
    };
    Err(SceneError::NotAFile {
        scene: scene.to_path_buf(),
        key: key.into(),
        file: file.to_path_buf(),
        kind,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const MINIMAL: &str = "[camera]\neye = [0, 1, 4]\ntarget = [0, 0, 0]\n[film]\nwidth = 8\nheight = 6\n[environment]\nconstant = [1, 1, 1]\n[[sphere]]\ncenter = [0, 0, 0]\nradius = 1\nalbedo = [0.5, 0.5, 0.5]\n";

    #[test]
    fn minimal_scene_loads_with_defaults() {
        let desc = SceneDesc::parse(MINIMAL, Path::new("x.toml")).unwrap();
        assert_eq!(desc.render, RenderDesc::default());
        let scene = Scene::from_desc(desc, Path::new("x.toml"), Path::new(".")).unwrap();
        assert_eq!((scene.width, scene.height), (8, 6));
        assert_eq!(scene.environment, Environment::Constant(Vec3::ONE));
        assert!(scene.geometry.triangles.len() > 1000);
    }

    #[test]
    fn unknown_keys_are_named() {
        let text = MINIMAL.replace("radius = 1", "radius = 1\nradiuss = 2");
        let err = SceneDesc::parse(&text, Path::new("x.toml"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("radiuss"), "{err}");
        let text = MINIMAL.replace("[film]", "[film]\nfps = 3");
        let err = SceneDesc::parse(&text, Path::new("x.toml"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("fps"), "{err}");
    }

    #[test]
    fn environment_needs_exactly_one_source() {
        let text = MINIMAL.replace(
            "constant = [1, 1, 1]",
            "constant = [1, 1, 1]\nprobe = \"a.exr\"",
        );
        let desc = SceneDesc::parse(&text, Path::new("x.toml")).unwrap();
        let err = Scene::from_desc(desc, Path::new("x.toml"), Path::new("."))
            .err()
            .unwrap()
            .to_string();
        assert!(err.contains("exactly one"), "{err}");
    }

    /// A bad environment scale is named as such, with the value given,
    /// for a constant environment as for a probe (it was reported as a bad
    /// `environment.constant`, showing the scaled value).
    #[test]
    fn a_bad_scale_is_named_for_a_constant_environment() {
        for scale in ["-2", "nan", "inf"] {
            let text = MINIMAL.replace(
                "constant = [1, 1, 1]",
                &format!("constant = [1, 1, 1]\nscale = {scale}"),
            );
            let desc = SceneDesc::parse(&text, Path::new("x.toml")).unwrap();
            let err = Scene::from_desc(desc, Path::new("x.toml"), Path::new("."))
                .err()
                .unwrap()
                .to_string();
            assert!(err.contains("`environment.scale`"), "{err}");
            assert!(!err.contains("environment.constant"), "{err}");
        }
    }
}
