//! A microsecond timebase on Timer1: 16 MHz / 8 = 2 counts per µs, and an
//! overflow interrupt every 32.768 ms that extends the count. [`micros`] wraps
//! around u32 every 71.6 minutes, as `fusion` expects.

use crate::drivers::timer1;
use avr_device::atmega328p::TC1;
use avr_device::interrupt::Mutex;
use core::cell::Cell;

/// Timer1 overflows since start.
static OVERFLOWS: Mutex<Cell<u32>> = Mutex::new(Cell::new(0));

/// The running timebase; it owns Timer1.
pub struct Clock {
    _timer: TC1,
}

impl Clock {
    /// Starts Timer1 in normal mode at clk/8 with its overflow interrupt.
    /// Interrupts must be enabled for the count to extend past 32 ms.
    pub fn start(timer: TC1) -> Self {
        // SAFETY: normal mode (WGM = 0) and the prescaler are valid settings.
        timer.tccr1a().write(|w| unsafe { w.bits(0) });
        timer.tccr1b().write(|w| w.cs1().prescale_8());
        timer.tcnt1().write(|w| w.set(0));
        timer.timsk1().write(|w| w.toie1().set_bit());
        // The ISR and `micros` reach the registers through their address;
        // holding the peripheral keeps anyone else from reconfiguring it.
        Clock { _timer: timer }
    }

    /// Microseconds since start, modulo 2³².
    pub fn micros(&self) -> u32 {
        micros()
    }

    /// Waits at least `us` microseconds.
    pub fn delay_us(&self, us: u32) {
        let start = micros();
        while micros().wrapping_sub(start) < us {}
    }
}

/// Microseconds since the clock started, modulo 2³².
pub fn micros() -> u32 {
    let (overflows, count) = timer1::read(&OVERFLOWS);
    overflows
        .wrapping_mul(32_768)
        .wrapping_add(u32::from(count >> 1))
}

impl embedded_hal::delay::DelayNs for Clock {
    fn delay_ns(&mut self, ns: u32) {
        Clock::delay_us(self, ns.div_ceil(1000));
    }
    fn delay_us(&mut self, us: u32) {
        Clock::delay_us(self, us);
    }
}

/// Counts one Timer1 overflow: the binary's `TIMER1_OVF` interrupt calls
/// it.
pub fn on_overflow() {
    timer1::count_overflow(&OVERFLOWS);
}
