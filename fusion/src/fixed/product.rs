//! Integer products sized to their factors: 16 × 16 → 32 bits wherever a
//! factor is a reading, a gain, a unit vector or a quaternion copy, and
//! 32 × 16 → 32 (the top of a 48-bit product) where one factor needs 32
//! bits (velocities, displacements, accumulators).
//!
//! On the AVR each is hand-written assembly of byte multiplies; elsewhere it
//! is the plain `i64` formula. Both give the same bits for every input
//! (`host-tool --test chip_arithmetic` runs them on the simulated chip). The
//! assembly uses only `mul` (unsigned, any register) and corrects for the
//! signs afterwards, so that no operand has to sit in r16‥r23 as `muls` and
//! `mulsu` require; its inputs are taken in upper registers because LLVM may
//! otherwise hand a constant zero over in r1, the zero register that `mul`
//! overwrites (see `NOTES` in the crate docs); and it never uses `movw` on an
//! allocated register pair, which LLVM may give unaligned.

/// `a · b`, exactly.
#[inline(always)]
pub fn mul(a: i16, b: i16) -> i32 {
    #[cfg(target_arch = "avr")]
    {
        avr::mul(a, b)
    }
    #[cfg(not(target_arch = "avr"))]
    {
        i32::from(a) * i32::from(b)
    }
}

/// `a · b` for a signed and an unsigned factor, exactly (the product of
/// `i16::MIN` and `u16::MAX` is the only one beyond `i32`: it wraps).
#[inline(always)]
pub fn mul_su(a: i16, b: u16) -> i32 {
    #[cfg(target_arch = "avr")]
    {
        avr::mul_su(a, b)
    }
    #[cfg(not(target_arch = "avr"))]
    {
        (i64::from(a) * i64::from(b)) as i32
    }
}

/// `a · b` for two unsigned factors, exactly.
#[inline(always)]
pub fn umul(a: u16, b: u16) -> u32 {
    #[cfg(target_arch = "avr")]
    {
        avr::umul(a, b)
    }
    #[cfg(not(target_arch = "avr"))]
    {
        u32::from(a) * u32::from(b)
    }
}

/// `a · b / 2¹⁶`, rounded half up: the top of the 48-bit product of a
/// 32-bit value and an unsigned 16-bit factor (a gain, a time step). It
/// never overflows: the result is below 2³¹ in magnitude.
#[inline]
pub fn mul_hi(a: i32, b: u16) -> i32 {
    #[cfg(target_arch = "avr")]
    {
        avr::mul_hi(a, b)
    }
    #[cfg(not(target_arch = "avr"))]
    {
        ((i64::from(a) * i64::from(b) + (1 << 15)) >> 16) as i32
    }
}

/// `a · b / 2¹⁶`, rounded half up, for a signed 16-bit factor (a small
/// rotation, a gain's correction). It never overflows.
#[inline]
pub fn mul_hi_signed(a: i32, b: i16) -> i32 {
    #[cfg(target_arch = "avr")]
    {
        avr::mul_hi_signed(a, b)
    }
    #[cfg(not(target_arch = "avr"))]
    {
        ((i64::from(a) * i64::from(b) + (1 << 15)) >> 16) as i32
    }
}

/// `value · 2^shift` for a positive `shift`, `value / 2^−shift` rounded
/// half up for a negative one.
#[cfg_attr(target_arch = "avr", inline(never))]
pub fn shift_by(value: i32, shift: i8) -> i32 {
    if shift >= 0 {
        value << shift
    } else {
        shr_round(value, shift.unsigned_abs())
    }
}

/// `value >> shift` (`shift` < 32) for a shift known only at run time:
/// whole bytes first, then at most seven single-bit steps (the AVR has no
/// barrel shifter; a plain variable shift is a loop of one bit a step).
#[inline(always)]
fn shr_bytes_first<T: core::ops::ShrAssign<u8>>(mut value: T, mut shift: u8) -> T {
    if shift >= 16 {
        value >>= 16;
        shift -= 16;
    }
    if shift >= 8 {
        value >>= 8;
        shift -= 8;
    }
    value >>= shift;
    value
}

/// `value / 2^shift`, rounded half up (`shift` < 32), for a shift known
/// only at run time (whole bytes first: `shr_bytes_first`; on the AVR in
/// assembly, where LLVM's version took some 70 instructions for a
/// four-bit shift and this takes 44).
#[inline]
pub fn shr_round(value: i32, shift: u8) -> i32 {
    #[cfg(target_arch = "avr")]
    {
        avr::shr_round(value, shift)
    }
    #[cfg(not(target_arch = "avr"))]
    {
        if shift == 0 {
            return value;
        }
        // ⌊v / 2^(n−1)⌋, then halved rounding up: ⌊v / 2ⁿ + ½⌋.
        let v = shr_bytes_first(value, shift - 1);
        (v >> 1) + (v & 1)
    }
}

/// `value >> shift` (zero for a shift of 32 or more) for a shift known only
/// at run time (whole bytes first: `shr_bytes_first`).
pub fn shr_u32(value: u32, shift: u8) -> u32 {
    if shift >= 32 {
        return 0;
    }
    shr_bytes_first(value, shift)
}

/// `value / 2^SHIFT`, rounded half up, for a shift known at compile time
/// (byte moves and a few bit steps; `value` at most 2³¹ − 2^(SHIFT−1)).
#[inline(always)]
pub fn round_shift<const SHIFT: u32>(value: i32) -> i32 {
    value.wrapping_add(1 << (SHIFT - 1)) >> SHIFT
}

/// `value²`, saturated at `u32::MAX`: one 16×16 product (a 32-bit
/// `saturating_mul` takes the AVR several 32-bit ones to see the overflow).
pub fn saturating_square(value: u32) -> u32 {
    match u16::try_from(value) {
        Ok(v) => umul(v, v),
        Err(_) => u32::MAX,
    }
}

/// `value` limited to the 31-bit range [−2³⁰, 2³⁰ − 1], where a sum of two
/// stays an `i32`. Decided on the top byte alone, which the AVR tests in a
/// few instructions where a 32-bit clamp compares all four bytes twice.
#[inline]
pub fn saturate_i31(value: i32) -> i32 {
    let top = (value >> 24) as i8;
    if top >= 1 << 6 {
        (1 << 30) - 1
    } else if top < -(1 << 6) {
        -(1 << 30)
    } else {
        value
    }
}

/// `value · 2^SHIFT` (`SHIFT` from 1 to 7), saturated: whether it
/// overflows is decided on the top byte alone, which the AVR tests in a
/// few instructions where `saturating_mul` checks the whole product.
#[inline(always)]
pub fn saturating_shl<const SHIFT: u32>(value: i32) -> i32 {
    const { assert!(SHIFT >= 1 && SHIFT <= 7) };
    let room = 1i8 << (7 - SHIFT);
    let top = (value >> 24) as i8;
    if top >= room {
        i32::MAX
    } else if top < -room {
        i32::MIN
    } else {
        value << SHIFT
    }
}

/// `value` limited to the `i16` range.
#[cfg_attr(target_arch = "avr", inline(never))]
pub fn saturate_i16(value: i32) -> i16 {
    // In range when the top 17 bits agree: the top half is the sign of
    // the low one (one comparison of two bytes pairs on the AVR, where
    // two 32-bit bounds take four bytes each).
    let [_, b1, b2, b3] = value.to_le_bytes();
    let sign = (b1 as i8 >> 7) as u8;
    if b2 == sign && b3 == sign {
        value as i16
    } else if value < 0 {
        i16::MIN
    } else {
        i16::MAX
    }
}

/// `value · 2^−SHIFT` rounded half up to an `i16`, with the rounding error
/// carried to the next call (first-order noise shaping): the sum of the
/// results over any run of calls equals the sum of the exact values to
/// within one unit, so that a slow rotation or a small correction, each
/// step below one unit, still adds up. A value beyond the `i16` range (a
/// long gap between samples) saturates, and the carry is kept below
/// ±2^(SHIFT−1) rather than piling up (so SHIFT may be up to 16). `value` and `carry` stay far from the
/// `i32` limits (the callers' values are below 2³¹ − 2^(SHIFT+1)).
#[inline(always)]
pub fn round_carrying<const SHIFT: u32>(value: i32, carry: &mut i16) -> i16 {
    let total = value.wrapping_add(i32::from(*carry));
    let rounded = round_shift::<SHIFT>(total);
    let bound = ((1u32 << (SHIFT - 1)) - 1) as i16;
    if rounded > i32::from(i16::MAX) {
        *carry = bound;
        i16::MAX
    } else if rounded < i32::from(i16::MIN) {
        *carry = -bound;
        i16::MIN
    } else {
        *carry = total.wrapping_sub(rounded << SHIFT) as i16;
        rounded as i16
    }
}

/// Hand-written AVR code for the products (see the module docs): each is
/// a function of its own in the C calling convention (the first factor in
/// r25…r22 or r25:r24, the second in r21:r20 or r23:r22, the result in
/// r25…r22), written whole in assembly so that there is no glue around the
/// arithmetic. They use only the call-clobbered registers (r18‥r27, r30,
/// r31, r0) and r17, saved on the stack, as a zero; r1 is cleared before
/// they return. Every operand sits in a fixed register, so r1 holds none of
/// them, and `movw` only ever moves the aligned pairs it names.
#[cfg(target_arch = "avr")]
#[allow(unsafe_code)]
mod avr {
    use core::arch::asm;

    /// a · b of the unsigned bytes of a (r25:r24) and b (r23:r22) into
    /// r21…r18, with r26 as zero.
    macro_rules! unsigned_16x16 {
        () => {
            concat!(
                "clr r26\n",
                "mul r24, r22\nmovw r18, r0\n",
                "mul r25, r23\nmovw r20, r0\n",
                "mul r24, r23\nadd r19, r0\nadc r20, r1\nadc r21, r26\n",
                "mul r25, r22\nadd r19, r0\nadc r20, r1\nadc r21, r26\n",
                "clr r1\n",
            )
        };
    }

    /// −2¹⁶·b when a < 0.
    macro_rules! a_negative {
        () => {
            "sbrs r25, 7\nrjmp 1f\nsub r20, r22\nsbc r21, r23\n1:\n"
        };
    }

    /// −2¹⁶·a when b < 0.
    macro_rules! b_negative {
        () => {
            "sbrs r23, 7\nrjmp 2f\nsub r20, r24\nsbc r21, r25\n2:\n"
        };
    }

    /// A product whose factors the asm takes where the C calling convention
    /// puts them, as whole register pairs (r25:r24 and r23:r22, which are
    /// aligned by name, so `movw` on them is right), and whose result it
    /// leaves where that convention returns it (r25…r22): no glue.
    macro_rules! product_16x16 {
        ($name:ident($a:ty, $b:ty) -> $result:ty, $code:expr) => {
            #[inline(never)]
            pub(super) extern "C" fn $name(a: $a, b: $b) -> $result {
                let (low, high): (u16, u16);
                // SAFETY: register-only arithmetic; every register it
                // writes is declared, and r1 is cleared after the `mul`s.
                unsafe {
                    asm!(
                        $code,
                        "movw r22, r18\nmovw r24, r20",
                        inout("r25r24") a => high, inout("r23r22") b => low,
                        out("r18") _, out("r19") _, out("r20") _, out("r21") _, out("r26") _,
                        options(pure, nomem, nostack),
                    );
                }
                ((u32::from(high) << 16) | u32::from(low)) as $result
            }
        };
    }

    product_16x16!(mul(i16, i16) -> i32, concat!(unsigned_16x16!(), a_negative!(), b_negative!()));
    product_16x16!(mul_su(i16, u16) -> i32, concat!(unsigned_16x16!(), a_negative!()));
    product_16x16!(umul(u16, u16) -> u32, unsigned_16x16!());

    /// The top of the 48-bit product of a (r25…r22) and b (r21:r20),
    /// column by column into bytes 1‥5 (r19, r26, r27, r30, r31; within a
    /// column no byte above the next but one has been written yet, so a
    /// carry never travels further, and byte 0 is left out: nothing is
    /// ever added to it, so it cannot change the rest), with r18 as zero;
    /// corrected for a negative a (−2³²·b), then `$signed_b` (for a signed
    /// b), rounded (+2¹⁵, as −(−2¹⁵) on five bytes); the result is bytes
    /// 2‥5.
    macro_rules! wide_16x32 {
        ($signed_b:expr) => {
            concat!(
                "clr r18\nclr r26\nclr r27\nclr r30\nclr r31\n",
                "mul r22, r20\nmov r19, r1\n",
                "mul r22, r21\nadd r19, r0\nadc r26, r1\nadc r27, r18\n",
                "mul r23, r20\nadd r19, r0\nadc r26, r1\nadc r27, r18\n",
                "mul r23, r21\nadd r26, r0\nadc r27, r1\nadc r30, r18\n",
                "mul r24, r20\nadd r26, r0\nadc r27, r1\nadc r30, r18\n",
                "mul r24, r21\nadd r27, r0\nadc r30, r1\nadc r31, r18\n",
                "mul r25, r20\nadd r27, r0\nadc r30, r1\nadc r31, r18\n",
                "mul r25, r21\nadd r30, r0\nadc r31, r1\n",
                "clr r1\n",
                "sbrs r25, 7\nrjmp 1f\nsub r30, r20\nsbc r31, r21\n1:\n",
                $signed_b,
                "subi r19, 0x80\nsbci r26, 0xff\nsbci r27, 0xff\nsbci r30, 0xff\nsbci r31, 0xff\n",
                "movw r22, r26\nmovw r24, r30",
            )
        };
    }

    /// As [`product_16x16`], for a 32-bit `a` (r25:r24 high, r23:r22 low)
    /// and a 16-bit `b` (r21:r20).
    macro_rules! product_32x16 {
        ($name:ident($b:ty), $code:expr) => {
            #[inline(never)]
            pub(super) extern "C" fn $name(a: i32, b: $b) -> i32 {
                let (low, high): (u16, u16);
                // SAFETY: as `product_16x16`.
                unsafe {
                    asm!(
                        $code,
                        inout("r25r24") (a >> 16) as u16 => high,
                        inout("r23r22") a as u16 => low,
                        in("r21r20") b,
                        out("r18") _, out("r19") _, out("r26") _, out("r27") _,
                        out("r30") _, out("r31") _,
                        options(pure, nomem, nostack),
                    );
                }
                ((u32::from(high) << 16) | u32::from(low)) as i32
            }
        };
    }

    /// See `shr_round`: `value` (r25‥r22) shifted right by `shift` − 1
    /// (r20), two bytes, then one byte, then bit by bit, sign-extended;
    /// then once more, the bit shifted out (the carry) added back.
    #[inline(never)]
    pub(super) extern "C" fn shr_round(value: i32, shift: u8) -> i32 {
        let (low, high): (u16, u16);
        // SAFETY: register-only arithmetic on the registers declared.
        unsafe {
            asm!(
                "tst r20\nbreq 9f\ndec r20",
                "cpi r20, 16\nbrlo 1f",
                "movw r22, r24\nlsl r25\nsbc r25, r25\nmov r24, r25\nsubi r20, 16",
                "1:\ncpi r20, 8\nbrlo 2f",
                "mov r22, r23\nmov r23, r24\nmov r24, r25\nlsl r25\nsbc r25, r25\nsubi r20, 8",
                "2:\ntst r20\nbreq 4f",
                "3:\nasr r25\nror r24\nror r23\nror r22\ndec r20\nbrne 3b",
                "4:\nasr r25\nror r24\nror r23\nror r22",
                "clr r20\nadc r22, r20\nadc r23, r20\nadc r24, r20\nadc r25, r20",
                "9:",
                inout("r25r24") (value >> 16) as u16 => high,
                inout("r23r22") value as u16 => low,
                inout("r20") shift => _,
                options(pure, nomem, nostack),
            );
        }
        ((u32::from(high) << 16) | u32::from(low)) as i32
    }

    product_32x16!(mul_hi(u16), wide_16x32!(""));
    product_32x16!(
        mul_hi_signed(i16),
        wide_16x32!(
            "sbrs r21, 7\nrjmp 2f\nsub r26, r22\nsbc r27, r23\nsbc r30, r24\nsbc r31, r25\n2:\n"
        )
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn products_are_exact_at_the_edges() {
        let edges = [
            0i16,
            1,
            -1,
            2,
            i16::MAX,
            i16::MIN,
            i16::MIN + 1,
            0x100,
            -0x100,
            0x7f,
            0x80,
        ];
        for &a in &edges {
            for &b in &edges {
                assert_eq!(mul(a, b), i32::from(a) * i32::from(b));
                assert_eq!(
                    mul_su(a, b as u16),
                    (i64::from(a) * i64::from(b as u16)) as i32
                );
                assert_eq!(
                    umul(a as u16, b as u16),
                    u32::from(a as u16) * u32::from(b as u16)
                );
            }
        }
    }

    #[test]
    fn the_top_of_a_wide_product_rounds_half_up() {
        assert_eq!(mul_hi(1 << 16, 3), 3);
        assert_eq!(mul_hi(1, 0x8000), 1); // ½ rounds up
        assert_eq!(mul_hi(-1, 0x8000), 0); // −½ rounds up to 0
        assert_eq!(mul_hi(-3, 0x8000), -1); // −1½ rounds up to −1
        assert_eq!(mul_hi(i32::MIN, u16::MAX), -2_147_450_880);
        assert_eq!(mul_hi(i32::MAX, u16::MAX), 2_147_450_879);
        assert_eq!(mul_hi_signed(1 << 16, -3), -3);
        assert_eq!(mul_hi_signed(-1, -0x8000), 1); // ½ rounds up
        assert_eq!(mul_hi_signed(1, -0x8000), 0); // −½ rounds up to 0
        assert_eq!(mul_hi_signed(i32::MIN, i16::MIN), 1 << 30);
        assert_eq!(mul_hi_signed(i32::MAX, i16::MIN), -(1 << 30) + 1);
        assert_eq!(shift_by(3, 2), 12);
        assert_eq!(shift_by(-3, -1), -1);
    }

    #[test]
    fn right_shifts_round_half_up() {
        assert_eq!(shr_round(5, 1), 3);
        assert_eq!(shr_round(-5, 1), -2);
        assert_eq!(shr_round(-6, 2), -1);
        assert_eq!(shr_round(i32::MAX, 31), 1);
        assert_eq!(shr_round(i32::MIN, 31), -1);
        assert_eq!(shr_round(7, 0), 7);
    }

    #[test]
    fn carried_rounding_loses_nothing_over_many_steps() {
        let mut carry = 0;
        let steps: i32 = (0..1000)
            .map(|_| i32::from(round_carrying::<14>(300, &mut carry)))
            .sum();
        // 1000 · 300 / 2¹⁴ = 18.31: the steps add up to it.
        assert_eq!(steps, 18);
        assert!(i32::from(carry).abs() <= 1 << 13);
        let mut carry = 0;
        let steps: i32 = (0..1000)
            .map(|_| i32::from(round_carrying::<14>(-300, &mut carry)))
            .sum();
        assert_eq!(steps, -18);
        // Beyond i16 it saturates, and the carry stays bounded.
        let mut carry = 0;
        assert_eq!(round_carrying::<14>(1 << 30, &mut carry), i16::MAX);
        assert_eq!(carry, (1 << 13) - 1);
        assert_eq!(round_carrying::<14>(-(1 << 30), &mut carry), i16::MIN);
        assert_eq!(carry, -((1 << 13) - 1));
        // A shift of 16 keeps its carry in an i16 too.
        let mut carry = 0;
        let steps: i32 = (0..1000)
            .map(|_| i32::from(round_carrying::<16>(40_000, &mut carry)))
            .sum();
        assert_eq!(steps, 610);
        assert!(i32::from(carry).abs() <= 1 << 15);
    }

    #[test]
    fn constant_and_variable_shifts_agree() {
        for v in [
            0,
            1,
            -1,
            5,
            -5,
            12_345_678,
            -12_345_678,
            1 << 30,
            -(1 << 30),
        ] {
            assert_eq!(round_shift::<14>(v), shr_round(v, 14), "{v}");
            assert_eq!(round_shift::<1>(v), shr_round(v, 1), "{v}");
            assert_eq!(round_shift::<25>(v), shr_round(v, 25), "{v}");
        }
        for v in [0u32, 1, 0x8000_0000, u32::MAX, 0x1234_5678] {
            for shift in 0..40u8 {
                assert_eq!(shr_u32(v, shift), v.checked_shr(shift.into()).unwrap_or(0));
            }
        }
    }

    #[test]
    fn the_31_bit_range_and_squares_saturate() {
        for (v, limited) in [
            (0, 0),
            ((1 << 30) - 1, (1 << 30) - 1),
            (1 << 30, (1 << 30) - 1),
            (i32::MAX, (1 << 30) - 1),
            (-(1 << 30), -(1 << 30)),
            (-(1 << 30) - 1, -(1 << 30)),
            (i32::MIN, -(1 << 30)),
            (-12_345, -12_345),
        ] {
            assert_eq!(saturate_i31(v), limited, "{v}");
        }
        assert_eq!(saturating_square(65_535), 65_535 * 65_535);
        assert_eq!(saturating_square(65_536), u32::MAX);
    }

    #[test]
    fn shifts_saturate_as_products_do() {
        let edges = [0, 1 << 24, 1 << 28, 1 << 30, i32::MAX];
        for v in edges
            .iter()
            .flat_map(|&e| {
                [
                    e,
                    -e,
                    e.wrapping_sub(1),
                    (-e).wrapping_sub(1),
                    e.wrapping_add(1),
                ]
            })
            .chain([i32::MIN, 12_345_678, -12_345_678])
        {
            assert_eq!(saturating_shl::<3>(v), v.saturating_mul(8), "{v}");
            assert_eq!(saturating_shl::<1>(v), v.saturating_mul(2), "{v}");
            assert_eq!(saturating_shl::<7>(v), v.saturating_mul(128), "{v}");
        }
    }

    #[test]
    fn the_i16_range_saturates_on_the_top_bytes() {
        let clamp = |v: i32| v.clamp(i16::MIN.into(), i16::MAX.into()) as i16;
        let edges = [i16::MIN, i16::MAX].map(i32::from);
        for v in (-70_000..70_000)
            .chain(edges.iter().flat_map(|&e| e - 3..e + 3))
            .chain((0..32).flat_map(|bit| {
                [
                    1 << bit,
                    (1i32 << bit).wrapping_neg(),
                    (1i32 << bit).wrapping_sub(1),
                    !(1 << bit),
                ]
            }))
            .chain([i32::MIN, i32::MAX, 0x0001_8000, -0x0001_8000, 0x7fff_0000])
        {
            assert_eq!(saturate_i16(v), clamp(v), "{v}");
        }
    }
}
