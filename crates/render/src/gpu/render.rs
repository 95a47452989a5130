//! A first GPU renderer: the chapter's method on wgpu. The meshes are tessellated; the virtual
//! vertices of every kept class are solved (the parallel-stack classes by the compute pass, the
//! others on the CPU by the core for now); each class's virtual meshes are rasterised into a layer
//! and added, weighted per pixel by the class's share of the pixel's eye ray (exact
//! classification, on the CPU for now), with the background where a class's layer is empty.
use std::collections::HashMap;
use std::time::Instant;

use glam::{DMat4, DVec3};
use rayon::prelude::*;
use vitreous_core::f64::glass::{ClassifyLimits, classify};
use vitreous_core::{ClassKey, ClassOptions, SolveOptions};
use wgpu::util::DeviceExt;

use super::solve::{StackClass, StackSolver};
use super::tessellate::tessellate;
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
const PARTS: usize = 8;

/// How to render.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderOptions {
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// Tessellation: no edge longer than this fraction of the scene's size (default 1/128).
    pub max_edge: f64,
    /// The most triangles after tessellation.
    pub max_triangles: usize,
    /// Where the stack classes' virtual vertices are solved.
    pub mode: Mode,
    /// Adaptive tessellation for glass boxes: split an edge while, seen through a class some
    /// pixel takes, its displaced midpoint lies more than this many pixels (of the supersampled
    /// image) from its chord, starting from edges of `max_edge`. `None`: uniform, `max_edge` only.
    pub tolerance: Option<f64>,
    /// Supersampling: `s x s` samples per pixel (rendered at `s` times the size, averaged in
    /// linear light; default 2).
    pub supersample: u32,
}

impl Default for RenderOptions {
    fn default() -> Self {
        Self {
            width: 640,
            height: 480,
            max_edge: 1.0 / 128.0,
            max_triangles: 4_000_000,
            supersample: 2,
            mode: Mode::Compute,
            tolerance: None,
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

fn prepare(gpu: &Gpu, scene: &Scene, opts: &RenderOptions) -> Result<Renderer, GpuError> {
    let ss = opts.supersample.clamp(1, 4);
    let (w, h) = (opts.width * ss, opts.height * ss);
    let eye = scene.camera.eye;
    // Tessellate every mesh into one vertex array, keeping per-mesh index ranges.
    let (mut lo, mut hi) = (eye, eye);
    for m in &scene.meshes {
        for p in &m.positions {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
    }
    let size = (hi - lo).length().max(1e-9);
    let mut positions: Vec<DVec3> = Vec::new();
    let mut uvs: Vec<[f32; 2]> = Vec::new();
    let mut tris: Vec<u32> = Vec::new();
    let mut ranges = Vec::new();
    // The classes some ray takes, on a 128 x 96 grid of the image: what adaptive tessellation
    // measures the bending of.
    let probe: Vec<(ClassKey, vitreous_core::f64::Cuboid)> =
        match (opts.tolerance, scene.glass.first().map(|g| g.primitive)) {
            (Some(_), Some(Primitive::Cuboid(c))) => {
                let limits = ClassifyLimits {
                    max_events: 4,
                    min_weight: 1.0 / 512.0,
                    fresnel: scene.fresnel,
                };
                let mut taken: Vec<ClassKey> = Vec::new();
                for j in 0..48 {
                    for i in 0..64 {
                        let d = scene.camera.ray(i as f64 + 0.5, j as f64 + 0.5, 64, 48);
                        if let Ok(b) = classify(&c, eye, d, &limits) {
                            for br in b.as_slice() {
                                if !br.key.is_empty() && !taken.contains(&br.key) {
                                    taken.push(br.key);
                                }
                            }
                        }
                    }
                }
                taken.into_iter().map(|k| (k, c)).collect()
            }
            _ => Vec::new(),
        };
    let cam = scene.camera;
    let right = cam.forward.cross(cam.up);
    let t = (0.5 * cam.yfov).tan();
    let aspect = w as f64 / h as f64;
    let sopts = SolveOptions {
        fresnel: scene.fresnel,
        ..SolveOptions::default()
    };
    // The extended solve the GPU does (the planes beyond the faces, no check of the finite
    // faces): the unfolded parallel stack.
    let paths: Vec<Option<vitreous_core::f64::Path>> = probe
        .iter()
        .map(|(key, cube)| {
            cube.path(key)
                .ok()
                .filter(|p| p.unfold(eye).refractions > 0 && p.unfold(eye).is_parallel())
        })
        .collect();
    let virtual_pos = |c: usize, p: DVec3| -> Option<DVec3> {
        let path = paths[c].as_ref()?;
        let u = path.unfold(p);
        let route = vitreous_core::f64::stack::solve_stack(
            eye,
            &u.planes[..u.refractions],
            &u.indices[..u.refractions + 1],
            u.point,
            &sopts,
        )
        .ok()?;
        Some(route.virtual_vertex)
    };
    let project = |v: DVec3| -> Option<[f64; 2]> {
        let d = v - eye;
        let z = d.dot(cam.forward);
        if !(z > 0.0) {
            return None;
        }
        let x = d.dot(right) / z / (t * aspect);
        let y = d.dot(cam.up) / z / t;
        Some([(x + 1.0) * 0.5 * w as f64, (1.0 - y) * 0.5 * h as f64])
    };
    for m in &scene.meshes {
        let (p, u, t) = tessellate(
            &m.positions,
            &m.uvs,
            &m.indices,
            opts.max_edge * size,
            opts.max_triangles,
        );
        let (p, u, t) = match opts.tolerance {
            Some(tol) if !probe.is_empty() => super::tessellate::adaptive(
                &p,
                &u,
                &t,
                probe.len(),
                &virtual_pos,
                &project,
                tol,
                opts.max_triangles,
                8,
            ),
            _ => (p, u, t),
        };
        let base = positions.len() as u32;
        let first = tris.len() as u32;
        positions.extend(p);
        uvs.extend(u.iter().map(|x| [x[0] as f32, x[1] as f32]));
        tris.extend(t.iter().flatten().map(|i| i + base));
        ranges.push((first, tris.len() as u32, m.texture));
    }
    let nv = positions.len();
    let tessellated = tris.len() / 3;
    // The classes: slot 0 the direct view, then the kept classes of the first primitive, then a
    // last slot for light no drawn class carries (the background).
    let solve_start = Instant::now();
    let glass = scene.glass.first();
    let mut keys: Vec<(ClassKey, u32, String)> = Vec::new();
    if let Some(g) = glass {
        let set = g
            .primitive
            .classes(
                eye,
                &ClassOptions {
                    fresnel: scene.fresnel,
                    // A cup is open: light that ends inside its wall's circle leaves by the top
                    // and shows the background. (Objects inside the glass, a fish in a tank, need
                    // the classification to meet objects, which it does not yet.)
                    inside: matches!(g.primitive, Primitive::Cylinder(c) if c.wall.is_some()),
                    ..ClassOptions::default()
                },
            )
            .map_err(|e| GpuError::Work(format!("{}: {e}", g.name)))?;
        for c in set.kept() {
            keys.push((c.key, c.id as u32, c.label.clone()));
        }
    }
    let slots = keys.len() + 2;
    let mut vv: Vec<[f32; 4]> = Vec::with_capacity(slots * nv);
    let rel: Vec<[f32; 3]> = positions
        .iter()
        .map(|p| (*p - eye).as_vec3().to_array())
        .collect();
    vv.extend(rel.iter().map(|p| [p[0], p[1], p[2], 0.0]));
    let mut on_gpu = vec![false; keys.len()];
    // One pipeline serves the solve at preparation (which tells which triangles each class can
    // draw) and every frame's.
    let solver = StackSolver::new(gpu);
    let mut stack: Vec<StackClass> = Vec::new();
    let mut stack_slots: Vec<u32> = Vec::new();
    if let Some(g) = glass {
        // The stack classes in one dispatch.
        let mut stack_of = vec![None; keys.len()];
        if let Primitive::Cuboid(c) = g.primitive {
            for (k, (key, _, _)) in keys.iter().enumerate() {
                if let Some(s) = c.path(key).ok().and_then(|p| StackClass::from_path(&p, eye)) {
                    stack_of[k] = Some(stack.len());
                    stack.push(s);
                    stack_slots.push(k as u32 + 1);
                    on_gpu[k] = true;
                }
            }
        }
        let solved = solver.solve(gpu, &stack, &rel, 64)?;
        let sopts = SolveOptions {
            fresnel: scene.fresnel,
            ..SolveOptions::default()
        };
        for (k, (key, _, _)) in keys.iter().enumerate() {
            match stack_of[k] {
                Some(s) => vv.extend_from_slice(&solved[s * nv..(s + 1) * nv]),
                None => {
                    // In chunks of neighbouring vertices, each warm-started from the one before.
                    let cpu: Vec<[f32; 4]> = positions
                        .par_chunks(64)
                        .flat_map_iter(|chunk| {
                            let mut last: Option<vitreous_core::f64::Solution> = None;
                            chunk
                                .iter()
                                .map(|p| {
                                    let s = match g.primitive {
                                        Primitive::Cylinder(c) => {
                                            c.solve_near(eye, *p, key, &sopts, last.as_ref())
                                        }
                                        Primitive::Cuboid(c) => c.solve(eye, *p, key, &sopts),
                                        Primitive::Sphere(b) => b.solve(eye, *p, key, &sopts),
                                    };
                                    if s.is_solved() {
                                        last = Some(s);
                                    }
                                    let r = (s.virtual_vertex - eye).as_vec3();
                                    [r.x, r.y, r.z, if s.is_solved() { 0.0 } else { 1.0 }]
                                })
                                .collect::<Vec<_>>()
                        })
                        .collect();
                    vv.extend(cpu);
                }
            }
        }
    }
    // The background slot draws nothing.
    vv.extend(std::iter::repeat_n([0.0, 0.0, 0.0, 1.0], nv));
    let solve_ms = solve_start.elapsed().as_secs_f64() * 1e3;
    // Exact classification of every pixel's eye ray: the weight of each slot.
    let class_start = Instant::now();
    let slot_of: HashMap<ClassKey, usize> = keys.iter().enumerate().map(|(k, c)| (c.0, k + 1)).collect();
    let limits = ClassifyLimits {
        max_events: 4,
        min_weight: 1e-4,
        fresnel: scene.fresnel,
    };
    // The weight of each slot in the eye ray through image point (x, y) of a `width x height`
    // image: the classifier's branches by class (slot 0 for rays that meet no glass, the last
    // slot for classes not drawn, and all of it when the classifier refuses the ray).
    let slot_weights = |x: f64, y: f64, width: u32, height: u32| -> Vec<f64> {
        let mut wts = vec![0f64; slots];
        let d = scene.camera.ray(x, y, width, height);
        match glass.map(|g| classify(g.primitive.glass(), eye, d, &limits)) {
            None => wts[0] = 1.0,
            Some(Err(_)) => wts[slots - 1] = 1.0,
            Some(Ok(b)) => {
                for br in b.as_slice() {
                    let slot = if br.key.is_empty() {
                        0
                    } else {
                        slot_of.get(&br.key).copied().unwrap_or(slots - 1)
                    };
                    wts[slot] += br.weight;
                }
            }
        }
        wts
    };
    // The dominant class at each output pixel's centre.
    let (ow, oh) = (opts.width, opts.height);
    let class_ids: Vec<u32> = (0..ow * oh)
        .into_par_iter()
        .map(|k| {
            let wts = slot_weights((k % ow) as f64 + 0.5, (k / ow) as f64 + 0.5, ow, oh);
            match (0..slots).max_by(|&a, &b| wts[a].total_cmp(&wts[b])).unwrap_or(0) {
                0 => crate::reference::DIRECT,
                s if s == slots - 1 => crate::reference::OTHER,
                s => keys[s - 1].1,
            }
        })
        .collect();
    // The classes' weights in every (sub)pixel: on the GPU for a box, else on the CPU.
    let cube = match glass.map(|g| g.primitive) {
        Some(Primitive::Cuboid(c)) => Some(c),
        _ => None,
    };
    let table: Vec<(ClassKey, u32)> = keys
        .iter()
        .enumerate()
        .map(|(k, c)| (c.0, k as u32 + 1))
        .collect();
    let (weights, active): (Vec<u32>, Vec<bool>) = if let Some(cube) = cube {
        let buf = super::classify::BoxClassifier::new(gpu).run(
            gpu,
            &cube,
            &scene.camera,
            w,
            h,
            &table,
            (slots - 1) as u32,
            scene.fresnel,
            1e-4,
        )?;
        let packed = super::classify::read_u32(gpu, &buf)?;
        let mut active = vec![false; slots];
        for &e in &packed {
            if e != u32::MAX && (e & 0xffff) > 0 {
                active[((e >> 16) as usize).min(slots - 1)] = true;
            }
        }
        (packed, active)
    } else {
        // The light the classifier cut (branches under its weight limit) goes to the background.
        let per_pixel: Vec<Vec<f32>> = (0..w * h)
            .into_par_iter()
            .map(|k| {
                let mut wts = slot_weights((k % w) as f64 + 0.5, (k / w) as f64 + 0.5, w, h);
                let total: f64 = wts.iter().sum();
                wts[slots - 1] += (1.0 - total).max(0.0);
                wts.into_iter().map(|x| x as f32).collect()
            })
            .collect();
        // Only the classes some pixel's ray takes are drawn: the listing's bound keeps every class
        // that could contribute; the classification says which do.
        let mut active = vec![false; slots];
        for p in &per_pixel {
            for (s, &wt) in p.iter().enumerate() {
                if wt > 0.0 {
                    active[s] = true;
                }
            }
        }
        // Each pixel keeps its PARTS heaviest classes; the rest of its weight goes to the background.
        let weights: Vec<u32> = per_pixel
            .into_par_iter()
            .flat_map_iter(|wts| {
                let mut order: Vec<usize> = (0..slots).filter(|&s| wts[s] > 0.0).collect();
                order.sort_by(|&a, &b| wts[b].total_cmp(&wts[a]));
                let mut packed = [u32::MAX; PARTS];
                let mut rest: f32 = order.iter().skip(PARTS - 1).map(|&s| wts[s]).sum();
                let mut n = 0;
                for &s in order.iter().take(PARTS - 1) {
                    if s == slots - 1 {
                        rest += wts[s];
                        continue;
                    }
                    packed[n] = ((s as u32) << 16) | (wts[s].clamp(0.0, 1.0) * 65535.0).round() as u32;
                    n += 1;
                }
                if rest > 0.0 {
                    packed[n] =
                        (((slots - 1) as u32) << 16) | (rest.clamp(0.0, 1.0) * 65535.0).round() as u32;
                }
                packed
            })
            .collect();

        (weights, active)
    };
    let classify_ms = class_start.elapsed().as_secs_f64() * 1e3;
    let mut classes = vec![(
        crate::reference::DIRECT,
        "direct".to_string(),
        tessellated,
        false,
        active[0],
    )];
    for (k, (_, id, label)) in keys.iter().enumerate() {
        let drawn = tris
            .chunks_exact(3)
            .filter(|t| t.iter().all(|&i| vv[(k + 1) * nv + i as usize][3] == 0.0))
            .count();
        classes.push((*id, label.clone(), drawn, on_gpu[k], active[k + 1]));
    }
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
    let compute = (!stack.is_empty()).then(|| StackFrame {
        solver,
        points: init("points", bytemuck::cast_slice(&pts)),
        data: init("stack classes", bytemuck::cast_slice(&data)),
        slots: init("stack slots", bytemuck::cast_slice(&stack_slots)),
        classes: stack.len() as u32,
    });
    let mut slot_class = vec![u32::MAX; slots];
    for (k, &slot) in stack_slots.iter().enumerate() {
        slot_class[slot as usize] = k as u32;
    }
    let vertex_mode = match (&compute, opts.mode) {
        (Some(c), Mode::Vertex) => Some((
            &c.points,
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
        &uvs,
        &tris,
        &ranges,
        &weights,
        nv,
        size,
        vertex_mode.as_ref().map(|(p, d, sc)| (*p, *d, sc)),
    )?;
    let box_classify = cube.map(|c| (super::classify::BoxClassifier::new(gpu), c, table.clone()));
    Ok(Renderer {
        mode: opts.mode,
        raster,
        active,
        class_ids,
        classes,
        tessellated,
        init_ms: solve_ms + classify_ms,
        compute,
        box_classify,
        camera: scene.camera,
        fresnel: scene.fresnel,
        nv: nv as u32,
        slots: slots as u32,
        ss,
        out: (ow, oh),
    })
}

/// The per-frame classification of a box: the pipeline, the box, the drawn classes' slots.
type BoxClassify = (
    super::classify::BoxClassifier,
    vitreous_core::f64::Cuboid,
    Vec<(ClassKey, u32)>,
);

/// The per-frame solve of the stack classes.
struct StackFrame {
    solver: StackSolver,
    points: wgpu::Buffer,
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
    active: Vec<bool>,
    class_ids: Vec<u32>,
    classes: Vec<(u32, String, usize, bool, bool)>,
    tessellated: usize,
    init_ms: f64,
    compute: Option<StackFrame>,
    box_classify: Option<BoxClassify>,
    camera: crate::scene::Camera,
    fresnel: vitreous_core::FresnelModel,
    nv: u32,
    slots: u32,
    ss: u32,
    out: (u32, u32),
}

/// The wall time of one frame's stages, milliseconds (each stage waits for the GPU).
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
}

impl Renderer {
    /// Prepares a scene (see [`render`]).
    pub fn new(gpu: &Gpu, scene: &Scene, opts: &RenderOptions) -> Result<Self, GpuError> {
        prepare(gpu, scene, opts)
    }

    /// Runs one frame on the GPU and waits for it.
    pub fn frame(&self, gpu: &Gpu) -> Result<Timing, GpuError> {
        let wait = || -> Result<(), GpuError> {
            gpu.device
                .poll(wgpu::PollType::wait_indefinitely())
                .map(|_| ())
                .map_err(|e| GpuError::Work(e.to_string()))
        };
        let t0 = Instant::now();
        if let (Some(c), Mode::Compute) = (&self.compute, self.mode) {
            let mut enc = gpu
                .device
                .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("solve") });
            c.solver.encode(
                gpu,
                &mut enc,
                self.nv,
                c.classes,
                64,
                &c.points,
                &c.data,
                &self.raster.vv_b,
                &c.slots,
            );
            gpu.queue.submit([enc.finish()]);
            wait()?;
        }
        let t1 = Instant::now();
        if let Some((classifier, cube, table)) = &self.box_classify {
            classifier.run_into(
                gpu,
                cube,
                &self.camera,
                self.raster.w,
                self.raster.h,
                table,
                self.slots - 1,
                self.fresnel,
                1e-4,
                &self.raster.wt_b,
            );
            wait()?;
        }
        let t2 = Instant::now();
        self.raster.draw(gpu, &self.active);
        wait()?;
        let t3 = Instant::now();
        let ms = |a: Instant, b: Instant| (b - a).as_secs_f64() * 1e3;
        Ok(Timing {
            solve_ms: ms(t0, t1),
            classify_ms: ms(t1, t2),
            raster_ms: ms(t2, t3),
            total_ms: ms(t0, t3),
        })
    }

    /// Each drawn class's contribution alone (the chapter's Figs. 15 and 17): id and sRGB RGBA,
    /// the background's (light no drawn class carries) as [`crate::reference::OTHER`]. Runs a
    /// frame per class.
    pub fn layers(&self, gpu: &Gpu) -> Result<Vec<(u32, Vec<u8>)>, GpuError> {
        let mut out = Vec::new();
        let slots = self.active.len();
        for s in (0..slots).filter(|&s| self.active[s]) {
            let mut only = vec![false; slots];
            only[s] = true;
            self.raster.draw(gpu, &only);
            let id = if s == 0 {
                crate::reference::DIRECT
            } else if s == slots - 1 {
                crate::reference::OTHER
            } else {
                self.classes[s].0
            };
            out.push((id, self.image(gpu)?.rgba));
        }
        // Leave the full frame in place.
        self.raster.draw(gpu, &self.active);
        Ok(out)
    }

    /// The accumulated image of the last frame (linear RGB in `Rgba16Float`, `supersample` times the
    /// output size): for a program of its own to sample or copy into its render target.
    pub fn texture(&self) -> &wgpu::Texture {
        &self.raster.accum
    }

    /// Reads the last frame back: the image (averaged over the supersamples) and what was drawn.
    pub fn image(&self, gpu: &Gpu) -> Result<Frame, GpuError> {
        let linear = self.raster.read(gpu)?;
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
            class_ids: self.class_ids.clone(),
            classes: self.classes.clone(),
            tessellated_triangles: self.tessellated,
            solve_ms: self.init_ms,
            classify_ms: 0.0,
            raster_ms: 0.0,
        })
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
    pad: [u32; 2],
}

/// A texture's mip chain, each level the 2 x 2 box average of the one above in linear light
/// (odd sizes clamp): the level count and the bytes, level after level.
fn mip_chain(t: &crate::scene::Texture) -> (u32, Vec<u8>) {
    let mut levels = 1;
    let mut data: Vec<u8> = t.rgba.iter().flatten().copied().collect();
    let (mut w, mut h) = (t.width as usize, t.height as usize);
    let mut cur: Vec<[f64; 4]> = t
        .rgba
        .iter()
        .map(|p| {
            [
                crate::srgb_to_linear(p[0]),
                crate::srgb_to_linear(p[1]),
                crate::srgb_to_linear(p[2]),
                p[3] as f64,
            ]
        })
        .collect();
    while w > 1 || h > 1 {
        let (nw, nh) = ((w / 2).max(1), (h / 2).max(1));
        let mut next = vec![[0.0; 4]; nw * nh];
        for j in 0..nh {
            for i in 0..nw {
                let mut acc = [0.0; 4];
                for (di, dj) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                    let p = cur[(2 * j + dj).min(h - 1) * w + (2 * i + di).min(w - 1)];
                    for k in 0..4 {
                        acc[k] += 0.25 * p[k];
                    }
                }
                next[j * nw + i] = acc;
            }
        }
        for p in &next {
            data.extend([
                crate::linear_to_srgb(p[0]),
                crate::linear_to_srgb(p[1]),
                crate::linear_to_srgb(p[2]),
                p[3].round().clamp(0.0, 255.0) as u8,
            ]);
        }
        cur = next;
        (w, h) = (nw, nh);
        levels += 1;
    }
    (levels, data)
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
    h: u32,
    mesh_p: wgpu::RenderPipeline,
    comp_p: wgpu::RenderPipeline,
    mesh_bg: wgpu::BindGroup,
    comp_bg: wgpu::BindGroup,
    tex_bgs: Vec<wgpu::BindGroup>,
    ranges: Vec<(u32, u32, usize)>,
    layer_v: wgpu::TextureView,
    accum_v: wgpu::TextureView,
    depth_v: wgpu::TextureView,
    accum: wgpu::Texture,
    bg_color: wgpu::Color,
    vv_b: wgpu::Buffer,
    wt_b: wgpu::Buffer,
}

impl Raster {
    #[allow(clippy::too_many_arguments)]
    fn new(
        gpu: &Gpu,
        scene: &Scene,
        w: u32,
        h: u32,
        vv: &[[f32; 4]],
        uvs: &[[f32; 2]],
        tris: &[u32],
        ranges: &[(u32, u32, usize)],
        weights: &[u32],
        nv: usize,
        size: f64,
        vertex_mode: Option<(&wgpu::Buffer, &wgpu::Buffer, &wgpu::Buffer)>,
    ) -> Result<Self, GpuError> {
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
        let (mesh_sm, comp_sm) = (module(mesh_name), module("composite.wgsl"));
        let hdr = wgpu::TextureFormat::Rgba16Float;
        let usage_rt = wgpu::TextureUsages::RENDER_ATTACHMENT
            | wgpu::TextureUsages::TEXTURE_BINDING
            | wgpu::TextureUsages::COPY_SRC;
        let tex2d = |label: &str, format, usage| {
            dev.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: wgpu::Extent3d {
                    width: w,
                    height: h,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let layer = tex2d("layer", hdr, usage_rt);
        let accum = tex2d("accumulated", hdr, usage_rt);
        let depth = tex2d(
            "depth",
            wgpu::TextureFormat::Depth32Float,
            wgpu::TextureUsages::RENDER_ATTACHMENT,
        );
        let (layer_v, accum_v, depth_v) = (
            layer.create_view(&Default::default()),
            accum.create_view(&Default::default()),
            depth.create_view(&Default::default()),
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
        let uv_b = buf("uvs", bytemuck::cast_slice(uvs), storage);
        let tri_b = buf("triangles", bytemuck::cast_slice(tris), storage);
        let frame_u = FrameU {
            width: w,
            parts: PARTS as u32,
            pad: [0; 2],
        };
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
        let mesh_p = dev.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("virtual meshes"),
            layout: None,
            vertex: wgpu::VertexState {
                module: &mesh_sm,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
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
        });
        let add = wgpu::BlendComponent {
            src_factor: wgpu::BlendFactor::One,
            dst_factor: wgpu::BlendFactor::One,
            operation: wgpu::BlendOperation::Add,
        };
        let comp_p = dev.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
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
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format: hdr,
                    blend: Some(wgpu::BlendState {
                        color: add,
                        alpha: add,
                    }),
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        });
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
                let (levels, data) = mip_chain(t);
                let tex = dev.create_texture_with_data(
                    &gpu.queue,
                    &wgpu::TextureDescriptor {
                        label: Some("texture"),
                        size: wgpu::Extent3d {
                            width: t.width,
                            height: t.height,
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
            ],
        });
        let bg = scene.background;
        let bg_color = wgpu::Color {
            r: bg[0],
            g: bg[1],
            b: bg[2],
            a: 1.0,
        };
        Ok(Self {
            w,
            h,
            mesh_p,
            comp_p,
            mesh_bg,
            comp_bg,
            tex_bgs,
            ranges: ranges.to_vec(),
            layer_v,
            accum_v,
            depth_v,
            accum,
            bg_color,
            vv_b,
            wt_b,
        })
    }

    /// Draws every active class's layer and composites it.
    fn draw(&self, gpu: &Gpu, active: &[bool]) {
        let dev = &gpu.device;
        let (w, h) = (self.w, self.h);
        let _ = (w, h);
        let (mesh_p, comp_p, mesh_bg, comp_bg) = (&self.mesh_p, &self.comp_p, &self.mesh_bg, &self.comp_bg);
        let (layer_v, accum_v, depth_v, bg_color) =
            (&self.layer_v, &self.accum_v, &self.depth_v, self.bg_color);
        let (tex_bgs, ranges) = (&self.tex_bgs, &self.ranges);
        let mut enc = dev.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("frame") });
        {
            let _clear = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("clear"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: accum_v,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
        }
        let slots = active.len();
        for slot in (0..slots as u32).filter(|&s| active[s as usize]) {
            {
                let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some("class layer"),
                    color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                        view: layer_v,
                        depth_slice: None,
                        resolve_target: None,
                        ops: wgpu::Operations {
                            load: wgpu::LoadOp::Clear(bg_color),
                            store: wgpu::StoreOp::Store,
                        },
                    })],
                    depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                        view: depth_v,
                        depth_ops: Some(wgpu::Operations {
                            load: wgpu::LoadOp::Clear(1.0),
                            store: wgpu::StoreOp::Store,
                        }),
                        stencil_ops: None,
                    }),
                    timestamp_writes: None,
                    occlusion_query_set: None,
                    multiview_mask: None,
                });
                if (slot as usize) < slots - 1 {
                    pass.set_pipeline(mesh_p);
                    pass.set_bind_group(0, mesh_bg, &[]);
                    for &(first, end, texture) in ranges {
                        pass.set_bind_group(1, &tex_bgs[texture], &[]);
                        pass.draw(first..end, slot..slot + 1);
                    }
                }
            }
            let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("composite"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: accum_v,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Load,
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(comp_p);
            pass.set_bind_group(0, comp_bg, &[]);
            pass.draw(0..3, slot..slot + 1);
        }
        gpu.queue.submit([enc.finish()]);
    }

    /// Reads the accumulated image back, linear RGB.
    fn read(&self, gpu: &Gpu) -> Result<Vec<f32>, GpuError> {
        let dev = &gpu.device;
        let (w, h, accum) = (self.w, self.h, &self.accum);
        let mut enc = dev.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("read") });
        // Read back the accumulated image: rows padded to 256 bytes.
        let row = (w * 8).div_ceil(256) * 256;
        let read = dev.create_buffer(&wgpu::BufferDescriptor {
            label: Some("read-back"),
            size: (row * h) as u64,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        enc.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: accum,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &read,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(row),
                    rows_per_image: Some(h),
                },
            },
            wgpu::Extent3d {
                width: w,
                height: h,
                depth_or_array_layers: 1,
            },
        );
        gpu.queue.submit([enc.finish()]);
        let data = gpu.read_mapped(&read)?;
        let mut linear = Vec::with_capacity((w * h * 3) as usize);
        for j in 0..h as usize {
            let r = &data[j * row as usize..j * row as usize + (w * 8) as usize];
            for px in r.chunks_exact(8) {
                for c in 0..3 {
                    linear.push(f16_to_f32(u16::from_le_bytes([px[2 * c], px[2 * c + 1]])));
                }
            }
        }
        Ok(linear)
    }
}
