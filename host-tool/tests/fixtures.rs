//! The committed fixtures are what their committed scripts generate, and
//! every mode and smoothing combination runs on each without a NaN in the
//! `f32` pipeline (the fixed-point one has no NaN to produce).

mod common;

use host_tool::generate::{generate, parse_script};
use host_tool::replay::{self, Mode, Numeric, ReplayOptions};

#[test]
fn committed_fixtures_are_reproduced_by_their_scripts() {
    for name in common::FIXTURES {
        let script_name = format!("{name}.motion");
        let script_path = common::fixtures_dir().join("scripts").join(&script_name);
        let script = parse_script(&std::fs::read_to_string(&script_path).unwrap()).unwrap();
        let generated = generate(&script, &script_name).to_csv();
        let committed =
            std::fs::read_to_string(common::fixtures_dir().join(format!("{name}.csv"))).unwrap();
        assert!(
            generated == committed,
            "{name}.csv differs from what {script_name} generates; regenerate it"
        );
        // Each begins with a few seconds at rest, flat.
        let fixture = common::load(name);
        let rest = fixture
            .rows
            .iter()
            .take_while(|r| r.truth_orientation == Some([1.0, 0.0, 0.0, 0.0]))
            .count();
        assert!(
            rest as f64 / 200.0 >= 5.5,
            "{name}: only {rest} samples at rest first"
        );
    }
}

#[test]
fn every_mode_and_smoothing_gives_finite_output_on_every_fixture() {
    for name in common::FIXTURES {
        let fixture = common::load(name);
        for mode in Mode::ALL {
            for flags in 0..8 {
                let options = ReplayOptions {
                    median: flags & 1 != 0,
                    average: flags & 2 != 0,
                    gate: flags & 4 != 0,
                    numeric: Numeric::F32,
                    ..ReplayOptions::new(mode)
                };
                for out in replay::run(&fixture, &options) {
                    let e = out.euler();
                    let values = [
                        e.roll,
                        e.pitch,
                        e.yaw,
                        out.velocity_mps.x,
                        out.displacement_m.z,
                        out.orientation.w,
                    ];
                    assert!(values.iter().all(|v| v.is_finite()), "{name} {options:?}");
                }
            }
        }
    }
}
