//! A glTF mesh whose material is transmissive becomes a cuboid when it is a box: its faces lie in
//! three pairs of parallel planes, at right angles, and every vertex is a corner of the box they
//! bound. Any other closed convex mesh becomes a polyhedron
//! ([`vitreous_core::f64::Polyhedron::from_mesh`]).
use glam::DVec3;

/// A box fitted to a mesh: its centre, its unit axes (orthogonal) and its half extents.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FittedBox {
    /// The centre.
    pub center: DVec3,
    /// The axes, unit and orthogonal to 1e-6.
    pub axes: [DVec3; 3],
    /// The half extents along them, `> 0`.
    pub half: [f64; 3],
}

/// How far the mesh may be from a box: the cosine of the angle between normals of one plane
/// (the positions are f32: their normals agree to about 1e-6 rad), and the distance of a vertex
/// from a face's plane, as a fraction of the box's size.
const SAME_DIRECTION: f64 = 1.0 - 1e-9;
const ORTHOGONAL: f64 = 1e-6;
const ON_FACE: f64 = 1e-6;

/// The box whose surface the triangles are (world positions), or why they are not one.
pub fn fit_box(positions: &[DVec3], triangles: &[[u32; 3]]) -> Result<FittedBox, String> {
    let size = positions
        .iter()
        .fold(0.0f64, |m, p| m.max((*p - positions[0]).length()));
    if !(size > 0.0) || triangles.is_empty() {
        return Err("it has no area".into());
    }
    // The planes' directions: one per distinct triangle normal, up to the angle allowed.
    let mut normals: Vec<DVec3> = Vec::new();
    for t in triangles {
        let [a, b, c] = t.map(|i| positions[i as usize]);
        let n = (b - a).cross(c - a);
        if n.length() <= 1e-12 * size * size {
            continue;
        }
        let n = n.normalize();
        if !normals.iter().any(|m| m.dot(n) > SAME_DIRECTION) {
            normals.push(n);
            if normals.len() > 6 {
                return Err("its faces lie in more than six planes".into());
            }
        }
    }
    if normals.len() != 6 {
        return Err(format!(
            "its faces lie in {} directions, not a box's six",
            normals.len()
        ));
    }
    // Three axes, each with its opposite face, at right angles.
    let mut axes: Vec<DVec3> = Vec::new();
    for &n in &normals {
        if axes.iter().any(|a| a.dot(n).abs() > SAME_DIRECTION) {
            continue;
        }
        if !normals.iter().any(|m| m.dot(n) < -SAME_DIRECTION) {
            return Err("a face has no parallel face opposite it".into());
        }
        axes.push(n);
    }
    if axes.len() != 3 {
        return Err("its faces are not three pairs of parallel planes".into());
    }
    for i in 0..3 {
        if axes[i].dot(axes[(i + 1) % 3]).abs() > ORTHOGONAL {
            return Err("its faces do not meet at right angles".into());
        }
    }
    let axes = [axes[0], axes[1], axes[2]];
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in positions {
        for i in 0..3 {
            let x = p.dot(axes[i]);
            lo[i] = lo[i].min(x);
            hi[i] = hi[i].max(x);
        }
    }
    // Every vertex a corner: on one of the two planes of every axis.
    let tol = ON_FACE * size;
    for p in positions {
        for i in 0..3 {
            let x = p.dot(axes[i]);
            if (x - lo[i]).abs() > tol && (x - hi[i]).abs() > tol {
                return Err(format!(
                    "a vertex, {p}, is not a corner of the box its faces bound"
                ));
            }
        }
    }
    let half = [0, 1, 2].map(|i| 0.5 * (hi[i] - lo[i]));
    if half.iter().any(|&h| !(h > 0.0)) {
        return Err("it is flat".into());
    }
    let center = (0..3).fold(DVec3::ZERO, |c, i| c + 0.5 * (lo[i] + hi[i]) * axes[i]);
    Ok(FittedBox { center, axes, half })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cube_mesh(center: DVec3, axes: [DVec3; 3], half: [f64; 3]) -> (Vec<DVec3>, Vec<[u32; 3]>) {
        let pos = (0..8)
            .map(|k| {
                let s = |b: usize| if k >> b & 1 == 0 { -1.0 } else { 1.0 };
                // Through f32, as a file stores them.
                let p =
                    center + s(0) * half[0] * axes[0] + s(1) * half[1] * axes[1] + s(2) * half[2] * axes[2];
                p.as_vec3().as_dvec3()
            })
            .collect();
        let idx = [
            0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4, 2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3,
            5, 3, 7, 5,
        ];
        (pos, idx.chunks(3).map(|c| [c[0], c[1], c[2]]).collect())
    }

    /// A rotated, stretched box is found with its centre, axes and half extents; a box with one
    /// corner moved, a wedge, a flat quad and a cube missing nothing but with a sheared face are not.
    #[test]
    fn boxes_are_found_and_other_shapes_are_not() {
        let q = glam::DQuat::from_euler(glam::EulerRot::XYZ, 0.3, 1.1, -0.4);
        let axes = [q * DVec3::X, q * DVec3::Y, q * DVec3::Z];
        let (center, half) = (DVec3::new(1.0, 2.0, -3.0), [0.5, 1.25, 2.0]);
        let (pos, tris) = cube_mesh(center, axes, half);
        let b = fit_box(&pos, &tris).unwrap();
        assert!((b.center - center).length() < 1e-6, "{b:?}");
        for i in 0..3 {
            // Some axis of the fit is this one (either sign), with this half extent.
            let j = (0..3)
                .find(|&j| b.axes[j].dot(axes[i]).abs() > 1.0 - 1e-9)
                .expect("the axis");
            assert!((b.half[j] - half[i]).abs() < 1e-6, "{b:?}");
        }
        let mut moved = pos.clone();
        moved[7] += 0.1 * axes[0];
        assert!(fit_box(&moved, &tris).is_err(), "a corner moved");
        let mut sheared = pos.clone();
        for p in sheared.iter_mut().filter(|p| (**p - center).dot(axes[2]) > 0.0) {
            *p += 0.2 * axes[0];
        }
        assert!(fit_box(&sheared, &tris).is_err(), "a sheared box");
        let wedge = vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z];
        let wedge_t = vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
        assert!(fit_box(&wedge, &wedge_t).is_err(), "a tetrahedron");
        let quad = vec![DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y];
        assert!(fit_box(&quad, &[[0, 1, 2], [0, 2, 3]]).is_err(), "a flat quad");
    }
}
