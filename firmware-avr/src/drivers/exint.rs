//! External interrupt INT0 (Uno pin D2): the MPU-6050's data-ready pulse.

use avr_device::atmega328p::EXINT;
use avr_device::interrupt::{self, Mutex};
use core::cell::Cell;

/// Rising edges seen since the last [`DataReadyPin::take`], and the time of
/// the latest, µs.
static EDGES: Mutex<Cell<(u8, u32)>> = Mutex::new(Cell::new((0, 0)));

/// INT0 configured for rising edges; it owns the external-interrupt unit.
pub struct DataReadyPin {
    _exint: EXINT,
}

impl DataReadyPin {
    /// Enables INT0 on rising edges (the MPU-6050 drives INT high for 50 µs
    /// per sample). D2 must be an input, as it is after reset.
    pub fn enable(exint: EXINT) -> Self {
        exint.eicra().write(|w| w.isc0().val_0x03());
        exint.eifr().write(|w| w.intf().set(1)); // clear a stale flag
        exint.eimsk().write(|w| w.int0().set_bit());
        DataReadyPin { _exint: exint }
    }

    /// How many edges arrived since the last call (saturating at 255; more
    /// than one means samples were missed) and when the latest came, µs: the
    /// sample's own time, whatever the main loop was doing then.
    pub fn take(&self) -> (u8, u32) {
        interrupt::free(|cs| {
            let edges = EDGES.borrow(cs);
            let (count, at_us) = edges.get();
            edges.set((0, at_us));
            (count, at_us)
        })
    }
}

/// Records a rising edge at `now_us`: the binary's `INT0` interrupt calls
/// it (after starting the sample's burst, [`crate::burst::on_data_ready`]).
pub fn on_edge(now_us: u32) {
    interrupt::free(|cs| {
        let edges = EDGES.borrow(cs);
        let (count, _) = edges.get();
        edges.set((count.saturating_add(1), now_us));
    });
}
