//! Host speed, ns a sample: our pipeline (cf1, Kalman and quat, fixed
//! point and `f32`), the `vqf` crate (as published, and with its gyroscope step
//! redone with the bias as `--test broad` holds it to the BROAD README) and
//! the `ahrs` crate's Madgwick, over the same samples of one BROAD trial,
//! preloaded in memory, in one run.
//!
//! ```text
//! cargo bench -p host-tool --bench estimators
//! ```
//!
//! Each filter starts fresh and takes every sample of the trial in turn,
//! giving its orientation after each (ours: `Pipeline::update` then
//! `Pipeline::orientation`, in its own arithmetic, every stage of the
//! pipeline included: calibration, translation, direction; theirs: the
//! crate's update and orientation, in `f32`, from the same readings in
//! rad/s and m/s²). Criterion times whole trials and reports them as
//! throughput (elements are samples). After it, the ratios to the `vqf`
//! crate come from a plain timed loop: each filter over the whole trial
//! [`RUNS`] times, the fastest run divided by the samples.
//!
//! Under `cargo test` (no `--bench`) criterion runs each benchmark once
//! as a test, and under `--profile-time` (for a profiler) it runs the
//! benchmarks asked for alone; the ratios are skipped in both.

#[path = "../tests/common/mod.rs"]
mod common;
#[path = "../tests/reference/mod.rs"]
mod reference;

use criterion::{Criterion, Throughput};
use fusion::pipeline::Fusion;
use fusion::{Fixed, Float, Pipeline, PipelineConfig, Reading};
use host_tool::compare::{imu_samples, sample_period_s};
use host_tool::fixture::Fixture;
use host_tool::replay::{self, Mode, ReplayOptions};
use reference::{Input, MadgwickCrate, VqfCrate};
use std::hint::black_box;
use std::time::{Duration, Instant};

/// The trial every filter runs on: fast rotation, about 56,000 samples
/// (196 s at 285.7 Hz).
const TRIAL: &str = "06_undisturbed_fast_rotation_A";

/// Whole-trial runs of the timed loop behind the ratios.
const RUNS: usize = 10;

/// The trial, preloaded: our pipeline's readings, and the same readings as
/// the crates take them.
struct Samples {
    readings: Vec<Reading>,
    inputs: Vec<Input>,
    period_s: f64,
}

/// One filter's run over the whole trial.
struct Filter {
    name: String,
    run: Box<dyn Fn(&Samples)>,
}

fn ours<N: Fusion>(config: PipelineConfig, readings: &[Reading]) {
    let mut pipeline: Pipeline<N> = Pipeline::new(config);
    for reading in readings {
        pipeline.update(*reading);
        black_box(pipeline.orientation());
    }
}

/// Our modes as `replay` configures them for `fixture` by default, then
/// the crates.
fn filters(fixture: &Fixture) -> Vec<Filter> {
    let mut filters = Vec::new();
    for mode in [Mode::Complementary1, Mode::Kalman, Mode::Quaternion] {
        let config = ReplayOptions::new(mode).config(fixture);
        filters.push(Filter {
            name: format!("{} fixed", mode.name()),
            run: Box::new(move |s: &Samples| ours::<Fixed>(config, &s.readings)),
        });
        filters.push(Filter {
            name: format!("{} f32", mode.name()),
            run: Box::new(move |s: &Samples| ours::<Float>(config, &s.readings)),
        });
    }
    filters.push(Filter {
        name: "vqf crate".into(),
        run: Box::new(|s: &Samples| {
            let mut filter = VqfCrate::filter(s.period_s);
            for input in &s.inputs {
                black_box(VqfCrate::step(&mut filter, input));
            }
        }),
    });
    filters.push(Filter {
        name: "vqf crate, bias in step".into(),
        run: Box::new(|s: &Samples| {
            let mut filter = VqfCrate::filter(s.period_s);
            for input in &s.inputs {
                black_box(VqfCrate::step_bias_in_step(
                    &mut filter,
                    input,
                    s.period_s as f32,
                ));
            }
        }),
    });
    filters.push(Filter {
        name: "ahrs Madgwick".into(),
        run: Box::new(|s: &Samples| {
            let madgwick = MadgwickCrate::PYTHON_DEFAULT;
            let mut filter = madgwick.filter(s.period_s);
            for input in &s.inputs {
                black_box(MadgwickCrate::step(&mut filter, input));
            }
        }),
    });
    filters
}

fn main() {
    let fixture = common::load_broad(TRIAL);
    let samples = Samples {
        readings: replay::readings(&fixture, fixture.sensor_scale()).collect(),
        inputs: reference::inputs(&imu_samples(&fixture)),
        period_s: sample_period_s(&fixture),
    };
    let count = samples.readings.len();
    let filters = filters(&fixture);
    drop(fixture);

    let mut criterion = Criterion::default()
        .sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(5))
        .configure_from_args();
    let mut group = criterion.benchmark_group(format!("{TRIAL} ({count} samples)"));
    group.throughput(Throughput::Elements(count as u64));
    for filter in &filters {
        group.bench_function(&filter.name, |b| b.iter(|| (filter.run)(&samples)));
    }
    group.finish();
    criterion.final_summary();

    // criterion's own rule: `--bench` without `--test` measures; under
    // `--profile-time` the profiler sees the benchmarks alone.
    let args: Vec<String> = std::env::args().collect();
    let profiling = |a: &String| a == "--profile-time" || a.starts_with("--profile-time=");
    let measuring =
        args.iter().any(|a| a == "--bench") && !args.iter().any(|a| a == "--test" || profiling(a));
    if measuring {
        print_ratios(&filters, &samples, count);
    }
}

/// ns a sample of each filter from a plain timed loop, and its ratio to
/// the `vqf` crate's.
fn print_ratios(filters: &[Filter], samples: &Samples, count: usize) {
    let ns_per_sample: Vec<f64> = filters
        .iter()
        .map(|filter| {
            (0..RUNS)
                .map(|_| {
                    let start = Instant::now();
                    (filter.run)(samples);
                    start.elapsed().as_secs_f64() * 1e9 / count as f64
                })
                .fold(f64::INFINITY, f64::min)
        })
        .collect();
    let vqf = filters
        .iter()
        .position(|f| f.name == "vqf crate")
        .map(|i| ns_per_sample[i])
        .expect("the vqf crate is benchmarked");
    println!(
        "\nns a sample on {TRIAL} ({count} samples), the fastest of {RUNS} whole-trial runs \
         (std::time::Instant), one thread:"
    );
    println!("| filter | ns a sample | × vqf crate |\n|---|---:|---:|");
    for (filter, ns) in filters.iter().zip(&ns_per_sample) {
        println!("| {} | {ns:.1} | {:.2} |", filter.name, ns / vqf);
    }
}
