use super::derivative::Change;
use super::path::Path;
use super::plane::Plane;
use super::solution::Solution;
use super::trace::trace;
use crate::{FresnelModel, InvalidInput, NoPath, SolveOptions};

/// A pinhole camera's intrinsics, in pixels: a direction `d` in camera coordinates (x right,
/// y down, z along the optical axis) is seen at `(fx d_x / d_z + cx, fy d_y / d_z + cy)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pinhole {
    /// The focal length along x.
    pub fx: Real,
    /// The focal length along y.
    pub fy: Real,
    /// The principal point's x.
    pub cx: Real,
    /// The principal point's y.
    pub cy: Real,
}

/// A pinhole camera behind a flat port: an underwater housing or an aquarium's wall. In camera
/// coordinates (the pinhole at the origin), the port is a glass plate whose inner face lies
/// `distance` from the pinhole along the port's unit normal `normal` (pointing into the water;
/// `+z` for a port square to the optical axis, tilted otherwise), `thickness` thick, between air
/// (or the housing's gas) of index `n_air`, the glass `n_glass` and the water `n_water`.
///
/// Every camera ray refracts twice, at the inner and the outer face; its directions obey
/// `n_air sin(theta_air) = n_glass sin(theta_glass) = n_water sin(theta_water)`, and the point it
/// reaches is `X = d_air tan(theta_air) + thickness tan(theta_glass) + d_water tan(theta_water)` off
/// the normal through the pinhole (`d_air = distance`, `d_water` the point's depth beyond the port).
/// Projection solves that for the point: the flat-refractive geometry of Agrawal, Ramalingam,
/// Taguchi and Chari (CVPR 2012), whose closed forms are a quartic for one refraction or a slab in
/// one medium (the core's [`crate::quartic`] oracle) and of degree 12 for air, glass and water;
/// here it is the stack equation ([`super::stack`]), solved by safeguarded Newton to rounding, with
/// its derivatives by implicit differentiation ([`super::derivative::Linear`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlatPort {
    /// The camera's intrinsics.
    pub pinhole: Pinhole,
    /// The port's unit normal, from the camera into the water.
    pub normal: Vec3,
    /// The distance from the pinhole to the inner face, along the normal (`> 0`).
    pub distance: Real,
    /// The glass's thickness (`> 0`).
    pub thickness: Real,
    /// The index inside the housing.
    pub n_air: Real,
    /// The index of the port's glass.
    pub n_glass: Real,
    /// The index of the water.
    pub n_water: Real,
}

/// Where a point is seen, with the pixel's derivatives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Projection {
    /// The pixel.
    pub pixel: Vec2,
    /// The pixel's gradients with respect to the point: `pixel.x` changes by
    /// `by_point[0].dot(dM)` for a change `dM` of the point (the rows of the 2 x 3 Jacobian).
    pub by_point: [Vec3; 2],
    /// The pixel's derivatives with respect to the port, for calibrating it.
    pub by_port: PortGradients,
    /// The solve: the camera ray (`direction`), the virtual vertex, the condition and the flags.
    pub solution: Solution,
}

/// A pixel's derivatives with respect to a flat port's parameters (pixels per unit of each).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PortGradients {
    /// The port moved away from the pinhole along its normal.
    pub distance: Vec2,
    /// The glass thicker (the inner face staying).
    pub thickness: Vec2,
    /// The normal turned, about the pinhole, by a unit towards each of `tilt_axes`.
    pub tilt: [Vec2; 2],
    /// The axes of `tilt`: an orthonormal pair across the normal.
    pub tilt_axes: [Vec3; 2],
    /// The indices `[n_air, n_glass, n_water]` raised by a unit each.
    pub indices: [Vec2; 3],
}

/// A ray in the water: where a pixel's camera ray leaves the port, and its unit direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WaterRay {
    /// On the port's outer face.
    pub origin: Vec3,
    /// The unit direction in the water.
    pub direction: Vec3,
}

impl WaterRay {
    /// The distance from `point` to the ray.
    pub fn distance(&self, point: Vec3) -> Real {
        let v = point - self.origin;
        let t = v.dot(self.direction).max(0.0);
        (v - t * self.direction).length()
    }
}

impl FlatPort {
    /// A port. The normal need not be unit (it is normalised).
    ///
    /// Errors: non-finite input, a zero normal, a focal length, distance or thickness that is not
    /// positive, an index outside `[1e-3, 1e3]`, a port whose normal points away from the optical
    /// axis's half-space (`normal.z <= 0`).
    pub fn new(
        pinhole: Pinhole,
        normal: Vec3,
        distance: Real,
        thickness: Real,
        [n_air, n_glass, n_water]: [Real; 3],
    ) -> Result<Self, InvalidInput> {
        let scalars = [
            pinhole.fx, pinhole.fy, pinhole.cx, pinhole.cy, distance, thickness,
        ];
        if !normal.is_finite() || scalars.iter().any(|v| !v.is_finite()) {
            return Err(InvalidInput::NonFinite);
        }
        let len = normal.length();
        if !(len > 0.0) {
            return Err(InvalidInput::ZeroNormal);
        }
        if !(pinhole.fx > 0.0 && pinhole.fy > 0.0 && distance > 0.0 && thickness > 0.0 && normal.z > 0.0) {
            return Err(InvalidInput::BadPrimitive);
        }
        for n in [n_air, n_glass, n_water] {
            super::check::index(n)?;
        }
        Ok(Self {
            pinhole,
            normal: normal / len,
            distance,
            thickness,
            n_air,
            n_glass,
            n_water,
        })
    }

    /// The port's faces, inner first, with the normal into the water.
    pub fn faces(&self) -> [Plane; 2] {
        let n = self.normal;
        [
            Plane {
                point: self.distance * n,
                normal: n,
            },
            Plane {
                point: (self.distance + self.thickness) * n,
                normal: n,
            },
        ]
    }

    /// The camera ray's path: refract into the glass, then into the water.
    pub fn path(&self) -> Path {
        let [inner, outer] = self.faces();
        Path::new(self.n_air)
            .refract(inner, self.n_glass)
            .refract(outer, self.n_water)
    }

    /// The pixel where a point in the water (camera coordinates) is seen, with its Jacobian.
    ///
    /// Errors: [`NoPath::WrongSide`] for a point not beyond the port; [`NoPath::Unreachable`]
    /// where the camera ray would leave the pinhole backwards (`d_z <= 0`, a port tilted past the
    /// ray); the solver's reasons otherwise.
    pub fn project(&self, point: Vec3, opts: &SolveOptions) -> Result<Projection, NoPath> {
        // Two refractions, no mirrors: the linearisation is in the point's own coordinates.
        let (sol, lin, _) = self.path().linearised(Vec3::ZERO, point, opts)?;
        let d = sol.direction;
        if !(d.z > 0.0) {
            return Err(NoPath::Unreachable);
        }
        let Pinhole { fx, fy, cx, cy } = self.pinhole;
        let (ix, iy) = (d.x / d.z, d.y / d.z);
        // d(pixel) / d(direction), then through the solve's d(direction) / d(point).
        let gx = Vec3::new(fx / d.z, 0.0, -fx * ix / d.z);
        let gy = Vec3::new(0.0, fy / d.z, -fy * iy / d.z);
        let jd = lin.direction_by_point().transpose();
        // The port's parameters through the chain's linearisation: its plane points, its normal
        // (the path's `u`: the points lie beyond the port) and its indices.
        let pixel_of = |c: &Change| {
            let dd = lin.tangent(c).direction;
            Vec2::new(gx.dot(dd), gy.dot(dd))
        };
        let n = self.normal;
        let moved = |inner: Vec3, outer: Vec3, normal: Vec3| {
            let mut c = Change {
                normal,
                ..Change::default()
            };
            c.plane_points[0] = inner;
            c.plane_points[1] = outer;
            pixel_of(&c)
        };
        let (t1, t2) = n.any_orthonormal_pair();
        let far = self.distance + self.thickness;
        let index = |i: usize| {
            let mut c = Change::default();
            c.indices[i] = 1.0;
            pixel_of(&c)
        };
        Ok(Projection {
            pixel: Vec2::new(fx * ix + cx, fy * iy + cy),
            by_point: [jd * gx, jd * gy],
            by_port: PortGradients {
                distance: moved(n, n, Vec3::ZERO),
                thickness: moved(Vec3::ZERO, n, Vec3::ZERO),
                tilt: [
                    moved(self.distance * t1, far * t1, t1),
                    moved(self.distance * t2, far * t2, t2),
                ],
                tilt_axes: [t1, t2],
                indices: [index(0), index(1), index(2)],
            },
            solution: sol,
        })
    }

    /// The ray in the water that a pixel sees: its camera ray refracted through both faces.
    ///
    /// Errors: a non-finite pixel; [`NoPath::TotalInternalReflection`] for a pixel whose ray is
    /// totally reflected in the port, [`NoPath::MissedInterface`] for one whose ray runs along or
    /// away from a tilted port (beyond the housing's field of view).
    pub fn unproject(&self, pixel: Vec2) -> Result<WaterRay, NoPath> {
        if !pixel.is_finite() {
            return Err(InvalidInput::NonFinite.into());
        }
        let Pinhole { fx, fy, cx, cy } = self.pinhole;
        let d = Vec3::new((pixel.x - cx) / fx, (pixel.y - cy) / fy, 1.0).normalize();
        let t = trace(&self.path(), Vec3::ZERO, d, FresnelModel::Off)?;
        Ok(WaterRay {
            origin: t.origin,
            direction: t.direction,
        })
    }
}
