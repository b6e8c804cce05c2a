#!/usr/bin/env bash
# The sanitizer build, one tree for both of its uses: clang with AddressSanitizer and
# UndefinedBehaviorSanitizer in build-sanitize/, the unit tests (tools/test.sh runs them there) and
# the libFuzzer targets (tools/fuzz-smoke.sh). The tree is the vehicle's build
# (FLATFLOOR_ONBOARD_ONLY: the executive, the link, config, the log, the CAN drivers' code it links)
# plus the fuzzers: the code that runs on the board and decodes what arrives from outside. The
# host's whole tree under the sanitizers compiles for about 25 min on 2 cores, too long for the
# test command; FLATFLOOR_SANITIZE_ALL=1 builds it all. -O1 with line tables only: a report still
# names file and line. Warnings are errors.
#   tools/sanitize-build.sh                      the tree
#   tools/sanitize-build.sh --target fuzz_frame  some targets (cmake --build's options)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${FLATFLOOR_SANITIZE_BUILD_DIR:-build-sanitize}
onboard_only=ON
[ "${FLATFLOOR_SANITIZE_ALL:-0}" != 1 ] || onboard_only=OFF

cmake -S . -B "$build" -G Ninja -DCMAKE_CXX_COMPILER=clang++ -DFLATFLOOR_WERROR=ON \
  -DCMAKE_BUILD_TYPE=Release "-DCMAKE_CXX_FLAGS_RELEASE=-O1 -gline-tables-only -DNDEBUG" \
  -DFLATFLOOR_SANITIZE=ON -DFLATFLOOR_FUZZERS=ON -DFLATFLOOR_BENCHMARKS=OFF \
  -DFLATFLOOR_ONBOARD_ONLY=$onboard_only \
  "-DCMAKE_CXX_FLAGS=-fsanitize=fuzzer-no-link" >/dev/null
cmake --build "$build" -j"$(nproc)" "$@"
