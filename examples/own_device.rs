//! vitreous in a wgpu program of its own: the program opens its own device and queue, hands them to
//! the renderer, and copies the rendered glass into a render target of its own (here a texture it
//! then saves; a real program would sample it or blit it into its swapchain). The renderer draws at
//! `supersample` times the output size in linear `Rgba16Float` (`Renderer::texture`); a
//! `Presenter` averages the samples into an `Rgba8Unorm` texture of the output size, sRGB-encoded,
//! which is what a program shows or copies.
//!
//! The program owns its loop: between frames it moves the camera (`Renderer::set_camera`, which
//! prepares the new view and keeps the scene's textures and the targets; `Presenter::follow` then
//! takes the new view's class palette), draws and presents.
//!
//! `cargo run --release --example own_device -- out.png`
use vitreous::render::assets;
use vitreous::render::gpu::render::{RenderOptions, Renderer};
use vitreous::render::gpu::{Gpu, Presenter};
use vitreous::render::wgpu;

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
        ..RenderOptions::default()
    };
    let mut renderer = Renderer::new(&gpu, &scene, &opts)?;
    let mut presenter = Presenter::new(&gpu, &renderer)?;
    let timing = renderer.frame(&gpu)?;
    // The frame at the output size, 2 x 2 samples averaged, no class overlay.
    presenter.run(&gpu, 0.0)?;
    println!("frame: {:.1} ms", timing.total_ms);
    // The loop: the camera turns about the scene's centre by two degrees a frame.
    let centre = vitreous::bench::target(&scene);
    for step in 1..=3 {
        let start = std::time::Instant::now();
        let camera = vitreous::bench::orbit(&scene.camera, centre, (2.0 * step as f64).to_radians());
        renderer.set_camera(&gpu, camera)?;
        presenter.follow(&gpu, &renderer)?;
        renderer.frame(&gpu)?;
        presenter.run(&gpu, 0.0)?;
        println!(
            "turned {} degrees: view and frame {:.1} ms",
            2 * step,
            start.elapsed().as_secs_f64() * 1e3
        );
    }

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
        format: vitreous::render::gpu::present::FORMAT,
        usage: wgpu::TextureUsages::COPY_DST
            | wgpu::TextureUsages::COPY_SRC
            | wgpu::TextureUsages::RENDER_ATTACHMENT,
        view_formats: &[],
    });
    let mut enc = gpu.device.create_command_encoder(&Default::default());
    enc.copy_texture_to_texture(presenter.texture().as_image_copy(), target.as_image_copy(), size);
    gpu.queue.submit([enc.finish()]);

    // For this example, read the program's target back and save it.
    let rgba = read_back(&gpu, &target, opts.width, opts.height)?;
    image::save_buffer(&out, &rgba, opts.width, opts.height, image::ColorType::Rgba8)?;
    // It is the renderer's own image of the frame.
    let frame = renderer.image(&gpu)?;
    let worst = rgba
        .iter()
        .zip(&frame.rgba)
        .map(|(a, b)| a.abs_diff(*b))
        .max()
        .unwrap_or(0);
    println!("the copy differs from the renderer's read-back by at most {worst} levels");
    if worst > 1 {
        return Err(format!("the copied frame differs from the renderer's by {worst} levels").into());
    }
    println!("wrote {out}");
    Ok(())
}

/// Reads an `Rgba8Unorm` texture back (rows padded to wgpu's 256-byte alignment, then unpadded).
fn read_back(
    gpu: &Gpu,
    texture: &wgpu::Texture,
    width: u32,
    height: u32,
) -> Result<Vec<u8>, Box<dyn std::error::Error>> {
    let row = (4 * width).div_ceil(256) * 256;
    let buffer = gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("read back"),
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
        wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        },
    );
    gpu.queue.submit([enc.finish()]);
    let slice = buffer.slice(..);
    slice.map_async(wgpu::MapMode::Read, |_| {});
    gpu.device.poll(wgpu::PollType::wait_indefinitely())?;
    let data = slice.get_mapped_range()?;
    Ok(data
        .chunks(row as usize)
        .flat_map(|r| r[..4 * width as usize].to_vec())
        .collect())
}
