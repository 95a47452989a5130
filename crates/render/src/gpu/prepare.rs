//! What a frame needs, worked out once per camera and size on the CPU: the classes the glass can
//! show, which of them some pixel's eye ray takes (the pixel classification), the tessellated
//! meshes, and the virtual vertices of the classes the GPU does not solve.
//!
//! Only what the scene needs is kept: a class the listing prunes gets no slot; a kept class no
//! pixel takes gets no slot either (no vertex solve, no layer, no pass), unless its virtual object
//! can hide a drawn class's (a class that ends inside the glass, where an object is).
use std::collections::HashMap;

use glam::DVec3;
use vitreous_core::{ClassKey, ClassOptions, SolveOptions};

use super::classify::{CutBranches, GlassClassifier, PARTS, read_u32};
use super::solve::StackClass;
use super::tessellate::{Hint, adaptive, tessellate};
use super::{Gpu, GpuError};
use crate::scene::{Primitive, Scene};

/// The smallest weight the pixel classification follows a branch to.
pub const MIN_WEIGHT: f64 = 1e-4;

/// A kept class of the glass.
#[derive(Clone, Debug)]
pub struct KeptClass {
    /// Its primitive (an index into the scene's glass).
    pub prim: usize,
    /// Its key.
    pub key: ClassKey,
    /// Its stable id (the reference tracer's).
    pub id: u32,
    /// Its label.
    pub label: String,
    /// It ends inside the (solid) glass: it shows the objects there, and hides what its
    /// continuations would show behind them.
    pub inside: bool,
    /// Its slot in the frame (`None`: nothing of it can reach a pixel).
    pub slot: Option<u32>,
}

/// The frame's slots: 0 the direct view, `1..=classes.len()` the drawn classes, then one for light
/// no drawn class carries (the background).
#[derive(Clone, Debug)]
pub struct Slots {
    /// Every kept class of the glass, in the listing's order.
    pub kept: Vec<KeptClass>,
    /// Per slot `1..`, the index into `kept`.
    pub of_slot: Vec<usize>,
    /// Per slot, the slots of its inside prefixes (shortest first): their virtual objects are drawn
    /// over the slot's own, each nearer than the next.
    pub overlays: Vec<Vec<u32>>,
    /// Per slot, whether some pixel's ray takes it.
    pub active: Vec<bool>,
    /// Per slot, the pixels with its weight: `[x0, y0, x1, y1)` (empty where none).
    pub bounds: Vec<[u32; 4]>,
}

impl Slots {
    /// The number of slots, background included.
    pub fn len(&self) -> usize {
        self.of_slot.len() + 2
    }

    /// `true` when there is nothing but the direct view and the background.
    pub fn is_empty(&self) -> bool {
        self.of_slot.is_empty()
    }

    /// The background slot.
    pub fn background(&self) -> u32 {
        (self.len() - 1) as u32
    }

    /// The kept class of a slot `1..`.
    pub fn class(&self, slot: u32) -> Option<&KeptClass> {
        (slot as usize)
            .checked_sub(1)
            .and_then(|k| self.of_slot.get(k))
            .map(|&k| &self.kept[k])
    }

    /// The reference tracer's id of a slot.
    pub fn id(&self, slot: u32) -> u32 {
        if slot == 0 {
            crate::classmap::DIRECT
        } else {
            self.class(slot).map_or(crate::classmap::OTHER, |c| c.id)
        }
    }
}

/// `true` when the primitive is solid glass: a class with an odd number of refractions ends in
/// the glass itself (in a cup, it may end in the air of the cavity).
pub fn is_solid(p: &Primitive) -> bool {
    !matches!(p, Primitive::Cylinder(c) if c.wall.is_some())
}

/// The solid primitive a point is strictly inside of, if any.
pub fn solid_containing(scene: &Scene, p: DVec3) -> Option<usize> {
    scene
        .glass
        .iter()
        .position(|g| is_solid(&g.primitive) && g.primitive.glass().contains(p))
}

/// The kept classes of every glass primitive for the scene's eye. With several primitives a
/// class's id is the reference tracer's `(primitive + 1) << 16 | id` and its label is prefixed
/// with the primitive's name. Classes of more than `max_events` events are left out; above the
/// listing's depth, a box's and a polyhedron's [`deep_classes`] up to `max_events` are added,
/// and a cylinder's classes that mix walls and flat faces up to [`MIXED_EVENTS`].
pub fn kept_classes(scene: &Scene, max_events: usize) -> Result<Vec<KeptClass>, GpuError> {
    let mut out = listed_classes(scene, max_events)?;
    out.extend(deep_classes(scene, max_events));
    Ok(out)
}

/// The kept classes of every glass primitive's listing ([`kept_classes`] without the deep
/// classes).
pub fn listed_classes(scene: &Scene, max_events: usize) -> Result<Vec<KeptClass>, GpuError> {
    let several = scene.glass.len() > 1;
    let mut out = Vec::new();
    for (pi, g) in scene.glass.iter().enumerate() {
        let solid = is_solid(&g.primitive);
        let set = listing_of(scene, pi, max_events)?;
        out.extend(set.kept().map(|c| KeptClass {
            prim: pi,
            key: c.key,
            id: if several {
                ((pi as u32 + 1) << 16) | c.id as u32
            } else {
                c.id as u32
            },
            label: scene_label(scene, pi, &c.label),
            inside: solid && c.key.ends_in_glass(),
            slot: None,
        }));
    }
    Ok(out)
}

/// The class listing of glass primitive `pi` for the scene's eye, up to `max_events` (at most the
/// listing's 4): every class, the pruned ones with their reason.
pub fn listing_of(scene: &Scene, pi: usize, max_events: usize) -> Result<vitreous_core::ClassSet, GpuError> {
    let g = scene
        .glass
        .get(pi)
        .ok_or_else(|| GpuError::Work(format!("no glass primitive {pi}")))?;
    let solid = is_solid(&g.primitive);
    let holds_objects = holds_objects(scene, pi);
    g.primitive
        .classes(
            scene.camera.eye,
            &ClassOptions {
                fresnel: scene.fresnel,
                // A cup is open: light that ends inside its wall's circle leaves by the top
                // and shows what is in the cup or behind it. Solid glass shows what is inside it.
                inside: !solid || holds_objects,
                max_events: max_events.min(ClassOptions::default().max_events),
                ..ClassOptions::default()
            },
        )
        .map_err(|e| GpuError::Work(format!("{}: {e}", g.name)))
}

/// Whether glass primitive `pi` is solid and some mesh vertex lies inside it (its listing then
/// keeps the classes that end inside the glass).
pub fn holds_objects(scene: &Scene, pi: usize) -> bool {
    scene.glass.get(pi).is_some_and(|g| {
        is_solid(&g.primitive)
            && scene
                .meshes
                .iter()
                .flat_map(|m| &m.positions)
                .any(|p| g.primitive.glass().contains(*p))
    })
}

/// The classes of every glass primitive that the listing prunes for the scene's eye: label (with
/// the primitive's name when there are several) and reason.
pub fn pruned_classes(scene: &Scene, max_events: usize) -> Result<Vec<(String, String)>, GpuError> {
    let mut out = Vec::new();
    for pi in 0..scene.glass.len() {
        for c in listing_of(scene, pi, max_events)?.all() {
            if let Some(why) = c.pruned {
                out.push((scene_label(scene, pi, &c.label), why.to_string()));
            }
        }
    }
    Ok(out)
}

/// A class label of glass primitive `pi` as the scene shows it: prefixed with the primitive's
/// name when the scene has several.
fn scene_label(scene: &Scene, pi: usize, label: &str) -> String {
    match scene.glass.get(pi) {
        Some(g) if scene.glass.len() > 1 => format!("{}:{label}", g.name),
        _ => label.to_string(),
    }
}

/// The most classes beyond the listing's depth a box may add.
pub const MAX_DEEP: usize = 32;

/// The most classes beyond the listing's depth a polyhedron may add (a gem's light is spread over
/// hundreds of facet sequences; its listing stops early, [`vitreous_core::f64::Polyhedron::listing_depth`]).
pub const MAX_DEEP_POLYHEDRON: usize = 1024;

/// The light a polyhedron's deep class must carry: a quarter of a grid ray's.
pub const DEEP_LIGHT_POLYHEDRON: f64 = 0.25;

/// The light a deep class must carry to be drawn: the sum of its weights over the grid's rays
/// (2: as much as two rays of the 160 x 120 grid carry in full, 1/9600 of the image).
pub const DEEP_LIGHT: f64 = 2.0;

/// The classes of a box or a polyhedron deeper than its listing (a box: 5 to 8 events; a
/// polyhedron: past [`vitreous_core::f64::Polyhedron::listing_depth`], as deep as its GPU codes
/// fit, [`super::classify::events_fitting`]), and a cylinder's that mix walls and flat faces (2
/// to [`MIXED_EVENTS`] events, which its listing does not hold), that carry light to the eye: a
/// plate's side faces show light totally reflected between its faces several times, a prism's
/// faces light trapped by total reflection, a drinking glass's bottom the card behind it. Found by the exact classification of a 160 x 120 grid of eye rays; kept,
/// the brightest first, [`MAX_DEEP`] of a box's where they carry [`DEEP_LIGHT`] and are a
/// parallel stack (which the GPU solves), [`MAX_DEEP_POLYHEDRON`] of a polyhedron's where they
/// carry [`DEEP_LIGHT_POLYHEDRON`], [`MAX_DEEP`] of a cylinder's classes that mix walls and flat
/// faces where they carry [`DEEP_LIGHT`] (solved on the CPU by shooting), where they leave the
/// glass. Their id is the reference tracer's for paths beyond its listing,
/// [`crate::classmap::OTHER`].
pub fn deep_classes(scene: &Scene, max_events: usize) -> Vec<KeptClass> {
    use vitreous_core::f64::glass::{ClassifyLimits, classify};
    let (gw, gh) = DEEP_GRID;
    let mut out: Vec<KeptClass> = Vec::new();
    for (pi, g) in scene.glass.iter().enumerate() {
        let prim = g.primitive;
        let Some(search) = DeepSearch::of(&prim, max_events) else {
            continue;
        };
        let limits = ClassifyLimits {
            max_events: search.max_events,
            min_weight: MIN_WEIGHT,
            fresnel: scene.fresnel,
        };
        let found: Vec<Vec<(ClassKey, f64)>> = crate::par::map_range(gh as usize, |j| {
            let j = j as u32;
            let mut keys: Vec<(ClassKey, f64)> = Vec::new();
            for i in 0..gw {
                let d = scene.camera.ray(i as f64 + 0.5, j as f64 + 0.5, gw, gh);
                let Ok(b) = classify(prim.glass(), scene.camera.eye, d, &limits) else {
                    continue;
                };
                for br in b
                    .as_slice()
                    .iter()
                    .filter(|br| br.key.len() > search.listed && br.escaped)
                {
                    match keys.iter_mut().find(|k| k.0 == br.key) {
                        Some(k) => k.1 += br.weight,
                        None => keys.push((br.key, br.weight)),
                    }
                }
            }
            keys
        });
        let mut keys: Vec<(ClassKey, f64)> = Vec::new();
        for (k, w) in found.into_iter().flatten() {
            match keys.iter_mut().find(|e| e.0 == k) {
                Some(e) => e.1 += w,
                None => keys.push((k, w)),
            }
        }
        out.extend(choose_deep(scene, pi, &search, keys));
    }
    out
}

/// The most events of a cylinder's class of walls and flat faces the renderer draws (the
/// drinking glass's brightest: in through the wall, out of the inner wall, through the floor and
/// out of the bottom; and the bottom's reflections seen through the walls). Measured on
/// cylinder-eraser at 256 x 256 (`vitreous fidelity cylinder-eraser`): 4 events leave the glass at
/// mean FLIP 0.076, 5 at 0.057 and 6 at 0.056, and 6 cost about twice the frame of 5 (186,012
/// solves against 48,784 at 512 x 512), so 5 it is.
pub const MIXED_EVENTS: usize = 5;

/// The grid of eye rays that finds the deep classes.
pub const DEEP_GRID: (u32, u32) = (160, 120);

/// What a primitive's search for deep classes looks for: a box past the listing's depth, its
/// parallel stacks (the GPU solves them), the brightest [`MAX_DEEP`] of [`DEEP_LIGHT`]; a
/// polyhedron past its own listing's depth and no deeper than its class codes fit on the GPU,
/// chains of its faces (solved on the CPU), up to [`MAX_DEEP_POLYHEDRON`] of
/// [`DEEP_LIGHT_POLYHEDRON`].
pub struct DeepSearch {
    /// The listing's depth.
    pub listed: usize,
    /// The most events followed.
    pub max_events: usize,
    stacks_only: bool,
    max_deep: usize,
    light: f64,
}

impl DeepSearch {
    /// The search of a primitive, up to `max_events`; `None` where there is nothing deeper than
    /// its listing to find (curved glass, or `max_events` within the listing).
    pub fn of(prim: &Primitive, max_events: usize) -> Option<Self> {
        let max_events = max_events.min(super::classify::DEEP_EVENTS);
        let listed = super::classify::listed_depth(prim);
        let search = match prim {
            Primitive::Cuboid(_) => DeepSearch {
                listed,
                max_events,
                stacks_only: true,
                max_deep: MAX_DEEP,
                light: DEEP_LIGHT,
            },
            Primitive::Polyhedron(_) => DeepSearch {
                listed,
                max_events: max_events.min(super::classify::events_fitting(super::classify::radix(prim))),
                stacks_only: false,
                max_deep: MAX_DEEP_POLYHEDRON,
                light: DEEP_LIGHT_POLYHEDRON,
            },
            Primitive::Cylinder(_) => DeepSearch {
                listed,
                max_events: max_events.min(MIXED_EVENTS),
                stacks_only: false,
                max_deep: MAX_DEEP,
                light: DEEP_LIGHT,
            },
            Primitive::Sphere(_) => return None,
        };
        (search.max_events > search.listed).then_some(search)
    }
}

/// The deep classes kept of primitive `pi`'s candidates (key, light summed over the grid's
/// rays): those of enough light, the brightest first (ties by key, so that the choice depends
/// on neither the threads nor the order found), as many as the search keeps, of those drawable.
fn choose_deep(
    scene: &Scene,
    pi: usize,
    search: &DeepSearch,
    mut keys: Vec<(ClassKey, f64)>,
) -> Vec<KeptClass> {
    let Some(g) = scene.glass.get(pi) else {
        return Vec::new();
    };
    keys.retain(|k| k.1 >= search.light);
    keys.sort_by(|a, b| b.1.total_cmp(&a.1).then_with(|| a.0.cmp(&b.0)));
    let mut out = Vec::new();
    for (key, _) in keys {
        if out.len() >= search.max_deep {
            break;
        }
        let class = KeptClass {
            prim: pi,
            key,
            id: crate::classmap::OTHER,
            label: scene_label(scene, pi, &g.primitive.label(&key)),
            inside: false,
            slot: None,
        };
        let drawable = match g.primitive {
            Primitive::Cylinder(_) => vitreous_core::f64::cylinder::is_mixed(&key),
            _ if search.stacks_only => stack_path(scene, &class).is_some(),
            _ => planar_path(scene, &class).is_some_and(|p| p.is_ok()),
        };
        if drawable {
            out.push(class);
        }
    }
    out
}

/// [`deep_classes`] with the grid's rays classified on the GPU (f32; `discoverer` is
/// [`GlassClassifier::discoverer`] for the scene's glass): the same search, every primitive's
/// rays classified through the scene's glass as a pixel's are (a branch that goes on to another
/// primitive is no class of one, where the CPU's follows one primitive alone).
pub fn deep_classes_on_gpu(
    gpu: &Gpu,
    discoverer: &GlassClassifier,
    scene: &Scene,
    max_events: usize,
) -> Result<Vec<KeptClass>, GpuError> {
    let prims: Vec<Primitive> = scene.glass.iter().map(|g| g.primitive).collect();
    let searches: Vec<Option<DeepSearch>> = prims.iter().map(|p| DeepSearch::of(p, max_events)).collect();
    let Some(depth) = searches.iter().flatten().map(|s| s.max_events).max() else {
        return Ok(Vec::new());
    };
    let found = discoverer.discover(gpu, &prims, &scene.camera, DEEP_GRID, depth, MIN_WEIGHT as f32)?;
    let mut out = Vec::new();
    for (pi, (search, keys)) in searches.iter().zip(found).enumerate() {
        if let Some(search) = search {
            let keys = keys
                .into_iter()
                .filter(|k| k.0.len() <= search.max_events)
                .collect();
            out.extend(choose_deep(scene, pi, search, keys));
        }
    }
    Ok(out)
}

/// Packs a pixel's slot weights into `PARTS` entries `slot << 16 | weight * 65535`: its
/// `PARTS - 1` heaviest slots, the rest of its weight (and the background's) in the last.
pub fn pack(wts: &[f64], background: usize) -> [u32; PARTS] {
    let mut order: Vec<usize> = (0..wts.len()).filter(|&s| wts[s] > 0.0).collect();
    order.sort_by(|&a, &b| wts[b].total_cmp(&wts[a]));
    let mut packed = [u32::MAX; PARTS];
    let mut rest: f64 = order.iter().skip(PARTS - 1).map(|&s| wts[s]).sum();
    let mut n = 0;
    let q = |w: f64| (w.clamp(0.0, 1.0) * 65535.0).round() as u32;
    for &s in order.iter().take(PARTS - 1) {
        if s == background {
            rest += wts[s];
            continue;
        }
        packed[n] = ((s as u32) << 16) | q(wts[s]);
        n += 1;
    }
    if rest > 0.0 {
        packed[n] = ((background as u32) << 16) | q(rest);
    }
    packed
}

/// A view's classification: the classifier variant built for the scene's glass (`None` without
/// glass), every sample's packed slot weights (`PARTS` a sample, see [`pack`]) and the slots.
pub struct ViewClassification {
    /// The classifier.
    pub classifier: Option<GlassClassifier>,
    /// The packed weights, row-major by sample.
    pub weights: Vec<u32>,
    /// The slots.
    pub slots: Slots,
}

/// The classifier for the scene's glass ("pipelines"), the classes kept for the eye (up to
/// `max_events` events: the listing's, "class listing", and the deep classes a grid of rays
/// classified on the GPU finds, [`deep_classes_on_gpu`], "deep classes"), and the classification
/// of a `width` x `height` grid of samples ([`classify_pixels_timed`]): the renderer's first step
/// for a view. `cut` says where the light of a branch cut at the event limit goes (the
/// renderer's: [`CutBranches::ToPrefix`]).
pub fn classify_view(
    gpu: &Gpu,
    scene: &Scene,
    max_events: usize,
    (width, height): (u32, u32),
    cut: CutBranches,
    laps: &mut super::laps::Laps,
) -> Result<ViewClassification, GpuError> {
    let prims: Vec<Primitive> = scene.glass.iter().map(|g| g.primitive).collect();
    let classifier = (!prims.is_empty()).then(|| GlassClassifier::with_cut(gpu, &prims, scene.fresnel, cut));
    let deep = prims.iter().any(|p| DeepSearch::of(p, max_events).is_some());
    let discoverer = deep.then(|| GlassClassifier::discoverer(gpu, &prims, scene.fresnel));
    laps.lap("pipelines");
    let mut kept = listed_classes(scene, max_events)?;
    laps.lap("class listing");
    if let Some(d) = &discoverer {
        kept.extend(deep_classes_on_gpu(gpu, d, scene, max_events)?);
    }
    laps.lap("deep classes");
    let (weights, slots) = classify_pixels_timed(gpu, classifier.as_ref(), scene, kept, width, height, laps)?;
    Ok(ViewClassification {
        classifier,
        weights,
        slots,
    })
}

/// The classification of every (sub)pixel on the GPU: the packed weights of the frame's slots, and
/// the slots. A first pass over every kept class
/// finds the classes some ray takes; they (and the inside classes that can hide them) get the
/// slots.
pub fn classify_pixels(
    gpu: &Gpu,
    classifier: Option<&GlassClassifier>,
    scene: &Scene,
    kept: Vec<KeptClass>,
    width: u32,
    height: u32,
) -> Result<(Vec<u32>, Slots), GpuError> {
    let mut laps = super::laps::Laps::new();
    classify_pixels_timed(gpu, classifier, scene, kept, width, height, &mut laps)
}

/// [`classify_pixels`], its stages timed into `laps`: the GPU's classification ("pixel
/// classification"), its read-back ("classification read-back") and the slots worked out from it
/// on the CPU ("slots").
pub fn classify_pixels_timed(
    gpu: &Gpu,
    classifier: Option<&GlassClassifier>,
    scene: &Scene,
    mut kept: Vec<KeptClass>,
    width: u32,
    height: u32,
    laps: &mut super::laps::Laps,
) -> Result<(Vec<u32>, Slots), GpuError> {
    let all = kept.len() + 2;
    // First pass: provisional slot k + 1 for kept class k.
    let prims: Vec<Primitive> = scene.glass.iter().map(|g| g.primitive).collect();
    let mut packed: Vec<u32> = if let Some(classifier) = classifier.filter(|_| !prims.is_empty()) {
        let table: Vec<(usize, ClassKey, u32)> = kept
            .iter()
            .enumerate()
            .map(|(k, c)| (c.prim, c.key, k as u32 + 1))
            .collect();
        let (buf, index) = classifier.run(
            gpu,
            &prims,
            &scene.camera,
            width,
            height,
            &table,
            (all - 1) as u32,
            MIN_WEIGHT as f32,
        )?;
        gpu.wait_for(Some(index))?;
        laps.lap("pixel classification");
        let read = read_u32(gpu, &buf)?;
        laps.lap("classification read-back");
        read
    } else {
        (0..width * height).flat_map(|_| pack(&[1.0], 1)).collect()
    };
    // Which classes some pixel takes, and the bounds of their pixels: by rows in parallel, merged.
    // A pixel's entries come first, then none (0xffffffff) to its end.
    let row = width as usize * PARTS;
    let empty = [u32::MAX, u32::MAX, 0, 0];
    let band = 16 * row.max(1);
    let merge = |a: [u32; 4], b: [u32; 4]| [a[0].min(b[0]), a[1].min(b[1]), a[2].max(b[2]), a[3].max(b[3])];
    let bounds_of: Vec<[u32; 4]> = crate::par::flat_map_chunks(&packed, band, |k, lines| {
        let mut bounds = vec![empty; all];
        for (dy, line) in lines.chunks(row.max(1)).enumerate() {
            let y = (k * 16 + dy) as u32;
            for (x, chunk) in line.chunks_exact(PARTS).enumerate() {
                for &e in chunk {
                    if e == u32::MAX {
                        break;
                    }
                    if (e & 0xffff) > 0 {
                        let b = &mut bounds[((e >> 16) as usize).min(all - 1)];
                        let x = x as u32;
                        *b = merge(*b, [x, y, x + 1, y + 1]);
                    }
                }
            }
        }
        vec![bounds]
    })
    .into_iter()
    .fold(vec![empty; all], |a, b| {
        a.iter().zip(&b).map(|(p, q)| merge(*p, *q)).collect()
    });
    let taken: Vec<bool> = bounds_of.iter().map(|b| b[2] > 0).collect();
    // The slots: every taken class, and the inside prefixes of each.
    let index: HashMap<(usize, ClassKey), usize> = kept
        .iter()
        .enumerate()
        .map(|(k, c)| ((c.prim, c.key), k))
        .collect();
    let mut needed = vec![false; kept.len()];
    let inside: Vec<bool> = kept.iter().map(|c| c.inside).collect();
    let prefixes = |prim: usize, key: &ClassKey| -> Vec<usize> {
        let mut out = Vec::new();
        let mut k = key.parent();
        while !k.is_empty() {
            if let Some(&i) = index.get(&(prim, k)).filter(|&&i| inside[i]) {
                out.push(i);
            }
            k = k.parent();
        }
        out.reverse();
        out
    };
    for k in 0..kept.len() {
        if taken[k + 1] {
            needed[k] = true;
            for p in prefixes(kept[k].prim, &kept[k].key) {
                needed[p] = true;
            }
        }
    }
    let mut of_slot = Vec::new();
    let prefix_lists: Vec<Vec<usize>> = kept.iter().map(|c| prefixes(c.prim, &c.key)).collect();
    for (k, c) in kept.iter_mut().enumerate() {
        if needed[k] {
            of_slot.push(k);
            c.slot = Some(of_slot.len() as u32);
        }
    }
    let bg = (of_slot.len() + 1) as u32;
    let new_slot = |old: u32| -> u32 {
        match old as usize {
            0 => 0,
            s if s >= all - 1 => bg,
            s => kept[s - 1].slot.unwrap_or(bg),
        }
    };
    let pixels: &mut [[u32; PARTS]] = bytemuck::cast_slice_mut(&mut packed);
    crate::par::for_each_mut(pixels, |px| {
        for e in px.iter_mut().take_while(|e| **e != u32::MAX) {
            *e = (new_slot(*e >> 16) << 16) | (*e & 0xffff);
        }
    });
    let mut overlays = vec![Vec::new(); of_slot.len() + 2];
    let mut active = vec![taken[0]; 1];
    let mut bounds = vec![bounds_of[0]];
    for &k in &of_slot {
        bounds.push(bounds_of[k + 1]);
        let s = kept[k].slot.unwrap_or(bg) as usize;
        overlays[s] = prefix_lists[k].iter().filter_map(|&p| kept[p].slot).collect();
        active.push(taken[k + 1]);
    }
    active.push(taken[all - 1]);
    bounds.push(bounds_of[all - 1]);
    laps.lap("slots");
    Ok((
        packed,
        Slots {
            kept,
            of_slot,
            overlays,
            active,
            bounds,
        },
    ))
}

/// The scene's meshes tessellated into one vertex array.
pub struct Meshes {
    /// Positions.
    pub positions: Vec<DVec3>,
    /// Texture coordinates.
    pub uvs: Vec<[f32; 2]>,
    /// Triangles, three indices each.
    pub tris: Vec<u32>,
    /// Per mesh: its first index, its end, its texture.
    pub ranges: Vec<(u32, u32, usize)>,
    /// The size of the scene (the diagonal of the meshes' and the eye's bounds).
    pub size: f64,
    /// Per vertex, each drawn class's virtual vertex as the adaptive tessellation solved it
    /// ([`virtual_vertex`], in slot order; where the class does not show, maybe the point of the
    /// split edge's ends' chord instead, `tessellate::Adaptive::virtual_vertices`); empty
    /// without the adaptive tessellation.
    pub known: Vec<Vec<Option<DVec3>>>,
    /// The virtual vertices the adaptive tessellation solved.
    pub solves: usize,
}

/// The extended solve the GPU does for a stack class (the planes beyond the faces, no check of
/// the finite faces; `unfolded`: its path unfolded, for any point), else the core's solve; `None`
/// without a path, or where the point is on the wrong side of the glass for the class (inside for
/// a class that ends outside, and back). `near`: a neighbouring point's virtual vertex for the
/// class, from which a ball's or a cylinder's solve starts (`solve_toward`) instead of searching;
/// from an edge's end (`Hint::EdgeEnd`) a ball's keeps to that end's sheet (`solve_beside`: no
/// image there where the sheet ends along the edge). Without it a ball's is the full search, a
/// cylinder's its two fast starts (the straight line's elevation and the horizontal, as
/// `solve_near` without a solution: a cylinder's class that exists only in a narrow window of
/// elevations may be missed at such a vertex).
pub fn virtual_vertex(
    scene: &Scene,
    class: &KeptClass,
    start: &ClassStart,
    p: DVec3,
    opts: &SolveOptions,
    near: Hint,
) -> Option<DVec3> {
    let g = scene.glass.get(class.prim)?;
    let eye = scene.camera.eye;
    if !on_side(scene, class, p) {
        return None;
    }
    if let Some(u) = &start.unfolded {
        let mirrored = u.mirror(p);
        if let Some(fast) = &start.stack {
            let warm = match near {
                Hint::Cold => None,
                Hint::Earlier(v) | Hint::EdgeEnd(v) => fast.root_toward(v),
            };
            if let Some((v, _)) = fast.vertex(mirrored, opts, warm).filter(|(v, _)| v.is_finite()) {
                return Some(v);
            }
        }
        return vitreous_core::f64::stack::solve_vertex(
            eye,
            &u.planes[..u.refractions],
            &u.indices[..u.refractions + 1],
            mirrored,
            opts,
        )
        .ok();
    }
    let toward = |v: DVec3| Some((v - eye).normalize()).filter(|t| t.is_finite());
    let hint = match near {
        Hint::Cold => None,
        Hint::Earlier(v) | Hint::EdgeEnd(v) => toward(v),
    };
    let s = match (&g.primitive, near) {
        (Primitive::Cylinder(c), _) if start.seeds.is_some() => {
            c.solve_seeded(eye, p, &class.key, opts, hint, start.seeds.as_ref()?)
        }
        (Primitive::Cuboid(c), _) => c.solve(eye, p, &class.key, opts),
        (Primitive::Polyhedron(q), _) => q.solve(eye, p, &class.key, opts),
        (Primitive::Cylinder(c), Hint::Cold) => c.solve_toward(eye, p, &class.key, opts, None),
        (Primitive::Cylinder(c), Hint::Earlier(v) | Hint::EdgeEnd(v)) => {
            c.solve_toward(eye, p, &class.key, opts, toward(v))
        }
        (Primitive::Sphere(b), Hint::Cold) => b.solve_toward(eye, p, &class.key, opts, None),
        (Primitive::Sphere(b), Hint::Earlier(v)) => b.solve_toward(eye, p, &class.key, opts, toward(v)),
        (Primitive::Sphere(b), Hint::EdgeEnd(v)) => match toward(v) {
            Some(t) => b.solve_beside(eye, p, &class.key, opts, t),
            None => b.solve_toward(eye, p, &class.key, opts, None),
        },
    };
    s.is_solved().then_some(s.virtual_vertex)
}

/// Where a class's vertex solves start, worked out once a view: a box's or a polyhedron's
/// parallel stack unfolded (the GPU's extended solve takes it for any point), or the eye rays
/// that take a cylinder's class of walls and flat faces (`Cylinder::seeds`, a 64 x 64 grid: a
/// vertex without a neighbour's ray shoots from the one that passes nearest it).
#[derive(Clone, Debug, Default)]
pub struct ClassStart {
    /// The unfolded stack.
    pub unfolded: Option<vitreous_core::f64::Unfolded>,
    /// The unfolded stack's equation set up for the eye (its virtual vertices without a route);
    /// where it cannot answer a point, the general stack solve does.
    pub stack: Option<vitreous_core::f64::StackEye>,
    /// The seed rays.
    pub seeds: Option<vitreous_core::f64::shoot::Seeds>,
}

impl ClassStart {
    /// The start of a class's solves for the scene's eye.
    pub fn of(scene: &Scene, class: &KeptClass) -> Self {
        let eye = scene.camera.eye;
        let seeds = match scene.glass.get(class.prim).map(|g| g.primitive) {
            Some(Primitive::Cylinder(c)) if vitreous_core::f64::cylinder::is_mixed(&class.key) => {
                Some(c.seeds(eye, &class.key, vitreous_core::f64::shoot::SEED_GRID))
            }
            _ => None,
        };
        let unfolded = stack_path(scene, class).map(|p| p.unfold(eye));
        let stack = unfolded.as_ref().and_then(|u| {
            let k = u.refractions;
            vitreous_core::f64::StackEye::new(eye, &u.planes[..k], &u.indices[..=k])
        });
        Self {
            unfolded,
            stack,
            seeds,
        }
    }
}

/// Whether a point is where a class can show it: inside its (solid) primitive for a class that
/// ends inside, else outside every solid primitive.
pub fn on_side(scene: &Scene, class: &KeptClass, p: DVec3) -> bool {
    match solid_containing(scene, p) {
        Some(q) => class.inside && q == class.prim,
        None => !class.inside,
    }
}

/// The unfolded parallel stack of a box's or a polyhedron's class, when it is one (the GPU
/// solves those).
pub fn stack_path(scene: &Scene, class: &KeptClass) -> Option<vitreous_core::f64::Path> {
    let eye = scene.camera.eye;
    planar_path(scene, class)?.ok().filter(|p| {
        let u = p.unfold(eye);
        u.refractions > 0 && u.is_parallel() && StackClass::from_path(p, eye).is_some()
    })
}

/// The planar path of a class of a box or a polyhedron (`None` for curved glass).
fn planar_path(
    scene: &Scene,
    class: &KeptClass,
) -> Option<Result<vitreous_core::f64::Path, vitreous_core::NoPath>> {
    match scene.glass.get(class.prim)?.primitive {
        Primitive::Cuboid(c) => Some(c.path(&class.key)),
        Primitive::Polyhedron(q) => Some(q.path(&class.key)),
        _ => None,
    }
}

/// Tessellates the meshes: uniformly to edges of `max_edge` times the scene's size, then, with a
/// tolerance, adaptively until every drawn class's displaced edges are within it (pixels of a
/// `width x height` image).
#[allow(clippy::too_many_arguments)]
pub fn tessellate_meshes(
    scene: &Scene,
    slots: &Slots,
    weights: &[u32],
    width: u32,
    height: u32,
    max_edge: f64,
    tolerance: Option<f64>,
    max_triangles: usize,
    opts: &SolveOptions,
) -> Meshes {
    let eye = scene.camera.eye;
    let (mut lo, mut hi) = (eye, eye);
    for p in scene.meshes.iter().flat_map(|m| &m.positions) {
        lo = lo.min(*p);
        hi = hi.max(*p);
    }
    let size = (hi - lo).length().max(1e-9);
    let cam = scene.camera;
    let right = cam.forward.cross(cam.up);
    let t = (0.5 * cam.yfov).tan();
    let aspect = width as f64 / height as f64;
    let project = |v: DVec3| -> Option<[f64; 2]> {
        let d = v - eye;
        let z = d.dot(cam.forward);
        if !(z > 0.0) {
            return None;
        }
        let x = d.dot(right) / z / (t * aspect);
        let y = d.dot(cam.up) / z / t;
        Some([(x + 1.0) * 0.5 * width as f64, (1.0 - y) * 0.5 * height as f64])
    };
    let drawn: Vec<&KeptClass> = slots.of_slot.iter().map(|&k| &slots.kept[k]).collect();
    let starts: Vec<ClassStart> = drawn.iter().map(|c| ClassStart::of(scene, c)).collect();
    let virtual_pos =
        |c: usize, p: DVec3, near: Hint| virtual_vertex(scene, drawn[c], &starts[c], p, opts, near);
    // Where each drawn class has weight, on a grid of cells of CELL pixels, grown by a cell: the
    // adaptive tessellation refines a class's image only where some pixel shows it.
    const CELL: u32 = 4;
    let (gw, gh) = (width.div_ceil(CELL), height.div_ceil(CELL));
    // The cells each class has weight in (a cell once, however many of its samples show it),
    // then each such cell grown by its 8 neighbours.
    let cells = (gw * gh) as usize;
    let mut seen = vec![false; drawn.len() * cells];
    for (k, chunk) in weights.chunks_exact(PARTS).enumerate() {
        let cell = ((k as u32 / width / CELL) * gw + k as u32 % width / CELL) as usize;
        for &e in chunk {
            let s = (e >> 16) as usize;
            if e != u32::MAX && (e & 0xffff) > 0 && (1..=drawn.len()).contains(&s) {
                seen[(s - 1) * cells + cell] = true;
            }
        }
    }
    let mut cover = vec![false; drawn.len() * cells];
    for (i, _) in seen.iter().enumerate().filter(|(_, on)| **on) {
        let (c, cell) = (i / cells, (i % cells) as u32);
        let (x, y) = ((cell % gw) as i64, (cell / gw) as i64);
        for (dx, dy) in [
            (0, 0),
            (-1, 0),
            (1, 0),
            (0, -1),
            (0, 1),
            (-1, -1),
            (1, 1),
            (-1, 1),
            (1, -1),
        ] {
            let (cx, cy) = (x + dx, y + dy);
            if cx >= 0 && cy >= 0 && cx < gw as i64 && cy < gh as i64 {
                cover[c * cells + (cy as u32 * gw + cx as u32) as usize] = true;
            }
        }
    }
    let visible = |c: usize, q: [f64; 2]| -> bool {
        let (x, y) = (q[0] / CELL as f64, q[1] / CELL as f64);
        x >= 0.0
            && y >= 0.0
            && x < gw as f64
            && y < gh as f64
            && cover[c * cells + (y as u32 * gw + x as u32) as usize]
    };
    let mut out = Meshes {
        positions: Vec::new(),
        uvs: Vec::new(),
        tris: Vec::new(),
        ranges: Vec::new(),
        size,
        known: Vec::new(),
        solves: 0,
    };
    for m in &scene.meshes {
        let (p, u, t) = tessellate(&m.positions, &m.uvs, &m.indices, max_edge * size, max_triangles);
        let (p, u, t) = match tolerance {
            Some(tol) if !drawn.is_empty() => {
                let a = adaptive(
                    &p,
                    &u,
                    &t,
                    drawn.len(),
                    &virtual_pos,
                    &project,
                    &visible,
                    tol,
                    max_triangles,
                    10,
                );
                out.known.extend(a.virtual_vertices);
                out.solves += a.solves;
                (a.positions, a.uvs, a.tris)
            }
            _ => (p, u, t),
        };
        let base = out.positions.len() as u32;
        let first = out.tris.len() as u32;
        out.positions.extend(p);
        out.uvs.extend(u.iter().map(|x| [x[0] as f32, x[1] as f32]));
        out.tris.extend(t.iter().flatten().map(|i| i + base));
        out.ranges.push((first, out.tris.len() as u32, m.texture));
    }
    out
}

/// The virtual vertices of a class by the core (f64), relative to the eye in `xyz`, `w` 0 where
/// solved and 1 where not. `known(i)`: vertex `i`'s virtual vertex as the adaptive tessellation
/// gave it ([`virtual_vertex`], each split vertex from an end's answer, or its split edge's chord
/// where the class does not show: `tessellate::Adaptive::virtual_vertices`), used as it
/// is; without it, solved here in chunks of neighbouring vertices, a cylinder's each
/// warm-started from the one before.
pub fn solve_on_cpu(
    scene: &Scene,
    class: &KeptClass,
    positions: &[DVec3],
    opts: &SolveOptions,
    known: Option<&(dyn Fn(usize) -> Option<DVec3> + Sync)>,
) -> Vec<[f32; 4]> {
    let eye = scene.camera.eye;
    let Some(g) = scene.glass.get(class.prim) else {
        return vec![[0.0, 0.0, 0.0, 1.0]; positions.len()];
    };
    if let Some(known) = known {
        return crate::par::map_range(positions.len(), |i| match known(i) {
            Some(v) => {
                let r = (v - eye).as_vec3();
                [r.x, r.y, r.z, 0.0]
            }
            None => [0.0, 0.0, 0.0, 1.0],
        });
    }
    let start = ClassStart::of(scene, class);
    crate::par::flat_map_chunks(positions, 64, |_, chunk| {
        let mut last: Option<vitreous_core::f64::Solution> = None;
        chunk
            .iter()
            .map(|p| {
                if !on_side(scene, class, *p) {
                    return [0.0, 0.0, 0.0, 1.0];
                }
                let s = core_solve(&g.primitive, eye, *p, &class.key, opts, last.as_ref(), &start);
                if s.is_solved() {
                    last = Some(s);
                }
                let r = (s.virtual_vertex - eye).as_vec3();
                [r.x, r.y, r.z, if s.is_solved() { 0.0 } else { 1.0 }]
            })
            .collect::<Vec<_>>()
    })
}

/// The Fresnel weight of a class's path at each vertex, by the core (f64): for a box's class the
/// eye ray of the extended solve (the planes beyond the faces, as the GPU solves it) traced through
/// the class's planes, else the primitive's solve; 0 where there is no path or the point is on the
/// wrong side of the glass. Where the extended solve's ray cannot be traced through the real
/// planes (it meets a mirror plane behind itself: the extension beyond the faces is not physical),
/// the median of the class's traced weights stands in. The renderer's per-vertex weighting
/// interpolates these.
pub fn vertex_weights(
    scene: &Scene,
    class: &KeptClass,
    positions: &[DVec3],
    opts: &SolveOptions,
) -> Vec<f32> {
    let mut w = traced_weights(scene, class, positions, opts);
    let mut known: Vec<f32> = w.iter().filter_map(|x| *x).filter(|x| *x > 0.0).collect();
    known.sort_by(f32::total_cmp);
    let stand_in = known.get(known.len() / 2).copied().unwrap_or(0.0);
    w.iter_mut().map(|x| x.unwrap_or(stand_in)).collect()
}

/// [`vertex_weights`] before the stand-in: `None` where the extended ray does not trace.
fn traced_weights(
    scene: &Scene,
    class: &KeptClass,
    positions: &[DVec3],
    opts: &SolveOptions,
) -> Vec<Option<f32>> {
    let eye = scene.camera.eye;
    let Some(g) = scene.glass.get(class.prim) else {
        return vec![Some(0.0); positions.len()];
    };
    let path = planar_path(scene, class).and_then(Result::ok);
    let start = ClassStart::of(scene, class);
    crate::par::flat_map_chunks(positions, 64, |_, chunk| {
        let mut last: Option<vitreous_core::f64::Solution> = None;
        chunk
            .iter()
            .map(|p| {
                if !on_side(scene, class, *p) {
                    return Some(0.0);
                }
                if let Some(path) = &path {
                    let Some(v) = virtual_vertex(scene, class, &start, *p, opts, Hint::Cold) else {
                        return Some(0.0);
                    };
                    return vitreous_core::f64::trace(path, eye, (v - eye).normalize(), opts.fresnel)
                        .ok()
                        .map(|t| t.weight as f32);
                }
                let s = core_solve(&g.primitive, eye, *p, &class.key, opts, last.as_ref(), &start);
                if s.is_solved() {
                    last = Some(s);
                    Some(s.weight as f32)
                } else {
                    Some(0.0)
                }
            })
            .collect::<Vec<_>>()
    })
}

/// The core's solve of a class at a point (f64); a cylinder's warm-started from `last`, the
/// answer at a neighbouring vertex (a class of walls and flat faces, else from `start`'s seeds).
fn core_solve(
    prim: &Primitive,
    eye: DVec3,
    p: DVec3,
    key: &ClassKey,
    opts: &SolveOptions,
    last: Option<&vitreous_core::f64::Solution>,
    start: &ClassStart,
) -> vitreous_core::f64::Solution {
    match prim {
        Primitive::Cylinder(c) => match &start.seeds {
            Some(seeds) => {
                let toward = last.filter(|s| s.is_solved()).map(|s| s.direction);
                c.solve_seeded(eye, p, key, opts, toward, seeds)
            }
            None => c.solve_near(eye, p, key, opts, last),
        },
        Primitive::Cuboid(c) => c.solve(eye, p, key, opts),
        Primitive::Polyhedron(q) => q.solve(eye, p, key, opts),
        Primitive::Sphere(b) => b.solve(eye, p, key, opts),
    }
}
