//! vitreous in a wgpu program of its own: the program opens its own device and queue, hands them to
//! the renderer, and copies the rendered glass into a render target of its own (here a texture it
//! then saves; a real program would sample it or blit it into its swapchain).
//!
//! `cargo run --release --example own_device -- out.png`
use vitreous::render::assets;
use vitreous::render::gpu::Gpu;
use vitreous::render::gpu::render::{RenderOptions, Renderer};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args().nth(1).unwrap_or_else(|| "own_device.png".into());
    // The program's own wgpu set-up: any instance, adapter and device will do.
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions::default()))?;
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        required_limits: adapter.limits(),
        ..Default::default()
    }))?;
    let gpu = Gpu::from_parts(device, queue, adapter.get_info());
    println!("rendering on {}", gpu.describe());

    // vitreous: prepare the scene once, then draw frames.
    let scene = assets::builtin("cube-eraser")?;
    let opts = RenderOptions {
        width: 320,
        height: 240,
        supersample: 1,
        ..RenderOptions::default()
    };
    let renderer = Renderer::new(&gpu, &scene, &opts)?;
    let timing = renderer.frame(&gpu)?;
    println!("frame: {:.1} ms", timing.total_ms);

    // The program's own render target, on the same device: copy the glass image into it.
    let size = wgpu::Extent3d {
        width: opts.width,
        height: opts.height,
        depth_or_array_layers: 1,
    };
    let target = gpu.device.create_texture(&wgpu::TextureDescriptor {
        label: Some("my target"),
        size,
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba16Float,
        usage: wgpu::TextureUsages::COPY_DST
            | wgpu::TextureUsages::COPY_SRC
            | wgpu::TextureUsages::RENDER_ATTACHMENT,
        view_formats: &[],
    });
    let mut enc = gpu.device.create_command_encoder(&Default::default());
    enc.copy_texture_to_texture(renderer.texture().as_image_copy(), target.as_image_copy(), size);
    gpu.queue.submit([enc.finish()]);

    // For this example, read the frame back and save it.
    let frame = renderer.image(&gpu)?;
    image::save_buffer(
        &out,
        &frame.rgba,
        frame.width,
        frame.height,
        image::ColorType::Rgba8,
    )?;
    println!("wrote {out}");
    Ok(())
}
