#!/usr/bin/env bash
# Every test: installs what is missing, builds with warnings as errors and runs the whole suite:
# the host tests, the onboard unit tests built for aarch64 and run under qemu-aarch64, then inside
# the vcan rig (real kernel CAN in a qemu guest) the SocketCAN tests of both builds, the hold
# flown by the vehicle's aarch64 flatfloor-onboard against the host build's, and can-utils
# interop; then in one clang tree with AddressSanitizer + UBSan, a bounded run of each libFuzzer
# target and the unit tests again.
#
# The stages run one after another: the rig's real-time flights and the host's real-time tests
# judge a guest and processes on a 2-core machine, and a compile beside them (even at a lower
# priority) is the load that made them flaky before. Every stage runs even if one before it
# failed; each one's wall time is printed as it ends and in a summary.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/setup.sh

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
: >"$work/times"

# step NAME COMMAND...: one stage, timed; returns COMMAND's status.
step() {
  local name=$1 start=$SECONDS rc=0
  shift
  printf '\n=== %s\n' "$name"
  "$@" || rc=$?
  local t=$((SECONDS - start)) result=ok
  ((rc == 0)) || result="FAILED (exit $rc)"
  printf '=== %s: %s, %d:%02d\n' "$name" "$result" $((t / 60)) $((t % 60))
  printf '%4d:%02d  %s  %s\n' $((t / 60)) $((t % 60)) "$name" "$result" >>"$work/times"
  return "$rc"
}

all_start=$SECONDS
step "build (warnings are errors)" tools/build.sh build

failed=0
step "tests on the host" ctest --test-dir build --output-on-failure -j"$(nproc)" -LE vcan || failed=1
# Before the rig: its hold flight flies build-aarch64's flatfloor-onboard.
step "the vehicle's build: onboard unit tests cross-compiled for aarch64, run under qemu-aarch64" \
  tools/aarch64-test.sh || failed=1
step "vcan rig: the self-test, both builds' SocketCAN suites, ISO-TP interop (one boot), exit status (one)" \
  tests/rig/check.sh build build-aarch64 || failed=1
step "sanitizer build (clang, AddressSanitizer + UBSan): the unit tests and the fuzzers" \
  tools/sanitize-build.sh || failed=1
step "fuzzers, bounded run over the checked-in corpus" tools/fuzz-smoke.sh || failed=1
step "unit tests under the sanitizers" \
  ctest --test-dir build-sanitize --output-on-failure -j"$(nproc)" -L unit || failed=1

t=$((SECONDS - all_start))
printf '\n=== stage times\n'
cat "$work/times"
printf '%4d:%02d  in all, after setup\n' $((t / 60)) $((t % 60))
((failed == 0))
