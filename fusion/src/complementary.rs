//! Complementary filters (thesis 2.3.2): the gyroscope's short-term accuracy
//! blended with the accelerometer's long-term reference.
//!
//! Both are written on the quaternion: the gyroscope advances the orientation
//! in 3D, and the per-axis angle difference of the thesis, accelerometer angle
//! minus estimated angle, is the body-axis tilt error of
//! [`crate::tilt::tilt_error_deg`]. For a level device and rotation about one
//! axis this is exactly the thesis's scalar filter; in general it has no
//! singularity at ±90° pitch and no jump at the ±180° roll wrap.

use crate::estimator::{EstimatorSettings, OrientationEstimator};
use crate::integration::{degrees_to_rotation, integrate_rate};
use crate::quaternion::Quaternion;
use crate::scalar::Scalar;
use crate::tilt::GravityReference;
use crate::vector::Vec3;

/// First-order complementary filter, θ_{t+1} = k(θ_t + ωΔt) + (1 − k)φ (2.13),
/// with k = τ / (τ + Δt) so that its behaviour does not depend on the rate.
#[derive(Clone, Copy, Debug)]
pub struct FirstOrderComplementary<S: Scalar> {
    time_constant_s: S,
    reference: GravityReference<S>,
    orientation: Quaternion<S>,
}

impl<S: Scalar> FirstOrderComplementary<S> {
    /// A filter with the time constant (clamped to at least 1 ms) and
    /// accelerometer rejection of `settings`, starting at `orientation`.
    #[inline(never)]
    pub fn new(settings: &EstimatorSettings, orientation: Quaternion<S>) -> Self {
        Self {
            time_constant_s: S::from_f32(settings.complementary_time_constant_s)
                .max(S::constant(0.001)),
            reference: settings.gravity_reference(),
            orientation,
        }
    }
}

impl<S: Scalar> OrientationEstimator<S> for FirstOrderComplementary<S> {
    fn update(&mut self, gyro_dps: Vec3<S>, accel_g: Vec3<S>, dt_s: S::Fine) {
        // θ_t + ωΔt: the gyroscope's prediction.
        let predicted = integrate_rate(self.orientation, gyro_dps, dt_s);
        // + (1 − k)(φ − prediction), with 1 − k = Δt / (τ + Δt).
        self.orientation = match self.reference.innovation(predicted, accel_g) {
            Some(innovation) => {
                let dt = S::from_fine(dt_s);
                let accel_weight = dt / (self.time_constant_s + dt);
                predicted.rotated_in_body(degrees_to_rotation(
                    innovation.error_deg.scale(accel_weight),
                ))
            }
            None => predicted,
        };
    }
    fn orientation(&self) -> Quaternion<S> {
        self.orientation
    }
    fn reset(&mut self, orientation: Quaternion<S>) {
        self.orientation = orientation;
    }
}

/// Second-order complementary filter (2.14–2.17):
/// X₁ = (φ − θ)·k², Y ← Y + X₁·Δt, X₂ = Y + 2k(φ − θ) + ω, θ ← θ + X₂·Δt.
/// The integral Y (°/s) converges to minus the residual gyro bias.
///
/// Anti-windup (not in the thesis): Y stops integrating while the
/// accelerometer disagrees with the estimate by more than the innovation limit
/// on average over [`DISAGREEMENT_TIME_CONSTANT_S`]: a lasting disagreement is
/// linear acceleration, and integrating it would teach Y a false bias. The
/// average matters: deciding sample by sample, a vibration whose swings reach
/// the limit would be integrated only on one side of an offset, and that
/// feedback walks the estimate away.
#[derive(Clone, Copy, Debug)]
pub struct SecondOrderComplementary<S: Scalar> {
    gain: S,
    reference: GravityReference<S>,
    integral_dps: Vec3<S>,
    disagreement_deg: Vec3<S>,
    orientation: Quaternion<S>,
}

/// Time constant of the averaged disagreement that pauses the second-order
/// filter's integral, s.
pub const DISAGREEMENT_TIME_CONSTANT_S: f32 = 0.2;

impl<S: Scalar> SecondOrderComplementary<S> {
    /// A filter with the gain (rad/s, clamped to be non-negative) and
    /// accelerometer rejection of `settings`, starting at `orientation`.
    pub fn new(settings: &EstimatorSettings, orientation: Quaternion<S>) -> Self {
        Self {
            gain: S::from_f32(settings.second_order_gain).max(S::ZERO),
            reference: settings.gravity_reference(),
            integral_dps: Vec3::ZERO,
            disagreement_deg: Vec3::ZERO,
            orientation,
        }
    }

    /// The integral term Y of equation 2.15 on each body axis, °/s.
    pub fn integral_dps(&self) -> Vec3<S> {
        self.integral_dps
    }
}

impl<S: Scalar> OrientationEstimator<S> for SecondOrderComplementary<S> {
    fn update(&mut self, gyro_dps: Vec3<S>, accel_g: Vec3<S>, dt_s: S::Fine) {
        let (error_deg, raw_error_deg) = self
            .reference
            .innovation(self.orientation, accel_g)
            .map_or((Vec3::ZERO, Vec3::ZERO), |i| (i.error_deg, i.raw_error_deg));
        let tau = S::constant(DISAGREEMENT_TIME_CONSTANT_S);
        let dt = S::from_fine(dt_s);
        self.disagreement_deg =
            self.disagreement_deg + (raw_error_deg - self.disagreement_deg).scale(dt / (tau + dt));
        let limit = self.reference.innovation_limit_deg;
        let agrees = limit <= S::ZERO || self.disagreement_deg.norm_squared() <= limit * limit;
        let k = self.gain;
        // 2.14–2.15, paused by the anti-windup.
        if agrees {
            self.integral_dps = self.integral_dps + error_deg.map(|e| (e * k * k).mul_fine(dt_s));
        }
        // 2.16
        let rate_dps = self.integral_dps + error_deg.scale(S::constant(2.0) * k) + gyro_dps;
        // 2.17
        self.orientation = integrate_rate(self.orientation, rate_dps, dt_s);
    }
    fn orientation(&self) -> Quaternion<S> {
        self.orientation
    }
    fn reset(&mut self, orientation: Quaternion<S>) {
        self.orientation = orientation;
        self.integral_dps = Vec3::ZERO;
        self.disagreement_deg = Vec3::ZERO;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings(time_constant_s: f32, second_order_gain: f32) -> EstimatorSettings {
        EstimatorSettings {
            complementary_time_constant_s: time_constant_s,
            second_order_gain,
            accel_innovation_limit_deg: 0.0,
            ..EstimatorSettings::default()
        }
    }

    #[test]
    fn the_innovation_limit_bounds_the_pull_of_linear_acceleration() {
        // A 0.5 g push along x looks like a 26.6° tilt to the accelerometer.
        let pushed = Vec3::new(0.5f32, 0.0, 1.0);
        let mut unlimited = FirstOrderComplementary::new(&settings(0.5, 0.0), Quaternion::IDENTITY);
        let mut limited =
            FirstOrderComplementary::new(&EstimatorSettings::default(), Quaternion::IDENTITY);
        for _ in 0..20 {
            unlimited.update(Vec3::ZERO, pushed, 0.005);
            limited.update(Vec3::ZERO, pushed, 0.005);
        }
        let tilt = |cf: &FirstOrderComplementary<f32>| cf.orientation().to_euler().pitch_deg.abs();
        assert!(
            tilt(&limited) < 0.1 * tilt(&unlimited),
            "{} {}",
            tilt(&limited),
            tilt(&unlimited)
        );
    }

    #[test]
    fn the_second_order_integral_does_not_wind_up_on_a_lasting_disagreement() {
        let mut cf =
            SecondOrderComplementary::new(&EstimatorSettings::default(), Quaternion::IDENTITY);
        let pushed = Vec3::new(0.5f32, 0.0, 1.0); // looks like a 26.6° tilt
        for _ in 0..60 {
            cf.update(Vec3::ZERO, pushed, 0.005);
        }
        let after_onset = cf.integral_dps();
        for _ in 0..400 {
            cf.update(Vec3::ZERO, pushed, 0.005);
        }
        assert_eq!(
            cf.integral_dps(),
            after_onset,
            "paused once the disagreement lasts"
        );
        assert!(after_onset.norm() < 0.1);
    }

    fn rolled(deg: f32) -> Vec3<f32> {
        let r = deg.to_radians();
        Vec3::new(0.0, r.sin(), r.cos())
    }

    #[test]
    fn first_order_step_matches_equation_2_13() {
        // θ = 0, ω = 10 °/s, Δt = 0.01 s, φ = 5°, τ = 0.99 s → k = 0.99:
        // θ' = 0.99 · (0 + 0.1) + 0.01 · 5 = 0.149°.
        let mut cf = FirstOrderComplementary::new(&settings(0.99, 0.0), Quaternion::IDENTITY);
        cf.update(Vec3::new(10.0f32, 0.0, 0.0), rolled(5.0), 0.01);
        let roll = cf.orientation().to_euler().roll_deg;
        assert!((roll - 0.149).abs() < 1e-4, "{roll}");
    }

    #[test]
    fn first_order_converges_to_the_accelerometer_and_bounds_bias_drift() {
        let mut cf = FirstOrderComplementary::new(&settings(0.5, 0.0), Quaternion::IDENTITY);
        for _ in 0..2000 {
            cf.update(Vec3::new(0.0f32, 0.0, 0.0), rolled(30.0), 0.005);
        }
        assert!((cf.orientation().to_euler().roll_deg - 30.0).abs() < 1e-3);
        // A 0.2 °/s bias leaves a steady error of bias × τ = 0.1°, not a drift.
        for _ in 0..4000 {
            cf.update(Vec3::new(0.2f32, 0.0, 0.0), rolled(30.0), 0.005);
        }
        let error = cf.orientation().to_euler().roll_deg - 30.0;
        assert!((error - 0.1).abs() < 0.01, "{error}");
    }

    #[test]
    fn second_order_step_matches_equations_2_14_to_2_17() {
        // θ = 0, φ = 2°, ω = 1 °/s, k = 3, Δt = 0.1:
        // X1 = 2·9 = 18; Y = 1.8; X2 = 1.8 + 2·2·3 + 1 = 14.8; θ = 1.48°.
        let mut cf = SecondOrderComplementary::new(&settings(0.0, 3.0), Quaternion::IDENTITY);
        cf.update(Vec3::new(1.0f32, 0.0, 0.0), rolled(2.0), 0.1);
        assert!((cf.integral_dps().x - 1.8).abs() < 1e-4);
        assert!((cf.orientation().to_euler().roll_deg - 1.48).abs() < 1e-3);
    }

    #[test]
    fn second_order_integral_learns_a_constant_gyro_bias() {
        let mut cf = SecondOrderComplementary::new(&settings(0.0, 2.0), Quaternion::IDENTITY);
        for _ in 0..4000 {
            cf.update(Vec3::new(0.5f32, 0.0, 0.0), rolled(0.0), 0.005);
        }
        assert!((cf.integral_dps().x + 0.5).abs() < 1e-3);
        assert!(cf.orientation().to_euler().roll_deg.abs() < 1e-3);
    }
}
