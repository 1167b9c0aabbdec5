//! # protocol
//!
//! imu-fusion's binary serial protocol, defined once for the firmware (which
//! encodes) and the host tool (which decodes). Each frame is a packet
//! `version | type | sequence | payload | CRC-32`, COBS-encoded and ended by a
//! zero byte, so a reader that lost bytes resynchronises at the next zero,
//! refuses any frame whose CRC fails, and counts lost frames from the
//! sequence numbers. The byte-level description, with an example, is
//! `docs/protocol.md`.
//!
//! The crate's only `unsafe` code is the AVR assembly of the CRC
//! (`crc.rs`), compiled for the AVR alone.
#![no_std]
#![cfg_attr(target_arch = "avr", feature(asm_experimental_arch))]
#![deny(missing_docs, unsafe_code)]

pub mod bench;
pub mod cobs;
pub mod crc;
mod decoder;
mod frame;

pub use decoder::{Decoded, Decoder, Stats};
pub use frame::{
    error_code, flags, DeviceInfo, EventFrame, EventKind, FrameError, FusedFrame, Message,
    RawFrame, CRC_LEN, HEADER_LEN, MAX_FRAME, MAX_PACKET, MAX_PAYLOAD, VERSION,
};
