//! The Arduino Uno: which peripheral and pin does what (thesis 3.4.1 wiring:
//! MPU-6050 SDA → A4, SCL → A5, INT → D2; serial on the USB bridge; LED on D13).

use crate::drivers::clock::Clock;
use crate::drivers::exint::DataReadyPin;
use crate::drivers::twi::Twi;
use crate::drivers::usart::{Baud, Serial};
use crate::drivers::watchdog::{ResetCause, Watchdog};
use avr_device::atmega328p::Peripherals;

/// I2C clock for the MPU-6050 (fast mode).
pub const I2C_HZ: u32 = 400_000;
/// Serial baud rate at start-up.
pub const BAUD: Baud = Baud::B115200;

/// Everything the application uses, configured.
pub struct Board {
    /// Serial over the USB bridge.
    pub serial: Serial,
    /// The I2C bus to the sensor.
    pub i2c: Twi,
    /// Microsecond timebase.
    pub clock: Clock,
    /// The sensor's data-ready interrupt on D2.
    pub data_ready: DataReadyPin,
    /// The watchdog, already running.
    pub watchdog: Watchdog,
    /// Why the chip last reset.
    pub reset_cause: ResetCause,
}

impl Board {
    /// Takes the peripherals (once; `None` on a second call) and configures
    /// them. The watchdog starts first, then the rest; interrupts are still
    /// off on return.
    pub fn take() -> Option<Self> {
        let dp = Peripherals::take()?;
        let (watchdog, reset_cause) = Watchdog::start(dp.WDT, &dp.CPU);
        Some(Self {
            serial: Serial::new(dp.USART0, BAUD),
            i2c: Twi::new(dp.TWI, dp.PORTC, I2C_HZ),
            clock: Clock::start(dp.TC1),
            data_ready: DataReadyPin::enable(dp.EXINT),
            watchdog,
            reset_cause,
        })
    }
}
