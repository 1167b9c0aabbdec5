//! What a [`Pipeline`](crate::Pipeline) can be told: the thesis's modes
//! (Table 3.1) and every tuning value, in whole numbers of named units, so
//! that a fixed-point build derives its constants from them with integer
//! arithmetic alone (no `f32` on the chip, configuration included). The
//! estimators are named here, once, for every user: the host's modes and
//! channels, the protocol's codes and the firmware's keys.

use crate::fixed::bytes::{ByteReader, ByteWriter};
use crate::reading::SensorScale;

/// Which estimator turns rates and accelerations into orientation (the
/// rotation modes of thesis 3.1 and Table 3.1).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum EstimatorKind {
    /// Gyroscope integration only (3.2.1): the thesis's "raw data" without
    /// calibration, "average subtraction" with it.
    GyroIntegration,
    /// Accelerometer tilt only (2.1–2.2): roll and pitch, yaw zero.
    Accelerometer,
    /// First-order complementary filter (2.13).
    Complementary1,
    /// Second-order complementary filter (2.14–2.17).
    Complementary2,
    /// Angle + gyro-bias Kalman filter (2.4–2.12) on the tilt error.
    #[default]
    Kalman,
    /// The quaternion estimator (not in the thesis): the horizontal
    /// specific force in the world frame, low-passed to second order, as
    /// the tilt correction's rate (after VQF's; see
    /// [`crate::estimators::quaternion`]).
    Quaternion,
}

impl EstimatorKind {
    /// Every estimator, in wire-code order.
    pub const ALL: [EstimatorKind; 6] = [
        Self::GyroIntegration,
        Self::Accelerometer,
        Self::Complementary1,
        Self::Complementary2,
        Self::Kalman,
        Self::Quaternion,
    ];

    /// Short name, for command lines, channel names and text output:
    /// `gyro`, `accel`, `cf1`, `cf2`, `kalman`, `quat`.
    pub const fn name(self) -> &'static str {
        match self {
            Self::GyroIntegration => "gyro",
            Self::Accelerometer => "accel",
            Self::Complementary1 => "cf1",
            Self::Complementary2 => "cf2",
            Self::Kalman => "kalman",
            Self::Quaternion => "quat",
        }
    }

    /// The estimator named `name` ([`name`](Self::name)).
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|kind| kind.name() == name)
    }

    /// Its code in the binary protocol: its position in [`ALL`](Self::ALL).
    pub const fn code(self) -> u8 {
        self as u8
    }

    /// The estimator with protocol code `code`.
    pub fn from_code(code: u8) -> Option<Self> {
        Self::ALL.get(usize::from(code)).copied()
    }
}

/// The angle + bias Kalman filter's noise model (see [`crate::estimators::kalman`]),
/// in nano-units so that the thesis's values are whole numbers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct KalmanSettings {
    /// Q_angle: how fast the angle's uncertainty grows, n°²/s (the square
    /// of the gyroscope's angle random walk in °/√s, times 10⁹).
    pub q_angle_ndeg2_per_s: u32,
    /// Q_bias: how fast the bias's uncertainty grows, n(°/s)²/s (the
    /// square of the bias's random walk in °/s/√s, times 10⁹).
    pub q_bias_ndps2_per_s: u32,
    /// R_measure: the variance of one accelerometer tilt reading, n°².
    pub r_measure_ndeg2: u32,
    /// Innovations beyond this many standard deviations, tenths, are
    /// taken for motion rather than gravity and clipped to it (see the
    /// module docs); 0 turns the gate off.
    pub gate_tenths_sigma: u16,
}

impl KalmanSettings {
    /// An MPU-6050 on a board that moves (the default):
    /// - R 0.03 °²: the accelerometer's white noise, 400 µg/√Hz over the
    ///   44 Hz filter band, is 2.7 mg, a tilt of 0.15° (σ);
    /// - Q_angle 0.001 °²/s, an angle random walk of 0.032 °/√s: the
    ///   gyroscope's own noise (0.005 °/s/√Hz) is forty times smaller, but
    ///   its sensitivity and cross-axis errors (a few per cent of the rate)
    ///   add as much while it turns;
    /// - Q_bias 0.0003 (°/s)²/s, a bias random walk of 0.017 °/s/√s: a
    ///   warming chip's drift;
    /// - innovations beyond 2.5σ are linear acceleration.
    pub const MPU6050: Self = Self {
        q_angle_ndeg2_per_s: 1_000_000,
        q_bias_ndps2_per_s: 300_000,
        r_measure_ndeg2: 30_000_000,
        gate_tenths_sigma: 25,
    };

    /// The thesis's values (TKJ's Arduino library): Q_angle 0.001 °²/s,
    /// Q_bias 0.003 (°/s)²/s, R 0.03 °², and no gate, as in the thesis.
    pub const THESIS: Self = Self {
        q_angle_ndeg2_per_s: 1_000_000,
        q_bias_ndps2_per_s: 3_000_000,
        r_measure_ndeg2: 30_000_000,
        gate_tenths_sigma: 0,
    };
}

impl Default for KalmanSettings {
    fn default() -> Self {
        Self::MPU6050
    }
}

/// Estimator tuning.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EstimatorSettings {
    /// First-order complementary time constant τ, ms: equation 2.13's
    /// weight of the accelerometer is 1 − k = Δt/τ. Default 1000.
    pub complementary_time_constant_ms: u16,
    /// Second-order complementary gain k of equations 2.14–2.17, in
    /// thousandths of 1/s: the filter's two poles sit at −k (critically
    /// damped), so 1/k is its time constant. Default 1000.
    pub second_order_gain_milli: u16,
    /// Innovation limit (not in the thesis), m°: the tilt error the
    /// accelerometer may report to the complementary filters is limited to
    /// this, so that linear acceleration drags the estimate at a bounded
    /// rate; the second-order filter also stops integrating while its
    /// averaged error exceeds it. 0 turns it off. Default 2000.
    pub accel_limit_mdeg: u16,
    /// The Kalman filter's noise model.
    pub kalman: KalmanSettings,
    /// The quaternion estimator's time constant τ, ms: its tilt correction
    /// is a second-order low-pass of the horizontal specific force, with
    /// poles at (−1 ± i)/τ. Default 3000 (VQF's).
    pub quaternion_time_constant_ms: u16,
    /// The quaternion estimator's time constant τ_r once the device has
    /// rested for as long, ms: the accelerometer then reads gravity alone,
    /// and what a disturbance left in the estimate goes in about 2τ_r (0:
    /// τ throughout). The rest's accelerometer level follows over τ_r/4,
    /// taken to the nearest power of two samples (2⁵, 0.16 s, at 200 Hz).
    /// Default 500.
    pub quaternion_rest_time_constant_ms: u16,
    /// The quaternion estimator's rest: the gyroscope's residual rate, on
    /// every axis, at most this, m°/s. Default 500, some fifteen times the
    /// MPU-6050's noise (VQF's 2 °/s took the slow turns of
    /// `random_rotation.csv` for bias: 0.81° of inclination RMSE there,
    /// against 0.09°). A turn slower than this that lasts the rest time is
    /// taken for bias, as it is by any 6-axis rest detector.
    pub quaternion_rest_mdps: u16,
    /// The quaternion estimator's rest: the accelerometer, on every axis,
    /// within this of its level (its own low-pass over τ_r/4), mg; and the
    /// band about 1 g (as read at the latest rest) in which it learns the
    /// bias in motion.
    /// Default 20, some eight times the MPU-6050's noise (VQF's 50 mg took
    /// the slow peaks of a 3 s move for rest: 5.6° off, against 2.0°).
    pub quaternion_rest_mg: u16,
    /// How long the rest must last before the bias is learned from it, ms.
    /// Default 3000.
    pub quaternion_rest_ms: u16,
    /// The time constant T_b of the bias learned in motion, ms: the bias
    /// takes up the correction's lasting rate over this, while |a| is
    /// within [`quaternion_rest_mg`](Self::quaternion_rest_mg) of 1 g (0:
    /// not learned in motion). Default 30000.
    pub quaternion_motion_bias_ms: u16,
    /// The time constant of the bias learned at rest, ms, taken to the
    /// nearest power of two samples. Default 3000 (2⁹ samples at 200 Hz,
    /// 2.6 s; 2¹¹ at 1 kHz, 2.0 s).
    pub quaternion_bias_ms: u16,
}

impl Default for EstimatorSettings {
    fn default() -> Self {
        Self {
            complementary_time_constant_ms: 1000,
            second_order_gain_milli: 1000,
            accel_limit_mdeg: 2000,
            kalman: KalmanSettings::default(),
            quaternion_time_constant_ms: 3000,
            quaternion_rest_time_constant_ms: 500,
            quaternion_rest_mdps: 500,
            quaternion_rest_mg: 20,
            quaternion_rest_ms: 3000,
            quaternion_bias_ms: 3000,
            quaternion_motion_bias_ms: 30000,
        }
    }
}

/// Velocity and displacement tuning (thesis 3.2.2, Listing 3.3).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TranslationSettings {
    /// ε of Listing 3.3 as a magnitude, mm/s²: linear acceleration whose
    /// norm is not above it counts as rest (the listing compares the
    /// squared norm with EPSILON, so this is √EPSILON). Default 250, about
    /// eight times the MPU-6050's noise at 44 Hz bandwidth.
    pub rest_threshold_mm_s2: u16,
    /// How long the acceleration must stay under the threshold before the
    /// velocity is reset, ms. Listing 3.3 resets at once (0); a short hold
    /// keeps a move's mid-point, where acceleration crosses zero, from
    /// being taken for rest. Default 150.
    pub rest_hold_ms: u16,
}

impl Default for TranslationSettings {
    fn default() -> Self {
        Self {
            rest_threshold_mm_s2: 250,
            rest_hold_ms: 150,
        }
    }
}

/// Direction detection tuning (Listing 3.4), in ms so that it does not
/// depend on the sample rate.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DirectionSettings {
    /// How long a different direction must persist before it replaces the
    /// current one (the listing's `delay >= 3` readings), ms. Default 300.
    pub change_delay_ms: u16,
    /// How long motion must last after rest before a direction is named
    /// (the listing's `motion >= 1` reading), ms. Default 100.
    pub motion_delay_ms: u16,
}

impl DirectionSettings {
    pub(crate) fn write_to(&self, w: &mut ByteWriter) {
        w.u16(self.change_delay_ms);
        w.u16(self.motion_delay_ms);
    }

    pub(crate) const fn read_from(r: &mut ByteReader) -> Self {
        Self {
            change_delay_ms: r.u16(),
            motion_delay_ms: r.u16(),
        }
    }
}

impl Default for DirectionSettings {
    fn default() -> Self {
        Self {
            change_delay_ms: 300,
            motion_delay_ms: 100,
        }
    }
}

/// Everything a [`Pipeline`](crate::Pipeline) can be told. The [`Default`]
/// is the thesis's best mode at the firmware's default rate: Kalman on
/// average-subtracted data, no smoothing, noise gate off, ±250 °/s and
/// ±2 g at 200 Hz.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PipelineConfig {
    /// The orientation estimator. Default [`EstimatorKind::Kalman`].
    pub estimator: EstimatorKind,
    /// Average subtraction (thesis mode 2): calibrate on the leading
    /// stationary window and subtract the gyroscope bias. Default on.
    pub subtract_average: bool,
    /// The device lies level while it calibrates, so the accelerometer's
    /// offsets are measured and subtracted too (the thesis's stationary
    /// test). Off by default: a device resting tilted then reads its real
    /// tilt, where the level assumption would be wrong by all of it.
    pub assume_level: bool,
    /// Median of the last three readings (thesis mode 5). Default off.
    pub median: bool,
    /// Average of the current and the previous reading (thesis mode 4).
    /// Default off.
    pub average: bool,
    /// Noise reduction (thesis mode 3, "optimization"): gyroscope readings
    /// not above [`gyro_gate_mdps`](Self::gyro_gate_mdps) are ignored, and
    /// the velocity is reset at rest (Listing 3.3). Default off.
    pub noise_gate: bool,
    /// The rate readings arrive at, Hz: the filters' gains are derived for
    /// it (each reading is still integrated over its real time step, at
    /// most [`max_dt_us`](Self::max_dt_us), so at least 16 Hz). Default 200.
    pub rate_hz: u16,
    /// The sensor's sensitivities. Default ±250 °/s and ±2 g.
    pub scale: SensorScale,
    /// Length of the calibration window, ms (at most 65 s, and 65 535
    /// readings). Default 5000.
    pub calibration_ms: u16,
    /// A window whose gyroscope standard deviation exceeds this on any
    /// axis, m°/s, was not taken at rest: it is thrown away and recorded
    /// again. Default 1000 (the MPU-6050's noise is about 50; a hand
    /// holding it still, a few thousand). 0 accepts any window.
    pub calibration_max_noise_mdps: u16,
    /// ε of the gyroscope noise gate, m°/s. Default 300, about six times
    /// the MPU-6050's per-axis noise at 44 Hz bandwidth.
    pub gyro_gate_mdps: u16,
    /// Time constant `a` of the gravity low-pass (2.18), ms. Default 1000.
    pub gravity_time_constant_ms: u16,
    /// Longest time the gravity estimate is held while the device moves,
    /// ms; after that it adapts again, so a wrong estimate cannot stick.
    /// Default 3000.
    pub gravity_hold_ms: u16,
    /// Longest step integrated, µs: a gap between readings longer than
    /// this is integrated as this long (a lost reading must not fling the
    /// estimate). Default 50 000.
    pub max_dt_us: u16,
    /// Estimator tuning.
    pub estimators: EstimatorSettings,
    /// Velocity and displacement tuning.
    pub translation: TranslationSettings,
    /// Direction detection tuning.
    pub direction: DirectionSettings,
}

impl Default for PipelineConfig {
    fn default() -> Self {
        Self {
            estimator: EstimatorKind::Kalman,
            subtract_average: true,
            assume_level: false,
            median: false,
            average: false,
            noise_gate: false,
            rate_hz: 200,
            scale: SensorScale::default(),
            calibration_ms: 5000,
            calibration_max_noise_mdps: 1000,
            gyro_gate_mdps: 300,
            gravity_time_constant_ms: 1000,
            gravity_hold_ms: 3000,
            max_dt_us: 50_000,
            estimators: EstimatorSettings::default(),
            translation: TranslationSettings::default(),
            direction: DirectionSettings::default(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn estimators_are_named_and_coded_once() {
        for (code, kind) in EstimatorKind::ALL.into_iter().enumerate() {
            assert_eq!(EstimatorKind::from_code(code as u8), Some(kind));
            assert_eq!(EstimatorKind::from_name(kind.name()), Some(kind));
        }
        assert_eq!(EstimatorKind::from_code(6), None);
        assert_eq!(EstimatorKind::from_name("madgwick"), None);
    }
}
