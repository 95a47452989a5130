//! The core's primitives and solvers on arbitrary f64 input: a constructor refuses or builds, and
//! every solve returns a status; a solved answer is finite. Never a panic, never an endless loop
//! (libFuzzer's timeout catches a hang). Where the scene is one the independent oracle measures
//! well (coordinates within 1e3, sizes 1e-2 to 1e2, indices 1 to 4), every solved answer is traced
//! by it where the solver answers the class, and must be a path: its ray takes the class and
//! passes the point (within 1e-6 of the path's length, or 1e3 ulp of the path's amplification of
//! rounding: a false answer misses by far more).
#![no_main]
use glam::DVec3;
use libfuzzer_sys::fuzz_target;
use vitreous_core::f64::glass::{ClassifyLimits, classify};
use vitreous_core::f64::{Cuboid, Cylinder, Sphere, Wall};
use vitreous_core::{ClassKey, ClassOptions, SolveOptions};
use vitreous_oracle::{Extended, Fresnel};

fn f(data: &[u8], i: usize) -> f64 {
    let mut b = [0u8; 8];
    for (k, x) in b.iter_mut().enumerate() {
        *x = data.get(8 * i + k).copied().unwrap_or(0);
    }
    f64::from_le_bytes(b)
}

fn v(data: &[u8], i: usize) -> DVec3 {
    DVec3::new(f(data, i), f(data, i + 1), f(data, i + 2))
}

/// A scene the oracle measures well: `values` within `[lo, hi]` in magnitude (coordinates may
/// be 0).
fn tame(coords: &[DVec3], sizes: &[f64], indices: &[f64]) -> bool {
    coords.iter().all(|c| c.abs().max_element() <= 1e3)
        && sizes.iter().all(|s| (1e-2..=1e2).contains(s))
        && indices.iter().all(|n| (1.0..=4.0).contains(n))
}

fn check<G: Extended>(
    g: &G,
    key: &ClassKey,
    eye: DVec3,
    point: DVec3,
    s: &vitreous_core::f64::Solution,
    tame: bool,
) {
    if !s.is_solved() {
        return;
    }
    assert!(
        s.virtual_vertex.is_finite() && s.direction.is_finite() && s.weight.is_finite(),
        "a solved answer that is not finite: {s:?}"
    );
    if !tame || (point - eye).length() < 1e-6 {
        return;
    }
    let Some(model) = g.extended(key) else { return };
    let steps = vitreous_oracle::convert::steps(key);
    // The path's amplification of rounding (a dozen traces) only where the plain miss is large.
    if model
        .follow(&steps, eye, s.direction, Fresnel::Off)
        .is_ok_and(|f| f.miss(point, eye) <= 1e-6)
    {
        return;
    }
    match model.judge(&steps, eye, s.direction, point, Fresnel::Off) {
        Ok(j) => assert!(
            j.miss <= 1e-6f64.max(1e3 * f64::EPSILON * j.amplification),
            "a false answer: its ray misses by {:e} (amplification {:.1}): {s:?}",
            j.miss,
            j.amplification
        ),
        // A ray within rounding of a class's edge (a critical angle, a tangent) may stop short
        // in the oracle where the solver's own trace passed: one 1e-7 away must take it.
        Err(_) => {
            let (e1, e2) = s.direction.any_orthonormal_pair();
            let near = [e1, -e1, e2, -e2].into_iter().any(|e| {
                model
                    .follow(&steps, eye, (s.direction + 1e-7 * e).normalize(), Fresnel::Off)
                    .is_ok()
            });
            assert!(near, "a false answer: its ray does not take the class: {s:?}");
        }
    }
}

fuzz_target!(|data: &[u8]| {
    let kind = data.first().copied().unwrap_or(0) % 3;
    let data = data.get(1..).unwrap_or(&[]);
    let (eye, point) = (v(data, 0), v(data, 3));
    let (n, m) = (f(data, 6), f(data, 7));
    let opts = SolveOptions::default();
    let copts = ClassOptions {
        inside: true,
        ..ClassOptions::default()
    };
    let limits = ClassifyLimits {
        max_events: 6,
        min_weight: 1e-4,
        fresnel: opts.fresnel,
    };
    let dir = point - eye;
    match kind {
        0 => {
            let Ok(c) = Cuboid::axis_aligned(v(data, 8), [f(data, 11), f(data, 12), f(data, 13)], n, m)
            else {
                return;
            };
            let tame = tame(&[eye, point, c.center], &c.half, &[n, m]);
            if let Ok(set) = c.classes(eye, &copts) {
                for k in set.kept().take(16) {
                    check(&c, &k.key, eye, point, &c.solve(eye, point, &k.key, &opts), tame);
                }
            }
            let _ = classify(&c, eye, dir, &limits);
        }
        1 => {
            let wall = (data.get(120).copied().unwrap_or(0) % 2 == 1).then(|| Wall {
                thickness: f(data, 14),
                bottom: f(data, 15),
            });
            let Ok(c) = Cylinder::new(v(data, 8), v(data, 11), f(data, 16), f(data, 17), wall, n, m) else {
                return;
            };
            let sizes = [c.height, c.radius, c.wall.map_or(1.0, |w| w.thickness)];
            let tame = tame(&[eye, point, c.base], &sizes, &[n, m]);
            if let Ok(set) = c.classes(eye, &copts) {
                for k in set.kept().take(8) {
                    check(&c, &k.key, eye, point, &c.solve(eye, point, &k.key, &opts), tame);
                }
            }
            let _ = classify(&c, eye, dir, &limits);
        }
        _ => {
            let Ok(b) = Sphere::new(v(data, 8), f(data, 11), n, m) else {
                return;
            };
            let tame = tame(&[eye, point, b.center], &[b.radius], &[n, m]);
            if let Ok(set) = b.classes(eye, &copts) {
                for k in set.kept().take(8) {
                    check(&b, &k.key, eye, point, &b.solve(eye, point, &k.key, &opts), tame);
                }
            }
            let _ = classify(&b, eye, dir, &limits);
        }
    }
});
