//! Nested indexing: the cell hierarchy on top of the face-local coordinates.
//!
//! At depth `d` each face is cut into `2^d × 2^d` cells; cell `(face, ix, iy)` — `ix = ⌊x·2^d⌋`,
//! `iy = ⌊y·2^d⌋`, clamped to `2^d − 1` on the `x = 1` / `y = 1` edges — has nested index
//! `face·4^d + interleave(ix, iy)` with the bits of `ix` in the even positions. This module owns
//! that mapping, the direction → index hash, and cell centres and vertices.

use core::f64::consts::PI;

use glam::DVec3;

use crate::face::{face_to_vec_unchecked, project, well_scaled};
use crate::{Error, FacePoint};

/// Deepest supported level: 12·4²⁹ cells (~6.4·10¹⁸), cell size ~0.4 milli-arcsecond.
pub const MAX_DEPTH: u8 = 29;

/// Number of cells at `depth`: `12·4^depth`. Saturates at `u64::MAX` for depths whose count does
/// not fit (only depths ≤ [`MAX_DEPTH`] are meaningful elsewhere in the crate).
pub fn n_cells(depth: u8) -> u64 {
    match 1u64.checked_shl(2 * u32::from(depth)) {
        Some(per_face) => per_face.saturating_mul(12),
        None => u64::MAX,
    }
}

/// Solid angle of every cell at `depth`, in steradians: `4π/(12·4^depth)` (HEALPix is equal-area).
pub fn cell_solid_angle(depth: u8) -> f64 {
    (PI / 3.0) * 0.25f64.powi(i32::from(depth))
}

/// Spreads the low 32 bits of `v` into the even bit positions of a `u64`.
#[inline]
const fn spread_bits(v: u32) -> u64 {
    let mut x = v as u64;
    x = (x | (x << 16)) & 0x0000_FFFF_0000_FFFF;
    x = (x | (x << 8)) & 0x00FF_00FF_00FF_00FF;
    x = (x | (x << 4)) & 0x0F0F_0F0F_0F0F_0F0F;
    x = (x | (x << 2)) & 0x3333_3333_3333_3333;
    x = (x | (x << 1)) & 0x5555_5555_5555_5555;
    x
}

/// Inverse of [`spread_bits`]: gathers the even bits of `v` into a `u32`.
#[inline]
const fn gather_bits(v: u64) -> u32 {
    let mut x = v & 0x5555_5555_5555_5555;
    x = (x | (x >> 1)) & 0x3333_3333_3333_3333;
    x = (x | (x >> 2)) & 0x0F0F_0F0F_0F0F_0F0F;
    x = (x | (x >> 4)) & 0x00FF_00FF_00FF_00FF;
    x = (x | (x >> 8)) & 0x0000_FFFF_0000_FFFF;
    x = (x | (x >> 16)) & 0x0000_0000_FFFF_FFFF;
    x as u32
}

#[inline]
fn check_depth(depth: u8) -> Result<(), Error> {
    if depth > MAX_DEPTH {
        Err(Error::InvalidDepth(depth))
    } else {
        Ok(())
    }
}

#[inline]
fn check_index(depth: u8, index: u64) -> Result<(), Error> {
    check_depth(depth)?;
    if index >= n_cells(depth) {
        Err(Error::InvalidIndex { depth, index })
    } else {
        Ok(())
    }
}

/// A cell as `(face, ix, iy)` at some depth: the face-local integer coordinates of the nested
/// scheme (`ix` along the south→east edge, `iy` along the south→west edge, both `< 2^depth`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct FaceCell {
    /// Base face, `0..12`.
    pub face: u8,
    /// Column along the south→east edge.
    pub ix: u32,
    /// Row along the south→west edge.
    pub iy: u32,
}

/// Nested index of cell `(face, ix, iy)` at `depth`.
///
/// Errors: [`Error::InvalidDepth`], [`Error::InvalidFace`], and
/// [`Error::InvalidCellCoordinates`] when `ix` or `iy` is not below `2^depth`.
pub fn nested_index(depth: u8, cell: FaceCell) -> Result<u64, Error> {
    check_depth(depth)?;
    if cell.face >= 12 {
        return Err(Error::InvalidFace(cell.face));
    }
    let side = 1u32 << depth;
    if cell.ix >= side || cell.iy >= side {
        return Err(Error::InvalidCellCoordinates {
            depth,
            ix: cell.ix,
            iy: cell.iy,
        });
    }
    Ok((u64::from(cell.face) << (2 * depth)) | spread_bits(cell.ix) | (spread_bits(cell.iy) << 1))
}

/// `(face, ix, iy)` of a nested index at `depth`. Errors on invalid depth or index.
pub fn face_cell(depth: u8, index: u64) -> Result<FaceCell, Error> {
    check_index(depth, index)?;
    Ok(face_cell_unchecked(depth, index))
}

#[inline]
pub(crate) fn face_cell_unchecked(depth: u8, index: u64) -> FaceCell {
    let in_face = index & ((1u64 << (2 * depth)) - 1);
    FaceCell {
        face: (index >> (2 * depth)) as u8,
        ix: gather_bits(in_face),
        iy: gather_bits(in_face >> 1),
    }
}

/// Cell coordinate `⌊c·2^depth⌋` of a face-local coordinate `c ∈ [0, 1]`, clamped to the face.
#[inline]
fn cell_coordinate(c: f64, side: f64, max: u32) -> u32 {
    // `as` saturates (and maps NaN to 0), so this never wraps; min() handles c = 1.
    ((c * side) as u32).min(max)
}

/// Nested index at `depth` of the cell containing face point `p`.
///
/// Errors: [`Error::InvalidDepth`], [`Error::InvalidFace`], [`Error::NonFinite`],
/// [`Error::OutOfFace`].
pub fn face_point_to_index(depth: u8, p: FacePoint) -> Result<u64, Error> {
    check_depth(depth)?;
    p.validate()?;
    Ok(index_of(depth, p.face, p.x, p.y))
}

#[inline]
fn index_of(depth: u8, face: u8, x: f64, y: f64) -> u64 {
    let side_u = 1u32 << depth;
    let side = f64::from(side_u);
    let ix = cell_coordinate(x, side, side_u - 1);
    let iy = cell_coordinate(y, side, side_u - 1);
    (u64::from(face) << (2 * depth)) | interleave(depth, ix, iy)
}

/// `spread_bits(ix) | spread_bits(iy) << 1` for `ix, iy < 2^depth`. Up to depth 16 both
/// coordinates are spread at once in the two 32-bit halves of one register (half the work);
/// the branch is on the depth, which a caller's loop keeps constant.
#[inline]
fn interleave(depth: u8, ix: u32, iy: u32) -> u64 {
    if depth <= 16 {
        let mut v = u64::from(ix) | (u64::from(iy) << 32);
        v = (v | (v << 8)) & 0x00FF_00FF_00FF_00FF;
        v = (v | (v << 4)) & 0x0F0F_0F0F_0F0F_0F0F;
        v = (v | (v << 2)) & 0x3333_3333_3333_3333;
        v = (v | (v << 1)) & 0x5555_5555_5555_5555;
        (v & 0xFFFF_FFFF) | ((v >> 32) << 1)
    } else {
        spread_bits(ix) | (spread_bits(iy) << 1)
    }
}

/// Nested index at `depth` of the cell containing direction `v` (any non-zero length).
///
/// Agrees with cdshealpix's `nested::hash` (boundary points belong to the cell owning its
/// south→east and south→west edges). Errors: [`Error::InvalidDepth`] for `depth > 29`,
/// [`Error::NonFinite`], [`Error::ZeroVector`].
#[inline]
pub fn hash(depth: u8, v: DVec3) -> Result<u64, Error> {
    check_depth(depth)?;
    let v = well_scaled(v)?;
    let (face, x, y) = project(v);
    Ok(index_of(depth, face, x, y))
}

/// Nested index together with the position `(dx, dy) ∈ [0, 1]²` of `v` inside its cell
/// (`dx` along the south→east edge, `dy` along the south→west edge). Errors as [`hash`].
pub fn hash_with_offset(depth: u8, v: DVec3) -> Result<(u64, f64, f64), Error> {
    check_depth(depth)?;
    let v = well_scaled(v)?;
    let (face, x, y) = project(v);
    let side_u = 1u32 << depth;
    let side = f64::from(side_u);
    let ix = cell_coordinate(x, side, side_u - 1);
    let iy = cell_coordinate(y, side, side_u - 1);
    let index = (u64::from(face) << (2 * depth)) | interleave(depth, ix, iy);
    let dx = (x * side - f64::from(ix)).clamp(0.0, 1.0);
    let dy = (y * side - f64::from(iy)).clamp(0.0, 1.0);
    Ok((index, dx, dy))
}

/// Face-local point at offset `(dx, dy)` (fractions of the cell side) from the south vertex of a
/// cell. `dx, dy` may be anywhere in `[0, 1]`; the result stays on the cell's face.
#[inline]
fn point_in_cell(depth: u8, cell: FaceCell, dx: f64, dy: f64) -> (f64, f64) {
    let inv_side = 1.0 / f64::from(1u32 << depth);
    (
        ((f64::from(cell.ix) + dx) * inv_side).min(1.0),
        ((f64::from(cell.iy) + dy) * inv_side).min(1.0),
    )
}

/// Unit direction of the centre of cell `index` at `depth` (the image of the centre of its
/// face-local square). Errors: [`Error::InvalidDepth`], [`Error::InvalidIndex`].
#[inline]
pub fn center(depth: u8, index: u64) -> Result<DVec3, Error> {
    check_index(depth, index)?;
    let cell = face_cell_unchecked(depth, index);
    let (x, y) = point_in_cell(depth, cell, 0.5, 0.5);
    Ok(face_to_vec_unchecked(cell.face, x, y))
}

/// Face-local centre of cell `index` at `depth`. Errors as [`center`].
pub fn center_face_point(depth: u8, index: u64) -> Result<FacePoint, Error> {
    check_index(depth, index)?;
    let cell = face_cell_unchecked(depth, index);
    let (x, y) = point_in_cell(depth, cell, 0.5, 0.5);
    Ok(FacePoint::new(cell.face, x, y))
}

/// Unit directions of the four vertices of cell `index` at `depth`, in the order
/// **south, east, north, west** — face-local `(ix, iy)`, `(ix+1, iy)`, `(ix+1, iy+1)`,
/// `(ix, iy+1)` over `2^depth` (the same order as cdshealpix's `vertices`).
/// Errors: [`Error::InvalidDepth`], [`Error::InvalidIndex`].
pub fn vertices(depth: u8, index: u64) -> Result<[DVec3; 4], Error> {
    check_index(depth, index)?;
    let cell = face_cell_unchecked(depth, index);
    let corner = |dx: f64, dy: f64| {
        let (x, y) = point_in_cell(depth, cell, dx, dy);
        face_to_vec_unchecked(cell.face, x, y)
    };
    Ok([
        corner(0.0, 0.0),
        corner(1.0, 0.0),
        corner(1.0, 1.0),
        corner(0.0, 1.0),
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bit_spreading_round_trips_and_interleaves() {
        for v in [0u32, 1, 2, 3, 0x1234_5678, u32::MAX, (1 << 29) - 1] {
            assert_eq!(gather_bits(spread_bits(v)), v);
            assert_eq!(spread_bits(v) & 0xAAAA_AAAA_AAAA_AAAA, 0);
        }
        assert_eq!(spread_bits(0b111), 0b10101);
    }

    #[test]
    fn both_interleavings_agree() {
        let mut s = 1u64;
        for _ in 0..10_000 {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let (ix, iy) = ((s >> 16) as u32 & 0xFFFF, (s >> 40) as u32 & 0xFFFF);
            let want = spread_bits(ix) | (spread_bits(iy) << 1);
            assert_eq!(interleave(16, ix, iy), want);
            assert_eq!(interleave(29, ix, iy), want);
        }
    }

    #[test]
    fn counts_and_areas() {
        assert_eq!(n_cells(0), 12);
        assert_eq!(n_cells(1), 48);
        assert_eq!(n_cells(29), 12 << 58);
        assert_eq!(n_cells(40), u64::MAX);
        assert_eq!(n_cells(255), u64::MAX);
        let total = cell_solid_angle(7) * n_cells(7) as f64;
        assert!((total - 4.0 * PI).abs() < 1e-12);
    }

    #[test]
    fn invalid_inputs_are_errors() {
        assert_eq!(hash(30, DVec3::X), Err(Error::InvalidDepth(30)));
        assert_eq!(hash(3, DVec3::ZERO), Err(Error::ZeroVector));
        assert_eq!(
            hash(3, DVec3::new(f64::NAN, 0.0, 1.0)),
            Err(Error::NonFinite)
        );
        assert_eq!(
            center(2, 192),
            Err(Error::InvalidIndex {
                depth: 2,
                index: 192
            })
        );
        assert!(center(2, 191).is_ok());
        assert_eq!(vertices(200, 0), Err(Error::InvalidDepth(200)));
        assert_eq!(
            nested_index(
                1,
                FaceCell {
                    face: 12,
                    ix: 0,
                    iy: 0
                }
            ),
            Err(Error::InvalidFace(12))
        );
        // The coordinates are named, not an index: (2, 0) at depth 1 would
        // have spread into face 1's first index, 4, a valid one.
        let err = nested_index(
            1,
            FaceCell {
                face: 0,
                ix: 2,
                iy: 0,
            },
        )
        .unwrap_err();
        assert_eq!(
            err,
            Error::InvalidCellCoordinates {
                depth: 1,
                ix: 2,
                iy: 0
            }
        );
        assert_eq!(
            err.to_string(),
            "cell (2, 0) is outside the 2×2 cells of a base face at depth 1"
        );
        assert!(matches!(
            nested_index(
                29,
                FaceCell {
                    face: 11,
                    ix: u32::MAX,
                    iy: u32::MAX
                }
            ),
            Err(Error::InvalidCellCoordinates { depth: 29, .. })
        ));
    }

    #[test]
    fn index_layout_is_face_major_with_x_in_even_bits() {
        let i = nested_index(
            2,
            FaceCell {
                face: 5,
                ix: 1,
                iy: 0,
            },
        )
        .unwrap();
        assert_eq!(i, 5 * 16 + 1);
        let j = nested_index(
            2,
            FaceCell {
                face: 5,
                ix: 0,
                iy: 1,
            },
        )
        .unwrap();
        assert_eq!(j, 5 * 16 + 2);
        assert_eq!(
            face_cell(2, j).unwrap(),
            FaceCell {
                face: 5,
                ix: 0,
                iy: 1
            }
        );
        // x = 1 clamps into the last column instead of overflowing into the next face.
        let p = FacePoint::new(0, 1.0, 1.0);
        assert_eq!(face_point_to_index(3, p).unwrap(), 63);
    }
}
