//! Orientation as a unit quaternion in `f32` (thesis 2.4.1), free of gimbal
//! lock, and its conversion to Euler angles (thesis 2.19–2.21): the form
//! both arithmetics report in, and the one the `f32` pipeline computes in.
//!
//! Conventions, used throughout the crate:
//! - A quaternion is `w + xi + yj + zk`, Hamilton product, scalar first. (The
//!   thesis writes the scalar last, `q = (q0 q1 q2 q3)` with `q3` scalar.)
//! - It rotates body coordinates into world coordinates (body → world). The
//!   world frame is East-North-Up, z up; heading is relative to the start.
//! - Euler angles are the aerospace Z-Y-X sequence: `yaw` about world z,
//!   then `pitch` about the new y, then `roll` about the body x; all in
//!   degrees, positive counter-clockwise (right-hand rule), roll and yaw in
//!   (-180, 180], pitch in [-90, 90]. With z up a positive pitch turns the
//!   nose (+x) down and a positive roll the right side (+y) up. Equations
//!   2.19–2.21 are this conversion with the thesis's own axis names, in
//!   which "roll" is the rotation about y and "pitch" the rotation about x;
//!   here roll is about x, as in most IMU tools.

use core::ops::Mul;

/// A rotation, body → world.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quaternion {
    /// Scalar part.
    pub w: f32,
    /// i component.
    pub x: f32,
    /// j component.
    pub y: f32,
    /// k component.
    pub z: f32,
}

/// Roll, pitch and yaw (Z-Y-X, see the module docs), in degrees for `f32`
/// and in millidegrees for the fixed-point pipeline.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EulerAngles<T> {
    /// Rotation about the body x axis, (-180°, 180°].
    pub roll: T,
    /// Rotation about the body y axis, [-90°, 90°].
    pub pitch: T,
    /// Rotation about the world z axis, (-180°, 180°].
    pub yaw: T,
}

impl Default for Quaternion {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Quaternion {
    /// No rotation.
    pub const IDENTITY: Self = Self::new(1.0, 0.0, 0.0, 0.0);

    /// Builds a quaternion from its components (not normalized).
    pub const fn new(w: f32, x: f32, y: f32, z: f32) -> Self {
        Self { w, x, y, z }
    }

    /// The components `[w, x, y, z]`.
    pub fn to_array(self) -> [f32; 4] {
        [self.w, self.x, self.y, self.z]
    }

    /// The conjugate, which for a unit quaternion is the inverse rotation.
    pub fn conjugate(self) -> Self {
        Self::new(self.w, -self.x, -self.y, -self.z)
    }

    /// Squared norm.
    pub fn norm_squared(self) -> f32 {
        self.w * self.w + self.x * self.x + self.y * self.y + self.z * self.z
    }

    /// The quaternion scaled to unit norm; the identity if its norm is zero
    /// or not finite.
    pub fn normalized(self) -> Self {
        let norm = libm::sqrtf(self.norm_squared());
        if norm > 0.0 && norm.is_finite() {
            Self::new(self.w / norm, self.x / norm, self.y / norm, self.z / norm)
        } else {
            Self::IDENTITY
        }
    }

    /// Rotates a body-frame vector into the world frame.
    pub fn rotate(self, v: [f32; 3]) -> [f32; 3] {
        let r = self.matrix();
        [0, 1, 2].map(|i| r[i][0] * v[0] + r[i][1] * v[1] + r[i][2] * v[2])
    }

    /// The rotation matrix, body → world, rows first: exact for a unit
    /// quaternion, and a rotation scaled by |q|² otherwise only in its
    /// off-diagonal entries (the diagonal assumes unit norm).
    pub fn matrix(self) -> [[f32; 3]; 3] {
        let Self { w, x, y, z } = self;
        [
            [
                1.0 - 2.0 * (y * y + z * z),
                2.0 * (x * y - w * z),
                2.0 * (x * z + w * y),
            ],
            [
                2.0 * (x * y + w * z),
                1.0 - 2.0 * (x * x + z * z),
                2.0 * (y * z - w * x),
            ],
            [
                2.0 * (x * z - w * y),
                2.0 * (y * z + w * x),
                1.0 - 2.0 * (x * x + y * y),
            ],
        ]
    }

    /// Euler angles in degrees (thesis 2.19–2.21, Z-Y-X; see the module
    /// docs), from ratios of the quaternion's products, so that its norm
    /// does not matter. At ±90° pitch only the sum (or difference) of roll
    /// and yaw is defined (gimbal lock): the quaternion stays exact, the
    /// angles stay finite, and passing through ±90° pitch shows as pitch
    /// turning back while roll and yaw each step by 180°.
    pub fn to_euler(self) -> EulerAngles<f32> {
        let Self { w, x, y, z } = self;
        let (ww, xx, yy, zz) = (w * w, x * x, y * y, z * z);
        let yaw_cos = ww + xx - yy - zz;
        let yaw_sin = 2.0 * (w * z + x * y);
        let degrees = |radians: f32| radians.to_degrees();
        EulerAngles {
            roll: degrees(atan2(2.0 * (w * x + y * z), ww - xx - yy + zz)),
            pitch: degrees(atan2(
                2.0 * (w * y - x * z),
                libm::sqrtf(yaw_cos * yaw_cos + yaw_sin * yaw_sin),
            )),
            yaw: degrees(atan2(yaw_sin, yaw_cos)),
        }
    }

    /// Angle of the rotation that takes `self` to `other`, degrees in
    /// [0, 180]: `2·atan2(|v|, |w|)` of `self⁻¹ ⊗ other`, accurate for small
    /// angles too.
    pub fn angle_to_deg(self, other: Self) -> f32 {
        let e = self.normalized().conjugate() * other.normalized();
        let v = libm::sqrtf(e.x * e.x + e.y * e.y + e.z * e.z);
        2.0 * atan2(v, e.w.abs()).to_degrees()
    }

    /// Inclination error, degrees: the angle between the vertical axes of
    /// the two orientations, heading ignored (the BROAD benchmark's metric:
    /// `q_err = self ⊗ other⁻¹`, `e = 2·acos(√(w² + z²))`).
    pub fn inclination_error_deg(self, truth: Self) -> f32 {
        let e = self.normalized() * truth.normalized().conjugate();
        let c = libm::sqrtf(e.w * e.w + e.z * e.z).min(1.0);
        let s = libm::sqrtf(e.x * e.x + e.y * e.y);
        2.0 * atan2(s, c).to_degrees()
    }
}

/// `atan2`, zero for two zeros.
fn atan2(y: f32, x: f32) -> f32 {
    if y == 0.0 && x == 0.0 {
        0.0
    } else {
        libm::atan2f(y, x)
    }
}

impl Mul for Quaternion {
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
impl From<Quaternion> for nalgebra::UnitQuaternion<f32> {
    fn from(q: Quaternion) -> Self {
        nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q.w, q.x, q.y, q.z))
    }
}

#[cfg(feature = "nalgebra")]
impl From<nalgebra::UnitQuaternion<f32>> for Quaternion {
    fn from(q: nalgebra::UnitQuaternion<f32>) -> Self {
        Quaternion::new(q.w, q.i, q.j, q.k)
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
    fn euler_matches_nalgebra_zyx_and_ignores_the_norm() {
        let q = Quaternion::from(UnitQuaternion::from_euler_angles(
            20.0 * DEG,
            -35.0 * DEG,
            150.0 * DEG,
        ));
        for scale in [1.0, 1.01, 0.9] {
            let s = Quaternion::new(q.w * scale, q.x * scale, q.y * scale, q.z * scale);
            let e = s.to_euler();
            assert!(close(e.roll, 20.0, 1e-3) && close(e.pitch, -35.0, 1e-3));
            assert!(close(e.yaw, 150.0, 1e-3));
        }
        let up = Quaternion::from(UnitQuaternion::from_euler_angles(0.0, 90.0 * DEG, 0.0));
        assert!(close(up.to_euler().pitch, 90.0, 1e-3));
    }

    #[test]
    fn rotate_agrees_with_nalgebra() {
        let q = UnitQuaternion::from_euler_angles(0.3f32, -1.1, 2.0);
        let v = Vector3::new(0.2f32, -0.7, 0.4);
        let r = Quaternion::from(q).rotate([v.x, v.y, v.z]);
        assert!((Vector3::from(r) - q * v).norm() < 1e-5);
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
            Quaternion::new(0.0, 0.0, 0.0, 0.0).normalized(),
            Quaternion::IDENTITY
        );
    }
}
