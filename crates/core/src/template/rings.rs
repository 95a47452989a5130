use crate::{Interaction, MAX_EVENTS};

/// Concentric circles about the origin of a plane: `radii[0] > radii[1]` (the second only when
/// `count == 2`), and the index of each layer: `indices[0]` outside `radii[0]`, `indices[1]` between
/// the circles (or inside the only one), `indices[2]` inside `radii[1]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rings {
    /// The radii, outer first.
    pub radii: [Real; 2],
    /// How many circles (1 or 2).
    pub count: usize,
    /// The index of each layer, outside first.
    pub indices: [Real; 3],
}

/// One event of a cross-section path: the circle (0 outer, 1 inner) and what happens there.
pub type Step = (u8, Interaction);

/// A ray of the cross-section traced through a class from the eye at `(D, 0)` with impact parameter
/// `b` (its signed distance from the centre, positive counter-clockwise): where it has got to,
/// and its record of the events.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Walk {
    /// Where the ray is and how far it came.
    pub head: Head,
    /// The layer before each event.
    pub layer_before: [u8; MAX_EVENTS],
    /// The cosine of the incidence angle at each event, in the plane.
    pub cos: [Real; MAX_EVENTS],
    /// The polar angle of each hit (its radius is its circle's).
    pub thetas: [Real; MAX_EVENTS],
    /// The radius of each hit.
    pub radii: [Real; MAX_EVENTS],
}

/// Where a walk has got to, without its record of the events: what the arrival of its last
/// segment needs ([`Rings::walk_head`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Head {
    /// The radius where the ray is (the last event's circle).
    pub r: Real,
    /// Its polar angle there as a turn `(cos, sin)` up to a positive scale ([`Head::theta`] is
    /// the angle): the walk multiplies each segment's turn in, an angle's sum without an `atan2`
    /// a segment.
    pub turn: Vec2,
    /// The impact parameter in the current layer (`n_i p_i` is conserved across refractions).
    pub p: Real,
    /// `true` while moving toward the centre (before the closest approach).
    pub inward: bool,
    /// The current layer.
    pub layer: usize,
    /// The length travelled in each layer.
    pub lens: [Real; 3],
    /// The number of events.
    pub events: usize,
}

impl Head {
    /// The polar angle where the ray is, in `(-pi, pi]`.
    pub fn theta(&self) -> Real {
        angle(self.turn)
    }
}

/// The angle of a turn, in `(-pi, pi]`.
#[inline]
fn angle(turn: Vec2) -> Real {
    math::atan2(turn.y, turn.x)
}

impl Walk {
    /// Hit `i` as a point of the plane.
    pub fn hit(&self, i: usize) -> Vec2 {
        Vec2::new(
            self.radii[i] * math::cos(self.thetas[i]),
            self.radii[i] * math::sin(self.thetas[i]),
        )
    }
}

/// Where the last segment of a walk meets the target's radius.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Arrival {
    /// The polar angle of the crossing minus the target's, wrapped to `(-pi, pi]`.
    pub residual: Real,
    /// The lengths per layer, the last segment included.
    pub lens: [Real; 3],
}

const PI: Real = core::f64::consts::PI as Real;

/// `sqrt(r^2 - p^2)`, in the cancellation-free form `sqrt((r - p)(r + p))`.
#[inline]
fn chord(r: Real, p: Real) -> Real {
    let p = math::abs(p);
    math::sqrt(((r - p) * (r + p)).max(0.0))
}

/// The polar angle a segment sweeps from its closest approach to the radius `r`, `acos(|p| / r)`,
/// as a turn `(cos, sin)` up to a positive scale: `(|p|, chord(r, p))`, accurate at grazing and
/// normal incidence alike.
#[inline]
fn sweep_turn(r: Real, p: Real) -> Vec2 {
    Vec2::new(math::abs(p), chord(r, p))
}

/// The angle between the radii `r1` and `r2` of one segment, `sweep(r1) - sweep(r2)`, as a turn
/// up to a positive scale without cancellation: `atan(a) - atan(b) = atan2(a - b, 1 + a b)` with
/// `a - b = (r1^2 - r2^2) / ((c1 + c2) p)`, the two arguments of that `atan2` (no turn where both
/// chords vanish).
#[inline]
fn sweep_diff_turn(r1: Real, r2: Real, p: Real) -> Vec2 {
    let (c1, c2) = (chord(r1, p), chord(r2, p));
    let p = math::abs(p);
    let den = c1 + c2;
    if !(den > 0.0) {
        return Vec2::new(1.0, 0.0);
    }
    Vec2::new(p * p + c1 * c2, p * ((r1 - r2) * (r1 + r2) / den))
}

/// The turn `a` then `b` (angles add: complex multiplication), `b` mirrored for `sigma < 0`,
/// the product rescaled so that its larger component is 1 (no overflow or underflow over many
/// events).
#[inline]
fn turned(a: Vec2, b: Vec2, sigma: Real) -> Vec2 {
    // (Two sweeps' raw turns multiply to the radii's square, which `chord` already forms.)
    let by = sigma * b.y;
    let t = Vec2::new(a.x * b.x - a.y * by, a.x * by + a.y * b.x);
    let m = math::abs(t.x).max(math::abs(t.y));
    if m > 0.0 && m.is_finite() { t / m } else { a }
}

/// `chord(r1, p) - chord(r2, p)` without cancellation.
#[inline]
fn chord_diff(r1: Real, r2: Real, p: Real) -> Real {
    let den = chord(r1, p) + chord(r2, p);
    if den > 0.0 {
        (r1 - r2) * (r1 + r2) / den
    } else {
        0.0
    }
}

fn wrap(a: Real) -> Real {
    let mut a = a;
    while a > PI {
        a -= 2.0 * PI;
    }
    while a <= -PI {
        a += 2.0 * PI;
    }
    a
}

impl Rings {
    fn inner_of(&self, layer: usize) -> Option<Real> {
        (layer < self.count).then(|| self.radii[layer])
    }

    fn outer_of(&self, layer: usize) -> Option<Real> {
        (layer > 0).then(|| self.radii[layer - 1])
    }

    /// The layer a radius lies in.
    pub fn layer_of(&self, r: Real) -> usize {
        (0..self.count).filter(|&i| r < self.radii[i]).count()
    }

    /// Traces the ray of impact parameter `b` from the eye at distance `d` through `steps`; `None`
    /// when it does not follow them (another circle first, total reflection where it must refract).
    pub fn walk(&self, d: Real, b: Real, steps: &[Step]) -> Option<Walk> {
        let mut layer_before = [0; MAX_EVENTS];
        let mut cos = [0.0; MAX_EVENTS];
        let mut thetas = [0.0; MAX_EVENTS];
        let mut radii = [0.0; MAX_EVENTS];
        let head = self.walk_by(d, b, steps, |i, layer, c, turn, r| {
            layer_before[i] = layer;
            cos[i] = c;
            thetas[i] = angle(turn);
            radii[i] = r;
        })?;
        Some(Walk {
            head,
            layer_before,
            cos,
            thetas,
            radii,
        })
    }

    /// [`Rings::walk`] without the events' record: where the ray ends up, all that
    /// [`Rings::arrive_head`] needs (a search's many walks copy no arrays of events).
    pub fn walk_head(&self, d: Real, b: Real, steps: &[Step]) -> Option<Head> {
        self.walk_by(d, b, steps, |_, _, _, _, _| {})
    }

    /// The walk, each event given to `record(i, layer before, cos of incidence, polar angle as a
    /// turn, radius)` as it is met.
    #[inline(always)]
    fn walk_by(
        &self,
        d: Real,
        b: Real,
        steps: &[Step],
        mut record: impl FnMut(usize, u8, Real, Vec2, Real),
    ) -> Option<Head> {
        if steps.len() > MAX_EVENTS || !(math::abs(b) < d) {
            return None;
        }
        let sigma: Real = if b < 0.0 { -1.0 } else { 1.0 };
        let mut w = Head {
            r: d,
            turn: Vec2::new(1.0, 0.0),
            p: b,
            inward: true,
            layer: self.layer_of(d),
            lens: [0.0; 3],
            events: 0,
        };
        for (i, &(ring, interaction)) in steps.iter().enumerate() {
            let (hit_ring, r_next, dtheta, len, inward_after) = if w.inward {
                match self.inner_of(w.layer) {
                    Some(ri) if math::abs(w.p) < ri => (
                        w.layer,
                        ri,
                        sweep_diff_turn(w.r, ri, w.p),
                        chord_diff(w.r, ri, w.p),
                        true,
                    ),
                    _ => {
                        let ro = self.outer_of(w.layer)?;
                        // A chord from the ring back to the same ring (every path inside a
                        // ball): its two halves are one.
                        let (dtheta, len) = if w.r == ro {
                            let half = sweep_turn(ro, w.p);
                            (turned(half, half, 1.0), 2.0 * chord(ro, w.p))
                        } else {
                            (
                                turned(sweep_turn(w.r, w.p), sweep_turn(ro, w.p), 1.0),
                                chord(w.r, w.p) + chord(ro, w.p),
                            )
                        };
                        (w.layer - 1, ro, dtheta, len, false)
                    }
                }
            } else {
                let ro = self.outer_of(w.layer)?;
                (
                    w.layer - 1,
                    ro,
                    sweep_diff_turn(ro, w.r, w.p),
                    chord_diff(ro, w.r, w.p),
                    false,
                )
            };
            if hit_ring != ring as usize {
                return None;
            }
            w.lens[w.layer] += len.max(0.0);
            w.turn = turned(w.turn, dtheta, sigma);
            w.r = r_next;
            w.inward = inward_after;
            record(i, w.layer as u8, chord(r_next, w.p) / r_next, w.turn, r_next);
            match interaction {
                Interaction::Refract => {
                    let next = if hit_ring == w.layer {
                        w.layer + 1
                    } else {
                        w.layer - 1
                    };
                    let p = w.p * self.indices[w.layer] / self.indices[next];
                    if !(math::abs(p) < r_next) {
                        return None;
                    }
                    w.p = p;
                    w.layer = next;
                }
                Interaction::Reflect => w.inward = !w.inward,
            }
            w.events = i + 1;
        }
        Some(w)
    }

    /// Where the walk's last segment crosses the radius `rho` before it meets another circle
    /// (`branch` 0: the first crossing, 1: the second, after the closest approach), relative to the
    /// target's polar angle `psi`.
    pub fn arrive(&self, w: &Walk, rho: Real, psi: Real, branch: usize) -> Option<Arrival> {
        self.arrive_head(&w.head, rho, psi, branch)
    }

    /// [`Rings::arrive`] from where a walk has got to.
    pub fn arrive_head(&self, w: &Head, rho: Real, psi: Real, branch: usize) -> Option<Arrival> {
        let sigma: Real = if w.p < 0.0 { -1.0 } else { 1.0 };
        let r_in = self.inner_of(w.layer).unwrap_or(0.0);
        let r_out = self.outer_of(w.layer).unwrap_or(Real::INFINITY);
        if !(rho >= r_in && rho <= r_out && rho >= math::abs(w.p)) {
            return None;
        }
        let (dtheta, len) = if !w.inward {
            if branch != 0 || rho < w.r {
                return None;
            }
            (sweep_diff_turn(rho, w.r, w.p), chord_diff(rho, w.r, w.p))
        } else {
            let blocked = self.inner_of(w.layer).is_some_and(|ri| math::abs(w.p) < ri);
            match branch {
                0 if rho <= w.r => (sweep_diff_turn(w.r, rho, w.p), chord_diff(w.r, rho, w.p)),
                1 if !blocked => (
                    turned(sweep_turn(w.r, w.p), sweep_turn(rho, w.p), 1.0),
                    chord(w.r, w.p) + chord(rho, w.p),
                ),
                _ => return None,
            }
        };
        let mut lens = w.lens;
        lens[w.layer] += len.max(0.0);
        let at = turned(w.turn, dtheta, sigma);
        Some(Arrival {
            residual: wrap(angle(at) - psi),
            lens,
        })
    }

    /// Where a class's range of rays from the eye at distance `d`, to a target at radius `rho`,
    /// can begin or end, as `s` (`b = R sin(s)`, `R` the outer radius): where a ray grazes a
    /// circle (meets it or misses it, or is totally reflected at it) or the target's circle.
    /// Every refraction keeps the ray's impact parameter times the index (Bouguer's invariant
    /// `|p| n`), so in layer `L` that is at `|b| = r n_L / n_0` for a radius `r`.
    fn range_ends(&self, d: Real, rho: Real) -> RangeEnds {
        let mut ends = RangeEnds {
            s: [0.0; MAX_ENDS],
            count: 0,
        };
        let r0 = self.radii[0];
        let n0 = self.indices[self.layer_of(d)];
        for &nl in &self.indices[..=self.count] {
            for r in self.radii[..self.count].iter().copied().chain([rho]) {
                let b = r * nl / n0;
                if b > 0.0 && b < r0 {
                    let s = math::atan2(b, chord(r0, b));
                    ends.s[ends.count] = s;
                    ends.s[ends.count + 1] = -s;
                    ends.count += 2;
                }
            }
        }
        ends
    }

    /// Every impact parameter `b` from the eye at distance `d > radii[0]` whose ray follows `steps`
    /// and crosses the target `(rho, psi)` (polar) on its last segment, with the branch of that
    /// crossing. The search samples `b = R sin(s)` (dense near the silhouette, where the rays graze
    /// the outer circle), adds the edges of the ranges where the class exists (found by
    /// bisection: grazing and critical limits), brackets the sign changes of the residual and
    /// refines each by the Illinois method.
    pub fn solve(&self, d: Real, steps: &[Step], rho: Real, psi: Real, samples: usize) -> Roots {
        self.solve_within(d, steps, rho, psi, samples, EVERY_RAY, 0.0)
    }

    /// [`Rings::solve`] over a window of `s` (`b = R sin(s)`), `window[0] < window[1]`, clamped to
    /// the rays that meet the outer circle: the roots whose rays lie in it, by the same sampling,
    /// edges and refinement, `samples` spread over the window, the edges of the class's ranges
    /// bisected until they are `edge_width` wide in `s` (0: to rounding; a root nearer an edge
    /// than that may be missed). Drawing needs no more than a millionth of a radian
    /// ([`edge_width`]), where the full precision takes about 50 walks an edge.
    #[allow(clippy::too_many_arguments)]
    pub fn solve_within(
        &self,
        d: Real,
        steps: &[Step],
        rho: Real,
        psi: Real,
        samples: usize,
        window: [Real; 2],
        edge_width: Real,
    ) -> Roots {
        let mut roots = Roots::NONE;
        let r0 = self.radii[0];
        if !(d > r0) || steps.is_empty() {
            return roots;
        }
        let n = samples.clamp(8, MAX_SAMPLES);
        let half_pi = 0.5 * PI;
        let edge = half_pi * (1.0 - 8.0 * Real::EPSILON);
        let (lo, hi) = (window[0].max(-edge), window[1].min(edge));
        if !(lo < hi) {
            return roots;
        }
        // Where the class's range can end, worked out at the first edge met (most searches meet
        // none).
        let mut ends: Option<RangeEnds> = None;
        // One walk per sample serves both branches of the last segment.
        // (The samples and edges as many as they are: a fixed array of the most samples' size,
        // zeroed on every call, cost a short window's search more than its walks.)
        let mut pts2: [alloc::vec::Vec<(Real, Option<Real>)>; 2] = [
            alloc::vec::Vec::with_capacity(2 * n + 2),
            alloc::vec::Vec::with_capacity(2 * n + 2),
        ];
        {
            let mut prev: [Option<(Real, Option<Real>)>; 2] = [None, None];
            for i in 0..=n {
                let s = lo + (hi - lo) * (i as Real) / (n as Real);
                roots.evaluations += 1;
                let w = self.walk_head(d, r0 * math::sin(s), steps);
                for branch in 0..2 {
                    let v = w
                        .as_ref()
                        .and_then(|w| self.arrive_head(w, rho, psi, branch))
                        .map(|a| a.residual);
                    if let Some((sp, vp)) = prev[branch] {
                        if vp.is_some() != v.is_some() {
                            // The edge of the class's range (grazing or critical), by bisection.
                            let mut f = |s: Real| -> Option<Real> {
                                roots.evaluations += 1;
                                let w = self.walk_head(d, r0 * math::sin(s), steps)?;
                                self.arrive_head(&w, rho, psi, branch).map(|a| a.residual)
                            };
                            let (mut good, mut bad) = if vp.is_some() { (sp, s) } else { (s, sp) };
                            let ends = ends.get_or_insert_with(|| self.range_ends(d, rho));
                            (good, bad) = narrowed(&mut f, good, bad, ends.as_slice());
                            for _ in 0..60 {
                                let mid = 0.5 * (good + bad);
                                if mid == good || mid == bad || math::abs(bad - good) <= edge_width {
                                    break;
                                }
                                if f(mid).is_some() {
                                    good = mid;
                                } else {
                                    bad = mid;
                                }
                            }
                            pts2[branch].push((good, f(good)));
                        }
                    }
                    pts2[branch].push((s, v));
                    prev[branch] = Some((s, v));
                }
            }
        }
        for (branch, pts) in pts2.iter().enumerate() {
            let mut evals = 0u32;
            let mut f = |s: Real| -> Option<Real> {
                evals += 1;
                let w = self.walk_head(d, r0 * math::sin(s), steps)?;
                self.arrive_head(&w, rho, psi, branch).map(|a| a.residual)
            };
            let pts = &pts[..];
            let len = pts.len();
            for k in 0..len {
                let (s1, Some(v1)) = pts[k] else {
                    continue;
                };
                if v1 == 0.0 {
                    roots.push(r0 * math::sin(s1), branch as u8);
                    continue;
                }
                // A sign change to the next sample: a root (not a jump of the wrapped angle).
                if let Some(&(s2, Some(v2))) = pts.get(k + 1) {
                    if v1 * v2 < 0.0 && math::abs(v1 - v2) < PI {
                        if let Some(r) = refine(&mut f, s1, v1, s2, v2) {
                            roots.push(r0 * math::sin(r), branch as u8);
                        }
                    }
                }
                // A pair of roots between two samples (near a caustic, where two images merge):
                // |f| dips without a sign change. Minimise the dip by golden sections; if it
                // crosses zero, both halves hold a root, else it is a near miss.
                let (Some(&(s0, Some(v0))), Some(&(s2, Some(v2)))) =
                    (k.checked_sub(1).and_then(|j| pts.get(j)), pts.get(k + 1))
                else {
                    continue;
                };
                let same = (v0 > 0.0) == (v1 > 0.0) && (v1 > 0.0) == (v2 > 0.0);
                if !(same && math::abs(v1) <= math::abs(v0) && math::abs(v1) <= math::abs(v2)) {
                    continue;
                }
                let sg: Real = if v1 > 0.0 { 1.0 } else { -1.0 };
                let Some((sm, vm)) = golden(&mut f, (s0, v0), (s2, v2), sg, edge_width > 0.0) else {
                    continue;
                };
                if vm * v1 < 0.0 {
                    for (a, fa) in [(s0, v0), (s2, v2)] {
                        if let Some(r) = refine(&mut f, a, fa, sm, vm) {
                            roots.push(r0 * math::sin(r), branch as u8);
                        }
                    }
                } else if roots.dips < MAX_ROOTS {
                    // A near miss, where a neighbouring elevation may fold two images into being:
                    // a start for a 3-D solve.
                    roots.dip_b[roots.dips] = r0 * math::sin(sm);
                    roots.dip_branch[roots.dips] = branch as u8;
                    roots.dips += 1;
                }
            }
            roots.evaluations += evals;
        }
        roots
    }
}

/// How wide [`Rings::solve_within`] leaves the edges of a class's ranges for drawing (in `s`,
/// `b = R sin(s)`): an eye direction within about a millionth of a radian of the grazing or critical
/// ray, a thousandth of a pixel in any view.
pub const EDGE_FOR_DRAWING: Real = 1e-6;

/// The window of every ray that meets the outer circle, `s` in `[-pi/2, pi/2]` ([`Rings::solve`]'s).
pub const EVERY_RAY: [Real; 2] = [-0.5 * PI, 0.5 * PI];

/// The edge width a solve's searches leave ([`Rings::solve_within`]): [`EDGE_FOR_DRAWING`] for
/// drawing's solves ([`crate::SolveOptions::vertex_only`], which also stop a smooth dip's search
/// once it cannot cross zero), else 0 (to rounding).
pub fn edge_width(opts: &crate::SolveOptions) -> Real {
    if opts.vertex_only { EDGE_FOR_DRAWING } else { 0.0 }
}

/// The most samples [`Rings::solve`] takes.
pub const MAX_SAMPLES: usize = 128;

/// The most roots [`Rings::solve`] keeps.
pub const MAX_ROOTS: usize = 8;

/// The impact parameters that reach a target.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Roots {
    /// The impact parameters.
    pub b: [Real; MAX_ROOTS],
    /// The branch of the last segment for each.
    pub branch: [u8; MAX_ROOTS],
    /// How many.
    pub count: usize,
    /// Walks evaluated.
    pub evaluations: u32,
    /// Near misses: where `|residual|` dips toward zero without crossing it.
    pub dip_b: [Real; MAX_ROOTS],
    /// The branch of each near miss.
    pub dip_branch: [u8; MAX_ROOTS],
    /// How many near misses.
    pub dips: usize,
}

impl Roots {
    /// No roots.
    pub const NONE: Roots = Roots {
        b: [0.0; MAX_ROOTS],
        branch: [0; MAX_ROOTS],
        count: 0,
        evaluations: 0,
        dip_b: [0.0; MAX_ROOTS],
        dip_branch: [0; MAX_ROOTS],
        dips: 0,
    };
}

impl Roots {
    fn push(&mut self, b: Real, branch: u8) {
        let dup = (0..self.count).any(|i| {
            self.branch[i] == branch && math::abs(self.b[i] - b) <= 1e3 * Real::EPSILON * (1.0 + math::abs(b))
        });
        if !dup && self.count < MAX_ROOTS {
            self.b[self.count] = b;
            self.branch[self.count] = branch;
            self.count += 1;
        }
    }

    /// The root nearest `b0`, with its branch.
    pub fn nearest(&self, b0: Real) -> Option<(Real, u8)> {
        (0..self.count)
            .min_by(|&i, &j| {
                math::abs(self.b[i] - b0)
                    .partial_cmp(&math::abs(self.b[j] - b0))
                    .unwrap_or(core::cmp::Ordering::Equal)
            })
            .map(|i| (self.b[i], self.branch[i]))
    }
}

/// Golden-section search for the minimum of `sign * f` on `[a, c]`: the point nearest to a sign
/// change in a dip of `|f|`.
/// The most places a class's range can end ([`Rings::range_ends`]): each of 3 layers against
/// each of 2 circles and the target's, on either side of the centre.
const MAX_ENDS: usize = 2 * 3 * 3;

/// The places a class's range can end, `s[..count]`.
struct RangeEnds {
    s: [Real; MAX_ENDS],
    count: usize,
}

impl RangeEnds {
    fn as_slice(&self) -> &[Real] {
        &self.s[..self.count]
    }
}

/// The bracket `good` (the class exists) .. `bad` (it does not) of an edge of a class's range,
/// narrowed to a few ulps around the first of the possible `ends` between them (nearest `good`)
/// where the class ends, each tested by a walk on either side; as it is where no end between them
/// is where the class ends (then the bisection has the whole bracket). The bracket keeps its
/// meaning whatever the walks say: a narrowed one holds an edge as the given one did.
fn narrowed(f: &mut impl FnMut(Real) -> Option<Real>, good: Real, bad: Real, ends: &[Real]) -> (Real, Real) {
    let dir: Real = if bad > good { 1.0 } else { -1.0 };
    let (mut good, mut bad) = (good, bad);
    let mut inside = [0.0 as Real; MAX_ENDS];
    let mut n = 0;
    for &c in ends {
        if (c - good) * dir > 0.0 && (bad - c) * dir > 0.0 && n < inside.len() {
            inside[n] = c;
            n += 1;
        }
    }
    let inside = &mut inside[..n];
    inside.sort_unstable_by(|a, b| ((a - good) * dir).total_cmp(&((b - good) * dir)));
    for &c in inside.iter() {
        let delta = 16.0 * Real::EPSILON * (1.0 + math::abs(c));
        let (lo, hi) = (c - dir * delta, c + dir * delta);
        if !((lo - good) * dir > 0.0 && (bad - hi) * dir > 0.0) {
            continue;
        }
        match (f(lo).is_some(), f(hi).is_some()) {
            (true, false) => return (lo, hi),
            (true, true) => good = hi,
            (false, _) => {
                bad = lo;
                break;
            }
        }
    }
    (good, bad)
}

/// The least of `sign f` between `a` and `c` (with `f(a)`, `f(c)`), by golden sections: the point
/// and its `f`, as soon as `sign f` is negative there (the dip crosses zero), else where it is
/// least. With `early` (drawing's searches) it stops where the parabola through the least point
/// and its neighbours, which also passes near the fourth point, has its minimum above half the
/// least value: a smooth dip that cannot cross zero, a near miss (a dip of another shape, a V,
/// may cross zero unseen: the exact searches shrink the bracket to rounding).
fn golden(
    f: &mut impl FnMut(Real) -> Option<Real>,
    (a, fa): (Real, Real),
    (c, fc): (Real, Real),
    sign: Real,
    early: bool,
) -> Option<(Real, Real)> {
    let g: Real = 0.618_034;
    let (mut a, mut c, mut fa, mut fc) = (a, c, sign * fa, sign * fc);
    let mut x1 = c - g * (c - a);
    let mut x2 = a + g * (c - a);
    let mut f1 = sign * f(x1)?;
    let mut f2 = sign * f(x2)?;
    for i in 0..80 {
        if f1 < 0.0 {
            return Some((x1, sign * f1));
        }
        if f2 < 0.0 {
            return Some((x2, sign * f2));
        }
        let least = f1.min(f2);
        // The parabola through the least point and its neighbours, trusted where it also
        // passes within a tenth of the fall through the fourth point (not a V-shaped dip).
        let (three, fourth) = if f1 < f2 {
            ([(a, fa), (x1, f1), (x2, f2)], (c, fc))
        } else {
            ([(x1, f1), (x2, f2), (c, fc)], (a, fa))
        };
        if early
            && i >= 4
            && parabola_least(three, fourth)
                .is_some_and(|(m, off)| m > 0.5 * least && off <= 0.1 * (fourth.1 - least))
        {
            break;
        }
        if f1 < f2 {
            (c, fc) = (x2, f2);
            x2 = x1;
            f2 = f1;
            x1 = c - g * (c - a);
            f1 = sign * f(x1)?;
        } else {
            (a, fa) = (x1, f1);
            x1 = x2;
            f1 = f2;
            x2 = a + g * (c - a);
            f2 = sign * f(x2)?;
        }
        if c - a <= 4.0 * Real::EPSILON * math::abs(c).max(Real::EPSILON) {
            break;
        }
    }
    let (x, v) = if f1 < f2 { (x1, f1) } else { (x2, f2) };
    Some((x, sign * v))
}

/// The least value of the parabola through three points `p < q < r`, and how far it passes from
/// a fourth point; `None` where it is not convex. In Newton's form
/// `f(p) + f[p,q] (x - p) + f[p,q,r] (x - p)(x - q)`.
fn parabola_least(
    [(p, fp), (q, fq), (r, fr)]: [(Real, Real); 3],
    (x4, f4): (Real, Real),
) -> Option<(Real, Real)> {
    let d1 = (fq - fp) / (q - p);
    let d2 = (fr - fq) / (r - q);
    let curve = (d2 - d1) / (r - p);
    if !(curve > 0.0) || !curve.is_finite() {
        return None;
    }
    let at = |x: Real| fp + d1 * (x - p) + curve * (x - p) * (x - q);
    let x = 0.5 * (p + q) - d1 / (2.0 * curve);
    Some((at(x), math::abs(at(x4) - f4)))
}

/// The Illinois variant of regula falsi on a bracket `f(a) f(c) < 0`, falling back to the midpoint
/// where the function is undefined at the trial point.
fn refine(f: &mut impl FnMut(Real) -> Option<Real>, a: Real, fa: Real, c: Real, fc: Real) -> Option<Real> {
    let (mut a, mut fa, mut c, mut fc) = (a, fa, c, fc);
    for _ in 0..200 {
        if math::abs(c - a) <= 4.0 * Real::EPSILON * math::abs(a).max(math::abs(c)).max(Real::EPSILON) {
            return Some(if math::abs(fa) < math::abs(fc) { a } else { c });
        }
        let mid = 0.5 * (a + c);
        let mut x = (a * fc - c * fa) / (fc - fa);
        if !(x > a.min(c) && x < a.max(c)) {
            x = mid;
        }
        let fx = match f(x) {
            Some(v) => v,
            None => {
                x = mid;
                f(x)?
            }
        };
        // The residual is an angle of order 1: an ulp or two is its rounding floor.
        if math::abs(fx) <= 2.0 * Real::EPSILON {
            return Some(x);
        }
        if (fx < 0.0) != (fc < 0.0) {
            a = c;
            fa = fc;
        } else {
            fa *= 0.5;
        }
        c = x;
        fc = fx;
    }
    Some(c)
}

/// Every class of concentric circles (`count` 1 or 2, the eye outside) up to `max_events`, in a
/// stable depth-first order (reflection before refraction at every event), each with `true` when it
/// ends inside the outer circle. The circle each event meets is what the geometry allows: moving
/// inward in a layer the ray meets the inner circle, or passes its closest approach and meets the
/// outer one; moving outward it meets the outer one.
pub fn enumerate(count: usize, max_events: usize) -> alloc::vec::Vec<(crate::classes::ClassKey, bool)> {
    let mut out = alloc::vec::Vec::new();
    let count = count.clamp(1, 2);
    dfs(
        count,
        0,
        true,
        crate::classes::ClassKey::EMPTY,
        max_events.min(MAX_EVENTS),
        &mut out,
    );
    out
}

fn dfs(
    count: usize,
    layer: usize,
    inward: bool,
    key: crate::classes::ClassKey,
    max_events: usize,
    out: &mut alloc::vec::Vec<(crate::classes::ClassKey, bool)>,
) {
    if key.len() >= max_events {
        return;
    }
    let mut options: [Option<(usize, bool)>; 2] = [None, None];
    if inward {
        if layer < count {
            options[0] = Some((layer, true));
        }
        if layer > 0 {
            options[1] = Some((layer - 1, false));
        }
    } else if layer > 0 {
        options[0] = Some((layer - 1, false));
    }
    for (ring, inner) in options.into_iter().flatten() {
        for interaction in [Interaction::Reflect, Interaction::Refract] {
            let Some(k) = key.with(ring as u8, interaction) else {
                continue;
            };
            let (layer2, inward2) = match interaction {
                Interaction::Refract => (if inner { layer + 1 } else { layer - 1 }, inner),
                Interaction::Reflect => (layer, !inner),
            };
            let escaped = layer2 == 0 && !inward2;
            out.push((k, layer2 > 0));
            if !escaped {
                dfs(count, layer2, inward2, k, max_events, out);
            }
        }
    }
}

/// The steps of a class whose surfaces are circles (0 outer, 1 inner); `None` for other surfaces.
pub fn steps_of(key: &crate::classes::ClassKey, steps: &mut [Step; MAX_EVENTS]) -> Option<usize> {
    for (i, (s, interaction)) in key.events().enumerate() {
        if s > 1 {
            return None;
        }
        steps[i] = (s, interaction);
    }
    Some(key.len())
}

/// The Fresnel weight of a walk in 3-D, and the incidence and refraction angles at its first
/// event: `n` are the layers' true indices and `scale[layer]` turns the in-plane cosine into the
/// 3-D one (1 in a plane of symmetry; `n'/n` for a cylinder's cross-section).
pub fn weigh(
    w: &Walk,
    steps: &[Step],
    n: [Real; 3],
    scale: [Real; 3],
    model: crate::FresnelModel,
) -> (Real, Real, Real) {
    let mut weight: Real = 1.0;
    let (mut theta, mut phi) = (0.0, 0.0);
    for (i, &(ring, interaction)) in steps.iter().enumerate().take(w.head.events) {
        let l = w.layer_before[i] as usize;
        let across = if ring as usize == l { l + 1 } else { l - 1 };
        let cos = (scale[l] * w.cos[i]).clamp(0.0, 1.0);
        weight *= super::fresnel::event_weight(model, interaction, cos, n[l], n[across]);
        if i == 0 {
            let sin = math::sqrt((1.0 - cos * cos).max(0.0));
            theta = math::atan2(sin, cos);
            phi = match interaction {
                Interaction::Reflect => theta,
                Interaction::Refract => {
                    let s2 = (sin * n[l] / n[across]).min(1.0);
                    math::atan2(s2, math::sqrt((1.0 - s2 * s2).max(0.0)))
                }
            };
        }
    }
    (weight.clamp(0.0, 1.0), theta, phi)
}

/// The chapter's construction of Section 5.1 (Fig. 18), for any number of events: from the point
/// `q`, move along a line parallel to the normal `O X` of the last hit `X` to the line through `X`
/// and the hit before it (or the eye), and repeat back to the eye. The result lies on the line from
/// the eye through the first hit: the virtual vertex of the chapter. `None` where two lines are
/// parallel.
pub fn line_construction(eye: Vec2, hits: &[Vec2], center: Vec2, q: Vec2) -> Option<Vec2> {
    let mut x = q;
    for i in (0..hits.len()).rev() {
        let a = hits[i];
        let b = if i > 0 { hits[i - 1] } else { eye };
        let u = b - a;
        let v = a - center;
        // a + s u = x + t v
        let den = u.perp_dot(v);
        if den == 0.0 || !den.is_finite() {
            return None;
        }
        let s = (x - a).perp_dot(v) / den;
        x = a + s * u;
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A class that exists for `s < edge`: the residual `s - 0.1`, else no path.
    fn until(edge: Real) -> impl FnMut(Real) -> Option<Real> {
        move |s| (s < edge).then_some(s - 0.1)
    }

    #[test]
    fn an_edge_at_one_of_the_possible_ends_is_bracketed_within_ulps() {
        let edge = 0.3 as Real;
        // Ends that are not where the class ends (0.2, 0.35 beyond the bracket, -0.3) are passed.
        let (good, bad) = narrowed(&mut until(edge), 0.0, 0.5, &[0.2, -0.3, 0.35, edge]);
        assert!(good < edge && bad >= edge, "{good} .. {bad}");
        assert!(
            bad - good <= 64.0 * Real::EPSILON,
            "{good} .. {bad} is not narrow"
        );
        // And from the other side (the bracket's `good` above its `bad`).
        let mut above = |s: Real| (s > edge).then_some(s);
        let (good, bad) = narrowed(&mut above, 0.5, 0.0, &[edge, 0.2]);
        assert!(
            good > edge && bad <= edge && good - bad <= 64.0 * Real::EPSILON,
            "{good} .. {bad}"
        );
    }

    #[test]
    fn an_edge_at_none_of_the_ends_keeps_a_bracket_that_holds_it() {
        let edge = 0.3 as Real;
        for ends in [&[][..], &[0.1, 0.4], &[0.2, 0.25]] {
            let mut f = until(edge);
            let (good, bad) = narrowed(&mut f, 0.0, 0.5, ends);
            assert!(f(good).is_some() && f(bad).is_none(), "{ends:?}: {good} .. {bad}");
            assert!(good < edge && bad >= edge, "{ends:?}: {good} .. {bad}");
        }
    }

    /// A parabola's dip `c + (s - 0.3)^2` on `[0, 1]`, counting its evaluations.
    fn dip(c: Real, count: &core::cell::Cell<u32>) -> impl FnMut(Real) -> Option<Real> + '_ {
        move |s| {
            count.set(count.get() + 1);
            Some(c + (s - 0.3) * (s - 0.3))
        }
    }

    #[test]
    fn a_dip_below_zero_is_found_and_a_near_miss_stops_early() {
        // Dips below zero, however shallow (down to a millionth of the interval's square), are
        // found: a point where the value is negative (between the dip's two roots).
        for c in [-1e-2, -1e-4, -1e-6] {
            let count = core::cell::Cell::new(0);
            let (x, v) = golden(&mut dip(c, &count), (0.0, c + 0.09), (1.0, c + 0.49), 1.0, true).unwrap();
            assert!(v < 0.0 && (x - 0.3).abs() < (-c).sqrt(), "{c}: {x} {v}");
        }
        // A smooth dip below zero that is no parabola (a hyperbola's vertex), early or not; a V,
        // which drawing's early stop may miss, by the exact search.
        for c in [-5e-2, -1e-3] {
            let hyperbola = |s: Real| c + math::sqrt((s - 0.45) * (s - 0.45) + 1e-8);
            let ends = ((0.0, hyperbola(0.0)), (1.0, hyperbola(1.0)));
            for early in [false, true] {
                let (_, fh) = golden(&mut |s| Some(hyperbola(s)), ends.0, ends.1, 1.0, early).unwrap();
                assert!(fh < 0.0, "hyperbola of {c}, early {early}: {fh}");
            }
            let mut v = |s: Real| Some(c + (s - 0.5).abs());
            let (_, fv) = golden(&mut v, (0.0, c + 0.5), (1.0, c + 0.5), 1.0, false).unwrap();
            assert!(fv < 0.0, "V of {c}: {fv}");
        }
        // A near miss: the search stops long before the bracket shrinks to rounding (about 75
        // steps), near the minimum.
        for c in [1e-1, 1e-3, 1e-6] {
            let count = core::cell::Cell::new(0);
            let (x, v) = golden(&mut dip(c, &count), (0.0, c + 0.09), (1.0, c + 0.49), 1.0, true).unwrap();
            assert!(
                v > 0.0 && v < 2.0 * c + 1e-9 && (x - 0.3).abs() < 0.1,
                "{c}: {x} {v}"
            );
            assert!(count.get() <= 40, "{c}: {} evaluations", count.get());
        }
    }
}
