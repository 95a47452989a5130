//! `vitreous-viewer`: the desktop viewer of vitreous (egui on eframe's wgpu renderer).
//!
//! ```sh
//! cargo run --release -p vitreous-viewer                  # the default scene, or the last one
//! cargo run --release -p vitreous-viewer -- --scene plate
//! vitreous-viewer --screenshot out.png --scene cube-graphics --frames 3
//! ```
#![forbid(unsafe_code)]

mod app;
mod error;
mod files;
mod glass_edit;
mod orbit;
mod reference;
mod screenshot;
mod settings;
mod worker;

use std::path::PathBuf;
use std::sync::Arc;

use clap::Parser;

/// The vitreous viewer: glass by virtual vertices, with its path classes.
#[derive(Parser, Debug)]
#[command(version)]
struct Args {
    /// A built-in scene (see `vitreous scenes`) or a .gltf / .glb file.
    #[arg(long)]
    scene: Option<String>,
    /// Render the frames, save a screenshot of the window to this PNG (and its image's place to
    /// the .json beside it), and exit.
    #[arg(long)]
    screenshot: Option<PathBuf>,
    /// The frames to render before the screenshot.
    #[arg(long, default_value_t = 3)]
    frames: u32,
    /// With --screenshot: first turn the camera this many times (half a degree each, as a drag
    /// does, each as soon as the last view is shown) and record the views shown per second.
    #[arg(long, default_value_t = 0, requires = "screenshot")]
    orbit: u32,
    /// Mix this much of the class map (0 to 1) into the image.
    #[arg(long)]
    overlay: Option<f32>,
    /// The window's inner size, WIDTHxHEIGHT in points.
    #[arg(long, default_value = "1280x800")]
    size: String,
}

/// The adapter the viewer asks for, as the library ranks them (hardware, then lavapipe, then
/// GL), among those that can draw to the window; `WGPU_ADAPTER_NAME` narrows them.
fn choose(adapters: &[wgpu::Adapter], surface: Option<&wgpu::Surface<'_>>) -> Result<wgpu::Adapter, String> {
    use vitreous_render::gpu::device;
    let name = device::wanted_name(None);
    let drawable = adapters
        .iter()
        .filter(|a| surface.is_none_or(|s| a.is_surface_supported(s)))
        .cloned();
    device::choose(drawable, name.as_deref()).ok_or_else(|| {
        format!(
            "no GPU adapter can draw to this window{} (install mesa-vulkan-drivers for lavapipe)",
            name.map(|n| format!(" named like {n:?}")).unwrap_or_default()
        )
    })
}

fn size(s: &str) -> Result<[f32; 2], String> {
    let (w, h) = s
        .split_once('x')
        .ok_or_else(|| format!("--size {s}: expected WIDTHxHEIGHT"))?;
    let p = |v: &str| {
        v.trim()
            .parse::<f32>()
            .ok()
            .filter(|x| x.is_finite() && (64.0..=16384.0).contains(x))
    };
    match (p(w), p(h)) {
        (Some(w), Some(h)) => Ok([w, h]),
        _ => Err(format!("--size {s}: each side must be 64 to 16384")),
    }
}

fn main() {
    let args = Args::parse();
    let inner = match size(&args.size) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(2);
        }
    };
    let mut wgpu_options = egui_wgpu::WgpuConfiguration::default();
    if let egui_wgpu::WgpuSetup::CreateNew(setup) = &mut wgpu_options.wgpu_setup {
        setup.native_adapter_selector = Some(Arc::new(choose));
        // The adapter's own limits (eframe's default asks for WebGL2's on GL, and the compute
        // passes then fail), with the features the renderer uses where there are.
        setup.device_descriptor =
            Arc::new(|adapter| vitreous_render::gpu::Gpu::descriptor(adapter, adapter.limits()));
    }
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title("vitreous")
            .with_inner_size(inner)
            .with_drag_and_drop(true),
        renderer: eframe::Renderer::Wgpu,
        wgpu_options,
        ..Default::default()
    };
    let (shot, outcome) = match &args.screenshot {
        Some(p) => {
            let scene = args
                .scene
                .clone()
                .unwrap_or_else(|| vitreous_render::assets::DEFAULT_SCENE.into());
            let (s, o) = screenshot::Screenshot::new(p.clone(), scene, args.frames);
            (Some(s.with_orbit(args.orbit)), Some(o))
        }
        None => (None, None),
    };
    let scene = args.scene.clone().or_else(|| {
        shot.as_ref()
            .map(|_| vitreous_render::assets::DEFAULT_SCENE.to_string())
    });
    let overlay = args.overlay.filter(|o| o.is_finite());
    let run = eframe::run_native(
        "vitreous",
        options,
        Box::new(move |cc| {
            app::App::new(cc, scene, shot, overlay)
                .map(|a| Box::new(a) as Box<dyn eframe::App>)
                .map_err(|e| e.into())
        }),
    );
    if let Err(e) = run {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
    if let Some(o) = outcome {
        match o.lock().map(|g| g.clone()) {
            Ok(screenshot::Outcome::Saved) => {}
            Ok(screenshot::Outcome::Failed(e)) => {
                eprintln!("error: {e}");
                std::process::exit(1);
            }
            _ => {
                eprintln!("error: the window closed before the screenshot was taken");
                std::process::exit(1);
            }
        }
    }
}
