//! Density placement: a point inside an accepted pentomino (the union of
//! its two face rectangles) with density exactly proportional to the
//! importance.
//!
//! The importance is constant inside each HEALPix cell of the summed-area
//! table, so the pentomino is a union of clipped cells, each uniform: the
//! point goes into one of them, chosen by mass, uniformly. Most pieces of a
//! large call overlap at most [`FEW_CELLS`] of them, which are enumerated
//! ([`place_by_cells`]). A small pentomino spans at most [`MAX_CELLS`] of
//! them: a row of them is chosen by its mass, from the table's prefix sums
//! along the row, then a cell of that row ([`place_by_rows`]). A coarse one
//! (tiling levels 0–3) chooses one of its 5 lattice cells by energy, then
//! that lattice cell's alias table ([`place_by_alias`], tables in
//! [`super::cell_alias`]). Inverting the marginal and conditional CDFs of
//! the summed-area table ([`FaceSat::sample_in_rect`]) remains as the
//! fallback for a piece that none covers, which no table depth up to 9
//! produces. All four give the same distribution.

use super::cell_alias::{AliasDraw, LatticeCellAlias};
#[cfg(test)]
use super::face_sat::cell_span;
use super::face_sat::{FaceSat, Placed, clip_cell, fixed_cell_span, positive, row_cell_energy};
use super::frame::{FixedRect, PatchFrame, PieceRects, Rect};
use crate::sampler::warp::uniform_f64 as uniform;
use crate::tiling::Pentomino;

/// The most clipped cells of a pentomino placed by a row and a cell
/// ([`place_by_rows`]); past it, the alias tables take it. 96 covers the
/// level-3 pieces at depth 8 (the shipped probes' depth) and the level-4
/// pieces at depth 9 (up to 80 cells), so that the alias tables are needed
/// for levels 0–2 and 0–3. In bulk calls on the courtyard probe it was 4–10 %
/// faster than 48, with which the level-3 pieces went through the alias
/// tables (measured when the cells were enumerated one by one, before
/// [`place_by_rows`] chose a row first).
const MAX_CELLS: usize = 96;

/// The HEALPix cells `([i0, i1), [j0, j1))` each rectangle overlaps.
type Spans = [((usize, usize), (usize, usize)); 2];

#[cfg(test)]
fn spans(side: usize, rects: &[Rect; 2]) -> Spans {
    rects.map(|r| (cell_span(r.0, r.2, side), cell_span(r.1, r.3, side)))
}

/// The HEALPix cells of a table of depth `depth` that each rectangle
/// overlaps with positive area, from the rectangles' exact coordinates
/// ([`fixed_cell_span`]).
#[inline]
fn fixed_spans(depth: u8, fixed: &[FixedRect; 2]) -> Spans {
    fixed.map(|r| {
        (
            fixed_cell_span(r[0], r[2], depth),
            fixed_cell_span(r[1], r[3], depth),
        )
    })
}

/// The fewest cells of a table of side `2^depth` that a level-`level`
/// pentomino's two rectangles overlap, wherever it lies: a level-`level` cell
/// is `w = 2^(depth − level) / 10` table cells wide, and a side of length
/// `w` (the fifth cell) or `2w` (the block) overlaps at least `⌈w⌉` or
/// `⌈2w⌉` of them, and at least 1 ([`fixed_spans`] counts exactly the
/// cells overlapped).
#[inline]
fn fewest_cells(depth: u8, level: u8) -> usize {
    let (block, cell) = match depth.checked_sub(level) {
        Some(k) if k < 60 => {
            let q = 1usize << k;
            ((2 * q).div_ceil(10), q.div_ceil(10))
        }
        Some(_) => (usize::MAX / 4, usize::MAX / 4),
        None => (1, 1),
    };
    block
        .saturating_mul(block)
        .saturating_add(cell.saturating_mul(cell))
}

/// How many cells the spans hold.
#[inline]
fn cell_count(spans: &Spans) -> usize {
    spans
        .iter()
        .map(|((i0, i1), (j0, j1))| (i1 - i0) * (j1 - j0))
        .sum()
}

/// Density placement in an accepted piece (`rects` on `frame`'s face, of
/// energy `energy`): one of its clipped table cells by mass when there are
/// at most [`FEW_CELLS`], a row of its cells and a cell of that row when
/// there are at most [`MAX_CELLS`]; else through `alias()`, the lattice cells'
/// alias tables of the piece's level, when there are some (asked for only
/// then, since they are built on first use); else by inverting the
/// summed-area table's CDFs.
/// `None` when the piece holds no energy.
pub(super) fn place_in_pentomino<'a>(
    sat: &FaceSat,
    frame: PatchFrame,
    piece: &Pentomino,
    rects: &PieceRects,
    energy: f64,
    alias: impl FnOnce() -> Option<&'a LatticeCellAlias>,
    rng: &mut dyn rand::Rng,
) -> Option<Placing<'a>> {
    let face = usize::from(frame.face);
    // The coarse levels always overlap more than MAX_CELLS cells, so their
    // spans are not worked out just to say so.
    let many = fewest_cells(sat.depth(), piece.level) > MAX_CELLS;
    debug_assert!(!many || cell_count(&fixed_spans(sat.depth(), &rects.fixed)) > MAX_CELLS);
    let known = (!many).then(|| fixed_spans(sat.depth(), &rects.fixed));
    if known.is_none_or(|s| cell_count(&s) > MAX_CELLS)
        && let Some(alias) = alias()
    {
        return place_by_alias(alias, face, piece, &rects.fixed, rng)
            .map(|draw| Placing::Alias(PendingAlias { table: alias, draw }));
    }
    let spans = known.unwrap_or_else(|| fixed_spans(sat.depth(), &rects.fixed));
    let u = three_uniforms(rng);
    place_in_cells(sat, face, &rects.face, &spans, energy, u).map(Placing::Placed)
}

/// What [`place_in_pentomino`] gives: a placed point, or one drawn from a
/// lattice cell's alias table whose table read is under way.
#[derive(Clone, Copy, Debug)]
pub(super) enum Placing<'a> {
    Placed(Placed),
    Alias(PendingAlias<'a>),
}

/// A point drawn from a lattice cell's alias table (see
/// [`LatticeCellAlias::draw`]), to be placed by [`PendingAlias::place`].
#[derive(Clone, Copy, Debug)]
pub(super) struct PendingAlias<'a> {
    table: &'a LatticeCellAlias,
    draw: AliasDraw,
}

impl PendingAlias<'_> {
    /// The HEALPix cell the draw chose, read from its table, its density's
    /// summed-area rows then started loading. A caller placing several
    /// points asks this of all of them before [`PendingAlias::place`], so
    /// that both reads overlap.
    pub(super) fn chosen_cell(&self, sat: &FaceSat) -> (usize, usize) {
        let (i, j) = self.table.cell_of(&self.draw);
        sat.prefetch_cell(self.draw.face(), i, j);
        (i, j)
    }

    /// The point in the cell [`PendingAlias::chosen_cell`] said.
    pub(super) fn place(&self, sat: &FaceSat, cell: (usize, usize)) -> Placed {
        self.table.finish(sat, &self.draw, cell)
    }

    /// The point, its table reads made one after the other.
    pub(super) fn place_now(&self, sat: &FaceSat) -> Placed {
        self.place(sat, self.table.cell_of(&self.draw))
    }
}

/// Three uniform numbers in [0, 1) from two draws: `u[0]`, which chooses
/// among cells by mass, with 53 bits; `u[1]` and `u[2]`, which place the
/// point inside the chosen cell (or along a rectangle's marginals), with 32
/// bits each from one draw, a resolution of 2^-32 of a cell, far below an
/// f32 direction's. (One draw fewer per point: 45 instructions of a
/// point's few hundred at n = 4.)
#[inline]
fn three_uniforms(rng: &mut dyn rand::Rng) -> [f64; 3] {
    const INV_2_32: f64 = 1.0 / 4_294_967_296.0;
    let u0 = uniform(rng);
    let r = rng.next_u64();
    [
        u0,
        (r >> 32) as f64 * INV_2_32,
        (r & 0xFFFF_FFFF) as f64 * INV_2_32,
    ]
}

/// The most table rows [`place_by_rows`] keeps running masses for. A
/// pentomino's block is square and its cell half as wide, so the
/// [`MAX_CELLS`] cells of a piece it places span at most about 16 rows.
const MAX_ROWS: usize = 24;

/// Places a point in the union of the two disjoint rectangles `rects` of
/// `face` (overlapping the cells `spans`), with density proportional to the
/// importance, from three uniform numbers in [0, 1): `u[0]` chooses where,
/// `u[1]` and `u[2]` place the point there. The cells one by one
/// ([`place_by_cells`]) up to [`FEW_CELLS`], a row and then a cell
/// ([`place_by_rows`]) up to [`MAX_CELLS`]; past it, or where that falls
/// back, the CDF inversion, for which `energy` is the pentomino's energy as
/// the caller knows it. `None` when the pentomino holds no energy.
fn place_in_cells(
    sat: &FaceSat,
    face: usize,
    rects: &[Rect; 2],
    spans: &Spans,
    energy: f64,
    u: [f64; 3],
) -> Option<Placed> {
    let cells = cell_count(spans);
    if cells <= FEW_CELLS {
        return place_by_cells(sat, face, rects, spans, u);
    }
    if cells <= MAX_CELLS
        && let Some(placed) = place_by_rows(sat, face, rects, spans, u)
    {
        return placed;
    }
    place_by_inversion(sat, face, rects, energy, u)
}

/// The most clipped cells [`place_by_cells`] enumerates one by one. Most
/// pieces of a bulk call overlap 2–6 table cells (75 % of them in a bulk call
/// on the courtyard probe), for which a row's prefix-sum mass
/// ([`place_by_rows`]) costs more reads than its cells' own energies.
const FEW_CELLS: usize = 8;

/// [`place_in_cells`] for at most [`FEW_CELLS`] clipped cells: each cell's
/// mass is its energy times its clipped area, and `u[0]` picks the first
/// cell, in row order, whose running mass passes it, the same cell a scan
/// by rows picks up to round-off at the boundaries. `None` when the
/// pentomino holds no energy.
fn place_by_cells(
    sat: &FaceSat,
    face: usize,
    rects: &[Rect; 2],
    spans: &Spans,
    u: [f64; 3],
) -> Option<Placed> {
    debug_assert!(cell_count(spans) <= FEW_CELLS, "{spans:?}");
    let side = sat.side();
    // side is a power of two, so k·inv is k/side exactly.
    let inv = 1.0 / side as f64;
    // (rectangle, column, row, energy) of each clipped cell, and the running
    // masses.
    let mut cells = [(0usize, 0usize, 0usize, 0.0f64); FEW_CELLS];
    let mut running = [0.0f64; FEW_CELLS];
    let mut count = 0;
    let mut total = 0.0f64;
    for (k, (&r, &((i0, i1), (j0, j1)))) in rects.iter().zip(spans).enumerate() {
        for j in j0..j1 {
            let height = overlap(r.1, r.3, j, inv);
            let (lower, upper) = sat.row_pair(face, j);
            for i in i0..i1 {
                let width = overlap(r.0, r.2, i, inv);
                let energy = row_cell_energy(lower, upper, i);
                let mass = energy * width * height;
                if positive(mass) {
                    total += mass;
                }
                if count < FEW_CELLS {
                    cells[count] = (k, i, j, energy);
                    running[count] = total;
                    count += 1;
                }
            }
        }
    }
    if !positive(total) {
        return None;
    }
    let (k, i, j, energy) = cells[first_past(&running[..count], u[0] * total)];
    let (x0, y0, x1, y1) = clip_cell(rects[k], i, j, side);
    Some(Placed {
        x: x0 + u[1] * (x1 - x0),
        y: y0 + u[2] * (y1 - y0),
        density: energy * (side * side) as f64,
    })
}

/// [`place_in_cells`] by a row of clipped cells, chosen by its mass, and
/// then a cell of that row: the row's mass is its prefix sum along x at the
/// rectangle's right edge minus at its left (8 reads), so the cost is rows
/// plus columns, not their product. `u[0]` makes both choices, rescaled to
/// the chosen row, so that the cell is the one a scan of every cell in row
/// order would pick, up to round-off at the boundaries. `Some(None)` when
/// the pentomino holds no energy; `None` when the rows cannot place it:
/// more than [`MAX_ROWS`] of them, or a chosen row whose mass was round-off
/// of the prefix sums with no cell of positive mass (reached with the
/// probability of that round-off, about 1e-16 of the face's energy, over
/// the piece's mass).
fn place_by_rows(
    sat: &FaceSat,
    face: usize,
    rects: &[Rect; 2],
    spans: &Spans,
    u: [f64; 3],
) -> Option<Option<Placed>> {
    let rows: usize = spans.iter().map(|(_, (j0, j1))| j1 - j0).sum();
    if rows > MAX_ROWS {
        return None;
    }
    let side = sat.side();
    // side is a power of two, so k·inv is k/side exactly.
    let inv = 1.0 / side as f64;
    let s = side as f64;
    // Running masses of the rows, in span order, empty rows included (they
    // never hold the first running mass past the target), so that a row's
    // place in the order gives back which row it is.
    let mut running = [0.0f64; MAX_ROWS];
    let mut count = 0;
    let mut total = 0.0f64;
    for (&r, &((i0, i1), (j0, j1))) in rects.iter().zip(spans) {
        // The first and last columns' covered fractions start at `fa` and
        // end at `fb` (cell widths).
        let (a, b) = (i0, i1 - 1);
        let fa = (r.0 * s - a as f64).clamp(0.0, 1.0);
        let fb = (r.2 * s - b as f64).clamp(0.0, 1.0);
        for j in j0..j1 {
            let height = overlap(r.1, r.3, j, inv);
            let (lower, upper) = sat.row_pair(face, j);
            // Cells a..b of the row, whole: the row's prefix sums at b and a.
            let whole = (upper[b] - lower[b]) - (upper[a] - lower[a]);
            let ends =
                fb * row_cell_energy(lower, upper, b) - fa * row_cell_energy(lower, upper, a);
            let mass = (whole + ends) * height;
            if positive(mass) {
                total += mass;
            }
            running[count] = total;
            count += 1;
        }
    }
    if !positive(total) {
        return Some(None);
    }
    let target = u[0] * total;
    let chosen = first_past(&running[..count], target);
    let before = if chosen == 0 {
        0.0
    } else {
        running[chosen - 1]
    };
    // Where the target falls inside the chosen row, in [0, 1].
    let within = ((target - before) / (running[chosen] - before)).clamp(0.0, 1.0);
    // Back from the place in the order to the rectangle and the row.
    let mut rest = chosen;
    for (&r, &((i0, i1), (j0, j1))) in rects.iter().zip(spans) {
        if rest >= j1 - j0 {
            rest -= j1 - j0;
            continue;
        }
        let j = j0 + rest;
        let (lower, upper) = sat.row_pair(face, j);
        // The row's clipped cells by mass (its height is common to them):
        // their total, then the first whose running mass passes the target.
        let cell_mass = |i: usize| {
            let w = overlap(r.0, r.2, i, inv);
            let mass = row_cell_energy(lower, upper, i) * w;
            if positive(mass) { mass } else { 0.0 }
        };
        let row_total: f64 = (i0..i1).map(cell_mass).sum();
        if !positive(row_total) {
            return None;
        }
        let target = within * row_total;
        let (mut sum, mut last) = (0.0, i0);
        let mut i = None;
        for c in i0..i1 {
            let mass = cell_mass(c);
            if mass > 0.0 {
                last = c;
            }
            sum += mass;
            if sum > target {
                i = Some(c);
                break;
            }
        }
        // Round-off past the end falls on the last cell that holds mass.
        let i = i.unwrap_or(last);
        let (x0, y0, x1, y1) = clip_cell(r, i, j, side);
        return Some(Some(Placed {
            x: x0 + u[1] * (x1 - x0),
            y: y0 + u[2] * (y1 - y0),
            density: sat.cell_energy(face, i, j) * (side * side) as f64,
        }));
    }
    Some(None)
}

/// How much of the table cell `k` (of width `inv`) the interval `[lo, hi]`
/// covers, along one axis.
#[inline]
fn overlap(lo: f64, hi: f64, k: usize, inv: f64) -> f64 {
    (hi.min((k + 1) as f64 * inv) - lo.max(k as f64 * inv)).max(0.0)
}

/// The first entry of the running masses `running` past `target`; round-off
/// past the end falls on the last entry that adds mass.
#[inline]
fn first_past(running: &[f64], target: f64) -> usize {
    running.iter().position(|&c| c > target).unwrap_or_else(|| {
        (0..running.len())
            .rev()
            .find(|&k| k == 0 || running[k] > running[k - 1])
            .unwrap_or(0)
    })
}

/// The large-pentomino path: one rectangle by its share of `energy`, then the
/// summed-area table's CDF inversion inside it.
fn place_by_inversion(
    sat: &FaceSat,
    face: usize,
    rects: &[Rect; 2],
    energy: f64,
    u: [f64; 3],
) -> Option<Placed> {
    let e0 = sat.rect(face, rects[0].0, rects[0].1, rects[0].2, rects[0].3);
    let r = if u[0] * energy < e0 {
        rects[0]
    } else {
        rects[1]
    };
    sat.sample_in_rect(face, r, u[1], u[2])
}

/// Density placement in a coarse piece (its rectangles `fixed` on `face`):
/// one of its 5 lattice cells by energy, then a draw from that cell's alias
/// table (`alias`, of the piece's level), to be placed by the caller.
fn place_by_alias(
    alias: &LatticeCellAlias,
    face: usize,
    piece: &Pentomino,
    fixed: &[FixedRect; 2],
    rng: &mut dyn rand::Rng,
) -> Option<AliasDraw> {
    // A lattice cell's index is a face coordinate over the cell size, as a
    // shift rather than a division (8 distinct quotients per point, each
    // tens of cycles). The coordinates are exact multiples of the cell size
    // (and non-negative), so the shift is the quotient exactly.
    let shift = piece.cell_shift();
    // The piece's lattice cells and their running energies.
    let mut cells = [(0usize, 0usize); 5];
    let mut running = [0.0f64; 5];
    let mut count = 0;
    let mut total = 0.0;
    for r in fixed {
        debug_assert!(
            r.iter().all(|&c| c >= 0 && c % piece.cell_size() == 0),
            "{r:?}"
        );
        for cy in r[1] >> shift..r[3] >> shift {
            for cx in r[0] >> shift..r[2] >> shift {
                let (cx, cy) = (cx as usize, cy as usize);
                if count < cells.len() {
                    total += alias.energy(face, cx, cy);
                    cells[count] = (cx, cy);
                    running[count] = total;
                    count += 1;
                }
            }
        }
    }
    let target = uniform(rng) * total;
    if count == 0 {
        return None;
    }
    let (cx, cy) = cells[first_past(&running[..count], target)];
    let u = three_uniforms(rng);
    alias.draw(face, cx, cy, u)
}

#[cfg(test)]
mod tests;
