//! The primitives' surface hits against the independent oracle (`vitreous-oracle`: parry3d's ray
//! casts refined on each face's own equation). Along random lines through boxes, cylinders (solid,
//! tubes open at both ends, drinking glasses) and balls, the core's `first_hit`, stepped from hit
//! to hit, must meet the same surfaces in the same order, at the same distances and with the same
//! normals as the oracle's crossings of the line. This is the check that `follow`, the solvers'
//! polish and the reference tracer all rest on.
use proptest::prelude::*;
use vitreous_core::f64::cylinder::Walls;
use vitreous_core::f64::glass::Glass;
use vitreous_core::f64::{Cuboid, Cylinder, Sphere, Vec3, Wall};
use vitreous_oracle::{Oracle, walls};

mod common;

/// Distances agree to this, relative to the glass's size plus the distance: ten times the worst
/// measured on 2026-12-16 over 10^5 lines of each kind (2.3e-14, `PROPTEST_CASES=100000`).
const T_TOL: f64 = 2.5e-13;
/// Normals agree to this: ten times the worst measured then (3.8e-13, a cylinder's wall).
const N_TOL: f64 = 4e-12;

/// The core's hits along `eye + t dir`, `t > 0`, stepped from hit to hit: `(t, surface, normal)`.
fn core_hits(g: &dyn Glass, eye: Vec3, dir: Vec3) -> Vec<(f64, u8, Vec3)> {
    let mut out = Vec::new();
    let (mut o, mut from, mut t0) = (eye, None, 0.0);
    while out.len() < 12 {
        let Some(h) = g.first_hit(o, dir, from) else { break };
        t0 += h.t;
        o = eye + t0 * dir;
        from = Some(h.surface);
        out.push((t0, h.surface, h.normal));
    }
    out
}

/// Compares the core's hits with the oracle's crossings; returns the worst distance and normal
/// deviations.
fn compare(
    core: &dyn Glass,
    oracle: &vitreous_oracle::Glass,
    eye: Vec3,
    dir: Vec3,
) -> Result<(f64, f64), TestCaseError> {
    let dir = dir.normalize();
    let ours = core_hits(core, eye, dir);
    let theirs: Vec<_> = oracle
        .crossings(eye, dir)
        .into_iter()
        .filter(|c| c.t > 0.0)
        .collect();
    let surfaces = |v: &[(f64, u8, Vec3)]| v.iter().map(|h| h.1).collect::<Vec<_>>();
    prop_assert_eq!(
        surfaces(&ours),
        theirs.iter().map(|c| c.surface).collect::<Vec<_>>(),
        "eye {:?} dir {:?}: the core meets {:?}, the oracle {:?}",
        eye,
        dir,
        ours,
        theirs
    );
    let scale = oracle.scale();
    let (mut dt, mut dn) = (0.0f64, 0.0f64);
    for (a, b) in ours.iter().zip(&theirs) {
        dt = dt.max((a.0 - b.t).abs() / (scale + b.t));
        dn = dn.max((a.2 - b.normal).length());
    }
    prop_assert!(
        dt <= T_TOL && dn <= N_TOL,
        "eye {eye:?} dir {dir:?}: distance {dt:e}, normal {dn:e}"
    );
    Ok((dt, dn))
}

fn unit(a: f64, b: f64) -> Vec3 {
    Vec3::new(a.sin() * b.cos(), a.sin() * b.sin(), a.cos())
}

/// Runs `check` (which returns the distance and normal deviations) on the cases of `strategy`.
fn run<S: Strategy>(name: &str, strategy: S, check: impl Fn(S::Value) -> Result<(f64, f64), TestCaseError>) {
    let t = common::run(name, common::cases(3000), strategy, |v, t| {
        let (dt, dn) = check(v)?;
        t.worst("distance", dt);
        t.worst("normal", dn);
        Ok(())
    });
    assert_eq!(
        t.get("cases"),
        common::cases(3000) as usize,
        "{name}: every case checks a line"
    );
}

#[test]
fn box_hits_agree_with_the_oracle() {
    let dims = (0.1f64..3.0, 0.1f64..3.0, 0.1f64..3.0, 0.0f64..3.1, 0.0f64..6.2);
    let eye = (0.0f64..3.1, 0.0f64..6.2, 1.05f64..10.0);
    let target = (-1.2f64..1.2, -1.2f64..1.2, -1.2f64..1.2);
    run(
        "box",
        (dims, eye, target),
        |((hx, hy, hz, ra, rb), (ea, eb, er), (tx, ty, tz))| {
            let a0 = unit(ra, rb);
            let (a1, a2) = a0.any_orthonormal_pair();
            let c = Cuboid::new(Vec3::new(0.3, -0.1, 0.2), [a0, a1, a2], [hx, hy, hz], 1.5, 1.0).unwrap();
            let r = Vec3::new(hx, hy, hz).length();
            let eye = c.center + er * r * unit(ea, eb);
            let target = c.center + tx * hx * a0 + ty * hy * a1 + tz * hz * a2;
            compare(&c, &c.oracle(), eye, target - eye)
        },
    );
}

#[test]
fn cylinder_hits_agree_with_the_oracle() {
    let dims = (
        0.2f64..3.0,
        0.2f64..6.0,
        0u8..3,
        0.05f64..0.6,
        0.05f64..0.5,
        0.0f64..3.1,
        0.0f64..6.2,
    );
    let eye = (0.0f64..3.1, 0.0f64..6.2, 1.05f64..10.0);
    let target = (-1.2f64..1.2, -1.2f64..1.2, -0.2f64..1.2);
    run(
        "cylinder",
        (dims, eye, target),
        |((r, h, kind, wall, bottom, aa, ab), (ea, eb, er), (tx, ty, tz))| {
            let axis = unit(aa, ab);
            // Solid, a tube open at both ends, a drinking glass.
            let wall = match kind {
                0 => None,
                1 => Some(Wall {
                    thickness: wall * r,
                    bottom: 0.0,
                }),
                _ => Some(Wall {
                    thickness: wall * r,
                    bottom: bottom * h,
                }),
            };
            let c = Cylinder::new(Vec3::new(0.2, 0.1, -0.3), axis, h, r, wall, 1.5, 1.0).unwrap();
            let (u, v) = axis.any_orthonormal_pair();
            let mid = c.base + 0.5 * h * axis;
            // Outside the bounding sphere: never in the glass or the cup.
            let eye = mid + er * r.hypot(0.5 * h) * unit(ea, eb);
            let target = c.base + tz * h * axis + tx * r * u + ty * r * v;
            compare(&c, &c.oracle(), eye, target - eye)
        },
    );
}

#[test]
fn hits_from_inside_a_cup_or_a_bore_agree_with_the_oracle() {
    // Lines from a point inside the cavity, in any direction: they meet the inner wall or the
    // floor from the cavity's side, or leave through the open end(s).
    let dims = (
        0.2f64..3.0,
        0.2f64..6.0,
        0.05f64..0.6,
        prop_oneof![Just(0.0f64), 0.05f64..0.5],
        0.0f64..3.1,
        0.0f64..6.2,
    );
    let start = (
        -0.7f64..0.7,
        -0.7f64..0.7,
        0.01f64..0.99,
        0.0f64..3.1,
        0.0f64..6.2,
    );
    run(
        "cavity",
        (dims, start),
        |((r, h, wall, bottom, aa, ab), (sx, sy, sz, da, db))| {
            let axis = unit(aa, ab);
            let c = Cylinder::new(
                Vec3::new(0.2, 0.1, -0.3),
                axis,
                h,
                r,
                Some(Wall {
                    thickness: wall * r,
                    bottom: bottom * h,
                }),
                1.5,
                1.0,
            )
            .unwrap();
            let (u, v) = axis.any_orthonormal_pair();
            let ri = c.inner_radius();
            let b = bottom * h;
            let start = c.base + (b + sz * (h - b)) * axis + (sx * u + sy * v) * ri;
            compare(&c, &c.oracle(), start, unit(da, db))
        },
    );
}

#[test]
fn wall_hits_agree_with_the_oracle() {
    // The infinite walls of the wall solver's model.
    let dims = (
        0.2f64..3.0,
        prop_oneof![Just(0.0f64), 0.05f64..0.6],
        0.0f64..3.1,
        0.0f64..6.2,
    );
    let eye = (0.3f64..2.8, 0.0f64..6.2, 1.05f64..10.0);
    let target = (-1.2f64..1.2, -1.2f64..1.2, -3.0f64..3.0);
    run(
        "walls",
        (dims, eye, target),
        |((r, wall, aa, ab), (ea, eb, er), (tx, ty, tz))| {
            let axis = unit(aa, ab);
            let w = (wall > 0.0).then_some(Wall {
                thickness: wall * r,
                bottom: 0.0,
            });
            let c = Cylinder::new(Vec3::new(0.2, 0.1, -0.3), axis, 1.0, r, w, 1.5, 1.0).unwrap();
            let (u, v) = axis.any_orthonormal_pair();
            let side = u * eb.cos() + v * eb.sin();
            let eye = c.base + axis * (er * r * ea.cos()) + side * (r * (1.0 + er * ea.sin()));
            let target = c.base + tz * r * axis + tx * r * u + ty * r * v;
            compare(&Walls(&c), &walls(&c), eye, target - eye)
        },
    );
}

#[test]
fn ball_hits_agree_with_the_oracle() {
    let eye = (0.05f64..5.0, 0.0f64..3.1, 0.0f64..6.2, 1.01f64..20.0);
    let target = (-1.2f64..1.2, -1.2f64..1.2, -1.2f64..1.2);
    run("ball", (eye, target), |((r, ea, eb, er), (tx, ty, tz))| {
        let b = Sphere::new(Vec3::new(-0.3, 0.2, 0.5), r, 1.5, 1.0).unwrap();
        let eye = b.center + er * r * unit(ea, eb);
        let target = b.center + r * Vec3::new(tx, ty, tz);
        compare(&b, &b.oracle(), eye, target - eye)
    });
}

/// The ray of the tube bug: from above a tube and beside it, over the rim and down its bore. It
/// meets the inner wall from the bore's side, then the outer wall; the core once found neither
/// (the inner wall's near crossing lies above the rim, its far one was never tried, and the outer
/// wall's crossings lie above the rim and inside the glass), so the tracer drew the bore as if no
/// glass were there.
#[test]
fn a_ray_over_the_rim_down_a_tube_meets_its_inner_wall() {
    let tube = Cylinder::new(
        Vec3::ZERO,
        Vec3::Z,
        2.0,
        1.0,
        Some(Wall {
            thickness: 0.2,
            bottom: 0.0,
        }),
        1.5,
        1.0,
    )
    .unwrap();
    let eye = Vec3::new(-1.5, 0.0, 4.0);
    // Down to the inner wall at x = 0.8, z = 1.
    let dir = Vec3::new(0.8, 0.0, 1.0) - eye;
    let hits = core_hits(&tube, eye, dir.normalize());
    assert_eq!(hits.iter().map(|h| h.1).collect::<Vec<_>>(), [1, 0], "{hits:?}");
    let g = tube.oracle();
    compare(&tube, &g, eye, dir).unwrap();
}
