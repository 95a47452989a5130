use super::path::Route;
use super::plane::Plane;
use crate::{MAX_EVENTS, NoPath, SolveOptions};

/// A stack of parallel layers seen along their common normal: the thickness `h[j]` of layer `j`
/// along the normal (layer 0 holds the eye, the last layer the point) and its index `n[j]`.
///
/// The eye ray crosses layer `j` at the angle `theta_j` with `n_j sin(theta_j) = s` (Snell's
/// invariant), and reaches the lateral offset
/// `X = sum_j h_j tan(theta_j)`, which is Eq. (6) for one slab in air
/// (`x_m = (y_m - H) tan(theta) + H tan(asin(n1/n2 sin(theta)))`) and Eqs. (12), (15), (22) after
/// unfolding. With `m` the layer of the smallest index, `tau = tan(theta_m)`, `r_j = n_m / n_j`
/// and `c_j = 1 - r_j^2`:
///
/// `g(tau) = sum_j h_j r_j tau / sqrt(1 + c_j tau^2) - X = 0`,
///
/// an increasing, concave function of `tau >= 0`, bracketed by `X / sum_j h_j r_j <= tau <= X / H_m`
/// (`H_m` the thickness of the layers of the smallest index: `X/(A + kH) <= tan(theta) <= X/A` for a
/// slab in air), and from below also by `(X - sum_j h_j r_j / sqrt(c_j)) / H_m`. When `H_m = 0` (the eye or the point on a surface of the densest-limited layer) the
/// reach is bounded, `X < sum_j h_j r_j / sqrt(c_j)`; beyond it there is no path.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Layers<'a> {
    /// Thicknesses along the normal, all `>= 0`.
    pub h: &'a [Real],
    /// Indices, all `> 0`.
    pub n: &'a [Real],
}

/// The root `tau = tan(theta_m)` of the stack equation and the iterations used.
///
/// Safeguarded Newton: Newton steps from the lower bound increase monotonically to the root (the
/// function is concave); any step that leaves the current bracket is replaced by bisection
/// (geometric when the bracket spans more than a factor of 4). Never returns NaN.
pub fn solve_tan(layers: &Layers<'_>, x: Real, max_iterations: u32) -> Result<(Real, u32), NoPath> {
    solve_tan_from(layers, x, max_iterations, None)
}

/// [`solve_tan`] started from `start` (a neighbouring point's root) where it lies inside the
/// bracket, else from the lower bound. A Newton step from above the root lands below it (the
/// function is concave), from where the steps climb monotonically as before; two or three steps
/// from a neighbour's root instead of five to eight from the bound.
pub fn solve_tan_from(
    layers: &Layers<'_>,
    x: Real,
    max_iterations: u32,
    start: Option<Real>,
) -> Result<(Real, u32), NoPath> {
    let len = layers.h.len().min(layers.n.len()).min(MAX_EVENTS + 1);
    let (h, n) = (&layers.h[..len], &layers.n[..len]);
    let mut n_min = Real::INFINITY;
    for &nj in n {
        n_min = n_min.min(nj);
    }
    // The layers of the smallest index enter `g` as `h_min tau` (their `r = 1`, `c = 0`); only the
    // others, `hr[i] = h_j r_j` and `c[i]`, need a square root per evaluation.
    let mut hr = [0.0 as Real; MAX_EVENTS + 1];
    let mut c = [0.0 as Real; MAX_EVENTS + 1];
    let mut m = 0;
    let (mut s, mut h_min, mut sup, mut curv) = (0.0 as Real, 0.0 as Real, 0.0 as Real, 0.0 as Real);
    for j in 0..len {
        let r = n_min / n[j];
        let cj = ((n[j] - n_min) / n[j]) * ((n[j] + n_min) / n[j]);
        s += h[j] * r;
        if cj == 0.0 {
            h_min += h[j];
        } else {
            let sc = math::sqrt(cj);
            sup += h[j] * r / sc;
            curv += h[j] * r / (2.0 * cj * sc);
            if h[j] != 0.0 {
                hr[m] = h[j] * r;
                c[m] = cj;
                m += 1;
            }
        }
    }
    if !(x > 0.0) {
        return Ok((0.0, 0));
    }
    if !(s > 0.0) {
        return Err(NoPath::Unreachable);
    }
    // A second lower bound: the layers of larger index reach at most `sup` laterally (their
    // `tan` tends to `r_j / sqrt(c_j)`), so those of the smallest index carry at least the rest.
    // Near grazing it is within a hair of the root, where Newton from `x / s` crawls up the
    // saturating layers (111 steps with the eye 1e-8 from a face at 1e-6 rad from grazing).
    let lo = if h_min > 0.0 && x > sup {
        (x / s).max((x - sup) / h_min)
    } else {
        x / s
    };
    let hi = if h_min > 0.0 {
        x / h_min
    } else {
        if !(x < sup) {
            return Err(NoPath::Unreachable);
        }
        math::sqrt(curv / (sup - x))
    };
    if !hi.is_finite() {
        return Err(NoPath::Unreachable);
    }
    let (hr, c) = (&hr[..m], &c[..m]);
    let eval = |t: Real| -> (Real, Real) {
        let (mut g, mut dg) = (h_min * t - x, h_min);
        if t <= 1.0 {
            for i in 0..hr.len() {
                let w = 1.0 + c[i] * t * t;
                let sw = math::sqrt(w);
                g += hr[i] * t / sw;
                dg += hr[i] / (w * sw);
            }
        } else {
            let q = 1.0 / t;
            for i in 0..hr.len() {
                let w = q * q + c[i];
                let sw = math::sqrt(w);
                g += hr[i] / sw;
                dg += hr[i] * (q * q * q) / (w * sw);
            }
        }
        (g, dg)
    };
    let (mut a, mut b) = (lo, hi.max(lo));
    let mut t = match start {
        Some(t0) if t0 > a && t0 < b => t0,
        _ => lo,
    };
    let mut iterations = 0;
    while iterations < max_iterations {
        iterations += 1;
        let (g, dg) = eval(t);
        if g == 0.0 {
            return Ok((t, iterations));
        }
        if g < 0.0 {
            a = t;
        } else {
            b = t;
        }
        if b - a <= 4.0 * Real::EPSILON * b {
            return Ok((t, iterations));
        }
        let step = g / dg;
        // At the rounding floor of `g` (its terms sum to about `2 x`), or of `t`: where the
        // layers of the smallest index are thin (the eye 1e-8 from a face near grazing) `dg` is
        // tiny and the rounding of `g` alone moves `t` by many of its ulps a step.
        if math::abs(step) <= 2.0 * Real::EPSILON * t || math::abs(g) <= 8.0 * Real::EPSILON * x {
            return Ok((t - step, iterations));
        }
        let mut next = t - step;
        if !(next > a && next < b) {
            next = if a > 0.0 && b > 4.0 * a {
                math::sqrt(a * b)
            } else {
                0.5 * (a + b)
            };
        }
        t = next;
    }
    Err(NoPath::NotConverged)
}

/// `tan(theta_j) = r_j tau / sqrt(1 + c_j tau^2)` for a layer of index `n_j` when the layer of the
/// smallest index `n_min` has `tan = tau`; written to neither overflow nor lose digits.
#[inline]
pub fn layer_tan(tau: Real, n_min: Real, n_j: Real) -> Real {
    let r = n_min / n_j;
    let c = ((n_j - n_min) / n_j) * ((n_j + n_min) / n_j);
    if tau <= 1.0 {
        r * tau / math::sqrt(1.0 + c * tau * tau)
    } else {
        let q = 1.0 / tau;
        r / math::sqrt(q * q + c)
    }
}

/// `tan(theta_j) / tan(theta_0)`, finite at normal incidence (where it tends to `n_0 / n_j`): the
/// stable form of the chapter's `tan(phi)/tan(theta)` (`= k cos(theta)/cos(phi)`).
#[inline]
pub fn tan_ratio(tau: Real, n_min: Real, n_0: Real, n_j: Real) -> Real {
    let c0 = ((n_0 - n_min) / n_0) * ((n_0 + n_min) / n_0);
    let cj = ((n_j - n_min) / n_j) * ((n_j + n_min) / n_j);
    let ratio = if tau <= 1.0 {
        math::sqrt((1.0 + c0 * tau * tau) / (1.0 + cj * tau * tau))
    } else {
        let q2 = 1.0 / (tau * tau);
        math::sqrt((q2 + c0) / (q2 + cj))
    };
    (n_0 / n_j) * ratio
}

/// The unit direction `(u + t e) / sqrt(1 + t^2)` of a ray at `tan = t` from the normal `u` towards `e`.
#[inline]
pub fn direction(u: Vec3, e: Vec3, t: Real) -> Vec3 {
    if t <= 1.0 {
        (u + t * e) / math::sqrt(1.0 + t * t)
    } else {
        let q = 1.0 / t;
        (q * u + e) / math::sqrt(q * q + 1.0)
    }
}

/// A parallel chain set up for one eye and point: the common normal `u` (oriented from the eye
/// towards the point), the layers' thicknesses along it, the lateral offset `X` of the point and
/// its direction `e` (perpendicular to `u`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Setup {
    /// The unit normal, from the eye towards the point.
    pub u: Vec3,
    /// The unit lateral direction (any perpendicular one when `x = 0`).
    pub e: Vec3,
    /// The lateral offset `X >= 0`.
    pub x: Real,
    /// The layers' thicknesses, `h[0]` the eye's, `h[k]` the point's (layers within rounding of
    /// zero are zero).
    pub h: [Real; MAX_EVENTS + 1],
    /// The number of planes `k`.
    pub planes: usize,
}

impl Setup {
    /// Measures the chain from `eye` to `point`.
    ///
    /// Errors: [`NoPath::WrongSide`] naming the first layer of negative thickness (the planes out
    /// of order for this path; `planes.len()` for the point); no planes, or fewer than `k + 1`
    /// indices: [`crate::InvalidInput::TooManyEvents`].
    pub fn new(eye: Vec3, planes: &[Plane], point: Vec3) -> Result<Self, NoPath> {
        let k = planes.len().min(MAX_EVENTS);
        if k == 0 {
            return Err(NoPath::InvalidInput(crate::InvalidInput::TooManyEvents));
        }
        let rel = point - eye;
        let mut u = planes[0].normal;
        if rel.dot(u) < 0.0 {
            u = -u;
        }
        // Layer thicknesses along the normal, each from the two points that bound it (not from the
        // eye), so that a 1e-9 slab 1e8 away keeps its digits; `err` bounds each one's rounding.
        // A layer within rounding of zero is zero (the eye or the point on a surface); a negative
        // one means the planes are out of order for this path.
        let mut h = [0.0 as Real; MAX_EVENTS + 1];
        for j in 0..=k {
            let a = if j == 0 { eye } else { planes[j - 1].point };
            let b = if j == k { point } else { planes[j].point };
            let hj = (b - a).dot(u);
            let err = 2.0 * Real::EPSILON * (a.length() + b.length());
            if hj < -err {
                return Err(NoPath::WrongSide { event: j as u8 });
            }
            h[j] = if hj <= err { 0.0 } else { hj };
        }
        let lateral = rel - rel.dot(u) * u;
        let x = lateral.length();
        let e = if x > 0.0 {
            lateral / x
        } else {
            u.any_orthonormal_vector()
        };
        Ok(Self {
            u,
            e,
            x,
            h,
            planes: k,
        })
    }
}

/// The smallest of the indices.
#[inline]
pub fn smallest(n: &[Real]) -> Real {
    let mut n_min = Real::INFINITY;
    for &nj in n {
        n_min = n_min.min(nj);
    }
    n_min
}

/// How far a stack answer can be trusted: the relative condition number of the virtual vertex on
/// the point, and whether the answer lies within rounding of its class's boundary.
///
/// With Snell's invariant `s = n_j sin(theta_j)`, the stack equation is
/// `f(s) = sum_j h_j s / sqrt(n_j^2 - s^2) - X = 0`, `f'(s) = sum_j h_j / (n_j cos^3 theta_j)`, and
/// the virtual vertex is `V = E + n_0 A d`, `A = sum_j h_j / (n_j cos theta_j)`. Moving the point
/// by a unit step across the path's plane turns `V` about the eye (`|dV| = 1`); along `e` (`dX = 1`)
/// and along `u` (`dh_k = 1`) it changes `s` by `ds = 1 / f'` and `-tan(theta_k) / f'`, and
/// `|dV|^2 = (n_0 dA)^2 + (|V - E| ds / (n_0 cos theta_0))^2` with `dA = [1/(n_k cos theta_k)] + s ds B`,
/// `B = sum_j h_j / (n_j cos theta_j)^3`. The condition is the largest of the three over
/// `|V - E| / |P - E|` (the largest column of the Jacobian in the path's frame: within `sqrt(3)`
/// below its norm): 1 for a point seen directly; it grows without bound at grazing incidence and
/// at the critical angle, where `V` runs off to infinity. `P` and `dist_pe` are the unfolded
/// point's (the mirrors keep `|dP|`, not `|P - E|`). Where a term overflows: `Real::MAX`.
///
/// Fragile: the layers of the smallest index meet the light within rounding of grazing
/// (`cos^2 theta_m <= 16 eps (1 + n_0 / n_m)`): the rounding of the returned direction alone may
/// turn the refraction into the layer into a total reflection (the eye in the denser medium, at the
/// critical angle) or miss the plane (grazing). Over the 200,000 slabs of `tests/conditioning.rs`
/// every answer whose ray leaves the path traced forward lies within `3 eps (1 + n_0 / n_m)`.
pub fn conditioning(tau: Real, h: &[Real], n: &[Real], n_min: Real, dist_pe: Real) -> (Real, bool) {
    let len = h.len().min(n.len()).min(MAX_EVENTS + 1);
    let mut tan = [0.0 as Real; MAX_EVENTS + 1];
    for j in 0..len {
        tan[j] = layer_tan(tau, n_min, n[j]);
    }
    conditioning_of(tau, &tan[..len], h, n, n_min, dist_pe)
}

/// [`conditioning`] given each layer's `tan(theta_j)` (as the solve computed them).
pub fn conditioning_of(
    tau: Real,
    tan: &[Real],
    h: &[Real],
    n: &[Real],
    n_min: Real,
    dist_pe: Real,
) -> (Real, bool) {
    let len = tan.len().min(h.len()).min(n.len());
    if len == 0 {
        return (1.0, false);
    }
    let n0 = n[0];
    let sin_m = if tau <= 1.0 {
        tau / math::sqrt(1.0 + tau * tau)
    } else {
        1.0 / math::sqrt(1.0 + 1.0 / (tau * tau))
    };
    let s = n_min * sin_m;
    let (mut fs, mut a, mut b) = (0.0 as Real, 0.0 as Real, 0.0 as Real);
    let (mut sec0, mut inv_k) = (1.0 as Real, 0.0 as Real);
    for j in 0..len {
        let t = tan[j];
        let sec = math::sqrt(1.0 + t * t);
        // 1 / (n_j cos theta_j) and its cube over n_j^2.
        let inv = sec / n[j];
        a += h[j] * inv;
        fs += h[j] * inv * sec * sec;
        b += h[j] * inv * inv * inv;
        if j == 0 {
            sec0 = sec;
        }
        if j + 1 == len {
            inv_k = inv;
        }
    }
    let tan_k = tan[len - 1];
    let dist = n0 * a;
    let cos2_m = 1.0 / (1.0 + tau * tau);
    let fragile = cos2_m <= 16.0 * Real::EPSILON * (1.0 + n0 / n_min);
    if !(fs > 0.0) || !(dist > 0.0) || !(dist_pe > 0.0) {
        return (1.0, fragile);
    }
    // `dA` term by term up to 45 degrees in the layers of the smallest index, beyond from
    // `d(s A) = dX` (as in [`super::derivative::Linear::tangent`]): no cancellation either way.
    let column = |ds: Real, da: Real, dx: Real| -> Real {
        let da = if tau <= 1.0 {
            da + s * ds * b
        } else {
            (dx - a * ds) / s
        };
        let along = n0 * da;
        let across = dist * ds * sec0 / n0;
        math::sqrt(along * along + across * across)
    };
    let by_x = column(1.0 / fs, 0.0, 1.0);
    let by_depth = column(-tan_k / fs, inv_k, 0.0);
    if !(by_x.is_finite() && by_depth.is_finite() && dist.is_finite()) {
        return (Real::MAX, fragile);
    }
    let largest = by_x.max(by_depth).max(1.0);
    let condition = largest * dist_pe / dist;
    (
        if condition.is_finite() && condition > 0.0 {
            condition
        } else {
            Real::MAX
        },
        fragile,
    )
}

/// Solves a chain of parallel refracting planes (after unfolding) from `eye` to `point`.
///
/// `planes[i]` separates layer `i` (index `indices[i]`) from layer `i + 1`; `indices[0]` is the
/// eye's medium. The planes must follow one another from the eye along their common normal, else
/// [`NoPath::WrongSide`] names the first out of order (`planes.len()` for the point).
///
/// The virtual vertex is the chapter's (Eqs. 7, 13, 16, 23): the point of the eye ray with the
/// lateral offset of the (unfolded) point, `V = E + (sum_j h_j tan(theta_j)/tan(theta_0)) u + X e`.
pub fn solve_stack(
    eye: Vec3,
    planes: &[Plane],
    indices: &[Real],
    point: Vec3,
    opts: &SolveOptions,
) -> Result<Route, NoPath> {
    solve_stack_from(eye, planes, indices, point, opts, None).map(|r| r.route)
}

/// The virtual vertex alone of a parallel chain ([`solve_stack`]'s, without the route, the
/// crossings, the weights or the condition): what a renderer draws. `V = E + (X / tan(theta_0)) u
/// + X e`, the point of the eye ray at the point's lateral offset (`E + (sum_j h_j / n_j) n_0 u` at
/// `X = 0`).
///
/// Errors: those of [`solve_stack`].
pub fn solve_vertex(
    eye: Vec3,
    planes: &[Plane],
    indices: &[Real],
    point: Vec3,
    opts: &SolveOptions,
) -> Result<Vec3, NoPath> {
    let k = planes.len().min(MAX_EVENTS);
    if k == 0 || indices.len() < k + 1 {
        return Err(NoPath::InvalidInput(crate::InvalidInput::TooManyEvents));
    }
    let Setup { u, e, x, h, .. } = Setup::new(eye, planes, point)?;
    let n = &indices[..=k];
    let (tau, _) = solve_tan_from(&Layers { h: &h[..=k], n }, x, opts.max_iterations, None)?;
    let t0 = layer_tan(tau, smallest(n), n[0]);
    let depth = if t0 > 0.0 {
        x / t0
    } else {
        let mut d = 0.0 as Real;
        for j in 0..=k {
            d += h[j] * (n[0] / n[j]);
        }
        d
    };
    let v = eye + depth * u + x * e;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(NoPath::NotConverged)
    }
}

/// A solved stack: its route, the root `tau = tan(theta_m)` (a start for a neighbouring point, the
/// linearisation's point) and the set-up it was solved in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rooted {
    /// The route, as [`solve_stack`] returns it.
    pub route: Route,
    /// The root of the stack equation.
    pub tau: Real,
    /// The chain as measured from the eye to the point.
    pub setup: Setup,
}

/// [`solve_stack`] with the root started from `start` (a neighbouring point's, see
/// [`solve_tan_from`]); also returns the root and the set-up.
pub fn solve_stack_from(
    eye: Vec3,
    planes: &[Plane],
    indices: &[Real],
    point: Vec3,
    opts: &SolveOptions,
    start: Option<Real>,
) -> Result<Rooted, NoPath> {
    let k = planes.len().min(MAX_EVENTS);
    if k == 0 || indices.len() < k + 1 {
        return Err(NoPath::InvalidInput(crate::InvalidInput::TooManyEvents));
    }
    let setup = Setup::new(eye, planes, point)?;
    let Setup { u, e, x, h, .. } = setup;
    let n = &indices[..=k];
    let (tau, iterations) = solve_tan_from(&Layers { h: &h[..=k], n }, x, opts.max_iterations, start)?;
    let n_min = smallest(n);
    let mut tan = [0.0 as Real; MAX_EVENTS + 1];
    for j in 0..=k {
        tan[j] = layer_tan(tau, n_min, n[j]);
    }
    let (condition, fragile) = conditioning_of(tau, &tan[..=k], &h[..=k], n, n_min, (point - eye).length());
    let mut route = Route {
        points: [eye; MAX_EVENTS + 2],
        dirs: [u; MAX_EVENTS + 1],
        refractions: k,
        virtual_vertex: eye,
        iterations,
        condition,
        fragile,
    };
    let (mut depth, mut lat, mut depth_v) = (0.0 as Real, 0.0 as Real, 0.0 as Real);
    for j in 0..=k {
        let t = tan[j];
        route.dirs[j] = direction(u, e, t);
        depth_v += h[j] * tan_ratio(tau, n_min, n[0], n[j]);
        if j < k {
            depth += h[j];
            lat += h[j] * t;
            route.points[j + 1] = eye + depth * u + lat * e;
        }
    }
    route.points[k + 1] = point;
    route.virtual_vertex = eye + depth_v * u + x * e;
    Ok(Rooted { route, tau, setup })
}
