#!/usr/bin/env bash
# Every test: installs what is missing, builds with warnings as errors, runs the whole suite, then
# the unit tests again under AddressSanitizer + UndefinedBehaviorSanitizer.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/setup.sh

step() { printf '\n=== %s\n' "$*"; }

step "build (warnings are errors)"
tools/build.sh build
step "tests"
ctest --test-dir build --output-on-failure -j"$(nproc)" -LE vcan

step "build with AddressSanitizer + UBSan"
tools/build.sh build-asan -DFLATFLOOR_SANITIZE=ON -DFLATFLOOR_BENCHMARKS=OFF
step "unit tests under the sanitizers"
ctest --test-dir build-asan --output-on-failure -j"$(nproc)" -L unit
