//! The glass primitives against physics, judged by the independent oracle (`vitreous-oracle`:
//! parry3d's ray casts, Snell and Fresnel written out; nothing of the core's `glass` module).
//!
//! Instances: random eye rays are split at every surface by the oracle, so that a path of each
//! branch's class exists by construction, and the point is placed on the branch where it leaves
//! the glass. Each is solved by the core and checked by following the returned eye ray through the
//! finite primitive with the oracle: it must take the class and pass within the bound (relative to
//! the path length, raised by the problem's own amplification of a one-ulp change where that is
//! larger) of the point, with the oracle's Fresnel weight, and the class's weight bound must hold.
//! The f32 twin must agree with f64 where the problem is well conditioned.
//!
//! The ranges reach the hard cases: indices from 1 to 4 (and in (1, 1.05)), a surrounding medium
//! denser than the glass (total reflection on the way in), eyes 1e-6 of the glass's size from a face
//! or its surface, points 1e-6 of it beyond the exit. Every branch that gives no instance is
//! counted by its reason, and the shares are asserted.
use proptest::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};
use vitreous_core::f64::{Cuboid, Cylinder, Plane, Polyhedron, Solution, Sphere, Vec3, Wall};
use vitreous_core::{ClassKey, ClassOptions, ClassSet, FresnelModel, Pruned, SolveOptions, Status};
use vitreous_oracle::convert::{key as key_of, steps};
use vitreous_oracle::{Extended, Fresnel, Glass as OracleGlass, Model, Oracle, Step, branches, follow};

mod common;
use common::Tally;

const OPTS: SolveOptions = SolveOptions {
    fresnel: FresnelModel::Exact,
    max_iterations: 64,
    vertex_only: false,
};

/// The bounds on the relative miss of the f64 answers' eye rays, per primitive: ten times the
/// worst measured on 2026-12-16 over 30,000 cases each (`PROPTEST_CASES=30000`; box 1.4e-12, ball
/// 3.6e-11; cylinder 1.35e-11 over the 21,554 cases before its first failure, see below), where
/// the problem's amplification of a one-ulp change does not raise them. Over CI's 1,500 cases the
/// worst are 5.1e-15, 1.3e-11 and 6.2e-13.
const BOX_TOL: f64 = 1.4e-11;
const CYLINDER_TOL: f64 = 1.4e-10;
const BALL_TOL: f64 = 3.6e-10;
/// The f32 twin's deviation from f64 where the problem is well conditioned (worst measured
/// 2026-12-16: 1.9e-6 box, 1.1e-5 cylinder, 2.0e-6 ball).
const F32_TOL: f64 = 1.6e-5;
/// The relative miss of an f32 answer's own eye ray (traced in f64 on the exact glass) where
/// rounding is not much amplified. Curved glass: ten times the worst measured on 2026-12-16
/// (5.3e-5, a cylinder's internal reflections seen from 1e-5 of the wall, where the f32 wall
/// solver's polish stops 450 ulp short). A box: the Fermat chain in f32 refuses its own answers
/// beyond 1e-3 ([`vitreous_core::f32::Solution::validated`]; worst measured 7.4e-4 over 30,000
/// cases), and the oracle's exact trace is within twice its f32 trace's.
const F32_MISS_CURVED: f64 = 5e-4;
const F32_MISS_BOX: f64 = 2e-3;

/// An f32 answer, back in f64, with the f32-traced relative misses of its own eye ray and of the
/// f64 answer's rounded to f32 (see [`solved32`]).
struct F32Answer {
    v: Vec3,
    d: Vec3,
    own_miss: f64,
    reference_miss: f64,
}

/// One primitive under test, with what checks it.
struct Subject<'a> {
    set: ClassSet,
    /// The oracle's glass.
    oracle: OracleGlass,
    /// The solver's model of a class.
    model: &'a dyn Fn(&ClassKey) -> Model,
    /// The glass changed by 1e-9 (scaled, moved, turned): the problem's sensitivity to rounding.
    perturbed: &'a dyn Fn(&ClassKey) -> Vec<Model>,
    size: f64,
    tol: f64,
    /// The bound on an f32 answer's own relative miss where rounding is not much amplified.
    f32_miss: f64,
    solve: &'a dyn Fn(Vec3, Vec3, &ClassKey) -> Solution,
    solve32: &'a dyn Fn(Vec3, Vec3, &ClassKey, Vec3) -> Option<F32Answer>,
    /// The distance of a point outside the glass from it.
    clearance: &'a dyn Fn(Vec3) -> f64,
    /// Whether the f32 twin may lose a well-conditioned path of this class (counted, not failed):
    /// a polyhedron's chain of non-parallel planes through reflections, which the f32 Fermat
    /// chain refuses beyond its 1e-3 bound ([`vitreous_core::f32::Solution::validated`]).
    f32_may_lose: &'a dyn Fn(&ClassKey) -> bool,
}

/// The eye ray `eye + t dir`, split by the oracle: every branch that leaves the glass gives an
/// instance with the point `dist` (times the glass's size) beyond its exit, which is solved and
/// checked.
fn check_ray(sub: &Subject, eye: Vec3, dir: Vec3, dist: f64, t: &mut Tally) -> Result<(), TestCaseError> {
    for b in branches(&sub.oracle, eye, dir, 4, 1e-6, Fresnel::Exact) {
        t.count("branches");
        if b.steps.is_empty() {
            t.count("branches that miss the glass");
            continue;
        }
        if !b.escaped {
            t.count("branches cut at 4 events");
            continue;
        }
        let key = key_of(&b.steps).expect("at most 4 events");
        let Some(info) = sub.set.find(&key) else {
            t.count("branches of unlisted classes");
            continue;
        };
        // The listing's bound holds for every ray of the class, and no class a ray takes is
        // pruned as unseen or impossible.
        prop_assert!(
            b.weight <= info.max_weight * (1.0 + 1e-12),
            "{}: a ray of weight {} over the bound {}",
            info.label,
            b.weight,
            info.max_weight
        );
        match info.pruned {
            None => {}
            Some(Pruned::Unsupported) => {
                t.count("branches of unsupported classes");
                continue;
            }
            Some(p) => {
                return Err(TestCaseError::fail(format!(
                    "{}: taken with weight {} but pruned: {p}",
                    info.label, b.weight
                )));
            }
        }
        let point = b.origin + dist * sub.size * b.direction;
        // The solver models the class on its extended surfaces: the same ray must take the class
        // there too, and reach the point (the finite glass can give a route the extension lacks:
        // under a drinking glass's inner wall through its solid bottom).
        let model = (sub.model)(&key);
        if let Model::Glass(_) = model {
            let there = model.follow(&b.steps, eye, dir, Fresnel::Off);
            if !there.is_ok_and(|f| f.reaches(point, eye, 1e-9)) {
                t.count("branches outside the solver's model");
                continue;
            }
        }
        check_instance(sub, &model, &b.steps, &key, eye, point, b.direction, t)
            .map_err(|e| TestCaseError::fail(format!("{}: {e}", info.label)))?;
    }
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn check_instance(
    sub: &Subject,
    model: &Model,
    steps: &[Step],
    key: &ClassKey,
    eye: Vec3,
    point: Vec3,
    exit: Vec3,
    t: &mut Tally,
) -> Result<(), TestCaseError> {
    let s = (sub.solve)(eye, point, key);
    prop_assert_eq!(s.status, Status::Solved, "eye {:?} point {:?}", eye, point);
    t.count("solved");
    // On the finite primitive, or else on the surfaces the solver extends (a curved class can
    // have another image, beyond the finite walls, nearer the line of sight; a ray within
    // rounding of a box's edge may meet the other face there).
    let f = match follow(&sub.oracle, steps, eye, s.direction, Fresnel::Exact) {
        Ok(f) => f,
        Err(e) => {
            t.count("solved on the extended surfaces");
            model
                .follow(steps, eye, s.direction, Fresnel::Exact)
                .map_err(|_| {
                    TestCaseError::fail(format!("the solved ray {e} (eye {eye:?} point {point:?})"))
                })?
        }
    };
    if s.images > 1 {
        t.count("solved with several images");
    }
    let miss = f.miss(point, eye);
    // Backward stability: where the glass amplifies a 1-ulp change of the eye ray by A (curved
    // mirrors inside a cup, grazing exits), no rounded ray meets the bound; it is then 8 ulp
    // times A. The same for a 1e-9 change of the glass itself (a rounded normal at grazing
    // incidence turns the refracted ray by far more than an ulp).
    let dd = 1e-9;
    let (e1, e2) = s.direction.any_orthonormal_pair();
    let turned: Vec<_> = [e1, -e1, e2, -e2]
        .into_iter()
        .filter_map(|e| {
            let d = (s.direction + dd * e).normalize();
            model.follow(steps, eye, d, Fresnel::Exact).ok()
        })
        .collect();
    // And the weight's: a reflection near grazing changes fast with the angle.
    let weight_slope = turned
        .iter()
        .map(|g| (g.weight - f.weight).abs() / dd)
        .fold(0.0f64, f64::max);
    let turned = turned.iter().map(|g| g.miss(point, eye) / dd);
    let moved: Vec<f64> = (sub.perturbed)(key)
        .iter()
        .filter_map(|m| m.follow(steps, eye, s.direction, Fresnel::Off).ok())
        .map(|g| g.miss(point, eye) / 1e-9)
        .collect();
    let amplification = turned.chain(moved).fold(0.0f64, f64::max);
    let tol = sub.tol.max(8.0 * f64::EPSILON * amplification);
    if tol == sub.tol {
        t.worst("miss (at the fixed bound)", miss);
    } else {
        t.count("bound raised by the amplification");
    }
    prop_assert!(
        f.reaches(point, eye, tol),
        "miss {miss:e} over {tol:e} (amplification {amplification:.1}), eye {eye:?} point {point:?}"
    );
    // The solver's weight is the path's Fresnel weight (Fresnel's laws in the oracle, the
    // impedance form in the core): to 1e-13 (the two weigh at hits whose normals agree to 4e-13,
    // `hits.rs`; worst measured 3.3e-14 on 2026-12-16, a cylinder's two internal reflections) plus
    // the weight's slope in the angle times 1024 ulp, the accuracy of the angle the stack solver
    // weighs (its Newton stops at the rounding floor of tan(theta), not of the traced direction; a
    // chain's or a curved solve's polished ray is weighed again).
    let dw = (f.weight - s.weight).abs();
    let w_tol = 1e-13 + 1024.0 * f64::EPSILON * weight_slope;
    t.worst("weight (relative to its bound)", dw / w_tol);
    prop_assert!(
        dw <= w_tol,
        "weight {} against the oracle's {} (slope {weight_slope:.2})",
        s.weight,
        f.weight
    );
    // V lies on the eye ray.
    let v = s.virtual_vertex - eye;
    let off = (v - v.dot(s.direction) * s.direction).length() / v.length().max(1.0);
    t.worst("V off the eye ray", off);
    prop_assert!(off <= 1e-14, "V {off:e} off the eye ray");
    check_f32(sub, model, key, eye, point, exit, &s, amplification, t)
}

/// The f32 twin on the same instance. Wherever it claims a path, its eye ray must take the class
/// and pass the point: no false solutions, anywhere.
/// Where the problem is well conditioned it must find the path, and agree with f64 within
/// `F32_TOL`: the answer's relative sensitivity kappa to the point, measured in f64, up to 30
/// (within 1e-6 kappa beyond 10), a one-ulp change of the eye ray amplified less than to
/// `F32_TOL`, a single image, the eye farther from the glass than 1e-4 of
/// its distance from the point (nearer, the geometry is within a thousand f32 ulps of the scene,
/// where the solvers' own tolerances lie: the f32 Fermat chain loses a box's path with the eye
/// 1.4e-5 of the path from a face) and the point farther than 1e-5 (nearer, f32 may round it to
/// the other side of the surface). Elsewhere it is counted by the reason it is not
/// held.
#[allow(clippy::too_many_arguments)]
fn check_f32(
    sub: &Subject,
    model: &Model,
    key: &ClassKey,
    eye: Vec3,
    point: Vec3,
    exit: Vec3,
    s: &Solution,
    amplification: f64,
    t: &mut Tally,
) -> Result<(), TestCaseError> {
    let a32 = (sub.solve32)(eye, point, key, s.direction);
    if let Some(a) = &a32 {
        // Its own eye ray, traced in f64 on the exact glass (or, where it does not take the class
        // there, within f32 rounding of an edge, on the twin's own rounded glass), within 64 f32
        // ulp times one plus the amplification of rounding at that ray: the f32 solver may find
        // another image than f64, near a fold where rounding is amplified a million times.
        let steps = steps(key);
        let exact = |m: &Model, d: Vec3| {
            m.follow(&steps, eye, d, Fresnel::Off)
                .map_or(f64::INFINITY, |f| f.miss(point, eye))
        };
        let own = exact(model, a.d);
        let dd = 1e-9;
        let (e1, e2) = a.d.any_orthonormal_pair();
        let turned = [e1, -e1, e2, -e2].map(|e| exact(model, (a.d + dd * e).normalize()));
        let moved = (sub.perturbed)(key)
            .iter()
            .map(|m| exact(m, a.d))
            .collect::<Vec<_>>();
        let amplification32 = turned
            .iter()
            .chain(&moved)
            .filter(|m| m.is_finite())
            .map(|m| (m - own).abs() / dd)
            .fold(0.0f64, f64::max);
        let bound = sub
            .f32_miss
            .max(64.0 * f32::EPSILON as f64 * (1.0 + amplification32));
        // Rays two f32 ulps away (the f32 answer's own resolution).
        let nearby = [e1, -e1, e2, -e2]
            .into_iter()
            .any(|e| exact(model, (a.d + 2.4e-7 * e).normalize()).is_finite());
        if !own.is_finite() && (nearby || !exact(model, s.direction.as_vec3().as_dvec3()).is_finite()) {
            // Its ray does not take the class, but a ray two f32 ulps from it does, or neither it
            // nor the f64 answer rounded to f32 does: within f32 rounding of the class's edge (a
            // critical angle, a box's edge, a tangent).
            t.count("f32 answer not judged: within rounding of the class's edge");
        } else {
            if bound == sub.f32_miss {
                t.worst("f32 own miss (at the fixed bound)", own);
            }
            prop_assert!(
                own <= bound,
                "the f32 answer misses by {own:e} (amplification {amplification32:.1}), eye {eye:?} point {point:?}"
            );
        }
    }
    let scale = (point - eye).length();
    let delta = 1e-7 * scale * exit.any_orthonormal_vector();
    let s2 = (sub.solve)(eye, point + delta, key);
    let kappa = ((s2.direction - s.direction).length())
        .max((s2.virtual_vertex - s.virtual_vertex).length() / scale)
        / 1e-7;
    // Where a one-ulp change of the f32 eye ray alone moves it past `F32_TOL` (an entry within
    // 2e-4 rad of the critical angle), no f32 answer can meet it.
    if kappa > 30.0 || !s2.is_solved() || s.images > 1 || f32::EPSILON as f64 * amplification > F32_TOL {
        t.count("f32 not held: ill-conditioned");
        return Ok(());
    }
    if (sub.clearance)(eye) < 1e-4 * scale {
        t.count("f32 not held: the eye within 1e-4 of the glass");
        return Ok(());
    }
    if (sub.clearance)(point) < 1e-5 * scale {
        t.count("f32 not held: the point within 1e-5 of the glass");
        return Ok(());
    }
    if a32.is_none() && (sub.f32_may_lose)(key) {
        t.count("f32 not held: a non-parallel chain the f32 Fermat chain refuses");
        return Ok(());
    }
    let Some(a32) = a32 else {
        return Err(TestCaseError::fail(format!(
            "the f32 twin finds no path (kappa {kappa:.1}), eye {eye:?} point {point:?}"
        )));
    };
    // Relative to the scene: the path's length, or the primitive's size where the eye and the
    // point are closer together than that (f32 resolves positions to 6e-8 of the coordinates'
    // magnitude, whatever the path's length).
    let len = (s.virtual_vertex - eye).length();
    let dev = (a32.v - s.virtual_vertex)
        .length()
        .max(len * (a32.d - s.direction).length())
        / len.max(sub.size);
    // Rounding the inputs to f32 alone moves the answer by up to ~6e-8 kappa, and a direction
    // rounded to f32 misses by 8 f32 ulp times the glass's amplification.
    let bound = F32_TOL
        .max(1e-6 * kappa)
        .max(8.0 * f32::EPSILON as f64 * amplification);
    // Or, at the f32 floor of the geometry itself (a thin tilted cylinder far along its axis:
    // the axis offset rounds to 1e-7 of the distance), as good on the twin's own rounded glass as
    // the f64 answer rounded to f32.
    let at_floor =
        a32.own_miss.is_finite() && a32.own_miss <= 4.0 * a32.reference_miss + 8.0 * f32::EPSILON as f64;
    if dev > bound {
        prop_assert!(
            at_floor,
            "f32 deviation {dev:e} (kappa {kappa:.1}, amplification {amplification:.1}, f32 miss {:e} vs {:e}), eye {eye:?} point {point:?}",
            a32.own_miss,
            a32.reference_miss
        );
        t.count("f32 not held: at the f32 floor");
    } else {
        t.count("f32 held");
        if bound == F32_TOL {
            t.worst("f32 deviation (at the fixed bound)", dev);
        }
    }
    Ok(())
}

/// An f32 answer, solved in coordinates relative to the eye (as the GPU does), back in f64, with
/// the misses of its own eye ray and of the f64 answer's rounded to f32, both traced in f32 by the
/// twin's own tracer on its own glass `g`: the f32 arithmetic's noise floor, which physics (the
/// oracle, in [`check_f32`]) does not see.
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

fn unit(a: f64, b: f64) -> Vec3 {
    Vec3::new(a.sin() * b.cos(), a.sin() * b.sin(), a.cos())
}

/// Indices of the glass: the chapter's, the range to 4, and within 5 % of the medium.
fn n_glass() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(1.0f64),
        Just(1.33),
        Just(1.5),
        Just(2.42),
        1.0001f64..1.05,
        1.05f64..3.0,
        3.0f64..4.0
    ]
}

/// The surrounding medium: air, or up to 1.8 (often denser than the glass: water or oil around a
/// thin glass, an air bubble's case).
fn n_medium() -> impl Strategy<Value = f64> {
    prop_oneof![3 => Just(1.0f64), 1 => 1.0f64..1.8]
}

/// `10^e` for `e` uniform in `[lo, hi]`.
fn log10(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    (lo..hi).prop_map(|e| 10f64.powf(e))
}

const LISTING: ClassOptions = ClassOptions {
    max_events: 4,
    min_weight: 0.0,
    inside: true,
    fresnel: FresnelModel::Exact,
};

#[test]
fn cuboid_solves_follow_their_class() {
    let dims = (
        (0.2f64..3.0, 0.2f64..3.0, 0.2f64..3.0),
        (0.0f64..3.1, 0.0f64..6.2),
        n_glass(),
        n_medium(),
    );
    // The eye: in any direction, 1e-3 to 20 box sizes out; or 1e-6 to 1e-2 box sizes over a face.
    let eye = (
        0u8..4,
        0.0f64..3.1,
        0.0f64..6.2,
        log10(-3.0, 1.3),
        (0u8..6, -1.2f64..1.2, -1.2f64..1.2, log10(-6.0, -2.0)),
    );
    let aim = (
        (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0),
        prop_oneof![1 => log10(-6.0, -3.0), 3 => log10(-3.0, 1.0)],
    );
    let cases = common::cases(1500);
    let t = common::run("cuboid", cases, (dims, eye, aim), |v, t| {
        let (((hx, hy, hz), (ra, rb), n, nm), (mode, ea, eb, er, (f, fu, fv, fd)), ((tx, ty, tz), dist)) = v;
        let a0 = unit(ra, rb);
        let (a1, a2) = a0.any_orthonormal_pair();
        let half = [hx, hy, hz];
        let cube = Cuboid::new(Vec3::new(0.1, -0.2, 0.3), [a0, a1, a2], half, n, nm).unwrap();
        let size = 2.0 * hx.max(hy).max(hz);
        let eye = if mode == 0 {
            let face = cube.face(f);
            let (axis, _) = vitreous_core::f64::cuboid::face_axis(f);
            let (u, w) = (cube.axes[(axis + 1) % 3], cube.axes[(axis + 2) % 3]);
            face.point
                + fd * size * face.normal
                + fu * half[(axis + 1) % 3] * u
                + fv * half[(axis + 2) % 3] * w
        } else {
            cube.center + (1.0 + er) * Vec3::from_array(half).length() * unit(ea, eb)
        };
        let set = cube.classes(eye, &LISTING).unwrap();
        let target = cube.center + tx * hx * a0 + ty * hy * a1 + tz * hz * a2;
        let big = Cuboid::new(cube.center, cube.axes, cube.half.map(|h| h * (1.0 + 1e-9)), n, nm).unwrap();
        let moved = Cuboid {
            center: cube.center + 1e-9 * (cube.center - eye).length() * a1,
            ..cube
        };
        let (b0, b1) = ((a0 + 1e-9 * a1).normalize(), (a1 - 1e-9 * a0).normalize());
        let turned = Cuboid {
            axes: [b0, b1, a2],
            ..cube
        };
        let planes = |c: &Cuboid, k: &ClassKey| c.extended(k).unwrap();
        let sub = Subject {
            set,
            oracle: cube.oracle(),
            model: &|k| planes(&cube, k),
            perturbed: &|k| vec![planes(&big, k), planes(&moved, k), planes(&turned, k)],
            size,
            tol: BOX_TOL,
            f32_miss: F32_MISS_BOX,
            solve: &|e, p, k| cube.solve(e, p, k, &OPTS),
            solve32: &|e, p, k, d64| {
                let (e32, p32) = rel32(e, p);
                let c = vitreous_core::twin::cuboid(&cube, e).unwrap();
                solved32(&c, c.solve(e32, p32, k, &OPTS), e, k, p, d64)
            },
            f32_may_lose: &|_| false,
            clearance: &|p| {
                (0..6)
                    .map(|f| cube.face(f).signed_distance(p))
                    .fold(f64::MIN, f64::max)
                    .abs()
            },
        };
        check_ray(&sub, eye, (target - eye).normalize(), dist, t)
    });
    assert!(t.get("solved") >= cases as usize, "{} solved", t.get("solved"));
    // A box lists every class to 4 events: nothing a ray takes is missing.
    assert_eq!(t.get("branches of unlisted classes"), 0);
    assert_eq!(t.get("branches of unsupported classes"), 0);
    // The f32 answers not compared with f64 (each still traced: no false solutions), measured
    // 2026-12-16: 1.7 % ill-conditioned, 6.9 % with the eye and 8.5 % with the point near the
    // glass (a quarter of the eyes and of the points are placed within 1e-2 of it).
    t.at_most("cuboid", "f32 not held: ill-conditioned", "solved", 0.03);
    t.at_most(
        "cuboid",
        "f32 not held: the eye within 1e-4 of the glass",
        "solved",
        0.10,
    );
    t.at_most(
        "cuboid",
        "f32 not held: the point within 1e-5 of the glass",
        "solved",
        0.12,
    );
    t.at_most("cuboid", "f32 not held: at the f32 floor", "solved", 0.005);
}

/// A random convex polyhedron: a tetrahedron's four planes (turned and moved at random), then up
/// to eight more planes, each cutting the solid so far at a random depth below its extent in a
/// random direction (so that it holds a face; a cut that would leave an earlier plane without
/// one is not made).
fn random_polyhedron(
    tetra: (f64, f64, [f64; 4]),
    cuts: &[(f64, f64, f64)],
    n: f64,
    nm: f64,
) -> Option<Polyhedron> {
    let (ra, rb, offsets) = tetra;
    let a0 = unit(ra, rb);
    let (a1, a2) = a0.any_orthonormal_pair();
    let s = 1.0 / 3f64.sqrt();
    let normals = [
        Vec3::new(s, s, s),
        Vec3::new(s, -s, -s),
        Vec3::new(-s, s, -s),
        Vec3::new(-s, -s, s),
    ];
    let center = Vec3::new(0.1, -0.2, 0.3);
    let mut planes: Vec<Plane> = normals
        .iter()
        .zip(offsets)
        .map(|(n, d)| {
            let n = n.x * a0 + n.y * a1 + n.z * a2;
            Plane::new(center + d * n, n).unwrap()
        })
        .collect();
    let mut solid = Polyhedron::new(&planes, n, nm).ok()?;
    for &(ca, cb, depth) in cuts {
        let dir = unit(ca, cb);
        let corners = solid.corners();
        let reach = corners
            .iter()
            .map(|c| (c.point - solid.center()).dot(dir))
            .fold(f64::MIN, f64::max);
        let mut next = planes.clone();
        next.push(Plane::new(solid.center() + depth * reach * dir, dir).unwrap());
        // A cut that leaves an earlier plane without a face is not made.
        if let Ok(p) = Polyhedron::new(&next, n, nm) {
            planes = next;
            solid = p;
        }
    }
    Some(solid)
}

#[test]
fn polyhedron_solves_follow_their_class() {
    let shape = (
        (
            0.0f64..3.1,
            0.0f64..6.2,
            [0.3f64..1.5, 0.3f64..1.5, 0.3f64..1.5, 0.3f64..1.5],
        ),
        prop::collection::vec((0.0f64..3.1, 0.0f64..6.2, 0.3f64..0.95), 0..8),
        n_glass(),
        n_medium(),
    );
    // The eye: in any direction, 1e-3 to 20 sizes out; or 1e-6 to 1e-2 sizes over a face.
    let eye = (
        0u8..4,
        0.0f64..3.1,
        0.0f64..6.2,
        log10(-3.0, 1.3),
        (0u8..64, 0.0f64..1.0, log10(-6.0, -2.0)),
    );
    let aim = (
        (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0),
        prop_oneof![1 => log10(-6.0, -3.0), 3 => log10(-3.0, 1.0)],
    );
    let cases = common::cases(1500);
    let t = common::run("polyhedron", cases, (shape, eye, aim), |v, t| {
        let ((tetra, cuts, n, nm), (mode, ea, eb, er, (f, fu, fd)), ((tx, ty, tz), dist)) = v;
        let Some(solid) = random_polyhedron(tetra, &cuts, n, nm) else {
            t.count("no polyhedron");
            return Ok(());
        };
        let (lo, hi) = solid.bounds();
        let size = (hi - lo).length();
        let c = solid.center();
        let eye = if mode == 0 {
            // Over a face: at a point between its centroid and a corner.
            let polys = solid.face_polygons();
            let k = f as usize % polys.len();
            let poly = &polys[k];
            let mid = poly.iter().sum::<Vec3>() / poly.len() as f64;
            let p = mid + fu * 0.9 * (poly[0] - mid);
            p + fd * size * solid.face(k as u8).normal
        } else {
            c + (1.0 + er) * size * unit(ea, eb)
        };
        if vitreous_core::f64::Glass::contains(&solid, eye) {
            t.count("eye inside");
            return Ok(());
        }
        let set = solid.classes(eye, &LISTING).unwrap();
        let target = c + 0.5 * Vec3::new(tx * (hi.x - lo.x), ty * (hi.y - lo.y), tz * (hi.z - lo.z));
        let scaled = |k: f64| {
            let planes: Vec<Plane> = solid
                .planes()
                .iter()
                .map(|p| Plane::new(c + k * (p.point - c), p.normal).unwrap())
                .collect();
            Polyhedron::new(&planes, n, nm).unwrap()
        };
        let big = scaled(1.0 + 1e-9);
        let moved = {
            let shift = 1e-9 * (c - eye).length() * unit(ea + 1.0, eb);
            let planes: Vec<Plane> = solid
                .planes()
                .iter()
                .map(|p| Plane::new(p.point + shift, p.normal).unwrap())
                .collect();
            Polyhedron::new(&planes, n, nm).unwrap()
        };
        let planes = |p: &Polyhedron, k: &ClassKey| p.extended(k).unwrap();
        let sub = Subject {
            set,
            oracle: solid.oracle(),
            model: &|k| planes(&solid, k),
            perturbed: &|k| vec![planes(&big, k), planes(&moved, k)],
            size,
            tol: BOX_TOL,
            f32_miss: F32_MISS_BOX,
            solve: &|e, p, k| solid.solve(e, p, k, &OPTS),
            solve32: &|e, p, k, d64| {
                let (e32, p32) = rel32(e, p);
                let s32 = vitreous_core::twin::polyhedron(&solid, e).ok()?;
                solved32(&s32, s32.solve(e32, p32, k, &OPTS), e, k, p, d64)
            },
            f32_may_lose: &|k| {
                solid.path(k).is_ok_and(|p| {
                    !p.unfold(eye).is_parallel()
                        && k.events().any(|e| e.1 == vitreous_core::Interaction::Reflect)
                })
            },
            clearance: &|p| {
                solid
                    .planes()
                    .iter()
                    .map(|f| f.signed_distance(p))
                    .fold(f64::MIN, f64::max)
                    .abs()
            },
        };
        t.count("polyhedra");
        check_ray(&sub, eye, (target - eye).normalize(), dist, t)
    });
    assert!(
        t.get("solved") >= cases as usize / 2,
        "{} solved",
        t.get("solved")
    );
    // Every face sequence to 4 events is listed: nothing a ray takes is missing.
    assert_eq!(t.get("branches of unlisted classes"), 0);
    assert_eq!(t.get("branches of unsupported classes"), 0);
    assert!(
        t.get("no polyhedron") * 100 <= cases as usize,
        "{} without a polyhedron",
        t.get("no polyhedron")
    );
    // Measured 2026-12-17 over 30,000 cases: 1 of 42,408 solves lost by the f32 chain.
    t.at_most(
        "polyhedron",
        "f32 not held: a non-parallel chain the f32 Fermat chain refuses",
        "solved",
        0.03,
    );
}

#[test]
fn cylinder_solves_follow_their_class() {
    let dims = (
        (
            0.3f64..3.0,
            0.3f64..6.0,
            prop_oneof![Just(0.0f64), 0.05f64..0.6],
            prop_oneof![Just(0.0f64), 0.05f64..0.4],
        ),
        (0.0f64..3.1, 0.0f64..6.2),
        n_glass(),
        n_medium(),
    );
    // The eye outside the footprint, 1e-6 to 12 radii from the wall, at an elevation from the axis.
    let eye = (
        0.3f64..2.8,
        0.0f64..6.2,
        prop_oneof![1 => log10(-6.0, -2.0), 3 => log10(-2.0, 1.1)],
    );
    let aim = (
        (0.0f64..1.0, -1.0f64..1.0),
        prop_oneof![1 => log10(-6.0, -3.0), 3 => log10(-3.0, 1.0)],
    );
    let cases = common::cases(1500);
    let t = common::run("cylinder", cases, (dims, eye, aim), |v, t| {
        let (((r, height, wall, bottom), (ax_a, ax_b), n, nm), (ea, eb, er), ((tz, tl), dist)) = v;
        let axis = unit(ax_a, ax_b);
        let wall = (wall > 0.0).then_some(Wall {
            thickness: wall * r,
            bottom: bottom * height,
        });
        let cyl = Cylinder::new(Vec3::new(0.2, 0.1, -0.3), axis, height, r, wall, n, nm).unwrap();
        let (u, v) = axis.any_orthonormal_pair();
        let side = u * eb.cos() + v * eb.sin();
        let eye = cyl.base + axis * (0.5 * height + er * r * ea.cos() / ea.sin()) + side * (r * (1.0 + er));
        let set = cyl.classes(eye, &LISTING).unwrap();
        let side_dir = axis.cross(side).normalize();
        let target = cyl.base + axis * (tz * height) + side_dir * (tl * r);
        let grown = Cylinder {
            radius: r * (1.0 + 1e-9),
            wall: wall.map(|w| Wall {
                thickness: w.thickness * (1.0 + 1e-9),
                ..w
            }),
            ..cyl
        };
        let shifted = Cylinder {
            base: cyl.base + 1e-9 * (cyl.base - eye).length() * side_dir,
            ..cyl
        };
        // An axis turned by 1e-9 rad (f32 rounds a unit vector by 6e-8).
        let turned = Cylinder {
            axis: (axis + 1e-9 * side_dir).normalize(),
            ..cyl
        };
        let is_wall = |k: &ClassKey| k.events().all(|e| e.0 <= 1);
        let model = |c: &Cylinder, k: &ClassKey| c.extended(k).unwrap();
        let sub = Subject {
            set,
            oracle: cyl.oracle(),
            model: &|k| model(&cyl, k),
            perturbed: &|k| vec![model(&grown, k), model(&shifted, k), model(&turned, k)],
            size: r.max(height),
            tol: CYLINDER_TOL,
            f32_miss: F32_MISS_CURVED,
            solve: &|e, p, k| cyl.solve(e, p, k, &OPTS),
            solve32: &|e, p, k, d64| {
                let (e32, p32) = rel32(e, p);
                let c = vitreous_core::twin::cylinder(&cyl, e).unwrap();
                let s32 = c.solve(e32, p32, k, &OPTS);
                if is_wall(k) {
                    solved32(&vitreous_core::f32::cylinder::Walls(&c), s32, e, k, p, d64)
                } else {
                    solved32(&c, s32, e, k, p, d64)
                }
            },
            // Conservative: the least distance from any of the surfaces' extensions.
            f32_may_lose: &|_| false,
            clearance: &|p| {
                let q = p - cyl.base;
                let z = q.dot(axis);
                let rho = (q - z * axis).length();
                let outer = (rho - r).max((z - height).max(-z)).abs();
                match cyl.wall {
                    Some(w) => outer
                        .min((rho - cyl.inner_radius()).abs())
                        .min((z - w.bottom).abs()),
                    None => outer,
                }
            },
        };
        check_ray(&sub, eye, (target - eye).normalize(), dist, t)
    });
    assert!(t.get("solved") >= cases as usize, "{} solved", t.get("solved"));
    // Paths that mix the walls and the caps are not enumerated (the classifier calls them
    // `other`: 9.8 % of the branches, measured 2026-12-16; they are shot from a grid of rays,
    // `cylinder_mixed_classes_solve_to_their_ray`); the wall solver models infinite
    // walls, which a finite glass's ray leaves (1.1 %).
    t.at_most("cylinder", "branches of unlisted classes", "branches", 0.12);
    t.at_most(
        "cylinder",
        "branches outside the solver's model",
        "branches",
        0.02,
    );
    assert_eq!(t.get("branches of unsupported classes"), 0);
    // The f32 answers not compared with f64 (each still traced): 15 % ill-conditioned (most with
    // several images), 10.7 % and 5.5 % with the eye or the point near the glass, measured then.
    t.at_most("cylinder", "f32 not held: ill-conditioned", "solved", 0.20);
    t.at_most(
        "cylinder",
        "f32 not held: the eye within 1e-4 of the glass",
        "solved",
        0.14,
    );
    t.at_most(
        "cylinder",
        "f32 not held: the point within 1e-5 of the glass",
        "solved",
        0.08,
    );
    t.at_most("cylinder", "f32 not held: at the f32 floor", "solved", 0.005);
}

/// The solver under test: `(ball, eye, point, key, aside)`, `aside` a unit vector drawn with the
/// instance (a direction to a neighbouring point).
type BallSolve<'a> = &'a (dyn Fn(&Sphere, Vec3, Vec3, &ClassKey, Vec3) -> Solution + Sync);

/// Random balls, eyes and points (the eye 1e-6 to 20 radii from the surface), each class a ray
/// takes solved by `solve` and checked by `check_ray`.
fn sphere_instances(name: &str, cases: u32, solve: BallSolve) -> Tally {
    let dims = (0.1f64..5.0, n_glass(), n_medium());
    let eye = (
        0.0f64..3.1,
        0.0f64..6.2,
        prop_oneof![1 => log10(-6.0, -2.0), 3 => log10(-2.0, 1.3)],
    );
    let aim = (
        (0.0f64..3.1, 0.0f64..6.2, 0.0f64..1.0),
        prop_oneof![1 => log10(-6.0, -3.0), 3 => log10(-3.0, 1.0)],
    );
    common::run(name, cases, (dims, eye, aim), |v, t| {
        let ((r, n, nm), (ea, eb, er), ((ta, tb, tr), dist)) = v;
        let ball = Sphere::new(Vec3::new(-0.3, 0.2, 0.5), r, n, nm).unwrap();
        let eye = ball.center + (1.0 + er) * r * unit(ea, eb);
        let set = ball.classes(eye, &LISTING).unwrap();
        let target = ball.center + tr * r * unit(ta, tb);
        let big = Sphere::new(ball.center, r * (1.0 + 1e-9), n, nm).unwrap();
        let off = (ball.center - eye).any_orthonormal_vector();
        let moved = Sphere::new(ball.center + 1e-9 * (ball.center - eye).length() * off, r, n, nm).unwrap();
        let aside = unit(ta + 1.0, tb + 2.0);
        let sub = Subject {
            set,
            oracle: ball.oracle(),
            model: &|k| ball.extended(k).unwrap(),
            perturbed: &|_| {
                vec![
                    Model::Glass(Box::new(big.oracle())),
                    Model::Glass(Box::new(moved.oracle())),
                ]
            },
            size: r,
            tol: BALL_TOL,
            f32_miss: F32_MISS_CURVED,
            solve: &|e, p, k| solve(&ball, e, p, k, aside),
            solve32: &|e, p, k, d64| {
                let b32 = vitreous_core::twin::sphere(&ball, e).unwrap();
                let (e32, p32) = rel32(e, p);
                solved32(&b32, b32.solve(e32, p32, k, &OPTS), e, k, p, d64)
            },
            f32_may_lose: &|_| false,
            clearance: &|p| ((p - ball.center).length() - r).abs(),
        };
        check_ray(&sub, eye, (target - eye).normalize(), dist, t)
    })
}

/// `Sphere::solve_toward`, started from the eye ray of a point 1e-3 radii away (as the renderer's
/// tessellation starts a midpoint from an edge's end), on the same instances as the full search:
/// every answer traced by the oracle, and solved wherever the full search solves.
#[test]
fn sphere_solves_toward_a_neighbour_follow_their_class() {
    let cases = common::cases(500);
    // Answers the secant found (the full search walks at least 129 rays).
    let (hinted, near) = (AtomicUsize::new(0), AtomicUsize::new(0));
    let t = sphere_instances("sphere toward", cases, &|ball, e, p, k, aside| {
        let n = ball.solve(e, p + 1e-3 * ball.radius * aside, k, &OPTS);
        let s = ball.solve_toward(e, p, k, &OPTS, n.is_solved().then_some(n.direction));
        if n.is_solved() {
            near.fetch_add(1, Ordering::Relaxed);
            if s.iterations < 129 {
                hinted.fetch_add(1, Ordering::Relaxed);
            }
        }
        s
    });
    assert!(t.get("solved") >= cases as usize, "{} solved", t.get("solved"));
    let (hinted, near) = (hinted.into_inner(), near.into_inner());
    eprintln!("sphere toward: {hinted} of {near} solves from a neighbour's ray found by the secant");
    // Measured 2026-12-16: 3,216 of 3,276 (98.2 %); the rest fell back to the full search.
    assert!(hinted * 10 >= near * 9, "{hinted} of {near} by the secant");
}

/// `Sphere::solve_beside` from the same neighbours (the renderer's solve of a midpoint from an
/// edge's end): it keeps to the neighbour's sheet and searches only near its ray where the secant
/// does not converge. Every answer is traced by the oracle; where it finds none, the full search
/// must find the point's image (a ray reaches it) and does, and that may happen only rarely: where
/// the point's ray is far from the neighbour's (the eye or the point very near the glass).
#[test]
fn sphere_solves_beside_a_neighbour_follow_their_class() {
    let cases = common::cases(500);
    let (beside, missed) = (AtomicUsize::new(0), AtomicUsize::new(0));
    let t = sphere_instances("sphere beside", cases, &|ball, e, p, k, aside| {
        let n = ball.solve(e, p + 1e-3 * ball.radius * aside, k, &OPTS);
        if !n.is_solved() {
            return ball.solve_toward(e, p, k, &OPTS, None);
        }
        beside.fetch_add(1, Ordering::Relaxed);
        let s = ball.solve_beside(e, p, k, &OPTS, n.direction);
        if s.is_solved() {
            return s;
        }
        missed.fetch_add(1, Ordering::Relaxed);
        ball.solve(e, p, k, &OPTS)
    });
    assert!(t.get("solved") >= cases as usize, "{} solved", t.get("solved"));
    let (beside, missed) = (beside.into_inner(), missed.into_inner());
    eprintln!("sphere beside: {missed} of {beside} points not found near the neighbour's ray");
    assert!(missed * 100 <= beside, "{missed} of {beside} not found beside");
}

#[test]
fn sphere_solves_follow_their_class() {
    let cases = common::cases(1500);
    let t = sphere_instances("sphere", cases, &|ball, e, p, k, _| ball.solve(e, p, k, &OPTS));
    assert!(t.get("solved") >= cases as usize, "{} solved", t.get("solved"));
    assert_eq!(t.get("branches of unlisted classes"), 0);
    assert_eq!(t.get("branches of unsupported classes"), 0);
    // The f32 answers not compared with f64 (each still traced): 25.6 % ill-conditioned (all but
    // 11 of them with several images: a ball's reflection and transmission near their caustics),
    // 9.4 % and 6.0 % with the eye or the point near the glass, measured 2026-12-16.
    t.at_most("sphere", "f32 not held: ill-conditioned", "solved", 0.32);
    t.at_most(
        "sphere",
        "f32 not held: the eye within 1e-4 of the glass",
        "solved",
        0.12,
    );
    t.at_most(
        "sphere",
        "f32 not held: the point within 1e-5 of the glass",
        "solved",
        0.08,
    );
    t.at_most("sphere", "f32 not held: at the f32 floor", "solved", 0.005);
}

/// A reproducible stream of uniform numbers in [0, 1) from `seed` (a 64-bit LCG's top 53 bits).
fn uniform(seed: u64) -> impl FnMut() -> f64 {
    let mut state = seed;
    move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A drinking glass's and a solid cylinder's classes that mix walls and flat faces (in through
/// the wall, out through the bottom; the floor's mirror image seen through the walls), which
/// have no cross-section solver: random cups and cylinders, random eye rays split by the oracle to
/// 6 events, a point on each escaped branch of such a class. The core's shot answer, followed by
/// the oracle through the finite glass, must take the class and pass within 1e-9 of the point
/// (relative to the path's length), with the oracle's weight; the fast form (`solve_seeded` from
/// the branch's own eye ray turned by 1e-3, as a mesh's neighbour gives it, vertex only) too.
#[test]
fn cylinder_mixed_classes_solve_to_their_ray() {
    let mut next = uniform(0x6d69_7865u64);
    let only = SolveOptions {
        vertex_only: true,
        ..OPTS
    };
    let (mut branches_seen, mut solved, mut fast_solved, mut other_image) = (0usize, 0usize, 0usize, 0usize);
    let mut worst: f64 = 0.0;
    for case in 0..60 {
        let r = 0.3 + 2.0 * next();
        let height = r * (1.0 + 3.0 * next());
        let n = 1.2 + 0.8 * next();
        let wall = (case % 3 != 0).then_some(Wall {
            thickness: r * (0.05 + 0.4 * next()),
            bottom: height * (0.05 + 0.3 * next()),
        });
        let axis = unit(3.0 * next(), 6.2 * next());
        let cyl = Cylinder::new(Vec3::new(0.2, 0.1, -0.3), axis, height, r, wall, n, 1.0).unwrap();
        let oracle = cyl.oracle();
        let (u, v) = axis.any_orthonormal_pair();
        let around = 6.2 * next();
        let side = u * around.cos() + v * around.sin();
        let eye = cyl.base + axis * (height * (2.0 * next() - 0.5)) + side * (r * (1.5 + 6.0 * next()));
        let mid = cyl.base + axis * (0.5 * height);
        for _ in 0..12 {
            let target =
                mid + axis * (height * (next() - 0.5)) + axis.cross(side) * (r * (2.0 * next() - 1.0));
            let dir = (target - eye).normalize();
            for b in branches(&oracle, eye, dir, 6, 1e-4, Fresnel::Exact) {
                let Some(key) = key_of(&b.steps) else { continue };
                if !b.escaped || !vitreous_core::f64::cylinder::is_mixed(&key) {
                    continue;
                }
                branches_seen += 1;
                let point = b.origin + (0.2 + 2.0 * next()) * r * b.direction;
                let judge = |s: &Solution, what: &str| -> bool {
                    let f = follow(&oracle, &b.steps, eye, s.direction, Fresnel::Exact);
                    match f {
                        Ok(f) if f.reaches(point, eye, 1e-9) => {
                            if !s.weight.is_nan() && what == "full" {
                                assert!(
                                    (s.weight - f.weight).abs() <= 1e-9,
                                    "{}: weight {} against the oracle's {}",
                                    cyl.label(&key),
                                    s.weight,
                                    f.weight
                                );
                            }
                            true
                        }
                        _ => false,
                    }
                };
                let full = cyl.solve(eye, point, &key, &OPTS);
                if full.is_solved() {
                    if judge(&full, "full") {
                        solved += 1;
                        let f = follow(&oracle, &b.steps, eye, full.direction, Fresnel::Off).unwrap();
                        worst = worst.max(f.miss(point, eye));
                    } else {
                        // Another image through the extended surfaces: it must still be one there.
                        let e = cyl
                            .follow_extended(&key, eye, full.direction, FresnelModel::Off)
                            .unwrap();
                        assert!(e.traced.relative_miss(point, eye) <= 1e-9, "{}", cyl.label(&key));
                        other_image += 1;
                    }
                }
                let (a, c) = dir.any_orthonormal_pair();
                let near = (dir + 1e-3 * (a * (next() - 0.5) + c * (next() - 0.5))).normalize();
                let seeds = vitreous_core::f64::shoot::Seeds::default();
                let fast = cyl.solve_seeded(eye, point, &key, &only, Some(near), &seeds);
                if fast.is_solved() && judge(&fast, "fast") {
                    fast_solved += 1;
                }
            }
        }
    }
    eprintln!(
        "mixed classes: {branches_seen} branches, {solved} solved to their ray (worst miss {worst:.1e}), \
         {other_image} to another image, {fast_solved} from a neighbour's ray"
    );
    assert!(branches_seen > 300, "{branches_seen} branches of mixed classes");
    assert!(
        solved as f64 >= 0.97 * branches_seen as f64,
        "{solved} of {branches_seen}"
    );
    assert!(
        fast_solved as f64 >= 0.97 * branches_seen as f64,
        "{fast_solved} of {branches_seen}"
    );
}

/// `SolveOptions::vertex_only` skips the condition estimate, the polished ray's weight and, where
/// the iteration's answer already stands, the polish, not the answer: on random balls and cups,
/// every class, points inside and outside, the same status as the full solve, an eye ray that the
/// oracle traces to within `sqrt(eps) / 64` of the point, the virtual vertex and direction within
/// 1e-8 of the full solve's, and no condition.
#[test]
fn vertex_only_solves_give_the_full_solve_s_vertex() {
    let mut next = uniform(0x2018_5eedu64);
    let only = SolveOptions {
        vertex_only: true,
        ..OPTS
    };
    let (mut compared, mut solved) = (0, 0);
    for _ in 0..40 {
        let r = 0.2 + 2.0 * next();
        let n = 1.2 + next();
        let ball = Sphere::new(Vec3::new(0.1, -0.2, 0.3), r, n, 1.0).unwrap();
        let axis = unit(3.0 * next(), 6.2 * next());
        let wall = (next() < 0.5).then_some(Wall {
            thickness: 0.3 * r,
            bottom: 0.2 * r,
        });
        let cup = Cylinder::new(Vec3::new(0.1, -0.2, 0.3), axis, 2.0 * r, r, wall, n, 1.0).unwrap();
        let eye = Vec3::new(0.1, -0.2, 0.3) + (3.0 + 5.0 * next()) * r * unit(3.0 * next(), 6.2 * next());
        let point = Vec3::new(0.1, -0.2, 0.3) + 3.0 * r * next() * unit(3.0 * next(), 6.2 * next());
        let mut check =
            |full: Solution, fast: Solution, follow: &dyn Fn(Vec3) -> Option<vitreous_oracle::Followed>| {
                assert_eq!(full.status, fast.status);
                if fast.is_solved() {
                    // The fast answer's own eye ray, traced forward by the oracle (exact Snell, on the
                    // surfaces the solver models), passes within sqrt(eps) / 64 of the point (relative
                    // to the path's length), and its vertex lies near the full solve's (relative to
                    // the distance from the eye).
                    let f = follow(fast.direction).expect("the fast answer's ray takes the path");
                    let miss = f.miss(point, eye);
                    assert!(miss <= f64::EPSILON.sqrt() / 64.0, "miss {miss:e}");
                    let far = (full.virtual_vertex - eye).length();
                    assert!(
                        (full.virtual_vertex - fast.virtual_vertex).length() <= 1e-8 * far,
                        "{fast:?} against {full:?}"
                    );
                    assert!((full.direction - fast.direction).length() <= 1e-8);
                    // No estimate (0) where the answer was shot; a planar path's closed form stays.
                    let same = (fast.condition, fast.fragile) == (full.condition, full.fragile);
                    assert!(fast.condition == 0.0 || same, "{fast:?} against {full:?}");
                    solved += 1;
                }
                compared += 1;
            };
        for c in ball.classes(eye, &LISTING).unwrap().kept() {
            let model = ball.extended(&c.key).unwrap();
            let follow = |d: Vec3| model.follow(&steps(&c.key), eye, d, Fresnel::Off).ok();
            check(
                ball.solve(eye, point, &c.key, &OPTS),
                ball.solve(eye, point, &c.key, &only),
                &follow,
            );
            // From a neighbour's ray a tenth of a radian off: the secant often fails, and the
            // window's search (whose edges drawing leaves a millionth of a radian wide) decides.
            let straight = (point - eye).normalize();
            let (a, b) = straight.any_orthonormal_pair();
            let toward = (straight + 0.1 * (next() - 0.5) * a + 0.1 * (next() - 0.5) * b).normalize();
            check(
                ball.solve_beside(eye, point, &c.key, &OPTS, toward),
                ball.solve_beside(eye, point, &c.key, &only, toward),
                &follow,
            );
        }
        for c in cup.classes(eye, &LISTING).unwrap().kept() {
            let model = cup.extended(&c.key).unwrap();
            let follow = |d: Vec3| model.follow(&steps(&c.key), eye, d, Fresnel::Off).ok();
            check(
                cup.solve(eye, point, &c.key, &OPTS),
                cup.solve(eye, point, &c.key, &only),
                &follow,
            );
        }
    }
    assert!(
        compared > 400 && solved > 100,
        "{compared} compared, {solved} solved"
    );
}
