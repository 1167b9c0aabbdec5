//! Median filter (thesis 2.4.2): each channel is the median of its last
//! three readings, which removes a single-sample spike whatever its size.
//! On the raw LSB, where it is exact: the median commutes with subtracting
//! the calibration's constant bias.

/// The median of the last three readings of six channels.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Median3 {
    /// The previous two readings, in either order (the median does not
    /// care): each new one replaces the older.
    history: [[i16; 6]; 2],
    /// Which of them is the older.
    older: u8,
    /// How many of them there are.
    count: u8,
}

impl Median3 {
    /// Records `reading` and replaces it by the median of it and the
    /// previous two (of fewer at the start: the reading itself, then the
    /// mean of two).
    #[inline(never)]
    pub fn filter(&mut self, reading: &mut [i16; 6]) {
        let older = usize::from(self.older & 1);
        let [a, b] = &mut self.history;
        let (old, newer) = if older == 0 { (a, b) } else { (b, a) };
        for i in 0..6 {
            let current = reading[i];
            reading[i] = match self.count {
                0 => current,
                1 => ((i32::from(newer[i]) + i32::from(current)) >> 1) as i16,
                _ => median_of_three(old[i], newer[i], current),
            };
            old[i] = current;
        }
        self.older ^= 1;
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
