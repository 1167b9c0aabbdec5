//! The JSON schemas of a recording's channels, typed field by field as
//! Foxglove's JSON-schema parser requires (it refuses a property without a
//! `type`), with enumerations as readable strings and units in the names.
//! `foxglove.FrameTransform` and `foxglove.Log` are Foxglove's own
//! definitions, so its 3D and Log panels take them as they are.

use fusion::{Direction, EstimatorKind};
use protocol::EventKind;
use serde_json::{json, Map, Value};

/// Flag names of `imu_fusion.Fused.flags`, with their bits in the frame.
pub const FLAGS: [(&str, u8); 6] = [
    ("subtract_average", protocol::flags::SUBTRACT_AVERAGE),
    ("median", protocol::flags::MEDIAN),
    ("average", protocol::flags::AVERAGE),
    ("noise_gate", protocol::flags::NOISE_GATE),
    ("calibrating", protocol::flags::CALIBRATING),
    ("level", protocol::flags::LEVEL),
];

/// The flags of a frame as named booleans.
pub fn flags_object(flags: u8) -> Value {
    FLAGS
        .iter()
        .map(|&(name, bit)| (name.to_string(), Value::Bool(flags & bit != 0)))
        .collect::<Map<_, _>>()
        .into()
}

/// An event's value in words: the estimator and smoothing of a mode
/// change, the WHO_AM_I of a sensor, the code of an error.
pub fn event_detail(kind: EventKind, value: u16) -> String {
    match kind {
        EventKind::ModeChanged => {
            let estimator = EstimatorKind::from_code((value & 0xff) as u8)
                .map_or("unknown estimator", EstimatorKind::name);
            let flags = (value >> 8) as u8;
            let on: Vec<&str> = FLAGS
                .iter()
                .filter(|&&(_, bit)| flags & bit != 0)
                .map(|&(name, _)| name)
                .collect();
            format!(
                "estimator {estimator}; {}",
                if on.is_empty() {
                    "no smoothing".to_string()
                } else {
                    on.join(", ")
                }
            )
        }
        EventKind::SensorReady => format!("WHO_AM_I 0x{value:02x}"),
        EventKind::Error => match protocol::error_code::describe(value) {
            Some(meaning) => format!("error code {value}: {meaning}"),
            None => format!("error code {value}"),
        },
        EventKind::CalibrationStarted | EventKind::CalibrationDone | EventKind::SensorLost => {
            String::new()
        }
    }
}

/// `{x, y, z}` of a vector.
pub fn xyz<T: Into<Value> + Copy>(v: [T; 3]) -> Value {
    json!({"x": v[0].into(), "y": v[1].into(), "z": v[2].into()})
}

/// A Foxglove `time`: seconds and nanoseconds since the Unix epoch.
pub fn timestamp(ns: u64) -> Value {
    json!({"sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000})
}

fn typed(kind: &str, description: &str) -> Value {
    json!({"type": kind, "description": description})
}

fn time_schema() -> Value {
    json!({
        "type": "object",
        "title": "time",
        "description": "Host time of the sample: the device clock anchored to the host's at the first frame",
        "properties": {
            "sec": {"type": "integer", "minimum": 0},
            "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999}
        }
    })
}

fn vector_schema(kind: &str, description: &str) -> Value {
    json!({
        "type": "object",
        "description": description,
        "properties": {"x": {"type": kind}, "y": {"type": kind}, "z": {"type": kind}}
    })
}

fn object(title: &str, description: &str, properties: Value) -> Value {
    json!({"title": title, "description": description, "type": "object", "properties": properties})
}

fn string_enum(description: &str, values: Vec<&str>) -> Value {
    json!({"type": "string", "description": description, "enum": values})
}

/// `imu_fusion.RawImu`: one MPU-6050 sample as it was read, and in units.
pub fn raw_imu() -> Value {
    object(
        "imu_fusion.RawImu",
        "One MPU-6050 sample: the registers as read (LSB) and in units at the device's full scales",
        json!({
            "timestamp": time_schema(),
            "t_us": typed("integer", "Device clock, µs, wrapping at 2^32"),
            "accel_lsb": vector_schema("integer", "Accelerometer, LSB (body axes)"),
            "gyro_lsb": vector_schema("integer", "Gyroscope, LSB (body axes)"),
            "temperature_lsb": typed("integer", "Die temperature, LSB"),
            "accel_g": vector_schema("number", "Accelerometer, g (body axes)"),
            "gyro_dps": vector_schema("number", "Gyroscope, °/s (body axes)"),
            "temperature_c": typed("number", "Die temperature, °C"),
        }),
    )
}

/// `imu_fusion.Fused`: one estimate of orientation and motion.
pub fn fused() -> Value {
    let flags: Map<String, Value> = FLAGS
        .iter()
        .map(|&(name, _)| (name.to_string(), json!({"type": "boolean"})))
        .collect();
    object(
        "imu_fusion.Fused",
        "One fused estimate: orientation as Z-Y-X Euler angles, world-frame (East-North-Up) velocity and displacement, direction of travel",
        json!({
            "timestamp": time_schema(),
            "t_us": typed("integer", "Device clock, µs, wrapping at 2^32"),
            "estimator": string_enum(
                "The estimator that made it",
                EstimatorKind::ALL.iter().map(|k| k.name()).collect(),
            ),
            "roll_deg": typed("number", "Roll about x, degrees"),
            "pitch_deg": typed("number", "Pitch about y, degrees (nose down positive)"),
            "yaw_deg": typed("number", "Yaw about z, degrees, relative to the start"),
            "velocity_mps": vector_schema("number", "Velocity, m/s (world axes)"),
            "displacement_m": vector_schema("number", "Displacement since the start or the last reset, m (world axes)"),
            "direction": string_enum(
                "Direction of travel along the world axes, or rest",
                Direction::ALL.iter().map(|d| d.label()).collect(),
            ),
            "flags": {
                "type": "object",
                "description": "The smoothing and calibration in effect",
                "properties": flags
            },
        }),
    )
}

/// `imu_fusion.Event`: something the device reports once.
pub fn event() -> Value {
    object(
        "imu_fusion.Event",
        "A device event (docs/protocol.md)",
        json!({
            "timestamp": time_schema(),
            "t_us": typed("integer", "Device clock, µs, wrapping at 2^32"),
            "kind": string_enum(
                "What happened",
                EventKind::ALL.iter().map(|k| k.name()).collect(),
            ),
            "value": typed(
                "integer",
                "mode_changed: estimator code | flags << 8; sensor_ready: WHO_AM_I; error: the error code",
            ),
            "detail": typed(
                "string",
                "The value in words, e.g. \"estimator kalman; subtract_average, noise_gate\"",
            ),
        }),
    )
}

/// Foxglove's `foxglove.FrameTransform`.
pub fn frame_transform() -> Value {
    object(
        "foxglove.FrameTransform",
        "A transform between two reference frames in 3D space",
        json!({
            "timestamp": time_schema(),
            "parent_frame_id": typed("string", "Name of the parent frame"),
            "child_frame_id": typed("string", "Name of the child frame"),
            "translation": vector_schema("number", "Translation component of the transform, m"),
            "rotation": {
                "type": "object",
                "description": "Rotation component of the transform (body to world)",
                "properties": {
                    "x": {"type": "number"}, "y": {"type": "number"},
                    "z": {"type": "number"}, "w": {"type": "number"}
                }
            },
        }),
    )
}

/// Foxglove's `foxglove.Log`.
pub fn log() -> Value {
    object(
        "foxglove.Log",
        "A log message",
        json!({
            "timestamp": time_schema(),
            "level": {
                "type": "integer",
                "description": "Log level: 0 unknown, 1 debug, 2 info, 3 warning, 4 error, 5 fatal",
                "oneOf": [
                    {"title": "UNKNOWN", "const": 0}, {"title": "DEBUG", "const": 1},
                    {"title": "INFO", "const": 2}, {"title": "WARNING", "const": 3},
                    {"title": "ERROR", "const": 4}, {"title": "FATAL", "const": 5}
                ]
            },
            "message": typed("string", "Log message"),
            "name": typed("string", "Process or node name"),
            "file": typed("string", "Filename"),
            "line": typed("integer", "Line number in the file"),
        }),
    )
}

/// The frame the transforms hang from (East-North-Up).
pub const WORLD_FRAME: &str = "world";

/// What an `imu_fusion.Fused` message says.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fused {
    /// Device clock, µs.
    pub t_us: u32,
    /// The estimator that made it.
    pub estimator: EstimatorKind,
    /// Roll, pitch, yaw, degrees.
    pub euler_deg: [f64; 3],
    /// Velocity, m/s (world axes).
    pub velocity_mps: [f64; 3],
    /// Displacement, m (world axes).
    pub displacement_m: [f64; 3],
    /// Direction of travel.
    pub direction: Direction,
    /// The protocol's flags.
    pub flags: u8,
}

/// An `imu_fusion.Fused` message logged at `log_time` (ns).
pub fn fused_message(log_time: u64, fused: &Fused) -> Value {
    json!({
        "timestamp": timestamp(log_time),
        "t_us": fused.t_us,
        "estimator": fused.estimator.name(),
        "roll_deg": fused.euler_deg[0],
        "pitch_deg": fused.euler_deg[1],
        "yaw_deg": fused.euler_deg[2],
        "velocity_mps": xyz(fused.velocity_mps),
        "displacement_m": xyz(fused.displacement_m),
        "direction": fused.direction.label(),
        "flags": flags_object(fused.flags),
    })
}

/// A `foxglove.FrameTransform` from `world` to `child_frame` (each estimate
/// has its own child frame: Foxglove keeps one transform per frame pair),
/// the displacement as its translation.
pub fn transform_message(
    log_time: u64,
    child_frame: &str,
    q: fusion::Quaternion,
    displacement_m: [f64; 3],
) -> Value {
    json!({
        "timestamp": timestamp(log_time),
        "parent_frame_id": WORLD_FRAME,
        "child_frame_id": child_frame,
        "translation": xyz(displacement_m),
        "rotation": {"x": q.x, "y": q.y, "z": q.z, "w": q.w},
    })
}
