//! The six real BROAD trials (optical ground truth): each estimator's
//! inclination RMSE beside the public filters' figures from the dataset's
//! README, and kalman and cf1 must beat the per-axis Kalman and complementary
//! filters there on every trial; over the six, the Kalman is no worse than
//! cf1, cf1 keeps its figure from before the 8-bit redesign, and the
//! quaternion estimator is at VQF's level (mean and worst trial). VQF and
//! Madgwick from their Rust crates, run through the same harness, give the
//! README's figures: the comparison is like for like.

mod common;
mod reference;

use host_tool::compare::{self, Estimator, BROAD};
use host_tool::replay::{Mode, Numeric};
use reference::{MadgwickCrate, VqfCrate};

const MODES: [Mode; 5] = [
    Mode::AverageSubtraction,
    Mode::Complementary1,
    Mode::Complementary2,
    Mode::Kalman,
    Mode::Quaternion,
];

/// VQF's mean and worst trial in the BROAD README, degrees, which the
/// quaternion estimator must match (within 0.03°) or beat.
const VQF_MEAN_AND_WORST: (f64, f64) = (0.67, 1.21);

/// cf1's mean over the six before the fixed-point path was redesigned for
/// the 8-bit core, degrees; the redesign keeps it within 0.05°.
const CF1_MEAN_BEFORE: f64 = 1.33;

#[test]
fn kalman_and_cf1_beat_the_per_axis_filters_on_every_trial() {
    let failures: Vec<String> = Numeric::ALL.into_iter().flat_map(score).collect();
    assert!(failures.is_empty(), "{failures:#?}");
}

/// Prints the table for one arithmetic; returns the trials where kalman or
/// cf1 failed to beat the per-axis filters, and a failed mean.
fn score(numeric: Numeric) -> Vec<String> {
    let dir = common::broad_dir();
    println!(
        "inclination RMSE in {}, degrees (public figures from {}/README.md)",
        numeric.name(),
        dir.display()
    );
    println!(
        "{:<36} {:>7} {:>7} {:>7} {:>7} {:>7} | {:>5} {:>8} {:>6} {:>9} {:>7}",
        "trial",
        "avgsub",
        "cf1",
        "cf2",
        "kalman",
        "quat",
        "VQF",
        "Madgwick",
        "Fusion",
        "axisKalm",
        "axisCF"
    );
    let mut failures = Vec::new();
    let mut sums = [0.0; 5];
    let mut quat_worst = 0.0f64;
    for public in BROAD {
        let trial = public.trial;
        let recording = common::load_broad(trial);
        // The trials begin with over 30 s at rest, but not level: the
        // default calibration (the gyroscope only) suits them.
        let rmse: Vec<f64> = MODES
            .iter()
            .map(|&mode| {
                compare::our_rmse(&recording, mode, numeric).expect("trials have scored rows")
            })
            .collect();
        for (sum, r) in sums.iter_mut().zip(&rmse) {
            *sum += r / BROAD.len() as f64;
        }
        quat_worst = quat_worst.max(rmse[4]);
        println!(
            "{trial:<36} {:>7.2} {:>7.2} {:>7.2} {:>7.2} {:>7.2} | {:>5.2} {:>8.2} {:>6.2} {:>9.2} {:>7.2}",
            rmse[0],
            rmse[1],
            rmse[2],
            rmse[3],
            rmse[4],
            public.vqf_deg,
            public.madgwick_deg,
            public.fusion_deg,
            public.axis_kalman_deg,
            public.axis_complementary_deg
        );
        let per_axis_best = public.axis_kalman_deg.min(public.axis_complementary_deg);
        for (name, value) in [("cf1", rmse[1]), ("kalman", rmse[3])] {
            if value >= per_axis_best {
                failures.push(format!(
                    "{trial} in {}: {name} {value:.2}° ≥ per-axis {per_axis_best:.2}°",
                    numeric.name()
                ));
            }
        }
    }
    println!(
        "{:<36} {:>7.2} {:>7.2} {:>7.2} {:>7.2} {:>7.2} | {:>5.2} {:>8.2} {:>6.2} {:>9.2} {:>7.2}",
        "mean", sums[0], sums[1], sums[2], sums[3], sums[4], 0.67, 1.65, 4.08, 20.91, 19.09
    );
    let [_, cf1, _, kalman, quat] = sums;
    let (vqf_mean, vqf_worst) = VQF_MEAN_AND_WORST;
    if quat > vqf_mean + 0.03 || quat_worst > vqf_worst + 0.03 {
        failures.push(format!(
            "in {}: quat {quat:.3}° mean, {quat_worst:.3}° worst, against VQF's {vqf_mean}° and {vqf_worst}°",
            numeric.name()
        ));
    }
    if kalman > cf1 {
        failures.push(format!(
            "mean in {}: kalman {kalman:.3}° worse than cf1 {cf1:.3}°",
            numeric.name()
        ));
    }
    if cf1 > CF1_MEAN_BEFORE + 0.05 {
        failures.push(format!(
            "mean in {}: cf1 {cf1:.3}° against {CF1_MEAN_BEFORE}° before",
            numeric.name()
        ));
    }
    failures
}

/// How far a public filter run here may be from its figure in the BROAD
/// README on any trial, degrees: the README's figures are rounded to
/// 0.01°, and the Python packages compute in double precision where the
/// crates run in `f32` on the samples our pipeline reads (whole LSB).
const REPRODUCED_WITHIN_DEG: f64 = 0.05;

/// The comparison is like for like: the public filters from the Rust
/// crates, fed our pipeline's samples and scored by our harness
/// (`compare::their_rmse`, the scoring function behind
/// `metrics::inclination_rmse`), give the README's figures, which the
/// authors' Python packages produced from the original data.
///
/// The `vqf` crate as published (0.4.1) does not: its gyroscope step
/// rotates about the raw rate, not the rate less the bias estimate, and
/// misses by up to 0.9° (trial 24). Its figures are printed; the one held
/// to the README is the crate with that step redone as the paper writes
/// it (`VqfCrate::BIAS_IN_STEP`).
#[test]
fn the_public_filters_through_our_harness_give_the_readme_figures() {
    println!(
        "{:<36} {:>9} {:>13} {:>6} | {:>8} {:>6}",
        "trial", "vqf crate", "+bias in step", "README", "Madgwick", "README"
    );
    let mut failures = Vec::new();
    for public in BROAD {
        let recording = common::load_broad(public.trial);
        let rmse = |filter: &dyn Estimator| {
            compare::their_rmse(&recording, filter).expect("trials have scored rows")
        };
        let published_crate = rmse(&VqfCrate::AS_PUBLISHED);
        let vqf = rmse(&VqfCrate::BIAS_IN_STEP);
        let madgwick = rmse(&MadgwickCrate::PYTHON_DEFAULT);
        println!(
            "{:<36} {:>9.3} {:>13.3} {:>6.2} | {:>8.3} {:>6.2}",
            public.trial, published_crate, vqf, public.vqf_deg, madgwick, public.madgwick_deg
        );
        for (name, value, readme) in [
            ("VQF", vqf, public.vqf_deg),
            ("Madgwick", madgwick, public.madgwick_deg),
        ] {
            if (value - readme).abs() > REPRODUCED_WITHIN_DEG {
                failures.push(format!(
                    "{}: {name} {value:.3}° here, {readme:.2}° in the README",
                    public.trial
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}
