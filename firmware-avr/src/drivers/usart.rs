//! USART0, interrupt-driven both ways: a transmit ring buffer drained by the
//! data-register-empty interrupt, so printing never stalls sampling, and a
//! receive buffer filled by the receive interrupt, for key commands. The main
//! loop never polls the status register (which also keeps simavr from
//! throttling to wall-clock time).

use crate::drivers::ring::Ring;
use avr_device::atmega328p::USART0;
use avr_device::interrupt;

/// Transmit ring: main loop → data-register-empty interrupt (255 bytes:
/// three output lines, or nine binary frames).
static TX: Ring<256> = Ring::new();
/// Receive ring: receive interrupt → main loop (a burst of typed keys).
static RX: Ring<16> = Ring::new();

/// Baud rates of the port (U2X mode on a 16 MHz Uno).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Baud {
    /// 115200 (117647 actual, +2.1 %, as on every 16 MHz Arduino).
    B115200,
    /// 500000, exact.
    B500000,
    /// 1000000, exact: enough for every raw sample at 1 kHz in binary.
    B1000000,
}

impl Baud {
    /// UBRR0 in double-speed mode: 16 MHz / (8·baud) − 1.
    const fn ubrr(self) -> u16 {
        match self {
            Baud::B115200 => 16,
            Baud::B500000 => 3,
            Baud::B1000000 => 1,
        }
    }

    /// The nominal rate, bits per second.
    pub const fn bits_per_second(self) -> u32 {
        match self {
            Baud::B115200 => 115_200,
            Baud::B500000 => 500_000,
            Baud::B1000000 => 1_000_000,
        }
    }
}

/// The serial port; it owns USART0 (the interrupts reach it by address).
pub struct Serial {
    _usart: USART0,
}

impl Serial {
    /// Configures 8N1 at `baud` and enables both directions and the receive
    /// interrupt.
    pub fn new(usart: USART0, baud: Baud) -> Self {
        // U2X first: simavr derives its byte time when UBRR0 is written.
        usart.ucsr0a().write(|w| w.u2x0().set_bit());
        usart.ubrr0().write(|w| w.set(baud.ubrr()));
        usart
            .ucsr0b()
            .write(|w| w.txen0().set_bit().rxen0().set_bit().rxcie0().set_bit());
        Serial { _usart: usart }
    }

    /// Changes the baud rate once everything queued has left the wire.
    pub fn set_baud(&mut self, baud: Baud) {
        self.flush();
        // SAFETY: reading and clearing TXC0 and writing UBRR0 of the port this
        // driver owns; the transmit interrupt is idle (the buffer is empty).
        let usart = unsafe { &*USART0::ptr() };
        while usart.ucsr0a().read().udre0().bit_is_clear() {}
        // Writing 1 clears TXC0; the error flags must be written as 0.
        usart
            .ucsr0a()
            .write(|w| w.u2x0().set_bit().txc0().set_bit());
        usart.udr0().write(|w| w.set(0)); // a zero byte: also a frame delimiter
        while usart.ucsr0a().read().txc0().bit_is_clear() {}
        usart.ubrr0().write(|w| w.set(baud.ubrr()));
    }

    /// Queues as much of `bytes` as fits; returns how many were queued.
    pub fn try_write(&mut self, bytes: &[u8]) -> usize {
        let queued = TX.push_slice(bytes);
        if queued > 0 {
            start_transmitting();
        }
        queued
    }

    /// Free space in the transmit buffer, bytes.
    pub fn free_space(&self) -> usize {
        TX.free()
    }

    /// Queues all of `bytes`, waiting for room when the buffer is full. For
    /// start-up text and replies to keys, never in the sampling path.
    pub fn write_blocking(&mut self, mut bytes: &[u8]) {
        while !bytes.is_empty() {
            let queued = self.try_write(bytes);
            bytes = &bytes[queued..];
        }
    }

    /// Waits until everything queued has been handed to the hardware.
    pub fn flush(&mut self) {
        while !TX.is_empty() {}
    }

    /// The next received byte, if any.
    pub fn read_byte(&mut self) -> Option<u8> {
        RX.pop()
    }
}

/// Lets the data-register-empty interrupt drain the buffer.
fn start_transmitting() {
    // SAFETY: setting UDRIE0 only; the ISR clears it when the buffer is empty.
    let usart = unsafe { &*USART0::ptr() };
    interrupt::free(|_| usart.ucsr0b().modify(|_, w| w.udrie0().set_bit()));
}

impl ufmt::uWrite for Serial {
    type Error = core::convert::Infallible;
    fn write_str(&mut self, s: &str) -> Result<(), Self::Error> {
        self.write_blocking(s.as_bytes());
        Ok(())
    }
}

impl embedded_io::ErrorType for Serial {
    type Error = core::convert::Infallible;
}

impl embedded_io::Write for Serial {
    /// Queues what fits without waiting, at least one byte (waiting for room
    /// for that one if the buffer is full).
    fn write(&mut self, bytes: &[u8]) -> Result<usize, Self::Error> {
        if bytes.is_empty() {
            return Ok(0);
        }
        loop {
            let queued = self.try_write(bytes);
            if queued > 0 {
                return Ok(queued);
            }
        }
    }
    fn flush(&mut self) -> Result<(), Self::Error> {
        Serial::flush(self);
        Ok(())
    }
}

impl embedded_io::Read for Serial {
    /// Returns the bytes received so far (at least one, waiting for it).
    fn read(&mut self, buffer: &mut [u8]) -> Result<usize, Self::Error> {
        if buffer.is_empty() {
            return Ok(0);
        }
        loop {
            let count = buffer
                .iter_mut()
                .map_while(|slot| RX.pop().map(|b| *slot = b))
                .count();
            if count > 0 {
                return Ok(count);
            }
        }
    }
}

/// Sends the next queued byte, or stops the interrupt when none is left:
/// the binary's `USART_UDRE` interrupt calls it ([`serial_interrupts!`]).
pub fn on_data_register_empty() {
    // SAFETY: the ISR owns UDR0 and UDRIE0 while it runs.
    let usart = unsafe { &*USART0::ptr() };
    match TX.pop() {
        Some(byte) => {
            usart.udr0().write(|w| w.set(byte));
        }
        None => {
            usart.ucsr0b().modify(|_, w| w.udrie0().clear_bit());
        }
    }
}

/// Queues the received byte: the binary's `USART_RX` interrupt calls it
/// ([`serial_interrupts!`]).
pub fn on_receive() {
    // SAFETY: reading UDR0 is the ISR's job; it clears the interrupt.
    let usart = unsafe { &*USART0::ptr() };
    let byte = usart.udr0().read().bits();
    // A full ring drops the key: the user can press it again.
    let _ = RX.push(byte);
}

/// Wires USART0's two interrupts to [`Serial`]: a binary that uses the
/// serial port invokes it once, at its top level.
#[macro_export]
macro_rules! serial_interrupts {
    () => {
        #[avr_device::interrupt(atmega328p)]
        fn USART_UDRE() {
            $crate::drivers::usart::on_data_register_empty();
        }

        #[avr_device::interrupt(atmega328p)]
        fn USART_RX() {
            $crate::drivers::usart::on_receive();
        }
    };
}
