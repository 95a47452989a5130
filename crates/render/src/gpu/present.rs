//! Showing a frame without reading it back: a render pass that averages the supersamples of a
//! [`Renderer`]'s accumulated image and sRGB-encodes them into an 8-bit texture of the output
//! size, for a UI (egui) to draw, optionally mixed with the class map's colours.
use wgpu::util::DeviceExt;

use super::render::Renderer;
use super::{Gpu, GpuError, SHADERS};

/// The format of the presented texture: 8-bit, gamma-encoded data in a format that is not itself
/// sRGB (egui composes in gamma space).
pub const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct PresentU {
    ss: u32,
    overlay: f32,
    colors: u32,
    pad: u32,
}

/// The presentation of one renderer's frames (its output size and targets).
pub struct Presenter {
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    uniform: wgpu::Buffer,
    bind: wgpu::BindGroup,
    target: wgpu::Texture,
    view: wgpu::TextureView,
    ss: u32,
    colors: u32,
}

impl Presenter {
    /// The pipeline and the texture for `renderer`'s frames.
    pub fn new(gpu: &Gpu, renderer: &Renderer) -> Result<Self, GpuError> {
        gpu.checked("the presentation", || Ok(Self::build(gpu, renderer)))
    }

    fn build(gpu: &Gpu, renderer: &Renderer) -> Self {
        let dev = &gpu.device;
        let (w, h) = renderer.size();
        let src = SHADERS
            .iter()
            .find(|s| s.0 == "present.wgsl")
            .map(|s| s.1)
            .unwrap_or_default();
        let module = dev.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("present.wgsl"),
            source: wgpu::ShaderSource::Wgsl(src.into()),
        });
        let texture = |binding| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::FRAGMENT,
            // The f32 sum is not filterable on every device; it is only loaded.
            ty: wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Float { filterable: false },
                view_dimension: wgpu::TextureViewDimension::D2,
                multisampled: false,
            },
            count: None,
        };
        let layout = dev.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("present"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                },
                texture(1),
                texture(2),
                wgpu::BindGroupLayoutEntry {
                    binding: 3,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Storage { read_only: true },
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                },
            ],
        });
        let pipeline_layout = dev.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("present"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = dev.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("present"),
            layout: Some(&pipeline_layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("fs_main"),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format: FORMAT,
                    blend: None,
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            primitive: Default::default(),
            depth_stencil: None,
            multisample: Default::default(),
            multiview_mask: None,
            cache: None,
        });
        let uniform = dev.create_buffer(&wgpu::BufferDescriptor {
            label: Some("present"),
            size: std::mem::size_of::<PresentU>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let (bind, colors) = Self::bind(gpu, &layout, &uniform, renderer);
        let target = gpu.texture_2d(
            "presented frame",
            (w, h),
            FORMAT,
            wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_SRC,
        );
        let view = target.create_view(&Default::default());
        Self {
            pipeline,
            layout,
            uniform,
            bind,
            target,
            view,
            ss: renderer.supersample(),
            colors,
        }
    }

    /// The bind group of a renderer's targets and of its view's class palette (slot + 1 to the
    /// class map's colour of the slot's class), and the palette's length.
    fn bind(
        gpu: &Gpu,
        layout: &wgpu::BindGroupLayout,
        uniform: &wgpu::Buffer,
        renderer: &Renderer,
    ) -> (wgpu::BindGroup, u32) {
        let dev = &gpu.device;
        // The palette per slot + 1: the class map's colours of the tracer's ids.
        let slots = renderer.slot_ids();
        let mut palette: Vec<[f32; 4]> = vec![[0.0, 0.0, 0.0, 1.0]];
        palette.extend(slots.iter().map(|&id| {
            let c = crate::classmap::color(id);
            [c[0] as f32 / 255.0, c[1] as f32 / 255.0, c[2] as f32 / 255.0, 1.0]
        }));
        let colors = palette.len() as u32;
        let palette_b = dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("class palette"),
            contents: bytemuck::cast_slice(&palette),
            usage: wgpu::BufferUsages::STORAGE,
        });
        let (accum, ids) = renderer.targets();
        let (accum_v, ids_v) = (
            accum.create_view(&Default::default()),
            ids.create_view(&Default::default()),
        );
        let bind = dev.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("present"),
            layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: uniform.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::TextureView(&accum_v),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: wgpu::BindingResource::TextureView(&ids_v),
                },
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: palette_b.as_entire_binding(),
                },
            ],
        });
        (bind, colors)
    }

    /// Follows the renderer's new view (after [`Renderer::set_camera`] or
    /// [`Renderer::set_scene`]): a view numbers its classes' slots anew, so the class map's
    /// palette is rebuilt, and the targets bound again; the pipeline and the presented texture
    /// stay (a presenter of another output size is made again).
    pub fn follow(&mut self, gpu: &Gpu, renderer: &Renderer) -> Result<(), GpuError> {
        gpu.checked("the presentation", || {
            let size = self.target.size();
            if (size.width, size.height) != renderer.size() || self.ss != renderer.supersample() {
                *self = Self::build(gpu, renderer);
                return Ok(());
            }
            let (bind, colors) = Self::bind(gpu, &self.layout, &self.uniform, renderer);
            self.bind = bind;
            self.colors = colors;
            Ok(())
        })
    }

    /// The presented texture ([`FORMAT`], the renderer's output size).
    pub fn texture(&self) -> &wgpu::Texture {
        &self.target
    }

    /// A view of [`Presenter::texture`].
    pub fn view(&self) -> &wgpu::TextureView {
        &self.view
    }

    /// Presents the renderer's last frame, with the class map mixed in by `overlay` (0: none,
    /// 1: the class map alone). Submits without waiting.
    pub fn run(&self, gpu: &Gpu, overlay: f32) -> Result<(), GpuError> {
        gpu.checked("the presentation", || {
            let u = PresentU {
                ss: self.ss,
                overlay: overlay.clamp(0.0, 1.0),
                colors: self.colors,
                pad: 0,
            };
            gpu.queue.write_buffer(&self.uniform, 0, bytemuck::bytes_of(&u));
            let mut enc = gpu
                .device
                .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                    label: Some("present"),
                });
            {
                let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some("present"),
                    color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                        view: &self.view,
                        depth_slice: None,
                        resolve_target: None,
                        ops: wgpu::Operations {
                            load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                            store: wgpu::StoreOp::Store,
                        },
                    })],
                    depth_stencil_attachment: None,
                    timestamp_writes: None,
                    occlusion_query_set: None,
                    multiview_mask: None,
                });
                pass.set_pipeline(&self.pipeline);
                pass.set_bind_group(0, &self.bind, &[]);
                pass.draw(0..3, 0..1);
            }
            gpu.queue.submit([enc.finish()]);
            Ok(())
        })
    }

    /// Reads the presented texture back (RGBA8, for tests and screenshots).
    pub fn read(&self, gpu: &Gpu) -> Result<Vec<u8>, GpuError> {
        gpu.read_texture(&self.target)
    }
}
