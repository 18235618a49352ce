//! Fuzz target: OBJ meshes with their MTL materials. An input is an OBJ and
//! an MTL separated by the first NUL byte (without one, all of it is the
//! OBJ); `wavefront::parse_obj` reads the OBJ, and every `mtllib` it names
//! gets the MTL part. What parses is added to a `Geometry`, so the
//! materials' conversion and the triangles' transform and checks run too.
//! Only errors and warnings are allowed, never a panic.

#![no_main]

use libfuzzer_sys::fuzz_target;
use polyomino::render::geometry::{Geometry, Transform};
use polyomino::render::wavefront;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let (obj, mtl) = match data.iter().position(|&b| b == 0) {
        Some(at) => (&data[..at], &data[at + 1..]),
        None => (data, &[][..]),
    };
    let Ok(file) = wavefront::parse_obj(obj, |_| Ok(mtl.to_vec())) else {
        return;
    };
    let mut geometry = Geometry::default();
    let _ = geometry.add_obj_file(file, Path::new("fuzz.obj"), &Transform::IDENTITY, None);
});
