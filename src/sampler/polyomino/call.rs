//! One call of the polyomino sampler: ADAPTIVESAMP over one face's seed
//! patch (subdivision by expected count, acceptance by the paper's shifted
//! thresholds or by the systematic cursor, the horizon test), the placement
//! of each accepted pentomino's point and its weight, and the turning of a
//! face point into an [`EnvSample`].

use super::acceptance::{Acceptance, Systematic};
use super::cell_alias::LatticeCellAlias;
use super::face_sat::FaceSat;
use super::face_sat::{Placed, positive};
use super::frame::{FixedRect, PATCH_UNITS, PatchFrame, Rect, pentomino_face_area};
use super::horizon::{Side, bounds, side_of};
use super::place::{enumerable, place_in_pentomino};
use super::roots::root_offset;
use super::{HYBRID_UNIFORMITY, Placement, PolyominoSampler};
use crate::probe::{healpix_to_world, world_to_healpix};
use crate::sampler::warp::uniform_f64 as uniform;
use crate::sampler::{EnvSample, Hemisphere};
use crate::tiling::Pentomino;
use glam::{DVec2, DVec3};
use std::cell::Cell;
use std::f64::consts::FRAC_PI_3;

/// A last child's energy is looked up rather than taken as its parent's
/// remainder when the remainder is below this share of the parent, or below
/// [`REMAINDER_FLOOR`] of the face. Both carry about the same absolute error,
/// a few ulps of the face's summed-area values (relative errors up to 1e-4
/// were measured for children holding 1e-11 of a face, either way), so this
/// is not about accuracy: a remainder of round-off would give a child with
/// no energy a positive one (1.8e-12 in the unit test), and have a
/// zero-importance subtree visited. A direct lookup of it gives 0.
const REMAINDER_SHARE: f64 = 1e-6;

/// The share of the face's energy below which a remainder is round-off (see
/// [`REMAINDER_SHARE`]): far above the summed-area tables' 1e-16.
const REMAINDER_FLOOR: f64 = 1e-12;

/// The energy of a pentomino's two rectangles (exact patch units) from the
/// summed-area table. Of their 8 signed corner sums, the corner the P's square
/// and cell share enters once with each sign, so it is left out: 6 lookups.
fn union_energy(sat: &FaceSat, face: usize, fixed: &[FixedRect; 2]) -> f64 {
    let corners = |r: &FixedRect| {
        [
            (r[2], r[3], 1.0),
            (r[0], r[3], -1.0),
            (r[2], r[1], -1.0),
            (r[0], r[1], 1.0),
        ]
    };
    let (a, b) = (corners(&fixed[0]), corners(&fixed[1]));
    let cancels = |(x, y, s): (i64, i64, f64), other: &[(i64, i64, f64); 4]| {
        other
            .iter()
            .any(|&(x2, y2, s2)| x == x2 && y == y2 && s == -s2)
    };
    let scale = 1.0 / PATCH_UNITS;
    let lookup =
        |(x, y, s): (i64, i64, f64)| s * sat.cumulative(face, x as f64 * scale, y as f64 * scale);
    let sum: f64 = a
        .iter()
        .filter(|&&c| !cancels(c, &b))
        .chain(b.iter().filter(|&&c| !cancels(c, &a)))
        .map(|&c| lookup(c))
        .sum();
    sum.max(0.0)
}

/// Density placement in a coarse piece: one of its 5 lattice cells by
/// energy, then that cell's alias table (`alias`, of the piece's level).
fn place_by_alias(
    alias: &LatticeCellAlias,
    sat: &FaceSat,
    frame: PatchFrame,
    piece: &Pentomino,
    rng: &mut dyn rand::Rng,
) -> Option<Placed> {
    let face = frame.face as usize;
    let unit = piece.cell_size();
    // (cx, cy, running energy) of the piece's lattice cells.
    let mut cells = [(0usize, 0usize, 0.0f64); 5];
    let mut count = 0;
    let mut running = 0.0;
    for r in frame.fixed_rects(piece) {
        for cy in r[1] / unit..r[3] / unit {
            for cx in r[0] / unit..r[2] / unit {
                let (cx, cy) = (cx as usize, cy as usize);
                if let Some(cell) = cells.get_mut(count) {
                    running += alias.energy(face, cx, cy);
                    *cell = (cx, cy, running);
                    count += 1;
                }
            }
        }
    }
    let cells = &cells[..count];
    let target = uniform(rng) * running;
    // Round-off past the end falls on the last cell that holds energy.
    let &(cx, cy, _) = cells.iter().find(|c| c.2 > target).or_else(|| {
        cells
            .iter()
            .enumerate()
            .rev()
            .find(|&(k, c)| k == 0 || c.2 > cells[k - 1].2)
            .map(|(_, c)| c)
    })?;
    let u = [uniform(rng), uniform(rng), uniform(rng)];
    alias.sample(sat, face, cx, cy, u)
}

/// The energies of the 4 children of a piece of energy `parent`, from
/// `energy` of a piece. They tile the parent, so the last is the parent's
/// remainder, which saves a quarter of the lookups of every subdivision;
/// when that remainder is under [`REMAINDER_SHARE`] of the parent or under
/// `floor` (round-off), the last child is looked up too.
fn children_energies(
    children: &[Pentomino; 4],
    parent: f64,
    floor: f64,
    energy: impl Fn(&Pentomino) -> f64,
) -> [f64; 4] {
    let mut e = [0.0; 4];
    for (e, c) in e.iter_mut().zip(&children[..3]) {
        *e = energy(c);
    }
    let rest = parent - (e[0] + e[1] + e[2]);
    e[3] = if rest > REMAINDER_SHARE * parent && rest > floor {
        rest
    } else {
        energy(&children[3])
    };
    e
}

/// An accepted pentomino's point on its face, with its estimator weight
/// (steradians per sample) and the importance density there (energy per
/// unit face area), from which its pdf follows without a second lookup.
#[derive(Clone, Copy, Debug)]
pub(super) struct Located {
    pub(super) xy: DVec2,
    pub(super) weight: f64,
    pub(super) density: f64,
}

/// The 20 level-0 pieces of one face's patch, with their ranks and energies.
#[derive(Clone, Copy)]
pub(super) struct Roots<'a> {
    pub(super) pieces: &'a [Pentomino],
    pub(super) ranks: &'a [u8; 20],
    pub(super) energies: [f64; 20],
    /// The visiting order of the roots (systematic acceptance only; else
    /// the patch's own order).
    pub(super) order: Option<&'a [u8; 20]>,
}

/// One call's fixed state.
pub(super) struct Call<'a> {
    sampler: &'a PolyominoSampler,
    /// Samples requested.
    pub(super) n: f64,
    /// Normalising energy (sphere or hemisphere).
    normaliser: f64,
    /// The call's random shift, a 0.64 fixed-point fraction: added to the
    /// thresholds, or the systematic cursor's start.
    shift: u64,
    /// HEALPix-frame horizon normal, if restricted.
    normal: Option<DVec3>,
    world_hemisphere: Option<Hemisphere>,
    /// Systematic acceptance's running position, shared by all faces of
    /// the call; `None` for the paper's thresholds.
    systematic: Option<Cell<Systematic>>,
}

impl<'a> Call<'a> {
    /// A call for `n` samples, normalised by `normaliser` (the energy of the
    /// sphere or of the hemisphere), with random shift `shift`.
    pub(super) fn new(
        sampler: &'a PolyominoSampler,
        n: usize,
        normaliser: f64,
        shift: u64,
        hemisphere: Option<Hemisphere>,
    ) -> Self {
        Self {
            sampler,
            n: n as f64,
            normaliser,
            shift,
            normal: hemisphere.map(|h| world_to_healpix(h.normal())),
            world_hemisphere: hemisphere,
            systematic: (sampler.options.acceptance == Acceptance::Systematic)
                .then(|| Cell::new(Systematic::new(shift))),
        }
    }

    /// ADAPTIVESAMP over one face.
    pub(super) fn sample_face(
        &self,
        frame: PatchFrame,
        roots: Roots<'_>,
        stack: &mut Vec<(Pentomino, bool, u64, f64)>,
        rng: &mut dyn rand::Rng,
        emit: &mut dyn FnMut(Located),
    ) {
        let face = frame.face as usize;
        let Roots {
            pieces: roots,
            ranks: root_rank,
            energies: root_energy,
            order,
        } = roots;
        stack.clear();
        let face_rank = self.sampler.face_rank[face];
        let root = |k: usize| {
            let offset = root_offset(root_rank[k], face_rank);
            (roots[k], self.normal.is_none(), offset, root_energy[k])
        };
        match order {
            // Systematic acceptance: root by root, each subtree walked before
            // the next root, as the depth-first order requires.
            Some(order) => {
                for &k in order {
                    let k = usize::from(k);
                    let v = self.n * root_energy[k] / self.normaliser;
                    // A terminal root that holds no point of s + ℤ: the
                    // cursor moves on exactly as visiting it would.
                    if positive(v) && v < 1.0 && self.with_cursor(|c| c.pass(v)) == Some(true) {
                        continue;
                    }
                    stack.push(root(k));
                    self.walk(frame, stack, rng, emit);
                }
            }
            None => {
                stack.extend((0..roots.len()).map(root));
                self.walk(frame, stack, rng, emit);
            }
        }
    }

    /// Runs `f` on the systematic cursor, if this call has one.
    pub(super) fn with_cursor<R>(&self, f: impl FnOnce(&mut Systematic) -> R) -> Option<R> {
        self.systematic.as_ref().map(|cell| {
            let mut cursor = cell.get();
            let result = f(&mut cursor);
            cell.set(cursor);
            result
        })
    }

    /// ADAPTIVESAMP from the pieces on `stack` until it is empty.
    fn walk(
        &self,
        frame: PatchFrame,
        stack: &mut Vec<(Pentomino, bool, u64, f64)>,
        rng: &mut dyn rand::Rng,
        emit: &mut dyn FnMut(Located),
    ) {
        // Every piece comes with its energy: the roots' from their table,
        // the children's from their parent's subdivision.
        while let Some((piece, known_above, root_offset, energy)) = stack.pop() {
            if !positive(energy) {
                continue; // zero-importance subtree: never visited
            }
            let v = self.n * energy / self.normaliser;
            let subdivide = v >= 1.0 && piece.level < crate::tiling::MAX_LEVEL;
            // Terminal: floor(v) certain samples (only past the depth limit)
            // plus one more when the shifted threshold falls below frac(v).
            // Systematic acceptance: terminal pieces below the horizon take
            // their share too (their points are dropped), which keeps the
            // horizon test off the rejected pieces. The face skip in `sample`
            // relies on this: a face it passes over has no subdivided piece,
            // so visiting it would have consumed all of its mass. Moving the
            // horizon test before the count would break that.
            let count = if subdivide {
                0
            } else if let Some(count) = self.with_cursor(|c| c.accept(v)) {
                count
            } else {
                let certain = v.floor();
                let frac = v - certain;
                // The root's rank is the least significant part of the threshold.
                let offset = root_offset
                    .checked_shr(2 * u32::from(piece.level))
                    .unwrap_or(0);
                let shifted = (piece.threshold_digits() + offset).wrapping_add(self.shift);
                let extra = (shifted as f64) < frac * 18_446_744_073_709_551_616.0;
                certain as usize + usize::from(extra)
            };
            if !subdivide && count == 0 {
                continue; // rejected: no geometry needed
            }
            let rects = frame.rects(&piece);
            let mut straddles = false;
            let mut above = known_above;
            if let (Some(normal), false) = (self.normal, known_above) {
                match side_of(frame.face, bounds(&rects), normal) {
                    Side::Below => continue,
                    Side::Above => above = true,
                    Side::Straddles => straddles = true,
                }
            }
            if subdivide {
                if let Ok(children) = piece.children() {
                    let energies = self.children_energies(frame, &children, energy);
                    stack.extend(
                        children
                            .iter()
                            .zip(energies)
                            .map(|(&c, e)| (c, above, root_offset, e)),
                    );
                }
                continue;
            }
            for _ in 0..count {
                if let Some(located) = self.locate(frame, &piece, &rects, energy, v, straddles, rng)
                {
                    emit(located);
                }
            }
        }
    }

    /// Where the point of an accepted pentomino goes, in face coordinates,
    /// and its estimator weight (steradians per sample).
    #[allow(clippy::too_many_arguments)]
    fn locate(
        &self,
        frame: PatchFrame,
        piece: &Pentomino,
        rects: &[Rect; 2],
        energy: f64,
        v: f64,
        straddles: bool,
        rng: &mut dyn rand::Rng,
    ) -> Option<Located> {
        let sat = &self.sampler.sat;
        let face = frame.face as usize;
        let tabulated = !straddles
            && match self.sampler.options.placement {
                Placement::Density => false,
                Placement::Tabulated | Placement::TabulatedUniform => true,
                Placement::Hybrid => self.nearly_uniform(frame, piece, energy),
            };
        if tabulated {
            let table = crate::tables::positions();
            let k = if self.sampler.options.placement == Placement::TabulatedUniform {
                table.uniform_position(piece.structural_index)
            } else {
                table.position(piece.structural_index, table.importance_index(v))
            };
            let q = frame.position(piece, k);
            let area = FRAC_PI_3 * pentomino_face_area(piece.level);
            return Some(Located {
                xy: q,
                weight: area / v,
                density: sat.density(face, q.x, q.y),
            });
        }
        let alias = (!enumerable(sat, rects))
            .then(|| self.sampler.cell_alias(piece.level))
            .flatten();
        let p = if let Some(alias) = alias {
            place_by_alias(alias, sat, frame, piece, rng)?
        } else {
            let u = [uniform(rng), uniform(rng), uniform(rng)];
            place_in_pentomino(sat, face, rects, energy, u)?
        };
        // pdf per sr = density / (π/3 · E); weight = 1 / (n · pdf).
        let pdf = p.density / (FRAC_PI_3 * self.normaliser);
        Some(Located {
            xy: DVec2::new(p.x, p.y),
            weight: 1.0 / (self.n * pdf),
            density: p.density,
        })
    }

    /// The energy of a piece on its face.
    fn piece_energy(&self, frame: PatchFrame, piece: &Pentomino) -> f64 {
        let face = frame.face as usize;
        let fixed = frame.fixed_rects(piece);
        if let Some(table) = self.sampler.lattice.get(usize::from(piece.level)) {
            table.rect(face, &fixed[0]) + table.rect(face, &fixed[1])
        } else {
            union_energy(&self.sampler.sat, face, &fixed)
        }
    }

    /// The energies of the 4 children of a piece of energy `parent` (see
    /// [`children_energies`]).
    fn children_energies(
        &self,
        frame: PatchFrame,
        children: &[Pentomino; 4],
        parent: f64,
    ) -> [f64; 4] {
        let floor = REMAINDER_FLOOR * self.sampler.sat.face_total(usize::from(frame.face));
        children_energies(children, parent, floor, |c| self.piece_energy(frame, c))
    }

    /// Whether the importance is nearly constant over `piece` (energy
    /// `energy`): its 4 children's energies within [`HYBRID_UNIFORMITY`] of
    /// each other.
    fn nearly_uniform(&self, frame: PatchFrame, piece: &Pentomino, energy: f64) -> bool {
        let Ok(children) = piece.children() else {
            return true; // past the deepest level: a point, uniform enough
        };
        let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
        for c in &children {
            let e = self.piece_energy(frame, c);
            lo = lo.min(e);
            hi = hi.max(e);
        }
        positive(lo) && hi <= HYBRID_UNIFORMITY * lo && positive(energy)
    }

    /// Turns a located face point into a sample on the sphere, or drops it
    /// below the horizon.
    pub(super) fn emit(&self, face: u8, located: Located, out: &mut Vec<EnvSample>) {
        let Located {
            xy,
            weight,
            density,
        } = located;
        let Ok(v_h) = healpix::face_to_vec(healpix::FacePoint {
            face,
            x: xy.x,
            y: xy.y,
        }) else {
            return;
        };
        if self.normal.is_some_and(|normal| v_h.dot(normal) <= 0.0) {
            return;
        }
        let direction = healpix_to_world(v_h).normalize();
        // The f32 world direction must be above the caller's horizon too.
        if self
            .world_hemisphere
            .is_some_and(|h| !h.contains(direction))
        {
            return;
        }
        // The density of the cell the point was placed in: what `pdf` finds
        // for this direction, without a second cell lookup.
        let pdf = (density / (FRAC_PI_3 * self.normaliser)) as f32;
        if !(pdf.is_finite() && pdf > 0.0 && weight.is_finite() && weight > 0.0) {
            return;
        }
        out.push(EnvSample {
            direction,
            pdf,
            weight: weight as f32,
            radiance: self.sampler.probe.eval(direction),
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tiling::{Symmetry, seed_patches};
    use proptest::prelude::*;
    use rand::SeedableRng;
    use std::sync::OnceLock;

    /// Summed-area tables at depths 5 and 8 with zero and non-zero cells,
    /// and their lattice-cell alias tables for levels 0..=3.
    fn tables() -> &'static [(FaceSat, Vec<LatticeCellAlias>)] {
        static TABLES: OnceLock<Vec<(FaceSat, Vec<LatticeCellAlias>)>> = OnceLock::new();
        TABLES.get_or_init(|| {
            [5u8, 8]
                .iter()
                .map(|&depth| {
                    let sat = FaceSat::from_cell_energies(depth, |i| {
                        let h = i.wrapping_mul(0x9E37_79B9_7F4A_7C15).rotate_left(19);
                        if h % 4 == 0 { 0.0 } else { (h % 1000) as f64 }
                    });
                    let alias = (0..=3)
                        .map(|l| LatticeCellAlias::new(&sat, l, false))
                        .collect();
                    (sat, alias)
                })
                .collect()
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(400))]
        /// Both density placements put the point inside the piece, on a cell
        /// of positive density, and report the density `pdf` finds there.
        #[test]
        fn density_placements_land_inside_the_piece_with_its_density(
            depth_index in 0usize..2,
            patch in 0usize..1024,
            symmetry in 0u8..8,
            face in 0u8..12,
            level in 0u8..6,
            pick in 0usize..1_000_000,
            seed in any::<u64>(),
        ) {
            let (sat, aliases) = &tables()[depth_index];
            let frame = PatchFrame { face, symmetry: Symmetry::from_index(symmetry) };
            let pieces = seed_patches()[patch % seed_patches().len()].pieces_at(level).unwrap();
            let piece = pieces[pick % pieces.len()];
            let rects = frame.rects(&piece);
            let energy = union_energy(sat, usize::from(face), &frame.fixed_rects(&piece));
            let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
            let u = [uniform(&mut rng), uniform(&mut rng), uniform(&mut rng)];
            let mut placed = vec![place_in_pentomino(sat, usize::from(face), &rects, energy, u)];
            if let Some(alias) = aliases.get(usize::from(level)) {
                placed.push(place_by_alias(alias, sat, frame, &piece, &mut rng));
            }
            for p in placed {
                // A piece with no energy places nothing; one with energy
                // always places a point (round-off aside: 1e-9 of the face).
                let Some(p) = p else {
                    prop_assert!(energy <= 1e-9 * sat.face_total(usize::from(face)), "energy {energy}, nothing placed");
                    continue;
                };
                let inside = rects.iter().any(|r| {
                    p.x >= r.0 - 1e-12 && p.x <= r.2 + 1e-12 && p.y >= r.1 - 1e-12 && p.y <= r.3 + 1e-12
                });
                prop_assert!(inside, "{p:?} outside {rects:?}");
                prop_assert!(p.density > 0.0, "{p:?}");
                prop_assert_eq!(p.density, sat.density(usize::from(face), p.x, p.y));
            }
        }
    }

    #[test]
    fn six_corner_energy_matches_both_rectangles_and_children_tile_their_parent() {
        // Depth 7: pieces of levels 2–4 straddle many cells of 1/128.
        let sat = FaceSat::from_cell_energies(7, |i| {
            let h = i.wrapping_mul(0x9E37_79B9_7F4A_7C15).rotate_left(29);
            if h.is_multiple_of(5) {
                0.0
            } else {
                (h % 1013) as f64
            }
        });
        let scale = (0..12).map(|f| sat.face_total(f)).fold(0.0, f64::max);
        let mut checked = 0;
        for (k, patch) in seed_patches().iter().step_by(97).enumerate() {
            for symmetry in Symmetry::ALL {
                let frame = PatchFrame {
                    face: (k * 5 % 12) as u8,
                    symmetry,
                };
                let face = usize::from(frame.face);
                for piece in patch.pieces_at(2).unwrap().iter().step_by(11) {
                    let r = frame.rects(piece);
                    let both = sat.rect(face, r[0].0, r[0].1, r[0].2, r[0].3)
                        + sat.rect(face, r[1].0, r[1].1, r[1].2, r[1].3);
                    let six = union_energy(&sat, face, &frame.fixed_rects(piece));
                    assert!((six - both).abs() <= 1e-13 * scale, "{six} vs {both}");
                    let children: f64 = piece
                        .children()
                        .unwrap()
                        .iter()
                        .map(|c| union_energy(&sat, face, &frame.fixed_rects(c)))
                        .sum();
                    assert!(
                        (children - six).abs() <= 1e-13 * scale,
                        "children {children} vs parent {six}"
                    );
                    checked += 1;
                }
            }
        }
        assert!(checked > 100, "{checked} pieces checked");
    }

    #[test]
    fn the_last_child_is_the_remainder_unless_that_is_a_tiny_share() {
        // Energy only left of x = 0.5 on face 2: some children of the pieces
        // straddling it hold nothing, and must get exactly 0.
        let sat = FaceSat::from_cell_energies(7, |i| {
            // The cell's column: the even bits of its nested index.
            let x: u64 = (0..7).map(|k| ((i >> (2 * k)) & 1) << k).sum();
            if x < 64 { 1.0 + (i % 7) as f64 } else { 0.0 }
        });
        let frame = PatchFrame {
            face: 2,
            symmetry: Symmetry::IDENTITY,
        };
        let scale = sat.face_total(2);
        let (mut remainders, mut zeros) = (0, 0);
        for piece in seed_patches()[5].pieces_at(3).unwrap() {
            let energy = |p: &Pentomino| union_energy(&sat, 2, &frame.fixed_rects(p));
            let parent = energy(&piece);
            let children = piece.children().unwrap();
            let looked_up = children.map(|c| energy(&c));
            let got = children_energies(&children, parent, REMAINDER_FLOOR * scale, energy);
            assert_eq!(got[..3], looked_up[..3]);
            assert!(got.iter().all(|e| e.is_finite() && *e >= 0.0), "{got:?}");
            assert!(
                (got[3] - looked_up[3]).abs() <= 1e-13 * scale,
                "{got:?} vs {looked_up:?}"
            );
            if looked_up[3] == 0.0 {
                assert_eq!(got[3], 0.0, "a child with no energy got {}", got[3]);
                zeros += 1;
            } else if got[3].to_bits() != looked_up[3].to_bits() {
                remainders += 1;
            }
        }
        assert!(
            zeros > 0 && remainders > 0,
            "zeros {zeros}, remainders {remainders}"
        );
    }
}
