//! The glass primitives' rows of the stability table: cuboid, cylinder and sphere on random
//! geometry and on their extreme cases. Instances come from eye rays split at every surface by the
//! independent oracle (`vitreous-oracle`), so a path of the class exists by construction; the
//! check follows the solved eye ray through the primitive with the oracle (on the finite glass, or
//! where the ray leaves it within rounding of an edge, on the surfaces the solver extends, which
//! the row counts).
use vitreous_core::f64::{Cuboid, Cylinder, Plane, Polyhedron, Solution, Sphere, Vec3, Wall};
use vitreous_core::{ClassKey, ClassOptions, ClassSet, FresnelModel, Interaction, SolveOptions};
use vitreous_oracle::convert::{key as key_of, steps};
use vitreous_oracle::{Extended, Fresnel, Judged, Model, Oracle, branches, judge};

use super::{Expect, Instance, Rng};

/// A glass primitive of the table.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Copy, Debug)]
pub enum Prim {
    /// A convex polyhedron.
    Polyhedron(Polyhedron),
    /// A box.
    Cuboid(Cuboid),
    /// A cylinder, solid or hollow.
    Cylinder(Cylinder),
    /// A ball.
    Sphere(Sphere),
}

impl Prim {
    /// Solves in f64.
    pub fn solve(&self, key: &ClassKey, eye: Vec3, point: Vec3, opts: &SolveOptions) -> Solution {
        match self {
            Prim::Polyhedron(q) => q.solve(eye, point, key, opts),
            Prim::Cuboid(c) => c.solve(eye, point, key, opts),
            Prim::Cylinder(c) => c.solve(eye, point, key, opts),
            Prim::Sphere(s) => s.solve(eye, point, key, opts),
        }
    }

    /// Solves with the f32 twin, in coordinates relative to `origin`; the answer back in f64
    /// (`V`, `d`), with the f32-traced relative misses of its own ray and of `d64` rounded to f32.
    pub fn solve32(
        &self,
        key: &ClassKey,
        origin: Vec3,
        point: Vec3,
        d64: Vec3,
        opts: &SolveOptions,
    ) -> Option<(Vec3, Vec3, f64, f64)> {
        use vitreous_core::f32 as s;
        let p32 = (point - origin).as_vec3();
        let e32 = s::Vec3::ZERO;
        fn finish<G: s::glass::Glass>(
            g: &G,
            sol: s::Solution,
            key: &ClassKey,
            origin: Vec3,
            p32: s::Vec3,
            d64: Vec3,
        ) -> Option<(Vec3, Vec3, f64, f64)> {
            let miss = |d: s::Vec3| {
                s::glass::follow(g, key, s::Vec3::ZERO, d, FresnelModel::Off)
                    .map(|f| f.traced.relative_miss(p32, s::Vec3::ZERO) as f64)
                    .unwrap_or(f64::INFINITY)
            };
            sol.is_solved().then(|| {
                (
                    sol.virtual_vertex.as_dvec3() + origin,
                    sol.direction.as_dvec3(),
                    miss(sol.direction),
                    miss(d64.as_vec3()),
                )
            })
        }
        match self {
            Prim::Polyhedron(q) => {
                let g = vitreous_core::twin::polyhedron(q, origin).ok()?;
                finish(&g, g.solve(e32, p32, key, opts), key, origin, p32, d64)
            }
            Prim::Cuboid(c) => {
                let g = vitreous_core::twin::cuboid(c, origin).ok()?;
                finish(&g, g.solve(e32, p32, key, opts), key, origin, p32, d64)
            }
            Prim::Cylinder(c) => {
                let g = vitreous_core::twin::cylinder(c, origin).ok()?;
                let sol = g.solve(e32, p32, key, opts);
                if is_wall_class(key) {
                    finish(&s::cylinder::Walls(&g), sol, key, origin, p32, d64)
                } else {
                    finish(&g, sol, key, origin, p32, d64)
                }
            }
            Prim::Sphere(b) => {
                let g = vitreous_core::twin::sphere(b, origin).ok()?;
                finish(&g, g.solve(e32, p32, key, opts), key, origin, p32, d64)
            }
        }
    }

    /// The oracle's judgement of the eye ray `d` through the class against `point`: on the finite
    /// primitive, or else on the surfaces the solver extends (`true` then).
    pub fn judged(&self, key: &ClassKey, eye: Vec3, point: Vec3, d: Vec3) -> Option<(Judged, bool)> {
        let steps = steps(key);
        let finite = judge(&self.oracle(), &steps, eye, d, point, Fresnel::Exact)
            .ok()
            .filter(|j| j.followed.reaches(point, eye, 1e-3));
        finite.map(|j| (j, false)).or_else(|| {
            let j = self
                .extended(key)?
                .judge(&steps, eye, d, point, Fresnel::Exact)
                .ok()?;
            Some((j, true))
        })
    }

    /// The relative miss of the eye ray `d` through the class ([`Prim::judged`]; infinite where
    /// it does not take the class).
    pub fn miss(&self, key: &ClassKey, eye: Vec3, point: Vec3, d: Vec3) -> f64 {
        self.judged(key, eye, point, d)
            .map_or(f64::INFINITY, |(j, _)| j.miss)
    }

    /// The oracle's glass.
    pub fn oracle(&self) -> vitreous_oracle::Glass {
        match self {
            Prim::Polyhedron(q) => q.oracle(),
            Prim::Cuboid(c) => c.oracle(),
            Prim::Cylinder(c) => c.oracle(),
            Prim::Sphere(s) => s.oracle(),
        }
    }

    /// Where the solver answers a class (see [`Extended`]).
    pub fn extended(&self, key: &ClassKey) -> Option<Model> {
        match self {
            Prim::Polyhedron(q) => q.extended(key),
            Prim::Cuboid(c) => c.extended(key),
            Prim::Cylinder(c) => c.extended(key),
            Prim::Sphere(s) => s.extended(key),
        }
    }

    /// The primitive's size (the f32 deviation's scale where the path is shorter).
    pub fn size(&self) -> f64 {
        match self {
            Prim::Polyhedron(q) => {
                let (lo, hi) = q.bounds();
                (hi - lo).max_element()
            }
            Prim::Cuboid(c) => 2.0 * c.half.iter().fold(0.0f64, |a, &h| a.max(h)),
            Prim::Cylinder(c) => c.radius.max(c.height),
            Prim::Sphere(s) => s.radius,
        }
    }

    fn classes(&self, eye: Vec3) -> Option<ClassSet> {
        let opts = ClassOptions {
            inside: true,
            min_weight: 0.0,
            ..ClassOptions::default()
        };
        match self {
            Prim::Polyhedron(q) => q.classes(eye, &opts).ok(),
            Prim::Cuboid(c) => c.classes(eye, &opts).ok(),
            Prim::Cylinder(c) => c.classes(eye, &opts).ok(),
            Prim::Sphere(s) => s.classes(eye, &opts).ok(),
        }
    }
}

fn is_wall_class(key: &ClassKey) -> bool {
    key.events().all(|e| e.0 <= 1)
}

/// Instances from the eye rays `dirs`, split by the oracle: every branch that leaves the
/// primitive gives one, with the point a random distance beyond the exit; with `inside`, points
/// inside the glass on the way too. A wall class of a cylinder gives one where the solver's model
/// (the walls without end) takes the ray to the point too.
fn from_rays(rng: &Rng, prim: Prim, eye: Vec3, dirs: &[Vec3], inside: bool, out: &mut Vec<Instance>) {
    let Some(set) = prim.classes(eye) else {
        return;
    };
    let size = prim.size();
    let glass = prim.oracle();
    for &dir in dirs {
        for b in branches(&glass, eye, dir, 4, 0.0, Fresnel::Exact) {
            let Some(key) = key_of(&b.steps).filter(|k| !k.is_empty() && set.find(k).is_some()) else {
                continue;
            };
            let mut push = |key: ClassKey, point: Vec3| {
                if let (Prim::Cylinder(_), true) = (prim, is_wall_class(&key)) {
                    let modelled = prim
                        .extended(&key)
                        .and_then(|m| m.follow(&steps(&key), eye, dir, Fresnel::Off).ok());
                    if !modelled.is_some_and(|f| f.reaches(point, eye, 1e-9)) {
                        return;
                    }
                }
                out.push(Instance::primitive(prim, key, eye, point, Expect::Solvable));
            };
            if b.escaped {
                push(key, b.origin + rng.log_range(1e-3, 10.0) * size * b.direction);
            }
            if inside {
                // The same ray inside the glass, just after its first refraction.
                let first = key_of(&b.steps[..1]).filter(|k| k.ends_in_glass());
                if let Some(k) = first {
                    if let Ok(f) = vitreous_oracle::follow(&glass, &b.steps[..1], eye, dir, Fresnel::Off) {
                        if let Some(t) = f.next {
                            push(k, f.origin + rng.range(0.05, 0.95) * t * f.direction);
                        }
                    }
                }
            }
        }
    }
}

/// Eye rays from `eye` at random points of a box around `center`.
fn aims(rng: &Rng, eye: Vec3, center: Vec3, half: f64, count: usize) -> Vec<Vec3> {
    (0..count)
        .map(|_| {
            let t = Vec3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0));
            (center + half * t - eye).normalize()
        })
        .collect()
}

fn random_cube(rng: &Rng, n: f64) -> Cuboid {
    let a0 = rng.unit_vector();
    let (a1, a2) = a0.any_orthonormal_pair();
    let half = [
        rng.log_range(0.1, 3.0),
        rng.log_range(0.1, 3.0),
        rng.log_range(0.1, 3.0),
    ];
    let center = Vec3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0));
    Cuboid::new(center, [a0, a1, a2], half, n, 1.0).expect("a valid box")
}

fn cubes(rng: &Rng, n: impl Fn(&Rng) -> f64, inside: bool) -> Vec<Instance> {
    let mut out = Vec::new();
    for _ in 0..60 {
        let c = random_cube(rng, n(rng));
        let r = c.half.iter().fold(0.0f64, |a, &h| a.max(h));
        let eye = c.center + rng.unit_vector() * r * rng.range(2.0, 20.0);
        if c.oracle().contains(eye) {
            continue;
        }
        let dirs = aims(rng, eye, c.center, r, 8);
        from_rays(rng, Prim::Cuboid(c), eye, &dirs, inside, &mut out);
    }
    out
}

pub(super) fn build_cube_random(rng: &Rng) -> Vec<Instance> {
    cubes(rng, |r| r.range(1.05, 3.0), false)
}
pub(super) fn build_cube_ior_1_0(rng: &Rng) -> Vec<Instance> {
    cubes(rng, |_| 1.0, false)
}
pub(super) fn build_cube_ior_1_33(rng: &Rng) -> Vec<Instance> {
    cubes(rng, |_| 1.33, false)
}
pub(super) fn build_cube_ior_2_42(rng: &Rng) -> Vec<Instance> {
    cubes(rng, |_| 2.42, false)
}
pub(super) fn build_cube_inside(rng: &Rng) -> Vec<Instance> {
    let mut v = cubes(rng, |r| r.range(1.1, 2.5), true);
    v.retain(|i| i.key().is_some_and(|k| k.ends_in_glass()));
    v
}

/// The eye `1e-6` of the box's size from a face (outside), looking in at random.
pub(super) fn build_cube_eye_near_face(rng: &Rng) -> Vec<Instance> {
    let mut out = Vec::new();
    for _ in 0..60 {
        let c = random_cube(rng, rng.range(1.1, 2.5));
        let f = (rng.next_u64() % 6) as u8;
        let face = c.face(f);
        let (u, v) = face.normal.any_orthonormal_pair();
        let (axis, _) = vitreous_core::f64::cuboid::face_axis(f);
        let h = c.half[(axis + 1) % 3].min(c.half[(axis + 2) % 3]);
        let eye = face.point + 1e-6 * c.half[axis] * face.normal + rng.range(-0.5, 0.5) * h * (u + v);
        let dirs: Vec<Vec3> = (0..8)
            .map(|_| {
                let t = rng.range(-1.0, 1.0) * u + rng.range(-1.0, 1.0) * v;
                (-face.normal + 0.8 * t).normalize()
            })
            .collect();
        from_rays(rng, Prim::Cuboid(c), eye, &dirs, false, &mut out);
    }
    out
}

/// Rays at 89.9 degrees to each face: the eye low over the face's plane, far out.
pub(super) fn build_cube_grazing(rng: &Rng) -> Vec<Instance> {
    let mut out = Vec::new();
    for f in 0..6u8 {
        for _ in 0..10 {
            let c = random_cube(rng, rng.range(1.1, 2.5));
            let face = c.face(f);
            let (u, _) = face.normal.any_orthonormal_pair();
            let angle = (89.9f64).to_radians();
            let d = (-face.normal * angle.cos() + u * angle.sin()).normalize();
            let target =
                face.point + rng.range(-0.3, 0.3) * c.half[vitreous_core::f64::cuboid::face_axis(f).0] * u;
            let eye = target - 10.0 * c.half.iter().fold(0.0f64, |a, &h| a.max(h)) * d;
            from_rays(rng, Prim::Cuboid(c), eye, &[d], false, &mut out);
        }
    }
    out
}

/// Points exactly on the edges and corners of the face a transmitted ray leaves by: traced
/// backward from the point into the glass and out through the entry face.
pub(super) fn build_cube_edges_corners(rng: &Rng) -> Vec<Instance> {
    let mut out = Vec::new();
    let c = Cuboid::axis_aligned(Vec3::new(0.2, -0.1, 0.3), [1.0, 0.7, 1.3], 1.5, 1.0).expect("a box");
    let top = c.face(2);
    let key = ClassKey::from_events(&[(2, Interaction::Refract), (3, Interaction::Refract)]).unwrap();
    for _ in 0..120 {
        // A corner, or a point on an edge, of the bottom face.
        let sx = if rng.unit() < 0.5 { -1.0 } else { 1.0 };
        let sz = if rng.unit() < 0.5 { -1.0 } else { 1.0 };
        let (fx, fz) = match rng.next_u64() % 3 {
            0 => (sx, sz),
            1 => (sx, rng.range(-1.0, 1.0)),
            _ => (rng.range(-1.0, 1.0), sz),
        };
        let p = c.center + Vec3::new(fx * c.half[0], -c.half[1], fz * c.half[2]);
        // Backward: up into the glass, to the top face, out into the air.
        let up = Vec3::new(rng.range(-0.3, 0.3), 1.0, rng.range(-0.3, 0.3)).normalize();
        let Some(t) = top.intersect(p, up) else { continue };
        let q = p + t * up;
        let ql = c.local(q);
        if ql.x.abs() >= c.half[0] || ql.z.abs() >= c.half[2] {
            continue;
        }
        let Some(out_dir) = vitreous_core::f64::snell::refract(up, top.normal, c.n_glass, c.n_medium) else {
            continue;
        };
        let eye = q + rng.range(1.0, 10.0) * out_dir.normalize();
        out.push(Instance::primitive(
            Prim::Cuboid(c),
            key,
            eye,
            p,
            Expect::Solvable,
        ));
    }
    out
}

/// Points in front of the entry face asked through a transmission class: no path.
pub(super) fn build_cube_no_solution(rng: &Rng) -> Vec<Instance> {
    let c = Cuboid::axis_aligned(Vec3::ZERO, [1.0, 1.0, 1.0], 1.5, 1.0).expect("a box");
    let key = ClassKey::from_events(&[(2, Interaction::Refract), (3, Interaction::Refract)]).unwrap();
    (0..60)
        .map(|_| {
            let eye = Vec3::new(rng.range(-2.0, 2.0), rng.range(3.0, 6.0), rng.range(-2.0, 2.0));
            let point = Vec3::new(rng.range(-2.0, 2.0), rng.range(1.01, 2.9), rng.range(-2.0, 2.0));
            Instance::primitive(Prim::Cuboid(c), key, eye, point, Expect::NoPath)
        })
        .collect()
}

/// A random convex polyhedron: a random box cut by `cuts` random planes, each at a random depth
/// below the solid's extent in its direction (a cut that would leave nothing is skipped).
fn random_polyhedron(rng: &Rng, n: f64, cuts: usize) -> Polyhedron {
    let c = random_cube(rng, n);
    let planes: Vec<Plane> = (0..6).map(|f| c.face(f)).collect();
    let mut q = Polyhedron::new(&planes, n, 1.0).expect("a box is a polyhedron");
    for _ in 0..cuts {
        let dir = rng.unit_vector();
        let reach = q
            .corners()
            .iter()
            .map(|k| (k.point - q.center()).dot(dir))
            .fold(f64::MIN, f64::max);
        let plane = Plane::new(q.center() + rng.range(0.3, 0.95) * reach * dir, dir).expect("a plane");
        if let Ok(next) = q.cut(plane) {
            q = next;
        }
    }
    q
}

fn polyhedra(rng: &Rng, n: impl Fn(&Rng) -> f64, cuts: usize) -> Vec<Instance> {
    let mut out = Vec::new();
    for _ in 0..40 {
        let q = random_polyhedron(rng, n(rng), cuts);
        let (lo, hi) = q.bounds();
        let r = 0.5 * (hi - lo).length();
        let eye = q.center() + rng.unit_vector() * r * rng.range(2.0, 20.0);
        if q.oracle().contains(eye) {
            continue;
        }
        let dirs = aims(rng, eye, q.center(), 0.6 * r, 8);
        from_rays(rng, Prim::Polyhedron(q), eye, &dirs, false, &mut out);
    }
    out
}

pub(super) fn build_polyhedron_random(rng: &Rng) -> Vec<Instance> {
    polyhedra(rng, |r| r.range(1.05, 3.0), 6)
}

/// A gem: a box cut by 24 planes, diamond's index (2.42): total reflections inside.
pub(super) fn build_gem_ior_2_42(rng: &Rng) -> Vec<Instance> {
    let mut v = polyhedra(rng, |_| 2.42, 24);
    v.retain(|i| i.key().is_some_and(|k| k.len() >= 3));
    v
}

/// An equilateral prism (n = 1.5) near its minimum deviation: eye rays within a few hundredths
/// of a radian of the symmetric angle of incidence, `sin i = n sin 30`, on one side face, from
/// 1 to 100 prism sizes away; the instances of the two refractions through the side faces
/// (f2 > f1), the point on the traced ray beyond the other face.
pub(super) fn build_prism_minimum_deviation(rng: &Rng) -> Vec<Instance> {
    let s = 3f64.sqrt() / 2.0;
    let planes = [
        Plane::new(Vec3::ZERO, -Vec3::Y),
        Plane::new(Vec3::new(0.5, 0.0, 0.0), Vec3::new(s, 0.5, 0.0)),
        Plane::new(Vec3::new(-0.5, 0.0, 0.0), Vec3::new(-s, 0.5, 0.0)),
        Plane::new(Vec3::new(0.0, 0.0, 1.0), Vec3::Z),
        Plane::new(Vec3::new(0.0, 0.0, -1.0), -Vec3::Z),
    ]
    .map(|p| p.expect("a plane"));
    let prism = Polyhedron::new(&planes, 1.5, 1.0).expect("a prism");
    let tilt = 0.75f64.asin() - std::f64::consts::FRAC_PI_6;
    let key = ClassKey::from_events(&[(2, Interaction::Refract), (1, Interaction::Refract)]).unwrap();
    let mut out = Vec::new();
    for _ in 0..60 {
        let a = tilt + rng.range(-0.03, 0.03);
        let d_in = Vec3::new(a.cos(), a.sin(), rng.range(-0.02, 0.02)).normalize();
        let y = rng.range(0.2, 0.5);
        let entry = Vec3::new(-0.5 + y / (2.0 * s), y, rng.range(-0.5, 0.5));
        let eye = entry - rng.log_range(1.0, 100.0) * d_in;
        from_rays(rng, Prim::Polyhedron(prism), eye, &[d_in], false, &mut out);
    }
    out.retain(|i| i.key() == Some(key));
    out
}

/// Rays at 89.9 degrees to a face of a random polyhedron.
pub(super) fn build_polyhedron_grazing(rng: &Rng) -> Vec<Instance> {
    let mut out = Vec::new();
    for _ in 0..40 {
        let q = random_polyhedron(rng, rng.range(1.1, 2.5), 6);
        let polys = q.face_polygons();
        let f = (rng.next_u64() as usize) % polys.len();
        let mid = polys[f].iter().sum::<Vec3>() / polys[f].len() as f64;
        let face = q.face(f as u8);
        let (u, _) = face.normal.any_orthonormal_pair();
        let angle = 89.9f64.to_radians();
        let d = (-face.normal * angle.cos() + u * angle.sin()).normalize();
        let (lo, hi) = q.bounds();
        let eye = mid - 10.0 * (hi - lo).length() * d;
        from_rays(rng, Prim::Polyhedron(q), eye, &[d], false, &mut out);
    }
    out
}

/// Eye rays aimed within 1e-6 of the polyhedron's size at its corners.
pub(super) fn build_polyhedron_corners(rng: &Rng) -> Vec<Instance> {
    let mut out = Vec::new();
    for _ in 0..40 {
        let q = random_polyhedron(rng, rng.range(1.1, 2.5), 6);
        let (lo, hi) = q.bounds();
        let size = (hi - lo).length();
        let eye = q.center() + rng.unit_vector() * size * rng.range(2.0, 10.0);
        if q.oracle().contains(eye) {
            continue;
        }
        let dirs: Vec<Vec3> = q
            .corners()
            .iter()
            .take(8)
            .map(|k| (k.point + 1e-6 * size * rng.unit_vector() - eye).normalize())
            .collect();
        from_rays(rng, Prim::Polyhedron(q), eye, &dirs, false, &mut out);
    }
    out
}

fn random_cylinder(rng: &Rng, n: f64, hollow: bool) -> Cylinder {
    let axis = rng.unit_vector();
    let r = rng.log_range(0.2, 3.0);
    let h = rng.log_range(0.3, 6.0);
    let wall = hollow.then(|| Wall {
        thickness: rng.range(0.05, 0.5) * r,
        bottom: if rng.unit() < 0.5 {
            0.0
        } else {
            rng.range(0.05, 0.3) * h
        },
    });
    Cylinder::new(
        Vec3::new(rng.range(-1.0, 1.0), 0.1, -0.3),
        axis,
        h,
        r,
        wall,
        n,
        1.0,
    )
    .expect("a cylinder")
}

/// An eye outside the footprint of the cylinder.
fn cylinder_eye(rng: &Rng, c: &Cylinder, near: f64, far: f64) -> Vec3 {
    let (u, v) = c.axis.any_orthonormal_pair();
    let a = rng.range(0.0, std::f64::consts::TAU);
    let side = u * a.cos() + v * a.sin();
    c.base + c.axis * rng.range(-0.5, 1.5) * c.height + side * c.radius * rng.range(near, far)
}

fn cylinders(rng: &Rng, n: impl Fn(&Rng) -> f64, inside: bool) -> Vec<Instance> {
    let mut out = Vec::new();
    for i in 0..60 {
        let c = random_cylinder(rng, n(rng), i % 2 == 1);
        let eye = cylinder_eye(rng, &c, 1.2, 12.0);
        if c.oracle().encloses(eye) {
            continue;
        }
        let dirs = aims(
            rng,
            eye,
            c.base + 0.5 * c.height * c.axis,
            c.radius.max(0.5 * c.height),
            8,
        );
        from_rays(rng, Prim::Cylinder(c), eye, &dirs, inside, &mut out);
    }
    out
}

pub(super) fn build_cylinder_random(rng: &Rng) -> Vec<Instance> {
    cylinders(rng, |r| r.range(1.05, 3.0), false)
}
pub(super) fn build_cylinder_ior_1_0(rng: &Rng) -> Vec<Instance> {
    cylinders(rng, |_| 1.0, false)
}
pub(super) fn build_cylinder_ior_1_33(rng: &Rng) -> Vec<Instance> {
    cylinders(rng, |_| 1.33, false)
}
pub(super) fn build_cylinder_ior_2_42(rng: &Rng) -> Vec<Instance> {
    cylinders(rng, |_| 2.42, false)
}
pub(super) fn build_cylinder_inside(rng: &Rng) -> Vec<Instance> {
    let mut v = cylinders(rng, |r| r.range(1.1, 2.5), true);
    v.retain(|i| i.key().is_some_and(|k| k.ends_in_glass()));
    v
}

/// A drinking glass: the four refractions (outer in, inner out, inner in, outer out).
pub(super) fn build_cylinder_four_refractions(rng: &Rng) -> Vec<Instance> {
    let mut out = Vec::new();
    let four = ClassKey::from_events(&[
        (0, Interaction::Refract),
        (1, Interaction::Refract),
        (1, Interaction::Refract),
        (0, Interaction::Refract),
    ])
    .unwrap();
    for _ in 0..60 {
        let c = random_cylinder(rng, rng.range(1.3, 1.8), true);
        let eye = cylinder_eye(rng, &c, 2.0, 10.0);
        let dirs = aims(
            rng,
            eye,
            c.base + 0.5 * c.height * c.axis,
            0.5 * c.inner_radius(),
            8,
        );
        let mut v = Vec::new();
        from_rays(rng, Prim::Cylinder(c), eye, &dirs, false, &mut v);
        out.extend(v.into_iter().filter(|i| i.key() == Some(four)));
    }
    out
}

/// Points on the axis, inside the cup: seen through the outer and the inner wall.
pub(super) fn build_cylinder_point_on_axis(rng: &Rng) -> Vec<Instance> {
    let mut out = Vec::new();
    let key = ClassKey::from_events(&[(0, Interaction::Refract), (1, Interaction::Refract)]).unwrap();
    for _ in 0..60 {
        let c = random_cylinder(rng, rng.range(1.2, 2.0), true);
        let bottom = c.wall.map_or(0.0, |w| w.bottom);
        let point = c.base + c.axis * rng.range(bottom + 0.05 * c.height, 0.95 * c.height);
        // The eye at the point's height or near it, outside: the ray through the axis is the
        // one in the plane of the eye and the axis.
        let (u, _) = c.axis.any_orthonormal_pair();
        let eye = point + u * c.radius * rng.range(1.5, 10.0) + c.axis * rng.range(-0.2, 0.2) * c.height;
        if c.oracle().encloses(eye) {
            continue;
        }
        // Known to exist: the ray in the plane of the eye and the axis, refracted at normal
        // incidence in the cross-section, with its elevation matched to the point's height.
        out.push(Instance::primitive(
            Prim::Cylinder(c),
            key,
            eye,
            point,
            Expect::Solvable,
        ));
    }
    out
}

/// Rays grazing the outer wall, 1e-6 inside the silhouette.
pub(super) fn build_cylinder_silhouette(rng: &Rng) -> Vec<Instance> {
    let mut out = Vec::new();
    for i in 0..60 {
        let c = random_cylinder(rng, rng.range(1.1, 2.5), i % 2 == 1);
        let (u, v) = c.axis.any_orthonormal_pair();
        let z = rng.range(0.2, 0.8) * c.height;
        let dist = c.radius * rng.range(1.5, 10.0);
        let eye = c.base + c.axis * z + u * dist;
        let graze = (c.radius / dist).asin() * (1.0 - 1e-6);
        let side = if rng.unit() < 0.5 { 1.0 } else { -1.0 };
        let d = (-u * graze.cos() + side * v * graze.sin() + c.axis * rng.range(-0.05, 0.05)).normalize();
        from_rays(rng, Prim::Cylinder(c), eye, &[d], false, &mut out);
    }
    out
}

fn random_ball(rng: &Rng, n: f64) -> Sphere {
    Sphere::new(
        Vec3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)),
        rng.log_range(0.1, 5.0),
        n,
        1.0,
    )
    .expect("a ball")
}

fn balls(rng: &Rng, n: impl Fn(&Rng) -> f64, inside: bool) -> Vec<Instance> {
    let mut out = Vec::new();
    for _ in 0..60 {
        let b = random_ball(rng, n(rng));
        let eye = b.center + rng.unit_vector() * b.radius * rng.range(1.1, 20.0);
        let dirs = aims(rng, eye, b.center, b.radius, 8);
        from_rays(rng, Prim::Sphere(b), eye, &dirs, inside, &mut out);
    }
    out
}

pub(super) fn build_sphere_random(rng: &Rng) -> Vec<Instance> {
    balls(rng, |r| r.range(1.05, 3.0), false)
}
pub(super) fn build_sphere_ior_1_0(rng: &Rng) -> Vec<Instance> {
    balls(rng, |_| 1.0, false)
}
pub(super) fn build_sphere_inside(rng: &Rng) -> Vec<Instance> {
    let mut v = balls(rng, |r| r.range(1.1, 2.5), true);
    v.retain(|i| i.key().is_some_and(|k| k.ends_in_glass()));
    v
}

/// Rays grazing the ball, 1e-6 inside its silhouette.
pub(super) fn build_sphere_grazing(rng: &Rng) -> Vec<Instance> {
    let mut out = Vec::new();
    for _ in 0..60 {
        let b = random_ball(rng, rng.range(1.1, 2.5));
        let dir_to = rng.unit_vector();
        let dist = b.radius * rng.range(1.5, 10.0);
        let eye = b.center - dir_to * dist;
        let (u, _) = dir_to.any_orthonormal_pair();
        let graze = (b.radius / dist).asin() * (1.0 - 1e-6);
        let d = (dir_to * graze.cos() + u * graze.sin()).normalize();
        from_rays(rng, Prim::Sphere(b), eye, &[d], false, &mut out);
    }
    out
}

/// Points in front of the ball asked through the transmission: no path.
pub(super) fn build_sphere_no_solution(rng: &Rng) -> Vec<Instance> {
    let b = Sphere::new(Vec3::ZERO, 1.0, 1.5, 1.0).expect("a ball");
    let key = ClassKey::from_events(&[(0, Interaction::Refract), (0, Interaction::Refract)]).unwrap();
    (0..60)
        .map(|_| {
            let eye = Vec3::new(0.0, 0.0, rng.range(4.0, 10.0));
            let point = Vec3::new(rng.range(-0.3, 0.3), rng.range(-0.3, 0.3), rng.range(1.2, 3.5));
            Instance::primitive(Prim::Sphere(b), key, eye, point, Expect::NoPath)
        })
        .collect()
}

/// Checks one primitive instance into the row `r`.
pub(super) fn check(
    r: &mut super::CaseReport,
    case: &super::Case,
    inst: &Instance,
    prim: &Prim,
    key: &ClassKey,
    opts: &SolveOptions,
    worst_miss: &mut f64,
) {
    let (eye, point) = (inst.eye, inst.point);
    let s = prim.solve(key, eye, point, opts);
    r.max_iterations = r.max_iterations.max(s.iterations);
    r.conditioning(&s);
    if !s.is_finite() {
        r.false_solutions += 1;
        r.worst = format!("non-finite answer at eye {eye:?} point {point:?}");
        return;
    }
    match (inst.expect, s.is_solved()) {
        (Expect::NoPath, true) => {
            r.false_solutions += 1;
            r.worst = format!("claimed a path at eye {eye:?} point {point:?}");
        }
        (Expect::NoPath, false) => {}
        (Expect::Solvable, false) => {
            r.failures += 1;
            if *worst_miss < f64::INFINITY {
                r.worst = format!("{:?} at eye {eye:?} point {point:?}", s.status);
                *worst_miss = f64::INFINITY;
            }
        }
        (Expect::Solvable, true) => {
            let (miss, bound) = match prim.judged(key, eye, point, s.direction) {
                Some((j, extended)) => {
                    r.extended += usize::from(extended);
                    (j.miss, super::miss_bound(case.f64_bound, j.amplification))
                }
                None => (f64::INFINITY, case.f64_bound),
            };
            r.record_miss(miss, bound, case.f64_bound, inst, worst_miss);
            // The f32 twin, held to the bound where the problem is well conditioned.
            let scale = (point - eye).length();
            let delta = 1e-7 * scale * s.direction.any_orthonormal_vector();
            let s2 = prim.solve(key, eye, point + delta, opts);
            let kappa = (s2.direction - s.direction)
                .length()
                .max((s2.virtual_vertex - s.virtual_vertex).length() / scale)
                / 1e-7;
            let Some((v32, d32, own, reference)) = prim.solve32(key, eye, point, s.direction, opts) else {
                if kappa <= 30.0 && s.images <= 1 && case.f32_checked {
                    r.failures += 1;
                }
                return;
            };
            r.max_rel_miss_f32 = r.max_rel_miss_f32.max(prim.miss(key, eye, point, d32));
            let len = (s.virtual_vertex - eye).length();
            let dev = (v32 - s.virtual_vertex)
                .length()
                .max(len * (d32 - s.direction).length())
                / len.max(prim.size());
            // Within the f32 tracer's own noise of the f64 answer rounded to f32.
            let floor = own.is_finite() && own <= 4.0 * reference + 8.0 * f32::EPSILON as f64;
            if kappa > 30.0
                || s.images > 1
                || !s2.is_solved()
                || (dev > super::F32_BOUND.max(1e-6 * kappa) && floor)
            {
                r.f32_exempt += 1;
            } else {
                r.max_rel_dev_f32 = r
                    .max_rel_dev_f32
                    .max(dev / (1e-6 * kappa / super::F32_BOUND).max(1.0));
            }
        }
    }
}
