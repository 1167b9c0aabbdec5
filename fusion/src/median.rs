//! Median filter (thesis 2.4.2): each channel is the median of its last
//! three readings, which removes a single-sample spike whatever its size.
//! On the raw LSB, where it is exact: the median commutes with subtracting
//! the calibration's constant bias.

/// The median of the last three readings of six channels.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Median3 {
    /// The previous two readings, the older first.
    history: [[i16; 6]; 2],
    /// How many of them there are.
    count: u8,
}

impl Median3 {
    /// Records `reading` and replaces it by the median of it and the
    /// previous two (of fewer at the start: the reading itself, then the
    /// mean of two).
    #[inline(never)]
    pub fn filter(&mut self, reading: &mut [i16; 6]) {
        let current = *reading;
        let [older, previous] = &self.history;
        match self.count {
            0 => {}
            1 => {
                for i in 0..6 {
                    reading[i] = ((i32::from(previous[i]) + i32::from(current[i])) >> 1) as i16;
                }
            }
            _ => {
                for i in 0..6 {
                    reading[i] = median_of_three(older[i], previous[i], current[i]);
                }
            }
        }
        self.record(&current);
    }

    /// Records `reading` without filtering (while the filter is off, so
    /// that switching it on is seamless).
    #[inline(never)]
    pub fn record(&mut self, reading: &[i16; 6]) {
        self.history[0] = self.history[1];
        self.history[1] = *reading;
        self.count = (self.count + 1).min(2);
    }
}

/// The middle one of `a`, `b`, `c`.
fn median_of_three(a: i16, b: i16, c: i16) -> i16 {
    a.min(b).max(a.max(b).min(c))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn x(v: i16) -> [i16; 6] {
        [v, -v, 0, v, v, v]
    }

    #[test]
    fn a_single_spike_is_removed() {
        let mut median = Median3::default();
        let mut filter = |v: [i16; 6]| {
            let mut v = v;
            median.filter(&mut v);
            v
        };
        assert_eq!(filter(x(10)), x(10));
        assert_eq!(filter(x(30)), x(20)); // two values: their mean
        assert_eq!(filter(x(1000)), x(30));
        assert_eq!(filter(x(20)), x(30));
        assert_eq!(filter(x(25)), x(25));
    }

    #[test]
    fn every_order_gives_the_middle() {
        for [a, b, c] in [
            [1, 2, 3],
            [1, 3, 2],
            [2, 1, 3],
            [2, 3, 1],
            [3, 1, 2],
            [3, 2, 1],
            [5, 5, 1],
        ] {
            let mut sorted = [a, b, c];
            sorted.sort();
            assert_eq!(median_of_three(a, b, c), sorted[1]);
        }
    }
}
