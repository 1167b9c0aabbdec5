//! Benchmark of the fixed-point pipeline on the ATmega328P, and the check of
//! its budgets: CPU cycles of `Pipeline::update` (every stage of a reading,
//! translation and direction included) and of the output a display line or
//! frame needs (the orientation and its Euler angles), per estimator and
//! smoothing setting, counted by Timer1 at 16 MHz on the chip simavr
//! simulates (`firmware-avr`'s `pipeline-bench` ELF); the flash the
//! pipeline's code takes in that ELF (the sizes of its `fusion` symbols,
//! from `avr-nm`), the ELF's whole flash, and the pipeline's state in RAM.
//!
//! `cargo run -p host-tool --release --example avr_pipeline_bench [--strict] [FIXTURE.csv [SAMPLES]]`
//! (default: all of `fixtures/rotations.csv`; SAMPLES limits each run to its
//! first rows). Each figure has its budget (issue "The fusion pipeline
//! redesigned for the 8-bit core") and its ceiling, what the code achieved
//! on the default fixture when the ceiling was last lowered (lower it with
//! every change that improves a figure): the benchmark exits with an error if
//! any figure is over its ceiling or any answer differs from the host's
//! pipeline, bit for bit, and lists what is still over budget. With
//! `--strict` a figure over its budget is an error too.

use fusion::{EstimatorKind, Fixed, Pipeline};
use host_tool::fixture;
use host_tool::sim::chip_pipeline::{default_elf, host_result, ChipPipeline};
use protocol::bench::pipeline_config;
use protocol::flags;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

/// CPU cycles per sample at 1 kHz on a 16 MHz Uno.
const CYCLES_AT_1_KHZ: u32 = 16_000;
/// The calibrating samples' worst, cycles.
const CALIBRATING: Limit = Limit::new(1_500, 1_500);
/// The output's worst (orientation and Euler angles), cycles. Its code
/// unchanged, its worst over the fixture still moves by a few cycles
/// between builds (4,079 to 4,086 seen): the cycle counter's read takes a
/// few more when Timer1's overflow is pending, and the samples' timing
/// relative to the overflow shifts as the update's cycles do.
const OUTPUT: Limit = Limit::new(3_000, 4_090);
/// The pipeline's code, bytes.
const PIPELINE_FLASH: Limit = Limit::new(12 * 1024, 23_166);
/// The whole benchmark binary, bytes.
const BENCH_FLASH: Limit = Limit::new(16 * 1024, 27_126);
/// The pipeline's state, bytes.
const STATE: Limit = Limit::new(160, 376);

/// What a figure must not exceed: the budget, and the ceiling, the
/// figure the code reached when the ceiling was last lowered (a change may
/// not make it worse). Equal once the budget is met.
#[derive(Clone, Copy)]
struct Limit {
    budget: u32,
    ceiling: u32,
}

impl Limit {
    const fn new(budget: u32, ceiling: u32) -> Self {
        Self { budget, ceiling }
    }
}

/// The figures over their ceiling (errors) and over their budget.
#[derive(Default)]
struct Verdict {
    over_ceiling: Vec<String>,
    over_budget: Vec<String>,
}

impl Verdict {
    /// Files `value` of `what` (in `unit`) against `limit`.
    fn check(&mut self, what: &str, value: u32, unit: &str, limit: Limit) {
        if value > limit.ceiling {
            self.over_ceiling.push(format!(
                "{what}: {value} {unit}, over its ceiling of {} (budget {})",
                limit.ceiling, limit.budget
            ));
        } else if value > limit.budget {
            self.over_budget.push(format!(
                "{what}: {value} {unit}, budget {} ({:.1}×)",
                limit.budget,
                f64::from(value) / f64::from(limit.budget)
            ));
        }
    }
}

/// One benchmark run: what it is called, the estimator, the flags, and the
/// limit of a fused sample in cycles.
struct Run {
    name: &'static str,
    estimator: EstimatorKind,
    flags: u8,
    cycles: Limit,
}

fn main() -> ExitCode {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let strict = args.iter().any(|arg| arg == "--strict");
    args.retain(|arg| arg != "--strict");
    let path = args.first().map_or_else(
        || PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../fixtures/rotations.csv"),
        PathBuf::from,
    );
    let limit = match args.get(1).map(|arg| arg.parse::<usize>()) {
        None => usize::MAX,
        Some(Ok(samples)) => samples,
        Some(Err(e)) => {
            eprintln!("error: SAMPLES must be a whole number: {e}");
            return ExitCode::FAILURE;
        }
    };
    let fixture = match fixture::read(&path) {
        Ok(fixture) => fixture,
        Err(e) => {
            eprintln!("error: {}: {e}", path.display());
            return ExitCode::FAILURE;
        }
    };
    let rate_hz = fixture.rate_hz();
    let scale = fixture.sensor_scale();
    let rows: Vec<_> = fixture.rows.iter().take(limit).collect();
    let average = flags::SUBTRACT_AVERAGE;
    let all = average | flags::MEDIAN | flags::AVERAGE | flags::NOISE_GATE;
    let runs = [
        Run {
            name: "gyro integration",
            estimator: EstimatorKind::GyroIntegration,
            flags: 0,
            cycles: Limit::new(4_000, 5_660),
        },
        Run {
            name: "average subtraction",
            estimator: EstimatorKind::GyroIntegration,
            flags: average,
            cycles: Limit::new(4_000, 5_710),
        },
        Run {
            name: "accelerometer",
            estimator: EstimatorKind::Accelerometer,
            flags: average,
            cycles: Limit::new(4_000, 5_710),
        },
        Run {
            name: "complementary 1st",
            estimator: EstimatorKind::Complementary1,
            flags: average,
            cycles: Limit::new(5_000, 8_280),
        },
        Run {
            name: "complementary 2nd",
            estimator: EstimatorKind::Complementary2,
            flags: average,
            cycles: Limit::new(5_000, 9_780),
        },
        Run {
            name: "Kalman",
            estimator: EstimatorKind::Kalman,
            flags: average,
            cycles: Limit::new(6_000, 10_440),
        },
        Run {
            name: "Kalman, all filters",
            estimator: EstimatorKind::Kalman,
            flags: all,
            cycles: Limit::new(7_000, 11_410),
        },
        // Issue 15's budget, translation included.
        Run {
            name: "quaternion",
            estimator: EstimatorKind::Quaternion,
            flags: average,
            cycles: Limit::new(6_000, 9_680),
        },
    ];
    println!(
        "fixed-point pipeline on the ATmega328P (simavr, 16 MHz), {} samples of {} at {rate_hz} Hz",
        rows.len(),
        path.display()
    );
    println!(
        "cycles counted by Timer1 at clk/1 around each call, the counter's own cost taken off;"
    );
    println!("a sample is translation and direction included, the output its orientation and Euler angles\n");
    println!(
        "{:<22} {:>9} {:>9} {:>9} {:>9} {:>8} {:>9} {:>8}",
        "mode", "mean", "worst", "budget", "of 1 kHz", "calib.", "output", "state"
    );
    let mut failures = Vec::new();
    let mut verdict = Verdict::default();
    let (mut worst_calibrating, mut worst_output) = (0, 0);
    let mut mismatches = 0;
    let mut ram = None;
    for run in &runs {
        let mut chip = match ChipPipeline::new(&default_elf()).and_then(|mut chip| {
            chip.configure(run.estimator, run.flags, rate_hz)?;
            Ok(chip)
        }) {
            Ok(chip) => chip,
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::FAILURE;
            }
        };
        let config = fusion::PipelineConfig {
            scale,
            ..pipeline_config(run.estimator, run.flags, rate_hz)
        };
        if config.scale != fusion::SensorScale::default() {
            eprintln!(
                "error: the benchmark reads at ±250 °/s and ±2 g; {} needs wider ranges",
                path.display()
            );
            return ExitCode::FAILURE;
        }
        let mut host: Pipeline<Fixed> = Pipeline::new(config);
        let (mut calibrating, mut fusing, mut output) = (Vec::new(), Vec::new(), Vec::new());
        for row in &rows {
            let t_us = row.t_us();
            let burst = row.to_raw(scale).to_burst();
            let result = match chip.sample(t_us, &burst) {
                Ok(result) => result,
                Err(e) => {
                    eprintln!("error: {}: {e}", run.name);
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
            output.push(result.output_cycles);
        }
        let mean = fusing.iter().map(|&c| f64::from(c)).sum::<f64>() / fusing.len().max(1) as f64;
        let worst = fusing.iter().copied().max().unwrap_or(0);
        let calibrating_worst = calibrating.iter().copied().max().unwrap_or(0);
        let output_worst = output.iter().copied().max().unwrap_or(0);
        let use_of_ram = chip.ram_use();
        println!(
            "{:<22} {mean:>9.0} {worst:>9} {:>9} {:>8.0}% {calibrating_worst:>8} {output_worst:>9} {:>7} B",
            run.name,
            run.cycles.budget,
            100.0 * f64::from(worst) / f64::from(CYCLES_AT_1_KHZ),
            use_of_ram.as_ref().map_or(0, |r| r.pipeline_bytes),
        );
        if fusing.is_empty() {
            failures.push(format!("{}: no sample was fused", run.name));
        }
        verdict.check(run.name, worst, "cycles a sample", run.cycles);
        worst_calibrating = worst_calibrating.max(calibrating_worst);
        worst_output = worst_output.max(output_worst);
        if let Ok(r) = use_of_ram {
            ram = Some(r);
        }
    }
    verdict.check("calibrating", worst_calibrating, "cycles", CALIBRATING);
    verdict.check("the output", worst_output, "cycles", OUTPUT);
    let elf = default_elf();
    match flash(&elf) {
        Ok((pipeline, whole)) => {
            println!(
                "\nflash: the pipeline's code {pipeline} B (budget {}), pipeline-bench {whole} B (budget {})",
                PIPELINE_FLASH.budget, BENCH_FLASH.budget
            );
            verdict.check(
                "the pipeline's code",
                pipeline,
                "B of flash",
                PIPELINE_FLASH,
            );
            verdict.check("pipeline-bench", whole, "B of flash", BENCH_FLASH);
        }
        Err(e) => failures.push(e),
    }
    if let Some(ram) = ram {
        println!(
            "RAM: the pipeline's state {} B (budget {}); pipeline-bench {} B static, {} B peak stack (of 2048)",
            ram.pipeline_bytes, STATE.budget, ram.static_bytes, ram.peak_stack_bytes
        );
        let state = u32::from(ram.pipeline_bytes);
        verdict.check("the pipeline's state", state, "B of RAM", STATE);
    }
    if mismatches > 0 {
        failures.push(format!(
            "{mismatches} samples differ from the host's pipeline"
        ));
    } else {
        println!("every answer equals the host's pipeline, bit for bit");
    }
    if verdict.over_budget.is_empty() {
        println!("every figure is within its budget");
    } else {
        println!("over budget:");
        for over in &verdict.over_budget {
            println!("  {over}");
        }
    }
    failures.extend(verdict.over_ceiling);
    if strict {
        failures.extend(verdict.over_budget);
    }
    if failures.is_empty() {
        ExitCode::SUCCESS
    } else {
        for failure in &failures {
            eprintln!("error: {failure}");
        }
        ExitCode::FAILURE
    }
}

/// The flash of `elf`'s `fusion` code (its symbols' sizes) and of the whole
/// of it (text and data), bytes.
fn flash(elf: &Path) -> Result<(u32, u32), String> {
    let run = |program: &str, args: &[&str]| {
        Command::new(program)
            .args(args)
            .arg(elf)
            .output()
            .map_err(|e| format!("cannot run {program}: {e}"))
            .and_then(|out| {
                if out.status.success() {
                    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
                } else {
                    Err(format!(
                        "{program} failed: {}",
                        String::from_utf8_lossy(&out.stderr)
                    ))
                }
            })
    };
    let symbols = run("avr-nm", &["--size-sort", "-S"])?;
    let pipeline = symbols
        .lines()
        .filter_map(|line| {
            let mut parts = line.split_whitespace();
            let (_address, size, kind, name) =
                (parts.next()?, parts.next()?, parts.next()?, parts.next()?);
            // Rust's v0 mangling names the crate as `6fusion`.
            let code = matches!(kind, "t" | "T" | "w" | "W");
            (code && name.contains("6fusion")).then(|| u32::from_str_radix(size, 16).ok())?
        })
        .sum();
    let sizes = run("avr-size", &[])?;
    let whole = sizes
        .lines()
        .nth(1)
        .and_then(|line| {
            let mut columns = line.split_whitespace().map(|c| c.parse::<u32>().ok());
            Some(columns.next()?? + columns.next()??)
        })
        .ok_or("cannot read avr-size's output")?;
    Ok((pipeline, whole))
}
