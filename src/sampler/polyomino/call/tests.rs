//! Tests of one call's walk: the family contexts the subdivision predicts,
//! and the thresholds' root filter.

use super::*;
use crate::importance::ImportanceMap;
use crate::probe::{Probe, ProbeOptions};
use crate::sampler::polyomino::PolyominoOptions;
use crate::tiling::Symmetry;
use glam::Vec3;
use rand::SeedableRng;
use std::f64::consts::FRAC_PI_3;
use std::sync::Arc;

/// A probe whose luminance grows steeply across the image, so that a
/// family holds terminal and subdivided siblings side by side.
fn graded_sampler(acceptance: Acceptance) -> PolyominoSampler {
    let (w, h) = (64, 32);
    let pixels = (0..w * h)
        .map(|i| {
            let x = (i % w) as f32 / w as f32;
            let y = (i / w) as f32 / h as f32;
            let l = 0.2 + 30.0 * (x * x * x) + 3.0 * y;
            [l, l, l]
        })
        .collect();
    let probe = Probe::from_pixels(w, h, pixels, ProbeOptions::new()).unwrap();
    let map = ImportanceMap::build(&probe);
    PolyominoSampler::new(
        Arc::new(probe),
        &map,
        PolyominoOptions::new()
            .placement(Placement::Tabulated)
            .acceptance(acceptance),
    )
}

#[test]
fn predicted_siblings_are_the_ones_the_walk_accepts() {
    // The family context of a tabulated point is decided when its parent
    // is subdivided, before the walk reaches the children: it must name
    // exactly the terminal children the walk then accepts, under both
    // acceptance rules (over the sphere, where nothing is culled).
    let mut state = 0x5EED_u64;
    let mut next = move || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1);
        state
    };
    let mut rng = rand::rngs::StdRng::seed_from_u64(3);
    let (mut families, mut mixed, mut kept_bits) = (0, 0, 0);
    for acceptance in [Acceptance::Threshold, Acceptance::Systematic] {
        let sampler = graded_sampler(acceptance);
        for face in [0u8, 4, 9] {
            let frame = PatchFrame {
                face,
                symmetry: Symmetry::from_index(face % 8),
            };
            let roots = sampler.roots(usize::from(face) * 5, frame.symmetry, face);
            let total = sampler.sat.face_total(usize::from(face));
            for n in [24usize, 50, 90, 200] {
                for _ in 0..8 {
                    let call = Call::new(&sampler, n, total, next(), None);
                    for k in 0..20 {
                        let energy = roots.energy(k);
                        let v = call.count(energy);
                        if v < 1.0 {
                            continue;
                        }
                        let root = roots.pieces[k];
                        let offset =
                            root_offset(roots.ranks[k], sampler.face_rank[usize::from(face)]);
                        let children = root.children().unwrap();
                        let energies = call.children_energies(frame, &children, energy);
                        // Walk this root alone, from the cursor as it stands.
                        let cursor = call.systematic.as_ref().map(Cell::get);
                        let predicted =
                            call.accepted_siblings(cursor, &children, &energies, offset);
                        let terminal: Vec<bool> =
                            energies.iter().map(|&e| call.count(e) < 1.0).collect();
                        let mut stack = vec![Pending {
                            piece: root,
                            horizon: Horizon::Above,
                            root_offset: offset,
                            energy,
                            context: ROOT,
                        }];
                        let mut walked = 0u8;
                        // (The walk's cursor is dropped, so every root
                        // starts alike.)
                        let _ =
                            call.walk(frame, &mut stack, cursor, &mut rng, &mut |p: Locating| {
                                let p = call.located_now(p);
                                for (o, c) in children.iter().enumerate() {
                                    let inside = frame.rects(c).iter().any(|r| {
                                        p.xy.x > r.0 && p.xy.x < r.2 && p.xy.y > r.1 && p.xy.y < r.3
                                    });
                                    if inside && terminal[o] {
                                        walked |= 1 << o;
                                    }
                                }
                            });
                        assert_eq!(
                            predicted, walked,
                            "{acceptance:?} face {face} n {n} root {k}: energies {energies:?}"
                        );
                        families += 1;
                        mixed += usize::from(
                            terminal.iter().any(|&t| !t) && terminal.iter().any(|&t| t),
                        );
                        kept_bits += predicted.count_ones();
                    }
                }
            }
        }
    }
    // The cases were there: families with a subdivided sibling, and
    // children kept.
    assert!(
        families > 500 && mixed > 50 && kept_bits > 500,
        "{families} {mixed} {kept_bits}"
    );
}

/// An RNG that counts its draws, to show that a piece the walk skips takes
/// none.
struct Counting<R>(R, usize);

impl<R: rand::TryRng<Error = std::convert::Infallible>> rand::TryRng for Counting<R> {
    type Error = std::convert::Infallible;
    fn try_next_u32(&mut self) -> Result<u32, Self::Error> {
        self.1 += 1;
        self.0.try_next_u32()
    }
    fn try_next_u64(&mut self) -> Result<u64, Self::Error> {
        self.1 += 1;
        self.0.try_next_u64()
    }
    fn try_fill_bytes(&mut self, dst: &mut [u8]) -> Result<(), Self::Error> {
        self.1 += 1;
        self.0.try_fill_bytes(dst)
    }
}

#[test]
fn threshold_count_without_floor_matches_the_general_formula() {
    // The fast path for v < 1 must give the floor-based answer exactly,
    // at the ends of [0, 1) too, for roots and deeper pieces.
    let sampler = graded_sampler(Acceptance::Threshold);
    let roots = sampler.roots(7, Symmetry::from_index(3), 2);
    let root = roots.pieces[5];
    let pieces = [
        root,
        root.children().unwrap()[2],
        root.children().unwrap()[1].children().unwrap()[0],
    ];
    let total = sampler.sat.face_total(2);
    let below_one = f64::from_bits(1.0f64.to_bits() - 1);
    let mut state = 0x0DDBA11_u64;
    let (mut ones, mut zeros) = (0, 0);
    for round in 0..4000u64 {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1442695040888963407);
        let call = Call::new(&sampler, 64, total, state, None);
        let offset = state.rotate_left(17);
        let v = match round % 8 {
            0 => 0.0,
            1 => f64::MIN_POSITIVE,
            2 => below_one,
            3 => 1.0,
            4 => 2.75,
            _ => (state >> 11) as f64 / (1u64 << 53) as f64,
        };
        for piece in &pieces {
            let off = offset.checked_shr(2 * u32::from(piece.level)).unwrap_or(0);
            let shifted = (piece.threshold_digits() + off).wrapping_add(call.shift);
            let certain = v.floor();
            let frac = v - certain;
            let expected = certain as usize
                + usize::from((shifted as f64) < frac * 18_446_744_073_709_551_616.0);
            let got = call.threshold_count(piece, offset, v);
            assert_eq!(
                got, expected,
                "v {v}, shift {}, level {}",
                call.shift, piece.level
            );
            if v < 1.0 {
                ones += usize::from(got == 1);
                zeros += usize::from(got == 0);
            }
        }
    }
    assert!(ones > 1000 && zeros > 1000, "{ones} {zeros}");
}

#[test]
fn roots_the_thresholds_filter_out_would_take_no_point_and_no_draw() {
    // `sample_face` drops the roots `threshold_keeps` rejects before the
    // walk. Walked alone, each such root must emit nothing and draw
    // nothing (so the dropping changes no sample), and each kept terminal
    // root must take a point.
    let sampler = graded_sampler(Acceptance::Threshold);
    let (mut dropped, mut kept) = (0, 0);
    let mut state = 0xF11_7E5_u64;
    for face in 0..12u8 {
        let frame = PatchFrame {
            face,
            symmetry: Symmetry::from_index(face % 8),
        };
        let roots = sampler.roots(usize::from(face) * 3, frame.symmetry, face);
        let total = sampler.sat.total();
        for n in [4usize, 16, 64] {
            for _ in 0..6 {
                state = state
                    .wrapping_mul(6_364_136_223_846_793_005)
                    .wrapping_add(1442695040888963407);
                let call = Call::new(&sampler, n, total, state, None);
                for k in 0..20 {
                    let energy = roots.energy(k);
                    let offset = root_offset(roots.ranks[k], sampler.face_rank[usize::from(face)]);
                    let keeps = call.threshold_keeps(&roots.pieces[k], offset, energy);
                    let mut stack = vec![Pending {
                        piece: roots.pieces[k],
                        horizon: Horizon::Above,
                        root_offset: offset,
                        energy,
                        context: ROOT,
                    }];
                    let mut rng = Counting(rand::rngs::StdRng::seed_from_u64(k as u64), 0);
                    let mut emitted = 0;
                    let _ = call.walk(frame, &mut stack, None, &mut rng, &mut |_| emitted += 1);
                    if keeps {
                        kept += 1;
                        if call.count(energy) < 1.0 {
                            assert!(emitted > 0, "face {face} root {k}: kept, no point");
                        }
                    } else {
                        dropped += 1;
                        assert_eq!((emitted, rng.1), (0, 0), "face {face} root {k}");
                    }
                }
            }
        }
    }
    assert!(
        dropped > 1000 && kept > 300,
        "{dropped} dropped, {kept} kept"
    );
}

#[test]
fn roots_the_rank_filter_passes_over_are_ones_the_thresholds_drop() {
    // Under the thresholds `sample` asks `threshold_root_ranks` which ranks
    // of a face's roots may be kept, and looks at no other root (nor at
    // the face, if none). Every root `threshold_keeps` keeps must have its
    // rank there, for every patch and symmetry: then the filter changes no
    // sample. Over the sphere and in hemispheres (a larger count per
    // energy), at the counts where the filter applies.
    let sampler = graded_sampler(Acceptance::Threshold);
    let mut state = 0xB0_u64;
    let (mut filtered, mut looked_at, mut kept) = (0u64, 0u64, 0u64);
    let normals = [None, Some(Vec3::Y), Some(Vec3::new(0.3, -0.8, 0.5))];
    for normal in normals {
        let hemisphere = normal.map(|n| Hemisphere::new(n).unwrap());
        let normaliser = sampler.normaliser(hemisphere);
        for n in [1usize, 2, 4, 8, 16] {
            for _ in 0..12 {
                state = state
                    .wrapping_mul(6_364_136_223_846_793_005)
                    .wrapping_add(1442695040888963407);
                let call = Call::new(&sampler, n, normaliser, state, hemisphere);
                for face in 0..12u8 {
                    let Some(mask) = call.threshold_root_ranks(face) else {
                        continue;
                    };
                    filtered += 1;
                    looked_at += u64::from(mask.count_ones());
                    let face_rank = sampler.face_rank[usize::from(face)];
                    for patch in (0..sampler.patches.len()).step_by(37) {
                        for s in 0..8 {
                            let roots = sampler.roots(patch, Symmetry::from_index(s), face);
                            for k in 0..20 {
                                let offset = root_offset(roots.ranks[k], face_rank);
                                let energy = roots.energy(k);
                                if call.threshold_keeps(&roots.pieces[k], offset, energy) {
                                    kept += 1;
                                    assert!(
                                        mask & 1 << roots.ranks[k] != 0,
                                        "face {face}, patch {patch}, symmetry {s}, root {k}"
                                    );
                                }
                            }
                        }
                    }
                }
            }
        }
    }
    // The filter must have applied, and passed over most ranks.
    assert!(
        filtered > 1000 && kept > 1000,
        "{filtered} faces, {kept} kept"
    );
    assert!(
        looked_at < 20 * filtered / 2,
        "{looked_at} of {}",
        20 * filtered
    );
}

#[test]
fn an_emitted_samples_pdf_is_the_pdf_of_its_direction_at_cell_edges() {
    // A sample's pdf comes from the cell its point was placed in; its
    // direction is rounded to f32, which near a cell edge can move it into
    // the neighbouring cell, whose density `pdf(direction)` then reads
    // (seen about twice in 10^6 samples, 55-86 % apart on the probes).
    // The two must agree exactly: MIS pairs them. Points placed on either
    // side of many cell edges, in every face.
    let sampler = graded_sampler(Acceptance::Systematic);
    let call = Call::new(&sampler, 16, sampler.sat.total(), 0, None);
    let side = sampler.sat.side();
    let (mut out, mut radiance) = (Vec::new(), RadianceBatch::new());
    let (mut emitted, mut differ_in_cell) = (0, 0);
    for face in 0..12u8 {
        for k in (1..side).step_by(7) {
            for offset in [-3e-9, -1e-12, 1e-12, 3e-9] {
                for t in [0.137, 0.5, 0.861] {
                    let edge = k as f64 / side as f64 + offset;
                    for xy in [DVec2::new(edge, t), DVec2::new(t, edge)] {
                        let density = sampler.sat.density(usize::from(face), xy.x, xy.y);
                        let located = Located {
                            xy,
                            weight: 1.0,
                            density,
                        };
                        out.clear();
                        call.emit(face, located, &mut out, &mut radiance);
                        radiance.flush(&sampler.probe, &mut out);
                        let Some(sample) = out.last() else { continue };
                        emitted += 1;
                        let queried =
                            crate::sampler::EnvSampler::pdf(&sampler, sample.direction, None);
                        let placed = (density / (FRAC_PI_3 * sampler.sat.total())) as f32;
                        differ_in_cell += usize::from(placed != queried);
                        assert_eq!(
                            sample.pdf, queried,
                            "face {face}, point {xy:?}: sample's pdf against pdf(direction)"
                        );
                    }
                }
            }
        }
    }
    // The case arose: some directions left their point's cell.
    assert!(
        emitted > 500 && differ_in_cell > 10,
        "{emitted} {differ_in_cell}"
    );
}
