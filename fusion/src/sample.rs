//! Sample types: the raw 14-byte MPU-6050 burst and the timestamped sample in
//! physical units that every stage consumes.

use crate::scalar::Scalar;
use crate::units::{AccelRange, GyroRange};
use crate::vector::Vec3;

/// Largest angular rate accepted, °/s. Beyond any MPU-6050 range (±2000 °/s);
/// larger or non-finite inputs are clamped (see [`ImuSample::sanitized`]).
pub const MAX_RATE_DPS: f32 = 4000.0;
/// Largest specific force accepted, g. Beyond any MPU-6050 range (±16 g).
pub const MAX_ACCEL_G: f32 = 32.0;

/// One reading in physical units with its timestamp.
///
/// Axes are the sensor's body axes. `accel_g` is specific force: +1 g on the axis
/// that points up at rest.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ImuSample<S> {
    /// Timestamp in microseconds. It may wrap around `u32::MAX` (every 71.6
    /// minutes); only differences between consecutive samples are used.
    pub t_us: u32,
    /// Angular rate, °/s.
    pub gyro_dps: Vec3<S>,
    /// Specific force, g.
    pub accel_g: Vec3<S>,
}

impl<S: Scalar> ImuSample<S> {
    /// Builds a sample from its parts.
    pub fn new(t_us: u32, gyro_dps: Vec3<S>, accel_g: Vec3<S>) -> Self {
        Self {
            t_us,
            gyro_dps,
            accel_g,
        }
    }

    /// The sample with every component limited to ±[`MAX_RATE_DPS`] and
    /// ±[`MAX_ACCEL_G`]. For `f32`, a NaN component becomes zero and ±∞ the
    /// limit, so no stage ever sees a non-finite value.
    #[inline(never)]
    pub fn sanitized(self) -> Self {
        let finite = |c: S| if c.is_nan() { S::ZERO } else { c };
        Self {
            t_us: self.t_us,
            gyro_dps: self
                .gyro_dps
                .map(finite)
                .clamp_components(S::constant(MAX_RATE_DPS)),
            accel_g: self
                .accel_g
                .map(finite)
                .clamp_components(S::constant(MAX_ACCEL_G)),
        }
    }
}

/// The full-scale configuration needed to turn LSB into physical units.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SensorScale {
    /// Gyroscope range.
    pub gyro: GyroRange,
    /// Accelerometer range.
    pub accel: AccelRange,
}

/// Register 0x3B onward as read in one 14-byte burst: accelerometer xyz,
/// temperature, gyroscope xyz, each a big-endian `i16` in LSB.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RawSample {
    /// ACCEL_XOUT, ACCEL_YOUT, ACCEL_ZOUT.
    pub accel_lsb: [i16; 3],
    /// TEMP_OUT.
    pub temperature_lsb: i16,
    /// GYRO_XOUT, GYRO_YOUT, GYRO_ZOUT.
    pub gyro_lsb: [i16; 3],
}

impl RawSample {
    /// Length of the burst read starting at ACCEL_XOUT_H (0x3B).
    pub const BURST_LEN: usize = 14;

    /// Decodes the 14-byte burst.
    pub fn from_burst(bytes: &[u8; Self::BURST_LEN]) -> Self {
        let word = |i: usize| i16::from_be_bytes([bytes[2 * i], bytes[2 * i + 1]]);
        Self {
            accel_lsb: [word(0), word(1), word(2)],
            temperature_lsb: word(3),
            gyro_lsb: [word(4), word(5), word(6)],
        }
    }

    /// Encodes the sample as the sensor sends it (the inverse of [`from_burst`](Self::from_burst)).
    pub fn to_burst(&self) -> [u8; Self::BURST_LEN] {
        let words = [
            self.accel_lsb[0],
            self.accel_lsb[1],
            self.accel_lsb[2],
            self.temperature_lsb,
            self.gyro_lsb[0],
            self.gyro_lsb[1],
            self.gyro_lsb[2],
        ];
        let mut bytes = [0u8; Self::BURST_LEN];
        for (chunk, word) in bytes.chunks_exact_mut(2).zip(words) {
            chunk.copy_from_slice(&word.to_be_bytes());
        }
        bytes
    }

    /// Converts to physical units (thesis 2.2.1: divide by the sensitivity of the
    /// selected full scale).
    #[inline(never)]
    pub fn to_imu_sample<S: Scalar>(&self, t_us: u32, scale: SensorScale) -> ImuSample<S> {
        // No quotient (see `Scalar::from_ratio` for fixed point): the
        // accelerometer's sensitivity is a power of two (16384 LSB/g, beyond
        // the fixed-point formats, is 2¹⁴), so its conversion is an exact
        // shift, and the gyroscope's a shift and a product by a fine
        // constant (see `GyroRange::dps_per_lsb`).
        let (gyro_shift, gyro_factor) = scale.gyro.dps_per_lsb::<S>();
        let accel_lsb_per_g = scale.accel.lsb_per_g_int();
        let convert = |lsb: [i16; 3], denominator: i32| {
            Vec3::from_array(lsb.map(|v| S::from_ratio(i32::from(v), denominator)))
        };
        ImuSample::new(
            t_us,
            convert(self.gyro_lsb, 1 << gyro_shift).scale_fine(gyro_factor),
            convert(self.accel_lsb, accel_lsb_per_g),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixed::I12F20;

    #[test]
    fn burst_round_trips_and_is_big_endian() {
        let raw = RawSample {
            accel_lsb: [16384, -1, 0x1234],
            temperature_lsb: -340,
            gyro_lsb: [131, i16::MIN, i16::MAX],
        };
        let bytes = raw.to_burst();
        assert_eq!(&bytes[0..2], &[0x40, 0x00]);
        assert_eq!(&bytes[4..6], &[0x12, 0x34]);
        assert_eq!(RawSample::from_burst(&bytes), raw);
    }

    #[test]
    fn conversion_uses_the_selected_full_scale() {
        let raw = RawSample {
            accel_lsb: [16384, -8192, 4096],
            temperature_lsb: 0,
            gyro_lsb: [131, -655, 1640],
        };
        let default: ImuSample<f32> = raw.to_imu_sample(7, SensorScale::default());
        assert_eq!(default.t_us, 7);
        assert_eq!(default.accel_g, Vec3::new(1.0, -0.5, 0.25));
        assert!((default.gyro_dps.x - 1.0).abs() < 1e-6);
        let wide: ImuSample<f32> = raw.to_imu_sample(
            0,
            SensorScale {
                gyro: GyroRange::Dps2000,
                accel: AccelRange::G16,
            },
        );
        assert_eq!(wide.accel_g.x, 8.0);
        assert!((wide.gyro_dps.z - 100.0).abs() < 1e-4);
        // The same in fixed point, where 16384 LSB/g is beyond the format.
        let fixed: ImuSample<I12F20> = raw.to_imu_sample(7, SensorScale::default());
        assert_eq!(fixed.accel_g, Vec3::from_f32(1.0, -0.5, 0.25));
        assert!((fixed.gyro_dps.x - I12F20::ONE).abs().raw() <= 4);
        assert!((fixed.gyro_dps.z.to_f32() - 1640.0 / 131.0).abs() < 1e-6);
    }

    #[test]
    fn sanitizing_removes_non_finite_values() {
        let sample = ImuSample::new(
            0,
            Vec3::new(f32::NAN, f32::INFINITY, -1e30),
            Vec3::new(0.5, f32::NEG_INFINITY, f32::NAN),
        )
        .sanitized();
        assert_eq!(sample.gyro_dps, Vec3::new(0.0, MAX_RATE_DPS, -MAX_RATE_DPS));
        assert_eq!(sample.accel_g, Vec3::new(0.5, -MAX_ACCEL_G, 0.0));
    }
}
