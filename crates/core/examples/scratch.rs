use vitreous_core::f64::Vec3;
fn main() {
    use vitreous_core::f64::rings::Rings;
    use vitreous_core::Interaction::*;
    let eye = Vec3::new(13.919818400259992, 0.1, 1.6605311370511717);
    let point = Vec3::new(3.9473907830791855, 4.538529116578844, 1.745483823606392);
    let base = Vec3::new(0.2, 0.1, -0.3);
    let r = 2.3252930808311496f64; let ri = 0.0;
    let n = 1.5f64;
    let q = eye - base; let ze = q.z; let eh = Vec3::new(q.x, q.y, 0.0); let d = eh.length();
    let ex = eh / d; let ey = Vec3::Z.cross(ex);
    let m = point - base; let zm = m.z; let mh = Vec3::new(m.x, m.y, 0.0);
    let rho = mh.length(); let psi = mh.dot(ey).atan2(mh.dot(ex));
    let dz = zm - ze;
    println!("d {d} rho {rho} psi {psi} dz {dz} true c {}", (point-eye).normalize().z);
    let steps = [(0u8, Refract), (0u8, Reflect), (0u8, Refract)];
    for i in 0..50 {
        let c = -0.1 + 0.2 * (i as f64) / 50.0;
        let eff = |x: f64| (x * x - c * c).max(0.0).sqrt();
        let ring = Rings { radii: [r, ri], count: 1, indices: [eff(1.0), eff(n), eff(n)] };
        let roots = ring.solve(d, &steps, rho, psi, 48);
        let mut line = format!("c {c:.3}:");
        for k in 0..roots.count {
            let w = ring.walk(d, roots.b[k], &steps).unwrap();
            let a = ring.arrive(&w, rho, psi, roots.branch[k] as usize).unwrap();
            let climb: f64 = (0..3).map(|j| if ring.indices[j] > 0.0 { a.lens[j] / ring.indices[j] } else { 0.0 }).sum();
            line += &format!(" b {:.5} br {} G {:.4};", roots.b[k], roots.branch[k], c * climb - dz);
        }
        println!("{line}");
    }
}
