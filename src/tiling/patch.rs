//! Seed patches: tilings of the 10×10 square by 20 level-0 P-pentominoes,
//! their compact binary form, and whole-patch operations (subdivision to a
//! level, rasterisation into an owner grid that checks exact coverage).
//!
//! Binary form (`seed_patches.bin`): the magic `PPSP`, a version byte (1),
//! the pieces per patch (20), two zero bytes, the patch count (u32 little
//! endian), then one byte per piece: `orientation | scheme << 3`. Pieces are
//! listed in first-empty-cell order (raster order, lowest `y` first), so a
//! piece's position is implied: its raster-first cell is the first cell not
//! yet covered when it is placed. Decoding replays that fill and rejects any
//! byte that would leave the square or overlap.

use super::TilingError;
use super::pentomino::{Pentomino, UNITS_PER_LEVEL0_CELL, oriented_cells};
use super::rules::raster_first;
use super::symmetry::Symmetry;
use glam::{I64Vec2, IVec2};

/// Side of a seed patch, in level-0 cells.
pub const PATCH_SIDE: i32 = 10;
/// Pieces in a seed patch.
pub const PIECES_PER_PATCH: usize = 20;

const MAGIC: &[u8; 4] = b"PPSP";
const VERSION: u8 = 1;
const HEADER_LEN: usize = 12;

/// One level-0 piece of a patch layout, in level-0 cells.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct LayoutPiece {
    /// Orientation of the piece.
    pub orientation: Symmetry,
    /// Reference point, in level-0 cells (a lattice point of the square).
    pub origin: IVec2,
    /// Subdivision scheme (0 or 1).
    pub scheme: u8,
}

impl LayoutPiece {
    /// The 5 level-0 cells covered.
    pub fn cells(&self) -> [IVec2; 5] {
        oriented_cells(self.orientation).map(|c| c + self.origin)
    }
}

/// The geometry of a seed patch, without codes or structural indices, in
/// first-empty-cell order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct PatchLayout {
    /// The 20 pieces in first-empty-cell order.
    pub pieces: [LayoutPiece; PIECES_PER_PATCH],
}

/// A seed patch: 20 level-0 pentominoes tiling `[0, 10·2^31]²`, with codes
/// 0 and structural indices filled in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SeedPatch {
    /// The 20 pieces, in first-empty-cell order.
    pub pieces: [Pentomino; PIECES_PER_PATCH],
}

impl SeedPatch {
    /// Builds the level-0 pieces of a layout with the given structural
    /// indices (one per piece, same order).
    pub fn from_layout(
        layout: &PatchLayout,
        indices: &[crate::structure::StructuralIndex; PIECES_PER_PATCH],
    ) -> SeedPatch {
        SeedPatch {
            pieces: std::array::from_fn(|i| {
                let p = layout.pieces[i];
                Pentomino {
                    level: 0,
                    scheme: p.scheme,
                    orientation: p.orientation,
                    origin: p.origin.as_i64vec2() * UNITS_PER_LEVEL0_CELL,
                    code: 0,
                    structural_index: indices[i],
                }
            }),
        }
    }

    /// All descendants at `level` (20·4^level pieces), each level's pieces
    /// in parent order, children in their fixed order.
    pub fn pieces_at(&self, level: u8) -> Result<Vec<Pentomino>, TilingError> {
        let mut pieces = self.pieces.to_vec();
        for _ in 0..level {
            pieces = subdivide(&pieces)?;
        }
        Ok(pieces)
    }
}

/// Replaces every piece by its 4 children.
pub fn subdivide(pieces: &[Pentomino]) -> Result<Vec<Pentomino>, TilingError> {
    let mut out = Vec::with_capacity(pieces.len() * 4);
    for p in pieces {
        out.extend(p.children()?);
    }
    Ok(out)
}

/// Places a piece of `orientation` so that its raster-first cell is `cell`.
pub fn placement_at(orientation: Symmetry, cell: IVec2) -> IVec2 {
    cell - raster_first(&oriented_cells(orientation))
}

/// Encodes layouts in the binary form described in the module doc. Fails if
/// a layout's pieces are not in first-empty-cell order.
pub fn encode_layouts(layouts: &[PatchLayout]) -> Result<Vec<u8>, TilingError> {
    let mut out = Vec::with_capacity(HEADER_LEN + layouts.len() * PIECES_PER_PATCH);
    out.extend_from_slice(MAGIC);
    out.push(VERSION);
    out.push(PIECES_PER_PATCH as u8);
    out.extend_from_slice(&[0, 0]);
    out.extend_from_slice(&(layouts.len() as u32).to_le_bytes());
    for (index, layout) in layouts.iter().enumerate() {
        let bytes: [u8; PIECES_PER_PATCH] = std::array::from_fn(|i| {
            let p = layout.pieces[i];
            p.orientation.index() | (p.scheme & 1) << 3
        });
        // The implicit positions must reproduce the layout exactly.
        if decode_patch(&bytes, index)? != *layout {
            return Err(TilingError::CorruptPatchData {
                patch: index,
                reason: "pieces are not in first-empty-cell order".into(),
            });
        }
        out.extend_from_slice(&bytes);
    }
    Ok(out)
}

/// Decodes the binary form into layouts, checking every patch tiles the
/// square exactly.
pub fn decode_layouts(data: &[u8]) -> Result<Vec<PatchLayout>, TilingError> {
    let bad = |reason: &str| TilingError::CorruptPatchFile {
        reason: reason.into(),
    };
    if data.len() < HEADER_LEN || &data[0..4] != MAGIC {
        return Err(bad("missing PPSP header"));
    }
    if data[4] != VERSION || usize::from(data[5]) != PIECES_PER_PATCH {
        return Err(bad("unsupported version or pieces per patch"));
    }
    let count = u32::from_le_bytes([data[8], data[9], data[10], data[11]]) as usize;
    let body = &data[HEADER_LEN..];
    if body.len() != count * PIECES_PER_PATCH {
        return Err(bad("length does not match the patch count"));
    }
    body.chunks_exact(PIECES_PER_PATCH)
        .enumerate()
        .map(|(index, chunk)| decode_patch(chunk, index))
        .collect()
}

fn decode_patch(bytes: &[u8], index: usize) -> Result<PatchLayout, TilingError> {
    let side = PATCH_SIDE as usize;
    let mut covered = vec![false; side * side];
    let mut pieces = [LayoutPiece {
        orientation: Symmetry::IDENTITY,
        origin: IVec2::ZERO,
        scheme: 0,
    }; PIECES_PER_PATCH];
    let mut next_empty = 0usize;
    for (k, &b) in bytes.iter().enumerate() {
        if b >> 4 != 0 {
            return Err(TilingError::CorruptPatchData {
                patch: index,
                reason: format!("piece {k}: byte {b:#04x} has unused bits set"),
            });
        }
        while next_empty < covered.len() && covered[next_empty] {
            next_empty += 1;
        }
        let cell = IVec2::new((next_empty % side) as i32, (next_empty / side) as i32);
        let orientation = Symmetry::from_index(b & 7);
        let piece = LayoutPiece {
            orientation,
            origin: placement_at(orientation, cell),
            scheme: (b >> 3) & 1,
        };
        for c in piece.cells() {
            let inside = (0..PATCH_SIDE).contains(&c.x) && (0..PATCH_SIDE).contains(&c.y);
            let slot = (c.y * PATCH_SIDE + c.x) as usize;
            if !inside || covered[slot] {
                return Err(TilingError::CorruptPatchData {
                    patch: index,
                    reason: format!("piece {k} leaves the square or overlaps"),
                });
            }
            covered[slot] = true;
        }
        pieces[k] = piece;
    }
    Ok(PatchLayout { pieces })
}

/// The deepest level a [`PatchRaster`] takes: `(10 · 2^10)²` cells of 4
/// bytes, 420 MB (level 12, which the pieces' own rasters reach, would be
/// 6.7 GB).
pub const MAX_PATCH_RASTER_LEVEL: u8 = 10;

/// The pieces of one level rasterised on the patch's cell grid at that
/// level: which piece owns each cell.
#[derive(Clone, Debug)]
pub struct PatchRaster {
    /// Cells per side: `10 · 2^level`.
    pub side: usize,
    /// Owner piece (index into the rasterised slice) of each cell, row-major
    /// from `y = 0`.
    pub owner: Vec<u32>,
}

impl PatchRaster {
    /// Rasterises `pieces` (all of `level`, at most
    /// [`MAX_PATCH_RASTER_LEVEL`]) and checks they tile the patch exactly:
    /// every cell covered once, none outside. A count of pieces that cannot
    /// tile it is refused before the raster is allocated.
    pub fn new(pieces: &[Pentomino], level: u8) -> Result<PatchRaster, TilingError> {
        if level > MAX_PATCH_RASTER_LEVEL {
            return Err(TilingError::RasterTooLarge { level });
        }
        let expected = PIECES_PER_PATCH << (2 * u32::from(level));
        if pieces.len() != expected {
            return Err(TilingError::WrongPieceCount {
                level,
                expected,
                found: pieces.len(),
            });
        }
        let side = (PATCH_SIDE as usize) << level;
        let mut owner = vec![u32::MAX; side * side];
        for (id, p) in pieces.iter().enumerate() {
            if p.level != level {
                return Err(TilingError::MixedLevels {
                    expected: level,
                    found: p.level,
                });
            }
            for c in p.cells() {
                let inside = (0..side as i64).contains(&c.x) && (0..side as i64).contains(&c.y);
                if !inside {
                    return Err(TilingError::NotATiling {
                        cell: c,
                        reason: "outside the patch",
                    });
                }
                let slot = c.y as usize * side + c.x as usize;
                if owner[slot] != u32::MAX {
                    return Err(TilingError::NotATiling {
                        cell: c,
                        reason: "covered twice",
                    });
                }
                owner[slot] = id as u32;
            }
        }
        if let Some(gap) = owner.iter().position(|&o| o == u32::MAX) {
            return Err(TilingError::NotATiling {
                cell: I64Vec2::new((gap % side) as i64, (gap / side) as i64),
                reason: "not covered",
            });
        }
        Ok(PatchRaster { side, owner })
    }

    /// The owner of cell `c`, or `None` outside the patch.
    pub fn owner_of(&self, c: I64Vec2) -> Option<u32> {
        let n = self.side as i64;
        if (0..n).contains(&c.x) && (0..n).contains(&c.y) {
            Some(self.owner[c.y as usize * self.side + c.x as usize])
        } else {
            None
        }
    }
}
