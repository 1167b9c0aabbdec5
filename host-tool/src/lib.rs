//! imu-fusion's host side: the fixture format, the fixture generator, replay of
//! fixtures through `fusion`, the thesis's error metrics, and the firmware in
//! the simulator with a simulated MPU-6050.
#![deny(missing_docs)]

pub mod fixture;
pub mod generate;
pub mod metrics;
pub mod record;
pub mod replay;
pub mod sim;
