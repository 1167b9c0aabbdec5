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
    #[cfg_attr(target_arch = "avr", inline(never))]
    #[cfg_attr(not(target_arch = "avr"), inline(always))]
    pub fn filter(&mut self, reading: &mut [i16; 6]) {
        #[cfg(target_arch = "avr")]
        if self.count == 2 {
            avr::filter(&mut self.history, reading, self.older & 1);
            self.older ^= 1;
            return;
        }
        let older = usize::from(self.older & 1);
        let [a, b] = &mut self.history;
        let (old, newer) = if older == 0 { (a, b) } else { (b, a) };
        for i in 0..6 {
            let current = reading[i];
            reading[i] = match self.count {
                0 => current,
                1 => ((i32::from(newer[i]) + i32::from(current)) >> 1) as i16,
                #[cfg(not(target_arch = "avr"))]
                _ => median_of_three(old[i], newer[i], current),
                // (On the AVR the kernel above took this case.)
                #[cfg(target_arch = "avr")]
                _ => current,
            };
            old[i] = current;
        }
        self.older ^= 1;
        self.count = (self.count + 1).min(2);
    }
}

/// The middle one of `a`, `b`, `c`.
#[cfg(not(target_arch = "avr"))]
fn median_of_three(a: i16, b: i16, c: i16) -> i16 {
    a.min(b).max(a.max(b).min(c))
}

/// The AVR assembly of [`Median3::filter`] once it holds two readings, the
/// same bits as the Rust beside it (see the attitude kernels,
/// `crate::attitude`, for the conventions).
#[cfg(target_arch = "avr")]
#[allow(unsafe_code)]
mod avr {
    use core::arch::asm;

    /// For each channel (the two rows of `history` at Z and Z+12, the
    /// reading at X): the reading replaced by the median of the three, and
    /// kept in the older row (row 1 when `older` is 1).
    #[inline(never)]
    pub(super) extern "C" fn filter(
        history: &mut [[i16; 6]; 2],
        reading: &mut [i16; 6],
        older: u8,
    ) {
        // SAFETY: reads and writes `history` and `reading`; every register
        // it writes is declared.
        unsafe {
            asm!(
                "ldi r24, 6\n20:",
                "ld r16, Z\nldd r17, Z+1\nldd r18, Z+12\nldd r19, Z+13",
                "ld r20, X+\nld r21, X",
                // the current reading into the older row
                "sbrc r25, 0\nrjmp 1f\nst Z, r20\nstd Z+1, r21\nrjmp 2f",
                "1:\nstd Z+12, r20\nstd Z+13, r21",
                // min(a, b) in r17:r16, max(a, b) in r19:r18
                "2:\ncp r18, r16\ncpc r19, r17\nbrge 3f\nmovw r22, r16\nmovw r16, r18\nmovw r18, r22",
                // min(max, c) in r19:r18, then the larger of it and min
                "3:\ncp r20, r18\ncpc r21, r19\nbrge 4f\nmovw r18, r20",
                "4:\ncp r18, r16\ncpc r19, r17\nbrge 5f\nmovw r18, r16",
                "5:\nst X, r19\nst -X, r18\nadiw r26, 2\nadiw r30, 2",
                "dec r24\nbrne 20b",
                inout("r31r30") history => _,
                inout("r27r26") reading => _,
                in("r25") older,
                out("r16") _, out("r17") _, out("r18") _, out("r19") _, out("r20") _,
                out("r21") _, out("r22") _, out("r23") _, out("r24") _,
                options(nostack),
            );
        }
    }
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
