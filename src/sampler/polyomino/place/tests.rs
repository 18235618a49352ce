//! Tests of density placement: the cell counts, each placement path's
//! distribution against the density, and every point inside its piece.

use super::*;
use crate::sampler::polyomino::piece_energy::union_energy;

/// [`fewest_cells`] is a lower bound of the cells a piece's spans hold,
/// and the least of them at each level (reached somewhere), for every
/// piece of levels 0–4 of a few seed patches under every symmetry, at
/// table depths 3–9: whether a level's pieces all go to the alias tables
/// is decided from it without their spans.
#[test]
fn fewest_cells_is_the_least_count_of_each_level() {
    let patches = seed_patches();
    let mut checked = 0;
    for depth in 3..=9u8 {
        let mut least = [usize::MAX; 5];
        for patch in patches.iter().step_by(patches.len() / 3) {
            let mut level: Vec<Pentomino> = patch.pieces.to_vec();
            for l in 0..5u8 {
                for symmetry in Symmetry::ALL {
                    let frame = PatchFrame { face: 0, symmetry };
                    for piece in &level {
                        let count = cell_count(&fixed_spans(depth, &frame.fixed_rects(piece)));
                        assert!(
                            count >= fewest_cells(depth, l),
                            "depth {depth}, level {l}: {count} < {}",
                            fewest_cells(depth, l)
                        );
                        least[usize::from(l)] = least[usize::from(l)].min(count);
                        checked += 1;
                    }
                }
                if l < 4 {
                    level = level.iter().flat_map(|p| p.children().unwrap()).collect();
                }
            }
        }
        for (l, &least) in least.iter().enumerate() {
            assert_eq!(
                least,
                fewest_cells(depth, l as u8),
                "depth {depth}, level {l}"
            );
        }
    }
    assert!(checked > 7 * 3 * 8 * 6000, "{checked}");
}

/// [`fixed_spans`] holds exactly the table cells a piece's rectangles
/// overlap with positive area (by integer arithmetic), and nothing the
/// face coordinates' spans leave out; where those hold more, the extra
/// cells are slivers of rounding width. Every piece of levels 0–5 of a
/// seed patch under every symmetry, at table depths 0–9.
#[test]
fn fixed_spans_are_exactly_the_overlapped_cells() {
    let patches = seed_patches();
    let (mut pieces, mut slivers) = (0, 0);
    for patch in patches.iter().skip(patches.len() / 2).take(1) {
        let mut level: Vec<Pentomino> = patch.pieces.to_vec();
        for l in 0..=5u8 {
            for symmetry in Symmetry::ALL {
                let frame = PatchFrame { face: 0, symmetry };
                for piece in &level {
                    let rects = frame.piece_rects(piece);
                    for depth in 0..=9u8 {
                        let side = 1usize << depth;
                        let units = crate::sampler::polyomino::frame::PATCH_UNITS as i64 >> depth;
                        let exact = fixed_spans(depth, &rects.fixed);
                        let rounded = spans(side, &rects.face);
                        for k in 0..2 {
                            let [x0, y0, x1, y1] = rects.fixed[k];
                            let overlaps = |lo: i64, hi: i64, i: usize| {
                                (i as i64) * units < hi && (i as i64 + 1) * units > lo
                            };
                            let ((i0, i1), (j0, j1)) = exact[k];
                            for i in 0..side {
                                assert_eq!((i0..i1).contains(&i), overlaps(x0, x1, i), "x {i}");
                            }
                            for j in 0..side {
                                assert_eq!((j0..j1).contains(&j), overlaps(y0, y1, j), "y {j}");
                            }
                            let ((a0, a1), (b0, b1)) = rounded[k];
                            assert!(a0 <= i0 && i1 <= a1 && b0 <= j0 && j1 <= b1);
                            let r = rects.face[k];
                            let inv = 1.0 / side as f64;
                            for i in (a0..i0).chain(i1..a1) {
                                assert!(overlap(r.0, r.2, i, inv) < 1e-12, "{i}");
                                slivers += 1;
                            }
                            for j in (b0..j0).chain(j1..b1) {
                                assert!(overlap(r.1, r.3, j, inv) < 1e-12, "{j}");
                                slivers += 1;
                            }
                        }
                    }
                    pieces += 1;
                }
            }
            if l < 5 {
                level = level.iter().flat_map(|p| p.children().unwrap()).collect();
            }
        }
    }
    println!("{pieces} pieces, {slivers} slivers in the rounded spans");
    assert_eq!(pieces, 8 * 20 * 1365);
}

/// [`place_in_cells`] from explicit uniform numbers.
fn place_u(
    sat: &FaceSat,
    face: usize,
    rects: &[Rect; 2],
    energy: f64,
    u: [f64; 3],
) -> Option<Placed> {
    place_in_cells(sat, face, rects, &spans(sat.side(), rects), energy, u)
}
use crate::tiling::{Symmetry, seed_patches};
use proptest::prelude::*;
use rand::SeedableRng;
use std::sync::OnceLock;

/// A pseudo-random energy per nested cell, a seventh of them zero.
fn sat(depth: u8) -> FaceSat {
    FaceSat::from_cell_energies(depth, |i| {
        let h = i.wrapping_mul(0x9E37_79B9_7F4A_7C15).rotate_left(23);
        if h.is_multiple_of(7) {
            0.0
        } else {
            1.0 + (h % 97) as f64
        }
    })
}

fn next(state: &mut u64) -> f64 {
    *state = state
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (*state >> 11) as f64 / (1u64 << 53) as f64
}

/// How a check expects the points to be placed.
#[derive(Clone, Copy, PartialEq)]
enum Path {
    /// Every point by a row and a cell, none by the fallback.
    Rows,
    /// Every point by enumerating the few cells (at most
    /// [`FEW_CELLS`]).
    Cells,
    /// By the CDF inversion (past [`MAX_CELLS`]).
    Inversion,
}

/// Histograms placed points over a grid of sub-rectangles and checks
/// each against its share of the pentomino's energy; also checks that
/// every point lies in one of the rectangles, on a cell of positive
/// density equal to the one reported, and came by `path`.
fn check_follows_density(sat: &FaceSat, face: usize, rects: [Rect; 2], path: Path) {
    let energy: f64 = rects
        .iter()
        .map(|r| sat.rect(face, r.0, r.1, r.2, r.3))
        .sum();
    let bins = 6usize;
    // Bins: a bins×bins grid over each rectangle.
    let bin_of = |r: &Rect, x: f64, y: f64| {
        let bx = (((x - r.0) / (r.2 - r.0)) * bins as f64) as usize;
        let by = (((y - r.1) / (r.3 - r.1)) * bins as f64) as usize;
        by.min(bins - 1) * bins + bx.min(bins - 1)
    };
    let mut hist = vec![0usize; 2 * bins * bins];
    // Points by cells that a scan by rows put elsewhere (round-off at
    // the running masses' boundaries only).
    let mut moved = 0;
    let n = 120_000;
    let mut state = 99u64;
    for _ in 0..n {
        let u = [next(&mut state), next(&mut state), next(&mut state)];
        let p = place_u(sat, face, &rects, energy, u).expect("energy > 0");
        let by_rows = place_by_rows(sat, face, &rects, &spans(sat.side(), &rects), u);
        match path {
            Path::Rows => assert_eq!(by_rows, Some(Some(p)), "not by rows: {u:?}"),
            Path::Cells => {
                let spans = spans(sat.side(), &rects);
                assert_eq!(Some(p), place_by_cells(sat, face, &rects, &spans, u));
                let q = by_rows.flatten().expect("the rows place it too");
                let apart = (q.x - p.x).abs().max((q.y - p.y).abs()) > 1e-9;
                moved += usize::from(q.density != p.density || apart);
            }
            Path::Inversion => {
                assert_eq!(Some(p), place_by_inversion(sat, face, &rects, energy, u))
            }
        }
        let k = rects
            .iter()
            .position(|r| p.x >= r.0 && p.x <= r.2 && p.y >= r.1 && p.y <= r.3)
            .unwrap_or_else(|| panic!("{p:?} outside {rects:?}"));
        assert!(p.density > 0.0, "{p:?}");
        assert_eq!(p.density, sat.density(face, p.x, p.y), "{p:?}");
        hist[k * bins * bins + bin_of(&rects[k], p.x, p.y)] += 1;
    }
    assert!(
        moved <= n / 10_000,
        "{moved} points in other cells than by rows"
    );
    for (k, r) in rects.iter().enumerate() {
        let (w, h) = ((r.2 - r.0) / bins as f64, (r.3 - r.1) / bins as f64);
        for by in 0..bins {
            for bx in 0..bins {
                let (x0, y0) = (r.0 + bx as f64 * w, r.1 + by as f64 * h);
                let want = n as f64 * sat.rect(face, x0, y0, x0 + w, y0 + h) / energy;
                let got = hist[k * bins * bins + by * bins + bx] as f64;
                assert!(
                    (got - want).abs() <= 5.0 * want.sqrt() + 2.0,
                    "rect {k} bin ({bx},{by}): {got} vs {want}"
                );
            }
        }
    }
}

#[test]
fn small_pentominoes_choose_a_row_then_a_cell_and_follow_the_density() {
    // Depth 5: 32 cells per side. A 2×2 square of side 0.1 and its 1×1
    // neighbour span 4–5 and 2–3 cells per side.
    let sat = sat(5);
    let rects = [(0.31, 0.42, 0.41, 0.52), (0.31, 0.52, 0.36, 0.57)];
    let cells = cell_count(&spans(32, &rects));
    assert!(
        cells <= MAX_CELLS,
        "{cells} cells: not the row-and-cell path"
    );
    check_follows_density(&sat, 3, rects, Path::Rows);
}

/// Rectangles narrower than a cell, inside one column each (the row's
/// first cell is its last, covered from `fa` to `fb`), over 2–3 rows:
/// few enough cells to be enumerated, and the rows agree.
#[test]
fn sub_cell_pentominoes_follow_the_density_by_cells() {
    let sat = sat(5); // cells of 1/32 = 0.03125
    let rects = [(0.3187, 0.4, 0.3237, 0.45), (0.3441, 0.4, 0.3550, 0.43)];
    for ((i0, i1), _) in spans(32, &rects) {
        assert_eq!(i1 - i0, 1, "{rects:?}");
    }
    assert!(cell_count(&spans(32, &rects)) <= FEW_CELLS);
    check_follows_density(&sat, 4, rects, Path::Cells);
}

/// Two rectangles over 2×2 cells each, 8 cells in all (the most that are
/// enumerated): following the density.
#[test]
fn few_cell_pentominoes_follow_the_density_by_cells() {
    let sat = sat(5);
    let rects = [(0.30, 0.40, 0.33, 0.43), (0.33, 0.40, 0.345, 0.415)];
    let cells = cell_count(&spans(32, &rects));
    assert!((4..=FEW_CELLS).contains(&cells), "{cells} cells");
    check_follows_density(&sat, 6, rects, Path::Cells);
}

#[test]
fn large_pentominoes_invert_the_cdf_and_follow_the_density() {
    let sat = sat(5);
    let rects = [(0.1, 0.2, 0.5, 0.6), (0.1, 0.6, 0.3, 0.8)];
    check_follows_density(&sat, 7, rects, Path::Inversion);
}

#[test]
fn rectangles_on_cell_edges_place_only_in_overlapping_cells() {
    // [0.25, 0.5] at 4 cells per side is exactly cell 1: one cell, not 2.
    assert_eq!(cell_span(0.25, 0.5, 4), (1, 2));
    assert_eq!(cell_span(0.0, 1.0, 4), (0, 4));
    assert_eq!(cell_span(1.0, 1.0, 4), (3, 4));
    let sat = FaceSat::from_cell_energies(2, |i| 1.0 + i as f64);
    let rects = [(0.25, 0.25, 0.5, 0.5), (0.5, 0.25, 0.75, 0.5)];
    for u0 in [0.0, 0.3, 0.7, 1.0 - 1e-16] {
        let p = place_u(&sat, 0, &rects, 1.0, [u0, 0.5, 0.5]).unwrap();
        assert!(p.x > 0.25 && p.x < 0.75 && p.y > 0.25 && p.y < 0.5, "{p:?}");
        assert_eq!(p.density, sat.density(0, p.x, p.y));
    }
}

/// A cell's drawing mass and its reported density are one number: on a
/// table of wildly mixed energies (1e6, 1e-3, 0), where the prefix sums
/// lose the small cells in round-off, every cell that reports a positive
/// density is drawn when it is the only cell of the piece, and reports
/// that density.
#[test]
fn every_cell_with_a_density_can_be_drawn() {
    let depth = 5;
    let sat = FaceSat::from_cell_energies(depth, |i| {
        match i.wrapping_mul(0x9E37_79B9_7F4A_7C15).rotate_left(17) % 3 {
            0 => 1e6,
            1 => 1e-3,
            _ => 0.0,
        }
    });
    let side = 1usize << depth;
    let s = side as f64;
    let mut positive_cells = 0;
    for face in [0usize, 5, 11] {
        for iy in 0..side {
            for ix in 0..side {
                let density = sat.density(face, (ix as f64 + 0.5) / s, (iy as f64 + 0.5) / s);
                let cell = (
                    ix as f64 / s,
                    iy as f64 / s,
                    (ix + 1) as f64 / s,
                    (iy + 1) as f64 / s,
                );
                // The second rectangle is empty: a zero-width strip.
                let empty = (cell.0, cell.1, cell.0, cell.3);
                let placed = place_u(&sat, face, &[cell, empty], 0.0, [0.5; 3]);
                if density > 0.0 {
                    positive_cells += 1;
                    let p = placed.unwrap_or_else(|| panic!("cell ({ix}, {iy}) of face {face}"));
                    assert_eq!(p.density, density);
                } else {
                    assert_eq!(placed, None);
                }
            }
        }
    }
    assert!(positive_cells > 1000, "{positive_cells}");
}

#[test]
fn an_empty_pentomino_places_nothing() {
    let sat = FaceSat::from_cell_energies(4, |_| 0.0);
    let rects = [(0.31, 0.42, 0.41, 0.52), (0.31, 0.52, 0.36, 0.57)];
    assert_eq!(place_u(&sat, 0, &rects, 0.0, [0.5; 3]), None);
}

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
        let mut placed = vec![place_u(sat, usize::from(face), &rects, energy, u)];
        if let Some(alias) = aliases.get(usize::from(level)) {
            let fixed = frame.fixed_rects(&piece);
            // Placed as the sampler's batch does it, the chosen cell
            // read ahead; and read by `place_now`, the same point.
            let placing = place_by_alias(alias, usize::from(face), &piece, &fixed, &mut rng)
                .map(|draw| PendingAlias { table: alias, draw });
            let ahead = placing.map(|p| p.place(sat, p.chosen_cell(sat)));
            prop_assert_eq!(ahead, placing.map(|p| p.place_now(sat)));
            placed.push(ahead);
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
