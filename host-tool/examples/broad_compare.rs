//! Our estimators beside VQF and Madgwick on the six BROAD trials
//! (`fixtures/broad/`): inclination RMSE per trial, mean and worst, as a
//! markdown table, with the public filters' published figures below it.
//!
//! ```text
//! cargo run -p host-tool --release --example broad_compare
//! ```

#[path = "../tests/common/mod.rs"]
mod common;
#[path = "../tests/reference/mod.rs"]
mod reference;

use host_tool::compare::{self, Estimator, Row, BROAD};
use reference::{MadgwickCrate, VqfCrate};

fn main() {
    let others: [&dyn Estimator; 4] = [
        &VqfCrate::AS_PUBLISHED,
        &VqfCrate::BIAS_IN_STEP,
        &MadgwickCrate::PYTHON_DEFAULT,
        &MadgwickCrate::CRATE_DEFAULT,
    ];
    let trials: Vec<&str> = BROAD.iter().map(|p| p.trial).collect();
    let mut rows: Vec<Row> = Vec::new();
    for (index, trial) in trials.iter().enumerate() {
        eprintln!("{trial}…");
        let recording = common::load_broad(trial);
        for (name, rmse) in compare::compare(&recording, &others) {
            match rows.iter_mut().find(|row| row.name == name) {
                Some(row) => row.rmse_deg.push(rmse),
                None => {
                    let mut rmse_deg = vec![None; index];
                    rmse_deg.push(rmse);
                    rows.push(Row { name, rmse_deg });
                }
            }
        }
    }
    rows.extend(compare::published_rows());
    println!("Inclination RMSE on the six BROAD trials, degrees\n");
    print!("{}", compare::markdown_table(&trials, &rows));
    println!(
        "
How it was measured: every filter above the published rows ran here, from
its start, over every sample of each trial. Ours ran through the pipeline
(`host_tool::replay`, `replay`'s defaults: 5 s calibration of the gyroscope,
time stamps from the file). VQF and Madgwick took the same readings (whole
LSB at the trial's scale, back in rad/s and m/s², g = {g} m/s²), in f32,
at a fixed step of the mean sample period, at their default parameters
(Madgwick's β = 0.033 is the Python ahrs package's default for a 6-axis IMU,
the one the README ran; β = 0.1 is the Rust crate's). Every orientation was
scored by `host_tool::metrics::inclination_rmse_of` (the function behind
`inclination_rmse`): the `valid` rows with ground truth (ours: past its
calibration, which ends long before the first valid row), with no latency
compensation or lead for any filter.

The vqf crate 0.4.1 rotates its gyroscope step about the raw rate instead of
the rate less its bias estimate; the row \"its gyro step redone with the
bias\" redoes that step as the paper writes it (host-tool/tests/reference/)
and is the one within 0.05° of the README on every trial (`--test broad`
checks it, and Madgwick's). The published rows are copied from
fixtures/broad/README.md (Python packages, double precision, the original
samples), not run here; x-io Fusion has no Rust crate. Their means and
worsts are taken over the rounded per-trial figures (the README's means:
VQF 0.67, Madgwick 1.65, Fusion 4.08).",
        g = compare::STANDARD_GRAVITY_MPS2
    );
}
