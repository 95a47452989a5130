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

criterion_group!(benches, bench);
criterion_main!(benches);
