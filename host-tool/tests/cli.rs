//! The `host-tool` binary as a user runs it.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

fn host_tool() -> Command {
    Command::new(env!("CARGO_BIN_EXE_host-tool"))
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("host-tool-cli-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn run_ok(command: &mut Command) -> String {
    let output = command.output().unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    String::from_utf8(output.stdout).unwrap()
}

#[test]
fn replay_writes_one_row_per_input_row() {
    let dir = scratch("replay");
    let out = dir.join("out.csv");
    let input = common::fixtures_dir().join("rotations.csv");
    let summary = run_ok(
        host_tool()
            .arg("replay")
            .arg(&input)
            .args(["--mode", "cf2", "--median", "--average", "--gate"])
            .arg("--out")
            .arg(&out),
    );
    assert!(summary.contains("6601 samples, mode cf2"), "{summary}");
    let text = std::fs::read_to_string(&out).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some(host_tool::replay::OUTPUT_HEADER));
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 6601);
    assert!(rows.iter().all(|r| r.split(',').count() == 15));
    assert!(rows[0].starts_with("0.000000,"));
}

/// `host-tool replay INPUT --out OUT`, with the default mode.
fn replay(input: &Path, out: &Path) -> std::process::Output {
    host_tool()
        .arg("replay")
        .arg(input)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

fn write(path: &Path, text: &str) {
    std::fs::write(path, text).unwrap();
}

#[test]
fn a_malformed_fixture_is_refused_with_its_line_and_nothing_is_written() {
    let dir = scratch("malformed");
    let input = dir.join("bad.csv");
    let out = dir.join("out.csv");
    write(
        &input,
        "t,gx,gy,gz,ax,ay,az\n0,0,0,0,0,0,1\n0.01,0,zero,0,0,0,1\n",
    );
    let output = replay(&input, &out);
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("line 3") && stderr.contains("not a number"),
        "{stderr}"
    );
    assert!(!out.exists());

    // An existing output survives a failed run untouched.
    write(&out, "previous results\n");
    let output = replay(&input, &out);
    assert!(!output.status.success());
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "previous results\n");
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        2,
        "no temporary file is left behind"
    );
}

#[test]
fn unknown_modes_and_missing_files_get_clear_errors() {
    let output = host_tool()
        .args(["replay", "x.csv", "--mode", "magic", "--out", "y.csv"])
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&output.stderr).contains("unknown mode"));
    let output = host_tool()
        .args(["replay", "/nonexistent/x.csv", "--out", "/tmp/y.csv"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        !output.status.success() && stderr.contains("cannot read"),
        "{stderr}"
    );
}

#[test]
fn generate_then_report_on_a_small_script() {
    let dir = scratch("generate");
    let script = dir.join("tiny.motion");
    write(&script, "rest 7\nrotate z 45 1\nrest 62\n");
    let fixture = dir.join("tiny.csv");
    let summary = run_ok(
        host_tool()
            .arg("generate")
            .arg(&script)
            .arg("--out")
            .arg(&fixture),
    );
    assert!(summary.contains("14001 samples over 70.0 s"), "{summary}");
    let report = run_ok(host_tool().arg("report").arg(&fixture));
    assert!(report.lines().any(|l| l.starts_with("kalman")), "{report}");
    let bad = dir.join("bad.motion");
    write(&bad, "rest 1\nturn x 5 1\n");
    let output = host_tool()
        .arg("generate")
        .arg(&bad)
        .arg("--out")
        .arg(dir.join("bad.csv"))
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&output.stderr).contains("line 2: unknown command"));
}
