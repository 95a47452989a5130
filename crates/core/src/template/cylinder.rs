use alloc::vec::Vec;

use super::glass::{Glass, SurfaceHit, planar_path};
use super::path::Path;
use super::plane::Plane;
use super::rings::{self, Rings, Step};
use super::shoot::{SEED_GRID, Seeds, shoot};
use super::snell::{reflect, refract};
use super::solution::Solution;
use super::sphere::{quadric_hit, quadric_roots};
use super::trace::Traced;
use crate::classes::{ClassKey, ClassOptions, ClassSet, Pruned};
use crate::{FresnelModel, Interaction, InvalidInput, MAX_EVENTS, NoPath, SolveOptions, Status};

/// The outer wall.
pub const OUTER: u8 = 0;
/// The inner wall of a hollow cylinder.
pub const INNER: u8 = 1;
/// The top (a disc, or the rim of a hollow one).
pub const TOP: u8 = 2;
/// The bottom face.
pub const BOTTOM: u8 = 3;
/// The floor of a drinking glass's cup (the top of its solid bottom).
pub const FLOOR: u8 = 4;
/// The surface names, by index.
pub const SURFACE_NAMES: [&str; 5] = ["outer", "inner", "top", "bottom", "floor"];

/// The samples of the impact parameter per cross-section solve (see [`Rings::solve`]).
pub const SAMPLES: usize = 48;

/// The wall of a hollow cylinder: its thickness `W`, and the thickness of a solid bottom (0: a tube,
/// open at both ends).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wall {
    /// The wall thickness, `0 < W < radius`.
    pub thickness: Real,
    /// The solid bottom's thickness, `0 <= B < height`.
    pub bottom: Real,
}

/// A glass cylinder of finite height about any axis: solid, or hollow (a drinking glass).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cylinder {
    /// The centre of the bottom face.
    pub base: Vec3,
    /// The unit axis, from the bottom to the top.
    pub axis: Vec3,
    /// The height, `> 0`.
    pub height: Real,
    /// The outer radius, `> 0`.
    pub radius: Real,
    /// `None` for a solid cylinder.
    pub wall: Option<Wall>,
    /// The index of the glass.
    pub n_glass: Real,
    /// The index of the surrounding medium (also inside the cup).
    pub n_medium: Real,
}

/// The cross-section of a solved wall path, in the plane perpendicular to the axis: the axis at the
/// origin, the eye at `(D, 0)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CrossSection {
    /// The eye.
    pub eye: Vec2,
    /// The hits, in order.
    pub hits: [Vec2; MAX_EVENTS],
    /// How many hits.
    pub count: usize,
    /// The point.
    pub point: Vec2,
    /// The horizontal unit direction of the eye ray.
    pub direction: Vec2,
}

impl Cylinder {
    /// A cylinder. Errors: non-finite input, a zero axis, dimensions out of range, indices outside
    /// `[1e-3, 1e3]`.
    pub fn new(
        base: Vec3,
        axis: Vec3,
        height: Real,
        radius: Real,
        wall: Option<Wall>,
        n_glass: Real,
        n_medium: Real,
    ) -> Result<Self, InvalidInput> {
        super::check::indices(n_glass, n_medium)?;
        if !base.is_finite() || !axis.is_finite() {
            return Err(InvalidInput::NonFinite);
        }
        let axis = axis.normalize_or_zero();
        if axis == Vec3::ZERO {
            return Err(InvalidInput::ZeroNormal);
        }
        super::check::length(height)?;
        super::check::length(radius)?;
        if let Some(w) = wall {
            super::check::length(w.thickness)?;
            if !w.bottom.is_finite() {
                return Err(InvalidInput::NonFinite);
            }
            let fits = w.thickness < radius && w.bottom >= 0.0 && w.bottom < height;
            if !fits {
                return Err(InvalidInput::BadPrimitive);
            }
        }
        Ok(Self {
            base,
            axis,
            height,
            radius,
            wall,
            n_glass,
            n_medium,
        })
    }

    /// The inner radius (0 for a solid cylinder).
    pub fn inner_radius(&self) -> Real {
        self.wall.map_or(0.0, |w| self.radius - w.thickness)
    }

    fn bottom(&self) -> Real {
        self.wall.map_or(0.0, |w| w.bottom)
    }

    fn rings(&self, c: Real) -> Rings {
        let eff = |n: Real| math::sqrt((n * n - c * c).max(0.0));
        Rings {
            radii: [self.radius, self.inner_radius()],
            count: if self.wall.is_some() { 2 } else { 1 },
            indices: [eff(self.n_medium), eff(self.n_glass), eff(self.n_medium)],
        }
    }

    fn real_indices(&self) -> [Real; 3] {
        [self.n_medium, self.n_glass, self.n_medium]
    }

    /// A flat face as a plane with its outward normal (`None` for the walls, and for the floor of a
    /// cylinder without a solid bottom).
    pub fn cap(&self, s: u8) -> Option<Plane> {
        match s {
            TOP => Some(Plane {
                point: self.base + self.height * self.axis,
                normal: self.axis,
            }),
            BOTTOM => Some(Plane {
                point: self.base,
                normal: -self.axis,
            }),
            FLOOR if self.bottom() > 0.0 => Some(Plane {
                point: self.base + self.bottom() * self.axis,
                normal: self.axis,
            }),
            _ => None,
        }
    }

    /// The label of a class.
    pub fn label(&self, key: &ClassKey) -> alloc::string::String {
        key.label(
            |s| SURFACE_NAMES.get(s as usize).copied().unwrap_or("?"),
            |_| false,
        )
    }

    /// Every class up to `max_events`, in the stable order that gives their ids, with `true` for
    /// those that end inside the outer wall: first the wall classes ([`rings::enumerate`]), then the
    /// cap classes, which stay between two parallel flat faces (top and bottom; floor and bottom
    /// for a drinking glass). Paths that mix walls and caps ([`is_mixed`]) are not enumerated:
    /// there are too many of them to list (the classifier reports them as
    /// [`crate::classes::OTHER`]); a program finds the ones a view shows by classifying its eye
    /// rays, and solves them with [`Cylinder::solve_seeded`] (the renderer's deep-class search).
    pub fn enumerate(&self, max_events: usize) -> Vec<(ClassKey, bool)> {
        let max_events = max_events.min(MAX_EVENTS);
        let mut out = rings::enumerate(if self.wall.is_some() { 2 } else { 1 }, max_events);
        let mut pairs: Vec<(u8, u8)> = alloc::vec![(TOP, BOTTOM), (BOTTOM, TOP)];
        if self.bottom() > 0.0 {
            pairs.push((FLOOR, BOTTOM));
            pairs.push((BOTTOM, FLOOR));
        }
        for (near, far) in pairs {
            if let Some(k) = ClassKey::EMPTY.with(near, Interaction::Reflect) {
                if !out.iter().any(|(x, _)| *x == k) {
                    out.push((k, false));
                }
            }
            let Some(mut k) = ClassKey::EMPTY.with(near, Interaction::Refract) else {
                continue;
            };
            out.push((k, true));
            let faces = [far, near];
            let mut i = 0;
            while k.len() < max_events {
                let f = faces[i % 2];
                if let Some(exit) = k.with(f, Interaction::Refract) {
                    out.push((exit, false));
                }
                match k.with(f, Interaction::Reflect) {
                    Some(r) if r.len() < max_events => {
                        k = r;
                        out.push((k, true));
                    }
                    _ => break,
                }
                i += 1;
            }
        }
        out
    }

    fn local(&self, p: Vec3) -> (Vec3, Real) {
        let q = p - self.base;
        let z = q.dot(self.axis);
        (q - z * self.axis, z)
    }

    /// The classes from `eye`. The bound of a class is the product of its refractions' largest
    /// transmittance over all angles ([`super::fresnel::least_reflectance_cos`]) and 1 per reflection.
    ///
    /// Errors: non-finite eye; [`NoPath::EyeInsideGlass`] inside the glass or the cup.
    #[allow(clippy::unnecessary_cast)]
    pub fn classes(&self, eye: Vec3, opts: &ClassOptions) -> Result<ClassSet, NoPath> {
        if !eye.is_finite() {
            return Err(InvalidInput::NonFinite.into());
        }
        if self.encloses(eye) {
            return Err(NoPath::EyeInsideGlass);
        }
        let (h, z) = self.local(eye);
        let outside_footprint = h.length() > self.radius;
        let t = if opts.fresnel == FresnelModel::Off {
            1.0
        } else {
            let least = super::fresnel::least_reflectance_cos(opts.fresnel, self.n_medium, self.n_glass);
            1.0 - super::fresnel::reflectance(opts.fresnel, least, self.n_medium, self.n_glass)
        };
        Ok(ClassSet::enumerated(
            self.enumerate(opts.max_events),
            |k| self.label(k),
            |key, inside| {
                let refractions = key.events().filter(|e| e.1 == Interaction::Refract).count();
                let max_weight = (0..refractions).fold(1.0f64, |w, _| w * t as f64);
                let first = key.get(0).map_or(OUTER, |e| e.0);
                let visible = match first {
                    TOP => z > self.height,
                    BOTTOM => z < 0.0,
                    FLOOR => z > self.bottom(),
                    _ => true,
                };
                let pruned = if !visible {
                    Some(Pruned::HiddenFace)
                } else if first <= INNER && !outside_footprint {
                    Some(Pruned::Unsupported)
                } else {
                    opts.prune(inside, max_weight)
                };
                (max_weight, pruned)
            },
        ))
    }

    /// `true` when the eye ray `eye + t dir` follows the wall class `key` on the infinite walls, as
    /// the wall solver models it. Near the floor of a drinking glass, or past the rim, a ray can
    /// take a wall class's surfaces in the finite glass by a route the infinite walls do not have
    /// (under the inner wall, through the solid bottom); such rays are not solved.
    pub fn walls_agree(&self, eye: Vec3, dir: Vec3, key: &ClassKey) -> bool {
        let mut steps: [Step; MAX_EVENTS] = [(0, Interaction::Refract); MAX_EVENTS];
        let Some(k) = rings::steps_of(key, &mut steps) else {
            return false;
        };
        let (eh, _) = self.local(eye);
        let d = eh.length();
        let dir = dir.normalize_or_zero();
        let dz = dir.dot(self.axis);
        let dh = dir - dz * self.axis;
        if !(d > self.radius) || dh.length() == 0.0 || dh.dot(eh) >= 0.0 {
            return false;
        }
        let ex = eh / d;
        let ey = self.axis.cross(ex);
        let b = d * dh.dot(ey) / dh.length();
        self.rings(self.n_medium * dz).walk(d, b, &steps[..k]).is_some()
    }

    /// `true` when the wall solver models the point seen along the eye ray `eye + t dir` through
    /// the class `key` (always for a cap class): the ray takes the class on the infinite walls too
    /// ([`Cylinder::walls_agree`]), and the point lies in the radial layer the class ends in. Inside
    /// the primitive the finite glass and the infinite walls agree only there (not in a drinking
    /// glass's solid bottom, which the walls model as the cup's air, nor beyond an open end).
    pub fn walls_model(&self, eye: Vec3, dir: Vec3, key: &ClassKey, point: Vec3) -> bool {
        if key.events().any(|e| e.0 > INNER) {
            return true;
        }
        if !self.walls_agree(eye, dir, key) {
            return false;
        }
        // Refracting at circle k from layer k goes in, else out.
        let layer = key.events().fold(0u8, |l, (ring, i)| match i {
            Interaction::Refract if l == ring => ring + 1,
            Interaction::Refract => ring,
            Interaction::Reflect => l,
        });
        let rho = self.local(point).0.length();
        let ri = self.inner_radius();
        match layer {
            0 => rho > self.radius,
            1 => rho < self.radius && rho > ri,
            _ => rho < ri,
        }
    }

    /// The path of a cap class.
    pub fn cap_path(&self, key: &ClassKey) -> Result<Path, NoPath> {
        planar_path(key, self.n_glass, self.n_medium, |s| self.cap(s))
    }

    /// The virtual vertex of `point` seen from `eye` through the class `key`, on the infinite
    /// walls (see [`Cylinder::solve_detailed`]).
    pub fn solve(&self, eye: Vec3, point: Vec3, key: &ClassKey, opts: &SolveOptions) -> Solution {
        self.solve_detailed(eye, point, key, opts).0
    }

    /// The virtual vertex and, for a wall class, the cross-section of the ray.
    ///
    /// Wall classes are solved exactly in 3-D. At a wall the normal is perpendicular to the axis, so
    /// the axial component of `n d` is conserved along the whole path: `c = n_0 sin(gamma_0)`. In the
    /// cross-section the ray then obeys Snell's law with Bravais' effective indices
    /// `n'_j = sqrt(n_j^2 - c^2)`, and it climbs `c L_j / n'_j` over a horizontal length `L_j` in
    /// layer `j`. Damped Newton on the aim and the elevation (`c = c_max sin(g)`) matches the
    /// point's polar angle and height at once, started from every image that [`Rings::solve`]
    /// finds in the cross-section at the straight line's elevation, then at the horizontal, then at
    /// 48 others (a class can exist in a narrow window of elevations only). The last digits come
    /// from a shooting polish through the infinite walls. Cap classes are parallel-plane paths
    /// solved by [`Path::solve`]. Classes that mix walls and flat faces ([`is_mixed`]) are shot
    /// from the nearest rays of a fresh 64 x 64 grid ([`Cylinder::solve_seeded`], which takes a
    /// grid made once for many points). The walls and caps are extended beyond their finite extent; [`super::glass::follow`] tells whether the ray
    /// stays on them. `V` is on the eye ray at the path's length.
    pub fn solve_detailed(
        &self,
        eye: Vec3,
        point: Vec3,
        key: &ClassKey,
        opts: &SolveOptions,
    ) -> (Solution, Option<CrossSection>) {
        self.solve_from(eye, point, key, opts, None)
    }

    /// A fast solve for drawing meshes: Newton warm-started from the eye ray of a nearby point's
    /// solution (the previous vertex), else started from the images at the straight line's
    /// elevation and at the horizontal only (not the full search of 50 elevations, which proves
    /// that no path exists and dominates the cost where a class does not see most of a mesh). It
    /// may miss a path in a narrow window of elevations, and it does not count the images.
    pub fn solve_near(
        &self,
        eye: Vec3,
        point: Vec3,
        key: &ClassKey,
        opts: &SolveOptions,
        near: Option<&Solution>,
    ) -> Solution {
        let hint = near.filter(|s| s.is_solved()).map(|s| s.direction);
        self.solve_toward(eye, point, key, opts, hint)
    }

    /// [`Cylinder::solve_near`] from a nearby point's eye-ray direction `toward` (a unit vector
    /// from the eye) rather than its solution.
    pub fn solve_toward(
        &self,
        eye: Vec3,
        point: Vec3,
        key: &ClassKey,
        opts: &SolveOptions,
        toward: Option<Vec3>,
    ) -> Solution {
        self.solve_from(eye, point, key, opts, Some(toward.filter(|t| t.is_finite())))
            .0
    }

    fn solve_from(
        &self,
        eye: Vec3,
        point: Vec3,
        key: &ClassKey,
        opts: &SolveOptions,
        fast: Option<Option<Vec3>>,
    ) -> (Solution, Option<CrossSection>) {
        let hint = fast.flatten();
        let fail = |e: NoPath, it: u32| (Solution::failed(e, eye, point, it), None);
        if !eye.is_finite() || !point.is_finite() {
            return fail(InvalidInput::NonFinite.into(), 0);
        }
        if self.encloses(eye) {
            return fail(NoPath::EyeInsideGlass, 0);
        }
        if is_mixed(key) {
            let seeds = if fast.is_some() {
                None
            } else {
                Some(self.seeds(eye, key, SEED_GRID))
            };
            return (
                self.solve_mixed(eye, point, key, opts, hint, seeds.as_ref()),
                None,
            );
        }
        let mut steps: [Step; MAX_EVENTS] = [(0, Interaction::Refract); MAX_EVENTS];
        let Some(k) = rings::steps_of(key, &mut steps) else {
            return match self.cap_path(key) {
                Ok(p) => (p.solve(eye, point, opts), None),
                Err(e) => fail(e, 0),
            };
        };
        if k == 0 || (self.wall.is_none() && key.events().any(|e| e.0 == INNER)) {
            return fail(InvalidInput::ForeignClass.into(), 0);
        }
        let steps = &steps[..k];
        let (eh, ze) = self.local(eye);
        let d = eh.length();
        if !(d > self.radius) {
            return fail(NoPath::Unsupported, 0);
        }
        let ex = eh / d;
        let ey = self.axis.cross(ex);
        let (mh, zm) = self.local(point);
        let (rho, psi) = (mh.length(), math::atan2(mh.dot(ey), mh.dot(ex)));
        let dz = zm - ze;
        let n = self.real_indices();
        // The axial invariant `c = n sin(gamma)` is at most the least index of the layers the
        // path crosses: a path that enters the glass, within both; a reflection off the outer
        // wall stays in the medium, and a medium denser than the glass reflects rays steeper
        // than any that could enter (total reflection at every aim).
        let enters = key.events().any(|e| e.1 == Interaction::Refract);
        let n_cap = if enters { n[0].min(n[1]) } else { n[0] };
        let u = point - eye;
        let uh = Vec2::new((point - eye).dot(ex), (point - eye).dot(ey));
        let b_direct = if uh.length() > 0.0 {
            d * uh.y / uh.length()
        } else {
            0.0
        };
        let r0 = self.radius;
        let half_pi = 0.5 * (core::f64::consts::PI as Real);
        let scale = u.length().max(r0);
        // Newton runs down to the rounding floor: it stops at a miss of a quarter ulp of the scene,
        // or when no step decreases the miss. (A miss
        // in these residuals is not a distance from the ray: near a fold a small residual still
        // leaves the aim off, so stopping at a loose tolerance is not enough.)
        let tol = 0.25 * Real::EPSILON * scale;
        // Where Newton cannot decrease the miss any more: the aim's own resolution near the
        // silhouette (`R - b` from a rounded `b`) bounds it. The shooting polish below takes the
        // answer to the exact tracer's floor.
        let accept = 1024.0 * Real::EPSILON * scale;
        // On the axis within rounding of the point's own coordinates.
        let on_axis = rho <= 64.0 * Real::EPSILON * (r0 + (point - self.base).length());
        let c_of = |g: Real| n_cap * math::sin(g);
        let mut evaluations = 0u32;
        // The miss of the ray (b, g): the polar-angle error times the point's radius (a length in
        // the cross-section), and the height error.
        // The aim is `b = R sin(s)`: near the silhouette `R - b` is quadratic in `s`, so the
        // square-root steepness of grazing rays becomes linear for Newton.
        let residual = |s: Real, g: Real, branch: usize, evaluations: &mut u32| -> Option<[Real; 2]> {
            *evaluations += 1;
            let ring = self.rings(c_of(g));
            let w = ring.walk_head(d, r0 * math::sin(s), steps)?;
            let arr = ring.arrive_head(&w, rho, psi, branch)?;
            let climb: Real = (0..3)
                .map(|j| {
                    if ring.indices[j] > 0.0 {
                        arr.lens[j] / ring.indices[j]
                    } else {
                        0.0
                    }
                })
                .sum();
            let lateral = if on_axis { 0.0 } else { arr.residual * rho };
            Some([lateral, c_of(g) * climb - dz])
        };
        let norm = |f: [Real; 2]| math::sqrt(f[0] * f[0] + f[1] * f[1]);
        // Damped Newton on (s, g) with a forward-difference Jacobian: two unknowns, two residuals.
        // Where the cross-section's images fold (a caustic), b(c) turns back, but the 2-D
        // Jacobian stays regular, so the iteration passes through.
        let sqrt_eps = math::sqrt(Real::EPSILON);
        let s_max = half_pi * (1.0 - 8.0 * Real::EPSILON);
        let g_max = half_pi * (1.0 - sqrt_eps);
        let mut iterations = 0u32;
        let mut newton = |b: Real, g: Real, branch: usize, evaluations: &mut u32| -> Option<(Real, Real)> {
            let chord = math::sqrt(((r0 - b) * (r0 + b)).max(0.0));
            let mut x = [math::atan2(b, chord), g];
            let done = |x: [Real; 2]| Some((r0 * math::sin(x[0]), x[1]));
            let mut f = residual(x[0], x[1], branch, evaluations)?;
            for _ in 0..opts.max_iterations.max(8) {
                iterations += 1;
                let nf = norm(f);
                if nf <= tol {
                    return done(x);
                }
                let hb = sqrt_eps;
                let hg = sqrt_eps;
                let diff = |x2: [Real; 2], h: Real, ev: &mut u32| -> Option<[Real; 2]> {
                    let f2 = residual(x2[0], x2[1], branch, ev)?;
                    Some([(f2[0] - f[0]) / h, (f2[1] - f[1]) / h])
                };
                let jb = if on_axis {
                    [1.0, 0.0]
                } else {
                    diff([x[0] + hb, x[1]], hb, evaluations)
                        .or_else(|| diff([x[0] - hb, x[1]], -hb, evaluations))?
                };
                let jg = diff([x[0], x[1] + hg], hg, evaluations)
                    .or_else(|| diff([x[0], x[1] - hg], -hg, evaluations))?;
                let det = jb[0] * jg[1] - jg[0] * jb[1];
                if det == 0.0 || !det.is_finite() {
                    return None;
                }
                let db = -(jg[1] * f[0] - jg[0] * f[1]) / det;
                let dg = -(jb[0] * f[1] - jb[1] * f[0]) / det;
                let mut t: Real = 1.0;
                let mut accepted = false;
                for _ in 0..40 {
                    let xb = (x[0] + t * db).clamp(-s_max, s_max);
                    let xg = (x[1] + t * dg).clamp(-g_max, g_max);
                    if let Some(f2) = residual(xb, xg, branch, evaluations) {
                        if norm(f2) < (1.0 - 1e-4 * t) * nf {
                            x = [xb, xg];
                            f = f2;
                            accepted = true;
                            break;
                        }
                    }
                    t *= 0.5;
                }
                if !accepted {
                    // No decrease left: converged as far as rounding allows, or stuck.
                    return if nf <= accept { done(x) } else { None };
                }
            }
            if norm(f) <= accept { done(x) } else { None }
        };
        // Starts: the cross-section's images at the straight line's elevation, nearest the line
        // of sight first; then at other elevations.
        let c0 = (n[0] * dz / u.length().max(Real::MIN_POSITIVE)).clamp(-0.999 * n_cap, 0.999 * n_cap);
        let g0 = math::atan2(c0, math::sqrt((n_cap * n_cap - c0 * c0).max(0.0)));
        let mut found: Option<(Real, Real, u8)> = None;
        let mut warm = false;
        // A warm start: the aim and elevation of a nearby point's eye ray.
        if let Some(hd) = hint {
            let hz = hd.dot(self.axis);
            let hh = hd - hz * self.axis;
            let c = n[0] * hz;
            if hh.length() > 0.0 && hh.dot(ex) < 0.0 && math::abs(c) < n_cap {
                let b = d * hh.dot(ey) / hh.length();
                let g = math::atan2(c / n_cap, math::sqrt((1.0 - (c / n_cap) * (c / n_cap)).max(0.0)));
                for branch in 0..2u8 {
                    if let Some((b, g)) = newton(b, g, branch as usize, &mut evaluations) {
                        found = Some((b, g, branch));
                        warm = true;
                        break;
                    }
                }
            }
        }
        // Then the horizontal plane (the chapter's cross-section), then 48 elevations across the
        // whole range, nearest the straight line's first: a class can exist in a narrow window of
        // elevations only (between a grazing limit and a fold).
        let mut starts = [g0; 50];
        starts[1] = 0.0;
        for (i, st) in starts.iter_mut().enumerate().skip(2) {
            *st = -g_max + 2.0 * g_max * (i as Real - 1.5) / 48.0;
        }
        // (A warm start searches the first two alone: the 48 are not sorted for it.)
        let searched = if fast.is_some() { 2 } else { starts.len() };
        if searched > 2 {
            starts[2..].sort_by(|a, b| {
                math::abs(a - g0)
                    .partial_cmp(&math::abs(b - g0))
                    .unwrap_or(core::cmp::Ordering::Equal)
            });
        }
        'starts: for gs in starts.into_iter().take(searched) {
            if found.is_some() {
                break;
            }
            let mut roots = rings::Roots::NONE;
            if on_axis {
                roots.count = 2;
                roots.branch = [0, 1, 0, 0, 0, 0, 0, 0];
            } else {
                let (all, edge) = (rings::EVERY_RAY, rings::edge_width(opts));
                roots = self
                    .rings(c_of(gs))
                    .solve_within(d, steps, rho, psi, SAMPLES, all, edge);
                evaluations += roots.evaluations;
            }
            let mut order = [0usize, 1, 2, 3, 4, 5, 6, 7];
            order[..roots.count].sort_by(|&i, &j| {
                math::abs(roots.b[i] - b_direct)
                    .partial_cmp(&math::abs(roots.b[j] - b_direct))
                    .unwrap_or(core::cmp::Ordering::Equal)
            });
            for &k in &order[..roots.count] {
                if let Some((b, g)) = newton(roots.b[k], gs, roots.branch[k] as usize, &mut evaluations) {
                    found = Some((b, g, roots.branch[k]));
                    break 'starts;
                }
            }
            // A near miss at this elevation: a fold of two images, which Newton on (b, g) can
            // reach where the cross-section alone (a double root) cannot.
            for k in 0..roots.dips {
                if let Some((b, g)) =
                    newton(roots.dip_b[k], gs, roots.dip_branch[k] as usize, &mut evaluations)
                {
                    found = Some((b, g, roots.dip_branch[k]));
                    break 'starts;
                }
            }
        }
        let Some((b, g, branch)) = found else {
            return fail(NoPath::Unreachable, iterations);
        };
        let c = c_of(g);
        let images = if on_axis || warm || fast.is_some() {
            1
        } else {
            let roots = self.rings(c).solve(d, steps, rho, psi, SAMPLES);
            roots.count.max(1)
        };
        let _ = evaluations;
        let ring = self.rings(c);
        let Some(w) = ring.walk(d, b, steps) else {
            return fail(NoPath::NotConverged, evaluations);
        };
        let Some(arr) = ring.arrive(&w, rho, psi, branch as usize) else {
            return fail(NoPath::NotConverged, evaluations);
        };
        let sin_el = c / n[0];
        let cos_el = math::sqrt((1.0 - sin_el * sin_el).max(0.0));
        let hy = b / d;
        let hx = -math::sqrt((1.0 - hy * hy).max(0.0));
        let dir = (cos_el * (hx * ex + hy * ey) + sin_el * self.axis).normalize();
        let length: Real = (0..3)
            .map(|j| {
                if ring.indices[j] > 0.0 {
                    arr.lens[j] * n[j] / ring.indices[j]
                } else {
                    0.0
                }
            })
            .sum();
        let scale3 = [
            ring.indices[0] / n[0],
            ring.indices[1] / n[1],
            ring.indices[2] / n[2],
        ];
        let (weight, theta, phi) = rings::weigh(&w, steps, n, scale3, opts.fresnel);
        let s = Solution {
            status: Status::Solved,
            virtual_vertex: eye + length * dir,
            direction: dir,
            theta,
            phi,
            weight,
            iterations,
            images: images as u8,
            condition: 0.0,
            fragile: false,
        };
        if !(s.virtual_vertex.is_finite() && s.direction.is_finite() && s.weight.is_finite()) {
            return fail(NoPath::NotConverged, iterations);
        }
        // The last digits by shooting through the infinite walls (the model the cross-section
        // solves): the nested solve is exact in theory, the polish in rounding.
        let walls = Walls(self);
        let miss_of = |d| {
            let f = super::glass::follow(&walls, key, eye, d, FresnelModel::Off).ok()?;
            Some(f.traced.miss_vector(point))
        };
        let weight_of = |d| {
            Some(
                super::glass::follow(&walls, key, eye, d, opts.fresnel)
                    .ok()?
                    .traced
                    .weight,
            )
        };
        let s = s.finished(eye, point, opts.vertex_only, miss_of, weight_of);
        let section = CrossSection {
            eye: Vec2::new(d, 0.0),
            hits: core::array::from_fn(|i| if i < w.head.events { w.hit(i) } else { Vec2::ZERO }),
            count: w.head.events,
            point: Vec2::new(mh.dot(ex), mh.dot(ey)),
            direction: Vec2::new(hx, hy),
        };
        (s, Some(section))
    }
}

/// `true` for a class that meets a wall and a flat face (in through the wall and out through the
/// bottom, a reflection in a drinking glass's floor seen through its walls): [`Cylinder::solve`]
/// shoots these ([`Cylinder::solve_seeded`]); the wall classes and the cap classes have solvers
/// of their own.
pub fn is_mixed(key: &ClassKey) -> bool {
    key.events().any(|e| e.0 <= INNER) && key.events().any(|e| e.0 > INNER)
}

/// An eye ray followed through a class on the extended surfaces ([`Cylinder::follow_extended`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExtendedRay {
    /// The ray after the last event, with the product of the events' weights.
    pub traced: Traced,
    /// The cosine of the incidence angle at the first event.
    pub cos_theta: Real,
    /// The cosine of the angle just after the first event (`cos_theta` for a reflection).
    pub cos_phi: Real,
}

impl Cylinder {
    /// Follows the eye ray `eye + t dir` through the events of `key` with each surface extended:
    /// a wall is its infinite cylinder, a flat face its plane, and event `i` is the nearest
    /// crossing ahead of the surface it names, whatever else the ray meets on the way (as a
    /// parallel-plane path is unfolded). Exact Snell refraction, reflection and Fresnel weights;
    /// `None` where the ray misses a named surface or is totally reflected where it must refract.
    /// Where the finite glass takes the class ([`super::glass::follow`]) both give the same ray;
    /// the extension carries a class's images on across its edges, so that a mesh drawn through
    /// it stays whole up to where the pixels' own classes cut it.
    pub fn follow_extended(
        &self,
        key: &ClassKey,
        eye: Vec3,
        dir: Vec3,
        model: FresnelModel,
    ) -> Option<ExtendedRay> {
        let mut d = dir.normalize_or_zero();
        if d == Vec3::ZERO || !d.is_finite() || !eye.is_finite() {
            return None;
        }
        let (ng, nm) = (self.n_glass, self.n_medium);
        let (mut o, mut from, mut in_glass) = (eye, None::<u8>, false);
        let (mut weight, mut length): (Real, Real) = (1.0, 0.0);
        let (mut cos_theta, mut cos_phi): (Real, Real) = (1.0, 1.0);
        for (i, (surface, interaction)) in key.events().enumerate() {
            let (t, normal) = match surface {
                OUTER | INNER => {
                    let r = if surface == OUTER {
                        self.radius
                    } else if self.wall.is_some() {
                        self.inner_radius()
                    } else {
                        return None;
                    };
                    let (oh, _) = self.local(o);
                    let dh = d - d.dot(self.axis) * self.axis;
                    let t = quadric_hit(oh, dh, r, from == Some(surface))?;
                    let radial = (oh + t * dh).normalize_or_zero();
                    (t, if surface == OUTER { radial } else { -radial })
                }
                _ => {
                    let plane = self.cap(surface)?;
                    let along = d.dot(plane.normal);
                    if from == Some(surface) || along == 0.0 {
                        return None;
                    }
                    let t = (plane.point - o).dot(plane.normal) / along;
                    (t, plane.normal)
                }
            };
            if !(t > 0.0) || !t.is_finite() {
                return None;
            }
            o += t * d;
            length += t;
            from = Some(surface);
            let (n1, n2) = if in_glass { (ng, nm) } else { (nm, ng) };
            let cos = math::abs(d.dot(normal)).min(1.0);
            weight *= super::fresnel::event_weight(model, interaction, cos, n1, n2);
            d = match interaction {
                Interaction::Refract => {
                    in_glass = !in_glass;
                    refract(d, normal, n1, n2)?.normalize()
                }
                Interaction::Reflect => reflect(d, normal).normalize(),
            };
            if i == 0 {
                cos_theta = cos;
                cos_phi = math::abs(d.dot(normal)).min(1.0);
            }
        }
        Some(ExtendedRay {
            traced: Traced {
                origin: o,
                direction: d,
                weight,
                length,
            },
            cos_theta,
            cos_phi,
        })
    }

    /// The eye rays of a `grid x grid` square over the cylinder's bounding sphere that take the
    /// class `key` on the finite glass ([`super::glass::follow`]): where
    /// [`Cylinder::solve_seeded`] starts a point that has no neighbour's ray to start from.
    pub fn seeds(&self, eye: Vec3, key: &ClassKey, grid: usize) -> Seeds {
        let center = self.base + 0.5 * self.height * self.axis;
        let radius = math::sqrt(self.radius * self.radius + 0.25 * self.height * self.height);
        Seeds::shot(eye, center, radius, grid, |d| {
            super::glass::follow(self, key, eye, d, FresnelModel::Off)
                .ok()
                .map(|f| f.traced)
        })
    }

    /// The virtual vertex of `point` through a class that mixes walls and flat faces
    /// ([`is_mixed`]), on the extended surfaces ([`Cylinder::follow_extended`]): [`shoot()`] from
    /// `toward` (a nearby point's eye direction), else from the `seeds`' rays that pass nearest
    /// the point (two of them; one where `toward` was tried first), then made final as every
    /// shot answer is ([`Solution::finished`]). Such a path has no symmetry to reduce it: in the
    /// cross-section a flat face does not bend the ray, but it changes the axial invariant that
    /// the walls' effective indices depend on. Without a start, or where no start reaches the
    /// point, [`NoPath::Unreachable`].
    pub fn solve_seeded(
        &self,
        eye: Vec3,
        point: Vec3,
        key: &ClassKey,
        opts: &SolveOptions,
        toward: Option<Vec3>,
        seeds: &Seeds,
    ) -> Solution {
        self.solve_mixed(eye, point, key, opts, toward, Some(seeds))
    }

    fn solve_mixed(
        &self,
        eye: Vec3,
        point: Vec3,
        key: &ClassKey,
        opts: &SolveOptions,
        toward: Option<Vec3>,
        seeds: Option<&Seeds>,
    ) -> Solution {
        if !eye.is_finite() || !point.is_finite() {
            return Solution::failed(InvalidInput::NonFinite.into(), eye, point, 0);
        }
        if self.encloses(eye) {
            return Solution::failed(NoPath::EyeInsideGlass, eye, point, 0);
        }
        if !is_mixed(key) || (self.wall.is_none() && key.events().any(|e| e.0 == INNER || e.0 == FLOOR)) {
            return Solution::failed(InvalidInput::ForeignClass.into(), eye, point, 0);
        }
        let miss_of = |d: Vec3| {
            let f = self.follow_extended(key, eye, d, FresnelModel::Off)?.traced;
            ((point - f.origin).dot(f.direction) > 0.0).then(|| f.miss_vector(point))
        };
        let budget = opts.max_iterations.max(8);
        let mut shot = toward.and_then(|t| shoot(t, budget, miss_of));
        if shot.is_none() {
            let tries = if toward.is_some() { 1 } else { 2 };
            for (_, d) in seeds
                .map(|s| s.nearest::<2>(point))
                .unwrap_or_default()
                .into_iter()
                .flatten()
                .take(tries)
            {
                shot = shoot(d, budget, miss_of);
                if shot.is_some() {
                    break;
                }
            }
        }
        let Some(shot) = shot else {
            return Solution::failed(NoPath::Unreachable, eye, point, 0);
        };
        let Some(ray) = self.follow_extended(key, eye, shot.direction, opts.fresnel) else {
            return Solution::failed(NoPath::NotConverged, eye, point, shot.iterations);
        };
        let length = ray.traced.length + (point - ray.traced.origin).length();
        let angle = |c: Real| math::atan2(math::sqrt((1.0 - c * c).max(0.0)), c);
        let s = Solution {
            status: Status::Solved,
            virtual_vertex: eye + length * shot.direction,
            direction: shot.direction,
            theta: angle(ray.cos_theta),
            phi: angle(ray.cos_phi),
            weight: ray.traced.weight,
            iterations: shot.iterations,
            images: 1,
            condition: 0.0,
            fragile: false,
        };
        let weight_of = |d| Some(self.follow_extended(key, eye, d, opts.fresnel)?.traced.weight);
        s.finished(eye, point, opts.vertex_only, miss_of, weight_of)
    }
}

/// A cylinder's walls, infinite along the axis and without caps: the geometry of the wall classes'
/// solver, as the exact tracer sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Walls<'a>(pub &'a Cylinder);

impl Glass for Walls<'_> {
    fn n_glass(&self) -> Real {
        self.0.n_glass
    }

    fn n_medium(&self) -> Real {
        self.0.n_medium
    }

    fn first_hit(&self, o: Vec3, d: Vec3, from: Option<u8>) -> Option<SurfaceHit> {
        self.0.hit(o, d, from, false)
    }

    fn contains(&self, p: Vec3) -> bool {
        let (h, _) = self.0.local(p);
        let r = h.length();
        r < self.0.radius && r > self.0.inner_radius()
    }

    fn encloses(&self, p: Vec3) -> bool {
        self.0.local(p).0.length() < self.0.radius
    }
}

impl Cylinder {
    fn hit(&self, o: Vec3, d: Vec3, from: Option<u8>, bounded: bool) -> Option<SurfaceHit> {
        let (oh, oz) = self.local(o);
        let dz = d.dot(self.axis);
        let dh = d - dz * self.axis;
        let tol = 64.0 * Real::EPSILON * (self.radius + self.height);
        let (h, bottom, ri) = (self.height, self.bottom(), self.inner_radius());
        let mut best: Option<SurfaceHit> = None;
        let mut consider = |t: Real, surface: u8, normal: Vec3| {
            if t > 0.0 && best.is_none_or(|b| t < b.t) {
                best = Some(SurfaceHit { t, surface, normal });
            }
        };
        // The walls.
        let walls: [(u8, Real, Real, Real); 2] = [(OUTER, self.radius, 0.0, 1.0), (INNER, ri, bottom, -1.0)];
        for &(s, r, z_lo, sign) in walls.iter().take(if self.wall.is_some() { 2 } else { 1 }) {
            // The first crossing of the wall's infinite surface that lies on the finite wall: a
            // ray into a tube's open end crosses the inner wall's surface first above the rim,
            // and meets the wall at the second crossing.
            let on_wall = quadric_roots(oh, dh, r, from == Some(s))
                .into_iter()
                .flatten()
                .find(|&t| !bounded || (oz + t * dz >= z_lo - tol && oz + t * dz <= h + tol));
            if let Some(t) = on_wall {
                let p = oh + t * dh;
                consider(t, s, sign * p.normalize_or_zero());
            }
        }
        if !bounded {
            return best;
        }
        // The flat faces: (surface, height, normal sign, radial range).
        let tube = self.wall.is_some() && bottom == 0.0;
        let flats: [(u8, Real, Real, Real, Real); 3] = [
            (TOP, h, 1.0, ri, self.radius),
            (BOTTOM, 0.0, -1.0, if tube { ri } else { 0.0 }, self.radius),
            (FLOOR, bottom, 1.0, 0.0, ri),
        ];
        for &(s, zf, sign, r_lo, r_hi) in &flats {
            if from == Some(s) || dz == 0.0 || (s == FLOOR && !(bottom > 0.0)) {
                continue;
            }
            let t = (zf - oz) / dz;
            let r = (oh + t * dh).length();
            if r >= r_lo - tol && r <= r_hi + tol {
                consider(t, s, sign * self.axis);
            }
        }
        best
    }
}

impl Glass for Cylinder {
    fn n_glass(&self) -> Real {
        self.n_glass
    }

    fn n_medium(&self) -> Real {
        self.n_medium
    }

    fn first_hit(&self, o: Vec3, d: Vec3, from: Option<u8>) -> Option<SurfaceHit> {
        self.hit(o, d, from, true)
    }

    fn contains(&self, p: Vec3) -> bool {
        let (h, z) = self.local(p);
        let r = h.length();
        if !(z > 0.0 && z < self.height && r < self.radius) {
            return false;
        }
        match self.wall {
            None => true,
            Some(w) => r > self.inner_radius() || z < w.bottom,
        }
    }

    fn encloses(&self, p: Vec3) -> bool {
        let (h, z) = self.local(p);
        z > 0.0 && z < self.height && h.length() < self.radius
    }
}
