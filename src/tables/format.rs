//! The byte layout of the two generated tables, `positions.bin` and
//! `ranks.bin`, with their encoders and validating decoders.
//!
//! `positions.bin`: the magic `PLYPOS02`, then little-endian `u32`s — index
//! count, context columns, and the provenance counts of the entries
//! (relaxed in their own context, inherited from the uniform relaxation,
//! left at the centroid) — then two bytes per entry, index-major:
//! `k1` quantised on `[0, 2)` and `k2` on `[0, 3)` to 256 steps each (cell
//! centres of the quantisation, `(q + ½)·extent/256`), 1/128 of a cell in
//! `k1` and 3/256 in `k2`, far below any sampling scale. Each index's row
//! holds its `columns` context columns (see [`crate::tables`]) followed by
//! one more, the uniform (octave-end) position before the per-sub-octave
//! relaxation, kept for the ablations and figures (a context entry never
//! trained holds a copy of it).
//!
//! `ranks.bin`: the magic `PLYRNK01`, the index count, then one byte per
//! structural index: the code digit of child ordinal `i` in bits `2i..2i+2`.
//! The 4 digits are a permutation of 0..4.

use crate::tiling::pentomino::canonical_contains;
use glam::DVec2;

/// The magic of `positions.bin`.
pub const POSITIONS_MAGIC: &[u8; 8] = b"PLYPOS02";
/// The magic of `ranks.bin`.
pub const RANKS_MAGIC: &[u8; 8] = b"PLYRNK01";

/// The extent of the canonical P's bounding box, `[0, 2) × [0, 3)`.
const EXTENT: DVec2 = DVec2::new(2.0, 3.0);

/// Errors of the stored tables.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum TableError {
    /// The data is not what the format describes.
    #[error("{file}: {reason}")]
    Corrupt {
        /// Which table.
        file: &'static str,
        /// What is wrong.
        reason: String,
    },
}

fn corrupt(file: &'static str, reason: impl Into<String>) -> TableError {
    TableError::Corrupt {
        file,
        reason: reason.into(),
    }
}

/// Where the entries of a position table came from (see the module doc).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Provenance {
    /// Entries relaxed in their own context.
    pub relaxed: u32,
    /// Entries that took the index's uniform (octave-end) position, because
    /// the index was never accepted in that context in the test patches.
    pub uniform: u32,
    /// Entries left at the P's centroid: the index never occurred in the
    /// test patches.
    pub centroid: u32,
}

/// The quantised byte of a coordinate on `[0, extent)`.
fn quantise(v: f64, extent: f64) -> u8 {
    ((v / extent * 256.0 - 0.5).round()).clamp(0.0, 255.0) as u8
}

fn dequantise(q: u8, extent: f64) -> f64 {
    (f64::from(q) + 0.5) * extent / 256.0
}

/// The stored form of a canonical position: the quantised point nearest
/// to it that lies inside the P.
pub fn quantise_position(p: DVec2) -> [u8; 2] {
    let q = [quantise(p.x, EXTENT.x), quantise(p.y, EXTENT.y)];
    if canonical_contains(dequantise(q[0], EXTENT.x), dequantise(q[1], EXTENT.y)) {
        return q;
    }
    // Only a point within a quantisation step of the notch or the border
    // gets here: search the 5×5 neighbourhood for the nearest inside.
    let mut best = (f64::INFINITY, [quantise(0.9, 2.0), quantise(1.3, 3.0)]);
    for dy in -2i32..=2 {
        for dx in -2i32..=2 {
            let (x, y) = (i32::from(q[0]) + dx, i32::from(q[1]) + dy);
            if !(0..256).contains(&x) || !(0..256).contains(&y) {
                continue;
            }
            let c = DVec2::new(dequantise(x as u8, EXTENT.x), dequantise(y as u8, EXTENT.y));
            let d = c.distance_squared(p);
            if canonical_contains(c.x, c.y) && d < best.0 {
                best = (d, [x as u8, y as u8]);
            }
        }
    }
    best.1
}

/// The canonical position of a stored entry.
pub fn dequantise_position(q: [u8; 2]) -> DVec2 {
    DVec2::new(dequantise(q[0], EXTENT.x), dequantise(q[1], EXTENT.y))
}

fn read_u32(data: &[u8], at: usize, file: &'static str) -> Result<u32, TableError> {
    data.get(at..at + 4)
        .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .ok_or_else(|| corrupt(file, "truncated header"))
}

/// Encodes a position table: `entries[index·(columns + 1) + k]`, already
/// quantised, the last column of each row the uniform position.
pub fn encode_positions(columns: u32, entries: &[[u8; 2]], provenance: Provenance) -> Vec<u8> {
    let count = entries.len() / (columns as usize + 1);
    let mut out = Vec::with_capacity(28 + 2 * entries.len());
    out.extend_from_slice(POSITIONS_MAGIC);
    for v in [
        count as u32,
        columns,
        provenance.relaxed,
        provenance.uniform,
        provenance.centroid,
    ] {
        out.extend_from_slice(&v.to_le_bytes());
    }
    for e in entries {
        out.extend_from_slice(e);
    }
    out
}

/// A decoded position table.
#[derive(Clone, Debug)]
pub struct DecodedPositions {
    /// Structural indices covered.
    pub index_count: usize,
    /// Context columns per index (the uniform column not counted).
    pub columns: usize,
    /// Where the entries came from.
    pub provenance: Provenance,
    /// The quantised entries, `[index·(columns + 1) + k]`.
    pub entries: Vec<[u8; 2]>,
}

/// Decodes and validates `positions.bin`: the header, the size, the
/// provenance counts, and that every entry lies inside the P.
pub fn decode_positions(data: &[u8]) -> Result<DecodedPositions, TableError> {
    const FILE: &str = "positions.bin";
    if data.get(..8) != Some(POSITIONS_MAGIC.as_slice()) {
        return Err(corrupt(FILE, "bad magic"));
    }
    let index_count = read_u32(data, 8, FILE)? as usize;
    let columns = read_u32(data, 12, FILE)? as usize;
    let provenance = Provenance {
        relaxed: read_u32(data, 16, FILE)?,
        uniform: read_u32(data, 20, FILE)?,
        centroid: read_u32(data, 24, FILE)?,
    };
    if columns == 0 || columns > 64 {
        return Err(corrupt(FILE, format!("{columns} context columns")));
    }
    let total = index_count * columns;
    let stored = index_count * (columns + 1);
    let body = &data[28..];
    if body.len() != 2 * stored {
        return Err(corrupt(
            FILE,
            format!("{} entry bytes, expected {}", body.len(), 2 * stored),
        ));
    }
    let counted = u64::from(provenance.relaxed)
        + u64::from(provenance.uniform)
        + u64::from(provenance.centroid);
    if counted != total as u64 {
        return Err(corrupt(
            FILE,
            format!("provenance counts {counted} entries, the table has {total}"),
        ));
    }
    let entries: Vec<[u8; 2]> = body.chunks_exact(2).map(|c| [c[0], c[1]]).collect();
    if let Some(i) = entries.iter().position(|&q| {
        let p = dequantise_position(q);
        !canonical_contains(p.x, p.y)
    }) {
        return Err(corrupt(
            FILE,
            format!(
                "entry {i} (index {}, column {}) lies outside the P",
                i / (columns + 1),
                i % (columns + 1)
            ),
        ));
    }
    Ok(DecodedPositions {
        index_count,
        columns,
        provenance,
        entries,
    })
}

/// Encodes a rank table: `digits[index][ordinal]`.
pub fn encode_ranks(digits: &[[u8; 4]]) -> Vec<u8> {
    let mut out = Vec::with_capacity(12 + digits.len());
    out.extend_from_slice(RANKS_MAGIC);
    out.extend_from_slice(&(digits.len() as u32).to_le_bytes());
    out.extend(
        digits
            .iter()
            .map(|d| d[0] | (d[1] << 2) | (d[2] << 4) | (d[3] << 6)),
    );
    out
}

/// Decodes and validates `ranks.bin`: every row a permutation of 0..4.
pub fn decode_ranks(data: &[u8]) -> Result<Vec<[u8; 4]>, TableError> {
    const FILE: &str = "ranks.bin";
    if data.get(..8) != Some(RANKS_MAGIC.as_slice()) {
        return Err(corrupt(FILE, "bad magic"));
    }
    let count = read_u32(data, 8, FILE)? as usize;
    let body = &data[12..];
    if body.len() != count {
        return Err(corrupt(
            FILE,
            format!("{} rows, header says {count}", body.len()),
        ));
    }
    body.iter()
        .enumerate()
        .map(|(i, &b)| {
            let d = [b & 3, (b >> 2) & 3, (b >> 4) & 3, (b >> 6) & 3];
            let mut seen = [false; 4];
            for &x in &d {
                seen[usize::from(x)] = true;
            }
            if seen.iter().all(|&s| s) {
                Ok(d)
            } else {
                Err(corrupt(
                    FILE,
                    format!("row {i} digits {d:?} are not a permutation"),
                ))
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantised_positions_stay_inside_and_close() {
        let mut worst: f64 = 0.0;
        for j in 0..300 {
            for i in 0..200 {
                let p = DVec2::new(i as f64 / 100.0 + 0.003, j as f64 / 100.0 + 0.003);
                if !canonical_contains(p.x, p.y) {
                    continue;
                }
                let q = dequantise_position(quantise_position(p));
                assert!(canonical_contains(q.x, q.y), "{p} → {q}");
                worst = worst.max(q.distance(p));
            }
        }
        assert!(worst < 0.02, "worst quantisation error {worst}");
    }

    #[test]
    fn round_trips_and_rejects_damage() {
        let entries = vec![quantise_position(DVec2::new(0.9, 1.3)); 8];
        let prov = Provenance {
            relaxed: 5,
            uniform: 1,
            centroid: 0,
        };
        let data = encode_positions(3, &entries, prov);
        let d = decode_positions(&data).unwrap();
        assert_eq!((d.index_count, d.columns, d.provenance), (2, 3, prov));
        assert!(decode_positions(&data[..data.len() - 1]).is_err());
        let mut outside = data.clone();
        let n = outside.len();
        outside[n - 2] = 255; // k1 ≈ 2, k2 ≈ 3: the notch
        outside[n - 1] = 255;
        assert!(decode_positions(&outside).is_err());

        let ranks = vec![[0, 1, 2, 3], [3, 1, 0, 2]];
        let data = encode_ranks(&ranks);
        assert_eq!(decode_ranks(&data).unwrap(), ranks);
        let mut bad = data.clone();
        bad[12] = 0; // all digits 0
        assert!(decode_ranks(&bad).is_err());
    }
}
