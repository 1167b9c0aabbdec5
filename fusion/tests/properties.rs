//! Property tests: no input sequence panics the pipeline or makes it output a
//! non-finite number, whatever the configuration; stages agree with naive
//! reference computations.

use fusion::direction::DirectionSettings;
use fusion::estimator::EstimatorSettings;
use fusion::median::MedianFilter;
use fusion::translation::TranslationSettings;
use fusion::{
    EstimatorKind, ImuSample, Pipeline, PipelineConfig, PipelineOutput, Quaternion, Scalar, Vec3,
    I12F20,
};
use proptest::prelude::*;

/// Any f32 at all, with the awkward ones over-represented.
fn any_value() -> impl Strategy<Value = f32> {
    prop_oneof![
        4 => -5.0f32..5.0,
        2 => -3000.0f32..3000.0,
        1 => Just(f32::NAN),
        1 => Just(f32::INFINITY),
        1 => Just(f32::NEG_INFINITY),
        1 => Just(0.0f32),
        1 => any::<f32>(),
    ]
}

fn any_vec3() -> impl Strategy<Value = Vec3<f32>> {
    (any_value(), any_value(), any_value()).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

fn any_kind() -> impl Strategy<Value = EstimatorKind> {
    prop_oneof![
        Just(EstimatorKind::GyroIntegration),
        Just(EstimatorKind::Accelerometer),
        Just(EstimatorKind::Complementary1),
        Just(EstimatorKind::Complementary2),
        Just(EstimatorKind::Kalman),
    ]
}

/// Samples whose clock mostly advances by a few milliseconds, but sometimes
/// stalls, jumps or goes backwards.
fn any_samples() -> impl Strategy<Value = Vec<ImuSample<f32>>> {
    let step = prop_oneof![8 => 1u32..20_000, 1 => Just(0u32), 1 => any::<u32>()];
    prop::collection::vec((step, any_vec3(), any_vec3()), 1..300).prop_map(|steps| {
        let mut t = 0u32;
        steps
            .into_iter()
            .map(|(dt, gyro, accel)| {
                t = t.wrapping_add(dt);
                ImuSample::new(t, gyro, accel)
            })
            .collect()
    })
}

fn any_config() -> impl Strategy<Value = PipelineConfig> {
    (
        any_kind(),
        any::<[bool; 5]>(),
        prop::array::uniform8(any_value()),
        prop::array::uniform8(any_value()),
    )
        .prop_map(|(estimator, flags, a, b)| PipelineConfig {
            estimator,
            subtract_average: flags[0],
            calibrate_accel: flags[1],
            median: flags[2],
            average: flags[3],
            noise_gate: flags[4],
            calibration_s: a[0].abs().min(0.5),
            calibration_max_noise_dps: b[0],
            gyro_gate_dps: a[1],
            gravity_time_constant_s: a[2],
            gravity_hold_s: a[3],
            max_dt_s: a[4],
            estimators: EstimatorSettings {
                complementary_time_constant_s: a[5],
                second_order_gain: a[6],
                kalman_q_angle: a[7],
                kalman_q_bias: b[0],
                kalman_r_measure: b[1],
                accel_innovation_limit_deg: b[2],
                kalman_innovation_gate: b[3],
            },
            translation: TranslationSettings {
                rest_threshold_mps2: b[4],
                rest_hold_s: b[5],
            },
            direction: DirectionSettings {
                change_delay_s: b[6],
                motion_delay_s: b[7],
            },
        })
}

fn assert_finite(out: &PipelineOutput<f32>) {
    let e = out.euler();
    let q = out.orientation;
    let values = [
        e.roll_deg,
        e.pitch_deg,
        e.yaw_deg,
        q.w,
        q.x,
        q.y,
        q.z,
        out.velocity_mps.x,
        out.velocity_mps.y,
        out.velocity_mps.z,
        out.displacement_m.x,
        out.displacement_m.y,
        out.displacement_m.z,
        out.linear_accel_mps2.norm(),
    ];
    assert!(values.iter().all(|v| v.is_finite()), "{out:?}");
    assert!((q.norm_squared() - 1.0).abs() < 1e-3, "{q:?}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    #[test]
    fn the_pipeline_never_panics_and_never_outputs_nan(config in any_config(), samples in any_samples()) {
        let mut pipeline: Pipeline<f32> = Pipeline::new(config);
        for sample in samples {
            assert_finite(&pipeline.update(sample));
        }
    }

    #[test]
    fn live_changes_keep_the_output_finite(
        samples in any_samples(),
        changes in prop::collection::vec((0usize..300, 0u8..7, any_kind()), 0..10),
    ) {
        let mut pipeline: Pipeline<f32> = Pipeline::new(PipelineConfig::default());
        for (i, sample) in samples.into_iter().enumerate() {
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
            assert_finite(&pipeline.update(sample));
        }
    }

    #[test]
    fn the_median_is_the_middle_of_the_sorted_window(values in prop::collection::vec(-100.0f32..100.0, 1..40)) {
        let mut median: MedianFilter<f32, 5> = MedianFilter::new();
        for (i, &v) in values.iter().enumerate() {
            let out = median.filter(Vec3::new(v, -v, 0.0));
            let mut window: Vec<f32> = values[i.saturating_sub(4)..=i].to_vec();
            window.sort_by(f32::total_cmp);
            let n = window.len();
            let expected = if n % 2 == 1 { window[n / 2] } else { (window[n / 2 - 1] + window[n / 2]) / 2.0 };
            prop_assert_eq!(out.x, expected);
            prop_assert_eq!(out.y, -expected);
        }
    }

    #[test]
    fn rotation_vectors_give_unit_quaternions_of_the_right_angle(v in (-50.0f32..50.0, -50.0f32..50.0, -50.0f32..50.0)) {
        let angle = Vec3::new(v.0, v.1, v.2);
        let q = Quaternion::<f32>::from_rotation_vector(angle);
        prop_assert!((q.norm_squared() - 1.0).abs() < 1e-5);
        // The rotation angle is |v| modulo a full turn.
        let turns = angle.norm() / (2.0 * core::f32::consts::PI);
        let expected = (turns - turns.round()).abs() * 360.0;
        let got = Quaternion::IDENTITY.angle_to_deg(q);
        prop_assert!((got - expected).abs() < 0.05 + 1e-3 * angle.norm(), "{got} vs {expected}");
    }

    #[test]
    fn fixed_point_never_panics_and_keeps_a_unit_quaternion(samples in any_samples(), config in any_config()) {
        let mut pipeline: Pipeline<I12F20> = Pipeline::new(config);
        for sample in samples {
            let fixed = ImuSample::new(
                sample.t_us,
                sample.gyro_dps.convert(I12F20::from_f32),
                sample.accel_g.convert(I12F20::from_f32),
            );
            let out = pipeline.update(fixed);
            let norm = out.orientation.norm_squared().to_f32();
            prop_assert!((norm - 1.0).abs() < 1e-3, "{out:?}");
        }
    }

    #[test]
    fn fixed_point_follows_f32_on_random_motion(
        kind in any_kind(),
        gate in any::<bool>(),
        segments in prop::collection::vec(
            ((-300.0f32..300.0, -300.0f32..300.0, -300.0f32..300.0), 0.0f32..0.5, 1usize..200),
            1..8,
        ),
    ) {
        // Rest for the calibration, then segments of constant rate with an
        // accelerometer that reads gravity plus up to 0.5 g of motion.
        let config = PipelineConfig {
            estimator: kind,
            noise_gate: gate,
            calibration_s: 0.5,
            ..PipelineConfig::default()
        };
        let mut float: Pipeline<f32> = Pipeline::new(config);
        let mut fixed: Pipeline<I12F20> = Pipeline::new(config);
        let mut truth = Quaternion::<f32>::IDENTITY;
        let mut t_us = 0u32;
                for (rate, shake, count) in core::iter::once(((0.0, 0.0, 0.0), 0.0, 200)).chain(segments) {
            let gyro = Vec3::new(rate.0, rate.1, rate.2);
            for i in 0..count {
                t_us += 5000;
                truth = truth.rotated_in_body(gyro.scale(0.005f32.to_radians()));
                let wobble = shake * ((i as f32) * 0.7).sin();
                let accel = truth.up_in_body() + Vec3::new(wobble, -wobble, 0.5 * wobble);
                let a = float.update(ImuSample::new(t_us, gyro, accel));
                let b = fixed.update(ImuSample::new(t_us, gyro.convert(I12F20::from_f32), accel.convert(I12F20::from_f32))).to_f32();
                let difference = a.orientation.angle_to_deg(b.orientation);
                let bound = if kind == EstimatorKind::Accelerometer { 0.5 } else { 0.05 };
                prop_assert!(difference < bound, "{difference}° apart at {t_us} µs");
            }
        }
    }
}
