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

pub mod analysis;
pub mod importance;
mod prefetch;
pub mod probe;
pub mod render;
pub mod sampler;
pub mod structure;
pub mod tables;
pub mod tiling;
