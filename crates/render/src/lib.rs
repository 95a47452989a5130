//! # vitreous-render: the GPU renderer, scenes, the exact reference tracer, image comparison
//!
//! A [`Scene`] is a camera, opaque unlit textured meshes, glass primitives from `vitreous-core`, a
//! background and the surrounding medium's index. [`gpu`](mod@gpu) draws it with the chapter's method
//! (virtual vertices solved per vertex, rasterised with wgpu). Scenes are glTF 2.0 files (`load`,
//! `save`) whose glass nodes carry their primitive in `extras.vitreous` (see
//! `docs/scene-format.md`); [`assets`] builds the chapter's scenes reproducibly. `reference` traces
//! a scene exactly on the CPU (an obvhs BVH for the meshes, the analytic primitives in f64, exact
//! Snell, Fresnel and total reflection), with each pixel's path classes; `compare` measures images
//! against each other (FLIP, PSNR, class agreement).
//!
//! A built-in scene traced exactly, and the same scene drawn by the GPU renderer (which needs an
//! adapter: lavapipe will do):
//!
//! ```
//! use vitreous_render::assets;
//! use vitreous_render::reference::{TraceOptions, Tracer};
//!
//! let scene = assets::builtin("cube-graphics")?;
//! let opts = TraceOptions { width: 32, height: 24, ..TraceOptions::default() };
//! let traced = Tracer::new(&scene, opts)?.render();
//! // Each pixel's light split by path class: some pixels see the card through the glass.
//! assert!(traced.classes().iter().any(|(_, label, _)| label == "top>bottom"));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! ```no_run
//! use vitreous_render::assets;
//! use vitreous_render::gpu::render::{RenderOptions, Renderer};
//! use vitreous_render::gpu::{Backend, Gpu, Presenter};
//!
//! let gpu = Gpu::new(Backend::Auto, None)?;
//! let scene = assets::builtin("cube-graphics")?;
//! let mut renderer = Renderer::new(&gpu, &scene, &RenderOptions { width: 640, height: 480, ..Default::default() })?;
//! renderer.frame(&gpu)?; // one submit
//! let mut presenter = Presenter::new(&gpu, &renderer)?;
//! presenter.run(&gpu, 0.0)?; // presenter.texture(): Rgba8Unorm at 640 x 480, to show or copy
//! let frame = renderer.image(&gpu)?; // or read it back: sRGB bytes and each pixel's class
//! // The program's loop: move the camera (the textures and targets are kept), draw, present.
//! let mut camera = scene.camera;
//! camera.eye.x += 0.01;
//! renderer.set_camera(&gpu, camera)?;
//! presenter.follow(&gpu, &renderer)?;
//! renderer.frame(&gpu)?;
//! presenter.run(&gpu, 0.0)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! ## Features
//!
//! | feature | what it adds | dependencies |
//! |---|---|---|
//! | `gpu` | the GPU renderer ([`gpu`](mod@gpu)), and `wgpu` re-exported | wgpu, pollster, bytemuck |
//! | `gltf` | `load`, `load_slice`, `save`, and files in `assets::open` | gltf, image (PNG), serde_json |
//! | `tracer` | the reference tracer (`reference`), with progress bars | obvhs, rayon, indicatif |
//! | `compare` | `compare`: FLIP, PSNR, class agreement | nv-flip (builds C++), serde |
//! | `parallel` | the renderer's CPU steps on rayon's pool (else threads started per step) | rayon |
//!
//! All are on by default. The GPU renderer alone, for a program that draws its own scenes:
//!
//! ```toml
//! vitreous-render = { version = "0.1", default-features = false, features = ["gpu", "parallel"] }
//! ```
//!
//! Without `parallel` nothing of rayon is built; the preparation of a view then starts its threads
//! at every step and is slower (about 1.3 to 1.6 times on cylinder-eraser's tessellation here).
//!
//! ## Debug builds
//!
//! The solvers and the tracer are numeric code that glam inlines into this crate: a plain debug
//! build of a program using them runs about 12 times slower than release. Profile settings do not
//! carry over from a dependency, so put these in your own `Cargo.toml`:
//!
//! ```toml
//! [profile.dev.package.vitreous-core]
//! opt-level = 3
//! [profile.dev.package.vitreous-render]
//! opt-level = 3
//! [profile.dev.package.glam]
//! opt-level = 3
//! ```
#![warn(missing_docs)]
#![forbid(unsafe_code)]
// `!(x > 0.0)` is deliberate: it is true for NaN, which must be refused with the rest.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
// Colour channels are indexed together across arrays.
#![allow(clippy::needless_range_loop)]

pub mod assets;
#[cfg(feature = "gltf")]
mod box_fit;
pub mod classmap;
#[cfg(feature = "compare")]
pub mod compare;
mod coplanar;
#[cfg(feature = "gltf")]
mod display_mesh;
mod error;
pub mod font;
#[cfg(feature = "gltf")]
mod gltf_check;
#[cfg(feature = "gltf")]
mod gltf_load;
#[cfg(feature = "gltf")]
mod gltf_save;
#[cfg(feature = "gpu")]
pub mod gpu;
#[cfg(feature = "gpu")]
mod par;
#[cfg(feature = "tracer")]
pub mod reference;
mod scene;
mod scene_builder;
pub mod stats;

pub use coplanar::{COPLANAR, Coplanar};
pub use error::{OptionError, SceneError};
#[cfg(feature = "gltf")]
pub use gltf_load::{MAX_FILE_BYTES, MAX_TEXTURE_PIXELS, MAX_TRIANGLES, load, load_noted, load_slice};
#[cfg(feature = "gltf")]
pub use gltf_save::save;
pub use scene::{
    Bounds, Camera, FRAMING_ELEVATION, FRAMING_YFOV, Glass, Loaded, MAX_COORDINATE, Mesh, Primitive, Scene,
    Texture, linear_to_srgb, srgb_to_linear,
};
pub use scene_builder::{SceneBuilder, TextureId};
/// The wgpu this crate is built on (its types are in the renderer's API): use it rather than a
/// `wgpu` of your own, whose version may differ.
#[cfg(feature = "gpu")]
pub use wgpu;

/// The message of a caught panic (a `String` or a `&str` payload).
#[cfg(any(feature = "gpu", feature = "gltf"))]
pub(crate) fn panic_message(payload: &(dyn std::any::Any + Send)) -> &str {
    payload
        .downcast_ref::<String>()
        .map(String::as_str)
        .or_else(|| payload.downcast_ref::<&str>().copied())
        .unwrap_or("no message")
}
