//! The driver's exact bus transactions, replayed with embedded-hal-mock.

use embedded_hal::i2c::{ErrorKind, NoAcknowledgeSource};
use embedded_hal_mock::eh1::delay::{CheckedDelay, NoopDelay, Transaction as DelayTransaction};
use embedded_hal_mock::eh1::i2c::{Mock, Transaction};
use mpu6050::register::ADDRESS_AD0_LOW as ADDR;
use mpu6050::{AccelRange, GyroRange};
use mpu6050::{Config, Dlpf, Error, Identity, Mpu6050};

fn write(register: u8, value: u8) -> Transaction {
    Transaction::write(ADDR, vec![register, value])
}

fn read(register: u8, value: u8) -> Transaction {
    Transaction::write_read(ADDR, vec![register], vec![value])
}

/// A write and its read-back.
fn configured(register: u8, value: u8) -> [Transaction; 2] {
    [write(register, value), read(register, value)]
}

#[test]
fn init_resets_waits_wakes_identifies_and_configures() {
    let mut expectations = vec![write(0x6B, 0x80), write(0x6B, 0x01), read(0x75, 0x68)];
    expectations.extend(configured(0x19, 4)); // 1 kHz / (1 + 4) = 200 Hz
    expectations.extend(configured(0x1A, 3)); // DLPF 44 Hz
    expectations.extend(configured(0x1B, 0x00)); // ±250 °/s
    expectations.extend(configured(0x1C, 0x00)); // ±2 g
    expectations.extend(configured(0x37, 0x00)); // INT: active high, 50 µs pulse
    expectations.extend(configured(0x38, 0x01)); // data-ready interrupt
    let mut bus = Mock::new(&expectations);
    let mut delay = CheckedDelay::new(&[DelayTransaction::delay_us(100_000)]);
    let mut sensor = Mpu6050::new(bus.clone(), ADDR);
    assert_eq!(
        sensor.init(&mut delay, &Config::default()),
        Ok(Identity::Genuine)
    );
    bus.done();
    delay.done();
}

#[test]
fn every_full_scale_and_rate_is_written_as_the_register_map_says() {
    let config = Config {
        sample_rate_divider: 0,
        dlpf: Dlpf::Hz184,
        gyro_range: GyroRange::Dps2000,
        accel_range: AccelRange::G16,
        data_ready_interrupt: false,
    };
    assert_eq!(config.sample_rate_hz(), 1000);
    let mut expectations = Vec::new();
    for (register, value) in [
        (0x19, 0),
        (0x1A, 1),
        (0x1B, 0x18),
        (0x1C, 0x18),
        (0x37, 0),
        (0x38, 0),
    ] {
        expectations.extend(configured(register, value));
    }
    let mut bus = Mock::new(&expectations);
    Mpu6050::new(bus.clone(), ADDR).configure(&config).unwrap();
    bus.done();
}

#[test]
fn clones_are_accepted_and_strangers_refused() {
    for (id, expected) in [
        (0x70, Ok(Identity::Clone(0x70))),
        (0x98, Ok(Identity::Clone(0x98))),
        (0x12, Err(Error::UnknownDevice(0x12))),
    ] {
        let mut bus = Mock::new(&[read(0x75, id)]);
        assert_eq!(Mpu6050::new(bus.clone(), ADDR).identify(), expected);
        bus.done();
    }
    assert_eq!(Identity::Clone(0x72).who_am_i(), 0x72);
}

#[test]
fn a_sample_is_one_fourteen_byte_burst() {
    let bytes = vec![
        0x40, 0x00, 0xC0, 0x00, 0x00, 0x10, 0xFE, 0xAC, 0x00, 0x83, 0xFF, 0x7D, 0x7F, 0xFF,
    ];
    let mut bus = Mock::new(&[Transaction::write_read(ADDR, vec![0x3B], bytes)]);
    let raw = Mpu6050::new(bus.clone(), ADDR).read_sample().unwrap();
    assert_eq!(raw.accel_lsb, [16384, -16384, 16]);
    assert_eq!(raw.temperature_lsb, -340);
    assert_eq!(raw.gyro_lsb, [131, -131, i16::MAX]);
    let scale = Config::default().scale();
    assert_eq!(
        i32::from(raw.accel_lsb[0]),
        i32::from(scale.accel_lsb_per_g)
    );
    assert_eq!(
        i32::from(raw.gyro_lsb[1]) * 10,
        -i32::from(scale.gyro_lsb_per_ten_dps)
    );
    bus.done();
}

#[test]
fn data_ready_reads_int_status() {
    let mut bus = Mock::new(&[read(0x3A, 0x01), read(0x3A, 0x10)]);
    let mut sensor = Mpu6050::new(bus.clone(), ADDR);
    assert_eq!(sensor.data_ready(), Ok(true));
    assert_eq!(sensor.data_ready(), Ok(false));
    bus.done();
}

#[test]
fn a_missing_sensor_is_reported_as_absent() {
    let nack = ErrorKind::NoAcknowledge(NoAcknowledgeSource::Address);
    let mut bus = Mock::new(&[write(0x6B, 0x80).with_error(nack)]);
    let error = Mpu6050::new(bus.clone(), ADDR)
        .init(&mut NoopDelay::new(), &Config::default())
        .unwrap_err();
    assert!(error.is_absent(), "{error:?}");
    bus.done();
    let data_nack = ErrorKind::NoAcknowledge(NoAcknowledgeSource::Data);
    assert!(!Error::Bus(data_nack).is_absent());
}

#[test]
fn a_register_that_does_not_stick_is_a_mismatch() {
    let mut bus = Mock::new(&[write(0x19, 4), read(0x19, 0xFF)]);
    let error = Mpu6050::new(bus.clone(), ADDR)
        .configure(&Config::default())
        .unwrap_err();
    assert_eq!(
        error,
        Error::ConfigMismatch {
            register: 0x19,
            written: 4,
            read: 0xFF
        }
    );
    bus.done();
}

#[test]
fn rates_divide_the_gyro_output_rate() {
    assert_eq!(Config::at_rate(1000).unwrap().sample_rate_divider, 0);
    assert_eq!(Config::at_rate(200).unwrap().sample_period_us(), 5000);
    assert!(Config::at_rate(300).is_none());
    assert!(Config::at_rate(0).is_none());
    let fast = Config {
        dlpf: Dlpf::Hz260,
        sample_rate_divider: 7,
        ..Config::default()
    };
    assert_eq!(fast.sample_rate_hz(), 1000);
}
