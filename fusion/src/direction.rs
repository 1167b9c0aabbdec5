//! Movement-direction detection with the delay/debounce state machine of
//! Listing 3.4, on all three axes.
//!
//! The listing picks the axis with the largest change and its sign, and only
//! changes the reported direction after the new one has persisted for a delay
//! (3 readings ≈ 0.3 s), or after one reading (0.1 s) of motion when coming
//! from rest. It feeds that machine with the change of acceleration, whose sign
//! is the sign of the jerk: it reverses halfway through every move, so the
//! listing reports the braking half of a move as the opposite direction. Here
//! the same machine is fed with the velocity, whose sign is the direction of
//! travel for the whole move; the delays are kept, in seconds so that they do
//! not depend on the sample rate.

use crate::scalar::Scalar;
use crate::vector::Vec3;

/// A direction of travel along one axis of the frame the velocity is given
/// in (the pipeline's: world axes), or rest.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Direction {
    /// Not moving (the listing's direction = 0).
    #[default]
    Rest,
    /// Towards +x.
    PositiveX,
    /// Towards −x.
    NegativeX,
    /// Towards +y.
    PositiveY,
    /// Towards −y.
    NegativeY,
    /// Towards +z.
    PositiveZ,
    /// Towards −z.
    NegativeZ,
}

impl Direction {
    /// Short label for text output: `rest`, `+x`, `-x`, `+y`, `-y`, `+z`, `-z`.
    pub fn label(self) -> &'static str {
        match self {
            Self::Rest => "rest",
            Self::PositiveX => "+x",
            Self::NegativeX => "-x",
            Self::PositiveY => "+y",
            Self::NegativeY => "-y",
            Self::PositiveZ => "+z",
            Self::NegativeZ => "-z",
        }
    }

    /// Parses a [`label`](Self::label).
    pub fn from_label(label: &str) -> Option<Self> {
        [
            Self::Rest,
            Self::PositiveX,
            Self::NegativeX,
            Self::PositiveY,
            Self::NegativeY,
            Self::PositiveZ,
            Self::NegativeZ,
        ]
        .into_iter()
        .find(|d| d.label() == label)
    }

    /// The dominant axis of `v` with its sign (ties go to x, then y).
    fn dominant<S: Scalar>(v: Vec3<S>) -> Self {
        let (ax, ay, az) = (v.x.abs(), v.y.abs(), v.z.abs());
        let signed = |c: S, positive, negative| if c >= S::ZERO { positive } else { negative };
        if ax >= ay && ax >= az {
            signed(v.x, Self::PositiveX, Self::NegativeX)
        } else if ay >= az {
            signed(v.y, Self::PositiveY, Self::NegativeY)
        } else {
            signed(v.z, Self::PositiveZ, Self::NegativeZ)
        }
    }
}

/// Tuning of [`DirectionDetector`], in `f32` seconds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DirectionSettings {
    /// How long a different direction must persist before it replaces the
    /// current one (the listing's `delay >= 3` readings), s. Default 0.3.
    pub change_delay_s: f32,
    /// How long motion must last after rest before a direction is named (the
    /// listing's `motion >= 1` reading), s. Default 0.1.
    pub motion_delay_s: f32,
}

impl Default for DirectionSettings {
    fn default() -> Self {
        Self {
            change_delay_s: 0.3,
            motion_delay_s: 0.1,
        }
    }
}

/// The Listing 3.4 state machine.
#[derive(Clone, Copy, Debug)]
pub struct DirectionDetector<S> {
    change_delay_s: S,
    motion_delay_s: S,
    direction: Direction,
    /// The listing's `delay`, in seconds.
    changing_s: S,
    /// The listing's `motion`, in seconds.
    moving_s: S,
}

impl<S: Scalar> DirectionDetector<S> {
    /// A detector at rest.
    #[inline(never)]
    pub fn new(settings: &DirectionSettings) -> Self {
        Self {
            change_delay_s: S::from_f32(settings.change_delay_s).max(S::ZERO),
            motion_delay_s: S::from_f32(settings.motion_delay_s).max(S::ZERO),
            direction: Direction::Rest,
            changing_s: S::ZERO,
            moving_s: S::ZERO,
        }
    }

    /// The direction currently reported.
    pub fn direction(&self) -> Direction {
        self.direction
    }

    /// One step with the current velocity and whether the device is at rest
    /// (see [`crate::translation::Translation::is_at_rest`]).
    #[inline(never)]
    pub fn update(&mut self, velocity_mps: Vec3<S>, at_rest: bool, dt_s: S::Fine) -> Direction {
        let dt_s = S::from_fine(dt_s);
        if at_rest || velocity_mps == Vec3::ZERO {
            self.direction = Direction::Rest;
            self.changing_s = S::ZERO;
            self.moving_s = S::ZERO;
            return self.direction;
        }
        let supposed = Direction::dominant(velocity_mps);
        if self.direction == Direction::Rest {
            self.moving_s += dt_s;
            if self.moving_s >= self.motion_delay_s {
                self.direction = supposed;
                self.moving_s = S::ZERO;
            }
        } else if supposed != self.direction {
            self.changing_s += dt_s;
            if self.changing_s >= self.change_delay_s {
                self.direction = supposed;
                self.changing_s = S::ZERO;
            }
        } else {
            self.changing_s = S::ZERO;
        }
        self.direction
    }

    /// Back to rest.
    pub fn reset(&mut self) {
        self.direction = Direction::Rest;
        self.changing_s = S::ZERO;
        self.moving_s = S::ZERO;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(detector: &mut DirectionDetector<f32>, v: Vec3<f32>, steps: usize) -> Direction {
        (0..steps).fold(Direction::Rest, |_, _| detector.update(v, false, 0.0625))
    }

    #[test]
    fn motion_from_rest_is_named_after_the_motion_delay() {
        let mut d = DirectionDetector::new(&DirectionSettings::default());
        assert_eq!(run(&mut d, Vec3::new(0.0, -0.2, 0.1), 1), Direction::Rest);
        assert_eq!(
            run(&mut d, Vec3::new(0.0, -0.2, 0.1), 1),
            Direction::NegativeY
        );
    }

    #[test]
    fn a_brief_reversal_is_ignored_and_a_lasting_one_is_followed() {
        let mut d = DirectionDetector::new(&DirectionSettings::default());
        run(&mut d, Vec3::new(0.3, 0.0, 0.0), 3);
        assert_eq!(
            run(&mut d, Vec3::new(0.0, 0.0, -0.5), 4),
            Direction::PositiveX
        ); // 0.25 s
        assert_eq!(
            run(&mut d, Vec3::new(0.3, 0.0, 0.0), 1),
            Direction::PositiveX
        );
        assert_eq!(
            run(&mut d, Vec3::new(0.0, 0.0, -0.5), 6),
            Direction::NegativeZ
        ); // 0.31 s after 5 steps
        assert_eq!(
            d.update(Vec3::new(0.0, 0.0, -0.5), true, 0.0625),
            Direction::Rest
        );
    }

    #[test]
    fn labels_round_trip() {
        for label in ["rest", "+x", "-x", "+y", "-y", "+z", "-z"] {
            assert_eq!(Direction::from_label(label).unwrap().label(), label);
        }
    }
}
