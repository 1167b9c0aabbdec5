//! imu-fusion's firmware for the Arduino Uno (ATmega328P at 16 MHz), as a
//! library with its binaries beside it, as avr-hal's examples are: the
//! product firmware (`src/main.rs`, the application in `src/app`), and the
//! on-chip benchmarks and checks of `fusion` (`src/bin`).
//!
//! Layers: the avr-device PAC → [`drivers`] (one file per peripheral, all
//! the `unsafe`) → [`board`] (the Uno's pins) and [`burst`] (the MPU-6050's
//! samples read under interrupts) → the binaries.
//!
//! Interrupts: a driver never defines an interrupt handler itself (two of
//! them share Timer1's, and a library's handler would land in every
//! binary). It has a function for each of its interrupts, and the binary
//! that uses the driver wires them: `#[avr_device::interrupt(atmega328p)]
//! fn TWI() { burst::on_twi() }`, or [`serial_interrupts!`] for the serial
//! port's two.
#![no_std]
#![deny(missing_docs)]

pub mod board;
pub mod burst;
pub mod drivers;
