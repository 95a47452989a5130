//! The GPU side (wgpu 30): choosing an adapter (a hardware GPU, else lavapipe, else GL on
//! llvmpipe) and the compute solvers of the virtual vertices.
//!
//! The renderer (`render`) draws each class's virtual meshes and composites them; the box's
//! classification (`classify`) and the parallel-stack solve (`solve`) run as compute passes.
pub mod atlas;
pub mod classify;
pub mod device;
pub mod laps;
pub mod pipelines;
pub mod prepare;
pub mod present;
mod raster;
pub mod render;
pub mod solve;
mod tessellate;
pub mod timer;
pub mod undrawn;

pub use device::{Backend, Gpu, GpuError};
pub use present::Presenter;

/// The WGSL sources, by name, for validation and for building pipelines.
pub const SHADERS: &[(&str, &str)] = &[
    (
        "stack.wgsl",
        concat!(
            include_str!("../shaders/stack.wgsl"),
            include_str!("../shaders/stack_lib.wgsl")
        ),
    ),
    (
        "mesh_solve.wgsl",
        concat!(
            include_str!("../shaders/mesh_solve.wgsl"),
            include_str!("../shaders/mesh_common.wgsl"),
            include_str!("../shaders/stack_lib.wgsl")
        ),
    ),
    (
        "mesh.wgsl",
        concat!(
            include_str!("../shaders/mesh.wgsl"),
            include_str!("../shaders/mesh_common.wgsl")
        ),
    ),
    ("composite.wgsl", include_str!("../shaders/composite.wgsl")),
    ("present.wgsl", include_str!("../shaders/present.wgsl")),
    (
        "classify.wgsl",
        concat!(
            include_str!("../shaders/classify.wgsl"),
            include_str!("../shaders/glass_lib.wgsl")
        ),
    ),
    (
        "shoot.wgsl",
        concat!(
            include_str!("../shaders/shoot.wgsl"),
            include_str!("../shaders/glass_lib.wgsl")
        ),
    ),
];
