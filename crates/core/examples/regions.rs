//! The chapter's Fig. 10 in text: the top face of a glass cube (n = 1.5) seen from above at an
//! angle, each character the class of the strongest refracted branch of the eye ray through it.
//!
//! `cargo run -p vitreous-core --example regions`
use vitreous_core::f64::glass::{ClassifyLimits, classify};
use vitreous_core::f64::{Cuboid, Vec3};
use vitreous_core::{ClassOptions, Interaction};

fn main() {
    let cube = Cuboid::axis_aligned(Vec3::ZERO, [1.0, 1.0, 1.0], 1.5, 1.0).expect("a valid cube");
    let eye = Vec3::new(1.6, 4.0, 2.4);
    let set = cube.classes(eye, &ClassOptions::default()).expect("eye outside");
    let limits = ClassifyLimits::default();
    let mut seen: Vec<(u16, char)> = Vec::new();
    let symbols = "123456789abcdefghijklmnopqrstuvwxyz";
    let n = 48;
    for j in 0..n {
        let mut row = String::new();
        for i in 0..n {
            let x = -1.0 + 2.0 * (i as f64 + 0.5) / n as f64;
            let z = -1.0 + 2.0 * (j as f64 + 0.5) / n as f64;
            let p = Vec3::new(x, 1.0, z);
            let b = classify(&cube, eye, p - eye, &limits).expect("eye outside");
            // The strongest branch that went into the glass.
            let best = b
                .as_slice()
                .iter()
                .filter(|br| br.key.get(0).is_some_and(|e| e.1 == Interaction::Refract))
                .fold(
                    None,
                    |acc: Option<&vitreous_core::f64::glass::Branch>, br| match acc {
                        Some(a) if a.weight >= br.weight => Some(a),
                        _ => Some(br),
                    },
                );
            let id = best.map_or(0, |br| set.id_of(&br.key));
            let c = match seen.iter().find(|(k, _)| *k == id) {
                Some((_, c)) => *c,
                None => {
                    let c = symbols.chars().nth(seen.len()).unwrap_or('?');
                    seen.push((id, c));
                    c
                }
            };
            row.push(c);
        }
        println!("{row}");
    }
    for (id, c) in seen {
        let label = set.get(id).map_or("other", |c| c.label.as_str());
        println!("{c}: class {id} {label}");
    }
    let kept = set.kept().count();
    // How many of the kept classes any ray actually takes with a weight of at least 1/512, over a
    // dense sampling of the three faces this eye sees.
    let mut taken = std::collections::BTreeSet::new();
    let m = 192;
    for axis in 0..3 {
        for i in 0..m {
            for j in 0..m {
                let u = -1.0 + 2.0 * (i as f64 + 0.5) / m as f64;
                let v = -1.0 + 2.0 * (j as f64 + 0.5) / m as f64;
                let mut q = [0.0; 3];
                q[axis] = 1.0;
                q[(axis + 1) % 3] = u;
                q[(axis + 2) % 3] = v;
                if let Ok(b) = classify(&cube, eye, Vec3::from_array(q) - eye, &limits) {
                    for br in b
                        .as_slice()
                        .iter()
                        .filter(|br| br.weight >= 1.0 / 512.0 && !br.key.is_empty())
                    {
                        taken.insert(set.id_of(&br.key));
                    }
                }
            }
        }
    }
    println!(
        "{} classes enumerated, {kept} kept from this eye (the bound is a product of per-event maxima), \
         {} taken by a ray with weight >= 1/512 on a {m}x{m} sampling of each visible face",
        set.all().len(),
        taken.len()
    );
}
