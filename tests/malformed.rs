//! Hostile scenes: each malformed file gives a clear error naming the place, or renders, within
//! bounded memory and time. The bounds, enforced by the loader and the renderer:
//! - a scene holds at most `MAX_TRIANGLES` (16 M) triangles, refused before they are read
//!   (about 100 bytes each once loaded);
//! - a scene reads only regular files of at most `MAX_FILE_BYTES` (2 GiB): the scene file and
//!   each buffer and image it refers to, checked before the glTF library reads them whole;
//! - a texture has at most `MAX_TEXTURE_PIXELS` (8192 x 8192) texels; the glTF reader decodes an
//!   image within the image library's 512 MiB allocation limit before that is checked;
//! - the GPU renderer refuses more triangles than its tessellation cap (4 M by default) before any
//!   work, and virtual vertices beyond the adapter's storage binding before the solves.
//!
//! GPU checks say so loudly without an adapter, and fail when `CI` is set.
use std::io::Write;
use std::path::{Path, PathBuf};

use serde_json::{Value, json};
use vitreous::render::gpu::render::{RenderOptions, render};
use vitreous::render::gpu::{Gpu, GpuError};
use vitreous::render::reference::{TraceOptions, Tracer};
use vitreous::render::{MAX_FILE_BYTES, MAX_TRIANGLES, Scene, SceneError, assets, load, load_slice, save};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vitreous-malformed-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

mod common;
use common::gpu;

/// The cube-graphics scene saved as glTF in `dir` (with its buffer and texture beside it), as JSON.
fn base(dir: &Path) -> Value {
    let path = save(&assets::builtin("cube-graphics").unwrap(), dir).unwrap();
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn load_text(dir: &Path, text: &str) -> Result<Scene, SceneError> {
    let path = dir.join("broken.gltf");
    std::fs::write(&path, text).unwrap();
    load(&path)
}

fn load_doc(dir: &Path, v: &Value) -> Result<Scene, SceneError> {
    load_text(dir, &serde_json::to_string(v).unwrap())
}

fn node<'a>(v: &'a mut Value, name: &str) -> &'a mut Value {
    v["nodes"]
        .as_array_mut()
        .unwrap()
        .iter_mut()
        .find(|n| n["name"] == name)
        .unwrap()
}

/// The error's message, which must name every one of `places`.
fn refused(case: &str, r: Result<Scene, SceneError>, places: &[&str]) {
    let e = match r {
        Ok(_) => panic!("{case}: loaded, but must be refused"),
        Err(e) => e.to_string(),
    };
    eprintln!("{case}: {e}");
    for p in places {
        assert!(e.contains(p), "{case}: the error does not name {p:?}: {e}");
    }
}

/// The scene renders on the tracer and on the GPU, and the two images agree: mean FLIP of the GPU
/// image against the tracer's (2 x 2 samples) at most `flip`.
fn renders(case: &str, scene: &Scene, gpu: Option<&Gpu>, flip: f64) {
    let (w, h) = (64, 48);
    let t = Tracer::new(
        scene,
        TraceOptions {
            width: w,
            height: h,
            spp: 2,
            ..TraceOptions::default()
        },
    )
    .unwrap_or_else(|e| panic!("{case}: the tracer refused: {e}"))
    .render();
    if let Some(g) = gpu {
        let f = render(
            g,
            scene,
            &RenderOptions {
                width: w,
                height: h,
                ..RenderOptions::default()
            },
        )
        .unwrap_or_else(|e| panic!("{case}: the GPU refused: {e}"));
        let m = vitreous::render::compare::compare(
            vitreous::render::compare::Rgba8::new(&t.rgba8(), w, h),
            vitreous::render::compare::Rgba8::new(&f.rgba, w, h),
        )
        .unwrap();
        eprintln!(
            "{case}: the GPU image against the tracer's: mean FLIP {:.4}",
            m.flip_mean
        );
        assert!(
            m.flip_mean <= flip,
            "{case}: mean FLIP {} over {flip}",
            m.flip_mean
        );
    }
}

#[test]
fn broken_buffers_and_accessors_are_refused_naming_the_file_or_the_node() {
    let dir = tmp("buffers");
    let v = base(&dir);
    let bin = std::fs::read(dir.join("cube-graphics.bin")).unwrap();

    // A truncated buffer: the file is shorter than its declared length.
    std::fs::write(dir.join("short.bin"), &bin[..100]).unwrap();
    let mut b = v.clone();
    b["buffers"][0]["uri"] = json!("short.bin");
    refused("truncated buffer", load_doc(&dir, &b), &["broken.gltf"]);

    // An oversized declaration: a terabyte.
    let mut b = v.clone();
    b["buffers"][0]["byteLength"] = json!(1_000_000_000_000u64);
    refused("oversized buffer", load_doc(&dir, &b), &["broken.gltf"]);

    // A buffer view past the end of its buffer.
    let mut b = v.clone();
    b["bufferViews"][0]["byteLength"] = json!(4800);
    refused(
        "buffer view past the buffer",
        load_doc(&dir, &b),
        &["card", "POSITION", "outside"],
    );

    // An accessor past the end of its view.
    let mut b = v.clone();
    b["accessors"][0]["count"] = json!(1_000_000);
    refused(
        "accessor past its view",
        load_doc(&dir, &b),
        &["card", "POSITION", "outside"],
    );

    // An accessor index past the accessors (the glTF library panicked on this one; the `scene`
    // fuzz target found it).
    let mut b = v.clone();
    b["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = json!(99);
    refused(
        "accessor index out of range",
        load_doc(&dir, &b),
        &["broken.gltf"],
    );

    // What the glTF library's reader panics on or makes without bound, refused before it reads
    // (the first two found by the `scene` fuzz target): indices of floats, a stride shorter
    // than a position, sparse indices of floats (refused by its validation), a count of 0, and four billion zeros.
    let mut b = v.clone();
    b["meshes"][0]["primitives"][0]["indices"] = json!(0);
    refused(
        "indices of floats",
        load_doc(&dir, &b),
        &["card", "indices", "component type F32"],
    );
    let mut b = v.clone();
    b["bufferViews"][0]["byteStride"] = json!(4);
    refused(
        "stride shorter than a position",
        load_doc(&dir, &b),
        &["card", "POSITION", "byteStride 4"],
    );
    let sparse = json!({
        "count": 1,
        "indices": {"bufferView": 2, "componentType": 5126},
        "values": {"bufferView": 0}
    });
    let mut b = v.clone();
    b["accessors"][0]["sparse"] = sparse.clone();
    refused(
        "sparse indices of floats",
        load_doc(&dir, &b),
        &["broken.gltf", "sparse.indices.componentType"],
    );
    let mut b = v.clone();
    b["accessors"][0]["count"] = json!(0);
    refused(
        "a count of 0",
        load_doc(&dir, &b),
        &["card", "POSITION", "count of 0"],
    );
    let mut b = v.clone();
    b["accessors"][0]["count"] = json!(4_000_000_000u64);
    b["accessors"][0].as_object_mut().unwrap().remove("bufferView");
    b["accessors"][0]["sparse"] = sparse;
    b["accessors"][0]["sparse"]["indices"]["componentType"] = json!(5125);
    refused(
        "four billion zeros",
        load_doc(&dir, &b),
        &["card", "POSITION", "count of 4000000000"],
    );

    // Vertex indices out of range: the card's indices read from its positions' bytes (floats as
    // integers).
    let mut b = v.clone();
    b["accessors"][2]["bufferView"] = json!(0);
    b["accessors"][2]["count"] = json!(12);
    refused(
        "indices out of range",
        load_doc(&dir, &b),
        &["card", "indices", "out of range"],
    );

    // Not JSON, not glTF, and no file at all.
    refused("not JSON", load_text(&dir, "{\"asset\": "), &["broken.gltf"]);
    refused(
        "not glTF",
        load_slice(b"glTF\x02\0\0\0\x0c\0\0\0", "x"),
        &["<memory>"],
    );
    refused("no file", load(&dir.join("missing.gltf")), &["missing.gltf"]);
}

#[test]
fn bad_transforms_glass_and_cameras_are_refused_naming_the_node_and_the_field() {
    let dir = tmp("nodes");
    let v = base(&dir);

    // JSON cannot write NaN; an overflowing scale makes the card's coordinates infinite, and a
    // literal beyond f64 is not a number.
    let mut b = v.clone();
    node(&mut b, "card")["scale"] = json!([1e308, 1e308, 1e308]);
    refused(
        "infinite coordinates",
        load_doc(&dir, &b),
        &["card", "transform", "infinite"],
    );
    let text = serde_json::to_string(&v)
        .unwrap()
        .replace("\"translation\":[0.0,1.0,0.0]", "\"translation\":[1e999,1.0,0.0]");
    assert!(text.contains("1e999"));
    refused("a number beyond f64", load_text(&dir, &text), &["broken.gltf"]);
    let mut b = v.clone();
    node(&mut b, "cube")["translation"] = json!([1e308, 0.0, 0.0]);
    node(&mut b, "cube")["scale"] = json!([1e10, 1e10, 1e10]);
    refused("an overflowing glass transform", load_doc(&dir, &b), &["cube"]);

    // Glass of zero or negative size.
    for half in [json!([1.0, 0.0, 1.0]), json!([1.0, -1.0, 1.0])] {
        let mut b = v.clone();
        node(&mut b, "cube")["extras"]["vitreous"]["half_extents"] = half.clone();
        refused(
            &format!("half extents {half}"),
            load_doc(&dir, &b),
            &["cube", "extras.vitreous"],
        );
    }

    // An index of 0, negative, not a number, missing.
    for ior in [json!(0.0), json!(-1.5), json!("NaN"), json!(null)] {
        let mut b = v.clone();
        node(&mut b, "cube")["extras"]["vitreous"]["ior"] = ior.clone();
        let e = load_doc(&dir, &b)
            .expect_err("a bad index is refused")
            .to_string();
        eprintln!("ior {ior}: {e}");
        assert!(
            e.contains("cube") && e.contains("extras.vitreous") && (e.contains("ior") || e.contains("index")),
            "ior {ior}: {e}"
        );
    }

    // A camera inside the glass, or with a zero or a straight field of view.
    let mut b = v.clone();
    node(&mut b, "camera")["translation"] = json!([0.1, 1.0, 0.2]);
    refused(
        "camera inside the glass",
        load_doc(&dir, &b),
        &["camera", "inside the glass"],
    );
    for yfov in [0.0, std::f64::consts::PI, -0.5] {
        let mut b = v.clone();
        b["cameras"][0]["perspective"]["yfov"] = json!(yfov);
        refused(&format!("yfov {yfov}"), load_doc(&dir, &b), &["camera", "yfov"]);
    }
}

/// `load` on another thread: its answer, or a failure if it takes more than 10 s (a load that
/// does not end).
fn within_10s(
    case: &str,
    load: impl FnOnce() -> Result<Scene, SceneError> + Send + 'static,
) -> Result<Scene, SceneError> {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(load());
    });
    rx.recv_timeout(std::time::Duration::from_secs(10))
        .unwrap_or_else(|_| panic!("{case}: the load did not end within 10 s"))
}

#[test]
fn node_graphs_that_are_not_disjoint_trees_are_refused_naming_the_node() {
    let dir = tmp("graph");
    let v = base(&dir);
    let index = |v: &Value, name: &str| {
        v["nodes"]
            .as_array()
            .unwrap()
            .iter()
            .position(|n| n["name"] == name)
            .unwrap()
    };
    let (card, cube, camera) = (index(&v, "card"), index(&v, "cube"), index(&v, "camera"));
    let cases: Vec<(&str, Value, Vec<&str>)> = vec![
        (
            "a node its own child",
            {
                let mut b = v.clone();
                node(&mut b, "card")["children"] = json!([card]);
                b
            },
            vec!["card"],
        ),
        (
            "two nodes each the other's child",
            {
                let mut b = v.clone();
                node(&mut b, "card")["children"] = json!([cube]);
                node(&mut b, "cube")["children"] = json!([card]);
                b
            },
            vec!["child of"],
        ),
        (
            "a ring of two that no root reaches",
            {
                let mut b = v.clone();
                b["scenes"][0]["nodes"] = json!([camera]);
                node(&mut b, "camera")["children"] = json!([]);
                node(&mut b, "card")["children"] = json!([cube]);
                node(&mut b, "cube")["children"] = json!([card]);
                b
            },
            vec!["its own descendant"],
        ),
        (
            "a node with two parents",
            {
                let mut b = v.clone();
                b["scenes"][0]["nodes"] = json!([camera, cube]);
                node(&mut b, "camera")["children"] = json!([card]);
                node(&mut b, "cube")["children"] = json!([card]);
                b
            },
            vec!["card", "two nodes", "camera", "cube"],
        ),
        (
            "a root listed twice",
            {
                let mut b = v.clone();
                b["scenes"][0]["nodes"] = json!([camera, card, cube, card]);
                node(&mut b, "camera")["children"] = json!([]);
                b
            },
            vec!["card", "twice"],
        ),
    ];
    for (case, doc, places) in cases {
        let dir = dir.clone();
        refused(case, within_10s(case, move || load_doc(&dir, &doc)), &places);
    }
}

/// A PNG of `w` x `h` grey texels, written row by row (a 16384 x 16384 image never exists in this
/// process's memory).
fn grey_png(path: &Path, w: u32, h: u32) {
    let file = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    let mut enc = png::Encoder::new(file, w, h);
    enc.set_color(png::ColorType::Grayscale);
    enc.set_depth(png::BitDepth::Eight);
    enc.set_compression(png::Compression::Fast);
    let mut writer = enc.write_header().unwrap();
    let mut stream = writer.stream_writer().unwrap();
    let row = vec![128u8; w as usize];
    for _ in 0..h {
        stream.write_all(&row).unwrap();
    }
    stream.finish().unwrap();
}

#[test]
fn textures_missing_tiny_and_huge() {
    let dir = tmp("textures");
    let v = base(&dir);
    let gpu = gpu();

    let mut b = v.clone();
    b["images"][0]["uri"] = json!("no-such-texture.png");
    refused(
        "missing texture",
        load_doc(&dir, &b),
        &["no-such-texture.png", "image 0"],
    );

    // 1 x 1 renders (the tracer and the GPU sample it like any other).
    grey_png(&dir.join("one.png"), 1, 1);
    let mut b = v.clone();
    b["images"][0]["uri"] = json!("one.png");
    let s = load_doc(&dir, &b).expect("a 1 x 1 texture loads");
    assert_eq!((s.textures[0].width, s.textures[0].height), (1, 1));
    // Measured 2026-12-16 on lavapipe: mean FLIP 0.0022.
    renders("1 x 1 texture", &s, gpu.as_ref(), 0.004);

    // 16384 x 16384 (256 MiB of grey as decoded, 1 GiB as RGBA) is refused, naming its size.
    grey_png(&dir.join("huge.png"), 16384, 16384);
    let mut b = v.clone();
    b["images"][0]["uri"] = json!("huge.png");
    refused(
        "16384 x 16384 texture",
        load_doc(&dir, &b),
        &["card", "baseColorTexture", "16384 x 16384"],
    );
}

#[test]
fn files_that_are_not_regular_or_too_large_are_not_read() {
    // The glTF library reads a referenced file whole: `/dev/zero` would fill memory, a pipe would
    // wait forever, a file of terabytes would be read. Each is refused before it is opened.
    let dir = tmp("files");
    let v = base(&dir);
    let unix = Path::new("/dev/zero").exists();
    if unix {
        for uri in ["file:///dev/zero", "../../../../../../../../dev/zero"] {
            let mut b = v.clone();
            b["buffers"][0]["uri"] = json!(uri);
            refused(
                &format!("buffer {uri}"),
                load_doc(&dir, &b),
                &["dev/zero", "not a regular file", "buffer 0 of"],
            );
        }
        refused(
            "the scene is /dev/zero",
            load(Path::new("/dev/zero")),
            &["/dev/zero", "not a regular file"],
        );
    } else if std::env::var_os("CI").is_some() {
        panic!("CI is set and there is no /dev/zero to refuse");
    } else {
        eprintln!("\n*** SKIPPED (the /dev/zero cases): no /dev/zero here ***\n");
    }
    // A folder as an image, and a percent-encoded name resolved as the glTF library resolves it.
    std::fs::create_dir_all(dir.join("a folder.png")).unwrap();
    let mut b = v.clone();
    b["images"][0]["uri"] = json!("a%20folder.png");
    refused(
        "a folder as an image",
        load_doc(&dir, &b),
        &["a folder.png", "not a regular file", "image 0 of"],
    );
    // A URI that is not UTF-8 once decoded (the glTF library unwraps the decoding).
    let mut b = v.clone();
    b["buffers"][0]["uri"] = json!("%FF.bin");
    refused(
        "a URI that is not UTF-8",
        load_doc(&dir, &b),
        &["buffer 0", "\"%FF.bin\"", "not UTF-8"],
    );
    // Data URIs read no file: a self-contained `.gltf` (a fuzz seed) loads from its path.
    let embedded = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/seeds/scene/cube-graphics-embedded.gltf");
    let s = load(&embedded).expect("an embedded .gltf loads from its path");
    assert!(!s.meshes.is_empty() && !s.glass.is_empty());
    // A buffer file one byte over the bound: sparse, so it takes no disk and no memory.
    let big = dir.join("big.bin");
    std::fs::File::create(&big)
        .unwrap()
        .set_len(MAX_FILE_BYTES + 1)
        .unwrap();
    let mut b = v.clone();
    b["buffers"][0]["uri"] = json!("big.bin");
    refused(
        "a buffer file over the bound",
        load_doc(&dir, &b),
        &["big.bin", &(MAX_FILE_BYTES + 1).to_string(), "buffer 0 of"],
    );
    let _ = std::fs::remove_file(&big);
}

/// A `.glb` of one grid mesh of `n` x `n` vertices (2 (n - 1)^2 triangles) on the floor, the
/// cube-graphics glass and camera, built in memory.
fn grid_glb(n: u32) -> Vec<u8> {
    let mut bin: Vec<u8> = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let (x, z) = (
                6.0 * i as f32 / (n - 1) as f32 - 3.0,
                2.4 * j as f32 / (n - 1) as f32 - 1.2,
            );
            for c in [x, -0.002, z] {
                bin.extend(c.to_le_bytes());
            }
        }
    }
    let pos_len = bin.len();
    for j in 0..n - 1 {
        for i in 0..n - 1 {
            let a = j * n + i;
            for k in [a, a + n, a + 1, a + 1, a + n, a + n + 1] {
                bin.extend(k.to_le_bytes());
            }
        }
    }
    let idx_len = bin.len() - pos_len;
    let doc = json!({
        "asset": {"version": "2.0"},
        "buffers": [{"byteLength": bin.len()}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": pos_len},
            {"buffer": 0, "byteOffset": pos_len, "byteLength": idx_len}
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": n * n, "type": "VEC3",
             "min": [-3.0, -0.002, -1.2], "max": [3.0, -0.002, 1.2]},
            {"bufferView": 1, "componentType": 5125, "count": idx_len / 4, "type": "SCALAR"}
        ],
        "meshes": [{"name": "grid", "primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "cameras": [{"type": "perspective", "perspective": {"yfov": 0.7, "znear": 0.01}}],
        "nodes": [
            {"name": "grid", "mesh": 0},
            {"name": "cube", "translation": [0.0, 1.0, 0.0],
             "extras": {"vitreous": {"glass": "cuboid", "half_extents": [1.0, 1.0, 1.0], "ior": 1.5}}},
            {"name": "camera", "camera": 0, "translation": [2.4, 6.8, 3.6],
             "rotation": [-0.445782463998554, 0.25643204401501773, 0.13497206982690213, 0.8469375077066192]}
        ],
        "scenes": [{"nodes": [0, 1, 2]}],
        "scene": 0
    });
    let mut js = serde_json::to_vec(&doc).unwrap();
    while js.len() % 4 != 0 {
        js.push(b' ');
    }
    let mut out = Vec::with_capacity(28 + js.len() + bin.len());
    out.extend(0x4654_6C67u32.to_le_bytes());
    out.extend(2u32.to_le_bytes());
    out.extend(((12 + 8 + js.len() + 8 + bin.len()) as u32).to_le_bytes());
    out.extend((js.len() as u32).to_le_bytes());
    out.extend(0x4E4F_534Au32.to_le_bytes());
    out.extend(js);
    out.extend((bin.len() as u32).to_le_bytes());
    out.extend(0x004E_4942u32.to_le_bytes());
    out.extend(bin);
    out
}

#[test]
fn ten_million_triangles_load_and_the_gpu_refuses_them_before_any_work() {
    // 2237 x 2237 vertices: 2 * 2236^2 = 9,999,392 triangles, 200 MB of glb.
    let n = 2237;
    let glb = grid_glb(n);
    let start = std::time::Instant::now();
    let scene = load_slice(&glb, "grid").expect("ten million triangles load");
    drop(glb);
    let tris: usize = scene.meshes.iter().map(|m| m.indices.len()).sum();
    assert_eq!(tris, 2 * (n as usize - 1).pow(2));
    assert!(tris <= MAX_TRIANGLES);
    eprintln!(
        "{tris} triangles loaded in {:.1} s",
        start.elapsed().as_secs_f64()
    );
    if let Some(g) = gpu() {
        let start = std::time::Instant::now();
        // Refused by the renderer's first check, on the scene's triangle count, before it
        // tessellates, solves or allocates a buffer: the error names the count and the cap.
        // (The time is printed, not asserted: a test does not time.)
        match render(
            &g,
            &scene,
            &RenderOptions {
                width: 64,
                height: 48,
                ..RenderOptions::default()
            },
        ) {
            Err(e @ GpuError::Limits(_)) => {
                let m = e.to_string();
                assert!(
                    m.contains(&tris.to_string()) && m.contains("max_triangles"),
                    "{m}"
                );
            }
            other => panic!("expected a refusal, got {:?}", other.map(|f| f.width)),
        }
        eprintln!("refused in {:.2} s", start.elapsed().as_secs_f64());
    }
    // Beyond the loader's bound: refused before the triangles are read.
    drop(scene);
    let n = 2900; // 16.8 M triangles
    let glb = grid_glb(n);
    match load_slice(&glb, "bigger") {
        Err(e) => {
            let m = e.to_string();
            assert!(
                m.contains("grid") && m.contains(&MAX_TRIANGLES.to_string()),
                "{m}"
            );
        }
        Ok(_) => panic!("{} triangles loaded", 2 * (n - 1) * (n - 1)),
    }
}
