//! What the root package's test binaries share.
use std::io::Write as _;
use vitreous::render::gpu::{Backend, Gpu};

/// The best GPU adapter (`WGPU_ADAPTER_NAME` narrows the choice), or `None` with a loud notice
/// that the GPU checks are skipped; when `CI` is set, no adapter is a failure, never a skip.
pub fn gpu() -> Option<Gpu> {
    match Gpu::new(Backend::Auto, None) {
        Ok(g) => {
            eprintln!("GPU checks on {}", g.describe());
            Some(g)
        }
        Err(e) if std::env::var_os("CI").is_some() => panic!("CI is set and there is no GPU: {e}"),
        Err(e) => {
            skip(&format!("(the GPU checks): no GPU adapter: {e}"));
            None
        }
    }
}

/// Says loudly that a check did not run, and why; when `CI` is set, fails instead.
pub fn skip(why: &str) {
    if std::env::var_os("CI").is_some() {
        panic!("CI is set and a check cannot run: {why}");
    }
    // Straight to the process's stderr, not `eprintln!`: the test harness captures that and
    // shows it only for a failing test, so a skip would pass as a plain `ok`.
    let _ = writeln!(std::io::stderr(), "\n*** SKIPPED {why} ***\n");
}
