//! Helpers shared by the integration tests.
#![allow(dead_code)]

use host_tool::fixture::{self, Fixture};
use std::path::PathBuf;
use std::sync::Mutex;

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

/// This test binary's scratch folder of `kind` in the temporary
/// directory, emptied the first time this process asks for it: its name
/// carries the process id, which repeats between runs (CI containers number
/// their processes alike), and a file an earlier run left there would be
/// refused as one the recorder must not overwrite.
pub fn scratch_dir(kind: &str) -> PathBuf {
    static EMPTIED: Mutex<Vec<String>> = Mutex::new(Vec::new());
    let dir = std::env::temp_dir().join(format!("host-tool-{kind}-{}", std::process::id()));
    let mut emptied = EMPTIED
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    if !emptied.iter().any(|k| k == kind) {
        let _ = std::fs::remove_dir_all(&dir);
        emptied.push(kind.to_string());
    }
    std::fs::create_dir_all(&dir).unwrap();
    dir
}
