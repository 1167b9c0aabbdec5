//! `host-tool record`: a board's binary stream (or `sim --pty`'s) to an MCAP
//! file, with what the user needs to know on the way: progress, a warning
//! when nothing arrives, the host estimators' calibration, and why it
//! stopped.
//!
//! The MCAP writing is [`Recorder`] (`recorder.rs`), its JSON schemas are in
//! `schemas.rs`, the live view in `live.rs`, and `recover.rs` rewrites what
//! a killed recorder left.

pub mod live;
mod recorder;
pub mod recover;
pub mod schemas;

pub use recorder::{
    device_frame, host_pipeline_config, Counts, HostCalibration, RecordError, Recorder,
    FLUSH_PERIOD,
};

use crate::interrupt;
use std::io::{BufWriter, ErrorKind, IsTerminal, Write};
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// The baud rate the firmware starts at.
pub const START_BAUD: u32 = 115_200;
/// The baud rates the firmware switches to, and the key for each.
pub const BAUD_KEYS: [(u32, u8); 3] = [(115_200, b'0'), (500_000, b'5'), (1_000_000, b'1')];
/// The sample rates the firmware steps through with `+` and `-`.
pub const SAMPLE_RATES_HZ: [u16; 4] = [100, 200, 500, 1000];
/// The share of the link that raw frames may take: the rest is headroom for
/// events, device info and clock error.
const LINK_SHARE: f64 = 0.9;
/// How long the board may take to reach the rate and baud asked for.
const SETUP_TIMEOUT: Duration = Duration::from_secs(10);

/// Bytes a raw-sample frame takes on the wire.
fn raw_frame_bytes() -> usize {
    let mut frame = [0u8; protocol::MAX_FRAME];
    protocol::Message::Raw(protocol::RawFrame::default()).encode(0, &mut frame)
}

/// Refuses a rate and baud that the firmware has not, or whose raw frames
/// the link cannot carry, saying what would fit.
pub fn check_link(rate_hz: Option<u16>, baud: u32) -> Result<(), String> {
    if !BAUD_KEYS.iter().any(|&(b, _)| b == baud) {
        return Err(format!(
            "the firmware runs at 115200, 500000 or 1000000 baud, not {baud}"
        ));
    }
    let Some(rate) = rate_hz else { return Ok(()) };
    if !SAMPLE_RATES_HZ.contains(&rate) {
        return Err(format!(
            "the firmware samples at 100, 200, 500 or 1000 Hz, not {rate}"
        ));
    }
    // 8N1: ten bits a byte.
    let bytes_per_s = f64::from(baud) / 10.0;
    let frame = raw_frame_bytes() as f64;
    let fits_hz = (bytes_per_s * LINK_SHARE / frame).floor();
    if f64::from(rate) > fits_hz {
        let faster = BAUD_KEYS
            .iter()
            .find(|&&(b, _)| f64::from(b) / 10.0 * LINK_SHARE / frame >= f64::from(rate))
            .map_or_else(String::new, |(b, _)| format!(" (--baud {b} carries it)"));
        return Err(format!(
            "{rate} Hz of raw frames ({frame:.0} bytes each) needs {:.0} B/s; {baud} baud carries \
             {bytes_per_s:.0} B/s, so at most {fits_hz:.0} Hz with room for the rest{faster}",
            f64::from(rate) * frame
        ));
    }
    Ok(())
}

/// After this long without a frame the user is warned.
pub const SILENCE_WARNING: Duration = Duration::from_secs(2);
/// How often the device is asked again for frames, or for its information.
const ASK_AGAIN: Duration = Duration::from_secs(1);

/// What `host-tool record` was asked to do.
#[derive(Clone, Debug)]
pub struct RecordOptions {
    /// Serial port, e.g. /dev/ttyACM0.
    pub port: String,
    /// The baud rate to record at: the firmware starts at 115200 and is
    /// switched after its banner (one of [`BAUD_KEYS`]).
    pub baud: u32,
    /// The sample rate to record at (one of [`SAMPLE_RATES_HZ`]), set on the
    /// board after its banner; `None` keeps the board's.
    pub rate_hz: Option<u16>,
    /// Output MCAP file.
    pub out: PathBuf,
    /// Stop after this long (else on Ctrl-C, SIGTERM or SIGHUP).
    pub duration_s: Option<f64>,
    /// Wait this long, counting down, before recording.
    pub delay_s: f64,
    /// Replace an existing file at `out`.
    pub force: bool,
    /// Serve the recording live to the Foxglove app on this port.
    pub live_port: Option<u16>,
}

/// Why a recording ended.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum StopReason {
    /// `--duration` was reached.
    DurationReached,
    /// Ctrl-C, SIGTERM or SIGHUP.
    Interrupted,
    /// The port failed, e.g. the board was unplugged.
    PortGone(String),
    /// The file could not be written.
    WriteFailed(String),
    /// The board did not take the rate or baud asked for.
    SetupFailed(String),
}

impl std::fmt::Display for StopReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StopReason::DurationReached => f.write_str("the duration was reached"),
            StopReason::Interrupted => f.write_str("interrupted (Ctrl-C, SIGTERM or SIGHUP)"),
            StopReason::PortGone(why) => write!(f, "the port went away ({why})"),
            StopReason::WriteFailed(why) => write!(f, "the file could not be written ({why})"),
            StopReason::SetupFailed(why) => write!(f, "the board could not be set up ({why})"),
        }
    }
}

/// Writes a line to stderr; a closed terminal (SIGHUP) must not stop the
/// recording from being finished, so failures are ignored.
fn say(text: &str) {
    let _ = writeln!(std::io::stderr(), "{text}");
}

/// Records until the duration, a signal, or a failure; prints a summary
/// that says which. An error is returned only when nothing could be
/// recorded (the port or the file cannot be opened).
pub fn record(options: &RecordOptions) -> Result<StopReason, String> {
    check_link(options.rate_hz, options.baud)?;
    // Refused before anything else, but created (or, with --force,
    // replaced) only once the countdown is over.
    crate::output::check_new(&options.out, &[], options.force)?;
    let port = &options.port;
    let mut serial = serialport::new(port, START_BAUD)
        .timeout(Duration::from_millis(100))
        .open()
        .map_err(|e| format!("cannot open {port}: {e}"))?;
    interrupt::catch()?;
    // The live view first: Foxglove can connect during the countdown, and a
    // port in use fails the run before any file is touched.
    let live = match options.live_port {
        Some(port) => {
            let live = recorder::serve_live(port).map_err(|e| e.to_string())?;
            say(&format!(
                "host-tool record: live: ws://127.0.0.1:{} (Foxglove: Open connection, Foxglove WebSocket; layout docs/foxglove-layout.json)",
                live.port()
            ));
            Some(live)
        }
        None => None,
    };
    if !count_down(options.delay_s) {
        say("host-tool record: stopped before the recording began; nothing written");
        return Ok(StopReason::Interrupted);
    }
    // What arrived during the countdown is not part of the recording.
    let _ = serial.clear(serialport::ClearBuffer::Input);
    let file = crate::output::create(&options.out, &[], options.force)?;
    let mut recorder = match Recorder::new(BufWriter::new(DurableFile(file))) {
        Ok(recorder) => recorder,
        Err(e) => {
            let _ = std::fs::remove_file(&options.out);
            return Err(e.to_string());
        }
    };
    if let Some(live) = live {
        recorder.attach_live(live);
    }
    let mut session = Session::new(options);
    let reason = session.run(&mut *serial, &mut recorder);
    // Back to text, at the start-up baud, for the next terminal.
    let _ = serial.write_all(if session.baud_switched { b"T0" } else { b"T" });
    session.finish(recorder, reason)
}

/// The recording's file, whose `flush` (once a second, after a chunk is
/// closed) also reaches the disk: after a power cut, `recover` finds every
/// chunk but the last second's.
struct DurableFile(std::fs::File);

impl Write for DurableFile {
    fn write(&mut self, bytes: &[u8]) -> std::io::Result<usize> {
        self.0.write(bytes)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.0.sync_data()
    }
}

impl std::io::Seek for DurableFile {
    fn seek(&mut self, to: std::io::SeekFrom) -> std::io::Result<u64> {
        self.0.seek(to)
    }
}

/// Counts down `seconds` on stderr; false when interrupted meanwhile.
fn count_down(seconds: f64) -> bool {
    if seconds <= 0.0 {
        return true;
    }
    let until = Instant::now() + Duration::from_secs_f64(seconds);
    let mut shown = u64::MAX;
    while let Some(left) = until.checked_duration_since(Instant::now()) {
        if interrupt::requested() {
            return false;
        }
        let whole = left.as_secs() + 1;
        if whole != shown {
            shown = whole;
            say(&format!("host-tool record: starting in {whole} s"));
        }
        std::thread::sleep(left.min(Duration::from_millis(50)));
    }
    !interrupt::requested()
}

/// The state of one recording run.
struct Session<'a> {
    options: &'a RecordOptions,
    decoder: protocol::Decoder,
    started: Instant,
    asked_at: Option<Instant>,
    last_frame_at: Option<Instant>,
    warned_silent: bool,
    /// The host calibration as last told: its generation, restarts, and
    /// whether it was still calibrating.
    host_generation_seen: u32,
    host_restarts_seen: u16,
    host_was_calibrating: bool,
    last_status: Instant,
    last_raw: (u64, Instant),
    rate_hz: f64,
    on_terminal: bool,
    /// Until the board runs at the rate and baud asked for: frames are not
    /// recorded meanwhile.
    setting_up: Option<Instant>,
    /// The rate of the board's last device info.
    board_rate_hz: Option<u16>,
    stepped_at: Option<Instant>,
    baud_switched: bool,
}

impl<'a> Session<'a> {
    fn new(options: &'a RecordOptions) -> Self {
        let now = Instant::now();
        Self {
            options,
            decoder: protocol::Decoder::new(),
            started: now,
            asked_at: None,
            last_frame_at: None,
            warned_silent: false,
            host_generation_seen: 0,
            host_restarts_seen: 0,
            host_was_calibrating: true,
            last_status: now,
            last_raw: (0, now),
            rate_hz: 0.0,
            on_terminal: std::io::stderr().is_terminal(),
            setting_up: (options.rate_hz.is_some() || options.baud != START_BAUD).then_some(now),
            board_rate_hz: None,
            stepped_at: None,
            baud_switched: false,
        }
    }

    /// A message for the user, kept in the recording's log too.
    fn tell<W: Write + std::io::Seek>(&self, recorder: &mut Recorder<W>, level: u8, text: &str) {
        if self.on_terminal {
            let _ = write!(std::io::stderr(), "\r\x1b[K");
        }
        say(&format!("host-tool record: {text}"));
        let _ = recorder.log(level, text);
    }

    fn run<W: Write + std::io::Seek>(
        &mut self,
        serial: &mut dyn serialport::SerialPort,
        recorder: &mut Recorder<W>,
    ) -> StopReason {
        let mut buffer = [0u8; 1024];
        loop {
            if interrupt::requested() {
                return StopReason::Interrupted;
            }
            if self.setting_up.is_none()
                && self
                    .options
                    .duration_s
                    .is_some_and(|d| self.started.elapsed().as_secs_f64() >= d)
            {
                return StopReason::DurationReached;
            }
            if let Err(e) = self.ask_if_needed(serial, recorder) {
                return StopReason::PortGone(e.to_string());
            }
            let n = match serial.read(&mut buffer) {
                Ok(n) => n,
                Err(e) if matches!(e.kind(), ErrorKind::TimedOut | ErrorKind::Interrupted) => 0,
                Err(e) => return StopReason::PortGone(e.to_string()),
            };
            let mut failure = None;
            let mut any_frame = false;
            let recording = self.setting_up.is_none();
            let mut board_rate = self.board_rate_hz;
            self.decoder.feed(&buffer[..n], |frame| {
                if let Ok(frame) = frame {
                    any_frame = true;
                    if let protocol::Message::DeviceInfo(info) = frame.message {
                        board_rate = Some(info.sample_rate_hz);
                    }
                    if !recording {
                        return;
                    }
                    if let Err(e) = recorder.record(&frame) {
                        failure = Some(e.to_string());
                    }
                }
            });
            self.board_rate_hz = board_rate;
            if let Some(e) = failure {
                return StopReason::WriteFailed(e);
            }
            if any_frame {
                self.last_frame_at = Some(Instant::now());
                if self.warned_silent {
                    self.warned_silent = false;
                    self.tell(recorder, 2, "frames are arriving again");
                }
            }
            if self.setting_up.is_some() {
                match self.set_up(serial, recorder) {
                    Ok(()) => {}
                    Err(reason) => return reason,
                }
            }
            if let Err(e) = recorder.flush_if_due() {
                return StopReason::WriteFailed(e.to_string());
            }
            self.warn_if_silent(recorder);
            self.follow_host_calibration(recorder);
            self.show_status(recorder);
        }
    }

    /// Asks for binary frames while none come (opening the port resets an
    /// Uno, whose bootloader swallows the first key for a second or two, and
    /// a board that reset is back in text mode), and for the device's
    /// information until it has come (a board already streaming frames
    /// sends it again on `X`).
    fn ask_if_needed<W: Write + std::io::Seek>(
        &mut self,
        serial: &mut dyn serialport::SerialPort,
        recorder: &Recorder<W>,
    ) -> std::io::Result<()> {
        let silent = self.last_frame_at.is_none_or(|at| at.elapsed() > ASK_AGAIN);
        let uninformed = match self.setting_up {
            Some(_) => self.board_rate_hz.is_none(),
            None => recorder.counts().device_info == 0,
        };
        if (silent || uninformed) && self.asked_at.is_none_or(|at| at.elapsed() > ASK_AGAIN) {
            serial.write_all(b"X")?;
            self.asked_at = Some(Instant::now());
        }
        Ok(())
    }

    /// Brings the board to the baud and rate asked for, one key at a time,
    /// each once its device info shows the last one took; then recording
    /// starts, from a fresh decoder and clock.
    fn set_up<W: Write + std::io::Seek>(
        &mut self,
        serial: &mut dyn serialport::SerialPort,
        recorder: &mut Recorder<W>,
    ) -> Result<(), StopReason> {
        let began = self.setting_up.unwrap_or_else(Instant::now);
        let Some(board_rate) = self.board_rate_hz else {
            let baud = if self.baud_switched {
                self.options.baud
            } else {
                START_BAUD
            };
            return self.set_up_in_time(began, &format!("it sent no device info at {baud} baud"));
        };
        let port_gone = |e: std::io::Error| StopReason::PortGone(e.to_string());
        if self.options.baud != START_BAUD && !self.baud_switched {
            let key = BAUD_KEYS
                .iter()
                .find(|&&(b, _)| b == self.options.baud)
                .map_or(b'0', |&(_, key)| key);
            serial.write_all(&[key]).map_err(port_gone)?;
            serial.flush().map_err(port_gone)?;
            // The firmware sends what it has queued at the old rate first.
            std::thread::sleep(Duration::from_millis(50));
            serial.set_baud_rate(self.options.baud).map_err(|e| {
                StopReason::SetupFailed(format!("the port refused {} baud: {e}", self.options.baud))
            })?;
            let _ = serial.clear(serialport::ClearBuffer::Input);
            self.decoder = protocol::Decoder::new();
            self.baud_switched = true;
            // Only device info that arrives at the new baud confirms it.
            self.board_rate_hz = None;
            self.asked_at = None;
            return Ok(());
        }
        if let Some(wanted) = self.options.rate_hz.filter(|&r| r != board_rate) {
            if self.stepped_at.is_none_or(|at| at.elapsed() > ASK_AGAIN) {
                serial
                    .write_all(if wanted > board_rate { b"+" } else { b"-" })
                    .map_err(port_gone)?;
                self.stepped_at = Some(Instant::now());
                // The next step waits for the device info of this one.
                self.board_rate_hz = None;
                self.asked_at = Some(Instant::now());
            }
            return self.set_up_in_time(began, &format!("it stayed at {board_rate} Hz"));
        }
        self.setting_up = None;
        self.decoder = protocol::Decoder::new();
        self.started = Instant::now();
        self.last_raw = (0, self.started);
        self.asked_at = None;
        let text = format!(
            "the board samples at {board_rate} Hz and sends at {} baud; recording",
            self.options.baud
        );
        self.tell(recorder, 2, &text);
        Ok(())
    }

    fn set_up_in_time(&self, began: Instant, why: &str) -> Result<(), StopReason> {
        if began.elapsed() > SETUP_TIMEOUT {
            return Err(StopReason::SetupFailed(format!(
                "after {} s {why}",
                SETUP_TIMEOUT.as_secs()
            )));
        }
        Ok(())
    }

    fn warn_if_silent<W: Write + std::io::Seek>(&mut self, recorder: &mut Recorder<W>) {
        let since = self.last_frame_at.unwrap_or(self.started);
        if !self.warned_silent && since.elapsed() >= SILENCE_WARNING {
            self.warned_silent = true;
            let baud = if self.baud_switched {
                self.options.baud
            } else {
                START_BAUD
            };
            let text = format!(
                "no frames from {} for {} s at {baud} baud: check that it is the board's port and \
                 that the firmware runs (it is asked for binary frames every second)",
                self.options.port,
                SILENCE_WARNING.as_secs(),
            );
            self.tell(recorder, 3, &text);
        }
    }

    /// Says when the host estimators' calibration restarts because the
    /// board moves, and when it is done.
    fn follow_host_calibration<W: Write + std::io::Seek>(&mut self, recorder: &mut Recorder<W>) {
        let calibration = recorder.host_calibration();
        if calibration.generation != self.host_generation_seen {
            // The device's rate or ranges changed: a new calibration.
            self.host_generation_seen = calibration.generation;
            self.host_restarts_seen = 0;
            self.host_was_calibrating = true;
        }
        if calibration.restarts > self.host_restarts_seen {
            self.host_restarts_seen = calibration.restarts;
            let text = format!(
                "the board moved while the host estimators calibrated; calibration restarted \
                 (restart {}): hold the board still",
                calibration.restarts
            );
            self.tell(recorder, 3, &text);
        }
        if self.host_was_calibrating && calibration.progress_percent.is_none() {
            self.host_was_calibrating = false;
            self.tell(recorder, 2, "the host estimators are calibrated");
        }
    }

    /// The status line: on a terminal every half second, in place.
    fn show_status<W: Write + std::io::Seek>(&mut self, recorder: &Recorder<W>) {
        if self.last_status.elapsed() < Duration::from_millis(500) {
            return;
        }
        let counts = recorder.counts();
        let window = self.last_raw.1.elapsed().as_secs_f64();
        self.rate_hz = (counts.raw - self.last_raw.0) as f64 / window.max(1e-9);
        self.last_raw = (counts.raw, Instant::now());
        self.last_status = Instant::now();
        if !self.on_terminal {
            return;
        }
        let stats = self.decoder.stats();
        let turn = ['|', '/', '-', '\\'][(self.started.elapsed().as_millis() / 500) as usize % 4];
        let calibrating = recorder
            .host_calibration()
            .progress_percent
            .map_or_else(String::new, |p| format!(", host calibrating {p} %"));
        let _ = write!(
            std::io::stderr(),
            "\r\x1b[K{turn} recording {}: {:.0} Hz, {} frames, {} dropped, {} CRC errors{calibrating}, {:.1} s",
            self.options.out.display(),
            self.rate_hz,
            stats.frames,
            stats.dropped,
            stats.crc_errors,
            self.started.elapsed().as_secs_f64()
        );
    }

    /// Finishes the file and prints the summary.
    fn finish<W: Write + std::io::Seek>(
        self,
        mut recorder: Recorder<W>,
        reason: StopReason,
    ) -> Result<StopReason, String> {
        let level = match reason {
            StopReason::DurationReached | StopReason::Interrupted => 2,
            StopReason::PortGone(_) | StopReason::WriteFailed(_) | StopReason::SetupFailed(_) => 4,
        };
        self.tell(&mut recorder, level, &format!("stopped: {reason}"));
        let counts = recorder
            .finish()
            .map_err(|e| format!("cannot finish {}: {e}", self.options.out.display()))?;
        let stats = self.decoder.stats();
        let seconds = self.started.elapsed().as_secs_f64();
        let _ = writeln!(
            std::io::stdout(),
            "recorded {:.1} s to {}: {} raw samples ({:.0} Hz), {} fused, {} events, {} device info; \
             {} frames dropped, {} CRC errors, {} malformed, {} bytes skipped while synchronising; \
             stopped: {reason}",
            seconds,
            self.options.out.display(),
            counts.raw,
            counts.raw as f64 / seconds.max(1e-9),
            counts.fused,
            counts.events,
            counts.device_info,
            stats.dropped,
            stats.crc_errors,
            stats.malformed,
            stats.discarded_bytes
        );
        Ok(reason)
    }
}
