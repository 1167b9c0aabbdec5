//! Helpers shared by the integration tests.
#![allow(dead_code)]

use host_tool::fixture::{self, Fixture};
use std::path::PathBuf;
use std::sync::OnceLock;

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

/// The repository's BROAD trials (`fixtures/broad/`, zstd-compressed CSV).
pub fn broad_dir() -> PathBuf {
    fixtures_dir().join("broad")
}

/// One BROAD trial by name (without `.csv.zst`).
pub fn load_broad(trial: &str) -> Fixture {
    let path = broad_dir().join(format!("{trial}.csv.zst"));
    let compressed =
        std::fs::read(&path).unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    let text = zstd::decode_all(compressed.as_slice())
        .ok()
        .and_then(|bytes| String::from_utf8(bytes).ok())
        .unwrap_or_else(|| panic!("{}: not zstd-compressed UTF-8", path.display()));
    fixture::parse(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// This test run's own scratch folder in the temporary directory, created
/// empty on first use. Its name carries the process id and the start time:
/// a process id alone repeats between runs (CI containers number their
/// processes alike), and a file a previous run left would then be refused
/// as one the recorder must not overwrite.
pub fn scratch_dir(kind: &str) -> PathBuf {
    static RUN: OnceLock<String> = OnceLock::new();
    let run = RUN.get_or_init(|| {
        let started = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap_or_default()
            .as_nanos();
        format!("{}-{started}", std::process::id())
    });
    let dir = std::env::temp_dir().join(format!("host-tool-{kind}-{run}"));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}
