//! The GPU's parallel-stack solver (`stack.wgsl`) on the rows of the extreme-case table
//! (`vitreous stability`): its virtual vertices against the f64 core's, within 1e-5 relative where
//! the table holds the f32 twin to that bound, and against the f32 core's; where the core finds no
//! path, the GPU must not claim one. Without an adapter the test says so loudly, and fails when
//! `CI` is set.
use vitreous::render::gpu::solve::{StackClass, StackSolver};
use vitreous::stability::{self, Expect, Subject};
use vitreous_core::SolveOptions;

mod common;
use common::gpu;

#[test]
fn gpu_stack_solver_on_the_extreme_case_table() {
    let Some(gpu) = gpu() else { return };
    let solver = StackSolver::new(&gpu);
    let opts = SolveOptions::default();
    let (mut compared, mut refused) = (0, 0);
    for case in stability::cases() {
        let (mut worst64, mut worst32, mut n) = (0.0f64, 0.0f64, 0);
        for inst in stability::instances(&case, stability::SEED) {
            let Subject::Path(path) = inst.subject else {
                continue;
            };
            let Some(class) = StackClass::from_path(&path, inst.eye) else {
                continue;
            };
            let rel = inst.point - inst.eye;
            if !rel.is_finite() || !inst.eye.is_finite() {
                continue;
            }
            let out = solver
                .solve(&gpu, &[class], &[rel.as_vec3().to_array()], 64)
                .expect("the GPU solve runs");
            let g = out[0];
            let s64 = path.solve(inst.eye, inst.point, &opts);
            let s32 = vitreous_core::twin::path(&path, inst.eye).solve(
                vitreous_core::f32::Vec3::ZERO,
                rel.as_vec3(),
                &opts,
            );
            if !s64.is_solved() || inst.expect == Expect::NoPath {
                assert!(
                    g[3] != 0.0 || s32.is_solved(),
                    "{}: the GPU claims a path the core does not find (eye {:?}, point {:?})",
                    case.name,
                    inst.eye,
                    inst.point
                );
                refused += 1;
                continue;
            }
            let scale = rel.length().max(f64::MIN_POSITIVE);
            let v = vitreous_core::f64::Vec3::new(g[0] as f64, g[1] as f64, g[2] as f64);
            let dev64 = (v + inst.eye - s64.virtual_vertex).length() / scale;
            let dev32_core = (s32.virtual_vertex.as_dvec3() + inst.eye - s64.virtual_vertex).length() / scale;
            // Where the table holds the f32 twin to its bound, the GPU is held to it too.
            let held = case.f32_checked && s32.is_solved() && dev32_core <= stability::F32_BOUND;
            if held {
                assert!(
                    g[3] == 0.0,
                    "{}: the GPU finds no path (status {}) where the f32 core does (eye {:?}, point {:?})",
                    case.name,
                    g[3],
                    inst.eye,
                    inst.point
                );
                assert!(
                    dev64 <= stability::F32_BOUND,
                    "{}: GPU {dev64:e} from f64 (eye {:?}, point {:?})",
                    case.name,
                    inst.eye,
                    inst.point
                );
                let dev32 = (v - s32.virtual_vertex.as_dvec3()).length() / scale;
                // The same arithmetic in another order: a few tens of ulps at most.
                assert!(
                    dev32 <= 32.0 * f32::EPSILON as f64,
                    "{}: GPU {dev32:e} from the f32 core (eye {:?}, point {:?})",
                    case.name,
                    inst.eye,
                    inst.point
                );
                worst64 = worst64.max(dev64);
                worst32 = worst32.max(dev32);
                n += 1;
            }
        }
        if n > 0 {
            eprintln!(
                "{}: {n} virtual vertices, worst relative deviation from f64 {worst64:.2e}, from the f32 core {worst32:.2e}",
                case.name
            );
            compared += n;
        }
    }
    eprintln!("{compared} compared, {refused} without a path refused");
    assert!(compared > 500, "{compared} virtual vertices compared");
}
