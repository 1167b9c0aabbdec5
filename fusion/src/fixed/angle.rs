//! Angles as binary fractions of a turn: an `i32` counts 2⁻³² turns, so
//! that wrapping around ±180° is the integer's own wrap. `atan2` is one
//! short division and a degree-9 polynomial (within 5·10⁻⁵ rad); the
//! conversion to millidegrees is exact to the rounding.

use super::product::{mul_hi, shr_round, umul};

/// A quarter turn in 2⁻³² turns.
pub const QUARTER_TURN: i32 = 1 << 30;

/// atan(t)/t for t ∈ [0, 1] as a polynomial in t², coefficients scaled by
/// 2³³/(2π) (a near-minimax fit, within 1.2·10⁻⁵ rad of atan).
const ATAN_POLYNOMIAL: [i32; 5] = [
    1_366_947_847,
    -451_570_442,
    246_304_204,
    -116_424_388,
    28_500_288,
];

/// The largest error of [`atan2`], radians (tested over its input range).
pub const ATAN2_MAX_ERROR_RAD: f64 = 5e-5;

/// `round(small · 2¹⁵ / big)` for `small ≤ big`, `big > 0`: in [0, 2¹⁵].
#[inline(always)]
fn ratio_q15(small: u16, big: u16) -> u16 {
    #[cfg(target_arch = "avr")]
    {
        avr::ratio_q15(small, big)
    }
    #[cfg(not(target_arch = "avr"))]
    {
        (((u32::from(small) << 15) + u32::from(big) / 2) / u32::from(big)) as u16
    }
}

/// atan(t) for t = `t_q15` · 2⁻¹⁵ ∈ [0, 1], in 2⁻³² turns.
fn atan_turns(t_q15: u16) -> i32 {
    let t_squared = (umul(t_q15, t_q15) >> 14).min(u32::from(u16::MAX)) as u16;
    let mut value = ATAN_POLYNOMIAL[4];
    for &coefficient in ATAN_POLYNOMIAL[..4].iter().rev() {
        value = coefficient + mul_hi(value, t_squared);
    }
    mul_hi(value, t_q15)
}

/// The four-quadrant arctangent of `y / x`, in 2⁻³² turns (so ±2³¹ is
/// ±180°); zero when both are zero.
#[inline(never)]
pub fn atan2(y: i32, x: i32) -> i32 {
    let (ax, ay) = (x.unsigned_abs(), y.unsigned_abs());
    let steep = ay > ax;
    let (big, small) = if steep { (ay, ax) } else { (ax, ay) };
    if big == 0 {
        return 0;
    }
    let mut big16 = big;
    let mut small16 = small;
    while big16 > u32::from(u16::MAX) {
        big16 >>= 1;
        small16 >>= 1;
    }
    let mut angle = atan_turns(ratio_q15(small16 as u16, big16 as u16));
    if steep {
        angle = QUARTER_TURN - angle;
    }
    if x < 0 {
        angle = (2 * QUARTER_TURN as u32).wrapping_sub(angle as u32) as i32;
    }
    if y < 0 {
        angle = angle.wrapping_neg();
    }
    angle
}

/// An angle in 2⁻³² turns in millidegrees, rounded (360 000 / 2³² is
/// 22 500 / 2²⁸ exactly).
#[inline(never)]
pub fn turns_to_millidegrees(angle: i32) -> i32 {
    shr_round(mul_hi(angle, 22_500), 12)
}

/// Hand-written AVR code for the division.
#[cfg(target_arch = "avr")]
#[allow(unsafe_code)]
mod avr {
    use core::arch::asm;

    /// Restoring division, one quotient bit a step; the remainder's 17th
    /// bit is the carry.
    #[inline(always)]
    pub(super) fn ratio_q15(small: u16, big: u16) -> u16 {
        let [mut s0, mut s1] = small.to_le_bytes();
        let [b0, b1] = big.to_le_bytes();
        let (q0, q1): (u8, u8);
        // SAFETY: register-only arithmetic and branches to local labels.
        unsafe {
            asm!(
                "clr {q0}\nclr {q1}",
                // bit 15 (small = big), shifted up to its place by the 15 steps
                "cp {s0}, {b0}\ncpc {s1}, {b1}\nbrlo 1f",
                "sub {s0}, {b0}\nsbc {s1}, {b1}\nldi {q0}, 1",
                "1:",
                "ldi {n}, 15",
                "2:",
                "lsl {q0}\nrol {q1}",
                "lsl {s0}\nrol {s1}",
                "brcs 3f",
                "cp {s0}, {b0}\ncpc {s1}, {b1}\nbrlo 4f",
                "3:",
                "sub {s0}, {b0}\nsbc {s1}, {b1}\ninc {q0}",
                "4:",
                "dec {n}\nbrne 2b",
                // round: twice the remainder ≥ big
                "lsl {s0}\nrol {s1}\nbrcs 5f",
                "cp {s0}, {b0}\ncpc {s1}, {b1}\nbrlo 6f",
                "5:",
                "subi {q0}, 0xff\nsbci {q1}, 0xff",
                "6:",
                s0 = inout(reg) s0, s1 = inout(reg) s1,
                b0 = in(reg) b0, b1 = in(reg) b1,
                q0 = out(reg_upper) q0, q1 = out(reg_upper) q1,
                n = out(reg_upper) _,
                options(pure, nomem, nostack),
            );
        }
        let _ = (s0, s1);
        u16::from_le_bytes([q0, q1])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::f64::consts::PI;

    fn radians(turns: i32) -> f64 {
        f64::from(turns) * 2.0 * PI / 4_294_967_296.0
    }

    #[test]
    fn ratios_round_to_nearest() {
        assert_eq!(ratio_q15(1, 3), 10_923);
        assert_eq!(ratio_q15(7, 7), 1 << 15);
        assert_eq!(ratio_q15(0, 1), 0);
        assert_eq!(ratio_q15(u16::MAX - 1, u16::MAX), 32_767);
    }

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
                let exact = y.atan2(x);
                let ours = radians(atan2(y as i32, x as i32));
                let mut error = (ours - exact).abs();
                if error > PI {
                    error = 2.0 * PI - error;
                }
                // A radius of 3 has coarse inputs: compare with its own atan.
                worst = worst.max(error);
            }
        }
        assert!(worst < ATAN2_MAX_ERROR_RAD, "{worst}");
        assert_eq!(atan2(0, 0), 0);
        assert_eq!(atan2(0, -5), i32::MIN); // ±180° is the wrap
        assert_eq!(atan2(5, 0), QUARTER_TURN);
        assert_eq!(atan2(-5, 0), -QUARTER_TURN);
        let diagonal = atan2(i32::MIN, i32::MIN).wrapping_sub(-3 * (QUARTER_TURN / 2));
        assert!(radians(diagonal).abs() < ATAN2_MAX_ERROR_RAD);
    }

    #[test]
    fn millidegrees_of_a_turn() {
        assert_eq!(turns_to_millidegrees(QUARTER_TURN), 90_000);
        assert_eq!(turns_to_millidegrees(-QUARTER_TURN), -90_000);
        assert_eq!(turns_to_millidegrees(i32::MIN), -180_000);
        assert_eq!(turns_to_millidegrees(11_930_465), 1_000); // 2³²/360 000 ≈ 11 930.5 per mdeg
    }
}
