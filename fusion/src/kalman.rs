//! Kalman filter with angle and gyro-bias state (thesis 2.3.1, equations
//! 2.4–2.12), one per axis, and its use as a 3D orientation estimator.
//!
//! State x = [θ, θ̇_b]ᵀ, F = [[1, −Δt], [0, 1]], B = [Δt, 0]ᵀ, H = [1, 0],
//! Q = diag(Q_angle, Q_bias)·Δt, measurement noise R; angles in degrees, rates
//! in °/s, as in the thesis and the widely used TKJ Arduino library whose
//! defaults (0.001, 0.003, 0.03) this crate keeps.

use crate::estimator::{EstimatorSettings, OrientationEstimator};
use crate::quaternion::Quaternion;
use crate::scalar::{deg_to_rad, Scalar};
use crate::tilt::tilt_error_deg;
use crate::vector::Vec3;

/// The noise parameters of one [`AngleBiasKalman`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KalmanNoise<S> {
    /// Q_angle, deg² per second.
    pub q_angle: S,
    /// Q_bias, (deg/s)² per second.
    pub q_bias: S,
    /// R_measure, deg².
    pub r_measure: S,
}

impl<S: Scalar> KalmanNoise<S> {
    /// The noise parameters of `settings`.
    pub fn from_settings(settings: &EstimatorSettings) -> Self {
        Self {
            q_angle: S::from_f32(settings.kalman_q_angle).max(S::ZERO),
            q_bias: S::from_f32(settings.kalman_q_bias).max(S::ZERO),
            r_measure: S::from_f32(settings.kalman_r_measure).max(S::ZERO),
        }
    }
}

/// The two-state filter of equations 2.4–2.12 for one axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AngleBiasKalman<S> {
    /// Estimated angle θ, degrees.
    pub angle_deg: S,
    /// Estimated gyro bias θ̇_b, °/s.
    pub bias_dps: S,
    /// Error covariance P (2×2), row-major.
    pub covariance: [[S; 2]; 2],
    noise: KalmanNoise<S>,
}

impl<S: Scalar> AngleBiasKalman<S> {
    /// A filter at `angle_deg` with zero bias and zero covariance.
    pub fn new(noise: KalmanNoise<S>, angle_deg: S) -> Self {
        Self {
            angle_deg,
            bias_dps: S::ZERO,
            covariance: [[S::ZERO; 2]; 2],
            noise,
        }
    }

    /// Prediction, equations 2.6–2.7: θ ← θ + (ω − θ̇_b)Δt, P ← FPFᵀ + QΔt.
    pub fn predict(&mut self, rate_dps: S, dt_s: S) {
        self.angle_deg += (rate_dps - self.bias_dps) * dt_s;
        let [[p00, p01], [p10, p11]] = self.covariance;
        self.covariance = [
            [
                p00 + dt_s * (dt_s * p11 - p01 - p10 + self.noise.q_angle),
                p01 - dt_s * p11,
            ],
            [p10 - dt_s * p11, p11 + self.noise.q_bias * dt_s],
        ];
    }

    /// Update, equations 2.8–2.12, from the innovation ỹ = z − Hx̂ (2.8) with
    /// measurement noise `r_measure`. Returns the angle correction K₀·ỹ.
    pub fn correct_innovation(&mut self, innovation_deg: S, r_measure: S) -> S {
        self.correct(innovation_deg, r_measure, true)
    }

    /// [`correct_innovation`](Self::correct_innovation) with innovation
    /// gating (not in the thesis): an innovation beyond `gate` standard
    /// deviations (ỹ² > gate²·S) is an outlier, the accelerometer measuring
    /// motion rather than gravity. Its R is raised until it sits at `gate`σ,
    /// so its pull on the angle shrinks as 1/ỹ instead of growing with it, and
    /// it does not teach the bias (the gain on the bias is zero for it, with
    /// the covariance updated for that gain). A gate of zero turns this off.
    pub fn correct_robust(&mut self, innovation_deg: S, r_measure: S, gate: S) -> S {
        let p00 = self.covariance[0][0];
        let squared = innovation_deg * innovation_deg;
        if gate > S::ZERO && squared > gate * gate * (p00 + r_measure) {
            let inflated = squared / (gate * gate) - p00;
            self.correct(innovation_deg, inflated, false)
        } else {
            self.correct(innovation_deg, r_measure, true)
        }
    }

    fn correct(&mut self, innovation_deg: S, r_measure: S, learn_bias: bool) -> S {
        let [[p00, p01], [p10, p11]] = self.covariance;
        let s = p00 + r_measure; // 2.9
        if s <= S::ZERO {
            return S::ZERO;
        }
        let k0 = p00 / s; // 2.10
        let angle_correction = k0 * innovation_deg; // 2.11
        self.angle_deg += angle_correction;
        self.covariance = if learn_bias {
            let k1 = p10 / s;
            self.bias_dps += k1 * innovation_deg;
            [
                [p00 - k0 * p00, p01 - k0 * p01], // 2.12
                [p10 - k1 * p00, p11 - k1 * p01],
            ]
        } else {
            // (I − KH) P (I − KH)ᵀ + K R Kᵀ with K = [k0, 0]ᵀ.
            let keep = S::ONE - k0;
            [[keep * p00, keep * p01], [keep * p10, p11]]
        };
        angle_correction
    }

    /// One full step on a scalar angle: predict with the gyro rate, then
    /// correct with the accelerometer angle `measured_deg`. Returns θ.
    pub fn update(&mut self, measured_deg: S, rate_dps: S, dt_s: S) -> S {
        self.predict(rate_dps, dt_s);
        let innovation = measured_deg - self.angle_deg;
        self.correct_innovation(innovation, self.noise.r_measure);
        self.angle_deg
    }
}

/// Smallest observability weight: the measurement noise of an axis that is
/// (nearly) vertical is divided by this at most.
const MIN_OBSERVABILITY: f32 = 0.01;

/// Orientation from one [`AngleBiasKalman`] per body axis.
///
/// Each axis filter runs in error-state form: its angle is the rotation about
/// its body axis since the previous sample, the gyro prediction (2.6) turns the
/// quaternion, and the accelerometer's measurement is the tilt error of
/// [`tilt_error_deg`] on that axis. An axis is observable by the accelerometer
/// only as far as it is horizontal, so its R is divided by 1 − u², where u is
/// the up direction's component on that axis: the filter then never learns a
/// bias about the vertical, where gravity says nothing. Outlying innovations,
/// the accelerometer measuring motion, are gated (see
/// [`AngleBiasKalman::correct_robust`]).
#[derive(Clone, Copy, Debug)]
pub struct KalmanOrientation<S> {
    axes: [AngleBiasKalman<S>; 3],
    noise: KalmanNoise<S>,
    gate: S,
    orientation: Quaternion<S>,
}

impl<S: Scalar> KalmanOrientation<S> {
    /// A filter with the Kalman settings of `settings` starting at `orientation`.
    pub fn new(settings: &EstimatorSettings, orientation: Quaternion<S>) -> Self {
        let noise = KalmanNoise::from_settings(settings);
        Self {
            axes: [AngleBiasKalman::new(noise, S::ZERO); 3],
            noise,
            gate: S::from_f32(settings.kalman_innovation_gate).max(S::ZERO),
            orientation,
        }
    }

    /// Estimated gyro bias per body axis, °/s.
    pub fn bias_dps(&self) -> Vec3<S> {
        Vec3::new(
            self.axes[0].bias_dps,
            self.axes[1].bias_dps,
            self.axes[2].bias_dps,
        )
    }
}

impl<S: Scalar> OrientationEstimator<S> for KalmanOrientation<S> {
    fn update(&mut self, gyro_dps: Vec3<S>, accel_g: Vec3<S>, dt_s: S) {
        let rates = gyro_dps.to_array();
        let mut increments = [S::ZERO; 3];
        for ((axis, rate), increment) in self.axes.iter_mut().zip(rates).zip(&mut increments) {
            axis.angle_deg = S::ZERO;
            axis.predict(rate, dt_s);
            *increment = axis.angle_deg;
        }
        let to_rad = deg_to_rad::<S>();
        let predicted = self
            .orientation
            .rotated_in_body(Vec3::from_array(increments).scale(to_rad));
        let Some(error_deg) = tilt_error_deg(predicted, accel_g) else {
            self.orientation = predicted;
            return;
        };
        let up = predicted.up_in_body().to_array();
        let floor = S::from_f32(MIN_OBSERVABILITY);
        let mut corrections = [S::ZERO; 3];
        for (i, axis) in self.axes.iter_mut().enumerate() {
            let observability = (S::ONE - up[i] * up[i]).max(floor);
            let r = self.noise.r_measure / observability;
            corrections[i] = axis.correct_robust(error_deg.to_array()[i], r, self.gate);
        }
        self.orientation = predicted.rotated_in_body(Vec3::from_array(corrections).scale(to_rad));
    }
    fn orientation(&self) -> Quaternion<S> {
        self.orientation
    }
    fn reset(&mut self, orientation: Quaternion<S>) {
        self.axes = [AngleBiasKalman::new(self.noise, S::ZERO); 3];
        self.orientation = orientation;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn noise() -> KalmanNoise<f32> {
        KalmanNoise::from_settings(&EstimatorSettings::default())
    }

    #[test]
    fn first_step_matches_hand_computed_values() {
        // P = 0, θ = 0, b = 0; ω = 10 °/s, Δt = 0.01 s, z = 1°.
        // Predict: θ = 0.1; P00 = 0.01·0.001 = 1e-5, P11 = 3e-5, P01 = P10 = 0.
        // S = 1e-5 + 0.03; K0 = 1e-5 / S = 3.32226e-4, K1 = 0.
        // θ = 0.1 + K0·0.9 = 0.100299.
        let mut kf = AngleBiasKalman::new(noise(), 0.0);
        let angle = kf.update(1.0, 10.0, 0.01);
        assert!((angle - 0.100_299).abs() < 1e-6, "{angle}");
        assert_eq!(kf.bias_dps, 0.0);
        assert!((kf.covariance[0][0] - (1e-5 - 1e-5 * 3.322_259e-4)).abs() < 1e-10);
        assert!((kf.covariance[1][1] - 3e-5).abs() < 1e-10);
    }

    #[test]
    fn outliers_are_gated_and_do_not_teach_the_bias() {
        let mut gated = AngleBiasKalman::new(noise(), 0.0);
        let mut plain = gated;
        for _ in 0..400 {
            gated.predict(0.0, 0.005);
            plain.predict(0.0, 0.005);
            gated.correct_robust(0.1, 0.03, 3.0); // inside the gate: same as plain
            plain.correct_innovation(0.1, 0.03);
        }
        assert_eq!(gated, plain);
        let before = gated.bias_dps;
        gated.predict(0.0, 0.005);
        plain.predict(0.0, 0.005);
        let small = gated.correct_robust(20.0, 0.03, 3.0);
        let large = plain.correct_innovation(20.0, 0.03);
        assert_eq!(gated.bias_dps, before);
        assert!(small > 0.0 && small < 0.05 * large, "{small} vs {large}");
    }

    #[test]
    fn scalar_filter_learns_the_gyro_bias() {
        let mut kf = AngleBiasKalman::new(noise(), 0.0);
        for _ in 0..20_000 {
            kf.update(0.0, 2.0, 0.005);
        }
        assert!((kf.bias_dps - 2.0).abs() < 0.01, "{}", kf.bias_dps);
        assert!(kf.angle_deg.abs() < 0.05);
    }

    #[test]
    fn orientation_filter_learns_horizontal_biases_and_leaves_the_vertical_alone() {
        let mut kf = KalmanOrientation::new(&EstimatorSettings::default(), Quaternion::IDENTITY);
        let level = Vec3::new(0.0f32, 0.0, 1.0);
        for _ in 0..20_000 {
            kf.update(Vec3::new(1.0, -0.5, 0.0), level, 0.005);
        }
        let bias = kf.bias_dps();
        assert!(
            (bias.x - 1.0).abs() < 0.02 && (bias.y + 0.5).abs() < 0.02,
            "{bias:?}"
        );
        assert!(bias.z.abs() < 1e-3);
        let e = kf.orientation().to_euler();
        assert!(e.roll_deg.abs() < 0.1 && e.pitch_deg.abs() < 0.1, "{e:?}");
    }
}
