//! Rays followed through a glass: along a given sequence of events (to check a solver's answer),
//! or split at every surface into its reflected and refracted branches (to make instances whose
//! path exists by construction), and through a sequence of infinite planes.

use glam::DVec3;

use crate::optics::{self, Fresnel, Interaction};
use crate::solid::Glass;

/// One event of a path: a surface of the glass and what the ray does there.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Step {
    /// The surface, numbered as in [`crate::solid`].
    pub surface: u8,
    /// Refraction or reflection.
    pub interaction: Interaction,
}

/// Why a ray does not take a path.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Stop {
    /// The ray meets no surface where event `event` is due.
    Missed {
        /// The event.
        event: usize,
    },
    /// The ray meets surface `found` first where event `event` needs another.
    Elsewhere {
        /// The event.
        event: usize,
        /// The surface it meets.
        found: u8,
    },
    /// The ray is totally reflected where event `event` must refract.
    TotalReflection {
        /// The event.
        event: usize,
    },
    /// The input is not finite, or the direction is zero.
    BadInput,
}

impl std::fmt::Display for Stop {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Stop::Missed { event } => write!(f, "meets no surface at event {event}"),
            Stop::Elsewhere { event, found } => write!(f, "meets surface {found} first at event {event}"),
            Stop::TotalReflection { event } => write!(f, "is totally reflected at event {event}"),
            Stop::BadInput => write!(f, "is not a finite ray"),
        }
    }
}

/// A ray after the events of a path.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Followed {
    /// Where it left the last event.
    pub origin: DVec3,
    /// Its unit direction after the last event.
    pub direction: DVec3,
    /// The product of the events' weights.
    pub weight: f64,
    /// The length of the path from the eye to `origin`.
    pub length: f64,
    /// The distance to the next crossing of the glass (`None`: it leaves for good).
    pub next: Option<f64>,
}

impl Followed {
    /// The distance from `point` to the ray `origin + s direction, s >= 0`, relative to the length
    /// of the path to the point (at least `|point - eye|`).
    pub fn miss(&self, point: DVec3, eye: DVec3) -> f64 {
        let v = point - self.origin;
        let s = v.dot(self.direction).max(0.0);
        let off = (v - s * self.direction).length();
        let scale = (self.length + v.length()).max((point - eye).length());
        if scale > 0.0 { off / scale } else { 0.0 }
    }

    /// `true` when `point` is within `tol` (relative, as [`Followed::miss`]) of the ray and not
    /// beyond the next crossing.
    pub fn reaches(&self, point: DVec3, eye: DVec3, tol: f64) -> bool {
        let along = (point - self.origin).dot(self.direction);
        let scale = self.length + (point - self.origin).length();
        let before_next = self.next.is_none_or(|t| along <= t + tol * scale);
        self.miss(point, eye) <= tol && before_next
    }
}

/// The skip past a crossing the ray starts on: `1e-9` of the glass's size, from the start.
fn skip(glass: &Glass) -> f64 {
    1e-9 * glass.scale()
}

/// Follows `eye + s dir` through `steps` on `glass`, with exact Snell's law at each refraction
/// and the weights of `fresnel`.
pub fn follow(
    glass: &Glass,
    steps: &[Step],
    eye: DVec3,
    dir: DVec3,
    fresnel: Fresnel,
) -> Result<Followed, Stop> {
    follow_from(glass, steps, eye, dir, fresnel, false).map(|(f, _)| f)
}

/// [`follow`] from `origin`, which lies on the surface it last left when `on_surface` (its own
/// crossing there is skipped); also the least incidence cosine met.
pub(crate) fn follow_from(
    glass: &Glass,
    steps: &[Step],
    origin: DVec3,
    dir: DVec3,
    fresnel: Fresnel,
    on_surface: bool,
) -> Result<(Followed, f64), Stop> {
    if !origin.is_finite() || !dir.is_finite() || dir.length_squared() == 0.0 {
        return Err(Stop::BadInput);
    }
    let mut o = origin;
    let mut d = dir.normalize();
    let mut weight = 1.0;
    let mut length = 0.0;
    let mut after = if on_surface { skip(glass) } else { 0.0 };
    let mut grazing = 1.0f64;
    // The surface the ray starts on: the last one it met (for a start on a surface the caller
    // does not name, any within `after`).
    let mut from = None;
    let next = |o, d, from: Option<u8>, after: f64| match from {
        Some(_) => glass.next_from(o, d, from, after),
        None => glass.next(o, d, after),
    };
    for (event, step) in steps.iter().enumerate() {
        let c = next(o, d, from, after).ok_or(Stop::Missed { event })?;
        if c.surface != step.surface {
            return Err(Stop::Elsewhere {
                event,
                found: c.surface,
            });
        }
        o += c.t * d;
        length += c.t;
        let (n1, n2) = if c.entering {
            (glass.n_medium, glass.n_glass)
        } else {
            (glass.n_glass, glass.n_medium)
        };
        let i = optics::incidence(d, c.normal);
        grazing = grazing.min(i.0);
        weight *= optics::weight(fresnel, step.interaction, i, n1, n2);
        d = match step.interaction {
            Interaction::Refract => {
                optics::refract(d, c.normal, n1, n2).ok_or(Stop::TotalReflection { event })?
            }
            Interaction::Reflect => optics::reflect(d, c.normal),
        };
        after = skip(glass);
        from = Some(c.surface);
    }
    let next = next(o, d, from, after).map(|c| c.t);
    Ok((
        Followed {
            origin: o,
            direction: d,
            weight,
            length,
            next,
        },
        grazing,
    ))
}

/// One branch of a ray split at every surface.
#[derive(Clone, Debug, PartialEq)]
pub struct Branch {
    /// Its events.
    pub steps: Vec<Step>,
    /// The product of their weights.
    pub weight: f64,
    /// Where it left its last event (the eye for a ray that meets no glass).
    pub origin: DVec3,
    /// Its unit direction after the last event.
    pub direction: DVec3,
    /// `true` when it leaves the glass for good; `false` when cut at `max_events`.
    pub escaped: bool,
}

/// Splits the ray `eye + s dir` at every surface into its reflected branch (weight `R`, or 1 on
/// total internal reflection) and its refracted one (`1 - R`), to `max_events` events; branches
/// lighter than `min_weight` are dropped.
pub fn branches(
    glass: &Glass,
    eye: DVec3,
    dir: DVec3,
    max_events: usize,
    min_weight: f64,
    fresnel: Fresnel,
) -> Vec<Branch> {
    let mut out = Vec::new();
    if !eye.is_finite() || !dir.is_finite() || dir.length_squared() == 0.0 {
        return out;
    }
    // (steps, origin, direction, weight, the surface it starts on, inside the glass).
    let mut todo = vec![(Vec::new(), eye, dir.normalize(), 1.0f64, None, false)];
    while let Some((steps, o, d, w, from, inside)) = todo.pop() {
        let next = match from {
            Some(_) => glass.next_from(o, d, from, skip(glass)),
            None => glass.next(o, d, 0.0),
        };
        let Some(c) = next else {
            // A ray inside the glass always meets its boundary: none found is a cut, not an
            // escape.
            out.push(Branch {
                steps,
                weight: w,
                origin: o,
                direction: d,
                escaped: !inside,
            });
            continue;
        };
        if steps.len() >= max_events {
            out.push(Branch {
                steps,
                weight: w,
                origin: o,
                direction: d,
                escaped: false,
            });
            continue;
        }
        let p = o + c.t * d;
        let (n1, n2) = if c.entering {
            (glass.n_medium, glass.n_glass)
        } else {
            (glass.n_glass, glass.n_medium)
        };
        let i = optics::incidence(d, c.normal);
        let mut push = |interaction, nd: DVec3, nw: f64, now_inside: bool| {
            if nw >= min_weight && nw > 0.0 {
                let mut s = steps.clone();
                s.push(Step {
                    surface: c.surface,
                    interaction,
                });
                todo.push((s, p, nd, w * nw, Some(c.surface), now_inside));
            }
        };
        // Reflected: stays on its side; refracted: crosses.
        let reflected_inside = !c.entering;
        match optics::refract(d, c.normal, n1, n2) {
            Some(t) => {
                push(
                    Interaction::Refract,
                    t,
                    optics::weight(fresnel, Interaction::Refract, i, n1, n2),
                    c.entering,
                );
                push(
                    Interaction::Reflect,
                    optics::reflect(d, c.normal),
                    optics::weight(fresnel, Interaction::Reflect, i, n1, n2),
                    reflected_inside,
                );
            }
            None => push(
                Interaction::Reflect,
                optics::reflect(d, c.normal),
                1.0,
                reflected_inside,
            ),
        }
    }
    out
}

/// An infinite plane of a planar path: a point, a unit normal, and the index beyond it (for a
/// refraction) or of the medium behind the mirror (for a reflection, where it sets the weight).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlaneEvent {
    /// A point of the plane.
    pub point: DVec3,
    /// Its unit normal.
    pub normal: DVec3,
    /// The index on the plane's far side.
    pub n_beyond: f64,
    /// What the ray does there.
    pub interaction: Interaction,
}

/// Follows `eye + s dir`, starting in index `n_eye`, through infinite planes in order: each
/// must be met ahead of the previous one (`1e-12` relative slack behind).
pub fn follow_planes(
    events: &[PlaneEvent],
    n_eye: f64,
    eye: DVec3,
    dir: DVec3,
    fresnel: Fresnel,
) -> Result<Followed, Stop> {
    if !eye.is_finite() || !dir.is_finite() || dir.length_squared() == 0.0 || !n_eye.is_finite() {
        return Err(Stop::BadInput);
    }
    let mut o = eye;
    let mut d = dir.normalize();
    let mut n_here = n_eye;
    let mut weight = 1.0;
    let mut length = 0.0;
    for (event, e) in events.iter().enumerate() {
        let facing = d.dot(e.normal);
        if facing == 0.0 || !facing.is_finite() {
            return Err(Stop::Missed { event });
        }
        let t = (e.point - o).dot(e.normal) / facing;
        let slack = -1e-12 * (length + (e.point - o).length());
        if t.is_nan() || t < slack {
            return Err(Stop::Missed { event });
        }
        let t = t.max(0.0);
        o += t * d;
        length += t;
        let i = optics::incidence(d, e.normal);
        weight *= optics::weight(fresnel, e.interaction, i, n_here, e.n_beyond);
        d = match e.interaction {
            Interaction::Refract => {
                let nd = optics::refract(d, e.normal, n_here, e.n_beyond)
                    .ok_or(Stop::TotalReflection { event })?;
                n_here = e.n_beyond;
                nd
            }
            Interaction::Reflect => optics::reflect(d, e.normal),
        };
    }
    Ok(Followed {
        origin: o,
        direction: d,
        weight,
        length,
        next: None,
    })
}
