//! Register addresses and bit fields (MPU-6000/MPU-6050 Register Map and
//! Descriptions, revision 4.2), in one place.

/// I2C address with AD0 low (the GY-521 default).
pub const ADDRESS_AD0_LOW: u8 = 0x68;
/// I2C address with AD0 high.
pub const ADDRESS_AD0_HIGH: u8 = 0x69;

/// SMPLRT_DIV: sample rate = gyro output rate / (1 + value).
pub const SMPLRT_DIV: u8 = 0x19;
/// CONFIG: DLPF_CFG in bits 2:0.
pub const CONFIG: u8 = 0x1A;
/// GYRO_CONFIG: FS_SEL in bits 4:3.
pub const GYRO_CONFIG: u8 = 0x1B;
/// ACCEL_CONFIG: AFS_SEL in bits 4:3.
pub const ACCEL_CONFIG: u8 = 0x1C;
/// INT_PIN_CFG: interrupt pin level, drive, latch and clear behaviour.
pub const INT_PIN_CFG: u8 = 0x37;
/// INT_ENABLE: DATA_RDY_EN in bit 0.
pub const INT_ENABLE: u8 = 0x38;
/// INT_STATUS: DATA_RDY_INT in bit 0, cleared by reading.
pub const INT_STATUS: u8 = 0x3A;
/// ACCEL_XOUT_H: the first of the 14 sample bytes.
pub const ACCEL_XOUT_H: u8 = 0x3B;
/// PWR_MGMT_1: DEVICE_RESET bit 7, SLEEP bit 6, CLKSEL bits 2:0. Resets to 0x40.
pub const PWR_MGMT_1: u8 = 0x6B;
/// WHO_AM_I: 0x68 on a genuine part.
pub const WHO_AM_I: u8 = 0x75;

/// PWR_MGMT_1 value that resets every register.
pub const PWR_MGMT_1_DEVICE_RESET: u8 = 0x80;
/// PWR_MGMT_1 value after reset: asleep, internal 8 MHz oscillator.
pub const PWR_MGMT_1_RESET_VALUE: u8 = 0x40;
/// PWR_MGMT_1 value that wakes the part on the X-gyro PLL clock (CLKSEL = 1),
/// the clock the datasheet recommends.
pub const PWR_MGMT_1_WAKE_PLL_X: u8 = 0x01;
/// INT_ENABLE value enabling the data-ready interrupt.
pub const INT_ENABLE_DATA_RDY: u8 = 0x01;
/// INT_STATUS data-ready bit.
pub const INT_STATUS_DATA_RDY: u8 = 0x01;
/// INT_PIN_CFG value used: active high, push-pull, a 50 µs pulse per sample,
/// status cleared by reading INT_STATUS.
pub const INT_PIN_CFG_PULSE_ACTIVE_HIGH: u8 = 0x00;

/// WHO_AM_I of a genuine MPU-6050.
pub const WHO_AM_I_GENUINE: u8 = 0x68;
/// WHO_AM_I values seen on clone modules (ElectronicCats/mpu6050#21), which
/// work as an MPU-6050 in every register this driver uses.
pub const WHO_AM_I_CLONES: [u8; 3] = [0x70, 0x72, 0x98];

/// Time the part needs after DEVICE_RESET before it answers, µs (datasheet:
/// 100 ms).
pub const RESET_TIME_US: u32 = 100_000;
