//! The 2²-rep P-pentomino tiling: exact integer geometry of the P-pentomino
//! under the 8 symmetries of the square ([`symmetry`], [`pentomino`]), the
//! two production rules derived by exhaustive search ([`rules`](mod@rules)), the 10×10
//! seed patches of 20 pentominoes stored as compact generated data
//! ([`patch`], [`generator`], `seed_patches.bin`), and quad-tree subdivision
//! with base-4 codes kept as bits ([`Pentomino::children`]). Structural
//! indices live in [`crate::structure`].

pub mod generator;
pub mod patch;
pub mod pentomino;
pub mod rules;
pub mod symmetry;

pub use patch::{
    MAX_PATCH_RASTER_LEVEL, PATCH_SIDE, PIECES_PER_PATCH, PatchLayout, PatchRaster, SeedPatch,
};
pub use pentomino::{MAX_LEVEL, P_CELLS, Pentomino, UNITS_PER_LEVEL0_CELL};
pub use rules::{Rule, RuleChild, rules};
pub use symmetry::Symmetry;

use glam::I64Vec2;

/// The stored seed-patch set (see [`patch`] for the format and
/// [`generator`] for how it was made).
pub static SEED_PATCH_DATA: &[u8] = include_bytes!("seed_patches.bin");

/// The seed patches, decoded once, with the structural indices of their
/// level-0 pieces filled in.
pub fn seed_patches() -> &'static [SeedPatch] {
    crate::structure::hierarchy().seed_patches()
}

/// Errors of the tiling geometry and its stored data.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum TilingError {
    /// Subdivision past the fixed-point resolution.
    #[error("level {level} is deeper than the maximum subdivision level {MAX_LEVEL}")]
    TooDeep {
        /// The level that was asked for.
        level: u8,
    },
    /// A piece asked to rasterise above its own level.
    #[error("cannot rasterise a level-{piece_level} piece at the coarser level {level}")]
    RasterAboveLevel {
        /// The piece's level.
        piece_level: u8,
        /// The requested level.
        level: u8,
    },
    /// A scheme attribute other than 0 or 1.
    #[error("unknown subdivision scheme {scheme} (there are 2)")]
    UnknownScheme {
        /// The scheme found.
        scheme: u8,
    },
    /// A structural index outside the production table.
    #[error("structural index {index} is not in the production table ({count} indices)")]
    UnknownStructuralIndex {
        /// The index found.
        index: crate::structure::StructuralIndex,
        /// The table size.
        count: usize,
    },
    /// The stored seed-patch data is malformed.
    #[error("seed patch data, patch {patch}: {reason}")]
    CorruptPatchData {
        /// The patch number.
        patch: usize,
        /// What is wrong.
        reason: String,
    },
    /// The stored seed-patch data is malformed before any patch: its header
    /// or its length.
    #[error("seed patch data: {reason}")]
    CorruptPatchFile {
        /// What is wrong.
        reason: String,
    },
    /// A set of pieces that does not tile the patch.
    #[error("pieces do not tile the patch: cell {cell} is {reason}")]
    NotATiling {
        /// The offending cell, in cells of the level.
        cell: I64Vec2,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// Pieces of different levels in one rasterisation.
    #[error("rasterising level {expected}, found a piece of level {found}")]
    MixedLevels {
        /// The level being rasterised.
        expected: u8,
        /// The level of the offending piece.
        found: u8,
    },
    /// A raster too large to hold in memory.
    #[error(
        "rasterising at level {level} needs too much memory (at most 12 levels below a piece, level 10 for a whole patch)"
    )]
    RasterTooLarge {
        /// The requested level.
        level: u8,
    },
    /// A patch raster was given a number of pieces that cannot tile the
    /// patch at its level (`20 · 4^level`).
    #[error("{found} pieces cannot tile the patch at level {level}: it takes {expected}")]
    WrongPieceCount {
        /// The level.
        level: u8,
        /// `20 · 4^level`.
        expected: usize,
        /// The pieces given.
        found: usize,
    },
    /// The generator could not find enough distinct patches.
    #[error("seed patch generator found only {found} distinct patches of {wanted}")]
    GeneratorExhausted {
        /// Patches asked for.
        wanted: usize,
        /// Patches found.
        found: usize,
    },
}
