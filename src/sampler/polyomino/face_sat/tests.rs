//! Unit tests of the summed-area tables: exact rectangle integrals, the
//! integer corner lookup, CDF inversion and the ceiling shortcut.

use super::*;

/// The shortcut ceiling is `ceil`: on integers up to 1024 (cell spans
/// reach 2^13, by the same arithmetic), their neighbours an ulp away,
/// fractions, the ends of the range, −0 and NaN.
#[test]
fn ceil_index_is_the_ceiling() {
    let mut xs = vec![
        0.0,
        -0.0,
        0.5,
        1.0,
        2.0f64.powi(52) - 1.0,
        f64::MIN_POSITIVE,
    ];
    for k in 0..=1024u32 {
        let x = f64::from(k);
        xs.extend([x, x.next_up(), x.next_down().max(0.0), x + 0.25, x + 0.999]);
    }
    for x in xs {
        assert_eq!(ceil_index(x), x.ceil() as usize, "{x:e}");
    }
    assert_eq!(ceil_index(f64::NAN), 0);
}

/// The integer lookup reads the prefix sum itself at every cell corner,
/// and agrees with the f64 path to round-off elsewhere: at depths 0, 3, 7
/// and 9 (the deepest table), on every level-6 tiling point of a face
/// (every 7th row of them at depth 9), and a unit on either side of every
/// cell edge, where the floor decides the cell; coordinates past either end
/// clamp to the face.
#[test]
fn the_integer_lookup_is_the_f64_lookup() {
    let to_face = 1.0 / FACE_UNITS as f64;
    for depth in [0u8, 3, 7, 9] {
        let sat = FaceSat::from_cell_energies(depth, energies(depth));
        let (side, stride) = (sat.side, sat.side + 1);
        let cell = cell_units(depth);
        let scale = sat.face_total(5);
        let agrees = |x: i64, y: i64| {
            let got = sat.cumulative_fixed(5, x, y);
            let want = sat.cumulative(5, x as f64 * to_face, y as f64 * to_face);
            assert!(
                (got - want).abs() <= 1e-12 * scale,
                "depth {depth} ({x}, {y}): {got} vs {want}"
            );
        };
        for j in 0..=side {
            for i in 0..=side {
                let (x, y) = (i as i64 * cell, j as i64 * cell);
                assert_eq!(sat.cumulative_fixed(5, x, y), sat.table(5)[j * stride + i]);
            }
        }
        // Level-6 points: the tiling's corners at that level.
        let points = LEVEL0_CELLS_PER_SIDE << 6;
        let level6 = |k: i64| k << (MAX_LEVEL - 6);
        for ky in (0..=points).step_by(if depth == 9 { 7 } else { 1 }) {
            for kx in 0..=points {
                agrees(level6(kx), level6(ky));
            }
        }
        // A unit either side of each cell edge, against a fixed other
        // coordinate (inside a cell, except at depth 0, where it clamps to
        // the face's edge).
        let inner = cell / 3 + 5 * cell / 2;
        for k in 0..=side as i64 {
            for d in [-1, 1] {
                let edge = (k * cell + d).clamp(0, FACE_UNITS);
                agrees(edge, inner.min(FACE_UNITS));
                agrees(inner.min(FACE_UNITS), edge);
            }
        }
        // Past the ends: the clamped point's value.
        assert_eq!(sat.cumulative_fixed(5, -7, FACE_UNITS + 9), 0.0);
        let top_right = sat.cumulative_fixed(5, FACE_UNITS + 9, i64::MAX);
        assert_eq!(top_right, scale);
        for (x, y, clamped) in [
            (FACE_UNITS + 1, inner, (FACE_UNITS, inner)),
            (inner, i64::MIN, (inner, 0)),
            (i64::MAX, inner, (FACE_UNITS, inner)),
        ] {
            let want = sat.cumulative_fixed(5, clamped.0, clamped.1);
            assert_eq!(sat.cumulative_fixed(5, x, y), want, "({x}, {y})");
        }
    }
}

/// A deterministic pseudo-random energy per cell, with some zero cells.
fn energies(depth: u8) -> impl Fn(u64) -> f64 {
    move |i: u64| {
        let h = i.wrapping_mul(0x9E37_79B9_7F4A_7C15).rotate_left(17) ^ depth as u64;
        if h.is_multiple_of(7) {
            0.0
        } else {
            (h % 1000) as f64 / 100.0
        }
    }
}

fn brute_rect(depth: u8, face: usize, r: (f64, f64, f64, f64)) -> f64 {
    let side = 1usize << depth;
    let e = energies(depth);
    let mut sum = 0.0;
    for iy in 0..side {
        for ix in 0..side {
            let cx0 = ix as f64 / side as f64;
            let cy0 = iy as f64 / side as f64;
            let cx1 = cx0 + 1.0 / side as f64;
            let cy1 = cy0 + 1.0 / side as f64;
            let ox = (r.2.min(cx1) - r.0.max(cx0)).max(0.0);
            let oy = (r.3.min(cy1) - r.1.max(cy0)).max(0.0);
            let idx = face as u64 * (side * side) as u64 + interleave(ix as u32, iy as u32);
            sum += e(idx) * ox * oy * (side * side) as f64;
        }
    }
    sum
}

#[test]
fn interleave_matches_definition() {
    assert_eq!(interleave(0b11, 0), 0b0101);
    assert_eq!(interleave(0, 0b11), 0b1010);
    assert_eq!(interleave(u32::MAX >> 3, 0).count_ones(), 29);
}

#[test]
fn rectangle_integrals_are_exact_for_piecewise_constant_density() {
    let depth = 4;
    let sat = FaceSat::from_cell_energies(depth, energies(depth));
    let rects = [
        (0.0, 0.0, 1.0, 1.0),
        (0.1, 0.2, 0.37, 0.9),
        (0.03125, 0.5, 0.0625, 0.5625),
        (0.49, 0.49, 0.51, 0.51),
        (0.51, 0.52, 0.55, 0.56),
        (0.7, 0.0, 1.0, 0.013),
    ];
    for face in [0usize, 5, 11] {
        for r in rects {
            let want = brute_rect(depth, face, r);
            let got = sat.rect(face, r.0, r.1, r.2, r.3);
            assert!(
                (got - want).abs() <= 1e-11 * want.max(1.0),
                "{r:?}: {got} vs {want}"
            );
        }
    }
    let all: f64 = (0..12).map(|f| sat.face_total(f)).sum();
    assert!((all - sat.total()).abs() < 1e-9);
}

#[test]
fn sampling_in_a_rectangle_follows_the_density() {
    // Histogram of placed points over the cells a rectangle overlaps, against
    // each overlap's share of the rectangle's energy.
    let depth = 3;
    let sat = FaceSat::from_cell_energies(depth, energies(depth));
    let face = 4;
    let r = (0.1, 0.3, 0.6, 0.45);
    let side = 8usize;
    let mut hist = vec![0usize; side * side];
    let n = 200_000;
    let mut state = 12345u64;
    let mut next = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    for _ in 0..n {
        let p = sat
            .sample_in_rect(face, r, next(), next())
            .expect("rectangle has energy");
        assert!(
            p.x >= r.0 && p.x <= r.2 && p.y >= r.1 && p.y <= r.3,
            "{p:?}"
        );
        assert!(p.density > 0.0, "placed on a zero-density cell: {p:?}");
        hist[cell_of(p.y, side) * side + cell_of(p.x, side)] += 1;
    }
    let mass = sat.rect(face, r.0, r.1, r.2, r.3);
    for iy in 0..side {
        for ix in 0..side {
            let c = (
                (ix as f64 / 8.0).max(r.0),
                (iy as f64 / 8.0).max(r.1),
                ((ix + 1) as f64 / 8.0).min(r.2),
                ((iy + 1) as f64 / 8.0).min(r.3),
            );
            let expect = if c.2 > c.0 && c.3 > c.1 {
                n as f64 * sat.rect(face, c.0, c.1, c.2, c.3) / mass
            } else {
                0.0
            };
            let got = hist[iy * side + ix] as f64;
            let tol = 5.0 * expect.sqrt() + 1.0;
            assert!(
                (got - expect).abs() <= tol,
                "cell ({ix},{iy}): {got} vs {expect}"
            );
        }
    }
}

#[test]
fn empty_rectangle_places_nothing() {
    let sat = FaceSat::from_cell_energies(2, |_| 0.0);
    assert_eq!(sat.sample_in_rect(0, (0.0, 0.0, 1.0, 1.0), 0.5, 0.5), None);
    assert_eq!(sat.rect(0, 0.0, 0.0, 1.0, 1.0), 0.0);
}
