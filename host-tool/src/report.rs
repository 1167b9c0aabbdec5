//! `host-tool report`: the thesis's error table (Table 4.1) for a stationary
//! fixture, with the inclination RMSE of every mode where the fixture has
//! ground truth.

use crate::fixture::Fixture;
use crate::metrics;
use crate::replay::{self, Mode, ReplayOptions};
use std::fmt::Write as _;

/// How the modes are run for the table.
#[derive(Clone, Copy, Debug)]
pub struct ReportOptions {
    /// Length of the leading stationary calibration window, s.
    pub calibration_s: f64,
    /// The device lies level while it calibrates.
    pub assume_level: bool,
    /// Every mode with the noise gate.
    pub noise_gate: bool,
}

/// The table, one row per mode, with a line that says how it was computed.
pub fn table(fixture: &Fixture, options: &ReportOptions) -> String {
    let mut text = String::new();
    let _ = writeln!(
        text,
        "{:<8} {:>9} {:>9} {:>9} {:>9} {:>11} {:>12}",
        "mode", "roll °", "pitch °", "yaw °", "mean °", "displ. m", "incl. RMSE °"
    );
    for mode in Mode::ALL {
        let replay_options = ReplayOptions {
            calibration_ms: (options.calibration_s * 1000.0).round() as u16,
            assume_level: options.assume_level,
            gate: options.noise_gate,
            ..ReplayOptions::new(mode)
        };
        let outputs = replay::run(fixture, &replay_options);
        let drift = metrics::stationary_drift(fixture, &outputs, options.calibration_s);
        let rmse = metrics::inclination_rmse(fixture, &outputs);
        let cell = |v: Option<f64>, digits: usize| {
            v.map_or_else(|| "-".to_string(), |v| format!("{v:.digits$}"))
        };
        let _ = writeln!(
            text,
            "{:<8} {:>9} {:>9} {:>9} {:>9} {:>11} {:>12}",
            mode.name(),
            cell(drift.map(|d| d.roll_deg), 3),
            cell(drift.map(|d| d.pitch_deg), 3),
            cell(drift.map(|d| d.yaw_deg), 3),
            cell(drift.map(|d| d.mean_angle_deg()), 3),
            cell(drift.map(|d| d.displacement_m), 4),
            cell(rmse, 2),
        );
    }
    let _ = writeln!(
        text,
        "drift = |value(calib + 61 s) − value(calib + 1 s)| (thesis Chapter 4); \
         RMSE over valid rows with ground truth; noise gate {}",
        if options.noise_gate {
            "on"
        } else {
            "off (--gate resets the velocity at rest)"
        }
    );
    text
}
