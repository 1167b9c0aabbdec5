//! The numeric type every algorithm is written against.
//!
//! Each stage of this crate is generic over [`Scalar`], so that one copy of
//! each algorithm serves both `f32` (the host and FPU-equipped MCUs) and the
//! fixed-point [`I12F20`](crate::fixed::I12F20) that the ATmega328P runs (it
//! has no FPU). The trait asks only for what the algorithms need: field
//! arithmetic, comparisons, `sqrt` and `atan2`.
//!
//! A fixed-point format trades range for resolution, and one format cannot
//! hold both ±2000 °/s and a per-sample rotation of 10⁻⁷ rad. So every
//! `Scalar` names a companion [`Scalar::Fine`] type for quantities bounded by
//! a few units that need fine steps: quaternion components, unit vectors,
//! radians. The algorithms keep physical quantities in `S` and those in
//! `S::Fine`, and cross between them only through the conversions and mixed
//! products of this trait ([`Scalar::to_fine`], [`Scalar::mul_fine`],
//! [`Scalar::mul_into_fine`], …). For `f32`, `Fine` is `f32` itself and every
//! one of those operations is the plain one, so the f32 results are those of
//! the textbook formulas. The formats are listed in [`crate::fixed`].
//!
//! Literals enter through [`Scalar::constant`], which is expanded in place so
//! that it folds to a constant at compile time; configuration values through
//! [`Scalar::from_f32`], which in fixed point is a call.

use core::fmt::Debug;
use core::ops::{Add, AddAssign, Div, Mul, Neg, Sub, SubAssign};

/// A real-number approximation the fusion algorithms can run on.
///
/// Arithmetic never panics: implementations either follow IEEE-754 (`f32`) or
/// saturate (fixed point). Every algorithm in the crate keeps its inputs finite
/// and bounded, so `f32` never produces NaN or infinity here.
pub trait Scalar:
    Copy
    + Debug
    + Default
    + PartialEq
    + PartialOrd
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
{
    /// The companion type for bounded quantities that need fine resolution
    /// (quaternion components, unit vectors, radians); see the module docs.
    type Fine: Scalar;

    /// Additive identity.
    const ZERO: Self;
    /// Multiplicative identity.
    const ONE: Self;

    /// Converts an `f32` known only at run time (a configuration value).
    /// Non-finite input maps to zero.
    fn from_f32(value: f32) -> Self;
    /// Converts an `f32` literal. The same value as [`from_f32`](Self::from_f32),
    /// but expanded in place, so that in fixed point the conversion folds into
    /// a constant instead of being a call (use it for literals only).
    #[inline(always)]
    fn constant(value: f32) -> Self {
        Self::from_f32(value)
    }
    /// Converts to `f32` (for display and tests).
    fn to_f32(self) -> f32;
    /// Converts a whole number (saturating where it is out of range).
    fn from_i32(value: i32) -> Self;
    /// A duration in microseconds, converted to seconds.
    fn from_micros(us: u32) -> Self;
    /// Whether the value is not a number (never, for fixed point).
    fn is_nan(self) -> bool;
    /// Square root; zero for negative input.
    fn sqrt(self) -> Self;
    /// Four-quadrant arctangent of `self / x` in radians, in [-π, π]; zero when
    /// both are zero.
    fn atan2(self, x: Self) -> Self;

    /// This value in the fine format (saturating outside its range).
    fn to_fine(self) -> Self::Fine;
    /// A fine value in this format (rounded to this format's resolution).
    fn from_fine(fine: Self::Fine) -> Self;
    /// `self · factor`, a physical quantity scaled by a fine one.
    fn mul_fine(self, factor: Self::Fine) -> Self;
    /// `self · factor` as a fine value: a rate times a small coefficient
    /// giving a per-sample increment, kept at the fine resolution.
    fn mul_into_fine(self, factor: Self::Fine) -> Self::Fine;
    /// `numerator / denominator` for whole numbers that may themselves be out
    /// of range, such as a raw reading of ±32768 LSB over a sensitivity of
    /// 16384 LSB per g.
    fn from_ratio(numerator: i32, denominator: i32) -> Self;
    /// `self / divisor` for a whole divisor that may itself be out of range,
    /// such as a sample count.
    fn div_int(self, divisor: i32) -> Self;

    /// Absolute value.
    #[inline]
    fn abs(self) -> Self {
        if self < Self::ZERO {
            -self
        } else {
            self
        }
    }
    /// The smaller of two values.
    #[inline]
    fn min(self, other: Self) -> Self {
        if other < self {
            other
        } else {
            self
        }
    }
    /// The larger of two values.
    #[inline]
    fn max(self, other: Self) -> Self {
        if other > self {
            other
        } else {
            self
        }
    }
    /// `self` limited to `[low, high]`.
    #[inline]
    fn clamp_to(self, low: Self, high: Self) -> Self {
        self.max(low).min(high)
    }
    /// Half of the value.
    #[inline]
    fn half(self) -> Self {
        self * Self::constant(0.5)
    }
}

impl Scalar for f32 {
    type Fine = f32;

    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;

    #[inline(always)]
    fn from_f32(value: f32) -> Self {
        if value.is_finite() {
            value
        } else {
            0.0
        }
    }
    #[inline(always)]
    fn to_f32(self) -> f32 {
        self
    }
    #[inline(always)]
    fn from_i32(value: i32) -> Self {
        value as f32
    }
    #[inline(always)]
    fn from_micros(us: u32) -> Self {
        us as f32 * 1e-6
    }
    #[inline(always)]
    fn is_nan(self) -> bool {
        f32::is_nan(self)
    }
    #[inline]
    fn sqrt(self) -> Self {
        if self > 0.0 {
            libm::sqrtf(self)
        } else {
            0.0
        }
    }
    #[inline]
    fn atan2(self, x: Self) -> Self {
        if self == 0.0 && x == 0.0 {
            0.0
        } else {
            libm::atan2f(self, x)
        }
    }
    #[inline(always)]
    fn to_fine(self) -> f32 {
        self
    }
    #[inline(always)]
    fn from_fine(fine: f32) -> Self {
        fine
    }
    #[inline(always)]
    fn mul_fine(self, factor: f32) -> Self {
        self * factor
    }
    #[inline(always)]
    fn mul_into_fine(self, factor: f32) -> f32 {
        self * factor
    }
    #[inline(always)]
    fn from_ratio(numerator: i32, denominator: i32) -> Self {
        numerator as f32 / denominator as f32
    }
    #[inline(always)]
    fn div_int(self, divisor: i32) -> Self {
        self / divisor as f32
    }
}

/// π as a [`Scalar`].
#[inline(always)]
pub fn pi<S: Scalar>() -> S {
    S::constant(core::f32::consts::PI)
}

/// Multiply degrees by this to get radians.
#[inline(always)]
pub fn deg_to_rad<S: Scalar>() -> S {
    S::constant(core::f32::consts::PI / 180.0)
}

/// Multiply radians by this to get degrees.
#[inline(always)]
pub fn rad_to_deg<S: Scalar>() -> S {
    S::constant(180.0 / core::f32::consts::PI)
}

/// A fine angle in radians (such as an `atan2` of fine values) in degrees,
/// at the full resolution of both formats.
#[inline]
pub fn degrees_from_fine_radians<S: Scalar>(angle_rad: S::Fine) -> S {
    rad_to_deg::<S>().mul_fine(angle_rad)
}

/// Wraps an angle in degrees into (-180, 180].
pub fn wrap_degrees<S: Scalar>(angle_deg: S) -> S {
    let full = S::constant(360.0);
    let half = S::constant(180.0);
    let mut wrapped = angle_deg;
    // Inputs are bounded by the callers (a few turns at most), so a few
    // iterations suffice; the bound keeps this total for any input.
    for _ in 0..8 {
        if wrapped > half {
            wrapped -= full;
        } else if wrapped <= -half {
            wrapped += full;
        } else {
            break;
        }
    }
    wrapped.clamp_to(-half, half)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn f32_sqrt_and_atan2_are_total() {
        assert_eq!(Scalar::sqrt(-4.0f32), 0.0);
        assert_eq!(Scalar::sqrt(9.0f32), 3.0);
        assert_eq!(Scalar::atan2(0.0f32, 0.0), 0.0);
        assert!((Scalar::atan2(1.0f32, -1.0) - 3.0 * core::f32::consts::FRAC_PI_4).abs() < 1e-6);
        assert_eq!(<f32 as Scalar>::from_f32(f32::NAN), 0.0);
    }

    #[test]
    fn wrap_degrees_maps_into_half_open_range() {
        assert_eq!(wrap_degrees(190.0f32), -170.0);
        assert_eq!(wrap_degrees(-180.0f32), 180.0);
        assert_eq!(wrap_degrees(540.0f32), 180.0);
        assert_eq!(wrap_degrees(12.5f32), 12.5);
    }
}
