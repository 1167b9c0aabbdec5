//! `host-tool`: replay fixtures through `fusion`, generate fixtures, report the
//! thesis's error tables, run the firmware in the simulator (`sim`), record a
//! board's binary stream to MCAP (`record`), recover what a killed
//! recorder left (`recover`), export a recording as CSV (`export`) and
//! plot any of these (`plot`). The command line is here; the work is in the
//! library's modules.

use clap::{Parser, Subcommand};
use host_tool::progress::Progress;
use host_tool::record::{self, RecordOptions, StopReason};
use host_tool::replay::{self, Mode, Numeric, ReplayOptions};
use host_tool::report::{self, ReportOptions};
use host_tool::{fixture, generate, interrupt, output, plot, recording, sim};
use std::io::Write as _;
use std::path::{Path, PathBuf};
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
        /// Input fixture (t,gx,gy,gz,ax,ay,az[,truth…]), or a recording
        /// (.mcap) whose raw samples it replays.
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
        /// Simulated seconds to run (default 10, or with --pty until Ctrl-C).
        #[arg(long)]
        seconds: Option<f64>,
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
        /// Fault: the sensor's readings freeze (the same bytes every
        /// sample) between FROM s and TO s.
        #[arg(long, value_name = "FROM,TO", value_parser = parse_span)]
        frozen: Option<(f64, f64)>,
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
        /// Baud rate to record at: 115200, 500000 or 1000000. The board
        /// starts at 115200 and is switched after its banner.
        #[arg(long, default_value_t = 115_200)]
        baud: u32,
        /// Sample rate to set on the board: 100, 200, 500 or 1000 Hz
        /// (default: the board's own). Refused when the baud rate cannot
        /// carry it.
        #[arg(long)]
        rate: Option<u16>,
        /// Output MCAP file.
        #[arg(long)]
        out: PathBuf,
        /// Stop after this many seconds (default: at Ctrl-C, SIGTERM or SIGHUP).
        #[arg(long, value_parser = parse_seconds)]
        duration: Option<f64>,
        /// Wait this many seconds before recording, counting down (time to
        /// put the board in place).
        #[arg(long, default_value_t = 0.0, value_parser = parse_seconds)]
        delay: f64,
        /// Replace an existing file at --out.
        #[arg(long)]
        force: bool,
        /// Serve the recording live to the Foxglove app as it is recorded
        /// (Foxglove WebSocket, same channels and schemas as the file).
        #[arg(long)]
        live: bool,
        /// Port of the live view (0 picks a free one).
        #[arg(long, default_value_t = 8765)]
        live_port: u16,
    },
    /// Plot angles, displacement and direction over time: every estimate the
    /// file holds (a replay's output, a recording's fused channels) or the
    /// --mode ones replayed on its samples, with ground truth where it has
    /// one. PNG or SVG by --out's extension.
    Plot {
        /// A fixture, a replay's output CSV, or a recording (.mcap).
        input: PathBuf,
        /// Output image (.png or .svg).
        #[arg(long)]
        out: PathBuf,
        /// Modes to replay on the file's samples (repeatable; a fixture
        /// gets kalman without one).
        #[arg(long)]
        mode: Vec<Mode>,
        /// For the replayed modes: the device lies level while it
        /// calibrates, so the accelerometer's offsets are subtracted too
        /// (as `replay --level`).
        #[arg(long)]
        level: bool,
    },
    /// Write every channel of a recording as CSV into a new folder, and the
    /// raw samples as a fixture (`fixture.csv`) that replay and report take.
    Export {
        /// The recording (MCAP).
        input: PathBuf,
        /// Output folder (created; refused if it exists, unless --force).
        #[arg(long)]
        out: PathBuf,
        /// Replace an existing folder at --out.
        #[arg(long)]
        force: bool,
    },
    /// Rewrite the file a recorder left when it was killed or lost power
    /// into an indexed MCAP file: every complete chunk is kept.
    Recover {
        /// The damaged recording.
        input: PathBuf,
        /// Output MCAP file.
        #[arg(long)]
        out: PathBuf,
        /// Replace an existing file at --out.
        #[arg(long)]
        force: bool,
    },
    /// Print the thesis's error table (Table 4.1) for a stationary fixture or
    /// a recording (.mcap): every mode replayed on its samples, the
    /// estimates the recording holds, and the inclination RMSE of each mode
    /// where there is ground truth.
    Report {
        /// Input fixture or recording.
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
        /// The drift's instants, s after calibration (the thesis's 1 and 61).
        #[arg(long, value_name = "FROM,TO", value_parser = parse_span, default_value = "1,61")]
        window: (f64, f64),
        /// A Markdown table.
        #[arg(long, conflicts_with = "json")]
        markdown: bool,
        /// One JSON document.
        #[arg(long)]
        json: bool,
    },
}

fn main() -> ExitCode {
    match run(Cli::parse().command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            // Not eprintln!: after a closed terminal (SIGHUP) it would panic.
            let _ = writeln!(std::io::stderr(), "host-tool: error: {message}");
            ExitCode::FAILURE
        }
    }
}

fn run(command: Command) -> Result<(), String> {
    // Record and sim --pty poll for a signal, and sim writes no file; the
    // rest stop at once, leaving no temporary file behind.
    if !matches!(command, Command::Record { .. } | Command::Sim { .. }) {
        interrupt::end_cleanly()?;
    }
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
            let (recording, fixture) = read_input(&input)?;
            let options = ReplayOptions {
                mode,
                median,
                average,
                gate,
                calibration_ms: (calib * 1000.0).round() as u16,
                assume_level: level,
                numeric,
            };
            output::check(&out, &[&input])?;
            let to_mcap = out
                .extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("mcap"));
            if to_mcap && recording.is_none() {
                return Err(format!(
                    "{}: an MCAP replay is of a recording (.mcap); write a fixture's as CSV",
                    out.display()
                ));
            }
            warn_of_clamped_values(&input, &fixture);
            let progress = Progress::new("replay", fixture.rows.len() as u64);
            let outputs = replay::run_showing(&fixture, &options, &progress);
            drop(progress);
            match &recording {
                Some(recording) if to_mcap => output::write_whole(&out, &[&input], true, |file| {
                    recording.write_replay(&options, &outputs, std::io::BufWriter::new(file))
                })?,
                _ => {
                    // A recording's device frames go beside the replay.
                    let device = recording
                        .as_ref()
                        .filter(|r| r.topics.contains_key(recording::DEVICE_FUSED_TOPIC))
                        .map(|r| r.device_angles(mode.estimator()));
                    let csv = replay::to_csv_beside(&fixture, &outputs, device.as_deref());
                    output::write_atomically(&out, &[&input], csv.as_bytes())?
                }
            }
            if let Some(recording) = &recording {
                println!(
                    "{}: {}",
                    input.display(),
                    recording.compare_with_device(mode.estimator(), &outputs)
                );
            }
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
            output::write_atomically(&out, &[&script], recording.to_csv().as_bytes())?;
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
            frozen,
            who_am_i,
            pty,
        } => {
            let recording = read_fixture(&fixture)?;
            let faults = sim::Faults {
                absent,
                vanish,
                ones,
                frozen,
                who_am_i,
            };
            let elf = elf.unwrap_or_else(sim::default_elf);
            let mut simulation = sim::Simulation::new(&elf, recording, faults)?;
            let started = std::time::Instant::now();
            let pty_activity = if pty {
                Some(sim::pty::run(&mut simulation, seconds, |path| {
                    println!("pty: {path}");
                    let _ = std::io::stdout().flush();
                })?)
            } else {
                let mut stdout = std::io::stdout();
                simulation.run_for(seconds.unwrap_or(10.0), |bytes| {
                    let _ = stdout.write_all(bytes);
                    let _ = stdout.flush();
                });
                None
            };
            if let Some(pty) = pty_activity.filter(|a| a.bytes_dropped > 0) {
                let _ = writeln!(
                    std::io::stderr(),
                    "host-tool sim: {} bytes were dropped because nothing read the terminal",
                    pty.bytes_dropped
                );
            }
            let activity = simulation.sensor().activity().clone();
            let _ = writeln!(
                std::io::stderr(),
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
            rate,
            out,
            duration,
            delay,
            force,
            live,
            live_port,
        } => record::record(&RecordOptions {
            port,
            baud,
            rate_hz: rate,
            out,
            duration_s: duration,
            delay_s: delay,
            force,
            live_port: live.then_some(live_port),
        })
        .and_then(|reason| match reason {
            // The file is finished either way; a failed setup or write is
            // the run's failure.
            StopReason::SetupFailed(why) => Err(format!("the board could not be set up ({why})")),
            StopReason::WriteFailed(why) => {
                Err(format!("the recording could not be written ({why})"))
            }
            _ => Ok(()),
        }),
        Command::Plot {
            input,
            out,
            mode,
            level,
        } => {
            plot::check_output(&out)?;
            let series = plot_series(&input, &mode, level)?;
            let title = input
                .file_name()
                .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
            plot::draw(&series, &title, &out).map_err(|e| format!("{}: {e}", input.display()))?;
            let names: Vec<&str> = series.iter().map(|s| s.name.as_str()).collect();
            println!(
                "{}: {} plotted to {}",
                input.display(),
                names.join(", "),
                out.display()
            );
            Ok(())
        }
        Command::Export { input, out, force } => {
            let bytes = std::fs::read(&input)
                .map_err(|e| format!("cannot read {}: {e}", input.display()))?;
            let recording =
                recording::read(&bytes).map_err(|e| format!("{}: {e}", input.display()))?;
            let source = input.display().to_string();
            let files = output::write_folder(&out, &[&input], force, |folder| {
                let mut files = Vec::new();
                if recording.topics.contains_key(recording::RAW_TOPIC) {
                    let fixture = recording
                        .raw_fixture(&source)
                        .map_err(|e| format!("{source}: {e}"))?;
                    std::fs::write(folder.join("fixture.csv"), fixture.to_csv())
                        .map_err(|e| format!("cannot write {}: {e}", out.display()))?;
                    files.push("fixture.csv".to_string());
                }
                for topic in recording.topics.keys() {
                    let name = recording::channel_file_name(topic);
                    if files.contains(&name) {
                        return Err(format!(
                            "{source}: the channel {topic} would be written to {name}, \
                             which another file of the export already takes"
                        ));
                    }
                    std::fs::write(folder.join(&name), recording.channel_csv(topic))
                        .map_err(|e| format!("cannot write {}: {e}", out.display()))?;
                    files.push(name);
                }
                Ok(files)
            })?;
            let messages: usize = recording.topics.values().map(Vec::len).sum();
            println!(
                "{}: {messages} messages on {} channels written to {}: {}{}",
                input.display(),
                recording.topics.len(),
                out.display(),
                files.join(", "),
                recording.damage.map_or_else(String::new, |damage| format!(
                    "; the file ends early ({damage}): host-tool recover makes it whole"
                ))
            );
            Ok(())
        }
        Command::Recover { input, out, force } => {
            let bytes = std::fs::read(&input)
                .map_err(|e| format!("cannot read {}: {e}", input.display()))?;
            let recovered = output::write_whole(&out, &[&input], force, |file| {
                record::recover::recover(&bytes, std::io::BufWriter::new(file))
                    .map_err(|e| format!("{}: {e}", input.display()))
            })?;
            println!(
                "{}: {} messages and {} metadata records rewritten to {}; {}",
                input.display(),
                recovered.messages,
                recovered.metadata,
                out.display(),
                recovered.damage.map_or_else(
                    || "the input was complete".to_string(),
                    |damage| format!("the rest was unreadable ({damage})")
                )
            );
            Ok(())
        }
        Command::Report {
            input,
            calib,
            level,
            gate,
            window,
            markdown,
            json,
        } => {
            let (recording, fixture) = read_input(&input)?;
            warn_of_clamped_values(&input, &fixture);
            let options = ReportOptions {
                calibration_s: calib,
                assume_level: level,
                noise_gate: gate,
                window_s: window,
            };
            let format = match (markdown, json) {
                (true, _) => report::Format::Markdown,
                (_, true) => report::Format::Json,
                _ => report::Format::Text,
            };
            let mut rows = Vec::new();
            if let Some(recording) = &recording {
                rows.extend(report::series_rows(
                    &plot::from_recording(recording),
                    window,
                ));
            }
            rows.extend(report::mode_rows(&fixture, &options));
            if format == report::Format::Text {
                println!("{}: {} samples", input.display(), fixture.rows.len());
            }
            print!(
                "{}",
                report::render(&rows, format, window, &report::note(&options))
            );
            Ok(())
        }
    }
}

/// Says how many of a fixture's values the sensor could not have read, and
/// that they are clamped to its full scale as it would clamp them.
fn warn_of_clamped_values(input: &Path, fixture: &fixture::Fixture) {
    let scale = fixture.sensor_scale();
    let beyond = fixture.values_beyond_full_scale(scale);
    if beyond > 0 {
        eprintln!(
            "host-tool: warning: {}: values beyond the sensor's full scale (±{:.0} °/s, \
             ±{:.0} g): {beyond}; they are clamped to it, as the MPU-6050 would read them",
            input.display(),
            32768.0 / scale.gyro_lsb_per_dps(),
            32768.0 / f32::from(scale.accel_lsb_per_g),
        );
    }
}

/// A duration in seconds: from 0 to a year.
fn parse_seconds(text: &str) -> Result<f64, String> {
    const YEAR_S: f64 = 365.0 * 24.0 * 3600.0;
    let seconds: f64 = text.parse().map_err(|e| format!("{e}"))?;
    if (0.0..=YEAR_S).contains(&seconds) {
        Ok(seconds)
    } else {
        Err(format!(
            "{seconds} s is not between 0 and a year ({YEAR_S} s)"
        ))
    }
}

/// A calibration window in seconds: 0 to 65 (the pipeline counts it in ms).
fn parse_calibration_s(text: &str) -> Result<f64, String> {
    let seconds: f64 = text.parse().map_err(|e| format!("{e}"))?;
    if (0.0..=65.0).contains(&seconds) {
        Ok(seconds)
    } else {
        Err(format!("{seconds} s is not between 0 and 65 s"))
    }
}

/// `FROM,TO` in seconds.
fn parse_span(text: &str) -> Result<(f64, f64), String> {
    let (from, to) = text.split_once(',').ok_or("expected FROM,TO")?;
    let number = |s: &str| s.trim().parse::<f64>().map_err(|e| format!("{s:?}: {e}"));
    let (from, to) = (number(from)?, number(to)?);
    if from.is_finite() && to.is_finite() && (0.0..to).contains(&from) {
        Ok((from, to))
    } else {
        Err(format!(
            "{from},{to} is not a span: 0 ≤ FROM < TO, in seconds"
        ))
    }
}

/// A byte, decimal or 0x-hexadecimal.
fn parse_byte(text: &str) -> Result<u8, String> {
    match text.strip_prefix("0x") {
        Some(hex) => u8::from_str_radix(hex, 16),
        None => text.parse(),
    }
    .map_err(|e| format!("{text:?}: {e}"))
}

/// What `plot` draws from `input`: see [`Command::Plot`].
fn plot_series(input: &Path, modes: &[Mode], level: bool) -> Result<Vec<plot::Series>, String> {
    let shown = input.display();
    if let Some(recording) = read_recording(input)? {
        let mut series = plot::from_recording(&recording);
        if !modes.is_empty() {
            let fixture = recording
                .raw_fixture(&shown.to_string())
                .map_err(|e| format!("{shown}: {e}"))?;
            series.extend(plot::from_fixture(&fixture, modes, level));
        }
        if series.is_empty() {
            return Err(format!(
                "{shown}: no fused channel to plot; --mode kalman replays its raw samples"
            ));
        }
        return Ok(series);
    }
    let text = std::fs::read_to_string(input).map_err(|e| format!("cannot read {shown}: {e}"))?;
    let header = text.lines().find(|l| !l.trim_start().starts_with('#'));
    if header.is_some_and(|h| h.trim().starts_with(replay::OUTPUT_HEADER)) {
        let name = input
            .file_stem()
            .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
        return plot::from_replay_output(&text, &name).map_err(|e| format!("{shown}: {e}"));
    }
    let fixture = fixture::parse(&text).map_err(|e| format!("{shown}: {e}"))?;
    let modes = if modes.is_empty() {
        &[Mode::Kalman][..]
    } else {
        modes
    };
    Ok(plot::from_fixture(&fixture, modes, level))
}

/// The recording at `path` if it is one (`.mcap`), with a warning when it
/// ends early.
fn read_recording(path: &Path) -> Result<Option<recording::Recording>, String> {
    if path.extension().is_none_or(|e| e != "mcap") {
        return Ok(None);
    }
    let shown = path.display();
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read {shown}: {e}"))?;
    let recording = recording::read(&bytes).map_err(|e| format!("{shown}: {e}"))?;
    if let Some(damage) = &recording.damage {
        let _ = writeln!(
            std::io::stderr(),
            "host-tool: warning: {shown} ends early ({damage}); its complete chunks are used"
        );
    }
    Ok(Some(recording))
}

/// The recording at `path` if it is one, and the samples to replay: the
/// recording's raw samples, or the fixture.
fn read_input(path: &Path) -> Result<(Option<recording::Recording>, fixture::Fixture), String> {
    let shown = path.display().to_string();
    match read_recording(path)? {
        Some(recording) => {
            let fixture = recording
                .raw_fixture(&shown)
                .map_err(|e| format!("{shown}: {e}"))?;
            Ok((Some(recording), fixture))
        }
        None => {
            let fixture = fixture::read(path).map_err(|e| format!("{shown}: {e}"))?;
            Ok((None, fixture))
        }
    }
}

/// A fixture, or the raw samples of a recording (`.mcap`) as one.
fn read_fixture(path: &Path) -> Result<fixture::Fixture, String> {
    read_input(path).map(|(_, fixture)| fixture)
}
