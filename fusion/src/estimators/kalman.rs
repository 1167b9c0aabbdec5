//! The angle + gyro-bias Kalman filter (thesis 2.3.1, equations 2.4–2.12),
//! derived on the tilt error of the quaternion.
//!
//! Error state. The orientation q is propagated by the bias-corrected
//! gyroscope (see [`crate::attitude`]); the filter estimates what that
//! propagation got wrong: the tilt error θ, the small rotation about the
//! world's horizontal axes with true = exp(θ) ⊗ q, and β, the residual
//! gyro bias seen in those axes. Per world axis (x and y alike), with time
//! counted in samples of the configured rate:
//!
//! - prediction (2.6–2.7): θ ← θ − β (zero here: θ is reset to zero each
//!   sample after it is applied), P ← F P Fᵀ + Q with F = [[1, −1], [0, 1]],
//!   Q = diag(Q_angle·Δt, Q_bias·Δt³);
//! - measurement (2.8): the accelerometer's tilt error y = (a_w,y, −a_w,x)/|a|,
//!   with H = [1, 0] and noise R;
//! - update (2.9–2.12): S = P₀₀ + R, K = P Hᵀ / S, θ ← K₀·y (applied to q
//!   as a world rotation), β ← K₁·y (added to the learned bias in body
//!   axes, Rᵀβ), P ← (I − KH) P.
//!
//! The two horizontal axes have the same noise, the same time step and the
//! same measurements' statistics, so they share one covariance (three
//! numbers), which a rotation about the vertical leaves unchanged. The
//! filter keeps P/R rather than P, so that S/R = 1 + P₀₀/R and the gain
//! K₀ = P₀₀/S depend on ratios only; in fixed point the bias is counted in
//! radians per 2^m samples, m chosen once so that the bias's variance and
//! the angle's are of one size and both fit 32 bits (F's −1 becomes a
//! shift by m).
//!
//! P depends on no measurement, only on the noise and on how many samples
//! had one, so it settles to a steady state. A start from a settled
//! orientation (after a calibration, or from another estimator) begins
//! there, computed with the other constants. In fixed point that state is
//! an exact fixed point of the prediction and update for the default noise
//! (not for every noise: the rounding may keep P on a cycle of states, and
//! both steps then run every sample): neither runs again, their gains are
//! kept, until a sample without a measurement moves P. A start from one
//! reading reaches it too (in 1,900 samples, ten seconds, at 200 Hz).
//!
//! Noise that means something physical ([`KalmanSettings`]): Q_angle is the
//! square of the angle's random walk (°/√s), Q_bias that of its
//! bias's random walk (°/s/√s), R the variance of one accelerometer tilt
//! reading (°²). [`KalmanSettings::MPU6050`], the default, says what each
//! is for this sensor; [`KalmanSettings::THESIS`] keeps the thesis's values.
//!
//! Innovation gate (not in the thesis): a tilt error beyond g standard
//! deviations (|y|² > g²·S, σ² = S) is an accelerometer measuring motion
//! rather than gravity. It is clipped to gσ, so that its pull on the angle
//! is bounded by the gain times gσ (a real error, after a gyro that
//! saturated, is still corrected, at a bounded rate), and it teaches the
//! bias β² less again, β = gσ/|y| < 1. The covariance is updated as for
//! any measurement: were the clipped one taken as a noisier measurement
//! instead (R/β, a Huber filter), a long run of them would let P, and with
//! it the gain, grow until motion dragged the estimate (with the thesis's
//! noise and a 2σ gate, 8.7° of inclination RMSE on BROAD's fast
//! translation trial, where clipping has 1.1°). Everything is continuous at the gate, so that a tiny
//! difference in an innovation, the rounding of another arithmetic, never
//! sends the filter down another path.

use crate::attitude::{Attitude, Innovation};
use crate::config::{KalmanSettings, PipelineConfig};
use crate::fixed::bytes::{ByteReader, ByteWriter};
use crate::fixed::gain::Factor;
use crate::fixed::product::{
    mul, mul_hi, mul_hi_signed, mul_su, round_shift, saturate_i16, saturating_shl, shift_by,
    shr_round, shr_u32, umul,
};
use crate::fixed::root::root_of_ratio;
use crate::numeric::{Fixed, Float, Numeric};
use core::fmt::Debug;

/// The filter's arithmetic: its covariance, its noise and the update.
pub trait Covariance: Attitude {
    /// P/R and what the update needs of it.
    type Covariance: Copy + Debug + PartialEq;
    /// The noise model, per sample.
    type Noise: Copy + Debug + PartialEq;
    /// What a measurement is weighed with: the gains K and the gate's
    /// threshold.
    type KalmanGain: Copy + Debug + PartialEq;

    /// The noise of `settings` for `config`'s rate and gyroscope.
    fn noise(settings: &KalmanSettings, config: &PipelineConfig) -> Self::Noise;
    /// The covariance at the start: the angle as uncertain as one reading
    /// (P₀₀ = R) and the bias known when the angle comes from one reading;
    /// P's steady state when it is `settled` (the mean over a calibration
    /// window, or an estimate so far), where P would be after some seconds
    /// from a known angle and bias, so that the gains are from the first
    /// sample what they stay.
    fn initial(noise: &Self::Noise, settled: bool) -> Self::Covariance;
    /// The prediction (2.6–2.7) alone, for a sample without a measurement.
    fn predict(p: &mut Self::Covariance, noise: &Self::Noise);
    /// The prediction and the covariance's update (2.9, 2.12), neither of
    /// which depends on the measurement: the gains for this sample's.
    fn kalman_gain(p: &mut Self::Covariance, noise: &Self::Noise) -> Self::KalmanGain;
    /// The update (2.10–2.11) by the tilt error `y`, gated: the angle's
    /// correction, and the bias's in world axes, as a change of the
    /// learned bias in LSB ([`Attitude::learn`]).
    fn correct(gain: &Self::KalmanGain, y: Self::Tilt) -> (Self::Correction, Self::Correction);
}

/// The Kalman filter's state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Kalman<N: Covariance> {
    covariance: N::Covariance,
}

impl<N: Covariance> Kalman<N> {
    /// A filter starting from an orientation that is `settled` or taken
    /// from one reading (see [`Covariance::initial`]).
    pub fn new(noise: &N::Noise, settled: bool) -> Self {
        Self {
            covariance: N::initial(noise, settled),
        }
    }

    /// One sample: the correction of the orientation, and the learned
    /// `bias` corrected; the prediction alone without a reading.
    pub fn update(
        &mut self,
        noise: &N::Noise,
        frame: &N::Frame,
        innovation: Option<&Innovation<N>>,
        bias: &mut N::Rate,
    ) -> Option<N::Correction> {
        let Some(innovation) = innovation else {
            N::predict(&mut self.covariance, noise);
            return None;
        };
        let gain = N::kalman_gain(&mut self.covariance, noise);
        let (angle, bias_error) = N::correct(&gain, innovation.raw);
        // β is the rate the gyroscope reads too much, in world axes: the
        // learned bias grows by Rᵀβ.
        N::learn(bias, frame, &bias_error, false);
        Some(angle)
    }
}

/// P/R in fixed point: P₀₀ in 2⁻³⁰, P₀₁ and P₁₁ in 2⁻³⁰ of the bias in
/// radians per 2^m samples, and 1/S (S/R = 1 + P₀₀/R) in 2⁻¹⁵, tracked by a
/// Newton step a sample.
///
/// P depends on no measurement, and in fixed point it reaches an exact
/// fixed point of the prediction and update (within some 2,000 samples
/// from a known angle and bias with the default noise; a settled start
/// begins there; see the module docs for other noise): from then on the
/// sample's gains are what the last one computed, kept here, and neither
/// step runs again until a sample without a measurement (a prediction
/// alone) moves P.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FixedCovariance {
    p00: i32,
    p01: i32,
    p11: i32,
    inverse: u16,
    /// K₁ as a bias and the gate's threshold of the latest update (see
    /// [`FixedGain`]).
    bias_gain: i32,
    threshold: u32,
    /// Whether P is at its fixed point.
    steady: bool,
}

/// The gains of one update in fixed point: K₀ in 2⁻²⁹; K₁ times the bias
/// factor, LSB of bias per radian of tilt error, in 2⁻¹⁷ (so that its
/// product with a Q14 tilt error is in the 2⁻¹⁸ LSB that
/// [`Attitude::learn`] takes); and the gate's threshold g²·S·R on |y|², in
/// 2⁻²⁸.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FixedGain {
    k0: i32,
    bias_gain: i32,
    threshold: u32,
}

/// The noise per sample in fixed point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FixedNoise {
    /// Q_angle·Δt/R in 2⁻³⁰.
    q_angle: i32,
    /// Q_bias·Δt³/R·4^m in 2⁻³⁰.
    q_bias: i32,
    /// m.
    bias_shift: u8,
    /// g²·R in 2⁻²⁸ rad² over 2¹⁶ (0: no gate).
    gate: Factor,
    /// LSB per radian per 2^m samples.
    bias_factor: Factor,
    /// P's steady state (see [`Covariance::initial`]).
    settled: FixedCovariance,
}

impl FixedNoise {
    pub(crate) fn write_to(&self, w: &mut ByteWriter) {
        w.i32(self.q_angle);
        w.i32(self.q_bias);
        w.u8(self.bias_shift);
        self.gate.write_to(w);
        self.bias_factor.write_to(w);
        self.settled.write_to(w);
    }

    pub(crate) const fn read_from(r: &mut ByteReader) -> Self {
        Self {
            q_angle: r.i32(),
            q_bias: r.i32(),
            bias_shift: r.u8(),
            gate: Factor::read_from(r),
            bias_factor: Factor::read_from(r),
            settled: FixedCovariance::read_from(r),
        }
    }
}

impl FixedCovariance {
    /// P with the angle's variance `p00` (2⁻³⁰, its 1/S `inverse` in 2⁻¹⁵)
    /// and the bias known, before any update.
    const fn of_angle(p00: i32, inverse: u16) -> Self {
        Self {
            p00,
            p01: 0,
            p11: 0,
            inverse,
            bias_gain: 0,
            threshold: 0,
            steady: false,
        }
    }

    fn write_to(&self, w: &mut ByteWriter) {
        w.i32(self.p00);
        w.i32(self.p01);
        w.i32(self.p11);
        w.u16(self.inverse);
        w.i32(self.bias_gain);
        w.u32(self.threshold);
        w.u8(u8::from(self.steady));
    }

    const fn read_from(r: &mut ByteReader) -> Self {
        Self {
            p00: r.i32(),
            p01: r.i32(),
            p11: r.i32(),
            inverse: r.u16(),
            bias_gain: r.i32(),
            threshold: r.u32(),
            steady: r.u8() != 0,
        }
    }
}

/// Where P settles from a known angle and bias (P = 0, `known`): its fixed
/// point, or where 2¹⁴ samples took it (the default noise reaches its fixed
/// point within 10,300 samples at every rate up to 1 kHz; other noise may
/// end on a cycle of states the rounding keeps it on). So the constants
/// cost up to 2¹⁴ steps of the covariance to derive: a host's job.
fn steady_state<N: Covariance>(noise: &N::Noise, known: N::Covariance) -> N::Covariance {
    let mut p = known;
    for _ in 0..1 << 14 {
        let before = p;
        N::kalman_gain(&mut p, noise);
        if p == before {
            break;
        }
    }
    p
}

/// π/180 ≈ 355/(113·180); squared per 10⁹ n°², R in rad² is r·(π/180)²·10⁻⁹.
fn radians_squared(ndeg2: u32) -> Factor {
    // (355/(113·180))² · 10⁻⁹ = 126 025 / (413 715 600 · 10⁹)
    Factor::ratio(ndeg2, 1_000_000)
        .times(Factor::ratio(126_025, 413_715_600))
        .times(Factor::ratio(1, 1000))
}

/// S/R = 1 + P₀₀/R in 2⁻¹⁴, from P₀₀/R in 2⁻³⁰ (at most 49 151).
fn s_q14(p00: i32) -> u16 {
    ((1 << 14) + (p00 >> 16)) as u16
}

/// `e · factor / 2¹⁵`, rounded and saturated: a tilt error scaled by a
/// weight of at most one in 2⁻¹⁵.
#[cfg_attr(target_arch = "avr", inline(never))]
fn scaled(e: i16, factor: u16) -> i16 {
    saturate_i16(round_shift::<15>(mul_su(e, factor)))
}

/// `gain · e` in 2⁻³⁰: a gain in 2⁻²⁹ times a 2⁻¹⁴ tilt error, saturated.
#[cfg_attr(target_arch = "avr", inline(never))]
fn apply(gain: i32, e: i16) -> i32 {
    saturating_shl::<3>(mul_hi_signed(gain, e))
}

/// K₁ (2⁻²⁹, of the bias in radians per 2^m samples) times `factor` (LSB
/// per radian per 2^m samples): LSB of bias per radian of tilt, in 2⁻¹⁷,
/// saturated.
fn bias_gain(k1: i32, factor: &Factor) -> i32 {
    // k1·mantissa/2¹⁶ is in 2^−(13 + shift); real factors' shifts are about
    // 3 (one doubling), any below 32 is taken.
    let mut gain = mul_hi(k1, factor.mantissa);
    let up = 4 - factor.shift;
    if up < 0 {
        return shift_by(gain, up.max(-31));
    }
    for _ in 0..up.min(31) {
        gain = sum_saturating(gain, gain);
    }
    gain
}

/// `a + b`, saturated (out of line on the chip: the covariance's steps run
/// while it settles, and one copy of the saturation is smaller than one
/// each).
#[cfg_attr(target_arch = "avr", inline(never))]
fn sum_saturating(a: i32, b: i32) -> i32 {
    a.saturating_add(b)
}

/// `a − b`, saturated (see [`sum_saturating`]).
#[cfg_attr(target_arch = "avr", inline(never))]
fn difference_saturating(a: i32, b: i32) -> i32 {
    a.saturating_sub(b)
}

/// A factor as an `i32` in 2⁻³⁰, saturated at 2.
fn q30(factor: Factor) -> i32 {
    let shift = 30 - factor.shift;
    if shift > 15 {
        i32::MAX
    } else {
        shift_by(i32::from(factor.mantissa), shift)
    }
}

/// `a · b / 2²⁹`, rounded, with `b` taken to its top 15 bits (the
/// covariance's small entries keep their precision).
fn mul_q29(a: i32, b: i32) -> i32 {
    let mut magnitude = b.unsigned_abs();
    let mut shift = 0u8;
    if magnitude >= 1 << 23 {
        magnitude >>= 8;
        shift = 8;
    }
    while magnitude >= 1 << 15 {
        magnitude >>= 1;
        shift += 1;
    }
    let top = saturate_i16(shr_round(b, shift));
    shift_by(mul_hi_signed(a, top), shift as i8 - 13)
}

// Kernel wrappers `#[inline(always)]`, as at `impl Attitude for Fixed` (crate::attitude).
impl Covariance for Fixed {
    type Covariance = FixedCovariance;
    type Noise = FixedNoise;
    type KalmanGain = FixedGain;

    fn noise(settings: &KalmanSettings, config: &PipelineConfig) -> FixedNoise {
        let rate = u32::from(config.rate_hz).max(1);
        let r = settings.r_measure_ndeg2.max(1);
        // Both ratios are of n°² (Q_angle per second times Δt, over R).
        let q_angle = Factor::ratio(settings.q_angle_ndeg2_per_s, r).times(Factor::ratio(1, rate));
        let q_bias = Factor::ratio(settings.q_bias_ndps2_per_s, r)
            .times(Factor::ratio(1, rate))
            .times(Factor::ratio(1, rate * rate));
        // m: 4^m · Q_bias ≈ Q_angle, within what 2⁻³⁰ resolves.
        let mut bias_shift = 0u8;
        let mut scaled_bias = q_bias;
        while bias_shift < 15 && q_angle.mantissa != 0 && scaled_bias.shift >= q_angle.shift + 2 {
            scaled_bias.shift -= 2;
            bias_shift += 1;
        }
        let tenths = u32::from(settings.gate_tenths_sigma);
        // g²R in 2⁻²⁸ rad², over 2¹⁶: shift + 16 − 28.
        let gate = if tenths == 0 {
            Factor::ZERO
        } else {
            let g_squared_r = radians_squared(r).times(Factor::ratio(tenths * tenths, 100));
            Factor {
                shift: g_squared_r.shift - 12,
                ..g_squared_r
            }
        };
        // LSB per (rad per 2^m samples): rate · LSB per 10 °/s · 18/π / 2^m.
        let per_rad_s = Fixed::lsb_per_rad_s(config.scale).times(Factor::ratio(rate, 1));
        let known = FixedCovariance::of_angle(0, 1 << 15);
        let mut noise = FixedNoise {
            q_angle: q30(q_angle),
            q_bias: q30(scaled_bias),
            bias_shift,
            gate,
            bias_factor: Factor {
                shift: per_rad_s.shift + bias_shift as i8,
                ..per_rad_s
            },
            settled: known,
        };
        noise.settled = steady_state::<Fixed>(&noise, known);
        noise
    }

    fn initial(noise: &FixedNoise, settled: bool) -> FixedCovariance {
        if settled {
            noise.settled
        } else {
            FixedCovariance::of_angle((1 << 30) - 1, 1 << 14)
        }
    }

    #[cfg_attr(target_arch = "avr", inline(never))]
    fn predict(p: &mut FixedCovariance, noise: &FixedNoise) {
        p.steady = false;
        let m = noise.bias_shift;
        // F P Fᵀ with F = [[1, −2⁻ᵐ], [0, 1]]: P₀₀ + 2⁻²ᵐP₁₁ − 2·2⁻ᵐP₀₁ + Q.
        let twice_p01 = shift_by(p.p01, 1 - m as i8);
        let p00 = sum_saturating(p.p00, shr_round(p.p11, 2 * m));
        p.p00 = sum_saturating(difference_saturating(p00, twice_p01), noise.q_angle).max(0);
        p.p01 = difference_saturating(p.p01, shr_round(p.p11, m));
        p.p11 = sum_saturating(p.p11, noise.q_bias).max(0);
        // One Newton step of 1/S: inverse ← inverse·(2 − S·inverse).
        let s = s_q14(p.p00);
        let error = (1i32 << 29) - umul(s, p.inverse) as i32; // 2⁻²⁹
        let step = mul_su(saturate_i16(error >> 14), p.inverse) >> 15;
        p.inverse = (i32::from(p.inverse) + step).clamp(1 << 13, 1 << 15) as u16;
    }

    #[cfg_attr(target_arch = "avr", inline(never))]
    fn kalman_gain(p: &mut FixedCovariance, noise: &FixedNoise) -> FixedGain {
        if !p.steady {
            let (p00, p01, p11, inverse) = (p.p00, p.p01, p.p11, p.inverse);
            Self::predict(p, noise);
            let s = s_q14(p.p00);
            // g²·R·S in 2⁻²⁸.
            p.threshold = if noise.gate.mantissa == 0 {
                u32::MAX
            } else if noise.gate.shift >= 2 {
                // (A gate too narrow to resolve takes everything for motion.)
                shr_u32(umul(noise.gate.mantissa, s), (noise.gate.shift - 2) as u8)
            } else {
                // g²R of 4 rad² or more: nothing is an outlier.
                u32::MAX
            };
            let k0 = mul_hi(p.p00, p.inverse); // 2⁻²⁹
            let k1 = mul_hi(p.p01, p.inverse);
            // P ← (I − KH)P: P₀₀·R/S, P₀₁·R/S, P₁₁ − K₁P₀₁.
            p.p11 = difference_saturating(p.p11, mul_q29(k1, p.p01)).max(0);
            p.p00 = k0 << 1;
            p.p01 = k1 << 1;
            p.bias_gain = bias_gain(k1, &noise.bias_factor);
            // (The threshold and the bias's gain are of P and the noise:
            // they stay with them.)
            p.steady = ((p.p00 ^ p00) | (p.p01 ^ p01) | (p.p11 ^ p11)) == 0 && p.inverse == inverse;
        }
        // K is P₀₀ and P₀₁ after the update, halved (in 2⁻²⁹, not 2⁻³⁰).
        FixedGain {
            k0: p.p00 >> 1,
            bias_gain: p.bias_gain,
            threshold: p.threshold,
        }
    }

    #[inline(always)]
    fn correct(gain: &FixedGain, y: [i16; 2]) -> ([i32; 2], [i32; 2]) {
        // |y|² in 2⁻²⁸.
        let y_squared = mul(y[0], y[0]) as u32 + mul(y[1], y[1]) as u32;
        // Within the gate y counts whole (β = 1: scaling by it changes no
        // bit). Beyond it β = gσ/|y|, in 2⁻¹⁵: β·y pulls with gσ at most,
        // and the bias learns β³ of it.
        let (clipped, weak) = if y_squared <= gain.threshold {
            (y, y)
        } else {
            let beta = root_of_ratio(gain.threshold, y_squared).max(1);
            let clipped = [scaled(y[0], beta), scaled(y[1], beta)];
            let beta_squared = (umul(beta, beta) >> 15) as u16;
            let weak = [
                scaled(clipped[0], beta_squared),
                scaled(clipped[1], beta_squared),
            ];
            (clipped, weak)
        };
        let angle = [apply(gain.k0, clipped[0]), apply(gain.k0, clipped[1])];
        let bias = [
            apply(gain.bias_gain, weak[0]),
            apply(gain.bias_gain, weak[1]),
        ];
        (angle, bias)
    }
}

/// P/R in `f32`, the bias in radians per sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FloatCovariance {
    p00: f32,
    p01: f32,
    p11: f32,
}

/// The gains of one update in `f32`: K₀, K₁ as a bias and the gate's
/// threshold on |y|² (infinite without a gate).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FloatGain {
    k0: f32,
    /// K₁ times the bias factor: LSB of bias per radian of tilt.
    bias_gain: f32,
    threshold: f32,
}

/// The noise per sample in `f32`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FloatNoise {
    q_angle: f32,
    q_bias: f32,
    /// g²·R, rad² (0: no gate).
    gate: f32,
    /// LSB per radian per sample.
    bias_factor: f32,
    /// P's steady state (see [`Covariance::initial`]).
    settled: FloatCovariance,
}

// Every method inlined, as `Float`'s docs (crate::numeric) say why.
impl Covariance for Float {
    type Covariance = FloatCovariance;
    type Noise = FloatNoise;
    type KalmanGain = FloatGain;

    #[inline(always)]
    fn noise(settings: &KalmanSettings, config: &PipelineConfig) -> FloatNoise {
        let rate = f32::from(config.rate_hz.max(1));
        let r = settings.r_measure_ndeg2.max(1) as f32;
        let g = f32::from(settings.gate_tenths_sigma) / 10.0;
        let radians = core::f32::consts::PI / 180.0;
        let known = FloatCovariance {
            p00: 0.0,
            p01: 0.0,
            p11: 0.0,
        };
        let mut noise = FloatNoise {
            q_angle: settings.q_angle_ndeg2_per_s as f32 / r / rate,
            q_bias: settings.q_bias_ndps2_per_s as f32 / r / (rate * rate * rate),
            gate: g * g * r * 1e-9 * radians * radians,
            bias_factor: rate * f32::from(config.scale.gyro_lsb_per_ten_dps) / 10.0 / radians,
            settled: known,
        };
        noise.settled = steady_state::<Float>(&noise, known);
        noise
    }

    #[inline(always)]
    fn initial(noise: &FloatNoise, settled: bool) -> FloatCovariance {
        if settled {
            return noise.settled;
        }
        FloatCovariance {
            p00: 1.0,
            p01: 0.0,
            p11: 0.0,
        }
    }

    #[inline(always)]
    fn predict(p: &mut FloatCovariance, noise: &FloatNoise) {
        p.p00 = (p.p00 + p.p11 - 2.0 * p.p01 + noise.q_angle).clamp(0.0, 2.0);
        p.p01 -= p.p11;
        p.p11 = (p.p11 + noise.q_bias).max(0.0);
    }

    #[inline(always)]
    fn kalman_gain(p: &mut FloatCovariance, noise: &FloatNoise) -> FloatGain {
        Self::predict(p, noise);
        let threshold = if noise.gate == 0.0 {
            f32::INFINITY
        } else {
            noise.gate * (1.0 + p.p00)
        };
        let inverse = 1.0 / (1.0 + p.p00);
        let (k0, k1) = (p.p00 * inverse, p.p01 * inverse);
        p.p11 = (p.p11 - k1 * p.p01).max(0.0);
        p.p00 = k0;
        p.p01 = k1;
        FloatGain {
            k0,
            bias_gain: k1 * noise.bias_factor,
            threshold,
        }
    }

    #[inline(always)]
    fn correct(gain: &FloatGain, y: [f32; 2]) -> ([f32; 2], [f32; 2]) {
        let y_squared = y[0] * y[0] + y[1] * y[1];
        let beta = if y_squared <= gain.threshold {
            1.0
        } else {
            libm::sqrtf(gain.threshold / y_squared)
        };
        let clipped = y.map(|e| e * beta);
        let weak = clipped.map(|e| e * beta * beta);
        (
            clipped.map(|e| gain.k0 * e),
            weak.map(|e| gain.bias_gain * e),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::EstimatorKind;

    fn settle<N: Covariance>(noise: &N::Noise, samples: usize) -> N::Covariance {
        let mut p = N::initial(noise, false);
        for _ in 0..samples {
            N::kalman_gain(&mut p, noise);
        }
        p
    }

    fn noise_of<N: Covariance>(settings: &KalmanSettings) -> N::Noise {
        let config = PipelineConfig {
            estimator: EstimatorKind::Kalman,
            ..PipelineConfig::default()
        };
        N::noise(settings, &config)
    }

    /// P₀₀ and P₀₁ of a fixed-point covariance in the float's units.
    fn in_float_units(p: &FixedCovariance, noise: &FixedNoise) -> (f32, f32) {
        let p00 = p.p00 as f32 / (1u32 << 30) as f32;
        let p01 = p.p01 as f32 / (1u64 << (30 + noise.bias_shift)) as f32;
        (p00, p01)
    }

    #[test]
    fn fixed_and_float_covariances_settle_alike() {
        for settings in [KalmanSettings::THESIS, KalmanSettings::MPU6050] {
            let fixed_noise = noise_of::<Fixed>(&settings);
            let float_noise = noise_of::<Float>(&settings);
            // From one reading, and the steady state a settled start takes.
            for (fixed, float) in [
                (
                    settle::<Fixed>(&fixed_noise, 4000),
                    settle::<Float>(&float_noise, 4000),
                ),
                (fixed_noise.settled, float_noise.settled),
            ] {
                let (p00, p01) = in_float_units(&fixed, &fixed_noise);
                assert!((p00 / float.p00 - 1.0).abs() < 0.01, "{p00} {}", float.p00);
                assert!((p01 / float.p01 - 1.0).abs() < 0.02, "{p01} {}", float.p01);
                let inverse = f32::from(fixed.inverse) / 32768.0;
                assert!((inverse * (1.0 + p00) - 1.0).abs() < 1e-3);
            }
            // The gains from the steady state, the bias's in LSB per rad.
            let fixed = Fixed::kalman_gain(&mut { fixed_noise.settled }, &fixed_noise);
            let float = Float::kalman_gain(&mut { float_noise.settled }, &float_noise);
            let k0 = fixed.k0 as f32 / (1u32 << 29) as f32;
            assert!((k0 / float.k0 - 1.0).abs() < 0.01, "{k0} {}", float.k0);
            let bias_gain = fixed.bias_gain as f32 / (1u32 << 17) as f32;
            let relative = bias_gain / float.bias_gain - 1.0;
            assert!(relative.abs() < 0.02, "{bias_gain} {}", float.bias_gain);
        }
    }

    #[test]
    fn the_settled_start_is_the_fixed_point_and_its_gains_are_a_full_steps() {
        // (Both presets reach a fixed point at the default 200 Hz.)
        for settings in [KalmanSettings::THESIS, KalmanSettings::MPU6050] {
            let noise = noise_of::<Fixed>(&settings);
            let settled = Fixed::initial(&noise, true);
            assert!(settled.steady, "{settings:?} reaches no fixed point");
            assert!(settled.p00 > 0 && settled.p11 > 0);
            // The step the memo skips, run in full, changes nothing and
            // gives the memo's gains.
            let mut full = FixedCovariance {
                steady: false,
                ..settled
            };
            let full_gain = Fixed::kalman_gain(&mut full, &noise);
            assert_eq!(full, settled);
            let mut memo = settled;
            assert_eq!(Fixed::kalman_gain(&mut memo, &noise), full_gain);
            assert_eq!(memo, settled);
        }
    }

    #[test]
    fn where_the_rounding_keeps_p_on_a_cycle_both_steps_keep_running() {
        // The thesis's noise at 100 Hz: P ends on a cycle of 65 states.
        let config = PipelineConfig {
            rate_hz: 100,
            ..PipelineConfig::default()
        };
        let noise = Fixed::noise(&KalmanSettings::THESIS, &config);
        let mut p = Fixed::initial(&noise, true);
        for _ in 0..1000 {
            let before = p;
            Fixed::kalman_gain(&mut p, &noise);
            assert!(!p.steady && p != before);
        }
    }

    #[test]
    fn the_default_noise_settles_at_every_rate() {
        for rate_hz in [10, 50, 100, 200, 400, 1000] {
            let config = PipelineConfig {
                rate_hz,
                ..PipelineConfig::default()
            };
            let noise = Fixed::noise(&KalmanSettings::MPU6050, &config);
            assert!(Fixed::initial(&noise, true).steady, "{rate_hz} Hz");
        }
    }

    #[test]
    fn from_one_reading_p_reaches_a_fixed_point_next_to_the_settled_start() {
        for settings in [KalmanSettings::THESIS, KalmanSettings::MPU6050] {
            let noise = noise_of::<Fixed>(&settings);
            let mut p = Fixed::initial(&noise, false);
            assert!(samples_to_settle(&mut p, &noise) < 1 << 12, "{settings:?}");
            assert_near(&p, &noise.settled);
        }
    }

    /// How many samples `p` takes to reach a fixed point (it must within
    /// 2¹⁶).
    fn samples_to_settle(p: &mut FixedCovariance, noise: &FixedNoise) -> u32 {
        let mut samples = 0;
        while !p.steady {
            Fixed::kalman_gain(p, noise);
            samples += 1;
            assert!(samples < 1 << 16, "P does not settle");
        }
        samples
    }

    /// Two fixed points of the rounding, next to each other.
    fn assert_near(p: &FixedCovariance, settled: &FixedCovariance) {
        let near = |a: i32, b: i32| (a - b).abs() <= b.abs() / 10_000;
        assert!(
            near(p.p00, settled.p00) && near(p.p01, settled.p01),
            "{p:?}"
        );
        assert!(
            near(p.p11, settled.p11) && p.inverse == settled.inverse,
            "{p:?}"
        );
    }

    #[test]
    fn a_prediction_alone_moves_p_off_its_fixed_point_and_it_settles_again() {
        let noise = noise_of::<Fixed>(&KalmanSettings::MPU6050);
        let mut p = Fixed::initial(&noise, true);
        Fixed::predict(&mut p, &noise);
        assert!(!p.steady);
        assert!(p.p00 > noise.settled.p00, "the angle grew less certain");
        samples_to_settle(&mut p, &noise);
        assert_near(&p, &noise.settled);
    }
}
