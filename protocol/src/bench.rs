//! The records of the on-chip pipeline check (`firmware-avr`'s
//! `pipeline-bench` binary): the host configures a fixed-point pipeline on
//! the chip, sends readings one at a time, and gets back what the chip
//! computed and how many CPU cycles it took. The host waits for each answer
//! before it sends the next reading, so nothing is lost and no framing is
//! needed beyond a leading type byte. Little-endian.
//!
//! | record | bytes |
//! |---|---|
//! | configure (host → chip; the first one after boot counts) | `0xC1`, estimator code ([`EstimatorKind::code`]), [`flags`], rate u16 (Hz), the pipeline's constants for that rate ([`Constants::to_bytes`], derived by the host: the chip never derives them) |
//! | ready (chip → host) | `0xC2` |
//! | sample (host → chip) | `0x5A`, `t_us` u32, the sensor's 14-byte burst |
//! | result (chip → host) | `0xA5`, then [`ChipResult`]'s fields in order |
//! | status request (host → chip) | `0x57` |
//! | status (chip → host) | `0x58`, static RAM u16, peak stack u16, pipeline state u16 (bytes) |

use crate::frame::flags;
use fusion::attitude::Attitude;
use fusion::average::Average2;
use fusion::fixed::angle::atan2;
use fusion::fixed::gain::Factor;
use fusion::fixed::product::{mul, mul_hi, mul_hi_signed, mul_su, round_carrying, shr_round, umul};
use fusion::fixed::root::{inverse_sqrt, root_of_ratio, sqrt};
use fusion::median::Median3;
use fusion::pipeline::Constants;
use fusion::{EstimatorKind, Fixed, Pipeline, PipelineConfig};
use mpu6050::RawSample;

/// Type byte: configure a new pipeline.
pub const CONFIGURE: u8 = 0xC1;
/// Type byte: the pipeline is configured.
pub const READY: u8 = 0xC2;
/// Type byte: one sample.
pub const SAMPLE: u8 = 0x5A;
/// Type byte: the result of one sample.
pub const RESULT: u8 = 0xA5;
/// Type byte: ask for the RAM use.
pub const STATUS_REQUEST: u8 = 0x57;
/// Type byte: the RAM use.
pub const STATUS: u8 = 0x58;

/// Length of a configure record.
pub const CONFIGURE_LEN: usize = 5 + Constants::<Fixed>::BYTES;
/// Length of a sample record.
pub const SAMPLE_LEN: usize = 1 + 4 + RawSample::BURST_LEN;
/// Length of a result record.
pub const RESULT_LEN: usize = 1 + 4 + 4 + 4 * 4 + 3 * 4 * 2 + 1 + 1;
/// Length of a status record.
pub const STATUS_LEN: usize = 7;

/// The pipeline configuration a configure record asks for: the default one
/// with the given estimator, rate and the [`flags`] bits for average
/// subtraction, a level device, median, average smoothing and noise gate.
pub fn pipeline_config(estimator: EstimatorKind, flag_bits: u8, rate_hz: u16) -> PipelineConfig {
    PipelineConfig {
        estimator,
        rate_hz,
        subtract_average: flag_bits & flags::SUBTRACT_AVERAGE != 0,
        assume_level: flag_bits & flags::LEVEL != 0,
        median: flag_bits & flags::MEDIAN != 0,
        average: flag_bits & flags::AVERAGE != 0,
        noise_gate: flag_bits & flags::NOISE_GATE != 0,
        ..PipelineConfig::default()
    }
}

/// A configure record, with the constants of its configuration.
pub fn encode_configure(
    estimator: EstimatorKind,
    flag_bits: u8,
    rate_hz: u16,
) -> [u8; CONFIGURE_LEN] {
    let constants = Constants::<Fixed>::new(&pipeline_config(estimator, flag_bits, rate_hz));
    let mut record = [0; CONFIGURE_LEN];
    let [r0, r1] = rate_hz.to_le_bytes();
    record[..5].copy_from_slice(&[CONFIGURE, estimator.code(), flag_bits, r0, r1]);
    record[5..].copy_from_slice(&constants.to_bytes());
    record
}

/// The configuration of a configure record's body (the bytes after its
/// type byte), with its constants; the default estimator for an unknown
/// code. The chip's pipeline takes the estimator and the switches from the
/// configuration and everything else from the constants (the rate in the
/// record is what the host derived them for; nothing on the chip checks
/// that they agree).
pub fn decode_configure(body: &[u8; CONFIGURE_LEN - 1]) -> (PipelineConfig, Constants<Fixed>) {
    let estimator = EstimatorKind::from_code(body[0]).unwrap_or_default();
    let config = pipeline_config(estimator, body[1], u16::from_le_bytes([body[2], body[3]]));
    let mut constants = [0; Constants::<Fixed>::BYTES];
    constants.copy_from_slice(&body[4..]);
    (config, Constants::from_bytes(&constants))
}

/// What the chip computed for one sample, in the fixed-point pipeline's
/// units: the quaternion in 2⁻³⁰, the Euler angles in millidegrees, the
/// displacement in 2⁻²⁰ m.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ChipResult {
    /// CPU cycles of `Pipeline::update`.
    pub update_cycles: u32,
    /// CPU cycles of the output: the orientation and its Euler angles.
    pub output_cycles: u32,
    /// Orientation w, x, y, z.
    pub quaternion: [i32; 4],
    /// Roll, pitch, yaw.
    pub euler_mdeg: [i32; 3],
    /// Displacement.
    pub displacement: [i32; 3],
    /// Direction code ([`fusion::Direction::code`]).
    pub direction: u8,
    /// 1 while calibrating.
    pub calibrating: u8,
}

impl ChipResult {
    /// The state of `pipeline` after a sample, with its orientation
    /// `quaternion` and Euler angles `euler_mdeg` (computed by the caller,
    /// to time them) and the cycles it took (the chip fills them in; the
    /// host's are zero).
    pub fn of(
        pipeline: &Pipeline<Fixed>,
        quaternion: [i32; 4],
        euler_mdeg: [i32; 3],
        update_cycles: u32,
        output_cycles: u32,
    ) -> Self {
        Self {
            update_cycles,
            output_cycles,
            quaternion,
            euler_mdeg,
            displacement: pipeline.displacement(),
            direction: pipeline.direction().code(),
            calibrating: u8::from(pipeline.is_calibrating()),
        }
    }

    /// What the host's pipeline gives: the same computation, untimed.
    pub fn of_host(pipeline: &Pipeline<Fixed>) -> Self {
        let (quaternion, euler) = pipeline.orientation_and_euler();
        Self::of(
            pipeline,
            quaternion,
            [euler.roll, euler.pitch, euler.yaw],
            0,
            0,
        )
    }

    /// The same result with its cycle counts zeroed, to compare what was
    /// computed (a host result has none).
    pub fn untimed(self) -> Self {
        Self {
            update_cycles: 0,
            output_cycles: 0,
            ..self
        }
    }

    /// The result record. Index loops: the chip's build (`opt-level = "z"`)
    /// would call an iterator adapter for every word.
    pub fn encode(&self) -> [u8; RESULT_LEN] {
        let [q0, q1, q2, q3] = self.quaternion;
        let [e0, e1, e2] = self.euler_mdeg;
        let [d0, d1, d2] = self.displacement;
        let words = [
            self.update_cycles,
            self.output_cycles,
            q0 as u32,
            q1 as u32,
            q2 as u32,
            q3 as u32,
            e0 as u32,
            e1 as u32,
            e2 as u32,
            d0 as u32,
            d1 as u32,
            d2 as u32,
        ];
        let mut out = [0u8; RESULT_LEN];
        out[0] = RESULT;
        let mut i = 0;
        while i < 4 * words.len() {
            out[1 + i] = words[i / 4].to_le_bytes()[i % 4];
            i += 1;
        }
        out[RESULT_LEN - 2] = self.direction;
        out[RESULT_LEN - 1] = self.calibrating;
        out
    }

    /// Decodes a result record; `None` if its type byte is wrong.
    pub fn decode(record: &[u8; RESULT_LEN]) -> Option<Self> {
        if record[0] != RESULT {
            return None;
        }
        let word = |i: usize| {
            let at = 1 + 4 * i;
            u32::from_le_bytes([record[at], record[at + 1], record[at + 2], record[at + 3]])
        };
        let words =
            |first: usize| [word(first), word(first + 1), word(first + 2)].map(|w| w as i32);
        Some(Self {
            update_cycles: word(0),
            output_cycles: word(1),
            quaternion: [word(2), word(3), word(4), word(5)].map(|w| w as i32),
            euler_mdeg: words(6),
            displacement: words(9),
            direction: record[RESULT_LEN - 2],
            calibrating: record[RESULT_LEN - 1],
        })
    }
}

/// A sample record.
pub fn encode_sample(t_us: u32, burst: &[u8; RawSample::BURST_LEN]) -> [u8; SAMPLE_LEN] {
    let mut out = [0u8; SAMPLE_LEN];
    out[0] = SAMPLE;
    out[1..5].copy_from_slice(&t_us.to_le_bytes());
    out[5..].copy_from_slice(burst);
    out
}

/// The time and burst of a sample record's body (the bytes after its type
/// byte).
pub fn decode_sample(body: &[u8; SAMPLE_LEN - 1]) -> (u32, [u8; RawSample::BURST_LEN]) {
    let t_us = u32::from_le_bytes([body[0], body[1], body[2], body[3]]);
    let mut burst = [0u8; RawSample::BURST_LEN];
    burst.copy_from_slice(&body[4..]);
    (t_us, burst)
}

/// A digest of the fixed-point primitives over `count` inputs (pairs of
/// edge values, then pseudo-random words of every magnitude): the products,
/// the rounding shift by a run-time count, the carried rounding, square
/// roots, inverse square roots and roots of ratios, `atan2` and
/// millidegrees, constant factors, the tilt quaternion with its Euler
/// angles, the attitude kernels (frame, turn, correction, bias learning),
/// translation's (low-pass, separation, integration, turning back), the
/// gyroscope's step and the smoothing, each folded into one word. On the
/// AVR these run hand-written code; the chip's digest (firmware-avr's
/// `arith-check`) must equal the host's, which runs the portable code. Some
/// calls take literal zeros, so that a compiler that hands a constant zero
/// to the assembly in r1 (the register `mul` overwrites) is caught.
pub fn arithmetic_digest(count: u16) -> [u32; 10] {
    // The ends of the ranges and the powers of two where a carry or a
    // correction changes, every pair of them.
    const EDGES: [i32; 16] = [
        0,
        1,
        -1,
        2,
        i32::MAX,
        i32::MIN,
        i32::MIN + 1,
        0x7fff,
        -0x8000,
        0x8000,
        0xffff,
        1 << 16,
        -(1 << 16),
        1 << 24,
        0x00ff_ff00,
        -0x0100_0001,
    ];
    let mut state = 0x2545_f491u32;
    let mut random = move || {
        state ^= state << 13;
        state ^= state >> 17;
        state ^= state << 5;
        state
    };
    let mut digest = [0u32; 10];
    let mut carry = 0i16;
    let mut frame_carry = <Fixed as Attitude>::Carry::default();
    for i in 0..count {
        let (x, y) = (random(), random());
        let pair = usize::from(i);
        let (a, b) = match EDGES.get(pair / EDGES.len()) {
            Some(&edge) => (edge, EDGES[pair % EDGES.len()]),
            // Both magnitudes vary, so small words are covered as well as large.
            None => ((x as i32) >> (y >> 27), (y as i32) >> (x >> 27)),
        };
        let (a16, b16) = (a as i16, b as i16);
        let factor = Factor::ratio(a.unsigned_abs(), b.unsigned_abs() >> 8);
        let accel = [a16, b16, (a >> 16) as i16];
        let tilt = Fixed::tilt_quaternion(&accel).unwrap_or(Fixed::IDENTITY);
        let euler = Fixed::euler(&tilt);
        let root = inverse_sqrt(a as u32);
        let words = [
            mul(a16, b16) ^ mul(0, b16) ^ mul(a16, 0),
            mul_su(a16, b as u16) as i32
                ^ umul(a as u16, b as u16) as i32
                ^ umul(0, b as u16) as i32,
            mul_hi(a, b as u16)
                ^ mul_hi(0, b as u16)
                ^ mul_hi(a, 0)
                ^ shr_round(a, (x & 31) as u8).rotate_left(7)
                ^ shr_round(b, 0).rotate_left(3),
            mul_hi_signed(a, b16)
                ^ mul_hi_signed(0, b16)
                ^ i32::from(round_carrying::<14>(a >> 1, &mut carry)),
            i32::from(sqrt(a as u32))
                ^ (i32::from(root.mantissa) << 8 | i32::from(root.shift))
                ^ i32::from(root_of_ratio(b as u32 >> (x & 31), (a as u32).max(1))) << 13,
            atan2(a, b) ^ atan2(b >> 9, a >> 3).rotate_left(16),
            i32::from(factor.mantissa) << 8
                | i32::from(factor.shift)
                    ^ factor.times(Factor::ratio(b as u32, 7)).mantissa as i32,
            tilt[0] ^ tilt[1] ^ tilt[2] ^ tilt[3] ^ euler.roll ^ euler.pitch ^ euler.yaw,
            attitude_word(x, y, a, b, &mut frame_carry),
            translation_word(x, y, a, b),
        ];
        for (sum, word) in digest.iter_mut().zip(words) {
            *sum = sum.wrapping_mul(31).wrapping_add(word as u32);
        }
    }
    digest
}

/// The attitude kernels on one input: a quaternion of norm at most one
/// (components within ±½), the frame of it and a reading of any size,
/// turned into the world, the quaternion turned by a step and a
/// correction (with the carries the rounding left), a bias learning from
/// a change, and the tilt errors.
fn attitude_word(x: u32, y: u32, a: i32, b: i32, carry: &mut <Fixed as Attitude>::Carry) -> i32 {
    let q = [a >> 2, b >> 2, (x as i32) >> 2, (y as i32) >> 2];
    let frame = Fixed::frame(&q, carry);
    let accel = [(x >> 16) as i16, y as i16, (a >> 8) as i16];
    let world = Fixed::to_world(&frame, &accel);
    // A step near its limit and a correction of any size (to either
    // side of the rounding's saturation), folded in.
    let mut turned = q;
    let mut step = [a >> 3, b >> 3, (x as i32) >> 3];
    let correction = [b, y as i32];
    Fixed::rotate(&mut turned, &frame, &mut step, Some(&correction), carry);
    let turned = turned.iter().fold(0, |h: i32, &c| h.rotate_left(7) ^ c);
    // A bias learning a change of any size.
    let mut bias = [a >> 2, b >> 2, (x as i32) >> 2];
    let change = [y as i32, a];
    Fixed::learn(&mut bias, &frame, &change, y & 1 != 0);
    let learned = bias.iter().fold(0, |h: i32, &c| h.rotate_left(9) ^ c);
    // The tilt error of that world reading and of one of any size, within
    // a limit of any angle, beyond it, and without one.
    let limit = Fixed::limit((x >> 16) as u16);
    let errors = [
        Fixed::innovation(&world, &accel, Some(&limit)),
        Fixed::innovation(&[a, b, x as i32], &accel, Some(&limit)),
        Fixed::innovation(&[b >> 4, a >> 4, -(y as i32)], &accel, None),
    ];
    let innovated = errors.iter().flatten().fold(0, |h: i32, e| {
        let tilts = [e.error, e.raw, e.learnable];
        tilts.iter().fold(h, |h, t| {
            h.rotate_left(5) ^ (i32::from(t[0]) << 16 | i32::from(t[1]) & 0xffff)
        })
    });
    let carried = carry.digest().rotate_left(13);
    world[0]
        ^ world[1].rotate_left(11)
        ^ world[2].rotate_left(22)
        ^ turned
        ^ learned
        ^ innovated
        ^ carried
}

/// The translation kernels, the gyroscope's step, the smoothing and the
/// quaternion estimator's step and rest on one input: a gain of any whole
/// bytes, readings, states and offsets of any size.
fn translation_word(x: u32, y: u32, a: i32, b: i32) -> i32 {
    use fusion::estimators::quaternion::WorldLowPass;
    use fusion::fixed::gain::Gain;
    use fusion::translation::Motion;
    let mut value = [a >> 2, b >> 2, (x as i32) >> 2];
    let target = [(y as i32) >> 2, a >> 3, b >> 1];
    let gain = Gain {
        mantissa: (x >> 8) as u16,
        bytes: (y & 3) as u8,
    };
    Fixed::low_pass(&mut value, &target, gain);
    let mut linear = value;
    let at_most = Fixed::separate(&mut linear, &target, &(y >> 1));
    let mut velocity = [a, b >> 4, (x as i32) >> 3];
    let mut displacement = [b, a >> 4, y as i32];
    Fixed::integrate(
        &mut velocity,
        &mut displacement,
        &linear,
        (x >> 16) as u16,
        16_384,
        y & 4 != 0,
    );
    let factor = Factor {
        mantissa: y as u16,
        shift: (x % 40) as i8 - 8,
    };
    let step = Fixed::gyro_step(
        &[a >> 8, b >> 8, (x as i32) >> 6],
        &[b >> 6, a >> 6, 0],
        &Fixed::step_scale((y >> 16) as u16, &factor),
    );
    // A world reading of any size (saturating to whole LSB) turned back by
    // an offset of any size.
    let mut turned = [a >> 1, b >> 1, (x as i32) >> 1];
    Fixed::turn_back(&mut turned, &[(y as i32) >> 2, b >> 2]);
    // Four readings of any size through the median and the average (the
    // third and the fourth take the median of three, the fourth of the row
    // the third replaced).
    let mut median = Median3::default();
    let mut average = Average2::default();
    let mut smoothed = [0i32; 3];
    let readings = [
        [a, b, x as i32, y as i32, a >> 16, b >> 16],
        [(x >> 16) as i32, (y >> 16) as i32, b, a, y as i32, x as i32],
        [b, (x >> 8) as i32, a >> 8, (y >> 8) as i32, a, -0x8000],
        [(y >> 4) as i32, a, b >> 4, x as i32, 0x7fff, a >> 20],
    ];
    for reading in readings {
        let mut filtered = reading.map(|channel| channel as i16);
        let mut gyro_q8 = [0; 3];
        median.filter(&mut filtered);
        average.smooth(&mut filtered, &mut gyro_q8);
        for (i, word) in smoothed.iter_mut().enumerate() {
            let pair = i32::from(filtered[i]) << 16 | i32::from(filtered[i + 3] as u16);
            *word = word.rotate_left(3) ^ pair ^ gyro_q8[i];
        }
    }
    // The quaternion estimator's step: a reading and a filtered force of
    // any size (the latter within its 31 bits), for any scale and gain.
    let mut filtered = [a >> 1, (y as i32) >> 1];
    let correction = Fixed::filter(&mut filtered, &[b, a, x as i32], &(x as u16), gain);
    // Its rest: a reading (2⁻⁸ LSB, within 24 bits) against a bias (within
    // 31 bits) of any size, any limit, any shift.
    let gyro = [a >> 8, b >> 8, (y as i32) >> 8];
    let mut bias = [b >> 1, (x as i32) >> 1, a >> 9];
    let still = Fixed::is_still(&gyro, &bias, &((x >> 8) as i32 >> (y & 15)));
    Fixed::follow_rate(&mut bias, &gyro, (y >> 8) as u8 % 24);
    let words = [
        value,
        linear,
        velocity,
        displacement,
        step,
        turned,
        smoothed,
    ];
    words
        .iter()
        .flatten()
        .chain(&filtered)
        .chain(&correction)
        .chain(&bias)
        .fold(i32::from(at_most) ^ i32::from(still) << 1, |h, &w| {
            h.rotate_left(5) ^ w
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn results_round_trip() {
        let result = ChipResult {
            update_cycles: 12_345,
            output_cycles: 7,
            quaternion: [1 << 29, -1, i32::MIN, i32::MAX],
            euler_mdeg: [1, -2, 3],
            displacement: [7, -8, 9],
            direction: 3,
            calibrating: 1,
        };
        let record = result.encode();
        assert_eq!(record[0], RESULT);
        assert_eq!(ChipResult::decode(&record), Some(result));
        let mut wrong = record;
        wrong[0] = SAMPLE;
        assert_eq!(ChipResult::decode(&wrong), None);
    }

    #[test]
    fn samples_round_trip() {
        let burst: [u8; 14] = core::array::from_fn(|i| i as u8 * 17);
        let record = encode_sample(0xdead_beef, &burst);
        assert_eq!(record.len(), SAMPLE_LEN);
        let body: [u8; SAMPLE_LEN - 1] = record[1..].try_into().unwrap();
        assert_eq!(decode_sample(&body), (0xdead_beef, burst));
    }

    #[test]
    fn configuration_follows_the_record() {
        let all = flags::SUBTRACT_AVERAGE
            | flags::MEDIAN
            | flags::AVERAGE
            | flags::NOISE_GATE
            | flags::LEVEL;
        let record = encode_configure(EstimatorKind::Complementary2, all, 285);
        let (config, constants) = decode_configure(&record[1..].try_into().unwrap());
        assert_eq!(constants, Constants::new(&config));
        assert_eq!(config.estimator, EstimatorKind::Complementary2);
        assert_eq!(config.rate_hz, 285);
        assert!(
            config.subtract_average
                && config.median
                && config.average
                && config.noise_gate
                && config.assume_level
        );
        let plain = pipeline_config(EstimatorKind::Kalman, 0, 200);
        assert!(!plain.subtract_average && !plain.median && !plain.average && !plain.noise_gate);
    }
}
