//! Timer1 extended past 16 bits by counting its overflows: the reading that
//! the microsecond clock and the benchmarks' cycle counter share (a binary
//! has one or the other, each with its own overflow interrupt).

use avr_device::atmega328p::TC1;
use avr_device::interrupt::{self, Mutex};
use core::cell::Cell;

/// `(overflows, count)`: the overflows counted in `overflows` so far and the
/// timer's count, read together, an overflow that is pending but not yet
/// counted (interrupts off) included.
pub fn read(overflows: &Mutex<Cell<u32>>) -> (u32, u16) {
    interrupt::free(|cs| {
        // SAFETY: read-only access to Timer1's counter and flag registers.
        let timer = unsafe { &*TC1::ptr() };
        let mut counted = overflows.borrow(cs).get();
        let mut count = timer.tcnt1().read().bits();
        if timer.tifr1().read().tov1().bit_is_set() {
            count = timer.tcnt1().read().bits();
            counted = counted.wrapping_add(1);
        }
        (counted, count)
    })
}

/// Counts one overflow (from the overflow interrupt).
pub fn count_overflow(overflows: &Mutex<Cell<u32>>) {
    interrupt::free(|cs| {
        let counted = overflows.borrow(cs);
        counted.set(counted.get().wrapping_add(1));
    });
}
