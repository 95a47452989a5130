use glam::DVec3;
use vitreous_core::FresnelModel;
use vitreous_core::f64::{Cuboid, Cylinder, Polyhedron, Sphere};

/// An opened scene and what opening it decided, in words (for the user to be told).
#[derive(Clone, Debug)]
pub struct Loaded {
    /// The scene.
    pub scene: Scene,
    /// What was decided of the glass: glass made from a transmissive material, or a transmissive
    /// mesh drawn opaque.
    pub notes: Vec<String>,
    /// The camera framed for a file that has none, in words (`None`: the file's camera).
    pub framed: Option<String>,
}

/// The vertical field of view of [`Camera::framing`]: 45 degrees.
pub const FRAMING_YFOV: f64 = std::f64::consts::FRAC_PI_4;
/// How far above the horizontal [`Camera::framing`] looks down at the scene: 20 degrees.
pub const FRAMING_ELEVATION: f64 = 20.0 * std::f64::consts::PI / 180.0;

/// An axis-aligned box: `min <= max` in every coordinate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds {
    /// The smallest corner.
    pub min: DVec3,
    /// The largest corner.
    pub max: DVec3,
}

impl Bounds {
    /// The bounds of `points` (`None` for none).
    pub fn of(points: impl IntoIterator<Item = DVec3>) -> Option<Self> {
        points.into_iter().fold(None, |b, p| {
            Some(match b {
                None => Self { min: p, max: p },
                Some(b) => Self {
                    min: b.min.min(p),
                    max: b.max.max(p),
                },
            })
        })
    }

    /// The bounds holding both.
    pub fn union(self, o: Self) -> Self {
        Self {
            min: self.min.min(o.min),
            max: self.max.max(o.max),
        }
    }
}

/// A look-at pinhole camera with a vertical field of view.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// The eye.
    pub eye: DVec3,
    /// The unit viewing direction.
    pub forward: DVec3,
    /// The unit up direction, perpendicular to `forward`.
    pub up: DVec3,
    /// The vertical field of view, radians, in `(0, pi)`.
    pub yfov: f64,
}

impl Camera {
    /// A camera at `eye` looking at `target`, `up` roughly up.
    pub fn look_at(eye: DVec3, target: DVec3, up: DVec3, yfov: f64) -> Self {
        let forward = (target - eye).normalize();
        let right = forward.cross(up).normalize();
        Self {
            eye,
            forward,
            up: right.cross(forward),
            yfov,
        }
    }

    /// The view a glTF viewer opens a file without a camera with: the centre of `bounds` seen
    /// from the front (+Z) and [`FRAMING_ELEVATION`] above, up +Y, a vertical field of view of
    /// [`FRAMING_YFOV`], at the distance `d = 1.1 r / sin(yfov / 2)` where the bounds' enclosing
    /// sphere (radius `r`, half the diagonal) fits the vertical field with a tenth to spare, so
    /// that an image at least as wide as it is high shows all of it. Bounds of no extent are
    /// framed as a sphere of radius 1.
    pub fn framing(bounds: Bounds) -> Self {
        let target = 0.5 * (bounds.min + bounds.max);
        let r = 0.5 * (bounds.max - bounds.min).length();
        let r = if r > 0.0 && r.is_finite() { r } else { 1.0 };
        let d = 1.1 * r / (0.5 * FRAMING_YFOV).sin();
        let (s, c) = FRAMING_ELEVATION.sin_cos();
        Self::look_at(target + d * DVec3::new(0.0, s, c), target, DVec3::Y, FRAMING_YFOV)
    }

    /// The unit direction of the ray through the image point `(x, y)` in pixels from the top-left
    /// corner of a `width` x `height` image (pixel `(i, j)` has its centre at `(i + 0.5, j + 0.5)`).
    pub fn ray(&self, x: f64, y: f64, width: u32, height: u32) -> DVec3 {
        let right = self.forward.cross(self.up);
        let t = (0.5 * self.yfov).tan();
        let aspect = width as f64 / height as f64;
        let u = (2.0 * x / width as f64 - 1.0) * t * aspect;
        let v = (1.0 - 2.0 * y / height as f64) * t;
        (self.forward + u * right + v * self.up).normalize()
    }
}

/// An RGBA8 texture, sRGB-encoded as stored; sampled bilinearly in linear light with repeat.
#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// The pixels, rows from the top, sRGB-encoded RGBA.
    pub rgba: Vec<[u8; 4]>,
}

impl Texture {
    /// A texture of one colour.
    pub fn solid(rgba: [u8; 4]) -> Self {
        Self {
            width: 1,
            height: 1,
            rgba: vec![rgba],
        }
    }

    /// The linear RGB colour at texture coordinates `(u, v)` (glTF: `v` down from the top).
    pub fn sample(&self, u: f64, v: f64) -> [f64; 3] {
        let (w, h) = (self.width as f64, self.height as f64);
        let x = u.rem_euclid(1.0) * w - 0.5;
        let y = v.rem_euclid(1.0) * h - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let at = |i: f64, j: f64| {
            let i = (i as i64).rem_euclid(self.width as i64) as usize;
            let j = (j as i64).rem_euclid(self.height as i64) as usize;
            let p = self.rgba[j * self.width as usize + i];
            [srgb_to_linear(p[0]), srgb_to_linear(p[1]), srgb_to_linear(p[2])]
        };
        let (a, b, c, d) = (
            at(x0, y0),
            at(x0 + 1.0, y0),
            at(x0, y0 + 1.0),
            at(x0 + 1.0, y0 + 1.0),
        );
        let mut out = [0.0; 3];
        for k in 0..3 {
            out[k] = (a[k] * (1.0 - fx) + b[k] * fx) * (1.0 - fy) + (c[k] * (1.0 - fx) + d[k] * fx) * fy;
        }
        out
    }
}

/// An sRGB byte to linear light.
pub fn srgb_to_linear(c: u8) -> f64 {
    let c = c as f64 / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// Linear light to an sRGB byte (clamped).
pub fn linear_to_srgb(c: f64) -> u8 {
    let c = c.clamp(0.0, 1.0);
    let s = if c <= 0.003_130_8 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    };
    (s * 255.0 + 0.5) as u8
}

/// An opaque, unlit, textured triangle mesh in world coordinates.
#[derive(Clone, Debug, PartialEq)]
pub struct Mesh {
    /// The node's name.
    pub name: String,
    /// Vertex positions.
    pub positions: Vec<DVec3>,
    /// Texture coordinates per vertex.
    pub uvs: Vec<[f64; 2]>,
    /// Triangles.
    pub indices: Vec<[u32; 3]>,
    /// The base-colour texture, an index into [`Scene::textures`].
    pub texture: usize,
    /// The base-colour factor (linear RGB).
    pub factor: [f64; 3],
}

/// The shape of a glass primitive, in world coordinates.
///
/// `Copy`: a polyhedron holds its planes in place (3 KB), so hot paths match on a reference.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Primitive {
    /// A box (also a parallel plate: a slab is a flat box).
    Cuboid(Cuboid),
    /// A cylinder, solid or hollow.
    Cylinder(Cylinder),
    /// A ball.
    Sphere(Sphere),
    /// A convex polyhedron (a prism, a gem).
    Polyhedron(Polyhedron),
}

impl Primitive {
    /// Bounds that hold the primitive (exact for a box and a ball; a cylinder's hold both end
    /// discs' bounds).
    pub fn bounds(&self) -> Bounds {
        match self {
            Primitive::Cuboid(c) => {
                let e = (0..3).fold(DVec3::ZERO, |e, j| e + c.axes[j].abs() * c.half[j]);
                Bounds {
                    min: c.center - e,
                    max: c.center + e,
                }
            }
            Primitive::Cylinder(c) => {
                // A disc of radius r about axis a reaches r sqrt(1 - a_i^2) along axis i.
                let across = (DVec3::ONE - c.axis * c.axis).max(DVec3::ZERO);
                let e = c.radius * DVec3::new(across.x.sqrt(), across.y.sqrt(), across.z.sqrt());
                let top = c.base + c.height * c.axis;
                Bounds {
                    min: c.base.min(top) - e,
                    max: c.base.max(top) + e,
                }
            }
            Primitive::Sphere(b) => Bounds {
                min: b.center - DVec3::splat(b.radius),
                max: b.center + DVec3::splat(b.radius),
            },
            Primitive::Polyhedron(p) => {
                let (min, max) = p.bounds();
                Bounds { min, max }
            }
        }
    }

    /// The primitive as the exact tracer sees it.
    pub fn glass(&self) -> &dyn vitreous_core::f64::glass::Glass {
        match self {
            Primitive::Cuboid(c) => c,
            Primitive::Cylinder(c) => c,
            Primitive::Sphere(s) => s,
            Primitive::Polyhedron(p) => p,
        }
    }

    /// The label of a class of this primitive.
    pub fn label(&self, key: &vitreous_core::ClassKey) -> String {
        match self {
            Primitive::Cuboid(c) => c.label(key),
            Primitive::Cylinder(c) => c.label(key),
            Primitive::Sphere(s) => s.label(key),
            Primitive::Polyhedron(p) => p.label(key),
        }
    }

    /// The classes seen from `eye`.
    pub fn classes(
        &self,
        eye: DVec3,
        opts: &vitreous_core::ClassOptions,
    ) -> Result<vitreous_core::ClassSet, vitreous_core::NoPath> {
        match self {
            Primitive::Cuboid(c) => c.classes(eye, opts),
            Primitive::Cylinder(c) => c.classes(eye, opts),
            Primitive::Sphere(s) => s.classes(eye, opts),
            Primitive::Polyhedron(p) => p.classes(eye, opts),
        }
    }
}

/// A glass primitive of a scene.
#[derive(Clone, Debug, PartialEq)]
pub struct Glass {
    /// The node's name.
    pub name: String,
    /// Its shape and indices.
    pub primitive: Primitive,
}

/// The largest coordinate of a scene, along any axis: the GPU and the tracer's BVH hold positions
/// in f32, where a coordinate's square must stay finite (f32 reaches 3.4e38).
pub const MAX_COORDINATE: f64 = 1e18;

/// A scene: what the reference tracer and the renderer draw.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// The scene's name.
    pub name: String,
    /// The camera.
    pub camera: Camera,
    /// Opaque objects.
    pub meshes: Vec<Mesh>,
    /// Their textures.
    pub textures: Vec<Texture>,
    /// Glass primitives.
    pub glass: Vec<Glass>,
    /// The background colour (linear RGB), seen where a ray meets nothing.
    pub background: [f64; 3],
    /// The index of the surrounding medium.
    pub medium_ior: f64,
    /// The Fresnel model.
    pub fresnel: FresnelModel,
}

impl Scene {
    /// The bounds of the opaque meshes and the glass (`None` for a scene of neither).
    pub fn bounds(&self) -> Option<Bounds> {
        let meshes = Bounds::of(self.meshes.iter().flat_map(|m| m.positions.iter().copied()));
        let glass = self
            .glass
            .iter()
            .map(|g| g.primitive.bounds())
            .reduce(Bounds::union);
        match (meshes, glass) {
            (Some(a), Some(b)) => Some(a.union(b)),
            (a, b) => a.or(b),
        }
    }

    /// Checks what the renderer relies on, however the scene was made (the glTF loader checks the
    /// same as it reads): some opaque triangles; a finite camera with a field of view in `(0, pi)`, outside the glass;
    /// meshes whose positions are finite and within [`MAX_COORDINATE`] of the origin, with one texture coordinate per position, triangles
    /// that index their positions and a texture that exists; textures whose pixels fill them; a
    /// positive medium index that every glass primitive shares (one medium surrounds the glass).
    pub fn validate(&self) -> Result<(), crate::SceneError> {
        use crate::SceneError;
        let c = &self.camera;
        if !(c.eye.is_finite() && c.forward.is_finite() && c.up.is_finite()) {
            return Err(SceneError::Camera("its eye or orientation is not finite".into()));
        }
        if c.forward.length() < 0.5 || c.up.length() < 0.5 || c.forward.cross(c.up).length() < 1e-9 {
            return Err(SceneError::Camera(
                "forward and up must be unit vectors, not parallel".into(),
            ));
        }
        if !(c.eye.abs().max_element() <= MAX_COORDINATE) {
            return Err(SceneError::Camera(format!(
                "its eye {} is farther than {MAX_COORDINATE:e} from the origin along an axis",
                c.eye
            )));
        }
        if !(c.yfov > 0.0 && c.yfov < std::f64::consts::PI) {
            return Err(SceneError::Camera(format!("yfov {} is not in (0, pi)", c.yfov)));
        }
        if !(1e-3..=1e3).contains(&self.medium_ior) {
            return Err(SceneError::Settings {
                field: "medium_ior".into(),
                problem: format!("{} is not an index in [1e-3, 1e3]", self.medium_ior),
            });
        }
        if self.meshes.iter().all(|m| m.indices.is_empty()) {
            return Err(SceneError::Settings {
                field: "meshes".into(),
                problem: "no opaque triangles: the glass would show nothing but the background".into(),
            });
        }
        for m in &self.meshes {
            let bad = |field: &str, problem: String| SceneError::node(&m.name, field, problem);
            if let Some(p) = m.positions.iter().find(|p| !p.is_finite()) {
                return Err(bad("positions", format!("{p} is not finite")));
            }
            if let Some(p) = m
                .positions
                .iter()
                .find(|p| p.abs().max_element() > MAX_COORDINATE)
            {
                return Err(bad(
                    "positions",
                    format!("{p} is farther than {MAX_COORDINATE:e} from the origin along an axis"),
                ));
            }
            if m.uvs.len() != m.positions.len() {
                return Err(bad(
                    "uvs",
                    format!(
                        "{} texture coordinates for {} positions",
                        m.uvs.len(),
                        m.positions.len()
                    ),
                ));
            }
            if m.uvs.iter().flatten().any(|x| !x.is_finite()) {
                return Err(bad("uvs", "a texture coordinate is not finite".into()));
            }
            if let Some(t) = m
                .indices
                .iter()
                .find(|t| t.iter().any(|&i| i as usize >= m.positions.len()))
            {
                return Err(bad(
                    "indices",
                    format!("triangle {t:?} indexes past the {} positions", m.positions.len()),
                ));
            }
            if m.texture >= self.textures.len() {
                return Err(bad(
                    "texture",
                    format!("texture {} of the scene's {}", m.texture, self.textures.len()),
                ));
            }
            if m.factor.iter().any(|x| !x.is_finite()) {
                return Err(bad("factor", "not finite".into()));
            }
        }
        for (k, t) in self.textures.iter().enumerate() {
            if t.width == 0 || t.height == 0 || t.rgba.len() as u64 != t.width as u64 * t.height as u64 {
                return Err(SceneError::Settings {
                    field: format!("textures[{k}]"),
                    problem: format!("{} pixels for {} x {}", t.rgba.len(), t.width, t.height),
                });
            }
        }
        for g in &self.glass {
            // The primitive as its constructor would check it (its fields are public: a scene
            // made in code may hold one that no constructor made).
            let checked = match g.primitive {
                Primitive::Cuboid(c) => {
                    Cuboid::new(c.center, c.axes, c.half, c.n_glass, c.n_medium).map(|_| ())
                }
                Primitive::Cylinder(c) => {
                    Cylinder::new(c.base, c.axis, c.height, c.radius, c.wall, c.n_glass, c.n_medium)
                        .map(|_| ())
                }
                Primitive::Sphere(b) => Sphere::new(b.center, b.radius, b.n_glass, b.n_medium).map(|_| ()),
                Primitive::Polyhedron(p) => Polyhedron::new(p.planes(), p.n_glass, p.n_medium).map(|_| ()),
            };
            if let Err(e) = checked {
                return Err(SceneError::node(&g.name, "glass", e.to_string()));
            }
            // How far the glass reaches from its reference point, at most.
            let (at, reach) = match g.primitive {
                Primitive::Cuboid(c) => (c.center, 3f64.sqrt() * c.half.iter().copied().fold(0.0, f64::max)),
                Primitive::Cylinder(c) => (c.base, c.height + c.radius),
                Primitive::Sphere(b) => (b.center, b.radius),
                Primitive::Polyhedron(p) => {
                    let (lo, hi) = p.bounds();
                    (p.center(), (hi - lo).length())
                }
            };
            if !(at.abs().max_element() + reach <= MAX_COORDINATE) {
                return Err(SceneError::node(
                    &g.name,
                    "extent",
                    format!("it reaches farther than {MAX_COORDINATE:e} from the origin"),
                ));
            }
            let n = g.primitive.glass().n_medium();
            if (n - self.medium_ior).abs() > 1e-12 * self.medium_ior {
                return Err(SceneError::node(
                    &g.name,
                    "n_medium",
                    format!(
                        "{n}, where the scene's medium_ior is {}: one medium surrounds the glass",
                        self.medium_ior
                    ),
                ));
            }
            if g.primitive.glass().encloses(c.eye) {
                return Err(SceneError::Camera(format!(
                    "the camera is inside the glass {:?}; vitreous draws glass seen from outside",
                    g.name
                )));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::assets;

    /// Each primitive's bounds hold points all over its surface (a tilted box's corners, a
    /// tilted cylinder's rims, a ball's extremes), and touch them: no side is more than 1 % of
    /// the size loose.
    #[test]
    fn a_primitive_s_bounds_hold_its_surface_and_touch_it() {
        let tilt = glam::DQuat::from_euler(glam::EulerRot::XYZ, 0.4, -0.7, 0.2);
        let axes = [tilt * DVec3::X, tilt * DVec3::Y, tilt * DVec3::Z];
        let cube = Cuboid::new(DVec3::new(1.0, -2.0, 0.5), axes, [0.3, 1.0, 2.0], 1.5, 1.0).unwrap();
        let cyl = Cylinder::new(DVec3::new(-1.0, 0.0, 2.0), axes[1], 2.0, 0.7, None, 1.5, 1.0).unwrap();
        let ball = Sphere::new(DVec3::new(0.0, 3.0, -1.0), 0.8, 1.5, 1.0).unwrap();
        let mut surface: Vec<(Primitive, Vec<DVec3>)> = Vec::new();
        surface.push((
            Primitive::Cuboid(cube),
            (0..8)
                .map(|k| {
                    let s = |b: usize| if k >> b & 1 == 0 { -1.0 } else { 1.0 };
                    cube.center + s(0) * 0.3 * axes[0] + s(1) * 1.0 * axes[1] + s(2) * 2.0 * axes[2]
                })
                .collect(),
        ));
        surface.push((
            Primitive::Cylinder(cyl),
            (0..720)
                .map(|k| {
                    let a = k as f64 * std::f64::consts::TAU / 360.0;
                    let rim = 0.7 * (a.cos() * axes[0] + a.sin() * axes[2]);
                    cyl.base + rim + if k < 360 { DVec3::ZERO } else { 2.0 * axes[1] }
                })
                .collect(),
        ));
        surface.push((
            Primitive::Sphere(ball),
            [DVec3::X, DVec3::Y, DVec3::Z]
                .into_iter()
                .flat_map(|e| [ball.center + 0.8 * e, ball.center - 0.8 * e])
                .collect(),
        ));
        for (p, points) in surface {
            let b = p.bounds();
            let tight = Bounds::of(points.iter().copied()).unwrap();
            let size = (b.max - b.min).max_element();
            for q in &points {
                assert!(
                    q.cmpge(b.min - 1e-12).all() && q.cmple(b.max + 1e-12).all(),
                    "{q} outside {b:?}"
                );
            }
            assert!(
                (tight.min - b.min).max_element() < 0.01 * size
                    && (b.max - tight.max).max_element() < 0.01 * size,
                "{b:?} is loose about {tight:?}"
            );
        }
    }

    /// Every built-in scene is valid, and each way of breaking one made in code (the ways a new
    /// user broke them: a texture index past the textures, no texture coordinates, a second
    /// medium, the camera in the glass) is refused, naming what is wrong.
    #[test]
    fn scenes_made_in_code_are_validated() {
        for (name, _) in assets::SCENES {
            assets::builtin(name).unwrap().validate().unwrap();
        }
        let base = assets::builtin("cube-graphics").unwrap();
        type Break = Box<dyn Fn(&mut Scene)>;
        let broken: Vec<(&str, Break)> = vec![
            ("texture", Box::new(|s| s.meshes[0].texture = 7)),
            ("uvs", Box::new(|s| s.meshes[0].uvs.clear())),
            ("indices", Box::new(|s| s.meshes[0].indices.push([0, 1, 1 << 20]))),
            ("positions", Box::new(|s| s.meshes[0].positions[0].x = f64::NAN)),
            ("medium_ior", Box::new(|s| s.medium_ior = 1.33)),
            (
                "inside the glass",
                Box::new(|s| match s.glass[0].primitive {
                    Primitive::Cuboid(c) => s.camera.eye = c.center,
                    _ => unreachable!("cube-graphics' glass is a box"),
                }),
            ),
            ("yfov", Box::new(|s| s.camera.yfov = 0.0)),
            (
                "pixels",
                Box::new(|s| {
                    s.textures[0].rgba.pop();
                }),
            ),
        ];
        for (what, f) in broken {
            let mut s = base.clone();
            f(&mut s);
            let e = s.validate().expect_err(what).to_string();
            assert!(e.contains(what), "{what}: {e}");
        }
    }
}
