//! The fixed-point pipeline's constants as bytes, little-endian, field
//! after field (see [`Constants::to_bytes`](crate::pipeline::Constants::to_bytes)):
//! derived on a host, they can reach the 8-bit chip as integers, so that
//! the chip need not run the derivation (its divisions and loops are a
//! tenth of the pipeline's code). The reader is a `const fn`, so that a
//! firmware can turn bytes computed at build time into constants at
//! compile time.

/// Writes values one after the other (on the host).
pub(crate) struct ByteWriter<'a> {
    bytes: &'a mut [u8],
    at: usize,
}

impl<'a> ByteWriter<'a> {
    /// A writer at the start of `bytes`.
    pub(crate) fn new(bytes: &'a mut [u8]) -> Self {
        Self { bytes, at: 0 }
    }

    /// Bytes written so far.
    pub(crate) fn position(&self) -> usize {
        self.at
    }

    fn put(&mut self, value: &[u8]) {
        self.bytes[self.at..self.at + value.len()].copy_from_slice(value);
        self.at += value.len();
    }

    pub(crate) fn u8(&mut self, value: u8) {
        self.put(&[value]);
    }

    pub(crate) fn i8(&mut self, value: i8) {
        self.put(&value.to_le_bytes());
    }

    pub(crate) fn u16(&mut self, value: u16) {
        self.put(&value.to_le_bytes());
    }

    pub(crate) fn i16(&mut self, value: i16) {
        self.put(&value.to_le_bytes());
    }

    pub(crate) fn u32(&mut self, value: u32) {
        self.put(&value.to_le_bytes());
    }

    pub(crate) fn i32(&mut self, value: i32) {
        self.put(&value.to_le_bytes());
    }
}

/// Reads values in the order [`ByteWriter`] wrote them. Out of line: on
/// the chip each field is then a call and a store.
pub(crate) struct ByteReader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> ByteReader<'a> {
    /// A reader at the start of `bytes`.
    pub(crate) const fn new(bytes: &'a [u8]) -> Self {
        Self { bytes, at: 0 }
    }

    /// Bytes read so far.
    #[cfg(test)]
    pub(crate) const fn position(&self) -> usize {
        self.at
    }

    #[cfg_attr(target_arch = "avr", inline(never))]
    pub(crate) const fn u8(&mut self) -> u8 {
        let value = self.bytes[self.at];
        self.at += 1;
        value
    }

    pub(crate) const fn i8(&mut self) -> i8 {
        self.u8() as i8
    }

    #[cfg_attr(target_arch = "avr", inline(never))]
    pub(crate) const fn u16(&mut self) -> u16 {
        let low = self.u8();
        u16::from_le_bytes([low, self.u8()])
    }

    pub(crate) const fn i16(&mut self) -> i16 {
        self.u16() as i16
    }

    #[cfg_attr(target_arch = "avr", inline(never))]
    pub(crate) const fn u32(&mut self) -> u32 {
        let low = self.u16();
        low as u32 | (self.u16() as u32) << 16
    }

    pub(crate) const fn i32(&mut self) -> i32 {
        self.u32() as i32
    }
}
