//! Full-scale ranges and their sensitivities (thesis 2.2.1, 2.2.2; register
//! map GYRO_CONFIG 0x1B and ACCEL_CONFIG 0x1C), and the die temperature.

use fusion::SensorScale;

/// Gyroscope full-scale range (`FS_SEL` in GYRO_CONFIG bits 4:3).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum GyroRange {
    /// ±250 °/s, 131 LSB per °/s (the power-on default).
    #[default]
    Dps250,
    /// ±500 °/s, 65.5 LSB per °/s.
    Dps500,
    /// ±1000 °/s, 32.8 LSB per °/s.
    Dps1000,
    /// ±2000 °/s, 16.4 LSB per °/s.
    Dps2000,
}

impl GyroRange {
    /// Every range, in register order.
    pub const ALL: [GyroRange; 4] = [Self::Dps250, Self::Dps500, Self::Dps1000, Self::Dps2000];

    /// Sensitivity in LSB per 10 °/s (a whole number: 131, 65.5, 32.8 and
    /// 16.4 LSB per °/s).
    pub const fn lsb_per_ten_dps(self) -> u16 {
        match self {
            Self::Dps250 => 1310,
            Self::Dps500 => 655,
            Self::Dps1000 => 328,
            Self::Dps2000 => 164,
        }
    }

    /// Sensitivity in LSB per °/s.
    pub fn lsb_per_dps(self) -> f32 {
        f32::from(self.lsb_per_ten_dps()) / 10.0
    }

    /// Full-scale magnitude, °/s.
    pub const fn full_scale_dps(self) -> u16 {
        match self {
            Self::Dps250 => 250,
            Self::Dps500 => 500,
            Self::Dps1000 => 1000,
            Self::Dps2000 => 2000,
        }
    }

    /// The GYRO_CONFIG register value selecting this range (no self-test).
    pub const fn register_value(self) -> u8 {
        (self as u8) << 3
    }

    /// The range whose full scale is `dps` (250, 500, 1000 or 2000).
    pub fn from_full_scale_dps(dps: u32) -> Option<Self> {
        Self::ALL
            .into_iter()
            .find(|r| u32::from(r.full_scale_dps()) == dps)
    }
}

/// Accelerometer full-scale range (`AFS_SEL` in ACCEL_CONFIG bits 4:3).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum AccelRange {
    /// ±2 g, 16384 LSB per g (the power-on default).
    #[default]
    G2,
    /// ±4 g, 8192 LSB per g.
    G4,
    /// ±8 g, 4096 LSB per g.
    G8,
    /// ±16 g, 2048 LSB per g.
    G16,
}

impl AccelRange {
    /// Every range, in register order.
    pub const ALL: [AccelRange; 4] = [Self::G2, Self::G4, Self::G8, Self::G16];

    /// Sensitivity in LSB per g.
    pub const fn lsb_per_g(self) -> u16 {
        16384 >> (self as u8)
    }

    /// Full-scale magnitude, g.
    pub const fn full_scale_g(self) -> u8 {
        2 << (self as u8)
    }

    /// The ACCEL_CONFIG register value selecting this range (no self-test).
    pub const fn register_value(self) -> u8 {
        (self as u8) << 3
    }

    /// The range whose full scale is `g` (2, 4, 8 or 16).
    pub fn from_full_scale_g(g: u32) -> Option<Self> {
        Self::ALL
            .into_iter()
            .find(|r| u32::from(r.full_scale_g()) == g)
    }
}

/// The sensitivities of a gyroscope and an accelerometer range, as the
/// fusion pipeline takes them.
pub fn scale(gyro: GyroRange, accel: AccelRange) -> SensorScale {
    SensorScale {
        gyro_lsb_per_ten_dps: gyro.lsb_per_ten_dps(),
        accel_lsb_per_g: accel.lsb_per_g(),
    }
}

/// Die temperature in °C from TEMP_OUT: raw / 340 + 36.53.
pub fn temperature_c(raw: i16) -> f32 {
    f32::from(raw) / 340.0 + 36.53
}

/// Die temperature in centidegrees from TEMP_OUT, with integers only (for
/// a chip without an FPU): (raw · 10 / 34 + 3653), rounded.
pub fn temperature_centi_c(raw: i16) -> i16 {
    let tenths = i32::from(raw) * 10;
    let quotient = (tenths + if tenths < 0 { -17 } else { 17 }) / 34;
    (quotient + 3653) as i16
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn register_values_match_the_register_map() {
        assert_eq!(GyroRange::Dps2000.register_value(), 0x18);
        assert_eq!(AccelRange::G8.register_value(), 0x10);
        assert_eq!(GyroRange::from_full_scale_dps(500), Some(GyroRange::Dps500));
        assert_eq!(AccelRange::from_full_scale_g(3), None);
        assert_eq!(AccelRange::G16.lsb_per_g(), 2048);
        assert_eq!(AccelRange::G16.full_scale_g(), 16);
    }

    #[test]
    fn full_scale_times_sensitivity_fills_sixteen_bits() {
        for range in GyroRange::ALL {
            let lsb = f32::from(range.full_scale_dps()) * range.lsb_per_dps();
            assert!((32_700.0..=32_800.0).contains(&lsb), "{range:?}: {lsb}");
        }
        for range in AccelRange::ALL {
            assert_eq!(
                u32::from(range.full_scale_g()) * u32::from(range.lsb_per_g()),
                32_768
            );
        }
    }

    #[test]
    fn temperature_follows_the_datasheet_formula() {
        assert!((temperature_c(0) - 36.53).abs() < 1e-4);
        assert!((temperature_c(-340) - 35.53).abs() < 1e-4);
        for raw in [-32768i16, -340, -1, 0, 1, 340, 5000, 32767] {
            let exact = temperature_c(raw) * 100.0;
            assert!(
                (f32::from(temperature_centi_c(raw)) - exact).abs() <= 0.6,
                "{raw}"
            );
        }
    }
}
