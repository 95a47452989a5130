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
    let len = layers.h.len().min(layers.n.len()).min(MAX_EVENTS + 1);
    let (h, n) = (&layers.h[..len], &layers.n[..len]);
    let mut n_min = Real::INFINITY;
    for &nj in n {
        n_min = n_min.min(nj);
    }
    let mut r = [0.0 as Real; MAX_EVENTS + 1];
    let mut c = [0.0 as Real; MAX_EVENTS + 1];
    let (mut s, mut h_min, mut sup, mut curv) = (0.0 as Real, 0.0 as Real, 0.0 as Real, 0.0 as Real);
    for j in 0..len {
        r[j] = n_min / n[j];
        c[j] = ((n[j] - n_min) / n[j]) * ((n[j] + n_min) / n[j]);
        s += h[j] * r[j];
        if c[j] == 0.0 {
            h_min += h[j];
        } else {
            let sc = math::sqrt(c[j]);
            sup += h[j] * r[j] / sc;
            curv += h[j] * r[j] / (2.0 * c[j] * sc);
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
    let eval = |t: Real| -> (Real, Real) {
        let (mut g, mut dg) = (-x, 0.0 as Real);
        if t <= 1.0 {
            for j in 0..len {
                let w = 1.0 + c[j] * t * t;
                let sw = math::sqrt(w);
                g += h[j] * r[j] * t / sw;
                dg += h[j] * r[j] / (w * sw);
            }
        } else {
            let q = 1.0 / t;
            for j in 0..len {
                let w = q * q + c[j];
                let sw = math::sqrt(w);
                g += h[j] * r[j] / sw;
                dg += h[j] * r[j] * (q * q * q) / (w * sw);
            }
        }
        (g, dg)
    };
    let (mut a, mut b) = (lo, hi.max(lo));
    let mut t = lo;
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
    let k = planes.len().min(MAX_EVENTS);
    if k == 0 || indices.len() < k + 1 {
        return Err(NoPath::InvalidInput(crate::InvalidInput::TooManyEvents));
    }
    let rel = point - eye;
    let mut u = planes[0].normal;
    if rel.dot(u) < 0.0 {
        u = -u;
    }
    // Layer thicknesses along the normal, each from the two points that bound it (not from the
    // eye), so that a 1e-9 slab 1e8 away keeps its digits; `err[j]` bounds each one's rounding.
    let mut h = [0.0 as Real; MAX_EVENTS + 1];
    let mut err = [0.0 as Real; MAX_EVENTS + 1];
    for j in 0..=k {
        let a = if j == 0 { eye } else { planes[j - 1].point };
        let b = if j == k { point } else { planes[j].point };
        h[j] = (b - a).dot(u);
        err[j] = 2.0 * Real::EPSILON * (a.length() + b.length());
    }
    // A layer within rounding of zero is zero (the eye or the point on a surface); a negative
    // one means the planes are out of order for this path.
    for j in 0..=k {
        if h[j] < -err[j] {
            return Err(NoPath::WrongSide { event: j as u8 });
        }
        if h[j] <= err[j] {
            h[j] = 0.0;
        }
    }
    let lateral = rel - rel.dot(u) * u;
    let x = lateral.length();
    let e = if x > 0.0 {
        lateral / x
    } else {
        u.any_orthonormal_vector()
    };
    let n = &indices[..=k];
    let (tau, iterations) = solve_tan(&Layers { h: &h[..=k], n }, x, opts.max_iterations)?;
    let mut n_min = Real::INFINITY;
    for &nj in n {
        n_min = n_min.min(nj);
    }
    let mut route = Route {
        points: [eye; MAX_EVENTS + 2],
        dirs: [u; MAX_EVENTS + 1],
        refractions: k,
        virtual_vertex: eye,
        iterations,
    };
    let (mut depth, mut lat, mut depth_v) = (0.0 as Real, 0.0 as Real, 0.0 as Real);
    for j in 0..=k {
        let t = layer_tan(tau, n_min, n[j]);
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
    Ok(route)
}
