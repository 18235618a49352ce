//! Helpers shared by the renderer's integration tests: scenes from TOML
//! text, a render to an image, the white-furnace scene and the pixels that
//! see only its sphere. (Each test crate uses its own subset.)
#![allow(dead_code)]

use polyomino::render::scene::SceneDesc;
use polyomino::render::{Image, RenderSettings, Scene, render};
use polyomino::sampler::EnvSampler;
use std::path::{Path, PathBuf};

pub fn scenes_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes")
}

pub fn scene_from(toml: &str) -> Scene {
    let desc = SceneDesc::parse(toml, Path::new("<test>")).expect("test scene parses");
    Scene::from_desc(desc, Path::new("<test>"), &scenes_dir()).expect("test scene loads")
}

pub fn render_with(scene: &Scene, env: &dyn EnvSampler, settings: RenderSettings) -> Image {
    render(scene, env, &settings, &indicatif::ProgressBar::hidden())
        .expect("render succeeds")
        .0
}

/// A lone diffuse sphere of albedo 0.5 under a constant environment of 1.
pub const FURNACE: &str = r#"
[camera]
eye = [0, 0, 4]
target = [0, 0, 0]
fov = 34
[film]
width = 24
height = 24
[environment]
constant = [1, 1, 1]
[[sphere]]
center = [0, 0, 0]
radius = 1
albedo = [0.5, 0.5, 0.5]
"#;

/// Pixels whose whole footprint (all four corners) sees the sphere.
pub fn covered_pixels(scene: &Scene) -> Vec<(u32, u32)> {
    let mut out = Vec::new();
    for y in 0..scene.height {
        for x in 0..scene.width {
            let all = [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)]
                .iter()
                .all(|&(dx, dy)| {
                    let d = scene.camera.direction(
                        x as f32 + dx,
                        y as f32 + dy,
                        scene.width,
                        scene.height,
                    );
                    scene
                        .accel
                        .closest_hit(scene.camera.eye(), d, f32::INFINITY)
                        .is_some()
                });
            if all {
                out.push((x, y));
            }
        }
    }
    out
}
