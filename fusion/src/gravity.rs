//! Separating gravity from motion in the accelerometer signal: the low-pass
//! gravity estimate of equation 2.18 and the high-pass remainder, the linear
//! acceleration (thesis 2.3.3, 2.3.4, 3.2.2).

use crate::scalar::Scalar;
use crate::vector::Vec3;

/// gravity_t = α·gravity_{t−1} + (1 − α)·acceleration (2.18), α = a / (a + Δt),
/// with `a` the filter's time constant; linear acceleration is the raw reading
/// minus that gravity.
///
/// Until the filter has seen about `a / Δt` readings it averages them all
/// (α = n / (n + 1) for the n-th reading, whenever that is smaller): starting
/// from one noisy reading would leave a lasting offset in the linear
/// acceleration, which integrates into a velocity that never decays.
///
/// The filter is computed in its equivalent high-pass form,
/// linear_t = α·(linear_{t−1} + acceleration_t − acceleration_{t−1}), with
/// gravity = acceleration − linear. Written as 2.18, the state is near 1 g and
/// an update of (1 − α)·(a − g) smaller than half its rounding step is lost:
/// in `f32` that dead band leaves a gravity error of ~1e-5 g, which integrates
/// into centimetres of displacement a minute. The high-pass form only ever
/// handles small differences.
#[derive(Clone, Copy, Debug)]
pub struct GravityLowPass<S> {
    time_constant_s: S,
    /// The previous reading and the linear acceleration after it.
    state: Option<(Vec3<S>, Vec3<S>)>,
    readings: u16,
}

impl<S: Scalar> GravityLowPass<S> {
    /// A filter with time constant `time_constant_s` (seconds, at least 1 ms).
    /// The first reading initialises the gravity estimate.
    #[inline(never)]
    pub fn new(time_constant_s: f32) -> Self {
        Self {
            time_constant_s: S::from_f32(time_constant_s).max(S::constant(0.001)),
            state: None,
            readings: 0,
        }
    }

    /// The current gravity estimate, g (zero before the first reading).
    pub fn gravity_g(&self) -> Vec3<S> {
        self.state
            .map_or(Vec3::ZERO, |(accel, linear)| accel - linear)
    }

    /// Feeds one reading; returns the linear acceleration, reading − gravity, g.
    /// With `hold`, the gravity estimate is kept as it is (α = 1): while the
    /// device is known to be moving, the low-pass would otherwise absorb part
    /// of the motion.
    #[inline(never)]
    pub fn update(&mut self, accel_g: Vec3<S>, dt_s: S::Fine, hold: bool) -> Vec3<S> {
        let linear = match self.state {
            None => Vec3::ZERO,
            Some((previous_accel, previous_linear)) => {
                let warm_up = S::ONE - S::ONE.div_int(i32::from(self.readings) + 1);
                let alpha = if hold {
                    S::ONE
                } else {
                    let dt = S::from_fine(dt_s);
                    (self.time_constant_s / (self.time_constant_s + dt)).min(warm_up)
                };
                (previous_linear + (accel_g - previous_accel)).scale(alpha)
            }
        };
        self.state = Some((accel_g, linear));
        self.readings = self.readings.saturating_add(1);
        linear
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_step_matches_equation_2_18() {
        // a = 0.09, Δt = 0.01 → α = 0.9, once past the warm-up.
        let mut lp = GravityLowPass::new(0.09);
        for _ in 0..20 {
            assert_eq!(
                lp.update(Vec3::new(0.0f32, 0.0, 1.0), 0.01, false),
                Vec3::ZERO
            );
        }
        let linear = lp.update(Vec3::new(1.0, 0.0, 1.0), 0.01, false);
        assert!((lp.gravity_g().x - 0.1).abs() < 1e-6);
        assert!((linear.x - 0.9).abs() < 1e-6 && linear.z.abs() < 1e-6);
    }

    #[test]
    fn the_warm_up_averages_the_first_readings() {
        let mut lp = GravityLowPass::new(10.0);
        lp.update(Vec3::new(0.0f32, 0.0, 1.2), 0.01, false);
        lp.update(Vec3::new(0.0, 0.0, 0.8), 0.01, false);
        lp.update(Vec3::new(0.0, 0.0, 1.0), 0.01, false);
        assert!((lp.gravity_g().z - 1.0).abs() < 1e-6);
    }

    #[test]
    fn holding_keeps_the_estimate() {
        let mut lp = GravityLowPass::new(0.1);
        lp.update(Vec3::new(0.0f32, 0.0, 1.0), 0.01, false);
        for _ in 0..100 {
            let linear = lp.update(Vec3::new(0.2, 0.0, 1.0), 0.01, true);
            assert!((linear.x - 0.2).abs() < 1e-6);
        }
        assert_eq!(lp.gravity_g(), Vec3::new(0.0, 0.0, 1.0));
    }

    #[test]
    fn a_constant_reading_is_all_gravity() {
        let mut lp = GravityLowPass::new(0.5);
        lp.update(Vec3::new(0.0f32, 0.0, 1.0), 0.01, false);
        let mut linear = Vec3::ZERO;
        for _ in 0..2000 {
            linear = lp.update(Vec3::new(0.0, 0.5, 0.866), 0.01, false);
        }
        assert!(linear.norm() < 1e-4);
    }
}
