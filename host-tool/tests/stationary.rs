//! The thesis's stationary test (4.1, Table 4.1) on the generated 3-minute
//! recording, with its own metric: |value(61 s) − value(1 s)| per axis, the
//! window starting when calibration ends.

mod common;

use host_tool::metrics::{inclination_rmse, stationary_drift, StationaryDrift};
use host_tool::replay::{self, Mode, Numeric, ReplayOptions};

fn drift(name: &str, mode: Mode, gate: bool) -> StationaryDrift {
    let fixture = common::load(name);
    // The thesis's test lies flat: its calibration takes the accelerometer's
    // offsets too.
    let options = ReplayOptions {
        gate,
        assume_level: true,
        ..ReplayOptions::new(mode)
    };
    let outputs = replay::run(&fixture, &options);
    stationary_drift(
        &fixture,
        &outputs,
        f64::from(options.calibration_ms) / 1000.0,
    )
    .expect("fixture is long enough")
}

#[test]
fn fused_angles_beat_the_thesis_at_rest() {
    println!(
        "stationary.csv, no noise gate (thesis Table 4.1: kalman 0.279°, cf1 0.309°, cf2 0.288°)"
    );
    for mode in [
        Mode::Kalman,
        Mode::Complementary1,
        Mode::Complementary2,
        Mode::Quaternion,
    ] {
        let d = drift("stationary", mode, false);
        println!(
            "{:<7} roll {:.4}° pitch {:.4}° yaw {:.4}° mean {:.4}°",
            mode.name(),
            d.roll_deg,
            d.pitch_deg,
            d.yaw_deg,
            d.mean_angle_deg()
        );
        assert!(
            d.roll_deg <= 0.05,
            "{}: roll drift {}",
            mode.name(),
            d.roll_deg
        );
        assert!(
            d.pitch_deg <= 0.05,
            "{}: pitch drift {}",
            mode.name(),
            d.pitch_deg
        );
        assert!(
            d.yaw_deg <= 0.25,
            "{}: yaw drift {}",
            mode.name(),
            d.yaw_deg
        );
        assert!(
            d.mean_angle_deg() <= 0.1,
            "{}: mean {}",
            mode.name(),
            d.mean_angle_deg()
        );
    }
}

#[test]
fn the_quaternion_estimators_heading_holds_at_rest() {
    // Issue 15: at most 0.05°/min of yaw once calibrated. The bias the
    // calibration window leaves drifts the others' heading by 0.09° over
    // the minute; the quaternion estimator takes it up at rest.
    let fixture = common::load("stationary");
    for numeric in Numeric::ALL {
        let options = ReplayOptions {
            numeric,
            ..ReplayOptions::new(Mode::Quaternion)
        };
        let outputs = replay::run(&fixture, &options);
        let d = stationary_drift(
            &fixture,
            &outputs,
            f64::from(options.calibration_ms) / 1000.0,
        )
        .expect("fixture is long enough");
        println!(
            "quat in {}: yaw drift {:.4}° over the minute",
            numeric.name(),
            d.yaw_deg
        );
        assert!(d.yaw_deg <= 0.05, "{}: {}°", numeric.name(), d.yaw_deg);
    }
}

#[test]
fn displacement_stays_put_with_the_zero_velocity_rule() {
    // Translation needs the thesis's optimization mode (Listing 3.3): without
    // it, double integration of the sensor's bias walk drifts (printed below).
    for mode in [
        Mode::Kalman,
        Mode::Complementary1,
        Mode::Complementary2,
        Mode::Quaternion,
    ] {
        let gated = drift("stationary", mode, true);
        let ungated = drift("stationary", mode, false);
        println!(
            "{:<7} displacement over 60 s: {:.5} m with the gate, {:.3} m without (thesis high-pass: 0.155 m)",
            mode.name(),
            gated.displacement_m,
            ungated.displacement_m
        );
        assert!(
            gated.displacement_m <= 0.01,
            "{}: {} m",
            mode.name(),
            gated.displacement_m
        );
        assert!(gated.mean_angle_deg() <= 0.1);
    }
}

#[test]
fn raw_integration_drifts_and_average_subtraction_removes_most_of_it() {
    let raw = drift("stationary", Mode::Raw, false);
    let avgsub = drift("stationary", Mode::AverageSubtraction, false);
    println!(
        "raw mean {:.3}°, avgsub mean {:.3}° (thesis: 115.159°, 1.018°)",
        raw.mean_angle_deg(),
        avgsub.mean_angle_deg()
    );
    assert!(
        raw.mean_angle_deg() > 10.0,
        "the fixture has a turn-on bias to drift on"
    );
    assert!(avgsub.mean_angle_deg() < 0.05 * raw.mean_angle_deg());
}

#[test]
fn vibration_does_not_shake_the_fused_angles() {
    for mode in [
        Mode::Kalman,
        Mode::Complementary1,
        Mode::Complementary2,
        Mode::Quaternion,
    ] {
        let d = drift("vibration", mode, false);
        println!(
            "vibration.csv {:<7} mean drift {:.4}°",
            mode.name(),
            d.mean_angle_deg()
        );
        assert!(
            d.mean_angle_deg() <= 0.2,
            "{}: {}",
            mode.name(),
            d.mean_angle_deg()
        );
    }
}

#[test]
fn on_a_vibrating_table_the_kalman_is_no_worse_than_cf1() {
    // The vibration's 0.1 g at 25 Hz is linear acceleration the estimators
    // must not take for gravity; the Kalman's innovation clipping is there for
    // it, and must do at least as well as cf1's innovation limit.
    let fixture = common::load("vibration");
    for numeric in Numeric::ALL {
        let rmse = |mode: Mode| {
            let options = ReplayOptions {
                assume_level: true,
                numeric,
                ..ReplayOptions::new(mode)
            };
            inclination_rmse(&fixture, &replay::run(&fixture, &options)).unwrap()
        };
        let (kalman, cf1) = (rmse(Mode::Kalman), rmse(Mode::Complementary1));
        println!(
            "vibration.csv in {}: inclination RMSE kalman {kalman:.4}°, cf1 {cf1:.4}°",
            numeric.name()
        );
        assert!(
            kalman <= cf1,
            "{}: kalman {kalman}° > cf1 {cf1}°",
            numeric.name()
        );
    }
}
