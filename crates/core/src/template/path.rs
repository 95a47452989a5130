use super::fresnel::event_weight;
use super::plane::Plane;
use super::solution::Solution;
use crate::{Interaction, InvalidInput, MAX_EVENTS, NoPath, SolveOptions, Status};

/// One interface event of a light path, in the order the *eye ray* meets them (from the eye to the
/// point; by reciprocity the light runs the other way along the same path).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Event {
    /// The interface.
    pub plane: Plane,
    /// Refract through it, or reflect on it.
    pub interaction: Interaction,
    /// The index of the medium on the far side of the plane: the medium entered by a refraction,
    /// the medium not entered by a reflection (it sets the reflectance and the critical angle).
    pub n_beyond: Real,
}

/// A light path from the eye to a point: the eye's medium and an ordered list of at most
/// [`MAX_EVENTS`] events. Build it with [`Path::new`], [`Path::refract`] and [`Path::reflect`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Path {
    n_eye: Real,
    events: [Event; MAX_EVENTS],
    len: usize,
    overflow: bool,
}

const PLACEHOLDER: Event = Event {
    plane: Plane {
        point: Vec3::ZERO,
        normal: Vec3::Z,
    },
    interaction: Interaction::Refract,
    n_beyond: 1.0,
};

impl Path {
    /// An empty path (the point seen directly) from an eye in a medium of index `n_eye`.
    pub fn new(n_eye: Real) -> Self {
        Self {
            n_eye,
            events: [PLACEHOLDER; MAX_EVENTS],
            len: 0,
            overflow: false,
        }
    }

    /// Appends a refraction through `plane` into the medium `n_into`.
    pub fn refract(mut self, plane: Plane, n_into: Real) -> Self {
        self.push(Event {
            plane,
            interaction: Interaction::Refract,
            n_beyond: n_into,
        });
        self
    }

    /// Appends a reflection on `plane`, whose far side has the index `n_beyond`.
    pub fn reflect(mut self, plane: Plane, n_beyond: Real) -> Self {
        self.push(Event {
            plane,
            interaction: Interaction::Reflect,
            n_beyond,
        });
        self
    }

    /// Appends an event; past [`MAX_EVENTS`] the path is marked invalid and every solve reports
    /// [`InvalidInput::TooManyEvents`].
    pub fn push(&mut self, mut event: Event) {
        // Unit normals, whatever the caller built: the unfolding relies on them.
        let len = event.plane.normal.length();
        if len > 0.0 && len.is_finite() {
            event.plane.normal /= len;
        }
        if self.len < MAX_EVENTS {
            self.events[self.len] = event;
            self.len += 1;
        } else {
            self.overflow = true;
        }
    }

    /// The events, from the eye.
    pub fn events(&self) -> &[Event] {
        &self.events[..self.len]
    }

    /// The index of the eye's medium.
    pub fn n_eye(&self) -> Real {
        self.n_eye
    }

    /// The index of the medium the ray is in after `k` events (`k = 0`: the eye's medium).
    pub fn medium_after(&self, k: usize) -> Real {
        let mut n = self.n_eye;
        for e in self.events().iter().take(k) {
            if e.interaction == Interaction::Refract {
                n = e.n_beyond;
            }
        }
        n
    }

    /// Checks indices, planes and length.
    pub fn validate(&self) -> Result<(), InvalidInput> {
        if self.overflow {
            return Err(InvalidInput::TooManyEvents);
        }
        let check_index = super::check::index;
        check_index(self.n_eye)?;
        for e in self.events() {
            check_index(e.n_beyond)?;
            if !e.plane.point.is_finite() || !e.plane.normal.is_finite() {
                return Err(InvalidInput::NonFinite);
            }
            let l = e.plane.normal.length();
            if !(l > 0.5 && l < 2.0) {
                return Err(InvalidInput::ZeroNormal);
            }
        }
        Ok(())
    }

    /// Unfolds the path for the point `point`: every reflection mirrors the rest of the path (later
    /// planes and the point) across its plane, as placed by the earlier mirrors (Eqs. 8, 18, 24, 26).
    /// What remains is a straight chain of refractions ending at the mirrored point.
    pub fn unfold(&self, point: Vec3) -> Unfolded {
        let mut u = Unfolded {
            planes: [PLACEHOLDER.plane; MAX_EVENTS],
            event_of_plane: [0; MAX_EVENTS],
            indices: [self.n_eye; MAX_EVENTS + 1],
            refractions: 0,
            mirrors: [Mirror {
                plane: PLACEHOLDER.plane,
                layer: 0,
                n_beyond: 1.0,
                event: 0,
            }; MAX_EVENTS],
            reflections: 0,
            point,
        };
        for (i, e) in self.events().iter().enumerate() {
            let mut plane = e.plane;
            for m in &u.mirrors[..u.reflections] {
                plane = m.plane.mirror_plane(&plane);
            }
            match e.interaction {
                Interaction::Refract => {
                    u.planes[u.refractions] = plane;
                    u.event_of_plane[u.refractions] = i as u8;
                    u.refractions += 1;
                    u.indices[u.refractions] = e.n_beyond;
                }
                Interaction::Reflect => {
                    u.mirrors[u.reflections] = Mirror {
                        plane,
                        layer: u.refractions,
                        n_beyond: e.n_beyond,
                        event: i as u8,
                    };
                    u.reflections += 1;
                }
            }
        }
        u.point = u.mirror(point);
        u
    }

    /// Solves the eye ray from `eye` that reaches `point` along this path, and its virtual vertex.
    ///
    /// Parallel chains (after unfolding) go to [`super::stack::solve_stack`], others to
    /// [`super::chain::solve_chain`]. The returned route is then checked: every reflecting plane
    /// must be crossed by its unfolded segment, in order, and the weight is the product of the
    /// events' Fresnel weights. Never panics; every field of the answer is finite.
    pub fn solve(&self, eye: Vec3, point: Vec3, opts: &SolveOptions) -> Solution {
        if let Err(e) = self.validate() {
            return Solution::failed(e.into(), eye, point, 0);
        }
        if !eye.is_finite() || !point.is_finite() {
            return Solution::failed(InvalidInput::NonFinite.into(), eye, point, 0);
        }
        let u = self.unfold(point);
        let planes = &u.planes[..u.refractions];
        let indices = &u.indices[..u.refractions + 1];
        let route = if u.refractions == 0 {
            straight(eye, u.point, self.len)
        } else if u.is_parallel() {
            super::stack::solve_stack(eye, planes, indices, u.point, opts)
        } else {
            super::chain::solve_chain(eye, planes, indices, u.point, opts)
        };
        let route = match route {
            Ok(r) => r,
            Err(NoPath::WrongSide { event }) if (event as usize) < u.refractions => {
                let ev = u.event_of_plane[event as usize];
                return Solution::failed(NoPath::WrongSide { event: ev }, eye, point, 0);
            }
            Err(NoPath::WrongSide { .. }) => {
                return Solution::failed(
                    NoPath::WrongSide {
                        event: self.len as u8,
                    },
                    eye,
                    point,
                    0,
                );
            }
            Err(e) => return Solution::failed(e, eye, point, 0),
        };
        let chained = u.refractions > 0 && !u.is_parallel();
        match self.finish(&u, &route, opts).map(|s| {
            if chained {
                self.polish(eye, point, s, opts.fresnel)
            } else {
                s
            }
        }) {
            // The last guard of "never NaN": a non-finite answer is no answer.
            Ok(s) if !s.is_finite() => Solution::failed(NoPath::NotConverged, eye, point, s.iterations),
            Ok(s) => s,
            Err(e) => Solution::failed(e, eye, point, route.iterations),
        }
    }

    /// Polishes a Fermat-chain answer by shooting ([`Solution::polished`]): minimising the optical
    /// length finds the ray only as well as the length's curvature allows. The weight is then
    /// that of the polished ray. A stationary point of the optical length need not be a path that
    /// light takes (a segment run backwards, where rounding flattens the length: the eye within a
    /// few ulps of the scene from a plane, in f32): [`Solution::validated`] refuses it.
    pub(crate) fn polish(
        &self,
        eye: Vec3,
        point: Vec3,
        s: Solution,
        fresnel: crate::FresnelModel,
    ) -> Solution {
        let miss_of = |d| {
            let t = super::trace::trace(self, eye, d, crate::FresnelModel::Off).ok()?;
            Some(t.miss_vector(point))
        };
        s.polished(eye, miss_of)
            .reweighed(|d| Some(super::trace::trace(self, eye, d, fresnel).ok()?.weight))
            .validated(eye, point, miss_of)
    }

    pub(crate) fn finish(
        &self,
        u: &Unfolded,
        route: &Route,
        opts: &SolveOptions,
    ) -> Result<Solution, NoPath> {
        // Reflections: the unfolded segment of their layer must cross the mirrored plane, in order.
        let scale = route.scale();
        let tol = 64.0 * Real::EPSILON * scale;
        let mut last_layer = usize::MAX;
        let mut last_t: Real = 0.0;
        for m in &u.mirrors[..u.reflections] {
            let a = route.points[m.layer];
            let b = route.points[m.layer + 1];
            let sa = m.plane.signed_distance(a);
            let sb = m.plane.signed_distance(b);
            let crosses = (sa <= tol && sb >= -tol) || (sa >= -tol && sb <= tol);
            if !crosses {
                return Err(NoPath::MissedInterface { event: m.event });
            }
            let den = sa - sb;
            let t = if math::abs(den) > 0.0 {
                (sa / den).clamp(0.0, 1.0)
            } else {
                0.0
            };
            if m.layer == last_layer && t + 64.0 * Real::EPSILON < last_t {
                return Err(NoPath::MissedInterface { event: m.event });
            }
            last_layer = m.layer;
            last_t = t;
        }
        // The weight: the product of the events' Fresnel weights, each at its own incidence angle.
        let mut weight: Real = 1.0;
        for i in 0..u.refractions {
            let n = u.planes[i].normal;
            let cos = math::abs(route.dirs[i].dot(n));
            weight *= event_weight(
                opts.fresnel,
                Interaction::Refract,
                cos,
                u.indices[i],
                u.indices[i + 1],
            );
        }
        for m in &u.mirrors[..u.reflections] {
            let cos = math::abs(route.dirs[m.layer].dot(m.plane.normal));
            weight *= event_weight(
                opts.fresnel,
                Interaction::Reflect,
                cos,
                u.indices[m.layer],
                m.n_beyond,
            );
        }
        // The angles at the first event.
        let (theta, phi) = match self.events().first() {
            None => (0.0, 0.0),
            Some(e) if e.interaction == Interaction::Refract => {
                let n = u.planes[0].normal;
                (
                    angle_to_normal(route.dirs[0], n),
                    angle_to_normal(route.dirs[1], n),
                )
            }
            Some(_) => {
                let a = angle_to_normal(route.dirs[0], u.mirrors[0].plane.normal);
                (a, a)
            }
        };
        Ok(Solution {
            status: Status::Solved,
            virtual_vertex: route.virtual_vertex,
            direction: route.dirs[0],
            theta,
            phi,
            weight: weight.clamp(0.0, 1.0),
            iterations: route.iterations,
            images: 1,
            condition: route.condition,
            fragile: route.fragile,
        })
    }
}

/// The unsigned angle between a direction and a plane normal, `atan2(|d x n|, |d . n|)` (accurate
/// at normal and grazing incidence alike).
pub fn angle_to_normal(d: Vec3, n: Vec3) -> Real {
    math::atan2(d.cross(n).length(), math::abs(d.dot(n)))
}

/// A reflecting plane after unfolding.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mirror {
    /// The plane as placed by the earlier mirrors.
    pub plane: Plane,
    /// The layer of the chain (number of refractions before it) in which the reflection happens.
    pub layer: usize,
    /// The index beyond the plane.
    pub n_beyond: Real,
    /// The event index in the original path.
    pub event: u8,
}

/// A path after unfolding: a chain of refractions, the mirrors that made it, the mirrored point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Unfolded {
    /// The refracting planes, unfolded, in order from the eye.
    pub planes: [Plane; MAX_EVENTS],
    /// For each refracting plane, its event index in the original path.
    pub event_of_plane: [u8; MAX_EVENTS],
    /// The indices of the layers: `indices[0]` the eye's, `indices[i + 1]` beyond plane `i`.
    pub indices: [Real; MAX_EVENTS + 1],
    /// The number of refracting planes.
    pub refractions: usize,
    /// The reflections, unfolded.
    pub mirrors: [Mirror; MAX_EVENTS],
    /// The number of reflections.
    pub reflections: usize,
    /// The point, mirrored by every reflection.
    pub point: Vec3,
}

impl Unfolded {
    /// `point` mirrored by every reflection, in order: the unfolded point of another point on the
    /// same path (the planes do not depend on the point, so one unfolding serves every point).
    pub fn mirror(&self, point: Vec3) -> Vec3 {
        let mut p = point;
        for m in &self.mirrors[..self.reflections] {
            p = m.plane.mirror_point(p);
        }
        p
    }

    /// `true` when every refracting plane is parallel to the first (within rounding); `true` for
    /// a chain of at most one plane.
    pub fn is_parallel(&self) -> bool {
        if self.refractions <= 1 {
            return true;
        }
        let n0 = self.planes[0].normal;
        self.planes[1..self.refractions]
            .iter()
            .all(|p| p.normal.cross(n0).length() <= 64.0 * Real::EPSILON)
    }
}

/// A solved straight chain: the polyline from the eye through the crossings to the (mirrored) point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Route {
    /// `points[0]` the eye, `points[1..=k]` the crossings, `points[k + 1]` the point.
    pub points: [Vec3; MAX_EVENTS + 2],
    /// The unit direction of the ray in each layer (`dirs[0]`: the eye ray).
    pub dirs: [Vec3; MAX_EVENTS + 1],
    /// The number of refracting planes `k`.
    pub refractions: usize,
    /// The virtual vertex.
    pub virtual_vertex: Vec3,
    /// The iterations used.
    pub iterations: u32,
    /// The condition estimate of the answer ([`Solution::condition`]; 0 where the solver leaves it
    /// to the polish).
    pub condition: Real,
    /// Within rounding of the class's boundary ([`Solution::fragile`]).
    pub fragile: bool,
}

impl Route {
    /// The length of the polyline, at least the eye-to-point distance: the scale of the scene.
    pub fn scale(&self) -> Real {
        let mut s: Real = 0.0;
        for i in 0..=self.refractions {
            s += (self.points[i + 1] - self.points[i]).length();
        }
        s.max((self.points[self.refractions + 1] - self.points[0]).length())
    }
}

fn straight(eye: Vec3, point: Vec3, events: usize) -> Result<Route, NoPath> {
    let d = (point - eye).normalize_or_zero();
    if d == Vec3::ZERO {
        return Err(NoPath::WrongSide { event: events as u8 });
    }
    let mut points = [eye; MAX_EVENTS + 2];
    points[1] = point;
    let mut dirs = [d; MAX_EVENTS + 1];
    dirs[0] = d;
    Ok(Route {
        points,
        dirs,
        refractions: 0,
        virtual_vertex: point,
        iterations: 0,
        condition: 1.0,
        fragile: false,
    })
}
