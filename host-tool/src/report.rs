//! `host-tool report`: the thesis's error table (Table 4.1),
//! |value(start + to) − value(start + from)| per axis (1 s and 61 s after
//! calibration by default), with the inclination RMSE where there is ground
//! truth: for every mode replayed over a fixture or a recording's raw
//! samples, and for the estimates a recording holds (the device's, the
//! host's). As a terminal table, Markdown or JSON.

use crate::fixture::Fixture;
use crate::metrics;
use crate::plot::Series;
use crate::progress::Progress;
use crate::replay::{self, Mode, ReplayOptions};
use fusion::wrap_degrees;
use serde_json::json;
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
    /// The drift's two instants, s after calibration (the thesis: 1, 61).
    pub window_s: (f64, f64),
}

/// How the table is written.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Format {
    /// Aligned columns for a terminal.
    #[default]
    Text,
    /// A Markdown table.
    Markdown,
    /// One JSON document.
    Json,
}

/// One line of the table.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// The mode or estimate.
    pub name: String,
    /// |Δroll|, |Δpitch|, |Δyaw| over the window, degrees; `None` when the
    /// estimate is shorter than the window.
    pub drift_deg: Option<[f64; 3]>,
    /// |Δdisplacement| over the window, m.
    pub displacement_m: Option<f64>,
    /// Inclination RMSE against the ground truth, degrees.
    pub rmse_deg: Option<f64>,
}

/// A row per mode, replayed over `fixture`.
pub fn mode_rows(fixture: &Fixture, options: &ReportOptions) -> Vec<Row> {
    let progress = Progress::new(
        "report: replaying every mode",
        (fixture.rows.len() * Mode::ALL.len()) as u64,
    );
    Mode::ALL
        .into_iter()
        .map(|mode| {
            let replay_options = ReplayOptions {
                calibration_ms: (options.calibration_s * 1000.0).round() as u16,
                assume_level: options.assume_level,
                gate: options.noise_gate,
                ..ReplayOptions::new(mode)
            };
            let outputs = replay::run_showing(fixture, &replay_options, &progress);
            let (from, to) = options.window_s;
            let drift = metrics::drift_between(
                fixture,
                &outputs,
                options.calibration_s + from,
                options.calibration_s + to,
            );
            Row {
                name: mode.name().to_string(),
                drift_deg: drift.map(|d| [d.roll_deg, d.pitch_deg, d.yaw_deg]),
                displacement_m: drift.map(|d| d.displacement_m),
                rmse_deg: metrics::inclination_rmse(fixture, &outputs),
            }
        })
        .collect()
}

/// A row per estimate a recording holds, its window counted from the
/// estimate's first sample (the end of its calibration).
pub fn series_rows(series: &[Series], window_s: (f64, f64)) -> Vec<Row> {
    series
        .iter()
        .map(|s| {
            let start = s.t_s.first().copied().unwrap_or(0.0);
            let at = |t: f64| s.t_s.iter().position(|&x| x >= start + t - 1e-9);
            let (from, to) = (at(window_s.0), at(window_s.1));
            let pair = from.zip(to);
            let drift_deg = pair.map(|(a, b)| {
                [0, 1, 2].map(|axis| {
                    let (x, y) = (s.angles_deg[axis][a], s.angles_deg[axis][b]);
                    f64::from(wrap_degrees((y - x) as f32).abs())
                })
            });
            let displacement_m = pair
                .filter(|_| s.displacement_m[0].len() == s.t_s.len())
                .map(|(a, b)| {
                    (0..3)
                        .map(|axis| (s.displacement_m[axis][b] - s.displacement_m[axis][a]).powi(2))
                        .sum::<f64>()
                        .sqrt()
                });
            Row {
                name: s.name.clone(),
                drift_deg,
                displacement_m,
                rmse_deg: None,
            }
        })
        .collect()
}

fn cell(value: Option<f64>, digits: usize) -> String {
    value.map_or_else(|| "-".to_string(), |v| format!("{v:.digits$}"))
}

/// The columns of a row, as text.
fn cells(row: &Row) -> [String; 7] {
    let d = row.drift_deg;
    [
        row.name.clone(),
        cell(d.map(|d| d[0]), 3),
        cell(d.map(|d| d[1]), 3),
        cell(d.map(|d| d[2]), 3),
        cell(d.map(|d| (d[0] + d[1] + d[2]) / 3.0), 3),
        cell(row.displacement_m, 4),
        cell(row.rmse_deg, 2),
    ]
}

const HEADER: [&str; 7] = [
    "mode",
    "roll °",
    "pitch °",
    "yaw °",
    "mean °",
    "displ. m",
    "incl. RMSE °",
];

/// The table of `rows` in `format`, with `note` (how it was computed)
/// below it, or in the JSON.
pub fn render(rows: &[Row], format: Format, window_s: (f64, f64), note: &str) -> String {
    let mut text = String::new();
    match format {
        Format::Text => {
            let line = |c: &[String; 7]| {
                format!(
                    "{:<14} {:>9} {:>9} {:>9} {:>9} {:>11} {:>12}\n",
                    c[0], c[1], c[2], c[3], c[4], c[5], c[6]
                )
            };
            text.push_str(&line(&HEADER.map(str::to_string)));
            for row in rows {
                text.push_str(&line(&cells(row)));
            }
            let _ = writeln!(text, "{note}");
        }
        Format::Markdown => {
            let _ = writeln!(text, "| {} |", HEADER.join(" | "));
            let _ = writeln!(text, "|---|{}", "---:|".repeat(HEADER.len() - 1));
            for row in rows {
                let _ = writeln!(text, "| {} |", cells(row).join(" | "));
            }
            let _ = writeln!(text, "\n{note}");
        }
        Format::Json => {
            let rows: Vec<_> = rows
                .iter()
                .map(|row| {
                    let d = row.drift_deg;
                    json!({
                        "name": row.name,
                        "roll_deg": d.map(|d| d[0]),
                        "pitch_deg": d.map(|d| d[1]),
                        "yaw_deg": d.map(|d| d[2]),
                        "mean_deg": d.map(|d| (d[0] + d[1] + d[2]) / 3.0),
                        "displacement_m": row.displacement_m,
                        "inclination_rmse_deg": row.rmse_deg,
                    })
                })
                .collect();
            let document =
                json!({"window_s": [window_s.0, window_s.1], "rows": rows, "note": note});
            let _ = writeln!(text, "{document:#}");
        }
    }
    text
}

/// How the rows were computed, for below the table.
pub fn note(options: &ReportOptions) -> String {
    let (from, to) = options.window_s;
    format!(
        "drift = |value(calib + {to} s) − value(calib + {from} s)| (thesis Chapter 4); \
         RMSE over valid rows with ground truth; noise gate {}",
        if options.noise_gate {
            "on"
        } else {
            "off (--gate resets the velocity at rest)"
        }
    )
}
