//! Orientation from the accelerometer alone (thesis 2.2.1, equations 2.1–2.3).
//!
//! At rest the accelerometer reads the up direction in body axes, which fixes
//! two of the three angles. Equations 2.1 and 2.2 use `atan`, which folds every
//! angle into ±90°; here they are computed with `atan2` so that roll covers the
//! full circle (the device upside down has roll 180°, not 0°).
//!
//! The signs follow the right-hand rule used across this crate (see
//! [`crate::quaternion`]): with z up, a positive pitch (about +y) turns the
//! nose (body +x) down, and the accelerometer then reads a negative x. The
//! thesis's equation 2.1 gives the opposite sign (nose up positive).
//!
//! Equation 2.3, `atan(az / √(ax² + ay²))`, is not a yaw: it is the elevation of
//! the body z axis above the horizon (90° when flat, whatever the heading).
//! Heading is not observable from gravity, so no function here claims to give
//! yaw from the accelerometer.

use crate::quaternion::Quaternion;
use crate::scalar::{degrees_from_fine_radians, rad_to_deg, Scalar};
use crate::vector::Vec3;

/// Roll and pitch from the accelerometer, degrees.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Tilt<S> {
    /// Rotation about body x (equation 2.2 with atan2): atan2(ay, az), (-180, 180].
    pub roll_deg: S,
    /// Rotation about body y (equation 2.1, right-hand sign: positive is nose
    /// down): atan2(−ax, √(ay² + az²)), [-90, 90].
    pub pitch_deg: S,
}

/// Roll and pitch of the specific force `accel_g` (any unit works: only its
/// direction matters). A zero reading gives zero angles.
pub fn accelerometer_tilt<S: Scalar>(accel_g: Vec3<S>) -> Tilt<S> {
    let to_deg = rad_to_deg::<S>();
    let yz = (accel_g.y * accel_g.y + accel_g.z * accel_g.z).sqrt();
    Tilt {
        roll_deg: accel_g.y.atan2(accel_g.z) * to_deg,
        pitch_deg: (-accel_g.x).atan2(yz) * to_deg,
    }
}

/// Equation 2.3 as the thesis writes it: the angle of the body z axis above the
/// horizontal plane, degrees, [-90, 90]. It is 90° lying flat at any heading, so
/// it is an inclination, not a yaw.
pub fn z_axis_elevation_deg<S: Scalar>(accel_g: Vec3<S>) -> S {
    let xy = (accel_g.x * accel_g.x + accel_g.y * accel_g.y).sqrt();
    accel_g.z.atan2(xy) * rad_to_deg::<S>()
}

/// The accelerometer's correction to an orientation estimate, as a rotation
/// vector in body axes, degrees: the rotation about each body axis that turns
/// the predicted up direction onto the measured one. Its x and y components
/// are, for a level device and small errors, the accelerometer tilt (2.1, 2.2)
/// minus the predicted roll and pitch, the innovation of equation 2.8 on each
/// axis. The component along the up axis is always zero: heading is not
/// observed. `None` for a zero reading.
pub fn tilt_error_deg<S: Scalar>(predicted: Quaternion<S>, accel_g: Vec3<S>) -> Option<Vec3<S>> {
    tilt_error_from_up_deg(predicted.up_in_body(), accel_g)
}

/// [`tilt_error_deg`] from the predicted up direction in body axes
/// ([`Quaternion::up_in_body`]), for a caller that needs it too.
pub fn tilt_error_from_up_deg<S: Scalar>(up: Vec3<S::Fine>, accel_g: Vec3<S>) -> Option<Vec3<S>> {
    let measured = accel_g.normalized()?.convert(S::to_fine);
    let axis = measured.cross(up);
    let sin_angle = axis.norm();
    if sin_angle <= S::Fine::ZERO {
        return Some(Vec3::ZERO);
    }
    let angle_deg: S = degrees_from_fine_radians(sin_angle.atan2(measured.dot(up)));
    Some(axis.convert(|c| angle_deg.mul_fine(c / sin_angle)))
}

/// The accelerometer as a gravity reference for an estimator, with a
/// protection against linear acceleration that the thesis's filters lack.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GravityReference<S> {
    /// Largest tilt error passed on, degrees (0: no limit). A gravity
    /// reference is only ever a little off from a gyro-propagated estimate;
    /// a large disagreement means the accelerometer is measuring motion, and
    /// limiting it bounds how fast motion can drag the estimate while still
    /// letting a real error be corrected, at a bounded rate.
    pub innovation_limit_deg: S,
}

/// What the accelerometer says about a predicted orientation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Innovation<S> {
    /// The tilt error ([`tilt_error_deg`]), its norm limited to the
    /// reference's `innovation_limit_deg`, degrees.
    pub error_deg: Vec3<S>,
    /// The tilt error before the limit, degrees.
    pub raw_error_deg: Vec3<S>,
}

impl<S: Scalar> GravityReference<S> {
    /// What `accel_g` says about `predicted`; `None` for a zero reading.
    pub fn innovation(&self, predicted: Quaternion<S>, accel_g: Vec3<S>) -> Option<Innovation<S>> {
        let raw_error_deg = tilt_error_deg(predicted, accel_g)?;
        let limit = self.innovation_limit_deg;
        let norm = raw_error_deg.norm();
        let limited = limit > S::ZERO && norm > limit;
        let error_deg = if limited {
            raw_error_deg.scale(limit / norm)
        } else {
            raw_error_deg
        };
        Some(Innovation {
            error_deg,
            raw_error_deg,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f32, b: f32) -> bool {
        (a - b).abs() < 1e-3
    }

    #[test]
    fn flat_and_upside_down() {
        let flat = accelerometer_tilt(Vec3::new(0.0f32, 0.0, 1.0));
        assert_eq!(
            flat,
            Tilt {
                roll_deg: 0.0,
                pitch_deg: 0.0
            }
        );
        let inverted = accelerometer_tilt(Vec3::new(0.0f32, 0.0, -1.0));
        assert!(close(inverted.roll_deg, 180.0));
    }

    #[test]
    fn hand_computed_angles() {
        // Rolled 30° about x: up in body = (0, sin 30°, cos 30°).
        let t = accelerometer_tilt(Vec3::new(0.0f32, 0.5, 0.866_025_4));
        assert!(close(t.roll_deg, 30.0) && close(t.pitch_deg, 0.0));
        // Pitched +45° about y (nose down): up in body = (−sin 45°, 0, cos 45°).
        let half = core::f32::consts::FRAC_1_SQRT_2;
        let t = accelerometer_tilt(Vec3::new(-half, 0.0, half));
        assert!(close(t.pitch_deg, 45.0) && close(t.roll_deg, 0.0));
        // Rolled 120°: beyond atan's ±90°.
        let t = accelerometer_tilt(Vec3::new(0.0f32, 0.866_025_4, -0.5));
        assert!(close(t.roll_deg, 120.0));
        assert_eq!(accelerometer_tilt(Vec3::<f32>::ZERO), Tilt::default());
    }

    #[test]
    fn tilt_error_is_measured_minus_predicted_per_axis() {
        // Predicted level; measured rolled +10° about x.
        let roll = 10.0f32.to_radians();
        let accel = Vec3::new(0.0, roll.sin(), roll.cos());
        let e = tilt_error_deg(Quaternion::IDENTITY, accel).unwrap();
        assert!(
            close(e.x, 10.0) && close(e.y, 0.0) && close(e.z, 0.0),
            "{e:?}"
        );
        // Pitched +20° (nose down): the accelerometer reads −x.
        let pitch = 20.0f32.to_radians();
        let accel = Vec3::new(-pitch.sin(), 0.0, pitch.cos());
        let e = tilt_error_deg(Quaternion::IDENTITY, accel).unwrap();
        assert!(close(e.y, 20.0) && close(e.x, 0.0), "{e:?}");
        // Applying the error to the prediction reproduces the measurement.
        let corrected = Quaternion::<f32>::IDENTITY.rotated_in_body(e.scale(pitch / 20.0));
        let up = corrected.up_in_body();
        assert!((up - accel).norm() < 1e-5);
        assert!(tilt_error_deg(Quaternion::<f32>::IDENTITY, Vec3::ZERO).is_none());
    }

    #[test]
    fn large_disagreements_are_limited() {
        let reference = GravityReference {
            innovation_limit_deg: 2.0f32,
        };
        let roll = 30.0f32.to_radians();
        let accel = Vec3::new(0.0, roll.sin(), roll.cos());
        let innovation = reference.innovation(Quaternion::IDENTITY, accel).unwrap();
        assert!(close(innovation.error_deg.x, 2.0));
        assert!(close(innovation.raw_error_deg.x, 30.0));
        let unlimited = GravityReference {
            innovation_limit_deg: 0.0,
        };
        let innovation = unlimited.innovation(Quaternion::IDENTITY, accel).unwrap();
        assert!(close(innovation.error_deg.x, 30.0));
    }

    #[test]
    fn tilt_and_the_tilt_quaternion_agree() {
        for accel in [
            Vec3::new(0.3f32, -0.5, 0.8),
            Vec3::new(-0.9, 0.1, -0.4),
            Vec3::new(0.0, 0.7, -0.7),
        ] {
            let t = accelerometer_tilt(accel);
            let e = Quaternion::from_accelerometer(accel).unwrap().to_euler();
            assert!(
                close(t.roll_deg, e.roll_deg) && close(t.pitch_deg, e.pitch_deg),
                "{t:?} {e:?}"
            );
        }
    }

    #[test]
    fn equation_2_3_is_an_elevation_not_a_yaw() {
        assert!(close(
            z_axis_elevation_deg(Vec3::new(0.0f32, 0.0, 1.0)),
            90.0
        ));
        assert!(close(
            z_axis_elevation_deg(Vec3::new(0.0f32, 1.0, 0.0)),
            0.0
        ));
    }
}
