//! Where a seed patch sits on a HEALPix base face: the patch's fixed-point
//! square `[0, 10·2^31]²` scaled onto the face's `[0,1]²` under one of the 8
//! symmetries of the square, and the face-coordinate rectangles of a
//! pentomino (its 2×2 block and its fifth cell), which is all the importance
//! queries need.

use crate::tiling::{PATCH_SIDE, Pentomino, Symmetry, UNITS_PER_LEVEL0_CELL};
use glam::{DVec2, I64Vec2};

/// Fixed-point units across a seed patch.
pub const PATCH_UNITS: f64 = PATCH_SIDE as f64 * UNITS_PER_LEVEL0_CELL as f64;

/// An axis-aligned rectangle in face coordinates, `(x0, y0, x1, y1)`.
pub type Rect = (f64, f64, f64, f64);

/// An axis-aligned rectangle in exact patch units after the frame's
/// symmetry, `[x0, y0, x1, y1]`.
pub type FixedRect = [i64; 4];

/// A piece's two rectangles, exactly and in face coordinates: the walk
/// computes them once for the horizon test and the placement.
#[derive(Clone, Copy, Debug)]
pub struct PieceRects {
    pub fixed: [FixedRect; 2],
    pub face: [Rect; 2],
}

/// Half the patch side in fixed-point units (the centre of the symmetries).
const HALF_PATCH: i64 = PATCH_SIDE as i64 * UNITS_PER_LEVEL0_CELL / 2;

/// `RECT_STEPS[orientation]`: a P's 2×2 block and fifth cell under an
/// orientation, as `[x0, y0, x1, y1]` in cells from its reference point.
/// The block spans `o` to `o + 2·v1 + 2·v2` and the cell `o + 2·v2` to
/// `o + v1 + 3·v2`, with `(v1, v2)` the canonical axes under the
/// orientation.
const RECT_STEPS: [[FixedRect; 2]; 8] = rect_steps();

const fn rect_steps() -> [[FixedRect; 2]; 8] {
    const fn span(a: [i64; 2], b: [i64; 2]) -> FixedRect {
        let (x0, x1) = if a[0] < b[0] {
            (a[0], b[0])
        } else {
            (b[0], a[0])
        };
        let (y0, y1) = if a[1] < b[1] {
            (a[1], b[1])
        } else {
            (b[1], a[1])
        };
        [x0, y0, x1, y1]
    }
    let mut out = [[[0; 4]; 2]; 8];
    let mut k = 0;
    while k < 8 {
        let m = Symmetry::from_index(k as u8).matrix();
        // v1 = (m0, m2), v2 = (m1, m3).
        let (a, b, c, d) = (m[0] as i64, m[1] as i64, m[2] as i64, m[3] as i64);
        out[k] = [
            span([0, 0], [2 * a + 2 * b, 2 * c + 2 * d]),
            span([2 * b, 2 * d], [a + 3 * b, c + 3 * d]),
        ];
        k += 1;
    }
    out
}

/// A patch laid onto a face under a symmetry of the square.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PatchFrame {
    /// The base face, 0..12.
    pub face: u8,
    /// The symmetry applied to the patch about its centre.
    pub symmetry: Symmetry,
}

impl PatchFrame {
    /// Face coordinates of a patch point (fixed-point units, as f64).
    #[inline]
    pub fn face_point(&self, p: DVec2) -> DVec2 {
        let m = self.symmetry.matrix();
        let c = p / PATCH_UNITS - 0.5;
        let x = m[0] as f64 * c.x + m[1] as f64 * c.y;
        let y = m[2] as f64 * c.x + m[3] as f64 * c.y;
        DVec2::new((x + 0.5).clamp(0.0, 1.0), (y + 0.5).clamp(0.0, 1.0))
    }

    /// The pentomino as two face rectangles: its 2×2 block (canonical cells
    /// (0,0)–(1,1)) and its fifth cell (canonical (0,2)).
    #[inline]
    pub fn rects(&self, p: &Pentomino) -> [Rect; 2] {
        self.piece_rects(p).face
    }

    /// [`PatchFrame::fixed_rects`] and [`PatchFrame::rects`] together.
    #[inline]
    pub fn piece_rects(&self, p: &Pentomino) -> PieceRects {
        let fixed = self.fixed_rects(p);
        let s = 1.0 / PATCH_UNITS;
        PieceRects {
            fixed,
            face: fixed.map(|r| {
                (
                    r[0] as f64 * s,
                    r[1] as f64 * s,
                    r[2] as f64 * s,
                    r[3] as f64 * s,
                )
            }),
        }
    }

    /// A patch point after the frame's symmetry, exactly (patch units).
    #[inline]
    fn face_point_fixed(&self, p: I64Vec2) -> I64Vec2 {
        self.symmetry.apply_i64(p - I64Vec2::splat(HALF_PATCH)) + I64Vec2::splat(HALF_PATCH)
    }

    /// [`PatchFrame::rects`] in exact patch units.
    ///
    /// The frame's symmetry is linear about the patch centre, so the
    /// corners are the mapped origin plus multiples of the cell size, the
    /// multiples fixed by `symmetry ∘ orientation` (`RECT_STEPS`): one
    /// point mapped about the centre instead of six (the corners and the
    /// basis), the same integers.
    #[inline]
    pub fn fixed_rects(&self, p: &Pentomino) -> [FixedRect; 2] {
        let o = self.face_point_fixed(p.origin);
        let mapped = self.symmetry.compose(p.orientation);
        let s = p.cell_size();
        RECT_STEPS[usize::from(mapped.index())]
            .map(|[x0, y0, x1, y1]| [o.x + x0 * s, o.y + y0 * s, o.x + x1 * s, o.y + y1 * s])
    }

    /// Face coordinates of a canonical-frame position inside the pentomino.
    #[inline]
    pub fn position(&self, p: &Pentomino, k: DVec2) -> DVec2 {
        self.face_point(p.position(k.x, k.y))
    }
}

/// The area of a level-`level` pentomino in face units (the face is 1).
#[inline]
pub fn pentomino_face_area(level: u8) -> f64 {
    let side = 1.0 / (PATCH_SIDE as f64 * (1u64 << level) as f64);
    5.0 * side * side
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tiling::seed_patches;

    /// The rectangles as the corners mapped one by one through the frame
    /// (the definition [`PatchFrame::fixed_rects`] shortcuts).
    fn fixed_rects_by_corners(frame: &PatchFrame, p: &Pentomino) -> [FixedRect; 2] {
        let o = p.origin;
        let (v1, v2) = p.basis();
        let span = |a: I64Vec2, b: I64Vec2| {
            let a = frame.face_point_fixed(a);
            let b = frame.face_point_fixed(b);
            [a.x.min(b.x), a.y.min(b.y), a.x.max(b.x), a.y.max(b.y)]
        };
        [
            span(o, o + 2 * v1 + 2 * v2),
            span(o + 2 * v2, o + v1 + 3 * v2),
        ]
    }

    /// The shortcut gives the corner-by-corner rectangles exactly, for every
    /// piece of 8 seed patches down to level 3 (plus one deep path to level
    /// 12), under all 8 symmetries.
    #[test]
    fn fixed_rects_map_the_corners_exactly() {
        let patches = seed_patches();
        let mut checked = 0;
        for patch in patches.iter().step_by(patches.len() / 8) {
            let mut pieces: Vec<Pentomino> = patch.pieces.to_vec();
            let mut level = pieces.clone();
            for _ in 0..3 {
                level = level.iter().flat_map(|p| p.children().unwrap()).collect();
                pieces.extend(&level);
            }
            let mut deep = patch.pieces[7];
            for k in 0..12 {
                deep = deep.children().unwrap()[k % 4];
                pieces.push(deep);
            }
            for s in Symmetry::ALL {
                let frame = PatchFrame {
                    face: 3,
                    symmetry: s,
                };
                for p in &pieces {
                    assert_eq!(
                        frame.fixed_rects(p),
                        fixed_rects_by_corners(&frame, p),
                        "{s:?} {p:?}"
                    );
                    checked += 1;
                }
            }
        }
        assert!(checked > 8 * 8 * 1700, "{checked}");
    }

    #[test]
    fn a_patch_covers_the_face_exactly_under_every_symmetry() {
        let patch = &seed_patches()[0];
        for s in Symmetry::ALL {
            let frame = PatchFrame {
                face: 0,
                symmetry: s,
            };
            let mut area = 0.0;
            for piece in &patch.pieces {
                for r in frame.rects(piece) {
                    assert!(r.0 >= 0.0 && r.1 >= 0.0 && r.2 <= 1.0 && r.3 <= 1.0);
                    area += (r.2 - r.0) * (r.3 - r.1);
                }
                assert!(
                    (frame
                        .rects(piece)
                        .iter()
                        .map(|r| (r.2 - r.0) * (r.3 - r.1))
                        .sum::<f64>()
                        - pentomino_face_area(0))
                    .abs()
                        < 1e-15
                );
            }
            assert!((area - 1.0).abs() < 1e-12, "{s:?}: {area}");
        }
    }

    #[test]
    fn exact_rectangles_agree_with_the_float_map() {
        let patch = &seed_patches()[11];
        for s in Symmetry::ALL {
            let frame = PatchFrame {
                face: 2,
                symmetry: s,
            };
            for piece in patch.pieces.iter().flat_map(|p| p.children().unwrap()) {
                let [a, _] = frame.rects(&piece);
                let o = frame.face_point(piece.origin.as_dvec2());
                // The reference point is a corner of the 2×2 block.
                assert!((o.x - a.0).abs() < 1e-15 || (o.x - a.2).abs() < 1e-15);
                assert!((o.y - a.1).abs() < 1e-15 || (o.y - a.3).abs() < 1e-15);
            }
        }
    }

    #[test]
    fn the_centroid_maps_inside_the_pentomino_rectangles() {
        let patch = &seed_patches()[3];
        let frame = PatchFrame {
            face: 5,
            symmetry: Symmetry::from_index(6),
        };
        for piece in &patch.pieces {
            let q = frame.position(piece, crate::tables::P_CENTROID);
            let inside = frame
                .rects(piece)
                .iter()
                .any(|r| q.x >= r.0 && q.x <= r.2 && q.y >= r.1 && q.y <= r.3);
            assert!(inside, "{piece:?}");
        }
    }
}
