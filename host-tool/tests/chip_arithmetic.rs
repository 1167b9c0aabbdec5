//! The fixed-point primitives give the same results on the ATmega328P, where
//! the products and the division of `atan2` run hand-written AVR code, as on the
//! host: simavr runs `firmware-avr`'s `arith-check` ELF (the release build;
//! scripts/test.sh builds it), which prints `protocol::bench::arithmetic_digest`.

use avr_tester::AvrTester;
use protocol::bench::arithmetic_digest;
use std::path::PathBuf;

/// Inputs in the digest (the firmware's `COUNT`).
const COUNT: u16 = 3000;

#[test]
fn the_chip_computes_the_same_fixed_point_primitives_as_the_host() {
    let elf = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../firmware-avr/target/avr-none/release/arith-check.elf");
    assert!(
        elf.is_file(),
        "build it: cd firmware-avr && cargo build --release --bin arith-check"
    );
    let mut avr = AvrTester::atmega328p().with_clock_of_16_mhz().load(&elf);
    let mut output = Vec::new();
    for _ in 0..400 {
        avr.run_for_ms(50);
        let bytes: Vec<u8> = avr.uart0().read();
        output.extend(bytes);
        if output.ends_with(b"\n") {
            break;
        }
    }
    let text = String::from_utf8_lossy(&output);
    let words: Vec<u32> = text
        .trim()
        .strip_prefix("digest:")
        .unwrap_or_else(|| panic!("no digest line: {text:?}"))
        .split_whitespace()
        .map(|w| w.parse().unwrap())
        .collect();
    assert_eq!(words, arithmetic_digest(COUNT).to_vec());
}
