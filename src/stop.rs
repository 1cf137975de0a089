//! The stop flag: SIGINT and SIGTERM ask every run of this process to stop after its episode.

use std::sync::atomic::{AtomicBool, Ordering};

static STOP: AtomicBool = AtomicBool::new(false);

/// Route Ctrl-C and SIGTERM to the stop flag (once per process; later calls do nothing).
pub fn install_handler() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let _ = ctrlc::set_handler(|| STOP.store(true, Ordering::SeqCst));
    });
}

/// A stop was asked for.
pub fn requested() -> bool {
    STOP.load(Ordering::SeqCst)
}
