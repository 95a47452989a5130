use alloc::vec::Vec;

use super::fresnel::{greatest_reflectance_over, least_reflectance_cos, least_reflectance_over};
use super::glass::{Glass, SurfaceHit, planar_path};
use super::path::Path;
use super::plane::Plane;
use super::snell::refract;
use super::solution::Solution;
use crate::classes::{ClassKey, ClassOptions, ClassSet, Pruned};
use crate::{FresnelModel, Interaction, InvalidInput, NoPath, SolveOptions};

/// The face names of a cuboid, by face index `2 axis + (0 for +, 1 for -)`: the local x axis points
/// right, y up, z to the front (the chapter's axes).
pub const FACE_NAMES: [&str; 6] = ["right", "left", "top", "bottom", "front", "back"];

/// The largest number of classes a cuboid enumerates (ids must fit below [`crate::classes::OTHER`]).
pub const MAX_CLASSES: usize = 60_000;

/// An oriented glass box (the chapter's Section 4): a centre, an orthonormal frame, half extents,
/// the glass index and the surrounding medium's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cuboid {
    /// The centre.
    pub center: Vec3,
    /// The local axes, orthonormal.
    pub axes: [Vec3; 3],
    /// The half extents along the axes, `> 0`.
    pub half: [Real; 3],
    /// The index of the glass.
    pub n_glass: Real,
    /// The index of the surrounding medium.
    pub n_medium: Real,
}

impl Cuboid {
    /// A box with the given frame.
    ///
    /// Errors: non-finite input, half extents `<= 0`, a frame that is not orthonormal (within
    /// `1e-4`), indices outside `[1e-3, 1e3]`.
    pub fn new(
        center: Vec3,
        axes: [Vec3; 3],
        half: [Real; 3],
        n_glass: Real,
        n_medium: Real,
    ) -> Result<Self, InvalidInput> {
        super::check::indices(n_glass, n_medium)?;
        if !center.is_finite() || axes.iter().any(|a| !a.is_finite()) || half.iter().any(|h| !h.is_finite()) {
            return Err(InvalidInput::NonFinite);
        }
        if half.iter().any(|&h| !(h > 0.0)) {
            return Err(InvalidInput::BadPrimitive);
        }
        for i in 0..3 {
            if math::abs(axes[i].length() - 1.0) > 1e-4 || math::abs(axes[i].dot(axes[(i + 1) % 3])) > 1e-4 {
                return Err(InvalidInput::BadPrimitive);
            }
        }
        Ok(Self {
            center,
            axes,
            half,
            n_glass,
            n_medium,
        })
    }

    /// An axis-aligned box.
    pub fn axis_aligned(
        center: Vec3,
        half: [Real; 3],
        n_glass: Real,
        n_medium: Real,
    ) -> Result<Self, InvalidInput> {
        Self::new(center, [Vec3::X, Vec3::Y, Vec3::Z], half, n_glass, n_medium)
    }

    /// Face `f` as a plane with its outward normal.
    pub fn face(&self, f: u8) -> Plane {
        let (axis, sign) = face_axis(f);
        let n = sign * self.axes[axis];
        Plane {
            point: self.center + self.half[axis] * n,
            normal: n,
        }
    }

    /// The local coordinates of a point.
    pub fn local(&self, p: Vec3) -> Vec3 {
        let q = p - self.center;
        Vec3::new(q.dot(self.axes[0]), q.dot(self.axes[1]), q.dot(self.axes[2]))
    }

    fn local_dir(&self, d: Vec3) -> Vec3 {
        Vec3::new(d.dot(self.axes[0]), d.dot(self.axes[1]), d.dot(self.axes[2]))
    }

    fn k(&self) -> Real {
        self.n_medium / self.n_glass
    }

    /// `true` when every ray of a class is totally reflected on a face of axis `axis` inside the
    /// glass, for any eye: a side face (not the entry face's axis) with `n_glass / n_medium >= sqrt(2)`.
    fn always_total(&self, entry_axis: usize, axis: usize) -> bool {
        let k = self.k();
        axis != entry_axis && k * k <= 0.5
    }

    /// The label of a class.
    pub fn label(&self, key: &ClassKey) -> alloc::string::String {
        let entry_axis = key.get(0).map(|(f, _)| face_axis(f).0).unwrap_or(0);
        key.label(
            |s| FACE_NAMES.get(s as usize).copied().unwrap_or("?"),
            |i| {
                key.get(i)
                    .is_some_and(|(f, _)| self.always_total(entry_axis, face_axis(f).0))
            },
        )
    }

    /// Every class of a box up to `max_events` events, in the stable order that gives their ids:
    /// the six external reflections, then per entry face (right, left, top, bottom, front, back)
    /// a depth-first walk of the internal events, a class at every node (ending in the glass, or
    /// leaving through the face just met). Inside the glass the ray's hits on each axis alternate
    /// in sign, so after the entry face the next hit on its axis is the opposite face.
    pub fn enumerate(max_events: usize) -> Vec<ClassKey> {
        let max_events = max_events.min(crate::MAX_EVENTS);
        let mut out = Vec::new();
        if max_events == 0 {
            return out;
        }
        for f in 0..6 {
            if let Some(k) = ClassKey::EMPTY.with(f, Interaction::Reflect) {
                out.push(k);
            }
        }
        for f in 0..6u8 {
            let Some(k) = ClassKey::EMPTY.with(f, Interaction::Refract) else {
                continue;
            };
            let (axis, sign) = face_axis(f);
            let mut next = [0i8; 3];
            next[axis] = if sign > 0.0 { -1 } else { 1 };
            walk(k, next, max_events, &mut out);
        }
        out
    }

    /// The classes from `eye`, each with its bound and pruning reason.
    ///
    /// Errors: non-finite eye; [`NoPath::EyeInsideGlass`] when the eye is inside the box.
    pub fn classes(&self, eye: Vec3, opts: &ClassOptions) -> Result<ClassSet, NoPath> {
        if !eye.is_finite() {
            return Err(InvalidInput::NonFinite.into());
        }
        if self.contains(eye) {
            return Err(NoPath::EyeInsideGlass);
        }
        let keys = Self::enumerate(opts.max_events)
            .into_iter()
            .map(|k| (k, k.ends_in_glass()));
        let least = [
            least_reflectance_cos(opts.fresnel, self.n_medium, self.n_glass),
            least_reflectance_cos(opts.fresnel, self.n_glass, self.n_medium),
        ];
        Ok(ClassSet::enumerated(
            keys,
            |k| self.label(k),
            |key, inside| {
                let (max_weight, pruned) = self.bound(eye, key, opts, least);
                (max_weight, pruned.or(opts.prune(inside, max_weight)))
            },
        ))
    }

    /// The ranges, over the face `f` seen from `eye`, of the absolute local components of the eye
    /// ray's unit direction: `(lo, hi)` per axis. Exact for a rectangle: each tangential component
    /// `a / sqrt(a^2 + b^2 + c^2)` is largest at the largest `|a|` and smallest `|b|`.
    fn incident_ranges(&self, eye: Vec3, f: u8) -> ([Real; 3], [Real; 3]) {
        let (axis, sign) = face_axis(f);
        let e = self.local(eye);
        let e = [e.x, e.y, e.z];
        let c = math::abs(sign * self.half[axis] - e[axis]);
        let mut amin = [0.0; 3];
        let mut amax = [0.0; 3];
        for j in 0..3 {
            if j == axis {
                amin[j] = c;
                amax[j] = c;
                continue;
            }
            let (a, b) = (-self.half[j] - e[j], self.half[j] - e[j]);
            amax[j] = math::abs(a).max(math::abs(b));
            amin[j] = if a <= 0.0 && b >= 0.0 {
                0.0
            } else {
                math::abs(a).min(math::abs(b))
            };
        }
        let mut lo = [0.0; 3];
        let mut hi = [0.0; 3];
        for j in 0..3 {
            let others_min: Real = (0..3).filter(|&m| m != j).map(|m| amin[m] * amin[m]).sum();
            let others_max: Real = (0..3).filter(|&m| m != j).map(|m| amax[m] * amax[m]).sum();
            hi[j] = amax[j] / math::sqrt(amax[j] * amax[j] + others_min).max(Real::MIN_POSITIVE);
            lo[j] = amin[j] / math::sqrt(amin[j] * amin[j] + others_max).max(Real::MIN_POSITIVE);
        }
        (lo, hi)
    }

    /// An upper bound of the weight of any ray of the class from `eye`, and a pruning reason when
    /// the class cannot contribute at all. Every event's reflectance is unimodal in its cosine
    /// (`least` holds where it is least, on the way in and on the way out), so over the class's
    /// range of cosines its greatest value is at an end and its least at `least` clamped.
    #[allow(clippy::unnecessary_cast)]
    fn bound(
        &self,
        eye: Vec3,
        key: &ClassKey,
        opts: &ClassOptions,
        least: [Real; 2],
    ) -> (f64, Option<Pruned>) {
        let Some((f0, first)) = key.get(0) else {
            return (1.0, None);
        };
        if self.face(f0).signed_distance(eye) <= 0.0 {
            return (0.0, Some(Pruned::HiddenFace));
        }
        let model = opts.fresnel;
        let (ng, nm) = (self.n_glass, self.n_medium);
        let (lo, hi) = self.incident_ranges(eye, f0);
        let (axis0, _) = face_axis(f0);
        // The least (for a refraction) and the greatest (for a reflection) reflectance over
        // `[lo, hi]`, entering (`inward`) or leaving.
        let least_r = |lo: Real, hi: Real, inward: bool| -> Real {
            let (n1, n2, c) = if inward {
                (nm, ng, least[0])
            } else {
                (ng, nm, least[1])
            };
            least_reflectance_over(model, c, lo, hi, n1, n2)
        };
        let greatest_r = |lo: Real, hi: Real, inward: bool| -> Real {
            let (n1, n2) = if inward { (nm, ng) } else { (ng, nm) };
            greatest_reflectance_over(model, lo, hi, n1, n2)
        };
        if first == Interaction::Reflect {
            let w = if model == FresnelModel::Off {
                1.0
            } else {
                greatest_r(lo[axis0], hi[axis0], true)
            };
            return (w as f64, None);
        }
        // Inside: tangential components scale by k, the entry-axis one follows from the unit length.
        let k = self.k();
        let mut ilo = [0.0; 3];
        let mut ihi = [0.0; 3];
        let (mut t_lo, mut t_hi): (Real, Real) = (0.0, 0.0);
        for j in 0..3 {
            if j != axis0 {
                ilo[j] = (k * lo[j]).min(1.0);
                ihi[j] = (k * hi[j]).min(1.0);
                t_lo += ilo[j] * ilo[j];
                t_hi += ihi[j] * ihi[j];
            }
        }
        ilo[axis0] = math::sqrt((1.0 - t_hi).max(0.0));
        ihi[axis0] = math::sqrt((1.0 - t_lo).max(0.0));
        let cos_crit = if k < 1.0 { math::sqrt(1.0 - k * k) } else { 0.0 };
        // Entering a less dense glass can itself be total.
        if k > 1.0 && hi[axis0] <= math::sqrt((1.0 - 1.0 / (k * k)).max(0.0)) {
            return (0.0, Some(Pruned::ImpossibleForIor));
        }
        let mut w: Real = 1.0 - least_r(lo[axis0], hi[axis0], true);
        let mut in_glass = true;
        let mut pruned = None;
        for (surface, interaction) in key.events().skip(1) {
            let (a, _) = face_axis(surface);
            match interaction {
                Interaction::Reflect => {
                    w *= if model == FresnelModel::Off {
                        1.0
                    } else {
                        greatest_r(ilo[a], ihi[a], !in_glass)
                    }
                }
                Interaction::Refract => {
                    if in_glass && ihi[a] <= cos_crit {
                        pruned = Some(Pruned::ImpossibleForIor);
                    }
                    w *= 1.0 - least_r(ilo[a], ihi[a], !in_glass);
                    in_glass = !in_glass;
                }
            }
        }
        let w = if pruned == Some(Pruned::ImpossibleForIor) {
            0.0
        } else {
            w
        };
        (w as f64, pruned)
    }

    /// The path of a class, for the solvers of [`Path`].
    ///
    /// Errors: [`InvalidInput::ForeignClass`] for a key that is not a box class.
    pub fn path(&self, key: &ClassKey) -> Result<Path, NoPath> {
        planar_path(key, self.n_glass, self.n_medium, |s| {
            (s < 6).then(|| self.face(s))
        })
    }

    /// The virtual vertex of `point` seen from `eye` through the class `key`, on the faces' planes
    /// extended beyond the box (so that a triangle straddling a region boundary keeps its shape; the
    /// per-pixel class mask cuts it). Parallel classes go to the slab equation, the adjacent-face
    /// classes of water to the Fermat chain. [`super::glass::follow`] says whether the ray stays on
    /// the finite faces.
    pub fn solve(&self, eye: Vec3, point: Vec3, key: &ClassKey, opts: &SolveOptions) -> Solution {
        super::glass::solve_planar(self, self.path(key), eye, point, opts)
    }

    /// The chapter's boundary-line search (Section 4.1, Fig. 12): on the entry face `entry`, in the
    /// cross-section through the eye spanned by the entry normal and the normal of the side face
    /// `side`, bisect for the point `P` whose refracted ray meets the side face's plane exactly at
    /// the far edge (the edge `EF` where the side meets the face opposite the entry). The chapter
    /// takes the line through `P` parallel to that edge as the region boundary; the exact boundary
    /// is curved (see the tests). `P` starts at the middle of `A'C'`, `A` on the side's edge. The
    /// cross-section passes through the eye, or, for an eye beyond the face, runs along the face's
    /// nearest edge (the chapter's `AC`), 1e-6 inside it.
    ///
    /// Errors: faces on the same axis, a hidden entry face, a cross-section missing the face.
    pub fn boundary_bisection(
        &self,
        eye: Vec3,
        entry: u8,
        side: u8,
        iterations: u32,
    ) -> Result<Vec3, NoPath> {
        let (a0, s0) = face_axis(entry);
        let (a1, s1) = face_axis(side);
        if entry >= 6 || side >= 6 || a0 == a1 {
            return Err(InvalidInput::ForeignClass.into());
        }
        if self.face(entry).signed_distance(eye) <= 0.0 {
            return Err(NoPath::WrongSide { event: 0 });
        }
        let a2 = 3 - a0 - a1;
        let e = self.local(eye);
        let e = [e.x, e.y, e.z];
        // The cross-section through the eye; where the eye is beyond the face, along its nearest
        // edge (the chapter's edge AC), just inside it.
        let lim = self.half[a2] * (1.0 - 1e-6);
        let along = e[a2].clamp(-lim, lim);
        let at = |s: Real| {
            let mut q = [0.0; 3];
            q[a0] = s0 * self.half[a0];
            q[a1] = s1 * self.half[a1] * (1.0 - 2.0 * s);
            q[a2] = along;
            self.center + q[0] * self.axes[0] + q[1] * self.axes[1] + q[2] * self.axes[2]
        };
        let n_entry = self.face(entry).normal;
        let side_plane = self.face(side);
        let depth_of_edge = 2.0 * self.half[a0];
        // g(s) < 0: the refracted ray meets the side above the edge (AQ < AE).
        let g = |s: Real| -> Real {
            let p = at(s);
            let d = (p - eye).normalize_or_zero();
            let Some(t) = refract(d, n_entry, self.n_medium, self.n_glass) else {
                return Real::INFINITY;
            };
            match side_plane.intersect(p, t) {
                Some(u) if u > 0.0 => (p + u * t - p).dot(-n_entry) - depth_of_edge,
                _ => Real::INFINITY,
            }
        };
        let (mut a, mut c) = (0.0 as Real, 1.0 as Real);
        let mut p = 0.5;
        for _ in 0..iterations {
            p = 0.5 * (a + c);
            let v = g(p);
            if math::abs(v) <= 1e-12 * depth_of_edge {
                break;
            }
            if v < 0.0 {
                a = p;
            } else {
                c = p;
            }
        }
        Ok(at(p))
    }
}

fn walk(key: ClassKey, next: [i8; 3], max_events: usize, out: &mut Vec<ClassKey>) {
    if out.len() >= MAX_CLASSES {
        return;
    }
    // A class ending in the glass at this node.
    out.push(key);
    if key.len() + 1 > max_events {
        return;
    }
    for f in 0..6u8 {
        let (axis, sign) = face_axis(f);
        let s = if sign > 0.0 { 1 } else { -1 };
        if next[axis] != 0 && next[axis] != s {
            continue;
        }
        if let Some(exit) = key.with(f, Interaction::Refract) {
            if out.len() < MAX_CLASSES {
                out.push(exit);
            }
        }
        if key.len() + 2 > max_events {
            continue;
        }
        if let Some(k) = key.with(f, Interaction::Reflect) {
            let mut n = next;
            n[axis] = -s;
            walk(k, n, max_events, out);
        }
    }
}

/// The axis and sign of face `f`.
pub fn face_axis(f: u8) -> (usize, Real) {
    ((f as usize / 2).min(2), if f % 2 == 0 { 1.0 } else { -1.0 })
}

impl Glass for Cuboid {
    fn n_glass(&self) -> Real {
        self.n_glass
    }

    fn n_medium(&self) -> Real {
        self.n_medium
    }

    fn first_hit(&self, o: Vec3, d: Vec3, from: Option<u8>) -> Option<SurfaceHit> {
        let lo = self.local(o);
        let ld = self.local_dir(d);
        let (lo, ld) = ([lo.x, lo.y, lo.z], [ld.x, ld.y, ld.z]);
        let mut best: Option<SurfaceHit> = None;
        for f in 0..6u8 {
            if from == Some(f) {
                continue;
            }
            let (axis, sign) = face_axis(f);
            if ld[axis] == 0.0 {
                continue;
            }
            let t = (sign * self.half[axis] - lo[axis]) / ld[axis];
            if !(t > 0.0) || best.is_some_and(|b| b.t <= t) {
                continue;
            }
            let inside = (0..3).all(|j| {
                j == axis || math::abs(lo[j] + t * ld[j]) <= self.half[j] * (1.0 + 64.0 * Real::EPSILON)
            });
            if inside {
                best = Some(SurfaceHit {
                    t,
                    surface: f,
                    normal: sign * self.axes[axis],
                });
            }
        }
        best
    }

    fn contains(&self, p: Vec3) -> bool {
        let q = self.local(p);
        math::abs(q.x) < self.half[0] && math::abs(q.y) < self.half[1] && math::abs(q.z) < self.half[2]
    }
}
