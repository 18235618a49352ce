//! Scene files: the TOML schema (camera, film, environment, meshes, spheres,
//! planes, render settings), its validation with errors that name the key or
//! the file, and loading a scene into camera + geometry + BVH. Paths in a
//! scene file are relative to the file's directory.

use crate::render::accel::Accel;
use crate::render::camera::{Camera, CameraError};
use crate::render::geometry::{Geometry, MeshError, Transform};
use crate::render::integrator::MAX_ENV_SAMPLES;
use crate::render::meshgen::{ground_plane, uv_sphere};
use glam::Vec3;
use std::path::{Path, PathBuf};

mod schema;

use schema::MaterialKeys;
pub use schema::{
    CameraDesc, EnvironmentDesc, FilmDesc, MeshDesc, PlaneDesc, RenderDesc, SceneDesc, SphereDesc,
    TransformDesc,
};

/// Why a scene could not be loaded.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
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
    /// The meshes' triangles and those the spheres and planes would add
    /// pass [`MAX_SCENE_TRIANGLES`]; refused before the spheres are made.
    #[error(
        "scene {scene}: {triangles} triangles ({spheres} spheres of {SPHERE_TRIANGLES} each, \
         planes and meshes) are more than the renderer's limit of {MAX_SCENE_TRIANGLES}"
    )]
    TooManyTriangles {
        scene: PathBuf,
        triangles: u64,
        spheres: usize,
    },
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
/// The triangles of one `[[sphere]]`: two per segment and ring, but one
/// per segment at each pole.
const SPHERE_TRIANGLES: u64 = 2 * SPHERE_SEGMENTS as u64 * (SPHERE_RINGS as u64 - 1);

/// The most triangles a scene may have (2^25): the geometry and the BVH
/// take about 390 bytes a triangle (25 MB a sphere), so this is about
/// 13 GB. A thousand spheres made the BVH build fail to allocate, a panic
/// in obvhs (session 38's review).
pub const MAX_SCENE_TRIANGLES: u64 = 1 << 25;
/// The largest scene file read.
pub const MAX_SCENE_BYTES: u64 = 16 << 20;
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
        let read = |source| SceneError::Read {
            path: path.to_path_buf(),
            source,
        };
        // A scene file is a few kilobytes; `render /dev/zero` read 16.7 GB
        // before it failed, and a FIFO would wait for a writer.
        let meta = std::fs::metadata(path).map_err(read)?;
        if !meta.is_file() || meta.len() > MAX_SCENE_BYTES {
            return Err(read(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                if meta.is_file() {
                    format!(
                        "{} bytes, more than a scene file's limit of {MAX_SCENE_BYTES}",
                        meta.len()
                    )
                } else if meta.is_dir() {
                    "a directory, not a file".to_string()
                } else {
                    "not a regular file".to_string()
                },
            )));
        }
        let text = std::fs::read_to_string(path).map_err(read)?;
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
        // Before the environment's files are looked at, so that a typo
        // here is named first.
        let sampler = desc.render.sampler.as_str();
        let constant_only = ["uniform", "cosine"].contains(&sampler);
        if !crate::sampler::build::SAMPLER_NAMES.contains(&sampler) && !constant_only {
            return Err(bad(
                "render.sampler",
                format!("{sampler:?}"),
                &format!(
                    "names no sampler; valid: {} (and, for a constant environment, uniform and cosine)",
                    crate::sampler::build::SAMPLER_NAMES.join(", ")
                ),
            ));
        }
        if constant_only && desc.environment.constant.is_none() {
            return Err(bad(
                "render.sampler",
                format!("{sampler:?}"),
                "exists only for a constant environment, not a probe",
            ));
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
        if !env.rotation.is_finite() {
            return Err(bad(
                "environment.rotation",
                env.rotation.to_string(),
                "must be finite",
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
            (None, Some(given)) => {
                let c = Vec3::from(given);
                if !c.is_finite() || c.min_element() < 0.0 {
                    return Err(bad(
                        "environment.constant",
                        format!("{given:?}"),
                        "must be finite and non-negative",
                    ));
                }
                let scaled = c * env.scale;
                if !scaled.is_finite() {
                    return Err(bad(
                        "environment.constant",
                        format!("{given:?}"),
                        &format!("times `scale` = {} overflows f32", env.scale),
                    ));
                }
                Environment::Constant(scaled)
            }
            (Some(probe), None) => {
                let file = base.join(probe);
                input_file(scene_path, "environment.probe", &file)?;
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

        let checked = |keys: &MaterialKeys, table: &str, warnings: &mut Vec<String>| {
            keys.checked_material(table, warnings)
                .map_err(|(key, value, reason)| bad(&key, value, reason))
        };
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
            let keys = mesh.material_keys();
            let over = match keys.is_set() {
                false => None,
                true => Some(checked(&keys, &format!("mesh[{i}]"), &mut warnings)?),
            };
            let report = geometry
                .add_obj(&file, &xf, over)
                .map_err(|source| SceneError::Mesh {
                    scene: scene_path.to_path_buf(),
                    key: key.clone(),
                    source,
                })?;
            if report.dropped > 0 {
                warnings.push(format!(
                    "{}: dropped {} degenerate, non-finite or out-of-range (beyond ±1e12) triangles",
                    file.display(),
                    report.dropped
                ));
            }
            warnings.extend(report.warnings);
        }
        let triangles = geometry.triangles.len() as u64
            + desc.sphere.len() as u64 * SPHERE_TRIANGLES
            + desc.plane.len() as u64 * 2;
        if triangles > MAX_SCENE_TRIANGLES {
            return Err(SceneError::TooManyTriangles {
                scene: scene_path.to_path_buf(),
                triangles,
                spheres: desc.sphere.len(),
            });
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
            let material = checked(&s.material_keys(), &format!("sphere[{i}]"), &mut warnings)?;
            let report = geometry.add_mesh_data(&mesh, &Transform::IDENTITY, material);
            if report.triangles == 0 {
                warnings.push(format!(
                    "sphere[{i}]: radius {} leaves no triangle the renderer can hold (within ±1e12, of an area f32 does not underflow); it is left out",
                    s.radius
                ));
            }
        }
        for (i, p) in desc.plane.iter().enumerate() {
            if !(p.size.is_finite() && p.size > 0.0 && Vec3::from(p.center).is_finite()) {
                return Err(bad(
                    &format!("plane[{i}]"),
                    format!("center {:?} size {}", p.center, p.size),
                    "needs a finite centre and a positive size",
                ));
            }
            let material = checked(&p.material_keys(), &format!("plane[{i}]"), &mut warnings)?;
            let report = geometry.add_mesh_data(
                &ground_plane(p.center.into(), p.size),
                &Transform::IDENTITY,
                material,
            );
            if report.triangles == 0 {
                warnings.push(format!(
                    "plane[{i}]: size {} leaves no triangle the renderer can hold (within ±1e12, of an area f32 does not underflow); it is left out",
                    p.size
                ));
            }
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
        // What the triangle limit counts a sphere as.
        assert_eq!(scene.geometry.triangles.len() as u64, SPHERE_TRIANGLES);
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

    fn load_err(text: &str) -> String {
        let desc = SceneDesc::parse(text, Path::new("x.toml")).unwrap();
        match Scene::from_desc(desc, Path::new("x.toml"), Path::new(".")) {
            Ok(_) => panic!("loaded a scene it should refuse:\n{text}"),
            Err(e) => e.to_string(),
        }
    }

    /// A material value that no material can have is an error naming the
    /// key, not a value quietly replaced by 0 (as `Material::new` does for
    /// MTL files, which the user may not control).
    #[test]
    fn impossible_material_values_are_named() {
        for (value, key) in [
            ("albedo = [-0.5, 0.5, 0.5]", "`sphere[0].albedo`"),
            ("albedo = [0.5, nan, 0.5]", "`sphere[0].albedo`"),
            ("specular = [0.2, 0.2, inf]", "`sphere[0].specular`"),
            ("exponent = nan", "`sphere[0].exponent`"),
            ("exponent = -3", "`sphere[0].exponent`"),
            ("emission = [1, -1, 1]", "`sphere[0].emission`"),
        ] {
            let text = MINIMAL.replace("albedo = [0.5, 0.5, 0.5]", value);
            let err = load_err(&text);
            assert!(err.contains(key), "{value}: {err}");
        }
        let text = format!("{MINIMAL}[[plane]]\nsize = 4\nexponent = -1\n");
        let err = load_err(&text);
        assert!(err.contains("`plane[0].exponent`"), "{err}");
    }

    /// Values a material can take only after a change (albedo + specular
    /// above 1, an exponent past the largest) load with a warning that
    /// says what was changed.
    #[test]
    fn material_values_that_are_changed_are_warned_about() {
        let text = MINIMAL.replace(
            "albedo = [0.5, 0.5, 0.5]",
            "albedo = [0.8, 0.5, 0.5]\nspecular = [0.4, 0.4, 0.4]\nexponent = 20000",
        );
        let desc = SceneDesc::parse(&text, Path::new("x.toml")).unwrap();
        let scene = Scene::from_desc(desc, Path::new("x.toml"), Path::new(".")).unwrap();
        let all = scene.warnings.join("\n");
        assert!(
            all.contains("sphere[0]") && all.contains("above 1"),
            "{all}"
        );
        assert!(all.contains("10000"), "{all}");
        assert_eq!(scene.warnings.len(), 2, "{all}");
        // Within bounds: no warning.
        let desc = SceneDesc::parse(MINIMAL, Path::new("x.toml")).unwrap();
        let scene = Scene::from_desc(desc, Path::new("x.toml"), Path::new(".")).unwrap();
        assert!(scene.warnings.is_empty(), "{:?}", scene.warnings);
    }

    /// A sphere or plane whose triangles are all dropped (too large or too
    /// small for f32) is named in a warning, as a mesh is, instead of
    /// vanishing from the render unannounced.
    #[test]
    fn a_sphere_or_plane_with_no_triangles_left_is_warned_about() {
        let text = format!("{MINIMAL}[[plane]]\nsize = 3e12\n")
            .replace("radius = 1\n", "radius = 1e-30\n");
        let desc = SceneDesc::parse(&text, Path::new("x.toml")).unwrap();
        let scene = Scene::from_desc(desc, Path::new("x.toml"), Path::new(".")).unwrap();
        let all = scene.warnings.join("\n");
        assert!(
            all.contains("sphere[0]") && all.contains("plane[0]"),
            "{all}"
        );
        assert_eq!(scene.warnings.len(), 2, "{all}");
    }

    /// A non-finite rotation is refused for a constant environment too (it
    /// was checked only beside a probe), so that a scene that loads today
    /// does not fail when its constant is swapped for a probe.
    #[test]
    fn a_bad_rotation_is_refused_for_a_constant_environment() {
        let text = MINIMAL.replace(
            "constant = [1, 1, 1]",
            "constant = [1, 1, 1]\nrotation = nan",
        );
        let err = load_err(&text);
        assert!(err.contains("`environment.rotation`"), "{err}");
    }

    /// A constant that overflows when scaled is reported with the value the
    /// file gives, not the scaled `[inf, inf, inf]`.
    #[test]
    fn an_overflowing_constant_is_reported_as_given() {
        let text = MINIMAL.replace(
            "constant = [1, 1, 1]",
            "constant = [3e38, 1, 1]\nscale = 10",
        );
        let err = load_err(&text);
        assert!(
            err.contains("`environment.constant`") && err.contains("3e38"),
            "{err}"
        );
        assert!(!err.contains("inf"), "{err}");
    }
}
