//! The exact per-pixel classification of a glass box on the GPU (`classify.wgsl`).
use glam::DVec3;
use vitreous_core::f64::Cuboid;
use vitreous_core::{ClassKey, FresnelModel, Interaction};
use wgpu::util::DeviceExt;

use super::{Gpu, GpuError};
use crate::scene::Camera;

/// Entries per pixel in the packed class weights.
pub const PARTS: usize = 8;
/// The most events the GPU classifier enumerates.
pub const MAX_EVENTS: usize = 4;
/// The size of the class-code table (13^4).
pub const CODES: usize = 28_561;

/// The code of a class key as the shader computes it: `sum_i (2 face + reflect + 1) 13^i`.
pub fn code(key: &ClassKey) -> Option<usize> {
    if key.len() > MAX_EVENTS {
        return None;
    }
    let mut c = 0usize;
    let mut p = 1usize;
    for (face, i) in key.events() {
        c += (2 * face as usize + usize::from(i == Interaction::Reflect) + 1) * p;
        p *= 13;
    }
    Some(c)
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Params {
    center: [f32; 4],
    half: [f32; 4],
    axis0: [f32; 4],
    axis1: [f32; 4],
    axis2: [f32; 4],
    forward: [f32; 4],
    right: [f32; 4],
    up: [f32; 4],
    width: u32,
    height: u32,
    max_events: u32,
    fresnel: u32,
    n_glass: f32,
    n_medium: f32,
    min_weight: f32,
    background: u32,
}

/// The classifier's pipeline.
pub struct BoxClassifier {
    pipeline: wgpu::ComputePipeline,
}

impl BoxClassifier {
    /// Builds the pipeline.
    pub fn new(gpu: &Gpu) -> Self {
        Self {
            pipeline: gpu.compute_pipeline("classify.wgsl"),
        }
    }

    /// Classifies the `width x height` pixels of `camera` through `cube` into a storage buffer of
    /// `PARTS` packed entries per pixel. `slot_of(key)` gives a drawn class's slot;
    /// `background` is the slot of light no drawn class carries. Coordinates relative to the eye.
    #[allow(clippy::too_many_arguments)]
    pub fn run(
        &self,
        gpu: &Gpu,
        cube: &Cuboid,
        camera: &Camera,
        width: u32,
        height: u32,
        slots: &[(ClassKey, u32)],
        background: u32,
        fresnel: FresnelModel,
        min_weight: f32,
    ) -> Result<wgpu::Buffer, GpuError> {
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
        self.run_into(
            gpu, cube, camera, width, height, slots, background, fresnel, min_weight, &out, None,
        );
        Ok(out)
    }

    /// [`BoxClassifier::run`] into a buffer of the caller's (at least `width * height * PARTS`
    /// `u32`s, with `STORAGE` usage), with the pass's timestamps where given.
    #[allow(clippy::too_many_arguments)]
    pub fn run_into(
        &self,
        gpu: &Gpu,
        cube: &Cuboid,
        camera: &Camera,
        width: u32,
        height: u32,
        slots: &[(ClassKey, u32)],
        background: u32,
        fresnel: FresnelModel,
        min_weight: f32,
        out: &wgpu::Buffer,
        timestamps: Option<wgpu::ComputePassTimestampWrites<'_>>,
    ) {
        let mut table = vec![u32::MAX; CODES];
        for (key, slot) in slots {
            if let Some(c) = code(key) {
                table[c] = *slot;
            }
        }
        let eye = camera.eye;
        let v4 = |v: DVec3| [v.x as f32, v.y as f32, v.z as f32, 0.0];
        let t = (0.5 * camera.yfov).tan();
        let right = camera.forward.cross(camera.up) * t * (width as f64 / height as f64);
        let params = Params {
            center: v4(cube.center - eye),
            half: [cube.half[0] as f32, cube.half[1] as f32, cube.half[2] as f32, 0.0],
            axis0: v4(cube.axes[0]),
            axis1: v4(cube.axes[1]),
            axis2: v4(cube.axes[2]),
            forward: v4(camera.forward),
            right: v4(right),
            up: v4(camera.up * t),
            width,
            height,
            max_events: MAX_EVENTS as u32,
            fresnel: match fresnel {
                FresnelModel::Exact => 0,
                FresnelModel::Schlick => 1,
                FresnelModel::Off => 2,
            },
            n_glass: cube.n_glass as f32,
            n_medium: cube.n_medium as f32,
            min_weight,
            background,
        };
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
        let bind = dev.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("classify"),
            layout: &self.pipeline.get_bind_group_layout(0),
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: ub.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: tb.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: out.as_entire_binding(),
                },
            ],
        });
        let mut enc = dev.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("classify"),
        });
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("classify"),
                timestamp_writes: timestamps,
            });
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &bind, &[]);
            pass.dispatch_workgroups(width.div_ceil(8), height.div_ceil(8), 1);
        }
        gpu.queue.submit([enc.finish()]);
    }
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
    gpu.queue.submit([enc.finish()]);
    let bytes = gpu.read_mapped(&read)?;
    Ok(bytemuck::cast_slice(&bytes).to_vec())
}
