//! The meshes a saved glTF shows its glass with in other viewers: closed surfaces wound outward
//! (counter-clockwise seen from outside, glTF's front faces), with normals: flat on planar
//! faces, smooth on curved walls (each vertex's normal the surface's there). In the glass node's
//! frame: a box about its centre; a cylinder from its base at the origin up +Y; a ball about its
//! centre. vitreous itself draws the glass from `extras.vitreous`, not from these meshes.
use glam::DVec3;

/// A triangle mesh: positions, a unit normal per position, and triangles (three indices each).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DisplayMesh {
    /// Positions.
    pub positions: Vec<[f32; 3]>,
    /// Unit normals, one per position, pointing out of the glass.
    pub normals: Vec<[f32; 3]>,
    /// Triangles, wound counter-clockwise seen from outside.
    pub indices: Vec<u32>,
}

/// Segments around a cylinder or a ball's rings.
const SEGMENTS: u32 = 48;
/// Rings of a ball, pole to pole.
const RINGS: u32 = 24;

impl DisplayMesh {
    fn vertex(&mut self, p: DVec3, n: DVec3) -> u32 {
        self.positions.push(p.as_vec3().to_array());
        self.normals.push(n.normalize().as_vec3().to_array());
        self.positions.len() as u32 - 1
    }

    /// A convex polyhedron from its faces' corners (each face's in order counter-clockwise seen
    /// from outside, [`vitreous_core::f64::Polyhedron::face_polygons`]): a fan per face, its
    /// vertices its own with the face's normal.
    pub fn polygons(faces: &[Vec<DVec3>], normals: &[DVec3]) -> Self {
        let mut m = Self::default();
        for (corners, n) in faces.iter().zip(normals) {
            let k: Vec<u32> = corners.iter().map(|c| m.vertex(*c, *n)).collect();
            for i in 1..k.len().saturating_sub(1) {
                m.indices.extend([k[0], k[i], k[i + 1]]);
            }
        }
        m
    }

    /// A box of half extents `h` about the origin: four vertices a face, its normal flat.
    pub fn cuboid(h: [f64; 3]) -> Self {
        let mut m = Self::default();
        let e = [DVec3::X, DVec3::Y, DVec3::Z];
        for i in 0..3 {
            // u x v = e_i: counter-clockwise about the outward normal.
            let (u, v) = (e[(i + 1) % 3], e[(i + 2) % 3]);
            let (hu, hv) = (h[(i + 1) % 3], h[(i + 2) % 3]);
            for s in [1.0, -1.0] {
                let n = s * e[i];
                let c = n * h[i];
                let corners = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)];
                let k: Vec<u32> = corners
                    .iter()
                    .map(|&(a, b)| m.vertex(c + a * hu * u + b * hv * v, n))
                    .collect();
                let quad = if s > 0.0 {
                    [0, 1, 2, 0, 2, 3]
                } else {
                    [0, 2, 1, 0, 3, 2]
                };
                m.indices.extend(quad.iter().map(|&q| k[q]));
            }
        }
        m
    }

    /// The wall of radius `r` from `y0` to `y1`, its normals radial: outward (`out`) or toward
    /// the axis (an inner wall, whose outside is the hole).
    fn wall(&mut self, r: f64, y0: f64, y1: f64, out: bool) {
        let base = self.positions.len() as u32;
        for k in 0..SEGMENTS {
            let a = k as f64 / SEGMENTS as f64 * std::f64::consts::TAU;
            let radial = DVec3::new(a.cos(), 0.0, a.sin());
            let n = if out { radial } else { -radial };
            self.vertex(r * radial + y0 * DVec3::Y, n);
            self.vertex(r * radial + y1 * DVec3::Y, n);
        }
        for k in 0..SEGMENTS {
            let (b0, t0) = (base + 2 * k, base + 2 * k + 1);
            let (b1, t1) = (
                base + 2 * ((k + 1) % SEGMENTS),
                base + 2 * ((k + 1) % SEGMENTS) + 1,
            );
            if out {
                self.indices.extend([b0, t0, b1, b1, t0, t1]);
            } else {
                self.indices.extend([b0, b1, t0, b1, t1, t0]);
            }
        }
    }

    /// The flat ring at height `y` between radii `r0` (0: a disc) and `r1`, facing +Y (`up`) or -Y.
    fn cap(&mut self, y: f64, r0: f64, r1: f64, up: bool) {
        let n = if up { DVec3::Y } else { -DVec3::Y };
        let at = |r: f64, k: u32| {
            let a = (k % SEGMENTS) as f64 / SEGMENTS as f64 * std::f64::consts::TAU;
            DVec3::new(r * a.cos(), y, r * a.sin())
        };
        let tri = |m: &mut Self, a: u32, b: u32, c: u32| {
            // (a, b, c) faces +Y; reversed for -Y.
            if up {
                m.indices.extend([a, b, c]);
            } else {
                m.indices.extend([a, c, b]);
            }
        };
        let outer: Vec<u32> = (0..SEGMENTS).map(|k| self.vertex(at(r1, k), n)).collect();
        if r0 > 0.0 {
            let inner: Vec<u32> = (0..SEGMENTS).map(|k| self.vertex(at(r0, k), n)).collect();
            for k in 0..SEGMENTS as usize {
                let j = (k + 1) % SEGMENTS as usize;
                tri(self, inner[k], outer[j], outer[k]);
                tri(self, inner[k], inner[j], outer[j]);
            }
        } else {
            let centre = self.vertex(DVec3::new(0.0, y, 0.0), n);
            for k in 0..SEGMENTS as usize {
                tri(self, centre, outer[(k + 1) % SEGMENTS as usize], outer[k]);
            }
        }
    }

    /// A cylinder of radius `r` and height `h` up +Y from the origin: solid (`wall` None), a
    /// tube (a wall of `thickness`, no bottom) or a cup (a solid bottom `bottom` thick).
    pub fn cylinder(r: f64, h: f64, wall: Option<vitreous_core::f64::Wall>) -> Self {
        let mut m = Self::default();
        m.wall(r, 0.0, h, true);
        match wall {
            None => {
                m.cap(h, 0.0, r, true);
                m.cap(0.0, 0.0, r, false);
            }
            Some(w) => {
                let ri = r - w.thickness;
                m.wall(ri, w.bottom, h, false);
                m.cap(h, ri, r, true);
                if w.bottom > 0.0 {
                    m.cap(0.0, 0.0, r, false);
                    m.cap(w.bottom, 0.0, ri, true);
                } else {
                    m.cap(0.0, ri, r, false);
                }
            }
        }
        m
    }

    /// A ball of radius `r` about the origin: a pole at each end of +-Y, rings between, its
    /// normals radial.
    pub fn sphere(r: f64) -> Self {
        let mut m = Self::default();
        let top = m.vertex(r * DVec3::Y, DVec3::Y);
        let mut rings: Vec<Vec<u32>> = Vec::new();
        for i in 1..RINGS {
            let t = i as f64 / RINGS as f64 * std::f64::consts::PI;
            rings.push(
                (0..SEGMENTS)
                    .map(|j| {
                        let p = j as f64 / SEGMENTS as f64 * std::f64::consts::TAU;
                        let n = DVec3::new(t.sin() * p.cos(), t.cos(), t.sin() * p.sin());
                        m.vertex(r * n, n)
                    })
                    .collect(),
            );
        }
        let bottom = m.vertex(-r * DVec3::Y, -DVec3::Y);
        let s = SEGMENTS as usize;
        // Seen from outside, going down a ring (t) then along it (p) turns clockwise: each
        // triangle is listed (upper, next along the upper ring, lower).
        for k in 0..s {
            m.indices.extend([top, rings[0][(k + 1) % s], rings[0][k]]);
        }
        for i in 0..rings.len() - 1 {
            let (a, b) = (&rings[i], &rings[i + 1]);
            for k in 0..s {
                let j = (k + 1) % s;
                m.indices.extend([a[k], a[j], b[k], a[j], b[j], b[k]]);
            }
        }
        let last = &rings[rings.len() - 1];
        for k in 0..s {
            m.indices.extend([bottom, last[k], last[(k + 1) % s]]);
        }
        m
    }
}

#[cfg(test)]
mod tests {
    use std::collections::HashMap;

    use super::*;
    use vitreous_core::f64::Wall;

    /// The mesh is closed and consistently wound (every edge, its ends matched by position, is
    /// met once in each direction), encloses `volume` to 2 % with a positive sign (wound
    /// outward), and every vertex's normal is unit and on the outside of each of its triangles.
    fn check(name: &str, m: &DisplayMesh, volume: f64) {
        let key = |i: u32| m.positions[i as usize].map(|x| (x * 1e4).round() as i64);
        let mut edges: HashMap<([i64; 3], [i64; 3]), i32> = HashMap::new();
        let mut signed = 0.0;
        for t in m.indices.chunks_exact(3) {
            let p = |k: usize| DVec3::from_array(m.positions[t[k] as usize].map(f64::from));
            let face = (p(1) - p(0)).cross(p(2) - p(0));
            assert!(face.length() > 0.0, "{name}: a degenerate triangle");
            signed += p(0).dot(p(1).cross(p(2))) / 6.0;
            for k in 0..3 {
                let n = DVec3::from_array(m.normals[t[k] as usize].map(f64::from));
                assert!(
                    (n.length() - 1.0).abs() < 1e-6,
                    "{name}: a normal of length {}",
                    n.length()
                );
                assert!(
                    n.dot(face.normalize()) > 0.0,
                    "{name}: a normal inside its triangle"
                );
                *edges.entry((key(t[k]), key(t[(k + 1) % 3]))).or_default() += 1;
            }
        }
        for (&(a, b), &count) in &edges {
            assert_eq!(count, 1, "{name}: edge {a:?} -> {b:?} met {count} times");
            assert_eq!(
                edges.get(&(b, a)),
                Some(&1),
                "{name}: edge {a:?} -> {b:?} has no twin"
            );
        }
        assert!(
            (signed - volume).abs() < 0.02 * volume,
            "{name}: encloses {signed}, not {volume}"
        );
    }

    #[test]
    fn display_meshes_are_closed_wound_outward_and_have_outward_normals() {
        let pi = std::f64::consts::PI;
        check(
            "box",
            &DisplayMesh::cuboid([0.5, 1.0, 2.0]),
            8.0 * 0.5 * 1.0 * 2.0,
        );
        check(
            "solid cylinder",
            &DisplayMesh::cylinder(0.7, 2.0, None),
            pi * 0.49 * 2.0,
        );
        let tube = Wall {
            thickness: 0.2,
            bottom: 0.0,
        };
        check(
            "tube",
            &DisplayMesh::cylinder(0.7, 2.0, Some(tube)),
            pi * (0.49 - 0.25) * 2.0,
        );
        let cup = Wall {
            thickness: 0.2,
            bottom: 0.3,
        };
        check(
            "cup",
            &DisplayMesh::cylinder(0.7, 2.0, Some(cup)),
            pi * 0.49 * 2.0 - pi * 0.25 * 1.7,
        );
        check("ball", &DisplayMesh::sphere(0.8), 4.0 / 3.0 * pi * 0.512);
    }
}
