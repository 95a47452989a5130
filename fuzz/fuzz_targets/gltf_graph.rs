//! The glTF loader on structurally valid files built from arbitrary choices: node graphs of any
//! shape (cycles, a node with two parents, children past the nodes), meshes whose accessors point
//! anywhere in their buffer views (counts, offsets, strides, component types), extras with glass
//! of any size and index, cameras of any field of view. The bytes fuzz the structure, not the JSON
//! syntax that the `scene` target's mutations mostly break. A file loads into a scene that
//! `Scene::validate` accepts and the tracer traces, or gives an error; never a panic or a hang
//! (libFuzzer's `-timeout`).
#![no_main]
use libfuzzer_sys::arbitrary::{Result, Unstructured};
use libfuzzer_sys::fuzz_target;
use serde_json::{Value, json};

/// `true` about once in `n` (and `false` once the input is used up: the tame choice).
fn rarely(u: &mut Unstructured, n: u32) -> Result<bool> {
    Ok(!u.ratio(n - 1, n)?)
}

/// A small count, mostly in range, sometimes past it.
fn index(u: &mut Unstructured, n: usize) -> Result<usize> {
    Ok(if rarely(u, 8)? {
        u.int_in_range(0..=n + 3)?
    } else {
        u.int_in_range(0..=n.saturating_sub(1))?
    })
}

/// Usually `usual` (the quad's accessors), now and then any index.
fn pick(u: &mut Unstructured, usual: usize, n: usize) -> Result<usize> {
    if rarely(u, 4)? { index(u, n) } else { Ok(usual) }
}

/// A float, usually tame (half to twice `tame`, and that when the input is used up), sometimes
/// extreme (zero, negative, huge, tiny, any f32).
fn number(u: &mut Unstructured, tame: f64) -> Result<f64> {
    Ok(match u.int_in_range(0..=9u8)? {
        5 => 0.0,
        6 => -tame,
        7 => 1e30,
        8 => 1e-30,
        9 => f64::from(u.arbitrary::<f32>()?),
        _ => tame * (500 + u.int_in_range(0..=1500u32)?) as f64 / 1000.0,
    })
}

fn build(u: &mut Unstructured) -> Result<Vec<u8>> {
    // The binary chunk: positions, uvs and indices from the input, whatever they hold.
    let bin_len = u.int_in_range(0..=4096usize)? & !3;
    let mut bin: Vec<u8> = (0..bin_len).map(|_| u.arbitrary::<u8>().unwrap_or(0)).collect();
    // Some real geometry at the front, so that meshes often load: a quad's floats.
    let quad: [[f32; 3]; 4] = [
        [-1.0, 0.0, -1.0],
        [1.0, 0.0, -1.0],
        [1.0, 0.0, 1.0],
        [-1.0, 0.0, 1.0],
    ];
    let mut front: Vec<u8> = quad.iter().flatten().flat_map(|f| f.to_le_bytes()).collect();
    front.extend(
        [0.0f32, 0.0, 1.0, 0.0, 1.0, 1.0, 0.0, 1.0]
            .iter()
            .flat_map(|f| f.to_le_bytes()),
    );
    front.extend([0u16, 1, 2, 0, 2, 3].iter().flat_map(|i| i.to_le_bytes()));
    front.extend([0u8; 4]);
    if u.ratio(3, 4)? {
        bin.splice(0..0, front);
    }
    let len = bin.len();
    let n_views = 3 + u.int_in_range(0..=2usize)?;
    let mut views = Vec::new();
    for k in 0..n_views {
        let (offset, length) = match k {
            0 => (0, 48.min(len)),
            1 => (48, 32),
            2 => (80, 12),
            _ => {
                let o = u.int_in_range(0..=len + 8)?;
                (o, u.int_in_range(0..=len + 8)?)
            }
        };
        let mut v = json!({"buffer": pick(u, 0, 1)?, "byteOffset": offset, "byteLength": length});
        if rarely(u, 6)? {
            // Valid strides are multiples of 4 in 4..=252; now and then one that is not.
            let stride = if rarely(u, 4)? {
                u.int_in_range(0..=300u32)?
            } else {
                4 * u.int_in_range(1..=63u32)?
            };
            v["byteStride"] = json!(stride);
        }
        views.push(v);
    }
    let n_acc = 3 + u.int_in_range(0..=3usize)?;
    let mut accessors = Vec::new();
    for k in 0..n_acc {
        let (ty, ct, count) = match k {
            0 => ("VEC3", 5126, 4),
            1 => ("VEC2", 5126, 4),
            2 => ("SCALAR", 5123, 6),
            _ => {
                let ty = *u.choose(&["SCALAR", "VEC2", "VEC3", "VEC4", "MAT4"])?;
                let ct = *u.choose(&[5120, 5121, 5122, 5123, 5125, 5126])?;
                (ty, ct, u.int_in_range(0..=300u32)?)
            }
        };
        let count = if rarely(u, 8)? {
            u.int_in_range(0..=1 << 20)?
        } else {
            count
        };
        let mut a = json!({"bufferView": pick(u, k.min(n_views - 1), n_views)?, "componentType": ct, "count": count, "type": ty});
        if rarely(u, 6)? {
            a["byteOffset"] = json!(u.int_in_range(0..=64u32)?);
        }
        if ty == "VEC3" && u.ratio(3, 4)? {
            a["min"] = json!([-1.0, 0.0, -1.0]);
            a["max"] = json!([1.0, 0.0, 1.0]);
        }
        accessors.push(a);
    }
    let n_meshes = if rarely(u, 8)? {
        0
    } else {
        1 + u.int_in_range(0..=2usize)?
    };
    let meshes: Vec<Value> = (0..n_meshes)
        .map(|_| {
            Ok(json!({"primitives": [{
                "attributes": {"POSITION": pick(u, 0, n_acc)?, "TEXCOORD_0": pick(u, 1, n_acc)?},
                "indices": pick(u, 2, n_acc)?,
                "material": if u.ratio(1, 2)? { json!(0) } else { json!(index(u, 1)?) },
            }]}))
        })
        .collect::<Result<_>>()?;
    // Nodes: meshes, glass, a camera, and children that make any graph.
    let n_nodes = 3 + u.int_in_range(0..=5usize)?;
    let mut nodes = Vec::new();
    for k in 0..n_nodes {
        let mut n = json!({"name": format!("n{k}")});
        // The first node is usually the camera, so that most files reach the graph and the glass.
        // The second, a mesh, and the third, glass.
        let kind = match k {
            0..=2 if !rarely(u, 4)? => [2, 0, 1][k],
            _ => u.int_in_range(0..=4u8)?,
        };
        match kind {
            0 if n_meshes > 0 => n["mesh"] = json!(index(u, n_meshes)?),
            1 => {
                let shape = *u.choose(&["cuboid", "cylinder", "sphere"])?;
                let mut g = json!({"glass": shape, "ior": number(u, 1.5)?});
                match shape {
                    "cuboid" => {
                        g["half_extents"] = json!([number(u, 0.3)?, number(u, 0.3)?, number(u, 0.3)?])
                    }
                    "cylinder" => {
                        g["radius"] = json!(number(u, 0.3)?);
                        g["height"] = json!(number(u, 0.5)?);
                        if u.ratio(1, 2)? {
                            g["wall"] = json!(number(u, 0.05)?);
                            g["bottom"] = json!(number(u, 0.05)?);
                        }
                    }
                    _ => g["radius"] = json!(number(u, 0.3)?),
                }
                n["extras"] = json!({"vitreous": g});
            }
            2 => n["camera"] = json!(index(u, 1)?),
            _ => {}
        }
        if u.ratio(1, 2)? {
            // The camera's node further back, so that it is usually outside the glass.
            let back = if k == 0 { 4.0 } else { 0.0 };
            n["translation"] = json!([number(u, 1.0)?, number(u, 1.0)?, back + number(u, 1.0)?]);
        }
        if rarely(u, 5)? {
            n["scale"] = json!([number(u, 1.0)?, number(u, 1.0)?, number(u, 1.0)?]);
        }
        if rarely(u, 3)? {
            let children: Vec<usize> = (0..u.int_in_range(1..=3usize)?)
                .map(|_| index(u, n_nodes))
                .collect::<Result<_>>()?;
            n["children"] = json!(children);
        }
        nodes.push(n);
    }
    // The scene's roots: usually the first three nodes and some others, now and then any.
    let mut roots: Vec<usize> = if rarely(u, 4)? { Vec::new() } else { vec![0, 1, 2] };
    for _ in 0..u.int_in_range(0..=3usize)? {
        roots.push(index(u, n_nodes)?);
    }
    let doc = json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": roots}],
        "nodes": nodes,
        "meshes": meshes,
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{"byteLength": if rarely(u, 8)? { len + 16 } else { len }}],
        "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.7, 0.6, 1.0]}}],
        "cameras": [{"type": "perspective", "perspective": {"yfov": number(u, 0.8)?, "znear": 0.01}}],
    });
    // A GLB: the JSON chunk (space-padded) and the binary chunk (zero-padded).
    let mut text = serde_json::to_vec(&doc).unwrap_or_default();
    while text.len() % 4 != 0 {
        text.push(b' ');
    }
    while bin.len() % 4 != 0 {
        bin.push(0);
    }
    let total = 12 + 8 + text.len() + 8 + bin.len();
    let mut glb = Vec::with_capacity(total);
    glb.extend(b"glTF");
    glb.extend(2u32.to_le_bytes());
    glb.extend((total as u32).to_le_bytes());
    glb.extend((text.len() as u32).to_le_bytes());
    glb.extend(b"JSON");
    glb.extend(text);
    glb.extend((bin.len() as u32).to_le_bytes());
    glb.extend(b"BIN\0");
    glb.extend(bin);
    Ok(glb)
}

fuzz_target!(|data: &[u8]| {
    let Ok(glb) = build(&mut Unstructured::new(data)) else {
        return;
    };
    let loaded = vitreous_render::load_slice(&glb, "fuzz.glb");
    if std::env::var_os("GLTF_GRAPH_STATS").is_some() {
        match &loaded {
            Ok(s) => eprintln!("STAT loaded: {} meshes, {} glass", s.meshes.len(), s.glass.len()),
            Err(e) => eprintln!("STAT refused: {e}"),
        }
    }
    if let Ok(scene) = loaded {
        if let Err(e) = scene.validate() {
            panic!("a loaded scene that the renderer refuses: {e}");
        }
        for g in &scene.glass {
            let _ = g
                .primitive
                .classes(scene.camera.eye, &vitreous_core::ClassOptions::default());
        }
        // The tracer builds its BVH from the scene in f32 (a finite position past f32 panicked
        // there once): a loaded scene traces.
        let opts = vitreous_render::reference::TraceOptions {
            width: 2,
            height: 2,
            ..Default::default()
        };
        if let Err(e) = vitreous_render::reference::Tracer::new(&scene, opts).map(|t| t.render()) {
            panic!("a loaded scene that the tracer refuses: {e}");
        }
    }
});
