//! The `independent` baseline: i.i.d. samples from a Walker/Vose alias table
//! over the importance map's finest HEALPix cells, each placed uniformly inside
//! its cell in face-local `(x, y)` (the HEALPix map is equal-area, so the
//! density is constant inside a cell): `pdf(ω) = P(cell(ω)) / Ω_cell`.
//!
//! **Zero luminance**: every cell gets the same probability, which is the
//! exactly uniform sphere (`pdf = 1/4π`).
//!
//! **Hemisphere**: `P(H)` is summed over the importance pyramid from the 12
//! base cells down: a cell whose bounding cap ([`cells::cell_radius_bound`])
//! lies wholly above the horizon adds its probability, one wholly below adds
//! nothing, and a straddling cell is split into its children; a straddling
//! cell at the finest depth counts with the fraction `½ + s/c` (clamped) of
//! a square of side `c = √Ω_cell` cut by a straight line at the centre's
//! distance `s` — the only approximation, confined to a band one cell wide. Samples are drawn on the sphere
//! and those below the horizon are dropped, with the draw plan and weights of
//! [`HemisphereDraw`], so the estimator is unbiased whatever the accuracy of
//! `P(H)`, which only enters the reported `pdf_h = pdf / P(H)`.

use crate::importance::{ImportanceMap, cells, face_xy_to_world, to_healpix};
use crate::probe::Probe;
use crate::sampler::memo::{self, MemoKey};
use crate::sampler::warp::HemisphereDraw;
use crate::sampler::{EnvSample, EnvSampler, Hemisphere, SampleError};
use glam::Vec3;
use rayon::prelude::*;
use std::sync::Arc;

/// Largest `n` per call.
pub const MAX_SAMPLES: usize = 1 << 26;

/// A Walker/Vose alias table over `n` outcomes.
///
/// `Debug` prints the number of outcomes, not the table.
#[derive(Clone)]
pub struct AliasTable {
    /// Probability of keeping the drawn bin (else take its alias).
    keep: Vec<f64>,
    alias: Vec<u32>,
}

impl std::fmt::Debug for AliasTable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("AliasTable")
            .field("outcomes", &self.alias.len())
            .finish_non_exhaustive()
    }
}

impl AliasTable {
    /// From non-negative weights with a positive finite sum (at most
    /// `u32::MAX` entries). Weights that sum to 0 give every outcome the
    /// same probability.
    pub fn new(weights: &[f64]) -> Self {
        let n = weights.len();
        let sum: f64 = weights.iter().sum();
        let mut scaled: Vec<f64> = weights.iter().map(|&w| w * n as f64 / sum).collect();
        let mut alias: Vec<u32> = (0..n as u32).collect();
        let mut small = Vec::new();
        let mut large = Vec::new();
        for (i, &s) in scaled.iter().enumerate() {
            if s < 1.0 {
                small.push(i as u32);
            } else {
                large.push(i as u32);
            }
        }
        while let (Some(&s), Some(&l)) = (small.last(), large.last()) {
            small.pop();
            alias[s as usize] = l;
            scaled[l as usize] = (scaled[l as usize] + scaled[s as usize]) - 1.0;
            if scaled[l as usize] < 1.0 {
                large.pop();
                small.push(l);
            }
        }
        // Leftovers are 1 up to rounding.
        for i in small.into_iter().chain(large) {
            scaled[i as usize] = 1.0;
        }
        Self {
            keep: scaled,
            alias,
        }
    }

    /// Number of outcomes.
    pub fn len(&self) -> usize {
        self.keep.len()
    }

    /// Whether there are no outcomes.
    pub fn is_empty(&self) -> bool {
        self.keep.is_empty()
    }

    /// An outcome from one 64-bit random word.
    ///
    /// # Panics
    /// If the table is empty (built from no weights): it has no outcome.
    #[inline]
    pub fn sample(&self, bits: u64) -> usize {
        let n = self.keep.len() as u64;
        // High 32 bits pick the bin (Lemire's multiply), low 32 the coin.
        let bin = (((bits >> 32) * n) >> 32) as usize;
        let coin = (bits & 0xFFFF_FFFF) as f64 * (1.0 / 4_294_967_296.0);
        if coin < self.keep[bin] {
            bin
        } else {
            self.alias[bin] as usize
        }
    }
}

/// The alias-table baseline over HEALPix cells.
///
/// `Debug` prints the name, the probe's size and the map's depth, not the
/// tables.
pub struct IndependentSampler {
    probe: Arc<Probe>,
    map: Arc<ImportanceMap>,
    alias: AliasTable,
    /// Probability of each finest cell (uniform if the probe is black).
    uniform: bool,
    total: f64,
    /// Cell centres (HEALPix frame, f32) at every depth, for the hemisphere descent.
    centres: Vec<Vec<[f32; 3]>>,
    /// `margins[d]`: sin of a depth-`d` cell's radius bound, widened for
    /// the f32 centres (∞ past a right angle), which the hemisphere descent
    /// compares each cell's centre against: a `sin` per visited cell when
    /// it was worked out there.
    margins: Vec<f64>,
    /// This sampler's entries in the per-thread memo of hemisphere
    /// probabilities, which `pdf` finds after a call in the same hemisphere
    /// (each costs a descent of the pyramid).
    memo: MemoKey,
}

/// The hemisphere descent's margin for a cell of depth `depth`: the sine of
/// its radius bound, widened by the f32 rounding of centre and normal; ∞
/// where the bound passes a right angle (no horizon clears the cell).
fn descent_margin(depth: u8) -> f64 {
    let r = cells::cell_radius_bound(depth) + 1e-6;
    if r < std::f64::consts::FRAC_PI_2 {
        r.sin()
    } else {
        f64::INFINITY
    }
}

impl IndependentSampler {
    /// Builds the alias table over `map`'s finest cells.
    pub fn new(probe: Arc<Probe>, map: Arc<ImportanceMap>) -> Self {
        let total = map.total();
        let uniform = !(total > 0.0 && total.is_finite());
        let finest = map.level(map.depth());
        let alias = if uniform {
            AliasTable::new(&vec![1.0; finest.len()])
        } else {
            AliasTable::new(finest)
        };
        let margins = (0..=map.depth()).map(descent_margin).collect();
        let centres = (0..=map.depth())
            .map(|d| {
                (0..cells::n_cells(d))
                    .into_par_iter()
                    .map(|i| cells::cell_center(d, i).as_vec3().to_array())
                    .collect()
            })
            .collect();
        Self {
            probe,
            map,
            alias,
            uniform,
            total,
            centres,
            margins,
            memo: MemoKey::new(),
        }
    }

    /// Probability of cell `index` at `depth`.
    fn probability(&self, depth: u8, index: u64) -> f64 {
        if self.uniform {
            1.0 / cells::n_cells(depth) as f64
        } else {
            self.map.energy(depth, index) / self.total
        }
    }

    fn sphere_pdf_of_cell(&self, cell: u64) -> f64 {
        let d = self.map.depth();
        self.probability(d, cell) / cells::cell_solid_angle(d)
    }

    /// `P(H)` by descent over the pyramid (see the module doc).
    pub fn hemisphere_probability(&self, hemisphere: Hemisphere) -> f64 {
        memo::normaliser(&self.memo, hemisphere.normal(), || {
            self.hemisphere_probability_uncached(hemisphere)
        })
    }

    /// [`IndependentSampler::hemisphere_probability`] worked out.
    fn hemisphere_probability_uncached(&self, hemisphere: Hemisphere) -> f64 {
        let n = to_healpix(hemisphere.normal()).as_vec3();
        let finest = self.map.depth();
        let side = cells::cell_solid_angle(finest).sqrt();
        let mut total = 0.0;
        let mut stack: Vec<(u8, u64)> = (0..12).rev().map(|i| (0u8, i)).collect();
        while let Some((d, i)) = stack.pop() {
            let p = self.probability(d, i);
            if p <= 0.0 {
                continue;
            }
            let s = n.dot(Vec3::from_array(self.centres[d as usize][i as usize])) as f64;
            let margin = self.margins[usize::from(d)];
            if s > margin {
                total += p;
            } else if s < -margin {
            } else if d == finest {
                // The part above the horizon of a cell of side c whose centre
                // is at signed distance s from it, for a straight horizon
                // across a square cell: ½ + s/c, clamped.
                total += p * (0.5 + s / side).clamp(0.0, 1.0);
            } else {
                for k in (0..4).rev() {
                    stack.push((d + 1, 4 * i + k));
                }
            }
        }
        total.clamp(0.0, 1.0)
    }

    /// A direction drawn from the table and the sphere pdf of its cell, and
    /// whether the point lay near the cell's edge
    /// ([`cells::near_cell_edge`], where its f32 direction may round into
    /// the next cell).
    fn draw(&self, rng: &mut dyn rand::Rng) -> (Vec3, f64, bool) {
        let depth = self.map.depth();
        let cell = self.alias.sample(rng.next_u64()) as u64;
        let (face, ix, iy) = cells::unnest(depth, cell);
        let side = (1u64 << depth) as f64;
        let inv = 1.0 / side;
        let bits = rng.next_u64();
        let a = (bits >> 40) as f64 * (1.0 / 16_777_216.0);
        let b = ((bits >> 16) & 0xFF_FFFF) as f64 * (1.0 / 16_777_216.0);
        let x = (ix as f64 + a.clamp(1e-7, 1.0 - 1e-7)) * inv;
        let y = (iy as f64 + b.clamp(1e-7, 1.0 - 1e-7)) * inv;
        (
            face_xy_to_world(face, x, y),
            self.sphere_pdf_of_cell(cell),
            cells::near_cell_edge(x, y, side),
        )
    }

    /// The sphere pdf of a sample placed near a cell edge: its f32
    /// direction's own, as `pdf` finds it, or `placed` should that be 0.
    /// Out of line: few points come here.
    #[cold]
    #[inline(never)]
    fn sphere_pdf_near_cell_edge(&self, direction: Vec3, placed: f64) -> f64 {
        let own = self
            .map
            .cell_of(direction)
            .map_or(0.0, |cell| self.sphere_pdf_of_cell(cell));
        if own > 0.0 { own } else { placed }
    }
}

impl std::fmt::Debug for IndependentSampler {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("IndependentSampler")
            .field("name", &self.name())
            .field("probe", &(self.probe.width(), self.probe.height()))
            .field("depth", &self.map.depth())
            .field("uniform", &self.uniform)
            .finish_non_exhaustive()
    }
}

impl EnvSampler for IndependentSampler {
    fn name(&self) -> &'static str {
        "independent"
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
        let p_h = hemisphere.map(|h| self.hemisphere_probability(h));
        let plan = HemisphereDraw::plan(n, p_h);
        SampleError::reserve(out, n, n)?;
        for _ in 0..plan.draws {
            let (dir, placed, near_edge) = self.draw(rng);
            if hemisphere.is_some_and(|h| !h.contains(dir)) {
                continue;
            }
            // The reported pdf is always `pdf(direction)` (MIS pairs the
            // two); the weight stays the drawn cell's, as its estimator needs.
            let pdf = if near_edge {
                self.sphere_pdf_near_cell_edge(dir, placed)
            } else {
                placed
            };
            out.push(EnvSample {
                direction: dir,
                pdf: (pdf / plan.probability) as f32,
                weight: (1.0 / (plan.draws as f64 * placed)) as f32,
                radiance: self.probe.eval(dir),
            });
        }
        Ok(())
    }

    fn pdf(&self, direction: Vec3, hemisphere: Option<Hemisphere>) -> f32 {
        // Not a direction: no cell.
        let Some(cell) = self.map.cell_of(direction) else {
            return 0.0;
        };
        let pdf = self.sphere_pdf_of_cell(cell);
        match hemisphere {
            None => pdf as f32,
            Some(h) if h.contains(direction) => {
                let p = self.hemisphere_probability(h);
                if p > 0.0 { (pdf / p) as f32 } else { 0.0 }
            }
            Some(_) => 0.0,
        }
    }

    fn eval(&self, direction: Vec3) -> Vec3 {
        self.probe.eval(direction)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `Debug` is one short line, not the table (22 MB for a probe's map).
    #[test]
    fn debug_prints_the_size_not_the_table() {
        let text = format!("{:?}", AliasTable::new(&vec![1.0; 100_000]));
        assert_eq!(text, "AliasTable { outcomes: 100000, .. }");
    }

    #[test]
    fn alias_table_reproduces_weights() {
        let w = [1.0, 0.0, 2.0, 5.0, 0.5];
        let t = AliasTable::new(&w);
        let mut counts = [0usize; 5];
        let n = 200_000u64;
        let mut rng = <rand_pcg::Pcg64 as rand::SeedableRng>::seed_from_u64(7);
        for _ in 0..n {
            counts[t.sample(rand::Rng::next_u64(&mut rng))] += 1;
        }
        let sum: f64 = w.iter().sum();
        assert_eq!(counts[1], 0);
        for i in 0..5 {
            let want = w[i] / sum;
            let got = counts[i] as f64 / n as f64;
            assert!((got - want).abs() < 0.01, "bin {i}: {got} vs {want}");
        }
    }
}
