//! The `host-tool` binary as a user runs it.

mod common;

use std::os::unix::fs::FileTypeExt;
use std::path::{Path, PathBuf};
use std::process::Command;

fn host_tool() -> Command {
    Command::new(env!("CARGO_BIN_EXE_host-tool"))
}

/// A folder `name` in this run's scratch folder.
fn scratch(name: &str) -> PathBuf {
    let dir = common::scratch_dir("cli").join(name);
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

#[test]
fn values_beyond_the_full_scale_are_counted_and_clamped_as_the_sensor_would() {
    let dir = scratch("full-scale");
    let input = dir.join("spike.csv");
    let mut text = String::from("t,gx,gy,gz,ax,ay,az\n");
    for i in 0..400 {
        // Level and still, with one absurd reading after calibration.
        let ax = if i == 300 { "1e30" } else { "0" };
        text.push_str(&format!("{:.3},0,0,0,{ax},0,1\n", f64::from(i) * 0.005));
    }
    write(&input, &text);
    let out = dir.join("out.csv");
    let output = host_tool()
        .arg("replay")
        .arg(&input)
        .args(["--mode", "accel", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{stderr}");
    assert!(
        stderr.contains("values beyond the sensor's full scale (±250 °/s, ±16 g): 1;"),
        "{stderr}"
    );
    // Clamped to +16 g, the spike tilts one accelerometer estimate (as a
    // saturated sensor would) and nothing after it.
    let rows: Vec<Vec<f64>> = std::fs::read_to_string(&out)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').take(3).map(|v| v.parse().unwrap()).collect())
        .collect();
    let pitch = |row: usize| rows[row][2].abs();
    assert!(pitch(300) > 80.0, "{}", pitch(300));
    assert!(pitch(301) < 0.5 && pitch(399) < 0.5);

    // An ordinary fixture says nothing.
    let output = replay(&common::fixtures_dir().join("rotations.csv"), &out);
    assert!(!String::from_utf8_lossy(&output.stderr).contains("beyond"));
}

#[test]
fn replay_never_writes_over_its_input_a_device_or_a_symlink() {
    let dir = scratch("outputs");
    let input = dir.join("in.csv");
    std::fs::copy(common::fixtures_dir().join("stationary.csv"), &input).unwrap();
    let original = std::fs::read(&input).unwrap();
    let link = dir.join("link.csv");
    let _ = std::fs::remove_file(&link);
    std::os::unix::fs::symlink(&input, &link).unwrap();
    let hard_link = dir.join("hard.csv");
    let _ = std::fs::remove_file(&hard_link);
    std::fs::hard_link(&input, &hard_link).unwrap();
    // A special file of our own, not /dev/null: should the check regress,
    // a test run as root must not replace a device.
    let fifo = dir.join("fifo");
    let _ = std::fs::remove_file(&fifo);
    let fifo_name = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
    // SAFETY: a NUL-terminated path.
    assert_eq!(unsafe { libc::mkfifo(fifo_name.as_ptr(), 0o600) }, 0);
    for (out, why) in [
        (input.clone(), "is also the input"),
        (dir.join(".").join("in.csv"), "is also the input"),
        (hard_link.clone(), "is also the input"),
        (link.clone(), "not a regular file"),
        (fifo.clone(), "not a regular file"),
        (dir.clone(), "not a regular file"),
    ] {
        let output = replay(&input, &out);
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(!output.status.success(), "{}", out.display());
        assert!(stderr.contains(why), "{}: {stderr}", out.display());
    }
    assert_eq!(std::fs::read(&input).unwrap(), original);
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    assert!(std::fs::symlink_metadata(&fifo)
        .unwrap()
        .file_type()
        .is_fifo());
}

#[test]
fn plots_are_drawn_with_every_panel_and_estimate_in_png_and_svg() {
    let dir = scratch("plots");
    let png = dir.join("rotations.png");
    let said = run_ok(
        host_tool()
            .arg("plot")
            .arg(common::fixtures_dir().join("rotations.csv"))
            .args(["--mode", "kalman", "--mode", "cf1", "--out"])
            .arg(&png),
    );
    assert!(said.contains("kalman, cf1, truth plotted"), "{said}");
    let image = image::open(&png).unwrap().to_rgb8();
    assert_eq!(image.dimensions(), host_tool::plot::SIZE);
    // Not blank: the white page, the black text and grid, and the lines of
    // three estimates in their own colours.
    // Lines in strong colours (not the greys of text and grid), three of
    // them drawn at length: the two estimates and the truth.
    let mut strong: std::collections::HashMap<[u8; 3], usize> = std::collections::HashMap::new();
    for p in image.pixels() {
        let [r, g, b] = p.0;
        if r.max(g).max(b) - r.min(g).min(b) > 120 {
            *strong.entry(p.0).or_default() += 1;
        }
    }
    let drawn = strong.values().filter(|&&n| n > 1_000).count();
    assert!(drawn >= 3, "{drawn} colours drawn at length");
    let white = image.pixels().filter(|p| p.0 == [255, 255, 255]).count();
    assert!(white > image.pixels().len() / 2, "mostly page");
    // Each of the five panels holds ink.
    let band = image.height() / 5;
    for panel in 0..5 {
        let inked = (panel * band..(panel + 1) * band)
            .flat_map(|y| (0..image.width()).map(move |x| (x, y)))
            .filter(|&(x, y)| image.get_pixel(x, y).0 != [255, 255, 255])
            .count();
        assert!(inked > 10_000, "panel {panel}: {inked} pixels drawn");
    }

    // SVG from a replay's output, with its panels named.
    let replayed = dir.join("translation-kalman.csv");
    run_ok(
        host_tool()
            .arg("replay")
            .arg(common::fixtures_dir().join("translation.csv"))
            .arg("--out")
            .arg(&replayed),
    );
    let svg = dir.join("translation.svg");
    let said = run_ok(
        host_tool()
            .arg("plot")
            .arg(&replayed)
            .arg("--out")
            .arg(&svg),
    );
    assert!(said.contains("translation-kalman plotted"), "{said}");
    let text = std::fs::read_to_string(&svg).unwrap();
    for caption in [
        "roll, °",
        "pitch, °",
        "yaw, °",
        "displacement (world axes), m",
        "direction of travel",
    ] {
        assert!(text.contains(caption), "{caption}");
    }
    // A data line has far more points than a legend's sample.
    let long_lines = text
        .split("<polyline")
        .skip(1)
        .filter(|line| {
            line.split("points=\"")
                .nth(1)
                .is_some_and(|p| p.split(' ').count() > 100)
        })
        .count();
    assert!(long_lines >= 5, "a line in every panel: {long_lines}");

    // A name that is neither, and a file that is neither, are refused.
    let output = host_tool()
        .arg("plot")
        .arg(&replayed)
        .arg("--out")
        .arg(dir.join("plot.gif"))
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&output.stderr).contains("must end in .png or .svg"));
    write(&dir.join("junk.csv"), "no header here\n");
    let output = host_tool()
        .arg("plot")
        .arg(dir.join("junk.csv"))
        .arg("--out")
        .arg(dir.join("junk.png"))
        .output()
        .unwrap();
    assert!(!output.status.success());
    assert!(!dir.join("junk.png").exists());
}

#[test]
fn the_report_is_the_drift_a_replay_shows_in_text_markdown_and_json() {
    let dir = scratch("report");
    let fixture = common::fixtures_dir().join("stationary.csv");
    let json: serde_json::Value = serde_json::from_str(&run_ok(
        host_tool().arg("report").arg(&fixture).arg("--json"),
    ))
    .unwrap();
    assert_eq!(json["window_s"], serde_json::json!([1.0, 61.0]));
    let kalman = json["rows"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["name"] == "kalman")
        .unwrap()
        .clone();
    // Independently: the replay's angles 1 s and 61 s after the 5 s
    // calibration.
    let replayed = dir.join("kalman.csv");
    run_ok(
        host_tool()
            .arg("replay")
            .arg(&fixture)
            .args(["--mode", "kalman", "--out"])
            .arg(&replayed),
    );
    let rows: Vec<Vec<f64>> = std::fs::read_to_string(&replayed)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').take(14).map(|v| v.parse().unwrap()).collect())
        .collect();
    let at = |t: f64| rows.iter().find(|r| r[0] >= t - 1e-9).unwrap();
    let (a, b) = (at(6.0), at(66.0));
    for (key, column) in [("roll_deg", 1), ("pitch_deg", 2), ("yaw_deg", 3)] {
        let expected = (b[column] - a[column]).abs();
        let reported = kalman[key].as_f64().unwrap();
        assert!(
            (reported - expected).abs() < 0.01,
            "{key}: {reported} vs {expected}"
        );
    }
    let displacement = (11..14).map(|c| (b[c] - a[c]).powi(2)).sum::<f64>().sqrt();
    assert!((kalman["displacement_m"].as_f64().unwrap() - displacement).abs() < 1e-3);
    // The same numbers as a terminal table and in Markdown.
    let text = run_ok(host_tool().arg("report").arg(&fixture));
    let markdown = run_ok(host_tool().arg("report").arg(&fixture).arg("--markdown"));
    let yaw = format!("{:.3}", kalman["yaw_deg"].as_f64().unwrap());
    assert!(
        text.lines()
            .any(|l| l.starts_with("kalman") && l.contains(&yaw)),
        "{text}"
    );
    assert!(
        markdown.contains("| kalman | ") && markdown.contains(&yaw),
        "{markdown}"
    );
    assert!(markdown.lines().nth(1).unwrap().starts_with("|---|"));
}

#[test]
fn long_work_shows_a_progress_bar_on_a_terminal_and_nothing_when_piped() {
    use serialport::SerialPort;
    use std::io::Read;
    let dir = scratch("progress");
    let input = common::fixtures_dir().join("stationary.csv"); // 36,001 rows
    let (mut master, slave) = serialport::TTYPort::pair().unwrap();
    let terminal = std::fs::OpenOptions::new()
        .write(true)
        .open(slave.name().unwrap())
        .unwrap();
    let status = host_tool()
        .arg("replay")
        .arg(&input)
        .arg("--out")
        .arg(dir.join("on-terminal.csv"))
        .stderr(terminal)
        .status()
        .unwrap();
    assert!(status.success());
    master
        .set_timeout(std::time::Duration::from_millis(200))
        .unwrap();
    let mut shown = Vec::new();
    let mut buffer = [0u8; 4096];
    while let Ok(n) = master.read(&mut buffer) {
        if n == 0 {
            break;
        }
        shown.extend_from_slice(&buffer[..n]);
    }
    let shown = String::from_utf8_lossy(&shown);
    assert!(
        shown.contains("replay [") && shown.contains('%'),
        "{shown:?}"
    );
    drop(slave);
    // Piped: only what a log wants.
    let piped = replay(&input, &dir.join("piped.csv"));
    assert!(piped.status.success());
    assert!(
        piped.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&piped.stderr)
    );
}

#[test]
fn a_report_window_must_be_a_span() {
    for window in ["5,1", "-1,3", "nan,2", "1"] {
        let output = host_tool()
            .arg("report")
            .arg(common::fixtures_dir().join("stationary.csv"))
            .arg(format!("--window={window}"))
            .output()
            .unwrap();
        assert!(!output.status.success(), "{window}");
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(stderr.contains("--window"), "{window}: {stderr}");
    }
}

#[test]
fn a_level_calibration_keeps_the_accelerometer_offsets_out_of_the_displacement() {
    // rotations.csv only turns (true displacement 0) and starts flat; its
    // simulated accelerometer reads 0.02 g too much on y. Calibrated for
    // the gyroscope alone, that offset turns into the world with the board
    // and integrates to about a metre; calibrated as level, to centimetres.
    let fixture = common::load("rotations");
    let largest = |level: bool| {
        let series = host_tool::plot::from_fixture(
            &fixture,
            &[host_tool::replay::Mode::Complementary1],
            level,
        );
        series[0]
            .displacement_m
            .iter()
            .flatten()
            .fold(0.0f64, |m, d| m.max(d.abs()))
    };
    let (gyro_only, level) = (largest(false), largest(true));
    println!("largest displacement: {gyro_only:.3} m gyro-only, {level:.3} m level");
    assert!(gyro_only > 0.5, "{gyro_only} m");
    assert!(level < 0.05, "{level} m");
    // And plot takes the same option.
    let png = scratch("level").join("rotations-level.png");
    let said = run_ok(
        host_tool()
            .arg("plot")
            .arg(common::fixtures_dir().join("rotations.csv"))
            .args(["--mode", "cf1", "--level", "--out"])
            .arg(&png),
    );
    assert!(said.contains("cf1, truth plotted"), "{said}");
}
