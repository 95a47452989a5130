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

/// A glTF with no camera and no `extras.vitreous` (its glass only a transmissive material, as a
/// file from another tool has it) renders with one command: the box is glass, the scene is
/// framed as glTF viewers frame it (all of its bounds in view), and notes on stderr say both;
/// `--camera` gives a camera instead, and a malformed one is refused in a line.
#[test]
fn a_file_without_a_camera_is_framed_and_a_camera_can_be_given() {
    use vitreous::render::{assets, load_noted, save};
    let dir = std::env::temp_dir().join(format!("vitreous-nocamera-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let saved = save(&assets::builtin("cube-graphics").unwrap(), &dir).unwrap();
    let mut doc: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&saved).unwrap()).unwrap();
    doc.as_object_mut().unwrap().remove("cameras");
    for n in doc["nodes"].as_array_mut().unwrap() {
        n.as_object_mut().unwrap().remove("camera");
        n.as_object_mut().unwrap().remove("extras");
    }
    let file = dir.join("no-camera.gltf");
    std::fs::write(&file, serde_json::to_string(&doc).unwrap()).unwrap();

    // The library: the glass and a note, the framing and a note, and every corner of the
    // scene's bounds inside a square image.
    let loaded = load_noted(&file).unwrap();
    let notes = &loaded.notes;
    assert_eq!(notes.len(), 1, "{notes:?}");
    assert!(
        notes[0].contains("transmissive material on a box: glass"),
        "{notes:?}"
    );
    let framed = loaded.framed.as_deref().unwrap_or_default();
    assert!(framed.contains("no perspective camera: framed"), "{framed:?}");
    assert_eq!(loaded.scene.glass.len(), 1);
    let (scene, cam) = (&loaded.scene, loaded.scene.camera);
    let b = scene.bounds().unwrap();
    let right = cam.forward.cross(cam.up);
    let t = (0.5 * cam.yfov).tan();
    for k in 0..8 {
        let p = glam::DVec3::new(
            if k & 1 == 0 { b.min.x } else { b.max.x },
            if k & 2 == 0 { b.min.y } else { b.max.y },
            if k & 4 == 0 { b.min.z } else { b.max.z },
        );
        let v = p - cam.eye;
        let z = v.dot(cam.forward);
        assert!(z > 0.0, "corner {p} behind the eye");
        let (x, y) = (v.dot(right) / (z * t), v.dot(cam.up) / (z * t));
        assert!(
            x.abs() < 1.0 && y.abs() < 1.0,
            "corner {p} outside the view: {x}, {y}"
        );
    }
    let centre = 0.5 * (b.min + b.max);
    assert!((centre - cam.eye).normalize().dot(cam.forward) > 1.0 - 1e-12);
    // A file with a camera keeps it, without a note.
    let kept = load_noted(&saved).unwrap();
    assert!(
        kept.notes.is_empty() && kept.framed.is_none(),
        "{:?} {:?}",
        kept.notes,
        kept.framed
    );

    // The tool: the note, then the trace.
    let trace = |extra: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_vitreous"))
            .arg("trace")
            .arg(&file)
            .args(["--width", "16", "--height", "12", "-o"])
            .arg(dir.join("trace.png"))
            .args(extra)
            .output()
            .expect("the tool runs")
    };
    let framed = trace(&[]);
    let stderr = String::from_utf8_lossy(&framed.stderr);
    assert!(framed.status.success(), "trace failed: {stderr}");
    assert!(stderr.contains("no perspective camera: framed"), "{stderr}");
    assert!(stderr.contains("glass, n = 1.5"), "{stderr}");
    let given = trace(&["--camera", "2.4,6.8,3.6,0,0.5,0,40"]);
    let stderr = String::from_utf8_lossy(&given.stderr);
    assert!(given.status.success(), "trace with --camera failed: {stderr}");
    assert!(!stderr.contains("framed"), "{stderr}");
    // The glass's note is said whatever the camera.
    assert!(stderr.contains("glass, n = 1.5"), "{stderr}");
    for bad in ["1,2,3", "0,1,0,0,1,0", "1,2,3,0,0,0,180", "1,2,x,0,0,0"] {
        let run = trace(&["--camera", bad]);
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert!(!run.status.success(), "--camera {bad} was taken");
        assert!(
            stderr.lines().next().unwrap_or("").contains("--camera"),
            "{bad}: {stderr}"
        );
    }
    // A camera inside the glass is refused by the scene's own check.
    let inside = trace(&["--camera", "0,1,0,0,0,0"]);
    assert!(!inside.status.success());
    assert!(String::from_utf8_lossy(&inside.stderr).contains("inside the glass"));
    let _ = std::fs::remove_dir_all(&dir);
}
