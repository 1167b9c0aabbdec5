//! Our estimators beside public filters on recordings with ground truth
//! (the BROAD trials in `fixtures/broad/`), every one scored alike: the
//! same samples as the sensor read them, the same rows, one scoring
//! function ([`inclination_rmse_of`]) and no latency compensation for
//! anyone.
//!
//! The public filters (the `vqf` and `ahrs` crates) are only
//! dev-dependencies: they implement [`Estimator`] in
//! `host-tool/tests/reference/`, which `--test broad`,
//! `examples/broad_compare.rs` and `benches/estimators.rs` share. This
//! module holds what needs neither crate: our side, the samples handed to
//! the others, the published figures and the table.

use crate::fixture::Fixture;
use crate::metrics::{inclination_rmse, inclination_rmse_of};
use crate::replay::{self, Mode, Numeric, ReplayOptions};
use fusion::Quaternion;
use std::fmt::Write as _;

/// Our estimators in the comparison, in table order; each runs in both
/// arithmetics ([`Numeric::ALL`]). A new estimator is one more line here.
pub const OUR_MODES: [Mode; 4] = [
    Mode::Complementary1,
    Mode::Complementary2,
    Mode::Kalman,
    Mode::Quaternion,
];

/// Standard gravity, m/s²: the fixtures' specific force is in g.
pub const STANDARD_GRAVITY_MPS2: f64 = 9.80665;

/// One sample as the sensor read it, in the units public filters take.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuSample {
    /// Angular rate, body axes, rad/s.
    pub gyro_rps: [f64; 3],
    /// Specific force, body axes, m/s² (+9.8 on the axis that points up at
    /// rest).
    pub accel_mps2: [f64; 3],
}

/// Every row of `fixture` as our pipeline reads it (whole LSB at the
/// fixture's [`sensor_scale`](Fixture::sensor_scale), clamped to the
/// 16-bit range), back in rad/s and m/s² at that scale: the samples our
/// estimators see, for the public filters.
pub fn imu_samples(fixture: &Fixture) -> Vec<ImuSample> {
    let scale = fixture.sensor_scale();
    let lsb_per_dps = f64::from(scale.gyro_lsb_per_dps());
    let lsb_per_g = f64::from(scale.accel_lsb_per_g);
    fixture
        .rows
        .iter()
        .map(|row| {
            let raw = row.to_raw(scale);
            ImuSample {
                gyro_rps: raw
                    .gyro_lsb
                    .map(|lsb| (f64::from(lsb) / lsb_per_dps).to_radians()),
                accel_mps2: raw
                    .accel_lsb
                    .map(|lsb| f64::from(lsb) / lsb_per_g * STANDARD_GRAVITY_MPS2),
            }
        })
        .collect()
}

/// The mean interval between the rows, s: the fixed step a public filter
/// integrates with (our pipeline takes each row's time stamp instead; the
/// BROAD trials are evenly sampled). 1/200 s for fewer than two rows.
pub fn sample_period_s(fixture: &Fixture) -> f64 {
    match (fixture.rows.first(), fixture.rows.last()) {
        (Some(first), Some(last)) if fixture.rows.len() > 1 => {
            (last.t_s - first.t_s) / (fixture.rows.len() - 1) as f64
        }
        _ => 1.0 / 200.0,
    }
}

/// A filter from outside `fusion`, run from its start over a whole
/// recording.
pub trait Estimator {
    /// Its label in a table.
    fn name(&self) -> String;

    /// The orientation (body → world) after each of `samples`, taken
    /// `period_s` apart.
    fn run(&self, samples: &[ImuSample], period_s: f64) -> Vec<Quaternion>;
}

/// The label of one of ours in a table: `kalman (fixed)`.
pub fn our_name(mode: Mode, numeric: Numeric) -> String {
    format!("{} ({})", mode.name(), numeric.name())
}

/// Inclination RMSE of our pipeline in `mode` and `numeric`, degrees, with
/// every other option at its default (`replay`'s): the pipeline's
/// calibration window is not scored. `None` if no row is scored.
pub fn our_rmse(fixture: &Fixture, mode: Mode, numeric: Numeric) -> Option<f64> {
    let config = ReplayOptions::new(mode).config(fixture);
    inclination_rmse(fixture, &replay::run_with_config(fixture, config, numeric))
}

/// Inclination RMSE of `estimator`, degrees, fed [`imu_samples`] at
/// [`sample_period_s`]; every row it returns an orientation for is scored.
/// `None` if no row is scored.
pub fn their_rmse(fixture: &Fixture, estimator: &dyn Estimator) -> Option<f64> {
    let orientations = estimator.run(&imu_samples(fixture), sample_period_s(fixture));
    inclination_rmse_of(fixture, orientations.into_iter().map(Some))
}

/// Every filter's inclination RMSE on `fixture`, degrees, labelled: ours
/// ([`OUR_MODES`], fixed point then `f32` for each), then `others` in their
/// order. `None` where no row is scored.
pub fn compare(fixture: &Fixture, others: &[&dyn Estimator]) -> Vec<(String, Option<f64>)> {
    let ours = OUR_MODES.into_iter().flat_map(|mode| {
        Numeric::ALL
            .into_iter()
            .map(move |numeric| (our_name(mode, numeric), our_rmse(fixture, mode, numeric)))
    });
    let theirs = others
        .iter()
        .map(|estimator| (estimator.name(), their_rmse(fixture, *estimator)));
    ours.chain(theirs).collect()
}

/// Public filters' inclination RMSE on one BROAD trial at their default
/// settings, degrees, as `fixtures/broad/README.md` publishes them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Published {
    /// The trial's file name, without `.csv.zst`.
    pub trial: &'static str,
    /// VQF 6D (the `vqf` Python package 2.1.2).
    pub vqf_deg: f64,
    /// Madgwick 6D (the `ahrs` Python package 0.4).
    pub madgwick_deg: f64,
    /// x-io Fusion AHRS (the `imufusion` Python package 1.3.3).
    pub fusion_deg: f64,
    /// An angle + bias Kalman filter per axis (Q 0.001/0.003, R 0.03).
    pub axis_kalman_deg: f64,
    /// A complementary filter per axis (k = 0.98).
    pub axis_complementary_deg: f64,
}

/// The six BROAD trials in `fixtures/broad/` with their published figures
/// (`fixtures/broad/README.md`), in the README's order.
pub const BROAD: [Published; 6] = [
    published(
        "01_undisturbed_slow_rotation_A",
        [0.60, 0.72, 0.68, 7.18, 5.58],
    ),
    published(
        "06_undisturbed_fast_rotation_A",
        [0.80, 1.03, 1.17, 7.47, 7.97],
    ),
    published(
        "10_undisturbed_slow_translation_A",
        [0.30, 1.26, 1.61, 10.58, 9.60],
    ),
    published(
        "15_undisturbed_fast_translation_A",
        [0.47, 3.27, 15.16, 36.34, 37.94],
    ),
    published("24_disturbed_tapping_A", [0.61, 1.31, 1.09, 10.56, 8.61]),
    published(
        "28_disturbed_stationary_magnet_A",
        [1.21, 2.29, 4.77, 53.30, 44.86],
    ),
];

/// The README's row: VQF, Madgwick, Fusion, per-axis Kalman, per-axis
/// complementary.
const fn published(trial: &'static str, figures: [f64; 5]) -> Published {
    let [vqf_deg, madgwick_deg, fusion_deg, axis_kalman_deg, axis_complementary_deg] = figures;
    Published {
        trial,
        vqf_deg,
        madgwick_deg,
        fusion_deg,
        axis_kalman_deg,
        axis_complementary_deg,
    }
}

/// One row of a comparison table: a filter's figure on each trial.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// The filter's label.
    pub name: String,
    /// Inclination RMSE per trial, degrees, in the table's trial order
    /// (`None` where no row was scored).
    pub rmse_deg: Vec<Option<f64>>,
}

impl Row {
    /// The mean over the trials, degrees; `None` if any trial is missing.
    pub fn mean_deg(&self) -> Option<f64> {
        let all: Option<Vec<f64>> = self.rmse_deg.iter().copied().collect();
        let all = all.filter(|all| !all.is_empty())?;
        Some(all.iter().sum::<f64>() / all.len() as f64)
    }

    /// The worst trial's figure, degrees; `None` if any trial is missing.
    pub fn worst_deg(&self) -> Option<f64> {
        let all: Option<Vec<f64>> = self.rmse_deg.iter().copied().collect();
        all?.into_iter().reduce(f64::max)
    }
}

/// The published figures of [`BROAD`] as table rows, each labelled as
/// copied from the README (VQF, Madgwick, Fusion).
pub fn published_rows() -> Vec<Row> {
    let row = |name: &str, figure: fn(&Published) -> f64| Row {
        name: format!("{name}, from the BROAD README, not run here"),
        rmse_deg: BROAD.iter().map(|p| Some(figure(p))).collect(),
    };
    vec![
        row("VQF 6D (Python vqf 2.1.2)", |p| p.vqf_deg),
        row("Madgwick 6D (Python ahrs 0.4)", |p| p.madgwick_deg),
        row("x-io Fusion (Python imufusion 1.3.3)", |p| p.fusion_deg),
    ]
}

/// A markdown table: one line per row, a column per trial (headed by
/// its number, the trial name's first `_`-separated part), then the mean
/// and the worst; degrees to two decimals, `–` where missing.
pub fn markdown_table(trials: &[&str], rows: &[Row]) -> String {
    let cell = |value: Option<f64>| value.map_or_else(|| "–".to_string(), |v| format!("{v:.2}"));
    let mut out = String::from("| filter |");
    for trial in trials {
        let number = trial.split('_').next().unwrap_or(trial);
        let _ = write!(out, " {number} |");
    }
    out.push_str(" mean | worst |\n|---|");
    out.push_str(&"---:|".repeat(trials.len() + 2));
    out.push('\n');
    for row in rows {
        let _ = write!(out, "| {} |", row.name);
        for value in &row.rmse_deg {
            let _ = write!(out, " {} |", cell(*value));
        }
        let _ = writeln!(
            out,
            " {} | {} |",
            cell(row.mean_deg()),
            cell(row.worst_deg())
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_has_a_column_per_trial_then_the_mean_and_the_worst() {
        let rows = [Row {
            name: "x".into(),
            rmse_deg: vec![Some(1.0), Some(3.0)],
        }];
        let table = markdown_table(&["01_a", "06_b"], &rows);
        assert_eq!(
            table,
            "| filter | 01 | 06 | mean | worst |\n|---|---:|---:|---:|---:|\n\
             | x | 1.00 | 3.00 | 2.00 | 3.00 |\n"
        );
        let missing = Row {
            name: "y".into(),
            rmse_deg: vec![Some(1.0), None],
        };
        assert_eq!((missing.mean_deg(), missing.worst_deg()), (None, None));
    }

    #[test]
    fn the_published_means_are_the_readmes() {
        // The README rounds the means of its unrounded figures.
        for (row, readme) in published_rows().iter().zip([0.67, 1.65, 4.08]) {
            let mean = row.mean_deg().unwrap();
            assert!((mean - readme).abs() <= 0.0051, "{}: {mean}", row.name);
        }
    }

    #[test]
    fn samples_are_the_readings_in_si_units() {
        let fixture =
            crate::fixture::parse("t,gx,gy,gz,ax,ay,az\n0,0,0,0,0,0,1\n0.005,180,-90,0,0.5,0,1\n")
                .unwrap();
        let samples = imu_samples(&fixture);
        let [gx, gy, gz] = samples[1].gyro_rps;
        // ±250 °/s reads 131 LSB a °/s: 180 °/s is 23580 LSB exactly.
        assert!((gx - std::f64::consts::PI).abs() < 1e-9, "{gx}");
        assert!((gy + std::f64::consts::FRAC_PI_2).abs() < 1e-9, "{gy}");
        assert_eq!(gz, 0.0);
        assert_eq!(samples[1].accel_mps2[0], 0.5 * STANDARD_GRAVITY_MPS2);
        assert!((sample_period_s(&fixture) - 0.005).abs() < 1e-12);
    }
}
