//! Decoding probe files into raw linear RGB: OpenEXR through the `exr` crate
//! (every compression it decodes — PIZ, ZIP, RLE, PXR24, B44, DWAA/DWAB…;
//! half, float or uint samples; RGB, RGBA or luminance-only `Y`) and Radiance
//! `.hdr` through the `image` crate. The format is chosen by the file's magic
//! bytes, not its extension. An EXR's colour comes from one layer of one
//! part, and its pixels are placed in its display window, the lat-long
//! frame. No clamping happens here; see [`super::Probe`].

use super::ProbeError;
use super::exr_structure;
use std::io::Read;
use std::path::Path;

/// Raw decoded pixels, row-major from the top row, before clamping.
pub(crate) struct RawImage {
    pub width: usize,
    pub height: usize,
    pub rgb: Vec<[f32; 3]>,
    /// Pixels of an OpenEXR display window without data (black).
    pub uncovered: usize,
}

const EXR_MAGIC: [u8; 4] = [0x76, 0x2f, 0x31, 0x01];

/// Decodes `path`, picking the decoder by magic bytes; a header claiming
/// more than `max_pixels` pixels is refused before anything is allocated.
pub(crate) fn load_raw(path: &Path, max_pixels: usize) -> Result<RawImage, ProbeError> {
    let mut head = [0u8; 4];
    let mut file = std::fs::File::open(path).map_err(|source| ProbeError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    // The file is opened again to decode it (and an EXR's structure is
    // read first): a pipe's first bytes would be gone, a device's read
    // without end.
    let kind = file.metadata().map_err(|source| ProbeError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    if !kind.is_file() {
        return Err(ProbeError::UnsupportedFormat {
            path: path.to_path_buf(),
            reason: if kind.is_dir() {
                "a directory, not a regular file".into()
            } else {
                "not a regular file (a pipe or a device): a probe is read more than once".into()
            },
        });
    }
    let got = read_up_to(&mut file, &mut head).map_err(|source| ProbeError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    drop(file);
    if got == 4 && head == EXR_MAGIC {
        load_exr(path, max_pixels)
    } else if got >= 2 && &head[..2] == b"#?" {
        load_hdr(path, max_pixels)
    } else {
        Err(ProbeError::UnsupportedFormat {
            path: path.to_path_buf(),
            reason: "neither OpenEXR nor Radiance HDR (unknown magic bytes)".into(),
        })
    }
}

fn read_up_to(reader: &mut impl Read, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut filled = 0;
    while filled < buf.len() {
        match reader.read(&mut buf[filled..])? {
            0 => break,
            n => filled += n,
        }
    }
    Ok(filled)
}

/// The largest probe accepted, in pixels (16384 × 16384): a header claiming
/// more is refused before anything is allocated for it. A caller may set a
/// lower limit ([`crate::probe::ProbeOptions::max_pixels`]).
pub const MAX_PROBE_PIXELS: usize = 1 << 28;

/// The longest side accepted, in pixels (131072, a 2:1 probe of 131072 ×
/// 65536 would be past [`MAX_PROBE_PIXELS`] anyway): the importance build
/// keeps a table per pixel row and per column, so a probe one pixel wide
/// and 2^26 tall (within the pixel limit) took 9 GB; a header claiming a
/// longer side is refused before anything is allocated.
pub const MAX_PROBE_SIDE: usize = 1 << 17;

fn load_exr(path: &Path, max_pixels: usize) -> Result<RawImage, ProbeError> {
    use exr::prelude::*;
    // The decoder allocates every channel at the header's size up front, so a
    // corrupt or hostile header would abort the process; read it first.
    let meta =
        exr::meta::MetaData::read_from_file(path, false).map_err(|source| ProbeError::Exr {
            path: path.to_path_buf(),
            source,
        })?;
    exr_structure::check(path, &meta, max_pixels)?;
    // Pedantic reading, so that a truncated or corrupted file is an error
    // rather than an image with silently missing blocks.
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .all_layers()
        .all_attributes()
        .pedantic()
        .from_file(path)
        .map_err(|source| ProbeError::Exr {
            path: path.to_path_buf(),
            source,
        })?;
    let unsupported = |reason: String| ProbeError::UnsupportedFormat {
        path: path.to_path_buf(),
        reason,
    };
    let parts = &image.layer_data;
    let full_resolution: Vec<Vec<(String, &AnyChannel<FlatSamples>)>> = parts
        .iter()
        .map(|part| {
            part.channel_data
                .list
                .iter()
                .filter(|c| c.sampling == Vec2(1, 1))
                .map(|c| (c.name.to_string(), c))
                .collect()
        })
        .collect();
    let part_names: Vec<String> = parts
        .iter()
        .enumerate()
        .map(|(i, part)| {
            part.attributes
                .layer_name
                .as_ref()
                .map_or_else(|| format!("part {i}"), |name| name.to_string())
        })
        .collect();
    let (part, layer, colour) = choose_part(&full_resolution, &part_names).map_err(unsupported)?;
    let part = &parts[part];
    let (width, height) = (part.size.width(), part.size.height());
    let n = width * height;
    // The channels are interleaved straight from the decoder's buffers,
    // with no copy of each (which made the load's peak 36 bytes a pixel).
    fn values(c: &AnyChannel<FlatSamples>) -> impl Iterator<Item = f32> + '_ {
        c.sample_data.values_as_f32()
    }
    let rgb: Vec<[f32; 3]> = match colour {
        Colour::Rgb(r, g, b) => {
            if [r, g, b].iter().any(|c| c.sample_data.len() != n) {
                return Err(truncated(path, n));
            }
            values(r)
                .zip(values(g))
                .zip(values(b))
                .map(|((r, g), b)| [r, g, b])
                .collect()
        }
        Colour::Grey(y) => {
            // OpenEXR's luminance/chroma images keep Y beside RY and BY
            // (usually at a quarter of the resolution): Y alone is not
            // their colour, and converting them is not implemented.
            let channel = |name: &str| {
                if layer.is_empty() {
                    name.to_string()
                } else {
                    format!("{layer}.{name}")
                }
            };
            let chroma: Vec<String> = ["RY", "BY"]
                .iter()
                .map(|c| channel(c))
                .filter(|name| {
                    part.channel_data
                        .list
                        .iter()
                        .any(|c| c.name.to_string() == *name)
                })
                .collect();
            if !chroma.is_empty() {
                return Err(unsupported(format!(
                    "luminance/chroma OpenEXR (Y with {}) is not supported; convert it to R, G, B",
                    chroma.join(" and ")
                )));
            }
            if y.sample_data.len() != n {
                return Err(truncated(path, n));
            }
            values(y).map(|l| [l, l, l]).collect()
        }
    };
    let display = image.attributes.display_window;
    let (display_width, display_height) = (display.size.width(), display.size.height());
    if display_width == 0 || display_height == 0 || width == 0 || height == 0 {
        return Err(ProbeError::EmptyImage {
            path: path.to_path_buf(),
            width: display_width,
            height: display_height,
        });
    }
    let data_origin = part.attributes.layer_position;
    // The decoded channels are not needed past here.
    drop(image);
    let (rgb, uncovered) = place_in_display(
        rgb,
        (width, height),
        (i64::from(data_origin.0), i64::from(data_origin.1)),
        (i64::from(display.position.0), i64::from(display.position.1)),
        (display_width, display_height),
    );
    Ok(RawImage {
        width: display_width,
        height: display_height,
        rgb,
        uncovered,
    })
}

/// The part of a (possibly multi-part) EXR that holds the colour, given
/// each part's full-resolution channels (name, channel) and its name: the
/// one part in which [`colour_channels`] finds a colour, with the layer
/// prefix and channels found there. Several such parts are refused, naming
/// them, as several layers are.
fn choose_part<'a, C>(
    parts: &'a [Vec<(String, &'a C)>],
    names: &[String],
) -> Result<(usize, &'a str, Colour<'a, C>), String> {
    let mut found = Vec::new();
    let mut failures = Vec::new();
    for (i, channels) in parts.iter().enumerate() {
        match colour_channels(channels) {
            Ok((layer, colour)) => found.push((i, layer, colour)),
            // A part that could be the colour in two ways is not passed
            // over for another part: the choice is refused, as in one part.
            Err(NoColour::Ambiguous(reason)) if parts.len() == 1 => return Err(reason),
            Err(NoColour::Ambiguous(reason)) => {
                return Err(format!("OpenEXR part {}: {reason}", names[i]));
            }
            Err(NoColour::Missing(reason)) => failures.push((i, reason)),
        }
    }
    match (found.len(), parts.len()) {
        (1, _) => Ok(found.remove(0)),
        (0, 1) => Err(failures.remove(0).1),
        (0, _) => {
            let reasons: Vec<String> = failures
                .iter()
                .map(|(i, reason)| format!("{}: {reason}", names[*i]))
                .collect();
            Err(format!(
                "OpenEXR with {} parts, none of which holds a colour ({})",
                parts.len(),
                reasons.join("; ")
            ))
        }
        _ => {
            let candidates: Vec<&str> = found.iter().map(|(i, ..)| names[*i].as_str()).collect();
            Err(format!(
                "OpenEXR with several parts that could be the colour ({}); \
                 give a file whose colour is in one part",
                candidates.join(", ")
            ))
        }
    }
}

/// Places the `data_size` pixels whose top-left pixel is at `data_origin`
/// into the display window at `display_origin` of `display_size` pixels:
/// data outside the window is dropped, and window pixels without data are
/// black. Returns the window's pixels and how many of them had no data.
fn place_in_display(
    rgb: Vec<[f32; 3]>,
    data_size: (usize, usize),
    data_origin: (i64, i64),
    display_origin: (i64, i64),
    display_size: (usize, usize),
) -> (Vec<[f32; 3]>, usize) {
    if data_origin == display_origin && data_size == display_size {
        return (rgb, 0);
    }
    let (w, h) = (display_size.0 as i64, display_size.1 as i64);
    let (dw, dh) = (data_size.0 as i64, data_size.1 as i64);
    let mut out = vec![[0.0f32; 3]; display_size.0 * display_size.1];
    // The overlap in display coordinates, relative to the window.
    let x0 = (data_origin.0 - display_origin.0).max(0);
    let x1 = (data_origin.0 + dw - display_origin.0).min(w);
    let y0 = (data_origin.1 - display_origin.1).max(0);
    let y1 = (data_origin.1 + dh - display_origin.1).min(h);
    let mut covered = 0;
    if x0 < x1 && y0 < y1 {
        for y in y0..y1 {
            let data_row = (y + display_origin.1 - data_origin.1) * dw;
            let from = (data_row + x0 + display_origin.0 - data_origin.0) as usize;
            let to = (y * w + x0) as usize;
            let len = (x1 - x0) as usize;
            out[to..to + len].copy_from_slice(&rgb[from..from + len]);
            covered += len;
        }
    }
    let uncovered = out.len() - covered;
    (out, uncovered)
}

/// Where an EXR's colour comes from.
enum Colour<'a, C> {
    Rgb(&'a C, &'a C, &'a C),
    Grey(&'a C),
}

/// Picks the channels of one layer as the colour, from the full-resolution
/// channels (name, channel): the unprefixed R, G, B or else Y (as pbrt-v4
/// and Mitsuba write the beauty beside prefixed AOVs), else the one layer
/// prefix ("beauty" in "beauty.R") that has all of R, G, B, else the one
/// that has Y. A choice between two layers is refused, naming them, rather
/// than guessed.
fn colour_channels<'a, C>(
    channels: &'a [(String, &'a C)],
) -> Result<(&'a str, Colour<'a, C>), NoColour> {
    let get = |layer: &str, name: &str| {
        channels
            .iter()
            .find(|(full, _)| {
                let (prefix, last) = match full.rsplit_once('.') {
                    Some((prefix, last)) => (prefix, last),
                    None => ("", full.as_str()),
                };
                prefix == layer && last == name
            })
            .map(|(_, c)| *c)
    };
    let mut layers: Vec<&str> = channels
        .iter()
        .map(|(full, _)| full.rsplit_once('.').map_or("", |(prefix, _)| prefix))
        .collect();
    layers.sort_unstable();
    layers.dedup();
    let rgb = |layer: &str| {
        Some(Colour::Rgb(
            get(layer, "R")?,
            get(layer, "G")?,
            get(layer, "B")?,
        ))
    };
    let grey = |layer: &str| get(layer, "Y").map(Colour::Grey);
    let picks = [&rgb as &dyn Fn(&str) -> Option<Colour<'a, C>>, &grey];
    if let Some(colour) = picks.iter().find_map(|pick| pick("")) {
        return Ok(("", colour));
    }
    for pick in picks {
        let mut found: Vec<(&'a str, Colour<'a, C>)> = layers
            .iter()
            .filter_map(|layer| Some((*layer, pick(layer)?)))
            .collect();
        match found.len() {
            0 => continue,
            1 => return Ok(found.remove(0)),
            _ => {
                return Err(NoColour::Ambiguous(format!(
                    "OpenEXR with several layers that could be the colour ({}); \
                     give a file whose colour is unprefixed R, G, B or in one layer",
                    name_list(found.iter().map(|(layer, _)| *layer))
                )));
            }
        }
    }
    Err(NoColour::Missing(format!(
        "OpenEXR without full-resolution R, G, B or Y channels (found: {})",
        name_list(channels.iter().map(|(full, _)| full.as_str()))
    )))
}

/// The first 10 names, then how many more: a file may hold thousands of
/// channels, and an error is one line.
fn name_list<'a>(names: impl ExactSizeIterator<Item = &'a str>) -> String {
    const SHOWN: usize = 10;
    let count = names.len();
    let mut text = names.take(SHOWN).collect::<Vec<_>>().join(", ");
    if count > SHOWN {
        text.push_str(&format!(" and {} more", count - SHOWN));
    }
    text
}

/// Why [`colour_channels`] found no colour: none is there, or two layers
/// could each be it.
enum NoColour {
    Missing(String),
    Ambiguous(String),
}

fn truncated(path: &Path, expected: usize) -> ProbeError {
    ProbeError::UnsupportedFormat {
        path: path.to_path_buf(),
        reason: format!("OpenEXR channel does not hold the expected {expected} samples"),
    }
}

/// The first line of a Radiance file (its signature), without the newline
/// and trailing white space (a `\r`), up to 64 bytes.
fn first_line(path: &Path) -> std::io::Result<Vec<u8>> {
    let mut head = [0u8; 64];
    let got = read_up_to(&mut std::fs::File::open(path)?, &mut head)?;
    let line = &head[..got];
    let line = &line[..line.iter().position(|&b| b == b'\n').unwrap_or(line.len())];
    Ok(line.trim_ascii_end().to_vec())
}

const RADIANCE: &[u8] = b"#?RADIANCE";
const RGBE: &[u8] = b"#?RGBE";

fn load_hdr(path: &Path, max_pixels: usize) -> Result<RawImage, ProbeError> {
    let io_err = |source| ProbeError::Io {
        path: path.to_path_buf(),
        source,
    };
    // The image crate reads the signature's 10 bytes and skips the rest of
    // the line, so a line that begins with one (a `\r`, a comment after it)
    // is read as before.
    let line = first_line(path).map_err(io_err)?;
    if line.starts_with(RADIANCE) {
        let open = || {
            image::ImageReader::open(path)
                .and_then(|r| r.with_guessed_format())
                .map_err(io_err)
        };
        decode_hdr(path, max_pixels, open)
    } else if line.starts_with(RGBE) {
        // The other signature Radiance files are written with (stb_image
        // and others read it); the image crate knows only `#?RADIANCE`, so
        // the file is read through a view that begins with that one.
        let open = || {
            let file = std::fs::File::open(path).map_err(io_err)?;
            let view = Resigned::new(file).map_err(io_err)?;
            image::ImageReader::new(std::io::BufReader::new(view))
                .with_guessed_format()
                .map_err(io_err)
        };
        decode_hdr(path, max_pixels, open)
    } else {
        Err(ProbeError::UnsupportedFormat {
            path: path.to_path_buf(),
            reason: format!(
                "a `#?` file with the signature `{}`, not Radiance's `#?RADIANCE` or `#?RGBE`",
                String::from_utf8_lossy(&line)
            ),
        })
    }
}

/// A `#?RGBE` file seen as a `#?RADIANCE` one: the new signature, then the
/// file from the byte after its old one, read and seeked in place (nothing
/// is loaded ahead, so the header is checked before the pixels are read).
struct Resigned {
    file: std::fs::File,
    /// Position in the view.
    pos: u64,
}

impl Resigned {
    fn new(mut file: std::fs::File) -> std::io::Result<Self> {
        use std::io::Seek as _;
        file.seek(std::io::SeekFrom::Start(RGBE.len() as u64))?;
        Ok(Self { file, pos: 0 })
    }
}

impl std::io::Read for Resigned {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let head = RADIANCE.len() as u64;
        if self.pos < head {
            let from = &RADIANCE[self.pos as usize..];
            let n = from.len().min(buf.len());
            buf[..n].copy_from_slice(&from[..n]);
            self.pos += n as u64;
            return Ok(n);
        }
        let n = self.file.read(buf)?;
        self.pos += n as u64;
        Ok(n)
    }
}

impl std::io::Seek for Resigned {
    fn seek(&mut self, to: std::io::SeekFrom) -> std::io::Result<u64> {
        let head = RADIANCE.len() as u64;
        let shift = |view: u64| view.saturating_sub(head) + RGBE.len() as u64;
        let target = match to {
            std::io::SeekFrom::Start(v) => v,
            std::io::SeekFrom::Current(d) => self.pos.checked_add_signed(d).ok_or_else(|| {
                std::io::Error::new(std::io::ErrorKind::InvalidInput, "seek before the start")
            })?,
            std::io::SeekFrom::End(d) => {
                let end = self.file.seek(std::io::SeekFrom::End(0))? - RGBE.len() as u64 + head;
                end.checked_add_signed(d).ok_or_else(|| {
                    std::io::Error::new(std::io::ErrorKind::InvalidInput, "seek before the start")
                })?
            }
        };
        self.file.seek(std::io::SeekFrom::Start(shift(target)))?;
        self.pos = target;
        Ok(target)
    }
}

/// Decodes a Radiance file through `open`, called once for the header and
/// once for the pixels.
fn decode_hdr<R: std::io::BufRead + std::io::Seek>(
    path: &Path,
    max_pixels: usize,
    open: impl Fn() -> Result<image::ImageReader<R>, ProbeError>,
) -> Result<RawImage, ProbeError> {
    let hdr_err = |source: image::ImageError| match &source {
        // "failed to fill whole buffer" says nothing to a user.
        image::ImageError::IoError(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => {
            ProbeError::UnsupportedFormat {
                path: path.to_path_buf(),
                reason: "truncated: the file ends early".into(),
            }
        }
        _ => ProbeError::Hdr {
            path: path.to_path_buf(),
            source,
        },
    };
    // The header first, so that a size past our limit is named as such.
    let (width, height) = open()?.into_dimensions().map_err(hdr_err)?;
    if u64::from(width) * u64::from(height) > max_pixels as u64 {
        return Err(ProbeError::UnsupportedFormat {
            path: path.to_path_buf(),
            reason: format!(
                "its header claims {width}×{height} pixels, more than the limit of {max_pixels}"
            ),
        });
    }
    if width.max(height) as usize > MAX_PROBE_SIDE {
        return Err(ProbeError::UnsupportedFormat {
            path: path.to_path_buf(),
            reason: format!(
                "its header claims {width}×{height} pixels, a side longer than the limit of {MAX_PROBE_SIDE}"
            ),
        });
    }
    // The image crate's default limit (512 MiB) refused probes well inside
    // ours (an 11000×5500 one); allow what `max_pixels` f32 RGBA pixels
    // take, so that our own limit is the one that applies.
    let mut reader = open()?;
    let mut limits = image::Limits::default();
    limits.max_alloc = Some(max_pixels as u64 * 16);
    reader.limits(limits);
    let decoded = reader.decode().map_err(hdr_err)?.into_rgb32f();
    let (width, height) = (decoded.width() as usize, decoded.height() as usize);
    if width == 0 || height == 0 {
        return Err(ProbeError::EmptyImage {
            path: path.to_path_buf(),
            width,
            height,
        });
    }
    // The decoder's buffer becomes the pixels, without a copy when its
    // capacity is a whole number of pixels (it is, as decoded).
    let rgb = match bytemuck::allocation::try_cast_vec::<f32, [f32; 3]>(decoded.into_raw()) {
        Ok(rgb) => rgb,
        Err((_, raw)) => raw.chunks_exact(3).map(|p| [p[0], p[1], p[2]]).collect(),
    };
    Ok(RawImage {
        width,
        height,
        rgb,
        uncovered: 0,
    })
}

#[cfg(test)]
mod tests {
    use super::{name_list, place_in_display};

    #[test]
    fn name_lists_stop_after_ten() {
        let names: Vec<String> = (0..20_000).map(|i| format!("c{i}")).collect();
        let text = name_list(names.iter().map(String::as_str));
        assert_eq!(
            text,
            "c0, c1, c2, c3, c4, c5, c6, c7, c8, c9 and 19990 more"
        );
        assert_eq!(name_list(["R", "A"].into_iter()), "R, A");
    }

    /// Data wholly outside the display window leaves it black, every pixel
    /// counted; data covering it exactly is passed through.
    #[test]
    fn place_in_display_handles_no_overlap_and_exact_cover() {
        let data = vec![[1.0f32; 3]; 6];
        let (out, uncovered) = place_in_display(data.clone(), (3, 2), (10, 10), (0, 0), (4, 2));
        assert_eq!((out.len(), uncovered), (8, 8));
        assert!(out.iter().all(|p| *p == [0.0; 3]));
        let (out, uncovered) = place_in_display(data.clone(), (3, 2), (-3, 0), (0, 0), (4, 2));
        assert_eq!(
            (out.len(), uncovered),
            (8, 8),
            "touching the left edge only"
        );
        let (out, uncovered) = place_in_display(data.clone(), (3, 2), (7, -1), (7, -1), (3, 2));
        assert_eq!((out, uncovered), (data, 0));
    }
}
