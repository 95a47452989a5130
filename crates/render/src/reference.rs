//! The reference: a CPU Whitted-style tracer of a [`Scene`]. An obvhs BVH holds the meshes'
//! triangles; the glass primitives are intersected analytically in f64 by `vitreous-core`; every
//! glass hit splits into the reflected branch (Fresnel `R`, or 1 on total internal reflection) and
//! the refracted one (`1 - R`), exact vector Snell, down to `max_depth` events or `min_weight`.
//! Each pixel keeps its colour, its contributions per path class, and the class that weighs most.
//! Deterministic: N x N stratified samples at fixed positions, no random numbers, so the image
//! does not depend on the number of threads.
use std::time::{Duration, Instant};

use glam::{DVec3, Vec3A};
use indicatif::{ProgressBar, ProgressStyle};
use obvhs::BvhBuildParams;
use obvhs::cwbvh::CwBvh;
use obvhs::cwbvh::builder::build_cwbvh_from_tris;
use obvhs::ray::{Ray, RayHit};
use obvhs::triangle::Triangle;
use rayon::prelude::*;
use vitreous_core::f64::fresnel::event_weight;
use vitreous_core::f64::snell::{reflect, refract};
use vitreous_core::{ClassKey, ClassOptions, ClassSet, Interaction};

use crate::scene::Scene;

/// Why the tracer cannot trace a scene.
#[derive(Debug, thiserror::Error)]
pub enum TraceError {
    /// The scene is not one it can draw ([`Scene::validate`]).
    #[error("{0}")]
    Scene(#[from] crate::SceneError),
    /// A glass primitive's classes cannot be listed for the camera.
    #[error("the glass: {0}")]
    Glass(#[from] vitreous_core::NoPath),
    /// An option is outside its range.
    #[error("trace options: {0}")]
    Options(#[from] crate::OptionError),
}

/// The largest [`TraceOptions::max_depth`]: a bound on the work of light that total reflection
/// would trap for ever (a ray in a box of n > sqrt(3)); light is otherwise followed until its weight
/// drops below [`TraceOptions::min_weight`].
pub const MAX_DEPTH: usize = 1024;

/// The smallest [`TraceOptions::min_weight`]: each partial reflection splits a branch in two, so
/// the weight, not the depth, bounds the work (a reflection keeps at most a few per cent of it).
pub const MIN_WEIGHT_FLOOR: f64 = 1e-12;

/// Where a branch ends: the mesh and the texture coordinates it meets (`None`: the background).
pub type Landing = Option<(usize, [f64; 2])>;

pub use crate::classmap::{DIRECT, OTHER};

/// How to trace.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TraceOptions {
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// Samples per pixel per axis: `spp x spp` stratified samples.
    pub spp: u32,
    /// The most glass events on a path, 1 to [`MAX_DEPTH`] (default 256): a cap on light trapped
    /// by total reflection, which keeps its weight at every bounce. Paths end on weight: on every
    /// built-in scene the default gives the image of depth 1024 (a plate at depth 10 lost FLIP
    /// 0.007 of its light).
    pub max_depth: usize,
    /// Branches lighter than this are dropped, in `[1e-12, 1)` (default 1e-4): where light ends.
    pub min_weight: f64,
    /// The events of the enumerated classes (ids), 1 to [`vitreous_core::MAX_EVENTS`]; deeper
    /// paths are [`OTHER`] (default 4).
    pub class_events: usize,
    /// Draw a progress bar on a terminal.
    pub progress: bool,
}

impl TraceOptions {
    /// The options, or the first one outside its range.
    pub fn validate(&self) -> Result<(), crate::OptionError> {
        use crate::OptionError as E;
        E::check(
            (1..=16384).contains(&self.width),
            "width",
            self.width,
            "1 to 16384",
        )?;
        E::check(
            (1..=16384).contains(&self.height),
            "height",
            self.height,
            "1 to 16384",
        )?;
        E::check((1..=64).contains(&self.spp), "spp", self.spp, "1 to 64")?;
        E::check(
            (1..=MAX_DEPTH).contains(&self.max_depth),
            "max_depth",
            self.max_depth,
            format!("1 to {MAX_DEPTH}"),
        )?;
        E::check(
            (MIN_WEIGHT_FLOOR..1.0).contains(&self.min_weight),
            "min_weight",
            self.min_weight,
            format!(
                "at least {MIN_WEIGHT_FLOOR:e} and under 1 (with 0 every partial reflection would be followed to max_depth)"
            ),
        )?;
        E::check(
            (1..=vitreous_core::MAX_EVENTS).contains(&self.class_events),
            "class_events",
            self.class_events,
            format!("1 to {}", vitreous_core::MAX_EVENTS),
        )
    }
}

impl Default for TraceOptions {
    fn default() -> Self {
        Self {
            width: 640,
            height: 480,
            spp: 1,
            max_depth: 256,
            min_weight: 1e-4,
            class_events: 4,
            progress: false,
        }
    }
}

/// One pixel of a traced image.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Pixel {
    /// The colour, linear RGB.
    pub color: [f32; 3],
    /// The class that weighs most.
    pub class: u32,
    /// Each class's contribution: id, linear RGB, weight (fractions of the pixel).
    pub parts: Vec<(u32, [f32; 3], f32)>,
}

/// A traced image.
#[derive(Clone, Debug)]
pub struct Traced {
    /// Width.
    pub width: u32,
    /// Height.
    pub height: u32,
    /// Row-major pixels from the top-left.
    pub pixels: Vec<Pixel>,
    /// Rays traced (every segment of every branch).
    pub rays: u64,
    /// Wall-clock time.
    pub elapsed: Duration,
    labels: Vec<(u32, String)>,
}

impl Traced {
    /// The colour as sRGB RGBA bytes.
    pub fn rgba8(&self) -> Vec<u8> {
        to_rgba8(self.pixels.iter().map(|p| p.color))
    }

    /// The dominant class of each pixel.
    pub fn class_ids(&self) -> Vec<u32> {
        self.pixels.iter().map(|p| p.class).collect()
    }

    /// The contribution of one class alone, as sRGB RGBA bytes (the chapter's Figs. 15 and 17).
    pub fn layer_rgba8(&self, id: u32) -> Vec<u8> {
        to_rgba8(self.pixels.iter().map(|p| {
            p.parts
                .iter()
                .filter(|q| q.0 == id)
                .fold([0.0f32; 3], |a, q| [a[0] + q.1[0], a[1] + q.1[1], a[2] + q.1[2]])
        }))
    }

    /// Every class with a contribution, with its label and the pixels it dominates, by id.
    pub fn classes(&self) -> Vec<(u32, String, usize)> {
        let mut ids: Vec<u32> = self
            .pixels
            .iter()
            .flat_map(|p| p.parts.iter().map(|q| q.0))
            .collect();
        ids.sort_unstable();
        ids.dedup();
        ids.into_iter()
            .map(|id| {
                let pixels = self.pixels.iter().filter(|p| p.class == id).count();
                (id, self.label(id), pixels)
            })
            .collect()
    }

    /// The label of a class id.
    pub fn label(&self, id: u32) -> String {
        match id {
            DIRECT => "direct".into(),
            OTHER => "other".into(),
            _ => self
                .labels
                .iter()
                .find(|(i, _)| *i == id)
                .map_or_else(|| format!("class {id}"), |(_, l)| l.clone()),
        }
    }
}

fn to_rgba8(colors: impl Iterator<Item = [f32; 3]>) -> Vec<u8> {
    colors
        .flat_map(|c| {
            [
                crate::linear_to_srgb(c[0] as f64),
                crate::linear_to_srgb(c[1] as f64),
                crate::linear_to_srgb(c[2] as f64),
                255,
            ]
        })
        .collect()
}

/// The scene prepared for tracing: the BVH, the class sets seen from the camera.
pub struct Tracer<'a> {
    scene: &'a Scene,
    tris: Vec<Triangle>,
    owner: Vec<(u32, u32)>,
    bvh: CwBvh,
    sets: Vec<ClassSet>,
    opts: TraceOptions,
    scale: f64,
}

impl<'a> Tracer<'a> {
    /// Builds the BVH and the class sets; refuses a scene that [`Scene::validate`] refuses (made in
    /// code with a triangle past its positions, say) with the reason.
    pub fn new(scene: &'a Scene, opts: TraceOptions) -> Result<Self, TraceError> {
        opts.validate()?;
        scene.validate()?;
        let mut tris = Vec::new();
        let mut owner = Vec::new();
        let mut lo = scene.camera.eye;
        let mut hi = scene.camera.eye;
        for (mi, m) in scene.meshes.iter().enumerate() {
            for (ti, t) in m.indices.iter().enumerate() {
                let mut v = |k: usize| {
                    let p = m.positions[t[k] as usize];
                    lo = lo.min(p);
                    hi = hi.max(p);
                    Vec3A::new(p.x as f32, p.y as f32, p.z as f32)
                };
                tris.push(Triangle {
                    v0: v(0),
                    v1: v(1),
                    v2: v(2),
                });
                owner.push((mi as u32, ti as u32));
            }
        }
        let bvh = build_cwbvh_from_tris(&tris, BvhBuildParams::medium_build(), &mut Duration::default());
        let copts = ClassOptions {
            max_events: opts.class_events,
            min_weight: 0.0,
            inside: true,
            fresnel: scene.fresnel,
        };
        let sets = scene
            .glass
            .iter()
            .map(|g| g.primitive.classes(scene.camera.eye, &copts))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self {
            scene,
            tris,
            owner,
            bvh,
            sets,
            opts,
            scale: (hi - lo).length().max(1.0),
        })
    }

    /// The global class id of a path through primitive `p`.
    fn class_id(&self, p: usize, key: &ClassKey) -> u32 {
        let local = self.sets[p].id_of(key);
        if local == vitreous_core::classes::OTHER {
            return OTHER;
        }
        if self.scene.glass.len() == 1 {
            local as u32
        } else {
            ((p as u32 + 1) << 16) | local as u32
        }
    }

    fn labels(&self) -> Vec<(u32, String)> {
        let mut out = Vec::new();
        for (p, set) in self.sets.iter().enumerate() {
            for c in set.all() {
                let label = if self.scene.glass.len() == 1 {
                    c.label.clone()
                } else {
                    format!("{}:{}", self.scene.glass[p].name, c.label)
                };
                out.push((self.class_id(p, &c.key), label));
            }
        }
        out
    }

    /// The nearest triangle hit: `t`, the linear colour there, the mesh and the texture coordinates.
    fn object(&self, o: DVec3, d: DVec3, tmax: f64) -> Option<(f64, [f64; 3], usize, [f64; 2])> {
        let ray = Ray::new(
            Vec3A::new(o.x as f32, o.y as f32, o.z as f32),
            Vec3A::new(d.x as f32, d.y as f32, d.z as f32),
            (1e-6 * self.scale) as f32,
            tmax.min(f32::MAX as f64) as f32,
        );
        let mut hit = RayHit::none();
        if !self.bvh.ray_traverse(ray, &mut hit, |r, id| {
            self.tris[self.bvh.primitive_indices[id] as usize].intersect(r)
        }) {
            return None;
        }
        let tri = self.bvh.primitive_indices[hit.primitive_id as usize] as usize;
        let (mi, ti) = self.owner[tri];
        let m = &self.scene.meshes[mi as usize];
        let idx = m.indices[ti as usize];
        let t = hit.t as f64;
        let p = o + t * d;
        let (a, b, c) = (
            m.positions[idx[0] as usize],
            m.positions[idx[1] as usize],
            m.positions[idx[2] as usize],
        );
        // Barycentric coordinates of the hit, in f64.
        let (v0, v1, v2) = (b - a, c - a, p - a);
        let (d00, d01, d11, d20, d21) = (v0.dot(v0), v0.dot(v1), v1.dot(v1), v2.dot(v0), v2.dot(v1));
        let den = d00 * d11 - d01 * d01;
        let (wb, wc) = if den != 0.0 {
            ((d11 * d20 - d01 * d21) / den, (d00 * d21 - d01 * d20) / den)
        } else {
            (0.0, 0.0)
        };
        let wa = 1.0 - wb - wc;
        let uv = |k: usize| m.uvs[idx[k] as usize];
        let (u, v) = (
            wa * uv(0)[0] + wb * uv(1)[0] + wc * uv(2)[0],
            wa * uv(0)[1] + wb * uv(1)[1] + wc * uv(2)[1],
        );
        let tex = self.scene.textures[m.texture].sample(u, v);
        Some((
            t,
            [tex[0] * m.factor[0], tex[1] * m.factor[1], tex[2] * m.factor[2]],
            mi as usize,
            [u, v],
        ))
    }

    /// Traces one eye ray: its contributions per class, and the rays traced.
    pub fn trace_ray(&self, d0: DVec3) -> (Vec<(u32, [f64; 3], f64)>, u64) {
        let mut out: Vec<(u32, [f64; 3], f64)> = Vec::new();
        let rays = self.walk(d0, &mut |id, c, w, _| match out.iter_mut().find(|e| e.0 == id) {
            Some(e) => {
                for k in 0..3 {
                    e.1[k] += w * c[k];
                }
                e.2 += w;
            }
            None => out.push((id, [w * c[0], w * c[1], w * c[2]], w)),
        });
        (out, rays)
    }

    /// Where each branch of one eye ray ends: its class, its weight, and the mesh and texture
    /// coordinates it meets (`None`: the background). For tests and tools that ask which part of
    /// an object a pixel shows.
    pub fn probe(&self, d0: DVec3) -> Vec<(u32, f64, Landing)> {
        let mut out = Vec::new();
        self.walk(d0, &mut |id, _, w, hit| out.push((id, w, hit)));
        out
    }

    /// Walks the branches of one eye ray, calling `sink(class, colour, weight, hit)` where each
    /// ends; returns the rays traced.
    fn walk(&self, d0: DVec3, sink: &mut dyn FnMut(u32, [f64; 3], f64, Landing)) -> u64 {
        #[derive(Clone, Copy)]
        struct Seg {
            o: DVec3,
            d: DVec3,
            w: f64,
            key: ClassKey,
            prim: Option<usize>,
            in_glass: bool,
            from: Option<u8>,
            other: bool,
            /// Glass events so far (a path across primitives has no key beyond the first's).
            depth: usize,
        }
        let mut rays = 0u64;
        let mut stack = vec![Seg {
            o: self.scene.camera.eye,
            d: d0,
            w: 1.0,
            key: ClassKey::EMPTY,
            prim: None,
            in_glass: false,
            from: None,
            other: false,
            depth: 0,
        }];
        let nm = self.scene.medium_ior;
        while let Some(s) = stack.pop() {
            rays += 1;
            // The nearest glass surface.
            let mut glass: Option<(usize, vitreous_core::f64::glass::SurfaceHit)> = None;
            for (p, g) in self.scene.glass.iter().enumerate() {
                if s.in_glass && s.prim != Some(p) {
                    continue;
                }
                let from = if s.prim == Some(p) { s.from } else { None };
                if let Some(h) = g.primitive.glass().first_hit(s.o, s.d, from) {
                    if glass.is_none_or(|(_, b)| h.t < b.t) {
                        glass = Some((p, h));
                    }
                }
            }
            let tmax = glass.map_or(f64::INFINITY, |(_, h)| h.t);
            let class = |s: &Seg| -> u32 {
                match (s.other, s.prim) {
                    (true, _) => OTHER,
                    (false, None) => DIRECT,
                    (false, Some(p)) => self.class_id(p, &s.key),
                }
            };
            if let Some((t, c, mesh, uv)) = self.object(s.o, s.d, tmax) {
                if t < tmax {
                    sink(class(&s), c, s.w, Some((mesh, uv)));
                    continue;
                }
            }
            let Some((p, h)) = glass else {
                sink(class(&s), self.scene.background, s.w, None);
                continue;
            };
            let g = &self.scene.glass[p].primitive;
            let ng = g.glass().n_glass();
            let (n1, n2) = if s.in_glass { (ng, nm) } else { (nm, ng) };
            let o = s.o + h.t * s.d;
            let cos = s.d.dot(h.normal).abs();
            let refracted = refract(s.d, h.normal, n1, n2);
            let model = self.scene.fresnel;
            let r_w = if refracted.is_some() {
                event_weight(model, Interaction::Reflect, cos, n1, n2)
            } else {
                1.0
            };
            let t_w = event_weight(model, Interaction::Refract, cos, n1, n2);
            // A path that meets a second primitive is not one primitive's class.
            let other = s.other || (s.prim.is_some_and(|q| q != p) && !s.key.is_empty());
            let depth_left = s.depth < self.opts.max_depth;
            let mut children = Vec::with_capacity(2);
            if let Some(t) = refracted {
                children.push((Interaction::Refract, t.normalize(), s.w * t_w, !s.in_glass));
            }
            children.push((
                Interaction::Reflect,
                reflect(s.d, h.normal).normalize(),
                s.w * r_w,
                s.in_glass,
            ));
            for (interaction, d, w, in_glass) in children {
                if !(w >= self.opts.min_weight) || !depth_left {
                    // Dropped light: continues as background, so that weights still sum to one.
                    if w > 0.0 {
                        sink(
                            if other { OTHER } else { class(&s) },
                            self.scene.background,
                            w,
                            None,
                        );
                    }
                    continue;
                }
                let (key, deeper) = match (if other || s.prim != Some(p) && !s.key.is_empty() {
                    None
                } else {
                    Some(s.key)
                })
                .and_then(|k| k.with(h.surface, interaction))
                {
                    Some(k) => (k, false),
                    None => (s.key, true),
                };
                stack.push(Seg {
                    o,
                    d,
                    w,
                    key,
                    prim: Some(p),
                    in_glass,
                    from: Some(h.surface),
                    other: other || deeper,
                    depth: s.depth + 1,
                });
            }
        }
        rays
    }

    /// Traces the image.
    pub fn render(&self) -> Traced {
        let never = std::sync::atomic::AtomicBool::new(false);
        let rows = std::sync::atomic::AtomicU32::new(0);
        self.trace_rows(&rows, &never)
    }

    /// Traces the image from another thread's point of view: `rows` counts the rows done (of
    /// `height`), and setting `cancel` stops the trace soon (the rows under way finish), which
    /// then returns `None`.
    pub fn render_watched(
        &self,
        rows_done: &std::sync::atomic::AtomicU32,
        cancel: &std::sync::atomic::AtomicBool,
    ) -> Option<Traced> {
        let traced = self.trace_rows(rows_done, cancel);
        (!cancel.load(std::sync::atomic::Ordering::Relaxed)).then_some(traced)
    }

    fn trace_rows(
        &self,
        rows_done: &std::sync::atomic::AtomicU32,
        cancel: &std::sync::atomic::AtomicBool,
    ) -> Traced {
        use std::sync::atomic::Ordering;
        let start = Instant::now();
        let (w, h, n) = (self.opts.width, self.opts.height, self.opts.spp.max(1));
        let bar = if self.opts.progress {
            let b = ProgressBar::new(h as u64);
            b.set_style(
                ProgressStyle::with_template(
                    "tracing {bar:40} {pos}/{len} rows {elapsed_precise} (eta {eta})",
                )
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
            );
            b
        } else {
            ProgressBar::hidden()
        };
        let rows: Vec<(Vec<Pixel>, u64)> = (0..h)
            .into_par_iter()
            .map(|j| {
                let mut row = Vec::with_capacity(w as usize);
                let mut rays = 0;
                if cancel.load(Ordering::Relaxed) {
                    return (row, rays);
                }
                for i in 0..w {
                    let mut parts: Vec<(u32, [f64; 3], f64)> = Vec::new();
                    for a in 0..n {
                        for b in 0..n {
                            let x = i as f64 + (a as f64 + 0.5) / n as f64;
                            let y = j as f64 + (b as f64 + 0.5) / n as f64;
                            let (p, r) = self.trace_ray(self.scene.camera.ray(x, y, w, h));
                            rays += r;
                            for (id, c, wt) in p {
                                match parts.iter_mut().find(|e| e.0 == id) {
                                    Some(e) => {
                                        for k in 0..3 {
                                            e.1[k] += c[k];
                                        }
                                        e.2 += wt;
                                    }
                                    None => parts.push((id, c, wt)),
                                }
                            }
                        }
                    }
                    let inv = 1.0 / (n * n) as f64;
                    parts.sort_by_key(|e| e.0);
                    let mut color = [0.0f32; 3];
                    let mut best = (DIRECT, -1.0);
                    let parts: Vec<(u32, [f32; 3], f32)> = parts
                        .into_iter()
                        .map(|(id, c, wt)| {
                            let c = [(c[0] * inv) as f32, (c[1] * inv) as f32, (c[2] * inv) as f32];
                            for k in 0..3 {
                                color[k] += c[k];
                            }
                            if wt > best.1 {
                                best = (id, wt);
                            }
                            (id, c, (wt * inv) as f32)
                        })
                        .collect();
                    row.push(Pixel {
                        color,
                        class: best.0,
                        parts,
                    });
                }
                bar.inc(1);
                rows_done.fetch_add(1, Ordering::Relaxed);
                (row, rays)
            })
            .collect();
        bar.finish_and_clear();
        let rays = rows.iter().map(|r| r.1).sum();
        Traced {
            width: w,
            height: h,
            pixels: rows.into_iter().flat_map(|r| r.0).collect(),
            rays,
            elapsed: start.elapsed(),
            labels: self.labels(),
        }
    }
}
