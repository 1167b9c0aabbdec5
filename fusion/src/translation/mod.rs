//! Velocity and displacement (thesis 3.2.2): the accelerometer in world
//! axes, gravity separated by the low-pass of equation 2.18 and the
//! remainder, the linear acceleration (2.3.3), integrated twice, with the
//! zero-velocity rule of Listing 3.3.
//!
//! The world frame translation works in follows the gyroscope alone: it is
//! the estimated orientation minus the accelerometer corrections the
//! estimator made since the device last rested. A correction made while
//! the device moves comes from linear acceleration as often as from a real
//! tilt; turning the frame by it would leak gravity into the linear
//! acceleration (a degree of it is 0.17 m/s², centimetres after a second).
//! So the corrections are summed into an offset Γ (a small rotation about
//! the world's horizontal axes), the accelerometer is turned back by it,
//! a ← a_w − Γ × a_w, and Γ decays with the gravity estimate wherever that
//! adapts, which is at rest and after [`PipelineConfig::gravity_hold_ms`]
//! of motion. The gravity estimate is held while the device moves: the
//! low-pass would otherwise absorb part of the motion.
//!
//! Until the low-pass has seen about 1/α readings its weight is 2⁻ᵏ for the
//! readings from 2ᵏ to 2ᵏ⁺¹ − 1 (whenever that is larger than α): a
//! running average, so that the first noisy reading leaves no lasting
//! offset in the linear acceleration.

#[cfg(not(target_arch = "avr"))]
use crate::attitude::whole_lsb;
use crate::attitude::Attitude;
use crate::config::PipelineConfig;
use crate::direction::Direction;
use crate::fixed::bytes::{ByteReader, ByteWriter};
use crate::fixed::gain::Gain;
#[cfg(not(target_arch = "avr"))]
use crate::fixed::product::{mul_hi_signed, round_shift, saturate_i16, saturate_i31};
use crate::fixed::product::{saturating_square, umul};
use crate::numeric::{Fixed, Float};
use core::fmt::Debug;

/// Standard gravity, m/s² per g.
pub const STANDARD_GRAVITY_MPS2: f32 = 9.806_65;

/// The operations of translation.
pub trait Motion: Attitude {
    /// A velocity in world axes. Fixed: `[i32; 3]` in the accelerometer's
    /// own unit, 2¹⁰ LSB·µs (6.1·10⁻⁷ m/s at ±2 g, a range of ±1300 m/s),
    /// so that a step takes one product and byte moves.
    type Velocity: Copy + Debug + Default + PartialEq;
    /// A displacement in world axes. Fixed: `[i32; 3]` in one velocity unit
    /// times 2²⁰ µs (6.4·10⁻⁷ m at ±2 g, ±1400 m).
    type Displacement: Copy + Debug + Default + PartialEq;
    /// The rest threshold.
    type Threshold: Copy + Debug + PartialEq;

    /// The rest threshold of `mm_s2` mm/s² for `accel_lsb_per_g`.
    fn threshold(mm_s2: u16, accel_lsb_per_g: u16) -> Self::Threshold;
    /// `world −= Γ × world` for the frame's offset Γ. Fixed: each component
    /// limited to 31 bits again (`saturate_i31`), as a world reading is.
    fn turn_back(world: &mut Self::World, offset: &Self::Correction);
    /// `value += (target − value) · gain`.
    fn low_pass(value: &mut Self::World, target: &Self::World, gain: Self::Gain);
    /// `accel −= gravity`, the linear acceleration; whether its magnitude
    /// is at most `threshold`.
    fn separate(
        accel: &mut Self::World,
        gravity: &Self::World,
        threshold: &Self::Threshold,
    ) -> bool;
    /// `velocity += linear · dt` (for an accelerometer of
    /// `accel_lsb_per_g`), or zero when `stop`, then `displacement +=
    /// velocity · dt`.
    fn integrate(
        velocity: &mut Self::Velocity,
        displacement: &mut Self::Displacement,
        linear: &Self::World,
        dt_us: u16,
        accel_lsb_per_g: u16,
        stop: bool,
    );
    /// The dominant axis of `velocity` with its sign (ties go to x, then
    /// y); `None` for no velocity at all.
    fn dominant(velocity: &Self::Velocity) -> Option<Direction>;
    /// In `f32` m/s, for an accelerometer of `accel_lsb_per_g`.
    fn velocity_f32(velocity: &Self::Velocity, accel_lsb_per_g: u16) -> [f32; 3];
    /// In `f32` m, for an accelerometer of `accel_lsb_per_g`.
    fn displacement_f32(displacement: &Self::Displacement, accel_lsb_per_g: u16) -> [f32; 3];
}

/// Translation's constants, derived from the configuration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TranslationGains<N: Motion> {
    gravity: N::Gain,
    /// How many readings the warm-up's running average takes: 2ᵏ − 2 for
    /// the first k whose 2⁻ᵏ is not above the gravity gain (at most 2¹⁶ − 2).
    warm_up_readings: u16,
    hold_us: u32,
    rest_threshold: N::Threshold,
    rest_hold_us: u32,
    lsb_per_g: u16,
}

impl<N: Motion> TranslationGains<N> {
    /// The gains of `config`.
    pub fn new(config: &PipelineConfig) -> Self {
        let samples =
            (u32::from(config.gravity_time_constant_ms) * u32::from(config.rate_hz) / 1000).max(1);
        Self {
            gravity: N::gain(1, samples),
            warm_up_readings: (1u32 << (32 - samples.leading_zeros()).min(16)).saturating_sub(2)
                as u16,
            hold_us: u32::from(config.gravity_hold_ms) * 1000,
            rest_threshold: N::threshold(
                config.translation.rest_threshold_mm_s2,
                config.scale.accel_lsb_per_g,
            ),
            rest_hold_us: u32::from(config.translation.rest_hold_ms) * 1000,
            lsb_per_g: config.scale.accel_lsb_per_g,
        }
    }

    /// The accelerometer's sensitivity, LSB per g (the unit of velocity and
    /// displacement in fixed point).
    pub fn lsb_per_g(&self) -> u16 {
        self.lsb_per_g
    }
}

impl TranslationGains<Fixed> {
    pub(crate) fn write_to(&self, w: &mut ByteWriter) {
        self.gravity.write_to(w);
        w.u16(self.warm_up_readings);
        w.u32(self.hold_us);
        w.u32(self.rest_threshold);
        w.u32(self.rest_hold_us);
        w.u16(self.lsb_per_g);
    }

    pub(crate) const fn read_from(r: &mut ByteReader) -> Self {
        Self {
            gravity: Gain::read_from(r),
            warm_up_readings: r.u16(),
            hold_us: r.u32(),
            rest_threshold: r.u32(),
            rest_hold_us: r.u32(),
            lsb_per_g: r.u16(),
        }
    }
}

/// Velocity and displacement, and what they are computed from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Translation<N: Motion> {
    /// The gravity estimate, LSB in world axes (none before the first reading).
    gravity: Option<N::World>,
    /// Readings the gravity estimate has seen, up to the warm-up's.
    readings: u16,
    /// The warm-up's weight is 2^−warm_up_k: k = ⌊log₂(readings + 1)⌋.
    warm_up_k: u8,
    /// The frame's offset from the estimated orientation.
    offset: N::Correction,
    velocity: N::Velocity,
    displacement: N::Displacement,
    /// Whether the latest acceleration was under the rest threshold.
    below_threshold: bool,
    /// How long it has been under the threshold, µs (saturates at the hold).
    still_us: u32,
    /// How long the device has been moving, µs.
    moving_us: u32,
}

impl<N: Motion> Default for Translation<N> {
    fn default() -> Self {
        Self {
            gravity: None,
            readings: 0,
            warm_up_k: 0,
            offset: N::Correction::default(),
            velocity: N::Velocity::default(),
            displacement: N::Displacement::default(),
            below_threshold: true,
            still_us: u32::MAX,
            moving_us: 0,
        }
    }
}

impl<N: Motion> Translation<N> {
    /// One sample: the accelerometer in world axes `world`, the estimator's
    /// correction this sample, the time step; with `zero_velocity_rule`
    /// (the thesis's optimization mode) the velocity is set to zero while
    /// the device is at rest. Inlined into the fused sample that calls it:
    /// on the chip a call of its own cost a save and restore of every
    /// register, 116–135 cycles and 112 B.
    #[inline(always)]
    pub fn update(
        &mut self,
        gains: &TranslationGains<N>,
        world: &mut N::World,
        correction: Option<&N::Correction>,
        dt_us: u16,
        zero_velocity_rule: bool,
    ) {
        let accel = world;
        if let Some(correction) = correction {
            N::add_correction(&mut self.offset, correction);
        }
        let offset = !N::is_zero(&self.offset);
        if offset {
            N::turn_back(accel, &self.offset);
        }
        let moving = !self.is_at_rest(gains);
        self.moving_us = if moving {
            self.moving_us.saturating_add(u32::from(dt_us))
        } else {
            0
        };
        let hold = moving && self.moving_us < gains.hold_us;
        let gravity = match &mut self.gravity {
            None => self.gravity.insert(*accel),
            Some(gravity) if hold => gravity,
            Some(gravity) => {
                // The n-th update weighs 1/(n + 1), in powers of two, until
                // that is below the low-pass's own weight (or 2¹⁶ readings).
                let gain = if self.readings < gains.warm_up_readings {
                    self.readings += 1;
                    // readings + 1 reached a power of two: k grows by one.
                    let next = self.readings + 1;
                    if next & (next - 1) == 0 {
                        self.warm_up_k += 1;
                    }
                    N::half_power(self.warm_up_k)
                } else {
                    gains.gravity
                };
                if offset {
                    N::decay(&mut self.offset, gain);
                }
                N::low_pass(gravity, accel, gain);
                gravity
            }
        };
        self.below_threshold = N::separate(accel, gravity, &gains.rest_threshold);
        if !self.below_threshold {
            self.still_us = 0;
        } else if self.still_us < gains.rest_hold_us {
            self.still_us = self.still_us.saturating_add(u32::from(dt_us));
        }
        let stop = zero_velocity_rule && self.is_at_rest(gains);
        N::integrate(
            &mut self.velocity,
            &mut self.displacement,
            accel,
            dt_us,
            gains.lsb_per_g,
            stop,
        );
    }

    /// Whether the acceleration has stayed under the rest threshold for the
    /// hold time.
    pub fn is_at_rest(&self, gains: &TranslationGains<N>) -> bool {
        self.below_threshold && self.still_us >= gains.rest_hold_us
    }

    /// Velocity in world axes.
    pub fn velocity(&self) -> &N::Velocity {
        &self.velocity
    }

    /// Displacement from the start or the last reset, in world axes.
    pub fn displacement(&self) -> &N::Displacement {
        &self.displacement
    }
}

/// m/s per fixed-point velocity unit, times LSB per g: 2¹⁰ · 9.806 65 · 10⁻⁶.
const VELOCITY_UNIT: f32 = 1024.0 * STANDARD_GRAVITY_MPS2 * 1e-6;
/// m per fixed-point displacement unit, times LSB per g: a velocity unit
/// times 2²⁰ µs.
const DISPLACEMENT_UNIT: f32 = VELOCITY_UNIT * 1_048_576.0 * 1e-6;

// Kernel wrappers `#[inline(always)]`, as at `impl Attitude for Fixed` (crate::attitude).
impl Motion for Fixed {
    type Velocity = [i32; 3];
    type Displacement = [i32; 3];
    type Threshold = u32;

    fn threshold(mm_s2: u16, accel_lsb_per_g: u16) -> u32 {
        // In 2⁻⁴ LSB: mm/s² / 9806.65 · LSB per g · 16 (9807 within 4·10⁻⁵),
        // rounded, squared: (16u + 4903) / 9807 for u = 9807q + r is
        // 16q + (16r + 4903) / 9807, which nothing overflows.
        let u = umul(mm_s2, accel_lsb_per_g);
        let sixteenths = u / 9807 * 16 + (u % 9807 * 16 + 4903) / 9807;
        saturating_square(sixteenths)
    }

    #[inline(always)]
    fn turn_back(world: &mut [i32; 3], offset: &[i32; 2]) {
        // Γ in 2⁻³⁰ rad times a reading in whole LSB, over 2¹⁶, is in 2⁻¹⁴
        // LSB: the offset keeps its resolution, the reading's sub-LSB part
        // is below the offset's effect on it.
        #[cfg(target_arch = "avr")]
        avr::turn_back(world, offset);
        #[cfg(not(target_arch = "avr"))]
        {
            let [gx, gy] = *offset;
            let [ax, ay, az] = world.map(whole_lsb);
            // Each within 31 bits again, as a world reading is, so that
            // the low-pass's and the separation's differences fit however
            // large the offset grew (an estimator's corrections are not
            // bounded; Γ is, to 31 bits): no sum overflows before it.
            world[0] = saturate_i31(world[0] - mul_hi_signed(gy, az));
            world[1] = saturate_i31(world[1] + mul_hi_signed(gx, az));
            world[2] = saturate_i31(world[2] + (mul_hi_signed(gy, ax) - mul_hi_signed(gx, ay)));
        }
    }

    #[inline(always)]
    fn low_pass(value: &mut [i32; 3], target: &[i32; 3], gain: crate::fixed::gain::Gain) {
        #[cfg(target_arch = "avr")]
        avr::low_pass(value, target, gain.mantissa, gain.bytes);
        #[cfg(not(target_arch = "avr"))]
        for i in 0..3 {
            // World readings are below 2³⁰: differences fit.
            value[i] += gain.of(target[i] - value[i]);
        }
    }

    fn separate(accel: &mut [i32; 3], gravity: &[i32; 3], threshold: &u32) -> bool {
        #[cfg(target_arch = "avr")]
        {
            avr::separate(accel, gravity, *threshold)
        }
        #[cfg(not(target_arch = "avr"))]
        {
            // The magnitude in 2⁻⁴ LSB (beyond ±2048 LSB an axis saturates,
            // which still compares right); each square is below 2³⁰, their
            // sum below 2³².
            let mut sum = 0u32;
            for i in 0..3 {
                accel[i] = accel[i].wrapping_sub(gravity[i]);
                let sixteenths = saturate_i16(round_shift::<10>(accel[i]));
                sum += crate::fixed::product::mul(sixteenths, sixteenths) as u32;
            }
            sum <= *threshold
        }
    }

    fn integrate(
        velocity: &mut [i32; 3],
        displacement: &mut [i32; 3],
        linear: &[i32; 3],
        dt_us: u16,
        _accel_lsb_per_g: u16,
        stop: bool,
    ) {
        #[cfg(target_arch = "avr")]
        avr::integrate(velocity, displacement, linear, dt_us, stop);
        #[cfg(not(target_arch = "avr"))]
        {
            // (LSB in 2⁻¹⁴) · µs / 2²⁴ is the velocity unit, 2¹⁰ LSB·µs;
            // velocity · µs / 2²⁰, the displacement's.
            let step = |value: i32, shift: u32| {
                ((i64::from(value) * i64::from(dt_us) + (1 << (shift - 1))) >> shift) as i32
            };
            for i in 0..3 {
                velocity[i] = if stop {
                    0
                } else {
                    velocity[i].saturating_add(step(linear[i], 24))
                };
                displacement[i] = displacement[i].saturating_add(step(velocity[i], 20));
            }
        }
    }

    fn dominant(velocity: &[i32; 3]) -> Option<Direction> {
        let abs = [
            velocity[0].unsigned_abs(),
            velocity[1].unsigned_abs(),
            velocity[2].unsigned_abs(),
        ];
        (abs[0] | abs[1] | abs[2] != 0)
            .then(|| Direction::dominant(abs, [velocity[0] < 0, velocity[1] < 0, velocity[2] < 0]))
    }

    fn velocity_f32(velocity: &[i32; 3], accel_lsb_per_g: u16) -> [f32; 3] {
        let unit = VELOCITY_UNIT / f32::from(accel_lsb_per_g.max(1));
        velocity.map(|c| c as f32 * unit)
    }

    fn displacement_f32(displacement: &[i32; 3], accel_lsb_per_g: u16) -> [f32; 3] {
        let unit = DISPLACEMENT_UNIT / f32::from(accel_lsb_per_g.max(1));
        displacement.map(|c| c as f32 * unit)
    }
}

// Every method inlined, as `Float`'s docs (crate::numeric) say why.
impl Motion for Float {
    type Velocity = [f32; 3];
    type Displacement = [f32; 3];
    type Threshold = f32;

    #[inline(always)]
    fn threshold(mm_s2: u16, accel_lsb_per_g: u16) -> f32 {
        let lsb = f32::from(mm_s2) / 1000.0 / STANDARD_GRAVITY_MPS2 * f32::from(accel_lsb_per_g);
        lsb * lsb
    }

    #[inline(always)]
    fn turn_back(world: &mut [f32; 3], offset: &[f32; 2]) {
        let [gx, gy] = *offset;
        let [ax, ay, az] = *world;
        *world = [ax - gy * az, ay + gx * az, az - gx * ay + gy * ax];
    }

    #[inline(always)]
    fn low_pass(value: &mut [f32; 3], target: &[f32; 3], gain: f32) {
        for i in 0..3 {
            value[i] += (target[i] - value[i]) * gain;
        }
    }

    #[inline(always)]
    fn separate(accel: &mut [f32; 3], gravity: &[f32; 3], threshold: &f32) -> bool {
        for i in 0..3 {
            accel[i] -= gravity[i];
        }
        accel.iter().map(|c| c * c).sum::<f32>() <= *threshold
    }

    #[inline(always)]
    fn integrate(
        velocity: &mut [f32; 3],
        displacement: &mut [f32; 3],
        linear: &[f32; 3],
        dt_us: u16,
        accel_lsb_per_g: u16,
        stop: bool,
    ) {
        let dt_s = f32::from(dt_us) * 1e-6;
        let factor = STANDARD_GRAVITY_MPS2 / f32::from(accel_lsb_per_g.max(1)) * dt_s;
        // Whole arrays written at once: the host reads them back whole.
        let v = |i: usize| {
            if stop {
                0.0
            } else {
                velocity[i] + linear[i] * factor
            }
        };
        *velocity = [v(0), v(1), v(2)];
        let d = |i: usize| displacement[i] + velocity[i] * dt_s;
        *displacement = [d(0), d(1), d(2)];
    }

    #[inline(always)]
    fn dominant(velocity: &[f32; 3]) -> Option<Direction> {
        (velocity.iter().any(|&c| c != 0.0))
            .then(|| Direction::dominant(velocity.map(f32::abs), velocity.map(|c| c < 0.0)))
    }

    #[inline(always)]
    fn velocity_f32(velocity: &[f32; 3], _accel_lsb_per_g: u16) -> [f32; 3] {
        *velocity
    }

    #[inline(always)]
    fn displacement_f32(displacement: &[f32; 3], _accel_lsb_per_g: u16) -> [f32; 3] {
        *displacement
    }
}

#[cfg(target_arch = "avr")]
mod avr;

#[cfg(test)]
mod tests {
    use super::*;

    fn config() -> PipelineConfig {
        PipelineConfig {
            rate_hz: 100,
            ..PipelineConfig::default()
        }
    }

    fn push<N: Motion>(
        t: &mut Translation<N>,
        gains: &TranslationGains<N>,
        world: N::World,
        steps: usize,
    ) {
        for _ in 0..steps {
            t.update(gains, &mut world.clone(), None, 10_000, true);
        }
    }

    #[test]
    fn a_push_integrates_twice_in_both_arithmetics() {
        // At rest 3 s, then 1 m/s² along x for 0.5 s: v = 0.5 m/s, d ≈ 0.1275 m
        // (Euler steps), less the 1 % of the push's first reading that the
        // gravity low-pass takes before it knows the device moves.
        let g = 16384.0;
        let push_lsb = g / STANDARD_GRAVITY_MPS2;
        let fixed_world = |v: [f32; 3]| v.map(|c| (c * 16384.0).round() as i32);
        let mut fixed = Translation::<Fixed>::default();
        let fixed_gains = TranslationGains::new(&config());
        push(&mut fixed, &fixed_gains, fixed_world([0.0, 0.0, g]), 300);
        push(
            &mut fixed,
            &fixed_gains,
            fixed_world([push_lsb, 0.0, g]),
            50,
        );
        let mut float = Translation::<Float>::default();
        let float_gains = TranslationGains::new(&config());
        push(&mut float, &float_gains, [0.0, 0.0, g], 300);
        push(&mut float, &float_gains, [push_lsb, 0.0, g], 50);
        for (v, d) in [
            (
                Fixed::velocity_f32(fixed.velocity(), 16384),
                Fixed::displacement_f32(fixed.displacement(), 16384),
            ),
            (*float.velocity(), *float.displacement()),
        ] {
            assert!((v[0] - 0.5 * 0.99).abs() < 1e-3, "{v:?}");
            assert!((d[0] - 0.1275 * 0.99).abs() < 2e-3, "{d:?}");
            assert!(v[1].abs() < 1e-4 && v[2].abs() < 1e-4);
        }
    }

    #[test]
    fn the_frame_offset_turns_the_reading_back() {
        // An offset of 0.01 rad about x turns 1 g on z into 0.01 g on y.
        let mut back = [0.0, 0.0, 1.0];
        Float::turn_back(&mut back, &[0.01, 0.0]);
        assert!((back[1] - 0.01).abs() < 1e-6);
        let mut fixed = [0, 0, 16384 << 14];
        Fixed::turn_back(&mut fixed, &[(0.01 * (1u32 << 30) as f32) as i32, 0]);
        assert!(
            (fixed[1] as f32 / (16384 << 14) as f32 - 0.01).abs() < 1e-4,
            "{fixed:?}"
        );
    }

    #[test]
    fn thresholds_are_in_lsb() {
        // 250 mm/s² at 16 384 LSB/g: 417.7 LSB, 6683 sixteenths.
        assert_eq!(Fixed::threshold(250, 16384), 6683 * 6683);
        // The exact rounding of 16·mm·LSB/9807, squared and saturated, over
        // the whole range of both.
        for mm_s2 in (0..=u16::MAX).step_by(97) {
            for lsb_per_g in [1, 2048, 4096, 8192, 16384, u16::MAX] {
                let sixteenths = (16 * u64::from(mm_s2) * u64::from(lsb_per_g) + 4903) / 9807;
                let squared = (sixteenths * sixteenths).min(u64::from(u32::MAX)) as u32;
                assert_eq!(
                    Fixed::threshold(mm_s2, lsb_per_g),
                    squared,
                    "{mm_s2} {lsb_per_g}"
                );
            }
        }
        assert!((Float::threshold(250, 16384) - 417.68 * 417.68).abs() < 10.0);
    }
}
