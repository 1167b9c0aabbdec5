//! The two single-sensor estimators: gyroscope integration (thesis 3.2.1) and
//! accelerometer tilt (2.1–2.2).

use crate::estimator::OrientationEstimator;
use crate::quaternion::{Quaternion, RotationVector};
use crate::scalar::{deg_to_rad, Scalar};
use crate::vector::Vec3;

/// Gyroscope integration, angle_t = angle_{t−1} + ω·Δt (3.2.1), done on the
/// quaternion so that rotations about several axes compose correctly. For a
/// rotation about a single axis it is exactly the thesis's per-axis sum. Drifts
/// with any uncorrected bias (the thesis's "raw data" mode).
#[derive(Clone, Copy, Debug)]
pub struct GyroIntegrator<S: Scalar> {
    orientation: Quaternion<S>,
}

impl<S: Scalar> GyroIntegrator<S> {
    /// An integrator starting at `orientation`.
    pub fn new(orientation: Quaternion<S>) -> Self {
        Self { orientation }
    }
}

/// The orientation `q` advanced by the body rate `gyro_dps` over `dt_s`.
pub fn integrate_rate<S: Scalar>(
    q: Quaternion<S>,
    gyro_dps: Vec3<S>,
    dt_s: S::Fine,
) -> Quaternion<S> {
    q.rotated_in_body(degrees_to_rotation(gyro_dps.scale_fine(dt_s)))
}

/// The rotation vector (radians, fine format) of the body-axis angles
/// `angle_deg`, such as a rate times Δt. The radians are taken straight
/// into the fine format so that a slow rotation's per-sample increment keeps
/// its resolution.
pub fn degrees_to_rotation<S: Scalar>(angle_deg: Vec3<S>) -> RotationVector<S> {
    let to_rad = deg_to_rad::<S::Fine>();
    angle_deg.convert(|c| c.mul_into_fine(to_rad))
}

impl<S: Scalar> OrientationEstimator<S> for GyroIntegrator<S> {
    fn update(&mut self, gyro_dps: Vec3<S>, _accel_g: Vec3<S>, dt_s: S::Fine) {
        self.orientation = integrate_rate(self.orientation, gyro_dps, dt_s);
    }
    fn orientation(&self) -> Quaternion<S> {
        self.orientation
    }
    fn reset(&mut self, orientation: Quaternion<S>) {
        self.orientation = orientation;
    }
}

/// Orientation from the accelerometer alone: roll and pitch of equations
/// 2.1–2.2, yaw zero. Immune to drift, exposed to every vibration and linear
/// acceleration (the thesis's "accelerometer angle").
#[derive(Clone, Copy, Debug)]
pub struct AccelerometerOrientation<S: Scalar> {
    orientation: Quaternion<S>,
}

impl<S: Scalar> AccelerometerOrientation<S> {
    /// Starts at `orientation` until the first non-zero reading.
    pub fn new(orientation: Quaternion<S>) -> Self {
        Self { orientation }
    }
}

impl<S: Scalar> OrientationEstimator<S> for AccelerometerOrientation<S> {
    fn update(&mut self, _gyro_dps: Vec3<S>, accel_g: Vec3<S>, _dt_s: S::Fine) {
        if let Some(tilt) = Quaternion::from_accelerometer(accel_g) {
            self.orientation = tilt;
        }
    }
    fn orientation(&self) -> Quaternion<S> {
        self.orientation
    }
    fn reset(&mut self, orientation: Quaternion<S>) {
        self.orientation = orientation;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integrating_a_constant_rate_sums_angle_times_time() {
        let mut gyro = GyroIntegrator::new(Quaternion::IDENTITY);
        for _ in 0..200 {
            gyro.update(Vec3::new(45.0f32, 0.0, 0.0), Vec3::ZERO, 0.01);
        }
        let e = gyro.orientation().to_euler();
        assert!((e.roll_deg - 90.0).abs() < 1e-2, "{e:?}");
        assert!(e.pitch_deg.abs() < 1e-3 && e.yaw_deg.abs() < 1e-3);
    }

    #[test]
    fn accelerometer_orientation_follows_the_reading() {
        let mut accel = AccelerometerOrientation::new(Quaternion::IDENTITY);
        accel.update(Vec3::ZERO, Vec3::ZERO, 0.01);
        assert_eq!(accel.orientation(), Quaternion::IDENTITY);
        accel.update(Vec3::ZERO, Vec3::new(0.0f32, 1.0, 0.0), 0.01);
        assert!((accel.orientation().to_euler().roll_deg - 90.0).abs() < 1e-3);
    }
}
