//! Noise reduction, the thesis's "optimization" (3.1 mode 3, Listing 3.3):
//! a calibrated gyroscope reading whose magnitude is not above ε is noise,
//! and is taken as zero. In whole LSB, the same decision in both
//! arithmetics.

use crate::fixed::product::{mul, saturate_i16};

/// `rate_q8` (2⁻⁸ LSB) set to zero if its magnitude in whole LSB is not
/// above the threshold whose square is `threshold_squared` (LSB²).
#[cfg_attr(target_arch = "avr", inline(never))]
pub fn gate(rate_q8: &mut [i32; 3], threshold_squared: u32) {
    let square = |c: i32| {
        let lsb = saturate_i16((c + 128) >> 8);
        mul(lsb, lsb) as u32
    };
    let squared = square(rate_q8[0])
        .saturating_add(square(rate_q8[1]))
        .saturating_add(square(rate_q8[2]));
    if squared <= threshold_squared {
        *rate_q8 = [0; 3];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn readings_at_or_below_the_threshold_are_noise() {
        let gated = |v: [i32; 3], threshold_squared| {
            let mut q8 = v.map(|c| c << 8);
            gate(&mut q8, threshold_squared);
            q8
        };
        assert_eq!(gated([3, 4, 0], 25), [0; 3]); // exactly 5 LSB
        assert_eq!(gated([3, 4, 1], 25), [3 << 8, 4 << 8, 1 << 8]);
        assert_eq!(gated([0; 3], 0), [0; 3]);
    }
}
