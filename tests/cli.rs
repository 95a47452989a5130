//! The command-line tool as a user runs it.
mod common;

use std::process::Command;

/// A render prints its own line and nothing of the drivers' (Mesa prints "XDG_RUNTIME_DIR is
/// invalid or not set" while a device opens where no desktop session runs); `-v` lets them through.
#[test]
fn a_render_prints_no_driver_noise() {
    if common::gpu().is_none() {
        return;
    }
    let out = std::env::temp_dir().join(format!("vitreous-cli-{}.png", std::process::id()));
    let run = Command::new(env!("CARGO_BIN_EXE_vitreous"))
        .args(["render", "--width", "32", "--height", "24", "--repeat", "1", "-o"])
        .arg(&out)
        .env_remove("XDG_RUNTIME_DIR")
        .output()
        .expect("the tool runs");
    let _ = std::fs::remove_file(&out);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "render failed: {stderr}");
    let lines: Vec<&str> = stderr.lines().filter(|l| !l.trim().is_empty()).collect();
    assert!(
        lines.iter().all(|l| l.starts_with("cube-graphics")),
        "lines that are not the tool's own on stderr: {lines:?}"
    );
}

/// A glass face in the plane of an opaque surface is drawn, with a warning that rounding decides
/// which one a ray meets first.
#[test]
fn a_glass_resting_in_a_floors_plane_is_warned_about() {
    use vitreous::render::{Primitive, assets, save};
    let mut scene = assets::builtin("display-case").unwrap();
    let floor = scene
        .meshes
        .iter()
        .flat_map(|m| &m.positions)
        .map(|p| p.y)
        .fold(f64::MAX, f64::min);
    let Primitive::Cuboid(c) = &mut scene.glass[0].primitive else {
        panic!("display-case's glass is a box");
    };
    c.center.y = floor + c.half[1];
    let dir = std::env::temp_dir().join(format!("vitreous-coplanar-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = save(&scene, &dir).unwrap();
    let out = dir.join("trace.png");
    let run = Command::new(env!("CARGO_BIN_EXE_vitreous"))
        .arg("trace")
        .arg(&file)
        .args(["--width", "16", "--height", "12", "--json", "-o"])
        .arg(&out)
        .output()
        .expect("the tool runs");
    let _ = std::fs::remove_dir_all(&dir);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "trace failed: {stderr}");
    assert!(
        stderr.contains("warning")
            && stderr.contains("bottom face")
            && stderr.contains("decided by rounding"),
        "{stderr}"
    );
}
