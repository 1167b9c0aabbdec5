//! MPU-6050 full-scale ranges and their sensitivities (thesis 2.2.1, 2.2.2;
//! MPU-6000/6050 register map, GYRO_CONFIG 0x1B and ACCEL_CONFIG 0x1C).

use crate::scalar::Scalar;

/// Standard gravity, in m/s² per g.
pub const STANDARD_GRAVITY_MPS2: f32 = 9.806_65;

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

    /// Sensitivity in LSB per °/s.
    pub const fn lsb_per_dps(self) -> f32 {
        self.lsb_per_ten_dps() as f32 / 10.0
    }

    /// The conversion of a reading to °/s as `lsb · 2^−shift · factor`: a
    /// product by a fine constant in place of a quotient (a third of the
    /// cost on the AVR), exact to a few units of the fixed-point format's
    /// last place. The shift puts the factor, `10 · 2^shift` over
    /// [`lsb_per_ten_dps`](Self::lsb_per_ten_dps), just below 4, where the
    /// fine format is finest.
    #[inline]
    pub fn dps_per_lsb<S: Scalar>(self) -> (u32, S::Fine) {
        match self {
            Self::Dps250 => (9, S::Fine::constant(5120.0 / 1310.0)),
            Self::Dps500 => (8, S::Fine::constant(2560.0 / 655.0)),
            Self::Dps1000 => (7, S::Fine::constant(1280.0 / 328.0)),
            Self::Dps2000 => (6, S::Fine::constant(640.0 / 164.0)),
        }
    }

    /// Sensitivity in LSB per 10 °/s: ten times [`lsb_per_dps`](Self::lsb_per_dps),
    /// a whole number.
    pub const fn lsb_per_ten_dps(self) -> i32 {
        match self {
            Self::Dps250 => 1310,
            Self::Dps500 => 655,
            Self::Dps1000 => 328,
            Self::Dps2000 => 164,
        }
    }

    /// Full-scale magnitude in °/s (a whole number: no float on the chip).
    pub const fn full_scale_dps(self) -> u16 {
        match self {
            Self::Dps250 => 250,
            Self::Dps500 => 500,
            Self::Dps1000 => 1000,
            Self::Dps2000 => 2000,
        }
    }

    /// The `FS_SEL` field value (0–3).
    pub const fn fs_sel(self) -> u8 {
        self as u8
    }

    /// The GYRO_CONFIG register value selecting this range (no self-test).
    pub const fn register_value(self) -> u8 {
        self.fs_sel() << 3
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
    pub const fn lsb_per_g(self) -> f32 {
        self.lsb_per_g_int() as f32
    }

    /// Sensitivity in LSB per g as a whole number (16384 is beyond the range
    /// of the fixed-point formats), a power of two.
    pub const fn lsb_per_g_int(self) -> i32 {
        match self {
            Self::G2 => 16384,
            Self::G4 => 8192,
            Self::G8 => 4096,
            Self::G16 => 2048,
        }
    }

    /// Full-scale magnitude in g (a whole number: no float on the chip).
    pub const fn full_scale_g(self) -> u8 {
        match self {
            Self::G2 => 2,
            Self::G4 => 4,
            Self::G8 => 8,
            Self::G16 => 16,
        }
    }

    /// The `AFS_SEL` field value (0–3).
    pub const fn afs_sel(self) -> u8 {
        self as u8
    }

    /// The ACCEL_CONFIG register value selecting this range (no self-test).
    pub const fn register_value(self) -> u8 {
        self.afs_sel() << 3
    }

    /// The range whose full scale is `g` (2, 4, 8 or 16).
    pub fn from_full_scale_g(g: u32) -> Option<Self> {
        Self::ALL
            .into_iter()
            .find(|r| u32::from(r.full_scale_g()) == g)
    }
}

/// Die temperature in °C from the TEMP_OUT register: raw / 340 + 36.53.
pub fn temperature_c(raw: i16) -> f32 {
    raw as f32 / 340.0 + 36.53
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
    }

    #[test]
    fn full_scale_times_sensitivity_fills_sixteen_bits() {
        for range in GyroRange::ALL {
            let lsb = f32::from(range.full_scale_dps()) * range.lsb_per_dps();
            assert!((32_700.0..=32_800.0).contains(&lsb), "{range:?}: {lsb}");
        }
        for range in AccelRange::ALL {
            assert_eq!(
                f32::from(range.full_scale_g()) * range.lsb_per_g(),
                32_768.0
            );
        }
    }

    #[test]
    fn the_gyro_factor_is_ten_times_two_to_the_shift_over_the_sensitivity() {
        for range in GyroRange::ALL {
            let (shift, factor) = range.dps_per_lsb::<f32>();
            let exact = 10.0 * f64::from(1u32 << shift) / f64::from(range.lsb_per_ten_dps());
            assert!((3.5..4.0).contains(&exact), "{range:?}");
            assert!((f64::from(factor) - exact).abs() < 1e-6, "{range:?}");
        }
    }

    #[test]
    fn temperature_follows_the_datasheet_formula() {
        assert!((temperature_c(0) - 36.53).abs() < 1e-4);
        assert!((temperature_c(-340) - 35.53).abs() < 1e-4);
    }
}
