//! The structural checks of an OpenEXR file made before exr decodes it, so
//! that a corrupt or hostile file is an error naming its cause rather than
//! an allocation of gigabytes, an abort, or pixels in the wrong place: the
//! sizes its headers claim against the caller's pixel limit, its chunk
//! count against the file's length, every chunk's claimed size against the
//! bytes the file has left, and every tile chunk's coordinates against the
//! tiles its header has. exr 1.74 trusts each of these.

use super::ProbeError;
use exr::block::chunk::TileCoordinates;
use exr::math::Vec2;
use exr::meta::{BlockDescription, MetaData};
use std::collections::HashSet;
use std::fs::File;
use std::io::{BufReader, Read, Seek};
use std::path::Path;

/// Runs every check on the file at `path`, whose headers are `meta`.
pub(super) fn check(path: &Path, meta: &MetaData, max_pixels: usize) -> Result<(), ProbeError> {
    let corrupt = |reason: String| ProbeError::UnsupportedFormat {
        path: path.to_path_buf(),
        reason,
    };
    let io = |source| ProbeError::Io {
        path: path.to_path_buf(),
        source,
    };
    check_sizes(meta, max_pixels).map_err(corrupt)?;
    let mut file = BufReader::new(File::open(path).map_err(io)?);
    let file_len = file.get_ref().metadata().map_err(io)?.len();
    check_chunks(&mut file, meta, file_len).map_err(corrupt)
}

/// The decoder allocates every channel at the header's size up front: each
/// part's data and display windows must be within `max_pixels`, and the
/// samples of all parts (every part is decoded) within eight channels of
/// the largest probe (8 GiB as f32 at the default limit).
fn check_sizes(meta: &MetaData, max_pixels: usize) -> Result<(), String> {
    let mut samples = 0usize;
    for header in &meta.headers {
        let windows = [
            ("data window", header.layer_size),
            (
                "display window",
                header.shared_attributes.display_window.size,
            ),
        ];
        for (what, size) in windows {
            let pixels = size.width().saturating_mul(size.height());
            if pixels > max_pixels {
                return Err(format!(
                    "its header claims a {what} of {}×{} pixels, more than the limit of {max_pixels}",
                    size.width(),
                    size.height()
                ));
            }
            if size.width().max(size.height()) > super::MAX_PROBE_SIDE {
                return Err(format!(
                    "its header claims a {what} of {}×{} pixels, a side longer than the limit of {}",
                    size.width(),
                    size.height(),
                    super::MAX_PROBE_SIDE
                ));
            }
        }
        let pixels = header.layer_size.width() * header.layer_size.height();
        samples = samples.saturating_add(pixels.saturating_mul(header.channels.list.len()));
    }
    let max_samples = 8 * max_pixels;
    if samples > max_samples {
        return Err(format!(
            "its headers claim {samples} samples in all, more than the limit of {max_samples}"
        ));
    }
    Ok(())
}

/// Reads the offset tables and the start of every chunk they point to, and
/// checks two things exr 1.74 trusts (both found by fuzzing,
/// tests/fuzz_regressions.rs):
///
/// - the chunk's claimed size, against the bytes the file has after it: exr
///   sizes a chunk's buffer by the claim, capped only by the header's
///   largest block (256 rows of the data window for DWAB, or a whole tile),
///   and fills it before reading, so a chunk of a few bytes claiming 2 GB
///   allocated 2 GB;
/// - a tile chunk's coordinates, against the tiles its header has: a tile
///   of a level or at a position the header does not have was decoded into
///   the wrong place (and tripped a `debug_assert` in exr's debug builds).
///
/// A header claiming more chunks than its file has room for in offset
/// tables (8 bytes each) is refused before they are read.
fn check_chunks(file: &mut BufReader<File>, meta: &MetaData, file_len: u64) -> Result<(), String> {
    let chunks: usize = meta
        .headers
        .iter()
        .fold(0usize, |n, h| n.saturating_add(h.chunk_count));
    if (chunks as u64).saturating_mul(8) > file_len {
        return Err(format!(
            "truncated or corrupt OpenEXR: its headers claim {chunks} chunks, whose offset tables alone need more than the file's {file_len} bytes"
        ));
    }
    let truncated = |what: &str| format!("truncated OpenEXR: the file ends inside its {what}");
    let multipart = meta.requirements.has_multiple_layers;
    let tables_start = headers_end(file, multipart).map_err(|_| truncated("headers"))?;
    file.seek(std::io::SeekFrom::Start(tables_start))
        .map_err(|_| truncated("headers"))?;
    // (offset, part) of every chunk, visited in file order so that the
    // buffered reader mostly moves forwards.
    let mut offsets = Vec::with_capacity(chunks);
    for (part, header) in meta.headers.iter().enumerate() {
        for _ in 0..header.chunk_count {
            let offset = read_u64(file).map_err(|_| truncated("offset tables"))?;
            offsets.push((offset, part));
        }
    }
    offsets.sort_unstable();
    // The tiles each tiled part has, at every level.
    let tiles: Vec<Option<HashSet<TileCoordinates>>> = meta
        .headers
        .iter()
        .map(|h| {
            matches!(h.blocks, BlockDescription::Tiles(_))
                .then(|| h.blocks_increasing_y_order().map(|t| t.location).collect())
        })
        .collect();
    let mut position = tables_start + 8 * chunks as u64;
    for (index, &(offset, part)) in offsets.iter().enumerate() {
        let header = &meta.headers[part];
        let part_tiles = tiles[part].as_ref();
        // The part number (multi-part files), then the block's y or its
        // tile's four coordinates.
        let prefix = u64::from(multipart) * 4 + if part_tiles.is_some() { 16 } else { 4 };
        let past_end = || {
            format!(
                "truncated or corrupt OpenEXR: chunk {index} of {chunks} (part {part}) starts at byte {offset}, past the end of the file ({file_len} bytes)"
            )
        };
        if offset.saturating_add(prefix) > file_len {
            return Err(past_end());
        }
        let delta = i64::try_from(offset as i128 - position as i128).map_err(|_| past_end())?;
        file.seek_relative(delta).map_err(|_| past_end())?;
        let mut fields = [0i32; 5];
        for field in &mut fields[..prefix as usize / 4] {
            *field = read_i32(file).map_err(|_| past_end())?;
        }
        let (chunk_part, coordinates) = fields.split_at(usize::from(multipart));
        if chunk_part.first().is_some_and(|&p| p as usize != part) {
            return Err(format!(
                "corrupt OpenEXR: chunk {index} is in part {part}'s offset table but claims part {}",
                chunk_part[0]
            ));
        }
        if let Some(part_tiles) = part_tiles {
            check_tile(coordinates, part_tiles, part)?;
        }
        // Deep blocks give their packed offset table and sample data sizes
        // (u64) and then the unpacked size; flat blocks one i32.
        let (claimed, size_bytes) = if header.deep {
            let offset_table = read_u64(file).map_err(|_| past_end())?;
            let samples = read_u64(file).map_err(|_| past_end())?;
            let _unpacked = read_u64(file).map_err(|_| past_end())?;
            (offset_table.saturating_add(samples), 24)
        } else {
            let size = read_i32(file).map_err(|_| past_end())?;
            let size = u64::try_from(size).map_err(|_| {
                format!("corrupt OpenEXR: chunk {index} (part {part}) claims {size} bytes")
            })?;
            (size, 4)
        };
        let data_start = offset + prefix + size_bytes;
        let left = file_len.saturating_sub(data_start);
        if claimed > left {
            return Err(format!(
                "truncated or corrupt OpenEXR: chunk {index} of {chunks} (part {part}) claims {claimed} bytes at byte {data_start}, but the file has {left} bytes left"
            ));
        }
        position = data_start;
    }
    Ok(())
}

/// Whether a tile chunk's coordinates (tile x, y, level x, y) name a tile
/// its part's header has.
fn check_tile(
    coordinates: &[i32],
    tiles: &HashSet<TileCoordinates>,
    part: usize,
) -> Result<(), String> {
    let index = |i: usize| usize::try_from(coordinates[i]).ok();
    let known = match (index(0), index(1), index(2), index(3)) {
        (Some(x), Some(y), Some(lx), Some(ly)) => tiles.contains(&TileCoordinates {
            tile_index: Vec2(x, y),
            level_index: Vec2(lx, ly),
        }),
        _ => false,
    };
    if known {
        return Ok(());
    }
    Err(format!(
        "corrupt OpenEXR: a tile chunk claims tile ({}, {}) of level ({}, {}) of part {part}, which its header does not have",
        coordinates[0], coordinates[1], coordinates[2], coordinates[3]
    ))
}

fn read_i32(file: &mut impl Read) -> std::io::Result<i32> {
    let mut bytes = [0u8; 4];
    file.read_exact(&mut bytes)?;
    Ok(i32::from_le_bytes(bytes))
}

fn read_u64(file: &mut impl Read) -> std::io::Result<u64> {
    let mut bytes = [0u8; 8];
    file.read_exact(&mut bytes)?;
    Ok(u64::from_le_bytes(bytes))
}

/// The byte position just past the headers (where the offset tables
/// begin): the magic number and version (8 bytes), then each header as
/// attributes `name\0 type\0 size:i32 value[size]` ended by a null byte; a
/// multi-part file ends its list of headers with one more null byte.
fn headers_end(file: &mut BufReader<File>, multipart: bool) -> std::io::Result<u64> {
    file.seek(std::io::SeekFrom::Start(8))?;
    let mut position = 8u64;
    let mut attributes_in_header = 0usize;
    loop {
        let name_len = skip_string(file)?;
        position += name_len + 1;
        if name_len == 0 {
            // The end of a header; in a multi-part file an empty header
            // ends the list.
            if !multipart || attributes_in_header == 0 {
                return Ok(position);
            }
            attributes_in_header = 0;
            continue;
        }
        position += skip_string(file)? + 1;
        let mut size = [0u8; 4];
        file.read_exact(&mut size)?;
        let size = u64::try_from(i32::from_le_bytes(size))
            .map_err(|_| std::io::Error::from(std::io::ErrorKind::InvalidData))?;
        file.seek_relative(size as i64)?;
        position += 4 + size;
        attributes_in_header += 1;
    }
}

/// Reads past a null-terminated string and returns its length (without the
/// null byte).
fn skip_string(file: &mut impl Read) -> std::io::Result<u64> {
    let mut len = 0u64;
    let mut byte = [0u8; 1];
    loop {
        file.read_exact(&mut byte)?;
        if byte[0] == 0 {
            return Ok(len);
        }
        len += 1;
        // Attribute names and types are at most 255 bytes (long names).
        if len > 255 {
            return Err(std::io::ErrorKind::InvalidData.into());
        }
    }
}
