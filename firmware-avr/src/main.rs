//! imu-fusion firmware for the Arduino Uno (ATmega328P at 16 MHz): reads the
//! MPU-6050 over I2C at 100–1000 Hz and reports every sample on the serial
//! port (115200 8N1 to start with): raw readings as text lines for a terminal,
//! or checksummed binary frames for `host-tool record`. Fusing in this
//! firmware is the next step: the fixed-point pipeline alone takes 26 KB of
//! flash (`pipeline-bench`).
//!
//! The application is [`app`], on the crate's drivers, board and sensor
//! reader; this file starts it and wires the interrupts to the drivers.
#![no_std]
#![no_main]
#![feature(abi_avr_interrupt)]

mod app;

use firmware_avr::drivers::{clock, exint, halt, stack};
use firmware_avr::{board, burst};

#[avr_device::entry]
fn main() -> ! {
    stack::paint();
    let Some(board) = board::Board::take() else {
        halt::halt()
    };
    // SAFETY: every interrupt handler and the state it shares are set up.
    unsafe { avr_device::interrupt::enable() };
    app::App::new(board).run()
}

firmware_avr::serial_interrupts!();

#[avr_device::interrupt(atmega328p)]
fn TIMER1_OVF() {
    clock::on_overflow();
}

#[avr_device::interrupt(atmega328p)]
fn INT0() {
    let now = clock::micros();
    burst::on_data_ready(now);
    exint::on_edge(now);
}

#[avr_device::interrupt(atmega328p)]
fn TWI() {
    burst::on_twi();
}
