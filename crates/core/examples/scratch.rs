use vitreous_core::f64::glass::{ClassifyLimits, classify};
use vitreous_core::f64::{Cylinder, Vec3, Wall};
use vitreous_core::{FresnelModel, SolveOptions};
fn unit(a: f64, b: f64) -> Vec3 {
    Vec3::new(a.sin() * b.cos(), a.sin() * b.sin(), a.cos())
}
fn main() {
    let (r, height, wall, bottom, n, ax_a, ax_b, ea, eb, er, tz, tl, dist) = (
        0.3058297793004824f64,
        5.624357900357903f64,
        0.0f64,
        0.0f64,
        1.5f64,
        0.36339723088555964f64,
        0.0f64,
        2.4233602537462904f64,
        0.0f64,
        1.3f64,
        0.0f64,
        0.0f64,
        5.799027189686055f64,
    );
    let axis = unit(ax_a, ax_b);
    let wall = (wall > 0.0).then(|| Wall {
        thickness: wall * r,
        bottom: bottom * height,
    });
    let cyl = Cylinder::new(Vec3::new(0.2, 0.1, -0.3), axis, height, r, wall, n, 1.0).unwrap();
    let (u, v) = axis.any_orthonormal_pair();
    let side = u * eb.cos() + v * eb.sin();
    let eye = cyl.base + axis * (0.5 * height + er * r * ea.cos()) + side * (r * (1.0 + er * ea.sin()));
    let side_dir = axis.cross(side).normalize();
    let target = cyl.base + axis * (tz * height) + side_dir * (tl * r);
    let dir = (target - eye).normalize();
    let br = classify(
        &cyl,
        eye,
        dir,
        &ClassifyLimits {
            max_events: 4,
            min_weight: 1e-6,
            fresnel: FresnelModel::Exact,
        },
    )
    .unwrap();
    let o = SolveOptions::default();
    for b in br.as_slice() {
        if !b.escaped || b.key.len() != 3 {
            continue;
        }
        let p = b.origin + dist * b.direction;
        let s = cyl.solve(eye, p, &b.key, &o);
        let c32 = vitreous_core::f32::Cylinder::new(
            (cyl.base - eye).as_vec3(),
            axis.as_vec3(),
            height as f32,
            r as f32,
            None,
            n as f32,
            1.0,
        )
        .unwrap();
        let s32 = c32.solve(vitreous_core::f32::Vec3::ZERO, (p - eye).as_vec3(), &b.key, &o);
        let len = (s.virtual_vertex - eye).length();
        println!(
            "{} len {len} images {} {} it {} {} dir {:?} {:?} true {:?} ddev {:e} Vdev {:e}",
            cyl.label(&b.key),
            s.images,
            s32.images,
            s.iterations,
            s32.iterations,
            s.direction,
            s32.direction,
            dir,
            (s32.direction.as_dvec3() - s.direction).length(),
            (s32.virtual_vertex.as_dvec3() + eye - s.virtual_vertex).length() / len
        );
        let w = vitreous_core::f32::cylinder::Walls(&c32);
        let w64 = vitreous_core::f64::cylinder::Walls(&cyl);
        {
            use vitreous_core::f32::glass::Glass as G32;
            use vitreous_core::f64::glass::Glass as G64;
            let h64 = w64.first_hit(eye, s.direction, None).unwrap();
            let h32 = w
                .first_hit(vitreous_core::f32::Vec3::ZERO, s.direction.as_vec3(), None)
                .unwrap();
            println!(
                "  normal err {:e} t {} {} normal {:?} cos {}",
                (h32.normal.as_dvec3() - h64.normal).length(),
                h64.t,
                h32.t,
                h64.normal,
                s.direction.dot(h64.normal)
            );
        }
        for k in 1..=3 {
            let mut kk = vitreous_core::ClassKey::EMPTY;
            for e in b.key.events().take(k) {
                kk = kk.with(e.0, e.1).unwrap();
            }
            let f64r =
                vitreous_core::f64::glass::follow(&w64, &kk, eye, s.direction, FresnelModel::Off).unwrap();
            let f32r = vitreous_core::f32::glass::follow(
                &w,
                &kk,
                vitreous_core::f32::Vec3::ZERO,
                s.direction.as_vec3(),
                FresnelModel::Off,
            )
            .unwrap();
            println!(
                "  event {k}: origin err {:e} dir err {:e}",
                (f32r.traced.origin.as_dvec3() + eye - f64r.traced.origin).length(),
                (f32r.traced.direction.as_dvec3() - f64r.traced.direction).length()
            );
        }
        for dd in [s32.direction, s.direction.as_vec3()] {
            let f = vitreous_core::f32::glass::follow(
                &w,
                &b.key,
                vitreous_core::f32::Vec3::ZERO,
                dd,
                FresnelModel::Off,
            )
            .map(|f| f.traced.miss_vector((p - eye).as_vec3()));
            println!("  f32 follow miss {:?}", f.map(|m| m.0.length()));
        }
    }
}
