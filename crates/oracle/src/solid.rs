//! The glass solids and where a line crosses their boundary.
//!
//! Each solid is a convex parry3d shape, or a difference of two (a drinking glass is a cylinder
//! minus its cup). parry's ray casts give the interval in which a line lies inside each convex
//! shape, and which face of it bounds the interval; the parameter is then refined on that face's
//! own equation (a plane, `|p_perp|^2 = r^2` for a wall, `|p - c|^2 = r^2` for a ball) by Newton
//! from parry's value, which for the cylinder (a GJK cast) is good to about 1e-8 only. A face whose
//! refined point lies off its finite patch gives way to the neighbouring face that holds it (a hit
//! within rounding of a rim).
//!
//! Surfaces are numbered as vitreous-core numbers them, so that a class's events can be compared:
//! a box's face `2 k` is `+axis k`, `2 k + 1` is `-axis k`; a cylinder's 0 outer wall, 1 inner wall,
//! 2 top (or rim), 3 bottom, 4 floor of the cup; a ball's surface is 0.

use glam::DVec3;
use parry3d_f64::math::{Point, Vector};
use parry3d_f64::query::{PointQuery, Ray, RayCast};
use parry3d_f64::shape::{Ball, ConvexPolyhedron, Cuboid, Cylinder};

/// A box's faces: `2 k` is `+axis k`, `2 k + 1` is `-axis k`.
pub fn box_face(axis: usize, positive: bool) -> u8 {
    (2 * axis + usize::from(!positive)) as u8
}
/// A cylinder's outer wall.
pub const OUTER: u8 = 0;
/// A hollow cylinder's inner wall.
pub const INNER: u8 = 1;
/// A cylinder's top face (the rim of a hollow one).
pub const TOP: u8 = 2;
/// A cylinder's bottom face.
pub const BOTTOM: u8 = 3;
/// The floor of a drinking glass's cup.
pub const FLOOR: u8 = 4;
/// The ends of a bore or of extended walls, which lie outside the glass and bound no crossing.
const BEYOND: u8 = u8::MAX;

/// The shape of a glass.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// A convex polyhedron: the half-spaces behind its planes, each `(point, outward unit normal)`;
    /// face `k` is plane `k`.
    Convex {
        /// The face planes.
        planes: Vec<(DVec3, DVec3)>,
    },
    /// A box: its centre, three orthonormal axes and the half extents along them.
    Box {
        /// The centre.
        center: DVec3,
        /// Orthonormal axes.
        axes: [DVec3; 3],
        /// Half extents, `> 0`.
        half: [f64; 3],
    },
    /// A cylinder standing on `base` along the unit `axis`: solid, or hollow with a wall of
    /// `thickness` and a solid bottom of `bottom` (0: a tube open at both ends).
    Cylinder {
        /// The centre of the bottom face.
        base: DVec3,
        /// The unit axis.
        axis: DVec3,
        /// The height.
        height: f64,
        /// The outer radius.
        radius: f64,
        /// `(thickness, bottom)` of a hollow cylinder.
        wall: Option<(f64, f64)>,
    },
    /// A cylinder's walls alone, extended far along the axis (no caps): the geometry that
    /// vitreous's wall solver models.
    Walls {
        /// A point on the axis.
        base: DVec3,
        /// The unit axis.
        axis: DVec3,
        /// The outer radius.
        radius: f64,
        /// The inner radius (0: a solid rod).
        inner: f64,
    },
    /// A ball.
    Ball {
        /// The centre.
        center: DVec3,
        /// The radius.
        radius: f64,
    },
}

/// Where a line crosses the boundary of a glass.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Crossing {
    /// The line parameter (the line's direction is unit).
    pub t: f64,
    /// The surface, numbered as in the module's documentation.
    pub surface: u8,
    /// The unit normal there, pointing out of the glass.
    pub normal: DVec3,
    /// `true` where the line enters the glass.
    pub entering: bool,
}

/// One face of a convex part, in the part's local frame (its axis along `y` for cylinders).
#[derive(Clone, Copy, Debug)]
enum Face {
    /// `y = level` (or `x`, `z` by `axis`), outward along `sign`; a cylinder's cap within
    /// `radius` of the axis, a box's face within the other half extents.
    Plane { axis: usize, sign: f64, level: f64 },
    /// `x^2 + z^2 = r^2`, `lo <= y <= hi`.
    Wall { r: f64, lo: f64, hi: f64 },
    /// `|p|^2 = r^2`.
    Sphere { r: f64 },
    /// `p . normal = offset`, outward along `normal`; its patch is where the other faces'
    /// half-spaces hold.
    Halfspace { normal: DVec3, offset: f64 },
}

/// A convex part of a solid: a parry shape in a local frame, with the faces that bound it.
#[derive(Clone, Debug)]
struct Part {
    shape: PartShape,
    /// The local frame: origin and orthonormal axes (local x, y, z).
    origin: DVec3,
    frame: [DVec3; 3],
    /// The surface number of each face, in the order of `faces`.
    faces: Vec<(Face, u8)>,
    /// The half extents of a box part, or (radius, half height) of a cylinder part.
    extent: [f64; 3],
    /// The bounding radius about `origin`.
    bound: f64,
    /// A cylinder without end, along its local `y` (the extended walls).
    endless: bool,
}

#[derive(Clone, Debug)]
enum PartShape {
    Convex(ConvexPolyhedron),
    Cuboid(Cuboid),
    Cylinder(Cylinder),
    Ball(Ball),
}

/// One end of the interval in which a line lies inside a part.
#[derive(Clone, Copy, Debug)]
struct End {
    t: f64,
    surface: u8,
    /// Outward from the part.
    normal: DVec3,
}

fn point(p: DVec3) -> Point<f64> {
    Point::new(p.x, p.y, p.z)
}

fn vector(v: DVec3) -> Vector<f64> {
    Vector::new(v.x, v.y, v.z)
}

fn dvec(v: &Vector<f64>) -> DVec3 {
    DVec3::new(v.x, v.y, v.z)
}

impl Part {
    fn local(&self, p: DVec3) -> DVec3 {
        let q = p - self.origin;
        DVec3::new(q.dot(self.frame[0]), q.dot(self.frame[1]), q.dot(self.frame[2]))
    }

    fn local_dir(&self, d: DVec3) -> DVec3 {
        DVec3::new(d.dot(self.frame[0]), d.dot(self.frame[1]), d.dot(self.frame[2]))
    }

    fn world_dir(&self, v: DVec3) -> DVec3 {
        self.frame[0] * v.x + self.frame[1] * v.y + self.frame[2] * v.z
    }

    fn cast(&self, ray: &Ray, max: f64) -> Option<(f64, DVec3)> {
        let hit = match &self.shape {
            PartShape::Convex(s) => s.cast_local_ray_and_get_normal(ray, max, true),
            PartShape::Cuboid(s) => s.cast_local_ray_and_get_normal(ray, max, true),
            PartShape::Cylinder(s) => s.cast_local_ray_and_get_normal(ray, max, true),
            PartShape::Ball(s) => s.cast_local_ray_and_get_normal(ray, max, true),
        }?;
        Some((hit.time_of_impact, dvec(&hit.normal)))
    }

    fn contains(&self, p: DVec3) -> bool {
        let q = point(self.local(p));
        match &self.shape {
            PartShape::Convex(s) => s.contains_local_point(&q),
            PartShape::Cuboid(s) => s.contains_local_point(&q),
            PartShape::Cylinder(s) => s.contains_local_point(&q),
            PartShape::Ball(s) => s.contains_local_point(&q),
        }
    }

    /// The interval of `o + t d` (unit `d`) inside the part, from parry's casts from far behind
    /// and far ahead, each end refined on its face.
    fn interval(&self, o: DVec3, d: DVec3) -> Option<(End, End)> {
        let mut lo = self.local(o);
        let ld = self.local_dir(d);
        if self.endless {
            // An endless cylinder: the finite one about the line's closest approach to the axis,
            // long enough to hold its chord (GJK loses digits on a needle of a cylinder, so it is
            // not made longer than that).
            let across = ld.x.hypot(ld.z);
            if across == 0.0 {
                return None;
            }
            let r = self.extent[0];
            let s = -(lo.x * ld.x + lo.z * ld.z) / (across * across);
            lo.y = -s * ld.y;
            let half = r * (1.0 + 4.0 * ld.y.abs() / across);
            let part = Part {
                shape: PartShape::Cylinder(Cylinder::new(half, r)),
                extent: [r, half, r],
                bound: r.hypot(half),
                endless: false,
                ..self.clone()
            };
            return part.interval_local(lo, ld);
        }
        self.interval_local(lo, ld)
    }

    fn interval_local(&self, lo: DVec3, ld: DVec3) -> Option<(End, End)> {
        let reach = lo.length() + 2.0 * self.bound + 1.0;
        let enter = self.cast_from(lo, ld, reach)?;
        let leave = self.cast_from(lo, -ld, reach)?;
        let enter = self.refine(lo, ld, enter.0, enter.1)?;
        let leave = self.refine(lo, ld, -leave.0, leave.1)?;
        Some((enter, leave))
    }

    /// Where the line `lo + t ld` first enters the part coming along `ld` from far behind: `t`
    /// and parry's normal. GJK's cast occasionally reports no hit for a line that crosses a
    /// cylinder (seen once in 10^5 lines): it is asked again from two other distances before the
    /// line is taken to miss.
    fn cast_from(&self, lo: DVec3, ld: DVec3, reach: f64) -> Option<(f64, DVec3)> {
        [1.0, 1.618, 2.5].into_iter().find_map(|k| {
            let far = k * reach;
            let ray = Ray::new(point(lo - far * ld), vector(ld));
            self.cast(&ray, 2.0 * far).map(|(t, n)| (t - far, n))
        })
    }

    /// The face nearest parry's normal `n` at `t`, refined by its own equation; where the refined
    /// point lies off the face's patch, the face that holds a point near `t` instead.
    fn refine(&self, lo: DVec3, ld: DVec3, t: f64, n: DVec3) -> Option<End> {
        let mut order: Vec<(f64, usize)> = self
            .faces
            .iter()
            .enumerate()
            .map(|(k, (f, _))| (-self.face_normal(f, lo + t * ld).dot(n), k))
            .collect();
        order.sort_by(|x, y| x.0.total_cmp(&y.0));
        let tol = 1e-9 * self.bound.max(1e-300);
        let mut fallback = None;
        for &(_, k) in &order {
            let (face, surface) = self.faces[k];
            let Some(tr) = self.solve_face(&face, lo, ld, t) else {
                continue;
            };
            let p = lo + tr * ld;
            let end = End {
                t: tr,
                surface,
                normal: self.world_dir(self.face_normal(&face, p)),
            };
            // Within GJK's accuracy of parry's parameter, and on the face's finite patch.
            if (tr - t).abs() > 1e-6 * (self.bound + t.abs()) {
                continue;
            }
            if self.on_patch(&face, p, tol) {
                return Some(end);
            }
            fallback.get_or_insert(end);
        }
        fallback
    }

    fn face_normal(&self, f: &Face, p: DVec3) -> DVec3 {
        match *f {
            Face::Plane { axis, sign, .. } => {
                let mut v = DVec3::ZERO;
                v[axis] = sign;
                v
            }
            Face::Wall { .. } => DVec3::new(p.x, 0.0, p.z).normalize_or_zero(),
            Face::Sphere { .. } => p.normalize_or_zero(),
            Face::Halfspace { normal, .. } => normal,
        }
    }

    /// The root of the face's equation along `lo + t ld` nearest `t0`.
    fn solve_face(&self, f: &Face, lo: DVec3, ld: DVec3, t0: f64) -> Option<f64> {
        match *f {
            Face::Plane { axis, level, .. } => (ld[axis] != 0.0).then(|| (level - lo[axis]) / ld[axis]),
            Face::Wall { r, .. } => {
                let q = DVec3::new(lo.x, 0.0, lo.z);
                let v = DVec3::new(ld.x, 0.0, ld.z);
                Some(newton(
                    |t| (q + t * v).length_squared() - r * r,
                    |t| 2.0 * (q + t * v).dot(v),
                    t0,
                ))
            }
            Face::Sphere { r } => Some(newton(
                |t| (lo + t * ld).length_squared() - r * r,
                |t| 2.0 * (lo + t * ld).dot(ld),
                t0,
            )),
            Face::Halfspace { normal, offset } => {
                let den = normal.dot(ld);
                (den != 0.0).then(|| (offset - normal.dot(lo)) / den)
            }
        }
    }

    fn on_patch(&self, f: &Face, p: DVec3, tol: f64) -> bool {
        match *f {
            Face::Plane { axis, .. } => match self.shape {
                PartShape::Cuboid(_) => (0..3).all(|j| j == axis || p[j].abs() <= self.extent[j] + tol),
                _ => p.x.hypot(p.z) <= self.extent[0] + tol,
            },
            Face::Wall { lo, hi, .. } => p.y >= lo - tol && p.y <= hi + tol,
            Face::Sphere { .. } => true,
            Face::Halfspace { .. } => self.faces.iter().all(|(g, _)| match *g {
                Face::Halfspace { normal, offset } => normal.dot(p) <= offset + tol,
                _ => true,
            }),
        }
    }
}

/// The corners of the convex polyhedron behind `planes` (local `(normal, offset)`): every point
/// on three planes that the others do not exclude.
fn convex_corners(planes: &[(DVec3, f64)]) -> Vec<DVec3> {
    let scale = planes.iter().map(|p| p.1.abs()).fold(1.0f64, f64::max);
    let mut out = Vec::new();
    for i in 0..planes.len() {
        for j in i + 1..planes.len() {
            for k in j + 1..planes.len() {
                let (a, b, c) = (planes[i], planes[j], planes[k]);
                let det = a.0.dot(b.0.cross(c.0));
                if det.abs() < 1e-9 {
                    continue;
                }
                let x = (a.1 * b.0.cross(c.0) + b.1 * c.0.cross(a.0) + c.1 * a.0.cross(b.0)) / det;
                if planes.iter().all(|p| p.0.dot(x) <= p.1 + 1e-9 * scale) {
                    out.push(x);
                }
            }
        }
    }
    out
}

/// Newton's method on `f` from `t0`, to the rounding floor: stops when a step no longer shrinks
/// `|f|` (a line tangent to the surface, where the slope vanishes, keeps the value it reached).
fn newton(f: impl Fn(f64) -> f64, df: impl Fn(f64) -> f64, t0: f64) -> f64 {
    let mut t = t0;
    let mut ft = f(t);
    for _ in 0..50 {
        let slope = df(t);
        if slope == 0.0 || !slope.is_finite() {
            break;
        }
        let next = t - ft / slope;
        let fnext = f(next);
        if fnext.is_nan() || fnext.abs() >= ft.abs() {
            break;
        }
        t = next;
        ft = fnext;
    }
    t
}

/// The faces of a cylindrical part from `lo` to `hi` along the axis: its wall (the outer wall
/// for extended walls, the inner wall for a bore) and its two ends.
fn bore(wall: u8, r: f64, lo: f64, lo_face: u8, hi: f64, hi_face: u8) -> Vec<(Face, u8)> {
    vec![
        (Face::Wall { r, lo, hi }, wall),
        (
            Face::Plane {
                axis: 1,
                sign: -1.0,
                level: lo,
            },
            lo_face,
        ),
        (
            Face::Plane {
                axis: 1,
                sign: 1.0,
                level: hi,
            },
            hi_face,
        ),
    ]
}

fn cylinder_part(base: DVec3, axis: DVec3, y0: f64, y1: f64, r: f64, faces: Vec<(Face, u8)>) -> Part {
    let (e0, e2) = axis.any_orthonormal_pair();
    let half = 0.5 * (y1 - y0);
    let origin = base + axis * (0.5 * (y0 + y1));
    // Faces are given in coordinates along the axis from `base`: shift them to the part's centre.
    let shift = 0.5 * (y0 + y1);
    let faces = faces
        .into_iter()
        .map(|(f, s)| {
            let f = match f {
                Face::Plane { axis, sign, level } => Face::Plane {
                    axis,
                    sign,
                    level: level - shift,
                },
                Face::Wall { r, lo, hi } => Face::Wall {
                    r,
                    lo: lo - shift,
                    hi: hi - shift,
                },
                other => other,
            };
            (f, s)
        })
        .collect();
    Part {
        shape: PartShape::Cylinder(Cylinder::new(half, r)),
        origin,
        frame: [e0, axis, e2],
        faces,
        extent: [r, half, r],
        bound: r.hypot(half),
        endless: false,
    }
}

/// A glass: its shape and indices, ready for ray casts.
#[derive(Clone, Debug)]
pub struct Glass {
    /// The shape.
    pub shape: Shape,
    /// The index of the glass.
    pub n_glass: f64,
    /// The index of the surrounding medium.
    pub n_medium: f64,
    /// The solid's convex hull.
    outer: Part,
    /// The part cut out of it (a cup or a tube's bore).
    hole: Option<Part>,
    scale: f64,
}

impl Glass {
    /// A glass of `shape` and index `n_glass` in a medium of index `n_medium`.
    pub fn new(shape: Shape, n_glass: f64, n_medium: f64) -> Self {
        let (outer, hole, scale) = match shape.clone() {
            Shape::Convex { planes } => {
                // About the corners' centroid, in the world's axes.
                let world: Vec<(DVec3, f64)> = planes.iter().map(|(p, n)| (*n, n.dot(*p))).collect();
                let corners = convex_corners(&world);
                let origin = corners.iter().sum::<DVec3>() / corners.len().max(1) as f64;
                let local: Vec<(DVec3, f64)> = world.iter().map(|(n, d)| (*n, d - n.dot(origin))).collect();
                let points: Vec<_> = corners.iter().map(|c| point(*c - origin)).collect();
                let hull = ConvexPolyhedron::from_convex_hull(&points)
                    .expect("a polyhedron's corners span a volume");
                let bound = corners.iter().map(|c| (*c - origin).length()).fold(0.0, f64::max);
                let part = Part {
                    shape: PartShape::Convex(hull),
                    origin,
                    frame: [DVec3::X, DVec3::Y, DVec3::Z],
                    faces: local
                        .iter()
                        .enumerate()
                        .map(|(k, (normal, offset))| {
                            (
                                Face::Halfspace {
                                    normal: *normal,
                                    offset: *offset,
                                },
                                k as u8,
                            )
                        })
                        .collect(),
                    extent: [bound; 3],
                    bound,
                    endless: false,
                };
                (part, None, 2.0 * bound)
            }
            Shape::Box { center, axes, half } => {
                let faces = (0..6)
                    .map(|f| {
                        let axis = f / 2;
                        let sign = if f % 2 == 0 { 1.0 } else { -1.0 };
                        (
                            Face::Plane {
                                axis,
                                sign,
                                level: sign * half[axis],
                            },
                            f as u8,
                        )
                    })
                    .collect();
                let bound = DVec3::from_array(half).length();
                let part = Part {
                    shape: PartShape::Cuboid(Cuboid::new(Vector::new(half[0], half[1], half[2]))),
                    origin: center,
                    frame: axes,
                    faces,
                    extent: half,
                    bound,
                    endless: false,
                };
                (part, None, bound)
            }
            Shape::Ball { center, radius } => {
                let part = Part {
                    shape: PartShape::Ball(Ball::new(radius)),
                    origin: center,
                    frame: [DVec3::X, DVec3::Y, DVec3::Z],
                    faces: vec![(Face::Sphere { r: radius }, 0)],
                    extent: [radius; 3],
                    bound: radius,
                    endless: false,
                };
                (part, None, radius)
            }
            Shape::Cylinder {
                base,
                axis,
                height,
                radius,
                wall,
            } => {
                let outer = cylinder_part(
                    base,
                    axis,
                    0.0,
                    height,
                    radius,
                    vec![
                        (
                            Face::Wall {
                                r: radius,
                                lo: 0.0,
                                hi: height,
                            },
                            OUTER,
                        ),
                        (
                            Face::Plane {
                                axis: 1,
                                sign: 1.0,
                                level: height,
                            },
                            TOP,
                        ),
                        (
                            Face::Plane {
                                axis: 1,
                                sign: -1.0,
                                level: 0.0,
                            },
                            BOTTOM,
                        ),
                    ],
                );
                // The bore reaches a height beyond the glass at its open end(s), so that it
                // opens the glass there.
                let hole = wall.map(|(thickness, bottom)| {
                    let ri = radius - thickness;
                    let (lo, lo_face) = if bottom > 0.0 {
                        (bottom, FLOOR)
                    } else {
                        (-height, BEYOND)
                    };
                    let hi = 2.0 * height;
                    cylinder_part(base, axis, lo, hi, ri, bore(INNER, ri, lo, lo_face, hi, BEYOND))
                });
                (outer, hole, radius.max(height))
            }
            Shape::Walls {
                base,
                axis,
                radius,
                inner,
            } => {
                let endless = |r: f64, surface: u8| {
                    let mut part = cylinder_part(base, axis, -r, r, r, vec![]);
                    part.faces = vec![(
                        Face::Wall {
                            r,
                            lo: f64::NEG_INFINITY,
                            hi: f64::INFINITY,
                        },
                        surface,
                    )];
                    part.endless = true;
                    part
                };
                let outer = endless(radius, OUTER);
                let hole = (inner > 0.0).then(|| endless(inner, INNER));
                (outer, hole, radius)
            }
        };
        Self {
            shape,
            n_glass,
            n_medium,
            outer,
            hole,
            scale,
        }
    }

    /// The size of the glass (the largest of its dimensions).
    pub fn scale(&self) -> f64 {
        self.scale
    }

    /// `true` when `p` is inside the glass (not in its cup or bore).
    pub fn contains(&self, p: DVec3) -> bool {
        self.outer.contains(p) && !self.hole.as_ref().is_some_and(|h| h.contains(p))
    }

    /// `true` when `p` is inside the solid's outer boundary (in the glass or in its cup).
    pub fn encloses(&self, p: DVec3) -> bool {
        self.outer.contains(p)
    }

    /// Every crossing of the line `o + t d` (`d` is normalised here) with the glass's boundary, in
    /// order of `t` (negative `t` included).
    pub fn crossings(&self, o: DVec3, d: DVec3) -> Vec<Crossing> {
        let d = d.normalize();
        let Some((a0, a1)) = self.outer.interval(o, d) else {
            return Vec::new();
        };
        let cross = |e: End, entering: bool, flip: bool| Crossing {
            t: e.t,
            surface: e.surface,
            normal: if flip { -e.normal } else { e.normal },
            entering,
        };
        let mut out = Vec::with_capacity(4);
        match self.hole.as_ref().and_then(|h| h.interval(o, d)) {
            None => {
                out.push(cross(a0, true, false));
                out.push(cross(a1, false, false));
            }
            Some((b0, b1)) => {
                let in_hole = |t: f64| t > b0.t && t < b1.t;
                let in_outer = |t: f64| t > a0.t && t < a1.t;
                if !in_hole(a0.t) {
                    out.push(cross(a0, true, false));
                }
                if in_outer(b0.t) {
                    out.push(cross(b0, false, true));
                }
                if in_outer(b1.t) {
                    out.push(cross(b1, true, true));
                }
                if !in_hole(a1.t) {
                    out.push(cross(a1, false, false));
                }
            }
        }
        out.sort_by(|x, y| x.t.total_cmp(&y.t));
        out
    }

    /// The first crossing of `o + t d` beyond `t = after`.
    pub fn next(&self, o: DVec3, d: DVec3, after: f64) -> Option<Crossing> {
        self.crossings(o, d).into_iter().find(|c| c.t > after)
    }

    /// The first crossing of `o + t d` ahead of a ray that starts on the surface `from`: that
    /// surface's own crossing within `after` of the start is the start itself; any other surface
    /// counts from `t > 0` (a ray leaving a face near an edge meets the next face at once).
    pub fn next_from(&self, o: DVec3, d: DVec3, from: Option<u8>, after: f64) -> Option<Crossing> {
        self.crossings(o, d)
            .into_iter()
            .find(|c| c.t > 0.0 && !(Some(c.surface) == from && c.t <= after))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-13 * (1.0 + a.abs())
    }

    #[test]
    fn a_box_is_crossed_at_its_faces() {
        let g = Glass::new(
            Shape::Box {
                center: DVec3::new(1.0, 2.0, 3.0),
                axes: [DVec3::X, DVec3::Y, DVec3::Z],
                half: [1.0, 2.0, 3.0],
            },
            1.5,
            1.0,
        );
        let c = g.crossings(DVec3::new(1.5, 10.0, 3.5), -DVec3::Y);
        assert_eq!(c.len(), 2);
        assert!(close(c[0].t, 6.0) && c[0].surface == box_face(1, true) && c[0].entering);
        assert!(close(c[1].t, 10.0) && c[1].surface == box_face(1, false) && !c[1].entering);
        assert_eq!(c[1].normal, -DVec3::Y);
    }

    #[test]
    fn a_tube_is_seen_into_through_its_open_end() {
        // A tube of radius 1, wall 0.2, height 2 along z; a ray down its bore at a slant meets the
        // inner wall from inside the bore, then leaves through the outer wall.
        let g = Glass::new(
            Shape::Cylinder {
                base: DVec3::ZERO,
                axis: DVec3::Z,
                height: 2.0,
                radius: 1.0,
                wall: Some((0.2, 0.0)),
            },
            1.5,
            1.0,
        );
        let o = DVec3::new(0.0, 0.0, 3.0);
        let d = DVec3::new(0.5, 0.0, -1.0).normalize();
        let c = g.crossings(o, d);
        assert_eq!(c.len(), 2, "{c:?}");
        assert_eq!(c[0].surface, INNER);
        assert!(c[0].entering);
        // x = 0.8 at t = 0.8 * sqrt(5) (x = t / sqrt(5)).
        assert!(close(c[0].t, 0.8 * 5f64.sqrt()), "{}", c[0].t);
        assert!((c[0].normal - DVec3::new(-1.0, 0.0, 0.0)).length() < 1e-12);
        assert_eq!(c[1].surface, OUTER);
        assert!(close(c[1].t, 5f64.sqrt()));
    }

    #[test]
    fn a_cup_has_a_floor() {
        let g = Glass::new(
            Shape::Cylinder {
                base: DVec3::ZERO,
                axis: DVec3::Z,
                height: 2.0,
                radius: 1.0,
                wall: Some((0.2, 0.5)),
            },
            1.5,
            1.0,
        );
        let c = g.crossings(DVec3::new(0.1, 0.0, 3.0), -DVec3::Z);
        let s: Vec<u8> = c.iter().map(|c| c.surface).collect();
        assert_eq!(s, [FLOOR, BOTTOM]);
        assert!(close(c[0].t, 2.5) && close(c[1].t, 3.0));
        assert_eq!(c[0].normal, DVec3::Z);
        assert!(g.contains(DVec3::new(0.1, 0.0, 0.25)));
        assert!(!g.contains(DVec3::new(0.1, 0.0, 1.0)));
        assert!(g.encloses(DVec3::new(0.1, 0.0, 1.0)));
    }
}
