//! The GPU side (wgpu 30): choosing an adapter (a hardware GPU, else lavapipe, else GL on
//! llvmpipe) and the compute solvers of the virtual vertices.
//!
//! The renderer (`render`) draws each class's virtual meshes and composites them; the box's
//! classification (`classify`) and the parallel-stack solve (`solve`) run as compute passes.
pub mod atlas;
pub mod classify;
pub mod device;
pub mod kept_classification;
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

/// The size of struct `ty` in `shader` (one of [`SHADERS`]) and its members' offsets, by name, as
/// naga lays it out: the tests that tie each struct shared with WGSL to its Rust twin.
#[cfg(test)]
pub(crate) fn wgsl_layout(shader: &str, ty: &str) -> (u32, Vec<(String, u32)>) {
    let src = SHADERS.iter().find(|s| s.0 == shader).expect("a shader").1;
    let module = naga::front::wgsl::parse_str(src).expect("parses");
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).expect("lays out");
    let (_, t) = module
        .types
        .iter()
        .find(|(_, t)| t.name.as_deref() == Some(ty))
        .unwrap_or_else(|| panic!("{shader} has no struct {ty}"));
    match &t.inner {
        naga::TypeInner::Struct { members, span } => (
            *span,
            members
                .iter()
                .map(|m| (m.name.clone().unwrap_or_default(), m.offset))
                .collect(),
        ),
        other => panic!("{ty} is {other:?}"),
    }
}
