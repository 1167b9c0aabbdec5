//! The AVR assembly of the quaternion estimator's fixed-point kernels (its
//! step and its rest), the same bits as the Rust beside them in the parent
//! module (see the attitude kernels, `crate::attitude`, for the conventions).
#![allow(unsafe_code)]

use crate::fixed::asm::{add4, gain_of, limit_i31, mul_wide, shl4, sub4, whole_lsb_subroutine};
use core::arch::asm;

/// See `Fixed::filter`: the world reading ([i32; 3]) and the filtered
/// force ([i32; 2], in place) → `correction` ([i32; 2], all of it
/// written), for the scale `per_g` and the gain (its mantissa and whole
/// bytes). Subroutines inside the block: `50`, `whole_lsb` (see
/// `whole_lsb_subroutine`); `80`, one component, from the reading in whole
/// LSB (r25:r24, negated when T is set), the filtered value at X+ and the
/// correction at r13:r12 (both advanced); `90`, `Gain::of` (see `gain_of`).
#[inline(never)]
pub(super) extern "C" fn filter(
    filtered: &mut [i32; 2],
    world: &[i32; 3],
    per_g: u16,
    mantissa: u16,
    bytes: u8,
    correction: *mut [i32; 2],
) {
    // SAFETY: reads the world reading, reads and writes `filtered`, writes
    // the 8 bytes of `correction`; every register it writes is declared, r1
    // is cleared at the end; the subroutine calls use four bytes of stack.
    unsafe {
        asm!(
            "clr r9",
            // a_w,x in r15:r14, a_w,y in r25:r24, in whole LSB
            "rcall 50f\nmovw r14, r24\nrcall 50f",
            // h = (a_w,y, −a_w,x) · per_g
            "clt\nrcall 80f\nmovw r24, r14\nset\nrcall 80f",
            "rjmp 99f",
            whole_lsb_subroutine!(),
            "80:",
            // p = reading · per_g (signed · unsigned) into r19‥r16
            "mul r24, r10\nmovw r16, r0\nmul r25, r11\nmovw r18, r0",
            "mul r24, r11\nadd r17, r0\nadc r18, r1\nadc r19, r9",
            "mul r25, r10\nadd r17, r0\nadc r18, r1\nadc r19, r9",
            "sbrs r25, 7\nrjmp 11f\nsub r18, r10\nsbc r19, r11\n11:",
            // negated for the second component
            "brtc 12f\ncom r19\ncom r18\ncom r17\nneg r16\nsbci r17, 0xff\nsbci r18, 0xff\nsbci r19, 0xff\n12:",
            // h limited to 31 bits
            limit_i31!(r16 r17 r18 r19),
            // u += gain.of(h − u), u (X+) in r5‥r2, stored back
            "ld r2, X+\nld r3, X+\nld r4, X+\nld r5, X+",
            sub4!(r16 r17 r18 r19 -= r2 r3 r4 r5),
            "rcall 90f",
            add4!(r2 r3 r4 r5 += r21 r22 r23 r24),
            "st -X, r5\nst -X, r4\nst -X, r3\nst -X, r2\nadiw r26, 4",
            // c = gain.of(u) · 2⁴, limited to 31 bits on its top byte
            "movw r16, r2\nmovw r18, r4\nrcall 90f",
            "cpi r24, 0x04\nbrlt 15f\nldi r21, 0xff\nldi r22, 0xff\nldi r23, 0xff\nldi r24, 0x3f\nrjmp 17f",
            "15:\ncpi r24, 0xfc\nbrge 16f\nldi r21, 0\nldi r22, 0\nldi r23, 0\nldi r24, 0xc0\nrjmp 17f",
            "16:",
            shl4!(r21 r22 r23 r24),
            shl4!(r21 r22 r23 r24),
            shl4!(r21 r22 r23 r24),
            shl4!(r21 r22 r23 r24),
            "17:\nmovw r30, r12\nst Z+, r21\nst Z+, r22\nst Z+, r23\nst Z+, r24\nmovw r12, r30\nret",
            "90:",
            gain_of!(),
            "ret",
            "99:\nclr r1",
            inout("r27r26") filtered => _,
            inout("r31r30") world => _,
            in("r11r10") per_g,
            in("r7r6") mantissa,
            in("r8") bytes,
            inout("r13r12") correction => _,
            out("r2") _, out("r3") _, out("r4") _, out("r5") _, out("r9") _,
            out("r14") _, out("r15") _, out("r16") _, out("r17") _, out("r18") _, out("r19") _,
            out("r20") _, out("r21") _, out("r22") _, out("r23") _, out("r24") _, out("r25") _,
        );
    }
}

/// The residual rate of one axis: the reading (X+, 2⁻⁸ LSB) less the bias
/// (at Z, 2⁻¹⁶ LSB, kept in r5‥r2) rounded to 2⁻⁸, `g − (b + 2⁷) / 2⁸`,
/// into r19‥r16; r20‥r23 scratch.
macro_rules! residual {
    () => {
        concat!(
            "ld r16, X+\nld r17, X+\nld r18, X+\nld r19, X+\n",
            "ld r2, Z\nldd r3, Z+1\nldd r4, Z+2\nldd r5, Z+3\n",
            "movw r20, r2\nmovw r22, r4\n",
            "subi r20, 0x80\nsbci r21, 0xff\nsbci r22, 0xff\nsbci r23, 0xff\n",
            "clr r20\nsbrc r23, 7\ncom r20\n",
            "sub r16, r21\nsbc r17, r22\nsbc r18, r23\nsbc r19, r20\n",
        )
    };
}

/// See `Fixed::is_still`: whether every axis of the residual rate of the
/// reading ([i32; 3]) and the bias ([i32; 3]) is within `limit` (≥ 0).
#[inline(never)]
pub(super) extern "C" fn is_still(gyro_q8: &[i32; 3], bias: &[i32; 3], limit: i32) -> bool {
    let still: u8;
    let [l0, l1, l2, l3] = limit.to_le_bytes();
    // SAFETY: reads the reading and the bias; every register it writes is
    // declared.
    unsafe {
        asm!(
            "ldi r24, 0\nldi r25, 3\n20:",
            residual!(),
            "adiw r30, 4",
            // |r| ≤ limit, both unsigned once r is made positive
            "sbrs r19, 7\nrjmp 11f",
            "com r19\ncom r18\ncom r17\nneg r16\nsbci r17, 0xff\nsbci r18, 0xff\nsbci r19, 0xff",
            "11:\ncp r10, r16\ncpc r11, r17\ncpc r12, r18\ncpc r13, r19\nbrcs 99f",
            "dec r25\nbrne 20b",
            "ldi r24, 1",
            "99:",
            inout("r27r26") gyro_q8 => _,
            inout("r31r30") bias => _,
            in("r10") l0, in("r11") l1, in("r12") l2, in("r13") l3,
            out("r24") still,
            out("r2") _, out("r3") _, out("r4") _, out("r5") _,
            out("r16") _, out("r17") _, out("r18") _, out("r19") _,
            out("r20") _, out("r21") _, out("r22") _, out("r23") _, out("r25") _,
            options(nostack, readonly),
        );
    }
    still != 0
}

/// See `Fixed::follow_rate`: for each axis, the residual rate limited to
/// ±2²², times 2⁸, over 2ᵏ rounded half up (the last bit out added back;
/// for k ≥ 8, over 2ᵏ⁻⁸ alone: k is 9 at the default 3 s and 200 Hz), added
/// to the bias ([i32; 3], in place), limited to 31 bits.
#[inline(never)]
pub(super) extern "C" fn follow_rate(bias: &mut [i32; 3], gyro_q8: &[i32; 3], k: u8) {
    // SAFETY: reads the reading, reads and writes the bias; every register
    // it writes is declared.
    unsafe {
        asm!(
            "clr r9\nldi r25, 3\n20:",
            residual!(),
            // within [−2²², 2²²]
            "ldi r20, 0\ncp r20, r16\ncpc r20, r17\nldi r20, 0x40\ncpc r20, r18\nldi r20, 0\ncpc r20, r19\nbrge 11f",
            "ldi r16, 0\nldi r17, 0\nldi r18, 0x40\nldi r19, 0\nrjmp 12f",
            "11:\ncpi r16, 0\nldi r20, 0\ncpc r17, r20\nldi r20, 0xc0\ncpc r18, r20\nldi r20, 0xff\ncpc r19, r20\nbrge 12f",
            "ldi r16, 0\nldi r17, 0\nldi r18, 0xc0\nldi r19, 0xff",
            // times 2⁸, over 2ᵏ: from k = 8 on, over 2ᵏ⁻⁸ (the same bits
            // shifted out, the last of them the same)
            "12:\nmov r20, r8\nsubi r20, 8\nbrcs 16f\nbreq 14f\nrjmp 13f",
            "16:\nmov r19, r18\nmov r18, r17\nmov r17, r16\nclr r16",
            "mov r20, r8\ntst r20\nbreq 14f",
            "13:\nasr r19\nror r18\nror r17\nror r16\ndec r20\nbrne 13b",
            "adc r16, r9\nadc r17, r9\nadc r18, r9\nadc r19, r9",
            // added to the bias, limited
            "14:",
            add4!(r16 r17 r18 r19 += r2 r3 r4 r5),
            limit_i31!(r16 r17 r18 r19),
            "st Z+, r16\nst Z+, r17\nst Z+, r18\nst Z+, r19",
            "dec r25\nbreq 21f\nrjmp 20b\n21:",
            inout("r31r30") bias => _,
            inout("r27r26") gyro_q8 => _,
            in("r8") k,
            out("r2") _, out("r3") _, out("r4") _, out("r5") _, out("r9") _,
            out("r16") _, out("r17") _, out("r18") _, out("r19") _, out("r20") _,
            out("r21") _, out("r22") _, out("r23") _, out("r25") _,
            options(nostack),
        );
    }
}
