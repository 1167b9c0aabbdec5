//! Long runs in fixed point: an hour at 1 kHz and a day at 10 Hz (its clock
//! wrapping around u32 microseconds 20 times) of a level device turning
//! about the vertical, with gyro bias and noise. Arithmetic is
//! overflow-checked in tests, so any integer overflow of time or state would
//! panic; saturation, where it is designed in, must leave every output in
//! range, and the Kalman filter must still hold the device level.

use fusion::{
    EstimatorKind, ImuSample, Pipeline, PipelineConfig, Quaternion, Scalar, Vec3, I12F20,
};

/// Uniform noise in ±`amplitude`, deterministic.
struct Noise(u32);

impl Noise {
    fn next(&mut self, amplitude: f32) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 17;
        self.0 ^= self.0 << 5;
        (self.0 as f32 / u32::MAX as f32 * 2.0 - 1.0) * amplitude
    }
}

/// Runs `samples` samples `period_us` apart (from a clock that starts an
/// hour before its wrap) through a fixed-point pipeline and checks every
/// output; returns the last orientation.
fn run(config: PipelineConfig, samples: u32, period_us: u32) -> Quaternion<I12F20> {
    let mut pipeline: Pipeline<I12F20> = Pipeline::new(config);
    let mut noise = Noise(0x9e37_79b9);
    let mut t_us = u32::MAX - 3_600_000_000;
    let mut last = Quaternion::IDENTITY;
    for i in 0..samples {
        t_us = t_us.wrapping_add(period_us);
        // 0.5 °/s of bias on x and y, 10 °/s about z after the calibration.
        let turning = if i as u64 * u64::from(period_us) > 6_000_000 {
            10.0
        } else {
            0.0
        };
        let gyro = Vec3::from_f32(
            0.5 + noise.next(0.1),
            -0.5 + noise.next(0.1),
            turning + noise.next(0.1),
        );
        let accel = Vec3::from_f32(noise.next(0.01), noise.next(0.01), 1.0 + noise.next(0.01));
        let out = pipeline.update(ImuSample::new(t_us, gyro, accel));
        let q = out.orientation;
        let norm = q.norm_squared().to_f32();
        assert!((norm - 1.0).abs() < 1e-3, "sample {i}: |q|² = {norm}");
        let e = out.to_f32().euler();
        for angle in [e.roll_deg, e.pitch_deg, e.yaw_deg] {
            assert!((-180.0..=180.0).contains(&angle), "sample {i}: {e:?}");
        }
        last = q;
    }
    assert_eq!(
        pipeline.clamped_gaps(),
        0,
        "a wrap of the clock was taken for a gap"
    );
    last
}

fn kalman(noise_gate: bool) -> PipelineConfig {
    PipelineConfig {
        estimator: EstimatorKind::Kalman,
        noise_gate,
        ..PipelineConfig::default()
    }
}

/// The inclination of `q`, degrees: the angle between its up axis and the vertical.
fn inclination_deg(q: Quaternion<I12F20>) -> f32 {
    q.inclination_error_deg(Quaternion::IDENTITY).to_f32()
}

#[test]
fn an_hour_at_one_kilohertz_keeps_the_kalman_filter_level() {
    let q = run(kalman(true), 3_600_000, 1000);
    assert!(inclination_deg(q) < 1.0, "{}", inclination_deg(q));
}

#[test]
fn a_day_at_ten_hertz_wraps_the_clock_and_keeps_every_output_in_range() {
    let q = run(kalman(false), 864_000, 100_000);
    assert!(inclination_deg(q) < 1.0, "{}", inclination_deg(q));
    for estimator in [
        EstimatorKind::Complementary2,
        EstimatorKind::GyroIntegration,
    ] {
        let config = PipelineConfig {
            estimator,
            ..PipelineConfig::default()
        };
        run(config, 864_000, 100_000);
    }
}
