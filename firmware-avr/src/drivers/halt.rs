//! Stopping the CPU, and the panic handler every binary of the firmware uses.

/// Stops the CPU in a tight loop (where the watchdog runs, it then resets
/// the chip).
pub fn halt() -> ! {
    loop {
        avr_device::asm::nop();
    }
}

/// No panic is reachable on data; if one happens anyway, stop. Reading
/// `PanicInfo` would pull formatting code into a 32 KB flash, so it is not
/// read.
#[panic_handler]
fn panic(_info: &core::panic::PanicInfo) -> ! {
    halt()
}
