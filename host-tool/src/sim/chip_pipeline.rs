//! The fixed-point pipeline on the simulated chip: `firmware-avr`'s
//! `pipeline-bench` binary in simavr, driven over its serial port with the
//! records of `protocol::bench`. Used to check that the ATmega328P computes
//! exactly what the host does, and to count the cycles it takes.

use avr_tester::AvrTester;
use fusion::{EstimatorKind, Fixed, Pipeline};
use mpu6050::RawSample;
use protocol::bench::{self, ChipResult};
use std::path::{Path, PathBuf};

/// Simulated time the chip gets to answer one record, µs (a sample takes a
/// few milliseconds at most).
const ANSWER_TIMEOUT_US: u64 = 500_000;
/// Simulated time the chip gets to boot, ms.
const BOOT_MS: u64 = 5;
/// Simulated time run between looks at the serial port, µs.
const POLL_US: u64 = 20;
/// What simavr's receive FIFO holds, bytes.
const SIMAVR_FIFO_BYTES: usize = 64;
/// The bytes of a longer record written to the chip at once: what its
/// receive ring holds (15 of its 16 slots) and one more, which the UART
/// itself holds.
const PIECE_BYTES: usize = 16;

/// The benchmark ELF that `firmware-avr` builds
/// (`cargo build --release --bin pipeline-bench`).
pub fn default_elf() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../firmware-avr/target/avr-none/release/pipeline-bench.elf")
}

/// RAM use the chip reports, bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RamUse {
    /// `.data` and `.bss`.
    pub static_bytes: u16,
    /// Deepest stack since boot (measured by painting the free RAM).
    pub peak_stack_bytes: u16,
    /// The pipeline's state (`size_of::<Pipeline>()` on the chip).
    pub pipeline_bytes: u16,
}

/// The benchmark firmware running in the simulator.
pub struct ChipPipeline {
    avr: AvrTester,
    received: Vec<u8>,
}

impl ChipPipeline {
    /// Loads `elf` (see [`default_elf`]).
    pub fn new(elf: &Path) -> Result<Self, String> {
        // simavr exits the process on a bad path, so check it first.
        if !elf.is_file() {
            return Err(format!(
                "no benchmark firmware at {}: build it with `cd firmware-avr && cargo build --release --bin pipeline-bench`",
                elf.display()
            ));
        }
        let mut avr = AvrTester::atmega328p().with_clock_of_16_mhz().load(elf);
        // Let it paint its RAM and set up the serial port before talking to it.
        avr.run_for_ms(BOOT_MS);
        Ok(Self {
            avr,
            received: Vec::new(),
        })
    }

    /// Starts a new pipeline on the chip: the default configuration with
    /// `estimator`, the `protocol::flags` bits `flags` and `rate_hz`.
    pub fn configure(
        &mut self,
        estimator: EstimatorKind,
        flags: u8,
        rate_hz: u16,
    ) -> Result<(), String> {
        let reply = self.exchange(&bench::encode_configure(estimator, flags, rate_hz), 1)?;
        match reply[0] {
            bench::READY => Ok(()),
            other => Err(format!("the chip answered 0x{other:02x} to configure")),
        }
    }

    /// Runs one sample (its time and the sensor's 14-byte burst) through
    /// the chip's pipeline.
    pub fn sample(
        &mut self,
        t_us: u32,
        burst: &[u8; RawSample::BURST_LEN],
    ) -> Result<ChipResult, String> {
        let reply = self.exchange(&bench::encode_sample(t_us, burst), bench::RESULT_LEN)?;
        let record: [u8; bench::RESULT_LEN] = reply
            .try_into()
            .expect("exchange returns the length asked for");
        ChipResult::decode(&record)
            .ok_or_else(|| format!("the chip answered 0x{:02x} to a sample", record[0]))
    }

    /// The chip's RAM use so far.
    pub fn ram_use(&mut self) -> Result<RamUse, String> {
        let reply = self.exchange(&[bench::STATUS_REQUEST], bench::STATUS_LEN)?;
        if reply[0] != bench::STATUS {
            return Err(format!(
                "the chip answered 0x{:02x} to a status request",
                reply[0]
            ));
        }
        Ok(RamUse {
            static_bytes: u16::from_le_bytes([reply[1], reply[2]]),
            peak_stack_bytes: u16::from_le_bytes([reply[3], reply[4]]),
            pipeline_bytes: u16::from_le_bytes([reply[5], reply[6]]),
        })
    }

    /// Sends `request` and waits for `reply_len` bytes.
    fn exchange(&mut self, request: &[u8], reply_len: usize) -> Result<Vec<u8>, String> {
        // A record longer than simavr's receive FIFO (64 bytes) loses bytes
        // when written at once (seen with the configure record, 100 bytes),
        // so it goes in pieces the chip's receive ring holds, each given
        // the time it takes on the wire (10 bits a byte at 1 Mbaud) and as
        // much again to be read.
        for piece in request.chunks(PIECE_BYTES) {
            self.avr.uart0().write(piece);
            if request.len() > SIMAVR_FIFO_BYTES {
                self.avr.run_for_us(2 * 10 * piece.len() as u64);
            }
        }
        let mut waited_us = 0;
        while self.received.len() < reply_len {
            if waited_us >= ANSWER_TIMEOUT_US {
                return Err(format!(
                    "the chip sent {} of {reply_len} bytes in {} ms of simulated time",
                    self.received.len(),
                    ANSWER_TIMEOUT_US / 1000
                ));
            }
            self.avr.run_for_us(POLL_US);
            waited_us += POLL_US;
            let bytes: Vec<u8> = self.avr.uart0().read();
            self.received.extend(bytes);
        }
        let rest = self.received.split_off(reply_len);
        Ok(std::mem::replace(&mut self.received, rest))
    }
}

/// What the chip should answer for the sample `(t_us, burst)`: the same
/// computation on the host, with `pipeline` configured as the chip's
/// ([`bench::pipeline_config`]); its cycle counts are zero.
pub fn host_result(
    pipeline: &mut Pipeline<Fixed>,
    t_us: u32,
    burst: &[u8; RawSample::BURST_LEN],
) -> ChipResult {
    pipeline.update(RawSample::from_burst(burst).reading(t_us));
    ChipResult::of_host(pipeline)
}
