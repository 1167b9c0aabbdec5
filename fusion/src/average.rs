//! Average smoothing (thesis 3.1, mode 4): the mean of the current and the
//! previous reading.

use crate::scalar::Scalar;
use crate::vector::Vec3;

/// Remembers the previous reading of one three-axis signal.
#[derive(Clone, Copy, Debug, Default)]
pub struct AverageSmoother<S> {
    previous: Option<Vec3<S>>,
}

impl<S: Scalar> AverageSmoother<S> {
    /// A smoother with no history; its first output is its first input.
    pub fn new() -> Self {
        Self { previous: None }
    }

    /// Returns (current + previous) / 2 and remembers the raw `current`.
    #[inline(never)]
    pub fn smooth(&mut self, current: Vec3<S>) -> Vec3<S> {
        let smoothed = match self.previous {
            Some(previous) => (current + previous).map(Scalar::half),
            None => current,
        };
        self.record(current);
        smoothed
    }

    /// Remembers `current` without smoothing it: keeps the history while the
    /// smoothing is off, so that turning it on is seamless.
    pub fn record(&mut self, current: Vec3<S>) {
        self.previous = Some(current);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn output_is_the_mean_of_the_last_two_inputs() {
        let mut smoother = AverageSmoother::new();
        assert_eq!(
            smoother.smooth(Vec3::new(2.0f32, 0.0, -4.0)),
            Vec3::new(2.0, 0.0, -4.0)
        );
        assert_eq!(
            smoother.smooth(Vec3::new(4.0, 1.0, 0.0)),
            Vec3::new(3.0, 0.5, -2.0)
        );
        assert_eq!(
            smoother.smooth(Vec3::new(4.0, 1.0, 0.0)),
            Vec3::new(4.0, 1.0, 0.0)
        );
    }
}
