//! Fast text for the terminal. A line is formatted into RAM first and queued
//! in one go (each separate write to the serial ring costs a critical
//! section), and integers are printed by counting subtractions of powers of
//! ten: `ufmt` divides by ten per digit, hundreds of cycles each on the AVR,
//! which at 1 kHz made a line cost a sample.

use ufmt::{uDisplay, uWrite, Formatter};

/// A line being formatted (longer text is cut).
pub struct Line {
    bytes: [u8; Line::CAPACITY],
    len: usize,
}

impl Line {
    /// Longest line, bytes (the longest raw line is 119).
    pub const CAPACITY: usize = 128;

    /// An empty line.
    pub fn new() -> Self {
        Self {
            bytes: [0; Self::CAPACITY],
            len: 0,
        }
    }

    /// The formatted bytes.
    pub fn as_bytes(&self) -> &[u8] {
        &self.bytes[..self.len]
    }

    fn push(&mut self, byte: u8) {
        if self.len < Self::CAPACITY {
            self.bytes[self.len] = byte;
            self.len += 1;
        }
    }
}

impl uWrite for Line {
    type Error = core::convert::Infallible;
    fn write_str(&mut self, s: &str) -> Result<(), Self::Error> {
        for &byte in s.as_bytes() {
            self.push(byte);
        }
        Ok(())
    }
    fn write_char(&mut self, c: char) -> Result<(), Self::Error> {
        self.push(if c.is_ascii() { c as u8 } else { b'?' });
        Ok(())
    }
}

/// A signed integer printed in decimal.
#[derive(Clone, Copy)]
pub struct Decimal(pub i32);

/// Writes the digit of `power` in `rest` (subtracting it out), unless it is
/// a leading zero.
fn digit<W: uWrite + ?Sized>(
    f: &mut Formatter<'_, W>,
    rest: &mut u32,
    power: u32,
    started: &mut bool,
) -> Result<(), W::Error> {
    let mut digit = b'0';
    while *rest >= power {
        *rest -= power;
        digit += 1;
    }
    if digit != b'0' || *started || power == 1 {
        *started = true;
        f.write_char(char::from(digit))?;
    }
    Ok(())
}

avr_progmem::progmem! {
    /// The powers of ten a `u32` has digits for, largest first (in flash:
    /// a table in RAM would take 40 of its 2048 bytes).
    static progmem POWERS_OF_TEN: [u32; 10] = [
        1_000_000_000,
        100_000_000,
        10_000_000,
        1_000_000,
        100_000,
        10_000,
        1_000,
        100,
        10,
        1,
    ];
}

impl uDisplay for Decimal {
    fn fmt<W: uWrite + ?Sized>(&self, f: &mut Formatter<'_, W>) -> Result<(), W::Error> {
        if self.0 < 0 {
            f.write_char('-')?;
        }
        let mut rest = self.0.unsigned_abs();
        let mut started = false;
        // Below 10⁵ (most values) the first five powers are leading zeros.
        let first = if rest >= 100_000 { 0 } else { 5 };
        for i in first..POWERS_OF_TEN.len() {
            digit(f, &mut rest, POWERS_OF_TEN.load_at(i), &mut started)?;
        }
        Ok(())
    }
}
