//! The unidirectional path tracer: camera rays, next-event estimation of the
//! environment through an [`EnvSampler`], BSDF sampling, their combination by
//! multiple importance sampling, Russian roulette, and the parallel tiled
//! loop that fills the film deterministically.
//!
//! # Estimator
//! At each path vertex `x` with shading normal `n` (flipped to the side the
//! ray came from, and with the geometric normal `ng` likewise), the
//! environment's direct light `∫ f·L·cos·V dω` is estimated twice:
//!
//! * **Environment sampling.** The sampler draws `K` (`--env-samples`)
//!   directions restricted to the hemisphere of `n` (or, with
//!   [`RenderSettings::env_hemisphere`] off, over the whole sphere, the
//!   directions below the horizon then being culled); each sample `i` comes
//!   with `pdf_i` (the density of one sample, integrating to 1 over the
//!   hemisphere) and an estimator weight `weight_i` such that `Σ weight_i·g(ω_i)`
//!   estimates `∫ g` for any `g` (for i.i.d. samplers `weight = 1/(K·pdf)`;
//!   stratified and blue-noise samplers may differ, so the sampler's own
//!   `weight` is used, never recomputed). The contribution is
//!   `Σ weight_i · f·L·cos · w_env(ω_i)` with a shadow ray per sample.
//! * **BSDF sampling.** One direction from the BSDF with density `p_bsdf`
//!   continues the path; if it escapes, it adds `f·L·cos/p_bsdf · w_bsdf`.
//!
//! The weights are the power heuristic with sample counts (Veach's
//! multi-sample MIS), using the *same* sampler density (of the domain
//! sampled: hemisphere or sphere) in both places: with `p_env = K·pdf` (the expected env sample density),
//! `w_env = p_env² / (p_env² + p_bsdf²)` and `w_bsdf = p_bsdf² / (p_env² + p_bsdf²)`.
//! They sum to 1 wherever either density is positive, so any `weight`
//! convention that estimates integrals keeps the sum unbiased. Directions below
//! either the shading or the geometric horizon have `f·cos = 0` in both
//! strategies (so shading normals cannot leak light through a surface).
//! [`Strategy::EnvOnly`] and [`Strategy::BsdfOnly`] drop one side (weight 1 for
//! the other) and exist to verify the combination.
//!
//! Emission (MTL `Ke`) is added whenever a path hits an emitter; emitters are
//! not light-sampled, so no MIS applies to them. A camera ray that misses all
//! geometry only evaluates the environment. Env samples whose `f·cos` is zero
//! are culled without a shadow ray; samples whose contribution is zero for
//! another reason (black radiance, zero MIS weight) skip their shadow ray too.
//! Both counts are reported in [`RenderStats`].
//!
//! # Ray origins
//! Shadow and continuation rays start at the hit point pushed along the
//! geometric normal just past its floating-point error bound, to the side the
//! new ray leaves towards ([`crate::render::robust::offset_ray_origin`],
//! pbrt-v4's construction), and the BVH's triangle test is watertight, so
//! closed meshes stay closed and surfaces do not shadow themselves at any
//! scene scale (tests/stress_scale.rs: 1e-6 to 1e7 units).
//!
//! # Determinism
//! Every pixel sample draws from its own PCG stream seeded by hashing
//! (seed, pixel index, sample index) ([`sample_rng`]), and pixels are reduced
//! in a fixed order, so the image is bit-identical for any thread count.

use crate::render::film::Image;
use crate::render::rng::{sample_rng, uniform_f32};
use crate::render::robust::offset_ray_origin;
use crate::render::scene::Scene;
use crate::sampler::{EnvSample, EnvSampler, Hemisphere, SampleError};
use glam::{DVec3, Vec3};
use rayon::prelude::*;
use std::sync::Mutex;

/// Which estimators of direct environment light are used.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Strategy {
    /// Environment and BSDF sampling combined by the power heuristic.
    #[default]
    Mis,
    /// Environment sampling only (escaping BSDF rays add nothing).
    EnvOnly,
    /// BSDF sampling only (no environment samples, no shadow rays).
    BsdfOnly,
}

/// Per-render parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderSettings {
    pub spp: u32,
    /// Maximum number of path vertices that gather light (1 = direct only).
    pub max_depth: u32,
    /// Environment samples per vertex (K).
    pub env_samples: u32,
    /// One bounce only: camera ray → hit → environment light.
    pub direct_only: bool,
    pub seed: u64,
    pub strategy: Strategy,
    /// Whether environment samples are drawn in the shading hemisphere
    /// (`true`, the default) or over the whole sphere, with the directions
    /// below the horizon culled. Both are unbiased; the densities used for
    /// MIS are those of the domain actually sampled.
    pub env_hemisphere: bool,
}

impl Default for RenderSettings {
    fn default() -> Self {
        Self {
            spp: 16,
            max_depth: 4,
            env_samples: 4,
            direct_only: false,
            seed: 0,
            strategy: Strategy::Mis,
            env_hemisphere: true,
        }
    }
}

/// Counters of one render.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RenderStats {
    /// Pixel samples (one camera ray each).
    pub samples: u64,
    pub primary_rays: u64,
    pub shadow_rays: u64,
    /// BSDF-sampled continuation rays.
    pub bounce_rays: u64,
    /// Environment directions drawn.
    pub env_samples: u64,
    /// Env samples dropped because BSDF·cos was zero (no shadow ray).
    pub env_culled: u64,
    /// Env samples with non-zero BSDF·cos whose shadow ray was skipped
    /// because their contribution was zero anyway (or not finite, an
    /// overflow of the path's throughput, which is dropped rather than let
    /// into the pixel).
    pub shadow_skipped: u64,
    /// Camera rays that hit nothing.
    pub camera_misses: u64,
    /// Path samples discarded for a NaN or infinite value.
    pub nonfinite_samples: u64,
    /// Pixels whose mean, past f32's range, was stored as f32's largest
    /// value (a channel past it saturates; the others keep their values).
    pub saturated_pixels: u64,
}

impl RenderStats {
    /// All rays traced: primary + shadow + bounce.
    pub fn total_rays(&self) -> u64 {
        self.primary_rays + self.shadow_rays + self.bounce_rays
    }

    fn merge(mut self, o: RenderStats) -> RenderStats {
        self.samples += o.samples;
        self.primary_rays += o.primary_rays;
        self.shadow_rays += o.shadow_rays;
        self.bounce_rays += o.bounce_rays;
        self.env_samples += o.env_samples;
        self.env_culled += o.env_culled;
        self.shadow_skipped += o.shadow_skipped;
        self.camera_misses += o.camera_misses;
        self.nonfinite_samples += o.nonfinite_samples;
        self.saturated_pixels += o.saturated_pixels;
        self
    }
}

/// Why a render failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RenderError {
    #[error("environment sampler `{sampler}` failed: {source}")]
    Sampler {
        sampler: &'static str,
        #[source]
        source: SampleError,
    },
    #[error("invalid render setting `{key}` = {value}: {reason}")]
    Setting {
        key: &'static str,
        value: String,
        reason: &'static str,
    },
    /// The film's pixels (12 bytes each) could not be allocated.
    #[error("a {width}×{height} film needs {bytes} bytes, which could not be allocated")]
    OutOfMemory {
        width: u32,
        height: u32,
        bytes: usize,
    },
}

/// Side length of the square tiles rendered in parallel.
pub const TILE: u32 = 16;
/// Path vertices before Russian roulette starts.
const ROULETTE_START: u32 = 3;
/// Largest `env_samples` accepted.
pub const MAX_ENV_SAMPLES: u32 = 1024;

#[inline]
fn power_heuristic(a: f32, b: f32) -> f32 {
    if a.is_infinite() {
        return 1.0;
    }
    let (a2, b2) = (a * a, b * b);
    if a2 + b2 > 0.0 { a2 / (a2 + b2) } else { 0.0 }
}

struct Tracer<'a> {
    scene: &'a Scene,
    env: &'a dyn EnvSampler,
    settings: RenderSettings,
    max_depth: u32,
}

impl Tracer<'_> {
    /// One path sample through film point (x + jitter, y + jitter).
    fn radiance(
        &self,
        x: u32,
        y: u32,
        sample: u32,
        buf: &mut Vec<EnvSample>,
        st: &mut RenderStats,
    ) -> Result<DVec3, SampleError> {
        let scene = self.scene;
        let pixel = u64::from(y) * u64::from(scene.width) + u64::from(x);
        let mut rng = sample_rng(self.settings.seed, pixel, u64::from(sample));
        let (jx, jy) = (uniform_f32(&mut rng), uniform_f32(&mut rng));
        let mut dir =
            scene
                .camera
                .direction(x as f32 + jx, y as f32 + jy, scene.width, scene.height);
        let mut origin = scene.camera.eye();
        st.primary_rays += 1;
        let strategy = self.settings.strategy;
        let k = self.settings.env_samples as usize;
        let k_f = k as f32;
        let mut beta = Vec3::ONE;
        // In f64, as the pixel's sum is: a sky near f32's largest value sums
        // past it over a vertex's few samples.
        let mut radiance = DVec3::ZERO;
        // The sampling domain (hemisphere or whole sphere) and BSDF density
        // of the vertex that shot `dir`.
        let mut previous: Option<(Option<Hemisphere>, f32)> = None;
        let mut depth = 0u32;
        // The surface the current ray leaves from (none for the camera's).
        let mut leaving = None;
        loop {
            let found = match &leaving {
                Some(from) => scene
                    .accel
                    .closest_hit_from(from, origin, dir, f32::INFINITY),
                None => scene.accel.closest_hit(origin, dir, f32::INFINITY),
            };
            let Some(hit) = found else {
                match previous {
                    None => {
                        st.camera_misses += 1;
                        radiance += self.env.eval(dir).as_dvec3();
                    }
                    Some((domain, p_bsdf)) => {
                        let w = match strategy {
                            Strategy::Mis => {
                                power_heuristic(p_bsdf, k_f * self.env.pdf(dir, domain))
                            }
                            Strategy::BsdfOnly => 1.0,
                            Strategy::EnvOnly => 0.0,
                        };
                        if w > 0.0 {
                            radiance +=
                                beta.as_dvec3() * self.env.eval(dir).as_dvec3() * f64::from(w);
                        }
                    }
                }
                break;
            };
            let geometry = &scene.geometry;
            let tri = geometry.triangles[hit.triangle as usize];
            let shading = geometry.shading[hit.triangle as usize];
            let (u, v) = (hit.barycentric.x, hit.barycentric.y);
            let w0 = 1.0 - u - v;
            let (v0, v1, v2) = (Vec3::from(tri.v0), Vec3::from(tri.v1), Vec3::from(tri.v2));
            let wo = -dir;
            // In f64, edges included: the f32 cross product overflows for a
            // triangle with edges past about 4e9 (a large ground plane),
            // underflows below about 1e-19, and f32 edges of a thin
            // triangle the loader kept (by its f64 area) can be parallel.
            let (d0, d1, d2) = (v0.as_dvec3(), v1.as_dvec3(), v2.as_dvec3());
            let mut ng = (d1 - d0).cross(d2 - d0).normalize().as_vec3();
            if ng.dot(wo) < 0.0 {
                ng = -ng;
            }
            let [n0, n1, n2] = shading.normals;
            let mut ns = (w0 * n0 + u * n1 + v * n2).normalize_or_zero();
            if ns.dot(ng) < 0.0 {
                ns = -ns;
            }
            let hemisphere = match Hemisphere::new(ns) {
                Ok(h) => h,
                Err(_) => {
                    ns = ng;
                    Hemisphere::new(ng).expect("a triangle kept by the loader has a unit normal")
                }
            };
            let material = geometry.materials[shading.material as usize];
            if material.is_emissive() {
                radiance += beta.as_dvec3() * material.emission.as_dvec3();
            }
            if depth >= self.max_depth || material.is_black() {
                break;
            }
            // New rays start just past the hit point's rounding-error box on
            // the side they leave towards (no absolute epsilon: the offset
            // scales with the scene, see `robust`). Every ray leaving this
            // vertex goes to the `ng` side (the others are culled above and
            // below), so one origin serves them all.
            let spawn = offset_ray_origin(hit.point, hit.point_error, ng, ng);
            let domain = self.settings.env_hemisphere.then_some(hemisphere);

            if strategy != Strategy::BsdfOnly && k > 0 {
                self.env.sample(k, domain, &mut rng, buf)?;
                st.env_samples += buf.len() as u64;
                for s in buf.iter() {
                    let wi = s.direction;
                    let cos = ns.dot(wi);
                    if cos <= 0.0 || ng.dot(wi) <= 0.0 {
                        st.env_culled += 1;
                        continue;
                    }
                    let (f, p_bsdf) = material.eval_pdf(wo, wi, ns);
                    if f == Vec3::ZERO {
                        st.env_culled += 1;
                        continue;
                    }
                    let w = match strategy {
                        Strategy::Mis => power_heuristic(k_f * s.pdf, p_bsdf),
                        _ => 1.0,
                    };
                    // f64: near f32's largest radiance the product can pass it.
                    let contribution = (beta * f).as_dvec3()
                        * s.radiance.as_dvec3()
                        * f64::from(cos * s.weight * w);
                    if contribution == DVec3::ZERO || !contribution.is_finite() {
                        st.shadow_skipped += 1;
                        continue;
                    }
                    st.shadow_rays += 1;
                    if !scene.accel.occluded_from(&hit, spawn, wi, f32::INFINITY) {
                        radiance += contribution;
                    }
                }
            }

            let u3 = [
                uniform_f32(&mut rng),
                uniform_f32(&mut rng),
                uniform_f32(&mut rng),
            ];
            let Some(bs) = material.sample(wo, ns, u3) else {
                break;
            };
            let wi = bs.direction;
            if ng.dot(wi) <= 0.0 {
                break;
            }
            beta *= bs.value * (ns.dot(wi) / bs.pdf);
            if beta == Vec3::ZERO || !beta.is_finite() {
                break;
            }
            depth += 1;
            if depth >= ROULETTE_START {
                let survive = beta.max_element().min(0.95);
                if uniform_f32(&mut rng) >= survive {
                    break;
                }
                beta /= survive;
            }
            previous = Some((domain, bs.pdf));
            origin = spawn;
            dir = wi;
            leaving = Some(hit);
            st.bounce_rays += 1;
        }
        Ok(radiance)
    }
}

/// Renders `scene` lit by `env` on the current rayon pool, tile by tile.
/// `progress` is told of every finished tile (pass a hidden bar for none).
pub fn render(
    scene: &Scene,
    env: &dyn EnvSampler,
    settings: &RenderSettings,
    progress: &indicatif::ProgressBar,
) -> Result<(Image, RenderStats), RenderError> {
    if settings.spp == 0 {
        return Err(RenderError::Setting {
            key: "spp",
            value: "0".into(),
            reason: "must be at least 1",
        });
    }
    if settings.env_samples > MAX_ENV_SAMPLES {
        return Err(RenderError::Setting {
            key: "env_samples",
            value: settings.env_samples.to_string(),
            reason: "must be at most 1024",
        });
    }
    if settings.env_samples == 0 && settings.strategy != Strategy::BsdfOnly {
        return Err(RenderError::Setting {
            key: "env_samples",
            value: "0".into(),
            reason: "must be at least 1 unless only BSDF sampling is used",
        });
    }
    let (w, h) = (scene.width, scene.height);
    // The image is allocated first and each tile is copied into its band
    // of rows as it finishes, so the render holds the image once (plus the
    // tiles in flight), and a film too large for memory is an error here,
    // before any work, not an abort at the end.
    let mut image = Image::try_new(w, h).map_err(|bytes| RenderError::OutOfMemory {
        width: w,
        height: h,
        bytes,
    })?;
    // The sampler's tables are built here, on all threads, rather than by
    // the first tiles one at a time.
    env.prepare(settings.env_hemisphere);
    let tracer = Tracer {
        scene,
        env,
        settings: *settings,
        max_depth: if settings.direct_only {
            1
        } else {
            settings.max_depth.max(1)
        },
    };
    let bands: Vec<Mutex<&mut [Vec3]>> = image
        .pixels
        .chunks_mut((TILE as usize * w as usize).max(1))
        .map(Mutex::new)
        .collect();
    let tiles_x = w.div_ceil(TILE);
    let tiles: Vec<(u32, u32)> = (0..h.div_ceil(TILE))
        .flat_map(|ty| (0..tiles_x).map(move |tx| (tx, ty)))
        .collect();
    progress.set_length(tiles.len() as u64);
    let inv_spp = 1.0 / f64::from(settings.spp);
    let stats = tiles
        .par_iter()
        .map(|&(tx, ty)| {
            let mut stats = RenderStats::default();
            let mut buf = Vec::with_capacity(settings.env_samples as usize);
            let (x0, y0) = (tx * TILE, ty * TILE);
            let (x1, y1) = ((x0 + TILE).min(w), (y0 + TILE).min(h));
            let mut pixels = Vec::with_capacity(((x1 - x0) * (y1 - y0)) as usize);
            for y in y0..y1 {
                for x in x0..x1 {
                    // Summed in f64, so that a mean within f32's range is
                    // stored as it is, however large the sum.
                    let mut sum = DVec3::ZERO;
                    for s in 0..settings.spp {
                        let l = tracer.radiance(x, y, s, &mut buf, &mut stats)?;
                        if l.is_finite() {
                            sum += l;
                        } else {
                            stats.nonfinite_samples += 1;
                        }
                    }
                    stats.samples += u64::from(settings.spp);
                    let mean = sum * inv_spp;
                    let stored = mean.min(DVec3::splat(f64::from(f32::MAX)));
                    if stored != mean {
                        stats.saturated_pixels += 1;
                    }
                    pixels.push(stored.as_vec3());
                }
            }
            // A poisoned lock means another tile panicked; its rows are
            // disjoint from this tile's, so the band is still sound.
            let mut band = bands[ty as usize]
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner);
            let tile_w = (x1 - x0) as usize;
            for (row, line) in pixels.chunks_exact(tile_w).enumerate() {
                let start = row * w as usize + x0 as usize;
                band[start..start + tile_w].copy_from_slice(line);
            }
            drop(band);
            progress.inc(1);
            Ok(stats)
        })
        .try_reduce(RenderStats::default, |a, b| Ok(a.merge(b)))
        .map_err(|source| RenderError::Sampler {
            sampler: env.name(),
            source,
        })?;
    drop(bands);
    Ok((image, stats))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn power_heuristic_is_a_partition_of_unity() {
        for (a, b) in [(1.0f32, 2.0f32), (0.3, 0.0), (0.0, 5.0), (7.0, 7.0)] {
            let s = power_heuristic(a, b) + power_heuristic(b, a);
            assert!((s - 1.0).abs() < 1e-6);
        }
        assert_eq!(power_heuristic(0.0, 0.0), 0.0);
        assert_eq!(power_heuristic(f32::INFINITY, 1.0), 1.0);
    }
}
