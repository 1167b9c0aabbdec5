#!/usr/bin/env bash
# The main job, as far as it goes today: a recorded motion replayed through the
# `fusion` pipeline on the host, and the thesis's error table. (The firmware in
# the simulator takes this place once the firmware issue lands.)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cargo build --quiet --release -p host-tool
tool=target/release/host-tool
mkdir -p target/demo

printf '\n== Rotate 90° about x, y and z and back (thesis 4.2), Kalman mode\n'
"$tool" replay fixtures/rotations.csv --mode kalman --out target/demo/rotations-kalman.csv
printf 'every second of it (t s, roll °, pitch °, yaw °):\n'
awk -F, 'NR > 1 && (NR - 2) % 200 == 0 { printf "  %5.1f  %8.2f %8.2f %8.2f\n", $1, $2, $3, $4 }' \
  target/demo/rotations-kalman.csv

printf '\n== Moves of 0.3 m along each axis, Kalman with the noise gate\n'
"$tool" replay fixtures/translation.csv --mode kalman --gate --out target/demo/translation-kalman.csv
awk -F, 'NR > 1 && $15 != previous { printf "  %5.2f s  direction %-4s  displacement (%6.3f, %6.3f, %6.3f) m\n", $1, $15, $12, $13, $14; previous = $15 }' \
  target/demo/translation-kalman.csv

printf '\n== Thesis stationary test, 3 minutes flat (Table 4.1)\n'
"$tool" report fixtures/stationary.csv
printf '\nFull outputs in target/demo/.\n'
