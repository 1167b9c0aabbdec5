//! Fixed-point numbers for MCUs without an FPU: the `Scalar` the firmware runs.
//!
//! [`Fixed<FRAC>`] is a 32-bit two's-complement integer counting units of
//! 2^−FRAC. Two formats cover every quantity of the pipeline (see
//! [`crate::scalar`] for how the algorithms use them):
//!
//! | format | range | resolution | holds |
//! |---|---|---|---|
//! | [`I12F20`] | ±2048 | 9.5·10⁻⁷ | angles (°), rates (°/s, the sensor's largest range is ±2000), accelerations (g, m/s²), velocity (m/s), displacement (m), timers (s), filter constants, Kalman covariances (scaled, see [`crate::kalman`]) |
//! | [`I3F29`] | ±4 | 1.9·10⁻⁹ | quaternion components, unit vectors, angles in radians (±π), per-sample rotation increments, the sample interval Δt (s; in the coarse format 1 ms would be 0.04 % off) |
//!
//! The fine format exists because a gyroscope's contribution per sample is
//! tiny: 0.01 °/s at 1 kHz turns the orientation by 1.7·10⁻⁷ rad per sample,
//! a fifth of one [`I12F20`] step but 90 steps of [`I3F29`]. Accumulated in
//! the coarse format such increments would round away; in the fine one the
//! rounding is 10⁻⁹ rad per sample, 0.004° over an hour at 1 kHz.
//!
//! Arithmetic saturates, it never wraps: a result beyond the range becomes the
//! largest value of its sign. Where that can happen in the pipeline:
//! - rates beyond ±2048 °/s (the second-order filter's corrected rate during a
//!   violent spin; the raw sensor tops out at ±2000 °/s);
//! - displacement beyond ±2048 m and velocity beyond ±2048 m/s (a device moved
//!   that far from its start without a reset: the reading pins at the limit);
//! - the Kalman filter's bias covariance on an axis gravity never observes
//!   (it pins at 4 (°/s)², see [`crate::kalman`]);
//! - squared norms of large vectors that are only compared with a threshold
//!   (the noise gates, the second-order filter's anti-windup), where a
//!   saturated square still compares right;
//! - sums of squared deviations while calibrating a device that moves (the
//!   calibration is then rejected anyway).
//!
//! Multiplication and division round to nearest (half away from zero for
//! division, half up for multiplication); division by zero saturates, with
//! 0/0 = 0. All operations are integer-only and platform-independent, so the
//! same inputs give bit-identical results on x86 and on the AVR. Even
//! [`Scalar::from_f32`] decodes the IEEE-754 bits with integer operations, so
//! no soft-float routine is linked into a fixed-point build.
//!
//! Plain integers rather than the `fixed` crate: the pipeline needs products
//! across formats (an `I12F20` rate times an `I3F29` coefficient giving
//! `I3F29`), a defined rounding, and control over which 64-bit operations
//! reach the AVR; a newtype over `i32` gives all three in a page of code.

use crate::scalar::Scalar;
use core::fmt;
use core::ops::{Add, AddAssign, Div, Mul, Neg, Sub, SubAssign};

/// A signed fixed-point number: `raw · 2^−FRAC`, stored in an `i32`.
#[derive(Clone, Copy, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Fixed<const FRAC: u32>(i32);

/// The pipeline's format for physical quantities: ±2048, steps of 2⁻²⁰.
pub type I12F20 = Fixed<20>;
/// The fine format for quaternions, unit vectors and radians: ±4, steps of 2⁻²⁹.
pub type I3F29 = Fixed<29>;

/// Fraction bits of [`I3F29`], the fine format every [`Fixed`] pairs with.
const FINE_FRAC: u32 = 29;

/// π in units of 2⁻²⁹.
const PI_Q29: i64 = 1_686_629_713;

/// atan(2⁻ⁱ) in units of 2⁻²⁹ for i = 0‥15; beyond, atan(2⁻ⁱ) = 2⁻ⁱ to well
/// under one unit.
static ATAN_TABLE_Q29: [i32; 16] = [
    421_657_428,
    248_918_915,
    131_521_918,
    66_762_579,
    33_510_843,
    16_771_758,
    8_387_925,
    4_194_219,
    2_097_141,
    1_048_575,
    524_288,
    262_144,
    131_072,
    65_536,
    32_768,
    16_384,
];

/// Number of CORDIC iterations in [`Fixed::atan2`]: the residual angle after
/// the last one is below 2⁻²⁵ rad (3·10⁻⁸, a fifth of the stated bound).
const CORDIC_ITERATIONS: u32 = 26;

/// The largest error of [`Fixed::atan2`] against the exact value, radians, for
/// any inputs (tested over the whole input range).
pub const ATAN2_MAX_ERROR_RAD: f64 = 1.5e-7;

impl<const FRAC: u32> Fixed<FRAC> {
    /// The largest representable value.
    pub const MAX: Self = Self(i32::MAX);
    /// The most negative representable value.
    pub const MIN: Self = Self(i32::MIN);
    /// One unit in the last place, 2^−FRAC.
    pub const EPSILON: Self = Self(1);

    /// The number whose representation is `raw` (value `raw · 2^−FRAC`).
    pub const fn from_raw(raw: i32) -> Self {
        Self(raw)
    }

    /// The representation: the value in units of 2^−FRAC.
    pub const fn raw(self) -> i32 {
        self.0
    }

    /// The value as an `f64`, exactly (for tests and error bounds).
    pub fn to_f64(self) -> f64 {
        f64::from(self.0) / (1u64 << FRAC) as f64
    }

    /// `value` (in units of 2^−`from`) in units of 2^−FRAC, rounded to
    /// nearest, saturated.
    const fn rescale(value: i64, from: u32) -> Self {
        if from > FRAC {
            let shift = from - FRAC;
            Self::saturate((value + (1 << (shift - 1))) >> shift)
        } else {
            Self::saturate(value << (FRAC - from))
        }
    }

    /// `value` limited to the `i32` range.
    const fn saturate(value: i64) -> Self {
        if value > i32::MAX as i64 {
            Self::MAX
        } else if value < i32::MIN as i64 {
            Self::MIN
        } else {
            Self(value as i32)
        }
    }

    /// Converts an `f32` with integer operations only, rounding to nearest and
    /// saturating; NaN and ±∞ map to zero. `const` and expanded in place, so
    /// constants fold ([`Scalar::constant`]).
    #[inline(always)]
    pub const fn from_f32_bits(value: f32) -> Self {
        Self(f32_to_raw(value, FRAC))
    }
}

/// `value` in units of 2^−`frac`, rounded to nearest and saturated; NaN and
/// ±∞ give zero. Integer operations only.
#[inline(always)]
const fn f32_to_raw(value: f32, frac: u32) -> i32 {
    let Some((negative, mantissa, exponent)) = decode_f32(value) else {
        return 0;
    };
    // value = ±mantissa · 2^exponent with mantissa < 2²⁴, so in units of
    // 2^−frac it is ±mantissa · 2^shift: 32-bit words suffice.
    let shift = exponent + frac as i32;
    let magnitude = if mantissa == 0 {
        0
    } else if shift >= 8 {
        return if negative { i32::MIN } else { i32::MAX };
    } else if shift >= 0 {
        mantissa << shift
    } else if shift < -24 {
        0
    } else {
        let down = (-shift) as u32;
        (mantissa + (1 << (down - 1))) >> down
    };
    if negative {
        -(magnitude as i32)
    } else {
        magnitude as i32
    }
}

/// [`f32_to_raw`] for run-time values: one copy for every format.
#[inline(never)]
fn f32_to_raw_call(value: f32, frac: u32) -> i32 {
    f32_to_raw(value, frac)
}

impl<const FRAC: u32> fmt::Debug for Fixed<FRAC> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} ({}/2^{FRAC})", self.to_f64(), self.0)
    }
}

impl<const FRAC: u32> Add for Fixed<FRAC> {
    type Output = Self;
    /// Saturating. Out of line, like `mul_shift`: inlined, the hundreds of
    /// sums of the pipeline would take 13 KB of AVR flash.
    #[inline(never)]
    fn add(self, rhs: Self) -> Self {
        Self(self.0.saturating_add(rhs.0))
    }
}

impl<const FRAC: u32> Sub for Fixed<FRAC> {
    type Output = Self;
    /// Saturating. Out of line, like `mul_shift`: inlined, the hundreds of
    /// sums of the pipeline would take 13 KB of AVR flash.
    #[inline(never)]
    fn sub(self, rhs: Self) -> Self {
        Self(self.0.saturating_sub(rhs.0))
    }
}

impl<const FRAC: u32> Neg for Fixed<FRAC> {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        Self(self.0.saturating_neg())
    }
}

impl<const FRAC: u32> AddAssign for Fixed<FRAC> {
    #[inline]
    fn add_assign(&mut self, rhs: Self) {
        *self = *self + rhs;
    }
}

impl<const FRAC: u32> SubAssign for Fixed<FRAC> {
    #[inline]
    fn sub_assign(&mut self, rhs: Self) {
        *self = *self - rhs;
    }
}

impl<const FRAC: u32> Mul for Fixed<FRAC> {
    type Output = Self;
    /// The product rounded to nearest (half up), saturated.
    #[inline]
    fn mul(self, rhs: Self) -> Self {
        Self(mul_shift::<FRAC>(self.0, rhs.0))
    }
}

impl<const FRAC: u32> Div for Fixed<FRAC> {
    type Output = Self;
    /// The quotient rounded to nearest (half away from zero), saturated;
    /// x/0 is the largest value of x's sign, 0/0 is 0.
    fn div(self, rhs: Self) -> Self {
        divide(self.0, FRAC, rhs.0)
    }
}

/// `a · b · 2^−SHIFT`, rounded to nearest (half up) and saturated: every
/// product of the pipeline, whatever the formats of its factors. Each of
/// the few hundred products in the pipeline is a call, not a multiply
/// expanded in place (which on the AVR would not fit the flash): on the AVR
/// straight to `avr::mul_shift_20` or `avr::mul_shift_29`, elsewhere to
/// this function, in 32-bit words.
#[cfg_attr(target_arch = "avr", inline(always))]
#[cfg_attr(not(target_arch = "avr"), inline(never))]
fn mul_shift<const SHIFT: u32>(a: i32, b: i32) -> i32 {
    #[cfg(target_arch = "avr")]
    {
        // On the AVR each call goes straight to its hand-written function.
        const {
            assert!(
                SHIFT == 20 || SHIFT == 29,
                "AVR products exist for 2^-20 and 2^-29"
            )
        };
        if SHIFT == 20 {
            avr::mul_shift_20(a, b)
        } else {
            avr::mul_shift_29(a, b)
        }
    }
    #[cfg(not(target_arch = "avr"))]
    {
        let negative = (a < 0) != (b < 0);
        // Half up on the signed product is half down on a negative one's magnitude.
        let half = (1 << (SHIFT - 1)) - u32::from(negative);
        let magnitude = Wide::product(a.unsigned_abs(), b.unsigned_abs())
            .plus(half)
            .shifted_down::<SHIFT>();
        with_sign(magnitude, negative)
    }
}

/// A 64-bit unsigned value as two 32-bit words, for the few places that need
/// one: the AVR handles a pair of words far faster than a `u64`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Wide {
    high: u32,
    low: u32,
}

impl Wide {
    /// `value · 2^shift` for `shift` < 64 (exact while it fits 64 bits).
    #[inline(always)]
    const fn shifted(value: u32, shift: u32) -> Self {
        if shift >= 32 {
            Wide {
                high: value << (shift - 32),
                low: 0,
            }
        } else if shift == 0 {
            Wide {
                high: 0,
                low: value,
            }
        } else {
            Wide {
                high: value >> (32 - shift),
                low: value << shift,
            }
        }
    }

    /// The exact product `a · b`, from four 16 × 16 → 32-bit products (the
    /// AVR's hot products are `avr::mul_shift_20` and `avr::mul_shift_29`).
    fn product(a: u32, b: u32) -> Self {
        let (a_low, a_high) = (a & 0xffff, a >> 16);
        let (b_low, b_high) = (b & 0xffff, b >> 16);
        let (middle, middle_carry) = (a_low * b_high).overflowing_add(a_high * b_low);
        let (low, low_carry) = (a_low * b_low).overflowing_add(middle << 16);
        let high = a_high * b_high
            + (middle >> 16)
            + (u32::from(middle_carry) << 16)
            + u32::from(low_carry);
        Wide { high, low }
    }

    /// `self + value` (the callers' values leave room: no overflow).
    fn plus(self, value: u32) -> Self {
        let (low, carry) = self.low.overflowing_add(value);
        Wide {
            high: self.high + u32::from(carry),
            low,
        }
    }

    /// `⌊self / 2^SHIFT⌋` for 0 < SHIFT < 32, saturated to `u32::MAX`.
    #[cfg(not(target_arch = "avr"))]
    fn shifted_down<const SHIFT: u32>(self) -> u32 {
        if self.high >> SHIFT != 0 {
            u32::MAX
        } else {
            (self.high << (32 - SHIFT)) | (self.low >> SHIFT)
        }
    }

    /// The value as a `u64` (for tests and conversions off the hot path).
    fn to_u64(self) -> u64 {
        (u64::from(self.high) << 32) | u64::from(self.low)
    }
}

/// Hand-written AVR code for the hot spots of fixed point, found by stepping
/// a pipeline update in simavr: the rounded products (LLVM built the 64-bit
/// product from four calls of a 32-bit multiply and a page of carries, and
/// wrapped it in as much glue again: 255 instructions a product, now about
/// 185), the 64 / 32-bit division (its loop four times faster than LLVM's)
/// and the square root. `host-tool --test chip_arithmetic` checks them
/// against the portable code the host runs, and `--test chip_pipeline`
/// every output of the pipeline.
#[cfg(target_arch = "avr")]
#[allow(unsafe_code)]
mod avr {
    use super::Wide;
    use core::arch::asm;

    /// The 16 byte products of `a0‥a3 · b0‥b3` (register names) added column
    /// by column into `p0‥p7` (zeroed before): every byte product `aᵢ·bⱼ`
    /// goes into bytes `i + j` to `i + j + 2`, which is as far as the sum of
    /// the columns up to `i + j` reaches (it is below 2¹⁹·256ⁱ⁺ʲ). `zero`
    /// holds 0; the `mul`s overwrite r1, which the caller clears.
    macro_rules! product_rows {
        ($a0:literal, $a1:literal, $a2:literal, $a3:literal, $b0:literal, $b1:literal, $b2:literal, $b3:literal, $p0:literal, $p1:literal, $p2:literal, $p3:literal, $p4:literal, $p5:literal, $p6:literal, $p7:literal, $zero:literal) => {
            concat!(
                byte_product!($a0, $b0, $p0, $p1, $p2, $zero),
                byte_product!($a0, $b1, $p1, $p2, $p3, $zero),
                byte_product!($a1, $b0, $p1, $p2, $p3, $zero),
                byte_product!($a0, $b2, $p2, $p3, $p4, $zero),
                byte_product!($a1, $b1, $p2, $p3, $p4, $zero),
                byte_product!($a2, $b0, $p2, $p3, $p4, $zero),
                byte_product!($a0, $b3, $p3, $p4, $p5, $zero),
                byte_product!($a1, $b2, $p3, $p4, $p5, $zero),
                byte_product!($a2, $b1, $p3, $p4, $p5, $zero),
                byte_product!($a3, $b0, $p3, $p4, $p5, $zero),
                byte_product!($a1, $b3, $p4, $p5, $p6, $zero),
                byte_product!($a2, $b2, $p4, $p5, $p6, $zero),
                byte_product!($a3, $b1, $p4, $p5, $p6, $zero),
                byte_product!($a2, $b3, $p5, $p6, $p7, $zero),
                byte_product!($a3, $b2, $p5, $p6, $p7, $zero),
                byte_product!($a3, $b3, $p6, $p7),
            )
        };
    }

    /// One byte product `a·b` added into bytes `lo`, `hi` and (with `zero`
    /// holding 0) the carry into `carry`.
    macro_rules! byte_product {
        ($a:literal, $b:literal, $lo:literal, $hi:literal, $carry:literal, $zero:literal) => {
            concat!(
                byte_product!($a, $b, $lo, $hi),
                "adc ",
                $carry,
                ", ",
                $zero,
                "\n"
            )
        };
        ($a:literal, $b:literal, $lo:literal, $hi:literal) => {
            concat!(
                "mul ",
                $a,
                ", ",
                $b,
                "\nadd ",
                $lo,
                ", r0\nadc ",
                $hi,
                ", r1\n"
            )
        };
    }

    /// `a · b · 2^−SHIFT` rounded half up and saturated, as `super::mul_shift`,
    /// for SHIFT 20 and 29: one function each whose asm takes its factors
    /// where the C calling convention puts them (a in r22‥r25, b in r18‥r21,
    /// the result back in r22‥r25), so that there is no glue around the
    /// arithmetic. It uses r12‥r17 (saved by the prologue), takes the
    /// magnitudes of the factors, multiplies them
    /// (`product_rows` into r26, r27, r30, r12‥r16, r17 holding zero), adds
    /// the rounding term 2^(SHIFT−1), less one for a negative product, takes
    /// the result bytes by shifting the bytes below them left by
    /// 8 − SHIFT mod 8 (unrolled: a third of the cycles of shifting the
    /// bytes above them right), and then saturates and applies the sign
    /// (kept in bit 7 of r31).
    macro_rules! mul_shift_function {
        ($name:ident, half: $half:literal, result: $result:expr) => {
            #[inline(never)]
            pub(super) fn $name(a: i32, b: i32) -> i32 {
                let [a0, a1, a2, a3] = a.to_le_bytes();
                let [b0, b1, b2, b3] = b.to_le_bytes();
                let (r0, r1, r2, r3): (u8, u8, u8, u8);
                // SAFETY: register-only arithmetic and branches to local
                // labels; every register it writes is declared, and r1 is
                // cleared after the `mul`s.
                unsafe {
                    asm!(
                        // sign of the product, then the magnitudes of a and b
                        "mov r31, r25\neor r31, r21",
                        "sbrs r25, 7\nrjmp 1f",
                        "com r25\ncom r24\ncom r23\nneg r22\nsbci r23, 0xff\nsbci r24, 0xff\nsbci r25, 0xff",
                        "1:",
                        "sbrs r21, 7\nrjmp 2f",
                        "com r21\ncom r20\ncom r19\nneg r18\nsbci r19, 0xff\nsbci r20, 0xff\nsbci r21, 0xff",
                        "2:",
                        "clr r26\nclr r27\nclr r30\nclr r12\nclr r13\nclr r14\nclr r15\nclr r16\nclr r17",
                        product_rows!(
                            "r22", "r23", "r24", "r25", "r18", "r19", "r20", "r21",
                            "r26", "r27", "r30", "r12", "r13", "r14", "r15", "r16", "r17"
                        ),
                        "clr r1",
                        // + 2^(SHIFT−1), − 1 for a negative product
                        $half,
                        "sbrs r31, 7\nrjmp 3f",
                        "subi r18, 1\nsbci r19, 0\nsbci r20, 0\nsbci r21, 0",
                        "3:",
                        "add r26, r18\nadc r27, r19\nadc r30, r20\nadc r12, r21",
                        "adc r13, r1\nadc r14, r1\nadc r15, r1\nadc r16, r1",
                        // the product's bits SHIFT‥SHIFT+31 into r22‥r25, or
                        // to 5 if any bit above them is set (an overflow)
                        $result,
                        "rjmp 6f",
                        "5:",
                        "ldi r22, 0xff\nldi r23, 0xff\nldi r24, 0xff\nldi r25, 0xff",
                        "6:",
                        "sbrc r31, 7\nrjmp 7f",
                        // positive: a magnitude of 2³¹ or more saturates to i32::MAX
                        "sbrs r25, 7\nrjmp 9f",
                        "ldi r25, 0x7f\nldi r24, 0xff\nldi r23, 0xff\nldi r22, 0xff",
                        "rjmp 9f",
                        "7:",
                        // negative: −magnitude; beyond 2³¹ it comes out positive
                        // and non-zero, and saturates to i32::MIN
                        "com r25\ncom r24\ncom r23\nneg r22\nsbci r23, 0xff\nsbci r24, 0xff\nsbci r25, 0xff",
                        "sbrc r25, 7\nrjmp 9f",
                        "mov r0, r22\nor r0, r23\nor r0, r24\nor r0, r25",
                        "breq 9f",
                        "ldi r25, 0x80\nclr r24\nclr r23\nclr r22",
                        "9:",
                        inout("r22") a0 => r0, inout("r23") a1 => r1,
                        inout("r24") a2 => r2, inout("r25") a3 => r3,
                        inout("r18") b0 => _, inout("r19") b1 => _,
                        inout("r20") b2 => _, inout("r21") b3 => _,
                        out("r12") _, out("r13") _, out("r14") _, out("r15") _,
                        out("r16") _, out("r17") _, out("r26") _, out("r27") _,
                        out("r30") _, out("r31") _,
                        options(pure, nomem, nostack),
                    );
                }
                i32::from_le_bytes([r0, r1, r2, r3])
            }
        };
    }

    // Product bytes 0‥7 are r26, r27, r30, r12‥r16.
    mul_shift_function!(
        mul_shift_20,
        half: "ldi r18, 0x00\nldi r19, 0x00\nldi r20, 0x08\nldi r21, 0x00",
        // bits 52‥63 are the top of byte 6 and byte 7; bytes 2‥6 << 4
        result: concat!(
            "mov r18, r15\nandi r18, 0xf0\nor r18, r16\nbrne 5f\n",
            "lsl r30\nrol r12\nrol r13\nrol r14\nrol r15\n",
            "lsl r30\nrol r12\nrol r13\nrol r14\nrol r15\n",
            "lsl r30\nrol r12\nrol r13\nrol r14\nrol r15\n",
            "lsl r30\nrol r12\nrol r13\nrol r14\nrol r15\n",
            "movw r22, r12\nmovw r24, r14"
        )
    );
    mul_shift_function!(
        mul_shift_29,
        half: "ldi r18, 0x00\nldi r19, 0x00\nldi r20, 0x00\nldi r21, 0x10",
        // bits 61‥63 are the top of byte 7; bytes 3‥7 << 3
        result: concat!(
            "cpi r16, 0x20\nbrsh 5f\n",
            "lsl r12\nrol r13\nrol r14\nrol r15\nrol r16\n",
            "lsl r12\nrol r13\nrol r14\nrol r15\nrol r16\n",
            "lsl r12\nrol r13\nrol r14\nrol r15\nrol r16\n",
            "mov r22, r13\nmov r23, r14\nmov r24, r15\nmov r25, r16"
        )
    );

    /// `⌊n / d⌋` for `n.high < d`: 32 steps of shift, compare and subtract
    /// on the bytes, skipping whole bytes of leading zeros in the quotient
    /// (at most about 650 cycles; LLVM's code for the same loop takes four
    /// times as long). The dividend's low word becomes the quotient.
    #[inline(always)]
    pub(super) fn long_division(n: Wide, d: u32) -> u32 {
        let [mut l0, mut l1, mut l2, mut l3] = n.low.to_le_bytes();
        let [m0, m1, m2, m3] = n.high.to_le_bytes();
        let [d0, d1, d2, d3] = d.to_le_bytes();
        // SAFETY: register-only arithmetic and branches to local labels.
        unsafe {
            asm!(
                // Leading zero bytes of the quotient, a byte at a time: while
                // the remainder has no top byte and the next byte of the
                // dividend would leave it below d, eight steps give 0 bits.
                "1:",
                "cpi {count}, 8\nbrlo 2f",
                "tst {m3}\nbrne 2f",
                "cp {l3}, {d0}\ncpc {m0}, {d1}\ncpc {m1}, {d2}\ncpc {m2}, {d3}",
                "brsh 2f",
                "mov {m3}, {m2}\nmov {m2}, {m1}\nmov {m1}, {m0}\nmov {m0}, {l3}",
                "mov {l3}, {l2}\nmov {l2}, {l1}\nmov {l1}, {l0}\nclr {l0}",
                "subi {count}, 8\nbrne 1b",
                "rjmp 5f",
                "2:",
                // (remainder, low) <<= 1; a bit shifted out of the remainder
                // means it is beyond 32 bits, so certainly ≥ d.
                "lsl {l0}\nrol {l1}\nrol {l2}\nrol {l3}",
                "rol {m0}\nrol {m1}\nrol {m2}\nrol {m3}",
                "brcs 3f",
                "cp {m0}, {d0}\ncpc {m1}, {d1}\ncpc {m2}, {d2}\ncpc {m3}, {d3}",
                "brcs 4f",
                "3:",
                "sub {m0}, {d0}\nsbc {m1}, {d1}\nsbc {m2}, {d2}\nsbc {m3}, {d3}",
                "inc {l0}",
                "4:",
                "dec {count}",
                "brne 2b",
                "5:",
                l0 = inout(reg) l0, l1 = inout(reg) l1, l2 = inout(reg) l2, l3 = inout(reg) l3,
                m0 = inout(reg) m0 => _, m1 = inout(reg) m1 => _,
                m2 = inout(reg) m2 => _, m3 = inout(reg) m3 => _,
                d0 = in(reg) d0, d1 = in(reg) d1, d2 = in(reg) d2, d3 = in(reg) d3,
                count = inout(reg_upper) 32u8 => _,
                options(pure, nomem, nostack),
            );
        }
        u32::from_le_bytes([l0, l1, l2, l3])
    }

    /// `(⌊√n⌋, n − ⌊√n⌋²)` for `n` < 2⁶², digit by digit: for each byte of
    /// `n` from the top, four steps that bring two bits into the remainder
    /// and try the next root bit (about 1,700 cycles in all, against 6,300
    /// for LLVM's code). Leading zero bytes are skipped: with the root and
    /// the remainder still zero, they would leave both so.
    #[inline(always)]
    pub(super) fn sqrt_remainder(n: Wide) -> (u32, u64) {
        let mut remainder = [0u8; 5];
        let mut root = [0u8; 4];
        let [h3, h2, h1, h0] = n.high.to_be_bytes();
        let [l3, l2, l1, l0] = n.low.to_be_bytes();
        let bytes = [h3, h2, h1, h0, l3, l2, l1, l0];
        let mut first = 0;
        while first < bytes.len() && bytes[first] == 0 {
            first += 1;
        }
        for &byte in &bytes[first..] {
            let [e0, e1, e2, e3, e4] = &mut remainder;
            let [r0, r1, r2, r3] = &mut root;
            // SAFETY: register-only arithmetic and branches to local labels.
            unsafe {
                asm!(
                    "2:",
                    // remainder = 4·remainder + the next two bits of n
                    "lsl {b}\nrol {e0}\nrol {e1}\nrol {e2}\nrol {e3}\nrol {e4}",
                    "lsl {b}\nrol {e0}\nrol {e1}\nrol {e2}\nrol {e3}\nrol {e4}",
                    // trial = 4·root + 1
                    "mov {t0}, {r0}\nmov {t1}, {r1}\nmov {t2}, {r2}\nmov {t3}, {r3}\nclr {t4}",
                    "lsl {t0}\nrol {t1}\nrol {t2}\nrol {t3}\nrol {t4}",
                    "lsl {t0}\nrol {t1}\nrol {t2}\nrol {t3}\nrol {t4}",
                    "inc {t0}",
                    "lsl {r0}\nrol {r1}\nrol {r2}\nrol {r3}",
                    // remainder ≥ trial: take it off, and the root bit is 1
                    "cp {e0}, {t0}\ncpc {e1}, {t1}\ncpc {e2}, {t2}\ncpc {e3}, {t3}\ncpc {e4}, {t4}",
                    "brcs 3f",
                    "sub {e0}, {t0}\nsbc {e1}, {t1}\nsbc {e2}, {t2}\nsbc {e3}, {t3}\nsbc {e4}, {t4}",
                    "inc {r0}",
                    "3:",
                    "dec {count}",
                    "brne 2b",
                    b = inout(reg) byte => _,
                    e0 = inout(reg) *e0, e1 = inout(reg) *e1, e2 = inout(reg) *e2,
                    e3 = inout(reg) *e3, e4 = inout(reg) *e4,
                    r0 = inout(reg) *r0, r1 = inout(reg) *r1, r2 = inout(reg) *r2,
                    r3 = inout(reg) *r3,
                    t0 = out(reg) _, t1 = out(reg) _, t2 = out(reg) _, t3 = out(reg) _,
                    t4 = out(reg) _,
                    count = inout(reg) 4u8 => _,
                    options(pure, nomem, nostack),
                );
            }
        }
        let [e0, e1, e2, e3, e4] = remainder;
        (
            u32::from_le_bytes(root),
            u64::from_le_bytes([e0, e1, e2, e3, e4, 0, 0, 0]),
        )
    }
}

/// `±magnitude` saturated to the `i32` range.
fn with_sign(magnitude: u32, negative: bool) -> i32 {
    if !negative {
        magnitude.min(i32::MAX as u32) as i32
    } else if magnitude > 1 << 31 {
        i32::MIN
    } else {
        0u32.wrapping_sub(magnitude) as i32
    }
}

/// A finite `f32` as `(negative, mantissa, exponent)` with
/// value = ±mantissa · 2^exponent; `None` for NaN and ±∞.
#[inline(always)]
const fn decode_f32(value: f32) -> Option<(bool, u32, i32)> {
    let bits = value.to_bits();
    let biased = ((bits >> 23) & 0xff) as i32;
    if biased == 0xff {
        return None;
    }
    let fraction = bits & 0x7f_ffff;
    // Subnormals have exponent 1 − 127 and no hidden bit.
    let (mantissa, biased) = if biased == 0 {
        (fraction, 1)
    } else {
        (fraction | 0x80_0000, biased)
    };
    Some((bits >> 31 == 1, mantissa, biased - 150))
}

/// `value · 2^shift` for a non-negative `value` below 2⁴⁴, rounded to nearest
/// and saturated to `i64::MAX` (far beyond any format) when it is too large.
const fn shift_rounded(value: i64, shift: i32) -> i64 {
    if shift >= 0 {
        if shift > 19 {
            i64::MAX
        } else {
            value << shift
        }
    } else if shift < -45 {
        0
    } else {
        let down = (-shift) as u32;
        (value + (1 << (down - 1))) >> down
    }
}

/// `seconds` in whole microseconds, rounded, with integer operations only
/// (so no soft-float routine is linked); negative or non-finite input gives
/// zero, and anything beyond 71 minutes `u32::MAX`.
pub fn micros_from_seconds(seconds: f32) -> u32 {
    match decode_f32(seconds) {
        Some((false, mantissa, exponent)) => {
            let product = Wide::product(mantissa, 1_000_000).to_u64() as i64;
            let micros = shift_rounded(product, exponent);
            if micros > u32::MAX as i64 {
                u32::MAX
            } else {
                micros as u32
            }
        }
        _ => 0,
    }
}

/// `raw · 2^shift / denominator` in units of 2^−FRAC (the shift carries the
/// fraction bits of the quotient; `|raw| · 2^shift` < 2⁶²): rounded half away
/// from zero, saturated.
#[inline(always)]
fn divide<const FRAC: u32>(raw: i32, shift: u32, denominator: i32) -> Fixed<FRAC> {
    let numerator = Wide::shifted(raw.unsigned_abs(), shift);
    Fixed(divide_rounded(numerator, raw < 0, denominator))
}

/// `±numerator / denominator` rounded half away from zero and saturated to
/// the `i32` range; x/0 saturates to x's sign, 0/0 is 0. One copy for every
/// format, out of line.
#[inline(never)]
fn divide_rounded(numerator: Wide, negative: bool, denominator: i32) -> i32 {
    if denominator == 0 {
        return match (numerator.high | numerator.low, negative) {
            (0, _) => 0,
            (_, false) => i32::MAX,
            (_, true) => i32::MIN,
        };
    }
    let d = denominator.unsigned_abs();
    let quotient = long_division(numerator.plus(d / 2), d);
    with_sign(quotient, negative != (denominator < 0))
}

/// `⌊n / d⌋` for `d > 0`, saturated to `u32::MAX`, by shift and subtract on
/// 32-bit words (on the AVR in its own code: see `avr::long_division`): the
/// general 64-bit division is 3 KB of AVR code and far slower. The
/// dividend's low word shifts out at the top as the quotient's bits shift in
/// at the bottom.
fn long_division(n: Wide, d: u32) -> u32 {
    if n.high >= d {
        return u32::MAX;
    }
    #[cfg(target_arch = "avr")]
    {
        avr::long_division(n, d)
    }
    #[cfg(not(target_arch = "avr"))]
    {
        let Wide {
            high: mut remainder,
            mut low,
        } = n;
        for _ in 0..32u8 {
            // remainder < d, so 2·remainder + 1 fits 33 bits: keep the carry.
            let carry = remainder >> 31;
            remainder = (remainder << 1) | (low >> 31);
            low <<= 1;
            if carry != 0 || remainder >= d {
                remainder = remainder.wrapping_sub(d);
                low |= 1;
            }
        }
        low
    }
}

/// ⌊√n⌉, the square root rounded to nearest (`n` < 2⁶², so the root fits 31
/// bits).
fn rounded_sqrt(n: Wide) -> u32 {
    let (root, remainder) = sqrt_remainder(n);
    // n = root² + remainder; round up when n > (root + ½)², i.e. remainder > root.
    if remainder > u64::from(root) {
        root + 1
    } else {
        root
    }
}

/// `(⌊√n⌋, n − ⌊√n⌋²)`, two bits of `n` per step, from the top (on the AVR in
/// its own code: see `avr::sqrt_remainder`).
fn sqrt_remainder(n: Wide) -> (u32, u64) {
    #[cfg(target_arch = "avr")]
    {
        avr::sqrt_remainder(n)
    }
    #[cfg(not(target_arch = "avr"))]
    {
        let Wide { mut high, mut low } = n;
        let mut remainder = 0u64;
        let mut root = 0u32;
        for _ in 0..32u8 {
            remainder = (remainder << 2) | u64::from(high >> 30);
            high = (high << 2) | (low >> 30);
            low <<= 2;
            let trial = (u64::from(root) << 2) | 1;
            root <<= 1;
            if remainder >= trial {
                remainder -= trial;
                root |= 1;
            }
        }
        (root, remainder)
    }
}

/// `value >> shift` (arithmetic, `shift` < 32), whole bytes first and then
/// bit by bit: a variable shift of a 32-bit word is a loop on the AVR, and
/// this one runs at most 7 times.
fn shift_right(value: i32, shift: u8) -> i32 {
    let mut value = value;
    let mut shift = shift;
    if shift >= 16 {
        value >>= 16;
        shift -= 16;
    }
    if shift >= 8 {
        value >>= 8;
        shift -= 8;
    }
    while shift > 0 {
        value >>= 1;
        shift -= 1;
    }
    value
}

/// `value << shift` (`shift` < 32, bits beyond the word lost), whole bytes
/// first, as [`shift_right`].
fn shift_left(value: i32, shift: u8) -> i32 {
    let mut value = value;
    let mut shift = shift;
    if shift >= 16 {
        value <<= 16;
        shift -= 16;
    }
    if shift >= 8 {
        value <<= 8;
        shift -= 8;
    }
    while shift > 0 {
        value <<= 1;
        shift -= 1;
    }
    value
}

/// atan(t) in units of 2⁻²⁹ rad for |t| ≤ 1/16 (t in units of 2⁻²⁹), by
/// its series to t⁵: the first term left out, t⁷/7, is below 6·10⁻¹⁰ rad,
/// and the four rounded products and the quotient for t add about 2·10⁻⁹.
fn small_atan(t: i32) -> i32 {
    const THIRD: i32 = 178_956_971; // 1/3 in units of 2⁻²⁹
    const FIFTH: i32 = 107_374_182; // 1/5
    let t2 = mul_shift::<FINE_FRAC>(t, t);
    let inner = THIRD - mul_shift::<FINE_FRAC>(t2, FIFTH);
    mul_shift::<FINE_FRAC>(t, (1 << FINE_FRAC) - mul_shift::<FINE_FRAC>(t2, inner))
}

/// atan2(y, x) in units of 2⁻²⁹ rad; zero for (0, 0). Within 3.6° of the
/// positive or negative x axis, where a tilt error and the roll and pitch of
/// a board near level fall, the series of [`small_atan`] (a quotient and
/// four products, about a sixth of the time on the AVR); elsewhere CORDIC
/// vectoring.
fn cordic_atan2(y: i32, x: i32) -> i64 {
    if x == 0 && y == 0 {
        return 0;
    }
    // Rotate into the right half-plane: atan2(y, x) = atan2(−y, −x) ± π.
    // (Negation saturates: −i32::MIN becomes i32::MAX, an error of 2⁻³¹.)
    let (mut x, mut y) = (x, y);
    let mut angle = 0i64;
    if x < 0 {
        angle = if y >= 0 { PI_Q29 } else { -PI_Q29 };
        x = x.saturating_neg();
        y = y.saturating_neg();
    }
    if y.unsigned_abs() <= (x as u32) >> 4 {
        return angle + i64::from(small_atan(divide::<FINE_FRAC>(y, FINE_FRAC, x).0));
    }
    // Scale so that the larger magnitude has 29 bits: the CORDIC gain (1.65)
    // then keeps every iterate inside an i32, with 29 bits of precision.
    let bits = 32 - (x as u32).max(y.unsigned_abs()).leading_zeros();
    if bits > 29 {
        x >>= bits - 29;
        y >>= bits - 29;
    } else {
        x <<= 29 - bits;
        y <<= 29 - bits;
    }
    let mut z = 0i32;
    // Beyond the table, atan(2⁻ⁱ) = 2⁻ⁱ: halved at every step.
    let mut small_step = 1i32 << (FINE_FRAC - ATAN_TABLE_Q29.len() as u32);
    for i in 0..CORDIC_ITERATIONS as u8 {
        let step = match ATAN_TABLE_Q29.get(usize::from(i)) {
            Some(&atan) => atan,
            None => {
                let step = small_step;
                small_step >>= 1;
                step
            }
        };
        let (dx, dy) = (shift_right(y, i), shift_right(x, i));
        if y > 0 {
            x += dx;
            y -= dy;
            z += step;
        } else {
            x -= dx;
            y += dy;
            z -= step;
        }
    }
    angle + i64::from(z)
}

impl<const FRAC: u32> Scalar for Fixed<FRAC> {
    type Fine = I3F29;

    const ZERO: Self = Self(0);
    const ONE: Self = Self(1 << FRAC);

    /// A call: run-time values are converted by one copy of the code.
    #[inline]
    fn from_f32(value: f32) -> Self {
        Self(f32_to_raw_call(value, FRAC))
    }
    #[inline(always)]
    fn constant(value: f32) -> Self {
        Self::from_f32_bits(value)
    }
    fn to_f32(self) -> f32 {
        self.0 as f32 / (1u64 << FRAC) as f32
    }
    #[inline]
    fn from_i32(value: i32) -> Self {
        Self::rescale(i64::from(value), 0)
    }
    fn from_micros(us: u32) -> Self {
        Self(divide_rounded(Wide::shifted(us, FRAC), false, 1_000_000))
    }
    #[inline(always)]
    fn is_nan(self) -> bool {
        false
    }
    /// Out of line: a comparison and a negation are a dozen AVR instructions.
    #[inline(never)]
    fn abs(self) -> Self {
        Self(self.0.saturating_abs())
    }
    /// Square root rounded to nearest (exact to half a unit); zero for
    /// negative input.
    fn sqrt(self) -> Self {
        if self.0 <= 0 {
            return Self(0);
        }
        Self(rounded_sqrt(Wide::shifted(self.0 as u32, FRAC)) as i32)
    }
    /// CORDIC, within [`ATAN2_MAX_ERROR_RAD`] of the exact angle before the
    /// final rounding to this format.
    fn atan2(self, x: Self) -> Self {
        Self::rescale(cordic_atan2(self.0, x.0), FINE_FRAC)
    }
    #[inline]
    fn half(self) -> Self {
        Self((self.0 >> 1) + (self.0 & 1))
    }

    /// Out of line and in 32 bits: a 64-bit shift expanded in place is a
    /// hundred AVR instructions.
    #[inline(never)]
    fn to_fine(self) -> I3F29 {
        let shift = FINE_FRAC - FRAC;
        if self.0 > i32::MAX >> shift {
            I3F29::MAX
        } else if self.0 < i32::MIN >> shift {
            I3F29::MIN
        } else {
            Fixed(self.0 << shift)
        }
    }
    /// Out of line and in 32 bits, as `to_fine`; rounds half up.
    #[inline(never)]
    fn from_fine(fine: I3F29) -> Self {
        match FINE_FRAC - FRAC {
            0 => Self(fine.0),
            shift => Self((fine.0 >> shift) + ((fine.0 >> (shift - 1)) & 1)),
        }
    }
    #[inline]
    fn mul_fine(self, factor: I3F29) -> Self {
        Self(mul_shift::<FINE_FRAC>(self.0, factor.0))
    }
    #[inline]
    fn mul_into_fine(self, factor: I3F29) -> I3F29 {
        Fixed(mul_shift::<FRAC>(self.0, factor.0))
    }
    /// Exact, rounded once, for any `i32` operands. Over a power of two
    /// 2^k with k ≤ FRAC, a shift where the result fits (the same value, at
    /// a fraction of a quotient's cost), as for a raw reading over its
    /// sensitivity.
    fn from_ratio(numerator: i32, denominator: i32) -> Self {
        if denominator > 0 && denominator & (denominator - 1) == 0 {
            if let Some(up) = FRAC.checked_sub(denominator.trailing_zeros()) {
                let shifted = shift_left(numerator, up as u8);
                if shift_right(shifted, up as u8) == numerator {
                    return Fixed(shifted); // it fits: no bit was lost
                }
            }
        }
        divide(numerator, FRAC, denominator)
    }
    fn div_int(self, divisor: i32) -> Self {
        divide(self.0, 0, divisor)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::f64::consts::PI;

    fn q20(value: f64) -> I12F20 {
        I12F20::from_raw((value * f64::from(1 << 20)).round() as i32)
    }

    #[test]
    fn from_f32_rounds_to_nearest_and_saturates() {
        assert_eq!(I12F20::from_f32(1.0).raw(), 1 << 20);
        assert_eq!(I12F20::from_f32(-2.5).raw(), -5 << 19);
        assert_eq!(I12F20::from_f32(1e-7).raw(), 0);
        assert_eq!(I12F20::from_f32(6e-7).raw(), 1);
        assert_eq!(I12F20::from_f32(-6e-7).raw(), -1);
        assert_eq!(I12F20::from_f32(1e9), I12F20::MAX);
        assert_eq!(I12F20::from_f32(-1e9), I12F20::MIN);
        assert_eq!(I12F20::from_f32(f32::NAN).raw(), 0);
        assert_eq!(I12F20::from_f32(f32::INFINITY).raw(), 0);
        assert_eq!(I3F29::from_f32(core::f32::consts::PI).raw(), 1_686_629_760);
        assert_eq!(I12F20::from_f32(f32::MIN_POSITIVE).raw(), 0);
    }

    #[test]
    fn from_f32_agrees_with_float_rounding_everywhere() {
        let mut value = 1e-8f32;
        while value < 3000.0 {
            for v in [value, -value] {
                let expected = (f64::from(v) * f64::from(1 << 20))
                    .round()
                    .clamp(f64::from(i32::MIN), f64::from(i32::MAX));
                let got = I12F20::from_f32(v).raw();
                assert!(
                    (f64::from(got) - expected).abs() <= 1.0,
                    "{v}: {got} vs {expected}"
                );
            }
            value *= 1.013;
        }
    }

    #[test]
    fn seconds_convert_to_microseconds_without_floats() {
        assert_eq!(micros_from_seconds(5.0), 5_000_000);
        assert_eq!(micros_from_seconds(0.1), 100_000);
        assert_eq!(micros_from_seconds(0.000_000_4), 0);
        assert_eq!(micros_from_seconds(3600.0), 3_600_000_000);
        assert_eq!(micros_from_seconds(1e10), u32::MAX);
        assert_eq!(micros_from_seconds(-1.0), 0);
        assert_eq!(micros_from_seconds(f32::NAN), 0);
        let mut seconds = 1e-6f32;
        while seconds < 4000.0 {
            let expected = (f64::from(seconds) * 1e6).round();
            assert!(
                (f64::from(micros_from_seconds(seconds)) - expected).abs() <= 1.0,
                "{seconds}"
            );
            seconds *= 1.37;
        }
    }

    #[test]
    fn arithmetic_saturates_instead_of_wrapping() {
        assert_eq!(I12F20::MAX + I12F20::ONE, I12F20::MAX);
        assert_eq!(I12F20::MIN - I12F20::ONE, I12F20::MIN);
        assert_eq!(-I12F20::MIN, I12F20::MAX);
        assert_eq!(q20(1500.0) * q20(2.0), I12F20::MAX);
        assert_eq!(q20(-1500.0) * q20(2.0), I12F20::MIN);
        assert_eq!(q20(1.0) / I12F20::ZERO, I12F20::MAX);
        assert_eq!(q20(-1.0) / I12F20::ZERO, I12F20::MIN);
        assert_eq!(I12F20::ZERO / I12F20::ZERO, I12F20::ZERO);
        assert_eq!(q20(1000.0) / q20(0.001), I12F20::MAX);
        assert_eq!(I12F20::from_i32(40_000), I12F20::MAX);
    }

    #[test]
    fn products_and_quotients_round_to_nearest() {
        let third = I12F20::ONE / I12F20::from_i32(3);
        assert_eq!(third.raw(), 349_525); // 2^20 / 3 = 349525.33
        assert_eq!((-I12F20::ONE / I12F20::from_i32(3)).raw(), -349_525);
        assert_eq!((I12F20::from_i32(2) / I12F20::from_i32(3)).raw(), 699_051); // …050.67
        let tiny = I12F20::from_raw(3);
        assert_eq!((tiny * I12F20::from_f32(0.5)).raw(), 2); // 1.5 → 2
        assert_eq!((-tiny * I12F20::from_f32(0.5)).raw(), -1); // −1.5 → −1 (half up)
        assert_eq!(tiny.half().raw(), 2);
        assert_eq!(I12F20::from_micros(5000), q20(0.005));
        assert_eq!(I12F20::from_micros(u32::MAX), I12F20::MAX); // 4295 s > 2048 s
    }

    /// Edge values and a deterministic pseudo-random spread over all of `i32`.
    fn test_words() -> impl Iterator<Item = i32> {
        let edges = [
            0,
            1,
            -1,
            2,
            0xffff,
            0x1_0000,
            -0x1_0000,
            i32::MAX,
            i32::MIN,
            i32::MIN + 1,
        ];
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let random = (0..4000).map(move |_| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            // Vary the magnitude too, so small words are covered as well as large.
            (state as i32) >> (state >> 59)
        });
        edges.into_iter().chain(random)
    }

    #[test]
    fn products_are_exact_and_round_like_the_i64_formula() {
        for a in test_words() {
            for b in test_words().step_by(37) {
                let exact = i64::from(a) * i64::from(b);
                let product = Wide::product(a.unsigned_abs(), b.unsigned_abs());
                assert_eq!(product.to_u64(), exact.unsigned_abs(), "{a} · {b}");
                let reference = |shift: u32| {
                    ((exact + (1 << (shift - 1))) >> shift).clamp(i32::MIN.into(), i32::MAX.into())
                        as i32
                };
                assert_eq!(mul_shift::<20>(a, b), reference(20), "{a} · {b} >> 20");
                assert_eq!(mul_shift::<29>(a, b), reference(29), "{a} · {b} >> 29");
            }
        }
    }

    #[test]
    fn quotients_are_exact_and_round_half_away_from_zero() {
        for a in test_words() {
            for b in test_words().step_by(41) {
                for shift in [0, 20, 29, 40] {
                    let n = i128::from(a) << shift;
                    if n.unsigned_abs() >= 1 << 62 || b == 0 {
                        continue;
                    }
                    let d = i128::from(b);
                    let magnitude = (n.abs() + d.abs() / 2) / d.abs();
                    let expected = if (n < 0) != (d < 0) {
                        -magnitude
                    } else {
                        magnitude
                    }
                    .clamp(i32::MIN.into(), i32::MAX.into())
                        as i32;
                    let got = divide::<0>(a, shift, b).raw();
                    assert_eq!(got, expected, "({a} << {shift}) / {b}");
                }
            }
        }
        assert_eq!(divide::<0>(5, 0, 0).raw(), i32::MAX);
        assert_eq!(divide::<0>(-5, 0, 0).raw(), i32::MIN);
        assert_eq!(divide::<0>(0, 20, 0).raw(), 0);
    }

    #[test]
    fn ratios_over_powers_of_two_are_the_quotients() {
        for a in test_words() {
            for k in 0..31 {
                let d = 1 << k;
                assert_eq!(I12F20::from_ratio(a, d), divide(a, 20, d), "{a} / 2^{k}");
                assert_eq!(I3F29::from_ratio(a, d), divide(a, 29, d), "{a} / 2^{k}");
            }
        }
    }

    #[test]
    fn long_division_saturates_beyond_32_bits() {
        let wide = |n: u64| Wide {
            high: (n >> 32) as u32,
            low: n as u32,
        };
        assert_eq!(long_division(wide(u64::MAX >> 2), 1), u32::MAX);
        assert_eq!(long_division(wide(u64::from(u32::MAX)), 1), u32::MAX);
        assert_eq!(long_division(wide((1 << 63) - 1), u32::MAX), 1 << 31);
        assert_eq!(long_division(wide(1 << 32), 2), 1 << 31);
    }

    #[test]
    fn cross_format_products_keep_the_fine_resolution() {
        // 0.01 °/s for 1 ms in radians: 1.745e-7 rad, 93.7 steps of 2^-29.
        let rate = I12F20::from_f32(0.01);
        let coefficient = I3F29::from_f32(0.001 * core::f32::consts::PI / 180.0);
        let increment = rate.mul_into_fine(coefficient);
        let exact = rate.to_f64() * coefficient.to_f64();
        assert!((increment.to_f64() - exact).abs() <= 0.5 / f64::from(1 << 29));
        assert_eq!(I12F20::from_fine(I12F20::ONE.to_fine()), I12F20::ONE);
        assert_eq!(q20(100.0).to_fine(), I3F29::MAX);
        let scaled = q20(57.295_78).mul_fine(I3F29::from_f32(0.5));
        assert!((scaled.to_f64() - 28.647_89).abs() < 1e-6);
        let full_scale = I12F20::from_ratio(327_670, 164); // 32767 LSB at 16.4 LSB/(°/s)
        assert_eq!(full_scale, q20(327_670.0 / 164.0));
        assert_eq!(I12F20::from_ratio(-32_768, 16_384), q20(-2.0));
        assert_eq!(q20(3.0).div_int(4), q20(0.75));
        assert_eq!(I12F20::from_ratio(i32::MAX, 1), I12F20::MAX);
        assert_eq!(I3F29::from_ratio(-100, 1), I3F29::MIN);
        assert_eq!(I3F29::from_ratio(3, 2), I3F29::from_f32(1.5));
    }

    #[test]
    fn sqrt_is_exact_to_half_a_unit_over_the_whole_range() {
        let mut raw: i64 = 1;
        while raw <= i64::from(i32::MAX) {
            for r in [raw, raw + 1, raw * 3 / 2] {
                let r = r.min(i64::from(i32::MAX)) as i32;
                let value = I12F20::from_raw(r);
                let exact = value.to_f64().sqrt();
                let error = (value.sqrt().to_f64() - exact).abs() * f64::from(1 << 20);
                assert!(error <= 0.5 + 1e-9, "sqrt({value:?}) off by {error} units");
                let fine = I3F29::from_raw(r);
                let exact = fine.to_f64().sqrt();
                let error = (fine.sqrt().to_f64() - exact).abs() * f64::from(1 << 29);
                assert!(error <= 0.5 + 1e-6, "sqrt({fine:?}) off by {error} units");
            }
            raw = raw * 5 / 4 + 1;
        }
        assert_eq!(I12F20::from_i32(-4).sqrt(), I12F20::ZERO);
        assert_eq!(I12F20::from_i32(9).sqrt(), I12F20::from_i32(3));
    }

    #[test]
    fn atan2_near_the_x_axis_is_within_a_few_units() {
        let mut worst = 0.0f64;
        // Up to atan(1/16) = 0.0624 rad on both sides of both ends.
        for magnitude in [16.0, 1e3, 1e6, 3e8, 2.1e9] {
            for step in -6240..=6240 {
                let theta = f64::from(step) * 1e-5 + PI * f64::from(u8::from(step % 2 == 0));
                let (y, x) = (
                    (magnitude * theta.sin()) as i32,
                    (magnitude * theta.cos()) as i32,
                );
                let exact = f64::from(y).atan2(f64::from(x));
                let got = cordic_atan2(y, x) as f64 / f64::from(1 << 29);
                worst = worst.max((got - exact).abs());
            }
        }
        assert!(
            worst < 4e-9,
            "worst atan2 error near the axis {worst:e} rad"
        );
    }

    #[test]
    fn atan2_is_within_its_bound_over_the_whole_input_range() {
        let mut worst = 0.0f64;
        // Magnitudes from one unit to the largest value, at 3600 angles each,
        // and the axes and diagonals exactly.
        let mut magnitude = 1.0f64;
        while magnitude < f64::from(i32::MAX) {
            for step in 0..3600 {
                let theta = f64::from(step) * PI / 1800.0 - PI + 1e-4;
                let y = (magnitude * theta.sin()).round() as i32;
                let x = (magnitude * theta.cos()).round() as i32;
                if x == 0 && y == 0 {
                    continue;
                }
                let exact = f64::from(y).atan2(f64::from(x));
                let got = cordic_atan2(y, x) as f64 / f64::from(1 << 29);
                worst = worst.max((got - exact).abs());
            }
            magnitude *= 3.7;
        }
        for (y, x) in [
            (0, 1),
            (1, 0),
            (0, -1),
            (-1, 0),
            (i32::MAX, i32::MAX),
            (i32::MIN, i32::MIN),
            (i32::MIN, i32::MAX),
            (i32::MAX, i32::MIN),
            (0, i32::MIN),
            (i32::MIN, 0),
            (1, i32::MAX),
            (-1, i32::MIN),
        ] {
            let exact = f64::from(y).atan2(f64::from(x));
            let got = cordic_atan2(y, x) as f64 / f64::from(1 << 29);
            worst = worst.max((got - exact).abs());
        }
        assert!(
            worst <= ATAN2_MAX_ERROR_RAD,
            "worst atan2 error {worst:e} rad"
        );
        assert_eq!(I12F20::ZERO.atan2(I12F20::ZERO), I12F20::ZERO);
        let three_quarter_pi = I3F29::ONE.atan2(-I3F29::ONE).to_f64();
        assert!((three_quarter_pi - 0.75 * PI).abs() < ATAN2_MAX_ERROR_RAD);
    }
}
