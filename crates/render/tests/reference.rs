//! The reference tracer checked by properties: glass of index 1 vanishes, the class layers sum to
//! the image, every pixel's classes and weights are those of `vitreous-core`'s exact classifier, and
//! the image does not depend on the number of threads.
use vitreous_core::f64::glass::{ClassifyLimits, classify};
use vitreous_core::{ClassKey, FresnelModel};
use vitreous_render::reference::{DIRECT, OTHER, TraceOptions, Traced, Tracer};
use vitreous_render::{Primitive, Scene, assets};

fn small(w: u32, h: u32) -> TraceOptions {
    TraceOptions {
        width: w,
        height: h,
        ..TraceOptions::default()
    }
}

fn render(scene: &Scene, opts: TraceOptions) -> Traced {
    Tracer::new(scene, opts).unwrap().render()
}

#[test]
fn glass_of_index_one_vanishes() {
    for name in ["cube-graphics", "cylinder-eraser", "paperweight"] {
        let mut with = assets::builtin(name).unwrap();
        for g in &mut with.glass {
            match &mut g.primitive {
                Primitive::Cuboid(c) => c.n_glass = 1.0,
                Primitive::Cylinder(c) => c.n_glass = 1.0,
                Primitive::Sphere(s) => s.n_glass = 1.0,
            }
        }
        let mut without = with.clone();
        without.glass.clear();
        let (a, b) = (
            render(&with, small(96, 72)).rgba8(),
            render(&without, small(96, 72)).rgba8(),
        );
        let differ = a.chunks(4).zip(b.chunks(4)).filter(|(x, y)| x != y).count();
        let worst = a
            .iter()
            .zip(&b)
            .map(|(x, y)| (*x as i32 - *y as i32).abs())
            .max()
            .unwrap();
        assert!(
            differ * 1000 <= 96 * 72 && worst <= 1,
            "{name}: {differ} pixels differ, by up to {worst}"
        );
    }
}

#[test]
fn layers_sum_to_the_image_and_weights_to_one() {
    for name in ["cube-eraser", "cylinder-eraser", "water-tank"] {
        let scene = assets::builtin(name).unwrap();
        let img = render(&scene, small(64, 48));
        for p in &img.pixels {
            let mut sum = [0.0f32; 3];
            let mut w = 0.0f32;
            for (_, c, wt) in &p.parts {
                for k in 0..3 {
                    sum[k] += c[k];
                }
                w += wt;
            }
            for k in 0..3 {
                assert!(
                    (sum[k] - p.color[k]).abs() <= 1e-5,
                    "{name}: layers {sum:?} vs {:?}",
                    p.color
                );
            }
            // Fresnel splits conserve the weight; light cut by depth or weight goes to the
            // background, so nothing is lost.
            assert!((w - 1.0).abs() <= 1e-5, "{name}: weights sum to {w}");
        }
    }
}

#[test]
fn pixel_classes_and_weights_are_the_core_classifiers() {
    let scene = assets::builtin("cube-graphics").unwrap();
    let opts = small(80, 60);
    let tracer = Tracer::new(&scene, opts).unwrap();
    let img = tracer.render();
    let Primitive::Cuboid(cube) = scene.glass[0].primitive else {
        unreachable!()
    };
    let set = cube
        .classes(
            scene.camera.eye,
            &vitreous_core::ClassOptions {
                inside: true,
                min_weight: 0.0,
                ..Default::default()
            },
        )
        .unwrap();
    let limits = ClassifyLimits {
        max_events: 4,
        min_weight: 1e-4,
        fresnel: FresnelModel::Exact,
    };
    let mut checked = 0;
    for j in 0..opts.height {
        for i in 0..opts.width {
            let d = scene
                .camera
                .ray(i as f64 + 0.5, j as f64 + 0.5, opts.width, opts.height);
            let branches = classify(&cube, scene.camera.eye, d, &limits).unwrap();
            let p = &img.pixels[(j * opts.width + i) as usize];
            for (id, _, w) in &p.parts {
                if *id == DIRECT || *id == OTHER || *w < 1e-3 {
                    continue;
                }
                let key: ClassKey = set.get(*id as u16).unwrap().key;
                let b = branches
                    .find(&key)
                    .unwrap_or_else(|| panic!("pixel ({i}, {j}): the classifier has no {}", img.label(*id)));
                assert!(
                    (b.weight as f32 - w).abs() <= 1e-5,
                    "pixel ({i}, {j}) {}: {w} vs {}",
                    img.label(*id),
                    b.weight
                );
                checked += 1;
            }
            // A ray that meets no glass is direct in both.
            if branches.as_slice().iter().all(|b| b.key.is_empty()) {
                assert_eq!(p.class, DIRECT);
            }
        }
    }
    assert!(checked > 1000, "{checked} classes checked");
}

#[test]
fn the_image_does_not_depend_on_the_thread_count() {
    let scene = assets::builtin("cylinder-eraser").unwrap();
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                render(
                    &scene,
                    TraceOptions {
                        spp: 2,
                        ..small(48, 36)
                    },
                )
            })
    };
    let (a, b) = (run(1), run(3));
    assert_eq!(a.pixels, b.pixels);
}

#[test]
fn lettering_in_total_reflection_regions_is_mirrored() {
    // Figs. 14-15: the eraser behind the cube. Moving right across the image, the point seen on the
    // eraser moves right (its texture u grows) through two refractions, left after a total
    // reflection on a side face; moving down, it moves down (v grows), up after one on the bottom.
    let scene = assets::builtin("cube-eraser").unwrap();
    let (w, h) = (120u32, 90u32);
    let tracer = Tracer::new(&scene, small(w, h)).unwrap();
    let dominant = |i: u32, j: u32| -> Option<(u32, [f64; 2])> {
        let d = scene.camera.ray(i as f64 + 0.5, j as f64 + 0.5, w, h);
        tracer
            .probe(d)
            .into_iter()
            .filter(|b| b.2.is_some_and(|(mesh, _)| mesh == 0))
            .max_by(|a, b| a.1.partial_cmp(&b.1).unwrap())
            .map(|b| (b.0, b.2.unwrap().1))
    };
    let img = tracer.render();
    let mut signs: std::collections::BTreeMap<(String, char), (usize, usize)> = Default::default();
    for j in 0..h - 1 {
        for i in 0..w - 1 {
            let (Some((c, uv)), Some((cr, uvr)), Some((cd, uvd))) =
                (dominant(i, j), dominant(i + 1, j), dominant(i, j + 1))
            else {
                continue;
            };
            let label = img.label(c);
            // Within one face of the eraser (a small step in the texture), one class.
            if cr == c
                && (uvr[0] - uv[0]).abs() < 0.1
                && (uvr[1] - uv[1]).abs() < 0.5 * (uvr[0] - uv[0]).abs()
            {
                let e = signs.entry((label.clone(), 'x')).or_default();
                if uvr[0] > uv[0] { e.0 += 1 } else { e.1 += 1 }
            }
            if cd == c
                && (uvd[1] - uv[1]).abs() < 0.1
                && (uvd[0] - uv[0]).abs() < 0.5 * (uvd[1] - uv[1]).abs()
            {
                let e = signs.entry((label, 'y')).or_default();
                if uvd[1] > uv[1] { e.0 += 1 } else { e.1 += 1 }
            }
        }
    }
    let expect = |label: &str, axis: char, mirrored: bool| {
        let (pos, neg) = signs.get(&(label.to_string(), axis)).copied().unwrap_or_default();
        assert!(
            pos + neg >= 20,
            "{label} {axis}: only {} steps ({signs:?})",
            pos + neg
        );
        let (agree, total) = (if mirrored { neg } else { pos }, pos + neg);
        assert!(agree * 10 >= total * 9, "{label} {axis}: {pos} up, {neg} down");
    };
    expect("front>back", 'x', false);
    expect("front>back", 'y', false);
    expect("front>tir(left)>back", 'x', true);
    expect("front>tir(bottom)>back", 'y', true);
}
