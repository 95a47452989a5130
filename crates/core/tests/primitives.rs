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
    f32_floor: usize,
}

/// An f32 answer, back in f64, with the f32-traced relative misses of its own eye ray and of the
/// f64 answer's eye ray rounded to f32.
struct F32Answer {
    v: Vec3,
    d: Vec3,
    own_miss: f64,
    reference_miss: f64,
}

/// Solves every branch of the eye ray `eye + t dir` that leaves the primitive (or ends inside it
/// at `inside_at`), with the point placed on the branch at `dist`, and checks it.
#[allow(clippy::too_many_arguments)]
fn check_ray<G: Glass>(
    glass: &G,
    extended: Option<&dyn Glass>,
    perturbed: &[&dyn Glass],
    set: &ClassSet,
    eye: Vec3,
    dir: Vec3,
    dist: f64,
    size: f64,
    solve: &dyn Fn(Vec3, Vec3, &ClassKey) -> Solution,
    solve32: &dyn Fn(Vec3, Vec3, &ClassKey, Vec3) -> Option<F32Answer>,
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
        prop_assert_eq!(
            s.status,
            Status::Solved,
            "class {:?} eye {:?} point {:?}",
            set.find(&b.key).unwrap().label,
            eye,
            point
        );
        tally.solved += 1;
        // On the finite primitive, or else on its surfaces extended (a curved class can have
        // another image, beyond the finite walls, nearer the line of sight).
        let f = follow(glass, &b.key, eye, s.direction, FresnelModel::Exact).or_else(|e| match extended {
            Some(g) => follow(g, &b.key, eye, s.direction, FresnelModel::Exact),
            None => Err(e),
        });
        if s.images > 1 {
            tally.multiple += 1;
        }
        let f = f.map_err(|e| {
            TestCaseError::fail(format!(
                "{} does not follow: {e}",
                set.find(&b.key).unwrap().label
            ))
        })?;
        let miss = f.traced.relative_miss(point, eye);
        tally.worst_miss = tally.worst_miss.max(miss);
        // Backward stability: where the glass amplifies a 1-ulp change of the eye ray by A (curved
        // mirrors inside a cup do), no rounded ray meets 1e-10; the bound is then 8 ulp times A.
        let amplification = {
            let dd = 1e-9;
            let (e1, e2) = s.direction.any_orthonormal_pair();
            [e1, e2]
                .iter()
                .filter_map(|e| {
                    follow(
                        extended.unwrap_or(glass),
                        &b.key,
                        eye,
                        (s.direction + dd * *e).normalize(),
                        FresnelModel::Off,
                    )
                    .ok()
                })
                .map(|t| t.traced.relative_miss(point, eye) / dd)
                .fold(0.0f64, f64::max)
        };
        // And of a 1-ulp change of the glass itself (its size scaled by 1 + 1e-9): near grazing
        // incidence a rounded normal turns the refracted ray by far more than an ulp.
        let geometry = perturbed
            .iter()
            .filter_map(|g| follow(*g, &b.key, eye, s.direction, FresnelModel::Off).ok())
            .map(|t| t.traced.relative_miss(point, eye) / 1e-9)
            .fold(0.0f64, f64::max);
        let amplification = amplification.max(geometry);
        let tol = F64_TOL.max(8.0 * f64::EPSILON * amplification);
        prop_assert!(
            f.reaches(point, eye, tol),
            "{}: miss {miss:e}, eye {eye:?} point {point:?}",
            set.find(&b.key).unwrap().label
        );
        prop_assert!(
            (f.traced.weight - s.weight).abs() <= 1e-9,
            "weight {} vs {}",
            f.traced.weight,
            s.weight
        );
        // V lies on the eye ray.
        let v = s.virtual_vertex - eye;
        prop_assert!((v - v.dot(s.direction) * s.direction).length() <= 1e-9 * v.length().max(1.0));
        // The f32 twin is held to F32_TOL where the problem is well conditioned: the answer's
        // relative sensitivity kappa to the point, measured in f64, up to 30 (within 1e-6 kappa
        // beyond 10); not near a fold of the images (kappa > 30) nor where several images exist,
        // where no rounded input can meet a fixed bound and the f32 solver may find another image.
        let scale = (point - eye).length();
        let delta = 1e-7 * scale * b.direction.any_orthonormal_vector();
        let s2 = solve(eye, point + delta, &b.key);
        let kappa = ((s2.direction - s.direction).length())
            .max((s2.virtual_vertex - s.virtual_vertex).length() / scale)
            / 1e-7;
        if kappa > 30.0 || !s2.is_solved() || s.images > 1 {
            tally.ill_conditioned += 1;
        } else if let Some(a32) = solve32(eye, point, &b.key, s.direction) {
            let (v32, d32) = (a32.v, a32.d);
            // Relative to the scene: the path's length, or the primitive's size where the eye and
            // the point are closer together than that (f32 resolves positions to 6e-8 of the
            // coordinates' magnitude, whatever the path's length).
            let len = (s.virtual_vertex - eye).length();
            let scale = len.max(size);
            let dev = ((v32 - s.virtual_vertex)
                .length()
                .max(len * (d32 - s.direction).length()))
                / scale;
            tally.worst_f32 = tally.worst_f32.max(dev);
            // Rounding the inputs to f32 alone moves the answer by up to ~6e-8 kappa.
            // And the f32 tracer's own floor: 8 f32 ulp times the glass's amplification of a
            // change of the eye ray (curved mirrors: about 2 L / r).
            let bound = F32_TOL
                .max(1e-6 * kappa)
                .max(8.0 * f32::EPSILON as f64 * amplification);
            // Or, at the f32 floor of the geometry itself (a thin tilted cylinder far along its
            // axis: the axis offset rounds to 1e-7 of the distance), as good in f32 as the f64
            // answer rounded to f32: its f32-traced miss within that one's noise (4x, 8 ulp).
            let at_floor = a32.own_miss.is_finite()
                && a32.own_miss <= 4.0 * a32.reference_miss + 8.0 * f32::EPSILON as f64;
            if dev > bound && at_floor {
                tally.f32_floor += 1;
            }
            prop_assert!(
                dev <= bound || at_floor,
                "{}: f32 deviation {dev:e} (kappa {kappa:.1}, amplification {amplification:.1}, f32 miss {:e} vs {:e})",
                set.find(&b.key).unwrap().label,
                a32.own_miss,
                a32.reference_miss
            );
        }
    }
    Ok(())
}

fn unit(a: f64, b: f64) -> Vec3 {
    Vec3::new(a.sin() * b.cos(), a.sin() * b.sin(), a.cos())
}

/// A random eye ray that points at a random spot of a box around the primitive.
fn aim(eye: Vec3, target: Vec3) -> Vec3 {
    (target - eye).normalize()
}

/// An f32 answer, solved in coordinates relative to the eye (as the GPU does), back in f64.
fn solved32<G: vitreous_core::f32::glass::Glass>(
    g: &G,
    s: vitreous_core::f32::Solution,
    origin: Vec3,
    key: &ClassKey,
    point: Vec3,
    d64: Vec3,
) -> Option<F32Answer> {
    use vitreous_core::f32::glass::follow as follow32;
    let p32 = (point - origin).as_vec3();
    let miss = |d: vitreous_core::f32::Vec3| {
        follow32(g, key, vitreous_core::f32::Vec3::ZERO, d, FresnelModel::Off)
            .map(|f| f.traced.relative_miss(p32, vitreous_core::f32::Vec3::ZERO) as f64)
            .unwrap_or(f64::INFINITY)
    };
    s.is_solved().then(|| F32Answer {
        v: s.virtual_vertex.as_dvec3() + origin,
        d: s.direction.as_dvec3(),
        own_miss: miss(s.direction),
        reference_miss: miss(d64.as_vec3()),
    })
}

fn rel32(e: Vec3, p: Vec3) -> (vitreous_core::f32::Vec3, vitreous_core::f32::Vec3) {
    (vitreous_core::f32::Vec3::ZERO, (p - e).as_vec3())
}

proptest! {
    // A fixed seed keeps CI reproducible; `PROPTEST_CASES=30000` explores further.
    #![proptest_config(ProptestConfig {
        cases: 1000,
        rng_seed: proptest::test_runner::RngSeed::Fixed(2018),
        .. ProptestConfig::default()
    })]

    #[test]
    fn cuboid_solves_follow_their_class(
        hx in 0.2f64..3.0, hy in 0.2f64..3.0, hz in 0.2f64..3.0,
        n in prop_oneof![Just(1.0f64), Just(1.33), Just(1.5), Just(2.42), 1.05f64..3.0],
        rot_a in 0.0f64..3.1, rot_b in 0.0f64..6.2,
        ea in 0.0f64..3.1, eb in 0.0f64..6.2, er in 1.5f64..20.0,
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
        let big = Cuboid::new(cube.center, cube.axes, cube.half.map(|h| h * (1.0 + 1e-9)), n, 1.0).unwrap();
        let moved = Cuboid { center: cube.center + 1e-9 * (cube.center - eye).length() * a1, ..cube };
        let (b0, b1) = ((a0 + 1e-9 * a1).normalize(), (a1 - 1e-9 * a0).normalize());
        let turned = Cuboid { axes: [b0, b1, a2], ..cube };
        check_ray(&cube, None, &[&big, &moved, &turned], &set, eye, aim(eye, target), dist, 2.0 * hx.max(hy).max(hz),
            &|e, p, k| cube.solve(e, p, k, &OPTS),
            &|e, p, k, d64| {
                let (e32, p32) = rel32(e, p);
                let c = vitreous_core::twin::cuboid(&cube, e).unwrap();
                solved32(&c, c.solve(e32, p32, k, &OPTS), e, k, p, d64)
            },
            &|_, _, _| true,
            &mut tally)?;
    }

    #[test]
    fn cylinder_solves_follow_their_class(
        r in 0.3f64..3.0, height in 0.3f64..6.0, wall in prop_oneof![Just(0.0f64), 0.05f64..0.6],
        bottom in prop_oneof![Just(0.0f64), 0.05f64..0.4],
        n in prop_oneof![Just(1.33f64), Just(1.5), Just(2.42), 1.05f64..3.0],
        ax_a in 0.0f64..3.1, ax_b in 0.0f64..6.2,
        ea in 0.3f64..2.8, eb in 0.0f64..6.2, er in 1.3f64..12.0,
        tz in 0.0f64..1.0, tl in -1.0f64..1.0,
        dist in 0.01f64..10.0,
    ) {
        let axis = unit(ax_a, ax_b);
        let wall = (wall > 0.0).then_some(Wall { thickness: wall * r, bottom: bottom * height });
        let cyl = Cylinder::new(Vec3::new(0.2, 0.1, -0.3), axis, height, r, wall, n, 1.0).unwrap();
        // An eye outside the footprint, at an elevation ea from the axis.
        let (u, v) = axis.any_orthonormal_pair();
        let side = u * eb.cos() + v * eb.sin();
        let eye = cyl.base + axis * (0.5 * height + er * r * ea.cos()) + side * (r * (1.0 + er * ea.sin()));
        prop_assume!(!cyl.encloses(eye));
        let set = cyl.classes(eye, &ClassOptions { max_events: 4, min_weight: 0.0, inside: true, fresnel: FresnelModel::Exact }).unwrap();
        let side_dir = axis.cross(side).normalize();
        let target = cyl.base + axis * (tz * height) + side_dir * (tl * r);
        let tall = vitreous_core::f64::cylinder::Walls(&cyl);
        let grown = Cylinder {
            radius: r * (1.0 + 1e-9),
            wall: wall.map(|w| Wall { thickness: w.thickness * (1.0 + 1e-9), ..w }),
            ..cyl
        };
        let big = vitreous_core::f64::cylinder::Walls(&grown);
        let shifted = Cylinder { base: cyl.base + 1e-9 * (cyl.base - eye).length() * side_dir, ..cyl };
        let moved = vitreous_core::f64::cylinder::Walls(&shifted);
        // An axis turned by 1e-9 rad (f32 rounds a unit vector by 6e-8).
        let turned_c = Cylinder { axis: (axis + 1e-9 * side_dir).normalize(), ..cyl };
        let turned = vitreous_core::f64::cylinder::Walls(&turned_c);
        let mut tally = Tally::default();
        check_ray(&cyl, Some(&tall), &[&big, &moved, &turned], &set, eye, aim(eye, target), dist, r.max(height),
            &|e, p, k| cyl.solve(e, p, k, &OPTS),
            &|e, p, k, d64| {
                let (e32, p32) = rel32(e, p);
                let c = vitreous_core::twin::cylinder(&cyl, e).unwrap();
                let s32 = c.solve(e32, p32, k, &OPTS);
                if k.events().all(|e| e.0 <= 1) {
                    solved32(&vitreous_core::f32::cylinder::Walls(&c), s32, e, k, p, d64)
                } else {
                    solved32(&c, s32, e, k, p, d64)
                }
            },
            // Where the wall solver models the instance (see Cylinder::walls_model).
            &|p, d, k| cyl.walls_model(eye, d, k, p),
            &mut tally)?;
    }

    #[test]
    fn sphere_solves_follow_their_class(
        r in 0.1f64..5.0,
        n in prop_oneof![Just(1.0f64), Just(1.33), Just(1.5), Just(2.42), 1.05f64..3.0],
        ea in 0.0f64..3.1, eb in 0.0f64..6.2, er in 1.05f64..20.0,
        ta in 0.0f64..3.1, tb in 0.0f64..6.2, tr in 0.0f64..1.0,
        dist in 0.01f64..10.0,
    ) {
        let ball = Sphere::new(Vec3::new(-0.3, 0.2, 0.5), r, n, 1.0).unwrap();
        let eye = ball.center + er * r * unit(ea, eb);
        let set = ball.classes(eye, &ClassOptions { max_events: 4, min_weight: 0.0, inside: true, fresnel: FresnelModel::Exact }).unwrap();
        let target = ball.center + tr * r * unit(ta, tb);
        let mut tally = Tally::default();
        let big = Sphere::new(ball.center, r * (1.0 + 1e-9), n, 1.0).unwrap();
        let off = (ball.center - eye).any_orthonormal_vector();
        let moved = Sphere::new(ball.center + 1e-9 * (ball.center - eye).length() * off, r, n, 1.0).unwrap();
        check_ray(&ball, None, &[&big, &moved], &set, eye, aim(eye, target), dist * r, r,
            &|e, p, k| ball.solve(e, p, k, &OPTS),
            &|e, p, k, d64| {
                let b32 = vitreous_core::twin::sphere(&ball, e).unwrap();
                let (e32, p32) = rel32(e, p);
                solved32(&b32, b32.solve(e32, p32, k, &OPTS), e, k, p, d64)
            },
            &|_, _, _| true,
            &mut tally)?;
    }
}
