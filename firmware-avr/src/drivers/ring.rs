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
        let head = self.head.load(Ordering::Relaxed);
        let next = head.wrapping_add(1) & Self::MASK;
        if next == self.tail.load(Ordering::Acquire) {
            return false;
        }
        // SAFETY: slot `head` is outside the consumer's view until `head`
        // moves past it below.
        unsafe { (*self.data.get())[usize::from(head)] = byte };
        self.head.store(next, Ordering::Release);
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
