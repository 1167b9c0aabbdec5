//! Recording the firmware's binary stream to MCAP, in schemas Foxglove
//! understands: raw IMU samples (LSB and units), the device's fused output,
//! orientation as `foxglove.FrameTransform` (the device's estimator and, from
//! the raw samples, every estimator run on the host), events, log lines, and
//! the device info as a metadata record.
//!
//! Log times are the device clock anchored to the host clock at the first
//! frame. The file is flushed (its chunk closed) about once a second, so a
//! recorder that is killed loses at most that much.

use fusion::{EstimatorKind, Float, Pipeline, PipelineConfig, Quaternion, Reading};
use mcap::records::{MessageHeader, Metadata};
use mpu6050::range::temperature_c;
use mpu6050::{AccelRange, GyroRange};
use protocol::{Decoded, DeviceInfo, EventKind, Message};
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::io::{Seek, Write};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

/// How often the file is made readable up to the present.
pub const FLUSH_PERIOD: Duration = Duration::from_secs(1);

/// The estimators the host runs on the raw samples (their names name the
/// topics and frames).
const HOST_ESTIMATORS: [EstimatorKind; 3] = [
    EstimatorKind::Kalman,
    EstimatorKind::Complementary1,
    EstimatorKind::Complementary2,
];

/// The configuration of the host's pipeline for `estimator` on a device
/// at `config`'s rate and scale: average subtraction and the noise gate on.
pub fn host_pipeline_config(estimator: EstimatorKind, config: PipelineConfig) -> PipelineConfig {
    PipelineConfig {
        estimator,
        noise_gate: true,
        ..config
    }
}

/// Counts of what was recorded.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counts {
    /// Raw-sample frames.
    pub raw: u64,
    /// Fused-output frames.
    pub fused: u64,
    /// Event frames.
    pub events: u64,
    /// Device-info frames.
    pub device_info: u64,
    /// Log lines.
    pub log_lines: u64,
}

/// Device microseconds (wrapping at 2³²) to host nanoseconds.
#[derive(Clone, Copy, Debug, Default)]
struct ClockAnchor {
    /// (host ns, device µs unwrapped) at the first frame.
    anchor: Option<(u64, u64)>,
    last_device_us: u64,
}

impl ClockAnchor {
    fn log_time_ns(&mut self, device_us: u32, host_now_ns: u64) -> u64 {
        let unwrapped = match self.anchor {
            None => {
                self.anchor = Some((host_now_ns, u64::from(device_us)));
                u64::from(device_us)
            }
            Some(_) => {
                // Continue from the last time, across the 71.6-minute wrap.
                let last = self.last_device_us;
                let delta = device_us.wrapping_sub(last as u32);
                if delta < u32::MAX / 2 {
                    last + u64::from(delta)
                } else {
                    last.saturating_sub(u64::from(delta.wrapping_neg()))
                }
            }
        };
        self.last_device_us = unwrapped;
        let (host, device) = self.anchor.unwrap_or((host_now_ns, unwrapped));
        let offset_ns = (unwrapped as i64 - device as i64) * 1000;
        (host as i64 + offset_ns).max(0) as u64
    }
}

/// The channels of a recording.
struct Channels {
    raw: u16,
    fused: u16,
    device_orientation: u16,
    host_orientation: [u16; HOST_ESTIMATORS.len()],
    host_fused: u16,
    events: u16,
    log: u16,
}

/// An MCAP recording being written.
pub struct Recorder<W: Write + Seek> {
    writer: mcap::Writer<W>,
    channels: Channels,
    clock: ClockAnchor,
    /// The device's rate and sensitivities, as its information says.
    device: PipelineConfig,
    host_pipelines: Vec<Pipeline<Float>>,
    sequence: u32,
    counts: Counts,
    last_flush: Instant,
}

/// The JSON schema of `foxglove.FrameTransform`.
fn frame_transform_schema() -> Value {
    let vector = json!({"type": "object", "properties": {"x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}}});
    json!({
        "title": "foxglove.FrameTransform",
        "type": "object",
        "properties": {
            "timestamp": {"type": "object", "properties": {"sec": {"type": "integer"}, "nsec": {"type": "integer"}}},
            "parent_frame_id": {"type": "string"},
            "child_frame_id": {"type": "string"},
            "translation": vector,
            "rotation": {"type": "object", "properties": {"x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}, "w": {"type": "number"}}}
        }
    })
}

/// The JSON schema of `foxglove.Log`.
fn log_schema() -> Value {
    json!({
        "title": "foxglove.Log",
        "type": "object",
        "properties": {
            "timestamp": {"type": "object", "properties": {"sec": {"type": "integer"}, "nsec": {"type": "integer"}}},
            "level": {"type": "integer"},
            "message": {"type": "string"},
            "name": {"type": "string"},
            "file": {"type": "string"},
            "line": {"type": "integer"}
        }
    })
}

/// A plain object schema with numeric fields named `fields`.
fn plain_schema(title: &str, fields: &[&str]) -> Value {
    let properties: serde_json::Map<String, Value> = fields
        .iter()
        .map(|f| ((*f).to_string(), json!({})))
        .collect();
    json!({"title": title, "type": "object", "properties": properties})
}

fn timestamp(ns: u64) -> Value {
    json!({"sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000})
}

fn now_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
}

/// Why recording failed.
#[derive(Debug)]
pub struct RecordError(pub String);

impl std::fmt::Display for RecordError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for RecordError {}

impl From<mcap::McapError> for RecordError {
    fn from(e: mcap::McapError) -> Self {
        RecordError(format!("mcap: {e}"))
    }
}

impl<W: Write + Seek> Recorder<W> {
    /// Starts a recording on `output` (zstd chunks, closed every second).
    pub fn new(output: W) -> Result<Self, RecordError> {
        let mut writer = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .chunk_size(None)
            .profile("")
            .create(output)?;
        let mut schema = |name: &str, value: Value| {
            writer.add_schema(name, "jsonschema", value.to_string().as_bytes())
        };
        let raw_schema = schema(
            "imu_fusion.RawImu",
            plain_schema(
                "imu_fusion.RawImu",
                &[
                    "timestamp",
                    "t_us",
                    "accel_lsb",
                    "gyro_lsb",
                    "temperature_lsb",
                    "accel_g",
                    "gyro_dps",
                    "temperature_c",
                ],
            ),
        )?;
        let fused_fields = [
            "timestamp",
            "t_us",
            "estimator",
            "roll_deg",
            "pitch_deg",
            "yaw_deg",
            "velocity_mps",
            "displacement_m",
            "direction",
            "flags",
        ];
        let fused_schema = schema(
            "imu_fusion.Fused",
            plain_schema("imu_fusion.Fused", &fused_fields),
        )?;
        let transform_schema = schema("foxglove.FrameTransform", frame_transform_schema())?;
        let event_schema = schema(
            "imu_fusion.Event",
            plain_schema("imu_fusion.Event", &["timestamp", "t_us", "kind", "value"]),
        )?;
        let log = schema("foxglove.Log", log_schema())?;
        let none = BTreeMap::new();
        let mut channel =
            |schema_id: u16, topic: &str| writer.add_channel(schema_id, topic, "json", &none);
        let channels = Channels {
            raw: channel(raw_schema, "/imu/raw")?,
            fused: channel(fused_schema, "/device/fused")?,
            device_orientation: channel(transform_schema, "/device/orientation")?,
            host_orientation: {
                let mut ids = [0u16; HOST_ESTIMATORS.len()];
                for (id, estimator) in ids.iter_mut().zip(HOST_ESTIMATORS) {
                    let name = estimator.name();
                    *id = channel(transform_schema, &format!("/host/orientation/{name}"))?;
                }
                ids
            },
            host_fused: channel(fused_schema, "/host/fused")?,
            events: channel(event_schema, "/events")?,
            log: channel(log, "/log")?,
        };
        let device = PipelineConfig::default();
        Ok(Self {
            writer,
            channels,
            clock: ClockAnchor::default(),
            device,
            host_pipelines: Self::host_pipelines(device),
            sequence: 0,
            counts: Counts::default(),
            last_flush: Instant::now(),
        })
    }

    /// What has been recorded so far.
    pub fn counts(&self) -> Counts {
        self.counts
    }

    fn write(
        &mut self,
        channel_id: u16,
        log_time: u64,
        message: &Value,
    ) -> Result<(), RecordError> {
        self.sequence = self.sequence.wrapping_add(1);
        let header = MessageHeader {
            channel_id,
            sequence: self.sequence,
            log_time,
            publish_time: log_time,
        };
        self.writer
            .write_to_known_channel(&header, message.to_string().as_bytes())?;
        Ok(())
    }

    /// The host's pipelines for a device at `device`'s rate and scale.
    fn host_pipelines(device: PipelineConfig) -> Vec<Pipeline<Float>> {
        HOST_ESTIMATORS
            .iter()
            .map(|&estimator| Pipeline::new(host_pipeline_config(estimator, device)))
            .collect()
    }

    /// A transform from `world` to `child_frame` (each source has its own
    /// child frame: Foxglove keeps one transform per frame pair).
    fn transform(log_time: u64, child_frame: &str, q: Quaternion) -> Value {
        json!({
            "timestamp": timestamp(log_time),
            "parent_frame_id": "world",
            "child_frame_id": child_frame,
            "translation": {"x": 0.0, "y": 0.0, "z": 0.0},
            "rotation": {"x": q.x, "y": q.y, "z": q.z, "w": q.w},
        })
    }

    /// Records one decoded frame.
    pub fn record(&mut self, frame: &Decoded) -> Result<(), RecordError> {
        let host_now = now_ns();
        if frame.restarted {
            // The device clock started over: anchor it afresh.
            self.clock = ClockAnchor::default();
            self.log(3, "the device restarted")?;
        }
        match frame.message {
            Message::Raw(raw) => self.record_raw(raw, host_now)?,
            Message::Fused(fused) => {
                let log_time = self.clock.log_time_ns(fused.t_us, host_now);
                let q = fused.quaternion_q30.map(|c| c as f32 / (1u32 << 30) as f32);
                let orientation = Quaternion::new(q[0], q[1], q[2], q[3]);
                let message = json!({
                    "timestamp": timestamp(log_time),
                    "t_us": fused.t_us,
                    "estimator": fused.estimator.code(),
                    "roll_deg": fused.euler_mdeg[0] as f64 / 1000.0,
                    "pitch_deg": fused.euler_mdeg[1] as f64 / 1000.0,
                    "yaw_deg": fused.euler_mdeg[2] as f64 / 1000.0,
                    "velocity_mps": fused.velocity_um_s.map(|v| v as f64 / 1e6),
                    "displacement_m": fused.displacement_um.map(|v| v as f64 / 1e6),
                    "direction": fused.direction,
                    "flags": fused.flags,
                });
                self.write(self.channels.fused, log_time, &message)?;
                self.write(
                    self.channels.device_orientation,
                    log_time,
                    &Self::transform(log_time, "imu_device", orientation),
                )?;
                self.counts.fused += 1;
            }
            Message::Event(event) => {
                let log_time = self.clock.log_time_ns(event.t_us, host_now);
                let kind = match event.kind {
                    EventKind::ModeChanged => "mode_changed",
                    EventKind::CalibrationStarted => "calibration_started",
                    EventKind::CalibrationDone => "calibration_done",
                    EventKind::SensorReady => "sensor_ready",
                    EventKind::SensorLost => "sensor_lost",
                    EventKind::Error => "error",
                };
                let message = json!({"timestamp": timestamp(log_time), "t_us": event.t_us, "kind": kind, "value": event.value});
                self.write(self.channels.events, log_time, &message)?;
                self.counts.events += 1;
            }
            Message::DeviceInfo(info) => self.record_device_info(&info)?,
        }
        self.flush_if_due()
    }

    fn record_raw(&mut self, raw: protocol::RawFrame, host_now: u64) -> Result<(), RecordError> {
        let log_time = self.clock.log_time_ns(raw.t_us, host_now);
        let scale = self.device.scale;
        let accel_g = raw
            .accel_lsb
            .map(|a| f32::from(a) / f32::from(scale.accel_lsb_per_g));
        let gyro_dps = raw
            .gyro_lsb
            .map(|g| f32::from(g) / scale.gyro_lsb_per_dps());
        let message = json!({
            "timestamp": timestamp(log_time),
            "t_us": raw.t_us,
            "accel_lsb": raw.accel_lsb,
            "gyro_lsb": raw.gyro_lsb,
            "temperature_lsb": raw.temperature_lsb,
            "accel_g": accel_g,
            "gyro_dps": gyro_dps,
            "temperature_c": temperature_c(raw.temperature_lsb),
        });
        self.write(self.channels.raw, log_time, &message)?;
        self.counts.raw += 1;
        let reading = Reading {
            t_us: raw.t_us,
            gyro: raw.gyro_lsb,
            accel: raw.accel_lsb,
        };
        let outputs: Vec<_> = self
            .host_pipelines
            .iter_mut()
            .map(|p| {
                p.update(reading);
                p.output()
            })
            .collect();
        let channels = self.channels.host_orientation;
        for (index, (out, channel)) in outputs.iter().zip(channels).enumerate() {
            if out.calibrating {
                continue;
            }
            let child = format!("imu_{}", HOST_ESTIMATORS[index].name());
            self.write(
                channel,
                log_time,
                &Self::transform(log_time, &child, out.orientation),
            )?;
            if index == 0 {
                let e = out.euler();
                let message = json!({
                    "timestamp": timestamp(log_time),
                    "t_us": raw.t_us,
                    "estimator": HOST_ESTIMATORS[index].code(),
                    "roll_deg": e.roll,
                    "pitch_deg": e.pitch,
                    "yaw_deg": e.yaw,
                    "velocity_mps": out.velocity_mps.to_array(),
                    "displacement_m": out.displacement_m.to_array(),
                    "direction": out.direction.code(),
                    "flags": protocol::flags::SUBTRACT_AVERAGE | protocol::flags::NOISE_GATE,
                });
                self.write(self.channels.host_fused, log_time, &message)?;
            }
        }
        Ok(())
    }

    fn record_device_info(&mut self, info: &DeviceInfo) -> Result<(), RecordError> {
        if let (Some(gyro), Some(accel)) = (
            GyroRange::from_full_scale_dps(u32::from(info.gyro_full_scale_dps)),
            AccelRange::from_full_scale_g(u32::from(info.accel_full_scale_g)),
        ) {
            let device = PipelineConfig {
                scale: mpu6050::range::scale(gyro, accel),
                rate_hz: info.sample_rate_hz.max(1),
                ..self.device
            };
            if device != self.device {
                self.device = device;
                self.host_pipelines = Self::host_pipelines(device);
            }
        }
        let [major, minor, patch] = info.firmware_version;
        let entries = [
            ("firmware_version", format!("{major}.{minor}.{patch}")),
            ("who_am_i", format!("0x{:02x}", info.who_am_i)),
            ("sample_rate_hz", info.sample_rate_hz.to_string()),
            ("dlpf_cfg", info.dlpf.to_string()),
            ("gyro_full_scale_dps", info.gyro_full_scale_dps.to_string()),
            ("accel_full_scale_g", info.accel_full_scale_g.to_string()),
            (
                "numeric",
                if info.fixed_point == 1 {
                    "fixed"
                } else {
                    "f32"
                }
                .to_string(),
            ),
            ("calibrated", (info.calibrated == 1).to_string()),
            ("gyro_bias_mdps", format!("{:?}", info.gyro_bias_mdps)),
            ("accel_offset_ug", format!("{:?}", info.accel_offset_ug)),
        ];
        self.writer.write_metadata(&Metadata {
            name: "device".into(),
            metadata: entries
                .into_iter()
                .map(|(k, v)| (k.to_string(), v))
                .collect(),
        })?;
        self.counts.device_info += 1;
        Ok(())
    }

    /// Records a log line (`level`: foxglove's 1 debug … 5 fatal).
    pub fn log(&mut self, level: u8, text: &str) -> Result<(), RecordError> {
        let log_time = now_ns();
        let message = json!({
            "timestamp": timestamp(log_time),
            "level": level,
            "message": text,
            "name": "host-tool record",
            "file": "",
            "line": 0,
        });
        self.write(self.channels.log, log_time, &message)?;
        self.counts.log_lines += 1;
        Ok(())
    }

    /// Closes the chunk and flushes the file when a second has passed since
    /// the last time.
    pub fn flush_if_due(&mut self) -> Result<(), RecordError> {
        if self.last_flush.elapsed() >= FLUSH_PERIOD {
            self.writer.flush()?;
            self.last_flush = Instant::now();
        }
        Ok(())
    }

    /// Writes the summary and footer; the file is complete.
    pub fn finish(mut self) -> Result<Counts, RecordError> {
        self.writer.finish()?;
        Ok(self.counts)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn device_time_is_anchored_and_unwrapped() {
        let mut clock = ClockAnchor::default();
        assert_eq!(
            clock.log_time_ns(u32::MAX - 999, 5_000_000_000),
            5_000_000_000
        );
        // 2 ms later, across the wrap.
        assert_eq!(clock.log_time_ns(1000, 0), 5_002_000_000);
        assert_eq!(clock.log_time_ns(6000, 0), 5_007_000_000);
    }
}
