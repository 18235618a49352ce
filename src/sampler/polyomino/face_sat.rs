//! Exact rectangle integrals and conditional sampling of a piecewise-constant
//! importance over the 12 HEALPix base faces, in face-local coordinates.
//!
//! The pentomino tiling lives in face coordinates (x, y) ∈ \[0,1\]² with cells of
//! side 1/(10·2^L), which never align with the HEALPix grid of side 2^-d. A
//! summed-area table per face answers "energy inside this rectangle" with four
//! bilinear lookups, and because the importance is constant inside each HEALPix
//! cell (and the projection is equal-area), bilinear interpolation of the
//! prefix sums is *exact*, not an approximation. The same table gives each
//! cell's energy, from which `place.rs` and `cell_alias.rs` place points with
//! density exactly proportional to the importance, and it inverts the
//! marginal and conditional CDFs inside a rectangle, their fallback.

use crate::importance::cells::near_cell_edge;
use crate::tiling::{MAX_LEVEL, PATCH_SIDE, UNITS_PER_LEVEL0_CELL};
use glam::DVec2;

/// A coordinate's table cell and the fraction of the cell below it.
pub(super) type CellSplit = (usize, f64);

/// Per-face summed-area tables of cell energies at one HEALPix depth.
///
/// Its lookups take a base face index, which must be below 12: they are
/// the sampler's inner loop and do not check it, so a larger one panics,
/// as slice indexing does. Face coordinates are clamped to the unit
/// square.
#[derive(Clone, Debug)]
pub struct FaceSat {
    depth: u8,
    side: usize,
    /// 12 tables of (side+1)² prefix sums: `sums[face][j*(side+1) + i]` is the
    /// energy of cells [0,i)×[0,j) of that face (ix along x, iy along y).
    sums: Vec<f64>,
    total: f64,
    /// Each face's total, the last entry of its table, kept together: a
    /// call reads all 12, and read from the tables they were 12 cache lines.
    face_totals: [f64; 12],
    /// `1 / (PATCH_SIDE · 2^(MAX_LEVEL − depth))`: the reciprocal of a cell's
    /// width in patch units, for [`FaceSat::split_fixed`].
    inv_cell_units: f64,
}

/// A point placed inside a rectangle, with the importance density there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placed {
    pub x: f64,
    pub y: f64,
    /// Energy per unit face area of the cell the point falls in.
    pub density: f64,
}

impl FaceSat {
    /// Builds the tables from the energy of each nested cell at `depth`
    /// (`energy(index)` for index in 0..12·4^depth). Negative or non-finite
    /// energies count as 0. `depth` is at most HEALPix's 29 (and so below the
    /// tiling's `MAX_LEVEL`, which the split of exact patch-unit coordinates
    /// relies on).
    pub fn from_cell_energies(depth: u8, energy: impl Fn(u64) -> f64) -> Self {
        debug_assert!(depth <= MAX_LEVEL, "depth {depth}");
        let side = 1usize << depth;
        let stride = side + 1;
        let per_face = stride * stride;
        let mut sums = vec![0.0f64; 12 * per_face];
        let cells = (side * side) as u64;
        for face in 0..12usize {
            let table = &mut sums[face * per_face..(face + 1) * per_face];
            for iy in 0..side {
                let mut row = 0.0f64;
                for ix in 0..side {
                    let index = face as u64 * cells + interleave(ix as u32, iy as u32);
                    let e = energy(index);
                    row += if e.is_finite() && e > 0.0 { e } else { 0.0 };
                    table[(iy + 1) * stride + ix + 1] = table[iy * stride + ix + 1] + row;
                }
            }
        }
        let face_totals: [f64; 12] = std::array::from_fn(|f| sums[f * per_face + per_face - 1]);
        let total = face_totals.iter().sum();
        Self {
            depth,
            side,
            sums,
            total,
            face_totals,
            inv_cell_units: 1.0 / cell_units(depth) as f64,
        }
    }

    /// The HEALPix depth of the cells.
    pub fn depth(&self) -> u8 {
        self.depth
    }

    /// The energy of the whole sphere.
    pub fn total(&self) -> f64 {
        self.total
    }

    /// The energy of a whole face.
    #[inline]
    pub fn face_total(&self, face: usize) -> f64 {
        self.face_totals[face]
    }

    #[inline]
    fn table(&self, face: usize) -> &[f64] {
        let per_face = (self.side + 1) * (self.side + 1);
        &self.sums[face * per_face..(face + 1) * per_face]
    }

    /// The energy of \[0,x\]×\[0,y\] on `face`, exact for the piecewise-constant
    /// density. Coordinates are clamped to \[0,1\].
    #[inline]
    pub fn cumulative(&self, face: usize, x: f64, y: f64) -> f64 {
        self.interpolate(face, split(x, self.side), split(y, self.side))
    }

    /// [`FaceSat::cumulative`] at a point given exactly in patch units (the
    /// tests' reference for [`FaceSat::split_fixed`]).
    #[cfg(test)]
    pub(super) fn cumulative_fixed(&self, face: usize, x: i64, y: i64) -> f64 {
        self.interpolate(face, self.split_fixed(x), self.split_fixed(y))
    }

    /// The prefix sums of `face` at a point already split into its cells and
    /// fractions (`(i, fx)`, `(j, fy)`): [`FaceSat::cumulative`] for f64
    /// coordinates, and a deep piece's corners in exact patch units, split
    /// by [`FaceSat::split_fixed`] (its 6 corners share 3 x and 3 y values,
    /// so its energy splits each once). Bilinear interpolation of the prefix
    /// sums is the exact integral of a density that is constant inside the
    /// cell. Always inlined: called out of line, it cost bulk calls 172 of
    /// their 3,762 instructions per sample in call overhead.
    #[inline(always)]
    pub(super) fn interpolate(&self, face: usize, (i, fx): CellSplit, (j, fy): CellSplit) -> f64 {
        let t = self.table(face);
        let stride = self.side + 1;
        let s00 = t[j * stride + i];
        if fx == 0.0 && fy == 0.0 {
            return s00;
        }
        let i1 = (i + 1).min(self.side);
        let j1 = (j + 1).min(self.side);
        let s10 = t[j * stride + i1];
        let s01 = t[j1 * stride + i];
        let s11 = t[j1 * stride + i1];
        s00 + fx * (s10 - s00) + fy * (s01 - s00) + fx * fy * (s11 - s10 - s01 + s00)
    }

    /// A patch-unit coordinate's cell and the fraction inside it: the index
    /// is `⌊x / (PATCH_SIDE · 2^(MAX_LEVEL − depth))⌋`, as a shift and a
    /// division by the constant `PATCH_SIDE` (a multiplication), and the
    /// fraction is the exact remainder scaled once.
    #[inline]
    pub(super) fn split_fixed(&self, x: i64) -> CellSplit {
        let x = x.clamp(0, FACE_UNITS);
        let shift = u32::from(MAX_LEVEL - self.depth);
        let i = ((x >> shift) / LEVEL0_CELLS_PER_SIDE) as usize;
        if i >= self.side {
            return (self.side, 0.0);
        }
        let rest = x - ((i as i64 * LEVEL0_CELLS_PER_SIDE) << shift);
        (i, rest as f64 * self.inv_cell_units)
    }

    /// The cell holding the whole rectangle, if it lies inside one cell.
    #[inline]
    fn single_cell(&self, x0: f64, y0: f64, x1: f64, y1: f64) -> Option<(usize, usize)> {
        let side = self.side as f64;
        let (i0, i1) = ((x0 * side) as usize, (x1 * side) as usize);
        let (j0, j1) = ((y0 * side) as usize, (y1 * side) as usize);
        (i0 == i1 && j0 == j1 && i0 < self.side && j0 < self.side).then_some((i0, j0))
    }

    /// The energy of the rectangle \[x0,x1\]×\[y0,y1\] on `face` (≥ 0).
    #[inline]
    pub fn rect(&self, face: usize, x0: f64, y0: f64, x1: f64, y1: f64) -> f64 {
        // Deep pentominoes often lie inside one cell: density × area, one read.
        if let Some((i, j)) = self.single_cell(x0, y0, x1, y1) {
            let area = (x1 - x0) * (y1 - y0) * (self.side * self.side) as f64;
            return self.cell_energy(face, i, j) * area;
        }
        let e = self.cumulative(face, x1, y1)
            - self.cumulative(face, x0, y1)
            - self.cumulative(face, x1, y0)
            + self.cumulative(face, x0, y0);
        e.max(0.0)
    }

    /// The energy per unit face area at (x, y).
    pub fn density(&self, face: usize, x: f64, y: f64) -> f64 {
        let ix = cell_of(x, self.side);
        let iy = cell_of(y, self.side);
        self.cell_energy(face, ix, iy) * (self.side * self.side) as f64
    }

    /// Whether the face point `xy` lies within
    /// [`EDGE_MARGIN`](crate::importance::cells::EDGE_MARGIN) of an edge of
    /// its cell (face edges included; [`near_cell_edge`]).
    #[inline]
    pub(super) fn near_cell_edge(&self, xy: DVec2) -> bool {
        near_cell_edge(xy.x, xy.y, self.side as f64)
    }

    /// Cells per face side.
    #[inline]
    pub(super) fn side(&self) -> usize {
        self.side
    }

    /// Rows `iy` and `iy + 1` of `face`'s prefix sums (`side + 1` entries
    /// each), from which [`row_cell_energy`] reads the cells of row `iy`.
    #[inline]
    pub(super) fn row_pair(&self, face: usize, iy: usize) -> (&[f64], &[f64]) {
        let stride = self.side + 1;
        let t = &self.table(face)[iy * stride..(iy + 2) * stride];
        t.split_at(stride)
    }

    /// The energy of cell (ix, iy) of `face` (≥ 0).
    #[inline]
    pub(super) fn cell_energy(&self, face: usize, ix: usize, iy: usize) -> f64 {
        let (lower, upper) = self.row_pair(face, iy);
        row_cell_energy(lower, upper, ix)
    }

    /// Starts loading what [`FaceSat::cell_energy`] of cell (ix, iy) reads
    /// (a hint, see [`crate::prefetch`]). The offsets are those of
    /// [`FaceSat::row_pair`] within `table(face)`, worked out directly:
    /// through `row_pair`'s slices an n = 4 call took about 1,200 more
    /// instructions.
    #[inline]
    pub(super) fn prefetch_cell(&self, face: usize, ix: usize, iy: usize) {
        let stride = self.side + 1;
        let lower = (face * stride + iy) * stride + ix;
        for start in [lower, lower + stride] {
            if let Some(pair) = self.sums.get(start..start + 2) {
                crate::prefetch::prefetch_slice(pair);
            }
        }
    }

    /// Places a point in \[x0,x1\]×\[y0,y1\] with density proportional to the
    /// importance, from two uniform numbers in [0,1). `None` when the rectangle
    /// holds no energy.
    pub fn sample_in_rect(
        &self,
        face: usize,
        (x0, y0, x1, y1): (f64, f64, f64, f64),
        u1: f64,
        u2: f64,
    ) -> Option<Placed> {
        if let Some((i, j)) = self.single_cell(x0, y0, x1, y1) {
            // Constant density: uniform in the rectangle.
            let density = self.cell_energy(face, i, j) * (self.side * self.side) as f64;
            if !positive(density) {
                return None;
            }
            return Some(Placed {
                x: x0 + u1 * (x1 - x0),
                y: y0 + u2 * (y1 - y0),
                density,
            });
        }
        let side = self.side as f64;
        // Marginal in x: M(x) = F(x,y1) − F(x,y0), piecewise linear in x with
        // knots on cell boundaries.
        let marginal = |x: f64| self.cumulative(face, x, y1) - self.cumulative(face, x, y0);
        let m0 = marginal(x0);
        let m1 = marginal(x1);
        let mass = m1 - m0;
        if !positive(mass) {
            return None;
        }
        let x = invert_piecewise_linear(&marginal, x0, x1, m0 + u1 * mass, side);
        // Conditional in y inside the column of x: ∂F/∂x is piecewise linear in y.
        let ix = cell_of(x, self.side);
        let column = |y: f64| {
            let (j, fy) = split(y, self.side);
            let t = self.table(face);
            let stride = self.side + 1;
            let d = |j: usize| t[j * stride + ix + 1] - t[j * stride + ix];
            let dj = d(j);
            if fy == 0.0 {
                dj
            } else {
                dj + fy * (d((j + 1).min(self.side)) - dj)
            }
        };
        let c0 = column(y0);
        let c1 = column(y1);
        let cmass = c1 - c0;
        if !positive(cmass) {
            // The sampled column is empty only through round-off at its edge:
            // fall back to the rectangle's own mass distribution in y.
            let ymarg = |y: f64| self.cumulative(face, x1, y) - self.cumulative(face, x0, y);
            let a = ymarg(y0);
            let b = ymarg(y1);
            let y = invert_piecewise_linear(&ymarg, y0, y1, a + u2 * (b - a), side);
            return Some(Placed {
                x,
                y,
                density: self.density(face, x, y),
            });
        }
        let y = invert_piecewise_linear(&column, y0, y1, c0 + u2 * cmass, side);
        Some(Placed {
            x,
            y,
            density: self.density(face, x, y),
        })
    }
}

/// The energy of cell `ix` of a row, from the row's lower and upper prefix
/// sums ([`FaceSat::row_pair`]), ≥ 0. The one formula for a cell's energy,
/// so that the mass a cell is drawn with and the density its sample
/// reports are the same number.
#[inline]
pub(super) fn row_cell_energy(lower: &[f64], upper: &[f64], ix: usize) -> f64 {
    (upper[ix + 1] - lower[ix + 1] - upper[ix] + lower[ix]).max(0.0)
}

/// Whether `x` is a positive number (false for NaN): the guard for "this
/// region holds energy".
#[inline]
pub fn positive(x: f64) -> bool {
    x > 0.0
}

/// The tiling's level-0 cells per face side (a patch covers a face), the
/// constant divisor of [`FaceSat::split_fixed`].
const LEVEL0_CELLS_PER_SIDE: i64 = PATCH_SIDE as i64;

/// A face's width in patch units (`frame::PATCH_UNITS` as an integer).
const FACE_UNITS: i64 = LEVEL0_CELLS_PER_SIDE * UNITS_PER_LEVEL0_CELL;

/// A cell's width in patch units at HEALPix depth `depth` (≤ [`MAX_LEVEL`]).
fn cell_units(depth: u8) -> i64 {
    LEVEL0_CELLS_PER_SIDE << (MAX_LEVEL - depth)
}

/// Splits a face coordinate into a cell index and the fraction inside it.
#[inline]
fn split(x: f64, side: usize) -> CellSplit {
    let s = (x.clamp(0.0, 1.0)) * side as f64;
    let i = (s as usize).min(side);
    let f = if i == side { 0.0 } else { s - i as f64 };
    (i, f)
}

/// The cells `[i0, i1)` of `side` per unit that overlap `[lo, hi]` with
/// positive length (at least one; a degenerate `[1, 1]` gets the last).
#[inline]
pub(super) fn cell_span(lo: f64, hi: f64, side: usize) -> (usize, usize) {
    let s = side as f64;
    let i0 = ((lo.clamp(0.0, 1.0) * s) as usize).min(side - 1);
    let i1 = ceil_index(hi.clamp(0.0, 1.0) * s).clamp(i0 + 1, side);
    (i0, i1)
}

/// [`cell_span`] from exact patch units (`lo ≤ hi` in `[0, FACE_UNITS]`,
/// clamped there) at table depth `depth` (≤ [`MAX_LEVEL`]): exactly the
/// cells the interval overlaps with positive length (at least one; a
/// degenerate interval at the face's end gets the last), without the
/// slivers of zero width that the rounding of face coordinates can add at
/// a cell edge. A table cell is `10 · 2^(31 − depth)` units wide, so its
/// index is a shift and a division by the constant 10.
#[inline]
pub(super) fn fixed_cell_span(lo: i64, hi: i64, depth: u8) -> (usize, usize) {
    let side = 1u64 << depth;
    let shift = u32::from(MAX_LEVEL - depth);
    // `max` and `min` rather than `clamp`, here and for `i1` below: with
    // `clamp` a bulk sample took about 70 more instructions (callgrind,
    // 3,453 against 3,381), though these bounds are constants, and `i1`'s
    // bounds, known only at run time, cost `clamp` a check and a branch.
    #[allow(clippy::manual_clamp)]
    let (lo, hi) = (
        lo.max(0).min(FACE_UNITS) as u64,
        hi.max(0).min(FACE_UNITS) as u64,
    );
    let cell = (LEVEL0_CELLS_PER_SIDE as u64) << shift;
    let i0 = ((lo >> shift) / LEVEL0_CELLS_PER_SIDE as u64).min(side - 1);
    let i1 = (((hi + cell - 1) >> shift) / LEVEL0_CELLS_PER_SIDE as u64)
        .max(i0 + 1)
        .min(side);
    (i0 as usize, i1 as usize)
}

/// `x.ceil() as usize` for 0 ≤ x < 2^52 (0 for NaN), in a few instructions:
/// compiled for baseline x86-64, which has no SSE4.1 rounding instruction,
/// `ceil` is a call into compiler-builtins' soft version (about 2 % of a
/// small call's instructions, all from here).
#[inline]
fn ceil_index(x: f64) -> usize {
    let t = x as usize; // truncation, the floor for x ≥ 0
    t + usize::from((t as f64) < x)
}

/// Cell (i, j) of `side` per unit clipped to `bounds` (x0, y0, x1, y1).
#[inline]
pub(super) fn clip_cell(
    bounds: (f64, f64, f64, f64),
    i: usize,
    j: usize,
    side: usize,
) -> (f64, f64, f64, f64) {
    let s = side as f64;
    (
        bounds.0.max(i as f64 / s),
        bounds.1.max(j as f64 / s),
        bounds.2.min((i + 1) as f64 / s),
        bounds.3.min((j + 1) as f64 / s),
    )
}

/// The cell containing a face coordinate (x = 1 belongs to the last cell).
#[inline]
fn cell_of(x: f64, side: usize) -> usize {
    ((x.clamp(0.0, 1.0) * side as f64) as usize).min(side - 1)
}

/// Solves `f(x) = target` for a non-decreasing `f`, linear between the knots
/// k/side, on [lo, hi]: bisection over the knots, then one linear solve.
fn invert_piecewise_linear(
    f: &dyn Fn(f64) -> f64,
    lo: f64,
    hi: f64,
    target: f64,
    side: f64,
) -> f64 {
    // Knots strictly inside (lo, hi).
    let first = (lo * side).floor() as i64 + 1;
    let last = (hi * side).ceil() as i64 - 1;
    let (mut a, mut b) = (lo, hi);
    if first <= last {
        let (mut klo, mut khi) = (first - 1, last + 1); // virtual knots lo and hi
        let knot = |k: i64| {
            if k < first {
                lo
            } else if k > last {
                hi
            } else {
                k as f64 / side
            }
        };
        while khi - klo > 1 {
            let mid = klo + (khi - klo) / 2;
            if f(knot(mid)) <= target {
                klo = mid;
            } else {
                khi = mid;
            }
        }
        a = knot(klo);
        b = knot(khi);
    }
    let fa = f(a);
    let fb = f(b);
    let x = if fb > fa {
        a + (target - fa) / (fb - fa) * (b - a)
    } else {
        a
    };
    x.clamp(a, b)
}

/// Bit-interleaves (ix, iy) into a nested index: ix in the even bits.
#[inline]
pub fn interleave(ix: u32, iy: u32) -> u64 {
    fn spread(v: u32) -> u64 {
        let mut x = v as u64;
        x = (x | (x << 16)) & 0x0000_FFFF_0000_FFFF;
        x = (x | (x << 8)) & 0x00FF_00FF_00FF_00FF;
        x = (x | (x << 4)) & 0x0F0F_0F0F_0F0F_0F0F;
        x = (x | (x << 2)) & 0x3333_3333_3333_3333;
        x = (x | (x << 1)) & 0x5555_5555_5555_5555;
        x
    }
    spread(ix) | (spread(iy) << 1)
}

#[cfg(test)]
mod tests;

#[cfg(test)]
mod single_cell_tests {
    use super::*;

    #[test]
    fn a_rectangle_inside_one_cell_is_sampled_uniformly_with_its_density() {
        let sat = FaceSat::from_cell_energies(3, |i| 1.0 + i as f64);
        let r = (0.51, 0.52, 0.55, 0.56); // inside cell (4, 4) of 8×8
        let p = sat.sample_in_rect(2, r, 0.25, 0.75).unwrap();
        assert!(
            (p.x - 0.52).abs() < 1e-15 && (p.y - 0.55).abs() < 1e-15,
            "{p:?}"
        );
        assert_eq!(p.density, sat.density(2, 0.53, 0.54));
        let e = sat.rect(2, r.0, r.1, r.2, r.3);
        assert!((e - p.density * 0.04 * 0.04).abs() < 1e-12 * e);
    }
}
