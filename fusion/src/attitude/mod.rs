//! The orientation and what every estimator does with it, once a sample:
//! the rotation matrix, the accelerometer's reading in world axes and the
//! tilt error it shows, the gyroscope's rotation step, and the update of
//! the quaternion by the step and the estimator's correction, folded into
//! one rotation.
//!
//! Each sample the orientation q (body → world) turns by the body rotation
//! ω·Δt (3.2.1) plus the estimator's correction, given as a small rotation
//! c about the world's horizontal axes and turned into body axes by Rᵀ:
//! q ← q ⊗ exp(½(ω·Δt + Rᵀc)). The exponential is taken to first order,
//! and the norm is brought back in the same step from |q|² and |h|², on the
//! old orientation's share alone: q ← q·(1 + (1 − |q|² − |h|²)/2) + q ⊗ h′.
//! That share shrinks by |h|²/2 while tan |h| is |h|(1 + |h|²/3), so the
//! half-angle is taken as h′ = h·(1 − |h|²/6) and the rotation angle is
//! right to fourth order (within 0.002 % at 2000 °/s and 100 Hz).
//!
//! The tilt error is measured in world axes: with the accelerometer's
//! reading a rotated into the world, a_w = R a, the rotation that takes the
//! estimated up (0, 0, 1) onto a_w/|a| is (a_w,y, −a_w,x)/|a| = sin θ · axis,
//! and cos θ = a_w,z/|a|. For the thesis's level device and one axis this is
//! its "accelerometer angle minus estimated angle"; in general it has no
//! singularity at ±90° pitch and no jump at ±180° roll. The same a_w feeds
//! translation, so the rotation into the world is computed once.
//!
//! The innovation limit (not in the thesis) bounds the error an estimator
//! is told to sin L: the accelerometer is only ever a little off from a
//! gyro-propagated estimate, and a larger disagreement is linear
//! acceleration, which may then drag the estimate only at a bounded rate.

use crate::fixed::angle::{atan2, half_angle};
use crate::fixed::bytes::{ByteReader, ByteWriter};
use crate::fixed::gain::Factor;
#[cfg(not(target_arch = "avr"))]
use crate::fixed::product::round_carrying;
use crate::fixed::product::{
    mul, mul_hi, mul_hi_signed, round_shift, saturate_i16, shr_round, umul,
};
use crate::fixed::root::{inverse_sqrt, sqrt};
use crate::numeric::add_saturating_i31;
use crate::numeric::{Fixed, Float, Numeric};
use crate::quaternion::{EulerAngles, Quaternion};
use crate::reading::SensorScale;
use core::fmt::Debug;

/// What the accelerometer says about an estimate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Innovation<N: Numeric> {
    /// The tilt error, limited to the innovation limit.
    pub error: N::Tilt,
    /// The tilt error before the limit.
    pub raw: N::Tilt,
    /// What a learned bias may take from it: the limited error, and beyond
    /// the limit that error weighed by β² again, β = limit/|raw| (nothing
    /// when the reading points more than 90° away). Linear acceleration,
    /// which the limit clips, thus teaches a bias β³ of its pull.
    pub learnable: N::Tilt,
}

/// The operations on orientations (see the module docs).
pub trait Attitude: Numeric {
    /// An orientation, body → world. Fixed: `[i32; 4]` (w x y z) in 2⁻³⁰.
    type Quaternion: Copy + Debug + PartialEq;
    /// An orientation prepared for a sample's work: its rotation matrix
    /// and how far its norm is off.
    type Frame: Copy + Debug;
    /// An accelerometer reading in world axes, LSB. Fixed: `[i32; 3]` in
    /// 2⁻¹⁴ LSB.
    type World: Copy + Debug + Default + PartialEq;
    /// What rounding the rotations left over for the next sample (fixed
    /// point; nothing in `f32`).
    type Carry: Copy + Debug + Default + PartialEq;
    /// Radians per LSB and µs: the gyroscope's scale.
    type StepFactor: Copy + Debug + PartialEq;
    /// Radians per LSB over one step of a given length, as
    /// [`gyro_step`](Self::gyro_step) multiplies by it.
    type StepScale: Copy + Debug + PartialEq;
    /// The gyroscope's rotation over one sample, as a half-angle vector in
    /// body axes.
    type Step: Copy + Debug;
    /// An innovation limit.
    type Limit: Copy + Debug + PartialEq;
    /// An Euler angle: millidegrees in fixed point, degrees in `f32`.
    type Angle: Copy + Debug + Default + PartialEq;

    /// No rotation.
    const IDENTITY: Self::Quaternion;

    /// The gyroscope's scale for sensitivities `scale`.
    fn step_factor(scale: SensorScale) -> Self::StepFactor;
    /// An innovation limit of `mdeg` m°.
    fn limit(mdeg: u16) -> Self::Limit;
    /// `q` prepared for a sample. Fixed point rounds `q` to 16 bits for
    /// the products, carrying the rounding in `carry` from sample to
    /// sample: the copy's errors then average out, where a plain rounding
    /// would tilt the world frame by up to 6·10⁻⁵ rad for as long as the
    /// orientation holds.
    fn frame(q: &Self::Quaternion, carry: &mut Self::Carry) -> Self::Frame;
    /// The scale of a step of `dt_us` µs for the gyroscope's `factor`.
    fn step_scale(dt_us: u16, factor: &Self::StepFactor) -> Self::StepScale;
    /// The gyroscope's half-angle step: the reading `gyro_q8` (2⁻⁸ LSB)
    /// less the learned `bias`, over the step `scale` is of. Fixed:
    /// `[i32; 3]` in 2⁻³⁰ rad.
    fn gyro_step(gyro_q8: &[i32; 3], bias: &Self::Rate, scale: &Self::StepScale) -> Self::Step;
    /// The accelerometer reading `accel` (LSB) in world axes, R·a: the
    /// reading taken with the orientation of `frame` (the pipeline keeps
    /// each reading for the sample after it, when the gyroscope has brought
    /// the orientation to the same instant).
    fn to_world(frame: &Self::Frame, accel: &[i16; 3]) -> Self::World;
    /// The tilt error of the world reading `world` of `accel`, limited to
    /// `limit`; `None` for a zero reading.
    fn innovation(
        world: &Self::World,
        accel: &[i16; 3],
        limit: Option<&Self::Limit>,
    ) -> Option<Innovation<Self>>;
    /// Whether `correction` is within `limit`.
    fn within_limit(correction: &Self::Correction, limit: &Self::Limit) -> bool;
    /// `bias += Rᵀ·change` (or `−=` when `subtract`): what a tilt error
    /// teaches the learned gyroscope bias, a change about the world's
    /// horizontal axes turned into body axes. The change is in LSB, the
    /// estimator's gain having scaled the tilt error to it; in fixed point
    /// in 2⁻¹⁸ LSB, so that its products with the Q14 matrix entries are
    /// in the bias's 2⁻¹⁶ LSB. Each axis in turn by
    /// [`learn_axis`](Self::learn_axis) (on the chip, one kernel).
    #[inline(always)]
    fn learn(
        bias: &mut Self::Rate,
        frame: &Self::Frame,
        change: &Self::Correction,
        subtract: bool,
    ) {
        for axis in 0..3 {
            Self::learn_axis(bias, frame, change, axis, subtract);
        }
    }
    /// One body axis (0, 1, 2) of [`learn`](Self::learn), with the bits
    /// `learn` gives it: a third of its work, for a bias learned one axis a
    /// sample.
    fn learn_axis(
        bias: &mut Self::Rate,
        frame: &Self::Frame,
        change: &Self::Correction,
        axis: usize,
        subtract: bool,
    );
    /// `q` turned by the gyroscope's `step` and by the world `correction`
    /// (see the module docs); `carry` holds what rounding left over.
    /// (`step` is used up.)
    fn rotate(
        q: &mut Self::Quaternion,
        frame: &Self::Frame,
        step: &mut Self::Step,
        correction: Option<&Self::Correction>,
        carry: &mut Self::Carry,
    );
    /// The tilt that makes an ideal accelerometer read `accel`: roll and
    /// pitch of equations 2.1–2.2 with atan2, so that roll covers the full
    /// circle, and zero yaw. `None` for a zero reading.
    fn tilt_euler(accel: &[i16; 3]) -> Option<EulerAngles<Self::Angle>>;
    /// The orientation of roll and pitch `tilt` (its yaw is ignored):
    /// q_y(pitch) ⊗ q_x(roll).
    fn from_tilt(tilt: &EulerAngles<Self::Angle>) -> Self::Quaternion;
    /// The orientation of [`tilt_euler`](Self::tilt_euler).
    fn tilt_quaternion(accel: &[i16; 3]) -> Option<Self::Quaternion> {
        Self::tilt_euler(accel).map(|tilt| Self::from_tilt(&tilt))
    }
    /// Roll, pitch and yaw (thesis 2.19–2.21, see [`crate::quaternion`]).
    fn euler(q: &Self::Quaternion) -> EulerAngles<Self::Angle>;
    /// `q` in `f32` (for display, comparison and the host's outputs).
    fn to_f32(q: &Self::Quaternion) -> Quaternion;
}

/// The largest half-angle of a step about any axis, 2⁻³⁰ rad: 0.25 rad,
/// 29° a sample (1800 °/s at 35 Hz). Beyond it the first-order rotation
/// would lose its norm and its angle; a faster turn is taken as this.
const STEP_LIMIT: i32 = 1 << 28;

/// `value` clamped to ±[`STEP_LIMIT`], decided on its top byte (2⁻²⁴ of the
/// limit's 2²⁸ is 16), as `avr::fold_correction` decides it on the chip:
/// one byte tested where a 32-bit clamp compares four twice.
#[cfg(not(target_arch = "avr"))]
#[inline(always)]
fn limit_step(value: i32) -> i32 {
    let top = (value >> 24) as i8;
    if top >= 16 {
        STEP_LIMIT
    } else if top < -16 {
        -STEP_LIMIT
    } else {
        value
    }
}

/// `value` (rad) clamped to ±[`STEP_LIMIT`], as a maximum and a minimum:
/// the same as `clamp` for every number, where `clamp`'s handling of NaN
/// cost the host some 4 % of a sample. A NaN becomes −limit (`clamp` keeps
/// it); none arises, the steps coming from integer readings and bounded
/// corrections.
#[inline(always)]
#[allow(clippy::manual_clamp)]
fn limit_step_f32(value: f32) -> f32 {
    value.max(-STEP_LIMIT_F32).min(STEP_LIMIT_F32)
}

/// [`STEP_LIMIT`] in radians.
const STEP_LIMIT_F32: f32 = STEP_LIMIT as f32 / (1u32 << 30) as f32;

/// The rate a fixed-point gyroscope reading (2⁻⁸ LSB) shows less the
/// learned `bias` (2⁻¹⁶ LSB) rounded to 2⁻⁸ LSB, as the AVR kernels that
/// take it subtract it.
#[cfg(not(target_arch = "avr"))]
pub(crate) fn residual_rate(gyro_q8: i32, bias: i32) -> i32 {
    gyro_q8 - round_shift::<8>(bias)
}

/// A fixed-point world reading's component (2⁻¹⁴ LSB) in whole LSB,
/// rounded and saturated to an `i16` (as the AVR kernels that take world
/// readings into products round them, `whole_lsb_subroutine`).
#[cfg(not(target_arch = "avr"))]
pub(crate) fn whole_lsb(world: i32) -> i16 {
    saturate_i16(round_shift::<14>(world))
}

/// A fixed-point orientation prepared for a sample (laid out for the AVR
/// kernels: the quaternion at byte 0, the matrix at 8, the norm at 26).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(C)]
pub struct FixedFrame {
    /// The quaternion in 2⁻¹⁴, for 16-bit products.
    q: [i16; 4],
    /// The rotation matrix, body → world, rows first, in 2⁻¹⁴.
    r: [[i16; 3]; 3],
    /// 1 − |q|², in 2⁻²⁸.
    norm_error: i32,
}

/// What the fixed-point rounding left over for the next sample: of the
/// body step in 2⁻³⁰ rad below 2⁻¹⁶, of the world correction below 2⁻¹⁵,
/// of the quaternion's 16-bit copy below 2⁻¹⁴, and of the rotation
/// matrix's diagonal (1 − 2(b² + c²), which near 1 would otherwise keep
/// one rounding for as long as the tilt holds).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FixedCarry {
    step: [i16; 3],
    correction: [i16; 2],
    quaternion: [i16; 4],
    diagonal: [i16; 3],
}

impl FixedCarry {
    /// Every carry folded into one word, for the chip-versus-host check of
    /// the kernels that keep them (`protocol::bench`).
    pub fn digest(&self) -> i32 {
        let carries = self.step.iter().chain(&self.correction);
        let carries = carries.chain(&self.quaternion).chain(&self.diagonal);
        carries.fold(0, |h: i32, &c| h.rotate_left(5) ^ i32::from(c))
    }
}

/// A fixed-point step's scale: Δt times the gyroscope's factor as
/// k·2^e, k of 16 bits, with the rate's shifts that `e` and the factor's
/// shift make (see `Fixed::step_scale`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FixedStepScale {
    k: u16,
    /// The shift up of the rate before its product, 0 to 7 bits.
    pre: u8,
    /// The shift after it: down (positive) or up.
    post: i8,
}

/// A fixed-point innovation limit: sin L in 2⁻¹⁴ and sin² L in 2⁻²⁸.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FixedLimit {
    sin: i16,
    sin_squared: u32,
}

impl FixedLimit {
    pub(crate) fn write_to(&self, w: &mut ByteWriter) {
        w.i16(self.sin);
        w.u32(self.sin_squared);
    }

    pub(crate) const fn read_from(r: &mut ByteReader) -> Self {
        Self {
            sin: r.i16(),
            sin_squared: r.u32(),
        }
    }
}

/// π·2³⁰/(18·10⁶), the gyroscope's scale for 1 LSB per 10 °/s in 2⁻³⁰
/// radians of half angle per LSB and half µs, times 2²⁴.
const GYRO_SCALE_NUMERATOR: u32 = 3_144_105_668;

/// `value` in 2⁻²⁸ as an `i16` in 2⁻¹⁴, rounded, for |value| < 2²⁹.
#[inline(always)]
fn q28_to_q14(value: i32) -> i16 {
    (value.wrapping_add(1 << 13).wrapping_shl(2) >> 16) as i16
}

/// `value` (a sum of products of 2⁻¹⁴ factors, or anything in 2⁻¹⁴ LSB)
/// divided by |a| given as `1/|a| = mantissa · 2^(shift − 31)`, in 2⁻¹⁴.
#[cfg_attr(target_arch = "avr", inline(never))]
fn over_norm(value: i32, mantissa: u16, shift: u8) -> i16 {
    saturate_i16(shr_round(mul_hi(value, mantissa), 15 - shift))
}

/// `p` as `k · 2^e`, k rounded to 16 bits (at most 2¹⁶ − 1).
fn top_16_bits(p: u32) -> (u16, u8) {
    #[cfg(target_arch = "avr")]
    {
        avr::top_16_bits(p)
    }
    #[cfg(not(target_arch = "avr"))]
    {
        let (mut k, mut e, mut half) = (p, 0u8, 0u32);
        while k > 0xffff {
            half = k & 1;
            k >>= 1;
            e += 1;
        }
        ((k + half).min(0xffff) as u16, e)
    }
}

/// sin(`mdeg` m°) in 2⁻¹⁴: its Taylor series to x⁷ (within 2⁻¹⁴ up to
/// the 65.5° an `u16` of m° holds).
fn sin_q14(mdeg: u16) -> i16 {
    // x in 2⁻¹⁴ rad: π/180 000 · 2¹⁴ = 18 740.33 / 2¹⁶.
    // Every term is positive and below 2¹⁶: 16×16 products.
    let x = ((umul(mdeg, 18_740) + (1 << 15)) >> 16) as u16;
    let x2 = (umul(x, x) + (1 << 13)) >> 14;
    let term = |factor: u32, divisor: u32| (umul(factor as u16, x2 as u16) / divisor) >> 14;
    let inner = (1 << 14) - term(1 << 14, 42);
    let inner = (1 << 14) - term(inner, 20);
    let inner = (1 << 14) - term(inner, 6);
    (umul(inner as u16, x) >> 14).min(i16::MAX as u32) as i16
}

// The methods that only wrap an AVR kernel (and a little Rust around one)
// are `#[inline(always)]`: the kernel stays out of line, and the fused
// sample that calls them saves a call and its register saves each (139–227
// cycles a sample and 250 B together, measured by avr_pipeline_bench). The
// rest stay out of line on the chip, where inlining them measured worse.
impl Attitude for Fixed {
    type Quaternion = [i32; 4];
    type Frame = FixedFrame;
    type World = [i32; 3];
    type Carry = FixedCarry;
    type StepFactor = Factor;
    type StepScale = FixedStepScale;
    type Step = [i32; 3];
    type Limit = FixedLimit;
    type Angle = i32;

    const IDENTITY: [i32; 4] = [1 << 30, 0, 0, 0];

    fn step_factor(scale: SensorScale) -> Factor {
        // (C · 2²⁴) / (LSB per 10 °/s · 2¹⁶) is C / LSB per 10 °/s times 2⁸.
        let denominator = u32::from(scale.gyro_lsb_per_ten_dps.max(1)) << 16;
        let factor = Factor::ratio(GYRO_SCALE_NUMERATOR, denominator);
        Factor {
            shift: factor.shift + 8,
            ..factor
        }
    }

    fn limit(mdeg: u16) -> FixedLimit {
        let sin = sin_q14(mdeg);
        FixedLimit {
            sin,
            sin_squared: mul(sin, sin) as u32,
        }
    }

    #[inline(always)]
    fn frame(q: &[i32; 4], carry: &mut FixedCarry) -> FixedFrame {
        #[cfg(target_arch = "avr")]
        #[allow(unsafe_code)]
        {
            let mut frame = core::mem::MaybeUninit::<FixedFrame>::uninit();
            avr::frame(
                q,
                &mut carry.quaternion,
                frame.as_mut_ptr(),
                &mut carry.diagonal,
            );
            // SAFETY: the kernel writes every field.
            unsafe { frame.assume_init() }
        }
        #[cfg(not(target_arch = "avr"))]
        {
            // The copy: q + carry rounded to its top 16 bits, the rest
            // carried (|q| < 2, so nothing wraps).
            let mut copy = [0i16; 4];
            for i in 0..4 {
                let t = q[i]
                    .wrapping_add(i32::from(carry.quaternion[i]))
                    .wrapping_add(1 << 15);
                carry.quaternion[i] = (t as u16 ^ 0x8000) as i16;
                copy[i] = (t >> 16) as i16;
            }
            let [w, x, y, z] = copy;
            let (xx, yy, zz) = (mul(x, x), mul(y, y), mul(z, z));
            let (wx, wy, wz) = (mul(w, x), mul(w, y), mul(w, z));
            let (xy, xz, yz) = (mul(x, y), mul(x, z), mul(y, z));
            // A sum of two products in 2⁻²⁸, doubled, in 2⁻¹⁴: (8v + 2¹⁵) / 2¹⁶.
            let twice = |v: i32| (v.wrapping_shl(3).wrapping_add(1 << 15) >> 16) as i16;
            // The diagonal, 1 − twice the sum of two squares, with the
            // rounding carried.
            let mut d = [yy + zz, xx + zz, xx + yy];
            for (d, carry) in d.iter_mut().zip(carry.diagonal.iter_mut()) {
                let t = d
                    .wrapping_shl(3)
                    .wrapping_add(i32::from(*carry))
                    .wrapping_add(1 << 15);
                *carry = (t as u16 ^ 0x8000) as i16;
                *d = (1 << 14) - (t >> 16);
            }
            let diagonal = |i: usize| d[i] as i16;
            FixedFrame {
                q: copy,
                r: [
                    [diagonal(0), twice(xy - wz), twice(xz + wy)],
                    [twice(xy + wz), diagonal(1), twice(yz - wx)],
                    [twice(xz - wy), twice(yz + wx), diagonal(2)],
                ],
                norm_error: (1 << 28) - (mul(w, w) + xx + yy + zz),
            }
        }
    }

    fn step_scale(dt_us: u16, factor: &Factor) -> FixedStepScale {
        // r·Δt·scale: Δt·mantissa as k·2^e with k of 16 bits, so the step
        // is r·k / 2¹⁶ · 2^up with up = 7 + e − shift. The rate (24 bits) is
        // shifted up by `up` where that is 0 to 7 bits, so that one product
        // a component and its rounding are the whole step (1 bit at 200 Hz
        // and ±250 °/s); what is left over (`post`) is a shift down,
        // rounding once more (a coarse gyro, a very short step), or, beyond
        // 7 bits up (a sensitivity below 1 LSB per 10 °/s, a long step), a
        // shift up that clamps first, so that nothing overflows.
        let (k, e) = top_16_bits(umul(dt_us, factor.mantissa));
        let up = 7 + e as i8 - factor.shift;
        let pre = up.clamp(0, 7);
        FixedStepScale {
            k,
            pre: pre as u8,
            post: pre - up,
        }
    }

    #[inline(always)]
    fn gyro_step(gyro_q8: &[i32; 3], bias: &[i32; 3], scale: &FixedStepScale) -> [i32; 3] {
        let FixedStepScale { k, pre, post } = *scale;
        #[cfg(target_arch = "avr")]
        #[allow(unsafe_code)]
        {
            let mut step = core::mem::MaybeUninit::<[i32; 3]>::uninit();
            avr::gyro_step(gyro_q8, bias, k, pre, post, step.as_mut_ptr());
            // SAFETY: the kernel writes all of it.
            unsafe { step.assume_init() }
        }
        #[cfg(not(target_arch = "avr"))]
        {
            let mut step = [0i32; 3];
            for i in 0..3 {
                let rate = residual_rate(gyro_q8[i], bias[i]).clamp(-(1 << 23), (1 << 23) - 1);
                let unscaled = mul_hi(rate << pre, k);
                step[i] = limit_step(if post < 0 {
                    let up = post.unsigned_abs();
                    let limit = STEP_LIMIT >> up.min(30);
                    // (Beyond 28 bits up the limit is zero.)
                    unscaled.clamp(-limit, limit) << up.min(31)
                } else {
                    shr_round(unscaled, post as u8)
                });
            }
            step
        }
    }

    #[inline(always)]
    fn to_world(frame: &FixedFrame, accel: &[i16; 3]) -> [i32; 3] {
        #[cfg(target_arch = "avr")]
        #[allow(unsafe_code)]
        {
            let mut world = core::mem::MaybeUninit::<[i32; 3]>::uninit();
            avr::to_world(frame, accel, world.as_mut_ptr());
            // SAFETY: the kernel writes all of it.
            unsafe { world.assume_init() }
        }
        #[cfg(not(target_arch = "avr"))]
        {
            let row =
                |r: &[i16; 3]| mul(r[0], accel[0]) + mul(r[1], accel[1]) + mul(r[2], accel[2]);
            [row(&frame.r[0]), row(&frame.r[1]), row(&frame.r[2])]
        }
    }

    #[inline(always)]
    fn innovation(
        world: &[i32; 3],
        accel: &[i16; 3],
        limit: Option<&FixedLimit>,
    ) -> Option<Innovation<Fixed>> {
        let norm_squared = mul(accel[0], accel[0]) as u32
            + mul(accel[1], accel[1]) as u32
            + mul(accel[2], accel[2]) as u32;
        if norm_squared == 0 {
            return None;
        }
        let inverse = inverse_sqrt(norm_squared);
        let over = |v: i32| over_norm(v, inverse.mantissa, inverse.shift);
        let raw = [over(world[1]), over(world[0].wrapping_neg())];
        let (mut error, mut learnable) = (raw, raw);
        if let Some(limit) = limit {
            let sin_squared = mul(raw[0], raw[0]) as u32 + mul(raw[1], raw[1]) as u32;
            if world[2] < 0 || sin_squared > limit.sin_squared {
                (error, learnable) = if sin_squared == 0 {
                    ([limit.sin, 0], [0; 2])
                } else {
                    let inverse = inverse_sqrt(sin_squared);
                    let scale =
                        |e: i16| over_norm(mul(e, limit.sin), inverse.mantissa, inverse.shift);
                    let error = [scale(raw[0]), scale(raw[1])];
                    // β in 2⁻¹⁴, then β² in 2⁻¹⁴.
                    let beta = if world[2] < 0 { 0 } else { scale(1 << 14) };
                    let beta_squared = q28_to_q14(mul(beta, beta));
                    let weigh = |e: i16| saturate_i16(round_shift::<14>(mul(e, beta_squared)));
                    (error, [weigh(error[0]), weigh(error[1])])
                };
            }
        }
        Some(Innovation {
            error,
            raw,
            learnable,
        })
    }

    fn within_limit(correction: &[i32; 2], limit: &FixedLimit) -> bool {
        let square = |c: i32| {
            let c = saturate_i16(c >> 16);
            mul(c, c) as u32
        };
        square(correction[0]) + square(correction[1]) <= limit.sin_squared
    }

    #[cfg(target_arch = "avr")]
    #[inline(always)]
    fn learn(bias: &mut [i32; 3], frame: &FixedFrame, change: &[i32; 2], subtract: bool) {
        avr::learn(bias, frame, change, subtract);
    }

    #[inline(always)]
    fn learn_axis(
        bias: &mut [i32; 3],
        frame: &FixedFrame,
        change: &[i32; 2],
        axis: usize,
        subtract: bool,
    ) {
        // (A rotation matrix's entries are within 2¹⁴, so each product is
        // at most a quarter of the change; the sum wraps, as the kernel's
        // does, for any other.)
        let body = mul_hi_signed(change[0], frame.r[0][axis])
            .wrapping_add(mul_hi_signed(change[1], frame.r[1][axis]));
        add_saturating_i31(
            &mut bias[axis],
            if subtract { body.wrapping_neg() } else { body },
        );
    }

    #[inline(always)]
    fn rotate(
        q: &mut [i32; 4],
        frame: &FixedFrame,
        step: &mut [i32; 3],
        correction: Option<&[i32; 2]>,
        carry: &mut FixedCarry,
    ) {
        if let Some(correction) = correction {
            #[cfg(target_arch = "avr")]
            avr::fold_correction(step, frame, correction, &mut carry.correction);
            #[cfg(not(target_arch = "avr"))]
            {
                // In 2⁻¹⁵ rad, a Q14 matrix entry times it is half the angle
                // in 2⁻³⁰.
                let cx = round_carrying::<15>(correction[0], &mut carry.correction[0]);
                let cy = round_carrying::<15>(correction[1], &mut carry.correction[1]);
                for (i, s) in step.iter_mut().enumerate() {
                    *s = limit_step(*s + mul(frame.r[0][i], cx) + mul(frame.r[1][i], cy));
                }
            }
        }
        // p = (½(1 − |q|² − |h|²), h) in 2⁻¹⁶ rad: q ⊗ p of the 16-bit copy
        // is in 2⁻³⁰, and q ← q + q ⊗ p.
        #[cfg(target_arch = "avr")]
        #[allow(unsafe_code)]
        let p = {
            let mut p = core::mem::MaybeUninit::<[i16; 4]>::uninit();
            avr::half_angles(step, &mut carry.step, frame.norm_error, p.as_mut_ptr());
            // SAFETY: the kernel writes all of it.
            unsafe { p.assume_init() }
        };
        #[cfg(not(target_arch = "avr"))]
        let p = {
            // |h|² in 2⁻³² from the half-angle in 2⁻¹⁶ rad (below 2¹⁴: a
            // step is at most STEP_LIMIT).
            let h_squared = step.iter().fold(0u32, |sum, &s| {
                let c = round_shift::<14>(s) as i16;
                sum + mul(c, c) as u32
            });
            if h_squared > 1 << 16 {
                // |h| > 2⁻⁸: (1 − |h|²/6), see the module docs; applied
                // before the rounding below, which carries its error.
                // |h|²/6 in 2⁻²⁰ is |h|² in 2⁻¹⁸ times ⅔ (43 691 / 2¹⁶);
                // |h|² is below 2³¹.
                let sixth = (umul((h_squared >> 14) as u16, 43_691) >> 16) as u16;
                for s in step.iter_mut() {
                    *s -= round_shift::<4>(mul_hi(*s, sixth));
                }
            }
            let mut p = [0i16; 4];
            p[0] = saturate_i16((frame.norm_error - (h_squared >> 4) as i32) >> 13);
            for i in 0..3 {
                p[i + 1] = round_carrying::<14>(step[i], &mut carry.step[i]);
            }
            p
        };
        #[cfg(target_arch = "avr")]
        avr::turn(q, &frame.q, &p);
        #[cfg(not(target_arch = "avr"))]
        {
            let [w, x, y, z] = frame.q;
            let [s, hx, hy, hz] = p;
            let sum = |terms: [i32; 4]| terms.iter().fold(0i32, |a, &t| a.wrapping_add(t));
            q[0] = q[0].wrapping_add(sum([mul(w, s), -mul(x, hx), -mul(y, hy), -mul(z, hz)]));
            q[1] = q[1].wrapping_add(sum([mul(x, s), mul(w, hx), mul(y, hz), -mul(z, hy)]));
            q[2] = q[2].wrapping_add(sum([mul(y, s), mul(w, hy), -mul(x, hz), mul(z, hx)]));
            q[3] = q[3].wrapping_add(sum([mul(z, s), mul(w, hz), mul(x, hy), -mul(y, hx)]));
        }
    }

    #[cfg_attr(target_arch = "avr", inline(never))]
    fn tilt_euler(accel: &[i16; 3]) -> Option<EulerAngles<i32>> {
        let [ax, ay, az] = *accel;
        if ax | ay | az == 0 {
            return None;
        }
        let yz = sqrt(mul(ay, ay) as u32 + mul(az, az) as u32);
        Some(EulerAngles {
            roll: atan2(i32::from(ay), i32::from(az)),
            pitch: atan2(-i32::from(ax), i32::from(yz)),
            yaw: 0,
        })
    }

    #[cfg_attr(target_arch = "avr", inline(never))]
    fn from_tilt(tilt: &EulerAngles<i32>) -> [i32; 4] {
        // Each half angle's cosine and sine in 2⁻¹⁶ (cos 0 is 1 − 2⁻¹⁶): the
        // length is within 6·10⁻⁵ of one, which the first rotation takes out.
        let (r, p) = (half_angle(tilt.roll), half_angle(tilt.pitch));
        // Products of 2⁻¹⁶ magnitudes, in 2⁻³⁰ with their sign.
        let q30 = |a: u16, b: u16, negative: bool| {
            let v = ((umul(a, b) + 2) >> 2) as i32;
            if negative {
                -v
            } else {
                v
            }
        };
        [
            q30(p.cos, r.cos, false),
            q30(p.cos, r.sin, r.negative),
            q30(p.sin, r.cos, p.negative),
            q30(p.sin, r.sin, p.negative == r.negative),
        ]
    }

    #[cfg_attr(target_arch = "avr", inline(never))]
    fn euler(q: &[i32; 4]) -> EulerAngles<i32> {
        let c = |v: i32| saturate_i16(round_shift::<16>(v));
        let [w, x, y, z] = [c(q[0]), c(q[1]), c(q[2]), c(q[3])];
        let (ww, xx, yy, zz) = (mul(w, w), mul(x, x), mul(y, y), mul(z, z));
        let yaw_cos = ww + xx - yy - zz;
        let yaw_sin = (mul(w, z) + mul(x, y)) << 1;
        let q14 = |v: i32| saturate_i16(round_shift::<14>(v));
        let (c14, s14) = (q14(yaw_cos), q14(yaw_sin));
        let pitch_cos = i32::from(sqrt(mul(c14, c14) as u32 + mul(s14, s14) as u32));
        let pitch_sin = i32::from(q14((mul(w, y) - mul(x, z)) << 1));
        // Every argument in 2⁻¹⁴: atan2 then divides 16-bit values.
        let roll_sin = i32::from(q14((mul(w, x) + mul(y, z)) << 1));
        let roll_cos = i32::from(q14(ww - xx - yy + zz));
        EulerAngles {
            roll: atan2(roll_sin, roll_cos),
            pitch: atan2(pitch_sin, pitch_cos),
            yaw: atan2(i32::from(s14), i32::from(c14)),
        }
    }

    fn to_f32(q: &[i32; 4]) -> Quaternion {
        let c = |v: i32| v as f32 / (1u32 << 30) as f32;
        Quaternion::new(c(q[0]), c(q[1]), c(q[2]), c(q[3]))
    }
}

/// An `f32` orientation prepared for a sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FloatFrame {
    q: Quaternion,
    r: [[f32; 3]; 3],
    norm_error: f32,
}

/// Half-angle radians per LSB·µs for 1 LSB per 10 °/s.
const GYRO_SCALE_F32: f64 = core::f64::consts::PI / 180.0 / 2.0 * 1e-6 * 10.0;

// Every method inlined, as `Float`'s docs (crate::numeric) say why.
impl Attitude for Float {
    type Quaternion = Quaternion;
    type Frame = FloatFrame;
    type World = [f32; 3];
    type Carry = ();
    type StepFactor = f32;
    type StepScale = f32;
    type Step = [f32; 3];
    type Limit = f32;
    type Angle = f32;

    const IDENTITY: Quaternion = Quaternion::IDENTITY;

    #[inline(always)]
    fn step_factor(scale: SensorScale) -> f32 {
        (GYRO_SCALE_F32 / f64::from(scale.gyro_lsb_per_ten_dps.max(1))) as f32
    }

    #[inline(always)]
    fn limit(mdeg: u16) -> f32 {
        libm::sinf((f32::from(mdeg) / 1000.0).to_radians())
    }

    #[inline(always)]
    fn frame(q: &Quaternion, _carry: &mut ()) -> FloatFrame {
        FloatFrame {
            q: *q,
            r: q.matrix(),
            norm_error: 1.0 - q.norm_squared(),
        }
    }

    #[inline(always)]
    fn step_scale(dt_us: u16, factor: &f32) -> f32 {
        f32::from(dt_us) * factor
    }

    #[inline(always)]
    fn gyro_step(gyro_q8: &[i32; 3], bias: &[f32; 3], scale: &f32) -> [f32; 3] {
        let step = |i: usize| limit_step_f32((gyro_q8[i] as f32 / 256.0 - bias[i]) * scale);
        [step(0), step(1), step(2)]
    }

    #[inline(always)]
    fn to_world(frame: &FloatFrame, accel: &[i16; 3]) -> [f32; 3] {
        let a = accel.map(f32::from);
        frame
            .r
            .map(|row| row[0] * a[0] + row[1] * a[1] + row[2] * a[2])
    }

    #[inline(always)]
    fn innovation(
        world: &[f32; 3],
        accel: &[i16; 3],
        limit: Option<&f32>,
    ) -> Option<Innovation<Float>> {
        let norm_squared: f32 = accel.iter().map(|&a| f32::from(a) * f32::from(a)).sum();
        if norm_squared == 0.0 {
            return None;
        }
        let inverse = 1.0 / libm::sqrtf(norm_squared);
        let raw = [world[1] * inverse, -world[0] * inverse];
        let (mut error, mut learnable) = (raw, raw);
        if let Some(&sin_limit) = limit {
            let sin_squared = raw[0] * raw[0] + raw[1] * raw[1];
            if world[2] < 0.0 || sin_squared > sin_limit * sin_limit {
                (error, learnable) = if sin_squared == 0.0 {
                    ([sin_limit, 0.0], [0.0; 2])
                } else {
                    let scale = sin_limit / libm::sqrtf(sin_squared);
                    let error = raw.map(|e| e * scale);
                    let beta = if world[2] < 0.0 { 0.0 } else { scale };
                    (error, error.map(|e| e * beta * beta))
                };
            }
        }
        Some(Innovation {
            error,
            raw,
            learnable,
        })
    }

    #[inline(always)]
    fn within_limit(correction: &[f32; 2], limit: &f32) -> bool {
        correction[0] * correction[0] + correction[1] * correction[1] <= limit * limit
    }

    #[inline(always)]
    fn learn_axis(
        bias: &mut [f32; 3],
        frame: &FloatFrame,
        change: &[f32; 2],
        axis: usize,
        subtract: bool,
    ) {
        let sign = if subtract { -1.0 } else { 1.0 };
        bias[axis] += sign * (frame.r[0][axis] * change[0] + frame.r[1][axis] * change[1]);
    }

    #[inline(always)]
    fn rotate(
        q: &mut Quaternion,
        frame: &FloatFrame,
        h: &mut [f32; 3],
        correction: Option<&[f32; 2]>,
        _carry: &mut (),
    ) {
        if let Some(c) = correction {
            for (i, h) in h.iter_mut().enumerate() {
                *h = limit_step_f32(*h + 0.5 * (frame.r[0][i] * c[0] + frame.r[1][i] * c[1]));
            }
        }
        let h_squared = h[0] * h[0] + h[1] * h[1] + h[2] * h[2];
        if h_squared > 1.0 / 65_536.0 {
            *h = h.map(|c| c * (1.0 - h_squared * (1.0 / 6.0)));
        }
        let [hx, hy, hz] = *h;
        let Quaternion { w, x, y, z } = frame.q;
        let norm = 0.5 * (frame.norm_error - h_squared);
        q.w += w * norm - (x * hx + y * hy + z * hz);
        q.x += x * norm + (w * hx + y * hz - z * hy);
        q.y += y * norm + (w * hy - x * hz + z * hx);
        q.z += z * norm + (w * hz + x * hy - y * hx);
    }

    #[inline(always)]
    fn tilt_euler(accel: &[i16; 3]) -> Option<EulerAngles<f32>> {
        if *accel == [0; 3] {
            return None;
        }
        let [ax, ay, az] = accel.map(f32::from);
        Some(EulerAngles {
            roll: libm::atan2f(ay, az).to_degrees(),
            pitch: libm::atan2f(-ax, libm::sqrtf(ay * ay + az * az)).to_degrees(),
            yaw: 0.0,
        })
    }

    #[inline(always)]
    fn from_tilt(tilt: &EulerAngles<f32>) -> Quaternion {
        let half = |deg: f32| {
            let h = deg.to_radians() / 2.0;
            (libm::cosf(h), libm::sinf(h))
        };
        let ((cr, sr), (cp, sp)) = (half(tilt.roll), half(tilt.pitch));
        Quaternion::new(cp * cr, cp * sr, sp * cr, -sp * sr)
    }

    #[inline(always)]
    fn euler(q: &Quaternion) -> EulerAngles<f32> {
        q.to_euler()
    }

    #[inline(always)]
    fn to_f32(q: &Quaternion) -> Quaternion {
        *q
    }
}

#[cfg(target_arch = "avr")]
mod avr;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_are_limited_on_the_top_byte_as_by_a_clamp() {
        let edges = [STEP_LIMIT, -STEP_LIMIT, 1 << 24, -(1 << 24), 0];
        for v in edges
            .iter()
            .flat_map(|&e| (-300..300).map(move |d| e.wrapping_add(d << 16).wrapping_add(d)))
            .chain([
                i32::MIN,
                i32::MAX,
                STEP_LIMIT + (1 << 24),
                -STEP_LIMIT - (1 << 24),
            ])
        {
            assert_eq!(limit_step(v), v.clamp(-STEP_LIMIT, STEP_LIMIT), "{v}");
        }
    }

    #[test]
    fn f32_steps_are_limited_as_by_a_clamp() {
        let limit = STEP_LIMIT_F32;
        let near = |v: f32| {
            [
                v,
                v.next_up(),
                v.next_down(),
                -v,
                (-v).next_up(),
                (-v).next_down(),
            ]
        };
        for v in [0.0, -0.0, f32::INFINITY, 1e-30, 0.1, 1.0, f32::MAX]
            .into_iter()
            .chain(near(limit))
        {
            let clamped = v.clamp(-limit, limit);
            assert_eq!(limit_step_f32(v).to_bits(), clamped.to_bits(), "{v}");
            assert_eq!(
                limit_step_f32(-v).to_bits(),
                (-v).clamp(-limit, limit).to_bits(),
                "{v}"
            );
        }
    }

    fn close(a: f32, b: f32, tol: f32) -> bool {
        (a - b).abs() <= tol
    }

    fn accel_at(roll_deg: f32, pitch_deg: f32) -> [i16; 3] {
        let (r, p) = (roll_deg.to_radians(), pitch_deg.to_radians());
        // up in body = (−sin p, sin r cos p, cos r cos p)
        [-p.sin(), r.sin() * p.cos(), r.cos() * p.cos()].map(|c| (c * 16384.0).round() as i16)
    }

    #[test]
    fn tilt_quaternions_reproduce_the_reading_in_every_quadrant() {
        for (roll, pitch) in [
            (0.0, 0.0),
            (30.0, 10.0),
            (170.0, -60.0),
            (-120.0, 80.0),
            (-179.0, 5.0),
            (180.0, 0.0),
        ] {
            let accel = accel_at(roll, pitch);
            for e in [Float::euler(&Float::tilt_quaternion(&accel).unwrap()), {
                let f = Fixed::euler(&Fixed::tilt_quaternion(&accel).unwrap());
                EulerAngles {
                    roll: f.roll as f32 / 1000.0,
                    pitch: f.pitch as f32 / 1000.0,
                    yaw: f.yaw as f32 / 1000.0,
                }
            }] {
                // Within 0.02°, roll and yaw 0.03° at 80° of pitch, where
                // they amplify the 16-bit copy of the quaternion that the
                // fixed-point Euler angles start from.
                let roll_error = crate::wrap_degrees(e.roll - roll).abs();
                assert!(roll_error < 0.03, "roll {roll}: {e:?}");
                assert!(close(e.pitch, pitch, 0.02), "pitch {pitch}: {e:?}");
                assert!(close(e.yaw, 0.0, 0.03), "{e:?}");
            }
        }
        assert!(Fixed::tilt_quaternion(&[0; 3]).is_none());
        assert!(Float::tilt_quaternion(&[0; 3]).is_none());
    }

    #[test]
    fn the_tilt_error_is_measured_minus_estimated_in_world_axes() {
        // Estimated level, measured rolled +10°: a rotation of sin 10° about x.
        let accel = accel_at(10.0, 0.0);
        let fixed = Fixed::innovation(
            &Fixed::to_world(
                &Fixed::frame(&Fixed::IDENTITY, &mut FixedCarry::default()),
                &accel,
            ),
            &accel,
            None,
        )
        .unwrap();
        let float = Float::innovation(
            &Float::to_world(&Float::frame(&Float::IDENTITY, &mut ()), &accel),
            &accel,
            None,
        )
        .unwrap();
        let sin10 = 10f32.to_radians().sin();
        assert!(close(float.raw[0], sin10, 1e-4) && close(float.raw[1], 0.0, 1e-4));
        assert!(close(f32::from(fixed.raw[0]) / 16384.0, sin10, 1e-4));
        // Limited to 2°, the direction is kept.
        let limited = Fixed::innovation(
            &Fixed::to_world(
                &Fixed::frame(&Fixed::IDENTITY, &mut FixedCarry::default()),
                &accel,
            ),
            &accel,
            Some(&Fixed::limit(2000)),
        )
        .unwrap();
        assert!(close(
            f32::from(limited.error[0]) / 16384.0,
            2f32.to_radians().sin(),
            1e-4
        ));
        assert_eq!(limited.error[1], 0);
        // Upside down, the limit still applies, about x.
        let inverted = accel_at(180.0, 0.0);
        let e = Float::innovation(
            &Float::to_world(&Float::frame(&Float::IDENTITY, &mut ()), &inverted),
            &inverted,
            Some(&Float::limit(2000)),
        )
        .unwrap();
        assert!(close(
            e.error[0].abs() + e.error[1].abs(),
            2f32.to_radians().sin(),
            1e-3
        ));
    }

    #[test]
    fn limits_are_sines() {
        for mdeg in [0u16, 500, 2000, 30_000, 65_535] {
            let exact = (f32::from(mdeg) / 1000.0).to_radians().sin();
            assert!(
                close(f32::from(Fixed::limit(mdeg).sin) / 16384.0, exact, 2e-4),
                "{mdeg}"
            );
            assert!(close(Float::limit(mdeg), exact, 1e-6));
        }
    }

    /// `q` after `samples` steps of the gyroscope reading `rate_q8` (2⁻⁸
    /// LSB at 131 LSB per °/s, or `scale`) over `dt_us`, in both arithmetics.
    fn integrate(
        rate_q8: [i32; 3],
        scale: SensorScale,
        dt_us: u16,
        samples: u32,
    ) -> ([i32; 4], Quaternion) {
        let (mut fixed, mut float) = (Fixed::IDENTITY, Float::IDENTITY);
        let mut carry = FixedCarry::default();
        let fixed_scale = Fixed::step_scale(dt_us, &Fixed::step_factor(scale));
        let float_scale = Float::step_scale(dt_us, &Float::step_factor(scale));
        for _ in 0..samples {
            let frame = Fixed::frame(&fixed, &mut carry);
            let step = Fixed::gyro_step(&rate_q8, &[0; 3], &fixed_scale);
            Fixed::rotate(&mut fixed, &frame, &mut { step }, None, &mut carry);
            let frame = Float::frame(&float, &mut ());
            let step = Float::gyro_step(&rate_q8, &[0.0; 3], &float_scale);
            Float::rotate(&mut float, &frame, &mut { step }, None, &mut ());
        }
        (fixed, float)
    }

    #[test]
    fn integrating_a_constant_rate_turns_by_rate_times_time_in_both() {
        // 45 °/s about x for 2 s at 100 Hz: 90°. 131 LSB per °/s.
        let (fixed, float) = integrate([45 * 131 * 256, 0, 0], SensorScale::default(), 10_000, 200);
        let expected = 90.0;
        let roll = |q: Quaternion| q.to_euler().roll;
        assert!(close(roll(float), expected, 0.01), "{}", roll(float));
        assert!(
            close(roll(Fixed::to_f32(&fixed)), expected, 0.01),
            "{}",
            roll(Fixed::to_f32(&fixed))
        );
        assert!((Fixed::to_f32(&fixed).norm_squared() - 1.0).abs() < 1e-3);
        assert!(Fixed::to_f32(&fixed).angle_to_deg(float) < 0.005);
    }

    #[test]
    fn a_fast_rotation_turns_by_its_angle_either_way() {
        // 1900 °/s (16.4 LSB per °/s at ±2000 °/s) at 100 Hz, 19° a sample,
        // for 100 samples, about each axis and both ways: 1900°, that is
        // 100° past five turns. First order without the |h|² terms would
        // be 0.5 % (10°) off; rounding that favours one sign, 0.2 %. With
        // them, within 0.002 % (0.04°).
        let scale = SensorScale {
            gyro_lsb_per_ten_dps: 164,
            accel_lsb_per_g: 2048,
        };
        for axis in 0..3 {
            for sign in [1, -1] {
                let mut rate_q8 = [0; 3];
                rate_q8[axis] = sign * 31_160 * 256;
                let (fixed, float) = integrate(rate_q8, scale, 10_000, 100);
                // 31 160 LSB / 16.4 = 1900 °/s, 19° a sample: 1900° in all.
                let half = (sign as f32 * 1900.0).to_radians() / 2.0;
                let mut v = [0.0; 3];
                v[axis] = half.sin();
                let expected = Quaternion::new(half.cos(), v[0], v[1], v[2]);
                assert!(
                    float.angle_to_deg(expected) < 0.04,
                    "{axis} {sign}: {}",
                    float.angle_to_deg(expected)
                );
                let fixed = Fixed::to_f32(&fixed);
                assert!(
                    fixed.angle_to_deg(expected) < 0.05,
                    "{axis} {sign}: {}",
                    fixed.angle_to_deg(expected)
                );
            }
        }
    }

    #[test]
    fn a_slow_rotation_below_the_step_resolution_still_adds_up() {
        // 0.01 °/s (1.31 LSB) for 100 s at 1 kHz: 1°.
        let rate_q8 = [0, 0, (1.31f32 * 256.0) as i32];
        let (fixed, _) = integrate(rate_q8, SensorScale::default(), 1000, 100_000);
        // Each step is about 94 units of 2⁻³⁰ rad, rounded: within 1 %.
        let yaw = Fixed::to_f32(&fixed).to_euler().yaw;
        assert!(close(yaw, (335.0 / 256.0) / 1.31, 0.01), "{yaw}");
    }

    #[test]
    fn euler_angles_agree_between_the_arithmetics() {
        for accel in [
            accel_at(20.0, -35.0),
            accel_at(-170.0, 80.0),
            accel_at(95.0, -10.0),
        ] {
            let q = Float::tilt_quaternion(&accel).unwrap();
            let fixed_q = q.to_array().map(|c| (c * (1u32 << 30) as f32) as i32);
            let e = Fixed::euler(&fixed_q);
            let f = q.to_euler();
            // The 16-bit copy of the quaternion, 3·10⁻⁵ a component, is the
            // limit; near ±90° pitch roll and yaw each amplify it (their sum
            // stays exact).
            assert!(close(e.roll as f32 / 1000.0, f.roll, 0.02), "{e:?} {f:?}");
            assert!(close(e.pitch as f32 / 1000.0, f.pitch, 0.01), "{e:?} {f:?}");
            assert!(close(e.yaw as f32 / 1000.0, f.yaw, 0.02), "{e:?} {f:?}");
        }
    }
}
