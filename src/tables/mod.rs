//! Generated data read by the polyomino sampler at run time, and its
//! generator: sample positions `lut[structural index][importance index]` in
//! each pentomino's canonical frame ([`PositionTable`], `positions.bin`), and
//! the code digits of the 4 children of each structural index
//! ([`RankTable`], `ranks.bin`). Both come from the offline optimisation of
//! paper §3 in [`optimize`] (Lloyd relaxation of toroidal test patches,
//! void-and-cluster ranking, relaxation again at every sub-octave level), run
//! by `polyomino optimize`; [`format`] is their byte layout. The tables are
//! decoded lazily, on first use, so a run that never places a tabulated
//! point never decodes the positions.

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

/// Importance levels per octave (the paper's `lut_size2`; its Figure 6 uses
/// 10 too).
pub const IMPORTANCE_LEVELS: usize = 10;

/// The stored position table.
pub static POSITIONS_DATA: &[u8] = include_bytes!("positions.bin");
/// The stored rank table.
pub static RANKS_DATA: &[u8] = include_bytes!("ranks.bin");

/// Sample positions per structural index and importance index.
#[derive(Clone, Debug)]
pub struct PositionTable {
    levels: usize,
    /// `positions[index · (levels + 1) + importance_index]`; column
    /// `levels` is the uniform position.
    positions: Vec<DVec2>,
    provenance: Provenance,
}

impl PositionTable {
    /// Builds a table from decoded data.
    pub fn from_decoded(d: &DecodedPositions) -> Self {
        Self {
            levels: d.levels,
            positions: d
                .entries
                .iter()
                .map(|&q| format::dequantise_position(q))
                .collect(),
            provenance: d.provenance,
        }
    }

    /// Decodes stored bytes.
    pub fn decode(data: &[u8]) -> Result<Self, TableError> {
        decode_positions(data).map(|d| Self::from_decoded(&d))
    }

    /// The number of importance levels per octave (`lut_size2`).
    pub fn importance_levels(&self) -> usize {
        self.levels
    }

    /// The number of structural indices covered.
    pub fn index_count(&self) -> usize {
        self.positions.len() / (self.levels + 1)
    }

    /// Where the entries came from.
    pub fn provenance(&self) -> Provenance {
        self.provenance
    }

    /// The canonical-frame position for a structural index at an importance
    /// index (clamped to the table; the centroid for an index outside it).
    #[inline]
    pub fn position(&self, index: StructuralIndex, importance_index: usize) -> DVec2 {
        let i = (index as usize) * (self.levels + 1) + importance_index.min(self.levels - 1);
        self.positions.get(i).copied().unwrap_or(P_CENTROID)
    }

    /// The uniform (octave-end) position of an index, before the
    /// per-sub-octave relaxation: an ablation, the paper's Figure 6b.
    #[inline]
    pub fn uniform_position(&self, index: StructuralIndex) -> DVec2 {
        let i = (index as usize) * (self.levels + 1) + self.levels;
        self.positions.get(i).copied().unwrap_or(P_CENTROID)
    }

    /// GETIMPORTANCEINDEX of the paper's Appendix A: the place of a terminal
    /// pentomino's expected count `v ∈ (0, 1)` within its octave,
    /// `⌊levels · (log₄ v mod 1)⌋`.
    #[inline]
    pub fn importance_index(&self, v: f64) -> usize {
        importance_index(v, self.levels)
    }
}

/// `⌊levels · (log₄ v mod 1)⌋`, 0 for a non-positive `v`.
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
        self.digits
            .get(parent as usize)
            .map_or(ordinal as u8 & 3, |d| d[ordinal & 3])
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
            levels: 1,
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
}
