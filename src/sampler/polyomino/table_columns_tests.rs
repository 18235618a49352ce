//! The sampler and the optimiser must agree on which table column a
//! tabulated point reads: the optimiser trains a column per accepted piece
//! from its own layout of a patch, and the sampler reads one from its walk.

use super::roots::root_offset;
use super::{Acceptance, Placement, PolyominoOptions, PolyominoSampler};
use crate::importance::ImportanceMap;
use crate::probe::Probe;
use crate::tables::optimize::patches::LevelPieces;
use crate::tables::optimize::relax::{torus_position, trained_column};
use crate::tables::{positions, ranks};
use crate::tiling::seed_patches;
use rand::SeedableRng;

#[test]
fn sampler_reads_the_column_the_optimiser_trained() {
    // Patch 0 under the identity with shift 0 (the sampler's deterministic
    // mode) on a uniform face, laid out by the optimiser's `LevelPieces` and
    // walked by the sampler's planar ADAPTIVESAMP: the tabulated points must
    // be the same set, so the same pieces are accepted and each reads the
    // column it was trained in. The face is one whose rank is not 0, so no
    // threshold ties an expected count of n/pieces; the optimiser's
    // thresholds (made for face rank 0) are moved to that rank.
    let probe = Probe::constant(2, 1, glam::Vec3::ZERO).unwrap();
    let map = ImportanceMap::build(&probe);
    let sampler = PolyominoSampler::new(
        std::sync::Arc::new(probe),
        &map,
        PolyominoOptions::new()
            .placement(Placement::Tabulated)
            .randomise(false)
            .acceptance(Acceptance::Threshold),
    );
    let face = (0..12u8)
        .find(|&f| sampler.face_rank[usize::from(f)] != 0)
        .unwrap();
    let face_rank = sampler.face_rank[usize::from(face)];
    let patch = &seed_patches()[0];
    let root_rank = super::root_ranks(patch);
    let table = positions();
    let mut checked = 0;
    for level in 0u8..=3 {
        let pieces = 20usize << (2 * level);
        let layout = LevelPieces::build(patch, level, ranks()).unwrap();
        let threshold = |i: usize| {
            let r = root_rank[i >> (2 * level)];
            let shift = 2 * u32::from(level);
            layout.thresholds[i] - (root_offset(r, 0) >> shift)
                + (root_offset(r, face_rank) >> shift)
        };
        for share in [0.31, 0.55, 0.77, 0.93] {
            // Every piece of this level has v = n/pieces; those of the level
            // above have 4v ≥ 1, so they split.
            let n = (pieces as f64 * share).round() as usize;
            let v = n as f64 / pieces as f64;
            let accepted: Vec<bool> = (0..pieces)
                .map(|i| (threshold(i) as f64) < v * 18_446_744_073_709_551_616.0)
                .collect();
            let mut expected: Vec<[f64; 2]> = (0..pieces)
                .filter(|&i| accepted[i])
                .map(|i| {
                    let column = trained_column(level, i, &accepted, v);
                    let p = &layout.pieces[i];
                    torus_position(p, table.position(p.structural_index, column))
                })
                .collect();
            let mut got = Vec::new();
            let mut rng = rand::rngs::StdRng::seed_from_u64(1);
            sampler
                .sample_face_points(face, n, &mut rng, &mut got)
                .unwrap();
            let mut got: Vec<[f64; 2]> = got.iter().map(|p| [p.x, p.y]).collect();
            let key = |a: &[f64; 2], b: &[f64; 2]| a.partial_cmp(b).unwrap();
            expected.sort_by(key);
            got.sort_by(key);
            assert_eq!(got.len(), expected.len(), "level {level} v {v}");
            for (g, e) in got.iter().zip(&expected) {
                assert!(
                    (g[0] - e[0]).abs() < 1e-9 && (g[1] - e[1]).abs() < 1e-9,
                    "level {level} v {v}: sampler {g:?}, optimiser {e:?}"
                );
            }
            checked += got.len();
        }
    }
    assert!(checked > 1000, "{checked} points compared");
}
