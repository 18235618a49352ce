//! Decoding probe files into raw linear RGB: OpenEXR through the `exr` crate
//! (every compression it decodes — PIZ, ZIP, RLE, PXR24, B44, DWAA/DWAB…;
//! half, float or uint samples; RGB, RGBA or luminance-only `Y`) and Radiance
//! `.hdr` through the `image` crate. The format is chosen by the file's magic
//! bytes, not its extension. No clamping happens here; see [`super::Probe`].

use super::ProbeError;
use std::io::Read;
use std::path::Path;

/// Raw decoded pixels, row-major from the top row, before clamping.
pub(crate) struct RawImage {
    pub width: usize,
    pub height: usize,
    pub rgb: Vec<[f32; 3]>,
}

const EXR_MAGIC: [u8; 4] = [0x76, 0x2f, 0x31, 0x01];

/// Decodes `path`, picking the decoder by magic bytes.
pub(crate) fn load_raw(path: &Path) -> Result<RawImage, ProbeError> {
    let mut head = [0u8; 4];
    let mut file = std::fs::File::open(path).map_err(|source| ProbeError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let got = read_up_to(&mut file, &mut head).map_err(|source| ProbeError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    drop(file);
    if got == 4 && head == EXR_MAGIC {
        load_exr(path)
    } else if got >= 2 && &head[..2] == b"#?" {
        load_hdr(path)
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
/// more is refused before anything is allocated for it.
pub const MAX_PROBE_PIXELS: usize = 1 << 28;

fn load_exr(path: &Path) -> Result<RawImage, ProbeError> {
    use exr::prelude::*;
    // The decoder allocates every channel at the header's size up front, so a
    // corrupt or hostile header would abort the process; read it first.
    let meta =
        exr::meta::MetaData::read_from_file(path, false).map_err(|source| ProbeError::Exr {
            path: path.to_path_buf(),
            source,
        })?;
    for header in &meta.headers {
        let size = header.layer_size;
        let pixels = size.width().saturating_mul(size.height());
        if pixels > MAX_PROBE_PIXELS {
            return Err(ProbeError::UnsupportedFormat {
                path: path.to_path_buf(),
                reason: format!(
                    "its header claims {}×{} pixels, more than the limit of {MAX_PROBE_PIXELS}",
                    size.width(),
                    size.height()
                ),
            });
        }
    }
    check_tile_coordinates(path, &meta)?;
    // Pedantic reading, so that a truncated or corrupted file is an error
    // rather than an image with silently missing blocks.
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .pedantic()
        .from_file(path)
        .map_err(|source| ProbeError::Exr {
            path: path.to_path_buf(),
            source,
        })?;
    let layer = image.layer_data;
    let (width, height) = (layer.size.width(), layer.size.height());
    if width == 0 || height == 0 {
        return Err(ProbeError::EmptyImage {
            path: path.to_path_buf(),
            width,
            height,
        });
    }
    let channels = &layer.channel_data.list;
    let full_resolution: Vec<(String, &AnyChannel<FlatSamples>)> = channels
        .iter()
        .filter(|c| c.sampling == Vec2(1, 1))
        .map(|c| (c.name.to_string(), c))
        .collect();
    let n = width * height;
    let to_vec =
        |c: &AnyChannel<FlatSamples>| -> Vec<f32> { c.sample_data.values_as_f32().collect() };
    let rgb =
        match colour_channels(&full_resolution).map_err(|reason| ProbeError::UnsupportedFormat {
            path: path.to_path_buf(),
            reason,
        })? {
            Colour::Rgb(r, g, b) => {
                let (r, g, b) = (to_vec(r), to_vec(g), to_vec(b));
                if r.len() != n || g.len() != n || b.len() != n {
                    return Err(truncated(path, n));
                }
                (0..n).map(|i| [r[i], g[i], b[i]]).collect()
            }
            Colour::Grey(y) => {
                let y = to_vec(y);
                if y.len() != n {
                    return Err(truncated(path, n));
                }
                y.into_iter().map(|l| [l, l, l]).collect()
            }
        };
    Ok(RawImage { width, height, rgb })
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
fn colour_channels<'a, C>(channels: &'a [(String, &'a C)]) -> Result<Colour<'a, C>, String> {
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
        return Ok(colour);
    }
    for pick in picks {
        let mut found: Vec<(&str, Colour<'a, C>)> = layers
            .iter()
            .filter_map(|layer| Some((*layer, pick(layer)?)))
            .collect();
        match found.len() {
            0 => continue,
            1 => return Ok(found.remove(0).1),
            _ => {
                let names: Vec<&str> = found.iter().map(|(layer, _)| *layer).collect();
                return Err(format!(
                    "OpenEXR with several layers that could be the colour ({}); \
                     give a file whose colour is unprefixed R, G, B or in one layer",
                    names.join(", ")
                ));
            }
        }
    }
    let names: Vec<&str> = channels.iter().map(|(full, _)| full.as_str()).collect();
    Err(format!(
        "OpenEXR without full-resolution R, G, B or Y channels (found: {})",
        names.join(", ")
    ))
}

/// exr 1.74 trusts the coordinates each tile chunk claims: a tile of a level
/// or at a position its header does not have is decoded into the wrong
/// place (and trips a `debug_assert` in exr's debug builds; found by
/// fuzzing, tests/fuzz_regressions.rs). Every tile chunk is checked against
/// the tiles its header lists. Only tiled files pay for this pass over the
/// chunks (probes are nearly always scan-line files).
fn check_tile_coordinates(path: &Path, meta: &exr::meta::MetaData) -> Result<(), ProbeError> {
    use exr::block::chunk::CompressedBlock;
    use exr::meta::BlockDescription;
    use std::collections::HashSet;
    if !meta
        .headers
        .iter()
        .any(|h| matches!(h.blocks, BlockDescription::Tiles(_)))
    {
        return Ok(());
    }
    let exr_err = |source| ProbeError::Exr {
        path: path.to_path_buf(),
        source,
    };
    let file = std::fs::File::open(path).map_err(|source| ProbeError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let reader = exr::block::read(std::io::BufReader::new(file), true).map_err(exr_err)?;
    let valid: Vec<HashSet<_>> = reader
        .headers()
        .iter()
        .map(|h| h.blocks_increasing_y_order().map(|t| t.location).collect())
        .collect();
    for chunk in reader.all_chunks(true).map_err(exr_err)? {
        let chunk = chunk.map_err(exr_err)?;
        let coordinates = match &chunk.compressed_block {
            CompressedBlock::Tile(t) => t.coordinates,
            CompressedBlock::DeepTile(t) => t.coordinates,
            _ => continue,
        };
        let known = valid
            .get(chunk.layer_index)
            .is_some_and(|tiles| tiles.contains(&coordinates));
        if !known {
            return Err(ProbeError::UnsupportedFormat {
                path: path.to_path_buf(),
                reason: format!(
                    "corrupt OpenEXR: a tile chunk claims tile {:?} of level {:?} of layer {}, which its header does not have",
                    coordinates.tile_index, coordinates.level_index, chunk.layer_index
                ),
            });
        }
    }
    Ok(())
}

fn truncated(path: &Path, expected: usize) -> ProbeError {
    ProbeError::UnsupportedFormat {
        path: path.to_path_buf(),
        reason: format!("OpenEXR channel does not hold the expected {expected} samples"),
    }
}

fn load_hdr(path: &Path) -> Result<RawImage, ProbeError> {
    let hdr_err = |source| ProbeError::Hdr {
        path: path.to_path_buf(),
        source,
    };
    let open = || {
        image::ImageReader::open(path)
            .and_then(|r| r.with_guessed_format())
            .map_err(|source| ProbeError::Io {
                path: path.to_path_buf(),
                source,
            })
    };
    // The header first, so that a size past our limit is named as such.
    let (width, height) = open()?.into_dimensions().map_err(hdr_err)?;
    if u64::from(width) * u64::from(height) > MAX_PROBE_PIXELS as u64 {
        return Err(ProbeError::UnsupportedFormat {
            path: path.to_path_buf(),
            reason: format!(
                "its header claims {width}×{height} pixels, more than the limit of {MAX_PROBE_PIXELS}"
            ),
        });
    }
    // The image crate's default limit (512 MiB) refused probes well inside
    // ours (an 11000×5500 one); allow what MAX_PROBE_PIXELS f32 RGBA pixels
    // take, so that our own limit is the one that applies.
    let mut reader = open()?;
    let mut limits = image::Limits::default();
    limits.max_alloc = Some(MAX_PROBE_PIXELS as u64 * 16);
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
    let rgb = decoded.pixels().map(|p| p.0).collect();
    Ok(RawImage { width, height, rgb })
}
