#!/usr/bin/env bash
# Every test of imu-fusion, on a fresh machine too: installs what is missing,
# checks formatting and lints, builds `fusion` for the AVR and a Cortex-M4F,
# builds the firmware and the on-chip pipeline benchmark and prints their
# sizes, checks that neither the fixed-point pipeline nor the firmware links
# a soft-float routine on the AVR or meets a known code-generation hazard,
# runs the pipeline benchmark in simavr (cycles, flash and RAM against their
# budgets and ceilings), then runs every cargo test, in a copy of the
# checkout alone in a directory outside the repository: fusion
# unit and property tests, the mpu6050 driver against exact bus transactions,
# host-tool tests on the fixtures and the BROAD trials, the firmware ELF in
# simavr against the simulated MPU-6050, and the pipeline on the simulated
# chip against the host, bit for bit.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
NIGHTLY=$(sed -n 's/^channel = "\(.*\)"/\1/p' firmware-avr/rust-toolchain.toml)

step() { printf '\n== %s\n' "$*"; }

step "formatting"
cargo fmt --all -- --check
(cd firmware-avr && cargo fmt -- --check)

step "lints"
cargo clippy --workspace --all-targets --quiet -- -D warnings

step "fusion and protocol build for avr-none (ATmega328P) and thumbv7em-none-eabihf"
RUSTFLAGS="-C target-cpu=atmega328p" cargo +"$NIGHTLY" build --quiet -p fusion -p protocol --no-default-features \
  --target avr-none -Zbuild-std=core --release --target-dir target/cross
cargo +"$NIGHTLY" build --quiet -p fusion -p protocol --target thumbv7em-none-eabihf -Zbuild-std=core --release \
  --target-dir target/cross

step "firmware (avr-none, release): lints, build, size"
(cd firmware-avr && cargo clippy --quiet --release -- -D warnings && cargo build --quiet --release --bin firmware-avr)
avr-size firmware-avr/target/avr-none/release/firmware-avr.elf

step "fixed-point pipeline on the ATmega328P (pipeline-bench): size"
# The ELFs that --test chip_pipeline and --test chip_arithmetic run in simavr
# against the host.
(cd firmware-avr && cargo build --quiet --release --bin pipeline-bench --bin arith-check)
bench_elf=firmware-avr/target/avr-none/release/pipeline-bench.elf
avr-size "$bench_elf"
soft_float='(__(add|sub|mul|div|neg)[sd]f3|__(fix|fixuns)[sd]f[sd]i|__float(un)?[sd]i[sd]f|__(eq|ne|lt|le|gt|ge|cmp|unord)[sd]f2|__extendsfdf2|__truncdfsf2|(atan2|atan|sqrt|sin|cos|exp|log)f?)$'

step "AVR code-generation hazards: soft float, 64/128-bit routines, core::fmt, tables in RAM, movw on allocated pairs"
# Besides soft float: 64- and 128-bit arithmetic, slow (__muldi3 is ~10× a
# 16×16 product) and where rustc's AVR bugs lived (rust#82242, #83281);
# core::fmt, kilobytes of flash pulled in by a panic message; a fusion
# constant in .data, a table copied into RAM instead of read from flash.
wide='__(mul|div|udiv|mod|umod|ashl|ashr|lshr|neg|cmp|ucmp)[dt]i[23]|__u?divmod[dt]i4'
for elf in "$bench_elf" firmware-avr/target/avr-none/release/firmware-avr.elf; do
  symbols=$(avr-nm "$elf")
  if grep -E " [TtWU] $soft_float" <<<"$symbols"; then
    echo "error: $elf links the floating-point routines above" >&2
    exit 1
  fi
  if grep -E " [TtWU] ($wide)$" <<<"$symbols"; then
    echo "error: $elf links the 64/128-bit routines above" >&2
    exit 1
  fi
  if grep -E "4core3fmt" <<<"$symbols"; then
    echo "error: $elf links core::fmt" >&2
    exit 1
  fi
  if grep -E " [dD] .*6fusion" <<<"$symbols"; then
    echo "error: $elf copies the fusion constants above into RAM" >&2
    exit 1
  fi
  echo "no soft-float or 64/128-bit routine, no core::fmt, no fusion table in RAM in $elf"
done
# Inline asm: an allocated register pair can land unaligned (r20:r19) and
# movw on it is then silently mis-encoded, so the kernels name their
# registers and never give movw an allocated operand.
if grep -rnE 'reg_pair|reg_iw|reg_ptr|movw[^"]*\{' fusion/src firmware-avr/src; then
  echo "error: inline asm above lets the compiler pick a register pair" >&2
  exit 1
fi
echo "no inline asm gives movw a register pair the compiler picked"

step "fixed-point pipeline on the ATmega328P: cycles, flash and RAM against their budgets, bit for bit with the host"
cargo run --quiet -p host-tool --release --example avr_pipeline_bench

step "BROAD: our estimators beside VQF and Madgwick (the comparison of issue 15), and the host benchmark builds"
cargo run --quiet -p host-tool --release --example broad_compare
cargo bench --quiet -p host-tool --no-run

step "cargo test, in a copy of the checkout with nothing beside it"
# A user's clone has no folder beside it, so every test runs in a copy of
# the files git would commit (tracked and new ones, not ignored ones), alone
# in a directory outside the repository, built on its own (paths are
# compiled in) into a target directory kept between runs. The AVR ELFs the
# simulator tests load are the ones built above, from the same sources.
cache=${XDG_CACHE_HOME:-$HOME/.cache}/imu-fusion-checkout
alone=$cache/alone/imu-fusion
rm -rf "$cache/alone"
mkdir -p "$alone/firmware-avr/target/avr-none/release"
# (tar keeps the files' times, so the build stays incremental, and skips a
# tracked file deleted in the working tree.)
git ls-files -z --cached --others --exclude-standard \
  | tar --null --ignore-failed-read -T - -cf - | tar -C "$alone" -xf -
cp firmware-avr/target/avr-none/release/*.elf "$alone/firmware-avr/target/avr-none/release/"
log=$(mktemp)
trap 'rm -f "$log"' EXIT
status=0
(cd "$alone" && CARGO_TARGET_DIR="$cache/target" cargo test --workspace --all-targets) 2>&1 | tee "$log" || status=$?
# One closing line for the whole run, summed over every test binary.
awk '/^test result:/ { passed += $4; failed += $6 } END { printf "\ntests: %d passed, %d failed (in %s)\n", passed, failed, "'"$alone"'" }' "$log"
exit "$status"
