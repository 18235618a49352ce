//! Scene files and the `polyomino render` command: every committed scene
//! loads, scene errors name the offending key or file, the committed knot
//! mesh is exactly what its generator produces, and the CLI renders a scene
//! to EXR + PNG and refuses unwritable outputs before rendering.

use polyomino::render::{Environment, Scene, SceneError};
use std::path::{Path, PathBuf};
use std::process::Command;

fn scenes_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes")
}

#[test]
fn committed_scenes_load() {
    for name in ["default", "validation", "glossy", "knot"] {
        let path = scenes_dir().join(format!("{name}.toml"));
        let scene = Scene::load(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(scene.warnings.is_empty(), "{name}: {:?}", scene.warnings);
        assert!(!scene.accel.is_empty());
        assert_eq!(scene.geometry.dropped, 0, "{name}");
    }
    // The mesh scene has a real mesh of at least 50k triangles.
    let knot = Scene::load(&scenes_dir().join("knot.toml")).unwrap();
    assert!(knot.geometry.triangles.len() >= 50_000);
    // The knot's MTL material (diffuse + glossy) was read.
    assert!(
        knot.geometry
            .materials
            .iter()
            .any(|m| m.specular.x > 0.0 && m.exponent == 60.0)
    );
}

/// A scene's probe path is resolved against the scene file's directory.
#[test]
fn probe_environment_is_resolved_relative_to_the_scene() {
    let scene = Scene::load(&scenes_dir().join("default.toml")).unwrap();
    match &scene.environment {
        Environment::Probe { path, .. } => {
            assert_eq!(path, &scenes_dir().join("probes/courtyard.exr"));
        }
        other => panic!("unexpected environment {other:?}"),
    }
}

#[test]
fn committed_knot_obj_matches_its_generator() {
    let committed = std::fs::read_to_string(scenes_dir().join("meshes/knot.obj")).unwrap();
    let generated = polyomino::render::meshgen::scene_knot_obj();
    assert!(
        committed == generated,
        "scenes/meshes/knot.obj differs from `cargo run --example gen_knot` output"
    );
}

fn write_scene(dir: &Path, body: &str) -> PathBuf {
    let path = dir.join("scene.toml");
    std::fs::write(&path, body).unwrap();
    path
}

const BASE: &str = "[camera]\neye = [0, 1, 4]\ntarget = [0, 0, 0]\n[film]\nwidth = 16\nheight = 12\n[environment]\nconstant = [1, 1, 1]\n[[sphere]]\ncenter = [0, 0, 0]\nradius = 1\n";

#[test]
fn unknown_key_error_names_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let path = write_scene(dir.path(), &BASE.replace("[film]", "[film]\nwidht = 3"));
    let err = Scene::load(&path).err().expect("unknown key is refused");
    assert!(matches!(err, SceneError::Parse { .. }), "{err:?}");
    let msg = err.to_string();
    assert!(msg.contains("widht") && msg.contains("scene.toml"), "{msg}");
    // An unknown table too.
    let path = write_scene(dir.path(), &format!("{BASE}[lights]\nsun = 1\n"));
    let msg = Scene::load(&path).err().unwrap().to_string();
    assert!(msg.contains("lights"), "{msg}");
}

#[test]
fn missing_files_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let path = write_scene(
        dir.path(),
        &format!("{BASE}[[mesh]]\nobj = \"meshes/nothere.obj\"\n"),
    );
    let msg = Scene::load(&path).err().unwrap().to_string();
    assert!(
        msg.contains("nothere.obj") && msg.contains("mesh[0].obj"),
        "{msg}"
    );
    let path = write_scene(
        dir.path(),
        &BASE.replace("constant = [1, 1, 1]", "probe = \"probes/nothere.exr\""),
    );
    let msg = Scene::load(&path).err().unwrap().to_string();
    assert!(
        msg.contains("nothere.exr") && msg.contains("environment.probe"),
        "{msg}"
    );
    let msg = Scene::load(&dir.path().join("absent.toml"))
        .err()
        .unwrap()
        .to_string();
    assert!(msg.contains("absent.toml"), "{msg}");
}

#[test]
fn bad_values_are_refused_with_their_key() {
    let dir = tempfile::tempdir().unwrap();
    let path = write_scene(dir.path(), &BASE.replace("width = 16", "width = 0"));
    let msg = Scene::load(&path).err().unwrap().to_string();
    assert!(msg.contains("film.width"), "{msg}");
    let path = write_scene(dir.path(), &BASE.replace("radius = 1", "radius = -1"));
    let msg = Scene::load(&path).err().unwrap().to_string();
    assert!(msg.contains("sphere[0]"), "{msg}");
    let path = write_scene(
        dir.path(),
        &BASE.replace("target = [0, 0, 0]", "target = [0, 1, 4]"),
    );
    assert!(Scene::load(&path).is_err());
}

#[test]
fn cli_renders_exr_and_png() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write_scene(dir.path(), BASE);
    let (exr, png) = (dir.path().join("out.exr"), dir.path().join("out.png"));
    let output = Command::new(env!("CARGO_BIN_EXE_polyomino"))
        .args([
            "render",
            scene.to_str().unwrap(),
            "--spp",
            "2",
            "--sampler",
            "cosine",
            "--threads",
            "1",
            "--out",
        ])
        .arg(&exr)
        .arg("--png")
        .arg(&png)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        output.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    assert!(
        stdout.contains("rays/s") && stdout.contains("culled"),
        "{stdout}"
    );
    let png_image = image::open(&png).unwrap().to_rgb8();
    assert_eq!(png_image.dimensions(), (16, 12));
    // The corner sees the constant environment of 1: white.
    assert_eq!(png_image.get_pixel(0, 0).0, [255, 255, 255]);
    assert!(std::fs::metadata(&exr).unwrap().len() > 0);
}

#[test]
fn cli_refuses_unwritable_output_before_rendering() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write_scene(dir.path(), BASE);
    let output = Command::new(env!("CARGO_BIN_EXE_polyomino"))
        .args([
            "render",
            scene.to_str().unwrap(),
            "--sampler",
            "cosine",
            "--out",
            "/nonexistent-dir/x.exr",
        ])
        .output()
        .unwrap();
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("/nonexistent-dir"), "{stderr}");
    assert!(output.stdout.is_empty(), "nothing was rendered");
}
