//! Average smoothing (thesis 3.1, mode 4): each channel is the mean of the
//! current and the previous reading; the gyroscope's keeps its half LSB (in
//! 2⁻⁸ LSB), the accelerometer's is rounded down.

/// The previous reading of six channels (gyroscope xyz, accelerometer xyz).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Average2 {
    previous: [i16; 6],
    started: bool,
}

impl Average2 {
    /// Records `reading` and replaces it by the mean of it and the previous
    /// one (the reading itself at the start), the gyroscope's in
    /// `gyro_q8` (2⁻⁸ LSB).
    #[inline(never)]
    pub fn smooth(&mut self, reading: &mut [i16; 6], gyro_q8: &mut [i32; 3]) {
        for i in 0..6 {
            let current = reading[i];
            let previous = if self.started {
                self.previous[i]
            } else {
                current
            };
            let sum = i32::from(previous) + i32::from(current);
            self.previous[i] = current;
            reading[i] = (sum >> 1) as i16;
            if i < 3 {
                gyro_q8[i] = sum << 7;
            }
        }
        self.started = true;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn means_the_current_and_the_previous_reading() {
        let mut average = Average2::default();
        let mut smooth = |v: i16| {
            let (mut reading, mut gyro) = ([v; 6], [0; 3]);
            average.smooth(&mut reading, &mut gyro);
            (reading, gyro)
        };
        assert_eq!(smooth(3), ([3; 6], [3 << 8; 3]));
        assert_eq!(smooth(4), ([3; 6], [7 << 7; 3]));
        assert_eq!(
            smooth(i16::MAX),
            ([16385; 6], [(i32::from(i16::MAX) + 4) << 7; 3])
        );
    }
}
