//! `host-tool replay`: a fixture through the `fusion` pipeline, one output row
//! per input row.

use crate::fixture::Fixture;
use crate::progress::Progress;
use fusion::pipeline::Fusion;
use fusion::{
    EstimatorKind, Fixed, Float, Pipeline, PipelineConfig, PipelineOutput, Reading, SensorScale,
};
use std::fmt::Write as _;
use std::str::FromStr;

/// The thesis's modes (3.1) as `replay --mode` names them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// Gyro integration of the raw data.
    Raw,
    /// Gyro integration after average subtraction.
    AverageSubtraction,
    /// Accelerometer tilt only.
    Accelerometer,
    /// First-order complementary filter.
    Complementary1,
    /// Second-order complementary filter.
    Complementary2,
    /// Angle + bias Kalman filter.
    Kalman,
    /// The quaternion estimator (second-order low-pass of the world's
    /// horizontal specific force).
    Quaternion,
}

impl Mode {
    /// Every mode, in the order reports list them.
    pub const ALL: [Mode; 7] = [
        Mode::Raw,
        Mode::AverageSubtraction,
        Mode::Complementary1,
        Mode::Complementary2,
        Mode::Kalman,
        Mode::Quaternion,
        Mode::Accelerometer,
    ];

    /// The command-line name: the thesis's `raw` and `avgsub` for gyro
    /// integration, the estimator's name for the rest.
    pub fn name(self) -> &'static str {
        match self {
            Mode::Raw => "raw",
            Mode::AverageSubtraction => "avgsub",
            mode => mode.estimator().name(),
        }
    }

    /// The estimator this mode runs.
    pub fn estimator(self) -> EstimatorKind {
        match self {
            Mode::Raw | Mode::AverageSubtraction => EstimatorKind::GyroIntegration,
            Mode::Accelerometer => EstimatorKind::Accelerometer,
            Mode::Complementary1 => EstimatorKind::Complementary1,
            Mode::Complementary2 => EstimatorKind::Complementary2,
            Mode::Kalman => EstimatorKind::Kalman,
            Mode::Quaternion => EstimatorKind::Quaternion,
        }
    }

    /// Whether the mode calibrates and subtracts averages (every mode but raw).
    pub fn subtracts_average(self) -> bool {
        self != Mode::Raw
    }
}

impl FromStr for Mode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Mode::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| {
                let names: Vec<_> = Mode::ALL.iter().map(|m| m.name()).collect();
                format!("unknown mode {s:?}; expected one of {}", names.join(", "))
            })
    }
}

/// The arithmetic the pipeline runs in (`replay --numeric`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Numeric {
    /// Fixed point, the integer pipeline the firmware runs: bit for bit
    /// the device's results.
    #[default]
    Fixed,
    /// `f32`, the reference the fixed-point path is checked against.
    F32,
}

impl Numeric {
    /// Both, fixed point first.
    pub const ALL: [Numeric; 2] = [Numeric::Fixed, Numeric::F32];

    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            Numeric::Fixed => "fixed",
            Numeric::F32 => "f32",
        }
    }
}

impl FromStr for Numeric {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Numeric::ALL
            .into_iter()
            .find(|n| n.name() == s)
            .ok_or_else(|| format!("unknown numeric type {s:?}; expected fixed or f32"))
    }
}

/// What `replay` was asked to do.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReplayOptions {
    /// The mode.
    pub mode: Mode,
    /// Median filter on.
    pub median: bool,
    /// Average smoothing on.
    pub average: bool,
    /// Noise gate on.
    pub gate: bool,
    /// Calibration window, ms.
    pub calibration_ms: u16,
    /// The device lies level while it calibrates: subtract the
    /// accelerometer's offsets too.
    pub assume_level: bool,
    /// The arithmetic.
    pub numeric: Numeric,
}

impl ReplayOptions {
    /// The options for `mode` with everything else at its default.
    pub fn new(mode: Mode) -> Self {
        Self {
            mode,
            median: false,
            average: false,
            gate: false,
            calibration_ms: PipelineConfig::default().calibration_ms,
            assume_level: false,
            numeric: Numeric::default(),
        }
    }

    /// The protocol's flags for these options (as a device's fused frame
    /// would carry them).
    pub fn flags(&self) -> u8 {
        use protocol::flags;
        let set = |on: bool, bit: u8| if on { bit } else { 0 };
        set(self.mode.subtracts_average(), flags::SUBTRACT_AVERAGE)
            | set(self.median, flags::MEDIAN)
            | set(self.average, flags::AVERAGE)
            | set(self.gate, flags::NOISE_GATE)
            | set(self.assume_level, flags::LEVEL)
    }

    /// The pipeline configuration these options select for `fixture`
    /// (its rate and the sensor ranges it is read at).
    pub fn config(&self, fixture: &Fixture) -> PipelineConfig {
        PipelineConfig {
            estimator: self.mode.estimator(),
            subtract_average: self.mode.subtracts_average(),
            calibration_ms: self.calibration_ms,
            assume_level: self.assume_level,
            median: self.median,
            average: self.average,
            noise_gate: self.gate,
            rate_hz: fixture.rate_hz(),
            scale: fixture.sensor_scale(),
            ..PipelineConfig::default()
        }
    }
}

/// Runs the pipeline over every row; one output per row, in `f32` whatever
/// the arithmetic.
pub fn run(fixture: &Fixture, options: &ReplayOptions) -> Vec<PipelineOutput> {
    run_showing(fixture, options, &Progress::none())
}

/// [`run`], advancing `progress` a step a row.
pub fn run_showing(
    fixture: &Fixture,
    options: &ReplayOptions,
    progress: &Progress,
) -> Vec<PipelineOutput> {
    let config = options.config(fixture);
    match options.numeric {
        Numeric::Fixed => run_in_showing::<Fixed>(fixture, config, progress),
        Numeric::F32 => run_in_showing::<Float>(fixture, config, progress),
    }
}

/// Runs the pipeline with an explicit configuration.
pub fn run_with_config(
    fixture: &Fixture,
    config: PipelineConfig,
    numeric: Numeric,
) -> Vec<PipelineOutput> {
    match numeric {
        Numeric::Fixed => run_in::<Fixed>(fixture, config),
        Numeric::F32 => run_in::<Float>(fixture, config),
    }
}

/// Runs the pipeline in the arithmetic `N`: each row read as the sensor
/// would at the configuration's scale.
pub fn run_in<N: Fusion>(fixture: &Fixture, config: PipelineConfig) -> Vec<PipelineOutput> {
    run_in_showing::<N>(fixture, config, &Progress::none())
}

/// [`run_in`], advancing `progress` a step a row.
fn run_in_showing<N: Fusion>(
    fixture: &Fixture,
    config: PipelineConfig,
    progress: &Progress,
) -> Vec<PipelineOutput> {
    let mut pipeline: Pipeline<N> = Pipeline::new(config);
    readings(fixture, config.scale)
        .map(|reading| {
            pipeline.update(reading);
            progress.advance(1);
            pipeline.output()
        })
        .collect()
}

/// Each row as the pipeline takes it: read as the sensor would at `scale`
/// ([`FixtureRow::to_raw`](crate::fixture::FixtureRow::to_raw)), at the
/// row's time.
pub fn readings(fixture: &Fixture, scale: SensorScale) -> impl Iterator<Item = Reading> + '_ {
    fixture
        .rows
        .iter()
        .map(move |row| row.to_raw(scale).reading(row.t_us()))
}

/// The header of a replay CSV.
pub const OUTPUT_HEADER: &str = "t,roll,pitch,yaw,qw,qx,qy,qz,vx,vy,vz,dx,dy,dz,dir";

/// The replay CSV: the input's times beside the outputs.
pub fn to_csv(fixture: &Fixture, outputs: &[PipelineOutput]) -> String {
    to_csv_beside(fixture, outputs, None)
}

/// The columns a replay of a recording adds beside its own: the device's
/// angles for the same sample, degrees (empty where it sent none).
pub const DEVICE_COLUMNS: &str = "device_roll,device_pitch,device_yaw";

/// The replay CSV, with the device's angles of each row ([`DEVICE_COLUMNS`],
/// millidegrees in, degrees out) beside it when `device` is given.
pub fn to_csv_beside(
    fixture: &Fixture,
    outputs: &[PipelineOutput],
    device: Option<&[Option<[i64; 3]>]>,
) -> String {
    let mut out = String::with_capacity(outputs.len() * 140);
    out.push_str(OUTPUT_HEADER);
    if device.is_some() {
        out.push(',');
        out.push_str(DEVICE_COLUMNS);
    }
    out.push('\n');
    for (index, (row, o)) in fixture.rows.iter().zip(outputs).enumerate() {
        let e = o.euler();
        let q = o.orientation;
        let (v, d) = (o.velocity_mps, o.displacement_m);
        let _ = writeln!(
            out,
            "{:.6},{:.4},{:.4},{:.4},{:.6},{:.6},{:.6},{:.6},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{}",
            row.t_s,
            e.roll,
            e.pitch,
            e.yaw,
            q.w,
            q.x,
            q.y,
            q.z,
            v.x,
            v.y,
            v.z,
            d.x,
            d.y,
            d.z,
            o.direction.label()
        );
        if let Some(device) = device {
            out.pop(); // the line's end, after the device's columns instead
            match device.get(index).copied().flatten() {
                Some(angles) => {
                    let [r, p, y] = angles.map(|m| m as f64 / 1000.0);
                    let _ = writeln!(out, ",{r:.3},{p:.3},{y:.3}");
                }
                None => out.push_str(",,,\n"),
            }
        }
    }
    out
}
