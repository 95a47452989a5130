//! The exact per-pixel classification of the scene's glass on the GPU (`classify.wgsl`): boxes,
//! cylinders, balls and convex polyhedra, several at once (a path that meets a second primitive
//! is left out).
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

/// The radix of a primitive's class codes: 13 (a digit `2 face + reflect + 1` per event, faces 0
/// to 5), or `2 faces + 1` for a polyhedron of more than six faces (`classify.wgsl`'s `radix`).
pub fn radix(p: &Primitive) -> u32 {
    match p {
        Primitive::Polyhedron(q) if q.faces() > 6 => 2 * q.faces() as u32 + 1,
        _ => 13,
    }
}

/// The most events a class of a primitive of this radix can have on the GPU: its code,
/// `radix^events` at most, fits a `u32` (13: 8; a gem of 33 faces: 5; of 64: 4).
pub fn events_fitting(radix: u32) -> usize {
    (1..=DEEP_EVENTS as u32)
        .take_while(|&e| {
            (radix as u64)
                .checked_pow(e)
                .is_some_and(|c| c <= u32::MAX as u64)
        })
        .last()
        .unwrap_or(0) as usize
}

/// The code of a class key as the shader computes it: `sum_i (2 face + reflect + 1) radix^i`;
/// `None` past [`DEEP_EVENTS`], for a face the radix has no digit for, or past a `u32`.
pub fn code(key: &ClassKey, radix: u32) -> Option<u32> {
    if key.len() > DEEP_EVENTS {
        return None;
    }
    let mut c = 0u64;
    let mut p = 1u64;
    for (face, i) in key.events() {
        let digit = 2 * face as u64 + u64::from(i == Interaction::Reflect) + 1;
        if digit >= radix as u64 {
            return None;
        }
        c += digit * p;
        p *= radix as u64;
    }
    u32::try_from(c).ok()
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
    deep_slots: u32,
    min_weight: f32,
    background: u32,
    prims: u32,
    _pad1: u32,
}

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
}

/// The most glass primitives of a scene the GPU classifies (`MAX_PRIMS` of `glass_lib.wgsl`: a
/// uniform array of 14 KiB).
pub const MAX_PRIMS: usize = 128;
/// The most polyhedron face planes of a scene on the GPU, all its polyhedra together
/// (`MAX_PLANES` of `glass_lib.wgsl`: a uniform array of 16 KiB).
pub const MAX_PLANES: usize = 1024;

/// The primitives as the shaders read them, relative to the eye: one [`PrimU`] each, and every
/// polyhedron's face planes (`poly_planes`: the outward normal and `n . x` on the plane), each
/// padded with zeros to the shaders' uniform arrays ([`MAX_PRIMS`], [`MAX_PLANES`]).
pub struct PrimsU {
    /// [`MAX_PRIMS`] entries, the primitives' first.
    pub prims: Vec<PrimU>,
    /// [`MAX_PLANES`] entries, the polyhedra's planes first.
    pub planes: Vec<[f32; 4]>,
}

impl PrimsU {
    /// The primitives relative to the eye; [`GpuError::Limits`] past [`MAX_PRIMS`] primitives or
    /// [`MAX_PLANES`] planes.
    pub fn new(prims: &[Primitive], eye: DVec3) -> Result<Self, GpuError> {
        if prims.len() > MAX_PRIMS {
            return Err(GpuError::Limits(format!(
                "{} glass primitives: the GPU renderer takes at most {MAX_PRIMS}",
                prims.len()
            )));
        }
        let faces: usize = prims
            .iter()
            .map(|p| match p {
                Primitive::Polyhedron(q) => q.faces(),
                _ => 0,
            })
            .sum();
        if faces > MAX_PLANES {
            return Err(GpuError::Limits(format!(
                "{faces} polyhedron faces: the GPU renderer takes at most {MAX_PLANES} in a scene"
            )));
        }
        let mut planes: Vec<[f32; 4]> = Vec::new();
        let mut data: Vec<PrimU> = prims
            .iter()
            .map(|p| {
                let u = prim_u(p, eye, planes.len() as u32);
                if let Primitive::Polyhedron(q) = p {
                    planes.extend(q.planes().iter().map(|pl| {
                        let n = pl.normal;
                        [
                            n.x as f32,
                            n.y as f32,
                            n.z as f32,
                            (-pl.signed_distance(eye)) as f32,
                        ]
                    }));
                }
                u
            })
            .collect();
        data.resize(MAX_PRIMS, PrimU::zeroed());
        planes.resize(MAX_PLANES, [0.0; 4]);
        Ok(Self { prims: data, planes })
    }
}

/// The events of a primitive's listing past which the discovery looks for deeper classes
/// (`Prim.index.z` of `classify.wgsl`): a box's listing depth, a polyhedron's own
/// ([`vitreous_core::f64::Polyhedron::listing_depth`]); a cylinder's 1 (its listing has no class
/// that mixes walls and flat faces, of any length: every class of two events or more is looked
/// at, and the mixed ones kept, `prepare::DeepSearch`); 0 for a ball (nothing looked for).
pub fn listed_depth(p: &Primitive) -> usize {
    let listing = vitreous_core::ClassOptions::default().max_events;
    match p {
        Primitive::Cuboid(_) => listing,
        Primitive::Polyhedron(q) => vitreous_core::f64::Polyhedron::listing_depth(q.faces(), listing),
        Primitive::Cylinder(_) => 1,
        Primitive::Sphere(_) => 0,
    }
}

/// A primitive for the shaders, relative to the eye; a polyhedron's planes are to follow in
/// `poly_planes` from `first_plane` ([`PrimsU::new`] puts them there).
fn prim_u(p: &Primitive, eye: DVec3, first_plane: u32) -> PrimU {
    let v4 = |v: DVec3| [v.x as f32, v.y as f32, v.z as f32, 0.0];
    let listed = listed_depth(p) as f32;
    match p {
        Primitive::Cuboid(c) => PrimU {
            center: v4(c.center - eye),
            size: [c.half[0] as f32, c.half[1] as f32, c.half[2] as f32, 0.0],
            axis0: v4(c.axes[0]),
            axis1: v4(c.axes[1]),
            axis2: v4(c.axes[2]),
            shape: [0, 0, 0, 0],
            index: [c.n_glass as f32, c.n_medium as f32, listed, 0.0],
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
            index: [c.n_glass as f32, c.n_medium as f32, listed, 0.0],
        },
        Primitive::Sphere(b) => PrimU {
            center: v4(b.center - eye),
            size: [b.radius as f32, 0.0, 0.0, 0.0],
            axis0: [0.0; 4],
            axis1: [0.0; 4],
            axis2: [0.0; 4],
            shape: [2, 0, 0, 0],
            index: [b.n_glass as f32, b.n_medium as f32, 0.0, 0.0],
        },
        Primitive::Polyhedron(q) => PrimU {
            center: v4(q.center() - eye),
            size: [0.0; 4],
            axis0: [0.0; 4],
            axis1: [0.0; 4],
            axis2: [0.0; 4],
            shape: [
                3,
                q.faces() as u32,
                first_plane,
                if q.faces() > 6 { radix(p) } else { 0 },
            ],
            index: [q.n_glass as f32, q.n_medium as f32, listed, 0.0],
        },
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

/// Where the classifier sends the light of a branch cut at the event limit (still in the glass,
/// or in a cup, with a surface ahead): the core's `glass::classify` returns such a branch as not
/// escaped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CutBranches {
    /// To the class of the path so far, the renderer's choice: that class's layer draws what
    /// the branch's last segment meets (an object inside the glass or in a cup) and the
    /// background where it meets nothing.
    ToPrefix,
    /// To the background: the light that no class carries to its end (`undrawn::undrawn_light`).
    ToBackground,
}

/// The classifier's pipeline, a variant for the kinds of primitive and the Fresnel model.
pub struct GlassClassifier {
    pipeline: wgpu::ComputePipeline,
    variant: String,
}

impl GlassClassifier {
    /// Builds the variant for these primitives and this Fresnel model (the code for kinds the
    /// scene lacks, and the reflectance with Fresnel off, are compiled out).
    /// Cut branches go to the class of their path so far ([`CutBranches::ToPrefix`]).
    pub fn new(gpu: &Gpu, prims: &[Primitive], fresnel: FresnelModel) -> Self {
        Self::variant_of(gpu, prims, fresnel, false, CutBranches::ToPrefix)
    }

    /// [`GlassClassifier::new`] with the cut branches sent where `cut` says.
    pub fn with_cut(gpu: &Gpu, prims: &[Primitive], fresnel: FresnelModel, cut: CutBranches) -> Self {
        Self::variant_of(gpu, prims, fresnel, false, cut)
    }

    /// The discovery variant ([`GlassClassifier::discover`]; it records escaped branches only).
    pub fn discoverer(gpu: &Gpu, prims: &[Primitive], fresnel: FresnelModel) -> Self {
        Self::variant_of(gpu, prims, fresnel, true, CutBranches::ToPrefix)
    }

    fn variant_of(
        gpu: &Gpu,
        prims: &[Primitive],
        fresnel: FresnelModel,
        discover: bool,
        cut: CutBranches,
    ) -> Self {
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
            ("DISCOVER", if discover { 1.0 } else { 0.0 }),
            (
                "CUT_TO_PREFIX",
                if cut == CutBranches::ToPrefix { 1.0 } else { 0.0 },
            ),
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
                "classify.wgsl [{}; fresnel {fresnel:?}{}{}{}]",
                kinds.join(", "),
                if chain { "; chain" } else { "" },
                if discover { "; discovery" } else { "" },
                if cut == CutBranches::ToBackground {
                    "; cut branches to the background"
                } else {
                    ""
                }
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
        let depth = None;
        self.run_with(
            gpu,
            prims,
            camera,
            (width, height),
            slots,
            background,
            min_weight,
            depth,
            None,
        )
    }

    /// The light of every class deeper than its primitive's listing (boxes and polyhedra) that
    /// some ray of a `width x height` grid of `camera` takes, the rays followed to `depth`
    /// events: per primitive, the classes' keys and their summed weights over the grid's rays
    /// (a ray's whole light is 1), in no particular order. Runs the discovery variant
    /// ([`GlassClassifier::discoverer`]) and waits for it.
    #[allow(clippy::too_many_arguments)]
    pub fn discover(
        &self,
        gpu: &Gpu,
        prims: &[Primitive],
        camera: &Camera,
        (width, height): (u32, u32),
        depth: usize,
        min_weight: f32,
    ) -> Result<Vec<Vec<(ClassKey, f64)>>, GpuError> {
        let entries = FOUND * prims.len().max(1);
        let found = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("deep classes found"),
            size: (entries * 8) as u64,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        // The read-back's copy is submitted after the dispatch and waited for: no wait here.
        self.run_with(
            gpu,
            prims,
            camera,
            (width, height),
            &[],
            1,
            min_weight,
            Some(depth),
            Some(&found),
        )?;
        let words = read_u32(gpu, &found)?;
        Ok(prims
            .iter()
            .enumerate()
            .map(|(p, prim)| {
                let r = radix(prim);
                words[2 * FOUND * p..2 * FOUND * (p + 1)]
                    .chunks_exact(2)
                    .filter(|e| e[0] != 0)
                    .filter_map(|e| Some((key_of(e[0] - 1, r)?, e[1] as f64 / 65536.0)))
                    .collect()
            })
            .collect())
    }

    #[allow(clippy::too_many_arguments)]
    fn run_with(
        &self,
        gpu: &Gpu,
        prims: &[Primitive],
        camera: &Camera,
        (width, height): (u32, u32),
        slots: &[(usize, ClassKey, u32)],
        background: u32,
        min_weight: f32,
        depth: Option<usize>,
        found: Option<&wgpu::Buffer>,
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
        let radixes: Vec<u32> = prims.iter().map(radix).collect();
        for (p, key, slot) in slots {
            let r = radixes.get(*p).copied().unwrap_or(13);
            match code(key, r) {
                Some(c) if key.len() <= MAX_EVENTS && r == 13 => table[p * CODES + c as usize] = *slot,
                Some(c) => deep.push([*p as u32, c, *slot, 0]),
                None => {}
            }
        }
        // Branches are followed as deep as the deepest drawn class, and no deeper than a
        // polyhedron's codes fit.
        let drawn_depth = slots.iter().map(|s| s.1.len()).max().unwrap_or(0);
        let fitting = radixes
            .iter()
            .map(|&r| events_fitting(r))
            .min()
            .unwrap_or(DEEP_EVENTS);
        let depth = depth
            .unwrap_or(drawn_depth)
            .clamp(MAX_EVENTS, DEEP_EVENTS)
            .min(fitting);
        let (deep, deep_slots) = deep_table(&deep);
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
            deep_slots: deep_slots as u32,
            min_weight,
            background,
            prims: prims.len() as u32,
            _pad1: 0,
        };
        let data = PrimsU::new(prims, eye)?;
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
            contents: bytemuck::cast_slice(&data.prims),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let fb = dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("polyhedron planes"),
            contents: bytemuck::cast_slice(&data.planes),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let db = dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("deep classes"),
            contents: bytemuck::cast_slice(&deep),
            usage: wgpu::BufferUsages::STORAGE,
        });
        // Bound in every variant (`classify.wgsl`), written by the discovery's only.
        let none_found = found.is_none().then(|| {
            dev.create_buffer(&wgpu::BufferDescriptor {
                label: Some("no deep classes found"),
                size: 8,
                usage: wgpu::BufferUsages::STORAGE,
                mapped_at_creation: false,
            })
        });
        let found = found.or(none_found.as_ref()).expect("a buffer either way");
        let entries: Vec<wgpu::BindGroupEntry> = [&ub, &tb, &out, &pb, &db, &fb, found]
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

/// The entries of each primitive's region of the discovery's table (`FOUND` of `classify.wgsl`).
pub const FOUND: usize = 4096;

/// The class key of a code in a radix (the inverse of [`code`]; `None` for a digit 0, which no
/// code holds, or past the events a key holds).
pub fn key_of(code: u32, radix: u32) -> Option<ClassKey> {
    let mut events: Vec<(u8, Interaction)> = Vec::new();
    let mut c = code;
    while c > 0 {
        let d = c % radix;
        if d == 0 {
            return None;
        }
        let i = if (d - 1) % 2 == 1 {
            Interaction::Reflect
        } else {
            Interaction::Refract
        };
        events.push((u8::try_from((d - 1) / 2).ok()?, i));
        c /= radix;
    }
    ClassKey::from_events(&events)
}

/// The fewest entries of the table of deep classes (`params.deep_slots` of `classify.wgsl`).
pub const DEEP_SLOTS: usize = 128;

/// The table's hash of a class (as `deep_hash` in `classify.wgsl`), for a table of `slots`
/// entries (a power of two).
fn deep_hash(prim: u32, code: u32, slots: usize) -> usize {
    ((code ^ prim.wrapping_mul(0x9e37_79b9)).wrapping_mul(0x85eb_ca6b) >> 16) as usize & (slots - 1)
}

/// The deep classes `(prim, code, slot, 0)` (and every class of a polyhedron of more than six
/// faces) in an open-addressed table, probed linearly from their hash; empty entries have slot
/// `u32::MAX`. Its size: a power of two, at least [`DEEP_SLOTS`] and four times the classes.
fn deep_table(deep: &[[u32; 4]]) -> (Vec<[u32; 4]>, usize) {
    let size = (4 * deep.len()).next_power_of_two().max(DEEP_SLOTS);
    let mut table = vec![[u32::MAX; 4]; size];
    for e in deep {
        let mut k = deep_hash(e[0], e[1], size);
        while table[k][2] != u32::MAX {
            k = (k + 1) & (size - 1);
        }
        table[k] = *e;
    }
    (table, size)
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

    use super::super::wgsl_layout as wgsl;

    /// `Prim` (in `classify.wgsl` and `shoot.wgsl`, from `glass_lib.wgsl`) and `Params` have one
    /// layout on each side.
    #[test]
    fn rust_and_wgsl_agree_on_the_primitives_and_the_parameters() {
        for shader in ["classify.wgsl", "shoot.wgsl"] {
            let (size, members) = wgsl(shader, "Prim");
            assert_eq!(size as usize, std::mem::size_of::<PrimU>(), "Prim in {shader}");
            let at = |f: &str| members.iter().find(|m| m.0 == f).map(|m| m.1 as usize);
            assert_eq!(at("center"), Some(std::mem::offset_of!(PrimU, center)));
            assert_eq!(at("shape"), Some(std::mem::offset_of!(PrimU, shape)));
            assert_eq!(at("index"), Some(std::mem::offset_of!(PrimU, index)));
        }
        let (size, members) = wgsl("classify.wgsl", "Params");
        assert_eq!(size as usize, std::mem::size_of::<Params>());
        let at = |f: &str| members.iter().find(|m| m.0 == f).map(|m| m.1 as usize);
        assert_eq!(at("max_events"), Some(std::mem::offset_of!(Params, max_events)));
        assert_eq!(at("deep_slots"), Some(std::mem::offset_of!(Params, deep_slots)));
        assert_eq!(at("background"), Some(std::mem::offset_of!(Params, background)));
        assert_eq!(at("prims"), Some(std::mem::offset_of!(Params, prims)));
    }

    /// The uniform arrays hold [`MAX_PRIMS`] primitives and are padded to their size; one more
    /// is a clear error, not a shader reading past its array.
    #[test]
    fn the_primitives_fill_the_uniform_arrays_up_to_their_size() {
        use vitreous_core::Sphere;
        let ball = |k: usize| {
            Primitive::Sphere(
                Sphere::new(DVec3::new(3.0 * k as f64, 0.0, 0.0), 1.0, 1.5, 1.0).expect("a ball"),
            )
        };
        let most: Vec<Primitive> = (0..MAX_PRIMS).map(ball).collect();
        let u = PrimsU::new(&most, DVec3::ZERO).expect("fits");
        assert_eq!(u.prims.len(), MAX_PRIMS);
        assert_eq!(u.planes.len(), MAX_PLANES);
        assert_eq!(u.prims[MAX_PRIMS - 1].center[0], 3.0 * (MAX_PRIMS - 1) as f32);
        let too_many: Vec<Primitive> = (0..=MAX_PRIMS).map(ball).collect();
        let e = PrimsU::new(&too_many, DVec3::ZERO).err().expect("refused");
        assert!(e.to_string().contains("129 glass primitives"), "{e}");
        let lib = include_str!("../shaders/glass_lib.wgsl");
        assert!(lib.contains(&format!("const MAX_PRIMS: u32 = {MAX_PRIMS}u;")));
        assert!(lib.contains(&format!("const MAX_PLANES: u32 = {MAX_PLANES}u;")));
        let (size, _) = wgsl("classify.wgsl", "Prim");
        assert!(size as usize * MAX_PRIMS <= 16 * 1024 && 16 * MAX_PLANES <= 16 * 1024);
    }

    /// Codes as the shader computes them: base 13 for a box, a polyhedron's own radix past six
    /// faces, `None` where a code would pass a `u32`.
    #[test]
    fn class_codes_fit_their_radix() {
        let k = ClassKey::from_events(&[(5, Interaction::Refract), (0, Interaction::Reflect)]).unwrap();
        assert_eq!(code(&k, 13), Some(11 + 2 * 13));
        assert_eq!(code(&k, 99), Some(11 + 2 * 99));
        let wide = ClassKey::from_events(&[(40, Interaction::Refract)]).unwrap();
        assert_eq!(code(&wide, 13), None);
        assert_eq!(code(&wide, 99), Some(81));
        let long = ClassKey::from_events(&[(40, Interaction::Reflect); 5]).unwrap();
        assert_eq!(code(&long, 99), None);
        // The discovery reads codes back into keys.
        for (key, r) in [(k, 13), (k, 99), (wide, 99)] {
            assert_eq!(key_of(code(&key, r).unwrap(), r), Some(key));
        }
        assert_eq!(key_of(13, 13), None, "a digit 0 is no event");
        assert!(include_str!("../shaders/classify.wgsl").contains(&format!("const FOUND: u32 = {FOUND}u;")));
        assert_eq!(events_fitting(13), 8);
        assert_eq!(events_fitting(99), 4);
        assert_eq!(events_fitting(67), 5);
    }

    /// Probing as the shader does finds every class of a full table of deep classes at its slot,
    /// and an absent class at an empty entry.
    #[test]
    fn the_deep_table_finds_what_it_holds() {
        let deep: Vec<[u32; 4]> = (0..super::super::prepare::MAX_DEEP as u32)
            .map(|k| [k % 3, 28_561 * (k + 1) + 7 * k, k + 2, 0])
            .collect();
        let (table, size) = deep_table(&deep);
        let find = |prim: u32, code: u32| {
            let mut k = deep_hash(prim, code, size);
            for _ in 0..size {
                let e = table[k];
                if e[2] == u32::MAX || (e[0] == prim && e[1] == code) {
                    return e[2];
                }
                k = (k + 1) & (size - 1);
            }
            u32::MAX
        };
        for e in &deep {
            assert_eq!(find(e[0], e[1]), e[2]);
        }
        assert_eq!(find(5, 123), u32::MAX);
        // A table for a gem's thousand classes grows, a quarter full.
        let many: Vec<[u32; 4]> = (0..1000u32).map(|k| [0, 67 * k + 1, k + 2, 0]).collect();
        let (big, size) = deep_table(&many);
        assert_eq!(size, 4096);
        assert_eq!(big.iter().filter(|e| e[2] != u32::MAX).count(), 1000);
    }
}
