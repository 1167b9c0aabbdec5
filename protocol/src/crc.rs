//! CRC-32 (IEEE 802.3, reflected, as zlib and PNG use it), computed a nibble
//! at a time from a 16-entry table on the host, and bit by bit in AVR
//! assembly on the chip: about 75 cycles a byte there, measured over a
//! 26-byte packet, against 122 for LLVM's code of the table. The host
//! checks every frame the firmware sends (`host-tool --test firmware`).

/// The reflected polynomial 0x04C11DB7.
const POLYNOMIAL: u32 = 0xEDB8_8320;

#[cfg(not(target_arch = "avr"))]
const fn nibble_table() -> [u32; 16] {
    let mut table = [0u32; 16];
    let mut i = 0;
    while i < 16 {
        let mut crc = i as u32;
        let mut bit = 0;
        while bit < 4 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ POLYNOMIAL
            } else {
                crc >> 1
            };
            bit += 1;
        }
        table[i] = crc;
        i += 1;
    }
    table
}

#[cfg(not(target_arch = "avr"))]
const TABLE: [u32; 16] = nibble_table();

/// A CRC-32 being computed.
#[derive(Clone, Copy, Debug)]
pub struct Crc32(u32);

impl Default for Crc32 {
    fn default() -> Self {
        Self::new()
    }
}

impl Crc32 {
    /// Nothing fed yet.
    pub const fn new() -> Self {
        Self(!0)
    }

    /// Feeds `bytes`.
    #[cfg(not(target_arch = "avr"))]
    pub fn feed(&mut self, bytes: &[u8]) {
        for &byte in bytes {
            let mut crc = self.0 ^ u32::from(byte);
            crc = (crc >> 4) ^ TABLE[(crc & 0xF) as usize];
            crc = (crc >> 4) ^ TABLE[(crc & 0xF) as usize];
            self.0 = crc;
        }
    }

    /// Feeds `bytes`: per byte, eight unrolled steps of shift right and,
    /// when a one falls out, XOR with the polynomial, the CRC in registers
    /// throughout.
    #[cfg(target_arch = "avr")]
    #[allow(unsafe_code)]
    pub fn feed(&mut self, bytes: &[u8]) {
        let [mut c0, mut c1, mut c2, mut c3] = self.0.to_le_bytes();
        let [p0, p1, p2, p3] = POLYNOMIAL.to_le_bytes();
        macro_rules! step {
            () => {
                "lsr {c3}\nror {c2}\nror {c1}\nror {c0}\nbrcc 1f\neor {c0}, {p0}\neor {c1}, {p1}\neor {c2}, {p2}\neor {c3}, {p3}\n1:\n"
            };
        }
        for chunk in bytes.chunks(255) {
            // SAFETY: reads `chunk.len()` (1 to 255) bytes from its start,
            // otherwise register-only arithmetic and branches to local labels.
            unsafe {
                core::arch::asm!(
                    "2:",
                    "ld {byte}, {at}+",
                    "eor {c0}, {byte}",
                    step!(), step!(), step!(), step!(), step!(), step!(), step!(), step!(),
                    "dec {count}",
                    "breq 3f",
                    "rjmp 2b", // beyond a branch's reach
                    "3:",
                    c0 = inout(reg) c0, c1 = inout(reg) c1, c2 = inout(reg) c2, c3 = inout(reg) c3,
                    p0 = in(reg) p0, p1 = in(reg) p1, p2 = in(reg) p2, p3 = in(reg) p3,
                    byte = out(reg) _,
                    at = inout(reg_ptr) chunk.as_ptr() => _,
                    count = inout(reg) chunk.len() as u8 => _,
                    options(readonly, nostack),
                );
            }
        }
        self.0 = u32::from_le_bytes([c0, c1, c2, c3]);
    }

    /// The CRC of everything fed.
    pub fn finish(self) -> u32 {
        !self.0
    }
}

/// CRC-32 of `bytes` (`crc32(b"123456789") == 0xCBF43926`).
pub fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = Crc32::new();
    crc.feed(bytes);
    crc.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn check_value() {
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
        assert_eq!(crc32(b""), 0);
    }
}
