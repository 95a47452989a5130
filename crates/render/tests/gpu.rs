//! The GPU side against the core: every WGSL shader validates with naga; the compute pass's virtual
//! vertices equal the f64 core's within 1e-5 relative on the asset scenes. Without an adapter the
//! GPU tests say so loudly, and fail when `CI` is set.
use glam::DVec3;
use vitreous_core::{ClassKey, ClassOptions, SolveOptions};
use vitreous_render::gpu::solve::{StackClass, StackSolver};
use vitreous_render::gpu::{Backend, Gpu, SHADERS};
use vitreous_render::{Primitive, assets};

#[test]
fn every_shader_parses_and_validates() {
    for (name, src) in SHADERS {
        let module = naga::front::wgsl::parse_str(src)
            .unwrap_or_else(|e| panic!("{}", e.emit_to_string_with_path(src, name)));
        naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::default(),
        )
        .validate(&module)
        .unwrap_or_else(|e| panic!("{}", e.emit_to_string_with_path(src, name)));
    }
}

/// The GPU, or `None` after saying loudly why there is none (a panic when `CI` is set).
mod common;
use common::gpu;

#[test]
fn gpu_stack_solver_matches_the_core() {
    let Some(gpu) = gpu() else { return };
    let solver = StackSolver::new(&gpu);
    let opts = SolveOptions::default();
    use vitreous_oracle::Extended;
    let mut compared = 0;
    let (mut worst64, mut worst32, mut worst_miss) = (0.0f64, 0.0f64, 0.0f64);
    let (mut claimed, mut extended) = (0, 0);
    for name in [
        "cube-graphics",
        "cube-eraser",
        "cube-three-faces",
        "plate",
        "water-tank",
        "display-case",
    ] {
        let scene = assets::builtin(name).unwrap();
        let eye = scene.camera.eye;
        let Primitive::Cuboid(cube) = scene.glass[0].primitive else {
            continue;
        };
        let set = cube.classes(eye, &ClassOptions::default()).unwrap();
        // The classes the GPU solves, with their paths.
        let classes: Vec<_> = set
            .kept()
            .filter_map(|c| {
                let path = cube.path(&c.key).ok()?;
                StackClass::from_path(&path, eye).map(|s| (c.key, c.label.clone(), s))
            })
            .collect();
        assert!(!classes.is_empty(), "{name}: no parallel class");
        // Every mesh vertex, and a grid of points around the glass.
        let mut points: Vec<DVec3> = scene
            .meshes
            .iter()
            .flat_map(|m| m.positions.iter().copied())
            .collect();
        for i in 0..512 {
            let t = i as f64 / 512.0;
            points.push(cube.center + DVec3::new((t * 91.0).sin(), (t * 37.0).cos(), (t * 53.0).sin()) * 3.0);
        }
        let rel: Vec<[f32; 3]> = points.iter().map(|p| (*p - eye).as_vec3().to_array()).collect();
        let stacks: Vec<StackClass> = classes.iter().map(|c| c.2).collect();
        let out = solver.solve(&gpu, &stacks, &rel, 64).unwrap();
        let mut mismatched = 0;
        let mut total = 0;
        for (ci, (key, label, _)) in classes.iter().enumerate() {
            for (vi, p) in points.iter().enumerate() {
                let s = cube.solve(eye, *p, key, &opts);
                let g = out[ci * points.len() + vi];
                let model = cube.extended(key).unwrap();
                let steps = vitreous_oracle::convert::steps(key);
                if !s.is_solved() {
                    // A path the GPU claims where the core finds none is a failure, unless the
                    // core refuses only because the unfolded ray misses a reflecting plane's
                    // segment: the GPU solves the unfolded stack on purpose (a triangle across a
                    // region's edge keeps its shape; the per-pixel classification masks it), and
                    // must then agree with the core's solve of that stack; or unless the planes
                    // rounded to f32 (as the GPU sees them) have the path.
                    if g[3] == 0.0 {
                        let path = cube.path(key).unwrap();
                        let extension = matches!(s.status, vitreous_core::Status::NoPath(vitreous_core::NoPath::MissedInterface { event })
                            if path.events()[event as usize].interaction == vitreous_core::Interaction::Reflect);
                        if extension {
                            let u = path.unfold(*p);
                            let k = u.refractions;
                            let st = vitreous_core::f64::solve_stack(
                                eye,
                                &u.planes[..k],
                                &u.indices[..=k],
                                u.point,
                                &opts,
                            )
                            .unwrap();
                            let gd = DVec3::new(g[0] as f64, g[1] as f64, g[2] as f64).normalize();
                            let d = (gd - st.dirs[0]).length();
                            assert!(
                                d <= 1e-5,
                                "{name} {label}: the GPU's extended solve {d:e} from the core's at point {p:?}"
                            );
                            extended += 1;
                        } else {
                            let rounded =
                                vitreous_core::twin::widened(&vitreous_core::twin::path(&path, eye), eye);
                            assert!(
                                rounded.solve(eye, *p, &opts).is_solved(),
                                "{name} {label}: the GPU claims a path that neither the planes nor the planes rounded to f32 have ({:?}), at point {p:?}",
                                s.status
                            );
                            claimed += 1;
                        }
                    }
                    continue;
                }
                total += 1;
                if g[3] != 0.0 {
                    mismatched += 1;
                    continue;
                }
                let v = DVec3::new(g[0] as f64, g[1] as f64, g[2] as f64) + eye;
                // Physics: the GPU's eye ray, traced by the oracle on the class's planes, passes
                // the point within 64 f32 ulp of the path's amplification of rounding.
                let judged = |d: DVec3| {
                    model
                        .judge(&steps, eye, d, *p, vitreous_oracle::Fresnel::Off)
                        .ok()
                };
                let amplification = judged(s.direction).map_or(1.0, |j| j.amplification);
                let miss = judged((v - eye).normalize()).map_or(f64::INFINITY, |j| j.miss);
                let bound = 64.0 * f32::EPSILON as f64 * (1.0 + amplification);
                worst_miss = worst_miss.max(miss / bound);
                assert!(
                    miss <= bound,
                    "{name} {label}: the GPU's eye ray misses by {miss:e} (amplification {amplification:.1}) at point {p:?}"
                );
                let scale = (s.virtual_vertex - eye).length().max(cube.half[0]);
                let dev = (v - s.virtual_vertex).length() / scale;
                assert!(
                    dev <= 1e-5,
                    "{name} {label}: GPU V off by {dev:e} (relative) at point {p:?}"
                );
                // And the f32 core, the same arithmetic in the same coordinates.
                let p32 = vitreous_core::twin::path(&cube.path(key).unwrap(), eye);
                let s32 = p32.solve(vitreous_core::f32::Vec3::ZERO, (*p - eye).as_vec3(), &opts);
                if s32.is_solved() {
                    let d32 = (v - eye - s32.virtual_vertex.as_dvec3()).length() / scale;
                    worst32 = worst32.max(d32);
                }
                worst64 = worst64.max(dev);
                compared += 1;
            }
        }
        // The GPU solves the planes extended; it may not refuse what the core solves, but
        // within rounding of a zero-thickness layer the two may round differently.
        assert!(
            mismatched * 1000 <= total,
            "{name}: the GPU refused {mismatched} of {total} solvable points"
        );
    }
    eprintln!(
        "{compared} virtual vertices: worst relative deviation from f64 {worst64:.2e}, from the f32 core {worst32:.2e}; worst traced miss {worst_miss:.2} of its bound; {extended} extended solves past a reflecting plane's segment (as the core's), {claimed} paths claimed where the core finds none, each a path of the rounded planes"
    );
    assert!(compared > 1000, "{compared} virtual vertices compared");
    // The f32 core does the same arithmetic: a few ulps apart.
    assert!(
        worst32 <= 16.0 * f32::EPSILON as f64,
        "GPU against the f32 core: {worst32:e}"
    );
}

/// The GPU image against the tracer's (4 x 4 samples): mean FLIP over the whole image and inside
/// the glass ([`vitreous_render::compare::GlassMask`]), and the share of pixels whose class agrees.
struct Fidelity {
    whole: f64,
    inside: f64,
    agree: f64,
}

fn flip_against_reference(gpu: &Gpu, name: &str, w: u32, h: u32, tolerance: f64) -> Fidelity {
    flip_with(gpu, name, w, h, tolerance, false)
}

fn flip_with(gpu: &Gpu, name: &str, w: u32, h: u32, tolerance: f64, vertex_fresnel: bool) -> Fidelity {
    use vitreous_render::gpu::render::{RenderOptions, render};
    use vitreous_render::reference::{TraceOptions, Tracer};
    let scene = assets::builtin(name).unwrap();
    let frame = render(
        gpu,
        &scene,
        &RenderOptions {
            width: w,
            height: h,
            tolerance: Some(tolerance),
            vertex_fresnel,
            ..RenderOptions::default()
        },
    )
    .unwrap();
    let reference = Tracer::new(
        &scene,
        TraceOptions {
            width: w,
            height: h,
            spp: 4,
            ..TraceOptions::default()
        },
    )
    .unwrap()
    .render();
    use vitreous_render::compare::{ClassIds, GlassMask, Rgba8, compare};
    let m = compare(
        Rgba8::new(&reference.rgba8(), w, h),
        Rgba8::new(&frame.rgba, w, h),
    )
    .unwrap();
    let ids = reference.class_ids();
    let mask = GlassMask::of(ClassIds::new(&ids, w, h));
    let agree = ids.iter().zip(&frame.class_ids).filter(|(a, b)| a == b).count() as f64 / ids.len() as f64;
    Fidelity {
        whole: m.flip_mean,
        inside: m.flip.mean_over(&mask).unwrap_or(0.0),
        agree,
    }
}

/// Each asset scene's bounds on mean FLIP against the tracer at 256 x 256 (over the whole image,
/// inside the glass) and on the class agreement: about 1.3 times the FLIP lavapipe measured on
/// 2026-12-16 (in the comments; the test prints them), so that a regression of a third fails, and
/// the agreement 0.2 % under its measure.
const FIDELITY: &[(&str, f64, f64, f64)] = &[
    // Measured: 0.0122 0.0400 99.78 %.
    ("cube-graphics", 0.016, 0.052, 0.996),
    // 0.0092 0.0151 99.65 %.
    ("cube-eraser", 0.012, 0.020, 0.994),
    // 0.0051 0.0074 99.76 %.
    ("cube-three-faces", 0.007, 0.010, 0.996),
    // 0.0255 0.0568 99.64 % with the classes that mix walls and flat faces (2026-12-23; 0.0442
    // 0.0988 99.73 % without them).
    ("cylinder-eraser", 0.034, 0.074, 0.995),
    // 0.0289 0.0366 99.88 % against the tracer ending paths on weight (0.0228 0.0269 against its
    // old fixed depth of 10, which cut the light trapped by total reflection that the renderer's
    // 8 events cut too).
    ("plate", 0.038, 0.048, 0.997),
    // 0.0223 0.0368 99.58 %.
    ("water-tank", 0.029, 0.048, 0.994),
    // 0.0268 0.0666 99.84 %.
    ("paperweight", 0.035, 0.087, 0.996),
    // 0.0198 0.0607 99.71 % (the cube lifted off the floor; 0.0331 0.1209 99.14 % before).
    ("display-case", 0.026, 0.079, 0.995),
    // 0.0142 0.0261 99.74 % (measured 2026-12-17; 0.0150 0.0299 with the box's 32 deep classes
    // of two rays' light, not 1024 of a quarter ray's).
    ("prism", 0.019, 0.034, 0.995),
];

#[test]
fn gpu_images_match_the_reference_tracer_on_every_asset_scene() {
    let Some(gpu) = gpu() else { return };
    assert_eq!(FIDELITY.len(), assets::SCENES.len(), "a scene without bounds");
    for (name, _) in assets::SCENES {
        let f = flip_against_reference(&gpu, name, 256, 256, 0.5);
        eprintln!(
            "{name}: mean FLIP {:.4} over the image, {:.4} inside the glass, against the tracer at 4x4 spp; classes agree on {:.2}%",
            f.whole,
            f.inside,
            100.0 * f.agree
        );
        let &(_, whole, inside, agree) = FIDELITY
            .iter()
            .find(|b| b.0 == *name)
            .expect("bounds for the scene");
        assert!(f.whole <= whole, "{name}: mean FLIP {} over {whole}", f.whole);
        assert!(
            f.inside <= inside,
            "{name}: mean FLIP inside the glass {} over {inside}",
            f.inside
        );
        assert!(
            f.agree >= agree,
            "{name}: classes agree on {}, under {agree}",
            f.agree
        );
    }
}

#[test]
fn the_error_falls_as_the_tolerance_falls() {
    let Some(gpu) = gpu() else { return };
    // Where a class's map is far from projective (the card seen at grazing through the side
    // faces and the bottom); behind flat faces seen through flat faces (the eraser scenes, the
    // tank) the start mesh is already within 0.25 px and the error is the texture filter's.
    let name = "cube-graphics";
    let flips: Vec<f64> = [4.0, 2.0, 1.0, 0.5, 0.25]
        .iter()
        .map(|&t| flip_against_reference(&gpu, name, 256, 256, t).whole)
        .collect();
    eprintln!("{name}: mean FLIP at tolerances 4, 2, 1, 0.5, 0.25 px: {flips:.4?}");
    for pair in flips.windows(2) {
        // Each step no worse, up to the noise of a re-tessellation.
        assert!(pair[1] <= pair[0] * 1.02, "{name}: {flips:?}");
    }
    assert!(flips[4] < 0.9 * flips[0], "{name}: {flips:?}");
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
fn gpu_classification_matches_the_oracle() {
    use vitreous_render::gpu::classify::{GlassClassifier, PARTS, read_u32};
    let Some(gpu) = gpu() else { return };
    // The prism's five faces take the dense code table; the gem's 49 the hashed one, its codes
    // in radix 99, every kept class of its listing (two events) in a table of 4096 entries.
    for (name, fresnel) in [
        ("cube-graphics", None),
        ("cube-eraser", Some(vitreous_core::FresnelModel::Schlick)),
        ("water-tank", None),
        ("cylinder-eraser", None),
        ("cylinder-eraser", Some(vitreous_core::FresnelModel::Off)),
        ("paperweight", None),
        ("prism", None),
        ("gem", None),
    ] {
        let mut scene = if name == "gem" {
            assets::gem()
        } else {
            assets::builtin(name).unwrap()
        };
        if let Some(f) = fresnel {
            scene.fresnel = f;
        }
        let prim = scene.glass[0].primitive;
        let classifier = GlassClassifier::new(&gpu, &[prim], scene.fresnel);
        let set = prim
            .classes(
                scene.camera.eye,
                &ClassOptions {
                    inside: true,
                    ..ClassOptions::default()
                },
            )
            .unwrap();
        let mut keys: Vec<ClassKey> = set.kept().map(|c| c.key).collect();
        // And the gem's deeper classes that the renderer finds carrying light (3 and 4 events,
        // within the oracle's 4 here).
        if name == "gem" {
            keys.extend(
                vitreous_render::gpu::prepare::deep_classes(&scene, 8)
                    .iter()
                    .map(|c| c.key),
            );
        }
        let slots: Vec<_> = keys
            .iter()
            .enumerate()
            .map(|(k, key)| (*key, k as u32 + 1))
            .collect();
        let table: Vec<_> = slots.iter().map(|(k, s)| (0, *k, *s)).collect();
        let background = slots.len() as u32 + 1;
        let (w, h) = (96u32, 72u32);
        let (buf, _) = classifier
            .run(&gpu, &[prim], &scene.camera, w, h, &table, background, 1e-4)
            .unwrap();
        let parts = read_u32(&gpu, &buf).unwrap();
        let glass = oracle_of(&prim);
        let fresnel = vitreous_oracle::convert::fresnel(scene.fresnel);
        let mut differ = 0;
        for j in 0..h {
            for i in 0..w {
                let d = scene.camera.ray(i as f64 + 0.5, j as f64 + 0.5, w, h);
                let b = vitreous_oracle::branches(&glass, scene.camera.eye, d, 4, 1e-4, fresnel);
                let mut cpu = vec![0f64; background as usize + 1];
                let mut total = 0.0;
                for br in &b {
                    let key = vitreous_oracle::convert::key(&br.steps).unwrap();
                    let s = if key.is_empty() {
                        0
                    } else {
                        slots.iter().find(|x| x.0 == key).map_or(background, |x| x.1)
                    };
                    cpu[s as usize] += br.weight;
                    total += br.weight;
                }
                cpu[background as usize] += (1.0 - total).max(0.0);
                // The pixel keeps its seven heaviest classes, the rest goes to the background:
                // pack the core's weights the same way.
                let mut cpu_packed = vec![0f64; background as usize + 1];
                for e in vitreous_render::gpu::prepare::pack(&cpu, background as usize) {
                    if e != u32::MAX {
                        cpu_packed[(e >> 16) as usize] += (e & 0xffff) as f64 / 65535.0;
                    }
                }
                let cpu = cpu_packed;
                let mut gpu_w = vec![0f64; background as usize + 1];
                for k in 0..PARTS {
                    let e = parts[((j * w + i) as usize) * PARTS + k];
                    if e != u32::MAX {
                        gpu_w[(e >> 16) as usize] += (e & 0xffff) as f64 / 65535.0;
                    }
                }
                let worst = cpu
                    .iter()
                    .zip(&gpu_w)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                if worst > 2e-3 {
                    differ += 1;
                }
            }
        }
        eprintln!(
            "{name} ({}): GPU and oracle classification differ on {differ} of {} pixels",
            classifier.variant(),
            w * h
        );
        // Measured 2026-12-16 on lavapipe: 0 on every scene (a pixel whose ray passes within f32
        // rounding of an edge may differ).
        assert!(
            differ * 1000 <= (w * h) as usize,
            "{name}: {differ} pixels differ"
        );
    }
}

#[test]
fn compute_and_vertex_modes_give_the_same_image() {
    use vitreous_render::gpu::render::{Mode, RenderOptions, render};
    let Some(gpu) = gpu() else { return };
    for name in ["cube-graphics", "cube-eraser", "water-tank"] {
        let scene = assets::builtin(name).unwrap();
        let opts = |mode| RenderOptions {
            width: 96,
            height: 72,
            mode,
            ..RenderOptions::default()
        };
        let a = render(&gpu, &scene, &opts(Mode::Compute)).unwrap();
        let b = render(&gpu, &scene, &opts(Mode::Vertex)).unwrap();
        let differ = a
            .rgba
            .chunks(4)
            .zip(b.rgba.chunks(4))
            .filter(|(x, y)| x != y)
            .count();
        let worst = a
            .rgba
            .iter()
            .zip(&b.rgba)
            .map(|(x, y)| (*x as i32 - *y as i32).abs())
            .max()
            .unwrap();
        let mean = a
            .rgba
            .iter()
            .zip(&b.rgba)
            .map(|(x, y)| (*x as f64 - *y as f64).abs())
            .sum::<f64>()
            / a.rgba.len() as f64;
        eprintln!(
            "{name}: compute and vertex modes differ on {differ} of {} pixels, by up to {worst} (mean {mean:.4} levels)",
            96 * 72
        );
        // The compute mode draws the core's f64 answers (the adaptive tessellation's), the vertex
        // mode the shader's f32 Newton: a vertex within f32 rounding of where its class's image
        // ends may be solved in one and not the other, and the triangles there drawn or not.
        // Measured 2026-12-17 on lavapipe: 0, 5 and 7 pixels, up to 20 levels, a mean of at most
        // 0.0033 levels.
        assert!(
            differ * 500 <= 96 * 72 && mean <= 0.05,
            "{name}: {differ} pixels differ by up to {worst}, a mean of {mean} levels"
        );
    }
}

#[test]
fn gpu_layers_sum_to_the_image() {
    use vitreous_render::gpu::render::{RenderOptions, Renderer};
    use vitreous_render::srgb_to_linear;
    let Some(gpu) = gpu() else { return };
    let scene = assets::builtin("cube-eraser").unwrap();
    let r = Renderer::new(
        &gpu,
        &scene,
        &RenderOptions {
            width: 80,
            height: 60,
            ..RenderOptions::default()
        },
    )
    .unwrap();
    r.frame(&gpu).unwrap();
    let combined = r.image(&gpu).unwrap().rgba;
    let layers = r.layers(&gpu).unwrap();
    assert!(layers.len() >= 5, "{} layers", layers.len());
    // One layer per drawn slot, each under its own label (classes beyond the listing share an id).
    let mut labels: Vec<&str> = layers.iter().map(|(s, _)| s.label.as_str()).collect();
    labels.sort();
    labels.dedup();
    assert_eq!(labels.len(), layers.len(), "layers share a label");
    let (mut worst, mut sum_err) = (0.0f64, 0.0f64);
    for k in 0..combined.len() {
        if k % 4 == 3 {
            continue;
        }
        let sum: f64 = layers.iter().map(|(_, l)| srgb_to_linear(l[k])).sum();
        let e = (sum - srgb_to_linear(combined[k])).abs();
        worst = worst.max(e);
        sum_err += e;
    }
    let mean = sum_err / (combined.len() as f64 * 0.75);
    // Each layer is rounded to 8 bits on its own.
    assert!(
        worst <= 0.03 && mean <= 0.003,
        "layers against the image: worst {worst}, mean {mean}"
    );
}

#[test]
fn gl_and_vulkan_give_the_same_image() {
    use vitreous_render::gpu::render::{RenderOptions, render};
    let open = |b| match Gpu::new(b, None) {
        Ok(g) => Some(g),
        Err(e) if std::env::var_os("CI").is_some() => panic!("CI is set and there is no {b:?} adapter: {e}"),
        Err(e) => {
            eprintln!("\n*** SKIPPED: no {b:?} adapter: {e} ***\n");
            None
        }
    };
    let (Some(vk), Some(gl)) = (open(Backend::Vulkan), open(Backend::Gl)) else {
        return;
    };
    let scene = assets::builtin("cube-eraser").unwrap();
    let opts = RenderOptions {
        width: 96,
        height: 72,
        ..RenderOptions::default()
    };
    let (a, b) = (
        render(&vk, &scene, &opts).unwrap(),
        render(&gl, &scene, &opts).unwrap(),
    );
    let m = vitreous_render::compare::compare(
        vitreous_render::compare::Rgba8::new(&a.rgba, 96, 72),
        vitreous_render::compare::Rgba8::new(&b.rgba, 96, 72),
    )
    .unwrap();
    let off = a
        .rgba
        .chunks(4)
        .zip(b.rgba.chunks(4))
        .filter(|(x, y)| x.iter().zip(y.iter()).any(|(p, q)| p.abs_diff(*q) > 2))
        .count();
    eprintln!(
        "{} against {}: mean FLIP {:.5}, {off} pixels differ by more than 2 levels",
        vk.describe(),
        gl.describe(),
        m.flip_mean
    );
    // The two rasterisers may round a few edge pixels differently; and without FLOAT32_BLENDABLE
    // (wgpu's GL backend) the image is kept in half floats where Vulkan keeps it in f32: a
    // rounding of about a level, over the whole image.
    let same_sum = vk.device.features().contains(wgpu::Features::FLOAT32_BLENDABLE)
        == gl.device.features().contains(wgpu::Features::FLOAT32_BLENDABLE);
    let bar = if same_sum { 0.002 } else { 0.01 };
    assert!(
        m.flip_mean <= bar && off * 100 <= 96 * 72,
        "Vulkan and GL: FLIP {}, {off} pixels",
        m.flip_mean
    );
}

#[test]
fn only_the_classes_some_ray_takes_get_a_slot() {
    use std::collections::HashSet;
    use vitreous_render::gpu::prepare;
    let Some(gpu) = gpu() else { return };
    let mut total = (0, 0);
    for name in ["cube-graphics", "water-tank", "paperweight"] {
        let scene = assets::builtin(name).unwrap();
        let kept = prepare::kept_classes(&scene, 8).unwrap();
        let listed = kept.len();
        let (w, h) = (96u32, 72u32);
        let prims: Vec<_> = scene.glass.iter().map(|g| g.primitive).collect();
        let classifier = vitreous_render::gpu::classify::GlassClassifier::new(&gpu, &prims, scene.fresnel);
        let (_, slots) = prepare::classify_pixels(&gpu, Some(&classifier), &scene, kept, w, h).unwrap();
        // The core's classifier on the same rays: the classes taken with weight, and the inside
        // classes on their way.
        let glass = oracle_of(&scene.glass[0].primitive);
        // As deep as the deepest class kept (classes beyond the listing, found by a grid of rays).
        let depth = slots.kept.iter().map(|c| c.key.len()).max().unwrap_or(4).max(4);
        let fresnel = vitreous_oracle::convert::fresnel(scene.fresnel);
        let inside: HashSet<_> = slots.kept.iter().filter(|c| c.inside).map(|c| c.key).collect();
        let listed_keys: HashSet<_> = slots.kept.iter().map(|c| c.key).collect();
        let mut expected = HashSet::new();
        for j in 0..h {
            for i in 0..w {
                let d = scene.camera.ray(i as f64 + 0.5, j as f64 + 0.5, w, h);
                for br in vitreous_oracle::branches(
                    &glass,
                    scene.camera.eye,
                    d,
                    depth,
                    prepare::MIN_WEIGHT,
                    fresnel,
                ) {
                    let key = vitreous_oracle::convert::key(&br.steps).unwrap();
                    // A weight the packing rounds to zero takes no slot.
                    if key.is_empty() || !listed_keys.contains(&key) || br.weight < 0.5 / 65535.0 {
                        continue;
                    }
                    expected.insert(key);
                    let mut k = key.parent();
                    while !k.is_empty() {
                        if inside.contains(&k) {
                            expected.insert(k);
                        }
                        k = k.parent();
                    }
                }
            }
        }
        let got: HashSet<_> = slots
            .kept
            .iter()
            .filter(|c| c.slot.is_some())
            .map(|c| c.key)
            .collect();
        eprintln!("{name}: {listed} classes listed, {} with a slot", got.len());
        // The GPU classifies in f32: a class at the edge of a pixel's reach may differ.
        let differ = got.symmetric_difference(&expected).count();
        assert!(differ <= 1, "{name}: {differ} classes differ");
        total.0 += listed;
        total.1 += got.len();
    }
    // The boxes' listings keep classes no ray of these views takes (the ball's is tight).
    assert!(total.1 < total.0, "every listed class got a slot: {total:?}");
}

#[test]
fn fresnel_weights_per_vertex_against_per_pixel() {
    let Some(gpu) = gpu() else { return };
    // The per-vertex image's bound per scene: about 1.3 times lavapipe's measure of 2026-12-16
    // (the plate's per-vertex weights are far off: the extended solve's weight stands in near its
    // classes' edges, over its many thin total-reflection strips).
    for (name, bound) in [
        ("cube-graphics", 0.022),
        ("cube-eraser", 0.014),
        ("water-tank", 0.032),
        ("plate", 0.105),
    ] {
        let pixel = flip_with(&gpu, name, 192, 192, 0.5, false);
        let vertex = flip_with(&gpu, name, 192, 192, 0.5, true);
        eprintln!(
            "{name}: mean FLIP against the tracer with Fresnel weights per pixel {:.4}, per vertex {:.4} (inside the glass {:.4}, {:.4}; classes agree on {:.2}%)",
            pixel.whole,
            vertex.whole,
            pixel.inside,
            vertex.inside,
            100.0 * vertex.agree
        );
        // Per pixel is exact for every sample's ray; per vertex interpolates the solver's weight,
        // which near a class's edges (where the extended solve is not physical) is a stand-in.
        assert!(
            pixel.whole <= vertex.whole * 1.02,
            "{name}: per pixel {}, per vertex {}",
            pixel.whole,
            vertex.whole
        );
        assert!(
            vertex.whole <= bound,
            "{name}: per vertex {} over {bound}",
            vertex.whole
        );
    }
}

#[test]
fn wgpu_errors_are_returned_not_raised() {
    use vitreous_render::gpu::GpuError;
    use vitreous_render::gpu::render::{RenderOptions, render};
    let Some(gpu) = gpu() else { return };
    let scene = assets::builtin("cube-eraser").unwrap();
    let opts = RenderOptions {
        width: 64,
        height: 48,
        ..RenderOptions::default()
    };
    let before = render(&gpu, &scene, &opts).unwrap();
    // A buffer wgpu must refuse (mapped for reading and bound as storage).
    let r = gpu.checked("a buffer of forbidden usage", || {
        let _ = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("forbidden"),
            size: 16,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::STORAGE,
            mapped_at_creation: false,
        });
        Ok(())
    });
    match r {
        Err(GpuError::Refused { what, message }) => {
            eprintln!("refused {what}: {message}");
            assert!(what.contains("forbidden usage"));
        }
        other => panic!("expected a refusal, got {other:?}"),
    }
    // The device goes on working: the same image as before the refusal, bit for bit.
    let after = render(&gpu, &scene, &opts).unwrap();
    assert!(
        after.rgba == before.rgba,
        "the image changed after a refused call"
    );
    assert_eq!(after.class_ids, before.class_ids);
}

#[test]
fn gpu_shooting_solver_matches_the_core_from_a_moved_start() {
    use vitreous_core::f64::Vec3;
    use vitreous_render::gpu::classify::read_u32;
    use vitreous_render::gpu::prepare;
    use vitreous_render::gpu::solve::{ShootClass, ShootSolver};
    use wgpu::util::DeviceExt;
    let Some(gpu) = gpu() else { return };
    let opts = SolveOptions::default();
    use vitreous_oracle::Extended;
    let (mut worst, mut worst_miss) = (0.0f64, 0.0f64);
    for (name, min_valid, min_share) in [
        ("cylinder-eraser", 60, 0.9),
        ("paperweight", 230, 0.95),
        ("display-case", 190, 0.75),
    ] {
        let scene = assets::builtin(name).unwrap();
        let eye = scene.camera.eye;
        let prims: Vec<Primitive> = scene.glass.iter().map(|g| g.primitive).collect();
        // The classes the shooting solver takes: those some pixel's ray takes (they get a slot)
        // that are not parallel stacks.
        let classifier = vitreous_render::gpu::classify::GlassClassifier::new(&gpu, &prims, scene.fresnel);
        let listed = prepare::kept_classes(&scene, 8).unwrap();
        let (_, slots) = prepare::classify_pixels(&gpu, Some(&classifier), &scene, listed, 128, 96).unwrap();
        let kept: Vec<_> = slots
            .kept
            .into_iter()
            .filter(|c| c.slot.is_some() && prepare::stack_path(&scene, c).is_none() && c.key.len() <= 8)
            .collect();
        // Points spread over the meshes' triangles.
        let mut points: Vec<Vec3> = Vec::new();
        for m in &scene.meshes {
            for t in &m.indices {
                let [a, b, c] = t.map(|i| m.positions[i as usize]);
                for (u, v) in [(0.2, 0.2), (0.6, 0.2), (0.2, 0.6), (0.33, 0.33), (0.1, 0.8)] {
                    points.push(a + u * (b - a) + v * (c - a));
                }
            }
        }
        let nv = points.len();
        // The core's answers, and starts moved off them by up to 7e-5 rad (a camera that moved a
        // little since the last frame).
        let mut answers = Vec::new();
        let mut starts: Vec<[f32; 4]> = Vec::new();
        for (k, c) in kept.iter().enumerate() {
            for (i, p) in points.iter().enumerate() {
                let s = match prims[c.prim] {
                    Primitive::Cuboid(b) => b.solve(eye, *p, &c.key, &opts),
                    Primitive::Cylinder(b) => b.solve(eye, *p, &c.key, &opts),
                    Primitive::Sphere(b) => b.solve(eye, *p, &c.key, &opts),
                    Primitive::Polyhedron(b) => b.solve(eye, *p, &c.key, &opts),
                };
                let ok = s.is_solved() && s.images <= 1 && prepare::on_side(&scene, c, *p);
                answers.push(ok.then_some(s.virtual_vertex));
                let jitter =
                    Vec3::new(((i * 7 + k) % 5) as f64 - 2.0, ((i * 3) % 5) as f64 - 2.0, 1.0) * 2e-5;
                let d = (s.direction + jitter).normalize() * (s.virtual_vertex - eye).length();
                starts.push([d.x as f32, d.y as f32, d.z as f32, if ok { 0.0 } else { 1.0 }]);
            }
        }
        let classes: Vec<u32> = kept
            .iter()
            .enumerate()
            .flat_map(|(k, c)| ShootClass::new(k as u32, c.prim, &c.key).unwrap().0)
            .collect();
        let dev = &gpu.device;
        let init = |label: &str, contents: &[u8], usage| {
            dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents,
                usage,
            })
        };
        let storage = wgpu::BufferUsages::STORAGE;
        let pts: Vec<[f32; 4]> = points
            .iter()
            .map(|p| {
                let r = (*p - eye).as_vec3();
                [r.x, r.y, r.z, 0.0]
            })
            .collect();
        let prim_data = vitreous_render::gpu::classify::PrimsU::new(&prims, eye).expect("fits the GPU");
        let pb = init("points", bytemuck::cast_slice(&pts), storage);
        let cb = init("classes", bytemuck::cast_slice(&classes), storage);
        let ob = init(
            "out",
            bytemuck::cast_slice(&starts),
            storage | wgpu::BufferUsages::COPY_SRC,
        );
        let uniform = wgpu::BufferUsages::UNIFORM;
        let prb = init("prims", bytemuck::cast_slice(&prim_data.prims), uniform);
        let ppb = init("planes", bytemuck::cast_slice(&prim_data.planes), uniform);
        let solver = ShootSolver::new(&gpu, &prims);
        let mut enc = dev.create_command_encoder(&Default::default());
        solver.encode(
            &gpu,
            &mut enc,
            nv as u32,
            kept.len() as u32,
            8,
            &pb,
            &cb,
            &ob,
            &prb,
            &ppb,
            None,
        );
        gpu.queue.submit([enc.finish()]);
        let out: Vec<f32> = read_u32(&gpu, &ob)
            .unwrap()
            .into_iter()
            .map(f32::from_bits)
            .collect();
        let (mut n, mut moved, mut off_path, mut unconverged) = (0, 0, 0, 0);
        // A cylinder's classes of walls and flat faces apart: the core answers them on every
        // surface extended, the GPU follows the finite glass.
        let mixed = |j: usize| {
            let c = &kept[j / nv];
            matches!(prims[c.prim], Primitive::Cylinder(_)) && vitreous_core::f64::cylinder::is_mixed(&c.key)
        };
        let (mut n_mixed, mut valid_mixed) = (0, 0);
        let valid = answers.iter().flatten().count();
        for (j, a) in answers.iter().enumerate() {
            let Some(v) = a else { continue };
            valid_mixed += usize::from(mixed(j));
            let (c, p) = (&kept[j / nv], points[j % nv]);
            let g = Vec3::new(out[4 * j] as f64, out[4 * j + 1] as f64, out[4 * j + 2] as f64);
            let s = Vec3::new(starts[j][0] as f64, starts[j][1] as f64, starts[j][2] as f64);
            let scale = (*v - eye).length();
            let dev = (g + eye - *v).length() / scale;
            if (s + eye - *v).length() / scale > 1e-4 {
                moved += 1;
            }
            let status = out[4 * j + 3];
            off_path += usize::from(status == -5.0);
            unconverged += usize::from(status == -7.0);
            // Converged where the miss fell under the f32 bound; where it did not, the start stays.
            if status == 0.0 {
                assert!(dev <= 1e-5, "{name}: {} from the core", dev);
                // Physics: its eye ray, traced by the oracle where the solver answers the class
                // (the finite ball, a cylinder's walls, a box's planes), passes the point.
                let model = match prims[c.prim] {
                    Primitive::Cuboid(b) => b.extended(&c.key),
                    Primitive::Cylinder(b) => b.extended(&c.key),
                    Primitive::Sphere(b) => b.extended(&c.key),
                    Primitive::Polyhedron(b) => b.extended(&c.key),
                }
                .unwrap();
                let steps = vitreous_oracle::convert::steps(&c.key);
                let judged = |d: Vec3| model.judge(&steps, eye, d, p, vitreous_oracle::Fresnel::Off).ok();
                let amplification = judged((*v - eye).normalize()).map_or(1.0, |j| j.amplification);
                let miss = judged(g.normalize()).map_or(f64::INFINITY, |j| j.miss);
                let bound = 64.0 * f32::EPSILON as f64 * (1.0 + amplification);
                worst_miss = worst_miss.max(miss / bound);
                assert!(
                    miss <= bound,
                    "{name} {}: the GPU's eye ray misses by {miss:e} (amplification {amplification:.1})",
                    c.key.len()
                );
                worst = worst.max(dev);
                n += 1;
                n_mixed += usize::from(mixed(j));
            }
        }
        eprintln!(
            "{name}: {n} of {valid} virtual vertices solved from moved starts ({moved} off by > 1e-4; {off_path} starts off the path in f32, {unconverged} not converged: the start stays), worst relative deviation from f64 {worst:.2e}, worst traced miss {worst_miss:.2} of its bound"
        );
        // Each scene's share solved, not kept, at its measure of 2026-12-16 on lavapipe (a
        // mirror's virtual image behind its plane, and a convex mirror's reflection whose f32 miss
        // cannot fall under the bound, keep theirs): cylinder-eraser 67 of 70, paperweight 256 of
        // 257, display-case 170 of 216 (44 starts off the path in f32). The drinking glass's
        // classes of walls and flat faces, measured 2026-12-23: 54 of 68 (the rest are answers on
        // the extended surfaces, where the finite glass's path misses a face and the start stays).
        let (n_other, valid_other) = (n - n_mixed, valid - valid_mixed);
        eprintln!(
            "{name}: {n_mixed} of {valid_mixed} of the mixed classes, {n_other} of {valid_other} of the others"
        );
        assert!(
            valid_other >= min_valid,
            "{name}: only {valid_other} answers to start from"
        );
        assert!(
            n_other as f64 >= min_share * valid_other as f64,
            "{name}: {n_other} of {valid_other} solved"
        );
        if name == "cylinder-eraser" {
            assert!(
                valid_mixed >= 50,
                "{name}: only {valid_mixed} answers of mixed classes"
            );
            assert!(
                n_mixed as f64 >= 0.75 * valid_mixed as f64,
                "{name}: {n_mixed} of {valid_mixed} of the mixed classes solved"
            );
        }
    }
}

#[test]
fn the_same_scene_renders_the_same_bits() {
    use vitreous_render::gpu::render::{RenderOptions, render};
    let Some(gpu) = gpu() else { return };
    for name in ["cube-graphics", "water-tank", "display-case"] {
        let scene = assets::builtin(name).unwrap();
        let opts = RenderOptions {
            width: 96,
            height: 72,
            ..RenderOptions::default()
        };
        let (a, b) = (
            render(&gpu, &scene, &opts).unwrap(),
            render(&gpu, &scene, &opts).unwrap(),
        );
        assert!(a.rgba == b.rgba, "{name}: two renders differ");
        assert_eq!(a.class_ids, b.class_ids, "{name}: two class maps differ");
        assert_eq!(a.tessellated_triangles, b.tessellated_triangles);
        // The preparation runs on rayon's threads: one thread gives the same bits.
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap()
            .install(|| render(&gpu, &scene, &opts).unwrap());
        assert!(one.rgba == a.rgba, "{name}: one thread renders other bits");
        assert_eq!(
            one.class_ids, a.class_ids,
            "{name}: one thread classifies otherwise"
        );
    }
}

/// A scene made in code that the renderer cannot draw is refused with the reason, not a panic
/// (these panicked in the tessellation and the texture upload before `Scene::validate`).
#[test]
fn an_invalid_scene_made_in_code_is_refused_not_a_panic() {
    use vitreous_render::gpu::render::{RenderOptions, Renderer};
    let Some(gpu) = gpu() else { return };
    let opts = RenderOptions {
        width: 64,
        height: 48,
        ..RenderOptions::default()
    };
    let base = assets::builtin("cube-graphics").unwrap();
    let mut no_texture = base.clone();
    no_texture.meshes[0].texture = 9;
    let mut no_uvs = base.clone();
    no_uvs.meshes[0].uvs.clear();
    let mut two_media = base.clone();
    two_media.medium_ior = 1.33;
    for (what, scene) in [
        ("texture", no_texture),
        ("uvs", no_uvs),
        ("medium_ior", two_media),
    ] {
        let e = Renderer::new(&gpu, &scene, &opts).err().expect(what).to_string();
        eprintln!("{what}: {e}");
        assert!(e.contains(what), "{what}: {e}");
    }
}

#[test]
fn a_frame_timed_by_stage_draws_what_a_frame_draws() {
    // `vitreous render --repeat` and the report time every stage again (`invalidate`, then
    // `frame_by_stage`): their image must be the frame's, in either mode.
    use vitreous_render::gpu::render::{Mode, RenderOptions, Renderer};
    let Some(gpu) = gpu() else { return };
    for name in ["cube-graphics", "water-tank"] {
        let scene = assets::builtin(name).unwrap();
        for mode in [Mode::Compute, Mode::Vertex] {
            let r = Renderer::new(
                &gpu,
                &scene,
                &RenderOptions {
                    width: 96,
                    height: 72,
                    mode,
                    ..RenderOptions::default()
                },
            )
            .unwrap();
            r.frame(&gpu).unwrap();
            let first = r.image(&gpu).unwrap().rgba;
            r.invalidate();
            r.frame_by_stage(&gpu).unwrap();
            assert!(
                r.image(&gpu).unwrap().rgba == first,
                "{name} in {mode:?}: the frame timed by stage drew another image"
            );
        }
    }
}

/// An object moved under the same camera and glass keeps the view's classification (no pixel is
/// classified again) and draws what a renderer made for the moved scene draws, bit for bit; a
/// moved camera or an edited glass classifies again.
#[test]
fn moving_an_object_keeps_the_classification_and_draws_what_a_new_view_draws() {
    use vitreous_render::gpu::render::{RenderOptions, Renderer};
    let Some(gpu) = gpu() else { return };
    let opts = RenderOptions {
        width: 96,
        height: 72,
        ..RenderOptions::default()
    };
    let stages = |r: &Renderer| -> Vec<&'static str> { r.prepare_stages().iter().map(|l| l.stage).collect() };
    for name in ["cube-graphics", "paperweight"] {
        let scene = assets::builtin(name).unwrap();
        let mut moved = scene.clone();
        let last = moved.meshes.len() - 1;
        for p in &mut moved.meshes[last].positions {
            *p += DVec3::new(0.03, 0.02, 0.0);
        }
        let mut r = Renderer::new(&gpu, &scene, &opts).unwrap();
        r.frame(&gpu).unwrap();
        let before = r.image(&gpu).unwrap();
        r.set_scene(&gpu, &moved).unwrap();
        let s = stages(&r);
        assert!(
            s.contains(&"classification kept") && !s.contains(&"pixel classification"),
            "{name}: {s:?}"
        );
        r.frame(&gpu).unwrap();
        let kept = r.image(&gpu).unwrap();
        let fresh = Renderer::new(&gpu, &moved, &opts).unwrap();
        fresh.frame(&gpu).unwrap();
        let fresh = fresh.image(&gpu).unwrap();
        assert!(
            kept.rgba == fresh.rgba,
            "{name}: the kept classification draws other bits"
        );
        assert_eq!(kept.class_ids, fresh.class_ids, "{name}");
        assert!(kept.rgba != before.rgba, "{name}: the move shows");
        // A moved camera, and an edited glass, classify again.
        let mut cam = moved.camera;
        cam.eye += 0.01 * cam.up;
        r.set_camera(&gpu, cam).unwrap();
        assert!(stages(&r).contains(&"pixel classification"), "{name}");
        let mut edited = moved.clone();
        edited.camera = cam;
        edited.glass[0].name.push('2');
        r.set_scene(&gpu, &edited).unwrap();
        assert!(stages(&r).contains(&"pixel classification"), "{name}");
    }
}

/// The deep classes a grid of rays finds on the GPU (f32, in the renderer's view) are the ones
/// the CPU's exact f64 classification of the same grid finds: on every single-primitive asset
/// scene with a box, a polyhedron or a cylinder (its classes of walls and flat faces), the same classes, at most one swapped at the light
/// threshold; and the scene's listing and deep classes together are what `kept_classes` keeps.
#[test]
fn deep_classes_found_on_the_gpu_are_the_cpu_s() {
    use vitreous_render::gpu::classify::GlassClassifier;
    use vitreous_render::gpu::prepare;
    let Some(gpu) = gpu() else { return };
    let mut compared = 0;
    let scenes = assets::SCENES
        .iter()
        .map(|s| assets::builtin(s.0).unwrap())
        .chain([assets::gem()]);
    for scene in scenes {
        let name = scene.name.as_str();
        let prims: Vec<Primitive> = scene.glass.iter().map(|g| g.primitive).collect();
        if prims.len() != 1 || prepare::DeepSearch::of(&prims[0], 8).is_none() {
            continue;
        }
        let d = GlassClassifier::discoverer(&gpu, &prims, scene.fresnel);
        let on_gpu = prepare::deep_classes_on_gpu(&gpu, &d, &scene, 8).unwrap();
        let on_cpu = prepare::deep_classes(&scene, 8);
        assert!(!on_cpu.is_empty(), "{name}: no deep class to compare");
        let keys = |v: &[prepare::KeptClass]| -> std::collections::BTreeSet<ClassKey> {
            v.iter().map(|c| c.key).collect()
        };
        let (g, c) = (keys(&on_gpu), keys(&on_cpu));
        let only_gpu = g.difference(&c).count();
        let only_cpu = c.difference(&g).count();
        eprintln!(
            "{name}: {} deep classes on the CPU, {} on the GPU, {only_cpu} only on the CPU, {only_gpu} only on the GPU",
            c.len(),
            g.len()
        );
        assert!(only_gpu <= 1 && only_cpu <= 1, "{name}: CPU {c:?}\nGPU {g:?}");
        let listed = prepare::listed_classes(&scene, 8).unwrap();
        let kept = prepare::kept_classes(&scene, 8).unwrap();
        assert_eq!(kept.len(), listed.len() + on_cpu.len(), "{name}");
        compared += 1;
    }
    assert!(compared >= 4, "{compared} scenes compared");
}
