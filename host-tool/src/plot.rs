//! `host-tool plot`: angles, displacement and direction over time, a panel
//! per quantity, in the spirit of the thesis's figures (Chapter 4): every
//! estimate a file holds (a replay's output, a recording's fused channels)
//! or that the chosen modes make of its samples, with the ground truth
//! where the file has it. PNG or SVG by the output's extension; the text is
//! drawn in a font built into the binary (`assets/`).

use crate::fixture::Fixture;
use crate::progress::Progress;
use crate::recording::{Recording, DEVICE_FUSED_TOPIC};
use crate::replay::{self, Mode, ReplayOptions};
use fusion::Direction;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Width and height of a plot, pixels.
pub const SIZE: (u32, u32) = (1200, 1500);

/// One estimate over time.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Series {
    /// The legend's name: the estimator, "truth", a file's.
    pub name: String,
    /// Times, s.
    pub t_s: Vec<f64>,
    /// Roll, pitch, yaw, degrees, a vector each.
    pub angles_deg: [Vec<f64>; 3],
    /// Displacement along x, y, z, m (empty where the source has none).
    pub displacement_m: [Vec<f64>; 3],
    /// Direction of travel (empty where the source has none).
    pub direction: Vec<Direction>,
}

impl Series {
    fn named(name: &str) -> Self {
        Self {
            name: name.to_string(),
            ..Self::default()
        }
    }

    fn push_angles(&mut self, t_s: f64, roll: f64, pitch: f64, yaw: f64) {
        self.t_s.push(t_s);
        for (axis, value) in self.angles_deg.iter_mut().zip([roll, pitch, yaw]) {
            axis.push(value);
        }
    }
}

/// The estimates of `modes` replayed over `fixture` (calibrated as if level
/// when `assume_level`), and its truth.
pub fn from_fixture(fixture: &Fixture, modes: &[Mode], assume_level: bool) -> Vec<Series> {
    let mut all = Vec::new();
    let progress = Progress::new("plot: replaying", (fixture.rows.len() * modes.len()) as u64);
    for &mode in modes {
        let options = ReplayOptions {
            assume_level,
            ..ReplayOptions::new(mode)
        };
        let outputs = replay::run_showing(fixture, &options, &progress);
        let mut series = Series::named(mode.name());
        for (row, out) in fixture.rows.iter().zip(&outputs) {
            let e = out.euler();
            series.push_angles(row.t_s, e.roll.into(), e.pitch.into(), e.yaw.into());
            for (axis, value) in series
                .displacement_m
                .iter_mut()
                .zip(out.displacement_m.to_array())
            {
                axis.push(value.into());
            }
            series.direction.push(out.direction);
        }
        all.push(series);
    }
    let mut truth = Series::named("truth");
    let origin = fixture.rows.iter().find_map(|r| r.truth_position_m);
    for row in &fixture.rows {
        let (Some(q), true) = (row.truth_quaternion(), row.valid) else {
            continue;
        };
        let e = q.to_euler();
        truth.push_angles(row.t_s, e.roll.into(), e.pitch.into(), e.yaw.into());
        if let (Some(p), Some(o)) = (row.truth_position_m, origin) {
            for (i, axis) in truth.displacement_m.iter_mut().enumerate() {
                axis.push(p[i] - o[i]);
            }
        }
    }
    if truth.displacement_m[0].len() != truth.t_s.len() {
        truth.displacement_m = Default::default();
    }
    if !truth.t_s.is_empty() {
        all.push(truth);
    }
    all
}

/// The estimates in a replay's output CSV (`replay::OUTPUT_HEADER`).
pub fn from_replay_output(text: &str, name: &str) -> Result<Vec<Series>, String> {
    let mut series = Series::named(name);
    let mut header_seen = false;
    for (index, line) in text.lines().enumerate() {
        let content = line.trim();
        if content.is_empty() || content.starts_with('#') {
            continue;
        }
        if !header_seen {
            header_seen = true;
            continue;
        }
        let fields: Vec<&str> = line.split(',').collect();
        let bad = |why: &str| format!("line {}: {why}", index + 1);
        // (A replay of a recording adds the device's angles after these.)
        if fields.len() < 15 {
            return Err(bad(&format!("{} fields, not 15", fields.len())));
        }
        let number = |i: usize| {
            fields[i]
                .trim()
                .parse::<f64>()
                .map_err(|_| bad(&format!("{:?} is not a number", fields[i])))
        };
        series.push_angles(number(0)?, number(1)?, number(2)?, number(3)?);
        for (axis, column) in series.displacement_m.iter_mut().zip(11..14) {
            axis.push(number(column)?);
        }
        let direction = Direction::from_label(fields[14].trim())
            .ok_or_else(|| bad(&format!("{:?} is not a direction", fields[14])))?;
        series.direction.push(direction);
    }
    if series.t_s.is_empty() {
        return Err("no rows".into());
    }
    Ok(vec![series])
}

/// The fused channels a recording may hold: the device's, the host's, and
/// a replay's (`host-tool replay … --out OUT.mcap`).
const FUSED_TOPICS: [(&str, &str); 3] = [
    (DEVICE_FUSED_TOPIC, "device"),
    ("/host/fused", "host"),
    ("/replay/fused", "replay"),
];

/// The orientations the host records without a fused channel.
const ORIENTATION_TOPICS: [(&str, &str); 2] = [
    ("/host/orientation/cf1", "host cf1"),
    ("/host/orientation/cf2", "host cf2"),
];

/// Every estimate a recording holds: its fused channels, and the host's
/// other estimators from their orientations (angles and displacement, no
/// direction). Times from its first raw sample (else its first message),
/// as a replay of its samples counts them.
pub fn from_recording(recording: &Recording) -> Vec<Series> {
    let first = |topic: &str| {
        recording
            .topics
            .get(topic)
            .and_then(|m| m.first())
            .map(|m| m.log_time_ns)
    };
    let start = first(crate::recording::RAW_TOPIC)
        .or_else(|| recording.topics.keys().filter_map(|t| first(t)).min())
        .unwrap_or(0);
    let seconds = |log_time_ns: u64| (log_time_ns as f64 - start as f64) / 1e9;
    let mut all = Vec::new();
    for (topic, label) in FUSED_TOPICS {
        let Some(messages) = recording.topics.get(topic) else {
            continue;
        };
        let estimator = messages
            .first()
            .and_then(|m| m.value["estimator"].as_str())
            .unwrap_or("?");
        let mut series = Series::named(&format!("{label} {estimator}"));
        let mut displaced = true;
        for message in messages {
            let v = &message.value;
            let (Some(roll), Some(pitch), Some(yaw)) = (
                v["roll_deg"].as_f64(),
                v["pitch_deg"].as_f64(),
                v["yaw_deg"].as_f64(),
            ) else {
                continue;
            };
            series.push_angles(seconds(message.log_time_ns), roll, pitch, yaw);
            for (axis, key) in series.displacement_m.iter_mut().zip(["x", "y", "z"]) {
                match v["displacement_m"][key].as_f64() {
                    Some(value) => axis.push(value),
                    None => displaced = false,
                }
            }
            let direction = v["direction"].as_str().and_then(Direction::from_label);
            series.direction.push(direction.unwrap_or_default());
        }
        if !displaced {
            series.displacement_m = Default::default();
        }
        if !series.t_s.is_empty() {
            all.push(series);
        }
    }
    for (topic, name) in ORIENTATION_TOPICS {
        let Some(messages) = recording.topics.get(topic) else {
            continue;
        };
        let mut series = Series::named(name);
        for message in messages {
            let v = &message.value;
            let q = ["w", "x", "y", "z"].map(|k| v["rotation"][k].as_f64());
            let t = ["x", "y", "z"].map(|k| v["translation"][k].as_f64());
            let ([Some(w), Some(x), Some(y), Some(z)], [Some(dx), Some(dy), Some(dz)]) = (q, t)
            else {
                continue;
            };
            let e = fusion::Quaternion::new(w as f32, x as f32, y as f32, z as f32).to_euler();
            series.push_angles(
                seconds(message.log_time_ns),
                e.roll.into(),
                e.pitch.into(),
                e.yaw.into(),
            );
            for (axis, value) in series.displacement_m.iter_mut().zip([dx, dy, dz]) {
                axis.push(value);
            }
        }
        if !series.t_s.is_empty() {
            all.push(series);
        }
    }
    all
}

/// Refuses an output that is neither `.png` nor `.svg`, before any work.
pub fn check_output(out: &Path) -> Result<(), String> {
    match out
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("png" | "svg") => crate::output::check(out, &[]),
        _ => Err(format!(
            "{}: the plot's name must end in .png or .svg",
            out.display()
        )),
    }
}

/// Draws `series` into `out` (PNG or SVG by its extension), written whole
/// or not at all.
pub fn draw(series: &[Series], title: &str, out: &Path) -> Result<(), String> {
    if series.iter().all(|s| s.t_s.is_empty()) {
        return Err("nothing to plot".into());
    }
    register_font()?;
    let extension = out
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match extension.as_deref() {
        Some("svg") => {
            let mut svg = String::new();
            {
                let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
                draw_on(&root, series, title)?;
                root.present().map_err(|e| format!("cannot draw: {e}"))?;
            }
            crate::output::write_atomically(out, &[], svg.as_bytes())
        }
        // plotters encodes by the file's extension: a temporary .png.
        Some("png") => crate::output::write_through(out, &[], true, Some("png"), |temporary| {
            let root = BitMapBackend::new(temporary, SIZE).into_drawing_area();
            draw_on(&root, series, title)?;
            root.present()
                .map_err(|e| format!("cannot write {}: {e}", out.display()))
        }),
        _ => Err(format!(
            "{}: the plot's name must end in .png or .svg",
            out.display()
        )),
    }
}

/// The font the text is drawn in, once.
fn register_font() -> Result<(), String> {
    static FONT: &[u8] = include_bytes!("../assets/DejaVuSansMono.ttf");
    static REGISTERED: std::sync::OnceLock<Result<(), String>> = std::sync::OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
                .map_err(|_| "the built-in font is unreadable".to_string())
        })
        .clone()
}

/// One line of a panel.
struct Line {
    label: String,
    colour: RGBAColor,
    points: Vec<(f64, f64)>,
}

impl Line {
    /// `values` of `series` over its times, thinned ([`thinned`]).
    fn of(
        series: &Series,
        label: String,
        colour: RGBAColor,
        values: impl Iterator<Item = f64>,
    ) -> Self {
        Self {
            label,
            colour,
            points: thinned(series.t_s.iter().copied().zip(values).collect()),
        }
    }
}

/// How a panel's value axis is labelled.
enum ValueAxis<'a> {
    /// Numbers in a unit.
    Unit(&'a str),
    /// The directions of travel at their levels.
    Directions,
}

/// A panel: its caption, axes, lines and legend.
fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    caption: &str,
    time: (f64, f64),
    values: (f64, f64),
    axis: ValueAxis<'_>,
    lines: Vec<Line>,
) -> Result<(), String> {
    let failed = |e: DrawingAreaErrorKind<DB::ErrorType>| format!("cannot draw: {e:?}");
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(60)
        .build_cartesian_2d(time.0..time.1, values.0..values.1)
        .map_err(failed)?;
    let mut mesh = chart.configure_mesh();
    mesh.light_line_style(TRANSPARENT).x_desc("time, s");
    let label_direction = |v: &f64| direction_label(*v).to_string();
    match axis {
        ValueAxis::Unit(unit) => mesh.y_desc(unit),
        ValueAxis::Directions => mesh.y_labels(7).y_label_formatter(&label_direction),
    };
    mesh.draw().map_err(failed)?;
    for line in lines {
        let colour = line.colour;
        chart
            .draw_series(LineSeries::new(line.points, colour.stroke_width(2)))
            .map_err(failed)?
            .label(line.label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(failed)
}

/// The panels: roll, pitch, yaw, displacement, direction.
fn draw_on<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    series: &[Series],
    title: &str,
) -> Result<(), String> {
    let failed = |e: DrawingAreaErrorKind<DB::ErrorType>| format!("cannot draw: {e:?}");
    root.fill(&WHITE).map_err(failed)?;
    let root = root.titled(title, ("sans-serif", 22)).map_err(failed)?;
    let panels = root.split_evenly((5, 1));
    let (t0, t1) = span(series.iter().flat_map(|s| s.t_s.iter().copied()));
    let time = (t0, if t1 > t0 { t1 } else { t0 + 1.0 });
    let colour = |i: usize| Palette99::pick(i).to_rgba();
    for (axis, name) in ["roll", "pitch", "yaw"].into_iter().enumerate() {
        let values = padded(span(
            series
                .iter()
                .flat_map(|s| s.angles_deg[axis].iter().copied()),
        ));
        let lines = series
            .iter()
            .enumerate()
            .map(|(i, s)| {
                Line::of(
                    s,
                    s.name.clone(),
                    colour(i),
                    s.angles_deg[axis].iter().copied(),
                )
            })
            .collect();
        let caption = format!("{name}, °");
        draw_panel(
            &panels[axis],
            &caption,
            time,
            values,
            ValueAxis::Unit("°"),
            lines,
        )?;
    }
    // Displacement: x, y, z of each estimate that has one.
    let with_displacement: Vec<&Series> = series
        .iter()
        .filter(|s| s.displacement_m[0].len() == s.t_s.len() && !s.t_s.is_empty())
        .collect();
    let values = padded(span(
        with_displacement
            .iter()
            .flat_map(|s| s.displacement_m.iter().flatten().copied()),
    ));
    let mut lines = Vec::new();
    for (i, s) in with_displacement.iter().enumerate() {
        for (axis, label) in ["x", "y", "z"].into_iter().enumerate() {
            let c = colour(3 * i + axis + series.len());
            let values = s.displacement_m[axis].iter().copied();
            lines.push(Line::of(s, format!("{} d{label}", s.name), c, values));
        }
    }
    draw_panel(
        &panels[3],
        "displacement (world axes), m",
        time,
        values,
        ValueAxis::Unit("m"),
        lines,
    )?;
    // Direction: −z … rest … +z as −3 … 3.
    let lines = series
        .iter()
        .enumerate()
        .filter(|(_, s)| s.direction.len() == s.t_s.len() && !s.direction.is_empty())
        .map(|(i, s)| {
            let levels = s.direction.iter().map(|&d| direction_level(d));
            Line::of(s, s.name.clone(), colour(i), levels)
        })
        .collect();
    draw_panel(
        &panels[4],
        "direction of travel",
        time,
        (-3.5, 3.5),
        ValueAxis::Directions,
        lines,
    )
}

/// At most about this many points of a line are drawn: a panel is 1,100
/// pixels wide, and more only make the file larger.
const MOST_POINTS: usize = 2_400;

/// Every k-th point of `points`, k such that at most [`MOST_POINTS`] remain
/// (the last one always kept).
fn thinned(points: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    let step = points.len().div_ceil(MOST_POINTS).max(1);
    let last = points.last().copied();
    let mut kept: Vec<(f64, f64)> = points.into_iter().step_by(step).collect();
    if let Some(last) = last {
        if kept.last() != Some(&last) {
            kept.push(last);
        }
    }
    kept
}

/// The level a direction is drawn at: ±1 x, ±2 y, ±3 z, 0 at rest.
fn direction_level(direction: Direction) -> f64 {
    match direction {
        Direction::Rest => 0.0,
        Direction::PositiveX => 1.0,
        Direction::NegativeX => -1.0,
        Direction::PositiveY => 2.0,
        Direction::NegativeY => -2.0,
        Direction::PositiveZ => 3.0,
        Direction::NegativeZ => -3.0,
    }
}

/// The label of a level (see [`direction_level`]).
fn direction_label(level: f64) -> &'static str {
    Direction::ALL
        .into_iter()
        .find(|&d| (direction_level(d) - level).abs() < 0.25)
        .map_or("", Direction::label)
}

/// The smallest and largest finite value (0, 1 for none).
fn span(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if lo > hi {
        (0.0, 1.0)
    } else {
        (lo, hi)
    }
}

/// A span with a margin, never empty.
fn padded((lo, hi): (f64, f64)) -> (f64, f64) {
    let margin = ((hi - lo) * 0.05).max(1e-3);
    (lo - margin, hi + margin)
}
