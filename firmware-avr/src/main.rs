//! imu-fusion firmware for the Arduino Uno (ATmega328P at 16 MHz): reads the
//! MPU-6050 over I2C at 100–1000 Hz and reports every sample on the serial
//! port (115200 8N1 to start with): raw readings as text lines for a terminal,
//! or checksummed binary frames for `host-tool record`. Fusing in this
//! firmware is the next step: the fixed-point pipeline alone takes 29 KB of
//! flash and about 110k cycles a sample with Kalman (`pipeline-bench`).
//!
//! Layers: the avr-device PAC → `drivers` (one file per peripheral, all the
//! `unsafe`) → `board` (the Uno's pins) → `app`.
#![no_std]
#![no_main]
#![feature(abi_avr_interrupt)]

mod app;
mod board;
mod drivers;

#[avr_device::entry]
fn main() -> ! {
    drivers::stack::paint();
    let Some(board) = board::Board::take() else {
        drivers::halt::halt()
    };
    // SAFETY: every interrupt handler and the state it shares are set up.
    unsafe { avr_device::interrupt::enable() };
    app::App::new(board).run()
}
