//! The f32 twin of an f64 path or primitive, in coordinates relative to an origin: as the GPU sees
//! them, with the eye at the origin, so that f32 keeps its digits for the scene near the eye.
use crate::InvalidInput;
use crate::{f32, f64};

/// The twin of a path. Each plane is anchored at the foot of the origin on it before rounding,
/// so that its offset from the origin keeps f32's digits however far its own reference point lies
/// (a thin film at 1e-3 of the eye, given by a point 0.5 away, was rounded by 8e-6 of the scene).
pub fn path(p: &f64::Path, origin: f64::Vec3) -> f32::Path {
    let mut out = f32::Path::new(p.n_eye() as f32);
    for e in p.events() {
        let foot = -e.plane.signed_distance(origin) * e.plane.normal / e.plane.normal.length_squared();
        out.push(f32::Event {
            plane: f32::Plane {
                point: foot.as_vec3(),
                normal: e.plane.normal.as_vec3(),
            },
            interaction: e.interaction,
            n_beyond: e.n_beyond as f32,
        });
    }
    out
}

/// The path an f32 twin solves, widened back to f64 (planes at `origin` plus their rounded
/// offsets): the scene as the f32 solver and the GPU see it, for judging their answers where the
/// exact scene differs from it within rounding (a path that only the rounded scene has).
pub fn widened(p: &f32::Path, origin: f64::Vec3) -> f64::Path {
    let mut out = f64::Path::new(p.n_eye() as f64);
    for e in p.events() {
        let plane = f64::Plane {
            point: e.plane.point.as_dvec3() + origin,
            normal: e.plane.normal.as_dvec3(),
        };
        out = match e.interaction {
            crate::Interaction::Refract => out.refract(plane, e.n_beyond as f64),
            crate::Interaction::Reflect => out.reflect(plane, e.n_beyond as f64),
        };
    }
    out
}

/// The twin of a box. Errors: what [`f32::Cuboid::new`] refuses (a frame orthonormal in f64 may
/// round past its check only for degenerate input).
pub fn cuboid(c: &f64::Cuboid, origin: f64::Vec3) -> Result<f32::Cuboid, InvalidInput> {
    f32::Cuboid::new(
        (c.center - origin).as_vec3(),
        c.axes.map(|a| a.as_vec3()),
        c.half.map(|h| h as f32),
        c.n_glass as f32,
        c.n_medium as f32,
    )
}

/// The twin of a cylinder.
pub fn cylinder(c: &f64::Cylinder, origin: f64::Vec3) -> Result<f32::Cylinder, InvalidInput> {
    f32::Cylinder::new(
        (c.base - origin).as_vec3(),
        c.axis.as_vec3(),
        c.height as f32,
        c.radius as f32,
        c.wall.map(|w| f32::Wall {
            thickness: w.thickness as f32,
            bottom: w.bottom as f32,
        }),
        c.n_glass as f32,
        c.n_medium as f32,
    )
}

/// The twin of a ball.
pub fn sphere(s: &f64::Sphere, origin: f64::Vec3) -> Result<f32::Sphere, InvalidInput> {
    f32::Sphere::new(
        (s.center - origin).as_vec3(),
        s.radius as f32,
        s.n_glass as f32,
        s.n_medium as f32,
    )
}

/// The twin of a polyhedron (not checked again: rounding would make tiny faces fail the checks):
/// each plane anchored at the foot of the origin on it before rounding
/// (as [`path`] does).
pub fn polyhedron(p: &f64::Polyhedron, origin: f64::Vec3) -> Result<f32::Polyhedron, InvalidInput> {
    let planes: alloc::vec::Vec<f32::Plane> = p
        .planes()
        .iter()
        .map(|pl| f32::Plane {
            point: (-pl.signed_distance(origin) * pl.normal).as_vec3(),
            normal: pl.normal.as_vec3(),
        })
        .collect();
    f32::check::indices(p.n_glass as f32, p.n_medium as f32)?;
    let (lo, hi) = p.bounds();
    Ok(f32::Polyhedron::trusted(
        &planes,
        p.n_glass as f32,
        p.n_medium as f32,
        ((lo - origin).as_vec3(), (hi - origin).as_vec3()),
        (p.center() - origin).as_vec3(),
    ))
}
