//! The driver's value types and errors.

use crate::range::{scale, AccelRange, GyroRange};
use embedded_hal::i2c::{Error as I2cError, ErrorKind, NoAcknowledgeSource};
use fusion::SensorScale;

/// Digital low-pass filter setting (CONFIG DLPF_CFG). Bandwidths are the
/// accelerometer's; the gyroscope's are within a few hertz.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Dlpf {
    /// 260 Hz; the gyro then samples at 8 kHz.
    Hz260 = 0,
    /// 184 Hz.
    Hz184 = 1,
    /// 94 Hz.
    Hz94 = 2,
    /// 44 Hz (the default: the simulated fixtures' noise bandwidth).
    #[default]
    Hz44 = 3,
    /// 21 Hz.
    Hz21 = 4,
    /// 10 Hz.
    Hz10 = 5,
    /// 5 Hz.
    Hz5 = 6,
}

impl Dlpf {
    /// Gyroscope output rate with this filter, Hz: 8 kHz when DLPF_CFG is 0
    /// (or the reserved 7), 1 kHz otherwise.
    pub const fn gyro_output_rate_hz(self) -> u32 {
        match self {
            Dlpf::Hz260 => 8_000,
            _ => 1_000,
        }
    }
}

/// What the driver writes into the part.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Config {
    /// SMPLRT_DIV: sample rate = gyro output rate / (1 + divider).
    pub sample_rate_divider: u8,
    /// Low-pass filter.
    pub dlpf: Dlpf,
    /// Gyroscope full scale.
    pub gyro_range: GyroRange,
    /// Accelerometer full scale.
    pub accel_range: AccelRange,
    /// Pulse INT on every new sample.
    pub data_ready_interrupt: bool,
}

impl Default for Config {
    /// 200 Hz (1 kHz / 5), 44 Hz DLPF, ±250 °/s, ±2 g, data-ready interrupt on.
    fn default() -> Self {
        Self {
            sample_rate_divider: 4,
            dlpf: Dlpf::Hz44,
            gyro_range: GyroRange::Dps250,
            accel_range: AccelRange::G2,
            data_ready_interrupt: true,
        }
    }
}

impl Config {
    /// The default configuration at `rate_hz` (1 kHz / N: 1000, 500, 333, 250,
    /// 200, … down to 4 Hz), or `None` if the DLPF's 1 kHz cannot be divided to
    /// it exactly.
    pub fn at_rate(rate_hz: u32) -> Option<Self> {
        let base = Dlpf::Hz44.gyro_output_rate_hz();
        if rate_hz == 0 || base % rate_hz != 0 || base / rate_hz > 256 {
            return None;
        }
        Some(Self {
            sample_rate_divider: (base / rate_hz - 1) as u8,
            ..Self::default()
        })
    }

    /// Sample rate, Hz (SPEC: gyro rate / (1 + SMPLRT_DIV)).
    pub fn sample_rate_hz(&self) -> u32 {
        self.dlpf.gyro_output_rate_hz() / (1 + u32::from(self.sample_rate_divider))
    }

    /// Sample period, µs.
    pub fn sample_period_us(&self) -> u32 {
        1_000_000 / self.sample_rate_hz()
    }

    /// The sensitivities of the configured full scales, as the fusion
    /// pipeline takes them.
    pub fn scale(&self) -> SensorScale {
        scale(self.gyro_range, self.accel_range)
    }
}

/// What WHO_AM_I said.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Identity {
    /// 0x68: a genuine MPU-6050.
    Genuine,
    /// 0x70, 0x72 or 0x98: a clone that behaves as one (worth a warning).
    Clone(u8),
}

impl Identity {
    /// The WHO_AM_I value.
    pub fn who_am_i(self) -> u8 {
        match self {
            Identity::Genuine => crate::register::WHO_AM_I_GENUINE,
            Identity::Clone(id) => id,
        }
    }
}

/// Why an operation failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Error<E> {
    /// The bus reported an error (no device, NACK, arbitration lost, timeout…).
    Bus(E),
    /// WHO_AM_I answered a value that is neither an MPU-6050 nor a known clone.
    UnknownDevice(u8),
    /// A configuration register did not read back what was written.
    ConfigMismatch {
        /// The register.
        register: u8,
        /// What was written.
        written: u8,
        /// What was read back.
        read: u8,
    },
}

impl<E: I2cError> Error<E> {
    /// Whether the error means nothing answered at the address (a missing or
    /// disconnected sensor).
    pub fn is_absent(&self) -> bool {
        matches!(self, Error::Bus(e) if matches!(
            e.kind(),
            ErrorKind::NoAcknowledge(NoAcknowledgeSource::Address | NoAcknowledgeSource::Unknown)
        ))
    }
}
