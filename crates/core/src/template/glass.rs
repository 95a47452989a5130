use super::fresnel::event_weight;
use super::path::Path;
use super::plane::Plane;
use super::snell::{reflect, refract};
use super::trace::Traced;
use crate::classes::ClassKey;
use crate::{FresnelModel, Interaction, InvalidInput, NoPath};

/// Where an eye ray meets a surface of a glass primitive.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceHit {
    /// The ray parameter of the hit, `> 0`.
    pub t: Real,
    /// The surface's index in its primitive.
    pub surface: u8,
    /// The unit normal at the hit, pointing out of the glass.
    pub normal: Vec3,
}

/// A closed piece of glass of one index in a surrounding medium, as the exact tracer sees it.
pub trait Glass {
    /// The index of the glass.
    fn n_glass(&self) -> Real;
    /// The index of the surrounding medium.
    fn n_medium(&self) -> Real;
    /// The first surface met by `o + t d`, `t > 0`; `from` is the surface the ray starts on, whose
    /// zero-distance hit is skipped.
    fn first_hit(&self, o: Vec3, d: Vec3, from: Option<u8>) -> Option<SurfaceHit>;
    /// `true` when `p` is strictly inside the glass.
    fn contains(&self, p: Vec3) -> bool;
    /// `true` when `p` is strictly inside the primitive's outer boundary (in the glass, or in a
    /// cavity such as a drinking glass's cup).
    fn encloses(&self, p: Vec3) -> bool {
        self.contains(p)
    }
}

/// An eye ray followed through one class: the ray after its last event, and the ray parameter of
/// the next surface it would meet (`None`: it leaves the primitive for good).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Followed {
    /// The ray after the last event, with the product of the events' weights.
    pub traced: Traced,
    /// The ray parameter, from `traced.origin`, of the next surface hit.
    pub next_hit: Option<Real>,
}

impl Followed {
    /// `true` when `point` lies on the followed ray before any further surface, within `tol`
    /// relative to the path length.
    pub fn reaches(&self, point: Vec3, eye: Vec3, tol: Real) -> bool {
        let along = (point - self.traced.origin).dot(self.traced.direction);
        let before_next = self
            .next_hit
            .is_none_or(|t| along <= t * (1.0 + tol) + tol * self.traced.length);
        self.traced.relative_miss(point, eye) <= tol && before_next
    }
}

/// Follows the eye ray `eye + t dir` through the events of `key` on the finite primitive, with exact
/// Snell refraction, reflection and Fresnel weights.
///
/// Errors: [`NoPath::MissedInterface`] when the ray meets another surface (or none) where the class
/// needs event `i`; [`NoPath::TotalInternalReflection`] where it must refract.
pub fn follow<G: Glass + ?Sized>(
    glass: &G,
    key: &ClassKey,
    eye: Vec3,
    dir: Vec3,
    model: FresnelModel,
) -> Result<Followed, NoPath> {
    if !eye.is_finite() || !dir.is_finite() {
        return Err(InvalidInput::NonFinite.into());
    }
    let mut d = dir.normalize_or_zero();
    if d == Vec3::ZERO {
        return Err(InvalidInput::ZeroNormal.into());
    }
    let (ng, nm) = (glass.n_glass(), glass.n_medium());
    let mut o = eye;
    let mut from = None;
    let mut in_glass = glass.contains(eye);
    let mut weight: Real = 1.0;
    let mut length: Real = 0.0;
    for (i, (surface, interaction)) in key.events().enumerate() {
        let ev = NoPath::MissedInterface { event: i as u8 };
        let h = glass.first_hit(o, d, from).ok_or(ev)?;
        if h.surface != surface {
            return Err(ev);
        }
        o += h.t * d;
        length += h.t;
        from = Some(surface);
        let (n1, n2) = if in_glass { (ng, nm) } else { (nm, ng) };
        let cos = math::abs(d.dot(h.normal));
        weight *= event_weight(model, interaction, cos, n1, n2);
        match interaction {
            Interaction::Refract => {
                d = refract(d, h.normal, n1, n2)
                    .ok_or(NoPath::TotalInternalReflection { event: i as u8 })?
                    .normalize();
                in_glass = !in_glass;
            }
            Interaction::Reflect => d = reflect(d, h.normal).normalize(),
        }
    }
    let next_hit = glass.first_hit(o, d, from).map(|h| h.t);
    Ok(Followed {
        traced: Traced {
            origin: o,
            direction: d,
            weight,
            length,
        },
        next_hit,
    })
}

/// The limits of the branching tracer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClassifyLimits {
    /// The largest number of events of a branch.
    pub max_events: usize,
    /// Branches lighter than this are cut.
    pub min_weight: Real,
    /// The Fresnel model of the branch weights.
    pub fresnel: FresnelModel,
}

impl Default for ClassifyLimits {
    fn default() -> Self {
        Self {
            max_events: 4,
            min_weight: 1.0 / 512.0,
            fresnel: FresnelModel::Exact,
        }
    }
}

/// The largest number of branches [`classify`] returns.
pub const MAX_BRANCHES: usize = 32;

/// One branch of an eye ray through a primitive.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Branch {
    /// Its class.
    pub key: ClassKey,
    /// The product of its events' weights.
    pub weight: Real,
    /// Where it left its last event (the eye for the empty key).
    pub origin: Vec3,
    /// Its direction after the last event.
    pub direction: Vec3,
    /// `true` when it left the primitive for good; `false` when cut at the event limit.
    pub escaped: bool,
}

/// The branches of one eye ray.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Branches {
    items: [Branch; MAX_BRANCHES],
    len: usize,
    /// The total weight of the branches cut by the event or weight limit, or past [`MAX_BRANCHES`].
    pub cut_weight: Real,
}

impl Branches {
    /// The branches, in depth-first order (reflection before refraction at each event).
    pub fn as_slice(&self) -> &[Branch] {
        &self.items[..self.len]
    }

    /// The branch of a class.
    pub fn find(&self, key: &ClassKey) -> Option<&Branch> {
        self.as_slice().iter().find(|b| b.key == *key)
    }

    /// The branch of largest weight.
    pub fn dominant(&self) -> Option<&Branch> {
        self.as_slice()
            .iter()
            .fold(None, |best: Option<&Branch>, b| match best {
                Some(x) if x.weight >= b.weight => Some(x),
                _ => Some(b),
            })
    }

    fn push(&mut self, b: Branch) {
        if self.len < MAX_BRANCHES {
            self.items[self.len] = b;
            self.len += 1;
        } else {
            self.cut_weight += b.weight;
        }
    }
}

/// Classifies an eye ray exactly: traces `eye + t dir` through the primitive, splitting at every
/// surface into the reflected branch (weight `R`) and the refracted one (`1 - R`; none on total
/// internal reflection, where the reflection weighs 1), down to `limits`. Each branch carries its
/// class, weight and the ray it leaves along. A ray that misses the primitive gives one branch with
/// the empty key.
///
/// Errors: non-finite input; [`NoPath::EyeInsideGlass`].
pub fn classify<G: Glass + ?Sized>(
    glass: &G,
    eye: Vec3,
    dir: Vec3,
    limits: &ClassifyLimits,
) -> Result<Branches, NoPath> {
    if !eye.is_finite() || !dir.is_finite() {
        return Err(InvalidInput::NonFinite.into());
    }
    if glass.contains(eye) {
        return Err(NoPath::EyeInsideGlass);
    }
    let d0 = dir.normalize_or_zero();
    if d0 == Vec3::ZERO {
        return Err(InvalidInput::ZeroNormal.into());
    }
    let empty = Branch {
        key: ClassKey::EMPTY,
        weight: 1.0,
        origin: eye,
        direction: d0,
        escaped: true,
    };
    let mut out = Branches {
        items: [empty; MAX_BRANCHES],
        len: 0,
        cut_weight: 0.0,
    };
    #[derive(Clone, Copy)]
    struct Pending {
        key: ClassKey,
        o: Vec3,
        d: Vec3,
        w: Real,
        from: Option<u8>,
        in_glass: bool,
    }
    let start = Pending {
        key: ClassKey::EMPTY,
        o: eye,
        d: d0,
        w: 1.0,
        from: None,
        in_glass: false,
    };
    let mut stack = [start; 2 * crate::MAX_EVENTS + 2];
    let mut top = 1;
    let (ng, nm) = (glass.n_glass(), glass.n_medium());
    while top > 0 {
        top -= 1;
        let p = stack[top];
        let Some(h) = glass.first_hit(p.o, p.d, p.from) else {
            out.push(Branch {
                key: p.key,
                weight: p.w,
                origin: p.o,
                direction: p.d,
                escaped: !p.in_glass,
            });
            continue;
        };
        if p.key.len() >= limits.max_events.min(crate::MAX_EVENTS) {
            out.push(Branch {
                key: p.key,
                weight: p.w,
                origin: p.o,
                direction: p.d,
                escaped: false,
            });
            continue;
        }
        let o = p.o + h.t * p.d;
        let (n1, n2) = if p.in_glass { (ng, nm) } else { (nm, ng) };
        let cos = math::abs(p.d.dot(h.normal));
        let refracted = refract(p.d, h.normal, n1, n2);
        let r_w = if refracted.is_some() {
            event_weight(limits.fresnel, Interaction::Reflect, cos, n1, n2)
        } else {
            1.0
        };
        let t_w = event_weight(limits.fresnel, Interaction::Refract, cos, n1, n2);
        let mut children = [None, None];
        if let Some(t) = refracted {
            children[0] = Some((Interaction::Refract, t.normalize(), p.w * t_w, !p.in_glass));
        }
        children[1] = Some((
            Interaction::Reflect,
            reflect(p.d, h.normal).normalize(),
            p.w * r_w,
            p.in_glass,
        ));
        // Pushed refraction first, so the reflection is taken first.
        for (interaction, d, w, in_glass) in children.into_iter().flatten() {
            let key = match p.key.with(h.surface, interaction) {
                Some(k) if w >= limits.min_weight && w > 0.0 => k,
                _ => {
                    out.cut_weight += w;
                    continue;
                }
            };
            if top < stack.len() {
                stack[top] = Pending {
                    key,
                    o,
                    d,
                    w,
                    from: Some(h.surface),
                    in_glass,
                };
                top += 1;
            } else {
                out.cut_weight += w;
            }
        }
    }
    Ok(out)
}

/// The virtual vertex of `point` seen from `eye` through a class of planar glass whose path is
/// `path` (the faces' planes extended, [`Path::solve`]): a box's, a polyhedron's.
pub fn solve_planar<G: Glass + ?Sized>(
    glass: &G,
    path: Result<Path, NoPath>,
    eye: Vec3,
    point: Vec3,
    opts: &crate::SolveOptions,
) -> super::solution::Solution {
    use super::solution::Solution;
    if !eye.is_finite() || !point.is_finite() {
        return Solution::failed(InvalidInput::NonFinite.into(), eye, point, 0);
    }
    if glass.contains(eye) {
        return Solution::failed(NoPath::EyeInsideGlass, eye, point, 0);
    }
    match path {
        Ok(p) => p.solve(eye, point, opts),
        Err(e) => Solution::failed(e, eye, point, 0),
    }
}

/// The [`Path`] of a class whose surfaces are planes (`plane(surface)`; `None` for a curved one),
/// from an eye outside the glass: refractions alternate between the glass and the medium, a
/// reflection's far side is the other medium.
///
/// Errors: [`InvalidInput::ForeignClass`] for the empty key or a surface that is not a plane.
pub fn planar_path(
    key: &ClassKey,
    n_glass: Real,
    n_medium: Real,
    plane: impl Fn(u8) -> Option<Plane>,
) -> Result<Path, NoPath> {
    if key.is_empty() {
        return Err(InvalidInput::ForeignClass.into());
    }
    let mut p = Path::new(n_medium);
    let mut in_glass = false;
    for (s, interaction) in key.events() {
        let pl = plane(s).ok_or(NoPath::InvalidInput(InvalidInput::ForeignClass))?;
        p = match interaction {
            Interaction::Refract => {
                in_glass = !in_glass;
                p.refract(pl, if in_glass { n_glass } else { n_medium })
            }
            Interaction::Reflect => p.reflect(pl, if in_glass { n_medium } else { n_glass }),
        };
    }
    Ok(p)
}
