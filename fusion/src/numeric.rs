//! The two arithmetics every algorithm runs in, and the words the
//! algorithms are written in.
//!
//! Each algorithm of the crate is written once, generic over [`Numeric`]:
//! a vocabulary of typed quantities (a tilt error, a small rotation, a
//! body rate, a gain, …) and the few operations on them that the
//! algorithms need. Two types speak it:
//!
//! - [`Fixed`], integers shaped by the ATmega328P's 8-bit core: readings
//!   stay in LSB, unit vectors and rotation matrices are 16-bit, each
//!   product is sized to its factors (16 × 16 → 32 bits wherever one
//!   factor is a reading, a gain or a unit vector; see [`crate::fixed`]),
//!   constants are derived once from the configuration, gains are applied
//!   with a product and byte moves, and small per-sample steps keep their
//!   rounding error for the next sample so that nothing is lost however
//!   slow the motion. Its results are the same bits on the chip and on any
//!   host.
//! - [`Float`], `f32` following the same equations: the reference the
//!   fixed point is checked against, and the arithmetic for
//!   microcontrollers with an FPU.
//!
//! The operations on orientations live in [`crate::attitude`], those of
//! translation in [`crate::translation`], the Kalman filter's covariance
//! in [`crate::estimators::kalman`]: each trait beside the algorithm that
//! uses it, with both implementations side by side. Every operation that
//! changes a quantity takes it by `&mut`: on the AVR a quantity returned
//! by value is copied with a `memcpy` call.

use crate::fixed::gain::{Factor, Gain};
use crate::fixed::product::saturate_i31;
use crate::reading::SensorScale;
use core::fmt::Debug;

/// Fixed point for the 8-bit core (see the module docs).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Fixed;

/// `f32` arithmetic (see the module docs).
///
/// Every method its arithmetic's impls define is `#[inline(always)]` (one
/// rule for all of them, though only the per-sample ones matter): each of
/// those is a few flops, called from the generic pipeline in whichever
/// crate instantiates it, and inlined there it keeps its values in
/// registers. Called, they stored their values and read them back wider,
/// and the host stalled on each such load (store forwarding). With the
/// pipeline's own stages inlined on the host too (out of line on the chip
/// only), this halved the f32 pipeline's time (the README's host figures).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Float;

/// The quantities of the pipeline and the operations between them that do
/// not concern one algorithm only.
pub trait Numeric: Copy + Debug + Default + PartialEq + 'static {
    /// A constant factor between 0 and 1 (a filter's share of a sample),
    /// derived when the configuration changes.
    type Gain: Copy + Debug + PartialEq;
    /// A constant factor of any size (from radians to 2⁻⁸ LSB, say).
    type Factor: Copy + Debug + PartialEq;
    /// A tilt error as the accelerometer measures it: the rotation about
    /// the world's horizontal x and y axes that would bring the estimated
    /// up onto the measured one, as `sin(angle) · axis` (radians for small
    /// angles). Fixed: `[i16; 2]` in 2⁻¹⁴.
    type Tilt: Copy + Debug + Default + PartialEq;
    /// A small rotation about the world's horizontal axes, radians: a
    /// correction applied to the orientation, an averaged disagreement.
    /// Fixed: `[i32; 2]` in 2⁻³⁰, kept within ±1 rad. (It also carries a
    /// change of the learned bias about those axes, in LSB: see
    /// [`rate_gain`](Self::rate_gain).)
    type Correction: Copy + Debug + Default + PartialEq;
    /// An angular rate in body axes, gyroscope LSB: a learned bias.
    /// Fixed: `[i32; 3]` in 2⁻¹⁶ LSB, fine enough for the small steps a
    /// filter learns it by, kept within ±2³⁰ (half a reading's range).
    type Rate: Copy + Debug + Default + PartialEq;

    /// The gain `numerator / denominator` (at most one).
    fn gain(numerator: u32, denominator: u32) -> Self::Gain;
    /// The gain 2⁻ᵏ.
    fn half_power(k: u8) -> Self::Gain;
    /// The factor `numerator / denominator`.
    fn factor(numerator: u32, denominator: u32) -> Self::Factor;
    /// `a · b`.
    fn factor_times(a: Self::Factor, b: Self::Factor) -> Self::Factor;
    /// The gyroscope's LSB per rad/s at `scale`: LSB per 10 °/s · 18/π,
    /// with π ≈ 355/113.
    fn lsb_per_rad_s(scale: SensorScale) -> Self::Factor {
        Self::factor(u32::from(scale.gyro_lsb_per_ten_dps) * 18 * 113, 355)
    }
    /// The gain that turns a tilt error into a change of the learned bias
    /// of `factor` LSB per radian, as [`correction_of`](Self::correction_of)
    /// applies a gain and [`learn`](crate::attitude::Attitude::learn)
    /// takes the change, at most 4,096 LSB per radian (31 °/s a sample at
    /// ±250 °/s). Fixed: `factor`/2¹², a gain of at most one, the product
    /// read in 2⁻¹⁸ LSB where a correction's is in 2⁻³⁰ rad.
    fn rate_gain(factor: Self::Factor) -> Self::Gain;
    /// The correction `tilt · gain`.
    fn correction_of(tilt: &Self::Tilt, gain: Self::Gain) -> Self::Correction;
    /// `value += change`.
    fn add_correction(value: &mut Self::Correction, change: &Self::Correction);
    /// Whether `value` is no rotation at all.
    fn is_zero(value: &Self::Correction) -> bool;
    /// `value += (target − value) · gain`: one step of a low-pass toward a
    /// tilt.
    fn correction_toward(value: &mut Self::Correction, target: &Self::Tilt, gain: Self::Gain);
    /// `value −= value · gain`: one step of a decay to zero.
    fn decay(value: &mut Self::Correction, gain: Self::Gain);
}

/// `value + change`, each limited to 31 bits ([`saturate_i31`]): a
/// fixed-point correction within ±1 rad in 2⁻³⁰, a rate within ±16 384 LSB
/// in 2⁻¹⁶.
pub(crate) fn add_saturating_i31(value: &mut i32, change: i32) {
    debug_assert_eq!(saturate_i31(*value), *value, "kept within 31 bits");
    *value = saturate_i31(value.wrapping_add(saturate_i31(change)));
}

impl Numeric for Fixed {
    type Gain = Gain;
    type Factor = Factor;
    type Tilt = [i16; 2];
    type Correction = [i32; 2];
    type Rate = [i32; 3];

    fn gain(numerator: u32, denominator: u32) -> Gain {
        Gain::ratio(numerator, denominator)
    }
    fn half_power(k: u8) -> Gain {
        Gain::half_power(k)
    }
    fn factor(numerator: u32, denominator: u32) -> Factor {
        Factor::ratio(numerator, denominator)
    }
    fn factor_times(a: Factor, b: Factor) -> Factor {
        a.times(b)
    }
    fn rate_gain(factor: Factor) -> Gain {
        Gain::of_factor(Factor {
            shift: factor.shift + 12,
            ..factor
        })
    }
    fn correction_of(tilt: &[i16; 2], gain: Gain) -> [i32; 2] {
        [gain.of_tilt(tilt[0]), gain.of_tilt(tilt[1])]
    }
    fn add_correction(value: &mut [i32; 2], change: &[i32; 2]) {
        for (value, &change) in value.iter_mut().zip(change) {
            add_saturating_i31(value, change);
        }
    }
    fn is_zero(value: &[i32; 2]) -> bool {
        value[0] == 0 && value[1] == 0
    }
    fn correction_toward(value: &mut [i32; 2], target: &[i16; 2], gain: Gain) {
        for i in 0..2 {
            // Both within ±2³⁰ (a sine, below one): the difference fits,
            // and a step of it too.
            let target = i32::from(target[i]).clamp(-(1 << 14) + 1, (1 << 14) - 1) << 16;
            value[i] += gain.of(target - value[i]);
        }
    }
    fn decay(value: &mut [i32; 2], gain: Gain) {
        for c in value {
            *c -= gain.of(*c);
        }
    }
}

// Every method inlined, as `Float`'s docs say why.
impl Numeric for Float {
    type Gain = f32;
    type Factor = f32;
    type Tilt = [f32; 2];
    type Correction = [f32; 2];
    type Rate = [f32; 3];

    #[inline(always)]
    fn gain(numerator: u32, denominator: u32) -> f32 {
        Self::factor(numerator, denominator).min(1.0)
    }
    #[inline(always)]
    fn half_power(k: u8) -> f32 {
        if k < 127 {
            // 2⁻ᵏ exactly, in the exponent alone (no libm call a sample).
            f32::from_bits(u32::from(127 - k) << 23)
        } else {
            libm::exp2f(-f32::from(k))
        }
    }
    #[inline(always)]
    fn factor(numerator: u32, denominator: u32) -> f32 {
        if denominator == 0 {
            0.0
        } else {
            numerator as f32 / denominator as f32
        }
    }
    #[inline(always)]
    fn factor_times(a: f32, b: f32) -> f32 {
        a * b
    }
    #[inline(always)]
    fn rate_gain(factor: f32) -> f32 {
        factor.min(4096.0)
    }
    #[inline(always)]
    fn correction_of(tilt: &[f32; 2], gain: f32) -> [f32; 2] {
        [tilt[0] * gain, tilt[1] * gain]
    }
    #[inline(always)]
    fn add_correction(value: &mut [f32; 2], change: &[f32; 2]) {
        for i in 0..2 {
            value[i] = (value[i] + change[i]).clamp(-1.0, 1.0);
        }
    }
    #[inline(always)]
    fn is_zero(value: &[f32; 2]) -> bool {
        value[0] == 0.0 && value[1] == 0.0
    }
    #[inline(always)]
    fn correction_toward(value: &mut [f32; 2], target: &[f32; 2], gain: f32) {
        for i in 0..2 {
            value[i] += (target[i] - value[i]) * gain;
        }
    }
    #[inline(always)]
    fn decay(value: &mut [f32; 2], gain: f32) {
        for c in value {
            *c -= *c * gain;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_f32_half_power_is_libm_s_two_to_the_minus_k_bit_for_bit() {
        for k in 0..=u8::MAX {
            let expected = libm::exp2f(-f32::from(k));
            assert_eq!(
                <Float as Numeric>::half_power(k).to_bits(),
                expected.to_bits(),
                "k = {k}"
            );
        }
    }
}
