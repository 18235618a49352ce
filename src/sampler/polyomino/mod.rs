//! The polyomino sampler: ADAPTIVESAMP (paper, Appendix A) over the 12 HEALPix
//! base faces. Each call lays a seed patch of 20 P-pentominoes on every face
//! (in pseudo-non-deterministic mode a random patch and a random symmetry of
//! the square per face, paper §4), subdivides every pentomino whose expected
//! sample count `v = n·E(piece)/E` is at least 1, and accepts each terminal
//! pentomino with probability exactly `v` over one random shift shared by the
//! whole call, by one of two rules ([`Acceptance`]): the paper's base-4
//! thresholds, whose shared shift keeps the code ranking that spreads the
//! accepted pieces like blue noise, or systematic sampling along the
//! traversal, which makes a call over the sphere return exactly `n` samples.
//! The sampler factory's `polyomino` uses the second; [`PolyominoOptions`]'s
//! default, the paper's, is the first. One call's walk lives in `call.rs`.
//!
//! Placement inside an accepted pentomino, and the weights:
//! - [`Placement::Density`] (default): a point drawn inside the pentomino
//!   with density proportional to the importance (exact: one of its HEALPix
//!   cells by mass, uniform inside it; a row of its cells and then a cell
//!   of that row from the summed-area tables of [`face_sat`] for small
//!   pieces, `place.rs`, or one of its lattice cells and then that cell's
//!   alias table for pieces of levels 0–3, `cell_alias.rs`). The expected
//!   sample density is then exactly `n·pdf(ω)` everywhere, and the weight
//!   `1/(n·pdf(ω))` makes `Σ w f` unbiased for every integrand.
//! - [`Placement::Tabulated`]: the paper's `lut[structural index][…]`
//!   position, its second index the piece's family context, which siblings
//!   the same call accepts, in place of the paper's importance index (see
//!   [`crate::tables`] for why), weight `|piece|/v`. This is a
//!   quadrature point: exact in expectation only where the integrand is
//!   constant over the terminal pentomino, so it is biased where the integrand
//!   varies inside large, dim pentominoes (measured in the tests).
//!
//! - [`Placement::Hybrid`]: the tabulated position where the importance is
//!   nearly constant over the pentomino, density placement elsewhere.
//! - [`Placement::TabulatedUniform`]: an ablation, the table's uniform
//!   position in every context.
//!
//! Pieces straddling the horizon of a hemisphere-restricted call always use
//! density placement, and a point that lands below the horizon is dropped,
//! which keeps the estimator unbiased.
//!
//! A call of [`SPLIT_BY_FACE_MIN`] to [`SPLIT_BY_FACE_MAX`] samples is split
//! by face across rayon's threads (`bulk.rs`); its samples depend on the
//! caller's generator, not on the number of threads. Such a call waits on
//! rayon tasks, so, as for [`EnvSampler::prepare`], it must not be made
//! while holding a lock that other rayon tasks may wait on.

mod acceptance;
mod bulk;
mod call;
mod cell_alias;
mod choice;
// Internal: public for the integration tests and benches, not the
// library API (hidden from the docs; its functions assume valid depths,
// faces and indices).
#[doc(hidden)]
pub mod face_sat;
// Internal: public for the integration tests and benches, not the
// library API (hidden from the docs; its functions assume valid depths,
// faces and indices).
#[doc(hidden)]
pub mod frame;
// Internal: public for the integration tests and benches, not the
// library API (hidden from the docs; its functions assume valid depths,
// faces and indices).
#[doc(hidden)]
pub mod hemisphere;
mod horizon;
// Internal: public for the integration tests and benches, not the
// library API (hidden from the docs; its functions assume valid depths,
// faces and indices).
#[doc(hidden)]
pub mod lattice;
mod options;
mod piece_energy;
mod place;
mod planar;
mod roots;
#[cfg(test)]
mod table_columns_tests;

use crate::importance::ImportanceMap;
use crate::prefetch::prefetch;
use crate::probe::{Probe, world_to_healpix};
use crate::sampler::memo::{self, MemoKey};
use crate::sampler::{EnvSample, EnvSampler, Hemisphere, SampleError};
use crate::tiling::{SeedPatch, Symmetry, UNITS_PER_LEVEL0_CELL, seed_patches};
pub use acceptance::Acceptance;
pub use bulk::{SPLIT_BY_FACE_MAX, SPLIT_BY_FACE_MIN};
use call::{Call, PointBatch, RadianceBatch};
use cell_alias::LatticeCellAlias;
use face_sat::{FaceSat, positive};
use frame::PatchFrame;
use glam::{DVec2, DVec3, Vec3};
use hemisphere::HemisphereEnergy;
use horizon::face_cell_caps;
use lattice::LatticeSums;
pub use options::{HYBRID_UNIFORMITY, Placement, PolyominoOptions};
pub use planar::{PlanarError, PlanarSampler};
use roots::{
    FACE_PATH, RootOrder, Roots, face_ranks, framed_root_cells, hilbert_root_order, symmetric_cells,
};
pub use roots::{root_offset, root_ranks};
use std::f64::consts::FRAC_PI_3;
use std::sync::{Arc, OnceLock};

/// The deepest HEALPix depth of the summed-area tables (12 tables of
/// (2^d+1)² f64: 25 MB at depth 9).
pub const MAX_TABLE_DEPTH: u8 = 9;

/// The depth of the hemisphere energy's grid and hot cells
/// ([`hemisphere`]). Depth 7 (cells of 0.46°) is finer than the grid of
/// normals (2.8°), and its pyramid builds the grid in about 0.3 s on 2
/// threads (in `prepare`), a cost every hemisphere-restricted render pays
/// once; depth 8 took 2.5× as long for the same pdf integrals to 0.1 %.
const HEMISPHERE_CELL_DEPTH: u8 = 7;

/// The deepest tiling level whose lattice sums are tabulated (12 tables of
/// (10·2^L+1)² f64 per level: 13 MB for levels 0–5).
const LATTICE_LEVEL: u8 = 5;

/// The deepest tiling level whose pentominoes are placed through the
/// lattice cells' alias tables (below it they span few enough HEALPix cells
/// to be placed by a row and a cell of them).
const ALIAS_LEVEL: u8 = 3;

/// The most samples one call may ask for.
pub const MAX_SAMPLES: usize = 1 << 28;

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
    /// `root_by_rank[patch][r]`: the root of rank `r`, the inverse of
    /// `root_rank[patch]` (ranks are a permutation of 0..20).
    root_by_rank: Vec<[u8; 20]>,
    /// The rank of each base face (see [`face_ranks`]).
    face_rank: [u8; 12],
    /// The energy above a horizon: its hot spots split off at
    /// construction, its grid built on the first hemisphere-restricted call.
    hemisphere: HemisphereEnergy,
    /// `sat.total()` over `hemisphere.total()`: what scales the latter to
    /// the former (they differ for a map with no energy, sampled uniformly).
    hemisphere_scale: f64,
    /// This sampler's entries in the per-thread memo of hemisphere
    /// normalisers, which `pdf` finds after a call in the same hemisphere.
    memo: MemoKey,
    /// `root_cells[patch][symmetry][piece]`: the face's level-0 lattice
    /// cells of each root under each symmetry (see [`framed_root_cells`]):
    /// 800 bytes per patch, 819 kB in all, of which a call reads one
    /// 100-byte row per face (a systematic call only for the horizon tests
    /// of the roots it visits; its scan reads the copy in `root_order`).
    root_cells: Vec<[[[u8; 5]; 20]; 8]>,
    /// The energy of each level-0 lattice cell, `[face][cy · 10 + cx]`:
    /// 9.6 kB read, so a root's energy (5 of them) costs no cache miss. Each
    /// face's row is padded to 256 entries (zeros past 100, never read), so
    /// that a root's `u8` cell index needs no bounds check: 5 compares and
    /// branches per root, of about 80 roots an n = 4 call sums.
    lattice_cell_energy: Vec<[f64; 256]>,
    /// Each face's sum of its 100 lattice cells' energies.
    lattice_face_energy: [f64; 12],
    /// Each face's bound on any root's energy ([`roots::root_energy_bound`]), by
    /// which the thresholds pass over the roots they cannot keep.
    root_energy_bound: [f64; 12],
    /// Hilbert order of each patch's roots under each symmetry, with their
    /// face cells and ranks copied into that order (`[patch·8 + symmetry]`,
    /// 284 bytes each with the `Option` tag, 2.3 MB), built on the first
    /// systematic call (or by `prepare`).
    root_order: OnceLock<Vec<Option<RootOrder>>>,
    /// Alias tables per lattice cell of levels 0..=[`ALIAS_LEVEL`], each
    /// level built on the first placement in a pentomino of that level.
    cell_alias: [OnceLock<LatticeCellAlias>; ALIAS_LEVEL as usize + 1],
}

/// The cell energies `level` of depth `depth` (nested order) at the finer
/// depth `finer`, each cell's spread evenly over its descendants.
fn spread_evenly(level: &[f64], depth: u8, finer: u8) -> Vec<f64> {
    let shift = 2 * u32::from(finer - depth);
    let share = 1.0 / f64::from(1u32 << shift);
    level
        .iter()
        .flat_map(|&e| std::iter::repeat_n(e * share, 1 << shift))
        .collect()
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
        let hemisphere = if uniform {
            // Energy ∝ solid angle, which has no hot spots.
            Self::uniform_hemisphere(depth)
        } else if depth < HEMISPHERE_CELL_DEPTH {
            // A map coarser than the grid's cells: its cells' energies
            // spread evenly over their cells of the grid's depth, which is
            // the sampler's density, so that the grid and the hot spots
            // count what is above of each coarse cell as finely as on any
            // map. Taken at the map's own depth, the grid's nodes read a
            // depth-1 map's hemispheres up to 15 % off (session 38's
            // review).
            let refined = spread_evenly(map.level(depth), depth, HEMISPHERE_CELL_DEPTH);
            HemisphereEnergy::new(
                &refined,
                HEMISPHERE_CELL_DEPTH,
                &refined,
                HEMISPHERE_CELL_DEPTH,
            )
        } else {
            HemisphereEnergy::new(
                map.level(HEMISPHERE_CELL_DEPTH),
                HEMISPHERE_CELL_DEPTH,
                map.level(depth),
                depth,
            )
        };
        Self::from_tables(probe, sat, hemisphere, options)
    }

    /// The hemisphere energy of a map whose energy is solid angle (no hot
    /// spots), at `depth`: a black probe's, and the planar sampler's.
    fn uniform_hemisphere(depth: u8) -> HemisphereEnergy {
        let coarse_depth = HEMISPHERE_CELL_DEPTH;
        let level =
            vec![healpix::cell_solid_angle(coarse_depth); healpix::n_cells(coarse_depth) as usize];
        HemisphereEnergy::new(&level, coarse_depth, &[], depth.max(coarse_depth))
    }

    /// The sampler over the summed-area tables `sat` (whose energy is the
    /// importance), with `hemisphere` for restricted calls' normaliser and
    /// `probe` for the radiance.
    fn from_tables(
        probe: Arc<Probe>,
        sat: FaceSat,
        hemisphere: HemisphereEnergy,
        options: PolyominoOptions,
    ) -> Self {
        let hemisphere_scale = if hemisphere.total() > 0.0 {
            sat.total() / hemisphere.total()
        } else {
            0.0
        };
        let lattice: Vec<LatticeSums> = (0..=LATTICE_LEVEL)
            .map(|l| LatticeSums::new(&sat, l))
            .collect();
        let unit = UNITS_PER_LEVEL0_CELL;
        let lattice_cell_energy: Vec<[f64; 256]> = (0..12)
            .map(|face| {
                std::array::from_fn(|cell| {
                    if cell >= 100 {
                        return 0.0;
                    }
                    let (cx, cy) = ((cell % 10) as i64, (cell / 10) as i64);
                    lattice[0].rect(
                        face,
                        &[cx * unit, cy * unit, (cx + 1) * unit, (cy + 1) * unit],
                    )
                })
            })
            .collect();
        let lattice_face_energy =
            std::array::from_fn(|f| lattice_cell_energy[f][..100].iter().sum());
        let root_rank: Vec<[u8; 20]> = seed_patches().iter().map(root_ranks).collect();
        let root_by_rank = root_rank
            .iter()
            .map(|ranks| {
                let mut by_rank = [0u8; 20];
                for (k, &r) in ranks.iter().enumerate() {
                    by_rank[usize::from(r) % 20] = k as u8;
                }
                by_rank
            })
            .collect();
        let root_energy_bound =
            std::array::from_fn(|f| roots::root_energy_bound(&lattice_cell_energy[f]));
        Self {
            probe,
            lattice,
            sat,
            options,
            patches: seed_patches(),
            root_rank,
            root_by_rank,
            face_rank: face_ranks(),
            hemisphere,
            hemisphere_scale,
            memo: MemoKey::new(),
            root_cells: {
                let map = symmetric_cells();
                seed_patches()
                    .iter()
                    .map(|patch| framed_root_cells(patch, &map))
                    .collect()
            },
            lattice_cell_energy,
            lattice_face_energy,
            root_energy_bound,
            root_order: OnceLock::new(),
            cell_alias: Default::default(),
        }
    }

    /// The alias tables of level `level`'s lattice cells, built on first
    /// use; `None` past [`ALIAS_LEVEL`].
    fn cell_alias(&self, level: u8) -> Option<&LatticeCellAlias> {
        let cell = self.cell_alias.get(usize::from(level))?;
        Some(cell.get_or_init(|| LatticeCellAlias::new(&self.sat, level, false)))
    }

    /// The options it was built with.
    pub fn options(&self) -> PolyominoOptions {
        self.options
    }

    /// The summed-area tables (for tests and analysis).
    pub fn tables(&self) -> &FaceSat {
        &self.sat
    }

    /// The level-0 pieces of `patch` under `symmetry` on `face`, with their
    /// ranks, and what their energies and horizon tests are read from.
    fn roots(&self, patch: usize, symmetry: Symmetry, face: u8) -> Roots<'_> {
        let order = (self.options.acceptance == Acceptance::Systematic)
            .then(|| {
                let all = self.root_order.get_or_init(|| self.build_root_order(false));
                all.get(patch * 8 + usize::from(symmetry.index()))?.as_ref()
            })
            .flatten();
        let face = usize::from(face);
        Roots {
            pieces: &self.patches[patch].pieces,
            ranks: &self.root_rank[patch],
            by_rank: &self.root_by_rank[patch],
            cells: &self.root_cells[patch][usize::from(symmetry.index())],
            cell_energy: &self.lattice_cell_energy[face],
            cell_caps: &face_cell_caps()[face],
            face_energy: self.lattice_face_energy[face],
            order,
        }
    }

    /// Starts loading the root tables of the faces a systematic call is
    /// expected to visit: its [`RootOrder`], one of thousands (a patch and a
    /// symmetry chosen at random per face), which on demand is a miss to
    /// main memory per face, waited on face after face.
    /// Which faces are visited is predicted by running the face skip of
    /// `sample` ahead on a copy of the cursor, a visited face taking its
    /// whole mass (in a hemisphere, culled subtrees take less, so the guess
    /// may be off; it is only a hint). The first face of the call still
    /// waits. Under the thresholds, which visit every face, prefetching all
    /// 12 faces' pieces, ranks and cells cost 2,100 instructions per n = 4
    /// call (+5.5 %) and saved about 2 % of its time in a fast phase of the
    /// machine, so it is not done.
    fn prefetch_roots(&self, call: &Call<'_>, faces: &[u8; 12], choices: &[(usize, Symmetry); 12]) {
        let (Some(all), Some(mut cursor)) = (self.root_order.get(), call.with_cursor(|c| *c))
        else {
            return;
        };
        for (&face, &(patch, symmetry)) in faces.iter().zip(choices) {
            let v = call.count(self.sat.face_total(usize::from(face)));
            if !positive(v) || cursor.skip(v) {
                continue;
            }
            cursor.accept(v);
            // The whole entry, its `Option` tag unread: reading it would be
            // the very miss to main memory the prefetch is to overlap, and
            // every entry is `Some` (see `build_root_order`).
            if let Some(entry) = all.get(patch * 8 + usize::from(symmetry.index())) {
                prefetch(entry);
            }
        }
    }

    /// The Hilbert order of every patch's roots under every symmetry,
    /// `[patch · 8 + symmetry]` (see [`EnvSampler::prepare`] for `parallel`).
    /// A patch whose roots do not pack has no order (none does; see
    /// [`RootOrder::new`]), and its calls walk its roots in patch order.
    fn build_root_order(&self, parallel: bool) -> Vec<Option<RootOrder>> {
        let order = |k: usize| {
            let (patch, symmetry) = (k / 8, k % 8);
            RootOrder::new(
                hilbert_root_order(&self.patches[patch], Symmetry::from_index(symmetry as u8)),
                &self.patches[patch],
                &self.root_cells[patch][symmetry],
                &self.root_rank[patch],
            )
        };
        if parallel {
            use rayon::prelude::*;
            (0..self.patches.len() * 8)
                .into_par_iter()
                .map(order)
                .collect()
        } else {
            (0..self.patches.len() * 8).map(order).collect()
        }
    }

    /// The normalising energy of a call: the whole sphere's, or the
    /// tabulated energy above the horizon.
    fn normaliser(&self, hemisphere: Option<Hemisphere>) -> f64 {
        match hemisphere {
            None => self.sat.total(),
            Some(h) => memo::normaliser(&self.memo, h.normal(), || {
                self.hemisphere.above(world_to_healpix(h.normal())) * self.hemisphere_scale
            }),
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

impl PolyominoSampler {
    /// The same ADAPTIVESAMP over one base face alone, as a planar sampler of
    /// the unit square: about `n` face-local points distributed like the
    /// face's importance (uniform for a sampler built on a black probe). For
    /// point-set analysis; randomised like [`EnvSampler::sample`]. A face
    /// past 11 is [`SampleError::InvalidFace`].
    pub fn sample_face_points(
        &self,
        face: u8,
        n: usize,
        rng: &mut dyn rand::Rng,
        out: &mut Vec<DVec2>,
    ) -> Result<(), SampleError> {
        out.clear();
        SampleError::check_count(n, MAX_SAMPLES)?;
        if face > 11 {
            return Err(SampleError::InvalidFace(face));
        }
        let normaliser = self.sat.face_total(usize::from(face));
        if n == 0 || !positive(normaliser) {
            return Ok(());
        }
        // About n points (exactly n under systematic acceptance); the
        // threshold rule's few more grow the buffer as they come.
        SampleError::reserve(out, n, n)?;
        let randomise = self.options.randomise;
        let shift = if randomise { rng.next_u64() } else { 0 };
        let (patch, symmetry) = choice::patch_choice(self.patches.len(), randomise, rng);
        let call = Call::new(self, n, normaliser, shift, None);
        call::with_stack(|stack| {
            call.sample_face(
                PatchFrame { face, symmetry },
                self.roots(patch, symmetry, face),
                call.threshold_root_ranks(face),
                stack,
                rng,
                &mut |locating| out.push(call.located_now(locating).xy),
            )
        });
        Ok(())
    }
}

impl std::fmt::Debug for PolyominoSampler {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PolyominoSampler")
            .field("name", &self.name())
            .field("options", &self.options)
            .field("probe", &(self.probe.width(), self.probe.height()))
            .field("depth", &self.sat.depth())
            .finish_non_exhaustive()
    }
}

impl EnvSampler for PolyominoSampler {
    fn name(&self) -> &'static str {
        use Acceptance::{Systematic, Threshold};
        match (self.options.placement, self.options.acceptance) {
            (Placement::Density, Systematic) => "polyomino-systematic",
            (Placement::Density, Threshold) => "polyomino-density",
            (Placement::Tabulated, Threshold) => "polyomino-tabulated",
            (Placement::Tabulated, Systematic) => "polyomino-tabulated-systematic",
            (Placement::TabulatedUniform, Threshold) => "polyomino-tabulated-uniform",
            (Placement::TabulatedUniform, Systematic) => "polyomino-tabulated-uniform-systematic",
            (Placement::Hybrid, Threshold) => "polyomino-hybrid",
            (Placement::Hybrid, Systematic) => "polyomino-hybrid-systematic",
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
        let faces: [u8; 12] = match self.options.acceptance {
            Acceptance::Systematic => FACE_PATH,
            Acceptance::Threshold => std::array::from_fn(|f| f as u8),
        };
        let choices = choice::patch_choices(self.patches.len(), randomise, rng);
        if (SPLIT_BY_FACE_MIN..=SPLIT_BY_FACE_MAX).contains(&n) {
            let streams = rng.next_u64();
            return self.sample_split_by_face(
                n, normaliser, shift, hemisphere, faces, choices, streams, out,
            );
        }
        let call = Call::new(self, n, normaliser, shift, hemisphere);
        SampleError::reserve(out, n + n / 4 + 4, n)?;
        let mut radiance = RadianceBatch::new();
        let mut points = PointBatch::new();
        self.prefetch_roots(&call, &faces, &choices);
        call::with_stack(|stack| {
            for (face, (patch, symmetry)) in faces.into_iter().zip(choices) {
                let face_total = self.sat.face_total(face as usize);
                if !positive(face_total) {
                    continue;
                }
                // Systematic acceptance: a face whose mass holds no point of
                // s + ℤ is passed over whole (at n = 4, most of the 12).
                if call.with_cursor(|c| c.skip(call.count(face_total))) == Some(true) {
                    continue;
                }
                // The thresholds: a face none of whose roots they can keep
                // is passed over before its patch's tables are read.
                let ranks = call.threshold_root_ranks(face);
                if ranks == Some(0) {
                    continue;
                }
                call.sample_face(
                    PatchFrame { face, symmetry },
                    self.roots(patch, symmetry, face),
                    ranks,
                    stack,
                    rng,
                    &mut |locating| points.push(&call, face, locating, out, &mut radiance),
                );
            }
        });
        points.flush(&call, out, &mut radiance);
        radiance.flush(&self.probe, out);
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

    /// Builds the roots' Hilbert order (systematic acceptance), the level-0
    /// alias tables (every call places in level-0 pieces) and, for
    /// `hemispheres`, the hemisphere-energy table, in parallel and outside
    /// their locks, so that a racing lazy build cannot wait on them; and
    /// first the lattice cells' horizon caps, serially (a few milliseconds,
    /// once per process), which every call reads.
    fn prepare(&self, hemispheres: bool) {
        let _ = face_cell_caps();
        if self.options.acceptance == Acceptance::Systematic && self.root_order.get().is_none() {
            let _ = self.root_order.set(self.build_root_order(true));
        }
        if self.cell_alias[0].get().is_none() {
            let _ = self.cell_alias[0].set(LatticeCellAlias::new(&self.sat, 0, true));
        }
        if hemispheres {
            self.hemisphere.prepare(true);
        }
    }
}
