//! The exact per-pixel classification of the scene's glass on the GPU (`classify.wgsl`): boxes,
//! cylinders and balls, several at once (a path that meets a second primitive is left out).
use bytemuck::Zeroable;
use glam::DVec3;
use vitreous_core::{ClassKey, FresnelModel, Interaction};
use wgpu::util::DeviceExt;

use super::{Gpu, GpuError};
use crate::scene::{Camera, Primitive};

/// Entries per pixel in the packed class weights.
pub const PARTS: usize = 8;
/// The most events of the classes in the direct code table.
pub const MAX_EVENTS: usize = 4;
/// The most events the GPU classifier follows (classes of 5 to 8 events are looked up in a hash
/// table).
pub const DEEP_EVENTS: usize = 8;
/// The size of the class-code table (13^4).
pub const CODES: usize = 28_561;

/// The code of a class key as the shader computes it: `sum_i (2 face + reflect + 1) 13^i`.
pub fn code(key: &ClassKey) -> Option<usize> {
    if key.len() > DEEP_EVENTS {
        return None;
    }
    let mut c = 0usize;
    let mut p = 1usize;
    for (face, i) in key.events() {
        if face as usize >= GPU_FACES {
            return None;
        }
        c += (2 * face as usize + usize::from(i == Interaction::Reflect) + 1) * p;
        p *= 13;
    }
    Some(c)
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Params {
    forward: [f32; 4],
    right: [f32; 4],
    up: [f32; 4],
    width: u32,
    height: u32,
    max_events: u32,
    _pad0: u32,
    min_weight: f32,
    background: u32,
    prims: u32,
    _pad1: u32,
}

/// The most faces of a polyhedron the GPU classifies: a class's code has a base-13 digit per
/// event, `2 face + reflect + 1`, for faces 0 to 5 (a box's six, a prism's five).
pub const GPU_FACES: usize = 6;

/// One primitive as `glass_lib.wgsl` reads it (relative to the eye).
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub struct PrimU {
    center: [f32; 4],
    size: [f32; 4],
    axis0: [f32; 4],
    axis1: [f32; 4],
    axis2: [f32; 4],
    shape: [u32; 4],
    index: [f32; 4],
    /// A polyhedron's face planes: the outward normal and `n . x` on the plane, relative to the eye.
    planes: [[f32; 4]; GPU_FACES],
}

/// A primitive for the shaders, relative to the eye.
pub fn prim_u(p: &Primitive, eye: DVec3) -> PrimU {
    let v4 = |v: DVec3| [v.x as f32, v.y as f32, v.z as f32, 0.0];
    match p {
        Primitive::Cuboid(c) => PrimU {
            center: v4(c.center - eye),
            size: [c.half[0] as f32, c.half[1] as f32, c.half[2] as f32, 0.0],
            axis0: v4(c.axes[0]),
            axis1: v4(c.axes[1]),
            axis2: v4(c.axes[2]),
            shape: [0, 0, 0, 0],
            index: [c.n_glass as f32, c.n_medium as f32, 0.0, 0.0],
            planes: [[0.0; 4]; GPU_FACES],
        },
        Primitive::Cylinder(c) => PrimU {
            center: v4(c.base - eye),
            size: [
                c.radius as f32,
                c.height as f32,
                c.inner_radius() as f32,
                c.wall.map_or(0.0, |w| w.bottom) as f32,
            ],
            axis0: v4(c.axis),
            axis1: [0.0; 4],
            axis2: [0.0; 4],
            shape: [1, u32::from(c.wall.is_some()), 0, 0],
            index: [c.n_glass as f32, c.n_medium as f32, 0.0, 0.0],
            planes: [[0.0; 4]; GPU_FACES],
        },
        Primitive::Sphere(b) => PrimU {
            center: v4(b.center - eye),
            size: [b.radius as f32, 0.0, 0.0, 0.0],
            axis0: [0.0; 4],
            axis1: [0.0; 4],
            axis2: [0.0; 4],
            shape: [2, 0, 0, 0],
            index: [b.n_glass as f32, b.n_medium as f32, 0.0, 0.0],
            planes: [[0.0; 4]; GPU_FACES],
        },
        Primitive::Polyhedron(q) => {
            let mut planes = [[0.0; 4]; GPU_FACES];
            for (out, pl) in planes.iter_mut().zip(q.planes()) {
                let n = pl.normal;
                *out = [
                    n.x as f32,
                    n.y as f32,
                    n.z as f32,
                    (-pl.signed_distance(eye)) as f32,
                ];
            }
            PrimU {
                center: v4(q.center() - eye),
                size: [0.0; 4],
                axis0: [0.0; 4],
                axis1: [0.0; 4],
                axis2: [0.0; 4],
                shape: [3, q.faces().min(GPU_FACES) as u32, 0, 0],
                index: [q.n_glass as f32, q.n_medium as f32, 0.0, 0.0],
                planes,
            }
        }
    }
}

/// Which kinds of primitive there are: box, cylinder, ball, polyhedron.
pub fn kinds(prims: &[Primitive]) -> [bool; 4] {
    let mut k = [false; 4];
    for p in prims {
        k[match p {
            Primitive::Cuboid(_) => 0,
            Primitive::Cylinder(_) => 1,
            Primitive::Sphere(_) => 2,
            Primitive::Polyhedron(_) => 3,
        }] = true;
    }
    k
}

/// The override constants of `glass_lib.wgsl` for these primitives.
pub fn kind_constants(prims: &[Primitive]) -> [(&'static str, f64); 4] {
    let [b, c, s, p] = kinds(prims).map(|x| if x { 1.0 } else { 0.0 });
    [
        ("HAS_BOX", b),
        ("HAS_CYLINDER", c),
        ("HAS_BALL", s),
        ("HAS_POLYHEDRON", p),
    ]
}

/// The classifier's pipeline, a variant for the kinds of primitive and the Fresnel model.
pub struct GlassClassifier {
    pipeline: wgpu::ComputePipeline,
    variant: String,
}

impl GlassClassifier {
    /// Builds the variant for these primitives and this Fresnel model (the code for kinds the
    /// scene lacks, and the reflectance with Fresnel off, are compiled out).
    pub fn new(gpu: &Gpu, prims: &[Primitive], fresnel: FresnelModel) -> Self {
        let has = |k: usize| kinds(prims)[k];
        let model = match fresnel {
            FresnelModel::Exact => 0,
            FresnelModel::Schlick => 1,
            FresnelModel::Off => 2,
        };
        let [b, c, s, q] = kind_constants(prims);
        // Convex glass only (no hollow cylinder): the tree is a chain, followed without a stack.
        let chain = prims.iter().all(super::prepare::is_solid);
        let constants = [
            b,
            c,
            s,
            q,
            ("FRESNEL", model as f64),
            ("CHAIN", if chain { 1.0 } else { 0.0 }),
            ("SEVERAL", if prims.len() > 1 { 1.0 } else { 0.0 }),
            ("DEEP_SLOTS", DEEP_SLOTS as f64),
        ];
        let kinds: Vec<&str> = ["box", "cylinder", "ball", "polyhedron"]
            .into_iter()
            .enumerate()
            .filter(|(k, _)| has(*k))
            .map(|(_, n)| n)
            .collect();
        Self {
            pipeline: gpu.compute_variant("classify.wgsl", &constants),
            variant: format!(
                "classify.wgsl [{}; fresnel {fresnel:?}{}]",
                kinds.join(", "),
                if chain { "; chain" } else { "" }
            ),
        }
    }

    /// The variant, in words.
    pub fn variant(&self) -> &str {
        &self.variant
    }

    /// Classifies the `width x height` pixels of `camera` through the primitives into a storage
    /// buffer of `PARTS` packed entries per pixel. `slots` gives each drawn class's slot, by
    /// primitive and key; `background` is the slot of light no drawn class carries (and of paths
    /// that go on to a second primitive). Returns the buffer and the submission to wait for.
    #[allow(clippy::too_many_arguments)]
    pub fn run(
        &self,
        gpu: &Gpu,
        prims: &[Primitive],
        camera: &Camera,
        width: u32,
        height: u32,
        slots: &[(usize, ClassKey, u32)],
        background: u32,
        min_weight: f32,
    ) -> Result<(wgpu::Buffer, wgpu::SubmissionIndex), GpuError> {
        let size = (width as u64) * (height as u64) * PARTS as u64 * 4;
        if size > gpu.device.limits().max_storage_buffer_binding_size {
            return Err(GpuError::Limits(format!("class weights: {size} bytes")));
        }
        let out = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("class weights"),
            size,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let mut table = vec![u32::MAX; CODES * prims.len().max(1)];
        let mut deep: Vec<[u32; 4]> = Vec::new();
        for (p, key, slot) in slots {
            match code(key) {
                Some(c) if key.len() <= MAX_EVENTS => table[p * CODES + c] = *slot,
                Some(c) => deep.push([*p as u32, c as u32, *slot, 0]),
                None => {}
            }
        }
        // Branches are followed as deep as the deepest drawn class.
        let depth = if deep.is_empty() { MAX_EVENTS } else { DEEP_EVENTS };
        let deep = deep_table(&deep);
        let eye = camera.eye;
        let v4 = |v: DVec3| [v.x as f32, v.y as f32, v.z as f32, 0.0];
        let t = (0.5 * camera.yfov).tan();
        let right = camera.forward.cross(camera.up) * t * (width as f64 / height as f64);
        let params = Params {
            forward: v4(camera.forward),
            right: v4(right),
            up: v4(camera.up * t),
            width,
            height,
            max_events: depth as u32,
            _pad0: 0,
            min_weight,
            background,
            prims: prims.len() as u32,
            _pad1: 0,
        };
        let mut data: Vec<PrimU> = prims.iter().map(|p| prim_u(p, eye)).collect();
        if data.is_empty() {
            data.push(PrimU::zeroed());
        }
        let dev = &gpu.device;
        let ub = dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("classify params"),
            contents: bytemuck::bytes_of(&params),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let tb = dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("class codes"),
            contents: bytemuck::cast_slice(&table),
            usage: wgpu::BufferUsages::STORAGE,
        });
        let pb = dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("primitives"),
            contents: bytemuck::cast_slice(&data),
            usage: wgpu::BufferUsages::STORAGE,
        });
        let db = dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("deep classes"),
            contents: bytemuck::cast_slice(&deep),
            usage: wgpu::BufferUsages::STORAGE,
        });
        let entries: Vec<wgpu::BindGroupEntry> = [&ub, &tb, &out, &pb, &db]
            .iter()
            .enumerate()
            .map(|(i, b)| wgpu::BindGroupEntry {
                binding: i as u32,
                resource: b.as_entire_binding(),
            })
            .collect();
        let bind = dev.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("classify"),
            layout: &self.pipeline.get_bind_group_layout(0),
            entries: &entries,
        });
        let mut enc = dev.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("classify"),
        });
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("classify"),
                timestamp_writes: None,
            });
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &bind, &[]);
            pass.dispatch_workgroups(width.div_ceil(8), height.div_ceil(8), 1);
        }
        let index = gpu.queue.submit([enc.finish()]);
        Ok((out, index))
    }
}

/// The entries of the shader's table of deep classes (the override `DEEP_SLOTS` of
/// `classify.wgsl`, set from here).
pub const DEEP_SLOTS: usize = 128;

/// The table's hash of a class (as `deep_hash` in `classify.wgsl`).
fn deep_hash(prim: u32, code: u32) -> usize {
    ((code ^ prim.wrapping_mul(0x9e37_79b9)).wrapping_mul(0x85eb_ca6b) >> 16) as usize % DEEP_SLOTS
}

/// The deep classes `(prim, code, slot, 0)` in an open-addressed table, probed linearly from
/// their hash; empty entries have slot `u32::MAX`. At most `DEEP_SLOTS / 4` classes
/// ([`super::prepare::MAX_DEEP`]).
fn deep_table(deep: &[[u32; 4]]) -> Vec<[u32; 4]> {
    let mut table = vec![[u32::MAX; 4]; DEEP_SLOTS];
    for e in deep.iter().take(DEEP_SLOTS - 1) {
        let mut k = deep_hash(e[0], e[1]);
        while table[k][2] != u32::MAX {
            k = (k + 1) % DEEP_SLOTS;
        }
        table[k] = *e;
    }
    table
}

/// Reads a buffer of `u32` back.
pub fn read_u32(gpu: &Gpu, buffer: &wgpu::Buffer) -> Result<Vec<u32>, GpuError> {
    let size = buffer.size();
    let read = gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("read-back"),
        size,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut enc = gpu
        .device
        .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("read") });
    enc.copy_buffer_to_buffer(buffer, 0, &read, 0, size);
    let index = gpu.queue.submit([enc.finish()]);
    gpu.read_mapped_after(&read, Some(index))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Probing as the shader does finds every class of a full table of deep classes at its slot,
    /// and an absent class at an empty entry.
    #[test]
    fn the_deep_table_finds_what_it_holds() {
        let deep: Vec<[u32; 4]> = (0..super::super::prepare::MAX_DEEP as u32)
            .map(|k| [k % 3, 28_561 * (k + 1) + 7 * k, k + 2, 0])
            .collect();
        let table = deep_table(&deep);
        let find = |prim: u32, code: u32| {
            let mut k = deep_hash(prim, code);
            for _ in 0..DEEP_SLOTS {
                let e = table[k];
                if e[2] == u32::MAX || (e[0] == prim && e[1] == code) {
                    return e[2];
                }
                k = (k + 1) % DEEP_SLOTS;
            }
            u32::MAX
        };
        for e in &deep {
            assert_eq!(find(e[0], e[1]), e[2]);
        }
        assert_eq!(find(5, 123), u32::MAX);
        const { assert!(super::super::prepare::MAX_DEEP * 4 <= DEEP_SLOTS) };
    }
}
