//! The glTF scene loader on arbitrary bytes (`.gltf` JSON or `.glb`): an error or a scene, never a
//! panic; a scene that loads is one the tracer accepts or refuses with an error.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    // The loader catches the glTF library's own panics, quietly: its hook, installed after
    // libFuzzer's, passes every other panic on to libFuzzer's, which prints it and aborts.
    if let Ok(scene) = vitreous_render::load_slice(data, "fuzz") {
        for g in &scene.glass {
            let _ = g
                .primitive
                .classes(scene.camera.eye, &vitreous_core::ClassOptions::default());
        }
    }
});
