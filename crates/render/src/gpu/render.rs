//! The GPU renderer: the chapter's method on wgpu, by lifetime.
//!
//! - Device: the pipelines, compiled once per [`Gpu`] (`pipelines.rs`) and shared by every
//!   renderer made on it.
//! - Scene: the scene's textures with their mip chains (`raster::SceneTextures`) and the targets,
//!   kept by [`Renderer::set_camera`] and [`Renderer::set_scene`] (textures where they are the
//!   same).
//! - View ([`Renderer::new`], [`Renderer::set_camera`], [`Renderer::set_scene`]; per camera and
//!   size): the class listing, the exact classification of
//!   every sample's eye ray (a compute pass, read back to give slots only to the classes some ray
//!   takes; kept from the last view where its camera, glass and size are the same,
//!   `kept_classification.rs`: a scene whose objects moved is not classified again), the
//!   adaptive tessellation with the virtual vertices it solves on the CPU in f64 (a
//!   parallel-stack class's by a compute pass instead without a tolerance, and by the vertex
//!   shader in [`Mode::Vertex`]), each class layer's tile of the atlas
//!   (`atlas.rs`) and the triangles that can land in it. [`Renderer::prepare_stages`] times each step.
//! - Frame ([`Renderer::frame`]): one command buffer and one submit, running only what changed:
//!   one render pass per atlas page drawing every shown class's virtual meshes into its tile, and
//!   one compositing pass that adds each pixel's classes' layers weighted by the class's share of
//!   its eye ray.
use std::sync::Arc;
use std::time::Instant;

use vitreous_core::SolveOptions;
use wgpu::util::DeviceExt;

use super::kept_classification::{ClassificationKey, KeptClassification};
use super::prepare;
use super::raster::Raster;
use super::solve::{StackClass, StackSolver};
use super::{Gpu, GpuError};
use crate::scene::Scene;

/// Where the virtual vertices of the stack classes are solved.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Mode {
    /// A buffer the vertex shader reads: the adaptive tessellation's f64 answers, or, without a
    /// tolerance, a compute pass's.
    #[default]
    Compute,
    /// The vertex shader solves each vertex itself (three times, once per triangle corner).
    Vertex,
}

/// The most slots a frame draws: a layer marks its fragments with their slot in a half float.
pub(super) const MAX_SLOTS: usize = 2048;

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
    /// pixels from where the rasteriser puts it (the chord's midpoint; an edge whose image jumps
    /// between two sheets of a folded image is left whole), and where a class's image ends along
    /// an edge longer than this on screen, once, at the end (found to half this, seen directly);
    /// starting from edges of `max_edge`. Default 0.5. `None`: uniform, `max_edge` only.
    pub tolerance: Option<f64>,
    /// Supersampling: `s x s` samples per pixel (rendered at `s` times the size, averaged in
    /// linear light; default 2).
    pub supersample: u32,
    /// Where a class's Fresnel weight comes from: `false` (default) per pixel, from the exact
    /// classification of the sample's eye ray; `true` per vertex, from the solver's path at each
    /// vertex, interpolated across the triangles (the classification then only masks).
    pub vertex_fresnel: bool,
    /// The stack solver's budget of Newton steps (default 64, in effect until converged).
    pub max_iterations: u32,
    /// The largest number of events of a drawn class, 1 to 8 (default 8). Up to 4 (the listing's
    /// depth: every class of the chapter's figures) every class is listed; above, a box's deeper
    /// classes are drawn where a grid of exact rays finds them carrying light. Light of deeper
    /// paths shows the background.
    pub max_events: usize,
}

impl RenderOptions {
    /// The options, or the first one outside its range (the adapter's own limits on the image's
    /// size are checked when the renderer is made).
    pub fn validate(&self) -> Result<(), crate::OptionError> {
        use crate::OptionError as E;
        E::check(self.width > 0, "width", self.width, "at least 1")?;
        E::check(self.height > 0, "height", self.height, "at least 1")?;
        E::check(
            self.max_edge > 0.0 && self.max_edge <= 1.0,
            "max_edge",
            self.max_edge,
            "over 0 and at most 1 (a fraction of the scene's size)",
        )?;
        E::check(
            self.max_triangles > 0,
            "max_triangles",
            self.max_triangles,
            "at least 1",
        )?;
        if let Some(t) = self.tolerance {
            E::check(
                t > 0.0 && t.is_finite(),
                "tolerance",
                t,
                "a finite number of pixels over 0",
            )?;
        }
        E::check(
            (1..=4).contains(&self.supersample),
            "supersample",
            self.supersample,
            "1 to 4",
        )?;
        E::check(
            (1..=64).contains(&self.max_iterations),
            "max_iterations",
            self.max_iterations,
            "1 to 64",
        )?;
        let deep = super::classify::DEEP_EVENTS;
        E::check(
            (1..=deep).contains(&self.max_events),
            "max_events",
            self.max_events,
            format!("1 to {deep}"),
        )
    }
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

/// A class kept for the eye, as a frame lists it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ClassRow {
    /// The tracer's id ([`crate::classmap::DIRECT`] for the direct view).
    pub id: u32,
    /// Its label.
    pub label: String,
    /// Triangles with a virtual vertex at every corner.
    pub triangles: usize,
    /// Its virtual vertices are solved on the GPU.
    pub solved_on_gpu: bool,
    /// It is drawn: some sample's ray takes it.
    pub drawn: bool,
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
    /// The classes kept for the eye, the direct view first.
    pub classes: Vec<ClassRow>,
    /// Triangles after tessellation.
    pub tessellated_triangles: usize,
    /// The shaders (and variants) the frame runs.
    pub shaders: Vec<String>,
    /// What the renderer leaves out of this scene, in words (its light shows the background).
    pub left_out: Vec<String>,
    /// Milliseconds: solving the virtual vertices (GPU and CPU), classifying, rasterising.
    pub solve_ms: f64,
    /// Classifying the pixels in the frame: 0 (the view's preparation classifies them, and its
    /// time is in `solve_ms`).
    pub classify_ms: f64,
    /// Rasterising and compositing.
    pub raster_ms: f64,
}

/// Renders a scene (its first glass primitive).
pub fn render(gpu: &Gpu, scene: &Scene, opts: &RenderOptions) -> Result<Frame, GpuError> {
    // One view, never moved: the renderer keeps no copy of the scene.
    let r = gpu.checked("the preparation", || prepare(gpu, scene, opts, None, None))?;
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

fn prepare(
    gpu: &Gpu,
    scene: &Scene,
    opts: &RenderOptions,
    kept: Option<super::raster::Kept>,
    classification: Option<Arc<KeptClassification>>,
) -> Result<Renderer, GpuError> {
    opts.validate()?;
    scene.validate()?;
    let ss = opts.supersample;
    let (w, h) = (opts.width * ss, opts.height * ss);
    let eye = scene.camera.eye;
    // The meshes' solves give virtual vertices only (the pixels' classification weighs the
    // image; the per-vertex Fresnel weights, where asked for, are solved in full).
    let weighed = SolveOptions {
        fresnel: scene.fresnel,
        ..SolveOptions::default()
    };
    let sopts = SolveOptions {
        vertex_only: true,
        ..weighed
    };
    // The classes, and which of them some (sub)pixel's eye ray takes.
    let class_start = Instant::now();
    let mut laps = super::laps::Laps::new();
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
    // The last view's classification where it was made for this camera and glass (only objects
    // or textures changed), else a new one.
    let key = ClassificationKey::of(scene, opts.max_events, (w, h));
    let classification = match KeptClassification::reuse(classification, &key) {
        Some(c) => {
            laps.lap("classification kept");
            c
        }
        None => Arc::new(KeptClassification {
            view: prepare::classify_view(
                gpu,
                scene,
                opts.max_events,
                (w, h),
                super::classify::CutBranches::ToPrefix,
                &mut laps,
            )?,
            key,
        }),
    };
    let prepare::ViewClassification {
        classifier,
        weights,
        slots,
    } = &classification.view;
    let slots = slots.clone();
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
        weights,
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
    let mark: Vec<f32> = crate::par::map(positions, |p| {
        prepare::solid_containing(scene, *p).map_or(0.0, |q| 2.0 + q as f32)
    });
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
    // The adaptive tessellation solved every vertex of every drawn class in f64 (the stack
    // classes by the same extended solve as the GPU's; where a class does not show, a vertex
    // may hold its split edge's chord instead): in compute mode those answers are drawn as they
    // are. Without it (no tolerance), and in vertex mode (whose shader solves every vertex, and
    // whose layers are culled by the same f32 answers), the stack classes are solved on the GPU
    // (one dispatch, with the frame's budget) and read back.
    let known_all = meshes.known.len() == nv && opts.mode == Mode::Compute;
    let solved = if known_all || stack.is_empty() {
        Vec::new()
    } else {
        solver.solve(gpu, &stack, &rel, opts.max_iterations)?
    };
    laps.lap("stack solve");
    // Whose answers the layers draw: the GPU's where it solved them, else the core's.
    for flag in on_gpu.iter_mut() {
        *flag &= !known_all;
    }
    let mut next_stack = 0;
    for (k, &ki) in slots.of_slot.iter().enumerate() {
        if on_gpu[k + 1] {
            vv.extend_from_slice(&solved[next_stack * nv..(next_stack + 1) * nv]);
            next_stack += 1;
        } else {
            let known = |i: usize| meshes.known[i][k];
            let known: Option<&(dyn Fn(usize) -> Option<glam::DVec3> + Sync)> = known_all.then_some(&known);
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
            vw.extend(prepare::vertex_weights(
                scene,
                &slots.kept[ki],
                positions,
                &weighed,
            ));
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
    // Every slot's count at once, the slots in parallel.
    let counts: Vec<usize> = crate::par::map_range(n_slots, drawable);
    let mut classes = vec![ClassRow {
        id: crate::classmap::DIRECT,
        label: "direct".to_string(),
        triangles: counts[0],
        solved_on_gpu: false,
        drawn: slots.active[0],
    }];
    for c in &slots.kept {
        classes.push(match c.slot {
            Some(s) => ClassRow {
                id: c.id,
                label: c.label.clone(),
                triangles: counts[s as usize],
                solved_on_gpu: on_gpu[s as usize],
                drawn: slots.active[s as usize],
            },
            None => ClassRow {
                id: c.id,
                label: c.label.clone(),
                triangles: 0,
                solved_on_gpu: false,
                drawn: false,
            },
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
    // The other classes (curved glass, a box's non-parallel chains) take the core's answers as
    // they are: exact and polished in f64 (a first frame's refinement by shooting in f32 moved no
    // image: mean FLIP against the tracer the same to 1e-4 on every asset scene).
    let points_b = init("points", bytemuck::cast_slice(&pts));
    laps.lap("solver set-up");
    // The stack compute pass, for the frames that solve again (`Renderer::frame_by_stage` after
    // `invalidate`) and the vertex mode's buffers; not where the core's answers are drawn.
    let compute = (!stack.is_empty() && !known_all).then(|| StackFrame {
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
        weights,
        &slots,
        vertex_mode.as_ref().map(|(p, d, sc)| (*p, *d, sc)),
        opts.max_iterations,
        kept,
        &mut laps,
    )?;
    let mut shaders: Vec<String> = Vec::new();
    if let Some(c) = classifier {
        shaders.push(c.variant().to_string());
    }
    if compute.is_some() && opts.mode == Mode::Compute {
        shaders.push("stack.wgsl".into());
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
    Ok(Renderer {
        scene: None,
        opts: *opts,
        mode: opts.mode,
        raster,
        visible: slots.active.clone(),
        hidden: Vec::new(),
        slots,
        classes,
        tessellated,
        solves: meshes.solves,
        init_ms: solve_ms + classify_ms,
        compute,
        points: points_b,
        shaders,
        left_out: left_out(scene, opts.max_events),
        iterations: opts.max_iterations,
        nv: nv as u32,
        ss,
        out: (opts.width, opts.height),
        timer: super::timer::Timer::new(gpu),
        laps,
        classification,
        // The stack classes are solved by the preparation.
        stale: Stale {
            stack: false.into(),
            raster: true.into(),
        },
    })
}

/// What the renderer leaves out of a scene.
fn left_out(scene: &Scene, max_events: usize) -> Vec<String> {
    let listing = vitreous_core::ClassOptions::default().max_events;
    let mut out = vec![if max_events > listing {
        format!(
            "paths of more than {listing} events at a primitive's surfaces (a polyhedron of many \
             faces: its listing's depth), except a box's or a polyhedron's up to {max_events} (a \
             polyhedron of more than six faces: as many as its class codes fit) that carry light \
             on a grid of exact rays"
        )
    } else {
        format!("paths of more than {max_events} events at a primitive's surfaces")
    }];
    if scene
        .glass
        .iter()
        .any(|g| matches!(g.primitive, crate::scene::Primitive::Cylinder(_)))
    {
        out.push(format!(
            "a cylinder's paths that mix its walls and flat faces of more than {} events, or that \
             carry light on no ray of the grid",
            prepare::MIXED_EVENTS.min(max_events)
        ));
    }
    if scene.glass.len() > 1 {
        out.push("paths that meet two primitives (one piece of glass seen in or through another)".into());
    }
    out
}

/// The solve of the stack classes (a frame's compute pass, after [`Renderer::invalidate`]).
struct StackFrame {
    solver: StackSolver,
    data: wgpu::Buffer,
    slots: wgpu::Buffer,
    classes: u32,
}

/// A scene prepared for the GPU, for one camera and size: tessellated meshes, the classes and
/// their pixel weights, the virtual vertices, the atlas, buffers and targets (the pipelines are
/// the device's). [`Renderer::frame`] runs what changed since the last frame; [`Renderer::image`]
/// reads the result back; [`Renderer::texture`] is the image for a program's own passes.
pub struct Renderer {
    /// The scene, its camera the view's (always there but while [`Renderer::set_camera`] runs).
    scene: Option<Scene>,
    /// How it renders.
    opts: RenderOptions,
    mode: Mode,
    raster: Raster,
    slots: prepare::Slots,
    classes: Vec<ClassRow>,
    tessellated: usize,
    solves: usize,
    init_ms: f64,
    compute: Option<StackFrame>,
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
    /// The labels of the classes hidden ([`Renderer::set_visible`]), kept from view to view.
    hidden: Vec<String>,
    /// The preparation's stages.
    laps: super::laps::Laps,
    /// The view's classification, kept for a next view of the same camera and glass.
    classification: Arc<KeptClassification>,
    /// What the next frame must run.
    stale: Stale,
}

/// A slot of a frame (see [`Renderer::slots`]).
#[derive(Clone, Debug, PartialEq)]
pub struct SlotInfo {
    /// The slot.
    pub slot: u32,
    /// The tracer's id of its class ([`crate::classmap::OTHER`] for classes beyond the listing).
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
    /// The per-pixel classification: 0, as it runs once per view in the preparation
    /// ([`Renderer::prepare_stages`]), not in a frame.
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
    /// The stack classes' solve.
    stack: std::sync::atomic::AtomicBool,
    /// The class layers and their compositing.
    raster: std::sync::atomic::AtomicBool,
}

impl Renderer {
    /// Prepares a scene (see [`render`]).
    pub fn new(gpu: &Gpu, scene: &Scene, opts: &RenderOptions) -> Result<Self, GpuError> {
        let mut r = gpu.checked("the preparation", || prepare(gpu, scene, opts, None, None))?;
        r.scene = Some(scene.clone());
        Ok(r)
    }

    /// Moves the camera: prepares the new view of the same scene, keeping what does not depend
    /// on the camera (the device's pipelines, the scene's textures and their mip chains, and the
    /// targets), and hides the classes that were hidden (by label, whether or not the last view
    /// showed them). A [`super::Presenter`] of this renderer then takes the new view with
    /// [`super::Presenter::follow`] (a view numbers its classes anew). The next [`Renderer::frame`] draws it. On an error (a camera that
    /// [`Scene::validate`] refuses, a view that does not fit the device) the renderer keeps its
    /// last view.
    pub fn set_camera(&mut self, gpu: &Gpu, camera: crate::scene::Camera) -> Result<(), GpuError> {
        let Some(mut scene) = self.scene.take() else {
            return Err(GpuError::Work("the renderer has no scene".into()));
        };
        let before = std::mem::replace(&mut scene.camera, camera);
        let kept = self.raster.kept(true);
        let classification = Some(self.classification.clone());
        match gpu.checked("the preparation", || {
            prepare(gpu, &scene, &self.opts, Some(kept), classification)
        }) {
            Ok(view) => {
                self.replace_view(view, scene);
                Ok(())
            }
            Err(e) => {
                scene.camera = before;
                self.scene = Some(scene);
                Err(e)
            }
        }
    }

    /// Shows a changed scene (glass edited, objects moved, the camera moved) with the same
    /// options: as [`Renderer::set_camera`], keeping the scene's textures where they are the same,
    /// and the last view's classification of the pixels where the camera and the glass are (and
    /// every solid primitive holds objects or not as before): then only the tessellation, the
    /// solves and the draw lists are made again. On an error the renderer keeps its last view.
    pub fn set_scene(&mut self, gpu: &Gpu, scene: &Scene) -> Result<(), GpuError> {
        let Some(mut old) = self.scene.take() else {
            return Err(GpuError::Work("the renderer has no scene".into()));
        };
        let same_textures = old.textures == scene.textures;
        let kept = self.raster.kept(same_textures);
        let classification = Some(self.classification.clone());
        match gpu.checked("the preparation", || {
            prepare(gpu, scene, &self.opts, Some(kept), classification)
        }) {
            Ok(view) => {
                // The textures are moved over where they are the same, not copied.
                let textures = if same_textures {
                    std::mem::take(&mut old.textures)
                } else {
                    scene.textures.clone()
                };
                let Scene {
                    name,
                    camera,
                    meshes,
                    textures: _,
                    glass,
                    background,
                    medium_ior,
                    fresnel,
                } = scene;
                let scene = Scene {
                    name: name.clone(),
                    camera: *camera,
                    meshes: meshes.clone(),
                    textures,
                    glass: glass.clone(),
                    background: *background,
                    medium_ior: *medium_ior,
                    fresnel: *fresnel,
                };
                self.replace_view(view, scene);
                Ok(())
            }
            Err(e) => {
                self.scene = Some(old);
                Err(e)
            }
        }
    }

    /// Takes the new view, the classes hidden so far hidden in it too (a slot is a view's: matched
    /// by label).
    fn replace_view(&mut self, mut view: Renderer, scene: Scene) {
        let hidden = std::mem::take(&mut self.hidden);
        for s in view.slots() {
            if hidden.contains(&s.label) {
                view.set_visible(s.slot, false);
            }
        }
        view.hidden = hidden;
        view.scene = Some(scene);
        *self = view;
    }

    /// The options it renders with.
    pub fn options(&self) -> &RenderOptions {
        &self.opts
    }

    /// Runs one frame on the GPU, in one command buffer and one submit, and waits for it. Only
    /// what changed since the last frame runs: the first frame of a view draws the layers (every
    /// virtual vertex was solved by the preparation); a frame after [`Renderer::set_visible`] draws
    /// them again;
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
        let compute = self.mode == Mode::Compute;
        self.stale.stack.store(compute && self.compute.is_some(), Relaxed);
        self.stale.raster.store(true, Relaxed);
    }

    fn frame_unchecked(&self, gpu: &Gpu, by_stage: bool) -> Result<Timing, GpuError> {
        use std::sync::atomic::Ordering::Relaxed;
        let t0 = Instant::now();
        let compute = self.mode == Mode::Compute;
        let stack = self
            .compute
            .as_ref()
            .filter(|_| self.stale.stack.swap(false, Relaxed) && compute);
        let solve = stack.is_some();
        let raster = self.stale.raster.swap(false, Relaxed);
        let mut work = FrameWork::default();
        let mut enc = gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("frame") });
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
                self.timer.as_ref().map(|t| t.compute_part(0, true, true)),
            );
            work.passes += 1;
            work.dispatches += 1;
        }
        if by_stage && solve {
            let index = gpu.queue.submit([std::mem::replace(
                &mut enc,
                gpu.device
                    .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("frame") }),
            )
            .finish()]);
            work.submits += 1;
            gpu.wait_for(Some(index))?;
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
            let index = gpu.queue.submit([enc.finish()]);
            work.submits += 1;
            gpu.wait_for(Some(index))?;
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
    /// which classes beyond the listing share as [`crate::classmap::OTHER`], and its label, which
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
                label: self.slot_label(s),
                active: self.slots.active[s as usize],
                visible: self.visible[s as usize],
            })
            .collect()
    }

    /// A slot's label: its class's, or the direct view's, or the background's.
    fn slot_label(&self, s: u32) -> String {
        if s == 0 {
            "direct".into()
        } else if s == self.slots.background() {
            "background (light of no drawn class)".into()
        } else {
            self.slots.class(s).map_or_else(String::new, |c| c.label.clone())
        }
    }

    /// Every kept class, the direct view first.
    pub fn classes(&self) -> &[ClassRow] {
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

    /// The virtual vertices the view's adaptive tessellation solved on the CPU: the given vertices
    /// for every drawn class, a new vertex for the classes that show at its edge's ends or at the
    /// edge's chord, or that have a path at one end only.
    pub fn tessellation_solves(&self) -> usize {
        self.solves
    }

    /// The preparation's milliseconds (classification, tessellation, solves).
    pub fn prepare_ms(&self) -> f64 {
        self.init_ms
    }

    /// The preparation's stages and their CPU milliseconds, each stage once (summed where it ran
    /// more than once), in the order they first ran.
    pub fn prepare_stages(&self) -> Vec<super::laps::Lap> {
        self.laps.by_stage()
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
            // Remembered by label for the next views.
            let label = self.slot_label(slot);
            self.hidden.retain(|l| *l != label);
            if !visible {
                self.hidden.push(label);
            }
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

    /// The accumulated image of the last frame: linear RGB in `Rgba16Float`, `supersample` times the
    /// output size, each pixel's samples not yet averaged. To show or copy the frame at the output
    /// size, sRGB-encoded in `Rgba8Unorm`, run a [`super::Presenter`] (`examples/own_device.rs`).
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
                    0 => crate::classmap::OTHER,
                    v => self.slots.id(v - 1),
                });
            }
        }
        out
    }
}
