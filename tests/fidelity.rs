//! `vitreous fidelity` and the light the renderer leaves out. The left-out share is the renderer's
//! own classification (on the GPU, its cut paths sent to the background); it is checked here
//! against the reference tracer's layers (with the classes cut to `max_events`, the light it leaves
//! out must be the light the tracer finds on longer paths) and against the core's exact
//! classification (it holds the light cut at the classifier's event limit).
use std::process::Command;

use vitreous::render::assets;
use vitreous::render::gpu::render::RenderOptions;
use vitreous::render::gpu::undrawn::undrawn_light;
use vitreous::render::reference::{DIRECT, OTHER, TraceOptions, Tracer};

mod common;
use common::gpu;

/// The events of a traced class from its label (`top>tir(left)>bottom`: 3, `reflect(top)`: 1);
/// `None` for paths beyond the listing.
fn events(id: u32, label: &str) -> Option<usize> {
    match id {
        DIRECT => Some(0),
        OTHER => None,
        _ => Some(label.matches('>').count() + 1),
    }
}

/// The renderer's defaults at `w x h`, one sample a pixel, classes of up to `max_events`.
fn one_sample(w: u32, h: u32, max_events: usize) -> RenderOptions {
    RenderOptions {
        width: w,
        height: h,
        supersample: 1,
        max_events,
        ..RenderOptions::default()
    }
}

#[test]
fn the_light_left_out_is_the_tracers_light_of_longer_paths() {
    let Some(gpu) = gpu() else { return };
    let (w, h) = (96, 96);
    for (name, max_events) in [("cube-graphics", 2), ("cube-eraser", 1), ("cube-three-faces", 3)] {
        let scene = assets::builtin(name).unwrap();
        let left = undrawn_light(&gpu, &scene, &one_sample(w, h, max_events)).unwrap();
        let traced = Tracer::new(
            &scene,
            TraceOptions {
                width: w,
                height: h,
                ..TraceOptions::default()
            },
        )
        .unwrap()
        .render();
        let (mut ours, mut theirs, mut n) = (0.0f64, 0.0f64, 0usize);
        for (p, l) in traced.pixels.iter().zip(&left) {
            if p.class == DIRECT {
                continue;
            }
            let longer: f32 = p
                .parts
                .iter()
                .filter(|q| events(q.0, &traced.label(q.0)).is_none_or(|e| e > max_events))
                .map(|q| q.2)
                .sum();
            ours += *l as f64;
            theirs += longer as f64;
            n += 1;
        }
        let (ours, theirs) = (ours / n as f64, theirs / n as f64);
        eprintln!("{name} at {max_events} events: left out {ours:.4}, the tracer's longer paths {theirs:.4}");
        // The test can fail: a real share of the light is on longer paths.
        assert!(
            theirs > 0.05,
            "{name}: the tracer finds only {theirs} on longer paths"
        );
        // The renderer also leaves out the classes its listing prunes (bound under 1/512).
        assert!(
            (ours - theirs).abs() < 0.002,
            "{name}: left out {ours}, longer paths {theirs}"
        );
    }
}

/// A path cut at the classifier's event limit is drawn by no class: the light left out holds at
/// least the light the core's exact classification cuts at that limit (its branches that have
/// not escaped, and those cut by the weight limit). The drinking glass's cut paths in its cup
/// once counted as drawn (6.6 % of its glass's light left out at 4 events, where 13.2 % was).
/// And at 4 events every class that leaves the glass is kept (the listing's, and the drinking
/// glass's that mix walls and flat faces), so little more than the cut light is left out.
#[test]
fn a_path_cut_at_the_event_limit_is_light_left_out() {
    use vitreous::core::f64::glass::{ClassifyLimits, classify};
    use vitreous::render::gpu::prepare::MIN_WEIGHT;
    let Some(gpu) = gpu() else { return };
    let (w, h) = (96, 96);
    // The classifier follows a ray at least `classify::MAX_EVENTS` events, and as deep as the
    // deepest class drawn: classes of up to that many make it the limit.
    let max_events = vitreous::render::gpu::classify::MAX_EVENTS;
    // Scene, and the least cut light a glass pixel must carry on average for the check to mean
    // something (above the tolerance).
    for (name, least) in [("cylinder-eraser", 0.03), ("paperweight", 0.003)] {
        let scene = assets::builtin(name).unwrap();
        let left = undrawn_light(&gpu, &scene, &one_sample(w, h, max_events)).unwrap();
        let limits = ClassifyLimits {
            max_events,
            min_weight: MIN_WEIGHT,
            fresnel: scene.fresnel,
        };
        let glass = scene.glass[0].primitive;
        let (mut ours, mut cut, mut n) = (0.0f64, 0.0f64, 0usize);
        for j in 0..h {
            for i in 0..w {
                let d = scene.camera.ray(i as f64 + 0.5, j as f64 + 0.5, w, h);
                let b = classify(glass.glass(), scene.camera.eye, d, &limits).unwrap();
                if b.as_slice().iter().all(|br| br.key.is_empty()) {
                    continue;
                }
                let lost: f64 = b
                    .as_slice()
                    .iter()
                    .filter(|br| !br.escaped)
                    .map(|br| br.weight)
                    .sum();
                cut += lost + b.cut_weight;
                ours += left[(j * w + i) as usize] as f64;
                n += 1;
            }
        }
        let (ours, cut) = (ours / n as f64, cut / n as f64);
        eprintln!(
            "{name} at {max_events} events: left out {ours:.4}, cut by the exact classification {cut:.4}"
        );
        assert!(
            cut > least,
            "{name}: only {cut} of the light is cut at {max_events} events"
        );
        // f32 against f64 at the glass's edges (the cube scenes agree to 4 digits).
        assert!(ours > cut - 0.002, "{name}: left out {ours}, cut {cut}");
        // What is left out besides: packing, and light the listing prunes.
        assert!(ours < cut + 0.005, "{name}: left out {ours}, cut {cut}");
    }
}

#[test]
fn the_fidelity_command_prints_its_figures_and_holds_a_bound() {
    if gpu().is_none() {
        return;
    }
    let run = |extra: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_vitreous"))
            .args(["fidelity", "cube-three-faces", "--width", "64", "--height", "64"])
            .args(["--trace-spp", "2"])
            .args(extra)
            .output()
            .unwrap()
    };
    let out = run(&["--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let s = &v.as_array().expect("an array")[0];
    for key in [
        "scene",
        "glass_flip",
        "whole_flip",
        "glass_pixels",
        "left_out_share",
    ] {
        assert!(s.get(key).is_some(), "no {key} in {s}");
    }
    let glass = s["glass_flip"].as_f64().unwrap();
    let share = s["left_out_share"].as_f64().unwrap();
    assert!(s["glass_pixels"].as_u64().unwrap() > 100, "{s}");
    assert!(glass > 0.0 && glass < 0.1, "{s}");
    assert!((0.0..0.05).contains(&share), "{s}");
    let strict = run(&["--max-glass-flip", "0"]);
    assert_eq!(strict.status.code(), Some(1));
    let err = String::from_utf8_lossy(&strict.stderr);
    assert!(err.contains("cube-three-faces"), "{err}");
}
