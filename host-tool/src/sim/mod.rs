//! The firmware in the cycle-accurate simulator: simavr (through `avr-tester`)
//! runs the real ELF on a simulated ATmega328P at 16 MHz, with a simulated
//! MPU-6050 on the TWI bus whose data-ready output drives D2 (INT0).

pub mod chip_pipeline;
pub mod mpu6050;
pub mod pty;

use crate::fixture::Fixture;
use avr_tester::{AvrTester, TwiPacket};
use std::cell::{Ref, RefCell};
use std::path::{Path, PathBuf};
use std::rc::Rc;

pub use self::mpu6050::{Activity, Faults, ServedSample, SimulatedMpu6050};

/// CPU clock of the Uno, Hz.
pub const CPU_HZ: u64 = 16_000_000;
/// Length of the MPU-6050's data-ready pulse, µs (INT_PIN_CFG pulse mode).
const INT_PULSE_US: u64 = 50;
/// How often the simulated sensor is looked at, CPU cycles (2 µs).
const SENSOR_TICK_CYCLES: u64 = 32;
/// A step this long can only be simavr restarting its cycle counter after a
/// watchdog reset.
const RESET_STEP_CYCLES: u64 = 1 << 40;

/// The firmware ELF that `firmware-avr` builds (`cargo build --release --bin firmware-avr`).
pub fn default_elf() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../firmware-avr/target/avr-none/release/firmware-avr.elf")
}

/// A running simulation.
pub struct Simulation {
    avr: AvrTester,
    sensor: Rc<RefCell<SimulatedMpu6050>>,
    cycles: u64,
    int_low_at: Option<u64>,
    output: Vec<u8>,
    resets: u32,
}

impl Simulation {
    /// Loads `elf` with a sensor at 0x68 replaying `fixture` with `faults`.
    pub fn new(elf: &Path, fixture: Fixture, faults: Faults) -> Result<Self, String> {
        // simavr exits the process on a bad path, so check it first.
        if !elf.is_file() {
            return Err(format!(
                "no firmware at {}: build it with `cd firmware-avr && cargo build --release --bin firmware-avr`",
                elf.display()
            ));
        }
        let mut avr = AvrTester::atmega328p().with_clock_of_16_mhz().load(elf);
        let sensor = Rc::new(RefCell::new(SimulatedMpu6050::new(
            ::mpu6050::register::ADDRESS_AD0_LOW,
            fixture,
            faults,
        )));
        let bus_side = Rc::clone(&sensor);
        avr.twi0().attach_slave_fn(move |packet: TwiPacket| {
            let mut part = bus_side.borrow_mut();
            if packet.is_start() {
                part.start(packet.addr).then(|| packet.respond_ack())
            } else if packet.is_stop() {
                part.stop();
                Some(packet.respond_ack())
            } else if packet.is_write() {
                part.write(packet.data).then(|| packet.respond_ack())
            } else if packet.is_read() {
                Some(packet.respond_data(part.read()))
            } else {
                None
            }
        });
        Ok(Self {
            avr,
            sensor,
            cycles: 0,
            int_low_at: None,
            output: Vec::new(),
            resets: 0,
        })
    }

    /// Simulated time since start, s.
    pub fn now_s(&self) -> f64 {
        self.cycles as f64 / CPU_HZ as f64
    }

    /// Runs for `seconds` of simulated time, handing each chunk of serial
    /// output to `on_output` as it appears.
    pub fn run_for(&mut self, seconds: f64, mut on_output: impl FnMut(&[u8])) {
        let end = self.cycles + (seconds * CPU_HZ as f64) as u64;
        while self.cycles < end {
            let tick_end = self.cycles + SENSOR_TICK_CYCLES;
            while self.cycles < tick_end {
                let step = self.avr.run().as_cycles();
                if step >= RESET_STEP_CYCLES {
                    self.resets += 1;
                } else {
                    self.cycles += step;
                }
            }
            self.tick_sensor();
            let bytes: Vec<u8> = self.avr.uart0().read();
            if !bytes.is_empty() {
                on_output(&bytes);
                self.output.extend_from_slice(&bytes);
            }
        }
    }

    fn tick_sensor(&mut self) {
        let now_s = self.now_s();
        if self.sensor.borrow_mut().advance(now_s) {
            self.avr.pins().pd2().set_high();
            self.int_low_at = Some(self.cycles + INT_PULSE_US * CPU_HZ / 1_000_000);
        }
        if self.int_low_at.is_some_and(|at| self.cycles >= at) {
            self.avr.pins().pd2().set_low();
            self.int_low_at = None;
        }
    }

    /// Types `bytes` into the firmware's serial port.
    pub fn send(&mut self, bytes: &[u8]) {
        self.avr.uart0().write(bytes);
    }

    /// Everything the firmware has sent so far.
    pub fn output(&self) -> &[u8] {
        &self.output
    }

    /// Forgets the output kept so far ([`output`](Self::output)): a
    /// simulation that runs for hours hands its output on and keeps none.
    pub fn discard_output(&mut self) {
        self.output.clear();
    }

    /// The output as text (lossy UTF-8).
    pub fn output_text(&self) -> String {
        String::from_utf8_lossy(&self.output).into_owned()
    }

    /// The simulated sensor, to inspect what the firmware did to it.
    pub fn sensor(&self) -> Ref<'_, SimulatedMpu6050> {
        self.sensor.borrow()
    }

    /// Watchdog (or other) resets seen.
    pub fn resets(&self) -> u32 {
        self.resets
    }
}
