use alloc::vec::Vec;

use super::fresnel::least_reflectance_cos;
use super::glass::{Glass, SurfaceHit, planar_path};
use super::path::Path;
use super::plane::Plane;
use super::solution::Solution;
use crate::classes::{ClassKey, ClassOptions, ClassSet, Pruned};
use crate::{FresnelModel, Interaction, InvalidInput, MeshError, NoPath, SolveOptions};

/// The most faces a polyhedron has (its planes are held in place, so that it stays `Copy`).
pub const MAX_FACES: usize = 64;

/// The largest number of classes a polyhedron enumerates (ids must fit below
/// [`crate::classes::OTHER`]); past it the depth-first walk stops.
pub const MAX_CLASSES: usize = 60_000;

/// The faces' names in labels: `f0`, `f1`, ... in the order of the planes.
pub const FACE_NAMES: [&str; MAX_FACES] = [
    "f0", "f1", "f2", "f3", "f4", "f5", "f6", "f7", "f8", "f9", "f10", "f11", "f12", "f13", "f14", "f15",
    "f16", "f17", "f18", "f19", "f20", "f21", "f22", "f23", "f24", "f25", "f26", "f27", "f28", "f29", "f30",
    "f31", "f32", "f33", "f34", "f35", "f36", "f37", "f38", "f39", "f40", "f41", "f42", "f43", "f44", "f45",
    "f46", "f47", "f48", "f49", "f50", "f51", "f52", "f53", "f54", "f55", "f56", "f57", "f58", "f59", "f60",
    "f61", "f62", "f63",
];

/// A convex glass polyhedron: the intersection of the half-spaces behind its face planes
/// `{x : (x - p_f) . n_f <= 0}` (outward unit normals), bounded, every plane a face of it.
/// Prisms, gems, wedges; a box is one too, and [`super::cuboid::Cuboid`] is its fast special case.
///
/// A class is a sequence of face events with the cuboid's labels and ids; its path is planar, so
/// it is solved by the stack equation where its unfolded planes are parallel and by the Fermat
/// chain where they are not ([`Path::solve`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Polyhedron {
    planes: [Plane; MAX_FACES],
    faces: u8,
    /// The index of the glass.
    pub n_glass: Real,
    /// The index of the surrounding medium.
    pub n_medium: Real,
    min: Vec3,
    max: Vec3,
    center: Vec3,
}

/// The corners of a polyhedron (each where three or more face planes meet), with the faces that
/// meet there.
#[derive(Clone, Debug, PartialEq)]
pub struct Corner {
    /// The point.
    pub point: Vec3,
    /// Bit `f` set for every face `f` whose plane holds the point.
    pub faces: u64,
}

impl Polyhedron {
    /// The polyhedron of these face planes (their normals point out of the glass and are
    /// normalised here).
    ///
    /// Errors: fewer than 4 or more than [`MAX_FACES`] planes, non-finite input or a zero normal,
    /// indices outside `[1e-3, 1e3]`; [`InvalidInput::BadPrimitive`] when the planes bound no
    /// volume, an unbounded one, or one that a plane does not touch in a face (a redundant plane).
    pub fn new(planes: &[Plane], n_glass: Real, n_medium: Real) -> Result<Self, InvalidInput> {
        super::check::indices(n_glass, n_medium)?;
        if planes.len() < 4 || planes.len() > MAX_FACES {
            return Err(InvalidInput::BadPrimitive);
        }
        let mut out = Self {
            planes: [Plane {
                point: Vec3::ZERO,
                normal: Vec3::Z,
            }; MAX_FACES],
            faces: planes.len() as u8,
            n_glass,
            n_medium,
            min: Vec3::ZERO,
            max: Vec3::ZERO,
            center: Vec3::ZERO,
        };
        for (slot, p) in out.planes.iter_mut().zip(planes) {
            *slot = Plane::new(p.point, p.normal)?;
        }
        // The same plane twice would be two faces in one place (a zero-length event between them).
        let given = out.planes();
        for (i, a) in given.iter().enumerate() {
            for b in &given[i + 1..] {
                let reach = math::abs(a.normal.dot(a.point)).max(math::abs(b.normal.dot(b.point)));
                if a.normal.dot(b.normal) > 1.0 - 1e3 * Real::EPSILON
                    && math::abs(a.signed_distance(b.point))
                        <= 1e3 * Real::EPSILON * reach.max(Real::MIN_POSITIVE)
                {
                    return Err(InvalidInput::BadPrimitive);
                }
            }
        }
        let corners = out.corners();
        if corners.len() < 4 {
            return Err(InvalidInput::BadPrimitive);
        }
        let (mut min, mut max, mut sum) = (corners[0].point, corners[0].point, Vec3::ZERO);
        for c in &corners {
            min = min.min(c.point);
            max = max.max(c.point);
            sum += c.point;
        }
        out.min = min;
        out.max = max;
        out.center = sum / corners.len() as Real;
        let size = (max - min).length();
        // Every plane a face: three corners on it, not on one line (a plane touching at an edge
        // or a corner, or missing the solid, is refused).
        if (0..out.faces as usize).any(|f| !holds_face(&corners, f, size)) {
            return Err(InvalidInput::BadPrimitive);
        }
        // Bounded: every edge line (two planes) is cut to a finite piece by the others. (An
        // unbounded solid with a corner has an unbounded edge.)
        if !(size > 0.0) || !size.is_finite() || !out.edges_bounded() || !out.contains(out.center) {
            return Err(InvalidInput::BadPrimitive);
        }
        Ok(out)
    }

    /// A polyhedron whose planes, bounds and inner point are known valid (a twin of a checked one,
    /// its planes rounded: `new` would judge tiny faces by the rounding).
    #[allow(dead_code)]
    pub(crate) fn trusted(
        planes: &[Plane],
        n_glass: Real,
        n_medium: Real,
        bounds: (Vec3, Vec3),
        center: Vec3,
    ) -> Self {
        let mut out = Self {
            planes: [Plane {
                point: Vec3::ZERO,
                normal: Vec3::Z,
            }; MAX_FACES],
            faces: planes.len().min(MAX_FACES) as u8,
            n_glass,
            n_medium,
            min: bounds.0,
            max: bounds.1,
            center,
        };
        for (slot, p) in out.planes.iter_mut().zip(planes) {
            *slot = *p;
        }
        out
    }

    /// The polyhedron of a closed convex triangle mesh: vertices are welded on a grid of cells of
    /// `tolerance` times the mesh's size (positions that round to one cell are one vertex),
    /// coplanar triangles merged into faces (normals whose cosine is within `tolerance` of 1, an
    /// angle of `sqrt(2 tolerance)`; offsets within `tolerance` of the size). The triangles may
    /// wind either way, all the same way; positions no triangle uses are ignored.
    ///
    /// Errors ([`MeshError`]): no triangles, an index out of range or a non-finite position; an
    /// open mesh (an edge not shared by exactly two triangles), inconsistent winding, a mesh that
    /// is not convex, more than [`MAX_FACES`] faces, or faces that bound no polyhedron.
    pub fn from_mesh(
        positions: &[Vec3],
        triangles: &[[u32; 3]],
        tolerance: Real,
        n_glass: Real,
        n_medium: Real,
    ) -> Result<Self, MeshError> {
        if triangles.is_empty() {
            return Err(MeshError::Empty);
        }
        if triangles.iter().flatten().any(|&i| i as usize >= positions.len())
            || positions.iter().any(|p| !p.is_finite())
            || !(tolerance > 0.0)
            || !tolerance.is_finite()
        {
            return Err(MeshError::BadInput);
        }
        let (mut lo, mut hi) = (
            positions[triangles[0][0] as usize],
            positions[triangles[0][0] as usize],
        );
        for &i in triangles.iter().flatten() {
            lo = lo.min(positions[i as usize]);
            hi = hi.max(positions[i as usize]);
        }
        let size = (hi - lo).length();
        if !(size > 0.0) || !size.is_finite() {
            return Err(MeshError::Flat);
        }
        // Welding: positions on a grid of cells of `tolerance * size`; equal cells are one vertex.
        let cell = tolerance * size;
        let key = |p: Vec3| {
            let q = (p - lo) / cell;
            [
                math::round(q.x) as i64,
                math::round(q.y) as i64,
                math::round(q.z) as i64,
            ]
        };
        let mut order: Vec<u32> = (0..positions.len() as u32).collect();
        order.sort_by_key(|&i| key(positions[i as usize]));
        let mut weld = alloc::vec![0u32; positions.len()];
        let mut welded: Vec<Vec3> = Vec::new();
        let mut last: Option<[i64; 3]> = None;
        for &i in &order {
            let k = key(positions[i as usize]);
            if last != Some(k) {
                welded.push(positions[i as usize]);
                last = Some(k);
            }
            weld[i as usize] = (welded.len() - 1) as u32;
        }
        let tris: Vec<[u32; 3]> = triangles
            .iter()
            .map(|t| t.map(|i| weld[i as usize]))
            .filter(|t| t[0] != t[1] && t[1] != t[2] && t[2] != t[0])
            .collect();
        if tris.is_empty() {
            return Err(MeshError::Flat);
        }
        // Closed and consistently wound: every directed edge once, its reverse once.
        let mut edges: Vec<(u32, u32)> = tris
            .iter()
            .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
            .collect();
        edges.sort_unstable();
        for w in edges.windows(2) {
            if w[0] == w[1] {
                return Err(MeshError::Inconsistent { a: w[0].0, b: w[0].1 });
            }
        }
        for &(a, b) in &edges {
            if edges.binary_search(&(b, a)).is_err() {
                let count = edges.iter().filter(|e| **e == (a, b) || **e == (b, a)).count() as u32;
                return Err(MeshError::Open { a, b, count });
            }
        }
        // Outward: the signed volume's sign says which way the triangles wind.
        let volume: Real = tris
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| welded[i as usize] - lo);
                a.dot(b.cross(c))
            })
            .sum::<Real>()
            / 6.0;
        if !(math::abs(volume) > tolerance * size * size * size) {
            return Err(MeshError::Flat);
        }
        let sign: Real = if volume > 0.0 { 1.0 } else { -1.0 };
        // Faces: triangles grouped by plane, each group's plane from its area-weighted normal.
        struct Group {
            normal: Vec3,
            area_normal: Vec3,
            offset: Real,
            first: Vec3,
        }
        let mut groups: Vec<Group> = Vec::new();
        for t in &tris {
            let [a, b, c] = t.map(|i| welded[i as usize]);
            let an = sign * (b - a).cross(c - a);
            let Some(n) = an.try_normalize() else {
                continue;
            };
            let d = n.dot(a - lo);
            match groups
                .iter_mut()
                .find(|g| g.normal.dot(n) > 1.0 - tolerance && math::abs(g.offset - d) <= tolerance * size)
            {
                Some(g) => g.area_normal += an,
                None => groups.push(Group {
                    normal: n,
                    area_normal: an,
                    offset: d,
                    first: a,
                }),
            }
        }
        if groups.len() > MAX_FACES {
            return Err(MeshError::TooManyFaces(groups.len()));
        }
        let planes: Vec<Plane> = groups
            .iter()
            .map(|g| Plane {
                point: g.first,
                normal: g.area_normal.normalize(),
            })
            .collect();
        // Convex: no vertex of a triangle beyond any face's plane.
        let mut used = alloc::vec![false; welded.len()];
        for &i in tris.iter().flatten() {
            used[i as usize] = true;
        }
        for (f, p) in planes.iter().enumerate() {
            for (v, &x) in welded.iter().enumerate().filter(|(v, _)| used[*v]) {
                if p.signed_distance(x) > tolerance * size {
                    return Err(MeshError::NotConvex {
                        vertex: v as u32,
                        face: f as u32,
                    });
                }
            }
        }
        Self::new(&planes, n_glass, n_medium).map_err(MeshError::Invalid)
    }

    /// The number of faces.
    pub fn faces(&self) -> usize {
        self.faces as usize
    }

    /// The face planes, outward normals.
    pub fn planes(&self) -> &[Plane] {
        &self.planes[..self.faces as usize]
    }

    /// Face `f` as a plane with its outward normal.
    pub fn face(&self, f: u8) -> Plane {
        self.planes[(f as usize).min(self.faces as usize - 1)]
    }

    /// The axis-aligned bounds `(min, max)` of the solid.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        (self.min, self.max)
    }

    /// The mean of the corners: a point inside.
    pub fn center(&self) -> Vec3 {
        self.center
    }

    /// The corners: every point where three planes meet that no plane excludes (within rounding),
    /// each once, with the faces through it.
    pub fn corners(&self) -> Vec<Corner> {
        corners_of(self.planes())
    }

    /// This polyhedron cut by `plane` (its normal pointing away from what is kept): the part behind
    /// it. Faces the cut removes whole are dropped; a plane that misses the solid leaves it as it
    /// is. A gem is a box cut by its facets' planes.
    ///
    /// Errors: a non-finite plane or a zero normal; [`InvalidInput::BadPrimitive`] when nothing is
    /// left, or more than [`MAX_FACES`] faces would be.
    pub fn cut(&self, plane: Plane) -> Result<Self, InvalidInput> {
        let plane = Plane::new(plane.point, plane.normal)?;
        if self.faces() >= MAX_FACES {
            return Err(InvalidInput::BadPrimitive);
        }
        let mut planes: Vec<Plane> = self.planes().to_vec();
        planes.push(plane);
        let corners = corners_of(&planes);
        let (lo, hi) = corners.iter().fold((self.max, self.min), |(lo, hi), c| {
            (lo.min(c.point), hi.max(c.point))
        });
        let size = (hi - lo).length();
        if corners.len() < 4 || !(size > 0.0) {
            return Err(InvalidInput::BadPrimitive);
        }
        let kept: Vec<Plane> = planes
            .iter()
            .enumerate()
            .filter(|(f, _)| holds_face(&corners, *f, size))
            .map(|(_, p)| *p)
            .collect();
        Self::new(&kept, self.n_glass, self.n_medium)
    }

    /// Each face's corners in order around its outward normal (counter-clockwise seen from
    /// outside), for drawing and display meshes.
    pub fn face_polygons(&self) -> Vec<Vec<Vec3>> {
        let corners = self.corners();
        (0..self.faces())
            .map(|f| {
                let n = self.planes[f].normal;
                let mut on: Vec<Vec3> = corners
                    .iter()
                    .filter(|c| c.faces & (1 << f) != 0)
                    .map(|c| c.point)
                    .collect();
                let mid = on.iter().fold(Vec3::ZERO, |a, &b| a + b) / on.len().max(1) as Real;
                let (u, v) = n.any_orthonormal_pair();
                on.sort_by(|a, b| {
                    let (pa, pb) = (*a - mid, *b - mid);
                    let ta = math::atan2(pa.dot(v), pa.dot(u));
                    let tb = math::atan2(pb.dot(v), pb.dot(u));
                    ta.partial_cmp(&tb).unwrap_or(core::cmp::Ordering::Equal)
                });
                on
            })
            .collect()
    }

    fn edges_bounded(&self) -> bool {
        let planes = self.planes();
        for i in 0..planes.len() {
            for j in i + 1..planes.len() {
                let u = planes[i].normal.cross(planes[j].normal);
                if !(u.length() > 1e-12) {
                    continue;
                }
                // A point on both planes: the least-norm solution of the two plane equations.
                let (ni, nj) = (planes[i].normal, planes[j].normal);
                let (di, dj) = (ni.dot(planes[i].point), nj.dot(planes[j].point));
                let p0 = (di * nj.cross(u) + dj * u.cross(ni)) / u.length_squared();
                let (mut lo, mut hi) = (Real::NEG_INFINITY, Real::INFINITY);
                for (k, p) in planes.iter().enumerate() {
                    if k == i || k == j {
                        continue;
                    }
                    let den = p.normal.dot(u);
                    let num = -p.signed_distance(p0);
                    if den > 0.0 {
                        hi = hi.min(num / den);
                    } else if den < 0.0 {
                        lo = lo.max(num / den);
                    } else if num < 0.0 {
                        lo = Real::INFINITY;
                    }
                }
                if lo < hi && (lo == Real::NEG_INFINITY || hi == Real::INFINITY) {
                    return false;
                }
            }
        }
        true
    }

    /// The label of a class: its faces' names and events, as the cuboid's (`f1>r(f0)>f2`).
    pub fn label(&self, key: &ClassKey) -> alloc::string::String {
        key.label(|s| FACE_NAMES.get(s as usize).copied().unwrap_or("?"), |_| false)
    }

    /// Every class of a polyhedron of `faces` faces up to `max_events` events, in the stable order
    /// that gives their ids: the external reflections, then per entry face a depth-first walk of
    /// the internal events, a class at every node (ending in the glass, or leaving through the
    /// face just met). Inside a convex solid a ray leaving a face meets any other face next, never
    /// the same one. At most [`MAX_CLASSES`].
    pub fn enumerate(faces: usize, max_events: usize) -> Vec<ClassKey> {
        let max_events = max_events.min(crate::MAX_EVENTS);
        let faces = faces.min(MAX_FACES) as u8;
        let mut out = Vec::new();
        if max_events == 0 {
            return out;
        }
        for f in 0..faces {
            if let Some(k) = ClassKey::EMPTY.with(f, Interaction::Reflect) {
                out.push(k);
            }
        }
        for f in 0..faces {
            if let Some(k) = ClassKey::EMPTY.with(f, Interaction::Refract) {
                walk(k, f, faces, max_events, &mut out);
            }
        }
        out
    }

    /// The number of classes [`Polyhedron::enumerate`] lists for `faces` faces to `events` events.
    pub fn class_count(faces: usize, events: usize) -> u64 {
        let f = faces.min(MAX_FACES) as u64;
        // Classes at and below a node of `len` events inside the glass (saturating: the count
        // only has to be compared with MAX_CLASSES).
        fn below(f: u64, len: usize, max: usize) -> u64 {
            let mut n: u64 = 1;
            if len < max {
                let deeper = if len + 2 <= max { below(f, len + 1, max) } else { 0 };
                n = n.saturating_add((f - 1).saturating_mul(deeper.saturating_add(1)));
            }
            n
        }
        if events == 0 || f == 0 {
            return 0;
        }
        f.saturating_add(f.saturating_mul(below(f, 1, events.min(crate::MAX_EVENTS))))
    }

    /// The deepest listing, at most `max_events`, whose classes fit [`MAX_CLASSES`] (as a
    /// polyhedron, a box's six faces: 6 events; a prism's five: 7; a gem of 33 faces: 3).
    pub fn listing_depth(faces: usize, max_events: usize) -> usize {
        (1..=max_events.min(crate::MAX_EVENTS))
            .take_while(|&d| Self::class_count(faces, d) <= MAX_CLASSES as u64)
            .last()
            .unwrap_or(0)
    }

    /// The classes from `eye`, each with its bound and pruning reason: an entry face the eye is
    /// behind is hidden; the bound is the product of the events' largest weights (a refraction
    /// `1 - R` at its least reflectance over all angles, a reflection 1: total reflection is
    /// possible). With many faces the listing stops at [`Polyhedron::listing_depth`] (a gem of
    /// 33 facets: 3 events); deeper classes are found where they carry light (the renderer's grid
    /// of exact rays).
    ///
    /// Errors: non-finite eye; [`NoPath::EyeInsideGlass`].
    pub fn classes(&self, eye: Vec3, opts: &ClassOptions) -> Result<ClassSet, NoPath> {
        if !eye.is_finite() {
            return Err(InvalidInput::NonFinite.into());
        }
        if self.contains(eye) {
            return Err(NoPath::EyeInsideGlass);
        }
        let (ng, nm) = (self.n_glass, self.n_medium);
        let model = opts.fresnel;
        let least_r = |n1: Real, n2: Real| {
            if model == FresnelModel::Off {
                0.0
            } else {
                super::fresnel::reflectance(model, least_reflectance_cos(model, n1, n2), n1, n2)
            }
        };
        let (t_in, t_out) = (1.0 - least_r(nm, ng), 1.0 - least_r(ng, nm));
        let keys = Self::enumerate(self.faces(), Self::listing_depth(self.faces(), opts.max_events))
            .into_iter()
            .map(|k| (k, k.ends_in_glass()));
        Ok(ClassSet::enumerated(
            keys,
            |k| self.label(k),
            |key, inside| {
                let Some((f0, _)) = key.get(0) else {
                    return (1.0, None);
                };
                if self.face(f0).signed_distance(eye) <= 0.0 {
                    return (0.0, Some(Pruned::HiddenFace));
                }
                let mut w: Real = 1.0;
                let mut in_glass = false;
                for (_, interaction) in key.events() {
                    if interaction == Interaction::Refract {
                        w *= if in_glass { t_out } else { t_in };
                        in_glass = !in_glass;
                    }
                }
                let w = w as f64;
                (w, opts.prune(inside, w))
            },
        ))
    }

    /// The path of a class, for the solvers of [`Path`].
    ///
    /// Errors: [`InvalidInput::ForeignClass`] for a key with a face the polyhedron lacks.
    pub fn path(&self, key: &ClassKey) -> Result<Path, NoPath> {
        planar_path(key, self.n_glass, self.n_medium, |s| {
            ((s as usize) < self.faces()).then(|| self.planes[s as usize])
        })
    }

    /// The virtual vertex of `point` seen from `eye` through the class `key`, on the faces' planes
    /// extended beyond the solid (as [`super::cuboid::Cuboid::solve`]); [`super::glass::follow`]
    /// says whether the ray stays on the finite faces.
    pub fn solve(&self, eye: Vec3, point: Vec3, key: &ClassKey, opts: &SolveOptions) -> Solution {
        super::glass::solve_planar(self, self.path(key), eye, point, opts)
    }
}

/// The corners of the solid behind `planes` (see [`Polyhedron::corners`]).
fn corners_of(planes: &[Plane]) -> Vec<Corner> {
    // Rounding of a corner scales with the planes' distances from the origin (not with their
    // reference points, which may lie anywhere on them).
    let scale = planes
        .iter()
        .map(|p| math::abs(p.normal.dot(p.point)))
        .fold(0.0 as Real, |a, b| a.max(b));
    let eps = 1e3 * Real::EPSILON * scale;
    let mut out: Vec<Corner> = Vec::new();
    for i in 0..planes.len() {
        for j in i + 1..planes.len() {
            for k in j + 1..planes.len() {
                let Some(x) = meet(&planes[i], &planes[j], &planes[k]) else {
                    continue;
                };
                if planes.iter().any(|p| p.signed_distance(x) > eps) {
                    continue;
                }
                let faces = planes
                    .iter()
                    .enumerate()
                    .filter(|(_, p)| math::abs(p.signed_distance(x)) <= eps)
                    .fold(0u64, |m, (f, _)| m | (1 << f));
                match out.iter_mut().find(|c| (c.point - x).length() <= eps) {
                    Some(c) => c.faces |= faces,
                    None => out.push(Corner { point: x, faces }),
                }
            }
        }
    }
    out
}

/// Whether plane `f` holds a face of the solid: three of its corners on it, not on one line.
fn holds_face(corners: &[Corner], f: usize, size: Real) -> bool {
    let on: Vec<Vec3> = corners
        .iter()
        .filter(|c| c.faces & (1 << f) != 0)
        .map(|c| c.point)
        .collect();
    on.len() >= 3
        && on.iter().any(|&c| {
            on.iter()
                .any(|&d| (c - on[0]).cross(d - on[0]).length() > 1e-9 * size * size)
        })
}

/// The point on three planes, `None` where they do not meet in one point.
fn meet(a: &Plane, b: &Plane, c: &Plane) -> Option<Vec3> {
    let (na, nb, nc) = (a.normal, b.normal, c.normal);
    let det = na.dot(nb.cross(nc));
    if !(math::abs(det) > 1e-9) {
        return None;
    }
    let (da, db, dc) = (na.dot(a.point), nb.dot(b.point), nc.dot(c.point));
    let x = (da * nb.cross(nc) + db * nc.cross(na) + dc * na.cross(nb)) / det;
    x.is_finite().then_some(x)
}

fn walk(key: ClassKey, last: u8, faces: u8, max_events: usize, out: &mut Vec<ClassKey>) {
    if out.len() >= MAX_CLASSES {
        return;
    }
    out.push(key);
    if key.len() + 1 > max_events {
        return;
    }
    for f in (0..faces).filter(|&f| f != last) {
        if let Some(exit) = key.with(f, Interaction::Refract) {
            if out.len() < MAX_CLASSES {
                out.push(exit);
            }
        }
        if key.len() + 2 > max_events {
            continue;
        }
        if let Some(k) = key.with(f, Interaction::Reflect) {
            walk(k, f, faces, max_events, out);
        }
    }
}

impl Glass for Polyhedron {
    fn n_glass(&self) -> Real {
        self.n_glass
    }

    fn n_medium(&self) -> Real {
        self.n_medium
    }

    /// The ray's interval inside every half-space, `[t_in, t_out]`: a ray from outside meets the
    /// face that sets `t_in`, one from inside (or from a face into the glass) the face that sets
    /// `t_out`. The face the ray starts on counts at `t = 0` exactly.
    fn first_hit(&self, o: Vec3, d: Vec3, from: Option<u8>) -> Option<SurfaceHit> {
        let (mut t_in, mut t_out) = (Real::NEG_INFINITY, Real::INFINITY);
        let (mut f_in, mut f_out) = (0u8, 0u8);
        for (f, p) in self.planes().iter().enumerate() {
            let den = d.dot(p.normal);
            // The face the ray starts on: on it exactly.
            let num = if from == Some(f as u8) {
                0.0
            } else {
                -p.signed_distance(o)
            };
            if den == 0.0 {
                if num < 0.0 {
                    return None;
                }
                continue;
            }
            let t = num / den;
            if den < 0.0 {
                if t > t_in {
                    t_in = t;
                    f_in = f as u8;
                }
            } else if t < t_out {
                t_out = t;
                f_out = f as u8;
            }
        }
        // Within 64 ulp of an edge the ray still meets the solid (as `glass_lib.wgsl`'s `poly_hit`).
        if t_in > t_out + 64.0 * Real::EPSILON * math::abs(t_out) {
            return None;
        }
        let (t, f) = if t_in > 0.0 && Some(f_in) != from {
            (t_in, f_in)
        } else if t_out > 0.0 && t_out.is_finite() && Some(f_out) != from {
            (t_out, f_out)
        } else {
            return None;
        };
        Some(SurfaceHit {
            t,
            surface: f,
            normal: self.planes[f as usize].normal,
        })
    }

    fn contains(&self, p: Vec3) -> bool {
        self.planes().iter().all(|pl| pl.signed_distance(p) < 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn prism() -> Polyhedron {
        // An equilateral prism along z, unit edges, its base face down (y = 0).
        let s = math::sqrt(3.0) / 2.0;
        let planes = [
            Plane::new(Vec3::new(0.0, 0.0, 0.0), -Vec3::Y).unwrap(),
            Plane::new(Vec3::new(0.5, 0.0, 0.0), Vec3::new(s, 0.5, 0.0)).unwrap(),
            Plane::new(Vec3::new(-0.5, 0.0, 0.0), Vec3::new(-s, 0.5, 0.0)).unwrap(),
            Plane::new(Vec3::new(0.0, 0.0, 1.0), Vec3::Z).unwrap(),
            Plane::new(Vec3::new(0.0, 0.0, -1.0), -Vec3::Z).unwrap(),
        ];
        Polyhedron::new(&planes, 1.5, 1.0).unwrap()
    }

    #[test]
    fn a_prism_has_six_corners_and_its_faces_are_polygons() {
        let p = prism();
        assert_eq!(p.corners().len(), 6);
        let sides: Vec<usize> = p.face_polygons().iter().map(|f| f.len()).collect();
        assert_eq!(sides, alloc::vec![4, 4, 4, 3, 3]);
        assert!(p.contains(p.center()));
    }

    #[test]
    fn open_unbounded_and_redundant_planes_are_refused() {
        let mut planes: Vec<Plane> = prism().planes().to_vec();
        // Without a cap the prism is infinite along z.
        assert_eq!(
            Polyhedron::new(&planes[..4], 1.5, 1.0).err(),
            Some(InvalidInput::BadPrimitive)
        );
        // A plane outside the solid touches no face.
        planes.push(Plane::new(Vec3::new(0.0, 5.0, 0.0), Vec3::Y).unwrap());
        assert_eq!(
            Polyhedron::new(&planes, 1.5, 1.0).err(),
            Some(InvalidInput::BadPrimitive)
        );
    }

    #[test]
    fn first_hit_enters_and_leaves_through_the_right_faces() {
        let p = prism();
        let o = Vec3::new(0.0, 0.3, 5.0);
        let h = p.first_hit(o, -Vec3::Z, None).unwrap();
        assert_eq!(h.surface, 3);
        assert!((h.t - 4.0).abs() < 1e-5);
        let inside = o - h.t * Vec3::Z;
        let out = p.first_hit(inside, -Vec3::Z, Some(3)).unwrap();
        assert_eq!(out.surface, 4);
        assert!((out.t - 2.0).abs() < 1e-5);
        // An external reflection leaves the solid for good.
        assert!(p.first_hit(inside, Vec3::Z, Some(3)).is_none());
        assert!(p.first_hit(Vec3::new(3.0, 3.0, 5.0), -Vec3::Z, None).is_none());
    }

    #[test]
    fn a_prism_at_minimum_deviation_bends_light_by_the_textbook_angle() {
        // Apex 60 degrees, n = 1.5: the symmetric ray runs parallel to the base inside and is
        // deviated by 2 asin(n sin 30) - 60 degrees = 37.18 degrees.
        let p = prism();
        let i = (0.75 as Real).asin();
        let (y, half_w) = (0.3, 0.5 - 0.3 * 0.5 / (math::sqrt(3.0) / 2.0));
        let (a, b) = (Vec3::new(-half_w, y, 0.2), Vec3::new(half_w, y, 0.2));
        let tilt = i - core::f64::consts::FRAC_PI_6 as Real;
        let d_in = Vec3::new(math::cos(tilt), math::sin(tilt), 0.0);
        let d_out = Vec3::new(math::cos(tilt), -math::sin(tilt), 0.0);
        let (eye, point) = (a - 10.0 * d_in, b + 10.0 * d_out);
        let key = ClassKey::from_events(&[(2, Interaction::Refract), (1, Interaction::Refract)]).unwrap();
        let s = p.solve(eye, point, &key, &SolveOptions::default());
        assert!(s.is_solved());
        let tol = 1e3 * Real::EPSILON;
        assert!((s.direction - d_in).length() < tol, "{:?}", s.direction);
        let deviation = s.direction.dot(d_out).min(1.0).acos();
        let expected = 2.0 * i - core::f64::consts::FRAC_PI_3 as Real;
        assert!(
            math::abs(deviation - expected) < tol,
            "{deviation} against {expected}"
        );
        // The virtual vertex is on the eye ray at the path's length, 20 + |AB|.
        let length = 20.0 + 2.0 * half_w;
        assert!((s.virtual_vertex - (eye + length * d_in)).length() < 1e2 * tol * length);
        // Traced forward with exact Snell, the eye ray takes the class and meets the point.
        let f = super::super::glass::follow(&p, &key, eye, s.direction, FresnelModel::Off).unwrap();
        assert!(f.traced.relative_miss(point, eye) < tol);
    }

    /// A closed mesh of the prism: two triangles per side, one per cap, wound outward.
    fn prism_mesh() -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let s = math::sqrt(3.0) / 2.0;
        let ring = [
            Vec3::new(-0.5, 0.0, 0.0),
            Vec3::new(0.5, 0.0, 0.0),
            Vec3::new(0.0, s, 0.0),
        ];
        let mut pos: Vec<Vec3> = ring.iter().map(|p| *p - Vec3::Z).collect();
        pos.extend(ring.iter().map(|p| *p + Vec3::Z));
        let mut tris = alloc::vec![[0, 2, 1], [3, 4, 5]];
        for k in 0..3u32 {
            let j = (k + 1) % 3;
            tris.push([k, j, j + 3]);
            tris.push([k, j + 3, k + 3]);
        }
        (pos, tris)
    }

    #[test]
    fn a_closed_convex_mesh_is_a_polyhedron_and_others_say_why_not() {
        let (pos, tris) = prism_mesh();
        let p = Polyhedron::from_mesh(&pos, &tris, 1e-6, 1.5, 1.0).unwrap();
        assert_eq!(p.faces(), 5);
        let (lo, hi) = p.bounds();
        assert!(
            (lo - Vec3::new(-0.5, 0.0, -1.0)).length() < 1e-5
                && (hi - Vec3::new(0.5, 0.866_025, 1.0)).length() < 1e-5
        );
        // Wound the other way: the same solid.
        let flipped: Vec<[u32; 3]> = tris.iter().map(|t| [t[0], t[2], t[1]]).collect();
        assert_eq!(
            Polyhedron::from_mesh(&pos, &flipped, 1e-6, 1.5, 1.0)
                .unwrap()
                .faces(),
            5
        );
        // Split vertices (a flat-shaded export) are welded.
        let mut split_pos = Vec::new();
        let mut split_tris = Vec::new();
        for t in &tris {
            let base = split_pos.len() as u32;
            split_pos.extend(t.iter().map(|&i| pos[i as usize]));
            split_tris.push([base, base + 1, base + 2]);
        }
        assert_eq!(
            Polyhedron::from_mesh(&split_pos, &split_tris, 1e-6, 1.5, 1.0)
                .unwrap()
                .faces(),
            5
        );
        // Without a cap it is open.
        assert!(matches!(
            Polyhedron::from_mesh(&pos, &tris[1..], 1e-6, 1.5, 1.0),
            Err(MeshError::Open { .. })
        ));
        // One side's triangle wound the wrong way.
        let mut bad = tris.clone();
        bad[2] = [bad[2][0], bad[2][2], bad[2][1]];
        assert!(matches!(
            Polyhedron::from_mesh(&pos, &bad, 1e-6, 1.5, 1.0),
            Err(MeshError::Inconsistent { .. })
        ));
        // A bipyramid is convex; with its lower apex pushed up past the equator it is dented.
        let s3 = math::sqrt(3.0) / 2.0;
        let mut bi = alloc::vec![
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(-0.5, s3, 0.0),
            Vec3::new(-0.5, -s3, 0.0),
            Vec3::new(0.0, 0.0, 1.0),
            Vec3::new(0.0, 0.0, -1.0),
        ];
        let bt = [[0, 1, 3], [1, 2, 3], [2, 0, 3], [1, 0, 4], [2, 1, 4], [0, 2, 4]];
        assert_eq!(
            Polyhedron::from_mesh(&bi, &bt, 1e-6, 1.5, 1.0).unwrap().faces(),
            6
        );
        bi[4].z = 0.5;
        assert!(matches!(
            Polyhedron::from_mesh(&bi, &bt, 1e-6, 1.5, 1.0),
            Err(MeshError::NotConvex { .. })
        ));
        assert_eq!(
            Polyhedron::from_mesh(&[], &[], 1e-6, 1.5, 1.0).err(),
            Some(MeshError::Empty)
        );
    }

    #[test]
    fn a_cut_adds_a_face_and_drops_the_faces_it_removes() {
        let p = prism();
        // The apex edge cut off: a sixth face.
        let q = p
            .cut(Plane::new(Vec3::new(0.0, 0.6, 0.0), Vec3::Y).unwrap())
            .unwrap();
        assert_eq!(q.faces(), 6);
        assert_eq!(q.corners().len(), 8);
        // A plane beyond the solid cuts nothing.
        assert_eq!(
            p.cut(Plane::new(Vec3::new(0.0, 5.0, 0.0), Vec3::Y).unwrap())
                .unwrap()
                .faces(),
            5
        );
        // A cut through the whole of the +z cap's side: the cap goes, the cut plane is its face.
        let r = p
            .cut(Plane::new(Vec3::new(0.0, 0.0, 0.5), Vec3::Z).unwrap())
            .unwrap();
        assert_eq!(r.faces(), 5);
        assert!((r.bounds().1.z - 0.5).abs() < 1e-5);
        // Nothing left.
        assert!(
            p.cut(Plane::new(Vec3::new(0.0, -1.0, 0.0), Vec3::Y).unwrap())
                .is_err()
        );
    }

    #[test]
    fn the_enumeration_counts_every_face_sequence() {
        // F external reflections; per entry face N(1) with N(L) = 1 + (F - 1)(1 + N(L + 1)).
        let keys = Polyhedron::enumerate(5, 4);
        assert_eq!(keys.len(), 5 + 5 * 105);
        assert_eq!(Polyhedron::class_count(5, 4), keys.len() as u64);
        for (f, d) in [(4, 3), (6, 5), (9, 2)] {
            assert_eq!(
                Polyhedron::class_count(f, d),
                Polyhedron::enumerate(f, d).len() as u64
            );
        }
        assert_eq!(Polyhedron::listing_depth(33, 4), 3);
        assert_eq!(Polyhedron::listing_depth(5, 4), 4);
        assert_eq!(Polyhedron::listing_depth(6, 16), 6);
        assert_eq!(Polyhedron::listing_depth(5, 16), 7);
        assert!(Polyhedron::class_count(64, 16) > MAX_CLASSES as u64);
        let mut sorted = keys.clone();
        sorted.sort();
        sorted.dedup();
        assert_eq!(sorted.len(), keys.len());
    }
}
