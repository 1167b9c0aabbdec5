//! Stopping on request. Ctrl-C (SIGINT), SIGTERM (`timeout`, `kill`, a
//! service manager) and SIGHUP (the terminal was closed) all set one flag
//! that the long-running commands poll, so that each ends its work cleanly:
//! a recording gets its summary and footer, a simulation its last line.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::OnceLock;

static REQUESTED: AtomicBool = AtomicBool::new(false);

/// Catches the three signals from now on (once per process; later calls
/// return the first call's result).
pub fn catch() -> Result<(), String> {
    static INSTALLED: OnceLock<Result<(), String>> = OnceLock::new();
    INSTALLED
        .get_or_init(|| {
            ctrlc::set_handler(|| REQUESTED.store(true, Ordering::SeqCst))
                .map_err(|e| format!("cannot catch Ctrl-C, SIGTERM and SIGHUP: {e}"))
        })
        .clone()
}

/// Whether one of the signals has arrived.
pub fn requested() -> bool {
    REQUESTED.load(Ordering::SeqCst)
}
