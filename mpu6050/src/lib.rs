//! # mpu6050
//!
//! A driver for the InvenSense MPU-6050 on any embedded-hal 1.0 [`I2c`] bus:
//! reset and wake (the part powers up asleep), identify (genuine 0x68, and the
//! clones that answer 0x70, 0x72 or 0x98), configure sample rate, DLPF, full
//! scales and the data-ready interrupt, and read each sample in one 14-byte
//! burst as a [`RawSample`]. The part's facts live here and nowhere else:
//! registers ([`register`]), full-scale ranges and sensitivities
//! ([`range`]), the burst layout ([`RawSample`]).
//!
//! ```no_run
//! # fn demo<I: embedded_hal::i2c::I2c>(i2c: I, delay: &mut impl embedded_hal::delay::DelayNs) {
//! use mpu6050::{Config, Mpu6050, register::ADDRESS_AD0_LOW};
//! let mut sensor = Mpu6050::new(i2c, ADDRESS_AD0_LOW);
//! let config = Config::default(); // 200 Hz, 44 Hz DLPF, ±250 °/s, ±2 g
//! if sensor.init(delay, &config).is_ok() {
//!     if let Ok(raw) = sensor.read_sample() {
//!         let mut pipeline: fusion::Pipeline = fusion::Pipeline::new(fusion::PipelineConfig {
//!             scale: config.scale(),
//!             ..fusion::PipelineConfig::default()
//!         });
//!         pipeline.update(raw.reading(0));
//!     }
//! }
//! # }
//! ```
//!
//! [`I2c`]: embedded_hal::i2c::I2c
#![no_std]
#![deny(unsafe_code, missing_docs)]

mod device;
pub mod range;
pub mod register;
mod sample;
mod types;

pub use device::Mpu6050;
pub use range::{AccelRange, GyroRange};
pub use sample::RawSample;
pub use types::{Config, Dlpf, Error, Identity};
