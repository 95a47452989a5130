//! The condition estimate and the fragile flag over a random sweep of slabs: an answer whose own
//! eye ray, traced forward, does not take the path must be flagged; the flag must be rare; the
//! estimate must lie within its bounds of the Jacobian's norm. And the shooting solvers' estimate
//! against the measured sensitivity of their eye rays.
//!
//! The sweep spans the stability table's ranges: thickness 1e-4 to 1e4, the eye 1e-4 to 1e4 in
//! front of the slab and the point as far behind it, lateral offsets 1e-5 to 1e5; half the
//! slabs denser than the medium (glass in air), half an air gap in water (the eye in the denser
//! medium, where the path ends at the critical angle).
use vitreous_core::f64::{Slab, Vec3};
use vitreous_core::{FresnelModel, SolveOptions};
use vitreous_oracle::convert::planes;
use vitreous_oracle::{Fresnel, judge_planes};

mod common;
use common::Rng;

#[test]
fn an_answer_whose_ray_leaves_the_path_is_flagged() {
    let opts = SolveOptions {
        fresnel: FresnelModel::Off,
        max_iterations: 64,
        vertex_only: false,
    };
    let mut rng = Rng(0x5eed_2018);
    let (mut solved, mut fragile, mut left, mut compared, mut outside) = (0, 0, 0, 0, 0);
    let mut worst_unflagged_condition: f64 = 0.0;
    const COUNT: usize = 200_000;
    for i in 0..COUNT {
        let thickness = rng.log_range(1e-4, 1e4);
        let (a, b) = (rng.log_range(1e-4, 1e4), rng.log_range(1e-4, 1e4));
        let x = rng.log_range(1e-5, 1e5);
        let phi = rng.unit() * std::f64::consts::TAU;
        let (n_glass, n_medium) = if i % 2 == 0 {
            (1.3 + 1.2 * rng.unit(), 1.0)
        } else {
            (1.0, 1.2 + 0.4 * rng.unit())
        };
        let slab = Slab::new(Vec3::ZERO, Vec3::Z, thickness, n_glass, n_medium).unwrap();
        let eye = Vec3::new(0.0, 0.0, a);
        let point = Vec3::new(x * phi.cos(), x * phi.sin(), -thickness - b);
        let s = slab.refraction(eye, point, &opts);
        assert!(
            s.is_solved(),
            "every instance has a path: {s:?} ({slab:?}, {eye}, {point})"
        );
        assert!(s.condition.is_finite() && s.condition > 0.0, "{s:?}");
        solved += 1;
        fragile += s.fragile as usize;
        let path = slab.transmission_path(eye).unwrap();
        let (events, n_eye) = planes(&path);
        match judge_planes(&events, n_eye, eye, s.direction, point, Fresnel::Off) {
            Err(_) => {
                // Traced forward, the answer's own ray is totally reflected or misses a face.
                left += 1;
                assert!(
                    s.fragile,
                    "left the path unflagged: {s:?} ({slab:?}, {eye}, {point})"
                );
            }
            Ok(_) if !s.fragile => {
                worst_unflagged_condition = worst_unflagged_condition.max(s.condition);
                // The estimate against the Jacobian: the largest of its columns in the path's
                // frame lies between the Frobenius norm over sqrt(3) and the norm itself.
                if i % 16 == 0 {
                    let (_, j) = slab.refraction_jacobian(eye, point, &opts).unwrap();
                    let jv = j.by_position.vertex_by_point;
                    let frobenius = (jv.x_axis.length_squared()
                        + jv.y_axis.length_squared()
                        + jv.z_axis.length_squared())
                    .sqrt();
                    let scaled = frobenius * (point - eye).length() / (s.virtual_vertex - eye).length();
                    compared += 1;
                    let (lo, hi) = (scaled / 3f64.sqrt() * (1.0 - 1e-6), scaled * (1.0 + 1e-6));
                    if s.condition < lo || s.condition > hi {
                        outside += 1;
                        assert!(
                            s.condition > 1e6,
                            "condition {:e} outside [{lo:e}, {hi:e}]: {s:?} ({slab:?}, {eye}, {point})",
                            s.condition
                        );
                    }
                }
            }
            Ok(_) => {}
        }
    }
    eprintln!(
        "{solved} solved, {fragile} fragile, {left} whose ray leaves the path (all flagged), \
         worst unflagged condition {worst_unflagged_condition:.3e}; the condition against the \
         Jacobian's norm on {compared}, {outside} outside its bounds (all beyond 1e6)"
    );
    assert_eq!(solved, COUNT);
    // The flag is rare: the limit of a class, not a habit (the sweep's offsets of up to 1e5 across
    // layers from 1e-4 thick put about 1 % of its instances within rounding of grazing).
    assert!(fragile * 50 <= COUNT, "{fragile} fragile of {COUNT}");
    assert!(
        compared >= 5_000 && outside * 100 <= compared,
        "{outside} of {compared}"
    );
}

/// A one-point solve, its eye and its point.
type Case<'a> = (&'a dyn Fn(Vec3) -> vitreous_core::f64::Solution, Vec3, Vec3);

/// The shooting solvers' estimate (from the forward trace) against the measured sensitivity of
/// the eye ray: over many small relative moves of the point, the largest `|dd| |M - E| / |dM|`
/// (the relative change of `V` across the eye ray) lies between half the estimate and the estimate.
#[test]
fn the_traced_estimate_is_the_rays_sensitivity() {
    use vitreous_core::f64::{Cuboid, Sphere, trace};
    use vitreous_core::{ClassKey, FresnelModel, Interaction::*};
    let opts = SolveOptions::default();
    let water = Cuboid::axis_aligned(Vec3::ZERO, [1.0, 1.0, 1.0], 1.33, 1.0).unwrap();
    let adjacent = ClassKey::from_events(&[(2, Refract), (1, Refract)]).unwrap();
    let ball = Sphere::new(Vec3::ZERO, 1.0, 1.5, 1.0).unwrap();
    let through = ClassKey::from_events(&[(0, Refract), (0, Refract)]).unwrap();
    let cup = common::drinking_glass();
    let four = ClassKey::from_events(&[(0, Refract), (1, Refract), (1, Refract), (0, Refract)]).unwrap();
    let mut rng = Rng(0x5eed_2019);
    let water_eye = Vec3::new(6.0, 1.6, 0.2);
    let water_path = water.path(&adjacent).unwrap();
    let cases: [Case; 3] = [
        (&|p| water.solve(water_eye, p, &adjacent, &opts), water_eye, {
            let t = trace(
                &water_path,
                water_eye,
                (Vec3::new(0.0, 1.0, 0.2) - water_eye).normalize(),
                FresnelModel::Off,
            )
            .unwrap();
            t.origin + t.direction
        }),
        (
            &|p| ball.solve(Vec3::new(0.3, 0.2, 6.0), p, &through, &opts),
            Vec3::new(0.3, 0.2, 6.0),
            Vec3::new(0.1, 0.0, -3.0),
        ),
        (
            &|p| cup.solve(Vec3::new(5.0, 0.3, 2.2), p, &four, &opts),
            Vec3::new(5.0, 0.3, 2.2),
            Vec3::new(-2.5, 0.2, 1.5),
        ),
    ];
    for (solve, eye, point) in cases {
        let s = solve(point);
        assert!(s.is_solved() && !s.fragile, "{s:?}");
        let scale = (point - eye).length();
        let mut largest: f64 = 0.0;
        for _ in 0..64 {
            let dm = rng.vector(1.0).normalize() * 1e-7 * scale;
            let moved = solve(point + dm);
            assert!(moved.is_solved());
            largest = largest.max((moved.direction - s.direction).length() * scale / dm.length());
        }
        assert!(
            largest <= 1.05 * s.condition && largest >= 0.5 * s.condition,
            "measured {largest:e} against the estimate {:e}",
            s.condition
        );
    }
}
