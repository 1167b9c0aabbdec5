//! Constant factors derived once from a ratio of whole numbers when the
//! configuration changes: [`Factor`], a 16-bit mantissa and a shift either
//! way (16 significant bits whatever the factor's size), and [`Gain`], a factor
//! below one whose shift is whole bytes, so that applying it each sample
//! takes a 16-bit product and byte moves, no bit-by-bit shifting (at least
//! nine significant bits, where a gain needs a few).

use super::bytes::{ByteReader, ByteWriter};
use super::product::{mul_hi, mul_su};

/// The factor `mantissa / 2^shift`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Factor {
    /// In [2¹⁵, 2¹⁶), or zero for a zero factor.
    pub mantissa: u16,
    /// In [−32, 63]: negative for factors of 2¹⁶ and more.
    pub shift: i8,
}

impl Factor {
    /// Zero.
    pub const ZERO: Self = Self {
        mantissa: 0,
        shift: 0,
    };

    /// `numerator / denominator`, rounded to 16 significant bits, by long
    /// division in 32-bit words (one 32-bit division and at most 64 steps,
    /// at configuration time only). Zero for a zero numerator or
    /// denominator and for factors below 2⁻⁴⁸.
    pub fn ratio(numerator: u32, denominator: u32) -> Self {
        if numerator == 0 || denominator == 0 {
            return Self::ZERO;
        }
        let (mut quotient, mut remainder) = (numerator / denominator, numerator % denominator);
        let mut shift = 0i8;
        // A quotient beyond 16 bits: its own low bits are the rounding.
        let mut dropped_half = false;
        let mut dropped_rest = remainder != 0;
        while quotient > u32::from(u16::MAX) {
            dropped_rest |= dropped_half;
            dropped_half = quotient & 1 != 0;
            quotient >>= 1;
            shift -= 1;
        }
        if shift < 0 {
            let _ = dropped_rest;
            quotient += u32::from(dropped_half);
            if quotient > u32::from(u16::MAX) {
                quotient >>= 1;
                shift -= 1;
            }
            return Self {
                mantissa: quotient as u16,
                shift,
            };
        }
        // The next bit of the quotient, from the remainder, in 32-bit words:
        // 2r ≥ d is r ≥ d − r.
        let next_bit = |remainder: &mut u32| {
            if *remainder >= denominator - *remainder {
                *remainder -= denominator - *remainder;
                1
            } else {
                *remainder <<= 1;
                0
            }
        };
        while quotient < 1 << 15 {
            if shift == 63 {
                return Self::ZERO;
            }
            quotient = (quotient << 1) | next_bit(&mut remainder);
            shift += 1;
        }
        quotient += next_bit(&mut remainder);
        if quotient > u32::from(u16::MAX) {
            quotient >>= 1;
            shift -= 1;
        }
        Self {
            mantissa: quotient as u16,
            shift,
        }
    }

    pub(crate) fn write_to(&self, w: &mut ByteWriter) {
        w.u16(self.mantissa);
        w.i8(self.shift);
    }

    pub(crate) const fn read_from(r: &mut ByteReader) -> Self {
        Self {
            mantissa: r.u16(),
            shift: r.i8(),
        }
    }

    /// `self · other`, rounded to 16 significant bits.
    pub fn times(self, other: Factor) -> Self {
        let product = u32::from(self.mantissa) * u32::from(other.mantissa);
        if product == 0 {
            return Self::ZERO;
        }
        // The product is in [2³⁰, 2³²): keep its top 16 bits, rounded.
        let (mut mantissa, mut shift) = (product, i16::from(self.shift) + i16::from(other.shift));
        let mut dropped = 0;
        while mantissa > u32::from(u16::MAX) {
            dropped = mantissa & 1;
            mantissa >>= 1;
            shift -= 1;
        }
        mantissa += dropped;
        if mantissa > u32::from(u16::MAX) {
            mantissa >>= 1;
            shift -= 1;
        }
        if shift > 63 {
            return Self::ZERO;
        }
        Self {
            mantissa: mantissa as u16,
            shift: shift.max(-32) as i8,
        }
    }
}

/// A factor below one, `mantissa / 2^(16 + 8·bytes)` (see the module docs).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Gain {
    /// In [2⁸, 2¹⁶), or zero for a zero gain.
    pub mantissa: u16,
    /// Whole bytes of shift beyond the product's 16 bits, 0 to 3.
    pub bytes: u8,
}

impl Gain {
    /// `numerator / denominator`, at most one (a larger ratio is taken as
    /// one, all but 2⁻¹⁶).
    pub fn ratio(numerator: u32, denominator: u32) -> Self {
        Self::of_factor(Factor::ratio(numerator, denominator))
    }

    /// `factor`, at most one (as [`ratio`](Self::ratio) takes it).
    pub fn of_factor(factor: Factor) -> Self {
        if factor.mantissa == 0 || factor.shift >= 16 + 8 * 3 + 16 {
            return Self::default();
        }
        if factor.shift < 16 {
            return Self {
                mantissa: u16::MAX,
                bytes: 0,
            };
        }
        // Drop the bits of the shift below a whole byte from the mantissa.
        let extra = factor.shift.unsigned_abs() - 16;
        let (bytes, bits) = ((extra / 8).min(3), extra - 8 * (extra / 8).min(3));
        let mantissa = (u32::from(factor.mantissa) + ((1 << bits) >> 1)) >> bits;
        Self {
            mantissa: mantissa.min(u32::from(u16::MAX)) as u16,
            bytes,
        }
    }

    pub(crate) fn write_to(&self, w: &mut ByteWriter) {
        w.u16(self.mantissa);
        w.u8(self.bytes);
    }

    pub(crate) const fn read_from(r: &mut ByteReader) -> Self {
        Self {
            mantissa: r.u16(),
            bytes: r.u8(),
        }
    }

    /// 2⁻ᵏ, for k up to 40.
    pub fn half_power(k: u8) -> Self {
        let k = k.min(40);
        let (bytes, bits) = (k / 8, k % 8);
        if bytes == 0 {
            Self {
                mantissa: (1u32 << (16 - bits)).min(u32::from(u16::MAX)) as u16,
                bytes: 0,
            }
        } else {
            Self {
                mantissa: 1 << (16 - bits - 8 * u8::from(bits == 0)),
                bytes: bytes - u8::from(bits == 0),
            }
        }
    }

    /// `value · gain`, rounded.
    #[cfg_attr(target_arch = "avr", inline(never))]
    pub fn of(self, value: i32) -> i32 {
        shift_bytes(mul_hi(value, self.mantissa), self.bytes)
    }

    /// A 2⁻¹⁴ tilt times the gain in 2⁻³⁰: `tilt · mantissa / 2^(8·bytes)`.
    #[cfg_attr(target_arch = "avr", inline(never))]
    pub fn of_tilt(self, tilt: i16) -> i32 {
        shift_bytes(mul_su(tilt, self.mantissa), self.bytes)
    }
}

/// `value / 2^(8·bytes)`, rounded half up: whole-byte shifts only.
#[inline(always)]
fn shift_bytes(value: i32, bytes: u8) -> i32 {
    match bytes {
        0 => value,
        1 => value.wrapping_add(1 << 7) >> 8,
        2 => value.wrapping_add(1 << 15) >> 16,
        _ => value.wrapping_add(1 << 23) >> 24,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    impl Factor {
        fn to_f64(self) -> f64 {
            f64::from(self.mantissa) * 2f64.powi(-i32::from(self.shift))
        }
    }

    impl Gain {
        fn to_f64(self) -> f64 {
            f64::from(self.mantissa)
                / f64::from(1u32 << 16)
                / f64::from(1u32 << (8 * u32::from(self.bytes)))
        }
    }

    #[test]
    fn ratios_keep_sixteen_significant_bits() {
        for (n, d) in [
            (1u32, 200u32),
            (5_000, 1_000_000),
            (9_600, 1),
            (1, 3),
            (7, 7),
            (1, 1 << 30),
            (u32::MAX, 70_000),
            (u32::MAX, 3),
            (384_000_000, 1),
        ] {
            let f = Factor::ratio(n, d);
            let exact = f64::from(n) / f64::from(d);
            assert!((f.to_f64() / exact - 1.0).abs() < 1.6e-5, "{n}/{d}: {f:?}");
            assert!(f.mantissa >= 1 << 15);
        }
        assert_eq!(Factor::ratio(0, 5), Factor::ZERO);
        assert_eq!(Factor::ratio(5, 0), Factor::ZERO);
        assert_eq!(
            Factor::ratio(1 << 20, 1),
            Factor {
                mantissa: 1 << 15,
                shift: -5
            }
        );
        let gain = Gain::ratio(1, 200);
        assert!((gain.to_f64() * 200.0 - 1.0).abs() < 2e-3, "{gain:?}");
        assert!((gain.of(200 << 16) - (1 << 16)).abs() < 100);
        assert_eq!(Gain::ratio(3, 2).mantissa, u16::MAX);
        for k in [0u8, 1, 7, 8, 9, 15, 16, 23, 24, 31] {
            assert_eq!(
                Gain::half_power(k).to_f64(),
                0.5f64.powi(i32::from(k)).min(65535.0 / 65536.0),
                "{k}"
            );
        }
        let product = Factor::ratio(1000, 3).times(Factor::ratio(1, 7_000_000));
        assert!(
            (product.to_f64() / (1000.0 / 3.0 / 7e6) - 1.0).abs() < 3e-5,
            "{product:?}"
        );
    }
}
