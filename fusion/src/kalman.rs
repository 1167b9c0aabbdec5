//! Kalman filter with angle and gyro-bias state (thesis 2.3.1, equations
//! 2.4–2.12), one per axis, and its use as a 3D orientation estimator.
//!
//! State x = [θ, θ̇_b]ᵀ, F = [[1, −Δt], [0, 1]], B = [Δt, 0]ᵀ, H = [1, 0],
//! Q = diag(Q_angle, Q_bias)·Δt, measurement noise R; angles in degrees, rates
//! in °/s, as in the thesis and the widely used TKJ Arduino library whose
//! defaults (0.001, 0.003, 0.03) this crate keeps.
//!
//! The filter stores Q, R and P multiplied by [`COVARIANCE_SCALE`]. The
//! equations are homogeneous in them (the gain is P/(P + R)), so the scale
//! changes nothing, and with a power of two it is exact in floating point:
//! the `f32` filter is bit for bit the unscaled one. In fixed point it lifts
//! the covariances, 10⁻⁶ deg² per sample at 1 kHz, far above the format's
//! resolution (see [`crate::fixed`]).

use crate::estimator::{EstimatorSettings, OrientationEstimator};
use crate::integration::degrees_to_rotation;
use crate::quaternion::Quaternion;
use crate::scalar::Scalar;
use crate::tilt::tilt_error_from_up_deg;
use crate::vector::Vec3;

/// The factor by which the filter stores its noise parameters and
/// covariance (see the module docs).
pub const COVARIANCE_SCALE: f32 = 512.0;

/// log₂ of [`COVARIANCE_SCALE`].
const COVARIANCE_SCALE_LOG2: u32 = 9;

/// `value · COVARIANCE_SCALE`, exactly, by adding to the exponent bits: an
/// integer operation, so a fixed-point build links no float multiply. Zero
/// for non-positive, subnormal or non-finite input (none is a valid noise
/// parameter); `f32::MAX` where the product would overflow.
fn times_covariance_scale(value: f32) -> f32 {
    let bits = value.to_bits();
    let exponent = bits >> 23; // the sign bit makes negative values huge
    if exponent == 0 || exponent >= 0xff {
        0.0
    } else if exponent + COVARIANCE_SCALE_LOG2 >= 0xff {
        f32::MAX
    } else {
        f32::from_bits(bits + (COVARIANCE_SCALE_LOG2 << 23))
    }
}

/// The noise parameters of one [`AngleBiasKalman`], times [`COVARIANCE_SCALE`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KalmanNoise<S> {
    /// Q_angle, deg² per second, scaled.
    pub q_angle: S,
    /// Q_bias, (deg/s)² per second, scaled.
    pub q_bias: S,
    /// R_measure, deg², scaled.
    pub r_measure: S,
}

impl<S: Scalar> KalmanNoise<S> {
    /// The noise parameters of `settings`, scaled.
    pub fn from_settings(settings: &EstimatorSettings) -> Self {
        let scaled = |value: f32| S::from_f32(times_covariance_scale(value)).max(S::ZERO);
        Self {
            q_angle: scaled(settings.kalman_q_angle),
            q_bias: scaled(settings.kalman_q_bias),
            r_measure: scaled(settings.kalman_r_measure),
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
    /// Error covariance P (2×2), row-major, times [`COVARIANCE_SCALE`].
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
    #[inline(never)]
    pub fn predict(&mut self, rate_dps: S, dt_s: S::Fine) {
        self.angle_deg += (rate_dps - self.bias_dps).mul_fine(dt_s);
        let [[p00, p01], [p10, p11]] = self.covariance;
        let p11_dt = p11.mul_fine(dt_s);
        self.covariance = [
            [
                p00 + (p11_dt - p01 - p10 + self.noise.q_angle).mul_fine(dt_s),
                p01 - p11_dt,
            ],
            [p10 - p11_dt, p11 + self.noise.q_bias.mul_fine(dt_s)],
        ];
    }

    /// Update, equations 2.8–2.12, from the innovation ỹ = z − Hx̂ (2.8) with
    /// measurement noise `r_measure` (scaled). Returns the angle correction K₀·ỹ.
    pub fn correct_innovation(&mut self, innovation_deg: S, r_measure: S) -> S {
        self.correct(innovation_deg, r_measure, S::ONE)
    }

    /// [`correct_innovation`](Self::correct_innovation) with innovation
    /// gating (not in the thesis): an innovation beyond `gate` standard
    /// deviations (ỹ² > gate²·S) is an outlier, the accelerometer measuring
    /// motion rather than gravity. Its R is raised to R′ so that it sits at
    /// `gate`σ, and its pull on the angle shrinks as 1/ỹ instead of growing
    /// with it. It barely teaches the bias: the bias gain is the Kalman gain
    /// for R′ times (R/R′)², so the bias correction falls as 1/ỹ³. Both are
    /// continuous at the gate, so that a tiny change in an innovation (the
    /// rounding of another arithmetic, say) never flips the filter onto
    /// another path. A gate of zero turns this off.
    #[inline(never)]
    pub fn correct_robust(&mut self, innovation_deg: S, r_measure: S, gate: S) -> S {
        // σ² = S / scale, in deg², as a product with the exact reciprocal
        // (the same value as the quotient for a variance, never negative, and
        // no division). The squares are compared first, so the square root is
        // only taken for a gated innovation; a square that saturates (beyond
        // 45° in fixed point) still compares right.
        let variance = (self.covariance[0][0] + r_measure) * S::constant(1.0 / COVARIANCE_SCALE);
        let limit_squared = gate * gate * variance;
        if gate > S::ZERO && innovation_deg * innovation_deg > limit_squared {
            let ratio = gate * variance.sqrt() / innovation_deg.abs();
            self.correct(innovation_deg, r_measure, ratio * ratio)
        } else {
            self.correct(innovation_deg, r_measure, S::ONE)
        }
    }

    /// Equations 2.9–2.12 with the innovation variance S = P₀₀ + R divided
    /// by `attenuation` β ≤ 1 (R′ = S/β − P₀₀) and the bias gain weighted by
    /// (R/R′)², in terms of S and β so that no quantity outgrows a
    /// fixed-point format. The covariance is the Joseph form
    /// (I − KH)P(I − KH)ᵀ + KR′Kᵀ, which for β = 1 is equation 2.12.
    #[inline(never)]
    fn correct(&mut self, innovation_deg: S, r_measure: S, attenuation: S) -> S {
        let [[p00, p01], [p10, p11]] = self.covariance;
        let s = p00 + r_measure; // 2.9
        if s <= S::ZERO {
            return S::ZERO;
        }
        let beta = attenuation;
        // K R′ Kᵀ on the bias: k1² (S/β) = k1 · P₁₀ · w.
        let (k0, k1, bias_noise) = if beta == S::ONE {
            // Not gated: R′ = R, so the weight is 1 (and the work is a third).
            let k1 = p10 / s;
            (p00 / s, k1, k1 * p10)
        } else {
            let relative_r = r_measure * beta / (s - p00 * beta); // R / R′
            let bias_weight = relative_r * relative_r;
            let k1 = p10 / s * beta * bias_weight;
            (p00 / s * beta, k1, k1 * p10 * bias_weight) // 2.10, for R′
        };
        let angle_correction = k0 * innovation_deg; // 2.11
        self.angle_deg += angle_correction;
        self.bias_dps += k1 * innovation_deg;
        let keep = S::ONE - k0;
        self.covariance = [
            [keep * p00, keep * p01],
            [keep * p10, p11 - k1 * (p01 + p10) + bias_noise],
        ];
        angle_correction
    }

    /// One full step on a scalar angle: predict with the gyro rate, then
    /// correct with the accelerometer angle `measured_deg`. Returns θ.
    #[inline(never)]
    pub fn update(&mut self, measured_deg: S, rate_dps: S, dt_s: S::Fine) -> S {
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
/// [`crate::tilt::tilt_error_deg`] on that axis. An axis is observable by the accelerometer
/// only as far as it is horizontal, so its R is divided by 1 − u², where u is
/// the up direction's component on that axis: the filter then never learns a
/// bias about the vertical, where gravity says nothing. Outlying innovations,
/// the accelerometer measuring motion, are gated (see
/// [`AngleBiasKalman::correct_robust`]).
#[derive(Clone, Copy, Debug)]
pub struct KalmanOrientation<S: Scalar> {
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
    fn update(&mut self, gyro_dps: Vec3<S>, accel_g: Vec3<S>, dt_s: S::Fine) {
        let rates = gyro_dps.to_array();
        let mut increments = [S::ZERO; 3];
        for ((axis, rate), increment) in self.axes.iter_mut().zip(rates).zip(&mut increments) {
            axis.angle_deg = S::ZERO;
            axis.predict(rate, dt_s);
            *increment = axis.angle_deg;
        }
        let predicted = self
            .orientation
            .rotated_in_body(degrees_to_rotation(Vec3::from_array(increments)));
        let up = predicted.up_in_body();
        let Some(error_deg) = tilt_error_from_up_deg(up, accel_g) else {
            self.orientation = predicted;
            return;
        };
        let up = up.to_array();
        let floor = S::constant(MIN_OBSERVABILITY);
        let mut corrections = [S::ZERO; 3];
        for (i, axis) in self.axes.iter_mut().enumerate() {
            let observability = S::from_fine(S::Fine::ONE - up[i] * up[i]).max(floor);
            let r = self.noise.r_measure / observability;
            corrections[i] = axis.correct_robust(error_deg.to_array()[i], r, self.gate);
        }
        self.orientation =
            predicted.rotated_in_body(degrees_to_rotation(Vec3::from_array(corrections)));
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
    fn covariance_scale_is_an_exact_power_of_two() {
        assert_eq!(COVARIANCE_SCALE, (1u32 << COVARIANCE_SCALE_LOG2) as f32);
        for value in [0.001f32, 0.003, 0.03, 1.0, 123.456] {
            assert_eq!(times_covariance_scale(value), value * COVARIANCE_SCALE);
        }
        assert_eq!(times_covariance_scale(-0.5), 0.0);
        assert_eq!(times_covariance_scale(f32::NAN), 0.0);
        assert_eq!(times_covariance_scale(f32::MAX), f32::MAX);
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
        let p = kf.covariance.map(|row| row.map(|c| c / COVARIANCE_SCALE));
        assert!((p[0][0] - (1e-5 - 1e-5 * 3.322_259e-4)).abs() < 1e-10);
        assert!((p[1][1] - 3e-5).abs() < 1e-10);
    }

    #[test]
    fn outliers_are_gated_and_barely_teach_the_bias() {
        let r = 0.03 * COVARIANCE_SCALE;
        let mut gated = AngleBiasKalman::new(noise(), 0.0);
        let mut plain = gated;
        for _ in 0..400 {
            gated.predict(0.0, 0.005);
            plain.predict(0.0, 0.005);
            gated.correct_robust(0.1, r, 3.0); // inside the gate: same as plain
            plain.correct_innovation(0.1, r);
        }
        assert_eq!(gated, plain);
        let before = gated.bias_dps;
        gated.predict(0.0, 0.005);
        plain.predict(0.0, 0.005);
        let small = gated.correct_robust(20.0, r, 3.0);
        let large = plain.correct_innovation(20.0, r);
        // The gated bias correction falls as 1/ỹ³: at 20° it is below the
        // resolution of an f32 bias of 0.6 °/s, where the plain one is 0.44.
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
