//! The energy of a pentomino from the tables: 6 signed corner sums of the
//! summed-area table for its two rectangles, and a subdivision's children,
//! the last as its parent's remainder. What `call.rs` walks with.

use super::face_sat::FaceSat;
use super::frame::FixedRect;
use crate::tiling::Pentomino;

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
pub(super) const REMAINDER_FLOOR: f64 = 1e-12;

/// The energy of a pentomino's two rectangles (exact patch units) from the
/// summed-area table. Of their 8 signed corner sums, the corner the P's block
/// and fifth cell share enters once with each sign, so it is left out: 6
/// lookups at exact integer points, whose 3 x and 3 y values are each
/// split into a table cell and a fraction once ([`FaceSat::split_fixed`]).
pub(super) fn union_energy(sat: &FaceSat, face: usize, fixed: &[FixedRect; 2]) -> f64 {
    let [block, cell] = fixed;
    let (px, py) = shared_corner(block, cell);
    // The block's other edges (b) and the cell's (q): the cell shares one x
    // edge and one y edge with the block, so the 6 corners take 3 distinct
    // x and 3 distinct y values, each split into its table cell once.
    let bx = if block[0] == px { block[2] } else { block[0] };
    let by = if block[1] == py { block[3] } else { block[1] };
    let qx = if cell[0] == px { cell[2] } else { cell[0] };
    let qy = if cell[1] == py { cell[3] } else { cell[1] };
    let [sp, sb, sq] = [px, bx, qx].map(|x| sat.split_fixed(x));
    let [tp, tb, tq] = [py, by, qy].map(|y| sat.split_fixed(y));
    let at = |x, y| sat.interpolate(face, x, y);
    // Inclusion-exclusion: a corner's sign in its rectangle is + where its
    // x and y edges are both high or both low. The shared corner (p, p) has
    // opposite signs in the two, and the cell's signs are the block's
    // mirrored, so one sign `k` (the shared corner's in the block) serves.
    let k = if (px == block[2]) == (py == block[3]) {
        1.0
    } else {
        -1.0
    };
    let sum = at(sb, tb) - at(sb, tp) - at(sp, tb) + at(sq, tp) + at(sp, tq) - at(sq, tq);
    (k * sum).max(0.0)
}

/// The corner a P-pentomino's 2×2 block and its fifth cell share. The cell
/// lies along one side of the block, flush with one of its corners, so
/// exactly one of the block's x edges is also an x edge of the cell, and
/// likewise in y.
#[inline]
fn shared_corner(block: &FixedRect, cell: &FixedRect) -> (i64, i64) {
    let x = if block[0] == cell[0] || block[0] == cell[2] {
        block[0]
    } else {
        block[2]
    };
    let y = if block[1] == cell[1] || block[1] == cell[3] {
        block[1]
    } else {
        block[3]
    };
    (x, y)
}

/// The energies of the 4 children of a piece of energy `parent`, from
/// `energy` of a piece. They tile the parent, so the last is the parent's
/// remainder, which saves a quarter of the lookups of every subdivision;
/// when that remainder is under [`REMAINDER_SHARE`] of the parent or under
/// `floor` (round-off), the last child is looked up too.
pub(super) fn children_energies(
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampler::polyomino::frame::PatchFrame;
    use crate::tiling::{Symmetry, seed_patches};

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
