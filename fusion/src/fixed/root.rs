//! Square roots and inverse square roots in 16 bits, without a division:
//! a table gives 1/√x to 3 %, two Newton steps take it to the format's
//! resolution (about 3·10⁻⁵). The accelerometer's direction, the
//! innovation limit, the tilt quaternion and the Euler angles all need
//! about that much and no more.

use super::product::{mul_su, umul};

/// `1/(2√x)` in units of 2⁻¹⁶ at the lower end of each of 24 intervals of
/// width 2⁻⁵ that cover x ∈ [¼, 1), chosen to halve the largest relative
/// error over its interval (3.0 %).
static HALF_INVERSE_ROOT: [u16; 24] = [
    63607, 60161, 57221, 54674, 52439, 50458, 48686, 47089, 45639, 44315, 43100, 41980, 40943,
    39979, 39081, 38240, 37451, 36709, 36010, 35349, 34723, 34129, 33565, 33028,
];

/// The largest relative error of [`inverse_sqrt`] and [`sqrt`] (tested
/// over the whole input range).
pub const INVERSE_SQRT_MAX_ERROR: f64 = 1e-4;

/// `1/√s` as `mantissa · 2^(shift − 31)`, for `s` > 0.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct InverseSqrt {
    /// In [2¹⁵, 2¹⁶).
    pub mantissa: u16,
    /// In [0, 15].
    pub shift: u8,
}

/// `s · 4^shift` in [2³⁰, 2³²) as its top 16 bits (rounded), and `shift`.
/// Zero for zero.
fn normalized(s: u32) -> (u16, u8) {
    if s == 0 {
        return (0, 0);
    }
    let (mut s, mut shift) = (s, 0u8);
    if s < 1 << 16 {
        s <<= 16;
        shift += 8;
    }
    if s < 1 << 24 {
        s <<= 8;
        shift += 4;
    }
    while s < 1 << 30 {
        s <<= 2;
        shift += 1;
    }
    let top = (s >> 16) + ((s >> 15) & 1);
    (top.min(u32::from(u16::MAX)) as u16, shift)
}

/// `1/(2√x)` in units of 2⁻¹⁶ for `x` (units of 2⁻¹⁶) in [2¹⁴, 2¹⁶):
/// the table, then two Newton steps r ← r + r·(½ − 2xr²).
fn half_inverse_root(x: u16) -> u16 {
    let mut r = HALF_INVERSE_ROOT[usize::from(x >> 11) - 8];
    for _ in 0..2 {
        let r_squared = (umul(r, r) >> 16) as u16;
        // ½ − 2xr² in units of 2⁻³¹: 2xr² is x·r² in units of 2⁻³².
        let error = (1i32 << 30).wrapping_sub(umul(x, r_squared) as i32);
        let correction = mul_su((error >> 16) as i16, r) >> 15;
        r = (i32::from(r) + correction).clamp(0, i32::from(u16::MAX)) as u16;
    }
    r
}

/// `1/√s` for `s` > 0; for zero, the largest value.
#[inline(never)]
pub fn inverse_sqrt(s: u32) -> InverseSqrt {
    if s == 0 {
        return InverseSqrt {
            mantissa: u16::MAX,
            shift: 15,
        };
    }
    let (x, shift) = normalized(s);
    InverseSqrt {
        mantissa: half_inverse_root(x).max(1 << 15),
        shift,
    }
}

/// `√s`, within one unit and [`INVERSE_SQRT_MAX_ERROR`].
#[inline(never)]
pub fn sqrt(s: u32) -> u16 {
    if s == 0 {
        return 0;
    }
    let (x, shift) = normalized(s);
    // √x = 2x · 1/(2√x), in units of 2⁻¹⁶; √s = √x · 2^(16 − shift).
    let root_x = (umul(x, half_inverse_root(x)) >> 15).min(u32::from(u16::MAX));
    let root = (root_x + ((1u32 << shift) >> 1)) >> shift;
    root.min(u32::from(u16::MAX)) as u16
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inverse_value(r: InverseSqrt) -> f64 {
        f64::from(r.mantissa) * 2f64.powi(i32::from(r.shift) - 31)
    }

    #[test]
    fn inverse_square_roots_are_within_the_format_everywhere() {
        let mut s = 1u64;
        let mut worst = 0.0f64;
        while s < u64::from(u32::MAX) {
            for v in [s, s + s / 3, s * 2 - 1] {
                let v = v.min(u64::from(u32::MAX)) as u32;
                let exact = 1.0 / f64::from(v).sqrt();
                worst = worst.max((inverse_value(inverse_sqrt(v)) / exact - 1.0).abs());
            }
            s = s * 9 / 8 + 1;
        }
        assert!(worst < INVERSE_SQRT_MAX_ERROR, "{worst}");
    }

    #[test]
    fn square_roots_are_within_one_unit() {
        for v in (0..=u32::MAX)
            .step_by(104_729)
            .chain([0, 1, 2, 3, 4, 255, 256, 65535, u32::MAX])
        {
            let exact = f64::from(v).sqrt();
            let bound = 1.0 + exact * INVERSE_SQRT_MAX_ERROR;
            assert!(
                (f64::from(sqrt(v)) - exact).abs() <= bound,
                "{v}: {}",
                sqrt(v)
            );
        }
    }
}
