//! RAM use: the static data's size from the linker, and the stack's peak
//! measured by painting the free RAM at boot and later finding how far down
//! the stack has overwritten the paint.

use core::ptr::addr_of;

extern "C" {
    /// End of .data and .bss (avr-libc's linker script): the free RAM starts here.
    static __heap_start: u8;
}

/// First RAM address of the ATmega328P.
const RAM_START: usize = 0x100;
/// Last RAM address (RAMEND); the stack grows down from here.
const RAM_END: usize = 0x8FF;
/// The paint.
const PAINT: u8 = 0xC5;
/// Bytes below the stack pointer left unpainted at boot (the painting
/// function's own frame).
const MARGIN: usize = 32;

/// SPL and SPH in the data address space.
const SPL: *const u8 = 0x5D as *const u8;
const SPH: *const u8 = 0x5E as *const u8;

fn free_start() -> usize {
    addr_of!(__heap_start) as usize
}

fn stack_pointer() -> usize {
    // SAFETY: reading the stack pointer registers has no side effects.
    let (low, high) = unsafe { (core::ptr::read_volatile(SPL), core::ptr::read_volatile(SPH)) };
    usize::from(u16::from_le_bytes([low, high]))
}

/// Paints the free RAM between the static data and the stack. Called once,
/// first thing at boot.
pub fn paint() {
    let end = stack_pointer().saturating_sub(MARGIN);
    for address in free_start()..end {
        // SAFETY: the addresses lie between the end of .bss and the stack,
        // which nothing uses (there is no heap).
        unsafe { core::ptr::write_volatile(address as *mut u8, PAINT) };
    }
}

/// Static RAM (.data + .bss), bytes.
pub fn static_bytes() -> usize {
    free_start() - RAM_START
}

/// The deepest the stack has been since [`paint`], bytes.
pub fn peak_stack_bytes() -> usize {
    let lowest_untouched = (free_start()..=RAM_END)
        // SAFETY: reading RAM between .bss and the stack top.
        .find(|&address| unsafe { core::ptr::read_volatile(address as *const u8) } != PAINT)
        .unwrap_or(RAM_END);
    RAM_END + 1 - lowest_untouched
}
