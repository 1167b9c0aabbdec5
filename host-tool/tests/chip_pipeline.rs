//! The fixed-point pipeline on the ATmega328P (simavr running `firmware-avr`'s
//! `pipeline-bench` ELF) gives bit-identical results to the host: the same
//! quaternion, Euler angles, displacement, direction and calibration state,
//! sample for sample, for every estimator and smoothing stage. The ELF is the
//! release build (scripts/test.sh builds it).

mod common;

use fusion::{Pipeline, SensorScale, I12F20};
use host_tool::sim::chip_pipeline::{default_elf, host_result, ChipPipeline};
use protocol::bench::pipeline_config;
use protocol::{flags, Estimator};

/// Feeds the first `samples` rows of `fixture` (from `skip` on) to the chip
/// and to the host, and asserts every result is identical.
fn assert_identical(fixture: &str, estimator: Estimator, flag_bits: u8, samples: usize) {
    let rows = common::load(fixture).rows;
    let mut chip = ChipPipeline::new(&default_elf()).unwrap();
    chip.configure(estimator, flag_bits).unwrap();
    let mut host: Pipeline<I12F20> = Pipeline::new(pipeline_config(estimator, flag_bits));
    let mut fused = 0;
    for (i, row) in rows.iter().take(samples).enumerate() {
        let t_us = (row.t_s * 1e6).round() as u32;
        let burst = row.to_raw(SensorScale::default()).to_burst();
        let on_chip = chip.sample(t_us, &burst).unwrap();
        let expected = host_result(&mut host, t_us, &burst);
        let cycles = (on_chip.update_cycles, on_chip.euler_cycles);
        assert_eq!(
            on_chip,
            protocol::bench::ChipResult {
                update_cycles: cycles.0,
                euler_cycles: cycles.1,
                ..expected
            },
            "{fixture} {estimator:?} flags {flag_bits:#x}: sample {i} differs"
        );
        assert!(
            cycles.0 > 0 && cycles.1 > 0,
            "sample {i}: no cycles counted"
        );
        fused += usize::from(on_chip.calibrating == 0);
    }
    assert!(fused > 0, "{fixture}: every sample was still calibrating");
}

/// Long enough for the 5 s calibration at 200 Hz and a few seconds of fusion.
const SAMPLES: usize = 1600;

#[test]
fn kalman_on_chip_equals_the_host() {
    assert_identical(
        "rotations",
        Estimator::Kalman,
        flags::SUBTRACT_AVERAGE,
        SAMPLES,
    );
}

#[test]
fn complementary_filters_on_chip_equal_the_host() {
    assert_identical(
        "rotations",
        Estimator::Complementary1,
        flags::SUBTRACT_AVERAGE,
        SAMPLES,
    );
    assert_identical(
        "rotations",
        Estimator::Complementary2,
        flags::SUBTRACT_AVERAGE,
        SAMPLES,
    );
}

#[test]
fn integration_and_tilt_on_chip_equal_the_host() {
    assert_identical("random_rotation", Estimator::GyroIntegration, 0, 800);
    assert_identical(
        "pitch_past_90",
        Estimator::Accelerometer,
        flags::SUBTRACT_AVERAGE,
        SAMPLES,
    );
}

#[test]
fn smoothing_gate_and_translation_on_chip_equal_the_host() {
    let all = flags::SUBTRACT_AVERAGE | flags::MEDIAN | flags::AVERAGE | flags::NOISE_GATE;
    assert_identical("translation", Estimator::Kalman, all, 2400);
}
