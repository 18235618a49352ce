//! Radiance near f32's largest value (about 3.4e38): a pixel whose mean is
//! representable comes out as that mean, whatever its samples' sum, and a
//! pixel whose mean is not is saturated at f32's largest value and counted,
//! never infinite or NaN. Until session 38 the film and the path summed in
//! f32: a sky of 3e38 at 4 spp rendered every pixel infinite.

use polyomino::render::environment::build_sampler;
use polyomino::render::{Image, RenderSettings, RenderStats, Scene, render};

mod render_common;
use render_common::scene_from;

const BRIGHT_SKY: &str = r#"
[camera]
eye = [0, 1, 4]
target = [0, 0, 0]
[film]
width = 12
height = 12
[environment]
constant = [3e38, 3e38, 3e38]
[[plane]]
size = 4
albedo = [0.5, 0.5, 0.5]
"#;

/// `scene` at 4 spp with the environment sampler `sampler`, and its counts.
fn render_at_4_spp(scene: &Scene, sampler: &str) -> (Image, RenderStats) {
    let env = build_sampler(&scene.environment, sampler).unwrap();
    let settings = RenderSettings {
        spp: 4,
        ..RenderSettings::default()
    };
    render(
        scene,
        env.as_ref(),
        &settings,
        &indicatif::ProgressBar::hidden(),
    )
    .unwrap()
}

#[test]
fn a_sky_near_f32_max_renders_finite_pixels_at_their_mean() {
    let scene = scene_from(BRIGHT_SKY);
    for sampler in ["uniform", "polyomino", "jitter"] {
        let (image, stats) = render_at_4_spp(&scene, sampler);
        assert_eq!(stats.nonfinite_samples, 0, "{sampler}: {stats:?}");
        assert_eq!(stats.saturated_pixels, 0, "{sampler}: {stats:?}");
        let (mut sky, mut ground) = (0usize, 0usize);
        for p in &image.pixels {
            assert!(p.is_finite(), "{sampler}: pixel {p}");
            let v = f64::from(p.x);
            if v == 3e38f32 as f64 {
                sky += 1; // Every sample saw the sky: exactly its radiance.
            } else {
                // The plane, albedo 0.5 under a uniform sky: 1.5e38 (1e36
                // of it, at 4 spp, is noise), or a pixel on its edge.
                assert!(v > 1e36 && v < 3e38, "{sampler}: pixel {v:e}");
                ground += 1;
            }
        }
        assert!(
            sky > 10 && ground > 10,
            "{sampler}: {sky} sky, {ground} ground"
        );
    }
}

/// A plane that emits 3e38 and also reflects a sky of 3e38: its radiance,
/// 4.5e38, is past f32's range. Its pixels are f32's largest value, counted
/// in the summary; the sky's are exact.
#[test]
fn a_pixel_past_f32s_range_is_saturated_and_counted() {
    let toml = BRIGHT_SKY.replace(
        "albedo = [0.5, 0.5, 0.5]",
        "albedo = [0.5, 0.5, 0.5]\nemission = [3e38, 3e38, 3e38]",
    );
    let scene = scene_from(&toml);
    let (image, stats) = render_at_4_spp(&scene, "uniform");
    let saturated = image.pixels.iter().filter(|p| p.x == f32::MAX).count();
    assert!(image.pixels.iter().all(|p| p.is_finite()));
    assert!(saturated > 10, "{saturated} saturated");
    assert_eq!(stats.saturated_pixels, saturated as u64, "{stats:?}");
    assert_eq!(stats.nonfinite_samples, 0, "{stats:?}");
}
