//! The AVR assembly of the quaternion estimator's fixed-point step, the
//! same bits as the Rust beside it in the parent module (see the attitude
//! kernels, `crate::attitude`, for the conventions).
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
            // c = gain.of(u) · 2⁴, saturated on its top byte
            "movw r16, r2\nmovw r18, r4\nrcall 90f",
            "cpi r24, 0x08\nbrlt 15f\nldi r21, 0xff\nldi r22, 0xff\nldi r23, 0xff\nldi r24, 0x7f\nrjmp 17f",
            "15:\ncpi r24, 0xf8\nbrge 16f\nldi r21, 0\nldi r22, 0\nldi r23, 0\nldi r24, 0x80\nrjmp 17f",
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
