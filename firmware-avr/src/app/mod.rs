//! The application: bring the sensor up (and keep retrying while it is not
//! there, answers garbage or its readings freeze), read every sample when
//! its data-ready pulse arrives, and report
//! the raw readings: as text lines at the display rate (the thesis's "raw
//! data" view), or, after the `X` key, as binary frames for every sample
//! (docs/protocol.md). On-chip fusion plugs into [`App::sample`].

mod keys;
mod text;

use firmware_avr::board::Board;
use firmware_avr::burst;
use firmware_avr::drivers::clock::Clock;
use firmware_avr::drivers::exint::DataReadyPin;
use firmware_avr::drivers::flash_text::FlashText;
use firmware_avr::drivers::stack;
use firmware_avr::drivers::twi::{Twi, TwiError};
use firmware_avr::drivers::usart::Serial;
use firmware_avr::drivers::watchdog::{ResetCause, Watchdog};
use keys::Command;
use mpu6050::register::ADDRESS_AD0_LOW;
use mpu6050::RawSample;
use mpu6050::{Config, Error as SensorError, Identity, Mpu6050};
use protocol::{error_code, DeviceInfo, EventFrame, EventKind, Message, RawFrame, MAX_FRAME};
use text::{Decimal, Line};
use ufmt::{uDisplay, uWrite, uwrite};

/// Lines per second on the terminal; the sensor is read at its full rate.
const DISPLAY_HZ: u32 = 20;
/// The sample rates `+` and `-` step through, Hz (1 kHz / 10, 5, 2, 1).
const SAMPLE_RATES_HZ: [u32; 4] = [100, 200, 500, 1000];
/// Retry period for an absent sensor, µs.
const RETRY_US: u32 = 1_000_000;
/// A sensor silent for this long has stopped, µs.
const SILENCE_US: u32 = 100_000;
/// Keys taken from the serial port per pass of the main loop.
const KEYS_PER_PASS: u8 = 4;
/// Room the reply to an unknown key needs in the transmit buffer: it is
/// dropped rather than waited for, so that a stream of them never blocks.
const UNKNOWN_KEY_REPLY: usize = 40;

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
    /// A data-ready pulse was taken but its sample not yet read: its time, µs.
    sample_pending: Option<u32>,
    /// Lines are being streamed (`E` toggles).
    streaming: bool,
    /// Lines hold the readings alone, for a plotter (`P` toggles).
    plotter: bool,
    samples_per_line: u16,
    samples_since_line: u16,
    last_sample_us: u32,
    /// Samples read since the sensor came up.
    samples: u32,
    /// Data-ready pulses that came while the previous sample was unread.
    missed: u32,
    /// Binary frames instead of text.
    binary: bool,
    /// Sequence number of the next frame (incremented for frames the link
    /// had no room for too, so the host counts them as dropped).
    sequence: u16,
    /// WHO_AM_I of the sensor that answered last.
    who_am_i: u8,
    /// The latest sample's bytes, and how many samples in a row repeated
    /// them exactly: a live MPU-6050's noise never does for long.
    last_burst: [u8; RawSample::BURST_LEN],
    repeats: u16,
    /// Repeats that mean the readings froze: a quarter of a second of them.
    frozen_after: u16,
}

/// `major.minor.patch` of this firmware.
const VERSION: [u8; 3] = [
    parse_u8(env!("CARGO_PKG_VERSION_MAJOR")),
    parse_u8(env!("CARGO_PKG_VERSION_MINOR")),
    parse_u8(env!("CARGO_PKG_VERSION_PATCH")),
];

/// A decimal number of at most 255, at compile time.
const fn parse_u8(text: &str) -> u8 {
    let bytes = text.as_bytes();
    let mut value: u8 = 0;
    let mut i = 0;
    while i < bytes.len() {
        value = value * 10 + (bytes[i] - b'0');
        i += 1;
    }
    value
}

impl App {
    /// The application on `board`, before anything is sent.
    pub fn new(board: Board) -> Self {
        let sensor_config = Config::default();
        let samples_per_line = samples_per_line(&sensor_config);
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
            sample_pending: None,
            streaming: true,
            plotter: false,
            samples_per_line,
            samples_since_line: 0,
            last_sample_us: 0,
            samples: 0,
            missed: 0,
            binary: false,
            sequence: 0,
            who_am_i: 0,
            last_burst: [0; RawSample::BURST_LEN],
            repeats: 0,
            frozen_after: frozen_after(&sensor_config),
        }
    }

    /// Runs forever.
    pub fn run(mut self) -> ! {
        self.print_banner();
        loop {
            self.watchdog.feed();
            // A few keys a pass: a stream of bytes (an echoing terminal, a
            // host at another baud) never keeps the loop from sampling and
            // feeding the watchdog.
            for _ in 0..KEYS_PER_PASS {
                let Some(byte) = self.serial.read_byte() else {
                    break;
                };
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

    /// In text mode, formats one line with `write` and sends it whole,
    /// waiting for room: for status lines and replies to keys, never for
    /// samples. A line is cut at [`Line::CAPACITY`] bytes (today's are at
    /// most about 80). (Every text goes through a [`Line`], so that the
    /// formatting code exists for one writer only.)
    fn tell(&mut self, write: impl FnOnce(&mut Line)) {
        if self.binary {
            return;
        }
        let mut line = Line::new();
        write(&mut line);
        self.serial.write_blocking(line.as_bytes());
    }

    /// Sends `message` as the next frame in binary mode; a frame the link has
    /// no room for is skipped, but its sequence number is used up.
    fn send_frame(&mut self, message: &Message) {
        if !self.binary {
            return;
        }
        let mut frame = [0u8; MAX_FRAME];
        let len = message.encode(self.sequence, &mut frame);
        self.sequence = self.sequence.wrapping_add(1);
        if self.serial.free_space() >= len {
            self.serial.try_write(&frame[..len]);
        }
    }

    fn event(&mut self, kind: EventKind, value: u16) {
        let t_us = self.clock.micros();
        self.send_frame(&Message::Event(EventFrame { t_us, kind, value }));
    }

    fn send_device_info(&mut self) {
        let c = self.sensor_config;
        let info = DeviceInfo {
            firmware_version: VERSION,
            who_am_i: self.who_am_i,
            sample_rate_hz: c.sample_rate_hz() as u16,
            dlpf: c.dlpf as u8,
            gyro_full_scale_dps: c.gyro_range.full_scale_dps(),
            accel_full_scale_g: c.accel_range.full_scale_g(),
            fixed_point: 0,
            calibrated: 0,
            gyro_bias_mdps: [0; 3],
            accel_offset_ug: [0; 3],
        };
        self.send_frame(&Message::DeviceInfo(info));
    }

    fn print_banner(&mut self) {
        if self.binary {
            return self.send_device_info();
        }
        let c = self.sensor_config;
        let [major, minor, patch] = VERSION.map(|part| Decimal(part.into()));
        self.tell(|s| {
            let _ = uwrite!(
                s,
                "{}{}.{}.{}{}",
                firmware_avr::flash!("firmware: imu-fusion firmware-avr "),
                major,
                minor,
                patch,
                firmware_avr::flash!("\r\n")
            );
        });
        self.tell(|s| {
            let _ = uwrite!(
                s,
                "{}{}{}{}{}{}{}{}{}{}{}",
                firmware_avr::flash!("config: rate "),
                Decimal(c.sample_rate_hz() as i32),
                firmware_avr::flash!(" Hz, dlpf "),
                Decimal(c.dlpf as i32),
                firmware_avr::flash!(", gyro +-"),
                Decimal(c.gyro_range.full_scale_dps().into()),
                firmware_avr::flash!(" dps, accel +-"),
                Decimal(c.accel_range.full_scale_g().into()),
                firmware_avr::flash!(" g, display "),
                Decimal(DISPLAY_HZ as i32),
                firmware_avr::flash!(" Hz\r\n")
            );
        });
        self.tell(|s| {
            let _ = uwrite!(
                s,
                "{}{}{}{}{}",
                firmware_avr::flash!("ram: static "),
                Decimal(stack::static_bytes() as i32),
                firmware_avr::flash!(" B, stack peak "),
                Decimal(stack::peak_stack_bytes() as i32),
                firmware_avr::flash!(" B, of 2048\r\n")
            );
        });
        if self.reset_cause == ResetCause::Watchdog {
            self.say(firmware_avr::flash!(
                "error: watchdog reset (the firmware hung)\r\n"
            ));
        }
        self.say(firmware_avr::flash!(
            "calibration: none (on-chip fusion comes next)\r\n"
        ));
        self.say(keys::help());
    }

    /// Resets, wakes, identifies and configures the sensor; on success starts
    /// sampling, else schedules a retry.
    fn bring_up_sensor(&mut self) {
        match self.sensor.init(&mut self.clock, &self.sensor_config) {
            Ok(identity) => {
                self.who_am_i = identity.who_am_i();
                match identity {
                    Identity::Genuine => {
                        self.say(firmware_avr::flash!("sensor: MPU-6050 ready\r\n"));
                    }
                    Identity::Clone(id) => self.tell(|s| {
                        let _ = uwrite!(
                            s,
                            "{}{}{}",
                            firmware_avr::flash!("warning: WHO_AM_I 0x"),
                            Hex(id),
                            firmware_avr::flash!(" is a clone\r\n")
                        );
                    }),
                }
                self.event(EventKind::SensorReady, u16::from(self.who_am_i));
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
        self.sample_pending = None;
        while self.sample_pending.is_none() && self.clock.micros().wrapping_sub(start) < timeout {
            let (pulses, at_us) = self.data_ready.take();
            self.sample_pending = (pulses > 0).then_some(at_us);
        }
        self.polling = self.sample_pending.is_none();
        if !self.polling {
            // Pulses start bursts under interrupts from now on (see
            // `next_sample`); the pulse seen here is left to them, as a late
            // blocking read could return a newer sample under its time.
            self.sample_pending = None;
        }
        burst::enable(ADDRESS_AD0_LOW, !self.polling);
        if self.polling {
            self.say(firmware_avr::flash!(
                "sensor: no pulse on INT (D2); polling\r\n"
            ));
        }
        self.last_sample_us = self.clock.micros();
        self.repeats = 0;
        self.state = SensorState::Running;
    }

    /// Prints `text` (a whole line) in text mode; nothing in binary mode.
    fn say(&mut self, text: FlashText) {
        if !self.binary {
            let serial = &mut self.serial;
            text.for_each_chunk(|chunk| serial.write_blocking(chunk));
        }
    }

    /// Tells the user: `text` in text mode, an event frame in binary mode.
    fn report(&mut self, text: FlashText, kind: EventKind, value: u16) {
        self.say(text);
        self.event(kind, value);
    }

    /// Reports `error` and schedules a retry of the bring-up.
    fn fault(&mut self, error: &SensorError<TwiError>) {
        let code = match error {
            SensorError::Bus(TwiError::AddressNack) => error_code::ABSENT,
            SensorError::Bus(_) => error_code::BUS,
            SensorError::UnknownDevice(_) => error_code::UNKNOWN_DEVICE,
            SensorError::ConfigMismatch { .. } => error_code::CONFIG_MISMATCH,
        };
        self.tell(|s| {
            let _ = match error {
                SensorError::Bus(TwiError::AddressNack) => {
                    uwrite!(
                        s,
                        "{}",
                        firmware_avr::flash!("error: no sensor at 0x68; retrying every 1 s\r\n")
                    )
                }
                SensorError::Bus(bus) => {
                    uwrite!(
                        s,
                        "{}{}{}",
                        firmware_avr::flash!("error: i2c "),
                        BusErrorName(*bus),
                        firmware_avr::flash!("; retrying\r\n")
                    )
                }
                SensorError::UnknownDevice(id) => uwrite!(
                    s,
                    "{}{}{}",
                    firmware_avr::flash!("error: WHO_AM_I 0x"),
                    Hex(*id),
                    firmware_avr::flash!(" is no MPU-6050; retrying\r\n")
                ),
                SensorError::ConfigMismatch { register, .. } => uwrite!(
                    s,
                    "{}{}{}",
                    firmware_avr::flash!("error: register 0x"),
                    Hex(*register),
                    firmware_avr::flash!(" lost its value; retrying\r\n")
                ),
            };
        });
        self.event(EventKind::Error, code);
        self.retry_later();
    }

    fn retry_later(&mut self) {
        burst::enable(ADDRESS_AD0_LOW, false);
        self.state = SensorState::Absent {
            retry_at_us: self.clock.micros().wrapping_add(RETRY_US),
        };
    }

    /// The next sample and its time, if one is ready: read under interrupts
    /// when its data-ready pulse came (the normal case), or here and now when
    /// the first pulse was taken while starting, or when polling.
    fn next_sample(&mut self) -> Result<Option<(u32, RawSample)>, SensorError<TwiError>> {
        if let Some(at_us) = self.sample_pending.take() {
            return Ok(Some((at_us, self.sensor.read_sample()?)));
        }
        if self.polling {
            if !self.sensor.data_ready()? {
                return Ok(None);
            }
            let at_us = self.clock.micros();
            return Ok(Some((at_us, self.sensor.read_sample()?)));
        }
        if let Some(error) = burst::take_error() {
            if error == TwiError::Timeout {
                // No burst may start while the bus is bit-banged free.
                burst::enable(ADDRESS_AD0_LOW, false);
                self.sensor.bus_mut().recover();
            }
            return Err(SensorError::Bus(error));
        }
        self.missed = self
            .missed
            .saturating_add(u32::from(burst::take_overruns()));
        Ok(burst::take_sample().map(|(at_us, bytes)| (at_us, RawSample::from_burst(&bytes))))
    }

    /// Reads the sample if one is due, and watches for a sensor that went
    /// quiet or returns garbage.
    fn sample(&mut self) {
        let next = match self.next_sample() {
            Ok(next) => next,
            Err(error) => return self.lost(&error),
        };
        let Some((now, raw)) = next else {
            let now = self.clock.micros();
            if now.wrapping_sub(self.last_sample_us) > SILENCE_US {
                self.report(
                    firmware_avr::flash!("error: sensor sends no samples; restarting it\r\n"),
                    EventKind::SensorLost,
                    error_code::SILENT,
                );
                self.state = SensorState::Absent { retry_at_us: now };
                burst::enable(ADDRESS_AD0_LOW, false);
            }
            return;
        };
        let burst = raw.to_burst();
        if burst == [0xFF; RawSample::BURST_LEN] {
            self.report(
                firmware_avr::flash!("error: sensor returns only 0xFF; paused\r\n"),
                EventKind::Error,
                error_code::ALL_ONES,
            );
            return self.retry_later();
        }
        if burst == self.last_burst {
            self.repeats = self.repeats.saturating_add(1);
            if self.repeats >= self.frozen_after {
                self.report(
                    firmware_avr::flash!(
                        "error: sensor readings frozen (the same for 0.25 s); restarting it\r\n"
                    ),
                    EventKind::Error,
                    error_code::FROZEN,
                );
                return self.retry_later();
            }
        } else {
            self.last_burst = burst;
            self.repeats = 0;
        }
        self.last_sample_us = now;
        self.samples = self.samples.wrapping_add(1);
        if self.binary {
            // Every sample, not only the displayed ones.
            return self.send_frame(&Message::Raw(RawFrame {
                t_us: now,
                accel_lsb: raw.accel_lsb,
                temperature_lsb: raw.temperature_lsb,
                gyro_lsb: raw.gyro_lsb,
            }));
        }
        self.samples_since_line += 1;
        if self.samples_since_line >= self.samples_per_line {
            self.samples_since_line = 0;
            if self.streaming {
                self.print_raw(now, &raw);
            }
        }
    }

    fn lost(&mut self, error: &SensorError<TwiError>) {
        self.report(
            firmware_avr::flash!("error: sensor lost; paused\r\n"),
            EventKind::SensorLost,
            0,
        );
        self.fault(error);
    }

    /// One line of raw LSB, `label:value` pairs: `t_ms:…,n:…,ax:…,…,gz:…,
    /// temp:…,missed:…`, or in the plotter view `ax:…,…,gz:…,temp:…` alone.
    fn print_raw(&mut self, now_us: u32, raw: &RawSample) {
        if self.serial.free_space() < Line::CAPACITY {
            return; // a slow link loses lines, never samples
        }
        let [ax, ay, az] = raw.accel_lsb;
        let [gx, gy, gz] = raw.gyro_lsb;
        let mut line = Line::new();
        let s = &mut line;
        if !self.plotter {
            let _ = uwrite!(
                s,
                "{}{}{}{}{}",
                firmware_avr::flash!("t_ms:"),
                Decimal((now_us / 1000) as i32),
                firmware_avr::flash!(",n:"),
                Decimal(self.samples as i32),
                firmware_avr::flash!(",")
            );
        }
        let _ = uwrite!(
            s,
            "{}{}{}{}{}{}{}{}{}{}{}{}{}{}",
            firmware_avr::flash!("ax:"),
            Decimal(i32::from(ax)),
            firmware_avr::flash!(",ay:"),
            Decimal(i32::from(ay)),
            firmware_avr::flash!(",az:"),
            Decimal(i32::from(az)),
            firmware_avr::flash!(",gx:"),
            Decimal(i32::from(gx)),
            firmware_avr::flash!(",gy:"),
            Decimal(i32::from(gy)),
            firmware_avr::flash!(",gz:"),
            Decimal(i32::from(gz)),
            firmware_avr::flash!(",temp:"),
            Decimal(i32::from(raw.temperature_lsb))
        );
        if !self.plotter {
            let _ = uwrite!(
                s,
                "{}{}",
                firmware_avr::flash!(",missed:"),
                Decimal(self.missed as i32)
            );
        }
        let _ = uwrite!(s, "{}", firmware_avr::flash!("\r\n"));
        self.serial.try_write(line.as_bytes());
    }

    /// Moves the sample rate one step along [`SAMPLE_RATES_HZ`] and
    /// reconfigures the sensor.
    fn step_sample_rate(&mut self, step: i8) {
        let current = self.sensor_config.sample_rate_hz();
        let index = SAMPLE_RATES_HZ
            .iter()
            .position(|&r| r == current)
            .unwrap_or(1);
        let next = (index as i8 + step).clamp(0, SAMPLE_RATES_HZ.len() as i8 - 1) as usize;
        let Some(config) = Config::at_rate(SAMPLE_RATES_HZ[next]) else {
            return;
        };
        self.sensor_config = config;
        self.samples_per_line = samples_per_line(&config);
        self.frozen_after = frozen_after(&config);
        if let SensorState::Running = self.state {
            if let Err(error) = self.sensor.configure(&config) {
                return self.fault(&error);
            }
            let _ = self.data_ready.take();
            self.last_sample_us = self.clock.micros();
        }
        self.print_banner();
    }

    fn on_key(&mut self, byte: u8) {
        match Command::from_key(byte) {
            Some(Command::Status) => self.print_banner(),
            Some(Command::End) => {
                self.streaming = !self.streaming;
                self.say(if self.streaming {
                    firmware_avr::flash!("lines: resumed\r\n")
                } else {
                    firmware_avr::flash!("lines: paused (E resumes)\r\n")
                });
            }
            Some(mode @ (Command::Binary | Command::Text)) => {
                let was_binary = self.binary;
                self.binary = mode == Command::Binary;
                if self.binary && !was_binary {
                    // Ends the text before it, so the first frame stands alone.
                    self.serial.write_blocking(&[0]);
                }
                self.print_banner();
            }
            Some(Command::FasterSampling) => self.step_sample_rate(1),
            Some(Command::SlowerSampling) => self.step_sample_rate(-1),
            Some(Command::Baud(baud)) => {
                self.tell(|s| {
                    let _ = uwrite!(
                        s,
                        "{}{}{}",
                        firmware_avr::flash!("serial: now "),
                        Decimal(baud.bits_per_second() as i32),
                        firmware_avr::flash!(" baud\r\n")
                    );
                });
                self.serial.set_baud(baud);
            }
            Some(Command::Plotter) => {
                self.plotter = !self.plotter;
                self.say(if self.plotter {
                    firmware_avr::flash!(
                        "plotter: on, the seven readings alone (P for full lines)\r\n"
                    )
                } else {
                    firmware_avr::flash!("plotter: off, full lines\r\n")
                });
            }
            Some(Command::Help) => self.say(keys::help()),
            // A printable key that means nothing (line ends and spaces a
            // terminal sends are not keys), when there is room to say so.
            None if byte.is_ascii_graphic() && self.serial.free_space() >= UNKNOWN_KEY_REPLY => {
                // `':'` would be a label and a value to a plotter: that key
                // alone goes unquoted.
                if byte == b':' {
                    self.say(firmware_avr::flash!(
                        "error: unknown key : (? for help)\r\n"
                    ));
                } else {
                    self.tell(|s| {
                        let _ = uwrite!(
                            s,
                            "{}{}{}",
                            firmware_avr::flash!("error: unknown key '"),
                            byte as char,
                            firmware_avr::flash!("' (? for help)\r\n")
                        );
                    });
                }
            }
            None => {}
        }
    }
}

/// Samples between two displayed lines at `config`'s rate.
fn samples_per_line(config: &Config) -> u16 {
    (config.sample_rate_hz() / DISPLAY_HZ).max(1) as u16
}

/// Repeats of one sample's bytes, in a row, that a quarter of a second
/// takes at `config`'s rate (at least 20).
fn frozen_after(config: &Config) -> u16 {
    (config.sample_rate_hz() / 4).max(20) as u16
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

/// A bus error's name, printed from flash.
struct BusErrorName(TwiError);

impl uDisplay for BusErrorName {
    fn fmt<W: uWrite + ?Sized>(&self, f: &mut ufmt::Formatter<'_, W>) -> Result<(), W::Error> {
        match self.0 {
            TwiError::AddressNack => uwrite!(f, "{}", firmware_avr::flash!("address nack")),
            TwiError::DataNack => uwrite!(f, "{}", firmware_avr::flash!("data nack")),
            TwiError::ArbitrationLost => uwrite!(f, "{}", firmware_avr::flash!("arbitration lost")),
            TwiError::BusError => uwrite!(f, "{}", firmware_avr::flash!("bus error")),
            TwiError::Timeout => uwrite!(f, "{}", firmware_avr::flash!("timeout (bus recovered)")),
        }
    }
}
