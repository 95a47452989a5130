//! Property tests over random geometry: every answer is checked against physics (forward tracing
//! with exact Snell's law), against the independent quartic oracle, and f32 against f64.
use proptest::prelude::*;
use vitreous_core::f64::{Path, Plane, Slab, Vec3, solve_chain, solve_stack, trace};
use vitreous_core::{FresnelModel, SolveOptions, Status, quartic};

const OPTS: SolveOptions = SolveOptions {
    fresnel: FresnelModel::Exact,
    max_iterations: 64,
};

fn unit(theta: f64, phi: f64) -> Vec3 {
    Vec3::new(theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos())
}

prop_compose! {
    /// A slab of random orientation, an eye in front of it and a point behind it.
    fn slab_scene()(
        nt in 0.0f64..std::f64::consts::PI, np in 0.0f64..std::f64::consts::TAU,
        h in 1e-3f64..10.0, ng in 1.01f64..4.0, nm_frac in prop_oneof![Just(0.0f64), 0.0f64..1.0],
        a in 1e-2f64..100.0, b in 0.0f64..100.0,
        lat_t in 0.0f64..std::f64::consts::TAU, lat in 0.0f64..200.0,
    ) -> (Slab, Vec3, Vec3) {
        // The medium is any index up to the glass's: the eye under a denser medium (n1 > n2) near
        // its critical angle is ill-conditioned beyond any rounded direction, and has its own
        // bounded cases in the stability table.
        let nm = 1.0 + (ng - 1.0) * nm_frac.min(0.5);
        let n = unit(nt, np);
        let slab = Slab::new(Vec3::new(0.3, -0.2, 0.1), n, h, ng, nm).unwrap();
        let (e1, e2) = n.any_orthonormal_pair();
        let eye = slab.front.point + n * a;
        let point = slab.back().point - n * b + (e1 * lat_t.cos() + e2 * lat_t.sin()) * lat;
        (slab, eye, point)
    }
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 2000,
        max_global_rejects: 200_000,
        rng_seed: proptest::test_runner::RngSeed::Fixed(2018),
        .. ProptestConfig::default()
    })]

    #[test]
    fn slab_eye_ray_passes_through_the_point((slab, eye, point) in slab_scene()) {
        let s = slab.refraction(eye, point, &OPTS);
        prop_assert_eq!(s.status, Status::Solved);
        let path = slab.transmission_path(eye).unwrap();
        let t = trace(&path, eye, s.direction, FresnelModel::Exact).unwrap();
        let miss = t.relative_miss(point, eye);
        prop_assert!(miss <= 1e-12, "relative miss {miss:e}");
        // The solver's weight is the product of the traced events' Fresnel weights.
        prop_assert!((s.weight - t.weight).abs() <= 1e-12, "weight {} vs traced {}", s.weight, t.weight);
        // The virtual vertex is on the eye ray.
        let v = s.virtual_vertex - eye;
        prop_assert!(v.cross(s.direction).length() <= 1e-9 * v.length().max(1e-300));
        prop_assert!(v.dot(s.direction) > 0.0);
    }

    #[test]
    fn quartic_oracle_agrees_with_the_iterative_solver((slab, eye, point) in slab_scene()) {
        prop_assume!(slab.n_medium == 1.0);
        let s = slab.refraction(eye, point, &OPTS);
        prop_assert_eq!(s.status, Status::Solved);
        let n = slab.front.normal;
        let a = slab.front.signed_distance(eye) + slab.back().signed_distance(point);
        let rel = point - eye;
        let x = (rel - rel.dot(n) * n).length();
        // The closed form loses digits where the quartic nearly degenerates (a film much thinner
        // than the air gap, normal or grazing incidence); the forward-trace check covers those.
        prop_assume!(s.theta > 0.5f64.to_radians() && s.theta < 80f64.to_radians() && slab.thickness > 0.05 * a);
        let t = quartic::slab_tan_theta(a, slab.thickness, x, slab.n_glass);
        prop_assert!(t.is_some(), "the oracle found no root");
        let t = t.unwrap();
        prop_assert!((t - s.theta.tan()).abs() <= 1e-7 * (1.0 + t), "oracle {t} vs solver {}", s.theta.tan());
    }

    #[test]
    fn f32_twin_agrees_with_f64((slab, eye, point) in slab_scene()) {
        let s = slab.refraction(eye, point, &OPTS);
        prop_assume!(s.theta < 85f64.to_radians());
        // Coordinates relative to the eye, scenes within 1e4 units.
        let s32 = vitreous_core::f32::Slab::new(
            (slab.front.point - eye).as_vec3(), slab.front.normal.as_vec3(),
            slab.thickness as f32, slab.n_glass as f32, slab.n_medium as f32,
        ).unwrap().refraction(vitreous_core::f32::Vec3::ZERO, (point - eye).as_vec3(), &OPTS);
        prop_assert_eq!(s32.status, Status::Solved);
        let scale = (point - eye).length() + slab.thickness;
        let dv = (s32.virtual_vertex.as_dvec3() + eye - s.virtual_vertex).length() / scale;
        let dd = (s32.direction.as_dvec3() - s.direction).length();
        prop_assert!(dv <= 1e-5 && dd <= 1e-5, "f32 deviation: V {dv:e}, direction {dd:e}");
        // The weight's slope in the angle is steep for dense glass at oblique incidence.
        prop_assert!((s32.weight as f64 - s.weight).abs() <= 1e-4, "weight {} vs {}", s32.weight, s.weight);
    }

    #[test]
    fn chain_solver_matches_the_stack_solver_on_parallel_planes((slab, eye, point) in slab_scene()) {
        let path = slab.transmission_path(eye).unwrap();
        let planes: Vec<Plane> = path.events().iter().map(|e| e.plane).collect();
        let indices = [slab.n_medium, slab.n_glass, slab.n_medium];
        let st = solve_stack(eye, &planes, &indices, point, &OPTS).unwrap();
        // Fermat's optical length is flat along the planes near grazing: beyond 85 degrees the
        // chain does not converge (88.5 degrees with n = 3.77 was found here); the parallel
        // stack solver is the one used there.
        prop_assume!(st.dirs[0].dot(slab.front.normal).abs() > 85f64.to_radians().cos());
        let ch = solve_chain(eye, &planes, &indices, point, &OPTS).unwrap();
        let d = (st.dirs[0] - ch.dirs[0]).length();
        prop_assert!(d <= 1e-8, "directions differ by {d:e}");
    }

    #[test]
    fn arbitrary_inputs_never_give_nan(
        e in prop::array::uniform3(prop_oneof![any::<f64>(), -1e9f64..1e9]),
        m in prop::array::uniform3(prop_oneof![any::<f64>(), -1e9f64..1e9]),
        nrm in prop::array::uniform3(any::<f64>()),
        n1 in any::<f64>(), n2 in any::<f64>(),
    ) {
        let plane = Plane { point: Vec3::ZERO, normal: Vec3::from_array(nrm) };
        let far = Plane { point: Vec3::from_array(nrm), normal: Vec3::from_array(nrm) };
        for path in [
            Path::new(n1).refract(plane, n2).refract(far, n1),
            Path::new(n1).reflect(plane, n2),
            Path::new(n1).refract(plane, n2).reflect(far, n1).refract(plane, n1),
        ] {
            let s = path.solve(Vec3::from_array(e), Vec3::from_array(m), &OPTS);
            prop_assert!(!s.virtual_vertex.is_nan() && !s.direction.is_nan());
            prop_assert!(!s.theta.is_nan() && !s.phi.is_nan() && !s.weight.is_nan());
            if s.is_solved() {
                prop_assert!(s.virtual_vertex.is_finite() && s.direction.is_finite());
            }
        }
    }
}
