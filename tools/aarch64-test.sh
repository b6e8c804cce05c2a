#!/usr/bin/env bash
# The vehicle's build: flatfloor-onboard and its unit tests cross-compiled for aarch64 into
# build-aarch64/ (cmake/toolchains/aarch64-linux-gnu.cmake), the tests run under qemu-aarch64.
# Needs g++-aarch64-linux-gnu, qemu-user and googletest (tools/setup.sh installs them).
set -euo pipefail
cd "$(dirname "$0")/.."
build=${FLATFLOOR_AARCH64_BUILD_DIR:-build-aarch64}

cmake -S . -B "$build" -G Ninja -DFLATFLOOR_WERROR=ON \
  -DCMAKE_TOOLCHAIN_FILE=cmake/toolchains/aarch64-linux-gnu.cmake
cmake --build "$build" -j"$(nproc)"
# Some link tests start another aarch64 program themselves (cli_roundtrip's shell script runs
# flatfloor-link, the Emulator process tests fork flatfloor-link-emu): without binfmt_misc the kernel cannot
# run those, and registering qemu there would change how the whole host runs foreign binaries.
# The host build runs both.
ctest --test-dir "$build" --output-on-failure -j"$(nproc)" -L unit \
  -E '^(cli_roundtrip|EmulatorProcess\..*|EmulatorLockstep\..*|EmulatorCli\..*)$'
