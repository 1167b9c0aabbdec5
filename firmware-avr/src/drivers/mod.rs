//! Drivers for the ATmega328P peripherals the firmware uses, on the
//! avr-device PAC. All `unsafe` of the firmware lives in this module.

pub mod burst;
pub mod clock;
pub mod exint;
pub mod flash_text;
pub mod halt;
pub mod ring;
pub mod stack;
pub mod timer1;
pub mod twi;
pub mod usart;
pub mod watchdog;
