#!/usr/bin/env bash
# Every test: installs what is missing, builds with warnings as errors and runs the whole suite:
# the host tests, the SocketCAN tests and can-utils interop inside the vcan rig (real kernel CAN
# in a qemu guest), the onboard unit tests built for aarch64 and run under qemu-aarch64, a bounded
# run of each libFuzzer target, and the unit tests again under AddressSanitizer + UBSan.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/setup.sh

step() { printf '\n=== %s\n' "$*"; }

step "build (warnings are errors)"
tools/build.sh build
step "tests on the host"
ctest --test-dir build --output-on-failure -j"$(nproc)" -LE vcan

step "vcan rig: its own check, the SocketCAN suite, ISO-TP interop with can-utils"
tests/rig/check.sh
tests/rig/vcan-run
tests/rig/vcan-run tests/rig/isotp-interop.sh build

step "the vehicle's build: onboard unit tests cross-compiled for aarch64, run under qemu-aarch64"
tools/aarch64-test.sh

step "fuzzers, bounded run over the checked-in corpus"
tools/fuzz-smoke.sh

step "build with AddressSanitizer + UBSan"
tools/build.sh build-asan -DFLATFLOOR_SANITIZE=ON -DFLATFLOOR_BENCHMARKS=OFF
step "unit tests under the sanitizers"
ctest --test-dir build-asan --output-on-failure -j"$(nproc)" -L unit
