//! A camera in an underwater housing behind a flat acrylic port: projects a point cloud through
//! the port, reports the model's own reprojection error (pixel -> water ray -> pixel), what a
//! plain pinhole and the common "focal length times the water's index" approximation would get
//! wrong, and checks the pixel's Jacobian against central differences.
//!
//! `cargo run --release -p vitreous-core --example flat_port [POINTS]`
use vitreous_core::SolveOptions;
use vitreous_core::f64::{FlatPort, Pinhole, Vec2, Vec3};

/// A fixed-seed xorshift: the same cloud on every run.
struct Rng(u64);

impl Rng {
    fn unit(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// The median and the largest of some errors.
fn summary(mut v: Vec<f64>) -> (f64, f64) {
    v.sort_by(f64::total_cmp);
    (v[v.len() / 2], *v.last().unwrap_or(&0.0))
}

fn main() {
    let count: usize = match std::env::args().nth(1).map(|a| a.parse()) {
        None => 2000,
        Some(Ok(n)) if n > 0 => n,
        Some(_) => {
            eprintln!("flat_port: POINTS must be a positive whole number");
            std::process::exit(2);
        }
    };
    // 1280 x 960, 800 px focal length; the port 50 mm in front of the pinhole, 12 mm of acrylic
    // (n = 1.49), tilted 1 degree about x; sea water n = 1.34.
    let pinhole = Pinhole {
        fx: 800.0,
        fy: 800.0,
        cx: 640.0,
        cy: 480.0,
    };
    let tilt = 1f64.to_radians();
    let port = match FlatPort::new(
        pinhole,
        Vec3::new(0.0, tilt.sin(), tilt.cos()),
        0.05,
        0.012,
        [1.0, 1.49, 1.34],
    ) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("flat_port: {e}");
            std::process::exit(1);
        }
    };
    let opts = SolveOptions::default();
    let mut rng = Rng(0x5ea_2012);
    let (mut round_trip, mut ray_miss, mut pinhole_px, mut scaled_px, mut jac) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut outside = 0;
    for _ in 0..count {
        // 0.3 to 10 m away, across the field of view.
        let z = 0.3 * (10.0f64 / 0.3).powf(rng.unit());
        let p = Vec3::new((rng.unit() - 0.5) * 1.3 * z, (rng.unit() - 0.5) * 1.0 * z, z);
        let proj = match port.project(p, &opts) {
            Ok(proj) => proj,
            Err(_) => {
                outside += 1;
                continue;
            }
        };
        let px = proj.pixel;
        if !(0.0..1280.0).contains(&px.x) || !(0.0..960.0).contains(&px.y) {
            outside += 1;
            continue;
        }
        // The model's own round trip: the pixel's water ray, and a point on it projected back.
        let ray = port.unproject(px).expect("a pixel in view has a water ray");
        ray_miss.push(ray.distance(p) * 1e3);
        let q = ray.origin + 2.0 * ray.direction;
        round_trip.push((port.project(q, &opts).expect("on the ray").pixel - px).length());
        // What simpler models see: a pinhole in air, and one whose focal length is scaled by the
        // water's index (the paraxial limit of a thin port).
        let plain = Vec2::new(
            pinhole.fx * p.x / p.z + pinhole.cx,
            pinhole.fy * p.y / p.z + pinhole.cy,
        );
        pinhole_px.push((plain - px).length());
        let k = port.n_water / port.n_air;
        let scaled = Vec2::new(
            k * pinhole.fx * p.x / p.z + pinhole.cx,
            k * pinhole.fy * p.y / p.z + pinhole.cy,
        );
        scaled_px.push((scaled - px).length());
        // The Jacobian against central differences.
        let h = 1e-6 * p.length();
        let mut worst: f64 = 0.0;
        for (i, axis) in [Vec3::X, Vec3::Y, Vec3::Z].into_iter().enumerate() {
            let (Ok(a), Ok(b)) = (
                port.project(p + h * axis, &opts),
                port.project(p - h * axis, &opts),
            ) else {
                continue;
            };
            let fd = (a.pixel - b.pixel) / (2.0 * h);
            let analytic = Vec2::new(proj.by_point[0][i], proj.by_point[1][i]);
            worst = worst.max((fd - analytic).length() / (pinhole.fx / p.length()));
        }
        jac.push(worst);
    }
    let seen = ray_miss.len();
    if seen == 0 {
        eprintln!("flat_port: no point of the cloud is in view");
        std::process::exit(1);
    }
    println!(
        "flat port: 1280 x 960 px, f = 800 px, port 50 mm away, 12 mm acrylic (1.49), tilted 1 deg, water 1.34"
    );
    println!("{seen} of {count} points in view ({outside} outside the image or the port's field)");
    let (m, w) = summary(ray_miss);
    println!("pixel's water ray to its point:      median {m:.2e} mm, worst {w:.2e} mm");
    let (m, w) = summary(round_trip);
    println!("pixel -> water ray -> pixel:         median {m:.2e} px, worst {w:.2e} px");
    let (m, w) = summary(pinhole_px);
    println!("a pinhole ignoring the port:         median {m:.1} px, worst {w:.1} px off");
    let (m, w) = summary(scaled_px);
    println!("a pinhole with f x n_water:          median {m:.2} px, worst {w:.2} px off");
    let (m, w) = summary(jac);
    println!("pixel Jacobian vs central diff.:     median {m:.1e}, worst {w:.1e} (relative to f / distance)");
}
