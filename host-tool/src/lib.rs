//! imu-fusion's host side: the fixture format, the fixture generator, replay of
//! fixtures through `fusion`, the thesis's error metrics and table, our
//! estimators beside public filters on the BROAD trials, the firmware in the
//! simulator with a simulated MPU-6050, and recording a board's stream to
//! MCAP.
#![deny(missing_docs)]

pub mod compare;
pub mod fixture;
pub mod generate;
pub mod interrupt;
pub mod metrics;
pub mod output;
pub mod plot;
pub mod progress;
pub mod record;
pub mod recording;
pub mod replay;
pub mod report;
pub mod sim;
