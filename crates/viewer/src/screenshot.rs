//! `--screenshot`: render a number of frames in the window, save a screenshot of the whole
//! window (eframe's own capture), and close. Beside the PNG, a JSON file records where the scene's
//! image lies in it (pixels) and what was rendered, so that a test can crop the image and compare
//! it with `vitreous render` of the same view.
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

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
}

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
            },
            outcome,
        )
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
        if state != Outcome::Running {
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
            return;
        }
        ctx.request_repaint();
        let Some(rect) = image.filter(|_| ready) else {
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
        ctx.send_viewport_cmd(egui::ViewportCommand::Screenshot(egui::ScreenshotCallback::new(
            move |img| {
                let result = save(&path, &scene, &img, rect);
                if let Ok(mut g) = outcome.lock() {
                    *g = match result {
                        Ok(()) => Outcome::Saved,
                        Err(e) => Outcome::Failed(e),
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

fn save(path: &std::path::Path, scene: &str, img: &egui::ColorImage, rect: [u32; 4]) -> Result<(), String> {
    let [w, h] = img.size;
    let rgba: Vec<u8> = img
        .pixels
        .iter()
        .flat_map(|c| c.to_srgba_unmultiplied())
        .collect();
    image::save_buffer(path, &rgba, w as u32, h as u32, image::ColorType::Rgba8)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    let info = serde_json::json!({
        "scene": scene,
        "window": [w, h],
        "image": rect,
    });
    std::fs::write(sidecar(path), info.to_string()).map_err(|e| format!("{}: {e}", sidecar(path).display()))
}
