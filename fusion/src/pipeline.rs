//! The stages composed as the thesis's modes do (3.1, Table 3.1), fed one
//! timestamped reading at a time: calibration by average subtraction, any
//! smoothing with any estimator, an optional noise gate, translation and
//! direction.
//!
//! Per reading, in LSB: (record the leading stationary window) → median of
//! three → average of two → subtract the calibration → noise gate; then,
//! in the pipeline's arithmetic: the orientation's frame → the
//! accelerometer in world axes → the estimator's correction from its tilt
//! error → one rotation by the gyroscope and the correction → gravity
//! low-pass and linear high-pass → velocity and displacement → direction.
//!
//! Euler angles (and the accelerometer's tilt, for the accelerometer-only
//! estimator and while calibrating) are computed when they are asked for,
//! not every reading: the firmware asks at its display rate.

use crate::average::Average2;
use crate::calibration::{Calibration, CalibrationWindow, Finishing};
use crate::config::{DirectionSettings, EstimatorKind, PipelineConfig};
use crate::direction::{Direction, DirectionDetector};
use crate::estimators::{Estimation, Estimator, Gains};
use crate::fixed::bytes::{ByteReader, ByteWriter};
use crate::fixed::gain::Factor;
use crate::fixed::product::saturating_square;
use crate::median::Median3;
use crate::noise_gate::gate;
use crate::numeric::Fixed;
use crate::quaternion::{EulerAngles, Quaternion};
use crate::reading::Reading;
use crate::translation::{Motion, Translation, TranslationGains};
use crate::vector::Vec3;

/// An arithmetic the whole pipeline runs in: [`Fixed`] or
/// [`Float`](crate::numeric::Float).
pub trait Fusion: Estimation + Motion {}

impl<N: Estimation + Motion> Fusion for N {}

/// What the pipeline knows after a reading, in `f32` (for a host).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PipelineOutput {
    /// Orientation, body → world (ENU, heading relative to the start).
    pub orientation: Quaternion,
    /// Velocity, world axes, m/s.
    pub velocity_mps: Vec3,
    /// Displacement since the start or the last reset, world axes, m.
    pub displacement_m: Vec3,
    /// Direction of travel along the world axes.
    pub direction: Direction,
    /// True while the calibration window is being recorded; the
    /// orientation is then the accelerometer's tilt and nothing is
    /// integrated.
    pub calibrating: bool,
}

impl PipelineOutput {
    /// Roll, pitch and yaw of [`orientation`](Self::orientation), degrees.
    pub fn euler(&self) -> EulerAngles<f32> {
        self.orientation.to_euler()
    }
}

/// The pipeline's constants, derived from its configuration: the gains,
/// factors and limits every sample uses, as the arithmetic `N` needs them.
///
/// A host derives them ([`new`](Self::new)); so do [`Pipeline::new`] and
/// [`Pipeline::reconfigure`], wherever they run. The 8-bit chip need not:
/// it can take them as bytes ([`to_bytes`](Self::to_bytes)), as
/// `pipeline-bench` does from the host that configures it, and a firmware
/// can carry them for each rate it offers, computed when it is built
/// ([`from_bytes`](Self::from_bytes) is a `const fn`). The derivation's
/// divisions and normalising loops, a tenth of the pipeline's flash, then
/// stay off the chip.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Constants<N: Fusion> {
    step_factor: N::StepFactor,
    gains: Gains<N>,
    translation: TranslationGains<N>,
    direction: DirectionSettings,
    gate_squared: u32,
    calibration_variance_limit: u32,
    calibration_ms: u16,
    max_dt_us: u16,
}

impl<N: Fusion> Constants<N> {
    /// The constants of `config`.
    pub fn new(config: &PipelineConfig) -> Self {
        let gyro_lsb = |mdps: u16| config.scale.gyro_lsb(u32::from(mdps));
        Self {
            step_factor: N::step_factor(config.scale),
            gains: Gains::new(config),
            translation: TranslationGains::new(config),
            direction: config.direction,
            gate_squared: saturating_square(gyro_lsb(config.gyro_gate_mdps)),
            calibration_variance_limit: match config.calibration_max_noise_mdps {
                0 => u32::MAX,
                mdps => saturating_square(gyro_lsb(mdps)),
            },
            calibration_ms: config.calibration_ms,
            max_dt_us: config.max_dt_us,
        }
    }
}

impl Constants<Fixed> {
    /// Length of [`to_bytes`](Self::to_bytes)'s encoding.
    pub const BYTES: usize = 133;

    /// The constants as bytes: every field in turn, little-endian.
    pub fn to_bytes(&self) -> [u8; Self::BYTES] {
        let mut bytes = [0; Self::BYTES];
        let mut w = ByteWriter::new(&mut bytes);
        self.step_factor.write_to(&mut w);
        self.gains.write_to(&mut w);
        self.translation.write_to(&mut w);
        self.direction.write_to(&mut w);
        w.u32(self.gate_squared);
        w.u32(self.calibration_variance_limit);
        w.u16(self.calibration_ms);
        w.u16(self.max_dt_us);
        assert_eq!(w.position(), Self::BYTES);
        bytes
    }

    /// The constants [`to_bytes`](Self::to_bytes) encoded (at compile time
    /// too, in a `const`). Out of line: on the chip it is the pipeline's
    /// code, not its caller's.
    #[cfg_attr(target_arch = "avr", inline(never))]
    pub const fn from_bytes(bytes: &[u8; Self::BYTES]) -> Self {
        Self::read_from(&mut ByteReader::new(bytes))
    }

    const fn read_from(r: &mut ByteReader) -> Self {
        Self {
            step_factor: Factor::read_from(r),
            gains: Gains::read_from(r),
            translation: TranslationGains::read_from(r),
            direction: DirectionSettings::read_from(r),
            gate_squared: r.u32(),
            calibration_variance_limit: r.u32(),
            calibration_ms: r.u16(),
            max_dt_us: r.u16(),
        }
    }
}

/// The live switches of the thesis's modes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
struct Switches {
    subtract_average: bool,
    assume_level: bool,
    median: bool,
    average: bool,
    noise_gate: bool,
}

impl Switches {
    /// The switches `config` sets.
    fn of(config: &PipelineConfig) -> Self {
        Self {
            subtract_average: config.subtract_average,
            assume_level: config.assume_level,
            median: config.median,
            average: config.average,
            noise_gate: config.noise_gate,
        }
    }
}

/// What the pipeline integrates once it fuses.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Fusing<N: Fusion> {
    orientation: N::Quaternion,
    carry: N::Carry,
    learned_bias: N::Rate,
    estimator: Estimator<N>,
    translation: Translation<N>,
    direction: DirectionDetector,
}

impl<N: Fusion> Fusing<N> {
    /// Fusing from `orientation` (`settled`, or from one reading) with
    /// `kind`, nothing learned, at rest at the origin.
    fn start(
        orientation: N::Quaternion,
        gains: &Gains<N>,
        kind: EstimatorKind,
        settled: bool,
    ) -> Self {
        Self {
            orientation,
            carry: N::Carry::default(),
            learned_bias: N::Rate::default(),
            estimator: Estimator::new(gains, kind, settled),
            translation: Translation::default(),
            direction: DirectionDetector::default(),
        }
    }

    /// One reading: the orientation's frame, the accelerometer reading of
    /// the same instant (`accel`, the previous sample's) in world axes, the
    /// rest and the bias learned at it (by an estimator that does, from
    /// that reading and `gyro_q8`), the estimator's correction, one
    /// rotation by it and this sample's gyroscope reading, translation and
    /// direction.
    #[cfg_attr(target_arch = "avr", inline(never))]
    fn update(
        &mut self,
        constants: &Constants<N>,
        gyro_q8: &[i32; 3],
        accel: &[i16; 3],
        (dt_us, step_scale): (u16, &N::StepScale),
        zero_velocity_rule: bool,
    ) {
        let frame = N::frame(&self.orientation, &mut self.carry);
        let mut world = N::to_world(&frame, accel);
        let innovation = if self.estimator.needs_innovation() {
            N::innovation(&world, accel, self.estimator.limit(&constants.gains))
        } else {
            None
        };
        if self.estimator.learns_at_rest() {
            self.estimator.learn_at_rest(
                &constants.gains,
                gyro_q8,
                accel,
                dt_us,
                &mut self.learned_bias,
            );
        }
        let correction = self.estimator.update(
            &constants.gains,
            &frame,
            &world,
            innovation.as_ref(),
            &mut self.learned_bias,
        );
        let mut step = N::gyro_step(gyro_q8, &self.learned_bias, step_scale);
        N::rotate(
            &mut self.orientation,
            &frame,
            &mut step,
            correction.as_ref(),
            &mut self.carry,
        );
        let translation = &constants.translation;
        self.translation.update(
            translation,
            &mut world,
            correction.as_ref(),
            dt_us,
            zero_velocity_rule,
        );
        let moving = !self.translation.is_at_rest(translation);
        let supposed = if moving {
            N::dominant(self.translation.velocity())
        } else {
            None
        };
        self.direction.update(&constants.direction, supposed, dt_us);
    }
}

/// The gyroscope's scale for the latest step length, derived again only
/// when the length changes (readings come at a steady rate).
#[derive(Clone, Copy, Debug)]
struct StepScaleMemo<N: Fusion> {
    dt_us: u16,
    scale: N::StepScale,
}

impl<N: Fusion> StepScaleMemo<N> {
    /// The scale of steps of `dt_us` µs for the gyroscope's `factor`.
    fn of(dt_us: u16, factor: &N::StepFactor) -> Self {
        Self {
            dt_us,
            scale: N::step_scale(dt_us, factor),
        }
    }

    /// The scale of a step of `dt_us` µs, derived if it is not the last's.
    fn scale(&mut self, dt_us: u16, factor: &N::StepFactor) -> &N::StepScale {
        if dt_us != self.dt_us {
            *self = Self::of(dt_us, factor);
        }
        &self.scale
    }
}

/// Where the pipeline is in its life.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Stage<N: Fusion> {
    /// Recording the stationary window; then, once it is complete, turning
    /// it into a calibration, a part a reading ([`Finishing::STEPS`] of
    /// them), with the readings meanwhile unused. (One variant for both: a
    /// change of stage copies the window, and the copy alone cost the
    /// sample that completes the window some 1,200 cycles.)
    Calibrating {
        /// The sums.
        window: CalibrationWindow,
        /// Whether the window is complete and being worked out.
        complete: bool,
        /// The parts done (ready from the start: setting it up in the
        /// sample that completes the window cost 250 cycles).
        finishing: Finishing,
    },
    /// The next reading starts the orientation from the accelerometer: from
    /// its mean over the window, calibrated and kept as the latest reading,
    /// when a calibration was just recorded (`from_rest`), else from the
    /// reading itself.
    Starting { from_rest: bool },
    /// Fusing.
    Running(Fusing<N>),
}

/// The composed fusion pipeline in the arithmetic `N` (fixed point, the
/// firmware's, by default). It keeps its constants and its state, not its
/// configuration: the caller keeps that, and hands it over again when it
/// changes ([`reconfigure`](Self::reconfigure)).
#[derive(Clone, Copy, Debug)]
pub struct Pipeline<N: Fusion = Fixed> {
    stage: Stage<N>,
    constants: Constants<N>,
    step_scale: StepScaleMemo<N>,
    estimator: EstimatorKind,
    switches: Switches,
    calibration: Option<Calibration>,
    median: Median3,
    average: Average2,
    /// The latest accelerometer reading, calibrated (the mean one at the
    /// end of a calibration).
    accel: [i16; 3],
    last_t_us: Option<u32>,
    calibration_restarts: u16,
    clamped_gaps: u16,
}

impl<N: Fusion> Stage<N> {
    /// A new, empty calibration window.
    fn calibrating() -> Self {
        Stage::Calibrating {
            window: CalibrationWindow::default(),
            complete: false,
            finishing: Finishing::default(),
        }
    }
}

impl<N: Fusion> Pipeline<N> {
    /// A pipeline that has seen no reading yet.
    pub fn new(config: PipelineConfig) -> Self {
        Self::with_constants(&config, Constants::new(&config))
    }

    /// [`new`](Self::new) with `config`'s constants derived elsewhere
    /// (`constants` is `Constants::new(config)`, on a host or at build
    /// time): of `config` only the estimator and the switches are read.
    #[cfg_attr(target_arch = "avr", inline(never))]
    pub fn with_constants(config: &PipelineConfig, constants: Constants<N>) -> Self {
        Self {
            stage: if config.subtract_average {
                Stage::calibrating()
            } else {
                Stage::Starting { from_rest: false }
            },
            step_scale: StepScaleMemo::of(0, &constants.step_factor),
            constants,
            estimator: config.estimator,
            switches: Switches::of(config),
            calibration: None,
            median: Median3::default(),
            average: Average2::default(),
            accel: [0; 3],
            last_t_us: None,
            calibration_restarts: 0,
            clamped_gaps: 0,
        }
    }

    /// Takes a changed configuration live: new constants (rate, ranges,
    /// gains), switches and estimator; the state is kept, the calibration
    /// too (recalibrate if the ranges changed).
    pub fn reconfigure(&mut self, config: &PipelineConfig) {
        self.reconfigure_with_constants(config, Constants::new(config));
    }

    /// [`reconfigure`](Self::reconfigure) with `config`'s constants derived
    /// elsewhere (as for [`with_constants`](Self::with_constants)).
    pub fn reconfigure_with_constants(&mut self, config: &PipelineConfig, constants: Constants<N>) {
        self.step_scale = StepScaleMemo::of(0, &constants.step_factor);
        self.constants = constants;
        self.set_estimator(config.estimator);
        self.set_subtract_average(config.subtract_average);
        self.switches = Switches::of(config);
    }

    /// The active estimator.
    pub fn estimator(&self) -> EstimatorKind {
        self.estimator
    }

    /// The calibration in use, if one has been made or set.
    pub fn calibration(&self) -> Option<&Calibration> {
        self.calibration.as_ref()
    }

    /// Whether the calibration window is being recorded or worked out.
    pub fn is_calibrating(&self) -> bool {
        matches!(self.stage, Stage::Calibrating { .. })
    }

    /// How far the calibration window is, 0–100 %, while it is recorded.
    pub fn calibration_progress_percent(&self) -> Option<u8> {
        match &self.stage {
            Stage::Calibrating { window, .. } => {
                let per_percent = (u32::from(self.constants.calibration_ms) * 10).max(1);
                Some((window.elapsed_us() / per_percent).min(100) as u8)
            }
            _ => None,
        }
    }

    /// How many calibration windows were thrown away because the device moved.
    pub fn calibration_restarts(&self) -> u16 {
        self.calibration_restarts
    }

    /// How many gaps between readings were longer than the longest step
    /// (or went back in time) and were integrated as that step.
    pub fn clamped_gaps(&self) -> u16 {
        self.clamped_gaps
    }

    /// Uses `calibration` (one stored in EEPROM, say) instead of recording
    /// a new one, and restarts the orientation from the next reading.
    pub fn set_calibration(&mut self, calibration: Calibration) {
        self.calibration = Some(calibration);
        self.stage = Stage::Starting { from_rest: false };
    }

    /// Starts recording a new calibration window with the next reading.
    pub fn recalibrate(&mut self) {
        self.stage = Stage::calibrating();
    }

    /// Switches the estimator live; the new one continues from the current
    /// orientation, with nothing learned.
    pub fn set_estimator(&mut self, kind: EstimatorKind) {
        let orientation = self.orientation();
        self.estimator = kind;
        if let Stage::Running(fusing) = &mut self.stage {
            fusing.orientation = orientation;
            fusing.estimator = Estimator::new(&self.constants.gains, kind, true);
            fusing.learned_bias = N::Rate::default();
        }
    }

    /// Turns average subtraction on or off; turning it on without a
    /// calibration starts one.
    pub fn set_subtract_average(&mut self, on: bool) {
        self.switches.subtract_average = on;
        if on && self.calibration.is_none() && !self.is_calibrating() {
            self.recalibrate();
        }
    }

    /// Turns the median filter on or off.
    pub fn set_median(&mut self, on: bool) {
        if on && !self.switches.median {
            self.median = Median3::default();
        }
        self.switches.median = on;
    }

    /// Turns average smoothing on or off.
    pub fn set_average(&mut self, on: bool) {
        if on && !self.switches.average {
            self.average = Average2::default();
        }
        self.switches.average = on;
    }

    /// Turns the noise gate on or off.
    pub fn set_noise_gate(&mut self, on: bool) {
        self.switches.noise_gate = on;
    }

    /// The thesis's reset (key R): orientation from the accelerometer at the
    /// next reading, displacement and velocity to zero, direction to rest.
    /// The calibration is kept.
    pub fn reset(&mut self) {
        if !self.is_calibrating() {
            self.stage = Stage::Starting { from_rest: false };
        }
    }

    /// Feeds one reading.
    #[cfg_attr(target_arch = "avr", inline(never))]
    pub fn update(&mut self, reading: Reading) {
        let dt_us = self.advance_clock(reading.t_us);
        // The enabled smoothing (a filter switched on starts from no
        // history), then the gyroscope in 2⁻⁸ LSB. The calibration window
        // takes the readings as they come, so the smoothing waits while it
        // is recorded (and starts from no history once fusing starts).
        let smoothing = !matches!(self.stage, Stage::Calibrating { .. });
        let ([gx, gy, gz], [ax, ay, az]) = (reading.gyro, reading.accel);
        let mut channels = [gx, gy, gz, ax, ay, az];
        if self.switches.median && smoothing {
            self.median.filter(&mut channels);
        }
        let mut gyro_q8 = [
            i32::from(channels[0]) << 8,
            i32::from(channels[1]) << 8,
            i32::from(channels[2]) << 8,
        ];
        if self.switches.average && smoothing {
            self.average.smooth(&mut channels, &mut gyro_q8);
        }
        match &mut self.stage {
            Stage::Calibrating {
                window,
                complete,
                finishing,
            } => {
                self.accel = reading.accel;
                if !*complete {
                    window.add(&reading.gyro, &reading.accel, dt_us);
                    let window_us = u32::from(self.constants.calibration_ms) * 1000;
                    *complete = window.elapsed_us() >= window_us || window.is_full();
                } else if finishing.step(window, self.constants.translation.lsb_per_g()) {
                    let calibration = *finishing.calibration();
                    self.conclude_calibration(&calibration);
                }
            }
            &mut Stage::Starting { from_rest } => {
                if !from_rest {
                    self.accel = [channels[3], channels[4], channels[5]];
                    calibrate(
                        &self.calibration,
                        self.switches,
                        &mut [0; 3],
                        &mut self.accel,
                    );
                }
                self.start(from_rest);
            }
            Stage::Running(fusing) => {
                // The previous reading goes with the orientation as it is;
                // this one with it after this sample's gyroscope reading.
                let previous = self.accel;
                self.accel = [channels[3], channels[4], channels[5]];
                calibrate(
                    &self.calibration,
                    self.switches,
                    &mut gyro_q8,
                    &mut self.accel,
                );
                if self.switches.noise_gate {
                    gate(&mut gyro_q8, self.constants.gate_squared);
                }
                let step_scale = self.step_scale.scale(dt_us, &self.constants.step_factor);
                fusing.update(
                    &self.constants,
                    &gyro_q8,
                    &previous,
                    (dt_us, step_scale),
                    self.switches.noise_gate,
                );
            }
        }
    }

    /// The first fused reading: the orientation from the latest
    /// accelerometer reading (calibrated; the window's mean if `from_rest`),
    /// nothing integrated yet.
    #[cfg_attr(target_arch = "avr", inline(never))]
    fn start(&mut self, from_rest: bool) {
        let orientation = N::tilt_quaternion(&self.accel).unwrap_or(N::IDENTITY);
        self.stage = Stage::Running(Fusing::start(
            orientation,
            &self.constants.gains,
            self.estimator,
            from_rest,
        ));
    }

    /// The calibration of a finished window: taken, or the window started
    /// over if the device moved.
    #[cfg_attr(target_arch = "avr", inline(never))]
    fn conclude_calibration(&mut self, calibration: &Calibration) {
        if calibration.gyro_variance > self.constants.calibration_variance_limit {
            self.calibration_restarts = self.calibration_restarts.saturating_add(1);
            return self.recalibrate();
        }
        self.calibration = Some(*calibration);
        // The smoothing waited through the window: what it holds is older.
        self.median = Median3::default();
        self.average = Average2::default();
        self.accel = calibration.accel_mean;
        calibrate(
            &self.calibration,
            self.switches,
            &mut [0; 3],
            &mut self.accel,
        );
        self.stage = Stage::Starting { from_rest: true };
    }

    /// Time since the previous reading, µs (0 for the first), at most the
    /// longest step. Timestamps wrap around `u32`, so the difference is
    /// taken modulo 2³²; one that went back in time shows as a huge gap and
    /// is clamped.
    fn advance_clock(&mut self, t_us: u32) -> u16 {
        let dt_us = self.last_t_us.map_or(0, |last| t_us.wrapping_sub(last));
        self.last_t_us = Some(t_us);
        if dt_us > u32::from(self.constants.max_dt_us) {
            self.clamped_gaps = self.clamped_gaps.saturating_add(1);
            self.constants.max_dt_us
        } else {
            dt_us as u16
        }
    }

    /// The fused orientation; `None` while the orientation is the
    /// accelerometer's tilt (calibrating, or the accelerometer-only
    /// estimator).
    fn fused_orientation(&self) -> Option<&N::Quaternion> {
        match &self.stage {
            Stage::Running(fusing) if self.estimator != EstimatorKind::Accelerometer => {
                Some(&fusing.orientation)
            }
            _ => None,
        }
    }

    /// The accelerometer's tilt; `None` for a zero reading.
    fn tilt(&self) -> Option<EulerAngles<N::Angle>> {
        N::tilt_euler(&self.accel)
    }

    /// The orientation of `tilt`: level (the identity) for none.
    fn tilt_orientation(tilt: Option<&EulerAngles<N::Angle>>) -> N::Quaternion {
        tilt.map_or(N::IDENTITY, N::from_tilt)
    }

    /// The orientation, body → world: the accelerometer's tilt while
    /// calibrating and for the accelerometer-only estimator.
    pub fn orientation(&self) -> N::Quaternion {
        match self.fused_orientation() {
            Some(q) => *q,
            None => Self::tilt_orientation(self.tilt().as_ref()),
        }
    }

    /// Roll, pitch and yaw of the orientation. The tilt's come straight from
    /// the accelerometer (equations 2.1–2.2), and the orientation is made
    /// from them: in fixed point the Euler angles of that orientation agree
    /// with them to 0.05° up to 80° of pitch, and to a few tenths of a
    /// degree nearer ±90°, where its 16-bit half angles show.
    pub fn euler(&self) -> EulerAngles<N::Angle> {
        match self.fused_orientation() {
            Some(q) => N::euler(q),
            None => self.tilt().unwrap_or_default(),
        }
    }

    /// The orientation and its Euler angles, what a display line or a
    /// frame sends, each computed once (see [`euler`](Self::euler)).
    pub fn orientation_and_euler(&self) -> (N::Quaternion, EulerAngles<N::Angle>) {
        match self.fused_orientation() {
            Some(&q) => {
                let euler = N::euler(&q);
                (q, euler)
            }
            None => {
                let tilt = self.tilt();
                (
                    Self::tilt_orientation(tilt.as_ref()),
                    tilt.unwrap_or_default(),
                )
            }
        }
    }

    /// Velocity, world axes (zero until it fuses; see
    /// [`Motion::Velocity`] for the
    /// fixed-point unit).
    pub fn velocity(&self) -> N::Velocity {
        match &self.stage {
            Stage::Running(fusing) => *fusing.translation.velocity(),
            _ => N::Velocity::default(),
        }
    }

    /// Displacement since the start or the last reset, world axes (see
    /// [`Motion::Displacement`]).
    pub fn displacement(&self) -> N::Displacement {
        match &self.stage {
            Stage::Running(fusing) => *fusing.translation.displacement(),
            _ => N::Displacement::default(),
        }
    }

    /// The accelerometer's sensitivity, LSB per g: the unit of the
    /// fixed-point velocity and displacement.
    pub fn accel_lsb_per_g(&self) -> u16 {
        self.constants.translation.lsb_per_g()
    }

    /// Direction of travel along the world axes.
    pub fn direction(&self) -> Direction {
        match &self.stage {
            Stage::Running(fusing) => fusing.direction.direction(),
            _ => Direction::Rest,
        }
    }

    /// The state after the latest reading, in `f32`.
    pub fn output(&self) -> PipelineOutput {
        PipelineOutput {
            orientation: N::to_f32(&self.orientation()),
            velocity_mps: Vec3::from_array(N::velocity_f32(
                &self.velocity(),
                self.constants.translation.lsb_per_g(),
            )),
            displacement_m: Vec3::from_array(N::displacement_f32(
                &self.displacement(),
                self.constants.translation.lsb_per_g(),
            )),
            direction: self.direction(),
            calibrating: self.is_calibrating(),
        }
    }
}

/// The calibration subtracted from a reading: the gyroscope's bias, and
/// the accelerometer's offsets when the device was known to lie level.
#[cfg_attr(target_arch = "avr", inline(never))]
fn calibrate(
    calibration: &Option<Calibration>,
    switches: Switches,
    gyro_q8: &mut [i32; 3],
    accel: &mut [i16; 3],
) {
    if let (Some(c), true) = (calibration, switches.subtract_average) {
        for i in 0..3 {
            gyro_q8[i] -= c.gyro_bias_q8[i];
            if switches.assume_level {
                accel[i] = accel[i].wrapping_sub(c.accel_offset[i]);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::numeric::Float;

    fn level(t_us: u32, gyro: [i16; 3]) -> Reading {
        Reading {
            t_us,
            gyro,
            accel: [160, -330, 16384],
        }
    }

    fn config(estimator: EstimatorKind, subtract_average: bool) -> PipelineConfig {
        PipelineConfig {
            estimator,
            subtract_average,
            rate_hz: 100,
            calibration_ms: 1000,
            ..PipelineConfig::default()
        }
    }

    /// Decoded at compile time: `from_bytes` is a `const fn`, as a firmware
    /// with constants computed at build time needs it.
    const ZERO_CONSTANTS: Constants<Fixed> = Constants::from_bytes(&[0; Constants::<Fixed>::BYTES]);

    #[test]
    fn constants_cross_to_the_chip_as_bytes_unchanged() {
        assert_eq!(ZERO_CONSTANTS.max_dt_us, 0);
        let mut unlimited = PipelineConfig::default();
        unlimited.estimators.accel_limit_mdeg = 0;
        unlimited.estimators.kalman.gate_tenths_sigma = 0;
        unlimited.calibration_max_noise_mdps = 0;
        unlimited.estimators.quaternion_motion_bias_ms = 0;
        unlimited.estimators.quaternion_rest_time_constant_ms = 0;
        let rates = [16, 100, 286, 500, 1000].map(|rate_hz| PipelineConfig {
            rate_hz,
            ..PipelineConfig::default()
        });
        for config in rates.into_iter().chain([unlimited]) {
            let constants = Constants::<Fixed>::new(&config);
            let bytes = constants.to_bytes();
            assert_eq!(Constants::from_bytes(&bytes), constants, "{config:?}");
            let mut reader = ByteReader::new(&bytes);
            Constants::read_from(&mut reader);
            assert_eq!(reader.position(), Constants::<Fixed>::BYTES);
        }
    }

    #[test]
    fn a_new_gyroscope_range_turns_the_next_step_by_its_scale() {
        // Gyro integration at 100 Hz, 1 310 LSB about z: 10 °/s at the
        // default ±250 °/s, 20 °/s once the range is ±500 °/s (65.5 LSB
        // per °/s), though the step's length stays the same.
        let mut c = config(EstimatorKind::GyroIntegration, false);
        let mut p: Pipeline = Pipeline::new(c);
        let yaw_after = |p: &mut Pipeline, samples: u32, t: &mut u32| {
            let before = p.euler().yaw;
            for _ in 0..samples {
                *t += 10_000;
                p.update(level(*t, [0, 0, 1_310]));
            }
            p.euler().yaw - before
        };
        let mut t = 0;
        yaw_after(&mut p, 2, &mut t);
        let slow = yaw_after(&mut p, 50, &mut t);
        c.scale.gyro_lsb_per_ten_dps /= 2;
        p.reconfigure(&c);
        let fast = yaw_after(&mut p, 50, &mut t);
        // Five degrees in half a second, then ten (in millidegrees).
        assert!((slow - 5_000).abs() < 20, "{slow}");
        assert!((fast - 10_000).abs() < 20, "{fast}");
    }

    #[test]
    fn calibrates_then_subtracts_the_bias() {
        let mut p: Pipeline<Float> = Pipeline::new(config(EstimatorKind::Kalman, true));
        let mut t = 0;
        let mut previous_percent = 0;
        while p.is_calibrating() {
            let percent = p.calibration_progress_percent().unwrap();
            // 100 % while the recorded window is worked out.
            assert!(percent >= previous_percent && percent <= 100, "{percent}");
            previous_percent = percent;
            p.update(level(t, [131, -262, 393]));
            assert!(p.output().calibrating || !p.is_calibrating());
            t += 10_000;
        }
        assert!(previous_percent >= 98);
        assert_eq!(
            p.calibration().unwrap().gyro_bias_q8,
            [131 << 8, -262 << 8, 393 << 8]
        );
        for _ in 0..500 {
            p.update(level(t, [131, -262, 393]));
            t += 10_000;
        }
        let e = p.euler();
        assert!(e.yaw.abs() < 1e-3, "{e:?}");
        assert!(!p.output().calibrating);
    }

    #[test]
    fn the_smoothing_waits_through_the_calibration_and_starts_afresh() {
        let mut c = config(EstimatorKind::Kalman, true);
        (c.median, c.average) = (true, true);
        let mut p: Pipeline = Pipeline::new(c);
        let mut t = 0;
        // Fusing, so that the filters hold history, then a new window.
        p.set_calibration(Calibration::default());
        for _ in 0..5 {
            p.update(level(t, [40, 0, 0]));
            t += 10_000;
        }
        assert_ne!(p.median, Median3::default());
        let held = (p.median, p.average);
        p.recalibrate();
        while p.is_calibrating() {
            p.update(level(t, [-40, 0, 0]));
            t += 10_000;
            if p.is_calibrating() {
                assert_eq!((p.median, p.average), held, "no reading smoothed");
            }
        }
        // The window's end dropped the old history; the next reading is
        // the first the filters see.
        assert_eq!(p.median, Median3::default());
        assert_eq!(p.average, Average2::default());
        p.update(level(t, [-40, 0, 0]));
        assert_ne!(p.median, Median3::default());
    }

    #[test]
    fn a_live_reconfiguration_takes_the_new_constants_and_keeps_the_calibration() {
        let mut p: Pipeline = Pipeline::new(config(EstimatorKind::Kalman, true));
        let mut t = 0;
        while p.is_calibrating() {
            p.update(level(t, [65, 0, 0]));
            t += 10_000;
        }
        let calibration = *p.calibration().unwrap();
        let faster = PipelineConfig {
            rate_hz: 500,
            ..config(EstimatorKind::Complementary1, true)
        };
        p.reconfigure(&faster);
        assert_eq!(p.constants, Constants::new(&faster));
        assert_ne!(
            p.constants,
            Constants::new(&config(EstimatorKind::Kalman, true))
        );
        assert_eq!(p.estimator(), EstimatorKind::Complementary1);
        assert_eq!(p.calibration(), Some(&calibration));
        assert!(!p.is_calibrating());
        // The same from constants derived elsewhere, as a chip takes them.
        let bytes = Constants::<Fixed>::new(&config(EstimatorKind::Kalman, true)).to_bytes();
        p.reconfigure_with_constants(
            &config(EstimatorKind::Kalman, true),
            Constants::from_bytes(&bytes),
        );
        assert_eq!(
            p.constants,
            Constants::new(&config(EstimatorKind::Kalman, true))
        );
        assert_eq!(p.estimator(), EstimatorKind::Kalman);
    }

    #[test]
    fn a_window_taken_while_moving_is_recorded_again() {
        let mut p: Pipeline = Pipeline::new(config(EstimatorKind::Kalman, true));
        let mut t = 0;
        // One second of shaking (±5 °/s), worked out, then one second at
        // rest.
        for i in 0..101 + u16::from(crate::calibration::Finishing::STEPS) {
            let shake = if i % 2 == 0 { 655 } else { -655 };
            p.update(level(t, [shake, 0, 0]));
            t += 10_000;
        }
        assert!(p.is_calibrating());
        assert_eq!(p.calibration_restarts(), 1);
        while p.is_calibrating() {
            p.update(level(t, [65, 0, 0]));
            t += 10_000;
        }
        assert_eq!(p.calibration().unwrap().gyro_bias_q8[0], 65 << 8);
        // A clock that jumps does not end a window early.
        let mut q: Pipeline = Pipeline::new(config(EstimatorKind::Kalman, true));
        q.update(level(0, [0; 3]));
        q.update(level(60_000_000, [0; 3]));
        assert!(q.is_calibrating());
    }

    #[test]
    fn raw_mode_integrates_the_bias_in_both_arithmetics() {
        let run = |p: &mut dyn FnMut(Reading)| {
            for i in 0..=100 {
                p(level(i * 10_000, [0, 0, 262])); // 2 °/s
            }
        };
        let mut fixed: Pipeline = Pipeline::new(config(EstimatorKind::GyroIntegration, false));
        run(&mut |r| fixed.update(r));
        let mut float: Pipeline<Float> =
            Pipeline::new(config(EstimatorKind::GyroIntegration, false));
        run(&mut |r| float.update(r));
        assert!(
            (float.euler().yaw - 2.0).abs() < 1e-3,
            "{:?}",
            float.euler()
        );
        assert!((fixed.euler().yaw - 2000).abs() <= 2, "{:?}", fixed.euler());
    }

    #[test]
    fn gaps_are_clamped_and_timestamps_may_wrap() {
        let mut p: Pipeline<Float> = Pipeline::new(config(EstimatorKind::GyroIntegration, false));
        p.update(level(u32::MAX - 4_999, [0, 0, 1310]));
        p.update(level(5_000, [0, 0, 1310])); // 10 ms across the wrap at 10 °/s
        assert!((p.euler().yaw - 0.1).abs() < 1e-4, "{:?}", p.euler());
        p.update(level(5_000 + 10_000_000, [0, 0, 1310])); // 10 s gap: 50 ms
        assert!((p.euler().yaw - 0.6).abs() < 1e-3);
        assert_eq!(p.clamped_gaps(), 1);
    }

    #[test]
    fn switching_estimators_keeps_the_orientation() {
        let mut p: Pipeline<Float> = Pipeline::new(config(EstimatorKind::Accelerometer, false));
        let tilted = |t| Reading {
            t_us: t,
            gyro: [0; 3],
            accel: [0, 8192, 14189],
        };
        p.update(tilted(0));
        let before = p.output().orientation;
        p.set_estimator(EstimatorKind::Complementary2);
        p.update(tilted(10_000));
        assert!(before.angle_to_deg(p.output().orientation) < 0.01);
        assert_eq!(p.estimator(), EstimatorKind::Complementary2);
    }
}
