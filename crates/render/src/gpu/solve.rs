//! The compute pass that solves the virtual vertices of the parallel-stack classes.
use glam::DVec3;
use wgpu::util::DeviceExt;

use super::{Gpu, GpuError};

/// The floats of one class for `stack.wgsl`.
pub const CLASS_FLOATS: usize = 48;

/// One class of parallel planes after unfolding, in coordinates relative to the eye, as the
/// shader reads it: the mirror map, the stack's normal, the planes' distances, the indices.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StackClass(pub [f32; CLASS_FLOATS]);

impl StackClass {
    /// The class of a path from `eye`, if its unfolded planes are parallel (else the non-parallel
    /// chain solver applies, on the CPU for now), at most 15 refract, and all of it is finite in f32.
    pub fn from_path(path: &vitreous_core::f64::Path, eye: DVec3) -> Option<Self> {
        let f = |m: DVec3| path.unfold(m + eye).point - eye;
        let u0 = path.unfold(eye);
        let k = u0.refractions;
        if k == 0 || k > 15 || !u0.is_parallel() {
            return None;
        }
        let b = f(DVec3::ZERO);
        let cols = [f(DVec3::X) - b, f(DVec3::Y) - b, f(DVec3::Z) - b];
        let mut u = u0.planes[0].normal;
        if (u0.planes[0].point - eye).dot(u) < 0.0 {
            u = -u;
        }
        let mut d = [0f32; CLASS_FLOATS];
        for (i, c) in cols.iter().enumerate() {
            d[3 * i] = c.x as f32;
            d[3 * i + 1] = c.y as f32;
            d[3 * i + 2] = c.z as f32;
        }
        d[9..12].copy_from_slice(&b.as_vec3().to_array());
        d[12..15].copy_from_slice(&u.as_vec3().to_array());
        d[15] = k as f32;
        for j in 0..k {
            d[16 + j] = (u0.planes[j].point - eye).dot(u) as f32;
        }
        for j in 0..=k {
            d[32 + j] = u0.indices[j] as f32;
        }
        // Non-finite geometry, indices that are not positive, or values beyond f32's range have no
        // class to solve.
        let indices_valid = u0.indices[..=k].iter().all(|n| *n > 0.0);
        (indices_valid && d.iter().all(|x| x.is_finite())).then_some(Self(d))
    }
}

/// The stack solver's pipeline.
pub struct StackSolver {
    pipeline: wgpu::ComputePipeline,
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Params {
    vertices: u32,
    classes: u32,
    max_iterations: u32,
    _pad: u32,
}

impl StackSolver {
    /// Builds the pipeline.
    pub fn new(gpu: &Gpu) -> Self {
        Self {
            pipeline: gpu.compute_pipeline("stack.wgsl"),
        }
    }

    /// Records the solve of `vertices` points for `classes` classes into `enc`: the buffers are the
    /// points (`vec4` each), the classes' data ([`StackClass`]), the output (`vec4` per slot and
    /// vertex) and each class's output slot (`u32`).
    #[allow(clippy::too_many_arguments)]
    pub fn encode(
        &self,
        gpu: &Gpu,
        enc: &mut wgpu::CommandEncoder,
        vertices: u32,
        classes: u32,
        max_iterations: u32,
        points: &wgpu::Buffer,
        class_data: &wgpu::Buffer,
        out: &wgpu::Buffer,
        class_slots: &wgpu::Buffer,
        timestamps: Option<wgpu::ComputePassTimestampWrites<'_>>,
    ) {
        let params = Params {
            vertices,
            classes,
            max_iterations,
            _pad: 0,
        };
        let buffers = [points, class_data, out, class_slots];
        dispatch(
            gpu,
            enc,
            &self.pipeline,
            "stack solver",
            &params,
            &buffers,
            timestamps,
        );
    }

    /// Solves every point (relative to the eye) for every class: `out[c * points + v]` is
    /// `V.xyz` (relative to the eye) and the status code in `w` (0 solved).
    pub fn solve(
        &self,
        gpu: &Gpu,
        classes: &[StackClass],
        points: &[[f32; 3]],
        max_iterations: u32,
    ) -> Result<Vec<[f32; 4]>, GpuError> {
        if classes.is_empty() || points.is_empty() {
            return Ok(Vec::new());
        }
        let groups = points.len().div_ceil(64);
        let limits = gpu.device.limits();
        let out_size = (classes.len() * points.len() * 16) as u64;
        if groups > limits.max_compute_workgroups_per_dimension as usize
            || classes.len() > limits.max_compute_workgroups_per_dimension as usize
            || out_size > limits.max_storage_buffer_binding_size
            || out_size > limits.max_buffer_size
        {
            return Err(GpuError::Limits(format!(
                "{} points x {} classes ({} bytes of output)",
                points.len(),
                classes.len(),
                out_size
            )));
        }
        let dev = &gpu.device;
        let params = Params {
            vertices: points.len() as u32,
            classes: classes.len() as u32,
            max_iterations,
            _pad: 0,
        };
        let pts: Vec<[f32; 4]> = points.iter().map(|p| [p[0], p[1], p[2], 0.0]).collect();
        let cls: Vec<f32> = classes.iter().flat_map(|c| c.0).collect();
        let ub = dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("params"),
            contents: bytemuck::bytes_of(&params),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let pb = dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("points"),
            contents: bytemuck::cast_slice(&pts),
            usage: wgpu::BufferUsages::STORAGE,
        });
        let cb = dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("classes"),
            contents: bytemuck::cast_slice(&cls),
            usage: wgpu::BufferUsages::STORAGE,
        });
        let ob = dev.create_buffer(&wgpu::BufferDescriptor {
            label: Some("virtual vertices"),
            size: out_size,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let rb = dev.create_buffer(&wgpu::BufferDescriptor {
            label: Some("read-back"),
            size: out_size,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let ids: Vec<u32> = (0..classes.len() as u32).collect();
        let sb = dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("class slots"),
            contents: bytemuck::cast_slice(&ids),
            usage: wgpu::BufferUsages::STORAGE,
        });
        let layout = self.pipeline.get_bind_group_layout(0);
        let bind = dev.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("stack solver"),
            layout: &layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 4,
                    resource: sb.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: ub.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: pb.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: cb.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: ob.as_entire_binding(),
                },
            ],
        });
        let mut enc = dev.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("solve") });
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("stack solver"),
                timestamp_writes: None,
            });
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &bind, &[]);
            pass.dispatch_workgroups(groups as u32, classes.len() as u32, 1);
        }
        enc.copy_buffer_to_buffer(&ob, 0, &rb, 0, out_size);
        gpu.queue.submit([enc.finish()]);
        gpu.read_mapped_as(&rb)
    }
}

/// The words of one class for `shoot.wgsl`.
pub const SHOOT_WORDS: usize = 12;

/// One class for the shooting solver: its output slot, its primitive, its events.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ShootClass(pub [u32; SHOOT_WORDS]);

impl ShootClass {
    /// The class of primitive `prim` with `key` (at most 8 events), drawn into `slot`.
    pub fn new(slot: u32, prim: usize, key: &vitreous_core::ClassKey) -> Option<Self> {
        if key.is_empty() || key.len() > SHOOT_WORDS - 4 {
            return None;
        }
        let mut w = [0u32; SHOOT_WORDS];
        w[0] = slot;
        w[1] = prim as u32;
        w[2] = key.len() as u32;
        for (i, (surface, how)) in key.events().enumerate() {
            w[4 + i] = surface as u32 | u32::from(how == vitreous_core::Interaction::Reflect) << 8;
        }
        Some(Self(w))
    }
}

/// The shooting solver's pipeline (`shoot.wgsl`): a variant for the scene's kinds of primitive.
pub struct ShootSolver {
    pipeline: wgpu::ComputePipeline,
}

impl ShootSolver {
    /// Builds the variant for these primitives.
    pub fn new(gpu: &Gpu, prims: &[crate::scene::Primitive]) -> Self {
        Self {
            pipeline: gpu.compute_variant("shoot.wgsl", &super::classify::kind_constants(prims)),
        }
    }

    /// Records the refinement of `vertices` points for `classes` classes into `enc`, in place in
    /// `out` (`vec4` per slot and vertex, the start and the answer): the buffers are the points
    /// (`vec4`), the classes ([`ShootClass`]), the primitives and the polyhedra's planes
    /// ([`super::classify::PrimsU`]).
    #[allow(clippy::too_many_arguments)]
    pub fn encode(
        &self,
        gpu: &Gpu,
        enc: &mut wgpu::CommandEncoder,
        vertices: u32,
        classes: u32,
        max_iterations: u32,
        points: &wgpu::Buffer,
        class_data: &wgpu::Buffer,
        out: &wgpu::Buffer,
        prims: &wgpu::Buffer,
        poly_planes: &wgpu::Buffer,
        timestamps: Option<wgpu::ComputePassTimestampWrites<'_>>,
    ) {
        let params = Params {
            vertices,
            classes,
            max_iterations,
            _pad: 0,
        };
        let buffers = [points, class_data, out, prims, poly_planes];
        dispatch(
            gpu,
            enc,
            &self.pipeline,
            "shooting solver",
            &params,
            &buffers,
            timestamps,
        );
    }
}

/// Records one dispatch of a per-(vertex, class) solver: `params` at binding 0, then `buffers` at
/// bindings 1.., a workgroup of 64 vertices by one class.
fn dispatch(
    gpu: &Gpu,
    enc: &mut wgpu::CommandEncoder,
    pipeline: &wgpu::ComputePipeline,
    label: &str,
    params: &Params,
    buffers: &[&wgpu::Buffer],
    timestamps: Option<wgpu::ComputePassTimestampWrites<'_>>,
) {
    let ub = gpu.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some(label),
        contents: bytemuck::bytes_of(params),
        usage: wgpu::BufferUsages::UNIFORM,
    });
    let entries: Vec<wgpu::BindGroupEntry> = std::iter::once(&ub)
        .chain(buffers.iter().copied())
        .enumerate()
        .map(|(i, b)| wgpu::BindGroupEntry {
            binding: i as u32,
            resource: b.as_entire_binding(),
        })
        .collect();
    let bind = gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some(label),
        layout: &pipeline.get_bind_group_layout(0),
        entries: &entries,
    });
    let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
        label: Some(label),
        timestamp_writes: timestamps,
    });
    pass.set_pipeline(pipeline);
    pass.set_bind_group(0, &bind, &[]);
    pass.dispatch_workgroups(params.vertices.div_ceil(64), params.classes, 1);
}
