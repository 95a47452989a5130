//! # vitreous-render: scenes, the exact reference tracer, image comparison
//!
//! A [`Scene`] is a camera, opaque unlit textured meshes, glass primitives from `vitreous-core`, a
//! background and the surrounding medium's index. Scenes are glTF 2.0 files ([`load`], [`save`])
//! whose glass nodes carry their primitive in `extras.vitreous` (see `docs/scene-format.md`);
//! [`assets`] builds the chapter's scenes reproducibly. [`reference`](mod@reference) traces a scene exactly on
//! the CPU (an obvhs BVH for the meshes, the analytic primitives in f64, exact Snell, Fresnel and
//! total reflection), with each pixel's path classes; [`compare`] measures images against each
//! other (FLIP, PSNR, class agreement).
#![warn(missing_docs)]
#![forbid(unsafe_code)]
// `!(x > 0.0)` is deliberate: it is true for NaN, which must be refused with the rest.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
// Colour channels are indexed together across arrays.
#![allow(clippy::needless_range_loop)]

pub mod assets;
pub mod classmap;
pub mod compare;
mod error;
pub mod font;
mod gltf_check;
mod gltf_load;
mod gltf_save;
pub mod gpu;
pub mod reference;
mod scene;

pub use error::SceneError;
pub use gltf_load::{MAX_FILE_BYTES, MAX_TEXTURE_PIXELS, MAX_TRIANGLES, load, load_slice};
pub use gltf_save::save;
pub use scene::{Camera, Glass, Mesh, Primitive, Scene, Texture, linear_to_srgb, srgb_to_linear};

/// The message of a caught panic (a `String` or a `&str` payload).
pub(crate) fn panic_message(payload: &(dyn std::any::Any + Send)) -> &str {
    payload
        .downcast_ref::<String>()
        .map(String::as_str)
        .or_else(|| payload.downcast_ref::<&str>().copied())
        .unwrap_or("no message")
}
