//! What the pipeline is fed: one timestamped sensor reading in LSB, and the
//! sensitivities that turn LSB into physical units.

/// One reading as the sensor gives it, in LSB, with the time it was taken.
///
/// Axes are the sensor's body axes. The accelerometer measures specific
/// force: +1 g on the axis that points up at rest.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Reading {
    /// Timestamp, µs. It may wrap around `u32::MAX` (every 71.6 minutes);
    /// only differences between consecutive readings are used.
    pub t_us: u32,
    /// Angular rate, x y z, LSB.
    pub gyro: [i16; 3],
    /// Specific force, x y z, LSB.
    pub accel: [i16; 3],
}

/// The sensitivities of a reading: LSB per physical unit, as whole numbers
/// so that the fixed-point constants derive from them without a float.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SensorScale {
    /// Gyroscope sensitivity in LSB per 10 °/s (1310 at the MPU-6050's
    /// ±250 °/s, 164 at ±2000 °/s).
    pub gyro_lsb_per_ten_dps: u16,
    /// Accelerometer sensitivity in LSB per g (16384 at ±2 g, 2048 at ±16 g).
    pub accel_lsb_per_g: u16,
}

impl Default for SensorScale {
    /// The MPU-6050's power-on ranges, ±250 °/s and ±2 g.
    fn default() -> Self {
        Self {
            gyro_lsb_per_ten_dps: 1310,
            accel_lsb_per_g: 16384,
        }
    }
}

impl SensorScale {
    /// Gyroscope sensitivity, LSB per °/s.
    pub fn gyro_lsb_per_dps(&self) -> f32 {
        f32::from(self.gyro_lsb_per_ten_dps) / 10.0
    }

    /// `dps` °/s in LSB, rounded (a whole-number threshold).
    pub fn gyro_lsb(&self, millidegrees_per_s: u32) -> u32 {
        (millidegrees_per_s * u32::from(self.gyro_lsb_per_ten_dps) + 5_000) / 10_000
    }
}
