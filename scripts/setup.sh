#!/usr/bin/env bash
# Installs what a fresh machine lacks to build and test imu-fusion, idempotently:
# the AVR toolchain and simavr (Debian packages), what avr-tester needs to build
# simavr, the pinned nightly toolchain with rust-src (for -Zbuild-std), rustfmt and clippy,
# and the Python mcap package when python3 is there.
# Fast when everything is present; stops with a clear message when something
# cannot be installed. Called by scripts/demo.sh and scripts/test.sh.
set -euo pipefail

DEBIAN_PACKAGES=(gcc-avr avr-libc binutils-avr avrdude simavr libelf-dev libclang-dev clang libzstd-dev zlib1g-dev pkg-config)

missing=()
for package in "${DEBIAN_PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed" || missing+=("$package")
done

if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing Debian packages: ${missing[*]}"
  if [ "$(id -u)" -ne 0 ]; then
    if command -v sudo >/dev/null 2>&1; then SUDO=sudo; else
      echo "setup: error: need root (or sudo) to install ${missing[*]}" >&2; exit 1; fi
  else SUDO=""; fi
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq || { echo "setup: error: apt-get update failed" >&2; exit 1; }
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null \
    || { echo "setup: error: could not install ${missing[*]} with apt-get" >&2; exit 1; }
fi

command -v rustup >/dev/null 2>&1 || { echo "setup: error: rustup not found; install Rust from rustup first" >&2; exit 1; }
# The pinned nightly of firmware-avr/rust-toolchain.toml, with rust-src for
# -Zbuild-std, and rustfmt and clippy for the firmware's checks.
NIGHTLY=$(sed -n 's/^channel = "\(.*\)"/\1/p' "$(dirname "$0")/../firmware-avr/rust-toolchain.toml")
rustup toolchain list | grep -q "^$NIGHTLY" || {
  echo "setup: installing the $NIGHTLY toolchain"
  rustup toolchain install "$NIGHTLY" --profile minimal || { echo "setup: error: could not install $NIGHTLY" >&2; exit 1; }
}
for component in rust-src rustfmt clippy; do
  rustup component list --toolchain "$NIGHTLY" --installed 2>/dev/null | grep -q "^$component" || {
    echo "setup: adding $component to $NIGHTLY"
    rustup component add "$component" --toolchain "$NIGHTLY" || { echo "setup: error: could not add $component" >&2; exit 1; }
  }
done
for component in rustfmt clippy; do
  rustup component list --installed 2>/dev/null | grep -q "^$component" || {
    echo "setup: adding $component to the default toolchain"
    rustup component add "$component" || { echo "setup: error: could not add $component" >&2; exit 1; }
  }
done
# The Python `mcap` package: the recording tests also open files with its
# indexed reader, as users of the mcap tools do. Optional: without it they
# say so and use the Rust reader alone.
if command -v python3 >/dev/null 2>&1 && ! python3 -c "import mcap" 2>/dev/null; then
  echo "setup: installing the Python mcap package (pip)"
  python3 -m pip install --quiet mcap 2>/dev/null || python3 -m pip install --quiet --user mcap 2>/dev/null \
    || echo "setup: note: could not install the Python mcap package; the recording tests use the Rust reader alone"
fi
