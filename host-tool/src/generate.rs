//! `host-tool generate`: a deterministic MPU-6050-like recording, with ground
//! truth, from a motion script.
//!
//! A script has one command per line (`#` starts a comment). Settings first,
//! each optional:
//!
//! | setting | meaning | default |
//! |---|---|---|
//! | `rate_hz N` | sample rate | 200 |
//! | `gyro_fs_dps N` | gyro full scale (250, 500, 1000, 2000) | 250 |
//! | `accel_fs_g N` | accel full scale (2, 4, 8, 16) | 2 |
//! | `bandwidth_hz N` | DLPF bandwidth the noise is integrated over | 44 |
//! | `seed N` | random seed | 1 |
//! | `gyro_noise_dps_rthz X` | gyro noise density, °/s/√Hz (datasheet) | 0.005 |
//! | `accel_noise_g_rthz X` | accel noise density, g/√Hz (datasheet) | 0.0004 |
//! | `gyro_bias_dps X` | σ of the turn-on gyro bias per axis, °/s | 1.0 |
//! | `accel_offset_g X` | σ of the turn-on accel offset per axis, g | 0.02 |
//! | `gyro_bias_walk_dps_rts X` | gyro bias random walk, °/s/√s | 0.0003 |
//! | `accel_bias_walk_g_rts X` | accel bias random walk, g/√s | 0.00002 |
//! | `tilt AXIS DEG` | the board starts turned DEG about the body axis (x, y, z), as on a wedge; repeatable, applied in order | level |
//!
//! Then the motion, in order, starting at the origin:
//!
//! | command | motion |
//! |---|---|
//! | `rest S` | still for S seconds |
//! | `rotate AXIS DEG S` | turn DEG degrees about the body axis (x, y, z) in S seconds, smooth rate profile |
//! | `move AXIS M S` | travel M metres along the world axis (x east, y north, z up) in S seconds, smooth velocity profile |
//! | `wobble S PEAK_DPS` | random smooth rotation about all axes for S seconds, rates up to about PEAK_DPS |
//! | `vibrate S ACCEL_G FREQ_HZ` | shaken at FREQ_HZ with ACCEL_G peak acceleration (and 2 °/s of angular jitter), whole periods |
//!
//! Sensor model: white noise of σ = density·√bandwidth per sample, a turn-on
//! bias and offset drawn once, a bias random walk, 16-bit quantisation at the
//! configured full scale and clipping at its limits. The DLPF's attenuation of
//! the motion itself is not modelled (the motions are far below its cutoff).
//! Everything is computed in f64 with the pure-Rust `libm`, so the output is
//! the same on every platform.

use crate::fixture::{Fixture, FixtureRow};
use fusion::translation::STANDARD_GRAVITY_MPS2;
use mpu6050::{AccelRange, GyroRange};
use std::f64::consts::PI;
use std::fmt;

/// Why a script was refused.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ScriptError {
    /// 1-based line of the script.
    pub line: usize,
    /// What is wrong.
    pub reason: String,
}

impl fmt::Display for ScriptError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "line {}: {}", self.line, self.reason)
    }
}

impl std::error::Error for ScriptError {}

/// The sensor and sampling parameters of a script.
#[derive(Clone, Debug, PartialEq)]
pub struct SensorModel {
    /// Sample rate, Hz.
    pub rate_hz: f64,
    /// Gyro range.
    pub gyro_range: GyroRange,
    /// Accel range.
    pub accel_range: AccelRange,
    /// Noise bandwidth, Hz.
    pub bandwidth_hz: f64,
    /// Random seed.
    pub seed: u64,
    /// Gyro noise density, °/s/√Hz.
    pub gyro_noise_dps_rthz: f64,
    /// Accel noise density, g/√Hz.
    pub accel_noise_g_rthz: f64,
    /// σ of the turn-on gyro bias, °/s.
    pub gyro_bias_dps: f64,
    /// σ of the turn-on accel offset, g.
    pub accel_offset_g: f64,
    /// Gyro bias random walk, °/s/√s.
    pub gyro_bias_walk_dps_rts: f64,
    /// Accel bias random walk, g/√s.
    pub accel_bias_walk_g_rts: f64,
    /// Orientation at the start, body → world (w first): level unless the
    /// script tilts it.
    pub start_orientation: [f64; 4],
}

impl Default for SensorModel {
    fn default() -> Self {
        Self {
            rate_hz: 200.0,
            gyro_range: GyroRange::Dps250,
            accel_range: AccelRange::G2,
            bandwidth_hz: 44.0,
            seed: 1,
            gyro_noise_dps_rthz: 0.005,
            accel_noise_g_rthz: 0.0004,
            gyro_bias_dps: 1.0,
            accel_offset_g: 0.02,
            gyro_bias_walk_dps_rts: 0.0003,
            accel_bias_walk_g_rts: 0.00002,
            start_orientation: [1.0, 0.0, 0.0, 0.0],
        }
    }
}

/// One motion segment.
#[derive(Clone, Debug, PartialEq)]
enum Segment {
    Rest,
    Rotate {
        axis: usize,
        angle_deg: f64,
    },
    Move {
        axis: usize,
        distance_m: f64,
    },
    /// Per axis, three (amplitude °/s, frequency Hz, phase rad) terms.
    Wobble {
        terms: [[(f64, f64, f64); 3]; 3],
    },
    Vibrate {
        accel_g: f64,
        freq_hz: f64,
    },
}

/// A parsed script: the sensor model and the timed segments.
#[derive(Clone, Debug, PartialEq)]
pub struct Script {
    /// Sensor and sampling parameters.
    pub sensor: SensorModel,
    segments: Vec<(f64, Segment)>,
}

/// Small deterministic generator (SplitMix64) with Gaussian draws.
struct Random(u64);

impl Random {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in (0, 1].
    fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 1.0) / (1u64 << 53) as f64
    }
    /// Standard normal (Box-Muller).
    fn gaussian(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        libm::sqrt(-2.0 * libm::log(u1)) * libm::cos(2.0 * PI * u2)
    }
}

fn axis_index(word: &str) -> Option<usize> {
    match word {
        "x" => Some(0),
        "y" => Some(1),
        "z" => Some(2),
        _ => None,
    }
}

/// Parses a motion script.
pub fn parse_script(text: &str) -> Result<Script, ScriptError> {
    let mut sensor = SensorModel::default();
    let mut segments = Vec::new();
    // Random terms of `wobble` come from their own stream so that changing the
    // sensor noise does not change the motion.
    let mut motion_random: Option<Random> = None;
    for (index, raw) in text.lines().enumerate() {
        let line = index + 1;
        let content = raw.split('#').next().unwrap_or("").trim();
        if content.is_empty() {
            continue;
        }
        let words: Vec<&str> = content.split_whitespace().collect();
        let err = |reason: String| ScriptError { line, reason };
        let number = |i: usize| -> Result<f64, ScriptError> {
            let word = words
                .get(i)
                .ok_or_else(|| err(format!("{} needs {} arguments", words[0], i)))?;
            word.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| err(format!("{word:?} is not a number")))
        };
        let positive = |i: usize| -> Result<f64, ScriptError> {
            let v = number(i)?;
            if v > 0.0 {
                Ok(v)
            } else {
                Err(err(format!("{} must be positive", words[i])))
            }
        };
        let axis = |i: usize| -> Result<usize, ScriptError> {
            words
                .get(i)
                .and_then(|w| axis_index(w))
                .ok_or_else(|| err("axis must be x, y or z".into()))
        };
        const SETTINGS: [&str; 11] = [
            "rate_hz",
            "gyro_fs_dps",
            "accel_fs_g",
            "bandwidth_hz",
            "seed",
            "gyro_noise_dps_rthz",
            "accel_noise_g_rthz",
            "gyro_bias_dps",
            "accel_offset_g",
            "gyro_bias_walk_dps_rts",
            "accel_bias_walk_g_rts",
        ];
        let arity = match words[0] {
            "rest" => 2,
            "wobble" => 3,
            "rotate" | "move" | "vibrate" => 4,
            "tilt" => 3,
            setting if SETTINGS.contains(&setting) => 2,
            other => return Err(err(format!("unknown command {other:?}"))),
        };
        if words.len() != arity {
            return Err(err(format!("{} takes {} argument(s)", words[0], arity - 1)));
        }
        let is_setting = !matches!(words[0], "rest" | "rotate" | "move" | "wobble" | "vibrate");
        if is_setting && !segments.is_empty() {
            return Err(err(format!(
                "setting {} must come before the motion",
                words[0]
            )));
        }
        match words[0] {
            "rate_hz" => sensor.rate_hz = positive(1)?,
            "gyro_fs_dps" => {
                sensor.gyro_range = GyroRange::from_full_scale_dps(number(1)? as u32)
                    .ok_or_else(|| err("gyro_fs_dps must be 250, 500, 1000 or 2000".into()))?
            }
            "accel_fs_g" => {
                sensor.accel_range = AccelRange::from_full_scale_g(number(1)? as u32)
                    .ok_or_else(|| err("accel_fs_g must be 2, 4, 8 or 16".into()))?
            }
            "bandwidth_hz" => sensor.bandwidth_hz = positive(1)?,
            "seed" => sensor.seed = number(1)? as u64,
            "gyro_noise_dps_rthz" => sensor.gyro_noise_dps_rthz = number(1)?.abs(),
            "accel_noise_g_rthz" => sensor.accel_noise_g_rthz = number(1)?.abs(),
            "gyro_bias_dps" => sensor.gyro_bias_dps = number(1)?.abs(),
            "accel_offset_g" => sensor.accel_offset_g = number(1)?.abs(),
            "gyro_bias_walk_dps_rts" => sensor.gyro_bias_walk_dps_rts = number(1)?.abs(),
            "accel_bias_walk_g_rts" => sensor.accel_bias_walk_g_rts = number(1)?.abs(),
            "tilt" => {
                let mut turn = [0.0; 3];
                turn[axis(1)?] = number(2)?.to_radians();
                sensor.start_orientation = normalize(quat_mul(
                    sensor.start_orientation,
                    quat_from_rotation_vector(turn),
                ));
            }
            "rest" => segments.push((positive(1)?, Segment::Rest)),
            "rotate" => segments.push((
                positive(3)?,
                Segment::Rotate {
                    axis: axis(1)?,
                    angle_deg: number(2)?,
                },
            )),
            "move" => segments.push((
                positive(3)?,
                Segment::Move {
                    axis: axis(1)?,
                    distance_m: number(2)?,
                },
            )),
            "wobble" => {
                let duration = positive(1)?;
                let peak = positive(2)?;
                let random = motion_random.get_or_insert(Random(sensor.seed ^ 0x0005_EED0_FA11));
                let mut terms = [[(0.0, 0.0, 0.0); 3]; 3];
                for axis_terms in &mut terms {
                    for term in axis_terms.iter_mut() {
                        // Three terms of up to peak/3 each keep |ω| near `peak`.
                        let amplitude = peak / 3.0 * (0.5 + 0.5 * random.uniform());
                        let frequency = 0.1 + 0.5 * random.uniform();
                        let phase = 2.0 * PI * random.uniform();
                        *term = (amplitude, frequency, phase);
                    }
                }
                segments.push((duration, Segment::Wobble { terms }));
            }
            "vibrate" => {
                let duration = positive(1)?;
                let freq_hz = positive(3)?;
                // Whole periods, so the device ends where it started.
                let periods = (duration * freq_hz).round().max(1.0);
                segments.push((
                    periods / freq_hz,
                    Segment::Vibrate {
                        accel_g: number(2)?,
                        freq_hz,
                    },
                ));
            }
            other => return Err(err(format!("unknown command {other:?}"))),
        }
    }
    if segments.is_empty() {
        return Err(ScriptError {
            line: text.lines().count().max(1),
            reason: "the script has no motion".into(),
        });
    }
    Ok(Script { sensor, segments })
}

/// Smooth 0 → 1 progress with zero rate at both ends: s(u) = u − sin(2πu)/2π.
fn progress_rate(u: f64) -> f64 {
    1.0 - libm::cos(2.0 * PI * u)
}

/// Second derivative of the progress, per unit u².
fn progress_acceleration(u: f64) -> f64 {
    2.0 * PI * libm::sin(2.0 * PI * u)
}

impl Segment {
    /// Body angular rate (°/s) and world acceleration (m/s²) at `tau` seconds
    /// into a segment lasting `duration`.
    fn motion(&self, tau: f64, duration: f64) -> ([f64; 3], [f64; 3]) {
        let u = (tau / duration).clamp(0.0, 1.0);
        let mut rate = [0.0; 3];
        let mut accel = [0.0; 3];
        match *self {
            Segment::Rest => {}
            Segment::Rotate { axis, angle_deg } => {
                rate[axis] = angle_deg / duration * progress_rate(u)
            }
            Segment::Move { axis, distance_m } => {
                accel[axis] = distance_m / (duration * duration) * progress_acceleration(u)
            }
            Segment::Wobble { terms } => {
                let taper = libm::sin(PI * u).powi(2);
                for (r, axis_terms) in rate.iter_mut().zip(terms) {
                    *r = taper
                        * axis_terms
                            .iter()
                            .map(|&(a, f, p)| a * libm::sin(2.0 * PI * f * tau + p))
                            .sum::<f64>();
                }
            }
            Segment::Vibrate { accel_g, freq_hz } => {
                let phase = 2.0 * PI * freq_hz * tau;
                // p = P (1 − cos) / 2 along a fixed tilted direction: a = A cos.
                let a = accel_g * STANDARD_GRAVITY_MPS2 as f64 * libm::cos(phase);
                accel = [0.3 * a, 0.2 * a, a];
                let jitter = 2.0 * libm::sin(phase);
                rate = [jitter, -0.7 * jitter, 0.0];
            }
        }
        (rate, accel)
    }
}

impl Script {
    /// Total duration, s.
    pub fn duration_s(&self) -> f64 {
        self.segments.iter().map(|(d, _)| d).sum()
    }

    /// Body rate and world acceleration at time `t`.
    fn motion_at(&self, t: f64) -> ([f64; 3], [f64; 3]) {
        let mut start = 0.0;
        for (duration, segment) in &self.segments {
            if t < start + duration {
                return segment.motion(t - start, *duration);
            }
            start += duration;
        }
        ([0.0; 3], [0.0; 3])
    }
}

/// Quaternion (w, x, y, z) helpers in f64 for the ground truth.
fn quat_mul(a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
    [
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    ]
}

fn quat_from_rotation_vector(v: [f64; 3]) -> [f64; 4] {
    let angle = libm::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    if angle < 1e-15 {
        return [1.0, 0.0, 0.0, 0.0];
    }
    let s = libm::sin(angle / 2.0) / angle;
    [libm::cos(angle / 2.0), v[0] * s, v[1] * s, v[2] * s]
}

fn normalize(q: [f64; 4]) -> [f64; 4] {
    let n = libm::sqrt(q.iter().map(|c| c * c).sum());
    q.map(|c| c / n)
}

/// World vector into body axes for the body → world rotation `q`.
fn world_to_body(q: [f64; 4], v: [f64; 3]) -> [f64; 3] {
    let conj = [q[0], -q[1], -q[2], -q[3]];
    let r = quat_mul(quat_mul(conj, [0.0, v[0], v[1], v[2]]), q);
    [r[1], r[2], r[3]]
}

/// Truth substeps per sample interval.
const SUBSTEPS: usize = 8;

/// Generates the recording described by `script`.
pub fn generate(script: &Script, name: &str) -> Fixture {
    let sensor = &script.sensor;
    let dt = 1.0 / sensor.rate_hz;
    let samples = (script.duration_s() * sensor.rate_hz).round() as usize + 1;
    let mut noise = Random(sensor.seed);
    let gyro_sigma = sensor.gyro_noise_dps_rthz * libm::sqrt(sensor.bandwidth_hz);
    let accel_sigma = sensor.accel_noise_g_rthz * libm::sqrt(sensor.bandwidth_hz);
    let mut gyro_bias = [0.0; 3].map(|_: f64| sensor.gyro_bias_dps * noise.gaussian());
    let mut accel_bias = [0.0; 3].map(|_: f64| sensor.accel_offset_g * noise.gaussian());
    let gyro_lsb = sensor.gyro_range.lsb_per_dps() as f64;
    let accel_lsb = sensor.accel_range.lsb_per_g() as f64;
    let quantize = |value: f64, lsb_per_unit: f64| {
        libm::round(value * lsb_per_unit).clamp(i16::MIN as f64, i16::MAX as f64) / lsb_per_unit
    };
    let g = STANDARD_GRAVITY_MPS2 as f64;

    let mut q = sensor.start_orientation;
    let mut position = [0.0; 3];
    let mut velocity = [0.0; 3];
    let mut rows = Vec::with_capacity(samples);
    for k in 0..samples {
        let t = k as f64 * dt;
        if k > 0 {
            // Advance the truth from the previous sample with midpoint substeps.
            let h = dt / SUBSTEPS as f64;
            for s in 0..SUBSTEPS {
                let mid = t - dt + (s as f64 + 0.5) * h;
                let (rate, accel) = script.motion_at(mid);
                let angle = rate.map(|r| r.to_radians() * h);
                q = normalize(quat_mul(q, quat_from_rotation_vector(angle)));
                for i in 0..3 {
                    position[i] += velocity[i] * h + 0.5 * accel[i] * h * h;
                    velocity[i] += accel[i] * h;
                }
            }
            let gyro_walk = sensor.gyro_bias_walk_dps_rts * libm::sqrt(dt);
            let accel_walk = sensor.accel_bias_walk_g_rts * libm::sqrt(dt);
            for i in 0..3 {
                gyro_bias[i] += gyro_walk * noise.gaussian();
                accel_bias[i] += accel_walk * noise.gaussian();
            }
        }
        let (rate, accel) = script.motion_at(t);
        let specific_force = world_to_body(q, [accel[0] / g, accel[1] / g, accel[2] / g + 1.0]);
        let gyro_dps: [f64; 3] = std::array::from_fn(|i| {
            quantize(
                rate[i] + gyro_bias[i] + gyro_sigma * noise.gaussian(),
                gyro_lsb,
            )
        });
        let accel_g: [f64; 3] = std::array::from_fn(|i| {
            quantize(
                specific_force[i] + accel_bias[i] + accel_sigma * noise.gaussian(),
                accel_lsb,
            )
        });
        rows.push(FixtureRow {
            t_s: t,
            gyro_dps,
            accel_g,
            truth_orientation: Some(q),
            truth_position_m: Some(position),
            valid: true,
        });
    }
    Fixture {
        metadata: vec![
            ("source".into(), format!("host-tool generate {name}")),
            ("sensor".into(), "simulated MPU-6050".into()),
            ("rate_hz".into(), format!("{}", sensor.rate_hz)),
            (
                "gyro_fs_dps".into(),
                format!("{}", sensor.gyro_range.full_scale_dps()),
            ),
            (
                "accel_fs_g".into(),
                format!("{}", sensor.accel_range.full_scale_g()),
            ),
            ("bandwidth_hz".into(), format!("{}", sensor.bandwidth_hz)),
            ("seed".into(), format!("{}", sensor.seed)),
            ("quaternion".into(), "body to ENU (z up), w first".into()),
        ],
        has_orientation: true,
        has_position: true,
        has_valid: true,
        rows,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quiet(motion: &str) -> String {
        format!(
            "gyro_noise_dps_rthz 0\naccel_noise_g_rthz 0\ngyro_bias_dps 0\naccel_offset_g 0\n\
             gyro_bias_walk_dps_rts 0\naccel_bias_walk_g_rts 0\n{motion}"
        )
    }

    #[test]
    fn a_rotation_reaches_its_angle_and_the_gyro_integrates_to_it() {
        let script = parse_script(&quiet("rest 1\nrotate x 90 2\nrest 1")).unwrap();
        let f = generate(&script, "test");
        assert_eq!(f.rows.len(), 801);
        let last = f.rows.last().unwrap();
        let q = last.truth_orientation.unwrap();
        assert!((q[0] - (PI / 4.0).cos()).abs() < 1e-9 && (q[1] - (PI / 4.0).sin()).abs() < 1e-9);
        let integrated: f64 = f.rows.iter().map(|r| r.gyro_dps[0] / 200.0).sum();
        assert!((integrated - 90.0).abs() < 0.05, "{integrated}");
        // Rolled 90° about x: gravity on +y.
        assert!((last.accel_g[1] - 1.0).abs() < 1e-3 && last.accel_g[2].abs() < 1e-3);
    }

    #[test]
    fn a_tilted_start_rests_on_its_wedge() {
        let script = parse_script(&quiet("tilt x 30\nrest 1")).unwrap();
        let f = generate(&script, "test");
        for row in [&f.rows[0], f.rows.last().unwrap()] {
            let q = row.truth_orientation.unwrap();
            assert!(
                (q[0] - (PI / 12.0).cos()).abs() < 1e-9 && (q[1] - (PI / 12.0).sin()).abs() < 1e-9
            );
            // Rolled 30° about x: gravity half on +y, the rest on +z.
            assert!((row.accel_g[1] - 0.5).abs() < 1e-3, "{:?}", row.accel_g);
            assert!((row.accel_g[2] - 0.75f64.sqrt()).abs() < 1e-3);
        }
        assert!(parse_script("rest 1\ntilt x 30").is_err(), "a setting");
    }

    #[test]
    fn a_move_travels_its_distance_and_stops() {
        let script = parse_script(&quiet("rest 1\nmove y -0.5 1.5\nrest 1")).unwrap();
        let f = generate(&script, "test");
        let p = f.rows.last().unwrap().truth_position_m.unwrap();
        assert!((p[1] + 0.5).abs() < 1e-6 && p[0].abs() < 1e-12, "{p:?}");
    }

    #[test]
    fn quantisation_and_clipping_follow_the_full_scale() {
        let script = parse_script(&quiet("rotate z 900 2")).unwrap(); // peaks at 900 °/s
        let f = generate(&script, "test");
        let peak = f.rows.iter().map(|r| r.gyro_dps[2]).fold(0.0, f64::max);
        assert!((peak - 32767.0 / 131.0).abs() < 1e-9, "{peak}");
        for row in &f.rows {
            let lsb = row.accel_g[2] * 16384.0;
            assert!((lsb - lsb.round()).abs() < 1e-9);
        }
    }

    #[test]
    fn the_same_script_gives_the_same_recording() {
        let script = parse_script("seed 7\nrest 0.5\nwobble 1 50").unwrap();
        assert_eq!(generate(&script, "a"), generate(&script, "a"));
        let other = parse_script("seed 8\nrest 0.5\nwobble 1 50").unwrap();
        assert_ne!(generate(&script, "a").rows, generate(&other, "a").rows);
    }

    #[test]
    fn bad_scripts_are_refused_with_their_line() {
        let e = parse_script("rest 1\nrotate w 90 1").unwrap_err();
        assert_eq!((e.line, e.reason.as_str()), (2, "axis must be x, y or z"));
        assert_eq!(parse_script("rest 1\nrate_hz 100").unwrap_err().line, 2);
        assert!(parse_script("rest -1")
            .unwrap_err()
            .reason
            .contains("positive"));
        assert!(parse_script("spin 3")
            .unwrap_err()
            .reason
            .contains("unknown"));
        assert!(parse_script("rate_hz 100")
            .unwrap_err()
            .reason
            .contains("no motion"));
        assert!(parse_script("rotate x 90")
            .unwrap_err()
            .reason
            .contains("takes 3"));
        assert!(parse_script("gyro_fs_dps 300\nrest 1").is_err());
    }
}
