//! The simulated board on a pseudo-terminal, paced to real time, so that
//! `host-tool record`, picocom or screen open it as they would a board.

use super::Simulation;
use crate::interrupt;
use serialport::SerialPort;
use std::io::{ErrorKind, Read, Write};
use std::time::{Duration, Instant};

/// Simulated time run between looks at the terminal, s.
const SLICE_S: f64 = 0.002;
/// Output kept while nothing reads the terminal, bytes (about 1.4 s at
/// 115200 baud, so that a reader that comes late is not fed stale seconds);
/// older bytes are dropped beyond it.
const UNREAD_LIMIT: usize = 16 * 1024;

/// What happened on the terminal.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PtyActivity {
    /// Bytes the firmware sent that nothing read in time: a
    /// board's USB serial bridge drops them the same way when no program
    /// reads the port.
    pub bytes_dropped: u64,
}

/// Runs `simulation` with its UART on a new pseudo-terminal, whose path
/// `announce` receives first, until `limit_s` of simulated time (or Ctrl-C,
/// SIGTERM, SIGHUP when `None`).
pub fn run(
    simulation: &mut Simulation,
    limit_s: Option<f64>,
    announce: impl FnOnce(&str),
) -> Result<PtyActivity, String> {
    let (mut master, slave) =
        serialport::TTYPort::pair().map_err(|e| format!("cannot open a pseudo-terminal: {e}"))?;
    let path = slave.name().ok_or("the pseudo-terminal has no name")?;
    // A full terminal must not stall the simulation: what it cannot take at
    // once waits in `pending`, up to UNREAD_LIMIT.
    master
        .set_timeout(Duration::from_millis(1))
        .map_err(|e| format!("pty: {e}"))?;
    interrupt::catch()?;
    announce(&path);
    let mut activity = PtyActivity::default();
    let mut pending = std::collections::VecDeque::new();
    let started = Instant::now();
    while !interrupt::requested() && limit_s.is_none_or(|limit| simulation.now_s() < limit) {
        simulation.run_for(SLICE_S, |bytes| pending.extend(bytes));
        simulation.discard_output();
        while !pending.is_empty() {
            let (front, _) = pending.as_slices();
            match master.write(front) {
                Ok(0) => break,
                Ok(n) => drop(pending.drain(..n)),
                Err(e) if e.kind() == ErrorKind::Interrupted => {}
                Err(e) if matches!(e.kind(), ErrorKind::TimedOut | ErrorKind::WouldBlock) => break,
                Err(e) => return Err(format!("pty write: {e}")),
            }
        }
        if pending.len() > UNREAD_LIMIT {
            let excess = pending.len() - UNREAD_LIMIT;
            pending.drain(..excess);
            activity.bytes_dropped += excess as u64;
        }
        if master.bytes_to_read().unwrap_or(0) > 0 {
            let mut typed = [0u8; 64];
            if let Ok(n) = master.read(&mut typed) {
                simulation.send(&typed[..n]);
            }
        }
        // Real time: never run ahead of the wall clock.
        let ahead = simulation.now_s() - started.elapsed().as_secs_f64();
        if ahead > 0.0 {
            std::thread::sleep(Duration::from_secs_f64(ahead));
        }
    }
    drop(slave);
    Ok(activity)
}
