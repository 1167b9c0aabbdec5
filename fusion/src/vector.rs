//! A three-component vector over any [`Scalar`], the carrier of every per-axis
//! quantity (rates, accelerations, velocities, displacements, angle errors).

use crate::scalar::Scalar;
use core::ops::{Add, Mul, Neg, Sub};

/// A vector with one component per sensor axis.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Vec3<S> {
    /// X component.
    pub x: S,
    /// Y component.
    pub y: S,
    /// Z component.
    pub z: S,
}

impl<S: Scalar> Vec3<S> {
    /// The zero vector.
    pub const ZERO: Self = Self {
        x: S::ZERO,
        y: S::ZERO,
        z: S::ZERO,
    };

    /// Builds a vector from its components.
    #[inline]
    pub const fn new(x: S, y: S, z: S) -> Self {
        Self { x, y, z }
    }

    /// Builds a vector from `f32` components.
    #[inline]
    pub fn from_f32(x: f32, y: f32, z: f32) -> Self {
        Self::new(S::from_f32(x), S::from_f32(y), S::from_f32(z))
    }

    /// Components as an array `[x, y, z]`.
    #[inline]
    pub fn to_array(self) -> [S; 3] {
        [self.x, self.y, self.z]
    }

    /// Builds a vector from an array `[x, y, z]`.
    #[inline]
    pub fn from_array(values: [S; 3]) -> Self {
        Self::new(values[0], values[1], values[2])
    }

    /// Applies `f` to every component.
    #[inline]
    pub fn map(self, mut f: impl FnMut(S) -> S) -> Self {
        Self::new(f(self.x), f(self.y), f(self.z))
    }

    /// Converts every component, for instance into the fine format.
    #[inline]
    pub fn convert<T: Scalar>(self, mut f: impl FnMut(S) -> T) -> Vec3<T> {
        Vec3::new(f(self.x), f(self.y), f(self.z))
    }

    /// Combines two vectors component by component.
    #[inline]
    pub fn zip(self, other: Self, mut f: impl FnMut(S, S) -> S) -> Self {
        Self::new(f(self.x, other.x), f(self.y, other.y), f(self.z, other.z))
    }

    /// Dot product.
    #[inline(never)]
    pub fn dot(self, other: Self) -> S {
        self.x * other.x + self.y * other.y + self.z * other.z
    }

    /// Cross product `self × other`.
    #[inline(never)]
    pub fn cross(self, other: Self) -> Self {
        Self::new(
            self.y * other.z - self.z * other.y,
            self.z * other.x - self.x * other.z,
            self.x * other.y - self.y * other.x,
        )
    }

    /// Squared Euclidean norm.
    #[inline(never)]
    pub fn norm_squared(self) -> S {
        self.dot(self)
    }

    /// Euclidean norm. A vector with a component beyond ±16 is scaled down
    /// by 2⁶ first and the norm scaled back, so that its squares fit a
    /// fixed-point format (an error of 180° about each axis has a squared norm
    /// of 97,200); in floating point, scaling by a power of two is exact and
    /// changes nothing.
    #[inline]
    pub fn norm(self) -> S {
        let large = S::constant(16.0);
        if self.x.abs() > large || self.y.abs() > large || self.z.abs() > large {
            let down = S::constant(1.0 / 64.0);
            self.scale(down).norm_squared().sqrt() * S::constant(64.0)
        } else {
            self.norm_squared().sqrt()
        }
    }

    /// Multiplies every component by `factor`.
    #[inline(never)]
    pub fn scale(self, factor: S) -> Self {
        self.map(|c| c * factor)
    }

    /// Multiplies every component by a fine factor, such as the sample
    /// interval Δt.
    #[inline(never)]
    pub fn scale_fine(self, factor: S::Fine) -> Self {
        self.map(|c| c.mul_fine(factor))
    }

    /// Every component divided by a whole number, such as a sample count.
    #[inline(never)]
    pub fn div_int(self, divisor: i32) -> Self {
        self.map(|c| c.div_int(divisor))
    }

    /// The component-wise product.
    #[inline(never)]
    pub fn mul_components(self, other: Self) -> Self {
        self.zip(other, |a, b| a * b)
    }

    /// The vector scaled to unit length, or `None` when its norm is zero.
    pub fn normalized(self) -> Option<Self> {
        let norm = self.norm();
        if norm > S::ZERO {
            Some(self.map(|c| c / norm))
        } else {
            None
        }
    }

    /// Every component limited to `[-limit, limit]`.
    #[inline(never)]
    pub fn clamp_components(self, limit: S) -> Self {
        self.map(|c| c.clamp_to(-limit, limit))
    }
}

impl<S: Scalar> Add for Vec3<S> {
    type Output = Self;
    #[inline(never)]
    fn add(self, rhs: Self) -> Self {
        self.zip(rhs, |a, b| a + b)
    }
}

impl<S: Scalar> Sub for Vec3<S> {
    type Output = Self;
    #[inline(never)]
    fn sub(self, rhs: Self) -> Self {
        self.zip(rhs, |a, b| a - b)
    }
}

impl<S: Scalar> Neg for Vec3<S> {
    type Output = Self;
    #[inline(never)]
    fn neg(self) -> Self {
        self.map(|c| -c)
    }
}

impl<S: Scalar> Mul<S> for Vec3<S> {
    type Output = Self;
    #[inline]
    fn mul(self, rhs: S) -> Self {
        self.scale(rhs)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cross_follows_the_right_hand_rule() {
        let x = Vec3::<f32>::new(1.0, 0.0, 0.0);
        let y = Vec3::<f32>::new(0.0, 1.0, 0.0);
        assert_eq!(x.cross(y), Vec3::new(0.0, 0.0, 1.0));
    }

    #[test]
    fn normalizing_zero_gives_none() {
        assert_eq!(Vec3::<f32>::ZERO.normalized(), None);
        let n = Vec3::<f32>::new(3.0, 0.0, 4.0).normalized().unwrap();
        assert!((n.norm() - 1.0).abs() < 1e-6);
    }
}
