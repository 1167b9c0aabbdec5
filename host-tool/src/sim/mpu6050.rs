//! A simulated MPU-6050 on the I2C bus, following the register map: reset
//! values, sleep, the sample-rate divider and DLPF rule, full-scale scaling,
//! burst auto-increment, INT_STATUS and the data-ready pulse; fed from a
//! fixture resampled on simulated time (and started over when the run
//! outlasts it); with fault injection.

use crate::fixture::Fixture;
use mpu6050::register as reg;
use mpu6050::{AccelRange, GyroRange};

/// Faults the simulated sensor can be told to show.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Faults {
    /// Never answers (nothing on the bus).
    pub absent: bool,
    /// Stops answering at the first time (s) and comes back, powered up
    /// afresh (asleep, registers at reset values), at the second.
    pub vanish: Option<(f64, f64)>,
    /// Between these times (s) every byte read is 0xFF.
    pub ones: Option<(f64, f64)>,
    /// Between these times (s) the data registers stop changing: each new
    /// sample repeats the bytes of the one before it (data-ready still
    /// pulses), as a part whose conversion hung.
    pub frozen: Option<(f64, f64)>,
    /// WHO_AM_I value (0x68 genuine; clones answer 0x70, 0x72, 0x98).
    pub who_am_i: Option<u8>,
}

/// What the firmware did to the sensor, for tests to check.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Activity {
    /// Every register write, in order: (time s, register, value).
    pub writes: Vec<(f64, u8, u8)>,
    /// Samples made available (data-ready events).
    pub samples_made: u64,
    /// Samples whose first byte (ACCEL_XOUT_H) was read by a burst.
    pub samples_read: u64,
    /// Samples replaced by a newer one before any read reached them, counted
    /// from the first sample the firmware read (before that it is still
    /// configuring the part).
    pub samples_overwritten: u64,
    /// Transactions addressed to the sensor that it refused (absent or gone).
    pub refused: u64,
}

/// Where a transaction is.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Transfer {
    Idle,
    /// Addressed for writing; the next byte is the register pointer.
    WritePointer,
    /// Writing registers from the pointer on.
    WriteData,
    /// Reading registers from the pointer on.
    Read,
}

/// One served sample: its index and the 14 data bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ServedSample {
    /// 0 for the first sample after wake-up.
    pub index: u64,
    /// ACCEL_XOUT_H … GYRO_ZOUT_L.
    pub bytes: [u8; 14],
}

/// The simulated part.
#[derive(Debug)]
pub struct SimulatedMpu6050 {
    address: u8,
    faults: Faults,
    registers: [u8; 128],
    pointer: u8,
    transfer: Transfer,
    fixture: Fixture,
    now_s: f64,
    /// When the sample clock last (re)started: wake-up, or a change of the
    /// rate registers; and how many samples it has made since.
    clock_start: Option<(f64, u64)>,
    /// Index of the next sample to make.
    next_sample: u64,
    /// Fixture time of the next sample, s.
    next_fixture_s: f64,
    /// The sample in the data registers, and whether a burst has read it.
    current: Option<(ServedSample, bool)>,
    /// A sample that arrived during a transaction, latched after its STOP.
    pending: Option<ServedSample>,
    /// Was gone at the previous time step (to power up afresh on return).
    was_gone: bool,
    activity: Activity,
    /// Every sample a burst read, in order.
    served: Vec<ServedSample>,
}

impl SimulatedMpu6050 {
    /// A part at 7-bit `address`, just powered up, replaying `fixture`.
    pub fn new(address: u8, fixture: Fixture, faults: Faults) -> Self {
        let mut part = Self {
            address,
            faults,
            registers: [0; 128],
            pointer: 0,
            transfer: Transfer::Idle,
            fixture,
            now_s: 0.0,
            clock_start: None,
            next_sample: 0,
            next_fixture_s: 0.0,
            current: None,
            pending: None,
            was_gone: false,
            activity: Activity::default(),
            served: Vec::new(),
        };
        part.power_up();
        part
    }

    /// Register reset values (all zero but PWR_MGMT_1 = 0x40 and WHO_AM_I).
    fn power_up(&mut self) {
        self.registers = [0; 128];
        self.registers[reg::PWR_MGMT_1 as usize] = reg::PWR_MGMT_1_RESET_VALUE;
        self.registers[reg::WHO_AM_I as usize] =
            self.faults.who_am_i.unwrap_or(reg::WHO_AM_I_GENUINE);
        self.clock_start = None;
        self.current = None;
        self.pending = None;
        self.transfer = Transfer::Idle;
    }

    /// What the firmware did so far.
    pub fn activity(&self) -> &Activity {
        &self.activity
    }

    /// Every sample a burst read reached, in order.
    pub fn served(&self) -> &[ServedSample] {
        &self.served
    }

    /// The register value (as the firmware would read it).
    pub fn register(&self, register: u8) -> u8 {
        self.registers[usize::from(register & 0x7F)]
    }

    /// Whether the part is asleep.
    pub fn is_asleep(&self) -> bool {
        self.register(reg::PWR_MGMT_1) & 0x40 != 0
    }

    fn is_gone(&self) -> bool {
        self.faults.absent
            || self
                .faults
                .vanish
                .is_some_and(|(from, to)| self.now_s >= from && self.now_s < to)
    }

    fn is_frozen(&self) -> bool {
        self.faults
            .frozen
            .is_some_and(|(from, to)| self.now_s >= from && self.now_s < to)
    }

    fn reads_ones(&self) -> bool {
        self.faults
            .ones
            .is_some_and(|(from, to)| self.now_s >= from && self.now_s < to)
    }

    /// Sample rate now, Hz: gyro output rate (8 kHz when DLPF_CFG is 0 or 7,
    /// else 1 kHz) / (1 + SMPLRT_DIV).
    pub fn sample_rate_hz(&self) -> f64 {
        let dlpf = self.register(reg::CONFIG) & 0x07;
        let gyro_rate = if dlpf == 0 || dlpf == 7 {
            8000.0
        } else {
            1000.0
        };
        gyro_rate / (1.0 + f64::from(self.register(reg::SMPLRT_DIV)))
    }

    /// Advances simulated time to `now_s`. Returns true when a new sample
    /// became available and INT should pulse (DATA_RDY_EN set).
    pub fn advance(&mut self, now_s: f64) -> bool {
        self.now_s = now_s;
        let gone = self.is_gone();
        if self.was_gone && !gone {
            self.power_up(); // plugged back in: a fresh, sleeping part
        }
        self.was_gone = gone;
        if gone || self.is_asleep() {
            return false;
        }
        let Some((started_s, made)) = self.clock_start else {
            return false;
        };
        let period = 1.0 / self.sample_rate_hz();
        let due = started_s + (made + 1) as f64 * period;
        if now_s < due {
            return false;
        }
        let mut sample = self.make_sample(self.next_sample, self.next_fixture_s);
        if let (true, Some((current, _))) = (self.is_frozen(), &self.current) {
            sample.bytes = current.bytes;
        }
        self.clock_start = Some((started_s, made + 1));
        self.next_sample += 1;
        self.next_fixture_s += period;
        self.activity.samples_made += 1;
        if self.transfer == Transfer::Idle {
            self.latch(sample);
        } else {
            self.pending = Some(sample);
        }
        self.registers[reg::INT_STATUS as usize] |= reg::INT_STATUS_DATA_RDY;
        self.register(reg::INT_ENABLE) & reg::INT_ENABLE_DATA_RDY != 0
    }

    fn latch(&mut self, sample: ServedSample) {
        if let Some((_, false)) = self.current {
            if self.activity.samples_read > 0 {
                self.activity.samples_overwritten += 1;
            }
        }
        let start = usize::from(reg::ACCEL_XOUT_H);
        self.registers[start..start + 14].copy_from_slice(&sample.bytes);
        self.current = Some((sample, false));
    }

    /// The fixture at fixture time `t_s` (linear interpolation), in LSB of
    /// the configured full scales. A run longer than the fixture starts it
    /// over, one row step after its last row: a part held at one reading
    /// would look frozen, which no live MPU-6050 does. (So does a fixture
    /// of one row, or one without noise: the firmware reports it frozen.)
    fn make_sample(&self, index: u64, t_s: f64) -> ServedSample {
        let rows = &self.fixture.rows;
        let t_s = match (rows.first(), rows.get(1), rows.last()) {
            (Some(first), Some(second), Some(last)) if last.t_s > first.t_s => {
                let period = last.t_s - first.t_s + (second.t_s - first.t_s);
                first.t_s + (t_s - first.t_s).rem_euclid(period)
            }
            _ => t_s,
        };
        let i = rows
            .partition_point(|r| r.t_s <= t_s)
            .clamp(1, rows.len().max(2) - 1);
        let (a, b) = (
            &rows[(i - 1).min(rows.len() - 1)],
            &rows[i.min(rows.len() - 1)],
        );
        let span = b.t_s - a.t_s;
        let w = if span > 0.0 {
            ((t_s - a.t_s) / span).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let mix = |x: f64, y: f64| x + (y - x) * w;
        let gyro_range = GyroRange::ALL[usize::from(self.register(reg::GYRO_CONFIG) >> 3 & 3)];
        let accel_range = AccelRange::ALL[usize::from(self.register(reg::ACCEL_CONFIG) >> 3 & 3)];
        let scale = mpu6050::range::scale(gyro_range, accel_range);
        let raw = crate::fixture::raw_reading(
            std::array::from_fn(|k| mix(a.gyro_dps[k], b.gyro_dps[k])),
            std::array::from_fn(|k| mix(a.accel_g[k], b.accel_g[k])),
            scale,
        );
        ServedSample {
            index,
            bytes: raw.to_burst(),
        }
    }

    /// START with the 8-bit SLA+R/W byte; returns whether it is acknowledged.
    pub fn start(&mut self, sla_rw: u8) -> bool {
        if sla_rw >> 1 != self.address {
            self.transfer = Transfer::Idle;
            return false;
        }
        if self.is_gone() {
            self.transfer = Transfer::Idle;
            self.activity.refused += 1;
            return false;
        }
        self.transfer = if sla_rw & 1 == 1 {
            Transfer::Read
        } else {
            Transfer::WritePointer
        };
        true
    }

    /// A byte written by the master; returns whether it is acknowledged.
    pub fn write(&mut self, byte: u8) -> bool {
        match self.transfer {
            Transfer::WritePointer => {
                self.pointer = byte & 0x7F;
                self.transfer = Transfer::WriteData;
                true
            }
            Transfer::WriteData => {
                self.write_register(self.pointer, byte);
                self.pointer = (self.pointer + 1) & 0x7F;
                true
            }
            Transfer::Read | Transfer::Idle => false,
        }
    }

    /// A byte the master reads.
    pub fn read(&mut self) -> u8 {
        if self.transfer != Transfer::Read {
            return 0xFF;
        }
        let register = self.pointer;
        self.pointer = (self.pointer + 1) & 0x7F;
        if self.reads_ones() {
            return 0xFF;
        }
        let value = self.register(register);
        if register == reg::INT_STATUS {
            self.registers[reg::INT_STATUS as usize] &= !reg::INT_STATUS_DATA_RDY;
        }
        if register == reg::ACCEL_XOUT_H {
            if let Some((sample, read)) = &mut self.current {
                if !*read {
                    *read = true;
                    self.activity.samples_read += 1;
                    self.served.push(*sample);
                }
            }
        }
        value
    }

    /// STOP: the transaction ends; a sample that arrived meanwhile is latched.
    pub fn stop(&mut self) {
        self.transfer = Transfer::Idle;
        if let Some(sample) = self.pending.take() {
            self.latch(sample);
        }
    }

    fn write_register(&mut self, register: u8, value: u8) {
        self.activity.writes.push((self.now_s, register, value));
        match register {
            reg::PWR_MGMT_1 if value & reg::PWR_MGMT_1_DEVICE_RESET != 0 => self.power_up(),
            reg::PWR_MGMT_1 => {
                let was_asleep = self.is_asleep();
                self.registers[register as usize] = value;
                if was_asleep && !self.is_asleep() {
                    self.clock_start = Some((self.now_s, 0));
                    self.next_sample = 0;
                    self.next_fixture_s = 0.0;
                }
            }
            reg::SMPLRT_DIV | reg::CONFIG => {
                self.registers[register as usize] = value;
                // A new rate: the sample clock starts over from now.
                if self.clock_start.is_some() {
                    self.clock_start = Some((self.now_s, 0));
                }
            }
            reg::WHO_AM_I | reg::INT_STATUS => {}
            r if (reg::ACCEL_XOUT_H..reg::ACCEL_XOUT_H + 14).contains(&r) => {}
            r => self.registers[r as usize] = value,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn level_fixture() -> Fixture {
        crate::fixture::parse("t,gx,gy,gz,ax,ay,az\n0,1,0,0,0,0,1\n0.005,2,0,0,0,0,1\n0.010,3,0,0,0,0,1\n1,3,0,0,0,0,1\n").unwrap()
    }

    fn write(part: &mut SimulatedMpu6050, register: u8, value: u8) {
        assert!(part.start(0x68 << 1));
        assert!(part.write(register));
        assert!(part.write(value));
        part.stop();
    }

    fn read(part: &mut SimulatedMpu6050, register: u8, count: usize) -> Vec<u8> {
        assert!(part.start(0x68 << 1));
        part.write(register);
        assert!(part.start(0x68 << 1 | 1));
        let bytes = (0..count).map(|_| part.read()).collect();
        part.stop();
        bytes
    }

    #[test]
    fn powers_up_asleep_with_reset_values() {
        let mut part = SimulatedMpu6050::new(0x68, level_fixture(), Faults::default());
        assert_eq!(read(&mut part, reg::WHO_AM_I, 1), [0x68]);
        assert_eq!(read(&mut part, reg::PWR_MGMT_1, 1), [0x40]);
        assert!(!part.advance(1.0), "no samples while asleep");
        assert!(
            !part.start(0x69 << 1),
            "another address is not acknowledged"
        );
    }

    #[test]
    fn samples_follow_the_rate_and_scale_and_burst_reads_auto_increment() {
        let mut part = SimulatedMpu6050::new(0x68, level_fixture(), Faults::default());
        write(&mut part, reg::SMPLRT_DIV, 4);
        write(&mut part, reg::CONFIG, 3);
        write(&mut part, reg::GYRO_CONFIG, 0x08); // ±500 °/s: 65.5 LSB per °/s
        write(&mut part, reg::INT_ENABLE, 1);
        write(&mut part, reg::PWR_MGMT_1, 0x01);
        assert_eq!(part.sample_rate_hz(), 200.0);
        assert!(!part.advance(0.004));
        assert!(part.advance(0.005));
        assert_eq!(read(&mut part, reg::INT_STATUS, 1), [1]);
        assert_eq!(
            read(&mut part, reg::INT_STATUS, 1),
            [0],
            "reading clears it"
        );
        let bytes = read(&mut part, reg::ACCEL_XOUT_H, 14);
        let raw = mpu6050::RawSample::from_burst(&bytes.try_into().unwrap());
        assert_eq!(raw.accel_lsb, [0, 0, 16384]);
        assert_eq!(raw.gyro_lsb, [66, 0, 0]); // 1 °/s × 65.5, rounded
        assert!(part.advance(0.010));
        let raw = mpu6050::RawSample::from_burst(
            &read(&mut part, reg::ACCEL_XOUT_H, 14).try_into().unwrap(),
        );
        assert_eq!(raw.gyro_lsb[0], 131); // fixture time 0.005 s: 2 °/s
        assert_eq!(part.activity().samples_read, 2);
        assert_eq!(
            part.served().iter().map(|s| s.index).collect::<Vec<_>>(),
            [0, 1]
        );
        // DLPF_CFG 0: the gyro runs at 8 kHz.
        write(&mut part, reg::CONFIG, 0);
        assert_eq!(part.sample_rate_hz(), 1600.0);
    }

    #[test]
    fn a_run_longer_than_the_fixture_starts_it_over() {
        let part = SimulatedMpu6050::new(0x68, level_fixture(), Faults::default());
        // Rows at 0, 5 ms, 10 ms and 1 s: it starts over at 1.005 s.
        let gyro_x =
            |t_s| mpu6050::RawSample::from_burst(&part.make_sample(0, t_s).bytes).gyro_lsb[0];
        assert_eq!(gyro_x(0.0), 131);
        assert_eq!(gyro_x(0.5), 3 * 131);
        assert_eq!(gyro_x(1.005), 131);
        assert_eq!(gyro_x(1.010), 2 * 131);
    }

    #[test]
    fn device_reset_puts_it_back_to_sleep() {
        let mut part = SimulatedMpu6050::new(0x68, level_fixture(), Faults::default());
        write(&mut part, reg::PWR_MGMT_1, 0x01);
        write(&mut part, reg::SMPLRT_DIV, 9);
        write(&mut part, reg::PWR_MGMT_1, 0x80);
        assert!(part.is_asleep());
        assert_eq!(part.register(reg::SMPLRT_DIV), 0);
    }

    #[test]
    fn faults_show_as_configured() {
        let faults = Faults {
            vanish: Some((0.5, 1.0)),
            ones: Some((2.0, 3.0)),
            who_am_i: Some(0x70),
            ..Faults::default()
        };
        let mut part = SimulatedMpu6050::new(0x68, level_fixture(), faults);
        assert_eq!(read(&mut part, reg::WHO_AM_I, 1), [0x70]);
        write(&mut part, reg::PWR_MGMT_1, 0x01);
        part.advance(0.6);
        assert!(!part.start(0x68 << 1));
        part.advance(1.0);
        assert!(part.is_asleep(), "back from a power cycle");
        part.advance(2.5);
        assert_eq!(read(&mut part, reg::WHO_AM_I, 1), [0xFF]);
        let mut absent = SimulatedMpu6050::new(
            0x68,
            level_fixture(),
            Faults {
                absent: true,
                ..Faults::default()
            },
        );
        assert!(!absent.start(0x68 << 1));
        assert_eq!(absent.activity().refused, 1);
    }

    #[test]
    fn frozen_readings_repeat_while_data_ready_still_pulses() {
        let faults = Faults {
            frozen: Some((0.0075, 0.0125)),
            ..Faults::default()
        };
        let mut part = SimulatedMpu6050::new(0x68, level_fixture(), faults);
        write(&mut part, reg::SMPLRT_DIV, 4);
        write(&mut part, reg::CONFIG, 3);
        write(&mut part, reg::INT_ENABLE, 1);
        write(&mut part, reg::PWR_MGMT_1, 0x01);
        // The burst: gyro x is bytes 8 and 9.
        let gyro_x =
            |part: &mut SimulatedMpu6050| read(part, reg::ACCEL_XOUT_H, 14)[8..10].to_vec();
        assert!(part.advance(0.005));
        let before = gyro_x(&mut part);
        assert!(part.advance(0.010), "a sample is still made");
        assert_eq!(
            gyro_x(&mut part),
            before,
            "with the bytes of the one before"
        );
        assert!(part.advance(0.015));
        assert_ne!(gyro_x(&mut part), before, "and live again after the fault");
    }
}
