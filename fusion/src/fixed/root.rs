//! Square roots and inverse square roots in 16 bits, without a division:
//! a table read between its entries gives 1/√x to 0.15 %, one Newton step
//! takes it to the format's resolution (about 3·10⁻⁵). The accelerometer's
//! direction, the innovation limit, the tilt quaternion, the Euler angles
//! and the Kalman gate's weight (a root of a ratio) all need about that
//! much and no more.

#[cfg(not(target_arch = "avr"))]
use super::product::mul_su;
use super::product::{shr_u32, umul};

/// `1/(2√x)` in units of 2⁻¹⁶ at x = ¼, ¼ + 2⁻⁵, …, 1 (the ends of 24
/// intervals of width 2⁻⁵), rounded, the first at most 2¹⁶ − 1. Read
/// between two entries, it is within 0.15 % (the chord lies above the
/// convex 1/√x, by at most 1.5·10⁻³ in the first interval). On the AVR it
/// stays in flash, where the kernel reads it with `lpm`, instead of being
/// copied into RAM.
// (Placing it is `unsafe_code` to the lint: a read from Rust would load RAM
// at its flash address. Only the kernel's `lpm` reads it on the AVR.)
#[cfg_attr(
    target_arch = "avr",
    allow(unsafe_code),
    link_section = ".progmem.data"
)]
static HALF_INVERSE_ROOT: [u16; 25] = [
    65535, 61788, 58617, 55889, 53510, 51411, 49541, 47861, 46341, 44957, 43691, 42525, 41449,
    40450, 39520, 38651, 37837, 37073, 36353, 35673, 35030, 34421, 33843, 33292, 32768,
];

/// The largest relative error of [`inverse_sqrt`] and [`sqrt`] (tested
/// over the whole input range).
pub const INVERSE_SQRT_MAX_ERROR: f64 = 1e-4;

/// `1/√s` as `mantissa · 2^(shift − 31)`, for `s` > 0.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct InverseSqrt {
    /// In [2¹⁵, 2¹⁶).
    pub mantissa: u16,
    /// In [0, 15].
    pub shift: u8,
}

/// `s · 4^shift` in [2³⁰, 2³²) as its top 16 bits (rounded, at most
/// 2¹⁶ − 1), and `shift`: s ≈ x · 2¹⁶ / 4^shift. Zero for zero.
pub fn normalized(s: u32) -> (u16, u8) {
    #[cfg(target_arch = "avr")]
    {
        // (The kernel's loop needs a bit set.)
        if s == 0 {
            return (0, 0);
        }
        avr::normalized(s)
    }
    #[cfg(not(target_arch = "avr"))]
    {
        normalized_portable(s)
    }
}

/// See [`normalized`].
#[cfg(not(target_arch = "avr"))]
fn normalized_portable(s: u32) -> (u16, u8) {
    if s == 0 {
        return (0, 0);
    }
    let (mut s, mut shift) = (s, 0u8);
    if s < 1 << 16 {
        s <<= 16;
        shift += 8;
    }
    if s < 1 << 24 {
        s <<= 8;
        shift += 4;
    }
    while s < 1 << 30 {
        s <<= 2;
        shift += 1;
    }
    let top = (s >> 16) + ((s >> 15) & 1);
    (top.min(u32::from(u16::MAX)) as u16, shift)
}

/// `1/(2√x)` in units of 2⁻¹⁶ for `x` (units of 2⁻¹⁶) in [2¹⁴, 2¹⁶): the
/// table read between the entries about x (x's next 8 bits below the
/// entry's weighing the step to the next, truncated), then one Newton step
/// r ← r + r·(½ − 2xr²), which squares the table's error.
#[cfg(not(target_arch = "avr"))]
fn half_inverse_root(x: u16) -> u16 {
    let entry = usize::from(x >> 11) - 8;
    let (low, high) = (HALF_INVERSE_ROOT[entry], HALF_INVERSE_ROOT[entry + 1]);
    let between = (x >> 3) & 0xff;
    let r = low - (umul(low - high, between) >> 8) as u16;
    let r_squared = (umul(r, r) >> 16) as u16;
    // ½ − 2xr² in units of 2⁻³¹: 2xr² is x·r² in units of 2⁻³².
    let error = (1i32 << 30).wrapping_sub(umul(x, r_squared) as i32);
    let correction = mul_su((error >> 16) as i16, r) >> 15;
    (i32::from(r) + correction).clamp(0, i32::from(u16::MAX)) as u16
}

/// `s` normalised (see [`normalized`]) and `1/(2√x)` of it: (the root,
/// x, shift), for `s` > 0.
fn root_of(s: u32) -> (u16, u16, u8) {
    let (x, shift) = normalized(s);
    #[cfg(target_arch = "avr")]
    let root = avr::half_inverse_root(x, HALF_INVERSE_ROOT.as_ptr());
    #[cfg(not(target_arch = "avr"))]
    let root = half_inverse_root(x);
    (root, x, shift)
}

/// `1/√s` for `s` > 0; for zero, the largest value.
#[cfg_attr(target_arch = "avr", inline(never))]
pub fn inverse_sqrt(s: u32) -> InverseSqrt {
    if s == 0 {
        return InverseSqrt {
            mantissa: u16::MAX,
            shift: 15,
        };
    }
    let (root, _, shift) = root_of(s);
    InverseSqrt {
        mantissa: root.max(1 << 15),
        shift,
    }
}

/// `√s`, within one unit and [`INVERSE_SQRT_MAX_ERROR`].
#[cfg_attr(target_arch = "avr", inline(never))]
pub fn sqrt(s: u32) -> u16 {
    if s == 0 {
        return 0;
    }
    let (root, x, shift) = root_of(s);
    // √x = 2x · 1/(2√x), in units of 2⁻¹⁶; √s = √x · 2^(16 − shift).
    let root_x = (umul(x, root) >> 15).min(u32::from(u16::MAX));
    let root = (root_x + ((1u32 << shift) >> 1)) >> shift;
    root.min(u32::from(u16::MAX)) as u16
}

/// √(numerator / denominator) in 2⁻¹⁵, saturated at one, for a
/// `denominator` > 0: the numerator's normalised mantissa times one inverse
/// root, of the product of both mantissas (where a root of each would take
/// two). Within half a unit plus [`INVERSE_SQRT_MAX_ERROR`] of the value
/// below one, and within a unit of one above it.
#[cfg_attr(target_arch = "avr", inline(never))]
pub fn root_of_ratio(numerator: u32, denominator: u32) -> u16 {
    if numerator == 0 {
        return 0;
    }
    let (xn, kn) = normalized(numerator);
    let (xd, kd) = normalized(denominator);
    // n·d ≈ xn·xd · 2³² / 4^(kn + kd), so √(n/d) = n / √(n·d)
    // = xn·r · 2^(kp + kd − kn − 31) for 1/√(xn·xd) = r · 2^(kp − 31).
    let (root, _, kp) = root_of(umul(xn, xd));
    let shift = 16 + kn as i8 - kd as i8 - kp as i8;
    if shift <= 0 {
        return 1 << 15;
    }
    let value = (shr_u32(umul(xn, root), shift as u8 - 1) + 1) >> 1;
    value.min(1 << 15) as u16
}

/// The AVR assembly of [`normalized`] and of the table read and Newton step of
/// [`root_of`], the same bits as the Rust beside them.
#[cfg(target_arch = "avr")]
#[allow(unsafe_code)]
mod avr {
    use core::arch::asm;

    /// r5‥r2 = r17:r16 · r19:r18, unsigned; r15 is zero.
    macro_rules! unsigned_product {
        () => {
            concat!(
                "mul r16, r18\nmovw r2, r0\n",
                "mul r17, r19\nmovw r4, r0\n",
                "mul r16, r19\nadd r3, r0\nadc r4, r1\nadc r5, r15\n",
                "mul r17, r18\nadd r3, r0\nadc r4, r1\nadc r5, r15\n",
            )
        };
    }

    /// One Newton step r ← r + r·(½ − 2xr²)/2¹⁵ on r (r17:r16), x in
    /// r27:r26, clamped to [0, 2¹⁶).
    macro_rules! newton_step {
        () => {
            concat!(
                // r² / 2¹⁶
                "movw r18, r16\n",
                unsigned_product!(),
                // 2³⁰ − x·(r²/2¹⁶), its top half in r7:r6 (signed)
                "movw r18, r4\nmovw r8, r16\nmovw r16, r26\n",
                unsigned_product!(),
                "movw r16, r8\n",
                "clr r6\nclr r7\nclr r8\nldi r21, 0x40\nmov r9, r21\n",
                "sub r6, r2\nsbc r7, r3\nsbc r8, r4\nsbc r9, r5\n",
                // c = (e·r) / 2¹⁵, e signed and r not, as 24 bits in r6:r5:r4
                "movw r18, r8\n",
                unsigned_product!(),
                "sbrs r19, 7\nrjmp 1f\nsub r4, r16\nsbc r5, r17\n1:\n",
                "lsl r3\nrol r4\nrol r5\nsbc r6, r6\n",
                // r + c, clamped
                "add r16, r4\nadc r17, r5\nadc r6, r15\n",
                "brpl 2f\nclr r16\nclr r17\nrjmp 3f\n",
                "2:\ntst r6\nbreq 3f\nldi r16, 0xff\nldi r17, 0xff\n",
                "3:\n",
            )
        };
    }

    /// See `normalized`.
    #[inline(never)]
    pub(super) fn normalized(s: u32) -> (u16, u8) {
        let [s0, s1, s2, s3] = s.to_le_bytes();
        let (x, shift): (u16, u8);
        // SAFETY: register-only arithmetic; every register it writes is
        // declared.
        unsafe {
            asm!(
                "clr r15\nclr r20",
                // s < 2¹⁶: by 2¹⁶; s < 2²⁴: by 2⁸; then by 4 until ≥ 2³⁰
                "mov r21, r24\nor r21, r25\nbrne 1f\nmov r25, r23\nmov r24, r22\nclr r23\nclr r22\nldi r20, 8\n1:",
                "tst r25\nbrne 2f\nmov r25, r24\nmov r24, r23\nmov r23, r22\nclr r22\nsubi r20, 0xfc\n2:",
                "3:\ncpi r25, 0x40\nbrsh 4f\nlsl r22\nrol r23\nrol r24\nrol r25\nlsl r22\nrol r23\nrol r24\nrol r25\ninc r20\nrjmp 3b\n4:",
                // x: the top half, rounded by bit 15, at most 2¹⁶ − 1
                "lsl r23\nadc r24, r15\nadc r25, r15\nbrcc 5f\nldi r24, 0xff\nldi r25, 0xff\n5:",
                inout("r25r24") u16::from_le_bytes([s2, s3]) => x,
                inout("r23r22") u16::from_le_bytes([s0, s1]) => _,
                out("r20") shift,
                out("r15") _, out("r21") _,
                options(pure, nomem, nostack),
            );
        }
        (x, shift)
    }

    /// See `half_inverse_root`, with the table at `table` in flash, for
    /// `x` in [2¹⁴, 2¹⁶).
    #[inline(never)]
    pub(super) fn half_inverse_root(x: u16, table: *const u16) -> u16 {
        let root: u16;
        // SAFETY: reads two entries of the 25-entry table from flash;
        // register-only arithmetic otherwise; every register it writes is
        // declared, r1 is cleared.
        unsafe {
            asm!(
                "clr r15",
                // the entries at x / 2¹¹ − 8 and after it, from flash
                "mov r21, r27\nlsr r21\nlsr r21\nlsr r21\nsubi r21, 8\nlsl r21\nadd r30, r21\nadc r31, r15",
                "lpm r16, Z+\nlpm r17, Z+\nlpm r18, Z+\nlpm r19, Z",
                // between = x / 2³ mod 2⁸ in r22, the step low − high in r21:r20
                "mov r22, r26\nlsr r22\nlsr r22\nlsr r22\nmov r23, r27\nswap r23\nlsl r23\nandi r23, 0xe0\nor r22, r23",
                "movw r20, r16\nsub r20, r18\nsbc r21, r19",
                // r = low − (step · between) / 2⁸
                "mul r20, r22\nmov r2, r1\nmul r21, r22\nadd r2, r0\nmov r3, r1\nadc r3, r15",
                "sub r16, r2\nsbc r17, r3",
                newton_step!(),
                "clr r1",
                in("r27r26") x,
                inout("r31r30") table => _,
                out("r17r16") root,
                out("r2") _, out("r3") _, out("r4") _, out("r5") _, out("r6") _, out("r7") _,
                out("r8") _, out("r9") _, out("r15") _, out("r18") _, out("r19") _,
                out("r20") _, out("r21") _, out("r22") _, out("r23") _,
                options(nostack, readonly),
            );
        }
        root
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inverse_value(r: InverseSqrt) -> f64 {
        f64::from(r.mantissa) * 2f64.powi(i32::from(r.shift) - 31)
    }

    #[test]
    fn inverse_square_roots_are_within_the_format_everywhere() {
        let mut s = 1u64;
        let mut worst = 0.0f64;
        while s < u64::from(u32::MAX) {
            for v in [s, s + s / 3, s * 2 - 1] {
                let v = v.min(u64::from(u32::MAX)) as u32;
                let exact = 1.0 / f64::from(v).sqrt();
                worst = worst.max((inverse_value(inverse_sqrt(v)) / exact - 1.0).abs());
            }
            s = s * 9 / 8 + 1;
        }
        assert!(worst < INVERSE_SQRT_MAX_ERROR, "{worst}");
    }

    #[test]
    fn roots_of_ratios_are_within_the_format() {
        let mut worst = 0.0f64;
        let mut d = 1u64;
        while d <= u64::from(u32::MAX) {
            for n in [
                0,
                1,
                d / 3,
                d / 2,
                d * 7 / 8,
                d - 1,
                d,
                d + 1,
                d * 2,
                d * 1000,
            ] {
                let (n, d) = (n.min(u64::from(u32::MAX)) as u32, d as u32);
                let exact = (f64::from(n) / f64::from(d)).sqrt().min(1.0) * 32768.0;
                let got = f64::from(root_of_ratio(n, d));
                worst = worst.max((got - exact).abs() - exact * INVERSE_SQRT_MAX_ERROR);
            }
            d = d * 5 / 4 + 1;
        }
        assert!(worst <= 1.0, "{worst} units beyond the bound");
        // A quotient so large that its exponent leaves nothing to shift is
        // one exactly; any other of one or more, one to within a unit.
        for (n, d) in [(1u32 << 30, 1u32), (u32::MAX, 3), (u32::MAX, 1)] {
            assert_eq!(root_of_ratio(n, d), 1 << 15, "{n} / {d}");
        }
        for (n, d) in [
            (4u32, 4u32),
            (5, 4),
            (1000, 999),
            (u32::MAX, u32::MAX),
            (1 << 20, 3),
        ] {
            assert!(root_of_ratio(n, d) >= (1 << 15) - 1, "{n} / {d}");
        }
    }

    #[test]
    fn roots_of_random_ratios_are_within_the_format() {
        let mut state = 0x9e37_79b9u32;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 17;
            state ^= state << 5;
            state
        };
        for _ in 0..200_000 {
            let (a, b) = (next() >> (next() & 31), next() >> (next() & 31));
            let (n, d) = (a.min(b), a.max(b).max(1));
            let exact = (f64::from(n) / f64::from(d)).sqrt() * 32768.0;
            let got = f64::from(root_of_ratio(n, d));
            let bound = 0.5 + exact * INVERSE_SQRT_MAX_ERROR;
            assert!(
                (got - exact).abs() <= bound,
                "{n} / {d}: {got}, exactly {exact}"
            );
        }
    }

    #[test]
    fn square_roots_are_within_one_unit() {
        for v in (0..=u32::MAX)
            .step_by(104_729)
            .chain([0, 1, 2, 3, 4, 255, 256, 65535, u32::MAX])
        {
            let exact = f64::from(v).sqrt();
            let bound = 1.0 + exact * INVERSE_SQRT_MAX_ERROR;
            assert!(
                (f64::from(sqrt(v)) - exact).abs() <= bound,
                "{v}: {}",
                sqrt(v)
            );
        }
    }
}
