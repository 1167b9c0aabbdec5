//! The interface every orientation estimator implements, and the choice among
//! them that a [`crate::pipeline::Pipeline`] switches live.

use crate::complementary::{FirstOrderComplementary, SecondOrderComplementary};
use crate::integration::{AccelerometerOrientation, GyroIntegrator};
use crate::kalman::KalmanOrientation;
use crate::quaternion::Quaternion;
use crate::scalar::Scalar;
use crate::tilt::GravityReference;
use crate::vector::Vec3;

/// An estimator of orientation from one gyroscope and accelerometer sample at a
/// time.
pub trait OrientationEstimator<S: Scalar> {
    /// Advances the estimate by one sample: angular rate (°/s, bias already
    /// subtracted if calibrated), specific force (g) and the time since the
    /// previous sample (s, > 0, in the fine format: see [`crate::fixed`]).
    fn update(&mut self, gyro_dps: Vec3<S>, accel_g: Vec3<S>, dt_s: S::Fine);
    /// The current orientation, body → world.
    fn orientation(&self) -> Quaternion<S>;
    /// Restarts from `orientation`, forgetting any internal state (bias
    /// estimates, covariances).
    fn reset(&mut self, orientation: Quaternion<S>);
}

/// Which estimator turns rates and accelerations into orientation (the
/// rotation modes of thesis 3.1 and Table 3.1).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum EstimatorKind {
    /// Gyroscope integration only (3.2.1): "raw data" without calibration,
    /// "average subtraction" with it.
    GyroIntegration,
    /// Accelerometer tilt only (2.1–2.2): roll and pitch, yaw held at zero.
    Accelerometer,
    /// First-order complementary filter (2.13).
    Complementary1,
    /// Second-order complementary filter (2.14–2.17).
    Complementary2,
    /// Angle + gyro-bias Kalman filter on each axis (2.4–2.12).
    #[default]
    Kalman,
}

/// Tuning of every estimator, in `f32` physical units. The defaults suit an
/// MPU-6050 sampled at 100–1000 Hz.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EstimatorSettings {
    /// First-order complementary time constant τ, seconds. Equation 2.13's
    /// weight is k = τ / (τ + Δt): τ = 1 s gives k = 0.995 at 200 Hz; the
    /// common k = 0.98 at 100 Hz is τ = 0.49 s. Default 1 s.
    pub complementary_time_constant_s: f32,
    /// Second-order complementary gain k of equations 2.14–2.17, rad/s: the
    /// filter's two poles sit at −k (critically damped), so 1/k is its time
    /// constant. Default 1.
    pub second_order_gain: f32,
    /// Kalman process noise of the angle, Q_angle (deg² per second). Default 0.001.
    pub kalman_q_angle: f32,
    /// Kalman process noise of the gyro bias, Q_bias ((deg/s)² per second).
    /// Default 0.003.
    pub kalman_q_bias: f32,
    /// Kalman measurement noise of the accelerometer angle, R_measure (deg²).
    /// Default 0.03.
    pub kalman_r_measure: f32,
    /// Innovation limit (not in the thesis): the tilt error the accelerometer
    /// may report is limited to this many degrees (see
    /// [`crate::tilt::GravityReference`]) in the complementary filters; the
    /// second-order filter also stops integrating while it applies. 0 turns
    /// it off. Default 2°.
    pub accel_innovation_limit_deg: f32,
    /// Kalman innovation gate (not in the thesis), standard deviations: see
    /// [`crate::kalman::AngleBiasKalman::correct_robust`]. 0 turns it off.
    /// Default 2.
    pub kalman_innovation_gate: f32,
}

impl EstimatorSettings {
    /// The accelerometer protections these settings ask for.
    pub fn gravity_reference<S: Scalar>(&self) -> GravityReference<S> {
        GravityReference {
            innovation_limit_deg: S::from_f32(self.accel_innovation_limit_deg).max(S::ZERO),
        }
    }
}

impl Default for EstimatorSettings {
    fn default() -> Self {
        Self {
            complementary_time_constant_s: 1.0,
            second_order_gain: 1.0,
            kalman_q_angle: 0.001,
            kalman_q_bias: 0.003,
            kalman_r_measure: 0.03,
            accel_innovation_limit_deg: 2.0,
            kalman_innovation_gate: 2.0,
        }
    }
}

/// One estimator of any kind, dispatched statically (no heap, no `dyn`).
#[derive(Clone, Debug)]
pub enum Estimator<S: Scalar> {
    /// See [`EstimatorKind::GyroIntegration`].
    GyroIntegration(GyroIntegrator<S>),
    /// See [`EstimatorKind::Accelerometer`].
    Accelerometer(AccelerometerOrientation<S>),
    /// See [`EstimatorKind::Complementary1`].
    Complementary1(FirstOrderComplementary<S>),
    /// See [`EstimatorKind::Complementary2`].
    Complementary2(SecondOrderComplementary<S>),
    /// See [`EstimatorKind::Kalman`].
    Kalman(KalmanOrientation<S>),
}

impl<S: Scalar> Estimator<S> {
    /// An estimator of `kind` starting at `orientation`.
    pub fn new(
        kind: EstimatorKind,
        settings: &EstimatorSettings,
        orientation: Quaternion<S>,
    ) -> Self {
        match kind {
            EstimatorKind::GyroIntegration => {
                Self::GyroIntegration(GyroIntegrator::new(orientation))
            }
            EstimatorKind::Accelerometer => {
                Self::Accelerometer(AccelerometerOrientation::new(orientation))
            }
            EstimatorKind::Complementary1 => {
                Self::Complementary1(FirstOrderComplementary::new(settings, orientation))
            }
            EstimatorKind::Complementary2 => {
                Self::Complementary2(SecondOrderComplementary::new(settings, orientation))
            }
            EstimatorKind::Kalman => Self::Kalman(KalmanOrientation::new(settings, orientation)),
        }
    }

    /// Which kind this is.
    pub fn kind(&self) -> EstimatorKind {
        match self {
            Self::GyroIntegration(_) => EstimatorKind::GyroIntegration,
            Self::Accelerometer(_) => EstimatorKind::Accelerometer,
            Self::Complementary1(_) => EstimatorKind::Complementary1,
            Self::Complementary2(_) => EstimatorKind::Complementary2,
            Self::Kalman(_) => EstimatorKind::Kalman,
        }
    }

    fn as_dyn_mut(&mut self) -> &mut dyn OrientationEstimator<S> {
        match self {
            Self::GyroIntegration(e) => e,
            Self::Accelerometer(e) => e,
            Self::Complementary1(e) => e,
            Self::Complementary2(e) => e,
            Self::Kalman(e) => e,
        }
    }

    fn as_dyn(&self) -> &dyn OrientationEstimator<S> {
        match self {
            Self::GyroIntegration(e) => e,
            Self::Accelerometer(e) => e,
            Self::Complementary1(e) => e,
            Self::Complementary2(e) => e,
            Self::Kalman(e) => e,
        }
    }
}

impl<S: Scalar> OrientationEstimator<S> for Estimator<S> {
    fn update(&mut self, gyro_dps: Vec3<S>, accel_g: Vec3<S>, dt_s: S::Fine) {
        self.as_dyn_mut().update(gyro_dps, accel_g, dt_s)
    }
    fn orientation(&self) -> Quaternion<S> {
        self.as_dyn().orientation()
    }
    fn reset(&mut self, orientation: Quaternion<S>) {
        self.as_dyn_mut().reset(orientation)
    }
}
