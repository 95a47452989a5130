//! Glass faces that lie in the plane of an opaque surface. Where a box's face or a cylinder's cap
//! touches a mesh's triangle in the same plane (a glass resting on a floor), which surface a ray
//! meets first is decided by rounding, in every renderer: the tracer and the GPU then disagree
//! pixel by pixel, and neither is right. The scene is drawable, so this is a warning
//! ([`Scene::coplanar_faces`]), for the loader's caller to show.
use glam::DVec3;

use crate::scene::{Primitive, Scene};

/// How close a face and a triangle must be, as a fraction of the glass's size, to count as one
/// plane: 1e-5 (a millimetre's hundredth on a glass of a metre; a 24-bit depth buffer resolves
/// less at a metre's distance).
pub const COPLANAR: f64 = 1e-5;

/// A glass face in the plane of an opaque mesh's triangles.
#[derive(Clone, Debug, PartialEq)]
pub struct Coplanar {
    /// The glass node's name.
    pub glass: String,
    /// The face (`bottom`, `top`, ...).
    pub face: String,
    /// The mesh's name.
    pub mesh: String,
    /// The largest distance of the triangles' vertices from the face's plane.
    pub distance: f64,
}

impl std::fmt::Display for Coplanar {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "glass {:?}: its {} face lies in the plane of mesh {:?} ({:.1e} apart): which surface a ray \
             meets first is decided by rounding; move one of them apart",
            self.glass, self.face, self.mesh, self.distance
        )
    }
}

/// A planar face: its plane (point, unit normal), two unit axes in it, and the half extents of the
/// rectangle that holds it along them.
struct Face {
    name: &'static str,
    center: DVec3,
    normal: DVec3,
    axes: [DVec3; 2],
    half: [f64; 2],
}

/// The planar faces of a primitive, and its size.
fn faces(p: &Primitive) -> (Vec<Face>, f64) {
    match p {
        Primitive::Cuboid(c) => {
            let faces = (0..6u8)
                .map(|f| {
                    let (axis, _) = vitreous_core::f64::cuboid::face_axis(f);
                    let plane = c.face(f);
                    let (a, b) = ((axis + 1) % 3, (axis + 2) % 3);
                    Face {
                        name: vitreous_core::f64::cuboid::FACE_NAMES[f as usize],
                        center: plane.point,
                        normal: plane.normal,
                        axes: [c.axes[a], c.axes[b]],
                        half: [c.half[a], c.half[b]],
                    }
                })
                .collect();
            (faces, 2.0 * c.half.iter().copied().fold(0.0, f64::max))
        }
        Primitive::Cylinder(c) => {
            let u = c.axis.any_orthonormal_vector();
            let v = c.axis.cross(u);
            let cap = |name, center| Face {
                name,
                center,
                normal: c.axis,
                axes: [u, v],
                half: [c.radius, c.radius],
            };
            let mut faces = vec![cap("bottom", c.base), cap("top", c.base + c.height * c.axis)];
            if let Some(w) = c.wall.filter(|w| w.bottom > 0.0) {
                faces.push(cap("floor", c.base + w.bottom * c.axis));
            }
            (faces, (2.0 * c.radius).max(c.height))
        }
        Primitive::Sphere(_) => (Vec::new(), 0.0),
    }
}

impl Scene {
    /// Every glass face that lies in the plane of some opaque triangle it overlaps (within
    /// [`COPLANAR`] of the glass's size), one entry per face and mesh.
    pub fn coplanar_faces(&self) -> Vec<Coplanar> {
        let mut out = Vec::new();
        for g in &self.glass {
            let (faces, size) = faces(&g.primitive);
            let tol = COPLANAR * size;
            for face in &faces {
                for m in &self.meshes {
                    let mut worst: Option<f64> = None;
                    for t in &m.indices {
                        let Some(p) = t
                            .map(|i| m.positions.get(i as usize).copied())
                            .into_iter()
                            .collect::<Option<Vec<_>>>()
                        else {
                            continue;
                        };
                        let d = p
                            .iter()
                            .map(|q| (*q - face.center).dot(face.normal).abs())
                            .fold(0.0, f64::max);
                        if !(d <= tol) {
                            continue;
                        }
                        // The triangle's bounds in the face's plane overlap the face's rectangle.
                        let overlaps = (0..2).all(|k| {
                            let s: Vec<f64> =
                                p.iter().map(|q| (*q - face.center).dot(face.axes[k])).collect();
                            let (lo, hi) = s
                                .iter()
                                .fold((f64::MAX, f64::MIN), |(l, h), x| (l.min(*x), h.max(*x)));
                            lo < face.half[k] && hi > -face.half[k]
                        });
                        if overlaps {
                            worst = Some(worst.map_or(d, |w: f64| w.max(d)));
                        }
                    }
                    if let Some(distance) = worst {
                        out.push(Coplanar {
                            glass: g.name.clone(),
                            face: face.name.to_string(),
                            mesh: m.name.clone(),
                            distance,
                        });
                    }
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::assets;

    #[test]
    fn a_box_resting_on_the_floor_is_found_and_the_built_in_scenes_have_none() {
        for (name, _) in assets::SCENES {
            let s = assets::builtin(name).unwrap();
            assert!(s.coplanar_faces().is_empty(), "{name}: {:?}", s.coplanar_faces());
        }
        // display-case's cube set down onto its floor (the asset lifts it 2 mm).
        let mut s = assets::builtin("display-case").unwrap();
        let Primitive::Cuboid(c) = &mut s.glass[0].primitive else {
            panic!("display-case's glass is a box");
        };
        let floor = s
            .meshes
            .iter()
            .flat_map(|m| &m.positions)
            .map(|p| p.y)
            .fold(f64::MAX, f64::min);
        c.center.y = floor + c.half[1];
        let found = s.coplanar_faces();
        assert_eq!(found.len(), 1, "{found:?}");
        assert_eq!(found[0].face, "bottom");
        assert!(
            found[0].to_string().contains("decided by rounding"),
            "{}",
            found[0]
        );
        // A millimetre above, nothing.
        let Primitive::Cuboid(c) = &mut s.glass[0].primitive else {
            unreachable!()
        };
        c.center.y += 1e-3;
        assert!(s.coplanar_faces().is_empty());
    }
}
