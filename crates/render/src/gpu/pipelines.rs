//! The device's pipelines, compiled once per [`super::Gpu`] and shared by every renderer made on
//! it: a pipeline depends on the shader, its override constants and its target formats, never on
//! a scene or a camera, so a new view (or a new scene) compiles nothing already compiled.
use std::collections::HashMap;
use std::sync::{Arc, Mutex};

/// What names a pipeline: the shader and everything that varies its compilation, in words
/// (`classify.wgsl HAS_BOX=1 ...`).
pub type PipelineKey = String;

/// The pipelines compiled so far on one device.
#[derive(Clone, Default)]
pub struct PipelineCache {
    inner: Arc<Mutex<Cached>>,
}

#[derive(Default)]
struct Cached {
    compute: HashMap<PipelineKey, wgpu::ComputePipeline>,
    render: HashMap<PipelineKey, wgpu::RenderPipeline>,
    compiled: usize,
}

impl PipelineCache {
    /// The compute pipeline of `key`, compiled by `make` the first time.
    pub fn compute(
        &self,
        key: PipelineKey,
        make: impl FnOnce() -> wgpu::ComputePipeline,
    ) -> wgpu::ComputePipeline {
        if let Some(p) = self.lock().compute.get(&key) {
            return p.clone();
        }
        // Compiled outside the lock: another thread asking for another pipeline need not wait.
        let p = make();
        let mut c = self.lock();
        c.compiled += 1;
        c.compute.entry(key).or_insert(p).clone()
    }

    /// The render pipeline of `key`, compiled by `make` the first time.
    pub fn render(
        &self,
        key: PipelineKey,
        make: impl FnOnce() -> wgpu::RenderPipeline,
    ) -> wgpu::RenderPipeline {
        if let Some(p) = self.lock().render.get(&key) {
            return p.clone();
        }
        let p = make();
        let mut c = self.lock();
        c.compiled += 1;
        c.render.entry(key).or_insert(p).clone()
    }

    /// How many pipelines this device has compiled.
    pub fn compiled(&self) -> usize {
        self.lock().compiled
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Cached> {
        // A panic while holding the lock leaves the maps as they were: still usable.
        self.inner.lock().unwrap_or_else(|e| e.into_inner())
    }
}

/// A pipeline's key: the shader's name and its override constants.
pub fn key(shader: &str, constants: &[(&str, f64)]) -> PipelineKey {
    let mut k = shader.to_string();
    for (name, v) in constants {
        k.push_str(&format!(" {name}={v}"));
    }
    k
}
