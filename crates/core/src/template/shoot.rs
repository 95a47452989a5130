use alloc::vec::Vec;

use super::trace::Traced;

/// The answer of [`shoot()`]: the eye direction and how far its ray, traced forward, passes from
/// the point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shot {
    /// The unit eye direction.
    pub direction: Vec3,
    /// The miss of its ray at the point, relative to the path's length.
    pub miss: Real,
    /// The Gauss-Newton steps tried (a carried Jacobian's step that is refused counts too).
    pub iterations: u32,
}

/// The most a [`shoot()`] step turns the direction (radians): a step of the linearised miss beyond
/// it is cut to it, so that a start far from the answer does not jump across the class.
pub const MAX_TURN: Real = 0.25;

/// The most halvings of a [`shoot()`] step.
pub const HALVINGS: usize = 16;

/// Solves for the eye direction `d` whose ray, traced forward through a path, passes through the
/// point: damped Gauss-Newton on the two angles across `d`, from `start`. `miss_of(d)` is the
/// miss vector of the traced ray (the part of `M - origin` perpendicular to its last segment)
/// and the path's length, `None` where the ray does not take the path. The miss is first-order
/// in the direction, so near the answer each step squares the error; far from it the step is
/// halved until the miss decreases (up to [`HALVINGS`] times) and turns at most [`MAX_TURN`].
/// After a full step that halves the miss, the Jacobian is carried to the next step by Broyden's
/// update (one forward trace a step, superlinear), and measured again by differences where a
/// carried one's step does not halve the miss.
///
/// Stops at a miss of `4 eps` of the path's length, after `max_iterations` steps, when no step
/// decreases the miss, or when four steps in a row have not halved it, two while the miss is above
/// `1e-2` of the path's length (Gauss-Newton near an image converges quadratically; a miss that
/// creeps down slides along the edge of the class, towards no image). `None` when the start does
/// not take the path, or the miss stays above `1e-3` of the path's length (no image near this
/// start).
pub fn shoot(
    start: Vec3,
    max_iterations: u32,
    miss_of: impl Fn(Vec3) -> Option<(Vec3, Real)>,
) -> Option<Shot> {
    let mut d = start.normalize_or_zero();
    if d == Vec3::ZERO || !d.is_finite() {
        return None;
    }
    let (mut m, mut length) = miss_of(d)?;
    let h = math::sqrt(Real::EPSILON);
    let mut iterations = 0;
    let mut creeping = 0;
    // The Jacobian of the miss in the two angles: measured by differences, then carried from step
    // to step by Broyden's update while the steps it gives at least halve the miss (one trace a
    // step instead of three, converging superlinearly), measured again where one does not.
    let mut jacobian: Option<[Vec3; 4]> = None;
    while iterations < max_iterations && creeping < creeping_limit(m.length(), length) {
        if m.length() <= 4.0 * Real::EPSILON * length {
            break;
        }
        iterations += 1;
        let fresh = jacobian.is_none();
        let [e1, e2, j1, j2] = match jacobian {
            Some(j) => j,
            None => {
                let (e1, e2) = d.any_orthonormal_pair();
                // A forward difference, or a backward one where the forward ray leaves the path.
                let slope = |e: Vec3| -> Option<Vec3> {
                    miss_of((d + h * e).normalize())
                        .map(|(m1, _)| (m1 - m) / h)
                        .or_else(|| miss_of((d - h * e).normalize()).map(|(m1, _)| (m - m1) / h))
                };
                let (Some(j1), Some(j2)) = (slope(e1), slope(e2)) else {
                    break;
                };
                [e1, e2, j1, j2]
            }
        };
        // The normal equations of the 3 x 2 least-squares step.
        let (a, b, c) = (j1.dot(j1), j1.dot(j2), j2.dot(j2));
        let (r1, r2) = (-j1.dot(m), -j2.dot(m));
        let det = a * c - b * b;
        if !(det > 0.0) || !det.is_finite() {
            if fresh {
                break;
            }
            jacobian = None;
            continue;
        }
        let (mut x1, mut x2) = ((c * r1 - b * r2) / det, (a * r2 - b * r1) / det);
        let turn = math::sqrt(x1 * x1 + x2 * x2);
        if turn > MAX_TURN {
            x1 *= MAX_TURN / turn;
            x2 *= MAX_TURN / turn;
        }
        if !fresh {
            // A carried Jacobian's full step, taken where it halves the miss; else the Jacobian is
            // measured again at the same direction.
            let d2 = (d + x1 * e1 + x2 * e2).normalize();
            jacobian = None;
            if let Some((m2, l2)) = miss_of(d2).filter(|(m2, _)| m2.length() <= 0.5 * m.length()) {
                jacobian = Some(broyden([e1, e2, j1, j2], [x1, x2], m2 - m));
                d = d2;
                m = m2;
                length = l2;
            }
            continue;
        }
        let mut t: Real = 1.0;
        let mut accepted = false;
        for _ in 0..HALVINGS {
            let d2 = (d + t * (x1 * e1 + x2 * e2)).normalize();
            if let Some((m2, l2)) = miss_of(d2) {
                if m2.length() < (1.0 - 1e-4 * t) * m.length() {
                    creeping = if m2.length() > 0.5 * m.length() {
                        creeping + 1
                    } else {
                        0
                    };
                    // A full step that halved the miss carries its Jacobian on.
                    jacobian =
                        (t == 1.0 && creeping == 0).then(|| broyden([e1, e2, j1, j2], [x1, x2], m2 - m));
                    d = d2;
                    m = m2;
                    length = l2;
                    accepted = true;
                    break;
                }
            }
            t *= 0.5;
        }
        if !accepted {
            break;
        }
    }
    let miss = if length > 0.0 { m.length() / length } else { 0.0 };
    (miss <= 1e-3 && d.is_finite()).then_some(Shot {
        direction: d,
        miss,
        iterations,
    })
}

/// How many steps in a row that do not halve the miss [`shoot()`] takes before it stops: two
/// while the miss is above `1e-2` of the path's length (far from any image, a miss that creeps
/// down slides along the edge of the class), four below.
fn creeping_limit(miss: Real, length: Real) -> u32 {
    if miss > 1e-2 * length { 2 } else { 4 }
}

/// Broyden's update of a Jacobian `[e1, e2, j1, j2]` (the miss's slopes `j1`, `j2` along the
/// directions `e1`, `e2`) after a step `x` along them that changed the miss by `dm`: the least
/// change that makes it reproduce the step, `J += (dm - J x) x^T / |x|^2`.
fn broyden([e1, e2, j1, j2]: [Vec3; 4], x: [Real; 2], dm: Vec3) -> [Vec3; 4] {
    let xx = x[0] * x[0] + x[1] * x[1];
    if !(xx > 0.0) {
        return [e1, e2, j1, j2];
    }
    let r = (dm - x[0] * j1 - x[1] * j2) / xx;
    [e1, e2, j1 + x[0] * r, j2 + x[1] * r]
}

/// An eye ray known to take a path: where a cold solve of a point can start.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Seed {
    /// The unit eye direction.
    pub direction: Vec3,
    /// The ray after the path's last event.
    pub traced: Traced,
}

/// The eye rays of a grid that take one path: [`Seeds::nearest`] gives a point the ray that
/// passes nearest it, from which [`shoot()`] starts (a class of curved glass whose surfaces mix has
/// no closed form to start from, and a class that shows a small window of the scene has no
/// image for most starts).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Seeds {
    /// The rays that take the path.
    pub rays: Vec<Seed>,
}

/// The default side of a [`Seeds::shot`] grid: 64 x 64 rays.
pub const SEED_GRID: usize = 64;

impl Seeds {
    /// The rays of a `grid x grid` square of directions from `eye` over the cone that holds the
    /// sphere of centre `center` and radius `radius` (the whole glass; every direction where the eye
    /// is inside that sphere, as a `grid x grid` square on each of the six faces of a cube), kept
    /// where `follow(d)` says they take the path.
    pub fn shot(
        eye: Vec3,
        center: Vec3,
        radius: Real,
        grid: usize,
        follow: impl Fn(Vec3) -> Option<Traced>,
    ) -> Self {
        let grid = grid.max(1);
        let mut rays = Vec::new();
        let mut keep = |d: Vec3| {
            let d = d.normalize_or_zero();
            if d != Vec3::ZERO {
                if let Some(traced) = follow(d) {
                    rays.push(Seed { direction: d, traced });
                }
            }
        };
        let to = center - eye;
        let dist = to.length();
        let at = |i: usize| -1.0 + (2.0 * i as Real + 1.0) / grid as Real;
        if dist > radius && radius > 0.0 {
            let f = to / dist;
            let (e1, e2) = f.any_orthonormal_pair();
            let tan = radius / math::sqrt(((dist - radius) * (dist + radius)).max(0.0));
            for j in 0..grid {
                for i in 0..grid {
                    keep(f + tan * (at(i) * e1 + at(j) * e2));
                }
            }
        } else {
            let axes = [Vec3::X, Vec3::Y, Vec3::Z, -Vec3::X, -Vec3::Y, -Vec3::Z];
            for f in axes {
                let (e1, e2) = f.any_orthonormal_pair();
                for j in 0..grid {
                    for i in 0..grid {
                        keep(f + at(i) * e1 + at(j) * e2);
                    }
                }
            }
        }
        Self { rays }
    }

    /// Up to `K` rays that pass nearest `point` ahead of their last event, nearest first, each
    /// with its distance.
    pub fn nearest<const K: usize>(&self, point: Vec3) -> [Option<(Real, Vec3)>; K] {
        let mut best: [Option<(Real, Vec3)>; K] = [None; K];
        for s in &self.rays {
            let v = point - s.traced.origin;
            if !(v.dot(s.traced.direction) > 0.0) {
                continue;
            }
            let dist = s.traced.miss_distance(point);
            let mut entry = Some((dist, s.direction));
            for b in best.iter_mut() {
                match (*b, entry) {
                    (None, _) => {
                        *b = entry;
                        break;
                    }
                    (Some(x), Some(e)) if e.0 < x.0 => {
                        *b = entry;
                        entry = Some(x);
                    }
                    _ => {}
                }
            }
        }
        best
    }

    /// `true` when no ray takes the path.
    pub fn is_empty(&self) -> bool {
        self.rays.is_empty()
    }
}
