//! The batch solvers against the one-point solvers they stand for: every answer of
//! `Slab::refraction_many`, `Path::solve_many` and the primitives' `solve_many` is the one-point
//! solve's, to a few ulps where the root's rounding differs (a different start, one square root
//! instead of three), bit for bit where the batch falls back to the one-point solve.
use vitreous_core::f64::{Cuboid, Path, Plane, Slab, Solution, Sphere, Vec3};
use vitreous_core::{ClassKey, FresnelModel, Interaction::*, SolveOptions, Status};

const OPTS: SolveOptions = SolveOptions {
    fresnel: FresnelModel::Exact,
    max_iterations: 64,
    vertex_only: false,
};

mod common;
use common::Rng;

/// The largest deviation of two answers, relative to the answer's scale and amplified by its
/// condition: `V` over `|V - E|`, the direction and the angles absolute; the weight absolute over
/// 1e-12 / (64 eps) (near grazing the reflectance's slope in the angle reaches 1e2 and more, and
/// the one-point solve weighs each face from its own ray's rounding). Infinite when the
/// statuses differ.
fn deviation(a: &Solution, b: &Solution, eye: Vec3) -> f64 {
    if a.status != b.status {
        return f64::INFINITY;
    }
    if a.status != Status::Solved {
        return 0.0;
    }
    let scale = (a.virtual_vertex - eye).length().max(f64::MIN_POSITIVE);
    let amplified = a.condition.max(1.0);
    ((a.virtual_vertex - b.virtual_vertex).length() / scale / amplified)
        .max((a.direction - b.direction).length() / amplified)
        .max((a.weight - b.weight).abs() * 64.0 * f64::EPSILON / 1e-12)
        .max((a.theta - b.theta).abs())
        .max((a.phi - b.phi).abs())
}

/// Points along a curve: neighbours, as along a mesh.
fn along(rng: &mut Rng, center: Vec3, spread: f64, count: usize) -> Vec<Vec3> {
    let (a, b, c) = (rng.unit() * 30.0, rng.unit() * 20.0, rng.unit() * 10.0);
    (0..count)
        .map(|i| {
            let t = i as f64 / count as f64;
            center + spread * Vec3::new((a * t).sin(), (b * t).cos(), (c * t).sin())
        })
        .collect()
}

#[test]
fn a_slab_batch_gives_the_one_point_answers() {
    let mut rng = Rng(0xba7c_4001);
    let (mut worst, mut compared, mut solved) = (0.0f64, 0, 0);
    let mut out = Vec::new();
    for _ in 0..400 {
        let normal = rng.vector(1.0).normalize();
        let thickness = rng.log_range(1e-3, 1e2);
        let (ng, nm) = if rng.unit() < 0.5 {
            (1.0 + 2.0 * rng.unit(), 1.0)
        } else {
            (1.0, 1.1 + rng.unit())
        };
        let slab = Slab::new(rng.vector(1.0), normal, thickness, ng, nm).unwrap();
        let eye = slab.front.point + normal * rng.log_range(1e-3, 1e3) + rng.vector(1.0);
        // Behind the slab, on the eye's side, on its faces: the batch must answer them all as the
        // one-point solve does.
        let behind = slab.back().point - normal * rng.log_range(1e-3, 1e2);
        let spread = rng.log_range(1e-2, 1e2);
        let mut points = along(&mut rng, behind, spread, 64);
        points.push(slab.back().point);
        points.push(eye + normal);
        points.push(Vec3::NAN);
        // On the normal through the eye: no lateral offset.
        points
            .push(eye - normal * (rng.log_range(1.0, 10.0) * thickness + normal.dot(eye - slab.front.point)));
        slab.refraction_many(eye, &points, &OPTS, &mut out);
        assert_eq!(out.len(), points.len());
        for (p, s) in points.iter().zip(&out) {
            let one = slab.refraction(eye, *p, &OPTS);
            let d = deviation(&one, s, eye);
            assert!(
                d <= 64.0 * f64::EPSILON,
                "{d:e}: {one:?} vs {s:?} ({slab:?}, {eye}, {p})"
            );
            assert_eq!(one.fragile, s.fragile, "{one:?} vs {s:?}");
            if one.is_solved() {
                assert!(
                    (one.condition - s.condition).abs() <= 1e-9 * one.condition,
                    "{one:?} vs {s:?}"
                );
                solved += 1;
            }
            worst = worst.max(d);
            compared += 1;
        }
    }
    eprintln!("{compared} answers, {solved} solved, worst deviation {worst:e}");
    assert!(solved >= 10_000, "{solved}");
}

#[test]
fn a_slab_the_one_point_solve_refuses_is_refused_by_the_batch() {
    let eye = Vec3::new(0.3, -0.2, 10.0);
    let points = [Vec3::new(1.0, 2.0, -3.0), Vec3::new(-1.0, 0.5, -2.0)];
    let good = Slab::new(Vec3::ZERO, Vec3::Z, 1.0, 1.5, 1.0).unwrap();
    // The fields are public: an index out of range, no thickness, a normal not of unit length.
    let mut bad = [good; 3];
    bad[0].n_glass = 5000.0;
    bad[1].thickness = -1.0;
    bad[2].front.normal = Vec3::new(0.0, 0.0, 3.0);
    let mut out = Vec::new();
    for slab in bad {
        slab.refraction_many(eye, &points, &OPTS, &mut out);
        for (p, s) in points.iter().zip(&out) {
            let one = slab.refraction(eye, *p, &OPTS);
            assert!(
                deviation(&one, s, eye) <= 64.0 * f64::EPSILON,
                "{one:?} vs {s:?} ({slab:?})"
            );
        }
    }
}

#[test]
fn the_f32_slab_batch_gives_the_one_point_answers() {
    use vitreous_core::f32 as s;
    let slab = s::Slab::new(s::Vec3::ZERO, s::Vec3::Z, 1.0, 1.5, 1.0).unwrap();
    let eye = s::Vec3::new(0.3, -0.2, 10.0);
    let points: Vec<_> = (0..1024)
        .map(|i| {
            let t = i as f32 / 1024.0;
            s::Vec3::new(8.0 * (t * 37.0).sin(), 8.0 * (t * 23.0).cos(), -2.0 - 5.0 * t)
        })
        .collect();
    let mut out = Vec::new();
    slab.refraction_many(eye, &points, &OPTS, &mut out);
    for (p, b) in points.iter().zip(&out) {
        let one = slab.refraction(eye, *p, &OPTS);
        assert_eq!(one.status, b.status);
        let scale = (one.virtual_vertex - eye).length();
        assert!(
            (one.virtual_vertex - b.virtual_vertex).length() <= 64.0 * f32::EPSILON * scale,
            "{one:?} vs {b:?}"
        );
        assert!(
            (one.direction - b.direction).length() <= 64.0 * f32::EPSILON,
            "{one:?} vs {b:?}"
        );
        assert!((one.weight - b.weight).abs() <= 64.0 * f32::EPSILON);
    }
}

#[test]
fn a_path_batch_gives_the_one_point_answers() {
    let mut rng = Rng(0xba7c_4002);
    let mut out = Vec::new();
    let slab = Slab::new(Vec3::ZERO, Vec3::Z, 1.0, 1.5, 1.0).unwrap();
    let eye = Vec3::new(0.3, -0.2, 10.0);
    // A slab's transmission and two internal round trips (mirrors): the one-point answers to a
    // few ulps. The water cube's chain: each warm start polished by shooting to the forward
    // trace's floor, as the one-point solve is from its own start: the same ray within 1e-12.
    let top = Plane::new(Vec3::new(0.0, 0.0, 1.0), Vec3::Z).unwrap();
    let side = Plane::new(Vec3::new(1.0, 0.0, 0.0), Vec3::X).unwrap();
    let cases = [
        (
            slab.transmission_path(eye).unwrap(),
            eye,
            Vec3::new(0.0, 0.0, -3.0),
            64.0 * f64::EPSILON,
        ),
        (
            slab.internal_path(eye, 2).unwrap(),
            eye,
            Vec3::new(0.0, 0.0, 1.5),
            64.0 * f64::EPSILON,
        ),
        (
            Path::new(1.0).refract(top, 1.33).refract(side, 1.0),
            Vec3::new(-1.0, 0.5, 1.3),
            Vec3::new(2.0, 0.5, 0.2),
            1e-12,
        ),
    ];
    for (path, eye, center, tolerance) in cases {
        let points = along(&mut rng, center, 0.5, 512);
        path.solve_many(eye, &points, &OPTS, &mut out);
        let mut solved = 0;
        for (p, s) in points.iter().zip(&out) {
            let one = path.solve(eye, *p, &OPTS);
            let d = deviation(&one, s, eye);
            assert!(d <= tolerance, "{d:e}: {one:?} vs {s:?}");
            solved += one.is_solved() as usize;
        }
        assert!(solved >= 50, "{solved} solved of {}", points.len());
    }
}

/// A curved primitive's batch, its one-point solve, the eye and the points' centre.
type Curved<'a> = (
    &'a dyn Fn(&[Vec3], &mut Vec<Solution>),
    &'a dyn Fn(Vec3) -> Solution,
    Vec3,
    Vec3,
);

#[test]
fn primitive_batches_give_the_one_point_answers() {
    let mut rng = Rng(0xba7c_4003);
    let mut out = Vec::new();
    // A cube's side total reflection (Fig. 10) and the water cube's adjacent faces.
    let cube = Cuboid::axis_aligned(Vec3::ZERO, [1.0, 1.0, 1.0], 1.5, 1.0).unwrap();
    let tir = ClassKey::from_events(&[(2, Refract), (1, Reflect), (3, Refract)]).unwrap();
    let eye = Vec3::new(1.6, 4.0, 2.4);
    let points = along(&mut rng, Vec3::new(-0.6, 1.0, -1.5), 0.5, 512);
    cube.solve_many(eye, &points, &tir, &OPTS, &mut out);
    for (p, s) in points.iter().zip(&out) {
        let one = cube.solve(eye, *p, &tir, &OPTS);
        assert!(deviation(&one, s, eye) <= 64.0 * f64::EPSILON, "{one:?} vs {s:?}");
    }
    // A point that is not finite says so, in the batch as alone.
    cube.solve_many(eye, &[Vec3::NAN], &tir, &OPTS, &mut out);
    assert_eq!(out[0].status, cube.solve(eye, Vec3::NAN, &tir, &OPTS).status);
    // The eye inside: every answer says so.
    cube.solve_many(Vec3::ZERO, &points, &tir, &OPTS, &mut out);
    assert!(
        out.iter()
            .all(|s| s.status == cube.solve(Vec3::ZERO, points[0], &tir, &OPTS).status)
    );
    // Curved glass, warm-started along the points: the one-point answer wherever that has one
    // image (several: the batch may follow another sheet).
    let ball = Sphere::new(Vec3::ZERO, 1.0, 1.5, 1.0).unwrap();
    let through = ClassKey::from_events(&[(0, Refract), (0, Refract)]).unwrap();
    let cup = common::drinking_glass();
    let four = ClassKey::from_events(&[(0, Refract), (1, Refract), (1, Refract), (0, Refract)]).unwrap();
    let curved: [Curved; 2] = [
        (
            &|pts, out| ball.solve_many(Vec3::new(0.3, 0.2, 6.0), pts, &through, &OPTS, out),
            &|p| ball.solve(Vec3::new(0.3, 0.2, 6.0), p, &through, &OPTS),
            Vec3::new(0.3, 0.2, 6.0),
            Vec3::new(0.0, 0.0, -3.0),
        ),
        (
            &|pts, out| cup.solve_many(Vec3::new(5.0, 0.3, 2.2), pts, &four, &OPTS, out),
            &|p| cup.solve(Vec3::new(5.0, 0.3, 2.2), p, &four, &OPTS),
            Vec3::new(5.0, 0.3, 2.2),
            Vec3::new(-2.0, 0.0, 1.5),
        ),
    ];
    for (many, one, eye, center) in curved {
        let points = along(&mut rng, center, 0.6, 256);
        many(&points, &mut out);
        let (mut same, mut single) = (0, 0);
        for (p, s) in points.iter().zip(&out) {
            let o = one(*p);
            if o.images == 1 {
                single += 1;
                let scale = (o.virtual_vertex - eye).length();
                assert_eq!(o.status, s.status, "{o:?} vs {s:?}");
                if o.is_solved() {
                    assert!((o.direction - s.direction).length() <= 1e-9, "{o:?} vs {s:?}");
                    assert!((o.virtual_vertex - s.virtual_vertex).length() <= 1e-9 * scale);
                    same += 1;
                }
            }
        }
        assert!(same >= 50, "{same} of {single} single-image points solved alike");
    }
}

#[test]
fn parallel_batches_give_the_serial_answers() {
    #[cfg(feature = "parallel")]
    {
        let slab = Slab::new(Vec3::ZERO, Vec3::Z, 1.0, 1.5, 1.0).unwrap();
        let eye = Vec3::new(0.3, -0.2, 10.0);
        let mut rng = Rng(0xba7c_4004);
        let points = along(&mut rng, Vec3::new(0.0, 0.0, -4.0), 3.0, 5000);
        let (mut serial, mut parallel) = (Vec::new(), Vec::new());
        slab.refraction_many(eye, &points, &OPTS, &mut serial);
        slab.refraction_many_parallel(eye, &points, &OPTS, &mut parallel);
        assert_eq!(serial.len(), parallel.len());
        for (a, b) in serial.iter().zip(&parallel) {
            assert!(deviation(a, b, eye) <= 64.0 * f64::EPSILON, "{a:?} vs {b:?}");
        }
        let path = slab.transmission_path(eye).unwrap();
        path.solve_many(eye, &points, &OPTS, &mut serial);
        path.solve_many_parallel(eye, &points, &OPTS, &mut parallel);
        for (a, b) in serial.iter().zip(&parallel) {
            assert!(deviation(a, b, eye) <= 64.0 * f64::EPSILON, "{a:?} vs {b:?}");
        }
    }
    #[cfg(not(feature = "parallel"))]
    {
        // The workspace's tests build the core with `parallel` (the renderer asks for it).
        assert!(
            std::env::var("CI").is_err(),
            "built without the `parallel` feature under CI"
        );
        eprintln!("SKIPPED: vitreous-core built without the `parallel` feature");
    }
}

/// A random slab of `normal` and indices `ng` (glass), `nm` (medium), an eye before it and a
/// point behind it, and two of its paths: the transmission and an internal round trip.
fn slab_paths(rng: &mut Rng, normal: Vec3, ng: f64, nm: f64) -> Option<(Vec3, Vec3, [Path; 2])> {
    let slab = Slab::new(rng.vector(1.0), normal, rng.log_range(1e-3, 1e2), ng, nm).unwrap();
    let eye = slab.front.point + normal * rng.log_range(1e-3, 1e3) + rng.vector(1.0);
    let behind = slab.back().point - normal * rng.log_range(1e-3, 1e2);
    let paths = [
        slab.transmission_path(eye).ok()?,
        slab.internal_path(eye, 1).ok()?,
    ];
    Some((eye, behind, paths))
}

#[test]
fn the_vertex_alone_is_the_stacks_vertex() {
    use vitreous_core::f64::stack::{solve_stack, solve_vertex};
    let mut rng = Rng(0xba7c_4005);
    let mut compared = 0;
    for _ in 0..200 {
        let normal = rng.vector(1.0).normalize();
        let ng = 1.0 + 2.0 * rng.unit();
        let Some((eye, behind, paths)) = slab_paths(&mut rng, normal, ng, 1.0) else {
            continue;
        };
        for path in paths {
            let u = path.unfold(Vec3::ZERO);
            let (planes, indices) = (&u.planes[..u.refractions], &u.indices[..u.refractions + 1]);
            for p in along(&mut rng, behind, 1.0, 16) {
                let p = u.mirror(p);
                let (Ok(route), Ok(v)) = (
                    solve_stack(eye, planes, indices, p, &OPTS),
                    solve_vertex(eye, planes, indices, p, &OPTS),
                ) else {
                    assert_eq!(
                        solve_stack(eye, planes, indices, p, &OPTS).err(),
                        solve_vertex(eye, planes, indices, p, &OPTS).err()
                    );
                    continue;
                };
                let scale = (route.virtual_vertex - eye).length();
                assert!(
                    (route.virtual_vertex - v).length()
                        <= 64.0 * f64::EPSILON * scale * route.condition.max(1.0),
                    "{} vs {v}",
                    route.virtual_vertex
                );
                compared += 1;
            }
        }
    }
    assert!(compared >= 2000, "{compared}");
}

/// `StackEye`, a parallel stack set up once for an eye, answers a point's virtual vertex alone:
/// its eye ray traced forward through the path with exact Snell passes the point (within the
/// forward trace's floor, amplified by the answer's condition), and it is the one-point stack
/// solve's vertex to a few ulps, cold or warm-started from a neighbour's vertex
/// (`root_toward`). It answers every point the one-point solve does, but those off its common
/// case (none here: every point lies beyond the last plane).
#[test]
fn the_set_up_stack_gives_the_stacks_vertex() {
    use vitreous_core::f64::{StackEye, stack::solve_stack, trace};
    let mut rng = Rng(0xba7c_4006);
    let (mut compared, mut warm_fewer, mut worst, mut worst_one) = (0, 0, 0.0f64, 0.0f64);
    for _ in 0..200 {
        let normal = rng.vector(1.0).normalize();
        let (ng, nm) = if rng.unit() < 0.5 {
            (1.0 + 2.0 * rng.unit(), 1.0)
        } else {
            (1.0, 1.1 + rng.unit())
        };
        let Some((eye, behind, paths)) = slab_paths(&mut rng, normal, ng, nm) else {
            continue;
        };
        for path in paths {
            let u = path.unfold(Vec3::ZERO);
            let (planes, indices) = (&u.planes[..u.refractions], &u.indices[..u.refractions + 1]);
            let fast = StackEye::new(eye, planes, indices).expect("a stack seen from outside");
            let mut last: Option<Vec3> = None;
            for p in along(&mut rng, behind, 1.0, 16) {
                let m = u.mirror(p);
                let Ok(route) = solve_stack(eye, planes, indices, m, &OPTS) else {
                    assert!(fast.vertex(m, &OPTS, None).is_none(), "{m}: no one-point answer");
                    continue;
                };
                let scale = (route.virtual_vertex - eye).length();
                let bound = 64.0 * f64::EPSILON * scale * route.condition.max(1.0);
                let warm = last.and_then(|v| fast.root_toward(v));
                for start in [None, warm] {
                    let (v, _) = fast.vertex(m, &OPTS, start).expect("the common case");
                    assert!(
                        (route.virtual_vertex - v).length() <= bound,
                        "{} vs {v} from {start:?}",
                        route.virtual_vertex
                    );
                    // Physics: the ray passes the point. (The forward trace amplifies rounding
                    // near grazing: over these instances the one-point answer's ray misses by
                    // up to 7e-10 of its length; the bound above holds the precision.)
                    let traced = trace(&path, eye, (v - eye).normalize(), OPTS.fresnel).unwrap();
                    let span = traced.length + (p - traced.origin).length();
                    let miss = traced.miss_distance(p) / span;
                    let one = trace(&path, eye, (route.virtual_vertex - eye).normalize(), OPTS.fresnel)
                        .unwrap()
                        .miss_distance(p)
                        / span;
                    worst = worst.max(miss);
                    worst_one = worst_one.max(one);
                    assert!(
                        miss <= 1e-9,
                        "{p}: the traced ray misses by {miss:e} of its length"
                    );
                }
                // The root of a point's own virtual vertex is its root (Snell's invariant across
                // the layers), and a neighbour's starts near it.
                let (_, tau) = fast.vertex(m, &OPTS, None).unwrap();
                let own = fast
                    .root_toward(route.virtual_vertex)
                    .expect("a root toward the vertex");
                assert!(
                    (own - tau).abs() <= 1e-9 * tau * route.condition.max(1.0),
                    "{own} against the root {tau}"
                );
                if let Some(t) = warm {
                    warm_fewer += ((t - tau).abs() <= 0.5 * tau) as usize;
                }
                last = Some(route.virtual_vertex);
                compared += 1;
            }
        }
    }
    assert!(compared >= 2000, "{compared}");
    assert!(
        warm_fewer * 2 >= compared,
        "{warm_fewer} of {compared} warm starts near the root"
    );
    eprintln!(
        "{compared} compared, worst forward miss {worst:e} of the span (the one-point answer's \
         {worst_one:e}), {warm_fewer} warm starts near"
    );
}
