//! Text kept in flash. The AVR copies every `&str` constant into its 2 KB of
//! RAM at start-up; [`flash!`](crate::flash) leaves a literal in program
//! memory and prints it from there, 16 bytes at a time.

use avr_progmem::wrapper::ProgMem;
use ufmt::{uDisplay, uWrite, Formatter};

/// An ASCII string in program memory.
#[derive(Clone, Copy)]
pub struct FlashText {
    address: *const u8,
    len: usize,
}

impl FlashText {
    /// The string stored in `bytes` (made by [`flash!`](crate::flash)).
    pub fn new<const N: usize>(bytes: &'static ProgMem<[u8; N]>) -> Self {
        Self {
            address: bytes.as_ptr().cast::<u8>(),
            len: N,
        }
    }
}

impl FlashText {
    /// Hands the text to `write` in pieces of at most 16 bytes, copied out
    /// of program memory, every byte ASCII (others become `?`).
    pub fn for_each_chunk(&self, mut write: impl FnMut(&[u8])) {
        let mut chunk = [0u8; 16];
        let mut offset = 0;
        while offset < self.len {
            let count = (self.len - offset).min(chunk.len());
            for (i, slot) in chunk[..count].iter_mut().enumerate() {
                // SAFETY: `address..address + len` is the progmem array this
                // value was made from.
                let byte = unsafe { avr_progmem::raw::read_byte(self.address.add(offset + i)) };
                *slot = if byte.is_ascii() { byte } else { b'?' };
            }
            write(&chunk[..count]);
            offset += count;
        }
    }
}

impl uDisplay for FlashText {
    fn fmt<W: uWrite + ?Sized>(&self, f: &mut Formatter<'_, W>) -> Result<(), W::Error> {
        let mut result = Ok(());
        self.for_each_chunk(|chunk| {
            if result.is_ok() {
                // SAFETY: every byte is ASCII, so the chunk is valid UTF-8.
                result = f.write_str(unsafe { core::str::from_utf8_unchecked(chunk) });
            }
        });
        result
    }
}

/// A string literal in flash, as a [`FlashText`].
#[macro_export]
macro_rules! flash {
    ($text:expr) => {{
        avr_progmem::progmem! {
            static progmem string TEXT = $text;
        }
        $crate::drivers::flash_text::FlashText::new(TEXT.as_bytes())
    }};
}
