//! The glTF scene loader on arbitrary bytes (`.gltf` JSON or `.glb`): an error or a scene, never a
//! panic; a scene that loads is one the tracer accepts or refuses with an error.
#![no_main]
use libfuzzer_sys::fuzz_target;

static QUIET: std::sync::Once = std::sync::Once::new();

fuzz_target!(|data: &[u8]| {
    // The loader catches the glTF library's own panics (it indexes some accessors unchecked);
    // libFuzzer's hook would abort at the panic before the loader's catch. A panic that escapes
    // the loader still aborts (it unwinds out of the target).
    QUIET.call_once(|| std::panic::set_hook(Box::new(|_| {})));
    if let Ok(scene) = vitreous_render::load_slice(data, "fuzz") {
        for g in &scene.glass {
            let _ = g
                .primitive
                .classes(scene.camera.eye, &vitreous_core::ClassOptions::default());
        }
    }
});
