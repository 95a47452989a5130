//! Property tests of the slab solvers over random geometry: every answer is traced forward by the
//! independent oracle (`vitreous-oracle`'s plane tracer: Snell's law and Fresnel written out), and
//! compared with the quartic oracle, the f32 twin and the Fermat chain.
//!
//! Instances are made forward: an eye ray at a chosen angle of incidence is traced through the slab
//! and the point placed on the ray that leaves it, so a path exists by construction. The angle is
//! drawn to reach the hard cases: anywhere below the largest, within 1e-9 to 1e-2 rad of the
//! critical angle (a medium denser than the glass: total reflection beyond it), within 1e-6 to
//! 1e-2 rad of grazing (beyond 89.9 degrees). The glass's index runs from 1 to 4 (and within 5 %
//! of 1), the medium's from 1 to 2, the eye and the point from 1e-6 to 1e2 from the faces along
//! the ray. Nothing
//! is filtered out: where the problem amplifies rounding, the bound takes the amplification in (a
//! one-ulp change of the eye ray, measured), and a case the chain cannot solve is counted and its
//! share asserted.
use proptest::prelude::*;
use vitreous_core::f64::{Path, Plane, Slab, Vec3, solve_chain, solve_stack};
use vitreous_core::{FresnelModel, SolveOptions, Status, quartic};
use vitreous_oracle::convert::planes;
use vitreous_oracle::{Fresnel, follow_planes, judge_planes};

mod common;
use common::Tally;

const OPTS: SolveOptions = SolveOptions {
    fresnel: FresnelModel::Exact,
    max_iterations: 64,
    vertex_only: false,
};

fn unit(theta: f64, phi: f64) -> Vec3 {
    Vec3::new(theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos())
}

/// A slab instance built forward, and how its angle was drawn.
#[derive(Clone, Debug)]
struct Instance {
    slab: Slab,
    eye: Vec3,
    point: Vec3,
    /// The angle of incidence at the front face.
    theta: f64,
    kind: &'static str,
}

/// The largest angle of incidence from the medium: the critical angle where the medium is denser.
fn largest_theta(ng: f64, nm: f64) -> Option<f64> {
    (nm > ng).then(|| (ng / nm).asin())
}

prop_compose! {
    fn slab_instance()(
        nt in 0.0f64..std::f64::consts::PI, np in 0.0f64..std::f64::consts::TAU,
        h in (-3.0f64..1.0).prop_map(|e| 10f64.powf(e)),
        ng in prop_oneof![1 => Just(1.0f64), 2 => 1.0001f64..1.05, 3 => 1.05f64..3.0, 2 => 3.0f64..4.0],
        nm in prop_oneof![1 => Just(1.0f64), 1 => 1.0f64..2.0],
        mode in prop_oneof![2 => Just(0u8), 2 => Just(1u8), 1 => Just(2u8)], u in 0.0f64..1.0,
        near in -9.0f64..-2.0,
        az in 0.0f64..std::f64::consts::TAU,
        a in prop_oneof![1 => -6.0f64..-3.0, 3 => -3.0f64..2.0].prop_map(|e| 10f64.powf(e)),
        b in prop_oneof![1 => -6.0f64..-3.0, 3 => -3.0f64..2.0].prop_map(|e| 10f64.powf(e)),
    ) -> Instance {
        let n = unit(nt, np);
        let slab = Slab::new(Vec3::new(0.3, -0.2, 0.1), n, h, ng, nm).unwrap();
        let top = largest_theta(ng, nm).unwrap_or(std::f64::consts::FRAC_PI_2);
        let (theta, kind) = match (mode, largest_theta(ng, nm)) {
            (0, _) => (u * top, "ordinary"),
            (1, Some(c)) => (c - 10f64.powf(near), "near the critical angle"),
            // Within 1e-6 to 1e-2 rad of grazing incidence (89.43 to 89.99994 degrees), or of
            // the critical angle.
            _ => (top - 10f64.powf(near.max(-6.0)), "near grazing"),
        };
        let (e1, e2) = n.any_orthonormal_pair();
        let dir = -n * theta.cos() + (e1 * az.cos() + e2 * az.sin()) * theta.sin();
        let foot = slab.front.point + (e1 * 0.37 - e2 * 0.21);
        // The eye `a` from the face along the ray, the point `b` beyond the back face along it.
        let eye = foot - dir * a;
        let path = slab.transmission_path(eye).unwrap();
        let (p, n_eye) = planes(&path);
        let point = follow_planes(&p, n_eye, eye, dir, Fresnel::Off)
            .map(|f| f.origin + f.direction * b)
            .unwrap_or(Vec3::NAN);
        Instance { slab, eye, point, theta, kind }
    }
}

/// The oracle's relative miss of the eye ray `d` through the slab's path, the path's amplification
/// of rounding ([`vitreous_oracle::judge`]), and the path's Fresnel weight with its slope.
fn traced(path: &Path, eye: Vec3, point: Vec3, d: Vec3) -> (f64, f64, Option<(f64, f64)>) {
    let (p, n_eye) = planes(path);
    match judge_planes(&p, n_eye, eye, d, point, Fresnel::Exact) {
        Ok(j) => (j.miss, j.amplification, Some((j.followed.weight, j.weight_slope))),
        Err(_) => (f64::INFINITY, 0.0, None),
    }
}

fn run_slabs(name: &str, check: impl Fn(&Instance, &mut Tally) -> Result<(), TestCaseError>) -> Tally {
    common::run(name, common::cases(2000), slab_instance(), |inst, t| {
        if !inst.point.is_finite() {
            // The forward trace itself failed (a grazing ray that the back face does not meet
            // within 1e6): counted, at most a stated share.
            t.count("instances the forward trace could not make");
            return Ok(());
        }
        t.count(inst.kind);
        check(&inst, t)
    })
}

#[test]
fn slab_eye_ray_passes_through_the_point() {
    let t = run_slabs("slab", |inst, t| {
        let (slab, eye, point) = (&inst.slab, inst.eye, inst.point);
        let s = slab.refraction(eye, point, &OPTS);
        prop_assert_eq!(s.status, Status::Solved, "{:?}", inst);
        let path = slab.transmission_path(eye).unwrap();
        let (miss, amplification, weight) = traced(&path, eye, point, s.direction);
        // A few ulps at each event, amplified: 32 ulp times the amplification; and of the
        // coordinates, relative to the path (the scene 1e-3 across at 0.7 from the origin).
        let magnitude = [eye, point, slab.front.point]
            .into_iter()
            .map(|v| v.abs().max_element())
            .fold(0.0, f64::max)
            / (point - eye).length();
        let tol = 32.0 * f64::EPSILON * (amplification + magnitude);
        t.worst("miss (of its bound)", miss / tol);
        prop_assert!(miss <= tol, "relative miss {miss:e} over {tol:e} ({:?})", inst);
        // The solver's weight is the product of the traced events' Fresnel weights, to 1e-12 plus
        // 64 ulp of the weight's slope in the rounding of any event's ray (a grazing exit from
        // glass of nearly the medium's index: the traced exit cosine is 3e-5 off, the solver's,
        // equal to the entry's by symmetry, is right).
        let (w, slope) = weight.unwrap_or((f64::NAN, 0.0));
        let w_tol = 1e-12 + 64.0 * f64::EPSILON * slope;
        t.worst("weight (of its bound)", (s.weight - w).abs() / w_tol);
        prop_assert!(
            (s.weight - w).abs() <= w_tol,
            "weight {} vs traced {w} ({:?})",
            s.weight,
            inst
        );
        // The virtual vertex is on the eye ray, ahead.
        let v = s.virtual_vertex - eye;
        prop_assert!(v.cross(s.direction).length() <= 1e-9 * v.length().max(1e-300));
        prop_assert!(v.dot(s.direction) > 0.0);
        Ok(())
    });
    for kind in ["ordinary", "near the critical angle", "near grazing"] {
        assert!(t.get(kind) >= 150, "only {} {kind} instances", t.get(kind));
    }
    t.at_most(
        "slab",
        "instances the forward trace could not make",
        "cases",
        0.01,
    );
}

/// A polynomial in `p`, lowest power first.
type Poly = [f64; 5];

fn mul(a: &Poly, b: &Poly) -> Poly {
    let mut r = [0.0; 5];
    for i in 0..5 {
        for j in 0..5 - i {
            r[i + j] += a[i] * b[j];
        }
    }
    r
}

/// The slab quartic in `p = sin^2(theta)` written out again from its definition (the quartic
/// module's doc): `q^2 - 4 X^2 a^2 p (1-p)(mu^2-p)^2` with
/// `q = X^2 (1-p)(mu^2-p) + a^2 p (mu^2-p) - H^2 p (1-p)`.
fn slab_quartic(a: f64, h: f64, x: f64, mu: f64) -> Poly {
    let m2 = mu * mu;
    let one_minus = [1.0, -1.0, 0.0, 0.0, 0.0];
    let mu_minus = [m2, -1.0, 0.0, 0.0, 0.0];
    let p = [0.0, 1.0, 0.0, 0.0, 0.0];
    let om_mm = mul(&one_minus, &mu_minus);
    let p_mm = mul(&p, &mu_minus);
    let p_om = mul(&p, &one_minus);
    let mut q = [0.0; 5];
    for i in 0..5 {
        q[i] = x * x * om_mm[i] + a * a * p_mm[i] - h * h * p_om[i];
    }
    let sq = mul(&q, &q);
    let rest = mul(&mul(&p_om, &mu_minus), &mu_minus);
    let mut out = [0.0; 5];
    for i in 0..5 {
        out[i] = sq[i] - 4.0 * x * x * a * a * rest[i];
    }
    out
}

/// `P(p)`, `P'(p)` and `sum_i |c_i| |p|^i`.
fn eval(c: &Poly, p: f64) -> (f64, f64, f64) {
    let (mut v, mut d, mut abs) = (0.0, 0.0, 0.0);
    for i in (0..5).rev() {
        d = d * p + v;
        v = v * p + c[i];
        abs = abs * p.abs() + c[i].abs();
    }
    (v, d, abs)
}

#[test]
fn quartic_oracle_agrees_with_the_iterative_solver() {
    // The quartic holds for one medium on both sides; here the medium is air and the angle any.
    let strategy = slab_instance().prop_map(|mut inst| {
        inst.slab.n_medium = 1.0;
        inst
    });
    let t = common::run("quartic", common::cases(2000), strategy, |inst, t| {
        let (slab, eye, point) = (&inst.slab, inst.eye, inst.point);
        if !point.is_finite() {
            t.count("instances the forward trace could not make");
            return Ok(());
        }
        let s = slab.refraction(eye, point, &OPTS);
        prop_assert_eq!(s.status, Status::Solved);
        let n = slab.front.normal;
        let a = slab.front.signed_distance(eye) + slab.back().signed_distance(point);
        let rel = point - eye;
        let x = (rel - rel.dot(n) * n).length();
        let ts = s.theta.tan();
        if x <= 1e-12 * rel.length() {
            // On the normal: p = 0 is the root.
            t.count("on the normal");
            prop_assert!(ts <= 1e-11, "tan(theta) {ts:e} on the normal");
            return Ok(());
        }
        let c = slab_quartic(a, slab.thickness, x, slab.n_glass);
        let ps = s.theta.sin().powi(2);
        // The solver's answer is a root of the quartic to rounding: its backward error, in ulps
        // of the polynomial's terms at the root.
        let (v, dv, abs) = eval(&c, ps);
        let backward = v.abs() / (f64::EPSILON * abs);
        t.worst("backward error in ulps", backward);
        // The quartic squares the slab equation twice: a backward-stable root of the equation is
        // one of the quartic to a few hundred ulps of its terms (worst measured 2026-12-16: 120).
        prop_assert!(
            backward <= 1024.0,
            "P(p) = {v:e}, {backward:.1} ulps of its terms ({:?})",
            inst
        );
        // And the closed form agrees where its root is well conditioned: a one-ulp change of the
        // coefficients moves p by kappa ulps.
        let kappa = abs / (ps * dv).abs().max(f64::MIN_POSITIVE);
        if slab.n_glass == 1.0 {
            // The quartic degenerates (a double factor (1 - p)^2): the closed form has no
            // well-defined root to compare.
            t.count("n = 1: the quartic degenerates");
            return Ok(());
        }
        let Some(tq) = quartic::slab_tan_theta(a, slab.thickness, x, slab.n_glass) else {
            t.count("the closed form finds no root");
            return Ok(());
        };
        let pq = tq * tq / (1.0 + tq * tq);
        // Ferrari's method is not backward stable: where its root is not a root of the quartic
        // to the solver's standard, it is no oracle (near normal incidence through dense films).
        let (vq, _, absq) = eval(&c, pq);
        if vq.abs() / (f64::EPSILON * absq) > 1024.0 {
            t.count("the closed form's root is not a root to 1024 ulps");
            return Ok(());
        }
        // Two roots that both satisfy the quartic to 1024 ulps differ by at most 2048 kappa ulps.
        let forward = (pq - ps).abs() / (f64::EPSILON * kappa.max(1.0) * ps);
        t.worst("closed form's error in kappa ulps", forward);
        prop_assert!(
            forward <= 2048.0,
            "oracle {tq} vs solver {ts} (kappa {kappa:.1e}, {:?})",
            inst
        );
        Ok(())
    });
    // Ferrari's closed form loses its root (its own check of the unsquared equation to 1e-6
    // fails) in 60 % of these hard cases (near grazing and normal incidence, films far thinner
    // than the gap; measured 2026-12-16); the backward error above judges every case.
    t.at_most("quartic", "the closed form finds no root", "cases", 0.65);
    t.at_most(
        "quartic",
        "the closed form's root is not a root to 1024 ulps",
        "cases",
        0.10,
    );
}

#[test]
fn f32_twin_agrees_with_f64() {
    let t = run_slabs("f32", |inst, t| {
        let (slab, eye, point) = (&inst.slab, inst.eye, inst.point);
        let s = slab.refraction(eye, point, &OPTS);
        prop_assert_eq!(s.status, Status::Solved);
        let path = slab.transmission_path(eye).unwrap();
        let (_, amplification, _) = traced(&path, eye, point, s.direction);
        // Coordinates relative to the eye.
        // The front face anchored at the eye's foot, as the twin does.
        let foot = -slab.front.signed_distance(eye) * slab.front.normal;
        let s32 = vitreous_core::f32::Slab::new(
            foot.as_vec3(),
            slab.front.normal.as_vec3(),
            slab.thickness as f32,
            slab.n_glass as f32,
            slab.n_medium as f32,
        )
        .unwrap()
        .refraction(vitreous_core::f32::Vec3::ZERO, (point - eye).as_vec3(), &OPTS);
        // f32 holds 1e-5 of the scene where a one-ulp change of the ray is amplified less than
        // 80 times and the scene's features are not below its resolution (the eye or the point
        // 1e-6 of the scale from a face, a film 1e-4 of it thin).
        let scale = (point - eye).length() + slab.thickness;
        let fine = [
            slab.front.signed_distance(eye).abs(),
            slab.back().signed_distance(point).abs(),
            slab.thickness,
        ]
        .into_iter()
        .fold(f64::INFINITY, f64::min)
            / scale;
        if f32::EPSILON as f64 * amplification > 1e-5 || fine < 1e-4 {
            t.count("f32 not held: beyond f32's resolution");
            if s32.is_solved() {
                // Still a path of its own rounded slab: its ray, traced in f64 there, passes the
                // point rounded.
                let twin = vitreous_core::twin::path(&path, eye);
                let (p32, n32) = vitreous_oracle::convert::planes32(&twin);
                let target = (point - eye).as_vec3().as_dvec3();
                let miss = |d: Vec3| {
                    follow_planes(&p32, n32, Vec3::ZERO, d, Fresnel::Off)
                        .map_or(f64::INFINITY, |f| f.miss(target, Vec3::ZERO))
                };
                let d32 = s32.direction.as_dvec3();
                let m = miss(d32);
                let (e1, e2) = d32.any_orthonormal_pair();
                let nearby = [e1, -e1, e2, -e2]
                    .into_iter()
                    .any(|e| miss((d32 + 2.4e-7 * e).normalize()).is_finite());
                let rounded = miss(s.direction.as_vec3().as_dvec3()).is_finite();
                if !m.is_finite() && (nearby || !rounded) {
                    // Within two f32 ulps of the critical angle or of grazing: its ray is totally
                    // reflected or misses a face, one two ulps away (or the f64 answer's rounded)
                    // does too or passes.
                    t.count("f32 answer within rounding of the path's edge");
                    return Ok(());
                }
                // Beyond f32's resolution only that it is a path at all: a scene of 1e6 units about
                // a slab 1 unit thick is rounded by 0.06 units (worst measured 2026-12-16: 5.8e-3).
                if !m.is_finite() {
                    // Its ray takes no path on its own slab: a wrong answer where the geometry is
                    // finer than f32 (the eye 1e-12 from the face at 1e-6 rad from grazing).
                    t.count("f32 answer wrong beyond f32's resolution");
                    return Ok(());
                }
                let b = 0.05f64.max(64.0 * f32::EPSILON as f64 * amplification);
                t.worst(
                    "f32 miss on its own slab, beyond resolution (of its bound)",
                    m.min(b) / b,
                );
                prop_assert!(
                    m <= b,
                    "the f32 answer misses by {m:e} on its own slab ({:?})",
                    inst
                );
            }
            return Ok(());
        }
        t.count("f32 held");
        prop_assert_eq!(s32.status, Status::Solved, "{:?}", inst);
        let dv = (s32.virtual_vertex.as_dvec3() + eye - s.virtual_vertex).length() / scale;
        let dd = (s32.direction.as_dvec3() - s.direction).length();
        // 1e-5, or 8 f32 ulp of the ray amplified (up to 80 times here).
        let bound = 1e-5f64.max(8.0 * f32::EPSILON as f64 * amplification);
        t.worst("f32 deviation (of its bound)", dv.max(dd) / bound);
        prop_assert!(
            dv <= bound && dd <= bound,
            "f32 deviation: V {dv:e}, direction {dd:e} ({:?})",
            inst
        );
        // The weight's slope in the angle is steep for dense glass at oblique incidence.
        let dw = (s32.weight as f64 - s.weight).abs();
        t.worst("f32 weight", dw);
        prop_assert!(dw <= 1e-4, "weight {} vs {}", s32.weight, s.weight);
        Ok(())
    });
    // Measured 2026-12-16: 26 % of the cases lie beyond f32 (a third of the eyes and points are
    // within 1e-4 of a face by construction, and the cases near grazing or the critical angle).
    assert!(
        t.get("f32 held") >= 400,
        "only {} f32 answers held",
        t.get("f32 held")
    );
    t.at_most("f32", "f32 not held: beyond f32's resolution", "cases", 0.85);
    t.at_most("f32", "f32 answer wrong beyond f32's resolution", "cases", 0.01);
}

#[test]
fn chain_solver_matches_the_stack_solver_on_parallel_planes() {
    let t = run_slabs("chain", |inst, t| {
        let (slab, eye, point) = (&inst.slab, inst.eye, inst.point);
        let n = slab.front.normal;
        let path = slab.transmission_path(eye).unwrap();
        let planes: Vec<Plane> = path.events().iter().map(|e| e.plane).collect();
        let indices = [slab.n_medium, slab.n_glass, slab.n_medium];
        let st = solve_stack(eye, &planes, &indices, point, &OPTS).unwrap();
        let (_, amplification, _) = traced(&path, eye, point, st.dirs[0]);
        // Fermat's optical length is flat along the planes near grazing: the chain may not
        // converge there; the parallel stack solver is the one used for such paths.
        let Ok(ch) = solve_chain(eye, &planes, &indices, point, &OPTS) else {
            t.count("the chain does not converge");
            if inst.kind == "ordinary" && inst.theta < 85f64.to_radians() {
                t.count("the chain does not converge below 85 degrees");
            }
            return Ok(());
        };
        // Within 0.6 degrees of grazing, anywhere on the path, the optical length is flat to
        // rounding along the planes: the chain's minimum is no better defined there.
        let steepest = (0..3).map(|j| st.dirs[j].dot(n).abs()).fold(1.0f64, f64::min);
        if steepest < 1e-2 {
            t.count("not compared: within 0.6 degrees of grazing");
            return Ok(());
        }
        let d = (st.dirs[0] - ch.dirs[0]).length();
        // Both converge to the rounding floor: 64 ulp of the direction, times the amplification;
        // the chain's direction is that of its first segment, whose ends are rounded to the
        // coordinates' magnitude (the eye 1e-6 from the face: a million times more).
        let first = (ch.points[1] - eye).length();
        let magnitude = eye.abs().max_element().max(ch.points[1].abs().max_element());
        let bound = 64.0 * f64::EPSILON * (1.0 + amplification) * (1.0 + magnitude / first);
        t.worst("difference relative to its bound", d / bound);
        prop_assert!(
            d <= bound,
            "directions differ by {d:e} (amplification {amplification:.1}, {:?})",
            inst
        );
        Ok(())
    });
    // Measured 2026-12-16: the chain does not converge on 10.8 % of the cases, all but 4 of 2,000
    // near grazing or the critical angle or beyond 85 degrees (the 4: films 1e-3 thin seen from
    // 1e-4, at normal incidence). The stack solver is the one used for parallel planes.
    t.at_most("chain", "the chain does not converge", "cases", 0.15);
    t.at_most(
        "chain",
        "the chain does not converge below 85 degrees",
        "cases",
        0.005,
    );
}

#[test]
fn arbitrary_inputs_never_give_nan() {
    let coord = || prop::array::uniform3(prop_oneof![any::<f64>(), -1e9f64..1e9]);
    let strategy = (
        coord(),
        coord(),
        prop::array::uniform3(any::<f64>()),
        any::<f64>(),
        any::<f64>(),
    );
    common::run("nan", common::cases(2000), strategy, |(e, m, nrm, n1, n2), _| {
        let plane = Plane {
            point: Vec3::ZERO,
            normal: Vec3::from_array(nrm),
        };
        let far = Plane {
            point: Vec3::from_array(nrm),
            normal: Vec3::from_array(nrm),
        };
        for path in [
            Path::new(n1).refract(plane, n2).refract(far, n1),
            Path::new(n1).reflect(plane, n2),
            Path::new(n1)
                .refract(plane, n2)
                .reflect(far, n1)
                .refract(plane, n1),
        ] {
            let s = path.solve(Vec3::from_array(e), Vec3::from_array(m), &OPTS);
            prop_assert!(!s.virtual_vertex.is_nan() && !s.direction.is_nan());
            prop_assert!(!s.theta.is_nan() && !s.phi.is_nan() && !s.weight.is_nan());
            if s.is_solved() {
                prop_assert!(s.virtual_vertex.is_finite() && s.direction.is_finite());
            }
        }
        Ok(())
    });
}

type Solve<'a> = Box<dyn Fn(f64) -> Option<(Vec3, Vec3)> + 'a>;

/// The first-order change of the answer `(V, d)` along a change of one input, by central
/// differences at the step `h` (an answer at `x - h` and `x + h` from `solve`).
fn central(h: f64, solve: &dyn Fn(f64) -> Option<(Vec3, Vec3)>) -> Option<(Vec3, Vec3)> {
    let (vp, dp) = solve(h)?;
    let (vm, dm) = solve(-h)?;
    Some(((vp - vm) / (2.0 * h), (dp - dm) / (2.0 * h)))
}

#[test]
fn slab_derivatives_match_central_differences() {
    use vitreous_core::f64::derivative::Tangent;
    let t = run_slabs("slab derivatives", |inst, t| {
        let (slab, eye, point) = (inst.slab, inst.eye, inst.point);
        let Ok((s, j)) = slab.refraction_jacobian(eye, point, &OPTS) else {
            t.count("no answer");
            return Ok(());
        };
        t.worst("condition", s.condition);
        if s.condition >= 1e6 {
            t.count("condition at least 1e6");
            return Ok(());
        }
        // The step: well inside the smallest length of the instance, so that a step moves no
        // point across a face.
        let (near, far) = slab.faces_from(eye).unwrap();
        let lengths = [
            near.signed_distance(eye).abs(),
            far.signed_distance(point).abs(),
            slab.thickness,
            (point - eye).length(),
        ];
        let small = lengths
            .into_iter()
            .filter(|l| *l > 0.0)
            .fold(f64::INFINITY, f64::min);
        let reach = (eye - slab.front.point).length() + (point - slab.front.point).length();
        let answer = |sl: Slab, e: Vec3, p: Vec3| {
            let s = sl.refraction(e, p, &OPTS);
            s.is_solved().then_some((s.virtual_vertex, s.direction))
        };
        fn with(slab: Slab, eye: Vec3, point: Vec3, f: impl Fn(&mut Slab, f64) + 'static) -> Solve<'static> {
            Box::new(move |h: f64| {
                let mut sl = slab;
                f(&mut sl, h);
                let s = sl.refraction(eye, point, &OPTS);
                s.is_solved().then_some((s.virtual_vertex, s.direction))
            })
        }
        let axis = [Vec3::X, Vec3::Y, Vec3::Z];
        let mut checks: Vec<(&str, Tangent, f64, Solve)> = Vec::new();
        for (i, a) in axis.into_iter().enumerate() {
            let by_point = Tangent {
                vertex: j.by_position.vertex_by_point.col(i),
                direction: j.by_position.direction_by_point.col(i),
            };
            let by_eye = Tangent {
                vertex: j.by_position.vertex_by_eye.col(i),
                direction: j.by_position.direction_by_eye.col(i),
            };
            checks.push((
                "point",
                by_point,
                small,
                Box::new(move |h| answer(slab, eye, point + h * a)),
            ));
            checks.push((
                "eye",
                by_eye,
                small,
                Box::new(move |h| answer(slab, eye + h * a, point)),
            ));
        }
        let n = slab.front.normal;
        checks.push((
            "offset",
            j.by_offset,
            small,
            with(slab, eye, point, move |sl, h| sl.front.point += h * n),
        ));
        checks.push((
            "thickness",
            j.by_thickness,
            small,
            with(slab, eye, point, |sl, h| sl.thickness += h),
        ));
        for (k, axis) in j.tilt_axes.into_iter().enumerate() {
            checks.push((
                "tilt",
                j.by_tilt[k],
                small / reach,
                with(slab, eye, point, move |sl, h| {
                    sl.front.normal = (n + h * axis).normalize()
                }),
            ));
        }
        checks.push((
            "glass index",
            j.by_n_glass,
            1.0,
            with(slab, eye, point, |sl, h| sl.n_glass += h),
        ));
        checks.push((
            "medium index",
            j.by_n_medium,
            1.0,
            with(slab, eye, point, |sl, h| sl.n_medium += h),
        ));
        let dist = (s.virtual_vertex - eye).length();
        // The coordinates' size: a step below about 1e-9 of it is lost in their rounding.
        let magnitude = [eye, point, slab.front.point]
            .into_iter()
            .map(|v| v.abs().max_element())
            .fold(0.0, f64::max);
        // A moderate instance: no length below 1e-3 of the coordinates, and well conditioned.
        let moderate = small >= 1e-3 * magnitude && s.condition < 1e3;
        // The rounding of a central difference's two answers, times the step: a few ulps of the
        // vertex's coordinates, and of a unit direction, amplified by the problem's condition.
        let amplified = s.condition.max(1.0);
        let noise_v = 8.0 * f64::EPSILON * (magnitude + amplified * s.virtual_vertex.abs().max_element());
        let noise_d = 8.0 * f64::EPSILON * amplified;
        for (what, analytic, unit, solve) in &checks {
            let index = *what == "glass index" || *what == "medium index";
            // The scale of each column: the larger of the analytic change and the answer's own
            // scale per unit of the input (the vertex's distance over the unit, one radian over it).
            let vs = analytic.vertex.length().max(1e-6 * dist / unit);
            let ds = analytic.direction.length().max(1e-6 / unit);
            // Central differences are evidence where two steps a factor of 4 apart agree: down a
            // ladder of steps from 1e-3 of the input's scale, the first such pair.
            let mut found = None;
            let mut last: Option<(Vec3, Vec3)> = None;
            for i in 0..8 {
                let h = 1e-3 * unit * 0.25f64.powi(i);
                if !index && h < 1e-9 * magnitude {
                    break;
                }
                let Some(fd) = central(h, solve.as_ref()) else {
                    last = None;
                    continue;
                };
                if let Some(prev) = last {
                    // Within 1e-7 of the column's scale, plus the differences' own rounding.
                    let spread = ((fd.0 - prev.0).length() / (vs + 1e7 * noise_v / h))
                        .max((fd.1 - prev.1).length() / (ds + 1e7 * noise_d / h));
                    if spread <= 1e-7 {
                        found = Some((fd, h));
                        break;
                    }
                }
                last = Some(fd);
            }
            let Some((fd, h)) = found else {
                t.count("columns where central differences settle at no step");
                if moderate {
                    t.count("moderate columns where central differences settle at no step");
                }
                continue;
            };
            t.count("columns checked");
            if moderate {
                t.count("moderate columns checked");
            }
            // Within 1e-6 of the column's scale, plus the differences' own rounding.
            let err = ((fd.0 - analytic.vertex).length() / (vs + 1e6 * noise_v / h))
                .max((fd.1 - analytic.direction).length() / (ds + 1e6 * noise_d / h));
            t.worst("relative error", err);
            prop_assert!(
                err <= 1e-6,
                "{what}: analytic {analytic:?}, central {fd:?}, relative error {err:e} ({inst:?})"
            );
        }
        Ok(())
    });
    eprintln!("{t:?}");
    // Every column of a moderate instance is checked, but for a tilt within 1e-6 rad of the
    // critical angle, which every step crosses (2 of 3994 at the default seed); of the extreme
    // instances (lengths 1e-6 of the coordinates, 1e-6 rad from grazing), those that central
    // differences can resolve.
    assert!(t.get("moderate columns checked") >= 2_000, "{t:?}");
    t.at_most(
        "slab derivatives",
        "moderate columns where central differences settle at no step",
        "moderate columns checked",
        0.002,
    );
    assert!(t.get("columns checked") >= 10_000, "{t:?}");
}

#[test]
fn path_jacobians_through_mirrors_match_central_differences() {
    use vitreous_core::NoPath;
    use vitreous_core::f64::Cuboid;
    use vitreous_core::{ClassKey, Interaction::*};
    let slab = Slab::new(Vec3::ZERO, Vec3::Z, 1.0, 1.5, 1.0).unwrap();
    let eye = Vec3::new(0.3, -0.2, 3.0);
    let cube = Cuboid::axis_aligned(Vec3::ZERO, [1.0, 1.0, 1.0], 1.5, 1.0).unwrap();
    let tir = ClassKey::from_events(&[(2, Refract), (1, Reflect), (3, Refract)]).unwrap();
    let cases = [
        (slab.internal_path(eye, 2).unwrap(), eye, Vec3::new(1.2, 0.7, 1.5)),
        (
            slab.transmission_path(eye).unwrap(),
            eye,
            Vec3::new(1.2, 0.7, -2.5),
        ),
        (cube.path(&tir).unwrap(), Vec3::new(1.6, 4.0, 2.4), Vec3::ZERO),
    ];
    for (path, eye, mut center) in cases {
        if center == Vec3::ZERO {
            // Where the class's light leaves the cube: an eye ray through the top, traced forward.
            let d = (Vec3::new(-0.6, 1.0, 0.0) - eye).normalize();
            let t = vitreous_core::f64::trace(&path, eye, d, FresnelModel::Off).unwrap();
            center = t.origin + 0.8 * t.direction;
        }
        let mut checked = 0;
        for i in 0..40 {
            let t = i as f64 / 40.0;
            let point = center + 0.3 * Vec3::new((7.0 * t).sin(), (5.0 * t).cos(), (3.0 * t).sin());
            let Ok((s, j)) = path.jacobian(eye, point, &OPTS) else {
                continue;
            };
            let h = 1e-6;
            for (k, a) in [Vec3::X, Vec3::Y, Vec3::Z].into_iter().enumerate() {
                for (moved, vertex, dir) in [
                    (0, j.vertex_by_point.col(k), j.direction_by_point.col(k)),
                    (1, j.vertex_by_eye.col(k), j.direction_by_eye.col(k)),
                ] {
                    let at = |sign: f64| {
                        let (e, p) = if moved == 0 {
                            (eye, point + sign * h * a)
                        } else {
                            (eye + sign * h * a, point)
                        };
                        path.solve(e, p, &OPTS)
                    };
                    let (plus, minus) = (at(1.0), at(-1.0));
                    assert!(plus.is_solved() && minus.is_solved());
                    let fv = (plus.virtual_vertex - minus.virtual_vertex) / (2.0 * h);
                    let fd = (plus.direction - minus.direction) / (2.0 * h);
                    let dist = (s.virtual_vertex - eye).length();
                    let scale = 1.0 + vertex.length();
                    assert!(
                        (fv - vertex).length() <= 1e-6 * scale,
                        "{fv} vs {vertex} ({path:?})"
                    );
                    assert!(
                        (fd - dir).length() <= 1e-6 * (1.0 / dist + dir.length()),
                        "{fd} vs {dir}"
                    );
                    checked += 1;
                }
            }
        }
        assert!(checked >= 60, "{checked} columns ({path:?})");
    }
    // A Fermat chain has no closed form here: said so, not guessed.
    let top = Plane::new(Vec3::new(0.0, 0.0, 1.0), Vec3::Z).unwrap();
    let side = Plane::new(Vec3::new(1.0, 0.0, 0.0), Vec3::X).unwrap();
    let chain = Path::new(1.0).refract(top, 1.33).refract(side, 1.0);
    let ceye = Vec3::new(-1.0, 0.5, 1.3);
    let t = vitreous_core::f64::trace(
        &chain,
        ceye,
        Vec3::new(1.0, 0.05, -0.3).normalize(),
        FresnelModel::Off,
    )
    .unwrap();
    let p = t.origin + t.direction;
    assert!(chain.solve(ceye, p, &OPTS).is_solved());
    assert_eq!(chain.jacobian(ceye, p, &OPTS).unwrap_err(), NoPath::Unsupported);
}
