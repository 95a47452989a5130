use vitreous_core::f64::Vec3;
fn main() {
    use vitreous_core::Interaction::*;
    use vitreous_core::f64::rings::Rings;
    let eye = Vec3::new(14.812673831128173, 0.1, -0.4293105089738238);
    let point = Vec3::new(1.235436205667961, 1.9168611899384196, 0.07244536225199927);
    let base = Vec3::new(0.2, 0.1, -0.3);
    let r = 1.3712209961037405f64;
    let ri = r - 0.4269836877931614 * r;
    let n = 1.5f64;
    let q = eye - base;
    let ze = q.z;
    let eh = Vec3::new(q.x, q.y, 0.0);
    let d = eh.length();
    let ex = eh / d;
    let ey = Vec3::Z.cross(ex);
    let m = point - base;
    let zm = m.z;
    let mh = Vec3::new(m.x, m.y, 0.0);
    let rho = mh.length();
    let psi = mh.dot(ey).atan2(mh.dot(ex));
    let dz = zm - ze;
    println!("d {d} rho {rho} psi {psi} dz {dz}");
    let steps = [(0u8, Refract), (0u8, Reflect), (0u8, Refract)];
    {
        let c = 0.035f64;
        let eff = |x: f64| (x * x - c * c).max(0.0).sqrt();
        let ring = Rings {
            radii: [r, ri],
            count: 2,
            indices: [eff(1.0), eff(n), eff(1.0)],
        };
        let roots = ring.solve(d, &steps, rho, psi, 48);
        println!(
            "roots {} dips {} {:?}",
            roots.count,
            roots.dips,
            &roots.dip_b[..roots.dips]
        );
        for k in 0..0 {
            let b = -(1.0 + 0.3712209961037405 * k as f64 / 59.0);
            let v = ring.walk(d, b, &steps).map(|w| {
                (
                    ring.arrive(&w, rho, psi, 0).map(|a| a.residual),
                    ring.arrive(&w, rho, psi, 1).map(|a| a.residual),
                )
            });
            println!("b {b:.5} {v:?}");
        }
    }
    for i in 0..0 {
        let c = -0.1 + 0.2 * (i as f64) / 40.0;
        let eff = |x: f64| (x * x - c * c).max(0.0).sqrt();
        let ring = Rings {
            radii: [r, ri],
            count: 2,
            indices: [eff(1.0), eff(n), eff(1.0)],
        };
        let roots = ring.solve(d, &steps, rho, psi, 48);
        let mut line = format!("c {c:.3}:");
        for k in 0..roots.count {
            let w = ring.walk(d, roots.b[k], &steps).unwrap();
            let a = ring.arrive(&w, rho, psi, roots.branch[k] as usize).unwrap();
            let climb: f64 = (0..3)
                .map(|j| {
                    if ring.indices[j] > 0.0 {
                        a.lens[j] / ring.indices[j]
                    } else {
                        0.0
                    }
                })
                .sum();
            line += &format!(
                " b {:.6} br {} G {:.5};",
                roots.b[k],
                roots.branch[k],
                c * climb - dz
            );
        }
        println!("{line}");
    }
}
