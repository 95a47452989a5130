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

/// A planar face: its plane (point, unit normal), two unit axes in it, and its outline in them.
struct Face {
    name: String,
    center: DVec3,
    normal: DVec3,
    axes: [DVec3; 2],
    outline: Outline,
}

/// A face's outline in its plane, centred on its point.
enum Outline {
    /// A rectangle of these half extents along the axes.
    Rectangle([f64; 2]),
    /// A convex polygon: its corners in order.
    Polygon(Vec<[f64; 2]>),
    /// A disc of this radius.
    Disc(f64),
}

/// Whether a triangle in a face's plane (its vertices in the face's coordinates) overlaps the
/// outline by more than `tol`: separating axes for a rectangle or a convex polygon (its edges'
/// normals and the triangle's), the distance from the centre to the triangle for a disc.
fn overlaps(outline: &Outline, t: [[f64; 2]; 3], tol: f64) -> bool {
    let sub = |a: [f64; 2], b: [f64; 2]| [a[0] - b[0], a[1] - b[1]];
    let dot = |a: [f64; 2], b: [f64; 2]| a[0] * b[0] + a[1] * b[1];
    let edge_normals = |pts: &[[f64; 2]]| -> Vec<[f64; 2]> {
        (0..pts.len())
            .map(|k| {
                let e = sub(pts[(k + 1) % pts.len()], pts[k]);
                [-e[1], e[0]]
            })
            .collect()
    };
    let rectangle;
    let corners: &[[f64; 2]] = match outline {
        Outline::Rectangle(h) => {
            rectangle = [[h[0], h[1]], [-h[0], h[1]], [-h[0], -h[1]], [h[0], -h[1]]];
            &rectangle
        }
        Outline::Polygon(p) => p,
        Outline::Disc(_) => &[],
    };
    match *outline {
        Outline::Rectangle(_) | Outline::Polygon(_) => {
            let mut axes = edge_normals(corners);
            axes.extend(edge_normals(&t));
            axes.iter().all(|&a| {
                let len = dot(a, a).sqrt();
                if !(len > 0.0) {
                    return true;
                }
                let span = |pts: &[[f64; 2]]| {
                    pts.iter()
                        .map(|p| dot(*p, a) / len)
                        .fold((f64::MAX, f64::MIN), |(lo, hi), x| (lo.min(x), hi.max(x)))
                };
                let (a0, a1) = span(corners);
                let (b0, b1) = span(&t);
                a1.min(b1) - a0.max(b0) > tol
            })
        }
        Outline::Disc(r) => {
            // The triangle's nearest point to the centre (the origin).
            let inside = (0..3).all(|k| {
                let e = sub(t[(k + 1) % 3], t[k]);
                let c = e[0] * -t[k][1] - e[1] * -t[k][0];
                let area = {
                    let f = sub(t[(k + 2) % 3], t[k]);
                    e[0] * f[1] - e[1] * f[0]
                };
                c * area >= 0.0
            });
            let near = (0..3)
                .map(|k| {
                    let (a, b) = (t[k], t[(k + 1) % 3]);
                    let e = sub(b, a);
                    let l = dot(e, e);
                    let s = if l > 0.0 {
                        (-dot(a, e) / l).clamp(0.0, 1.0)
                    } else {
                        0.0
                    };
                    let q = [a[0] + s * e[0], a[1] + s * e[1]];
                    dot(q, q).sqrt()
                })
                .fold(f64::MAX, f64::min);
            inside || near < r - tol
        }
    }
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
                        name: vitreous_core::f64::cuboid::FACE_NAMES[f as usize].to_string(),
                        center: plane.point,
                        normal: plane.normal,
                        axes: [c.axes[a], c.axes[b]],
                        outline: Outline::Rectangle([c.half[a], c.half[b]]),
                    }
                })
                .collect();
            (faces, 2.0 * c.half.iter().copied().fold(0.0, f64::max))
        }
        Primitive::Cylinder(c) => {
            let u = c.axis.any_orthonormal_vector();
            let v = c.axis.cross(u);
            let cap = |name: &str, center, radius| Face {
                name: name.to_string(),
                center,
                normal: c.axis,
                axes: [u, v],
                outline: Outline::Disc(radius),
            };
            // A hollow cylinder's top is its rim, a ring: tested as the full disc (a surface in
            // the rim's plane inside the cup is reported too).
            let mut faces = vec![
                cap("bottom", c.base, c.radius),
                cap("top", c.base + c.height * c.axis, c.radius),
            ];
            if let Some(w) = c.wall.filter(|w| w.bottom > 0.0) {
                faces.push(cap("floor", c.base + w.bottom * c.axis, c.radius - w.thickness));
            }
            (faces, (2.0 * c.radius).max(c.height))
        }
        Primitive::Sphere(_) => (Vec::new(), 0.0),
        Primitive::Polyhedron(p) => {
            let faces = p
                .face_polygons()
                .into_iter()
                .enumerate()
                .map(|(f, corners)| {
                    let plane = p.face(f as u8);
                    let center = corners.iter().sum::<DVec3>() / corners.len().max(1) as f64;
                    let (u, v) = plane.normal.any_orthonormal_pair();
                    Face {
                        name: vitreous_core::f64::polyhedron::FACE_NAMES[f].to_string(),
                        center,
                        normal: plane.normal,
                        axes: [u, v],
                        outline: Outline::Polygon(
                            corners
                                .iter()
                                .map(|c| [(*c - center).dot(u), (*c - center).dot(v)])
                                .collect(),
                        ),
                    }
                })
                .collect();
            let (lo, hi) = p.bounds();
            (faces, (hi - lo).max_element())
        }
    }
}

/// A triangle's vertices (`None` where an index is past the positions).
fn vertices(m: &crate::scene::Mesh, t: &[u32; 3]) -> Option<[DVec3; 3]> {
    Some([
        *m.positions.get(t[0] as usize)?,
        *m.positions.get(t[1] as usize)?,
        *m.positions.get(t[2] as usize)?,
    ])
}

impl Scene {
    /// Every glass face that lies in the plane of some opaque triangle it overlaps by more than
    /// [`COPLANAR`] of the glass's size (a triangle that only touches its edge is not counted),
    /// one entry per face and mesh.
    pub fn coplanar_faces(&self) -> Vec<Coplanar> {
        let mut out = Vec::new();
        for g in &self.glass {
            let (faces, size) = faces(&g.primitive);
            let tol = COPLANAR * size;
            for face in &faces {
                for m in &self.meshes {
                    let mut worst: Option<f64> = None;
                    for t in &m.indices {
                        let Some(p) = vertices(m, t) else {
                            continue;
                        };
                        let d = p
                            .iter()
                            .map(|q| (*q - face.center).dot(face.normal).abs())
                            .fold(0.0, f64::max);
                        if !(d <= tol) {
                            continue;
                        }
                        let flat = p.map(|q| {
                            let r = q - face.center;
                            [r.dot(face.axes[0]), r.dot(face.axes[1])]
                        });
                        if overlaps(&face.outline, flat, tol) {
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
    fn overlap_is_of_areas_not_of_bounds() {
        let square = Outline::Rectangle([0.5, 0.5]);
        // Its bounds overlap the square's corner; the triangle does not (x + y >= 1.1).
        assert!(!overlaps(&square, [[0.9, 0.2], [0.2, 0.9], [0.9, 0.9]], 1e-9));
        assert!(overlaps(&square, [[0.4, 0.4], [2.0, 0.4], [0.4, 2.0]], 1e-9));
        // Touching an edge only, or covering the whole face.
        assert!(!overlaps(&square, [[0.5, -1.0], [2.0, 0.0], [0.5, 1.0]], 1e-9));
        assert!(overlaps(&square, [[-9.0, -9.0], [9.0, -9.0], [0.0, 9.0]], 1e-9));
        let disc = Outline::Disc(1.0);
        // A table's triangle around a round hole: in the square's corner, outside the disc.
        assert!(!overlaps(&disc, [[0.9, 0.9], [3.0, 0.9], [0.9, 3.0]], 1e-9));
        assert!(overlaps(&disc, [[0.5, 0.5], [3.0, 0.5], [0.5, 3.0]], 1e-9));
        assert!(overlaps(&disc, [[-5.0, -5.0], [5.0, -5.0], [0.0, 5.0]], 1e-9));
    }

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
