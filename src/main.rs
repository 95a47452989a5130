//! `vitreous`: the command-line tool.
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use vitreous::stability;

#[derive(Parser)]
#[command(
    name = "vitreous",
    version,
    about = "Virtual-vertex reflection and refraction through glass"
)]
struct Cli {
    /// Show the drivers' own messages (hidden by default: they say nothing about the work).
    #[arg(short, long, global = true)]
    verbose: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Runs the solvers on their stiff and extreme cases and checks every answer against physics.
    Stability {
        /// Print one JSON object instead of a table.
        #[arg(long)]
        json: bool,
        /// The seed of the random geometry.
        #[arg(long, default_value_t = stability::SEED)]
        seed: u64,
    },
    /// Traces a scene exactly (the reference): colour, path-class map, per-class layers.
    Trace(commands::TraceArgs),
    /// Renders a scene with the chapter's method on the GPU (virtual vertices, rasterised).
    Render(commands::RenderArgs),
    /// Moves the camera along an orbit and times every frame as a user feels it, against the tracer.
    Bench(commands::BenchArgs),
    /// Measures the GPU image against the exact reference inside the glass and over the image,
    /// and the share of the glass's light the renderer leaves out.
    Fidelity(commands::FidelityArgs),
    /// Lists the built-in scenes.
    Scenes,
    /// Compares two images: mean FLIP, PSNR, pixels over FLIP 0.1, class agreement.
    Compare(commands::CompareArgs),
    /// Writes a report: error against run time, numerical stability, what each scene needed.
    Report(report::ReportArgs),
    /// Writes the built-in scenes as glTF into a folder (default `assets/scenes`).
    Assets {
        /// The folder.
        #[arg(default_value = "assets/scenes")]
        dir: std::path::PathBuf,
    },
}

mod commands;
mod quiet;
mod report;

fn main() -> ExitCode {
    let cli = Cli::parse();
    quiet::set_verbose(cli.verbose);
    match cli.command {
        Command::Stability { json, seed } => run_stability(json, seed),
        Command::Trace(a) => commands::report(commands::trace(&a)),
        Command::Render(a) => commands::report(commands::render(&a)),
        Command::Bench(a) => commands::report(commands::bench(&a)),
        Command::Fidelity(a) => commands::report(commands::fidelity(&a)),
        Command::Scenes => {
            for (name, line) in vitreous::render::assets::SCENES {
                println!("{name:18} {line}");
            }
            ExitCode::SUCCESS
        }
        Command::Compare(a) => commands::report(commands::compare(&a)),
        Command::Assets { dir } => commands::report(commands::assets(&dir)),
        Command::Report(a) => commands::report(report::run(&a)),
    }
}

fn run_stability(json: bool, seed: u64) -> ExitCode {
    let cases = stability::cases();
    let mut reports = Vec::with_capacity(cases.len());
    for (i, c) in cases.iter().enumerate() {
        if !json {
            eprint!("\r[{}/{}] {:<44}", i + 1, cases.len(), c.name);
        }
        reports.push(stability::run_case(c, seed));
    }
    let passed = reports.iter().all(|r| r.passed());
    if json {
        let out = serde_json::json!({
            "seed": seed,
            "f64_bound": stability::F64_BOUND,
            "f32_bound": stability::F32_BOUND,
            "passed": passed,
            "cases": reports.iter().map(|r| {
                let mut v = serde_json::to_value(r).expect("serialisable");
                v["passed"] = serde_json::Value::Bool(r.passed());
                v
            }).collect::<Vec<_>>(),
        });
        println!("{}", serde_json::to_string_pretty(&out).expect("serialisable"));
    } else {
        eprint!("\r{:<60}\r", "");
        println!(
            "{:<40} {:<11} {:>5} {:>11} {:>7} {:>8} {:>5} {:>11} {:>11} {:>5} {:>5} {:>9} {:>7}  result",
            "case",
            "solver",
            "n",
            "miss f64",
            "bound",
            "of bound",
            "ampl",
            "miss f32",
            "dev f32",
            "iter",
            "fail",
            "cond",
            "fragile"
        );
        for r in &reports {
            let dev = if r.f32_checked {
                format!("{:.2e}", r.max_rel_dev_f32)
            } else {
                format!("({:.1e})", r.max_rel_dev_f32)
            };
            println!(
                "{:<40} {:<11} {:>5} {:>11.2e} {:>7.0e} {:>8.3} {:>5} {:>11.2e} {:>11} {:>5} {:>5} {:>9.1e} {:>7}  {}",
                r.name,
                r.solver,
                r.instances,
                r.max_rel_miss_f64,
                r.f64_bound,
                r.max_miss_of_bound,
                r.amplified,
                r.max_rel_miss_f32,
                dev,
                r.max_iterations,
                r.failures + r.false_solutions,
                r.max_condition,
                r.fragile,
                if r.passed() { "pass" } else { "FAIL" }
            );
        }
        println!(
            "bounds: f64 relative miss <= the bound column, or 32 ulp of the path's amplification of rounding for the 'ampl' instances (of bound: the worst miss over its bound); f32 deviation from f64 <= {:.0e} (in parentheses: not held, scene beyond f32); every answer traced by the independent oracle; cond: the largest condition estimate of the virtual vertex on the point, fragile: answers flagged within rounding of their class's boundary",
            stability::F32_BOUND
        );
        for r in reports.iter().filter(|r| !r.passed()) {
            println!("worst of {}: {}", r.name, r.worst);
        }
    }
    if passed {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    }
}
