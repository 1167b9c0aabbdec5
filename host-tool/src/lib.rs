//! imu-fusion's host side: the fixture format, the fixture generator, replay of
//! fixtures through `fusion`, and the thesis's error metrics.
#![deny(missing_docs)]

pub mod fixture;
pub mod generate;
pub mod metrics;
pub mod replay;
