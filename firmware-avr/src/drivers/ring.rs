//! A single-producer, single-consumer byte ring shared between the main loop
//! and one interrupt handler, without critical sections: the producer only
//! moves `head`, the consumer only `tail`, and a one-byte index is read and
//! written in one instruction on the AVR. This keeps the serial interrupts a
//! few dozen cycles long, which matters at 1 Mbaud, where a byte leaves every
//! 176 cycles.

use core::cell::UnsafeCell;
use core::sync::atomic::{AtomicU8, Ordering};

/// A ring of `N` bytes (a power of two, at most 256) holding up to `N − 1`.
pub struct Ring<const N: usize> {
    data: UnsafeCell<[u8; N]>,
    head: AtomicU8,
    tail: AtomicU8,
}

// SAFETY: the ring is shared by exactly one producer and one consumer (see
// the module docs); each slot is written only while it is outside the
// consumer's view and read only while it is outside the producer's.
unsafe impl<const N: usize> Sync for Ring<N> {}

impl<const N: usize> Default for Ring<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> Ring<N> {
    const MASK: u8 = {
        assert!(N.is_power_of_two() && N <= 256);
        (N - 1) as u8
    };

    /// An empty ring.
    pub const fn new() -> Self {
        Self {
            data: UnsafeCell::new([0; N]),
            head: AtomicU8::new(0),
            tail: AtomicU8::new(0),
        }
    }

    /// Bytes waiting.
    pub fn len(&self) -> usize {
        let head = self.head.load(Ordering::Acquire);
        let tail = self.tail.load(Ordering::Acquire);
        usize::from(head.wrapping_sub(tail) & Self::MASK)
    }

    /// Whether nothing is waiting.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Room left, bytes.
    pub fn free(&self) -> usize {
        N - 1 - self.len()
    }

    /// Producer side: adds `byte`, or returns false when full.
    pub fn push(&self, byte: u8) -> bool {
        self.push_slice(&[byte]) == 1
    }

    /// Producer side: adds as much of `bytes` as fits, publishing them at
    /// once; returns how many were added.
    pub fn push_slice(&self, bytes: &[u8]) -> usize {
        let mut head = self.head.load(Ordering::Relaxed);
        let count = bytes.len().min(self.free());
        // Index loop: at opt-level "z" an iterator would cost a call a byte.
        let mut i = 0;
        while i < count {
            // SAFETY: the `count` slots from `head` on are free, so outside
            // the consumer's view until `head` moves past them below.
            unsafe { (*self.data.get())[usize::from(head)] = bytes[i] };
            head = head.wrapping_add(1) & Self::MASK;
            i += 1;
        }
        self.head.store(head, Ordering::Release);
        count
    }

    /// Consumer side: fills `out` with the oldest bytes if that many are
    /// waiting, else takes nothing and returns false.
    pub fn pop_into(&self, out: &mut [u8]) -> bool {
        if self.len() < out.len() {
            return false;
        }
        let mut tail = self.tail.load(Ordering::Relaxed);
        let mut i = 0;
        while i < out.len() {
            // SAFETY: these slots were published by the producer's `head`
            // store and stay untouched until `tail` moves past them below.
            out[i] = unsafe { (*self.data.get())[usize::from(tail)] };
            tail = tail.wrapping_add(1) & Self::MASK;
            i += 1;
        }
        self.tail.store(tail, Ordering::Release);
        true
    }

    /// Consumer side: takes the oldest byte.
    pub fn pop(&self) -> Option<u8> {
        let tail = self.tail.load(Ordering::Relaxed);
        if tail == self.head.load(Ordering::Acquire) {
            return None;
        }
        // SAFETY: slot `tail` was published by the producer's `head` store
        // and stays untouched until `tail` moves past it below.
        let byte = unsafe { (*self.data.get())[usize::from(tail)] };
        self.tail
            .store(tail.wrapping_add(1) & Self::MASK, Ordering::Release);
        Some(byte)
    }
}
