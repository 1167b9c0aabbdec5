//! The stages composed as the thesis's modes do (3.1, Table 3.1): calibration
//! by average subtraction, any smoothing (median, average) with any estimator,
//! an optional noise gate, translation and direction, fed one timestamped
//! sample at a time.
//!
//! Per sample: sanitize → (calibrate on the leading stationary window) →
//! subtract the averages → median → average → noise gate on the gyroscope →
//! orientation estimator → accelerometer into the world frame → gravity
//! low-pass and linear high-pass → velocity and displacement → direction.
//!
//! Translation is computed in a world frame carried by the gyroscope alone:
//! it starts at the estimated orientation (East-North-Up, heading relative to
//! the start) and then turns only with the calibrated gyro. The accelerometer
//! is rotated into it before gravity is separated, so turning the device does
//! not leak gravity into the linear acceleration; and the gyroscope, unlike an
//! estimator that trusts the accelerometer, is not fooled by linear
//! acceleration into tilting the frame. The frame drifts at the residual gyro
//! bias, which the gravity low-pass absorbs at rest; the gravity estimate is
//! held while the device moves (up to [`PipelineConfig::gravity_hold_s`]). For
//! a level device that does not turn, this is exactly the thesis's computation
//! in body axes.

use crate::average::AverageSmoother;
use crate::calibration::{Calibration, CalibrationAccumulator};
use crate::direction::{Direction, DirectionDetector, DirectionSettings};
use crate::estimator::{Estimator, EstimatorKind, EstimatorSettings, OrientationEstimator};
use crate::fixed::micros_from_seconds;
use crate::gravity::GravityLowPass;
use crate::integration::integrate_rate;
use crate::median::{MedianFilter, DEFAULT_MEDIAN_WINDOW};
use crate::noise_gate::NoiseGate;
use crate::quaternion::{EulerAngles, Quaternion};
use crate::sample::ImuSample;
use crate::scalar::Scalar;
use crate::translation::{Translation, TranslationSettings};
use crate::units::STANDARD_GRAVITY_MPS2;
use crate::vector::Vec3;

/// Everything a [`Pipeline`] can be told, in `f32` physical units. The
/// [`Default`] is the thesis's best mode: Kalman on average-subtracted data,
/// no smoothing, noise gate off.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PipelineConfig {
    /// The orientation estimator. Default [`EstimatorKind::Kalman`].
    pub estimator: EstimatorKind,
    /// Average subtraction (thesis mode 2): calibrate on the leading
    /// stationary window and subtract the biases. Default on.
    pub subtract_average: bool,
    /// Also subtract the accelerometer offsets found by the calibration. This
    /// assumes the device lies level while it calibrates (the thesis's
    /// stationary test); turn it off when it may rest tilted. Default on.
    pub calibrate_accel: bool,
    /// Length of the calibration window, s. Default 5.
    pub calibration_s: f32,
    /// A window whose gyroscope standard deviation exceeds this on any axis,
    /// °/s, was not taken at rest: it is thrown away and recorded again.
    /// Default 1 (the MPU-6050's noise is about 0.05; a hand holding it
    /// still, a few). Zero or less accepts any window.
    pub calibration_max_noise_dps: f32,
    /// Median filter over the last `MEDIAN_N` samples (thesis mode 5). Default off.
    pub median: bool,
    /// Average smoothing (thesis mode 4). Default off.
    pub average: bool,
    /// Noise reduction (thesis mode 3, "optimization"): gyroscope readings not
    /// above [`gyro_gate_dps`](Self::gyro_gate_dps) are ignored, and the
    /// velocity is reset at rest (Listing 3.3). Default off.
    pub noise_gate: bool,
    /// ε of the gyroscope noise gate, °/s. Default 0.3, about six times the
    /// MPU-6050's per-axis noise at 42 Hz bandwidth.
    pub gyro_gate_dps: f32,
    /// Time constant `a` of the gravity low-pass (2.18), s. Default 1.
    pub gravity_time_constant_s: f32,
    /// Longest time the gravity estimate is held while the device moves, s;
    /// after that it adapts again, so a wrong estimate cannot stick. Default 3.
    pub gravity_hold_s: f32,
    /// Longest step integrated, s: a gap between samples longer than this is
    /// integrated as this long (a lost sample must not fling the estimate).
    /// Default 0.1.
    pub max_dt_s: f32,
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
            calibrate_accel: true,
            calibration_s: 5.0,
            calibration_max_noise_dps: 1.0,
            median: false,
            average: false,
            noise_gate: false,
            gyro_gate_dps: 0.3,
            gravity_time_constant_s: 1.0,
            gravity_hold_s: 3.0,
            max_dt_s: 0.1,
            estimators: EstimatorSettings::default(),
            translation: TranslationSettings::default(),
            direction: DirectionSettings::default(),
        }
    }
}

/// What the pipeline knows after a sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PipelineOutput<S: Scalar> {
    /// Timestamp of the sample, µs.
    pub t_us: u32,
    /// Orientation, body → world (ENU, heading relative to the start).
    pub orientation: Quaternion<S>,
    /// Linear acceleration (gravity removed), world axes (see the module
    /// docs), m/s².
    pub linear_accel_mps2: Vec3<S>,
    /// Velocity, world axes, m/s.
    pub velocity_mps: Vec3<S>,
    /// Displacement since the start or the last reset, world axes, m.
    pub displacement_m: Vec3<S>,
    /// Direction of travel along the world axes.
    pub direction: Direction,
    /// True while the calibration window is being recorded; the orientation
    /// is then the accelerometer's tilt and nothing is integrated.
    pub calibrating: bool,
}

impl<S: Scalar> PipelineOutput<S> {
    /// Roll, pitch and yaw of [`orientation`](Self::orientation), degrees.
    pub fn euler(&self) -> EulerAngles<S> {
        self.orientation.to_euler()
    }

    /// The same output in `f32` (for display and comparison on a host).
    pub fn to_f32(&self) -> PipelineOutput<f32> {
        let q = self.orientation;
        let vector = |v: Vec3<S>| v.convert(S::to_f32);
        PipelineOutput {
            t_us: self.t_us,
            orientation: Quaternion::new(q.w.to_f32(), q.x.to_f32(), q.y.to_f32(), q.z.to_f32()),
            linear_accel_mps2: vector(self.linear_accel_mps2),
            velocity_mps: vector(self.velocity_mps),
            displacement_m: vector(self.displacement_m),
            direction: self.direction,
            calibrating: self.calibrating,
        }
    }
}

/// Where the pipeline is in its life.
#[derive(Clone, Copy, Debug)]
enum Phase<S> {
    /// Recording the stationary window; `elapsed_us` since its first sample.
    Calibrating {
        elapsed_us: u32,
        accumulator: CalibrationAccumulator<S>,
    },
    /// The next sample initialises the orientation from the accelerometer:
    /// from `rest_accel_g` when a calibration has just measured it, else from
    /// the sample itself.
    Starting { rest_accel_g: Option<Vec3<S>> },
    /// Fusing.
    Running,
}

impl<S: Scalar> Phase<S> {
    /// The start of a calibration window.
    fn calibration_start() -> Self {
        Phase::Calibrating {
            elapsed_us: 0,
            accumulator: CalibrationAccumulator::new(),
        }
    }
}

/// The composed fusion pipeline, generic over the numeric type `S` and the
/// median window `MEDIAN_N` (3 by default, as in the thesis).
#[derive(Clone, Debug)]
pub struct Pipeline<S: Scalar, const MEDIAN_N: usize = DEFAULT_MEDIAN_WINDOW> {
    config: PipelineConfig,
    calibration_window_us: u32,
    max_dt_s: S::Fine,
    max_dt_us: u32,
    calibration_max_noise_dps: S,
    calibration_restarts: u32,
    gyro_gate: NoiseGate<S>,
    phase: Phase<S>,
    calibration: Option<Calibration<S>>,
    gyro_median: MedianFilter<S, MEDIAN_N>,
    accel_median: MedianFilter<S, MEDIAN_N>,
    gyro_average: AverageSmoother<S>,
    accel_average: AverageSmoother<S>,
    estimator: Estimator<S>,
    gravity: GravityLowPass<S>,
    gravity_hold_s: S,
    moving_s: S,
    /// The gyro-only frame translation is computed in.
    translation_frame: Quaternion<S>,
    translation: Translation<S>,
    direction: DirectionDetector<S>,
    last_t_us: Option<u32>,
    rejected_gaps: u32,
}

impl<S: Scalar, const MEDIAN_N: usize> Pipeline<S, MEDIAN_N> {
    /// A pipeline that has seen no sample yet.
    #[inline(never)]
    pub fn new(config: PipelineConfig) -> Self {
        // Integer conversions: no floating-point arithmetic in a fixed-point
        // build (see `fusion::fixed`).
        Self {
            config,
            calibration_window_us: micros_from_seconds(config.calibration_s).min(3_600_000_000),
            max_dt_s: S::Fine::from_f32(config.max_dt_s).clamp_to(S::Fine::ZERO, S::Fine::ONE),
            max_dt_us: micros_from_seconds(config.max_dt_s).min(1_000_000),
            calibration_max_noise_dps: S::from_f32(config.calibration_max_noise_dps),
            calibration_restarts: 0,
            gyro_gate: NoiseGate::new(S::from_f32(config.gyro_gate_dps)),
            // Average subtraction starts with a calibration window.
            phase: if config.subtract_average {
                Phase::calibration_start()
            } else {
                Phase::Starting { rest_accel_g: None }
            },
            calibration: None,
            gyro_median: MedianFilter::new(),
            accel_median: MedianFilter::new(),
            gyro_average: AverageSmoother::new(),
            accel_average: AverageSmoother::new(),
            estimator: Estimator::new(config.estimator, &config.estimators, Quaternion::IDENTITY),
            gravity: GravityLowPass::new(config.gravity_time_constant_s),
            gravity_hold_s: S::from_f32(config.gravity_hold_s).clamp_to(S::ZERO, S::constant(60.0)),
            moving_s: S::ZERO,
            translation_frame: Quaternion::IDENTITY,
            translation: Translation::new(&config.translation),
            direction: DirectionDetector::new(&config.direction),
            last_t_us: None,
            rejected_gaps: 0,
        }
    }

    /// The configuration, with any live changes applied.
    pub fn config(&self) -> &PipelineConfig {
        &self.config
    }

    /// The calibration in use, if one has been made or set.
    pub fn calibration(&self) -> Option<&Calibration<S>> {
        self.calibration.as_ref()
    }

    /// Whether the calibration window is being recorded.
    pub fn is_calibrating(&self) -> bool {
        matches!(self.phase, Phase::Calibrating { .. })
    }

    /// How far the calibration window is, 0–100 %, while it is recorded.
    pub fn calibration_progress_percent(&self) -> Option<u8> {
        match self.phase {
            Phase::Calibrating { elapsed_us, .. } => {
                // u32 only: 64-bit division is slow and fragile on the AVR.
                let per_percent = (self.calibration_window_us / 100).max(1);
                Some((elapsed_us / per_percent).min(100) as u8)
            }
            _ => None,
        }
    }

    /// How many calibration windows were thrown away because the device moved.
    pub fn calibration_restarts(&self) -> u32 {
        self.calibration_restarts
    }

    /// Number of gaps between samples that were longer than `max_dt_s` (or
    /// went back in time by less than a wrap) and were integrated as `max_dt_s`.
    pub fn clamped_gaps(&self) -> u32 {
        self.rejected_gaps
    }

    /// Uses `calibration` (for example one stored in EEPROM) instead of
    /// recording a new one, and restarts the orientation from the next sample.
    pub fn set_calibration(&mut self, calibration: Calibration<S>) {
        self.calibration = Some(calibration);
        self.phase = Phase::Starting { rest_accel_g: None };
    }

    /// Starts recording a new calibration window with the next sample.
    pub fn recalibrate(&mut self) {
        self.phase = Phase::calibration_start();
    }

    /// Switches the estimator live; the new one continues from the current
    /// orientation.
    pub fn set_estimator(&mut self, kind: EstimatorKind) {
        self.config.estimator = kind;
        let orientation = self.estimator.orientation();
        self.estimator = Estimator::new(kind, &self.config.estimators, orientation);
    }

    /// Turns average subtraction on or off; turning it on without a
    /// calibration starts one.
    pub fn set_subtract_average(&mut self, on: bool) {
        self.config.subtract_average = on;
        if on && self.calibration.is_none() && !self.is_calibrating() {
            self.recalibrate();
        }
    }

    /// Turns the median filter on or off.
    pub fn set_median(&mut self, on: bool) {
        self.config.median = on;
    }

    /// Turns average smoothing on or off.
    pub fn set_average(&mut self, on: bool) {
        self.config.average = on;
    }

    /// Turns the noise gate on or off.
    pub fn set_noise_gate(&mut self, on: bool) {
        self.config.noise_gate = on;
    }

    /// The thesis's reset (key R): orientation from the accelerometer at the
    /// next sample, displacement and velocity to zero, direction to rest. The
    /// calibration and the gravity estimate are kept.
    pub fn reset(&mut self) {
        if !self.is_calibrating() {
            self.phase = Phase::Starting { rest_accel_g: None };
        }
        self.translation.reset();
        self.direction.reset();
    }

    /// Feeds one sample and returns the state after it.
    #[inline(never)]
    pub fn update(&mut self, sample: ImuSample<S>) -> PipelineOutput<S> {
        let sample = sample.sanitized();
        let dt_us = self.advance_clock(sample.t_us);
        let mut dt_s = S::Fine::from_micros(dt_us);
        if dt_s > self.max_dt_s {
            dt_s = self.max_dt_s;
            self.rejected_gaps = self.rejected_gaps.saturating_add(1);
        }

        if let Phase::Calibrating {
            elapsed_us,
            accumulator,
        } = self.phase
        {
            return self.calibrating(sample, dt_us, elapsed_us, accumulator);
        }

        let sample = self.corrected(sample);
        let gyro_dps = if self.config.noise_gate {
            self.gyro_gate.apply(sample.gyro_dps)
        } else {
            sample.gyro_dps
        };

        if let Phase::Starting { rest_accel_g } = self.phase {
            let start = Quaternion::from_accelerometer(rest_accel_g.unwrap_or(sample.accel_g))
                .unwrap_or_default();
            self.estimator.reset(start);
            self.translation_frame = start;
            self.phase = Phase::Running;
        } else {
            self.estimator.update(gyro_dps, sample.accel_g, dt_s);
            self.translation_frame = integrate_rate(self.translation_frame, gyro_dps, dt_s);
        }

        let accel_world_g = self.translation_frame.rotate(sample.accel_g);
        let moving = !self.translation.is_at_rest();
        self.moving_s = if moving {
            self.moving_s + S::from_fine(dt_s)
        } else {
            S::ZERO
        };
        let hold = moving && self.moving_s < self.gravity_hold_s;
        let linear_g = self.gravity.update(accel_world_g, dt_s, hold);
        let linear_mps2 = linear_g.scale(S::constant(STANDARD_GRAVITY_MPS2));
        self.translation
            .update(linear_mps2, dt_s, self.config.noise_gate);
        self.direction.update(
            self.translation.velocity_mps(),
            self.translation.is_at_rest(),
            dt_s,
        );
        self.output(
            sample.t_us,
            self.estimator.orientation(),
            linear_mps2,
            false,
        )
    }

    /// One sample of the calibration window (`elapsed_us` long so far, summed
    /// in `accumulator`): add it, and at the end of the window accept the
    /// calibration or, if the device moved, start over.
    #[inline(never)]
    fn calibrating(
        &mut self,
        sample: ImuSample<S>,
        dt_us: u32,
        elapsed_us: u32,
        mut accumulator: CalibrationAccumulator<S>,
    ) -> PipelineOutput<S> {
        accumulator.add(&sample);
        // Clamped like every step, so a jump in the clock cannot end the
        // window early.
        let elapsed_us = elapsed_us.saturating_add(dt_us.min(self.max_dt_us));
        self.phase = Phase::Calibrating {
            elapsed_us,
            accumulator,
        };
        if elapsed_us >= self.calibration_window_us {
            let calibration = accumulator.finish();
            let moved = calibration.is_some_and(|c| {
                self.calibration_max_noise_dps > S::ZERO
                    && c.gyro_noise_dps > self.calibration_max_noise_dps
            });
            if moved {
                self.calibration_restarts = self.calibration_restarts.saturating_add(1);
                self.recalibrate();
            } else {
                self.calibration = calibration;
                let include_accel = self.config.calibrate_accel;
                let rest_accel_g = self.calibration.map(|c| {
                    let mean = ImuSample::new(0, Vec3::ZERO, c.mean_accel_g);
                    c.apply(mean, include_accel).accel_g
                });
                self.phase = Phase::Starting { rest_accel_g };
            }
        }
        let tilt = Quaternion::from_accelerometer(sample.accel_g).unwrap_or_default();
        self.output(sample.t_us, tilt, Vec3::ZERO, true)
    }

    /// Time since the previous sample, µs (0 for the first). Timestamps wrap
    /// around `u32`, so the difference is taken modulo 2³²; a timestamp that
    /// went backwards shows as a huge gap and is clamped by the caller.
    fn advance_clock(&mut self, t_us: u32) -> u32 {
        let dt_us = self.last_t_us.map_or(0, |last| t_us.wrapping_sub(last));
        self.last_t_us = Some(t_us);
        dt_us
    }

    /// Average subtraction, then the enabled smoothing.
    #[inline(never)]
    fn corrected(&mut self, sample: ImuSample<S>) -> ImuSample<S> {
        let mut sample = match (&self.calibration, self.config.subtract_average) {
            (Some(calibration), true) => calibration.apply(sample, self.config.calibrate_accel),
            _ => sample,
        };
        // The filters keep their history while they are off, so that
        // switching them on is seamless; they only compute while on.
        if self.config.median {
            sample.gyro_dps = self.gyro_median.filter(sample.gyro_dps);
            sample.accel_g = self.accel_median.filter(sample.accel_g);
        } else {
            self.gyro_median.record(sample.gyro_dps);
            self.accel_median.record(sample.accel_g);
        }
        if self.config.average {
            sample.gyro_dps = self.gyro_average.smooth(sample.gyro_dps);
            sample.accel_g = self.accel_average.smooth(sample.accel_g);
        } else {
            self.gyro_average.record(sample.gyro_dps);
            self.accel_average.record(sample.accel_g);
        }
        sample
    }

    fn output(
        &self,
        t_us: u32,
        orientation: Quaternion<S>,
        linear_accel_mps2: Vec3<S>,
        calibrating: bool,
    ) -> PipelineOutput<S> {
        PipelineOutput {
            t_us,
            orientation,
            linear_accel_mps2,
            velocity_mps: self.translation.velocity_mps(),
            displacement_m: self.translation.displacement_m(),
            direction: self.direction.direction(),
            calibrating,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn level(t_us: u32, gyro: [f32; 3]) -> ImuSample<f32> {
        ImuSample::new(t_us, Vec3::from_array(gyro), Vec3::new(0.01, -0.02, 1.0))
    }

    #[test]
    fn calibrates_then_subtracts_the_bias() {
        let mut p: Pipeline<f32> = Pipeline::new(PipelineConfig {
            calibration_s: 1.0,
            ..PipelineConfig::default()
        });
        let mut t = 0;
        let mut previous_percent = 0;
        while p.is_calibrating() {
            let percent = p.calibration_progress_percent().unwrap();
            assert!(percent >= previous_percent && percent < 100, "{percent}");
            previous_percent = percent;
            let out = p.update(level(t, [1.0, -2.0, 3.0]));
            assert!(out.calibrating);
            t += 10_000;
        }
        assert!(previous_percent >= 98);
        assert_eq!(p.calibration_progress_percent(), None);
        let cal = p.calibration().unwrap();
        assert!((cal.gyro_bias_dps - Vec3::new(1.0, -2.0, 3.0)).norm() < 1e-5);
        let mut out = p.update(level(t, [1.0, -2.0, 3.0]));
        for _ in 0..500 {
            t += 10_000;
            out = p.update(level(t, [1.0, -2.0, 3.0]));
        }
        let e = out.euler();
        assert!(e.roll_deg.abs() < 1e-3 && e.pitch_deg.abs() < 1e-3 && e.yaw_deg.abs() < 1e-3);
        assert!(!out.calibrating);
    }

    #[test]
    fn a_window_taken_while_moving_is_recorded_again() {
        let mut p: Pipeline<f32> = Pipeline::new(PipelineConfig {
            calibration_s: 1.0,
            ..PipelineConfig::default()
        });
        let mut t = 0;
        // One second of shaking (±5 °/s), then one second at rest.
        for i in 0..101 {
            let shake = if i % 2 == 0 { 5.0 } else { -5.0 };
            p.update(level(t, [shake, 0.0, 0.0]));
            t += 10_000;
        }
        assert!(p.is_calibrating());
        assert_eq!(p.calibration_restarts(), 1);
        while p.is_calibrating() {
            p.update(level(t, [0.5, 0.0, 0.0]));
            t += 10_000;
        }
        assert!((p.calibration().unwrap().gyro_bias_dps.x - 0.5).abs() < 1e-4);
        // A clock that jumps does not end a window early.
        let mut q: Pipeline<f32> = Pipeline::new(PipelineConfig::default());
        q.update(level(0, [0.0; 3]));
        q.update(level(60_000_000, [0.0; 3]));
        assert!(q.is_calibrating());
    }

    #[test]
    fn raw_mode_integrates_the_bias() {
        let mut p: Pipeline<f32> = Pipeline::new(PipelineConfig {
            estimator: EstimatorKind::GyroIntegration,
            subtract_average: false,
            ..PipelineConfig::default()
        });
        let mut out = p.update(level(0, [0.0, 0.0, 2.0]));
        for i in 1..=100 {
            out = p.update(level(i * 10_000, [0.0, 0.0, 2.0]));
        }
        assert!((out.euler().yaw_deg - 2.0).abs() < 1e-3);
    }

    #[test]
    fn gaps_are_clamped_and_timestamps_may_wrap() {
        let mut p: Pipeline<f32> = Pipeline::new(PipelineConfig {
            estimator: EstimatorKind::GyroIntegration,
            subtract_average: false,
            ..PipelineConfig::default()
        });
        p.update(level(u32::MAX - 4_999, [0.0, 0.0, 10.0]));
        let out = p.update(level(5_000, [0.0, 0.0, 10.0])); // 10 ms across the wrap
        assert!((out.euler().yaw_deg - 0.1).abs() < 1e-4);
        let out = p.update(level(5_000 + 10_000_000, [0.0, 0.0, 10.0])); // 10 s gap
        assert!((out.euler().yaw_deg - 1.1).abs() < 1e-3);
        assert_eq!(p.clamped_gaps(), 1);
    }

    #[test]
    fn switching_estimators_keeps_the_orientation() {
        let mut p: Pipeline<f32> = Pipeline::new(PipelineConfig {
            subtract_average: false,
            ..PipelineConfig::default()
        });
        let tilted = |t| ImuSample::new(t, Vec3::ZERO, Vec3::new(0.0, 0.5, 0.866));
        let before = p.update(tilted(0)).orientation;
        p.set_estimator(EstimatorKind::Complementary2);
        let after = p.update(tilted(10_000)).orientation;
        assert!(before.angle_to_deg(after) < 0.01);
        assert_eq!(p.config().estimator, EstimatorKind::Complementary2);
    }
}
