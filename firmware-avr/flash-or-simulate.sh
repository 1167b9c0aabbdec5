#!/usr/bin/env bash
# The runner of `cargo run --release` in firmware-avr (.cargo/config.toml):
# flashes the ELF to an Uno on a serial port and opens its console, or, with
# no board attached, says what it looked for and runs the ELF in the
# simulator (simavr, a simulated MPU-6050 replaying fixtures/rotations.csv)
# for 10 s instead.
#
# The port: $IMU_FUSION_PORT, else the first /dev/ttyACM* or /dev/ttyUSB*.
# IMU_FUSION_PORT=none always simulates. Flashing uses ravedude (with
# Ravedude.toml) when it is installed (`cargo install ravedude`), else
# avrdude, which scripts/setup.sh installs.
set -euo pipefail
elf=${1:?usage: flash-or-simulate.sh FIRMWARE.elf}
elf="$(cd "$(dirname "$elf")" && pwd)/$(basename "$elf")"
here=$(cd "$(dirname "$0")" && pwd)

port=${IMU_FUSION_PORT:-}
if [ -z "$port" ]; then
  candidates=()
  for candidate in /dev/ttyACM* /dev/ttyUSB*; do
    [ -e "$candidate" ] && candidates+=("$candidate")
  done
  if [ ${#candidates[@]} -gt 1 ]; then
    echo "flash: error: several serial ports (${candidates[*]}); say which is the Uno with IMU_FUSION_PORT=/dev/…" >&2
    exit 1
  fi
  port=${candidates[0]:-}
fi

# Only the firmware goes on a board; the benches run in the simulator from
# host-tool (README, "Fusion on the chip").
if [ "$(basename "$elf")" != firmware-avr.elf ]; then
  echo "flash: $(basename "$elf") is not the firmware; it runs through host-tool (cargo run -p host-tool --release --example avr_pipeline_bench)" >&2
  exit 1
fi

if [ -n "$port" ] && [ "$port" != none ]; then
  if command -v ravedude >/dev/null 2>&1; then
    cd "$here" && exec ravedude -P "$port" "$elf"
  fi
  command -v avrdude >/dev/null 2>&1 || {
    echo "flash: error: neither ravedude nor avrdude is installed; run scripts/setup.sh (avrdude) or cargo install ravedude" >&2
    exit 1
  }
  echo "flash: writing $(basename "$elf") to the Uno on $port with avrdude"
  avrdude -q -p atmega328p -c arduino -P "$port" -b 115200 -D -U "flash:w:$elf:e"
  echo "flash: done; open its console at 115200 baud, e.g. picocom -b 115200 $port"
  exit 0
fi

if [ "$port" != none ]; then
  echo "flash: no board found (looked for /dev/ttyACM* and /dev/ttyUSB*; set IMU_FUSION_PORT=/dev/… for another port)." >&2
fi
echo "flash: running $(basename "$elf") in the simulator instead (simavr, a simulated MPU-6050 replaying fixtures/rotations.csv), 10 s:" >&2
if [ -n "${HOST_TOOL:-}" ]; then
  exec "$HOST_TOOL" sim "$here/../fixtures/rotations.csv" --elf "$elf" --seconds 10
fi
# The host tool builds with the workspace's stable toolchain, not the
# firmware's nightly that cargo run hands its runner.
cd "$here/.."
exec env -u RUSTUP_TOOLCHAIN -u RUSTUP_TOOLCHAIN_SOURCE -u CARGO -u RUSTC -u RUSTDOC \
  cargo run --quiet --release -p host-tool -- sim fixtures/rotations.csv --elf "$elf" --seconds 10
