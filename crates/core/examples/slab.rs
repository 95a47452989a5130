//! A point under a glass plate: where does it appear?
//!
//! `cargo run -p vitreous-core --example slab`
use vitreous_core::{Slab, SolveOptions, Vec3, trace};

fn main() {
    // A 1 cm plate of crown glass (n = 1.5) in air, its top face at z = 0; the eye 30 cm above.
    let slab = Slab::new(Vec3::ZERO, Vec3::Z, 1.0, 1.5, 1.0).expect("valid slab");
    let eye = Vec3::new(0.0, 0.0, 30.0);
    let point = Vec3::new(12.0, 5.0, -3.0);
    let sol = slab.refraction(eye, point, &SolveOptions::default());
    println!("status          {:?}", sol.status);
    println!("virtual vertex  {:.6}", sol.virtual_vertex);
    println!("eye ray         {:.6}", sol.direction);
    println!(
        "theta, phi      {:.4} deg, {:.4} deg",
        sol.theta.to_degrees(),
        sol.phi.to_degrees()
    );
    println!("Fresnel weight  {:.6}", sol.weight);
    println!("iterations      {}", sol.iterations);
    // Check against physics: trace the eye ray forward with exact Snell's law.
    let path = slab.transmission_path(eye).expect("eye outside the glass");
    let traced = trace(&path, eye, sol.direction, Default::default()).expect("the ray crosses the plate");
    println!(
        "miss distance   {:.3e} (relative {:.3e})",
        traced.miss_distance(point),
        traced.relative_miss(point, eye)
    );
}
