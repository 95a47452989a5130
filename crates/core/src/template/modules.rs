// The solver modules, stamped once per precision: `crate::f64` and `crate::f32` each include this file
// after defining `Real`, `Vec3` and `math`. Each module is one concept, in the file of its name.

pub mod check {
    //! Input checks shared by the primitives and paths.
    use super::*;
    include!("check.rs");
}

pub mod plane {
    //! An oriented plane, and mirroring across it (the chapter's Eq. 1 and its unfolding Eqs. 8, 18, 24, 26).
    use super::*;
    include!("plane.rs");
}

pub mod snell {
    //! Vector reflection and Snell refraction of a direction at a plane (Eq. 5 in vector form).
    use super::*;
    include!("snell.rs");
}

pub mod fresnel {
    //! Fresnel reflectance of an interface: exact unpolarised and Schlick's approximation (Eqs. 29-38, corrected).
    use super::*;
    include!("fresnel.rs");
}

pub mod solution {
    //! What every solver returns: the virtual vertex, the eye ray, the angles, the weight and a status.
    use super::*;
    include!("solution.rs");
}

pub mod path {
    //! A light path as an ordered list of events, and its unfolding into a straight chain of refractions.
    use super::*;
    include!("path.rs");
}

pub mod stack {
    //! A chain of parallel planes: the slab equation (Eq. 6) generalised to any stack of layers.
    use super::*;
    include!("stack.rs");
}

pub mod chain {
    //! A chain of non-parallel planes, solved by Fermat's principle.
    use super::*;
    include!("chain.rs");
}

pub mod slab {
    //! A parallel glass slab: refraction through it (Eqs. 2-7), internal round trips (Eqs. 8-16), its
    //! front-surface reflection (Eq. 1).
    use super::*;
    include!("slab.rs");
}

pub mod derivative {
    //! First-order sensitivity of a solved parallel chain: the Jacobians of the virtual vertex and
    //! the eye ray by implicit differentiation of the stack equation.
    use super::*;
    include!("derivative.rs");
}

pub mod flat_port {
    //! A pinhole camera behind a flat port (underwater housings, aquarium walls): projection with
    //! its Jacobian, and the ray in the water that a pixel sees.
    use super::*;
    include!("flat_port.rs");
}

pub mod batch {
    //! Many points at once: a path unfolded once, the slab's three-layer equation, warm starts along a mesh.
    use super::*;
    include!("batch.rs");
}

pub mod trace {
    //! Forward tracing of an eye ray through a path's events with exact vector Snell's law: the
    //! independent check of every solver and the per-ray classifier's primitive.
    use super::*;
    include!("trace.rs");
}

pub mod shoot {
    //! Shooting: Gauss-Newton on the eye direction of a path traced forward, and the grid of eye
    //! rays a cold solve starts from.
    use super::*;
    include!("shoot.rs");
}

pub mod glass {
    //! A closed glass primitive as the exact tracer sees it: following an eye ray through one path
    //! class, and classifying an eye ray into all its branches (exact Snell, Fresnel, total reflection).
    use super::*;
    include!("glass.rs");
}

pub mod cuboid {
    //! An oriented glass box (the chapter's Section 4): its path classes, their pruning, their
    //! virtual vertices, and the chapter's boundary-line search.
    use super::*;
    include!("cuboid.rs");
}

pub mod rings {
    //! Concentric circles in a plane: the cross-section of a cylinder or a sphere, where a ray's
    //! impact parameter scales by `n1/n2` at each refraction (Bouguer) and every crossing has a
    //! closed form. Solves the eye ray's impact parameter for a class by bracketing and refinement.
    use super::*;
    include!("rings.rs");
}

pub mod cylinder {
    //! A solid or hollow glass cylinder (the chapter's Section 5): the wall classes solved exactly in
    //! 3-D through the cross-section with Bravais' effective index, the cap classes as slabs, and
    //! the chapter's line construction of Section 5.1.
    use super::*;
    include!("cylinder.rs");
}

pub mod sphere {
    //! A solid glass ball: external reflection, transmission with its inverted image, internal
    //! reflections, objects inside. Every path lies in the plane of the eye, the centre and the point.
    use super::*;
    include!("sphere.rs");
}

pub mod polyhedron {
    //! A convex glass polyhedron given by its face planes (prisms, gems), or built from a closed
    //! convex triangle mesh: its face-sequence classes, solved through the planar path machinery.
    use super::*;
    include!("polyhedron.rs");
}

pub use batch::StackEye;
pub use chain::solve_chain;
pub use cuboid::Cuboid;
pub use cylinder::{Cylinder, Wall};
pub use derivative::{Jacobian, SlabJacobian};
pub use flat_port::{FlatPort, Pinhole, PortGradients, Projection, WaterRay};
pub use fresnel::{reflectance, reflectance_exact, reflectance_schlick};
pub use glass::{Glass, classify, follow};
pub use path::{Event, Path, Unfolded};
pub use plane::Plane;
pub use polyhedron::Polyhedron;
pub use slab::Slab;
pub use solution::Solution;
pub use sphere::Sphere;
pub use stack::solve_stack;
pub use trace::{Traced, trace};
