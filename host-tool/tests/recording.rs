//! Recording to MCAP: in-process from the simulated firmware's frames (with
//! corruption injected), and end to end through a pseudo-terminal with the
//! real binaries, including a recorder killed mid-run.

mod common;

use fusion::{EstimatorKind, Float, Pipeline, PipelineConfig, Reading};
use host_tool::record::Recorder;
use host_tool::sim::{default_elf, Faults, Simulation};
use mcap::read::Options;
use mcap::MessageStream;
use protocol::{Decoder, Message};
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
        assert_eq!(value["accel_lsb"][2], frame.accel_lsb[2]);
        assert!(
            (value["accel_g"][2].as_f64().unwrap() - f64::from(frame.accel_lsb[2]) / 16384.0).abs()
                < 1e-6
        );
    }
    assert!(raw.windows(2).all(|w| w[1].log_time - w[0].log_time
        == u64::from(
            json(&w[1])["t_us"].as_u64().unwrap() as u32
                - json(&w[0])["t_us"].as_u64().unwrap() as u32
        ) * 1000));
    for estimator in ["kalman", "cf1", "cf2"] {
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
    // through the host pipelines (Kalman, cf1, cf2, with the noise gate).
    for (estimator, name) in [
        (EstimatorKind::Kalman, "kalman"),
        (EstimatorKind::Complementary1, "cf1"),
        (EstimatorKind::Complementary2, "cf2"),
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
                let displacement: Vec<f32> = (0..3)
                    .map(|i| number(&value["displacement_m"][i]))
                    .collect();
                assert_eq!(displacement, out.displacement_m.to_array());
                assert_eq!(value["direction"], u64::from(out.direction.code()));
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
        assert_eq!(value["estimator"], EstimatorKind::Kalman.code());
        assert_eq!(value["roll_deg"], -1.5);
        assert_eq!(value["yaw_deg"], f64::from(frame.euler_mdeg[2]) / 1000.0);
        assert_eq!(value["velocity_mps"][1], 0.001);
        assert_eq!(value["displacement_m"][2], -7e-6);
        assert_eq!(value["direction"], 3);
        let t = json(transform);
        assert_eq!(t["child_frame_id"], "imu_device");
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

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("host-tool-recording-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// `host-tool sim --pty` in the background, and the pseudo-terminal's path.
fn simulated_board(seconds: f64) -> (Child, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_host-tool"))
        .args(["sim", "--pty", "--seconds", &seconds.to_string()])
        .arg(common::fixtures_dir().join("rotations.csv"))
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

#[test]
fn a_killed_recorder_leaves_a_file_readable_up_to_its_last_chunk() {
    let (mut board, port) = simulated_board(8.0);
    std::thread::sleep(Duration::from_millis(300));
    let out = scratch("killed.mcap");
    let mut recorder = record(&port, &out, None);
    std::thread::sleep(Duration::from_millis(3500));
    recorder.kill().unwrap(); // SIGKILL: no chance to finish the file
    recorder.wait().unwrap();
    let _ = board.kill();
    let _ = board.wait();
    let bytes = std::fs::read(&out).unwrap();
    let (topics, _) = read_back(&bytes, Options::IgnoreEndMagic.into());
    let raw = topics.get("/imu/raw").map_or(0, Vec::len);
    println!("killed after 3.5 s: {raw} raw samples readable");
    assert!(
        raw >= 400,
        "at most about a second lost: {raw} samples of ~700"
    );
}

#[test]
fn ctrl_c_finishes_the_file_properly() {
    let (mut board, port) = simulated_board(6.0);
    std::thread::sleep(Duration::from_millis(300));
    let out = scratch("interrupted.mcap");
    let recorder = record(&port, &out, None);
    std::thread::sleep(Duration::from_millis(2000));
    // SAFETY: sending SIGINT to our own child process.
    unsafe { libc::kill(recorder.id() as i32, libc::SIGINT) };
    let output = recorder.wait_with_output().unwrap();
    assert!(output.status.success());
    let _ = board.kill();
    let _ = board.wait();
    let bytes = std::fs::read(&out).unwrap();
    let (topics, errors) = read_back(&bytes, enumset::EnumSet::empty());
    assert_eq!(errors, 0);
    assert!(topics["/imu/raw"].len() > 300);
    assert!(
        mcap::Summary::read(&bytes).unwrap().is_some(),
        "the summary was written"
    );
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
    assert!(json(&log[0])["message"]
        .as_str()
        .unwrap()
        .contains("went away"));
}
