//! A first GPU renderer: the chapter's method on wgpu. The meshes are tessellated; the virtual
//! vertices of every kept class are solved (the parallel-stack classes by the compute pass, the
//! others on the CPU by the core for now); each class's virtual meshes are rasterised into a layer
//! and added, weighted per pixel by the class's share of the pixel's eye ray (exact
//! classification, on the CPU for now), with the background where a class's layer is empty.
use std::time::Instant;

use glam::DMat4;
use rayon::prelude::*;
use vitreous_core::SolveOptions;
use wgpu::util::DeviceExt;

use super::prepare::{self, Meshes};
use super::solve::{StackClass, StackSolver};
use super::{Gpu, GpuError, SHADERS};
use crate::scene::{Primitive, Scene};

/// Where the virtual vertices of the stack classes are solved.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Mode {
    /// A compute pass writes them into a buffer, which the vertex shader reads.
    #[default]
    Compute,
    /// The vertex shader solves each vertex itself (three times, once per triangle corner).
    Vertex,
}

/// The classes kept per pixel for compositing.
const PARTS: usize = super::classify::PARTS;

/// The most slots a frame draws: a layer marks its fragments with their slot in a half float.
const MAX_SLOTS: usize = 2048;

/// Depth bands per layer: a class's virtual objects, and over them those of its inside prefixes
/// (`mesh_common.wgsl`).
const BANDS: u32 = 8;

/// How to render.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderOptions {
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// Tessellation's start: no edge longer than this fraction of the scene's size (default 1/16).
    pub max_edge: f64,
    /// The most triangles after tessellation.
    pub max_triangles: usize,
    /// Where the stack classes' virtual vertices are solved.
    pub mode: Mode,
    /// Adaptive tessellation, the main error-against-run-time knob: split an edge while, seen
    /// through a class some pixel takes, its displaced midpoint lies more than this many output
    /// pixels from where the rasteriser puts it (the chord's midpoint), or while a class's image
    /// ends along it and it is longer than this on screen; starting from edges of `max_edge`.
    /// Default 0.5. `None`: uniform, `max_edge` only.
    pub tolerance: Option<f64>,
    /// Supersampling: `s x s` samples per pixel (rendered at `s` times the size, averaged in
    /// linear light; default 2).
    pub supersample: u32,
    /// Where a class's Fresnel weight comes from: `false` (default) per pixel, from the exact
    /// classification of the sample's eye ray; `true` per vertex, from the solver's path at each
    /// vertex, interpolated across the triangles (the classification then only masks).
    pub vertex_fresnel: bool,
    /// The GPU solvers' iteration budget per frame (Newton steps of the stack solver, and at most
    /// as many Gauss-Newton steps of the shooting solver; default 64, in effect until converged).
    pub max_iterations: u32,
    /// The largest number of events of a drawn class, 1 to 8 (default 8). Up to 4 (the listing's
    /// depth: every class of the chapter's figures) every class is listed; above, a box's deeper
    /// classes are drawn where a grid of exact rays finds them carrying light. Light of deeper
    /// paths shows the background.
    pub max_events: usize,
}

impl Default for RenderOptions {
    fn default() -> Self {
        Self {
            width: 640,
            height: 480,
            max_edge: 1.0 / 16.0,
            max_triangles: 4_000_000,
            supersample: 2,
            mode: Mode::Compute,
            tolerance: Some(0.5),
            vertex_fresnel: false,
            max_iterations: 64,
            max_events: super::classify::DEEP_EVENTS,
        }
    }
}

/// A rendered frame.
#[derive(Clone, Debug)]
pub struct Frame {
    /// Width.
    pub width: u32,
    /// Height.
    pub height: u32,
    /// sRGB RGBA bytes.
    pub rgba: Vec<u8>,
    /// The dominant class of each pixel (the reference tracer's ids).
    pub class_ids: Vec<u32>,
    /// The classes kept for the eye: id, label, triangles with a virtual vertex at every corner,
    /// solved on the GPU, drawn (taken by some pixel's ray).
    pub classes: Vec<(u32, String, usize, bool, bool)>,
    /// Triangles after tessellation.
    pub tessellated_triangles: usize,
    /// The shaders (and variants) the frame runs.
    pub shaders: Vec<String>,
    /// What the renderer leaves out of this scene, in words (its light shows the background).
    pub left_out: Vec<String>,
    /// Milliseconds: solving the virtual vertices (GPU and CPU), classifying, rasterising.
    pub solve_ms: f64,
    /// Classifying the pixels.
    pub classify_ms: f64,
    /// Rasterising and compositing.
    pub raster_ms: f64,
}

/// Renders a scene (its first glass primitive).
pub fn render(gpu: &Gpu, scene: &Scene, opts: &RenderOptions) -> Result<Frame, GpuError> {
    let r = Renderer::new(gpu, scene, opts)?;
    let t = r.frame(gpu)?;
    let mut f = r.image(gpu)?;
    f.classify_ms = t.classify_ms;
    f.raster_ms = t.raster_ms;
    f.solve_ms += t.solve_ms;
    Ok(f)
}

/// [`render`] on a device that may have been lost: a lost device is replaced first (on the same
/// adapter, [`Gpu::revive`]), so that after a loss, reported as [`GpuError::Lost`] by the render
/// it happened in, the next render recreates the device.
pub fn render_reviving(gpu: &mut Gpu, scene: &Scene, opts: &RenderOptions) -> Result<Frame, GpuError> {
    gpu.revive()?;
    render(gpu, scene, opts)
}

fn prepare(gpu: &Gpu, scene: &Scene, opts: &RenderOptions) -> Result<Renderer, GpuError> {
    let ss = opts.supersample.clamp(1, 4);
    let (w, h) = (opts.width * ss, opts.height * ss);
    let eye = scene.camera.eye;
    let sopts = SolveOptions {
        fresnel: scene.fresnel,
        ..SolveOptions::default()
    };
    // The classes, and which of them some (sub)pixel's eye ray takes.
    let class_start = Instant::now();
    let mut laps = super::laps::Laps::new();
    if !(1..=super::classify::DEEP_EVENTS).contains(&opts.max_events) {
        return Err(GpuError::Work(format!(
            "the largest number of events must be 1 to {}, not {}",
            super::classify::DEEP_EVENTS,
            opts.max_events
        )));
    }
    let max_dim = gpu.device.limits().max_texture_dimension_2d;
    if w == 0 || h == 0 || w > max_dim || h > max_dim {
        return Err(GpuError::Limits(format!(
            "an image of {w} x {h} samples ({} x {} pixels, {ss} x {ss} samples each); this adapter's \
             textures are 1 to {max_dim} wide and high",
            opts.width, opts.height
        )));
    }
    // More triangles than the tessellation may make are refused before any work.
    let triangles: usize = scene.meshes.iter().map(|m| m.indices.len()).sum();
    if triangles > opts.max_triangles {
        return Err(GpuError::Limits(format!(
            "the scene has {triangles} triangles, more than the {} the renderer is allowed (max_triangles)",
            opts.max_triangles
        )));
    }
    let kept = prepare::kept_classes(scene, opts.max_events)?;
    laps.lap("class listing");
    let prims: Vec<Primitive> = scene.glass.iter().map(|g| g.primitive).collect();
    let classifier =
        (!prims.is_empty()).then(|| super::classify::GlassClassifier::new(gpu, &prims, scene.fresnel));
    laps.lap("pipelines");
    let (weights, slots) =
        prepare::classify_pixels_timed(gpu, classifier.as_ref(), scene, kept, w, h, &mut laps)?;
    let classify_ms = class_start.elapsed().as_secs_f64() * 1e3;
    if slots.len() > MAX_SLOTS {
        return Err(GpuError::Limits(format!(
            "{} classes to draw, at most {} fit",
            slots.len() - 2,
            MAX_SLOTS - 2
        )));
    }
    // Virtual vertices (one per vertex and slot, at least) beyond a storage binding are refused
    // before the tessellation and the solves.
    let vertices: u64 = scene.meshes.iter().map(|m| m.positions.len() as u64).sum();
    let binding = gpu.device.limits().max_storage_buffer_binding_size;
    if vertices * slots.len() as u64 * 16 > binding {
        return Err(GpuError::Limits(format!(
            "{vertices} vertices seen through {} slots need at least {} bytes of virtual vertices; \
             this adapter binds at most {binding}",
            slots.len(),
            vertices * slots.len() as u64 * 16
        )));
    }
    let solve_start = Instant::now();
    let meshes = prepare::tessellate_meshes(
        scene,
        &slots,
        &weights,
        w,
        h,
        opts.max_edge,
        opts.tolerance.map(|t| t * ss as f64),
        opts.max_triangles,
        &sopts,
    );
    laps.lap("tessellation");
    let positions = &meshes.positions;
    let nv = positions.len();
    let tessellated = meshes.tris.len() / 3;
    let n_slots = slots.len();
    let rel: Vec<[f32; 3]> = positions
        .iter()
        .map(|p| (*p - eye).as_vec3().to_array())
        .collect();
    // Slot 0, the direct view: w is 2 + p for a point inside solid primitive p (no direct ray
    // sees it; the vertex shader reads the mark for every slot).
    let mark: Vec<f32> = positions
        .par_iter()
        .map(|p| prepare::solid_containing(scene, *p).map_or(0.0, |q| 2.0 + q as f32))
        .collect();
    let mut vv: Vec<[f32; 4]> = Vec::with_capacity(n_slots * nv);
    vv.extend(rel.iter().zip(&mark).map(|(r, m)| [r[0], r[1], r[2], *m]));
    // The stack classes on the GPU (one dispatch), the others on the CPU.
    laps.lap("inside marks");
    let solver = StackSolver::new(gpu);
    laps.lap("pipelines");
    let mut stack: Vec<StackClass> = Vec::new();
    let mut stack_slots: Vec<u32> = Vec::new();
    let mut on_gpu = vec![false; n_slots];
    for (k, &ki) in slots.of_slot.iter().enumerate() {
        let c = &slots.kept[ki];
        if let Some(s) = prepare::stack_path(scene, c).and_then(|p| StackClass::from_path(&p, eye)) {
            stack.push(s);
            stack_slots.push(k as u32 + 1);
            on_gpu[k + 1] = true;
        }
    }
    // With the frame's budget: the frame would solve them to the same answer.
    let solved = solver.solve(gpu, &stack, &rel, opts.max_iterations.max(1))?;
    laps.lap("stack solve");
    let mut next_stack = 0;
    for (k, &ki) in slots.of_slot.iter().enumerate() {
        if on_gpu[k + 1] {
            vv.extend_from_slice(&solved[next_stack * nv..(next_stack + 1) * nv]);
            next_stack += 1;
        } else {
            let known = |i: usize| meshes.known[i][k];
            let known: Option<&(dyn Fn(usize) -> Option<glam::DVec3> + Sync)> =
                (meshes.known.len() == nv).then_some(&known);
            vv.extend(prepare::solve_on_cpu(
                scene,
                &slots.kept[ki],
                positions,
                &sopts,
                known,
            ));
        }
    }
    laps.lap("cpu solves");
    // The background slot draws nothing.
    vv.extend(std::iter::repeat_n([0.0, 0.0, 0.0, 1.0], nv));
    // Per-vertex Fresnel weights, where asked for: 1 for the direct view.
    let vw: Vec<f32> = if opts.vertex_fresnel {
        let mut vw = vec![1.0; nv];
        for &ki in &slots.of_slot {
            vw.extend(prepare::vertex_weights(scene, &slots.kept[ki], positions, &sopts));
        }
        vw.extend(std::iter::repeat_n(0.0, nv));
        vw
    } else {
        vec![0.0]
    };
    let solve_ms = solve_start.elapsed().as_secs_f64() * 1e3;
    laps.lap("vertex weights");
    // The listing: every kept class, with the triangles it can draw.
    let tris = &meshes.tris;
    let drawable = |slot: usize| {
        let inside = slots
            .class(slot as u32)
            .filter(|c| c.inside)
            .map(|c| 2.0 + c.prim as f32);
        tris.chunks_exact(3)
            .filter(|t| {
                t.iter().all(|&i| {
                    let m = mark[i as usize];
                    vv[slot * nv + i as usize][3] == 0.0 && inside.map_or(m == 0.0, |q| m == q)
                })
            })
            .count()
    };
    let mut classes = vec![(
        crate::reference::DIRECT,
        "direct".to_string(),
        drawable(0),
        false,
        slots.active[0],
    )];
    for c in &slots.kept {
        classes.push(match c.slot {
            Some(s) => (
                c.id,
                c.label.clone(),
                drawable(s as usize),
                on_gpu[s as usize],
                slots.active[s as usize],
            ),
            None => (c.id, c.label.clone(), 0, false, false),
        });
    }
    laps.lap("class listing");
    let dev = &gpu.device;
    let init = |label: &str, contents: &[u8]| {
        dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(label),
            contents,
            usage: wgpu::BufferUsages::STORAGE,
        })
    };
    let pts: Vec<[f32; 4]> = rel.iter().map(|p| [p[0], p[1], p[2], 0.0]).collect();
    let data: Vec<f32> = stack.iter().flat_map(|c| c.0).collect();
    // The other classes (curved glass, a box's non-parallel chains) are refined on the GPU each
    // frame by shooting, from the core's answers.
    let shoot_classes: Vec<super::solve::ShootClass> = (1..n_slots - 1)
        .filter(|&s| !on_gpu[s])
        .filter_map(|s| {
            let c = slots.class(s as u32)?;
            super::solve::ShootClass::new(s as u32, c.prim, &c.key)
        })
        .collect();
    let points_b = init("points", bytemuck::cast_slice(&pts));
    let shoot = (!shoot_classes.is_empty()).then(|| {
        let data: Vec<u32> = shoot_classes.iter().flat_map(|c| c.0).collect();
        let prim_data: Vec<super::classify::PrimU> =
            prims.iter().map(|p| super::classify::prim_u(p, eye)).collect();
        ShootFrame {
            solver: super::solve::ShootSolver::new(gpu, &prims),
            data: init("shoot classes", bytemuck::cast_slice(&data)),
            prims: init("primitives", bytemuck::cast_slice(&prim_data)),
            classes: shoot_classes.len() as u32,
        }
    });
    laps.lap("pipelines");
    let compute = (!stack.is_empty()).then(|| StackFrame {
        solver,
        data: init("stack classes", bytemuck::cast_slice(&data)),
        slots: init("stack slots", bytemuck::cast_slice(&stack_slots)),
        classes: stack.len() as u32,
    });
    let mut slot_class = vec![u32::MAX; n_slots];
    for (k, &slot) in stack_slots.iter().enumerate() {
        slot_class[slot as usize] = k as u32;
    }
    let vertex_mode = match (&compute, opts.mode) {
        (Some(c), Mode::Vertex) => Some((
            &points_b,
            &c.data,
            init("slot classes", bytemuck::cast_slice(&slot_class)),
        )),
        _ => None,
    };
    let raster = Raster::new(
        gpu,
        scene,
        w,
        h,
        &vv,
        &vw,
        &meshes,
        &weights,
        &slots,
        vertex_mode.as_ref().map(|(p, d, sc)| (*p, *d, sc)),
        opts.max_iterations.max(1),
        &mut laps,
    )?;
    let mut shaders: Vec<String> = Vec::new();
    if let Some(c) = &classifier {
        shaders.push(c.variant().to_string());
    }
    if compute.is_some() && opts.mode == Mode::Compute {
        shaders.push("stack.wgsl".into());
    }
    if shoot.is_some() && opts.mode == Mode::Compute {
        let k = super::classify::kinds(&prims);
        let names: Vec<&str> = ["box", "cylinder", "ball"]
            .into_iter()
            .zip(k)
            .filter_map(|(n, has)| has.then_some(n))
            .collect();
        shaders.push(format!("shoot.wgsl [{}]", names.join(", ")));
    }
    shaders.push(
        if vertex_mode.is_some() {
            "mesh_solve.wgsl"
        } else {
            "mesh.wgsl"
        }
        .into(),
    );
    shaders.push("composite.wgsl".into());
    let shoot_now = shoot.is_some() && opts.mode == Mode::Compute;
    Ok(Renderer {
        mode: opts.mode,
        raster,
        visible: slots.active.clone(),
        slots,
        classes,
        tessellated,
        init_ms: solve_ms + classify_ms,
        compute,
        shoot,
        points: points_b,
        shaders,
        left_out: left_out(scene, opts.max_events),
        iterations: opts.max_iterations.max(1),
        nv: nv as u32,
        ss,
        out: (opts.width, opts.height),
        timer: super::timer::Timer::new(gpu),
        laps,
        // The stack classes are solved; the shooting refines from the core's answers.
        stale: Stale {
            solve: shoot_now.into(),
            raster: true.into(),
        },
    })
}

/// What the renderer leaves out of a scene.
fn left_out(scene: &Scene, max_events: usize) -> Vec<String> {
    let listing = vitreous_core::ClassOptions::default().max_events;
    let mut out = vec![if max_events > listing {
        format!(
            "paths of more than {listing} events at a primitive's surfaces, except a box's up to \
             {max_events} that carry light on a grid of exact rays"
        )
    } else {
        format!("paths of more than {max_events} events at a primitive's surfaces")
    }];
    if scene.glass.len() > 1 {
        out.push("paths that meet two primitives (one piece of glass seen in or through another)".into());
    }
    out
}

/// The per-frame refinement of the other classes by shooting.
struct ShootFrame {
    solver: super::solve::ShootSolver,
    data: wgpu::Buffer,
    prims: wgpu::Buffer,
    classes: u32,
}

/// The per-frame solve of the stack classes.
struct StackFrame {
    solver: StackSolver,
    data: wgpu::Buffer,
    slots: wgpu::Buffer,
    classes: u32,
}

/// A scene prepared for the GPU, for one camera and size: tessellated meshes, the classes, the
/// CPU-solved virtual vertices, pipelines, buffers and targets. Each [`Renderer::frame`] runs the
/// per-frame GPU work (the stack solve, the box classification, the class layers); [`Renderer::image`]
/// reads the result back.
pub struct Renderer {
    mode: Mode,
    raster: Raster,
    slots: prepare::Slots,
    classes: Vec<(u32, String, usize, bool, bool)>,
    tessellated: usize,
    init_ms: f64,
    compute: Option<StackFrame>,
    shoot: Option<ShootFrame>,
    points: wgpu::Buffer,
    shaders: Vec<String>,
    left_out: Vec<String>,
    iterations: u32,
    nv: u32,
    ss: u32,
    out: (u32, u32),
    timer: Option<super::timer::Timer>,
    /// Per slot, whether its layer is drawn: the active slots, less those hidden.
    visible: Vec<bool>,
    /// The preparation's stages.
    laps: super::laps::Laps,
    /// What the next frame must run.
    stale: Stale,
}

/// A slot of a frame (see [`Renderer::slots`]).
#[derive(Clone, Debug, PartialEq)]
pub struct SlotInfo {
    /// The slot.
    pub slot: u32,
    /// The tracer's id of its class ([`crate::reference::OTHER`] for classes beyond the listing).
    pub id: u32,
    /// Its label.
    pub label: String,
    /// Some sample's eye ray takes it.
    pub active: bool,
    /// Its layer is drawn.
    pub visible: bool,
}

/// Where a frame's times come from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum TimingSource {
    /// GPU timestamp queries at the beginning and end of each stage's passes.
    GpuTimestamps,
    /// CPU wall time around each stage's submitted work, waiting for the GPU after each.
    #[default]
    CpuWallTime,
}

impl TimingSource {
    /// `gpu-timestamps` or `cpu-wall-time`.
    pub fn name(self) -> &'static str {
        match self {
            TimingSource::GpuTimestamps => "gpu-timestamps",
            TimingSource::CpuWallTime => "cpu-wall-time",
        }
    }
}

/// The time of one frame's stages, milliseconds: GPU timestamps where the device has them, else
/// the wall time of each stage (each waits for the GPU).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Timing {
    /// The virtual vertices of the stack classes (compute pass).
    pub solve_ms: f64,
    /// The per-pixel classification (compute pass; none for curved glass, classified once).
    pub classify_ms: f64,
    /// The class layers and their compositing.
    pub raster_ms: f64,
    /// All of it.
    pub total_ms: f64,
    /// The CPU wall time of the whole frame (each stage waited for), whatever the source.
    pub wall_ms: f64,
    /// The CPU wall time of the solve stage.
    pub wall_solve_ms: f64,
    /// Where the times come from.
    pub source: TimingSource,
    /// What the frame ran.
    pub work: FrameWork,
}

/// What one frame ran on the GPU.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FrameWork {
    /// Compute and render passes.
    pub passes: u32,
    /// Draw calls.
    pub draws: u32,
    /// Triangles drawn (of the class layers).
    pub triangles: u32,
    /// Compute dispatches.
    pub dispatches: u32,
    /// Queue submits (each waited for).
    pub submits: u32,
}

/// Which of a frame's stages must run again (set when what they depend on changes).
#[derive(Debug, Default)]
struct Stale {
    /// The GPU solves (the stack classes and the shooting).
    solve: std::sync::atomic::AtomicBool,
    /// The class layers and their compositing.
    raster: std::sync::atomic::AtomicBool,
}

impl Renderer {
    /// Prepares a scene (see [`render`]).
    pub fn new(gpu: &Gpu, scene: &Scene, opts: &RenderOptions) -> Result<Self, GpuError> {
        gpu.checked("the preparation", || prepare(gpu, scene, opts))
    }

    /// Runs one frame on the GPU, in one command buffer and one submit, and waits for it. Only
    /// what changed since the last frame runs: the first frame of a renderer refines the
    /// virtual vertices by shooting (the stack classes were solved by the preparation, with the
    /// same budget) and draws the layers; a frame after [`Renderer::set_visible`] draws the layers;
    /// a frame after nothing changed runs nothing ([`FrameWork`] counts what ran).
    pub fn frame(&self, gpu: &Gpu) -> Result<Timing, GpuError> {
        gpu.checked("a frame", || self.frame_unchecked(gpu, false))
    }

    /// Runs every stage of a frame, whether or not what it depends on changed, waiting for the
    /// GPU after each: each stage's wall time where the device has no timestamps (what
    /// `vitreous render` and the report print). The frame's image is the same as
    /// [`Renderer::frame`]'s.
    pub fn frame_by_stage(&self, gpu: &Gpu) -> Result<Timing, GpuError> {
        self.invalidate();
        gpu.checked("a frame", || self.frame_unchecked(gpu, true))
    }

    /// Marks every stage of the next frame as to be run again (the solve, the layers), as though
    /// what they depend on had changed.
    pub fn invalidate(&self) {
        use std::sync::atomic::Ordering::Relaxed;
        self.stale.solve.store(self.solves_per_frame(), Relaxed);
        self.stale.raster.store(true, Relaxed);
    }

    /// Whether a frame has GPU solves to run: the refinement by shooting, the stack solve in
    /// [`Mode::Compute`].
    fn solves_per_frame(&self) -> bool {
        self.mode == Mode::Compute && (self.compute.is_some() || self.shoot.is_some())
    }

    fn frame_unchecked(&self, gpu: &Gpu, by_stage: bool) -> Result<Timing, GpuError> {
        use std::sync::atomic::Ordering::Relaxed;
        let wait = || -> Result<(), GpuError> {
            gpu.device
                .poll(wgpu::PollType::wait_indefinitely())
                .map(|_| ())
                .map_err(|e| GpuError::Work(e.to_string()))
        };
        let t0 = Instant::now();
        let solve = self.stale.solve.swap(false, Relaxed) && self.solves_per_frame();
        let raster = self.stale.raster.swap(false, Relaxed);
        let mut work = FrameWork::default();
        let mut enc = gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("frame") });
        let shoot = self.shoot.as_ref().filter(|_| solve);
        let stack = self.compute.as_ref().filter(|_| solve);
        if let Some(c) = stack {
            c.solver.encode(
                gpu,
                &mut enc,
                self.nv,
                c.classes,
                self.iterations,
                &self.points,
                &c.data,
                &self.raster.vv_b,
                &c.slots,
                self.timer
                    .as_ref()
                    .map(|t| t.compute_part(0, true, shoot.is_none())),
            );
            work.passes += 1;
            work.dispatches += 1;
        }
        if let Some(s) = shoot {
            s.solver.encode(
                gpu,
                &mut enc,
                self.nv,
                s.classes,
                self.iterations.min(8),
                &self.points,
                &s.data,
                &self.raster.vv_b,
                &s.prims,
                self.timer
                    .as_ref()
                    .map(|t| t.compute_part(0, stack.is_none(), true)),
            );
            work.passes += 1;
            work.dispatches += 1;
        }
        if by_stage && solve {
            gpu.queue.submit([std::mem::replace(
                &mut enc,
                gpu.device
                    .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("frame") }),
            )
            .finish()]);
            work.submits += 1;
            wait()?;
        }
        let t1 = Instant::now();
        if raster {
            let drawn = self.raster.encode(
                &gpu.queue,
                &mut enc,
                &self.slots,
                &self.visible,
                self.timer.as_ref(),
            );
            work.passes += drawn.passes;
            work.draws += drawn.draws;
            work.triangles += drawn.triangles;
        }
        if work.passes > 0 || work.submits > 0 {
            gpu.queue.submit([enc.finish()]);
            work.submits += 1;
            wait()?;
        }
        let t2 = Instant::now();
        let ms = |a: Instant, b: Instant| (b - a).as_secs_f64() * 1e3;
        if let Some(timer) = self.timer.as_ref().filter(|_| work.passes > 0) {
            let [solve_ms, classify_ms, raster_ms] = timer.read(gpu, [solve, false, raster])?;
            return Ok(Timing {
                solve_ms,
                classify_ms,
                raster_ms,
                total_ms: solve_ms + classify_ms + raster_ms,
                wall_ms: ms(t0, t2),
                wall_solve_ms: ms(t0, t1),
                source: TimingSource::GpuTimestamps,
                work,
            });
        }
        // One submit: the stages are not told apart (all of it counts as the raster's).
        let (solve_ms, raster_ms) = if by_stage {
            (ms(t0, t1), ms(t1, t2))
        } else {
            (0.0, ms(t0, t2))
        };
        Ok(Timing {
            solve_ms,
            classify_ms: 0.0,
            raster_ms,
            total_ms: ms(t0, t2),
            wall_ms: ms(t0, t2),
            wall_solve_ms: ms(t0, t1),
            source: TimingSource::CpuWallTime,
            work,
        })
    }

    /// Each drawn slot's contribution alone (the chapter's Figs. 15 and 17): the slot (its id,
    /// which classes beyond the listing share as [`crate::reference::OTHER`], and its label, which
    /// is its own; the background's is the light no drawn class carries) and sRGB RGBA. Runs a
    /// frame per slot.
    pub fn layers(&self, gpu: &Gpu) -> Result<Vec<(SlotInfo, Vec<u8>)>, GpuError> {
        gpu.checked("the layers", || self.layers_unchecked(gpu))
    }

    fn layers_unchecked(&self, gpu: &Gpu) -> Result<Vec<(SlotInfo, Vec<u8>)>, GpuError> {
        let mut out = Vec::new();
        let active = &self.slots.active;
        for info in self.slots().into_iter().filter(|i| i.active) {
            let mut only = vec![false; active.len()];
            only[info.slot as usize] = true;
            self.raster.draw(gpu, &self.slots, &only);
            out.push((info, self.image_unchecked(gpu)?.rgba));
        }
        // Leave the frame in place.
        self.raster.draw(gpu, &self.slots, &self.visible);
        Ok(out)
    }

    /// The frame's slots in drawing order: slot 0 the direct view, then the kept classes some ray
    /// takes or could take, then the background (light no drawn class carries).
    pub fn slots(&self) -> Vec<SlotInfo> {
        (0..self.slots.len() as u32)
            .map(|s| SlotInfo {
                slot: s,
                id: self.slots.id(s),
                label: if s == 0 {
                    "direct".into()
                } else if s == self.slots.background() {
                    "background (light of no drawn class)".into()
                } else {
                    self.slots.class(s).map_or_else(String::new, |c| c.label.clone())
                },
                active: self.slots.active[s as usize],
                visible: self.visible[s as usize],
            })
            .collect()
    }

    /// Every kept class: id, label, triangles with a virtual vertex at every corner, solved on
    /// the GPU, drawn (some sample's ray takes it); the direct view first.
    pub fn classes(&self) -> &[(u32, String, usize, bool, bool)] {
        &self.classes
    }

    /// What the renderer leaves out of this scene, in words.
    pub fn left_out(&self) -> &[String] {
        &self.left_out
    }

    /// The shaders (and variants) a frame runs.
    pub fn shaders(&self) -> &[String] {
        &self.shaders
    }

    /// Triangles after tessellation.
    pub fn triangles(&self) -> usize {
        self.tessellated
    }

    /// The preparation's milliseconds (classification, tessellation, solves).
    pub fn prepare_ms(&self) -> f64 {
        self.init_ms
    }

    /// The preparation's stages and their CPU milliseconds, in order.
    pub fn prepare_laps(&self) -> &[super::laps::Lap] {
        self.laps.laps()
    }

    /// The milliseconds of the preparation's stages named `stage` ("pixel classification", ...).
    pub fn prepare_stage_ms(&self, stage: &str) -> f64 {
        self.laps.ms(stage)
    }

    /// The tracer's id of each slot (see [`Renderer::slots`]).
    pub fn slot_ids(&self) -> Vec<u32> {
        (0..self.slots.len() as u32).map(|s| self.slots.id(s)).collect()
    }

    /// Shows or hides a slot's layer in the next frames (a slot no ray takes stays hidden).
    pub fn set_visible(&mut self, slot: u32, visible: bool) {
        let s = slot as usize;
        if s < self.visible.len() {
            let v = visible && self.slots.active[s];
            if self.visible[s] != v {
                self.visible[s] = v;
                self.stale
                    .raster
                    .store(true, std::sync::atomic::Ordering::Relaxed);
            }
        }
    }

    /// Per slot, from the last frame's class map: the share of the samples it dominates and its
    /// mean weight there (its Fresnel weight, or the share of the sample's light it carries).
    pub fn shares(&self, gpu: &Gpu) -> Result<Vec<(f64, f64)>, GpuError> {
        let ids = gpu.checked("the class shares", || self.raster.read(gpu, &self.raster.ids))?;
        let mut sums = vec![(0usize, 0.0f64); self.slots.len()];
        for px in ids.chunks_exact(3) {
            let v = px[0].round() as usize;
            if let Some(e) = v.checked_sub(1).and_then(|s| sums.get_mut(s)) {
                e.0 += 1;
                e.1 += px[1] as f64;
            }
        }
        let n = (ids.len() / 3).max(1) as f64;
        Ok(sums
            .into_iter()
            .map(|(c, w)| (c as f64 / n, if c > 0 { w / c as f64 } else { 0.0 }))
            .collect())
    }

    /// The output size (before supersampling).
    pub fn size(&self) -> (u32, u32) {
        self.out
    }

    /// The samples per pixel along each axis.
    pub fn supersample(&self) -> u32 {
        self.ss
    }

    /// The accumulated image and the class-id target (slot + 1 and its weight in `r`, `g`), both
    /// `supersample` times the output size; for [`super::Presenter`].
    pub fn targets(&self) -> (&wgpu::Texture, &wgpu::Texture) {
        (&self.raster.accum, &self.raster.ids)
    }

    /// The accumulated image of the last frame (linear RGB in `Rgba16Float`, `supersample` times the
    /// output size): for a program of its own to sample or copy into its render target.
    pub fn texture(&self) -> &wgpu::Texture {
        &self.raster.accum
    }

    /// Reads the last frame back: the image (averaged over the supersamples) and what was drawn.
    pub fn image(&self, gpu: &Gpu) -> Result<Frame, GpuError> {
        gpu.checked("the read-back", || self.image_unchecked(gpu))
    }

    fn image_unchecked(&self, gpu: &Gpu) -> Result<Frame, GpuError> {
        let linear = self.raster.read(gpu, &self.raster.accum)?;
        let ids = self.raster.read(gpu, &self.raster.ids)?;
        let (ow, oh) = self.out;
        let (ss, w) = (self.ss, self.raster.w);
        let mut rgba = Vec::with_capacity((ow * oh * 4) as usize);
        let inv = 1.0 / (ss * ss) as f64;
        for j in 0..oh {
            for i in 0..ow {
                let mut c = [0f64; 3];
                for b in 0..ss {
                    for a in 0..ss {
                        let k = ((j * ss + b) * w + i * ss + a) as usize;
                        for ch in 0..3 {
                            c[ch] += linear[3 * k + ch] as f64;
                        }
                    }
                }
                for ch in c {
                    rgba.push(crate::linear_to_srgb(ch * inv));
                }
                rgba.push(255);
            }
        }
        Ok(Frame {
            width: ow,
            height: oh,
            rgba,
            class_ids: self.class_ids(&ids),
            classes: self.classes.clone(),
            tessellated_triangles: self.tessellated,
            shaders: self.shaders.clone(),
            left_out: self.left_out.clone(),
            solve_ms: self.init_ms,
            classify_ms: 0.0,
            raster_ms: 0.0,
        })
    }

    /// The class map of the last frame: per output pixel the class its samples show with the most
    /// weight (each sample's dominant class, or the inside class whose object hides it), from the
    /// id target the compositing wrote (`slot + 1`, 0 where nothing was composited, and the weight).
    fn class_ids(&self, ids: &[f32]) -> Vec<u32> {
        let (ow, oh) = self.out;
        let (ss, w) = (self.ss, self.raster.w);
        let mut out = Vec::with_capacity((ow * oh) as usize);
        let mut votes: Vec<(u32, f32)> = Vec::new();
        for j in 0..oh {
            for i in 0..ow {
                votes.clear();
                for b in 0..ss {
                    for a in 0..ss {
                        let k = ((j * ss + b) * w + i * ss + a) as usize;
                        let (v, wt) = (ids[3 * k].round() as u32, ids[3 * k + 1]);
                        match votes.iter_mut().find(|e| e.0 == v) {
                            Some(e) => e.1 += wt,
                            None => votes.push((v, wt)),
                        }
                    }
                }
                let best = votes
                    .iter()
                    .fold((0, -1.0), |b, e| if e.1 > b.1 { *e } else { b })
                    .0;
                out.push(match best {
                    0 => crate::reference::OTHER,
                    v => self.slots.id(v - 1),
                });
            }
        }
        out
    }
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct CameraU {
    view_proj: [[f32; 4]; 4],
    vertices: u32,
    pad: [u32; 3],
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct FrameU {
    width: u32,
    parts: u32,
    background: u32,
    slots: u32,
    color: [f32; 4],
}

/// One draw of a class layer, as `mesh_common.wgsl` reads it (its instance index is the draw's).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
struct DrawU {
    /// The slot whose virtual vertices are drawn (the layer's own, or an inside prefix's).
    slot: u32,
    /// The depth band, nearest first.
    band: u32,
    /// 1 for the layer's own class.
    own: u32,
    /// p + 1 for a class of primitive p that ends inside its glass, else 0.
    inside: u32,
    /// The frame's clip coordinates onto the layer's tile: `sx, ox, sy, oy`.
    to_tile: [f32; 4],
}

/// One draw call of a class layer: a run of the drawn-triangle list (three vertices each), the
/// mesh's texture, and the draw ([`DrawU`]) as its instance.
#[derive(Clone, Debug, PartialEq)]
struct DrawCall {
    vertices: std::ops::Range<u32>,
    texture: usize,
    draw: u32,
}

/// The page of a slot without a tile: its layer is the background everywhere.
const NO_TILE: u32 = u32::MAX;

/// A slot's tile as `composite.wgsl` reads it.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
struct TileU {
    offset: [i32; 2],
    page: u32,
    shown: u32,
}

/// The transform of a frame's clip coordinates (frame `w x h`) onto `tile` of a `page`-sized page.
fn to_tile(tile: &super::atlas::Tile, (w, h): (u32, u32), page: (u32, u32)) -> [f32; 4] {
    let [dx, dy] = tile.offset().map(f64::from);
    let (w, h, pw, ph) = (w as f64, h as f64, page.0 as f64, page.1 as f64);
    [
        (w / pw) as f32,
        ((w + 2.0 * dx) / pw - 1.0) as f32,
        (h / ph) as f32,
        (1.0 - h / ph - 2.0 * dy / ph) as f32,
    ]
}

/// A texture's mip chain, each level the 2 x 2 box average of the one above in linear light
/// (odd sizes clamp), from the first level no wider or higher than `max_dim` (a texture larger
/// than the adapter allows is drawn from its smaller levels): the first level's size, the level
/// count and the bytes, level after level. Works in f32 (16 bytes per texel of the largest level).
fn mip_chain(t: &crate::scene::Texture, max_dim: u32) -> ((u32, u32), u32, Vec<u8>) {
    let lut: Vec<f32> = (0..=255u8).map(|c| crate::srgb_to_linear(c) as f32).collect();
    let (mut w, mut h) = (t.width as usize, t.height as usize);
    let max = max_dim.max(1) as usize;
    let mut data: Vec<u8> = Vec::new();
    let mut first: Option<(u32, u32)> = None;
    let mut levels = 0;
    let fits = |w: usize, h: usize| w <= max && h <= max;
    if fits(w, h) {
        data.extend(t.rgba.iter().flatten());
        first = Some((w as u32, h as u32));
        levels = 1;
    }
    let mut cur: Vec<[f32; 4]> = t
        .rgba
        .iter()
        .map(|p| {
            [
                lut[p[0] as usize],
                lut[p[1] as usize],
                lut[p[2] as usize],
                p[3] as f32,
            ]
        })
        .collect();
    while w > 1 || h > 1 {
        let (nw, nh) = ((w / 2).max(1), (h / 2).max(1));
        let mut next = vec![[0.0f32; 4]; nw * nh];
        for j in 0..nh {
            for i in 0..nw {
                let mut acc = [0.0f32; 4];
                for (di, dj) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                    let p = cur[(2 * j + dj).min(h - 1) * w + (2 * i + di).min(w - 1)];
                    for k in 0..4 {
                        acc[k] += 0.25 * p[k];
                    }
                }
                next[j * nw + i] = acc;
            }
        }
        cur = next;
        (w, h) = (nw, nh);
        if fits(w, h) {
            for p in &cur {
                data.extend([
                    crate::linear_to_srgb(p[0] as f64),
                    crate::linear_to_srgb(p[1] as f64),
                    crate::linear_to_srgb(p[2] as f64),
                    p[3].round().clamp(0.0, 255.0) as u8,
                ]);
            }
            first.get_or_insert((w as u32, h as u32));
            levels += 1;
        }
    }
    (first.unwrap_or((1, 1)), levels.max(1), data)
}

fn f16_to_f32(h: u16) -> f32 {
    let s = ((h >> 15) & 1) as u32;
    let e = ((h >> 10) & 0x1f) as i32;
    let m = (h & 0x3ff) as u32;
    let v = if e == 0 {
        (m as f32) * 2f32.powi(-24)
    } else if e == 31 {
        if m == 0 { f32::INFINITY } else { f32::NAN }
    } else {
        (1.0 + m as f32 / 1024.0) * 2f32.powi(e - 15)
    };
    if s == 1 { -v } else { v }
}

/// The GPU objects of a frame, built once: pipelines, buffers, textures, targets.
struct Raster {
    w: u32,
    mesh_p: wgpu::RenderPipeline,
    comp_p: wgpu::RenderPipeline,
    mesh_bg: wgpu::BindGroup,
    comp_bg: wgpu::BindGroup,
    tex_bgs: Vec<wgpu::BindGroup>,
    atlas: super::atlas::Atlas,
    /// Per page of the atlas, its layer and depth views.
    page_v: Vec<(wgpu::TextureView, wgpu::TextureView)>,
    /// Per slot, its draw calls.
    calls: Vec<Vec<DrawCall>>,
    tiles_b: wgpu::Buffer,
    accum_v: wgpu::TextureView,
    accum: wgpu::Texture,
    ids: wgpu::Texture,
    ids_v: wgpu::TextureView,
    bg_color: wgpu::Color,
    vv_b: wgpu::Buffer,
}

impl Raster {
    #[allow(clippy::too_many_arguments)]
    fn new(
        gpu: &Gpu,
        scene: &Scene,
        w: u32,
        h: u32,
        vv: &[[f32; 4]],
        vw: &[f32],
        meshes: &Meshes,
        weights: &[u32],
        slots: &prepare::Slots,
        vertex_mode: Option<(&wgpu::Buffer, &wgpu::Buffer, &wgpu::Buffer)>,
        iterations: u32,
        laps: &mut super::laps::Laps,
    ) -> Result<Self, GpuError> {
        let (uvs, tris, ranges) = (&meshes.uvs, &meshes.tris, &meshes.ranges);
        let (nv, size) = (meshes.positions.len(), meshes.size);
        let dev = &gpu.device;
        let limits = dev.limits();
        for (what, bytes) in [
            ("virtual vertices", vv.len() * 16),
            ("pixel weights", weights.len() * 4),
        ] {
            if bytes as u64 > limits.max_storage_buffer_binding_size {
                return Err(GpuError::Limits(format!("{what}: {bytes} bytes")));
            }
        }
        if tris.is_empty() {
            return Err(GpuError::Work("the scene has no triangles".into()));
        }
        let module = |name: &str| {
            let src = SHADERS
                .iter()
                .find(|s| s.0 == name)
                .map(|s| s.1)
                .unwrap_or_default();
            dev.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(name),
                source: wgpu::ShaderSource::Wgsl(src.into()),
            })
        };
        let mesh_name = if vertex_mode.is_some() {
            "mesh_solve.wgsl"
        } else {
            "mesh.wgsl"
        };
        laps.lap("buffers");
        let hdr = wgpu::TextureFormat::Rgba16Float;
        let usage_rt = wgpu::TextureUsages::RENDER_ATTACHMENT
            | wgpu::TextureUsages::TEXTURE_BINDING
            | wgpu::TextureUsages::COPY_SRC;
        let tex2d = |label: &str, format, usage| gpu.texture_2d(label, (w, h), format, usage);
        let background = slots.background();
        // The image: the compositing sums the classes in f32 and writes the sum once, kept in f32
        // where the device also blends f32 (as it did when each class was blended in), else in
        // half floats.
        let sum_format = if dev.features().contains(wgpu::Features::FLOAT32_BLENDABLE) {
            wgpu::TextureFormat::Rgba32Float
        } else {
            hdr
        };
        let accum = tex2d("accumulated", sum_format, usage_rt);
        let ids = tex2d("class ids", hdr, usage_rt);
        let (accum_v, ids_v) = (
            accum.create_view(&Default::default()),
            ids.create_view(&Default::default()),
        );
        // The camera at the origin (coordinates relative to the eye), the tracer's pinhole.
        let cam = &scene.camera;
        let (f, u) = (cam.forward, cam.up);
        let r = f.cross(u);
        let view = DMat4::from_cols(
            glam::DVec4::new(r.x, u.x, -f.x, 0.0),
            glam::DVec4::new(r.y, u.y, -f.y, 0.0),
            glam::DVec4::new(r.z, u.z, -f.z, 0.0),
            glam::DVec4::W,
        );
        // Right-handed perspective to wgpu's depth range [0, 1].
        let (near, far) = (1e-4 * size, 1e3 * size);
        let fy = 1.0 / (0.5 * cam.yfov).tan();
        let aspect = w as f64 / h as f64;
        let proj = DMat4::from_cols(
            glam::DVec4::new(fy / aspect, 0.0, 0.0, 0.0),
            glam::DVec4::new(0.0, fy, 0.0, 0.0),
            glam::DVec4::new(0.0, 0.0, far / (near - far), -1.0),
            glam::DVec4::new(0.0, 0.0, near * far / (near - far), 0.0),
        );
        let cam_u = CameraU {
            view_proj: (proj * view).as_mat4().to_cols_array_2d(),
            vertices: nv as u32,
            pad: [0; 3],
        };
        let buf = |label: &str, contents: &[u8], usage| {
            dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents,
                usage,
            })
        };
        let storage = wgpu::BufferUsages::STORAGE;
        let cam_b = buf("camera", bytemuck::bytes_of(&cam_u), wgpu::BufferUsages::UNIFORM);
        let vv_b = buf("virtual vertices", bytemuck::cast_slice(vv), storage);
        let vw_b = buf("vertex weights", bytemuck::cast_slice(vw), storage);
        let uv_b = buf("uvs", bytemuck::cast_slice(uvs), storage);
        let tri_b = buf("triangles", bytemuck::cast_slice(tris), storage);
        let replace = |format| {
            Some(wgpu::ColorTargetState {
                format,
                blend: None,
                write_mask: wgpu::ColorWrites::ALL,
            })
        };
        let bg = scene.background;
        let frame_u = FrameU {
            width: w,
            parts: PARTS as u32,
            background,
            slots: slots.len() as u32,
            color: [bg[0] as f32, bg[1] as f32, bg[2] as f32, 0.0],
        };
        // Each layer's draws: its inside prefixes' virtual objects, nearest first, then its own.
        let mut draws: Vec<DrawU> = Vec::new();
        let mut calls: Vec<Vec<DrawCall>> = vec![Vec::new(); slots.len()];
        let mut tri_list: Vec<u32> = Vec::new();
        let view_proj = glam::Mat4::from_cols_array_2d(&cam_u.view_proj);
        let margin = 2.0;
        let lands = |s: usize, inside: u32, tri: &[u32], b: &[u32; 4]| -> bool {
            let mut lo = glam::Vec2::splat(f32::INFINITY);
            let mut hi = glam::Vec2::splat(f32::NEG_INFINITY);
            let mut behind = false;
            for &i in tri {
                let v = vv[s * nv + i as usize];
                let m = vv[i as usize][3];
                let side = if m >= 2.0 {
                    inside == m as u32 - 1
                } else {
                    inside == 0
                };
                if v[3] > 0.0 || !side {
                    return false;
                }
                let q = view_proj * glam::Vec4::new(v[0], v[1], v[2], 1.0);
                if q.w <= 0.0 {
                    behind = true;
                    continue;
                }
                let px = glam::Vec2::new(
                    (q.x / q.w + 1.0) * 0.5 * w as f32,
                    (1.0 - q.y / q.w) * 0.5 * h as f32,
                );
                lo = lo.min(px);
                hi = hi.max(px);
            }
            behind
                || (hi.x + margin >= b[0] as f32
                    && lo.x - margin <= b[2] as f32
                    && hi.y + margin >= b[1] as f32
                    && lo.y - margin <= b[3] as f32)
        };
        for slot in 0..slots.len() {
            if !slots.active[slot] || slot as u32 == background {
                continue;
            }
            let bounds = slots.bounds[slot];
            let over = &slots.overlays[slot];
            let layer = over.iter().copied().chain([slot as u32]).enumerate();
            for (band, s) in layer.take(BANDS as usize) {
                let inside = slots
                    .class(s)
                    .filter(|c| c.inside)
                    .map_or(0, |c| c.prim as u32 + 1);
                let k = draws.len() as u32;
                draws.push(DrawU {
                    slot: s,
                    band: band as u32,
                    own: u32::from(s == slot as u32),
                    inside,
                    to_tile: [0.0; 4],
                });
                // Only the triangles that can land in the tile: every corner with a path
                // through the class and on the class's side of the glass, and the virtual
                // triangle's pixels (2 of margin, for the shooting's refinement) meeting the tile.
                for &(first, end, texture) in ranges {
                    let start = tri_list.len() as u32;
                    tri_list.extend(
                        (first / 3..end / 3)
                            .filter(|&t| lands(s as usize, inside, &tris[3 * t as usize..][..3], &bounds)),
                    );
                    let end = tri_list.len() as u32;
                    if end > start {
                        calls[slot].push(DrawCall {
                            vertices: 3 * start..3 * end,
                            texture,
                            draw: k,
                        });
                    }
                }
            }
        }
        // The class layers: a tile per slot that draws something, on pages of the frame's size.
        let tile_bounds: Vec<Option<[u32; 4]>> = (0..slots.len())
            .map(|s| (!calls[s].is_empty()).then_some(slots.bounds[s]))
            .collect();
        let atlas = super::atlas::Atlas::pack(&tile_bounds, (w, h), limits.max_texture_dimension_2d);
        if atlas.pages > limits.max_texture_array_layers {
            return Err(GpuError::Limits(format!(
                "the class layers need {} pages of {} x {}; this adapter has at most {}",
                atlas.pages, atlas.page_size.0, atlas.page_size.1, limits.max_texture_array_layers
            )));
        }
        // wgpu's GL backend makes a texture of one layer a plain 2-D texture, which an array view
        // (the compositing's) cannot read: there, one page is allocated as two.
        let layers = if atlas.pages == 1 && gpu.info.backend == wgpu::Backend::Gl {
            2
        } else {
            atlas.pages
        };
        let pages = |label: &str, format, usage| {
            dev.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: wgpu::Extent3d {
                    width: atlas.page_size.0,
                    height: atlas.page_size.1,
                    depth_or_array_layers: layers,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let layer = pages("class layers", hdr, usage_rt);
        let layer_depth = pages(
            "class layers' depth",
            wgpu::TextureFormat::Depth32Float,
            wgpu::TextureUsages::RENDER_ATTACHMENT,
        );
        let page_view = |t: &wgpu::Texture, p: u32| {
            t.create_view(&wgpu::TextureViewDescriptor {
                dimension: Some(wgpu::TextureViewDimension::D2),
                base_array_layer: p,
                array_layer_count: Some(1),
                ..Default::default()
            })
        };
        let page_v: Vec<(wgpu::TextureView, wgpu::TextureView)> = (0..atlas.pages)
            .map(|p| (page_view(&layer, p), page_view(&layer_depth, p)))
            .collect();
        let layer_v = layer.create_view(&wgpu::TextureViewDescriptor {
            dimension: Some(wgpu::TextureViewDimension::D2Array),
            ..Default::default()
        });
        // The sum of the layers in f32 where the device blends it (a half float's rounding, added
        // over dozens of layers, shows), else in half floats.
        for (slot, tile) in atlas.tiles.iter().enumerate() {
            let Some(tile) = tile else { continue };
            for c in &calls[slot] {
                draws[c.draw as usize].to_tile = to_tile(tile, (w, h), atlas.page_size);
            }
        }
        if tri_list.is_empty() {
            tri_list.push(0);
        }
        let tri_list_b = buf("drawn triangles", bytemuck::cast_slice(&tri_list), storage);
        if draws.is_empty() {
            draws.push(bytemuck::Zeroable::zeroed());
        }
        let draws_b = buf("draws", bytemuck::cast_slice(&draws), storage);
        let tiles_b = dev.create_buffer(&wgpu::BufferDescriptor {
            label: Some("tiles"),
            size: (slots.len().max(1) * std::mem::size_of::<TileU>()) as u64,
            usage: storage | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let frame_b = buf("frame", bytemuck::bytes_of(&frame_u), wgpu::BufferUsages::UNIFORM);
        let wt_b = buf("weights", bytemuck::cast_slice(weights), storage);
        let sampler = dev.create_sampler(&wgpu::SamplerDescriptor {
            address_mode_u: wgpu::AddressMode::Repeat,
            address_mode_v: wgpu::AddressMode::Repeat,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            mipmap_filter: wgpu::MipmapFilterMode::Linear,
            ..Default::default()
        });
        // The variant: per-vertex Fresnel weights or per-pixel ones.
        let vertex_fresnel = [("VERTEX_FRESNEL", if vw.len() > 1 { 1.0 } else { 0.0 })];
        let mesh_constants = [vertex_fresnel[0], ("STACK_ITERATIONS", iterations as f64)];
        let variant = || wgpu::PipelineCompilationOptions {
            constants: &vertex_fresnel,
            ..Default::default()
        };
        // The vertex mode's shader also has the stack solver's budget.
        let mesh_variant = || wgpu::PipelineCompilationOptions {
            constants: if vertex_mode.is_some() {
                &mesh_constants
            } else {
                &vertex_fresnel
            },
            ..Default::default()
        };
        // Compiled once per device: keyed by the shader, its constants and the target formats.
        let mesh_key = format!(
            "{} {hdr:?}",
            super::pipelines::key(mesh_name, mesh_variant().constants)
        );
        let mesh_p = gpu.pipelines().render(mesh_key, || {
            let mesh_sm = module(mesh_name);
            dev.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("virtual meshes"),
                layout: None,
                vertex: wgpu::VertexState {
                    module: &mesh_sm,
                    entry_point: Some("vs_main"),
                    compilation_options: mesh_variant(),
                    buffers: &[],
                },
                primitive: wgpu::PrimitiveState::default(),
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: wgpu::TextureFormat::Depth32Float,
                    depth_write_enabled: Some(true),
                    depth_compare: Some(wgpu::CompareFunction::Less),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &mesh_sm,
                    entry_point: Some("fs_main"),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format: hdr,
                        blend: None,
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
        });
        let comp_key = format!(
            "{} {sum_format:?} {hdr:?}",
            super::pipelines::key("composite.wgsl", &vertex_fresnel)
        );
        let comp_p = gpu.pipelines().render(comp_key, || {
            let comp_sm = module("composite.wgsl");
            dev.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("composite"),
                layout: None,
                vertex: wgpu::VertexState {
                    module: &comp_sm,
                    entry_point: Some("vs_main"),
                    compilation_options: Default::default(),
                    buffers: &[],
                },
                primitive: wgpu::PrimitiveState::default(),
                depth_stencil: None,
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &comp_sm,
                    entry_point: Some("fs_main"),
                    compilation_options: variant(),
                    targets: &[replace(sum_format), replace(hdr)],
                }),
                multiview_mask: None,
                cache: None,
            })
        });
        laps.lap("pipelines");
        let mut entries = vec![
            wgpu::BindGroupEntry {
                binding: 0,
                resource: cam_b.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: vv_b.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 2,
                resource: uv_b.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 3,
                resource: tri_b.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 7,
                resource: vw_b.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 8,
                resource: draws_b.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 9,
                resource: tri_list_b.as_entire_binding(),
            },
        ];
        if let Some((points, data, slot_class)) = vertex_mode {
            for (binding, b) in [(4, points), (5, data), (6, slot_class)] {
                entries.push(wgpu::BindGroupEntry {
                    binding,
                    resource: b.as_entire_binding(),
                });
            }
        }
        let mesh_bg = dev.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("mesh"),
            layout: &mesh_p.get_bind_group_layout(0),
            entries: &entries,
        });
        let tex_bgs: Vec<wgpu::BindGroup> = scene
            .textures
            .iter()
            .map(|t| {
                let ((tw, th), levels, data) = mip_chain(t, limits.max_texture_dimension_2d);
                let tex = dev.create_texture_with_data(
                    &gpu.queue,
                    &wgpu::TextureDescriptor {
                        label: Some("texture"),
                        size: wgpu::Extent3d {
                            width: tw,
                            height: th,
                            depth_or_array_layers: 1,
                        },
                        mip_level_count: levels,
                        sample_count: 1,
                        dimension: wgpu::TextureDimension::D2,
                        format: wgpu::TextureFormat::Rgba8UnormSrgb,
                        usage: wgpu::TextureUsages::TEXTURE_BINDING,
                        view_formats: &[],
                    },
                    wgpu::util::TextureDataOrder::LayerMajor,
                    &data,
                );
                let view = tex.create_view(&Default::default());
                dev.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("texture"),
                    layout: &mesh_p.get_bind_group_layout(1),
                    entries: &[
                        wgpu::BindGroupEntry {
                            binding: 0,
                            resource: wgpu::BindingResource::TextureView(&view),
                        },
                        wgpu::BindGroupEntry {
                            binding: 1,
                            resource: wgpu::BindingResource::Sampler(&sampler),
                        },
                    ],
                })
            })
            .collect();
        laps.lap("textures");
        let comp_bg = dev.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("composite"),
            layout: &comp_p.get_bind_group_layout(0),
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: frame_b.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wt_b.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: wgpu::BindingResource::TextureView(&layer_v),
                },
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: tiles_b.as_entire_binding(),
                },
            ],
        });
        let bg_color = wgpu::Color {
            r: bg[0],
            g: bg[1],
            b: bg[2],
            a: 1.0,
        };
        Ok(Self {
            w,
            mesh_p,
            comp_p,
            mesh_bg,
            comp_bg,
            tex_bgs,
            atlas,
            page_v,
            calls,
            tiles_b,
            accum_v,
            accum,
            ids,
            ids_v,
            bg_color,
            vv_b,
        })
    }

    /// Draws every active slot's layer and composites it. A slot's layer holds its class's virtual
    /// objects and, nearer than them, those of its inside prefixes: an object inside the glass hides
    /// what the rest of the path would show behind it.
    fn draw(&self, gpu: &Gpu, slots: &prepare::Slots, active: &[bool]) {
        let mut enc = gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("layers"),
            });
        self.encode(&gpu.queue, &mut enc, slots, active, None);
        gpu.queue.submit([enc.finish()]);
    }

    /// Records [`Raster::draw`]'s passes into `enc` (and the slots' visibility into the queue):
    /// one render pass per page of the atlas, each drawing every shown slot's layer into its
    /// tile, then one compositing pass. Returns what it recorded.
    fn encode(
        &self,
        queue: &wgpu::Queue,
        enc: &mut wgpu::CommandEncoder,
        slots: &prepare::Slots,
        shown: &[bool],
        timer: Option<&super::timer::Timer>,
    ) -> FrameWork {
        let mut work = FrameWork::default();
        let tiles: Vec<TileU> = (0..slots.len())
            .map(|s| {
                let t = self.atlas.tiles[s];
                TileU {
                    offset: t.map_or([0, 0], |t| t.offset()),
                    page: t.map_or(NO_TILE, |t| t.page),
                    shown: u32::from(shown.get(s).copied().unwrap_or(false)),
                }
            })
            .collect();
        queue.write_buffer(&self.tiles_b, 0, bytemuck::cast_slice(&tiles));
        let mut layer_clear = self.bg_color;
        layer_clear.a = 0.0;
        for (page, (color_v, depth_v)) in self.page_v.iter().enumerate() {
            let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("class layers"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: color_v,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(layer_clear),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: depth_v,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Discard,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: timer.and_then(|t| t.render(2, page == 0, false)),
                occlusion_query_set: None,
                multiview_mask: None,
            });
            work.passes += 1;
            pass.set_pipeline(&self.mesh_p);
            pass.set_bind_group(0, &self.mesh_bg, &[]);
            for (slot, tile) in self.atlas.on_page(page as u32) {
                if !shown.get(slot as usize).copied().unwrap_or(false) {
                    continue;
                }
                pass.set_scissor_rect(tile.x, tile.y, tile.width(), tile.height());
                for c in &self.calls[slot as usize] {
                    pass.set_bind_group(1, &self.tex_bgs[c.texture], &[]);
                    pass.draw(c.vertices.clone(), c.draw..c.draw + 1);
                    work.draws += 1;
                    work.triangles += (c.vertices.end - c.vertices.start) / 3;
                }
            }
        }
        let clear_to = |view| wgpu::RenderPassColorAttachment {
            view,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations {
                load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                store: wgpu::StoreOp::Store,
            },
        };
        let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("composite"),
            color_attachments: &[Some(clear_to(&self.accum_v)), Some(clear_to(&self.ids_v))],
            depth_stencil_attachment: None,
            timestamp_writes: timer.and_then(|t| t.render(2, false, true)),
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&self.comp_p);
        pass.set_bind_group(0, &self.comp_bg, &[]);
        pass.draw(0..3, 0..1);
        work.passes += 1;
        work.draws += 1;
        work
    }

    /// Reads one of the `Rgba16Float` targets back, RGB.
    fn read(&self, gpu: &Gpu, accum: &wgpu::Texture) -> Result<Vec<f32>, GpuError> {
        // RGB of each texel, from f32 or half floats.
        let data = gpu.read_texture(accum)?;
        let texel = if accum.format() == wgpu::TextureFormat::Rgba32Float {
            16
        } else {
            8
        };
        let mut linear = Vec::with_capacity(data.len() / texel * 3);
        for px in data.chunks_exact(texel) {
            for c in 0..3 {
                linear.push(if texel == 16 {
                    f32::from_le_bytes([px[4 * c], px[4 * c + 1], px[4 * c + 2], px[4 * c + 3]])
                } else {
                    f16_to_f32(u16::from_le_bytes([px[2 * c], px[2 * c + 1]]))
                });
            }
        }
        Ok(linear)
    }
}

#[cfg(test)]
mod layouts {
    //! Every struct the frame shares with WGSL has one definition on each side; this ties them:
    //! the Rust struct's size and field offsets against naga's layout of the shader's.
    use super::*;

    /// The size of struct `ty` in `shader` and its members' offsets, by name, as naga lays it out.
    fn wgsl(shader: &str, ty: &str) -> (u32, Vec<(String, u32)>) {
        let src = SHADERS.iter().find(|s| s.0 == shader).expect("a shader").1;
        let module = naga::front::wgsl::parse_str(src).expect("parses");
        let mut layouter = naga::proc::Layouter::default();
        layouter.update(module.to_ctx()).expect("lays out");
        let (_, t) = module
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some(ty))
            .unwrap_or_else(|| panic!("{shader} has no struct {ty}"));
        match &t.inner {
            naga::TypeInner::Struct { members, span } => (
                *span,
                members
                    .iter()
                    .map(|m| (m.name.clone().unwrap_or_default(), m.offset))
                    .collect(),
            ),
            other => panic!("{ty} is {other:?}"),
        }
    }

    macro_rules! agree {
        ($shader:literal, $wgsl:literal, $rust:ty, $($field:ident),+) => {{
            let (size, members) = wgsl($shader, $wgsl);
            assert_eq!(size as usize, std::mem::size_of::<$rust>(), "{} in {}: size", $wgsl, $shader);
            $(
                let at = members.iter().find(|m| m.0 == stringify!($field)).map(|m| m.1);
                assert_eq!(
                    at,
                    Some(std::mem::offset_of!($rust, $field) as u32),
                    "{}.{} in {}", $wgsl, stringify!($field), $shader
                );
            )+
        }};
    }

    #[test]
    fn rust_and_wgsl_agree_on_every_shared_struct() {
        agree!(
            "composite.wgsl",
            "Frame",
            FrameU,
            width,
            parts,
            background,
            slots,
            color
        );
        agree!("composite.wgsl", "Tile", TileU, offset, page, shown);
        for shader in ["mesh.wgsl", "mesh_solve.wgsl"] {
            let (size, _) = wgsl(shader, "Draw");
            assert_eq!(size as usize, std::mem::size_of::<DrawU>());
        }
        agree!("mesh.wgsl", "Draw", DrawU, slot, band, own, inside, to_tile);
        agree!("mesh.wgsl", "Camera", CameraU, view_proj, vertices);
    }

    #[test]
    fn a_tile_transform_puts_the_frame_s_pixels_on_the_tile() {
        // Frame pixel (x, y) of a tile at (tx, ty) for bounds from (x0, y0) lands at
        // (x - x0 + tx, y - y0 + ty) on the page.
        let tile = super::super::atlas::Tile {
            page: 0,
            x: 300,
            y: 17,
            bounds: [40, 90, 140, 150],
        };
        let (frame, page) = ((640, 480), (640, 480));
        let m = to_tile(&tile, frame, page);
        for (x, y) in [(40.0, 90.0), (139.5, 149.5), (77.25, 100.0)] {
            // Clip coordinates of the frame pixel (w = 1), then the page's pixel.
            let (cx, cy) = (2.0 * x / frame.0 as f32 - 1.0, 1.0 - 2.0 * y / frame.1 as f32);
            let (ax, ay) = (cx * m[0] + m[1], cy * m[2] + m[3]);
            let (px, py) = ((ax + 1.0) * 0.5 * page.0 as f32, (1.0 - ay) * 0.5 * page.1 as f32);
            assert!((px - (x - 40.0 + 300.0)).abs() < 1e-3, "{px}");
            assert!((py - (y - 90.0 + 17.0)).abs() < 1e-3, "{py}");
        }
    }
}
