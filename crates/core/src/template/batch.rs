use super::cuboid::Cuboid;
use super::cylinder::Cylinder;
use super::fresnel::event_weight;
use super::glass::Glass;
use super::path::{Path, Route};
use super::plane::Plane;
use super::slab::Slab;
use super::solution::Solution;
use super::sphere::Sphere;
use super::stack::{layer_tan, solve_stack_from};
use crate::{ClassKey, Interaction, InvalidInput, MAX_EVENTS, SolveOptions, Status};
use alloc::vec::Vec;

impl Path {
    /// Solves every point of `points` from one eye, into `out` (cleared first; one answer per
    /// point, in order). The path is checked and unfolded once; a parallel chain starts each
    /// point's root from the last solved point's (points along a mesh are neighbours). Each answer
    /// is [`Path::solve`]'s but for the rounding of the root (within a few ulps), and for its
    /// iteration count: under a tight `max_iterations` a warm start may converge where the cold
    /// one does not.
    pub fn solve_many(&self, eye: Vec3, points: &[Vec3], opts: &SolveOptions, out: &mut Vec<Solution>) {
        out.clear();
        out.reserve(points.len());
        // The planes do not depend on the point: one unfolding serves them all.
        let unfolded = self.unfold(Vec3::ZERO);
        if self.validate().is_err() || !eye.is_finite() || unfolded.refractions == 0 {
            out.extend(points.iter().map(|p| self.solve(eye, *p, opts)));
            return;
        }
        if !unfolded.is_parallel() {
            return self.chain_many(&unfolded, eye, points, opts, out);
        }
        let k = unfolded.refractions;
        let planes = &unfolded.planes[..k];
        let indices = &unfolded.indices[..=k];
        let fast = StackEye::new(eye, planes, indices);
        let mut start = None;
        for &point in points {
            if !point.is_finite() {
                out.push(Solution::failed(InvalidInput::NonFinite.into(), eye, point, 0));
                continue;
            }
            let mirrored = unfolded.mirror(point);
            let rooted = match fast.as_ref().and_then(|f| f.solve(mirrored, opts, start)) {
                Some(r) => Some(r),
                None => solve_stack_from(eye, planes, indices, mirrored, opts, start)
                    .ok()
                    .map(|r| (r.route, r.tau)),
            };
            let solved =
                rooted.and_then(|(route, tau)| Some((self.finish(&unfolded, &route, opts).ok()?, tau)));
            match solved {
                Some((s, tau)) if s.is_finite() => {
                    start = Some(tau);
                    out.push(s);
                }
                // The general solve says why, naming the event as it does.
                _ => out.push(self.solve(eye, point, opts)),
            }
        }
    }
}

impl Path {
    /// A Fermat chain's points, each started from the last solved point's crossings
    /// ([`super::chain::solve_chain_from`]), finished and polished as [`Path::solve`] does; a
    /// point whose warm solve does not stand is solved cold, and one with no answer answered by
    /// [`Path::solve`] (its reason).
    fn chain_many(
        &self,
        unfolded: &super::path::Unfolded,
        eye: Vec3,
        points: &[Vec3],
        opts: &SolveOptions,
        out: &mut Vec<Solution>,
    ) {
        let k = unfolded.refractions;
        let (planes, indices) = (&unfolded.planes[..k], &unfolded.indices[..=k]);
        let mut last: Option<[Vec3; MAX_EVENTS]> = None;
        // One point from a start (`None`: cold), finished and polished as `Path::solve` does.
        let solve_from = |point: Vec3, start: Option<&[Vec3]>| {
            let route =
                super::chain::solve_chain_from(eye, planes, indices, unfolded.mirror(point), opts, start)
                    .ok()?;
            let s = self.finish(unfolded, &route, opts).ok()?;
            let s = self.polish(eye, point, s, opts.fresnel);
            (s.is_solved() && s.is_finite()).then_some((s, route))
        };
        for &point in points {
            let solved = if point.is_finite() {
                // Warm from the last point's crossings; where that does not stand, cold.
                last.as_ref()
                    .and_then(|crossings| solve_from(point, Some(&crossings[..k])))
                    .or_else(|| solve_from(point, None))
            } else {
                None
            };
            let s = match solved {
                Some((s, route)) => {
                    let mut crossings = [Vec3::ZERO; MAX_EVENTS];
                    crossings[..k].copy_from_slice(&route.points[1..=k]);
                    last = Some(crossings);
                    s
                }
                // The general solve says why, naming the event as it does.
                None => {
                    last = None;
                    self.solve(eye, point, opts)
                }
            };
            out.push(s);
        }
    }
}

/// The slab's transmission for one eye, set up once: the stack equation of its three layers
/// reduced to one square root, `g(t) = h_lin t + hr t / sqrt(1 + c t^2) - X` (the layers of the
/// smaller index enter linearly; those of the larger index, the glass or the medium on both
/// sides, share one term).
#[derive(Clone, Copy, Debug)]
struct SlabEye {
    eye: Vec3,
    /// From the eye into the slab.
    u: Vec3,
    far_point: Vec3,
    far_len: Real,
    /// The eye's layer.
    h0: Real,
    thickness: Real,
    glass_denser: bool,
    /// `n_min / n_max` and `1 - (n_min / n_max)^2`, its square root.
    r: Real,
    c: Real,
    sqrt_c: Real,
    n_min: Real,
    n: [Real; 3],
}

impl Slab {
    /// The virtual vertices of many points seen from one eye through the slab
    /// ([`Slab::refraction`] of each, into `out`, cleared first). The eye's set-up is done once,
    /// the slab equation is solved in its three-layer form (one square root an iteration) from the
    /// last point's root, and any point off the common case (on a face within rounding, on the
    /// eye's side) goes to the general solver. Each answer is [`Slab::refraction`]'s within a
    /// few ulps (and its iterations fewer: Halley's steps; under a tight `max_iterations` it may
    /// converge where the one-point solve does not).
    pub fn refraction_many(&self, eye: Vec3, points: &[Vec3], opts: &SolveOptions, out: &mut Vec<Solution>) {
        out.clear();
        out.reserve(points.len());
        let Some(setup) = self.eye_setup(eye) else {
            out.extend(points.iter().map(|p| self.refraction(eye, *p, opts)));
            return;
        };
        let mut start = None;
        for &point in points {
            match setup.solve(point, opts, start) {
                Some((s, tau)) => {
                    start = Some(tau);
                    out.push(s);
                }
                None => out.push(self.refraction(eye, point, opts)),
            }
        }
    }

    fn eye_setup(&self, eye: Vec3) -> Option<SlabEye> {
        // The slab as `refraction` checks it (its fields are public): indices in range, unit
        // normals (the path's events are normalised); else every point goes to the general solve.
        let path = self.transmission_path(eye).ok()?;
        path.validate().ok()?;
        let [near, far] = [path.events()[0].plane, path.events()[1].plane];
        let u = -near.normal;
        let h0 = (near.point - eye).dot(u);
        // The eye on a face within rounding: the general solver's zero layer.
        if !(h0 > 2.0 * Real::EPSILON * (eye.length() + near.point.length())) {
            return None;
        }
        let (ng, nm) = (self.n_glass, self.n_medium);
        let (lo, hi) = if ng > nm { (nm, ng) } else { (ng, nm) };
        let c = ((hi - lo) / hi) * ((hi + lo) / hi);
        if c == 0.0 {
            return None;
        }
        let thickness = (far.point - near.point).dot(u);
        if !(thickness > 2.0 * Real::EPSILON * (far.point.length() + near.point.length())) {
            return None;
        }
        Some(SlabEye {
            eye,
            u,
            far_point: far.point,
            far_len: far.point.length(),
            h0,
            thickness,
            glass_denser: ng > nm,
            r: lo / hi,
            c,
            sqrt_c: math::sqrt(c),
            n_min: lo,
            n: [nm, ng, nm],
        })
    }
}

impl SlabEye {
    /// One point's answer and root, or `None` where the general solver must answer.
    fn solve(&self, point: Vec3, opts: &SolveOptions, start: Option<Real>) -> Option<(Solution, Real)> {
        let u = self.u;
        let h2 = (point - self.far_point).dot(u);
        // Strictly behind the far face by more than the general solver's rounding bound
        // (`|P| <= |P|_1`, so this is the stricter test).
        if !(h2 > 2.0 * Real::EPSILON * (self.far_len + point.abs().element_sum())) || !point.is_finite() {
            return None;
        }
        let rel = point - self.eye;
        let lateral = rel - rel.dot(u) * u;
        let x = lateral.length();
        if !(x > 0.0) {
            return None;
        }
        let e = lateral / x;
        let (h0, h1) = (self.h0, self.thickness);
        let (h_lin, hr) = if self.glass_denser {
            (h0 + h2, h1 * self.r)
        } else {
            (h1, (h0 + h2) * self.r)
        };
        let term = Term {
            hr,
            c: self.c,
            sqrt_c: self.sqrt_c,
        };
        let (tau, iterations) = root(h_lin, &[term], x, opts.max_iterations, start)?;
        let [nm, ng, _] = self.n;
        let t0 = layer_tan(tau, self.n_min, nm);
        let t1 = layer_tan(tau, self.n_min, ng);
        let (sec0, sec1) = (math::sqrt(1.0 + t0 * t0), math::sqrt(1.0 + t1 * t1));
        let d0 = (u + t0 * e) / sec0;
        let (cos0, cos1) = (1.0 / sec0, 1.0 / sec1);
        // Fresnel is symmetric: leaving the glass at `cos1` reflects as entering it at `cos0`;
        // the exact reflectance from both cosines, which the solve has.
        let t = match opts.fresnel {
            crate::FresnelModel::Exact => {
                let rs = (nm * cos0 - ng * cos1) / (nm * cos0 + ng * cos1);
                let rp = (nm * cos1 - ng * cos0) / (nm * cos1 + ng * cos0);
                1.0 - (0.5 * (rs * rs + rp * rp)).clamp(0.0, 1.0)
            }
            model => event_weight(model, Interaction::Refract, cos0, nm, ng),
        };
        // `V = E + (X / tan(theta_0)) u + X e`: the point of the eye ray at the point's offset.
        let virtual_vertex = self.eye + (x / t0) * u + x * e;
        let (condition, fragile) = self.conditioning(tau, [t0, t1], [sec0, sec1], [h0, h1, h2], rel.length());
        let s = Solution {
            status: Status::Solved,
            virtual_vertex,
            direction: d0,
            theta: math::atan(t0),
            phi: math::atan(t1),
            weight: (t * t).clamp(0.0, 1.0),
            iterations,
            images: 1,
            condition,
            fragile,
        };
        (s.is_finite() && t0 > 0.0).then_some((s, tau))
    }
}

impl SlabEye {
    /// [`super::stack::conditioning_of`] for the slab's three layers, from the solve's tangents and
    /// secants (`[eye's and point's, glass's]`).
    fn conditioning(
        &self,
        tau: Real,
        tan: [Real; 2],
        sec: [Real; 2],
        h: [Real; 3],
        dist_pe: Real,
    ) -> (Real, bool) {
        let [nm, ng, _] = self.n;
        let (inv_m, inv_g) = (sec[0] / nm, sec[1] / ng);
        let (hm, hg) = (h[0] + h[2], h[1]);
        let a = hm * inv_m + hg * inv_g;
        let fs = hm * inv_m * sec[0] * sec[0] + hg * inv_g * sec[1] * sec[1];
        let b = hm * inv_m * inv_m * inv_m + hg * inv_g * inv_g * inv_g;
        // `sin(theta_m)` in the layers of the smallest index.
        let (t_m, sec_m) = if self.glass_denser {
            (tan[0], sec[0])
        } else {
            (tan[1], sec[1])
        };
        let s = self.n_min * t_m / sec_m;
        let dist = nm * a;
        let fragile = 1.0 / (1.0 + tau * tau) <= 16.0 * Real::EPSILON * (1.0 + nm / self.n_min);
        if !(fs > 0.0 && dist > 0.0 && dist_pe > 0.0) {
            return (1.0, fragile);
        }
        let column2 = |ds: Real, da: Real, dx: Real| -> Real {
            let da = if tau <= 1.0 {
                da + s * ds * b
            } else {
                (dx - a * ds) / s
            };
            let along = nm * da;
            let across = dist * ds * sec[0] / nm;
            along * along + across * across
        };
        let by_x = column2(1.0 / fs, 0.0, 1.0);
        let by_depth = column2(-tan[0] / fs, inv_m, 0.0);
        let largest = math::sqrt(by_x.max(by_depth).max(1.0));
        let condition = largest * dist_pe / dist;
        (
            if condition.is_finite() {
                condition
            } else {
                Real::MAX
            },
            fragile,
        )
    }
}

/// About `sqrt(eps)` of this precision: `2^-26` in f64, `2^-11` in f32 (`sqrt(eps)` is
/// `2^-11.5`; the cube of either is below the precision's rounding).
const SQRT_EPS: Real = if Real::EPSILON > 1e-10 {
    1.0 / 2048.0
} else {
    1.0 / 67108864.0
};

/// A term of the stack equation: the layers of one index above the smallest, `hr t / sqrt(1 + c t^2)`
/// (`hr = sum h_j r_j`, `r = n_min / n`, `c = 1 - r^2`).
#[derive(Clone, Copy, Debug, Default)]
struct Term {
    hr: Real,
    c: Real,
    sqrt_c: Real,
}

/// The root of `g(t) = h_lin t + sum_i hr_i t / sqrt(1 + c_i t^2) - x` (the stack equation with
/// its layers grouped by index, see [`super::stack::solve_tan_from`], whose bracket and safeguards
/// it keeps) by Halley's steps, from `start` where it lies in the bracket.
fn root(
    h_lin: Real,
    terms: &[Term],
    x: Real,
    max_iterations: u32,
    start: Option<Real>,
) -> Option<(Real, u32)> {
    let (mut s, mut sup) = (h_lin, 0.0 as Real);
    for term in terms {
        s += term.hr;
        sup += term.hr / term.sqrt_c;
    }
    if !(h_lin > 0.0 && s > 0.0) {
        return None;
    }
    let lo = if x > sup {
        (x / s).max((x - sup) / h_lin)
    } else {
        x / s
    };
    let hi = x / h_lin;
    if !hi.is_finite() {
        return None;
    }
    let (mut a, mut b) = (lo, hi.max(lo));
    let mut t = match start {
        Some(t0) if t0 > a && t0 < b => t0,
        _ => lo,
    };
    for iterations in 1..=max_iterations {
        // `g`, `g'` and `g''`: Halley's steps, cubic, two or three from the bound.
        let (mut g, mut dg, mut ddg) = (h_lin * t - x, h_lin, 0.0 as Real);
        if t <= 1.0 {
            for term in terms {
                let w = 1.0 + term.c * t * t;
                let iw = 1.0 / w;
                let p = term.hr * iw / math::sqrt(w);
                g += p * t * w;
                dg += p;
                ddg -= 3.0 * term.c * t * p * iw;
            }
        } else {
            let q = 1.0 / t;
            for term in terms {
                let w = q * q + term.c;
                let iw = 1.0 / w;
                let p = term.hr * iw / math::sqrt(w);
                g += p * w;
                dg += p * (q * q * q);
                ddg -= 3.0 * term.c * (q * q * q * q) * p * iw;
            }
        }
        if g == 0.0 {
            return Some((t, iterations));
        }
        if g < 0.0 {
            a = t;
        } else {
            b = t;
        }
        if b - a <= 4.0 * Real::EPSILON * b {
            return Some((t, iterations));
        }
        let newton = g / dg;
        if math::abs(newton) <= 2.0 * Real::EPSILON * t || math::abs(g) <= 8.0 * Real::EPSILON * x {
            return Some((t - newton, iterations));
        }
        let den = 2.0 * dg * dg - g * ddg;
        let step = if den > 0.0 { 2.0 * g * dg / den } else { newton };
        let mut next = t - step;
        // A Halley step below `sqrt(eps)` of the root leaves an error of its cube: done.
        if den > 0.0 && math::abs(step) <= SQRT_EPS * t && next > a && next < b {
            return Some((next, iterations));
        }
        if !(next > a && next < b) {
            next = if a > 0.0 && b > 4.0 * a {
                math::sqrt(a * b)
            } else {
                0.5 * (a + b)
            };
        }
        t = next;
    }
    None
}

/// A parallel chain seen from one eye, set up once: the normal's orientation, the layers between
/// the planes (fixed: only the point's layer depends on the point) and the stack equation's terms
/// grouped by index, `g(tau) = h_lin tau + sum_g hr_g tau / sqrt(1 + c_g tau^2) - x` with `tau`
/// the tangent in the layers of the smallest index. [`Path::solve_many`] answers points with their
/// routes through it, [`StackEye::vertex`] with the virtual vertex alone; `None` where the general
/// solve must ([`super::stack::solve_stack_from`]: the point on a plane within rounding, on the other
/// side, straight along the normal).
#[derive(Clone, Copy, Debug)]
pub struct StackEye {
    eye: Vec3,
    u: Vec3,
    /// `u` is the first plane's normal (else its opposite): the general solve's orientation for
    /// points with `(M - E).n > 0` (else `< 0`).
    along_normal: bool,
    /// The planes (the first `k`) and the layers' indices (the first `k + 1`).
    planes: [Plane; MAX_EVENTS],
    indices: [Real; MAX_EVENTS + 1],
    k: usize,
    /// Every layer's thickness but the point's (`h[k]`, per point).
    h: [Real; MAX_EVENTS + 1],
    n_min: Real,
    /// The layers of the smallest index but the point's, and the other groups' fixed terms.
    h_lin: Real,
    terms: [Term; MAX_EVENTS + 1],
    groups: usize,
    /// Each layer's group (`usize::MAX`: the smallest index), its group's index.
    group_of: [usize; MAX_EVENTS + 1],
    group_n: [Real; MAX_EVENTS + 1],
}

/// A point's stack equation in a [`StackEye`]: its lateral distance and direction, its own
/// layer's thickness, and the root.
struct Rooting {
    rel: Vec3,
    x: Real,
    e: Vec3,
    hk: Real,
    tau: Real,
    iterations: u32,
}

impl StackEye {
    /// The set-up of `planes` (parallel, in order from the eye, at most [`MAX_EVENTS`]: an unfolded
    /// stack, [`super::path::Unfolded::is_parallel`]; only the first plane's normal is read, the
    /// others' are not checked) with the indices of the `planes.len() + 1` layers, seen from
    /// `eye`: `None` where the general solve must answer every point (no plane, the eye on the
    /// first plane, planes out of order, indices that do not match).
    pub fn new(eye: Vec3, planes: &[Plane], indices: &[Real]) -> Option<Self> {
        let k = planes.len();
        if k == 0 || k > MAX_EVENTS || indices.len() != k + 1 || !eye.is_finite() {
            return None;
        }
        let n0 = planes[0].normal;
        let along_normal = (planes[0].point - eye).dot(n0) > 0.0;
        let u = if along_normal { n0 } else { -n0 };
        let mut h = [0.0 as Real; MAX_EVENTS + 1];
        for j in 0..k {
            let (a, b) = if j == 0 {
                (eye, planes[0].point)
            } else {
                (planes[j - 1].point, planes[j].point)
            };
            let hj = (b - a).dot(u);
            let err = 2.0 * Real::EPSILON * (a.length() + b.length());
            // The eye on the first plane, or planes out of order: the general solve's cases.
            if hj < -err || (j == 0 && hj <= err) {
                return None;
            }
            h[j] = if hj <= err { 0.0 } else { hj };
        }
        let n_min = super::stack::smallest(indices);
        let mut own_planes = [planes[0]; MAX_EVENTS];
        own_planes[..k].copy_from_slice(planes);
        let mut own_indices = [0.0 as Real; MAX_EVENTS + 1];
        own_indices[..=k].copy_from_slice(indices);
        let mut out = Self {
            eye,
            u,
            along_normal,
            planes: own_planes,
            indices: own_indices,
            k,
            h,
            n_min,
            h_lin: 0.0,
            terms: [Term::default(); MAX_EVENTS + 1],
            groups: 0,
            group_of: [usize::MAX; MAX_EVENTS + 1],
            group_n: [0.0; MAX_EVENTS + 1],
        };
        for (j, &nj) in indices.iter().enumerate() {
            let c = ((nj - n_min) / nj) * ((nj + n_min) / nj);
            if c == 0.0 {
                continue;
            }
            let g = match out.group_n[..out.groups].iter().position(|&n| n == nj) {
                Some(g) => g,
                None => {
                    let g = out.groups;
                    out.groups += 1;
                    out.group_n[g] = nj;
                    out.terms[g] = Term {
                        hr: 0.0,
                        c,
                        sqrt_c: math::sqrt(c),
                    };
                    g
                }
            };
            out.group_of[j] = g;
        }
        for j in 0..k {
            match out.group_of[j] {
                usize::MAX => out.h_lin += h[j],
                g => out.terms[g].hr += h[j] * (n_min / indices[j]),
            }
        }
        Some(out)
    }

    /// A warm start for [`StackEye::vertex`]: the root of the eye ray through `toward` (a
    /// neighbouring point's virtual vertex), the tangent in the layers of the smallest index of a
    /// ray whose tangent to the normal in the eye's layer is `t0` (`n sin(theta)` is the same in
    /// every layer); `None` where that ray has none (along the normal, away from the planes, or
    /// past the critical angle).
    pub fn root_toward(&self, toward: Vec3) -> Option<Real> {
        let d = toward - self.eye;
        let along = d.dot(self.u);
        let t0 = (d - along * self.u).length() / along;
        if !(t0 > 0.0 && t0.is_finite()) {
            return None;
        }
        // In tangents, `tan(theta_m) = r t0 / sqrt(1 - (r^2 - 1) t0^2)` with `r = n_0 / n_min`
        // (no cancellation near grazing; none past the critical angle).
        let r = self.indices[0] / self.n_min;
        let tau = r * t0 / math::sqrt(1.0 - (r - 1.0) * (r + 1.0) * t0 * t0);
        (tau > 0.0 && tau.is_finite()).then_some(tau)
    }

    /// The eye ray's tangent (to the planes' normal) in the eye's layer of the root `tau`.
    fn eye_tan(&self, tau: Real) -> Real {
        match self.group_of[0] {
            usize::MAX => tau,
            g => layer_tan(tau, self.n_min, self.group_n[g]),
        }
    }

    /// The virtual vertex of an (unfolded) point and its root, or `None` for the general solve:
    /// the root of the stack equation from `start` (a neighbouring point's root, or none: from its
    /// lower bound), the vertex `E + (x / tan(theta_0)) u + x e` on the eye ray at the point's
    /// lateral distance `x` along its lateral direction `e`. The virtual vertex of the route
    /// [`Path::solve_many`] finds through it, to the bit, without the route, its conditioning and
    /// its weights.
    pub fn vertex(&self, point: Vec3, opts: &SolveOptions, start: Option<Real>) -> Option<(Vec3, Real)> {
        let r = self.rooting(point, opts, start)?;
        let t0 = self.eye_tan(r.tau);
        if !(t0 > 0.0) {
            return None;
        }
        Some((self.eye + (r.x / t0) * self.u + r.x * r.e, r.tau))
    }

    /// A point's stack equation solved, or `None` for the general solve.
    fn rooting(&self, point: Vec3, opts: &SolveOptions, start: Option<Real>) -> Option<Rooting> {
        let (k, u) = (self.k, self.u);
        let rel = point - self.eye;
        let side = rel.dot(if self.along_normal { u } else { -u });
        if !(if self.along_normal {
            side >= 0.0
        } else {
            side < 0.0
        }) || !point.is_finite()
        {
            return None;
        }
        let last = self.planes[k - 1].point;
        let hk = (point - last).dot(u);
        if !(hk > 2.0 * Real::EPSILON * (last.length() + point.length())) {
            return None;
        }
        let lateral = rel - rel.dot(u) * u;
        let x = lateral.length();
        if !(x > 0.0) {
            return None;
        }
        let e = lateral / x;
        let (mut h_lin, mut terms) = (self.h_lin, self.terms);
        match self.group_of[k] {
            usize::MAX => h_lin += hk,
            g => terms[g].hr += hk * (self.n_min / self.indices[k]),
        }
        let (tau, iterations) = root(h_lin, &terms[..self.groups], x, opts.max_iterations, start)?;
        Some(Rooting {
            rel,
            x,
            e,
            hk,
            tau,
            iterations,
        })
    }

    /// The route to the (unfolded) point and its root, as [`super::stack::solve_stack_from`]
    /// gives them, or `None` for the general solve.
    fn solve(&self, point: Vec3, opts: &SolveOptions, start: Option<Real>) -> Option<(Route, Real)> {
        let (k, u) = (self.k, self.u);
        let Rooting {
            rel,
            x,
            e,
            hk,
            tau,
            iterations,
        } = self.rooting(point, opts, start)?;

        // One tangent and direction per group.
        let mut group_tan = [0.0 as Real; MAX_EVENTS + 1];
        let mut group_dir = [u; MAX_EVENTS + 1];
        for g in 0..self.groups {
            group_tan[g] = layer_tan(tau, self.n_min, self.group_n[g]);
            group_dir[g] = super::stack::direction(u, e, group_tan[g]);
        }
        let dir_min = super::stack::direction(u, e, tau);
        let mut h = self.h;
        h[k] = hk;
        let mut tan = [0.0 as Real; MAX_EVENTS + 1];
        let mut route = Route {
            points: [self.eye; MAX_EVENTS + 2],
            dirs: [u; MAX_EVENTS + 1],
            refractions: k,
            virtual_vertex: self.eye,
            iterations,
            condition: 0.0,
            fragile: false,
        };
        let (mut depth, mut lat) = (0.0 as Real, 0.0 as Real);
        for j in 0..=k {
            let (t, d) = match self.group_of[j] {
                usize::MAX => (tau, dir_min),
                g => (group_tan[g], group_dir[g]),
            };
            tan[j] = t;
            route.dirs[j] = d;
            if j < k {
                depth += h[j];
                lat += h[j] * t;
                route.points[j + 1] = self.eye + depth * u + lat * e;
            }
        }
        route.points[k + 1] = point;
        if !(tan[0] > 0.0) {
            return None;
        }
        route.virtual_vertex = self.eye + (x / tan[0]) * u + x * e;
        let (condition, fragile) = super::stack::conditioning_of(
            tau,
            &tan[..=k],
            &h[..=k],
            &self.indices[..=k],
            self.n_min,
            rel.length(),
        );
        route.condition = condition;
        route.fragile = fragile;
        Some((route, tau))
    }
}

impl Cuboid {
    /// [`Cuboid::solve`] of every point from one eye through one class, into `out` (cleared
    /// first): the class's path is built once and solved by [`Path::solve_many`].
    pub fn solve_many(
        &self,
        eye: Vec3,
        points: &[Vec3],
        key: &ClassKey,
        opts: &SolveOptions,
        out: &mut Vec<Solution>,
    ) {
        out.clear();
        match self.path(key) {
            Ok(p) if eye.is_finite() && !self.contains(eye) => p.solve_many(eye, points, opts, out),
            // Each point says why as the one-point solve does (a non-finite point first).
            _ => out.extend(points.iter().map(|p| self.solve(eye, *p, key, opts))),
        }
    }
}

/// Points along a mesh, each solved from its predecessor's eye ray: the warm start of curved glass.
fn along<F>(points: &[Vec3], out: &mut Vec<Solution>, mut solve: F)
where
    F: FnMut(Vec3, Option<Vec3>) -> Solution,
{
    out.clear();
    out.reserve(points.len());
    let mut last: Option<Vec3> = None;
    for &p in points {
        let s = solve(p, last);
        last = s.is_solved().then_some(s.direction);
        out.push(s);
    }
}

impl Sphere {
    /// Every point from one eye through one class, into `out` (cleared first), each solved from
    /// its predecessor's eye ray ([`Sphere::solve_toward`]): for points along a mesh, a few
    /// secant steps instead of a scan of the cross-section. Where a class has several images the
    /// answer is the one nearest that ray (the sheet the mesh is on), not necessarily
    /// [`Sphere::solve`]'s nearest the line of sight.
    pub fn solve_many(
        &self,
        eye: Vec3,
        points: &[Vec3],
        key: &ClassKey,
        opts: &SolveOptions,
        out: &mut Vec<Solution>,
    ) {
        along(points, out, |p, last| self.solve_toward(eye, p, key, opts, last));
    }
}

impl Cylinder {
    /// Every point from one eye through one class, into `out` (cleared first), each solved from
    /// its predecessor's eye ray ([`Cylinder::solve_toward`]), as [`Sphere::solve_many`].
    pub fn solve_many(
        &self,
        eye: Vec3,
        points: &[Vec3],
        key: &ClassKey,
        opts: &SolveOptions,
        out: &mut Vec<Solution>,
    ) {
        along(points, out, |p, last| self.solve_toward(eye, p, key, opts, last));
    }
}

/// Points per task of the `*_parallel` batches: each task warm-starts along its own run of
/// points, so that a run long enough for the starts to pay is kept whole.
#[cfg(feature = "parallel")]
pub const CHUNK: usize = 1024;

/// `solve` over runs of [`CHUNK`] points on rayon's pool, the answers in order into `out`.
#[cfg(feature = "parallel")]
fn in_parallel(points: &[Vec3], out: &mut Vec<Solution>, solve: impl Fn(&[Vec3], &mut Vec<Solution>) + Sync) {
    use rayon::prelude::*;
    let parts: Vec<Vec<Solution>> = points
        .par_chunks(CHUNK)
        .map(|run| {
            let mut part = Vec::new();
            solve(run, &mut part);
            part
        })
        .collect();
    out.clear();
    out.reserve(points.len());
    for part in parts {
        out.extend(part);
    }
}

#[cfg(feature = "parallel")]
impl Path {
    /// [`Path::solve_many`] on rayon's pool, by runs of [`CHUNK`] points (the same answers but for the roots' rounding: each run's first point starts cold).
    pub fn solve_many_parallel(
        &self,
        eye: Vec3,
        points: &[Vec3],
        opts: &SolveOptions,
        out: &mut Vec<Solution>,
    ) {
        in_parallel(points, out, |run, part| self.solve_many(eye, run, opts, part));
    }
}

#[cfg(feature = "parallel")]
impl Slab {
    /// [`Slab::refraction_many`] on rayon's pool, by runs of [`CHUNK`] points (the same answers but for the roots' rounding: each run's first point starts cold).
    pub fn refraction_many_parallel(
        &self,
        eye: Vec3,
        points: &[Vec3],
        opts: &SolveOptions,
        out: &mut Vec<Solution>,
    ) {
        in_parallel(points, out, |run, part| {
            self.refraction_many(eye, run, opts, part)
        });
    }
}

/// The `solve_many_parallel` of a primitive: its `solve_many` by runs of [`CHUNK`] points.
#[cfg(feature = "parallel")]
macro_rules! parallel_primitive {
    ($($t:ty),*) => {$(
        impl $t {
            /// `solve_many` on rayon's pool, by runs of [`CHUNK`] points, each run warm-started
            /// along itself (the same answers but where a run's first point starts cold).
            pub fn solve_many_parallel(
                &self,
                eye: Vec3,
                points: &[Vec3],
                key: &ClassKey,
                opts: &SolveOptions,
                out: &mut Vec<Solution>,
            ) {
                in_parallel(points, out, |run, part| self.solve_many(eye, run, key, opts, part));
            }
        }
    )*};
}
#[cfg(feature = "parallel")]
parallel_primitive!(Cuboid, Sphere, Cylinder);

const _: () = assert!(MAX_EVENTS >= 2);
