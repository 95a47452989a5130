//! The embedding example in a real window: `examples/aquarium.rs` (winit + wgpu, its own device,
//! loop and camera, the fish swimming) runs a few frames under Xvfb and saves its window and the
//! scene of its last frame. The window below the HUD strip must be what the library renders of
//! that scene, the fish must have swum and the camera turned, and the example must report its
//! frame times. Without `xvfb-run` or an adapter the test says so loudly, and fails when `CI` is set.
#![cfg(unix)]
mod common;

use std::os::unix::process::CommandExt as _;
use std::path::PathBuf;
use std::process::Command;
use std::time::{Duration, Instant};

use vitreous::render::assets::builtin;
use vitreous::render::compare::{Rgba8, compare};
use vitreous::render::gpu::render::{RenderOptions, render};
use vitreous::render::gpu::{Backend, Gpu};

fn on_path(tool: &str) -> bool {
    std::env::var_os("PATH").is_some_and(|p| std::env::split_paths(&p).any(|d| d.join(tool).is_file()))
}

/// The example's binary: a plain `cargo test` builds the examples beside the test binaries
/// (`target/<profile>/examples/`); `cargo test --test aquarium` does not.
fn example() -> Option<PathBuf> {
    let exe = std::env::current_exe().ok()?;
    let profile = exe.parent().and_then(|deps| deps.parent())?;
    let bin = profile
        .join("examples")
        .join(format!("aquarium{}", std::env::consts::EXE_SUFFIX));
    bin.is_file().then_some(bin)
}

#[test]
fn the_aquarium_window_shows_what_the_library_renders_of_its_frame() {
    if !on_path("xvfb-run") {
        return common::skip("(the window test): xvfb-run is not installed (apt-get install xvfb xauth)");
    }
    let Some(bin) = example() else {
        return common::skip(
            "(the window test): the aquarium example is not built (`cargo test` builds it; `--test aquarium` alone does not)",
        );
    };
    if common::gpu().is_none() {
        return;
    }
    let dir = std::env::temp_dir().join(format!("vitreous-aquarium-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let png = dir.join("shot.png");
    let (w, h) = (400u32, 300u32);
    let out = std::fs::File::create(dir.join("stdout")).unwrap();
    let err = std::fs::File::create(dir.join("stderr")).unwrap();
    let mut child = Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 1024x768x24"])
        .arg(&bin)
        .args(["--screenshot".as_ref(), png.as_os_str()])
        .args(["--frames", "4", "--size", &format!("{w}x{h}")])
        .stdout(out)
        .stderr(err)
        // Its own process group, so that a hang kills Xvfb and the example too.
        .process_group(0)
        .spawn()
        .expect("xvfb-run starts");
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > Duration::from_secs(240) {
            let _ = Command::new("kill")
                .args(["-KILL", &format!("-{}", child.id())])
                .status();
            let _ = child.wait();
            panic!("the aquarium did not finish in 240 s");
        }
        std::thread::sleep(Duration::from_millis(100));
    };
    let stdout = std::fs::read_to_string(dir.join("stdout")).unwrap_or_default();
    let stderr = std::fs::read_to_string(dir.join("stderr")).unwrap_or_default();
    assert!(
        status.success(),
        "the aquarium failed: {status}\n{stdout}\n{stderr}"
    );
    // It reports every frame's time, and the medians while moving.
    let frames = stdout.lines().filter(|l| l.starts_with("frame ")).count();
    assert_eq!(frames, 4, "{stdout}");
    let info: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(png.with_extension("json")).unwrap()).unwrap();
    assert_eq!(info["window"], serde_json::json!([w, h]), "{info}");
    assert!(info["frame_ms_median"].as_f64().unwrap() > 0.0, "{info}");
    assert!(info["view_ms_median"].as_f64().unwrap() > 0.0, "{info}");
    // The library renders on the adapter the example drew with.
    let gpu = Gpu::new(Backend::Auto, info["adapter_name"].as_str()).unwrap();
    let shot = image::open(&png).expect("the screenshot is a PNG").to_rgba8();
    assert_eq!(shot.dimensions(), (w, h));
    // The fish swam and the camera turned: the last frame's scene is not the built-in one.
    let scene = vitreous::render::load(std::path::Path::new(info["scene"].as_str().unwrap())).unwrap();
    let base = builtin("water-tank").unwrap();
    let fish = |s: &vitreous::render::Scene| s.meshes.iter().find(|m| m.name == "fish").unwrap().positions[0];
    assert!(
        (fish(&scene) - fish(&base)).length() > 0.05,
        "the fish did not move"
    );
    assert!(
        (scene.camera.eye - base.camera.eye).length() > 0.05,
        "the camera did not move"
    );
    // Below the HUD strip, the window is the library's image of that scene at the window's size.
    // The saved scene is rounded to glTF's f32 (the moved fish, the turned camera), which moves
    // edges by a fraction of a pixel: the bound is about 2.5 times what that gives here, and a
    // frame a step off (the camera turned by a further half degree) must be far outside it.
    let hud = info["hud_rows"].as_u64().unwrap() as u32;
    let flip_against = |scene: &vitreous::render::Scene| {
        let ours = render(
            &gpu,
            scene,
            &RenderOptions {
                width: w,
                height: h,
                ..RenderOptions::default()
            },
        )
        .unwrap();
        let rows = |rgba: &[u8]| rgba[(4 * w * hud) as usize..].to_vec();
        let (a, b) = (rows(&ours.rgba), rows(shot.as_raw()));
        compare(Rgba8::new(&a, w, h - hud), Rgba8::new(&b, w, h - hud)).unwrap()
    };
    let c = flip_against(&scene);
    let mut off = scene.clone();
    off.camera = vitreous::bench::orbit(
        &scene.camera,
        vitreous::bench::target(&scene),
        0.5f64.to_radians(),
    );
    let control = flip_against(&off);
    eprintln!(
        "aquarium window against the library's render of its frame at {w} x {}: FLIP {:.5}, PSNR {:.1} dB \
         (half a degree off: FLIP {:.5})",
        h - hud,
        c.flip_mean,
        c.psnr_db,
        control.flip_mean
    );
    // Measured 2026-12-17 on lavapipe: FLIP 0.00115, PSNR 53.1 dB.
    const BOUND: f64 = 0.003;
    assert!(c.flip_mean <= BOUND, "FLIP {}", c.flip_mean);
    assert!(
        control.flip_mean > 2.0 * BOUND,
        "a view half a degree off gives FLIP {}: the bound cannot tell frames apart",
        control.flip_mean
    );
    // The HUD is drawn: its strip holds the text's light pixels.
    let light = shot
        .rows()
        .take(hud as usize)
        .flatten()
        .filter(|p| p.0[0] > 200 && p.0[2] > 150)
        .count();
    assert!(light > 50, "{light} light pixels in the HUD strip");
    let _ = std::fs::remove_dir_all(&dir);
}
