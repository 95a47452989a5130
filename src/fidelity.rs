//! `vitreous fidelity`: how close the GPU image is to the exact reference where it matters, inside
//! the glass. Per scene: the renderer's image against the tracer's at `trace_spp x trace_spp`
//! samples, mean FLIP over the glass pixels (every pixel whose traced class is not `direct`, and its
//! neighbours within one pixel) and over the whole image, and the share of the glass pixels' light
//! the renderer leaves out (drawn as the background, or cut at the classifier's event limit:
//! [`undrawn_light`]).
use vitreous_render::Scene;
use vitreous_render::compare::{self, CompareError};
use vitreous_render::gpu::render::{RenderOptions, render};
use vitreous_render::gpu::undrawn::undrawn_light;
use vitreous_render::gpu::{Gpu, GpuError};
use vitreous_render::reference::{TraceError, TraceOptions, Tracer};

/// How to measure.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FidelityOptions {
    /// The renderer's options (size, tolerance, supersampling, ...); the tracer renders the same
    /// size.
    pub render: RenderOptions,
    /// The reference's samples per pixel per axis (default 8).
    pub trace_spp: u32,
}

impl Default for FidelityOptions {
    fn default() -> Self {
        Self {
            render: RenderOptions {
                width: 256,
                height: 256,
                ..RenderOptions::default()
            },
            trace_spp: 8,
        }
    }
}

/// Why a scene could not be measured.
#[derive(Debug, thiserror::Error)]
pub enum FidelityError {
    /// The renderer failed.
    #[error(transparent)]
    Gpu(#[from] GpuError),
    /// The tracer failed.
    #[error(transparent)]
    Trace(#[from] TraceError),
    /// The images could not be compared.
    #[error(transparent)]
    Compare(#[from] CompareError),
}

/// One scene's figures (the keys of `vitreous fidelity --json`).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Fidelity {
    /// The scene's name.
    pub scene: String,
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// The adapter's name.
    pub adapter: String,
    /// Its backend.
    pub backend: String,
    /// The reference's samples per pixel per axis.
    pub trace_spp: u32,
    /// Mean FLIP of the GPU image against the reference over the glass pixels (0 when there are
    /// none).
    pub glass_flip: f64,
    /// Mean FLIP over the whole image.
    pub whole_flip: f64,
    /// The glass pixels.
    pub glass_pixels: usize,
    /// The share of the glass pixels' light (eye-ray weight) that no drawn class carries to its
    /// end, 0 to 1: drawn as the background, or cut at the classifier's event limit.
    pub left_out_share: f64,
    /// The classes the renderer drew.
    pub classes_drawn: usize,
    /// What the renderer says it leaves out, in words.
    pub left_out: Vec<String>,
}

/// Measures one scene.
pub fn measure(gpu: &Gpu, scene: &Scene, opts: &FidelityOptions) -> Result<Fidelity, FidelityError> {
    let (w, h) = (opts.render.width, opts.render.height);
    let frame = render(gpu, scene, &opts.render)?;
    let undrawn = undrawn_light(gpu, scene, &opts.render)?;
    let reference = Tracer::new(
        scene,
        TraceOptions {
            width: w,
            height: h,
            spp: opts.trace_spp,
            ..TraceOptions::default()
        },
    )?
    .render();
    let m = compare::compare(
        compare::Rgba8::new(&reference.rgba8(), w, h),
        compare::Rgba8::new(&frame.rgba, w, h),
    )?;
    let mask = compare::GlassMask::of(compare::ClassIds::new(&reference.class_ids(), w, h));
    let glass_pixels = mask.count();
    let left: f64 = undrawn
        .iter()
        .zip(&mask.pixels)
        .filter(|(_, g)| **g)
        .map(|(u, _)| *u as f64)
        .sum();
    Ok(Fidelity {
        scene: scene.name.clone(),
        width: w,
        height: h,
        adapter: gpu.info.name.clone(),
        backend: format!("{:?}", gpu.info.backend),
        trace_spp: opts.trace_spp,
        glass_flip: m.flip.mean_over(&mask).unwrap_or(0.0),
        whole_flip: m.flip_mean,
        glass_pixels,
        left_out_share: if glass_pixels > 0 {
            left / glass_pixels as f64
        } else {
            0.0
        },
        classes_drawn: frame.classes.iter().filter(|c| c.drawn).count(),
        left_out: frame.left_out,
    })
}
