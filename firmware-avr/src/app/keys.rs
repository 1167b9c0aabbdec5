//! Key commands. The thesis's mode keys (Table 3.1) arrive with the on-chip
//! fusion; these are the ones the raw readout has.

use firmware_avr::drivers::flash_text::FlashText;
use firmware_avr::drivers::usart::Baud;

/// What a key asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Command {
    /// `B`: back to the status view (banner and configuration).
    Status,
    /// `E`: end: stop streaming lines; pressed again, resume.
    End,
    /// `X`: binary frames (docs/protocol.md) instead of text.
    Binary,
    /// `T`: text lines (the start-up mode).
    Text,
    /// `+`: the next higher sample rate (100, 200, 500, 1000 Hz).
    FasterSampling,
    /// `-`: the next lower sample rate.
    SlowerSampling,
    /// `0`, `5`, `1`: serial at 115200, 500000 or 1000000 baud (the terminal
    /// must follow).
    Baud(Baud),
    /// `P`: the plotter view: lines of the seven readings alone, which the
    /// Arduino IDE 2's Serial Plotter draws (it takes at most eight series,
    /// and a time or a sample count would be a series that only grows);
    /// pressed again, full lines.
    Plotter,
    /// `?`: list the keys.
    Help,
}

impl Command {
    /// The command of a received byte (either case), if any.
    pub fn from_key(byte: u8) -> Option<Self> {
        Some(match byte.to_ascii_uppercase() {
            b'B' => Command::Status,
            b'E' => Command::End,
            b'X' => Command::Binary,
            b'T' => Command::Text,
            b'+' => Command::FasterSampling,
            b'-' => Command::SlowerSampling,
            b'0' => Command::Baud(Baud::B115200),
            b'5' => Command::Baud(Baud::B500000),
            b'1' => Command::Baud(Baud::B1000000),
            b'P' => Command::Plotter,
            b'?' | b'H' => Command::Help,
            _ => return None,
        })
    }
}

/// The help text for `?` (kept in flash).
pub fn help() -> FlashText {
    firmware_avr::flash!(
        "keys: B status, E end/resume lines, P plotter view, X binary frames, T text, +/- sample rate, 0/5/1 baud 115200/500000/1000000, ? help\r\n"
    )
}
