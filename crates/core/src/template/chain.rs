use super::path::Route;
use super::plane::Plane;
use crate::{MAX_EVENTS, NoPath, SolveOptions};

/// A 2x2 matrix `[[a, b], [c, d]]`, the block of the chain's Hessian.
#[derive(Clone, Copy, Debug, PartialEq)]
struct M2 {
    a: Real,
    b: Real,
    c: Real,
    d: Real,
}

impl M2 {
    const ZERO: M2 = M2 {
        a: 0.0,
        b: 0.0,
        c: 0.0,
        d: 0.0,
    };
    fn mul(self, o: M2) -> M2 {
        M2 {
            a: self.a * o.a + self.b * o.c,
            b: self.a * o.b + self.b * o.d,
            c: self.c * o.a + self.d * o.c,
            d: self.c * o.b + self.d * o.d,
        }
    }
    fn apply(self, v: [Real; 2]) -> [Real; 2] {
        [self.a * v[0] + self.b * v[1], self.c * v[0] + self.d * v[1]]
    }
    fn sub(self, o: M2) -> M2 {
        M2 {
            a: self.a - o.a,
            b: self.b - o.b,
            c: self.c - o.c,
            d: self.d - o.d,
        }
    }
    fn transpose(self) -> M2 {
        M2 {
            a: self.a,
            b: self.c,
            c: self.b,
            d: self.d,
        }
    }
    fn inverse(self) -> Option<M2> {
        let det = self.a * self.d - self.b * self.c;
        if !(math::abs(det) > 0.0) || !det.is_finite() {
            return None;
        }
        let i = 1.0 / det;
        Some(M2 {
            a: self.d * i,
            b: -self.b * i,
            c: -self.c * i,
            d: self.a * i,
        })
    }
}

/// `p^T K q` for the segment's curvature `K = (n / l)(I - t t^T)`.
#[inline]
fn curvature(w: Real, t: Vec3, p: Vec3, q: Vec3) -> Real {
    w * (p.dot(q) - p.dot(t) * q.dot(t))
}

/// The smoothed optical path length `sum_j n_j sqrt(|x_{j+1} - x_j|^2 + mu^2)` of the polyline
/// eye, `x`, point (`mu = 0`: the optical path length itself).
fn optical_length(eye: Vec3, x: &[Vec3], point: Vec3, n: &[Real], mu: Real) -> Real {
    let mut prev = eye;
    let mut total = 0.0;
    for (i, xi) in x.iter().enumerate() {
        total += n[i] * math::sqrt((*xi - prev).length_squared() + mu * mu);
        prev = *xi;
    }
    total + n[x.len()] * math::sqrt((point - prev).length_squared() + mu * mu)
}

/// The start of the Newton iteration: the eye ray aimed straight at the point, traced forward through
/// the planes with Snell's law. It meets the planes in the path's order and on their right sides,
/// which keeps Newton away from the kinks of the optical length (a crossing order reversed would
/// pull it towards the edge where two planes meet). `false` when the ray misses a plane or is
/// totally reflected.
fn shooting_start(eye: Vec3, planes: &[Plane], n: &[Real], point: Vec3, x: &mut [Vec3]) -> bool {
    let mut o = eye;
    let mut d = (point - eye).normalize_or_zero();
    for (i, plane) in planes.iter().enumerate() {
        let Some(t) = plane.intersect(o, d) else {
            return false;
        };
        if !(t > 0.0) {
            return false;
        }
        o += t * d;
        x[i] = o;
        let Some(nd) = super::snell::refract(d, plane.normal, n[i], n[i + 1]) else {
            return false;
        };
        d = nd.normalize_or_zero();
    }
    true
}

/// The next smoothing parameter: a thousand times smaller, then exactly zero (below the rounding
/// grain of the crossings).
fn next_mu(mu: Real, grain: Real) -> Real {
    let next = mu * 1e-3;
    if next < 16.0 * Real::EPSILON * grain {
        0.0
    } else {
        next
    }
}

/// Solves a chain of non-parallel refracting planes from `eye` to `point` by Fermat's principle.
///
/// The crossing `x_i` on plane `i` has two coordinates in the plane; the optical path length
/// `L(x_1..x_k) = sum_j n_j |x_{j+1} - x_j|` (`x_0 = E`, `x_{k+1} = M`) is a sum of norms of affine
/// maps with positive weights, hence convex, and its stationary point is Snell's law at every plane.
/// Newton on the block-tridiagonal Hessian (`K_j = n_j/l_j (I - t_j t_j^T)` per segment) with an
/// Armijo backtracking line search converges from the eye ray aimed at the point and traced
/// through the planes (or, failing that, the straight line `E M` intersected with the planes). The answer is then checked: each plane must separate its neighbours on the polyline.
///
/// The virtual vertex lies on the eye ray at the geometric length of the path.
pub fn solve_chain(
    eye: Vec3,
    planes: &[Plane],
    indices: &[Real],
    point: Vec3,
    opts: &SolveOptions,
) -> Result<Route, NoPath> {
    solve_chain_from(eye, planes, indices, point, opts, None)
}

/// [`solve_chain`] started from `start`, the crossings of a neighbouring point's route (one per
/// plane, projected on it): Newton on the exact optical length from there, with no smoothing
/// stages (a neighbour's crossings lie within the quadratic basin; where a segment shrinks to
/// zero near them the iteration may stall, and the caller solves cold). Without a start, or with
/// one that is not finite, as [`solve_chain`].
pub fn solve_chain_from(
    eye: Vec3,
    planes: &[Plane],
    indices: &[Real],
    point: Vec3,
    opts: &SolveOptions,
    start: Option<&[Vec3]>,
) -> Result<Route, NoPath> {
    let k = planes.len().min(MAX_EVENTS);
    if k == 0 || indices.len() < k + 1 {
        return Err(NoPath::InvalidInput(crate::InvalidInput::TooManyEvents));
    }
    let n = &indices[..=k];
    let scale = (point - eye).length().max(Real::MIN_POSITIVE);
    let mut b1 = [Vec3::ZERO; MAX_EVENTS];
    let mut b2 = [Vec3::ZERO; MAX_EVENTS];
    let mut x = [eye; MAX_EVENTS];
    for i in 0..k {
        let (p, q) = planes[i].normal.any_orthonormal_pair();
        b1[i] = p;
        b2[i] = q;
    }
    let warm = match start {
        Some(s) if s.len() >= k && s[..k].iter().all(|p| p.is_finite()) => {
            for i in 0..k {
                x[i] = s[i] - planes[i].signed_distance(s[i]) * planes[i].normal;
            }
            true
        }
        _ => false,
    };
    if !warm && !shooting_start(eye, planes, n, point, &mut x[..k]) {
        // The straight line from the eye to the point, each crossing projected on its plane.
        for i in 0..k {
            let f = (i + 1) as Real / (k + 1) as Real;
            let guess = eye + f * (point - eye);
            x[i] = match planes[i].intersect(eye, point - eye) {
                Some(t) if (0.0..=1.0).contains(&t) => eye + t * (point - eye),
                _ => guess - planes[i].signed_distance(guess) * planes[i].normal,
            };
        }
    }
    // Smoothing homotopy: the optical length has kinks where a segment shrinks to zero (the edge
    // where two planes meet), at which Newton can stall. Each stage minimises the smooth, strictly
    // convex `sqrt(l^2 + mu^2)` version, warm-starting the next with `mu` a thousand times smaller,
    // down to the exact function.
    // Glass of the medium's own index bends nothing: the path is the straight line, whose
    // optical length is flat along it (the iteration below has no curvature to stand on there).
    let uniform = n.iter().all(|v| *v == n[0]);
    if uniform {
        for i in 0..k {
            let t = planes[i].intersect(eye, point - eye).unwrap_or(0.0);
            x[i] = eye + t * (point - eye);
        }
    }
    // The rounding grain of the crossings: an ulp of their coordinates, which lie up to `reach`
    // from the origin (a path of length 0.02 at 0.5 from the origin moves by ulps of 0.5, not of
    // 0.02): a step or a smoothing below it is at the rounding floor.
    let reach = x[..k]
        .iter()
        .chain([&eye, &point])
        .fold(0.0 as Real, |r, p| r.max(p.abs().max_element()));
    let grain = scale.max(reach);
    let mut mu: Real = if uniform || warm { 0.0 } else { 1e-2 * scale };
    let mut f_val = optical_length(eye, &x[..k], point, n, mu);
    let mut iterations = 0;
    let mut converged = uniform;
    let mut stalled = 0u32;
    // Each smoothing stage takes a few Newton steps: the budget counts the exact stage's alone.
    let budget = opts.max_iterations.saturating_mul(4);
    while iterations < budget && !uniform {
        iterations += 1;
        // Segment lengths and directions.
        let mut t = [Vec3::ZERO; MAX_EVENTS + 1];
        let mut w = [0.0 as Real; MAX_EVENTS + 1];
        for j in 0..=k {
            let a = if j == 0 { eye } else { x[j - 1] };
            let b = if j == k { point } else { x[j] };
            let v = b - a;
            let l = math::sqrt(v.length_squared() + mu * mu).max(Real::EPSILON * scale);
            t[j] = v / l;
            w[j] = n[j] / l;
        }
        // Gradient and Hessian blocks: plane i sits between segments i and i + 1.
        let mut g = [[0.0 as Real; 2]; MAX_EVENTS];
        let mut diag = [M2::ZERO; MAX_EVENTS];
        let mut upper = [M2::ZERO; MAX_EVENTS];
        let mut gnorm: Real = 0.0;
        for i in 0..k {
            let grad = n[i] * t[i] - n[i + 1] * t[i + 1];
            g[i] = [grad.dot(b1[i]), grad.dot(b2[i])];
            gnorm = gnorm.max(math::abs(g[i][0])).max(math::abs(g[i][1]));
            let mut dblk = M2::ZERO;
            for (wj, tj) in [(w[i], t[i]), (w[i + 1], t[i + 1])] {
                dblk.a += curvature(wj, tj, b1[i], b1[i]);
                dblk.b += curvature(wj, tj, b1[i], b2[i]);
                dblk.c += curvature(wj, tj, b2[i], b1[i]);
                dblk.d += curvature(wj, tj, b2[i], b2[i]);
            }
            let reg = 16.0 * Real::EPSILON * (dblk.a + dblk.d) + Real::MIN_POSITIVE;
            dblk.a += reg;
            dblk.d += reg;
            diag[i] = dblk;
            if i + 1 < k {
                let (wj, tj) = (w[i + 1], t[i + 1]);
                upper[i] = M2 {
                    a: -curvature(wj, tj, b1[i], b1[i + 1]),
                    b: -curvature(wj, tj, b1[i], b2[i + 1]),
                    c: -curvature(wj, tj, b2[i], b1[i + 1]),
                    d: -curvature(wj, tj, b2[i], b2[i + 1]),
                };
            }
        }
        let n_max = n.iter().fold(0.0 as Real, |m, v| m.max(*v));
        if gnorm <= 16.0 * Real::EPSILON * n_max {
            if mu == 0.0 {
                converged = true;
                break;
            }
            mu = next_mu(mu, grain);
            f_val = optical_length(eye, &x[..k], point, n, mu);
            continue;
        }
        // Block Thomas: solve H delta = -g.
        let mut cp = [M2::ZERO; MAX_EVENTS];
        let mut dp = [[0.0 as Real; 2]; MAX_EVENTS];
        for i in 0..k {
            let rhs = [-g[i][0], -g[i][1]];
            let (m, r) = if i == 0 {
                (diag[0], rhs)
            } else {
                let lower = upper[i - 1].transpose();
                let ld = lower.apply(dp[i - 1]);
                (
                    diag[i].sub(lower.mul(cp[i - 1])),
                    [rhs[0] - ld[0], rhs[1] - ld[1]],
                )
            };
            let Some(mi) = m.inverse() else {
                return Err(NoPath::NotConverged);
            };
            cp[i] = mi.mul(upper[i]);
            dp[i] = mi.apply(r);
        }
        let mut delta = [[0.0 as Real; 2]; MAX_EVENTS];
        for i in (0..k).rev() {
            delta[i] = if i + 1 == k {
                dp[i]
            } else {
                let c = cp[i].apply(delta[i + 1]);
                [dp[i][0] - c[0], dp[i][1] - c[1]]
            };
        }
        let mut slope: Real = 0.0;
        let mut step: Real = 0.0;
        for i in 0..k {
            slope += g[i][0] * delta[i][0] + g[i][1] * delta[i][1];
            step = step.max(math::abs(delta[i][0])).max(math::abs(delta[i][1]));
        }
        let stage_done = |step: Real| step <= (16.0 * Real::EPSILON * grain).max(1e-3 * mu);
        if !(slope < 0.0) || !slope.is_finite() {
            // Not a descent direction: rounding level reached for this stage.
            if mu > 0.0 && stage_done(step) {
                mu = next_mu(mu, grain);
                f_val = optical_length(eye, &x[..k], point, n, mu);
                continue;
            }
            converged = mu == 0.0 && step <= 64.0 * Real::EPSILON * grain;
            break;
        }
        // Armijo backtracking.
        let mut alpha: Real = 1.0;
        let mut trial = x;
        let mut accepted = false;
        let mut decreased = false;
        for _ in 0..40 {
            for i in 0..k {
                trial[i] = x[i] + alpha * (delta[i][0] * b1[i] + delta[i][1] * b2[i]);
            }
            let ft = optical_length(eye, &trial[..k], point, n, mu);
            // Rounding slack: near the minimum the decrease is below the rounding of `f`, and
            // the full Newton step (quadratically convergent there) must still be taken.
            if ft <= f_val + 1e-4 * alpha * slope + 4.0 * Real::EPSILON * math::abs(f_val) {
                decreased = ft < f_val;
                f_val = ft;
                accepted = true;
                break;
            }
            alpha *= 0.5;
        }
        if accepted {
            x = trial;
        }
        let moved = if accepted { alpha * step } else { 0.0 };
        if mu > 0.0 {
            // A stage also ends where eight steps in a row no longer decrease the length at all
            // (taken by the rounding slack alone): a smoothed stage of a chain through glass of
            // the medium's own index wanders there for ever.
            stalled = if decreased { 0 } else { stalled + 1 };
            if !accepted || stalled >= 8 || stage_done(moved) {
                stalled = 0;
                mu = next_mu(mu, grain);
                f_val = optical_length(eye, &x[..k], point, n, mu);
            }
            continue;
        }
        if !accepted {
            converged = step <= 64.0 * Real::EPSILON * grain;
            break;
        }
        if moved <= 64.0 * Real::EPSILON * grain {
            converged = true;
            break;
        }
    }
    if !converged {
        return Err(NoPath::NotConverged);
    }
    // Each plane must separate its neighbours on the polyline: a refraction crosses it.
    let tol = 64.0 * Real::EPSILON * scale;
    for i in 0..k {
        let a = if i == 0 { eye } else { x[i - 1] };
        let b = if i + 1 == k { point } else { x[i + 1] };
        let (sa, sb) = (planes[i].signed_distance(a), planes[i].signed_distance(b));
        if (sa > tol && sb > tol) || (sa < -tol && sb < -tol) {
            return Err(NoPath::WrongSide { event: i as u8 });
        }
    }
    let mut route = Route {
        points: [eye; MAX_EVENTS + 2],
        dirs: [Vec3::ZERO; MAX_EVENTS + 1],
        refractions: k,
        virtual_vertex: eye,
        iterations,
        condition: 0.0,
        fragile: false,
    };
    let mut length: Real = 0.0;
    for j in 0..=k {
        let a = if j == 0 { eye } else { x[j - 1] };
        let b = if j == k { point } else { x[j] };
        route.points[j + 1] = b;
        length += (b - a).length();
        route.dirs[j] = (b - a).normalize_or_zero();
    }
    // A zero-length segment (the eye or point on a plane) takes its neighbour's direction.
    for j in 1..=k {
        if route.dirs[j] == Vec3::ZERO {
            route.dirs[j] = route.dirs[j - 1];
        }
    }
    for j in (0..k).rev() {
        if route.dirs[j] == Vec3::ZERO {
            route.dirs[j] = route.dirs[j + 1];
        }
    }
    route.virtual_vertex = eye + route.dirs[0] * length;
    Ok(route)
}
