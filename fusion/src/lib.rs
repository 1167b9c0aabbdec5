//! # fusion
//!
//! Every algorithm of "Sensor Fusion for Position Tracking" (2017), rebuilt for
//! a microcontroller: `#![no_std]`, no heap, no panics on any input, and one
//! copy of each algorithm generic over the numeric type ([`scalar::Scalar`]).
//! Equation and listing numbers in the docs are the thesis's.
//!
//! | stage | module | thesis |
//! |---|---|---|
//! | LSB → units, temperature | [`units`], [`sample`] | 2.2.1, 2.2.2 |
//! | average subtraction | [`calibration`] | 3.1 mode 2 |
//! | noise gate ε | [`noise_gate`] | 3.1 mode 3, Listing 3.3 |
//! | average smoothing | [`average`] | 3.1 mode 4 |
//! | median filter | [`median`] | 2.4.2 |
//! | accelerometer tilt | [`tilt`] | 2.1–2.3 |
//! | gyro integration | [`integration`] | 3.2.1 |
//! | complementary, 1st and 2nd order | [`complementary`] | 2.13, 2.14–2.17 |
//! | angle + bias Kalman | [`kalman`] | 2.4–2.12 |
//! | quaternion, Euler angles | [`quaternion`] | 2.4.1, 2.19–2.21 |
//! | gravity low-pass, linear high-pass | [`gravity`] | 2.18, 2.3.3 |
//! | velocity, displacement | [`translation`] | 3.2.2, Listing 3.3 |
//! | direction detection | [`direction`] | Listing 3.4 |
//! | all of it, composed as the thesis's modes | [`pipeline`] | 3.1, Table 3.1 |
//!
//! Conventions: body axes as printed on the sensor; world East-North-Up;
//! quaternions scalar-first, body → world; Euler angles Z-Y-X in degrees (see
//! [`quaternion`]). Units are in the names: `_dps` °/s, `_g` g, `_mps2` m/s²,
//! `_mps` m/s, `_m` m, `_deg` degrees, `_s` seconds, `_us` microseconds.
//!
//! Numbers: every stage is generic over [`scalar::Scalar`], implemented by
//! `f32` and by the fixed-point [`I12F20`] (a 32-bit integer counting
//! 2⁻²⁰), whose companion [`I3F29`] holds quaternions and radians;
//! [`fixed`] lists the formats, their ranges and where they saturate. The
//! fixed-point path uses integer operations only, so it gives bit-identical
//! results on any machine and links no soft-float routine on the AVR; it
//! follows the `f32` path within 0.05° (tested on every fixture and on
//! random motion) and passes the same accuracy tests, the real BROAD trials
//! included.
//!
//! Non-finite input never reaches the algorithms: [`sample::ImuSample::sanitized`]
//! replaces NaN by zero and clamps infinities, so no output is ever NaN.
//!
//! Code size: the stages and the vector operations are marked
//! `#[inline(never)]`. On the AVR, a function with everything inlined into it
//! needs a stack frame larger than the 64 bytes its load and store
//! instructions reach, and every access beyond costs five more instructions:
//! inlined, the pipeline was 46 KB of the chip's 32 KB, out of line 29 KB
//! (the test command prints the size of `firmware-avr`'s `pipeline-bench`).
//!
//! The crate's only `unsafe` code is the AVR assembly of `fixed.rs` (the hot
//! arithmetic), compiled for the AVR alone and checked there against the
//! portable code the host runs.
#![no_std]
#![cfg_attr(target_arch = "avr", feature(asm_experimental_arch))]
#![deny(missing_docs, unsafe_code)]

pub mod average;
pub mod calibration;
pub mod complementary;
pub mod direction;
pub mod estimator;
pub mod fixed;
pub mod gravity;
pub mod integration;
pub mod kalman;
pub mod median;
pub mod noise_gate;
pub mod pipeline;
pub mod quaternion;
pub mod sample;
pub mod scalar;
pub mod tilt;
pub mod translation;
pub mod units;
pub mod vector;

pub use estimator::{EstimatorKind, EstimatorSettings};
pub use fixed::{Fixed, I12F20, I3F29};
pub use pipeline::{Pipeline, PipelineConfig, PipelineOutput};
pub use quaternion::{EulerAngles, Quaternion};
pub use sample::{ImuSample, RawSample, SensorScale};
pub use scalar::Scalar;
pub use vector::Vec3;
