//! A CPU cycle counter on Timer1 for benchmarks: the timer counts every
//! cycle (no prescaler) and its overflow interrupt, every 65,536 cycles,
//! extends the count to 32 bits. The product firmware uses Timer1 as its
//! microsecond clock instead (`clock`); a binary has one or the other.

use crate::drivers::timer1;
use avr_device::atmega328p::TC1;
use avr_device::interrupt::Mutex;
use core::cell::Cell;

/// Timer1 overflows since start.
static OVERFLOWS: Mutex<Cell<u32>> = Mutex::new(Cell::new(0));

/// The running counter; it owns Timer1.
pub struct CycleCounter {
    _timer: TC1,
}

impl CycleCounter {
    /// Starts Timer1 in normal mode at clk/1 with its overflow interrupt.
    pub fn start(timer: TC1) -> Self {
        // SAFETY: normal mode (WGM = 0) and no prescaler are valid settings.
        timer.tccr1a().write(|w| unsafe { w.bits(0) });
        timer.tccr1b().write(|w| w.cs1().direct());
        timer.tcnt1().write(|w| w.set(0));
        timer.timsk1().write(|w| w.toie1().set_bit());
        CycleCounter { _timer: timer }
    }

    /// CPU cycles since start, modulo 2³² (wraps after 268 s).
    pub fn now(&self) -> u32 {
        let (overflows, count) = timer1::read(&OVERFLOWS);
        (overflows << 16) | u32::from(count)
    }
}

/// Counts one Timer1 overflow: the binary's `TIMER1_OVF` interrupt calls
/// it.
pub fn on_overflow() {
    timer1::count_overflow(&OVERFLOWS);
}
