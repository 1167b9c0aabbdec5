//! Orientation as a unit quaternion (thesis 2.4.1), free of gimbal lock, and its
//! conversion to Euler angles (thesis 2.19–2.21).
//!
//! Conventions, used throughout the crate:
//! - A quaternion is `w + xi + yj + zk`, Hamilton product, scalar first. (The
//!   thesis writes the scalar last, `q = (q0 q1 q2 q3)` with `q3` scalar.)
//! - It rotates body coordinates into world coordinates (body → world). The
//!   world frame is East-North-Up, z up; heading is relative to the start.
//! - Euler angles are the aerospace Z-Y-X sequence: `yaw` about world z, then
//!   `pitch` about the new y, then `roll` about the body x; all in degrees,
//!   positive counter-clockwise (right-hand rule), roll and yaw in (-180, 180],
//!   pitch in [-90, 90]. With z up this makes a positive pitch nose (+x)
//!   down and a positive roll right side (+y) up. Equations 2.19–2.21 are this conversion with the
//!   thesis's own axis names, in which "roll" is the rotation about y and
//!   "pitch" the rotation about x; here roll is about x, as in most IMU tools.

use crate::scalar::{degrees_from_fine_radians, Scalar};
use crate::vector::Vec3;
use core::ops::Mul;

/// A rotation, body → world. The components are in the fine companion
/// format of `S` (see [`crate::scalar`]); for `f32` they are `f32`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quaternion<S: Scalar> {
    /// Scalar part.
    pub w: S::Fine,
    /// i component.
    pub x: S::Fine,
    /// j component.
    pub y: S::Fine,
    /// k component.
    pub z: S::Fine,
}

/// Roll, pitch and yaw in degrees (Z-Y-X, see the module docs).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EulerAngles<S> {
    /// Rotation about the body x axis, degrees, (-180, 180].
    pub roll_deg: S,
    /// Rotation about the body y axis, degrees, [-90, 90].
    pub pitch_deg: S,
    /// Rotation about the world z axis, degrees, (-180, 180].
    pub yaw_deg: S,
}

impl<S: Scalar> Default for Quaternion<S> {
    fn default() -> Self {
        Self::IDENTITY
    }
}

/// A rotation vector in radians in the fine format: what
/// [`Quaternion::rotated_in_body`] takes.
pub type RotationVector<S> = Vec3<<S as Scalar>::Fine>;

impl<S: Scalar> Quaternion<S> {
    /// No rotation.
    pub const IDENTITY: Self = Self {
        w: <S::Fine as Scalar>::ONE,
        x: <S::Fine as Scalar>::ZERO,
        y: <S::Fine as Scalar>::ZERO,
        z: <S::Fine as Scalar>::ZERO,
    };

    /// Builds a quaternion from its components (not normalized).
    pub const fn new(w: S::Fine, x: S::Fine, y: S::Fine, z: S::Fine) -> Self {
        Self { w, x, y, z }
    }

    /// The conjugate, which for a unit quaternion is the inverse rotation.
    pub fn conjugate(self) -> Self {
        Self::new(self.w, -self.x, -self.y, -self.z)
    }

    /// Squared norm.
    pub fn norm_squared(self) -> S::Fine {
        self.w * self.w + self.x * self.x + self.y * self.y + self.z * self.z
    }

    /// The quaternion scaled to unit norm; the identity if its norm is zero.
    pub fn normalized(self) -> Self {
        let norm = self.norm_squared().sqrt();
        if norm > S::Fine::ZERO {
            Self::new(self.w / norm, self.x / norm, self.y / norm, self.z / norm)
        } else {
            Self::IDENTITY
        }
    }

    /// The quaternion brought back to unit norm when it is already within
    /// 1/32 of it, as after a small rotation: one Newton step,
    /// `q · (3 − |q|²)/2`, which squares the error and takes neither a square
    /// root nor a division (a tenth of [`normalized`](Self::normalized)'s
    /// cost on the AVR). Farther off, [`normalized`](Self::normalized);
    /// within 2⁻²⁴, the quaternion as it is.
    pub fn renormalized(self) -> Self {
        let error = S::Fine::ONE - self.norm_squared();
        // Written so that a NaN error (f32) takes the exact path too.
        let near_unit = error.abs() <= S::Fine::constant(1.0 / 32.0);
        if !near_unit {
            return self.normalized();
        }
        // Within 2⁻²⁴ of unit, as most products of unit quaternions come
        // out, the step would move each component by a unit or two of the
        // fine format: it is left for when the error has grown.
        if error.abs() <= S::Fine::constant(1.0 / 16_777_216.0) {
            return self;
        }
        let factor = S::Fine::ONE + error.half();
        Self::new(
            self.w * factor,
            self.x * factor,
            self.y * factor,
            self.z * factor,
        )
    }

    /// The vector part `(x, y, z)`.
    pub fn vector(self) -> Vec3<S::Fine> {
        Vec3::new(self.x, self.y, self.z)
    }

    /// The rotation by the rotation vector `angle_rad` (axis × angle, radians):
    /// `[cos(θ/2), sin(θ/2)·axis]`. Computed by a Taylor series, halving
    /// large angles first and squaring the result back, so it needs no
    /// trigonometry and stays accurate for any angle; unit to within 10⁻⁶.
    pub fn from_rotation_vector(angle_rad: RotationVector<S>) -> Self {
        type F<S> = <S as Scalar>::Fine;
        let mut half = angle_rad.map(Scalar::half);
        let limit = F::<S>::constant(1.0 / 16.0); // |θ/2| ≤ 0.25 rad: series error < 1e-7
        let mut squarings = 0;
        while half.norm_squared() > limit && squarings < 16 {
            half = half.map(Scalar::half);
            squarings += 1;
        }
        let h2 = half.norm_squared();
        let one = F::<S>::ONE;
        let sixth = F::<S>::constant(1.0 / 6.0);
        let twentieth = F::<S>::constant(1.0 / 20.0);
        let twelfth = F::<S>::constant(1.0 / 12.0);
        // cos h = 1 − h²/2 (1 − h²/12), sin h / h = 1 − h²/6 (1 − h²/20)
        let w = one - h2.half() * (one - h2 * twelfth);
        let sin_ratio = one - h2 * sixth * (one - h2 * twentieth);
        let mut q = Self::new(
            w,
            half.x * sin_ratio,
            half.y * sin_ratio,
            half.z * sin_ratio,
        );
        if squarings == 0 {
            // The series is unit to within 10⁻⁶ (at the largest angle it
            // takes), and callers chaining rotations renormalize the result.
            return q;
        }
        for _ in 0..squarings {
            q = q * q;
        }
        q.renormalized()
    }

    /// This orientation turned by `angle_rad` about body axes (a rotation
    /// vector in the body frame): `q ⊗ exp(angle/2)`. Gyro integration
    /// (thesis 3.2.1) is this with `angle = ω·Δt`.
    pub fn rotated_in_body(self, angle_rad: RotationVector<S>) -> Self {
        (self * Self::from_rotation_vector(angle_rad)).renormalized()
    }

    /// Rotates a body-frame vector into the world frame.
    #[inline(never)]
    pub fn rotate(self, v: Vec3<S>) -> Vec3<S> {
        let u = self.vector();
        let t = cross_fine(u, v).scale(S::constant(2.0));
        v + t.scale_fine(self.w) + cross_fine(u, t)
    }

    /// The world's up axis (0, 0, 1) seen in the body frame: where an ideal
    /// accelerometer at rest would read +1 g.
    pub fn up_in_body(self) -> Vec3<S::Fine> {
        let two = S::Fine::constant(2.0);
        Vec3::new(
            two * (self.x * self.z - self.w * self.y),
            two * (self.y * self.z + self.w * self.x),
            S::Fine::ONE - two * (self.x * self.x + self.y * self.y),
        )
    }

    /// Euler angles (thesis 2.19–2.21, Z-Y-X; see the module docs). At ±90°
    /// pitch only the sum (or difference) of roll and yaw is defined (gimbal
    /// lock): the quaternion stays exact, the angles stay finite, and passing
    /// through ±90° pitch shows as pitch turning back while roll and yaw each
    /// step by 180°.
    #[inline(never)]
    pub fn to_euler(self) -> EulerAngles<S> {
        let one = S::Fine::ONE;
        let two = S::Fine::constant(2.0);
        let q = self.normalized();
        let sin_pitch = (two * (q.w * q.y - q.x * q.z)).clamp_to(-one, one);
        let cos_pitch = (one - sin_pitch * sin_pitch).sqrt();
        let roll = (two * (q.w * q.x + q.y * q.z)).atan2(one - two * (q.x * q.x + q.y * q.y));
        let yaw = (two * (q.w * q.z + q.x * q.y)).atan2(one - two * (q.y * q.y + q.z * q.z));
        EulerAngles {
            roll_deg: degrees_from_fine_radians(roll),
            pitch_deg: degrees_from_fine_radians(sin_pitch.atan2(cos_pitch)),
            yaw_deg: degrees_from_fine_radians(yaw),
        }
    }

    /// The tilt that makes an ideal accelerometer read `accel_g`, with zero yaw:
    /// roll and pitch of equations 2.1–2.2 (see [`crate::tilt`]), built from
    /// half-angle identities so no trigonometry is needed. `None` for a zero
    /// reading.
    pub fn from_accelerometer(accel_g: Vec3<S>) -> Option<Self> {
        let a = accel_g.normalized()?.convert(S::to_fine);
        let yz = (a.y * a.y + a.z * a.z).sqrt();
        // roll: cos = az/|ayz|, sin = ay/|ayz|; a reading straight along x has no
        // defined roll, take zero.
        let (cos_roll, sin_roll) = if yz > S::Fine::ZERO {
            (a.z / yz, a.y / yz)
        } else {
            (S::Fine::ONE, S::Fine::ZERO)
        };
        // pitch: cos = |ayz|, sin = −ax (cos ≥ 0, pitch in [-90°, 90°])
        let (cos_pitch, sin_pitch) = (yz, -a.x);
        let (cr, sr) = half_angle(cos_roll, sin_roll);
        let (cp, sp) = half_angle(cos_pitch, sin_pitch);
        // q = q_y(pitch) ⊗ q_x(roll)
        Some(Self::new(cp * cr, cp * sr, sp * cr, -sp * sr).normalized())
    }

    /// Angle of the rotation that takes `self` to `other`, degrees in [0, 180]:
    /// `2·atan2(|v|, |w|)` of `self⁻¹ ⊗ other`, accurate for small angles too.
    pub fn angle_to_deg(self, other: Self) -> S {
        let e = self.normalized().conjugate() * other.normalized();
        double_angle_deg::<S>(e.vector().norm().atan2(e.w.abs()))
    }

    /// Inclination error, degrees: the angle between the vertical axes of the
    /// two orientations, heading ignored (the BROAD benchmark's metric:
    /// `q_err = self ⊗ other⁻¹`, `e = 2·acos(√(w² + z²))`).
    pub fn inclination_error_deg(self, truth: Self) -> S {
        let e = self.normalized() * truth.normalized().conjugate();
        let c = (e.w * e.w + e.z * e.z).sqrt().min(S::Fine::ONE);
        let s = (e.x * e.x + e.y * e.y).sqrt();
        double_angle_deg::<S>(s.atan2(c))
    }
}

/// Twice a fine angle in radians, in degrees.
fn double_angle_deg<S: Scalar>(half_rad: S::Fine) -> S {
    S::constant(2.0) * degrees_from_fine_radians::<S>(half_rad)
}

/// `u × v` for a fine vector `u` (a rotation axis) and a physical `v`.
fn cross_fine<S: Scalar>(u: Vec3<S::Fine>, v: Vec3<S>) -> Vec3<S> {
    Vec3::new(
        v.z.mul_fine(u.y) - v.y.mul_fine(u.z),
        v.x.mul_fine(u.z) - v.z.mul_fine(u.x),
        v.y.mul_fine(u.x) - v.x.mul_fine(u.y),
    )
}

/// cos and sin of half an angle from its cos and sin, stable in all quadrants.
fn half_angle<S: Scalar>(cos: S, sin: S) -> (S, S) {
    let two = S::constant(2.0);
    if cos >= S::ZERO {
        let ch = ((S::ONE + cos).half()).sqrt();
        (ch, sin / (two * ch))
    } else {
        let sh_magnitude = ((S::ONE - cos).half()).sqrt();
        let sh = if sin < S::ZERO {
            -sh_magnitude
        } else {
            sh_magnitude
        };
        (sin / (two * sh), sh)
    }
}

impl<S: Scalar> Mul for Quaternion<S> {
    type Output = Self;
    /// Hamilton product: `self ⊗ rhs` applies `rhs` first, then `self`.
    fn mul(self, r: Self) -> Self {
        let l = self;
        Self::new(
            l.w * r.w - l.x * r.x - l.y * r.y - l.z * r.z,
            l.w * r.x + l.x * r.w + l.y * r.z - l.z * r.y,
            l.w * r.y - l.x * r.z + l.y * r.w + l.z * r.x,
            l.w * r.z + l.x * r.y - l.y * r.x + l.z * r.w,
        )
    }
}

#[cfg(feature = "nalgebra")]
impl From<Quaternion<f32>> for nalgebra::UnitQuaternion<f32> {
    fn from(q: Quaternion<f32>) -> Self {
        nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q.w, q.x, q.y, q.z))
    }
}

#[cfg(feature = "nalgebra")]
impl From<nalgebra::UnitQuaternion<f32>> for Quaternion<f32> {
    fn from(q: nalgebra::UnitQuaternion<f32>) -> Self {
        Quaternion::new(q.w, q.i, q.j, q.k)
    }
}

#[cfg(test)]
mod renormalization_tests {
    use super::*;
    use crate::fixed::{I12F20, I3F29};

    fn scaled(factor: f64) -> Quaternion<I12F20> {
        let c = |v: f64| I3F29::from_raw((v * factor * f64::from(1u32 << 29)).round() as i32);
        Quaternion::new(c(0.6), c(0.0), c(0.8), c(0.0))
    }

    fn error(q: Quaternion<I12F20>) -> f64 {
        (1.0 - f64::from(q.norm_squared().to_f32())).abs()
    }

    #[test]
    fn a_unit_or_two_off_is_left_and_more_is_brought_back() {
        let nearly = scaled(1.0 + 1e-8);
        assert_eq!(nearly.renormalized(), nearly);
        for factor in [1.0 + 1e-6, 1.0 - 1e-4, 1.02] {
            let q = scaled(factor);
            let renormalized = q.renormalized();
            assert!(
                error(renormalized) < 1e-7,
                "{factor}: {}",
                error(renormalized)
            );
            assert!(error(renormalized) < error(q));
        }
        // Beyond 1/32 off, the full normalization.
        assert!(error(scaled(1.5).renormalized()) < 1e-7);
    }
}

#[cfg(all(test, feature = "nalgebra"))]
mod tests {
    use super::*;
    use nalgebra::{UnitQuaternion, Vector3};

    const DEG: f32 = core::f32::consts::PI / 180.0;

    fn close(a: f32, b: f32, tol: f32) -> bool {
        (a - b).abs() <= tol
    }

    #[test]
    fn rotation_vector_matches_nalgebra_for_small_and_large_angles() {
        for angle in [
            [0.01f32, -0.02, 0.005],
            [1.0, 2.0, -0.5],
            [0.0, 0.0, 3.1],
            [6.0, 0.0, 0.0],
        ] {
            let ours = Quaternion::from_rotation_vector(Vec3::from_array(angle));
            let theirs = UnitQuaternion::from_scaled_axis(Vector3::from(angle));
            let ours_na: UnitQuaternion<f32> = ours.into();
            assert!(ours_na.angle_to(&theirs) < 1e-5, "{angle:?}");
        }
    }

    #[test]
    fn euler_matches_nalgebra_zyx() {
        let q = UnitQuaternion::from_euler_angles(20.0 * DEG, -35.0 * DEG, 150.0 * DEG);
        let e = Quaternion::from(q).to_euler();
        assert!(close(e.roll_deg, 20.0, 1e-3));
        assert!(close(e.pitch_deg, -35.0, 1e-3));
        assert!(close(e.yaw_deg, 150.0, 1e-3));
    }

    #[test]
    fn rotate_and_up_in_body_agree_with_nalgebra() {
        let q = UnitQuaternion::from_euler_angles(0.3f32, -1.1, 2.0);
        let ours = Quaternion::from(q);
        let v = Vector3::new(0.2f32, -0.7, 0.4);
        let r = ours.rotate(Vec3::new(v.x, v.y, v.z));
        let expected = q * v;
        assert!((Vector3::new(r.x, r.y, r.z) - expected).norm() < 1e-5);
        let up = ours.up_in_body();
        let expected_up = q.inverse() * Vector3::z();
        assert!((Vector3::new(up.x, up.y, up.z) - expected_up).norm() < 1e-5);
    }

    #[test]
    fn accelerometer_tilt_reproduces_the_reading_in_every_quadrant() {
        for (roll, pitch) in [
            (0.0, 0.0),
            (30.0, 10.0),
            (170.0, -60.0),
            (-120.0, 80.0),
            (-179.0, 5.0),
        ] {
            let truth = UnitQuaternion::from_euler_angles(roll * DEG, pitch * DEG, 0.0);
            let up = truth.inverse() * Vector3::z();
            let q = Quaternion::from_accelerometer(Vec3::new(up.x, up.y, up.z)).unwrap();
            let e = q.to_euler();
            assert!(close(e.roll_deg, roll, 1e-2), "roll {roll}: {e:?}");
            assert!(close(e.pitch_deg, pitch, 1e-2), "pitch {pitch}: {e:?}");
            assert!(close(e.yaw_deg, 0.0, 1e-2));
        }
        assert!(Quaternion::<f32>::from_accelerometer(Vec3::ZERO).is_none());
    }

    #[test]
    fn inclination_error_ignores_heading() {
        let truth = UnitQuaternion::from_euler_angles(0.2f32, 0.1, 0.0);
        let yawed = UnitQuaternion::from_euler_angles(0.0, 0.0, 1.0) * truth;
        let tilted = UnitQuaternion::from_euler_angles(0.0, 5.0 * DEG, 0.0) * truth;
        let t = Quaternion::from(truth);
        assert!(Quaternion::from(yawed).inclination_error_deg(t) < 1e-3);
        assert!(close(
            Quaternion::from(tilted).inclination_error_deg(t),
            5.0,
            1e-2
        ));
        assert!(close(Quaternion::from(tilted).angle_to_deg(t), 5.0, 1e-2));
    }

    #[test]
    fn zero_quaternion_normalizes_to_identity() {
        assert_eq!(
            Quaternion::<f32>::new(0.0, 0.0, 0.0, 0.0).normalized(),
            Quaternion::IDENTITY
        );
    }
}
