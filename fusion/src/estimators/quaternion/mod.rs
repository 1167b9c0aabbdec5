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

#[cfg(not(target_arch = "avr"))]
use crate::attitude::whole_lsb;
use crate::attitude::Attitude;
use crate::config::EstimatorSettings;
use crate::fixed::bytes::{ByteReader, ByteWriter};
use crate::fixed::gain::Gain;
#[cfg(not(target_arch = "avr"))]
use crate::fixed::product::{mul_su, saturate_i31, saturating_shl};
use crate::numeric::{Fixed, Float};
use crate::reading::SensorScale;
use core::fmt::Debug;

/// The estimator's arithmetic.
pub trait WorldLowPass: Attitude {
    /// The accelerometer's scale for [`filter`](Self::filter). Fixed: 2²⁵
    /// over the LSB per g, rounded, at most 2¹⁶ − 1 (exact in scale for
    /// 512 LSB/g and more).
    type PerG: Copy + Debug + PartialEq;

    /// The scale of an accelerometer of `accel_lsb_per_g`.
    fn per_g(accel_lsb_per_g: u16) -> Self::PerG;
    /// One sample: h = (a_w,y, −a_w,x)/g of the world reading `world`,
    /// `filtered += (h − filtered) · gain`, and the correction `gain/2 ·
    /// filtered` (rad). Fixed: h and the filtered value in 2⁻²⁵ g (the
    /// reading rounded to whole LSB), h within 31 bits; the correction
    /// saturated.
    fn filter(
        filtered: &mut Self::Correction,
        world: &Self::World,
        per_g: &Self::PerG,
        gain: Self::Gain,
    ) -> Self::Correction;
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
    /// The correction for the world reading `world`.
    pub fn update(&mut self, gains: &QuaternionGains<N>, world: &N::World) -> N::Correction {
        N::filter(&mut self.filtered, world, &gains.per_g, gains.gain)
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

    #[inline(never)]
    fn filter(filtered: &mut [i32; 2], world: &[i32; 3], per_g: &u16, gain: Gain) -> [i32; 2] {
        #[cfg(target_arch = "avr")]
        #[allow(unsafe_code)]
        {
            let mut correction = core::mem::MaybeUninit::<[i32; 2]>::uninit();
            avr::filter(
                filtered,
                world,
                *per_g,
                gain.mantissa,
                gain.bytes,
                correction.as_mut_ptr(),
            );
            // SAFETY: the kernel writes all of it.
            unsafe { correction.assume_init() }
        }
        #[cfg(not(target_arch = "avr"))]
        {
            let horizontal = [
                saturate_i31(mul_su(whole_lsb(world[1]), *per_g)),
                saturate_i31(mul_su(whole_lsb(world[0]), *per_g).wrapping_neg()),
            ];
            core::array::from_fn(|i| {
                // Both within 31 bits: the difference fits, and the value
                // stays between the two.
                filtered[i] += gain.of(horizontal[i] - filtered[i]);
                // gain · u in 2⁻²⁵ is gain/2 · u in 2⁻²⁶, 2⁻³⁰ rad after four
                // bits.
                saturating_shl::<4>(gain.of(filtered[i]))
            })
        }
    }
}

impl WorldLowPass for Float {
    type PerG = f32;

    fn per_g(accel_lsb_per_g: u16) -> f32 {
        1.0 / f32::from(accel_lsb_per_g.max(1))
    }

    fn filter(filtered: &mut [f32; 2], world: &[f32; 3], per_g: &f32, gain: f32) -> [f32; 2] {
        let horizontal = [world[1] * per_g, -world[0] * per_g];
        core::array::from_fn(|i| {
            filtered[i] += (horizontal[i] - filtered[i]) * gain;
            0.5 * gain * filtered[i]
        })
    }
}

#[cfg(target_arch = "avr")]
mod avr;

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
