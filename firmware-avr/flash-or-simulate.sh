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
here=$(cd "$(dirname "$0")" && pwd)

port=${IMU_FUSION_PORT:-}
if [ -z "$port" ]; then
  for candidate in /dev/ttyACM* /dev/ttyUSB*; do
    if [ -e "$candidate" ]; then port=$candidate; break; fi
  done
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
tool=${HOST_TOOL:-}
if [ -z "$tool" ]; then
  (cd "$here/.." && cargo build --quiet --release -p host-tool)
  tool="$here/../target/release/host-tool"
fi
exec "$tool" sim "$here/../fixtures/rotations.csv" --elf "$elf" --seconds 10
