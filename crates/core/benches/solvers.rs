//! Throughput of the solvers, one thread: million solves per second (criterion's "elem/s").
//!
//! `cargo bench -p vitreous-core --bench solvers`
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use std::hint::black_box;
use vitreous_core::{FresnelModel, SolveOptions, quartic};

const N: usize = 1024;

fn points64() -> Vec<vitreous_core::f64::Vec3> {
    (0..N)
        .map(|i| {
            let t = i as f64 / N as f64;
            vitreous_core::f64::Vec3::new(8.0 * (t * 37.0).sin(), 8.0 * (t * 23.0).cos(), -2.0 - 5.0 * t)
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    use vitreous_core::f64 as d;
    let opts = SolveOptions {
        fresnel: FresnelModel::Exact,
        max_iterations: 64,
        vertex_only: false,
    };
    let eye = d::Vec3::new(0.3, -0.2, 10.0);
    let slab = d::Slab::new(d::Vec3::ZERO, d::Vec3::Z, 1.0, 1.5, 1.0).unwrap();
    let pts = points64();
    let through = slab.transmission_path(eye).unwrap();
    let internal = slab.internal_path(eye, 2).unwrap();
    let reflected: Vec<_> = pts.iter().map(|p| d::Vec3::new(p.x, p.y, 0.5 - p.z)).collect();

    let mut g = c.benchmark_group("solvers");
    g.throughput(Throughput::Elements(N as u64));
    g.bench_function("slab_f64", |b| {
        b.iter(|| {
            for p in &pts {
                black_box(through.solve(black_box(eye), *p, &opts));
            }
        })
    });
    let through32 = {
        use vitreous_core::f32 as s;
        let plane = |p: &d::Plane| s::Plane {
            point: p.point.as_vec3(),
            normal: p.normal.as_vec3(),
        };
        let e = through.events();
        s::Path::new(1.0)
            .refract(plane(&e[0].plane), 1.5)
            .refract(plane(&e[1].plane), 1.0)
    };
    let pts32: Vec<_> = pts.iter().map(|p| p.as_vec3()).collect();
    let eye32 = eye.as_vec3();
    g.bench_function("slab_f32", |b| {
        b.iter(|| {
            for p in &pts32 {
                black_box(through32.solve(black_box(eye32), *p, &opts));
            }
        })
    });
    // Many points from one eye: the slab's three-layer equation from the last point's root.
    let slab32 = vitreous_core::f32::Slab::new(
        vitreous_core::f32::Vec3::ZERO,
        vitreous_core::f32::Vec3::Z,
        1.0,
        1.5,
        1.0,
    )
    .unwrap();
    let mut out = Vec::with_capacity(N);
    let mut out32 = Vec::with_capacity(N);
    g.bench_function("slab_many_f64", |b| {
        b.iter(|| {
            slab.refraction_many(black_box(eye), &pts, &opts, &mut out);
            black_box(&out);
        })
    });
    g.bench_function("slab_many_f32", |b| {
        b.iter(|| {
            slab32.refraction_many(black_box(eye32), &pts32, &opts, &mut out32);
            black_box(&out32);
        })
    });
    g.bench_function("slab_path_many_f64", |b| {
        b.iter(|| {
            through.solve_many(black_box(eye), &pts, &opts, &mut out);
            black_box(&out);
        })
    });
    // Derivatives: the answer with its Jacobians in the point and the eye (the cost against
    // `slab_f64`), and with every parameter of the slab too.
    g.bench_function("slab_path_jacobian_f64", |b| {
        b.iter(|| {
            for p in &pts {
                black_box(through.jacobian(black_box(eye), *p, &opts).ok());
            }
        })
    });
    g.bench_function("slab_jacobian_all_parameters_f64", |b| {
        b.iter(|| {
            for p in &pts {
                black_box(slab.refraction_jacobian(black_box(eye), *p, &opts).ok());
            }
        })
    });
    // A camera behind a flat port: the pixel and its 2 x 3 Jacobian.
    let port = d::FlatPort::new(
        d::Pinhole {
            fx: 800.0,
            fy: 800.0,
            cx: 640.0,
            cy: 480.0,
        },
        d::Vec3::new(0.0, 0.017, 1.0),
        0.05,
        0.012,
        [1.0, 1.49, 1.34],
    )
    .unwrap();
    let water: Vec<_> = pts
        .iter()
        .map(|p| d::Vec3::new(0.1 * p.x, 0.1 * p.y, 0.5 - p.z))
        .collect();
    g.bench_function("flat_port_project_f64", |b| {
        b.iter(|| {
            for p in &water {
                black_box(port.project(*p, &opts).ok());
            }
        })
    });
    g.bench_function("slab_core_equation_f64", |b| {
        // The stack equation alone (Eq. 6 generalised), without the 3-D set-up and checks.
        let h = [10.0, 1.0, 3.0];
        let n = [1.0, 1.5, 1.0];
        b.iter(|| {
            for (i, _) in pts.iter().enumerate() {
                let x = 0.01 + i as f64 * 0.01;
                black_box(d::stack::solve_tan(&d::stack::Layers { h: &h, n: &n }, black_box(x), 64).ok());
            }
        })
    });
    g.bench_function("unfolded_two_round_trips_f64", |b| {
        b.iter(|| {
            for p in &reflected {
                black_box(internal.solve(black_box(eye), *p, &opts));
            }
        })
    });
    g.bench_function("unfolded_two_round_trips_many_f64", |b| {
        b.iter(|| {
            internal.solve_many(black_box(eye), &reflected, &opts, &mut out);
            black_box(&out);
        })
    });
    // A water cube seen through its top face, leaving by a side face: the non-parallel chain.
    let top = d::Plane::new(d::Vec3::new(0.0, 0.0, 1.0), d::Vec3::Z).unwrap();
    let side = d::Plane::new(d::Vec3::new(1.0, 0.0, 0.0), d::Vec3::X).unwrap();
    let chain = d::Path::new(1.0).refract(top, 1.33).refract(side, 1.0);
    let ceye = d::Vec3::new(-1.0, 0.5, 1.3);
    let cpts: Vec<_> = (0..N)
        .filter_map(|i| {
            let t = i as f64 / N as f64;
            let dir = d::Vec3::new(1.0, 0.1 * (t - 0.5), -0.25 - 0.1 * t).normalize();
            let tr = d::trace(&chain, ceye, dir, FresnelModel::Exact).ok()?;
            Some(tr.origin + tr.direction * (1.0 + 3.0 * t))
        })
        .collect();
    g.throughput(Throughput::Elements(cpts.len() as u64));
    g.bench_function("chain_f64", |b| {
        b.iter(|| {
            for p in &cpts {
                black_box(chain.solve(black_box(ceye), *p, &opts));
            }
        })
    });
    g.bench_function("chain_many_f64", |b| {
        b.iter(|| {
            chain.solve_many(black_box(ceye), &cpts, &opts, &mut out);
            black_box(&out);
        })
    });
    g.throughput(Throughput::Elements(N as u64));
    g.bench_function("quartic_oracle_f64", |b| {
        b.iter(|| {
            for i in 0..N {
                black_box(quartic::slab_sin2_theta(
                    12.0,
                    1.0,
                    black_box(0.01 + i as f64 * 0.01),
                    1.5,
                ));
            }
        })
    });
    g.finish();
}

/// Points along the escaping branches of eye rays through a primitive, per class: instances that
/// exist by construction, as in the tests.
fn branch_points<G: vitreous_core::f64::glass::Glass>(
    glass: &G,
    eye: vitreous_core::f64::Vec3,
    target: vitreous_core::f64::Vec3,
    spread: f64,
    key: &vitreous_core::ClassKey,
) -> Vec<vitreous_core::f64::Vec3> {
    use vitreous_core::f64::glass::{ClassifyLimits, classify};
    let limits = ClassifyLimits {
        min_weight: 0.0,
        ..ClassifyLimits::default()
    };
    (0..4 * N)
        .filter_map(|i| {
            let t = i as f64 / (4 * N) as f64;
            let off =
                vitreous_core::f64::Vec3::new((t * 97.0).sin(), (t * 61.0).cos(), (t * 13.0).sin()) * spread;
            let b = classify(glass, eye, target + off - eye, &limits).ok()?;
            let br = b.find(key)?;
            Some(br.origin + (0.5 + 2.0 * t) * br.direction)
        })
        .take(N)
        .collect()
}

fn primitives(c: &mut Criterion) {
    use vitreous_core::f64 as d;
    use vitreous_core::{ClassKey, ClassOptions, Interaction::*};
    let opts = SolveOptions::default();
    let mut g = c.benchmark_group("primitives");
    // The chapter's Fig. 10: GRAPHICS under a cube, a side total reflection (unfolded slab).
    let cube = d::Cuboid::axis_aligned(d::Vec3::ZERO, [1.0, 1.0, 1.0], 1.5, 1.0).unwrap();
    let eye = d::Vec3::new(1.6, 4.0, 2.4);
    let tir = ClassKey::from_events(&[(2, Refract), (1, Reflect), (3, Refract)]).unwrap();
    let pts = branch_points(&cube, eye, d::Vec3::new(-0.6, 1.0, 0.0), 0.35, &tir);
    g.throughput(Throughput::Elements(pts.len() as u64));
    g.bench_function("cuboid_side_tir_f64", |b| {
        b.iter(|| {
            for p in &pts {
                black_box(cube.solve(black_box(eye), *p, &tir, &opts));
            }
        })
    });
    let mut out = Vec::with_capacity(N);
    g.bench_function("cuboid_side_tir_many_f64", |b| {
        b.iter(|| {
            cube.solve_many(black_box(eye), &pts, &tir, &opts, &mut out);
            black_box(&out);
        })
    });
    // Water: in through the top, out through the left face (the Fermat chain, polished).
    let water = d::Cuboid::axis_aligned(d::Vec3::ZERO, [1.0, 1.0, 1.0], 1.33, 1.0).unwrap();
    let weye = d::Vec3::new(6.0, 1.6, 0.2);
    let adj = ClassKey::from_events(&[(2, Refract), (1, Refract)]).unwrap();
    let wpts = branch_points(&water, weye, d::Vec3::new(0.0, 1.0, 0.2), 0.3, &adj);
    g.throughput(Throughput::Elements(wpts.len() as u64));
    g.bench_function("cuboid_water_adjacent_f64", |b| {
        b.iter(|| {
            for p in &wpts {
                black_box(water.solve(black_box(weye), *p, &adj, &opts));
            }
        })
    });
    g.bench_function("cuboid_water_adjacent_many_f64", |b| {
        b.iter(|| {
            water.solve_many(black_box(weye), &wpts, &adj, &opts, &mut out);
            black_box(&out);
        })
    });
    // A drinking glass, four refractions (Fig. 19).
    let cup = d::Cylinder::new(
        d::Vec3::ZERO,
        d::Vec3::Z,
        3.0,
        1.0,
        Some(d::Wall {
            thickness: 0.1,
            bottom: 0.3,
        }),
        1.5,
        1.0,
    )
    .unwrap();
    let ceye = d::Vec3::new(5.0, 0.3, 2.2);
    let four = ClassKey::from_events(&[(0, Refract), (1, Refract), (1, Refract), (0, Refract)]).unwrap();
    let cpts = branch_points(&cup, ceye, d::Vec3::new(0.0, 0.0, 1.5), 0.5, &four);
    g.throughput(Throughput::Elements(cpts.len() as u64));
    g.bench_function("cylinder_four_refractions_f64", |b| {
        b.iter(|| {
            for p in &cpts {
                black_box(cup.solve(black_box(ceye), *p, &four, &opts));
            }
        })
    });
    g.bench_function("cylinder_four_refractions_many_f64", |b| {
        b.iter(|| {
            cup.solve_many(black_box(ceye), &cpts, &four, &opts, &mut out);
            black_box(&out);
        })
    });
    // A ball lens: the two-refraction transmission.
    let ball = d::Sphere::new(d::Vec3::ZERO, 1.0, 1.5, 1.0).unwrap();
    let beye = d::Vec3::new(0.3, 0.2, 6.0);
    let through = ClassKey::from_events(&[(0, Refract), (0, Refract)]).unwrap();
    let bpts = branch_points(&ball, beye, d::Vec3::ZERO, 0.6, &through);
    g.throughput(Throughput::Elements(bpts.len() as u64));
    g.bench_function("sphere_transmission_f64", |b| {
        b.iter(|| {
            for p in &bpts {
                black_box(ball.solve(black_box(beye), *p, &through, &opts));
            }
        })
    });
    g.bench_function("sphere_transmission_many_f64", |b| {
        b.iter(|| {
            ball.solve_many(black_box(beye), &bpts, &through, &opts, &mut out);
            black_box(&out);
        })
    });
    // The same, each solve started from a neighbouring point's eye ray (1e-3 away), as the
    // renderer's tessellation starts a midpoint from an edge's end.
    let near = d::Vec3::new(1e-3, -7e-4, 5e-4);
    let bhints: Vec<_> = bpts
        .iter()
        .map(|p| ball.solve(beye, *p + near, &through, &opts).direction)
        .collect();
    g.bench_function("sphere_transmission_toward_f64", |b| {
        b.iter(|| {
            for (p, h) in bpts.iter().zip(&bhints) {
                black_box(ball.solve_toward(black_box(beye), *p, &through, &opts, Some(*h)));
            }
        })
    });
    // And as the renderer solves it: the vertex alone (`SolveOptions::vertex_only`).
    let only = SolveOptions {
        vertex_only: true,
        ..opts
    };
    g.bench_function("sphere_transmission_toward_vertex_only_f64", |b| {
        b.iter(|| {
            for (p, h) in bpts.iter().zip(&bhints) {
                black_box(ball.solve_toward(black_box(beye), *p, &through, &only, Some(*h)));
            }
        })
    });
    let chints: Vec<_> = cpts
        .iter()
        .map(|p| cup.solve(ceye, *p + near, &four, &opts).direction)
        .collect();
    g.throughput(Throughput::Elements(cpts.len() as u64));
    g.bench_function("cylinder_four_refractions_toward_f64", |b| {
        b.iter(|| {
            for (p, h) in cpts.iter().zip(&chints) {
                black_box(cup.solve_toward(black_box(ceye), *p, &four, &opts, Some(*h)));
            }
        })
    });
    g.bench_function("cylinder_four_refractions_toward_vertex_only_f64", |b| {
        b.iter(|| {
            for (p, h) in cpts.iter().zip(&chints) {
                black_box(cup.solve_toward(black_box(ceye), *p, &four, &only, Some(*h)));
            }
        })
    });
    // The exact per-ray classifier (every branch to 4 events), and the class listing per eye.
    let rays: Vec<_> = (0..N)
        .map(|i| {
            let t = i as f64 / N as f64;
            d::Vec3::new(1.6 * (t * 31.0).sin(), 1.0, 1.6 * (t * 17.0).cos()) - eye
        })
        .collect();
    let limits = d::glass::ClassifyLimits::default();
    g.throughput(Throughput::Elements(N as u64));
    g.bench_function("classify_cuboid_ray_f64", |b| {
        b.iter(|| {
            for r in &rays {
                black_box(d::glass::classify(&cube, black_box(eye), *r, &limits).ok());
            }
        })
    });
    g.throughput(Throughput::Elements(1));
    g.bench_function("cuboid_classes_per_eye", |b| {
        b.iter(|| black_box(cube.classes(black_box(eye), &ClassOptions::default()).ok()))
    });
    // The same cube as a polyhedron (its six planes, faces numbered as the cuboid's): what the
    // general primitive costs where the box is its fast special case.
    let planes: Vec<d::Plane> = (0..6).map(|f| cube.face(f)).collect();
    let poly = d::Polyhedron::new(&planes, 1.5, 1.0).unwrap();
    g.throughput(Throughput::Elements(pts.len() as u64));
    g.bench_function("polyhedron_cube_side_tir_f64", |b| {
        b.iter(|| {
            for p in &pts {
                black_box(poly.solve(black_box(eye), *p, &tir, &opts));
            }
        })
    });
    g.throughput(Throughput::Elements(N as u64));
    g.bench_function("classify_polyhedron_cube_ray_f64", |b| {
        b.iter(|| {
            for r in &rays {
                black_box(d::glass::classify(&poly, black_box(eye), *r, &limits).ok());
            }
        })
    });
    g.throughput(Throughput::Elements(1));
    g.bench_function("polyhedron_cube_classes_per_eye", |b| {
        b.iter(|| black_box(poly.classes(black_box(eye), &ClassOptions::default()).ok()))
    });
    g.finish();
}

criterion_group!(benches, bench, primitives);
criterion_main!(benches);
