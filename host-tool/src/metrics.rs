//! The thesis's error measures (Chapter 4) and the BROAD benchmark's.

use crate::fixture::Fixture;
use fusion::wrap_degrees;
use fusion::{PipelineOutput, Quaternion};

/// Drift over the thesis's stationary window: |value(start + 61 s) −
/// value(start + 1 s)| per axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StationaryDrift {
    /// Roll change, degrees.
    pub roll_deg: f64,
    /// Pitch change, degrees.
    pub pitch_deg: f64,
    /// Yaw change, degrees.
    pub yaw_deg: f64,
    /// Norm of the displacement change, m.
    pub displacement_m: f64,
    /// Norm of the velocity change, m/s.
    pub velocity_mps: f64,
}

impl StationaryDrift {
    /// The mean angle error over the three axes, as Table 4.1 reports it.
    pub fn mean_angle_deg(&self) -> f64 {
        (self.roll_deg + self.pitch_deg + self.yaw_deg) / 3.0
    }
}

/// Index of the first row at or after `t_s`.
pub fn index_at(fixture: &Fixture, t_s: f64) -> Option<usize> {
    fixture.rows.iter().position(|r| r.t_s >= t_s - 1e-9)
}

/// The thesis's stationary-test error with the window starting at `start_s`
/// (the end of calibration): samples at `start_s + 1` and `start_s + 61`.
/// `None` if the fixture is shorter than that.
pub fn stationary_drift(
    fixture: &Fixture,
    outputs: &[PipelineOutput],
    start_s: f64,
) -> Option<StationaryDrift> {
    drift_between(fixture, outputs, start_s + 1.0, start_s + 61.0)
}

/// |value(to_s) − value(from_s)| per axis, at the first rows at or after
/// those times; `None` if the fixture is shorter.
pub fn drift_between(
    fixture: &Fixture,
    outputs: &[PipelineOutput],
    from_s: f64,
    to_s: f64,
) -> Option<StationaryDrift> {
    let first = outputs.get(index_at(fixture, from_s)?)?;
    let last = outputs.get(index_at(fixture, to_s)?)?;
    let (a, b) = (first.euler(), last.euler());
    let angle = |x: f32, y: f32| wrap_degrees(y - x).abs() as f64;
    Some(StationaryDrift {
        roll_deg: angle(a.roll, b.roll),
        pitch_deg: angle(a.pitch, b.pitch),
        yaw_deg: angle(a.yaw, b.yaw),
        displacement_m: (last.displacement_m - first.displacement_m).norm() as f64,
        velocity_mps: (last.velocity_mps - first.velocity_mps).norm() as f64,
    })
}

/// Inclination RMSE, degrees (BROAD's metric): over the rows that are valid,
/// have ground truth and are past calibration. `None` if there are none.
pub fn inclination_rmse(fixture: &Fixture, outputs: &[PipelineOutput]) -> Option<f64> {
    inclination_rmse_of(
        fixture,
        outputs
            .iter()
            .map(|out| (!out.calibrating).then_some(out.orientation)),
    )
}

/// Inclination RMSE, degrees, of any estimator's orientations (body →
/// world), one per row, `None` for a row the estimator does not offer for
/// scoring (our pipeline's calibration window): over the rows that are
/// valid, have ground truth and have an orientation. `None` if there are
/// none. [`inclination_rmse`] scores the pipeline through it, so that a
/// filter from outside `fusion` is scored by the same lines.
pub fn inclination_rmse_of(
    fixture: &Fixture,
    orientations: impl IntoIterator<Item = Option<Quaternion>>,
) -> Option<f64> {
    let (sum, count) = fixture
        .rows
        .iter()
        .zip(orientations)
        .filter(|(row, _)| row.valid)
        .filter_map(|(row, estimate)| {
            Some(estimate?.inclination_error_deg(row.truth_quaternion()?))
        })
        .fold((0.0f64, 0usize), |(s, n), e| {
            (s + (e as f64).powi(2), n + 1)
        });
    (count > 0).then(|| (sum / count as f64).sqrt())
}
