//! A scene built in code: meshes from slices, textures from RGBA bytes, glass primitives, a camera,
//! checked as the glTF loader checks a file ([`Scene::validate`]), with the same typed errors.
use glam::DVec3;
use vitreous_core::FresnelModel;

use crate::SceneError;
use crate::scene::{Camera, Glass, Mesh, Primitive, Scene, Texture};

/// A texture of a [`SceneBuilder`], to name in [`SceneBuilder::mesh`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TextureId(pub usize);

/// Builds a [`Scene`] in code. The medium's index is given once ([`SceneBuilder::medium_ior`],
/// default 1, air) and [`SceneBuilder::build`] writes it into every glass primitive, so the scene
/// and its glass cannot disagree about it.
///
/// ```
/// use glam::DVec3;
/// use vitreous_core::f64::Cuboid;
/// use vitreous_render::{Camera, Primitive, Scene};
///
/// let camera = Camera::look_at(DVec3::new(0.0, 2.0, 3.0), DVec3::ZERO, DVec3::Y, 0.6);
/// let mut b = Scene::builder("a glass cube on a card", camera);
/// let card = b.texture_rgba8(2, 2, &[255, 255, 255, 255, 0, 0, 0, 255, 0, 0, 0, 255, 255, 255, 255, 255])?;
/// b.mesh(
///     "card",
///     &[[-1.0, -0.51, -1.0], [1.0, -0.51, -1.0], [1.0, -0.51, 1.0], [-1.0, -0.51, 1.0]],
///     &[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]],
///     &[[0, 1, 2], [0, 2, 3]],
///     card,
/// );
/// let cube = Cuboid::axis_aligned(DVec3::ZERO, [0.5; 3], 1.5, 1.0).unwrap();
/// b.glass("cube", Primitive::Cuboid(cube));
/// let scene = b.build()?;
/// assert_eq!(scene.glass.len(), 1);
///
/// // A triangle past its positions is refused with the loader's error, never drawn.
/// let mut bad = Scene::builder("bad", camera);
/// let t = bad.texture_rgba8(1, 1, &[255; 4])?;
/// bad.mesh("broken", &[[0.0; 3]; 3], &[[0.0; 2]; 3], &[[0, 1, 3]], t);
/// assert!(bad.build().unwrap_err().to_string().contains("indexes past"));
/// # Ok::<(), vitreous_render::SceneError>(())
/// ```
#[derive(Clone, Debug)]
pub struct SceneBuilder {
    scene: Scene,
}

impl Scene {
    /// A builder of a scene seen by `camera`: no meshes, no glass, a black background, air
    /// around, exact Fresnel.
    pub fn builder(name: impl Into<String>, camera: Camera) -> SceneBuilder {
        SceneBuilder {
            scene: Scene {
                name: name.into(),
                camera,
                meshes: Vec::new(),
                textures: Vec::new(),
                glass: Vec::new(),
                background: [0.0; 3],
                medium_ior: 1.0,
                fresnel: FresnelModel::Exact,
            },
        }
    }
}

impl SceneBuilder {
    /// The surrounding medium's index (default 1), the one source for the scene and its glass.
    pub fn medium_ior(&mut self, n: f64) -> &mut Self {
        self.scene.medium_ior = n;
        self
    }

    /// The Fresnel model (default exact).
    pub fn fresnel(&mut self, model: FresnelModel) -> &mut Self {
        self.scene.fresnel = model;
        self
    }

    /// The colour seen where a ray meets nothing, linear RGB (default black).
    pub fn background(&mut self, rgb: [f64; 3]) -> &mut Self {
        self.scene.background = rgb;
        self
    }

    /// A texture.
    pub fn texture(&mut self, texture: Texture) -> TextureId {
        self.scene.textures.push(texture);
        TextureId(self.scene.textures.len() - 1)
    }

    /// A texture from sRGB RGBA bytes, rows from the top (an `image::RgbaImage`'s `as_raw()`).
    ///
    /// Errors: a size of 0, or not `4 * width * height` bytes.
    pub fn texture_rgba8(&mut self, width: u32, height: u32, rgba: &[u8]) -> Result<TextureId, SceneError> {
        let wanted = 4 * width as u64 * height as u64;
        if width == 0 || height == 0 || rgba.len() as u64 != wanted {
            return Err(SceneError::Settings {
                field: format!("textures[{}]", self.scene.textures.len()),
                problem: format!(
                    "{} bytes for {width} x {height} RGBA pixels (a size of at least 1 x 1, 4 bytes a pixel)",
                    rgba.len()
                ),
            });
        }
        Ok(self.texture(Texture {
            width,
            height,
            rgba: rgba.chunks_exact(4).map(|p| [p[0], p[1], p[2], p[3]]).collect(),
        }))
    }

    /// An opaque, unlit, textured mesh in world coordinates: one texture coordinate per position
    /// (glTF's: `v` down from the top), triangles indexing the positions. Checked by
    /// [`SceneBuilder::build`].
    pub fn mesh(
        &mut self,
        name: impl Into<String>,
        positions: &[[f64; 3]],
        uvs: &[[f64; 2]],
        indices: &[[u32; 3]],
        texture: TextureId,
    ) -> &mut Self {
        self.scene.meshes.push(Mesh {
            name: name.into(),
            positions: positions.iter().map(|p| DVec3::from_array(*p)).collect(),
            uvs: uvs.to_vec(),
            indices: indices.to_vec(),
            texture: texture.0,
            factor: [1.0; 3],
        });
        self
    }

    /// A glass primitive. Its medium index is replaced by the builder's.
    pub fn glass(&mut self, name: impl Into<String>, primitive: Primitive) -> &mut Self {
        self.scene.glass.push(Glass {
            name: name.into(),
            primitive,
        });
        self
    }

    /// The scene, checked as a loaded file is ([`Scene::validate`]): the same errors, naming the
    /// mesh, the texture, the glass or the camera.
    pub fn build(&self) -> Result<Scene, SceneError> {
        let mut scene = self.scene.clone();
        let n = scene.medium_ior;
        for g in &mut scene.glass {
            match &mut g.primitive {
                Primitive::Cuboid(c) => c.n_medium = n,
                Primitive::Cylinder(c) => c.n_medium = n,
                Primitive::Sphere(s) => s.n_medium = n,
                Primitive::Polyhedron(p) => p.n_medium = n,
            }
        }
        scene.validate()?;
        Ok(scene)
    }
}
