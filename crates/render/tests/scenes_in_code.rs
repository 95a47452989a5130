//! Scenes made in code: the builder gives a scene that loads the same as its glTF, and random,
//! partly invalid scenes made from the structs are refused with an error or drawn, by the tracer
//! and the GPU renderer, never a panic.
use glam::DVec3;
use proptest::prelude::*;
use vitreous_core::f64::{Cuboid, Sphere};
use vitreous_render::gpu::render::{RenderOptions, Renderer};
use vitreous_render::reference::{TraceOptions, Tracer};
use vitreous_render::{Camera, Primitive, Scene, SceneBuilder, Texture};

mod common;

fn camera() -> Camera {
    Camera::look_at(DVec3::new(0.3, 2.0, 3.0), DVec3::ZERO, DVec3::Y, 0.7)
}

/// A checkered card under a glass cube and beside a ball.
fn builder() -> SceneBuilder {
    let mut b = Scene::builder("built in code", camera());
    let mut px = Vec::new();
    for k in 0..64u32 {
        let on = ((k % 8) + (k / 8)) % 2 == 0;
        px.extend_from_slice(&if on {
            [230, 230, 230, 255]
        } else {
            [20, 40, 160, 255]
        });
    }
    let card = b.texture_rgba8(8, 8, &px).unwrap();
    b.mesh(
        "card",
        &[
            [-1.5, -0.52, -1.5],
            [1.5, -0.52, -1.5],
            [1.5, -0.52, 1.5],
            [-1.5, -0.52, 1.5],
        ],
        &[[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]],
        &[[0, 1, 2], [0, 2, 3]],
        card,
    );
    b.glass(
        "cube",
        Primitive::Cuboid(Cuboid::axis_aligned(DVec3::new(-0.4, 0.0, 0.0), [0.5; 3], 1.5, 1.0).unwrap()),
    );
    b.glass(
        "ball",
        Primitive::Sphere(Sphere::new(DVec3::new(0.8, -0.1, 0.3), 0.35, 1.5, 1.0).unwrap()),
    );
    b.background([0.2, 0.3, 0.4]);
    b
}

#[test]
fn a_built_scene_is_the_scene_its_gltf_loads() {
    let scene = builder().medium_ior(1.33).build().unwrap();
    // The builder's medium is the glass's: one source.
    assert!(scene.glass.iter().all(|g| g.primitive.glass().n_medium() == 1.33));
    let dir = std::env::temp_dir().join(format!("vitreous-built-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let path = vitreous_render::save(&scene, &dir).unwrap();
    let back = vitreous_render::load(&path).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(back.meshes.len(), 1);
    assert_eq!(back.glass.len(), 2);
    assert_eq!(back.medium_ior, 1.33);
    assert_eq!(back.textures, scene.textures);
    assert_eq!(back.meshes[0].indices, scene.meshes[0].indices);
    let traced = |s: &Scene| {
        Tracer::new(
            s,
            TraceOptions {
                width: 24,
                height: 18,
                ..TraceOptions::default()
            },
        )
        .unwrap()
        .render()
        .rgba8()
    };
    // glTF keeps f32: the images agree to a level or two of a byte.
    let (a, b) = (traced(&scene), traced(&back));
    let worst = a.iter().zip(&b).map(|(x, y)| x.abs_diff(*y)).max().unwrap();
    assert!(worst <= 2, "the loaded scene's image differs by {worst}");
}

#[test]
fn the_builder_refuses_bad_textures_and_bad_meshes_by_name() {
    let mut b = builder();
    let e = b.texture_rgba8(3, 3, &[0; 35]).unwrap_err().to_string();
    assert!(e.contains("35 bytes for 3 x 3"), "{e}");
    assert!(b.texture_rgba8(0, 4, &[]).is_err());
    let t = b.texture(Texture::solid([9, 9, 9, 255]));
    b.mesh("short", &[[0.0; 3]; 3], &[[0.0; 2]; 2], &[[0, 1, 2]], t);
    let e = b.build().unwrap_err().to_string();
    assert!(e.contains("short") && e.contains("uvs"), "{e}");
}

/// A change that may make the scene invalid (or odd but drawable).
#[derive(Clone, Copy, Debug)]
enum Fault {
    IndexPast,
    NoUvs,
    NanPosition,
    HugePosition,
    TexturePast,
    TwoMedia,
    EmptyTexture,
    ShortTexture,
    NanCamera,
    CameraInside,
    NoFieldOfView,
    DegenerateTriangle,
    NoMeshes,
    NoGlass,
    NanFactor,
    NanUv,
    Coplanar,
    NanGlassIndex,
    NegativeGlassSize,
    FarEye,
}

const FAULTS: [Fault; 20] = [
    Fault::IndexPast,
    Fault::NoUvs,
    Fault::NanPosition,
    Fault::HugePosition,
    Fault::TexturePast,
    Fault::TwoMedia,
    Fault::EmptyTexture,
    Fault::ShortTexture,
    Fault::NanCamera,
    Fault::CameraInside,
    Fault::NoFieldOfView,
    Fault::DegenerateTriangle,
    Fault::NoMeshes,
    Fault::NoGlass,
    Fault::NanFactor,
    Fault::NanUv,
    Fault::Coplanar,
    Fault::NanGlassIndex,
    Fault::NegativeGlassSize,
    Fault::FarEye,
];

fn apply(s: &mut Scene, f: Fault) {
    let m = s.meshes.first_mut();
    match f {
        Fault::IndexPast => {
            if let Some(m) = m {
                m.indices.push([0, 1, 1 << 30]);
            }
        }
        Fault::NoUvs => {
            if let Some(m) = m {
                m.uvs.clear();
            }
        }
        Fault::NanPosition => {
            if let Some(m) = m {
                if let Some(p) = m.positions.first_mut() {
                    p.x = f64::NAN;
                }
            }
        }
        Fault::HugePosition => {
            if let Some(m) = m {
                if let Some(p) = m.positions.get_mut(1) {
                    *p = DVec3::splat(1e200);
                }
            }
        }
        Fault::TexturePast => {
            if let Some(m) = m {
                m.texture = 7;
            }
        }
        Fault::TwoMedia => s.medium_ior = 1.2,
        Fault::EmptyTexture => {
            if let Some(t) = s.textures.first_mut() {
                t.width = 0;
            }
        }
        Fault::ShortTexture => {
            if let Some(t) = s.textures.first_mut() {
                t.rgba.pop();
            }
        }
        Fault::NanCamera => s.camera.forward.y = f64::NAN,
        Fault::CameraInside => s.camera.eye = DVec3::new(-0.4, 0.0, 0.0),
        Fault::NoFieldOfView => s.camera.yfov = 0.0,
        Fault::DegenerateTriangle => {
            if let Some(m) = m {
                m.indices.push([2, 2, 2]);
            }
        }
        Fault::NoMeshes => s.meshes.clear(),
        Fault::NoGlass => s.glass.clear(),
        Fault::NanFactor => {
            if let Some(m) = m {
                m.factor[1] = f64::NAN;
            }
        }
        Fault::NanUv => {
            if let Some(m) = m {
                if let Some(uv) = m.uvs.first_mut() {
                    uv[0] = f64::NAN;
                }
            }
        }
        Fault::Coplanar => {
            if let Some(m) = m {
                m.positions.iter_mut().for_each(|p| p.y = -0.5);
            }
        }
        // The primitives' fields are public: a scene can hold one no constructor made.
        Fault::NanGlassIndex => {
            if let Some(Primitive::Sphere(b)) = s.glass.last_mut().map(|g| &mut g.primitive) {
                b.n_glass = f64::NAN;
            }
        }
        Fault::NegativeGlassSize => {
            if let Some(Primitive::Cuboid(c)) = s.glass.first_mut().map(|g| &mut g.primitive) {
                c.half[1] = -0.5;
            }
        }
        Fault::FarEye => s.camera.eye = DVec3::new(0.0, 3e38, 1e39),
    }
}

/// Every render and trace of a scene made from the structs, however wrong, returns an image or an
/// error; an error names what is wrong, and a scene `Scene::validate` accepts is drawn by both.
#[test]
fn random_scenes_made_from_the_structs_give_an_image_or_an_error() {
    let gpu = common::gpu();
    let base = builder().build().unwrap();
    // A fixed seed: the same cases on every run, so that a failure in CI is found again here
    // (`PROPTEST_CASES` runs more of them).
    let config = ProptestConfig {
        cases: std::env::var("PROPTEST_CASES")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(64),
        ..ProptestConfig::default()
    };
    let rng = proptest::test_runner::TestRng::deterministic_rng(proptest::test_runner::RngAlgorithm::ChaCha);
    let mut runner = proptest::test_runner::TestRunner::new_with_rng(config, rng);
    let (drawn, refused) = (std::cell::Cell::new(0), std::cell::Cell::new(0));
    runner
        .run(&proptest::collection::vec(0..FAULTS.len(), 0..3), |picks| {
            let mut s = base.clone();
            for &k in &picks {
                apply(&mut s, FAULTS[k]);
            }
            let valid = s.validate();
            let topts = TraceOptions {
                width: 12,
                height: 9,
                ..TraceOptions::default()
            };
            let traced = std::panic::catch_unwind(|| Tracer::new(&s, topts).map(|t| t.render()));
            let traced =
                traced.map_err(|_| TestCaseError::fail(format!("the tracer panicked on {picks:?}")))?;
            prop_assert_eq!(traced.is_ok(), valid.is_ok(), "tracer vs validate on {:?}", picks);
            if let Some(gpu) = &gpu {
                let ropts = RenderOptions {
                    width: 12,
                    height: 9,
                    ..RenderOptions::default()
                };
                let rendered = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                    Renderer::new(gpu, &s, &ropts).and_then(|r| r.frame(gpu).map(|_| ()))
                }))
                .map_err(|_| TestCaseError::fail(format!("the renderer panicked on {picks:?}")))?;
                prop_assert_eq!(
                    rendered.is_ok(),
                    valid.is_ok(),
                    "renderer vs validate on {:?}: {:?}",
                    picks,
                    rendered.err()
                );
            }
            let count = if valid.is_ok() { &drawn } else { &refused };
            count.set(count.get() + 1);
            Ok(())
        })
        .unwrap();
    let (drawn, refused) = (drawn.get(), refused.get());
    eprintln!("{drawn} scenes drawn, {refused} refused");
    assert!(
        drawn > 0 && refused > 0,
        "{drawn} drawn, {refused} refused: the cases do not reach both"
    );
}
