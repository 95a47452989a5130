//! # vitreous
//!
//! Reflection and refraction through glass in real time without ray tracing: for every vertex of
//! an object seen through a glass, a *virtual vertex* on the eye's line of sight (Mukai 2018).
//! This crate re-exports [`vitreous_core`] (as `core`) and [`vitreous_render`] (as `render`), and
//! holds the command-line tool's benchmarks and reports.
//!
//! ```
//! use vitreous::core::{Slab, SolveOptions, Vec3};
//!
//! // Where a point 3 cm under the top of a 1 cm plate appears to an eye 30 cm above it: raised,
//! // on the eye's straight line of sight.
//! let slab = Slab::new(Vec3::ZERO, Vec3::Z, 1.0, 1.5, 1.0).unwrap();
//! let sol = slab.refraction(Vec3::new(0.0, 0.0, 30.0), Vec3::new(12.0, 5.0, -3.0), &SolveOptions::default());
//! assert!(sol.is_solved() && sol.virtual_vertex.z > -3.0);
//! // The built-in scenes, for the renderer and the tracer.
//! assert!(vitreous::render::assets::builtin("cube-graphics").is_ok());
//! ```
#![warn(missing_docs)]
pub use vitreous_core as core;
pub use vitreous_render as render;

pub mod bench;
pub mod fidelity;
pub mod stability;
pub use vitreous_render::stats;
