//! One P-pentomino of the hierarchy: exact fixed-point geometry (reference
//! point, basis vectors, cells), the base-4 code that becomes its sampling
//! threshold, its structural index, and its subdivision into 4 children.
//!
//! Conventions:
//! - The canonical P occupies the cells [`P_CELLS`] =
//!   `{(0,0), (1,0), (0,1), (1,1), (0,2)}` of the box `[0,2] × [0,3]`; its
//!   reference point is the canonical `(0, 0)`.
//! - Coordinates are integers in units of `2^-31` of a level-0 cell, so a
//!   10×10 seed patch spans `[0, 10·2^31]²` and a level-`L` cell is
//!   `2^(31−L)` units wide. Depth is limited to [`MAX_LEVEL`] = 31.
//! - A canonical position `k = (k1, k2)` maps to
//!   `origin + k1·v1 + k2·v2`, with `(v1, v2)` the orientation applied to
//!   the axis vectors scaled by the cell size.
//! - Codes are left-concatenated base-4 digits: a child's code is
//!   `parent.code + digit · 4^parent.level`, so the newest digit is the most
//!   significant and `code / 4^level ∈ [0, 1)` is the threshold.

use super::TilingError;
use super::rules::oriented_rules;
use super::symmetry::Symmetry;
use crate::structure::StructuralIndex;
use glam::{DVec2, I64Vec2, IVec2};

/// The 5 cells of the canonical P-pentomino (lower-left corners).
pub const P_CELLS: [IVec2; 5] = [
    IVec2::new(0, 0),
    IVec2::new(1, 0),
    IVec2::new(0, 1),
    IVec2::new(1, 1),
    IVec2::new(0, 2),
];

/// The deepest level: a level-31 cell is one fixed-point unit wide.
pub const MAX_LEVEL: u8 = 31;

/// How many levels below itself a piece (or a patch) can be rasterised:
/// `4^12` cells per level-0 cell is the most that is sensible to hold.
pub const MAX_RASTER_DEPTH: u8 = 12;

/// Fixed-point units per level-0 cell.
pub const UNITS_PER_LEVEL0_CELL: i64 = 1 << MAX_LEVEL;

/// The cells of the P in orientation `s`, relative to its reference point.
pub const fn oriented_cells(s: Symmetry) -> [IVec2; 5] {
    [
        s.apply_cell(P_CELLS[0]),
        s.apply_cell(P_CELLS[1]),
        s.apply_cell(P_CELLS[2]),
        s.apply_cell(P_CELLS[3]),
        s.apply_cell(P_CELLS[4]),
    ]
}

/// Whether the canonical position `(k1, k2)` lies in the canonical P (the
/// union of its 5 half-open unit cells `[i, i+1) × [j, j+1)`).
pub fn canonical_contains(k1: f64, k2: f64) -> bool {
    if !(k1.is_finite() && k2.is_finite()) {
        return false;
    }
    let (i, j) = (k1.floor(), k2.floor());
    (0.0..=1.0).contains(&i) && (0.0..=2.0).contains(&j) && !(i == 1.0 && j == 2.0)
}

/// The code digit of child `ordinal` of a parent with structural index
/// `parent_index`: its rank among its siblings, from the void-and-cluster
/// rank table of the offline optimisation ([`crate::tables::ranks`]). The
/// geometric child order (see [`super::rules`](mod@super::rules)) stays fixed.
#[inline]
pub fn code_digit(parent_index: StructuralIndex, ordinal: usize) -> u64 {
    u64::from(crate::tables::ranks().digit(parent_index, ordinal))
}

/// One P-pentomino at some level of the hierarchy.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Pentomino {
    /// Subdivision level; 0 for the 20 pieces of a seed patch.
    pub level: u8,
    /// Subdivision scheme attribute: the production rule (0 or 1) used to
    /// split this piece.
    pub scheme: u8,
    /// Orientation: the symmetry taking the canonical P to this piece.
    pub orientation: Symmetry,
    /// Reference point (image of the canonical `(0, 0)`), fixed point.
    pub origin: I64Vec2,
    /// Base-4 code, one digit per level, newest digit most significant.
    pub code: u64,
    /// Structural index (row of the production table).
    pub structural_index: StructuralIndex,
}

impl Pentomino {
    /// Width of one cell of this piece's level, in fixed-point units.
    pub fn cell_size(&self) -> i64 {
        1i64 << self.cell_shift()
    }

    /// log₂ of [`Pentomino::cell_size`]: a coordinate's cell is
    /// `coordinate >> cell_shift()`, the floor of its division by the cell
    /// size (an arithmetic shift, where `/` by a size known only at run time
    /// is a hardware division, tens of cycles on current x86 CPUs).
    #[inline]
    pub fn cell_shift(&self) -> u32 {
        u32::from(MAX_LEVEL - self.level.min(MAX_LEVEL))
    }

    /// The basis vectors `(v1, v2)`: the canonical axes under the
    /// orientation, one cell long.
    pub fn basis(&self) -> (I64Vec2, I64Vec2) {
        let s = self.cell_size();
        (
            self.orientation.apply_i64(I64Vec2::new(s, 0)),
            self.orientation.apply_i64(I64Vec2::new(0, s)),
        )
    }

    /// Whether the piece includes a reflection (its chirality).
    pub fn is_mirrored(&self) -> bool {
        self.orientation.is_reflection()
    }

    /// The exact patch position of the canonical lattice point `k`.
    pub fn lattice_point(&self, k: IVec2) -> I64Vec2 {
        let (v1, v2) = self.basis();
        self.origin + v1 * k.x as i64 + v2 * k.y as i64
    }

    /// The patch position (fixed-point units, as f64) of the canonical
    /// position `(k1, k2)`: `origin + k1·v1 + k2·v2`.
    pub fn position(&self, k1: f64, k2: f64) -> DVec2 {
        let (v1, v2) = self.basis();
        self.origin.as_dvec2() + v1.as_dvec2() * k1 + v2.as_dvec2() * k2
    }

    /// Whether the canonical position `(k1, k2)` lies inside the P shape.
    pub fn contains(k1: f64, k2: f64) -> bool {
        canonical_contains(k1, k2)
    }

    /// Whether the exact patch point `p` lies inside this piece (half-open
    /// cells, so every point of a tiling is in exactly one piece).
    pub fn contains_point(&self, p: I64Vec2) -> bool {
        let s = self.cell_size();
        let cell = I64Vec2::new(p.x.div_euclid(s), p.y.div_euclid(s));
        self.cells().contains(&cell)
    }

    /// Area in cells of its own level (always 5).
    pub fn area_cells(&self) -> u32 {
        5
    }

    /// The reference point in cells of this piece's level.
    pub fn origin_cells(&self) -> I64Vec2 {
        let s = self.cell_size();
        I64Vec2::new(self.origin.x.div_euclid(s), self.origin.y.div_euclid(s))
    }

    /// The 5 cells covered, as lower-left corners in cells of its level.
    pub fn cells(&self) -> [I64Vec2; 5] {
        let o = self.origin_cells();
        P_CELLS.map(|c| o + self.orientation.apply_cell_i64(c.as_i64vec2()))
    }

    /// Rasterises the piece at a level at or below its own: the
    /// `5·4^(level − self.level)` cells it covers there (at most
    /// [`MAX_RASTER_DEPTH`] levels down).
    pub fn cells_at(&self, level: u8) -> Result<Vec<I64Vec2>, TilingError> {
        if level < self.level {
            return Err(TilingError::RasterAboveLevel {
                piece_level: self.level,
                level,
            });
        }
        if level > MAX_LEVEL {
            return Err(TilingError::TooDeep { level });
        }
        if level - self.level > MAX_RASTER_DEPTH {
            return Err(TilingError::RasterTooLarge { level });
        }
        let k = 1i64 << (level - self.level);
        let mut out = Vec::with_capacity(5 * (k * k) as usize);
        for c in self.cells() {
            for dy in 0..k {
                for dx in 0..k {
                    out.push(I64Vec2::new(c.x * k + dx, c.y * k + dy));
                }
            }
        }
        Ok(out)
    }

    /// The code as a binary fraction, left-aligned (0.64 fixed point): the
    /// threshold `code / 4^level` is `threshold_digits() / 2^64`, exactly.
    pub fn threshold_digits(&self) -> u64 {
        match self.level {
            0 => 0,
            // Levels past 32 cannot be built (see `children`); no panic here.
            level => self.code << 64u32.saturating_sub(2 * u32::from(level)),
        }
    }

    /// The threshold `code / 4^level`, in `[0, 1)` exactly; rounded to f64
    /// it is 1.0 for the last codes of levels 27 and deeper (use
    /// [`Pentomino::threshold_digits`] for the exact fraction).
    pub fn threshold(&self) -> f64 {
        self.code as f64 / 4f64.powi(i32::from(self.level))
    }

    /// Starts loading the table rows [`Pentomino::children`] reads for this
    /// piece (its production rule's and its code digits'), for a caller
    /// that knows ahead of time that it will subdivide it. A hint: it
    /// changes no result.
    #[inline]
    pub(crate) fn prefetch_children(&self) {
        crate::structure::prefetch_children_of(self.structural_index);
        crate::tables::ranks().prefetch(self.structural_index);
    }

    /// The 4 children, in the fixed geometric order of the production rule
    /// of this piece's scheme, each carrying its code and structural index.
    /// Fails past [`MAX_LEVEL`], on an unknown scheme, or on a structural
    /// index outside the production table.
    pub fn children(&self) -> Result<[Pentomino; 4], TilingError> {
        if self.level >= MAX_LEVEL {
            return Err(TilingError::TooDeep {
                level: self.level.saturating_add(1),
            });
        }
        let children =
            oriented_rules()
                .get(usize::from(self.scheme))
                .ok_or(TilingError::UnknownScheme {
                    scheme: self.scheme,
                })?[usize::from(self.orientation.index())];
        let child_indices = crate::structure::try_children_of(self.structural_index)?;
        let digits = crate::tables::ranks().digits(self.structural_index);
        let child_size = self.cell_size() / 2;
        // 4^level as a shift: the new digit's place, 2·level ≤ 60 bits up.
        let place = 2 * u32::from(self.level);
        Ok(std::array::from_fn(|i| {
            let child = children[i];
            Pentomino {
                level: self.level + 1,
                scheme: child.scheme,
                orientation: child.orientation,
                origin: self.origin + child.offset.as_i64vec2() * child_size,
                code: self.code + (u64::from(digits[i]) << place),
                structural_index: child_indices[i],
            }
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tiling::rules;

    /// The prefetch is a hint: any structural index, one outside the
    /// production table included, is accepted without a read or a panic,
    /// and the subdivision's answer is the same after it.
    #[test]
    fn prefetching_children_changes_nothing() {
        let patch = &crate::tiling::seed_patches()[3];
        let piece = patch.pieces[7];
        let before = piece.children().unwrap();
        piece.prefetch_children();
        assert_eq!(piece.children().unwrap(), before);
        let outside = Pentomino {
            structural_index: crate::structure::hierarchy().index_count() as StructuralIndex,
            ..piece
        };
        outside.prefetch_children();
        assert!(
            outside.children().is_err(),
            "an index past the table is refused"
        );
    }

    /// The table-driven subdivision is the production rule's definition:
    /// each child's orientation is the parent's composed with the rule's,
    /// its origin the parent's plus the rule's origin under the parent's
    /// orientation, in child cells, and its code the parent's plus its rank
    /// digit times 4^level; for both schemes, every orientation, negative
    /// and positive origins, and levels up to the last that subdivides.
    #[test]
    fn children_follow_the_production_rules() {
        let indices = crate::structure::hierarchy().index_count() as StructuralIndex;
        let mut checked = 0;
        for scheme in 0..2u8 {
            for orientation in Symmetry::ALL {
                for level in [0u8, 1, 7, 19, MAX_LEVEL - 1] {
                    let size = 1i64 << (MAX_LEVEL - level);
                    let parent = Pentomino {
                        level,
                        scheme,
                        orientation,
                        origin: I64Vec2::new(3 * size, -5 * size),
                        code: (1u64 << (2 * u32::from(level))) - 1,
                        structural_index: (u32::from(level) * 7 + u32::from(scheme)) % indices,
                    };
                    let children = parent.children().unwrap();
                    let rule = &rules()[usize::from(scheme)];
                    let child_indices =
                        crate::structure::try_children_of(parent.structural_index).unwrap();
                    for (i, child) in children.iter().enumerate() {
                        let rc = rule.children[i];
                        let expected = Pentomino {
                            level: level + 1,
                            scheme: rc.scheme,
                            orientation: orientation.compose(rc.orientation),
                            origin: parent.origin
                                + orientation.apply_i64(rc.origin.as_i64vec2()) * (size / 2),
                            code: parent.code
                                + code_digit(parent.structural_index, i)
                                    * 4u64.pow(u32::from(level)),
                            structural_index: child_indices[i],
                        };
                        assert_eq!(*child, expected, "scheme {scheme}, {orientation:?}, {i}");
                        checked += 1;
                    }
                }
            }
        }
        assert_eq!(checked, 2 * 8 * 5 * 4);
    }

    /// The shift gives each coordinate's cell: the quotient of the division
    /// it replaced for the non-negative coordinates of a patch or face, and
    /// below 0 the floor (as `div_euclid`; `/` would truncate), at every
    /// level, with the cell size itself checked against its formula.
    #[test]
    fn cell_shift_is_the_division_by_the_cell_size() {
        for level in 0..=MAX_LEVEL + 2 {
            let p = Pentomino {
                level,
                scheme: 0,
                orientation: Symmetry::IDENTITY,
                origin: I64Vec2::ZERO,
                code: 0,
                structural_index: StructuralIndex::default(),
            };
            let size = p.cell_size();
            assert_eq!(size, 1i64 << (MAX_LEVEL - level.min(MAX_LEVEL)));
            let patch = 10 * UNITS_PER_LEVEL0_CELL;
            for x in [0, 1, size - 1, size, size + 1, 3 * size, patch - 1, patch] {
                assert_eq!(x >> p.cell_shift(), x / size, "level {level}, x = {x}");
            }
            for x in [-1, -size, -size - 1, -patch] {
                assert_eq!(
                    x >> p.cell_shift(),
                    x.div_euclid(size),
                    "level {level}, x = {x}"
                );
            }
        }
    }

    #[test]
    fn canonical_containment_matches_cells() {
        for j in 0..3 {
            for i in 0..2 {
                let inside = P_CELLS.contains(&IVec2::new(i, j));
                assert_eq!(canonical_contains(i as f64 + 0.5, j as f64 + 0.5), inside);
            }
        }
        assert!(!canonical_contains(-0.01, 0.5));
        assert!(!canonical_contains(0.5, 3.0));
        assert!(!canonical_contains(f64::NAN, 0.5));
    }
}
