#!/usr/bin/env bash
# Every test: installs what is missing, builds with warnings as errors and runs the whole suite:
# the host tests, the onboard unit tests built for aarch64 and run under qemu-aarch64, then inside
# the vcan rig (real kernel CAN in a qemu guest) the SocketCAN tests of both builds, the hold
# flown by the vehicle's aarch64 flatfloor-onboard against the host build's, and can-utils
# interop, a bounded run of each libFuzzer target, and the unit tests again under
# AddressSanitizer + UBSan.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/setup.sh

step() { printf '\n=== %s\n' "$*"; }

step "build (warnings are errors)"
tools/build.sh build
step "tests on the host"
ctest --test-dir build --output-on-failure -j"$(nproc)" -LE vcan

# Before the rig: its hold flight flies build-aarch64's flatfloor-onboard.
step "the vehicle's build: onboard unit tests cross-compiled for aarch64, run under qemu-aarch64"
tools/aarch64-test.sh

step "vcan rig: its own check, the SocketCAN suite (the hold by both builds among it), ISO-TP interop"
tests/rig/check.sh
# Two holds under TCG, one of them with the onboard under qemu-aarch64 too: more than the default
# 600 s (docs/vcan-rig.md, Timings).
FLATFLOOR_RIG_TIMEOUT=1800 tests/rig/vcan-run
step "vcan rig: the vehicle's build's SocketCAN suite under qemu-aarch64"
# Every test program starts under qemu-aarch64 inside TCG: about 20 s each, 4 minutes in all.
FLATFLOOR_RIG_TIMEOUT=1200 FLATFLOOR_BUILD_DIR=build-aarch64 tests/rig/vcan-run
tests/rig/vcan-run tests/rig/isotp-interop.sh build

step "fuzzers, bounded run over the checked-in corpus"
tools/fuzz-smoke.sh

step "build with AddressSanitizer + UBSan"
tools/build.sh build-asan -DFLATFLOOR_SANITIZE=ON -DFLATFLOOR_BENCHMARKS=OFF
step "unit tests under the sanitizers"
ctest --test-dir build-asan --output-on-failure -j"$(nproc)" -L unit
