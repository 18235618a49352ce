//! Where an accepted pentomino's point goes: the choice between the
//! tabulated position and placement by density (by the sampler's
//! [`Placement`]), and the estimator weight and density that go with the
//! point. The walk that accepts the pentomino is in the parent module.

use super::{Call, Located, Locating, ROOT};
use crate::sampler::polyomino::face_sat::{Placed, positive};
use crate::sampler::polyomino::frame::{PatchFrame, PieceRects, pentomino_face_area};
use crate::sampler::polyomino::place::{Placing, place_in_pentomino};
use crate::sampler::polyomino::{HYBRID_UNIFORMITY, Placement, PolyominoSampler};
use crate::tables::root_context;
use crate::tiling::Pentomino;
use glam::DVec2;
use std::f64::consts::FRAC_PI_3;

impl<'a> Call<'a> {
    /// Where the point of an accepted pentomino goes, in face coordinates,
    /// and its estimator weight (steradians per sample). `context` is its
    /// [`Pending::context`](super::Pending::context).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn locate(
        &self,
        frame: PatchFrame,
        piece: &Pentomino,
        rects: &PieceRects,
        energy: f64,
        v: f64,
        context: u8,
        straddles: bool,
        rng: &mut dyn rand::Rng,
    ) -> Option<Locating<'a>> {
        let sat = &self.sampler.sat;
        let tabulated = !straddles
            && match self.sampler.options.placement {
                Placement::Density => false,
                Placement::Tabulated | Placement::TabulatedUniform => true,
                Placement::Hybrid => self.nearly_uniform(frame, piece, energy),
            };
        if tabulated {
            return Some(Locating::Located(
                self.locate_tabulated(frame, piece, v, context),
            ));
        }
        let sampler: &'a PolyominoSampler = self.sampler;
        let alias = || sampler.cell_alias(piece.level);
        Some(
            match place_in_pentomino(sat, frame, piece, rects, energy, alias, rng)? {
                Placing::Placed(p) => Locating::Located(self.density_located(p)),
                Placing::Alias(pending) => Locating::Pending(pending),
            },
        )
    }

    /// A point placed by density, with its weight: pdf per sr =
    /// density / (π/3 · E), weight = 1 / (n · pdf).
    pub(super) fn density_located(&self, p: Placed) -> Located {
        let pdf = p.density / (FRAC_PI_3 * self.normaliser);
        Located {
            xy: DVec2::new(p.x, p.y),
            weight: 1.0 / (self.n * pdf),
            density: p.density,
        }
    }

    /// The tabulated position of an accepted pentomino (expected count `v`,
    /// [`Pending::context`](super::Pending::context) `context`), with its weight. Never inlined: in
    /// the caller, the compiler evaluated this path's logarithm (for the
    /// table column) ahead of the placement choice, for every point.
    #[inline(never)]
    fn locate_tabulated(
        &self,
        frame: PatchFrame,
        piece: &Pentomino,
        v: f64,
        context: u8,
    ) -> Located {
        let table = crate::tables::positions();
        let k = if self.sampler.options.placement == Placement::TabulatedUniform {
            table.uniform_position(piece.structural_index)
        } else {
            let column = if context == ROOT {
                root_context(v)
            } else {
                usize::from(context)
            };
            table.position(piece.structural_index, column)
        };
        let q = frame.position(piece, k);
        let area = FRAC_PI_3 * pentomino_face_area(piece.level);
        Located {
            xy: q,
            weight: area / v,
            density: self.sampler.sat.density(usize::from(frame.face), q.x, q.y),
        }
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
}
