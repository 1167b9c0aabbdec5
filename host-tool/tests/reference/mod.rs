//! The public filters run beside ours: VQF from the `vqf` crate and
//! Madgwick's filter from the `ahrs` crate, as
//! [`host_tool::compare::Estimator`]s.
//!
//! One copy for `--test broad`, `examples/broad_compare.rs` and
//! `benches/estimators.rs` (the last two include it by path): the two
//! crates are dev-dependencies, so the library cannot hold it. Each filter
//! has its construction (`filter`) and its per-sample step (`step`) here,
//! so the benchmark times exactly what is scored. The inputs are `f32`,
//! both crates' arithmetic in the configurations used here (the `vqf`
//! crate is `f32` only).
#![allow(dead_code)]

use ahrs::Ahrs as _;
use fusion::Quaternion;
use host_tool::compare::{Estimator, ImuSample};
use nalgebra_vqf::{Quaternion as NaQuaternion, UnitQuaternion, Vector3};
use std::time::Duration;

/// One sample in `f32`: rate (rad/s) and specific force (m/s²).
pub type Input = ([f32; 3], [f32; 3]);

/// The samples in `f32`, ready for [`VqfCrate::step`] and
/// [`MadgwickCrate::step`].
pub fn inputs(samples: &[ImuSample]) -> Vec<Input> {
    samples
        .iter()
        .map(|s| (s.gyro_rps.map(|v| v as f32), s.accel_mps2.map(|v| v as f32)))
        .collect()
}

/// VQF 6D (Laidig and Seel, 2023) from the `vqf` crate, at its default
/// parameters (the paper's, as in the Python package the BROAD README ran).
///
/// `bias_in_step` redoes the crate's gyroscope step as the paper writes
/// it (eq. 3: the rate less the bias estimate). vqf 0.4.1 subtracts the
/// estimate for the step's angle but rotates about the raw rate's axis
/// (`Vqf::gyroscope_update`), and then misses the README's figures by up
/// to 0.9° (trial 24); with the step redone it is within 0.02° of them.
#[derive(Clone, Copy, Debug, Default)]
pub struct VqfCrate {
    /// Redo the gyroscope step with the bias subtracted.
    pub bias_in_step: bool,
}

impl VqfCrate {
    /// The crate as published.
    pub const AS_PUBLISHED: Self = Self {
        bias_in_step: false,
    };

    /// The crate with its gyroscope step redone with the bias subtracted.
    pub const BIAS_IN_STEP: Self = Self { bias_in_step: true };

    /// A fresh filter for samples `period_s` apart, default parameters.
    pub fn filter(period_s: f64) -> vqf::Vqf {
        let period = Duration::from_secs_f64(period_s);
        vqf::Vqf::new(period, period, vqf::VqfParameters::default())
    }

    /// One sample in, as [`vqf::Vqf::update`] takes it: the orientation
    /// after it, body → world.
    pub fn step(filter: &mut vqf::Vqf, (gyro_rps, accel_mps2): &Input) -> Quaternion {
        filter.update((*gyro_rps).into(), (*accel_mps2).into());
        Self::orientation(filter)
    }

    /// [`step`](Self::step) with the gyroscope step redone from the
    /// orientation before it about the rate less the bias estimate (the
    /// reference implementation's `updateGyr`), between the crate's
    /// gyroscope update (which also detects rest) and its accelerometer
    /// update; the crate's state is public.
    pub fn step_bias_in_step(
        filter: &mut vqf::Vqf,
        (gyro_rps, accel_mps2): &Input,
        period_s: f32,
    ) -> Quaternion {
        let before = filter.state.gyroscope;
        filter.gyroscope_update((*gyro_rps).into());
        let rate = Vector3::from(*gyro_rps) - filter.state.bias;
        let norm = rate.norm();
        if norm > f32::EPSILON {
            let half_angle = period_s * norm / 2.0;
            let axis = rate * (half_angle.sin() / norm);
            let step = NaQuaternion::new(half_angle.cos(), axis.x, axis.y, axis.z);
            filter.state.gyroscope = UnitQuaternion::from_quaternion(before.quaternion() * step);
        }
        filter.accelerometer_update((*accel_mps2).into());
        Self::orientation(filter)
    }

    fn orientation(filter: &vqf::Vqf) -> Quaternion {
        let q = filter.orientation();
        Quaternion::new(q.w, q.i, q.j, q.k)
    }
}

impl Estimator for VqfCrate {
    fn name(&self) -> String {
        match self.bias_in_step {
            false => "VQF 6D (vqf crate 0.4)".into(),
            true => "VQF 6D (vqf crate 0.4, its gyro step redone with the bias)".into(),
        }
    }

    fn run(&self, samples: &[ImuSample], period_s: f64) -> Vec<Quaternion> {
        let mut filter = Self::filter(period_s);
        inputs(samples)
            .iter()
            .map(|input| match self.bias_in_step {
                false => Self::step(&mut filter, input),
                true => Self::step_bias_in_step(&mut filter, input, period_s as f32),
            })
            .collect()
    }
}

/// Madgwick's gradient-descent filter, 6D, from the `ahrs` crate, from the
/// identity (the crate's start).
#[derive(Clone, Copy, Debug)]
pub struct MadgwickCrate {
    /// The gain β, rad/s.
    pub beta: f32,
}

impl MadgwickCrate {
    /// β = 0.033, the Python `ahrs` package's default for a 6-axis IMU
    /// (Madgwick's paper's): the figure the BROAD README published.
    pub const PYTHON_DEFAULT: Self = Self { beta: 0.033 };

    /// β = 0.1, the `ahrs` crate's default (`Madgwick::default`).
    pub const CRATE_DEFAULT: Self = Self { beta: 0.1 };

    /// A fresh filter for samples `period_s` apart.
    pub fn filter(&self, period_s: f64) -> ahrs::Madgwick<f32> {
        ahrs::Madgwick::new(period_s as f32, self.beta)
    }

    /// One sample in: the orientation after it, body → world. A sample
    /// with no specific force (none in the BROAD trials) integrates the
    /// rate alone.
    pub fn step(filter: &mut ahrs::Madgwick<f32>, (gyro_rps, accel_mps2): &Input) -> Quaternion {
        let gyro = (*gyro_rps).into();
        let q = match filter.update_imu(&gyro, &(*accel_mps2).into()) {
            Ok(q) => *q,
            Err(_) => *filter.update_gyro(&gyro),
        };
        Quaternion::new(q.w, q.i, q.j, q.k)
    }
}

impl Estimator for MadgwickCrate {
    fn name(&self) -> String {
        format!("Madgwick 6D (ahrs crate 0.8, β = {})", self.beta)
    }

    fn run(&self, samples: &[ImuSample], period_s: f64) -> Vec<Quaternion> {
        let mut filter = self.filter(period_s);
        inputs(samples)
            .iter()
            .map(|input| Self::step(&mut filter, input))
            .collect()
    }
}
