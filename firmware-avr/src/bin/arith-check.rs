//! The fixed-point primitives on the chip: computes
//! `protocol::bench::arithmetic_digest` (products, roots, `atan2`, factors
//! and the tilt quaternion over edge and pseudo-random inputs, which on the
//! AVR run hand-written code) and prints it once over the serial port at
//! 1 Mbaud as `digest: a b c d e f g h`. `host-tool --test chip_arithmetic` compares it
//! with the host's digest of the portable code.
#![no_std]
#![no_main]
#![feature(abi_avr_interrupt)]

use firmware_avr::drivers::halt::halt;
use firmware_avr::drivers::usart::{Baud, Serial};
use protocol::bench::arithmetic_digest;

/// Inputs in the digest.
const COUNT: u16 = 3000;

#[avr_device::entry]
fn main() -> ! {
    let Some(dp) = avr_device::atmega328p::Peripherals::take() else {
        halt()
    };
    let mut serial = Serial::new(dp.USART0, Baud::B1000000);
    // SAFETY: the serial interrupt handlers are set up.
    unsafe { avr_device::interrupt::enable() };
    let digest = arithmetic_digest(COUNT);
    let _ = ufmt::uwrite!(serial, "digest:");
    for word in digest {
        let _ = ufmt::uwrite!(serial, " {}", word);
    }
    let _ = ufmt::uwrite!(serial, "\n");
    serial.flush();
    halt()
}

firmware_avr::serial_interrupts!();
