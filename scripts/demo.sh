#!/usr/bin/env bash
# The main job, as far as it goes today: the real firmware running in the
# cycle-accurate simulator against a simulated MPU-6050 that replays a
# recorded motion (its serial readout), the same board on a pseudo-terminal
# recorded to MCAP, the fixed-point fusion pipeline on the simulated chip
# (checked against the host, with its cycle counts), motions fused by the
# same pipeline on the host, and the thesis's error table.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
(cd firmware-avr && cargo build --quiet --release --bin firmware-avr --bin pipeline-bench)
cargo build --quiet --release -p host-tool
tool=target/release/host-tool
mkdir -p target/demo

printf '\n== The firmware (ATmega328P in simavr) reading a simulated MPU-6050, 2 s\n'
"$tool" sim fixtures/rotations.csv --seconds 2 > target/demo/firmware-serial.txt
head -n 14 target/demo/firmware-serial.txt
printf '  … (%s lines in target/demo/firmware-serial.txt)\n' "$(wc -l < target/demo/firmware-serial.txt)"

printf '\n== The same board on a pseudo-terminal, recorded to MCAP by host-tool record (8 s, real time)\n'
"$tool" sim fixtures/rotations.csv --pty --seconds 11 > target/demo/pty.txt 2> /dev/null &
board=$!
for _ in $(seq 50); do grep -q '^pty:' target/demo/pty.txt 2> /dev/null && break; sleep 0.1; done
port=$(awk '/^pty:/ { print $2 }' target/demo/pty.txt)
"$tool" record --port "$port" --out target/demo/recording.mcap --force --duration 8 2> /dev/null
wait "$board" || true
printf '  open target/demo/recording.mcap in Foxglove with the layout docs/foxglove-layout.json: the frame of each estimator in 3D, angles, displacement, direction\n'

printf '\n== The fixed-point fusion pipeline on the ATmega328P itself (simavr), 7 s of the rotations\n'
cargo run --quiet --release -p host-tool --example avr_pipeline_bench -- fixtures/rotations.csv 1400

printf '\n== Rotate 90° about x, y and z and back (thesis 4.2), fused on the host, Kalman mode\n'
"$tool" replay fixtures/rotations.csv --mode kalman --out target/demo/rotations-kalman.csv
printf 'every second of it (t s, roll °, pitch °, yaw °):\n'
awk -F, 'NR > 1 && (NR - 2) % 200 == 0 { printf "  %5.1f  %8.2f %8.2f %8.2f\n", $1, $2, $3, $4 }' \
  target/demo/rotations-kalman.csv

printf '\n== Moves of 0.3 m along each axis, Kalman with the noise gate\n'
"$tool" replay fixtures/translation.csv --mode kalman --gate --out target/demo/translation-kalman.csv
awk -F, 'NR > 1 && $15 != previous { printf "  %5.2f s  direction %-4s  displacement (%6.3f, %6.3f, %6.3f) m\n", $1, $15, $12, $13, $14; previous = $15 }' \
  target/demo/translation-kalman.csv

printf '\n== The rotations and the moves plotted (Kalman and cf1 against the truth; the host estimate of the recording)\n'
# The README's picture: the board starts flat, so it may calibrate as level.
"$tool" plot fixtures/rotations.csv --mode kalman --mode cf1 --level --out docs/plot-rotations.png
"$tool" plot fixtures/translation.csv --mode kalman --out target/demo/translation.svg
"$tool" plot target/demo/recording.mcap --out target/demo/recording.png

printf '\n== Thesis stationary test, 3 minutes flat (Table 4.1)\n'
"$tool" report fixtures/stationary.csv
printf '\nFull outputs in target/demo/.\n'
