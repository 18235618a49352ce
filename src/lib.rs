//! # polyomino
//!
//! Blue-noise importance sampling of HDR environment maps with the 2²-rep
//! P-pentomino tiling of Ostromoukhov's "Sampling with Polyominoes"
//! (SIGGRAPH 2007), laid on the sphere through the HEALPix equal-area
//! projection (the `healpix` crate of this workspace), plus a small CPU path
//! tracer that shows the difference on real images.
//!
//! Data flows one way through the modules:
//! [`probe`] → [`importance`] → [`sampler`] → [`render`] (integrator, film) → [`analysis`].
//! The tiling side ([`tiling`], [`structure`], [`tables`]) is pure, exact,
//! integer geometry that the polyomino sampler reads.
//!
//! # Sampling a light probe
//!
//! Load a lat-long probe, build the sampler the command line calls
//! `polyomino`, and draw directions over the hemisphere of an upward
//! surface; every sample carries its pdf (for MIS), its estimator weight and
//! the probe's radiance. (`examples/sample_probe.rs` is the same, printed.)
//!
//! ```
//! use glam::Vec3;
//! use polyomino::probe::{Probe, ProbeOptions, luminance};
//! use polyomino::sampler::{Hemisphere, build::build};
//! use rand::SeedableRng;
//! use std::sync::Arc;
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/probes/courtyard.exr");
//! let probe = Arc::new(Probe::load(path, ProbeOptions::new())?);
//! let sampler = build("polyomino", probe)?;
//!
//! let up = Hemisphere::new(Vec3::Y)?;
//! let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(7);
//! let mut samples = Vec::new();
//! sampler.sample(16, Some(up), &mut rng, &mut samples)?;
//! // About 16: points that land below the horizon are dropped.
//! assert!((1..=32).contains(&samples.len()));
//!
//! // Σ weight · f estimates ∫ f dω over the hemisphere: here the irradiance
//! // of the upward surface, ∫ L cos θ dω.
//! let irradiance: f32 = samples
//!     .iter()
//!     .map(|s| s.weight * luminance(s.radiance) * s.direction.y)
//!     .sum();
//! assert!(irradiance.is_finite() && irradiance > 0.0);
//!
//! // The pdf answers for any direction, e.g. a BSDF-sampled one; it is 0
//! // below the horizon.
//! assert!(sampler.pdf(Vec3::new(0.2, 0.9, 0.1).normalize(), Some(up)) > 0.0);
//! assert_eq!(sampler.pdf(-Vec3::Y, Some(up)), 0.0);
//! # Ok(())
//! # }
//! ```

pub mod analysis;
pub mod huge_pages;
pub mod importance;
mod prefetch;
pub mod probe;
pub mod render;
pub mod sampler;
pub mod structure;
pub mod tables;
pub mod tiling;

pub use huge_pages::HugePages;

/// The `glam` and `rand` this crate's signatures use (`Vec3` directions,
/// `&mut dyn rand::Rng`), re-exported so that a user on other versions of
/// either can name the ones it expects: `polyomino::glam::Vec3`.
pub use glam;
pub use rand;
