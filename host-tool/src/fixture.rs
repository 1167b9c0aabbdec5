//! The fixture CSV format (documented in `fixtures/README.md`): reading with
//! line-numbered errors, and writing.
//!
//! ```text
//! # key: value; key: value          metadata lines first (optional)
//! t,gx,gy,gz,ax,ay,az[,qw,qx,qy,qz][,px,py,pz][,valid]
//! 0.000000,0.0076,...
//! ```
//! `t` s (strictly increasing), `gx gy gz` °/s, `ax ay az` g (specific force,
//! +1 on the up axis at rest); ground truth optional: `qw qx qy qz` body → world
//! (East-North-Up, w first; `nan` where unknown), `px py pz` m, `valid` 1 where
//! the sample is scored.

use fusion::{Quaternion, SensorScale};
use mpu6050::{AccelRange, GyroRange, RawSample};
use std::fmt::{self, Write as _};
use std::path::Path;

/// One row of a fixture.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FixtureRow {
    /// Time, s.
    pub t_s: f64,
    /// Angular rate, °/s.
    pub gyro_dps: [f64; 3],
    /// Specific force, g.
    pub accel_g: [f64; 3],
    /// True orientation body → world (w, x, y, z), if known for this row.
    pub truth_orientation: Option<[f64; 4]>,
    /// True position, m, if known for this row.
    pub truth_position_m: Option<[f64; 3]>,
    /// Whether the row is scored (`valid` column; true when absent).
    pub valid: bool,
}

impl FixtureRow {
    /// The row's time in whole microseconds, wrapping at 2³² as the
    /// firmware's clock does.
    pub fn t_us(&self) -> u32 {
        (self.t_s * 1e6).round() as u64 as u32
    }

    /// The row as the sensor would read it at `scale` ([`raw_reading`]).
    pub fn to_raw(&self, scale: SensorScale) -> RawSample {
        raw_reading(self.gyro_dps, self.accel_g, scale)
    }

    /// The true orientation as a `fusion` quaternion.
    pub fn truth_quaternion(&self) -> Option<Quaternion> {
        self.truth_orientation
            .map(|[w, x, y, z]| Quaternion::new(w as f32, x as f32, y as f32, z as f32))
    }
}

/// Rates (°/s) and specific forces (g) as the MPU-6050 reads them at
/// `scale`: rounded to whole LSB and clamped to the 16-bit range; the
/// temperature reads 33 °C.
pub fn raw_reading(gyro_dps: [f64; 3], accel_g: [f64; 3], scale: SensorScale) -> RawSample {
    let lsb = |value: f64, per_unit: f32| to_lsb(value, per_unit).clamp(-32768.0, 32767.0) as i16;
    RawSample {
        accel_lsb: accel_g.map(|g| lsb(g, f32::from(scale.accel_lsb_per_g))),
        temperature_lsb: -1200,
        gyro_lsb: gyro_dps.map(|dps| lsb(dps, scale.gyro_lsb_per_dps())),
    }
}

/// `value` in whole LSB at `per_unit` LSB a unit, before the sensor's
/// 16-bit range clamps it.
fn to_lsb(value: f64, per_unit: f32) -> f64 {
    (value * f64::from(per_unit)).round()
}

/// Whether `value` lies beyond the full scale at `per_unit` LSB a unit, so
/// that the sensor would read its limit instead.
fn beyond_full_scale(value: f64, per_unit: f32) -> bool {
    !(-32768.0..=32767.0).contains(&to_lsb(value, per_unit))
}

/// A whole fixture: metadata and rows.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Fixture {
    /// `key: value` pairs from the leading `#` lines, in order.
    pub metadata: Vec<(String, String)>,
    /// Whether the truth columns are present.
    pub has_orientation: bool,
    /// Whether the position columns are present.
    pub has_position: bool,
    /// Whether the `valid` column is present.
    pub has_valid: bool,
    /// The rows, in time order.
    pub rows: Vec<FixtureRow>,
}

/// Why a fixture was refused.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FixtureError {
    /// 1-based line number (0 when the file could not be read at all).
    pub line: usize,
    /// What is wrong.
    pub reason: String,
}

impl fmt::Display for FixtureError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.line == 0 {
            write!(f, "{}", self.reason)
        } else {
            write!(f, "line {}: {}", self.line, self.reason)
        }
    }
}

impl std::error::Error for FixtureError {}

const REQUIRED: [&str; 7] = ["t", "gx", "gy", "gz", "ax", "ay", "az"];
const ORIENTATION: [&str; 4] = ["qw", "qx", "qy", "qz"];
const POSITION: [&str; 3] = ["px", "py", "pz"];

/// Column positions found in the header.
struct Columns {
    count: usize,
    orientation: Option<[usize; 4]>,
    position: Option<[usize; 3]>,
    valid: Option<usize>,
}

impl Columns {
    fn from_header(header: &str, line: usize) -> Result<Self, FixtureError> {
        let names: Vec<&str> = header.split(',').map(str::trim).collect();
        let err = |reason: String| FixtureError { line, reason };
        if names.len() < REQUIRED.len() || names[..REQUIRED.len()] != REQUIRED {
            return Err(err(format!(
                "header must start with {}, found {:?}",
                REQUIRED.join(","),
                header
            )));
        }
        let find = |name: &str| names.iter().position(|n| *n == name);
        for (i, name) in names.iter().enumerate() {
            if names[..i].contains(name) {
                return Err(err(format!("column {name:?} appears twice")));
            }
            let known = REQUIRED.contains(name)
                || ORIENTATION.contains(name)
                || POSITION.contains(name)
                || *name == "valid";
            if !known {
                return Err(err(format!("unknown column {name:?}")));
            }
        }
        let group = |group: &[&str]| -> Result<Option<Vec<usize>>, FixtureError> {
            let found: Vec<Option<usize>> = group.iter().map(|n| find(n)).collect();
            match (
                found.iter().all(Option::is_some),
                found.iter().any(Option::is_some),
            ) {
                (true, _) => Ok(Some(found.into_iter().flatten().collect())),
                (false, false) => Ok(None),
                (false, true) => Err(err(format!(
                    "columns {} must appear together",
                    group.join(",")
                ))),
            }
        };
        Ok(Self {
            count: names.len(),
            orientation: group(&ORIENTATION)?.map(|v| [v[0], v[1], v[2], v[3]]),
            position: group(&POSITION)?.map(|v| [v[0], v[1], v[2]]),
            valid: find("valid"),
        })
    }
}

/// Parses a fixture from its text.
pub fn parse(text: &str) -> Result<Fixture, FixtureError> {
    let mut fixture = Fixture::default();
    let mut columns: Option<Columns> = None;
    let mut previous_t: Option<f64> = None;
    for (index, raw_line) in text.lines().enumerate() {
        let line = index + 1;
        let content = raw_line.trim();
        if content.is_empty() {
            continue;
        }
        if let Some(comment) = content.strip_prefix('#') {
            if columns.is_some() {
                return Err(FixtureError {
                    line,
                    reason: "metadata lines (#) must come before the header".into(),
                });
            }
            fixture.metadata.extend(parse_metadata(comment));
            continue;
        }
        let Some(cols) = &columns else {
            let found = Columns::from_header(content, line)?;
            fixture.has_orientation = found.orientation.is_some();
            fixture.has_position = found.position.is_some();
            fixture.has_valid = found.valid.is_some();
            columns = Some(found);
            continue;
        };
        let row = parse_row(content, cols, line)?;
        if let Some(previous) = previous_t {
            if row.t_s <= previous {
                return Err(FixtureError {
                    line,
                    reason: format!(
                        "time {} s is not after the previous row's {} s",
                        row.t_s, previous
                    ),
                });
            }
        }
        previous_t = Some(row.t_s);
        fixture.rows.push(row);
    }
    if columns.is_none() {
        return Err(FixtureError {
            line: 0,
            reason: format!("no header line ({})", REQUIRED.join(",")),
        });
    }
    if fixture.rows.is_empty() {
        return Err(FixtureError {
            line: 0,
            reason: "no data rows".into(),
        });
    }
    Ok(fixture)
}

/// Reads and parses a fixture file.
pub fn read(path: &Path) -> Result<Fixture, FixtureError> {
    let text = std::fs::read_to_string(path).map_err(|e| FixtureError {
        line: 0,
        reason: format!("cannot read {}: {e}", path.display()),
    })?;
    parse(&text)
}

fn parse_metadata(comment: &str) -> Vec<(String, String)> {
    comment
        .split(';')
        .filter_map(|pair| {
            let (key, value) = pair.split_once(':')?;
            Some((key.trim().to_string(), value.trim().to_string()))
        })
        .collect()
}

fn parse_row(content: &str, cols: &Columns, line: usize) -> Result<FixtureRow, FixtureError> {
    let fields: Vec<&str> = content.split(',').map(str::trim).collect();
    let err = |reason: String| FixtureError { line, reason };
    if fields.len() != cols.count {
        return Err(err(format!(
            "expected {} fields, found {}",
            cols.count,
            fields.len()
        )));
    }
    let number = |i: usize, allow_nan: bool| -> Result<f64, FixtureError> {
        let value: f64 = fields[i]
            .parse()
            .map_err(|_| err(format!("field {} ({:?}) is not a number", i + 1, fields[i])))?;
        if value.is_finite() || (allow_nan && value.is_nan()) {
            Ok(value)
        } else {
            Err(err(format!(
                "field {} ({:?}) is not finite",
                i + 1,
                fields[i]
            )))
        }
    };
    let t_s = number(0, false)?;
    if !(0.0..4.0e9).contains(&t_s) {
        return Err(err(format!("time {t_s} s is out of range (0 to 4e9 s)")));
    }
    let triple = |start: usize| -> Result<[f64; 3], FixtureError> {
        Ok([
            number(start, false)?,
            number(start + 1, false)?,
            number(start + 2, false)?,
        ])
    };
    let truth_orientation = match cols.orientation {
        Some(idx) => {
            let q = [
                number(idx[0], true)?,
                number(idx[1], true)?,
                number(idx[2], true)?,
                number(idx[3], true)?,
            ];
            if q.iter().any(|c| c.is_nan()) {
                None
            } else {
                let norm = q.iter().map(|c| c * c).sum::<f64>().sqrt();
                if (norm - 1.0).abs() > 0.01 {
                    return Err(err(format!("quaternion norm {norm:.4} is not 1")));
                }
                Some(q)
            }
        }
        None => None,
    };
    let truth_position_m = match cols.position {
        Some(idx) => {
            let p = [
                number(idx[0], true)?,
                number(idx[1], true)?,
                number(idx[2], true)?,
            ];
            (!p.iter().any(|c| c.is_nan())).then_some(p)
        }
        None => None,
    };
    let valid = match cols.valid {
        Some(i) => match fields[i] {
            "1" => true,
            "0" => false,
            other => return Err(err(format!("valid must be 0 or 1, found {other:?}"))),
        },
        None => true,
    };
    Ok(FixtureRow {
        t_s,
        gyro_dps: triple(1)?,
        accel_g: triple(4)?,
        truth_orientation,
        truth_position_m,
        valid,
    })
}

impl Fixture {
    /// The rate the rows arrive at, Hz: metadata `rate_hz`, or else the
    /// mean interval between the rows (200 for fewer than two rows).
    pub fn rate_hz(&self) -> u16 {
        if let Some(rate) = self
            .metadata_value("rate_hz")
            .and_then(|v| v.trim().parse::<f64>().ok())
        {
            return rate.round().clamp(1.0, f64::from(u16::MAX)) as u16;
        }
        match (self.rows.first(), self.rows.last()) {
            (Some(first), Some(last)) if self.rows.len() > 1 && last.t_s > first.t_s => {
                let interval = (last.t_s - first.t_s) / (self.rows.len() - 1) as f64;
                (1.0 / interval).round().clamp(1.0, f64::from(u16::MAX)) as u16
            }
            _ => 200,
        }
    }

    /// The sensitivities the rows are read at: the full scales of metadata
    /// `gyro_fs_dps` and `accel_fs_g` (a generated fixture, an exported
    /// recording), else those of an MPU-6050 set to the smallest full scales
    /// that hold the rows (with 5 % to spare): wider ones for the real
    /// recordings.
    pub fn sensor_scale(&self) -> SensorScale {
        let stated = |key: &str| {
            self.metadata_value(key)
                .and_then(|v| v.trim().parse::<u32>().ok())
        };
        let gyro_stated = stated("gyro_fs_dps").and_then(GyroRange::from_full_scale_dps);
        let accel_stated = stated("accel_fs_g").and_then(AccelRange::from_full_scale_g);
        if let (Some(gyro), Some(accel)) = (gyro_stated, accel_stated) {
            return mpu6050::range::scale(gyro, accel);
        }
        let largest = |values: fn(&FixtureRow) -> [f64; 3]| {
            self.rows
                .iter()
                .flat_map(&values)
                .filter(|v| v.is_finite())
                .fold(0.0f64, |m, v| m.max(v.abs()))
        };
        let gyro = largest(|row| row.gyro_dps) * 1.05;
        let accel = largest(|row| row.accel_g) * 1.05;
        let gyro_range = GyroRange::ALL
            .into_iter()
            .find(|r| f64::from(r.full_scale_dps()) >= gyro)
            .unwrap_or(GyroRange::Dps2000);
        let accel_range = AccelRange::ALL
            .into_iter()
            .find(|r| f64::from(r.full_scale_g()) >= accel)
            .unwrap_or(AccelRange::G16);
        mpu6050::range::scale(gyro_range, accel_range)
    }

    /// How many of the rows' rates and forces lie beyond the full scales of
    /// `scale`: the sensor would read its limit, and [`FixtureRow::to_raw`]
    /// clamps them so.
    pub fn values_beyond_full_scale(&self, scale: SensorScale) -> usize {
        let gyro = scale.gyro_lsb_per_dps();
        let accel = f32::from(scale.accel_lsb_per_g);
        self.rows
            .iter()
            .map(|row| {
                let gyro_beyond = row.gyro_dps.iter().filter(|&&v| beyond_full_scale(v, gyro));
                let accel_beyond = row.accel_g.iter().filter(|&&v| beyond_full_scale(v, accel));
                gyro_beyond.count() + accel_beyond.count()
            })
            .sum()
    }

    /// The value of metadata `key`, if present.
    pub fn metadata_value(&self, key: &str) -> Option<&str> {
        self.metadata
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }

    /// The fixture as CSV text (the inverse of [`parse`]).
    pub fn to_csv(&self) -> String {
        let mut out = String::new();
        for (key, value) in &self.metadata {
            let _ = writeln!(out, "# {key}: {value}");
        }
        let mut header = REQUIRED.join(",");
        if self.has_orientation {
            header.push(',');
            header.push_str(&ORIENTATION.join(","));
        }
        if self.has_position {
            header.push(',');
            header.push_str(&POSITION.join(","));
        }
        if self.has_valid {
            header.push_str(",valid");
        }
        out.push_str(&header);
        out.push('\n');
        for row in &self.rows {
            let _ = write!(
                out,
                "{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6}",
                row.t_s,
                row.gyro_dps[0],
                row.gyro_dps[1],
                row.gyro_dps[2],
                row.accel_g[0],
                row.accel_g[1],
                row.accel_g[2]
            );
            if self.has_orientation {
                match row.truth_orientation {
                    Some(q) => {
                        let _ = write!(out, ",{:.6},{:.6},{:.6},{:.6}", q[0], q[1], q[2], q[3]);
                    }
                    None => out.push_str(",nan,nan,nan,nan"),
                }
            }
            if self.has_position {
                match row.truth_position_m {
                    Some(p) => {
                        let _ = write!(out, ",{:.6},{:.6},{:.6}", p[0], p[1], p[2]);
                    }
                    None => out.push_str(",nan,nan,nan"),
                }
            }
            if self.has_valid {
                out.push_str(if row.valid { ",1" } else { ",0" });
            }
            out.push('\n');
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = "# source: test; rate_hz: 100\n\
        t,gx,gy,gz,ax,ay,az,qw,qx,qy,qz,valid\n\
        0.00,0.1,0.2,0.3,0.0,0.0,1.0,1,0,0,0,0\n\
        0.01,0.1,0.2,0.3,0.0,0.0,1.0,nan,nan,nan,nan,1\n";

    #[test]
    fn parses_metadata_truth_and_valid() {
        let f = parse(GOOD).unwrap();
        assert_eq!(f.metadata_value("rate_hz"), Some("100"));
        assert_eq!(f.rows.len(), 2);
        assert_eq!(f.rows[0].truth_orientation, Some([1.0, 0.0, 0.0, 0.0]));
        assert_eq!(f.rows[1].truth_orientation, None);
        assert!(!f.rows[0].valid && f.rows[1].valid);
        assert_eq!(f.rows[1].t_us(), 10_000);
        assert_eq!(f.rate_hz(), 100);
        assert_eq!(f.sensor_scale(), fusion::SensorScale::default());
    }

    #[test]
    fn the_scale_fits_the_largest_reading_and_the_rate_the_rows() {
        let f = parse(
            "t,gx,gy,gz,ax,ay,az
0,0,300,0,0,0,1
0.004,0,0,-1200,0,-5,1
",
        )
        .unwrap();
        let scale = f.sensor_scale();
        assert_eq!(scale.gyro_lsb_per_ten_dps, 164); // ±2000 °/s
        assert_eq!(scale.accel_lsb_per_g, 4096); // ±8 g
        assert_eq!(f.rate_hz(), 250);
    }

    #[test]
    fn round_trips_through_csv() {
        let f = parse(GOOD).unwrap();
        assert_eq!(parse(&f.to_csv()).unwrap(), f);
    }

    fn error_of(text: &str) -> FixtureError {
        parse(text).unwrap_err()
    }

    #[test]
    fn malformed_input_is_refused_with_its_line() {
        let header = "t,gx,gy,gz,ax,ay,az\n";
        assert_eq!(error_of(&format!("{header}0,1,2,3,4,5\n")).line, 2);
        let e = error_of(&format!("{header}0,1,2,3,4,5,6\n0.1,1,x,3,4,5,6\n"));
        assert_eq!(e.line, 3);
        assert!(e.reason.contains("not a number"), "{e}");
        let e = error_of(&format!("{header}0.1,1,2,3,4,5,6\n0.1,1,2,3,4,5,6\n"));
        assert!(e.to_string().starts_with("line 3: time"), "{e}");
        assert!(error_of(&format!("{header}0,nan,2,3,4,5,6\n"))
            .reason
            .contains("not finite"));
        assert!(error_of("t,gx,gy\n").reason.contains("header"));
        assert!(error_of("t,gx,gy,gz,ax,ay,az,qw\n")
            .reason
            .contains("together"));
        assert!(error_of("t,gx,gy,gz,ax,ay,az,foo\n")
            .reason
            .contains("unknown"));
        assert!(error_of(header).reason.contains("no data"));
        assert!(error_of("").reason.contains("no header"));
        let e = error_of("t,gx,gy,gz,ax,ay,az,qw,qx,qy,qz\n0,0,0,0,0,0,1,2,0,0,0\n");
        assert!(e.reason.contains("norm"), "{e}");
        let e = error_of(&format!("{header}0,1,2,3,4,5,6\n# late\n"));
        assert_eq!(e.line, 3);
    }
}
