//! The `polyomino` command line: one file per subcommand.

pub mod compare;
pub mod optimize;
pub mod render;
pub mod sample;
pub mod spectrum;
pub mod tiling;
pub mod zoneplate;

use anyhow::Context as _;
use std::path::{Path, PathBuf};

/// Most worker threads `--threads` accepts in `render` and `compare` (rayon
/// would try to start any number, and a typo such as 100000 would exhaust
/// the process's limits).
const MAX_THREADS: i64 = 1024;

/// Writes `image` to `path` as a PNG, atomically (a temporary file renamed
/// into place).
pub(crate) fn write_png<P, C>(path: &Path, image: &image::ImageBuffer<P, C>) -> anyhow::Result<()>
where
    P: image::PixelWithColorType,
    [P::Subpixel]: image::EncodableLayout,
    C: std::ops::Deref<Target = [P::Subpixel]>,
{
    // Encoded in memory and written with every error checked (see
    // `film::write_png_rgb8`: the image crate's file writer drops the error
    // of its last bytes).
    let mut png = std::io::Cursor::new(Vec::new());
    image
        .write_to(&mut png, image::ImageFormat::Png)
        .with_context(|| format!("encoding {}", path.display()))?;
    polyomino::render::film::write_bytes_atomically(path, png.get_ref())
        .with_context(|| format!("writing {}", path.display()))
}

/// Writes `text` to `path`, atomically (CSV tables, SVG figures).
pub(crate) fn write_text(path: &Path, text: &str) -> anyhow::Result<()> {
    polyomino::render::film::write_bytes_atomically(path, text.as_bytes())
        .with_context(|| format!("writing {}", path.display()))
}

/// Parses an OpenEXR output path (`--out`).
pub(crate) fn exr_path(s: &str) -> Result<PathBuf, String> {
    output_path(s, "exr", "OpenEXR")
}

/// Parses a PNG output path (`--png`).
pub(crate) fn png_path(s: &str) -> Result<PathBuf, String> {
    output_path(s, "png", "PNG")
}

/// An output path whose extension, if it has one, is `ext`: the writers
/// choose the format by the flag, not by the name, so `--out x.png` would
/// put EXR bytes into a file that every viewer opens as a PNG.
fn output_path(s: &str, ext: &str, format: &str) -> Result<PathBuf, String> {
    let path = PathBuf::from(s);
    match path.extension().and_then(|e| e.to_str()) {
        Some(e) if !e.eq_ignore_ascii_case(ext) => Err(format!(
            "this flag writes {format}: give a name ending in .{ext} (or without an extension), not .{e}"
        )),
        _ => Ok(path),
    }
}

/// `spectrum --realisations` and `zoneplate --seeds`: 1 to
/// [`polyomino::analysis::MAX_REALISATIONS`] (more would ask for memory and
/// time that no run has).
pub fn realisation_count(text: &str) -> Result<usize, String> {
    count_in::<1, { polyomino::analysis::MAX_REALISATIONS }>(text)
}

/// A count flag that must lie in `LO..=HI`, checked by clap, so that a value
/// outside it is a usage error (exit 2) like any other malformed flag.
pub fn count_in<const LO: usize, const HI: usize>(text: &str) -> Result<usize, String> {
    let n: usize = text.parse().map_err(|e| format!("{e}"))?;
    if (LO..=HI).contains(&n) {
        Ok(n)
    } else {
        Err(format!("{n} is not in {LO}..={HI}"))
    }
}
