use crate::{NoPath, Status};

/// The answer of a solver for one point `M` seen from an eye `E` through one path class.
///
/// Every field is finite whatever the status: a failed solve reports `V = M`, the direction from
/// `E` to `M` (zero when they coincide), zero angles and zero weight.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Solution {
    /// Solved, or why there is no path.
    pub status: Status,
    /// The virtual vertex `V`, on the eye ray `E + t d`, `t > 0`.
    pub virtual_vertex: Vec3,
    /// The unit direction `d` of the eye ray that reaches `M` along the path.
    pub direction: Vec3,
    /// The incidence angle `theta` (radians) at the first event.
    pub theta: Real,
    /// The refraction angle `phi` (radians) just after the first event (`theta` for a reflection).
    pub phi: Real,
    /// The path's Fresnel weight: the product of its events' reflectances and transmittances.
    pub weight: Real,
    /// The iterations the solver used (0 for closed forms).
    pub iterations: u32,
    /// How many distinct eye rays reach the point through the class: 1 for planar paths (the
    /// slab equation is monotonic), possibly more for curved glass near its caustics, where this
    /// solution is the one nearest the straight line of sight; 0 when there is no path.
    pub images: u8,
}

impl Solution {
    /// A failed solve with all fields finite.
    pub fn failed(reason: NoPath, eye: Vec3, point: Vec3, iterations: u32) -> Self {
        let (vv, d) = if eye.is_finite() && point.is_finite() {
            (point, (point - eye).normalize_or_zero())
        } else {
            (Vec3::ZERO, Vec3::ZERO)
        };
        Self {
            status: Status::NoPath(reason),
            virtual_vertex: vv,
            direction: d,
            theta: 0.0,
            phi: 0.0,
            weight: 0.0,
            iterations,
            images: 0,
        }
    }

    /// `true` when solved.
    pub fn is_solved(&self) -> bool {
        self.status.is_solved()
    }

    /// The solution as a `Result`.
    pub fn into_result(self) -> Result<Self, NoPath> {
        match self.status {
            Status::Solved => Ok(self),
            Status::NoPath(e) => Err(e),
        }
    }
}
