//! The AVR assembly of translation's fixed-point kernels, each the same
//! bits as the Rust beside it in the parent module (see the attitude
//! kernels, `crate::attitude`, for the conventions).
#![allow(unsafe_code)]

use crate::fixed::asm::{
    add4, add4_saturating, gain_of, limit_i31, mul_hi_signed_subroutine, mul_set, mul_wide, sub4,
    whole_lsb_subroutine,
};
use core::arch::asm;

/// See `Fixed::turn_back`: `world −= Γ × world` for the offset Γ
/// ([i32; 2], 2⁻³⁰ rad), the world ([i32; 3]) in place. Subroutines inside
/// the block, each called where Rust called its twin: `50`, the world
/// component at Z+ (2⁻¹⁴ LSB) rounded to whole LSB and saturated to an
/// i16, into r25:r24 (r20, r22, r23 scratch); `60`, `mul_hi_signed` (see
/// `mul_hi_signed_subroutine`); `70`, `saturate_i31` of r27‥r24.
#[inline(never)]
pub(super) extern "C" fn turn_back(world: &mut [i32; 3], offset: &[i32; 2]) {
    // SAFETY: reads `offset`, reads and writes `world`; every register it
    // writes is declared, r1 is cleared at the end; the subroutine calls
    // use two bytes of stack.
    unsafe {
        asm!(
            "movw r30, r24\nmovw r26, r22\nclr r18",
            // gx in r5‥r2, gy in r9‥r6; the reading in r11:r10, r13:r12, r15:r14
            "ld r2, X+\nld r3, X+\nld r4, X+\nld r5, X+",
            "ld r6, X+\nld r7, X+\nld r8, X+\nld r9, X+",
            "rcall 50f\nmovw r10, r24\nrcall 50f\nmovw r12, r24\nrcall 50f\nmovw r14, r24",
            "sbiw r30, 12",
            // x −= gy·az
            "movw r24, r6\nmovw r26, r8\nmovw r16, r14\nrcall 60f",
            "ld r24, Z\nldd r25, Z+1\nldd r26, Z+2\nldd r27, Z+3",
            sub4!(r24 r25 r26 r27 -= r20 r21 r22 r23),
            "rcall 70f\nst Z+, r24\nst Z+, r25\nst Z+, r26\nst Z+, r27",
            // y += gx·az
            "movw r24, r2\nmovw r26, r4\nrcall 60f",
            "ld r24, Z\nldd r25, Z+1\nldd r26, Z+2\nldd r27, Z+3",
            add4!(r24 r25 r26 r27 += r20 r21 r22 r23),
            "rcall 70f\nst Z+, r24\nst Z+, r25\nst Z+, r26\nst Z+, r27",
            // z += gy·ax − gx·ay
            "movw r24, r6\nmovw r26, r8\nmovw r16, r10\nrcall 60f",
            "movw r6, r20\nmovw r8, r22",
            "movw r24, r2\nmovw r26, r4\nmovw r16, r12\nrcall 60f",
            sub4!(r6 r7 r8 r9 -= r20 r21 r22 r23),
            "ld r24, Z\nldd r25, Z+1\nldd r26, Z+2\nldd r27, Z+3",
            add4!(r24 r25 r26 r27 += r6 r7 r8 r9),
            "rcall 70f\nst Z+, r24\nst Z+, r25\nst Z+, r26\nst Z+, r27",
            "rjmp 99f",
            // 70: r27‥r24 limited to 31 bits
            "70:",
            limit_i31!(r24 r25 r26 r27),
            "ret",
            whole_lsb_subroutine!(),
            mul_hi_signed_subroutine!(),
            "99:\nclr r1",
            inout("r25r24") world => _,
            inout("r23r22") offset => _,
            out("r2") _, out("r3") _, out("r4") _, out("r5") _, out("r6") _, out("r7") _,
            out("r8") _, out("r9") _, out("r10") _, out("r11") _, out("r12") _, out("r13") _,
            out("r14") _, out("r15") _, out("r16") _, out("r17") _, out("r18") _, out("r19") _,
            out("r20") _, out("r21") _, out("r26") _, out("r27") _, out("r30") _, out("r31") _,
        );
    }
}

/// One axis of `separate`: accel (X, advanced) −= gravity (Z+), the
/// square of it in 2⁻⁴ LSB, saturated to an i16, added to r6‥r9.
macro_rules! separate_axis {
    () => {
        concat!(
            "ld r10, X+\nld r11, X+\nld r12, X+\nld r13, X+\n",
            "ld r16, Z+\nld r17, Z+\nld r18, Z+\nld r19, Z+\n",
            sub4!(r10 r11 r12 r13 -= r16 r17 r18 r19),
            "st -X, r13\nst -X, r12\nst -X, r11\nst -X, r10\nadiw r26, 4\n",
            // (a + 2⁹) / 2¹⁰ as 24 bits in r19:r18:r17.
            "movw r16, r10\nmovw r18, r12\n",
            "subi r17, 0xfe\nsbci r18, 0xff\nsbci r19, 0xff\n",
            "asr r19\nror r18\nror r17\nasr r19\nror r18\nror r17\n",
            // Saturated to i16 in r17:r16: r19 must be r18's sign.
            "mov r16, r18\nlsl r16\nsbc r16, r16\ncp r16, r19\n",
            "mov r16, r17\nmov r17, r18\nbreq 1f\n",
            "ldi r16, 0xff\nldi r17, 0x7f\nsbrs r19, 7\nrjmp 1f\nldi r16, 0\nldi r17, 0x80\n",
            "1:\n",
            mul_set!(r20 r21 r22 r23 = r16 r17 * r16 r17, r15),
            add4!(r6 r7 r8 r9 += r20 r21 r22 r23),
        )
    };
}

/// See `Fixed::separate`: `accel −= gravity` in place; whether the sum of
/// the squares (2⁻⁴ LSB) is at most `threshold`.
#[inline(never)]
pub(super) extern "C" fn separate(
    accel: &mut [i32; 3],
    gravity: &[i32; 3],
    threshold: u32,
) -> bool {
    let at_most: u8;
    let [t0, t1, t2, t3] = threshold.to_le_bytes();
    // SAFETY: reads and writes `accel`, reads `gravity`; every register it
    // writes is declared, r1 is cleared at the end.
    unsafe {
        asm!(
            "clr r15\nclr r6\nclr r7\nclr r8\nclr r9\nldi r24, 3\n20:",
            separate_axis!(),
            "dec r24\nbreq 21f\nrjmp 20b\n21:",
            // threshold − sum borrows when the sum is larger.
            "ldi r24, 1\ncp r2, r6\ncpc r3, r7\ncpc r4, r8\ncpc r5, r9\nbrcc 1f\nclr r24\n1:",
            "clr r1",
            inout("r27r26") accel => _,
            inout("r31r30") gravity => _,
            in("r2") t0, in("r3") t1, in("r4") t2, in("r5") t3,
            out("r6") _, out("r7") _, out("r8") _, out("r9") _, out("r10") _, out("r11") _,
            out("r12") _, out("r13") _, out("r15") _, out("r16") _, out("r17") _, out("r18") _,
            out("r19") _, out("r20") _, out("r21") _, out("r22") _, out("r23") _,
            out("r24") at_most,
            options(nostack),
        );
    }
    at_most != 0
}

/// One axis of `integrate`: linear (X+), velocity (at r9:r8, advanced),
/// displacement (at r11:r10, advanced); dt in r13:r12, stop in r14, zero
/// in r7.
macro_rules! integrate_axis {
    () => {
        concat!(
            "ld r16, X+\nld r17, X+\nld r18, X+\nld r19, X+\n",
            "movw r30, r8\nld r20, Z\nldd r21, Z+1\nldd r22, Z+2\nldd r23, Z+3\n",
            "tst r14\nbreq 3f\n",
            "clr r20\nclr r21\nclr r22\nclr r23\nrjmp 4f\n",
            "3:\n",
            // v += (l·dt + 2²³) / 2²⁴: bytes 3‥5 after the rounding, sign-extended.
            mul_wide!(r2 r3 r4 r5 r6 = r16 r17 r18 r19 * r12 r13, r7),
            "ldi r24, 0x80\nadd r3, r24\nadc r4, r7\nadc r5, r7\nadc r6, r7\n",
            "clr r24\nsbrc r6, 7\ncom r24\n",
            add4_saturating!(r20 r21 r22 r23 += r4 r5 r6 r24),
            "4:\n",
            "st Z+, r20\nst Z+, r21\nst Z+, r22\nst Z+, r23\nmovw r8, r30\n",
            // d += (v·dt + 2¹⁹) / 2²⁰: bytes 2‥5 after the rounding, over 2⁴.
            mul_wide!(r2 r3 r4 r5 r6 = r20 r21 r22 r23 * r12 r13, r7),
            "ldi r24, 0x08\nadd r3, r24\nadc r4, r7\nadc r5, r7\nadc r6, r7\n",
            "asr r6\nror r5\nror r4\nror r3\nasr r6\nror r5\nror r4\nror r3\n",
            "asr r6\nror r5\nror r4\nror r3\nasr r6\nror r5\nror r4\nror r3\n",
            "movw r30, r10\nld r16, Z\nldd r17, Z+1\nldd r18, Z+2\nldd r19, Z+3\n",
            add4_saturating!(r16 r17 r18 r19 += r3 r4 r5 r6),
            "st Z+, r16\nst Z+, r17\nst Z+, r18\nst Z+, r19\nmovw r10, r30\n",
        )
    };
}

/// See `Fixed::integrate`: velocity and displacement, each [i32; 3], by
/// `linear` ([i32; 3]) over `dt_us`; the velocity zero when `stop`.
#[inline(never)]
pub(super) extern "C" fn integrate(
    velocity: &mut [i32; 3],
    displacement: &mut [i32; 3],
    linear: &[i32; 3],
    dt_us: u16,
    stop: bool,
) {
    // SAFETY: reads `linear`, reads and writes `velocity` and
    // `displacement`; every register it writes is declared, r1 is cleared
    // at the end.
    unsafe {
        asm!(
            "clr r7\nldi r25, 3\n20:",
            integrate_axis!(),
            "dec r25\nbreq 21f\nrjmp 20b\n21:",
            "clr r1",
            inout("r9r8") velocity => _,
            inout("r11r10") displacement => _,
            inout("r27r26") linear => _,
            in("r13r12") dt_us,
            in("r14") u8::from(stop),
            out("r2") _, out("r3") _, out("r4") _, out("r5") _, out("r6") _, out("r7") _,
            out("r16") _, out("r17") _, out("r18") _, out("r19") _, out("r20") _, out("r21") _,
            out("r22") _, out("r23") _, out("r24") _, out("r25") _, out("r30") _, out("r31") _,
            options(nostack),
        );
    }
}

/// One axis of `low_pass`: value (Z, advanced) += gain.of(target (X+) −
/// value), the gain's mantissa in r7:r6 and its bytes in r8; r9 is zero.
macro_rules! low_pass_axis {
    () => {
        concat!(
            "ld r16, X+\nld r17, X+\nld r18, X+\nld r19, X+\n",
            "ld r12, Z\nldd r13, Z+1\nldd r14, Z+2\nldd r15, Z+3\n",
            sub4!(r16 r17 r18 r19 -= r12 r13 r14 r15),
            gain_of!(),
            add4!(r12 r13 r14 r15 += r21 r22 r23 r24),
            "st Z+, r12\nst Z+, r13\nst Z+, r14\nst Z+, r15\n",
        )
    };
}

/// See `Fixed::low_pass`: `value += gain.of(target − value)` for each of
/// the three ([i32; 3]), the gain as its mantissa and whole bytes.
#[inline(never)]
pub(super) extern "C" fn low_pass(
    value: &mut [i32; 3],
    target: &[i32; 3],
    mantissa: u16,
    bytes: u8,
) {
    // SAFETY: reads `target`, reads and writes `value`; every register it
    // writes is declared, r1 is cleared at the end.
    unsafe {
        asm!(
            "clr r9\nldi r25, 3\n20:",
            low_pass_axis!(),
            "dec r25\nbreq 21f\nrjmp 20b\n21:",
            "clr r1",
            inout("r31r30") value => _,
            inout("r27r26") target => _,
            in("r7r6") mantissa,
            in("r8") bytes,
            out("r9") _, out("r12") _, out("r13") _, out("r14") _, out("r15") _,
            out("r16") _, out("r17") _, out("r18") _, out("r19") _, out("r20") _, out("r21") _,
            out("r22") _, out("r23") _, out("r24") _, out("r25") _,
            options(nostack),
        );
    }
}
