//! Angles in millidegrees: the four-quadrant arctangent, for the Euler
//! angles (one 16-bit division to the tangent of an angle within 45°, a
//! degree-9 polynomial in 16-bit products for that angle as a fraction of
//! 45°, and the octant it lies in; within 6·10⁻⁵ rad, 0.003°, everywhere),
//! and the cosine and sine of half an angle, for a quaternion made from
//! angles ([`half_angle`]).

use super::product::{mul_hi, umul};

/// The largest error of [`atan2`], radians (tested over its input range).
pub const ATAN2_MAX_ERROR_RAD: f64 = 6e-5;

/// atan(t) / (π/4) = t·(1 + Q(t²)) for t ∈ [0, 1]: Q's coefficients in
/// 2⁻¹⁵, constant term first (a minimax fit, adjusted for the rounding of
/// the evaluation below).
const ATAN_POLYNOMIAL: [i16; 5] = [8949, -13782, 7516, -3552, 869];

/// atan2(y, x) in m°, in [−180 000, 180 000]; zero when both are zero.
#[cfg_attr(target_arch = "avr", inline(never))]
pub fn atan2(y: i32, x: i32) -> i32 {
    #[cfg(target_arch = "avr")]
    {
        avr::atan2(y, x, ATAN_POLYNOMIAL.as_ptr_range().end)
    }
    #[cfg(not(target_arch = "avr"))]
    {
        let (ax, ay) = (x.unsigned_abs(), y.unsigned_abs());
        let steep = ay > ax;
        let (mut big, mut small) = if steep { (ay, ax) } else { (ax, ay) };
        if big == 0 {
            return 0;
        }
        // Both to 16 bits by the same shift.
        while big > 0xffff {
            big >>= 1;
            small >>= 1;
        }
        // t = small/big in 2⁻¹⁵, rounded, then the polynomial in u = t².
        let t = ((small << 15) + big / 2) / big;
        let u = ((t * t) >> 14).min(0xffff) as i32;
        let mut q = i32::from(ATAN_POLYNOMIAL[4]);
        for &c in ATAN_POLYNOMIAL[..4].iter().rev() {
            q = i32::from(c) + ((q * u + (1 << 15)) >> 16);
        }
        let fraction = t as i32 + ((q * t as i32 + (1 << 14)) >> 15); // of 45°, in 2⁻¹⁵
        let mut angle = (fraction * 45_000 + (1 << 14)) >> 15;
        if steep {
            angle = 90_000 - angle;
        }
        if x < 0 {
            angle = 180_000 - angle;
        }
        if y < 0 {
            angle = -angle;
        }
        angle
    }
}

/// The cosine and sine of half an angle, in 2⁻¹⁶ (each at most 2¹⁶ − 1).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct HalfAngle {
    /// cos(θ/2), never negative for |θ| ≤ 180°.
    pub cos: u16,
    /// |sin(θ/2)|.
    pub sin: u16,
    /// Whether sin(θ/2) is negative.
    pub negative: bool,
}

/// The largest error of [`half_angle`]'s cosine and sine, in 2⁻¹⁶ (tested
/// over its whole range).
pub const HALF_ANGLE_MAX_ERROR: f64 = 5.0;

/// `angle_mdeg` m° (limited to ±180°) in radians as a quarter angle, in
/// 2⁻¹⁷ rad per m°, times 2¹⁶: π/720 000 · 2³³.
const QUARTER_RADIANS_PER_MDEG: u16 = 37_481;

/// 1/6, 1/120, 1/5040 in 2⁻¹⁶: the sine's Taylor series to u⁷.
const SINE_TERMS: [u16; 3] = [10_923, 546, 13];
/// 1/2, 1/24, 1/720, 1/40 320 in 2⁻¹⁶: the cosine's Taylor series to u⁸.
const COSINE_TERMS: [u16; 4] = [32_768, 2_731, 91, 2];

/// `a · b / 2¹⁶`, rounded, for two unsigned 16-bit values.
fn umul_q16(a: u16, b: u16) -> u16 {
    ((umul(a, b) + (1 << 15)) >> 16) as u16
}

/// cos and sin of half of `angle_mdeg` (an Euler angle, m°): the sine and
/// cosine of a quarter of it, within 45° where their Taylor series to u⁷
/// and u⁸ are exact to 3·10⁻⁷ (Horner's rule, every product 16 × 16 bits
/// with the quarter angle itself in 2⁻¹⁷), then doubled (sin 2u = 2·sin
/// u·cos u, cos 2u = 1 − 2·sin² u). Within [`HALF_ANGLE_MAX_ERROR`].
pub fn half_angle(angle_mdeg: i32) -> HalfAngle {
    let magnitude = angle_mdeg.unsigned_abs().min(180_000) as i32;
    let u17 = mul_hi(magnitude, QUARTER_RADIANS_PER_MDEG); // at most 102 944
    let u = ((u17 + 1) >> 1) as u16; // 2⁻¹⁶
    let u2 = umul_q16(u, u);
    // Every bracket is positive for u ≤ π/4: u16 all along.
    let [s3, s5, s7] = SINE_TERMS;
    let odd = umul_q16(u2, s3 - umul_q16(u2, s5 - umul_q16(u2, s7)));
    let sin17 = u17 - ((umul(u, odd) + (1 << 14)) >> 15) as i32; // 2⁻¹⁷
    let [c2, c4, c6, c8] = COSINE_TERMS;
    let even = umul_q16(
        u2,
        c2 - umul_q16(u2, c4 - umul_q16(u2, c6 - umul_q16(u2, c8))),
    );
    let cos = (65_536 - u32::from(even)).min(0xffff) as u16;
    let sin16 = (sin17 + 1) >> 1;
    HalfAngle {
        cos: (65_536 - mul_hi(sin17, sin16 as u16)).clamp(0, 0xffff) as u16,
        sin: mul_hi(sin17, cos).min(0xffff) as u16,
        negative: angle_mdeg < 0,
    }
}

/// The AVR assembly of [`atan2`], the same bits as the Rust beside it.
#[cfg(target_arch = "avr")]
#[allow(unsafe_code)]
mod avr {
    use core::arch::asm;

    /// One Horner step q ← c + (q·u + 2¹⁵) / 2¹⁶: q in r21:r20 (signed), u
    /// in r19:r18, the next coefficient read backwards (−Z); r2 is zero.
    macro_rules! horner_step {
        () => {
            concat!(
                "mul r20, r18\nmovw r4, r0\n",
                "mul r21, r19\nmovw r6, r0\n",
                "mul r20, r19\nadd r5, r0\nadc r6, r1\nadc r7, r2\n",
                "mul r21, r18\nadd r5, r0\nadc r6, r1\nadc r7, r2\n",
                "sbrs r21, 7\nrjmp 1f\nsub r6, r18\nsbc r7, r19\n1:\n",
                "ldi r16, 0x80\nadd r5, r16\nadc r6, r2\nadc r7, r2\n",
                "ld r17, -Z\nld r16, -Z\nadd r16, r6\nadc r17, r7\nmovw r20, r16\n",
            )
        };
    }

    /// `K − r25‥r22` for a constant K of bytes k0‥k2 (k3 zero).
    macro_rules! from_constant {
        ($k0:literal $k1:literal $k2:literal) => {
            concat!(
                "ldi r16, ",
                $k0,
                "\nldi r17, ",
                $k1,
                "\nldi r18, ",
                $k2,
                "\nclr r19\n",
                "sub r16, r22\nsbc r17, r23\nsbc r18, r24\nsbc r19, r25\n",
                "movw r22, r16\nmovw r24, r18\n",
            )
        };
    }

    /// See `atan2`; `end` points just past the polynomial's coefficients.
    #[inline(never)]
    pub(super) fn atan2(y: i32, x: i32, end: *const i16) -> i32 {
        let [y0, y1, y2, y3] = y.to_le_bytes();
        let [x0, x1, x2, x3] = x.to_le_bytes();
        let (a0, a1, a2, a3): (u8, u8, u8, u8);
        // SAFETY: reads the five coefficients before `end`; register-only
        // arithmetic otherwise; every register it writes is declared, r1 is
        // cleared at the end.
        unsafe {
            asm!(
                "clr r2\nclr r3",
                // |y| (r3 bit 1: y < 0), |x| (bit 0: x < 0)
                "sbrs r25, 7\nrjmp 1f\nldi r16, 2\nor r3, r16",
                "com r22\ncom r23\ncom r24\ncom r25\nsubi r22, 0xff\nsbci r23, 0xff\nsbci r24, 0xff\nsbci r25, 0xff\n1:",
                "sbrs r21, 7\nrjmp 1f\ninc r3",
                "com r18\ncom r19\ncom r20\ncom r21\nsubi r18, 0xff\nsbci r19, 0xff\nsbci r20, 0xff\nsbci r21, 0xff\n1:",
                // the larger in r25‥r22, the smaller in r21‥r18; steep (|y| > |x|): bit 2
                "cp r18, r22\ncpc r19, r23\ncpc r20, r24\ncpc r21, r25\nbrsh 1f",
                "ldi r16, 4\nor r3, r16\nrjmp 2f",
                "1:\nmovw r4, r22\nmovw r6, r24\nmovw r22, r18\nmovw r24, r20\nmovw r18, r4\nmovw r20, r6",
                "2:\nmov r16, r22\nor r16, r23\nor r16, r24\nor r16, r25\nbrne 3f",
                "rjmp 9f",
                // both to 16 bits: a whole byte, then single bits
                "3:\ntst r25\nbreq 4f\nmov r22, r23\nmov r23, r24\nmov r24, r25\nclr r25",
                "mov r18, r19\nmov r19, r20\nmov r20, r21\nclr r21",
                "4:\ntst r24\nbreq 5f\nlsr r24\nror r23\nror r22\nlsr r20\nror r19\nror r18\nrjmp 4b",
                // t = small·2¹⁵ / big rounded, restoring division, in r21:r20
                "5:\nclr r20\nclr r21",
                "cp r18, r22\ncpc r19, r23\nbrlo 1f\nsub r18, r22\nsbc r19, r23\nldi r20, 1",
                "1:\nldi r16, 15",
                "2:\nlsl r20\nrol r21\nlsl r18\nrol r19\nbrcs 3f\ncp r18, r22\ncpc r19, r23\nbrlo 4f",
                "3:\nsub r18, r22\nsbc r19, r23\ninc r20",
                "4:\ndec r16\nbrne 2b",
                "lsl r18\nrol r19\nbrcs 5f\ncp r18, r22\ncpc r19, r23\nbrlo 6f",
                "5:\nsubi r20, 0xff\nsbci r21, 0xff",
                "6:\nmovw r8, r20",
                // u = min(t² / 2¹⁴, 2¹⁶ − 1) in r19:r18
                "mul r20, r20\nmovw r4, r0\nmul r21, r21\nmovw r6, r0",
                "mul r20, r21\nadd r5, r0\nadc r6, r1\nadc r7, r2\nadd r5, r0\nadc r6, r1\nadc r7, r2",
                "lsl r5\nrol r6\nrol r7\nlsl r5\nrol r6\nrol r7\nmovw r18, r6",
                "brcc 7f\nldi r18, 0xff\nldi r19, 0xff\n7:",
                // Q(u) by Horner, from the highest coefficient
                "ld r21, -Z\nld r20, -Z\nldi r16, 4\nmov r10, r16\n30:",
                horner_step!(),
                "dec r10\nbrne 30b",
                // fraction of 45° = t + (Q·t + 2¹⁴) / 2¹⁵ in r17:r16
                "movw r18, r8",
                "mul r20, r18\nmovw r4, r0\nmul r21, r19\nmovw r6, r0",
                "mul r20, r19\nadd r5, r0\nadc r6, r1\nadc r7, r2",
                "mul r21, r18\nadd r5, r0\nadc r6, r1\nadc r7, r2",
                "sbrs r21, 7\nrjmp 1f\nsub r6, r18\nsbc r7, r19\n1:",
                "ldi r16, 0x40\nadd r5, r16\nadc r6, r2\nadc r7, r2",
                "lsl r5\nrol r6\nrol r7\nmovw r16, r8\nadd r16, r6\nadc r17, r7",
                // m° = (fraction·45 000 + 2¹⁴) / 2¹⁵ in r23:r22
                "ldi r18, 0xc8\nldi r19, 0xaf",
                "mul r16, r18\nmovw r4, r0\nmul r17, r19\nmovw r6, r0",
                "mul r16, r19\nadd r5, r0\nadc r6, r1\nadc r7, r2",
                "mul r17, r18\nadd r5, r0\nadc r6, r1\nadc r7, r2",
                "ldi r16, 0x40\nadd r5, r16\nadc r6, r2\nadc r7, r2",
                "lsl r5\nrol r6\nrol r7\nmovw r22, r6\nclr r24\nclr r25",
                // the octant: 90° − a if steep, 180° − a for x < 0, −a for y < 0
                "sbrs r3, 2\nrjmp 1f",
                from_constant!("0x90" "0x5f" "0x01"),
                "1:\nsbrs r3, 0\nrjmp 1f",
                from_constant!("0x20" "0xbf" "0x02"),
                "1:\nsbrs r3, 1\nrjmp 8f",
                "com r22\ncom r23\ncom r24\ncom r25\nsubi r22, 0xff\nsbci r23, 0xff\nsbci r24, 0xff\nsbci r25, 0xff",
                "rjmp 8f",
                "9:\nclr r22\nclr r23\nclr r24\nclr r25",
                "8:\nclr r1",
                inout("r22") y0 => a0, inout("r23") y1 => a1, inout("r24") y2 => a2, inout("r25") y3 => a3,
                inout("r18") x0 => _, inout("r19") x1 => _, inout("r20") x2 => _, inout("r21") x3 => _,
                inout("r31r30") end => _,
                out("r2") _, out("r3") _, out("r4") _, out("r5") _, out("r6") _, out("r7") _,
                out("r8") _, out("r9") _, out("r10") _, out("r16") _, out("r17") _,
                options(nostack, readonly),
            );
        }
        i32::from_le_bytes([a0, a1, a2, a3])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::f64::consts::PI;

    #[test]
    fn atan2_is_within_its_bound_in_every_octant() {
        let mut worst = 0.0f64;
        for i in 0..20_000 {
            let angle = f64::from(i) / 20_000.0 * 2.0 * PI - PI;
            for radius in [3.0, 1000.0, 30_000.0, 2.0e9] {
                let (y, x) = (
                    (radius * angle.sin()).round(),
                    (radius * angle.cos()).round(),
                );
                // Integer inputs: compare with their own arctangent.
                let exact = y.atan2(x);
                let ours = f64::from(atan2(y as i32, x as i32)) / 1000.0 * PI / 180.0;
                let mut error = (ours - exact).abs();
                if error > PI {
                    error = 2.0 * PI - error;
                }
                worst = worst.max(error);
            }
        }
        assert!(worst < ATAN2_MAX_ERROR_RAD, "{worst}");
        assert_eq!(atan2(0, 0), 0);
        assert_eq!(atan2(0, -5), 180_000);
        assert_eq!(atan2(5, 0), 90_000);
        assert_eq!(atan2(-5, 0), -90_000);
        assert_eq!(atan2(i32::MIN, i32::MIN), -135_000);
        assert_eq!(atan2(i32::MAX, i32::MAX), 45_000);
    }

    #[test]
    fn half_angles_are_within_their_bound_everywhere() {
        let mut worst = 0.0f64;
        for mdeg in -180_000..=180_000 {
            let h = half_angle(mdeg);
            let half = f64::from(mdeg) / 1000.0 * PI / 360.0;
            let sin = f64::from(h.sin) * if h.negative { -1.0 } else { 1.0 };
            let errors = [
                (f64::from(h.cos) - half.cos() * 65_536.0).abs(),
                (sin - half.sin() * 65_536.0).abs(),
            ];
            worst = worst.max(errors[0]).max(errors[1]);
        }
        assert!(worst < HALF_ANGLE_MAX_ERROR, "{worst}");
        assert_eq!(half_angle(0).cos, 0xffff);
        assert_eq!(half_angle(i32::MIN), half_angle(-180_000));
        assert_eq!(half_angle(i32::MAX), half_angle(180_000));
    }
}
