//! The shipped tables of the offline optimisation (issue 4): they load, they
//! are complete (every structural index × context column, every index's
//! child ranks), every position lies inside its pentomino, and the
//! generator is deterministic — the same bytes on every run and for any
//! thread count (checked on a small configuration; the full run takes
//! minutes and is checked by `polyomino optimize --check`).

use polyomino::structure::hierarchy;
use polyomino::tables::format::{decode_positions, decode_ranks};
use polyomino::tables::optimize::{OptimizeConfig, optimize};
use polyomino::tables::{CONTEXTS, POSITIONS_DATA, RANKS_DATA, positions, ranks};
use polyomino::tiling::pentomino::canonical_contains;

#[test]
fn shipped_positions_are_complete_and_inside_the_pentomino() {
    let n = hierarchy().index_count();
    let d = decode_positions(POSITIONS_DATA).expect("positions.bin decodes");
    assert_eq!(d.index_count, n, "one row per structural index");
    assert_eq!(d.columns, CONTEXTS);
    let t = positions();
    assert_eq!(t.index_count(), n);
    for index in 0..n as u32 {
        for k in 0..CONTEXTS {
            let p = t.position(index, k);
            assert!(
                canonical_contains(p.x, p.y),
                "index {index} context {k}: {p}"
            );
        }
    }
    // Every index occurred in the test patches (none left at the centroid),
    // and most entries were relaxed in their own context.
    let prov = t.provenance();
    assert_eq!(prov.centroid, 0, "{prov:?}");
    let total = (n * CONTEXTS) as f64;
    assert!(
        f64::from(prov.relaxed) / total > 0.9,
        "only {prov:?} of {total} entries relaxed"
    );
    // The relaxation moved the points: not all at one place.
    let distinct: std::collections::BTreeSet<_> = d.entries.iter().copied().collect();
    assert!(
        distinct.len() > 1000,
        "{} distinct positions",
        distinct.len()
    );
}

#[test]
fn shipped_ranks_are_permutations_for_every_index() {
    let rows = decode_ranks(RANKS_DATA).expect("ranks.bin decodes");
    assert_eq!(rows.len(), hierarchy().index_count());
    let r = ranks();
    let mut not_identity = 0;
    for (i, row) in rows.iter().enumerate() {
        let mut seen = [false; 4];
        for (o, &stored) in row.iter().enumerate() {
            let d = r.digit(i as u32, o);
            assert_eq!(d, stored);
            seen[usize::from(d)] = true;
        }
        assert!(seen.iter().all(|&s| s), "row {i}: {row:?}");
        not_identity += usize::from(*row != [0, 1, 2, 3]);
    }
    // The ranking chose: a quarter of the rows would be the identity's
    // cyclic rotations by chance; far from all of them are the identity.
    assert!(
        not_identity > rows.len() / 2,
        "{not_identity} non-identity rows"
    );
}

fn small_config() -> OptimizeConfig {
    OptimizeConfig {
        max_level: 2,
        quota: vec![2, 2, 1],
        patch_limit: 3,
        raster: vec![4, 3, 2],
        uniform_iterations: 2,
        rank_sweeps: 2,
        level_iterations: 1,
        shifts: vec![2, 1, 1],
        ..OptimizeConfig::default()
    }
}

#[test]
fn the_generator_is_deterministic_for_any_thread_count() {
    let config = small_config();
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| optimize(&config, &|_, _| {}).unwrap())
    };
    let a = run(1);
    let b = run(2);
    let c = run(2);
    assert_eq!(a.positions, b.positions);
    assert_eq!(a.ranks, b.ranks);
    assert_eq!(b.positions, c.positions);
    // And what it made is a valid table.
    let d = decode_positions(&a.positions).unwrap();
    assert!(d.provenance.relaxed > 0);
    decode_ranks(&a.ranks).unwrap();
}

#[test]
fn bad_parameters_are_refused_with_their_name() {
    let mut config = small_config();
    config.levels = 0;
    let e = optimize(&config, &|_, _| {}).unwrap_err();
    assert!(e.to_string().contains("levels"), "{e}");
    let mut config = small_config();
    config.raster = vec![0];
    let e = optimize(&config, &|_, _| {}).unwrap_err();
    assert!(e.to_string().contains("raster"), "{e}");
}

#[test]
fn context_columns_hold_different_positions() {
    // A piece kept alone and a piece kept with all 3 siblings want
    // different places; a table whose columns were not trained apart (or a
    // loader that read one column for all) would have them equal.
    let d = decode_positions(POSITIONS_DATA).expect("positions.bin decodes");
    let row = d.columns + 1;
    let differ = d
        .entries
        .chunks_exact(row)
        .filter(|r| r[0] != r[d.columns - 1])
        .count();
    assert!(
        differ > d.index_count / 2,
        "{differ} of {} indices differ between the first and last column",
        d.index_count
    );
}

#[test]
fn octave_start_points_keep_their_distance() {
    // At the octave start about 7 % of families keep two children. Read in
    // the wrong column, those siblings' points nearly coincide: δ_min was
    // 0.095 with the importance-indexed table. With family contexts it is
    // 0.46 over 10 realisations (README); the bound is under half of that.
    use polyomino::analysis::distance::spacing;
    use polyomino::analysis::sources::{PointSetSource, PolyominoPlanar, realisation_seed};
    use polyomino::sampler::polyomino::Placement;
    let source = PolyominoPlanar::new(Placement::Tabulated).unwrap();
    let realisations = 6;
    let mean: f64 = (0..realisations)
        .map(|r| {
            let points = source.generate(1369, realisation_seed(1, r)).unwrap();
            spacing(&points).unwrap().min_distance
        })
        .sum::<f64>()
        / realisations as f64;
    assert!(mean > 0.22, "mean δ_min {mean:.3} at the octave start");
}
