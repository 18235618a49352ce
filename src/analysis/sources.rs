//! Where analysed point sets come from: the [`PointSetSource`] trait (one
//! realisation of `N` points in the unit square per seed), the baselines —
//! white noise, stratified jitter, Owen-scrambled Sobol, Lloyd-relaxed — an
//! adapter for any closure ([`FnSource`]), and [`SourceKind`], the names the
//! command line accepts. The polyomino source (planar ADAPTIVESAMP) is not
//! written yet and reports so.

use super::ccvt::{CcvtParams, ccvt};
use super::lloyd::{LloydParams, lloyd_relax};
use super::{AnalysisError, Point2};
use crate::sampler::polyomino::Placement;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;

/// A generator of point sets in `[0, 1)²` for the analysis.
pub trait PointSetSource: Sync {
    /// A short lowercase name, used in file names and tables.
    fn name(&self) -> &str;

    /// One realisation of `n` points, fully determined by `seed`.
    fn generate(&self, n: usize, seed: u64) -> Result<Vec<Point2>, AnalysisError>;

    /// Whether this source can make sets of `n` points, without making one
    /// ([`Self::generate`] refuses the same): for a caller that runs
    /// several sources and should fail before the first, not at the
    /// third after minutes of work.
    fn check(&self, n: usize) -> Result<(), AnalysisError> {
        let _ = n;
        Ok(())
    }
}

/// The seed of realisation `index` of a run with base seed `base`
/// (SplitMix64 of both, so neighbouring indices give unrelated streams).
pub fn realisation_seed(base: u64, index: usize) -> u64 {
    splitmix64(base ^ splitmix64(index as u64 ^ 0x0005_EED0_FA11_5E75))
}

fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Independent uniform points (PCG64).
#[derive(Clone, Copy, Debug, Default)]
pub struct WhiteNoise;

impl PointSetSource for WhiteNoise {
    fn name(&self) -> &str {
        "white"
    }

    fn generate(&self, n: usize, seed: u64) -> Result<Vec<Point2>, AnalysisError> {
        let mut rng = Pcg64::seed_from_u64(seed);
        Ok((0..n).map(|_| [rng.random(), rng.random()]).collect())
    }
}

/// One uniform point in each cell of a `√N × √N` grid; `N` must be a square.
#[derive(Clone, Copy, Debug, Default)]
pub struct StratifiedJitter;

impl PointSetSource for StratifiedJitter {
    fn name(&self) -> &str {
        "jitter"
    }

    fn check(&self, n: usize) -> Result<(), AnalysisError> {
        let k = n.isqrt();
        if k * k != n {
            return Err(AnalysisError::InvalidParameter {
                name: "n",
                value: n.to_string(),
                reason: "stratified jitter needs a square number of points",
            });
        }
        Ok(())
    }

    fn generate(&self, n: usize, seed: u64) -> Result<Vec<Point2>, AnalysisError> {
        self.check(n)?;
        let k = n.isqrt();
        let mut rng = Pcg64::seed_from_u64(seed);
        let cell = 1.0 / k as f64;
        let mut points = Vec::with_capacity(n);
        for row in 0..k {
            for col in 0..k {
                let x: f64 = (col as f64 + rng.random::<f64>()) * cell;
                let y: f64 = (row as f64 + rng.random::<f64>()) * cell;
                // (k−1 + u)/k can round to 1.0; keep the half-open square.
                points.push([x.min(1.0 - f64::EPSILON), y.min(1.0 - f64::EPSILON)]);
            }
        }
        Ok(points)
    }
}

/// The first `N` points of the 2-D Sobol sequence, Owen-scrambled
/// (`sobol_burley`, dimensions 0 and 1) with a per-realisation seed.
#[derive(Clone, Copy, Debug, Default)]
pub struct OwenSobol;

impl PointSetSource for OwenSobol {
    fn name(&self) -> &str {
        "sobol"
    }

    fn check(&self, n: usize) -> Result<(), AnalysisError> {
        // sobol_burley::sample reads only the top 16 index bits: past 2^16
        // points it silently stops being a Sobol sequence.
        if n > 1 << 16 {
            return Err(AnalysisError::InvalidParameter {
                name: "n",
                value: n.to_string(),
                reason: "the Sobol source supports at most 2^16 points \
                         (see analysis::zoneplate::OwenSobol2d for more)",
            });
        }
        Ok(())
    }

    fn generate(&self, n: usize, seed: u64) -> Result<Vec<Point2>, AnalysisError> {
        self.check(n)?;
        let count = n as u32;
        let scramble = (seed ^ (seed >> 32)) as u32;
        Ok((0..count)
            .map(|i| {
                [
                    sobol_burley::sample(i, 0, scramble) as f64,
                    sobol_burley::sample(i, 1, scramble) as f64,
                ]
            })
            .collect())
    }
}

/// White noise relaxed by toroidal Lloyd iterations ([`lloyd_relax`]).
///
/// Lloyd removes density fluctuations diffusively, so the longest wavelengths
/// of the white-noise start decay slowly: after 50 iterations at `N = 1024`
/// the lowest annulus (`|f| = 1`) still holds about half the white-noise power,
/// while `|f| ≥ 3` is near 0. That is Lloyd's behaviour, not an artefact: a
/// jittered start removes it but imprints the square grid (a four-fold
/// anisotropic spectrum with peaks near 6), so it is not used.
#[derive(Clone, Copy, Debug, Default)]
pub struct LloydRelaxed {
    /// Iterations and raster resolution.
    pub params: LloydParams,
}

impl PointSetSource for LloydRelaxed {
    fn name(&self) -> &str {
        "lloyd"
    }

    fn check(&self, n: usize) -> Result<(), AnalysisError> {
        super::lloyd::check_lloyd(n, self.params)
    }

    fn generate(&self, n: usize, seed: u64) -> Result<Vec<Point2>, AnalysisError> {
        self.check(n)?;
        let mut points = WhiteNoise.generate(n, seed)?;
        lloyd_relax(&mut points, self.params)?;
        Ok(points)
    }
}

/// A capacity-constrained Voronoi tessellation of white-noise sites
/// ([`ccvt`], Balzer et al. 2009): the best-quality blue-noise reference.
#[derive(Clone, Copy, Debug, Default)]
pub struct CcvtRelaxed {
    /// Capacity and iteration bound.
    pub params: CcvtParams,
}

impl PointSetSource for CcvtRelaxed {
    fn name(&self) -> &str {
        "ccvt"
    }

    fn check(&self, n: usize) -> Result<(), AnalysisError> {
        super::ccvt::check_ccvt(n, self.params)
    }

    fn generate(&self, n: usize, seed: u64) -> Result<Vec<Point2>, AnalysisError> {
        Ok(ccvt(n, seed, self.params)?.sites)
    }
}

/// Any closure `(n, seed) → points` as a source, e.g. the polyomino sampler
/// once it exists.
pub struct FnSource<F> {
    name: String,
    generate: F,
}

impl<F> FnSource<F>
where
    F: Fn(usize, u64) -> Result<Vec<Point2>, AnalysisError> + Sync,
{
    /// A source called `name` that runs `generate`.
    pub fn new(name: impl Into<String>, generate: F) -> Self {
        Self {
            name: name.into(),
            generate,
        }
    }
}

impl<F> PointSetSource for FnSource<F>
where
    F: Fn(usize, u64) -> Result<Vec<Point2>, AnalysisError> + Sync,
{
    fn name(&self) -> &str {
        &self.name
    }

    fn generate(&self, n: usize, seed: u64) -> Result<Vec<Point2>, AnalysisError> {
        (self.generate)(n, seed)
    }
}

/// The point-set sources known by name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SourceKind {
    /// [`WhiteNoise`].
    White,
    /// [`StratifiedJitter`].
    Jitter,
    /// [`OwenSobol`].
    Sobol,
    /// [`LloydRelaxed`].
    Lloyd,
    /// [`CcvtRelaxed`].
    Ccvt,
    /// The planar polyomino sampler at the tabulated positions
    /// ([`PolyominoPlanar`], the paper's method).
    Polyomino,
    /// The planar polyomino sampler with each point drawn at random inside
    /// its pentomino (the unbiased density placement).
    PolyominoDensity,
}

impl SourceKind {
    /// The sources that can be generated today, in table order.
    pub const AVAILABLE: [SourceKind; 7] = [
        SourceKind::Polyomino,
        SourceKind::PolyominoDensity,
        SourceKind::White,
        SourceKind::Jitter,
        SourceKind::Sobol,
        SourceKind::Lloyd,
        SourceKind::Ccvt,
    ];

    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            SourceKind::White => "white",
            SourceKind::Jitter => "jitter",
            SourceKind::Sobol => "sobol",
            SourceKind::Lloyd => "lloyd",
            SourceKind::Ccvt => "ccvt",
            SourceKind::Polyomino => "polyomino",
            SourceKind::PolyominoDensity => "polyomino-density",
        }
    }

    /// The source.
    pub fn source(
        self,
        lloyd: LloydParams,
        ccvt: CcvtParams,
    ) -> Result<Box<dyn PointSetSource>, AnalysisError> {
        Ok(match self {
            SourceKind::White => Box::new(WhiteNoise),
            SourceKind::Jitter => Box::new(StratifiedJitter),
            SourceKind::Sobol => Box::new(OwenSobol),
            SourceKind::Lloyd => Box::new(LloydRelaxed { params: lloyd }),
            SourceKind::Ccvt => Box::new(CcvtRelaxed { params: ccvt }),
            SourceKind::Polyomino => Box::new(PolyominoPlanar::new(Placement::Tabulated)?),
            SourceKind::PolyominoDensity => Box::new(PolyominoPlanar::new(Placement::Density)?),
        })
    }
}

/// The polyomino sampler's ADAPTIVESAMP over one face with uniform
/// importance: a random seed patch under a random symmetry of the square,
/// thresholds shifted at random, each point placed as `placement` says: at
/// the optimised table position of the paper's §3, or uniformly inside its
/// accepted pentomino. About `n` points per realisation.
pub struct PolyominoPlanar {
    sampler: crate::sampler::polyomino::PlanarSampler,
    name: &'static str,
}

impl PolyominoPlanar {
    /// Builds the uniform planar sampler.
    pub fn new(placement: Placement) -> Result<Self, AnalysisError> {
        use crate::sampler::polyomino::{PlanarSampler, PolyominoOptions};
        // A one-pixel image of constant importance: uniform over the square.
        let options = PolyominoOptions::new().placement(placement);
        let sampler = PlanarSampler::new(&[1.0], 1, 1, options).map_err(|_| {
            AnalysisError::SourceNotAvailable {
                source_name: "polyomino",
                reason: "could not build the uniform planar sampler",
            }
        })?;
        Ok(Self {
            sampler,
            name: match placement {
                Placement::Tabulated => "polyomino",
                Placement::Density => "polyomino-density",
                Placement::Hybrid => "polyomino-hybrid",
                Placement::TabulatedUniform => "polyomino-tabulated-uniform",
            },
        })
    }
}

impl PointSetSource for PolyominoPlanar {
    fn name(&self) -> &str {
        self.name
    }

    fn generate(&self, n: usize, seed: u64) -> Result<Vec<Point2>, AnalysisError> {
        let mut rng = Pcg64::seed_from_u64(seed);
        let mut out = Vec::new();
        self.sampler.sample(n, &mut rng, &mut out).map_err(|_| {
            AnalysisError::InvalidParameter {
                name: "n",
                value: n.to_string(),
                reason: "more points than the polyomino sampler serves in one call",
            }
        })?;
        Ok(out
            .iter()
            .map(|p| [p.x.min(1.0 - 1e-12), p.y.min(1.0 - 1e-12)])
            .collect())
    }
}

impl std::str::FromStr for SourceKind {
    type Err = AnalysisError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        [
            SourceKind::White,
            SourceKind::Jitter,
            SourceKind::Sobol,
            SourceKind::Lloyd,
            SourceKind::Ccvt,
            SourceKind::Polyomino,
            SourceKind::PolyominoDensity,
        ]
        .into_iter()
        .find(|k| k.name() == s)
        .ok_or_else(|| AnalysisError::UnknownSource(s.to_owned()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sobol_refuses_more_points_than_sobol_burley_indexes() {
        assert!(OwenSobol.generate(1 << 16, 1).is_ok());
        assert!(matches!(
            OwenSobol.generate((1 << 16) + 1, 1),
            Err(AnalysisError::InvalidParameter { name: "n", .. })
        ));
    }

    #[test]
    fn sources_are_deterministic_and_inside_the_square() {
        for kind in SourceKind::AVAILABLE {
            let source = kind
                .source(
                    LloydParams {
                        iterations: 2,
                        pixels_per_point: 16,
                    },
                    CcvtParams {
                        capacity: 16,
                        max_iterations: 3,
                    },
                )
                .unwrap();
            let a = source.generate(64, 11).unwrap();
            let b = source.generate(64, 11).unwrap();
            let c = source.generate(64, 12).unwrap();
            assert_eq!(a.len(), 64);
            assert_eq!(a, b, "{}", source.name());
            assert_ne!(a, c, "{}", source.name());
            assert!(
                a.iter()
                    .all(|p| (0.0..1.0).contains(&p[0]) && (0.0..1.0).contains(&p[1]))
            );
        }
    }

    #[test]
    fn jitter_puts_one_point_per_stratum() {
        let points = StratifiedJitter.generate(49, 5).unwrap();
        let mut seen = [false; 49];
        for p in points {
            let cell = (p[1] * 7.0) as usize * 7 + (p[0] * 7.0) as usize;
            assert!(!seen[cell]);
            seen[cell] = true;
        }
        assert!(StratifiedJitter.generate(50, 5).is_err());
    }

    #[test]
    fn polyomino_source_parses_and_generates_inside_the_square() {
        let kind: SourceKind = "polyomino".parse().unwrap();
        let source = kind
            .source(LloydParams::default(), CcvtParams::default())
            .unwrap();
        assert_eq!(source.name(), "polyomino");
        let points = source.generate(300, 9).unwrap();
        assert!(points.len() > 200 && points.len() < 400, "{}", points.len());
        assert!(
            points
                .iter()
                .all(|p| (0.0..1.0).contains(&p[0]) && (0.0..1.0).contains(&p[1]))
        );
        assert_eq!(points, source.generate(300, 9).unwrap());
        assert!("blue".parse::<SourceKind>().is_err());
    }
}
