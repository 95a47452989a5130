// The solver modules, stamped once per precision: `crate::f64` and `crate::f32` each include this file
// after defining `Real`, `Vec3` and `math`. Each module is one concept, in the file of its name.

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

pub mod trace {
    //! Forward tracing of an eye ray through a path's events with exact vector Snell's law: the
    //! independent check of every solver and the per-ray classifier's primitive.
    use super::*;
    include!("trace.rs");
}

pub use chain::solve_chain;
pub use fresnel::{reflectance, reflectance_exact, reflectance_schlick};
pub use path::{Event, Path};
pub use plane::Plane;
pub use slab::Slab;
pub use solution::Solution;
pub use stack::solve_stack;
pub use trace::{Traced, trace};
