//! The reference tracer for the current view, in the background: progress by rows, cancellable.
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::sync::mpsc::Receiver;

use vitreous_render::Scene;
use vitreous_render::reference::{TraceOptions, Traced, Tracer};

use crate::error::ViewerError;

/// A trace under way.
pub struct Trace {
    rows: Arc<AtomicU32>,
    cancel: Arc<AtomicBool>,
    height: u32,
    done: Receiver<Result<Option<Traced>, ViewerError>>,
}

impl Trace {
    /// Starts tracing `scene` at `width` x `height`, `spp x spp` samples per pixel; `wake` is
    /// called when it ends.
    pub fn start(
        scene: Arc<Scene>,
        width: u32,
        height: u32,
        spp: u32,
        wake: impl Fn() + Send + 'static,
    ) -> Self {
        let rows = Arc::new(AtomicU32::new(0));
        let cancel = Arc::new(AtomicBool::new(false));
        let (tx, done) = std::sync::mpsc::channel();
        let (r, c) = (rows.clone(), cancel.clone());
        std::thread::Builder::new()
            .name("vitreous reference".into())
            .spawn(move || {
                let opts = TraceOptions {
                    width,
                    height,
                    spp,
                    ..TraceOptions::default()
                };
                let out = Tracer::new(&scene, opts)
                    .map_err(ViewerError::from)
                    .map(|t| t.render_watched(&r, &c));
                let _ = tx.send(out);
                wake();
            })
            .ok();
        Self {
            rows,
            cancel,
            height,
            done,
        }
    }

    /// The share of the rows traced.
    pub fn progress(&self) -> f32 {
        self.rows.load(Ordering::Relaxed) as f32 / self.height.max(1) as f32
    }

    /// Asks the trace to stop.
    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::Relaxed);
    }

    /// The result once the trace has ended: `Ok(None)` when it was cancelled.
    pub fn finished(&self) -> Option<Result<Option<Traced>, ViewerError>> {
        self.done.try_recv().ok()
    }
}
