//! Fixed-point arithmetic for the 8-bit core, every piece integer-only and
//! platform-independent, so that the same inputs give the same bits on x86
//! and on the AVR:
//!
//! - [`product`]: 16 × 16 → 32-bit products, and the top of 32 × 16-bit
//!   ones, hand-written in AVR assembly; rounding shifts and the rounding
//!   that carries its error to the next sample.
//! - [`gain`]: constant factors as a 16-bit mantissa and a shift, derived
//!   once from ratios of whole numbers.
//! - [`root`]: square roots and inverse square roots without a division.
//! - [`angle`]: angles as binary fractions of a turn; atan2, millidegrees.
//! - `bytes`: the pipeline's constants as bytes, for a chip that does not
//!   derive them itself.
//! - `asm` (AVR only): the instruction sequences the assembly kernels of
//!   the algorithms are built from.
//!
//! The formats the pipeline keeps its quantities in are listed with the
//! quantities, in [`crate::numeric`], [`crate::attitude`],
//! [`crate::translation`] and [`crate::estimators::kalman`].

pub mod angle;
#[cfg(target_arch = "avr")]
pub(crate) mod asm;
pub(crate) mod bytes;
pub mod gain;
pub mod product;
pub mod root;
