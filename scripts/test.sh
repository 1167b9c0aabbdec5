#!/usr/bin/env bash
# Every test of imu-fusion, on a fresh machine too: installs what is missing,
# checks formatting and lints, builds `fusion` for the AVR and a Cortex-M4F,
# builds the firmware and prints its size, then runs every cargo test: fusion
# unit and property tests, the mpu6050 driver against exact bus transactions,
# host-tool tests on the fixtures and the BROAD trials, and the firmware ELF
# in simavr against the simulated MPU-6050.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh

step() { printf '\n== %s\n' "$*"; }

step "formatting"
cargo fmt --all -- --check
(cd firmware-avr && cargo fmt -- --check)

step "lints"
cargo clippy --workspace --all-targets --quiet -- -D warnings

step "fusion and protocol build for avr-none (ATmega328P) and thumbv7em-none-eabihf"
RUSTFLAGS="-C target-cpu=atmega328p" cargo +nightly build --quiet -p fusion -p protocol --no-default-features \
  --target avr-none -Zbuild-std=core --release --target-dir target/cross
cargo +nightly build --quiet -p fusion -p protocol --target thumbv7em-none-eabihf -Zbuild-std=core --release \
  --target-dir target/cross

step "firmware (avr-none, release): lints, build, size"
(cd firmware-avr && cargo clippy --quiet --release -- -D warnings && cargo build --quiet --release)
avr-size firmware-avr/target/avr-none/release/firmware-avr.elf

step "cargo test"
log=$(mktemp)
trap 'rm -f "$log"' EXIT
status=0
cargo test --workspace --all-targets 2>&1 | tee "$log" || status=$?
# One closing line for the whole run, summed over every test binary.
awk '/^test result:/ { passed += $4; failed += $6 } END { printf "\ntests: %d passed, %d failed\n", passed, failed }' "$log"
exit "$status"
