//! The glTF scene loader on arbitrary bytes (`.gltf` JSON or `.glb`): an error or a scene, never a
//! panic; a scene that loads keeps the loader's promises (every index within its mesh, a texture
//! coordinate per vertex, finite positions, textures whose pixels match their size and index, a
//! finite camera with unit directions outside every glass), and its glass lists its classes.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    // The loader catches the glTF library's own panics, quietly: its hook, installed after
    // libFuzzer's, passes every other panic on to libFuzzer's, which prints it and aborts.
    if let Ok(scene) = vitreous_render::load_slice(data, "fuzz") {
        for m in &scene.meshes {
            assert_eq!(
                m.uvs.len(),
                m.positions.len(),
                "{}: a texture coordinate per vertex",
                m.name
            );
            assert!(
                m.indices
                    .iter()
                    .flatten()
                    .all(|&i| (i as usize) < m.positions.len()),
                "{}: an index past its vertices",
                m.name
            );
            assert!(
                m.positions.iter().all(|p| p.is_finite()),
                "{}: a position not finite",
                m.name
            );
            assert!(
                m.texture < scene.textures.len(),
                "{}: a texture past the textures",
                m.name
            );
        }
        for t in &scene.textures {
            assert_eq!(
                t.rgba.len(),
                (t.width * t.height) as usize,
                "a texture's pixels and its size"
            );
        }
        let c = scene.camera;
        assert!(
            c.eye.is_finite() && c.yfov > 0.0 && c.yfov < std::f64::consts::PI,
            "{c:?}"
        );
        assert!(
            (c.forward.length() - 1.0).abs() < 1e-9 && (c.up.length() - 1.0).abs() < 1e-9,
            "{c:?}"
        );
        for g in &scene.glass {
            assert!(
                !g.primitive.glass().encloses(c.eye),
                "{}: the camera inside the glass",
                g.name
            );
            let _ = g
                .primitive
                .classes(scene.camera.eye, &vitreous_core::ClassOptions::default());
        }
    }
});
