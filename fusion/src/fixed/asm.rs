//! Building blocks of the AVR assembly kernels: each macro expands to the
//! text of a few instructions on registers named by the caller, for
//! `concat!` into one `asm!` block. The kernels that use them (in the
//! algorithms' own files) fix every register by name, so no operand is
//! ever an allocated pair that `movw` could mis-encode, and r1, which
//! `mul` overwrites, is cleared before each kernel returns.
//!
//! Signed 16 × 16-bit products take four hardware multiplies: `muls` of
//! the high bytes, `mul` of the low ones and two `mulsu` of a high by a
//! low byte, whose sign (the carry flag after `mulsu`) extends into the
//! top byte. Every factor must therefore sit in r16‥r23, where `mulsu`
//! reads; `z` is any register holding zero.

/// `t = a · b` (t3‥t0, a1:a0, b1:b0; `t2` and `t0` even, for `movw`).
macro_rules! mul_set {
    ($t0:ident $t1:ident $t2:ident $t3:ident = $a0:ident $a1:ident * $b0:ident $b1:ident, $z:ident) => {
        concat!(
            "muls ",
            stringify!($a1),
            ", ",
            stringify!($b1),
            "\n",
            "movw ",
            stringify!($t2),
            ", r0\n",
            "mul ",
            stringify!($a0),
            ", ",
            stringify!($b0),
            "\n",
            "movw ",
            stringify!($t0),
            ", r0\n",
            "mulsu ",
            stringify!($a1),
            ", ",
            stringify!($b0),
            "\n",
            "sbc ",
            stringify!($t3),
            ", ",
            stringify!($z),
            "\n",
            "add ",
            stringify!($t1),
            ", r0\n",
            "adc ",
            stringify!($t2),
            ", r1\n",
            "adc ",
            stringify!($t3),
            ", ",
            stringify!($z),
            "\n",
            "mulsu ",
            stringify!($b1),
            ", ",
            stringify!($a0),
            "\n",
            "sbc ",
            stringify!($t3),
            ", ",
            stringify!($z),
            "\n",
            "add ",
            stringify!($t1),
            ", r0\n",
            "adc ",
            stringify!($t2),
            ", r1\n",
            "adc ",
            stringify!($t3),
            ", ",
            stringify!($z),
            "\n",
        )
    };
}

/// `t += a · b`.
macro_rules! mul_add {
    ($t0:ident $t1:ident $t2:ident $t3:ident += $a0:ident $a1:ident * $b0:ident $b1:ident, $z:ident) => {
        concat!(
            "muls ",
            stringify!($a1),
            ", ",
            stringify!($b1),
            "\n",
            "add ",
            stringify!($t2),
            ", r0\n",
            "adc ",
            stringify!($t3),
            ", r1\n",
            "mul ",
            stringify!($a0),
            ", ",
            stringify!($b0),
            "\n",
            "add ",
            stringify!($t0),
            ", r0\n",
            "adc ",
            stringify!($t1),
            ", r1\n",
            "adc ",
            stringify!($t2),
            ", ",
            stringify!($z),
            "\n",
            "adc ",
            stringify!($t3),
            ", ",
            stringify!($z),
            "\n",
            "mulsu ",
            stringify!($a1),
            ", ",
            stringify!($b0),
            "\n",
            "sbc ",
            stringify!($t3),
            ", ",
            stringify!($z),
            "\n",
            "add ",
            stringify!($t1),
            ", r0\n",
            "adc ",
            stringify!($t2),
            ", r1\n",
            "adc ",
            stringify!($t3),
            ", ",
            stringify!($z),
            "\n",
            "mulsu ",
            stringify!($b1),
            ", ",
            stringify!($a0),
            "\n",
            "sbc ",
            stringify!($t3),
            ", ",
            stringify!($z),
            "\n",
            "add ",
            stringify!($t1),
            ", r0\n",
            "adc ",
            stringify!($t2),
            ", r1\n",
            "adc ",
            stringify!($t3),
            ", ",
            stringify!($z),
            "\n",
        )
    };
}

/// `t −= a · b` (see [`mul_add`]): each partial product taken off, a
/// negative mixed one's sign (the carry `mulsu` leaves) added back on the
/// top byte first.
macro_rules! mul_sub {
    ($t0:ident $t1:ident $t2:ident $t3:ident -= $a0:ident $a1:ident * $b0:ident $b1:ident, $z:ident) => {
        concat!(
            "muls ",
            stringify!($a1),
            ", ",
            stringify!($b1),
            "\n",
            "sub ",
            stringify!($t2),
            ", r0\nsbc ",
            stringify!($t3),
            ", r1\n",
            "mul ",
            stringify!($a0),
            ", ",
            stringify!($b0),
            "\n",
            "sub ",
            stringify!($t0),
            ", r0\nsbc ",
            stringify!($t1),
            ", r1\n",
            "sbc ",
            stringify!($t2),
            ", ",
            stringify!($z),
            "\nsbc ",
            stringify!($t3),
            ", ",
            stringify!($z),
            "\n",
            "mulsu ",
            stringify!($a1),
            ", ",
            stringify!($b0),
            "\n",
            "adc ",
            stringify!($t3),
            ", ",
            stringify!($z),
            "\n",
            "sub ",
            stringify!($t1),
            ", r0\nsbc ",
            stringify!($t2),
            ", r1\nsbc ",
            stringify!($t3),
            ", ",
            stringify!($z),
            "\n",
            "mulsu ",
            stringify!($b1),
            ", ",
            stringify!($a0),
            "\n",
            "adc ",
            stringify!($t3),
            ", ",
            stringify!($z),
            "\n",
            "sub ",
            stringify!($t1),
            ", r0\nsbc ",
            stringify!($t2),
            ", r1\nsbc ",
            stringify!($t3),
            ", ",
            stringify!($z),
            "\n",
        )
    };
}

/// Bytes 1‥5 of the 48-bit product of a signed 32-bit `a` and an unsigned
/// 16-bit `b` (byte 0 is left out: nothing is ever added to it, so it
/// cannot change the rest), column by column so that a carry never has to
/// travel past the next byte but one; then −2³²·b for a negative a.
macro_rules! mul_wide {
    ($p1:ident $p2:ident $p3:ident $p4:ident $p5:ident = $a0:ident $a1:ident $a2:ident $a3:ident * $b0:ident $b1:ident, $z:ident) => {
        concat!(
            "clr ",
            stringify!($p2),
            "\nclr ",
            stringify!($p3),
            "\nclr ",
            stringify!($p4),
            "\nclr ",
            stringify!($p5),
            "\n",
            "mul ",
            stringify!($a0),
            ", ",
            stringify!($b0),
            "\nmov ",
            stringify!($p1),
            ", r1\n",
            "mul ",
            stringify!($a0),
            ", ",
            stringify!($b1),
            "\nadd ",
            stringify!($p1),
            ", r0\nadc ",
            stringify!($p2),
            ", r1\nadc ",
            stringify!($p3),
            ", ",
            stringify!($z),
            "\n",
            "mul ",
            stringify!($a1),
            ", ",
            stringify!($b0),
            "\nadd ",
            stringify!($p1),
            ", r0\nadc ",
            stringify!($p2),
            ", r1\nadc ",
            stringify!($p3),
            ", ",
            stringify!($z),
            "\n",
            "mul ",
            stringify!($a1),
            ", ",
            stringify!($b1),
            "\nadd ",
            stringify!($p2),
            ", r0\nadc ",
            stringify!($p3),
            ", r1\nadc ",
            stringify!($p4),
            ", ",
            stringify!($z),
            "\n",
            "mul ",
            stringify!($a2),
            ", ",
            stringify!($b0),
            "\nadd ",
            stringify!($p2),
            ", r0\nadc ",
            stringify!($p3),
            ", r1\nadc ",
            stringify!($p4),
            ", ",
            stringify!($z),
            "\n",
            "mul ",
            stringify!($a2),
            ", ",
            stringify!($b1),
            "\nadd ",
            stringify!($p3),
            ", r0\nadc ",
            stringify!($p4),
            ", r1\nadc ",
            stringify!($p5),
            ", ",
            stringify!($z),
            "\n",
            "mul ",
            stringify!($a3),
            ", ",
            stringify!($b0),
            "\nadd ",
            stringify!($p3),
            ", r0\nadc ",
            stringify!($p4),
            ", r1\nadc ",
            stringify!($p5),
            ", ",
            stringify!($z),
            "\n",
            "mul ",
            stringify!($a3),
            ", ",
            stringify!($b1),
            "\nadd ",
            stringify!($p4),
            ", r0\nadc ",
            stringify!($p5),
            ", r1\n",
            "sbrs ",
            stringify!($a3),
            ", 7\nrjmp 1f\nsub ",
            stringify!($p4),
            ", ",
            stringify!($b0),
            "\nsbc ",
            stringify!($p5),
            ", ",
            stringify!($b1),
            "\n1:\n",
        )
    };
}

/// `d += s` for four bytes, saturated at the i32 limits (after an
/// overflow the sign bit is wrong: a result that looks negative was
/// positive). `d3` must be an upper register, for `ldi`.
macro_rules! add4_saturating {
    ($d0:ident $d1:ident $d2:ident $d3:ident += $s0:ident $s1:ident $s2:ident $s3:ident) => {
        concat!(
            add4!($d0 $d1 $d2 $d3 += $s0 $s1 $s2 $s3),
            "brvc 1f\n",
            "ldi ", stringify!($d3), ", 0x7f\nbrmi 2f\nldi ", stringify!($d3), ", 0x80\n",
            "2:\n",
            "mov ", stringify!($d0), ", ", stringify!($d3), "\nlsl ", stringify!($d0), "\nsbc ", stringify!($d0), ", ", stringify!($d0), "\n",
            "com ", stringify!($d0), "\nmov ", stringify!($d1), ", ", stringify!($d0), "\nmov ", stringify!($d2), ", ", stringify!($d0), "\n",
            "1:\n",
        )
    };
}

/// `d = s` for four bytes (`movw` of two aligned pairs: d0 and s0 even).
macro_rules! copy4 {
    ($d0:ident $d1:ident $d2:ident $d3:ident = $s0:ident $s1:ident $s2:ident $s3:ident) => {
        concat!(
            "movw ",
            stringify!($d0),
            ", ",
            stringify!($s0),
            "\n",
            "movw ",
            stringify!($d2),
            ", ",
            stringify!($s2),
            "\n",
        )
    };
}

/// `d += s` for four bytes.
macro_rules! add4 {
    ($d0:ident $d1:ident $d2:ident $d3:ident += $s0:ident $s1:ident $s2:ident $s3:ident) => {
        concat!(
            "add ",
            stringify!($d0),
            ", ",
            stringify!($s0),
            "\n",
            "adc ",
            stringify!($d1),
            ", ",
            stringify!($s1),
            "\n",
            "adc ",
            stringify!($d2),
            ", ",
            stringify!($s2),
            "\n",
            "adc ",
            stringify!($d3),
            ", ",
            stringify!($s3),
            "\n",
        )
    };
}

/// `d −= s` for four bytes.
macro_rules! sub4 {
    ($d0:ident $d1:ident $d2:ident $d3:ident -= $s0:ident $s1:ident $s2:ident $s3:ident) => {
        concat!(
            "sub ",
            stringify!($d0),
            ", ",
            stringify!($s0),
            "\n",
            "sbc ",
            stringify!($d1),
            ", ",
            stringify!($s1),
            "\n",
            "sbc ",
            stringify!($d2),
            ", ",
            stringify!($s2),
            "\n",
            "sbc ",
            stringify!($d3),
            ", ",
            stringify!($s3),
            "\n",
        )
    };
}

/// `t <<= 1` for four bytes.
macro_rules! shl4 {
    ($t0:ident $t1:ident $t2:ident $t3:ident) => {
        concat!(
            "lsl ",
            stringify!($t0),
            "\n",
            "rol ",
            stringify!($t1),
            "\n",
            "rol ",
            stringify!($t2),
            "\n",
            "rol ",
            stringify!($t3),
            "\n",
        )
    };
}

/// A subroutine for a kernel's asm block (it jumps past it): `mul_hi_signed`
/// at label 60, of r27‥r24 and r17:r16, into r23‥r20: bytes 1‥5 of the
/// product in r19‥r23, 2¹⁶·a taken off for a negative r17:r16, 2¹⁵ added.
/// The caller keeps r18 zero.
macro_rules! mul_hi_signed_subroutine {
    () => {
        concat!(
            "60:\n",
            mul_wide!(r19 r20 r21 r22 r23 = r24 r25 r26 r27 * r16 r17, r18),
            "sbrs r17, 7\nrjmp 63f\n",
            "sub r20, r24\nsbc r21, r25\nsbc r22, r26\nsbc r23, r27\n",
            "63:\nsubi r19, 0x80\nsbci r20, 0xff\nsbci r21, 0xff\nsbci r22, 0xff\nsbci r23, 0xff\nret\n",
        )
    };
}

/// `b3‥b0` limited to [−2³⁰, 2³⁰ − 1] (`saturate_i31`), decided on its top
/// byte (upper registers, for `cpi` and `ldi`). Labels 71 and 72.
macro_rules! limit_i31 {
    ($b0:ident $b1:ident $b2:ident $b3:ident) => {
        concat!(
            "cpi ",
            stringify!($b3),
            ", 0x40\nbrlt 71f\n",
            "ldi ",
            stringify!($b0),
            ", 0xff\nldi ",
            stringify!($b1),
            ", 0xff\n",
            "ldi ",
            stringify!($b2),
            ", 0xff\nldi ",
            stringify!($b3),
            ", 0x3f\nrjmp 72f\n",
            "71:\ncpi ",
            stringify!($b3),
            ", 0xc0\nbrge 72f\n",
            "ldi ",
            stringify!($b0),
            ", 0\nldi ",
            stringify!($b1),
            ", 0\n",
            "ldi ",
            stringify!($b2),
            ", 0\nldi ",
            stringify!($b3),
            ", 0xc0\n",
            "72:\n",
        )
    };
}

/// A subroutine for a kernel's asm block (it jumps past it): a world
/// component at Z+ (2⁻¹⁴ LSB, Z advanced) in whole LSB, at label 50, as
/// `attitude::whole_lsb` rounds it: + 2¹³, in range when the top three
/// bits agree (then / 2¹⁴: two bits up, the top two bytes), else saturated;
/// into r25:r24, r20, r22 and r23 scratch.
macro_rules! whole_lsb_subroutine {
    () => {
        concat!(
            "50:\nld r22, Z+\nld r23, Z+\nld r24, Z+\nld r25, Z+\n",
            "subi r23, 0xe0\nsbci r24, 0xff\nsbci r25, 0xff\n",
            "mov r20, r25\nandi r20, 0xe0\nbreq 53f\ncpi r20, 0xe0\nbreq 53f\n",
            "ldi r24, 0xff\nldi r25, 0x7f\nsbrs r20, 7\nret\nldi r24, 0\nldi r25, 0x80\nret\n",
            "53:\nlsl r23\nrol r24\nrol r25\nlsl r23\nrol r24\nrol r25\nret\n",
        )
    };
}

/// `Gain::of`: r19‥r16 times the gain (its mantissa in r7:r6, its whole
/// bytes in r8), rounded half up, into r24‥r21: the product's top over 2¹⁶
/// (+2¹⁵), then (u + 2^(8n − 1)) / 2^(8n) for n bytes; r9 zero, r16 and r20
/// scratch. Labels 2 to 4.
macro_rules! gain_of {
    () => {
        concat!(
            mul_wide!(r20 r21 r22 r23 r24 = r16 r17 r18 r19 * r6 r7, r9),
            "subi r20, 0x80\nsbci r21, 0xff\nsbci r22, 0xff\nsbci r23, 0xff\nsbci r24, 0xff\n",
            "mov r16, r8\ncpi r16, 0\nbreq 4f\ncpi r16, 1\nbrne 2f\n",
            "subi r21, 0x80\nsbci r22, 0xff\nsbci r23, 0xff\nsbci r24, 0xff\n",
            "mov r21, r22\nmov r22, r23\nmov r23, r24\nlsl r24\nsbc r24, r24\nrjmp 4f\n",
            "2:\ncpi r16, 2\nbrne 3f\n",
            "subi r22, 0x80\nsbci r23, 0xff\nsbci r24, 0xff\n",
            "mov r21, r23\nmov r22, r24\nlsl r24\nsbc r24, r24\nmov r23, r24\nrjmp 4f\n",
            "3:\n",
            "subi r23, 0x80\nsbci r24, 0xff\n",
            "mov r21, r24\nlsl r24\nsbc r24, r24\nmov r22, r24\nmov r23, r24\n",
            "4:\n",
        )
    };
}

pub(crate) use {
    add4, add4_saturating, copy4, gain_of, limit_i31, mul_add, mul_hi_signed_subroutine, mul_set,
    mul_sub, mul_wide, shl4, sub4, whole_lsb_subroutine,
};
