//! The watchdog: resets the chip if the main loop stops feeding it.

use avr_device::atmega328p::{CPU, WDT};

/// Why the chip last reset, from MCUSR.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ResetCause {
    /// Power on or brown-out.
    PowerOn,
    /// The reset pin (or a bootloader).
    External,
    /// The watchdog expired: the firmware hung.
    Watchdog,
}

/// The enabled watchdog.
pub struct Watchdog {
    wdt: WDT,
}

/// WDTCSR: WDCE | WDE, the timed-sequence unlock.
const WDTCSR_CHANGE_ENABLE: u8 = 0x18;
/// WDTCSR: WDE with WDP2 | WDP1 (1 s), system reset mode.
const WDTCSR_RESET_1S: u8 = 0x0E;

impl Watchdog {
    /// Reads and clears the reset cause, then enables a 1 s watchdog. Called
    /// first thing at boot: after a watchdog reset the watchdog stays on with
    /// its shortest timeout until WDRF is cleared. (On an Uno, Optiboot clears
    /// MCUSR before the firmware starts, so there every reset reads as power-on.)
    pub fn start(wdt: WDT, cpu: &CPU) -> (Self, ResetCause) {
        let flags = cpu.mcusr().read().bits();
        // SAFETY: clearing MCUSR's flags is always valid.
        cpu.mcusr().write(|w| unsafe { w.bits(0) });
        let cause = if flags & 0x08 != 0 {
            ResetCause::Watchdog
        } else if flags & 0x02 != 0 {
            ResetCause::External
        } else {
            ResetCause::PowerOn
        };
        let watchdog = Self { wdt };
        avr_device::interrupt::free(|_| {
            avr_device::asm::wdr();
            // SAFETY: the datasheet's timed sequence: the new value must be
            // written within four cycles of the unlock, with interrupts off.
            watchdog
                .wdt
                .wdtcsr()
                .write(|w| unsafe { w.bits(WDTCSR_CHANGE_ENABLE) });
            watchdog
                .wdt
                .wdtcsr()
                .write(|w| unsafe { w.bits(WDTCSR_RESET_1S) });
        });
        (watchdog, cause)
    }

    /// Restarts the timeout. Only the main loop, when healthy, calls this.
    pub fn feed(&self) {
        avr_device::asm::wdr();
    }
}
