use super::fresnel::event_weight;
use super::path::Path;
use super::snell::{reflect, refract};
use crate::{FresnelModel, Interaction, NoPath};

/// An eye ray after it has been traced through every event of a path.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Traced {
    /// Where the ray met the last event (the eye for an empty path).
    pub origin: Vec3,
    /// The unit direction after the last event.
    pub direction: Vec3,
    /// The product of the events' Fresnel weights along the way.
    pub weight: Real,
    /// The geometric length from the eye to `origin`.
    pub length: Real,
}

impl Traced {
    /// The distance from `point` to the traced ray `{origin + t direction, t >= 0}`.
    pub fn miss_distance(&self, point: Vec3) -> Real {
        let v = point - self.origin;
        let t = v.dot(self.direction).max(0.0);
        (v - t * self.direction).length()
    }

    /// The part of `point - origin` perpendicular to the ray, and the path's length to `point`.
    pub fn miss_vector(&self, point: Vec3) -> (Vec3, Real) {
        let r = point - self.origin;
        (
            r - r.dot(self.direction) * self.direction,
            self.length + r.length(),
        )
    }

    /// [`Traced::miss_distance`] relative to the scene's scale: the length of the traced path to
    /// `point` (at least `|point - eye|` where the eye is the traced ray's start).
    pub fn relative_miss(&self, point: Vec3, eye: Vec3) -> Real {
        let scale = (self.length + (point - self.origin).length()).max((point - eye).length());
        if scale > 0.0 {
            self.miss_distance(point) / scale
        } else {
            0.0
        }
    }
}

/// Traces the ray `eye + t direction` forward through the events of `path`, in the original
/// (not unfolded) geometry, with exact vector Snell refraction ([`refract`]) and mirror reflection
/// ([`reflect`]), multiplying the Fresnel weights of the events under `model`.
///
/// Errors: [`NoPath::MissedInterface`] when the ray is parallel to an event's plane or meets it
/// behind its current origin; [`NoPath::TotalInternalReflection`] where a refraction was asked for.
pub fn trace(path: &Path, eye: Vec3, direction: Vec3, model: FresnelModel) -> Result<Traced, NoPath> {
    path.validate().map_err(NoPath::InvalidInput)?;
    if !eye.is_finite() || !direction.is_finite() {
        return Err(NoPath::InvalidInput(crate::InvalidInput::NonFinite));
    }
    let mut d = direction.normalize_or_zero();
    if d == Vec3::ZERO {
        return Err(NoPath::InvalidInput(crate::InvalidInput::ZeroNormal));
    }
    let mut o = eye;
    let mut n_here = path.n_eye();
    let mut weight: Real = 1.0;
    let mut length: Real = 0.0;
    for (i, e) in path.events().iter().enumerate() {
        let ev = i as u8;
        let t = e
            .plane
            .intersect(o, d)
            .ok_or(NoPath::MissedInterface { event: ev })?;
        let tol = 64.0 * Real::EPSILON * (length + (e.plane.point - o).length());
        if t < -tol {
            return Err(NoPath::MissedInterface { event: ev });
        }
        let t = t.max(0.0);
        o += t * d;
        length += t;
        let cos = math::abs(d.dot(e.plane.normal));
        match e.interaction {
            Interaction::Refract => {
                let nd = refract(d, e.plane.normal, n_here, e.n_beyond)
                    .ok_or(NoPath::TotalInternalReflection { event: ev })?;
                weight *= event_weight(model, Interaction::Refract, cos, n_here, e.n_beyond);
                n_here = e.n_beyond;
                d = nd.normalize();
            }
            Interaction::Reflect => {
                weight *= event_weight(model, Interaction::Reflect, cos, n_here, e.n_beyond);
                d = reflect(d, e.plane.normal).normalize();
            }
        }
    }
    Ok(Traced {
        origin: o,
        direction: d,
        weight,
        length,
    })
}
