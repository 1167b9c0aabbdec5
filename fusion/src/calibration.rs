//! Average subtraction (thesis 3.1, mode 2): the gyroscope bias and the
//! accelerometer offsets are the means over a stationary window, subtracted from
//! every later sample.

use crate::sample::ImuSample;
use crate::scalar::Scalar;
use crate::vector::Vec3;

/// Biases found by a stationary calibration.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Calibration<S> {
    /// Mean gyroscope reading at rest, °/s (the zero-rate offset).
    pub gyro_bias_dps: Vec3<S>,
    /// Mean accelerometer reading at rest minus the ideal reading (±1 g on the
    /// axis that points up, 0 on the others), g.
    pub accel_offset_g: Vec3<S>,
    /// Largest per-axis standard deviation of the gyroscope over the window,
    /// °/s. A large value means the device moved while it was calibrated.
    pub gyro_noise_dps: S,
    /// Mean accelerometer reading over the window, g: the rest direction of
    /// gravity, far less noisy than any single reading.
    pub mean_accel_g: Vec3<S>,
}

impl<S: Scalar> Calibration<S> {
    /// Subtracts the gyroscope bias, and the accelerometer offsets when
    /// `include_accel` is set.
    #[inline(never)]
    pub fn apply(&self, sample: ImuSample<S>, include_accel: bool) -> ImuSample<S> {
        let accel_g = if include_accel {
            sample.accel_g - self.accel_offset_g
        } else {
            sample.accel_g
        };
        ImuSample::new(sample.t_us, sample.gyro_dps - self.gyro_bias_dps, accel_g)
    }
}

/// Running means (and gyroscope variances) over a stationary window, computed
/// incrementally so that no sum can overflow however long the window is.
#[derive(Clone, Copy, Debug, Default)]
pub struct CalibrationAccumulator<S> {
    count: u32,
    mean_gyro_dps: Vec3<S>,
    mean_accel_g: Vec3<S>,
    gyro_sum_sq_dev: Vec3<S>,
}

impl<S: Scalar> CalibrationAccumulator<S> {
    /// An empty accumulator.
    pub fn new() -> Self {
        Self {
            count: 0,
            mean_gyro_dps: Vec3::ZERO,
            mean_accel_g: Vec3::ZERO,
            gyro_sum_sq_dev: Vec3::ZERO,
        }
    }

    /// Number of samples taken so far.
    pub fn count(&self) -> u32 {
        self.count
    }

    /// Adds one stationary sample (Welford's running mean and variance).
    #[inline(never)]
    pub fn add(&mut self, sample: &ImuSample<S>) {
        self.count = self.count.saturating_add(1);
        let n = self.count.min(i32::MAX as u32) as i32;
        let delta_gyro = sample.gyro_dps - self.mean_gyro_dps;
        self.mean_gyro_dps = self.mean_gyro_dps + delta_gyro.div_int(n);
        let delta_after = sample.gyro_dps - self.mean_gyro_dps;
        self.gyro_sum_sq_dev = self.gyro_sum_sq_dev + delta_gyro.mul_components(delta_after);
        self.mean_accel_g = self.mean_accel_g + (sample.accel_g - self.mean_accel_g).div_int(n);
    }

    /// The calibration, or `None` if no sample was added.
    #[inline(never)]
    pub fn finish(&self) -> Option<Calibration<S>> {
        if self.count == 0 {
            return None;
        }
        let mean = self.mean_accel_g;
        let expected = ideal_rest_reading(mean);
        let n = self.count.min(i32::MAX as u32) as i32;
        let variance = self.gyro_sum_sq_dev.div_int(n);
        let largest_variance = variance.x.max(variance.y).max(variance.z);
        Some(Calibration {
            gyro_bias_dps: self.mean_gyro_dps,
            accel_offset_g: mean - expected,
            gyro_noise_dps: largest_variance.sqrt(),
            mean_accel_g: mean,
        })
    }
}

/// The reading an ideal accelerometer gives at rest in the orientation closest
/// to `mean_accel_g`: ±1 g on the axis with the largest magnitude, 0 elsewhere.
fn ideal_rest_reading<S: Scalar>(mean_accel_g: Vec3<S>) -> Vec3<S> {
    let [x, y, z] = mean_accel_g.to_array();
    let signed_one = |v: S| if v < S::ZERO { -S::ONE } else { S::ONE };
    if x.abs() >= y.abs() && x.abs() >= z.abs() {
        Vec3::new(signed_one(x), S::ZERO, S::ZERO)
    } else if y.abs() >= z.abs() {
        Vec3::new(S::ZERO, signed_one(y), S::ZERO)
    } else {
        Vec3::new(S::ZERO, S::ZERO, signed_one(z))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(gyro: [f32; 3], accel: [f32; 3]) -> ImuSample<f32> {
        ImuSample::new(0, Vec3::from_array(gyro), Vec3::from_array(accel))
    }

    #[test]
    fn means_become_biases_and_gravity_stays_on_the_up_axis() {
        let mut acc = CalibrationAccumulator::new();
        acc.add(&sample([1.0, -2.0, 0.5], [0.02, -0.01, 1.03]));
        acc.add(&sample([3.0, -4.0, 0.5], [0.04, -0.03, 1.01]));
        let cal = acc.finish().unwrap();
        assert_eq!(cal.gyro_bias_dps, Vec3::new(2.0, -3.0, 0.5));
        let offset = cal.accel_offset_g;
        assert!((offset.x - 0.03).abs() < 1e-6);
        assert!((offset.y + 0.02).abs() < 1e-6);
        assert!((offset.z - 0.02).abs() < 1e-6);
        assert!((cal.gyro_noise_dps - 1.0).abs() < 1e-6);
        assert!((cal.mean_accel_g - Vec3::new(0.03, -0.02, 1.02)).norm() < 1e-6);

        let corrected = cal.apply(sample([2.0, -3.0, 0.5], [0.03, -0.02, 1.02]), true);
        assert_eq!(corrected.gyro_dps, Vec3::ZERO);
        assert!((corrected.accel_g - Vec3::new(0.0, 0.0, 1.0)).norm() < 1e-6);
        let gyro_only = cal.apply(sample([0.0; 3], [0.0, 0.0, 1.0]), false);
        assert_eq!(gyro_only.accel_g, Vec3::new(0.0, 0.0, 1.0));
    }

    #[test]
    fn upside_down_rest_expects_minus_one_g() {
        let mut acc = CalibrationAccumulator::new();
        acc.add(&sample([0.0; 3], [0.0, 0.0, -0.98]));
        let cal = acc.finish().unwrap();
        assert!((cal.accel_offset_g.z - 0.02).abs() < 1e-6);
    }

    #[test]
    fn empty_window_gives_no_calibration() {
        assert!(CalibrationAccumulator::<f32>::new().finish().is_none());
    }
}
