//! The fixed-point `fusion` pipeline alone on the chip, fed over the serial
//! port at 1 Mbaud (records in `protocol::bench`): the host configures a
//! `Pipeline` (once per boot, with the constants it derived for the
//! configuration: the chip never derives them), sends raw sensor bursts
//! one at a time, and
//! gets back the outputs and the CPU cycles they took. `host-tool`
//! uses it to check that the chip computes exactly what the host does and to
//! benchmark the pipeline (`cargo run -p host-tool --release --example
//! avr_pipeline_bench`); CI also checks that it links no soft-float routine.
//!
//! It links only the drivers it needs (the serial port, a cycle counter,
//! the RAM gauge), so that the pipeline's own size shows.
#![no_std]
#![no_main]
#![feature(abi_avr_interrupt)]

use embedded_io::Read;
use firmware_avr::drivers::cycle_counter::{self, CycleCounter};
use firmware_avr::drivers::halt::halt;
use firmware_avr::drivers::stack;
use firmware_avr::drivers::usart::{Baud, Serial};
use fusion::Pipeline;
use mpu6050::RawSample;
use protocol::bench::{self, ChipResult};

#[avr_device::entry]
fn main() -> ! {
    stack::paint();
    let Some(dp) = avr_device::atmega328p::Peripherals::take() else {
        halt()
    };
    let mut serial = Serial::new(dp.USART0, Baud::B1000000);
    let counter = CycleCounter::start(dp.TC1);
    // SAFETY: the serial and timer interrupt handlers are set up.
    unsafe { avr_device::interrupt::enable() };
    // One configuration per boot: the pipeline lives in this frame, and a
    // second one built beside it would not fit the 2 KB of RAM.
    let mut pipeline = await_configuration(&mut serial);
    serial.write_blocking(&[bench::READY]);
    loop {
        let mut kind = [0u8];
        let _ = serial.read_exact(&mut kind);
        match kind[0] {
            bench::SAMPLE => sample(&mut pipeline, &mut serial, &counter),
            bench::STATUS_REQUEST => send_status(&mut serial),
            _ => {} // not a record start (or a second configuration): skip it
        }
    }
}

/// Answers a status request with the RAM figures.
#[inline(never)]
fn send_status(serial: &mut Serial) {
    let [s0, s1] = (stack::static_bytes() as u16).to_le_bytes();
    let [p0, p1] = (stack::peak_stack_bytes() as u16).to_le_bytes();
    let [q0, q1] = (core::mem::size_of::<Pipeline>() as u16).to_le_bytes();
    serial.write_blocking(&[bench::STATUS, s0, s1, p0, p1, q0, q1]);
}

/// Skips bytes up to a configure record and returns the pipeline it
/// configures. Out of line, like the other steps, to keep `main`'s frame
/// small: it holds the pipeline alone, not the record and the constants
/// beside it.
#[inline(never)]
fn await_configuration(serial: &mut Serial) -> Pipeline {
    loop {
        let mut kind = [0u8];
        let _ = serial.read_exact(&mut kind);
        if kind[0] == bench::CONFIGURE {
            let mut body = [0u8; bench::CONFIGURE_LEN - 1];
            let _ = serial.read_exact(&mut body);
            let (config, constants) = bench::decode_configure(&body);
            return Pipeline::with_constants(&config, constants);
        }
    }
}

/// Reads the body of a sample record, runs it through the pipeline and
/// answers with the result: the update's cycles, and those of the output
/// a display line or frame needs (the orientation and its Euler angles).
/// Out of line: the pipeline is reached through a pointer, not as part of
/// `main`'s stack frame.
#[inline(never)]
fn sample(pipeline: &mut Pipeline, serial: &mut Serial, counter: &CycleCounter) {
    let mut body = [0u8; bench::SAMPLE_LEN - 1];
    let _ = serial.read_exact(&mut body);
    let (t_us, burst) = bench::decode_sample(&body);
    let reading = RawSample::from_burst(&burst).reading(t_us);
    // What reading the counter costs, taken off both measurements.
    let overhead = {
        let start = counter.now();
        counter.now().wrapping_sub(start)
    };
    let start = counter.now();
    pipeline.update(reading);
    let updated = counter.now();
    let (quaternion, euler) = pipeline.orientation_and_euler();
    let done = counter.now();
    let result = ChipResult::of(
        pipeline,
        quaternion,
        [euler.roll, euler.pitch, euler.yaw],
        updated.wrapping_sub(start).wrapping_sub(overhead),
        done.wrapping_sub(updated).wrapping_sub(overhead),
    );
    serial.write_blocking(&result.encode());
}

firmware_avr::serial_interrupts!();

#[avr_device::interrupt(atmega328p)]
fn TIMER1_OVF() {
    cycle_counter::on_overflow();
}
