//! Structural indices (paper §2): the exact classification of a
//! pentomino's local neighbourhood in the tiling ([`classify`]: its 2-ring
//! of pieces and the patch border, in its own frame, rotations factored
//! out, chirality and scheme kept), and the "structural indices production
//! rules" table that maps an index to the indices of its 4 children
//! ([`production`]), discovered once by closure from the seed patches.

pub mod classify;
pub mod production;

pub use classify::{CellContent, LatticePiece, NeighbourPiece, Neighbourhood};
pub(crate) use production::prefetch_children_of;
pub use production::{
    Classification, Hierarchy, children_of, classification, classify_tiling, hierarchy,
    subdivide_neighbourhood, try_children_of,
};

/// A structural index: a row of the production table. `u32`, because exact
/// 2-ring classification of 1024 arbitrary seed patches yields more than
/// 2^16 classes (the seams between level-0 pieces stay visible at every
/// depth).
pub type StructuralIndex = u32;

use glam::IVec2;

/// Errors of the structural classification.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum StructureError {
    /// The classifier needed a cell the configuration does not describe.
    #[error("neighbourhood reaches cell {cell}, which the configuration does not describe")]
    UnknownCell {
        /// The cell, in the configuration's coordinates.
        cell: IVec2,
    },
    /// A neighbour too far from the classified piece for the key's format.
    #[error("neighbour offset {offset} does not fit the key's 8-bit coordinates")]
    OutOfFrame {
        /// The offset.
        offset: IVec2,
    },
    /// A scheme attribute other than 0 or 1.
    #[error("unknown subdivision scheme {scheme} (there are 2)")]
    UnknownScheme {
        /// The scheme found.
        scheme: u8,
    },
    /// More indices than a `u32` holds.
    #[error("{count} structural indices do not fit in u32")]
    TooManyIndices {
        /// The count reached.
        count: usize,
    },
    /// The stored production table is malformed.
    #[error("production.bin: {reason}")]
    CorruptProductionData {
        /// What is wrong.
        reason: String,
    },
    /// The tiling underneath is invalid.
    #[error(transparent)]
    Tiling(#[from] crate::tiling::TilingError),
}
