#!/usr/bin/env bash
# The rig's suites in one boot of the guest (each boot costs 5 to 18 s under TCG): the rig's
# self-test, the SocketCAN test suite (ctest -L vcan, the hold flown by the vehicle's aarch64 build
# among it), ISO-TP interop with can-utils and, given its build folder, the vehicle's build's
# SocketCAN suite under qemu-aarch64 (every test program there takes ~20 s to start). Every
# suite runs whatever the others did; each one's status and wall time are printed; the exit status
# is 0 only when all passed. tests/rig/check.sh runs it as its zero-status boot:
#   tests/rig/vcan-run tests/rig/suites.sh [BUILD_DIR [AARCH64_BUILD_DIR]]   (default: build, none)
# A new suite for the rig is one more `suite` line here.
set -uo pipefail

build=${1:-build}
aarch64_build=${2:-}
failed=()
# suite NAME COMMAND...
suite() {
  local name=$1 start=$SECONDS rc=0
  shift
  echo "rig suite $name: $*"
  "$@" || rc=$?
  echo "rig suite $name: exit $rc, $((SECONDS - start)) s"
  ((rc == 0)) || failed+=("$name")
}

suite selftest tests/rig/selftest.sh
suite vcan ctest --test-dir "$build" -L vcan --output-on-failure --no-tests=error
suite isotp-interop tests/rig/isotp-interop.sh "$build"
[ -z "$aarch64_build" ] ||
  suite vcan-aarch64 ctest --test-dir "$aarch64_build" -L vcan --output-on-failure --no-tests=error

if ((${#failed[@]})); then
  echo "rig suites: FAILED: ${failed[*]}"
  exit 1
fi
echo "rig suites: all passed"
