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
    #[cfg_attr(target_arch = "avr", inline(never))]
    #[cfg_attr(not(target_arch = "avr"), inline(always))]
    pub fn smooth(&mut self, reading: &mut [i16; 6], gyro_q8: &mut [i32; 3]) {
        #[cfg(target_arch = "avr")]
        {
            if !self.started {
                self.previous = *reading;
                self.started = true;
            }
            avr::smooth(&mut self.previous, reading, gyro_q8);
        }
        #[cfg(not(target_arch = "avr"))]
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

/// The AVR assembly of [`Average2::smooth`], the same bits as the Rust
/// beside it (see the attitude kernels, `crate::attitude`, for the
/// conventions).
#[cfg(target_arch = "avr")]
#[allow(unsafe_code)]
mod avr {
    use core::arch::asm;

    /// The six channels: each sum of the previous and the current reading
    /// (17 bits, in r21:r19:r18), halved into the reading; the gyroscope's
    /// three also as sum · 2⁷ (the halved sum a byte up, the bit shifted
    /// out below it), all four bytes written.
    #[inline(never)]
    pub(super) extern "C" fn smooth(
        previous: &mut [i16; 6],
        reading: &mut [i16; 6],
        gyro_q8: *mut [i32; 3],
    ) {
        // SAFETY: reads and writes `previous` and `reading`, writes the 12
        // bytes of `gyro_q8`; every register it writes is declared.
        unsafe {
            asm!(
                "ldi r24, 6\n20:",
                "ld r16, Z\nldd r17, Z+1",
                "ld r18, X+\nld r19, X+\nsbiw r26, 2\nst X+, r16\nst X+, r17",
                "mov r20, r17\nlsl r20\nsbc r20, r20\nmov r21, r19\nlsl r21\nsbc r21, r21",
                "add r18, r16\nadc r19, r17\nadc r21, r20",
                "asr r21\nror r19\nror r18\nclr r20\nror r20",
                "st Z+, r18\nst Z+, r19",
                "cpi r24, 4\nbrlo 1f",
                "mov r21, r19\nlsl r21\nsbc r21, r21",
                "movw r16, r30\nmovw r30, r22",
                "st Z+, r20\nst Z+, r18\nst Z+, r19\nst Z+, r21",
                "movw r22, r30\nmovw r30, r16",
                "1:\ndec r24\nbrne 20b",
                inout("r27r26") previous => _,
                inout("r31r30") reading => _,
                inout("r23r22") gyro_q8 => _,
                out("r16") _, out("r17") _, out("r18") _, out("r19") _, out("r20") _,
                out("r21") _, out("r24") _,
                options(nostack),
            );
        }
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
