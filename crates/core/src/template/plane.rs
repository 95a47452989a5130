use crate::InvalidInput;

/// An oriented plane `{x : (x - point) . normal = 0}` with a unit normal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane {
    /// A point on the plane.
    pub point: Vec3,
    /// The unit normal.
    pub normal: Vec3,
}

impl Plane {
    /// A plane through `point` with the direction `normal` (normalised here).
    ///
    /// Errors: a non-finite input, or a normal of zero length.
    pub fn new(point: Vec3, normal: Vec3) -> Result<Self, InvalidInput> {
        if !point.is_finite() || !normal.is_finite() {
            return Err(InvalidInput::NonFinite);
        }
        let len = normal.length();
        if !(len > 0.0) || !len.is_finite() {
            return Err(InvalidInput::ZeroNormal);
        }
        Ok(Self {
            point,
            normal: normal / len,
        })
    }

    /// The signed distance `(x - point) . normal` of `x`, positive on the side the normal points to.
    #[inline]
    pub fn signed_distance(&self, x: Vec3) -> Real {
        (x - self.point).dot(self.normal)
    }

    /// The mirror image of a point: `x - 2 ((x - point) . n) n` (Eq. 1: `y_v = 2p - y_m`).
    #[inline]
    pub fn mirror_point(&self, x: Vec3) -> Vec3 {
        x - 2.0 * self.signed_distance(x) * self.normal
    }

    /// The mirror image of a direction: `d - 2 (d . n) n`.
    #[inline]
    pub fn mirror_direction(&self, d: Vec3) -> Vec3 {
        d - 2.0 * d.dot(self.normal) * self.normal
    }

    /// The mirror image of another plane (used to unfold the rest of a path across a reflection).
    #[inline]
    pub fn mirror_plane(&self, other: &Plane) -> Plane {
        Plane {
            point: self.mirror_point(other.point),
            // Renormalised: a unit error in a normal would otherwise triple with every mirror.
            normal: self.mirror_direction(other.normal).normalize_or_zero(),
        }
    }

    /// The ray parameter `t` where `origin + t d` meets the plane, or `None` when the ray is parallel.
    #[inline]
    pub fn intersect(&self, origin: Vec3, d: Vec3) -> Option<Real> {
        let den = d.dot(self.normal);
        if den == 0.0 {
            return None;
        }
        let t = (self.point - origin).dot(self.normal) / den;
        if t.is_finite() { Some(t) } else { None }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mirror_is_an_involution_and_keeps_the_plane() {
        let p = Plane::new(Vec3::new(1.0, 2.0, 3.0), Vec3::new(0.3, -1.0, 0.5)).unwrap();
        let x = Vec3::new(-4.0, 7.0, 0.25);
        let back = p.mirror_point(p.mirror_point(x));
        assert!((back - x).length() < 1e-5);
        assert!((p.signed_distance(p.mirror_point(x)) + p.signed_distance(x)).abs() < 1e-5);
        let q = p.mirror_plane(&p);
        assert!(q.signed_distance(p.point).abs() < 1e-6);
    }

    #[test]
    fn zero_and_nan_normals_are_refused() {
        assert_eq!(Plane::new(Vec3::ZERO, Vec3::ZERO), Err(InvalidInput::ZeroNormal));
        assert_eq!(
            Plane::new(Vec3::ZERO, Vec3::new(Real::NAN, 0.0, 1.0)),
            Err(InvalidInput::NonFinite)
        );
    }
}
