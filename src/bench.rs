//! `vitreous bench`: what a user feels moving the camera. The camera orbits the scene's target
//! (the point of its line of sight level with the glass); every frame is a new view, timed from
//! the camera's change to the finished image on the GPU: the view's preparation (CPU work and
//! its GPU waits) and the frame. A few of the frames are traced at 1 sample per pixel (the
//! tracer's time) and at `trace_spp x trace_spp` (the reference the renderer's image is judged
//! against, over the image and inside the glass).
use std::time::Instant;

use glam::{DQuat, DVec3};
use vitreous_render::compare::{self, CompareError};
use vitreous_render::gpu::render::{RenderOptions, Renderer};
use vitreous_render::gpu::{Gpu, GpuError};
use vitreous_render::reference::{TraceOptions, Tracer};
use vitreous_render::{Camera, Primitive, Scene};

/// How to benchmark.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BenchOptions {
    /// Frames along the orbit (each a new camera).
    pub frames: usize,
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// The renderer's samples per pixel per axis (1: one sample per pixel).
    pub supersample: u32,
    /// The orbit's sweep, degrees, centred on the scene's own camera.
    pub sweep_deg: f64,
    /// How many of the frames are traced (evenly spread, the first and the last among them).
    pub trace_frames: usize,
    /// The reference's samples per pixel per axis.
    pub trace_spp: u32,
}

impl Default for BenchOptions {
    fn default() -> Self {
        Self {
            frames: 12,
            width: 512,
            height: 512,
            supersample: 1,
            sweep_deg: 30.0,
            trace_frames: 3,
            trace_spp: 4,
        }
    }
}

/// Why a benchmark could not run.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// The options make no benchmark.
    #[error("{0}")]
    Options(String),
    /// The renderer failed.
    #[error(transparent)]
    Gpu(#[from] GpuError),
    /// The tracer could not trace a frame.
    #[error("tracing {scene}: {why}")]
    Trace {
        /// The scene.
        scene: String,
        /// Why.
        why: String,
    },
    /// The images could not be compared.
    #[error(transparent)]
    Compare(#[from] CompareError),
}

/// One scene's figures (the keys of `vitreous bench --json`).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SceneBench {
    /// The scene.
    pub scene: String,
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// The renderer's samples per pixel per axis.
    pub supersample: u32,
    /// Frames timed.
    pub frames: usize,
    /// The adapter.
    pub adapter: String,
    /// Its backend.
    pub backend: String,
    /// Per frame, from the camera's change to the finished image: median, ms.
    pub frame_ms_median: f64,
    /// Its 95th percentile, ms.
    pub frame_ms_p95: f64,
    /// The view's preparation per camera change (CPU work and its GPU waits): median, ms.
    pub view_cpu_ms_median: f64,
    /// The frame on the GPU after the preparation: median, ms.
    pub gpu_frame_ms_median: f64,
    /// The view's preparation by stage: medians, ms (`Renderer::prepare_stages`).
    pub view_stages_ms: std::collections::BTreeMap<String, f64>,
    /// The first view's preparation, when the device compiles its pipelines, ms.
    pub first_view_ms: f64,
    /// Virtual vertices the adaptive tessellation solved on the CPU per camera change (median).
    pub view_solves: usize,
    /// Render and compute passes per frame (median).
    pub passes: u32,
    /// Draw calls per frame (median).
    pub draws: u32,
    /// Triangles drawn per frame (median).
    pub triangles: u32,
    /// Classes drawn per frame (median).
    pub classes_drawn: usize,
    /// The tracer at 1 sample per pixel on the traced frames: median, ms.
    pub trace_1spp_ms: f64,
    /// `trace_1spp_ms / frame_ms_median`.
    pub speedup_vs_trace: f64,
    /// The reference's samples per pixel per axis.
    pub trace_spp: u32,
    /// Mean FLIP of the renderer's image against the reference, over the traced frames.
    pub flip_vs_trace: f64,
    /// The same inside the glass (every pixel whose traced class is not the direct view, dilated
    /// by one pixel).
    pub flip_vs_trace_glass: Option<f64>,
}

/// The point the scene's camera orbits: on its line of sight, level with the glass's centre (the
/// meshes' when there is no glass).
pub fn target(scene: &Scene) -> DVec3 {
    let centres: Vec<DVec3> = scene
        .glass
        .iter()
        .map(|g| match g.primitive {
            Primitive::Cuboid(c) => c.center,
            Primitive::Cylinder(c) => c.base + c.axis * (0.5 * c.height),
            Primitive::Sphere(b) => b.center,
            Primitive::Polyhedron(p) => p.center(),
        })
        .collect();
    let centres = if centres.is_empty() {
        scene
            .meshes
            .iter()
            .flat_map(|m| m.positions.iter().copied())
            .collect()
    } else {
        centres
    };
    let cam = &scene.camera;
    if centres.is_empty() {
        return cam.eye + cam.forward;
    }
    let c = centres.iter().copied().sum::<DVec3>() / centres.len() as f64;
    cam.eye + cam.forward * (c - cam.eye).dot(cam.forward).max(1e-6)
}

/// The scene's camera turned by `angle` radians about the vertical through `target` (the world's
/// +y where the camera's up leans on it, else the camera's up).
pub fn orbit(cam: &Camera, target: DVec3, angle: f64) -> Camera {
    let axis = if cam.up.y.abs() > 0.5 { DVec3::Y } else { cam.up };
    let q = DQuat::from_axis_angle(axis, angle);
    Camera {
        eye: target + q * (cam.eye - target),
        forward: (q * cam.forward).normalize(),
        up: (q * cam.up).normalize(),
        yfov: cam.yfov,
    }
}

/// A median for the JSON: 0 where nothing was measured (no frame traced).
fn median(v: &[f64]) -> f64 {
    crate::stats::median(v).unwrap_or(0.0)
}

/// A quantile for the JSON, 0 where nothing was measured.
fn percentile(v: &[f64], p: f64) -> f64 {
    crate::stats::percentile(v, p).unwrap_or(0.0)
}

/// Benchmarks one scene on `gpu`; `progress` is told what runs.
pub fn bench_scene(
    gpu: &Gpu,
    scene: &Scene,
    opts: &BenchOptions,
    progress: &mut dyn FnMut(&str),
) -> Result<SceneBench, BenchError> {
    if opts.frames == 0 || opts.frames > 100_000 {
        return Err(BenchError::Options(format!(
            "{} frames: must be in 1..=100000",
            opts.frames
        )));
    }
    if !(1..=8).contains(&opts.trace_spp) {
        return Err(BenchError::Options(format!(
            "{} samples per axis for the reference: must be in 1..=8",
            opts.trace_spp
        )));
    }
    let ropts = RenderOptions {
        width: opts.width,
        height: opts.height,
        supersample: opts.supersample,
        ..RenderOptions::default()
    };
    let centre = target(scene);
    let sweep = opts.sweep_deg.to_radians();
    // Frame i's camera, and its scene (for the first view and the tracer).
    let camera = |i: usize| {
        let t = if opts.frames > 1 {
            i as f64 / (opts.frames - 1) as f64 - 0.5
        } else {
            0.0
        };
        orbit(&scene.camera, centre, sweep * t)
    };
    let view = |i: usize| -> Scene {
        let mut s = scene.clone();
        s.camera = camera(i);
        s
    };
    let traced: Vec<usize> = {
        let k = opts.trace_frames.min(opts.frames);
        let mut v: Vec<usize> = (0..k)
            .map(|j| if k > 1 { j * (opts.frames - 1) / (k - 1) } else { 0 })
            .collect();
        v.dedup();
        v
    };
    // The device's first view compiles its pipelines: timed apart, not in the medians.
    progress(&format!("{}: first view", scene.name));
    let start = Instant::now();
    let mut r = Renderer::new(gpu, &view(0), &ropts)?;
    r.frame(gpu)?;
    let first_view_ms = start.elapsed().as_secs_f64() * 1e3;
    let (mut frame_ms, mut view_ms, mut gpu_ms) = (Vec::new(), Vec::new(), Vec::new());
    let (mut passes, mut draws, mut tris, mut drawn) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut solves = Vec::new();
    let mut images = Vec::new();
    let mut stages: std::collections::BTreeMap<String, Vec<f64>> = Default::default();
    for i in 0..opts.frames {
        progress(&format!("{}: frame {}/{}", scene.name, i + 1, opts.frames));
        let start = Instant::now();
        r.set_camera(gpu, camera(i))?;
        let prepared = start.elapsed().as_secs_f64() * 1e3;
        let t = r.frame(gpu)?;
        frame_ms.push(start.elapsed().as_secs_f64() * 1e3);
        view_ms.push(prepared);
        for l in r.prepare_stages() {
            stages.entry(l.stage.to_string()).or_default().push(l.ms);
        }
        gpu_ms.push(t.wall_ms);
        passes.push(t.work.passes as f64);
        draws.push(t.work.draws as f64);
        tris.push(t.work.triangles as f64);
        drawn.push(r.classes().iter().filter(|c| c.drawn).count() as f64);
        solves.push(r.tessellation_solves() as f64);
        if traced.contains(&i) {
            images.push((i, r.image(gpu)?.rgba));
        }
    }
    let (mut trace_ms, mut flips, mut glass) = (Vec::new(), Vec::new(), Vec::new());
    for (i, rgba) in &images {
        progress(&format!("{}: tracing frame {}", scene.name, i + 1));
        let s = view(*i);
        let trace = |spp: u32| {
            let topts = TraceOptions {
                width: opts.width,
                height: opts.height,
                spp,
                ..TraceOptions::default()
            };
            Tracer::new(&s, topts)
                .map(|t| t.render())
                .map_err(|e| BenchError::Trace {
                    scene: scene.name.clone(),
                    why: e.to_string(),
                })
        };
        trace_ms.push(trace(1)?.elapsed.as_secs_f64() * 1e3);
        let reference = trace(opts.trace_spp)?;
        let (w, h) = (opts.width, opts.height);
        let m = compare::compare(
            compare::Rgba8::new(&reference.rgba8(), w, h),
            compare::Rgba8::new(rgba, w, h),
        )?;
        flips.push(m.flip_mean);
        let mask = compare::GlassMask::of(compare::ClassIds::new(&reference.class_ids(), w, h));
        if let Some(g) = m.flip.mean_over(&mask) {
            glass.push(g);
        }
    }
    let frame_ms_median = median(&frame_ms);
    let trace_1spp_ms = median(&trace_ms);
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    Ok(SceneBench {
        scene: scene.name.clone(),
        width: opts.width,
        height: opts.height,
        supersample: opts.supersample,
        frames: opts.frames,
        adapter: gpu.info.name.clone(),
        backend: format!("{:?}", gpu.info.backend),
        frame_ms_median,
        frame_ms_p95: percentile(&frame_ms, 0.95),
        view_cpu_ms_median: median(&view_ms),
        view_stages_ms: stages.into_iter().map(|(k, v)| (k, median(&v))).collect(),
        gpu_frame_ms_median: median(&gpu_ms),
        first_view_ms,
        view_solves: median(&solves) as usize,
        passes: median(&passes) as u32,
        draws: median(&draws) as u32,
        triangles: median(&tris) as u32,
        classes_drawn: median(&drawn) as usize,
        trace_1spp_ms,
        speedup_vs_trace: trace_1spp_ms / frame_ms_median.max(1e-9),
        trace_spp: opts.trace_spp,
        flip_vs_trace: mean(&flips),
        flip_vs_trace_glass: (!glass.is_empty()).then(|| mean(&glass)),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_orbit_keeps_the_target_in_view_at_its_distance() {
        for name in ["cube-graphics", "cylinder-eraser", "display-case"] {
            let scene = vitreous_render::assets::builtin(name).unwrap();
            let c = target(&scene);
            let cam = &scene.camera;
            // On the line of sight.
            let on = (c - cam.eye).normalize();
            assert!(on.dot(cam.forward) > 1.0 - 1e-12, "{name}");
            for deg in [-15.0f64, 0.0, 7.5, 15.0] {
                let o = orbit(cam, c, deg.to_radians());
                assert!(((o.eye - c).length() - (cam.eye - c).length()).abs() < 1e-12);
                let to = (c - o.eye).normalize();
                assert!(
                    to.dot(o.forward) > 1.0 - 1e-12,
                    "{name} at {deg} degrees looks away"
                );
                assert!(o.forward.dot(o.up).abs() < 1e-12 && (o.up.length() - 1.0).abs() < 1e-12);
                // Turned by the angle about the vertical.
                let flat = |v: DVec3| DVec3::new(v.x, 0.0, v.z).normalize();
                let turned = flat(cam.eye - c).dot(flat(o.eye - c)).clamp(-1.0, 1.0).acos();
                assert!((turned - deg.abs().to_radians()).abs() < 1e-9, "{name}: {turned}");
            }
        }
    }
}
