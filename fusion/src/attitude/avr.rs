//! The AVR assembly of attitude's fixed-point kernels, each the same bits
//! as the Rust beside it in the parent module (`host-tool --test
//! chip_pipeline` runs both). A kernel is one `extern "C"` function whose
//! body is a single `asm!` block on the registers the C calling convention
//! passes its pointers in, so that the compiler adds nothing but the
//! saving of the call-saved registers it clobbers.
#![allow(unsafe_code)]

use super::FixedFrame;
use crate::fixed::asm::{
    add4, copy4, limit_i31, mul_add, mul_hi_signed_subroutine, mul_set, mul_sub, mul_wide, shl4,
    sub4,
};
use core::arch::asm;

/// r24‥r27 (a sum of products in 2⁻²⁸) doubled into 2⁻¹⁴ and rounded:
/// (8t + 2¹⁵) / 2¹⁶, the result in r27:r26.
macro_rules! twice_q14 {
    () => {
        concat!(
            shl4!(r24 r25 r26 r27),
            shl4!(r24 r25 r26 r27),
            shl4!(r24 r25 r26 r27),
            "subi r25, 0x80\nsbci r26, 0xff\nsbci r27, 0xff\n",
        )
    };
}

/// One matrix entry from r24‥r27 into the frame (Z) at `offset`, by the
/// kernel's subroutine `70` (twice into 2⁻¹⁴, in r27:r26).
macro_rules! store_twice {
    ($offset:literal) => {
        concat!(
            "rcall 70f\n",
            "std Z+",
            $offset,
            ", r26\n",
            "std Z+",
            $offset,
            "+1, r27\n",
        )
    };
}

/// A diagonal entry, 2¹⁴ − twice(r24‥r27) with the rounding carried (the
/// carry at r13:r12, advanced), into the frame (r11:r10) at `offset`: the
/// kernel's subroutine `71` leaves it in r25:r24 with Z at the frame.
/// r0, r1 and r15 are scratch (no product runs meanwhile).
macro_rules! store_diagonal {
    ($offset:literal) => {
        concat!(
            "rcall 71f\n",
            "std Z+",
            $offset,
            ", r24\n",
            "std Z+",
            $offset,
            "+1, r25\n",
        )
    };
}

/// The body of `store_diagonal` (subroutine `71`).
macro_rules! diagonal_entry {
    () => {
        concat!(
            shl4!(r24 r25 r26 r27),
            shl4!(r24 r25 r26 r27),
            shl4!(r24 r25 r26 r27),
            "movw r30, r12\nld r0, Z\nldd r15, Z+1\n",
            "clr r1\nsbrc r15, 7\ncom r1\n",
            "add r24, r0\nadc r25, r15\nadc r26, r1\nadc r27, r1\n",
            "subi r25, 0x80\nsbci r26, 0xff\nsbci r27, 0xff\n",
            "st Z+, r24\nsubi r25, 0x80\nst Z+, r25\nmovw r12, r30\n",
            "ldi r24, 0\nldi r25, 0x40\nsub r24, r26\nsbc r25, r27\n",
            "movw r30, r10\n",
        )
    };
}

/// One component of the quaternion's 16-bit copy: q (Z+, 4 bytes) plus
/// the carry (X, 2 bytes) plus 2¹⁵; its top half into the aligned pair at
/// `$low` (from r5:r4, where the kernel's subroutine `72` leaves it), the
/// low half less 2¹⁵ back to the carry. r24 holds 0x80, r14 zero.
macro_rules! copy_component {
    ($low:ident) => {
        concat!("rcall 72f\nmovw ", stringify!($low), ", r4\n")
    };
}

/// The body of `copy_component` (subroutine `72`).
macro_rules! component_copy {
    () => {
        concat!(
            "ld r2, Z+\nld r3, Z+\nld r4, Z+\nld r5, Z+\n",
            "ld r6, X+\nld r7, X+\n",
            "clr r8\nsbrc r7, 7\ncom r8\n",
            "add r2, r6\nadc r3, r7\nadc r4, r8\nadc r5, r8\n",
            "add r3, r24\nadc r4, r14\nadc r5, r14\n",
            "eor r3, r24\n",
            "st -X, r3\nst -X, r2\nadiw r26, 2\n",
        )
    };
}

/// See `Fixed::frame`: `q` ([i32; 4]), the copy's `carry` ([i16; 4]) and
/// the diagonal's (`diagonal`, [i16; 3]) → `frame`, every field of it
/// written.
#[inline(never)]
pub(super) extern "C" fn frame(
    q: &[i32; 4],
    carry: &mut [i16; 4],
    frame: *mut FixedFrame,
    diagonal: &mut [i16; 3],
) {
    // SAFETY: reads `q` and the carries, writes the carries and the 30
    // bytes of `frame` (valid for writes: the caller's uninitialised
    // frame); every register it writes is declared, r1 is cleared at the
    // end; the subroutine calls use two bytes of stack.
    unsafe {
        asm!(
            "movw r30, r24\nmovw r26, r22\nmovw r10, r20\nmovw r12, r18",
            "clr r14\nldi r24, 0x80",
            copy_component!(r16),
            copy_component!(r18),
            copy_component!(r20),
            copy_component!(r22),
            "movw r30, r10",
            "std Z+0, r16\nstd Z+1, r17\nstd Z+2, r18\nstd Z+3, r19",
            "std Z+4, r20\nstd Z+5, r21\nstd Z+6, r22\nstd Z+7, r23",
            // xx, yy; zz into each sum that needs it
            mul_set!(r2 r3 r4 r5 = r18 r19 * r18 r19, r14),
            mul_set!(r6 r7 r8 r9 = r20 r21 * r20 r21, r14),
            // r00 = 1 − 2(yy + zz), r11 = 1 − 2(xx + zz), r22 = 1 − 2(xx + yy)
            copy4!(r24 r25 r26 r27 = r6 r7 r8 r9),
            mul_add!(r24 r25 r26 r27 += r22 r23 * r22 r23, r14),
            store_diagonal!("8"),
            copy4!(r24 r25 r26 r27 = r2 r3 r4 r5),
            mul_add!(r24 r25 r26 r27 += r22 r23 * r22 r23, r14),
            store_diagonal!("16"),
            copy4!(r24 r25 r26 r27 = r2 r3 r4 r5),
            add4!(r24 r25 r26 r27 += r6 r7 r8 r9),
            store_diagonal!("24"),
            // 1 − |q|² = 2²⁸ − (ww + xx + yy + zz)
            mul_set!(r24 r25 r26 r27 = r16 r17 * r16 r17, r14),
            add4!(r24 r25 r26 r27 += r2 r3 r4 r5),
            add4!(r24 r25 r26 r27 += r6 r7 r8 r9),
            mul_add!(r24 r25 r26 r27 += r22 r23 * r22 r23, r14),
            "com r24\ncom r25\ncom r26\ncom r27",
            "subi r24, 0xff\nsbci r25, 0xff\nsbci r26, 0xff\nsbci r27, 0xff",
            "subi r27, 0xf0",
            "std Z+26, r24\nstd Z+27, r25\nstd Z+28, r26\nstd Z+29, r27",
            // r01 = 2(xy − wz), r10 = 2(xy + wz)
            mul_set!(r2 r3 r4 r5 = r18 r19 * r20 r21, r14),
            mul_set!(r6 r7 r8 r9 = r16 r17 * r22 r23, r14),
            copy4!(r24 r25 r26 r27 = r2 r3 r4 r5),
            sub4!(r24 r25 r26 r27 -= r6 r7 r8 r9),
            store_twice!("10"),
            copy4!(r24 r25 r26 r27 = r2 r3 r4 r5),
            add4!(r24 r25 r26 r27 += r6 r7 r8 r9),
            store_twice!("14"),
            // r02 = 2(xz + wy), r20 = 2(xz − wy)
            mul_set!(r2 r3 r4 r5 = r18 r19 * r22 r23, r14),
            mul_set!(r6 r7 r8 r9 = r16 r17 * r20 r21, r14),
            copy4!(r24 r25 r26 r27 = r2 r3 r4 r5),
            add4!(r24 r25 r26 r27 += r6 r7 r8 r9),
            store_twice!("12"),
            copy4!(r24 r25 r26 r27 = r2 r3 r4 r5),
            sub4!(r24 r25 r26 r27 -= r6 r7 r8 r9),
            store_twice!("20"),
            // r12 = 2(yz − wx), r21 = 2(yz + wx)
            mul_set!(r2 r3 r4 r5 = r20 r21 * r22 r23, r14),
            mul_set!(r6 r7 r8 r9 = r16 r17 * r18 r19, r14),
            copy4!(r24 r25 r26 r27 = r2 r3 r4 r5),
            sub4!(r24 r25 r26 r27 -= r6 r7 r8 r9),
            store_twice!("18"),
            copy4!(r24 r25 r26 r27 = r2 r3 r4 r5),
            add4!(r24 r25 r26 r27 += r6 r7 r8 r9),
            store_twice!("22"),
            "rjmp 99f",
            // the subroutines
            "70:",
            twice_q14!(),
            "ret\n71:",
            diagonal_entry!(),
            "ret\n72:",
            component_copy!(),
            "ret\n99:",
            "clr r1",
            inout("r25r24") q => _,
            inout("r23r22") carry => _,
            inout("r21r20") frame => _,
            inout("r19r18") diagonal => _,
            out("r2") _, out("r3") _, out("r4") _, out("r5") _, out("r6") _, out("r7") _,
            out("r8") _, out("r9") _, out("r10") _, out("r11") _, out("r12") _, out("r13") _,
            out("r14") _, out("r15") _, out("r16") _, out("r17") _,
            out("r26") _, out("r27") _, out("r30") _, out("r31") _,
        );
    }
}

/// One row of R·a (a in r16‥r21, the row at Z+, three i16) into the world
/// (X+, four bytes), summed in r2‥r5.
macro_rules! world_row {
    () => {
        concat!(
            "ld r22, Z+\nld r23, Z+\n",
            mul_set!(r2 r3 r4 r5 = r22 r23 * r16 r17, r14),
            "ld r22, Z+\nld r23, Z+\n",
            mul_add!(r2 r3 r4 r5 += r22 r23 * r18 r19, r14),
            "ld r22, Z+\nld r23, Z+\n",
            mul_add!(r2 r3 r4 r5 += r22 r23 * r20 r21, r14),
            "st X+, r2\nst X+, r3\nst X+, r4\nst X+, r5\n",
        )
    };
}

/// See `Fixed::to_world`: the frame's matrix and the reading ([i16; 3]) →
/// `world` ([i32; 3], all of it written).
#[inline(never)]
pub(super) extern "C" fn to_world(frame: &FixedFrame, accel: &[i16; 3], world: *mut [i32; 3]) {
    // SAFETY: reads the frame and the reading, writes the 12 bytes of
    // `world`; every register it writes is declared, r1 is cleared at the
    // end.
    unsafe {
        asm!(
            "clr r14",
            "ld r16, X+\nld r17, X+\nld r18, X+\nld r19, X+\nld r20, X+\nld r21, X+",
            "adiw r30, 8\nmovw r26, r24\nldi r24, 3\n20:",
            world_row!(),
            "dec r24\nbreq 21f\nrjmp 20b\n21:",
            "clr r1",
            inout("r31r30") frame => _,
            inout("r27r26") accel => _,
            inout("r25r24") world => _,
            out("r2") _, out("r3") _, out("r4") _, out("r5") _, out("r14") _,
            out("r16") _, out("r17") _, out("r18") _, out("r19") _, out("r20") _, out("r21") _,
            out("r22") _, out("r23") _,
            options(nostack),
        );
    }
}

/// See `Fixed::rotate`: the world correction (2⁻³⁰ rad) rounded to 2⁻¹⁵
/// with its carry (`round_carrying::<15>`, by the kernel's subroutine
/// `40`), taken to the body by the frame's first two rows and added to the
/// step ([i32; 3]), each component limited to ±2²⁸ (`limit_step`).
#[inline(never)]
pub(super) extern "C" fn fold_correction(
    step: &mut [i32; 3],
    frame: &FixedFrame,
    correction: &[i32; 2],
    carry: &mut [i16; 2],
) {
    // SAFETY: reads the frame's first two rows and the correction, reads
    // and writes `step` and the carries; every register it writes is
    // declared, r1 is cleared at the end; the subroutine calls use two
    // bytes of stack.
    unsafe {
        asm!(
            // cx in r21:r20, cy in r19:r18
            "movw r26, r20\nmovw r30, r18",
            "rcall 40f\nmovw r14, r16\nrcall 40f\nmovw r18, r16\nmovw r20, r14",
            "movw r26, r24\nmovw r30, r22\nadiw r30, 8\nclr r10\nldi r24, 3\n20:",
            // r15‥r12 = R[0][i]·cx + R[1][i]·cy (the rows at Z+0 and Z+6)
            "ld r16, Z\nldd r17, Z+1\nldd r22, Z+6\nldd r23, Z+7\nadiw r30, 2",
            mul_set!(r12 r13 r14 r15 = r16 r17 * r20 r21, r10),
            mul_add!(r12 r13 r14 r15 += r22 r23 * r18 r19, r10),
            "ld r16, X+\nld r17, X+\nld r22, X+\nld r23, X+\nsbiw r26, 4",
            add4!(r12 r13 r14 r15 += r16 r17 r22 r23),
            // limited on the top byte: ≥ 16 to 2²⁸, below −16 to −2²⁸
            "mov r16, r15\ncpi r16, 0x10\nbrlt 1f",
            "clr r12\nclr r13\nclr r14\nldi r16, 0x10\nmov r15, r16\nrjmp 2f",
            "1:\ncpi r16, 0xf0\nbrge 2f",
            "clr r12\nclr r13\nclr r14\nldi r16, 0xf0\nmov r15, r16",
            "2:\nst X+, r12\nst X+, r13\nst X+, r14\nst X+, r15",
            "dec r24\nbreq 21f\nrjmp 20b\n21:",
            "rjmp 99f",
            // 40: the component at X+ plus its carry at Z (Z advanced), t,
            // rounded: (t + 2¹⁴) / 2¹⁵ into r17:r16 when the top two bits of
            // t + 2¹⁴ agree (the carry then its low 15 bits less 2¹⁴), else
            // saturated (the carry ±(2¹⁴ − 1)); r12 and r18‥r21 scratch.
            "40:\nld r18, X+\nld r19, X+\nld r20, X+\nld r21, X+",
            "ld r16, Z\nldd r17, Z+1\nclr r12\nsbrc r17, 7\ncom r12",
            add4!(r18 r19 r20 r21 += r16 r17 r12 r12),
            "subi r19, 0xc0\nsbci r20, 0xff\nsbci r21, 0xff",
            "mov r16, r21\nlsl r16\neor r16, r21\nbrmi 41f",
            "mov r16, r19\nandi r16, 0x7f\nsubi r16, 0x40\nst Z+, r18\nst Z+, r16",
            "lsl r19\nrol r20\nrol r21\nmovw r16, r20\nret",
            "41:\nsbrc r21, 7\nrjmp 42f",
            "ldi r16, 0xff\nldi r17, 0x7f\nldi r18, 0xff\nldi r19, 0x3f\nst Z+, r18\nst Z+, r19\nret",
            "42:\nldi r16, 0\nldi r17, 0x80\nldi r18, 0x01\nldi r19, 0xc0\nst Z+, r18\nst Z+, r19\nret",
            "99:\nclr r1",
            inout("r25r24") step => _,
            inout("r23r22") frame => _,
            inout("r21r20") correction => _,
            inout("r19r18") carry => _,
            out("r10") _, out("r12") _, out("r13") _, out("r14") _, out("r15") _,
            out("r16") _, out("r17") _, out("r26") _, out("r27") _, out("r30") _, out("r31") _,
        );
    }
}

/// See `Fixed::learn`: for each axis i, the change ([i32; 2]) taken to
/// the body by the frame's rows, R₀ᵢ·c₀ + R₁ᵢ·c₁ (two `mul_hi_signed`),
/// negated when `subtract`, and added to the bias (`[i32; 3]`, each within
/// 31 bits) as `add_saturating_i31` adds.
#[inline(never)]
pub(super) extern "C" fn learn(
    bias: &mut [i32; 3],
    frame: &FixedFrame,
    change: &[i32; 2],
    subtract: bool,
) {
    // SAFETY: reads the frame's first two rows and the change, reads and
    // writes `bias`; every register it writes is declared, r1 is cleared
    // at the end; the subroutine calls and the saved product use six
    // bytes of stack.
    unsafe {
        asm!(
            "clr r18\nldi r19, 3\nmov r12, r19\nmovw r30, r4\nadiw r30, 8\nmovw r4, r30",
            "20:",
            // R₀ᵢ·c₀, kept on the stack, plus R₁ᵢ·c₁
            "movw r30, r2\nld r24, Z\nldd r25, Z+1\nldd r26, Z+2\nldd r27, Z+3",
            "movw r30, r4\nld r16, Z\nldd r17, Z+1\nrcall 60f",
            "push r20\npush r21\npush r22\npush r23",
            "movw r30, r2\nldd r24, Z+4\nldd r25, Z+5\nldd r26, Z+6\nldd r27, Z+7",
            "movw r30, r4\nldd r16, Z+6\nldd r17, Z+7\nrcall 60f",
            "pop r27\npop r26\npop r25\npop r24",
            add4!(r20 r21 r22 r23 += r24 r25 r26 r27),
            // negated when subtracting
            "tst r11\nbreq 8f",
            "com r23\ncom r22\ncom r21\nneg r20\nsbci r21, 0xff\nsbci r22, 0xff\nsbci r23, 0xff",
            "8:",
            // limited to 31 bits, added to the bias, limited again
            "rcall 70f",
            "movw r30, r6\nld r24, Z\nldd r25, Z+1\nldd r26, Z+2\nldd r27, Z+3",
            add4!(r20 r21 r22 r23 += r24 r25 r26 r27),
            "rcall 70f",
            "st Z+, r20\nst Z+, r21\nst Z+, r22\nst Z+, r23\nmovw r6, r30",
            "movw r30, r4\nadiw r30, 2\nmovw r4, r30",
            "dec r12\nbreq 21f\nrjmp 20b\n21:",
            "rjmp 99f",
            // 70: r23‥r20 limited to 31 bits
            "70:",
            limit_i31!(r20 r21 r22 r23),
            "ret",
            mul_hi_signed_subroutine!(),
            "99:\nclr r1",
            inout("r7r6") bias => _,
            inout("r5r4") frame => _,
            in("r3r2") change,
            in("r11") u8::from(subtract),
            out("r12") _, out("r16") _, out("r17") _, out("r18") _, out("r19") _,
            out("r20") _, out("r21") _, out("r22") _, out("r23") _, out("r24") _, out("r25") _,
            out("r26") _, out("r27") _, out("r30") _, out("r31") _,
        );
    }
}

/// r22‥r25 added to the quaternion component at Z (Z advanced past it),
/// then cleared for the next one; r27 is scratch.
macro_rules! add_to_component {
    () => {
        concat!(
            "ld r27, Z\nadd r27, r22\nst Z+, r27\n",
            "ld r27, Z\nadc r27, r23\nst Z+, r27\n",
            "ld r27, Z\nadc r27, r24\nst Z+, r27\n",
            "ld r27, Z\nadc r27, r25\nst Z+, r27\n",
            "clr r22\nclr r23\nclr r24\nclr r25\n",
        )
    };
}

/// See `Fixed::rotate`: `q += q14 ⊗ p`, the quaternion's 16-bit copy
/// (`q14`, 2⁻¹⁴) times `p` = (½(1 − |q|² − |h|²), h) in 2⁻¹⁶, into `q`
/// (2⁻³⁰).
#[inline(never)]
pub(super) extern "C" fn turn(q: &mut [i32; 4], q14: &[i16; 4], p: &[i16; 4]) {
    // SAFETY: reads `q14` and `p`, reads and writes `q`; every register it
    // writes is declared, r1 is cleared at the end; the subroutine calls
    // use two bytes of stack.
    unsafe {
        asm!(
            "movw r30, r24\nmovw r26, r22",
            "ld r2, X+\nld r3, X+\nld r4, X+\nld r5, X+\nld r6, X+\nld r7, X+\nld r8, X+\nld r9, X+",
            "movw r26, r20",
            "ld r10, X+\nld r11, X+\nld r12, X+\nld r13, X+\nld r14, X+\nld r15, X+\nld r16, X+\nld r17, X+",
            "clr r26\nclr r22\nclr r23\nclr r24\nclr r25",
            // w′ = w·s − x·hx − y·hy − z·hz
            "movw r18, r2\nmovw r20, r10\nrcall 80f",
            "movw r18, r4\nmovw r20, r12\nrcall 81f",
            "movw r18, r6\nmovw r20, r14\nrcall 81f",
            "movw r18, r8\nmovw r20, r16\nrcall 81f",
            add_to_component!(),
            // x′ = x·s + w·hx + y·hz − z·hy
            "movw r18, r4\nmovw r20, r10\nrcall 80f",
            "movw r18, r2\nmovw r20, r12\nrcall 80f",
            "movw r18, r6\nmovw r20, r16\nrcall 80f",
            "movw r18, r8\nmovw r20, r14\nrcall 81f",
            add_to_component!(),
            // y′ = y·s + w·hy − x·hz + z·hx
            "movw r18, r6\nmovw r20, r10\nrcall 80f",
            "movw r18, r2\nmovw r20, r14\nrcall 80f",
            "movw r18, r4\nmovw r20, r16\nrcall 81f",
            "movw r18, r8\nmovw r20, r12\nrcall 80f",
            add_to_component!(),
            // z′ = z·s + w·hz + x·hy − y·hx
            "movw r18, r8\nmovw r20, r10\nrcall 80f",
            "movw r18, r2\nmovw r20, r16\nrcall 80f",
            "movw r18, r4\nmovw r20, r14\nrcall 80f",
            "movw r18, r6\nmovw r20, r12\nrcall 81f",
            add_to_component!(),
            "rjmp 99f",
            // the subroutines: r25‥r22 ± r19:r18 · r21:r20 (r26 zero)
            "80:",
            mul_add!(r22 r23 r24 r25 += r18 r19 * r20 r21, r26),
            "ret\n81:",
            mul_sub!(r22 r23 r24 r25 -= r18 r19 * r20 r21, r26),
            "ret\n99:",
            "clr r1",
            inout("r25r24") q => _,
            inout("r23r22") q14 => _,
            inout("r21r20") p => _,
            out("r2") _, out("r3") _, out("r4") _, out("r5") _, out("r6") _, out("r7") _,
            out("r8") _, out("r9") _, out("r10") _, out("r11") _, out("r12") _, out("r13") _,
            out("r14") _, out("r15") _, out("r16") _, out("r17") _, out("r18") _, out("r19") _,
            out("r26") _, out("r27") _, out("r30") _, out("r31") _,
        );
    }
}

/// One component of `gyro_step`: the reading (X+) less the bias (at
/// r11:r10, advanced), shifted up by `pre` (r3, 0 to 7), times k (r7:r6),
/// then shifted by `post` (r9: down when positive, up when negative), into
/// the step (at r5:r4, advanced). r25 is zero.
macro_rules! step_component {
    () => {
        concat!(
            "ld r16, X+\nld r17, X+\nld r18, X+\nld r19, X+\n",
            "movw r30, r10\nld r20, Z+\nld r21, Z+\nld r22, Z+\nld r23, Z+\nmovw r10, r30\n",
            // rate = reading − (bias + 2⁷) / 2⁸
            "subi r20, 0x80\nsbci r21, 0xff\nsbci r22, 0xff\nsbci r23, 0xff\n",
            "clr r24\nsbrc r23, 7\ncom r24\n",
            sub4!(r16 r17 r18 r19 -= r21 r22 r23 r24),
            // limited to 24 bits: r19 must be r18's sign
            "mov r24, r18\nlsl r24\nsbc r24, r24\ncp r24, r19\nbreq 1f\n",
            "ldi r16, 0xff\nldi r17, 0xff\nldi r18, 0x7f\nsbrs r19, 7\nrjmp 1f\n",
            "ldi r16, 0\nldi r17, 0\nldi r18, 0x80\n",
            "1:\n",
            // rate·2^pre in r15‥r12, times k, over 2¹⁶ rounded: r24‥r21
            "mov r12, r16\nmov r13, r17\nmov r14, r18\nclr r15\nsbrc r18, 7\ncom r15\n",
            "mov r24, r3\n30:\ntst r24\nbreq 31f\n",
            "lsl r12\nrol r13\nrol r14\nrol r15\ndec r24\nrjmp 30b\n31:\n",
            mul_wide!(r20 r21 r22 r23 r24 = r12 r13 r14 r15 * r6 r7, r25),
            "subi r20, 0x80\nsbci r21, 0xff\nsbci r22, 0xff\nsbci r23, 0xff\nsbci r24, 0xff\n",
            // over 2^post, rounded half up: post − 1 single steps, then one
            // more whose bit out is the rounding; for a negative post,
            // limited to ±2²⁸ / 2^−post first and then times 2^−post.
            "mov r16, r9\ntst r16\nbreq 6f\nbrmi 7f\ndec r16\nbreq 5f\n",
            "4:\nasr r24\nror r23\nror r22\nror r21\ndec r16\nbrne 4b\n",
            "5:\nasr r24\nror r23\nror r22\nror r21\n",
            "adc r21, r25\nadc r22, r25\nadc r23, r25\nadc r24, r25\n",
            "rjmp 6f\n",
            "7:\nneg r16\nclr r12\nclr r13\nclr r14\nldi r17, 0x10\nmov r15, r17\nmov r17, r16\n",
            "8:\nlsr r15\nror r14\nror r13\nror r12\ndec r17\nbrne 8b\n",
            "sbrs r24, 7\nrjmp 11f\n",
            "com r12\ncom r13\ncom r14\ncom r15\nsec\nadc r12, r25\nadc r13, r25\nadc r14, r25\nadc r15, r25\n",
            "cp r21, r12\ncpc r22, r13\ncpc r23, r14\ncpc r24, r15\nbrge 12f\nrjmp 13f\n",
            "11:\ncp r12, r21\ncpc r13, r22\ncpc r14, r23\ncpc r15, r24\nbrge 12f\n",
            "13:\nmov r21, r12\nmov r22, r13\nmov r23, r14\nmov r24, r15\n",
            "12:\nlsl r21\nrol r22\nrol r23\nrol r24\ndec r16\nbrne 12b\n",
            "6:\n",
            // within ±2²⁸
            "ldi r16, 0x01\ncp r21, r16\ncpc r22, r25\ncpc r23, r25\nldi r16, 0x10\ncpc r24, r16\nbrlt 2f\n",
            "clr r21\nclr r22\nclr r23\nldi r24, 0x10\n",
            "2:\n",
            "cp r21, r25\ncpc r22, r25\ncpc r23, r25\nldi r16, 0xf0\ncpc r24, r16\nbrge 3f\n",
            "clr r21\nclr r22\nclr r23\nldi r24, 0xf0\n",
            "3:\n",
            "movw r30, r4\nst Z+, r21\nst Z+, r22\nst Z+, r23\nst Z+, r24\nmovw r4, r30\n",
        )
    };
}

/// See `Fixed::gyro_step`: the readings less the bias (each [i32; 3]),
/// shifted up by `pre`, times `k`, then shifted by `post` to the right
/// (negative: to the left), into `step` ([i32; 3], all of it written).
#[inline(never)]
pub(super) extern "C" fn gyro_step(
    gyro_q8: &[i32; 3],
    bias: &[i32; 3],
    k: u16,
    pre: u8,
    post: i8,
    step: *mut [i32; 3],
) {
    // SAFETY: reads the readings and the bias, writes the 12 bytes of
    // `step`; every register it writes is declared, r1 is cleared at the
    // end.
    unsafe {
        asm!(
            "clr r25\nldi r16, 3\nmov r8, r16\n20:",
            step_component!(),
            "dec r8\nbreq 21f\nrjmp 20b\n21:",
            "clr r1",
            inout("r27r26") gyro_q8 => _,
            inout("r11r10") bias => _,
            in("r7r6") k,
            in("r3") pre,
            in("r9") post,
            inout("r5r4") step => _,
            out("r8") _, out("r12") _, out("r13") _, out("r14") _, out("r15") _, out("r16") _, out("r17") _,
            out("r18") _, out("r19") _, out("r20") _, out("r21") _, out("r22") _, out("r23") _,
            out("r24") _, out("r25") _, out("r30") _, out("r31") _,
            options(nostack),
        );
    }
}

/// See `top_16_bits`: single right shifts until the top half is clear, the
/// last bit out rounding (saturated at 2¹⁶ − 1); a whole byte first when
/// the top byte is set (a product of 25 bits or more needs nine shifts at
/// least, so the byte's last bit is never the one that rounds).
#[inline(always)]
pub(super) fn top_16_bits(p: u32) -> (u16, u8) {
    let [mut b0, mut b1, mut b2, mut b3] = p.to_le_bytes();
    let e: u8;
    // SAFETY: register-only arithmetic and branches to local labels.
    unsafe {
        asm!(
            "clr {e}\nclr {last}",
            "tst {b3}\nbreq 1f",
            "mov {b0}, {b1}\nmov {b1}, {b2}\nmov {b2}, {b3}\nclr {b3}\nldi {e}, 8",
            "1:\nmov {t}, {b2}\nor {t}, {b3}\nbreq 2f",
            "lsr {b3}\nror {b2}\nror {b1}\nror {b0}\nclr {last}\nrol {last}\ninc {e}\nrjmp 1b",
            "2:\nclr {t}\nadd {b0}, {last}\nadc {b1}, {t}\nbrcc 3f\nldi {b0}, 0xff\nldi {b1}, 0xff\n3:",
            b0 = inout(reg_upper) b0, b1 = inout(reg_upper) b1,
            b2 = inout(reg) b2, b3 = inout(reg) b3,
            e = out(reg_upper) e, t = out(reg) _, last = out(reg) _,
            options(pure, nomem, nostack),
        );
    }
    let _ = (b2, b3);
    (u16::from_le_bytes([b0, b1]), e)
}

/// The compensation of one step component (Z, advanced) by (1 − |h|²/6):
/// s −= (mul_hi(s, sixth) + 2³) / 2⁴, sixth in r11:r10, r14 zero.
macro_rules! compensate_component {
    () => {
        concat!(
            "ld r16, Z\nldd r17, Z+1\nldd r18, Z+2\nldd r19, Z+3\n",
            mul_wide!(r20 r21 r22 r23 r24 = r16 r17 r18 r19 * r10 r11, r14),
            "subi r20, 0x80\nsbci r21, 0xff\nsbci r22, 0xff\nsbci r23, 0xff\nsbci r24, 0xff\n",
            "subi r21, 0xf8\nsbci r22, 0xff\nsbci r23, 0xff\nsbci r24, 0xff\n",
            "asr r24\nror r23\nror r22\nror r21\nasr r24\nror r23\nror r22\nror r21\n",
            "asr r24\nror r23\nror r22\nror r21\nasr r24\nror r23\nror r22\nror r21\n",
            sub4!(r16 r17 r18 r19 -= r21 r22 r23 r24),
            "st Z+, r16\nst Z+, r17\nst Z+, r18\nst Z+, r19\n",
        )
    };
}

/// One half-angle of `half_angles`: the step component (Z+) plus its carry
/// (X, advanced) rounded to 2⁻¹⁶ into `$low:$high` (from r19:r18, where
/// the kernel's subroutine `70` leaves it), the rest carried.
macro_rules! carried_half_angle {
    ($low:ident $high:ident) => {
        concat!(
            "rcall 70f\n",
            "mov ",
            stringify!($low),
            ", r18\nmov ",
            stringify!($high),
            ", r19\n",
        )
    };
}

/// The body of `carried_half_angle` (subroutine `70`).
macro_rules! half_angle_with_carry {
    () => {
        concat!(
            "ld r16, Z+\nld r17, Z+\nld r18, Z+\nld r19, Z+\n",
            "ld r20, X+\nld r21, X+\n",
            "clr r22\nsbrc r21, 7\ncom r22\n",
            add4!(r16 r17 r18 r19 += r20 r21 r22 r22),
            "subi r17, 0xe0\nsbci r18, 0xff\nsbci r19, 0xff\n",
            // the carry: the low 14 bits less 2¹³
            "mov r20, r16\nmov r21, r17\nandi r21, 0x3f\nsubi r21, 0x20\n",
            "st -X, r21\nst -X, r20\nadiw r26, 2\n",
            "lsl r17\nrol r18\nrol r19\nlsl r17\nrol r18\nrol r19\n",
        )
    };
}

/// See `Fixed::rotate`: from the step (compensated in place) and its
/// carry, `p` = (½(1 − |q|² − |h|²), h) in 2⁻¹⁶ ([i16; 4], all written).
#[inline(never)]
pub(super) extern "C" fn half_angles(
    step: &mut [i32; 3],
    carry: &mut [i16; 3],
    norm_error: i32,
    p: *mut [i16; 4],
) {
    let [n0, n1, n2, n3] = norm_error.to_le_bytes();
    // SAFETY: reads and writes `step` and `carry`, writes the 8 bytes of
    // `p`; every register it writes is declared, r1 is cleared at the end;
    // the subroutine calls use two bytes of stack.
    unsafe {
        asm!(
            "clr r14\nclr r6\nclr r7\nclr r8\nclr r9",
            // |h|² in 2⁻³², h = (s + 2¹³) / 2¹⁴ a component, into r9‥r6
            "ldi r24, 3\n20:",
            "ld r16, Z+\nld r17, Z+\nld r18, Z+\nld r19, Z+\n",
            "subi r17, 0xe0\nsbci r18, 0xff\nsbci r19, 0xff\nlsl r17\nrol r18\nrol r19\nlsl r17\nrol r18\nrol r19",
            mul_set!(r20 r21 r22 r23 = r18 r19 * r18 r19, r14),
            add4!(r6 r7 r8 r9 += r20 r21 r22 r23),
            "dec r24\nbreq 21f\nrjmp 20b\n21:",
            "sbiw r30, 12",
            // |h|² > 2¹⁶: sixth = (|h|² / 2¹⁴ · 43 691) / 2¹⁶ in r11:r10
            "ldi r16, 1\ncp r6, r16\ncpc r7, r14\ncpc r8, r16\ncpc r9, r14\nbrsh 7f\nrjmp 8f\n7:",
            "mov r20, r7\nmov r21, r8\nmov r22, r9\nlsl r20\nrol r21\nrol r22\nlsl r20\nrol r21\nrol r22",
            "ldi r16, 0xab\nldi r17, 0xaa",
            "mul r21, r16\nmov r23, r1",
            "clr r10\nclr r11",
            "mul r21, r17\nadd r23, r0\nadc r10, r1\nadc r11, r14",
            "mul r22, r16\nadd r23, r0\nadc r10, r1\nadc r11, r14",
            "mul r22, r17\nadd r10, r0\nadc r11, r1",
            "ldi r16, 3\nmov r15, r16\n22:",
            compensate_component!(),
            "dec r15\nbreq 23f\nrjmp 22b\n23:",
            "sbiw r30, 12",
            "8:",
            // p0 = ((norm − |h|²/2⁴) / 2¹³) saturated, into r3:r2
            "movw r16, r6\nmovw r18, r8",
            "lsr r19\nror r18\nror r17\nror r16\nlsr r19\nror r18\nror r17\nror r16",
            "lsr r19\nror r18\nror r17\nror r16\nlsr r19\nror r18\nror r17\nror r16",
            sub4!(r2 r3 r4 r5 -= r16 r17 r18 r19),
            "asr r5\nror r4\nror r3\nasr r5\nror r4\nror r3\nasr r5\nror r4\nror r3",
            "asr r5\nror r4\nror r3\nasr r5\nror r4\nror r3",
            "mov r16, r4\nlsl r16\nsbc r16, r16\nmov r2, r3\nmov r3, r4\ncp r16, r5\nbreq 9f",
            "ldi r16, 0xff\nldi r17, 0x7f\nsbrs r5, 7\nrjmp 6f\nldi r16, 0\nldi r17, 0x80\n6:\nmov r2, r16\nmov r3, r17",
            "9:",
            carried_half_angle!(r4 r5),
            carried_half_angle!(r6 r7),
            carried_half_angle!(r8 r9),
            "movw r30, r12",
            "st Z+, r2\nst Z+, r3\nst Z+, r4\nst Z+, r5\nst Z+, r6\nst Z+, r7\nst Z+, r8\nst Z+, r9",
            "rjmp 99f\n70:",
            half_angle_with_carry!(),
            "ret\n99:",
            "clr r1",
            inout("r31r30") step => _,
            inout("r27r26") carry => _,
            inout("r2") n0 => _, inout("r3") n1 => _, inout("r4") n2 => _, inout("r5") n3 => _,
            inout("r13r12") p => _,
            out("r6") _, out("r7") _, out("r8") _, out("r9") _, out("r10") _, out("r11") _,
            out("r14") _, out("r15") _, out("r16") _, out("r17") _, out("r18") _, out("r19") _,
            out("r20") _, out("r21") _, out("r22") _, out("r23") _, out("r24") _,
        );
    }
}
