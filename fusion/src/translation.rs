//! Velocity and displacement by integrating linear acceleration (thesis 3.2.2),
//! with the zero-velocity rule of Listing 3.3.

use crate::noise_gate::NoiseGate;
use crate::scalar::Scalar;
use crate::vector::Vec3;

/// Tuning of [`Translation`], in `f32` physical units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TranslationSettings {
    /// ε of Listing 3.3 as a magnitude, m/s²: linear acceleration whose norm is
    /// not above it counts as rest. (The listing compares the squared norm with
    /// EPSILON, so this is √EPSILON.) Default 0.25 m/s², about eight times the
    /// MPU-6050's per-axis noise at 44 Hz bandwidth.
    pub rest_threshold_mps2: f32,
    /// How long the acceleration must stay under the threshold before the
    /// velocity is reset, s. Listing 3.3 resets at once (0 s); a short hold
    /// keeps a move's mid-point, where acceleration crosses zero, from being
    /// taken for rest. Default 0.15 s.
    pub rest_hold_s: f32,
}

impl Default for TranslationSettings {
    fn default() -> Self {
        Self {
            rest_threshold_mps2: 0.25,
            rest_hold_s: 0.15,
        }
    }
}

/// Integrates linear acceleration into velocity and displacement.
#[derive(Clone, Copy, Debug)]
pub struct Translation<S> {
    rest_gate: NoiseGate<S>,
    rest_hold_s: S,
    /// Whether the latest acceleration was under the rest threshold.
    below_threshold: bool,
    /// How long it has been under the threshold, s (saturates at the hold).
    still_s: S,
    velocity_mps: Vec3<S>,
    displacement_m: Vec3<S>,
}

impl<S: Scalar> Translation<S> {
    /// At rest at the origin.
    #[inline(never)]
    pub fn new(settings: &TranslationSettings) -> Self {
        let rest_hold_s = S::from_f32(settings.rest_hold_s).max(S::ZERO);
        Self {
            rest_gate: NoiseGate::new(S::from_f32(settings.rest_threshold_mps2)),
            rest_hold_s,
            below_threshold: true,
            still_s: rest_hold_s,
            velocity_mps: Vec3::ZERO,
            displacement_m: Vec3::ZERO,
        }
    }

    /// One step: v ← v + a·Δt, d ← d + v·Δt. With `zero_velocity_rule` (the
    /// thesis's optimization mode), the velocity is set to zero instead while
    /// the device is at rest (see [`TranslationSettings`]).
    #[inline(never)]
    pub fn update(&mut self, linear_mps2: Vec3<S>, dt_s: S::Fine, zero_velocity_rule: bool) {
        self.below_threshold = !self.rest_gate.passes(linear_mps2);
        if !self.below_threshold {
            self.still_s = S::ZERO;
        } else if self.still_s < self.rest_hold_s {
            self.still_s += S::from_fine(dt_s);
        }
        if zero_velocity_rule && self.is_at_rest() {
            self.velocity_mps = Vec3::ZERO;
        } else {
            self.velocity_mps = self.velocity_mps + linear_mps2.scale_fine(dt_s);
        }
        self.displacement_m = self.displacement_m + self.velocity_mps.scale_fine(dt_s);
    }

    /// Whether the acceleration has stayed under the rest threshold for the
    /// hold time.
    pub fn is_at_rest(&self) -> bool {
        self.below_threshold && self.still_s >= self.rest_hold_s
    }

    /// Velocity, m/s.
    pub fn velocity_mps(&self) -> Vec3<S> {
        self.velocity_mps
    }

    /// Displacement from the start or the last reset, m.
    pub fn displacement_m(&self) -> Vec3<S> {
        self.displacement_m
    }

    /// Back to rest at the origin.
    pub fn reset(&mut self) {
        self.below_threshold = true;
        self.still_s = self.rest_hold_s;
        self.velocity_mps = Vec3::ZERO;
        self.displacement_m = Vec3::ZERO;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn immediate() -> TranslationSettings {
        TranslationSettings {
            rest_threshold_mps2: 0.5,
            rest_hold_s: 0.0,
        }
    }

    #[test]
    fn constant_acceleration_integrates_twice() {
        let mut t = Translation::new(&immediate());
        for _ in 0..100 {
            t.update(Vec3::new(1.0f32, 0.0, 0.0), 0.01, true);
        }
        // Euler integration: v = 1 m/s, d = Σ v_k Δt = 0.01² · (1 + … + 100) = 0.505 m.
        assert!((t.velocity_mps().x - 1.0).abs() < 1e-5);
        assert!((t.displacement_m().x - 0.505).abs() < 1e-4);
    }

    #[test]
    fn listing_3_3_resets_velocity_below_epsilon_and_freezes_displacement() {
        let mut t = Translation::new(&immediate());
        t.update(Vec3::new(2.0f32, 0.0, 0.0), 0.1, true);
        let d = t.displacement_m();
        t.update(Vec3::new(0.3, 0.3, 0.0), 0.1, true); // |a| = 0.42 < 0.5
        assert_eq!(t.velocity_mps(), Vec3::ZERO);
        assert_eq!(t.displacement_m(), d);
        t.update(Vec3::new(0.3, 0.3, 0.0), 0.1, false);
        assert!(t.velocity_mps().x > 0.0);
    }

    #[test]
    fn the_hold_keeps_brief_zero_crossings_from_resetting() {
        let mut t = Translation::new(&TranslationSettings::default());
        t.update(Vec3::new(1.0f32, 0.0, 0.0), 0.05, true);
        t.update(Vec3::ZERO, 0.05, true);
        assert!((t.velocity_mps().x - 0.05).abs() < 1e-6);
        for _ in 0..3 {
            t.update(Vec3::ZERO, 0.05, true);
        }
        assert!(t.is_at_rest());
        assert_eq!(t.velocity_mps(), Vec3::ZERO);
    }
}
