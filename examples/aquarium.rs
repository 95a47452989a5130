//! vitreous in a winit + wgpu program that owns its window, device, loop and camera: the water
//! tank, the fish swimming in it and the camera swinging about the tank, with the frame time drawn
//! as the program's own text over the image.
//!
//! Each frame the program moves the fish (its mesh's positions) and the camera in its copy of the
//! scene, hands it to the renderer (`Renderer::set_scene`: the new view is prepared on the same
//! renderer, keeping the device's pipelines, the scene's textures and the targets), draws
//! (`Renderer::frame`), presents it at the window's size (`Presenter::run`: the samples averaged,
//! sRGB-encoded) and copies that into the swapchain in one pass of its own, with the HUD strip.
//! A resized window gets a renderer of its size.
//!
//! `cargo run --release --example aquarium` (close the window to stop). With `--screenshot
//! out.png` it runs `--frames N` frames (default 6), each one step of the motion, then saves the
//! window's last frame (read back from the swapchain), `out.json` (the window's size, the HUD's
//! rows, the frame times) and the scene of that frame as glTF (`out-scene/`), and exits: the
//! window test renders that scene with the library and compares (`tests/aquarium.rs`).
//! `--size WxH` sets the window's size (default 640x480).
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use glam::DVec3;
use vitreous::render::gpu::render::{RenderOptions, Renderer};
use vitreous::render::gpu::{Gpu, Presenter};
use vitreous::render::{Scene, assets, font, wgpu};
use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::window::{Window, WindowId};

/// The rows of the HUD strip at the top of the window.
const HUD_ROWS: u32 = 20;

type BoxError = Box<dyn std::error::Error>;

/// The command line.
struct Args {
    screenshot: Option<PathBuf>,
    frames: u64,
    size: PhysicalSize<u32>,
}

fn parse_args() -> Result<Args, String> {
    let mut args = Args {
        screenshot: None,
        frames: 6,
        size: PhysicalSize::new(640, 480),
    };
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        let mut value = || it.next().ok_or(format!("{a} needs a value"));
        match a.as_str() {
            "--screenshot" => args.screenshot = Some(value()?.into()),
            "--frames" => {
                let v = value()?;
                args.frames = v
                    .parse()
                    .ok()
                    .filter(|&n| n > 0)
                    .ok_or(format!("--frames {v}: must be a whole number above 0"))?;
            }
            "--size" => {
                let v = value()?;
                let (w, h) = v
                    .split_once('x')
                    .and_then(|(w, h)| Some((w.parse::<u32>().ok()?, h.parse::<u32>().ok()?)))
                    .filter(|&(w, h)| (64..=4096).contains(&w) && (64..=4096).contains(&h))
                    .ok_or(format!("--size {v}: must be WxH, each 64 to 4096"))?;
                args.size = PhysicalSize::new(w, h);
            }
            _ => {
                return Err(format!(
                    "unknown argument {a} (--screenshot PATH, --frames N, --size WxH)"
                ));
            }
        }
    }
    Ok(args)
}

/// The motion: at `step`, the fish swims along the tank (and bobs), the camera swings by up to 25
/// degrees about the tank. The fish stays inside the water: the tank spans x in [-2, 2] and y in
/// [-1.2, 1.2], the fish x in [-0.9, 0.1] and y in [-0.25, 0.25] at rest.
struct Motion {
    base: Scene,
    fish: usize,
    centre: DVec3,
}

impl Motion {
    fn new() -> Result<Self, BoxError> {
        let base = assets::builtin("water-tank")?;
        let fish = base
            .meshes
            .iter()
            .position(|m| m.name == "fish")
            .ok_or("the water tank has no mesh named fish")?;
        let centre = vitreous::bench::target(&base);
        Ok(Self { base, fish, centre })
    }

    /// The fish's offset from where it rests at `step`.
    fn swim(step: f64) -> DVec3 {
        DVec3::new(0.6 * (0.15 * step).sin(), 0.2 * (0.23 * step).sin(), 0.0)
    }

    /// The scene at `step`, written into `scene` (a copy of the base scene).
    fn pose(&self, step: f64, scene: &mut Scene) {
        let offset = Self::swim(step);
        for (p, rest) in scene.meshes[self.fish]
            .positions
            .iter_mut()
            .zip(&self.base.meshes[self.fish].positions)
        {
            *p = *rest + offset;
        }
        let angle = 25f64.to_radians() * (0.05 * step).sin();
        scene.camera = vitreous::bench::orbit(&self.base.camera, self.centre, angle);
    }
}

/// The program's own pass into the window (`aquarium.wgsl`) and its HUD texture.
struct Blit {
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    hud: wgpu::Texture,
    bind: wgpu::BindGroup,
}

impl Blit {
    fn new(gpu: &Gpu, format: wgpu::TextureFormat, presenter: &Presenter, width: u32) -> Self {
        let dev = &gpu.device;
        let module = dev.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("aquarium.wgsl"),
            source: wgpu::ShaderSource::Wgsl(include_str!("aquarium.wgsl").into()),
        });
        let texture = |binding| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Float { filterable: false },
                view_dimension: wgpu::TextureViewDimension::D2,
                multisampled: false,
            },
            count: None,
        };
        let layout = dev.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("aquarium"),
            entries: &[texture(0), texture(1)],
        });
        let pipeline_layout = dev.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("aquarium"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let constants = [("SRGB_TARGET", if format.is_srgb() { 1.0 } else { 0.0 })];
        let pipeline = dev.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("aquarium"),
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
                compilation_options: wgpu::PipelineCompilationOptions {
                    constants: &constants,
                    ..Default::default()
                },
                targets: &[Some(wgpu::ColorTargetState {
                    format,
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
        let hud = Self::hud_texture(gpu, width);
        let bind = Self::bind(gpu, &layout, presenter, &hud);
        Self {
            pipeline,
            layout,
            hud,
            bind,
        }
    }

    fn hud_texture(gpu: &Gpu, width: u32) -> wgpu::Texture {
        gpu.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("hud"),
            size: wgpu::Extent3d {
                width,
                height: HUD_ROWS,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rgba8Unorm,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        })
    }

    fn bind(
        gpu: &Gpu,
        layout: &wgpu::BindGroupLayout,
        presenter: &Presenter,
        hud: &wgpu::Texture,
    ) -> wgpu::BindGroup {
        let hud_view = hud.create_view(&Default::default());
        gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("aquarium"),
            layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(presenter.view()),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::TextureView(&hud_view),
                },
            ],
        })
    }

    /// A new window size: the HUD strip and the bind group for the new presenter.
    fn resize(&mut self, gpu: &Gpu, presenter: &Presenter, width: u32) {
        self.hud = Self::hud_texture(gpu, width);
        self.bind = Self::bind(gpu, &self.layout, presenter, &self.hud);
    }

    /// The bind group for a presenter that may have a new texture.
    fn rebind(&mut self, gpu: &Gpu, presenter: &Presenter) {
        self.bind = Self::bind(gpu, &self.layout, presenter, &self.hud);
    }

    /// Writes `text` into the HUD strip: light letters on a translucent dark band.
    fn write_hud(&self, gpu: &Gpu, text: &str) {
        let width = self.hud.width();
        let mut pixels = vec![[0u8, 0, 0, 150]; (width * HUD_ROWS) as usize];
        // Twice the font's size where the line fits.
        let scale = if font::text_width(text, 2) + 12 <= width {
            2
        } else {
            1
        };
        let y = (HUD_ROWS - 7 * scale) / 2;
        font::draw_text(&mut pixels, width, 6, y as i64, scale, text, [255, 255, 230, 255]);
        gpu.queue.write_texture(
            self.hud.as_image_copy(),
            pixels.as_flattened(),
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(4 * width),
                rows_per_image: Some(HUD_ROWS),
            },
            self.hud.size(),
        );
    }

    fn draw(&self, enc: &mut wgpu::CommandEncoder, target: &wgpu::TextureView) {
        let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("aquarium"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: target,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                    store: wgpu::StoreOp::Store,
                },
            })],
            ..Default::default()
        });
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &self.bind, &[]);
        pass.draw(0..3, 0..1);
    }
}

/// Times of one frame, in ms.
#[derive(Clone, Copy, Default)]
struct FrameTimes {
    /// `Renderer::set_scene`: the new view's preparation.
    view: f64,
    /// `Renderer::frame`.
    frame: f64,
    /// All of it, from the motion to the present.
    total: f64,
}

/// What the program holds once its window is open.
struct State {
    window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    gpu: Gpu,
    motion: Motion,
    scene: Scene,
    renderer: Renderer,
    presenter: Presenter,
    blit: Blit,
    step: u64,
    start: Instant,
    times: Vec<FrameTimes>,
}

impl State {
    fn new(
        event_loop: &ActiveEventLoop,
        instance: &wgpu::Instance,
        size: PhysicalSize<u32>,
    ) -> Result<Self, BoxError> {
        let window = Arc::new(
            event_loop.create_window(
                Window::default_attributes()
                    .with_title("vitreous: aquarium")
                    .with_inner_size(size),
            )?,
        );
        let surface = instance.create_surface(window.clone())?;
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            compatible_surface: Some(&surface),
            ..Default::default()
        }))?;
        // The device the library asks for (its limits, f32 blending for the layers' sum and
        // timestamps where the adapter has them).
        let (device, queue) =
            pollster::block_on(adapter.request_device(&Gpu::descriptor(&adapter, adapter.limits())))?;
        let caps = surface.get_capabilities(&adapter);
        // The presented frame is sRGB-encoded already: a plain 8-bit swapchain takes it as it is,
        // an sRGB one after the pass decodes it. Other formats (float, 10-bit) are not drawn here.
        use wgpu::TextureFormat as F;
        let eight_bit = |srgb: bool| {
            caps.formats.iter().copied().find(|f| {
                matches!(
                    f,
                    F::Bgra8Unorm | F::Rgba8Unorm | F::Bgra8UnormSrgb | F::Rgba8UnormSrgb
                ) && f.is_srgb() == srgb
            })
        };
        let format = eight_bit(false).or(eight_bit(true)).ok_or_else(|| {
            format!(
                "the window's surface offers no 8-bit RGBA format ({:?})",
                caps.formats
            )
        })?;
        // The screenshot is read back from the swapchain itself where the surface allows it.
        let usage = wgpu::TextureUsages::RENDER_ATTACHMENT | (caps.usages & wgpu::TextureUsages::COPY_SRC);
        let inner = window.inner_size();
        let config = wgpu::SurfaceConfiguration {
            usage,
            format,
            width: inner.width.max(1),
            height: inner.height.max(1),
            // The renderer's own rate, not the display's.
            present_mode: wgpu::PresentMode::AutoNoVsync,
            desired_maximum_frame_latency: 2,
            alpha_mode: caps
                .alpha_modes
                .first()
                .copied()
                .unwrap_or(wgpu::CompositeAlphaMode::Auto),
            view_formats: vec![],
            color_space: Default::default(),
        };
        surface.configure(&device, &config);
        let gpu = Gpu::from_parts(device, queue, adapter.get_info());
        println!(
            "rendering on {} into a {}x{} window ({format:?})",
            gpu.describe(),
            config.width,
            config.height
        );
        let motion = Motion::new()?;
        let mut scene = motion.base.clone();
        motion.pose(0.0, &mut scene);
        let renderer = Renderer::new(&gpu, &scene, &options(config.width, config.height))?;
        let presenter = Presenter::new(&gpu, &renderer)?;
        let blit = Blit::new(&gpu, format, &presenter, config.width);
        Ok(Self {
            window,
            surface,
            config,
            gpu,
            motion,
            scene,
            renderer,
            presenter,
            blit,
            step: 0,
            start: Instant::now(),
            times: Vec::new(),
        })
    }

    /// A new window size: the swapchain, and a renderer and presenter of that size.
    fn resize(&mut self, size: PhysicalSize<u32>) -> Result<(), BoxError> {
        if size.width == 0
            || size.height == 0
            || (size.width, size.height) == (self.config.width, self.config.height)
        {
            return Ok(());
        }
        self.config.width = size.width;
        self.config.height = size.height;
        self.surface.configure(&self.gpu.device, &self.config);
        self.renderer = Renderer::new(&self.gpu, &self.scene, &options(size.width, size.height))?;
        self.presenter = Presenter::new(&self.gpu, &self.renderer)?;
        self.blit.resize(&self.gpu, &self.presenter, size.width);
        Ok(())
    }

    /// One frame: the motion, the view, the frame, the present. With `keep`, the window's image is
    /// read back before it is shown (`Rgba8` rows).
    fn draw(&mut self, keep: bool) -> Result<Option<Vec<u8>>, BoxError> {
        let t0 = Instant::now();
        // The first frame shows the view the renderer was made with.
        if self.step > 0 {
            self.motion.pose(self.step as f64, &mut self.scene);
            self.renderer.set_scene(&self.gpu, &self.scene)?;
            self.presenter.follow(&self.gpu, &self.renderer)?;
            // A presenter that had to be made again has a new texture (not here, where the size
            // stays: a bind group is cheap).
            self.blit.rebind(&self.gpu, &self.presenter);
        }
        let t1 = Instant::now();
        self.renderer.frame(&self.gpu)?;
        let t2 = Instant::now();
        self.presenter.run(&self.gpu, 0.0)?;
        let last = self.times.last().copied().unwrap_or_default();
        self.blit.write_hud(
            &self.gpu,
            &format!(
                "FRAME {:.0} MS  VIEW {:.0}  DRAW {:.0}  {:.1}/S",
                last.total,
                last.view,
                last.frame,
                if last.total > 0.0 { 1e3 / last.total } else { 0.0 }
            ),
        );
        let (texture, suboptimal) = match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(t) => (t, false),
            wgpu::CurrentSurfaceTexture::Suboptimal(t) => (t, true),
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                self.surface.configure(&self.gpu.device, &self.config);
                return Ok(None);
            }
            other => return Err(format!("the window gave no image to draw into: {other:?}").into()),
        };
        let view = texture.texture.create_view(&Default::default());
        let mut enc = self.gpu.device.create_command_encoder(&Default::default());
        self.blit.draw(&mut enc, &view);
        self.gpu.queue.submit([enc.finish()]);
        let pixels = if keep {
            Some(read_back(&self.gpu, &texture.texture)?)
        } else {
            None
        };
        self.window.pre_present_notify();
        self.gpu.queue.present(texture);
        if suboptimal {
            self.surface.configure(&self.gpu.device, &self.config);
        }
        let t3 = Instant::now();
        let ms = |a: Instant, b: Instant| (b - a).as_secs_f64() * 1e3;
        let times = FrameTimes {
            view: ms(t0, t1),
            frame: ms(t1, t2),
            total: ms(t0, t3),
        };
        println!(
            "frame {}: {:.1} ms (view {:.1} ms, frame {:.1} ms), {} classes drawn",
            self.step,
            times.total,
            times.view,
            times.frame,
            self.renderer.classes().iter().filter(|c| c.drawn).count()
        );
        self.times.push(times);
        self.step += 1;
        Ok(pixels)
    }

    /// The window's size, the HUD's rows and the frame times as JSON.
    fn summary(&self) -> serde_json::Value {
        let median = |f: fn(&FrameTimes) -> f64| {
            // The first frame prepared its view in `Renderer::new`: the medians are the moving ones.
            let v: Vec<f64> = self.times.iter().skip(1).map(f).collect();
            vitreous::stats::median(&v).unwrap_or(0.0)
        };
        serde_json::json!({
            "window": [self.config.width, self.config.height],
            "hud_rows": HUD_ROWS,
            "frames": self.times.len(),
            "adapter": self.gpu.describe(),
            "adapter_name": self.gpu.info.name,
            "frame_ms_median": median(|t| t.total),
            "view_ms_median": median(|t| t.view),
            "draw_ms_median": median(|t| t.frame),
            "seconds": self.start.elapsed().as_secs_f64(),
        })
    }
}

fn options(width: u32, height: u32) -> RenderOptions {
    RenderOptions {
        width,
        height,
        ..RenderOptions::default()
    }
}

/// Reads a swapchain image back as RGBA8 rows (BGRA swizzled).
fn read_back(gpu: &Gpu, texture: &wgpu::Texture) -> Result<Vec<u8>, BoxError> {
    if !texture.usage().contains(wgpu::TextureUsages::COPY_SRC) {
        return Err("this window's surface cannot be read back (no COPY_SRC): no screenshot".into());
    }
    let (width, height) = (texture.width(), texture.height());
    let row = (4 * width).div_ceil(256) * 256;
    let buffer = gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("screenshot"),
        size: (row * height) as u64,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut enc = gpu.device.create_command_encoder(&Default::default());
    enc.copy_texture_to_buffer(
        texture.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(row),
                rows_per_image: Some(height),
            },
        },
        texture.size(),
    );
    gpu.queue.submit([enc.finish()]);
    let slice = buffer.slice(..);
    slice.map_async(wgpu::MapMode::Read, |_| {});
    gpu.device.poll(wgpu::PollType::wait_indefinitely())?;
    let data = slice.get_mapped_range()?;
    let bgra = matches!(
        texture.format(),
        wgpu::TextureFormat::Bgra8Unorm | wgpu::TextureFormat::Bgra8UnormSrgb
    );
    let mut rgba = Vec::with_capacity((4 * width * height) as usize);
    for r in data.chunks(row as usize) {
        for px in r[..4 * width as usize].chunks_exact(4) {
            rgba.extend(if bgra {
                [px[2], px[1], px[0], px[3]]
            } else {
                [px[0], px[1], px[2], px[3]]
            });
        }
    }
    Ok(rgba)
}

/// Saves the screenshot, its JSON and the frame's scene.
fn save(state: &State, path: &Path, rgba: &[u8]) -> Result<(), BoxError> {
    let (w, h) = (state.config.width, state.config.height);
    image::save_buffer(path, rgba, w, h, image::ColorType::Rgba8)?;
    let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("aquarium");
    let dir = path.with_file_name(format!("{stem}-scene"));
    let gltf = vitreous::render::save(&state.scene, &dir)?;
    let mut info = state.summary();
    info["scene"] = serde_json::json!(gltf);
    std::fs::write(path.with_extension("json"), serde_json::to_string_pretty(&info)?)?;
    println!(
        "wrote {} and the frame's scene {}",
        path.display(),
        gltf.display()
    );
    Ok(())
}

struct App {
    args: Args,
    instance: wgpu::Instance,
    state: Option<State>,
    error: Option<BoxError>,
}

impl App {
    fn fail(&mut self, event_loop: &ActiveEventLoop, e: BoxError) {
        self.error = Some(e);
        event_loop.exit();
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.state.is_some() {
            return;
        }
        match State::new(event_loop, &self.instance, self.args.size) {
            Ok(s) => {
                s.window.request_redraw();
                self.state = Some(s);
            }
            Err(e) => self.fail(event_loop, e),
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _: WindowId, event: WindowEvent) {
        let Some(state) = self.state.as_mut() else {
            return;
        };
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(size) => {
                if let Err(e) = state.resize(size) {
                    self.fail(event_loop, e);
                }
            }
            WindowEvent::RedrawRequested => {
                let last = self.args.screenshot.is_some() && state.step + 1 >= self.args.frames;
                match state.draw(last) {
                    Ok(Some(rgba)) if last => {
                        let path = self.args.screenshot.clone().unwrap_or_default();
                        if let Err(e) = save(state, &path, &rgba) {
                            return self.fail(event_loop, e);
                        }
                        event_loop.exit();
                    }
                    Ok(_) => state.window.request_redraw(),
                    Err(e) => self.fail(event_loop, e),
                }
            }
            _ => {}
        }
    }
}

fn main() {
    if let Err(e) = run() {
        eprintln!("aquarium: {e}");
        std::process::exit(1);
    }
}

fn run() -> Result<(), BoxError> {
    let args = parse_args()?;
    let event_loop = EventLoop::new()?;
    event_loop.set_control_flow(ControlFlow::Poll);
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_with_display_handle_from_env(
        Box::new(event_loop.owned_display_handle()),
    ));
    let mut app = App {
        args,
        instance,
        state: None,
        error: None,
    };
    event_loop.run_app(&mut app)?;
    if let Some(e) = app.error {
        return Err(e);
    }
    if let Some(state) = &app.state {
        let s = state.summary();
        println!(
            "{} frames: median {:.1} ms a frame while moving (view {:.1} ms, frame {:.1} ms)",
            s["frames"], s["frame_ms_median"], s["view_ms_median"], s["draw_ms_median"]
        );
    }
    Ok(())
}
