//! Complementary filters (thesis 2.3.2): the gyroscope's short-term
//! accuracy blended with the accelerometer's long-term reference, on the
//! quaternion (see [`crate::attitude`]): the thesis's per-axis difference
//! "accelerometer angle minus estimated angle" is the world-frame tilt
//! error, so for a level device turning about one axis these are exactly
//! its scalar filters, and in general they have no singularity at ±90°
//! pitch and no jump at ±180° roll.

use crate::attitude::{Attitude, Innovation};
use crate::config::EstimatorSettings;
use crate::fixed::bytes::{ByteReader, ByteWriter};
use crate::fixed::gain::Gain;
use crate::numeric::{Fixed, Numeric};
use crate::reading::SensorScale;

/// First-order complementary filter (2.13): θ ← k(θ + ωΔt) + (1 − k)φ
/// with 1 − k = Δt/τ, so that its behaviour does not depend on the rate.
/// The accelerometer's share of each sample is the tilt error times Δt/τ.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FirstOrder<N: Numeric> {
    weight: N::Gain,
}

impl<N: Numeric> FirstOrder<N> {
    /// The filter of `settings` at `rate_hz` (τ is at least one sample).
    pub fn new(settings: &EstimatorSettings, rate_hz: u16) -> Self {
        // Δt/τ = 1000 / (τ_ms · rate)
        let samples_per_tau =
            (u32::from(settings.complementary_time_constant_ms) * u32::from(rate_hz)).max(1000);
        Self {
            weight: N::gain(1000, samples_per_tau),
        }
    }

    /// The correction for the tilt error of `innovation`.
    pub fn correction(&self, innovation: &Innovation<N>) -> N::Correction {
        N::correction_of(&innovation.error, self.weight)
    }
}

/// The second-order filter's gains.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SecondOrderGains<N: Numeric> {
    /// 2kΔt: the proportional share of the tilt error.
    proportional: N::Gain,
    /// k²Δt times LSB per rad/s: the integral's share of the tilt error as
    /// a gyroscope bias, LSB per radian (see [`Numeric::rate_gain`], which
    /// bounds it: k up to 10/s at 200 Hz and ±250 °/s, against the
    /// default 1/s).
    integral: N::Gain,
    /// Δt/τ of the averaged disagreement.
    averaging: N::Gain,
}

impl FirstOrder<Fixed> {
    pub(crate) fn write_to(&self, w: &mut ByteWriter) {
        self.weight.write_to(w);
    }

    pub(crate) const fn read_from(r: &mut ByteReader) -> Self {
        Self {
            weight: Gain::read_from(r),
        }
    }
}

impl SecondOrderGains<Fixed> {
    pub(crate) fn write_to(&self, w: &mut ByteWriter) {
        self.proportional.write_to(w);
        self.integral.write_to(w);
        self.averaging.write_to(w);
    }

    pub(crate) const fn read_from(r: &mut ByteReader) -> Self {
        Self {
            proportional: Gain::read_from(r),
            integral: Gain::read_from(r),
            averaging: Gain::read_from(r),
        }
    }
}

impl<N: Numeric> SecondOrderGains<N> {
    /// The gains of `settings` at `rate_hz` for a gyroscope of `scale`.
    pub fn new(settings: &EstimatorSettings, rate_hz: u16, scale: SensorScale) -> Self {
        let k_milli = u32::from(settings.second_order_gain_milli);
        let rate = u32::from(rate_hz).max(1);
        let per_rad_s = N::lsb_per_rad_s(scale);
        // k² Δt = k_milli² / 10⁶ / rate (10⁶ · rate would overflow).
        let integral = N::factor(k_milli * k_milli / 1000, 1000 * rate);
        Self {
            proportional: N::gain(2 * k_milli, 1000 * rate),
            integral: N::rate_gain(N::factor_times(integral, per_rad_s)),
            averaging: N::gain(1000, DISAGREEMENT_TIME_CONSTANT_MS * rate),
        }
    }
}

/// Time constant of the averaged disagreement that pauses the second-order
/// filter's integral, ms.
pub const DISAGREEMENT_TIME_CONSTANT_MS: u32 = 200;

/// Second-order complementary filter (2.14–2.17):
/// X₁ = (φ − θ)·k², Y ← Y + X₁·Δt, X₂ = Y + 2k(φ − θ) + ω, θ ← θ + X₂·Δt.
/// The integral Y converges to minus the residual gyro bias; it is kept as
/// that bias, which the pipeline subtracts from the gyroscope.
///
/// Anti-windup (not in the thesis): Y stops integrating while the
/// accelerometer disagrees with the estimate by more than the innovation
/// limit on average over [`DISAGREEMENT_TIME_CONSTANT_MS`]: a lasting
/// disagreement is linear acceleration, and integrating it would teach Y a
/// false bias. The average matters: deciding sample by sample, a vibration
/// whose swings reach the limit would be integrated only on one side of an
/// offset, and that feedback walks the estimate away. While it runs, an
/// innovation beyond the limit teaches it β³ of its pull, β = limit/|error|
/// ([`Innovation::learnable`]), as the Kalman filter's bias learns: on the
/// six BROAD trials that alone takes the filter from 3.7° of inclination
/// RMSE to 2.3°.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SecondOrder<N: Numeric> {
    disagreement: N::Correction,
}

impl<N: Attitude> SecondOrder<N> {
    /// The correction for `innovation` at `frame`; the integral's step (the
    /// learned `bias` less it) if the integral runs.
    pub fn update(
        &mut self,
        gains: &SecondOrderGains<N>,
        limit: Option<&N::Limit>,
        frame: &N::Frame,
        innovation: &Innovation<N>,
        bias: &mut N::Rate,
    ) -> N::Correction {
        N::correction_toward(&mut self.disagreement, &innovation.raw, gains.averaging);
        if limit.is_none_or(|limit| N::within_limit(&self.disagreement, limit)) {
            let step = N::correction_of(&innovation.learnable, gains.integral);
            N::learn(bias, frame, &step, true);
        }
        N::correction_of(&innovation.error, gains.proportional)
    }
}
