//! The chapter's closed forms, checked against the general solvers in the chapter's own 2-D
//! set-ups (x lateral, y along the normal, the eye at the origin), and its Fresnel weights.
//!
//! The bounds are about ten times the worst measured on 2026-12-16 (relative): Eq. 6 at the solved
//! angle 0 (exact), Eq. 15 3.0e-16, the virtual vertices 3.5e-16 and 1.4e-16, the weights 4.2e-15
//! (a product of up to eight reflectances).
use vitreous::core::f64::{Path, Plane, Slab, Vec3, fresnel, trace};
use vitreous::core::{FresnelModel, NoPath, SolveOptions, Status};

const OPTS: SolveOptions = SolveOptions {
    fresnel: FresnelModel::Exact,
    max_iterations: 64,
    vertex_only: false,
};

fn close(a: Vec3, b: Vec3, tol: f64) -> bool {
    (a - b).length() <= tol * (1.0 + a.length().max(b.length()))
}

/// Eqs. (3)-(7): the slab's front face at y = p (the eye at y = 0 looks down +y), thickness H.
#[test]
fn slab_virtual_vertex_is_eq_7() {
    let (p, h, n2) = (2.0, 1.5, 1.5);
    let slab = Slab::new(Vec3::new(0.0, p, 0.0), Vec3::new(0.0, -1.0, 0.0), h, n2, 1.0).unwrap();
    for (xm, ym) in [(0.7, 5.0), (3.0, 4.0), (10.0, 3.6), (0.0, 6.0)] {
        let m = Vec3::new(xm, ym, 0.0);
        let s = slab.refraction(Vec3::ZERO, m, &OPTS);
        assert_eq!(s.status, Status::Solved);
        // Eq. (6) holds at the solved theta.
        let t = s.theta;
        let rhs = (ym - h) * t.tan() + h * ((1.0 / n2) * t.sin()).asin().tan();
        assert!((rhs - xm).abs() < 3e-15 * (1.0 + xm), "Eq. 6: {rhs} vs {xm}");
        // Eq. (7) with the stable ratio tan(phi)/tan(theta) = k cos(theta)/cos(phi).
        let ratio = if t == 0.0 { 1.0 / n2 } else { s.phi.tan() / t.tan() };
        let l = h * (1.0 - ratio);
        assert!(
            close(s.virtual_vertex, Vec3::new(xm, ym - l, 0.0), 3.5e-15),
            "{:?}",
            s.virtual_vertex
        );
    }
}

/// Eqs. (8)-(16): k internal round trips, V = (x_m, 2p - y_m + 2kD tan(phi)/tan(theta)).
#[test]
fn internal_round_trips_are_eqs_13_and_16() {
    let (p, d, n2) = (3.0, 0.8, 1.6);
    let slab = Slab::new(Vec3::new(0.0, p, 0.0), Vec3::new(0.0, -1.0, 0.0), d, n2, 1.0).unwrap();
    for k in 1..=4u32 {
        for (xm, ym) in [(2.0, 1.0), (5.0, 2.5), (0.3, 0.5)] {
            let m = Vec3::new(xm, ym, 0.0);
            let s = slab.internal_reflection(Vec3::ZERO, m, k, &OPTS);
            assert_eq!(s.status, Status::Solved, "k = {k}");
            let kd = 2.0 * k as f64 * d;
            let y1 = 2.0 * p - ym + kd;
            // Eq. (15).
            let rhs = (y1 - kd) * s.theta.tan() + kd * ((1.0 / n2) * s.theta.sin()).asin().tan();
            assert!((rhs - xm).abs() < 3e-15 * (1.0 + xm));
            let v = Vec3::new(xm, 2.0 * p - ym + kd * s.phi.tan() / s.theta.tan(), 0.0);
            assert!(
                close(s.virtual_vertex, v, 3.5e-15),
                "k = {k}: {:?} vs {v:?}",
                s.virtual_vertex
            );
            // Eqs. (31)-(38), corrected: with exact Fresnel every internal reflection has R(theta).
            let r = fresnel::reflectance_exact(s.theta.cos(), 1.0, n2);
            let w = (1.0 - r) * r.powi(2 * k as i32 - 1) * (1.0 - r);
            assert!(
                (s.weight - w).abs() <= 4.2e-14 * w.max(1e-300),
                "weight {} vs {w}",
                s.weight
            );
        }
    }
}

/// Eqs. (18)-(28): the light enters the side x = 0 of a long plate, is totally reflected n times
/// between y = q (back) and y = q - D (front), and leaves by the side x = W:
/// V = (x_m - W(1 - tan(phi)/tan(theta)), 2q - y_m + (n - 1)D) for odd n, (.., y_m + nD) for even n.
#[test]
fn side_face_total_reflections_are_eq_28() {
    let (q, d, w, n2) = (0.0, 1.0, 6.0, 1.5);
    let left = Plane::new(Vec3::ZERO, Vec3::new(-1.0, 0.0, 0.0)).unwrap();
    let right = Plane::new(Vec3::new(w, 0.0, 0.0), Vec3::X).unwrap();
    let back = Plane::new(Vec3::new(0.0, q, 0.0), Vec3::Y).unwrap();
    let front = Plane::new(Vec3::new(0.0, q - d, 0.0), -Vec3::Y).unwrap();
    let eye = Vec3::new(-0.2, -0.95, 0.0);
    for n in 1..=3usize {
        let mut path = Path::new(1.0).refract(left, n2);
        for i in 0..n {
            path = path.reflect(if i % 2 == 0 { back } else { front }, 1.0);
        }
        let path = path.refract(right, 1.0);
        // A point beyond the right side, found by tracing a ray that does bounce n times.
        let mut found = None;
        for step in 1..2000 {
            let dir = Vec3::new(1.0, step as f64 * 0.002, 0.0).normalize();
            if let Ok(t) = trace(&path, eye, dir, FresnelModel::Exact) {
                // Check the bounces happen within the plate (0 <= x <= W) by re-solving.
                let m = t.origin + 1.5 * t.direction;
                let s = path.solve(eye, m, &OPTS);
                if s.is_solved() {
                    found = Some((m, s));
                    break;
                }
            }
        }
        let (m, s) = found.expect("a ray that bounces n times");
        let rel = m - eye;
        let (xm, ym) = (rel.x, rel.y);
        let q_rel = q - eye.y;
        let w_rel = w - eye.x;
        // In the eye's frame the refracting pair is x = -eye.x (left) and x = W - eye.x (right).
        let x0 = -eye.x;
        let tan_ratio = s.phi.tan() / s.theta.tan();
        let lx = (w_rel - x0) * (1.0 - tan_ratio);
        let y = if n % 2 == 1 {
            2.0 * q_rel - ym + (n as f64 - 1.0) * d
        } else {
            ym + n as f64 * d
        };
        let v = eye + Vec3::new(xm - lx, y, 0.0);
        assert!(
            close(s.virtual_vertex, v, 1.4e-15),
            "n = {n}: {:?} vs {v:?}",
            s.virtual_vertex
        );
        // Every reflection is total here (n > sqrt(2)): the weight is the two transmissions.
        let ci = s.theta.cos();
        let t_in = 1.0 - fresnel::reflectance_exact(ci, 1.0, n2);
        assert!(
            (s.weight - t_in * t_in).abs() < 1e-14,
            "weight {} vs {}",
            s.weight,
            t_in * t_in
        );
    }
}

/// Eq. (1): the mirror image, V = (x_m, 2p - y_m).
#[test]
fn mirror_reflection_is_eq_1() {
    let p = 4.0;
    let plane = Plane::new(Vec3::new(0.0, p, 0.0), -Vec3::Y).unwrap();
    let path = Path::new(1.0).reflect(plane, 1.5);
    for (xm, ym) in [(1.0, 1.0), (-3.0, 3.9), (0.0, 2.0)] {
        let s = path.solve(Vec3::ZERO, Vec3::new(xm, ym, 0.0), &OPTS);
        assert_eq!(s.status, Status::Solved);
        assert!(close(s.virtual_vertex, Vec3::new(xm, 2.0 * p - ym, 0.0), 1e-15));
        let r = fresnel::reflectance_exact(s.theta.cos(), 1.0, 1.5);
        assert!((s.weight - r).abs() < 1e-15);
    }
}

#[test]
fn eye_inside_the_glass_is_reported() {
    let slab = Slab::new(Vec3::ZERO, Vec3::Y, 2.0, 1.5, 1.0).unwrap();
    let s = slab.refraction(Vec3::new(0.0, -1.0, 0.0), Vec3::new(1.0, -5.0, 0.0), &OPTS);
    assert_eq!(s.status, Status::NoPath(NoPath::EyeInsideGlass));
    assert!(s.virtual_vertex.is_finite() && s.direction.is_finite() && s.weight == 0.0);
}

#[test]
fn point_on_the_eye_side_of_a_slab_is_wrong_side() {
    let slab = Slab::new(Vec3::ZERO, Vec3::Y, 1.0, 1.5, 1.0).unwrap();
    let s = slab.refraction(Vec3::new(0.0, 5.0, 0.0), Vec3::new(1.0, 2.0, 0.0), &OPTS);
    assert!(
        matches!(s.status, Status::NoPath(NoPath::WrongSide { .. })),
        "{:?}",
        s.status
    );
}

#[test]
fn zero_and_negative_iors_are_invalid_input() {
    assert!(Slab::new(Vec3::ZERO, Vec3::Y, 1.0, 0.0, 1.0).is_err());
    assert!(Slab::new(Vec3::ZERO, Vec3::Y, 1.0, 1.5, -1.0).is_err());
    assert!(Slab::new(Vec3::ZERO, Vec3::Y, 0.0, 1.5, 1.0).is_err());
    let plane = Plane::new(Vec3::ZERO, Vec3::Y).unwrap();
    let s = Path::new(1.0).refract(plane, 0.0).solve(Vec3::Y, -Vec3::Y, &OPTS);
    assert!(matches!(s.status, Status::NoPath(NoPath::InvalidInput(_))));
}
