//! The viewer in a real window: `vitreous-viewer --screenshot` under Xvfb on the machine's
//! adapter (lavapipe here). The screenshot must not be blank, its scene area must match
//! `vitreous render` of the same view, and it must match the reference tracer's image of the view
//! as closely as the renderer's own image does. Without `xvfb-run` or an adapter the test says so
//! loudly, and fails when `CI` is set.
use std::io::Write as _;
use std::path::PathBuf;
use std::process::Command;
use std::time::{Duration, Instant};

use vitreous_render::gpu::render::{RenderOptions, render};
use vitreous_render::gpu::{Backend, Gpu};
use vitreous_render::reference::{TraceOptions, Tracer};
use vitreous_render::{assets, compare};

fn skip(why: &str) {
    if std::env::var_os("CI").is_some() {
        panic!("CI is set and {why}");
    }
    // Straight to the process's stderr, not `eprintln!`: the test harness captures that and
    // shows it only for a failing test, so a skip would pass as a plain `ok`.
    let _ = writeln!(std::io::stderr(), "\n*** SKIPPED: {why} ***\n");
}

fn on_path(tool: &str) -> bool {
    std::env::var_os("PATH").is_some_and(|p| std::env::split_paths(&p).any(|d| d.join(tool).is_file()))
}

/// Runs the viewer under Xvfb with `args`, within 240 s: its status and its standard error.
fn viewer(args: &[&std::ffi::OsStr], settings: &std::path::Path) -> (std::process::ExitStatus, String) {
    let err = settings.with_extension("stderr");
    let mut child = Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 1280x800x24"])
        .arg(env!("CARGO_BIN_EXE_vitreous-viewer"))
        .args(args)
        .env("VITREOUS_VIEWER_SETTINGS", settings)
        .stderr(std::fs::File::create(&err).unwrap())
        .spawn()
        .expect("xvfb-run starts");
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > Duration::from_secs(240) {
            let _ = child.kill();
            panic!("the viewer did not finish in 240 s");
        }
        std::thread::sleep(Duration::from_millis(100));
    };
    (status, std::fs::read_to_string(&err).unwrap_or_default())
}

/// The RGBA8 pixels of the rectangle `[x, y, w, h]` of a screenshot, row by row.
fn crop_of(shot: &image::RgbaImage, [x, y, w, h]: [u32; 4]) -> Vec<u8> {
    let mut crop = Vec::with_capacity((w * h * 4) as usize);
    for j in y..y + h {
        for i in x..x + w {
            crop.extend(shot.get_pixel(i, j).0);
        }
    }
    crop
}

#[test]
fn a_bad_scene_fails_the_screenshot_with_its_reason() {
    if !on_path("xvfb-run") {
        return skip("xvfb-run is not installed (apt-get install xvfb xauth)");
    }
    let dir: PathBuf = std::env::temp_dir().join(format!("vitreous-viewer-bad-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("broken.gltf");
    std::fs::write(&bad, "{\"asset\": ").unwrap();
    let png = dir.join("never.png");
    let (status, err) = viewer(
        &[
            "--screenshot".as_ref(),
            png.as_os_str(),
            "--scene".as_ref(),
            bad.as_os_str(),
        ],
        &dir.join("settings.json"),
    );
    assert!(!status.success(), "a broken scene must fail the run");
    assert!(
        err.contains("broken.gltf") && err.contains("not a valid glTF"),
        "{err}"
    );
    assert!(!png.exists());
}

#[test]
fn the_screenshot_shows_the_scene_as_vitreous_render_does() {
    if !on_path("xvfb-run") {
        return skip("xvfb-run is not installed (apt-get install xvfb xauth)");
    }
    let gpu = match Gpu::new(Backend::Auto, None) {
        Ok(g) => g,
        Err(e) => return skip(&format!("there is no GPU: {e}")),
    };
    let dir: PathBuf = std::env::temp_dir().join(format!("vitreous-viewer-shot-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let png = dir.join("viewer.png");
    let scene_name = "cube-eraser";
    let (status, err) = viewer(
        &[
            "--screenshot".as_ref(),
            png.as_os_str(),
            "--scene".as_ref(),
            scene_name.as_ref(),
            "--frames".as_ref(),
            "3".as_ref(),
            "--size".as_ref(),
            "960x600".as_ref(),
        ],
        &dir.join("settings.json"),
    );
    assert!(status.success(), "the viewer failed: {status}: {err}");
    let shot = image::open(&png).expect("the screenshot is a PNG").to_rgba8();
    let info: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(png.with_extension("json")).unwrap()).unwrap();
    let (ww, wh) = shot.dimensions();
    assert_eq!(info["window"], serde_json::json!([ww, wh]));
    // Not blank: the window holds many colours.
    let mut colours: Vec<[u8; 4]> = shot.pixels().map(|p| p.0).collect();
    colours.sort();
    colours.dedup();
    assert!(colours.len() > 200, "{} colours in the window", colours.len());
    // The scene area, pixel for pixel.
    let r: Vec<u32> = info["image"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap() as u32)
        .collect();
    let (x, y, w, h) = (r[0], r[1], r[2], r[3]);
    assert!(
        x + w <= ww && y + h <= wh && w >= 64 && h >= 64,
        "image at {r:?} in {ww} x {wh}"
    );
    let crop = crop_of(&shot, [x, y, w, h]);
    let scene = assets::builtin(scene_name).unwrap();
    let ours = render(
        &gpu,
        &scene,
        &RenderOptions {
            width: w,
            height: h,
            ..RenderOptions::default()
        },
    )
    .unwrap();
    let c = compare::compare(
        compare::Rgba8::new(&ours.rgba, w, h),
        compare::Rgba8::new(&crop, w, h),
    )
    .unwrap();
    eprintln!(
        "viewer screenshot against vitreous render at {w} x {h}: FLIP {:.5}, PSNR {:.1} dB",
        c.flip_mean, c.psnr_db
    );
    // Measured 2026-12-16: FLIP 0.00000, PSNR 104.9 dB (the same passes; the presentation
    // rounds a level).
    assert!(c.flip_mean <= 1e-4, "FLIP {}", c.flip_mean);
    // And against the tracer (2 x 2 samples): the window shows the scene as exactly as the
    // renderer does.
    let traced = Tracer::new(
        &scene,
        TraceOptions {
            width: w,
            height: h,
            spp: 2,
            ..TraceOptions::default()
        },
    )
    .unwrap()
    .render();
    let t = compare::compare(
        compare::Rgba8::new(&traced.rgba8(), w, h),
        compare::Rgba8::new(&crop, w, h),
    )
    .unwrap();
    let r = compare::compare(
        compare::Rgba8::new(&traced.rgba8(), w, h),
        compare::Rgba8::new(&ours.rgba, w, h),
    )
    .unwrap();
    eprintln!(
        "viewer screenshot against the tracer: FLIP {:.5} (vitreous render's image: {:.5})",
        t.flip_mean, r.flip_mean
    );
    assert!(
        t.flip_mean <= r.flip_mean + 1e-4,
        "FLIP {} against the tracer",
        t.flip_mean
    );
    // Measured 2026-12-16 at 580 x 550 on lavapipe: FLIP 0.00576; about 1.3 times it.
    assert!(t.flip_mean <= 0.0075, "FLIP {} against the tracer", t.flip_mean);

    // A scripted orbit (--orbit): the camera turns, each view prepared on the same renderer, and
    // the run records its views per second.
    let turned = dir.join("orbit.png");
    let (status, err) = viewer(
        &[
            "--screenshot".as_ref(),
            turned.as_os_str(),
            "--scene".as_ref(),
            scene_name.as_ref(),
            "--orbit".as_ref(),
            "4".as_ref(),
            "--size".as_ref(),
            "960x600".as_ref(),
        ],
        &dir.join("settings.json"),
    );
    assert!(status.success(), "the orbiting viewer failed: {status}: {err}");
    let info: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(turned.with_extension("json")).unwrap()).unwrap();
    let orbit = &info["orbit"];
    eprintln!("scripted orbit: {orbit}");
    // The run turned and timed every view (the figures themselves come from no test).
    assert_eq!(orbit["views"], 4, "{info}");
    assert!(orbit["seconds"].as_f64().unwrap() > 0.0, "{orbit}");
    assert!(orbit["prepare_ms_median"].as_f64().unwrap() > 0.0, "{orbit}");
    // Every turned view was shown in a window frame of its own, and the frames were counted.
    assert!(orbit["window_frames"].as_u64().unwrap() >= 4, "{orbit}");
    let rect: Vec<u32> = info["image"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap() as u32)
        .collect();
    assert_eq!(
        rect,
        vec![x, y, w, h],
        "the orbit run's image is not where the first run's was"
    );
    // The view turned: the scene area is not the first run's.
    let after = image::open(&turned).unwrap().to_rgba8();
    let turned_crop = crop_of(&after, [x, y, w, h]);
    let moved = compare::compare(
        compare::Rgba8::new(&crop, w, h),
        compare::Rgba8::new(&turned_crop, w, h),
    )
    .unwrap();
    assert!(
        moved.flip_mean > 1e-3,
        "the orbit did not turn the view: FLIP {}",
        moved.flip_mean
    );
    // And it is an image of the scene, not a blank or broken one: many colours, and about as far
    // from the first view as a turn of two degrees makes it.
    let mut colours: Vec<&[u8]> = turned_crop.chunks(4).collect();
    colours.sort();
    colours.dedup();
    assert!(
        colours.len() > 200,
        "{} colours in the turned view",
        colours.len()
    );
    assert!(
        moved.flip_mean < 0.2,
        "the turned view is far from the first: FLIP {}",
        moved.flip_mean
    );
    let _ = std::fs::remove_dir_all(&dir);
}
