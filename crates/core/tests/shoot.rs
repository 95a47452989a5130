//! `shoot()`, the Gauss-Newton solve of an eye direction by forward traces, on paths whose answer
//! the stack solver gives in closed form: it lands on that answer, and carrying its Jacobian from
//! step to step (Broyden's update) keeps the forward traces few.
use vitreous_core::f64::shoot::shoot;
use vitreous_core::f64::{Path, Plane, Vec3, trace};
use vitreous_core::{FresnelModel, SolveOptions};

mod common;
use common::Rng;

#[test]
fn a_shot_lands_on_the_stack_solution_in_few_traces() {
    let mut rng = Rng(0x5400_7001);
    let (mut shots, mut traces, mut worst) = (0usize, 0usize, 0.0f64);
    for _ in 0..200 {
        // Two refractions through a tilted slab of random index, the point behind it.
        let normal = (Vec3::Z + 0.3 * rng.vector(1.0)).normalize();
        let n = 1.2 + rng.unit();
        let front = Plane::new(Vec3::ZERO, normal).unwrap();
        let back = Plane::new(-normal * (0.2 + rng.unit()), normal).unwrap();
        let path = Path::new(1.0).refract(front, n).refract(back, 1.0);
        let eye = normal * (1.0 + 3.0 * rng.unit()) + 0.5 * rng.vector(1.0);
        let point = -normal * 3.0 + rng.vector(1.0);
        let exact = path.solve(eye, point, &SolveOptions::default());
        if !exact.is_solved() {
            continue;
        }
        let count = std::cell::Cell::new(0usize);
        let miss_of = |d: Vec3| {
            count.set(count.get() + 1);
            let t = trace(&path, eye, d, FresnelModel::Off).ok()?;
            ((point - t.origin).dot(t.direction) > 0.0).then(|| t.miss_vector(point))
        };
        // A start a hundredth of a radian off, as a neighbouring vertex's ray is.
        let (a, b) = exact.direction.any_orthonormal_pair();
        let start = exact.direction + 1e-2 * (rng.unit() - 0.5) * a + 1e-2 * (rng.unit() - 0.5) * b;
        let shot = shoot(start, 64, miss_of).expect("a start near the answer");
        let off = (shot.direction - exact.direction).length();
        worst = worst.max(off);
        assert!(off <= 1e-12, "{off:e} from the stack's direction");
        assert!(shot.miss <= 1e-14, "miss {:e}", shot.miss);
        shots += 1;
        traces += count.get();
    }
    let mean = traces as f64 / shots as f64;
    eprintln!("{shots} shots, {mean:.1} forward traces each, worst {worst:.1e} from the stack's direction");
    assert!(shots >= 150, "{shots}");
    // Measuring the Jacobian by differences at every step (three traces a step) took 7.9 a shot
    // here; carried by Broyden's update, 6.0.
    assert!(mean <= 7.0, "{mean:.1} traces a shot");
}
