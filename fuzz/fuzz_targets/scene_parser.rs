//! Fuzz target: scene files. Any UTF-8 text goes through
//! `SceneDesc::parse`; what parses is loaded by `Scene::from_desc` against a
//! base directory that does not exist (so probes and OBJ meshes fail with
//! their error, and the camera, film, environment, render, sphere and plane
//! validation all run). Only errors are allowed, never a panic. Spheres are
//! 65k-triangle meshes with a BVH each, so at most the first is kept: more
//! would spend the fuzzer's time building BVHs, not exploring inputs.

#![no_main]

use libfuzzer_sys::fuzz_target;
use polyomino::render::Scene;
use polyomino::render::scene::SceneDesc;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let path = Path::new("fuzz.toml");
    let Ok(mut desc) = SceneDesc::parse(text, path) else {
        return;
    };
    desc.sphere.truncate(1);
    let _ = Scene::from_desc(desc, path, Path::new("/nonexistent/polyomino-fuzz-base"));
});
