//! The application: bring the sensor up (and keep retrying while it is not
//! there), read every sample when its data-ready pulse arrives, and print the
//! raw readings (the thesis's "raw data" view) at the display rate. On-chip
//! fusion plugs into [`App::sample`].

mod keys;

use crate::board::Board;
use crate::drivers::clock::Clock;
use crate::drivers::exint::DataReadyPin;
use crate::drivers::stack;
use crate::drivers::twi::{Twi, TwiError};
use crate::drivers::usart::Serial;
use crate::drivers::watchdog::{ResetCause, Watchdog};
use fusion::RawSample;
use keys::Command;
use mpu6050::register::ADDRESS_AD0_LOW;
use mpu6050::{Config, Error as SensorError, Identity, Mpu6050};
use ufmt::{uWrite, uwrite};

/// Lines per second on the terminal; the sensor is read at its full rate.
const DISPLAY_HZ: u32 = 20;
/// Retry period for an absent sensor, µs.
const RETRY_US: u32 = 1_000_000;
/// A sensor silent for this long has stopped, µs.
const SILENCE_US: u32 = 100_000;
/// Room a streamed line needs in the transmit buffer, bytes.
const LINE_CAPACITY: usize = 96;

/// Where the sensor is.
#[derive(Clone, Copy)]
enum SensorState {
    /// Not answering; try again at `retry_at_us`.
    Absent { retry_at_us: u32 },
    /// Sampling.
    Running,
}

/// The firmware.
pub struct App {
    serial: Serial,
    clock: Clock,
    data_ready: DataReadyPin,
    watchdog: Watchdog,
    reset_cause: ResetCause,
    sensor: Mpu6050<Twi>,
    sensor_config: Config,
    state: SensorState,
    /// No INT edge arrived after configuration: poll INT_STATUS instead.
    polling: bool,
    /// A data-ready pulse was taken but its sample not yet read.
    sample_pending: bool,
    /// Lines are being streamed (`E` toggles).
    streaming: bool,
    samples_per_line: u16,
    samples_since_line: u16,
    last_sample_us: u32,
    /// Samples read since the sensor came up.
    samples: u32,
    /// Data-ready pulses that came while the previous sample was unread.
    missed: u32,
}

impl App {
    /// The application on `board`, before anything is sent.
    pub fn new(board: Board) -> Self {
        let sensor_config = Config::default();
        let samples_per_line = (sensor_config.sample_rate_hz() / DISPLAY_HZ).max(1) as u16;
        Self {
            serial: board.serial,
            clock: board.clock,
            data_ready: board.data_ready,
            watchdog: board.watchdog,
            reset_cause: board.reset_cause,
            sensor: Mpu6050::new(board.i2c, ADDRESS_AD0_LOW),
            sensor_config,
            state: SensorState::Absent { retry_at_us: 0 },
            polling: false,
            sample_pending: false,
            streaming: true,
            samples_per_line,
            samples_since_line: 0,
            last_sample_us: 0,
            samples: 0,
            missed: 0,
        }
    }

    /// Runs forever.
    pub fn run(mut self) -> ! {
        self.print_banner();
        loop {
            self.watchdog.feed();
            while let Some(byte) = self.serial.read_byte() {
                self.on_key(byte);
            }
            match self.state {
                SensorState::Absent { retry_at_us } => {
                    // Due once the clock has passed `retry_at_us` (modulo 2³²).
                    if self.clock.micros().wrapping_sub(retry_at_us) < u32::MAX / 2 {
                        self.bring_up_sensor();
                    }
                }
                SensorState::Running => self.sample(),
            }
        }
    }

    fn print_banner(&mut self) {
        let c = self.sensor_config;
        let s = &mut self.serial;
        let _ = uwrite!(
            s,
            "imu-fusion firmware-avr {}\r\n",
            env!("CARGO_PKG_VERSION")
        );
        let _ = uwrite!(
            s,
            "config: rate {} Hz, dlpf {}, gyro +-{} dps, accel +-{} g, display {} Hz\r\n",
            c.sample_rate_hz(),
            c.dlpf as u8,
            c.gyro_range.full_scale_dps() as u16,
            c.accel_range.full_scale_g() as u8,
            DISPLAY_HZ
        );
        let _ = uwrite!(
            s,
            "ram: static {} B, stack peak {} B, of 2048\r\n",
            stack::static_bytes() as u16,
            stack::peak_stack_bytes() as u16
        );
        if self.reset_cause == ResetCause::Watchdog {
            let _ = s.write_str("error: watchdog reset (the firmware hung)\r\n");
        }
        let _ = s.write_str("calibration: none (on-chip fusion comes next)\r\n");
        let _ = s.write_str(keys::HELP);
    }

    /// Resets, wakes, identifies and configures the sensor; on success starts
    /// sampling, else schedules a retry.
    fn bring_up_sensor(&mut self) {
        match self.sensor.init(&mut self.clock, &self.sensor_config) {
            Ok(identity) => {
                match identity {
                    Identity::Genuine => {
                        let _ = self.serial.write_str("sensor: MPU-6050 ready\r\n");
                    }
                    Identity::Clone(id) => {
                        let _ = uwrite!(
                            self.serial,
                            "warning: WHO_AM_I 0x{} is a clone\r\n",
                            Hex(id)
                        );
                    }
                }
                self.start_sampling();
            }
            Err(error) => self.fault(&error),
        }
    }

    fn start_sampling(&mut self) {
        // Wait for a data-ready pulse; none within three periods means INT is
        // not wired: poll INT_STATUS instead.
        let _ = self.data_ready.take();
        let start = self.clock.micros();
        let timeout = 3 * self.sensor_config.sample_period_us();
        let mut pulsed = false;
        while !pulsed && self.clock.micros().wrapping_sub(start) < timeout {
            pulsed = self.data_ready.take() > 0;
        }
        self.polling = !pulsed;
        self.sample_pending = pulsed;
        if self.polling {
            let _ = self
                .serial
                .write_str("sensor: no pulse on INT (D2); polling\r\n");
        }
        self.last_sample_us = self.clock.micros();
        self.state = SensorState::Running;
    }

    /// Reports `error` and schedules a retry of the bring-up.
    fn fault(&mut self, error: &SensorError<TwiError>) {
        let s = &mut self.serial;
        let _ = match error {
            SensorError::Bus(TwiError::AddressNack) => {
                s.write_str("error: no sensor at 0x68; retrying every 1 s\r\n")
            }
            SensorError::Bus(bus) => {
                uwrite!(s, "error: i2c {}; retrying\r\n", bus_error_name(*bus))
            }
            SensorError::UnknownDevice(id) => uwrite!(
                s,
                "error: WHO_AM_I 0x{} is no MPU-6050; retrying\r\n",
                Hex(*id)
            ),
            SensorError::ConfigMismatch { register, .. } => uwrite!(
                s,
                "error: register 0x{} lost its value; retrying\r\n",
                Hex(*register)
            ),
        };
        self.retry_later();
    }

    fn retry_later(&mut self) {
        self.state = SensorState::Absent {
            retry_at_us: self.clock.micros().wrapping_add(RETRY_US),
        };
    }

    fn sample_due(&mut self) -> Result<bool, SensorError<TwiError>> {
        if core::mem::take(&mut self.sample_pending) {
            Ok(true)
        } else if self.polling {
            self.sensor.data_ready()
        } else {
            let pulses = self.data_ready.take();
            self.missed = self
                .missed
                .saturating_add(u32::from(pulses.saturating_sub(1)));
            Ok(pulses > 0)
        }
    }

    /// Reads the sample if one is due, and watches for a sensor that went
    /// quiet or returns garbage.
    fn sample(&mut self) {
        let due = match self.sample_due() {
            Ok(due) => due,
            Err(error) => return self.lost(&error),
        };
        let now = self.clock.micros();
        if !due {
            if now.wrapping_sub(self.last_sample_us) > SILENCE_US {
                let _ = self
                    .serial
                    .write_str("error: sensor sends no samples; restarting it\r\n");
                self.state = SensorState::Absent { retry_at_us: now };
            }
            return;
        }
        let raw = match self.sensor.read_sample() {
            Ok(raw) => raw,
            Err(error) => return self.lost(&error),
        };
        if raw.to_burst() == [0xFF; RawSample::BURST_LEN] {
            let _ = self
                .serial
                .write_str("error: sensor returns only 0xFF; paused\r\n");
            return self.retry_later();
        }
        self.last_sample_us = now;
        self.samples = self.samples.wrapping_add(1);
        self.samples_since_line += 1;
        if self.samples_since_line >= self.samples_per_line {
            self.samples_since_line = 0;
            if self.streaming {
                self.print_raw(now, &raw);
            }
        }
    }

    fn lost(&mut self, error: &SensorError<TwiError>) {
        let _ = self.serial.write_str("error: sensor lost; paused\r\n");
        self.fault(error);
    }

    /// One Serial Plotter line of raw LSB: `t_ms:…,n:…,ax:…,…,gz:…,temp:…`.
    fn print_raw(&mut self, now_us: u32, raw: &RawSample) {
        if self.serial.free_space() < LINE_CAPACITY {
            return; // a slow link loses lines, never samples
        }
        let [ax, ay, az] = raw.accel_lsb;
        let [gx, gy, gz] = raw.gyro_lsb;
        let _ = uwrite!(
            self.serial,
            "t_ms:{},n:{},ax:{},ay:{},az:{},gx:{},gy:{},gz:{},temp:{},missed:{}\r\n",
            now_us / 1000,
            self.samples,
            ax,
            ay,
            az,
            gx,
            gy,
            gz,
            raw.temperature_lsb,
            self.missed
        );
    }

    fn on_key(&mut self, byte: u8) {
        match Command::from_key(byte) {
            Some(Command::Status) => self.print_banner(),
            Some(Command::End) => self.streaming = !self.streaming,
            Some(Command::Help) => {
                let _ = self.serial.write_str(keys::HELP);
            }
            None => {}
        }
    }
}

/// A byte in hexadecimal (two digits).
struct Hex(u8);

impl ufmt::uDisplay for Hex {
    fn fmt<W: uWrite + ?Sized>(&self, f: &mut ufmt::Formatter<'_, W>) -> Result<(), W::Error> {
        const DIGITS: &[u8; 16] = b"0123456789abcdef";
        f.write_char(DIGITS[usize::from(self.0 >> 4)] as char)?;
        f.write_char(DIGITS[usize::from(self.0 & 0xF)] as char)
    }
}

fn bus_error_name(error: TwiError) -> &'static str {
    match error {
        TwiError::AddressNack => "address nack",
        TwiError::DataNack => "data nack",
        TwiError::ArbitrationLost => "arbitration lost",
        TwiError::BusError => "bus error",
        TwiError::Timeout => "timeout (bus recovered)",
    }
}
