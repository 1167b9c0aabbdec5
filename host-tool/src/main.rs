//! `host-tool`: replay fixtures through `fusion`, generate fixtures, report the
//! thesis's error tables, run the firmware in the simulator (`sim`), and
//! record a board's binary stream to MCAP (`record`).

use clap::{Parser, Subcommand};
use host_tool::replay::{self, Mode, Numeric, ReplayOptions};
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
        /// Length of the leading stationary calibration window, s (up to 65).
        #[arg(long, default_value_t = 5.0, value_parser = parse_calibration_s)]
        calib: f64,
        /// The device lies level while it calibrates: subtract the
        /// accelerometer's offsets too (the thesis's stationary test). By
        /// default only the gyroscope's bias is, so that a device resting
        /// tilted reads its real tilt.
        #[arg(long)]
        level: bool,
        /// Arithmetic: fixed (what the firmware runs, bit for bit) or f32.
        #[arg(long, default_value = "fixed")]
        numeric: Numeric,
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
        /// Bridge the simulated serial port to a pseudo-terminal (its path is
        /// printed) and pace the simulation to real time, so that `record`,
        /// picocom or screen can open it as they would a board. Runs until
        /// Ctrl-C unless --seconds is given.
        #[arg(long)]
        pty: bool,
    },
    /// Record the firmware's binary stream from a serial port (a board, or the
    /// pseudo-terminal of `sim --pty`) to an MCAP file.
    Record {
        /// Serial port, e.g. /dev/ttyACM0 or /dev/pts/3.
        #[arg(long)]
        port: String,
        /// Baud rate.
        #[arg(long, default_value_t = 115_200)]
        baud: u32,
        /// Output MCAP file.
        #[arg(long)]
        out: PathBuf,
        /// Stop after this many seconds (default: at Ctrl-C).
        #[arg(long)]
        duration: Option<f64>,
    },
    /// Print the thesis's error table (Table 4.1) for a stationary fixture, and
    /// the inclination RMSE of every mode when it has ground truth.
    Report {
        /// Input fixture.
        input: PathBuf,
        /// Length of the leading stationary calibration window, s (up to 65).
        #[arg(long, default_value_t = 5.0, value_parser = parse_calibration_s)]
        calib: f64,
        /// The device lies level while it calibrates (see `replay --level`).
        #[arg(long)]
        level: bool,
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
            level,
            numeric,
            out,
        } => {
            let fixture = read_fixture(&input)?;
            let options = ReplayOptions {
                mode,
                median,
                average,
                gate,
                calibration_ms: (calib * 1000.0).round() as u16,
                assume_level: level,
                numeric,
            };
            let outputs = replay::run(&fixture, &options);
            replay::write_atomically(&out, &replay::to_csv(&fixture, &outputs))
                .map_err(|e| format!("cannot write {}: {e}", out.display()))?;
            let last = outputs.last().expect("a parsed fixture has rows");
            let e = last.euler();
            let d = last.displacement_m;
            println!(
                "{}: {} samples, mode {} in {}; final roll {:.2}°, pitch {:.2}°, yaw {:.2}°, \
                 displacement ({:.3}, {:.3}, {:.3}) m; wrote {}",
                input.display(),
                outputs.len(),
                mode.name(),
                numeric.name(),
                e.roll,
                e.pitch,
                e.yaw,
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
            pty,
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
            if pty {
                let limit = seconds_given(&std::env::args().collect::<Vec<_>>()).then_some(seconds);
                sim_over_pty(&mut simulation, limit)?;
            } else {
                let mut stdout = std::io::stdout();
                simulation.run_for(seconds, |bytes| {
                    use std::io::Write;
                    let _ = stdout.write_all(bytes);
                    let _ = stdout.flush();
                });
            }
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
        Command::Record {
            port,
            baud,
            out,
            duration,
        } => record(&port, baud, &out, duration),
        Command::Report {
            input,
            calib,
            level,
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
                    calibration_ms: (calib * 1000.0).round() as u16,
                    assume_level: level,
                    gate,
                    ..ReplayOptions::new(mode)
                };
                let outputs = replay::run(&fixture, &options);
                let drift = metrics::stationary_drift(&fixture, &outputs, calib);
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

/// Whether `--seconds` was on the command line (in pty mode it otherwise runs
/// until Ctrl-C).
fn seconds_given(args: &[String]) -> bool {
    args.iter()
        .any(|a| a == "--seconds" || a.starts_with("--seconds="))
}

/// Set by Ctrl-C.
static STOP: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

fn stop_on_ctrl_c() -> Result<(), String> {
    ctrlc::set_handler(|| STOP.store(true, std::sync::atomic::Ordering::SeqCst))
        .map_err(|e| format!("cannot catch Ctrl-C: {e}"))
}

fn stopped() -> bool {
    STOP.load(std::sync::atomic::Ordering::SeqCst)
}

/// Runs `simulation` paced to real time with its UART on a pseudo-terminal.
fn sim_over_pty(simulation: &mut sim::Simulation, limit_s: Option<f64>) -> Result<(), String> {
    use serialport::SerialPort;
    use std::io::{Read, Write};
    let (mut master, slave) =
        serialport::TTYPort::pair().map_err(|e| format!("cannot open a pseudo-terminal: {e}"))?;
    let path = slave.name().ok_or("the pseudo-terminal has no name")?;
    println!("pty: {path}");
    let _ = std::io::stdout().flush();
    stop_on_ctrl_c()?;
    let started = std::time::Instant::now();
    const SLICE_S: f64 = 0.002;
    while !stopped() && limit_s.is_none_or(|limit| simulation.now_s() < limit) {
        let mut output = Vec::new();
        simulation.run_for(SLICE_S, |bytes| output.extend_from_slice(bytes));
        if !output.is_empty() {
            master
                .write_all(&output)
                .map_err(|e| format!("pty write: {e}"))?;
        }
        if master.bytes_to_read().unwrap_or(0) > 0 {
            let mut typed = [0u8; 64];
            if let Ok(n) = master.read(&mut typed) {
                simulation.send(&typed[..n]);
            }
        }
        // Real time: never run ahead of the wall clock.
        let ahead = simulation.now_s() - started.elapsed().as_secs_f64();
        if ahead > 0.0 {
            std::thread::sleep(std::time::Duration::from_secs_f64(ahead));
        }
    }
    drop(slave);
    Ok(())
}

/// `host-tool record`.
fn record(
    port: &str,
    baud: u32,
    out: &std::path::Path,
    duration: Option<f64>,
) -> Result<(), String> {
    use host_tool::record::Recorder;
    use std::io::{Read, Write};
    let mut serial = serialport::new(port, baud)
        .timeout(std::time::Duration::from_millis(100))
        .open()
        .map_err(|e| format!("cannot open {port}: {e}"))?;
    let file =
        std::fs::File::create(out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    let mut recorder = Recorder::new(std::io::BufWriter::new(file)).map_err(|e| e.to_string())?;
    stop_on_ctrl_c()?;
    let mut decoder = protocol::Decoder::new();
    // Ask for frames, and ask again while none come: opening the port resets
    // an Uno (DTR), whose bootloader then swallows the first key for a second
    // or two, and a board that reset is back in text mode.
    let mut asked_at: Option<std::time::Instant> = None;
    let mut last_frame_at: Option<std::time::Instant> = None;
    const ASK_AGAIN: std::time::Duration = std::time::Duration::from_secs(1);
    let started = std::time::Instant::now();
    let mut last_status = started;
    let mut last_raw = (0u64, started);
    let mut rate_hz = 0.0;
    let spinner = ['|', '/', '-', '\\'];
    let mut buffer = [0u8; 1024];
    let mut ending = None;
    while !stopped() && duration.is_none_or(|d| started.elapsed().as_secs_f64() < d) {
        let silent = last_frame_at.is_none_or(|at| at.elapsed() > ASK_AGAIN);
        if silent && asked_at.is_none_or(|at| at.elapsed() > ASK_AGAIN) {
            serial
                .write_all(b"X")
                .map_err(|e| format!("cannot write to {port}: {e}"))?;
            asked_at = Some(std::time::Instant::now());
        }
        let n = match serial.read(&mut buffer) {
            Ok(0) => continue,
            Ok(n) => n,
            Err(e) if e.kind() == std::io::ErrorKind::TimedOut => 0,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => {
                ending = Some(format!("{port} went away ({e}); the recording ends here"));
                break;
            }
        };
        let mut failure = None;
        decoder.feed(&buffer[..n], |frame| {
            if let Ok(frame) = frame {
                last_frame_at = Some(std::time::Instant::now());
                if let Err(e) = recorder.record(&frame) {
                    failure = Some(e.to_string());
                }
            }
        });
        if let Some(e) = failure {
            ending = Some(format!("cannot write {}: {e}", out.display()));
            break;
        }
        recorder.flush_if_due().map_err(|e| e.to_string())?;
        if last_status.elapsed().as_millis() >= 500 {
            let counts = recorder.counts();
            let window = last_raw.1.elapsed().as_secs_f64();
            rate_hz = (counts.raw - last_raw.0) as f64 / window.max(1e-9);
            last_raw = (counts.raw, std::time::Instant::now());
            last_status = std::time::Instant::now();
            let stats = decoder.stats();
            let turn = spinner[(started.elapsed().as_millis() / 500) as usize % 4];
            eprint!(
                "\r{turn} recording {}: {rate_hz:.0} Hz, {} frames, {} dropped, {} CRC errors, {:.1} s   ",
                out.display(),
                stats.frames,
                stats.dropped,
                stats.crc_errors,
                started.elapsed().as_secs_f64()
            );
        }
    }
    let _ = serial.write_all(b"T"); // back to text for the next terminal
    if let Some(message) = &ending {
        let _ = recorder.log(4, message);
    }
    let counts = recorder.finish().map_err(|e| e.to_string())?;
    let stats = decoder.stats();
    eprintln!();
    if let Some(message) = ending {
        eprintln!("host-tool: {message}");
    }
    println!(
        "recorded {:.1} s to {}: {} raw samples ({rate_hz:.0} Hz), {} fused, {} events, {} device info; \
         {} frames dropped, {} CRC errors, {} malformed, {} bytes skipped while synchronising",
        started.elapsed().as_secs_f64(),
        out.display(),
        counts.raw,
        counts.fused,
        counts.events,
        counts.device_info,
        stats.dropped,
        stats.crc_errors,
        stats.malformed,
        stats.discarded_bytes
    );
    Ok(())
}

/// `FROM,TO` in seconds.
/// A calibration window in seconds: 0 to 65 (the pipeline counts it in ms).
fn parse_calibration_s(text: &str) -> Result<f64, String> {
    let seconds: f64 = text.parse().map_err(|e| format!("{e}"))?;
    if (0.0..=65.0).contains(&seconds) {
        Ok(seconds)
    } else {
        Err(format!("{seconds} s is not between 0 and 65 s"))
    }
}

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
