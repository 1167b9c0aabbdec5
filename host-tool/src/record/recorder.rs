//! The MCAP file of a recording, in schemas Foxglove understands
//! (`schemas.rs`): raw IMU samples (LSB and units), the device's fused
//! output, orientation as `foxglove.FrameTransform` (one frame per
//! estimator, the device's and, from the raw samples, each one the host
//! runs, with the displacement as its translation), events, log lines, and
//! the device info as a metadata record.
//!
//! Log times are the device clock anchored to the host clock at the first
//! frame. The file is flushed (its chunk closed) about once a second, so a
//! recorder that is killed loses at most that much (`recover.rs` rewrites
//! the rest into an indexed file).

use super::live::{Declared, Live};
use super::schemas::{self, timestamp, xyz, Fused};
use fusion::{Direction, EstimatorKind, Float, Pipeline, PipelineConfig, Quaternion, Reading};
use mcap::records::{MessageHeader, Metadata};
use mpu6050::range::temperature_c;
use mpu6050::{AccelRange, GyroRange};
use protocol::{Decoded, DeviceInfo, Message};
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::io::{Seek, Write};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

/// How often the file is made readable up to the present.
pub const FLUSH_PERIOD: Duration = Duration::from_secs(1);

/// The estimators the host runs on the raw samples (their names name the
/// topics and frames).
const HOST_ESTIMATORS: [EstimatorKind; 4] = [
    EstimatorKind::Kalman,
    EstimatorKind::Complementary1,
    EstimatorKind::Complementary2,
    EstimatorKind::Quaternion,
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

/// Serves a recording's channels (those every recording declares, in the
/// same order and ids) live to the Foxglove app on 127.0.0.1:`port` (0
/// picks a free one), before any file exists: attach it to the recorder
/// with [`Recorder::attach_live`].
pub fn serve_live(port: u16) -> Result<Live, RecordError> {
    let declaring = Recorder::new(std::io::Cursor::new(Vec::new()))?;
    Live::serve(port, &declaring.declared).map_err(RecordError)
}

/// The 3D frame of the device's estimate by `estimator`, e.g. `device_kalman`.
pub fn device_frame(estimator: EstimatorKind) -> String {
    format!("device_{}", estimator.name())
}

/// The 3D frame of the host's estimate by `estimator`, e.g. `host_cf1`.
fn host_frame(estimator: EstimatorKind) -> String {
    format!("host_{}", estimator.name())
}

/// The host estimators' calibration, as the recorder sees it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct HostCalibration {
    /// 0–100 % while the window is recorded, `None` once calibrated.
    pub progress_percent: Option<u8>,
    /// Windows thrown away because the board moved.
    pub restarts: u16,
    /// How many times the host pipelines were started afresh (a device
    /// whose rate or ranges changed): progress and restarts count anew.
    pub generation: u32,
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
    /// Times the host pipelines were started afresh.
    host_generation: u32,
    /// The channels, as the live view declares them.
    declared: Vec<Declared>,
    /// The live view, when served.
    live: Option<Live>,
    sequence: u32,
    counts: Counts,
    last_flush: Instant,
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
        let mut declared: Vec<Declared> = Vec::new();
        let mut schemas_by_id: BTreeMap<u16, (&'static str, String)> = BTreeMap::new();
        let mut schema = |name: &'static str, value: Value| {
            let text = value.to_string();
            let id = writer.add_schema(name, "jsonschema", text.as_bytes())?;
            schemas_by_id.insert(id, (name, text));
            Ok::<u16, mcap::McapError>(id)
        };
        let raw_schema = schema("imu_fusion.RawImu", schemas::raw_imu())?;
        let fused_schema = schema("imu_fusion.Fused", schemas::fused())?;
        let transform_schema = schema("foxglove.FrameTransform", schemas::frame_transform())?;
        let event_schema = schema("imu_fusion.Event", schemas::event())?;
        let log = schema("foxglove.Log", schemas::log())?;
        let none = BTreeMap::new();
        let mut channel = |schema_id: u16, topic: &str| {
            let id = writer.add_channel(schema_id, topic, "json", &none)?;
            let (schema_name, schema) = schemas_by_id[&schema_id].clone();
            declared.push(Declared {
                id,
                topic: topic.to_string(),
                schema_name: schema_name.to_string(),
                schema,
            });
            Ok::<u16, mcap::McapError>(id)
        };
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
            host_generation: 0,
            declared,
            live: None,
            sequence: 0,
            counts: Counts::default(),
            last_flush: Instant::now(),
        })
    }

    /// Mirrors every message from now on to `live` (see `serve_live`).
    pub fn attach_live(&mut self, live: Live) {
        self.live = Some(live);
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
        let bytes = message.to_string();
        self.writer
            .write_to_known_channel(&header, bytes.as_bytes())?;
        if let Some(live) = &self.live {
            live.log(channel_id, bytes.as_bytes(), log_time);
        }
        Ok(())
    }

    /// The host's pipelines for a device at `device`'s rate and scale.
    fn host_pipelines(device: PipelineConfig) -> Vec<Pipeline<Float>> {
        HOST_ESTIMATORS
            .iter()
            .map(|&estimator| Pipeline::new(host_pipeline_config(estimator, device)))
            .collect()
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
                let micro = |v: [i32; 3]| v.map(|c| f64::from(c) / 1e6);
                let displacement_m = micro(fused.displacement_um);
                let message = schemas::fused_message(
                    log_time,
                    &Fused {
                        t_us: fused.t_us,
                        estimator: fused.estimator,
                        euler_deg: fused.euler_mdeg.map(|c| f64::from(c) / 1000.0),
                        velocity_mps: micro(fused.velocity_um_s),
                        displacement_m,
                        direction: Direction::from_code(fused.direction).unwrap_or_default(),
                        flags: fused.flags,
                    },
                );
                self.write(self.channels.fused, log_time, &message)?;
                let frame = device_frame(fused.estimator);
                self.write(
                    self.channels.device_orientation,
                    log_time,
                    &schemas::transform_message(log_time, &frame, orientation, displacement_m),
                )?;
                self.counts.fused += 1;
            }
            Message::Event(event) => {
                let log_time = self.clock.log_time_ns(event.t_us, host_now);
                let message = json!({
                    "timestamp": timestamp(log_time),
                    "t_us": event.t_us,
                    "kind": event.kind.name(),
                    "value": event.value,
                    "detail": schemas::event_detail(event.kind, event.value),
                });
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
            "accel_lsb": xyz(raw.accel_lsb),
            "gyro_lsb": xyz(raw.gyro_lsb),
            "temperature_lsb": raw.temperature_lsb,
            "accel_g": xyz(accel_g),
            "gyro_dps": xyz(gyro_dps),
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
            let estimator = HOST_ESTIMATORS[index];
            let displacement_m = out.displacement_m.to_array().map(f64::from);
            self.write(
                channel,
                log_time,
                &schemas::transform_message(
                    log_time,
                    &host_frame(estimator),
                    out.orientation,
                    displacement_m,
                ),
            )?;
            if index == 0 {
                let e = out.euler();
                let message = schemas::fused_message(
                    log_time,
                    &Fused {
                        t_us: raw.t_us,
                        estimator,
                        euler_deg: [e.roll, e.pitch, e.yaw].map(f64::from),
                        velocity_mps: out.velocity_mps.to_array().map(f64::from),
                        displacement_m,
                        direction: out.direction,
                        flags: protocol::flags::SUBTRACT_AVERAGE | protocol::flags::NOISE_GATE,
                    },
                );
                self.write(self.channels.host_fused, log_time, &message)?;
            }
        }
        Ok(())
    }

    /// How far the host estimators' calibration is.
    pub fn host_calibration(&self) -> HostCalibration {
        let pipeline = &self.host_pipelines[0];
        HostCalibration {
            progress_percent: pipeline.calibration_progress_percent(),
            restarts: pipeline.calibration_restarts(),
            generation: self.host_generation,
        }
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
                self.host_generation += 1;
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
