//! The shadow-ray offset at extreme scene scales (issue 8): the same furnace
//! sphere and the same closed sphere rendered from 1e-6 to 1e7. Acne (a
//! surface shadowing itself) would darken the furnace sphere below 0.5; a
//! light leak would light the inside of the closed sphere. Both once failed:
//! obvhs' Möller–Trumbore test let rays through the cracks between the
//! sphere's triangles, its BVH skipped everything within 1e-4 units of a ray
//! origin, and the origin offset had an absolute floor of 2e-4 units.

use glam::Vec3;
use polyomino::render::scene::SceneDesc;
use polyomino::render::{ConstantEnvironment, ConstantSampling, RenderSettings, Scene, render};
use std::path::Path;

/// Scene scales, from tiny (1e-6) to huge (1e7).
const SCALES: [f32; 7] = [1e-6, 1e-4, 1e-3, 1e-2, 1.0, 1e3, 1e7];

fn scene(toml: &str) -> Scene {
    let desc = SceneDesc::parse(toml, Path::new("<stress>")).expect("scene parses");
    Scene::from_desc(desc, Path::new("<stress>"), Path::new(".")).expect("scene loads")
}

fn furnace(scale: f32) -> Scene {
    scene(&format!(
        "[camera]\neye = [0, 0, {eye}]\ntarget = [0, 0, 0]\nfov = 40\n[film]\nwidth = 48\nheight = 48\n\
         [environment]\nconstant = [1, 1, 1]\n[[sphere]]\ncenter = [0, 0, 0]\nradius = {r}\nalbedo = [0.5, 0.5, 0.5]\n",
        eye = 4.0 * scale,
        r = scale
    ))
}

fn inside(scale: f32) -> Scene {
    // The camera at the centre of a closed sphere: every camera ray hits its
    // inside, and every path to the environment must cross the sphere.
    closed_sphere([0.0; 3], [0.0; 3], scale)
}

/// The camera inside a closed sphere of radius `scale` centred at `centre`
/// (in units of `scale`), off the centre by `eye` (in units of `scale`).
fn closed_sphere(centre: [f32; 3], eye: [f32; 3], scale: f32) -> Scene {
    let c = centre.map(|x| x * scale);
    let e = [0, 1, 2].map(|i| c[i] + eye[i] * scale);
    scene(&format!(
        "[camera]\neye = {e:?}\ntarget = [{}, {}, {}]\nfov = 90\n[film]\nwidth = 32\nheight = 32\n\
         [environment]\nconstant = [1, 1, 1]\n[[sphere]]\ncenter = {c:?}\nradius = {scale:?}\nalbedo = [0.5, 0.5, 0.5]\n",
        e[0] + 0.3 * scale,
        e[1] - 0.2 * scale,
        e[2] - scale,
    ))
}

/// The brightest pixel component of a render lit by a constant sky of 1.
fn brightest_pixel(s: &Scene, settings: &RenderSettings) -> f32 {
    let env = ConstantEnvironment::new(Vec3::ONE, ConstantSampling::Cosine);
    let (image, _) = render(s, &env, settings, &indicatif::ProgressBar::hidden()).expect("renders");
    image
        .pixels
        .iter()
        .fold(0.0f32, |m, p| m.max(p.max_element()))
}

fn settings() -> RenderSettings {
    RenderSettings {
        spp: 2,
        max_depth: 4,
        env_samples: 8,
        ..RenderSettings::default()
    }
}

#[test]
fn no_acne_at_any_scale() {
    let env = ConstantEnvironment::new(Vec3::ONE, ConstantSampling::Cosine);
    for scale in SCALES {
        let s = furnace(scale);
        let (image, _) =
            render(&s, &env, &settings(), &indicatif::ProgressBar::hidden()).expect("renders");
        let mut on_sphere = 0;
        for y in 0..48 {
            for x in 0..48 {
                let v = image.get(x, y).x;
                assert!(v.is_finite(), "scale {scale}: pixel ({x},{y}) = {v}");
                if v < 0.9 {
                    on_sphere += 1;
                    // Cosine sampling of a constant sky is exact: 0.5 up to
                    // round-off, unless the surface shadows itself (darker).
                    // Silhouette pixels mix in the sky and are brighter.
                    assert!(v > 0.495, "scale {scale}: acne at ({x},{y}) = {v}");
                }
            }
        }
        assert!(
            on_sphere > 300,
            "scale {scale}: the sphere covers only {on_sphere} pixels"
        );
    }
}

/// Light leaks were measured at 0.0154 (brightest pixel) at scale 1 and
/// every pixel lit below 1e-4; no path may get out now.
#[test]
fn no_light_leaks_into_a_closed_sphere_at_any_scale() {
    for scale in SCALES {
        let brightest = brightest_pixel(&inside(scale), &settings());
        assert!(
            brightest == 0.0,
            "scale {scale}: light leaks in, brightest pixel {brightest}"
        );
    }
}

/// The same away from the origin and the sphere's centre, where vertex
/// coordinates carry more rounding than the sphere's size suggests, and
/// with deeper paths.
#[test]
fn no_light_leaks_into_an_off_centre_sphere() {
    let deep = RenderSettings {
        spp: 4,
        max_depth: 8,
        ..settings()
    };
    for scale in [1e-6, 1.0, 1e7] {
        let s = closed_sphere([7.0, -3.0, 11.0], [0.45, -0.3, 0.5], scale);
        let brightest = brightest_pixel(&s, &deep);
        assert!(
            brightest == 0.0,
            "scale {scale}: light leaks in, brightest pixel {brightest}"
        );
    }
}

/// At scale 1e-6 camera rays once missed the furnace sphere entirely
/// (obvhs' 1e-4 node clamp); the acne test above covers it, this checks the
/// image itself: the sphere covers the disc it should.
#[test]
fn tiny_scenes_are_visible() {
    let env = ConstantEnvironment::new(Vec3::ONE, ConstantSampling::Cosine);
    let (big, _) = render(
        &furnace(1.0),
        &env,
        &settings(),
        &indicatif::ProgressBar::hidden(),
    )
    .expect("renders");
    let (tiny, _) = render(
        &furnace(1e-6),
        &env,
        &settings(),
        &indicatif::ProgressBar::hidden(),
    )
    .expect("renders");
    let covered =
        |image: &polyomino::render::Image| image.pixels.iter().filter(|p| p.x < 0.9).count();
    // A sphere of radius 1 seen from 4 at 40°: the disc's half-angle is
    // asin(1/4) = 14.5°, about 0.72 of the half-field tan ratio,
    // i.e. ~π·(0.72·24)² ≈ 930 of 2304 pixels.
    let (b, t) = (covered(&big), covered(&tiny));
    assert!((800..1100).contains(&b), "scale 1 covers {b} pixels");
    assert!(
        b.abs_diff(t) <= 8,
        "scale 1 covers {b} pixels, scale 1e-6 {t}"
    );
}

/// A ground plane as large as users make "infinite" ones, up to 2e12 (whose
/// corners are at the coordinate limit, 1e12), seen from 1 unit above it, is
/// hit where it is and shaded without acne: under a sky of 1 a diffuse plane
/// of albedo 0.5 reads 0.5 over the whole lower half of the image. At 1e6
/// camera rays began to miss it (the f32 test could not tell the sign of a
/// distance of 8 to a triangle of 1e6, and rejected it), at 1e7 it was
/// invisible, and past an edge of about 4e9 its triangles were dropped.
#[test]
fn huge_ground_planes_are_hit_and_shaded() {
    let env = ConstantEnvironment::new(Vec3::ONE, ConstantSampling::Cosine);
    for size in ["1e4", "1e6", "1e8", "1e10", "2e12"] {
        let s = scene(&format!(
            "[camera]\neye = [0, 1, 0]\ntarget = [0, 0.5, -4]\nfov = 60\n[film]\nwidth = 32\nheight = 32\n\
             [environment]\nconstant = [1, 1, 1]\n[[plane]]\ncenter = [0, 0, 0]\nsize = {size}\nalbedo = [0.5, 0.5, 0.5]\n"
        ));
        assert!(s.warnings.is_empty(), "size {size}: {:?}", s.warnings);
        let (image, _) =
            render(&s, &env, &settings(), &indicatif::ProgressBar::hidden()).expect("renders");
        let bottom = &image.pixels[image.pixels.len() / 2 + 32..];
        let off = bottom.iter().filter(|p| (p.x - 0.5).abs() >= 1e-3).count();
        assert_eq!(
            off,
            0,
            "size {size}: {off} of {} ground pixels are not 0.5",
            bottom.len()
        );
    }
}
