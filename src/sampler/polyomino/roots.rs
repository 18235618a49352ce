//! The ranks of the level-0 pieces: the least significant part of every
//! threshold. Level-0 codes are all 0, so without a rank all 20 roots of a
//! patch (and the 12 faces' patches) would share one threshold; the ranks
//! order them farthest-point first within the patch and across the faces,
//! so any prefix of the order is spread evenly. Also what a call reads of
//! a face's roots ([`Roots`]): their pieces, ranks and lattice cells, from
//! which each root's energy and side of the horizon follow.

use super::frame;
use super::horizon::{Cap, Side, side_of_cells};
use crate::tiling::{PATCH_SIDE, Pentomino, SeedPatch, Symmetry, UNITS_PER_LEVEL0_CELL};
use glam::{DVec3, I64Vec2, IVec2};
use std::sync::OnceLock;

/// Level-0 lattice cells per patch (and face) side.
const SIDE: usize = PATCH_SIDE as usize;

/// The 20 level-0 pieces of one face's patch, with their ranks, and the
/// face's level-0 lattice cells, from which a root's energy and its side of
/// the horizon follow (read as the walk reaches each root: a call at small
/// `n` passes over most of a face's roots, and over the rest of a face once
/// no point of the systematic cursor can fall in it).
#[derive(Clone, Copy)]
pub(super) struct Roots<'a> {
    pub(super) pieces: &'a [Pentomino],
    pub(super) ranks: &'a [u8; 20],
    /// `by_rank[r]`: the root of rank `r`, the inverse of `ranks`.
    pub(super) by_rank: &'a [u8; 20],
    /// Each root's 5 lattice cells on the face (`cy · 10 + cx`), under the
    /// patch's symmetry.
    pub(super) cells: &'a [[u8; 5]; 20],
    /// The face's 100 lattice cells' energies (padded to 256, so that a
    /// `u8` index is always in bounds) and bounding caps.
    pub(super) cell_energy: &'a [f64; 256],
    pub(super) cell_caps: &'a [Cap; 256],
    /// The sum of the face's cell energies, as the roots' energies add up.
    pub(super) face_energy: f64,
    /// The visiting order of the roots (systematic acceptance only; else
    /// the patch's own order).
    pub(super) order: Option<&'a RootOrder>,
}

/// The visiting order of one patch's roots under one symmetry (systematic
/// acceptance), with the roots' face cells, pieces and ranks copied into
/// that order, so that the root scan reads them in sequence rather than
/// through the order, and a call finds everything a face's roots need in
/// 280 bytes (5 or 6 cache lines, which it prefetches) rather than in three
/// tables, the pieces' alone 800 bytes.
#[derive(Clone, Copy, Debug)]
pub(super) struct RootOrder {
    /// `cells[j]`: the face cells of the root visited `j`-th, `order[j]`.
    pub(super) cells: [[u8; 5]; 20],
    /// `roots[j]`: root `order[j]` itself, packed.
    roots: [PackedRoot; 20],
    /// `ranks[j]`: the rank of root `order[j]` within its patch.
    pub(super) ranks: [u8; 20],
}

/// A level-0 pentomino in 8 bytes: its code is 0 and its origin a point of
/// the level-0 lattice, a few cells from the patch.
#[derive(Clone, Copy, Debug, Default)]
struct PackedRoot {
    scheme: u8,
    orientation: u8,
    /// The origin in level-0 cells.
    origin: [i8; 2],
    structural_index: u32,
}

impl PackedRoot {
    /// `piece` packed, if it is a level-0 piece whose origin is a lattice
    /// point within an `i8` of cells (every seed patch's are).
    fn new(piece: &Pentomino) -> Option<Self> {
        let cell = |u: i64| match u % UNITS_PER_LEVEL0_CELL {
            0 => i8::try_from(u / UNITS_PER_LEVEL0_CELL).ok(),
            _ => None,
        };
        if piece.level != 0 || piece.code != 0 {
            return None;
        }
        Some(Self {
            scheme: piece.scheme,
            orientation: piece.orientation.index(),
            origin: [cell(piece.origin.x)?, cell(piece.origin.y)?],
            structural_index: piece.structural_index,
        })
    }

    fn unpack(&self) -> Pentomino {
        Pentomino {
            level: 0,
            scheme: self.scheme,
            orientation: Symmetry::from_index(self.orientation),
            origin: I64Vec2::new(
                i64::from(self.origin[0]) * UNITS_PER_LEVEL0_CELL,
                i64::from(self.origin[1]) * UNITS_PER_LEVEL0_CELL,
            ),
            code: 0,
            structural_index: self.structural_index,
        }
    }
}

impl RootOrder {
    /// `order` over `patch`'s roots, whose face cells are `cells` and
    /// ranks `ranks` (in patch order). `None` if a root does not pack (no
    /// seed patch has one).
    pub(super) fn new(
        order: [u8; 20],
        patch: &SeedPatch,
        cells: &[[u8; 5]; 20],
        ranks: &[u8; 20],
    ) -> Option<Self> {
        let mut roots = [PackedRoot::default(); 20];
        for (root, &k) in roots.iter_mut().zip(&order) {
            *root = PackedRoot::new(patch.pieces.get(usize::from(k))?)?;
        }
        Some(Self {
            cells: order.map(|k| cells[usize::from(k)]),
            roots,
            ranks: order.map(|k| ranks[usize::from(k)]),
        })
    }

    /// The root visited `j`-th.
    #[inline]
    pub(super) fn root(&self, j: usize) -> Pentomino {
        self.roots[j].unpack()
    }
}

impl Roots<'_> {
    /// The energy of root `k`: the sum of its 5 lattice cells'.
    #[inline]
    pub(super) fn energy(&self, k: usize) -> f64 {
        self.cells_energy(&self.cells[k])
    }

    /// The energy of a root whose face cells are `cells`.
    #[inline]
    pub(super) fn cells_energy(&self, cells: &[u8; 5]) -> f64 {
        cells
            .iter()
            .map(|&c| self.cell_energy[usize::from(c)])
            .sum()
    }

    /// A root whose face cells are `cells` against a horizon (HEALPix-frame
    /// normal), from its cells' caps. The systematic scan passes the copy of
    /// the cells in its [`RootOrder`], which it has just read, rather than
    /// [`Roots::cells`]: a table of its own, picked at random per call, so
    /// a cache miss of its own.
    #[inline]
    pub(super) fn side(&self, cells: &[u8; 5], normal: DVec3) -> Side {
        side_of_cells(
            cells
                .iter()
                .map(|&c| self.cell_caps[usize::from(c)].side(normal)),
        )
    }
}

/// The level-0 lattice cells (`cy · 10 + cx`) of each of a patch's 20
/// pieces, in the patch's own frame: a root's energy is the sum of its 5
/// cells', read from a per-face table of 100 that stays in cache.
pub(super) fn root_cells(patch: &SeedPatch) -> [[u8; 5]; 20] {
    let frame = frame::PatchFrame {
        face: 0,
        symmetry: Symmetry::IDENTITY,
    };
    std::array::from_fn(|k| {
        let mut cells = [0u8; 5];
        let mut count = 0;
        for r in frame.fixed_rects(&patch.pieces[k]) {
            for cy in r[1] / UNITS_PER_LEVEL0_CELL..r[3] / UNITS_PER_LEVEL0_CELL {
                for cx in r[0] / UNITS_PER_LEVEL0_CELL..r[2] / UNITS_PER_LEVEL0_CELL {
                    if let Some(cell) = cells.get_mut(count) {
                        *cell = (cy as usize * SIDE + cx as usize) as u8;
                        count += 1;
                    }
                }
            }
        }
        cells
    })
}

/// [`root_cells`] of `patch` mapped onto the face under each symmetry
/// (`map`, from [`symmetric_cells`]), `[symmetry][piece]`: a call reads a
/// root's face cells directly, without the symmetry's table in between.
pub(super) fn framed_root_cells(
    patch: &SeedPatch,
    map: &[[u8; SIDE * SIDE]; 8],
) -> [[[u8; 5]; 20]; 8] {
    let cells = root_cells(patch);
    std::array::from_fn(|s| cells.map(|root| root.map(|c| map[s][usize::from(c)])))
}

/// `symmetric_cells()[s][c]`: the lattice cell that cell `c` (`cy · 10 + cx`)
/// becomes under symmetry `s` about the patch centre, as
/// [`frame::PatchFrame`] maps the patch onto its face.
pub(super) fn symmetric_cells() -> [[u8; SIDE * SIDE]; 8] {
    let half = PATCH_SIDE / 2;
    std::array::from_fn(|s| {
        let symmetry = Symmetry::from_index(s as u8);
        std::array::from_fn(|c| {
            let cell = IVec2::new((c % SIDE) as i32, (c / SIDE) as i32) - IVec2::splat(half);
            let image = symmetry.apply_cell(cell) + IVec2::splat(half);
            (image.y as usize * SIDE + image.x as usize) as u8
        })
    })
}

/// Farthest-point order of `points` (starting nearest to `start`): each next
/// point is the one farthest from all chosen so far, which spreads any prefix
/// of the order evenly, like void-and-cluster ranks.
pub(super) fn farthest_point_order<const N: usize>(points: &[DVec3; N], start: DVec3) -> [u8; N] {
    let mut chosen = [false; N];
    let mut rank = [0u8; N];
    let mut dist = [f64::INFINITY; N];
    let mut next = (0..N)
        .min_by(|&a, &b| {
            points[a]
                .distance(start)
                .total_cmp(&points[b].distance(start))
        })
        .unwrap_or(0);
    for r in 0..N {
        chosen[next] = true;
        rank[next] = r as u8;
        for i in 0..N {
            dist[i] = dist[i].min(points[i].distance(points[next]));
        }
        next = (0..N)
            .filter(|&i| !chosen[i])
            .max_by(|&a, &b| dist[a].total_cmp(&dist[b]).then(b.cmp(&a)))
            .unwrap_or(0);
    }
    rank
}

/// Ranks of the 20 level-0 pieces of a patch. Level-0 codes are all 0, so
/// without a rank every root would share one threshold and be accepted or
/// rejected together; the rank becomes the least significant part of each
/// piece's threshold.
pub fn root_ranks(patch: &SeedPatch) -> [u8; 20] {
    let centroids = patch.pieces.map(|p| {
        let c = p.position(crate::tables::P_CENTROID.x, crate::tables::P_CENTROID.y);
        DVec3::new(c.x, c.y, 0.0) / frame::PATCH_UNITS
    });
    farthest_point_order(&centroids, DVec3::new(0.5, 0.5, 0.0))
}

/// Ranks of the 12 base faces, farthest-point ordered on the sphere.
pub(super) fn face_ranks() -> [u8; 12] {
    let centres = std::array::from_fn(|f| healpix::center(0, f as u64).unwrap_or(DVec3::Z));
    farthest_point_order(&centres, DVec3::Z)
}

/// Every distinct set of face lattice cells a root covers, over all seed
/// patches and symmetries (each sorted): at most the 576 placements of a
/// P-pentomino in the 10 × 10 lattice, against 163,840 roots.
pub(super) fn distinct_root_cells() -> &'static [[u8; 5]] {
    static CELLS: OnceLock<Vec<[u8; 5]>> = OnceLock::new();
    CELLS.get_or_init(|| {
        let map = symmetric_cells();
        let mut all: Vec<[u8; 5]> = crate::tiling::seed_patches()
            .iter()
            .flat_map(|patch| framed_root_cells(patch, &map))
            .flatten()
            .map(|mut cells| {
                cells.sort_unstable();
                cells
            })
            .collect();
        all.sort_unstable();
        all.dedup();
        all
    })
}

/// An upper bound on the energy of any root on a face whose lattice cells
/// have energies `cell_energy`, as [`Roots::cells_energy`] sums them: the
/// largest sum over [`distinct_root_cells`]. The margin covers the other
/// order of the sum (4 additions, relative 1e-15 at most) and the round-off
/// a summed-area cell energy can carry below 0 (at most 1e-12 of the
/// face's).
pub(super) fn root_energy_bound(cell_energy: &[f64; 256]) -> f64 {
    let magnitude: f64 = cell_energy.iter().map(|e| e.abs()).sum();
    let largest = distinct_root_cells()
        .iter()
        .map(|cells| {
            cells
                .iter()
                .map(|&c| cell_energy[usize::from(c)])
                .sum::<f64>()
        })
        .fold(0.0, f64::max);
    largest * (1.0 + 1e-9) + 1e-12 * magnitude
}

/// `OFFSETS[k]` = k/240 as 0.64 fixed point, exactly (floor).
const OFFSETS: [u64; 240] = {
    let mut table = [0u64; 240];
    let mut k = 0;
    while k < 240 {
        table[k] = (((k as u128) << 64) / 240) as u64;
        k += 1;
    }
    table
};

/// The threshold offset of a root of rank `rank` (of 20) on the face of rank
/// `face_rank` (of 12): `(rank·12 + face rank)/240` as a 0.64 fixed-point
/// fraction, the least significant part of the threshold of every piece
/// below it. Out-of-range ranks wrap (never produced by the ranking).
#[inline]
pub fn root_offset(rank: u8, face_rank: u8) -> u64 {
    OFFSETS[(usize::from(rank) * 12 + usize::from(face_rank)) % 240]
}

/// The order in which systematic acceptance visits the base faces: a path
/// through edge-adjacent faces (north polar faces f border the equatorial
/// faces 4 + f and 4 + (f + 1) mod 4; the south polar faces likewise).
pub(super) const FACE_PATH: [u8; 12] = [0, 5, 1, 6, 2, 7, 3, 4, 8, 9, 10, 11];

/// The distance along a Hilbert curve over the `2^order × 2^order` grid of
/// the cell `(x, y)`, so that cells close along the curve are close on
/// the grid.
pub(super) fn hilbert_index(order: u32, mut x: u32, mut y: u32) -> u64 {
    let mut d = 0u64;
    let mut s = 1u32 << order.saturating_sub(1);
    while s > 0 {
        let rx = u32::from(x & s > 0);
        let ry = u32::from(y & s > 0);
        d += u64::from(s) * u64::from(s) * u64::from((3 * rx) ^ ry);
        // Rotate the quadrant so that the curve's sub-curves join end to end.
        if ry == 0 {
            if rx == 1 {
                x = s.wrapping_sub(1).wrapping_sub(x) & (2 * s - 1);
                y = s.wrapping_sub(1).wrapping_sub(y) & (2 * s - 1);
            }
            std::mem::swap(&mut x, &mut y);
        }
        s /= 2;
    }
    d
}

/// The 20 level-0 pieces of `patch` under `symmetry`, in Hilbert-curve order
/// of their centroids on the face: the traversal order of systematic
/// acceptance, which stratifies along it.
pub(super) fn hilbert_root_order(patch: &SeedPatch, symmetry: crate::tiling::Symmetry) -> [u8; 20] {
    let frame = frame::PatchFrame { face: 0, symmetry };
    let key = |k: usize| {
        let c = frame.position(&patch.pieces[k], crate::tables::P_CENTROID);
        let cell = |t: f64| ((t * 1024.0) as u32).min(1023);
        hilbert_index(10, cell(c.x), cell(c.y))
    };
    let mut order: [u8; 20] = std::array::from_fn(|k| k as u8);
    order.sort_by_key(|&k| key(usize::from(k)));
    order
}

#[cfg(test)]
mod tests {
    use super::*;

    /// No root of any patch under any symmetry has more energy than its
    /// face's bound, summed as a call sums it; the bound is reached by
    /// some root (it is a maximum, not a loose bound); the distinct cell
    /// sets are P placements in the 10 × 10 lattice (at most 576).
    #[test]
    fn no_root_exceeds_its_faces_energy_bound() {
        let distinct = distinct_root_cells();
        assert!(
            distinct.len() <= 576 && distinct.len() > 100,
            "{}",
            distinct.len()
        );
        let map = symmetric_cells();
        let framed: Vec<_> = crate::tiling::seed_patches()
            .iter()
            .map(|patch| framed_root_cells(patch, &map))
            .collect();
        let mut state = 0xE_u64;
        for trial in 0..6 {
            let mut cell_energy = [0.0f64; 256];
            for (c, e) in cell_energy.iter_mut().take(100).enumerate() {
                state = state
                    .wrapping_mul(6_364_136_223_846_793_005)
                    .wrapping_add(1_442_695_040_888_963_407);
                let u = (state >> 11) as f64 / (1u64 << 53) as f64;
                *e = match trial {
                    0 => u,
                    1 => u * u * u * 1e6,
                    2 if c == 37 => 1e30, // one hot cell
                    2 => u * 1e-30,
                    3 if c % 11 == 0 => -1e-17, // summed-area round-off
                    _ => (u * 40.0).exp(),
                };
            }
            let bound = root_energy_bound(&cell_energy);
            let energies = framed.iter().flatten().flatten().map(|cells| {
                cells
                    .iter()
                    .map(|&c| cell_energy[usize::from(c)])
                    .sum::<f64>()
            });
            let largest = energies.fold(f64::NEG_INFINITY, f64::max);
            assert!(largest <= bound, "trial {trial}: {largest} > {bound}");
            assert!(
                largest >= bound * (1.0 - 1e-6),
                "trial {trial}: {largest} < {bound}"
            );
        }
    }

    #[test]
    fn root_cells_under_each_symmetry_are_the_cells_of_the_framed_piece() {
        let map = symmetric_cells();
        for patch in crate::tiling::seed_patches().iter().step_by(61) {
            let framed = framed_root_cells(patch, &map);
            for s in 0..8u8 {
                let frame = frame::PatchFrame {
                    face: 3,
                    symmetry: Symmetry::from_index(s),
                };
                for (k, piece) in patch.pieces.iter().enumerate() {
                    let mut want: Vec<u8> = Vec::new();
                    for r in frame.fixed_rects(piece) {
                        for cy in r[1] / UNITS_PER_LEVEL0_CELL..r[3] / UNITS_PER_LEVEL0_CELL {
                            for cx in r[0] / UNITS_PER_LEVEL0_CELL..r[2] / UNITS_PER_LEVEL0_CELL {
                                want.push((cy as usize * SIDE + cx as usize) as u8);
                            }
                        }
                    }
                    let mut got: Vec<u8> = framed[usize::from(s)][k].to_vec();
                    want.sort_unstable();
                    got.sort_unstable();
                    assert_eq!(got, want, "symmetry {s}, piece {k}");
                }
            }
        }
    }

    /// Every seed patch's roots pack, and the order's copies (piece, cells,
    /// rank) are the patch's own in visiting order, under every symmetry;
    /// a piece that is not a level-0 lattice piece does not pack.
    #[test]
    fn root_orders_hold_the_patches_roots_in_visiting_order() {
        let map = symmetric_cells();
        for (p, patch) in crate::tiling::seed_patches().iter().enumerate() {
            let framed = framed_root_cells(patch, &map);
            let ranks = root_ranks(patch);
            for s in 0..8u8 {
                let order = hilbert_root_order(patch, Symmetry::from_index(s));
                let root_order =
                    RootOrder::new(order, patch, &framed[usize::from(s)], &ranks).unwrap();
                for (j, &k) in order.iter().enumerate() {
                    let k = usize::from(k);
                    assert_eq!(root_order.root(j), patch.pieces[k], "patch {p}, root {k}");
                    assert_eq!(root_order.cells[j], framed[usize::from(s)][k]);
                    assert_eq!(root_order.ranks[j], ranks[k]);
                }
            }
        }
        let mut deeper = crate::tiling::seed_patches()[0].pieces[0];
        deeper.level = 1;
        assert!(PackedRoot::new(&deeper).is_none());
        let mut off_lattice = crate::tiling::seed_patches()[0].pieces[0];
        off_lattice.origin.x += 1;
        assert!(PackedRoot::new(&off_lattice).is_none());
    }

    #[test]
    fn the_hilbert_curve_steps_between_adjacent_cells() {
        let order = 4;
        let side = 1u32 << order;
        let mut at = vec![(0u32, 0u32); (side * side) as usize];
        for x in 0..side {
            for y in 0..side {
                at[hilbert_index(order, x, y) as usize] = (x, y);
            }
        }
        // Every index is hit once, and consecutive indices are neighbours.
        let mut seen = std::collections::HashSet::new();
        for w in at.windows(2) {
            assert!(seen.insert(w[0]));
            let (a, b) = (w[0], w[1]);
            assert_eq!(a.0.abs_diff(b.0) + a.1.abs_diff(b.1), 1, "{a:?} → {b:?}");
        }
    }

    #[test]
    fn the_face_path_steps_between_edge_adjacent_faces() {
        let mut seen = [false; 12];
        for &f in &FACE_PATH {
            seen[usize::from(f)] = true;
        }
        assert!(seen.iter().all(|&s| s), "every face once");
        // The face across each edge: step off the edge's midpoint, away
        // from the face's centre.
        let across = |f: u8| -> Vec<u8> {
            let centre = healpix::center(0, u64::from(f)).unwrap();
            [(0.5, 0.0), (1.0, 0.5), (0.5, 1.0), (0.0, 0.5)]
                .iter()
                .map(|&(x, y)| {
                    let m = healpix::face_to_vec(healpix::FacePoint { face: f, x, y }).unwrap();
                    let p = (m + 1e-3 * (m - centre)).normalize();
                    healpix::vec_to_face(p).unwrap().face
                })
                .collect()
        };
        for f in 0..12u8 {
            let mut n = across(f);
            n.sort();
            n.dedup();
            assert_eq!(n.len(), 4, "face {f}: {n:?}");
            assert!(!n.contains(&f));
        }
        for w in FACE_PATH.windows(2) {
            assert!(across(w[0]).contains(&w[1]), "{} → {}", w[0], w[1]);
        }
    }

    #[test]
    fn root_offsets_are_exact_and_ordered() {
        let mut last = None;
        for k in 0..240u64 {
            let (rank, face) = ((k / 12) as u8, (k % 12) as u8);
            let offset = root_offset(rank, face);
            // offset = floor(k·2^64 / 240): offset·240 ≤ k·2^64 < (offset + 1)·240.
            let scaled = u128::from(k) << 64;
            assert!(u128::from(offset) * 240 <= scaled);
            assert!(scaled < (u128::from(offset) + 1) * 240);
            assert!(last.is_none_or(|l| l < offset));
            last = Some(offset);
        }
    }
}
