//! The `trace`, `compare` and `assets` subcommands: library errors become one clear line.
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use vitreous::render::reference::{TraceOptions, Tracer};
use vitreous::render::{Scene, assets, classmap, compare as cmp};

/// A subcommand's failure, printed as one line.
pub struct Failure(pub String);

impl<E: std::fmt::Display> From<E> for Failure {
    fn from(e: E) -> Self {
        Failure(e.to_string())
    }
}

/// Prints a failure as `vitreous: ...` and maps it to exit code 1.
pub fn report(r: Result<(), Failure>) -> ExitCode {
    match r {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure(m)) => {
            eprintln!("vitreous: {m}");
            ExitCode::FAILURE
        }
    }
}

/// `vitreous trace`.
#[derive(clap::Args)]
pub struct TraceArgs {
    /// A built-in scene (`vitreous scenes`) or a .gltf/.glb file.
    #[arg(default_value = assets::DEFAULT_SCENE)]
    pub scene: String,
    /// The camera instead of the scene's: `EX,EY,EZ,TX,TY,TZ[,FOV]`, the eye, the point looked at
    /// and the vertical field of view in degrees (the scene's where left out); up is +Y.
    #[arg(long, value_parser = parse_camera, allow_hyphen_values = true)]
    pub camera: Option<CameraArg>,
    /// The image.
    #[arg(short, long, default_value = "trace.png")]
    pub output: PathBuf,
    /// Width in pixels.
    #[arg(long, default_value_t = 640)]
    pub width: u32,
    /// Height in pixels.
    #[arg(long, default_value_t = 480)]
    pub height: u32,
    /// Samples per pixel per axis (N x N stratified).
    #[arg(long, default_value_t = 1)]
    pub spp: u32,
    /// The largest number of glass events on a path (a cap for light trapped by total reflection:
    /// paths end when their weight drops under 1e-4).
    #[arg(long, default_value_t = 256)]
    pub depth: usize,
    /// Also write the path-class map, with a legend, here.
    #[arg(long)]
    pub classes: Option<PathBuf>,
    /// Also write one image per class and the combined one into this folder.
    #[arg(long)]
    pub layers: Option<PathBuf>,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// A built-in scene by name, or a file; what it draws by rounding is said on stderr, and so is a
/// camera framed for a file without one.
pub fn scene(name: &str) -> Result<Scene, Failure> {
    scene_seen_by(name, None)
}

/// [`scene`], seen by `camera` where one is given (`--camera`).
pub fn scene_seen_by(name: &str, camera: Option<&CameraArg>) -> Result<Scene, Failure> {
    let vitreous::render::Loaded {
        mut scene,
        notes,
        framed,
    } = assets::open_noted(name)?;
    for n in notes {
        eprintln!("vitreous: {}: {n}", scene.name);
    }
    match (camera, framed) {
        (Some(c), _) => scene.camera = c.camera(scene.camera.yfov),
        (None, Some(f)) => eprintln!("vitreous: {}: {f} (--camera sets one)", scene.name),
        (None, None) => {}
    }
    for w in scene.coplanar_faces() {
        eprintln!("vitreous: warning: {}: {w}", scene.name);
    }
    Ok(scene)
}

/// `--camera EX,EY,EZ,TX,TY,TZ[,FOV]`: the eye, the point looked at, and the vertical field of
/// view in degrees (the scene's where left out); up is +Y (+Z looking straight up or down).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraArg {
    /// The eye.
    pub eye: glam::DVec3,
    /// The point looked at.
    pub target: glam::DVec3,
    /// The vertical field of view, radians.
    pub yfov: Option<f64>,
}

impl CameraArg {
    /// The camera, with `yfov` where the argument gives none.
    pub fn camera(&self, yfov: f64) -> vitreous::render::Camera {
        let forward = (self.target - self.eye).normalize();
        let up = if forward.cross(glam::DVec3::Y).length() < 1e-9 {
            glam::DVec3::Z
        } else {
            glam::DVec3::Y
        };
        vitreous::render::Camera::look_at(self.eye, self.target, up, self.yfov.unwrap_or(yfov))
    }
}

/// Parses `--camera` (clap's value parser): six or seven finite numbers, an eye apart from the
/// target, a field of view in (0, 180) degrees.
pub fn parse_camera(s: &str) -> Result<CameraArg, String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|x| {
            x.trim()
                .parse::<f64>()
                .map_err(|_| format!("{x:?} is not a number"))
        })
        .collect::<Result<_, _>>()?;
    if !(v.len() == 6 || v.len() == 7) {
        return Err(format!(
            "{} numbers: expected EX,EY,EZ,TX,TY,TZ[,FOV] (the eye, the point looked at, the vertical field of view in degrees)",
            v.len()
        ));
    }
    if v.iter().any(|x| !x.is_finite()) {
        return Err("every number must be finite".into());
    }
    let eye = glam::DVec3::new(v[0], v[1], v[2]);
    let target = glam::DVec3::new(v[3], v[4], v[5]);
    if (target - eye).length() < 1e-12 * (1.0 + eye.length()) {
        return Err("the eye and the point looked at are the same point".into());
    }
    let yfov = match v.get(6) {
        Some(&f) if f > 0.0 && f < 180.0 => Some(f.to_radians()),
        Some(f) => return Err(format!("field of view {f}: must be over 0 and under 180 degrees")),
        None => None,
    };
    Ok(CameraArg { eye, target, yfov })
}

fn check_size(w: u32, h: u32) -> Result<(), Failure> {
    if w == 0 || h == 0 || w > 16384 || h > 16384 {
        return Err(Failure(format!(
            "image size {w}x{h}: width and height must be in 1..=16384"
        )));
    }
    Ok(())
}

fn save_png(path: &Path, rgba: &[u8], w: u32, h: u32) -> Result<(), Failure> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| Failure(format!("{}: {e}", dir.display())))?;
    }
    image::save_buffer(path, rgba, w, h, image::ColorType::Rgba8)
        .map_err(|e| Failure(format!("{}: {e}", path.display())))
}

/// Which adapter a GPU command opens (`--backend`, `--adapter`).
#[derive(clap::Args)]
pub struct DeviceArgs {
    /// `auto`, `vulkan` or `gl`.
    #[arg(long, default_value = "auto")]
    pub backend: String,
    /// Use the adapter whose name contains this.
    #[arg(long)]
    pub adapter: Option<String>,
}

impl DeviceArgs {
    /// Opens the device, the drivers' own lines kept off stderr unless `-v`.
    fn open(&self) -> Result<vitreous::render::gpu::Gpu, Failure> {
        use vitreous::render::gpu::{Backend, Gpu};
        let backend = match self.backend.as_str() {
            "auto" => Backend::Auto,
            "vulkan" => Backend::Vulkan,
            "gl" => Backend::Gl,
            other => return Err(Failure(format!("--backend {other}: must be auto, vulkan or gl"))),
        };
        Ok(crate::quiet::quietly(|| {
            Gpu::new(backend, self.adapter.as_deref())
        })?)
    }
}

/// `--tolerance`: a finite number of pixels, 0 for a uniform tessellation (`None`).
fn tolerance(t: f64) -> Result<Option<f64>, Failure> {
    if !(t >= 0.0 && t.is_finite()) {
        return Err(Failure(format!("--tolerance {t}: must be a finite number >= 0")));
    }
    Ok((t > 0.0).then_some(t))
}

/// Runs `vitreous trace`.
pub fn trace(a: &TraceArgs) -> Result<(), Failure> {
    let opts = TraceOptions {
        width: a.width,
        height: a.height,
        spp: a.spp,
        max_depth: a.depth,
        progress: !a.json,
        ..TraceOptions::default()
    };
    // Refused before the scene is read; the tracer checks them again.
    opts.validate()
        .map_err(|e| Failure(format!("trace options: {e}")))?;
    let scene = scene_seen_by(&a.scene, a.camera.as_ref())?;
    let tracer = Tracer::new(&scene, opts).map_err(|e| Failure(format!("scene {}: {e}", scene.name)))?;
    let img = tracer.render();
    save_png(&a.output, &img.rgba8(), a.width, a.height)?;
    let classes = img.classes();
    if let Some(path) = &a.classes {
        let (px, h) = classmap::render(&img.class_ids(), a.width, a.height, &|id| img.label(id));
        let bytes: Vec<u8> = px.into_iter().flatten().collect();
        save_png(path, &bytes, a.width, h)?;
    }
    if let Some(dir) = &a.layers {
        for (id, label, _) in &classes {
            let file = format!("{id:05}-{}.png", label.replace(['>', '(', ')', ':'], "_"));
            save_png(&dir.join(file), &img.layer_rgba8(*id), a.width, a.height)?;
        }
        save_png(&dir.join("combined.png"), &img.rgba8(), a.width, a.height)?;
    }
    if a.json {
        let out = serde_json::json!({
            "scene": scene.name,
            "width": a.width,
            "height": a.height,
            "spp": a.spp,
            "seconds": img.elapsed.as_secs_f64(),
            "rays": img.rays,
            "classes": classes.iter().map(|(id, label, pixels)| serde_json::json!({
                "id": id, "label": label, "pixels": pixels,
            })).collect::<Vec<_>>(),
        });
        println!("{out}");
    } else {
        println!(
            "{}: {}x{} at {}x{} samples, {} rays in {:.2} s -> {}",
            scene.name,
            a.width,
            a.height,
            a.spp,
            a.spp,
            img.rays,
            img.elapsed.as_secs_f64(),
            a.output.display()
        );
        for (id, label, pixels) in &classes {
            println!("  class {id:5} {label:40} {pixels} px");
        }
    }
    Ok(())
}

/// `vitreous compare`.
#[derive(clap::Args)]
pub struct CompareArgs {
    /// The reference image.
    pub reference: PathBuf,
    /// The image to measure.
    pub candidate: PathBuf,
    /// Write the FLIP error map here.
    #[arg(long)]
    pub heatmap: Option<PathBuf>,
    /// Two class maps (reference, candidate) to measure their agreement.
    #[arg(long, num_args = 2, value_names = ["REF_MAP", "CAND_MAP"])]
    pub classes: Option<Vec<PathBuf>>,
    /// The reference's class map (`vitreous trace --classes`): also measure mean FLIP inside the
    /// glass (every pixel whose class is not direct, and its neighbours).
    #[arg(long, value_name = "REF_MAP")]
    pub glass: Option<PathBuf>,
    /// Fail (exit 1) when the mean FLIP over the image exceeds this.
    #[arg(long, value_name = "FLIP")]
    pub max_flip: Option<f64>,
    /// Fail when the mean FLIP inside the glass exceeds this (needs `--glass`).
    #[arg(long, value_name = "FLIP", requires = "glass")]
    pub max_flip_glass: Option<f64>,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

fn read_rgba(path: &Path) -> Result<(Vec<u8>, u32, u32), Failure> {
    let img = image::open(path)
        .map_err(|e| Failure(format!("{}: {e}", path.display())))?
        .to_rgba8();
    let (w, h) = img.dimensions();
    Ok((img.into_raw(), w, h))
}

/// Runs `vitreous compare`.
pub fn compare(a: &CompareArgs) -> Result<(), Failure> {
    let (r, w, h) = read_rgba(&a.reference)?;
    let (c, w2, h2) = read_rgba(&a.candidate)?;
    if (w, h) != (w2, h2) {
        return Err(cmp::CompareError::Size(w, h, w2, h2).into());
    }
    let mut m = cmp::compare(cmp::Rgba8::new(&r, w, h), cmp::Rgba8::new(&c, w, h))?;
    if let Some(maps) = &a.classes {
        let (ra, rw, _) = read_rgba(&maps[0])?;
        let (ca, cw, _) = read_rgba(&maps[1])?;
        if rw != w || cw != w {
            return Err(Failure("the class maps must be as wide as the images".into()));
        }
        // A class map's colour is its class: the colours serve as ids.
        let ids = |rgba: &[u8]| -> Result<Vec<u32>, Failure> {
            let n = 4 * w as usize * h as usize;
            let rows = rgba
                .get(..n)
                .ok_or_else(|| Failure("a class map is shorter than the images".into()))?;
            Ok(rows
                .chunks_exact(4)
                .map(|p| u32::from_le_bytes([p[0], p[1], p[2], p[3]]))
                .collect())
        };
        let (ia, ib) = (ids(&ra)?, ids(&ca)?);
        m.class_agreement = Some(cmp::class_agreement(
            cmp::ClassIds::new(&ia, w, h),
            cmp::ClassIds::new(&ib, w, h),
        )?);
    }
    let inside = match &a.glass {
        Some(map) => {
            let (rgba, mw, mh) = read_rgba(map)?;
            if mw != w || mh < h {
                return Err(Failure(
                    "the class map must be as wide as the images and at least as high".into(),
                ));
            }
            let direct = classmap::color(vitreous::render::reference::DIRECT);
            let ids: Vec<u32> = rgba[..4 * w as usize * h as usize]
                .chunks_exact(4)
                .map(|p| u32::from(p != direct.as_slice()))
                .collect();
            m.flip
                .mean_over(&cmp::GlassMask::of(cmp::ClassIds::new(&ids, w, h)))
        }
        None => None,
    };
    if let Some(path) = &a.heatmap {
        save_png(path, &m.flip.heatmap(), w, h)?;
    }
    if a.json {
        let mut v = serde_json::to_value(&m).expect("serialisable");
        if let Some(g) = inside {
            v["flip_mean_glass"] = serde_json::json!(g);
        }
        println!("{v}");
    } else {
        println!(
            "mean FLIP {:.4}{}, PSNR {:.2} dB, {:.2}% of pixels over FLIP 0.1{}",
            m.flip_mean,
            inside.map_or(String::new(), |g| format!(" ({g:.4} inside the glass)")),
            m.psnr_db,
            100.0 * m.frac_flip_over_0_1,
            m.class_agreement
                .map_or(String::new(), |c| format!(", classes agree on {:.2}%", 100.0 * c))
        );
    }
    if let Some(max) = a.max_flip {
        if m.flip_mean.is_nan() || m.flip_mean > max {
            return Err(Failure(format!(
                "mean FLIP {:.4} is over the bound {max}",
                m.flip_mean
            )));
        }
    }
    if let Some(max) = a.max_flip_glass {
        match inside {
            Some(g) if g.is_nan() || g > max => {
                return Err(Failure(format!(
                    "mean FLIP inside the glass {g:.4} is over the bound {max}"
                )));
            }
            Some(_) => {}
            // A bound asked for and nothing to hold it to: not a pass.
            None => {
                return Err(Failure(
                    "--max-flip-glass: no glass pixels to measure (give the tracer's class map with --glass)"
                        .into(),
                ));
            }
        }
    }
    Ok(())
}

/// Runs `vitreous assets`.
pub fn assets(dir: &Path) -> Result<(), Failure> {
    for (name, _) in assets::SCENES {
        let path = vitreous::render::save(&assets::builtin(name)?, dir)?;
        println!("{}", path.display());
    }
    Ok(())
}

/// `vitreous render`.
#[derive(clap::Args)]
pub struct RenderArgs {
    /// A built-in scene (`vitreous scenes`) or a .gltf/.glb file.
    #[arg(default_value = assets::DEFAULT_SCENE)]
    pub scene: String,
    /// The camera instead of the scene's: `EX,EY,EZ,TX,TY,TZ[,FOV]`, the eye, the point looked at
    /// and the vertical field of view in degrees (the scene's where left out); up is +Y.
    #[arg(long, value_parser = parse_camera, allow_hyphen_values = true)]
    pub camera: Option<CameraArg>,
    /// The image.
    #[arg(short, long, default_value = "vitreous.png")]
    pub output: PathBuf,
    /// Width in pixels.
    #[arg(long, default_value_t = 640)]
    pub width: u32,
    /// Height in pixels.
    #[arg(long, default_value_t = 480)]
    pub height: u32,
    /// Tessellation's start: the longest edge, as a fraction of the scene's size.
    #[arg(long, default_value_t = 1.0 / 16.0)]
    pub max_edge: f64,
    /// Also write the path-class map, with a legend, here.
    #[arg(long)]
    pub classes: Option<PathBuf>,
    /// Also write one image per drawn class and the combined one into this folder.
    #[arg(long)]
    pub layers: Option<PathBuf>,
    /// The adapter to open.
    #[command(flatten)]
    pub device: DeviceArgs,
    /// Adaptive tessellation, the error-against-run-time knob: the largest distance, in output
    /// pixels, between a displaced edge's midpoint and where the rasteriser puts it; 0 for uniform
    /// tessellation to `--max-edge`.
    #[arg(long, default_value_t = 0.5)]
    pub tolerance: f64,
    /// Where the virtual vertices are solved: `compute` (a compute pass) or `vertex` (the vertex
    /// shader).
    #[arg(long, default_value = "compute")]
    pub mode: String,
    /// Samples per pixel per axis (rendered larger and averaged in linear light).
    #[arg(long, default_value_t = 2)]
    pub supersample: u32,
    /// Where each class's Fresnel weight comes from: `pixel` (the exact classification of each
    /// sample's eye ray) or `vertex` (the solver's path at each vertex, interpolated; the
    /// classification only masks).
    #[arg(long, default_value = "pixel")]
    pub fresnel_weights: String,
    /// The stack solver's budget of Newton steps (64: until converged).
    #[arg(long, default_value_t = 64)]
    pub iterations: u32,
    /// The largest number of events of a drawn class, 1 to 8 (up to 4 every class is listed;
    /// above, a box's deeper classes where they carry light).
    #[arg(long, default_value_t = 8)]
    pub max_events: usize,
    /// Frames to time after a warm-up (medians are reported).
    #[arg(long, default_value_t = 20)]
    pub repeat: u32,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Runs `vitreous render`.
pub fn render(a: &RenderArgs) -> Result<(), Failure> {
    use vitreous::render::gpu::render::RenderOptions;
    check_size(a.width, a.height)?;
    let tolerance = tolerance(a.tolerance)?;
    let opts = RenderOptions {
        width: a.width,
        height: a.height,
        max_edge: a.max_edge,
        supersample: a.supersample,
        tolerance,
        mode: match a.mode.as_str() {
            "compute" => vitreous::render::gpu::render::Mode::Compute,
            "vertex" => vitreous::render::gpu::render::Mode::Vertex,
            other => return Err(Failure(format!("--mode {other}: must be compute or vertex"))),
        },
        max_iterations: a.iterations,
        max_events: a.max_events,
        vertex_fresnel: match a.fresnel_weights.as_str() {
            "pixel" => false,
            "vertex" => true,
            other => {
                return Err(Failure(format!(
                    "--fresnel-weights {other}: must be pixel or vertex"
                )));
            }
        },
        ..RenderOptions::default()
    };
    opts.validate()
        .map_err(|e| Failure(format!("render options: {e}")))?;
    if a.repeat == 0 || a.repeat > 10_000 {
        return Err(Failure(format!("--repeat {}: must be in 1..=10000", a.repeat)));
    }
    let scene = scene_seen_by(&a.scene, a.camera.as_ref())?;
    let mut gpu = a.device.open()?;
    let prepare = std::time::Instant::now();
    use vitreous::render::gpu::{GpuError, render::Renderer};
    let mut renderer = Renderer::new(&gpu, &scene, &opts)?;
    let prepare_ms = prepare.elapsed().as_secs_f64() * 1e3;
    // The first frame: what a new view costs on the GPU (the later ones run only what changed,
    // here nothing).
    let first = renderer.frame(&gpu)?;
    let mut times = Vec::with_capacity(a.repeat as usize);
    let mut revived = false;
    // Every stage again, each waited for: what each costs.
    while times.len() < a.repeat as usize {
        match renderer.frame_by_stage(&gpu) {
            Ok(t) => times.push(t),
            // A device lost while timing is replaced once, and the scene prepared again.
            Err(e @ GpuError::Lost { .. }) if !revived => {
                eprintln!("warning: {e}; opening a new device and preparing again");
                gpu.revive()?;
                renderer = Renderer::new(&gpu, &scene, &opts)?;
                revived = true;
            }
            Err(e) => return Err(e.into()),
        }
    }
    let frame = renderer.image(&gpu)?;
    if let Some(dir) = &a.layers {
        for (slot, rgba) in renderer.layers(&gpu)? {
            // The label, not the id, names the class: the classes beyond the listing share one id.
            let file = format!(
                "{:05}-{}.png",
                slot.id,
                slot.label.replace(['>', '(', ')', ':', ' '], "_")
            );
            save_png(&dir.join(file), &rgba, a.width, a.height)?;
        }
        save_png(&dir.join("combined.png"), &frame.rgba, a.width, a.height)?;
    }
    let med = |f: fn(&vitreous::render::gpu::render::Timing) -> f64| {
        vitreous::stats::median(&times.iter().map(f).collect::<Vec<_>>()).unwrap_or(0.0)
    };
    let (solve_ms, classify_ms, raster_ms, total_ms) = (
        med(|t| t.solve_ms),
        med(|t| t.classify_ms),
        med(|t| t.raster_ms),
        med(|t| t.total_ms),
    );
    save_png(&a.output, &frame.rgba, a.width, a.height)?;
    let label = |id: u32| -> String {
        match id {
            vitreous::render::reference::DIRECT => "direct".into(),
            vitreous::render::reference::OTHER => "other".into(),
            _ => frame
                .classes
                .iter()
                .find(|c| c.id == id)
                .map_or(format!("class {id}"), |c| c.label.clone()),
        }
    };
    if let Some(path) = &a.classes {
        let (px, h) = classmap::render(&frame.class_ids, a.width, a.height, &label);
        let bytes: Vec<u8> = px.into_iter().flatten().collect();
        save_png(path, &bytes, a.width, h)?;
    }
    if a.json {
        let out = serde_json::json!({
            "scene": scene.name,
            "adapter": gpu.info.name,
            "backend": format!("{:?}", gpu.info.backend),
            "width": a.width,
            "height": a.height,
            "classes": frame.classes.iter().map(|c| serde_json::json!({
                "id": c.id, "label": c.label, "triangles": c.triangles, "solved_on_gpu": c.solved_on_gpu, "drawn": c.drawn,
            })).collect::<Vec<_>>(),
            "tessellated_triangles": frame.tessellated_triangles,
            "shader_variants": frame.shaders,
            "left_out": frame.left_out,
            "repeat": a.repeat,
            "solve_ms": solve_ms,
            "classify_ms": classify_ms,
            "raster_ms": raster_ms,
            "total_ms": total_ms,
            "wall_ms": med(|t| t.wall_ms),
            "wall_solve_ms": med(|t| t.wall_solve_ms),
            "first_frame_ms": first.wall_ms,
            "passes": first.work.passes,
            "draws": first.work.draws,
            "submits": first.work.submits,
            "prepare_ms": prepare_ms,
            "prepare_stages": renderer
                .prepare_stages()
                .iter()
                .map(|l| (l.stage.to_string(), serde_json::json!(l.ms)))
                .collect::<serde_json::Map<_, _>>(),
            "mode": a.mode,
            "fresnel_weights": a.fresnel_weights,
            "iterations": a.iterations,
            "timing_source": times.first().map_or("none", |t| t.source.name()),
            "tolerance_px": a.tolerance,
        });
        println!("{out}");
    } else {
        println!(
            "{} on {}: {}x{}, {} classes kept, {} drawn, {} triangles; first frame {:.1} ms ({} passes, {} draws, {} submit); every stage again, medians of {} frames ({}): solve {:.1} ms, raster {:.1} ms, total {:.1} ms (prepared in {:.0} ms) -> {}",
            scene.name,
            gpu.describe(),
            a.width,
            a.height,
            frame.classes.len(),
            frame.classes.iter().filter(|c| c.drawn).count(),
            frame.tessellated_triangles,
            first.wall_ms,
            first.work.passes,
            first.work.draws,
            first.work.submits,
            a.repeat,
            times.first().map_or("none", |t| t.source.name()),
            solve_ms,
            raster_ms,
            total_ms,
            prepare_ms,
            a.output.display()
        );
    }
    Ok(())
}

/// Arguments of `vitreous bench`.
#[derive(clap::Args)]
pub struct BenchArgs {
    /// Built-in scenes or .gltf/.glb files (default: every built-in scene).
    pub scenes: Vec<String>,
    /// Frames along the orbit, each a new camera.
    #[arg(long, default_value_t = 12)]
    pub frames: usize,
    /// Width in pixels.
    #[arg(long, default_value_t = 512)]
    pub width: u32,
    /// Height in pixels.
    #[arg(long, default_value_t = 512)]
    pub height: u32,
    /// The renderer's samples per pixel per axis.
    #[arg(long, default_value_t = 1)]
    pub supersample: u32,
    /// The orbit's sweep in degrees, centred on the scene's camera.
    #[arg(long, default_value_t = 30.0)]
    pub sweep: f64,
    /// How many of the frames are traced (the tracer's time, the reference for FLIP).
    #[arg(long, default_value_t = 3)]
    pub trace_frames: usize,
    /// The reference's samples per pixel per axis.
    #[arg(long, default_value_t = 4)]
    pub trace_spp: u32,
    /// The adapter to open.
    #[command(flatten)]
    pub device: DeviceArgs,
    /// Print one JSON array, an object per scene.
    #[arg(long)]
    pub json: bool,
}

/// Runs `vitreous bench`.
pub fn bench(a: &BenchArgs) -> Result<(), Failure> {
    use vitreous::bench::{BenchOptions, bench_scene};
    check_size(a.width, a.height)?;
    vitreous::render::gpu::render::RenderOptions {
        width: a.width,
        height: a.height,
        supersample: a.supersample,
        ..Default::default()
    }
    .validate()
    .map_err(|e| Failure(format!("render options: {e}")))?;
    if !(a.sweep.is_finite() && a.sweep.abs() <= 360.0) {
        return Err(Failure(format!(
            "--sweep {}: must be a number of degrees in [-360, 360]",
            a.sweep
        )));
    }
    let names: Vec<String> = if a.scenes.is_empty() {
        assets::SCENES.iter().map(|(n, _)| n.to_string()).collect()
    } else {
        a.scenes.clone()
    };
    // Every scene is loaded before any work: a wrong name fails at once.
    let scenes = names.iter().map(|n| scene(n)).collect::<Result<Vec<_>, _>>()?;
    let gpu = a.device.open()?;
    let opts = BenchOptions {
        frames: a.frames,
        width: a.width,
        height: a.height,
        supersample: a.supersample,
        sweep_deg: a.sweep,
        trace_frames: a.trace_frames,
        trace_spp: a.trace_spp,
    };
    let mut out = Vec::new();
    for s in &scenes {
        let mut progress = |what: &str| eprint!("\r{what:<60}");
        let b = bench_scene(&gpu, s, &opts, &mut progress)?;
        eprint!("\r{:<60}\r", "");
        if !a.json {
            println!(
                "{:18} {}x{}: frame {:.1} ms median ({:.1} p95), view {:.1} ms ({} CPU solves), GPU {:.1} ms; {} passes, {} draws, {} triangles, {} classes; tracer 1 spp {:.1} ms ({:.2}x); FLIP vs tracer {}x{} spp {:.4} (glass {})",
                b.scene,
                b.width,
                b.height,
                b.frame_ms_median,
                b.frame_ms_p95,
                b.view_cpu_ms_median,
                b.view_solves,
                b.gpu_frame_ms_median,
                b.passes,
                b.draws,
                b.triangles,
                b.classes_drawn,
                b.trace_1spp_ms,
                b.speedup_vs_trace,
                b.trace_spp,
                b.trace_spp,
                b.flip_vs_trace,
                b.flip_vs_trace_glass.map_or("none".into(), |g| format!("{g:.4}")),
            );
        }
        out.push(b);
    }
    if a.json {
        println!(
            "{}",
            serde_json::to_string(&out).map_err(|e| Failure(e.to_string()))?
        );
    } else {
        println!("on {}", gpu.describe());
    }
    Ok(())
}

/// Arguments of `vitreous fidelity`.
#[derive(clap::Args)]
pub struct FidelityArgs {
    /// Built-in scenes or .gltf/.glb files (default: every built-in scene).
    pub scenes: Vec<String>,
    /// Width in pixels.
    #[arg(long, default_value_t = 256)]
    pub width: u32,
    /// Height in pixels.
    #[arg(long, default_value_t = 256)]
    pub height: u32,
    /// The renderer's tessellation tolerance in pixels (0: uniform).
    #[arg(long, default_value_t = 0.5)]
    pub tolerance: f64,
    /// The renderer's samples per pixel per axis.
    #[arg(long, default_value_t = 2)]
    pub supersample: u32,
    /// The reference's samples per pixel per axis.
    #[arg(long, default_value_t = 8)]
    pub trace_spp: u32,
    /// The adapter to open.
    #[command(flatten)]
    pub device: DeviceArgs,
    /// Exit with 1 when a scene's mean FLIP inside the glass is over this.
    #[arg(long)]
    pub max_glass_flip: Option<f64>,
    /// Print one JSON array, an object per scene.
    #[arg(long)]
    pub json: bool,
}

/// Runs `vitreous fidelity`.
pub fn fidelity(a: &FidelityArgs) -> Result<(), Failure> {
    use vitreous::fidelity::{FidelityOptions, measure};
    use vitreous::render::gpu::render::RenderOptions;
    check_size(a.width, a.height)?;
    let tolerance = tolerance(a.tolerance)?;
    let opts = FidelityOptions {
        render: RenderOptions {
            width: a.width,
            height: a.height,
            supersample: a.supersample,
            tolerance,
            ..RenderOptions::default()
        },
        trace_spp: a.trace_spp,
    };
    opts.render
        .validate()
        .map_err(|e| Failure(format!("render options: {e}")))?;
    TraceOptions {
        width: a.width,
        height: a.height,
        spp: a.trace_spp,
        ..TraceOptions::default()
    }
    .validate()
    .map_err(|e| Failure(format!("trace options: {e}")))?;
    let names: Vec<String> = if a.scenes.is_empty() {
        assets::SCENES.iter().map(|(n, _)| n.to_string()).collect()
    } else {
        a.scenes.clone()
    };
    // Every scene is loaded before any work: a wrong name fails at once.
    let scenes = names.iter().map(|n| scene(n)).collect::<Result<Vec<_>, _>>()?;
    let gpu = a.device.open()?;
    let mut out = Vec::new();
    for (i, s) in scenes.iter().enumerate() {
        eprint!("\r{:<60}", format!("{} ({} of {})", s.name, i + 1, scenes.len()));
        let f = measure(&gpu, s, &opts).map_err(|e| Failure(format!("scene {}: {e}", s.name)))?;
        eprint!("\r{:<60}\r", "");
        if !a.json {
            println!(
                "{:18} inside the glass mean FLIP {:.4} ({} pixels), whole image {:.4}; light left out {:.2} % of the glass's; {} classes drawn",
                f.scene,
                f.glass_flip,
                f.glass_pixels,
                f.whole_flip,
                100.0 * f.left_out_share,
                f.classes_drawn,
            );
        }
        out.push(f);
    }
    if a.json {
        println!(
            "{}",
            serde_json::to_string(&out).map_err(|e| Failure(e.to_string()))?
        );
    } else {
        println!(
            "{}x{}, against the tracer at {}x{} samples, on {}",
            a.width,
            a.height,
            a.trace_spp,
            a.trace_spp,
            gpu.describe()
        );
    }
    if let Some(bound) = a.max_glass_flip {
        let over: Vec<String> = out
            .iter()
            .filter(|f| f.glass_pixels == 0 || f.glass_flip.is_nan() || f.glass_flip > bound)
            .map(|f| match f.glass_pixels {
                0 => format!("{} (no glass pixels to measure)", f.scene),
                _ => format!("{} ({:.4})", f.scene, f.glass_flip),
            })
            .collect();
        if !over.is_empty() {
            return Err(Failure(format!(
                "mean FLIP inside the glass over {bound}: {}",
                over.join(", ")
            )));
        }
    }
    Ok(())
}
