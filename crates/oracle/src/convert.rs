//! vitreous-core's primitives, classes and planar paths as the oracle's: their fields read, none of
//! the core's geometry or optics called.

use vitreous_core::f64::{Cuboid, Cylinder, Path, Polyhedron, Sphere};
use vitreous_core::{ClassKey, FresnelModel};

use crate::follow::{PlaneEvent, Step};
use crate::judge::Model;
use crate::optics::{Fresnel, Interaction};
use crate::solid::{Glass, Shape};

/// A glass primitive of vitreous-core, as the oracle's glass.
pub trait Oracle {
    /// The oracle's glass of the same shape and indices.
    fn oracle(&self) -> Glass;
}

/// Where the core's solver answers a class of a primitive: on its surfaces extended (a box's
/// faces and a cylinder's caps as planes, a cylinder's walls without end), or on the ball itself.
/// Its answer is judged there where a ray within rounding of an edge leaves the finite glass, and
/// a curved class may have another image beyond the finite walls.
pub trait Extended {
    /// The model of `key`, `None` for a key that is not the primitive's.
    fn extended(&self, key: &ClassKey) -> Option<Model>;
}

impl Extended for Cuboid {
    fn extended(&self, key: &ClassKey) -> Option<Model> {
        let (p, n) = planes(&self.path(key).ok()?);
        Some(Model::Planes(p, n))
    }
}

/// A cylinder's wall classes on its walls without end, its cap classes on the caps' planes, and a
/// class that mixes walls and flat faces on the finite glass: the core answers those on every
/// surface extended, which the oracle does not model, so an answer is judged where its ray stays
/// on the finite glass (both agree there; the GPU's shooting follows the finite glass).
impl Extended for Cylinder {
    fn extended(&self, key: &ClassKey) -> Option<Model> {
        if key.events().all(|e| e.0 <= 1) {
            Some(Model::Glass(Box::new(walls(self))))
        } else if key.events().all(|e| e.0 > 1) {
            let (p, n) = planes(&self.cap_path(key).ok()?);
            Some(Model::Planes(p, n))
        } else {
            Some(Model::Glass(Box::new(self.oracle())))
        }
    }
}

impl Extended for Sphere {
    fn extended(&self, _key: &ClassKey) -> Option<Model> {
        Some(Model::Glass(Box::new(self.oracle())))
    }
}

impl Oracle for Cuboid {
    fn oracle(&self) -> Glass {
        Glass::new(
            Shape::Box {
                center: self.center,
                axes: self.axes,
                half: self.half,
            },
            self.n_glass,
            self.n_medium,
        )
    }
}

impl Extended for Polyhedron {
    fn extended(&self, key: &ClassKey) -> Option<Model> {
        let (p, n) = planes(&self.path(key).ok()?);
        Some(Model::Planes(p, n))
    }
}

impl Oracle for Polyhedron {
    fn oracle(&self) -> Glass {
        Glass::new(
            Shape::Convex {
                planes: self.planes().iter().map(|p| (p.point, p.normal)).collect(),
            },
            self.n_glass,
            self.n_medium,
        )
    }
}

impl Oracle for Cylinder {
    fn oracle(&self) -> Glass {
        Glass::new(
            Shape::Cylinder {
                base: self.base,
                axis: self.axis,
                height: self.height,
                radius: self.radius,
                wall: self.wall.map(|w| (w.thickness, w.bottom)),
            },
            self.n_glass,
            self.n_medium,
        )
    }
}

impl Oracle for Sphere {
    fn oracle(&self) -> Glass {
        Glass::new(
            Shape::Ball {
                center: self.center,
                radius: self.radius,
            },
            self.n_glass,
            self.n_medium,
        )
    }
}

/// A cylinder's walls extended along its axis, without caps: what the core's wall solver models.
pub fn walls(c: &Cylinder) -> Glass {
    Glass::new(
        Shape::Walls {
            base: c.base,
            axis: c.axis,
            radius: c.radius,
            inner: c.wall.map_or(0.0, |w| c.radius - w.thickness),
        },
        c.n_glass,
        c.n_medium,
    )
}

fn interaction(i: vitreous_core::Interaction) -> Interaction {
    match i {
        vitreous_core::Interaction::Refract => Interaction::Refract,
        vitreous_core::Interaction::Reflect => Interaction::Reflect,
    }
}

/// A class's events as steps.
pub fn steps(key: &ClassKey) -> Vec<Step> {
    key.events()
        .map(|(surface, i)| Step {
            surface,
            interaction: interaction(i),
        })
        .collect()
}

/// Steps as a class (`None` past the core's largest number of events).
pub fn key(steps: &[Step]) -> Option<ClassKey> {
    let events: Vec<(u8, vitreous_core::Interaction)> = steps
        .iter()
        .map(|s| {
            let i = match s.interaction {
                Interaction::Refract => vitreous_core::Interaction::Refract,
                Interaction::Reflect => vitreous_core::Interaction::Reflect,
            };
            (s.surface, i)
        })
        .collect();
    ClassKey::from_events(&events)
}

/// The oracle's weighting for a core Fresnel model.
pub fn fresnel(model: FresnelModel) -> Fresnel {
    match model {
        FresnelModel::Exact => Fresnel::Exact,
        FresnelModel::Schlick => Fresnel::Schlick,
        FresnelModel::Off => Fresnel::Off,
    }
}

/// A planar path's events and the index at its eye.
pub fn planes(path: &Path) -> (Vec<PlaneEvent>, f64) {
    let events = path
        .events()
        .iter()
        .map(|e| PlaneEvent {
            point: e.plane.point,
            normal: e.plane.normal.normalize(),
            n_beyond: e.n_beyond,
            interaction: interaction(e.interaction),
        })
        .collect();
    (events, path.n_eye())
}

/// The f32 twins' primitives, their fields widened to f64 exactly: the geometry an f32 solve
/// actually answers, for measuring that answer in f64.
mod widened {
    use super::{Glass, Oracle, Shape};
    use vitreous_core::f32::{Cuboid, Cylinder, Polyhedron, Sphere};

    impl Oracle for Polyhedron {
        fn oracle(&self) -> Glass {
            Glass::new(
                Shape::Convex {
                    planes: self
                        .planes()
                        .iter()
                        .map(|p| (p.point.as_dvec3(), p.normal.as_dvec3()))
                        .collect(),
                },
                self.n_glass as f64,
                self.n_medium as f64,
            )
        }
    }

    impl Oracle for Cuboid {
        fn oracle(&self) -> Glass {
            Glass::new(
                Shape::Box {
                    center: self.center.as_dvec3(),
                    axes: self.axes.map(|a| a.as_dvec3()),
                    half: self.half.map(f64::from),
                },
                self.n_glass as f64,
                self.n_medium as f64,
            )
        }
    }

    impl Oracle for Cylinder {
        fn oracle(&self) -> Glass {
            Glass::new(
                Shape::Cylinder {
                    base: self.base.as_dvec3(),
                    axis: self.axis.as_dvec3(),
                    height: self.height as f64,
                    radius: self.radius as f64,
                    wall: self.wall.map(|w| (w.thickness as f64, w.bottom as f64)),
                },
                self.n_glass as f64,
                self.n_medium as f64,
            )
        }
    }

    impl Oracle for Sphere {
        fn oracle(&self) -> Glass {
            Glass::new(
                Shape::Ball {
                    center: self.center.as_dvec3(),
                    radius: self.radius as f64,
                },
                self.n_glass as f64,
                self.n_medium as f64,
            )
        }
    }
}

/// The walls of an f32 twin's cylinder, widened to f64.
pub fn walls32(c: &vitreous_core::f32::Cylinder) -> Glass {
    Glass::new(
        Shape::Walls {
            base: c.base.as_dvec3(),
            axis: c.axis.as_dvec3(),
            radius: c.radius as f64,
            inner: c.wall.map_or(0.0, |w| (c.radius - w.thickness) as f64),
        },
        c.n_glass as f64,
        c.n_medium as f64,
    )
}

/// An f32 twin's planar path, widened to f64.
pub fn planes32(path: &vitreous_core::f32::Path) -> (Vec<PlaneEvent>, f64) {
    let events = path
        .events()
        .iter()
        .map(|e| PlaneEvent {
            point: e.plane.point.as_dvec3(),
            normal: e.plane.normal.as_dvec3().normalize(),
            n_beyond: e.n_beyond as f64,
            interaction: interaction(e.interaction),
        })
        .collect();
    (events, path.n_eye() as f64)
}
