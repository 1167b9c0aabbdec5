//! The frames: their types, payload layouts and byte encoding.
//!
//! A packet is `version (1) | type (1) | sequence (u16) | payload | CRC-32`,
//! all little-endian, the CRC over everything before it; on the wire it is
//! COBS-encoded and followed by a zero byte. See `docs/protocol.md`.

use crate::cobs;
use crate::crc::crc32;
use fusion::EstimatorKind;

/// The protocol version this crate speaks.
pub const VERSION: u8 = 1;
/// Bytes before the payload: version, type, sequence.
pub const HEADER_LEN: usize = 4;
/// Bytes of the CRC.
pub const CRC_LEN: usize = 4;
/// Largest payload of any frame type.
pub const MAX_PAYLOAD: usize = 64;
/// Largest packet (before COBS).
pub const MAX_PACKET: usize = HEADER_LEN + MAX_PAYLOAD + CRC_LEN;
/// Largest frame on the wire, delimiter included.
pub const MAX_FRAME: usize = cobs::max_encoded_len(MAX_PACKET) + 1;

/// One raw sample as the sensor gave it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RawFrame {
    /// Device time of the sample, µs (wraps at 2³²).
    pub t_us: u32,
    /// Accelerometer, LSB.
    pub accel_lsb: [i16; 3],
    /// Temperature, LSB.
    pub temperature_lsb: i16,
    /// Gyroscope, LSB.
    pub gyro_lsb: [i16; 3],
}

/// [`FusedFrame::flags`] bits.
pub mod flags {
    /// Average subtraction on.
    pub const SUBTRACT_AVERAGE: u8 = 1 << 0;
    /// Median filter on.
    pub const MEDIAN: u8 = 1 << 1;
    /// Average smoothing on.
    pub const AVERAGE: u8 = 1 << 2;
    /// Noise gate on.
    pub const NOISE_GATE: u8 = 1 << 3;
    /// Calibrating: the orientation is the accelerometer's tilt.
    pub const CALIBRATING: u8 = 1 << 4;
    /// The calibration assumed a level device and took the accelerometer's
    /// offsets too.
    pub const LEVEL: u8 = 1 << 5;
}

/// One fused output, in integer units.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FusedFrame {
    /// Device time of the sample, µs.
    pub t_us: u32,
    /// The estimator (its protocol code is [`EstimatorKind::code`]).
    pub estimator: EstimatorKind,
    /// [`flags`] bits.
    pub flags: u8,
    /// Orientation body → world, w x y z, scaled by 2³⁰.
    pub quaternion_q30: [i32; 4],
    /// Roll, pitch, yaw, millidegrees.
    pub euler_mdeg: [i32; 3],
    /// Velocity, µm/s.
    pub velocity_um_s: [i32; 3],
    /// Displacement, µm.
    pub displacement_um: [i32; 3],
    /// Direction of travel along the world axes: 0 rest, 1 +x, 2 −x, 3 +y,
    /// 4 −y, 5 +z, 6 −z ([`Direction::code`](fusion::Direction::code)).
    pub direction: u8,
}

/// What an [`EventFrame`] reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EventKind {
    /// Estimator or smoothing changed; value = estimator | flags << 8.
    ModeChanged = 1,
    /// Calibration started.
    CalibrationStarted = 2,
    /// Calibration finished and stored.
    CalibrationDone = 3,
    /// The sensor answered and is configured; value = WHO_AM_I.
    SensorReady = 4,
    /// The sensor stopped answering; fusion paused.
    SensorLost = 5,
    /// An error; value = an [`error_code`].
    Error = 6,
}

impl EventKind {
    /// Every kind, in code order.
    pub const ALL: [EventKind; 6] = [
        Self::ModeChanged,
        Self::CalibrationStarted,
        Self::CalibrationDone,
        Self::SensorReady,
        Self::SensorLost,
        Self::Error,
    ];

    /// Its name in recordings: `mode_changed`, `calibration_started`, ….
    pub const fn name(self) -> &'static str {
        match self {
            Self::ModeChanged => "mode_changed",
            Self::CalibrationStarted => "calibration_started",
            Self::CalibrationDone => "calibration_done",
            Self::SensorReady => "sensor_ready",
            Self::SensorLost => "sensor_lost",
            Self::Error => "error",
        }
    }

    fn from_byte(byte: u8) -> Option<Self> {
        Self::ALL.into_iter().find(|kind| *kind as u8 == byte)
    }
}

/// The values of an [`EventKind::Error`] event: what went wrong.
pub mod error_code {
    /// No sensor answers at its address.
    pub const ABSENT: u16 = 1;
    /// The I2C bus failed (NACK on data, arbitration lost, bus error, timeout).
    pub const BUS: u16 = 2;
    /// WHO_AM_I is no MPU-6050's.
    pub const UNKNOWN_DEVICE: u16 = 3;
    /// A configuration register read back another value.
    pub const CONFIG_MISMATCH: u16 = 4;
    /// The sensor stopped sending samples.
    pub const SILENT: u16 = 5;
    /// Every byte read was 0xFF.
    pub const ALL_ONES: u16 = 6;
    /// The readings froze: the same bytes sample after sample, for a quarter
    /// of a second.
    pub const FROZEN: u16 = 7;
    /// Every code, in order.
    pub const ALL: [u16; 7] = [
        ABSENT,
        BUS,
        UNKNOWN_DEVICE,
        CONFIG_MISMATCH,
        SILENT,
        ALL_ONES,
        FROZEN,
    ];

    /// What `code` means, in a few words; `None` for a code this version
    /// does not know.
    pub fn describe(code: u16) -> Option<&'static str> {
        Some(match code {
            ABSENT => "no sensor",
            BUS => "bus error",
            UNKNOWN_DEVICE => "unknown device",
            CONFIG_MISMATCH => "configuration lost",
            SILENT => "no samples",
            ALL_ONES => "only 0xFF",
            FROZEN => "readings frozen",
            _ => return None,
        })
    }
}

/// Something that happened on the device.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EventFrame {
    /// Device time, µs.
    pub t_us: u32,
    /// What happened.
    pub kind: EventKind,
    /// Detail, per kind.
    pub value: u16,
}

/// The device's identity and configuration.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DeviceInfo {
    /// Firmware version, major.minor.patch.
    pub firmware_version: [u8; 3],
    /// The sensor's WHO_AM_I (0 if none answered).
    pub who_am_i: u8,
    /// Sample rate, Hz.
    pub sample_rate_hz: u16,
    /// DLPF_CFG.
    pub dlpf: u8,
    /// Gyro full scale, °/s.
    pub gyro_full_scale_dps: u16,
    /// Accel full scale, g.
    pub accel_full_scale_g: u8,
    /// 1 when the fusion runs in fixed point, 0 for f32.
    pub fixed_point: u8,
    /// 1 when a calibration is in use.
    pub calibrated: u8,
    /// Gyro bias, millidegrees per second.
    pub gyro_bias_mdps: [i32; 3],
    /// Accelerometer offset, µg.
    pub accel_offset_ug: [i32; 3],
}

/// Any frame's content.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Message {
    /// Type 0x01.
    Raw(RawFrame),
    /// Type 0x02.
    Fused(FusedFrame),
    /// Type 0x03.
    Event(EventFrame),
    /// Type 0x04.
    DeviceInfo(DeviceInfo),
}

/// Why a packet was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameError {
    /// Not valid COBS, or too long.
    Malformed,
    /// The CRC does not match.
    Crc,
    /// A protocol version this reader does not speak.
    Version(u8),
    /// A frame type this reader does not know.
    UnknownType(u8),
    /// The payload length is wrong for the type, or a field is out of range.
    BadPayload,
}

/// Little-endian field writer: the packet is built in the frame buffer one
/// byte in, where COBS then encodes it in place (one buffer, so the
/// firmware's stack frame stays small), after the CRC over it is appended.
struct Writer<'a> {
    out: &'a mut [u8; MAX_FRAME],
    /// Where the next packet byte goes in `out`.
    at: usize,
}

const _: () = assert!(MAX_PACKET <= cobs::MAX_ENCODED_PACKET && MAX_FRAME == MAX_PACKET + 2);

impl<'a> Writer<'a> {
    fn new(out: &'a mut [u8; MAX_FRAME]) -> Self {
        Self { out, at: 1 }
    }

    /// Appends `field`; payloads are far below `MAX_PAYLOAD`, so the bound
    /// never bites, and bytes beyond it would be dropped, not a panic.
    /// Index loops, out of line: the AVR build (`opt-level = "z"`) would
    /// call an iterator's `next` for every byte.
    #[inline(never)]
    fn put(&mut self, field: &[u8]) {
        let mut at = self.at;
        let mut i = 0;
        while i < field.len() && at <= MAX_PACKET - CRC_LEN {
            self.out[at] = field[i];
            at += 1;
            i += 1;
        }
        self.at = at;
    }
    fn u8(&mut self, v: u8) {
        self.put(&[v]);
    }
    fn u16(&mut self, v: u16) {
        self.put(&v.to_le_bytes());
    }
    fn u32(&mut self, v: u32) {
        self.put(&v.to_le_bytes());
    }
    fn i16s(&mut self, vs: &[i16]) {
        for v in vs {
            self.put(&v.to_le_bytes());
        }
    }
    fn i32s(&mut self, vs: &[i32]) {
        for v in vs {
            self.put(&v.to_le_bytes());
        }
    }

    /// Appends the CRC, encodes the packet and ends the frame; its length.
    fn finish(self) -> usize {
        let len = self.at - 1;
        let crc = crc32(&self.out[1..=len]);
        self.out[len + 1..=len + CRC_LEN].copy_from_slice(&crc.to_le_bytes());
        let encoded = cobs::encode_in_place(self.out, len + CRC_LEN).unwrap_or(0);
        self.out[encoded] = 0;
        encoded + 1
    }
}

/// Little-endian field reader; reading past the end gives `None`.
struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn take<const N: usize>(&mut self) -> Option<[u8; N]> {
        let field = self.bytes.get(self.at..self.at + N)?;
        self.at += N;
        field.try_into().ok()
    }
    fn u8(&mut self) -> Option<u8> {
        Some(self.take::<1>()?[0])
    }
    fn u16(&mut self) -> Option<u16> {
        Some(u16::from_le_bytes(self.take()?))
    }
    fn u32(&mut self) -> Option<u32> {
        Some(u32::from_le_bytes(self.take()?))
    }
    fn i16s<const N: usize>(&mut self) -> Option<[i16; N]> {
        let mut out = [0i16; N];
        for v in &mut out {
            *v = i16::from_le_bytes(self.take()?);
        }
        Some(out)
    }
    fn i32s<const N: usize>(&mut self) -> Option<[i32; N]> {
        let mut out = [0i32; N];
        for v in &mut out {
            *v = i32::from_le_bytes(self.take()?);
        }
        Some(out)
    }
    fn finished(&self) -> bool {
        self.at == self.bytes.len()
    }
}

impl Message {
    /// The device time the frame carries, µs (device info carries none).
    pub fn t_us(&self) -> Option<u32> {
        match self {
            Message::Raw(f) => Some(f.t_us),
            Message::Fused(f) => Some(f.t_us),
            Message::Event(f) => Some(f.t_us),
            Message::DeviceInfo(_) => None,
        }
    }

    /// The frame type byte.
    pub fn type_byte(&self) -> u8 {
        match self {
            Message::Raw(_) => 0x01,
            Message::Fused(_) => 0x02,
            Message::Event(_) => 0x03,
            Message::DeviceInfo(_) => 0x04,
        }
    }

    fn write_payload(&self, w: &mut Writer<'_>) {
        match self {
            Message::Raw(f) => {
                w.u32(f.t_us);
                w.i16s(&f.accel_lsb);
                w.i16s(&[f.temperature_lsb]);
                w.i16s(&f.gyro_lsb);
            }
            Message::Fused(f) => {
                w.u32(f.t_us);
                w.u8(f.estimator.code());
                w.u8(f.flags);
                w.i32s(&f.quaternion_q30);
                w.i32s(&f.euler_mdeg);
                w.i32s(&f.velocity_um_s);
                w.i32s(&f.displacement_um);
                w.u8(f.direction);
            }
            Message::Event(f) => {
                w.u32(f.t_us);
                w.u8(f.kind as u8);
                w.u16(f.value);
            }
            Message::DeviceInfo(f) => {
                w.put(&f.firmware_version);
                w.u8(f.who_am_i);
                w.u16(f.sample_rate_hz);
                w.u8(f.dlpf);
                w.u16(f.gyro_full_scale_dps);
                w.u8(f.accel_full_scale_g);
                w.u8(f.fixed_point);
                w.u8(f.calibrated);
                w.i32s(&f.gyro_bias_mdps);
                w.i32s(&f.accel_offset_ug);
            }
        }
    }

    fn read_payload(kind: u8, r: &mut Reader<'_>) -> Option<Message> {
        let message = match kind {
            0x01 => Message::Raw(RawFrame {
                t_us: r.u32()?,
                accel_lsb: r.i16s()?,
                temperature_lsb: r.i16s::<1>()?[0],
                gyro_lsb: r.i16s()?,
            }),
            0x02 => Message::Fused(FusedFrame {
                t_us: r.u32()?,
                estimator: EstimatorKind::from_code(r.u8()?)?,
                flags: r.u8()?,
                quaternion_q30: r.i32s()?,
                euler_mdeg: r.i32s()?,
                velocity_um_s: r.i32s()?,
                displacement_um: r.i32s()?,
                direction: r
                    .u8()
                    .filter(|&d| fusion::Direction::from_code(d).is_some())?,
            }),
            0x03 => Message::Event(EventFrame {
                t_us: r.u32()?,
                kind: EventKind::from_byte(r.u8()?)?,
                value: r.u16()?,
            }),
            0x04 => Message::DeviceInfo(DeviceInfo {
                firmware_version: r.take()?,
                who_am_i: r.u8()?,
                sample_rate_hz: r.u16()?,
                dlpf: r.u8()?,
                gyro_full_scale_dps: r.u16()?,
                accel_full_scale_g: r.u8()?,
                fixed_point: r.u8()?,
                calibrated: r.u8()?,
                gyro_bias_mdps: r.i32s()?,
                accel_offset_ug: r.i32s()?,
            }),
            _ => return None,
        };
        r.finished().then_some(message)
    }

    /// The whole frame for the wire (COBS packet and the zero delimiter) into
    /// `out`; returns its length.
    pub fn encode(&self, sequence: u16, out: &mut [u8; MAX_FRAME]) -> usize {
        let mut w = Writer::new(out);
        w.u8(VERSION);
        w.u8(self.type_byte());
        w.u16(sequence);
        self.write_payload(&mut w);
        w.finish()
    }

    /// Parses one decoded packet (COBS already undone): its sequence number
    /// and message.
    pub fn parse(packet: &[u8]) -> Result<(u16, Message), FrameError> {
        if packet.len() < HEADER_LEN + CRC_LEN {
            return Err(FrameError::Malformed);
        }
        let (body, crc) = packet.split_at(packet.len() - CRC_LEN);
        let stored = u32::from_le_bytes([crc[0], crc[1], crc[2], crc[3]]);
        if crc32(body) != stored {
            return Err(FrameError::Crc);
        }
        if body[0] != VERSION {
            return Err(FrameError::Version(body[0]));
        }
        let kind = body[1];
        if !(0x01..=0x04).contains(&kind) {
            return Err(FrameError::UnknownType(kind));
        }
        let sequence = u16::from_le_bytes([body[2], body[3]]);
        let mut reader = Reader {
            bytes: &body[HEADER_LEN..],
            at: 0,
        };
        let message = Message::read_payload(kind, &mut reader).ok_or(FrameError::BadPayload)?;
        Ok((sequence, message))
    }
}
