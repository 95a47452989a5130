use std::path::{Path, PathBuf};

use glam::{DMat3, DQuat, DVec3};
use serde_json::{Value, json};
use vitreous_core::FresnelModel;

use crate::SceneError;
use crate::display_mesh::DisplayMesh;
use crate::scene::{Primitive, Scene};

/// Writes a scene as glTF 2.0: `DIR/NAME.gltf`, its buffer `NAME.bin` and textures `NAME-K.png`.
/// Meshes are written in world coordinates; each glass primitive is a node placed by its transform,
/// with `extras.vitreous` holding the primitive in the node's frame, and a closed, outward-wound
/// mesh with normals (`display_mesh.rs`) and a transmissive material (KHR_materials_transmission,
/// KHR_materials_ior, KHR_materials_volume with the glass's thickness) so that other viewers show
/// glass there.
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
        let GlassNode {
            translation,
            rotation,
            extras,
            mesh,
            thickness,
            n,
        } = glass_node(&g.primitive);
        let (pa, na, ia) = (
            w.vec3(&mesh.positions),
            w.vec3(&mesh.normals),
            w.indices(&mesh.indices),
        );
        materials.push(json!({
            "name": format!("{} glass", g.name),
            "pbrMetallicRoughness": { "baseColorFactor": [1.0, 1.0, 1.0, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.0 },
            "extensions": {
                "KHR_materials_transmission": { "transmissionFactor": 1.0 },
                "KHR_materials_ior": { "ior": n },
                "KHR_materials_volume": { "thicknessFactor": thickness },
            },
        }));
        meshes.push(json!({
            "name": g.name,
            "primitives": [{
                "attributes": { "POSITION": pa, "NORMAL": na },
                "indices": ia,
                "material": materials.len() - 1,
            }],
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
        "extensionsUsed": [
            "KHR_materials_unlit",
            "KHR_materials_transmission",
            "KHR_materials_ior",
            "KHR_materials_volume",
        ],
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

/// A glass primitive as a glTF node: its transform, `extras.vitreous`, what other viewers show.
struct GlassNode {
    translation: [f64; 3],
    /// A quaternion, x y z w.
    rotation: [f64; 4],
    /// The primitive in the node's frame.
    extras: Value,
    /// The display mesh, in the node's frame.
    mesh: DisplayMesh,
    /// The glass's thickness for `KHR_materials_volume`: a solid's smallest width, a wall's
    /// thickness.
    thickness: f64,
    /// The glass's index.
    n: f64,
}

fn glass_node(p: &Primitive) -> GlassNode {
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
            GlassNode {
                translation: c.center.to_array(),
                rotation: [q.x, q.y, q.z, q.w],
                extras: json!({ "glass": "cuboid", "half_extents": h, "ior": c.n_glass }),
                mesh: DisplayMesh::cuboid(h),
                thickness: 2.0 * h[0].min(h[1]).min(h[2]),
                n: c.n_glass,
            }
        }
        Primitive::Cylinder(c) => {
            let q = DQuat::from_rotation_arc(DVec3::Y, c.axis);
            let mut extras =
                json!({ "glass": "cylinder", "radius": c.radius, "height": c.height, "ior": c.n_glass });
            if let Some(w) = c.wall {
                extras["wall"] = json!(w.thickness);
                extras["bottom"] = json!(w.bottom);
            }
            GlassNode {
                translation: c.base.to_array(),
                rotation: [q.x, q.y, q.z, q.w],
                extras,
                mesh: DisplayMesh::cylinder(c.radius, c.height, c.wall),
                thickness: c.wall.map_or(2.0 * c.radius, |w| w.thickness),
                n: c.n_glass,
            }
        }
        Primitive::Sphere(s) => GlassNode {
            translation: s.center.to_array(),
            rotation: [0.0, 0.0, 0.0, 1.0],
            extras: json!({ "glass": "sphere", "radius": s.radius, "ior": s.n_glass }),
            mesh: DisplayMesh::sphere(s.radius),
            thickness: 2.0 * s.radius,
            n: s.n_glass,
        },
        Primitive::Polyhedron(p) => {
            // About its inner point: each plane as its point nearest that point and its normal.
            let c = p.center();
            let planes: Vec<[f64; 6]> = p
                .planes()
                .iter()
                .map(|pl| {
                    let q = -pl.signed_distance(c) * pl.normal;
                    [q.x, q.y, q.z, pl.normal.x, pl.normal.y, pl.normal.z]
                })
                .collect();
            let faces: Vec<Vec<DVec3>> = p
                .face_polygons()
                .into_iter()
                .map(|f| f.into_iter().map(|x| x - c).collect())
                .collect();
            let normals: Vec<DVec3> = p.planes().iter().map(|pl| pl.normal).collect();
            // The smallest width: across each face, to the farthest corner behind it.
            let corners = p.corners();
            let thickness = p
                .planes()
                .iter()
                .map(|pl| {
                    corners
                        .iter()
                        .map(|k| -pl.signed_distance(k.point))
                        .fold(0.0, f64::max)
                })
                .fold(f64::INFINITY, f64::min);
            GlassNode {
                translation: c.to_array(),
                rotation: [0.0, 0.0, 0.0, 1.0],
                extras: json!({ "glass": "polyhedron", "planes": planes, "ior": p.n_glass }),
                mesh: DisplayMesh::polygons(&faces, &normals),
                thickness,
                n: p.n_glass,
            }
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
