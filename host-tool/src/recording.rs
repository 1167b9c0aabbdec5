//! Recordings read back: the channels, messages and device info of an MCAP
//! file the recorder wrote (finished, or cut short by a kill), the raw
//! samples as a fixture that `replay` and `report` take, and each channel
//! as CSV (`host-tool export`).

use crate::fixture::{Fixture, FixtureRow};
use fusion::PipelineOutput;
use mcap::read::{ChunkFlattener, Options};
use mcap::records::Record;
use mpu6050::{AccelRange, GyroRange};
use serde_json::Value;
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// The topic of the raw samples.
pub const RAW_TOPIC: &str = "/imu/raw";
/// The topic of the device's fused output.
pub const DEVICE_FUSED_TOPIC: &str = "/device/fused";

/// One message: its log time and its JSON.
#[derive(Clone, Debug, PartialEq)]
pub struct Logged {
    /// Log time, ns since the Unix epoch.
    pub log_time_ns: u64,
    /// The message.
    pub value: Value,
}

/// What a recording holds.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Recording {
    /// Messages by topic, in file order.
    pub topics: BTreeMap<String, Vec<Logged>>,
    /// The last `device` metadata record (the device info), if any.
    pub device: BTreeMap<String, String>,
    /// Why reading stopped before the end, for a file cut short.
    pub damage: Option<String>,
}

/// Reads every complete record of an MCAP recording written by
/// `host-tool record`. A file cut short is read up to its last complete
/// chunk ([`Recording::damage`] says so); one that is no MCAP, or holds a
/// message that is no JSON, is refused.
pub fn read(bytes: &[u8]) -> Result<Recording, String> {
    let records = ChunkFlattener::new_with_options(
        bytes,
        Options::IgnoreEndMagic | Options::ValidateChunkCrcs,
    )
    .map_err(|e| format!("not an MCAP file: {e}"))?;
    let mut recording = Recording::default();
    let mut channels: BTreeMap<u16, String> = BTreeMap::new();
    let mut started = false;
    for record in records {
        match record {
            Ok(Record::Channel(channel)) => {
                channels.insert(channel.id, channel.topic);
            }
            Ok(Record::Message { header, data }) => {
                let topic = channels.get(&header.channel_id).ok_or_else(|| {
                    format!("a message on channel {}, never declared", header.channel_id)
                })?;
                let value = serde_json::from_slice(&data)
                    .map_err(|e| format!("a message on {topic} is not JSON: {e}"))?;
                recording
                    .topics
                    .entry(topic.clone())
                    .or_default()
                    .push(Logged {
                        log_time_ns: header.log_time,
                        value,
                    });
            }
            Ok(Record::Metadata(metadata)) if metadata.name == "device" => {
                recording.device = metadata.metadata;
            }
            Ok(Record::DataEnd(_)) => break,
            Ok(_) => {}
            Err(e) if !started => return Err(format!("not an MCAP file: {e}")),
            Err(e) => {
                recording.damage = Some(e.to_string());
                break;
            }
        }
        started = true;
    }
    Ok(recording)
}

/// The field `key` of `value`, an integer in `T`'s range.
fn integer<T: TryFrom<i64>>(value: &Value, key: &str) -> Option<T> {
    value.get(key)?.as_i64().and_then(|v| T::try_from(v).ok())
}

/// An `{x, y, z}` of 16-bit integers.
fn xyz_i16(value: &Value, key: &str) -> Option<[i16; 3]> {
    let v = value.get(key)?;
    Some([integer(v, "x")?, integer(v, "y")?, integer(v, "z")?])
}

impl Recording {
    /// The device's full scales, as its information says (the firmware's
    /// defaults, ±250 °/s and ±2 g, without one).
    pub fn ranges(&self) -> Result<(GyroRange, AccelRange), String> {
        let number = |key: &str, default: u32| match self.device.get(key) {
            None => Ok(default),
            Some(text) => text
                .parse::<u32>()
                .map_err(|_| format!("the device info's {key} is not a number: {text:?}")),
        };
        let dps = number("gyro_full_scale_dps", 250)?;
        let g = number("accel_full_scale_g", 2)?;
        let gyro = GyroRange::from_full_scale_dps(dps).ok_or_else(|| {
            format!("the device info's gyro full scale {dps} °/s is not the MPU-6050's")
        })?;
        let accel = AccelRange::from_full_scale_g(g).ok_or_else(|| {
            format!("the device info's accel full scale {g} g is not the MPU-6050's")
        })?;
        Ok((gyro, accel))
    }

    /// The raw samples as a fixture: rates and forces at the device's full
    /// scales (metadata `gyro_fs_dps`, `accel_fs_g`, so that replaying reads
    /// them back as the same LSB), times from the device clock from 0,
    /// across its wraps. A device that restarted mid-recording shows as a
    /// clock going back: the next sample follows one interval later.
    pub fn raw_fixture(&self, source: &str) -> Result<Fixture, String> {
        let raw = self
            .topics
            .get(RAW_TOPIC)
            .filter(|messages| !messages.is_empty())
            .ok_or_else(|| format!("the recording has no raw samples ({RAW_TOPIC})"))?;
        let (gyro_range, accel_range) = self.ranges()?;
        let scale = mpu6050::range::scale(gyro_range, accel_range);
        let rate_hz: u16 =
            match self.device.get("sample_rate_hz") {
                Some(text) => text.parse::<u16>().ok().filter(|&r| r > 0).ok_or_else(|| {
                    format!("the device info's sample rate is not a rate: {text:?}")
                })?,
                None => 200,
            };
        let interval_us = 1_000_000 / u64::from(rate_hz);
        let mut rows = Vec::with_capacity(raw.len());
        let (mut elapsed_us, mut previous) = (0u64, None::<u32>);
        for (index, message) in raw.iter().enumerate() {
            let bad = || {
                format!(
                    "raw sample {} of {RAW_TOPIC} lacks t_us, accel_lsb or gyro_lsb",
                    index + 1
                )
            };
            let v = &message.value;
            let t_us: u32 = integer(v, "t_us").ok_or_else(bad)?;
            let accel = xyz_i16(v, "accel_lsb").ok_or_else(bad)?;
            let gyro = xyz_i16(v, "gyro_lsb").ok_or_else(bad)?;
            if let Some(previous) = previous {
                let step = t_us.wrapping_sub(previous);
                elapsed_us += if step == 0 || step >= 1 << 31 {
                    interval_us
                } else {
                    u64::from(step)
                };
            }
            previous = Some(t_us);
            rows.push(FixtureRow {
                t_s: elapsed_us as f64 / 1e6,
                gyro_dps: gyro.map(|g| f64::from(g) / f64::from(scale.gyro_lsb_per_dps())),
                accel_g: accel.map(|a| f64::from(a) / f64::from(scale.accel_lsb_per_g)),
                truth_orientation: None,
                truth_position_m: None,
                valid: true,
            });
        }
        let metadata = [
            ("source", source.to_string()),
            ("rate_hz", rate_hz.to_string()),
            ("gyro_fs_dps", gyro_range.full_scale_dps().to_string()),
            ("accel_fs_g", accel_range.full_scale_g().to_string()),
        ];
        Ok(Fixture {
            metadata: metadata
                .into_iter()
                .map(|(k, v)| (k.to_string(), v))
                .collect(),
            rows,
            ..Fixture::default()
        })
    }

    /// The messages of `topic` as CSV: `log_time_ns`, then every field,
    /// nested ones named with dots (`accel_g.x`), in the first message's
    /// order; a field a message lacks is empty.
    pub fn channel_csv(&self, topic: &str) -> String {
        let messages = self.topics.get(topic).map_or(&[][..], Vec::as_slice);
        let mut columns = Vec::new();
        if let Some(first) = messages.first() {
            flatten(&first.value, "", &mut |name, _| {
                columns.push(name.to_string())
            });
        }
        let mut out = String::from("log_time_ns");
        for column in &columns {
            out.push(',');
            out.push_str(&csv_field(column));
        }
        out.push('\n');
        for message in messages {
            let mut fields = BTreeMap::new();
            flatten(&message.value, "", &mut |name, value| {
                fields.insert(name.to_string(), value);
            });
            let _ = write!(out, "{}", message.log_time_ns);
            for column in &columns {
                out.push(',');
                if let Some(value) = fields.get(column) {
                    out.push_str(&csv_field(value));
                }
            }
            out.push('\n');
        }
        out
    }
}

/// How a replay agrees with the device's own fused frames of the same
/// samples (matched by device time, in order, so that a device that
/// restarted and counts its clock again still pairs right).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Comparison {
    /// Fused frames the device sent.
    pub device_frames: usize,
    /// Those of the replayed estimator that matched a raw sample.
    pub matched: usize,
    /// The estimators the device ran.
    pub device_estimators: Vec<String>,
    /// The largest difference of roll, pitch and yaw, millidegrees (the
    /// frames' unit): zero for the fixed point on the same configuration.
    pub largest_mdeg: [i64; 3],
}

impl std::fmt::Display for Comparison {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.device_frames == 0 {
            return f
                .write_str("the recording holds no fused frames from the device to compare with");
        }
        let ran = self.device_estimators.join(", ");
        if self.matched == 0 {
            return write!(
                f,
                "none of the device's {} fused frames ({ran}) is of this estimator and a recorded \
                 sample: nothing compared",
                self.device_frames
            );
        }
        let [r, p, y] = self.largest_mdeg.map(|m| m as f64 / 1000.0);
        write!(
            f,
            "against {} of the device's {} fused frames ({ran}): largest difference roll {r:.3}°, \
             pitch {p:.3}°, yaw {y:.3}°",
            self.matched, self.device_frames
        )
    }
}

/// Degrees to the frames' whole millidegrees (anything beyond a full turn
/// many times over, or not a number, held to the bounds).
fn millidegrees(degrees: f64) -> i64 {
    (degrees * 1000.0).round().clamp(-1e12, 1e12) as i64
}

impl Recording {
    /// The device's own angles (millidegrees) for each raw sample, from its
    /// fused frames of `estimator` (matched by device time, in order, so
    /// that a device that restarted and counts its clock again still pairs
    /// right); `None` where it sent none.
    pub fn device_angles(&self, estimator: fusion::EstimatorKind) -> Vec<Option<[i64; 3]>> {
        let fused = self
            .topics
            .get(DEVICE_FUSED_TOPIC)
            .map_or(&[][..], Vec::as_slice);
        let mut device: BTreeMap<u32, std::collections::VecDeque<[i64; 3]>> = BTreeMap::new();
        for message in fused {
            let v = &message.value;
            let angles = ["roll_deg", "pitch_deg", "yaw_deg"].map(|k| v[k].as_f64());
            if let (Some(t_us), [Some(r), Some(p), Some(y)], true) = (
                integer::<u32>(v, "t_us"),
                angles,
                v["estimator"] == estimator.name(),
            ) {
                device
                    .entry(t_us)
                    .or_default()
                    .push_back([r, p, y].map(millidegrees));
            }
        }
        let raw = self.topics.get(RAW_TOPIC).map_or(&[][..], Vec::as_slice);
        raw.iter()
            .map(|message| {
                integer::<u32>(&message.value, "t_us")
                    .and_then(|t| device.get_mut(&t))
                    .and_then(std::collections::VecDeque::pop_front)
            })
            .collect()
    }

    /// `outputs` of `estimator` (one per raw sample, as a replay of
    /// [`raw_fixture`] gives) against the device's fused frames of the
    /// same estimator ([`device_angles`](Self::device_angles)).
    ///
    /// [`raw_fixture`]: Self::raw_fixture
    pub fn compare_with_device(
        &self,
        estimator: fusion::EstimatorKind,
        outputs: &[PipelineOutput],
    ) -> Comparison {
        let fused = self
            .topics
            .get(DEVICE_FUSED_TOPIC)
            .map_or(&[][..], Vec::as_slice);
        let mut comparison = Comparison {
            device_frames: fused.len(),
            ..Comparison::default()
        };
        for message in fused {
            let name = message.value["estimator"].as_str().unwrap_or("?");
            if !comparison.device_estimators.iter().any(|e| e == name) {
                comparison.device_estimators.push(name.to_string());
            }
        }
        for (theirs, out) in self.device_angles(estimator).iter().zip(outputs) {
            let Some(theirs) = theirs else { continue };
            let e = out.euler();
            let ours = [e.roll, e.pitch, e.yaw].map(|a| millidegrees(f64::from(a)));
            comparison.matched += 1;
            for axis in 0..3 {
                let difference = ours[axis].abs_diff(theirs[axis]).min(i64::MAX as u64) as i64;
                // Across ±180° the same angle shows as 360° apart.
                let difference = difference.min((360_000 - difference).abs());
                comparison.largest_mdeg[axis] = comparison.largest_mdeg[axis].max(difference);
            }
        }
        comparison
    }

    /// The replay `outputs` made with `options` as an MCAP file on `out`,
    /// at the raw samples' log times: `/replay/fused` and
    /// `/replay/orientation` (frame `replay_<mode>`), beside the device's
    /// own fused frames and orientation copied from the recording.
    pub fn write_replay<W: std::io::Write + std::io::Seek>(
        &self,
        options: &crate::replay::ReplayOptions,
        outputs: &[PipelineOutput],
        out: W,
    ) -> Result<(), String> {
        use crate::record::schemas;
        let failed = |e: mcap::McapError| format!("cannot write the replay: {e}");
        let mut writer = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .profile("")
            .create(out)
            .map_err(failed)?;
        let none = BTreeMap::new();
        let fused_schema = writer
            .add_schema(
                "imu_fusion.Fused",
                "jsonschema",
                schemas::fused().to_string().as_bytes(),
            )
            .map_err(failed)?;
        let transform_schema = writer
            .add_schema(
                "foxglove.FrameTransform",
                "jsonschema",
                schemas::frame_transform().to_string().as_bytes(),
            )
            .map_err(failed)?;
        let mut channel =
            |schema: u16, topic: &str| writer.add_channel(schema, topic, "json", &none);
        let replay_fused = channel(fused_schema, "/replay/fused").map_err(failed)?;
        let replay_orientation =
            channel(transform_schema, "/replay/orientation").map_err(failed)?;
        let device_fused = channel(fused_schema, DEVICE_FUSED_TOPIC).map_err(failed)?;
        let device_orientation =
            channel(transform_schema, "/device/orientation").map_err(failed)?;
        let kind = options.mode.estimator();
        let frame = format!("replay_{}", options.mode.name());
        let flags = options.flags();
        let raw = self.topics.get(RAW_TOPIC).map_or(&[][..], Vec::as_slice);
        let mut sequence = 0u32;
        let mut write =
            |writer: &mut mcap::Writer<W>, channel_id: u16, log_time: u64, value: &Value| {
                sequence = sequence.wrapping_add(1);
                let header = mcap::records::MessageHeader {
                    channel_id,
                    sequence,
                    log_time,
                    publish_time: log_time,
                };
                writer
                    .write_to_known_channel(&header, value.to_string().as_bytes())
                    .map_err(failed)
            };
        for (message, out) in raw.iter().zip(outputs) {
            let log_time = message.log_time_ns;
            let e = out.euler();
            let displacement_m = out.displacement_m.to_array().map(f64::from);
            let fused = schemas::Fused {
                t_us: integer(&message.value, "t_us").unwrap_or(0),
                estimator: kind,
                euler_deg: [e.roll, e.pitch, e.yaw].map(f64::from),
                velocity_mps: out.velocity_mps.to_array().map(f64::from),
                displacement_m,
                direction: out.direction,
                flags,
            };
            write(
                &mut writer,
                replay_fused,
                log_time,
                &schemas::fused_message(log_time, &fused),
            )?;
            let transform =
                schemas::transform_message(log_time, &frame, out.orientation, displacement_m);
            write(&mut writer, replay_orientation, log_time, &transform)?;
        }
        for (topic, channel_id) in [
            (DEVICE_FUSED_TOPIC, device_fused),
            ("/device/orientation", device_orientation),
        ] {
            for message in self.topics.get(topic).map_or(&[][..], Vec::as_slice) {
                write(&mut writer, channel_id, message.log_time_ns, &message.value)?;
            }
        }
        writer.finish().map_err(failed)?;
        Ok(())
    }
}

/// Calls `each` with every leaf of `value` and its dotted name.
fn flatten(value: &Value, prefix: &str, each: &mut dyn FnMut(&str, String)) {
    match value {
        Value::Object(fields) => {
            for (key, field) in fields {
                let name = if prefix.is_empty() {
                    key.clone()
                } else {
                    format!("{prefix}.{key}")
                };
                flatten(field, &name, each);
            }
        }
        Value::Array(items) => {
            for (i, item) in items.iter().enumerate() {
                flatten(item, &format!("{prefix}.{i}"), each);
            }
        }
        Value::String(text) => each(prefix, text.clone()),
        Value::Null => each(prefix, String::new()),
        other => each(prefix, other.to_string()),
    }
}

/// A CSV field, quoted when it holds a comma, a quote or a line break.
fn csv_field(text: &str) -> String {
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_string()
    }
}

/// The file name of `topic`'s CSV: `/imu/raw` → `imu_raw.csv`.
pub fn channel_file_name(topic: &str) -> String {
    let name: String = topic
        .trim_start_matches('/')
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    format!("{name}.csv")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nested_fields_are_flattened_and_awkward_text_quoted() {
        let mut recording = Recording::default();
        recording.topics.insert(
            "/log".into(),
            vec![Logged {
                log_time_ns: 7,
                value: serde_json::json!({"a": {"x": 1, "y": [2, 3]}, "m": "one, \"two\""}),
            }],
        );
        assert_eq!(
            recording.channel_csv("/log"),
            "log_time_ns,a.x,a.y.0,a.y.1,m\n7,1,2,3,\"one, \"\"two\"\"\"\n"
        );
        assert_eq!(
            channel_file_name("/host/orientation/cf1"),
            "host_orientation_cf1.csv"
        );
    }

    #[test]
    fn garbage_is_no_recording() {
        assert!(read(b"not an mcap file")
            .unwrap_err()
            .contains("not an MCAP file"));
    }
}
