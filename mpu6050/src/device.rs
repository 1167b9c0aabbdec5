//! The driver itself.

use crate::register as reg;
use crate::sample::RawSample;
use crate::types::{Config, Error, Identity};
use embedded_hal::delay::DelayNs;
use embedded_hal::i2c::I2c;

/// An MPU-6050 on an I2C bus.
#[derive(Debug)]
pub struct Mpu6050<I2C> {
    i2c: I2C,
    address: u8,
}

impl<I2C: I2c> Mpu6050<I2C> {
    /// A driver for the part at `address` ([`reg::ADDRESS_AD0_LOW`] or
    /// [`reg::ADDRESS_AD0_HIGH`]). Nothing is sent yet.
    pub fn new(i2c: I2C, address: u8) -> Self {
        Self { i2c, address }
    }

    /// Gives the bus back.
    pub fn destroy(self) -> I2C {
        self.i2c
    }

    /// The bus, for recovery after an error.
    pub fn bus_mut(&mut self) -> &mut I2C {
        &mut self.i2c
    }

    /// Resets, wakes, identifies and configures the part: what a boot needs.
    pub fn init(
        &mut self,
        delay: &mut impl DelayNs,
        config: &Config,
    ) -> Result<Identity, Error<I2C::Error>> {
        self.reset(delay)?;
        self.wake()?;
        let identity = self.identify()?;
        self.configure(config)?;
        Ok(identity)
    }

    /// Resets every register (DEVICE_RESET) and waits the 100 ms the part
    /// needs. Afterwards it is asleep, as at power-up.
    pub fn reset(&mut self, delay: &mut impl DelayNs) -> Result<(), Error<I2C::Error>> {
        self.write(reg::PWR_MGMT_1, reg::PWR_MGMT_1_DEVICE_RESET)?;
        delay.delay_us(reg::RESET_TIME_US);
        Ok(())
    }

    /// Clears SLEEP and selects the X-gyro PLL clock.
    pub fn wake(&mut self) -> Result<(), Error<I2C::Error>> {
        self.write(reg::PWR_MGMT_1, reg::PWR_MGMT_1_WAKE_PLL_X)
    }

    /// Reads WHO_AM_I: a genuine part, a known clone, or an error.
    pub fn identify(&mut self) -> Result<Identity, Error<I2C::Error>> {
        match self.read(reg::WHO_AM_I)? {
            reg::WHO_AM_I_GENUINE => Ok(Identity::Genuine),
            id if reg::WHO_AM_I_CLONES.contains(&id) => Ok(Identity::Clone(id)),
            id => Err(Error::UnknownDevice(id)),
        }
    }

    /// Writes the sample rate, DLPF, full scales and interrupt configuration,
    /// and reads each back.
    pub fn configure(&mut self, config: &Config) -> Result<(), Error<I2C::Error>> {
        let interrupt = if config.data_ready_interrupt {
            reg::INT_ENABLE_DATA_RDY
        } else {
            0
        };
        let writes = [
            (reg::SMPLRT_DIV, config.sample_rate_divider),
            (reg::CONFIG, config.dlpf as u8),
            (reg::GYRO_CONFIG, config.gyro_range.register_value()),
            (reg::ACCEL_CONFIG, config.accel_range.register_value()),
            (reg::INT_PIN_CFG, reg::INT_PIN_CFG_PULSE_ACTIVE_HIGH),
            (reg::INT_ENABLE, interrupt),
        ];
        for (register, value) in writes {
            self.write(register, value)?;
            let read = self.read(register)?;
            if read != value {
                return Err(Error::ConfigMismatch {
                    register,
                    written: value,
                    read,
                });
            }
        }
        Ok(())
    }

    /// Whether a new sample is ready (INT_STATUS DATA_RDY_INT; reading clears
    /// it): the polling fallback when INT is not wired.
    pub fn data_ready(&mut self) -> Result<bool, Error<I2C::Error>> {
        Ok(self.read(reg::INT_STATUS)? & reg::INT_STATUS_DATA_RDY != 0)
    }

    /// Reads one sample: the 14 bytes from ACCEL_XOUT_H in a single burst, so
    /// that all six axes come from the same instant.
    pub fn read_sample(&mut self) -> Result<RawSample, Error<I2C::Error>> {
        let mut bytes = [0u8; RawSample::BURST_LEN];
        self.i2c
            .write_read(self.address, &[reg::ACCEL_XOUT_H], &mut bytes)
            .map_err(Error::Bus)?;
        Ok(RawSample::from_burst(&bytes))
    }

    fn write(&mut self, register: u8, value: u8) -> Result<(), Error<I2C::Error>> {
        self.i2c
            .write(self.address, &[register, value])
            .map_err(Error::Bus)
    }

    fn read(&mut self, register: u8) -> Result<u8, Error<I2C::Error>> {
        let mut value = [0u8];
        self.i2c
            .write_read(self.address, &[register], &mut value)
            .map_err(Error::Bus)?;
        Ok(value[0])
    }
}
