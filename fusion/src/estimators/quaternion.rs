//! The quaternion estimator (not in the thesis; issue 15's, after the tilt
//! correction of VQF, Laidig and Seel 2023): the accelerometer's
//! horizontal specific force in the estimated world frame, low-passed, is
//! the rate of the tilt correction.
//!
//! Per sample, with h = (a_w,y, −a_w,x)/g, the world reading's horizontal
//! part in g written as the axis of the correction that would take the
//! estimated up onto it (as [`crate::attitude`] writes the tilt error),
//!
//! - u ← u + (2Δt/τ)(h − u),
//! - c = (Δt/τ)·u, the world correction of this sample.
//!
//! For a tilt error θ (h ≈ θ) the loop is θ̈ + (2/τ)θ̇ + (2/τ²)θ = 0: a
//! second-order low-pass with poles at (−1 ± i)/τ, damping 1/√2. Linear
//! acceleration integrates to a bounded velocity, so the low-pass averages
//! it away; there is no gate and no limit (gating a reading breaks the
//! averaging: a disturbance simply decays through the filter, with no
//! separate recovery rule). The reading is divided by 1 g, not by |a|: it
//! needs no root, and a vertical acceleration does not rectify into a
//! tilt (h/|a| under a shake along a tilted axis has a mean that h/g has
//! not). The gyroscope's bias is the calibration's; τ is
//! [`EstimatorSettings::quaternion_time_constant_ms`].
//!
//! On the six BROAD trials it matches VQF (see the README): its second
//! order, not any gate, is what rejects the translations.

use crate::attitude::{whole_lsb, Attitude};
use crate::config::EstimatorSettings;
use crate::fixed::bytes::{ByteReader, ByteWriter};
use crate::fixed::gain::Gain;
use crate::fixed::product::{mul_su, saturate_i31, saturating_shl};
use crate::numeric::{Fixed, Float};
use crate::reading::SensorScale;
use core::fmt::Debug;

/// The estimator's arithmetic.
pub trait WorldLowPass: Attitude {
    /// The accelerometer's scale for [`horizontal`](Self::horizontal).
    /// Fixed: 2²⁵ over the LSB per g, rounded, at most 2¹⁶ − 1 (exact in
    /// scale for 512 LSB/g and more).
    type PerG: Copy + Debug + PartialEq;

    /// The scale of an accelerometer of `accel_lsb_per_g`.
    fn per_g(accel_lsb_per_g: u16) -> Self::PerG;
    /// h = (a_w,y, −a_w,x)/g of the world reading `world`, in the
    /// correction's type. Fixed: in 2⁻²⁵ g (the reading rounded to whole
    /// LSB), each within 31 bits.
    fn horizontal(world: &Self::World, per_g: &Self::PerG) -> Self::Correction;
    /// `value += (target − value) · gain`, both in [`horizontal`]'s unit.
    ///
    /// [`horizontal`]: Self::horizontal
    fn low_pass_toward(value: &mut Self::Correction, target: &Self::Correction, gain: Self::Gain);
    /// The correction `gain/2 · filtered` (rad) of the low-passed
    /// horizontal specific force `filtered` (g).
    fn half_gain_of(filtered: &Self::Correction, gain: Self::Gain) -> Self::Correction;
}

/// The estimator's constants.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QuaternionGains<N: WorldLowPass> {
    /// 2Δt/τ.
    gain: N::Gain,
    per_g: N::PerG,
}

impl<N: WorldLowPass> QuaternionGains<N> {
    /// The gains of `settings` at `rate_hz` for an accelerometer of `scale`
    /// (τ is at least two samples).
    pub fn new(settings: &EstimatorSettings, rate_hz: u16, scale: SensorScale) -> Self {
        // 2Δt/τ = 2000 / (τ_ms · rate)
        let samples_per_tau = u32::from(settings.quaternion_time_constant_ms) * u32::from(rate_hz);
        Self {
            gain: N::gain(2000, samples_per_tau.max(2000)),
            per_g: N::per_g(scale.accel_lsb_per_g),
        }
    }
}

impl QuaternionGains<Fixed> {
    pub(crate) fn write_to(&self, w: &mut ByteWriter) {
        self.gain.write_to(w);
        w.u16(self.per_g);
    }

    pub(crate) const fn read_from(r: &mut ByteReader) -> Self {
        Self {
            gain: Gain::read_from(r),
            per_g: r.u16(),
        }
    }
}

/// The estimator's state: u, the low-passed horizontal specific force.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct QuaternionFilter<N: WorldLowPass> {
    filtered: N::Correction,
}

impl<N: WorldLowPass> QuaternionFilter<N> {
    /// The correction for the world reading `world`. (Out of line: inside
    /// the sample's update, whose frame is already large, the AVR build
    /// spilled its every value.)
    #[inline(never)]
    pub fn update(&mut self, gains: &QuaternionGains<N>, world: &N::World) -> N::Correction {
        let horizontal = N::horizontal(world, &gains.per_g);
        N::low_pass_toward(&mut self.filtered, &horizontal, gains.gain);
        N::half_gain_of(&self.filtered, gains.gain)
    }
}

impl WorldLowPass for Fixed {
    type PerG = u16;

    fn per_g(accel_lsb_per_g: u16) -> u16 {
        let lsb = u32::from(accel_lsb_per_g.max(1));
        ((1u32 << 25) + lsb / 2)
            .div_euclid(lsb)
            .min(u32::from(u16::MAX)) as u16
    }

    fn horizontal(world: &[i32; 3], per_g: &u16) -> [i32; 2] {
        [
            saturate_i31(mul_su(whole_lsb(world[1]), *per_g)),
            saturate_i31(mul_su(whole_lsb(world[0]), *per_g).wrapping_neg()),
        ]
    }

    fn low_pass_toward(value: &mut [i32; 2], target: &[i32; 2], gain: Gain) {
        for i in 0..2 {
            // Both within 31 bits: the difference fits, and the value stays
            // between the two.
            value[i] += gain.of(target[i] - value[i]);
        }
    }

    fn half_gain_of(filtered: &[i32; 2], gain: Gain) -> [i32; 2] {
        // gain · u in 2⁻²⁵ is gain/2 · u in 2⁻²⁶, 2⁻³⁰ rad after four bits.
        filtered.map(|u| saturating_shl::<4>(gain.of(u)))
    }
}

impl WorldLowPass for Float {
    type PerG = f32;

    fn per_g(accel_lsb_per_g: u16) -> f32 {
        1.0 / f32::from(accel_lsb_per_g.max(1))
    }

    fn horizontal(world: &[f32; 3], per_g: &f32) -> [f32; 2] {
        [world[1] * per_g, -world[0] * per_g]
    }

    fn low_pass_toward(value: &mut [f32; 2], target: &[f32; 2], gain: f32) {
        for i in 0..2 {
            value[i] += (target[i] - value[i]) * gain;
        }
    }

    fn half_gain_of(filtered: &[f32; 2], gain: f32) -> [f32; 2] {
        filtered.map(|u| 0.5 * gain * u)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::PipelineConfig;

    #[test]
    fn the_scale_is_two_to_the_25_over_the_sensitivity() {
        assert_eq!(Fixed::per_g(16384), 2048);
        assert_eq!(Fixed::per_g(2048), 16384);
        assert_eq!(Fixed::per_g(1), u16::MAX);
        assert_eq!(Fixed::per_g(0), u16::MAX);
    }

    /// A tilt error decays in both arithmetics as the second-order
    /// low-pass says: θ₀e^(−t/τ)(cos t/τ + sin t/τ), so after τ the error is
    /// 0.51 of where it started, and at πτ it overshoots by e^−π ≈ 4 %.
    #[test]
    fn a_tilt_error_decays_as_a_second_order_low_pass() {
        let config = PipelineConfig {
            rate_hz: 100,
            ..PipelineConfig::default()
        };
        let settings = &config.estimators;
        let fixed_gains = QuaternionGains::<Fixed>::new(settings, 100, config.scale);
        let float_gains = QuaternionGains::<Float>::new(settings, 100, config.scale);
        let g = f32::from(config.scale.accel_lsb_per_g);
        let (mut fixed, mut float) = (
            QuaternionFilter::<Fixed>::default(),
            QuaternionFilter::<Float>::default(),
        );
        // The estimate is off by θ about x: the reading shows −sin θ·g on
        // y in the world; each correction takes its share off θ.
        let (mut theta_fixed, mut theta_float) = (0.01f32, 0.01f32);
        let tau_samples = 300;
        let (mut at_tau, mut lowest) = ([0.0f32; 2], [0.0f32; 2]);
        for sample in 1..=4 * tau_samples {
            let world_fixed = [
                0,
                (-theta_fixed * g * 16384.0).round() as i32,
                (g * 16384.0) as i32,
            ];
            let c = fixed.update(&fixed_gains, &world_fixed);
            theta_fixed += c[0] as f32 / (1u32 << 30) as f32;
            let c = float.update(&float_gains, &[0.0, -theta_float * g, g]);
            theta_float += c[0];
            if sample == tau_samples {
                at_tau = [theta_fixed, theta_float];
            }
            lowest = [lowest[0].min(theta_fixed), lowest[1].min(theta_float)];
        }
        for (at, low) in at_tau.iter().zip(lowest) {
            let expected = 0.01 * (-1.0f32).exp() * (1.0f32.cos() + 1.0f32.sin());
            assert!(
                (at - expected).abs() < 2e-4,
                "after τ: {at}, expected {expected}"
            );
            let overshoot = -0.01 * (-core::f32::consts::PI).exp();
            assert!(
                (low - overshoot).abs() < 1e-4,
                "overshoot {low}, expected {overshoot}"
            );
        }
    }
}
