//! Bulk calls, split by base face across rayon's threads. The 12 faces'
//! walks share nothing but the call's choices: each face gets its seed
//! patch and symmetry and the threshold shift as a sequential call would,
//! its own random stream (seeded from one draw of the caller's generator and
//! the face's index), and, under systematic acceptance, its own cursor,
//! started where the sequential cursor would stand after the faces before
//! it had laid their whole mass (`frac(s + Σ v_face)`). Each face's cursor
//! start is then uniform like `s`, so every terminal piece is still
//! accepted with probability exactly its `v`. Over the sphere the faces'
//! stretches still meet end to end, so a call still returns `n` samples (up
//! to the round-off between a face's mass and the sum of its pieces', at
//! each of the 11 seams where the one-thread walk had one). In a hemisphere
//! a face's walk lays only part of its mass (a subdivided root below the
//! horizon lays none), so the stretches overlap or leave gaps at the faces'
//! seams: the count, which varies there anyway, varies a little more, and
//! every piece keeps its probability. The samples come out in the faces'
//! order, each face's in its walk's order; they depend on the caller's
//! generator and not on the number of threads.

use super::call::{self, Call, PointBatch, RadianceBatch};
use super::face_sat::positive;
use super::frame::PatchFrame;
use super::{Acceptance, PolyominoSampler};
use crate::sampler::{EnvSample, Hemisphere, SampleError};
use crate::tiling::Symmetry;
use rand::SeedableRng;
use rayon::prelude::*;

/// From this many samples a call is split by face: about
/// 2 ms of work on one core, against tens of microseconds to spread 12
/// tasks. Below it a call runs on the caller's thread with the caller's
/// generator, as it always did. The call waits on rayon tasks, so it must
/// not be made while holding a lock that other rayon tasks may wait on
/// (see [`crate::sampler::EnvSampler::prepare`]).
pub const SPLIT_BY_FACE_MIN: usize = 4096;

/// Up to this many samples a call is split by face. The faces' samples are
/// gathered apart and then copied out in order, which takes about twice
/// the memory of the samples (at this size 2 × 134 MB); past it a call runs
/// on the caller's thread (about 2 s of work), in one buffer.
pub const SPLIT_BY_FACE_MAX: usize = 1 << 22;

/// The seed of face `face`'s random stream, from the call's draw `streams`
/// (distinct odd multipliers keep the 12 seeds apart; the generator's own
/// seeding mixes them further).
fn face_seed(streams: u64, face: u8) -> u64 {
    streams ^ (u64::from(face) + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15)
}

impl PolyominoSampler {
    /// The call of [`crate::sampler::EnvSampler::sample`] for `n` from
    /// [`SPLIT_BY_FACE_MIN`] to [`SPLIT_BY_FACE_MAX`]: the faces in `faces`' order with their
    /// `choices`, the call's `shift` and `hemisphere`, and `streams` for the
    /// faces' generators; appends to `out` (empty on entry).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn sample_split_by_face(
        &self,
        n: usize,
        normaliser: f64,
        shift: u64,
        hemisphere: Option<Hemisphere>,
        faces: [u8; 12],
        choices: [(usize, Symmetry); 12],
        streams: u64,
        out: &mut Vec<EnvSample>,
    ) -> Result<(), SampleError> {
        let layout = Call::new(self, n, normaliser, shift, hemisphere);
        // Each face's cursor start, from the masses of the faces before it.
        let starts: [_; 12] = {
            let mut cursor = layout.with_cursor(|c| *c);
            std::array::from_fn(|k| {
                let start = cursor;
                let v = layout.count(self.sat.face_total(usize::from(faces[k])));
                // Only its fraction moves the start (whole counts do not),
                // and it keeps the sum below 2, where a fraction keeps its
                // precision (`accept(v)` would round the start to ulp(v)).
                if let Some(c) = cursor.as_mut().filter(|_| positive(v)) {
                    c.accept(v.fract());
                }
                start
            })
        };
        // One task per face, the heaviest listed first: the calling thread
        // starts with it while the others take the rest whole (rayon's
        // stealing does not keep the list's order, so this is a tendency,
        // not a schedule). On the courtyard probe the sky's faces hold most
        // of the samples.
        let mut order: Vec<usize> = (0..12).collect();
        order.sort_by(|&a, &b| {
            let mass = |k: usize| self.sat.face_total(usize::from(faces[k]));
            mass(b).total_cmp(&mass(a))
        });
        let mut per_face: Vec<(usize, Vec<EnvSample>)> = order
            .into_par_iter()
            .with_max_len(1)
            .map(|k| {
                let face = faces[k];
                let face_total = self.sat.face_total(usize::from(face));
                let mut local = Vec::new();
                if !positive(face_total) {
                    return Ok((k, local));
                }
                let call = Call::new(self, n, normaliser, shift, hemisphere).starting_at(starts[k]);
                let v = call.count(face_total);
                if call.with_cursor(|c| c.skip(v)) == Some(true) {
                    return Ok((k, local));
                }
                let ranks = call.threshold_root_ranks(face);
                if ranks == Some(0) {
                    return Ok((k, local));
                }
                // The face's expected count and room for the thresholds'
                // spread (the sequential call reserves n + n/4 + 4 in all).
                // (In a hemisphere `v` counts the face's mass below the
                // horizon too, whose points are dropped: hence the cap.)
                let room = (v + v / 4.0 + 4.0).min((n + n / 4 + 4) as f64) as usize;
                SampleError::reserve(&mut local, room, n)?;
                let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(face_seed(streams, face));
                let mut radiance = RadianceBatch::new();
                let mut points = PointBatch::new();
                let (patch, symmetry) = choices[k];
                call::with_stack(|stack| {
                    call.sample_face(
                        PatchFrame { face, symmetry },
                        self.roots(patch, symmetry, face),
                        ranks,
                        stack,
                        &mut rng,
                        &mut |locating| {
                            points.push(&call, face, locating, &mut local, &mut radiance)
                        },
                    )
                });
                points.flush(&call, &mut local, &mut radiance);
                radiance.flush(&self.probe, &mut local);
                Ok((k, local))
            })
            .collect::<Result<_, SampleError>>()?;
        per_face.sort_unstable_by_key(|&(k, _)| k);
        let total = per_face.iter().map(|(_, samples)| samples.len()).sum();
        SampleError::reserve(out, total, n)?;
        for (_, samples) in per_face {
            out.extend_from_slice(&samples);
        }
        debug_assert!(
            hemisphere.is_some()
                || self.options.acceptance != Acceptance::Systematic
                || out.len().abs_diff(n) <= 1,
            "{} samples for n = {n}",
            out.len()
        );
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn face_seeds_are_distinct() {
        for streams in [0u64, 1, u64::MAX, 0x9E37_79B9_7F4A_7C15] {
            let mut seeds: Vec<u64> = (0..12).map(|f| face_seed(streams, f)).collect();
            seeds.sort_unstable();
            seeds.dedup();
            assert_eq!(seeds.len(), 12, "streams {streams:#x}");
        }
    }
}
