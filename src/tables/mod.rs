//! Generated data read by the polyomino sampler at run time, and its
//! generator: sample positions `lut[structural index][context]` in each
//! pentomino's canonical frame ([`PositionTable`], `positions.bin`), and the
//! code digits of the 4 children of each structural index ([`RankTable`],
//! `ranks.bin`). Both come from the offline optimisation of paper §3 in
//! [`optimize`] (Lloyd relaxation of toroidal test patches, void-and-cluster
//! ranking, relaxation again at every sub-octave density), run by
//! `polyomino optimize`; [`format`](mod@format) is their byte layout. The tables are
//! decoded lazily, on first use, so a run that never places a tabulated
//! point never decodes the positions.
//!
//! **Contexts, not importance indices.** The paper's second table index is
//! the importance index: where the piece's expected count lies in its
//! octave. Its thresholds are not shifted, so at one importance index every
//! family keeps the same ranks of its 4 children, and one position per
//! (index, importance index) fits them all. Our sampler shifts every
//! threshold by one random offset per call, which makes each piece's
//! acceptance probability exactly its expected count, but rotates the window
//! of accepted ranks: at one importance index a family may keep any one or
//! two of its children at the octave start (any two or three mid-octave,
//! three or four at its end). A position tuned for a child kept alone then
//! collides with its sibling's when both are kept; at the octave start,
//! nearly all of the point pairs closer than 0.4 of the hexagonal spacing
//! were such siblings. So a piece's column is its **family context**, which
//! of its 3 siblings the same call keeps ([`family_context`], 8 columns);
//! the sampler knows it when it subdivides the parent. A root has no
//! siblings, and its column is the importance index over 8 levels
//! ([`root_context`]). Of the 153,834 indices, 2 occur both as a root and
//! deeper, and share their columns between the two meanings.
//!
//! The optimiser trains the contexts under the threshold rule at uniform
//! densities, where a family keeps a cyclic window of ranks. Where the
//! density varies between siblings, under systematic acceptance, or for the
//! one sibling pair that is never a window, the sampler reaches contexts
//! trained under other patterns or not at all; an entry never trained holds
//! a copy of the index's uniform position.

pub mod format;
pub mod optimize;

use crate::sampler::polyomino::face_sat::positive;
use crate::structure::StructuralIndex;
use format::{DecodedPositions, Provenance, TableError, decode_positions, decode_ranks};
use glam::DVec2;
use std::sync::OnceLock;

/// The centroid of the canonical P-pentomino's cells
/// {(0,0),(1,0),(0,1),(1,1),(0,2)} (cell centres averaged), in its basis.
pub const P_CENTROID: DVec2 = DVec2::new(0.9, 1.3);

/// Sub-octave densities at which the optimiser relaxes the table (the
/// paper's `lut_size2`; its Figure 6 uses 10 too).
pub const IMPORTANCE_LEVELS: usize = 10;

/// Context columns of the position table: the 8 subsets of a piece's 3
/// siblings that a call may keep with it, or a root's 8 importance levels.
pub const CONTEXTS: usize = 8;

/// The context column of an accepted piece of level ≥ 1: which of its 3
/// siblings the same call accepts too. `ordinal` is the piece's own child
/// ordinal and `accepted` its family's mask of accepted ordinals (bit `i`
/// for ordinal `i`); bit `j` of the column is the `j`-th other sibling in
/// ordinal order, so 0 is "kept alone" and 7 "all four kept".
#[inline]
pub fn family_context(ordinal: usize, accepted: u8) -> usize {
    let o = (ordinal & 3) as u32;
    let below = u32::from(accepted) & ((1 << o) - 1);
    let above = (u32::from(accepted) & 0xF) >> (o + 1);
    (below | (above << o)) as usize
}

/// The context column of an accepted root, which has no siblings: its
/// expected count `v`'s importance index over [`CONTEXTS`] levels.
#[inline]
pub fn root_context(v: f64) -> usize {
    importance_index(v, CONTEXTS)
}

/// The stored position table.
pub static POSITIONS_DATA: &[u8] = include_bytes!("positions.bin");
/// The stored rank table.
pub static RANKS_DATA: &[u8] = include_bytes!("ranks.bin");

/// Sample positions per structural index and context.
#[derive(Clone, Debug)]
pub struct PositionTable {
    columns: usize,
    /// `positions[index · (columns + 1) + context]`, quantised as stored
    /// (2 bytes each, dequantised on lookup); column `columns` is the
    /// uniform position.
    positions: Vec<[u8; 2]>,
    provenance: Provenance,
}

impl PositionTable {
    /// Builds a table from decoded data.
    pub fn from_decoded(d: DecodedPositions) -> Self {
        Self {
            columns: d.columns,
            positions: d.entries,
            provenance: d.provenance,
        }
    }

    /// Decodes stored bytes.
    pub fn decode(data: &[u8]) -> Result<Self, TableError> {
        decode_positions(data).map(Self::from_decoded)
    }

    /// The number of context columns ([`CONTEXTS`] for the shipped table).
    pub fn columns(&self) -> usize {
        self.columns
    }

    /// The number of structural indices covered.
    pub fn index_count(&self) -> usize {
        self.positions.len() / (self.columns + 1)
    }

    /// Where the entries came from.
    pub fn provenance(&self) -> Provenance {
        self.provenance
    }

    /// The canonical-frame position for a structural index in a context
    /// column ([`family_context`], [`root_context`]; clamped to the table,
    /// and the centroid for an index outside it).
    #[inline]
    pub fn position(&self, index: StructuralIndex, context: usize) -> DVec2 {
        let i = (index as usize) * (self.columns + 1) + context.min(self.columns - 1);
        self.positions
            .get(i)
            .map_or(P_CENTROID, |&q| format::dequantise_position(q))
    }

    /// The uniform (octave-end) position of an index, before the
    /// per-sub-octave relaxation: an ablation, the paper's Figure 6b.
    #[inline]
    pub fn uniform_position(&self, index: StructuralIndex) -> DVec2 {
        let i = (index as usize) * (self.columns + 1) + self.columns;
        self.positions
            .get(i)
            .map_or(P_CENTROID, |&q| format::dequantise_position(q))
    }
}

/// GETIMPORTANCEINDEX of the paper's Appendix A: the place of an expected
/// count `v` within its octave, `⌊levels · (log₄ v mod 1)⌋`, 0 for a
/// non-positive `v`.
pub fn importance_index(v: f64, levels: usize) -> usize {
    if !positive(v) || levels <= 1 {
        return 0;
    }
    let octave = v.log(4.0);
    let frac = octave - octave.floor();
    ((frac * levels as f64) as usize).min(levels - 1)
}

/// The expected count at the middle of importance level `k` of `levels`
/// within the octave `[¼, 1)`: `4^(−1 + (k + ½)/levels)`.
pub fn level_midpoint(k: usize, levels: usize) -> f64 {
    4f64.powf(-1.0 + (k as f64 + 0.5) / levels as f64)
}

/// The code digits of the children of every structural index.
#[derive(Clone, Debug)]
pub struct RankTable {
    digits: Vec<[u8; 4]>,
}

impl RankTable {
    /// Decodes stored bytes.
    pub fn decode(data: &[u8]) -> Result<Self, TableError> {
        decode_ranks(data).map(|digits| Self { digits })
    }

    /// A table from rows of digits (each a permutation of 0..4).
    pub fn from_rows(digits: Vec<[u8; 4]>) -> Self {
        Self { digits }
    }

    /// The identity ranks (child ordinal = digit), for `n` indices.
    pub fn identity(n: usize) -> Self {
        Self {
            digits: vec![[0, 1, 2, 3]; n],
        }
    }

    /// The code digit of child `ordinal` of a parent with index `parent`
    /// (the identity outside the table).
    #[inline]
    pub fn digit(&self, parent: StructuralIndex, ordinal: usize) -> u8 {
        self.digits(parent)[ordinal & 3]
    }

    /// The code digits of all 4 children of a parent with index `parent`
    /// (the identity outside the table).
    #[inline]
    pub fn digits(&self, parent: StructuralIndex) -> [u8; 4] {
        self.digits
            .get(parent as usize)
            .copied()
            .unwrap_or([0, 1, 2, 3])
    }

    /// Starts loading the row [`RankTable::digits`] reads for `parent` (a
    /// hint; nothing is read outside the table).
    #[inline]
    pub(crate) fn prefetch(&self, parent: StructuralIndex) {
        crate::prefetch::prefetch_at(&self.digits, parent as usize);
    }

    /// All rows.
    pub fn rows(&self) -> &[[u8; 4]] {
        &self.digits
    }
}

/// The shipped position table, decoded on first use. The data is validated
/// by the test suite; should it ever fail to decode, every position falls
/// back to the centroid rather than panicking in a render.
pub fn positions() -> &'static PositionTable {
    static TABLE: OnceLock<PositionTable> = OnceLock::new();
    TABLE.get_or_init(|| {
        PositionTable::decode(POSITIONS_DATA).unwrap_or_else(|_| PositionTable {
            columns: 1,
            positions: Vec::new(),
            provenance: Provenance::default(),
        })
    })
}

/// The shipped rank table, decoded on first use (the identity should it fail
/// to decode; the tests check it does not).
pub fn ranks() -> &'static RankTable {
    static TABLE: OnceLock<RankTable> = OnceLock::new();
    TABLE.get_or_init(|| RankTable::decode(RANKS_DATA).unwrap_or_else(|_| RankTable::identity(0)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn importance_index_walks_the_octave() {
        // v = 4^(−1 + f) sits at fraction f of its octave.
        for k in 0..10 {
            assert_eq!(importance_index(level_midpoint(k, 10), 10), k);
            assert_eq!(importance_index(level_midpoint(k, 10) / 16.0, 10), k);
        }
        assert_eq!(importance_index(0.0, 10), 0);
        assert_eq!(importance_index(f64::NAN, 10), 0);
    }

    #[test]
    fn family_contexts_number_the_sibling_subsets() {
        for ordinal in 0..4 {
            let mut seen = [false; CONTEXTS];
            for others in 0u8..16 {
                let mask = others | (1 << ordinal);
                let c = family_context(ordinal, mask);
                assert!(c < CONTEXTS, "ordinal {ordinal} mask {mask:04b} → {c}");
                // The piece's own bit does not matter, the others' do.
                assert_eq!(c, family_context(ordinal, mask & !(1 << ordinal)));
                assert_eq!(c.count_ones(), mask.count_ones() - 1);
                seen[c] = true;
            }
            assert!(seen.iter().all(|&s| s), "ordinal {ordinal}");
        }
        assert_eq!(family_context(2, 0b0100), 0);
        assert_eq!(family_context(2, 0b1111), 7);
        // Ordinal 1 with siblings 0 and 3: the 1st and 3rd others.
        assert_eq!(family_context(1, 0b1011), 0b101);
    }
}
