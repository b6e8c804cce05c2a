#!/usr/bin/env bash
# Checks the vcan rig from the host: the self-test passes inside it, and COMMAND's output and exit
# status come back out (zero and non-zero alike). Boots the VM three times (about 30 s under TCG);
# where the host has vcan, vcan-run runs them natively instead.
#   tests/rig/check.sh
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd -P)
run=$here/vcan-run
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
expect selftest 0 'selftest: 7 passed, 0 failed' tests/rig/selftest.sh
# Inside, COMMAND runs in the project's folder, and says so; its status 42 must come back out.
# shellcheck disable=SC2016 # $PWD is the guest's, expanded inside
expect nonzero-exit 42 "rig-output in $project" bash -c 'echo "rig-output in $PWD"; exit 42'
expect false 1 '' false
echo "rig check: $passed passed, $failed failed"
((failed == 0))
