//! The drivers' own lines on stderr, kept out of the tool's output unless asked (`-v`): opening a
//! device prints, for example, Mesa's "XDG_RUNTIME_DIR is invalid or not set" where no desktop
//! session is running, which says nothing about the work.
use std::sync::atomic::{AtomicBool, Ordering};

static VERBOSE: AtomicBool = AtomicBool::new(false);

/// Whether the drivers' lines are shown (`-v`).
pub fn set_verbose(on: bool) {
    VERBOSE.store(on, Ordering::Relaxed);
}

/// Runs `f` with stderr sent to /dev/null (on Unix, unless verbose): the tool's own errors are
/// returned, not printed, by what runs here.
pub fn quietly<T>(f: impl FnOnce() -> T) -> T {
    if VERBOSE.load(Ordering::Relaxed) {
        return f();
    }
    let _muted = Muted::new();
    f()
}

/// stderr redirected to /dev/null while it lives, restored when dropped (a panic included).
struct Muted {
    #[cfg(unix)]
    saved: Option<libc::c_int>,
}

impl Muted {
    #[cfg(unix)]
    fn new() -> Self {
        // SAFETY: plain descriptor calls on fd 2 and descriptors opened here; every failure
        // leaves stderr as it was.
        unsafe {
            let null = libc::open(c"/dev/null".as_ptr(), libc::O_WRONLY);
            if null < 0 {
                return Self { saved: None };
            }
            let saved = libc::dup(2);
            if saved < 0 || libc::dup2(null, 2) < 0 {
                libc::close(null);
                if saved >= 0 {
                    libc::close(saved);
                }
                return Self { saved: None };
            }
            libc::close(null);
            Self { saved: Some(saved) }
        }
    }

    #[cfg(not(unix))]
    fn new() -> Self {
        Self {}
    }
}

impl Drop for Muted {
    fn drop(&mut self) {
        #[cfg(unix)]
        if let Some(saved) = self.saved {
            // SAFETY: `saved` is the descriptor duplicated from stderr in `new`.
            unsafe {
                libc::dup2(saved, 2);
                libc::close(saved);
            }
        }
    }
}
