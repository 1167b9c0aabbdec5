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
//! it away; no reading is gated or limited (gating a reading breaks the
//! averaging: a disturbance decays through the filter, and the rest's
//! shorter time constant, below, is all there is of a recovery rule). The
//! reading is divided by 1 g, not by |a|: it
//! needs no root, and a vertical acceleration does not rectify into a
//! tilt (h/|a| under a shake along a tilted axis has a mean that h/g has
//! not). τ is [`EstimatorSettings::quaternion_time_constant_ms`].
//!
//! Rest (after VQF's rest detection): the device is still while every axis
//! of the accelerometer stays within [`EstimatorSettings::quaternion_rest_mg`]
//! of its level ā (ā ← ā + (a − ā)/2ʲ, 2ʲ samples the nearest power of two
//! to a quarter of the rest time constant τ_r: 2⁵, 0.16 s at 200 Hz) and
//! every axis of the
//! gyroscope's residual rate (the calibrated reading less the learned
//! bias) within [`EstimatorSettings::quaternion_rest_mdps`]. Two things
//! follow from it:
//!
//! - Still for τ_r ([`EstimatorSettings::quaternion_rest_time_constant_ms`]),
//!   the filter runs with τ_r in place of τ: the accelerometer then reads
//!   gravity alone, and what a disturbance left in u and in the estimate
//!   is gone in about 2τ_r instead of 2τ (a vehicle's 10 m in 4 s leaves
//!   5° that τ = 3 s takes 6.5 s to bring under 1°; τ_r = 0.5 s, 1.7 s).
//!   The wait keeps the acceleration's own slow peaks, when a and ā meet
//!   for a moment, from counting.
//! - Still for [`EstimatorSettings::quaternion_rest_ms`], the learned bias
//!   follows the residual rate, b ← b + (ω − b)/2ᵏ, 2ᵏ samples the nearest
//!   power of two to [`EstimatorSettings::quaternion_bias_ms`] (a shift on
//!   the 8-bit core, where a product was twice the code): whatever bias
//!   the calibration window left (its noise, a warm-up drift since) is
//!   taken up at every rest, and the heading stops drifting.
//!
//! In motion (after VQF's motion bias estimation, as an integral): a
//! lasting correction is a rate the gyroscope gets wrong, so the learned
//! bias takes it up, b ← b − Rᵀ(Δt/(τ·T_b))·(u_x, u_y, 0) per sample, T_b
//! [`EstimatorSettings::quaternion_motion_bias_ms`] (one body axis a
//! sample, in turn, with three times the step: a third of the products);
//! its horizontal world
//! axes turn into body axes as the device turns, so every axis is learned
//! in time. It learns only while |a| is within
//! [`EstimatorSettings::quaternion_rest_mg`] of 1 g as the accelerometer
//! read it at the latest rest (offsets and sensitivity included; the
//! nominal 1 g before the first): a translation's
//! acceleration, averaged into u, would teach it a false bias (ungated,
//! the BROAD translation trials lost 0.06–0.17°; gated, the six score as
//! without it). With T_b = 30 s, four minutes of rotation under a
//! wandering bias keep 0.44° of inclination RMSE, against 1.35° unlearned.
//! While the rest's time constant runs, u is τ_r/τ of what it is in
//! motion, and so is this learning; the rest's own learning covers it.
//!
//! The level starts at zero and catches up within a few of its time
//! constants. It is the accelerometer's own, not translation's verdict:
//! translation's gravity estimate adapts during long motion, and after it
//! translation took seconds to find the rest again.
//!
//! On the six BROAD trials it matches VQF (see the README): its second
//! order, not any gate, is what rejects the translations.

use crate::attitude::Attitude;
#[cfg(not(target_arch = "avr"))]
use crate::attitude::{residual_rate, whole_lsb};
use crate::config::EstimatorSettings;
use crate::fixed::bytes::{ByteReader, ByteWriter};
use crate::fixed::gain::Gain;
use crate::fixed::product::{mul, saturate_i16};
#[cfg(not(target_arch = "avr"))]
use crate::fixed::product::{mul_su, saturate_i31, saturating_shl, shift_by};
use crate::numeric::{Fixed, Float, Numeric};
use crate::reading::SensorScale;
use core::fmt::Debug;

/// The estimator's arithmetic.
pub trait WorldLowPass: Attitude {
    /// The accelerometer's scale for [`filter`](Self::filter). Fixed: 2²⁵
    /// over the LSB per g, rounded, at most 2¹⁶ − 1 (exact in scale for
    /// 1024 LSB/g and more).
    type PerG: Copy + Debug + PartialEq;

    /// The scale of an accelerometer of `accel_lsb_per_g`.
    fn per_g(accel_lsb_per_g: u16) -> Self::PerG;
    /// One sample: h = (a_w,y, −a_w,x)/g of the world reading `world`,
    /// `filtered += (h − filtered) · gain`, and the correction `gain/2 ·
    /// filtered` (rad). Fixed: h and the filtered value in 2⁻²⁵ g (the
    /// reading rounded to whole LSB), h and the correction within 31 bits.
    fn filter(
        filtered: &mut Self::Correction,
        world: &Self::World,
        per_g: &Self::PerG,
        gain: Self::Gain,
    ) -> Self::Correction;

    /// A bound on a rest measure (the gyroscope's residual rate, the
    /// accelerometer's departure from its level). Fixed: 2⁻⁸ LSB.
    type RestBound: Copy + Debug + PartialEq;

    /// `mdps` m°/s for a gyroscope of `scale` (fixed: in 2⁻⁸ LSB).
    fn rest_rate(mdps: u16, scale: SensorScale) -> Self::RestBound;
    /// `mg` mg for an accelerometer of `scale` (fixed: in 2⁻⁸ LSB).
    fn rest_accel(mg: u16, scale: SensorScale) -> Self::RestBound;
    /// Whether every axis of the residual rate, the reading `gyro_q8` (2⁻⁸
    /// LSB) less the learned `bias`, is within `limit`.
    fn is_still(gyro_q8: &[i32; 3], bias: &Self::Rate, limit: &Self::RestBound) -> bool;
    /// `bias += (rate − bias) / 2^k` for the rate `gyro_q8` (2⁻⁸ LSB).
    /// Fixed: the difference limited to 2²² (2⁻⁸ LSB), rounded half up,
    /// and the bias to 31 bits.
    fn follow_rate(bias: &mut Self::Rate, gyro_q8: &[i32; 3], k: u8);

    /// A squared accelerometer reading. Fixed: `u32` in LSB².
    type AccelSquare: Copy + Debug + Default + PartialEq;

    /// |`accel`|².
    fn accel_square(accel: &[i16; 3]) -> Self::AccelSquare;
    /// 1 g squared, and how far a square may be from the square of 1 g
    /// read at rest for its magnitude to be within `mg` of it, for an
    /// accelerometer of `accel_lsb_per_g`: (1 g + mg)² − (1 g)².
    fn gravity_band(mg: u16, accel_lsb_per_g: u16) -> [Self::AccelSquare; 2];
    /// Whether `square` is within `width` of `reference`.
    fn is_near(
        square: Self::AccelSquare,
        reference: Self::AccelSquare,
        width: Self::AccelSquare,
    ) -> bool;

    /// The filtered force as a tilt error. Fixed: in 2⁻¹⁴, saturated.
    fn tilt_of(filtered: &Self::Correction) -> Self::Tilt;

    /// The accelerometer's level. Fixed: `[i32; 3]` in 2⁻⁸ LSB.
    type Level: Copy + Debug + Default + PartialEq;

    /// Whether every axis of the reading `accel` is within `limit` of the
    /// `level`, which then follows it: `level += (accel − level) / 2^k`
    /// (fixed: rounded half up).
    fn is_steady(level: &mut Self::Level, accel: &[i16; 3], k: u8, limit: &Self::RestBound)
        -> bool;
}

/// k for the power of two samples nearest to `ms` at `rate_hz` (⌊log₂⌋,
/// one more from 1.5 times it).
fn nearest_power_of_two(ms: u16, rate_hz: u16) -> u8 {
    let samples = (u32::from(ms) * u32::from(rate_hz) / 1000).max(1);
    let floor = 31 - samples.leading_zeros();
    let above_half = floor > 0 && samples - (1 << floor) >= 1 << (floor - 1);
    (floor + u32::from(above_half)) as u8
}

/// The estimator's constants.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QuaternionGains<N: WorldLowPass> {
    /// 2Δt/τ.
    gain: N::Gain,
    /// 2Δt/τ at rest.
    rest_gain: N::Gain,
    /// The learned bias's change, LSB, per radian of filtered tilt, on the
    /// one axis learned each sample (three times the step of all three:
    /// `None`, not learned in motion).
    motion_bias: Option<N::Gain>,
    /// 1 g squared (nominal, the filter's until the device has rested) and
    /// the band's width.
    gravity_band: [N::AccelSquare; 2],
    per_g: N::PerG,
    rest_rate: N::RestBound,
    rest_accel: N::RestBound,
    rest_us: u32,
    settle_us: u32,
    /// k, the bias at rest following over 2ᵏ samples.
    bias_shift: u8,
    /// k, the accelerometer's level following over 2ᵏ samples.
    level_shift: u8,
}

impl<N: WorldLowPass> QuaternionGains<N> {
    /// The gains of `settings` at `rate_hz` for an accelerometer of `scale`
    /// (τ is at least two samples).
    pub fn new(settings: &EstimatorSettings, rate_hz: u16, scale: SensorScale) -> Self {
        // 2Δt/τ = 2000 / (τ_ms · rate)
        let samples_per_tau = |tau_ms: u16| (u32::from(tau_ms) * u32::from(rate_hz)).max(2000);
        let per_rad_s = N::lsb_per_rad_s(scale);
        // The bias's step in LSB per radian of u: 3Δt/(τ·T_b) (per second)
        // times LSB per rad/s, 3·10⁶ / (rate · τ_ms · T_b_ms) of it.
        let motion_bias = (settings.quaternion_motion_bias_ms > 0).then(|| {
            let per_tau = N::factor(1000, samples_per_tau(settings.quaternion_time_constant_ms));
            // Three times Δt/T_b: each axis learns every third sample.
            let per_bias = N::factor(3000, u32::from(settings.quaternion_motion_bias_ms));
            N::rate_gain(N::factor_times(
                N::factor_times(per_tau, per_bias),
                per_rad_s,
            ))
        });
        Self {
            motion_bias,
            gravity_band: N::gravity_band(settings.quaternion_rest_mg, scale.accel_lsb_per_g),
            gain: N::gain(2000, samples_per_tau(settings.quaternion_time_constant_ms)),
            rest_gain: N::gain(
                2000,
                samples_per_tau(settings.quaternion_rest_time_constant_ms),
            ),
            per_g: N::per_g(scale.accel_lsb_per_g),
            rest_rate: N::rest_rate(settings.quaternion_rest_mdps, scale),
            rest_accel: N::rest_accel(settings.quaternion_rest_mg, scale),
            rest_us: u32::from(settings.quaternion_rest_ms) * 1000,
            settle_us: match settings.quaternion_rest_time_constant_ms {
                0 => u32::MAX,
                ms => u32::from(ms) * 1000,
            },
            bias_shift: nearest_power_of_two(settings.quaternion_bias_ms, rate_hz),
            level_shift: nearest_power_of_two(
                settings.quaternion_rest_time_constant_ms / 4,
                rate_hz,
            ),
        }
    }
}

impl QuaternionGains<Fixed> {
    pub(crate) fn write_to(&self, w: &mut ByteWriter) {
        self.gain.write_to(w);
        self.rest_gain.write_to(w);
        w.u8(u8::from(self.motion_bias.is_some()));
        self.motion_bias.unwrap_or_default().write_to(w);
        w.u32(self.gravity_band[0]);
        w.u32(self.gravity_band[1]);
        w.u16(self.per_g);
        w.u32(self.rest_rate as u32);
        w.u32(self.rest_accel as u32);
        w.u32(self.rest_us);
        w.u32(self.settle_us);
        w.u8(self.bias_shift);
        w.u8(self.level_shift);
    }

    pub(crate) const fn read_from(r: &mut ByteReader) -> Self {
        let gain = Gain::read_from(r);
        let rest_gain = Gain::read_from(r);
        let learns_in_motion = r.u8() != 0;
        let motion_bias = Gain::read_from(r);
        let gravity_band = [r.u32(), r.u32()];
        Self {
            gravity_band,
            gain,
            rest_gain,
            motion_bias: if learns_in_motion {
                Some(motion_bias)
            } else {
                None
            },
            per_g: r.u16(),
            rest_rate: r.u32() as i32,
            rest_accel: r.u32() as i32,
            rest_us: r.u32(),
            settle_us: r.u32(),
            bias_shift: r.u8(),
            level_shift: r.u8(),
        }
    }
}

/// The estimator's state: u, the low-passed horizontal specific force, the
/// accelerometer's level, how long the device has been still, µs (up to
/// the longer of the rest's waits), and what the learning in motion needs
/// (1 g as read at rest, whether the reading is near it, the axis).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QuaternionFilter<N: WorldLowPass> {
    filtered: N::Correction,
    accel_level: N::Level,
    still_us: u32,
    /// The squared reading at the latest rest (the nominal 1 g² before
    /// any).
    gravity_square: N::AccelSquare,
    /// Whether the latest reading's magnitude is within the band about the
    /// one read at rest.
    near_gravity: bool,
    /// The body axis whose bias is learned in motion this sample (each
    /// takes every third, with three times the gain).
    motion_axis: u8,
}

impl<N: WorldLowPass> QuaternionFilter<N> {
    /// Nothing filtered or learned yet, 1 g the nominal one of `gains`.
    pub fn new(gains: &QuaternionGains<N>) -> Self {
        Self {
            filtered: N::Correction::default(),
            accel_level: N::Level::default(),
            still_us: 0,
            gravity_square: gains.gravity_band[0],
            near_gravity: false,
            motion_axis: 0,
        }
    }

    /// The correction for the world reading `world`, with the rest's time
    /// constant once [`learn_at_rest`](Self::learn_at_rest) has found the
    /// device still for as long, and the learned `bias` taking up its
    /// lasting rate (at `frame`) while `learn_at_rest` found the reading
    /// near 1 g.
    #[cfg_attr(target_arch = "avr", inline(never))]
    pub fn update(
        &mut self,
        gains: &QuaternionGains<N>,
        frame: &N::Frame,
        world: &N::World,
        bias: &mut N::Rate,
    ) -> N::Correction {
        let gain = if self.still_us >= gains.settle_us {
            gains.rest_gain
        } else {
            gains.gain
        };
        let correction = N::filter(&mut self.filtered, world, &gains.per_g, gain);
        if let Some(motion_bias) = gains.motion_bias.filter(|_| self.near_gravity) {
            let step = N::correction_of(&N::tilt_of(&self.filtered), motion_bias);
            N::learn_axis(bias, frame, &step, usize::from(self.motion_axis), true);
        }
        self.motion_axis = if self.motion_axis < 2 {
            self.motion_axis + 1
        } else {
            0
        };
        correction
    }

    /// The rest (see the module docs) and the learned `bias` at it, and
    /// whether the reading is near 1 g (for [`update`](Self::update)'s
    /// learning in motion): the calibrated gyroscope reading `gyro_q8` and
    /// the accelerometer reading `accel` of a step of `dt_us`.
    #[cfg_attr(target_arch = "avr", inline(never))]
    #[cfg_attr(not(target_arch = "avr"), inline(always))]
    pub fn learn_at_rest(
        &mut self,
        gains: &QuaternionGains<N>,
        gyro_q8: &[i32; 3],
        accel: &[i16; 3],
        dt_us: u16,
        bias: &mut N::Rate,
    ) {
        let steady = N::is_steady(
            &mut self.accel_level,
            accel,
            gains.level_shift,
            &gains.rest_accel,
        );
        let square = N::accel_square(accel);
        self.near_gravity = N::is_near(square, self.gravity_square, gains.gravity_band[1]);
        if !steady || !N::is_still(gyro_q8, bias, &gains.rest_rate) {
            self.still_us = 0;
            return;
        }
        // At rest the accelerometer reads 1 g whatever its offsets and
        // sensitivity.
        self.gravity_square = square;
        if self.still_us >= gains.rest_us {
            N::follow_rate(bias, gyro_q8, gains.bias_shift);
        }
        // Counted for as long as either the bias or the gain waits for.
        if self.still_us < gains.rest_us.max(gains.settle_us) {
            self.still_us += u32::from(dt_us);
        }
    }
}

// Kernel wrappers `#[inline(always)]`, as at `impl Attitude for Fixed` (crate::attitude).
impl WorldLowPass for Fixed {
    type PerG = u16;
    type RestBound = i32;

    fn rest_rate(mdps: u16, scale: SensorScale) -> i32 {
        // m°/s · LSB per 10 °/s / 10⁴ · 2⁸, rounded.
        let lsb_q8 = u64::from(mdps) * u64::from(scale.gyro_lsb_per_ten_dps) * 256;
        ((lsb_q8 + 5000) / 10_000).min(1 << 22) as i32
    }

    fn rest_accel(mg: u16, scale: SensorScale) -> i32 {
        // mg · LSB per g / 1000 · 2⁸, rounded.
        let q8 = u64::from(mg) * u64::from(scale.accel_lsb_per_g) * 256;
        ((q8 + 500) / 1000).min(1 << 24) as i32
    }

    fn is_still(gyro_q8: &[i32; 3], bias: &[i32; 3], limit: &i32) -> bool {
        #[cfg(target_arch = "avr")]
        {
            avr::is_still(gyro_q8, bias, *limit)
        }
        #[cfg(not(target_arch = "avr"))]
        {
            (0..3).all(|i| residual_rate(gyro_q8[i], bias[i]).abs() <= *limit)
        }
    }

    fn follow_rate(bias: &mut [i32; 3], gyro_q8: &[i32; 3], k: u8) {
        #[cfg(target_arch = "avr")]
        avr::follow_rate(bias, gyro_q8, k);
        #[cfg(not(target_arch = "avr"))]
        for i in 0..3 {
            let residual = residual_rate(gyro_q8[i], bias[i]).clamp(-(1 << 22), 1 << 22);
            // In 2⁻¹⁶ LSB over 2ᵏ: times 2⁸⁻ᵏ, exact for k ≤ 8 and rounded
            // half up beyond (k is below 24 from any setting; past 31 both
            // this and the kernel give zero).
            bias[i] = saturate_i31(bias[i] + shift_by(residual, 8 - k.min(40) as i8));
        }
    }

    type AccelSquare = u32;

    fn accel_square(accel: &[i16; 3]) -> u32 {
        // Each square at most 2³⁰: their sum fits a u32.
        accel.iter().map(|&a| mul(a, a) as u32).sum()
    }

    fn gravity_band(mg: u16, accel_lsb_per_g: u16) -> [u32; 2] {
        // (g · (1000 + mg) / 1000)², rounded, within u32, less g².
        let g = u64::from(accel_lsb_per_g);
        let wide = (g * (1000 + u64::from(mg)) + 500) / 1000;
        let width = (wide * wide - g * g).min(u64::from(u32::MAX)) as u32;
        [(g * g) as u32, width]
    }

    fn is_near(square: u32, reference: u32, width: u32) -> bool {
        square.abs_diff(reference) <= width
    }

    fn tilt_of(filtered: &[i32; 2]) -> [i16; 2] {
        filtered.map(|u| saturate_i16(u >> 11))
    }

    type Level = [i32; 3];

    fn is_steady(level: &mut [i32; 3], accel: &[i16; 3], k: u8, limit: &i32) -> bool {
        // |d| ≤ limit as 0 ≤ d + limit ≤ 2·limit, one unsigned compare (the
        // limit is below 2²⁵, d within 2²⁴: nothing overflows).
        let width = 2 * *limit as u32;
        let mut steady = true;
        for (level, &reading) in level.iter_mut().zip(accel) {
            // Both within 2²³: the difference fits.
            let departure = (i32::from(reading) << 8) - *level;
            steady &= (departure + *limit) as u32 <= width;
            // Rounded half up, so that the level reaches a steady reading
            // from either side (k ≤ 16 from any setting): (d + 2ᵏ⁻¹) >> k
            // as ((d >> (k − 1)) + 1) >> 1, the same bits without the half.
            let k = k.min(30);
            *level += if k == 0 {
                departure
            } else {
                ((departure >> (k - 1)) + 1) >> 1
            };
        }
        steady
    }

    fn per_g(accel_lsb_per_g: u16) -> u16 {
        let lsb = u32::from(accel_lsb_per_g.max(1));
        ((1u32 << 25) + lsb / 2)
            .div_euclid(lsb)
            .min(u32::from(u16::MAX)) as u16
    }

    #[inline(always)]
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
                // bits; within 31 bits, as the rotation's carried rounding
                // needs it (a full i32 would wrap there).
                saturate_i31(saturating_shl::<4>(gain.of(filtered[i])))
            })
        }
    }
}

// Every method inlined, as `Float`'s docs (crate::numeric) say why.
impl WorldLowPass for Float {
    type PerG = f32;
    type RestBound = f32;

    #[inline(always)]
    fn rest_rate(mdps: u16, scale: SensorScale) -> f32 {
        f32::from(mdps) * f32::from(scale.gyro_lsb_per_ten_dps) / 10_000.0
    }

    #[inline(always)]
    fn rest_accel(mg: u16, scale: SensorScale) -> f32 {
        f32::from(mg) * f32::from(scale.accel_lsb_per_g) / 1000.0
    }

    #[inline(always)]
    fn is_still(gyro_q8: &[i32; 3], bias: &[f32; 3], limit: &f32) -> bool {
        (0..3).all(|i| (gyro_q8[i] as f32 / 256.0 - bias[i]).abs() <= *limit)
    }

    #[inline(always)]
    fn follow_rate(bias: &mut [f32; 3], gyro_q8: &[i32; 3], k: u8) {
        let gain = <Self as Numeric>::half_power(k);
        for i in 0..3 {
            bias[i] += (gyro_q8[i] as f32 / 256.0 - bias[i]) * gain;
        }
    }

    type AccelSquare = f32;

    #[inline(always)]
    fn accel_square(accel: &[i16; 3]) -> f32 {
        accel.iter().map(|&a| f32::from(a) * f32::from(a)).sum()
    }

    #[inline(always)]
    fn gravity_band(mg: u16, accel_lsb_per_g: u16) -> [f32; 2] {
        let g = f32::from(accel_lsb_per_g);
        let wide = g * (1.0 + f32::from(mg) / 1000.0);
        [g * g, wide * wide - g * g]
    }

    #[inline(always)]
    fn is_near(square: f32, reference: f32, width: f32) -> bool {
        (square - reference).abs() <= width
    }

    #[inline(always)]
    fn tilt_of(filtered: &[f32; 2]) -> [f32; 2] {
        *filtered
    }

    type Level = [f32; 3];

    #[inline(always)]
    fn is_steady(level: &mut [f32; 3], accel: &[i16; 3], k: u8, limit: &f32) -> bool {
        let gain = <Self as Numeric>::half_power(k);
        let mut steady = true;
        for (level, &reading) in level.iter_mut().zip(accel) {
            let departure = f32::from(reading) - *level;
            steady &= departure.abs() <= *limit;
            *level += departure * gain;
        }
        steady
    }

    #[inline(always)]
    fn per_g(accel_lsb_per_g: u16) -> f32 {
        1.0 / f32::from(accel_lsb_per_g.max(1))
    }

    #[inline(always)]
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
    fn the_largest_correction_stays_within_31_bits_and_keeps_its_sign() {
        // A gain of one and 8 g on y at ±16 g: 2⁻²⁵ g · 2⁴ beyond 31 bits,
        // which the rotation's carried rounding could not take whole.
        let gain = Gain::ratio(2000, 2000);
        let world = [0, (8 * 2048) << 14, 0];
        let mut filtered = [0; 2];
        let c = Fixed::filter(&mut filtered, &world, &Fixed::per_g(2048), gain);
        assert_eq!(c, [(1 << 30) - 1, 0]);
        let mut filtered = [0; 2];
        let c = Fixed::filter(&mut filtered, &[0, -world[1], 0], &Fixed::per_g(2048), gain);
        assert_eq!(c, [-(1 << 30), 0]);
    }

    /// The level catches up with a steady reading, and a departure counts
    /// as rest only within the bound, in both arithmetics.
    #[test]
    fn the_accelerometer_is_steady_only_within_its_bound_of_its_level() {
        fn check<N: WorldLowPass>() {
            let scale = SensorScale::default();
            let limit = N::rest_accel(20, scale);
            let lsb_per_mg = f32::from(scale.accel_lsb_per_g) / 1000.0;
            let mut level = N::Level::default();
            let at_rest = [0, 0, scale.accel_lsb_per_g as i16];
            assert!(!N::is_steady(&mut level, &at_rest, 3, &limit));
            for _ in 0..200 {
                N::is_steady(&mut level, &at_rest, 3, &limit);
            }
            assert!(N::is_steady(&mut level, &at_rest, 3, &limit));
            for (mg, steady) in [(19.0, true), (-19.0, true), (21.0, false), (-21.0, false)] {
                let mut moved = level;
                let x = (mg * lsb_per_mg) as i16;
                assert_eq!(
                    N::is_steady(&mut moved, &[x, 0, at_rest[2]], 3, &limit),
                    steady,
                    "{mg} mg"
                );
            }
        }
        check::<Fixed>();
        check::<Float>();
    }

    /// The fixed level moves by its departure over 2ᵏ rounded half up,
    /// (d + 2ᵏ⁻¹) >> k, for every k a setting gives and departures of
    /// either sign and any size.
    #[test]
    fn the_fixed_level_follows_by_its_departure_rounded_half_up() {
        for k in 0..=16u8 {
            for reading in (i16::MIN..=i16::MAX).step_by(997).chain([-1, 0, 1]) {
                for start in [0i32, 1, -1, 127, -128, 1 << 20, -(1 << 22) + 3] {
                    let mut level = [start; 3];
                    Fixed::is_steady(&mut level, &[reading; 3], k, &0);
                    let departure = i64::from(reading) * 256 - i64::from(start);
                    let expected = i64::from(start) + ((departure + ((1i64 << k) >> 1)) >> k);
                    assert_eq!(i64::from(level[0]), expected, "k {k}, {reading}, {start}");
                }
            }
        }
    }

    /// The rest's gain waits for τ_r even when the bias waits less, and a
    /// τ_r of zero never comes.
    #[test]
    fn the_rest_gain_comes_after_its_own_wait_whatever_the_bias_waits() {
        let scale = SensorScale::default();
        let at_rest = [0, 0, scale.accel_lsb_per_g as i16];
        let rested_for = |rest_ms: u16, rest_time_constant_ms: u16, samples: u32| {
            let settings = EstimatorSettings {
                quaternion_rest_ms: rest_ms,
                quaternion_rest_time_constant_ms: rest_time_constant_ms,
                ..EstimatorSettings::default()
            };
            let gains = QuaternionGains::<Fixed>::new(&settings, 100, scale);
            let mut filter = QuaternionFilter::<Fixed>::new(&gains);
            for _ in 0..samples {
                filter.learn_at_rest(&gains, &[0; 3], &at_rest, 10_000, &mut [0; 3]);
            }
            filter.still_us >= gains.settle_us
        };
        // The level needs some 0.7 s (τ_r of 0.5 s) to 2.5 s (2 s) to find
        // the reading from zero.
        assert!(rested_for(100, 500, 150));
        assert!(rested_for(3000, 500, 150));
        assert!(!rested_for(100, 2000, 150));
        assert!(rested_for(100, 2000, 600));
        assert!(!rested_for(100, 0, 1000));
    }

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
            QuaternionFilter::<Fixed>::new(&fixed_gains),
            QuaternionFilter::<Float>::new(&float_gains),
        );
        let fixed_frame = Fixed::frame(&Fixed::IDENTITY, &mut Default::default());
        let float_frame = Float::frame(&Float::IDENTITY, &mut ());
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
            // (learn_at_rest never ran: nothing is learned in motion.)
            let c = fixed.update(&fixed_gains, &fixed_frame, &world_fixed, &mut [0; 3]);
            theta_fixed += c[0] as f32 / (1u32 << 30) as f32;
            let c = float.update(
                &float_gains,
                &float_frame,
                &[0.0, -theta_float * g, g],
                &mut [0.0; 3],
            );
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
