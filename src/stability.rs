//! The stability table: every solver on its stiff and extreme cases, checked against physics.
//!
//! Each case builds instances whose answer is known to exist (or known not to): a solvable instance
//! is made by choosing an eye ray, tracing it forward through the path with exact Snell's law and
//! placing the point on the ray that comes out, so a solution exists by construction. Each instance
//! is then solved from scratch in f64 and in f32 and checked:
//!
//! - f64: the returned eye ray, traced forward by the independent oracle (`vitreous-oracle`: Snell
//!   and Fresnel written out, parry3d's ray casts for the primitives), passes within the case's
//!   bound (relative to the path length) of the point, or within 32 ulp of the path's measured
//!   amplification of rounding where that is larger (grazing exits, the critical angle);
//! - f32 (for scenes up to 1e4 units, coordinates relative to the eye): the virtual vertex and the
//!   eye ray within `1e-5` (relative) of the f64 answer;
//! - every field finite, whatever the status; instances with no path must report one, in f64 and
//!   (where the row holds f32) in f32.
//!
//! Instances are made with the oracle too: its plane tracer for the paths, its branching tracer
//! for the primitives.

use vitreous_core::f64::{Path, Plane, Slab, Solution, Vec3};
use vitreous_core::{ClassKey, Interaction, NoPath, SolveOptions, Status};
use vitreous_oracle::convert::planes;
use vitreous_oracle::{Fresnel, Judged, follow_planes, judge_planes};

pub mod primitives;
use primitives::*;

/// The default bound on the f64 relative miss, for rows whose instances all take their own
/// (see [`cases`]: every row sets its own from what it measures).
pub const F64_BOUND: f64 = 1e-12;
/// The default bound of the primitives' rows without a solvable instance.
pub const PRIM_BOUND: f64 = 1e-10;
/// The bound on the f32 deviation from the f64 answer: a requirement, not a measurement (1e-5 of
/// the scene is 0.01 px across a 1000-pixel view, what the GPU's f32 solve must deliver); the
/// rows that hold f32 measure 1.4e-7 to 7.7e-6 (2026-12-16).
pub const F32_BOUND: f64 = 1e-5;

/// What an instance expects.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Expect {
    /// A path exists (by construction).
    Solvable,
    /// No path exists; the solver must say so.
    NoPath,
}

/// What an instance solves.
// A `Path` is a fixed array of events, held inline by design (the core does not allocate); the
// instances were this large before, holding both.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Copy, Debug)]
pub enum Subject {
    /// A path of planes, by [`Path::solve`].
    Path(Path),
    /// A class of a glass primitive, by the primitive's solver.
    Primitive(primitives::Prim, ClassKey),
}

/// One solve to check.
#[derive(Clone, Copy, Debug)]
pub struct Instance {
    /// What is solved.
    pub subject: Subject,
    /// The eye.
    pub eye: Vec3,
    /// The point.
    pub point: Vec3,
    /// What must come out.
    pub expect: Expect,
}

impl Instance {
    /// An instance of a path.
    pub fn path(path: Path, eye: Vec3, point: Vec3, expect: Expect) -> Self {
        Self {
            subject: Subject::Path(path),
            eye,
            point,
            expect,
        }
    }

    /// An instance of a primitive's class.
    pub fn primitive(prim: primitives::Prim, key: ClassKey, eye: Vec3, point: Vec3, expect: Expect) -> Self {
        Self {
            subject: Subject::Primitive(prim, key),
            eye,
            point,
            expect,
        }
    }

    /// The class, for a primitive's instance.
    pub fn key(&self) -> Option<ClassKey> {
        match self.subject {
            Subject::Primitive(_, key) => Some(key),
            Subject::Path(_) => None,
        }
    }
}

/// A row of the table.
pub struct Case {
    /// The case's name (also the name of its test).
    pub name: &'static str,
    /// Which solver it exercises.
    pub solver: &'static str,
    /// The bound on the f64 relative miss for this case ([`F64_BOUND`] but where the problem's own
    /// condition number exceeds what a rounded direction can meet).
    pub f64_bound: f64,
    /// Whether the f32 twin is held to [`F32_BOUND`] here (not for scenes beyond 1e4 units or
    /// geometry finer than f32 resolves, such as 1e-9 from the critical angle).
    pub f32_checked: bool,
    build: fn(&Rng) -> Vec<Instance>,
}

/// The outcome of a row.
#[derive(Clone, Debug, serde::Serialize)]
pub struct CaseReport {
    /// The case's name.
    pub name: String,
    /// The solver.
    pub solver: String,
    /// Instances solved.
    pub instances: usize,
    /// The largest relative miss of the f64 eye ray traced forward.
    pub max_rel_miss_f64: f64,
    /// The largest relative miss of the f32 eye ray traced forward (in f64).
    pub max_rel_miss_f32: f64,
    /// The largest deviation of the f32 answer from the f64 answer, relative to the scene scale.
    pub max_rel_dev_f32: f64,
    /// Whether the f32 deviation is held to the bound in this case.
    pub f32_checked: bool,
    /// The bound on `max_rel_miss_f64` in this case.
    pub f64_bound: f64,
    /// The largest iteration count (f64).
    pub max_iterations: u32,
    /// Solves where a solution exists and was not found (or was found outside the bounds).
    pub failures: usize,
    /// Solves that claimed a path where none exists, or produced a non-finite field.
    pub false_solutions: usize,
    /// The worst instance, to reproduce it: `eye`, `point` and the first failure's status.
    pub worst: String,
    /// Instances whose f32 deviation is not held to the bound: ill-conditioned (the answer's
    /// sensitivity to the point over 30, or several images near a caustic), or at the f32 floor
    /// of the geometry (the f32 answer traces as well, in f32, as the f64 answer rounded).
    pub f32_exempt: usize,
    /// The largest relative miss as a fraction of its instance's bound (at most 1 to pass).
    pub max_miss_of_bound: f64,
    /// The largest relative miss of the instances held to the case's own bound (not raised by
    /// their amplification of rounding): what the case's bound is set from.
    pub max_rel_miss_at_bound: f64,
    /// Instances whose bound is 32 ulp of the path's amplification of rounding, not the case's.
    pub amplified: usize,
    /// The largest condition estimate ([`Solution::condition`]) of the solved instances.
    pub max_condition: f64,
    /// Solved instances flagged as within rounding of their class's boundary
    /// ([`Solution::fragile`]).
    pub fragile: usize,
    /// Primitive instances judged on the solver's extended surfaces (a box's planes, a cylinder's
    /// walls) because the answer's ray leaves the finite glass within rounding of an edge or the
    /// solver found an image beyond the finite walls.
    pub extended: usize,
}

impl CaseReport {
    /// `true` when every instance met its bounds.
    pub fn passed(&self) -> bool {
        self.failures == 0
            && self.false_solutions == 0
            && self.max_miss_of_bound <= 1.0
            && (!self.f32_checked || self.max_rel_dev_f32 <= F32_BOUND)
    }

    /// Records a solved answer's condition estimate and fragile flag.
    pub(crate) fn conditioning(&mut self, s: &Solution) {
        if s.is_solved() {
            self.max_condition = self.max_condition.max(s.condition);
            self.fragile += usize::from(s.fragile);
        }
    }

    /// Records a solved instance's relative miss against its bound (the case's, or raised by the
    /// path's amplification of rounding), keeping the worst.
    pub(crate) fn record_miss(
        &mut self,
        miss: f64,
        bound: f64,
        case_bound: f64,
        inst: &Instance,
        worst: &mut f64,
    ) {
        if miss > *worst && *worst < f64::INFINITY {
            *worst = miss;
            self.worst = format!(
                "miss {miss:.3e} (bound {bound:.1e}) at eye {:?} point {:?}",
                inst.eye, inst.point
            );
        }
        self.max_rel_miss_f64 = self.max_rel_miss_f64.max(miss);
        self.max_miss_of_bound = self.max_miss_of_bound.max(miss / bound);
        if bound > case_bound {
            self.amplified += 1;
        } else {
            self.max_rel_miss_at_bound = self.max_rel_miss_at_bound.max(miss);
        }
        if miss.is_nan() || miss > bound {
            self.failures += 1;
        }
    }
}

/// SplitMix64: a small, seeded, reproducible generator.
pub struct Rng(std::cell::Cell<u64>);

impl Rng {
    /// A generator from a seed.
    pub fn new(seed: u64) -> Self {
        Self(std::cell::Cell::new(seed))
    }
    /// The next 64 random bits.
    pub fn next_u64(&self) -> u64 {
        self.0.set(self.0.get().wrapping_add(0x9E37_79B9_7F4A_7C15));
        let mut z = self.0.get();
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in `[0, 1)`.
    pub fn unit(&self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in `[a, b)`.
    pub fn range(&self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.unit()
    }
    /// Log-uniform in `[a, b)`, `0 < a < b`.
    pub fn log_range(&self, a: f64, b: f64) -> f64 {
        (a.ln() + (b.ln() - a.ln()) * self.unit()).exp()
    }
    /// A uniformly distributed unit vector.
    pub fn unit_vector(&self) -> Vec3 {
        loop {
            let v = Vec3::new(
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
            );
            let l = v.length();
            if l > 0.1 && l <= 1.0 {
                return v / l;
            }
        }
    }
}

/// A direction at `angle` (radians) from `-normal`, turned towards a random tangent.
fn ray_at_angle(rng: &Rng, normal: Vec3, angle: f64) -> Vec3 {
    let (a, b) = normal.any_orthonormal_pair();
    let phi = rng.range(0.0, std::f64::consts::TAU);
    let t = a * phi.cos() + b * phi.sin();
    (-normal * angle.cos() + t * angle.sin()).normalize()
}

/// Traces `dir` from `eye` through `path` with the oracle and places the point `dist` beyond the
/// last event.
fn point_along(path: &Path, eye: Vec3, dir: Vec3, dist: f64) -> Option<Vec3> {
    let (events, n_eye) = planes(path);
    let t = follow_planes(&events, n_eye, eye, dir, Fresnel::Off).ok()?;
    Some(t.origin + dist * t.direction)
}

/// The oracle's judgement of the eye ray `d` through `path` against `point`.
pub fn judge_path(path: &Path, eye: Vec3, point: Vec3, d: Vec3) -> Option<Judged> {
    let (events, n_eye) = planes(path);
    judge_planes(&events, n_eye, eye, d, point, Fresnel::Exact).ok()
}

/// The bound on one instance's relative miss: the case's, or 32 ulp of the path's amplification of
/// rounding where that is larger.
pub fn miss_bound(case_bound: f64, amplification: f64) -> f64 {
    case_bound.max(32.0 * f64::EPSILON * amplification)
}

/// A solvable instance: `dir` traced from `eye` through `path`, the point `dist` beyond the last
/// event; `None` when the ray misses an event or is totally reflected.
fn traced(path: Path, eye: Vec3, dir: Vec3, dist: f64) -> Option<Instance> {
    let point = point_along(&path, eye, dir, dist)?;
    Some(Instance::path(path, eye, point, Expect::Solvable))
}

fn random_slab(rng: &Rng, n_glass: f64, n_medium: f64, thickness: f64) -> Slab {
    let normal = rng.unit_vector();
    let origin = Vec3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0));
    Slab::new(origin, normal, thickness, n_glass, n_medium).expect("valid slab")
}

/// Slab instances: eye at `eye_dist` from the front face, incidence `angle`, point `exit_dist`
/// beyond the back face.
fn slab_instance(rng: &Rng, slab: &Slab, eye_dist: f64, angle: f64, exit_dist: f64) -> Option<Instance> {
    let n = slab.front.normal;
    let foot = slab.front.point;
    let dir = ray_at_angle(rng, n, angle);
    let eye = foot - dir * (eye_dist / angle.cos().max(1e-300));
    let eye = eye + n * (eye_dist - slab.front.signed_distance(eye));
    let path = slab.transmission_path(eye).ok()?;
    traced(path, eye, dir, exit_dist)
}

fn slabs_with_ior(rng: &Rng, n_glass: f64, n_medium: f64, count: usize) -> Vec<Instance> {
    let mut out = Vec::new();
    while out.len() < count {
        let slab = random_slab(rng, n_glass, n_medium, rng.log_range(1e-2, 10.0));
        let angle = rng.range(0.0, 89.0f64.to_radians());
        if let Some(i) = slab_instance(
            rng,
            &slab,
            rng.log_range(1e-2, 1e3),
            angle,
            rng.log_range(1e-2, 1e3),
        ) {
            out.push(i);
        }
    }
    out
}

fn build_random_slab(rng: &Rng) -> Vec<Instance> {
    let mut out = Vec::new();
    for _ in 0..200 {
        let ng = rng.range(1.01, 4.0);
        out.extend(slabs_with_ior(rng, ng, 1.0, 1));
    }
    out
}

macro_rules! ior_case {
    ($f:ident, $n:expr) => {
        fn $f(rng: &Rng) -> Vec<Instance> {
            slabs_with_ior(rng, $n, 1.0, 100)
        }
    };
}
ior_case!(build_ior_1_0, 1.0);
ior_case!(build_ior_1_0001, 1.0001);
ior_case!(build_ior_1_33, 1.33);
ior_case!(build_ior_1_5, 1.5);
ior_case!(build_ior_2_14, 2.14);
ior_case!(build_ior_2_42, 2.42);
ior_case!(build_ior_4_0, 4.0);

fn build_normal_incidence(rng: &Rng) -> Vec<Instance> {
    let mut out = Vec::new();
    for i in 0..50 {
        let slab = random_slab(rng, rng.range(1.1, 2.5), 1.0, rng.log_range(1e-2, 10.0));
        let n = slab.front.normal;
        let eye = slab.front.point + n * rng.log_range(1e-2, 1e2);
        let path = slab.transmission_path(eye).expect("outside");
        // M exactly on the normal through E, or a hair off it.
        let off = if i % 2 == 0 {
            0.0
        } else {
            rng.log_range(1e-15, 1e-9)
        };
        let (a, _) = n.any_orthonormal_pair();
        let point = slab.back().point - n * rng.log_range(1e-2, 1e2) + a * off;
        out.push(Instance::path(path, eye, point, Expect::Solvable));
    }
    out
}

fn build_grazing(rng: &Rng) -> Vec<Instance> {
    let mut out = Vec::new();
    while out.len() < 50 {
        let slab = random_slab(rng, rng.range(1.2, 2.5), 1.0, rng.log_range(0.1, 10.0));
        let angle = rng.range(89.9, 89.9999).to_radians();
        if let Some(i) = slab_instance(
            rng,
            &slab,
            rng.log_range(1e-3, 1.0),
            angle,
            rng.log_range(1e-2, 10.0),
        ) {
            out.push(i);
        }
    }
    out
}

fn build_under_water(rng: &Rng) -> Vec<Instance> {
    // n1 > n2: the eye under water (1.33) looks up through a flat port of glass into air, and
    // through a bare water surface into air.
    let mut out = Vec::new();
    while out.len() < 100 {
        let n = rng.unit_vector();
        let port = Plane::new(Vec3::ZERO, n).unwrap();
        let outer = Plane::new(n * rng.log_range(1e-3, 0.1), n).unwrap();
        let path = if out.len() % 2 == 0 {
            Path::new(1.33).refract(port, 1.5).refract(outer, 1.0)
        } else {
            Path::new(1.33).refract(port, 1.0)
        };
        let crit = (1.0f64 / 1.33).asin();
        let angle = rng.range(0.0, crit - 1e-3);
        let dir = -ray_at_angle(rng, n, angle);
        let eye = -dir * rng.log_range(1e-2, 1e2);
        out.extend(traced(path, eye, dir, rng.log_range(1e-2, 1e3)));
    }
    out
}

fn scaled_slabs(rng: &Rng, thickness: f64) -> Vec<Instance> {
    let mut out = Vec::new();
    let dists = [1e-3, 1e-1, 1.0, 1e2, 1e4, 1e6, 1e8];
    for &a in &dists {
        for &b in &dists {
            let slab = Slab::new(Vec3::ZERO, rng.unit_vector(), thickness, 1.5, 1.0).unwrap();
            let angle = rng.range(0.0, 80.0f64.to_radians());
            if let Some(i) = slab_instance(rng, &slab, a, angle, b) {
                out.push(i);
            }
        }
    }
    out
}

fn build_thin(rng: &Rng) -> Vec<Instance> {
    scaled_slabs(rng, 1e-9)
}

fn build_thick(rng: &Rng) -> Vec<Instance> {
    scaled_slabs(rng, 1e6)
}

fn build_far_point(rng: &Rng) -> Vec<Instance> {
    let mut out = Vec::new();
    while out.len() < 50 {
        let slab = random_slab(rng, rng.range(1.2, 2.5), 1.0, rng.log_range(1e-2, 10.0));
        let angle = rng.range(0.0, 85.0f64.to_radians());
        if let Some(i) = slab_instance(rng, &slab, rng.log_range(1e-1, 10.0), angle, 1e8) {
            out.push(i);
        }
    }
    out
}

fn build_point_on_back(rng: &Rng) -> Vec<Instance> {
    let mut out = Vec::new();
    while out.len() < 50 {
        let slab = random_slab(rng, rng.range(1.2, 2.5), 1.0, rng.log_range(1e-2, 10.0));
        let angle = rng.range(0.0, 85.0f64.to_radians());
        if let Some(i) = slab_instance(rng, &slab, rng.log_range(1e-1, 10.0), angle, 0.0) {
            out.push(i);
        }
    }
    out
}

fn build_point_on_front(rng: &Rng) -> Vec<Instance> {
    // Through the slab: impossible. In the front face's mirror: the point is its own image.
    let mut out = Vec::new();
    for i in 0..50 {
        let slab = random_slab(rng, rng.range(1.2, 2.5), 1.0, rng.log_range(1e-2, 10.0));
        let n = slab.front.normal;
        let eye = slab.front.point + rng.unit_vector() * 0.5 + n * rng.range(0.5, 5.0);
        let (a, b) = n.any_orthonormal_pair();
        let point = slab.front.point + a * rng.range(-3.0, 3.0) + b * rng.range(-3.0, 3.0);
        if i % 2 == 0 {
            let path = slab.transmission_path(eye).unwrap();
            out.push(Instance::path(path, eye, point, Expect::NoPath));
        } else {
            let path = slab.reflection_path(eye).unwrap();
            out.push(Instance::path(path, eye, point, Expect::Solvable));
        }
    }
    out
}

fn build_beyond_reach(rng: &Rng) -> Vec<Instance> {
    // The eye on the near face: the ray inside the glass is at most at the critical angle, so a
    // point on the far face beyond H tan(critical) cannot be reached.
    let mut out = Vec::new();
    for _ in 0..50 {
        let ng = rng.range(1.2, 2.5);
        let h = rng.log_range(1e-2, 10.0);
        let slab = random_slab(rng, ng, 1.0, h);
        let n = slab.front.normal;
        let (a, _) = n.any_orthonormal_pair();
        let eye = slab.front.point;
        let crit = (1.0 / ng).asin();
        let reach = h * crit.tan();
        let point = slab.back().point + a * reach * rng.range(1.0 + 1e-6, 10.0);
        let path = slab.transmission_path(eye).unwrap();
        out.push(Instance::path(path, eye, point, Expect::NoPath));
    }
    out
}

fn critical(rng: &Rng, offset: f64, interaction: Interaction) -> Vec<Instance> {
    // An eye inside glass (n = 1.5) looks at a glass-air plane at the critical angle + offset.
    let mut out = Vec::new();
    let ng = 1.5;
    let crit = (1.0f64 / ng).asin();
    while out.len() < 40 {
        let n = rng.unit_vector();
        let plane = Plane::new(Vec3::ZERO, n).unwrap();
        let dir = ray_at_angle(rng, n, crit + offset);
        let eye = -dir * rng.log_range(0.1, 10.0);
        let path = match interaction {
            Interaction::Refract => Path::new(ng).refract(plane, 1.0),
            Interaction::Reflect => Path::new(ng).reflect(plane, 1.0),
        };
        let inst = match point_along(&path, eye, dir, rng.log_range(0.1, 10.0)) {
            Some(point) => Instance::path(path, eye, point, Expect::Solvable),
            None => {
                // Above the critical angle no refraction exists: ask for a point in the plane
                // beyond the reach of the grazing exit ray.
                let hit = eye + dir * (plane.intersect(eye, dir).unwrap());
                let lateral = (hit - eye) - (hit - eye).dot(n) * n;
                let point = hit + lateral * rng.range(1e-6, 1.0);
                let point = point - plane.signed_distance(point) * n;
                Instance::path(path, eye, point, Expect::NoPath)
            }
        };
        out.push(inst);
    }
    out
}

fn build_crit_refract_below(rng: &Rng) -> Vec<Instance> {
    critical(rng, -1e-9, Interaction::Refract)
}
fn build_crit_refract_above(rng: &Rng) -> Vec<Instance> {
    critical(rng, 1e-9, Interaction::Refract)
}
fn build_crit_reflect_below(rng: &Rng) -> Vec<Instance> {
    critical(rng, -1e-9, Interaction::Reflect)
}
fn build_crit_reflect_above(rng: &Rng) -> Vec<Instance> {
    critical(rng, 1e-9, Interaction::Reflect)
}

fn build_non_finite(rng: &Rng) -> Vec<Instance> {
    let mut out = Vec::new();
    let bad = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
    for (i, &b) in bad.iter().cycle().take(30).enumerate() {
        let slab = random_slab(rng, 1.5, 1.0, 1.0);
        let eye = slab.front.point + slab.front.normal * 3.0;
        let path = slab.transmission_path(eye).unwrap();
        let point = slab.back().point - slab.front.normal;
        let inst = match i % 5 {
            0 => Instance::path(path, Vec3::new(b, 0.0, 0.0), point, Expect::NoPath),
            1 => Instance::path(path, eye, Vec3::new(0.0, b, 0.0), Expect::NoPath),
            2 => Instance::path(Path::new(b).refract(slab.front, 1.5), eye, point, Expect::NoPath),
            3 => {
                let p = Plane {
                    point: Vec3::new(0.0, 0.0, b),
                    normal: Vec3::Z,
                };
                Instance::path(Path::new(1.0).refract(p, 1.5), eye, point, Expect::NoPath)
            }
            _ => Instance::path(
                Path::new(1.0).refract(slab.front, 0.0),
                eye,
                point,
                Expect::NoPath,
            ),
        };
        out.push(inst);
    }
    out
}

fn build_round_trips(rng: &Rng, k: u32) -> Vec<Instance> {
    let mut out = Vec::new();
    while out.len() < 60 {
        let slab = random_slab(rng, rng.range(1.2, 2.5), 1.0, rng.log_range(1e-2, 10.0));
        let n = slab.front.normal;
        let angle = rng.range(0.0, 85.0f64.to_radians());
        let dir = ray_at_angle(rng, n, angle);
        let eye = slab.front.point - dir * rng.log_range(1e-1, 1e2);
        let Ok(path) = slab.internal_path(eye, k) else {
            continue;
        };
        out.extend(traced(path, eye, dir, rng.log_range(1e-2, 1e2)));
    }
    out
}

fn build_round_trips_1(rng: &Rng) -> Vec<Instance> {
    build_round_trips(rng, 1)
}
fn build_round_trips_3(rng: &Rng) -> Vec<Instance> {
    build_round_trips(rng, 3)
}

/// The unit cube `[0,1]^3` rotated and placed at random: its six faces with outward normals.
fn random_cube(rng: &Rng) -> [Plane; 6] {
    random_box(rng, [1.0, 1.0, 1.0])
}

/// A box of relative sides `dims`, rotated, scaled and placed at random.
fn random_box(rng: &Rng, dims: [f64; 3]) -> [Plane; 6] {
    let ax = rng.unit_vector();
    let ay = ax.any_orthonormal_vector();
    let az = ax.cross(ay);
    let s = rng.log_range(0.1, 10.0);
    let o = Vec3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0));
    [
        Plane::new(o, -ax).unwrap(),
        Plane::new(o + ax * (s * dims[0]), ax).unwrap(),
        Plane::new(o, -ay).unwrap(),
        Plane::new(o + ay * (s * dims[1]), ay).unwrap(),
        Plane::new(o, -az).unwrap(),
        Plane::new(o + az * (s * dims[2]), az).unwrap(),
    ]
}

/// Whether the traced path's event points all lie within the cube (so the infinite-plane path
/// is also the real cube's path), traced by the oracle.
fn inside_cube(path: &Path, eye: Vec3, dir: Vec3, cube: &[Plane; 6]) -> bool {
    let (events, n_eye) = planes(path);
    (1..=events.len()).all(
        |k| match follow_planes(&events[..k], n_eye, eye, dir, Fresnel::Off) {
            Ok(f) => {
                let tol = 1e-9 * (1.0 + f.origin.length());
                cube.iter().all(|face| face.signed_distance(f.origin) <= tol)
            }
            Err(_) => false,
        },
    )
}

fn build_side_tir(rng: &Rng, reflections: usize) -> Vec<Instance> {
    // Enter face -x, reflect alternately on -y and +y (perpendicular to the refracting pair), leave
    // by +x (the chapter's Figs. 6-8 and Eq. 28).
    let mut out = Vec::new();
    let mut tries = 0;
    while out.len() < 40 && tries < 200_000 {
        tries += 1;
        // A plate long along x (the chapter's Figs. 6-8): the ray bounces between its faces.
        let cube = random_box(rng, [1.0 + 1.5 * reflections as f64, 1.0, 1.0]);
        let ng = rng.range(1.45, 2.5);
        let mut path = Path::new(1.0).refract(cube[0], ng);
        for r in 0..reflections {
            path = path.reflect(if r % 2 == 0 { cube[2] } else { cube[3] }, 1.0);
        }
        path = path.refract(cube[1], 1.0);
        let n = cube[0].normal;
        let entry = cube[0].point
            + (cube[3].point - cube[0].point).dot(cube[3].normal) * rng.unit() * cube[3].normal
            + (cube[5].point - cube[0].point).dot(cube[5].normal) * rng.unit() * cube[5].normal;
        let dir = ray_at_angle(rng, n, rng.range(30.0, 89.0f64.to_radians()));
        let eye = entry - dir * rng.log_range(0.1, 100.0);
        if !inside_cube(&path, eye, dir, &cube) {
            continue;
        }
        out.extend(traced(path, eye, dir, rng.log_range(1e-2, 1e2)));
    }
    out
}

fn build_side_tir_1(rng: &Rng) -> Vec<Instance> {
    build_side_tir(rng, 1)
}
fn build_side_tir_2(rng: &Rng) -> Vec<Instance> {
    build_side_tir(rng, 2)
}
fn build_side_tir_3(rng: &Rng) -> Vec<Instance> {
    build_side_tir(rng, 3)
}

fn build_prism(rng: &Rng) -> Vec<Instance> {
    let mut out = Vec::new();
    while out.len() < 60 {
        let apex = rng.range(20.0, 60.0f64).to_radians();
        let ax = rng.unit_vector();
        let ay = ax.any_orthonormal_vector();
        // Two faces meeting at the apex line through the origin, the glass between them.
        let n1 = (-ax * (apex / 2.0).cos() + ay * (apex / 2.0).sin()).normalize();
        let n2 = (ax * (apex / 2.0).cos() + ay * (apex / 2.0).sin()).normalize();
        let f1 = Plane::new(Vec3::ZERO, n1).unwrap();
        let f2 = Plane::new(Vec3::ZERO, n2).unwrap();
        let ng = rng.range(1.3, 2.0);
        let path = Path::new(1.0).refract(f1, ng).refract(f2, 1.0);
        let entry = -ay * rng.range(0.5, 2.0) - ax * 0.0;
        let entry = entry - f1.signed_distance(entry) * n1;
        let dir = ray_at_angle(rng, n1, rng.range(0.0, 70.0f64.to_radians()));
        let eye = entry - dir * rng.log_range(0.5, 50.0);
        if f1.signed_distance(eye) <= 0.0 || f2.signed_distance(eye) > 0.0 {
            continue;
        }
        let (events, n_eye) = planes(&path);
        let Ok(t) = follow_planes(&events, n_eye, eye, dir, Fresnel::Off) else {
            continue;
        };
        // The ray must meet the second face after the first, inside the glass.
        if (t.origin - entry).dot(-ay) < 0.0 {
            continue;
        }
        let point = t.origin + t.direction * rng.log_range(0.1, 100.0);
        out.push(Instance::path(path, eye, point, Expect::Solvable));
    }
    out
}

fn build_water_cube(rng: &Rng) -> Vec<Instance> {
    // n = 1.33 < sqrt(2): in through the top face, out through an adjacent side face.
    let mut out = Vec::new();
    let mut tries = 0;
    while out.len() < 60 && tries < 200_000 {
        tries += 1;
        let cube = random_cube(rng);
        let path = Path::new(1.0).refract(cube[5], 1.33).refract(cube[1], 1.0);
        let top = cube[5].normal;
        let s = (cube[5].point - cube[4].point).dot(top);
        let entry = cube[4].point
            + top * s
            + cube[1].normal * (s * rng.range(0.5, 1.0))
            + cube[3].normal * (s * rng.unit());
        let dir = ray_at_angle(rng, top, rng.range(30.0, 89.0f64.to_radians()));
        if dir.dot(cube[1].normal) <= 0.0 {
            continue;
        }
        let eye = entry - dir * rng.log_range(0.5, 50.0);
        if !inside_cube(&path, eye, dir, &cube) {
            continue;
        }
        out.extend(traced(path, eye, dir, rng.log_range(0.1, 100.0)));
    }
    out
}

fn build_mirror(rng: &Rng) -> Vec<Instance> {
    let mut out = Vec::new();
    while out.len() < 100 {
        let n = rng.unit_vector();
        let plane = Plane::new(rng.unit_vector(), n).unwrap();
        let eye = plane.point + rng.unit_vector() * rng.log_range(0.1, 10.0);
        let eye = if plane.signed_distance(eye) < 0.0 {
            plane.mirror_point(eye)
        } else {
            eye
        };
        let point = plane.point + rng.unit_vector() * rng.log_range(0.1, 10.0);
        let point = if plane.signed_distance(point) < 0.0 {
            plane.mirror_point(point)
        } else {
            point
        };
        let path = Path::new(1.0).reflect(plane, rng.range(1.2, 2.5));
        out.push(Instance::path(path, eye, point, Expect::Solvable));
    }
    out
}

/// The table, in order.
pub fn cases() -> Vec<Case> {
    macro_rules! case {
        ($name:expr, $solver:expr, $f32:expr, $build:ident, $bound:expr) => {
            Case {
                name: $name,
                solver: $solver,
                f64_bound: $bound,
                f32_checked: $f32,
                build: $build,
            }
        };
    }
    // Each row's bound is about five times the worst relative miss measured on 2026-12-16 (seed
    // 2018) over its instances held to it, by the oracle; an instance whose path amplifies
    // rounding more (grazing hits, exits near the critical angle) is held to 32 ulp times its
    // amplification instead (the table's `ampl` column). Rows without a solvable instance held to
    // a fixed bound keep the defaults.
    vec![
        case!("random_slab", "slab", true, build_random_slab, 8e-14), // worst 1.4e-14
        case!(
            "normal_incidence_on_the_normal",
            "slab",
            true,
            build_normal_incidence,
            2e-14
        ), // worst 2.6e-15
        case!(
            "grazing_incidence_89_9999_deg",
            "slab",
            false,
            build_grazing,
            F64_BOUND
        ), // no instance held to it (amplified, or no path)
        case!("ior_1_0_identity", "slab", true, build_ior_1_0, 3e-15), // worst 5.4e-16
        case!("ior_1_0001", "slab", true, build_ior_1_0001, 4e-15),   // worst 6.5e-16
        case!("ior_1_33", "slab", true, build_ior_1_33, 8e-15),       // worst 1.6e-15
        case!("ior_1_5", "slab", true, build_ior_1_5, 3e-14),         // worst 4.9e-15
        case!("ior_2_14", "slab", true, build_ior_2_14, 3e-14),       // worst 4.4e-15
        case!("ior_2_42", "slab", true, build_ior_2_42, 2e-13),       // worst 2.1e-14
        case!("ior_4_0", "slab", true, build_ior_4_0, 7e-14),         // worst 1.3e-14
        case!(
            "eye_under_water_n1_gt_n2",
            "stack",
            true,
            build_under_water,
            5e-15
        ), // worst 9.8e-16
        case!(
            "slab_1e-9_thin_distances_1e-3_to_1e8",
            "slab",
            false,
            build_thin,
            6e-15
        ), // worst 1.1e-15
        case!(
            "slab_1e6_thick_distances_1e-3_to_1e8",
            "slab",
            false,
            build_thick,
            4e-15
        ), // worst 6.1e-16
        case!("far_point_1e8", "slab", false, build_far_point, 8e-14), // worst 1.5e-14
        case!("point_on_back_surface", "slab", true, build_point_on_back, 3e-15), // worst 5.9e-16
        case!(
            "point_on_front_surface",
            "slab+mirror",
            true,
            build_point_on_front,
            3e-15
        ), // worst 4.1e-16
        case!(
            "beyond_reach_no_solution",
            "slab",
            true,
            build_beyond_reach,
            F64_BOUND
        ), // no instance held to it (amplified, or no path)
        case!(
            "critical_angle_minus_1e-9_refract",
            "stack",
            false,
            build_crit_refract_below,
            2e-11
        ), // worst 3.0e-12
        case!(
            "critical_angle_plus_1e-9_refract",
            "stack",
            false,
            build_crit_refract_above,
            F64_BOUND
        ), // no instance held to it (amplified, or no path)
        case!(
            "critical_angle_minus_1e-9_reflect",
            "mirror",
            false,
            build_crit_reflect_below,
            3e-15
        ), // worst 5.8e-16
        case!(
            "critical_angle_plus_1e-9_reflect",
            "mirror",
            false,
            build_crit_reflect_above,
            5e-15
        ), // worst 9.1e-16
        case!(
            "nan_and_infinite_inputs",
            "slab",
            true,
            build_non_finite,
            F64_BOUND
        ), // no instance held to it (amplified, or no path)
        case!(
            "internal_round_trips_k1",
            "unfolded",
            true,
            build_round_trips_1,
            4e-14
        ), // worst 6.4e-15
        case!(
            "internal_round_trips_k3",
            "unfolded",
            true,
            build_round_trips_3,
            7e-14
        ), // worst 1.3e-14
        case!("side_face_tir_once", "unfolded", true, build_side_tir_1, 3e-14), // worst 5.8e-15
        case!("side_face_tir_twice", "unfolded", true, build_side_tir_2, 3e-14), // worst 5.0e-15
        case!(
            "side_face_tir_three_times",
            "unfolded",
            true,
            build_side_tir_3,
            2e-14
        ), // worst 2.8e-15
        case!("prism_chain", "chain", true, build_prism, 2e-14),      // worst 3.1e-15
        case!(
            "water_cube_adjacent_faces",
            "chain",
            true,
            build_water_cube,
            6e-15
        ), // worst 1.1e-15
        case!("mirror_reflection", "mirror", true, build_mirror, 5e-15), // worst 9.2e-16
        // Measured 2026-12-17 (seed 2018).
        case!(
            "polyhedron_random",
            "polyhedron",
            true,
            build_polyhedron_random,
            8e-14
        ), // worst 1.5e-14
        case!(
            "gem_24_facets_ior_2_42",
            "polyhedron",
            true,
            build_gem_ior_2_42,
            2e-14
        ), // worst 3.3e-15
        case!(
            "prism_minimum_deviation",
            "polyhedron",
            true,
            build_prism_minimum_deviation,
            3e-15
        ), // worst 5.1e-16
        case!(
            "polyhedron_grazing_89_9_deg",
            "polyhedron",
            false,
            build_polyhedron_grazing,
            F64_BOUND
        ), // no instance held to it (every one amplified)
        // Rays within 1e-6 of a corner: below the f32 twin's resolution of the scene.
        case!(
            "polyhedron_rays_at_its_corners",
            "polyhedron",
            false,
            build_polyhedron_corners,
            4e-14
        ), // worst 6.6e-15
        case!("cube_random", "cuboid", true, build_cube_random, 6e-14), // worst 1.1e-14
        case!("cube_ior_1_0", "cuboid", true, build_cube_ior_1_0, 2e-15), // worst 3.1e-16
        case!("cube_ior_1_33_water", "cuboid", true, build_cube_ior_1_33, 7e-15), // worst 1.2e-15
        case!("cube_ior_2_42", "cuboid", true, build_cube_ior_2_42, 5e-14), // worst 9.9e-15
        case!(
            "cube_eye_1e-6_from_a_face",
            "cuboid",
            false,
            build_cube_eye_near_face,
            7e-13
        ), // worst 1.2e-13
        case!(
            "cube_grazing_89_9_deg_each_face",
            "cuboid",
            true,
            build_cube_grazing,
            5e-12
        ), // worst 9.0e-13
        case!(
            "cube_points_on_edges_and_corners",
            "cuboid",
            true,
            build_cube_edges_corners,
            5e-16
        ), // worst 9.9e-17
        case!(
            "cube_points_inside_the_glass",
            "cuboid",
            true,
            build_cube_inside,
            2e-14
        ), // worst 2.3e-15
        case!(
            "cube_point_in_front_no_solution",
            "cuboid",
            true,
            build_cube_no_solution,
            PRIM_BOUND
        ), // no instance held to it (amplified, or no path)
        case!("cylinder_random", "cylinder", true, build_cylinder_random, 3e-13), // worst 5.9e-14
        case!(
            "cylinder_ior_1_0",
            "cylinder",
            true,
            build_cylinder_ior_1_0,
            2e-15
        ), // worst 2.9e-16
        case!(
            "cylinder_ior_1_33",
            "cylinder",
            true,
            build_cylinder_ior_1_33,
            3e-14
        ), // worst 4.6e-15
        case!(
            "cylinder_ior_2_42",
            "cylinder",
            true,
            build_cylinder_ior_2_42,
            2e-13
        ), // worst 2.7e-14
        case!(
            "cylinder_four_refractions",
            "cylinder",
            true,
            build_cylinder_four_refractions,
            2e-13
        ), // worst 2.6e-14
        case!(
            "cylinder_point_on_axis",
            "cylinder",
            true,
            build_cylinder_point_on_axis,
            2e-15
        ), // worst 3.0e-16
        case!(
            "cylinder_silhouette_1e-6",
            "cylinder",
            false,
            build_cylinder_silhouette,
            1e-11
        ), // worst 1.9e-12
        case!(
            "cylinder_points_inside_the_glass",
            "cylinder",
            true,
            build_cylinder_inside,
            2e-13
        ), // worst 3.0e-14
        case!("sphere_random", "sphere", true, build_sphere_random, 3e-13), // worst 5.7e-14
        case!("sphere_ior_1_0", "sphere", true, build_sphere_ior_1_0, 2e-15), // worst 2.9e-16
        case!(
            "sphere_grazing_1e-6",
            "sphere",
            false,
            build_sphere_grazing,
            4e-12
        ), // worst 7.2e-13
        case!("sphere_points_inside", "sphere", true, build_sphere_inside, 4e-15), // worst 7.2e-16
        case!(
            "sphere_point_in_front_no_solution",
            "sphere",
            true,
            build_sphere_no_solution,
            PRIM_BOUND
        ), // no instance held to it (amplified, or no path)
    ]
}

/// The instances of a case for a seed.
pub fn instances(case: &Case, seed: u64) -> Vec<Instance> {
    let rng = Rng::new(seed ^ fxhash(case.name));
    (case.build)(&rng)
}

/// Runs one case.
pub fn run_case(case: &Case, seed: u64) -> CaseReport {
    let instances = instances(case, seed);
    let opts = SolveOptions::default();
    let mut r = CaseReport {
        name: case.name.into(),
        solver: case.solver.into(),
        instances: instances.len(),
        max_rel_miss_f64: 0.0,
        max_rel_miss_f32: 0.0,
        max_rel_dev_f32: 0.0,
        f32_checked: case.f32_checked,
        f64_bound: case.f64_bound,
        max_iterations: 0,
        failures: 0,
        false_solutions: 0,
        worst: String::new(),
        f32_exempt: 0,
        max_miss_of_bound: 0.0,
        max_rel_miss_at_bound: 0.0,
        amplified: 0,
        extended: 0,
        max_condition: 0.0,
        fragile: 0,
    };
    let mut worst_miss = -1.0;
    for inst in &instances {
        let path = match inst.subject {
            Subject::Primitive(prim, key) => {
                primitives::check(&mut r, case, inst, &prim, &key, &opts, &mut worst_miss);
                continue;
            }
            Subject::Path(path) => path,
        };
        let s = path.solve(inst.eye, inst.point, &opts);
        r.max_iterations = r.max_iterations.max(s.iterations);
        r.conditioning(&s);
        let p32 = vitreous_core::twin::path(&path, inst.eye);
        let s32 = p32.solve(
            vitreous_core::f32::Vec3::ZERO,
            (inst.point - inst.eye).as_vec3(),
            &opts,
        );
        let finite = s.is_finite() && s32.virtual_vertex.is_finite() && s32.direction.is_finite();
        if !finite {
            r.false_solutions += 1;
            r.worst = format!("non-finite answer at eye {:?} point {:?}", inst.eye, inst.point);
            continue;
        }
        match (inst.expect, s.status) {
            (Expect::NoPath, Status::Solved) => {
                r.false_solutions += 1;
                r.worst = format!("claimed a path at eye {:?} point {:?}", inst.eye, inst.point);
            }
            (Expect::NoPath, Status::NoPath(_)) => {
                // The f32 twin must not claim one either, where the row holds f32.
                if s32.is_solved() && case.f32_checked {
                    r.false_solutions += 1;
                    r.worst = format!(
                        "the f32 twin claimed a path at eye {:?} point {:?}",
                        inst.eye, inst.point
                    );
                }
            }
            (Expect::Solvable, Status::NoPath(reason)) => {
                r.failures += 1;
                if r.worst.is_empty() || worst_miss < f64::INFINITY {
                    r.worst = format!("{reason} at eye {:?} point {:?}", inst.eye, inst.point);
                    worst_miss = f64::INFINITY;
                }
            }
            (Expect::Solvable, Status::Solved) => {
                let (miss, bound) = match judge_path(&path, inst.eye, inst.point, s.direction) {
                    Some(j) => (j.miss, miss_bound(case.f64_bound, j.amplification)),
                    None => (f64::INFINITY, case.f64_bound),
                };
                r.record_miss(miss, bound, case.f64_bound, inst, &mut worst_miss);
                if !s32.is_solved() {
                    if case.f32_checked {
                        r.failures += 1;
                    }
                    continue;
                }
                let d32 = s32.direction.as_dvec3();
                let miss32 = judge_path(&path, inst.eye, inst.point, d32).map_or(f64::INFINITY, |j| j.miss);
                r.max_rel_miss_f32 = r.max_rel_miss_f32.max(miss32);
                let scale = (inst.point - inst.eye).length().max(f64::MIN_POSITIVE);
                let v32 = s32.virtual_vertex.as_dvec3() + inst.eye;
                let dev = ((v32 - s.virtual_vertex).length() / scale).max((d32 - s.direction).length());
                r.max_rel_dev_f32 = r.max_rel_dev_f32.max(dev);
            }
        }
    }
    r
}

fn fxhash(s: &str) -> u64 {
    s.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ b as u64).wrapping_mul(0x100_0000_01b3)
    })
}

/// The default seed of the table.
pub const SEED: u64 = 2018;

/// Runs every case with the default seed.
pub fn run_all() -> Vec<CaseReport> {
    cases().iter().map(|c| run_case(c, SEED)).collect()
}

/// Runs the named case with the default seed, if it exists.
pub fn run_named(name: &str) -> Option<CaseReport> {
    cases().iter().find(|c| c.name == name).map(|c| run_case(c, SEED))
}

/// Checks that a reason is the one expected (used by the tests).
pub fn reason(s: &Solution) -> Option<NoPath> {
    match s.status {
        Status::Solved => None,
        Status::NoPath(r) => Some(r),
    }
}

/// One solve of an instance under a budget: the iterations it used and the relative misses of its
/// eye ray traced forward (f64, and the f32 twin's ray traced in f64); `None` for a miss where
/// that solve found no path.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Attempt {
    /// Iterations (or function evaluations) the f64 solve used.
    pub iterations: u32,
    /// The f64 answer's relative miss.
    pub miss_f64: Option<f64>,
    /// The f32 twin's relative miss.
    pub miss_f32: Option<f64>,
}

/// Solves a solvable instance with `opts` (its iteration budget, for the report's error against
/// cost) and measures both answers against physics; `None` for an instance without a path.
pub fn attempt(inst: &Instance, opts: &SolveOptions) -> Option<Attempt> {
    if inst.expect != Expect::Solvable {
        return None;
    }
    match inst.subject {
        Subject::Path(path) => {
            let s = path.solve(inst.eye, inst.point, opts);
            let traced = |d: Vec3| judge_path(&path, inst.eye, inst.point, d).map(|j| j.miss);
            let s32 = vitreous_core::twin::path(&path, inst.eye).solve(
                vitreous_core::f32::Vec3::ZERO,
                (inst.point - inst.eye).as_vec3(),
                opts,
            );
            Some(Attempt {
                iterations: s.iterations,
                miss_f64: if s.is_solved() { traced(s.direction) } else { None },
                miss_f32: if s32.is_solved() {
                    traced(s32.direction.as_dvec3())
                } else {
                    None
                },
            })
        }
        Subject::Primitive(prim, key) => {
            let s = prim.solve(&key, inst.eye, inst.point, opts);
            let miss_f64 = s
                .is_solved()
                .then(|| prim.miss(&key, inst.eye, inst.point, s.direction));
            let miss_f32 = prim
                .solve32(&key, inst.eye, inst.point, s.direction, opts)
                .map(|(_, d32, _, _)| prim.miss(&key, inst.eye, inst.point, d32));
            Some(Attempt {
                iterations: s.iterations,
                miss_f64,
                miss_f32,
            })
        }
    }
}
