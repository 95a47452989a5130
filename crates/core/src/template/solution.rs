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
    /// An estimate of the relative condition number of the virtual vertex on the point: how many
    /// times a small relative change of the point, `|dM| / |M - E|`, is amplified in
    /// `|dV| / |V - E|` (within a factor of 2 either way; `M` the unfolded point for a path with
    /// mirrors; `Real::MAX` where it overflows or the answer is fragile by its own traces). 1 for a
    /// point seen directly; it grows without bound towards grazing incidence and the critical
    /// angle. Parallel chains (slabs, a box's stack classes) give it in closed form
    /// ([`super::stack::conditioning`]); the solvers that polish by shooting (Fermat chains, curved
    /// glass) estimate it from the forward trace's sensitivity to the direction (the part of `dV`
    /// across the eye ray). 0 when there is no answer.
    pub condition: Real,
    /// The answer lies within rounding of a boundary of its class (the critical angle, grazing
    /// incidence, a surface's edge): its own eye ray, rounded, may take another path. Such an
    /// answer is the limit of the class, not a robust point of it; a caller that needs a robust one
    /// treats it as no path.
    pub fragile: bool,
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
            condition: 0.0,
            fragile: false,
        }
    }

    /// `true` when solved.
    pub fn is_solved(&self) -> bool {
        self.status.is_solved()
    }

    /// `true` when the answer's vertex, direction, angles and weight are all finite (a solver's
    /// last guard of "never NaN": a non-finite answer is no answer).
    pub fn is_finite(&self) -> bool {
        self.virtual_vertex.is_finite()
            && self.direction.is_finite()
            && self.theta.is_finite()
            && self.phi.is_finite()
            && self.weight.is_finite()
    }

    /// Polishes a solved answer by shooting: Gauss-Newton on the eye direction, with the miss
    /// vector `miss_of(d)` of the ray traced forward (the part of `M - origin` perpendicular to the
    /// last segment, and the path's length). The miss is first-order in the direction, so two or
    /// three steps bring it to the tracer's rounding floor. Keeps the answer when no step helps;
    /// `V` keeps its distance from the eye.
    pub fn polished(self, eye: Vec3, miss_of: impl Fn(Vec3) -> Option<(Vec3, Real)>) -> Self {
        if !self.is_solved() {
            return self;
        }
        let mut d = self.direction;
        let Some((mut m, length)) = miss_of(d) else {
            return self;
        };
        let h = math::sqrt(Real::EPSILON);
        for _ in 0..4 {
            if m.length() <= Real::EPSILON * length {
                break;
            }
            let (e1, e2) = d.any_orthonormal_pair();
            let (Some((m1, _)), Some((m2, _))) = (
                miss_of((d + h * e1).normalize()),
                miss_of((d + h * e2).normalize()),
            ) else {
                break;
            };
            let (j1, j2) = ((m1 - m) / h, (m2 - m) / h);
            // The normal equations of the 3x2 least-squares step.
            let (a, b, c) = (j1.dot(j1), j1.dot(j2), j2.dot(j2));
            let (r1, r2) = (-j1.dot(m), -j2.dot(m));
            let det = a * c - b * b;
            if !(det > 0.0) || !det.is_finite() {
                break;
            }
            let (x1, x2) = ((c * r1 - b * r2) / det, (a * r2 - b * r1) / det);
            let d2 = (d + x1 * e1 + x2 * e2).normalize();
            match miss_of(d2) {
                Some((m2, _)) if m2.length() < m.length() => {
                    d = d2;
                    m = m2;
                }
                _ => break,
            }
        }
        if d == self.direction || !d.is_finite() {
            return self;
        }
        let dist = (self.virtual_vertex - eye).length();
        Self {
            direction: d,
            virtual_vertex: eye + dist * d,
            ..self
        }
    }

    /// The first step of [`Solution::validated`] alone: a solved answer stands where its own
    /// eye ray, traced forward (`miss_of`), passes within `min(64 sqrt(eps), 1e-3)` of the path's
    /// length of the point; else it is `NotConverged`. No condition estimate (condition and
    /// fragility stay as they are).
    pub fn checked(self, eye: Vec3, point: Vec3, miss_of: impl Fn(Vec3) -> Option<(Vec3, Real)>) -> Self {
        if !self.is_solved() {
            return self;
        }
        match miss_of(self.direction) {
            Some((m, length)) if m.length() <= (64.0 * math::sqrt(Real::EPSILON)).min(1e-3) * length => self,
            _ => Self::failed(NoPath::NotConverged, eye, point, self.iterations),
        }
    }

    /// The answer as it stands when its own eye ray traced forward (`miss_of`, as for
    /// [`Solution::polished`]) passes within `sqrt(eps) / 64` of the point relative to the path's
    /// length (2.3e-10 in f64, 5.4e-5 in f32: far below a pixel at any distance the path is
    /// drawn at), at the cost of that one trace; else [`Solution::polished`] and then
    /// [`Solution::checked`]. For a caller that needs only the virtual vertex: a solver's own
    /// iteration usually ends there already, and a polish would cost three traces a step.
    pub fn settled(self, eye: Vec3, point: Vec3, miss_of: impl Fn(Vec3) -> Option<(Vec3, Real)>) -> Self {
        if !self.is_solved() {
            return self;
        }
        match miss_of(self.direction) {
            Some((m, length)) if m.length() <= math::sqrt(Real::EPSILON) / 64.0 * length => self,
            _ => self.polished(eye, &miss_of).checked(eye, point, &miss_of),
        }
    }

    /// A shot answer (a ball's, a cylinder's) made final: with `vertex_only`
    /// ([`crate::SolveOptions::vertex_only`]) [`Solution::settled`]; else [`Solution::polished`],
    /// [`Solution::reweighed`] by `weight_of` (the weight of a direction's path traced forward) and
    /// [`Solution::validated`].
    pub fn finished(
        self,
        eye: Vec3,
        point: Vec3,
        vertex_only: bool,
        miss_of: impl Fn(Vec3) -> Option<(Vec3, Real)>,
        weight_of: impl Fn(Vec3) -> Option<Real>,
    ) -> Self {
        if vertex_only {
            self.settled(eye, point, miss_of)
        } else {
            self.polished(eye, &miss_of)
                .reweighed(weight_of)
                .validated(eye, point, &miss_of)
        }
    }

    /// The answer, if its own eye ray traced forward (`miss_of`, as for [`Solution::polished`])
    /// takes the path and passes within `64 sqrt(eps)` (9.5e-7 in f64), at most 1e-3 (in f32), of
    /// the point, relative to the path's length; else no answer ([`NoPath::NotConverged`]). An iteration can settle where rounding
    /// flattens its equations (a stationary point of a Fermat chain whose segment runs backwards;
    /// a ball's path within rounding of the critical angle, totally reflected once traced): such a
    /// point is not a path.
    ///
    /// A standing answer gets its [`Solution::condition`] and [`Solution::fragile`] from three more
    /// traces, the direction turned by `256 eps` towards three directions 120 degrees apart across
    /// it: if one of them does not take the path, the answer is within rounding of the class's
    /// boundary (fragile: a boundary within that turn lies on the side of one of them). Their
    /// differences give the miss's Jacobian `J` in the direction (3 x 2, second order:
    /// `J e1 = (2 m_a - m_b - m_c) / 3h`, `J e2 = (m_b - m_c) / (sqrt(3) h)`); a change `dM` of the
    /// point moves the direction by at most `|dM| / sigma_min(J)`, and `V` (at its distance from
    /// the eye) across the eye ray by that times `|V - E|`: the condition is `|M - E| / sigma_min(J)`.
    pub fn validated(self, eye: Vec3, point: Vec3, miss_of: impl Fn(Vec3) -> Option<(Vec3, Real)>) -> Self {
        let checked = self.checked(eye, point, &miss_of);
        if !checked.is_solved() {
            return checked;
        }
        let d = self.direction;
        let h = 256.0 * Real::EPSILON;
        let (e1, e2) = d.any_orthonormal_pair();
        let s3 = 0.5 * math::sqrt(3.0);
        let turn = |a: Real, b: Real| miss_of((d + h * (a * e1 + b * e2)).normalize()).map(|(m, _)| m);
        let (Some(ma), Some(mb), Some(mc)) = (turn(1.0, 0.0), turn(-0.5, s3), turn(-0.5, -s3)) else {
            return Self {
                fragile: true,
                condition: Real::MAX,
                ..self
            };
        };
        let j1 = (2.0 * ma - mb - mc) / (3.0 * h);
        let j2 = (mb - mc) / (2.0 * s3 * h);
        let (a, b, c) = (j1.dot(j1), j1.dot(j2), j2.dot(j2));
        let half = 0.5 * (a - c);
        let smallest = 0.5 * (a + c) - math::sqrt(half * half + b * b);
        let condition = if smallest > 0.0 {
            (point - eye).length() / math::sqrt(smallest)
        } else {
            Real::MAX
        };
        Self {
            condition: if condition.is_finite() {
                condition
            } else {
                Real::MAX
            },
            ..self
        }
    }

    /// The weight of the answer's own eye ray, `weight_of(direction)` (the path's Fresnel weight
    /// traced forward), where that traces: after a polish, the weight computed on the way is that
    /// of the unpolished ray, off by its slope in the angle times the polish's step.
    pub fn reweighed(self, weight_of: impl Fn(Vec3) -> Option<Real>) -> Self {
        match self.is_solved().then(|| weight_of(self.direction)).flatten() {
            Some(w) if w.is_finite() => Self { weight: w, ..self },
            _ => self,
        }
    }

    /// The solution as a `Result`.
    pub fn into_result(self) -> Result<Self, NoPath> {
        match self.status {
            Status::Solved => Ok(self),
            Status::NoPath(e) => Err(e),
        }
    }
}
