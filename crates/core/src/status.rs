//! Precision-independent vocabulary: what an event does, why a path does not exist, solver options.

/// What light does at an interface event.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Interaction {
    /// The light crosses the plane into the medium beyond it (Snell: `n1 sin(theta) = n2 sin(phi)`).
    Refract,
    /// The light bounces off the plane and stays in its medium (partial or total reflection).
    Reflect,
}

/// Which Fresnel reflectance weighs the events of a path.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum FresnelModel {
    /// The exact unpolarised reflectance `(Rs + Rp) / 2`.
    #[default]
    Exact,
    /// Schlick's approximation `F0 + (1 - F0)(1 - cos)^5`, `F0 = ((n1 - n2)/(n1 + n2))^2`, evaluated at
    /// the angle on the side of the smaller index (the chapter's Eqs. 29-30, corrected).
    Schlick,
    /// No attenuation: every event weighs 1.
    Off,
}

/// Options shared by the solvers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SolveOptions {
    /// The Fresnel model of the path weight.
    pub fresnel: FresnelModel,
    /// The iteration budget of the iterative solvers (safeguarded Newton, Fermat-Newton).
    pub max_iterations: u32,
    /// Only the virtual vertex (default `false`): a ball's and a cylinder's answers are
    /// [`Solution::settled`](crate::f64::Solution::settled): kept as the solver's iteration left
    /// them where their eye ray traced forward already passes within `sqrt(eps) / 64` of the point
    /// (relative to the path's length), else polished and checked as always; they get no condition
    /// estimate (`condition` stays 0, not `fragile`) and keep the weight the solve found on the
    /// way: one forward trace a solve where the full solve makes six or more. The status is the
    /// same, the virtual vertex within that miss (times the answer's condition) of the full
    /// solve's. A ball's and a cylinder's cross-section searches leave the edges of the class's
    /// ranges [`EDGE_FOR_DRAWING`] wide and stop a smooth dip's search once it cannot cross zero
    /// ([`edge_width`]: an image nearer the grazing or critical ray than a millionth of a radian,
    /// or at a V-shaped dip, may be missed). For a caller that draws meshes and weighs the image
    /// otherwise.
    ///
    /// [`EDGE_FOR_DRAWING`]: crate::f64::rings::EDGE_FOR_DRAWING
    /// [`edge_width`]: crate::f64::rings::edge_width
    pub vertex_only: bool,
}

impl Default for SolveOptions {
    fn default() -> Self {
        Self {
            fresnel: FresnelModel::Exact,
            max_iterations: 64,
            vertex_only: false,
        }
    }
}

/// Which input was not usable.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, thiserror::Error)]
pub enum InvalidInput {
    /// A coordinate, index or thickness is NaN or infinite.
    #[error("a coordinate, index or thickness is NaN or infinite")]
    NonFinite,
    /// A refractive index is zero or negative.
    #[error("a refractive index is zero or negative")]
    NonPositiveIndex,
    /// A refractive index is outside `[1e-3, 1e3]`, where the solvers' ratios stay finite.
    #[error("a refractive index is outside [1e-3, 1e3]")]
    IndexOutOfRange,
    /// A plane normal has zero length.
    #[error("a plane normal has zero length")]
    ZeroNormal,
    /// A glass thickness is zero or negative.
    #[error("a glass thickness is zero or negative")]
    NonPositiveThickness,
    /// A path has more events than [`crate::MAX_EVENTS`].
    #[error("a path has more events than vitreous-core supports")]
    TooManyEvents,
    /// A primitive's dimension (half extent, radius, height, wall) is not positive and finite, or
    /// its frame is not orthonormal.
    #[error("a glass primitive's dimensions or frame are not valid")]
    BadPrimitive,
    /// A path class does not belong to this primitive.
    #[error("this path class does not belong to this glass primitive")]
    ForeignClass,
    /// A slab path was asked for zero internal round trips.
    #[error("an internal-reflection path needs at least one round trip")]
    ZeroRoundTrips,
}

/// Why a triangle mesh is not a convex polyhedron ([`crate::f64::Polyhedron::from_mesh`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, thiserror::Error)]
pub enum MeshError {
    /// The mesh has no triangles.
    #[error("the mesh has no triangles")]
    Empty,
    /// A vertex index is out of range, a position is not finite, or the tolerance is not positive.
    #[error("a vertex index is out of range, a position is not finite, or the tolerance is not positive")]
    BadInput,
    /// The mesh encloses no volume.
    #[error("the mesh encloses no volume")]
    Flat,
    /// An edge (welded vertices `a`, `b`) is not shared by exactly two triangles.
    #[error("the mesh is open: the edge between vertices {a} and {b} belongs to {count} triangle(s), not 2")]
    Open {
        /// One end.
        a: u32,
        /// The other.
        b: u32,
        /// The triangles on it.
        count: u32,
    },
    /// Two triangles run along an edge the same way (their winding disagrees).
    #[error(
        "the triangles on the edge between vertices {a} and {b} wind the same way (inconsistent winding)"
    )]
    Inconsistent {
        /// One end.
        a: u32,
        /// The other.
        b: u32,
    },
    /// A vertex lies beyond the plane of a face.
    #[error("the mesh is not convex: vertex {vertex} lies beyond the plane of face {face}")]
    NotConvex {
        /// The welded vertex.
        vertex: u32,
        /// The merged face.
        face: u32,
    },
    /// More flat faces than a polyhedron holds.
    #[error("the mesh has {0} flat faces; a glass polyhedron has at most 64")]
    TooManyFaces(usize),
    /// The faces' planes do not make a valid polyhedron.
    #[error("its faces make no valid polyhedron: {0}")]
    Invalid(InvalidInput),
}

/// Why no light path of the requested class joins the eye and the point.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, thiserror::Error)]
pub enum NoPath {
    /// The input was not usable.
    #[error("invalid input: {0}")]
    InvalidInput(InvalidInput),
    /// The eye is inside the glass, where a path from outside was asked for.
    #[error("the eye is inside the glass")]
    EyeInsideGlass,
    /// The point, or an interface, lies on the wrong side for this path (for example a point in
    /// front of a slab asked to be seen through it).
    #[error("the point or interface {event} is on the wrong side for this path")]
    WrongSide {
        /// The event index where the order broke (the number of events for the point itself).
        event: u8,
    },
    /// A refraction was asked for where the light is totally reflected.
    #[error("total internal reflection at event {event}, where a refraction was asked for")]
    TotalInternalReflection {
        /// The event index.
        event: u8,
    },
    /// The point's lateral offset is beyond what the path can reach: the limit is grazing or
    /// critical incidence on a layer of zero thickness (the eye or the point on a surface).
    #[error("the point is beyond the reach of this path (grazing or critical incidence limit)")]
    Unreachable,
    /// The straight unfolded ray does not cross a reflecting plane within its segment.
    #[error("the ray does not meet the reflecting plane of event {event} where the path needs it")]
    MissedInterface {
        /// The event index.
        event: u8,
    },
    /// The iterative solver did not converge within its budget.
    #[error("the solver did not converge within its iteration budget")]
    NotConverged,
    /// This path class is not solved for this configuration (for example a cylinder's wall classes
    /// from an eye above or below the cylinder's footprint); the classifier still reports its rays.
    #[error("this path class is not solved for this eye position")]
    Unsupported,
}

impl NoPath {
    /// A small stable integer for GPU buffers and masks (0 is reserved for "solved").
    pub fn code(&self) -> u32 {
        match self {
            NoPath::InvalidInput(_) => 1,
            NoPath::EyeInsideGlass => 2,
            NoPath::WrongSide { .. } => 3,
            NoPath::TotalInternalReflection { .. } => 4,
            NoPath::Unreachable => 5,
            NoPath::MissedInterface { .. } => 6,
            NoPath::NotConverged => 7,
            NoPath::Unsupported => 8,
        }
    }
}

impl From<InvalidInput> for NoPath {
    fn from(e: InvalidInput) -> Self {
        NoPath::InvalidInput(e)
    }
}

/// The outcome of a solve.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Status {
    /// A light path of the requested class joins the eye and the point.
    Solved,
    /// No such path exists, for the reason given.
    NoPath(NoPath),
}

impl Status {
    /// `true` when solved.
    pub fn is_solved(&self) -> bool {
        matches!(self, Status::Solved)
    }
}
