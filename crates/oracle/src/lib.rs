//! An exact tracer for vitreous's tests that shares no code with vitreous.
//!
//! The solvers of `vitreous-core` are checked by tracing the eye ray they return forward through
//! the glass with exact Snell's law. When that check runs on the core's own intersections and
//! refraction (`glass::follow`), a wrong hit or normal is in the solver, the check and the
//! reference tracer at once. This crate is the second opinion: the solids' boundaries come from
//! parry3d's ray casts (the cylinder's by GJK) refined on each face's own equation
//! ([`solid`]), Snell's law and the Fresnel equations are written out from the textbook forms
//! ([`optics`]), rays are followed along a path or split into every branch ([`follow`](mod@follow)), and
//! meshes are ray cast by parry's BVH ([`mesh`]). Surfaces are numbered as the core numbers
//! them so that paths compare; [`convert`] reads the core's primitives and classes as data (their
//! fields, a class's events) and calls none of its geometry or optics.
#![warn(missing_docs)]

pub mod convert;
pub mod follow;
pub mod judge;
pub mod mesh;
pub mod optics;
pub mod solid;

pub use convert::{Extended, Oracle, walls, walls32};
pub use follow::{Branch, Followed, PlaneEvent, Step, Stop, branches, follow, follow_planes};
pub use judge::{Judged, Model, judge, judge_planes};
pub use mesh::{MeshHit, Meshes};
pub use optics::{Fresnel, Interaction};
pub use solid::{Crossing, Glass, Shape};
