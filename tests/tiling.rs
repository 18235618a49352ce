//! Integration tests of the tiling geometry: the derived production rules,
//! the stored seed patches, exact subdivision, codes and thresholds, and
//! non-periodicity.

use glam::{I64Vec2, IVec2};
use polyomino::tiling::generator::generate_seed_patch_data;
use polyomino::tiling::patch::{PatchRaster, decode_layouts};
use polyomino::tiling::rules::{doubled_p_cells, enumerate_doubled_p_tilings};
use polyomino::tiling::{
    MAX_LEVEL, P_CELLS, Pentomino, SEED_PATCH_DATA, Symmetry, TilingError, rules, seed_patches,
};
use std::collections::HashSet;

#[test]
fn doubled_p_has_exactly_two_tilings_by_four_p_pentominoes() {
    let tilings = enumerate_doubled_p_tilings();
    for (i, t) in tilings.iter().enumerate() {
        println!("subdivision scheme {i}: {t:?}");
    }
    assert_eq!(tilings.len(), 2, "the paper's two subdivision schemes");
    let region: HashSet<IVec2> = doubled_p_cells().into_iter().collect();
    assert_eq!(region.len(), 20);
    for t in &tilings {
        let mut covered = HashSet::new();
        for &(s, o) in t {
            for c in P_CELLS {
                assert!(covered.insert(s.apply_cell(c) + o), "overlap in {t:?}");
            }
        }
        assert_eq!(covered, region);
    }
    assert_ne!(tilings[0], tilings[1]);
    // The rules are these tilings, in the same child order.
    for (rule, t) in rules().iter().zip(&tilings) {
        for (child, &(s, o)) in rule.children.iter().zip(t) {
            assert_eq!((child.orientation, child.origin), (s, o));
        }
    }
}

/// The tiling as a label grid, relabelled in raster order of first
/// appearance, then minimised over the 8 symmetries of the square: equal
/// exactly for tilings equivalent under a symmetry.
fn canonical_grid(pieces: &[Pentomino]) -> Vec<u8> {
    let raster = PatchRaster::new(pieces, 0).unwrap();
    let n = raster.side as i32;
    Symmetry::ALL
        .iter()
        .map(|&t| {
            let far = IVec2::splat(n - 1);
            let shift = -t.apply_cell(IVec2::ZERO).min(t.apply_cell(far));
            let mut grid = vec![u32::MAX; (n * n) as usize];
            for y in 0..n {
                for x in 0..n {
                    let c = t.apply_cell(IVec2::new(x, y)) + shift;
                    grid[(c.y * n + c.x) as usize] = raster.owner[(y * n + x) as usize];
                }
            }
            let mut relabel = std::collections::HashMap::new();
            grid.iter()
                .map(|o| {
                    let next = relabel.len() as u8;
                    *relabel.entry(*o).or_insert(next)
                })
                .collect::<Vec<u8>>()
        })
        .min()
        .unwrap()
}

#[test]
fn seed_patches_are_at_least_1024_distinct_tilings_up_to_symmetry() {
    let patches = seed_patches();
    println!("{} seed patches", patches.len());
    assert!(patches.len() >= 1024);
    let mut seen = HashSet::new();
    let mut schemes = [0usize; 2];
    for patch in patches {
        assert_eq!(patch.pieces.len(), 20);
        PatchRaster::new(&patch.pieces, 0).expect("a seed patch tiles the 10×10 square");
        assert!(
            seen.insert(canonical_grid(&patch.pieces)),
            "duplicate patch"
        );
        for p in &patch.pieces {
            assert_eq!((p.level, p.code), (0, 0));
            schemes[usize::from(p.scheme)] += 1;
        }
    }
    // Both schemes are well represented.
    assert!(schemes[0] > patches.len() * 5 && schemes[1] > patches.len() * 5);
}

#[test]
fn regenerating_the_seed_patches_gives_identical_bytes() {
    let regenerated = generate_seed_patch_data().unwrap();
    assert_eq!(regenerated.len(), SEED_PATCH_DATA.len());
    assert!(
        regenerated == SEED_PATCH_DATA,
        "run `cargo run --release --bin gen-patches`"
    );
    assert_eq!(
        decode_layouts(SEED_PATCH_DATA).unwrap().len(),
        seed_patches().len()
    );
}

#[test]
fn corrupt_patch_data_is_refused_with_a_reason() {
    let mut data = SEED_PATCH_DATA.to_vec();
    data[12] = 0xF0;
    let err = decode_layouts(&data).unwrap_err();
    assert!(err.to_string().contains("patch 0"), "{err}");
    // A bad header or length is no patch's fault, and names none.
    let err = decode_layouts(&data[..8]).unwrap_err();
    assert!(
        err.to_string().contains("header") && !err.to_string().contains("patch 0"),
        "{err}"
    );
    let mut truncated = SEED_PATCH_DATA.to_vec();
    truncated.pop();
    let err = decode_layouts(&truncated).unwrap_err();
    assert!(
        err.to_string().contains("length") && !err.to_string().contains("patch 0"),
        "{err}"
    );
}

/// Counts, per cell of the level's grid, how many pieces cover it.
fn coverage(pieces: &[Pentomino], level: u8) -> Vec<u8> {
    let side = 10usize << level;
    let mut count = vec![0u8; side * side];
    for p in pieces {
        for c in p.cells() {
            assert!(c.x >= 0 && c.y >= 0 && (c.x as usize) < side && (c.y as usize) < side);
            count[c.y as usize * side + c.x as usize] += 1;
        }
    }
    count
}

#[test]
fn subdivision_tiles_the_square_exactly_at_depths_0_to_7() {
    let patch = &seed_patches()[0];
    let mut pieces = patch.pieces.to_vec();
    for depth in 0..=7u8 {
        assert_eq!(pieces.len(), 20 << (2 * depth));
        assert!(pieces.iter().all(|p| p.level == depth));
        assert!(coverage(&pieces, depth).iter().all(|&c| c == 1));
        if depth < 7 {
            pieces = polyomino::tiling::patch::subdivide(&pieces).unwrap();
        }
    }
    // More patches, less deep.
    for patch in seed_patches().iter().step_by(97) {
        let pieces = patch.pieces_at(4).unwrap();
        assert_eq!(pieces.len(), 20 * 256);
        assert!(coverage(&pieces, 4).iter().all(|&c| c == 1));
    }
}

#[test]
fn thresholds_are_distinct_within_each_level_0_piece_at_every_depth() {
    for patch in seed_patches().iter().take(3) {
        for root in &patch.pieces {
            let mut pieces = vec![*root];
            for depth in 0..=7u8 {
                let mut codes: Vec<u64> = pieces.iter().map(|p| p.code).collect();
                codes.sort_unstable();
                // 4^depth distinct thresholds: exactly 0, 1, …, 4^depth − 1.
                assert!(codes.iter().enumerate().all(|(i, &c)| c == i as u64));
                let mut fractions: Vec<u64> = pieces.iter().map(|p| p.threshold_digits()).collect();
                fractions.sort_unstable();
                fractions.dedup();
                assert_eq!(fractions.len(), pieces.len());
                assert!(pieces.iter().all(|p| (0.0..1.0).contains(&p.threshold())));
                if depth < 7 {
                    pieces = polyomino::tiling::patch::subdivide(&pieces).unwrap();
                }
            }
        }
    }
}

#[test]
fn codes_are_left_concatenated_ordinals() {
    let root = seed_patches()[5].pieces[3];
    let mut p = root;
    let mut path = Vec::new();
    for step in 0..12u8 {
        let ordinal = (step as usize * 7 + 1) % 4;
        // The digit is the child's rank from the rank table, not its ordinal.
        let digit = polyomino::tables::ranks().digit(p.structural_index, ordinal);
        p = p.children().unwrap()[ordinal];
        path.push(u64::from(digit));
    }
    // Newest digit is the most significant base-4 digit.
    let expected = path.iter().rev().fold(0u64, |acc, &d| acc * 4 + d);
    assert_eq!(p.code, expected);
    let fraction = p.threshold_digits() as f64 / 2f64.powi(64);
    assert!((fraction - p.threshold()).abs() < 1e-12);
}

#[test]
fn subdivision_past_level_31_is_a_clear_error() {
    let mut p = seed_patches()[0].pieces[0];
    for _ in 0..MAX_LEVEL {
        // Always the child whose code digit is 3.
        let ranks = polyomino::tables::ranks();
        let ordinal = (0..4)
            .find(|&o| ranks.digit(p.structural_index, o) == 3)
            .unwrap();
        p = p.children().unwrap()[ordinal];
    }
    assert_eq!(p.level, 31);
    assert_eq!(p.cell_size(), 1);
    let err = p.children().unwrap_err();
    assert_eq!(err, TilingError::TooDeep { level: 32 });
    assert!(err.to_string().contains("maximum subdivision level 31"));
    // The code of the level-31 piece used all 62 bits: digit 3 at every level.
    assert_eq!(p.code, (1u64 << 62) - 1);
}

#[test]
fn unknown_structural_index_is_an_error() {
    let mut p = seed_patches()[0].pieces[0];
    p.structural_index = u32::MAX;
    assert!(matches!(
        p.children(),
        Err(TilingError::UnknownStructuralIndex { .. })
    ));
    p.structural_index = 0;
    p.scheme = 7;
    assert!(matches!(
        p.children(),
        Err(TilingError::UnknownScheme { scheme: 7 })
    ));
}

/// Label of each cell: the owner's orientation, scheme and which of its 5
/// canonical cells this is — equal labels on two translated grids mean the
/// tilings coincide there.
fn cell_labels(pieces: &[Pentomino], level: u8) -> (usize, Vec<u8>) {
    let side = 10usize << level;
    let mut label = vec![0u8; side * side];
    for p in pieces {
        for (k, c) in p.cells().iter().enumerate() {
            label[c.y as usize * side + c.x as usize] =
                p.orientation.index() | p.scheme << 3 | (k as u8) << 4;
        }
    }
    (side, label)
}

#[test]
fn deep_subdivision_is_not_periodic_in_a_window() {
    // Level 6 of a seed piece region: 640×640 cells. No translation by up to
    // 96 cells maps the central 256×256 window onto itself.
    let level = 6;
    let pieces = seed_patches()[1].pieces_at(level).unwrap();
    let (side, label) = cell_labels(&pieces, level);
    let (w0, w1) = (192usize, 448usize);
    let max_shift = 96i64;
    for dy in -max_shift..=max_shift {
        for dx in -max_shift..=max_shift {
            if dx == 0 && dy == 0 {
                continue;
            }
            let same = (w0..w1).all(|y| {
                (w0..w1).all(|x| {
                    let (x2, y2) = ((x as i64 + dx) as usize, (y as i64 + dy) as usize);
                    label[y * side + x] == label[y2 * side + x2]
                })
            });
            assert!(!same, "window is periodic with period ({dx}, {dy})");
        }
    }
}

#[test]
fn basis_vectors_and_reference_points_are_exact() {
    let p = seed_patches()[2].pieces[7];
    let (v1, v2) = p.basis();
    assert_eq!(v1.x.abs() + v1.y.abs(), 1 << 31);
    assert_eq!(v1.dot(v2), 0);
    for c in P_CELLS {
        // The centre of each canonical cell lies in the piece.
        let centre = p.lattice_point(c) * 2 + v1 + v2;
        assert!(p.contains_point(centre / 2));
        assert!(Pentomino::contains(c.x as f64 + 0.5, c.y as f64 + 0.5));
    }
    assert!(!Pentomino::contains(1.5, 2.5));
    assert_eq!(p.position(0.0, 0.0), p.origin.as_dvec2());
    assert_eq!(p.lattice_point(IVec2::ZERO), p.origin);
    // Outside the box.
    assert!(!p.contains_point(p.lattice_point(IVec2::new(-1, -1))));
}

mod properties {
    use super::*;
    use proptest::prelude::*;

    fn symmetry() -> impl Strategy<Value = Symmetry> {
        (0u8..8).prop_map(Symmetry::from_index)
    }

    proptest! {
        #[test]
        fn symmetry_group_laws(a in symmetry(), b in symmetry(), c in symmetry(),
                               x in -1000i32..1000, y in -1000i32..1000) {
            let v = IVec2::new(x, y);
            prop_assert_eq!(a.compose(b).compose(c), a.compose(b.compose(c)));
            prop_assert_eq!(a.compose(Symmetry::IDENTITY), a);
            prop_assert_eq!(Symmetry::IDENTITY.compose(a), a);
            prop_assert_eq!(a.compose(a.inverse()), Symmetry::IDENTITY);
            prop_assert_eq!(a.compose(b).apply(v), a.apply(b.apply(v)));
            prop_assert_eq!(a.compose(b).apply_cell(v), a.apply_cell(b.apply_cell(v)));
            prop_assert_eq!(a.inverse().apply_cell(a.apply_cell(v)), v);
            prop_assert_eq!(a.compose(b).is_reflection(), a.is_reflection() != b.is_reflection());
            // Isometry.
            prop_assert_eq!(a.apply(v).length_squared(), v.length_squared());
        }

        #[test]
        fn subdivision_preserves_area_and_containment(
            patch in 0usize..1024, piece in 0usize..20,
            path in proptest::collection::vec(0usize..4, 0..9),
        ) {
            let mut p = seed_patches()[patch % seed_patches().len()].pieces[piece];
            for &ordinal in &path {
                let children = p.children().unwrap();
                let level = p.level + 1;
                let mut parent_cells: Vec<I64Vec2> = p.cells_at(level).unwrap();
                let mut child_cells: Vec<I64Vec2> =
                    children.iter().flat_map(|c| c.cells()).collect();
                parent_cells.sort_by_key(|c| (c.y, c.x));
                child_cells.sort_by_key(|c| (c.y, c.x));
                // The children cover exactly the parent: same area, no overlap.
                prop_assert_eq!(&child_cells, &parent_cells);
                for c in &children {
                    prop_assert_eq!(c.level, level);
                    prop_assert_eq!(c.cell_size() * 2, p.cell_size());
                    // Reference point and basis are exact lattice points of the parent.
                    let (v1, v2) = c.basis();
                    prop_assert_eq!(v1.x.abs() + v1.y.abs(), c.cell_size());
                    prop_assert_eq!(v2.x.abs() + v2.y.abs(), c.cell_size());
                    prop_assert_eq!(c.origin.x % c.cell_size(), 0);
                    prop_assert_eq!(c.origin.y % c.cell_size(), 0);
                }
                p = children[ordinal];
            }
        }

        #[test]
        fn canonical_positions_map_into_the_piece(
            patch in 0usize..1024, piece in 0usize..20, depth in 0u8..6,
            k1 in 0.0f64..2.0, k2 in 0.0f64..3.0,
        ) {
            let mut p = seed_patches()[patch % seed_patches().len()].pieces[piece];
            for _ in 0..depth {
                p = p.children().unwrap()[usize::from(depth) % 4];
            }
            let inside = Pentomino::contains(k1, k2);
            // Nudge away from cell edges so rounding to a point is unambiguous.
            let pos = p.position(k1, k2);
            let point = I64Vec2::new(pos.x.floor() as i64, pos.y.floor() as i64);
            let frac_k = (k1.fract().min(1.0 - k1.fract())).min(k2.fract().min(1.0 - k2.fract()));
            if frac_k > 1e-6 {
                prop_assert_eq!(p.contains_point(point), inside);
            }
        }
    }
}

#[test]
fn oversized_rasters_and_odd_levels_are_errors_not_panics() {
    let p = seed_patches()[0].pieces[0];
    assert!(matches!(
        p.cells_at(31),
        Err(TilingError::RasterTooLarge { .. })
    ));
    assert!(matches!(
        p.cells_at(40),
        Err(TilingError::TooDeep { level: 40 })
    ));
    assert_eq!(p.cells_at(2).unwrap().len(), 5 * 16);
    let mut odd = p;
    odd.level = 255;
    assert!(matches!(
        odd.children(),
        Err(TilingError::TooDeep { level: 255 })
    ));
    let _ = odd.threshold_digits();
    assert!(PatchRaster::new(&[p], 13).is_err());
    // Past its own limit, or with pieces too few to tile the patch, a patch
    // raster is refused before its cells are allocated (level 12 of an
    // empty slice allocated 6.7 GB).
    assert!(matches!(
        PatchRaster::new(&[], 11),
        Err(TilingError::RasterTooLarge { level: 11 })
    ));
    assert!(matches!(
        PatchRaster::new(&[], 10),
        Err(TilingError::WrongPieceCount {
            level: 10,
            expected: 20_971_520,
            found: 0
        })
    ));
}
