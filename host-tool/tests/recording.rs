//! Recording to MCAP: in-process from the simulated firmware's frames (with
//! corruption injected), the schemas against Foxglove's rules, and end to end
//! through a pseudo-terminal with the real binaries: signals, a recorder
//! killed mid-run and its file recovered, a silent port, refused overwrites.

mod common;

use fusion::{EstimatorKind, Float, Pipeline, PipelineConfig, Reading};
use host_tool::record::Recorder;
use host_tool::sim::{default_elf, Faults, Simulation};
use mcap::read::Options;
use mcap::MessageStream;
use protocol::{Decoder, Message};
use serialport::SerialPort;
use std::collections::BTreeMap;
use std::io::{BufRead, BufReader, Cursor};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

/// The firmware's bytes after it switched to binary, `seconds` of them.
fn binary_stream(seconds: f64) -> Vec<u8> {
    let mut simulation =
        Simulation::new(&default_elf(), common::load("rotations"), Faults::default()).unwrap();
    simulation.run_for(0.5, |_| {});
    simulation.send(b"X");
    let start = simulation.output().len();
    simulation.run_for(seconds, |_| {});
    simulation.output()[start..].to_vec()
}

/// Messages per topic, and the schema name of each topic.
fn read_back(
    bytes: &[u8],
    options: enumset::EnumSet<Options>,
) -> (BTreeMap<String, Vec<mcap::Message<'static>>>, usize) {
    let mut topics: BTreeMap<String, Vec<mcap::Message<'static>>> = BTreeMap::new();
    let mut errors = 0;
    for message in MessageStream::new_with_options(bytes, options).unwrap() {
        match message {
            Ok(m) => topics.entry(m.channel.topic.clone()).or_default().push(m),
            Err(_) => {
                errors += 1;
                break;
            }
        }
    }
    (topics, errors)
}

fn schema_name(messages: &[mcap::Message<'static>]) -> String {
    messages[0]
        .channel
        .schema
        .as_ref()
        .map(|s| s.name.clone())
        .unwrap_or_default()
}

fn json(message: &mcap::Message<'_>) -> serde_json::Value {
    serde_json::from_slice(&message.data).unwrap()
}

#[test]
fn frames_become_foxglove_messages_with_monotonic_device_times() {
    // Long enough for the host estimators to finish their 5 s calibration.
    let stream = binary_stream(6.5);
    let path = scratch("in-process.mcap");
    let mut recorder = Recorder::new(std::io::BufWriter::new(
        std::fs::File::create(&path).unwrap(),
    ))
    .unwrap();
    let mut decoder = Decoder::new();
    let mut raw_frames = Vec::new();
    decoder.feed(&stream, |frame| {
        let frame = frame.expect("an undamaged stream decodes whole");
        if let Message::Raw(raw) = frame.message {
            raw_frames.push(raw);
        }
        recorder.record(&frame).unwrap();
    });
    assert_eq!(decoder.stats().dropped, 0);
    let counts = recorder.finish().unwrap();
    assert_eq!(counts.raw as usize, raw_frames.len());
    assert_eq!(counts.device_info, 1);
    let bytes = std::fs::read(&path).unwrap();
    let (topics, errors) = read_back(&bytes, enumset::EnumSet::empty());
    assert_eq!(errors, 0);
    let raw = &topics["/imu/raw"];
    assert_eq!(raw.len(), raw_frames.len());
    assert_eq!(schema_name(raw), "imu_fusion.RawImu");
    for (message, frame) in raw.iter().zip(&raw_frames) {
        let value = json(message);
        assert_eq!(value["t_us"], frame.t_us);
        assert_eq!(value["accel_lsb"]["z"], frame.accel_lsb[2]);
        assert!(
            (value["accel_g"]["z"].as_f64().unwrap() - f64::from(frame.accel_lsb[2]) / 16384.0)
                .abs()
                < 1e-6
        );
    }
    assert!(raw.windows(2).all(|w| w[1].log_time - w[0].log_time
        == u64::from(
            json(&w[1])["t_us"].as_u64().unwrap() as u32
                - json(&w[0])["t_us"].as_u64().unwrap() as u32
        ) * 1000));
    for estimator in ["kalman", "cf1", "cf2", "quat"] {
        let orientation = &topics[&format!("/host/orientation/{estimator}")];
        assert_eq!(schema_name(orientation), "foxglove.FrameTransform");
        let first = json(&orientation[0]);
        assert_eq!(first["parent_frame_id"], "world");
        let q = &first["rotation"];
        let norm: f64 = ["x", "y", "z", "w"]
            .iter()
            .map(|k| q[k].as_f64().unwrap().powi(2))
            .sum();
        assert!((norm - 1.0).abs() < 1e-4);
    }
    // What the recorder fused equals a replay of the same raw samples
    // through the host pipelines (Kalman, cf1, cf2, quat, with the noise
    // gate).
    for (estimator, name) in [
        (EstimatorKind::Kalman, "kalman"),
        (EstimatorKind::Complementary1, "cf1"),
        (EstimatorKind::Complementary2, "cf2"),
        (EstimatorKind::Quaternion, "quat"),
    ] {
        let config = host_tool::record::host_pipeline_config(estimator, PipelineConfig::default());
        let mut pipeline: Pipeline<Float> = Pipeline::new(config);
        let replayed: Vec<_> = raw_frames
            .iter()
            .map(|raw| {
                pipeline.update(Reading {
                    t_us: raw.t_us,
                    gyro: raw.gyro_lsb,
                    accel: raw.accel_lsb,
                });
                pipeline.output()
            })
            .filter(|out| !out.calibrating)
            .collect();
        let orientation = &topics[&format!("/host/orientation/{name}")];
        assert_eq!(orientation.len(), replayed.len(), "{name}");
        assert!(!replayed.is_empty());
        let number = |value: &serde_json::Value| value.as_f64().unwrap() as f32;
        for (message, out) in orientation.iter().zip(&replayed) {
            let q = &json(message)["rotation"];
            let recorded = ["w", "x", "y", "z"].map(|k| number(&q[k]));
            let o = out.orientation;
            assert_eq!(recorded, [o.w, o.x, o.y, o.z], "{name}");
        }
        if estimator == EstimatorKind::Kalman {
            let fused = &topics["/host/fused"];
            assert_eq!(fused.len(), replayed.len());
            for (message, out) in fused.iter().zip(&replayed) {
                let value = json(message);
                let e = out.euler();
                let angles = ["roll_deg", "pitch_deg", "yaw_deg"].map(|k| number(&value[k]));
                assert_eq!(angles, [e.roll, e.pitch, e.yaw]);
                let displacement = ["x", "y", "z"].map(|k| number(&value["displacement_m"][k]));
                assert_eq!(displacement, out.displacement_m.to_array());
                assert_eq!(value["direction"], out.direction.label());
                assert_eq!(value["estimator"], "kalman");
                assert_eq!(value["flags"]["noise_gate"], true);
                assert_eq!(value["flags"]["median"], false);
            }
        }
    }
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let device = mcap::read::metadata(&bytes, &summary.metadata_indexes[0]).unwrap();
    assert_eq!(device.name, "device");
    assert_eq!(device.metadata["sample_rate_hz"], "200");
    assert_eq!(device.metadata["who_am_i"], "0x68");
}

#[test]
fn fused_frames_from_the_device_become_plottable_messages_and_transforms() {
    use protocol::FusedFrame;
    // The frames a board that fuses sends, through the wire format.
    let frames: Vec<FusedFrame> = (0..50)
        .map(|i| FusedFrame {
            t_us: 1_000_000 + 5_000 * i,
            estimator: EstimatorKind::Kalman,
            flags: protocol::flags::SUBTRACT_AVERAGE,
            // A turn about z: (cos, 0, 0, sin) of i·0.01 rad.
            quaternion_q30: {
                let half = f64::from(i) * 0.005;
                let scale = f64::from(1u32 << 30);
                [
                    (half.cos() * scale) as i32,
                    0,
                    0,
                    (half.sin() * scale) as i32,
                ]
            },
            euler_mdeg: [-1_500, 250, (i * 573) as i32],
            velocity_um_s: [0, 1_000, -2],
            displacement_um: [i as i32, 0, -7],
            direction: 3,
        })
        .collect();
    let mut wire = Vec::new();
    for (sequence, frame) in frames.iter().enumerate() {
        let mut out = [0u8; protocol::MAX_FRAME];
        let len = Message::Fused(*frame).encode(sequence as u16, &mut out);
        wire.extend_from_slice(&out[..len]);
    }
    let path = scratch("device-fused.mcap");
    let mut recorder = Recorder::new(std::io::BufWriter::new(
        std::fs::File::create(&path).unwrap(),
    ))
    .unwrap();
    Decoder::new().feed(&wire, |frame| recorder.record(&frame.unwrap()).unwrap());
    assert_eq!(recorder.finish().unwrap().fused, frames.len() as u64);
    let bytes = std::fs::read(&path).unwrap();
    let (topics, errors) = read_back(&bytes, enumset::EnumSet::empty());
    assert_eq!(errors, 0);
    let fused = &topics["/device/fused"];
    let orientation = &topics["/device/orientation"];
    assert_eq!(
        (fused.len(), orientation.len()),
        (frames.len(), frames.len())
    );
    assert_eq!(schema_name(orientation), "foxglove.FrameTransform");
    for ((message, transform), frame) in fused.iter().zip(orientation).zip(&frames) {
        let value = json(message);
        assert_eq!(value["t_us"], frame.t_us);
        assert_eq!(value["estimator"], "kalman");
        assert_eq!(value["flags"]["subtract_average"], true);
        assert_eq!(value["flags"]["calibrating"], false);
        assert_eq!(value["roll_deg"], -1.5);
        assert_eq!(value["yaw_deg"], f64::from(frame.euler_mdeg[2]) / 1000.0);
        assert_eq!(value["velocity_mps"]["y"], 0.001);
        assert_eq!(value["displacement_m"]["z"], -7e-6);
        assert_eq!(value["direction"], "+y");
        let t = json(transform);
        assert_eq!(t["child_frame_id"], "device_kalman");
        assert_eq!(
            t["translation"]["x"],
            f64::from(frame.displacement_um[0]) / 1e6
        );
        assert_eq!(t["translation"]["z"], -7e-6);
        let q = frame.quaternion_q30.map(|c| c as f32 / (1u32 << 30) as f32);
        let recorded = ["w", "x", "y", "z"].map(|k| t["rotation"][k].as_f64().unwrap() as f32);
        assert_eq!(recorded, q);
        assert_eq!(message.log_time, transform.log_time);
    }
    assert!(fused
        .windows(2)
        .all(|w| w[1].log_time - w[0].log_time == 5_000_000));
}

#[test]
fn corrupted_bytes_are_never_recorded_and_losses_are_counted_exactly() {
    let stream = binary_stream(1.0);
    // Split into frames; damage every 7th one (a flipped bit or a lost byte)
    // and drop every 11th entirely.
    // Whole frames only: the last may still have been on the wire.
    let frames: Vec<&[u8]> = stream
        .split_inclusive(|&b| b == 0)
        .filter(|f| f.ends_with(&[0]))
        .collect();
    let mut damaged = Vec::new();
    let mut intact = 0u64;
    let mut lost = 0u64;
    let mut lost_since_intact = 0u64;
    let mut counted = 0u64;
    for (i, frame) in frames.iter().enumerate().skip(1) {
        let mut frame = frame.to_vec();
        if i % 11 == 0 {
            lost += 1;
            lost_since_intact += 1;
            continue;
        }
        if i % 7 == 0 {
            let at = i % (frame.len() - 1);
            if i % 2 == 0 {
                frame[at] ^= 0x10;
            } else {
                frame.remove(at);
            }
            lost += 1;
            lost_since_intact += 1;
        } else {
            intact += 1;
            if intact > 1 {
                counted += lost_since_intact;
            }
            lost_since_intact = 0;
        }
        damaged.extend_from_slice(&frame);
    }
    let mut decoder = Decoder::new();
    let mut recorder = Recorder::new(Cursor::new(Vec::new())).unwrap();
    decoder.feed(&damaged, |frame| {
        if let Ok(frame) = frame {
            recorder.record(&frame).unwrap();
        }
    });
    let stats = decoder.stats();
    println!(
        "{} frames: {intact} intact, {lost} lost or damaged; decoder {stats:?}",
        frames.len() - 1
    );
    assert_eq!(stats.frames, intact, "every intact frame and nothing else");
    assert_eq!(
        stats.dropped, counted,
        "losses between recorded frames, exactly"
    );
    let counts = recorder.counts();
    assert_eq!(counts.raw + counts.device_info, intact);
}

/// `name` in this run's scratch folder.
fn scratch(name: &str) -> PathBuf {
    common::scratch_dir("recording").join(name)
}

/// The scratch path `name`, with nothing at it.
fn fresh_scratch(name: &str) -> PathBuf {
    let out = scratch(name);
    let _ = std::fs::remove_file(&out);
    out
}

/// A serial port where nothing answers (the wrong device, or a board at
/// another baud rate): one end of a pseudo-terminal pair, the other end
/// returned, to be held open and silent while the port is used.
fn silent_port() -> (serialport::TTYPort, String) {
    let (master, slave) = serialport::TTYPort::pair().unwrap();
    let port = slave.name().unwrap();
    (master, port)
}

/// `host-tool sim --pty` in the background, and the pseudo-terminal's path.
fn simulated_board(seconds: f64) -> (Child, String) {
    simulated_board_replaying(&common::fixtures_dir().join("rotations.csv"), seconds)
}

/// `host-tool sim --pty` on `fixture` in the background, and the pty's path.
fn simulated_board_replaying(fixture: &Path, seconds: f64) -> (Child, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_host-tool"))
        .args(["sim", "--pty", "--seconds", &seconds.to_string()])
        .arg(fixture)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let path = line
        .strip_prefix("pty: ")
        .expect("sim prints its pty")
        .trim()
        .to_string();
    (child, path)
}

fn record(port: &str, out: &Path, duration: Option<f64>) -> Child {
    let mut command = Command::new(env!("CARGO_BIN_EXE_host-tool"));
    command.args(["record", "--port", port, "--out"]).arg(out);
    if let Some(d) = duration {
        command.args(["--duration", &d.to_string()]);
    }
    command
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap()
}

#[test]
fn a_board_on_a_pseudo_terminal_is_recorded_end_to_end() {
    let (mut board, port) = simulated_board(6.0);
    std::thread::sleep(Duration::from_millis(300));
    let out = scratch("pty.mcap");
    let recorder = record(&port, &out, Some(3.0)).wait_with_output().unwrap();
    let summary = String::from_utf8_lossy(&recorder.stdout);
    println!("{summary}");
    assert!(recorder.status.success());
    assert!(
        summary.contains("0 frames dropped, 0 CRC errors"),
        "{summary}"
    );
    let _ = board.kill();
    let _ = board.wait();
    let bytes = std::fs::read(&out).unwrap();
    let (topics, errors) = read_back(&bytes, enumset::EnumSet::empty());
    assert_eq!(errors, 0, "a finished file reads whole");
    // What the real binary wrote, against Foxglove's rules too.
    assert_foxglove_readable(&topics);
    let raw = &topics["/imu/raw"];
    assert!(
        (560..=640).contains(&raw.len()),
        "3 s at 200 Hz in real time: {}",
        raw.len()
    );
    assert!(raw.windows(2).all(|w| w[1].log_time > w[0].log_time));
    assert!(
        summary.contains(&format!("{} raw samples", raw.len())),
        "{summary}"
    );
}

fn nanoseconds_now() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_nanos() as u64
}

/// Raw samples of a recording, with no sample missing between the first and
/// the last (the simulated board sends every one at 200 Hz; the device clock
/// puts them 5 ms apart to a few µs).
fn contiguous_raw_samples(topics: &BTreeMap<String, Vec<mcap::Message<'static>>>) -> usize {
    contiguous_raw_samples_every(topics, 5_000)
}

/// Raw samples of a recording, `interval_us` apart with none missing.
fn contiguous_raw_samples_every(
    topics: &BTreeMap<String, Vec<mcap::Message<'static>>>,
    interval_us: u32,
) -> usize {
    let raw = &topics["/imu/raw"];
    let t_us: Vec<u32> = raw
        .iter()
        .map(|m| json(m)["t_us"].as_u64().unwrap() as u32)
        .collect();
    let gaps: Vec<_> = t_us
        .windows(2)
        .enumerate()
        .filter(|(_, w)| w[1].wrapping_sub(w[0]).abs_diff(interval_us) > 10)
        .collect();
    assert!(gaps.is_empty(), "samples missing in between: {gaps:?}");
    raw.len()
}

#[test]
fn a_killed_recorder_leaves_a_file_that_recover_makes_whole() {
    let (mut board, port) = simulated_board(8.0);
    std::thread::sleep(Duration::from_millis(300));
    let out = fresh_scratch("killed.mcap");
    let mut recorder = record(&port, &out, None);
    std::thread::sleep(Duration::from_millis(3500));
    recorder.kill().unwrap(); // SIGKILL: no chance to finish the file
    let killed_at_ns = nanoseconds_now();
    recorder.wait().unwrap();
    let _ = board.kill();
    let _ = board.wait();
    let bytes = std::fs::read(&out).unwrap();
    assert!(
        !matches!(mcap::Summary::read(&bytes), Ok(Some(_))),
        "an indexed reader finds no summary in what was left"
    );
    let (left, _) = read_back(&bytes, Options::IgnoreEndMagic.into());
    let readable = left.get("/imu/raw").map_or(0, Vec::len);

    let recovered_path = scratch("recovered.mcap");
    let _ = std::fs::remove_file(&recovered_path);
    let recover = Command::new(env!("CARGO_BIN_EXE_host-tool"))
        .arg("recover")
        .arg(&out)
        .arg("--out")
        .arg(&recovered_path)
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&recover.stdout);
    assert!(recover.status.success(), "{said}");
    let recovered = std::fs::read(&recovered_path).unwrap();
    let (topics, errors) = read_back(&recovered, enumset::EnumSet::empty());
    assert_eq!(errors, 0, "the recovered file reads whole, magic to magic");
    let summary = mcap::Summary::read(&recovered).unwrap().expect("indexed");
    let total: usize = topics.values().map(Vec::len).sum();
    assert_eq!(summary.stats.unwrap().message_count, total as u64);
    assert!(said.contains(&format!("{total} messages")), "{said}");
    assert_eq!(
        summary.metadata_indexes.len(),
        1,
        "the device info came back"
    );
    let raw = contiguous_raw_samples(&topics);
    assert_eq!(raw, readable, "every complete chunk, and only those");
    let last_ns = topics["/imu/raw"].last().unwrap().log_time;
    let lost_s = killed_at_ns.saturating_sub(last_ns) as f64 / 1e9;
    println!("killed after 3.5 s: {raw} raw samples recovered, the last {lost_s:.2} s lost");
    assert!(raw >= 400, "{raw} samples of ~700");
    assert!(
        lost_s <= 1.3,
        "at most about the last second is lost: {lost_s:.2} s"
    );
}

/// Ends a recording with `signal` and checks that the file was finished.
fn a_signal_finishes_the_file(signal: i32, name: &str) {
    let (mut board, port) = simulated_board(6.0);
    std::thread::sleep(Duration::from_millis(300));
    let out = fresh_scratch(&format!("{name}.mcap"));
    let recorder = record(&port, &out, None);
    std::thread::sleep(Duration::from_millis(2000));
    // SAFETY: sending a signal to our own child process.
    unsafe { libc::kill(recorder.id() as i32, signal) };
    let output = recorder.wait_with_output().unwrap();
    assert!(output.status.success(), "{name}: {:?}", output.status);
    let _ = board.kill();
    let _ = board.wait();
    let summary = String::from_utf8_lossy(&output.stdout);
    assert!(summary.contains("stopped: interrupted"), "{summary}");
    let bytes = std::fs::read(&out).unwrap();
    let (topics, errors) = read_back(&bytes, enumset::EnumSet::empty());
    assert_eq!(errors, 0, "{name}");
    assert!(topics["/imu/raw"].len() > 300, "{name}");
    assert!(
        mcap::Summary::read(&bytes).unwrap().is_some(),
        "{name}: the summary was written"
    );
}

#[test]
fn ctrl_c_finishes_the_file_properly() {
    a_signal_finishes_the_file(libc::SIGINT, "sigint");
}

#[test]
fn sigterm_finishes_the_file_properly() {
    a_signal_finishes_the_file(libc::SIGTERM, "sigterm");
}

#[test]
fn sighup_finishes_the_file_properly() {
    a_signal_finishes_the_file(libc::SIGHUP, "sighup");
}

/// `host-tool record` with `args`, its stdout and stderr captured.
fn record_with(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_host-tool"))
        .arg("record")
        .args(args)
        .output()
        .unwrap()
}

/// `host-tool record` with `args` on a [`silent_port`], into the fresh
/// scratch file `name`: its output, the port and the file.
fn record_on_a_silent_port(name: &str, args: &[&str]) -> (std::process::Output, String, PathBuf) {
    let (_quiet_master, port) = silent_port();
    let out = fresh_scratch(name);
    let output = {
        let mut all = vec!["--port", port.as_str()];
        all.extend_from_slice(args);
        all.extend(["--out", out.to_str().unwrap()]);
        record_with(&all)
    };
    (output, port, out)
}

#[test]
fn a_silent_port_is_warned_about_and_the_stop_is_explained() {
    let (output, port, out) = record_on_a_silent_port("silent.mcap", &["--duration", "3"]);
    let stderr = String::from_utf8_lossy(&output.stderr);
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(output.status.success(), "{stderr}");
    assert!(
        stderr.contains(&format!("no frames from {port} for 2 s at 115200 baud")),
        "{stderr}"
    );
    assert!(stdout.contains("0 raw samples"), "{stdout}");
    assert!(
        stdout.contains("stopped: the duration was reached"),
        "{stdout}"
    );
    let (topics, errors) = read_back(&std::fs::read(&out).unwrap(), enumset::EnumSet::empty());
    assert_eq!(errors, 0);
    assert!(json(&topics["/log"][0])["message"]
        .as_str()
        .unwrap()
        .contains("no frames"));
}

#[test]
fn every_recording_of_a_running_board_has_its_device_info_and_the_delay_counts_down() {
    let (mut board, port) = simulated_board(12.0);
    std::thread::sleep(Duration::from_millis(300));
    // The first recorder is killed: the board goes on sending frames.
    let first = scratch("first.mcap");
    let _ = std::fs::remove_file(&first);
    let mut killed = record(&port, &first, None);
    std::thread::sleep(Duration::from_millis(1500));
    killed.kill().unwrap();
    killed.wait().unwrap();
    let second = scratch("second.mcap");
    let _ = std::fs::remove_file(&second);
    let started = std::time::Instant::now();
    let output = record_with(&[
        "--port",
        &port,
        "--delay",
        "1",
        "--duration",
        "2",
        "--out",
        second.to_str().unwrap(),
    ]);
    let took = started.elapsed().as_secs_f64();
    let _ = board.kill();
    let _ = board.wait();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{stderr}");
    assert!(stderr.contains("starting in 1 s"), "{stderr}");
    assert!(
        took >= 3.0,
        "the delay comes before the duration: {took:.1} s"
    );
    let bytes = std::fs::read(&second).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    assert!(!summary.metadata_indexes.is_empty(), "device info recorded");
    let (topics, _) = read_back(&bytes, enumset::EnumSet::empty());
    let raw = contiguous_raw_samples(&topics);
    assert!(
        (340..=440).contains(&raw),
        "2 s at 200 Hz, after the delay: {raw}"
    );
}

#[test]
fn an_existing_recording_is_never_overwritten_without_force() {
    let out = scratch("precious.mcap");
    std::fs::write(&out, b"an earlier recording").unwrap();
    let (_master, port) = silent_port();
    let path = out.to_str().unwrap();
    let output = record_with(&["--port", &port, "--duration", "1", "--out", path]);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!output.status.success());
    assert!(
        stderr.contains("exists; refusing to overwrite it (--force replaces it)"),
        "{stderr}"
    );
    assert_eq!(std::fs::read(&out).unwrap(), b"an earlier recording");
    let output = record_with(&["--port", &port, "--duration", "1", "--force", "--out", path]);
    assert!(output.status.success());
    assert!(mcap::Summary::read(&std::fs::read(&out).unwrap())
        .unwrap()
        .is_some());
    // --force replaces it only once the countdown is over: interrupted
    // before, the earlier recording stays.
    let kept = std::fs::read(&out).unwrap();
    let interrupted = Command::new(env!("CARGO_BIN_EXE_host-tool"))
        .args([
            "record", "--port", &port, "--force", "--delay", "5", "--out", path,
        ])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(1000));
    // SAFETY: sending SIGINT to our own child process.
    unsafe { libc::kill(interrupted.id() as i32, libc::SIGINT) };
    let output = interrupted.wait_with_output().unwrap();
    assert!(String::from_utf8_lossy(&output.stderr).contains("nothing written"));
    assert_eq!(std::fs::read(&out).unwrap(), kept);
    // recover refuses to write over its input, or over a special file.
    let fifo = scratch("a-fifo");
    let _ = std::fs::remove_file(&fifo);
    let fifo_name = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
    // SAFETY: a NUL-terminated path.
    assert_eq!(unsafe { libc::mkfifo(fifo_name.as_ptr(), 0o600) }, 0);
    for target in [path, fifo.to_str().unwrap()] {
        let output = Command::new(env!("CARGO_BIN_EXE_host-tool"))
            .args(["recover", path, "--force", "--out", target])
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(!output.status.success(), "{target}");
        assert!(stderr.contains("refusing"), "{stderr}");
    }
    // Nor does it leave half an output when the input is no recording.
    let garbage = scratch("garbage.mcap");
    std::fs::write(&garbage, b"not a recording at all").unwrap();
    let never = scratch("never-written.mcap");
    let _ = std::fs::remove_file(&never);
    let output = Command::new(env!("CARGO_BIN_EXE_host-tool"))
        .arg("recover")
        .arg(&garbage)
        .arg("--out")
        .arg(&never)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!output.status.success());
    assert!(stderr.contains("not an MCAP file"), "{stderr}");
    assert!(!never.exists());
}

#[test]
fn a_simulated_board_left_unread_keeps_running() {
    // Nobody opens the terminal for 30 s: the user is still typing the
    // picocom command.
    let output = Command::new(env!("CARGO_BIN_EXE_host-tool"))
        .args(["sim", "--pty", "--seconds", "31"])
        .arg(common::fixtures_dir().join("rotations.csv"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{stderr}");
    assert!(stderr.contains("31.0 s simulated"), "{stderr}");
    assert!(!stderr.contains("error"), "{stderr}");
}

#[test]
fn a_port_that_cannot_be_opened_says_why() {
    let output = Command::new(env!("CARGO_BIN_EXE_host-tool"))
        .args(["record", "--port", "/dev/does-not-exist", "--out"])
        .arg(scratch("never.mcap"))
        .output()
        .unwrap();
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("cannot open /dev/does-not-exist"),
        "{stderr}"
    );
}

#[test]
fn a_port_that_disappears_ends_the_recording_cleanly() {
    let (mut board, port) = simulated_board(30.0);
    std::thread::sleep(Duration::from_millis(300));
    let out = scratch("vanished.mcap");
    let recorder = Command::new(env!("CARGO_BIN_EXE_host-tool"))
        .args(["record", "--port", &port, "--out"])
        .arg(&out)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(2000));
    board.kill().unwrap(); // the board is unplugged
    board.wait().unwrap();
    let output = recorder.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{stderr}");
    assert!(stderr.contains("went away"), "{stderr}");
    let bytes = std::fs::read(&out).unwrap();
    let (topics, errors) = read_back(&bytes, enumset::EnumSet::empty());
    assert_eq!(errors, 0, "the file was finished");
    assert!(topics["/imu/raw"].len() > 250);
    let log = &topics["/log"];
    assert!(log.iter().any(|line| json(line)["message"]
        .as_str()
        .unwrap()
        .contains("went away")));
}

/// Why `schema` would be refused by Foxglove's JSON-schema parser, which
/// needs a `type` on every property (or a `oneOf` of numeric constants, an
/// enumeration), knows only `base64` as a string's encoding, and reads
/// arrays of primitives or objects. `at` names the field.
fn foxglove_schema_errors(schema: &serde_json::Value, at: &str, errors: &mut Vec<String>) {
    use serde_json::Value;
    if let Some(alternatives) = schema.get("oneOf") {
        let numeric = alternatives
            .as_array()
            .is_some_and(|a| a.iter().all(|alt| alt["const"].is_number()));
        if !numeric {
            errors.push(format!(
                "{at}: oneOf alternatives must be numeric constants"
            ));
        }
        return;
    }
    match schema.get("type").and_then(Value::as_str) {
        Some("boolean" | "number" | "integer") => {}
        Some("string") => {
            if let Some(encoding) = schema.get("contentEncoding") {
                if encoding != "base64" {
                    errors.push(format!("{at}: unknown contentEncoding {encoding}"));
                }
            }
            if let Some(values) = schema.get("enum") {
                if !values
                    .as_array()
                    .is_some_and(|v| !v.is_empty() && v.iter().all(Value::is_string))
                {
                    errors.push(format!("{at}: a string enum must list strings"));
                }
            }
        }
        Some("object") => match schema.get("properties").and_then(Value::as_object) {
            Some(properties) if !properties.is_empty() => {
                for (name, property) in properties {
                    foxglove_schema_errors(property, &format!("{at}.{name}"), errors);
                }
            }
            _ => errors.push(format!("{at}: an object needs its properties")),
        },
        Some("array") => match schema.get("items") {
            Some(items) if items["type"] != "array" => {
                foxglove_schema_errors(items, &format!("{at}[]"), errors)
            }
            _ => errors.push(format!("{at}: an array needs items that are not arrays")),
        },
        other => errors.push(format!("{at}: unsupported or missing type {other:?}")),
    }
}

/// Checks every channel's schema against Foxglove's rules and every
/// message against its schema (exactly the declared fields, each of its
/// declared type, enumerations included); the schemas by name.
fn assert_foxglove_readable(
    topics: &BTreeMap<String, Vec<mcap::Message<'static>>>,
) -> BTreeMap<String, serde_json::Value> {
    fn conforms(value: &serde_json::Value, schema: &serde_json::Value) -> bool {
        match schema["type"].as_str() {
            Some("object") => {
                let properties = schema["properties"].as_object().unwrap();
                value.as_object().is_some_and(|fields| {
                    fields.len() == properties.len()
                        && properties
                            .iter()
                            .all(|(k, s)| fields.get(k).is_some_and(|v| conforms(v, s)))
                })
            }
            Some("integer") => value.is_i64() || value.is_u64(),
            Some("number") => value.is_number(),
            Some("boolean") => value.is_boolean(),
            Some("string") => {
                value.is_string()
                    && schema["enum"]
                        .as_array()
                        .is_none_or(|allowed| allowed.contains(value))
            }
            _ => false,
        }
    }
    let mut schemas = BTreeMap::new();
    for messages in topics.values() {
        let schema = messages[0].channel.schema.as_ref().unwrap();
        assert_eq!(schema.encoding, "jsonschema");
        assert_eq!(messages[0].channel.message_encoding, "json");
        let value: serde_json::Value = serde_json::from_slice(&schema.data).unwrap();
        schemas.insert(schema.name.clone(), value);
    }
    for (name, schema) in &schemas {
        let mut errors = Vec::new();
        foxglove_schema_errors(schema, name, &mut errors);
        assert!(errors.is_empty(), "{errors:?}");
    }
    for (topic, messages) in topics {
        let schema = &schemas[&schema_name(messages)];
        for message in messages {
            let value = json(message);
            assert!(conforms(&value, schema), "{topic}: {value}");
        }
    }
    schemas
}

#[test]
fn the_schema_checker_refuses_what_foxglove_refuses() {
    let mut errors = Vec::new();
    let untyped = serde_json::json!({"type": "object", "properties": {"a": {}, "b": {"type": "string", "contentEncoding": "hex"}, "c": {"type": ["number", "null"]}}});
    foxglove_schema_errors(&untyped, "t", &mut errors);
    assert_eq!(errors.len(), 3, "{errors:?}");
}

/// A recording with a message on every channel: the firmware's frames,
/// fused frames and an event as a fusing board sends them, and a log line.
fn recording_with_every_channel() -> Vec<u8> {
    let mut wire = binary_stream(6.0);
    wire.push(0); // ends the frame that was still on the wire
    let fused = protocol::FusedFrame {
        t_us: 7_000_000,
        estimator: EstimatorKind::Complementary1,
        quaternion_q30: [1 << 30, 0, 0, 0],
        direction: 1,
        ..Default::default()
    };
    let event = protocol::EventFrame {
        t_us: 7_000_100,
        kind: protocol::EventKind::CalibrationDone,
        value: 0,
    };
    let mode = protocol::EventFrame {
        t_us: 7_000_200,
        kind: protocol::EventKind::ModeChanged,
        value: u16::from(EstimatorKind::Kalman.code())
            | u16::from(protocol::flags::SUBTRACT_AVERAGE | protocol::flags::NOISE_GATE) << 8,
    };
    let mut frame = [0u8; protocol::MAX_FRAME];
    for (sequence, message) in [
        Message::Fused(fused),
        Message::Event(event),
        Message::Event(mode),
    ]
    .into_iter()
    .enumerate()
    {
        let len = message.encode(60_000 + sequence as u16, &mut frame);
        wire.extend_from_slice(&frame[..len]);
    }
    let path = scratch("every-channel.mcap");
    let file = std::io::BufWriter::new(std::fs::File::create(&path).unwrap());
    let mut recorder = Recorder::new(file).unwrap();
    Decoder::new().feed(&wire, |frame| {
        if let Ok(frame) = frame {
            recorder.record(&frame).unwrap();
        }
    });
    recorder.log(2, "a line").unwrap();
    recorder.finish().unwrap();
    std::fs::read(&path).unwrap()
}

#[test]
fn every_schema_is_typed_as_foxglove_requires_and_indexed_readers_read_every_message() {
    let bytes = recording_with_every_channel();
    let (topics, errors) = read_back(&bytes, enumset::EnumSet::empty());
    assert_eq!(errors, 0);
    let expected_topics = [
        "/imu/raw",
        "/device/fused",
        "/device/orientation",
        "/host/orientation/kalman",
        "/host/orientation/cf1",
        "/host/orientation/cf2",
        "/host/fused",
        "/events",
        "/log",
    ];
    for topic in expected_topics {
        assert!(topics.contains_key(topic), "no message on {topic}");
    }
    let schemas = assert_foxglove_readable(&topics);
    assert_eq!(schemas.len(), 5, "{:?}", schemas.keys());
    let details: Vec<String> = topics["/events"]
        .iter()
        .map(|m| json(m)["detail"].as_str().unwrap().to_string())
        .collect();
    assert!(
        details.contains(&"estimator kalman; subtract_average, noise_gate".to_string()),
        "{details:?}"
    );
    // The index: the summary's statistics and chunk indexes find every
    // message the linear reader found.
    let total: usize = topics.values().map(Vec::len).sum();
    let summary = mcap::Summary::read(&bytes).unwrap().expect("a summary");
    assert_eq!(summary.stats.as_ref().unwrap().message_count, total as u64);
    let mut indexed = 0;
    for chunk in &summary.chunk_indexes {
        indexed += summary.stream_chunk(&bytes, chunk).unwrap().count();
    }
    assert_eq!(indexed, total);
    // The Python `mcap` package's indexed (seeking) reader, where it is
    // installed (scripts/setup.sh installs it).
    let path = scratch("every-channel-python.mcap");
    std::fs::write(&path, &bytes).unwrap();
    let script = "import sys\n\
        from mcap.reader import make_reader, SeekingReader\n\
        with open(sys.argv[1], 'rb') as f:\n\
        \x20   reader = make_reader(f)\n\
        \x20   assert isinstance(reader, SeekingReader)\n\
        \x20   count = sum(1 for _ in reader.iter_messages())\n\
        \x20   print(count, reader.get_summary().statistics.message_count)\n";
    match Command::new("python3")
        .args(["-c", script])
        .arg(&path)
        .output()
    {
        Ok(out) if out.status.success() => {
            let printed = String::from_utf8_lossy(&out.stdout);
            assert_eq!(printed.trim(), format!("{total} {total}"));
        }
        Ok(out) if String::from_utf8_lossy(&out.stderr).contains("No module named 'mcap'") => {
            eprintln!("the Python mcap package is not installed: its reader was not tried");
        }
        Ok(out) => panic!(
            "python's mcap reader refused the file: {}",
            String::from_utf8_lossy(&out.stderr)
        ),
        Err(e) => eprintln!("no python3 ({e}): the Python mcap reader was not tried"),
    }
}

#[test]
fn the_shipped_foxglove_layout_names_only_what_a_recording_holds() {
    let layout: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(common::fixtures_dir().join("../docs/foxglove-layout.json"))
            .unwrap(),
    )
    .unwrap();
    // Every panel of the mosaic is configured.
    fn panels(node: &serde_json::Value, out: &mut Vec<String>) {
        match node {
            serde_json::Value::String(id) => out.push(id.clone()),
            node => {
                panels(&node["first"], out);
                panels(&node["second"], out);
            }
        }
    }
    let mut ids = Vec::new();
    panels(&layout["layout"], &mut ids);
    let configs = layout["configById"].as_object().unwrap();
    assert_eq!(ids.len(), configs.len());
    assert!(ids.iter().all(|id| configs.contains_key(id)), "{ids:?}");
    assert!(ids.iter().any(|id| id.starts_with("3D!")));

    // Every plotted path is a field of a topic a recording has, and every
    // frame the 3D panel shows is one its transforms name.
    let bytes = recording_with_every_channel();
    let (topics, _) = read_back(&bytes, enumset::EnumSet::empty());
    let mut paths = 0;
    for config in configs.values() {
        for path in config["paths"].as_array().into_iter().flatten() {
            let value = path["value"].as_str().unwrap();
            let (topic, fields) = value.split_once('.').unwrap();
            let message = json(&topics.get(topic).unwrap_or_else(|| panic!("{topic}"))[0]);
            let field = fields.split('.').fold(&message, |v, f| &v[f]);
            assert!(!field.is_null(), "{value} is not in {message}");
            paths += 1;
        }
    }
    assert!(paths >= 14, "{paths}");
    let frames: Vec<String> = topics
        .iter()
        .filter(|(_, m)| schema_name(m) == "foxglove.FrameTransform")
        .flat_map(|(_, m)| {
            m.iter()
                .map(|m| json(m)["child_frame_id"].as_str().unwrap().to_string())
        })
        .collect();
    let shown: Vec<&str> = configs["3D!imu"]["transforms"]
        .as_object()
        .unwrap()
        .keys()
        .map(|k| k.strip_prefix("frame:").unwrap())
        .collect();
    for frame in &frames {
        assert!(
            shown.contains(&frame.as_str()),
            "{frame} is not in the layout"
        );
    }
    for estimator in EstimatorKind::ALL {
        assert!(shown.contains(&host_tool::record::device_frame(estimator).as_str()));
    }
}

#[test]
fn a_board_moved_while_the_host_calibrates_is_told_to_hold_still() {
    // Turned 45° a second after start, inside the host's first window.
    let script = scratch("moved.motion");
    std::fs::write(&script, "seed 3\nrest 1\nrotate z 45 1\nrest 14\n").unwrap();
    let fixture = scratch("moved.csv");
    let generated = Command::new(env!("CARGO_BIN_EXE_host-tool"))
        .arg("generate")
        .arg(&script)
        .arg("--out")
        .arg(&fixture)
        .output()
        .unwrap();
    assert!(generated.status.success());
    let (mut board, port) = simulated_board_replaying(&fixture, 15.0);
    let out = fresh_scratch("moved.mcap");
    let output = record_with(&[
        "--port",
        &port,
        "--duration",
        "12",
        "--out",
        out.to_str().unwrap(),
    ]);
    let _ = board.kill();
    let _ = board.wait();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{stderr}");
    let restarted = stderr
        .find("the board moved while the host estimators calibrated; calibration restarted (restart 1)")
        .unwrap_or_else(|| panic!("{stderr}"));
    let calibrated = stderr
        .find("the host estimators are calibrated")
        .unwrap_or_else(|| panic!("{stderr}"));
    assert!(restarted < calibrated, "{stderr}");
    let (topics, _) = read_back(&std::fs::read(&out).unwrap(), enumset::EnumSet::empty());
    let logged: Vec<String> = topics["/log"]
        .iter()
        .map(|m| json(m)["message"].as_str().unwrap().to_string())
        .collect();
    assert!(
        logged.iter().any(|m| m.contains("hold the board still")),
        "{logged:?}"
    );
    assert!(
        !topics["/host/orientation/kalman"].is_empty(),
        "fused after the second window"
    );
}

#[test]
fn the_board_is_set_to_1_khz_at_1_mbaud_and_recorded_without_a_gap() {
    let (mut board, port) = simulated_board(9.0);
    std::thread::sleep(Duration::from_millis(300));
    let out = fresh_scratch("fast.mcap");
    let output = record_with(&[
        "--port",
        &port,
        "--rate",
        "1000",
        "--baud",
        "1000000",
        "--duration",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    let _ = board.kill();
    let _ = board.wait();
    let stderr = String::from_utf8_lossy(&output.stderr);
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(output.status.success(), "{stderr}");
    assert!(
        stderr.contains("the board samples at 1000 Hz and sends at 1000000 baud; recording"),
        "{stderr}"
    );
    assert!(
        stdout.contains("0 frames dropped, 0 CRC errors"),
        "{stdout}"
    );
    let bytes = std::fs::read(&out).unwrap();
    let (topics, errors) = read_back(&bytes, enumset::EnumSet::empty());
    assert_eq!(errors, 0);
    let raw = contiguous_raw_samples_every(&topics, 1_000);
    assert!((1700..=2200).contains(&raw), "2 s at 1 kHz: {raw}");
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let device = mcap::read::metadata(&bytes, &summary.metadata_indexes[0]).unwrap();
    assert_eq!(device.metadata["sample_rate_hz"], "1000");
}

#[test]
fn a_rate_the_link_cannot_carry_is_refused_with_what_fits() {
    let (_master, port) = silent_port();
    for (args, expected) in [
        (
            vec!["--rate", "500"],
            "500 Hz of raw frames (28 bytes each) needs 14000 B/s; 115200 baud carries 11520 B/s, \
             so at most 370 Hz with room for the rest (--baud 500000 carries it)",
        ),
        (vec!["--rate", "300"], "100, 200, 500 or 1000 Hz, not 300"),
        (
            vec!["--baud", "9600"],
            "115200, 500000 or 1000000 baud, not 9600",
        ),
    ] {
        let out = fresh_scratch("refused.mcap");
        let mut all = vec!["--port", port.as_str(), "--out", out.to_str().unwrap()];
        all.extend(args);
        let output = record_with(&all);
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(!output.status.success());
        assert!(stderr.contains(expected), "{stderr}");
        assert!(!out.exists(), "nothing is written");
    }
}

#[test]
fn a_board_that_never_answers_the_setup_fails_the_run_with_why() {
    let (output, _port, out) = record_on_a_silent_port("never-set-up.mcap", &["--rate", "100"]);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!output.status.success(), "{stderr}");
    assert!(
        stderr.contains(
            "the board could not be set up (after 10 s it sent no device info at 115200 baud)"
        ),
        "{stderr}"
    );
    let (topics, errors) = read_back(&std::fs::read(&out).unwrap(), enumset::EnumSet::empty());
    assert_eq!(errors, 0, "the file is finished, with why in its log");
    assert!(!topics.contains_key("/imu/raw"));
}

#[test]
fn a_closed_terminal_finishes_the_file_properly() {
    use std::os::fd::AsRawFd;
    use std::os::unix::process::CommandExt;
    let (mut board, port) = simulated_board(6.0);
    std::thread::sleep(Duration::from_millis(300));
    let out = fresh_scratch("hangup.mcap");
    // The recorder's own terminal: a pty whose slave is its stdin, stdout,
    // stderr and controlling terminal; closing the master is closing the
    // terminal window.
    let (master, slave) = serialport::TTYPort::pair().unwrap();
    let tty = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .open(slave.name().unwrap())
        .unwrap();
    let fd = tty.as_raw_fd();
    let master_fd = master.as_raw_fd();
    let mut command = Command::new(env!("CARGO_BIN_EXE_host-tool"));
    command.args(["record", "--port", &port, "--out"]).arg(&out);
    // SAFETY: only async-signal-safe calls between fork and exec.
    unsafe {
        command.pre_exec(move || {
            // The child must not hold the master open, or it never closes.
            libc::close(master_fd);
            if libc::setsid() < 0
                || libc::ioctl(fd, libc::TIOCSCTTY, 0) < 0
                || libc::dup2(fd, 0) < 0
                || libc::dup2(fd, 1) < 0
                || libc::dup2(fd, 2) < 0
            {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
    let mut recorder = command.spawn().unwrap();
    drop(tty);
    drop(slave);
    std::thread::sleep(Duration::from_millis(2000));
    drop(master); // the terminal closes: SIGHUP, and every write to it fails
    let status = recorder.wait().unwrap();
    let _ = board.kill();
    let _ = board.wait();
    assert!(status.success(), "{status:?}");
    let bytes = std::fs::read(&out).unwrap();
    let (topics, errors) = read_back(&bytes, enumset::EnumSet::empty());
    assert_eq!(errors, 0);
    assert!(topics["/imu/raw"].len() > 300);
    assert!(mcap::Summary::read(&bytes).unwrap().is_some());
    let logged: Vec<String> = topics["/log"]
        .iter()
        .map(|m| json(m)["message"].as_str().unwrap().to_string())
        .collect();
    assert!(
        logged.iter().any(|m| m.contains("stopped: interrupted")),
        "{logged:?}"
    );
}

#[test]
fn a_recording_exports_to_csv_and_replays_as_its_raw_samples_bit_for_bit() {
    let (mut board, port) = simulated_board(8.0);
    std::thread::sleep(Duration::from_millis(300));
    let recorded = scratch("to-export.mcap");
    let _ = std::fs::remove_file(&recorded);
    let output = record_with(&[
        "--port",
        &port,
        "--duration",
        "6",
        "--out",
        recorded.to_str().unwrap(),
    ]);
    let _ = board.kill();
    let _ = board.wait();
    assert!(output.status.success());
    let (topics, _) = read_back(
        &std::fs::read(&recorded).unwrap(),
        enumset::EnumSet::empty(),
    );
    let raw = &topics["/imu/raw"];

    let folder = scratch("exported");
    let _ = std::fs::remove_dir_all(&folder);
    let host_tool = || Command::new(env!("CARGO_BIN_EXE_host-tool"));
    let export = host_tool()
        .arg("export")
        .arg(&recorded)
        .arg("--out")
        .arg(&folder)
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&export.stdout);
    assert!(
        export.status.success(),
        "{}",
        String::from_utf8_lossy(&export.stderr)
    );
    assert!(said.contains("fixture.csv"), "{said}");
    // A CSV per channel, a line per message under its header.
    for (topic, messages) in &topics {
        let name = host_tool::recording::channel_file_name(topic);
        let text = std::fs::read_to_string(folder.join(&name)).unwrap();
        assert_eq!(text.lines().count(), messages.len() + 1, "{name}");
        assert!(text.starts_with("log_time_ns,"), "{name}");
    }
    let header = std::fs::read_to_string(folder.join("imu_raw.csv")).unwrap();
    assert!(header.lines().next().unwrap().contains("accel_lsb.z"));
    // The fixture reads back as exactly the recorded LSB.
    let fixture = host_tool::fixture::read(&folder.join("fixture.csv")).unwrap();
    assert_eq!(fixture.rows.len(), raw.len());
    let scale = fixture.sensor_scale();
    for (row, message) in fixture.rows.iter().zip(raw) {
        let value = json(message);
        let lsb = |key: &str| ["x", "y", "z"].map(|k| value[key][k].as_i64().unwrap() as i16);
        let read = row.to_raw(scale);
        assert_eq!(
            (read.accel_lsb, read.gyro_lsb),
            (lsb("accel_lsb"), lsb("gyro_lsb"))
        );
    }
    // Replaying the recording is replaying its samples.
    let replayed = |input: &Path, name: &str| {
        let out = scratch(name);
        let run = host_tool()
            .arg("replay")
            .arg(input)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
        std::fs::read_to_string(out).unwrap()
    };
    let from_recording = replayed(&recorded, "from-recording.csv");
    assert_eq!(
        from_recording,
        replayed(&folder.join("fixture.csv"), "from-export.csv")
    );
    assert_eq!(from_recording.lines().count(), raw.len() + 1);
    // The report of the recording: its host estimate's drift, as its
    // messages show it, and the modes' rows as the export's report gives.
    let report = |input: &Path| -> serde_json::Value {
        let run = host_tool()
            .arg("report")
            .arg(input)
            .args(["--json", "--window", "0.2,0.8"])
            .output()
            .unwrap();
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
        serde_json::from_slice(&run.stdout).unwrap()
    };
    let of_recording = report(&recorded);
    let rows = of_recording["rows"].as_array().unwrap();
    let host = rows.iter().find(|r| r["name"] == "host kalman").unwrap();
    let fused = &topics["/host/fused"];
    let start = fused[0].log_time;
    let at = |t: f64| {
        let message = fused
            .iter()
            .find(|m| (m.log_time - start) as f64 / 1e9 >= t - 1e-9)
            .unwrap();
        json(message)
    };
    let (a, b) = (at(0.2), at(0.8));
    for key in ["roll_deg", "pitch_deg", "yaw_deg"] {
        let expected = (b[key].as_f64().unwrap() - a[key].as_f64().unwrap()).abs();
        assert!(
            (host[key].as_f64().unwrap() - expected).abs() < 1e-4,
            "{key}"
        );
    }
    let of_export = report(&folder.join("fixture.csv"));
    let modes: Vec<&serde_json::Value> = rows
        .iter()
        .filter(|r| !r["name"].as_str().unwrap().starts_with("host "))
        .collect();
    let exported: Vec<&serde_json::Value> = of_export["rows"].as_array().unwrap().iter().collect();
    assert_eq!(modes, exported);

    // The recording plots with every host estimate, and a replay of its
    // samples beside them.
    let plotted = host_tool()
        .arg("plot")
        .arg(&recorded)
        .args(["--mode", "kalman", "--out"])
        .arg(scratch("recorded.svg"))
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&plotted.stdout);
    assert!(
        said.contains("host kalman, host cf1, host cf2, kalman plotted"),
        "{said}"
    );
    // --force replaces an earlier export, never a folder that holds the
    // input or anything but CSV files.
    let forced = host_tool()
        .arg("export")
        .arg(&recorded)
        .arg("--force")
        .arg("--out")
        .arg(&folder)
        .output()
        .unwrap();
    assert!(
        forced.status.success(),
        "{}",
        String::from_utf8_lossy(&forced.stderr)
    );
    let holding = scratch("holding-the-input");
    let _ = std::fs::remove_dir_all(&holding);
    std::fs::create_dir_all(&holding).unwrap();
    let inside = holding.join("inside.mcap");
    std::fs::copy(&recorded, &inside).unwrap();
    std::fs::write(holding.join("notes.txt"), "mine").unwrap();
    for (input, expected) in [
        (&inside, "holds the input"),
        (&recorded, "not only an earlier export's CSV files"),
    ] {
        let refused = host_tool()
            .arg("export")
            .arg(input)
            .arg("--force")
            .arg("--out")
            .arg(&holding)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&refused.stderr);
        assert!(!refused.status.success());
        assert!(stderr.contains(expected), "{stderr}");
    }
    assert!(inside.exists() && holding.join("notes.txt").exists());

    // A second export into the same folder is refused, and garbage leaves
    // no folder behind.
    let again = host_tool()
        .arg("export")
        .arg(&recorded)
        .arg("--out")
        .arg(&folder)
        .output()
        .unwrap();
    assert!(!again.status.success());
    assert!(String::from_utf8_lossy(&again.stderr).contains("refusing"));
    let garbage = scratch("garbage-export.mcap");
    std::fs::write(&garbage, b"nothing like a recording").unwrap();
    let nowhere = scratch("never-exported");
    let _ = std::fs::remove_dir_all(&nowhere);
    let refused = host_tool()
        .arg("export")
        .arg(&garbage)
        .arg("--out")
        .arg(&nowhere)
        .output()
        .unwrap();
    assert!(!refused.status.success());
    assert!(String::from_utf8_lossy(&refused.stderr).contains("not an MCAP file"));
    assert!(!nowhere.exists());
}

#[test]
fn the_live_view_serves_the_recording_channels_to_a_foxglove_client() {
    use std::io::BufRead as _;
    use tungstenite::client::IntoClientRequest;
    let (mut board, port) = simulated_board(14.0);
    std::thread::sleep(Duration::from_millis(300));
    let out = fresh_scratch("live.mcap");
    let mut recorder = Command::new(env!("CARGO_BIN_EXE_host-tool"))
        .args([
            "record",
            "--port",
            &port,
            "--duration",
            "9",
            "--live",
            "--live-port",
            "0",
            "--out",
        ])
        .arg(&out)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // The address it prints, then the rest of its stderr drained meanwhile.
    let mut stderr = BufReader::new(recorder.stderr.take().unwrap());
    let mut line = String::new();
    let url = loop {
        line.clear();
        assert!(stderr.read_line(&mut line).unwrap() > 0, "no live address");
        if let Some(at) = line.find("ws://") {
            break line[at..].split_whitespace().next().unwrap().to_string();
        }
    };
    let drain = std::thread::spawn(move || std::io::read_to_string(stderr).unwrap());
    // The Foxglove app's side of the protocol (foxglove.sdk.v1).
    let mut request = url.as_str().into_client_request().unwrap();
    request
        .headers_mut()
        .insert("Sec-WebSocket-Protocol", "foxglove.sdk.v1".parse().unwrap());
    let (mut socket, _) = tungstenite::connect(request).unwrap();
    let mut advertised: BTreeMap<String, (u64, String, String)> = BTreeMap::new();
    while advertised.len() < 9 {
        if let tungstenite::Message::Text(text) = socket.read().unwrap() {
            let value: serde_json::Value = serde_json::from_str(&text).unwrap();
            if value["op"] == "advertise" {
                for channel in value["channels"].as_array().unwrap() {
                    advertised.insert(
                        channel["topic"].as_str().unwrap().to_string(),
                        (
                            channel["id"].as_u64().unwrap(),
                            channel["schemaName"].as_str().unwrap().to_string(),
                            channel["schema"].as_str().unwrap().to_string(),
                        ),
                    );
                    assert_eq!(channel["encoding"], "json");
                    assert_eq!(channel["schemaEncoding"], "jsonschema");
                }
            }
        }
    }
    let subscriptions: Vec<serde_json::Value> = ["/imu/raw", "/host/orientation/kalman"]
        .iter()
        .enumerate()
        .map(|(i, topic)| serde_json::json!({"id": i + 1, "channelId": advertised[*topic].0}))
        .collect();
    let subscribe = serde_json::json!({"op": "subscribe", "subscriptions": subscriptions});
    socket
        .send(tungstenite::Message::Text(subscribe.to_string().into()))
        .unwrap();
    let mut received = [0usize; 2];
    let started = std::time::Instant::now();
    while received[1] < 20 && started.elapsed() < Duration::from_secs(8) {
        if let tungstenite::Message::Binary(data) = socket.read().unwrap() {
            assert_eq!(data[0], 1, "message data");
            let subscription = u32::from_le_bytes(data[1..5].try_into().unwrap());
            let message: serde_json::Value = serde_json::from_slice(&data[13..]).unwrap();
            match subscription {
                1 => assert!(message["accel_lsb"]["z"].is_i64()),
                2 => assert_eq!(message["child_frame_id"], "host_kalman"),
                other => panic!("subscription {other}"),
            }
            received[subscription as usize - 1] += 1;
        }
    }
    println!(
        "live: {} raw samples, {} Kalman transforms",
        received[0], received[1]
    );
    assert!(received[0] > 200, "raw samples arrive live: {received:?}");
    assert!(
        received[1] >= 20,
        "host transforms arrive once calibrated: {received:?}"
    );
    drop(socket);
    let status = recorder.wait().unwrap();
    let _ = board.kill();
    let _ = board.wait();
    let log = drain.join().unwrap();
    assert!(status.success(), "{log}");
    // The same channels and schemas as the file.
    let bytes = std::fs::read(&out).unwrap();
    let (topics, errors) = read_back(&bytes, enumset::EnumSet::empty());
    assert_eq!(errors, 0);
    for (topic, messages) in &topics {
        let schema = messages[0].channel.schema.as_ref().unwrap();
        let (_, name, text) = &advertised[topic];
        assert_eq!(name, &schema.name, "{topic}");
        assert_eq!(text.as_bytes(), &schema.data[..], "{topic}");
    }
}

#[test]
fn a_replayed_recording_is_compared_with_the_devices_fused_frames_and_written_beside_them() {
    use host_tool::replay::{Mode, ReplayOptions};
    // The raw samples of the simulated board, recorded in-process.
    let mut stream = binary_stream(7.0);
    stream.push(0);
    let raw_only = scratch("raw-only.mcap");
    let mut recorder = Recorder::new(std::io::BufWriter::new(
        std::fs::File::create(&raw_only).unwrap(),
    ))
    .unwrap();
    let mut frames = Vec::new();
    Decoder::new().feed(&stream, |frame| {
        if let Ok(frame) = frame {
            recorder.record(&frame).unwrap();
            frames.push(frame.message);
        }
    });
    recorder.finish().unwrap();
    // What a fusing board would send: the host's own fixed-point Kalman of
    // those samples, one frame of them 2.5° off in yaw.
    let recording = host_tool::recording::read(&std::fs::read(&raw_only).unwrap()).unwrap();
    let fixture = recording.raw_fixture("raw-only").unwrap();
    let outputs = host_tool::replay::run(&fixture, &ReplayOptions::new(Mode::Kalman));
    let raw_t_us: Vec<u32> = frames
        .iter()
        .filter_map(|m| match m {
            Message::Raw(raw) => Some(raw.t_us),
            _ => None,
        })
        .collect();
    let mut wire = Vec::new();
    let mut sequence = 0u16;
    let mut encode = |message: &Message, wire: &mut Vec<u8>| {
        let mut frame = [0u8; protocol::MAX_FRAME];
        let len = message.encode(sequence, &mut frame);
        sequence = sequence.wrapping_add(1);
        wire.extend_from_slice(&frame[..len]);
    };
    let mut fused_frames = 0;
    let mut raw_index = 0;
    for message in &frames {
        encode(message, &mut wire);
        let Message::Raw(raw) = message else { continue };
        assert_eq!(raw.t_us, raw_t_us[raw_index]);
        let out = &outputs[raw_index];
        raw_index += 1;
        if out.calibrating {
            continue;
        }
        let e = out.euler();
        let mut euler_mdeg =
            [e.roll, e.pitch, e.yaw].map(|a| (f64::from(a) * 1000.0).round() as i32);
        if fused_frames == 100 {
            euler_mdeg[2] += 2_500;
        }
        let q = out.orientation;
        let q30 = |c: f32| (f64::from(c) * f64::from(1u32 << 30)) as i32;
        encode(
            &Message::Fused(protocol::FusedFrame {
                t_us: raw.t_us,
                estimator: EstimatorKind::Kalman,
                flags: protocol::flags::SUBTRACT_AVERAGE,
                quaternion_q30: [q30(q.w), q30(q.x), q30(q.y), q30(q.z)],
                euler_mdeg,
                velocity_um_s: [0; 3],
                displacement_um: [0; 3],
                direction: 0,
            }),
            &mut wire,
        );
        fused_frames += 1;
    }
    assert!(fused_frames > 300);
    let with_device = scratch("with-device.mcap");
    let mut recorder = Recorder::new(std::io::BufWriter::new(
        std::fs::File::create(&with_device).unwrap(),
    ))
    .unwrap();
    Decoder::new().feed(&wire, |frame| recorder.record(&frame.unwrap()).unwrap());
    recorder.finish().unwrap();

    let replayed = scratch("replayed.mcap");
    let run = Command::new(env!("CARGO_BIN_EXE_host-tool"))
        .arg("replay")
        .arg(&with_device)
        .args(["--mode", "kalman", "--out"])
        .arg(&replayed)
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&run.stdout);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert!(
        said.contains(&format!(
            "against {fused_frames} of the device's {fused_frames} fused frames (kalman): largest difference roll 0.000°, pitch 0.000°, yaw 2.500°"
        )),
        "{said}"
    );
    let (topics, errors) = read_back(
        &std::fs::read(&replayed).unwrap(),
        enumset::EnumSet::empty(),
    );
    assert_eq!(errors, 0);
    assert_eq!(topics["/replay/fused"].len(), raw_t_us.len());
    assert_eq!(topics["/replay/orientation"].len(), raw_t_us.len());
    assert_eq!(topics["/device/fused"].len(), fused_frames);
    assert_eq!(
        json(&topics["/replay/orientation"][0])["child_frame_id"],
        "replay_kalman"
    );
    assert_foxglove_readable(&topics);
    assert_eq!(
        json(&topics["/replay/fused"][0])["flags"]["subtract_average"],
        true
    );
    // As CSV, the device's angles beside the replay's, row by row.
    let csv = scratch("replayed-beside.csv");
    let run = Command::new(env!("CARGO_BIN_EXE_host-tool"))
        .arg("replay")
        .arg(&with_device)
        .args(["--mode", "kalman", "--out"])
        .arg(&csv)
        .output()
        .unwrap();
    assert!(run.status.success());
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        format!(
            "{},{}",
            host_tool::replay::OUTPUT_HEADER,
            host_tool::replay::DEVICE_COLUMNS
        )
    );
    let (mut beside, mut apart) = (0, 0);
    for line in lines {
        let fields: Vec<&str> = line.split(',').collect();
        assert_eq!(fields.len(), 18);
        if fields[15].is_empty() {
            continue;
        }
        let ours: f64 = fields[3].parse().unwrap();
        let theirs: f64 = fields[17].parse().unwrap();
        if (ours - theirs).abs() < 0.001 {
            beside += 1;
        } else {
            assert!((theirs - ours - 2.5).abs() < 0.001, "{line}");
            apart += 1;
        }
    }
    assert_eq!((beside + apart, apart), (fused_frames, 1));
    // Another estimator than the device's is not compared with it.
    let run = Command::new(env!("CARGO_BIN_EXE_host-tool"))
        .arg("replay")
        .arg(&with_device)
        .args(["--mode", "cf1", "--out"])
        .arg(scratch("replayed-cf1.csv"))
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&run.stdout);
    assert!(
        said.contains(&format!(
            "none of the device's {fused_frames} fused frames (kalman) is of this estimator"
        )),
        "{said}"
    );
    // The replay plots beside the device's frames.
    let plotted = Command::new(env!("CARGO_BIN_EXE_host-tool"))
        .arg("plot")
        .arg(&replayed)
        .arg("--out")
        .arg(scratch("replayed.png"))
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&plotted.stdout);
    assert!(
        said.contains("device kalman, replay kalman plotted"),
        "{said}"
    );
    // A recording without fused frames says so.
    let run = Command::new(env!("CARGO_BIN_EXE_host-tool"))
        .arg("replay")
        .arg(&raw_only)
        .arg("--out")
        .arg(scratch("raw-only-replay.csv"))
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&run.stdout).contains("no fused frames from the device"));
}

#[test]
fn a_live_port_in_use_fails_the_run_before_any_file_is_touched() {
    let taken = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let port = taken.local_addr().unwrap().port().to_string();
    let (_quiet_master, serial) = silent_port();
    let out = scratch("kept.mcap");
    std::fs::write(&out, b"an earlier recording").unwrap();
    let output = record_with(&[
        "--port",
        &serial,
        "--force",
        "--live",
        "--live-port",
        &port,
        "--out",
        out.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!output.status.success());
    assert!(
        stderr.contains(&format!("cannot serve on port {port}")),
        "{stderr}"
    );
    assert_eq!(std::fs::read(&out).unwrap(), b"an earlier recording");
}

/// A recording of `samples` raw frames at 1 kHz (a board lying still),
/// written in-process.
fn long_recording(name: &str, samples: u32) -> PathBuf {
    let path = fresh_scratch(name);
    let file = std::io::BufWriter::new(std::fs::File::create(&path).unwrap());
    let mut recorder = Recorder::new(file).unwrap();
    let mut frame = [0u8; protocol::MAX_FRAME];
    let mut decoder = Decoder::new();
    for i in 0..samples {
        let raw = protocol::RawFrame {
            t_us: i * 1000,
            accel_lsb: [(i % 7) as i16, -((i % 5) as i16), 16384],
            temperature_lsb: -1200,
            gyro_lsb: [(i % 3) as i16, 1, -1],
        };
        let len = Message::Raw(raw).encode(i as u16, &mut frame);
        decoder.feed(&frame[..len], |frame| {
            recorder.record(&frame.unwrap()).unwrap();
        });
    }
    recorder.finish().unwrap();
    path
}

#[test]
fn an_interrupted_export_leaves_no_temporary_folder_behind() {
    let input = long_recording("long.mcap", 60_000);
    let out = fresh_scratch("long-export");
    let _ = std::fs::remove_dir_all(&out);
    let mut export = Command::new(env!("CARGO_BIN_EXE_host-tool"))
        .arg("export")
        .arg(&input)
        .arg("--out")
        .arg(&out)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // The hidden folder beside the output, named after the output and the
    // process, while the export is written.
    let temporary = out.with_file_name(format!(".long-export.{}.tmp", export.id()));
    let started = std::time::Instant::now();
    while !temporary.exists() {
        assert!(
            started.elapsed() < Duration::from_secs(30),
            "the export never started writing"
        );
        assert!(
            export.try_wait().unwrap().is_none(),
            "the export ended before it could be interrupted: make the recording longer"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    // SAFETY: sending a signal to our own child process.
    unsafe { libc::kill(export.id() as i32, libc::SIGINT) };
    let status = export.wait().unwrap();
    // Ended by the signal, as a shell expects (a loop of exports stops).
    use std::os::unix::process::ExitStatusExt;
    assert_eq!(status.signal(), Some(libc::SIGINT), "{status:?}");
    assert!(!temporary.exists(), "the temporary folder was removed");
    assert!(!out.exists(), "no half export");
}
