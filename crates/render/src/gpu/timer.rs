//! GPU timestamp queries around a frame's stages, where a hardware device has them
//! (`Features::TIMESTAMP_QUERY`); the renderer falls back to CPU wall time around the submitted
//! work where it does not, and on software adapters.

use super::{Gpu, GpuError};

/// Timestamps written per frame: each stage's beginning and end (solve, classify, raster).
pub const STAMPS: u32 = 6;

/// A query set of [`STAMPS`] timestamps and the buffers to read it back.
pub struct Timer {
    set: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    read: wgpu::Buffer,
}

impl Timer {
    /// A timer, or `None` when the device cannot write timestamps, or is the CPU itself.
    ///
    /// On a software adapter (lavapipe, llvmpipe) the wall time is what a user waits for, and its
    /// stamps around a compute pass proved not to time the pass: 0.03 ms stamped against 421 ms of
    /// wall time for 10 million stack solves (the classification's pass was timed right).
    pub fn new(gpu: &Gpu) -> Option<Self> {
        if !gpu.device.features().contains(wgpu::Features::TIMESTAMP_QUERY)
            || gpu.info.device_type == wgpu::DeviceType::Cpu
        {
            return None;
        }
        let set = gpu.device.create_query_set(&wgpu::QuerySetDescriptor {
            label: Some("frame timestamps"),
            ty: wgpu::QueryType::Timestamp,
            count: STAMPS,
        });
        let size = 8 * STAMPS as u64;
        let buffer = |label: &str, usage| {
            gpu.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage,
                mapped_at_creation: false,
            })
        };
        Some(Self {
            set,
            resolve: buffer(
                "timestamps",
                wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
            ),
            read: buffer(
                "timestamps read-back",
                wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            ),
        })
    }

    /// Writes for one of a stage's compute passes: its beginning, its end, or both.
    pub fn compute_part(&self, stage: u32, begin: bool, end: bool) -> wgpu::ComputePassTimestampWrites<'_> {
        wgpu::ComputePassTimestampWrites {
            query_set: &self.set,
            beginning_of_pass_write_index: begin.then_some(2 * stage),
            end_of_pass_write_index: end.then_some(2 * stage + 1),
        }
    }

    /// Writes for a render pass: the stage's beginning, its end, or both.
    pub fn render(&self, stage: u32, begin: bool, end: bool) -> Option<wgpu::RenderPassTimestampWrites<'_>> {
        (begin || end).then(|| wgpu::RenderPassTimestampWrites {
            query_set: &self.set,
            beginning_of_pass_write_index: begin.then_some(2 * stage),
            end_of_pass_write_index: end.then_some(2 * stage + 1),
        })
    }

    /// Reads the stamps of the work submitted so far: milliseconds of each stage (0 for a stage
    /// that wrote no stamps).
    pub fn read(&self, gpu: &Gpu, ran: [bool; 3]) -> Result<[f64; 3], GpuError> {
        let mut enc = gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("timestamps"),
            });
        enc.resolve_query_set(&self.set, 0..STAMPS, &self.resolve, 0);
        enc.copy_buffer_to_buffer(&self.resolve, 0, &self.read, 0, 8 * STAMPS as u64);
        gpu.queue.submit([enc.finish()]);
        let t: Vec<u64> = gpu.read_mapped_as(&self.read)?;
        let period = gpu.queue.get_timestamp_period() as f64;
        let mut ms = [0.0; 3];
        for s in 0..3 {
            if ran[s] {
                ms[s] = t[2 * s + 1].saturating_sub(t[2 * s]) as f64 * period * 1e-6;
            }
        }
        Ok(ms)
    }
}
