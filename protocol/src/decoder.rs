//! Reading frames from a byte stream that may lose or corrupt bytes.

use crate::cobs;
use crate::frame::{FrameError, Message, MAX_FRAME, MAX_PACKET};
use heapless::Vec;

/// What the decoder has seen.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Frames accepted.
    pub frames: u64,
    /// Frames missing from the sequence numbers (lost on the way).
    pub dropped: u64,
    /// Frames refused for their CRC.
    pub crc_errors: u64,
    /// Frames refused as malformed (bad COBS, too short or too long, bad payload).
    pub malformed: u64,
    /// Frames of a protocol version or type this reader does not know.
    pub unsupported: u64,
    /// Bytes thrown away while resynchronising.
    pub discarded_bytes: u64,
    /// Times the device started its sequence over (it reset).
    pub restarts: u64,
}

/// A frame the decoder accepted.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Decoded {
    /// Its sequence number.
    pub sequence: u16,
    /// Frames lost just before it, by the sequence numbers.
    pub dropped_before: u16,
    /// The device started over with this frame (it reset): its clock and
    /// sequence numbers begin anew, and nothing before it counts as lost.
    pub restarted: bool,
    /// Its content.
    pub message: Message,
}

/// A streaming decoder: feed it bytes in any chunks.
#[derive(Debug, Default)]
pub struct Decoder {
    buffer: Vec<u8, MAX_FRAME>,
    overflowed: bool,
    last_sequence: Option<u16>,
    /// Device time of the last frame that carried one, µs.
    last_t_us: Option<u32>,
    stats: Stats,
}

impl Decoder {
    /// A decoder that has seen nothing.
    pub fn new() -> Self {
        Self::default()
    }

    /// What it has seen so far.
    pub fn stats(&self) -> Stats {
        self.stats
    }

    /// Feeds one byte; a completed frame (or a refused one) gives `Some`.
    pub fn push(&mut self, byte: u8) -> Option<Result<Decoded, FrameError>> {
        if byte != 0 {
            if self.overflowed || self.buffer.push(byte).is_err() {
                // Longer than any frame: a lost delimiter. Skip to the next one.
                self.overflowed = true;
                self.stats.discarded_bytes += 1;
            }
            return None;
        }
        if self.overflowed {
            self.overflowed = false;
            self.stats.discarded_bytes += self.buffer.len() as u64;
            self.buffer.clear();
            self.stats.malformed += 1;
            return Some(Err(FrameError::Malformed));
        }
        if self.buffer.is_empty() {
            return None; // consecutive delimiters: nothing between them
        }
        let result = self.finish_frame();
        self.buffer.clear();
        Some(result)
    }

    /// Feeds `bytes`, calling `on_frame` for each completed or refused frame.
    pub fn feed(&mut self, bytes: &[u8], mut on_frame: impl FnMut(Result<Decoded, FrameError>)) {
        for &byte in bytes {
            if let Some(result) = self.push(byte) {
                on_frame(result);
            }
        }
    }

    fn finish_frame(&mut self) -> Result<Decoded, FrameError> {
        let mut packet = [0u8; MAX_PACKET];
        let parsed = match cobs::decode(&self.buffer, &mut packet) {
            Some(len) => Message::parse(&packet[..len]),
            None => Err(FrameError::Malformed),
        };
        match parsed {
            Ok((sequence, message)) => {
                let gap = self
                    .last_sequence
                    .map(|last| sequence.wrapping_sub(last).wrapping_sub(1));
                let t_us = message.t_us();
                // The device clock went back: it restarted (a long outage
                // still moves it forward).
                let clock_went_back = matches!(
                    (self.last_t_us, t_us),
                    (Some(last), Some(now)) if now.wrapping_sub(last) > u32::MAX / 2
                );
                // A device that resets numbers from 0 again, starting with its
                // device info, and its clock starts over.
                let restarted = gap.is_some()
                    && ((sequence == 0 && matches!(message, Message::DeviceInfo(_)))
                        || (gap >= Some(0x8000) && clock_went_back));
                if t_us.is_some() {
                    self.last_t_us = t_us;
                }
                let dropped_before = if restarted { 0 } else { gap.unwrap_or(0) };
                self.last_sequence = Some(sequence);
                self.stats.frames += 1;
                self.stats.dropped += u64::from(dropped_before);
                self.stats.restarts += u64::from(restarted);
                Ok(Decoded {
                    sequence,
                    dropped_before,
                    restarted,
                    message,
                })
            }
            Err(error) => {
                self.stats.discarded_bytes += self.buffer.len() as u64;
                match error {
                    FrameError::Crc => self.stats.crc_errors += 1,
                    FrameError::Version(_) | FrameError::UnknownType(_) => {
                        self.stats.unsupported += 1
                    }
                    FrameError::Malformed | FrameError::BadPayload => self.stats.malformed += 1,
                }
                Err(error)
            }
        }
    }
}
