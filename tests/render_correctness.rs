//! Correctness of the path tracer against closed forms and against itself:
//! the white furnace, the irradiance of a plane under a real probe, the
//! agreement of environment-only, BSDF-only and MIS estimators, and
//! bit-identical images for any thread count.

use glam::Vec3;
use polyomino::probe::{Probe, ProbeOptions};
use polyomino::render::environment::build_sampler;
use polyomino::render::rng::uniform_f32;
use polyomino::render::{Image, RenderSettings, Scene, Strategy};
use polyomino::sampler::build::SAMPLER_NAMES;
use polyomino::sampler::{EnvSample, EnvSampler, Hemisphere, SampleError};
use std::f32::consts::{FRAC_1_PI, PI};
mod render_common;
use render_common::{FURNACE, covered_pixels, render_with, scene_from, scenes_dir};

/// A test-only sampler for a real probe: cosine-weighted directions in the
/// hemisphere (uniform over the sphere when unrestricted), the probe's own
/// radiance. Not importance sampling, but exact and independent of the
/// project's samplers, so it can check the integrator on its own.
#[derive(Debug)]
struct CosineProbe(Probe);

impl EnvSampler for CosineProbe {
    fn name(&self) -> &'static str {
        "test-cosine-probe"
    }

    fn sample(
        &self,
        n: usize,
        hemisphere: Option<Hemisphere>,
        rng: &mut dyn rand::Rng,
        out: &mut Vec<EnvSample>,
    ) -> Result<(), SampleError> {
        out.clear();
        let normal = hemisphere.map_or(Vec3::Y, |h| h.normal());
        let frame = polyomino::render::material::Frame::from_normal(normal);
        for _ in 0..n {
            let (u1, u2) = (uniform_f32(rng), uniform_f32(rng));
            let (s, c) = (2.0 * PI * u2).sin_cos();
            let (direction, pdf) = if hemisphere.is_some() {
                let r = u1.sqrt();
                let z = (1.0 - u1).sqrt();
                (frame.to_world(Vec3::new(r * c, r * s, z)), z * FRAC_1_PI)
            } else {
                let z = 1.0 - 2.0 * u1;
                let r = (1.0 - z * z).max(0.0).sqrt();
                (Vec3::new(r * c, r * s, z), 0.25 * FRAC_1_PI)
            };
            if pdf > 0.0 {
                out.push(EnvSample {
                    direction,
                    pdf,
                    weight: 1.0 / (n as f32 * pdf),
                    radiance: self.0.eval(direction),
                });
            }
        }
        Ok(())
    }

    fn pdf(&self, direction: Vec3, hemisphere: Option<Hemisphere>) -> f32 {
        match hemisphere {
            None => 0.25 * FRAC_1_PI,
            Some(h) => h.normal().dot(direction).max(0.0) * FRAC_1_PI,
        }
    }

    fn eval(&self, direction: Vec3) -> Vec3 {
        self.0.eval(direction)
    }
}

fn courtyard() -> Probe {
    Probe::load(
        scenes_dir().join("probes/courtyard.exr"),
        ProbeOptions::new(),
    )
    .expect("courtyard probe loads")
}

/// A lone convex diffuse sphere of albedo 0.5 under a constant environment
/// of 1 reflects exactly 0.5: every bounce leaves it for the environment.
/// Full path tracing (depth 4), every sampler that can serve a constant
/// environment (the constant environment's own and the probe baselines on a
/// constant probe), hemisphere-restricted, plus one run over the sphere.
#[test]
fn white_furnace_sphere_renders_half_everywhere() {
    let scene = scene_from(FURNACE);
    let pixels = covered_pixels(&scene);
    assert!(
        pixels.len() > 200,
        "the sphere covers {} pixels",
        pixels.len()
    );
    let runs = ["cosine", "uniform"]
        .iter()
        .chain(SAMPLER_NAMES)
        .map(|&name| (name, true))
        .chain([("uniform", false), ("independent", false)]);
    for (name, env_hemisphere) in runs {
        let env = build_sampler(&scene.environment, name).unwrap();
        // The probe baselines are noisier on a constant probe than the exact
        // constant samplers (their densities are piecewise constant), so they
        // get more pixel samples to keep the mean's standard error ≤ 0.1%;
        // so do whole-sphere runs, which cull half their samples.
        let spp = if env_hemisphere && (name == "cosine" || name == "uniform") {
            8
        } else {
            32
        };
        let settings = RenderSettings {
            spp,
            max_depth: 4,
            env_samples: 64,
            env_hemisphere,
            ..RenderSettings::default()
        };
        let image = render_with(&scene, env.as_ref(), settings);
        let values: Vec<f64> = pixels
            .iter()
            .map(|&(x, y)| f64::from(image.get(x, y).x))
            .collect();
        let mean = values.iter().sum::<f64>() / values.len() as f64;
        let spread =
            (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / values.len() as f64).sqrt();
        eprintln!(
            "furnace {name} (hemisphere {env_hemisphere}): mean {mean:.5}, per-pixel std {spread:.5} over {} pixels",
            values.len()
        );
        // The mean over ~280 pixels has a standard error of spread/17; with
        // spread < 0.02 the 0.5% bound is more than 4 of them.
        assert!(spread < 0.02, "{name}: per-pixel std {spread}");
        assert!(
            (mean - 0.5).abs() < 0.0025,
            "{name}: mean over the sphere {mean}"
        );
        for (&(x, y), &v) in pixels.iter().zip(&values) {
            let p = image.get(x, y);
            // Grey in, grey out.
            assert!((p.x - p.y).abs() < 1e-6 && (p.y - p.z).abs() < 1e-6);
            // No pixel strays beyond 6 standard deviations of the noise.
            assert!(
                (v - 0.5).abs() < 6.0 * spread + 1e-3,
                "{name}: pixel ({x},{y}) = {v}"
            );
        }
        // The background is the environment itself.
        assert_eq!(image.get(0, 0), Vec3::ONE);
    }
}

/// With cosine-distributed environment samples and a cosine BSDF lobe, both
/// MIS estimators are exact for a diffuse sphere, so every covered pixel is
/// 0.5 up to float rounding and normal interpolation (< 0.1%).
#[test]
fn white_furnace_is_noise_free_with_cosine_sampling() {
    let scene = scene_from(FURNACE);
    let env = build_sampler(&scene.environment, "cosine").unwrap();
    let settings = RenderSettings {
        spp: 4,
        ..RenderSettings::default()
    };
    let image = render_with(&scene, env.as_ref(), settings);
    for (x, y) in covered_pixels(&scene) {
        let p = image.get(x, y).x;
        assert!((p - 0.5).abs() < 5e-4, "pixel ({x},{y}) = {p}");
    }
}

/// A diffuse plane facing +Y, alone under the courtyard probe, has radiance
/// albedo/π · E with E = Σ_pixels L·cos θ·Ω, everywhere.
#[test]
fn plane_radiance_matches_brute_force_irradiance() {
    let probe = courtyard();
    let mut irradiance = [0.0f64; 3];
    for j in 0..probe.height() {
        let omega = probe.pixel_solid_angle(j);
        for i in 0..probe.width() {
            let d = probe.uv_to_direction(
                (i as f32 + 0.5) / probe.width() as f32,
                (j as f32 + 0.5) / probe.height() as f32,
            );
            if d.y > 0.0 {
                let l = probe.pixel(i, j);
                for c in 0..3 {
                    irradiance[c] += f64::from(l[c]) * f64::from(d.y) * omega;
                }
            }
        }
    }
    let albedo = 0.6;
    let scene = scene_from(
        r#"
[camera]
eye = [0, 1, 0]
target = [0, 0, 0]
up = [0, 0, -1]
fov = 40
[film]
width = 8
height = 8
[environment]
probe = "probes/courtyard.exr"
[[plane]]
size = 1000
albedo = [0.6, 0.6, 0.6]
"#,
    );
    // The cosine sampler does not follow the probe, so it needs more samples.
    let mut samplers: Vec<(Box<dyn EnvSampler>, u32)> = vec![(Box::new(CosineProbe(probe)), 1024)];
    // Not the ablation of the paper's Figure 6b (`polyomino-tabulated-uniform`
    // and its systematic form): its points are the uniform table's quadrature
    // points, a bias of −0.8 % and −0.9 % here that more samples do not
    // remove (measured at 512 spp; the other samplers were within 0.2 %).
    for &name in SAMPLER_NAMES
        .iter()
        .filter(|n| !n.contains("tabulated-uniform"))
    {
        samplers.push((build_sampler(&scene.environment, name).unwrap(), 64));
    }
    for (env, spp) in &samplers {
        let settings = RenderSettings {
            spp: *spp,
            env_samples: 16,
            direct_only: true,
            ..RenderSettings::default()
        };
        let image = render_with(&scene, env.as_ref(), settings);
        let n = image.pixels.len() as f64;
        for c in 0..3 {
            let mean = image.pixels.iter().map(|p| f64::from(p[c])).sum::<f64>() / n;
            let expected = albedo / std::f64::consts::PI * irradiance[c];
            eprintln!(
                "irradiance {} channel {c}: rendered {mean:.5}, brute force {expected:.5}",
                env.name()
            );
            assert!(
                (mean / expected - 1.0).abs() < 0.01,
                "{}: channel {c}: rendered {mean}, brute force {expected}",
                env.name()
            );
        }
    }
}

const MIS_SCENE: &str = r#"
[camera]
eye = [0, 1.2, 3.5]
target = [0, 0.5, 0]
fov = 35
[film]
width = 24
height = 24
[environment]
probe = "probes/courtyard.exr"
[[sphere]]
center = [-0.55, 0.5, 0]
radius = 0.5
albedo = [0.2, 0.2, 0.2]
specular = [0.6, 0.6, 0.6]
exponent = 40
[[sphere]]
center = [0.55, 0.5, 0]
radius = 0.5
albedo = [0.7, 0.5, 0.3]
[[plane]]
size = 20
albedo = [0.5, 0.5, 0.5]
"#;

fn image_mean(image: &Image) -> f64 {
    image
        .pixels
        .iter()
        .map(|p| f64::from(p.x + p.y + p.z))
        .sum::<f64>()
        / (3.0 * image.pixels.len() as f64)
}

/// Environment-only, BSDF-only and MIS estimate the same direct light: their
/// mean pixel values agree within 4 standard errors, the standard errors
/// measured from independent renders (different seeds) of each strategy.
/// The test-only cosine sampler and the renderer's default, `polyomino`,
/// run hemisphere-restricted; the `independent` baseline runs over the
/// whole sphere (its hemisphere restriction costs about a millisecond per
/// call, too slow for this test).
#[test]
fn env_bsdf_and_mis_estimators_agree() {
    let scene = scene_from(MIS_SCENE);
    agree_for(&scene, &CosineProbe(courtyard()), true);
    for (name, env_hemisphere) in [("polyomino", true), ("independent", false)] {
        let env = build_sampler(&scene.environment, name).unwrap();
        agree_for(&scene, env.as_ref(), env_hemisphere);
    }
}

fn agree_for(scene: &Scene, env: &dyn EnvSampler, env_hemisphere: bool) {
    let runs = 8;
    let mut stats = Vec::new();
    for strategy in [Strategy::Mis, Strategy::EnvOnly, Strategy::BsdfOnly] {
        let means: Vec<f64> = (0..runs)
            .map(|seed| {
                let settings = RenderSettings {
                    spp: 8,
                    env_samples: 2,
                    direct_only: true,
                    seed,
                    strategy,
                    env_hemisphere,
                    ..RenderSettings::default()
                };
                image_mean(&render_with(scene, env, settings))
            })
            .collect();
        let mean = means.iter().sum::<f64>() / runs as f64;
        let var = means.iter().map(|m| (m - mean).powi(2)).sum::<f64>() / (runs as f64 - 1.0);
        let se = (var / runs as f64).sqrt();
        // The test only has power if the standard error is small.
        assert!(
            se < 0.02 * mean,
            "{}: {strategy:?}: mean {mean}, standard error {se}",
            env.name()
        );
        eprintln!(
            "{} {strategy:?}: mean {mean:.5} ± {se:.5} (standard error over {runs} seeds)",
            env.name()
        );
        stats.push((strategy, mean, se));
    }
    for a in 0..stats.len() {
        for b in a + 1..stats.len() {
            let (sa, ma, ea) = stats[a];
            let (sb, mb, eb) = stats[b];
            let tolerance = 4.0 * (ea * ea + eb * eb).sqrt();
            assert!(
                (ma - mb).abs() < tolerance,
                "{}: {sa:?} {ma} vs {sb:?} {mb}: tolerance {tolerance}",
                env.name()
            );
        }
    }
}

/// The same seed gives a bit-identical image, and EXR file, on 1 and on 2
/// threads (full path tracing, Russian roulette included), with the
/// test-only cosine sampler and with the renderer's default, `polyomino`
/// (whose calls keep per-thread state: a traversal stack and a memo of the
/// hemisphere energies), built afresh for each render so that its lazily
/// built tables are built during it.
#[test]
fn image_is_identical_for_any_thread_count() {
    let scene = scene_from(MIS_SCENE);
    identical_for_any_thread_count(&scene, &|| Box::new(CosineProbe(courtyard())));
    identical_for_any_thread_count(&scene, &|| {
        build_sampler(&scene.environment, "polyomino").unwrap()
    });
}

fn identical_for_any_thread_count(scene: &Scene, make: &dyn Fn() -> Box<dyn EnvSampler>) {
    let settings = RenderSettings {
        spp: 4,
        max_depth: 6,
        seed: 42,
        ..RenderSettings::default()
    };
    let on = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let env = make();
        pool.install(|| render_with(scene, env.as_ref(), settings))
    };
    let one = on(1);
    let two = on(2);
    let bits = |img: &Image| {
        img.pixels
            .iter()
            .flat_map(|p| p.to_array().map(f32::to_bits))
            .collect::<Vec<_>>()
    };
    assert_eq!(bits(&one), bits(&two));
    // And so are the EXR files, byte for byte.
    let dir = tempfile::tempdir().unwrap();
    let exr = |img: &Image, name: &str| {
        let path = dir.path().join(name);
        img.write_exr(&path).unwrap();
        std::fs::read(path).unwrap()
    };
    assert!(
        exr(&one, "one.exr") == exr(&two, "two.exr"),
        "EXR bytes differ"
    );
    // And a different seed gives a different image (the seed is used).
    let other = render_with(
        scene,
        make().as_ref(),
        RenderSettings {
            seed: 43,
            ..settings
        },
    );
    assert_ne!(bits(&one), bits(&other));
}

/// An open box of albedo 1 under a constant sky of 1 (the white furnace with
/// interreflection): radiance 1 solves the rendering equation everywhere,
/// so every pixel, inside the box or not, renders 1 in expectation, once
/// paths may bounce often enough; Russian roulette (from the third vertex,
/// 5 % here) must keep that unbiased. With two vertices the box's inside
/// renders darker, which shows the test sees missing bounces. (Means over 8
/// seeds.)
#[test]
fn open_white_box_under_a_white_sky_renders_one() {
    let dir = tempfile::tempdir().unwrap();
    let obj = dir.path().join("box.obj");
    // Floor y = 0 and four walls up to y = 1 around [-1, 1]², open on top.
    let v = |x: f32, y: f32, z: f32| format!("v {x} {y} {z}\n");
    let mut text = String::new();
    for (x, z) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
        text += &v(x, 0.0, z);
        text += &v(x, 1.0, z);
    }
    // Vertices 2k + 1 (bottom) and 2k + 2 (top) at corner k.
    text += "f 1 3 5\nf 1 5 7\n";
    for k in 0..4 {
        let (b0, t0, b1, t1) = (
            2 * k + 1,
            2 * k + 2,
            (2 * k + 2) % 8 + 1,
            (2 * k + 3) % 8 + 1,
        );
        text += &format!("f {b0} {b1} {t1}\nf {b0} {t1} {t0}\n");
    }
    std::fs::write(&obj, text).unwrap();
    let scene = scene_from(&format!(
        "[camera]\neye = [0.3, 2.6, 0.5]\ntarget = [0, 0, 0]\nfov = 45\n\
         [film]\nwidth = 24\nheight = 24\n\
         [environment]\nconstant = [1, 1, 1]\n\
         [[mesh]]\nobj = \"{}\"\nalbedo = [1, 1, 1]\n",
        obj.display()
    ));
    let env = build_sampler(&scene.environment, "polyomino").unwrap();
    let seeds = 8u64;
    let mean_over_seeds = |max_depth: u32| {
        let means: Vec<f64> = (0..seeds)
            .map(|seed| {
                let settings = RenderSettings {
                    spp: 16,
                    max_depth,
                    seed,
                    ..RenderSettings::default()
                };
                image_mean(&render_with(&scene, env.as_ref(), settings))
            })
            .collect();
        let k = seeds as f64;
        let mean = means.iter().sum::<f64>() / k;
        let var = means.iter().map(|m| (m - mean).powi(2)).sum::<f64>() / (k - 1.0);
        (mean, (var / k).sqrt())
    };
    let (mean, se) = mean_over_seeds(500);
    let (short, _) = mean_over_seeds(2);
    eprintln!("open white box: mean {mean:.5} ± {se:.5}; with 2 vertices {short:.5}");
    assert!(se < 0.008, "standard error {se}");
    assert!(
        (mean - 1.0).abs() < 0.01_f64.max(4.0 * se),
        "mean {mean} ± {se}"
    );
    assert!(short < 0.97, "two vertices: {short}");
}
