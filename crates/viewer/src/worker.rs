//! The render thread: it owns the prepared scene (a [`Renderer`] and its [`Presenter`]) and does
//! the GPU work off the UI thread, on the UI's own device. A new view replaces the one being
//! prepared: of the preparations queued, only the latest runs.
use std::sync::Arc;
use std::sync::mpsc::{Receiver, Sender, TryRecvError};

use vitreous_render::Scene;
use vitreous_render::gpu::render::{RenderOptions, Renderer, SlotInfo, Timing};
use vitreous_render::gpu::{Gpu, Presenter, prepare};

use crate::error::ViewerError;

/// A view to prepare.
#[derive(Clone)]
pub struct Job {
    /// Counts the jobs; a report names the job it answers.
    pub generation: u64,
    /// The scene, its camera the view's.
    pub scene: Arc<Scene>,
    /// How to render.
    pub opts: RenderOptions,
    /// A view while the camera moves: the class shares are not read back (a read-back of the
    /// class map and a pass over it, 0.3 s a view at 900 x 750 on lavapipe).
    pub preview: bool,
}

/// What the UI asks of the render thread.
pub enum Command {
    /// Prepare and draw a view.
    Prepare(Job),
    /// Show these slots' layers (per slot), draw and present again.
    Visible(Vec<bool>),
    /// Mix this much of the class map into the presented image.
    Overlay(f32),
    /// Each drawn class's contribution alone (the layer gallery).
    Layers,
    /// Read the presented image back, without the class map (to compare it with the reference).
    ReadBack,
}

/// A prepared view, as the UI shows it.
pub struct Prepared {
    /// The job it answers.
    pub generation: u64,
    /// A view while the camera moved (see [`Job::preview`]).
    pub preview: bool,
    /// The presented texture's view (RGBA8, gamma-encoded).
    pub view: wgpu::TextureView,
    /// Its size.
    pub size: (u32, u32),
    /// The slots (the direct view, the classes, the background).
    pub slots: Vec<SlotInfo>,
    /// Per slot, its share of the samples and its mean weight.
    pub shares: Vec<(f64, f64)>,
    /// Every kept class: id, label, triangles, solved on the GPU, drawn.
    pub classes: Vec<vitreous_render::gpu::render::ClassRow>,
    /// The classes the listing prunes, with the reason.
    pub pruned: Vec<(String, String)>,
    /// What the renderer leaves out.
    pub left_out: Vec<String>,
    /// The shaders a frame runs.
    pub shaders: Vec<String>,
    /// Triangles after tessellation.
    pub triangles: usize,
    /// The preparation's milliseconds.
    pub prepare_ms: f64,
    /// The preparation by stage (`Renderer::prepare_stages`).
    pub stages: Vec<vitreous_render::gpu::laps::Lap>,
    /// The first frame's times.
    pub timing: Timing,
}

/// What the render thread reports.
pub enum Report {
    /// A view is ready.
    Ready(Box<Prepared>),
    /// A job failed.
    Failed {
        /// The job.
        generation: u64,
        /// Why.
        error: ViewerError,
    },
    /// A frame was drawn again (after a change of the visible layers).
    Drawn(Timing),
    /// The layer gallery: label, id, RGBA8 of the output size.
    Layers(Vec<(String, u32, Vec<u8>)>, (u32, u32)),
    /// The presented image, RGBA8.
    Image(Vec<u8>, (u32, u32)),
}

struct Current {
    renderer: Renderer,
    presenter: Presenter,
    overlay: f32,
}

/// Starts the render thread on `gpu`; `wake` is called after each report (to repaint the UI).
pub fn spawn(gpu: Gpu, wake: impl Fn() + Send + 'static) -> (Sender<Command>, Receiver<Report>) {
    let (tx, rx) = std::sync::mpsc::channel::<Command>();
    let (rtx, rrx) = std::sync::mpsc::channel::<Report>();
    std::thread::Builder::new()
        .name("vitreous render".into())
        .spawn(move || {
            let mut current: Option<Current> = None;
            let mut overlay = 0.0f32;
            while let Ok(first) = rx.recv() {
                let mut queue = vec![first];
                loop {
                    match rx.try_recv() {
                        Ok(c) => queue.push(c),
                        Err(TryRecvError::Empty) => break,
                        Err(TryRecvError::Disconnected) => return,
                    }
                }
                // Only the latest preparation runs, and what was asked of the views before it
                // is moot.
                let start = queue
                    .iter()
                    .rposition(|c| matches!(c, Command::Prepare(_)))
                    .unwrap_or(0);
                for c in queue.drain(..).skip(start) {
                    let report = run(&gpu, &mut current, &mut overlay, c);
                    if let Some(r) = report {
                        if rtx.send(r).is_err() {
                            return;
                        }
                        wake();
                    }
                }
            }
        })
        .ok();
    (tx, rrx)
}

fn run(gpu: &Gpu, current: &mut Option<Current>, overlay: &mut f32, c: Command) -> Option<Report> {
    match c {
        Command::Prepare(job) => {
            let generation = job.generation;
            Some(match prepare_view(gpu, current, job, *overlay) {
                Ok(prepared) => Report::Ready(Box::new(prepared)),
                Err(error) => Report::Failed { generation, error },
            })
        }
        Command::Overlay(o) => {
            *overlay = o;
            let cur = current.as_mut()?;
            cur.overlay = o;
            cur.presenter.run(gpu, o).err().map(|e| Report::Failed {
                generation: 0,
                error: e.into(),
            })
        }
        Command::Visible(v) => {
            let cur = current.as_mut()?;
            for (s, on) in v.into_iter().enumerate() {
                cur.renderer.set_visible(s as u32, on);
            }
            let drawn = cur
                .renderer
                .frame(gpu)
                .and_then(|t| cur.presenter.run(gpu, cur.overlay).map(|_| t));
            Some(match drawn {
                Ok(t) => Report::Drawn(t),
                Err(e) => Report::Failed {
                    generation: 0,
                    error: e.into(),
                },
            })
        }
        Command::Layers => {
            let cur = current.as_ref()?;
            Some(match cur.renderer.layers(gpu) {
                Ok(layers) => Report::Layers(
                    layers
                        .into_iter()
                        .map(|(slot, rgba)| (slot.label, slot.id, rgba))
                        .collect(),
                    cur.renderer.size(),
                ),
                Err(e) => Report::Failed {
                    generation: 0,
                    error: e.into(),
                },
            })
        }
        Command::ReadBack => {
            let cur = current.as_ref()?;
            // The image itself, without the class map mixed in.
            let read = || -> Result<Vec<u8>, vitreous_render::gpu::GpuError> {
                if cur.overlay > 0.0 {
                    cur.presenter.run(gpu, 0.0)?;
                    let rgba = cur.presenter.read(gpu)?;
                    cur.presenter.run(gpu, cur.overlay)?;
                    return Ok(rgba);
                }
                cur.presenter.read(gpu)
            };
            Some(match read() {
                Ok(rgba) => Report::Image(rgba, cur.renderer.size()),
                Err(e) => Report::Failed {
                    generation: 0,
                    error: e.into(),
                },
            })
        }
    }
}

/// Prepares the job's view: on the current renderer where the options are the same (a moved
/// camera or an edited scene keeps the pipelines, the textures and the targets, and so the
/// presenter), else on a new one.
fn prepare_view(
    gpu: &Gpu,
    current: &mut Option<Current>,
    job: Job,
    overlay: f32,
) -> Result<Prepared, ViewerError> {
    let scene = &job.scene;
    let pruned = prepare::pruned_classes(scene, job.opts.max_events)?;
    let same_options = current
        .as_ref()
        .is_some_and(|c| c.renderer.options() == &job.opts);
    let reuse = if same_options { current.take() } else { None };
    let cur = match reuse {
        Some(mut cur) => {
            // The presenter follows the new view (its class palette, its targets).
            let moved = cur
                .renderer
                .set_scene(gpu, scene)
                .and_then(|()| cur.presenter.follow(gpu, &cur.renderer));
            if let Err(e) = moved {
                // The renderer keeps its last view (or, had the presenter failed, the new one).
                *current = Some(cur);
                return Err(e.into());
            }
            cur
        }
        None => {
            // The current view stays until the new one is made.
            let made = Renderer::new(gpu, scene, &job.opts)
                .and_then(|renderer| Ok((Presenter::new(gpu, &renderer)?, renderer)));
            match made {
                Ok((presenter, renderer)) => Current {
                    renderer,
                    presenter,
                    overlay,
                },
                Err(e) => return Err(e.into()),
            }
        }
    };
    let cur = current.insert(Current { overlay, ..cur });
    let renderer = &cur.renderer;
    let timing = renderer.frame(gpu)?;
    cur.presenter.run(gpu, overlay)?;
    let shares = if job.preview {
        Vec::new()
    } else {
        renderer.shares(gpu)?
    };
    Ok(Prepared {
        generation: job.generation,
        preview: job.preview,
        view: cur.presenter.view().clone(),
        size: renderer.size(),
        slots: renderer.slots(),
        shares,
        classes: renderer.classes().to_vec(),
        pruned,
        left_out: renderer.left_out().to_vec(),
        shaders: renderer.shaders().to_vec(),
        triangles: renderer.triangles(),
        prepare_ms: renderer.prepare_ms(),
        stages: renderer.prepare_stages(),
        timing,
    })
}
