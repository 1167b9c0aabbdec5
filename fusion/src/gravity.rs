//! Separating gravity from motion in the accelerometer signal: the low-pass
//! gravity estimate of equation 2.18 and the high-pass remainder, the linear
//! acceleration (thesis 2.3.3, 2.3.4, 3.2.2).

use crate::scalar::Scalar;
use crate::vector::Vec3;

/// gravity_t = α·gravity_{t−1} + (1 − α)·acceleration (2.18), α = a / (a + Δt),
/// with `a` the filter's time constant; linear acceleration is the raw reading
/// minus that gravity.
#[derive(Clone, Copy, Debug)]
pub struct GravityLowPass<S> {
    time_constant_s: S,
    gravity_g: Option<Vec3<S>>,
}

impl<S: Scalar> GravityLowPass<S> {
    /// A filter with time constant `time_constant_s` (seconds, at least 1 ms).
    /// The first reading initialises the gravity estimate.
    pub fn new(time_constant_s: f32) -> Self {
        Self {
            time_constant_s: S::from_f32(time_constant_s).max(S::from_f32(0.001)),
            gravity_g: None,
        }
    }

    /// The current gravity estimate, g (zero before the first reading).
    pub fn gravity_g(&self) -> Vec3<S> {
        self.gravity_g.unwrap_or(Vec3::ZERO)
    }

    /// Feeds one reading; returns the linear acceleration, reading − gravity, g.
    pub fn update(&mut self, accel_g: Vec3<S>, dt_s: S) -> Vec3<S> {
        let gravity = match self.gravity_g {
            None => accel_g,
            Some(previous) => {
                let alpha = self.time_constant_s / (self.time_constant_s + dt_s);
                previous.scale(alpha) + accel_g.scale(S::ONE - alpha)
            }
        };
        self.gravity_g = Some(gravity);
        accel_g - gravity
    }

    /// Forgets the gravity estimate; the next reading initialises it again.
    pub fn reset(&mut self) {
        self.gravity_g = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_step_matches_equation_2_18() {
        // a = 0.09, Δt = 0.01 → α = 0.9.
        let mut lp = GravityLowPass::new(0.09);
        assert_eq!(lp.update(Vec3::new(0.0f32, 0.0, 1.0), 0.01), Vec3::ZERO);
        let linear = lp.update(Vec3::new(1.0, 0.0, 1.0), 0.01);
        assert!((lp.gravity_g().x - 0.1).abs() < 1e-6);
        assert!((linear.x - 0.9).abs() < 1e-6 && linear.z.abs() < 1e-6);
    }

    #[test]
    fn a_constant_reading_is_all_gravity() {
        let mut lp = GravityLowPass::new(0.5);
        lp.update(Vec3::new(0.0f32, 0.0, 1.0), 0.01);
        let mut linear = Vec3::ZERO;
        for _ in 0..2000 {
            linear = lp.update(Vec3::new(0.0, 0.5, 0.866), 0.01);
        }
        assert!(linear.norm() < 1e-4);
    }
}
