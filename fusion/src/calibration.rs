//! Average subtraction (thesis 3.1, mode 2): the gyroscope's bias is the
//! mean over a stationary window, subtracted from every later reading; the
//! accelerometer's offsets too when the device is known to lie level.
//!
//! In integers: the window sums readings in LSB (deviations from its first
//! gyroscope reading, so that the squares for the variance stay small),
//! and the bias is kept to 2⁻⁸ LSB: half a unit of a ±250 °/s reading would
//! drift 0.2° a minute.

use crate::fixed::product::mul;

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
    #[inline(never)]
    pub fn add(&mut self, gyro: &[i16; 3], accel: &[i16; 3], dt_us: u16) {
        if self.count == 0 {
            self.first_gyro = *gyro;
        }
        self.count = self.count.saturating_add(1);
        self.elapsed_us = self.elapsed_us.saturating_add(u32::from(dt_us));
        for i in 0..3 {
            let deviation =
                (i32::from(gyro[i]) - i32::from(self.first_gyro[i])).clamp(-32767, 32767) as i16;
            self.gyro_deviations[i] += i32::from(deviation);
            self.gyro_squares[i] =
                self.gyro_squares[i].saturating_add(mul(deviation, deviation) as u32);
            self.accel_sums[i] += i32::from(accel[i]);
        }
    }

    /// The calibration, with the ideal accelerometer reading `lsb_per_g`
    /// on the axis closest to up; `None` for an empty window.
    #[inline(never)]
    pub fn finish(&self, lsb_per_g: u16) -> Option<Calibration> {
        let n = i32::from(self.count);
        if n == 0 {
            return None;
        }
        let mut calibration = Calibration::default();
        for i in 0..3 {
            let sum = self.gyro_deviations[i];
            // Σd·256/n exactly to the rounding toward zero, in 32 bits.
            let mean_deviation_q8 = (sum / n) * 256 + (sum % n) * 256 / n;
            calibration.gyro_bias_q8[i] = (i32::from(self.first_gyro[i]) << 8) + mean_deviation_q8;
            let mean_square = self.gyro_squares[i] / self.count as u32;
            let mean = (sum / n).unsigned_abs();
            let variance = mean_square.saturating_sub(mean.saturating_mul(mean));
            calibration.gyro_variance = calibration.gyro_variance.max(variance);
            let accel = self.accel_sums[i];
            calibration.accel_mean[i] = ((accel + accel.signum() * n / 2) / n) as i16;
        }
        let ideal = ideal_rest_reading(calibration.accel_mean, lsb_per_g);
        calibration.accel_offset =
            [0, 1, 2].map(|i| calibration.accel_mean[i].saturating_sub(ideal[i]));
        Some(calibration)
    }
}

/// The reading an ideal accelerometer gives at rest in the orientation
/// closest to `mean`: ±1 g on the axis with the largest magnitude, 0
/// elsewhere.
fn ideal_rest_reading(mean: [i16; 3], lsb_per_g: u16) -> [i16; 3] {
    let [x, y, z] = mean.map(|c| i32::from(c).abs());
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
