//! One call of the polyomino sampler: ADAPTIVESAMP over one face's seed
//! patch (subdivision by expected count, acceptance by the paper's shifted
//! thresholds or by the systematic cursor, the horizon test). Where each
//! accepted pentomino's point goes, with its weight, is in `locate`; the
//! turning of a face point into an [`crate::sampler::EnvSample`] is in `emit`.

use super::acceptance::{Acceptance, Systematic, threshold_root_ranks};
use super::face_sat::positive;
use super::frame::PatchFrame;
use super::horizon::{Side, bounds, side_of};
use super::piece_energy::{REMAINDER_FLOOR, children_energies, union_energy};
use super::roots::{Roots, root_offset};
use super::{Placement, PolyominoSampler};
use crate::probe::world_to_healpix;
use crate::sampler::Hemisphere;
use crate::tables::family_context;
use crate::tiling::Pentomino;
use glam::{DVec2, DVec3};
use std::cell::Cell;

mod emit;
mod locate;
pub(super) use emit::{Locating, PointBatch, RadianceBatch};

/// An accepted pentomino's point on its face, with its estimator weight
/// (steradians per sample) and the importance density there (energy per
/// unit face area), from which its pdf follows without a second lookup.
#[derive(Clone, Copy, Debug)]
pub(super) struct Located {
    pub(super) xy: DVec2,
    pub(super) weight: f64,
    pub(super) density: f64,
}

/// A piece waiting on the traversal stack, with what its parent knew.
#[derive(Clone, Copy)]
pub(super) struct Pending {
    piece: Pentomino,
    /// What is known of it against the horizon.
    horizon: Horizon,
    /// Its root's threshold offset.
    root_offset: u64,
    /// Its energy.
    energy: f64,
    /// Its column of the position table: its [`family_context`], or
    /// [`ROOT`] for a root, whose column follows from its expected count.
    context: u8,
}

/// What a pending piece is known to be against the call's horizon.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Horizon {
    /// Wholly above it (always, without a horizon).
    Above,
    /// Not decided by its root's cell caps (they may cross it), under
    /// density placement: the walk's own test of the piece ([`side_of`],
    /// looser than the caps) is not repeated. Its children are tested.
    Straddles,
    /// To be tested by the walk. Under tabulated placement the roots the
    /// caps put above are tested again too (see `sample_face`).
    Untested,
}

/// The [`Pending::context`] of a root.
const ROOT: u8 = u8::MAX;

/// The traversal stack's starting capacity: 20 roots plus 3 more pieces per
/// level for 31 levels is its deepest, 114.
const STACK_CAPACITY: usize = 128;

thread_local! {
    /// Each thread's traversal stack, kept between calls: a fresh one was
    /// an 8 kB allocation and free per call, about 3 % of an n = 4 call's
    /// instructions.
    static STACK: std::cell::RefCell<Vec<Pending>> =
        std::cell::RefCell::new(Vec::with_capacity(STACK_CAPACITY));
}

/// Runs `f` with this thread's traversal stack (a new one if it is already
/// in use further up this thread's stack, as a re-entrant call would find
/// it).
pub(super) fn with_stack<R>(f: impl FnOnce(&mut Vec<Pending>) -> R) -> R {
    STACK.with(|cell| match cell.try_borrow_mut() {
        Ok(mut stack) => f(&mut stack),
        Err(_) => f(&mut Vec::with_capacity(STACK_CAPACITY)),
    })
}

/// One call's fixed state.
pub(super) struct Call<'a> {
    sampler: &'a PolyominoSampler,
    /// Samples requested.
    pub(super) n: f64,
    /// Normalising energy (sphere or hemisphere).
    normaliser: f64,
    /// `n / normaliser`: a piece's expected count per unit of its energy
    /// (finite: a positive normaliser is a sum of energies of f32 pixels
    /// times solid angles, above 1e-60).
    per_energy: f64,
    /// The call's random shift, a 0.64 fixed-point fraction: added to the
    /// thresholds, or the systematic cursor's start.
    shift: u64,
    /// HEALPix-frame horizon normal, if restricted.
    normal: Option<DVec3>,
    world_hemisphere: Option<Hemisphere>,
    /// Systematic acceptance's running position, shared by all faces of
    /// the call; `None` for the paper's thresholds.
    systematic: Option<Cell<Systematic>>,
    /// Whether points may go to tabulated positions, whose column needs
    /// the family's accepted siblings.
    family_contexts: bool,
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
            per_energy: {
                let per_energy = n as f64 / normaliser;
                debug_assert!(per_energy.is_finite(), "{n} / {normaliser}");
                per_energy
            },
            shift,
            normal: hemisphere.map(|h| world_to_healpix(h.normal())),
            world_hemisphere: hemisphere,
            systematic: (sampler.options.acceptance == Acceptance::Systematic)
                .then(|| Cell::new(Systematic::new(shift))),
            family_contexts: matches!(
                sampler.options.placement,
                Placement::Tabulated | Placement::Hybrid
            ),
        }
    }

    /// The same call with its systematic cursor at `start` instead of at
    /// the shift (a face of a call split by face, [`super::bulk`]); `None`,
    /// or a call under the thresholds, leaves it as it is.
    pub(super) fn starting_at(mut self, start: Option<Systematic>) -> Self {
        if let (Some(cursor), Some(start)) = (self.systematic.as_mut(), start) {
            *cursor.get_mut() = start;
        }
        self
    }

    /// The expected sample count of a region of energy `energy`.
    #[inline]
    pub(super) fn count(&self, energy: f64) -> f64 {
        energy * self.per_energy
    }

    /// Under the thresholds, the ranks of the roots of `face` they may keep
    /// ([`threshold_root_ranks`], from the face's bound on a root's energy);
    /// `None` under systematic acceptance, or where a root may be
    /// subdivided.
    pub(super) fn threshold_root_ranks(&self, face: u8) -> Option<u32> {
        if self.systematic.is_some() {
            return None;
        }
        let face = usize::from(face);
        let face_rank = self.sampler.face_rank[face];
        threshold_root_ranks(
            self.count(self.sampler.root_energy_bound[face]),
            self.shift,
            |rank| root_offset(rank, face_rank),
        )
    }

    /// ADAPTIVESAMP over one face. `ranks`, under the thresholds: the ranks
    /// of the roots they may keep ([`Call::threshold_root_ranks`]); the
    /// others are not looked at.
    pub(super) fn sample_face(
        &self,
        frame: PatchFrame,
        roots: Roots<'_>,
        ranks: Option<u32>,
        stack: &mut Vec<Pending>,
        rng: &mut dyn rand::Rng,
        emit: &mut dyn FnMut(Locating<'a>),
    ) {
        let face = frame.face as usize;
        stack.clear();
        let face_rank = self.sampler.face_rank[face];
        // A root with the horizon test done on its cells' caps: wholly
        // above it needs no test below it; wholly below, it is never pushed
        // (`None`), which is what the walk would do with it. Tabulated
        // placements keep the walk's own test for the pieces above, whose
        // looser margin sends the pieces near the horizon to density
        // placement: with the caps' tighter one the tabulated points' bias
        // on a cosine-weighted integrand grew from within 1 % to 2.1 %
        // (`tests/render_correctness.rs`, irradiance).
        let density_placement = self.sampler.options.placement == Placement::Density;
        // Under density placement a root the caps leave undecided is not
        // tested again by the walk either. The walk's corner test has the
        // wider margin (1.5 chords of the root's bounds, against its cells'
        // cap radii), so it should leave such a root undecided too (an
        // estimate, not a proof). Of the walk's first 20,000 corner tests
        // (roots and deeper pieces) in n = 4 hemisphere calls on the
        // courtyard probe, every one said "straddles". And every emitted
        // point is checked against the horizon anyway.
        let root = |piece: Pentomino, rank: u8, cells: &[u8; 5], energy: f64| {
            let horizon = match self.normal.map(|normal| roots.side(cells, normal)) {
                None => Horizon::Above,
                Some(Side::Above) if density_placement => Horizon::Above,
                Some(Side::Straddles) if density_placement => Horizon::Straddles,
                Some(Side::Below) => return None,
                Some(Side::Above | Side::Straddles) => Horizon::Untested,
            };
            Some(Pending {
                piece,
                horizon,
                root_offset: root_offset(rank, face_rank),
                energy,
                context: ROOT,
            })
        };
        match roots.order {
            // Systematic acceptance: root by root, each subtree walked before
            // the next root, as the depth-first order requires.
            Some(order) => {
                // An order comes with systematic acceptance only, so the
                // cursor is there. It is kept in a local over the scan and
                // passed through its walks (the call's shared one in memory
                // cost a load and a store per piece), and handed back to
                // the call at the end.
                let Some(shared) = self.systematic.as_ref() else {
                    return;
                };
                let mut cursor = shared.get();
                let face_v = self.count(roots.face_energy);
                // What the roots' own sum may differ from the face's by.
                let slack = 256.0 * f64::EPSILON * face_v;
                let mut laid = 0.0;
                // Whether a root has taken a point since the last test of
                // the rest of the face. Passing over a root moves the cursor
                // and the rest's start together, which leaves the test's
                // answer as it was up to its margins, so it is asked again
                // only after a visit. (A skip missed this way only means
                // visiting the rest's roots, which the skip stands in for.)
                let mut visited = false;
                for (j, cells) in order.cells.iter().enumerate() {
                    // The rest of the face holds no point of s + ℤ: the
                    // cursor moves over it as visiting its (terminal) roots
                    // would.
                    if std::mem::take(&mut visited) && cursor.skip_within(face_v - laid, slack) {
                        break;
                    }
                    let energy = roots.cells_energy(cells);
                    let v = self.count(energy);
                    laid += v;
                    // A terminal root that holds no point of s + ℤ: the
                    // cursor moves on exactly as visiting it would (a root
                    // of no energy moves it by 0; the walk would skip it).
                    if v < 1.0 && cursor.pass(v) {
                        continue;
                    }
                    visited = true;
                    match root(order.root(j), order.ranks[j], cells, energy) {
                        Some(pending) => {
                            stack.push(pending);
                            cursor = self
                                .walk(frame, stack, Some(cursor), rng, emit)
                                .unwrap_or(cursor);
                        }
                        // Below the horizon: a terminal root takes its
                        // share of the cursor (its points dropped), a
                        // subdivided one none, as in the walk.
                        None => {
                            if positive(v) && v < 1.0 {
                                cursor.accept(v);
                            }
                        }
                    }
                }
                shared.set(cursor);
            }
            None => {
                // Under the thresholds a terminal root's fate is its own, so
                // the ones the shifted thresholds reject are dropped here,
                // before their horizon test and their trip through the
                // stack (most of an n = 4 call's roots): the walk would
                // skip them without drawing or emitting anything, so the
                // points and their order are the same.
                let thresholds = self.systematic.is_none();
                // The roots looked at, bit k for root k: those of the ranks
                // the thresholds may keep, else all 20; taken in the patch's
                // order either way.
                let mut looked_at = match ranks {
                    None => (1u32 << roots.pieces.len()) - 1,
                    Some(mask) => (0..20)
                        .filter(|r| mask & 1 << r != 0)
                        .fold(0, |m, r| m | 1 << roots.by_rank[r]),
                };
                while looked_at != 0 {
                    let k = looked_at.trailing_zeros() as usize;
                    looked_at &= looked_at - 1;
                    let energy = roots.energy(k);
                    let offset = root_offset(roots.ranks[k], face_rank);
                    if thresholds && !self.threshold_keeps(&roots.pieces[k], offset, energy) {
                        continue;
                    }
                    stack.extend(root(
                        roots.pieces[k],
                        roots.ranks[k],
                        &roots.cells[k],
                        energy,
                    ));
                }
                let cursor = self.systematic.as_ref().map(Cell::get);
                let cursor = self.walk(frame, stack, cursor, rng, emit);
                if let (Some(shared), Some(cursor)) = (&self.systematic, cursor) {
                    shared.set(cursor);
                }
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
        stack: &mut Vec<Pending>,
        mut cursor: Option<Systematic>,
        rng: &mut dyn rand::Rng,
        emit: &mut dyn FnMut(Locating<'a>),
    ) -> Option<Systematic> {
        // Every piece comes with its energy: the roots' from their table,
        // the children's from their parent's subdivision.
        while let Some(pending) = stack.pop() {
            let Pending {
                piece,
                horizon,
                root_offset,
                energy,
                context,
            } = pending;
            if !positive(energy) {
                continue; // zero-importance subtree: never visited
            }
            let v = self.count(energy);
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
            } else if let Some(c) = cursor.as_mut() {
                c.accept(v)
            } else {
                self.threshold_count(&piece, root_offset, v)
            };
            if !subdivide && count == 0 {
                continue; // rejected: no geometry needed
            }
            let mut straddles = horizon == Horizon::Straddles;
            let mut above = horizon == Horizon::Above;
            // The piece's rectangles, worked out only where they are read:
            // by the horizon test and by the placement, not by a
            // subdivision (its children's energies find their own), which
            // in a call over the sphere needs none.
            let mut rects = None;
            if let (Some(normal), Horizon::Untested) = (self.normal, horizon) {
                let tested = rects.insert(frame.piece_rects(&piece));
                match side_of(frame.face, bounds(&tested.face), normal) {
                    Side::Below => continue,
                    Side::Above => above = true,
                    Side::Straddles => straddles = true,
                }
            }
            if subdivide {
                if let Ok(children) = piece.children() {
                    let energies = self.children_energies(frame, &children, energy);
                    let kept = if self.family_contexts {
                        self.accepted_siblings(cursor, &children, &energies, root_offset)
                    } else {
                        0
                    };
                    // The children that will be subdivided in turn (their
                    // counts are known now) start loading the table rows
                    // their own subdivision reads (2.5 MB of them, past the
                    // L2 cache): the walk reaches them after the subtrees of
                    // the siblings pushed after them. The last one pushed,
                    // popped next, would gain nothing.
                    for (child, &e) in children[..3].iter().zip(&energies) {
                        if self.count(e) >= 1.0 && child.level < crate::tiling::MAX_LEVEL {
                            child.prefetch_children();
                        }
                    }
                    stack.extend((0..4).map(|o| Pending {
                        piece: children[o],
                        horizon: if above {
                            Horizon::Above
                        } else {
                            Horizon::Untested
                        },
                        root_offset,
                        energy: energies[o],
                        context: family_context(o, kept) as u8,
                    }));
                }
                continue;
            }
            let rects = rects.unwrap_or_else(|| frame.piece_rects(&piece));
            for _ in 0..count {
                if let Some(located) =
                    self.locate(frame, &piece, &rects, energy, v, context, straddles, rng)
                {
                    emit(located);
                }
            }
        }
        cursor
    }

    /// Whether the walk under the thresholds would do anything with a piece
    /// of energy `energy`: subdivide it, or give it at least one point. It
    /// makes the walk's own tests in the walk's arithmetic, so a piece it
    /// drops is one the walk would have skipped. `sample_face` filters the
    /// roots with it. Filtering the children of subdivided pieces too cost
    /// more than it saved in bulk calls, where most children are kept and
    /// would be tested twice.
    #[inline]
    fn threshold_keeps(&self, piece: &Pentomino, root_offset: u64, energy: f64) -> bool {
        if !positive(energy) {
            return false;
        }
        let v = self.count(energy);
        (v >= 1.0 && piece.level < crate::tiling::MAX_LEVEL)
            || self.threshold_count(piece, root_offset, v) > 0
    }

    /// The paper's count for a terminal piece of expected count `v`:
    /// `floor(v)` certain samples (only past the depth limit) plus one more
    /// when the shifted threshold falls below `frac(v)`.
    fn threshold_count(&self, piece: &Pentomino, root_offset: u64, v: f64) -> usize {
        // The root's rank is the least significant part of the threshold.
        let offset = root_offset
            .checked_shr(2 * u32::from(piece.level))
            .unwrap_or(0);
        let shifted = (piece.threshold_digits() + offset).wrapping_add(self.shift) as f64;
        const TWO_64: f64 = 18_446_744_073_709_551_616.0;
        // Most pieces asked about: floor(v) = 0 and frac(v) = v exactly, so
        // this is the general case's answer without its floor (a libm call
        // on baseline x86-64) and float-to-integer conversion.
        if v < 1.0 {
            return usize::from(shifted < v * TWO_64);
        }
        let certain = v.floor();
        let frac = v - certain;
        certain as usize + usize::from(shifted < frac * TWO_64)
    }

    /// Which of the 4 children (energies `energies`) of a piece being
    /// subdivided this call will accept, as a mask of ordinals: what their
    /// tabulated positions' [`family_context`] needs. The thresholds decide
    /// each child alone. The walk's systematic cursor (`cursor`) is run
    /// ahead on this copy, over the children in the order the stack will
    /// pop them (last first), a
    /// subdivided child taking its whole mass as its subtree will (up to the
    /// round-off between its mass and its leaves' sum). In a hemisphere a
    /// subdivided sibling culled below the horizon takes no mass, and a
    /// terminal one below it keeps its bit though its point is dropped, so
    /// there the mask may differ from what the walk then does; it only
    /// chooses which tabulated point is read.
    fn accepted_siblings(
        &self,
        mut cursor: Option<Systematic>,
        children: &[Pentomino; 4],
        energies: &[f64; 4],
        root_offset: u64,
    ) -> u8 {
        let mut kept = 0u8;
        for o in (0..4).rev() {
            if !positive(energies[o]) {
                continue; // never visited, so it takes no mass either
            }
            let v = self.count(energies[o]);
            let terminal = v < 1.0 || children[o].level >= crate::tiling::MAX_LEVEL;
            let count = match cursor.as_mut() {
                Some(c) => c.accept(v),
                None if terminal => self.threshold_count(&children[o], root_offset, v),
                None => 0,
            };
            if terminal && count > 0 {
                kept |= 1 << o;
            }
        }
        kept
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
}

#[cfg(test)]
mod tests;
