//! Drivers for the ATmega328P peripherals the firmware uses, on the
//! avr-device PAC. The firmware's `unsafe` code lives in this module, in
//! [`crate::burst`] (which drives TWI from its interrupt) and in each
//! binary's enabling of interrupts. A driver with an interrupt has a
//! function the binary's handler calls (see the crate docs).

pub mod clock;
pub mod cycle_counter;
pub mod exint;
pub mod flash_text;
pub mod halt;
pub mod ring;
pub mod stack;
pub mod timer1;
pub mod twi;
pub mod usart;
pub mod watchdog;
