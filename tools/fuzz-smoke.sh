#!/usr/bin/env bash
# Runs each of the link's libFuzzer targets (clang, AddressSanitizer and UndefinedBehaviorSanitizer:
# the sanitizer build's tree, tools/sanitize-build.sh, which it builds them in) for a bounded time
# over its checked-in seed corpus (tests/fuzz/corpus/<target>/). New inputs go to a scratch folder:
# the checked-in corpus stays as it is. Exit status: non-zero if a target crashed, leaked or hit
# undefined behaviour.
#   tools/fuzz-smoke.sh                    20 s per target
#   FLATFLOOR_FUZZ_SECONDS=3600 tools/fuzz-smoke.sh    the long run (docs/protocol.md)
set -euo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd -P)
build=${FLATFLOOR_SANITIZE_BUILD_DIR:-$root/build-sanitize}
seconds=${FLATFLOOR_FUZZ_SECONDS:-20}
targets=(fuzz_serial fuzz_frame fuzz_isotp fuzz_candump)

FLATFLOOR_SANITIZE_BUILD_DIR=$build "$root/tools/sanitize-build.sh" --target "${targets[@]}"

scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
for target in "${targets[@]}"; do
  echo "fuzz-smoke: $target for ${seconds} s"
  mkdir -p "$scratch/$target"
  # The subshell inherits pipefail: it fails when the fuzzer does, whatever tail says.
  if ! (cd "$scratch" && "$build/bin/$target" -max_total_time="$seconds" -print_final_stats=1 \
    -max_len=512 "$scratch/$target" "$root/tests/fuzz/corpus/$target" 2>&1 | tail -12); then
    echo "fuzz-smoke: $target FAILED (the reproducer is in the output above)" >&2
    exit 1
  fi
done
echo "fuzz-smoke: all ${#targets[@]} targets ran ${seconds} s without a finding"
