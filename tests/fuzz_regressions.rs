//! Inputs from fuzzing (issue 8, `scripts/fuzz.sh`): the seed corpus the
//! fuzzers start from must load as intended (so a decoder regression shows
//! up here rather than as a silently useless fuzzing run), and every input
//! the fuzzers ever crashed on is replayed as a test (the inputs are kept in
//! fuzz/regressions/<target>/).

use glam::Vec3;
use polyomino::probe::{Probe, ProbeOptions};
use polyomino::render::Scene;
use polyomino::render::geometry::{Geometry, Transform};
use polyomino::render::scene::SceneDesc;
use polyomino::render::wavefront;
use std::path::{Path, PathBuf};

fn repo(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(path)
}

/// The pattern fuzz/examples/seed_probes.rs writes into every 4×2 seed.
fn seed_pixel(x: usize, y: usize) -> Vec3 {
    match (x, y) {
        (1, 0) => Vec3::new(1.0e3, 9.0e2, 8.0e2),
        (3, 1) => Vec3::ZERO,
        _ => Vec3::new(0.1 + 0.2 * x as f32, 0.05 + 0.3 * y as f32, 0.5),
    }
}

/// Writes the 4×2 seed pattern as an RGB f32 OpenEXR with `encoding`.
fn write_seed_exr(path: &Path, encoding: exr::prelude::Encoding) {
    use exr::prelude::*;
    let channels = SpecificChannels::rgb(|Vec2(x, y): Vec2<usize>| {
        let p = seed_pixel(x, y);
        (p.x, p.y, p.z)
    });
    Image::from_encoded_channels((4, 2), encoding, channels)
        .write()
        .to_file(path)
        .unwrap();
}

#[test]
fn probe_seeds_load_with_the_pattern_they_were_written_with() {
    let dir = repo("fuzz/seeds/probe_loader");
    let mut seen = 0;
    for entry in std::fs::read_dir(&dir).expect("fuzz/seeds/probe_loader exists") {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let probe = Probe::load(&path, ProbeOptions::new())
            .unwrap_or_else(|e| panic!("seed {name} does not load: {e}"));
        // seed-window.exr: a 3×2 data window at (2, 1) of an 8×4 display
        // window whose origin is (1, 0); the rest is black.
        let window = name == "seed-window.exr";
        let size = if window { (8, 4) } else { (4, 2) };
        assert_eq!((probe.width(), probe.height()), size, "{name}");
        if window {
            assert_eq!(probe.uncovered_pixels(), 8 * 4 - 3 * 2, "{name}");
        }
        // B44 is lossy on halves: the black pixel may come back slightly
        // negative, which the loader clamps and counts.
        let lossy = name.contains("f16-b44");
        assert!(probe.bad_pixels() <= usize::from(lossy), "{name}");
        // Tolerances of the storage: RGBE keeps 8 mantissa bits, f16 11,
        // PXR24 15; B44 quantises a 4×4 block of halves to its range (f32
        // channels it leaves alone).
        let tolerance = if name.ends_with(".hdr") {
            1.0 / 64.0
        } else if lossy {
            1.0 / 16.0
        } else if name.contains("f16") {
            1.0 / 1024.0
        } else if name.contains("pxr24") {
            1.0 / 16384.0
        } else {
            1e-6
        };
        for y in 0..size.1 {
            for x in 0..size.0 {
                let mut want = if window {
                    let (dx, dy) = (x as i32 + 1 - 2, y as i32 - 1);
                    if (0..3).contains(&dx) && (0..2).contains(&dy) {
                        seed_pixel(dx as usize, dy as usize)
                    } else {
                        Vec3::ZERO
                    }
                } else {
                    seed_pixel(x, y)
                };
                if name == "seed-y.exr" {
                    want = Vec3::splat(want.y);
                }
                let got = probe.pixel(x, y);
                let err = (got - want).abs().max_element();
                assert!(
                    err <= tolerance * want.max_element().max(1.0),
                    "{name} ({x},{y}): {got} instead of {want}"
                );
            }
        }
        seen += 1;
    }
    assert!(seen >= 16, "only {seen} seeds in {}", dir.display());
}

#[test]
fn scene_seeds_parse_and_fail_only_on_their_missing_files() {
    let mut seen = 0;
    for entry in std::fs::read_dir(repo("scenes")).expect("scenes/ exists") {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("toml") {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        let desc = SceneDesc::parse(&text, &path)
            .unwrap_or_else(|e| panic!("{} does not parse: {e}", path.display()));
        let needs_files = desc.environment.probe.is_some() || !desc.mesh.is_empty();
        // What the scene-parser target does with every input that parses:
        // load it against a base directory that does not exist.
        let result = Scene::from_desc(desc, &path, Path::new("/nonexistent/polyomino-fuzz-base"));
        match result {
            Ok(_) => assert!(!needs_files, "{} loaded without its files", path.display()),
            Err(e) => {
                assert!(needs_files, "{}: {e}", path.display());
                assert!(
                    e.to_string().contains("nonexistent"),
                    "{}: {e}",
                    path.display()
                );
            }
        }
        seen += 1;
    }
    assert!(seen >= 3, "only {seen} scenes");
}

/// Found by the probe_loader fuzzer: a one-level tiled EXR (4×2, 64×64
/// tiles) whose only chunk claims mip level (8, 0). exr 1.74 does not filter
/// it and trips its own `debug_assert` ("line should have been filtered");
/// a build without debug assertions writes the tile into level 0. Loading
/// must fail cleanly, naming the file.
#[test]
fn exr_tile_of_a_level_the_image_does_not_have_is_an_error() {
    let path = repo("fuzz/regressions/probe_loader/exr-tile-outside-image.exr");
    match Probe::load(&path, ProbeOptions::new()) {
        Ok(p) => panic!(
            "loaded a {}×{} probe from a corrupt file",
            p.width(),
            p.height()
        ),
        Err(e) => {
            let msg = e.to_string();
            assert!(msg.contains("exr-tile-outside-image.exr"), "{msg}");
        }
    }
}

/// The tile check above must not refuse good tiled files: a 4×2 probe in
/// 2×2 tiles loads with its pattern.
#[test]
fn a_valid_tiled_exr_still_loads() {
    use exr::prelude::*;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("tiled.exr");
    let encoding = Encoding {
        blocks: Blocks::Tiles(Vec2(2, 2)),
        ..Encoding::FAST_LOSSLESS
    };
    write_seed_exr(&path, encoding);
    let probe = Probe::load(&path, ProbeOptions::new()).expect("a good tiled EXR loads");
    for y in 0..2 {
        for x in 0..4 {
            assert_eq!(probe.pixel(x, y), seed_pixel(x, y), "({x},{y})");
        }
    }
}

/// Found by the probe_loader fuzzer (a timeout): a 510-byte tiled EXR whose
/// display window claims 5×33554431 pixels around a 4×2 data window. Within
/// the loader's limit it is a valid, mostly black probe (11 s and 3.7 GB to
/// load); under a caller's lower `max_pixels`, as the fuzzer now sets, it is
/// refused from its header, naming the window and the limit.
#[test]
fn exr_display_window_past_a_callers_limit_is_refused_from_the_header() {
    let path = repo("fuzz/regressions/probe_loader/exr-huge-display-window.exr");
    let err = Probe::load(&path, ProbeOptions::new().max_pixels(1 << 20)).unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("exr-huge-display-window.exr")
            && msg.contains("display window")
            && msg.contains("5×33554431")
            && msg.contains(&(1usize << 20).to_string()),
        "{msg}"
    );
}

/// Found by the probe_loader fuzzer (out of memory): a 491-byte tiled EXR
/// of a few pixels whose tiles claim 128×16777216 pixels and whose one
/// chunk claims 2023489609 bytes. exr fills a buffer of the claimed size,
/// capped only by the tile's, before reading it: 2 GB. Every chunk's claim
/// is now checked against the bytes the file has left, before exr reads.
#[test]
fn exr_chunk_claiming_more_than_its_file_holds_is_refused_before_reading() {
    let path = repo("fuzz/regressions/probe_loader/exr-huge-tile.exr");
    let msg = Probe::load(&path, ProbeOptions::new())
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("exr-huge-tile.exr") && msg.contains("claims 2023489609 bytes"),
        "{msg}"
    );
}

/// The same for scan lines (a review found the tile-size check it replaced
/// let them through): one ZIP16 block of a 4096×1 image may hold 16 rows,
/// so exr's cap is 16 × 4096 × 12 bytes, and a chunk claiming 2^31 − 1
/// bytes of a file of a few kB is refused naming its claim.
#[test]
fn exr_scan_line_chunk_claiming_more_than_its_file_holds_is_refused() {
    use exr::prelude::*;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("wide.exr");
    let encoding = Encoding {
        compression: Compression::ZIP16,
        blocks: Blocks::ScanLines,
        line_order: LineOrder::Increasing,
    };
    let channels = SpecificChannels::rgb(|Vec2(x, _): Vec2<usize>| (x as f32, 0.5f32, 0.25f32));
    Image::from_encoded_channels((4096, 1), encoding, channels)
        .write()
        .to_file(&path)
        .unwrap();
    Probe::load(&path, ProbeOptions::new()).expect("as written, it loads");
    // One chunk in one part: the offset table's one entry points just past
    // itself, and the chunk is its row y (i32) and its size (i32).
    let mut bytes = std::fs::read(&path).unwrap();
    let entry = (8..bytes.len() - 8)
        .find(|&p| u64::from_le_bytes(bytes[p..p + 8].try_into().unwrap()) == p as u64 + 8)
        .expect("the offset table");
    let size_at = entry + 8 + 4;
    bytes[size_at..size_at + 4].copy_from_slice(&i32::MAX.to_le_bytes());
    std::fs::write(&path, &bytes).unwrap();
    let msg = Probe::load(&path, ProbeOptions::new())
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("wide.exr") && msg.contains("claims 2147483647 bytes"),
        "{msg}"
    );
}

/// The chunk check reads the offset tables and every chunk's header itself:
/// files whose chunks are laid out otherwise than one level of small tiles
/// must still load, with their pixels: mip- and rip-mapped tiles (several
/// levels; the largest is read), and a tile far larger than its image
/// (valid OpenEXR, which the tile-size check this replaced refused).
#[test]
fn tiled_exrs_with_levels_or_large_tiles_still_load() {
    use exr::image::RipMaps;
    use exr::math::RoundingMode;
    use exr::prelude::*;
    let (w, h) = (8usize, 4usize);
    // Level 0 holds the seed pattern (channel c of B, G, R), smaller levels 0.5.
    let level = |c: usize, (lw, lh): (usize, usize)| {
        FlatSamples::F32(
            (0..lw * lh)
                .map(|k| {
                    if (lw, lh) == (w, h) {
                        let p = seed_pixel((k % w) % 4, (k / w) % 2);
                        [p.z, p.y, p.x][c]
                    } else {
                        0.5
                    }
                })
                .collect(),
        )
    };
    let mip: Vec<(usize, usize)> = (0..4).map(|l| ((w >> l).max(1), (h >> l).max(1))).collect();
    let rip: Vec<(usize, usize)> = (0..3)
        .flat_map(|ly| (0..4).map(move |lx| ((w >> lx).max(1), (h >> ly).max(1))))
        .collect();
    let dir = tempfile::tempdir().unwrap();
    for (name, tile) in [("mip.exr", 2), ("rip.exr", 2), ("big-tile.exr", 2048)] {
        let path = dir.path().join(name);
        let channels = ["B", "G", "R"]
            .iter()
            .enumerate()
            .map(|(c, n)| {
                let samples = match name {
                    "mip.exr" => Levels::Mip {
                        rounding_mode: RoundingMode::Down,
                        level_data: mip.iter().map(|&size| level(c, size)).collect(),
                    },
                    "rip.exr" => Levels::Rip {
                        rounding_mode: RoundingMode::Down,
                        level_data: RipMaps {
                            map_data: rip.iter().map(|&size| level(c, size)).collect(),
                            level_count: Vec2(4, 3),
                        },
                    },
                    _ => Levels::Singular(level(c, (w, h))),
                };
                AnyChannel::new(*n, samples)
            })
            .collect();
        let encoding = Encoding {
            blocks: Blocks::Tiles(Vec2(tile, tile)),
            ..Encoding::FAST_LOSSLESS
        };
        let layer = Layer::new(
            (w, h),
            LayerAttributes::named("probe"),
            encoding,
            AnyChannels::sort(channels),
        );
        Image::from_layer(layer).write().to_file(&path).unwrap();
        let probe = Probe::load(&path, ProbeOptions::new())
            .unwrap_or_else(|e| panic!("{name} does not load: {e}"));
        assert_eq!((probe.width(), probe.height()), (w, h), "{name}");
        for y in 0..h {
            for x in 0..w {
                assert_eq!(
                    probe.pixel(x, y),
                    seed_pixel(x % 4, y % 2),
                    "{name} ({x},{y})"
                );
            }
        }
    }
}

/// A header whose blocks need a longer offset table than the whole file (a
/// 16384² data window in 1×1 tiles, 2^28 chunks, in a file of a few hundred
/// bytes) is refused as truncated before any per-chunk table is built (the
/// tile check's set of the header's tiles would have taken gigabytes).
#[test]
fn exr_claiming_more_chunks_than_its_file_can_hold_is_refused() {
    use exr::prelude::*;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("chunks.exr");
    let encoding = Encoding {
        blocks: Blocks::Tiles(Vec2(1, 1)),
        ..Encoding::UNCOMPRESSED
    };
    write_seed_exr(&path, encoding);
    // As written, it loads.
    Probe::load(&path, ProbeOptions::new()).unwrap();
    // The data window's maximum corner, patched to (16383, 16383).
    let mut bytes = std::fs::read(&path).unwrap();
    let key = b"dataWindow\0box2i\0\x10\0\0\0";
    let at = bytes
        .windows(key.len())
        .position(|w| w == key)
        .expect("a dataWindow attribute")
        + key.len();
    for corner in [at + 8, at + 12] {
        bytes[corner..corner + 4].copy_from_slice(&16383i32.to_le_bytes());
    }
    std::fs::write(&path, &bytes).unwrap();
    let msg = Probe::load(&path, ProbeOptions::new())
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("chunks.exr") && msg.contains("268435456 chunks"),
        "{msg}"
    );
}

/// An OBJ face index far past the texture coordinates it may refer to
/// (`f 1/-16666666607`): tobj multiplied it out of range, a panic where
/// overflow is checked (debug builds, the fuzzer) and a wrapped index
/// elsewhere. It is refused with its line; the mesh seeds still load.
#[test]
fn obj_face_index_past_its_elements_is_an_error_naming_the_line() {
    let data = std::fs::read(repo(
        "fuzz/regressions/mesh_loader/obj-face-index-overflow.bin",
    ))
    .unwrap();
    let (obj, mtl) = data.split_at(data.iter().position(|&b| b == 0).unwrap_or(data.len()));
    let mtl = mtl.get(1..).unwrap_or_default().to_vec();
    let err = wavefront::parse_obj(obj, |_| Ok(mtl.clone())).unwrap_err();
    assert!(err.starts_with("line 12: index -16666666607 "), "{err}");
    for seed in ["quad.obj", "mixed.obj"] {
        let data = std::fs::read(repo(&format!("fuzz/seeds/mesh_loader/{seed}"))).unwrap();
        let (obj, mtl) = data.split_at(data.iter().position(|&b| b == 0).unwrap_or(data.len()));
        let mtl = mtl.get(1..).unwrap_or_default().to_vec();
        let file = wavefront::parse_obj(obj, |_| Ok(mtl.clone())).unwrap();
        let report =
            Geometry::default().add_obj_file(file, Path::new(seed), &Transform::IDENTITY, None);
        assert!(report.triangles >= 2, "{seed}: {report:?}");
    }
}
