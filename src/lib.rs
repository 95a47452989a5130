//! # vitreous
//!
//! Reflection and refraction through glass in real time without ray tracing: for every vertex of
//! an object seen through a glass, a *virtual vertex* on the eye's line of sight (Mukai 2018).
//! This crate re-exports [`vitreous_core`] and holds the command-line tool's reports.
pub use vitreous_core as core;
pub use vitreous_render as render;

pub mod bench;
pub mod fidelity;
pub mod stability;
pub mod stats;
