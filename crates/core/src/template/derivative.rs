use super::path::{Path, Unfolded};
use super::plane::Plane;
use super::slab::Slab;
use super::solution::Solution;
use super::stack::{Layers, Setup, layer_tan, smallest, solve_tan};
use crate::{InvalidInput, MAX_EVENTS, NoPath, SolveOptions};

/// A solved parallel chain, linearised: its answer and everything its first-order changes need.
///
/// With Snell's invariant `s = n_j sin(theta_j)` the stack equation is
/// `f = sum_j h_j tan(theta_j) - X = 0`, `tan(theta_j) = s / sqrt(n_j^2 - s^2)`. Its partial
/// derivatives are `f_s = sum_j h_j / (n_j cos^3 theta_j)`, `f_{h_j} = tan(theta_j)`, `f_X = -1`,
/// `f_{n_j} = -h_j tan(theta_j) / (n_j cos^2 theta_j)`, so that, implicitly,
/// `ds = -(sum_j tan(theta_j) dh_j - dX - sum_j h_j tan(theta_j) dn_j / (n_j cos^2 theta_j)) / f_s`.
/// The eye ray is `d = cos(theta_0) u + sin(theta_0) e` with `sin(theta_0) = s / n_0`, and the
/// virtual vertex `V = E + D d` at the distance `D = n_0 A`, `A = sum_j h_j / (n_j cos theta_j)`
/// (`= X / s`). Everything else is the chain rule through the set-up
/// (`h_0 = (q_0 - E).u`, `h_j = (q_j - q_{j-1}).u`, `h_k = (P - q_{k-1}).u`, `X e` the part of
/// `P - E` across `u`); `sin(theta_0) de = (dL - (e.dL) e) / D`, finite at `X = 0`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Linear {
    eye: Vec3,
    point: Vec3,
    set: Setup,
    /// The planes' points `q_j`.
    q: [Vec3; MAX_EVENTS],
    n: [Real; MAX_EVENTS + 1],
    tan: [Real; MAX_EVENTS + 1],
    /// `1 / (n_j cos theta_j)`, and `h_j s / (n_j cos^3 theta_j)` (the index terms' weight).
    inv: [Real; MAX_EVENTS + 1],
    index_weight: [Real; MAX_EVENTS + 1],
    /// `1 / n_j`.
    inv_n: [Real; MAX_EVENTS + 1],
    /// `sum_j h_j / (n_j cos theta_j)^3`, `1 / (f_s n_0)`, `1 / D`, `cos theta_0`.
    cubes: Real,
    inv_fs_n0: Real,
    inv_dist: Real,
    cos0: Real,
    s: Real,
    tau: Real,
    fs: Real,
    dist: Real,
    dir: Vec3,
}

/// A first-order change of the inputs of a parallel chain (all zero: [`Change::default`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Change {
    /// The eye's change.
    pub eye: Vec3,
    /// The (unfolded) point's change.
    pub point: Vec3,
    /// Each plane's reference point's change, in order from the eye.
    pub plane_points: [Vec3; MAX_EVENTS],
    /// The change of the planes' common unit normal, as oriented from the eye towards the point
    /// (its part along the normal is ignored: a unit normal turns).
    pub normal: Vec3,
    /// Each layer's index's change, `indices[0]` the eye's.
    pub indices: [Real; MAX_EVENTS + 1],
}

impl Default for Change {
    fn default() -> Self {
        Self {
            eye: Vec3::ZERO,
            point: Vec3::ZERO,
            plane_points: [Vec3::ZERO; MAX_EVENTS],
            normal: Vec3::ZERO,
            indices: [0.0; MAX_EVENTS + 1],
        }
    }
}

/// The first-order change of an answer along one [`Change`] of its inputs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tangent {
    /// The virtual vertex's change.
    pub vertex: Vec3,
    /// The unit eye ray's change (perpendicular to it).
    pub direction: Vec3,
}

/// The Jacobians of an answer with respect to the point and the eye: `vertex_by_point * dM` is
/// the virtual vertex's change for a change `dM` of the point (columns: the derivatives along
/// x, y and z).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Jacobian {
    /// `dV / dM`.
    pub vertex_by_point: Mat3,
    /// `dd / dM` (the unit eye ray).
    pub direction_by_point: Mat3,
    /// `dV / dE`.
    pub vertex_by_eye: Mat3,
    /// `dd / dE`.
    pub direction_by_eye: Mat3,
}

impl Linear {
    /// Solves the parallel chain `planes` (refracting, in order from the eye, indices as for
    /// [`super::stack::solve_stack`]) from `eye` to `point` and keeps what its derivatives need.
    ///
    /// Errors: those of [`super::stack::solve_stack`]; [`NoPath::Unreachable`] where the
    /// linearisation is not finite.
    pub fn new(
        eye: Vec3,
        planes: &[Plane],
        indices: &[Real],
        point: Vec3,
        opts: &SolveOptions,
    ) -> Result<Self, NoPath> {
        let k = planes.len().min(MAX_EVENTS);
        if k == 0 || indices.len() < k + 1 {
            return Err(InvalidInput::TooManyEvents.into());
        }
        let set = Setup::new(eye, planes, point)?;
        let (tau, _) = solve_tan(
            &Layers {
                h: &set.h[..=k],
                n: &indices[..=k],
            },
            set.x,
            opts.max_iterations,
        )?;
        Self::at_root(eye, planes, indices, point, tau)
    }

    /// [`Linear::new`] at the root `tau = tan(theta_m)` a solve already found
    /// ([`super::stack::solve_stack_from`]).
    ///
    /// Errors: those of [`Setup::new`]; [`NoPath::Unreachable`] where the linearisation is not
    /// finite.
    pub fn at_root(
        eye: Vec3,
        planes: &[Plane],
        indices: &[Real],
        point: Vec3,
        tau: Real,
    ) -> Result<Self, NoPath> {
        Self::of_setup(eye, planes, indices, point, Setup::new(eye, planes, point)?, tau)
    }

    /// [`Linear::at_root`] of a chain already measured ([`Setup::new`] of the same eye, planes
    /// and point).
    pub fn of_setup(
        eye: Vec3,
        planes: &[Plane],
        indices: &[Real],
        point: Vec3,
        set: Setup,
        tau: Real,
    ) -> Result<Self, NoPath> {
        let k = planes.len().min(MAX_EVENTS);
        if k == 0 || indices.len() < k + 1 || set.planes != k {
            return Err(InvalidInput::TooManyEvents.into());
        }
        let mut n = [1.0 as Real; MAX_EVENTS + 1];
        n[..=k].copy_from_slice(&indices[..=k]);
        let n_min = smallest(&n[..=k]);
        let mut q = [Vec3::ZERO; MAX_EVENTS];
        for (qj, p) in q.iter_mut().zip(&planes[..k]) {
            *qj = p.point;
        }
        let (mut tan, mut sec) = ([0.0 as Real; MAX_EVENTS + 1], [1.0 as Real; MAX_EVENTS + 1]);
        let (mut fs, mut a) = (0.0 as Real, 0.0 as Real);
        for j in 0..=k {
            tan[j] = layer_tan(tau, n_min, n[j]);
            sec[j] = math::sqrt(1.0 + tan[j] * tan[j]);
            a += set.h[j] * sec[j] / n[j];
            fs += set.h[j] * sec[j] * sec[j] * sec[j] / n[j];
        }
        let sin0 = tan[0] / sec[0];
        let s = n[0] * sin0;
        let (mut inv, mut index_weight, mut inv_n) = (
            [0.0 as Real; MAX_EVENTS + 1],
            [0.0 as Real; MAX_EVENTS + 1],
            [1.0 as Real; MAX_EVENTS + 1],
        );
        let mut cubes = 0.0 as Real;
        for j in 0..=k {
            inv_n[j] = 1.0 / n[j];
            inv[j] = sec[j] * inv_n[j];
            index_weight[j] = set.h[j] * sec[j] * sec[j] * sec[j] * s * inv_n[j];
            cubes += set.h[j] * inv[j] * inv[j] * inv[j];
        }
        let dist = n[0] * a;
        let dir = set.u / sec[0] + sin0 * set.e;
        if !(fs > 0.0 && dist > 0.0 && dist.is_finite() && fs.is_finite()) {
            return Err(NoPath::Unreachable);
        }
        Ok(Self {
            eye,
            point,
            set,
            q,
            n,
            tan,
            inv,
            index_weight,
            inv_n,
            cubes,
            inv_fs_n0: 1.0 / (fs * n[0]),
            inv_dist: 1.0 / dist,
            cos0: 1.0 / sec[0],
            s,
            tau,
            fs,
            dist,
            dir,
        })
    }

    /// The virtual vertex.
    pub fn virtual_vertex(&self) -> Vec3 {
        self.eye + self.dist * self.dir
    }

    /// The unit eye ray.
    pub fn direction(&self) -> Vec3 {
        self.dir
    }

    /// The answer's first-order change along `c`. A layer of zero thickness (the eye or the point
    /// on a plane, within rounding) stays zero: the derivative with that end held on its plane.
    pub fn tangent(&self, c: &Change) -> Tangent {
        let k = self.set.planes;
        let (u, h) = (self.set.u, &self.set.h);
        let du = c.normal - c.normal.dot(u) * u;
        // The layers' thicknesses and the lateral offset.
        let mut dh = [0.0 as Real; MAX_EVENTS + 1];
        for j in 0..=k {
            let (a, da) = if j == 0 {
                (self.eye, c.eye)
            } else {
                (self.q[j - 1], c.plane_points[j - 1])
            };
            let (b, db) = if j == k {
                (self.point, c.point)
            } else {
                (self.q[j], c.plane_points[j])
            };
            // A layer of zero thickness (the eye or the point on a plane) stays on it.
            dh[j] = if h[j] > 0.0 {
                (db - da).dot(u) + (b - a).dot(du)
            } else {
                0.0
            };
        }
        let rel = self.point - self.eye;
        let drel = c.point - c.eye;
        let dl = drel - drel.dot(u) * u - rel.dot(du) * u - rel.dot(u) * du;
        // Snell's invariant, implicitly, relative to the eye's index: `n_0 d(sin theta_0) =
        // ds - s dn_0 / n_0`, whose index terms `f_{n_j} dn_j - (s / n_0) dn_0 f_s` are, layer by
        // layer, `h_j s (dn_j / n_j - dn_0 / n_0) / (n_j cos^3 theta_j)`: zero without
        // cancellation for a layer whose index moves with the eye's (near grazing each term is
        // huge, their difference the answer).
        let rel0 = c.indices[0] / self.n[0];
        let (mut fh, mut fn_, mut da) = (0.0 as Real, 0.0 as Real, 0.0 as Real);
        for j in 0..=k {
            fh += self.tan[j] * dh[j];
            fn_ += self.index_weight[j] * (c.indices[j] * self.inv_n[j] - rel0);
            let inv = self.inv[j];
            da += dh[j] * inv - h[j] * self.n[j] * c.indices[j] * inv * inv * inv;
        }
        self.respond(c.eye, dl, du, fh, fn_, c.indices[0], da)
    }

    /// The change of the answer from the changes of the set-up: the eye's `de`, the lateral
    /// offset's `dl`, the normal's `du`, `fh = sum_j tan(theta_j) dh_j`, the index terms `fn` (see
    /// [`Linear::tangent`]), the eye's index `dn0`, and the explicit part of `dA`,
    /// `sum_j dh_j / (n_j cos theta_j) - h_j n_j dn_j / (n_j cos theta_j)^3`.
    #[allow(clippy::too_many_arguments)]
    fn respond(
        &self,
        de: Vec3,
        dl: Vec3,
        du: Vec3,
        fh: Real,
        fn_: Real,
        dn0: Real,
        da_explicit: Real,
    ) -> Tangent {
        let (u, e) = (self.set.u, self.set.e);
        let n0 = self.n[0];
        let dx = e.dot(dl);
        let dsin0 = (dx - fh + fn_) * self.inv_fs_n0;
        let ds = n0 * dsin0 + self.s * dn0 / n0;
        // The eye ray.
        let dcos0 = -self.tan[0] * dsin0;
        let ddir = dcos0 * u + du * self.cos0 + dsin0 * e + (dl - dx * e) * self.inv_dist;
        // The distance `D = n_0 A`: `dA` term by term where the layers meet the light at most at
        // 45 degrees, else from `d(s A) = dX` (`s A = X` on the solution), which has no
        // cancellation where the terms `h_j (s ds - n_j dn_j) / (n_j cos theta_j)^3` grow (near
        // grazing or the critical angle) and cancel.
        let a = self.dist / n0;
        let da = if self.tau <= 1.0 {
            da_explicit + self.s * ds * self.cubes
        } else {
            (dx - a * ds) / self.s
        };
        let ddist = dn0 * a + n0 * da;
        Tangent {
            vertex: de + ddist * self.dir + self.dist * ddir,
            direction: ddir,
        }
    }

    /// The answer's change for a change `de` of the eye and `dp` of the (unfolded) point, the
    /// planes staying: [`Linear::tangent`] without the planes' and indices' terms.
    pub fn moved(&self, de: Vec3, dp: Vec3) -> Tangent {
        let (k, u, h) = (self.set.planes, self.set.u, &self.set.h);
        // Only the eye's and the point's layers change (a zero one stays on its plane).
        let dh0 = if h[0] > 0.0 { -de.dot(u) } else { 0.0 };
        let dhk = if h[k] > 0.0 { dp.dot(u) } else { 0.0 };
        let drel = dp - de;
        let dl = drel - drel.dot(u) * u;
        let fh = self.tan[0] * dh0 + self.tan[k] * dhk;
        let da = dh0 * self.inv[0] + dhk * self.inv[k];
        self.respond(de, dl, Vec3::ZERO, fh, 0.0, 0.0, da)
    }

    /// `dd / dM` alone: three tangents.
    pub fn direction_by_point(&self) -> Mat3 {
        let column = |dp: Vec3| self.moved(Vec3::ZERO, dp).direction;
        Mat3::from_cols(column(Vec3::X), column(Vec3::Y), column(Vec3::Z))
    }

    /// The Jacobians with respect to the (unfolded) point and the eye.
    pub fn jacobian(&self) -> Jacobian {
        let by_point = [Vec3::X, Vec3::Y, Vec3::Z].map(|a| self.moved(Vec3::ZERO, a));
        let by_eye = [Vec3::X, Vec3::Y, Vec3::Z].map(|a| self.moved(a, Vec3::ZERO));
        Jacobian {
            vertex_by_point: Mat3::from_cols(by_point[0].vertex, by_point[1].vertex, by_point[2].vertex),
            direction_by_point: Mat3::from_cols(
                by_point[0].direction,
                by_point[1].direction,
                by_point[2].direction,
            ),
            vertex_by_eye: Mat3::from_cols(by_eye[0].vertex, by_eye[1].vertex, by_eye[2].vertex),
            direction_by_eye: Mat3::from_cols(by_eye[0].direction, by_eye[1].direction, by_eye[2].direction),
        }
    }
}

impl Path {
    /// The answer for `point` with its Jacobians with respect to the point and the eye, by implicit
    /// differentiation of the stack equation ([`Linear`]); a path with reflections is differentiated
    /// through its unfolding (the mirrored point's Jacobian is the mirrors' product).
    ///
    /// Errors: why the point has no answer ([`Path::solve`]'s status), and [`NoPath::Unsupported`]
    /// for a path whose unfolded planes are not parallel (a Fermat chain) or that has no refraction.
    pub fn jacobian(
        &self,
        eye: Vec3,
        point: Vec3,
        opts: &SolveOptions,
    ) -> Result<(Solution, Jacobian), NoPath> {
        let (sol, lin, u) = self.linearised(eye, point, opts)?;
        let mut j = lin.jacobian();
        // The unfolded point is the point mirrored in order: its Jacobian the mirrors' product.
        let mut m = Mat3::IDENTITY;
        for mirror in &u.mirrors[..u.reflections] {
            let n = mirror.plane.normal;
            let r = Mat3::IDENTITY - 2.0 * Mat3::from_cols(n.x * n, n.y * n, n.z * n);
            m = r * m;
        }
        j.vertex_by_point *= m;
        j.direction_by_point *= m;
        Ok((sol, j))
    }

    /// The answer for `point` as [`Path::solve`] gives it, the linearisation of its unfolded
    /// chain at the solve's own root and set-up, and the unfolding (whose `point` is the mirrored
    /// point the linearisation is in).
    ///
    /// Errors: as [`Path::jacobian`].
    pub fn linearised(
        &self,
        eye: Vec3,
        point: Vec3,
        opts: &SolveOptions,
    ) -> Result<(Solution, Linear, Unfolded), NoPath> {
        let u = self.unfold(point);
        if self.validate().is_err()
            || !eye.is_finite()
            || !point.is_finite()
            || u.refractions == 0
            || !u.is_parallel()
        {
            // The one-point solve says why there is no answer; a chain has no closed form here.
            self.solve(eye, point, opts).into_result()?;
            return Err(NoPath::Unsupported);
        }
        let (planes, indices) = (&u.planes[..u.refractions], &u.indices[..u.refractions + 1]);
        // The answer as `Path::solve` gives it, and its root for the linearisation.
        let solved = super::stack::solve_stack_from(eye, planes, indices, u.point, opts, None)
            .ok()
            .and_then(|r| Some((self.finish(&u, &r.route, opts).ok()?, r.tau, r.setup)));
        let Some((sol, tau, setup)) = solved else {
            return Err(self
                .solve(eye, point, opts)
                .into_result()
                .err()
                .unwrap_or(NoPath::NotConverged));
        };
        if !sol.is_finite() {
            return Err(NoPath::NotConverged);
        }
        let lin = Linear::of_setup(eye, planes, indices, u.point, setup, tau)?;
        Ok((sol, lin, u))
    }
}

/// The derivatives of a slab's transmitted answer with respect to the point, the eye and the
/// slab's parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SlabJacobian {
    /// With respect to the point and the eye.
    pub by_position: Jacobian,
    /// Moving the whole slab along its normal (`front.normal`) by a unit.
    pub by_offset: Tangent,
    /// A unit more thickness, the front face staying.
    pub by_thickness: Tangent,
    /// Turning the normal about the front face's point by a unit towards each of `tilt_axes`.
    pub by_tilt: [Tangent; 2],
    /// The two axes of `by_tilt`: an orthonormal pair across the front normal.
    pub tilt_axes: [Vec3; 2],
    /// A unit more index of the glass.
    pub by_n_glass: Tangent,
    /// A unit more index of the medium on both sides.
    pub by_n_medium: Tangent,
}

impl Slab {
    /// The virtual vertex of `point` seen through the slab ([`Slab::refraction`]) with its
    /// derivatives with respect to the point, the eye and every parameter of the slab.
    ///
    /// Errors: why the point has no answer.
    pub fn refraction_jacobian(
        &self,
        eye: Vec3,
        point: Vec3,
        opts: &SolveOptions,
    ) -> Result<(Solution, SlabJacobian), NoPath> {
        // The transmission's path is what `refraction` solves: its answer and its linearisation at
        // the solve's own root.
        let (sol, lin, _) = self.transmission_path(eye)?.linearised(eye, point, opts)?;
        let n = self.front.normal;
        // `u` runs from the eye into the slab: against the near face's outward normal.
        let sign = if lin.set.u.dot(n) >= 0.0 { 1.0 } else { -1.0 };
        let front_is_near = self.front.signed_distance(eye) >= 0.0;
        let with_points = |front: Vec3, back: Vec3, normal: Vec3| {
            let mut c = Change {
                normal: sign * normal,
                ..Change::default()
            };
            let (p0, p1) = if front_is_near {
                (front, back)
            } else {
                (back, front)
            };
            c.plane_points[0] = p0;
            c.plane_points[1] = p1;
            c
        };
        let (t1, t2) = n.any_orthonormal_pair();
        let tilt = |t: Vec3| lin.tangent(&with_points(Vec3::ZERO, -self.thickness * t, t));
        let mut glass = Change::default();
        glass.indices[1] = 1.0;
        let mut medium = Change::default();
        medium.indices[0] = 1.0;
        medium.indices[2] = 1.0;
        Ok((
            sol,
            SlabJacobian {
                by_position: lin.jacobian(),
                by_offset: lin.tangent(&with_points(n, n, Vec3::ZERO)),
                by_thickness: lin.tangent(&with_points(Vec3::ZERO, -n, Vec3::ZERO)),
                by_tilt: [tilt(t1), tilt(t2)],
                tilt_axes: [t1, t2],
                by_n_glass: lin.tangent(&glass),
                by_n_medium: lin.tangent(&medium),
            },
        ))
    }
}
