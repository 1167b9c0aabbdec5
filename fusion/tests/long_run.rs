//! Long runs in fixed point: an hour at 1 kHz and half a day at 20 Hz (its
//! clock wrapping around u32 microseconds 10 times) of a level device turning
//! about the vertical, with gyro bias and noise. Arithmetic is
//! overflow-checked in tests, so any integer overflow of time or state would
//! panic; saturation, where it is designed in, must leave every output in
//! range, and the Kalman filter must still hold the device level.

use fusion::{EstimatorKind, Pipeline, PipelineConfig, Quaternion, Reading, SensorScale};

/// Uniform noise in ±`amplitude` LSB, deterministic.
struct Noise(u32);

impl Noise {
    fn next(&mut self, amplitude: i16) -> i16 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 17;
        self.0 ^= self.0 << 5;
        let span = 2 * i32::from(amplitude) + 1;
        ((self.0 % span as u32) as i32 - i32::from(amplitude)) as i16
    }
}

/// Runs `samples` readings `period_us` apart (from a clock that starts an
/// hour before its wrap) through a fixed-point pipeline and checks every
/// output; returns the last orientation.
fn run(config: PipelineConfig, samples: u32, period_us: u32) -> Quaternion {
    let mut pipeline: Pipeline = Pipeline::new(config);
    let mut noise = Noise(0x9e37_79b9);
    let mut t_us = u32::MAX - 3_600_000_000;
    let one_g = config.scale.accel_lsb_per_g as i16;
    // 0.5 °/s of bias on x and y, 10 °/s about z after the calibration.
    let dps = |d: f32| (d * config.scale.gyro_lsb_per_dps()).round() as i16;
    let mut last = Quaternion::IDENTITY;
    for i in 0..samples {
        t_us = t_us.wrapping_add(period_us);
        let turning = if u64::from(i) * u64::from(period_us) > 6_000_000 {
            dps(10.0)
        } else {
            0
        };
        let reading = Reading {
            t_us,
            gyro: [
                dps(0.5) + noise.next(13),
                dps(-0.5) + noise.next(13),
                turning + noise.next(13),
            ],
            accel: [noise.next(80), noise.next(80), one_g + noise.next(80)],
        };
        pipeline.update(reading);
        let out = pipeline.output();
        let q = out.orientation;
        assert!((q.norm_squared() - 1.0).abs() < 1e-3, "sample {i}: {q:?}");
        let e = out.euler();
        for angle in [e.roll, e.pitch, e.yaw] {
            assert!((-180.0..=180.0).contains(&angle), "sample {i}: {e:?}");
        }
        let fixed = pipeline.euler();
        for angle in [fixed.roll, fixed.pitch, fixed.yaw] {
            assert!(
                (-180_000..=180_000).contains(&angle),
                "sample {i}: {fixed:?}"
            );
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

fn kalman(noise_gate: bool, rate_hz: u16) -> PipelineConfig {
    PipelineConfig {
        estimator: EstimatorKind::Kalman,
        noise_gate,
        rate_hz,
        scale: SensorScale::default(),
        ..PipelineConfig::default()
    }
}

/// The inclination of `q`, degrees: the angle between its up axis and the vertical.
fn inclination_deg(q: Quaternion) -> f32 {
    q.inclination_error_deg(Quaternion::IDENTITY)
}

#[test]
fn an_hour_at_one_kilohertz_keeps_the_kalman_filter_level() {
    let q = run(kalman(true, 1000), 3_600_000, 1000);
    assert!(inclination_deg(q) < 1.0, "{}", inclination_deg(q));
}

#[test]
fn half_a_day_at_twenty_hertz_wraps_the_clock_and_keeps_every_output_in_range() {
    let q = run(kalman(false, 20), 864_000, 50_000);
    assert!(inclination_deg(q) < 1.0, "{}", inclination_deg(q));
    for estimator in [
        EstimatorKind::Complementary2,
        EstimatorKind::GyroIntegration,
    ] {
        let config = PipelineConfig {
            estimator,
            rate_hz: 20,
            ..PipelineConfig::default()
        };
        run(config, 864_000, 50_000);
    }
}
