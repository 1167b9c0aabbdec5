//! The orientation estimators (thesis 3.1, Table 3.1). Each is a
//! correction of the gyroscope's rotation from the accelerometer's tilt
//! error (see [`crate::attitude`]): none for gyro integration, a share of
//! the error for the complementary filters, the Kalman gain for the Kalman
//! filter; the second-order filter and the Kalman filter also learn the
//! gyroscope's residual bias. The accelerometer-only estimator reports the
//! tilt of the latest reading (computed when the orientation is asked for)
//! and integrates the gyroscope only to carry translation's frame. The
//! quaternion estimator (not in the thesis) takes the world reading itself,
//! low-passed, as its correction's rate, and learns the bias at rest.

pub mod complementary;
pub mod kalman;
pub mod quaternion;

use crate::attitude::FixedLimit;
use crate::attitude::Innovation;
use crate::config::{EstimatorKind, PipelineConfig};
use crate::fixed::bytes::{ByteReader, ByteWriter};
use crate::numeric::Fixed;
use complementary::{FirstOrder, SecondOrder, SecondOrderGains};
use kalman::{Covariance, Kalman};
use quaternion::{QuaternionFilter, QuaternionGains, WorldLowPass};

/// The arithmetic of every estimator.
pub trait Estimation: Covariance + WorldLowPass {}

impl<N: Covariance + WorldLowPass> Estimation for N {}

/// Every estimator's constants, derived from the configuration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gains<N: Estimation> {
    first_order: FirstOrder<N>,
    second_order: SecondOrderGains<N>,
    limit: Option<N::Limit>,
    kalman: N::Noise,
    quaternion: QuaternionGains<N>,
}

impl<N: Estimation> Gains<N> {
    /// The gains of `config`.
    pub fn new(config: &PipelineConfig) -> Self {
        let settings = &config.estimators;
        Self {
            first_order: FirstOrder::new(settings, config.rate_hz),
            second_order: SecondOrderGains::new(settings, config.rate_hz, config.scale),
            limit: (settings.accel_limit_mdeg > 0).then(|| N::limit(settings.accel_limit_mdeg)),
            kalman: N::noise(&settings.kalman, config),
            quaternion: QuaternionGains::new(settings, config.rate_hz, config.scale),
        }
    }
}

impl Gains<Fixed> {
    pub(crate) fn write_to(&self, w: &mut ByteWriter) {
        self.first_order.write_to(w);
        self.second_order.write_to(w);
        w.u8(u8::from(self.limit.is_some()));
        self.limit.unwrap_or_default().write_to(w);
        self.kalman.write_to(w);
        self.quaternion.write_to(w);
    }

    pub(crate) const fn read_from(r: &mut ByteReader) -> Self {
        let first_order = FirstOrder::read_from(r);
        let second_order = SecondOrderGains::read_from(r);
        let limited = r.u8() != 0;
        let limit = FixedLimit::read_from(r);
        Self {
            first_order,
            second_order,
            limit: if limited { Some(limit) } else { None },
            kalman: kalman::FixedNoise::read_from(r),
            quaternion: QuaternionGains::read_from(r),
        }
    }
}

/// One estimator of any kind with its state (no heap, no `dyn`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Estimator<N: Estimation> {
    /// See [`EstimatorKind::GyroIntegration`].
    GyroIntegration,
    /// See [`EstimatorKind::Accelerometer`].
    Accelerometer,
    /// See [`EstimatorKind::Complementary1`].
    Complementary1,
    /// See [`EstimatorKind::Complementary2`].
    Complementary2(SecondOrder<N>),
    /// See [`EstimatorKind::Kalman`].
    Kalman(Kalman<N>),
    /// See [`EstimatorKind::Quaternion`].
    Quaternion(QuaternionFilter<N>),
}

impl<N: Estimation> Estimator<N> {
    /// A fresh estimator of `kind`, starting from an orientation that is
    /// `settled` or taken from one reading (it matters to the Kalman
    /// filter's covariance).
    pub fn new(gains: &Gains<N>, kind: EstimatorKind, settled: bool) -> Self {
        match kind {
            EstimatorKind::GyroIntegration => Self::GyroIntegration,
            EstimatorKind::Accelerometer => Self::Accelerometer,
            EstimatorKind::Complementary1 => Self::Complementary1,
            EstimatorKind::Complementary2 => Self::Complementary2(SecondOrder::default()),
            EstimatorKind::Kalman => Self::Kalman(Kalman::new(&gains.kalman, settled)),
            EstimatorKind::Quaternion => Self::Quaternion(QuaternionFilter::new(&gains.quaternion)),
        }
    }

    /// Which kind this is.
    pub fn kind(&self) -> EstimatorKind {
        match self {
            Self::GyroIntegration => EstimatorKind::GyroIntegration,
            Self::Accelerometer => EstimatorKind::Accelerometer,
            Self::Complementary1 => EstimatorKind::Complementary1,
            Self::Complementary2(_) => EstimatorKind::Complementary2,
            Self::Kalman(_) => EstimatorKind::Kalman,
            Self::Quaternion(_) => EstimatorKind::Quaternion,
        }
    }

    /// Whether it learns the gyroscope's bias at rest (the quaternion
    /// estimator, see [`QuaternionFilter::learn_at_rest`]).
    pub fn learns_at_rest(&self) -> bool {
        matches!(self, Self::Quaternion(_))
    }

    /// The rest, and what the calibrated gyroscope reading `gyro_q8` (2⁻⁸
    /// LSB) and the accelerometer reading `accel` of a step of `dt_us` teach
    /// the learned `bias` at it (for an estimator that learns at rest).
    pub fn learn_at_rest(
        &mut self,
        gains: &Gains<N>,
        gyro_q8: &[i32; 3],
        accel: &[i16; 3],
        dt_us: u16,
        bias: &mut N::Rate,
    ) {
        if let Self::Quaternion(filter) = self {
            filter.learn_at_rest(&gains.quaternion, gyro_q8, accel, dt_us, bias);
        }
    }

    /// Whether it uses the accelerometer's tilt error.
    pub fn needs_innovation(&self) -> bool {
        !matches!(
            self,
            Self::GyroIntegration | Self::Accelerometer | Self::Quaternion(_)
        )
    }

    /// The innovation limit it wants the tilt error limited to: the
    /// complementary filters' (the Kalman filter gates by its own measure).
    pub fn limit<'a>(&self, gains: &'a Gains<N>) -> Option<&'a N::Limit> {
        match self {
            Self::Complementary1 | Self::Complementary2(_) => gains.limit.as_ref(),
            _ => None,
        }
    }

    /// One sample: the correction of the orientation (a world rotation),
    /// if it makes one, with the learned gyroscope `bias` updated, from the
    /// accelerometer reading in world axes (`world`) or its tilt error.
    pub fn update(
        &mut self,
        gains: &Gains<N>,
        frame: &N::Frame,
        world: &N::World,
        innovation: Option<&Innovation<N>>,
        bias: &mut N::Rate,
    ) -> Option<N::Correction> {
        match (self, innovation) {
            (Self::Complementary1, Some(innovation)) => {
                Some(gains.first_order.correction(innovation))
            }
            (Self::Complementary2(filter), Some(innovation)) => Some(filter.update(
                &gains.second_order,
                gains.limit.as_ref(),
                frame,
                innovation,
                bias,
            )),
            (Self::Kalman(filter), innovation) => {
                filter.update(&gains.kalman, frame, innovation, bias)
            }
            (Self::Quaternion(filter), _) => {
                Some(filter.update(&gains.quaternion, frame, world, bias))
            }
            _ => None,
        }
    }
}
