//! glTF round trips of the built-in scenes, and bad files that must give an error naming the place.
use std::path::PathBuf;

use serde_json::Value;
use vitreous_render::{Primitive, SceneError, assets, load, load_slice, save};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vitreous-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// glTF stores positions, the camera and the nodes' transforms in f32: the round trip moves them
/// by up to 2.3e-7 (positions and the eye, scenes to 6 units) and 4.7e-8 (unit directions,
/// sizes), measured 2026-12-16; the bounds are ten times that. Indices travel in the scene's
/// JSON, where an f64 comes back exactly.
#[test]
fn builtin_scenes_round_trip_through_gltf() {
    let dir = tmp("roundtrip");
    for (name, _) in assets::SCENES {
        let a = assets::builtin(name).unwrap();
        let path = save(&a, &dir).unwrap();
        let b = load(&path).unwrap();
        assert_eq!(b.name, a.name);
        assert_eq!(b.meshes.len(), a.meshes.len(), "{name}");
        assert_eq!(b.textures.len(), a.textures.len(), "{name}");
        assert_eq!(b.glass.len(), a.glass.len());
        assert_eq!(b.fresnel, a.fresnel);
        assert_eq!(b.medium_ior, a.medium_ior);
        assert!((b.camera.eye - a.camera.eye).length() < 2.4e-6, "{name} camera");
        assert!((b.camera.forward - a.camera.forward).length() < 4.8e-7);
        assert!((b.camera.yfov - a.camera.yfov).abs() < 4.8e-7);
        for (ma, mb) in a.meshes.iter().zip(&b.meshes) {
            // Meshes come back in reverse node order only if the loader walks a stack: match by name.
            let mb = b.meshes.iter().find(|m| m.name == ma.name).unwrap_or(mb);
            assert_eq!(ma.indices, mb.indices, "{name}/{}", ma.name);
            for (p, q) in ma.positions.iter().zip(&mb.positions) {
                assert!((*p - *q).length() < 2.4e-6);
            }
            assert_eq!(a.textures[ma.texture], b.textures[mb.texture], "{name} texture");
        }
        for (ga, gb) in a.glass.iter().zip(&b.glass) {
            match (ga.primitive, gb.primitive) {
                (Primitive::Cuboid(x), Primitive::Cuboid(y)) => {
                    assert!((x.center - y.center).length() < 4.8e-7);
                    for k in 0..3 {
                        assert!((x.half[k] - y.half[k]).abs() < 4.8e-7);
                        assert!(x.axes[k].cross(y.axes[k]).length() < 4.8e-7);
                    }
                    assert_eq!(x.n_glass, y.n_glass, "{name}");
                    assert_eq!(x.n_medium, y.n_medium, "{name}");
                }
                (Primitive::Cylinder(x), Primitive::Cylinder(y)) => {
                    assert!((x.base - y.base).length() < 4.8e-7 && (x.axis - y.axis).length() < 4.8e-7);
                    assert!((x.radius - y.radius).abs() < 4.8e-7 && (x.height - y.height).abs() < 4.8e-7);
                    match (x.wall, y.wall) {
                        (None, None) => {}
                        (Some(a), Some(b)) => {
                            assert!((a.thickness - b.thickness).abs() < 4.8e-7, "{name} wall");
                            assert!((a.bottom - b.bottom).abs() < 4.8e-7, "{name} bottom");
                        }
                        _ => panic!("{name}: the wall changed"),
                    }
                    assert_eq!(x.n_glass, y.n_glass, "{name}");
                    assert_eq!(x.n_medium, y.n_medium, "{name}");
                }
                (Primitive::Sphere(x), Primitive::Sphere(y)) => {
                    assert!((x.center - y.center).length() < 4.8e-7 && (x.radius - y.radius).abs() < 4.8e-7);
                    assert_eq!(x.n_glass, y.n_glass, "{name}");
                    assert_eq!(x.n_medium, y.n_medium, "{name}");
                }
                (Primitive::Polyhedron(x), Primitive::Polyhedron(y)) => {
                    assert_eq!(x.faces(), y.faces(), "{name}");
                    for (p, q) in x.planes().iter().zip(y.planes()) {
                        assert!(p.normal.cross(q.normal).length() < 4.8e-7, "{name} normal");
                        assert!(p.signed_distance(q.point).abs() < 4.8e-7, "{name} plane");
                    }
                    assert_eq!(x.n_glass, y.n_glass, "{name}");
                    assert_eq!(x.n_medium, y.n_medium, "{name}");
                }
                _ => panic!("{name}: the primitive changed kind"),
            }
        }
    }
}

/// The cube-graphics glTF as JSON, to break.
fn doc(dir: &std::path::Path) -> Value {
    let path = save(&assets::builtin("cube-graphics").unwrap(), dir).unwrap();
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn load_doc(dir: &std::path::Path, v: &Value) -> Result<vitreous_render::Scene, SceneError> {
    let path = dir.join("broken.gltf");
    std::fs::write(&path, serde_json::to_string(v).unwrap()).unwrap();
    // The broken file refers to the original's buffer and texture, beside it.
    load(&path)
}

fn glass_node(v: &mut Value) -> &mut Value {
    v["nodes"]
        .as_array_mut()
        .unwrap()
        .iter_mut()
        .find(|n| n.get("extras").is_some())
        .unwrap()
}

#[test]
fn bad_files_name_the_node_and_the_field() {
    let dir = tmp("bad");
    let base = doc(&dir);

    let mut v = base.clone();
    glass_node(&mut v)["extras"]["vitreous"]["ior"] = Value::from(0.0);
    let e = load_doc(&dir, &v).unwrap_err().to_string();
    assert!(
        e.contains("cube") && e.contains("extras.vitreous") && e.contains("index"),
        "{e}"
    );

    let mut v = base.clone();
    glass_node(&mut v)["extras"]["vitreous"]["half_extents"] = serde_json::json!([1.0, -1.0, 1.0]);
    let e = load_doc(&dir, &v).unwrap_err().to_string();
    assert!(e.contains("cube") && e.contains("extras.vitreous"), "{e}");

    let mut v = base.clone();
    glass_node(&mut v)["extras"]["vitreous"]["glass"] = Value::from("torus");
    let e = load_doc(&dir, &v).unwrap_err().to_string();
    assert!(e.contains("extras.vitreous.glass") && e.contains("torus"), "{e}");

    let mut v = base.clone();
    glass_node(&mut v)["extras"]["vitreous"]
        .as_object_mut()
        .unwrap()
        .remove("ior");
    let e = load_doc(&dir, &v).unwrap_err().to_string();
    assert!(e.contains("extras.vitreous.ior") && e.contains("missing"), "{e}");

    let mut v = base.clone();
    glass_node(&mut v)["scale"] = serde_json::json!([1.0, 2.0, 1.0]);
    let e = load_doc(&dir, &v).unwrap_err().to_string();
    assert!(e.contains("uniform"), "{e}");

    // The camera inside the glass.
    let mut v = base.clone();
    let cam = v["nodes"]
        .as_array_mut()
        .unwrap()
        .iter_mut()
        .find(|n| n.get("camera").is_some())
        .unwrap();
    cam["translation"] = serde_json::json!([0.1, 1.0, 0.2]);
    let e = load_doc(&dir, &v).unwrap_err().to_string();
    assert!(e.contains("inside the glass"), "{e}");

    // No camera at all: not an error, the scene is framed (`tests/cli.rs` checks the view).
    let mut v = base.clone();
    for n in v["nodes"].as_array_mut().unwrap() {
        n.as_object_mut().unwrap().remove("camera");
    }
    let framed = load_doc(&dir, &v)
        .map(|s| s.camera.yfov)
        .map_err(|e| e.to_string());
    assert_eq!(framed, Ok(vitreous_render::FRAMING_YFOV));

    // A zero field of view.
    let mut v = base.clone();
    v["cameras"][0]["perspective"]["yfov"] = Value::from(0.0);
    let e = load_doc(&dir, &v).unwrap_err().to_string();
    assert!(e.contains("field of view") || e.contains("yfov"), "{e}");

    // The indices' count past their data (a multiple of 3), and not a multiple of 3.
    let mut v = base.clone();
    v["accessors"][2]["count"] = Value::from(999_999);
    let e = load_doc(&dir, &v).unwrap_err().to_string();
    assert!(
        e.contains("card") && e.contains("indices") && e.contains("outside"),
        "{e}"
    );
    v["accessors"][2]["count"] = Value::from(5);
    let e = load_doc(&dir, &v).unwrap_err().to_string();
    assert!(e.contains("card") && e.contains("not a multiple of 3"), "{e}");

    // Bad scene settings.
    let mut v = base.clone();
    v["scenes"][0]["extras"]["vitreous"]["fresnel"] = Value::from("sometimes");
    let e = load_doc(&dir, &v).unwrap_err().to_string();
    assert!(e.contains("fresnel"), "{e}");

    // Not glTF at all, and a missing file.
    assert!(matches!(
        load_slice(b"not a gltf file", "x"),
        Err(SceneError::Gltf { .. })
    ));
    assert!(matches!(
        load(&dir.join("missing.gltf")),
        Err(SceneError::Io { .. })
    ));
    // A missing texture file.
    let mut v = base.clone();
    v["images"][0]["uri"] = Value::from("no-such-texture.png");
    assert!(load_doc(&dir, &v).is_err());
}

/// A `.glb` of a saved `.gltf`: its JSON and its buffer in one file (textures stay beside it).
fn to_glb(gltf: &std::path::Path) -> PathBuf {
    let mut doc: Value = serde_json::from_str(&std::fs::read_to_string(gltf).unwrap()).unwrap();
    let bin_name = doc["buffers"][0]["uri"].as_str().unwrap().to_string();
    let mut bin = std::fs::read(gltf.with_file_name(bin_name)).unwrap();
    doc["buffers"][0].as_object_mut().unwrap().remove("uri");
    let mut json = serde_json::to_vec(&doc).unwrap();
    while json.len() % 4 != 0 {
        json.push(b' ');
    }
    while bin.len() % 4 != 0 {
        bin.push(0);
    }
    let total = 12 + 8 + json.len() + 8 + bin.len();
    let mut out = Vec::with_capacity(total);
    out.extend(b"glTF");
    out.extend(2u32.to_le_bytes());
    out.extend((total as u32).to_le_bytes());
    out.extend((json.len() as u32).to_le_bytes());
    out.extend(b"JSON");
    out.extend(&json);
    out.extend((bin.len() as u32).to_le_bytes());
    out.extend(b"BIN\0");
    out.extend(&bin);
    let path = gltf.with_extension("glb");
    std::fs::write(&path, out).unwrap();
    path
}

#[test]
fn a_glb_loads_like_its_gltf() {
    let dir = tmp("glb");
    for name in ["cube-graphics", "cylinder-eraser", "paperweight"] {
        let path = save(&assets::builtin(name).unwrap(), &dir).unwrap();
        let a = load(&path).unwrap();
        let b = load(&to_glb(&path)).unwrap();
        assert_eq!(a.meshes, b.meshes, "{name}");
        assert_eq!(a.glass, b.glass, "{name}");
        assert_eq!(a.camera, b.camera, "{name}");
        assert_eq!(a.textures, b.textures, "{name}");
        // A truncated .glb is an error, not a panic.
        let bytes = std::fs::read(dir.join(format!("{name}.glb"))).unwrap();
        let cut = dir.join(format!("{name}-cut.glb"));
        std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
        assert!(matches!(load(&cut), Err(SceneError::Gltf { .. })));
    }
}

#[test]
fn fuzz_findings_are_errors() {
    // A POSITION accessor index past the accessors: the glTF library's validation indexed it
    // unchecked and panicked (the `scene` fuzz target's first finding).
    let bytes = include_bytes!("data/fuzz-position-accessor-out-of-range.gltf");
    let e = load_slice(bytes, "fuzz").unwrap_err().to_string();
    assert!(e.contains("glTF"), "{e}");
    // Indices that are floats: the library's reader reached `unreachable!()` (found twice, in
    // `.gltf` and in `.glb`, by the 60-second run in CI).
    for bytes in [
        &include_bytes!("data/fuzz-indices-of-floats.gltf")[..],
        &include_bytes!("data/fuzz-indices-of-floats-2.glb")[..],
    ] {
        let e = load_slice(bytes, "fuzz").unwrap_err().to_string();
        assert!(e.contains("indices") && e.contains("component type"), "{e}");
    }
}

#[test]
fn the_fuzz_seeds_are_scenes() {
    // The `scene` fuzz target starts from these (`fuzz/seeds/scene`): each must load, so that the
    // fuzzer mutates scenes, not noise.
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/seeds/scene");
    let mut bad = Vec::new();
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let path = e.unwrap().path();
        let bytes = std::fs::read(&path).unwrap();
        match load_slice(&bytes, "seed") {
            Ok(s) if !s.meshes.is_empty() && !s.glass.is_empty() => {}
            Ok(_) => bad.push(format!("{}: no meshes or no glass", path.display())),
            Err(e) => bad.push(format!("{}: {e}", path.display())),
        }
        n += 1;
    }
    assert!(bad.is_empty(), "{bad:#?}");
    assert!(n >= 4, "{n} seeds");
}

/// A glass box we wrote loads as the same glass without its `extras.vitreous`: its display mesh's
/// transmissive material (KHR_materials_transmission, KHR_materials_ior) makes the glass, and a
/// note says so. A transmissive mesh that is not a box is drawn opaque, with a note naming it.
#[test]
fn a_transmissive_box_is_glass_without_extras() {
    use vitreous_render::load_noted;
    let dir = tmp("transmissive");
    let a = assets::builtin("cube-graphics").unwrap();
    let mut v = doc(&dir);
    // What other viewers read: the glass's mesh has normals, its material the glass's thickness.
    let mesh = glass_node(&mut v)["mesh"].as_u64().unwrap() as usize;
    let prim = v["meshes"][mesh]["primitives"][0].clone();
    assert!(prim["attributes"]["NORMAL"].is_u64(), "{prim}");
    let material = &v["materials"][prim["material"].as_u64().unwrap() as usize];
    assert_eq!(
        material["extensions"]["KHR_materials_volume"]["thicknessFactor"], 2.0,
        "{material}"
    );
    glass_node(&mut v).as_object_mut().unwrap().remove("extras");
    let path = dir.join("no-extras.gltf");
    std::fs::write(&path, serde_json::to_string(&v).unwrap()).unwrap();
    let loaded = load_noted(&path).unwrap();
    assert!(
        loaded
            .notes
            .iter()
            .any(|n| n.contains("transmissive material on a box: glass")),
        "{:?}",
        loaded.notes
    );
    let b = &loaded.scene;
    assert_eq!(b.glass.len(), 1);
    assert_eq!(
        b.meshes.len(),
        a.meshes.len(),
        "the glass's display mesh is not drawn"
    );
    assert_eq!(b.textures.len(), a.textures.len(), "nor is a texture read for it");
    let (Primitive::Cuboid(x), Primitive::Cuboid(y)) = (a.glass[0].primitive, b.glass[0].primitive) else {
        panic!("a box both times");
    };
    assert!((x.center - y.center).length() < 1e-6, "{x:?} {y:?}");
    assert_eq!(x.n_glass, y.n_glass);
    // The same box: each axis of one is an axis of the other, with its half extent.
    for i in 0..3 {
        let j = (0..3)
            .find(|&j| x.axes[i].dot(y.axes[j]).abs() > 1.0 - 1e-9)
            .unwrap_or_else(|| panic!("axis {i} of {x:?} is none of {y:?}"));
        assert!((x.half[i] - y.half[j]).abs() < 1e-6, "{x:?} {y:?}");
    }
    // And the same image, traced (the box's frame named differently: faces, not light, differ).
    assert_traced_alike(&a, b);

    // A transmissive mesh that is not a box (the card, made transmissive): drawn, with a note.
    let mut v = doc(&dir);
    let card_material = v["meshes"][0]["primitives"][0]["material"].as_u64().unwrap() as usize;
    v["materials"][card_material]["extensions"]["KHR_materials_transmission"] =
        serde_json::json!({ "transmissionFactor": 1.0 });
    std::fs::write(&path, serde_json::to_string(&v).unwrap()).unwrap();
    let loaded = load_noted(&path).unwrap();
    assert_eq!(
        loaded.scene.meshes.len(),
        a.meshes.len(),
        "the card is still drawn"
    );
    assert_eq!(loaded.scene.glass.len(), 1);
    assert!(
        loaded
            .notes
            .iter()
            .any(|n| n
                .contains("transmissive material, drawn opaque: the mesh is not a closed convex polyhedron")),
        "{:?}",
        loaded.notes
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Two scenes whose glass came from extras and from a material trace alike (64 x 48, FLIP 1e-3).
fn assert_traced_alike(a: &vitreous_render::Scene, b: &vitreous_render::Scene) {
    use vitreous_render::compare::{Rgba8, compare};
    use vitreous_render::reference::{TraceOptions, Tracer};
    let opts = TraceOptions {
        width: 64,
        height: 48,
        progress: false,
        ..TraceOptions::default()
    };
    let image = |s: &vitreous_render::Scene| Tracer::new(s, opts).unwrap().render().rgba8();
    let c = compare(Rgba8::new(&image(a), 64, 48), Rgba8::new(&image(b), 64, 48)).unwrap();
    assert!(
        c.flip_mean < 1e-3,
        "FLIP {} between the glass from extras and from the material",
        c.flip_mean
    );
}

/// A polyhedron we wrote, its extras and its camera taken away: what a user's file with glass
/// only in its materials is. It loads as the same polyhedron (from its closed display mesh), the
/// camera framed, with notes saying both; traced from the same camera it is the same image.
#[test]
fn a_transmissive_convex_mesh_without_extras_or_camera_is_the_same_polyhedron() {
    use vitreous_render::load_noted;
    let dir = tmp("transmissive-prism");
    let a = assets::builtin("prism").unwrap();
    let path = save(&a, &dir).unwrap();
    let mut v: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    glass_node(&mut v).as_object_mut().unwrap().remove("extras");
    for n in v["nodes"].as_array_mut().unwrap() {
        n.as_object_mut().unwrap().remove("camera");
    }
    v.as_object_mut().unwrap().remove("cameras");
    let bare = dir.join("materials-only.gltf");
    std::fs::write(&bare, serde_json::to_string(&v).unwrap()).unwrap();
    let loaded = load_noted(&bare).unwrap();
    assert!(loaded.framed.is_some(), "no camera: framed");
    assert!(
        loaded
            .notes
            .iter()
            .any(|n| n.contains("transmissive material on a convex polyhedron of 5 faces: glass, n = 1.5")),
        "{:?}",
        loaded.notes
    );
    let mut b = loaded.scene;
    assert_eq!(b.glass.len(), 1);
    assert_eq!(
        b.meshes.len(),
        a.meshes.len(),
        "the glass's display mesh is not drawn"
    );
    let (Primitive::Polyhedron(x), Primitive::Polyhedron(y)) = (a.glass[0].primitive, b.glass[0].primitive)
    else {
        panic!("a polyhedron both times: {:?}", b.glass[0].primitive);
    };
    // The same planes, in another order.
    assert_eq!(x.faces(), y.faces());
    for p in x.planes() {
        assert!(
            y.planes()
                .iter()
                .any(|q| p.normal.dot(q.normal) > 1.0 - 1e-9 && q.signed_distance(p.point).abs() < 1e-6),
            "{p:?} is none of {:?}",
            y.planes()
        );
    }
    // The same image from the builtin's camera.
    b.camera = a.camera;
    assert_traced_alike(&a, &b);
    let _ = std::fs::remove_dir_all(&dir);
}
