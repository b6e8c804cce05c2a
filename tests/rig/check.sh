#!/usr/bin/env bash
# Checks the vcan rig from the host, and runs the rig's suites (tests/rig/suites.sh: the self-test,
# the SocketCAN suite, ISO-TP interop) in the same boots: two boots instead of five.
#   - boot 1: suites.sh BUILD_DIR must exit 0 and its output must come back out (the self-test's
#     summary line): a zero status, and a failing suite would make it 1;
#   - boot 2: a COMMAND that prints the folder it runs in (the project's) and exits 42: a non-zero
#     status comes back out as it is, and the output with it.
# No boot of its own for `false` (status 1): boot 2 proves that a non-zero status comes out as it
# is. Where the host has vcan, vcan-run runs them natively instead.
#   tests/rig/check.sh [BUILD_DIR [AARCH64_BUILD_DIR]]   (default BUILD_DIR: build; the vcan suite's
#   hold by the vehicle's binary needs build-aarch64, tools/aarch64-test.sh)
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd -P)
run=$here/vcan-run
build=${1:-build}
aarch64_build=${2:-}
# The suites' boot runs for minutes (the real-time flights among the vcan tests, two holds under
# TCG, one of them with the onboard under qemu-aarch64 too, and the aarch64 suite's 4 minutes).
export FLATFLOOR_RIG_TIMEOUT=${FLATFLOOR_RIG_TIMEOUT:-2700}
out=$(mktemp)
trap 'rm -f "$out"' EXIT

passed=0 failed=0
# expect NAME STATUS LINE COMMAND...: COMMAND run by vcan-run exits STATUS and prints LINE
# (empty: no output check).
expect() {
  local name=$1 want=$2 line=$3 rc=0
  shift 3
  echo "rig check: $name: vcan-run $*"
  "$run" "$@" 2>&1 | tee "$out" || rc=${PIPESTATUS[0]}
  if ((rc != want)); then
    echo "FAIL $name: vcan-run exited $rc, expected $want"
    failed=$((failed + 1))
  elif [ -n "$line" ] && ! grep -qxF -- "$line" "$out"; then
    echo "FAIL $name: no output line '$line'"
    failed=$((failed + 1))
  else
    echo "ok   $name"
    passed=$((passed + 1))
  fi
}

project=$(cd "$here/../.." && pwd -P)
expect suites 0 'selftest: 7 passed, 0 failed' tests/rig/suites.sh "$build" $aarch64_build
# Inside, COMMAND runs in the project's folder, and says so; its status 42 must come back out.
# shellcheck disable=SC2016 # $PWD is the guest's, expanded inside
expect nonzero-exit 42 "rig-output in $project" bash -c 'echo "rig-output in $PWD"; exit 42'
echo "rig check: $passed passed, $failed failed"
((failed == 0))
