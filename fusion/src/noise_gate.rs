//! Noise reduction, the thesis's "optimization" mode (3.1 mode 3, Listing 3.3):
//! an update whose magnitude ε = √(x² + y² + z²) is not above a threshold is
//! treated as noise, not motion.

use crate::scalar::Scalar;
use crate::vector::Vec3;

/// A threshold on the magnitude of a three-axis reading.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NoiseGate<S> {
    threshold_squared: S,
}

impl<S: Scalar> NoiseGate<S> {
    /// A gate that passes readings whose magnitude exceeds `threshold` (in the
    /// unit of the readings it will see). A negative threshold acts as zero.
    pub fn new(threshold: S) -> Self {
        let threshold = threshold.max(S::ZERO);
        Self {
            threshold_squared: threshold * threshold,
        }
    }

    /// Whether `reading` is real motion: √(x² + y² + z²) > threshold. Compared
    /// squared, as Listing 3.3 does, so no square root is taken.
    pub fn passes(&self, reading: Vec3<S>) -> bool {
        reading.norm_squared() > self.threshold_squared
    }

    /// `reading` when it passes, zero when it is noise.
    #[inline(never)]
    pub fn apply(&self, reading: Vec3<S>) -> Vec3<S> {
        if self.passes(reading) {
            reading
        } else {
            Vec3::ZERO
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn readings_at_or_below_the_threshold_are_noise() {
        let gate = NoiseGate::new(0.5f32);
        assert_eq!(gate.apply(Vec3::new(0.3, 0.4, 0.0)), Vec3::ZERO); // exactly 0.5
        assert!(gate.passes(Vec3::new(0.3, 0.4, 0.01)));
        assert!(!NoiseGate::new(-1.0f32).passes(Vec3::ZERO));
    }
}
