//! The core's primitives and solvers on arbitrary f64 input: a constructor refuses or builds, and
//! every solve returns a status; a solved answer is finite. Never a panic, never an endless loop
//! (libFuzzer's timeout catches a hang).
#![no_main]
use glam::DVec3;
use libfuzzer_sys::fuzz_target;
use vitreous_core::f64::glass::{ClassifyLimits, classify};
use vitreous_core::f64::{Cuboid, Cylinder, Sphere, Wall};
use vitreous_core::{ClassOptions, SolveOptions};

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

fn check(s: &vitreous_core::f64::Solution) {
    if s.is_solved() {
        assert!(
            s.virtual_vertex.is_finite() && s.direction.is_finite() && s.weight.is_finite(),
            "a solved answer that is not finite: {s:?}"
        );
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
            if let Ok(set) = c.classes(eye, &copts) {
                for k in set.kept().take(16) {
                    check(&c.solve(eye, point, &k.key, &opts));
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
            if let Ok(set) = c.classes(eye, &copts) {
                for k in set.kept().take(8) {
                    check(&c.solve(eye, point, &k.key, &opts));
                }
            }
            let _ = classify(&c, eye, dir, &limits);
        }
        _ => {
            let Ok(b) = Sphere::new(v(data, 8), f(data, 11), n, m) else {
                return;
            };
            if let Ok(set) = b.classes(eye, &copts) {
                for k in set.kept().take(8) {
                    check(&b.solve(eye, point, &k.key, &opts));
                }
            }
            let _ = classify(&b, eye, dir, &limits);
        }
    }
});
