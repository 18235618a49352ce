//! Fuzz target: probe files. The loader reads from a path (it picks the
//! decoder by magic bytes, then the exr or image crate reads the file), so
//! each input is written to one file in a per-process temporary directory
//! and loaded with `Probe::load`. Only errors are allowed, never a panic, an
//! abort or an allocation beyond libFuzzer's limit. Probes are limited to
//! 2^20 pixels (`ProbeOptions::max_pixels`): at the loader's own limit of
//! 2^28 a few hundred bytes of header legitimately claim gigabytes of
//! black display window, and the fuzzer would spend its time allocating.

#![no_main]

use libfuzzer_sys::fuzz_target;
use polyomino::probe::{Probe, ProbeOptions};
use std::path::PathBuf;
use std::sync::OnceLock;

/// The file each input is written to (the directory is left behind in the
/// system temporary directory when the fuzzer exits).
fn input_path() -> &'static PathBuf {
    static PATH: OnceLock<PathBuf> = OnceLock::new();
    PATH.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("polyomino-fuzz-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temporary directory");
        dir.join("probe")
    })
}

fuzz_target!(|data: &[u8]| {
    let path = input_path();
    std::fs::write(path, data).expect("writing the input file");
    if let Ok(probe) = Probe::load(path, ProbeOptions::new().max_pixels(1 << 20)) {
        // What loads must be usable: finite, non-negative luminance.
        let total = probe.integral_luminance();
        assert!(total.is_finite() && total >= 0.0, "integral {total}");
    }
});
