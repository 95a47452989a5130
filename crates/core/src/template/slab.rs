use super::path::Path;
use super::plane::Plane;
use super::solution::Solution;
use crate::{InvalidInput, NoPath, SolveOptions};

/// A parallel glass plate: the front face (its normal points out of the glass), a thickness `H`
/// along the normal, the glass index and the index of the medium on both sides.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Slab {
    /// The front face; the glass lies on the side opposite its normal.
    pub front: Plane,
    /// The thickness `H > 0`.
    pub thickness: Real,
    /// The index of the glass.
    pub n_glass: Real,
    /// The index of the surrounding medium (1 for air).
    pub n_medium: Real,
}

impl Slab {
    /// A slab whose front face passes through `point` with the outward normal `normal`.
    ///
    /// Errors: non-finite input, a zero normal, a thickness `<= 0`, an index `<= 0`.
    pub fn new(
        point: Vec3,
        normal: Vec3,
        thickness: Real,
        n_glass: Real,
        n_medium: Real,
    ) -> Result<Self, InvalidInput> {
        let front = Plane::new(point, normal)?;
        for v in [thickness, n_glass, n_medium] {
            if !v.is_finite() {
                return Err(InvalidInput::NonFinite);
            }
        }
        if !(thickness > 0.0) {
            return Err(InvalidInput::NonPositiveThickness);
        }
        if !(n_glass > 0.0 && n_medium > 0.0) {
            return Err(InvalidInput::NonPositiveIndex);
        }
        Ok(Self {
            front,
            thickness,
            n_glass,
            n_medium,
        })
    }

    /// The back face, with its outward normal.
    pub fn back(&self) -> Plane {
        Plane {
            point: self.front.point - self.thickness * self.front.normal,
            normal: -self.front.normal,
        }
    }

    /// The faces as the eye meets them: `(near, far)`. The eye may stand on a face.
    ///
    /// Errors: [`NoPath::EyeInsideGlass`] when the eye is strictly between the faces.
    pub fn faces_from(&self, eye: Vec3) -> Result<(Plane, Plane), NoPath> {
        if !eye.is_finite() {
            return Err(InvalidInput::NonFinite.into());
        }
        let back = self.back();
        if self.front.signed_distance(eye) >= 0.0 {
            Ok((self.front, back))
        } else if back.signed_distance(eye) >= 0.0 {
            Ok((back, self.front))
        } else {
            Err(NoPath::EyeInsideGlass)
        }
    }

    /// The path through the slab: refract into the glass at the near face, out at the far face.
    pub fn transmission_path(&self, eye: Vec3) -> Result<Path, NoPath> {
        let (near, far) = self.faces_from(eye)?;
        Ok(Path::new(self.n_medium)
            .refract(near, self.n_glass)
            .refract(far, self.n_medium))
    }

    /// The path with `round_trips = k >= 1` internal round trips: refract in at the near face,
    /// `2k - 1` reflections alternating far and near, refract out at the near face (Eqs. 8-16:
    /// after unfolding, a slab of thickness `2kH`).
    pub fn internal_path(&self, eye: Vec3, round_trips: u32) -> Result<Path, NoPath> {
        if round_trips == 0 {
            return Err(InvalidInput::ZeroRoundTrips.into());
        }
        if 2 * round_trips as usize + 1 > crate::MAX_EVENTS {
            return Err(InvalidInput::TooManyEvents.into());
        }
        let (near, far) = self.faces_from(eye)?;
        let mut p = Path::new(self.n_medium)
            .refract(near, self.n_glass)
            .reflect(far, self.n_medium);
        for _ in 1..round_trips {
            p = p.reflect(near, self.n_medium).reflect(far, self.n_medium);
        }
        Ok(p.refract(near, self.n_medium))
    }

    /// The path of the external reflection on the near face (Eq. 1).
    pub fn reflection_path(&self, eye: Vec3) -> Result<Path, NoPath> {
        let (near, _) = self.faces_from(eye)?;
        Ok(Path::new(self.n_medium).reflect(near, self.n_glass))
    }

    /// The virtual vertex of `point` seen through the slab (Eqs. 2-7).
    pub fn refraction(&self, eye: Vec3, point: Vec3, opts: &SolveOptions) -> Solution {
        match self.transmission_path(eye) {
            Ok(p) => p.solve(eye, point, opts),
            Err(e) => Solution::failed(e, eye, point, 0),
        }
    }

    /// The virtual vertex of `point` seen after `round_trips` internal round trips (Eqs. 8-16).
    pub fn internal_reflection(
        &self,
        eye: Vec3,
        point: Vec3,
        round_trips: u32,
        opts: &SolveOptions,
    ) -> Solution {
        match self.internal_path(eye, round_trips) {
            Ok(p) => p.solve(eye, point, opts),
            Err(e) => Solution::failed(e, eye, point, 0),
        }
    }

    /// The virtual vertex of `point` mirrored in the near face (Eq. 1).
    pub fn front_reflection(&self, eye: Vec3, point: Vec3, opts: &SolveOptions) -> Solution {
        match self.reflection_path(eye) {
            Ok(p) => p.solve(eye, point, opts),
            Err(e) => Solution::failed(e, eye, point, 0),
        }
    }
}
