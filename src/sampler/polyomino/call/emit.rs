//! The end of a sample's way through a call: an accepted pentomino's point,
//! located or still to be placed from an alias table, waits in a batch
//! ([`PointBatch`]) so that the table reads of many points overlap; then it
//! becomes a direction in the world frame with its pdf and weight, or is
//! dropped below the horizon; its radiance is read later, in batches too,
//! so that the probe's cache misses of many samples overlap.

use super::super::place::PendingAlias;
use super::{Call, Located};
use crate::probe::{Probe, healpix_to_world, world_to_healpix};
use crate::sampler::EnvSample;
use glam::Vec3;
use std::f64::consts::FRAC_PI_3;

/// An accepted pentomino's point as the walk hands it on: located, or drawn
/// from a lattice cell's alias table with the table read under way.
#[derive(Clone, Copy, Debug)]
pub(in crate::sampler::polyomino) enum Locating<'a> {
    Located(Located),
    Pending(PendingAlias<'a>),
}

/// How many points wait in a [`PointBatch`] at most.
const POINT_BATCH: usize = 16;

/// The points of a call in the order the walk accepted them, emitted in
/// that order when the batch is full or the call ends. The pending ones
/// have started their alias-table read when drawn; the flush reads their
/// chosen cells first, starting each cell's summed-area rows (its density),
/// and only then places them: so each of those reads, a miss to main
/// memory for most points of a call at small `n` (the tables are tens of
/// megabytes), overlaps the others and the rest of the walk, instead of
/// being waited on point after point. The points, their order and the
/// random numbers they take are the same as placing each at once.
pub(in crate::sampler::polyomino) struct PointBatch<'a> {
    points: [Option<(u8, Locating<'a>)>; POINT_BATCH],
    len: usize,
}

impl<'a> PointBatch<'a> {
    pub(in crate::sampler::polyomino) fn new() -> Self {
        Self {
            points: [None; POINT_BATCH],
            len: 0,
        }
    }

    /// Adds the next point (on `face`), emitting the batch when it is full.
    #[inline]
    pub(in crate::sampler::polyomino) fn push(
        &mut self,
        call: &Call<'_>,
        face: u8,
        locating: Locating<'a>,
        out: &mut Vec<EnvSample>,
        radiance: &mut RadianceBatch,
    ) {
        self.points[self.len] = Some((face, locating));
        self.len += 1;
        if self.len == POINT_BATCH {
            self.flush(call, out, radiance);
        }
    }

    /// Places and emits the points waiting, in order.
    pub(in crate::sampler::polyomino) fn flush(
        &mut self,
        call: &Call<'_>,
        out: &mut Vec<EnvSample>,
        radiance: &mut RadianceBatch,
    ) {
        let sat = &call.sampler.sat;
        let points = &self.points[..self.len];
        let mut chosen = [(0, 0); POINT_BATCH];
        for (cell, point) in chosen.iter_mut().zip(points) {
            if let Some((_, Locating::Pending(pending))) = point {
                *cell = pending.chosen_cell(sat);
            }
        }
        for (&cell, point) in chosen.iter().zip(points) {
            let Some((face, locating)) = *point else {
                continue;
            };
            let located = match locating {
                Locating::Located(located) => located,
                Locating::Pending(pending) => call.density_located(pending.place(sat, cell)),
            };
            call.emit(face, located, out, radiance);
        }
        self.len = 0;
    }
}

impl Call<'_> {
    /// The point of `locating` at once, its table reads made one after the
    /// other (for a caller with no batch).
    pub(in crate::sampler::polyomino) fn located_now(&self, locating: Locating<'_>) -> Located {
        match locating {
            Locating::Located(located) => located,
            Locating::Pending(pending) => {
                self.density_located(pending.place_now(&self.sampler.sat))
            }
        }
    }

    /// Turns a located face point into a sample on the sphere, or drops it
    /// below the horizon. Its radiance is read later, by `radiance`.
    pub(in crate::sampler::polyomino) fn emit(
        &self,
        face: u8,
        located: Located,
        out: &mut Vec<EnvSample>,
        radiance: &mut RadianceBatch,
    ) {
        let Located {
            xy,
            weight,
            density,
        } = located;
        let Ok(v_h) = healpix::face_to_vec(healpix::FacePoint {
            face,
            x: xy.x,
            y: xy.y,
        }) else {
            return;
        };
        if self.normal.is_some_and(|normal| v_h.dot(normal) <= 0.0) {
            return;
        }
        let direction = healpix_to_world(v_h).normalize();
        // The f32 world direction must be above the caller's horizon too.
        if self
            .world_hemisphere
            .is_some_and(|h| !h.contains(direction))
        {
            return;
        }
        // The density of the cell the point was placed in, which is what
        // `pdf` finds for this direction without a second cell lookup,
        // unless the rounding to f32 moved the direction into the next
        // cell: near a cell edge its own cell is looked up, so that a
        // sample's pdf is always `pdf(direction)` (MIS pairs the two). The
        // weight stays the placed point's, as its estimator needs.
        // (Should the next cell have no energy, the placed cell's density
        // stands: a sample's pdf is never 0.)
        let placed = (density / (FRAC_PI_3 * self.normaliser)) as f32;
        let pdf = if self.sampler.sat.near_cell_edge(xy) {
            self.pdf_near_cell_edge(direction, placed)
        } else {
            placed
        };
        if !(pdf.is_finite() && pdf > 0.0 && weight.is_finite() && weight > 0.0) {
            return;
        }
        out.push(EnvSample {
            direction,
            pdf,
            weight: weight as f32,
            radiance: Vec3::ZERO,
        });
        radiance.push(&self.sampler.probe, direction, out);
    }
}

impl Call<'_> {
    /// The pdf of a sample whose point lies near a cell edge: its f32
    /// direction's own (`pdf(direction)`), or `placed` should that be 0.
    /// Out of line: 0.4 % of the points of a bulk call come here.
    #[cold]
    #[inline(never)]
    fn pdf_near_cell_edge(&self, direction: Vec3, placed: f32) -> f32 {
        let own = self
            .sampler
            .pdf_healpix(world_to_healpix(direction), self.normaliser) as f32;
        if own > 0.0 { own } else { placed }
    }
}

/// How many samples wait for their radiance at most.
const RADIANCE_BATCH: usize = 64;

/// The probe pixels of the last samples pushed, whose radiance is still to
/// be read. Each sample's pixel is a cache miss into the probe (a few per
/// call at small `n`); read one at a time, at the end of each sample's long
/// chain of work, they queue up one after another, while read here in a
/// tight loop over up to [`RADIANCE_BATCH`] samples they overlap. (With
/// the probe lookup replaced by a constant, n = 4 calls were 30 % faster:
/// the lookup's angles and its miss together.)
pub(in crate::sampler::polyomino) struct RadianceBatch {
    pixels: [usize; RADIANCE_BATCH],
    len: usize,
}

impl RadianceBatch {
    pub(in crate::sampler::polyomino) fn new() -> Self {
        Self {
            pixels: [0; RADIANCE_BATCH],
            len: 0,
        }
    }

    /// Notes the pixel of the sample just pushed onto `out` (in direction
    /// `direction`), reading the batch in when it is full.
    #[inline]
    fn push(&mut self, probe: &Probe, direction: Vec3, out: &mut [EnvSample]) {
        let pixel = probe.pixel_index(direction);
        probe.prefetch_pixel(pixel);
        self.pixels[self.len] = pixel;
        self.len += 1;
        if self.len == RADIANCE_BATCH {
            self.flush(probe, out);
        }
    }

    /// Fills in the radiance of the last `len` samples of `out`.
    pub(in crate::sampler::polyomino) fn flush(&mut self, probe: &Probe, out: &mut [EnvSample]) {
        let start = out.len() - self.len;
        for (sample, &pixel) in out[start..].iter_mut().zip(&self.pixels[..self.len]) {
            sample.radiance = probe.pixel_at(pixel);
        }
        self.len = 0;
    }
}
