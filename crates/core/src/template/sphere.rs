use alloc::vec::Vec;

use super::fresnel::event_weight;
use super::glass::{Glass, SurfaceHit};
use super::rings::{self, Rings, Step};
use super::solution::Solution;
use crate::classes::{ClassKey, ClassOptions, ClassSet};
use crate::{FresnelModel, Interaction, InvalidInput, MAX_EVENTS, NoPath, SolveOptions, Status};

/// The name of the sphere's only surface.
pub const SURFACE_NAMES: [&str; 1] = ["ball"];

/// The samples of the impact parameter per solve (see [`Rings::solve`]).
pub const SAMPLES: usize = 64;

const PI: Real = core::f64::consts::PI as Real;

/// How far [`Sphere::solve_beside`] searches from its neighbour's ray, in `s` (`b = R sin(s)`).
/// (0.5: the renderer's images equal those of the full search to 4 digits of FLIP on the asset
/// scenes, 0.15 lost parts of them.)
pub const BESIDE: Real = 0.5;

/// The samples of [`Sphere::solve_beside`]'s search.
const BESIDE_SAMPLES: usize = 16;

/// Where a solve starts.
#[derive(Clone, Copy, Debug)]
enum Start {
    /// Secant steps from a neighbour's eye ray.
    Secant(Vec3),
    /// The search within [`BESIDE`] of a neighbour's eye ray.
    Window(Vec3),
    /// The search of every impact parameter.
    Search,
}

/// The plane of the eye, the centre and the point, where a ball's path lies: the steps of the
/// class, the eye at `d` from the centre along `ex`, `ey` the plane's other axis, the point at
/// radius `rho` and polar angle `psi`, and the ball's circle.
#[derive(Clone, Copy)]
struct PathPlane<'a> {
    steps: &'a [Step],
    d: Real,
    ex: Vec3,
    ey: Vec3,
    rho: Real,
    psi: Real,
    ring: Rings,
}

/// A solid glass ball.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere {
    /// The centre.
    pub center: Vec3,
    /// The radius, `> 0`.
    pub radius: Real,
    /// The index of the glass.
    pub n_glass: Real,
    /// The index of the surrounding medium.
    pub n_medium: Real,
}

impl Sphere {
    /// A ball. Errors: non-finite input, a radius `<= 0`, indices outside `[1e-3, 1e3]`.
    pub fn new(center: Vec3, radius: Real, n_glass: Real, n_medium: Real) -> Result<Self, InvalidInput> {
        super::check::indices(n_glass, n_medium)?;
        if !center.is_finite() {
            return Err(InvalidInput::NonFinite);
        }
        super::check::length(radius)?;
        Ok(Self {
            center,
            radius,
            n_glass,
            n_medium,
        })
    }

    fn rings(&self) -> Rings {
        Rings {
            radii: [self.radius, 0.0],
            count: 1,
            indices: [self.n_medium, self.n_glass, self.n_glass],
        }
    }

    /// The label of a class.
    pub fn label(&self, key: &ClassKey) -> alloc::string::String {
        key.label(|_| SURFACE_NAMES[0], |_| false)
    }

    /// Every class up to `max_events`, in the stable order of [`rings::enumerate`].
    pub fn enumerate(max_events: usize) -> Vec<(ClassKey, bool)> {
        rings::enumerate(1, max_events)
    }

    /// The classes from `eye`. In a ball every internal event of a ray meets the surface at the
    /// same angle `phi`, so a class's weight is a function of the entry angle alone; its bound is
    /// the largest of 512 samples of that function.
    ///
    /// Errors: non-finite eye; [`NoPath::EyeInsideGlass`].
    pub fn classes(&self, eye: Vec3, opts: &ClassOptions) -> Result<ClassSet, NoPath> {
        if !eye.is_finite() {
            return Err(InvalidInput::NonFinite.into());
        }
        if self.contains(eye) {
            return Err(NoPath::EyeInsideGlass);
        }
        Ok(ClassSet::enumerated(
            Self::enumerate(opts.max_events),
            |k| self.label(k),
            |key, inside| {
                let max_weight = self.bound(key, opts.fresnel);
                (max_weight, opts.prune(inside, max_weight))
            },
        ))
    }

    #[allow(clippy::unnecessary_cast)]
    fn bound(&self, key: &ClassKey, model: FresnelModel) -> f64 {
        if model == FresnelModel::Off {
            return 1.0;
        }
        let (ng, nm) = (self.n_glass, self.n_medium);
        // Every event of a ball's path meets the surface at the same pair of angles: theta
        // outside, phi inside. The weight is a function of theta alone, on `[0, theta_max)`
        // (the critical angle of entry when the medium is denser), where it can peak steeply
        // (internal reflections near total reflection): sampled densely towards the top of the
        // range, then refined by golden-section search about the best sample.
        let top: Real = if nm > ng {
            math::atan2(ng / nm, math::sqrt((1.0 - (ng / nm) * (ng / nm)).max(0.0)))
        } else {
            0.5 * (core::f64::consts::PI as Real)
        };
        let weight = |theta: Real| -> Real {
            let (ci, si) = (math::cos(theta), math::sin(theta));
            let st = (si * nm / ng).min(1.0);
            let ct = math::sqrt(1.0 - st * st);
            let mut w: Real = 1.0;
            let mut in_glass = false;
            for (_, interaction) in key.events() {
                let (c, n1, n2) = if in_glass { (ct, ng, nm) } else { (ci, nm, ng) };
                w *= event_weight(model, interaction, c, n1, n2);
                if interaction == Interaction::Refract {
                    in_glass = !in_glass;
                }
            }
            w
        };
        const SAMPLES: usize = 512;
        let at = |i: usize| {
            let u = i as Real / SAMPLES as Real;
            top * (1.0 - (1.0 - u) * (1.0 - u))
        };
        let (mut best, mut best_i) = (0.0, 0);
        for i in 0..=SAMPLES {
            let w = weight(at(i));
            if w > best {
                (best, best_i) = (w, i);
            }
        }
        let (mut lo, mut hi) = (at(best_i.saturating_sub(1)), at((best_i + 1).min(SAMPLES)));
        let g: Real = 0.618_034;
        for _ in 0..48 {
            let (a, b) = (hi - g * (hi - lo), lo + g * (hi - lo));
            let (wa, wb) = (weight(a), weight(b));
            best = best.max(wa).max(wb);
            if wa >= wb {
                hi = b;
            } else {
                lo = a;
            }
        }
        (best as f64 * (1.0 + 1e-6)).min(1.0)
    }

    /// The virtual vertex of `point` seen from `eye` through the class `key`: the path lies in the
    /// plane of the eye, the centre and the point, where [`Rings::solve`] finds every impact
    /// parameter that reaches the point; the one nearest the straight line of sight is returned
    /// and `images` counts them. `V` is on the eye ray at the path's length.
    pub fn solve(&self, eye: Vec3, point: Vec3, key: &ClassKey, opts: &SolveOptions) -> Solution {
        self.solve_toward(eye, point, key, opts, None)
    }

    /// A fast solve for drawing meshes: the image that a nearby point's eye ray `toward` sees
    /// (a unit direction from the eye, the previous vertex's), followed by secant steps on the
    /// impact parameter from that ray's, on either branch of the last segment; where that does
    /// not converge within a short distance, or without `toward`, the full search of
    /// [`Sphere::solve`]. Where a point has several images, this keeps the neighbour's (a mesh
    /// stays on one sheet of the class's image); `images` is then 1, not counted. The answer is
    /// polished and validated as the full search's is.
    pub fn solve_toward(
        &self,
        eye: Vec3,
        point: Vec3,
        key: &ClassKey,
        opts: &SolveOptions,
        toward: Option<Vec3>,
    ) -> Solution {
        match toward.filter(|t| t.is_finite()) {
            Some(t) => self.solve_by(eye, point, key, opts, &[Start::Secant(t), Start::Search]),
            None => self.solve_by(eye, point, key, opts, &[Start::Search]),
        }
    }

    /// The image on the sheet of a neighbouring point's: as [`Sphere::solve_toward`] from the
    /// neighbour's eye ray `toward`, but where the secant steps do not converge, a search of the
    /// impact parameters within [`BESIDE`] rad of that ray's (in `s`, `b = R sin(s)`) instead of
    /// all of them. `NoPath::Unreachable` there means that no image of the class lies near the
    /// neighbour's: its sheet ends between the two points, as along the edge of a class's image,
    /// where a mesh's vertex is solved from its edge's end. `images` is 1, not counted.
    pub fn solve_beside(
        &self,
        eye: Vec3,
        point: Vec3,
        key: &ClassKey,
        opts: &SolveOptions,
        toward: Vec3,
    ) -> Solution {
        if !toward.is_finite() {
            return Solution::failed(InvalidInput::NonFinite.into(), eye, point, 0);
        }
        self.solve_by(
            eye,
            point,
            key,
            opts,
            &[Start::Secant(toward), Start::Window(toward)],
        )
    }

    /// Tries each start in turn until one gives an answer that stands; else the last one's
    /// failure (its reason and its walks).
    fn solve_by(
        &self,
        eye: Vec3,
        point: Vec3,
        key: &ClassKey,
        opts: &SolveOptions,
        starts: &[Start],
    ) -> Solution {
        if !eye.is_finite() || !point.is_finite() {
            return Solution::failed(InvalidInput::NonFinite.into(), eye, point, 0);
        }
        if self.contains(eye) {
            return Solution::failed(NoPath::EyeInsideGlass, eye, point, 0);
        }
        let mut steps: [Step; MAX_EVENTS] = [(0, Interaction::Refract); MAX_EVENTS];
        let Some(k) = rings::steps_of(key, &mut steps).filter(|&k| k > 0 && key.events().all(|e| e.0 == 0))
        else {
            return Solution::failed(InvalidInput::ForeignClass.into(), eye, point, 0);
        };
        let ce = eye - self.center;
        let d = ce.length();
        let ex = ce / d;
        let m = point - self.center;
        let along = m.dot(ex);
        let perp = m - along * ex;
        // The polar angle from the perpendicular's length, not from `m . ey`: a rounded `ey` keeps
        // a trace of `ex`, which `m . ex` (the large component) would amplify.
        let (ey, psi) = if perp.length() > 8.0 * Real::EPSILON * self.radius.max(m.length()) {
            let ey = (perp - perp.dot(ex) * ex).normalize();
            (ey, math::atan2(perp.length(), along))
        } else {
            (ex.any_orthonormal_vector(), if along < 0.0 { PI } else { 0.0 })
        };
        let plane = PathPlane {
            steps: &steps[..k],
            d,
            ex,
            ey,
            rho: m.length(),
            psi,
            ring: self.rings(),
        };
        let mut last = Solution::failed(NoPath::Unreachable, eye, point, 0);
        for &start in starts {
            match self.solve_from(&plane, eye, point, key, opts, start) {
                Ok(s) => return s,
                Err(failed) => last = failed,
            }
        }
        last
    }

    /// One start's answer in the path's plane, polished and validated; `Err`: the failure (no
    /// root found: unreachable; an answer that does not stand: not converged), with its walks.
    fn solve_from(
        &self,
        plane: &PathPlane,
        eye: Vec3,
        point: Vec3,
        key: &ClassKey,
        opts: &SolveOptions,
        start: Start,
    ) -> Result<Solution, Solution> {
        let PathPlane {
            steps,
            d,
            ex,
            ey,
            rho,
            psi,
            ring,
        } = *plane;
        // The root nearest `b0` of a search, with its images counted (`count`) or not.
        let nearest = |roots: rings::Roots, b0: Real, count: bool| {
            let images = if count { roots.count as u8 } else { 1 };
            roots
                .nearest(b0)
                .map(|(b, branch)| (b, branch, roots.evaluations, images))
                .ok_or(roots.evaluations)
        };
        let edge = rings::edge_width(opts);
        let found = match start {
            Start::Secant(t) => self
                .secant(&ring, d, steps, rho, psi, d * t.dot(ey))
                .map(|(b, branch, evaluations)| (b, branch, evaluations, 1))
                .ok_or(0),
            Start::Window(t) => {
                let b0 = d * t.dot(ey);
                let s0 = self.angle_of(b0);
                let window = [s0 - BESIDE, s0 + BESIDE];
                nearest(
                    ring.solve_within(d, steps, rho, psi, BESIDE_SAMPLES, window, edge),
                    b0,
                    false,
                )
            }
            Start::Search => {
                let u = point - eye;
                let b_direct = if u.length() > 0.0 {
                    d * u.dot(ey) / u.length()
                } else {
                    0.0
                };
                nearest(
                    ring.solve_within(d, steps, rho, psi, SAMPLES, rings::EVERY_RAY, edge),
                    b_direct,
                    true,
                )
            }
        };
        let (b, branch, evaluations, images) =
            found.map_err(|evaluations| Solution::failed(NoPath::Unreachable, eye, point, evaluations))?;
        let failed = || Solution::failed(NoPath::NotConverged, eye, point, evaluations);
        let (Some(w), hy) = (ring.walk(d, b, steps), b / d) else {
            return Err(failed());
        };
        let Some(arr) = ring.arrive(&w, rho, psi, branch as usize) else {
            return Err(failed());
        };
        let dir = -math::sqrt((1.0 - hy * hy).max(0.0)) * ex + hy * ey;
        let length: Real = arr.lens.iter().sum();
        let (weight, theta, phi) = rings::weigh(&w, steps, ring.indices, [1.0; 3], opts.fresnel);
        let s = Solution {
            status: Status::Solved,
            virtual_vertex: eye + length * dir,
            direction: dir,
            theta,
            phi,
            weight,
            iterations: evaluations,
            images,
            condition: 0.0,
            fragile: false,
        };
        let miss_of = |d| {
            let f = super::glass::follow(self, key, eye, d, FresnelModel::Off).ok()?;
            Some(f.traced.miss_vector(point))
        };
        let weight_of = |d| {
            Some(
                super::glass::follow(self, key, eye, d, opts.fresnel)
                    .ok()?
                    .traced
                    .weight,
            )
        };
        let s = s.finished(eye, point, opts.vertex_only, miss_of, weight_of);
        let stands =
            s.is_solved() && s.virtual_vertex.is_finite() && s.direction.is_finite() && s.weight.is_finite();
        if stands { Ok(s) } else { Err(failed()) }
    }

    /// The impact parameter near `b0` whose ray reaches `(rho, psi)` along `steps`: secant steps
    /// on `s` (`b = R sin(s)`) from `b0`, on each branch of the last segment, the root nearest
    /// `b0` kept; `None` where neither converges within 0.05 rad of `s` (then the full search
    /// decides). With the walks evaluated.
    fn secant(
        &self,
        ring: &Rings,
        d: Real,
        steps: &[Step],
        rho: Real,
        psi: Real,
        b0: Real,
    ) -> Option<(Real, u8, u32)> {
        let r0 = self.radius;
        let edge = 0.5 * (PI as Real) * (1.0 - 8.0 * Real::EPSILON);
        let s0 = self.angle_of(b0).clamp(-edge, edge);
        let mut evaluations = 0u32;
        let mut best: Option<(Real, u8)> = None;
        // The two first walks (at `s0` and a step beside it) are the same for both branches: only
        // the arrival on the last segment differs.
        let h = 1e-6 * (1.0 + math::abs(s0));
        let s1 = if s0 + h < edge { s0 + h } else { s0 - h };
        let (w0, w1) = (
            ring.walk_head(d, r0 * math::sin(s0), steps),
            ring.walk_head(d, r0 * math::sin(s1), steps),
        );
        evaluations += 2;
        for branch in 0..2usize {
            let mut f = |s: Real| -> Option<Real> {
                evaluations += 1;
                let w = ring.walk_head(d, r0 * math::sin(s), steps)?;
                ring.arrive_head(&w, rho, psi, branch).map(|a| a.residual)
            };
            let first =
                |w: &Option<rings::Head>| Some(ring.arrive_head(w.as_ref()?, rho, psi, branch)?.residual);
            let (mut a, Some(mut fa)) = (s0, first(&w0)) else {
                continue;
            };
            let mut b = s1;
            let Some(mut fb) = first(&w1) else {
                continue;
            };
            let mut root = None;
            for _ in 0..32 {
                if fb == 0.0 {
                    root = Some(b);
                    break;
                }
                if fb == fa {
                    break;
                }
                let next = (b - fb * (b - a) / (fb - fa)).clamp(-edge, edge);
                if !(math::abs(next - s0) < 0.05) {
                    break;
                }
                let Some(fn_) = f(next) else {
                    break;
                };
                (a, fa, b, fb) = (b, fb, next, fn_);
                // Near the rounding floor of the residual (an angle; the polish below takes the
                // answer the rest of the way), or at a step of rounding with a small residual
                // (not the jump of the wrapped angle at +-pi, where steps shrink too).
                let small = math::abs(fb) <= 1e3 * Real::EPSILON;
                let still = math::abs(b - a) <= 1e3 * Real::EPSILON * (1.0 + math::abs(b));
                if small || (still && math::abs(fb) <= 1e-9) {
                    root = Some(b);
                    break;
                }
            }
            if let Some(s) = root {
                let bb = r0 * math::sin(s);
                if best.is_none_or(|(x, _)| math::abs(bb - b0) < math::abs(x - b0)) {
                    best = Some((bb, branch as u8));
                }
            }
        }
        best.map(|(b, branch)| (b, branch, evaluations))
    }

    /// `s` of an impact parameter, `b = R sin(s)`, clamped to the rays that meet the ball.
    fn angle_of(&self, b: Real) -> Real {
        let r0 = self.radius;
        let bc = b.clamp(-r0, r0);
        math::atan2(bc, math::sqrt(((r0 - bc) * (r0 + bc)).max(0.0)))
    }
}

impl Glass for Sphere {
    fn n_glass(&self) -> Real {
        self.n_glass
    }

    fn n_medium(&self) -> Real {
        self.n_medium
    }

    fn first_hit(&self, o: Vec3, d: Vec3, from: Option<u8>) -> Option<SurfaceHit> {
        let q = o - self.center;
        let t = quadric_hit(q, d, self.radius, from == Some(0))?;
        let p = q + t * d;
        Some(SurfaceHit {
            t,
            surface: 0,
            normal: p.normalize(),
        })
    }

    fn contains(&self, p: Vec3) -> bool {
        (p - self.center).length() < self.radius
    }
}

/// The positive roots, in increasing order, of `|q + t d|^2 = r^2` (a ball of radius `r` about the
/// origin, or a cylinder's wall with `q` and `d` taken perpendicular to its axis): `t` where the
/// line `q + t d` crosses the surface ahead. On the surface the ray starts from (`on_surface`),
/// the root nearest zero is the start itself and is dropped.
///
/// The discriminant is taken from the line's closest approach `l = |q - (q.d / d.d) d|` as
/// `d.d (r - l)(r + l)`, not as `(q.d)^2 - d.d (q.q - r^2)`, which loses the digits of `r^2 - l^2`
/// to cancellation when the origin is far (`|q| >> r`) and the line passes near the silhouette.
pub fn quadric_roots(q: Vec3, d: Vec3, r: Real, on_surface: bool) -> [Option<Real>; 2] {
    let a = d.dot(d);
    if !(a > 0.0) {
        return [None, None];
    }
    let h = q.dot(d);
    let l = (q - (h / a) * d).length();
    let disc = a * (r - l) * (r + l);
    if !(disc >= 0.0) {
        return [None, None];
    }
    let sq = math::sqrt(disc);
    let c = q.dot(q) - r * r;
    // Cancellation-free roots.
    let qq = if h >= 0.0 { -(h + sq) } else { -h + sq };
    let (mut t1, mut t2) = if qq != 0.0 { (qq / a, c / qq) } else { (0.0, 0.0) };
    if t1 > t2 {
        core::mem::swap(&mut t1, &mut t2);
    }
    let ahead = |t: Real| (t > 0.0).then_some(t);
    if on_surface {
        // Drop the root nearest zero.
        let far = if math::abs(t1) <= math::abs(t2) { t2 } else { t1 };
        return [ahead(far), None];
    }
    match (ahead(t1), ahead(t2)) {
        (None, second) => [second, None],
        both => [both.0, both.1],
    }
}

/// The nearest positive root of `|q + t d|^2 = r^2` (see [`quadric_roots`]).
pub fn quadric_hit(q: Vec3, d: Vec3, r: Real, on_surface: bool) -> Option<Real> {
    quadric_roots(q, d, r, on_surface)[0]
}
