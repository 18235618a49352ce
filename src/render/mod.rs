//! The path tracer: TOML scenes, OBJ meshes, the obvhs BVH, materials, the
//! unidirectional integrator with MIS between BSDF and environment sampling,
//! and the film (linear EXR and tonemapped PNG output).
//!
//! Layout: [`scene`] parses and loads a scene file into [`geometry`] (OBJ
//! loading, transforms; [`wavefront`] reads OBJ and MTL files) and [`accel`] (the CWBVH); [`camera`] makes primary
//! rays; [`material`] holds the BSDF; [`integrator`] traces paths with an
//! environment sampler ([`environment`] builds the one a scene asks for, and
//! [`constant_env`] is the constant environment of furnace tests);
//! [`film`] writes images; [`meshgen`] generates spheres, planes and the
//! torus-knot mesh; [`rng`] derives per-sample random streams; [`triangle`] is the
//! watertight ray–triangle test and [`robust`] the error-bounded offset of
//! spawned ray origins.

pub mod accel;
mod bvh8;
pub mod camera;
pub mod constant_env;
pub mod environment;
pub mod film;
pub mod geometry;
pub mod integrator;
pub mod material;
pub mod meshgen;
pub mod rng;
pub mod robust;
pub mod scene;
pub mod triangle;
pub mod wavefront;

pub use constant_env::{ConstantEnvironment, ConstantSampling};
pub use film::Image;
pub use integrator::{RenderError, RenderSettings, RenderStats, Strategy, render};
pub use scene::{Environment, Scene, SceneError};
