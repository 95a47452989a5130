//! Opaque triangle meshes, ray cast by parry's own BVH (not the tracer's obvhs), in f64.

use glam::DVec3;
use parry3d_f64::math::{Point, Vector};
use parry3d_f64::query::{Ray, RayCast};
use parry3d_f64::shape::{FeatureId, TriMesh};

/// Where a ray meets a mesh.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshHit {
    /// The ray parameter (unit direction).
    pub t: f64,
    /// The mesh, in the order given to [`Meshes::new`].
    pub mesh: usize,
    /// The triangle within it.
    pub triangle: usize,
    /// The barycentric weights of the triangle's three corners at the hit.
    pub barycentric: [f64; 3],
}

/// A set of triangle meshes.
pub struct Meshes {
    meshes: Vec<Option<TriMesh>>,
}

impl Meshes {
    /// Meshes from their positions and triangles. An empty mesh is kept (and never hit).
    pub fn new<'a>(meshes: impl IntoIterator<Item = (&'a [DVec3], &'a [[u32; 3]])>) -> Self {
        let meshes = meshes
            .into_iter()
            .map(|(positions, triangles)| {
                let v: Vec<Point<f64>> = positions.iter().map(|p| Point::new(p.x, p.y, p.z)).collect();
                TriMesh::new(v, triangles.to_vec()).ok()
            })
            .collect();
        Self { meshes }
    }

    /// The nearest hit of `o + t d` (`d` normalised here) with `t_min < t < t_max`.
    pub fn hit(&self, o: DVec3, d: DVec3, t_min: f64, t_max: f64) -> Option<MeshHit> {
        let d = d.normalize();
        let start = o + t_min * d;
        let ray = Ray::new(Point::new(start.x, start.y, start.z), Vector::new(d.x, d.y, d.z));
        let mut best: Option<MeshHit> = None;
        for (k, m) in self.meshes.iter().enumerate() {
            let Some(m) = m else { continue };
            let limit = best.map_or(t_max, |b| b.t) - t_min;
            let Some(h) = m.cast_local_ray_and_get_normal(&ray, limit, false) else {
                continue;
            };
            let FeatureId::Face(f) = h.feature else { continue };
            let tri = f as usize % m.indices().len();
            let idx = m.indices()[tri];
            let corner = |i: usize| {
                let p = m.vertices()[idx[i] as usize];
                DVec3::new(p.x, p.y, p.z)
            };
            let t = t_min + h.time_of_impact;
            let barycentric = barycentric(corner(0), corner(1), corner(2), o + t * d);
            best = Some(MeshHit {
                t,
                mesh: k,
                triangle: tri,
                barycentric,
            });
        }
        best
    }
}

/// The barycentric weights of `p` in the triangle `a b c`, from the areas of the sub-triangles
/// (Cramer's rule on the triangle's edge vectors).
fn barycentric(a: DVec3, b: DVec3, c: DVec3, p: DVec3) -> [f64; 3] {
    let n = (b - a).cross(c - a);
    let area = n.length_squared();
    if area == 0.0 {
        return [1.0, 0.0, 0.0];
    }
    let wa = (c - b).cross(p - b).dot(n) / area;
    let wb = (a - c).cross(p - c).dot(n) / area;
    [wa, wb, 1.0 - wa - wb]
}
