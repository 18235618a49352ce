//! Stress tests of hostile meshes (issue 8): an empty OBJ, degenerate-only
//! triangles, NaN/Inf vertices, out-of-range face indices and a missing MTL,
//! each in a scene file written to a tempdir and loaded with
//! `render::Scene::load`; each scene is rendered at 16×16, 1 spp, and the image
//! must be finite. A last test renders a scene lit by a hostile probe.

use indicatif::ProgressBar;
use polyomino::render::environment::build_sampler;
use polyomino::render::material::Material;
use polyomino::render::{RenderSettings, Scene, SceneError, render};
use std::path::{Path, PathBuf};

const GOOD_TRIANGLE: &str = "v -1 0 -1\nv 1 0 -1\nv 0 1 0\nf 1 2 3\n";

/// Writes `mesh.obj` with `obj` and a scene using it (over a ground plane,
/// lit by a constant sky) into `dir`; returns the scene path.
fn write_scene(dir: &Path, obj: &str, plane: bool) -> PathBuf {
    std::fs::write(dir.join("mesh.obj"), obj).unwrap();
    let mut text = String::from(
        "[camera]\neye = [0, 1, 4]\ntarget = [0, 0.3, 0]\n[film]\nwidth = 16\nheight = 16\n\
         [environment]\nconstant = [1, 0.9, 0.8]\n[render]\nspp = 1\nmax_depth = 3\n\
         [[mesh]]\nobj = \"mesh.obj\"\n",
    );
    if plane {
        text.push_str("[[plane]]\ncenter = [0, -0.5, 0]\nsize = 10\n");
    }
    let path = dir.join("scene.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// Renders `scene` with a few samplers and checks every pixel is finite and
/// non-negative.
fn render_finite(scene: &Scene) {
    for name in ["independent", "polyomino", "uniform"] {
        let env = build_sampler(&scene.environment, name).unwrap();
        let settings = RenderSettings {
            spp: 1,
            max_depth: 3,
            env_samples: 4,
            ..RenderSettings::default()
        };
        let (image, stats) = render(scene, env.as_ref(), &settings, &ProgressBar::hidden())
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(stats.samples, 16 * 16, "{name}");
        for y in 0..16 {
            for x in 0..16 {
                let p = image.get(x, y);
                assert!(
                    p.is_finite() && p.min_element() >= 0.0,
                    "{name}: pixel ({x}, {y}) = {p}"
                );
            }
        }
        assert_eq!(stats.nonfinite_samples, 0, "{name}");
    }
}

fn load(obj: &str, plane: bool) -> (tempfile::TempDir, Result<Scene, SceneError>) {
    let dir = tempfile::tempdir().unwrap();
    let path = write_scene(dir.path(), obj, plane);
    let scene = Scene::load(&path);
    (dir, scene)
}

#[test]
fn empty_obj_loads_with_no_triangles() {
    for (obj, plane) in [("", true), ("", false), ("# only a comment\n", true)] {
        let (_dir, scene) = load(obj, plane);
        let scene = scene.unwrap();
        assert_eq!(scene.geometry.dropped, 0);
        if !plane {
            assert!(scene.geometry.triangles.is_empty());
        }
        render_finite(&scene);
    }
}

#[test]
fn degenerate_only_triangles_are_dropped_with_a_warning() {
    let obj = "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 0 0 0\n\
               f 1 2 3\nf 1 1 2\nf 1 4 2\nf 2 2 2\n";
    let (_dir, scene) = load(obj, false);
    let scene = scene.unwrap();
    assert!(scene.geometry.triangles.is_empty());
    assert_eq!(scene.geometry.dropped, 4);
    assert!(
        scene
            .warnings
            .iter()
            .any(|w| w.contains("mesh.obj") && w.contains("4")),
        "{:?}",
        scene.warnings
    );
    render_finite(&scene);
}

#[test]
fn non_finite_vertices_are_dropped() {
    let obj = format!(
        "v nan 0 0\nv 1 0 0\nv 0 1 0\nv inf 0 0\nv 0 -inf 1\n\
         f 1 2 3\nf 4 2 3\nf 2 3 5\n{}",
        GOOD_TRIANGLE.replace("f 1 2 3", "f 6 7 8")
    );
    let (_dir, scene) = load(&obj, true);
    let scene = scene.unwrap();
    assert_eq!(scene.geometry.dropped, 3);
    assert!(
        scene
            .geometry
            .triangles
            .iter()
            .all(|t| { [t.v0, t.v1, t.v2].iter().all(|v| v.is_finite()) })
    );
    render_finite(&scene);
}

#[test]
fn huge_vertices_do_not_poison_the_render() {
    // Finite but enormous coordinates: the triangle survives or is dropped,
    // but the image must stay finite.
    let obj = "v -3e38 0 -3e38\nv 3e38 0 -3e38\nv 0 3e38 0\nf 1 2 3\n";
    let (_dir, scene) = load(obj, true);
    render_finite(&scene.unwrap());
}

#[test]
fn out_of_range_indices_are_refused_naming_the_file() {
    for (obj, cause) in [
        (
            format!("{GOOD_TRIANGLE}f 1 2 99\n"),
            "index 99 refers to no vertex (3 in the file)",
        ),
        (
            format!("{GOOD_TRIANGLE}f 1 2 -99\n"),
            "index -99 refers to no vertex (3 before it)",
        ),
        (
            format!("{GOOD_TRIANGLE}f 0 1 2\n"),
            "index 0 refers to no vertex (indices start at 1)",
        ),
    ] {
        let (_dir, scene) = load(&obj, true);
        // The whole file is refused; the error names it, the line and the cause.
        let msg = scene.err().expect("out-of-range index refused").to_string();
        let line = format!("line {}: {cause}", GOOD_TRIANGLE.lines().count() + 1);
        assert!(
            msg.contains("mesh.obj") && msg.contains("mesh[0].obj") && msg.contains(&line),
            "{msg}"
        );
    }
}

#[test]
fn missing_mtl_warns_and_uses_the_default_material() {
    let obj = format!("mtllib gone.mtl\nusemtl red\n{GOOD_TRIANGLE}");
    let (_dir, scene) = load(&obj, true);
    let scene = scene.unwrap();
    assert!(
        scene
            .warnings
            .iter()
            .any(|w| w.contains("mesh.obj") && w.contains("MTL")),
        "{:?}",
        scene.warnings
    );
    // Meshes load before planes, so the OBJ's one triangle is triangle 0.
    let g = &scene.geometry;
    assert_eq!(g.dropped, 0);
    let material = g.materials[g.shading[0].material as usize];
    assert_eq!(material, Material::DEFAULT_GREY);
    render_finite(&scene);
}

#[test]
fn garbage_obj_is_refused_naming_the_file() {
    let bytes: Vec<u8> = (0..2048u32)
        .map(|i| (i.wrapping_mul(2654435761) >> 13) as u8)
        .collect();
    let dir = tempfile::tempdir().unwrap();
    let path = write_scene(dir.path(), "", true);
    std::fs::write(dir.path().join("mesh.obj"), bytes).unwrap();
    // Not UTF-8: tobj refuses it, and the error names the file.
    let err = Scene::load(&path).err().expect("garbage OBJ refused");
    assert!(err.to_string().contains("mesh.obj"), "{err}");
}

/// A scene lit by a hostile probe (one 1e30 pixel, NaN and negative pixels)
/// must still render finite pixels with every sampler.
#[test]
fn hostile_probe_renders_finite() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    exr::prelude::write_rgb_file(d.join("hot.exr"), 32, 16, |x, y| match (x, y) {
        (5, 3) => (1e30f32, 1e30, 1e30),
        (6, 3) => (f32::NAN, 1.0, 1.0),
        (7, 3) => (-4.0, 1.0, f32::INFINITY),
        _ => (1e-30, 0.0, 1e-30),
    })
    .unwrap();
    std::fs::write(d.join("mesh.obj"), GOOD_TRIANGLE).unwrap();
    let text = "[camera]\neye = [0, 1, 4]\ntarget = [0, 0.3, 0]\n[film]\nwidth = 16\nheight = 16\n\
                [environment]\nprobe = \"hot.exr\"\n[[mesh]]\nobj = \"mesh.obj\"\n\
                [[plane]]\ncenter = [0, -0.5, 0]\nsize = 10\nspecular = [0.5, 0.5, 0.5]\nexponent = 50\n";
    std::fs::write(d.join("scene.toml"), text).unwrap();
    let scene = Scene::load(&d.join("scene.toml")).unwrap();
    for name in ["independent", "polyomino", "jitter", "sobol"] {
        let env = build_sampler(&scene.environment, name).unwrap();
        let settings = RenderSettings {
            spp: 1,
            max_depth: 3,
            env_samples: 4,
            ..RenderSettings::default()
        };
        let (image, _) = render(&scene, env.as_ref(), &settings, &ProgressBar::hidden())
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        for y in 0..16 {
            for x in 0..16 {
                let p = image.get(x, y);
                assert!(
                    p.is_finite() && p.min_element() >= 0.0,
                    "{name}: pixel ({x}, {y}) = {p}"
                );
            }
        }
    }
}
