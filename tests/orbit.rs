//! The frame path for a moving camera, as `vitreous bench` drives it: a new view per camera on one
//! device (its pipelines compiled once and reused). Every view of an orbit is judged against the
//! tracer's image of that view (over the image and inside the glass), against the same view on a
//! fresh device (nothing cached may leak from one view into the next), and a frame after nothing
//! changed must run nothing and leave the image.
mod common;

use vitreous::bench::{orbit, target};
use vitreous::render::assets::builtin;
use vitreous::render::compare::{ClassIds, GlassMask, Rgba8, compare};
use vitreous::render::gpu::render::{RenderOptions, Renderer, render};
use vitreous::render::gpu::{Backend, Gpu, Presenter};
use vitreous::render::reference::{TraceOptions, Tracer};

/// Per scene: the most mean FLIP over the image and inside the glass, for any view of the orbit
/// (measured on lavapipe at 128 x 96, 2 x 2 samples, worst of the three views: cube-graphics
/// 0.0157 and 0.0548, cylinder-eraser 0.0241 and 0.0684 with its classes of walls and flat faces
/// drawn, 0.0410 and 0.1159 before; the bounds are about 1.25 times that).
const BOUNDS: &[(&str, f64, f64)] = &[("cube-graphics", 0.02, 0.07), ("cylinder-eraser", 0.03, 0.086)];

#[test]
fn every_view_of_an_orbit_matches_the_tracer_and_a_fresh_device() {
    let Some(gpu) = common::gpu() else { return };
    let opts = RenderOptions {
        width: 128,
        height: 96,
        ..RenderOptions::default()
    };
    for &(name, whole_bound, glass_bound) in BOUNDS {
        let scene = builtin(name).unwrap();
        let centre = target(&scene);
        for deg in [-15.0f64, 0.0, 15.0] {
            let mut view = scene.clone();
            view.camera = orbit(&scene.camera, centre, deg.to_radians());
            let r = Renderer::new(&gpu, &view, &opts).unwrap();
            let first = r.frame(&gpu).unwrap();
            assert!(
                first.work.passes >= 2 && first.work.submits == 1,
                "{name}: {first:?}"
            );
            let img = r.image(&gpu).unwrap();
            // Nothing changed: the next frame runs nothing, and the image stays.
            let again = r.frame(&gpu).unwrap();
            assert_eq!(again.work.passes, 0, "{name} at {deg}: {again:?}");
            assert_eq!(r.image(&gpu).unwrap().rgba, img.rgba, "{name} at {deg}");
            // The same view on a device of its own: the same bits.
            let fresh = Gpu::new(Backend::Auto, None).unwrap();
            let alone = render(&fresh, &view, &opts).unwrap();
            assert!(
                alone.rgba == img.rgba,
                "{name} at {deg} degrees: the view depends on the views before it"
            );
            // Against the tracer's image of the view.
            let traced = Tracer::new(
                &view,
                TraceOptions {
                    width: opts.width,
                    height: opts.height,
                    spp: 4,
                    ..TraceOptions::default()
                },
            )
            .unwrap()
            .render();
            let (w, h) = (opts.width, opts.height);
            let m = compare(Rgba8::new(&traced.rgba8(), w, h), Rgba8::new(&img.rgba, w, h)).unwrap();
            let mask = GlassMask::of(ClassIds::new(&traced.class_ids(), w, h));
            let glass = m.flip.mean_over(&mask).unwrap();
            eprintln!(
                "{name} at {deg:+} degrees: mean FLIP {:.4} over the image, {glass:.4} inside the glass; {} passes, {} draws",
                m.flip_mean, first.work.passes, first.work.draws
            );
            assert!(m.flip_mean < whole_bound, "{name} at {deg}: {}", m.flip_mean);
            assert!(glass < glass_bound, "{name} at {deg}: {glass}");
        }
    }
}

/// One renderer moved along the orbit (`set_camera`, as the bench and the viewer drive it) draws
/// each view with the same bits as a renderer made for that view; a hidden class stays hidden; a
/// camera the scene refuses leaves the last view in place; `set_scene` with an edited glass draws
/// what a new renderer of the edited scene draws.
#[test]
fn a_moved_camera_draws_what_a_new_renderer_draws() {
    let Some(gpu) = common::gpu() else { return };
    let opts = RenderOptions {
        width: 96,
        height: 72,
        ..RenderOptions::default()
    };
    for name in ["cube-graphics", "paperweight"] {
        let scene = builtin(name).unwrap();
        let centre = target(&scene);
        let mut moved = Renderer::new(&gpu, &scene, &opts).unwrap();
        moved.frame(&gpu).unwrap();
        let texture = moved.texture().clone();
        let mut presenter = Presenter::new(&gpu, &moved).unwrap();
        for deg in [10.0f64, -12.0] {
            let mut view = scene.clone();
            view.camera = orbit(&scene.camera, centre, deg.to_radians());
            moved.set_camera(&gpu, view.camera).unwrap();
            let t = moved.frame(&gpu).unwrap();
            assert!(
                t.work.passes >= 2,
                "{name} at {deg}: the moved camera drew nothing: {t:?}"
            );
            let fresh = render(&gpu, &view, &opts).unwrap();
            assert!(
                moved.image(&gpu).unwrap().rgba == fresh.rgba,
                "{name} at {deg} degrees: the moved renderer's image is not a new renderer's"
            );
            // The targets are kept; the presenter made for the first view follows (its class
            // map's palette is the new view's): it presents what a new presenter does.
            assert!(
                moved.texture() == &texture,
                "{name}: new targets for a moved camera"
            );
            presenter.follow(&gpu, &moved).unwrap();
            presenter.run(&gpu, 1.0).unwrap();
            let followed = presenter.read(&gpu).unwrap();
            let new = Presenter::new(&gpu, &moved).unwrap();
            new.run(&gpu, 1.0).unwrap();
            assert!(
                followed == new.read(&gpu).unwrap(),
                "{name} at {deg}: the followed presenter's class map is not a new presenter's"
            );
        }
        // A hidden class stays hidden in the next view.
        let hide = moved
            .slots()
            .into_iter()
            .find(|s| s.active && s.slot > 0)
            .unwrap();
        moved.set_visible(hide.slot, false);
        moved.set_camera(&gpu, scene.camera).unwrap();
        let again = moved.slots().into_iter().find(|s| s.label == hide.label).unwrap();
        assert!(
            !again.visible,
            "{name}: {} shown again after the camera moved",
            hide.label
        );
        // A refused camera: an error, and the last view stays.
        moved.frame(&gpu).unwrap();
        let before = moved.image(&gpu).unwrap().rgba;
        let mut bad = scene.camera;
        bad.yfov = 4.0;
        assert!(
            moved.set_camera(&gpu, bad).is_err(),
            "{name}: a field of view of 4 rad accepted"
        );
        let t = moved.frame(&gpu).unwrap();
        assert_eq!(t.work.passes, 0, "{name}: the refused camera left work: {t:?}");
        assert!(
            moved.image(&gpu).unwrap().rgba == before,
            "{name}: the refused camera changed the view"
        );
        // An edited glass through set_scene (every class shown): what a new renderer of the
        // edited scene draws.
        moved.set_visible(again.slot, true);
        let mut edited = scene.clone();
        edited.glass[0].primitive = match edited.glass[0].primitive {
            vitreous::render::Primitive::Cuboid(mut c) => {
                c.n_glass = 1.7;
                vitreous::render::Primitive::Cuboid(c)
            }
            vitreous::render::Primitive::Sphere(mut b) => {
                b.n_glass = 1.7;
                vitreous::render::Primitive::Sphere(b)
            }
            p => p,
        };
        moved.set_scene(&gpu, &edited).unwrap();
        moved.frame(&gpu).unwrap();
        let fresh = render(&gpu, &edited, &opts).unwrap();
        assert!(
            moved.image(&gpu).unwrap().rgba == fresh.rgba,
            "{name}: set_scene's image is not a new renderer's"
        );
        assert!(
            fresh.rgba != before,
            "{name}: the edit changed nothing, so it tests nothing"
        );
    }
}

/// An object that moves (the water tank's fish) and a camera that turns, frame after frame on one
/// renderer through `set_scene`: each frame is what a new renderer of that scene draws.
#[test]
fn a_moving_object_draws_what_a_new_renderer_draws() {
    let Some(gpu) = common::gpu() else { return };
    let opts = RenderOptions {
        width: 160,
        height: 120,
        ..RenderOptions::default()
    };
    let base = builtin("water-tank").unwrap();
    let fish = base.meshes.iter().position(|m| m.name == "fish").unwrap();
    let centre = target(&base);
    let mut renderer = Renderer::new(&gpu, &base, &opts).unwrap();
    renderer.frame(&gpu).unwrap();
    let first = renderer.image(&gpu).unwrap().rgba;
    let mut scene = base.clone();
    for step in 1..=3 {
        let offset = glam::DVec3::new(0.2 * step as f64, 0.05 * step as f64, 0.0);
        for (p, rest) in scene.meshes[fish]
            .positions
            .iter_mut()
            .zip(&base.meshes[fish].positions)
        {
            *p = *rest + offset;
        }
        scene.camera = orbit(&base.camera, centre, (3.0 * step as f64).to_radians());
        renderer.set_scene(&gpu, &scene).unwrap();
        renderer.frame(&gpu).unwrap();
        let moved = renderer.image(&gpu).unwrap().rgba;
        let fresh = render(&gpu, &scene, &opts).unwrap().rgba;
        let differ = moved.iter().zip(&fresh).filter(|(a, b)| a != b).count();
        assert!(
            differ == 0,
            "step {step}: {differ} bytes differ from a new renderer's image"
        );
        assert!(
            moved != first,
            "step {step}: the fish and the camera moved, the image did not"
        );
    }
}
