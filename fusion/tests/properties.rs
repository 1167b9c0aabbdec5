//! Property tests: no sequence of readings panics the pipeline, in either
//! arithmetic, whatever the configuration; every output is finite and the
//! orientation a unit quaternion; live changes keep it so; and the fixed
//! point follows the `f32` twin on random motion.

use fusion::config::{DirectionSettings, EstimatorSettings, KalmanSettings, TranslationSettings};
use fusion::pipeline::Fusion;
use fusion::{
    EstimatorKind, Fixed, Float, Pipeline, PipelineConfig, PipelineOutput, Reading, SensorScale,
};
use proptest::prelude::*;

/// Any reading value, with the extremes over-represented.
fn any_lsb() -> impl Strategy<Value = i16> {
    prop_oneof![
        4 => -300i16..300,
        3 => any::<i16>(),
        1 => Just(i16::MIN),
        1 => Just(i16::MAX),
        1 => Just(0i16),
    ]
}

fn any_kind() -> impl Strategy<Value = EstimatorKind> {
    prop::sample::select(EstimatorKind::ALL.to_vec())
}

/// Any `u16` setting, its ends over-represented.
fn any_setting() -> impl Strategy<Value = u16> {
    prop_oneof![4 => any::<u16>(), 1 => Just(0u16), 1 => Just(1u16), 1 => Just(u16::MAX)]
}

fn any_u32() -> impl Strategy<Value = u32> {
    prop_oneof![4 => any::<u32>(), 1 => Just(0u32), 1 => Just(u32::MAX)]
}

/// Readings whose clock mostly advances by a few milliseconds, but
/// sometimes stalls, jumps or goes backwards.
fn any_readings() -> impl Strategy<Value = Vec<Reading>> {
    let step = prop_oneof![8 => 1u32..20_000, 1 => Just(0u32), 1 => any::<u32>()];
    let channels = prop::array::uniform6(any_lsb());
    prop::collection::vec((step, channels), 1..300).prop_map(|steps| {
        let mut t_us = 0u32;
        steps
            .into_iter()
            .map(|(dt, c)| {
                t_us = t_us.wrapping_add(dt);
                Reading {
                    t_us,
                    gyro: [c[0], c[1], c[2]],
                    accel: [c[3], c[4], c[5]],
                }
            })
            .collect()
    })
}

fn any_config() -> impl Strategy<Value = PipelineConfig> {
    (
        any_kind(),
        any::<[bool; 5]>(),
        prop::array::uniform12(any_setting()),
        prop::array::uniform3(any_u32()),
    )
        .prop_map(|(estimator, flags, s, k)| PipelineConfig {
            estimator,
            subtract_average: flags[0],
            assume_level: flags[1],
            median: flags[2],
            average: flags[3],
            noise_gate: flags[4],
            rate_hz: s[0],
            scale: SensorScale {
                gyro_lsb_per_ten_dps: s[1],
                accel_lsb_per_g: s[2],
            },
            // Short windows, so that the fusion is reached.
            calibration_ms: s[3] % 500,
            calibration_max_noise_mdps: s[4],
            gyro_gate_mdps: s[5],
            gravity_time_constant_ms: s[6],
            gravity_hold_ms: s[7],
            max_dt_us: s[8],
            estimators: EstimatorSettings {
                complementary_time_constant_ms: s[9],
                second_order_gain_milli: s[10],
                accel_limit_mdeg: s[11],
                kalman: KalmanSettings {
                    q_angle_ndeg2_per_s: k[0],
                    q_bias_ndps2_per_s: k[1],
                    r_measure_ndeg2: k[2],
                    gate_tenths_sigma: s[9] % 100,
                },
                quaternion_time_constant_ms: s[3],
                quaternion_rest_time_constant_ms: s[8],
                quaternion_rest_mdps: s[4],
                quaternion_rest_mg: s[5],
                quaternion_rest_ms: s[6],
                quaternion_bias_ms: s[7],
                quaternion_motion_bias_ms: s[9],
            },
            translation: TranslationSettings {
                rest_threshold_mm_s2: s[10],
                rest_hold_ms: s[11],
            },
            direction: DirectionSettings {
                change_delay_ms: s[4],
                motion_delay_ms: s[5],
            },
        })
}

fn assert_sound(out: &PipelineOutput) {
    let e = out.euler();
    let q = out.orientation;
    let values = [
        e.roll,
        e.pitch,
        e.yaw,
        out.velocity_mps.x,
        out.velocity_mps.y,
        out.velocity_mps.z,
        out.displacement_m.x,
        out.displacement_m.y,
        out.displacement_m.z,
    ];
    assert!(values.iter().all(|v| v.is_finite()), "{out:?}");
    // A step at the largest half-angle leaves |q|² short by |h|⁴/12, 0.3 %.
    assert!((q.norm_squared() - 1.0).abs() < 1e-2, "{q:?}");
}

fn run<N: Fusion>(config: PipelineConfig, readings: &[Reading]) {
    let mut pipeline: Pipeline<N> = Pipeline::new(config);
    for &reading in readings {
        pipeline.update(reading);
        assert_sound(&pipeline.output());
        let _ = pipeline.euler();
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn no_reading_and_no_configuration_breaks_the_pipeline(config in any_config(), readings in any_readings()) {
        run::<Fixed>(config, &readings);
        run::<Float>(config, &readings);
    }

    #[test]
    fn live_changes_keep_the_output_sound(
        readings in any_readings(),
        changes in prop::collection::vec((0usize..300, 0u8..7, any_kind()), 0..10),
    ) {
        let config = PipelineConfig { calibration_ms: 200, ..PipelineConfig::default() };
        let mut pipeline: Pipeline<Fixed> = Pipeline::new(config);
        for (i, &reading) in readings.iter().enumerate() {
            for &(at, action, kind) in &changes {
                if at == i {
                    match action {
                        0 => pipeline.set_estimator(kind),
                        1 => pipeline.set_median(i % 2 == 0),
                        2 => pipeline.set_average(i % 2 == 0),
                        3 => pipeline.set_noise_gate(i % 2 == 0),
                        4 => pipeline.reset(),
                        5 => pipeline.recalibrate(),
                        _ => pipeline.set_subtract_average(i % 2 == 0),
                    }
                }
            }
            pipeline.update(reading);
            assert_sound(&pipeline.output());
        }
    }

    #[test]
    fn fixed_point_follows_f32_on_random_motion(
        kind in any_kind(),
        gate in any::<bool>(),
        segments in prop::collection::vec(
            ((-200.0f32..200.0, -200.0f32..200.0, -200.0f32..200.0), 0.0f32..0.5, 1usize..200),
            1..8,
        ),
    ) {
        // Rest for the calibration, then segments of constant rate with an
        // accelerometer that reads gravity plus up to 0.5 g of motion.
        let config = PipelineConfig {
            estimator: kind,
            noise_gate: gate,
            calibration_ms: 500,
            ..PipelineConfig::default()
        };
        let scale = config.scale;
        let lsb_per_dps = scale.gyro_lsb_per_dps();
        let lsb_per_g = f32::from(scale.accel_lsb_per_g);
        let mut float: Pipeline<Float> = Pipeline::new(config);
        let mut fixed: Pipeline<Fixed> = Pipeline::new(config);
        let mut truth = fusion::Quaternion::IDENTITY;
        let mut t_us = 0u32;
        for (rate, shake, count) in core::iter::once(((0.0, 0.0, 0.0), 0.0, 200)).chain(segments) {
            let gyro = [rate.0, rate.1, rate.2].map(|r| (r * lsb_per_dps).round());
            for i in 0..count {
                t_us += 5000;
                // The truth turns by the rate the sensor reads.
                let half = gyro.map(|g| (g / lsb_per_dps).to_radians() * 0.0025);
                let step = fusion::Quaternion::new(1.0, half[0], half[1], half[2]).normalized();
                truth = (truth * step).normalized();
                let up = truth.conjugate().rotate([0.0, 0.0, 1.0]);
                let wobble = shake * ((i as f32) * 0.7).sin();
                let accel = [up[0] + wobble, up[1] - wobble, up[2] + 0.5 * wobble];
                let reading = Reading {
                    t_us,
                    gyro: gyro.map(|g| g as i16),
                    accel: accel.map(|a| (a * lsb_per_g).round().clamp(-32768.0, 32767.0) as i16),
                };
                float.update(reading);
                fixed.update(reading);
                let difference = float.output().orientation.angle_to_deg(fixed.output().orientation);
                prop_assert!(difference < 0.05, "{difference}° apart at {t_us} µs");
            }
        }
    }
}
