//! The real firmware ELF in simavr with the simulated MPU-6050: what it writes
//! to the sensor, what it prints, how it survives faults, and its budgets.
//! The ELF is the release build of `firmware-avr` (scripts/test.sh builds it).

mod common;

use host_tool::sim::{default_elf, Faults, Simulation};
use std::collections::HashMap;

fn simulate(faults: Faults, seconds: f64) -> Simulation {
    let mut simulation =
        Simulation::new(&default_elf(), common::load("rotations"), faults).unwrap();
    simulation.run_for(seconds, |_| {});
    simulation
}

/// The `label:value` pairs of a Serial Plotter line.
fn fields(line: &str) -> HashMap<&str, &str> {
    line.split(',')
        .filter_map(|pair| pair.split_once(':'))
        .collect()
}

fn data_lines(text: &str) -> Vec<HashMap<&str, &str>> {
    text.lines()
        .filter(|l| l.starts_with("t_ms:"))
        .map(fields)
        .collect()
}

/// How many data lines `text` has from byte `from` on.
fn lines_from(text: &str, from: usize) -> usize {
    data_lines(&text[from..]).len()
}

/// The time of the first of `lines` after `after_ms`, ms: when the lines
/// resumed after a fault that ended then.
fn first_line_after(lines: &[HashMap<&str, &str>], after_ms: i64) -> i64 {
    lines
        .iter()
        .map(|l| number(l, "t_ms"))
        .find(|&t| t > after_ms)
        .unwrap_or_else(|| panic!("no line after {after_ms} ms"))
}

fn number(fields: &HashMap<&str, &str>, key: &str) -> i64 {
    fields[key]
        .parse()
        .unwrap_or_else(|_| panic!("{key} in {fields:?}"))
}

#[test]
fn the_banner_tells_version_configuration_and_ram() {
    let simulation = simulate(Faults::default(), 0.5);
    let text = simulation.output_text();
    assert!(
        text.starts_with("firmware: imu-fusion firmware-avr "),
        "{text}"
    );
    assert!(
        text.contains("config: rate 200 Hz, dlpf 3, gyro +-250 dps, accel +-2 g"),
        "{text}"
    );
    assert!(text.contains("sensor: MPU-6050 ready"), "{text}");
    assert!(!text.contains("error"), "{text}");
}

#[test]
fn the_sensor_is_reset_woken_and_configured_as_intended() {
    let simulation = simulate(Faults::default(), 0.5);
    let sensor = simulation.sensor();
    let writes: Vec<(u8, u8)> = sensor
        .activity()
        .writes
        .iter()
        .map(|&(_, r, v)| (r, v))
        .collect();
    assert_eq!(
        writes,
        [
            (0x6B, 0x80),
            (0x6B, 0x01),
            (0x19, 4),
            (0x1A, 3),
            (0x1B, 0x00),
            (0x1C, 0x00),
            (0x37, 0x00),
            (0x38, 0x01)
        ],
        "reset, wake on the PLL, 200 Hz, DLPF 44 Hz, ±250 °/s, ±2 g, INT pulse, data-ready"
    );
    assert!(!sensor.is_asleep());
    assert_eq!(sensor.sample_rate_hz(), 200.0);
}

#[test]
fn every_sample_is_read_at_200_hz_for_a_minute() {
    let simulation = simulate(Faults::default(), 60.0);
    let activity = simulation.sensor().activity().clone();
    println!(
        "60 s at 200 Hz: {} samples made, {} read, {} overwritten",
        activity.samples_made, activity.samples_read, activity.samples_overwritten
    );
    assert!(activity.samples_made >= 11_900, "{activity:?}");
    assert_eq!(activity.samples_overwritten, 0, "a sample was missed");
    assert!(
        activity.samples_made - activity.samples_read <= 3,
        "all but the first (its pulse shows INT is wired) and one or two in flight: {activity:?}"
    );
    let text = simulation.output_text();
    assert!(
        !text.contains("error"),
        "a healthy sensor raises nothing:\n{text}"
    );
    let lines = data_lines(&text);
    let last = lines.last().unwrap();
    assert_eq!(number(last, "missed"), 0);
    // Lines at 20 Hz: one per ten samples, 50 ms apart.
    let times: Vec<i64> = lines.iter().map(|l| number(l, "t_ms")).collect();
    assert!(
        times.windows(2).all(|w| (w[1] - w[0] - 50).abs() <= 1),
        "{times:?}"
    );
    assert_eq!(simulation.resets(), 0);
}

#[test]
fn printed_readings_are_exactly_the_samples_the_sensor_served() {
    let simulation = simulate(Faults::default(), 3.0);
    let text = simulation.output_text();
    let sensor = simulation.sensor();
    let served = sensor.served();
    let lines = data_lines(&text);
    assert!(lines.len() >= 50);
    for line in lines {
        let n = number(&line, "n") as usize;
        let raw = mpu6050::RawSample::from_burst(&served[n - 1].bytes);
        let printed = ["ax", "ay", "az", "gx", "gy", "gz"].map(|k| number(&line, k) as i16);
        assert_eq!(printed[..3], raw.accel_lsb, "sample {n}");
        assert_eq!(printed[3..], raw.gyro_lsb, "sample {n}");
        assert_eq!(number(&line, "temp") as i16, raw.temperature_lsb);
    }
}

#[test]
fn an_absent_sensor_is_reported_every_second_without_a_hang() {
    let simulation = simulate(
        Faults {
            absent: true,
            ..Faults::default()
        },
        3.5,
    );
    let text = simulation.output_text();
    let errors = text
        .lines()
        .filter(|l| l.starts_with("error: no sensor at 0x68"))
        .count();
    assert_eq!(errors, 4, "at 0, 1, 2 and 3 s:\n{text}");
    assert_eq!(simulation.resets(), 0);
}

#[test]
fn a_sensor_that_vanishes_is_reported_and_picked_up_again() {
    let simulation = simulate(
        Faults {
            vanish: Some((2.0, 3.0)),
            ..Faults::default()
        },
        5.0,
    );
    let text = simulation.output_text();
    let lost = text.find("error: sensor sends no samples").expect(&text);
    let back = text[lost..]
        .find("sensor: MPU-6050 ready")
        .expect("it comes back")
        + lost;
    assert!(lines_from(&text, back) > 20, "lines resume:\n{text}");
    let lines = data_lines(&text);
    let resumed = first_line_after(&lines, 3000);
    assert!(resumed < 4200, "resumed at {resumed} ms");
    assert_eq!(simulation.resets(), 0);
}

#[test]
fn all_ones_data_is_refused_and_sampling_resumes() {
    let simulation = simulate(
        Faults {
            ones: Some((1.0, 1.5)),
            ..Faults::default()
        },
        4.0,
    );
    let text = simulation.output_text();
    assert!(
        text.contains("error: sensor returns only 0xFF; paused"),
        "{text}"
    );
    let after = text.rfind("error").unwrap();
    assert!(lines_from(&text, after) > 20, "{text}");
    assert!(data_lines(&text)
        .iter()
        .all(|l| number(l, "ax") != -1 || number(l, "gz") != -1));
}

#[test]
fn frozen_readings_are_reported_and_sampling_resumes_when_they_live_again() {
    let simulation = simulate(
        Faults {
            frozen: Some((3.0, 6.0)),
            ..Faults::default()
        },
        10.0,
    );
    let text = simulation.output_text();
    let frozen = text
        .find("error: sensor readings frozen (the same for 0.25 s); restarting it")
        .expect(&text);
    // The same readings line after line for a quarter of a second at most
    // (a line every 50 ms): the firmware stops sending them, restarts the
    // sensor and does so again while it stays frozen.
    let mut lines = data_lines(&text);
    lines.retain(|l| l.contains_key("missed")); // not the line cut off at the end
    let readings = |l: &HashMap<&str, &str>| {
        ["ax", "ay", "az", "gx", "gy", "gz", "temp"].map(|key| number(l, key))
    };
    let mut longest_ms = 0;
    let mut run_start = 0;
    for i in 1..lines.len() {
        // A run ends with new readings, or with a pause in the lines.
        let gap_ms = number(&lines[i], "t_ms") - number(&lines[i - 1], "t_ms");
        if readings(&lines[i]) != readings(&lines[i - 1]) || gap_ms > 100 {
            run_start = i;
        }
        longest_ms = longest_ms.max(number(&lines[i], "t_ms") - number(&lines[run_start], "t_ms"));
    }
    assert!(
        longest_ms <= 300,
        "frozen lines for {longest_ms} ms:\n{text}"
    );
    // Paused meanwhile: a second between restarts, where 20 lines a second
    // would have come.
    let while_frozen = lines
        .iter()
        .filter(|l| (3400..6000).contains(&number(l, "t_ms")))
        .count();
    assert!(
        while_frozen <= 20,
        "{while_frozen} lines while frozen:\n{text}"
    );
    // Back once the readings live again, with a note, and no error after it.
    let last_error = text.rfind("error:").unwrap();
    assert!(last_error >= frozen);
    let back = text[last_error..].find("sensor: MPU-6050 ready").unwrap() + last_error;
    assert!(lines_from(&text, back) > 40, "lines resume:\n{text}");
    // Within the retry period (1 s) and a detection after the fault ends.
    let resumed = first_line_after(&lines, 6000);
    assert!(resumed < 7400, "resumed at {resumed} ms");
    assert_eq!(simulation.resets(), 0);
}

#[test]
fn a_clone_is_accepted_with_a_warning() {
    let simulation = simulate(
        Faults {
            who_am_i: Some(0x70),
            ..Faults::default()
        },
        1.0,
    );
    let text = simulation.output_text();
    assert!(text.contains("warning: WHO_AM_I 0x70 is a clone"), "{text}");
    assert!(data_lines(&text).len() > 10);
    let stranger = simulate(
        Faults {
            who_am_i: Some(0x12),
            ..Faults::default()
        },
        1.5,
    );
    assert!(stranger
        .output_text()
        .contains("error: WHO_AM_I 0x12 is no MPU-6050; retrying"));
}

#[test]
fn keys_pause_resume_and_show_status_and_help() {
    let mut simulation = simulate(Faults::default(), 1.0);
    simulation.send(b"E");
    simulation.run_for(0.05, |_| {});
    let paused_at = simulation.output().len();
    simulation.run_for(1.0, |_| {});
    assert_eq!(simulation.output().len(), paused_at, "E stops the lines");
    assert!(simulation
        .output_text()
        .ends_with("lines: paused (E resumes)\r\n"));
    simulation.send(b"e?");
    simulation.run_for(0.5, |_| {});
    let text = simulation.output_text();
    let tail = &text[paused_at..];
    assert!(tail.starts_with("lines: resumed\r\n"), "{tail}");
    assert!(tail.contains("keys: B status"), "{tail}");
    assert!(data_lines(tail).len() >= 8, "E again resumes:\n{tail}");
    simulation.send(b"B");
    simulation.run_for(0.2, |_| {});
    assert_eq!(
        simulation
            .output_text()
            .matches("imu-fusion firmware-avr")
            .count(),
        2
    );
}

/// The series the Arduino IDE 2's Serial Plotter makes of `text`, by its
/// parser (arduino-serial-plotter-webapp, `msgAggregatorWorker.ts`): a line
/// with a `:` after its first character is split at runs of commas, tabs
/// and spaces, and each `label:value` part with both sides non-empty names
/// a series; any other line is split the same way and each non-empty part
/// is an unlabelled series, numbered by its place in the split (`value 1`,
/// `value 2`, …), even a word.
fn plotter_series(text: &str) -> std::collections::BTreeSet<String> {
    let mut series = std::collections::BTreeSet::new();
    for line in text.lines() {
        let parts = line
            .split([',', ' ', '\t'])
            .fold(Vec::new(), |mut parts: Vec<&str>, part| {
                // A run of separators is one split: drop the empties between.
                if !part.is_empty() || parts.is_empty() {
                    parts.push(part);
                }
                parts
            });
        if line.find(':').is_some_and(|at| at > 0) {
            for part in parts {
                let mut halves = part.split(':');
                if let (Some(label), Some(value)) = (halves.next(), halves.next()) {
                    if !label.trim().is_empty() && !value.trim().is_empty() {
                        series.insert(label.trim().to_string());
                    }
                }
            }
        } else {
            for (i, part) in parts.iter().enumerate() {
                if !part.is_empty() {
                    series.insert(format!("value {}", i + 1));
                }
            }
        }
    }
    series
}

#[test]
fn the_plotter_view_draws_the_seven_readings_and_the_banner_draws_nothing() {
    let mut simulation = simulate(Faults::default(), 0.5);
    let text = simulation.output_text();
    let banner = &text[..text.find("t_ms:").unwrap()];
    assert!(
        plotter_series(banner).is_empty(),
        "the banner's lines are comments to the plotter: {:?}\n{banner}",
        plotter_series(banner)
    );
    simulation.send(b"P");
    simulation.run_for(1.0, |_| {});
    let text = simulation.output_text();
    let on = text.find("plotter: on").expect(&text);
    // From the line after the confirmation: the readings alone, as numbers.
    let view = &text[on..];
    let view = &view[view.find('\n').unwrap() + 1..view.rfind('\n').unwrap() + 1];
    let readings = ["ax", "ay", "az", "gx", "gy", "gz", "temp"];
    let expected: std::collections::BTreeSet<String> =
        readings.iter().map(|r| r.to_string()).collect();
    assert_eq!(plotter_series(view), expected, "{view}");
    assert!(view.lines().count() >= 18, "20 lines a second:\n{view}");
    for line in view.lines() {
        let fields = fields(line);
        assert_eq!(fields.len(), readings.len(), "{line}");
        for reading in readings {
            number(&fields, reading);
        }
    }
    // Unknown keys are named, even ':', without drawing a series.
    simulation.send(b"q:");
    simulation.run_for(0.3, |_| {});
    let text = simulation.output_text();
    let after_on = &text[on..text.rfind('\n').unwrap() + 1];
    assert!(
        after_on.contains("error: unknown key 'q' (? for help)"),
        "{after_on}"
    );
    assert!(
        after_on.contains("error: unknown key : (? for help)"),
        "{after_on}"
    );
    assert_eq!(plotter_series(after_on), expected, "{after_on}");
    // P again: full lines.
    let before_off = text.len();
    simulation.send(b"P");
    simulation.run_for(0.3, |_| {});
    let tail = simulation.output_text()[before_off..].to_string();
    assert!(tail.contains("plotter: off, full lines"), "{tail}");
    assert!(
        data_lines(&tail).iter().any(|l| l.contains_key("t_ms")),
        "{tail}"
    );
}

#[test]
fn flash_and_ram_stay_within_budget() {
    // Flash from the ELF's sections (avr-size); RAM from the firmware itself:
    // static data from the linker, stack peak from the paint (status view).
    let output = std::process::Command::new("avr-size")
        .arg(default_elf())
        .output()
        .expect("avr-size (binutils-avr)");
    let table = String::from_utf8(output.stdout).unwrap();
    let sizes: Vec<u64> = table
        .lines()
        .nth(1)
        .unwrap()
        .split_whitespace()
        .take(3)
        .map(|v| v.parse().unwrap())
        .collect();
    let flash = sizes[0] + sizes[1];
    let mut simulation = simulate(Faults::default(), 2.0);
    simulation.send(b"B");
    simulation.run_for(0.3, |_| {});
    let text = simulation.output_text();
    let ram = text.lines().rfind(|l| l.starts_with("ram: ")).unwrap();
    let numbers: Vec<u64> = ram
        .split(|c: char| !c.is_ascii_digit())
        .filter(|s| !s.is_empty())
        .map(|s| s.parse().unwrap())
        .collect();
    let (static_ram, stack) = (numbers[0], numbers[1]);
    println!(
        "flash {flash} B (text {} + data {}), static RAM {static_ram} B, stack peak {stack} B",
        sizes[0], sizes[1]
    );
    assert!(flash <= 28 * 1024, "flash {flash} B");
    assert_eq!(
        static_ram,
        sizes[1] + sizes[2],
        "the firmware's static RAM is .data + .bss"
    );
    assert!(static_ram + stack <= 1536, "RAM {static_ram} + {stack} B");
}

#[test]
fn binary_mode_sends_every_sample_as_a_checked_frame() {
    use protocol::{Decoder, Message};
    let mut simulation = simulate(Faults::default(), 1.0);
    simulation.send(b"X");
    simulation.run_for(3.0, |_| {});
    let output = simulation.output().to_vec();
    // Text has no zero byte; the firmware ends it with one, then frames follow.
    let start = output
        .iter()
        .position(|&b| b == 0)
        .expect("the switch to binary")
        + 1;
    let mut decoder = Decoder::new();
    let mut frames = Vec::new();
    decoder.feed(&output[start..], |result| {
        frames.push(result.expect("every frame passes its CRC"))
    });
    let stats = decoder.stats();
    assert_eq!(
        (stats.dropped, stats.crc_errors, stats.malformed),
        (0, 0, 0),
        "{stats:?}"
    );
    let Message::DeviceInfo(info) = frames[0].message else {
        panic!("device info first: {:?}", frames[0])
    };
    assert_eq!(
        (
            info.who_am_i,
            info.sample_rate_hz,
            info.gyro_full_scale_dps,
            info.accel_full_scale_g
        ),
        (0x68, 200, 250, 2)
    );
    let raws: Vec<protocol::RawFrame> = frames[1..]
        .iter()
        .map(|f| match f.message {
            Message::Raw(raw) => raw,
            other => panic!("{other:?}"),
        })
        .collect();
    assert!(
        raws.len() >= 590,
        "all samples of 3 s at 200 Hz: {}",
        raws.len()
    );
    // Every sample, in order, exactly as the sensor served it.
    let sensor = simulation.sensor();
    let served = sensor.served();
    // Align on the first frame's sample (the newest ones may still be queued).
    let as_raw = |s: &host_tool::sim::ServedSample| {
        let r = mpu6050::RawSample::from_burst(&s.bytes);
        (r.accel_lsb, r.temperature_lsb, r.gyro_lsb)
    };
    let first = served
        .iter()
        .position(|s| as_raw(s) == (raws[0].accel_lsb, raws[0].temperature_lsb, raws[0].gyro_lsb))
        .expect("the first frame is a served sample");
    assert!(served.len() - first >= raws.len() && served.len() - first - raws.len() <= 8);
    for (raw, sample) in raws.iter().zip(&served[first..]) {
        let expected = mpu6050::RawSample::from_burst(&sample.bytes);
        assert_eq!(
            (raw.accel_lsb, raw.temperature_lsb, raw.gyro_lsb),
            (
                expected.accel_lsb,
                expected.temperature_lsb,
                expected.gyro_lsb
            )
        );
    }
    let bad: Vec<u32> = raws
        .windows(2)
        .map(|w| w[1].t_us.wrapping_sub(w[0].t_us))
        .filter(|d| (*d as i64 - 5000).abs() >= 200)
        .collect();
    assert!(bad.is_empty(), "5 ms apart: {bad:?}");
}

/// After `keys` select `rate_hz`, a minute in which no sample is missed and
/// lines still come 20 times a second.
fn every_sample_is_read_for_a_minute_at(keys: &[u8], rate_hz: u32) {
    let mut simulation = simulate(Faults::default(), 0.5);
    simulation.send(keys);
    simulation.run_for(0.5, |_| {});
    assert_eq!(simulation.sensor().sample_rate_hz(), f64::from(rate_hz));
    let before = simulation.sensor().activity().clone();
    simulation.run_for(60.0, |_| {});
    let after = simulation.sensor().activity().clone();
    let made = after.samples_made - before.samples_made;
    let read = after.samples_read - before.samples_read;
    let overwritten = after.samples_overwritten - before.samples_overwritten;
    println!("60 s at {rate_hz} Hz: {made} samples made, {read} read, {overwritten} overwritten");
    assert!(made >= u64::from(rate_hz) * 60 - 50, "{made}");
    assert_eq!(overwritten, 0, "a sample was missed");
    assert!(made.abs_diff(read) <= 2);
    let text = simulation.output_text();
    assert!(
        text.contains(&format!("config: rate {rate_hz} Hz")),
        "{text}"
    );
    let lines = data_lines(&text);
    let per_line = i64::from(rate_hz / 20);
    let recent: Vec<i64> = lines
        .iter()
        .rev()
        .take(10)
        .map(|l| number(l, "n"))
        .collect();
    assert!(
        recent.windows(2).all(|w| w[0] - w[1] == per_line),
        "{recent:?}"
    );
}

#[test]
fn every_sample_is_read_at_500_hz_for_a_minute() {
    every_sample_is_read_for_a_minute_at(b"+", 500); // 200 → 500 Hz
}

/// Switches to 1 Mbaud, `rate_keys` steps the rate up from 200 Hz to
/// `rate_hz`, then checks that 3 s of binary frames hold every sample.
fn every_sample_streams_in_binary_at_1_mbaud(rate_keys: &[u8], rate_hz: usize) {
    use protocol::{Decoder, Message};
    let mut simulation = simulate(Faults::default(), 0.5);
    simulation.send(rate_keys);
    simulation.send(b"1");
    simulation.run_for(0.2, |_| {});
    assert!(simulation
        .output_text()
        .contains("serial: now 1000000 baud"));
    simulation.send(b"X");
    simulation.run_for(0.1, |_| {});
    let offset = simulation.output().len();
    simulation.run_for(3.0, |_| {});
    // From the first frame boundary on (the offset may fall inside a frame).
    let output = &simulation.output()[offset..];
    let start = output.iter().position(|&b| b == 0).unwrap() + 1;
    let mut decoder = Decoder::new();
    let mut raw = 0;
    decoder.feed(&output[start..], |frame| {
        if let Ok(frame) = frame {
            raw += usize::from(matches!(frame.message, Message::Raw(_)));
        }
    });
    let stats = decoder.stats();
    println!("3 s at {rate_hz} Hz, 1 Mbaud: {raw} raw frames, {stats:?}");
    assert!(raw >= 3 * rate_hz - 5, "{raw}");
    assert_eq!((stats.dropped, stats.crc_errors), (0, 0), "{stats:?}");
}

#[test]
fn at_1_mbaud_every_sample_of_500_hz_streams_in_binary() {
    every_sample_streams_in_binary_at_1_mbaud(b"+", 500);
}

#[test]
fn at_1_mbaud_every_sample_of_1_khz_streams_in_binary() {
    every_sample_streams_in_binary_at_1_mbaud(b"++", 1000);
}

#[test]
fn every_sample_is_read_at_1_khz_for_a_minute() {
    every_sample_is_read_for_a_minute_at(b"++", 1000); // 200 → 500 → 1000 Hz
}

#[test]
fn cargo_run_without_a_board_runs_the_firmware_in_the_simulator() {
    // What `cargo run --release` in firmware-avr runs (its runner), told
    // that no board is there: it never flashes one from a test.
    let runner = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../firmware-avr/flash-or-simulate.sh");
    let output = std::process::Command::new(&runner)
        .arg(default_elf())
        .env("IMU_FUSION_PORT", "none")
        .env("HOST_TOOL", env!("CARGO_BIN_EXE_host-tool"))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&output.stdout);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{stderr}");
    assert!(stderr.contains("in the simulator instead"), "{stderr}");
    assert!(
        stdout.starts_with("firmware: imu-fusion firmware-avr"),
        "{stdout}"
    );
    assert!(data_lines(&stdout).len() >= 190, "10 s of lines at 20 Hz");
    assert!(stderr.contains("10.0 s simulated"), "{stderr}");
    // A bench is never flashed or run as if it were the firmware.
    let bench = default_elf().with_file_name("pipeline-bench.elf");
    let output = std::process::Command::new(&runner)
        .arg(bench)
        .env("IMU_FUSION_PORT", "none")
        .output()
        .unwrap();
    assert!(!output.status.success());
    assert!(String::from_utf8_lossy(&output.stderr).contains("is not the firmware"));
}
