//! Helpers shared by the integration tests.
#![allow(dead_code)]

use host_tool::fixture::{self, Fixture};
use std::path::PathBuf;

/// The repository's `fixtures/` folder.
pub fn fixtures_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../fixtures")
}

/// Every committed fixture, by name.
pub const FIXTURES: [&str; 7] = [
    "stationary",
    "rotations",
    "random_rotation",
    "pitch_past_90",
    "roll_past_180",
    "translation",
    "vibration",
];

/// A committed fixture by name (without `.csv`).
pub fn load(name: &str) -> Fixture {
    let path = fixtures_dir().join(format!("{name}.csv"));
    fixture::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The BROAD trials: `$IMU_FUSION_BROAD_DIR`, or `shared/datasets/broad` beside
/// the repository.
pub fn broad_dir() -> PathBuf {
    std::env::var_os("IMU_FUSION_BROAD_DIR").map_or_else(
        || PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared/datasets/broad"),
        PathBuf::from,
    )
}
