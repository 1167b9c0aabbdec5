//! The fixed-point pipeline on the ATmega328P (simavr running `firmware-avr`'s
//! `pipeline-bench` ELF) gives bit-identical results to the host: the same
//! quaternion, Euler angles, displacement, direction and calibration state,
//! sample for sample, for every estimator, mode, smoothing stage and the
//! noise gate. And they are the right results: the f32 pipeline on the same
//! readings agrees within the bounds of `--test equivalence` (an
//! accelerometer read at the wrong scale, say, shows in the displacement).
//! The ELF is the release build (scripts/test.sh builds it).

mod common;

use fusion::{EstimatorKind, Fixed, Float, Pipeline, Quaternion, Vec3};
use host_tool::sim::chip_pipeline::{default_elf, host_result, ChipPipeline};
use mpu6050::RawSample;
use protocol::bench::pipeline_config;
use protocol::flags;

/// Orientation bound against f32, degrees (as `--test equivalence`).
const ANGLE_BOUND_DEG: f32 = 0.05;
/// Displacement bound against f32 with the noise gate: 1 mm plus this share
/// of the largest f32 displacement (as `--test equivalence`).
const DISPLACEMENT_BOUND_PER_M: f32 = 0.02;

/// Feeds the first `samples` rows of `fixture` to the chip and to the host,
/// and asserts every result is identical, and close to f32's.
fn assert_identical(fixture: &str, estimator: EstimatorKind, flag_bits: u8, samples: usize) {
    let fixture_data = common::load(fixture);
    let rate_hz = fixture_data.rate_hz();
    let scale = fixture_data.sensor_scale();
    let mut chip = ChipPipeline::new(&default_elf()).unwrap();
    chip.configure(estimator, flag_bits, rate_hz).unwrap();
    let config = pipeline_config(estimator, flag_bits, rate_hz);
    assert_eq!(
        config.scale, scale,
        "the benchmark reads at the default ranges"
    );
    let mut host: Pipeline<Fixed> = Pipeline::new(config);
    let mut reference: Pipeline<Float> = Pipeline::new(config);
    let (mut worst_angle_deg, mut worst_displacement_m, mut largest_m) = (0.0f32, 0.0f32, 0.0f32);
    let mut fused = 0;
    for (i, row) in fixture_data.rows.iter().take(samples).enumerate() {
        let t_us = row.t_us();
        let burst = row.to_raw(scale).to_burst();
        let on_chip = chip.sample(t_us, &burst).unwrap();
        let expected = host_result(&mut host, t_us, &burst);
        assert_eq!(
            on_chip.untimed(),
            expected,
            "{fixture} {estimator:?} flags {flag_bits:#x}: sample {i} differs"
        );
        assert!(
            on_chip.update_cycles > 0 && on_chip.output_cycles > 0,
            "sample {i}: no cycles counted"
        );
        fused += usize::from(on_chip.calibrating == 0);

        reference.update(RawSample::from_burst(&burst).reading(t_us));
        let f32_out = reference.output();
        let [w, x, y, z] = on_chip.quaternion.map(|c| c as f32 / (1u32 << 30) as f32);
        let chip_q = Quaternion::new(w, x, y, z);
        let angle = if estimator == EstimatorKind::Accelerometer {
            chip_q.inclination_error_deg(f32_out.orientation)
        } else {
            chip_q.angle_to_deg(f32_out.orientation)
        };
        worst_angle_deg = worst_angle_deg.max(angle);
        let chip_m = Vec3::from_array(host.output().displacement_m.to_array());
        worst_displacement_m = worst_displacement_m.max((chip_m - f32_out.displacement_m).norm());
        largest_m = largest_m.max(f32_out.displacement_m.norm());
    }
    assert!(fused > 0, "{fixture}: every sample was still calibrating");
    assert!(
        worst_angle_deg <= ANGLE_BOUND_DEG,
        "{fixture} {estimator:?}: {worst_angle_deg}° from f32"
    );
    if flag_bits & flags::NOISE_GATE != 0 && flag_bits & flags::SUBTRACT_AVERAGE != 0 {
        let bound = 1e-3 + DISPLACEMENT_BOUND_PER_M * largest_m;
        assert!(
            worst_displacement_m <= bound,
            "{fixture} {estimator:?}: {worst_displacement_m} m from f32 (bound {bound} m)"
        );
    }
}

/// Long enough for the 5 s calibration at 200 Hz and a few seconds of fusion.
const SAMPLES: usize = 1600;

#[test]
fn kalman_on_chip_equals_the_host() {
    assert_identical(
        "rotations",
        EstimatorKind::Kalman,
        flags::SUBTRACT_AVERAGE,
        SAMPLES,
    );
    // From one reading: the covariance's prediction and update run every
    // sample until it reaches its fixed point (some 1,900 samples).
    assert_identical("rotations", EstimatorKind::Kalman, 0, 2_500);
}

#[test]
fn complementary_filters_on_chip_equal_the_host() {
    assert_identical(
        "rotations",
        EstimatorKind::Complementary1,
        flags::SUBTRACT_AVERAGE,
        SAMPLES,
    );
    assert_identical(
        "rotations",
        EstimatorKind::Complementary2,
        flags::SUBTRACT_AVERAGE,
        SAMPLES,
    );
}

#[test]
fn the_quaternion_estimator_on_chip_equals_the_host() {
    assert_identical(
        "rotations",
        EstimatorKind::Quaternion,
        flags::SUBTRACT_AVERAGE,
        SAMPLES,
    );
    let all = flags::SUBTRACT_AVERAGE | flags::MEDIAN | flags::AVERAGE | flags::NOISE_GATE;
    assert_identical("translation", EstimatorKind::Quaternion, all, 2400);
    // At rest past the calibration (5 s) and the rest time (3 s): the bias
    // is learned from the still gyroscope for the last 4 s.
    assert_identical(
        "stationary",
        EstimatorKind::Quaternion,
        flags::SUBTRACT_AVERAGE,
        2400,
    );
}

#[test]
fn integration_and_tilt_on_chip_equal_the_host() {
    // Raw data (no calibration), average subtraction, and the accelerometer.
    assert_identical("random_rotation", EstimatorKind::GyroIntegration, 0, 800);
    assert_identical(
        "rotations",
        EstimatorKind::GyroIntegration,
        flags::SUBTRACT_AVERAGE,
        SAMPLES,
    );
    assert_identical(
        "pitch_past_90",
        EstimatorKind::Accelerometer,
        flags::SUBTRACT_AVERAGE,
        SAMPLES,
    );
}

#[test]
fn smoothing_gate_and_translation_on_chip_equal_the_host() {
    let all = flags::SUBTRACT_AVERAGE | flags::MEDIAN | flags::AVERAGE | flags::NOISE_GATE;
    assert_identical("translation", EstimatorKind::Kalman, all, 2400);
    assert_identical(
        "translation",
        EstimatorKind::Complementary1,
        all | flags::LEVEL,
        2400,
    );
}

#[test]
fn each_smoothing_stage_alone_on_chip_equals_the_host() {
    for flag in [flags::MEDIAN, flags::AVERAGE, flags::NOISE_GATE] {
        assert_identical(
            "vibration",
            EstimatorKind::Complementary2,
            flags::SUBTRACT_AVERAGE | flag,
            1300,
        );
    }
}
