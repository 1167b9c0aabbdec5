//! Average subtraction (thesis 3.1, mode 2): the gyroscope's bias is the
//! mean over a stationary window, subtracted from every later reading; the
//! accelerometer's offsets too when the device is known to lie level.
//!
//! In integers: the window sums readings in LSB (deviations from its first
//! gyroscope reading, so that the squares for the variance stay small),
//! and the bias is kept to 2⁻⁸ LSB: half a unit of a ±250 °/s reading would
//! drift 0.2° a minute.

use crate::fixed::product::{mul, saturate_i16, umul};

/// What a stationary window found, in LSB.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Calibration {
    /// Mean gyroscope reading, the zero-rate offset, in 2⁻⁸ LSB.
    pub gyro_bias_q8: [i32; 3],
    /// Mean accelerometer reading: the rest direction of gravity, far less
    /// noisy than any single reading.
    pub accel_mean: [i16; 3],
    /// The mean accelerometer reading minus the ideal one (±1 g on the axis
    /// closest to up, 0 on the others): what a level device reads too much.
    pub accel_offset: [i16; 3],
    /// The largest variance of a gyroscope axis over the window, LSB². A
    /// large value means the device moved while it was calibrated.
    pub gyro_variance: u32,
}

/// The sums of a window being recorded.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CalibrationWindow {
    count: u16,
    elapsed_us: u32,
    first_gyro: [i16; 3],
    gyro_deviations: [i32; 3],
    gyro_squares: [u32; 3],
    accel_sums: [i32; 3],
}

impl CalibrationWindow {
    /// Readings added so far.
    pub fn count(&self) -> u16 {
        self.count
    }

    /// Time covered so far, µs.
    pub fn elapsed_us(&self) -> u32 {
        self.elapsed_us
    }

    /// Whether the window can take another reading (it holds at most
    /// 65 535).
    pub fn is_full(&self) -> bool {
        self.count == u16::MAX
    }

    /// Adds one reading, `dt_us` after the previous one.
    #[cfg_attr(target_arch = "avr", inline(never))]
    pub fn add(&mut self, gyro: &[i16; 3], accel: &[i16; 3], dt_us: u16) {
        if self.count == 0 {
            self.first_gyro = *gyro;
        }
        self.count = self.count.saturating_add(1);
        self.elapsed_us = self.elapsed_us.saturating_add(u32::from(dt_us));
        for i in 0..3 {
            let deviation =
                saturate_i16(i32::from(gyro[i]) - i32::from(self.first_gyro[i])).max(-32767);
            self.gyro_deviations[i] += i32::from(deviation);
            self.gyro_squares[i] =
                self.gyro_squares[i].saturating_add(mul(deviation, deviation) as u32);
            self.accel_sums[i] += i32::from(accel[i]);
        }
    }
}

/// A recorded window turned into its [`Calibration`] one quotient a sample
/// ([`step`](Self::step)): the AVR has no divider, and the thirteen
/// divisions of a whole calibration in one sample made it the slowest the
/// pipeline had (10,000 cycles against 6,000); a part costs about what a
/// sample of the window does.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Finishing {
    by_count: Divisor,
    calibration: Calibration,
    /// ⌊|Σd|/n⌋ of the axis in hand.
    mean_deviation: u32,
    /// The next part: 0 the reciprocal, then four quotients an axis, then
    /// the offsets.
    next: u8,
}

impl Finishing {
    /// Parts [`step`](Self::step) takes.
    pub const STEPS: u8 = 14;

    /// Does the next part of `window`'s calibration (a window with at least
    /// one reading); true once the last is done and
    /// [`calibration`](Self::calibration) is complete, with the ideal
    /// accelerometer reading `lsb_per_g` on the axis closest to up.
    #[cfg_attr(target_arch = "avr", inline(never))]
    pub fn step(&mut self, window: &CalibrationWindow, lsb_per_g: u16) -> bool {
        let part = self.next;
        self.next = self.next.saturating_add(1);
        let by_count = self.by_count;
        let c = &mut self.calibration;
        if part == 0 {
            self.by_count = Divisor::new(window.count);
            return false;
        }
        if part >= Self::STEPS - 1 {
            let ideal = ideal_rest_reading(c.accel_mean, lsb_per_g);
            for ((offset, mean), ideal) in c.accel_offset.iter_mut().zip(&c.accel_mean).zip(&ideal)
            {
                *offset = mean.saturating_sub(*ideal);
            }
            return true;
        }
        let axis = usize::from((part - 1) >> 2);
        let sum = window.gyro_deviations[axis];
        let magnitude = sum.unsigned_abs();
        match (part - 1) & 3 {
            // Σd·256/n exactly to the rounding toward zero, in 32 bits:
            // ⌊|Σd|/n⌋·256 + ⌊(|Σd| mod n)·256/n⌋.
            0 => self.mean_deviation = by_count.quotient(magnitude),
            1 => {
                let mean = self.mean_deviation;
                let remainder = magnitude - mean * by_count.n;
                let mean_deviation_q8 =
                    with_sign_of(sum, (mean << 8) + by_count.quotient(remainder << 8));
                c.gyro_bias_q8[axis] =
                    (i32::from(window.first_gyro[axis]) << 8) + mean_deviation_q8;
            }
            2 => {
                // The mean deviation is below 2¹⁵, its square exact in 32 bits.
                let mean = self.mean_deviation as u16;
                let mean_square = by_count.quotient(window.gyro_squares[axis]);
                let variance = mean_square.saturating_sub(umul(mean, mean));
                c.gyro_variance = c.gyro_variance.max(variance);
            }
            _ => {
                // Rounded to nearest, half away from zero.
                let accel = window.accel_sums[axis];
                let half = by_count.n / 2;
                c.accel_mean[axis] =
                    with_sign_of(accel, by_count.quotient(accel.unsigned_abs() + half)) as i16;
            }
        }
        false
    }

    /// The calibration, complete once [`step`](Self::step) said so.
    pub fn calibration(&self) -> &Calibration {
        &self.calibration
    }
}

/// Exact division of 32-bit values by one count, with a single division
/// for all of them: the AVR has no divider, and each 32-bit division
/// takes about 600 cycles where this takes a fraction of that.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
struct Divisor {
    n: u32,
    /// ⌊(2³² − 1)/n⌋.
    inverse: u32,
}

impl Divisor {
    fn new(count: u16) -> Self {
        let n = u32::from(count.max(1));
        Self {
            n,
            inverse: u32::MAX / n,
        }
    }

    /// ⌊x/n⌋: the top half of x·inverse is that or one less (the inverse
    /// is short of 2³²/n by at most one, which costs x/2³² < 1), and one
    /// comparison of the remainder settles which.
    #[cfg_attr(target_arch = "avr", inline(never))]
    fn quotient(&self, x: u32) -> u32 {
        let q = mul_high(x, self.inverse);
        if x - q * self.n >= self.n {
            q + 1
        } else {
            q
        }
    }
}

/// `magnitude` with the sign of `value`.
fn with_sign_of(value: i32, magnitude: u32) -> i32 {
    let magnitude = magnitude as i32;
    if value < 0 {
        magnitude.wrapping_neg()
    } else {
        magnitude
    }
}

/// ⌊a·b / 2³²⌋ from four 16 × 16-bit products (no 64-bit arithmetic).
fn mul_high(a: u32, b: u32) -> u32 {
    let (a_high, a_low) = ((a >> 16) as u16, a as u16);
    let (b_high, b_low) = ((b >> 16) as u16, b as u16);
    let cross = [umul(a_high, b_low), umul(a_low, b_high)];
    let middle = (umul(a_low, b_low) >> 16) + (cross[0] & 0xffff) + (cross[1] & 0xffff);
    umul(a_high, b_high) + (cross[0] >> 16) + (cross[1] >> 16) + (middle >> 16)
}

/// The reading an ideal accelerometer gives at rest in the orientation
/// closest to `mean`: ±1 g on the axis with the largest magnitude, 0
/// elsewhere.
fn ideal_rest_reading(mean: [i16; 3], lsb_per_g: u16) -> [i16; 3] {
    let [x, y, z] = [
        mean[0].unsigned_abs(),
        mean[1].unsigned_abs(),
        mean[2].unsigned_abs(),
    ];
    let axis = if x >= y && x >= z {
        0
    } else if y >= z {
        1
    } else {
        2
    };
    let one_g = lsb_per_g.min(i16::MAX as u16) as i16;
    let mut ideal = [0; 3];
    ideal[axis] = if mean[axis] < 0 { -one_g } else { one_g };
    ideal
}

#[cfg(test)]
mod tests {
    use super::*;

    impl CalibrationWindow {
        /// Every step of a [`Finishing`] at once.
        fn finish(&self, lsb_per_g: u16) -> Option<Calibration> {
            if self.count == 0 {
                return None;
            }
            let mut finishing = Finishing::default();
            while !finishing.step(self, lsb_per_g) {}
            Some(*finishing.calibration())
        }
    }

    #[test]
    fn the_divisor_divides_exactly() {
        let values = (0..=u32::MAX).step_by(7_919_993).chain([
            0,
            1,
            2,
            u32::MAX - 1,
            u32::MAX,
            1 << 31,
            (1 << 31) - 1,
        ]);
        for x in values {
            for n in [1u16, 2, 3, 7, 200, 1000, 1001, 4095, 32768, 65534, 65535] {
                let d = Divisor::new(n);
                assert_eq!(d.quotient(x), x / u32::from(n), "{x} / {n}");
            }
        }
        for (a, b) in [
            (u32::MAX, u32::MAX),
            (0x1234_5678, 0x9abc_def0),
            (1 << 31, 3),
        ] {
            assert_eq!(mul_high(a, b), ((u64::from(a) * u64::from(b)) >> 32) as u32);
        }
    }

    #[test]
    fn means_become_biases_and_gravity_stays_on_the_up_axis() {
        let mut window = CalibrationWindow::default();
        window.add(&[100, -200, 5], &[300, -150, 16900], 5000);
        window.add(&[103, -203, 5], &[302, -152, 16902], 5000);
        let c = window.finish(16384).unwrap();
        assert_eq!(c.gyro_bias_q8, [101 * 256 + 128, -201 * 256 - 128, 5 * 256]);
        assert_eq!(c.accel_mean, [301, -151, 16901]);
        assert_eq!(c.accel_offset, [301, -151, 517]);
        // Deviations 0, 3 on x: variance 2.25, in whole LSB².
        assert_eq!(c.gyro_variance, 3);
        assert_eq!(window.elapsed_us(), 10_000);
    }

    #[test]
    fn upside_down_rest_expects_minus_one_g_and_an_empty_window_nothing() {
        let mut window = CalibrationWindow::default();
        window.add(&[0; 3], &[0, 0, -16000], 0);
        assert_eq!(window.finish(16384).unwrap().accel_offset, [0, 0, 384]);
        assert!(CalibrationWindow::default().finish(16384).is_none());
    }
}
