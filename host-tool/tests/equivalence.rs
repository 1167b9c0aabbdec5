//! The fixed-point pipeline against the f32 one: on every fixture, in every
//! mode, with and without the noise gate, the two agree within stated bounds.
//!
//! - Orientation within 0.05° at every sample. The accelerometer-only mode is
//!   compared on inclination: its roll is undefined where the reading points
//!   along x (pitch ±90°), and there any two arithmetics disagree.
//! - Displacement with the noise gate (the zero-velocity rule) in every
//!   calibrated mode within 1 mm, plus 2% of the distance where the device
//!   never rests (the vibration fixture, whose displacement is itself a drift
//!   of metres). Without the gate, or uncalibrated (`raw`), displacement is
//!   the double integral of the sensor noise, a random walk of decimetres a
//!   minute in either arithmetic; it is not compared.

mod common;

use fusion::{Fixed, Float, Quaternion};
use host_tool::fixture::Fixture;
use host_tool::replay::{self, Mode, ReplayOptions};

/// Largest angle between the fixed and f32 orientations, degrees.
const ANGLE_BOUND_DEG: f32 = 0.05;
/// Largest displacement difference with the zero-velocity rule, m.
const DISPLACEMENT_BOUND_M: f32 = 0.001;
/// Further displacement difference allowed per metre the f32 pipeline
/// reports (a drift where the device never comes to rest).
const DISPLACEMENT_BOUND_PER_M: f32 = 0.02;

struct Difference {
    angle_deg: f32,
    displacement_m: f32,
    largest_displacement_m: f32,
    direction_mismatches: usize,
}

fn compare(fixture: &Fixture, options: &ReplayOptions) -> Difference {
    let config = options.config(fixture);
    let fixed = replay::run_in::<Fixed>(fixture, config);
    let float = replay::run_in::<Float>(fixture, config);
    let mut difference = Difference {
        angle_deg: 0.0,
        displacement_m: 0.0,
        largest_displacement_m: 0.0,
        direction_mismatches: 0,
    };
    let angle = |a: Quaternion, b: Quaternion| {
        if options.mode == Mode::Accelerometer {
            a.inclination_error_deg(b)
        } else {
            a.angle_to_deg(b)
        }
    };
    for (a, b) in fixed.iter().zip(&float) {
        difference.angle_deg = difference
            .angle_deg
            .max(angle(a.orientation, b.orientation));
        difference.largest_displacement_m = difference
            .largest_displacement_m
            .max(b.displacement_m.norm());
        difference.displacement_m = difference
            .displacement_m
            .max((a.displacement_m - b.displacement_m).norm());
        difference.direction_mismatches += usize::from(a.direction != b.direction);
    }
    difference
}

#[test]
fn fixed_point_matches_f32_on_every_fixture_and_mode() {
    let mut failures = Vec::new();
    println!(
        "{:<16} {:<7} {:>5} {:>10} {:>10} {:>6} {:>9}",
        "fixture", "mode", "gate", "angle °", "displ. mm", "dir ≠", "f32 m"
    );
    for name in common::FIXTURES {
        let fixture = common::load(name);
        for mode in Mode::ALL {
            for gate in [false, true] {
                let options = ReplayOptions {
                    gate,
                    ..ReplayOptions::new(mode)
                };
                let d = compare(&fixture, &options);
                println!(
                    "{:<16} {:<7} {:>5} {:>10.5} {:>10.4} {:>6} {:>9.3}",
                    name,
                    mode.name(),
                    gate,
                    d.angle_deg,
                    d.displacement_m * 1e3,
                    d.direction_mismatches,
                    d.largest_displacement_m
                );
                let displacement_compared = gate && mode != Mode::Raw;
                let displacement_bound =
                    DISPLACEMENT_BOUND_M + DISPLACEMENT_BOUND_PER_M * d.largest_displacement_m;
                if d.angle_deg > ANGLE_BOUND_DEG
                    || (displacement_compared && d.displacement_m > displacement_bound)
                {
                    failures.push(format!("{name} {} gate={gate}", mode.name()));
                }
            }
        }
    }
    assert!(
        failures.is_empty(),
        "fixed differs from f32 in: {failures:?}"
    );
}
