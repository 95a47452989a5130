//! GPU faults and what the viewer relies on: a lost device is reported and a new one opened;
//! work beyond the adapter's limits is refused with a clear error (tested with artificially low
//! limits); the presentation pass shows what the read-back shows; hiding a class removes its
//! light; the largest number of events cuts the listing. Without an adapter these tests say so
//! loudly, and fail when `CI` is set.
use vitreous_render::assets;
use vitreous_render::gpu::render::{RenderOptions, Renderer, render, render_reviving};
use vitreous_render::gpu::{Gpu, GpuError, Presenter};

mod common;
use common::gpu;

fn small(w: u32, h: u32) -> RenderOptions {
    RenderOptions {
        width: w,
        height: h,
        ..RenderOptions::default()
    }
}

#[test]
fn a_lost_device_is_reported_and_the_next_render_revives_it() {
    let Some(mut gpu) = gpu() else { return };
    let scene = assets::builtin("cube-eraser").unwrap();
    let before = render(&gpu, &scene, &small(64, 48)).unwrap();
    assert!(!gpu.revive().unwrap(), "a live device is kept");
    gpu.device.destroy();
    match render(&gpu, &scene, &small(64, 48)) {
        Err(GpuError::Lost { what, reason }) => eprintln!("lost during {what}: {reason}"),
        other => panic!("expected a lost device, got {:?}", other.map(|f| f.width)),
    }
    assert!(gpu.lost().is_some());
    // The next render recreates the device.
    let after = render_reviving(&mut gpu, &scene, &small(64, 48)).unwrap();
    assert!(gpu.lost().is_none());
    assert!(before.rgba == after.rgba, "the new device renders the same image");
    // And so does an explicit revival.
    gpu.device.destroy();
    assert!(render(&gpu, &scene, &small(64, 48)).is_err());
    assert!(gpu.revive().unwrap(), "a lost device is replaced");
    assert!(render(&gpu, &scene, &small(64, 48)).unwrap().rgba == before.rgba);
}

#[test]
fn work_beyond_the_limits_is_refused_clearly() {
    let Some(full) = gpu() else { return };
    let adapter = full.adapter().unwrap().clone();
    let scene = assets::builtin("cube-graphics").unwrap();
    // Textures at most 256 wide: a 320 x 240 image with 2 x 2 samples is 640 wide.
    let low = Gpu::with_limits(
        &adapter,
        wgpu::Limits {
            max_texture_dimension_2d: 256,
            ..adapter.limits()
        },
    )
    .unwrap();
    match render(&low, &scene, &small(320, 240)) {
        Err(e @ GpuError::Limits(_)) => {
            let m = e.to_string();
            assert!(m.contains("640 x 480") && m.contains("256"), "{m}");
        }
        other => panic!("expected a refusal, got {:?}", other.map(|f| f.width)),
    }
    // Small enough, it renders on the same device.
    if let Err(e) = render(&low, &scene, &small(96, 72)) {
        panic!("{e}");
    }
    // Storage bindings of at most 64 KiB: the virtual vertices do not fit.
    let low = Gpu::with_limits(
        &adapter,
        wgpu::Limits {
            max_storage_buffer_binding_size: 64 << 10,
            ..adapter.limits()
        },
    )
    .unwrap();
    match render(&low, &scene, &small(96, 72)) {
        Err(e @ (GpuError::Limits(_) | GpuError::Refused { .. })) => eprintln!("refused: {e}"),
        other => panic!("expected a refusal, got {:?}", other.map(|f| f.width)),
    }
    // An adapter refuses more than it has, with an error, not a panic.
    let mut more = adapter.limits();
    more.max_texture_dimension_2d = u32::MAX;
    assert!(matches!(
        Gpu::with_limits(&adapter, more),
        Err(GpuError::Device { .. })
    ));
}

#[test]
fn the_presented_frame_is_the_read_back_frame() {
    let Some(gpu) = gpu() else { return };
    let scene = assets::builtin("cube-graphics").unwrap();
    let r = Renderer::new(&gpu, &scene, &small(160, 120)).unwrap();
    r.frame(&gpu).unwrap();
    let frame = r.image(&gpu).unwrap();
    let p = Presenter::new(&gpu, &r).unwrap();
    p.run(&gpu, 0.0).unwrap();
    let shown = p.read(&gpu).unwrap();
    assert_eq!(shown.len(), frame.rgba.len());
    let worst = shown
        .iter()
        .zip(&frame.rgba)
        .map(|(a, b)| (*a as i32 - *b as i32).abs())
        .max()
        .unwrap();
    assert!(worst <= 1, "presented against read back: {worst} levels");
    // The class map alone: each pixel has the colour of a class (its centre sample's; the
    // read-back's map votes over the samples, which differs only along class edges).
    p.run(&gpu, 1.0).unwrap();
    let map = p.read(&gpu).unwrap();
    let same = map
        .chunks_exact(4)
        .zip(&frame.class_ids)
        .filter(|(px, id)| {
            let c = vitreous_render::classmap::color(**id);
            (0..3).all(|k| (px[k] as i32 - c[k] as i32).abs() <= 1)
        })
        .count();
    let share = same as f64 / frame.class_ids.len() as f64;
    assert!(share > 0.95, "class colours agree on {share}");
}

#[test]
fn hiding_a_class_removes_its_light_and_showing_it_restores_the_image() {
    let Some(gpu) = gpu() else { return };
    let scene = assets::builtin("cube-eraser").unwrap();
    let mut r = Renderer::new(&gpu, &scene, &small(96, 72)).unwrap();
    r.frame(&gpu).unwrap();
    let full = r.image(&gpu).unwrap().rgba;
    let shares = r.shares(&gpu).unwrap();
    let slots = r.slots();
    assert_eq!(shares.len(), slots.len());
    let total: f64 = shares.iter().map(|s| s.0).sum();
    assert!((total - 1.0).abs() < 1e-9, "the shares cover the image: {total}");
    // The refracted class with the most pixels.
    let s = slots
        .iter()
        .filter(|s| s.slot > 0 && s.active && s.label.contains('>'))
        .max_by(|a, b| shares[a.slot as usize].0.total_cmp(&shares[b.slot as usize].0))
        .unwrap()
        .slot;
    let layer = r
        .layers(&gpu)
        .unwrap()
        .into_iter()
        .find(|(slot, _)| slot.slot == s)
        .unwrap()
        .1;
    r.set_visible(s, false);
    assert!(!r.slots()[s as usize].visible);
    r.frame(&gpu).unwrap();
    let hidden = r.image(&gpu).unwrap().rgba;
    let mut changed = 0;
    for (k, px) in hidden.chunks_exact(4).enumerate() {
        let f = &full[4 * k..4 * k + 4];
        if px != f {
            changed += 1;
            let l = &layer[4 * k..4 * k + 3];
            assert!(
                l.iter().any(|&c| c > 0),
                "pixel {k} changed where the class has no light"
            );
        }
    }
    assert!(changed > 20, "{changed} pixels changed");
    r.set_visible(s, true);
    r.frame(&gpu).unwrap();
    assert!(r.image(&gpu).unwrap().rgba == full);
}

#[test]
fn the_largest_number_of_events_cuts_the_classes() {
    let Some(gpu) = gpu() else { return };
    let scene = assets::builtin("cube-graphics").unwrap();
    let one = Renderer::new(
        &gpu,
        &scene,
        &RenderOptions {
            max_events: 1,
            ..small(64, 48)
        },
    )
    .unwrap();
    let labels: Vec<&str> = one.classes().iter().map(|c| c.label.as_str()).collect();
    assert!(labels.iter().any(|l| l.starts_with("reflect(")), "{labels:?}");
    assert!(labels.iter().all(|l| !l.contains('>')), "{labels:?}");
    assert!(one.left_out()[0].contains("more than 1 events"));
    let deep = Renderer::new(&gpu, &scene, &small(64, 48)).unwrap();
    assert!(deep.classes().len() > one.classes().len());
    for bad in [0, 9] {
        let r = Renderer::new(
            &gpu,
            &scene,
            &RenderOptions {
                max_events: bad,
                ..small(64, 48)
            },
        );
        assert!(r.is_err(), "max_events {bad}");
    }
}

#[test]
fn options_out_of_range_are_refused_by_name_not_clamped() {
    let Some(gpu) = gpu() else { return };
    let scene = assets::builtin("cube-graphics").unwrap();
    let cases: [(&str, RenderOptions); 7] = [
        (
            "width",
            RenderOptions {
                width: 0,
                ..small(64, 48)
            },
        ),
        (
            "supersample",
            RenderOptions {
                supersample: 0,
                ..small(64, 48)
            },
        ),
        (
            "supersample",
            RenderOptions {
                supersample: 5,
                ..small(64, 48)
            },
        ),
        (
            "max_iterations",
            RenderOptions {
                max_iterations: 0,
                ..small(64, 48)
            },
        ),
        (
            "tolerance",
            RenderOptions {
                tolerance: Some(f64::NAN),
                ..small(64, 48)
            },
        ),
        (
            "max_edge",
            RenderOptions {
                max_edge: 0.0,
                ..small(64, 48)
            },
        ),
        (
            "max_events",
            RenderOptions {
                max_events: 9,
                ..small(64, 48)
            },
        ),
    ];
    for (field, opts) in cases {
        match Renderer::new(&gpu, &scene, &opts) {
            Err(e @ GpuError::Options(_)) => {
                let m = e.to_string();
                assert!(m.starts_with(&format!("render options: {field} = ")), "{m}");
            }
            Err(e) => panic!("{field}: refused for another reason: {e}"),
            Ok(_) => panic!("{field}: accepted"),
        }
    }
}
