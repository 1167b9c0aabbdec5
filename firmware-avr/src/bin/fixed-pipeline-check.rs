//! The fixed-point `fusion` pipeline alone, for two checks in CI: that it
//! builds for the ATmega328P without a single soft-float routine (the script
//! greps its symbols), and how much flash it takes. Samples come from, and
//! outputs go to, volatile memory so that nothing is optimised away; every
//! estimator and smoothing stage is reachable through the mode byte.
#![no_std]
#![no_main]

use core::ptr::{addr_of, addr_of_mut, read_volatile, write_volatile};
use fusion::{EstimatorKind, Pipeline, PipelineConfig, RawSample, SensorScale, I12F20};

/// A raw burst, a timestamp and a mode byte, as a debugger would poke them.
static mut INPUT: ([u8; RawSample::BURST_LEN], u32, u8) = ([0; RawSample::BURST_LEN], 0, 0);
/// Angles, displacement and direction of the last sample.
static mut OUTPUT: [i32; 7] = [0; 7];

#[avr_device::entry]
fn main() -> ! {
    let mut pipeline: Pipeline<I12F20> = Pipeline::new(PipelineConfig::default());
    let scale = SensorScale::default();
    loop {
        // SAFETY: single-threaded, no interrupts; volatile keeps the accesses.
        let (burst, t_us, mode) = unsafe { read_volatile(addr_of!(INPUT)) };
        pipeline.set_estimator(match mode & 7 {
            0 => EstimatorKind::GyroIntegration,
            1 => EstimatorKind::Accelerometer,
            2 => EstimatorKind::Complementary1,
            3 => EstimatorKind::Complementary2,
            _ => EstimatorKind::Kalman,
        });
        pipeline.set_median(mode & 8 != 0);
        pipeline.set_average(mode & 16 != 0);
        pipeline.set_noise_gate(mode & 32 != 0);
        if mode & 64 != 0 {
            pipeline.reset();
        }
        let out = pipeline.update(RawSample::from_burst(&burst).to_imu_sample(t_us, scale));
        let e = out.euler();
        let d = out.displacement_m;
        let values = [
            e.roll_deg.raw(),
            e.pitch_deg.raw(),
            e.yaw_deg.raw(),
            d.x.raw(),
            d.y.raw(),
            d.z.raw(),
            out.direction as i32,
        ];
        // SAFETY: as above.
        unsafe { write_volatile(addr_of_mut!(OUTPUT), values) };
    }
}

/// Stop on a panic (none is reachable on data), without formatting anything.
#[panic_handler]
fn panic(_info: &core::panic::PanicInfo) -> ! {
    loop {}
}
