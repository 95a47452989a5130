//! The reference tracer checked by properties: glass of index 1 vanishes, the class layers sum to
//! the image, every pixel's classes and weights and every pixel's colour are those of the
//! independent oracle (`vitreous-oracle`: parry's ray casts for the glass and the meshes, Snell and
//! Fresnel written out), and the image does not depend on the number of threads.
use vitreous_core::ClassKey;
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
                Primitive::Polyhedron(q) => q.n_glass = 1.0,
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

/// The independent oracle's glass of a primitive.
fn oracle_of(p: &Primitive) -> vitreous_oracle::Glass {
    use vitreous_oracle::Oracle;
    match p {
        Primitive::Cuboid(c) => c.oracle(),
        Primitive::Cylinder(c) => c.oracle(),
        Primitive::Sphere(s) => s.oracle(),
        Primitive::Polyhedron(q) => q.oracle(),
    }
}

#[test]
fn pixel_classes_and_weights_are_the_oracles() {
    // Every class a pixel's ray takes, with its weight, is one of the independent oracle's
    // branches of that ray, with the same weight.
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
    let glass = oracle_of(&scene.glass[0].primitive);
    let mut checked = 0;
    for j in 0..opts.height {
        for i in 0..opts.width {
            let d = scene
                .camera
                .ray(i as f64 + 0.5, j as f64 + 0.5, opts.width, opts.height);
            let branches = vitreous_oracle::branches(
                &glass,
                scene.camera.eye,
                d,
                4,
                1e-4,
                vitreous_oracle::Fresnel::Exact,
            );
            let p = &img.pixels[(j * opts.width + i) as usize];
            for (id, _, w) in &p.parts {
                if *id == DIRECT || *id == OTHER || *w < 1e-3 {
                    continue;
                }
                let key: ClassKey = set.get(*id as u16).unwrap().key;
                let b = branches
                    .iter()
                    .find(|b| vitreous_oracle::convert::key(&b.steps) == Some(key))
                    .unwrap_or_else(|| panic!("pixel ({i}, {j}): the oracle has no {}", img.label(*id)));
                assert!(
                    (b.weight as f32 - w).abs() <= 1e-5,
                    "pixel ({i}, {j}) {}: {w} vs {}",
                    img.label(*id),
                    b.weight
                );
                checked += 1;
            }
            // A ray that meets no glass is direct in both.
            if branches.iter().all(|b| b.steps.is_empty()) {
                assert_eq!(p.class, DIRECT);
            }
        }
    }
    assert!(checked > 1000, "{checked} classes checked");
}

/// The oracle's image of a scene: its glass and meshes (parry's ray casts, not the tracer's
/// obvhs and core), Snell and Fresnel written out, split at every surface down to the tracer's
/// depth and weight, the dropped light continuing as the background as the tracer's does; the
/// textures sampled by the scene's own sampler (not what is tested here).
struct OracleImage<'a> {
    scene: &'a Scene,
    glass: Vec<vitreous_oracle::Glass>,
    meshes: vitreous_oracle::Meshes,
    scale: f64,
}

impl<'a> OracleImage<'a> {
    fn new(scene: &'a Scene) -> Self {
        let meshes = vitreous_oracle::Meshes::new(
            scene
                .meshes
                .iter()
                .map(|m| (m.positions.as_slice(), m.indices.as_slice())),
        );
        let scale = scene
            .meshes
            .iter()
            .flat_map(|m| m.positions.iter())
            .fold(1.0f64, |a, p| a.max((*p - scene.camera.eye).length()));
        Self {
            scene,
            glass: scene.glass.iter().map(|g| oracle_of(&g.primitive)).collect(),
            meshes,
            scale,
        }
    }

    /// The linear colour the ray `d` from the eye brings.
    fn color(&self, d: glam::DVec3, opts: &TraceOptions) -> [f64; 3] {
        use vitreous_oracle::optics::{self, Interaction};
        let fresnel = vitreous_oracle::convert::fresnel(self.scene.fresnel);
        let mut out = [0.0; 3];
        let mut add = |c: [f64; 3], w: f64| (0..3).for_each(|k| out[k] += w * c[k]);
        // (origin, direction, weight, events, the primitive the ray is in or left last).
        let mut todo = vec![(self.scene.camera.eye, d, 1.0f64, 0usize, None::<(usize, bool)>)];
        while let Some((o, d, w, depth, at)) = todo.pop() {
            // The nearest glass crossing: only the primitive it is in while inside glass.
            let mut hit: Option<(usize, vitreous_oracle::Crossing)> = None;
            for (p, g) in self.glass.iter().enumerate() {
                if at.is_some_and(|(q, inside)| inside && q != p) {
                    continue;
                }
                let after = if at.is_some_and(|(q, _)| q == p) {
                    1e-9 * g.scale()
                } else {
                    0.0
                };
                if let Some(c) = g.next(o, d, after) {
                    if hit.is_none_or(|(_, b)| c.t < b.t) {
                        hit = Some((p, c));
                    }
                }
            }
            let t_max = hit.map_or(f64::INFINITY, |(_, c)| c.t);
            if let Some(m) = self.meshes.hit(o, d, 1e-6 * self.scale, t_max) {
                let mesh = &self.scene.meshes[m.mesh];
                let idx = mesh.indices[m.triangle];
                let uv = |k: usize| mesh.uvs[idx[k] as usize];
                let (u, v) = (0..3).fold((0.0, 0.0), |(u, v), k| {
                    (u + m.barycentric[k] * uv(k)[0], v + m.barycentric[k] * uv(k)[1])
                });
                let tex = self.scene.textures[mesh.texture].sample(u, v);
                add(
                    [
                        tex[0] * mesh.factor[0],
                        tex[1] * mesh.factor[1],
                        tex[2] * mesh.factor[2],
                    ],
                    w,
                );
                continue;
            }
            let Some((p, c)) = hit else {
                add(self.scene.background, w);
                continue;
            };
            let g = &self.glass[p];
            let (n1, n2) = if c.entering {
                (g.n_medium, g.n_glass)
            } else {
                (g.n_glass, g.n_medium)
            };
            let x = o + c.t * d;
            let i = optics::incidence(d, c.normal);
            let mut children = vec![(
                optics::reflect(d, c.normal),
                match optics::refract(d, c.normal, n1, n2) {
                    Some(_) => optics::weight(fresnel, Interaction::Reflect, i, n1, n2),
                    None => 1.0,
                },
                !c.entering,
            )];
            if let Some(t) = optics::refract(d, c.normal, n1, n2) {
                children.push((
                    t,
                    optics::weight(fresnel, Interaction::Refract, i, n1, n2),
                    c.entering,
                ));
            }
            for (nd, f, inside) in children {
                let nw = w * f;
                if nw.is_nan() || nw < opts.min_weight || depth + 1 > opts.max_depth {
                    if nw > 0.0 {
                        add(self.scene.background, nw);
                    }
                    continue;
                }
                todo.push((x, nd, nw, depth + 1, Some((p, inside))));
            }
        }
        out
    }
}

/// The tracer's colour of every pixel centre against the oracle's: the number of pixels that
/// differ by more than 2e-3 in linear light (a ray within rounding of an edge may fall on either
/// side), and the number of pixels.
fn against_the_oracle(scene: &Scene, w: u32, h: u32) -> (usize, usize) {
    let opts = small(w, h);
    let tracer = Tracer::new(scene, opts).unwrap();
    let oracle = OracleImage::new(scene);
    let mut differ = 0;
    for j in 0..h {
        for i in 0..w {
            let d = scene.camera.ray(i as f64 + 0.5, j as f64 + 0.5, w, h);
            let (parts, _) = tracer.trace_ray(d);
            let ours = parts
                .iter()
                .fold([0.0; 3], |a, p| [a[0] + p.1[0], a[1] + p.1[1], a[2] + p.1[2]]);
            let theirs = oracle.color(d, &opts);
            if (0..3).any(|k| (ours[k] - theirs[k]).abs() > 2e-3) {
                differ += 1;
            }
        }
    }
    (differ, (w * h) as usize)
}

#[test]
fn the_tracer_draws_what_the_oracle_sees_on_every_asset_scene() {
    for (name, _) in assets::SCENES {
        let scene = assets::builtin(name).unwrap();
        let (differ, n) = against_the_oracle(&scene, 96, 72);
        eprintln!("{name}: the tracer and the oracle differ on {differ} of {n} pixels");
        // Measured 2026-12-16: see the output (rays within rounding of an edge, a texel's edge).
        // Measured 2026-12-16: 0 on every scene; a ray within rounding of an edge may fall on
        // the other side in another build, so 0.1 % may differ.
        assert!(differ * 1000 <= n, "{name}: {differ} of {n} pixels differ");
    }
}

#[test]
fn the_tracer_sees_into_a_tube_through_its_open_end() {
    // A tube open at both ends on a checkered floor, seen from above at a slant: rays over the
    // rim meet the inner wall from the bore. The tracer once drew the bore as if no glass were
    // there (the core's hit missed the wall's far crossing), which this test found.
    let mut scene = assets::builtin("plate").unwrap();
    let tube = vitreous_core::f64::Cylinder::new(
        glam::DVec3::new(0.0, 0.2, 0.0),
        glam::DVec3::Y,
        1.5,
        1.0,
        Some(vitreous_core::f64::Wall {
            thickness: 0.15,
            bottom: 0.0,
        }),
        1.5,
        1.0,
    )
    .unwrap();
    scene.glass = vec![vitreous_render::Glass {
        name: "tube".into(),
        primitive: Primitive::Cylinder(tube),
    }];
    scene.camera = vitreous_render::Camera::look_at(
        glam::DVec3::new(1.2, 4.0, 2.2),
        glam::DVec3::new(0.0, 0.6, 0.0),
        glam::DVec3::Y,
        40f64.to_radians(),
    );
    let (differ, n) = against_the_oracle(&scene, 96, 72);
    eprintln!("tube: the tracer and the oracle differ on {differ} of {n} pixels");
    assert!(differ * 1000 <= n, "tube: {differ} of {n} pixels differ");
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

/// A scene made in code that the tracer cannot draw is refused with the reason, not a panic (a
/// triangle past its positions panicked in the BVH's build before `Scene::validate`).
#[test]
fn an_invalid_scene_made_in_code_is_refused_by_the_tracer() {
    let mut scene = assets::builtin("cube-graphics").unwrap();
    scene.meshes[0].indices.push([0, 1, 1 << 20]);
    let e = Tracer::new(&scene, small(32, 24))
        .err()
        .expect("refused")
        .to_string();
    assert!(e.contains("indices"), "{e}");
}

#[test]
fn options_out_of_range_are_refused_by_name() {
    let scene = assets::builtin("cube-graphics").unwrap();
    let cases: [(&str, TraceOptions); 6] = [
        (
            "width",
            TraceOptions {
                width: 0,
                ..small(8, 8)
            },
        ),
        (
            "spp",
            TraceOptions {
                spp: 0,
                ..small(8, 8)
            },
        ),
        (
            "max_depth",
            TraceOptions {
                max_depth: 0,
                ..small(8, 8)
            },
        ),
        (
            "max_depth",
            TraceOptions {
                max_depth: 5000,
                ..small(8, 8)
            },
        ),
        (
            "min_weight",
            TraceOptions {
                min_weight: f64::NAN,
                ..small(8, 8)
            },
        ),
        (
            "class_events",
            TraceOptions {
                class_events: 99,
                ..small(8, 8)
            },
        ),
    ];
    for (field, opts) in cases {
        let e = Tracer::new(&scene, opts).err().expect("refused").to_string();
        assert!(
            e.starts_with(&format!("trace options: {field} = ")),
            "{field}: {e}"
        );
    }
    assert!(Tracer::new(&scene, small(8, 8)).is_ok());
}

/// Light trapped by total reflection in a plate keeps its weight at every bounce: the tracer ends
/// paths on weight, so its default image is the one of the largest depth (a fixed depth of 10 cut
/// real light there: 3 % of the pixels over FLIP 0.1 at 256 x 256).
#[test]
fn the_default_depth_loses_no_light_of_a_plate() {
    let scene = assets::builtin("plate").unwrap();
    let at = |max_depth: usize| {
        render(
            &scene,
            TraceOptions {
                max_depth,
                ..small(96, 96)
            },
        )
        .pixels
        .iter()
        .map(|p| p.color)
        .collect::<Vec<_>>()
    };
    let deepest = at(vitreous_render::reference::MAX_DEPTH);
    let worst = |img: &[[f32; 3]]| {
        img.iter()
            .zip(&deepest)
            .flat_map(|(a, b)| (0..3).map(move |c| (a[c] - b[c]).abs()))
            .fold(0.0f32, f32::max)
    };
    let default = worst(&at(TraceOptions::default().max_depth));
    let shallow = worst(&at(10));
    // The test can fail: depth 10 loses visible light here.
    assert!(
        shallow > 0.01,
        "depth 10 differs by {shallow} only: the test no longer tells"
    );
    assert!(
        default < 1e-6,
        "the default depth differs from the deepest by {default}"
    );
}
