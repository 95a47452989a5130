//! A solver's eye ray judged against the point it must reach: its relative miss, and how much the
//! path amplifies rounding, so that a bound can be set by the problem's own condition rather than
//! by filtering the hard cases out.
//!
//! The amplification is the larger of two measures. A change of 1e-9 rad of the ray after any of
//! its events (the eye ray, and each segment inside), followed through the rest of the path, moves
//! the miss by `A` times as much: any tracer's rounding of a direction is amplified so (a grazing
//! exit from glass of nearly the medium's index amplifies the inner ray's rounding where the eye
//! ray's is not). And a hit at incidence cosine `c` is placed along the ray to `eps / c` of its
//! distance, which the next refraction turns into a miss: `1 / c` at the most grazing hit. A
//! backward-stable answer then misses by a few ulps times `A`.

use glam::DVec3;

use crate::follow::{Followed, PlaneEvent, Step, Stop, follow_from, follow_planes};
use crate::optics::Fresnel;
use crate::solid::Glass;

/// A ray judged against a point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Judged {
    /// The ray after the path.
    pub followed: Followed,
    /// Its relative miss of the point ([`Followed::miss`]).
    pub miss: f64,
    /// The path's amplification of rounding (at least 1).
    pub amplification: f64,
    /// The Fresnel weight's change per radian of any event's ray.
    pub weight_slope: f64,
}

/// The change of 1e-9 rad by which the amplification is measured.
const TURN: f64 = 1e-9;

/// The relative distance of `point` from the ray of `f`, for a path whose part before `f` was
/// `before` long.
fn miss_after(f: &Followed, before: f64, point: DVec3, eye: DVec3) -> f64 {
    let v = point - f.origin;
    let s = v.dot(f.direction).max(0.0);
    let off = (v - s * f.direction).length();
    let scale = (before + f.length + v.length()).max((point - eye).length());
    if scale > 0.0 { off / scale } else { 0.0 }
}

/// The judgement of `whole` (the ray through all `events` of a path) against `point`: `head(k)`
/// follows the ray through the first `k` events, `tail(k, origin, dir)` through the rest from a
/// start on the `k`-th event's surface; `grazing` is the least incidence cosine met.
fn judged(
    whole: Followed,
    events: usize,
    grazing: f64,
    point: DVec3,
    eye: DVec3,
    head: impl Fn(usize) -> Option<Followed>,
    tail: impl Fn(usize, DVec3, DVec3) -> Option<Followed>,
) -> Judged {
    let miss = whole.miss(point, eye);
    let mut amplification = 1.0 / grazing.max(f64::MIN_POSITIVE);
    let mut weight_slope = 0.0f64;
    for k in 0..=events {
        let Some(head) = head(k) else { continue };
        let (e1, e2) = head.direction.any_orthonormal_pair();
        for e in [e1, -e1, e2, -e2] {
            if let Some(tail) = tail(k, head.origin, (head.direction + TURN * e).normalize()) {
                let m = miss_after(&tail, head.length, point, eye);
                amplification = amplification.max((m - miss).abs() / TURN);
                weight_slope = weight_slope.max((head.weight * tail.weight - whole.weight).abs() / TURN);
            }
        }
    }
    Judged {
        followed: whole,
        miss,
        amplification,
        weight_slope,
    }
}

/// Judges `eye + s dir` on `glass` through `steps` against `point`.
pub fn judge(
    glass: &Glass,
    steps: &[Step],
    eye: DVec3,
    dir: DVec3,
    point: DVec3,
    fresnel: Fresnel,
) -> Result<Judged, Stop> {
    let (whole, grazing) = follow_from(glass, steps, eye, dir, fresnel, false)?;
    Ok(judged(
        whole,
        steps.len(),
        grazing,
        point,
        eye,
        |k| {
            follow_from(glass, &steps[..k], eye, dir, fresnel, false)
                .ok()
                .map(|f| f.0)
        },
        |k, o, d| {
            follow_from(glass, &steps[k..], o, d, fresnel, k > 0)
                .ok()
                .map(|f| f.0)
        },
    ))
}

/// Judges `eye + s dir`, starting in index `n_eye`, through the planes `events` against `point`.
pub fn judge_planes(
    events: &[PlaneEvent],
    n_eye: f64,
    eye: DVec3,
    dir: DVec3,
    point: DVec3,
    fresnel: Fresnel,
) -> Result<Judged, Stop> {
    let whole = follow_planes(events, n_eye, eye, dir, fresnel)?;
    // The least incidence cosine along the path.
    let grazing = (0..events.len())
        .filter_map(|k| {
            let head = follow_planes(&events[..k], n_eye, eye, dir, fresnel).ok()?;
            Some(head.direction.dot(events[k].normal).abs())
        })
        .fold(1.0f64, f64::min);
    // The index the ray is in after `k` events: a mirror's `n_beyond` is the medium behind it.
    let n_after = |k: usize| {
        events[..k]
            .iter()
            .rfind(|e| e.interaction == crate::Interaction::Refract)
            .map_or(n_eye, |e| e.n_beyond)
    };
    Ok(judged(
        whole,
        events.len(),
        grazing,
        point,
        eye,
        |k| follow_planes(&events[..k], n_eye, eye, dir, fresnel).ok(),
        |k, o, d| follow_planes(&events[k..], n_after(k), o, d, fresnel).ok(),
    ))
}

/// What a ray is followed through: a glass's surfaces, or a planar path's planes (a box's or a
/// cylinder cap's faces extended, as the core's solvers answer on them).
#[derive(Clone, Debug)]
pub enum Model {
    /// The surfaces of a glass.
    Glass(Box<Glass>),
    /// Infinite planes, and the index at the eye.
    Planes(Vec<PlaneEvent>, f64),
}

impl Model {
    /// [`crate::follow()`] or [`follow_planes`] (the planes ignore `steps`: they are the path).
    pub fn follow(&self, steps: &[Step], eye: DVec3, dir: DVec3, fresnel: Fresnel) -> Result<Followed, Stop> {
        match self {
            Model::Glass(g) => crate::follow(g, steps, eye, dir, fresnel),
            Model::Planes(p, n_eye) => follow_planes(p, *n_eye, eye, dir, fresnel),
        }
    }

    /// [`judge`] or [`judge_planes`].
    pub fn judge(
        &self,
        steps: &[Step],
        eye: DVec3,
        dir: DVec3,
        point: DVec3,
        fresnel: Fresnel,
    ) -> Result<Judged, Stop> {
        match self {
            Model::Glass(g) => judge(g, steps, eye, dir, point, fresnel),
            Model::Planes(p, n_eye) => judge_planes(p, *n_eye, eye, dir, point, fresnel),
        }
    }
}
