#!/usr/bin/env bash
# Installs what a fresh machine lacks to build and test imu-fusion, idempotently:
# the AVR toolchain and simavr (Debian packages), what avr-tester needs to build
# simavr, the nightly toolchain's rust-src (for -Zbuild-std), rustfmt and clippy.
# Fast when everything is present; stops with a clear message when something
# cannot be installed. Called by scripts/demo.sh and scripts/test.sh.
set -euo pipefail

DEBIAN_PACKAGES=(gcc-avr avr-libc binutils-avr simavr libelf-dev libclang-dev clang libzstd-dev zlib1g-dev pkg-config)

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
rustup toolchain list | grep -q '^nightly' || {
  echo "setup: installing the nightly toolchain"
  rustup toolchain install nightly --profile minimal || { echo "setup: error: could not install nightly" >&2; exit 1; }
}
rustup component list --toolchain nightly --installed 2>/dev/null | grep -q '^rust-src' || {
  echo "setup: adding rust-src to nightly"
  rustup component add rust-src --toolchain nightly || { echo "setup: error: could not add rust-src" >&2; exit 1; }
}
for component in rustfmt clippy; do
  rustup component list --installed 2>/dev/null | grep -q "^$component" || {
    echo "setup: adding $component to the default toolchain"
    rustup component add "$component" || { echo "setup: error: could not add $component" >&2; exit 1; }
  }
done
