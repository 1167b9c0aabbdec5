//! The records of the on-chip pipeline check (`firmware-avr`'s
//! `pipeline-bench` binary): the host configures a `Pipeline<I12F20>` on the
//! chip, sends raw samples one at a time, and gets back what the chip
//! computed and how many CPU cycles it took. The host waits for each answer
//! before it sends the next sample, so nothing is lost and no framing is
//! needed beyond a leading type byte. Little-endian.
//!
//! | record | bytes |
//! |---|---|
//! | configure (host → chip; the first one after boot counts) | `0xC1`, estimator code ([`Estimator`]), [`flags`] |
//! | ready (chip → host) | `0xC2` |
//! | sample (host → chip) | `0x5A`, `t_us` u32, the sensor's 14-byte burst |
//! | result (chip → host) | `0xA5`, then [`ChipResult`]'s fields in order |
//! | status request (host → chip) | `0x57` |
//! | status (chip → host) | `0x58`, static RAM u16, peak stack u16 (bytes) |

use crate::frame::{flags, Estimator};
use fusion::{EulerAngles, PipelineConfig, PipelineOutput, Scalar, Vec3, I12F20, I3F29};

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
pub const CONFIGURE_LEN: usize = 3;
/// Length of a sample record.
pub const SAMPLE_LEN: usize = 1 + 4 + fusion::RawSample::BURST_LEN;
/// Length of a result record.
pub const RESULT_LEN: usize = 1 + 4 + 4 + 4 * 4 + 3 * 4 * 2 + 1 + 1;
/// Length of a status record.
pub const STATUS_LEN: usize = 5;

/// The pipeline configuration a configure record asks for: the default one
/// with the given estimator and the [`flags`] bits for average subtraction,
/// median, average smoothing and noise gate.
pub fn pipeline_config(estimator: Estimator, flag_bits: u8) -> PipelineConfig {
    PipelineConfig {
        estimator: estimator.into(),
        subtract_average: flag_bits & flags::SUBTRACT_AVERAGE != 0,
        median: flag_bits & flags::MEDIAN != 0,
        average: flag_bits & flags::AVERAGE != 0,
        noise_gate: flag_bits & flags::NOISE_GATE != 0,
        ..PipelineConfig::default()
    }
}

/// What the chip computed for one sample, in the fixed-point formats'
/// raw units (`I3F29` for the quaternion, `I12F20` for the rest).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ChipResult {
    /// CPU cycles of the conversion from LSB and `Pipeline::update`.
    pub update_cycles: u32,
    /// CPU cycles of the Euler angles of the orientation.
    pub euler_cycles: u32,
    /// Orientation w, x, y, z.
    pub quaternion: [i32; 4],
    /// Roll, pitch, yaw, degrees.
    pub euler_deg: [i32; 3],
    /// Displacement, m.
    pub displacement_m: [i32; 3],
    /// Direction code ([`crate::direction_code`]).
    pub direction: u8,
    /// 1 while calibrating.
    pub calibrating: u8,
}

impl ChipResult {
    /// The result of `output`, whose Euler angles are `euler`, with the
    /// cycles it took (the chip fills them in; the host's are zero).
    pub fn from_output(
        output: &PipelineOutput<I12F20>,
        euler: &EulerAngles<I12F20>,
        update_cycles: u32,
        euler_cycles: u32,
    ) -> Self {
        let q = output.orientation;
        let d: Vec3<I12F20> = output.displacement_m;
        Self {
            update_cycles,
            euler_cycles,
            quaternion: [q.w.raw(), q.x.raw(), q.y.raw(), q.z.raw()],
            euler_deg: [
                euler.roll_deg.raw(),
                euler.pitch_deg.raw(),
                euler.yaw_deg.raw(),
            ],
            displacement_m: [d.x.raw(), d.y.raw(), d.z.raw()],
            direction: crate::direction_code(output.direction),
            calibrating: u8::from(output.calibrating),
        }
    }

    /// The same result with its cycle counts zeroed, to compare what was
    /// computed (a host result has none).
    pub fn untimed(self) -> Self {
        Self {
            update_cycles: 0,
            euler_cycles: 0,
            ..self
        }
    }

    /// The result record. Index loops: the chip's build (`opt-level = "z"`)
    /// would call an iterator adapter for every word.
    pub fn encode(&self) -> [u8; RESULT_LEN] {
        let [q0, q1, q2, q3] = self.quaternion;
        let [e0, e1, e2] = self.euler_deg;
        let [d0, d1, d2] = self.displacement_m;
        let words = [
            self.update_cycles,
            self.euler_cycles,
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
            euler_cycles: word(1),
            quaternion: [word(2), word(3), word(4), word(5)].map(|w| w as i32),
            euler_deg: words(6),
            displacement_m: words(9),
            direction: record[RESULT_LEN - 2],
            calibrating: record[RESULT_LEN - 1],
        })
    }
}

/// A sample record.
pub fn encode_sample(t_us: u32, burst: &[u8; fusion::RawSample::BURST_LEN]) -> [u8; SAMPLE_LEN] {
    let mut out = [0u8; SAMPLE_LEN];
    out[0] = SAMPLE;
    out[1..5].copy_from_slice(&t_us.to_le_bytes());
    out[5..].copy_from_slice(burst);
    out
}

/// The time and burst of a sample record's body (the bytes after its type
/// byte).
pub fn decode_sample(body: &[u8; SAMPLE_LEN - 1]) -> (u32, [u8; fusion::RawSample::BURST_LEN]) {
    let t_us = u32::from_le_bytes([body[0], body[1], body[2], body[3]]);
    let mut burst = [0u8; fusion::RawSample::BURST_LEN];
    burst.copy_from_slice(&body[4..]);
    (t_us, burst)
}

/// A digest of the fixed-point primitives over `count` inputs (pairs of edge
/// values, then pseudo-random words of every magnitude): products
/// in both formats, quotients, square roots, `atan2`, `f32` conversions and
/// seconds to microseconds, each folded into one word. On the AVR these run
/// hand-written code; the chip's digest (firmware-avr's `arith-check`) must
/// equal the host's, which runs the portable code.
pub fn arithmetic_digest(count: u16) -> [u32; 7] {
    // The ends of the range and the powers of two where products of either
    // format start to saturate, every pair of them.
    const EDGES: [i32; 16] = [
        0,
        1,
        -1,
        2,
        i32::MAX,
        i32::MIN,
        i32::MIN + 1,
        0x8000,
        1 << 21,
        -(1 << 21),
        1 << 26,
        1 << 29,
        -(1 << 29),
        1 << 30,
        -(1 << 30),
        (1 << 30) + (1 << 29),
    ];
    let mut state = 0x2545_f491u32;
    let mut random = move || {
        state ^= state << 13;
        state ^= state >> 17;
        state ^= state << 5;
        state
    };
    let mut digest = [0u32; 7];
    for i in 0..count {
        let (x, y) = (random(), random());
        let pair = usize::from(i);
        let (a, b) = match EDGES.get(pair / EDGES.len()) {
            Some(&edge) => (edge, EDGES[pair % EDGES.len()]),
            // Both magnitudes vary, so small words are covered as well as large.
            None => ((x as i32) >> (y >> 27), (y as i32) >> (x >> 27)),
        };
        let (coarse_a, coarse_b) = (I12F20::from_raw(a), I12F20::from_raw(b));
        let (fine_a, fine_b) = (I3F29::from_raw(a), I3F29::from_raw(b));
        let words = [
            (coarse_a * coarse_b).raw(),
            (fine_a * fine_b).raw(),
            (coarse_a / coarse_b).raw(),
            coarse_a.sqrt().raw() ^ fine_a.sqrt().raw(),
            fine_a.atan2(fine_b).raw(),
            I12F20::from_f32(f32::from_bits(x)).raw(),
            fusion::fixed::micros_from_seconds(f32::from_bits(0x3000_0000 + (y >> 4))) as i32,
        ];
        for (sum, word) in digest.iter_mut().zip(words) {
            *sum = sum.wrapping_mul(31).wrapping_add(word as u32);
        }
    }
    digest
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn results_round_trip() {
        let result = ChipResult {
            update_cycles: 12_345,
            euler_cycles: 7,
            quaternion: [1 << 29, -1, i32::MIN, i32::MAX],
            euler_deg: [1, -2, 3],
            displacement_m: [7, -8, 9],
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
    fn configuration_follows_the_flags() {
        let all = flags::SUBTRACT_AVERAGE | flags::MEDIAN | flags::AVERAGE | flags::NOISE_GATE;
        let config = pipeline_config(Estimator::Complementary2, all);
        assert_eq!(config.estimator, fusion::EstimatorKind::Complementary2);
        assert!(config.subtract_average && config.median && config.average && config.noise_gate);
        let plain = pipeline_config(Estimator::Kalman, 0);
        assert!(!plain.subtract_average && !plain.median && !plain.average && !plain.noise_gate);
    }
}
