//! The scene file's TOML schema: one struct per table, with serde's defaults
//! and `deny_unknown_fields`, so that a misspelt key is an error that names
//! it. What the values must be is checked where the scene is loaded
//! (`super::Scene::from_desc`), not here.

use crate::render::material::{MAX_EXPONENT, Material};
use glam::Vec3;
use serde::Deserialize;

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
pub(super) struct MaterialKeys {
    pub(super) albedo: Option<[f32; 3]>,
    pub(super) specular: Option<[f32; 3]>,
    pub(super) exponent: Option<f32>,
    pub(super) emission: Option<[f32; 3]>,
}

impl MaterialKeys {
    pub(super) fn is_set(&self) -> bool {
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

    /// The material of the table `table` (`sphere[0]`, say), after checking
    /// its values: a negative or non-finite one is refused, as
    /// `(key, value, reason)`; one that `Material::new` would change (an
    /// albedo + specular above 1, an exponent past [`MAX_EXPONENT`]) is
    /// accepted with a warning that says so.
    pub(super) fn checked_material(
        &self,
        table: &str,
        warnings: &mut Vec<String>,
    ) -> Result<Material, (String, String, &'static str)> {
        let colours = [
            ("albedo", self.albedo),
            ("specular", self.specular),
            ("emission", self.emission),
        ];
        for (name, value) in colours {
            if let Some(v) = value
                && !v.iter().all(|c| c.is_finite() && *c >= 0.0)
            {
                let reason = "must be finite and non-negative";
                return Err((format!("{table}.{name}"), format!("{v:?}"), reason));
            }
        }
        if let Some(e) = self.exponent {
            if !(e.is_finite() && e >= 0.0) {
                let reason = "must be finite and non-negative";
                return Err((format!("{table}.exponent"), e.to_string(), reason));
            }
            if e > MAX_EXPONENT {
                warnings.push(format!(
                    "{table}.exponent = {e} is clamped to {MAX_EXPONENT}"
                ));
            }
        }
        let material = self.material();
        let total = Vec3::from(self.albedo.unwrap_or([0.5; 3]))
            + Vec3::from(self.specular.unwrap_or([0.0; 3]));
        if total.max_element() > 1.0 {
            let default = match self.albedo {
                None => ", with the default albedo 0.5",
                Some(_) => "",
            };
            warnings.push(format!(
                "{table}: albedo + specular is {total} (above 1 in some channel{default}); \
                 both are scaled down so that the material reflects at most what it receives"
            ));
        }
        Ok(material)
    }
}

/// `material_keys()` for each table that carries the four material keys.
macro_rules! impl_material_keys {
    ($($desc:ty),*) => {$(
        impl $desc {
            pub(super) fn material_keys(&self) -> MaterialKeys {
                MaterialKeys {
                    albedo: self.albedo,
                    specular: self.specular,
                    exponent: self.exponent,
                    emission: self.emission,
                }
            }
        }
    )*};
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

impl_material_keys!(MeshDesc, SphereDesc, PlaneDesc);
