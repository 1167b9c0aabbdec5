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
//! travel for the whole move; the delays are kept, in µs so that they do
//! not depend on the sample rate.

use crate::config::DirectionSettings;

/// A direction of travel along one world axis, or rest.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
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
    /// Every direction, in protocol-code order.
    pub const ALL: [Direction; 7] = [
        Self::Rest,
        Self::PositiveX,
        Self::NegativeX,
        Self::PositiveY,
        Self::NegativeY,
        Self::PositiveZ,
        Self::NegativeZ,
    ];

    /// Short label for text output: `rest`, `+x`, `-x`, `+y`, `-y`, `+z`, `-z`.
    pub const fn label(self) -> &'static str {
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
        Self::ALL.into_iter().find(|d| d.label() == label)
    }

    /// Its code in the binary protocol: its position in [`ALL`](Self::ALL).
    pub const fn code(self) -> u8 {
        self as u8
    }

    /// The direction with protocol code `code`.
    pub fn from_code(code: u8) -> Option<Self> {
        Self::ALL.get(usize::from(code)).copied()
    }

    /// The axis with the largest of the magnitudes `abs` and its sign
    /// (`negative`); ties go to x, then y.
    pub fn dominant<T: PartialOrd>(abs: [T; 3], negative: [bool; 3]) -> Self {
        let [ax, ay, az] = abs;
        let signed = |negative: bool, positive_direction, negative_direction| {
            if negative {
                negative_direction
            } else {
                positive_direction
            }
        };
        if ax >= ay && ax >= az {
            signed(negative[0], Self::PositiveX, Self::NegativeX)
        } else if ay >= az {
            signed(negative[1], Self::PositiveY, Self::NegativeY)
        } else {
            signed(negative[2], Self::PositiveZ, Self::NegativeZ)
        }
    }
}

/// The Listing 3.4 state machine.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DirectionDetector {
    direction: Direction,
    /// The listing's `delay`, µs.
    changing_us: u32,
    /// The listing's `motion`, µs.
    moving_us: u32,
}

impl DirectionDetector {
    /// The direction currently reported.
    pub fn direction(&self) -> Direction {
        self.direction
    }

    /// One step with the direction the velocity points in (`None` at rest:
    /// the device is at rest or the velocity is zero) and the time step.
    pub fn update(
        &mut self,
        settings: &DirectionSettings,
        supposed: Option<Direction>,
        dt_us: u16,
    ) -> Direction {
        let dt_us = u32::from(dt_us);
        let Some(supposed) = supposed else {
            *self = Self::default();
            return self.direction;
        };
        if self.direction == Direction::Rest {
            self.moving_us = self.moving_us.saturating_add(dt_us);
            if self.moving_us >= u32::from(settings.motion_delay_ms) * 1000 {
                self.direction = supposed;
                self.moving_us = 0;
            }
        } else if supposed != self.direction {
            self.changing_us = self.changing_us.saturating_add(dt_us);
            if self.changing_us >= u32::from(settings.change_delay_ms) * 1000 {
                self.direction = supposed;
                self.changing_us = 0;
            }
        } else {
            self.changing_us = 0;
        }
        self.direction
    }

    /// Back to rest.
    pub fn reset(&mut self) {
        *self = Self::default();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(detector: &mut DirectionDetector, v: [f32; 3], steps: usize) -> Direction {
        let supposed = Direction::dominant(v.map(f32::abs), v.map(|c| c < 0.0));
        (0..steps).fold(Direction::Rest, |_, _| {
            detector.update(&DirectionSettings::default(), Some(supposed), 62_500)
        })
    }

    #[test]
    fn motion_from_rest_is_named_after_the_motion_delay() {
        let mut d = DirectionDetector::default();
        assert_eq!(run(&mut d, [0.0, -0.2, 0.1], 1), Direction::Rest);
        assert_eq!(run(&mut d, [0.0, -0.2, 0.1], 1), Direction::NegativeY);
    }

    #[test]
    fn a_brief_reversal_is_ignored_and_a_lasting_one_is_followed() {
        let mut d = DirectionDetector::default();
        run(&mut d, [0.3, 0.0, 0.0], 3);
        assert_eq!(run(&mut d, [0.0, 0.0, -0.5], 4), Direction::PositiveX); // 0.25 s
        assert_eq!(run(&mut d, [0.3, 0.0, 0.0], 1), Direction::PositiveX);
        assert_eq!(run(&mut d, [0.0, 0.0, -0.5], 6), Direction::NegativeZ); // 0.31 s after 5 steps
        assert_eq!(
            d.update(&DirectionSettings::default(), None, 62_500),
            Direction::Rest
        );
    }

    #[test]
    fn labels_and_codes_round_trip() {
        for direction in Direction::ALL {
            assert_eq!(Direction::from_label(direction.label()), Some(direction));
            assert_eq!(Direction::from_code(direction.code()), Some(direction));
        }
        assert_eq!(Direction::from_code(7), None);
    }
}
