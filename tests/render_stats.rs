//! The render summary's counts: every environment sample is accounted for
//! (culled, skipped or traced), every pixel sample is one primary ray, and
//! a camera ray that misses draws and traces nothing else.

use polyomino::render::environment::build_sampler;
use polyomino::render::{RenderSettings, Scene, render};

mod render_common;
use render_common::{FURNACE, covered_pixels, scene_from};

/// The summary's counts: every environment sample drawn is culled (BSDF·cos
/// = 0: no shadow ray), skipped (zero contribution) or traced; sampled over
/// the whole sphere, about half fall below the horizon and are culled, and
/// in the shading hemisphere almost none; every pixel sample is one primary
/// ray; with direct light only, each hit draws the set number of samples
/// and traces one BSDF-sampled ray; a camera ray that sees only the
/// environment is a miss, and draws no environment sample and traces no
/// other ray.
#[test]
fn render_stats_account_for_every_sample() {
    let scene = scene_from(FURNACE);
    let env = build_sampler(&scene.environment, "uniform").unwrap();
    let spp = 8u64;
    let run = |env_hemisphere: bool, scene: &Scene| {
        let settings = RenderSettings {
            spp: spp as u32,
            env_hemisphere,
            direct_only: true,
            ..RenderSettings::default()
        };
        render(
            scene,
            env.as_ref(),
            &settings,
            &indicatif::ProgressBar::hidden(),
        )
        .unwrap()
        .1
    };
    let pixels = u64::from(scene.width * scene.height);
    let outside = pixels - covered_pixels(&scene).len() as u64;
    for env_hemisphere in [false, true] {
        let st = run(env_hemisphere, &scene);
        eprintln!("env_hemisphere {env_hemisphere}: {st:?}");
        assert_eq!(st.samples, pixels * spp);
        assert_eq!(st.primary_rays, st.samples);
        assert_eq!(
            st.env_samples,
            st.env_culled + st.shadow_skipped + st.shadow_rays,
            "{st:?}"
        );
        // Direct light only: one vertex per camera ray that hits, each
        // drawing the settings' environment samples (this sampler returns
        // exactly n) and tracing one BSDF-sampled ray for MIS.
        let vertices = st.samples - st.camera_misses;
        let per_vertex = u64::from(RenderSettings::default().env_samples);
        assert_eq!(st.env_samples, per_vertex * vertices, "{st:?}");
        // (A BSDF direction below a facet's plane ends the path untraced:
        // rare, so all but a few hits trace theirs.)
        assert!(
            st.bounce_rays <= vertices && 100 * st.bounce_rays >= 99 * vertices,
            "{st:?}"
        );
        let culled = st.env_culled as f64 / st.env_samples as f64;
        if env_hemisphere {
            // (The sphere is tessellated: a direction in the smooth
            // normal's hemisphere can be below a facet, 0.2 % here.)
            assert!(culled < 0.01, "culled {culled}");
        } else {
            assert!((culled - 0.5).abs() < 0.05, "culled {culled}");
        }
        // Pixels wholly on the sphere never miss; the others mostly do.
        assert!(
            st.camera_misses <= outside * spp && 2 * st.camera_misses >= outside * spp,
            "{} misses, {outside} pixels not wholly on the sphere",
            st.camera_misses
        );
    }
    // Looking away from the sphere: every camera ray misses, and nothing
    // else is drawn or traced.
    let away = scene_from(&FURNACE.replace("target = [0, 0, 0]", "target = [0, 0, 8]"));
    let st = run(true, &away);
    assert_eq!(st.camera_misses, st.samples, "{st:?}");
    assert_eq!(
        (st.env_samples, st.shadow_rays, st.bounce_rays),
        (0, 0, 0),
        "{st:?}"
    );
}
