//! The MPU-6050's samples, read under interrupts: the data-ready pulse
//! starts a burst (the binary's `INT0` handler calls [`on_data_ready`]), the
//! TWI interrupt steps it ([`on_twi`]) through START, SLA+W, the register
//! 0x3B, a repeated START, SLA+R and 14 bytes, and the finished sample
//! waits in a queue with the time of its pulse. The 462 µs the bus needs no
//! longer block the main loop, which may be busy printing when a sample comes.
//!
//! This reads the sensor rather than driving a peripheral, so it sits
//! beside the application, on the TWI driver: a burst starts only when the
//! driver gives it the bus ([`twi::claim_for_interrupts`]), which its
//! blocking transactions hold while they run.

use crate::drivers::clock::micros;
use crate::drivers::ring::Ring;
use crate::drivers::twi::{
    self, status, TwiError, STEP_TIMEOUT_US, TWEA, TWEN, TWIE, TWINT, TWSTA, TWSTO,
};
use avr_device::atmega328p::TWI;
use core::cell::UnsafeCell;
use core::sync::atomic::{AtomicBool, AtomicU8, Ordering};

use mpu6050::register::{ACCEL_XOUT_H as FIRST_REGISTER, ADDRESS_AD0_LOW};

/// Bytes of one sample burst.
const BURST_LEN: usize = mpu6050::RawSample::BURST_LEN;
/// Bytes of one queued sample: the pulse time (u32) and the burst.
const ENTRY_LEN: usize = 4 + BURST_LEN;

/// Where the reader is.
mod step {
    pub const IDLE: u8 = 0;
    pub const START: u8 = 1;
    pub const ADDRESS_WRITE: u8 = 2;
    pub const REGISTER: u8 = 3;
    pub const REPEATED_START: u8 = 4;
    pub const ADDRESS_READ: u8 = 5;
    pub const READING: u8 = 6;
}

static ENABLED: AtomicBool = AtomicBool::new(false);
static STEP: AtomicU8 = AtomicU8::new(step::IDLE);
static INDEX: AtomicU8 = AtomicU8::new(0);
static ADDRESS: AtomicU8 = AtomicU8::new(ADDRESS_AD0_LOW);
/// 0: no error; else a [`TwiError`] code + 1.
static ERROR: AtomicU8 = AtomicU8::new(0);
/// Pulses that came while a burst was still running, or with a full queue.
static OVERRUNS: AtomicU8 = AtomicU8::new(0);
/// Finished samples: seven entries of [`ENTRY_LEN`] bytes (127 bytes).
static DONE: Ring<128> = Ring::new();

/// The burst being read, and when it started; touched only by the INT0 and
/// TWI interrupts, which do not nest.
struct Current {
    bytes: [u8; BURST_LEN],
    started_us: u32,
    pulse_us: u32,
}

struct Shared(UnsafeCell<Current>);
// SAFETY: only the INT0 and TWI handlers use it, and AVR handlers run with
// interrupts off, one at a time.
unsafe impl Sync for Shared {}
static CURRENT: Shared = Shared(UnsafeCell::new(Current {
    bytes: [0; BURST_LEN],
    started_us: 0,
    pulse_us: 0,
}));

fn twi() -> &'static avr_device::atmega328p::twi::RegisterBlock {
    // SAFETY: the TWI registers; the reader and the blocking driver never use
    // them at the same time (the driver's lock, see the module docs).
    unsafe { &*TWI::ptr() }
}

fn control(bits: u8) {
    // SAFETY: every TWCR value used is a documented command.
    twi().twcr().write(|w| unsafe { w.bits(bits) });
}

/// Lets data-ready pulses start bursts from the device at `address`, or
/// stops them (the app falls back to blocking reads). Either way, samples
/// still queued from before are dropped: their times belong to another run.
pub fn enable(address: u8, on: bool) {
    avr_device::interrupt::free(|_| {
        ADDRESS.store(address, Ordering::Relaxed);
        ENABLED.store(on, Ordering::Release);
        if STEP.load(Ordering::Relaxed) != step::IDLE {
            control(TWINT | TWSTO | TWEN);
            STEP.store(step::IDLE, Ordering::Relaxed);
            twi::release_from_interrupts();
        }
        ERROR.store(0, Ordering::Relaxed);
        OVERRUNS.store(0, Ordering::Relaxed);
    });
    while DONE.pop().is_some() {}
}

fn count_overrun() {
    OVERRUNS.store(
        OVERRUNS.load(Ordering::Relaxed).saturating_add(1),
        Ordering::Relaxed,
    );
}

/// Starts the burst of the sample whose data-ready pulse came at `now_us`:
/// the binary's `INT0` interrupt calls it.
pub fn on_data_ready(now_us: u32) {
    if !ENABLED.load(Ordering::Acquire) {
        return;
    }
    // Still busy, no room, or the bus held by a blocking transaction: this
    // sample is lost, and counted. (The claim comes last: once taken, the
    // burst starts.)
    if STEP.load(Ordering::Acquire) != step::IDLE
        || DONE.free() < ENTRY_LEN
        || !twi::claim_for_interrupts()
    {
        count_overrun();
        return;
    }
    // SAFETY: see `Shared`.
    let current = unsafe { &mut *CURRENT.0.get() };
    current.pulse_us = now_us;
    current.started_us = now_us;
    INDEX.store(0, Ordering::Relaxed);
    STEP.store(step::START, Ordering::Release);
    control(TWINT | TWSTA | TWEN | TWIE);
}

/// Ends the burst with `error` (or success, `None`) and releases the bus.
fn finish(error: Option<TwiError>) {
    control(TWINT | TWSTO | TWEN);
    if let Some(error) = error {
        ERROR.store(error as u8 + 1, Ordering::Release);
    }
    STEP.store(step::IDLE, Ordering::Release);
    twi::release_from_interrupts();
}

/// Takes the burst one step further: the binary's `TWI` interrupt calls it.
pub fn on_twi() {
    let bus = twi();
    let code = bus.twsr().read().bits() & 0xF8;
    // SAFETY: see `Shared`.
    let current = unsafe { &mut *CURRENT.0.get() };
    let address = ADDRESS.load(Ordering::Relaxed);
    match (STEP.load(Ordering::Acquire), code) {
        (step::START, status::START) => {
            bus.twdr().write(|w| w.set(address << 1));
            STEP.store(step::ADDRESS_WRITE, Ordering::Relaxed);
            control(TWINT | TWEN | TWIE);
        }
        (step::ADDRESS_WRITE, status::SLA_W_ACK) => {
            bus.twdr().write(|w| w.set(FIRST_REGISTER));
            STEP.store(step::REGISTER, Ordering::Relaxed);
            control(TWINT | TWEN | TWIE);
        }
        (step::REGISTER, status::DATA_W_ACK) => {
            STEP.store(step::REPEATED_START, Ordering::Relaxed);
            control(TWINT | TWSTA | TWEN | TWIE);
        }
        (step::REPEATED_START, status::REPEATED_START) => {
            bus.twdr().write(|w| w.set(address << 1 | 1));
            STEP.store(step::ADDRESS_READ, Ordering::Relaxed);
            control(TWINT | TWEN | TWIE);
        }
        (step::ADDRESS_READ, status::SLA_R_ACK) => {
            STEP.store(step::READING, Ordering::Relaxed);
            control(TWINT | TWEN | TWIE | TWEA);
        }
        (step::READING, status::DATA_R_ACK | status::DATA_R_NACK) => {
            let index = usize::from(INDEX.load(Ordering::Relaxed));
            if index < BURST_LEN {
                current.bytes[index] = bus.twdr().read().bits();
            }
            let next = index + 1;
            INDEX.store(next as u8, Ordering::Relaxed);
            if next >= BURST_LEN {
                // Room for the entry was checked when the burst started.
                DONE.push_slice(&current.pulse_us.to_le_bytes());
                DONE.push_slice(&current.bytes);
                finish(None);
            } else if next + 1 == BURST_LEN {
                control(TWINT | TWEN | TWIE); // NACK the last byte
            } else {
                control(TWINT | TWEN | TWIE | TWEA);
            }
        }
        (_, status::SLA_W_NACK | status::SLA_R_NACK) => finish(Some(TwiError::AddressNack)),
        (_, status::DATA_W_NACK) => finish(Some(TwiError::DataNack)),
        (_, status::ARBITRATION_LOST) => {
            // The bus is another master's: release it, no STOP.
            control(TWINT | TWEN);
            ERROR.store(TwiError::ArbitrationLost as u8 + 1, Ordering::Release);
            STEP.store(step::IDLE, Ordering::Release);
            twi::release_from_interrupts();
        }
        _ => finish(Some(TwiError::BusError)),
    }
}

/// The next finished sample: its pulse time and the 14 bytes.
pub fn take_sample() -> Option<(u32, [u8; BURST_LEN])> {
    let mut entry = [0u8; ENTRY_LEN];
    if !DONE.pop_into(&mut entry) {
        return None;
    }
    let mut bytes = [0u8; BURST_LEN];
    bytes.copy_from_slice(&entry[4..]);
    Some((
        u32::from_le_bytes([entry[0], entry[1], entry[2], entry[3]]),
        bytes,
    ))
}

/// Pulses lost since the last call (a burst was still running, or the queue
/// was full).
pub fn take_overruns() -> u8 {
    avr_device::interrupt::free(|_| {
        let overruns = OVERRUNS.load(Ordering::Relaxed);
        OVERRUNS.store(0, Ordering::Relaxed);
        overruns
    })
}

/// The error that ended a burst, if one did since the last call; a burst
/// stuck longer than the bus timeout is ended with [`TwiError::Timeout`].
pub fn take_error() -> Option<TwiError> {
    let (timed_out, code) = avr_device::interrupt::free(|_| {
        // SAFETY: the handlers cannot run inside this critical section.
        let started = unsafe { (*CURRENT.0.get()).started_us };
        let running = STEP.load(Ordering::Relaxed) != step::IDLE;
        if running && micros().wrapping_sub(started) > STEP_TIMEOUT_US {
            control(0); // stop the hardware; the caller recovers the bus
            STEP.store(step::IDLE, Ordering::Relaxed);
            twi::release_from_interrupts();
            return (true, 0);
        }
        let code = ERROR.load(Ordering::Relaxed);
        ERROR.store(0, Ordering::Relaxed);
        (false, code)
    });
    if timed_out {
        return Some(TwiError::Timeout);
    }
    match code {
        0 => None,
        code => Some(match code - 1 {
            0 => TwiError::AddressNack,
            1 => TwiError::DataNack,
            2 => TwiError::ArbitrationLost,
            3 => TwiError::BusError,
            _ => TwiError::Timeout,
        }),
    }
}
