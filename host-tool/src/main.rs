//! `host-tool`: replay fixtures through `fusion`, generate fixtures, report the
//! thesis's error tables.

use clap::{Parser, Subcommand};
use host_tool::replay::{self, Mode, ReplayOptions};
use host_tool::{fixture, generate, metrics, sim};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "host-tool", version, about = "imu-fusion host tool")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a fixture CSV through the fusion pipeline and write the estimates.
    Replay {
        /// Input fixture (t,gx,gy,gz,ax,ay,az[,truth…]).
        input: PathBuf,
        /// raw, avgsub, accel, cf1, cf2 or kalman.
        #[arg(long, default_value = "kalman")]
        mode: Mode,
        /// Median filter (3 samples).
        #[arg(long)]
        median: bool,
        /// Average smoothing (current and previous sample).
        #[arg(long)]
        average: bool,
        /// Noise gate (thesis "optimization" mode).
        #[arg(long)]
        gate: bool,
        /// Length of the leading stationary calibration window, s.
        #[arg(long, default_value_t = 5.0)]
        calib: f32,
        /// Calibrate the gyro only: for a device that rests tilted while it
        /// calibrates (the accelerometer offsets assume it lies level).
        #[arg(long)]
        no_accel_calib: bool,
        /// Output CSV (t,roll,pitch,yaw,qw,qx,qy,qz,vx,vy,vz,dx,dy,dz,dir).
        #[arg(long)]
        out: PathBuf,
    },
    /// Turn a motion script into an MPU-6050-like fixture with ground truth.
    Generate {
        /// Motion script (see fixtures/README.md).
        script: PathBuf,
        /// Output fixture CSV.
        #[arg(long)]
        out: PathBuf,
    },
    /// Run the real firmware in the simulator (simavr) with a simulated MPU-6050
    /// replaying a fixture, and show its serial output as it comes.
    Sim {
        /// Fixture the simulated sensor replays.
        fixture: PathBuf,
        /// Simulated seconds to run.
        #[arg(long, default_value_t = 10.0)]
        seconds: f64,
        /// Firmware ELF (default: the release build of firmware-avr).
        #[arg(long)]
        elf: Option<PathBuf>,
        /// Fault: no sensor on the bus.
        #[arg(long)]
        absent: bool,
        /// Fault: the sensor disappears at FROM s and comes back at TO s.
        #[arg(long, value_name = "FROM,TO", value_parser = parse_span)]
        vanish: Option<(f64, f64)>,
        /// Fault: the sensor reads all 0xFF between FROM s and TO s.
        #[arg(long, value_name = "FROM,TO", value_parser = parse_span)]
        ones: Option<(f64, f64)>,
        /// Fault: WHO_AM_I answers this (0x70, 0x72, 0x98 are clones).
        #[arg(long, value_parser = parse_byte)]
        who_am_i: Option<u8>,
    },
    /// Print the thesis's error table (Table 4.1) for a stationary fixture, and
    /// the inclination RMSE of every mode when it has ground truth.
    Report {
        /// Input fixture.
        input: PathBuf,
        /// Length of the leading stationary calibration window, s.
        #[arg(long, default_value_t = 5.0)]
        calib: f32,
        /// Calibrate the gyro only (see `replay --no-accel-calib`).
        #[arg(long)]
        no_accel_calib: bool,
        /// Run every mode with the noise gate (the thesis's optimization mode,
        /// which also resets the velocity at rest).
        #[arg(long)]
        gate: bool,
    },
}

fn main() -> ExitCode {
    match run(Cli::parse().command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("host-tool: error: {message}");
            ExitCode::FAILURE
        }
    }
}

fn run(command: Command) -> Result<(), String> {
    match command {
        Command::Replay {
            input,
            mode,
            median,
            average,
            gate,
            calib,
            no_accel_calib,
            out,
        } => {
            let fixture = read_fixture(&input)?;
            let options = ReplayOptions {
                mode,
                median,
                average,
                gate,
                calibration_s: calib,
                calibrate_accel: !no_accel_calib,
            };
            let outputs = replay::run(&fixture, &options);
            replay::write_atomically(&out, &replay::to_csv(&fixture, &outputs))
                .map_err(|e| format!("cannot write {}: {e}", out.display()))?;
            let last = outputs.last().expect("a parsed fixture has rows");
            let e = last.euler();
            let d = last.displacement_m;
            println!(
                "{}: {} samples, mode {}; final roll {:.2}°, pitch {:.2}°, yaw {:.2}°, \
                 displacement ({:.3}, {:.3}, {:.3}) m; wrote {}",
                input.display(),
                outputs.len(),
                mode.name(),
                e.roll_deg,
                e.pitch_deg,
                e.yaw_deg,
                d.x,
                d.y,
                d.z,
                out.display()
            );
            Ok(())
        }
        Command::Generate { script, out } => {
            let text = std::fs::read_to_string(&script)
                .map_err(|e| format!("cannot read {}: {e}", script.display()))?;
            let parsed =
                generate::parse_script(&text).map_err(|e| format!("{}: {e}", script.display()))?;
            let name = script
                .file_name()
                .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
            let recording = generate::generate(&parsed, &name);
            replay::write_atomically(&out, &recording.to_csv())
                .map_err(|e| format!("cannot write {}: {e}", out.display()))?;
            println!(
                "{}: {} samples over {:.1} s at {} Hz; wrote {}",
                script.display(),
                recording.rows.len(),
                parsed.duration_s(),
                parsed.sensor.rate_hz,
                out.display()
            );
            Ok(())
        }
        Command::Sim {
            fixture,
            seconds,
            elf,
            absent,
            vanish,
            ones,
            who_am_i,
        } => {
            let recording = read_fixture(&fixture)?;
            let faults = sim::Faults {
                absent,
                vanish,
                ones,
                who_am_i,
            };
            let elf = elf.unwrap_or_else(sim::default_elf);
            let mut simulation = sim::Simulation::new(&elf, recording, faults)?;
            let started = std::time::Instant::now();
            let mut stdout = std::io::stdout();
            simulation.run_for(seconds, |bytes| {
                use std::io::Write;
                let _ = stdout.write_all(bytes);
                let _ = stdout.flush();
            });
            let activity = simulation.sensor().activity().clone();
            eprintln!(
                "host-tool sim: {:.1} s simulated in {:.1} s; sensor made {} samples, the firmware read {} ({} overwritten unread); {} resets",
                simulation.now_s(),
                started.elapsed().as_secs_f64(),
                activity.samples_made,
                activity.samples_read,
                activity.samples_overwritten,
                simulation.resets()
            );
            Ok(())
        }
        Command::Report {
            input,
            calib,
            no_accel_calib,
            gate,
        } => {
            let fixture = read_fixture(&input)?;
            println!("{}: {} samples", input.display(), fixture.rows.len());
            println!(
                "{:<8} {:>9} {:>9} {:>9} {:>9} {:>11} {:>12}",
                "mode", "roll °", "pitch °", "yaw °", "mean °", "displ. m", "incl. RMSE °"
            );
            for mode in Mode::ALL {
                let options = ReplayOptions {
                    calibration_s: calib,
                    calibrate_accel: !no_accel_calib,
                    gate,
                    ..ReplayOptions::new(mode)
                };
                let outputs = replay::run(&fixture, &options);
                let drift = metrics::stationary_drift(&fixture, &outputs, calib as f64);
                let rmse = metrics::inclination_rmse(&fixture, &outputs);
                let cell = |v: Option<f64>, digits: usize| {
                    v.map_or_else(|| "-".to_string(), |v| format!("{v:.digits$}"))
                };
                println!(
                    "{:<8} {:>9} {:>9} {:>9} {:>9} {:>11} {:>12}",
                    mode.name(),
                    cell(drift.map(|d| d.roll_deg), 3),
                    cell(drift.map(|d| d.pitch_deg), 3),
                    cell(drift.map(|d| d.yaw_deg), 3),
                    cell(drift.map(|d| d.mean_angle_deg()), 3),
                    cell(drift.map(|d| d.displacement_m), 4),
                    cell(rmse, 2),
                );
            }
            println!(
                "drift = |value(calib + 61 s) − value(calib + 1 s)| (thesis Chapter 4); \
                 RMSE over valid rows with ground truth; noise gate {}",
                if gate {
                    "on"
                } else {
                    "off (--gate resets the velocity at rest)"
                }
            );
            Ok(())
        }
    }
}

/// `FROM,TO` in seconds.
fn parse_span(text: &str) -> Result<(f64, f64), String> {
    let (from, to) = text.split_once(',').ok_or("expected FROM,TO")?;
    let number = |s: &str| s.trim().parse::<f64>().map_err(|e| format!("{s:?}: {e}"));
    Ok((number(from)?, number(to)?))
}

/// A byte, decimal or 0x-hexadecimal.
fn parse_byte(text: &str) -> Result<u8, String> {
    match text.strip_prefix("0x") {
        Some(hex) => u8::from_str_radix(hex, 16),
        None => text.parse(),
    }
    .map_err(|e| format!("{text:?}: {e}"))
}

fn read_fixture(path: &std::path::Path) -> Result<fixture::Fixture, String> {
    fixture::read(path).map_err(|e| format!("{}: {e}", path.display()))
}
