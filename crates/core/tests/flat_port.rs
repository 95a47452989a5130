//! The flat-port camera against physics: a projected pixel's water ray passes through the point
//! (the camera ray traced forward with exact Snell), a pixel's water ray projects back to the
//! pixel, the pixel's Jacobian matches central differences, and a port in one medium matches the
//! closed-form quartic of a slab (Agrawal et al. 2012's air-glass-air case).
use vitreous_core::f64::{FlatPort, Pinhole, Vec2, Vec3};
use vitreous_core::{InvalidInput, NoPath, SolveOptions, quartic};

const PINHOLE: Pinhole = Pinhole {
    fx: 800.0,
    fy: 820.0,
    cx: 640.0,
    cy: 480.0,
};

fn port(tilt: f64, indices: [f64; 3]) -> FlatPort {
    FlatPort::new(
        PINHOLE,
        Vec3::new(0.0, tilt.sin(), tilt.cos()),
        0.05,
        0.012,
        indices,
    )
    .unwrap()
}

mod common;
use common::Rng;

/// Points in the water across the field of view, 0.1 to 20 m away.
fn cloud(rng: &mut Rng, count: usize) -> Vec<Vec3> {
    (0..count)
        .map(|_| {
            let z = 0.1 * (200f64).powf(rng.unit());
            Vec3::new((rng.unit() - 0.5) * 1.2 * z, (rng.unit() - 0.5) * 0.9 * z, z)
        })
        .collect()
}

#[test]
fn a_projected_pixel_sees_its_point_and_a_seen_point_projects_to_its_pixel() {
    let opts = SolveOptions::default();
    let mut rng = Rng(0xf1a7_9047);
    let mut worst_miss: f64 = 0.0;
    let mut worst_px: f64 = 0.0;
    for tilt in [0.0, 0.03, -0.2] {
        let cam = port(tilt, [1.0, 1.49, 1.333]);
        for p in cloud(&mut rng, 500) {
            let Ok(proj) = cam.project(p, &opts) else {
                panic!("no projection of {p} at tilt {tilt}");
            };
            let ray = cam.unproject(proj.pixel).unwrap();
            let miss = ray.distance(p) / p.length();
            worst_miss = worst_miss.max(miss);
            assert!(miss <= 1e-12, "{miss:e} at {p}, tilt {tilt}");
            // Back: a point along the pixel's water ray projects to the pixel.
            let q = ray.origin + ray.direction * (0.5 + rng.unit() * 5.0);
            let back = cam.project(q, &opts).unwrap();
            let px = (back.pixel - proj.pixel).length();
            worst_px = worst_px.max(px);
            assert!(px <= 1e-8, "{px:e} px at {q}, tilt {tilt}");
        }
    }
    eprintln!("worst relative miss {worst_miss:e}, worst round trip {worst_px:e} px");
}

#[test]
fn the_pixel_jacobian_matches_central_differences() {
    let opts = SolveOptions::default();
    let mut rng = Rng(0xf1a7_9048);
    let cam = port(0.05, [1.0, 1.49, 1.333]);
    let mut worst: f64 = 0.0;
    for p in cloud(&mut rng, 300) {
        let proj = cam.project(p, &opts).unwrap();
        let h = 1e-5 * p.length();
        for (i, axis) in [Vec3::X, Vec3::Y, Vec3::Z].into_iter().enumerate() {
            let plus = cam.project(p + h * axis, &opts).unwrap().pixel;
            let minus = cam.project(p - h * axis, &opts).unwrap().pixel;
            let fd = (plus - minus) / (2.0 * h);
            let analytic = Vec2::new(proj.by_point[0][i], proj.by_point[1][i]);
            // Relative to the gradient's own scale: the focal length over the distance.
            let scale = PINHOLE.fx / p.length();
            let err = (fd - analytic).length() / scale;
            worst = worst.max(err);
            assert!(err <= 1e-6, "{err:e}: {analytic} vs {fd} at {p}");
        }
    }
    eprintln!("worst relative error of the pixel Jacobian {worst:e}");
}

#[test]
fn a_port_in_one_medium_matches_the_slab_quartic() {
    let opts = SolveOptions::default();
    let mut rng = Rng(0xf1a7_9049);
    // Square to the axis, air on both sides: the air-glass-air quartic of the oracle.
    let cam = port(0.0, [1.0, 1.5, 1.0]);
    for p in cloud(&mut rng, 300) {
        let proj = cam.project(p, &opts).unwrap();
        let x = (p.x * p.x + p.y * p.y).sqrt();
        let a = p.z - cam.thickness;
        let sin2 = quartic::slab_sin2_theta(a, cam.thickness, x, 1.5).unwrap();
        let d = proj.solution.direction;
        let ours = 1.0 - d.z * d.z;
        assert!(
            (ours - sin2).abs() <= 1e-10 * sin2.max(1e-6),
            "{ours} vs {sin2} at {p}"
        );
    }
}

#[test]
fn bad_ports_and_points_are_refused_by_name() {
    let opts = SolveOptions::default();
    let bad = |n: Vec3, d: f64, t: f64, i: [f64; 3]| FlatPort::new(PINHOLE, n, d, t, i).unwrap_err();
    assert_eq!(
        bad(Vec3::Z, f64::NAN, 0.01, [1.0, 1.5, 1.33]),
        InvalidInput::NonFinite
    );
    assert_eq!(
        bad(Vec3::ZERO, 0.05, 0.01, [1.0, 1.5, 1.33]),
        InvalidInput::ZeroNormal
    );
    assert_eq!(
        bad(Vec3::Z, 0.05, 0.0, [1.0, 1.5, 1.33]),
        InvalidInput::BadPrimitive
    );
    assert_eq!(
        bad(-Vec3::Z, 0.05, 0.01, [1.0, 1.5, 1.33]),
        InvalidInput::BadPrimitive
    );
    assert_eq!(
        bad(Vec3::Z, 0.05, 0.01, [1.0, 0.0, 1.33]),
        InvalidInput::NonPositiveIndex
    );
    let cam = port(0.0, [1.0, 1.49, 1.333]);
    // Inside the housing, in the glass: not beyond the port.
    assert!(matches!(
        cam.project(Vec3::new(0.0, 0.0, 0.01), &opts),
        Err(NoPath::WrongSide { .. })
    ));
    assert!(matches!(
        cam.project(Vec3::new(0.0, 0.0, 0.055), &opts),
        Err(NoPath::WrongSide { .. })
    ));
    assert!(cam.project(Vec3::new(f64::NAN, 0.0, 1.0), &opts).is_err());
    assert!(cam.unproject(Vec2::new(f64::INFINITY, 0.0)).is_err());
    // A pixel far outside the view: its ray grazes the inner face and enters the water at the
    // limit angle `asin(n_air / n_water)`, finite.
    let r = cam.unproject(Vec2::new(1e9, 480.0)).unwrap();
    assert!(r.direction.is_finite() && r.origin.is_finite());
    let sin = (1.0 - r.direction.z * r.direction.z).sqrt();
    assert!((sin - 1.0 / 1.333).abs() < 1e-6, "{sin}");
}

#[test]
fn the_f32_port_projects_where_the_f64_port_does() {
    use vitreous_core::f32 as s;
    let opts = SolveOptions::default();
    let mut rng = Rng(0xf1a7_904a);
    let cam = port(0.05, [1.0, 1.49, 1.333]);
    let cam32 = s::FlatPort::new(
        s::Pinhole {
            fx: 800.0,
            fy: 820.0,
            cx: 640.0,
            cy: 480.0,
        },
        cam.normal.as_vec3(),
        0.05,
        0.012,
        [1.0, 1.49, 1.333],
    )
    .unwrap();
    let mut worst: f64 = 0.0;
    for p in cloud(&mut rng, 300) {
        let a = cam.project(p, &opts).unwrap();
        let b = cam32.project(p.as_vec3(), &opts).unwrap();
        let px = (b.pixel.as_dvec2() - a.pixel).length();
        worst = worst.max(px);
        // f32 keeps about 1e-7 of the 1000-pixel image: a hundredth of a pixel is ample.
        assert!(px <= 1e-2, "{px} px at {p}");
        for r in 0..2 {
            let d = (b.by_point[r].as_dvec3() - a.by_point[r]).length();
            assert!(d <= 1e-3 * a.by_point[r].length(), "{d} of {}", a.by_point[r]);
        }
    }
    eprintln!("f32 against f64: worst {worst:e} px");
}

/// A port parameter's name, its analytic gradient, the step and how to move it.
type Edit = (&'static str, Vec2, f64, Box<dyn Fn(&mut FlatPort, f64)>);

#[test]
fn the_port_gradients_match_central_differences() {
    let opts = SolveOptions::default();
    let mut rng = Rng(0xf1a7_904b);
    let cam = port(0.05, [1.0, 1.49, 1.333]);
    let mut worst: f64 = 0.0;
    for p in cloud(&mut rng, 200) {
        let proj = cam.project(p, &opts).unwrap();
        let g = proj.by_port;
        let n = cam.normal;
        let edits: [Edit; 7] = [
            ("distance", g.distance, 1e-6, Box::new(|c, h| c.distance += h)),
            ("thickness", g.thickness, 1e-6, Box::new(|c, h| c.thickness += h)),
            (
                "tilt 1",
                g.tilt[0],
                1e-6,
                Box::new(move |c, h| c.normal = (n + h * g.tilt_axes[0]).normalize()),
            ),
            (
                "tilt 2",
                g.tilt[1],
                1e-6,
                Box::new(move |c, h| c.normal = (n + h * g.tilt_axes[1]).normalize()),
            ),
            ("n_air", g.indices[0], 1e-6, Box::new(|c, h| c.n_air += h)),
            ("n_glass", g.indices[1], 1e-6, Box::new(|c, h| c.n_glass += h)),
            ("n_water", g.indices[2], 1e-6, Box::new(|c, h| c.n_water += h)),
        ];
        for (what, analytic, h, edit) in &edits {
            let at = |sign: f64| {
                let mut c = cam;
                edit(&mut c, sign * h);
                c.project(p, &opts).unwrap().pixel
            };
            let fd = (at(1.0) - at(-1.0)) / (2.0 * h);
            // Relative to the larger of the gradient and a pixel per unit.
            let err = (fd - *analytic).length() / analytic.length().max(1.0);
            worst = worst.max(err);
            assert!(err <= 3e-6, "{what}: {analytic} vs {fd} at {p}");
        }
    }
    eprintln!("worst relative error of the port gradients {worst:e}");
}
