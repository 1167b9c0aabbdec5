//! # fusion
//!
//! Every algorithm of "Sensor Fusion for Position Tracking" (2017), rebuilt
//! for a microcontroller: `#![no_std]`, no heap, no panics on any input, and
//! one copy of each algorithm, generic over the arithmetic it runs in
//! ([`numeric`]): fixed point shaped by the ATmega328P's 8-bit core, whose
//! results are the same bits on the chip and on any host, or `f32`.
//! Equation and listing numbers in the docs are the thesis's.
//!
//! | stage | module | thesis |
//! |---|---|---|
//! | readings in LSB and their scale | [`reading`] | 2.2.1, 2.2.2 |
//! | average subtraction | [`calibration`] | 3.1 mode 2 |
//! | noise gate ε | [`noise_gate`] | 3.1 mode 3, Listing 3.3 |
//! | average smoothing | [`average`] | 3.1 mode 4 |
//! | median filter | [`median`] | 2.4.2 |
//! | orientation, tilt error, gyro integration | [`attitude`] | 2.1–2.2, 3.2.1 |
//! | complementary, 1st and 2nd order | [`estimators::complementary`] | 2.13, 2.14–2.17 |
//! | angle + bias Kalman | [`estimators::kalman`] | 2.4–2.12 |
//! | the quaternion estimator: world-frame low-pass of the specific force, bias at rest | [`estimators::quaternion`] | (5.2, future work) |
//! | quaternion, Euler angles | [`quaternion`], [`attitude`] | 2.4.1, 2.19–2.21 |
//! | gravity low-pass, linear high-pass, velocity, displacement | [`translation`] | 2.18, 2.3.3, 3.2.2, Listing 3.3 |
//! | direction detection | [`direction`] | Listing 3.4 |
//! | all of it, composed as the thesis's modes | [`pipeline`], [`config`] | 3.1, Table 3.1 |
//!
//! Conventions: body axes as printed on the sensor; world East-North-Up;
//! quaternions scalar-first, body → world; Euler angles Z-Y-X (see
//! [`quaternion`]). Units are in the names: `_dps` °/s, `_mdps` m°/s, `_g`
//! g, `_mps2` m/s², `_m` m, `_deg` degrees, `_mdeg` millidegrees, `_ms`
//! milliseconds, `_us` microseconds, `lsb` the sensor's counts.
//!
//! The crate's only `unsafe` code is its AVR assembly, in the `avr`
//! modules of [`fixed`], [`attitude`], [`translation`] and
//! [`estimators::quaternion`] (products, roots and the per-sample kernels),
//! compiled for the AVR alone and checked there against the portable code
//! the host runs.
#![no_std]
#![cfg_attr(target_arch = "avr", feature(asm_experimental_arch))]
#![deny(missing_docs, unsafe_code)]

pub mod attitude;
pub mod average;
pub mod calibration;
pub mod config;
pub mod direction;
pub mod estimators;
pub mod fixed;
pub mod median;
pub mod noise_gate;
pub mod numeric;
pub mod pipeline;
pub mod quaternion;
pub mod reading;
pub mod translation;
pub mod vector;

pub use config::{EstimatorKind, PipelineConfig};
pub use direction::Direction;
pub use numeric::{Fixed, Float};
pub use pipeline::{Pipeline, PipelineOutput};
pub use quaternion::{EulerAngles, Quaternion};
pub use reading::{Reading, SensorScale};
pub use vector::Vec3;

/// Wraps an angle in degrees into (-180, 180].
pub fn wrap_degrees(angle_deg: f32) -> f32 {
    let wrapped = angle_deg - 360.0 * libm::floorf((angle_deg + 180.0) / 360.0);
    if wrapped <= -180.0 {
        wrapped + 360.0
    } else {
        wrapped
    }
}
