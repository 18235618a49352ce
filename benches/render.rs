//! Path-tracer throughput on the mesh scene (`scenes/knot.toml`, 57,600
//! triangles plus the floor): one small render per iteration, reported by
//! criterion as rays per second, counted as the goal counts them: primary
//! plus shadow rays (the integrator's counts). Its bounce rays, about 16 %
//! of all rays here, are traced but not counted; until session 15 they
//! were. The project's goal is ≥ 10 M rays/s on the 2-core CI machine.
//!
//! Four workloads: the scene's constant-radiance twin with the exact cosine
//! sampler (isolates the BVH and integrator), the scene's own probe behind
//! the `independent` baseline sampling the whole sphere (culling what falls
//! below the horizon), the probe behind `sobol` restricted to the shading
//! hemisphere (the integrator's default mode; smaller image, as the
//! baselines' hemisphere restriction is costly per call), and the same with
//! the `polyomino` sampler, the renderer's default, at the same size.
//!
//! Where the CPU has AVX2 the renders use the f32 BVH8 traversal, else
//! obvhs' own (see `src/render/bvh8/`); the machine's figures are in
//! README's performance section.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use polyomino::render::environment::build_sampler;
use polyomino::render::scene::SceneDesc;
use polyomino::render::{Environment, RenderSettings, Scene, render};
use std::path::Path;

/// The allocator the `polyomino` binary runs with (huge pages for the
/// large tables), so that the figures are the tool's.
#[global_allocator]
static ALLOCATOR: polyomino::HugePages = polyomino::HugePages;

fn knot_scene(size: u32, constant: bool) -> Scene {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let path = dir.join("knot.toml");
    let text = std::fs::read_to_string(&path).expect("scenes/knot.toml is readable");
    let mut desc = SceneDesc::parse(&text, &path).expect("scenes/knot.toml parses");
    desc.film.width = size;
    desc.film.height = size;
    let mut scene = Scene::from_desc(desc, &path, &dir).expect("scenes/knot.toml loads");
    if constant {
        scene.environment = Environment::Constant(glam::Vec3::ONE);
    }
    scene
}

fn bench_render(c: &mut Criterion) {
    let settings = RenderSettings {
        spp: 4,
        max_depth: 4,
        env_samples: 4,
        ..RenderSettings::default()
    };
    let hidden = indicatif::ProgressBar::hidden();
    let mut group = c.benchmark_group("render");
    group.sample_size(10);
    let workloads = [
        ("knot-constant-cosine", true, "cosine", true, 96),
        (
            "knot-studio-independent-sphere",
            false,
            "independent",
            false,
            96,
        ),
        ("knot-studio-sobol-hemisphere", false, "sobol", true, 48),
        (
            "knot-studio-polyomino-hemisphere",
            false,
            "polyomino",
            true,
            48,
        ),
    ];
    for (label, constant, sampler, env_hemisphere, size) in workloads {
        let scene = knot_scene(size, constant);
        let env = match build_sampler(&scene.environment, sampler) {
            Ok(env) => env,
            Err(err) => {
                eprintln!("render/{label}: skipped, sampler unavailable: {err}");
                continue;
            }
        };
        let settings = RenderSettings {
            env_hemisphere,
            ..settings
        };
        let (_, stats) = render(&scene, env.as_ref(), &settings, &hidden).expect("render succeeds");
        group.throughput(Throughput::Elements(stats.primary_rays + stats.shadow_rays));
        group.bench_function(label, |b| {
            b.iter(|| render(&scene, env.as_ref(), &settings, &hidden).expect("render succeeds"))
        });
    }
    group.finish();
}

criterion_group!(benches, bench_render);
criterion_main!(benches);
