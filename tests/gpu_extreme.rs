//! The GPU's parallel-stack solver (`stack.wgsl`) on every row of the extreme-case table
//! (`vitreous stability`), judged by physics, not by the f32 core:
//! - every virtual vertex the GPU returns is traced forward by the independent oracle
//!   (`vitreous-oracle`) on the exact path: its eye ray must pass the point within f32's reach
//!   (64 f32 ulp times the path's amplification of rounding, at least `F32_MISS`);
//! - where f32 can express the answer (a one-ulp change of the eye ray amplified to less than an
//!   eighth of `F32_BOUND`), the GPU must find it and agree with the f64 core within `F32_BOUND`,
//!   on every row: grazing, 1e-9 thin, 1e6 thick, far, critical;
//! - a path the GPU claims where the f64 core finds none is a failure, unless the scene rounded
//!   to f32 (as the GPU sees it) has that path, which the f64 core, solving the rounded scene,
//!   confirms.
//!
//! Every instance not compared is counted by reason and the counts are asserted. Without an
//! adapter the test says so loudly, and fails when `CI` is set.
use vitreous::render::gpu::solve::{StackClass, StackSolver};
use vitreous::stability::{self, Expect, Subject};
use vitreous_core::SolveOptions;
use vitreous_core::f64::{Path, Vec3};

mod common;
use common::gpu;

/// The relative miss of a GPU answer's eye ray where rounding is not much amplified: ten times the
/// worst measured on 2026-12-16 on lavapipe (1.9e-7).
const F32_MISS: f64 = 1.9e-6;

/// The path as the GPU sees it: each plane anchored at the eye's foot and rounded to f32, back in
/// f64.
fn rounded(path: &Path, eye: Vec3) -> Path {
    vitreous_core::twin::widened(&vitreous_core::twin::path(path, eye), eye)
}

#[test]
fn gpu_stack_solver_on_the_extreme_case_table() {
    let Some(gpu) = gpu() else { return };
    let solver = StackSolver::new(&gpu);
    let opts = SolveOptions::default();
    let mut counts: std::collections::BTreeMap<&str, usize> = Default::default();
    let mut count = |what: &'static str| *counts.entry(what).or_default() += 1;
    let (mut worst_miss, mut worst_dev) = (0.0f64, 0.0f64);
    for case in stability::cases() {
        let mut compared = 0;
        for inst in stability::instances(&case, stability::SEED) {
            let Subject::Path(path) = inst.subject else {
                continue;
            };
            count("instances");
            let rel = inst.point - inst.eye;
            let Some(class) = StackClass::from_path(&path, inst.eye).filter(|_| rel.is_finite()) else {
                // Not a parallel stack (a chain, a mirror), or not finite input.
                count("not the stack solver's");
                continue;
            };
            let g = solver
                .solve(&gpu, &[class], &[rel.as_vec3().to_array()], 64)
                .expect("the GPU solve runs")[0];
            let s64 = path.solve(inst.eye, inst.point, &opts);
            let v = Vec3::new(g[0] as f64, g[1] as f64, g[2] as f64);
            let claims = g[3] == 0.0;
            if !s64.is_solved() || inst.expect == Expect::NoPath {
                if claims {
                    // A false path, unless the rounded scene has it.
                    let there = rounded(&path, inst.eye).solve(inst.eye, inst.point, &opts);
                    assert!(
                        there.is_solved(),
                        "{}: the GPU claims a path that neither the scene nor the scene rounded to f32 has (eye {:?}, point {:?})",
                        case.name,
                        inst.eye,
                        inst.point
                    );
                    count("a path only the rounded scene has");
                } else {
                    count("no path, refused");
                }
                continue;
            }
            let Some(exact) = stability::judge_path(&path, inst.eye, inst.point, s64.direction) else {
                panic!("{}: the f64 answer does not trace", case.name);
            };
            let expressible = f32::EPSILON as f64 * exact.amplification <= stability::F32_BOUND / 8.0;
            if !claims {
                assert!(
                    !expressible,
                    "{}: the GPU finds no path (status {}) where f64 does and f32 can express it (eye {:?}, point {:?})",
                    case.name, g[3], inst.eye, inst.point
                );
                count("refused where f32 cannot express the answer");
                continue;
            }
            // Physics: the GPU's eye ray, traced by the oracle, passes the point; where it does not
            // take the path at all (within f32 rounding of the critical angle), on the scene
            // rounded as the GPU sees it, or else a ray two f32 ulps away must take it.
            let d = v.normalize();
            let mut miss =
                stability::judge_path(&path, inst.eye, inst.point, d).map_or(f64::INFINITY, |j| j.miss);
            if !miss.is_finite() {
                let on_rounded = rounded(&path, inst.eye);
                miss = stability::judge_path(&on_rounded, inst.eye, inst.point, d)
                    .map_or(f64::INFINITY, |j| j.miss);
                let (e1, e2) = d.any_orthonormal_pair();
                let nearby = [e1, -e1, e2, -e2].into_iter().any(|e| {
                    stability::judge_path(&path, inst.eye, inst.point, (d + 2.4e-7 * e).normalize()).is_some()
                });
                if !miss.is_finite() && nearby {
                    count("within f32 rounding of the path's edge");
                    continue;
                }
                count("judged on the scene rounded to f32");
            }
            let bound = F32_MISS.max(64.0 * f32::EPSILON as f64 * (1.0 + exact.amplification));
            if bound == F32_MISS {
                worst_miss = worst_miss.max(miss);
            }
            assert!(
                miss <= bound,
                "{}: the GPU's eye ray misses by {miss:e} (amplification {:.1}; eye {:?}, point {:?})",
                case.name,
                exact.amplification,
                inst.eye,
                inst.point
            );
            count("traced");
            if !expressible {
                count("traced, not compared: beyond f32");
                continue;
            }
            let scale = rel.length().max(f64::MIN_POSITIVE);
            let dev = (v + inst.eye - s64.virtual_vertex).length() / scale;
            assert!(
                dev <= stability::F32_BOUND,
                "{}: GPU {dev:e} from f64 (eye {:?}, point {:?})",
                case.name,
                inst.eye,
                inst.point
            );
            worst_dev = worst_dev.max(dev);
            compared += 1;
        }
        if compared > 0 {
            eprintln!("{}: {compared} GPU virtual vertices compared with f64", case.name);
        }
        count("rows");
        if compared > 0 {
            count("rows compared");
        }
    }
    eprintln!("{counts:?}; worst miss at the fixed bound {worst_miss:.2e}, worst deviation {worst_dev:.2e}");
    // Measured 2026-12-16 on lavapipe: of 2,048 instances 355 are not parallel stacks (chains,
    // mirrors, non-finite input) and 115 have no path (all refused); 1,567 answers traced, 1,422 of
    // them compared with f64 on 19 rows (the 1e-9 thin and 1e6 thick slabs and the far point among
    // them; the grazing and critical rows are beyond f32 and only traced), 11 within f32 rounding
    // of the critical angle, 2 judged on the rounded scene.
    let traced = counts["traced"];
    let beyond = counts
        .get("traced, not compared: beyond f32")
        .copied()
        .unwrap_or(0);
    assert!(traced >= 1500 && traced - beyond >= 1400, "{counts:?}");
    assert!(
        counts.get("rows compared").copied().unwrap_or(0) >= 19,
        "{counts:?}"
    );
    assert!(
        counts
            .get("refused where f32 cannot express the answer")
            .copied()
            .unwrap_or(0)
            * 20
            <= counts["traced"],
        "{counts:?}"
    );
}
