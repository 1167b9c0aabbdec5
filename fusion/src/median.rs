//! Median filter (thesis 2.4.2): each axis is replaced by the median of its last
//! `N` readings; for an even count, the mean of the two middle values.

use crate::scalar::Scalar;
use crate::vector::Vec3;
use heapless::HistoryBuf;

/// The thesis's window length.
pub const DEFAULT_MEDIAN_WINDOW: usize = 3;

/// A per-axis running median over the last `N` readings of a three-axis signal.
#[derive(Clone, Debug)]
pub struct MedianFilter<S, const N: usize = DEFAULT_MEDIAN_WINDOW> {
    window: HistoryBuf<Vec3<S>, N>,
}

impl<S: Scalar, const N: usize> Default for MedianFilter<S, N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<S: Scalar, const N: usize> MedianFilter<S, N> {
    /// An empty filter. Until `N` readings have arrived, the median is taken
    /// over those there are.
    pub fn new() -> Self {
        Self {
            window: HistoryBuf::new(),
        }
    }

    /// Adds `reading` and returns the per-axis median of the window.
    pub fn filter(&mut self, reading: Vec3<S>) -> Vec3<S> {
        self.record(reading);
        let values = self.window.as_slice();
        Vec3::new(
            median_of::<S, N>(values, Axis::X),
            median_of::<S, N>(values, Axis::Y),
            median_of::<S, N>(values, Axis::Z),
        )
    }

    /// Adds `reading` without taking the median: keeps the window full while
    /// the filter is off, so that turning it on is seamless.
    pub fn record(&mut self, reading: Vec3<S>) {
        self.window.write(reading);
    }
}

/// One component of a [`Vec3`].
#[derive(Clone, Copy)]
enum Axis {
    X,
    Y,
    Z,
}

/// Median of one component over `values` (non-empty, at most `N` long). One
/// function for the three axes, out of line: three inlined copies of the sort
/// took 1.7 KB of AVR flash.
#[inline(never)]
fn median_of<S: Scalar, const N: usize>(values: &[Vec3<S>], axis: Axis) -> S {
    let component = |v: &Vec3<S>| match axis {
        Axis::X => v.x,
        Axis::Y => v.y,
        Axis::Z => v.z,
    };
    let mut sorted: heapless::Vec<S, N> = values.iter().map(component).collect();
    // Insertion sort: N is a handful of samples.
    for i in 1..sorted.len() {
        let mut j = i;
        while j > 0 && sorted[j - 1] > sorted[j] {
            sorted.swap(j - 1, j);
            j -= 1;
        }
    }
    let len = sorted.len();
    match len {
        0 => S::ZERO,
        _ if len % 2 == 1 => sorted[len / 2],
        _ => (sorted[len / 2 - 1] + sorted[len / 2]).half(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn x(v: f32) -> Vec3<f32> {
        Vec3::new(v, -v, 0.0)
    }

    #[test]
    fn a_single_spike_is_removed() {
        let mut median: MedianFilter<f32> = MedianFilter::new();
        assert_eq!(median.filter(x(1.0)), x(1.0));
        assert_eq!(median.filter(x(3.0)), x(2.0)); // two values: their mean
        assert_eq!(median.filter(x(100.0)), x(3.0));
        assert_eq!(median.filter(x(2.0)), x(3.0));
        assert_eq!(median.filter(x(2.5)), x(2.5));
    }

    #[test]
    fn even_windows_average_the_middle_pair() {
        let mut median: MedianFilter<f32, 4> = MedianFilter::new();
        for v in [4.0, 1.0, 3.0, 2.0] {
            median.filter(x(v));
        }
        assert_eq!(median.filter(x(10.0)), x(2.5)); // window 1, 3, 2, 10
    }
}
