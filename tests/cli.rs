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
