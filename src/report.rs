//! `vitreous report`: error against run time, numerical stability, and what each scene left out,
//! measured by the run itself into Markdown with PNG plots.
//!
//! 1. Images: the GPU renderer swept over the tessellation tolerance and the solvers' iteration
//!    budget, in the compute and the vertex mode, against a converged trace (256 samples per
//!    pixel); the tracer's own points at 1, 4, 16 and 64 on the same axes; the Pareto front.
//! 2. Per vertex: the relative miss (f64 and f32) of every solver family of the stability table
//!    against its iteration budget, and a histogram of the iterations it takes to converge.
//! 3. Cost against size: frame and solve time against the number of object vertices and against
//!    the resolution.
//! 4. The stability table, pass or fail, with each row's worst case.
//! 5. Per scene: the classes listed, pruned (and why) and drawn, the passes, the triangles, the
//!    shader variants, what the renderer leaves out.
//! 6. The machine.
mod plot;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};
use vitreous::render::gpu::render::{Mode, RenderOptions, Renderer};
use vitreous::render::gpu::{Backend, Gpu};
use vitreous::render::reference::{TraceOptions, Tracer};
use vitreous::render::{Scene, assets, compare};
use vitreous::stability;
use vitreous_core::{ClassOptions, SolveOptions};

use crate::commands::Failure;
use plot::{Chart, Marker, PALETTE, Series};

/// `vitreous report`'s arguments.
#[derive(clap::Args)]
pub struct ReportArgs {
    /// Built-in scenes or glTF files (default: every built-in scene; with `--quick`, the default
    /// scene).
    pub scenes: Vec<String>,
    /// The folder to write the report into.
    #[arg(long, default_value = "report")]
    pub out: PathBuf,
    /// One scene at low resolution and short sweeps (under a minute).
    #[arg(long)]
    pub quick: bool,
}

/// What a run measures: sizes and sweeps.
struct Plan {
    width: u32,
    height: u32,
    /// The reference trace's samples per pixel per axis.
    reference_spp: u32,
    /// The tracer's points, samples per pixel per axis.
    tracer_spp: Vec<u32>,
    tolerances: Vec<f64>,
    iterations: Vec<u32>,
    /// Frames timed per point (after a warm-up).
    frames: usize,
    /// Uniform tessellation edges (fractions of the scene) for the cost against vertices.
    edges: Vec<f64>,
    /// Square sizes for the cost against resolution.
    resolutions: Vec<u32>,
    /// Iteration budgets for the per-vertex error.
    vertex_budgets: Vec<u32>,
}

impl Plan {
    fn new(quick: bool) -> Self {
        if quick {
            Self {
                width: 128,
                height: 96,
                reference_spp: 4,
                tracer_spp: vec![1, 2],
                tolerances: vec![4.0, 1.0, 0.25],
                iterations: vec![1, 64],
                frames: 2,
                edges: vec![1.0 / 8.0, 1.0 / 32.0],
                resolutions: vec![128, 256],
                vertex_budgets: vec![1, 2, 4, 64],
            }
        } else {
            Self {
                width: 256,
                height: 192,
                reference_spp: 16,
                tracer_spp: vec![1, 2, 4, 8],
                tolerances: vec![8.0, 4.0, 2.0, 1.0, 0.5, 0.25],
                iterations: vec![1, 2, 3, 64],
                frames: 5,
                edges: vec![1.0 / 8.0, 1.0 / 32.0, 1.0 / 128.0, 1.0 / 256.0, 1.0 / 512.0],
                resolutions: vec![256, 512, 1024, 2048],
                vertex_budgets: vec![1, 2, 3, 4, 6, 8, 12, 16, 32, 64],
            }
        }
    }
}

/// One measured GPU point.
struct Point {
    mode: Mode,
    tolerance: f64,
    iterations: u32,
    ms: f64,
    triangles: usize,
    flip: f64,
    psnr: f64,
    agree: f64,
}

fn mode_name(m: Mode) -> &'static str {
    match m {
        Mode::Compute => "compute",
        Mode::Vertex => "vertex",
    }
}

/// A median for the report's tables: NaN (printed as such) where nothing was measured.
fn median(v: &[f64]) -> f64 {
    vitreous::stats::median(v).unwrap_or(f64::NAN)
}

/// Prepares, warms up, times `frames` frames (median, ms) and reads the image back.
fn measure(
    gpu: &Gpu,
    scene: &Scene,
    opts: &RenderOptions,
    frames: usize,
) -> Result<(f64, vitreous::render::gpu::render::Frame), Failure> {
    let r = Renderer::new(gpu, scene, opts)?;
    r.frame(gpu)?;
    let mut t = Vec::new();
    for _ in 0..frames.max(1) {
        t.push(r.frame_by_stage(gpu)?.total_ms);
    }
    Ok((median(&t), r.image(gpu)?))
}

/// Runs `vitreous report`.
pub fn run(a: &ReportArgs) -> Result<(), Failure> {
    let plan = Plan::new(a.quick);
    let names: Vec<String> = if !a.scenes.is_empty() {
        a.scenes.clone()
    } else if a.quick {
        vec![assets::DEFAULT_SCENE.to_string()]
    } else {
        assets::SCENES.iter().map(|s| s.0.to_string()).collect()
    };
    std::fs::create_dir_all(&a.out).map_err(|e| Failure(format!("{}: {e}", a.out.display())))?;
    let gpu = crate::quiet::quietly(|| Gpu::new(Backend::Auto, None))?;
    let per_scene = plan.tracer_spp.len() + 1 + 2 * (plan.tolerances.len() + plan.iterations.len()) + 1;
    let steps = names.len() * per_scene + plan.edges.len() + plan.resolutions.len() + 3;
    let bar = ProgressBar::new(steps as u64);
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# vitreous: error against run time, stability, and what each scene needs\n"
    );
    let _ = writeln!(
        md,
        "Written by `vitreous report{}` on {}; every figure below was measured by that run.\n",
        if a.quick { " --quick" } else { "" },
        machine_line(&gpu)
    );
    let mut images_md = String::new();
    let mut needs_md = String::new();
    for name in &names {
        let scene = crate::commands::scene(name)?;
        bar.set_message(format!("{name}: reference trace"));
        let (ref_img, ref_ids) = {
            let t = Tracer::new(
                &scene,
                TraceOptions {
                    width: plan.width,
                    height: plan.height,
                    spp: plan.reference_spp,
                    progress: false,
                    ..TraceOptions::default()
                },
            )?
            .render();
            (t.rgba8(), t.class_ids())
        };
        bar.inc(1);
        let cmp = |rgba: &[u8]| {
            compare::compare(
                compare::Rgba8::new(&ref_img, plan.width, plan.height),
                compare::Rgba8::new(rgba, plan.width, plan.height),
            )
            .map_err(Failure::from)
        };
        // The tracer's own points.
        let mut tracer_pts = Vec::new();
        for &spp in &plan.tracer_spp {
            bar.set_message(format!("{name}: trace at {} spp", spp * spp));
            let start = Instant::now();
            let t = Tracer::new(
                &scene,
                TraceOptions {
                    width: plan.width,
                    height: plan.height,
                    spp,
                    progress: false,
                    ..TraceOptions::default()
                },
            )?
            .render();
            let ms = start.elapsed().as_secs_f64() * 1e3;
            let m = cmp(&t.rgba8())?;
            tracer_pts.push((spp * spp, ms, m.flip_mean, m.psnr_db));
            bar.inc(1);
        }
        // The GPU sweeps.
        let mut pts: Vec<Point> = Vec::new();
        let mut first: Option<vitreous::render::gpu::render::Frame> = None;
        for mode in [Mode::Compute, Mode::Vertex] {
            let sweep = plan
                .tolerances
                .iter()
                .map(|&t| (t, 64))
                .chain(plan.iterations.iter().filter(|&&i| i < 64).map(|&i| (0.5, i)));
            for (tolerance, iterations) in sweep {
                bar.set_message(format!(
                    "{name}: {} mode, {tolerance} px, {iterations} iterations",
                    mode_name(mode)
                ));
                let opts = RenderOptions {
                    width: plan.width,
                    height: plan.height,
                    tolerance: Some(tolerance),
                    max_iterations: iterations,
                    mode,
                    ..RenderOptions::default()
                };
                let (ms, frame) = measure(&gpu, &scene, &opts, plan.frames)?;
                let m = cmp(&frame.rgba)?;
                let agree = ref_ids
                    .iter()
                    .zip(&frame.class_ids)
                    .filter(|(x, y)| x == y)
                    .count() as f64
                    / ref_ids.len().max(1) as f64;
                pts.push(Point {
                    mode,
                    tolerance,
                    iterations,
                    ms,
                    triangles: frame.tessellated_triangles,
                    flip: m.flip_mean,
                    psnr: m.psnr_db,
                    agree,
                });
                if first.is_none() && tolerance == 0.5 && iterations == 64 {
                    first = Some(frame);
                }
                bar.inc(1);
            }
            bar.inc(1);
        }
        let file = format!("error-time-{}.png", file_name(name));
        error_time_plot(name, &pts, &tracer_pts, &a.out.join(&file))?;
        write_images_section(&mut images_md, name, &file, &pts, &tracer_pts, &plan);
        if let Some(f) = &first {
            write_needs_section(&mut needs_md, name, &scene, f);
        }
    }
    let _ = writeln!(md, "## 1. Error against run time: images\n");
    let _ = writeln!(
        md,
        "Each scene at {} x {} with 2 x 2 supersampling, against the reference tracer at {} x {} samples per pixel. A point is one setting of the renderer: its median frame time over {} frames (after a warm-up; GPU timestamps where the adapter has them) and the mean FLIP of its image. The tolerance sweep runs with the solvers converged (64 iterations), the iteration sweep at the default tolerance, 0.5 px. The tracer's own points (crosses) are its wall time at {} samples per pixel. The black line is the Pareto front of all points.\n",
        plan.width,
        plan.height,
        plan.reference_spp,
        plan.reference_spp,
        plan.frames,
        plan.tracer_spp
            .iter()
            .map(|s| (s * s).to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    md.push_str(&images_md);
    bar.set_message("per-vertex error against iterations");
    md.push_str(&vertex_section(&plan, &a.out)?);
    bar.inc(1);
    md.push_str(&moving_section(&gpu, &plan, &names, &bar)?);
    md.push_str(&cost_section(&gpu, &plan, &a.out, &bar)?);
    bar.set_message("stability table");
    md.push_str(&stability_section());
    bar.inc(1);
    let _ = writeln!(md, "## 6. What each scene needed, and what was left out\n");
    md.push_str(&needs_md);
    let _ = writeln!(md, "## 7. The machine\n\n{}\n", machine_block(&gpu));
    let path = a.out.join("README.md");
    std::fs::write(&path, md).map_err(|e| Failure(format!("{}: {e}", path.display())))?;
    bar.finish_and_clear();
    println!("report written to {}", path.display());
    Ok(())
}

fn file_name(name: &str) -> String {
    Path::new(name)
        .file_stem()
        .map_or(name.to_string(), |s| s.to_string_lossy().to_string())
        .replace(|c: char| !c.is_ascii_alphanumeric() && c != '-', "_")
}

fn error_time_plot(
    name: &str,
    pts: &[Point],
    tracer: &[(u32, f64, f64, f64)],
    path: &Path,
) -> Result<(), Failure> {
    let mut series = Vec::new();
    for (k, mode) in [Mode::Compute, Mode::Vertex].into_iter().enumerate() {
        let tol: Vec<(f64, f64)> = pts
            .iter()
            .filter(|p| p.mode == mode && p.iterations == 64)
            .map(|p| (p.ms, p.flip))
            .collect();
        let it: Vec<(f64, f64)> = pts
            .iter()
            .filter(|p| p.mode == mode && p.iterations < 64)
            .map(|p| (p.ms, p.flip))
            .collect();
        series.push(Series {
            name: format!("{} tolerance", mode_name(mode).to_uppercase()),
            points: tol,
            color: PALETTE[2 * k],
            line: true,
            marker: Marker::Dot,
        });
        series.push(Series {
            name: format!("{} iterations", mode_name(mode).to_uppercase()),
            points: it,
            color: PALETTE[2 * k + 1],
            line: false,
            marker: Marker::Ring,
        });
    }
    series.push(Series {
        name: "TRACER".into(),
        points: tracer.iter().map(|t| (t.1, t.2)).collect(),
        color: PALETTE[4],
        line: true,
        marker: Marker::Cross,
    });
    let all: Vec<(f64, f64)> = series.iter().flat_map(|s| s.points.clone()).collect();
    series.push(Series {
        name: "PARETO FRONT".into(),
        points: plot::pareto(&all),
        color: [0, 0, 0],
        line: true,
        marker: Marker::None,
    });
    plot::draw(
        &Chart {
            title: format!("{name}: ERROR AGAINST RUN TIME"),
            x_label: "MS PER FRAME".into(),
            y_label: "MEAN FLIP".into(),
            log_x: true,
            log_y: true,
            series,
        },
        path,
    )
    .map_err(Failure::from)
}

fn write_images_section(
    md: &mut String,
    name: &str,
    file: &str,
    pts: &[Point],
    tracer: &[(u32, f64, f64, f64)],
    plan: &Plan,
) {
    let _ = writeln!(md, "### {name}\n\n![{name}: error against run time]({file})\n");
    let _ = writeln!(
        md,
        "| mode | tolerance px | iterations | triangles | ms/frame | mean FLIP | PSNR dB | classes agree |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|");
    for p in pts {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {:.1} | {:.4} | {:.2} | {:.2} % |",
            mode_name(p.mode),
            p.tolerance,
            p.iterations,
            p.triangles,
            p.ms,
            p.flip,
            p.psnr,
            100.0 * p.agree
        );
    }
    for t in tracer {
        let _ = writeln!(
            md,
            "| tracer, {} spp | | | | {:.1} | {:.4} | {:.2} | |",
            t.0, t.1, t.2, t.3
        );
    }
    let best = pts.iter().min_by(|a, b| a.flip.total_cmp(&b.flip));
    if let (Some(b), Some(t1)) = (best, tracer.first()) {
        let _ = writeln!(
            md,
            "\nBest GPU point: {} mode at {} px, FLIP {:.4} in {:.1} ms; the tracer at 1 spp: FLIP {:.4} in {:.1} ms ({} x {}).\n",
            mode_name(b.mode),
            b.tolerance,
            b.flip,
            b.ms,
            t1.2,
            t1.1,
            plan.width,
            plan.height
        );
    }
}

fn write_needs_section(
    md: &mut String,
    name: &str,
    scene: &Scene,
    frame: &vitreous::render::gpu::render::Frame,
) {
    let _ = writeln!(md, "### {name}\n");
    let eye = scene.camera.eye;
    for g in &scene.glass {
        let opts = ClassOptions {
            inside: true,
            fresnel: scene.fresnel,
            ..ClassOptions::default()
        };
        let Ok(set) = g.primitive.classes(eye, &opts) else {
            continue;
        };
        let mut reasons: Vec<(String, usize)> = Vec::new();
        for c in set.all() {
            let r = c.pruned.map_or("kept".to_string(), |p| p.to_string());
            match reasons.iter_mut().find(|e| e.0 == r) {
                Some(e) => e.1 += 1,
                None => reasons.push((r, 1)),
            }
        }
        let _ = writeln!(
            md,
            "- `{}`: {} classes of up to 4 events considered:",
            g.name,
            set.all().len()
        );
        for (r, n) in reasons {
            let _ = writeln!(md, "  - {n}: {r}");
        }
    }
    let drawn = frame.classes.iter().filter(|c| c.drawn).count();
    let gpu_solved = frame.classes.iter().filter(|c| c.solved_on_gpu).count();
    let before: usize = scene.meshes.iter().map(|m| m.indices.len()).sum();
    let _ = writeln!(
        md,
        "- Drawn: {drawn} layers (the direct view and the classes some sample's ray takes), each one pass of its meshes and one composite pass; {gpu_solved} of them solved on the GPU, the others by the core on the CPU (in compute mode with a tolerance, all of them: the adaptive tessellation's f64 answers).",
    );
    let _ = writeln!(
        md,
        "- Triangles: {before} in the scene, {} after tessellation at 0.5 px.",
        frame.tessellated_triangles
    );
    let _ = writeln!(md, "- Shader variants: {}.", frame.shaders.join(", "));
    let _ = writeln!(
        md,
        "- Left out (their light shows the background): {}.\n",
        frame.left_out.join("; ")
    );
}

/// The solver families of the stability table and their per-vertex error against the budget.
fn vertex_section(plan: &Plan, out: &Path) -> Result<String, Failure> {
    let cases = stability::cases();
    let mut families: Vec<String> = Vec::new();
    for c in &cases {
        if !families.iter().any(|f| f == c.solver) {
            families.push(c.solver.to_string());
        }
    }
    let mut md = String::from("## 2. Error against cost: per vertex\n\n");
    let _ = writeln!(
        md,
        "Every solvable instance of the stability table (random geometry and the extreme cases), solved with an iteration budget; the answer's eye ray is traced forward with exact Snell's law and its relative miss of the point measured (f64, and the f32 twin's ray in f64). Unsolved answers count as misses of 1. Median over the instances of each solver family.\n"
    );
    let mut f64_series = Vec::new();
    let mut f32_series = Vec::new();
    let mut hist_series = Vec::new();
    let mut hist_md = String::from(
        "| solver | instances | iterations to converge: median | 90th percentile | max |\n|---|---|---|---|---|\n",
    );
    let _ = writeln!(
        md,
        "| solver | budget | median miss f64 | solved f64 | median miss f32 | solved f32 |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|");
    for (k, fam) in families.iter().enumerate() {
        let inst: Vec<stability::Instance> = cases
            .iter()
            .filter(|c| c.solver == fam)
            .flat_map(|c| stability::instances(c, stability::SEED))
            .filter(|i| i.expect == stability::Expect::Solvable)
            .collect();
        if inst.is_empty() {
            continue;
        }
        let (mut p64, mut p32) = (Vec::new(), Vec::new());
        let mut converged_iters: Vec<f64> = Vec::new();
        for &budget in &plan.vertex_budgets {
            let opts = SolveOptions {
                max_iterations: budget,
                ..SolveOptions::default()
            };
            let att: Vec<stability::Attempt> =
                inst.iter().filter_map(|i| stability::attempt(i, &opts)).collect();
            let m64: Vec<f64> = att.iter().map(|a| a.miss_f64.unwrap_or(1.0).max(1e-18)).collect();
            let m32: Vec<f64> = att.iter().map(|a| a.miss_f32.unwrap_or(1.0).max(1e-18)).collect();
            let s64 = att.iter().filter(|a| a.miss_f64.is_some()).count();
            let s32 = att.iter().filter(|a| a.miss_f32.is_some()).count();
            let (a, b) = (median(&m64), median(&m32));
            p64.push((budget as f64, a));
            p32.push((budget as f64, b));
            let _ = writeln!(
                md,
                "| {fam} | {budget} | {a:.2e} | {s64}/{} | {b:.2e} | {s32}/{} |",
                att.len(),
                att.len()
            );
            if budget == *plan.vertex_budgets.last().unwrap_or(&64) {
                converged_iters = att
                    .iter()
                    .filter(|a| a.miss_f64.is_some())
                    .map(|a| a.iterations as f64)
                    .collect();
            }
        }
        converged_iters.sort_by(f64::total_cmp);
        // The histogram: the share of the family's instances converging in each count.
        let mut counts: Vec<(f64, f64)> = Vec::new();
        for &it in &converged_iters {
            match counts.iter_mut().find(|c| c.0 == it.max(1.0)) {
                Some(c) => c.1 += 1.0,
                None => counts.push((it.max(1.0), 1.0)),
            }
        }
        let n = converged_iters.len().max(1) as f64;
        hist_series.push(Series {
            name: fam.to_uppercase(),
            points: counts.into_iter().map(|(i, c)| (i, c / n)).collect(),
            color: PALETTE[k % PALETTE.len()],
            line: true,
            marker: Marker::Dot,
        });
        let q = |f: f64| {
            converged_iters
                .get(((converged_iters.len() as f64 - 1.0) * f) as usize)
                .copied()
                .unwrap_or(0.0)
        };
        let _ = writeln!(
            hist_md,
            "| {fam} | {} | {} | {} | {} |",
            converged_iters.len(),
            q(0.5),
            q(0.9),
            q(1.0)
        );
        f64_series.push(Series {
            name: fam.to_uppercase(),
            points: p64,
            color: PALETTE[k % PALETTE.len()],
            line: true,
            marker: Marker::Dot,
        });
        f32_series.push(Series {
            name: fam.to_uppercase(),
            points: p32,
            color: PALETTE[k % PALETTE.len()],
            line: true,
            marker: Marker::Ring,
        });
    }
    for (series, prec) in [(f64_series, "f64"), (f32_series, "f32")] {
        let file = format!("vertex-miss-{prec}.png");
        plot::draw(
            &Chart {
                title: format!("PER-VERTEX MISS AGAINST ITERATIONS ({})", prec.to_uppercase()),
                x_label: "ITERATION BUDGET".into(),
                y_label: "MEDIAN RELATIVE MISS".into(),
                log_x: true,
                log_y: true,
                series,
            },
            &out.join(&file),
        )?;
        let _ = writeln!(md, "\n![per-vertex miss, {prec}]({file})");
    }
    for s in &mut hist_series {
        s.points.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    plot::draw(
        &Chart {
            title: "ITERATIONS TO CONVERGE: HISTOGRAM".into(),
            x_label: "ITERATIONS (OR EVALUATIONS)".into(),
            y_label: "SHARE OF INSTANCES".into(),
            log_x: true,
            log_y: false,
            series: hist_series,
        },
        &out.join("vertex-iterations.png"),
    )?;
    let _ = writeln!(
        md,
        "\nIterations (or function evaluations) each family takes to converge, with the full budget:\n\n![iterations to converge](vertex-iterations.png)\n\n{hist_md}"
    );
    Ok(md)
}

/// What a user feels moving the camera: `vitreous bench` on every scene of the report.
fn moving_section(gpu: &Gpu, plan: &Plan, names: &[String], bar: &ProgressBar) -> Result<String, Failure> {
    use vitreous::bench::{BenchOptions, bench_scene};
    let opts = BenchOptions {
        frames: plan.frames.max(3),
        width: plan.width,
        height: plan.height,
        trace_frames: 2,
        ..BenchOptions::default()
    };
    let mut md = String::from(
        "## 3. A moving camera

",
    );
    let _ = writeln!(
        md,
        "`vitreous bench SCENE --frames {} --width {} --height {} --trace-frames {}`: the camera orbits the scene's target through {} degrees, every frame a new view, timed from the camera's change to the finished image (the view's preparation and the frame, one sample per pixel). The tracer at 1 sample per pixel on {} of the frames, and the renderer's mean FLIP against the tracer at {} x {} samples there, over the image and inside the glass.\n",
        opts.frames,
        opts.width,
        opts.height,
        opts.trace_frames,
        opts.sweep_deg,
        opts.trace_frames,
        opts.trace_spp,
        opts.trace_spp
    );
    let _ = writeln!(
        md,
        "| scene | frame ms (median, p95) | view's preparation ms | GPU frame ms | passes | draws | tracer 1 spp ms | tracer / frame | FLIP | FLIP in the glass |\n|---|---|---|---|---|---|---|---|---|---|"
    );
    for name in names {
        let scene = crate::commands::scene(name)?;
        let mut progress = |what: &str| bar.set_message(format!("moving camera: {what}"));
        let b = bench_scene(gpu, &scene, &opts, &mut progress)?;
        let _ = writeln!(
            md,
            "| {} | {:.0} ({:.0}) | {:.0} | {:.1} | {} | {} | {:.0} | {:.2} | {:.4} | {} |",
            b.scene,
            b.frame_ms_median,
            b.frame_ms_p95,
            b.view_cpu_ms_median,
            b.gpu_frame_ms_median,
            b.passes,
            b.draws,
            b.trace_1spp_ms,
            b.speedup_vs_trace,
            b.flip_vs_trace,
            b.flip_vs_trace_glass.map_or("-".into(), |g| format!("{g:.4}"))
        );
    }
    md.push('\n');
    bar.inc(1);
    Ok(md)
}

/// Frame and solve time against vertices and against resolution.
fn cost_section(gpu: &Gpu, plan: &Plan, out: &Path, bar: &ProgressBar) -> Result<String, Failure> {
    let scene = assets::builtin(assets::DEFAULT_SCENE)?;
    let mut md = String::from("## 4. Cost against size\n\n");
    let _ = writeln!(
        md,
        "The default scene (`{}`), its card tessellated uniformly (no adaptive refinement) to ever more vertices at {} x {}, then at the default tessellation against the image size (one sample per pixel). Medians of {} frames.\n",
        assets::DEFAULT_SCENE,
        plan.width,
        plan.height,
        plan.frames
    );
    let _ = writeln!(
        md,
        "| vertices | triangles | ms/frame | solve ms | classify ms (per view) | raster ms |\n|---|---|---|---|---|---|"
    );
    let (mut frame_pts, mut solve_pts) = (Vec::new(), Vec::new());
    for &e in &plan.edges {
        bar.set_message(format!("cost: edges of 1/{:.0}", 1.0 / e));
        let opts = RenderOptions {
            width: plan.width,
            height: plan.height,
            max_edge: e,
            tolerance: None,
            ..RenderOptions::default()
        };
        match Renderer::new(gpu, &scene, &opts) {
            Ok(r) => {
                r.frame(gpu)?;
                let t: Vec<_> = (0..plan.frames.max(1))
                    .map(|_| r.frame_by_stage(gpu))
                    .collect::<Result<_, _>>()?;
                let f = r.image(gpu)?;
                let nv = 3 * f.tessellated_triangles / 2;
                let med = |g: fn(&vitreous::render::gpu::render::Timing) -> f64| {
                    median(&t.iter().map(g).collect::<Vec<_>>())
                };
                let _ = writeln!(
                    md,
                    "| ~{nv} | {} | {:.1} | {:.2} | {:.1} | {:.1} |",
                    f.tessellated_triangles,
                    med(|t| t.total_ms),
                    med(|t| t.solve_ms),
                    r.prepare_stage_ms("pixel classification"),
                    med(|t| t.raster_ms)
                );
                frame_pts.push((nv as f64, med(|t| t.total_ms)));
                solve_pts.push((nv as f64, med(|t| t.solve_ms).max(1e-3)));
            }
            Err(err) => {
                let _ = writeln!(md, "| (edges of 1/{:.0}) | refused: {err} | | | | |", 1.0 / e);
            }
        }
        bar.inc(1);
    }
    let file = "cost-vertices.png";
    cost_chart(
        "COST AGAINST VERTICES",
        "OBJECT VERTICES (AFTER TESSELLATION)",
        [("FRAME", frame_pts), ("SOLVE", solve_pts)],
        &out.join(file),
    )?;
    let _ = writeln!(md, "\n![cost against vertices]({file})\n");
    let _ = writeln!(
        md,
        "| size | ms/frame | solve ms | classify ms (per view) | raster ms | prepare ms |\n|---|---|---|---|---|---|"
    );
    let (mut res_pts, mut cls_pts) = (Vec::new(), Vec::new());
    for &n in &plan.resolutions {
        bar.set_message(format!("cost: {n} x {n}"));
        let opts = RenderOptions {
            width: n,
            height: n,
            supersample: 1,
            ..RenderOptions::default()
        };
        let start = Instant::now();
        match Renderer::new(gpu, &scene, &opts) {
            Ok(r) => {
                let prep = start.elapsed().as_secs_f64() * 1e3;
                r.frame(gpu)?;
                let t: Vec<_> = (0..plan.frames.max(1))
                    .map(|_| r.frame_by_stage(gpu))
                    .collect::<Result<_, _>>()?;
                let med = |g: fn(&vitreous::render::gpu::render::Timing) -> f64| {
                    median(&t.iter().map(g).collect::<Vec<_>>())
                };
                let _ = writeln!(
                    md,
                    "| {n} | {:.1} | {:.2} | {:.1} | {:.1} | {prep:.0} |",
                    med(|t| t.total_ms),
                    med(|t| t.solve_ms),
                    r.prepare_stage_ms("pixel classification"),
                    med(|t| t.raster_ms)
                );
                res_pts.push(((n * n) as f64, med(|t| t.total_ms)));
                cls_pts.push((
                    (n * n) as f64,
                    r.prepare_stage_ms("pixel classification").max(1e-3),
                ));
            }
            Err(err) => {
                let _ = writeln!(md, "| {n} | refused: {err} | | | | |");
            }
        }
        bar.inc(1);
    }
    let file = "cost-resolution.png";
    cost_chart(
        "COST AGAINST RESOLUTION",
        "PIXELS",
        [("FRAME", res_pts), ("CLASSIFY", cls_pts)],
        &out.join(file),
    )?;
    let _ = writeln!(md, "\n![cost against resolution]({file})\n");
    Ok(md)
}

/// A log-log chart of two timings (ms) against a size.
fn cost_chart(
    title: &str,
    x_label: &str,
    series: [(&str, Vec<(f64, f64)>); 2],
    path: &Path,
) -> Result<(), Failure> {
    let [(a, pa), (b, pb)] = series;
    let one = |name: &str, points, color, marker| Series {
        name: name.into(),
        points,
        color,
        line: true,
        marker,
    };
    plot::draw(
        &Chart {
            title: title.into(),
            x_label: x_label.into(),
            y_label: "MS".into(),
            log_x: true,
            log_y: true,
            series: vec![
                one(a, pa, PALETTE[0], Marker::Dot),
                one(b, pb, PALETTE[3], Marker::Ring),
            ],
        },
        path,
    )
    .map_err(Failure::from)
}

fn stability_section() -> String {
    let reports = stability::run_all();
    let passed = reports.iter().filter(|r| r.passed()).count();
    let mut md = format!(
        "## 5. Numerical stability\n\nThe `vitreous stability` table (seed {}): {passed} of {} rows pass. Each answer's eye ray is traced forward with exact Snell's law; the miss is relative to the path's length. The worst case of each row names its inputs, so that it can be rerun. Condition: the largest estimate of the virtual vertex's relative condition number on the point (1 for a point seen directly); fragile: solved answers flagged as within rounding of their class's boundary (the critical angle, grazing).\n\n",
        stability::SEED,
        reports.len()
    );
    let _ = writeln!(
        md,
        "| case | solver | instances | max miss f64 | bound | max f32 deviation | condition | fragile | failures | result | worst case |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|");
    for r in &reports {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {:.2e} | {:.0e} | {:.2e} | {:.1e} | {} | {} | {} | {} |",
            r.name,
            r.solver,
            r.instances,
            r.max_rel_miss_f64,
            r.f64_bound,
            r.max_rel_dev_f32,
            r.max_condition,
            r.fragile,
            r.failures + r.false_solutions,
            if r.passed() { "pass" } else { "FAIL" },
            r.worst.replace('|', "/")
        );
    }
    md.push('\n');
    md
}

fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into())
}

fn command_line(cmd: &str, args: &[&str]) -> Option<String> {
    let out = std::process::Command::new(cmd).args(args).output().ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

fn machine_line(gpu: &Gpu) -> String {
    format!(
        "{}, {} ({} cores), commit {}",
        command_line("date", &["-u", "+%Y-%m-%d %H:%M UTC"]).unwrap_or_else(|| "an unknown date".into()),
        gpu.describe(),
        std::thread::available_parallelism().map_or(0, |n| n.get()),
        command_line("git", &["rev-parse", "--short", "HEAD"]).unwrap_or_else(|| "unknown".into())
    )
}

fn machine_block(gpu: &Gpu) -> String {
    format!(
        "- Adapter: {} (backend {:?}, device type {:?}, driver {} {})\n- CPU: {}, {} cores available\n- Date: {}\n- Commit: {}\n",
        gpu.info.name,
        gpu.info.backend,
        gpu.info.device_type,
        gpu.info.driver,
        gpu.info.driver_info,
        cpu_model(),
        std::thread::available_parallelism().map_or(0, |n| n.get()),
        command_line("date", &["-u", "+%Y-%m-%d %H:%M UTC"]).unwrap_or_else(|| "unknown".into()),
        command_line("git", &["rev-parse", "HEAD"]).unwrap_or_else(|| "unknown".into())
    )
}
