use std::path::{Path, PathBuf};

use glam::{DMat3, DQuat, DVec3};
use serde_json::{Value, json};
use vitreous_core::FresnelModel;

use crate::SceneError;
use crate::scene::{Primitive, Scene};

/// Writes a scene as glTF 2.0: `DIR/NAME.gltf`, its buffer `NAME.bin` and textures `NAME-K.png`.
/// Meshes are written in world coordinates; each glass primitive is a node placed by its transform,
/// with `extras.vitreous` holding the primitive in the node's frame, and a mesh with a transmissive
/// material (KHR_materials_transmission, KHR_materials_ior) so that other viewers show glass there.
/// Returns the path of the `.gltf` file.
pub fn save(scene: &Scene, dir: &Path) -> Result<PathBuf, SceneError> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| SceneError::Io { path, source }
    };
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let mut w = Writer::default();
    let mut nodes = Vec::new();
    let mut materials = Vec::new();
    let mut meshes = Vec::new();
    let mut images = Vec::new();
    let mut textures = Vec::new();
    for (k, tex) in scene.textures.iter().enumerate() {
        let file = format!("{}-{k}.png", scene.name);
        let path = dir.join(&file);
        let bytes: Vec<u8> = tex.rgba.iter().flatten().copied().collect();
        image::save_buffer(&path, &bytes, tex.width, tex.height, image::ColorType::Rgba8).map_err(|e| {
            SceneError::Image {
                path: path.display().to_string(),
                message: e.to_string(),
            }
        })?;
        images.push(json!({ "uri": file }));
        textures.push(json!({ "source": k, "sampler": 0 }));
    }
    for m in &scene.meshes {
        let pos: Vec<[f32; 3]> = m.positions.iter().map(|p| p.as_vec3().to_array()).collect();
        let uv: Vec<[f32; 2]> = m.uvs.iter().map(|u| [u[0] as f32, u[1] as f32]).collect();
        let idx: Vec<u32> = m.indices.iter().flatten().copied().collect();
        let (pa, ua, ia) = (w.vec3(&pos), w.vec2(&uv), w.indices(&idx));
        materials.push(json!({
            "name": m.name,
            "pbrMetallicRoughness": {
                "baseColorTexture": { "index": m.texture },
                "baseColorFactor": [m.factor[0], m.factor[1], m.factor[2], 1.0],
                "metallicFactor": 0.0,
            },
            "extensions": { "KHR_materials_unlit": {} },
        }));
        meshes.push(json!({
            "name": m.name,
            "primitives": [{
                "attributes": { "POSITION": pa, "TEXCOORD_0": ua },
                "indices": ia,
                "material": materials.len() - 1,
            }],
        }));
        nodes.push(json!({ "name": m.name, "mesh": meshes.len() - 1 }));
    }
    for g in &scene.glass {
        let (translation, rotation, extras, shape) = glass_node(&g.primitive);
        let (pos, idx) = shape;
        let (pa, ia) = (w.vec3(&pos), w.indices(&idx));
        let n = match g.primitive {
            Primitive::Cuboid(c) => c.n_glass,
            Primitive::Cylinder(c) => c.n_glass,
            Primitive::Sphere(s) => s.n_glass,
        };
        materials.push(json!({
            "name": format!("{} glass", g.name),
            "pbrMetallicRoughness": { "baseColorFactor": [1.0, 1.0, 1.0, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.0 },
            "extensions": {
                "KHR_materials_transmission": { "transmissionFactor": 1.0 },
                "KHR_materials_ior": { "ior": n },
            },
        }));
        meshes.push(json!({
            "name": g.name,
            "primitives": [{ "attributes": { "POSITION": pa }, "indices": ia, "material": materials.len() - 1 }],
        }));
        nodes.push(json!({
            "name": g.name,
            "mesh": meshes.len() - 1,
            "translation": translation,
            "rotation": rotation,
            "extras": { "vitreous": extras },
        }));
    }
    let cam = &scene.camera;
    let right = cam.forward.cross(cam.up);
    let q = DQuat::from_mat3(&DMat3::from_cols(right, cam.up, -cam.forward));
    nodes.push(json!({
        "name": "camera",
        "camera": 0,
        "translation": cam.eye.to_array(),
        "rotation": [q.x, q.y, q.z, q.w],
    }));
    let bin = format!("{}.bin", scene.name);
    let doc = json!({
        "asset": { "version": "2.0", "generator": "vitreous assets" },
        "extensionsUsed": ["KHR_materials_unlit", "KHR_materials_transmission", "KHR_materials_ior"],
        "scene": 0,
        "scenes": [{
            "name": scene.name,
            "nodes": (0..nodes.len()).collect::<Vec<_>>(),
            "extras": { "vitreous": {
                "background": scene.background,
                "medium_ior": scene.medium_ior,
                "fresnel": match scene.fresnel {
                    FresnelModel::Exact => "exact",
                    FresnelModel::Schlick => "schlick",
                    FresnelModel::Off => "off",
                },
            } },
        }],
        "nodes": nodes,
        "cameras": [{ "type": "perspective", "perspective": { "yfov": cam.yfov, "znear": 0.01 } }],
        "meshes": meshes,
        "materials": materials,
        "textures": textures,
        "images": images,
        "samplers": [{ "magFilter": 9729, "minFilter": 9729, "wrapS": 10497, "wrapT": 10497 }],
        "accessors": w.accessors,
        "bufferViews": w.views,
        "buffers": [{ "uri": bin, "byteLength": w.data.len() }],
    });
    let bin_path = dir.join(&bin);
    std::fs::write(&bin_path, &w.data).map_err(io(&bin_path))?;
    let path = dir.join(format!("{}.gltf", scene.name));
    let text = serde_json::to_string_pretty(&doc).expect("serialisable");
    std::fs::write(&path, text).map_err(io(&path))?;
    Ok(path)
}

type Shape = (Vec<[f32; 3]>, Vec<u32>);

/// The node transform, the `extras.vitreous` object and a display mesh (in the node's frame).
fn glass_node(p: &Primitive) -> ([f64; 3], [f64; 4], Value, Shape) {
    match p {
        Primitive::Cuboid(c) => {
            let mut a = c.axes;
            // A left-handed frame cannot be a rotation: flip the third axis (the box is symmetric;
            // its faces 4 and 5 swap names).
            if a[0].cross(a[1]).dot(a[2]) < 0.0 {
                a[2] = -a[2];
            }
            let q = DQuat::from_mat3(&DMat3::from_cols(a[0], a[1], a[2]));
            let h = c.half;
            let extras = json!({ "glass": "cuboid", "half_extents": h, "ior": c.n_glass });
            let mut pos = Vec::new();
            for k in 0..8 {
                let s = |b: usize| if k & (1 << b) != 0 { 1.0 } else { -1.0 };
                pos.push([(s(0) * h[0]) as f32, (s(1) * h[1]) as f32, (s(2) * h[2]) as f32]);
            }
            let idx = vec![
                0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4, 2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1,
                3, 5, 3, 7, 5,
            ];
            (c.center.to_array(), [q.x, q.y, q.z, q.w], extras, (pos, idx))
        }
        Primitive::Cylinder(c) => {
            let q = DQuat::from_rotation_arc(DVec3::Y, c.axis);
            let mut extras =
                json!({ "glass": "cylinder", "radius": c.radius, "height": c.height, "ior": c.n_glass });
            if let Some(w) = c.wall {
                extras["wall"] = json!(w.thickness);
                extras["bottom"] = json!(w.bottom);
            }
            let seg = 48;
            let mut pos = Vec::new();
            let mut idx = Vec::new();
            for k in 0..seg {
                let a = k as f64 / seg as f64 * std::f64::consts::TAU;
                let (x, z) = ((c.radius * a.cos()) as f32, (c.radius * a.sin()) as f32);
                pos.push([x, 0.0, z]);
                pos.push([x, c.height as f32, z]);
                let (i, j) = (2 * k as u32, 2 * ((k + 1) % seg) as u32);
                idx.extend([i, j, i + 1, i + 1, j, j + 1]);
            }
            (c.base.to_array(), [q.x, q.y, q.z, q.w], extras, (pos, idx))
        }
        Primitive::Sphere(s) => {
            let extras = json!({ "glass": "sphere", "radius": s.radius, "ior": s.n_glass });
            let (rings, seg) = (12u32, 24u32);
            let mut pos = Vec::new();
            let mut idx = Vec::new();
            for i in 0..=rings {
                let t = i as f64 / rings as f64 * std::f64::consts::PI;
                for j in 0..seg {
                    let p = j as f64 / seg as f64 * std::f64::consts::TAU;
                    let r = s.radius;
                    pos.push([
                        (r * t.sin() * p.cos()) as f32,
                        (r * t.cos()) as f32,
                        (r * t.sin() * p.sin()) as f32,
                    ]);
                }
            }
            for i in 0..rings {
                for j in 0..seg {
                    let a = i * seg + j;
                    let b = i * seg + (j + 1) % seg;
                    idx.extend([a, a + seg, b, b, a + seg, b + seg]);
                }
            }
            (s.center.to_array(), [0.0, 0.0, 0.0, 1.0], extras, (pos, idx))
        }
    }
}

/// Accumulates the binary buffer, its views and accessors.
#[derive(Default)]
struct Writer {
    data: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
}

impl Writer {
    fn view(&mut self, bytes: &[u8], target: u32) -> usize {
        while self.data.len() % 4 != 0 {
            self.data.push(0);
        }
        let offset = self.data.len();
        self.data.extend_from_slice(bytes);
        self.views
            .push(json!({ "buffer": 0, "byteOffset": offset, "byteLength": bytes.len(), "target": target }));
        self.views.len() - 1
    }

    fn vec3(&mut self, v: &[[f32; 3]]) -> usize {
        let bytes: Vec<u8> = v.iter().flatten().flat_map(|x| x.to_le_bytes()).collect();
        let view = self.view(&bytes, 34962);
        let mut min = [f32::INFINITY; 3];
        let mut max = [f32::NEG_INFINITY; 3];
        for p in v {
            for k in 0..3 {
                min[k] = min[k].min(p[k]);
                max[k] = max[k].max(p[k]);
            }
        }
        self.accessors.push(json!({
            "bufferView": view, "componentType": 5126, "count": v.len(), "type": "VEC3", "min": min, "max": max,
        }));
        self.accessors.len() - 1
    }

    fn vec2(&mut self, v: &[[f32; 2]]) -> usize {
        let bytes: Vec<u8> = v.iter().flatten().flat_map(|x| x.to_le_bytes()).collect();
        let view = self.view(&bytes, 34962);
        self.accessors
            .push(json!({ "bufferView": view, "componentType": 5126, "count": v.len(), "type": "VEC2" }));
        self.accessors.len() - 1
    }

    fn indices(&mut self, v: &[u32]) -> usize {
        let bytes: Vec<u8> = v.iter().flat_map(|x| x.to_le_bytes()).collect();
        let view = self.view(&bytes, 34963);
        self.accessors
            .push(json!({ "bufferView": view, "componentType": 5125, "count": v.len(), "type": "SCALAR" }));
        self.accessors.len() - 1
    }
}
