use fusion::{Fixed, Float, Pipeline};
use host_tool::replay::{Mode, ReplayOptions};
fn main() {
    let f = host_tool::fixture::read(std::path::Path::new("fixtures/vibration.csv")).unwrap();
    let config = ReplayOptions {
        gate: true,
        ..ReplayOptions::new(Mode::Complementary1)
    }
    .config(&f);
    let mut a: Pipeline<Fixed> = Pipeline::new(config);
    let mut b: Pipeline<Float> = Pipeline::new(config);
    let mut last = fusion::Vec3::default();
    for (i, row) in f.rows.iter().enumerate() {
        let r = row.to_raw(config.scale).reading(row.t_us());
        a.update(r);
        b.update(r);
        let dv = a.output().velocity_mps - b.output().velocity_mps;
        let jump = (dv - last).norm();
        if jump > 2e-5 {
            println!(
                "{i} {:.3}s jump {:.6} dv {:?} va {:?} vb {:?}",
                row.t_s,
                jump,
                dv,
                a.output().velocity_mps,
                b.output().velocity_mps
            );
        }
        last = dv;
        if i % 2000 == 0 {
            println!(
                "{i} dv {dv:?} dx {:?}",
                a.output().displacement_m - b.output().displacement_m
            );
        }
    }
}
