//! # vitreous-core: virtual vertices for reflection and refraction through glass
//!
//! For a vertex `M` of an object seen through (or in) a piece of glass, the *virtual vertex* `V` is a
//! point on the eye's straight line of sight along which `M` is actually seen after the glass has
//! reflected and refracted the light (Mukai 2018, "Analytical Method for Reflection and
//! Refraction"). Rasterising the displaced mesh with no reflection or refraction at all shows what a
//! ray tracer would show.
//!
//! A light path is an ordered list of [events](f64::path::Event) on planes: refract into the medium
//! beyond a plane, or reflect on it. Reflections are *unfolded* by mirroring the rest of the path
//! across the reflecting plane (the chapter's Eqs. 8, 18, 24, 26); what remains is a straight chain of
//! refractions. A chain of parallel planes is solved by the generalised slab equation (Eq. 6,
//! [`f64::stack`]), a chain of non-parallel planes by Fermat's principle ([`f64::chain`]).
//!
//! The [`f64`](mod@crate::f64) module is the reference; [`f32`](mod@crate::f32) is its twin, generated from the same source files
//! (`src/template/`), for parity with the GPU. The f64 items are re-exported at the crate root.
//!
//! Glass primitives ([`Cuboid`], [`Cylinder`], [`Sphere`]) list the path classes an eye can see
//! ([`ClassSet`], with the pruned ones and why), solve a point's virtual vertex per class, and
//! classify an eye ray exactly into all its branches ([`f64::glass::classify`]), which makes the
//! region boundaries of the chapter's figures exact.
//!
//! A point under a glass plate, where the eye sees it, checked against physics by tracing the
//! returned eye ray forward with exact Snell's law:
//!
//! ```
//! use vitreous_core::{Slab, SolveOptions, Vec3, trace};
//!
//! // A 1 cm plate of crown glass (n = 1.5) in air, its top face at z = 0; the eye 30 cm above.
//! let slab = Slab::new(Vec3::ZERO, Vec3::Z, 1.0, 1.5, 1.0).unwrap();
//! let (eye, point) = (Vec3::new(0.0, 0.0, 30.0), Vec3::new(12.0, 5.0, -3.0));
//! let sol = slab.refraction(eye, point, &SolveOptions::default());
//! assert!(sol.is_solved());
//! // The virtual vertex is on the eye's straight line of sight.
//! let v = sol.virtual_vertex - eye;
//! assert!(v.normalize().dot(sol.direction) > 1.0 - 1e-12);
//! // That ray, refracted through the plate, meets the point.
//! let path = slab.transmission_path(eye).unwrap();
//! let traced = trace(&path, eye, sol.direction, Default::default()).unwrap();
//! assert!(traced.relative_miss(point, eye) < 1e-12);
//! ```
//!
//! For many points, derivatives and cameras: [`f64::Path::solve_many`] and
//! [`f64::Slab::refraction_many`] solve many points from one eye; [`f64::Path::jacobian`] and
//! [`f64::Slab::refraction_jacobian`] differentiate the answer (implicitly, through the stack
//! equation); every [`f64::Solution`] has a `condition` estimate and a `fragile` flag; a
//! [`f64::FlatPort`] is a pinhole camera behind a flat port, projecting with the pixel's Jacobian:
//!
//! ```
//! use vitreous_core::{FlatPort, Pinhole, SolveOptions, Vec3};
//!
//! let pinhole = Pinhole { fx: 800.0, fy: 800.0, cx: 640.0, cy: 480.0 };
//! // 50 mm to the port, 12 mm of acrylic; air, acrylic, sea water.
//! let port = FlatPort::new(pinhole, Vec3::Z, 0.05, 0.012, [1.0, 1.49, 1.34]).unwrap();
//! let point = Vec3::new(0.3, -0.2, 2.0);
//! let seen = port.project(point, &SolveOptions::default()).unwrap();
//! // The pixel's ray in the water passes through the point.
//! assert!(port.unproject(seen.pixel).unwrap().distance(point) < 1e-12);
//! // d(pixel.x)/d(point.x): the focal length over the depth, magnified by the water.
//! assert!(seen.by_point[0].x > 800.0 / 2.0);
//! ```
//!
//! `no_std`: build with `--no-default-features --features libm`. Every float function goes through
//! one shim per precision, which calls `std` or `libm`.
#![cfg_attr(not(feature = "std"), no_std)]
#![warn(missing_docs)]
#![forbid(unsafe_code)]
// `!(x > 0.0)` is deliberate throughout: it is true for NaN, which must be refused with the rest.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

#[cfg(not(any(feature = "std", feature = "libm")))]
compile_error!(
    "vitreous-core needs the `std` feature (default) or the `libm` feature for its float functions"
);

extern crate alloc;

pub mod classes;
mod status;
pub use classes::{ClassInfo, ClassKey, ClassOptions, ClassSet, Pruned};
pub use status::{FresnelModel, Interaction, InvalidInput, MeshError, NoPath, SolveOptions, Status};

pub mod f32;
pub mod f64;
pub mod quartic;
pub mod twin;

pub use crate::f64::*;

/// The largest number of events (refractions and reflections) in one [`f64::path::Path`].
pub const MAX_EVENTS: usize = 16;
