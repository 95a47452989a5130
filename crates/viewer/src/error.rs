//! The viewer's one error type: what failed, in the user's terms, with the library's reason
//! inside. The window shows it in one line (its `Display`); the screenshot run prints that line and
//! exits non-zero.
use std::path::PathBuf;

use vitreous_render::SceneError;
use vitreous_render::gpu::GpuError;
use vitreous_render::reference::TraceError;

/// Why something the viewer did failed.
#[derive(Debug, thiserror::Error)]
pub enum ViewerError {
    /// A scene did not load, or is not one the renderer can draw.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// The GPU's work failed (the renderer's reason).
    #[error(transparent)]
    Gpu(#[from] GpuError),
    /// An edited glass primitive is not glass (the core's reason).
    #[error("{glass}: {reason}")]
    Glass {
        /// The primitive's name.
        glass: String,
        /// Why the core refused it.
        #[source]
        reason: vitreous_core::InvalidInput,
    },
    /// The view's camera is inside a glass primitive.
    #[error("the camera is inside the glass {0:?}")]
    CameraInside(String),
    /// The reference tracer refused the scene.
    #[error("the reference tracer refused the scene: {0}")]
    Tracer(#[from] TraceError),
    /// A file or folder could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The system's reason.
        #[source]
        source: std::io::Error,
    },
    /// An image could not be written.
    #[error("{}: {source}", path.display())]
    Image {
        /// The file.
        path: PathBuf,
        /// The image library's reason.
        #[source]
        source: image::ImageError,
    },
    /// eframe opened its window without the wgpu renderer the viewer draws with.
    #[error("eframe started without its wgpu renderer")]
    NoRenderer,
}

impl ViewerError {
    /// An I/O error on `path`.
    pub fn io(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> Self {
        let path = path.into();
        move |source| Self::Io { path, source }
    }
}
