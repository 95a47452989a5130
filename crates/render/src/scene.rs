use glam::DVec3;
use vitreous_core::FresnelModel;
use vitreous_core::f64::{Cuboid, Cylinder, Sphere};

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
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Primitive {
    /// A box (also a parallel plate: a slab is a flat box).
    Cuboid(Cuboid),
    /// A cylinder, solid or hollow.
    Cylinder(Cylinder),
    /// A ball.
    Sphere(Sphere),
}

impl Primitive {
    /// The primitive as the exact tracer sees it.
    pub fn glass(&self) -> &dyn vitreous_core::f64::glass::Glass {
        match self {
            Primitive::Cuboid(c) => c,
            Primitive::Cylinder(c) => c,
            Primitive::Sphere(s) => s,
        }
    }

    /// The label of a class of this primitive.
    pub fn label(&self, key: &vitreous_core::ClassKey) -> String {
        match self {
            Primitive::Cuboid(c) => c.label(key),
            Primitive::Cylinder(c) => c.label(key),
            Primitive::Sphere(s) => s.label(key),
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
