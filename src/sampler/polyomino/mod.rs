//! The polyomino sampler: ADAPTIVESAMP (paper, Appendix A) over the 12 HEALPix
//! base faces. Each call lays a seed patch of 20 P-pentominoes on every face
//! (in pseudo-non-deterministic mode a random patch and a random symmetry of
//! the square per face, paper §4), subdivides every pentomino whose expected
//! sample count `v = n·E(piece)/E` is at least 1, and accepts each terminal
//! pentomino when its base-4 threshold, shifted by one random offset shared
//! by the whole call, falls below `v`. Over the random shift that acceptance
//! has probability exactly `v`, so the expected count of every terminal
//! pentomino is exact; the shared shift keeps the thresholds' ranking, which is
//! what spreads the accepted pieces like blue noise.
//!
//! Placement inside an accepted pentomino, and the weights:
//! - [`Placement::Density`] (default): a point drawn inside the pentomino
//!   with density proportional to the importance (exact, through the
//!   per-face summed-area tables of [`face_sat`]). The expected sample density
//!   is then exactly `n·pdf(ω)` everywhere, and the weight `1/(n·pdf(ω))` makes
//!   `Σ w f` unbiased for every integrand.
//! - [`Placement::Tabulated`]: the paper's `lut[structural index][importance
//!   index]` position (see [`crate::tables`]), weight `|piece|/v`. This is a
//!   quadrature point: exact in expectation only where the integrand is
//!   constant over the terminal pentomino, so it is biased where the integrand
//!   varies inside large, dim pentominoes (measured in the tests).
//!
//! - [`Placement::Hybrid`]: the tabulated position where the importance is
//!   nearly constant over the pentomino, density placement elsewhere.
//! - [`Placement::TabulatedUniform`]: an ablation, the table's uniform
//!   position at every importance index.
//!
//! Pieces straddling the horizon of a hemisphere-restricted call always use
//! density placement, and a point that lands below the horizon is dropped,
//! which keeps the estimator unbiased.

mod acceptance;
pub mod face_sat;
pub mod frame;
pub mod hemisphere;
mod horizon;
pub mod lattice;
mod roots;

use crate::importance::ImportanceMap;
use crate::probe::{Probe, healpix_to_world, world_to_healpix};
use crate::sampler::warp::uniform_f64 as uniform;
use crate::sampler::{EnvSample, EnvSampler, Hemisphere, SampleError};
use crate::tiling::{Pentomino, SeedPatch, Symmetry, seed_patches};
pub use acceptance::Acceptance;
use acceptance::Systematic;
use face_sat::{FaceSat, positive};
use frame::{PatchFrame, Rect, pentomino_face_area};
use glam::{DVec2, DVec3, Vec3};
use hemisphere::HemisphereEnergy;
use horizon::{Side, bounds, side_of};
use lattice::LatticeSums;
use roots::{FACE_PATH, face_ranks, hilbert_root_order};
pub use roots::{root_offset, root_ranks};
use std::f64::consts::FRAC_PI_3;
use std::sync::{Arc, OnceLock};

/// The deepest HEALPix depth of the summed-area tables (12 tables of
/// (2^d+1)² f64: 25 MB at depth 9).
pub const MAX_TABLE_DEPTH: u8 = 9;

/// The finest depth of the pyramid the hemisphere-energy table descends.
/// Depth 7 (cells of 0.46°) is finer than the table's grid of normals
/// (2.8°): the pdf integrals over the test hemispheres agree with depth 8's
/// to 0.1 %, and the table builds in 0.14 s instead of 0.35 s, a cost every
/// render pays on its first shading point.
const HEMISPHERE_CELL_DEPTH: u8 = 7;

/// The deepest tiling level whose lattice sums are tabulated (12 tables of
/// (10·2^L+1)² f64 per level: 13 MB for levels 0–5).
const LATTICE_LEVEL: u8 = 5;

/// The most samples one call may ask for.
pub const MAX_SAMPLES: usize = 1 << 28;

/// Where the point of an accepted pentomino goes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Placement {
    /// Density-proportional inside the pentomino; unbiased.
    #[default]
    Density,
    /// The paper's tabulated position; a quadrature point.
    Tabulated,
    /// Ablation: the tabulated uniform (octave-end) position at every
    /// importance index, as before the per-sub-octave relaxation (the
    /// paper's Figure 6b).
    TabulatedUniform,
    /// The tabulated position where the importance is nearly constant over
    /// the pentomino (its 4 children's energies within
    /// [`HYBRID_UNIFORMITY`] of each other), density placement elsewhere:
    /// blue noise where the quadrature point is safe, no bias at the sharp
    /// features (a sun's edge) where it is not.
    Hybrid,
}

/// The largest ratio between the energies of a pentomino's 4 children for
/// which [`Placement::Hybrid`] uses the tabulated position.
pub const HYBRID_UNIFORMITY: f64 = 1.25;

/// Options of the polyomino sampler.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PolyominoOptions {
    /// Placement inside accepted pentominoes.
    pub placement: Placement,
    /// Pseudo-non-deterministic mode: a random seed patch and symmetry per
    /// face and a random threshold shift per call. Off: patch 0, the identity
    /// and a zero shift, so every call returns the same directions.
    pub randomise: bool,
    /// How terminal pentominoes are accepted.
    pub acceptance: Acceptance,
}

impl Default for PolyominoOptions {
    fn default() -> Self {
        Self {
            placement: Placement::Density,
            randomise: true,
            acceptance: Acceptance::Threshold,
        }
    }
}

/// The polyomino environment sampler.
pub struct PolyominoSampler {
    probe: Arc<Probe>,
    sat: FaceSat,
    /// `lattice[L]` serves the pieces of level L (one table per level keeps
    /// the coarse levels' reads in cache).
    lattice: Vec<LatticeSums>,
    options: PolyominoOptions,
    patches: &'static [SeedPatch],
    /// `root_rank[patch][piece]`: the rank of each level-0 piece within its
    /// patch (see [`root_ranks`]).
    root_rank: Vec<[u8; 20]>,
    /// The rank of each base face (see [`face_ranks`]).
    face_rank: [u8; 12],
    /// Built on the first hemisphere-restricted call only.
    hemisphere: OnceLock<HemisphereEnergy>,
    /// The energy of every level-0 piece of every patch under every symmetry
    /// on every face, `[((patch·8 + symmetry)·12 + face)·20 + piece]`, built
    /// on the first call: each call visits all 240 roots, and this makes
    /// each visit one read.
    root_energy: OnceLock<Vec<f64>>,
    /// Hilbert order of each patch's roots under each symmetry
    /// (`[patch·8 + symmetry]`), built on the first systematic call.
    root_order: OnceLock<Vec<[u8; 20]>>,
    /// The energy pyramid down to the hemisphere table's depth, kept for its
    /// lazy build.
    pyramid: Vec<Vec<f64>>,
}

impl PolyominoSampler {
    /// Builds the sampler from a probe and its importance map. A map with no
    /// energy (an all-black probe) samples uniformly.
    pub fn new(probe: Arc<Probe>, map: &ImportanceMap, options: PolyominoOptions) -> Self {
        let depth = map.depth().min(MAX_TABLE_DEPTH);
        let uniform = !positive(map.total());
        let sat = if uniform {
            FaceSat::from_cell_energies(0, |_| 1.0)
        } else {
            let level = map.level(depth);
            FaceSat::from_cell_energies(depth, |i| level[i as usize])
        };
        let pyramid = (0..=HEMISPHERE_CELL_DEPTH.min(map.depth()))
            .map(|d| {
                if uniform {
                    // Energy ∝ solid angle, so that the levels stay consistent.
                    vec![healpix::cell_solid_angle(d); healpix::n_cells(d) as usize]
                } else {
                    map.level(d).to_vec()
                }
            })
            .collect();
        Self {
            probe,
            lattice: (0..=LATTICE_LEVEL)
                .map(|l| LatticeSums::new(&sat, l))
                .collect(),
            sat,
            options,
            patches: seed_patches(),
            root_rank: seed_patches().iter().map(root_ranks).collect(),
            face_rank: face_ranks(),
            hemisphere: OnceLock::new(),
            root_energy: OnceLock::new(),
            root_order: OnceLock::new(),
            pyramid,
        }
    }

    /// The summed-area tables (for tests and analysis).
    pub fn tables(&self) -> &FaceSat {
        &self.sat
    }

    /// The 20 root energies of `patch` under `symmetry` on `face`.
    fn root_energies(&self, patch: usize, symmetry: Symmetry, face: u8) -> &[f64] {
        let all = self.root_energy.get_or_init(|| {
            use rayon::prelude::*;
            let table = &self.lattice[0];
            (0..self.patches.len() * 8 * 12)
                .into_par_iter()
                .flat_map_iter(|k| {
                    let (patch, rest) = (k / 96, k % 96);
                    let frame = PatchFrame {
                        face: (rest % 12) as u8,
                        symmetry: Symmetry::from_index((rest / 12) as u8),
                    };
                    self.patches[patch].pieces.iter().map(move |p| {
                        let r = frame.fixed_rects(p);
                        table.rect(usize::from(frame.face), &r[0])
                            + table.rect(usize::from(frame.face), &r[1])
                    })
                })
                .collect()
        });
        let start = ((patch * 8 + usize::from(symmetry.index())) * 12 + usize::from(face)) * 20;
        &all[start..start + 20]
    }

    /// The level-0 pieces of `patch` under `symmetry` on `face`, with their
    /// ranks and energies.
    fn roots(&self, patch: usize, symmetry: Symmetry, face: u8) -> Roots<'_> {
        let order = (self.options.acceptance == Acceptance::Systematic).then(|| {
            let all = self.root_order.get_or_init(|| {
                (0..self.patches.len() * 8)
                    .map(|k| {
                        hilbert_root_order(
                            &self.patches[k / 8],
                            Symmetry::from_index((k % 8) as u8),
                        )
                    })
                    .collect()
            });
            &all[patch * 8 + usize::from(symmetry.index())]
        });
        Roots {
            pieces: &self.patches[patch].pieces,
            ranks: &self.root_rank[patch],
            energies: self.root_energies(patch, symmetry, face),
            order,
        }
    }

    fn hemisphere_table(&self) -> &HemisphereEnergy {
        self.hemisphere
            .get_or_init(|| HemisphereEnergy::build(&self.pyramid))
    }

    /// The normalising energy of a call: the whole sphere's, or the
    /// tabulated energy above the horizon.
    fn normaliser(&self, hemisphere: Option<Hemisphere>) -> f64 {
        match hemisphere {
            None => self.sat.total(),
            Some(h) => {
                let e = self.hemisphere_table().above(world_to_healpix(h.normal()));
                // Scale the table (built on a coarser grid, maybe uniform) to
                // the summed-area tables' own total.
                let pyramid_total: f64 = self.pyramid[0].iter().sum();
                if pyramid_total > 0.0 {
                    e * self.sat.total() / pyramid_total
                } else {
                    0.0
                }
            }
        }
    }

    /// pdf per steradian at a HEALPix-frame direction, given the normaliser.
    fn pdf_healpix(&self, v: DVec3, normaliser: f64) -> f64 {
        if !positive(normaliser) {
            return 0.0;
        }
        match healpix::vec_to_face(v) {
            Ok(p) => self.sat.density(p.face as usize, p.x, p.y) / (FRAC_PI_3 * normaliser),
            Err(_) => 0.0,
        }
    }
}

/// The 20 level-0 pieces of one face's patch, with their ranks and energies.
#[derive(Clone, Copy)]
struct Roots<'a> {
    pieces: &'a [Pentomino],
    ranks: &'a [u8; 20],
    energies: &'a [f64],
    /// The visiting order of the roots (systematic acceptance only; else
    /// the patch's own order).
    order: Option<&'a [u8; 20]>,
}

/// One call's fixed state.
struct Call<'a> {
    sampler: &'a PolyominoSampler,
    /// Samples requested.
    n: f64,
    /// Normalising energy (sphere or hemisphere).
    normaliser: f64,
    /// Threshold shift, as a 0.64 fixed-point fraction.
    shift: u64,
    /// HEALPix-frame horizon normal, if restricted.
    normal: Option<DVec3>,
    world_hemisphere: Option<Hemisphere>,
    /// Systematic acceptance's running position, shared by all faces of
    /// the call; `None` for the paper's thresholds.
    systematic: Option<std::cell::Cell<Systematic>>,
}

impl Call<'_> {
    /// ADAPTIVESAMP over one face.
    fn sample_face(
        &self,
        frame: PatchFrame,
        roots: Roots<'_>,
        stack: &mut Vec<(Pentomino, bool, u64, f64)>,
        rng: &mut dyn rand::Rng,
        emit: &mut dyn FnMut(DVec2, f64),
    ) {
        let face = frame.face as usize;
        let Roots {
            pieces: roots,
            ranks: root_rank,
            energies: root_energy,
            order,
        } = roots;
        stack.clear();
        let face_rank = self.sampler.face_rank[face];
        let root = |k: usize| {
            let offset = root_offset(root_rank[k], face_rank);
            (roots[k], self.normal.is_none(), offset, root_energy[k])
        };
        match order {
            // Pushed last to first: the stack pops them in order.
            Some(order) => stack.extend(order.iter().rev().map(|&k| root(usize::from(k)))),
            None => stack.extend((0..roots.len()).map(root)),
        }
        // `known` is the energy when already known (the roots), else NaN.
        while let Some((piece, known_above, root_offset, known)) = stack.pop() {
            let energy = if known.is_nan() {
                self.piece_energy(frame, &piece)
            } else {
                known
            };
            if !positive(energy) {
                continue; // zero-importance subtree: never visited
            }
            let v = self.n * energy / self.normaliser;
            let subdivide = v >= 1.0 && piece.level < crate::tiling::MAX_LEVEL;
            // Terminal: floor(v) certain samples (only past the depth limit)
            // plus one more when the shifted threshold falls below frac(v).
            let count = if subdivide {
                0
            } else if let Some(cursor) = &self.systematic {
                // Pieces below the horizon take their share too: their
                // points are dropped, which keeps the test off the
                // rejected pieces.
                let mut c = cursor.get();
                let count = c.accept(v);
                cursor.set(c);
                count
            } else {
                let certain = v.floor();
                let frac = v - certain;
                // The root's rank is the least significant part of the threshold.
                let offset = root_offset
                    .checked_shr(2 * u32::from(piece.level))
                    .unwrap_or(0);
                let shifted = (piece.threshold_digits() + offset).wrapping_add(self.shift);
                let extra = (shifted as f64) < frac * 18_446_744_073_709_551_616.0;
                certain as usize + usize::from(extra)
            };
            if !subdivide && count == 0 {
                continue; // rejected: no geometry needed
            }
            let rects = frame.rects(&piece);
            let mut straddles = false;
            let mut above = known_above;
            if let (Some(normal), false) = (self.normal, known_above) {
                match side_of(frame.face, bounds(&rects), normal) {
                    Side::Below => continue,
                    Side::Above => above = true,
                    Side::Straddles => straddles = true,
                }
            }
            if subdivide {
                if let Ok(children) = piece.children() {
                    stack.extend(children.iter().map(|&c| (c, above, root_offset, f64::NAN)));
                }
                continue;
            }
            for _ in 0..count {
                if let Some((xy, weight)) =
                    self.locate(frame, &piece, &rects, energy, v, straddles, rng)
                {
                    emit(xy, weight);
                }
            }
        }
    }

    /// Where the point of an accepted pentomino goes, in face coordinates,
    /// and its estimator weight (steradians per sample).
    #[allow(clippy::too_many_arguments)]
    fn locate(
        &self,
        frame: PatchFrame,
        piece: &Pentomino,
        rects: &[Rect; 2],
        energy: f64,
        v: f64,
        straddles: bool,
        rng: &mut dyn rand::Rng,
    ) -> Option<(DVec2, f64)> {
        let sat = &self.sampler.sat;
        let face = frame.face as usize;
        let tabulated = !straddles
            && match self.sampler.options.placement {
                Placement::Density => false,
                Placement::Tabulated | Placement::TabulatedUniform => true,
                Placement::Hybrid => self.nearly_uniform(frame, piece, energy),
            };
        if tabulated {
            let table = crate::tables::positions();
            let k = if self.sampler.options.placement == Placement::TabulatedUniform {
                table.uniform_position(piece.structural_index)
            } else {
                table.position(piece.structural_index, table.importance_index(v))
            };
            let q = frame.position(piece, k);
            let area = FRAC_PI_3 * pentomino_face_area(piece.level);
            return Some((q, area / v));
        }
        let e0 = sat.rect(face, rects[0].0, rects[0].1, rects[0].2, rects[0].3);
        let r = if uniform(rng) * energy < e0 {
            rects[0]
        } else {
            rects[1]
        };
        let p = sat.sample_in_rect(face, r, uniform(rng), uniform(rng))?;
        // pdf per sr = density / (π/3 · E); weight = 1 / (n · pdf).
        let pdf = p.density / (FRAC_PI_3 * self.normaliser);
        Some((DVec2::new(p.x, p.y), 1.0 / (self.n * pdf)))
    }

    /// The energy of a piece on its face.
    fn piece_energy(&self, frame: PatchFrame, piece: &Pentomino) -> f64 {
        let face = frame.face as usize;
        if let Some(table) = self.sampler.lattice.get(usize::from(piece.level)) {
            let fixed = frame.fixed_rects(piece);
            table.rect(face, &fixed[0]) + table.rect(face, &fixed[1])
        } else {
            let r = frame.rects(piece);
            let sat = &self.sampler.sat;
            sat.rect(face, r[0].0, r[0].1, r[0].2, r[0].3)
                + sat.rect(face, r[1].0, r[1].1, r[1].2, r[1].3)
        }
    }

    /// Whether the importance is nearly constant over `piece` (energy
    /// `energy`): its 4 children's energies within [`HYBRID_UNIFORMITY`] of
    /// each other.
    fn nearly_uniform(&self, frame: PatchFrame, piece: &Pentomino, energy: f64) -> bool {
        let Ok(children) = piece.children() else {
            return true; // past the deepest level: a point, uniform enough
        };
        let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
        for c in &children {
            let e = self.piece_energy(frame, c);
            lo = lo.min(e);
            hi = hi.max(e);
        }
        positive(lo) && hi <= HYBRID_UNIFORMITY * lo && positive(energy)
    }

    /// Turns a located face point into a sample on the sphere, or drops it
    /// below the horizon.
    fn emit(&self, face: u8, xy: DVec2, weight: f64, out: &mut Vec<EnvSample>) {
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
        let pdf = self.sampler.pdf_healpix(v_h, self.normaliser) as f32;
        if !(pdf.is_finite() && pdf > 0.0 && weight.is_finite() && weight > 0.0) {
            return;
        }
        out.push(EnvSample {
            direction,
            pdf,
            weight: weight as f32,
            radiance: self.sampler.probe.eval(direction),
        });
    }
}

impl PolyominoSampler {
    /// The same ADAPTIVESAMP over one base face alone, as a planar sampler of
    /// the unit square: about `n` face-local points distributed like the
    /// face's importance (uniform for a sampler built on a black probe). For
    /// point-set analysis; randomised like [`EnvSampler::sample`].
    pub fn sample_face_points(
        &self,
        face: u8,
        n: usize,
        rng: &mut dyn rand::Rng,
        out: &mut Vec<DVec2>,
    ) -> Result<(), SampleError> {
        out.clear();
        SampleError::check_count(n, MAX_SAMPLES)?;
        let face = face.min(11);
        let normaliser = self.sat.face_total(usize::from(face));
        if n == 0 || !positive(normaliser) {
            return Ok(());
        }
        let randomise = self.options.randomise;
        let shift = if randomise { rng.next_u64() } else { 0 };
        let (patch, symmetry) = self.patch_choice(randomise, rng);
        let call = Call {
            sampler: self,
            n: n as f64,
            normaliser,
            shift,
            normal: None,
            world_hemisphere: None,
            systematic: (self.options.acceptance == Acceptance::Systematic)
                .then(|| std::cell::Cell::new(Systematic::new(shift))),
        };
        let mut stack = Vec::with_capacity(128);
        call.sample_face(
            PatchFrame { face, symmetry },
            self.roots(patch, symmetry, face),
            &mut stack,
            rng,
            &mut |xy, _| out.push(xy),
        );
        Ok(())
    }

    /// The seed patch and symmetry of one face in one call.
    fn patch_choice(&self, randomise: bool, rng: &mut dyn rand::Rng) -> (usize, Symmetry) {
        if randomise {
            let r = rng.next_u64();
            (
                ((r >> 3) % self.patches.len() as u64) as usize,
                Symmetry::from_index((r & 7) as u8),
            )
        } else {
            (0, Symmetry::IDENTITY)
        }
    }
}

impl EnvSampler for PolyominoSampler {
    fn name(&self) -> &'static str {
        match self.options.placement {
            Placement::Tabulated => "polyomino-tabulated",
            Placement::TabulatedUniform => "polyomino-tabulated-uniform",
            Placement::Density if self.options.acceptance == Acceptance::Systematic => {
                "polyomino-systematic"
            }
            Placement::Density => "polyomino-density",
            Placement::Hybrid => "polyomino-hybrid",
        }
    }

    fn sample(
        &self,
        n: usize,
        hemisphere: Option<Hemisphere>,
        rng: &mut dyn rand::Rng,
        out: &mut Vec<EnvSample>,
    ) -> Result<(), SampleError> {
        out.clear();
        SampleError::check_count(n, MAX_SAMPLES)?;
        if n == 0 {
            return Ok(());
        }
        let normaliser = self.normaliser(hemisphere);
        if !positive(normaliser) {
            return Ok(()); // nothing to sample above this horizon
        }
        let randomise = self.options.randomise;
        let shift = if randomise { rng.next_u64() } else { 0 };
        let call = Call {
            sampler: self,
            n: n as f64,
            normaliser,
            shift,
            normal: hemisphere.map(|h| world_to_healpix(h.normal())),
            world_hemisphere: hemisphere,
            systematic: (self.options.acceptance == Acceptance::Systematic)
                .then(|| std::cell::Cell::new(Systematic::new(shift))),
        };
        out.reserve(n + n / 4 + 4);
        let mut stack = Vec::with_capacity(128);
        let faces: [u8; 12] = match self.options.acceptance {
            Acceptance::Systematic => FACE_PATH,
            Acceptance::Threshold => std::array::from_fn(|f| f as u8),
        };
        // All 12 faces' patches first, and one read of each face's root
        // energies, so that the 12 cache misses overlap instead of stalling
        // one face at a time.
        let choices: [(usize, Symmetry); 12] =
            std::array::from_fn(|_| self.patch_choice(randomise, rng));
        let touched: f64 = faces
            .iter()
            .zip(&choices)
            .map(|(&face, &(patch, symmetry))| self.root_energies(patch, symmetry, face)[19])
            .sum();
        std::hint::black_box(touched);
        for (face, (patch, symmetry)) in faces.into_iter().zip(choices) {
            let face_total = self.sat.face_total(face as usize);
            if !positive(face_total) {
                continue;
            }
            // Systematic acceptance: a face whose mass holds no point of
            // s + ℤ is passed over whole (at n = 4, most of the 12).
            if let Some(cursor) = &call.systematic {
                let mut c = cursor.get();
                if c.skip(call.n * face_total / normaliser) {
                    cursor.set(c);
                    continue;
                }
            }
            call.sample_face(
                PatchFrame { face, symmetry },
                self.roots(patch, symmetry, face),
                &mut stack,
                rng,
                &mut |xy, weight| call.emit(face, xy, weight, out),
            );
        }
        Ok(())
    }

    fn pdf(&self, direction: Vec3, hemisphere: Option<Hemisphere>) -> f32 {
        if hemisphere.is_some_and(|h| !h.contains(direction)) {
            return 0.0;
        }
        if !direction.is_finite() || direction == Vec3::ZERO {
            return 0.0;
        }
        self.pdf_healpix(world_to_healpix(direction), self.normaliser(hemisphere)) as f32
    }

    fn eval(&self, direction: Vec3) -> Vec3 {
        self.probe.eval(direction)
    }
}
