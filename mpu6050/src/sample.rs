//! One sample as the part sends it: the 14 bytes from ACCEL_XOUT_H (0x3B),
//! read in one burst so that the values belong to one instant.

use fusion::Reading;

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
    /// Length of the burst read starting at ACCEL_XOUT_H.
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

    /// Encodes the sample as the sensor sends it (the inverse of
    /// [`from_burst`](Self::from_burst)).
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

    /// The reading the fusion pipeline takes, timestamped `t_us`.
    pub fn reading(&self, t_us: u32) -> Reading {
        Reading {
            t_us,
            gyro: self.gyro_lsb,
            accel: self.accel_lsb,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
        assert_eq!(raw.reading(7).gyro, raw.gyro_lsb);
    }
}
