//! Stopping on request: Ctrl-C (SIGINT), SIGTERM (`timeout`, `kill`, a
//! service manager) and SIGHUP (the terminal was closed). The long-running
//! commands ([`catch`]) poll one flag that the signals set, so that each
//! ends its work cleanly: a recording gets its summary and footer, a
//! simulation its last line. The others ([`end_cleanly`]) stop at once,
//! with the temporary files of their unfinished outputs removed, killed by
//! SIGINT as a shell expects of a command interrupted with Ctrl-C (so that
//! a loop of them stops too).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::OnceLock;

static REQUESTED: AtomicBool = AtomicBool::new(false);
/// The signals set [`REQUESTED`] (else they end the process).
static POLLED: AtomicBool = AtomicBool::new(false);

/// Exit status after a signal, should re-raising it fail: 128 + SIGINT's
/// number, as a shell reports.
const SIGNALLED: i32 = 130;

/// Ends the process by SIGINT (ctrlc does not tell which of the three
/// signals came; Ctrl-C is the one a person sends).
fn die_by_sigint() {
    // SAFETY: restoring the default action and raising a signal in our
    // own process.
    unsafe {
        libc::signal(libc::SIGINT, libc::SIG_DFL);
        libc::raise(libc::SIGINT);
    }
}

/// The one handler of the three signals (once per process; later calls
/// return the first call's result).
fn install() -> Result<(), String> {
    static INSTALLED: OnceLock<Result<(), String>> = OnceLock::new();
    INSTALLED
        .get_or_init(|| {
            ctrlc::set_handler(|| {
                if POLLED.load(Ordering::SeqCst) {
                    REQUESTED.store(true, Ordering::SeqCst);
                } else {
                    crate::output::remove_temporaries_and_exit(die_by_sigint, SIGNALLED);
                }
            })
            .map_err(|e| format!("cannot catch Ctrl-C, SIGTERM and SIGHUP: {e}"))
        })
        .clone()
}

/// Catches the three signals from now on: they set the flag that
/// [`requested`] reads.
pub fn catch() -> Result<(), String> {
    POLLED.store(true, Ordering::SeqCst);
    install()
}

/// Makes the three signals end the process at once (by SIGINT), after
/// removing the temporary files and folders of unfinished outputs (see
/// [`crate::output`]).
pub fn end_cleanly() -> Result<(), String> {
    install()
}

/// Whether one of the signals has arrived.
pub fn requested() -> bool {
    REQUESTED.load(Ordering::SeqCst)
}
