//! The viewer's window: the image, the side panel, the class list, the reference, the status bar.
use std::collections::HashSet;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::mpsc::{Receiver, Sender};
use std::time::Instant;

use egui::{Color32, RichText};
use glam::DVec3;
use vitreous_render::gpu::render::{RenderOptions, Timing};
use vitreous_render::{Scene, assets, classmap, compare};

use crate::error::ViewerError;
use crate::files::{self, Browser};
use crate::glass_edit::{Edit, PRESETS};
use crate::orbit::Orbit;
use crate::reference::Trace;
use crate::screenshot::Screenshot;
use crate::settings::{Fresnel, Settings, Solve};
use crate::worker::{self, Command, Job, Prepared, Report};

/// What the central area shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum View {
    /// Our image (with the class map mixed in by the overlay setting).
    Image,
    /// Our image and the reference side by side.
    SideBySide,
    /// The FLIP error of our image against the reference.
    Flip,
}

/// What a render depends on: when it changes, the view is prepared again.
#[derive(Clone, Debug, PartialEq)]
struct Want {
    size: (u32, u32),
    eye: [u64; 3],
    forward: [u64; 3],
    edits: u64,
    fresnel: Fresnel,
    max_events: usize,
    tolerance: u64,
    mode: Solve,
    supersample: u32,
    /// The cheaper image drawn while the view moves.
    preview: bool,
}

/// The reference image and what it was traced for.
struct Reference {
    texture: egui::TextureHandle,
    rgba: Vec<u8>,
    size: (u32, u32),
    want: Want,
    seconds: f64,
}

/// The viewer.
pub struct App {
    /// The adapter is a CPU (lavapipe, llvmpipe): no animation while work is pending (see
    /// [`App::busy`]).
    software: bool,
    settings: Settings,
    settings_path: Option<PathBuf>,
    saved: Settings,
    adapter: String,
    render_state: egui_wgpu::RenderState,
    tx: Sender<Command>,
    rx: Receiver<Report>,
    /// The scene as loaded, and its source's name.
    base: Scene,
    source: String,
    /// The scene as edited (its camera replaced by the orbit's when the user moved).
    edits: Vec<Edit>,
    edit_error: Option<ViewerError>,
    edit_count: u64,
    orbit: Option<Orbit>,
    home: Orbit,
    bounds: (DVec3, f64),
    generation: u64,
    sent: Option<Want>,
    pending: bool,
    shown: Option<Box<Prepared>>,
    texture: Option<egui::TextureId>,
    timing: Timing,
    hidden: HashSet<String>,
    view: View,
    trace: Option<(Trace, Want, Instant)>,
    reference: Option<Reference>,
    ours: Option<(Vec<u8>, (u32, u32))>,
    flip: Option<(egui::TextureHandle, f64)>,
    gallery: Option<Vec<(String, u32, egui::TextureHandle)>>,
    gallery_open: bool,
    browser: Option<Browser>,
    message: Option<(String, bool)>,
    /// Glass faces in the plane of an opaque surface (drawn by rounding), in words; kept apart
    /// from `message`, which the next frame clears, and checked again after every edit.
    coplanar: Option<String>,
    ui_ms: f64,
    interacting: bool,
    screenshot: Option<Screenshot>,
    image_rect_px: Option<[u32; 4]>,
}

fn bits(v: DVec3) -> [u64; 3] {
    [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()]
}

/// The centre and the radius of what a scene holds (meshes and glass).
fn bounds(scene: &Scene) -> (DVec3, f64) {
    let mut lo = DVec3::splat(f64::INFINITY);
    let mut hi = DVec3::splat(f64::NEG_INFINITY);
    for p in scene.meshes.iter().flat_map(|m| &m.positions) {
        lo = lo.min(*p);
        hi = hi.max(*p);
    }
    if !lo.is_finite() || !hi.is_finite() {
        return (scene.camera.eye + scene.camera.forward, 1.0);
    }
    let c = 0.5 * (lo + hi);
    (c, (0.5 * (hi - lo).length()).max(1e-6))
}

impl App {
    /// A viewer on eframe's device, opening `scene` (else the saved one, else the default).
    pub fn new(
        cc: &eframe::CreationContext<'_>,
        scene: Option<String>,
        screenshot: Option<Screenshot>,
        overlay: Option<f32>,
    ) -> Result<Self, ViewerError> {
        let rs = cc.wgpu_render_state.clone().ok_or(ViewerError::NoRenderer)?;
        let info = rs.adapter.get_info();
        let adapter = format!("{} ({:?}, {:?})", info.name, info.backend, info.device_type);
        let software = info.device_type == wgpu::DeviceType::Cpu;
        let gpu = vitreous_render::gpu::Gpu::from_parts(rs.device.clone(), rs.queue.clone(), info);
        let ctx = cc.egui_ctx.clone();
        let (tx, rx) = worker::spawn(gpu, move || ctx.request_repaint());
        // A screenshot run is reproducible: it neither reads nor writes the saved settings.
        let settings_path = if screenshot.is_some() {
            None
        } else {
            Settings::path()
        };
        let (mut settings, warning) = settings_path
            .as_deref()
            .map_or((Settings::default(), None), Settings::load);
        if let Some(s) = scene {
            settings.scene = s;
        }
        if let Some(o) = overlay {
            settings.overlay = o.clamp(0.0, 1.0);
        }
        let _ = tx.send(Command::Overlay(settings.overlay));
        let (base, source, load_error) = match assets::open(&settings.scene) {
            Ok(s) => (s, settings.scene.clone(), None),
            Err(e) => {
                let name = assets::DEFAULT_SCENE.to_string();
                let s = assets::builtin(&name)?;
                settings.scene = name.clone();
                (s, name, Some(e))
            }
        };
        let load_error = match (&screenshot, load_error) {
            // A screenshot of another scene than the one asked for would be a wrong answer.
            (Some(_), Some(e)) => return Err(e.into()),
            (_, e) => e.map(|e| e.to_string()),
        };
        let mut app = Self {
            saved: settings.clone(),
            settings,
            settings_path,
            adapter,
            software,
            render_state: rs,
            tx,
            rx,
            edits: Vec::new(),
            edit_error: None,
            edit_count: 0,
            orbit: None,
            home: Orbit::from_camera(&base.camera, DVec3::ZERO, 1.0),
            bounds: (DVec3::ZERO, 1.0),
            base,
            source,
            generation: 0,
            sent: None,
            pending: false,
            shown: None,
            texture: None,
            timing: Timing::default(),
            hidden: HashSet::new(),
            view: View::Image,
            trace: None,
            reference: None,
            ours: None,
            flip: None,
            gallery: None,
            gallery_open: false,
            browser: None,
            message: load_error.or(warning).map(|m| (m, true)),
            coplanar: None,
            ui_ms: 0.0,
            interacting: false,
            screenshot,
            image_rect_px: None,
        };
        app.reset_scene();
        app.check_coplanar();
        Ok(app)
    }

    fn reset_scene(&mut self) {
        self.undo_edits();
        self.edit_error = None;
        self.edit_count += 1;
        self.bounds = bounds(&self.base);
        self.home = Orbit::from_camera(&self.base.camera, self.bounds.0, 1e-3 * self.bounds.1);
        self.orbit = None;
        self.hidden.clear();
        self.reference = None;
        self.flip = None;
        self.gallery = None;
    }

    fn open(&mut self, what: &str) {
        match assets::open_noted(what) {
            Ok(vitreous_render::Loaded {
                scene: s,
                mut notes,
                framed,
            }) => {
                // Glass from a material, a camera framed for a file without one: said, as notes.
                notes.extend(framed);
                self.message = (!notes.is_empty()).then(|| (notes.join("; "), false));
                self.base = s;
                self.source = what.to_string();
                self.settings.scene = what.to_string();
                self.reset_scene();
                self.check_coplanar();
            }
            Err(e) => self.message = Some((e.to_string(), true)),
        }
    }

    /// A glass face in an opaque surface's plane is drawn by rounding: said, not refused (the scene
    /// with its edits).
    fn check_coplanar(&mut self) {
        let found = self.scene().map(|s| s.coplanar_faces()).unwrap_or_default();
        let words: Vec<String> = found.iter().map(|c| c.to_string()).collect();
        self.coplanar = (!words.is_empty()).then(|| words.join("; "));
    }

    /// Each glass primitive's values as loaded.
    fn undo_edits(&mut self) {
        self.edits = self.base.glass.iter().map(|g| Edit::of(&g.primitive)).collect();
    }

    /// The scene to render: the edits applied, the view's camera.
    fn scene(&self) -> Result<Scene, ViewerError> {
        let mut s = self.base.clone();
        s.fresnel = self.settings.fresnel.model();
        for (g, e) in s.glass.iter_mut().zip(&self.edits) {
            g.primitive = e.apply(&g.primitive).map_err(|reason| ViewerError::Glass {
                glass: g.name.clone(),
                reason,
            })?;
        }
        if let Some(o) = &self.orbit {
            s.camera = o.camera();
        }
        if let Some(g) = s
            .glass
            .iter()
            .find(|g| g.primitive.glass().contains(s.camera.eye))
        {
            return Err(ViewerError::CameraInside(g.name.clone()));
        }
        Ok(s)
    }

    fn want(&self, size: (u32, u32), scene: &Scene) -> Want {
        let st = &self.settings;
        Want {
            size,
            eye: bits(scene.camera.eye),
            forward: bits(scene.camera.forward),
            edits: self.edit_count,
            fresnel: st.fresnel,
            max_events: st.max_events,
            tolerance: st.tolerance.to_bits(),
            mode: st.mode,
            supersample: st.supersample,
            preview: self.interacting,
        }
    }

    fn options(&self, size: (u32, u32)) -> RenderOptions {
        let st = &self.settings;
        RenderOptions {
            width: size.0,
            height: size.1,
            // While the view moves, a cheaper image (half the resolution, one sample per pixel,
            // a coarser tessellation: fewer vertices to solve, its tolerance in the preview's
            // pixels, 2 of the full image's at least); the full one when it stops.
            supersample: if self.interacting { 1 } else { st.supersample },
            tolerance: Some(if self.interacting {
                (2.0 * st.tolerance).max(1.0)
            } else {
                st.tolerance
            }),
            mode: st.mode.mode(),
            max_events: st.max_events,
            ..RenderOptions::default()
        }
    }

    fn request(&mut self, size: (u32, u32)) {
        let scene = match self.scene() {
            Ok(s) => s,
            Err(e) => {
                self.edit_error = Some(e);
                return;
            }
        };
        self.edit_error = None;
        let want = self.want(size, &scene);
        if self.sent.as_ref() == Some(&want) {
            return;
        }
        self.generation += 1;
        let job = Job {
            generation: self.generation,
            scene: Arc::new(scene),
            opts: self.options(size),
            preview: self.interacting,
        };
        if self.tx.send(Command::Prepare(job)).is_ok() {
            self.sent = Some(want);
            self.pending = true;
        }
    }

    fn visible_mask(&self, p: &Prepared) -> Vec<bool> {
        p.slots
            .iter()
            .map(|s| s.active && !self.hidden.contains(&s.label))
            .collect()
    }

    fn reports(&mut self, ctx: &egui::Context) {
        while let Ok(r) = self.rx.try_recv() {
            match r {
                Report::Ready(p) => {
                    if p.generation == self.generation {
                        self.pending = false;
                    }
                    let mut renderer = self.render_state.renderer.write();
                    let id = match self.texture {
                        Some(id) => {
                            renderer.update_egui_texture_from_wgpu_texture(
                                &self.render_state.device,
                                &p.view,
                                wgpu::FilterMode::Nearest,
                                id,
                            );
                            id
                        }
                        None => renderer.register_native_texture(
                            &self.render_state.device,
                            &p.view,
                            wgpu::FilterMode::Nearest,
                        ),
                    };
                    drop(renderer);
                    self.texture = Some(id);
                    self.timing = p.timing;
                    let mask = self.visible_mask(&p);
                    if mask.iter().zip(&p.slots).any(|(m, s)| *m != s.visible) {
                        let _ = self.tx.send(Command::Visible(mask));
                    }
                    self.ours = None;
                    self.flip = None;
                    self.gallery = None;
                    if let Some(s) = &mut self.screenshot {
                        s.record(p.prepare_ms, p.timing.wall_ms, &p.stages);
                    }
                    self.shown = Some(p);
                    if self.message.as_ref().is_some_and(|m| !m.1) {
                        self.message = None;
                    }
                }
                Report::Failed { generation, error } => {
                    let message = error.to_string();
                    if generation == self.generation || generation == 0 {
                        self.pending = false;
                    }
                    if let Some(s) = &mut self.screenshot {
                        s.fail(&message);
                        ctx.send_viewport_cmd(egui::ViewportCommand::Close);
                    }
                    self.message = Some((message, true));
                }
                Report::Drawn(t) => self.timing = t,
                Report::Layers(layers, (w, h)) => {
                    self.gallery = Some(
                        layers
                            .into_iter()
                            .map(|(label, id, rgba)| {
                                let img =
                                    egui::ColorImage::from_rgba_unmultiplied([w as usize, h as usize], &rgba);
                                let t = ctx.load_texture(
                                    format!("layer {label}"),
                                    img,
                                    egui::TextureOptions::LINEAR,
                                );
                                (label, id, t)
                            })
                            .collect(),
                    );
                }
                Report::Image(rgba, size) => {
                    self.ours = Some((rgba, size));
                    self.compare(ctx);
                }
            }
        }
    }

    /// FLIP of our image against the reference, where both are of the same view.
    fn compare(&mut self, ctx: &egui::Context) {
        let (Some((ours, size)), Some(r)) = (&self.ours, &self.reference) else {
            return;
        };
        if *size != r.size {
            self.message = Some(("the reference is of another size; trace it again".into(), false));
            return;
        }
        let (w, h) = *size;
        match compare::compare(
            compare::Rgba8::new(&r.rgba, w, h),
            compare::Rgba8::new(ours, w, h),
        ) {
            Ok(c) => {
                let heat = c.flip.heatmap();
                let img = egui::ColorImage::from_rgba_unmultiplied([size.0 as usize, size.1 as usize], &heat);
                let t = ctx.load_texture("flip", img, egui::TextureOptions::NEAREST);
                self.flip = Some((t, c.flip_mean));
            }
            Err(e) => self.message = Some((e.to_string(), true)),
        }
    }

    fn poll_trace(&mut self, ctx: &egui::Context) {
        let Some((trace, want, started)) = &self.trace else {
            return;
        };
        match trace.finished() {
            None => ctx.request_repaint_after(std::time::Duration::from_millis(100)),
            Some(Ok(Some(t))) => {
                let rgba = t.rgba8();
                let img =
                    egui::ColorImage::from_rgba_unmultiplied([t.width as usize, t.height as usize], &rgba);
                let texture = ctx.load_texture("reference", img, egui::TextureOptions::NEAREST);
                self.reference = Some(Reference {
                    texture,
                    rgba,
                    size: (t.width, t.height),
                    want: want.clone(),
                    seconds: started.elapsed().as_secs_f64(),
                });
                self.trace = None;
                if self.view == View::Image {
                    self.view = View::SideBySide;
                }
                let _ = self.tx.send(Command::ReadBack);
            }
            Some(Ok(None)) => {
                self.trace = None;
                self.message = Some(("the reference trace was cancelled".into(), false));
            }
            Some(Err(e)) => {
                self.trace = None;
                self.message = Some((e.to_string(), true));
            }
        }
    }

    fn start_trace(&mut self, ctx: &egui::Context) {
        let Some(p) = &self.shown else {
            return;
        };
        let scene = match self.scene() {
            Ok(s) => s,
            Err(e) => {
                self.message = Some((e.to_string(), true));
                return;
            }
        };
        let want = self.want(p.size, &scene);
        let c = ctx.clone();
        let trace = Trace::start(Arc::new(scene), p.size.0, p.size.1, 2, move || {
            c.request_repaint()
        });
        self.trace = Some((trace, want, Instant::now()));
    }

    fn menu(&mut self, ui: &mut egui::Ui) {
        egui::MenuBar::new().ui(ui, |ui| {
            ui.menu_button("File", |ui| {
                if ui.button("Open...").clicked() {
                    // The folder of the scene open, if it is a file, else the working folder.
                    let dir = std::path::Path::new(&self.source)
                        .parent()
                        .filter(|d| d.is_dir() && !d.as_os_str().is_empty())
                        .map(std::path::Path::to_path_buf)
                        .or_else(|| std::env::current_dir().ok())
                        .unwrap_or_else(|| PathBuf::from("."));
                    self.browser = Some(Browser::new(dir));
                    ui.close();
                }
                if ui.button("Quit").clicked() {
                    ui.ctx().send_viewport_cmd(egui::ViewportCommand::Close);
                }
            });
            ui.menu_button("Scenes", |ui| {
                for (name, about) in assets::SCENES {
                    if ui.button(*name).on_hover_text(*about).clicked() {
                        self.open(name);
                        ui.close();
                    }
                }
            });
            ui.menu_button("View", |ui| {
                if ui.button("Reset view (R)").clicked() {
                    self.orbit = None;
                    ui.close();
                }
                ui.checkbox(&mut self.settings.side_panel, "Side panel");
                if ui.button("Layer gallery").clicked() {
                    self.gallery_open = true;
                    if self.gallery.is_none() {
                        let _ = self.tx.send(Command::Layers);
                    }
                    ui.close();
                }
            });
        });
    }

    fn side_panel(&mut self, ui: &mut egui::Ui, ctx: &egui::Context) {
        egui::ScrollArea::vertical()
            .auto_shrink([false, false])
            .show(ui, |ui| {
                ui.heading("Scene");
                let mut pick: Option<String> = None;
                egui::ComboBox::from_id_salt("scene")
                    .selected_text(&self.source)
                    .show_ui(ui, |ui| {
                        for (name, about) in assets::SCENES {
                            if ui
                                .selectable_label(self.source == *name, *name)
                                .on_hover_text(*about)
                                .clicked()
                            {
                                pick = Some(name.to_string());
                            }
                        }
                    });
                if let Some(p) = pick {
                    self.open(&p);
                }
                ui.separator();
                ui.heading("Glass");
                let mut changed = false;
                for (gi, g) in self.base.glass.iter().enumerate() {
                    let Some(e) = self.edits.get_mut(gi) else {
                        continue;
                    };
                    egui::CollapsingHeader::new(&g.name)
                        .default_open(gi == 0)
                        .show(ui, |ui| {
                            ui.horizontal(|ui| {
                                ui.label("IOR");
                                changed |= ui
                                    .add(egui::Slider::new(&mut e.ior, 1.0..=3.0).max_decimals(3))
                                    .changed();
                            });
                            ui.horizontal_wrapped(|ui| {
                                for (name, n) in PRESETS {
                                    if ui.selectable_label(e.ior == *n, format!("{name} {n}")).clicked() {
                                        e.ior = *n;
                                        changed = true;
                                    }
                                }
                            });
                            for (k, name) in Edit::names(&g.primitive).iter().enumerate() {
                                ui.horizontal(|ui| {
                                    ui.label(*name);
                                    changed |= ui
                                        .add(
                                            egui::DragValue::new(&mut e.dims[k]).speed(0.01).range(0.0..=1e6),
                                        )
                                        .changed();
                                });
                            }
                        });
                }
                if ui.button("Undo the edits").clicked() {
                    self.undo_edits();
                    changed = true;
                }
                if changed {
                    self.edit_count += 1;
                    self.check_coplanar();
                }
                if let Some(e) = &self.edit_error {
                    ui.colored_label(Color32::LIGHT_RED, e.to_string());
                }
                ui.separator();
                ui.heading("Rendering");
                let st = &mut self.settings;
                egui::ComboBox::from_label("Fresnel")
                    .selected_text(st.fresnel.name())
                    .show_ui(ui, |ui| {
                        for f in Fresnel::ALL {
                            ui.selectable_value(&mut st.fresnel, f, f.name());
                        }
                    });
                ui.add(egui::Slider::new(&mut st.max_events, 1..=8).text("largest number of events"));
                ui.add(
                    egui::Slider::new(&mut st.tolerance, 0.1..=8.0)
                        .logarithmic(true)
                        .text("tolerance (px)"),
                );
                ui.horizontal(|ui| {
                    ui.label("solve");
                    ui.radio_value(&mut st.mode, Solve::Compute, "compute pass");
                    ui.radio_value(&mut st.mode, Solve::Vertex, "vertex shader");
                });
                ui.add(egui::Slider::new(&mut st.supersample, 1..=4).text("supersampling"));
                ui.add(egui::Slider::new(&mut st.resolution_divisor, 1..=4).text("resolution divisor"));
                let before = st.overlay;
                ui.add(egui::Slider::new(&mut st.overlay, 0.0..=1.0).text("class map"));
                if st.overlay != before {
                    let _ = self.tx.send(Command::Overlay(self.settings.overlay));
                }
                ui.separator();
                self.reference_ui(ui, ctx);
                ui.separator();
                self.classes_ui(ui);
            });
    }

    fn reference_ui(&mut self, ui: &mut egui::Ui, ctx: &egui::Context) {
        ui.heading("Reference");
        if let Some((t, _, _)) = &self.trace {
            ui.add(egui::ProgressBar::new(t.progress()).show_percentage());
            if ui.button("Cancel").clicked() {
                t.cancel();
            }
        } else if ui
            .button("Trace the reference")
            .on_hover_text("the exact CPU tracer, 2 x 2 samples per pixel, for this view")
            .clicked()
        {
            self.start_trace(ctx);
        }
        if let Some(r) = &self.reference {
            let current = self.sent.as_ref().is_some_and(|w| {
                // The same view, whatever its samples.
                let mut w = w.clone();
                w.supersample = r.want.supersample;
                w.preview = r.want.preview;
                w == r.want
            });
            ui.label(format!(
                "traced in {:.1} s{}",
                r.seconds,
                if current { "" } else { " (for another view)" }
            ));
            ui.horizontal(|ui| {
                ui.radio_value(&mut self.view, View::Image, "ours");
                ui.radio_value(&mut self.view, View::SideBySide, "side by side");
                ui.radio_value(&mut self.view, View::Flip, "FLIP");
            });
            if let Some((_, mean)) = &self.flip {
                ui.label(format!("mean FLIP {mean:.4}"));
            }
        }
    }

    fn classes_ui(&mut self, ui: &mut egui::Ui) {
        ui.heading("Path classes");
        let Some(p) = &self.shown else {
            ui.weak("preparing...");
            return;
        };
        let mut toggled = false;
        // Columns at least as wide as their usual text, so that new shares do not resize them
        // (a resized grid asks egui for another window frame).
        egui::Grid::new("classes")
            .striped(true)
            .min_col_width(52.0)
            .show(ui, |ui| {
                ui.label("");
                ui.label("class");
                ui.label("pixels");
                ui.label("weight");
                ui.end_row();
                for s in &p.slots {
                    if !s.active {
                        continue;
                    }
                    let mut on = !self.hidden.contains(&s.label);
                    if ui.checkbox(&mut on, "").changed() {
                        toggled = true;
                        if on {
                            self.hidden.remove(&s.label);
                        } else {
                            self.hidden.insert(s.label.clone());
                        }
                    }
                    let c = classmap::color(s.id);
                    ui.horizontal(|ui| {
                        let (r, _) = ui.allocate_exact_size(egui::vec2(10.0, 10.0), egui::Sense::hover());
                        ui.painter()
                            .rect_filled(r, 2.0, Color32::from_rgb(c[0], c[1], c[2]));
                        // A fixed width: the longest labels would widen the panel past the window.
                        ui.add_sized([200.0, 14.0], egui::Label::new(&s.label).truncate())
                            .on_hover_text(&s.label);
                    });
                    // A preview (the view moving) has no shares: a dash, not a zero.
                    match p.shares.get(s.slot as usize) {
                        Some((share, weight)) => {
                            ui.label(format!("{:.1} %", 100.0 * share));
                            ui.label(format!("{weight:.3}"));
                        }
                        None => {
                            ui.label("-");
                            ui.label("-");
                        }
                    }
                    ui.end_row();
                }
            });
        if toggled {
            let mask = self.visible_mask(p);
            let _ = self.tx.send(Command::Visible(mask));
        }
        let unseen: Vec<&str> = p
            .classes
            .iter()
            .filter(|c| !c.drawn)
            .map(|c| c.label.as_str())
            .collect();
        // Its id is its own, not its text's: the count changes from view to view.
        egui::CollapsingHeader::new(format!("pruned and unseen ({})", p.pruned.len() + unseen.len()))
            .id_salt("pruned and unseen")
            .show(ui, |ui| {
                for (label, why) in &p.pruned {
                    ui.label(RichText::new(label).monospace());
                    ui.weak(format!("  {why}"));
                }
                for label in unseen {
                    ui.label(RichText::new(label).monospace());
                    ui.weak("  no eye ray of this view takes it");
                }
            });
        egui::CollapsingHeader::new("left out and shaders").show(ui, |ui| {
            for l in &p.left_out {
                ui.weak(l);
            }
            for s in &p.shaders {
                ui.label(RichText::new(s).monospace());
            }
        });
    }

    fn status_bar(&self, ui: &mut egui::Ui) {
        // The same widgets in every frame, whatever is shown or pending: a widget that appears
        // (or moves in the order, which numbers the widgets) makes egui draw another window
        // frame to style it, and on a CPU adapter each costs the preparation about 90 ms.
        ui.horizontal(|ui| {
            let t = &self.timing;
            ui.label(format!(
                "frame: GPU {:.1} ms ({}), CPU {:.1} ms; UI {:.1} ms",
                t.total_ms,
                t.source.name(),
                t.wall_ms,
                self.ui_ms
            ));
            ui.separator();
            ui.label(match &self.shown {
                Some(p) => format!(
                    "prepare {:.0} ms, {} triangles, {} x {}",
                    p.prepare_ms, p.triangles, p.size.0, p.size.1
                ),
                None => "no view yet".into(),
            });
            ui.separator();
            self.busy(ui, self.pending, "preparing the view");
            ui.separator();
            ui.label(&self.adapter);
        });
    }

    /// Work in progress: a spinner on a hardware adapter; on a CPU adapter the words, still. A
    /// spinner repaints the window every frame, and there a window frame costs about 90 ms of
    /// the same two cores the preparation runs on (1280 x 800 under Xvfb on lavapipe): with it, a
    /// view's preparation in the viewer took 3 to 8 times its time in `vitreous render`.
    /// `pending` false: the same place, empty (see [`App::status_bar`]).
    fn busy(&self, ui: &mut egui::Ui, pending: bool, what: &str) {
        if self.software || !pending {
            ui.label(if pending {
                format!("{what}...")
            } else {
                String::new()
            });
        } else {
            ui.spinner();
        }
    }

    fn central(&mut self, ui: &mut egui::Ui) {
        /// While the view moves, the image is rendered at half the resolution along each side (a
        /// quarter of the pixels to classify and shade) and drawn at the area's size.
        const PREVIEW_DIVISOR: f32 = 2.0;
        let avail = ui.available_rect_before_wrap();
        let ppp = ui.ctx().pixels_per_point();
        // The render's size is the area's, whatever is shown (side by side, both images are drawn
        // at half scale: the reference stays the view's).
        let width_pts = avail.width();
        let base_div = self.settings.resolution_divisor.max(1) as f32;
        // While the view moves, a preview at PREVIEW_DIVISOR times fewer pixels a side.
        let size_for = |preview: bool| {
            let div = base_div * if preview { PREVIEW_DIVISOR } else { 1.0 };
            (
                ((width_pts * ppp / div).floor() as u32).max(16),
                ((avail.height() * ppp / div).floor() as u32).max(16),
            )
        };
        // The shown image's divisor: it fills the area whichever it is.
        let div = base_div
            * if self.shown.as_ref().is_some_and(|p| p.preview) {
                PREVIEW_DIVISOR
            } else {
                1.0
            };
        // Input: orbit with the primary button, pan with the secondary or middle one (or with
        // shift), zoom with the wheel; R or a double click resets the view.
        let response = ui.allocate_rect(avail, egui::Sense::click_and_drag());
        let radius = self.bounds.1;
        let mut moved = false;
        let mut orbit = self.orbit.unwrap_or(self.home);
        let ready = self.shown.is_some() && !self.pending;
        if let Some(yaw) = self.screenshot.as_mut().and_then(|s| s.turn(ready)) {
            orbit.yaw += yaw;
            moved = true;
        }
        if response.dragged() {
            let d = response.drag_delta();
            let pan = response.dragged_by(egui::PointerButton::Secondary)
                || response.dragged_by(egui::PointerButton::Middle)
                || ui.input(|i| i.modifiers.shift);
            if pan {
                orbit.pan(d.x as f64, d.y as f64, avail.height() as f64);
            } else {
                orbit.turn(d.x as f64, d.y as f64);
            }
            moved = d != egui::Vec2::ZERO;
        }
        if response.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll != 0.0 {
                orbit.zoom(scroll as f64 / 50.0, 1e-3 * radius, 1e3 * radius);
                moved = true;
            }
        }
        if moved {
            let eye = orbit.eye();
            match self.base.glass.iter().find(|g| g.primitive.glass().contains(eye)) {
                Some(g) => {
                    self.message = Some((
                        format!("the camera would be inside the glass {:?}", g.name),
                        false,
                    ))
                }
                None => self.orbit = Some(orbit),
            }
        }
        if response.double_clicked() || ui.input(|i| i.key_pressed(egui::Key::R)) {
            self.orbit = None;
        }
        self.interacting = response.dragged() || self.screenshot.as_ref().is_some_and(|s| s.orbiting());
        self.request(size_for(self.interacting));
        // The image, pixel for pixel at the top left of the area.
        let origin = egui::pos2(
            (avail.min.x * ppp).round() / ppp,
            (avail.min.y * ppp).round() / ppp,
        );
        let draw = |ui: &mut egui::Ui, id: egui::TextureId, at: egui::Pos2, size: (u32, u32), scale: f32| {
            let r =
                egui::Rect::from_min_size(at, egui::vec2(size.0 as f32, size.1 as f32) * div * scale / ppp);
            ui.painter().image(
                id,
                r,
                egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0)),
                Color32::WHITE,
            );
            r
        };
        let Some((id, p)) = self.texture.zip(self.shown.as_ref()) else {
            ui.painter().text(
                avail.center(),
                egui::Align2::CENTER_CENTER,
                "preparing the scene...",
                egui::FontId::proportional(18.0),
                Color32::GRAY,
            );
            return;
        };
        let size = p.size;
        match (self.view, &self.reference, &self.flip) {
            (View::SideBySide, Some(r), _) => {
                let a = draw(ui, id, origin, size, 0.5);
                let at = egui::pos2(a.max.x, origin.y);
                draw(
                    ui,
                    r.texture.id(),
                    at,
                    r.size,
                    0.5 * size.0 as f32 / r.size.0.max(1) as f32,
                );
                ui.painter().text(
                    at + egui::vec2(6.0, 6.0),
                    egui::Align2::LEFT_TOP,
                    "reference",
                    egui::FontId::proportional(14.0),
                    Color32::WHITE,
                );
            }
            (View::Flip, _, Some((t, mean))) => {
                draw(ui, t.id(), origin, size, 1.0);
                ui.painter().text(
                    origin + egui::vec2(6.0, 6.0),
                    egui::Align2::LEFT_TOP,
                    format!("FLIP, mean {mean:.4}"),
                    egui::FontId::proportional(14.0),
                    Color32::WHITE,
                );
            }
            _ => {
                let r = draw(ui, id, origin, size, 1.0);
                self.image_rect_px = Some([
                    (r.min.x * ppp).round() as u32,
                    (r.min.y * ppp).round() as u32,
                    size.0,
                    size.1,
                ]);
                if self.settings.overlay > 0.0 {
                    self.legend(ui, r);
                }
            }
        }
    }

    /// The class map's legend over the image's top-left corner: the classes on screen.
    fn legend(&self, ui: &mut egui::Ui, at: egui::Rect) {
        let Some(p) = &self.shown else { return };
        let mut rows: Vec<(u32, &str, f64)> = p
            .slots
            .iter()
            .filter_map(|s| {
                let share = p.shares.get(s.slot as usize)?.0;
                (share > 0.0 && s.visible).then_some((s.id, s.label.as_str(), share))
            })
            .collect();
        rows.sort_by(|a, b| b.2.total_cmp(&a.2));
        let painter = ui.painter();
        let font = egui::FontId::monospace(11.0);
        let mut y = at.min.y + 4.0;
        for (id, label, share) in rows.into_iter().take(24) {
            let c = classmap::color(id);
            let sw = egui::Rect::from_min_size(egui::pos2(at.min.x + 4.0, y + 1.0), egui::vec2(9.0, 9.0));
            painter.rect_filled(sw, 1.0, Color32::from_rgb(c[0], c[1], c[2]));
            painter.text(
                egui::pos2(at.min.x + 17.0, y),
                egui::Align2::LEFT_TOP,
                format!("{label}  {:.1} %", 100.0 * share),
                font.clone(),
                Color32::WHITE,
            );
            y += 13.0;
        }
    }

    fn windows(&mut self, ctx: &egui::Context) {
        if let Some(b) = &mut self.browser {
            let mut open = true;
            let mut picked = None;
            egui::Window::new("Open a scene")
                .open(&mut open)
                .show(ctx, |ui| picked = b.ui(ui));
            if let Some(p) = picked {
                self.browser = None;
                self.open(&p.display().to_string());
            } else if !open {
                self.browser = None;
            }
        }
        if self.gallery_open {
            let mut open = true;
            egui::Window::new("Layers (each class alone)")
                .open(&mut open)
                .default_size([720.0, 480.0])
                .show(ctx, |ui| match &self.gallery {
                    None => {
                        self.busy(ui, true, "drawing the layers");
                    }
                    Some(layers) => {
                        egui::ScrollArea::vertical().show(ui, |ui| {
                            ui.horizontal_wrapped(|ui| {
                                for (label, _, t) in layers {
                                    ui.vertical(|ui| {
                                        let s = t.size_vec2();
                                        let scale = 220.0 / s.x.max(1.0);
                                        ui.image(egui::load::SizedTexture::new(t.id(), s * scale));
                                        ui.label(RichText::new(label).small().monospace());
                                    });
                                }
                            });
                        });
                    }
                });
            self.gallery_open = open;
        }
    }

    fn dropped(&mut self, ctx: &egui::Context) {
        let dropped: Vec<PathBuf> = ctx.input(|i| {
            i.raw
                .dropped_files
                .iter()
                .map(|f| f.path().to_path_buf())
                .collect()
        });
        if let Some(p) = dropped.into_iter().find(|p| files::is_scene(p)) {
            self.open(&p.display().to_string());
        }
    }
}

impl eframe::App for App {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        let start = Instant::now();
        let ctx = ui.ctx().clone();
        self.reports(&ctx);
        self.poll_trace(&ctx);
        self.dropped(&ctx);
        egui::Panel::top("menu").show(ui, |ui| self.menu(ui));
        egui::Panel::bottom("status").show(ui, |ui| self.status_bar(ui));
        if let Some(w) = self.coplanar.clone() {
            egui::Panel::bottom("coplanar").show(ui, |ui| {
                ui.horizontal(|ui| {
                    ui.colored_label(Color32::LIGHT_YELLOW, w);
                    if ui.small_button("x").clicked() {
                        self.coplanar = None;
                    }
                });
            });
        }
        if let Some((m, bad)) = self.message.clone() {
            egui::Panel::bottom("message").show(ui, |ui| {
                ui.horizontal(|ui| {
                    ui.colored_label(
                        if bad {
                            Color32::LIGHT_RED
                        } else {
                            Color32::LIGHT_YELLOW
                        },
                        m,
                    );
                    if ui.small_button("x").clicked() {
                        self.message = None;
                    }
                });
            });
        }
        if self.settings.side_panel {
            egui::Panel::right("side")
                .default_size(360.0)
                .size_range(260.0..=520.0)
                .show(ui, |ui| self.side_panel(ui, &ctx));
        }
        egui::CentralPanel::default()
            .frame(egui::Frame::NONE.fill(Color32::from_gray(20)))
            .show(ui, |ui| self.central(ui));
        self.windows(&ctx);
        if let Some(s) = &mut self.screenshot {
            s.step(&ctx, self.shown.is_some() && !self.pending, self.image_rect_px);
        }
        if self.settings != self.saved {
            if let Some(path) = &self.settings_path {
                if let Err(e) = self.settings.save(path) {
                    self.message = Some((format!("{}: settings not saved: {e}", path.display()), true));
                }
            }
            self.saved = self.settings.clone();
        }
        self.ui_ms = start.elapsed().as_secs_f64() * 1e3;
    }
}
