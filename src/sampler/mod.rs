//! Environment samplers: the one trait every sampler implements
//! ([`EnvSampler`]), and its implementations — the polyomino sampler
//! (ADAPTIVESAMP over the sphere) and the baselines (independent alias table,
//! stratified jitter, Owen-scrambled Sobol) — all derived from the same probe
//! and importance map so that a comparison differs only in where directions go.

pub mod build;
pub mod independent;
pub mod jitter;
mod memo;
pub mod polyomino;
pub mod sobol;
pub mod warp;

pub use crate::probe::is_direction;
use glam::Vec3;

/// The shading hemisphere a sampler is restricted to, given by a unit normal in
/// the world frame (+Y up).
///
/// Built by [`Hemisphere::new`], which refuses zero, denormal and non-finite
/// normals, so a `Hemisphere` in hand is always valid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hemisphere {
    normal: Vec3,
}

impl Hemisphere {
    /// A hemisphere around `normal`, normalised. Fails on a zero, denormal or
    /// non-finite normal.
    pub fn new(normal: Vec3) -> Result<Self, SampleError> {
        // Scale by the largest component first, so that finite normals whose
        // squared length would under- or overflow f32 still normalise.
        let largest = normal.abs().max_element();
        if !normal.is_finite() || !largest.is_normal() {
            return Err(SampleError::InvalidNormal(normal));
        }
        let unit = (normal / largest).normalize();
        if !unit.is_finite() {
            return Err(SampleError::InvalidNormal(normal));
        }
        Ok(Self { normal: unit })
    }

    /// The unit normal.
    pub fn normal(self) -> Vec3 {
        self.normal
    }

    /// Whether `direction` (of any length) lies strictly above the
    /// horizon. Never for a direction with a NaN or infinite component,
    /// whose dot product with the normal may still be positive (`(∞, 0, 0)`
    /// with normal `+X`), nor for zero. (Scaled into range first: the dot
    /// product of subnormal components rounds to 0.)
    pub fn contains(self, direction: Vec3) -> bool {
        direction.is_finite()
            && self
                .normal
                .dot(crate::probe::convention::in_unit_range(direction))
                > 0.0
    }
}

/// One direction drawn by an environment sampler.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnvSample {
    /// Unit direction in the world frame (+Y up), from the shading point
    /// towards the environment.
    pub direction: Vec3,
    /// The density of one sample per steradian: the sampler's expected sample
    /// density divided by the requested count `n`. It integrates to 1 over the
    /// sampled domain (the sphere, or the hemisphere when restricted), it is
    /// [`EnvSampler::pdf`] of `direction`, and it is what MIS weights use.
    ///
    /// One exception: the polyomino sampler's tabulated placements
    /// (`polyomino-tabulated`, and `polyomino-hybrid` where it uses the
    /// table) put a point at a fixed position inside its pentomino, one of
    /// finitely many layouts per face, so even averaged over the
    /// randomisation their density is not the importance's: it is lumpy at
    /// the pieces' scale, with holes at the face vertices and the poles
    /// (README measures the bias); `pdf` is the importance density there,
    /// and `weight` is not `1 / (n · pdf)`.
    pub pdf: f32,
    /// Estimator weight: `Σ weight · f(direction)` over one call estimates
    /// `∫ f dω` over the sampled domain. For an i.i.d. sampler it is
    /// `1 / (n · pdf)`; a stratified one may differ, so use it as given.
    pub weight: f32,
    /// The probe's radiance in `direction` (rotation and scale applied).
    pub radiance: Vec3,
}

/// Why a sampling call could not be served.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SampleError {
    /// The hemisphere normal was zero, denormal or not finite.
    #[error("hemisphere normal {0} is zero, denormal or not finite")]
    InvalidNormal(Vec3),
    /// The requested count is larger than the sampler supports.
    #[error("sample count {requested} exceeds the maximum {max}")]
    TooManySamples { requested: usize, max: usize },
    /// A base face index past 11 (HEALPix has 12 base faces).
    #[error("base face {0} does not exist (HEALPix faces are 0 to 11)")]
    InvalidFace(u8),
    /// The output buffer could not grow to hold the requested samples:
    /// `requested` is the call's count, `bytes` the size of the allocation
    /// that failed (a part of the call's, where it is split by face).
    #[error("no memory for {requested} samples: an allocation of {bytes} bytes failed")]
    OutOfMemory { requested: usize, bytes: usize },
}

impl SampleError {
    /// Refuses a request for more than `max` samples in one call.
    pub fn check_count(requested: usize, max: usize) -> Result<(), SampleError> {
        if requested > max {
            Err(SampleError::TooManySamples { requested, max })
        } else {
            Ok(())
        }
    }

    /// Makes room in `out` for `additional` more samples of the `requested`,
    /// or says there is no memory for them, where `Vec::reserve` would
    /// abort the process.
    pub fn reserve<T>(
        out: &mut Vec<T>,
        additional: usize,
        requested: usize,
    ) -> Result<(), SampleError> {
        out.try_reserve(additional)
            .map_err(|_| SampleError::OutOfMemory {
                requested,
                bytes: additional.saturating_mul(std::mem::size_of::<T>()),
            })
    }
}

/// The interface every environment sampler offers to the integrator, the
/// comparison runs and library users. `Debug` is required so that a boxed
/// sampler can be printed (a short line, not its tables).
pub trait EnvSampler: Send + Sync + std::fmt::Debug {
    /// A short lowercase name of this sampler and its configuration:
    /// `independent`, `jitter`, `sobol`, or a polyomino variant such as
    /// `polyomino-systematic` (what the command line's `polyomino` builds)
    /// or `polyomino-density`. The names the command line accepts are
    /// [`build::SAMPLER_NAMES`].
    fn name(&self) -> &'static str;

    /// Draws about `n` directions into `out` (cleared first), restricted to
    /// `hemisphere` when given. Randomisation comes from `rng` only, so the same
    /// RNG state gives the same samples.
    ///
    /// Each sampler has a largest `n` per call (2^28 for polyomino, 2^26 for
    /// the baselines, 2^20 for the renderer's constant environment); past it the call is [`SampleError::TooManySamples`],
    /// which names the limit. The polyomino sampler runs a call of 4096 to
    /// 2^22 samples as tasks on rayon's current pool (see
    /// [`polyomino::SPLIT_BY_FACE_MIN`]) and waits for them, so such a call
    /// must not be made while holding a lock that another rayon task waits
    /// on.
    fn sample(
        &self,
        n: usize,
        hemisphere: Option<Hemisphere>,
        rng: &mut dyn rand::Rng,
        out: &mut Vec<EnvSample>,
    ) -> Result<(), SampleError>;

    /// The density of one sample at `direction` (per steradian), as in
    /// [`EnvSample::pdf`]; 0 below the horizon of `hemisphere`.
    ///
    /// `direction` need not be unit length: any finite, non-zero vector is
    /// the direction of its normalisation. One that is not a direction
    /// ([`is_direction`] false: a NaN or infinite component, or zero) has
    /// density 0 — no sampler ever draws it — in every sampler, with or
    /// without a hemisphere, so that an integrator's MIS weight for it is 0
    /// rather than a sampler-dependent number.
    fn pdf(&self, direction: Vec3, hemisphere: Option<Hemisphere>) -> f32;

    /// The probe's radiance in `direction` (of any length, as for
    /// [`EnvSampler::pdf`]); black for a direction that is not one
    /// ([`is_direction`] false), not the radiance of some fallback pixel.
    fn eval(&self, direction: Vec3) -> Vec3;

    /// Builds ahead of time, on all of rayon's threads, the tables that the
    /// first calls would otherwise build one at a time (over the sphere, and
    /// in hemispheres when `hemispheres` is set). Optional and idempotent: a
    /// sampler builds whatever it lacks when first called, serially, since a
    /// rayon join inside a lazily initialised table can deadlock when the
    /// calls themselves run in rayon tasks. Call it before the parallel loop
    /// that shares the sampler, as the renderer does; a call that races with
    /// sampling is safe, but may build a table twice.
    fn prepare(&self, hemispheres: bool) {
        let _ = hemispheres;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A call split by face reserves a part of its samples at a time: the
    /// error must not read as if the whole request took `bytes`.
    #[test]
    fn out_of_memory_names_the_failed_allocation_apart_from_the_request() {
        let mut out: Vec<EnvSample> = Vec::new();
        let additional = usize::MAX / 2;
        let err = SampleError::reserve(&mut out, additional, 1000).unwrap_err();
        let bytes = additional.saturating_mul(std::mem::size_of::<EnvSample>());
        assert_eq!(
            err,
            SampleError::OutOfMemory {
                requested: 1000,
                bytes
            }
        );
        assert_eq!(
            err.to_string(),
            format!("no memory for 1000 samples: an allocation of {bytes} bytes failed")
        );
        assert!(out.is_empty());
    }

    #[test]
    fn hemisphere_refuses_degenerate_normals() {
        assert!(Hemisphere::new(Vec3::ZERO).is_err());
        assert!(Hemisphere::new(Vec3::splat(f32::NAN)).is_err());
        assert!(Hemisphere::new(Vec3::new(1e-40, 0.0, 0.0)).is_err());
        assert!(Hemisphere::new(Vec3::new(f32::INFINITY, 0.0, 0.0)).is_err());
        // Finite normals whose squared length leaves the f32 range are valid.
        let big = Hemisphere::new(Vec3::new(1e30, 0.0, 0.0)).unwrap();
        assert_eq!(big.normal(), Vec3::X);
        let small = Hemisphere::new(Vec3::new(0.0, 1e-25, 0.0)).unwrap();
        assert_eq!(small.normal(), Vec3::Y);
        assert!(Hemisphere::new(Vec3::splat(f32::MAX)).is_ok());
        let h = Hemisphere::new(Vec3::new(0.0, 3.0, 0.0)).unwrap();
        assert_eq!(h.normal(), Vec3::Y);
        assert!(h.contains(Vec3::new(0.1, 0.5, 0.0)));
        assert!(!h.contains(Vec3::new(0.1, -0.5, 0.0)));
    }
}
