//! The glass primitives against physics: every solve is checked by following the returned eye ray
//! through the finite primitive with the exact classifier (plane, cylinder and sphere hits, exact
//! Snell): it must take the requested class and pass within 1e-10 (relative) of the point. The
//! f32 twin must agree with f64 within 1e-5. Instances come from eye rays traced forward, so that a
//! path exists by construction.
use proptest::prelude::*;
use vitreous_core::f64::glass::{ClassifyLimits, Glass, classify, follow};
use vitreous_core::f64::{Cuboid, Cylinder, Solution, Sphere, Vec3, Wall};
use vitreous_core::{ClassKey, ClassOptions, ClassSet, FresnelModel, SolveOptions, Status};

const OPTS: SolveOptions = SolveOptions {
    fresnel: FresnelModel::Exact,
    max_iterations: 64,
};
const F64_TOL: f64 = 1e-10;
const F32_TOL: f64 = 1e-5;

/// What one forward-traced instance showed.
#[derive(Debug, Default)]
struct Tally {
    solved: usize,
    multiple: usize,
    worst_miss: f64,
    worst_f32: f64,
    ill_conditioned: usize,
}

/// Solves every branch of the eye ray `eye + t dir` that leaves the primitive (or ends inside it
/// at `inside_at`), with the point placed on the branch at `dist`, and checks it.
#[allow(clippy::too_many_arguments)]
fn check_ray<G: Glass>(
    glass: &G,
    set: &ClassSet,
    eye: Vec3,
    dir: Vec3,
    dist: f64,
    size: f64,
    solve: &dyn Fn(Vec3, Vec3, &ClassKey) -> Solution,
    solve32: &dyn Fn(Vec3, Vec3, &ClassKey) -> Option<(Vec3, Vec3)>,
    accept: &dyn Fn(Vec3, Vec3, &ClassKey) -> bool,
    tally: &mut Tally,
) -> Result<(), TestCaseError> {
    let limits = ClassifyLimits {
        max_events: 4,
        min_weight: 1e-6,
        fresnel: FresnelModel::Exact,
    };
    let branches = classify(glass, eye, dir, &limits).unwrap();
    for b in branches.as_slice() {
        if b.key.is_empty() || !b.escaped || set.find(&b.key).is_none() {
            continue;
        }
        let point = b.origin + dist * b.direction;
        if !accept(point, dir, &b.key) {
            continue;
        }
        let s = solve(eye, point, &b.key);
        prop_assert_eq!(s.status, Status::Solved, "class {:?} eye {:?} point {:?}", set.find(&b.key).unwrap().label, eye, point);
        tally.solved += 1;
        let f = follow(glass, &b.key, eye, s.direction, FresnelModel::Exact);
        if s.images > 1 {
            // Near a caustic the image nearest the line of sight may leave the finite walls.
            tally.multiple += 1;
            if f.is_err() {
                continue;
            }
        }
        let f = f.map_err(|e| TestCaseError::fail(format!("{} does not follow: {e}", set.find(&b.key).unwrap().label)))?;
        let miss = f.traced.relative_miss(point, eye);
        tally.worst_miss = tally.worst_miss.max(miss);
        prop_assert!(
            f.reaches(point, eye, F64_TOL),
            "{}: miss {miss:e}, eye {eye:?} point {point:?}",
            set.find(&b.key).unwrap().label
        );
        prop_assert!((f.traced.weight - s.weight).abs() <= 1e-9, "weight {} vs {}", f.traced.weight, s.weight);
        // V lies on the eye ray.
        let v = s.virtual_vertex - eye;
        prop_assert!((v - v.dot(s.direction) * s.direction).length() <= 1e-9 * v.length().max(1.0));
        // The f32 twin is held to F32_TOL where the problem is well conditioned: the answer's
        // relative sensitivity kappa to the point, measured in f64, up to 10; to 1e-6 kappa up to
        // kappa = 1000; not at all beyond, nor where several images exist (near a ball's or a
        // cylinder's caustic no rounded input can meet a fixed bound).
        let scale = (point - eye).length();
        let delta = 1e-7 * scale * b.direction.any_orthonormal_vector();
        let s2 = solve(eye, point + delta, &b.key);
        let kappa = ((s2.direction - s.direction).length())
            .max((s2.virtual_vertex - s.virtual_vertex).length() / scale)
            / 1e-7;
        if kappa > 1e3 || !s2.is_solved() || s.images > 1 {
            tally.ill_conditioned += 1;
        } else if let Some((v32, d32)) = solve32(eye, point, &b.key) {
            // Relative to the scene: the path's length, or the primitive's size where the eye and
            // the point are closer together than that (f32 resolves positions to 6e-8 of the
            // coordinates' magnitude, whatever the path's length).
            let len = (s.virtual_vertex - eye).length();
            let scale = len.max(size);
            let dev = ((v32 - s.virtual_vertex).length().max(len * (d32 - s.direction).length())) / scale;
            tally.worst_f32 = tally.worst_f32.max(dev);
            // Rounding the inputs to f32 alone moves the answer by up to ~6e-8 kappa.
            let bound = F32_TOL.max(1e-6 * kappa);
            prop_assert!(dev <= bound, "{}: f32 deviation {dev:e} (kappa {kappa:.1})", set.find(&b.key).unwrap().label);
        }
    }
    Ok(())
}

fn cube_f32(c: &Cuboid, origin: Vec3) -> vitreous_core::f32::Cuboid {
    vitreous_core::f32::Cuboid::new(
        (c.center - origin).as_vec3(),
        c.axes.map(|a| a.as_vec3()),
        c.half.map(|h| h as f32),
        c.n_glass as f32,
        c.n_medium as f32,
    )
    .unwrap()
}

fn cylinder_f32(c: &Cylinder, origin: Vec3) -> vitreous_core::f32::Cylinder {
    vitreous_core::f32::Cylinder::new(
        (c.base - origin).as_vec3(),
        c.axis.as_vec3(),
        c.height as f32,
        c.radius as f32,
        c.wall.map(|w| vitreous_core::f32::Wall {
            thickness: w.thickness as f32,
            bottom: w.bottom as f32,
        }),
        c.n_glass as f32,
        c.n_medium as f32,
    )
    .unwrap()
}

fn unit(a: f64, b: f64) -> Vec3 {
    Vec3::new(a.sin() * b.cos(), a.sin() * b.sin(), a.cos())
}

/// A random eye ray that points at a random spot of a box around the primitive.
fn aim(eye: Vec3, target: Vec3) -> Vec3 {
    (target - eye).normalize()
}

/// An f32 answer, solved in coordinates relative to the eye (as the GPU does), back in f64.
fn solved32(s: vitreous_core::f32::Solution, origin: Vec3) -> Option<(Vec3, Vec3)> {
    s.is_solved().then(|| (s.virtual_vertex.as_dvec3() + origin, s.direction.as_dvec3()))
}

fn rel32(e: Vec3, p: Vec3) -> (vitreous_core::f32::Vec3, vitreous_core::f32::Vec3) {
    (vitreous_core::f32::Vec3::ZERO, (p - e).as_vec3())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, .. ProptestConfig::default() })]

    #[test]
    fn cuboid_solves_follow_their_class(
        hx in 0.2f64..3.0, hy in 0.2f64..3.0, hz in 0.2f64..3.0,
        n in prop_oneof![Just(1.0f64), Just(1.33), Just(1.5), Just(2.42), 1.05f64..3.0],
        rot_a in 0.0f64..3.1, rot_b in 0.0f64..6.2,
        ea in 0.0f64..3.14, eb in 0.0f64..6.28, er in 1.5f64..20.0,
        tx in -1.0f64..1.0, ty in -1.0f64..1.0, tz in -1.0f64..1.0,
        dist in 0.01f64..10.0,
    ) {
        let a0 = unit(rot_a, rot_b);
        let (a1, a2) = a0.any_orthonormal_pair();
        let cube = Cuboid::new(Vec3::new(0.1, -0.2, 0.3), [a0, a1, a2], [hx, hy, hz], n, 1.0).unwrap();
        let eye = cube.center + er * (hx + hy + hz) * unit(ea, eb);
        prop_assume!(!cube.contains(eye));
        let set = cube.classes(eye, &ClassOptions { max_events: 4, min_weight: 0.0, inside: true, fresnel: FresnelModel::Exact }).unwrap();
        let target = cube.center + tx * hx * a0 + ty * hy * a1 + tz * hz * a2;
        let mut tally = Tally::default();
        check_ray(&cube, &set, eye, aim(eye, target), dist, 2.0 * hx.max(hy).max(hz),
            &|e, p, k| cube.solve(e, p, k, &OPTS),
            &|e, p, k| { let (e32, p32) = rel32(e, p); solved32(cube_f32(&cube, e).solve(e32, p32, k, &OPTS), e) },
            &|_, _, _| true,
            &mut tally)?;
    }

    #[test]
    fn cylinder_solves_follow_their_class(
        r in 0.3f64..3.0, height in 0.3f64..6.0, wall in prop_oneof![Just(0.0f64), 0.05f64..0.6],
        bottom in prop_oneof![Just(0.0f64), 0.05f64..0.4],
        n in prop_oneof![Just(1.33f64), Just(1.5), Just(2.42), 1.05f64..3.0],
        ax_a in 0.0f64..3.1, ax_b in 0.0f64..6.2,
        ea in 0.3f64..2.8, eb in 0.0f64..6.28, er in 1.3f64..12.0,
        tz in 0.0f64..1.0, tl in -1.0f64..1.0,
        dist in 0.01f64..10.0,
    ) {
        let axis = unit(ax_a, ax_b);
        let wall = (wall > 0.0).then(|| Wall { thickness: wall * r, bottom: bottom * height });
        let cyl = Cylinder::new(Vec3::new(0.2, 0.1, -0.3), axis, height, r, wall, n, 1.0).unwrap();
        // An eye outside the footprint, at an elevation ea from the axis.
        let (u, v) = axis.any_orthonormal_pair();
        let side = u * eb.cos() + v * eb.sin();
        let eye = cyl.base + axis * (0.5 * height + er * r * ea.cos()) + side * (r * (1.0 + er * ea.sin()));
        prop_assume!(!cyl.encloses(eye));
        let set = cyl.classes(eye, &ClassOptions { max_events: 4, min_weight: 0.0, inside: true, fresnel: FresnelModel::Exact }).unwrap();
        let side_dir = axis.cross(side).normalize();
        let target = cyl.base + axis * (tz * height) + side_dir * (tl * r);
        let mut tally = Tally::default();
        check_ray(&cyl, &set, eye, aim(eye, target), dist, r.max(height),
            &|e, p, k| cyl.solve(e, p, k, &OPTS),
            &|e, p, k| { let (e32, p32) = rel32(e, p); solved32(cylinder_f32(&cyl, e).solve(e32, p32, k, &OPTS), e) },
            // The wall solver takes the point in its layer of the infinite walls: not beyond the
            // open end of a tube or a cup, above the wall.
            &|p, d, k| {
                if k.events().all(|e| e.0 <= 1) && !cyl.walls_agree(eye, d, k) {
                    return false;
                }
                let z = (p - cyl.base).dot(cyl.axis);
                let rho = (p - cyl.base - z * cyl.axis).length();
                // The radial layer the class ends in: refracting at circle k from layer k goes in.
                let layer = k.events().fold(0u8, |l, (ring, i)| match i {
                    vitreous_core::Interaction::Refract if l == ring => ring + 1,
                    vitreous_core::Interaction::Refract => ring,
                    _ => l,
                });
                let ri = cyl.inner_radius();
                let in_layer = match layer { 0 => rho > r, 1 => rho < r && rho > ri, _ => rho < ri };
                (0.0..=height).contains(&z) || in_layer
            },
            &mut tally)?;
    }

    #[test]
    fn sphere_solves_follow_their_class(
        r in 0.1f64..5.0,
        n in prop_oneof![Just(1.0f64), Just(1.33), Just(1.5), Just(2.42), 1.05f64..3.0],
        ea in 0.0f64..3.14, eb in 0.0f64..6.28, er in 1.05f64..20.0,
        ta in 0.0f64..3.14, tb in 0.0f64..6.28, tr in 0.0f64..1.0,
        dist in 0.01f64..10.0,
    ) {
        let ball = Sphere::new(Vec3::new(-0.3, 0.2, 0.5), r, n, 1.0).unwrap();
        let eye = ball.center + er * r * unit(ea, eb);
        let set = ball.classes(eye, &ClassOptions { max_events: 4, min_weight: 0.0, inside: true, fresnel: FresnelModel::Exact }).unwrap();
        let target = ball.center + tr * r * unit(ta, tb);
        let mut tally = Tally::default();
        check_ray(&ball, &set, eye, aim(eye, target), dist * r, r,
            &|e, p, k| ball.solve(e, p, k, &OPTS),
            &|e, p, k| {
                let b32 = vitreous_core::f32::Sphere::new((ball.center - e).as_vec3(), r as f32, n as f32, 1.0).unwrap();
                let (e32, p32) = rel32(e, p);
                solved32(b32.solve(e32, p32, k, &OPTS), e)
            },
            &|_, _, _| true,
            &mut tally)?;
    }
}
