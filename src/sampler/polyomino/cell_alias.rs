//! Alias tables over the HEALPix cells of each cell of one level's tiling
//! lattice, for placing the point of a coarse pentomino in constant time.
//!
//! A level-L pentomino is the union of 5 cells of the (10·2^L)² lattice of
//! its face. At the coarse levels it is too large (about 100 HEALPix cells
//! across at level 0 and depth 9) for
//! [`place_in_pentomino`](super::place::place_in_pentomino) to scan, so
//! it would be placed by bisecting the summed-area table: some twenty
//! dependent cache misses, which at a few samples per call (the renderer's
//! case) were most of the sampler's time. Here each lattice cell has a
//! Walker–Vose alias table over the HEALPix cells it overlaps, each clipped to
//! it: the point's lattice cell is chosen by energy, then one alias lookup
//! chooses its HEALPix cell, and the point is uniform there. The alias
//! thresholds are 32-bit fixed point, so a cell's probability is exact to
//! 2^-32 of its lattice cell's mass.
//!
//! One level's tables hold an entry per clipped cell (26–33 MB at depth 9,
//! 7–11 MB at depth 8); each level is built on the first call that places a
//! pentomino of it, or ahead of time by `EnvSampler::prepare` for level 0.

use super::face_sat::{FaceSat, Placed, cell_span, clip_cell, positive};
use crate::prefetch::prefetch;
use crate::tiling::PATCH_SIDE;

/// The clipped HEALPix cells of one lattice cell: a block of entries. Every
/// face has the same grids, so the same blocks.
#[derive(Clone, Copy, Debug, Default)]
struct Block {
    /// Index of the block's first entry within its face's entries.
    offset: usize,
    /// The HEALPix cells `[i0, i0 + ni) × [j0, j0 + nj)` it overlaps.
    i0: usize,
    j0: usize,
    ni: usize,
    nj: usize,
}

/// One alias-table column: keep it when the fraction's 32 bits fall below
/// `threshold`, else take `alias` (both local to the block).
#[derive(Clone, Copy, Debug, Default)]
struct Entry {
    threshold: u32,
    alias: u32,
}

/// Alias tables for all 12 · (10·2^level)² cells of one level's lattice.
#[derive(Debug)]
pub struct LatticeCellAlias {
    /// HEALPix cells per face side.
    side: usize,
    /// Lattice cells per face side.
    lattice: usize,
    /// `blocks[cy · lattice + cx]`, the same on every face.
    blocks: Vec<Block>,
    /// Entries per face: face `f`'s block `b` starts at
    /// `f · per_face + b.offset`.
    per_face: usize,
    /// `energy[(face · lattice + cy) · lattice + cx]`: each lattice cell's.
    energy: Vec<f64>,
    entries: Vec<Entry>,
}

/// The bounds of cell (cx, cy) of a lattice of `lattice` cells per side, in
/// face coordinates.
fn lattice_bounds(lattice: usize, cx: usize, cy: usize) -> (f64, f64, f64, f64) {
    let l = lattice as f64;
    (
        cx as f64 / l,
        cy as f64 / l,
        (cx + 1) as f64 / l,
        (cy + 1) as f64 / l,
    )
}

/// Walker–Vose alias table of `masses` (non-negative, positive sum), in a
/// fixed order, so the table is the same on every build.
fn alias_table(masses: &[f64], total: f64, out: &mut [Entry]) {
    let m = masses.len();
    let scale = m as f64 / total;
    let mut p: Vec<f64> = masses.iter().map(|&x| x * scale).collect();
    let (mut small, mut large): (Vec<usize>, Vec<usize>) = (0..m).partition(|&k| p[k] < 1.0);
    while let (Some(&s), Some(&l)) = (small.last(), large.last()) {
        small.pop();
        out[s] = Entry {
            threshold: fixed_point(p[s]),
            alias: l as u32,
        };
        p[l] -= 1.0 - p[s];
        if p[l] < 1.0 {
            large.pop();
            small.push(l);
        }
    }
    // What is left holds a full column up to round-off: it keeps itself.
    for k in small.into_iter().chain(large) {
        out[k] = Entry {
            threshold: u32::MAX,
            alias: k as u32,
        };
    }
}

/// A probability in [0, 1] as 32-bit fixed point, rounded.
fn fixed_point(p: f64) -> u32 {
    (p.clamp(0.0, 1.0) * 4_294_967_296.0)
        .round()
        .min(u32::MAX as f64) as u32
}

impl LatticeCellAlias {
    /// Builds the tables of tiling level `level` from the summed-area
    /// tables' cells, one face per rayon task when `parallel` (the same
    /// tables either way). The sampler's lazy build inside a `OnceLock` is
    /// serial: it often runs from a rayon task, where a rayon join would let
    /// the waiting worker steal a task that re-enters the same lock (see
    /// [`HemisphereEnergy::prepare`](super::hemisphere::HemisphereEnergy::prepare)).
    pub fn new(sat: &FaceSat, level: u8, parallel: bool) -> Self {
        let side = sat.side();
        let lattice = PATCH_SIDE as usize * (1usize << level);
        let mut per_face = 0;
        let blocks: Vec<Block> = (0..lattice * lattice)
            .map(|k| {
                let b = lattice_bounds(lattice, k % lattice, k / lattice);
                let (i0, i1) = cell_span(b.0, b.2, side);
                let (j0, j1) = cell_span(b.1, b.3, side);
                let block = Block {
                    offset: per_face,
                    i0,
                    j0,
                    ni: i1 - i0,
                    nj: j1 - j0,
                };
                per_face += block.ni * block.nj;
                block
            })
            .collect();
        let mut entries = vec![Entry::default(); 12 * per_face];
        // One face's tables into its entries; returns its lattice cells'
        // energies.
        let build_face = |(face, entries): (usize, &mut [Entry])| -> Vec<f64> {
            let s = side as f64;
            let mut masses = Vec::new();
            blocks
                .iter()
                .enumerate()
                .map(|(k, block)| {
                    let bounds = lattice_bounds(lattice, k % lattice, k / lattice);
                    masses.clear();
                    for j in block.j0..block.j0 + block.nj {
                        for i in block.i0..block.i0 + block.ni {
                            let (x0, y0, x1, y1) = clip_cell(bounds, i, j, side);
                            let overlap = (x1 - x0).max(0.0) * (y1 - y0).max(0.0) * s * s;
                            masses.push(sat.cell_energy(face, i, j) * overlap);
                        }
                    }
                    let total: f64 = masses.iter().sum();
                    if positive(total) {
                        alias_table(&masses, total, &mut entries[block.offset..][..masses.len()]);
                    }
                    total
                })
                .collect()
        };
        let energy: Vec<Vec<f64>> = if parallel {
            use rayon::prelude::*;
            entries
                .par_chunks_mut(per_face)
                .enumerate()
                .map(build_face)
                .collect()
        } else {
            entries
                .chunks_mut(per_face)
                .enumerate()
                .map(build_face)
                .collect()
        };
        Self {
            side,
            lattice,
            blocks,
            per_face,
            energy: energy.concat(),
            entries,
        }
    }

    /// The energy of lattice cell (cx, cy) of `face` (0 outside the face).
    pub fn energy(&self, face: usize, cx: usize, cy: usize) -> f64 {
        self.cell(face, cx, cy).map_or(0.0, |(_, energy)| energy)
    }

    /// Lattice cell (cx, cy) of `face`: its block and its energy.
    fn cell(&self, face: usize, cx: usize, cy: usize) -> Option<(&Block, f64)> {
        if cx >= self.lattice || cy >= self.lattice {
            return None;
        }
        let k = cy * self.lattice + cx;
        let energy = *self.energy.get(face * self.lattice * self.lattice + k)?;
        Some((&self.blocks[k], energy))
    }

    /// A point in lattice cell (cx, cy) of `face` with density proportional
    /// to the importance, from uniform numbers in [0, 1): `u[0]` chooses the
    /// HEALPix cell, `u[1]` and `u[2]` place the point in it. `None` when the
    /// lattice cell holds no energy. (The sampler takes the three steps
    /// apart, over many points at once; see `PointBatch`.)
    #[cfg(test)]
    pub fn sample(
        &self,
        sat: &FaceSat,
        face: usize,
        cx: usize,
        cy: usize,
        u: [f64; 3],
    ) -> Option<Placed> {
        let draw = self.draw(face, cx, cy, u)?;
        let cell = self.cell_of(&draw);
        Some(self.finish(sat, &draw, cell))
    }

    /// `LatticeCellAlias::sample` (the tests' one-step draw) up to its read
    /// of the alias table, which is started here ([`prefetch`]) and made by
    /// [`LatticeCellAlias::cell_of`]: a caller placing several points
    /// draws them all first, so that their reads, each a likely miss to
    /// main memory (the tables are tens of megabytes), overlap.
    pub(super) fn draw(&self, face: usize, cx: usize, cy: usize, u: [f64; 3]) -> Option<AliasDraw> {
        let (block, energy) = self.cell(face, cx, cy)?;
        if !positive(energy) {
            return None;
        }
        let m = block.ni * block.nj;
        let column = u[0] * m as f64;
        let k = (column as usize).min(m - 1);
        let bits = ((column - k as f64) * 4_294_967_296.0) as u64;
        let entry = face * self.per_face + block.offset + k;
        prefetch(self.entries.get(entry)?);
        Some(AliasDraw {
            face: u8::try_from(face).ok()?,
            cx: u16::try_from(cx).ok()?,
            cy: u16::try_from(cy).ok()?,
            entry: u32::try_from(entry).ok()?,
            k: k as u32,
            // The fraction times 2^32, below 2^32 (as the threshold is at
            // most u32::MAX, a saturated 2^32 would compare the same).
            bits: bits.min(u64::from(u32::MAX)) as u32,
            u: [u[1], u[2]],
        })
    }

    /// The HEALPix cell `(i, j)` a draw chose: its column's, or its alias.
    pub(super) fn cell_of(&self, draw: &AliasDraw) -> (usize, usize) {
        let entry = self.entries[draw.entry as usize];
        let chosen = if draw.bits < entry.threshold {
            draw.k as usize
        } else {
            entry.alias as usize
        };
        let block = &self.blocks[usize::from(draw.cy) * self.lattice + usize::from(draw.cx)];
        (block.i0 + chosen % block.ni, block.j0 + chosen / block.ni)
    }

    /// The point of a draw in its chosen HEALPix cell `(i, j)`, uniform
    /// there (clipped to the lattice cell), with that cell's density.
    pub(super) fn finish(&self, sat: &FaceSat, draw: &AliasDraw, (i, j): (usize, usize)) -> Placed {
        let (x0, y0, x1, y1) = clip_cell(
            lattice_bounds(self.lattice, usize::from(draw.cx), usize::from(draw.cy)),
            i,
            j,
            self.side,
        );
        let s = self.side as f64;
        Placed {
            x: x0 + draw.u[0] * (x1 - x0),
            y: y0 + draw.u[1] * (y1 - y0),
            density: sat.cell_energy(usize::from(draw.face), i, j) * s * s,
        }
    }
}

/// A point of [`LatticeCellAlias::draw`] drawn but not yet placed: its
/// lattice cell, its alias-table column and the fraction that decides
/// between the column's cell and its alias, and the two numbers that
/// place it inside the chosen cell.
#[derive(Clone, Copy, Debug)]
pub(super) struct AliasDraw {
    /// Small fields (a lattice has at most 80 cells per side at level 3,
    /// a level's tables at most 2^32 entries), so that a batch of draws
    /// stays small.
    face: u8,
    cx: u16,
    cy: u16,
    /// Index of the column's entry in [`LatticeCellAlias::entries`].
    entry: u32,
    /// The column, local to its block.
    k: u32,
    /// The fraction within the column, 32-bit fixed point.
    bits: u32,
    u: [f64; 2],
}

impl AliasDraw {
    /// The face the point is on.
    pub(super) fn face(&self) -> usize {
        usize::from(self.face)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sat(depth: u8) -> FaceSat {
        FaceSat::from_cell_energies(depth, |i| {
            let h = i.wrapping_mul(0x9E37_79B9_7F4A_7C15).rotate_left(31);
            if h.is_multiple_of(6) {
                0.0
            } else {
                1.0 + (h % 89) as f64
            }
        })
    }

    #[test]
    fn alias_tables_reproduce_their_masses_exactly() {
        let masses = [0.0, 3.0, 1.0, 0.5, 0.0, 2.5, 1.0];
        let total: f64 = masses.iter().sum();
        let mut table = vec![Entry::default(); masses.len()];
        alias_table(&masses, total, &mut table);
        // Each column is worth 1/m; its threshold keeps a share, the rest
        // goes to its alias.
        let m = masses.len() as f64;
        let mut got = vec![0.0f64; masses.len()];
        for (k, e) in table.iter().enumerate() {
            let keep = e.threshold as f64 / 4_294_967_296.0;
            got[k] += keep / m;
            got[e.alias as usize] += (1.0 - keep) / m;
        }
        for (k, (&g, &w)) in got.iter().zip(&masses).enumerate() {
            assert!(
                (g - w / total).abs() < 1e-9,
                "cell {k}: {g} vs {}",
                w / total
            );
        }
    }

    #[test]
    fn lattice_cell_energies_match_the_summed_area_tables() {
        for (depth, level) in [(2u8, 0u8), (5, 0), (7, 0), (7, 2), (4, 3)] {
            let sat = sat(depth);
            let alias = LatticeCellAlias::new(&sat, level, level.is_multiple_of(2));
            let lattice = 10 << level;
            for face in [0usize, 6, 11] {
                for (cx, cy) in [(0, 0), (3, 7), (lattice - 1, lattice - 1), (lattice / 2, 0)] {
                    let b = lattice_bounds(lattice, cx, cy);
                    let want = sat.rect(face, b.0, b.1, b.2, b.3);
                    let got = alias.energy(face, cx, cy);
                    assert!(
                        (got - want).abs() <= 1e-12 * want.max(1.0),
                        "depth {depth} level {level} face {face} ({cx},{cy}): {got} vs {want}"
                    );
                }
            }
        }
    }

    #[test]
    fn samples_follow_the_density_inside_a_lattice_cell() {
        // 6.4 HEALPix cells per level-0 lattice cell, 3.2 per level-1 cell.
        for (level, cx, cy) in [(0u8, 2, 6), (1, 13, 5)] {
            check_density(level, cx, cy);
        }
    }

    fn check_density(level: u8, cx: usize, cy: usize) {
        let sat = sat(6);
        let alias = LatticeCellAlias::new(&sat, level, level.is_multiple_of(2));
        let face = 4;
        let b = lattice_bounds(10 << level, cx, cy);
        let bins = 8usize;
        let mut hist = vec![0usize; bins * bins];
        let n = 200_000;
        let mut state = 7u64;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..n {
            let p = alias
                .sample(&sat, face, cx, cy, [next(), next(), next()])
                .unwrap();
            assert!(
                p.x >= b.0 && p.x <= b.2 && p.y >= b.1 && p.y <= b.3,
                "{p:?}"
            );
            assert!(p.density > 0.0);
            assert_eq!(p.density, sat.density(face, p.x, p.y), "{p:?}");
            let bx = (((p.x - b.0) / (b.2 - b.0)) * bins as f64) as usize;
            let by = (((p.y - b.1) / (b.3 - b.1)) * bins as f64) as usize;
            hist[by.min(bins - 1) * bins + bx.min(bins - 1)] += 1;
        }
        let energy = alias.energy(face, cx, cy);
        let (w, h) = ((b.2 - b.0) / bins as f64, (b.3 - b.1) / bins as f64);
        for by in 0..bins {
            for bx in 0..bins {
                let (x0, y0) = (b.0 + bx as f64 * w, b.1 + by as f64 * h);
                let want = n as f64 * sat.rect(face, x0, y0, x0 + w, y0 + h) / energy;
                let got = hist[by * bins + bx] as f64;
                assert!(
                    (got - want).abs() <= 5.0 * want.sqrt() + 2.0,
                    "bin ({bx},{by}): {got} vs {want}"
                );
            }
        }
    }

    #[test]
    fn parallel_and_serial_builds_give_the_same_tables() {
        let sat = sat(6);
        for level in [0u8, 2] {
            let (a, b) = (
                LatticeCellAlias::new(&sat, level, true),
                LatticeCellAlias::new(&sat, level, false),
            );
            assert_eq!(a.entries.len(), b.entries.len());
            assert!(
                a.entries
                    .iter()
                    .zip(&b.entries)
                    .all(|(x, y)| { x.threshold == y.threshold && x.alias == y.alias })
            );
            assert!(
                a.blocks
                    .iter()
                    .zip(&b.blocks)
                    .all(|(x, y)| x.offset == y.offset)
            );
            assert!(
                a.energy
                    .iter()
                    .zip(&b.energy)
                    .all(|(x, y)| x.to_bits() == y.to_bits())
            );
        }
    }

    #[test]
    fn an_empty_lattice_cell_places_nothing() {
        let sat = FaceSat::from_cell_energies(4, |_| 0.0);
        let alias = LatticeCellAlias::new(&sat, 0, false);
        assert_eq!(alias.energy(3, 1, 1), 0.0);
        assert_eq!(alias.energy(3, 10, 1), 0.0, "outside the lattice");
        assert_eq!(alias.sample(&sat, 3, 1, 1, [0.5; 3]), None);
    }
}
