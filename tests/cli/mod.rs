//! Helpers for the tests that drive the `polyomino` binary: running it,
//! and the error contract of issue 8 (exit code 1 and one
//! `polyomino: error:` line for a bad input, 2 for a usage error, never 101).
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub fn polyomino(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_polyomino"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the polyomino binary runs")
}

pub fn stderr_of(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Exit code 1 and exactly one `polyomino: error:` line that contains every
/// one of `needles` (warnings may precede it).
pub fn assert_bad_input(out: &Output, needles: &[&str]) {
    let err = stderr_of(out);
    assert_ne!(out.status.code(), Some(101), "panicked:\n{err}");
    assert_eq!(out.status.code(), Some(1), "stderr:\n{err}");
    let errors: Vec<&str> = err
        .lines()
        .filter(|l| l.starts_with("polyomino: error:"))
        .collect();
    assert_eq!(errors.len(), 1, "want one error line, got:\n{err}");
    let other: Vec<&str> = err
        .lines()
        .filter(|l| !l.starts_with("polyomino: error:") && !l.starts_with("polyomino: warning:"))
        .collect();
    assert!(other.is_empty(), "stray stderr lines:\n{err}");
    for needle in needles {
        assert!(
            errors[0].contains(needle),
            "error line lacks {needle:?}: {}",
            errors[0]
        );
    }
}

/// Exit code 2 (clap usage error) and a message mentioning `needle`.
pub fn assert_usage_error(out: &Output, needle: &str) {
    let err = stderr_of(out);
    assert_ne!(out.status.code(), Some(101), "panicked:\n{err}");
    assert_eq!(out.status.code(), Some(2), "stderr:\n{err}");
    assert!(err.contains(needle), "usage error lacks {needle:?}:\n{err}");
}

pub fn committed_probe(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes/probes")
        .join(name)
}

/// A small, valid lat-long EXR (a bright spot on a dim sky).
pub fn write_small_exr(path: &Path) {
    exr::prelude::write_rgb_file(path, 32, 16, |x, y| {
        let v = if (x, y) == (5, 4) { 100.0f32 } else { 0.5 };
        (v, v * 0.8, v * 0.6)
    })
    .expect("write test EXR");
}

pub const SCENE_HEAD: &str =
    "[camera]\neye = [0, 1, 4]\ntarget = [0, 0, 0]\n[film]\nwidth = 8\nheight = 8\n";

pub fn write(dir: &Path, name: &str, text: &[u8]) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).expect("write test file");
    path
}

/// Runs the binary under a 2 GiB address-space limit (through `sh -c ulimit`),
/// so that a runaway allocation fails fast instead of exhausting the machine.
pub fn polyomino_limited(dir: &Path, args: &[&str]) -> Output {
    Command::new("sh")
        .arg("-c")
        .arg("ulimit -v 2097152; exec \"$0\" \"$@\"")
        .arg(env!("CARGO_BIN_EXE_polyomino"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("sh runs")
}

/// Where the header bytes following `key` (an attribute's name and type,
/// and as much more as the caller gives) start in an EXR file's `bytes`.
fn after_header_key(bytes: &[u8], key: &[u8]) -> usize {
    bytes
        .windows(key.len())
        .position(|win| win == key)
        .unwrap_or_else(|| panic!("attribute {:?} present", String::from_utf8_lossy(key)))
        + key.len()
}

/// Rewrites the `dataWindow` and `displayWindow` of an EXR to `w`×`h`.
pub fn patch_exr_size(bytes: &mut [u8], w: i32, h: i32) {
    for key in [&b"dataWindow\0box2i\0"[..], &b"displayWindow\0box2i\0"[..]] {
        // Past the attribute's 4-byte size.
        let at = after_header_key(bytes, key) + 4;
        for (k, v) in [0i32, 0, w - 1, h - 1].into_iter().enumerate() {
            bytes[at + 4 * k..at + 4 * k + 4].copy_from_slice(&v.to_le_bytes());
        }
    }
}

/// Writes a 64×32 RGB EXR compressed with ZIP16 (compression 3), then sets
/// its header's compression byte to `code`: 10 and 11 are OpenEXR 3.4's
/// HTJ2K, which exr reads in the header but cannot decompress. The chunks
/// are smaller than their raw pixels, so a reader must decompress them (a
/// chunk as large as its raw pixels is stored raw whatever the compression,
/// and would load).
pub fn write_exr_claiming_compression(path: &Path, code: u8) {
    use exr::prelude::*;
    let (w, h) = (64usize, 32usize);
    let ramp = |scale: f32| FlatSamples::F32((0..w * h).map(|k| scale * (k / w) as f32).collect());
    let channels = [("B", 0.25), ("G", 0.5), ("R", 1.0)]
        .map(|(name, scale)| AnyChannel::new(name, ramp(scale)));
    let layer = Layer::new(
        (w, h),
        LayerAttributes::named("probe"),
        Encoding {
            compression: Compression::ZIP16,
            ..Encoding::default()
        },
        AnyChannels::sort(channels.into_iter().collect()),
    );
    Image::from_layer(layer).write().to_file(path).unwrap();
    let mut bytes = std::fs::read(path).unwrap();
    assert!(
        bytes.len() < w * h * 12 / 2,
        "compressed: {} bytes",
        bytes.len()
    );
    // The compression attribute's name, type and size (1 byte), then its value.
    let at = after_header_key(&bytes, b"compression\0compression\0\x01\0\0\0");
    assert_eq!(bytes[at], 3, "ZIP16 is compression 3");
    bytes[at] = code;
    std::fs::write(path, &bytes).unwrap();
}
