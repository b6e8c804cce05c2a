#!/usr/bin/env bash
# Every test: installs what is missing, builds with warnings as errors and runs the whole suite:
# the host tests, the SocketCAN tests and can-utils interop inside the vcan rig (real kernel CAN
# in a qemu guest), the onboard unit tests built for aarch64 and run under qemu-aarch64, a bounded
# run of each libFuzzer target, and the unit tests again under AddressSanitizer + UBSan.
#
# Two lanes after the build: the host tests, then the rig (timing-sensitive: real-time flights,
# qemu), in the foreground; the stages that need neither (the aarch64 build and its tests, the
# fuzzers, the sanitizer build and its tests) beside them at a lower priority, so that they take
# the CPU the first lane leaves idle while it waits on real time. The second lane's output is
# printed when it is done; every stage's wall time is printed as it ends and in a summary.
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

offline() {
  step "the vehicle's build: onboard unit tests cross-compiled for aarch64, run under qemu-aarch64" \
    tools/aarch64-test.sh &&
    step "fuzzers, bounded run over the checked-in corpus" tools/fuzz-smoke.sh &&
    step "build with AddressSanitizer + UBSan" \
      tools/build.sh build-asan -DFLATFLOOR_SANITIZE=ON -DFLATFLOOR_BENCHMARKS=OFF &&
    step "unit tests under the sanitizers" \
      ctest --test-dir build-asan --output-on-failure -j"$(nproc)" -L unit
}
echo "(the aarch64, fuzzer and sanitizer stages run beside the others; their output follows theirs)"
(
  renice -n 10 -p "$BASHPID" >/dev/null
  offline
) >"$work/offline.log" 2>&1 &
offline_pid=$!

failed=0
step "tests on the host" ctest --test-dir build --output-on-failure -j"$(nproc)" -LE vcan || failed=1
step "vcan rig: the self-test, the SocketCAN suite, ISO-TP interop (one boot), exit status (one)" \
  tests/rig/check.sh build || failed=1

offline_rc=0
wait "$offline_pid" || offline_rc=$?
cat "$work/offline.log"
((offline_rc == 0)) || failed=1

t=$((SECONDS - all_start))
printf '\n=== stage times (aarch64, fuzzers and sanitizers beside the host tests and the rig)\n'
cat "$work/times"
printf '%4d:%02d  in all, after setup\n' $((t / 60)) $((t % 60))
((failed == 0))
