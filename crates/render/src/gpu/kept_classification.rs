//! A view's classification kept for the next view when nothing it depends on changed: a scene
//! whose objects moved (or whose textures changed) under the same camera and glass is drawn
//! without classifying its pixels again.
use std::sync::Arc;

use vitreous_core::FresnelModel;

use super::prepare::ViewClassification;
use crate::scene::{Camera, Glass, Scene};

/// What a view's classification depends on: the camera, the glass, the Fresnel model, which
/// solid primitives hold objects (their listings keep the classes that end inside), the depth of
/// the classes and the grid of samples. Two views with equal keys classify every sample alike.
#[derive(Clone, Debug, PartialEq)]
pub struct ClassificationKey {
    camera: Camera,
    glass: Vec<Glass>,
    fresnel: FresnelModel,
    holds_objects: Vec<bool>,
    max_events: usize,
    samples: (u32, u32),
}

impl ClassificationKey {
    /// The key of `scene`'s classification at `max_events` on a `width x height` grid.
    pub fn of(scene: &Scene, max_events: usize, (width, height): (u32, u32)) -> Self {
        Self {
            camera: scene.camera,
            glass: scene.glass.clone(),
            fresnel: scene.fresnel,
            holds_objects: (0..scene.glass.len())
                .map(|pi| super::prepare::holds_objects(scene, pi))
                .collect(),
            max_events,
            samples: (width, height),
        }
    }
}

/// A classification and the key it was made for, shared by the renderer that drew it and the
/// next view that keeps it.
pub struct KeptClassification {
    /// What it depends on.
    pub key: ClassificationKey,
    /// The classification.
    pub view: ViewClassification,
}

impl KeptClassification {
    /// `kept` where it was made for `key`, else `None`.
    pub fn reuse(kept: Option<Arc<Self>>, key: &ClassificationKey) -> Option<Arc<Self>> {
        kept.filter(|k| k.key == *key)
    }
}
