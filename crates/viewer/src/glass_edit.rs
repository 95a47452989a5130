//! The side panel's edits of a glass primitive: its index and its dimensions, applied through the
//! core's constructors (which refuse what is not glass: an index of 0, a wall thicker than the
//! radius).
use vitreous_core::f64::{Cuboid, Cylinder, Plane, Polyhedron, Sphere, Wall};
use vitreous_render::Primitive;

/// The index presets: name and value.
pub const PRESETS: &[(&str, f64)] = &[
    ("water", 1.33),
    ("glass", 1.5),
    ("sapphire", 1.77),
    ("diamond", 2.42),
];

/// The editable values of a primitive.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Edit {
    /// The glass's index.
    pub ior: f64,
    /// Cuboid: the half extents; cylinder: height, radius, wall thickness (0: solid), bottom;
    /// ball: the radius first.
    pub dims: [f64; 4],
}

impl Edit {
    /// The values of `p`.
    pub fn of(p: &Primitive) -> Self {
        match p {
            Primitive::Cuboid(c) => Self {
                ior: c.n_glass,
                dims: [c.half[0], c.half[1], c.half[2], 0.0],
            },
            Primitive::Cylinder(c) => {
                let (w, b) = c.wall.map_or((0.0, 0.0), |w| (w.thickness, w.bottom));
                Self {
                    ior: c.n_glass,
                    dims: [c.height, c.radius, w, b],
                }
            }
            Primitive::Sphere(s) => Self {
                ior: s.n_glass,
                dims: [s.radius, 0.0, 0.0, 0.0],
            },
            Primitive::Polyhedron(q) => Self {
                ior: q.n_glass,
                dims: [size_of(q), 0.0, 0.0, 0.0],
            },
        }
    }

    /// The names of the dimensions `p` has, in `dims` order.
    pub fn names(p: &Primitive) -> &'static [&'static str] {
        match p {
            Primitive::Cuboid(_) => &["half width (x)", "half height (y)", "half depth (z)"],
            Primitive::Cylinder(c) if c.wall.is_some() => &["height", "radius", "wall", "bottom"],
            Primitive::Cylinder(_) => &["height", "radius"],
            Primitive::Sphere(_) => &["radius"],
            Primitive::Polyhedron(_) => &["size (bounds' diagonal)"],
        }
    }

    /// `p` with these values (its position, orientation and medium kept), or why not.
    pub fn apply(&self, p: &Primitive) -> Result<Primitive, vitreous_core::InvalidInput> {
        let d = self.dims;
        match p {
            Primitive::Cuboid(c) => {
                Cuboid::new(c.center, c.axes, [d[0], d[1], d[2]], self.ior, c.n_medium).map(Primitive::Cuboid)
            }
            Primitive::Cylinder(c) => {
                // The base stays, so that the glass keeps standing where it stood.
                let wall = c.wall.map(|_| Wall {
                    thickness: d[2],
                    bottom: d[3],
                });
                Cylinder::new(c.base, c.axis, d[0], d[1], wall, self.ior, c.n_medium).map(Primitive::Cylinder)
            }
            Primitive::Sphere(s) => Sphere::new(s.center, d[0], self.ior, s.n_medium).map(Primitive::Sphere),
            Primitive::Polyhedron(q) => {
                // Scaled about its inner point to the size asked for.
                let (c, k) = (q.center(), d[0] / size_of(q));
                let planes: Vec<Plane> = q
                    .planes()
                    .iter()
                    .map(|pl| Plane {
                        point: c + k * (pl.point - c),
                        normal: pl.normal,
                    })
                    .collect();
                Polyhedron::new(&planes, self.ior, q.n_medium).map(Primitive::Polyhedron)
            }
        }
    }
}

/// A polyhedron's size: its bounds' diagonal.
fn size_of(q: &Polyhedron) -> f64 {
    let (lo, hi) = q.bounds();
    (hi - lo).length()
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    #[test]
    fn edits_go_through_the_constructors() {
        let cube = Primitive::Cuboid(Cuboid::axis_aligned(DVec3::ZERO, [1.0, 0.5, 1.0], 1.5, 1.0).unwrap());
        let mut e = Edit::of(&cube);
        assert_eq!(e.ior, 1.5);
        e.ior = 2.42;
        e.dims[1] = 2.0;
        let Primitive::Cuboid(c) = e.apply(&cube).unwrap() else {
            panic!("a cuboid stays a cuboid")
        };
        assert_eq!((c.n_glass, c.half), (2.42, [1.0, 2.0, 1.0]));
        // An index of 0 and a negative size are refused, with the core's reason.
        e.ior = 0.0;
        assert!(e.apply(&cube).is_err());
        e.ior = 1.5;
        e.dims[0] = -1.0;
        assert!(e.apply(&cube).is_err());

        let cup = Primitive::Cylinder(
            Cylinder::new(
                DVec3::ZERO,
                DVec3::Y,
                2.0,
                1.0,
                Some(Wall {
                    thickness: 0.1,
                    bottom: 0.2,
                }),
                1.5,
                1.0,
            )
            .unwrap(),
        );
        let mut e = Edit::of(&cup);
        assert_eq!(e.dims, [2.0, 1.0, 0.1, 0.2]);
        assert_eq!(Edit::names(&cup).len(), 4);
        // A wall thicker than the radius is not a cup.
        e.dims[2] = 1.5;
        assert!(e.apply(&cup).is_err());

        let ball = Primitive::Sphere(Sphere::new(DVec3::ONE, 0.5, 1.77, 1.0).unwrap());
        let mut e = Edit::of(&ball);
        e.dims[0] = 0.75;
        assert_eq!(
            e.apply(&ball).unwrap(),
            Primitive::Sphere(Sphere::new(DVec3::ONE, 0.75, 1.77, 1.0).unwrap())
        );
    }
}
