//! One `Pipeline::update` per estimator, bracketed by two marker
//! functions, for `scripts/profile-avr.sh` to step through in simavr under
//! avr-gdb instruction by instruction and count where the cycles go. Each
//! estimator is warmed up on synthetic readings (a slow turn with some
//! noise) before its profiled sample, so that the pipeline is fusing, not
//! calibrating. It sends nothing; it only runs.
#![no_std]
#![no_main]

use core::hint::black_box;
use firmware_avr::drivers::halt::halt;
use fusion::{EstimatorKind, Pipeline, PipelineConfig, Reading};

/// Samples before the profiled one: enough for the Kalman filter's
/// covariance, which starts from one reading here, to reach its fixed
/// point (some 1,900 samples), as it has in the benchmark's settled start.
const WARM_UP: u16 = 2_400;

/// Marks the start of a profiled update (a breakpoint for the debugger).
/// The two markers differ, or the linker would fold them into one.
#[inline(never)]
#[no_mangle]
pub extern "C" fn profile_start() {
    black_box(0u8);
}

/// Marks its end.
#[inline(never)]
#[no_mangle]
pub extern "C" fn profile_end() {
    black_box(1u8);
}

/// What this build profiles, from `IMU_FUSION_PROFILE` at build time:
/// every estimator (unset), the output (`output`) or the end of a
/// calibration (`calibration-end`). One at a time: the pipeline with every
/// mode and its constants' derivation on the chip nearly fill the 32 KB,
/// and the output's Euler angles with the rest do not fit.
const PROFILE: Option<&str> = option_env!("IMU_FUSION_PROFILE");

#[avr_device::entry]
fn main() -> ! {
    // In profile order: `profile-avr.sh` skips to the one asked for by
    // counting `profile_start` calls.
    match PROFILE {
        Some("output") => profile_output(),
        Some("calibration-end") => profile_calibration_end(),
        _ => {
            for estimator in EstimatorKind::ALL {
                profile(estimator);
            }
        }
    }
    halt()
}

/// Synthetic reading `i`: a slow turn with some noise, 5 ms apart.
fn wobbling(i: u16) -> Reading {
    let wobble = (i % 7) as i16;
    Reading {
        t_us: u32::from(i) * 5_000,
        gyro: [1_300 + wobble, -600, 200 - wobble],
        accel: [300 + 7 * wobble, -200 - 3 * wobble, 16_100],
    }
}

/// Warms a pipeline with `estimator` up and profiles one more sample.
#[inline(never)]
fn profile(estimator: EstimatorKind) {
    let config = PipelineConfig {
        estimator,
        subtract_average: false,
        ..PipelineConfig::default()
    };
    let mut pipeline: Pipeline = Pipeline::new(config);
    for i in 0..=WARM_UP {
        let reading = wobbling(i);
        let profiled = i == WARM_UP;
        if profiled {
            profile_start();
        }
        pipeline.update(black_box(reading));
        black_box(&pipeline);
        if profiled {
            profile_end();
        }
    }
}

/// Profiles the output while calibrating: the accelerometer's tilt, its
/// quaternion and its Euler angles.
#[inline(never)]
fn profile_output() {
    let mut pipeline: Pipeline = Pipeline::new(PipelineConfig::default());
    pipeline.update(Reading {
        t_us: 0,
        gyro: [1_300, -600, 200],
        accel: [300, -200, 16_100],
    });
    profile_start();
    black_box(black_box(&pipeline).orientation_and_euler());
    profile_end();
}

/// Profiles the sample that ends a calibration window (the default
/// pipeline, with a window of WARM_UP samples).
#[inline(never)]
fn profile_calibration_end() {
    let config = PipelineConfig {
        calibration_ms: WARM_UP * 5,
        ..PipelineConfig::default()
    };
    let mut pipeline: Pipeline = Pipeline::new(config);
    for i in 0..WARM_UP {
        pipeline.update(black_box(wobbling(i)));
    }
    profile_start();
    pipeline.update(black_box(wobbling(WARM_UP)));
    black_box(&pipeline);
    profile_end();
}
