//! TWI (I2C) master on A4 (SDA) / A5 (SCL), implementing embedded-hal 1.0
//! [`I2c`]. Every wait has a timeout, errors are typed, and a stuck bus is
//! recovered by clocking SCL until the slave lets go of SDA, then a STOP.
//!
//! The bus is shared with one transfer driven from interrupts (the sensor's
//! sample burst, [`crate::burst`]): the driver owns the lock between the
//! two. An interrupt-driven transfer starts only while no blocking
//! transaction holds the bus ([`claim_for_interrupts`]), and a blocking
//! transaction waits for one in progress to end ([`release_from_interrupts`]).

use crate::drivers::clock::micros;
use avr_device::atmega328p::{PORTC, TWI};
use core::sync::atomic::{AtomicBool, Ordering};
use embedded_hal::i2c::{ErrorKind, ErrorType, I2c, NoAcknowledgeSource, Operation};

/// A blocking transaction holds the bus.
static HELD_BLOCKING: AtomicBool = AtomicBool::new(false);
/// A transfer driven from interrupts holds the bus.
static HELD_BY_INTERRUPTS: AtomicBool = AtomicBool::new(false);

/// Takes the bus for a transfer driven from interrupts, from an interrupt
/// handler or with interrupts off; false while a blocking transaction or
/// another such transfer holds it.
pub(crate) fn claim_for_interrupts() -> bool {
    if HELD_BLOCKING.load(Ordering::Acquire) || HELD_BY_INTERRUPTS.load(Ordering::Acquire) {
        return false;
    }
    HELD_BY_INTERRUPTS.store(true, Ordering::Release);
    true
}

/// Gives the bus back after a transfer driven from interrupts ended (its
/// STOP issued) or was abandoned.
pub(crate) fn release_from_interrupts() {
    HELD_BY_INTERRUPTS.store(false, Ordering::Release);
}

/// The bus held by a blocking transaction, until dropped.
struct BlockingHold;

impl BlockingHold {
    /// Keeps new interrupt-driven transfers from starting, then waits for
    /// the one in progress (if any) to end, and for its STOP. One that
    /// outlasts the bus timeout is stopped and its claim dropped: its owner
    /// sees it as stuck (see [`crate::burst::take_error`]).
    fn take() -> Self {
        HELD_BLOCKING.store(true, Ordering::Release);
        let start = micros();
        while HELD_BY_INTERRUPTS.load(Ordering::Acquire) {
            if micros().wrapping_sub(start) > STEP_TIMEOUT_US {
                avr_device::interrupt::free(|_| {
                    // Unless the transfer ended meanwhile (its STOP must
                    // not be cut off).
                    if HELD_BY_INTERRUPTS.load(Ordering::Acquire) {
                        // SAFETY: TWCR = 0 switches the TWI off, a
                        // documented command.
                        unsafe { &*TWI::ptr() }
                            .twcr()
                            .write(|w| unsafe { w.bits(0) });
                        release_from_interrupts();
                    }
                });
                break;
            }
        }
        // A STOP just issued completes within a bit time.
        // SAFETY: a read of TWCR.
        let twcr = || unsafe { &*TWI::ptr() }.twcr().read().bits();
        while twcr() & TWSTO != 0 && micros().wrapping_sub(start) < STEP_TIMEOUT_US {}
        BlockingHold
    }
}

impl Drop for BlockingHold {
    fn drop(&mut self) {
        HELD_BLOCKING.store(false, Ordering::Release);
    }
}

/// Why a transfer failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum TwiError {
    /// Nothing acknowledged the address: no device, or it is disconnected.
    AddressNack,
    /// The device refused a data byte.
    DataNack,
    /// Another master won the bus.
    ArbitrationLost,
    /// An illegal START or STOP was seen on the bus.
    BusError,
    /// The hardware did not finish a step in time (a stuck bus).
    Timeout,
}

impl embedded_hal::i2c::Error for TwiError {
    fn kind(&self) -> ErrorKind {
        match self {
            TwiError::AddressNack => ErrorKind::NoAcknowledge(NoAcknowledgeSource::Address),
            TwiError::DataNack => ErrorKind::NoAcknowledge(NoAcknowledgeSource::Data),
            TwiError::ArbitrationLost => ErrorKind::ArbitrationLoss,
            TwiError::BusError => ErrorKind::Bus,
            TwiError::Timeout => ErrorKind::Other,
        }
    }
}

/// TWCR bits.
pub(crate) const TWINT: u8 = 1 << 7;
pub(crate) const TWEA: u8 = 1 << 6;
pub(crate) const TWSTA: u8 = 1 << 5;
pub(crate) const TWSTO: u8 = 1 << 4;
pub(crate) const TWEN: u8 = 1 << 2;
pub(crate) const TWIE: u8 = 1 << 0;

/// TWSR status codes (prescaler bits masked off).
pub(crate) mod status {
    pub const START: u8 = 0x08;
    pub const REPEATED_START: u8 = 0x10;
    pub const SLA_W_ACK: u8 = 0x18;
    pub const SLA_W_NACK: u8 = 0x20;
    pub const DATA_W_ACK: u8 = 0x28;
    pub const DATA_W_NACK: u8 = 0x30;
    pub const ARBITRATION_LOST: u8 = 0x38;
    pub const SLA_R_ACK: u8 = 0x40;
    pub const SLA_R_NACK: u8 = 0x48;
    pub const DATA_R_ACK: u8 = 0x50;
    pub const DATA_R_NACK: u8 = 0x58;
}

/// PORTC bits of the bus lines.
const SDA: u8 = 1 << 4;
const SCL: u8 = 1 << 5;

/// Longest wait for one bus step, µs: a byte takes 22.5 µs at 400 kHz.
pub(crate) const STEP_TIMEOUT_US: u32 = 2_000;

/// The TWI master. It owns port C, whose A4/A5 it drives during recovery.
pub struct Twi {
    twi: TWI,
    port: PORTC,
    twbr: u8,
}

impl Twi {
    /// Enables the master at `scl_hz` (400 kHz for the MPU-6050), with the
    /// internal pull-ups on as a backstop to the module's.
    pub fn new(twi: TWI, port: PORTC, scl_hz: u32) -> Self {
        let twbr = ((16_000_000 / scl_hz).saturating_sub(16) / 2).min(255) as u8;
        let mut bus = Self { twi, port, twbr };
        bus.enable();
        bus
    }

    fn enable(&mut self) {
        // SAFETY: inputs with pull-ups on A4/A5; TWI prescaler 1 and the bit
        // rate register are plain values.
        self.port
            .ddrc()
            .modify(|r, w| unsafe { w.bits(r.bits() & !(SDA | SCL)) });
        self.port
            .portc()
            .modify(|r, w| unsafe { w.bits(r.bits() | SDA | SCL) });
        self.twi.twsr().write(|w| unsafe { w.bits(0) });
        self.twi.twbr().write(|w| w.set(self.twbr));
        self.twi.twcr().write(|w| unsafe { w.bits(TWEN) });
    }

    fn control(&mut self, bits: u8) {
        // SAFETY: every TWCR combination used here is a documented command.
        self.twi.twcr().write(|w| unsafe { w.bits(bits) });
    }

    /// Waits for the current step; returns the status.
    fn wait(&mut self) -> Result<u8, TwiError> {
        let start = micros();
        while self.twi.twcr().read().bits() & TWINT == 0 {
            if micros().wrapping_sub(start) > STEP_TIMEOUT_US {
                return Err(TwiError::Timeout);
            }
        }
        Ok(self.twi.twsr().read().bits() & 0xF8)
    }

    fn start(&mut self) -> Result<(), TwiError> {
        self.control(TWINT | TWSTA | TWEN);
        match self.wait()? {
            status::START | status::REPEATED_START => Ok(()),
            other => Err(classify(other)),
        }
    }

    fn address(&mut self, address: u8, read: bool) -> Result<(), TwiError> {
        self.twi
            .twdr()
            .write(|w| w.set(address << 1 | u8::from(read)));
        self.control(TWINT | TWEN);
        match (self.wait()?, read) {
            (status::SLA_W_ACK, false) | (status::SLA_R_ACK, true) => Ok(()),
            (status::SLA_W_NACK | status::SLA_R_NACK, _) => Err(TwiError::AddressNack),
            (other, _) => Err(classify(other)),
        }
    }

    fn write_byte(&mut self, byte: u8) -> Result<(), TwiError> {
        self.twi.twdr().write(|w| w.set(byte));
        self.control(TWINT | TWEN);
        match self.wait()? {
            status::DATA_W_ACK => Ok(()),
            status::DATA_W_NACK => Err(TwiError::DataNack),
            other => Err(classify(other)),
        }
    }

    fn read_byte(&mut self, acknowledge: bool) -> Result<u8, TwiError> {
        self.control(TWINT | TWEN | if acknowledge { TWEA } else { 0 });
        match self.wait()? {
            status::DATA_R_ACK | status::DATA_R_NACK => Ok(self.twi.twdr().read().bits()),
            other => Err(classify(other)),
        }
    }

    fn stop(&mut self) -> Result<(), TwiError> {
        self.control(TWINT | TWSTO | TWEN);
        let start = micros();
        while self.twi.twcr().read().bits() & TWSTO != 0 {
            if micros().wrapping_sub(start) > STEP_TIMEOUT_US {
                return Err(TwiError::Timeout);
            }
        }
        Ok(())
    }

    /// Frees a bus held low by a slave stuck mid-byte: up to nine SCL pulses
    /// until SDA reads high, then a STOP, then the TWI is enabled again.
    pub fn recover(&mut self) {
        self.control(0);
        let half_period_us = 5;
        let pause = || {
            let start = micros();
            while micros().wrapping_sub(start) < half_period_us {}
        };
        // SAFETY: bit-banging A4/A5 as open-drain: a line is driven low by
        // making it an output (PORT bit 0), released by making it an input.
        let set = |bits: u8, on: bool| {
            self.port.ddrc().modify(|r, w| unsafe {
                w.bits(if on {
                    r.bits() | bits
                } else {
                    r.bits() & !bits
                })
            })
        };
        self.port
            .portc()
            .modify(|r, w| unsafe { w.bits(r.bits() & !(SDA | SCL)) });
        for _ in 0..9 {
            if self.port.pinc().read().bits() & SDA != 0 {
                break;
            }
            set(SCL, true);
            pause();
            set(SCL, false);
            pause();
        }
        // STOP: SDA rises while SCL is high.
        set(SDA, true);
        pause();
        set(SCL, false);
        pause();
        set(SDA, false);
        pause();
        self.enable();
    }

    /// Runs `operations` as one transaction (see [`I2c::transaction`]).
    fn run(&mut self, address: u8, operations: &mut [Operation<'_>]) -> Result<(), TwiError> {
        let mut previous_was_read: Option<bool> = None;
        let count = operations.len();
        // Bytes read so far in the current run of reads.
        let mut run_bytes = 0usize;
        for index in 0..count {
            let is_read = matches!(operations[index], Operation::Read(_));
            if previous_was_read != Some(is_read) {
                self.start()?;
                self.address(address, is_read)?;
                run_bytes = 0;
            }
            // Whether a later read of this run still has bytes to read: then
            // this one ACKs its last byte, else it NACKs it (the master must
            // NACK the last byte before a repeated START or STOP).
            let more_to_read = operations[index + 1..]
                .iter()
                .map_while(|op| match op {
                    Operation::Read(buffer) => Some(buffer.len()),
                    Operation::Write(_) => None,
                })
                .any(|len| len > 0);
            match &mut operations[index] {
                Operation::Write(bytes) => {
                    for &byte in bytes.iter() {
                        self.write_byte(byte)?;
                    }
                }
                Operation::Read(buffer) => {
                    let len = buffer.len();
                    for (i, slot) in buffer.iter_mut().enumerate() {
                        *slot = self.read_byte(i + 1 < len || more_to_read)?;
                    }
                    run_bytes += len;
                    if run_bytes == 0 && !more_to_read {
                        // A run of empty reads: after SLA+R the slave drives
                        // the bus, so read one byte, NACK it and drop it.
                        self.read_byte(false)?;
                    }
                }
            }
            previous_was_read = Some(is_read);
        }
        if count == 0 {
            // An empty transaction still addresses the device (a probe).
            self.start()?;
            self.address(address, false)?;
        }
        self.stop()
    }
}

/// The error a status other than the expected one means.
fn classify(status: u8) -> TwiError {
    match status {
        status::ARBITRATION_LOST => TwiError::ArbitrationLost,
        // 0x00 (an illegal START or STOP), and any status out of sequence.
        _ => TwiError::BusError,
    }
}

impl ErrorType for Twi {
    type Error = TwiError;
}

impl I2c for Twi {
    /// Runs the operations while the bus is held for them (see the module
    /// docs).
    fn transaction(
        &mut self,
        address: u8,
        operations: &mut [Operation<'_>],
    ) -> Result<(), Self::Error> {
        let _held = BlockingHold::take();
        let result = self.run(address, operations);
        match result {
            Ok(()) => Ok(()),
            Err(TwiError::Timeout | TwiError::BusError) => {
                self.recover();
                result
            }
            Err(TwiError::ArbitrationLost) => result,
            Err(_) => {
                // Release the bus after a NACK; if even that hangs, recover.
                if self.stop().is_err() {
                    self.recover();
                }
                result
            }
        }
    }
}
