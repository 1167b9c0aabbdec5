//! imu-fusion firmware for the Arduino Uno (ATmega328P at 16 MHz).
//!
//! This is the skeleton the firmware issue builds on: it prints a start-up
//! banner on the serial port (115200 8N1) and blinks the on-board LED (D13),
//! proving the toolchain, the PAC and the `fusion` dependency build for the
//! chip. The MPU-6050 driver, the fusion loop and the serial protocol come next.
#![no_std]
#![no_main]

use avr_device::atmega328p::{Peripherals, USART0};

/// CPU clock of the Uno, Hz.
const CPU_HZ: u32 = 16_000_000;
/// Serial baud rate.
const BAUD: u32 = 115_200;
/// UBRR0 for `BAUD` in double-speed mode (U2X0): round(f / (8·baud)) − 1 = 16,
/// giving 117 647 baud (+2.1 %, as every 16 MHz Arduino at 115200).
const UBRR: u16 = ((CPU_HZ + 4 * BAUD) / (8 * BAUD) - 1) as u16;

#[avr_device::entry]
fn main() -> ! {
    // `take` only fails when called twice; this is the one call.
    let Some(dp) = Peripherals::take() else {
        halt()
    };
    let serial = dp.USART0;
    serial.ubrr0().write(|w| w.set(UBRR));
    serial.ucsr0a().write(|w| w.u2x0().set_bit());
    serial.ucsr0b().write(|w| w.txen0().set_bit());
    write_str(&serial, "imu-fusion firmware-avr ");
    write_str(&serial, env!("CARGO_PKG_VERSION"));
    write_str(&serial, " (skeleton)\r\n");

    dp.PORTB.ddrb().write(|w| w.pb5().set_bit());
    loop {
        dp.PORTB.pinb().write(|w| w.pb5().set_bit()); // writing PINx toggles
        avr_device::asm::delay_cycles(CPU_HZ / 2);
    }
}

/// Sends `text` byte by byte, waiting for the data register to empty.
fn write_str(serial: &USART0, text: &str) {
    for byte in text.bytes() {
        while serial.ucsr0a().read().udre0().bit_is_clear() {}
        serial.udr0().write(|w| w.set(byte));
    }
}

/// Stops the CPU in a tight loop.
fn halt() -> ! {
    loop {
        avr_device::asm::nop();
    }
}

/// No panic is reachable on data; if one happens anyway, stop (the watchdog
/// of the firmware issue will reset the chip). Reading `PanicInfo` would pull
/// formatting code into a 32 KB flash, so it is not read.
#[panic_handler]
fn panic(_info: &core::panic::PanicInfo) -> ! {
    halt()
}
