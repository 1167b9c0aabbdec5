//! The thesis's motion test (4.2) and the harder motions: rotate and return,
//! random rotation, pitch through 90°, roll through 180°, and translation.

mod common;

use fusion::direction::Direction;
use fusion::{PipelineOutput, Quaternion};
use host_tool::fixture::Fixture;
use host_tool::generate;
use host_tool::metrics::{inclination_rmse, index_at};
use host_tool::replay::{self, Mode, Numeric, ReplayOptions};

const ESTIMATORS: [Mode; 5] = [
    Mode::AverageSubtraction,
    Mode::Complementary1,
    Mode::Complementary2,
    Mode::Kalman,
    Mode::Quaternion,
];

/// The fixtures start level, as the thesis's board did, and say so: the
/// calibration subtracts the accelerometer's offsets too.
fn options(mode: Mode) -> ReplayOptions {
    ReplayOptions {
        assume_level: true,
        ..ReplayOptions::new(mode)
    }
}

fn run(fixture: &Fixture, mode: Mode) -> Vec<PipelineOutput> {
    replay::run(fixture, &options(mode))
}

fn truth_at(fixture: &Fixture, i: usize) -> Quaternion {
    fixture.rows[i]
        .truth_quaternion()
        .expect("generated fixtures carry truth")
}

#[test]
fn every_estimator_returns_to_its_start_after_each_rotation() {
    // rotations.motion: rest 6; then for x, y, z: rotate 90° (2 s), rest 2,
    // rotate back (2 s), rest 3. The device is back at rest at 12, 21, 30 s.
    let fixture = common::load("rotations");
    for mode in ESTIMATORS {
        let out = run(&fixture, mode);
        let start = out[index_at(&fixture, 5.5).unwrap()].orientation;
        for (axis, back_s) in [("x", 12.5), ("y", 21.5), ("z", 30.5)] {
            let back = out[index_at(&fixture, back_s).unwrap()].orientation;
            let error = start.angle_to_deg(back);
            println!(
                "{:<7} after {axis}: {error:.3}° from the start",
                mode.name()
            );
            assert!(
                error <= 0.5,
                "{} after the {axis} rotation: {error}°",
                mode.name()
            );
        }
        // And it really turned: 90° away halfway through each.
        let turned = out[index_at(&fixture, 9.0).unwrap()].orientation;
        assert!((start.angle_to_deg(turned) - 90.0).abs() < 2.0);
    }
}

#[test]
fn random_rotation_keeps_the_inclination_within_one_and_a_half_degrees() {
    let fixture = common::load("random_rotation");
    for mode in [
        Mode::Complementary1,
        Mode::Complementary2,
        Mode::Kalman,
        Mode::Quaternion,
    ] {
        let rmse = inclination_rmse(&fixture, &run(&fixture, mode)).unwrap();
        println!(
            "random_rotation {:<7} inclination RMSE {rmse:.3}°",
            mode.name()
        );
        assert!(rmse <= 1.5, "{}: {rmse}°", mode.name());
    }
}

/// Largest change of orientation between consecutive outputs after
/// calibration (which ends with a step: its outputs are the uncalibrated
/// accelerometer's tilt), degrees.
fn largest_step(out: &[PipelineOutput]) -> f32 {
    out.windows(2)
        .filter(|w| !w[0].calibrating)
        .map(|w| w[0].orientation.angle_to_deg(w[1].orientation))
        .fold(0.0, f32::max)
}

/// Largest orientation error against the truth after calibration, degrees.
fn largest_error(fixture: &Fixture, out: &[PipelineOutput]) -> f32 {
    out.iter()
        .enumerate()
        .filter(|(_, o)| !o.calibrating)
        .map(|(i, o)| o.orientation.angle_to_deg(truth_at(fixture, i)))
        .fold(0.0, f32::max)
}

fn all_finite(out: &[PipelineOutput]) -> bool {
    out.iter().all(|o| {
        let e = o.euler();
        let q = o.orientation;
        [e.roll, e.pitch, e.yaw, q.w, q.x, q.y, q.z]
            .iter()
            .all(|v| v.is_finite())
    })
}

#[test]
fn pitch_through_ninety_degrees_has_no_jump_and_no_nan() {
    // What each estimator does there: the quaternion turns smoothly through
    // the vertical and back; in Euler angles pitch rises to 90° and falls back
    // to 60° while roll and yaw each flip by 180° (the same orientation,
    // written the other way round). The accelerometer-only estimate is the
    // exception below: at the vertical its roll is undefined.
    let fixture = common::load("pitch_past_90");
    let peak = index_at(&fixture, 9.0).unwrap(); // pitched 120°
    for mode in ESTIMATORS {
        let out = run(&fixture, mode);
        assert!(all_finite(&out), "{}", mode.name());
        let step = largest_step(&out);
        let error = largest_error(&fixture, &out);
        let e = out[peak].euler();
        println!(
            "{:<7} largest step {step:.3}°, largest error {error:.3}°, pitched 120°: roll {:.1} pitch {:.1} yaw {:.1}",
            mode.name(),
            e.roll,
            e.pitch,
            e.yaw
        );
        assert!(step < 1.0, "{}: a {step}° jump", mode.name());
        assert!(error < 2.0, "{}: {error}° off the truth", mode.name());
        assert!((e.pitch - 60.0).abs() < 2.0 && (e.roll.abs() - 180.0).abs() < 2.0);
        let max_pitch = out.iter().map(|o| o.euler().pitch).fold(f32::MIN, f32::max);
        assert!(max_pitch > 85.0);
    }
    // The accelerometer alone cannot tell 60° from 120° of pitch (both read
    // the same x), so it only tracks the inclination; it still never fails.
    let accel = run(&fixture, Mode::Accelerometer);
    assert!(all_finite(&accel));
}

#[test]
fn roll_through_one_eighty_degrees_wraps_without_a_jump() {
    let fixture = common::load("roll_past_180");
    for mode in ESTIMATORS {
        let out = run(&fixture, mode);
        assert!(all_finite(&out));
        let step = largest_step(&out);
        let error = largest_error(&fixture, &out);
        let largest_roll_change = out
            .windows(2)
            .filter(|w| !w[0].calibrating)
            .map(|w| fusion::wrap_degrees(w[1].euler().roll - w[0].euler().roll).abs())
            .fold(0.0, f32::max);
        println!("{:<7} largest step {step:.3}°, largest error {error:.3}°, roll change {largest_roll_change:.3}°", mode.name());
        assert!(step < 1.0 && largest_roll_change < 1.0, "{}", mode.name());
        assert!(error < 2.0, "{}: {error}°", mode.name());
    }
}

/// The moves of a fixture from its ground truth: (start s, end s, axis, sign).
fn moves(fixture: &Fixture) -> Vec<(f64, f64, Direction)> {
    let mut found = Vec::new();
    let mut start: Option<usize> = None;
    for i in 1..fixture.rows.len() {
        let p = |k: usize| fixture.rows[k].truth_position_m.unwrap();
        let moving = (0..3).any(|a| (p(i)[a] - p(i - 1)[a]).abs() > 1e-9);
        match (moving, start) {
            (true, None) => start = Some(i - 1),
            (false, Some(s)) => {
                let delta: Vec<f64> = (0..3).map(|a| p(i)[a] - p(s)[a]).collect();
                let axis = (0..3)
                    .max_by(|&a, &b| delta[a].abs().total_cmp(&delta[b].abs()))
                    .unwrap();
                let label = format!(
                    "{}{}",
                    if delta[axis] > 0.0 { "+" } else { "-" },
                    ["x", "y", "z"][axis]
                );
                found.push((
                    fixture.rows[s].t_s,
                    fixture.rows[i].t_s,
                    Direction::from_label(&label).unwrap(),
                ));
                start = None;
            }
            _ => {}
        }
    }
    found
}

#[test]
fn direction_names_every_move_within_three_tenths_of_a_second() {
    let fixture = common::load("translation");
    let found = moves(&fixture);
    assert_eq!(found.len(), 6, "the fixture moves ± along x, y and z");
    for mode in [
        Mode::Kalman,
        Mode::Complementary1,
        Mode::Complementary2,
        Mode::Quaternion,
    ] {
        let options = ReplayOptions {
            gate: true,
            ..options(mode)
        };
        let out = replay::run(&fixture, &options);
        for &(start, end, expected) in &found {
            let first = (index_at(&fixture, start).unwrap()..index_at(&fixture, end).unwrap())
                .find(|&i| out[i].direction != Direction::Rest)
                .expect("a direction is named during the move");
            let latency = fixture.rows[first].t_s - start;
            println!(
                "{:<7} move {:>2} at {start:.1} s: {} after {latency:.3} s",
                mode.name(),
                expected.label(),
                out[first].direction.label()
            );
            assert_eq!(
                out[first].direction,
                expected,
                "{} at {start} s",
                mode.name()
            );
            assert!(latency <= 0.3, "{}: named after {latency} s", mode.name());
            // Displacement over the move, against the truth.
            let i0 = index_at(&fixture, start).unwrap();
            let i1 = index_at(&fixture, end + 0.5).unwrap();
            let moved = out[i1].displacement_m - out[i0].displacement_m;
            let p = |k: usize| fixture.rows[k].truth_position_m.unwrap();
            let truth: Vec<f64> = (0..3).map(|a| p(i1)[a] - p(i0)[a]).collect();
            let error = ((moved.x as f64 - truth[0]).powi(2)
                + (moved.y as f64 - truth[1]).powi(2)
                + (moved.z as f64 - truth[2]).powi(2))
            .sqrt();
            assert!(
                error < 0.03,
                "{} move at {start} s: {error} m off",
                mode.name()
            );
            assert_eq!(
                out[i1].direction,
                Direction::Rest,
                "back at rest after the move"
            );
        }
    }
}

#[test]
fn a_board_resting_on_a_thirty_degree_wedge_is_read_within_a_degree() {
    // Started on a 30° wedge (tilted about x, then 10° about y), it turns 90°
    // about its own z and rests again. The default calibration takes only
    // the gyro's bias, so the estimate starts tilted as the board is. The
    // sensor has no accelerometer offset here: at rest no calibration can
    // tell an offset from a tilt, and this is a test of what it assumes.
    let script = "seed 30\naccel_offset_g 0\ntilt x 30\ntilt y 10\nrest 8\nrotate z 90 2\nrest 4";
    let fixture = generate::generate(&generate::parse_script(script).unwrap(), "wedge");
    let largest_inclination_error = |options: &ReplayOptions| {
        let out = replay::run(&fixture, options);
        out.iter()
            .zip(&fixture.rows)
            .filter(|(o, _)| !o.calibrating)
            .map(|(o, row)| {
                o.orientation
                    .inclination_error_deg(row.truth_quaternion().unwrap())
            })
            .fold(0.0, f32::max)
    };
    for mode in [
        Mode::Accelerometer,
        Mode::Complementary1,
        Mode::Complementary2,
        Mode::Kalman,
        Mode::Quaternion,
    ] {
        for numeric in [Numeric::Fixed, Numeric::F32] {
            let options = ReplayOptions {
                numeric,
                ..ReplayOptions::new(mode)
            };
            let error = largest_inclination_error(&options);
            println!(
                "wedge {:<7} {numeric:?}: largest inclination error {error:.3}°",
                mode.name()
            );
            assert!(error <= 1.0, "{} {numeric:?}: {error}°", mode.name());
        }
    }
    // What the level assumption does to it: the wedge becomes "level".
    let level = largest_inclination_error(&ReplayOptions {
        assume_level: true,
        ..ReplayOptions::new(Mode::Complementary1)
    });
    println!("wedge cf1 calibrated as if level: {level:.1}° off");
    assert!(level > 25.0, "{level}°");
}

/// Accelerations that are not gravity: each its script lines, how long
/// they last, s, what it stands for, and whether quat must stay within 1°
/// throughout (the short or shaking ones, which average away).
const DISTURBANCES: [(&str, f64, &str, bool); 6] = [
    ("vibrate 0.1 3 40", 0.1, "a knock, 3 g at 40 Hz", true),
    ("vibrate 3 2 5", 3.0, "shaken by hand, 2 g at 5 Hz", true),
    (
        "move x 0.5 0.5\nmove x -0.5 0.5",
        1.0,
        "0.5 m there and back in 1 s",
        true,
    ),
    ("move y 3 3", 3.0, "carried 3 m in 3 s", false),
    ("move y 10 4", 4.0, "a vehicle's 10 m in 4 s", false),
    (
        "vibrate 5 1 25",
        5.0,
        "a motor's vibration, 1 g at 25 Hz",
        true,
    ),
];

/// The rest before each disturbance and after the last, s.
const DISTURBANCE_REST_S: f64 = 8.0;

/// The board on a 20° slope (no accelerometer offset: at rest no
/// calibration can tell one from a tilt), disturbed by each of
/// [`DISTURBANCES`] in turn with rests between: the fixture, and each
/// disturbance's start and end, s, with what it is and whether it is held
/// within 1°.
fn disturbed_board() -> (Fixture, Vec<(f64, f64, &'static str, bool)>) {
    let mut script = String::from("seed 40\naccel_fs_g 4\naccel_offset_g 0\ntilt x 20\n");
    let mut spans = Vec::new();
    let mut t = 0.0;
    for (lines, duration_s, what, held) in DISTURBANCES {
        script += &format!("rest {DISTURBANCE_REST_S}\n{lines}\n");
        t += DISTURBANCE_REST_S;
        spans.push((t, t + duration_s, what, held));
        t += duration_s;
    }
    script += &format!("rest {DISTURBANCE_REST_S}\n");
    let fixture = generate::generate(&generate::parse_script(&script).unwrap(), "disturbances");
    // The durations above are the script's: the fixture ends where they say.
    let last_s = fixture.rows.last().unwrap().t_s;
    assert!(
        (last_s - (t + DISTURBANCE_REST_S)).abs() < 0.01,
        "{last_s} s"
    );
    (fixture, spans)
}

#[test]
fn the_quaternion_estimator_is_back_under_a_degree_within_two_seconds_of_each_disturbance() {
    let (fixture, spans) = disturbed_board();
    for mode in ESTIMATORS {
        for numeric in [Numeric::Fixed, Numeric::F32] {
            let options = ReplayOptions {
                numeric,
                ..ReplayOptions::new(mode)
            };
            let errors: Vec<f32> = replay::run(&fixture, &options)
                .iter()
                .zip(&fixture.rows)
                .map(|(o, row)| {
                    o.orientation
                        .inclination_error_deg(row.truth_quaternion().unwrap())
                })
                .collect();
            for &(start_s, end_s, what, held) in &spans {
                let start = index_at(&fixture, start_s).unwrap();
                let end = index_at(&fixture, end_s).unwrap();
                let rest_end =
                    index_at(&fixture, end_s + DISTURBANCE_REST_S).unwrap_or(errors.len());
                let peak = errors[start..rest_end].iter().copied().fold(0.0, f32::max);
                // From the end of the disturbance to the last sample at 1°
                // or more in the rest after it.
                let recovery_s = (end..rest_end)
                    .rev()
                    .find(|&i| errors[i] >= 1.0)
                    .map_or(0.0, |i| fixture.rows[i].t_s - end_s);
                println!(
                    "{:<7} {numeric:?} {what:<34} largest error {peak:5.2}°, back under 1° {recovery_s:.2} s after",
                    mode.name()
                );
                if mode == Mode::Quaternion {
                    assert!(recovery_s <= 2.0, "{numeric:?}, {what}: {recovery_s} s");
                    assert!(!held || peak < 1.0, "{numeric:?}, {what}: {peak}°");
                }
            }
        }
    }
}

/// Inclination RMSE of quat on `fixture` in `numeric`, the bias learned
/// in motion over `motion_bias_ms` (0: not).
fn quat_rmse_learning_in_motion(fixture: &Fixture, numeric: Numeric, motion_bias_ms: u16) -> f64 {
    let mut config = ReplayOptions::new(Mode::Quaternion).config(fixture);
    config.estimators.quaternion_motion_bias_ms = motion_bias_ms;
    inclination_rmse(fixture, &replay::run_with_config(fixture, config, numeric)).unwrap()
}

/// Four minutes of smooth random rotation after 8 s at rest, while the
/// gyroscope's bias wanders (0.03 °/s/√s, some 0.5 °/s by the end, as a
/// warming sensor's may): what the calibration took no longer holds. The
/// wobble starts and ends gently, so the rest's own learning sees a few
/// seconds of it; in between only the bias learned in motion follows.
fn drifting_gyroscope(seed: u64, accel_offset: bool) -> Fixture {
    let offset = if accel_offset {
        ""
    } else {
        "accel_offset_g 0\n"
    };
    let script =
        format!("seed {seed}\n{offset}gyro_bias_walk_dps_rts 0.03\nrest 8\nwobble 240 60\nrest 4");
    generate::generate(&generate::parse_script(&script).unwrap(), "drift")
}

#[test]
fn the_bias_learned_in_motion_holds_the_inclination_under_a_drifting_gyroscope() {
    let learning = fusion::config::EstimatorSettings::default().quaternion_motion_bias_ms;
    let fixture = drifting_gyroscope(41, false);
    for numeric in [Numeric::Fixed, Numeric::F32] {
        let learned = quat_rmse_learning_in_motion(&fixture, numeric, learning);
        let not_learned = quat_rmse_learning_in_motion(&fixture, numeric, 0);
        println!(
            "drifting gyroscope, quat {numeric:?}: inclination RMSE {learned:.3}° learning in motion, {not_learned:.3}° without"
        );
        assert!(learned <= 0.6, "{numeric:?}: {learned}°");
        assert!(not_learned > 1.0, "{numeric:?}: {not_learned}°");
    }
    // With the accelerometer's offsets (σ 20 mg, as the MPU-6050's are),
    // which tilt the estimate by themselves and put |a| off the nominal
    // 1 g by more than the band: the band is about the 1 g read at rest.
    for seed in [41, 42, 44] {
        let fixture = drifting_gyroscope(seed, true);
        let learned = quat_rmse_learning_in_motion(&fixture, Numeric::Fixed, learning);
        let not_learned = quat_rmse_learning_in_motion(&fixture, Numeric::Fixed, 0);
        println!(
            "drifting gyroscope with offsets, seed {seed}: {learned:.3}° learning in motion, {not_learned:.3}° without"
        );
        assert!(
            learned <= 0.75 * not_learned,
            "seed {seed}: {learned}° against {not_learned}°"
        );
    }
}
