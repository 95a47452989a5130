use std::path::PathBuf;

/// Why a scene could not be read, written or used. Every variant names the place.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The glTF file itself is malformed (JSON, buffers, accessors, images).
    #[error("{path}: not a valid glTF 2.0 file: {message}")]
    Gltf {
        /// The file (or `<memory>`).
        path: String,
        /// What the glTF reader said.
        message: String,
    },
    /// A node's data is not usable.
    #[error("node {node:?}: {field}: {problem}")]
    Node {
        /// The node's name (or its index).
        node: String,
        /// The field.
        field: String,
        /// What is wrong.
        problem: String,
    },
    /// The scene-wide settings are not usable.
    #[error("scene settings: {field}: {problem}")]
    Settings {
        /// The field of `extras.vitreous`.
        field: String,
        /// What is wrong.
        problem: String,
    },
    /// The scene has no usable camera.
    #[error("camera: {0}")]
    Camera(String),
    /// An image could not be encoded or decoded.
    #[error("{path}: {message}")]
    Image {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// No built-in scene of that name.
    #[error("no built-in scene and no file named {0:?} (see `vitreous scenes`)")]
    UnknownScene(String),
}

impl SceneError {
    pub(crate) fn node(node: &str, field: &str, problem: impl Into<String>) -> Self {
        SceneError::Node {
            node: node.to_string(),
            field: field.to_string(),
            problem: problem.into(),
        }
    }
}

/// An option outside the values it can take; the renderer and the tracer refuse it (neither clamps
/// an option silently).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{option} = {value}: must be {allowed}")]
pub struct OptionError {
    /// The option's field name.
    pub option: &'static str,
    /// The value given.
    pub value: String,
    /// What it may be.
    pub allowed: String,
}

impl OptionError {
    /// `Err` naming `option` unless `ok` (the renderer's and the tracer's options).
    #[cfg_attr(not(any(feature = "gpu", feature = "tracer")), allow(dead_code))]
    pub(crate) fn check(
        ok: bool,
        option: &'static str,
        value: impl std::fmt::Display,
        allowed: impl Into<String>,
    ) -> Result<(), OptionError> {
        if ok {
            Ok(())
        } else {
            Err(OptionError {
                option,
                value: value.to_string(),
                allowed: allowed.into(),
            })
        }
    }
}
