#!/usr/bin/env bash
# Where one fused sample spends its instructions on the ATmega328P: runs
# firmware-avr's pipeline-profile in simavr, steps one Pipeline::update
# instruction by instruction under avr-gdb, and prints the instructions
# executed in each function (itself, not its callees) and who calls the
# arithmetic routines how often. Instructions, not cycles: for cycles per
# sample use the benchmark (README, "Fusion on the chip").
#
#   scripts/profile-avr.sh [gyro|accel|cf1|cf2|kalman|quat|output|calibration-end] [FUNCTION]
#   (default kalman; output: the tilt and Euler angles shown while
#   calibrating; calibration-end: the sample that ends the window). With
#   FUNCTION, part of a symbol's (mangled) name such as
#   `Covariance6update` or `Translation`, the instructions of each function
#   it names are listed too, each with how often it ran: loops and spills
#   stand out.
#
# A few seconds per run (gdb steps some 10,000 instructions).
# Needs what scripts/setup.sh installs, and gdb-avr, which it installs.
set -euo pipefail
cd "$(dirname "$0")/.."

estimator=${1:-kalman}
listing=${2:-}
case "$estimator" in
  gyro) index=0 ;; accel) index=1 ;; cf1) index=2 ;; cf2) index=3 ;; kalman) index=4 ;; quat) index=5 ;;
  # (each a build of its own: see pipeline-profile's PROFILE)
  output|calibration-end) index=0; build="$estimator" ;;
  *) echo "profile-avr: unknown estimator '$estimator' (gyro, accel, cf1, cf2, kalman, quat, output, calibration-end)" >&2; exit 2 ;;
esac

bash scripts/setup.sh
if ! command -v avr-gdb >/dev/null 2>&1; then
  echo "profile-avr: installing gdb-avr"
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO=sudo
  $SUDO apt-get install -y -qq --no-install-recommends gdb-avr >/dev/null
fi

if [ -n "${build:-}" ]; then
  (cd firmware-avr && IMU_FUSION_PROFILE="$build" cargo build --quiet --release --bin pipeline-profile)
else
  (cd firmware-avr && env -u IMU_FUSION_PROFILE cargo build --quiet --release --bin pipeline-profile)
fi
elf=firmware-avr/target/avr-none/release/pipeline-profile.elf
work=$(mktemp -d)
simavr_pid=""
trap '[ -n "$simavr_pid" ] && kill "$simavr_pid" 2>/dev/null; rm -rf "$work"' EXIT

simavr -g -m atmega328p -f 16000000 "$elf" >"$work/simavr.log" 2>&1 &
simavr_pid=$!
sleep 1

# Skip the profile_start calls of the estimators before this one, then log
# every program counter up to profile_end.
end=$(avr-nm "$elf" | awk '$3 == "profile_end" { print $1 }')
cat >"$work/gdb" <<EOF
set pagination off
set confirm off
target remote :1234
break profile_start
ignore 1 $index
continue
delete
set logging file $work/pcs.txt
set logging overwrite on
set logging redirect on
set logging enabled on
set \$n = 0
while \$n < 1000000 && \$pc != 0x$end
  stepi
  printf "%x\n", \$pc
  set \$n = \$n + 1
end
set logging enabled off
kill
EOF
echo "profile-avr: stepping one $estimator update in simavr"
avr-gdb -batch -x "$work/gdb" "$elf" >"$work/gdb.log" 2>&1 || { echo "profile-avr: avr-gdb failed:" >&2; tail -5 "$work/gdb.log" >&2; exit 1; }
# Rust's symbol names, demangled by the host's c++filt where it has one.
if command -v c++filt >/dev/null 2>&1; then
  avr-nm -n -S "$elf" | c++filt >"$work/symbols.txt"
else
  avr-nm -n -S "$elf" >"$work/symbols.txt"
fi
if [ -n "$listing" ]; then
  avr-objdump -d "$elf" >"$work/listing.txt"
else
  : >"$work/listing.txt"
fi
python3 - "$work/symbols.txt" "$work/pcs.txt" "$estimator" "$work/listing.txt" "$listing" <<'EOF'
import bisect, collections, re, sys

symbols_path, pcs_path, estimator, listing_path, listed = sys.argv[1:]
symbols = []
for line in open(symbols_path):
    parts = line.split(None, 3)
    if len(parts) == 4 and parts[2] in "tTW" and re.fullmatch(r"[0-9a-f]+", parts[1]):
        symbols.append((int(parts[0], 16), int(parts[1], 16), parts[3].strip()))
symbols.sort()
starts = [s[0] for s in symbols]

def readable(name):
    """A demangled name without crate hashes, paths and format parameters."""
    name = re.sub(r"\[[0-9a-f]+\]", "", name)
    name = name.replace("fixed::Fixed<20: u32>", "I12F20").replace("fixed::Fixed<29: u32>", "I3F29")
    name = re.sub(r"\b(fusion|core|protocol)::([a-z_0-9]+::(?!<))*", "", name)
    return name

def function(pc):
    i = bisect.bisect_right(starts, pc) - 1
    if i >= 0 and pc < symbols[i][0] + symbols[i][1]:
        return readable(symbols[i][2])
    return "?"

own = collections.Counter()
calls = collections.Counter()
entry = {s[0]: readable(s[2]) for s in symbols}
arithmetic = re.compile(r"mul_shift|divide_rounded|rounded_sqrt|memcpy|memset|shift_right")
previous = None
total = 0
for line in open(pcs_path):
    line = line.strip()
    if not re.fullmatch(r"[0-9a-f]+", line):
        continue
    pc = int(line, 16)
    total += 1
    own[function(pc)] += 1
    if pc in entry and previous is not None and arithmetic.search(entry[pc]):
        calls[(entry[pc], function(previous))] += 1
    previous = pc

print(f"\none {estimator} update: {total} instructions executed\n")
print(f"{'instructions':>12}  {'share':>6}  function (own instructions, not callees')")
for name, count in own.most_common(25):
    print(f"{count:12}  {100 * count / total:5.1f}%  {name}")
print(f"\n{'calls':>12}  routine  <-  caller")
for (routine, caller), count in calls.most_common(25):
    print(f"{count:12}  {routine}  <-  {caller}")

if listed:
    ran = collections.Counter()
    for line in open(pcs_path):
        line = line.strip()
        if re.fullmatch(r"[0-9a-f]+", line):
            ran[int(line, 16)] += 1
    inside = False
    for line in open(listing_path):
        if re.match(r"^[0-9a-f]+ <", line):
            inside = listed in line
            if inside:
                print(f"\n{line.strip()}\n{'ran':>6}  instruction")
            continue
        m = re.match(r"\s+([0-9a-f]+):\s+(?:[0-9a-f]{2} )+\s*(.*)", line)
        if inside and m:
            print(f"{ran[int(m.group(1), 16)]:6}  {m.group(1)}: {m.group(2).strip()}")
EOF
