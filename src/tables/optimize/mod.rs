//! The offline optimisation of paper §3 that generates `positions.bin` and
//! `ranks.bin`, run by `polyomino optimize`:
//!
//! 1. **Uniform relaxation.** Every test patch ([`patches`]) is laid out
//!    with every piece accepted, and the one-column table of positions is
//!    Lloyd-relaxed ([`relax`]) on the patch's torus, so that patch edges do
//!    not bias it: a patch's right neighbour is its own left side, as a seed
//!    patch's neighbours on the sphere are other seed patches.
//! 2. **Ranking.** The 4 children of every index get their code digits by
//!    void-and-cluster ([`ranking`]), over the uniform positions.
//! 3. **Relaxation per sub-octave.** At each of `levels` densities across
//!    the octave, the patches are laid out at that expected count, the
//!    pieces are accepted by the sampler's own threshold rule under the new
//!    ranks (and a fresh threshold shift per patch and iteration), and each
//!    accepted piece trains the column of its context (which siblings are
//!    kept with it; see [`crate::tables`]), all columns at once, starting
//!    from the uniform positions.
//!
//! An entry whose index is never accepted in its context keeps the
//! uniform position, and an index never met keeps the centroid; both are
//! counted in the table's [`Provenance`]. Everything is seeded and every sum
//! is an integer, so the output is byte-identical on every run and for any
//! thread count.

pub mod patches;
pub mod ranking;
pub mod relax;
pub mod voronoi;

use crate::structure::hierarchy;
use crate::tables::format::{Provenance, encode_positions, encode_ranks, quantise_position};
use crate::tables::{CONTEXTS, IMPORTANCE_LEVELS, P_CENTROID, RankTable, level_midpoint};
use crate::tiling::generator::SplitMix64;
use crate::tiling::{TilingError, seed_patches};
use glam::DVec2;
use patches::{LevelPlan, select_patches};
use rayon::prelude::*;
use relax::{EntrySums, Window, accumulate, relax_patch, update};
use std::sync::Mutex;

/// The parameters of a run. [`OptimizeConfig::default`] is the one that
/// made the shipped tables.
#[derive(Clone, Debug, PartialEq)]
pub struct OptimizeConfig {
    /// Densities per octave at which the sub-octave relaxation lays the
    /// patches out.
    pub levels: usize,
    /// The deepest subdivision level of the test patches.
    pub max_level: u8,
    /// Patches used per level before the greedy top-up (see [`patches`]).
    pub quota: Vec<usize>,
    /// Only the first this many seed patches are considered.
    pub patch_limit: usize,
    /// Raster points per cell side, per level.
    pub raster: Vec<usize>,
    /// Lloyd iterations of the uniform relaxation.
    pub uniform_iterations: usize,
    /// Void-and-cluster sweeps.
    pub rank_sweeps: usize,
    /// Lloyd iterations per sub-octave level.
    pub level_iterations: usize,
    /// Threshold shifts per patch, level and sub-octave iteration, per
    /// level: shallow indices occur in one patch only, so their positions
    /// are averaged over several shifts (the sampler draws one per call).
    pub shifts: Vec<usize>,
    /// How far inside the P a relaxed point is kept, in cells.
    pub margin: f64,
    /// The seed of every random choice (raster jitter, threshold shifts).
    pub seed: u64,
}

impl Default for OptimizeConfig {
    fn default() -> Self {
        Self {
            levels: IMPORTANCE_LEVELS,
            max_level: 7,
            quota: vec![1024, 1024, 1024, 1024, 128, 32, 8, 2],
            patch_limit: 1024,
            raster: vec![4, 3, 2, 2, 2, 2, 2, 2],
            uniform_iterations: 12,
            rank_sweeps: 10,
            level_iterations: 16,
            shifts: vec![8, 4, 2, 1],
            margin: 0.02,
            seed: 0x0F71_A12E_2007,
        }
    }
}

/// Errors of the optimisation.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum OptimizeError {
    /// A parameter that cannot work.
    #[error("invalid optimisation parameter {name}: {reason}")]
    InvalidParameter {
        /// Which parameter.
        name: &'static str,
        /// Why.
        reason: String,
    },
    /// The tiling underneath failed.
    #[error(transparent)]
    Tiling(#[from] TilingError),
}

/// The phases, for progress reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// Uniform relaxation.
    Uniform,
    /// Void-and-cluster ranking.
    Ranking,
    /// Relaxation per sub-octave level.
    SubOctave,
}

/// What a run measured, for the report.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct OptimizeStats {
    /// Patches per level.
    pub patches_per_level: Vec<usize>,
    /// Structural indices the test patches show.
    pub indices_shown: usize,
    /// Rows changed in each ranking sweep.
    pub rank_changes: Vec<usize>,
    /// Rows the ranking saw (the others keep the identity digits): every
    /// index that occurs above the deepest level.
    pub rows_ranked: usize,
    /// Mean displacement (cells) of the uniform table in each iteration.
    pub uniform_motion: Vec<f64>,
    /// Mean displacement (cells) of the sub-octave table per iteration.
    pub level_motion: Vec<f64>,
}

/// The generated tables.
#[derive(Clone, Debug)]
pub struct GeneratedTables {
    /// `positions.bin`.
    pub positions: Vec<u8>,
    /// `ranks.bin`.
    pub ranks: Vec<u8>,
    /// Where the entries came from.
    pub provenance: Provenance,
    /// What the run measured.
    pub stats: OptimizeStats,
}

/// Work units of each phase, for a progress bar: the raster points the
/// relaxation phases visit and the pieces the ranking visits.
pub fn work_units(config: &OptimizeConfig, plans: &[LevelPlan]) -> [(Phase, u64); 3] {
    let mut relax = 0u64;
    let mut sub_octave = 0u64;
    let mut rank = 0u64;
    for plan in plans {
        let units = plan.patches.len() as u64 * job_units(config, plan.level);
        relax += units;
        sub_octave += units * shifts_at(config, plan.level) as u64;
        if plan.level >= 1 {
            rank += plan.rank_patches.len() as u64 * (20u64 << (2 * u32::from(plan.level)));
        }
    }
    [
        (Phase::Uniform, relax * config.uniform_iterations as u64),
        (Phase::Ranking, rank * config.rank_sweeps as u64),
        (
            Phase::SubOctave,
            sub_octave * (config.level_iterations * config.levels) as u64,
        ),
    ]
}

/// Threshold shifts per sub-octave column at a level.
fn shifts_at(config: &OptimizeConfig, level: u8) -> usize {
    config
        .shifts
        .get(usize::from(level))
        .copied()
        .unwrap_or(1)
        .max(1)
}

fn job_units(config: &OptimizeConfig, level: u8) -> u64 {
    let r = config.raster.get(usize::from(level)).copied().unwrap_or(2) as u64;
    let side = 10u64 << level;
    side * side * r * r
}

/// The test patches of a configuration.
pub fn plan(config: &OptimizeConfig) -> (Vec<LevelPlan>, usize) {
    select_patches(
        config.max_level,
        &config.quota,
        config.patch_limit,
        hierarchy().index_count(),
    )
}

fn check(config: &OptimizeConfig) -> Result<(), OptimizeError> {
    let bad = |name, reason: &str| {
        Err(OptimizeError::InvalidParameter {
            name,
            reason: reason.into(),
        })
    };
    if config.levels == 0 || config.levels > 64 {
        return bad("levels", "must be 1..=64");
    }
    if config.max_level > 9 {
        return bad(
            "max_level",
            "deeper than 9 needs more memory than it is worth",
        );
    }
    if config.raster.iter().any(|&r| r == 0 || r > 16) {
        return bad("raster", "raster points per cell side must be 1..=16");
    }
    if !(0.0..0.5).contains(&config.margin) {
        return bad("margin", "must be in [0, 0.5)");
    }
    Ok(())
}

/// A per-job seed.
fn job_seed(seed: u64, phase: u64, iteration: usize, patch: usize, level: u8) -> u64 {
    let mut s = SplitMix64::new(
        seed ^ (phase << 56)
            ^ ((iteration as u64) << 40)
            ^ ((patch as u64) << 8)
            ^ u64::from(level),
    );
    s.next_u64()
}

/// Runs the optimisation. `progress(phase, units)` is called as work
/// completes (see [`work_units`]).
pub fn optimize(
    config: &OptimizeConfig,
    progress: &(dyn Fn(Phase, u64) + Sync),
) -> Result<GeneratedTables, OptimizeError> {
    check(config)?;
    let (plans, indices_shown) = plan(config);
    optimize_planned(config, &plans, indices_shown, progress)
}

/// [`optimize`] over test patches already chosen by [`plan`] (which showed
/// `indices_shown` indices), for a caller that needed the plan first.
pub fn optimize_planned(
    config: &OptimizeConfig,
    plans: &[LevelPlan],
    indices_shown: usize,
    progress: &(dyn Fn(Phase, u64) + Sync),
) -> Result<GeneratedTables, OptimizeError> {
    check(config)?;
    let n = hierarchy().index_count();
    let levels = config.levels;
    let patches = seed_patches();
    let jobs: Vec<(usize, u8)> = {
        let mut j: Vec<(usize, u8)> = plans
            .iter()
            .flat_map(|p| p.patches.iter().map(move |&q| (q, p.level)))
            .collect();
        // Heaviest first, for load balance; the order does not affect the sums.
        j.sort_by_key(|&(p, l)| (std::cmp::Reverse(l), p));
        j
    };
    let mut stats = OptimizeStats {
        patches_per_level: plans.iter().map(|p| p.patches.len()).collect(),
        indices_shown,
        ..OptimizeStats::default()
    };

    // 1. Uniform relaxation: one column, every piece accepted.
    let identity = RankTable::identity(n);
    let mut uniform = vec![P_CENTROID; n];
    let mut met = vec![false; n];
    for it in 0..config.uniform_iterations {
        let sums = Mutex::new(vec![[0i64; 3]; n]);
        jobs.par_iter().try_for_each(|&(p, level)| {
            let windows = [Window { v: 2.0, shift: 0 }];
            let raster = config.raster.get(usize::from(level)).copied().unwrap_or(2);
            let c = relax_patch(
                &patches[p],
                level,
                &identity,
                &uniform,
                1,
                &windows,
                raster,
                job_seed(config.seed, 1, it, p, level),
            )?;
            accumulate(&mut sums.lock().unwrap_or_else(|e| e.into_inner()), &c);
            progress(Phase::Uniform, job_units(config, level));
            Ok::<(), TilingError>(())
        })?;
        let before = uniform.clone();
        let sums = sums.into_inner().unwrap_or_else(|e| e.into_inner());
        for (m, moved) in met
            .iter_mut()
            .zip(update(&mut uniform, &sums, config.margin))
        {
            *m |= moved;
        }
        stats.uniform_motion.push(mean_motion(&before, &uniform));
    }

    // 2. Ranking.
    let mut digits = vec![[0u8, 1, 2, 3]; n];
    let rank_jobs = ranking::jobs(plans);
    for sweep in 0..config.rank_sweeps {
        let working = RankTable::from_rows(digits.clone());
        let energies = Mutex::new(vec![ranking::RowEnergy::default(); n]);
        rank_jobs.par_iter().try_for_each(|&(p, level)| {
            let e = ranking::patch_energies(&patches[p], level, &working, &uniform)?;
            {
                let mut all = energies.lock().unwrap_or_else(|e| e.into_inner());
                for (row, re) in &e {
                    ranking::add_energy(&mut all[*row as usize], re);
                }
            }
            progress(Phase::Ranking, 20u64 << (2 * u32::from(level)));
            Ok::<(), TilingError>(())
        })?;
        let energies = energies.into_inner().unwrap_or_else(|e| e.into_inner());
        stats.rows_ranked = energies.iter().filter(|e| e.seen()).count();
        stats
            .rank_changes
            .push(ranking::improve_rows(&mut digits, &energies, sweep as u64));
    }
    let ranks = RankTable::from_rows(digits.clone());

    // 3. Relaxation per sub-octave density, every context column from the
    // uniform table.
    let columns = CONTEXTS;
    let mut table: Vec<DVec2> = uniform.iter().flat_map(|&k| vec![k; columns]).collect();
    let mut relaxed = vec![false; n * columns];
    for it in 0..config.level_iterations {
        let sums = Mutex::new(vec![[0i64; 3]; n * columns]);
        jobs.par_iter().try_for_each(|&(p, level)| {
            let seed = job_seed(config.seed, 3, it, p, level);
            let mut shifts = SplitMix64::new(seed);
            let per_column = shifts_at(config, level);
            let windows: Vec<Window> = (0..levels * per_column)
                .map(|w| Window {
                    v: level_midpoint(w / per_column, levels),
                    shift: shifts.next_u64(),
                })
                .collect();
            let raster = config.raster.get(usize::from(level)).copied().unwrap_or(2);
            let c = relax_patch(
                &patches[p],
                level,
                &ranks,
                &table,
                columns,
                &windows,
                raster,
                seed,
            )?;
            accumulate(&mut sums.lock().unwrap_or_else(|e| e.into_inner()), &c);
            progress(
                Phase::SubOctave,
                job_units(config, level) * (levels * per_column) as u64,
            );
            Ok::<(), TilingError>(())
        })?;
        let before = table.clone();
        let sums: Vec<EntrySums> = sums.into_inner().unwrap_or_else(|e| e.into_inner());
        for (r, moved) in relaxed
            .iter_mut()
            .zip(update(&mut table, &sums, config.margin))
        {
            *r |= moved;
        }
        stats.level_motion.push(mean_motion(&before, &table));
    }

    let mut provenance = Provenance::default();
    let mut entries = Vec::with_capacity(n * (columns + 1));
    for index in 0..n {
        for k in 0..columns {
            let slot = index * columns + k;
            if relaxed[slot] {
                provenance.relaxed += 1;
            } else if met[index] {
                provenance.uniform += 1;
            } else {
                provenance.centroid += 1;
            }
            entries.push(quantise_position(table[slot]));
        }
        entries.push(quantise_position(uniform[index]));
    }
    Ok(GeneratedTables {
        positions: encode_positions(columns as u32, &entries, provenance),
        ranks: encode_ranks(&digits),
        provenance,
        stats,
    })
}

/// Mean distance between two tables' entries, over the entries that moved.
fn mean_motion(a: &[DVec2], b: &[DVec2]) -> f64 {
    let (sum, count) = a
        .iter()
        .zip(b)
        .map(|(x, y)| x.distance(*y))
        .filter(|&d| d > 0.0)
        .fold((0.0, 0usize), |(s, c), d| (s + d, c + 1));
    if count == 0 { 0.0 } else { sum / count as f64 }
}
