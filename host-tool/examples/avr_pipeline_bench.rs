//! Benchmark of the fixed-point pipeline on the ATmega328P: CPU cycles of
//! `Pipeline::update` (with the conversion from LSB) and of the Euler angles,
//! per estimator and smoothing setting, counted by Timer1 at 16 MHz on the
//! chip simavr simulates (`firmware-avr`'s `pipeline-bench` ELF; build it with
//! `cd firmware-avr && cargo build --release --bin pipeline-bench`).
//!
//! `cargo run -p host-tool --release --example avr_pipeline_bench [FIXTURE.csv [SAMPLES]]`
//! (default: all of `fixtures/rotations.csv`; SAMPLES limits each run to its
//! first rows, 5 s of which calibrate).
//!
//! Every answer is also checked against the host's pipeline, bit for bit.

use fusion::{Pipeline, SensorScale, I12F20};
use host_tool::fixture;
use host_tool::sim::chip_pipeline::{default_elf, host_result, ChipPipeline};
use protocol::bench::pipeline_config;
use protocol::{flags, Estimator};
use std::path::PathBuf;
use std::process::ExitCode;

/// CPU cycles per sample at 1 kHz on a 16 MHz Uno.
const CYCLES_AT_1_KHZ: f64 = 16_000.0;

/// Mean and largest of some cycle counts.
fn summary(cycles: &[u32]) -> (f64, u32) {
    let mean = cycles.iter().map(|&c| f64::from(c)).sum::<f64>() / cycles.len().max(1) as f64;
    (mean, cycles.iter().copied().max().unwrap_or(0))
}

fn main() -> ExitCode {
    let path = std::env::args().nth(1).map_or_else(
        || PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../fixtures/rotations.csv"),
        PathBuf::from,
    );
    let limit = match std::env::args().nth(2).map(|arg| arg.parse::<usize>()) {
        None => usize::MAX,
        Some(Ok(samples)) => samples,
        Some(Err(e)) => {
            eprintln!("error: SAMPLES must be a whole number: {e}");
            return ExitCode::FAILURE;
        }
    };
    let rows: Vec<_> = match fixture::read(&path) {
        Ok(fixture) => fixture.rows.into_iter().take(limit).collect(),
        Err(e) => {
            eprintln!("error: {}: {e}", path.display());
            return ExitCode::FAILURE;
        }
    };
    let all = flags::SUBTRACT_AVERAGE | flags::MEDIAN | flags::AVERAGE | flags::NOISE_GATE;
    let runs = [
        (
            "gyro integration",
            Estimator::GyroIntegration,
            flags::SUBTRACT_AVERAGE,
        ),
        (
            "accelerometer",
            Estimator::Accelerometer,
            flags::SUBTRACT_AVERAGE,
        ),
        (
            "complementary 1st",
            Estimator::Complementary1,
            flags::SUBTRACT_AVERAGE,
        ),
        (
            "complementary 2nd",
            Estimator::Complementary2,
            flags::SUBTRACT_AVERAGE,
        ),
        ("Kalman", Estimator::Kalman, flags::SUBTRACT_AVERAGE),
        ("Kalman, all filters", Estimator::Kalman, all),
    ];
    println!(
        "fixed-point Pipeline<I12F20> on the ATmega328P (simavr, 16 MHz), {} samples of {}",
        rows.len(),
        path.display()
    );
    println!(
        "cycles counted by Timer1 at clk/1 around each call, the counter's own cost taken off\n"
    );
    println!(
        "{:<20} {:>12} {:>12} {:>12} {:>12} {:>9} {:>10}",
        "estimator", "calibrating", "fusing", "fusing max", "euler", "µs/sample", "of 1 kHz"
    );
    let mut mismatches = 0;
    let mut peak_stack = 0;
    let mut static_ram = 0;
    for (name, estimator, flag_bits) in runs {
        let mut chip = match ChipPipeline::new(&default_elf()).and_then(|mut chip| {
            chip.configure(estimator, flag_bits)?;
            Ok(chip)
        }) {
            Ok(chip) => chip,
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::FAILURE;
            }
        };
        let mut host: Pipeline<I12F20> = Pipeline::new(pipeline_config(estimator, flag_bits));
        let (mut calibrating, mut fusing, mut euler) = (Vec::new(), Vec::new(), Vec::new());
        for row in &rows {
            let t_us = row.t_us();
            let burst = row.to_raw(SensorScale::default()).to_burst();
            let result = match chip.sample(t_us, &burst) {
                Ok(result) => result,
                Err(e) => {
                    eprintln!("error: {name}: {e}");
                    return ExitCode::FAILURE;
                }
            };
            let expected = host_result(&mut host, t_us, &burst);
            mismatches += usize::from(result.untimed() != expected);
            if result.calibrating == 1 {
                calibrating.push(result.update_cycles);
            } else {
                fusing.push(result.update_cycles);
            }
            euler.push(result.euler_cycles);
        }
        let (calibrating_mean, _) = summary(&calibrating);
        let (fusing_mean, fusing_max) = summary(&fusing);
        let (euler_mean, _) = summary(&euler);
        println!(
            "{name:<20} {calibrating_mean:>12.0} {fusing_mean:>12.0} {fusing_max:>12} {euler_mean:>12.0} {:>9.0} {:>9.0}%",
            fusing_mean / 16.0,
            100.0 * fusing_mean / CYCLES_AT_1_KHZ
        );
        if let Ok(ram) = chip.ram_use() {
            static_ram = ram.static_bytes;
            peak_stack = peak_stack.max(ram.peak_stack_bytes);
        }
    }
    println!(
        "\nRAM of the benchmark binary: {static_ram} B static, {peak_stack} B peak stack (of 2048)"
    );
    if mismatches > 0 {
        eprintln!("error: {mismatches} samples differ from the host's pipeline");
        return ExitCode::FAILURE;
    }
    println!("every answer equals the host's pipeline, bit for bit");
    ExitCode::SUCCESS
}
