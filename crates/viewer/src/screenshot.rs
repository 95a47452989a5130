//! `--screenshot`: render a number of frames in the window, save a screenshot of the whole
//! window (eframe's own capture), and close. Beside the PNG, a JSON file records where the scene's
//! image lies in it (pixels) and what was rendered, so that a test can crop the image and compare
//! it with `vitreous render` of the same view. With `--orbit N` the run first turns the camera
//! N times, each turn as soon as the last view is shown (the viewer's preview while the view
//! moves, as a drag gives), and records the views shown per second, which the JSON also holds.
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use crate::error::ViewerError;

/// How a screenshot run ended.
#[derive(Clone, Debug, Default, PartialEq)]
pub enum Outcome {
    /// Still running.
    #[default]
    Running,
    /// Saved.
    Saved,
    /// Failed, with the reason.
    Failed(String),
}

/// A screenshot run.
pub struct Screenshot {
    /// The PNG to write.
    pub path: PathBuf,
    /// The scene's name (for the JSON).
    pub scene: String,
    frames: u32,
    counted: u32,
    requested: bool,
    outcome: Arc<Mutex<Outcome>>,
    /// The scripted orbit: the turns still to make, the turns made, and when the first was made.
    orbit: ScriptedOrbit,
}

/// The turns of a scripted orbit and their times.
#[derive(Clone, Debug, Default)]
struct ScriptedOrbit {
    turns: u32,
    made: u32,
    start: Option<std::time::Instant>,
    /// Seconds from the first turn to the last turned view shown.
    seconds: Option<f64>,
    /// Per turned view shown, the render thread's preparation and first frame, ms.
    prepare_ms: Vec<f64>,
    /// Per stage of the preparation, its milliseconds in each view.
    stages: std::collections::BTreeMap<&'static str, Vec<f64>>,
    frame_ms: Vec<f64>,
    /// Window frames (the UI's updates) from the first turn to the last turned view shown.
    ui_frames: u32,
}

/// A median for the JSON and the log: 0 where nothing was measured.
fn median(v: &[f64]) -> f64 {
    vitreous_render::stats::median(v).unwrap_or(0.0)
}

/// Radians of yaw per turn of a scripted orbit (half a degree: the small steps of a drag).
pub const ORBIT_STEP: f64 = 0.5 * std::f64::consts::PI / 180.0;

impl Screenshot {
    /// A run that saves `path` after `frames` frames of the prepared scene.
    pub fn new(path: PathBuf, scene: String, frames: u32) -> (Self, Arc<Mutex<Outcome>>) {
        let outcome = Arc::new(Mutex::new(Outcome::Running));
        (
            Self {
                path,
                scene,
                frames: frames.max(1),
                counted: 0,
                requested: false,
                outcome: outcome.clone(),
                orbit: ScriptedOrbit::default(),
            },
            outcome,
        )
    }

    /// Turns the camera `turns` times before the screenshot.
    pub fn with_orbit(mut self, turns: u32) -> Self {
        self.orbit.turns = turns;
        self
    }

    /// Whether the scripted orbit is still turning (the view is then drawn as while a drag moves
    /// it).
    pub fn orbiting(&self) -> bool {
        self.orbit.seconds.is_none() && self.orbit.turns > 0
    }

    /// A view was shown: its preparation's and first frame's milliseconds (counted for a turned
    /// view).
    pub fn record(&mut self, prepare_ms: f64, frame_ms: f64, stages: &[vitreous_render::gpu::laps::Lap]) {
        let o = &mut self.orbit;
        if o.made > 0 && o.seconds.is_none() {
            o.prepare_ms.push(prepare_ms);
            o.frame_ms.push(frame_ms);
            for l in stages {
                o.stages.entry(l.stage).or_default().push(l.ms);
            }
        }
    }

    /// The scripted orbit's next turn, radians of yaw, once the last view is shown (`ready`);
    /// `None` while a view is being prepared and once the orbit is done (its time then taken).
    pub fn turn(&mut self, ready: bool) -> Option<f64> {
        let o = &mut self.orbit;
        if !ready || o.seconds.is_some() || o.turns == 0 {
            return None;
        }
        if o.made == o.turns {
            let s = o.start.map_or(0.0, |t| t.elapsed().as_secs_f64());
            o.seconds = Some(s);
            eprintln!(
                "scripted orbit: {} views in {s:.2} s, {:.2} views a second (preparation {:.0} ms, \
                 first frame {:.0} ms: medians; {} window frames)",
                o.turns,
                o.turns as f64 / s.max(1e-9),
                median(&o.prepare_ms),
                median(&o.frame_ms),
                o.ui_frames
            );
            return None;
        }
        o.start.get_or_insert_with(std::time::Instant::now);
        o.made += 1;
        Some(ORBIT_STEP)
    }

    fn set(&self, o: Outcome) {
        if let Ok(mut g) = self.outcome.lock() {
            *g = o;
        }
    }

    /// Records a failure (the window then closes).
    pub fn fail(&mut self, why: &str) {
        self.set(Outcome::Failed(why.to_string()));
    }

    /// One frame: counts the frames once the scene is shown (`ready`), then asks for the capture;
    /// closes the window once it is saved or has failed. `image` is the scene image's rectangle
    /// in pixels: x, y, width, height.
    pub fn step(&mut self, ctx: &egui::Context, ready: bool, image: Option<[u32; 4]>) {
        let state = self.outcome.lock().map(|g| g.clone()).unwrap_or_default();
        if self.orbit.made > 0 && self.orbit.seconds.is_none() {
            self.orbit.ui_frames += 1;
        }
        if state != Outcome::Running {
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
            return;
        }
        // While a view is prepared the window waits for the render thread's report (which
        // repaints it): a window repainting meanwhile would take a core from the preparation.
        if ready || self.requested {
            ctx.request_repaint();
        }
        let Some(rect) = image.filter(|_| ready && !self.orbiting()) else {
            return;
        };
        self.counted += 1;
        if self.counted < self.frames || self.requested {
            return;
        }
        self.requested = true;
        let (path, scene, outcome, c) = (
            self.path.clone(),
            self.scene.clone(),
            self.outcome.clone(),
            ctx.clone(),
        );
        let orbit = self.orbit.clone();
        ctx.send_viewport_cmd(egui::ViewportCommand::Screenshot(egui::ScreenshotCallback::new(
            move |img| {
                let result = save(&path, &scene, &img, rect, &orbit);
                if let Ok(mut g) = outcome.lock() {
                    *g = match result {
                        Ok(()) => Outcome::Saved,
                        Err(e) => Outcome::Failed(e.to_string()),
                    };
                }
                c.request_repaint();
            },
        )));
    }
}

/// The JSON beside a screenshot.
pub fn sidecar(path: &std::path::Path) -> PathBuf {
    path.with_extension("json")
}

fn save(
    path: &std::path::Path,
    scene: &str,
    img: &egui::ColorImage,
    rect: [u32; 4],
    orbit: &ScriptedOrbit,
) -> Result<(), ViewerError> {
    let [w, h] = img.size;
    let rgba: Vec<u8> = img
        .pixels
        .iter()
        .flat_map(|c| c.to_srgba_unmultiplied())
        .collect();
    image::save_buffer(path, &rgba, w as u32, h as u32, image::ColorType::Rgba8).map_err(|source| {
        ViewerError::Image {
            path: path.to_path_buf(),
            source,
        }
    })?;
    let mut info = serde_json::json!({
        "scene": scene,
        "window": [w, h],
        "image": rect,
    });
    if let Some(seconds) = orbit.seconds {
        info["orbit"] = serde_json::json!({
            "views": orbit.turns,
            "seconds": seconds,
            "views_per_second": orbit.turns as f64 / seconds.max(1e-9),
            "prepare_ms_median": median(&orbit.prepare_ms),
            "frame_ms_median": median(&orbit.frame_ms),
            "window_frames": orbit.ui_frames,
            "stages_ms_median": orbit
                .stages
                .iter()
                .map(|(k, v)| (k.to_string(), serde_json::json!(median(v))))
                .collect::<serde_json::Map<_, _>>(),
        });
    }
    std::fs::write(sidecar(path), info.to_string()).map_err(ViewerError::io(sidecar(path)))
}
